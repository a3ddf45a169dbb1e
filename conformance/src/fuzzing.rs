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
//! - [`gltf_import`]: bytes split into a glTF or GLB file and up to two side files
//!   ([`GltfCase`], whose docs give the framing), written into a scratch folder and imported
//!   with [`meshcolors_asset::import::load`], with [`meshcolors_asset::import::gltf::parse`]
//!   (with the folder, and without one) and [`import_options`]. Contracts: `Ok` or an
//!   [`ImportError`] naming the file; `load` and `parse` agree; an `Ok` asset keeps the
//!   [`Asset`] contract ([`check_asset`]); and no `Ok` import read a file outside the scratch
//!   folder (`/etc/passwd`, `../../x`, `file:` URIs): an import that is `Ok` with such a
//!   buffer or image URI must give the same asset with every string of the JSON that names
//!   a path outside pointing nowhere ([`escapes`]).
//! - [`image_import`]: bytes as an image file (`image.jpg` when they start with the JPEG
//!   marker `FF D8`, else `image.png`) that a fixed OBJ + MTL (`map_Kd`) and a fixed glTF
//!   refer to, both imported with [`import_options`]. Contracts: no panic, no abort; both
//!   imports are `Ok` (an image that cannot be decoded is a note) or both a limit error (an
//!   image that declares more texels than the options allow); an image that decodes is in
//!   both assets, the same, `width * height` texels within the limits; one that does not is
//!   named in a note.
//!
//! The memory limit of a case is at most [`MAX_FUZZ_BYTES`] per structure (an import's:
//! [`MAX_IMPORT_BYTES`] per array and file, [`MAX_FUZZ_TEXELS`] per image), so a fuzzer's
//! memory limit (libFuzzer: 2 GiB) is only reached when a size check is missing.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use arbitrary::{Arbitrary, Unstructured};
use meshcolors::{
    Color, Filter, FilterSet, Limits, MeshColors, MipChain, Query, Requirements, Resolution,
    Sampler, TexelFormat, Topology, filter,
};
use meshcolors_asset::import::{ImportError, ImportErrorKind};
use meshcolors_asset::{Asset, ImportOptions};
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

// ---------------------------------------------------------------------------------------------
// glTF / GLB and image import.

/// The [`Limits::max_bytes`] of [`import_options`]: 8 MiB per array and per file read (an
/// import holds several arrays at once, each up to this, and the sanitizer's quarantine keeps
/// freed memory for a while: the run stays well under a 512 MiB `-rss_limit_mb`).
pub const MAX_IMPORT_BYTES: u64 = 8 << 20;

/// The most texels an image may declare in [`import_options`]: 2^20 (1024 x 1024, 4 MiB as
/// RGBA8; its decode, up to 8 bytes a texel, fits [`MAX_IMPORT_BYTES`]).
pub const MAX_FUZZ_TEXELS: u64 = 1 << 20;

/// The options of [`gltf_import`] and [`image_import`]: [`ImportOptions::default`] (the
/// default file-access policy: the asset's folder only) with every array an import allocates,
/// every file it reads and the image decoder's allocations limited to [`MAX_IMPORT_BYTES`], and
/// images to [`MAX_FUZZ_TEXELS`] ([`ImportOptions::max_image_texels`]), so that no input can
/// legitimately exhaust a fuzzer's memory.
pub fn import_options() -> ImportOptions {
    ImportOptions {
        limits: Limits {
            max_bytes: MAX_IMPORT_BYTES,
        },
        max_image_texels: MAX_FUZZ_TEXELS,
        ..ImportOptions::default()
    }
}

/// One input of [`gltf_import`]: the main file and the side files written next to it.
///
/// # Framing
/// - byte 0, flags: bit 0 set: the main file is `model.glb` (else `model.gltf`; the content
///   decides how it is parsed, the name only which importer `load` picks); bit 1 set: a
///   `buffer.bin` chunk follows; bit 2 set: an image chunk follows; bit 3 set: the image is
///   `image.jpg` (else `image.png`). Other bits are ignored.
/// - For each chunk bit 1 and bit 2 announce, in that order: its length `n` as a little-endian
///   `u32`, then `n` bytes (fewer when the input ends first: what remains; no length at all
///   when fewer than 4 bytes remain: an empty file).
/// - Then the main file: every remaining byte.
///
/// An empty input is no case. [`GltfCase::encode`] writes the framing back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GltfCase {
    /// The main file is `model.glb` (else `model.gltf`).
    pub glb: bool,
    /// `buffer.bin`, if written.
    pub buffer: Option<Vec<u8>>,
    /// The image file, if written.
    pub image: Option<Vec<u8>>,
    /// The image is `image.jpg` (else `image.png`).
    pub jpeg_name: bool,
    /// The main file.
    pub main: Vec<u8>,
}

impl GltfCase {
    /// Splits `data` (see the [framing](GltfCase#framing)); `None` for an empty input.
    pub fn decode(data: &[u8]) -> Option<GltfCase> {
        let (&flags, mut rest) = data.split_first()?;
        let mut chunk = |present: bool| -> Option<Vec<u8>> {
            if !present {
                return None;
            }
            let Some((len, after)) = rest.split_first_chunk::<4>() else {
                rest = &[];
                return Some(Vec::new());
            };
            let n = (u32::from_le_bytes(*len) as usize).min(after.len());
            let (bytes, after) = after.split_at(n);
            rest = after;
            Some(bytes.to_vec())
        };
        let buffer = chunk(flags & 2 != 0);
        let image = chunk(flags & 4 != 0);
        Some(GltfCase {
            glb: flags & 1 != 0,
            buffer,
            image,
            jpeg_name: flags & 8 != 0,
            main: rest.to_vec(),
        })
    }

    /// The framed bytes of this case ([`GltfCase::decode`] gives it back).
    pub fn encode(&self) -> Vec<u8> {
        let flags = u8::from(self.glb)
            | u8::from(self.buffer.is_some()) << 1
            | u8::from(self.image.is_some()) << 2
            | u8::from(self.jpeg_name) << 3;
        let mut out = vec![flags];
        for chunk in [&self.buffer, &self.image].into_iter().flatten() {
            out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
            out.extend_from_slice(chunk);
        }
        out.extend_from_slice(&self.main);
        out
    }

    /// The main file's name.
    pub fn main_name(&self) -> &'static str {
        if self.glb { "model.glb" } else { "model.gltf" }
    }

    /// The image file's name.
    pub fn image_name(&self) -> &'static str {
        if self.jpeg_name {
            "image.jpg"
        } else {
            "image.png"
        }
    }
}

/// A scratch folder of this thread, removed when the thread ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

thread_local! {
    static SCRATCH: RefCell<HashMap<&'static str, Scratch>> = RefCell::new(HashMap::new());
}

/// Runs `f` with this thread's scratch folder for `tag`: made on first use (and `fresh`
/// called on it) under [`std::env::temp_dir`], `meshcolors-fuzz-<pid>-<tag>-<n>`, canonical
/// (so that a path outside it is told apart by its prefix), reused by later calls (one fuzzer
/// process runs millions of inputs), removed when the thread ends (a fuzzer's main thread
/// does not end: its folder stays until the temporary folder is cleaned).
fn with_scratch<R>(tag: &'static str, fresh: fn(&Path), f: impl FnOnce(&Path) -> R) -> R {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    SCRATCH.with(|cell| {
        let mut map = cell.borrow_mut();
        let scratch = map.entry(tag).or_insert_with(|| {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir()
                .join(format!("meshcolors-fuzz-{}-{tag}-{n}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir)
                .unwrap_or_else(|e| panic!("scratch folder {}: {e}", dir.display()));
            let dir = dir
                .canonicalize()
                .unwrap_or_else(|e| panic!("scratch folder {}: {e}", dir.display()));
            fresh(&dir);
            Scratch(dir)
        });
        f(&scratch.0)
    })
}

/// Removes everything in `dir`.
fn empty_dir(dir: &Path) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for e in entries.flatten() {
        let p = e.path();
        let removed = if p.is_dir() && !p.is_symlink() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
        removed.unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// An [`ImportError`] names the file it is about and says so first.
fn check_error(file: &str, e: &ImportError) {
    assert_eq!(e.file, file, "an error naming another file: {e}");
    let shown = e.to_string();
    assert!(shown.starts_with(file), "{shown}");
}

/// What a result is, briefly (an asset's `Debug` is too long for a message).
fn describe(r: &Result<Asset, ImportError>) -> String {
    match r {
        Ok(a) => format!(
            "Ok ({} positions, {} faces, {} images)",
            a.positions.len(),
            a.faces.len(),
            a.images.len()
        ),
        Err(e) => format!("Err ({e})"),
    }
}

/// Asserts the [`Asset`] contract: faces index positions and repeat no vertex, every position
/// is used and finite, per-face arrays have one entry per face, UVs and colors are finite,
/// materials and images are in range, each image holds `width * height` texels (within
/// the options' `max_image_texels` and limits), the summary counts the triangles, and the
/// core builds a [`Topology`] of it (or says it is over the options' limits).
pub fn check_asset(a: &Asset, options: &ImportOptions) {
    let limits = &options.limits;
    let n = a.positions.len();
    let name = &a.source;
    a.check_contract().unwrap_or_else(|e| panic!("{e}"));
    for img in &a.images {
        let texels = u64::from(img.width) * u64::from(img.height);
        assert!(
            texels <= options.max_image_texels && texels * 4 <= limits.max_bytes,
            "{name}: image {}: {}x{} texels are over the limits ({} texels, {} bytes)",
            img.name,
            img.width,
            img.height,
            options.max_image_texels,
            limits.max_bytes
        );
    }
    match meshcolors_asset::import::to_topology_with(a, *limits) {
        Ok(topo) => assert_eq!(topo.vertex_count() as usize, n, "{name}: topology"),
        Err(e @ meshcolors::Error::TooLarge { .. }) => drop(e.to_string()),
        Err(e) => panic!("{name}: the core refuses the import: {e}"),
    }
}

/// The JSON of a glTF main file: all of it, or a GLB's first chunk (the `gltf` crate reads
/// any content starting with `glTF` as GLB, whatever the file's name). `None` when a GLB's
/// first chunk does not fit.
fn gltf_json(main: &[u8]) -> Option<&[u8]> {
    if !main.starts_with(b"glTF") {
        return Some(main);
    }
    let len = u32::from_le_bytes(*main.get(12..)?.first_chunk::<4>()?) as usize;
    main.get(20..)?.get(..len)
}

/// `main` with its JSON replaced by `json`. For a GLB: the first chunk is replaced, padded
/// with spaces to the old length modulo 4 (so that later chunks stay aligned as they were),
/// and the header's length and the chunk's length are moved by as many bytes as the chunk
/// grew (so that a length that matched still matches, and one that did not is as wrong as it
/// was); all else is kept.
fn with_gltf_json(main: &[u8], json: &[u8]) -> Vec<u8> {
    if !main.starts_with(b"glTF") {
        return json.to_vec();
    }
    let old = gltf_json(main).map_or(0, <[u8]>::len);
    let mut chunk = json.to_vec();
    while chunk.len() % 4 != old % 4 {
        chunk.push(b' ');
    }
    let grown = (chunk.len() as u32).wrapping_sub(old as u32);
    let length = u32::from_le_bytes(main[8..12].try_into().expect("4 bytes"));
    let mut out = main[..8].to_vec();
    out.extend_from_slice(&length.wrapping_add(grown).to_le_bytes());
    out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
    out.extend_from_slice(&main[16..20]);
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&main[20 + old..]);
    out
}

/// `%XX` sequences decoded (lossily: a reader that cannot decode them reads nothing).
fn percent_decoded(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (b[i], hex) {
            (b'%', Some(x)) => {
                out.push(x);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Whether the buffer or image URI `uri`, taken by a reader of the canonical folder `dir` in
/// any of the ways a reader could take it (as written, percent-decoded, a `file:` URI's path,
/// `\` as `/`), names a file or folder that exists outside `dir`.
pub fn escapes(dir: &Path, uri: &str) -> bool {
    if uri.starts_with("data:") {
        return false;
    }
    let mut ways = vec![uri.to_string(), percent_decoded(uri)];
    for i in 0..ways.len() {
        let w = ways[i].clone();
        if let Some(path) = w
            .strip_prefix("file://")
            .or_else(|| w.strip_prefix("file:"))
        {
            ways.push(path.to_string());
        }
    }
    for i in 0..ways.len() {
        let w = ways[i].replace('\\', "/");
        ways.push(w);
    }
    ways.iter().any(|w| {
        dir.join(w)
            .canonicalize()
            .is_ok_and(|p| !p.starts_with(dir))
    })
}

/// The asset without what names files or strings of the JSON: its notes (which name the
/// files and why they were not read), material and image names.
fn without_names(a: &Asset) -> Asset {
    let mut a = a.clone();
    a.summary.notes.clear();
    a.materials.iter_mut().for_each(|m| m.name.clear());
    a.images.iter_mut().for_each(|i| i.name.clear());
    a
}

/// The value of the JSON string literal whose text (between the quotes) is `text`; `None` for
/// an escape a JSON reader would refuse, or text that is not UTF-8.
fn json_string(text: &[u8]) -> Option<String> {
    let text = std::str::from_utf8(text).ok()?;
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    let hex = |chars: &mut std::str::Chars<'_>| -> Option<u32> {
        let h: String = chars.by_ref().take(4).collect();
        if h.len() != 4 {
            return None;
        }
        u32::from_str_radix(&h, 16).ok()
    };
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        let e = match chars.next()? {
            '"' => '"',
            '\\' => '\\',
            '/' => '/',
            'b' => '\u{8}',
            'f' => '\u{c}',
            'n' => '\n',
            'r' => '\r',
            't' => '\t',
            'u' => {
                let hi = hex(&mut chars)?;
                let code = if (0xD800..0xDC00).contains(&hi) {
                    if chars.next()? != '\\' || chars.next()? != 'u' {
                        return None;
                    }
                    let lo = hex(&mut chars)?;
                    if !(0xDC00..0xE000).contains(&lo) {
                        return None;
                    }
                    0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                } else {
                    hi
                };
                char::from_u32(code)?
            }
            _ => return None,
        };
        out.push(e);
    }
    Some(out)
}

/// `json` (text a JSON reader accepted) with every string literal whose value [`escapes`]
/// `dir` replaced by `"not-here/<n>.missing"` (a path that does not exist), and the values
/// replaced. Every string is looked at, not only the `uri` of buffers and images: the text
/// is not parsed into a tree (no JSON value type reads exactly what the `gltf` crate's
/// reader does: invalid UTF-8 or out-of-range numbers in fields it skips), and another string
/// that happens to name a path outside (a name, an unknown field) changes nothing
/// [`without_names`] compares.
fn redirect_escapes(dir: &Path, json: &[u8]) -> (Vec<u8>, Vec<String>) {
    let mut out = Vec::with_capacity(json.len());
    let mut escaped = Vec::new();
    let mut i = 0;
    while i < json.len() {
        if json[i] != b'"' {
            out.push(json[i]);
            i += 1;
            continue;
        }
        let mut end = i + 1;
        while end < json.len() && json[end] != b'"' {
            end += if json[end] == b'\\' { 2 } else { 1 };
        }
        let end = end.min(json.len());
        let text = &json[i + 1..end];
        // Only a value with a separator, an escape, a percent sign or `..` can name a path
        // outside (the folder holds plain files only): the rest skips the file system.
        let maybe = text.iter().any(|&b| matches!(b, b'/' | b'\\' | b'%'))
            || text.windows(2).any(|w| w == b"..");
        match json_string(text) {
            Some(value) if maybe && escapes(dir, &value) => {
                out.extend_from_slice(format!("\"not-here/{}.missing\"", escaped.len()).as_bytes());
                escaped.push(value);
            }
            _ => out.extend_from_slice(&json[i..(end + 1).min(json.len())]),
        }
        i = end + 1;
    }
    (out, escaped)
}

/// For an `Ok` import `asset` of `main` (parsed as `file` in `dir`): every string of its JSON
/// that [`escapes`] `dir` (a buffer or image URI among them) is pointed at a file that does
/// not exist, and the import must give the same asset ([`without_names`]). If it does not,
/// the first import read a file outside the folder (a buffer it needed, or an image it
/// decoded).
fn check_no_escape(dir: &Path, file: &str, main: &[u8], asset: &Asset, options: &ImportOptions) {
    let Some(json) = gltf_json(main) else {
        panic!("{file}: Ok, but the GLB's JSON chunk does not fit");
    };
    let (json, escaped) = redirect_escapes(dir, json);
    if escaped.is_empty() {
        return;
    }
    let redirected = meshcolors_asset::import::gltf::parse(
        file,
        &with_gltf_json(main, &json),
        Some(dir),
        options,
    );
    let same = redirected
        .as_ref()
        .is_ok_and(|b| without_names(b) == without_names(asset));
    assert!(
        same,
        "{file}: the import read outside its folder {}: Ok with the strings {escaped:?}; with \
         them pointing nowhere: {}",
        dir.display(),
        describe(&redirected)
    );
}

/// Runs one [`GltfCase`] decoded from `data` (see the [module docs](self)). Panics only on a
/// broken contract.
pub fn gltf_import(data: &[u8]) {
    use meshcolors_asset::import::{self, gltf};
    let Some(case) = GltfCase::decode(data) else {
        return;
    };
    let options = import_options();
    with_scratch(
        "gltf",
        |_| {},
        |dir| {
            empty_dir(dir);
            let path = dir.join(case.main_name());
            write(&path, &case.main);
            if let Some(b) = &case.buffer {
                write(&dir.join("buffer.bin"), b);
            }
            if let Some(b) = &case.image {
                write(&dir.join(case.image_name()), b);
            }
            let file = path.display().to_string();
            let loaded = import::load(&path, &options);
            let parsed = gltf::parse(&file, &case.main, Some(dir), &options);
            match (&loaded, &parsed) {
                (Ok(a), Ok(b)) => assert!(a == b, "{file}: load and parse give different assets"),
                (Err(a), Err(b)) => {
                    check_error(&file, a);
                    check_error(&file, b);
                }
                _ => panic!(
                    "{file}: load gives {}, parse {}",
                    describe(&loaded),
                    describe(&parsed)
                ),
            }
            if let Ok(a) = &loaded {
                check_asset(a, &options);
                check_no_escape(dir, &file, &case.main, a, &options);
            }
            match gltf::parse("fuzz.gltf", &case.main, None, &options) {
                Ok(a) => check_asset(&a, &options),
                Err(e) => check_error("fuzz.gltf", &e),
            }
        },
    );
}

/// The OBJ of [`image_import`]: a unit quad, one triangle with material `png` (`map_Kd
/// image.png`), one with `jpg` (`map_Kd image.jpg`).
pub const IMAGE_OBJ: &str = "mtllib model.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl png
f 1/1 2/2 3/3
usemtl jpg
f 1/1 3/3 4/4
";

/// The MTL of [`IMAGE_OBJ`].
pub const IMAGE_MTL: &str = "newmtl png
Kd 1 1 1
map_Kd image.png
newmtl jpg
Kd 1 1 1
map_Kd image.jpg
";

/// The glTF of [`image_import`]: the quad of [`IMAGE_OBJ`] (positions, `TEXCOORD_0` and two
/// index accessors in a `data:` buffer), one primitive per triangle, with materials `png`
/// (image `image.png`) and `jpg` (`image.jpg`).
pub const IMAGE_GLTF: &str = r#"{"asset":{"version":"2.0"},
"buffers":[{"byteLength":94,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAgD8AAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAgD8AAIA/AAAAAAAAgD8AAAEAAgAAAAAAAgADAA=="}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":32},
 {"buffer":0,"byteOffset":80,"byteLength":6},{"buffer":0,"byteOffset":88,"byteLength":6}],
"accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
 {"bufferView":1,"componentType":5126,"count":4,"type":"VEC2"},
 {"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"},
 {"bufferView":3,"componentType":5123,"count":3,"type":"SCALAR"}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":2,"material":0},
 {"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":3,"material":1}]}],
"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0,
"materials":[{"name":"png","pbrMetallicRoughness":{"baseColorTexture":{"index":0}}},
 {"name":"jpg","pbrMetallicRoughness":{"baseColorTexture":{"index":1}}}],
"textures":[{"source":0},{"source":1}],
"images":[{"uri":"image.png"},{"uri":"image.jpg"}]}"#;

/// Runs the image decoding of the importers on `data` (see the [module docs](self)). Panics
/// only on a broken contract.
pub fn image_import(data: &[u8]) {
    let jpeg = data.starts_with(&[0xFF, 0xD8]);
    let (name, kind) = if jpeg {
        ("image.jpg", "jpg")
    } else {
        ("image.png", "png")
    };
    let options = import_options();
    let fresh = |dir: &Path| {
        write(&dir.join("model.obj"), IMAGE_OBJ.as_bytes());
        write(&dir.join("model.mtl"), IMAGE_MTL.as_bytes());
        write(&dir.join("model.gltf"), IMAGE_GLTF.as_bytes());
    };
    with_scratch("image", fresh, |dir| {
        for old in ["image.png", "image.jpg"] {
            match std::fs::remove_file(dir.join(old)) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    panic!("{}: {e}", dir.join(old).display())
                }
                _ => {}
            }
        }
        write(&dir.join(name), data);
        let mut decoded = Vec::new();
        for model in ["model.obj", "model.gltf"] {
            let path = dir.join(model);
            let a = match meshcolors_asset::import::load(&path, &options) {
                Ok(a) => a,
                // An image declaring more texels than the options allow (or needing more
                // memory to decode than the limits) fails the import; no other error may.
                Err(e) if matches!(e.kind, ImportErrorKind::Limit(_)) => {
                    decoded.push(Err(()));
                    continue;
                }
                Err(e) => panic!(
                    "{model}: an image that does not decode must be a note (or, too large, a \
                     limit error), not: {e}"
                ),
            };
            check_asset(&a, &options);
            assert_eq!(a.faces.len(), 2, "{model}: faces");
            assert!(a.images.len() <= 1, "{model}: {} images", a.images.len());
            for m in &a.materials {
                assert!(
                    m.base_color_texture.is_none() || m.name == kind,
                    "{model}: material {:?} has a texture, but only {name} exists",
                    m.name
                );
            }
            if a.images.is_empty() {
                assert!(
                    a.summary.notes.iter().any(|n| n.contains(name)),
                    "{model}: {name} was not decoded, and no note says so: {:?}",
                    a.summary.notes
                );
            }
            decoded.push(Ok(a
                .images
                .first()
                .map(|i| (i.width, i.height, i.texels.clone()))));
        }
        assert!(
            decoded[0] == decoded[1],
            "the OBJ and the glTF importer decode {name} differently: {:?} vs {:?}",
            decoded[0].as_ref().map(|d| d.as_ref().map(|d| (d.0, d.1))),
            decoded[1].as_ref().map(|d| d.as_ref().map(|d| (d.0, d.1)))
        );
    });
}
