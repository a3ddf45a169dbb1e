//! The `.meshcolors` file format (`meshcolors::file`, feature `file`): the byte layout of
//! `docs/file-format.md` read back by an independent parser here, round trips (bit-exact in
//! `f32`, within the derived quantisation bound in `f16` and sRGB 8-bit), and every kind of bad
//! file (wrong magic, other major version, truncation at every byte, every single-byte change,
//! inconsistent sections, values the model refuses, sizes over the limits) refused with a
//! typed error.

mod common;

use common::{Rng, Split, grid, res};
use meshcolors::file::{
    self, MAGIC, MeshFile, Positions, SampleEncoding, WriteOptions, crc32, kind, srgb_decode,
};
use meshcolors::glam::{DVec3, Vec2, Vec3, Vec4};
use meshcolors::{Error, FileProblem, Limits, MeshColors, MipChain, Resolution, Topology};

// ---------------------------------------------------------------------------------------
// An independent reading of the specification.

/// A section as laid out: kind, CRC-32, payload.
type SpecSection = ([u8; 4], u32, Vec<u8>);

/// The sections of a file as the specification lays them out: `(kind, crc, payload)`,
/// checking the header, the table checksum and that the sections fill the file exactly.
fn parse_spec(b: &[u8]) -> (u16, u16, Vec<SpecSection>) {
    assert_eq!(&b[..8], b"\x89MCL\r\n\x1a\n");
    let major = u16::from_le_bytes([b[8], b[9]]);
    let minor = u16::from_le_bytes([b[10], b[11]]);
    let n = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    let table_end = 16 + 16 * n;
    let table_crc = u32::from_le_bytes(b[table_end..table_end + 4].try_into().unwrap());
    assert_eq!(crc32(&b[..table_end]), table_crc, "table checksum");
    let mut at = table_end + 4;
    let mut out = Vec::new();
    for e in 0..n {
        let t = &b[16 + 16 * e..32 + 16 * e];
        let k: [u8; 4] = t[..4].try_into().unwrap();
        let crc = u32::from_le_bytes(t[4..8].try_into().unwrap());
        let len = u64::from_le_bytes(t[8..16].try_into().unwrap()) as usize;
        let payload = b[at..at + len].to_vec();
        assert_eq!(crc32(&payload), crc, "section {e} checksum");
        out.push((k, crc, payload));
        at += len;
    }
    assert_eq!(at, b.len(), "the sections fill the file");
    (major, minor, out)
}

/// A file of these sections, with correct checksums: for building inconsistent files whose
/// checksums hold.
fn assemble(major: u16, minor: u16, sections: &[([u8; 4], Vec<u8>)]) -> Vec<u8> {
    let mut b = MAGIC.to_vec();
    b.extend_from_slice(&major.to_le_bytes());
    b.extend_from_slice(&minor.to_le_bytes());
    b.extend_from_slice(&(sections.len() as u32).to_le_bytes());
    for (k, p) in sections {
        b.extend_from_slice(k);
        b.extend_from_slice(&crc32(p).to_le_bytes());
        b.extend_from_slice(&(p.len() as u64).to_le_bytes());
    }
    let c = crc32(&b);
    b.extend_from_slice(&c.to_le_bytes());
    for (_, p) in sections {
        b.extend_from_slice(p);
    }
    b
}

/// The stored samples in the specification's order, read through the public API only:
/// used vertices by id; edges (unordered vertex pairs of faces) sorted by `(lo, hi)`, each
/// from `lo` to `hi` at its resolution (the smallest of its faces'); face interiors row by
/// row (`j` outer, `i` inner). Each with a `(face, i, j)` that reads it.
fn spec_order(mc: &MeshColors) -> Vec<(u32, u32, u32)> {
    let topo = mc.topology();
    let faces = topo.faces();
    let mut out = Vec::new();
    for v in 0..topo.vertex_count() {
        // The face that reads the vertex at its own level: the vertex's resolution.
        let around: Vec<u32> = (0..faces.len() as u32)
            .filter(|&f| faces[f as usize].contains(&v))
            .collect();
        let Some(&f) = around.iter().min_by_key(|&&f| mc.resolution(f)) else {
            continue;
        };
        let r = mc.resolution(f).get();
        let c = faces[f as usize].iter().position(|&x| x == v).unwrap();
        out.push((
            f,
            [(0, 0), (r, 0), (0, r)][c].0,
            [(0, 0), (r, 0), (0, r)][c].1,
        ));
    }
    let mut edges: Vec<[u32; 2]> = faces
        .iter()
        .flat_map(|t| (0..3).map(move |l| [t[l].min(t[(l + 1) % 3]), t[l].max(t[(l + 1) % 3])]))
        .collect();
    edges.sort();
    edges.dedup();
    for [lo, hi] in edges {
        let f = (0..faces.len() as u32)
            .filter(|&f| faces[f as usize].contains(&lo) && faces[f as usize].contains(&hi))
            .min_by_key(|&f| mc.resolution(f))
            .unwrap();
        let r = mc.resolution(f).get();
        let t = faces[f as usize];
        let (a, b) = (
            t.iter().position(|&x| x == lo).unwrap(),
            t.iter().position(|&x| x == hi).unwrap(),
        );
        for q in 1..r {
            // Barycentric weights: lo (r - q)/r, hi q/r; (i, j) are the weights of v1, v2.
            let mut w = [0u32; 3];
            w[a] = r - q;
            w[b] = q;
            out.push((f, w[1], w[2]));
        }
    }
    for f in 0..faces.len() as u32 {
        let r = mc.resolution(f).get();
        for j in 1..r {
            for i in 1..r - j {
                out.push((f, i, j));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// Scenes.

/// A grid with mixed resolutions (edges stored coarser than one of their faces), an unused
/// vertex, and colors from `color`.
fn scene(n: u32, choices: &[u32], seed: u64, color: impl Fn(&mut Rng) -> Vec4) -> MeshColors {
    let (faces, nv, mut positions) = grid(n, Split::Mixed);
    positions.push(Vec3::new(9.0, 9.0, 9.0));
    let mut rng = Rng(seed);
    let rs: Vec<Resolution> = (0..faces.len())
        .map(|_| res(choices[rng.below(choices.len() as u32) as usize]))
        .collect();
    let topo = Topology::from_triangles(&faces, nv + 1).unwrap();
    MeshColors::from_fn(topo, &rs, &positions, |_| color(&mut rng)).unwrap()
}

fn hdr(rng: &mut Rng) -> Vec4 {
    // Magnitudes from 2^-30 to 2^15 (f16's subnormals, normals and near its top), signed.
    let mut c = [0.0f32; 4];
    for x in &mut c {
        let e = rng.below(46) as i32 - 30;
        let m = 1.0 + rng.unit();
        let s = if rng.below(2) == 0 { 1.0 } else { -1.0 };
        *x = s * m * 2f32.powi(e);
    }
    Vec4::from_array(c)
}

fn ldr(rng: &mut Rng) -> Vec4 {
    let mut c = rng.color();
    // The ends of the range, exactly.
    if rng.below(8) == 0 {
        c.x = 0.0;
        c.w = 1.0;
    }
    c
}

fn write_vec(mc: &MeshColors, o: &WriteOptions<'_>) -> Vec<u8> {
    let mut b = Vec::new();
    let n = file::write(mc, o, &mut b).unwrap();
    assert_eq!(n, b.len() as u64);
    b
}

fn read_ok(b: &[u8]) -> MeshFile {
    let a = file::read(b, &Limits::DEFAULT).unwrap();
    let c = file::read_with_len(b, b.len() as u64, &Limits::DEFAULT).unwrap();
    assert_eq!(a, c);
    a
}

/// The file error of `r`, or a panic naming what came instead.
fn file_err(r: Result<MeshFile, Error>) -> (&'static str, u64, FileProblem) {
    match r {
        Err(Error::File {
            section,
            offset,
            problem,
        }) => (section, offset, problem),
        other => panic!("expected a file error, got {other:?}"),
    }
}

/// Both readers' error on `b` (the same problem from both, sizes aside).
fn both_err(b: &[u8]) -> (&'static str, u64, FileProblem) {
    let a = file_err(file::read(b, &Limits::DEFAULT));
    let _ = file_err(file::read_with_len(b, b.len() as u64, &Limits::DEFAULT));
    a
}

fn bits(c: Vec4) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

// ---------------------------------------------------------------------------------------
// Layout and round trips.

#[test]
fn the_bytes_follow_the_specification() {
    let mc = scene(3, &[1, 2, 4, 8], 1, hdr);
    let positions = Positions::F32(
        (0..mc.topology().vertex_count())
            .map(|v| Vec3::new(v as f32, 0.5, -1.0))
            .collect(),
    );
    let uvs: Vec<[Vec2; 3]> = (0..mc.topology().face_count())
        .map(|f| [Vec2::new(f as f32, 0.0), Vec2::ONE, Vec2::new(0.25, 0.75)])
        .collect();
    let b = write_vec(
        &mc,
        &WriteOptions {
            encoding: SampleEncoding::F32,
            positions: Some(&positions),
            uvs: Some(&uvs),
        },
    );
    let (major, minor, s) = parse_spec(&b);
    assert_eq!((major, minor), (1, 0));
    let kinds: Vec<_> = s.iter().map(|x| x.0).collect();
    assert_eq!(kinds, [*b"TOPO", *b"RESL", *b"SMPL", *b"POSN", *b"UVCO"]);
    let topo = mc.topology();
    let u32s = |p: &[u8]| -> Vec<u32> {
        p.chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    // Topology: vertex count, face count, the index buffer.
    let t = u32s(&s[0].2);
    assert_eq!((t[0], t[1]), (topo.vertex_count(), topo.face_count()));
    assert_eq!(
        t[2..],
        *topo.faces().iter().flatten().copied().collect::<Vec<_>>()
    );
    // Resolutions: count, then one exponent byte per face.
    assert_eq!(u32s(&s[1].2[..4])[0], topo.face_count());
    for f in 0..topo.face_count() {
        assert_eq!(s[1].2[4 + f as usize], mc.resolution(f).log2());
    }
    // Samples: encoding 0, reserved 0, count, then the spec's order, bit for bit.
    let p = &s[2].2;
    assert_eq!(u32s(&p[..8]), [0, 0]);
    let order = spec_order(&mc);
    assert_eq!(
        u64::from_le_bytes(p[8..16].try_into().unwrap()),
        mc.stored_samples()
    );
    assert_eq!(order.len() as u64, mc.stored_samples());
    for (n, &(f, i, j)) in order.iter().enumerate() {
        let raw = u32s(&p[16 + 16 * n..32 + 16 * n]);
        assert_eq!(
            raw,
            bits(mc.get(f, i, j).unwrap()),
            "sample {n}: ({f}, {i}, {j})"
        );
    }
    // Positions: precision 0, count, xyz; UVs: count, (u, v) per corner.
    let q = &s[3].2;
    assert_eq!(u32s(&q[..8]), [0, topo.vertex_count()]);
    assert_eq!(
        f32::from_le_bytes(q[8 + 12 * 3..12 + 12 * 3].try_into().unwrap()),
        3.0
    );
    let u = &s[4].2;
    assert_eq!(u32s(&u[..4])[0], topo.face_count());
    assert_eq!(
        f32::from_le_bytes(u[4 + 24 * 5..8 + 24 * 5].try_into().unwrap()),
        5.0
    );
    assert_eq!(
        f32::from_le_bytes(u[4 + 20..4 + 24].try_into().unwrap()),
        0.75
    );
}

#[test]
fn f32_round_trips_bit_exact_with_positions_uvs_and_mips() {
    for (seed, choices) in [
        (2u64, &[1u32, 2, 4, 8, 16][..]),
        (3, &[1][..]),
        (4, &[32][..]),
    ] {
        let mc = scene(4, choices, seed, hdr);
        let nv = mc.topology().vertex_count();
        let p32 = Positions::F32((0..nv).map(|v| Vec3::splat(v as f32 * 0.1)).collect());
        let p64 = Positions::F64(
            (0..nv)
                .map(|v| DVec3::new(1e6 + v as f64 * 1e-9, -0.0, f64::MIN_POSITIVE))
                .collect(),
        );
        let uvs: Vec<[Vec2; 3]> = (0..mc.topology().face_count())
            .map(|f| [Vec2::new(f as f32 / 7.0, -0.0), Vec2::X, Vec2::Y])
            .collect();
        for positions in [None, Some(&p32), Some(&p64)] {
            let o = WriteOptions {
                encoding: SampleEncoding::F32,
                positions,
                uvs: Some(&uvs),
            };
            let back = read_ok(&write_vec(&mc, &o));
            assert_eq!(back.encoding, SampleEncoding::F32);
            assert_eq!(back.version, (1, 0));
            assert!(back.skipped.is_empty());
            for (f, i, j) in spec_order(&mc) {
                assert_eq!(
                    bits(back.colors.get(f, i, j).unwrap()),
                    bits(mc.get(f, i, j).unwrap())
                );
            }
            assert_eq!(back.colors, mc);
            assert_eq!(back.positions.as_ref(), positions);
            // -0.0 kept: compare bits.
            let ub: Vec<u32> = back
                .uvs
                .as_ref()
                .unwrap()
                .iter()
                .flatten()
                .map(|v| v.y.to_bits())
                .collect();
            let ua: Vec<u32> = uvs.iter().flatten().map(|v| v.y.to_bits()).collect();
            assert_eq!(ub, ua);
            assert_eq!(back.mips().unwrap(), MipChain::try_build(&mc).unwrap());
        }
    }
}

#[test]
fn f16_round_trip_is_within_half_an_ulp() {
    let mc = scene(4, &[1, 2, 4, 8, 16], 5, hdr);
    let back = read_ok(&write_vec(
        &mc,
        &WriteOptions {
            encoding: SampleEncoding::F16,
            ..Default::default()
        },
    ));
    assert_eq!(back.encoding, SampleEncoding::F16);
    // Round to nearest: half the spacing of the binade, 2^(e - 11) <= 2^-11 |x| for a normal
    // half (|x| >= 2^-14); half the subnormal spacing, 2^-25, below.
    let (mut worst_ratio, mut worst_rel, mut n) = (0.0f64, 0.0f64, 0);
    for (f, i, j) in spec_order(&mc) {
        let (a, b) = (mc.get(f, i, j).unwrap(), back.colors.get(f, i, j).unwrap());
        for (x, y) in a.to_array().into_iter().zip(b.to_array()) {
            let (x, y) = (f64::from(x), f64::from(y));
            let bound = (x.abs() * 2f64.powi(-11)).max(2f64.powi(-25));
            let e = (x - y).abs();
            assert!(e <= bound, "{x} -> {y}: error {e} > {bound}");
            worst_ratio = worst_ratio.max(e / bound);
            if x.abs() >= 2f64.powi(-14) {
                worst_rel = worst_rel.max(e / x.abs());
            }
            n += 1;
        }
    }
    println!(
        "f16: {n} channels, worst error / bound {worst_ratio:.4}, worst relative {worst_rel:.3e} (bound 4.883e-4)"
    );
    // Random values hit the bound closely somewhere: the measure is meaningful.
    assert!(worst_ratio > 0.5, "{worst_ratio}");
}

/// The linear value of sRGB value `s` (IEC 61966-2-1), std's `powf` in `f64`: independent of
/// the library's `libm` curve.
fn eotf(s: f64) -> f64 {
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn srgb8_round_trip_is_within_half_a_code_step_through_the_curve() {
    let mc = scene(4, &[1, 2, 4, 8, 16], 6, ldr);
    let back = read_ok(&write_vec(
        &mc,
        &WriteOptions {
            encoding: SampleEncoding::Srgb8,
            ..Default::default()
        },
    ));
    assert_eq!(back.encoding, SampleEncoding::Srgb8);
    // A value coded k lies between eotf((k - 1/2) / 255) and eotf((k + 1/2) / 255), so it is
    // within the larger half step around eotf(k / 255). Slack: the decoded value is rounded
    // to f32 once (at most 2^-25 below 1), and the f64 curves differ by far less than 2^-40.
    let slack = 2f64.powi(-25) + 2f64.powi(-40);
    let half_step = |k: f64| -> f64 {
        let c = eotf(k / 255.0);
        let up = if k < 255.0 {
            eotf((k + 0.5) / 255.0) - c
        } else {
            0.0
        };
        let down = if k > 0.0 {
            c - eotf((k - 0.5) / 255.0)
        } else {
            0.0
        };
        up.max(down)
    };
    let (mut worst_color, mut worst_alpha, mut worst_ratio) = (0.0f64, 0.0f64, 0.0f64);
    for (f, i, j) in spec_order(&mc) {
        let (a, b) = (mc.get(f, i, j).unwrap(), back.colors.get(f, i, j).unwrap());
        for ch in 0..3 {
            let (x, y) = (f64::from(a[ch]), f64::from(b[ch]));
            // The code the reader decoded: its value is one of the 256 table entries.
            let k = (0..=255u8).find(|&k| srgb_decode(k) == b[ch]).unwrap();
            assert!((f64::from(srgb_decode(k)) - eotf(f64::from(k) / 255.0)).abs() <= slack);
            let bound = half_step(f64::from(k)) + slack;
            let e = (x - y).abs();
            assert!(e <= bound, "{x} -> code {k} = {y}: error {e} > {bound}");
            worst_color = worst_color.max(e);
            worst_ratio = worst_ratio.max(e / bound);
        }
        // Alpha is linear: half a step of 1/255, plus the f32 rounding of k / 255.
        let (x, y) = (f64::from(a.w), f64::from(b.w));
        let e = (x - y).abs();
        assert!(e <= 0.5 / 255.0 + 2f64.powi(-25), "alpha {x} -> {y}");
        worst_alpha = worst_alpha.max(e);
    }
    println!(
        "sRGB8: worst color error {worst_color:.3e} ({worst_ratio:.4} of its code's bound; the largest half step is {:.3e}), worst alpha error {worst_alpha:.3e} (bound {:.3e})",
        half_step(255.0),
        0.5 / 255.0
    );
    assert!(worst_ratio > 0.5, "{worst_ratio}");
}

#[test]
fn save_and_load_through_the_file_system() {
    let mc = scene(2, &[2, 4], 7, ldr);
    let path =
        std::env::temp_dir().join(format!("meshcolors-test-{}.meshcolors", std::process::id()));
    let n = file::save(&path, &mc, &WriteOptions::default()).unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().len(), n);
    let back = file::load(&path, &Limits::DEFAULT).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(back.colors, mc);
    let missing = file_err(file::load(path, &Limits::DEFAULT));
    assert!(
        matches!(missing, ("header", 0, FileProblem::Io(_))),
        "{missing:?}"
    );
}

#[test]
fn values_an_encoding_cannot_hold_are_refused_with_nothing_written() {
    let mut mc = scene(1, &[2], 8, ldr);
    mc.set(0, 1, 0, Vec4::new(0.5, 70000.0, 0.0, 1.0)).unwrap();
    let mut b = Vec::new();
    let e = file::write(
        &mc,
        &WriteOptions {
            encoding: SampleEncoding::F16,
            ..Default::default()
        },
        &mut b,
    );
    assert!(
        matches!(e, Err(Error::ValueOutOfRange { value, .. }) if value == 70000.0),
        "{e:?}"
    );
    assert!(b.is_empty());
    // 65519 rounds to 65504, the largest half: kept.
    mc.set(0, 1, 0, Vec4::new(0.5, 65519.0, 0.0, 1.0)).unwrap();
    let o16 = WriteOptions {
        encoding: SampleEncoding::F16,
        ..Default::default()
    };
    let back = read_ok(&write_vec(&mc, &o16));
    assert_eq!(back.colors.get(0, 1, 0).unwrap().y, 65504.0);
    for bad in [1.0 + f32::EPSILON, -1e-30] {
        mc.set(0, 1, 0, Vec4::new(0.5, bad, 0.0, 1.0)).unwrap();
        let e = file::write(
            &mc,
            &WriteOptions {
                encoding: SampleEncoding::Srgb8,
                ..Default::default()
            },
            &mut b,
        );
        assert!(
            matches!(e, Err(Error::ValueOutOfRange { value, .. }) if value == f64::from(bad)),
            "{e:?}"
        );
        assert!(b.is_empty());
    }
    let nv = mc.topology().vertex_count() as usize;
    let short = Positions::F32(vec![Vec3::ZERO; nv - 1]);
    let e = file::write(
        &mc,
        &WriteOptions {
            positions: Some(&short),
            ..Default::default()
        },
        &mut b,
    );
    assert!(
        matches!(
            e,
            Err(Error::LengthMismatch {
                what: "vertex positions",
                ..
            })
        ),
        "{e:?}"
    );
    let mut nan = vec![DVec3::ZERO; nv];
    nan[2].y = f64::NAN;
    let nan = Positions::F64(nan);
    let e = file::write(
        &mc,
        &WriteOptions {
            positions: Some(&nan),
            ..Default::default()
        },
        &mut b,
    );
    assert!(matches!(e, Err(Error::NonFinite { index: 2, .. })), "{e:?}");
    let uvs = vec![[Vec2::ZERO, Vec2::INFINITY, Vec2::ZERO]; mc.topology().face_count() as usize];
    let e = file::write(
        &mc,
        &WriteOptions {
            uvs: Some(&uvs),
            ..Default::default()
        },
        &mut b,
    );
    assert!(matches!(e, Err(Error::NonFinite { index: 0, .. })), "{e:?}");
    assert!(b.is_empty());
}

// ---------------------------------------------------------------------------------------
// Bad files.

/// A small file with every section: two faces, R = 4 and 2, positions and UVs.
fn small() -> (MeshColors, Vec<u8>) {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let mc = MeshColors::from_vertex_colors(
        topo,
        &[res(4), res(2)],
        &[Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::Y, Vec4::Z, Vec4::ONE],
    )
    .unwrap();
    let p = Positions::F32(vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE]);
    let uvs = [
        [Vec2::ZERO, Vec2::X, Vec2::Y],
        [Vec2::Y, Vec2::X, Vec2::ONE],
    ];
    let b = write_vec(
        &mc,
        &WriteOptions {
            encoding: SampleEncoding::F32,
            positions: Some(&p),
            uvs: Some(&uvs),
        },
    );
    (mc, b)
}

/// The sections of the small file, to edit and reassemble.
fn small_sections() -> Vec<([u8; 4], Vec<u8>)> {
    let (_, b) = small();
    parse_spec(&b)
        .2
        .into_iter()
        .map(|(k, _, p)| (k, p))
        .collect()
}

#[test]
fn the_small_file_reads_back() {
    let (mc, b) = small();
    assert_eq!(read_ok(&b).colors, mc);
    assert_eq!(assemble(1, 0, &small_sections()), b);
}

#[test]
fn truncation_at_every_byte_is_a_truncated_error() {
    let (_, b) = small();
    for n in 0..b.len() {
        for r in [
            file::read(&b[..n], &Limits::DEFAULT),
            file::read_with_len(&b[..n], n as u64, &Limits::DEFAULT),
        ] {
            let (_, _, p) = file_err(r);
            assert!(
                matches!(p, FileProblem::Truncated { .. }),
                "prefix {n}: {p:?}"
            );
        }
    }
}

#[test]
fn every_single_byte_change_is_an_error() {
    // Every byte is under a CRC-32 (the header and table under the table's, each section under
    // its own) and CRC-32 detects every error burst of up to 32 bits; the magic and the version
    // are checked before the table's checksum. So no change of one byte reads as a file.
    let (_, b) = small();
    let mut seen = [0usize; 4];
    for at in 0..b.len() {
        for x in 1..=255u8 {
            let mut c = b.clone();
            c[at] ^= x;
            let (_, _, p) = both_err(&c);
            let class = match p {
                FileProblem::WrongMagic => 0,
                FileProblem::UnsupportedVersion { .. } => 1,
                FileProblem::Checksum { .. } => 2,
                _ => 3,
            };
            seen[class] += 1;
            // The magic, then the major version, are checked first; a section count out of
            // 1 ..= 64, or one whose table runs past the file, is refused before the table's
            // checksum can be read; everything else fails a checksum.
            let expected: &[usize] = match at {
                0..8 => &[0],
                8..10 => &[1],
                12..16 => &[2, 3],
                _ => &[2],
            };
            assert!(expected.contains(&class), "byte {at} ^ {x:#04x}: {p:?}");
        }
    }
    println!("single-byte changes: wrong magic / version / checksum / count refused = {seen:?}");
}

#[test]
fn wrong_magic_other_versions_and_trailing_bytes() {
    let s = small_sections();
    let mut b = assemble(1, 0, &s);
    b[0] = b'M';
    assert_eq!(both_err(&b), ("header", 0, FileProblem::WrongMagic));
    assert_eq!(
        both_err(b"P3\n1 1\n255\n0 0 0\n"),
        ("header", 0, FileProblem::WrongMagic)
    );
    for major in [0u16, 2, 0xFFFF] {
        let b = assemble(major, 0, &s);
        assert_eq!(
            both_err(&b),
            (
                "header",
                8,
                FileProblem::UnsupportedVersion {
                    major,
                    minor: 0,
                    supported: 1
                }
            )
        );
    }
    // A newer minor version reads: it may only add ancillary sections.
    assert_eq!(read_ok(&assemble(1, 7, &s)).version, (1, 7));
    let mut b = assemble(1, 0, &s);
    b.push(0);
    let len = b.len() as u64;
    let (sec, _, p) = file_err(file::read(&b[..], &Limits::DEFAULT));
    assert_eq!(
        (sec, p),
        ("end of file", FileProblem::TrailingBytes { extra: 1 })
    );
    let (sec, _, p) = file_err(file::read_with_len(&b[..], len, &Limits::DEFAULT));
    assert_eq!(
        (sec, p),
        ("section table", FileProblem::TrailingBytes { extra: 1 })
    );
}

#[test]
fn a_corrupt_section_is_a_checksum_error_at_its_offset() {
    let (_, mut b) = small();
    let (_, _, s) = parse_spec(&b);
    let samples_at = 16 + 16 * s.len() as u64 + 4 + (s[0].2.len() + s[1].2.len()) as u64;
    b[samples_at as usize + 20] ^= 0x10;
    let (sec, at, p) = both_err(&b);
    assert_eq!((sec, at), ("samples", samples_at));
    assert!(
        matches!(p, FileProblem::Checksum { stored, computed } if stored == s[2].1 && computed != stored),
        "{p:?}"
    );
}

/// `s` with section `k`'s payload replaced by `f` of it.
fn edited(k: [u8; 4], f: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut s = small_sections();
    f(&mut s.iter_mut().find(|x| x.0 == k).unwrap().1);
    assemble(1, 0, &s)
}

fn inconsistent(b: &[u8], section: &str, contains: &str) {
    let (sec, _, p) = both_err(b);
    assert_eq!(sec, section);
    match p {
        FileProblem::Inconsistent(m) => assert!(m.contains(contains), "{m:?} lacks {contains:?}"),
        p => panic!("expected Inconsistent({contains}), got {p:?}"),
    }
}

fn invalid(b: &[u8], section: &str) -> (u64, Error) {
    let (sec, at, p) = both_err(b);
    assert_eq!(sec, section);
    match p {
        FileProblem::Invalid(e) => (at, *e),
        p => panic!("expected Invalid, got {p:?}"),
    }
}

#[test]
fn inconsistent_sections_are_refused_by_name() {
    // Resolution count is not the face count (and the length follows the count).
    let b = edited(kind::RESOLUTIONS, |p| {
        p[..4].copy_from_slice(&3u32.to_le_bytes());
        p.push(0);
    });
    inconsistent(&b, "resolutions", "2 faces");
    let b = edited(kind::RESOLUTIONS, |p| {
        p[..4].copy_from_slice(&3u32.to_le_bytes())
    });
    inconsistent(&b, "resolutions", "3 resolutions for 2 faces");
    // Unknown encoding.
    let b = edited(kind::SAMPLES, |p| {
        p[..4].copy_from_slice(&7u32.to_le_bytes())
    });
    inconsistent(&b, "samples", "unknown sample encoding 7");
    // Reserved field set.
    let b = edited(kind::SAMPLES, |p| p[4] = 1);
    inconsistent(&b, "samples", "reserved");
    // Sample count that the topology does not make.
    let b = edited(kind::SAMPLES, |p| p[8] += 1);
    inconsistent(&b, "samples", "samples declared");
    // Samples of another length.
    let b = edited(kind::SAMPLES, |p| p.truncate(p.len() - 16));
    inconsistent(&b, "samples", "section length");
    // Face count that the topology's length does not hold.
    let b = edited(kind::TOPOLOGY, |p| p[4] = 3);
    inconsistent(&b, "topology", "3 faces");
    let b = edited(kind::TOPOLOGY, |p| p.push(0));
    inconsistent(&b, "topology", "not 8 + 12 n");
    // Positions for another vertex count, of an unknown precision.
    let b = edited(kind::POSITIONS, |p| p[4] = 5);
    inconsistent(&b, "positions", "5 positions for 4 vertices");
    let b = edited(kind::POSITIONS, |p| p[0] = 2);
    inconsistent(&b, "positions", "unknown position precision 2");
    let b = edited(kind::UVS, |p| p.truncate(p.len() - 24));
    inconsistent(&b, "uvs", "section length");
    // Section order and presence.
    let s = small_sections();
    let mut swapped = s.clone();
    swapped.swap(0, 1);
    inconsistent(&assemble(1, 0, &swapped), "section table", "missing before");
    let mut twice = s.clone();
    twice.insert(3, s[2].clone());
    inconsistent(
        &assemble(1, 0, &twice),
        "section table",
        "repeated or out of order",
    );
    inconsistent(
        &assemble(1, 0, &s[..2]),
        "section table",
        "\"SMPL\" missing",
    );
    let mut unknown = s.clone();
    unknown.push((*b"MIPS", vec![1, 2, 3]));
    inconsistent(
        &assemble(1, 0, &unknown),
        "section table",
        "unknown critical section kind \"MIPS\"",
    );
    inconsistent(&assemble(1, 0, &[]), "header", "section count 0");
    let many = vec![(*b"xtra", Vec::new()); 65];
    inconsistent(&assemble(1, 0, &many), "header", "section count 65");
}

#[test]
fn ancillary_sections_are_skipped_and_listed() {
    let mut s = small_sections();
    s.insert(0, (*b"note", b"written by a test".to_vec()));
    s.push((*b"mips", vec![0; 100]));
    let f = read_ok(&assemble(1, 1, &s));
    assert_eq!(f.skipped, [*b"note", *b"mips"]);
    assert_eq!(f.colors, small().0);
    // Their checksums are checked all the same.
    let mut b = assemble(1, 1, &s);
    let at = b.len() - 1;
    b[at] ^= 1;
    let (sec, _, p) = both_err(&b);
    assert_eq!(sec, "ancillary section");
    assert!(matches!(p, FileProblem::Checksum { .. }));
}

#[test]
fn values_the_model_refuses_are_typed_errors_at_their_offset() {
    let s = small_sections();
    let topo_at = 16 + 16 * s.len() as u64 + 4;
    // A vertex index out of range in face 1.
    let b = edited(kind::TOPOLOGY, |p| {
        p[8 + 12 + 4..8 + 12 + 8].copy_from_slice(&9u32.to_le_bytes())
    });
    let (at, e) = invalid(&b, "topology");
    assert_eq!(at, topo_at + 8 + 12);
    assert_eq!(
        e,
        Error::VertexOutOfRange {
            face: 1,
            vertex: 9,
            vertex_count: 4
        }
    );
    let b = edited(kind::TOPOLOGY, |p| {
        p[8..12].copy_from_slice(&1u32.to_le_bytes())
    });
    assert!(matches!(
        invalid(&b, "topology").1,
        Error::RepeatedVertex { face: 0, vertex: 1 }
    ));
    // A resolution exponent past 13.
    let resl_at = topo_at + s[0].1.len() as u64;
    let b = edited(kind::RESOLUTIONS, |p| p[5] = 14);
    assert_eq!(
        invalid(&b, "resolutions"),
        (resl_at + 5, Error::InvalidResolutionLog2 { log2: 14 })
    );
    // NaN, infinity and 2^65 in an f32 sample; the offset is the sample's.
    let smpl_at = resl_at + s[1].1.len() as u64;
    for (x, nan) in [(f32::NAN, true), (f32::NEG_INFINITY, true), (3.7e19, false)] {
        let b = edited(kind::SAMPLES, |p| {
            p[16 + 16 * 3 + 8..16 + 16 * 3 + 12].copy_from_slice(&x.to_le_bytes())
        });
        let (at, e) = invalid(&b, "samples");
        assert_eq!(at, smpl_at + 16 + 16 * 3);
        if nan {
            assert_eq!(
                e,
                Error::NonFinite {
                    what: "sample",
                    index: 3
                }
            );
        } else {
            assert!(
                matches!(e, Error::ValueOutOfRange { index: 3, .. }),
                "{e:?}"
            );
        }
    }
    // An f16 infinity (exponent 31).
    let mc = small().0;
    let mut f16 = parse_spec(&write_vec(
        &mc,
        &WriteOptions {
            encoding: SampleEncoding::F16,
            ..Default::default()
        },
    ))
    .2
    .into_iter()
    .map(|(k, _, p)| (k, p))
    .collect::<Vec<_>>();
    f16[2].1[16 + 8 * 2 + 2..16 + 8 * 2 + 4].copy_from_slice(&0x7c00u16.to_le_bytes());
    let (_, e) = invalid(&assemble(1, 0, &f16), "samples");
    assert_eq!(
        e,
        Error::NonFinite {
            what: "sample",
            index: 2
        }
    );
    // A NaN position, an infinite UV.
    let b = edited(kind::POSITIONS, |p| {
        p[8 + 12 * 2..8 + 12 * 2 + 4].copy_from_slice(&f32::NAN.to_le_bytes())
    });
    assert!(matches!(
        invalid(&b, "positions").1,
        Error::NonFinite { index: 2, .. }
    ));
    let b = edited(kind::UVS, |p| {
        p[4 + 24..4 + 28].copy_from_slice(&f32::INFINITY.to_le_bytes())
    });
    assert!(matches!(
        invalid(&b, "uvs").1,
        Error::NonFinite { index: 1, .. }
    ));
}

#[test]
fn sizes_are_checked_against_the_limits_and_the_file_before_allocating() {
    let (_, b) = small();
    // Limits below the topology section's bytes: refused before reading it.
    let tiny = Limits { max_bytes: 31 };
    let r = file::read(&b[..], &tiny);
    let (sec, _, p) = file_err(r);
    assert_eq!(sec, "topology");
    assert!(
        matches!(p, FileProblem::Invalid(ref e) if matches!(**e, Error::TooLarge { .. })),
        "{p:?}"
    );
    // A table claiming a topology of 2^36 faces (825 GB): with the size known, refused before reading on;
    // without it, read in chunks until the input ends (no 825 GB allocation), then truncated.
    let mut s = small_sections();
    s.truncate(3);
    let claimed = 8 + 12 * (1u64 << 36);
    let mut huge = assemble(1, 0, &s);
    huge[16 + 8..16 + 16].copy_from_slice(&claimed.to_le_bytes());
    let table_end = 16 + 16 * 3;
    let c = crc32(&huge[..table_end]);
    huge[table_end..table_end + 4].copy_from_slice(&c.to_le_bytes());
    let len = huge.len() as u64;
    let (sec, at, p) = file_err(file::read_with_len(&huge[..], len, &Limits::ADDRESS_SPACE));
    assert_eq!((sec, at), ("section table", 16));
    assert!(
        matches!(p, FileProblem::Truncated { needed, .. } if needed > claimed),
        "{p:?}"
    );
    let (sec, _, p) = file_err(file::read(&huge[..], &Limits::ADDRESS_SPACE));
    assert_eq!(sec, "topology");
    assert!(
        matches!(p, FileProblem::Truncated { needed, .. } if needed == claimed),
        "{p:?}"
    );
    // A topology of u32::MAX vertices: the positions section's length contradicts it, and is
    // checked before the topology is built.
    let b = edited(kind::TOPOLOGY, |p| {
        p[..4].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    inconsistent(&b, "positions", "4294967295 vertices make");
    // Without positions, the topology's own size check refuses it (32 GiB of vertex tables).
    let mut s = small_sections();
    s.truncate(3);
    s[0].1[..4].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        invalid(&assemble(1, 0, &s), "topology").1,
        Error::TooLarge { .. }
    ));
}

#[test]
fn the_limits_travel_with_the_topology_read() {
    let (_, b) = small();
    let limits = Limits { max_bytes: 1 << 20 };
    let f = file::read(&b[..], &limits).unwrap();
    assert_eq!(*f.colors.topology().limits(), limits);
}

/// The seeds of the `file_reader` fuzz target (`fuzz/regressions/file_reader/seed-*`): small
/// valid files of each encoding and optional section. The committed bytes must be what the
/// writer writes today: a change of the format's bytes shows here (and the seeds are
/// regenerated with `MESHCOLORS_WRITE_SEEDS=1`).
#[test]
fn the_fuzz_seeds_are_the_writers_bytes() {
    let (mc, small_f32) = small();
    let grid = scene(2, &[1, 2, 4], 9, ldr);
    let one = MeshColors::from_vertex_colors(
        Topology::from_triangles(&[[0, 1, 2]], 3).unwrap(),
        &[res(4)],
        &[
            Vec4::ONE,
            -Vec4::X * 1e-6,
            Vec4::new(65000.0, 0.5, 0.25, 1.0),
        ],
    )
    .unwrap();
    let p64 = Positions::F64(
        (0..grid.topology().vertex_count())
            .map(|v| DVec3::splat(f64::from(v) / 3.0))
            .collect(),
    );
    let enc = |mc: &MeshColors, encoding, positions| {
        write_vec(
            mc,
            &WriteOptions {
                encoding,
                positions,
                uvs: None,
            },
        )
    };
    let seeds = [
        ("seed-small-f32", small_f32),
        ("seed-small-f16", enc(&mc, SampleEncoding::F16, None)),
        (
            "seed-grid-srgb8-f64",
            enc(&grid, SampleEncoding::Srgb8, Some(&p64)),
        ),
        ("seed-one-face-f16", enc(&one, SampleEncoding::F16, None)),
    ];
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/regressions/file_reader");
    let write = std::env::var_os("MESHCOLORS_WRITE_SEEDS").is_some();
    for (name, bytes) in seeds {
        let path = dir.join(name);
        if write {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &bytes).unwrap();
        }
        let kept = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            kept == bytes,
            "{} differs from the writer's bytes",
            path.display()
        );
        read_ok(&kept);
    }
}
