//! `.meshcolors` files with valid checksums whose counts contradict the section table (issue
//! 19, item 4): each is a typed error naming the section and offset of the contradiction, and
//! reading it holds no more than the reader's documented bound (`meshcolors::file`, "Memory":
//! `15 N + 13 V + 68 KiB` for `N` bytes read and `V` vertices, `V` counting only without a
//! positions section), measured here by a counting allocator, under the default limits and under
//! limits of a few times the file's size (which the valid file fits, so that a reader that
//! allocated before cross-checking would report `TooLarge` instead of the contradiction).
#![cfg(feature = "file")]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use meshcolors::file::{self, MeshFile, Positions, SampleEncoding, WriteOptions, crc32, kind};
use meshcolors::glam::{Vec2, Vec3, Vec4};
use meshcolors::{Error, FileProblem, Limits, MeshColors, Resolution, Topology};

// ---------------------------------------------------------------------------------------
// Heap accounting, per thread (each test runs on its own thread; the reader is single-threaded).

struct Counting;

thread_local! {
    static NOW: Cell<i64> = const { Cell::new(0) };
    static PEAK: Cell<i64> = const { Cell::new(0) };
}

fn account(delta: i64) {
    let _ = NOW.try_with(|now| {
        let v = now.get() + delta;
        now.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

// SAFETY: every call is forwarded to `System` unchanged; the accounting only reads sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            account(l.size() as i64);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            account(l.size() as i64);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        account(-(l.size() as i64));
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            // Both blocks may exist while the bytes move: count the new one first.
            account(new as i64);
            account(-(l.size() as i64));
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// `f()` and the most heap bytes this thread held during it beyond what it held before.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let base = NOW.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let out = f();
    (out, (PEAK.with(Cell::get) - base).max(0) as u64)
}

/// The reader's documented bound (`meshcolors::file`, "Memory") for `n` bytes read and `v`
/// vertices not paid for by a positions section.
fn bound(n: u64, v: u64) -> u64 {
    15 * n + 13 * v + (68 << 10)
}

// ---------------------------------------------------------------------------------------
// Files.

/// The sections of a file: `(kind, payload)`.
fn sections(b: &[u8]) -> Vec<([u8; 4], Vec<u8>)> {
    let n = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    let mut at = 20 + 16 * n;
    (0..n)
        .map(|e| {
            let t = &b[16 + 16 * e..32 + 16 * e];
            let len = u64::from_le_bytes(t[8..16].try_into().unwrap()) as usize;
            let s = (t[..4].try_into().unwrap(), b[at..at + len].to_vec());
            at += len;
            s
        })
        .collect()
}

/// A file of these sections with correct checksums (docs/file-format.md: header, table of
/// kind, CRC-32, length; the table's CRC-32; the payloads). `lens` overrides declared lengths.
fn assemble_with(sections: &[([u8; 4], Vec<u8>)], lens: &[([u8; 4], u64)]) -> Vec<u8> {
    let mut b = file::MAGIC.to_vec();
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&0u16.to_le_bytes());
    b.extend_from_slice(&(sections.len() as u32).to_le_bytes());
    for (k, p) in sections {
        let len = lens
            .iter()
            .find(|(x, _)| x == k)
            .map_or(p.len() as u64, |&(_, l)| l);
        b.extend_from_slice(k);
        b.extend_from_slice(&crc32(p).to_le_bytes());
        b.extend_from_slice(&len.to_le_bytes());
    }
    let c = crc32(&b);
    b.extend_from_slice(&c.to_le_bytes());
    for (_, p) in sections {
        b.extend_from_slice(p);
    }
    b
}

fn assemble(sections: &[([u8; 4], Vec<u8>)]) -> Vec<u8> {
    assemble_with(sections, &[])
}

/// Where section `k`'s payload starts in `b`, by the table's lengths (whether or not `b`
/// holds them).
fn offset_of(b: &[u8], k: [u8; 4]) -> u64 {
    let n = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    let mut at = 20 + 16 * n as u64;
    for e in 0..n {
        let t = &b[16 + 16 * e..32 + 16 * e];
        if t[..4] == k {
            return at;
        }
        at += u64::from_le_bytes(t[8..16].try_into().unwrap());
    }
    panic!("no section {k:?}");
}

/// The file of the report: two triangles at R = 4, f32 samples, f32 positions; 594 bytes.
fn reported() -> Vec<u8> {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let r = Resolution::new(4).unwrap();
    let mc = MeshColors::from_vertex_colors(
        topo,
        &[r, r],
        &[Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::Y, Vec4::Z, Vec4::ONE],
    )
    .unwrap();
    let p = Positions::F32(vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE]);
    let o = WriteOptions {
        encoding: SampleEncoding::F32,
        positions: Some(&p),
        uvs: None,
    };
    let mut b = Vec::new();
    file::write(&mc, &o, &mut b).unwrap();
    assert_eq!(b.len(), 594);
    b
}

/// The same colors with UVs and without positions (so the vertex count is bounded by no
/// section), sRGB 8-bit samples.
fn with_uvs() -> Vec<u8> {
    let f = file::read(&reported()[..], &Limits::DEFAULT).unwrap();
    let uvs = [
        [Vec2::ZERO, Vec2::X, Vec2::Y],
        [Vec2::Y, Vec2::X, Vec2::ONE],
    ];
    let o = WriteOptions {
        encoding: SampleEncoding::Srgb8,
        positions: None,
        uvs: Some(&uvs),
    };
    let mut b = Vec::new();
    file::write(&f.colors, &o, &mut b).unwrap();
    b
}

/// `b` with section `k`'s payload edited by `f`, every checksum recomputed.
fn edit(b: &[u8], k: [u8; 4], f: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut s = sections(b);
    f(&mut s.iter_mut().find(|x| x.0 == k).unwrap().1);
    assemble(&s)
}

fn put_u32(p: &mut [u8], at: usize, v: u32) {
    p[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

// ---------------------------------------------------------------------------------------
// Reading.

/// Limits a few times the file's size: the valid files read under them.
fn tight(b: &[u8]) -> Limits {
    Limits {
        max_bytes: 8 * b.len() as u64,
    }
}

/// What a case must give.
#[derive(Debug, Clone)]
enum Want {
    /// `FileProblem::Inconsistent` whose message contains the text.
    Inconsistent(String),
    /// `FileProblem::Invalid` around an `Error::TooLarge`.
    TooLarge,
    /// `FileProblem::Invalid` around `Error::InvalidResolutionLog2` of this exponent.
    Log2(u8),
    /// `FileProblem::Invalid` around `Error::VertexOutOfRange` of this vertex.
    VertexOutOfRange(u32),
}

/// Reads `b` with `read` (`sized == false`) or `read_with_len` under `limits`: the result and
/// the peak heap bytes held during the read.
fn read_peak(b: &[u8], sized: bool, limits: &Limits) -> (Result<MeshFile, Error>, u64) {
    peak_of(|| {
        if sized {
            file::read_with_len(b, b.len() as u64, limits)
        } else {
            file::read(b, limits)
        }
    })
}

/// `b` must fail with `want` at `(section, offset)` under the default limits and under
/// [`tight`] ones, from both readers, holding at most [`bound`] (with `v` vertices unpaid).
#[track_caller]
fn refused(name: &str, b: &[u8], section: &str, offset: u64, want: Want, v: u64) {
    for sized in [false, true] {
        for limits in [Limits::DEFAULT, tight(b)] {
            let (r, peak) = read_peak(b, sized, &limits);
            let ctx = format!("{name} (sized {sized}, limit {})", limits.max_bytes);
            let Err(Error::File {
                section: s,
                offset: at,
                problem,
            }) = r
            else {
                panic!("{ctx}: expected a file error, got {r:?}");
            };
            assert_eq!((s, at), (section, offset), "{ctx}: {problem}");
            let ok = match (&want, &problem) {
                (Want::Inconsistent(m), FileProblem::Inconsistent(msg)) => msg.contains(m.as_str()),
                (Want::TooLarge, FileProblem::Invalid(e)) => {
                    matches!(**e, Error::TooLarge { .. })
                }
                (&Want::Log2(k), FileProblem::Invalid(e)) => {
                    **e == Error::InvalidResolutionLog2 { log2: k }
                }
                (&Want::VertexOutOfRange(x), FileProblem::Invalid(e)) => {
                    matches!(**e, Error::VertexOutOfRange { vertex, .. } if vertex == x)
                }
                _ => false,
            };
            assert!(ok, "{ctx}: expected {want:?}, got {problem:?} ({problem})");
            let limit = bound(b.len() as u64, v);
            assert!(
                peak <= limit,
                "{ctx}: held {peak} bytes, over the bound {limit}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// The two reported files.

#[test]
fn reported_vertex_count_two_to_the_29_is_refused_at_the_positions_before_allocating() {
    let b = edit(&reported(), kind::TOPOLOGY, |p| put_u32(p, 0, 1 << 29));
    assert_eq!(b.len(), 594);
    refused(
        "V = 2^29",
        &b,
        "positions",
        offset_of(&b, kind::POSITIONS),
        Want::Inconsistent("section length 56, but 536870912 vertices make 8 + 536870912 x".into()),
        0,
    );
}

#[test]
fn reported_resolution_exponents_all_13_are_refused_at_the_samples_before_allocating() {
    let b = edit(&reported(), kind::RESOLUTIONS, |p| p[4..].fill(13));
    assert_eq!(b.len(), 594);
    refused(
        "k = 13",
        &b,
        "samples",
        offset_of(&b, kind::SAMPLES),
        Want::Inconsistent(
            "section length 416, but the topology and resolutions store 67125249 samples".into(),
        ),
        0,
    );
}

// ---------------------------------------------------------------------------------------
// Every other count.

#[test]
fn valid_files_read_within_the_bound_and_the_tight_limits() {
    for b in [reported(), with_uvs()] {
        for sized in [false, true] {
            for limits in [Limits::DEFAULT, tight(&b)] {
                let (r, peak) = read_peak(&b, sized, &limits);
                r.unwrap();
                assert!(peak <= bound(b.len() as u64, 4), "{peak}");
            }
        }
    }
    // Bigger files, every encoding, positions or not: the bound holds with room, and the
    // measured multiple of the file's size is printed.
    for (n, r) in [(8u32, 16u32), (24, 4), (64, 1), (40, 32)] {
        let (faces, nv) = grid(n);
        let topo = Topology::from_triangles(&faces, nv).unwrap();
        let res = vec![Resolution::new(r).unwrap(); faces.len()];
        let mc = MeshColors::from_fn(topo, &res, &vec![Vec3::ZERO; nv as usize], |s| {
            Vec4::new(s.bary.x, s.bary.y, s.bary.z, 1.0)
        })
        .unwrap();
        let p = Positions::F32(vec![Vec3::ONE; nv as usize]);
        for (encoding, positions) in [
            (SampleEncoding::F32, Some(&p)),
            (SampleEncoding::F16, None),
            (SampleEncoding::Srgb8, None),
        ] {
            let mut b = Vec::new();
            let o = WriteOptions {
                encoding,
                positions,
                uvs: None,
            };
            file::write(&mc, &o, &mut b).unwrap();
            let v = if positions.is_some() { 0 } else { nv.into() };
            for sized in [false, true] {
                let (got, peak) = read_peak(&b, sized, &Limits::DEFAULT);
                let got = got.unwrap();
                // f32 is bit-exact; f16 and sRGB 8-bit are checked by `file_format.rs`.
                assert!(encoding != SampleEncoding::F32 || got.colors == mc);
                let limit = bound(b.len() as u64, v);
                println!(
                    "grid {n} at R = {r}, {encoding:?}, positions {}, sized {sized}: {} bytes, peak {peak} ({:.2} x file)",
                    positions.is_some(),
                    b.len(),
                    peak as f64 / b.len() as f64
                );
                assert!(peak <= limit, "{peak} over {limit}");
            }
        }
    }
}

/// An `n` x `n` grid of quads split in two: faces and vertex count.
fn grid(n: u32) -> (Vec<[u32; 3]>, u32) {
    let id = |x: u32, y: u32| y * (n + 1) + x;
    let mut f = Vec::new();
    for y in 0..n {
        for x in 0..n {
            f.push([id(x, y), id(x + 1, y), id(x + 1, y + 1)]);
            f.push([id(x, y), id(x + 1, y + 1), id(x, y + 1)]);
        }
    }
    (f, (n + 1) * (n + 1))
}

#[test]
fn vertex_counts_that_contradict_the_positions_are_refused_before_the_topology_is_built() {
    let base = reported();
    let at = offset_of(&base, kind::POSITIONS);
    for v in [0, 1, 3, 5, 1 << 29, u32::MAX - 1, u32::MAX] {
        let b = edit(&base, kind::TOPOLOGY, |p| put_u32(p, 0, v));
        let m = format!("section length 56, but {v} vertices make 8 + {v} x (12 or 24) bytes");
        refused("V", &b, "positions", at, Want::Inconsistent(m), 0);
    }
    // The positions' own count, and a length for another vertex count.
    for n in [0, 1, 3, 5, u32::MAX] {
        let b = edit(&base, kind::POSITIONS, |p| put_u32(p, 4, n));
        refused(
            "POSN count",
            &b,
            "positions",
            at + 4,
            Want::Inconsistent("positions for 4 vertices".into()),
            0,
        );
    }
    let b = edit(&base, kind::POSITIONS, |p| p.extend_from_slice(&[0; 12]));
    refused(
        "POSN length",
        &b,
        "positions",
        at,
        Want::Inconsistent("section length 68, but 4 vertices make".into()),
        0,
    );
}

#[test]
fn vertex_counts_without_positions_are_bounded_by_the_limits_and_the_indices() {
    let base = with_uvs();
    let topo_at = offset_of(&base, kind::TOPOLOGY);
    // Below the indices: the face naming the vertex.
    refused(
        "V = 0",
        &edit(&base, kind::TOPOLOGY, |p| put_u32(p, 0, 0)),
        "topology",
        topo_at + 8,
        Want::VertexOutOfRange(0),
        0,
    );
    refused(
        "V = 3",
        &edit(&base, kind::TOPOLOGY, |p| put_u32(p, 0, 3)),
        "topology",
        topo_at + 8 + 12,
        Want::VertexOutOfRange(3),
        3,
    );
    // u32::MAX vertices: 32 GiB of vertex tables, refused by the topology's size check
    // before it allocates (the default limits too).
    refused(
        "V = u32::MAX",
        &edit(&base, kind::TOPOLOGY, |p| put_u32(p, 0, u32::MAX)),
        "topology",
        topo_at,
        Want::TooLarge,
        0,
    );
    // The format allows vertices no face uses, and without positions nothing in the file
    // pays for them: 2^20 of them read, within the bound's 13 bytes a vertex.
    let v = 1u32 << 20;
    let b = edit(&base, kind::TOPOLOGY, |p| put_u32(p, 0, v));
    for sized in [false, true] {
        let (r, peak) = read_peak(&b, sized, &Limits::DEFAULT);
        assert_eq!(r.unwrap().colors.topology().vertex_count(), v);
        let limit = bound(b.len() as u64, v.into());
        println!("2^20 unused vertices, sized {sized}: peak {peak}, bound {limit}");
        assert!(peak <= limit, "{peak} over {limit}");
        // ... and under limits of a few times the file's size they are refused, unallocated.
        let (r, peak) = read_peak(&b, sized, &tight(&b));
        let Err(Error::File {
            section: "topology",
            problem: FileProblem::Invalid(e),
            ..
        }) = r
        else {
            panic!("{r:?}");
        };
        assert!(matches!(*e, Error::TooLarge { .. }), "{e:?}");
        assert!(peak <= bound(b.len() as u64, 0), "{peak}");
    }
}

#[test]
fn face_counts_that_contradict_the_lengths_are_refused() {
    let base = reported();
    let topo_at = offset_of(&base, kind::TOPOLOGY);
    for f in [0, 1, 3, 1 << 29, u32::MAX] {
        let b = edit(&base, kind::TOPOLOGY, |p| put_u32(p, 4, f));
        let m = format!(
            "section length 32, but {f} faces make {} bytes",
            8 + 12 * u64::from(f)
        );
        refused("F", &b, "topology", topo_at, Want::Inconsistent(m), 0);
    }
    // A third face with a consistent topology section: the resolutions' length contradicts.
    let b = edit(&base, kind::TOPOLOGY, |p| {
        put_u32(p, 4, 3);
        for x in [0u32, 3, 1] {
            p.extend_from_slice(&x.to_le_bytes());
        }
    });
    refused(
        "F = 3 with its faces",
        &b,
        "resolutions",
        offset_of(&b, kind::RESOLUTIONS),
        Want::Inconsistent("section length 6, but 3 faces make 7 bytes".into()),
        0,
    );
    // ... and the UVs' length, in a file whose resolutions say 3 faces too.
    let b = edit(&with_uvs(), kind::TOPOLOGY, |p| {
        put_u32(p, 4, 3);
        for x in [0u32, 3, 1] {
            p.extend_from_slice(&x.to_le_bytes());
        }
    });
    let b = edit(&b, kind::RESOLUTIONS, |p| {
        put_u32(p, 0, 3);
        p.push(2);
    });
    refused(
        "F = 3, UVs for 2",
        &b,
        "uvs",
        offset_of(&b, kind::UVS),
        Want::Inconsistent("section length 52, but 3 faces make 76 bytes".into()),
        4,
    );
}

#[test]
fn resolution_counts_and_exponents_are_checked_before_the_colors_are_allocated() {
    let base = reported();
    let resl_at = offset_of(&base, kind::RESOLUTIONS);
    let smpl_at = offset_of(&base, kind::SAMPLES);
    for n in [0, 1, 3, u32::MAX] {
        let b = edit(&base, kind::RESOLUTIONS, |p| put_u32(p, 0, n));
        refused(
            "RESL count",
            &b,
            "resolutions",
            resl_at,
            Want::Inconsistent("resolutions for 2 faces".into()),
            0,
        );
    }
    // Exponents whose samples the samples section does not hold (R = 4 holds 25), the largest
    // valid exponent on one face and on both, the smallest.
    for (ks, n) in [
        ([13, 13], 67_125_249u64),
        ([13, 2], 4 + 2 * 8191 + 3 * 3 + 8191 * 8190 / 2 + 3),
        ([0, 0], 4),
        ([1, 1], 4 + 5),
        ([2, 3], 4 + 3 * 3 + 2 * 7 + 3 + 21),
    ] {
        let b = edit(&base, kind::RESOLUTIONS, |p| p[4..].copy_from_slice(&ks));
        let m = format!(
            "section length 416, but the topology and resolutions store {n} samples, which make 16 + {n} x (16, 8 or 4) bytes"
        );
        refused(
            "exponents",
            &b,
            "samples",
            smpl_at,
            Want::Inconsistent(m),
            0,
        );
    }
    // Exponents past 13: the model's own error, at the exponent's byte.
    for k in [14u8, 255] {
        let b = edit(&base, kind::RESOLUTIONS, |p| p[5] = k);
        refused("exponent", &b, "resolutions", resl_at + 5, Want::Log2(k), 0);
    }
}

#[test]
fn sample_and_uv_counts_are_checked() {
    let base = reported();
    let smpl_at = offset_of(&base, kind::SAMPLES);
    for n in [0u64, 1, 24, 26, u64::from(u32::MAX), u64::MAX] {
        let b = edit(&base, kind::SAMPLES, |p| {
            p[8..16].copy_from_slice(&n.to_le_bytes())
        });
        refused(
            "SMPL count",
            &b,
            "samples",
            smpl_at + 8,
            Want::Inconsistent("samples declared, the topology and resolutions store 25".into()),
            0,
        );
    }
    let b = edit(&base, kind::SAMPLES, |p| p.extend_from_slice(&[0; 16]));
    refused(
        "SMPL length",
        &b,
        "samples",
        smpl_at,
        Want::Inconsistent("section length 432, but the topology and resolutions store 25".into()),
        0,
    );
    let b = edit(&base, kind::SAMPLES, |p| p.truncate(8));
    refused(
        "SMPL header",
        &b,
        "samples",
        smpl_at,
        Want::Inconsistent("section length 8, shorter than its 16-byte header".into()),
        0,
    );
    let base = with_uvs();
    let uv_at = offset_of(&base, kind::UVS);
    for n in [0, 1, 3, u32::MAX] {
        let b = edit(&base, kind::UVS, |p| put_u32(p, 0, n));
        refused(
            "UVCO count",
            &b,
            "uvs",
            uv_at,
            Want::Inconsistent("UV triples for 2 faces".into()),
            4,
        );
    }
    let b = edit(&base, kind::UVS, |p| p.extend_from_slice(&[0; 24]));
    refused(
        "UVCO length",
        &b,
        "uvs",
        uv_at,
        Want::Inconsistent("section length 76, but 2 faces make 52 bytes".into()),
        4,
    );
}

/// A stream whose table declares consistent sections that it does not hold: nothing is built
/// from the counts before the bytes that back them have arrived.
#[test]
fn consistent_counts_promised_by_a_truncated_stream_allocate_nothing() {
    // 2^29 vertices, with a positions section of the length they need (6 GiB), absent.
    let mut s = sections(&reported());
    put_u32(&mut s[0].1, 0, 1 << 29);
    let posn = 8 + 12 * (1u64 << 29);
    let b = assemble_with(&s, &[(kind::POSITIONS, posn)]);
    let at = offset_of(&b, kind::POSITIONS);
    let cases = [
        (b, "positions", at, posn),
        // Both faces at R = 8192: 67 125 249 f32 samples (1 GiB), the section absent.
        {
            let mut s = sections(&reported());
            s[1].1[4..].fill(13);
            let smpl = 16 + 16 * 67_125_249u64;
            s[2].1.truncate(16);
            s[2].1[8..16].copy_from_slice(&67_125_249u64.to_le_bytes());
            let b = assemble_with(&s, &[(kind::SAMPLES, smpl)]);
            let at = offset_of(&b, kind::SAMPLES);
            (b, "samples", at, smpl)
        },
    ];
    for (b, section, at, declared) in cases {
        for limits in [Limits::DEFAULT, tight(&b)] {
            // Read until the input ends; under the tight limits the section's declared bytes
            // are refused before reading it.
            let (r, peak) = read_peak(&b, false, &limits);
            let Err(Error::File {
                section: sec,
                offset,
                problem,
            }) = r
            else {
                panic!("{section}: {r:?}");
            };
            assert_eq!((sec, offset), (section, at));
            match problem {
                FileProblem::Truncated { needed, .. } => {
                    assert_eq!((needed, limits), (declared, Limits::DEFAULT));
                }
                FileProblem::Invalid(e) => {
                    assert!(matches!(*e, Error::TooLarge { size, .. } if size == declared));
                    assert_eq!(limits, tight(&b));
                }
                p => panic!("{section}: {p:?}"),
            }
            assert!(peak <= bound(b.len() as u64, 0), "{section}: held {peak}");
            // With the size known, refused at the table.
            let (r, peak) = read_peak(&b, true, &limits);
            assert!(
                matches!(
                    r,
                    Err(Error::File {
                        section: "section table",
                        problem: FileProblem::Truncated { .. },
                        ..
                    })
                ),
                "{r:?}"
            );
            assert!(peak <= bound(b.len() as u64, 0), "{section}: held {peak}");
        }
    }
}
