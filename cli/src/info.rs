//! `meshcolors info`: what a `.meshcolors` file holds.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use meshcolors::MeshColors;
use meshcolors::file::{MeshFile, Positions, SampleEncoding};
use serde::Serialize;

use crate::args::InfoArgs;
use crate::fail::{Failure, printable};
use crate::input;

/// Bytes of one color in memory (`MeshColors`, `MipChain`: four `f32`).
const COLOR_BYTES: u64 = 16;

/// Everything `info` reports (also its JSON, field for field).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct Info {
    /// The file, as given.
    pub(crate) file: String,
    /// Its size in bytes.
    pub(crate) file_bytes: u64,
    /// `major.minor`.
    pub(crate) version: String,
    /// `f32`, `f16` or `srgb8`.
    pub(crate) encoding: &'static str,
    /// Bytes a sample takes in the file.
    pub(crate) sample_bytes: u64,
    /// Faces.
    pub(crate) faces: u32,
    /// Vertices (the topology's count, used or not).
    pub(crate) vertices: u32,
    /// Vertices no face uses (they hold no sample).
    pub(crate) unused_vertices: u32,
    /// Unique edges.
    pub(crate) edges: u32,
    /// Faces per resolution `R`, by increasing `R`.
    pub(crate) resolutions: Vec<ResolutionCount>,
    /// Samples stored (each shared sample once, at its element's finest level): what the file
    /// holds and `MeshColors` keeps.
    pub(crate) stored_samples: u64,
    /// Bytes of those samples in memory (16 each).
    pub(crate) stored_bytes: u64,
    /// The mip chain level by level (what a sampler reads; rebuilt on load).
    pub(crate) levels: Vec<Level>,
    /// Samples of the whole mip chain (the sum over `levels`).
    pub(crate) mip_samples: u64,
    /// Bytes of the whole mip chain's samples in memory (16 each).
    pub(crate) mip_bytes: u64,
    /// Per channel `r, g, b, a`, the lowest and highest stored value (linear).
    pub(crate) bounds: Bounds,
    /// `"f32"` or `"f64"` when the file stores vertex positions, else `null`.
    pub(crate) positions: Option<&'static str>,
    /// Whether the file stores per-corner UVs.
    pub(crate) uvs: bool,
    /// Ancillary sections the reader did not know and skipped, by kind.
    pub(crate) skipped_sections: Vec<String>,
}

/// One bar of the resolution histogram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct ResolutionCount {
    /// The resolution.
    pub(crate) r: u32,
    /// Faces at it.
    pub(crate) faces: u32,
}

/// One mip level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct Level {
    /// Absolute level `k` (resolution `2^k`).
    pub(crate) level: u8,
    /// `2^k`.
    pub(crate) r: u32,
    /// Faces with a level at `k` (finest level at least `k`).
    pub(crate) faces: u32,
    /// Samples at this level: every vertex, edge and face interior of level at least `k`,
    /// each shared sample once.
    pub(crate) samples: u64,
    /// Their bytes in memory (16 each).
    pub(crate) bytes: u64,
}

/// Per-channel value bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct Bounds {
    /// Lowest value per channel `[r, g, b, a]`.
    pub(crate) min: [f32; 4],
    /// Highest value per channel `[r, g, b, a]`.
    pub(crate) max: [f32; 4],
}

/// The encoding's name on the command line.
pub(crate) fn encoding_name(e: SampleEncoding) -> &'static str {
    match e {
        SampleEncoding::F32 => "f32",
        SampleEncoding::F16 => "f16",
        SampleEncoding::Srgb8 => "srgb8",
    }
}

/// Runs `info`.
pub(crate) fn run(a: &InfoArgs) -> Result<(), Failure> {
    let file = input::load_file(&a.file)?;
    let bytes = std::fs::metadata(&a.file)
        .map_err(|e| Failure::input(&a.file, e))?
        .len();
    let info = describe(&a.file, bytes, &file);
    if a.json {
        let s = serde_json::to_string_pretty(&info)
            .map_err(|e| Failure::input(&a.file, format!("JSON: {e}")))?;
        println!("{s}");
    } else {
        print!("{}", text(&info));
    }
    Ok(())
}

/// The report of `file`, read from `path` (`bytes` long).
pub(crate) fn describe(path: &Path, bytes: u64, file: &MeshFile) -> Info {
    let colors = &file.colors;
    let topo = colors.topology();
    let nf = topo.face_count();
    let face_k: Vec<u8> = (0..nf).map(|f| colors.resolution(f).log2()).collect();
    let edge_k: Vec<u8> = (0..topo.edge_count())
        .map(|e| colors.edge_resolution(e).log2())
        .collect();
    // A vertex's level is the smallest of its faces' (the edge rule); unused: none.
    let mut vertex_k: Vec<Option<u8>> = vec![None; topo.vertex_count() as usize];
    for (f, &k) in face_k.iter().enumerate() {
        for v in topo.face(f as u32) {
            let slot = &mut vertex_k[v as usize];
            *slot = Some(slot.map_or(k, |old| old.min(k)));
        }
    }
    let mut histogram = BTreeMap::<u32, u32>::new();
    for &k in &face_k {
        *histogram.entry(1u32 << k).or_default() += 1;
    }
    let max_k = face_k.iter().copied().max().unwrap_or(0);
    let levels: Vec<Level> = (0..=max_k)
        .map(|k| {
            let r = 1u64 << k;
            let vertices = vertex_k
                .iter()
                .filter(|v| v.is_some_and(|x| x >= k))
                .count() as u64;
            let edges = edge_k.iter().filter(|&&x| x >= k).count() as u64;
            let faces = face_k.iter().filter(|&&x| x >= k).count() as u64;
            // Interior points of a face at resolution r: (r - 1)(r - 2) / 2 (none for r <= 2).
            let interior = (r.saturating_sub(1) * r.saturating_sub(2)) / 2;
            let samples = vertices + edges * (r - 1) + faces * interior;
            Level {
                level: k,
                r: r as u32,
                faces: faces as u32,
                samples,
                bytes: samples * COLOR_BYTES,
            }
        })
        .collect();
    let mip_samples = levels.iter().map(|l| l.samples).sum();
    Info {
        file: path.display().to_string(),
        file_bytes: bytes,
        version: format!("{}.{}", file.version.0, file.version.1),
        encoding: encoding_name(file.encoding),
        sample_bytes: file.encoding.sample_bytes(),
        faces: nf,
        vertices: topo.vertex_count(),
        unused_vertices: vertex_k.iter().filter(|v| v.is_none()).count() as u32,
        edges: topo.edge_count(),
        resolutions: histogram
            .into_iter()
            .map(|(r, faces)| ResolutionCount { r, faces })
            .collect(),
        stored_samples: colors.stored_samples(),
        stored_bytes: colors.stored_samples() * COLOR_BYTES,
        levels,
        mip_samples,
        mip_bytes: mip_samples * COLOR_BYTES,
        bounds: bounds(colors),
        positions: file.positions.as_ref().map(|p| match p {
            Positions::F32(_) => "f32",
            Positions::F64(_) => "f64",
        }),
        uvs: file.uvs.is_some(),
        skipped_sections: file
            .skipped
            .iter()
            .map(|k| String::from_utf8_lossy(k).into_owned())
            .collect(),
    }
}

/// The per-channel bounds of the stored samples.
///
/// Every stored sample is read exactly once per face that stores it at the face's own
/// resolution: vertices and interior points of every face, and the points on a face's edge
/// only when the edge is stored at the face's resolution (a finer face reads a coarser edge's
/// points as interpolations, which are not stored and could differ from the stored values
/// by a rounding). Every edge is stored at the resolution of one of its faces, so every
/// stored sample is seen.
pub(crate) fn bounds(colors: &MeshColors) -> Bounds {
    let topo = colors.topology();
    let mut min = [f32::INFINITY; 4];
    let mut max = [f32::NEG_INFINITY; 4];
    for f in 0..topo.face_count() {
        let r = colors.resolution(f).get();
        let fe = topo.face_edges(f);
        // Local edge l runs v_l -> v_(l+1): 0 is j = 0, 1 is i + j = R, 2 is i = 0.
        let stored_edge = fe.map(|e| colors.edge_resolution(e.edge).get() == r);
        for j in 0..=r {
            for i in 0..=r - j {
                let corner = (i == 0 && j == 0) || i == r || j == r;
                let on_edge = if corner {
                    None
                } else if j == 0 {
                    Some(0)
                } else if i + j == r {
                    Some(1)
                } else if i == 0 {
                    Some(2)
                } else {
                    None
                };
                if on_edge.is_some_and(|l| !stored_edge[l]) {
                    continue;
                }
                let Ok(c) = colors.get(f, i, j) else {
                    // (i, j) is on the face's lattice by construction.
                    continue;
                };
                for (n, x) in c.to_array().into_iter().enumerate() {
                    min[n] = min[n].min(x);
                    max[n] = max[n].max(x);
                }
            }
        }
    }
    Bounds { min, max }
}

/// The human-readable report. What the file or the command line provided (the path, the
/// skipped sections' kinds) is printed with its control characters escaped ([`printable`]),
/// as the JSON escapes them.
pub(crate) fn text(i: &Info) -> String {
    let mut s = String::new();
    let mut line = |label: &str, value: String| {
        let _ = writeln!(s, "{label:<18}{value}");
    };
    line(
        "file:",
        format!(
            "{} ({} bytes, version {})",
            printable(&i.file),
            i.file_bytes,
            i.version
        ),
    );
    line(
        "encoding:",
        format!("{} ({} bytes a sample)", i.encoding, i.sample_bytes),
    );
    line("faces:", i.faces.to_string());
    line(
        "vertices:",
        format!("{} ({} unused)", i.vertices, i.unused_vertices),
    );
    line("edges:", i.edges.to_string());
    line(
        "stored samples:",
        format!(
            "{} ({} bytes in memory, {} in the file)",
            i.stored_samples,
            i.stored_bytes,
            i.stored_samples * i.sample_bytes
        ),
    );
    let hist: Vec<String> = i
        .resolutions
        .iter()
        .map(|h| format!("R={}: {}", h.r, h.faces))
        .collect();
    line("faces by R:", hist.join(", "));
    line(
        "mip chain:",
        format!("{} samples, {} bytes in memory", i.mip_samples, i.mip_bytes),
    );
    for l in &i.levels {
        line(
            "",
            format!(
                "level {:>2} (R={:>4}): {:>10} samples {:>12} bytes ({} faces)",
                l.level, l.r, l.samples, l.bytes, l.faces
            ),
        );
    }
    let b = &i.bounds;
    let ch: Vec<String> = ["r", "g", "b", "a"]
        .iter()
        .enumerate()
        .map(|(n, name)| format!("{name} [{}, {}]", b.min[n], b.max[n]))
        .collect();
    line("bounds (linear):", ch.join("  "));
    line(
        "positions:",
        i.positions
            .map_or("not stored".into(), |p| format!("stored ({p})")),
    );
    line("uvs:", if i.uvs { "stored" } else { "not stored" }.into());
    line(
        "skipped sections:",
        if i.skipped_sections.is_empty() {
            "none".into()
        } else {
            // Four bytes from the file, anything but ASCII letters when hostile.
            i.skipped_sections
                .iter()
                .map(|k| printable(k))
                .collect::<Vec<_>>()
                .join(", ")
        },
    );
    s
}
