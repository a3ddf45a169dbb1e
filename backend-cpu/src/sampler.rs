//! [`CpuSampler`]: the exact path, in `f32` (bit-exact) or `f64` (gold).

use std::sync::Arc;

use meshcolors::glam::DVec4;
use meshcolors::{
    Capabilities, Color, Error, Filter, FilterSet, MeshColors, MipChain, Path, Query, Requirements,
    Resolution, Sampler, SamplerInfo, Topology, validate_batch,
};

use crate::exact::Lattice;

/// The arithmetic of [`CpuSampler`]'s [`Sampler::sample`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// `f32`, the same bits as [`meshcolors::filter::sample`] for every query.
    Exact,
    /// `f64` arithmetic on the stored `f32` colors, the same bits as
    /// [`meshcolors::filter::sample_f64`], rounded once to `f32` on output. The conformance
    /// suite's reference; [`CpuSampler::sample_f64`] gives the unrounded values.
    Gold,
}

/// Which levels a [`CpuSampler`] holds: what it needs to know of a scene's [`Requirements`]
/// (everything else a CPU sampler can always do, up to the data model's limits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Levels {
    /// Each face's finest level only: nearest and linear at lod 0, and no more memory than the
    /// colors themselves (expanded). A query reading a coarser level is refused.
    Finest,
    /// Every level of the mip chain: any filter at any lod.
    All,
}

impl Levels {
    /// [`Levels::All`] when `requirements.mips`, else [`Levels::Finest`].
    pub fn for_requirements(requirements: &Requirements) -> Levels {
        if requirements.mips {
            Levels::All
        } else {
            Levels::Finest
        }
    }

    fn mips(self) -> bool {
        self == Levels::All
    }
}

impl Mode {
    /// `"exact-f32"` or `"gold-f64"`.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Exact => "exact-f32",
            Mode::Gold => "gold-f64",
        }
    }
}

/// How [`Mode::Exact`] walks a batch. Every kernel gives the same bits for every query (each
/// output is computed from its own query by the same operations); they differ only in how
/// the loads of neighbouring queries overlap, that is in speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Kernel {
    /// Groups of 16 queries: every address of a group, then every load. The loads of a group
    /// overlap, but the next group's misses start only as the last ones drain. Kept as the
    /// baseline benchmarks compare with.
    Grouped,
    /// Software-pipelined (the default): blocks of 8 queries, vectorised across queries; the
    /// addresses of a later block are computed and its cache lines prefetched while block `n`
    /// is filtered, so that a steady number of misses is always in flight. With AVX2
    /// (detected at run time) that is block `n + 6`, prefetched into L2 (`prefetcht1`);
    /// elsewhere a portable version prefetches block `n + 2` (`prefetcht0` on `x86_64`,
    /// nothing on other targets).
    #[default]
    Pipelined,
    /// The coherent order: each chunk of up to 4096 queries (a parallel task's share) is
    /// counting-sorted by face (`O(n)`), filtered by the pipelined kernel, and its colors
    /// gathered back into the caller's order. Sorted, the lattice is read at rising
    /// addresses, so that queries on one face share cache lines. Costs 40 bytes a query of a
    /// chunk per thread (176 KiB, kept for the next batch). Batches under 64 queries are not
    /// sorted. Measured slower than [`Kernel::Pipelined`] on random streams (a chunk holds
    /// too few queries a face to share lines; sorting whole batches costs more than it saves):
    /// see the crate's `coherent` module docs.
    Sorted,
}

impl Kernel {
    /// `"grouped"`, `"pipelined"` or `"sorted"`.
    pub const fn name(self) -> &'static str {
        match self {
            Kernel::Grouped => "grouped",
            Kernel::Pipelined => "pipelined",
            Kernel::Sorted => "sorted",
        }
    }
}

/// Queries per parallel task: large enough that scheduling costs nothing next to the work,
/// small enough to balance two to a few dozen threads on a million queries.
const CHUNK: usize = 2048;

/// The exact software sampler: filters a dense, expanded copy of a mesh's lattices.
///
/// Built from a [`MipChain`] (or from [`MeshColors`]), it copies every face's lattice points at
/// every level the [`Requirements`] need into one contiguous block per face (see the crate docs
/// for the layout and its memory cost), then answers each query with a table lookup, a locate
/// and three loads per level.
///
/// The results do not depend on the number of threads: each output is computed from its query
/// alone, by the same sequence of operations.
#[derive(Debug, Clone)]
pub struct CpuSampler {
    topology: Arc<Topology>,
    lattice: Lattice,
    capabilities: Capabilities,
    mode: Mode,
    kernel: Kernel,
    parallel: bool,
}

impl CpuSampler {
    /// A sampler for `chain`, holding its `levels` ([`Levels::All`]: every level of the chain,
    /// for any filter at any lod; [`Levels::Finest`]: each face's finest level only).
    ///
    /// Errors: [`Error::TooLarge`] or [`Error::Backend`] when the expanded lattice does not
    /// fit the topology's [`Limits`](meshcolors::Limits) or in memory (checked before
    /// allocating).
    pub fn new(chain: &MipChain, levels: Levels, mode: Mode) -> Result<Self, Error> {
        let topology = chain.shared_topology().clone();
        let finest: Vec<u8> = (0..topology.face_count())
            .map(|f| chain.face_level(f))
            .collect();
        Self::build(topology, &finest, levels, mode, |f, k, i, j| {
            Ok(chain.point(f, k, i, j))
        })
    }

    /// A sampler for `colors`. Builds the [`MipChain`] only for [`Levels::All`]; for
    /// [`Levels::Finest`] it copies each face's finest lattice straight from `colors`.
    ///
    /// Errors: as [`CpuSampler::new`].
    pub fn from_colors(colors: &MeshColors, levels: Levels, mode: Mode) -> Result<Self, Error> {
        if levels.mips() {
            return Self::new(&MipChain::try_build(colors)?, levels, mode);
        }
        let topology = colors.shared_topology().clone();
        let finest: Vec<u8> = (0..topology.face_count())
            .map(|f| colors.resolution(f).log2())
            .collect();
        Self::build(topology, &finest, levels, mode, |f, _, i, j| {
            colors.get(f, i, j)
        })
    }

    fn build(
        topology: Arc<Topology>,
        finest: &[u8],
        levels: Levels,
        mode: Mode,
        point: impl FnMut(u32, u8, u32, u32) -> Result<Color, Error>,
    ) -> Result<Self, Error> {
        let mips = levels.mips();
        let lattice = Lattice::build(finest, mips, true, topology.limits(), point)?;
        Ok(CpuSampler {
            topology,
            lattice,
            capabilities: Self::capabilities_for(mips),
            mode,
            kernel: Kernel::default(),
            parallel: cfg!(feature = "parallel"),
        })
    }

    /// What a sampler built with or without mip levels can do: every filter, no texel formats
    /// (it filters the colors directly), HDR, up to [`Resolution::MAX`] and `u32::MAX / 3`
    /// faces (the [`Topology`] limit).
    pub fn capabilities_for(mips: bool) -> Capabilities {
        Capabilities {
            filters: FilterSet::ALL,
            formats: Vec::new(),
            max_resolution: Resolution::MAX,
            max_faces: u32::MAX / 3,
            mips,
            hdr: true,
            max_texture_dimension: None,
            precision: None,
        }
    }

    /// Chooses whether [`Sampler::sample`] spreads a batch over rayon's current thread pool
    /// (the default with the `parallel` feature; without it this does nothing). The results are
    /// the same bits either way. To choose the number of threads, call `sample` inside
    /// `rayon::ThreadPool::install`.
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel && cfg!(feature = "parallel");
    }

    /// Chooses the [`Kernel`] of [`Mode::Exact`] (the results are the same bits with every
    /// kernel; [`Mode::Gold`] is not affected).
    pub fn set_kernel(&mut self, kernel: Kernel) {
        self.kernel = kernel;
    }

    /// The [`Kernel`] of [`Mode::Exact`].
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Moves the expanded lattice into a fresh allocation advised for transparent huge pages
    /// (`on`, what construction does) or against them, and returns whether the OS took the
    /// advice. With huge pages a random query rarely misses the TLB (see the crate docs);
    /// this is how a benchmark measures the difference. Only Linux takes the advice
    /// (`madvise`, honoured when `/sys/kernel/mm/transparent_hugepage/enabled` is `always` or
    /// `madvise`); only the 2 MiB-aligned part of the allocation is advised, so a lattice
    /// under 4 MiB may get none. The lattice's contents, and so every result, are unchanged.
    ///
    /// Errors: [`Error::Backend`] when the new allocation fails (the sampler is then
    /// unchanged). It needs the lattice's size again while it copies.
    pub fn set_huge_pages(&mut self, on: bool) -> Result<bool, Error> {
        self.lattice.reback(on)?;
        Ok(self.lattice.huge_pages)
    }

    /// Whether the lattice was advised for huge pages and the OS took the advice (whether it
    /// is actually backed by them is the kernel's choice: see `AnonHugePages` in
    /// `/proc/self/smaps`).
    pub fn huge_pages(&self) -> bool {
        self.lattice.huge_pages
    }

    /// Whether batches run in parallel.
    pub fn is_parallel(&self) -> bool {
        self.parallel
    }

    /// The arithmetic of [`Sampler::sample`].
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The connectivity.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Bytes held by the expanded lattice and its face table.
    pub fn lattice_bytes(&self) -> u64 {
        self.lattice.bytes()
    }

    /// Where the exact kernels read to filter `q` with `filter`: the byte offsets, in the
    /// expanded lattice, of the 16-byte colors of the fine level's three taps and then the
    /// coarse level's. A point's three taps are its one color, and a query that reads one
    /// level repeats its fine taps. Every [`Kernel`] reads these and nothing else of the
    /// lattice for `q`, so a profiler can replay them to tell the memory traffic of a stream
    /// from a kernel's arithmetic (`examples/kernel_profile.rs`, mode `floor`).
    ///
    /// Errors: as [`Sampler::sample`] of `q` alone.
    pub fn read_offsets(&self, filter: Filter, q: &Query) -> Result<[u64; 6], Error> {
        self.check(filter, core::slice::from_ref(q), 1, None)?;
        Ok(self
            .lattice
            .read_indices(filter, q)
            .map(|n| (n * size_of::<Color>()) as u64))
    }

    /// Filters `queries` in `f64` (the gold reference, whatever the [`Mode`]): `out[n]` is the
    /// same bits as [`meshcolors::filter::sample_f64`] of `queries[n]`.
    ///
    /// Errors: as [`Sampler::sample`].
    pub fn sample_f64(
        &self,
        filter: Filter,
        queries: &[Query],
        out: &mut [DVec4],
    ) -> Result<(), Error> {
        self.check(filter, queries, out.len(), None)?;
        let lattice = &self.lattice;
        self.run(queries, out, |q| lattice.sample_f64(filter, q));
        Ok(())
    }

    /// The checks of [`validate_batch`], in its order (output length, filter, every query, the
    /// first bad query reported), plus, without mip levels, that every query reads only the
    /// finest level. `out` is the output when it holds [`Color`]s, so that the sequential path
    /// is literally `validate_batch`.
    fn check(
        &self,
        filter: Filter,
        queries: &[Query],
        out_len: usize,
        out: Option<&[Color]>,
    ) -> Result<(), Error> {
        let mips = |n: usize, q: &Query| -> Result<(), Error> {
            if self.lattice.holds_levels(filter, q) {
                Ok(())
            } else {
                Err(Error::Unsupported(format!(
                    "query {n}: lod {} reads a coarser level, and this sampler was built \
                     without mip levels (Requirements::mips = false)",
                    q.lod
                )))
            }
        };
        if let (Some(out), false) = (out, self.parallel) {
            // Most batches are valid: a branch-free scan says so at a fraction of the cost of
            // `validate_batch`'s early-exit loop; only a batch that fails it goes through
            // `validate_batch`, which finds and reports the first bad query.
            let faces = self.topology.face_count();
            if out.len() != queries.len()
                || !self.capabilities.filters.contains(filter)
                || !all_plainly_valid(queries, faces)
            {
                validate_batch(&self.topology, &self.capabilities, filter, queries, out)?;
            }
            if !self.lattice.mips {
                for (n, q) in queries.iter().enumerate() {
                    mips(n, q)?;
                }
            }
            return Ok(());
        }
        if out_len != queries.len() {
            return Err(Error::OutputLength {
                expected: queries.len(),
                actual: out_len,
            });
        }
        if !self.capabilities.filters.contains(filter) {
            return Err(Error::Unsupported(format!("filter {}", filter.name())));
        }
        let one = |n: usize, q: &Query| q.validate(n, &self.topology).and_then(|()| mips(n, q));
        #[cfg(feature = "parallel")]
        if self.parallel {
            use rayon::prelude::*;
            let faces = self.topology.face_count();
            // The branch-free scan first, as in the sequential path; with mip levels every
            // valid query reads levels the lattice holds.
            if self.lattice.mips
                && queries
                    .par_chunks(CHUNK)
                    .all(|c| all_plainly_valid(c, faces))
            {
                return Ok(());
            }
            // `find_map_first` keeps the sequential answer: the lowest bad index.
            return match queries
                .par_iter()
                .enumerate()
                .with_min_len(CHUNK)
                .find_map_first(|(n, q)| one(n, q).err())
            {
                Some(e) => Err(e),
                None => Ok(()),
            };
        }
        queries.iter().enumerate().try_for_each(|(n, q)| one(n, q))
    }

    /// Computes `out[n] = f(&queries[n])`, in parallel chunks when enabled.
    fn run<T: Send>(&self, queries: &[Query], out: &mut [T], f: impl Fn(&Query) -> T + Sync) {
        self.run_chunks(CHUNK, queries, out, |qs, os| {
            for (q, o) in qs.iter().zip(os.iter_mut()) {
                *o = f(q);
            }
        });
    }

    /// Calls `f` on matching chunks of `chunk` queries and outputs (the whole slices when
    /// sequential).
    fn run_chunks<T: Send>(
        &self,
        #[cfg_attr(
            not(feature = "parallel"),
            expect(unused_variables, reason = "the chunks of parallel tasks")
        )]
        chunk: usize,
        queries: &[Query],
        out: &mut [T],
        f: impl Fn(&[Query], &mut [T]) + Sync,
    ) {
        #[cfg(feature = "parallel")]
        if self.parallel {
            use rayon::prelude::*;
            queries
                .par_chunks(chunk)
                .zip(out.par_chunks_mut(chunk))
                .for_each(|(qs, os)| f(qs, os));
            return;
        }
        f(queries, out);
    }
}

/// [`Query::validate`] as a `bool`, without branches: the face is in range, every barycentric
/// is finite and one is positive, the lod is not NaN. Exactly the queries `validate` accepts.
#[inline(always)]
pub(crate) fn plainly_valid(q: &Query, faces: u32) -> bool {
    let [b0, b1, b2] = q.bary;
    (q.face < faces)
        & b0.is_finite()
        & b1.is_finite()
        & b2.is_finite()
        & ((b0 > 0.0) | (b1 > 0.0) | (b2 > 0.0))
        & !q.lod.is_nan()
}

/// Whether every query is [`plainly_valid`]: 8 at a time with AVX2 when the CPU has it.
fn all_plainly_valid(queries: &[Query], faces: u32) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { crate::pipeline::all_valid_avx2(queries, faces) };
    }
    queries
        .iter()
        .fold(true, |ok, q| ok & plainly_valid(q, faces))
}

impl Sampler for CpuSampler {
    fn info(&self) -> SamplerInfo {
        SamplerInfo {
            backend: "cpu".into(),
            path: Path::Exact,
            format: None,
            detail: format!(
                "{}, {}, {}",
                self.mode.name(),
                if self.lattice.mips {
                    "mips"
                } else {
                    "finest level only"
                },
                if self.parallel {
                    "parallel"
                } else {
                    "sequential"
                }
            ),
        }
    }

    fn capabilities(&self) -> &Capabilities {
        &self.capabilities
    }

    /// Filters `queries` into `out` (see [`Mode`]). Errors, before any output is written:
    /// [`Error::OutputLength`], [`Error::Unsupported`] (a filter outside the capabilities, or a
    /// query that needs a mip level the sampler was built without), [`Error::InvalidQuery`].
    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        self.check(filter, queries, out.len(), Some(out))?;
        let lattice = &self.lattice;
        // One instance per filter and kernel, so that the per-query code has no branch on
        // either. The sorted kernel's parallel tasks are its sort chunks.
        macro_rules! each_filter {
            ($kernel:ident, $chunk:expr) => {
                match filter {
                    Filter::Nearest => self.run_chunks($chunk, queries, out, |q, o| {
                        lattice.$kernel(Filter::Nearest, q, o)
                    }),
                    Filter::Linear => self.run_chunks($chunk, queries, out, |q, o| {
                        lattice.$kernel(Filter::Linear, q, o)
                    }),
                    Filter::Trilinear => self.run_chunks($chunk, queries, out, |q, o| {
                        lattice.$kernel(Filter::Trilinear, q, o)
                    }),
                }
            };
        }
        match self.mode {
            Mode::Exact => match self.kernel {
                Kernel::Grouped => each_filter!(sample_f32, CHUNK),
                Kernel::Pipelined => each_filter!(sample_f32_pipelined, CHUNK),
                Kernel::Sorted => each_filter!(sample_f32_sorted, crate::coherent::SORT_CHUNK),
            },
            Mode::Gold => self.run(queries, out, |q| lattice.sample_f64(filter, q).as_vec4()),
        }
        Ok(())
    }
}
