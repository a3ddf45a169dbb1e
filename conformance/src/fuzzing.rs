//! Hostile-input harnesses: the code the `cargo fuzz` targets in the workspace's `fuzz/`
//! folder run on every input, shared with the regression test that replays the inputs kept in
//! `fuzz/regressions/` (`conformance/tests/suite/fuzz_regressions.rs`), so that a crash found
//! by the fuzzer stays a test on machines without a nightly toolchain.
//!
//! Each harness takes raw bytes and panics only when the library breaks a contract:
//! - [`mesh_colors`]: bytes decoded with [`arbitrary`] into a [`MeshCase`] (faces, a vertex
//!   count, resolutions, colors, positions, edits, queries, a memory limit), then
//!   [`Topology`], [`MeshColors`] (zeros, vertex colors or a function of the position),
//!   [`MeshColors::set`], [`MipChain::try_build`], [`filter::sample`], [`filter::sample_f64`], the
//!   [`CpuSampler`] and, when asked, the [`TextureUnitSampler`] (the texture-unit model of the
//!   hardware path). Contracts: every call returns `Ok` or a typed error (no panic, no
//!   abort: sizes are checked against [`Limits`] before allocating), every `Ok` color is
//!   finite, and `CpuSampler` in [`Mode::Exact`] gives the bits of [`filter::sample`].
//! - [`obj_loader`]: bytes as an OBJ file through [`crate::obj::parse_obj_with`]. Contracts:
//!   `Ok` or an [`crate::obj::ObjError`] naming the file; an `Ok` mesh has faces, every index
//!   in range, no face repeating a vertex, finite positions, and the core accepts it
//!   ([`Topology`], and [`MeshColors::from_fn`] with [`crate::obj::procedural_color`]).
//! - [`file_reader`]: bytes as a `.meshcolors` file (as they are, and with their checksums
//!   recomputed, [`fix_checksums`]) through [`meshcolors::file::read`] and
//!   [`meshcolors::file::read_with_len`]. Contracts: both give `Ok` or both an error (a typed
//!   [`meshcolors::Error`], whose message renders); both `Ok` give the same file; a version
//!   1.0 file without ancillary sections is canonical: writing what was read gives the input's
//!   bytes back; its mip chain builds or is a typed error.
//!
//! The memory limit of a case is at most [`MAX_FUZZ_BYTES`] per structure, so a fuzzer's
//! memory limit (libFuzzer: 2 GiB) is only reached when a size check is missing.

use arbitrary::{Arbitrary, Unstructured};
use meshcolors::{
    Color, Filter, FilterSet, Limits, MeshColors, MipChain, Query, Requirements, Resolution,
    Sampler, TexelFormat, Topology, filter,
};
use meshcolors_cpu::{CpuSampler, Levels, Mode, TextureUnitConfig, TextureUnitSampler};

/// The largest [`Limits::max_bytes`] a case asks for: 16 MiB per structure.
pub const MAX_FUZZ_BYTES: u64 = 16 << 20;

/// At most this many queries are filtered per case, so that one input stays fast.
pub const MAX_QUERIES: usize = 64;

/// A count or index: mostly small (so that faces refer to vertices that exist), sometimes any
/// `u32`.
#[derive(Debug, Clone, Copy, Arbitrary)]
pub enum Number {
    /// `0..=255`.
    Small(u8),
    /// Any value.
    Any(u32),
}

impl Number {
    /// The value.
    pub fn get(self) -> u32 {
        match self {
            Number::Small(n) => u32::from(n),
            Number::Any(n) => n,
        }
    }
}

/// A resolution as a caller could give it.
#[derive(Debug, Clone, Copy, Arbitrary)]
pub enum ResolutionInput {
    /// Through [`Resolution::from_log2`].
    Log2(u8),
    /// Through [`Resolution::new`].
    Value(u32),
}

/// How the colors are made.
#[derive(Debug, Clone, Copy, Arbitrary)]
pub enum ColorSource {
    /// [`MeshColors::new`]: all zero.
    Zeros,
    /// [`MeshColors::from_vertex_colors`] with the case's colors.
    VertexColors,
    /// [`MeshColors::from_fn`] with the case's positions, colors picked by the sample site.
    Function,
}

/// One query as a caller could give it.
#[derive(Debug, Clone, Copy, Arbitrary)]
pub struct QueryInput {
    /// Index into [`Filter::ALL`] (mod 3).
    pub filter: u8,
    /// The face.
    pub face: Number,
    /// Barycentrics.
    pub bary: [f32; 3],
    /// Level of detail.
    pub lod: f32,
}

/// One [`MeshColors::set`] call.
#[derive(Debug, Clone, Copy, Arbitrary)]
pub struct Edit {
    /// The face.
    pub face: Number,
    /// Lattice index `i`.
    pub i: Number,
    /// Lattice index `j`.
    pub j: Number,
    /// The color.
    pub color: [f32; 4],
}

/// Everything [`mesh_colors`] feeds the public API.
#[derive(Debug, Clone, Arbitrary)]
pub struct MeshCase {
    /// The vertex count given to [`Topology::with_limits`].
    pub vertices: Number,
    /// The index buffer.
    pub faces: Vec<[Number; 3]>,
    /// Per-face resolutions, repeated (or cut) to the face count; none: every face at `R = 1`.
    pub resolutions: Vec<ResolutionInput>,
    /// How the colors are made.
    pub source: ColorSource,
    /// Colors, repeated to the vertex count for vertex colors (none: an empty slice).
    pub colors: Vec<[f32; 4]>,
    /// Positions, repeated to the vertex count (none: an empty slice).
    pub positions: Vec<[f32; 3]>,
    /// Colors set afterwards.
    pub edits: Vec<Edit>,
    /// Queries.
    pub queries: Vec<QueryInput>,
    /// [`Limits::max_bytes`], at most [`MAX_FUZZ_BYTES`].
    pub max_bytes: u32,
    /// Whether to build a [`TextureUnitSampler`] too, and with which texel format.
    pub texture_unit: Option<u8>,
}

/// Repeats (or cuts) `items` to `n` entries when `n` is moderate (at most 2^16); else, or when
/// `items` is empty, returns them as they are (a length mismatch the API must report).
fn repeat_to<T: Copy>(items: &[T], n: u32) -> Vec<T> {
    if items.is_empty() || n > 1 << 16 {
        return items.to_vec();
    }
    items.iter().copied().cycle().take(n as usize).collect()
}

fn assert_finite(what: &str, c: &[f32]) {
    assert!(
        c.iter().all(|x| x.is_finite()),
        "{what}: Ok with a non-finite color {c:?}"
    );
}

/// Runs one [`MeshCase`] decoded from `data` (see the [module docs](self)). Panics only on a
/// broken contract.
pub fn mesh_colors(data: &[u8]) {
    let Ok(case) = MeshCase::arbitrary_take_rest(Unstructured::new(data)) else {
        return;
    };
    run_mesh_case(&case);
}

/// [`mesh_colors`] on an already decoded case.
pub fn run_mesh_case(case: &MeshCase) {
    let limits = Limits {
        max_bytes: u64::from(case.max_bytes).min(MAX_FUZZ_BYTES),
    };
    let faces: Vec<[u32; 3]> = case.faces.iter().map(|f| f.map(Number::get)).collect();
    let vertices = case.vertices.get();
    let topo = match Topology::with_limits(&faces, vertices, limits) {
        Ok(t) => t,
        Err(e) => return drop(e.to_string()),
    };
    let mut resolutions = Vec::new();
    for r in &case.resolutions {
        let r = match *r {
            ResolutionInput::Log2(k) => Resolution::from_log2(k),
            ResolutionInput::Value(v) => Resolution::new(v),
        };
        match r {
            Ok(r) => resolutions.push(r),
            Err(e) => return drop(e.to_string()),
        }
    }
    // None given: every face at R = 1, so that most inputs get past this step.
    if resolutions.is_empty() {
        resolutions.push(Resolution::ONE);
    }
    let resolutions = repeat_to(&resolutions, topo.face_count());
    let colors: Vec<Color> = repeat_to(&case.colors, vertices)
        .into_iter()
        .map(Color::from_array)
        .collect();
    let made = match case.source {
        ColorSource::Zeros => MeshColors::new(topo, &resolutions),
        ColorSource::VertexColors => MeshColors::from_vertex_colors(topo, &resolutions, &colors),
        ColorSource::Function => {
            let positions: Vec<_> = repeat_to(&case.positions, vertices)
                .into_iter()
                .map(meshcolors::glam::Vec3::from_array)
                .collect();
            let palette = case.colors.clone();
            MeshColors::from_fn(topo, &resolutions, &positions, |s| {
                assert!(
                    s.position.is_finite(),
                    "from_fn: sample site of face {} has a non-finite position {:?}",
                    s.face,
                    s.position
                );
                if palette.is_empty() {
                    return Color::ONE;
                }
                let h = s
                    .face
                    .wrapping_mul(2_654_435_761)
                    .wrapping_add(s.bary.y.to_bits())
                    .wrapping_add(s.bary.z.to_bits().rotate_left(7));
                Color::from_array(palette[h as usize % palette.len()])
            })
        }
    };
    let mut mc = match made {
        Ok(mc) => mc,
        Err(e) => return drop(e.to_string()),
    };
    for e in &case.edits {
        let c = Color::from_array(e.color);
        let (f, i, j) = (e.face.get(), e.i.get(), e.j.get());
        if mc.set(f, i, j, c).is_ok() {
            let got = mc.get(f, i, j).expect("set succeeded, so get must");
            assert_eq!(
                got.to_array().map(f32::to_bits),
                c.to_array().map(f32::to_bits)
            );
        }
    }
    let chain = match MipChain::try_build(&mc) {
        Ok(chain) => chain,
        Err(e) => return drop(e.to_string()),
    };
    let topo = chain.topology();
    let max_resolution = (0..topo.face_count())
        .map(|f| chain.resolution(f))
        .max()
        .unwrap_or(Resolution::ONE);
    let requirements = Requirements {
        filters: FilterSet::ALL,
        mips: true,
        max_resolution,
        faces: topo.face_count(),
        values: [
            -meshcolors::limits::MAX_COLOR,
            meshcolors::limits::MAX_COLOR,
        ],
    };
    let mut cpu =
        CpuSampler::new(&chain, Levels::for_requirements(&requirements), Mode::Exact).ok();
    let mut unit = case.texture_unit.and_then(|f| {
        let mut config = TextureUnitConfig::default();
        config.layout.format = TexelFormat::ALL[f as usize % TexelFormat::ALL.len()];
        TextureUnitSampler::new(&chain, config).ok()
    });
    for q in case.queries.iter().take(MAX_QUERIES) {
        let f = Filter::ALL[q.filter as usize % 3];
        let query = Query::new(q.face.get(), q.bary, q.lod);
        let exact = filter::sample(&chain, f, &query);
        if let Ok(c) = exact {
            assert_finite("filter::sample", &c.to_array());
        }
        if let Ok(c) = filter::sample_f64(&chain, f, &query) {
            assert!(
                c.is_finite(),
                "filter::sample_f64: Ok with a non-finite color {c:?} for {query:?}"
            );
        }
        if let Some(cpu) = &mut cpu {
            let mut out = [Color::ZERO];
            let got = cpu.sample(f, &[query], &mut out).map(|()| out[0]);
            match (&exact, &got) {
                (Ok(a), Ok(b)) => assert_eq!(
                    a.to_array().map(f32::to_bits),
                    b.to_array().map(f32::to_bits),
                    "CpuSampler (exact) differs from filter::sample for {f:?} {query:?}"
                ),
                (Err(_), Err(_)) => {}
                _ => panic!(
                    "CpuSampler and filter::sample disagree on {f:?} {query:?}: {got:?} vs {exact:?}"
                ),
            }
        }
        if let Some(unit) = &mut unit {
            let mut out = [Color::ZERO];
            if unit.sample(f, &[query], &mut out).is_ok() {
                assert_finite("TextureUnitSampler", &out[0].to_array());
            }
        }
    }
}

/// Runs the OBJ loader on `data` (see the [module docs](self)). Panics only on a broken
/// contract.
pub fn obj_loader(data: &[u8]) {
    let limits = Limits {
        max_bytes: MAX_FUZZ_BYTES,
    };
    let obj = match crate::obj::parse_obj_with("fuzz.obj", data, &limits) {
        Ok(obj) => obj,
        Err(e) => {
            assert_eq!(e.file, "fuzz.obj");
            assert!(e.to_string().starts_with("fuzz.obj"), "{e}");
            return;
        }
    };
    let mesh = &obj.mesh;
    let n = mesh.positions.len();
    assert!(!mesh.faces.is_empty(), "Ok without faces");
    assert!(
        mesh.positions.iter().all(|p| p.is_finite()),
        "non-finite position"
    );
    for (f, t) in mesh.faces.iter().enumerate() {
        assert!(
            t.iter().all(|&v| (v as usize) < n),
            "face {f} {t:?} out of range of {n}"
        );
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[2] != t[0],
            "face {f} {t:?} repeats a vertex"
        );
    }
    let mut used = vec![false; n];
    for t in &mesh.faces {
        for &v in t {
            used[v as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "a vertex no face uses was kept");
    let positions = crate::obj::normalized_positions(&mesh.positions);
    assert!(
        positions
            .iter()
            .all(|p| p.is_finite() && p.abs().max_element() <= 1.0 + 1e-6),
        "normalised positions outside [-1, 1]"
    );
    let topo = Topology::with_limits(&mesh.faces, n as u32, limits)
        .unwrap_or_else(|e| panic!("the core refuses a mesh the loader accepted: {e}"));
    let res = vec![Resolution::ONE; mesh.faces.len()];
    let colors = MeshColors::from_fn(topo, &res, &positions, |s| {
        crate::obj::procedural_color(s.position)
    });
    if let Err(e) = colors {
        panic!("the procedural colors of a loaded mesh are refused: {e}");
    }
}

/// `data` with every CRC-32 the format stores recomputed over the bytes it covers (as far as
/// the section table and the data reach), or `None` when there is no complete table. Random
/// mutations almost never keep a checksum right, so [`file_reader`] reads this copy too: it
/// takes the fuzzer past the checksums into the section parsers.
pub fn fix_checksums(data: &[u8]) -> Option<Vec<u8>> {
    use meshcolors::file::{ENTRY_BYTES, HEADER_BYTES, MAX_SECTIONS, crc32};
    let count = u32::from_le_bytes(data.get(12..16)?.try_into().ok()?);
    if count > MAX_SECTIONS {
        return None;
    }
    let table_end = (HEADER_BYTES + ENTRY_BYTES * u64::from(count)) as usize;
    let mut out = data.to_vec();
    let mut at = table_end.checked_add(4)?;
    for e in 0..count as usize {
        let entry = HEADER_BYTES as usize + ENTRY_BYTES as usize * e;
        let len = u64::from_le_bytes(out.get(entry + 8..entry + 16)?.try_into().ok()?);
        let end = (at as u64).saturating_add(len).min(out.len() as u64) as usize;
        let c = crc32(out.get(at.min(end)..end)?);
        out[entry + 4..entry + 8].copy_from_slice(&c.to_le_bytes());
        at = end;
    }
    let c = crc32(out.get(..table_end)?);
    out.get_mut(table_end..table_end + 4)?
        .copy_from_slice(&c.to_le_bytes());
    Some(out)
}

/// Runs the `.meshcolors` reader on `data`, and on `data` with its checksums recomputed
/// ([`fix_checksums`]), see the [module docs](self). Panics only on a broken contract.
pub fn file_reader(data: &[u8]) {
    read_file_case(data);
    if let Some(fixed) = fix_checksums(data)
        && fixed != data
    {
        read_file_case(&fixed);
    }
}

fn read_file_case(data: &[u8]) {
    use meshcolors::file::{self, WriteOptions};
    let limits = Limits {
        max_bytes: MAX_FUZZ_BYTES,
    };
    let streamed = file::read(data, &limits);
    let sized = file::read_with_len(data, data.len() as u64, &limits);
    let f = match (streamed, sized) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a, b, "read and read_with_len differ");
            a
        }
        (Err(a), Err(b)) => {
            drop((a.to_string(), b.to_string()));
            return;
        }
        (a, b) => panic!("read and read_with_len disagree: {a:?} vs {b:?}"),
    };
    if f.version == (1, 0) && f.skipped.is_empty() {
        let mut out = Vec::new();
        let options = WriteOptions {
            encoding: f.encoding,
            positions: f.positions.as_ref(),
            uvs: f.uvs.as_deref(),
        };
        file::write(&f.colors, &options, &mut out)
            .unwrap_or_else(|e| panic!("what was read cannot be written: {e}"));
        assert!(out == data, "rewriting a read file changes its bytes");
    }
    if let Err(e) = f.mips() {
        drop(e.to_string());
    }
}
