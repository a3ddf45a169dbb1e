//! The CPU backend of mesh colors: the exact filtering of [`meshcolors::filter`], fast, in
//! parallel, and in `f64` as the gold reference every other backend is measured against.
//!
//! [`CpuSampler`] implements [`meshcolors::Sampler`] on the exact path ([`Path::Exact`]):
//!
//! - [`Mode::Exact`]: `f32`, **the same bits** as [`meshcolors::filter::sample`] for every
//!   query, every filter and every thread count.
//! - [`Mode::Gold`]: `f64` arithmetic on the stored `f32` colors, the same bits as
//!   [`meshcolors::filter::sample_f64`] (rounded once to `f32` by [`Sampler::sample`];
//!   [`CpuSampler::sample_f64`] returns the `f64` values, in either mode).
//!
//! [`texture_unit`] models the other path, [`Path::Hardware`]: the 2D texture layout read by
//! a texture unit with its fixed-point weights (see its module docs).
//!
//! # Usage
//! ```
//! use meshcolors::{Filter, FilterSet, MeshColors, MipChain, Query, Requirements, Resolution,
//!     Sampler, Topology, filter, glam::Vec4};
//! use meshcolors_cpu::{CpuSampler, Levels, Mode};
//!
//! let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4)?;
//! let res = [Resolution::new(8)?, Resolution::new(2)?];
//! let colors = MeshColors::from_vertex_colors(topo, &res, &[Vec4::X, Vec4::Y, Vec4::Z, Vec4::W])?;
//! let chain = MipChain::build(&colors);
//! // What these colors need, read off them (faces, largest R, value range); trilinear brings
//! // the coarser levels.
//! let req = Requirements::for_colors(&colors, FilterSet::ALL);
//! assert!(req.mips && req.faces == 2 && req.values == [0.0, 1.0]);
//! let mut sampler = CpuSampler::new(&chain, Levels::for_requirements(&req), Mode::Exact)?;
//! let queries = [Query::new(0, [0.5, 0.25, 0.25], 0.0), Query::new(1, [0.2, 0.3, 0.5], 1.3)];
//! let mut out = [Vec4::ZERO; 2];
//! sampler.sample(Filter::Trilinear, &queries, &mut out)?;
//! for (q, c) in queries.iter().zip(out) {
//!     let reference = filter::sample(&chain, Filter::Trilinear, q)?;
//!     assert_eq!(c.to_array().map(f32::to_bits), reference.to_array().map(f32::to_bits));
//! }
//! # Ok::<(), meshcolors::Error>(())
//! ```
//!
//! # Features
//! - `parallel` (default): [`Sampler::sample`] and [`CpuSampler::sample_f64`] split a batch
//!   into chunks of consecutive queries over rayon's current thread pool (choose the thread
//!   count with `rayon::ThreadPool::install`; [`CpuSampler::set_parallel`] turns it off).
//!   Each output depends only on its query, so the bits are the same for any thread count.
//!
//! # Contract and limits
//! - Errors, never panics, and always before any output is written: [`Error::OutputLength`],
//!   [`Error::InvalidQuery`] (the lowest bad index, as [`meshcolors::validate_batch`] reports
//!   it, also in parallel), and [`Error::Unsupported`] for a query whose `lod` needs a coarser
//!   level when the sampler was built without mip levels (`Requirements::mips == false`).
//! - Construction copies what the [`Requirements`] need: with `mips`, each face's levels
//!   `0..=log2 R`, `(r+1)(r+2)/2` colors each, about `(4/3) (R+1)(R+2)/2` colors per face;
//!   without, its finest level only. Against the shared storage (about `R^2 / 2` colors a
//!   face) that is 1.10x without mips and 1.53x with them at `R = 32`, 1.41x and 2.16x at
//!   `R = 8` (16 bytes a color), the price of a query that reads three neighbouring colors
//!   with no branch on vertex, edge or interior.
//!   [`CpuSampler::lattice_bytes`] reports it; an allocation that fails is [`Error::Backend`].
//! - Limits ([`CpuSampler::capabilities_for`]): every filter, HDR, resolutions up to
//!   [`Resolution::MAX`], `u32::MAX / 3` faces, no texel formats (colors are filtered as
//!   stored, in `f32`).
//!
//! # Current state
//! Complete for the exact path: nearest, linear and trilinear, `f32` and `f64`, sequential and
//! parallel. Bit-exactness with [`meshcolors::filter`] is tested for every filter on random
//! and adversarial queries (points on edges and vertices, unnormalised and negative weights,
//! mixed resolutions), and thread-count independence with pools of 1, 2 and 4 threads. The
//! speed against plain bilinear filtering of a 2D texture with as many texels as the mesh
//! stores is measured by the `sampling` criterion bench (`cargo bench -p meshcolors-cpu`;
//! 20 000 faces at `R = 32`, 2^20 random queries). Measured on a shared 2-core VM (load 5 to
//! 8, so absolute times vary by 2x between runs), per query against bilinear: linear at the
//! finest level 1.06x to 1.40x in the bench's paired interleaved rounds, 0.98x to 1.73x
//! between criterion medians; trilinear 1.7x to 2.3x (it reads two levels), and 0.6x to 0.7x
//! a plain trilinear texture lookup with the same lod distribution. Both sides are
//! memory-bound: a query's cost is its cache misses.
//!
//! # Kernels
//! [`Kernel`] picks how [`Mode::Exact`] walks a batch; every kernel gives the same bits (tested
//! query by query against the core on adversarial queries, for 1, 2 and 4 threads, at every
//! slice alignment and at resolutions up to 1024; the AVX2 and portable pipelined kernels are
//! also compared with the scalar one directly):
//! - [`Kernel::Pipelined`] (default): blocks of 8 queries. With AVX2 (detected at run time)
//!   every step is 8 lanes wide: the block's queries and face-table entries are gathered,
//!   level selection, `locate` and the tap selection are 8-lane compares and blends with the
//!   scalar code's IEEE operations in its order (no FMA), and two queries' colors are filtered
//!   in one 256-bit register. The taps of the block 6 blocks ahead are computed and their
//!   lines prefetched into L2 (`prefetcht1`), about 100 lines in flight. Its loads are
//!   unchecked, behind unsigned clamps that keep every index inside its face's block for any
//!   input. Without AVX2 a portable version runs (lane loops left to the compiler, prefetch
//!   into L1 two blocks ahead). See `pipeline.rs`.
//! - [`Kernel::Grouped`]: the scalar kernel, groups of 16 queries with every address of a
//!   group computed before its loads; kept as the benchmarks' baseline.
//!
//! With AVX2 a batch is also validated 8 queries at a time. Each color of the grouped kernel
//! is filtered with 4-wide SIMD (glam's `Vec4`). On Linux the lattice is advised for
//! transparent huge pages ([`CpuSampler::set_huge_pages`]), so that random queries rarely
//! miss the TLB.
//!
//! Measured by the `sampling` bench on Ptex's query stream (20 000 faces at `R = 32`, a 239
//! MiB lattice, random faces and points; paired interleaved rounds, three runs, on a shared
//! 2-core VM), one thread, the pipelined kernel has 2.8x to 2.9x the grouped kernel's
//! throughput for linear filtering at random lods, 2.5x to 2.8x at the finest level, 3.3x to
//! 3.6x for nearest and 2.8x to 3.1x for trilinear; it takes 0.3x to 0.4x the time of plain
//! 2D bilinear filtering of as many texels (the grouped kernel 0.85x to 1.1x), and trilinear
//! takes 1.5x to 1.6x the time of linear. Huge pages gain 1.3x to 1.5x, a stream sorted by
//! face 1.3x to 1.4x. Two threads: the other core was mostly busy with other builds (the
//! bench reports how many cores the pool got), so their speed-up there says little.
//!
//! What bounds it is the memory system, measured with `examples/kernel_profile.rs`: a miss
//! to memory takes 230 to 260 ns here, and one core fetches at best one random line every
//! 9.2 to 9.8 ns with `prefetcht1` far enough ahead (13 ns with `prefetcht0`: L1's fill
//! buffers; as slow again for a line read unprefetched beside a prefetched one: no free
//! neighbour line). A linear query at random lods reads 2.0 lattice lines (2.25 at the finest
//! level, 3.9 for trilinear, 1 for nearest; the layout's expectation, and cachegrind's L1
//! misses less the query stream and the face table), so at least 18.5 ns, against 11 ns of
//! arithmetic alone (74 instructions a query, 112 for trilinear: the same kernel on a
//! lattice that fits L2) and 20 to 22 ns measured. Trilinear reads two levels, twice the
//! lines: at the memory limit it takes about twice linear, and a bit-exact trilinear cannot
//! read fewer.
//!
//! [`Path::Exact`]: meshcolors::Path::Exact
//! [`Path::Hardware`]: meshcolors::Path::Hardware
//! [`Sampler::sample`]: meshcolors::Sampler::sample
//! [`Error::OutputLength`]: meshcolors::Error::OutputLength
//! [`Error::InvalidQuery`]: meshcolors::Error::InvalidQuery
//! [`Error::Unsupported`]: meshcolors::Error::Unsupported
//! [`Error::Backend`]: meshcolors::Error::Backend
//! [`Requirements`]: meshcolors::Requirements
//! [`Resolution::MAX`]: meshcolors::Resolution::MAX

mod camera;
mod coherent;
mod exact;
mod huge_pages;
mod pipeline;
mod prefetch;
pub mod raster;
pub mod render_split;
mod sampler;
pub mod texture_unit;

pub use camera::Camera;
pub use sampler::{CpuSampler, Kernel, Levels, Mode};
pub use texture_unit::{Fault, TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule};
