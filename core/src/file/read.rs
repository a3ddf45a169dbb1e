//! The reader, in two passes. First the header and section table (fixed size, bounded by
//! [`MAX_SECTIONS`]), then every section's payload, its length checked against what the table
//! and the earlier sections imply, the file size (when known) and the [`Limits`] before its
//! bytes are allocated, and its checksum; the topology's counts are read as soon as its payload
//! is, and every later section's length in the table is checked against them. Then, with every
//! byte present and checked, the structures are built section by section, each payload dropped
//! once decoded; the colors only after the samples they store (counted without allocating) have
//! been checked against the samples section's length. See the module docs of [`super`] for the
//! memory bound this gives.

use std::io::Read;
use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};

use super::crc32::Crc32;
use super::{
    ENTRY_BYTES, HEADER_BYTES, MAGIC, MAX_SECTIONS, MeshFile, Positions, SampleEncoding,
    VERSION_MAJOR, is_ancillary, kind, section_name, srgb,
};
use crate::lattice::{edge_level_len, face_level_len};
use crate::layout::f16_bits_to_f32;
use crate::limits::check_color;
use crate::{Color, Error, FileProblem, Limits, MeshColors, Resolution, Topology};

/// What a section buffer counts against the limits as.
const SECTION_WHAT: &str = "meshcolors file section (bytes)";

/// Bytes read (and allocated) at a time.
const CHUNK: u64 = 64 << 10;

fn err(section: &'static str, offset: u64, problem: FileProblem) -> Error {
    Error::File {
        section,
        offset,
        problem,
    }
}

fn inconsistent(section: &'static str, offset: u64, msg: String) -> Error {
    err(section, offset, FileProblem::Inconsistent(msg))
}

fn invalid(section: &'static str, offset: u64, e: Error) -> Error {
    err(section, offset, FileProblem::Invalid(Box::new(e)))
}

/// The input, with the offset of the next byte and the file's size when known.
struct Input<R> {
    r: R,
    offset: u64,
    len: Option<u64>,
}

impl<R: Read> Input<R> {
    /// Fills `buf`, or [`FileProblem::Truncated`] with how much was missing.
    fn fill(&mut self, section: &'static str, buf: &mut [u8]) -> Result<(), Error> {
        let start = self.offset;
        let mut got = 0;
        while got < buf.len() {
            match self.r.read(&mut buf[got..]) {
                Ok(0) => {
                    return Err(err(
                        section,
                        start,
                        FileProblem::Truncated {
                            needed: buf.len() as u64,
                            available: got as u64,
                        },
                    ));
                }
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(super::io_error(section, start + got as u64, &e)),
            }
        }
        self.offset += got as u64;
        Ok(())
    }

    /// Reads `len` bytes in chunks, each allocated only when the previous one arrived, and
    /// checks their CRC-32 against `crc`. With `keep`, returns them; else drops them.
    fn section(
        &mut self,
        name: &'static str,
        len: u64,
        crc: u32,
        keep: bool,
        limits: &Limits,
    ) -> Result<Vec<u8>, Error> {
        let start = self.offset;
        if keep {
            limits
                .check(SECTION_WHAT, len, 1)
                .map_err(|e| invalid(name, start, e))?;
        }
        let mut out = Vec::new();
        // With the input's size known, the section was checked to fit it: reserve it at once.
        // Without, grow as the bytes arrive (amortised doubling: at most twice what came).
        let oom = |_| {
            invalid(
                name,
                start,
                Error::Backend(format!("out of memory: {SECTION_WHAT} needs {len} bytes")),
            )
        };
        if keep && self.len.is_some() {
            out.try_reserve_exact(len as usize).map_err(oom)?;
        }
        let mut scratch = Vec::new();
        let mut c = Crc32::new();
        let mut left = len;
        while left > 0 {
            let n = left.min(CHUNK) as usize;
            let buf = if keep {
                let at = out.len();
                out.try_reserve(n).map_err(oom)?;
                out.resize(at + n, 0);
                &mut out[at..]
            } else {
                scratch.resize(n, 0);
                &mut scratch[..]
            };
            if let Err(e) = self.fill(name, buf) {
                // Report the whole section's shortfall, from its start.
                return Err(match e {
                    Error::File {
                        problem: FileProblem::Truncated { available, .. },
                        ..
                    } => err(
                        name,
                        start,
                        FileProblem::Truncated {
                            needed: len,
                            available: len - left + available,
                        },
                    ),
                    e => e,
                });
            }
            c.update(buf);
            left -= n as u64;
        }
        let computed = c.finish();
        if computed != crc {
            return Err(err(
                name,
                start,
                FileProblem::Checksum {
                    stored: crc,
                    computed,
                },
            ));
        }
        Ok(out)
    }
}

/// Little-endian fields of a section already in memory (its length checked, so reads are in
/// bounds by construction of the callers).
struct Fields<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn u32(&mut self) -> u32 {
        let v = u32::from_le_bytes(
            self.bytes[self.at..self.at + 4]
                .try_into()
                .unwrap_or([0; 4]),
        );
        self.at += 4;
        v
    }
    fn u64(&mut self) -> u64 {
        let v = u64::from_le_bytes(
            self.bytes[self.at..self.at + 8]
                .try_into()
                .unwrap_or([0; 8]),
        );
        self.at += 8;
        v
    }
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    f64::from_le_bytes(a)
}

/// One entry of the section table.
#[derive(Clone, Copy)]
struct Entry {
    kind: [u8; 4],
    crc: u32,
    len: u64,
    /// Where its payload starts in the file.
    at: u64,
}

/// The `nv` positions of a `POSN` payload `b`: 8 header bytes, then `stride` bytes a vertex
/// (`why` names them in a length error), each decoded by `decode`, which gives `None` for a
/// non-finite one.
fn read_positions<T>(
    name: &'static str,
    at: u64,
    b: &[u8],
    nv: u64,
    limits: &Limits,
    (stride, why): (u64, &str),
    decode: impl Fn(&[u8]) -> Option<T>,
) -> Result<Vec<T>, Error> {
    expect_len(name, at, b.len() as u64, 8 + stride * nv, why)?;
    let mut p = limits
        .vec_with_capacity::<T>("vertex positions (bytes)", nv)
        .map_err(|e| invalid(name, at, e))?;
    for (v, c) in b[8..].chunks_exact(stride as usize).enumerate() {
        let Some(x) = decode(c) else {
            return Err(invalid(
                name,
                at + 8 + stride * v as u64,
                Error::NonFinite {
                    what: "vertex position",
                    index: v,
                },
            ));
        };
        p.push(x);
    }
    Ok(p)
}

/// `Ok` when a section of kind `name` has `len == expected` bytes.
fn expect_len(
    name: &'static str,
    at: u64,
    len: u64,
    expected: u64,
    why: &str,
) -> Result<(), Error> {
    if len != expected {
        return Err(inconsistent(
            name,
            at,
            format!("section length {len}, but {why} make {expected} bytes"),
        ));
    }
    Ok(())
}

/// Reads a `.meshcolors` file from `r` under `limits` (which the returned topology keeps).
///
/// The size of the input is not known, so each section is read in chunks (see the module
/// docs); [`read_with_len`] refuses a header that claims more than the input holds before
/// reading on. Errors: [`Error::File`] naming the section and byte offset, with the
/// [`FileProblem`]; the data model's refusals (a vertex index out of range, a NaN sample, a
/// size over `limits`) come as [`FileProblem::Invalid`] around the model's error.
pub fn read(r: impl Read, limits: &Limits) -> Result<MeshFile, Error> {
    read_input(
        Input {
            r,
            offset: 0,
            len: None,
        },
        limits,
    )
}

/// [`read()`] of an input of `len` bytes (a file's size, a slice's length): the declared total
/// must be exactly `len`, checked after the section table, before any section is read.
pub fn read_with_len(r: impl Read, len: u64, limits: &Limits) -> Result<MeshFile, Error> {
    read_input(
        Input {
            r,
            offset: 0,
            len: Some(len),
        },
        limits,
    )
}

fn read_input<R: Read>(mut inp: Input<R>, limits: &Limits) -> Result<MeshFile, Error> {
    // Header: magic first, then the version (a newer major version may lay out the rest
    // differently, so it is refused before anything else is interpreted).
    let mut head = [0u8; HEADER_BYTES as usize];
    inp.fill("header", &mut head)?;
    if head[..8] != MAGIC {
        return Err(err("header", 0, FileProblem::WrongMagic));
    }
    let major = u16::from_le_bytes([head[8], head[9]]);
    let minor = u16::from_le_bytes([head[10], head[11]]);
    if major != VERSION_MAJOR {
        return Err(err(
            "header",
            8,
            FileProblem::UnsupportedVersion {
                major,
                minor,
                supported: VERSION_MAJOR,
            },
        ));
    }
    let count = u32::from_le_bytes([head[12], head[13], head[14], head[15]]);
    if count == 0 || count > MAX_SECTIONS {
        return Err(inconsistent(
            "header",
            12,
            format!("section count {count}, the format allows 1 ..= {MAX_SECTIONS}"),
        ));
    }
    let mut table = vec![0u8; (ENTRY_BYTES * u64::from(count)) as usize];
    inp.fill("section table", &mut table)?;
    let mut stored = [0u8; 4];
    inp.fill("section table", &mut stored)?;
    let stored = u32::from_le_bytes(stored);
    let mut c = Crc32::new();
    c.update(&head);
    c.update(&table);
    let computed = c.finish();
    if computed != stored {
        return Err(err(
            "section table",
            HEADER_BYTES,
            FileProblem::Checksum { stored, computed },
        ));
    }
    // Each entry with the offset its payload starts at (saturating: a total past `u64::MAX`
    // is refused below, or runs out of input).
    let mut at = inp.offset;
    let entries: Vec<Entry> = table
        .chunks_exact(ENTRY_BYTES as usize)
        .map(|e| {
            let mut f = Fields { bytes: e, at: 4 };
            let (crc, len) = (f.u32(), f.u64());
            let entry = Entry {
                kind: [e[0], e[1], e[2], e[3]],
                crc,
                len,
                at,
            };
            at = at.saturating_add(len);
            entry
        })
        .collect();
    check_order(&entries)?;

    // The declared total against the input's size, before any section is read.
    let payload_start = inp.offset;
    let total = at;
    if let Some(len) = inp.len {
        if total > len {
            return Err(err(
                "section table",
                HEADER_BYTES,
                FileProblem::Truncated {
                    needed: total - payload_start,
                    available: len.saturating_sub(payload_start),
                },
            ));
        }
        if total < len {
            return Err(err(
                "section table",
                HEADER_BYTES,
                FileProblem::TrailingBytes { extra: len - total },
            ));
        }
    }

    // Every payload is read (and its checksum checked) before anything is built from it:
    // a count can only make the reader allocate once the bytes that must back it are here,
    // which matters when the input's size is not known and the table may promise bytes the
    // input does not hold.
    let mut payloads = Payloads::default();
    let mut skipped = Vec::new();
    for e in &entries {
        let name = section_name(e.kind);
        if is_ancillary(e.kind) {
            inp.section(name, e.len, e.crc, false, limits)?;
            skipped.push(e.kind);
            continue;
        }
        if e.kind == kind::TOPOLOGY && (e.len < 8 || !(e.len - 8).is_multiple_of(12)) {
            return Err(inconsistent(
                name,
                e.at,
                format!("section length {}, not 8 + 12 n for n faces", e.len),
            ));
        }
        let bytes = inp.section(name, e.len, e.crc, true, limits)?;
        if e.kind == kind::TOPOLOGY {
            // The counts, against this section's length and every later section's.
            let counts = Counts::read(&bytes, e.at)?;
            counts.check_table(&entries)?;
            payloads.counts = Some(counts);
        }
        payloads.put(e.kind, Payload { at: e.at, bytes });
    }
    // Nothing may follow the last section.
    let mut probe = [0u8; 1];
    loop {
        match inp.r.read(&mut probe) {
            Ok(0) => break,
            Ok(_) => {
                return Err(err(
                    "end of file",
                    inp.offset,
                    FileProblem::TrailingBytes { extra: 1 },
                ));
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(super::io_error("end of file", inp.offset, &e)),
        }
    }
    let built = payloads.build(limits)?;
    Ok(MeshFile {
        colors: built.colors,
        encoding: built.encoding,
        positions: built.positions,
        uvs: built.uvs,
        version: (major, minor),
        skipped,
    })
}

/// The critical sections in the order the format requires; `true` for the required ones.
const ORDER: [([u8; 4], bool); 5] = [
    (kind::TOPOLOGY, true),
    (kind::RESOLUTIONS, true),
    (kind::SAMPLES, true),
    (kind::POSITIONS, false),
    (kind::UVS, false),
];

/// Critical sections known, in order, each at most once, the required ones present;
/// ancillary ones anywhere.
fn check_order(entries: &[Entry]) -> Result<(), Error> {
    let mut next = 0;
    for (n, e) in entries.iter().enumerate() {
        let at = HEADER_BYTES + ENTRY_BYTES * n as u64;
        if is_ancillary(e.kind) {
            continue;
        }
        let Some(pos) = ORDER.iter().position(|(k, _)| *k == e.kind) else {
            return Err(inconsistent(
                "section table",
                at,
                format!(
                    "unknown critical section kind {:?}",
                    String::from_utf8_lossy(&e.kind)
                ),
            ));
        };
        if pos < next {
            return Err(inconsistent(
                "section table",
                at,
                format!(
                    "section {:?} repeated or out of order (topology, resolutions, samples, positions, uvs)",
                    String::from_utf8_lossy(&e.kind)
                ),
            ));
        }
        if let Some((k, _)) = ORDER[next..pos].iter().find(|(_, required)| *required) {
            return Err(inconsistent(
                "section table",
                at,
                format!(
                    "required section {:?} missing before {:?}",
                    String::from_utf8_lossy(k),
                    String::from_utf8_lossy(&e.kind)
                ),
            ));
        }
        next = pos + 1;
    }
    if let Some((k, _)) = ORDER[next..].iter().find(|(_, required)| *required) {
        return Err(inconsistent(
            "section table",
            HEADER_BYTES,
            format!("required section {:?} missing", String::from_utf8_lossy(k)),
        ));
    }
    Ok(())
}

/// The counts in the topology section's first 8 bytes: what every later section's length and
/// every structure the reader builds follow from.
#[derive(Clone, Copy)]
struct Counts {
    vertices: u32,
    faces: u32,
}

impl Counts {
    /// The counts of the topology payload `b` at `at` (its length already checked to be
    /// `8 + 12 n`), the face count against that length.
    fn read(b: &[u8], at: u64) -> Result<Counts, Error> {
        let mut f = Fields { bytes: b, at: 0 };
        let (vertices, faces) = (f.u32(), f.u32());
        let expected = 8 + 12 * u64::from(faces);
        expect_len(
            "topology",
            at,
            b.len() as u64,
            expected,
            &format!("{faces} faces"),
        )?;
        Ok(Counts { vertices, faces })
    }

    /// Every later section's length in the table against these counts, before anything
    /// proportional to them is allocated: the resolutions `4 + F`, the positions
    /// `8 + (12 or 24) V`, the UVs `4 + 24 F`, the samples at least their 16-byte header.
    fn check_table(self, entries: &[Entry]) -> Result<(), Error> {
        let (nv, nf) = (u64::from(self.vertices), u64::from(self.faces));
        for e in entries {
            let name = section_name(e.kind);
            match e.kind {
                kind::RESOLUTIONS => {
                    expect_len(name, e.at, e.len, 4 + nf, &format!("{nf} faces"))?;
                }
                kind::UVS => expect_len(name, e.at, e.len, 4 + 24 * nf, &format!("{nf} faces"))?,
                kind::POSITIONS if e.len != 8 + 12 * nv && e.len != 8 + 24 * nv => {
                    return Err(inconsistent(
                        name,
                        e.at,
                        format!(
                            "section length {}, but {nv} vertices make 8 + {nv} x (12 or 24) bytes",
                            e.len
                        ),
                    ));
                }
                kind::SAMPLES if e.len < 16 => {
                    return Err(inconsistent(
                        name,
                        e.at,
                        format!("section length {}, shorter than its 16-byte header", e.len),
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// A critical section's payload, its checksum checked, and where it starts.
struct Payload {
    at: u64,
    bytes: Vec<u8>,
}

/// The critical sections' payloads, read, and the topology's counts.
#[derive(Default)]
struct Payloads {
    counts: Option<Counts>,
    topology: Option<Payload>,
    resolutions: Option<Payload>,
    samples: Option<Payload>,
    positions: Option<Payload>,
    uvs: Option<Payload>,
}

/// What the reader builds from the payloads.
struct Built {
    colors: MeshColors,
    encoding: SampleEncoding,
    positions: Option<Positions>,
    uvs: Option<Vec<[Vec2; 3]>>,
}

/// The samples that [`MeshColors::with_shared`] of `topo` at `res` stores (each used vertex
/// once, each edge at the smallest level of its faces, each face interior at its own),
/// counted without allocating: the samples section's length is checked against it before the
/// colors are allocated.
fn stored_samples(topo: &Topology, res: &[Resolution]) -> u64 {
    let level = |f: u32| res[f as usize].log2();
    let vertices = (0..topo.vertex_count())
        .filter(|&v| !topo.vertex_edges(v).is_empty())
        .count() as u64;
    let edges: u64 = (0..topo.edge_count())
        .map(|e| {
            let k = topo.edge_faces(e).iter().map(|&(f, _)| level(f)).min();
            k.map_or(0, edge_level_len)
        })
        .sum();
    let faces: u64 = res.iter().map(|r| face_level_len(r.log2())).sum();
    vertices + edges + faces
}

impl Payloads {
    fn put(&mut self, k: [u8; 4], p: Payload) {
        let slot = match k {
            kind::TOPOLOGY => &mut self.topology,
            kind::RESOLUTIONS => &mut self.resolutions,
            kind::SAMPLES => &mut self.samples,
            kind::POSITIONS => &mut self.positions,
            kind::UVS => &mut self.uvs,
            _ => return,
        };
        *slot = Some(p);
    }

    /// The colors, positions and UVs, each section's payload dropped once it is decoded.
    fn build(self, limits: &Limits) -> Result<Built, Error> {
        // `check_order` demands topology, resolutions and samples.
        let (Some(counts), Some(topo_p), Some(res_p), Some(smpl_p)) =
            (self.counts, self.topology, self.resolutions, self.samples)
        else {
            return Err(inconsistent(
                "section table",
                HEADER_BYTES,
                "no topology, resolutions or samples section".into(),
            ));
        };
        let topo = Arc::new(topology(topo_p, counts, limits)?);
        let res = resolutions(res_p.at, &res_p.bytes, counts, limits)?;
        drop(res_p.bytes);
        // The samples the colors will hold, against the samples section's length, before
        // the colors are allocated.
        let n = stored_samples(&topo, &res);
        let len = smpl_p.bytes.len() as u64;
        let ok = SampleEncoding::ALL.iter().any(|enc| {
            n.checked_mul(enc.sample_bytes())
                .and_then(|b| b.checked_add(16))
                == Some(len)
        });
        if !ok {
            return Err(inconsistent(
                "samples",
                smpl_p.at,
                format!(
                    "section length {len}, but the topology and resolutions store {n} samples, which make 16 + {n} x (16, 8 or 4) bytes"
                ),
            ));
        }
        let mut colors =
            MeshColors::with_shared(topo, &res).map_err(|e| invalid("resolutions", res_p.at, e))?;
        drop(res);
        let encoding = samples(smpl_p.at, &smpl_p.bytes, &mut colors)?;
        drop(smpl_p.bytes);
        let nv = u64::from(counts.vertices);
        let positions = self
            .positions
            .map(|p| positions(p.at, &p.bytes, nv, limits))
            .transpose()?;
        let nf = u64::from(counts.faces);
        let uvs = self
            .uvs
            .map(|p| uvs(p.at, &p.bytes, nf, limits))
            .transpose()?;
        Ok(Built {
            colors,
            encoding,
            positions,
            uvs,
        })
    }
}

/// The topology of payload `p` (its counts read): the index buffer copied out, the payload
/// dropped, then the connectivity built.
fn topology(p: Payload, counts: Counts, limits: &Limits) -> Result<Topology, Error> {
    let name = "topology";
    let at = p.at;
    let mut faces = limits
        .vec_with_capacity::<[u32; 3]>("topology (bytes)", counts.faces.into())
        .map_err(|e| invalid(name, at, e))?;
    faces.extend(p.bytes[8..].chunks_exact(12).map(|t| {
        let mut g = Fields { bytes: t, at: 0 };
        [g.u32(), g.u32(), g.u32()]
    }));
    drop(p.bytes);
    Topology::with_limits(&faces, counts.vertices, *limits).map_err(|e| {
        // A face's error points at the face's indices.
        let face_at = match e {
            Error::VertexOutOfRange { face, .. } | Error::RepeatedVertex { face, .. } => {
                at + 8 + 12 * u64::from(face)
            }
            _ => at,
        };
        invalid(name, face_at, e)
    })
}

/// The per-face resolutions of payload `b` at `at` (its length `4 + F` checked).
fn resolutions(
    at: u64,
    b: &[u8],
    counts: Counts,
    limits: &Limits,
) -> Result<Vec<Resolution>, Error> {
    let name = "resolutions";
    let n = Fields { bytes: b, at: 0 }.u32();
    let nf = counts.faces;
    if n != nf {
        return Err(inconsistent(
            name,
            at,
            format!("{n} resolutions for {nf} faces"),
        ));
    }
    let mut res = limits
        .vec_with_capacity::<Resolution>("face resolutions (bytes)", nf.into())
        .map_err(|e| invalid(name, at, e))?;
    for (face, &k) in b[4..].iter().enumerate() {
        let r = Resolution::from_log2(k).map_err(|e| invalid(name, at + 4 + face as u64, e))?;
        res.push(r);
    }
    Ok(res)
}

/// Decodes the samples payload `b` at `at` into `mc` (whose stored samples its length was
/// checked against); returns the encoding.
fn samples(at: u64, b: &[u8], mc: &mut MeshColors) -> Result<SampleEncoding, Error> {
    let name = "samples";
    let mut f = Fields { bytes: b, at: 0 };
    let code = f.u32();
    let reserved = f.u32();
    let count = f.u64();
    let Some(enc) = SampleEncoding::from_code(code) else {
        return Err(inconsistent(
            name,
            at,
            format!("unknown sample encoding {code} (0 = f32, 1 = f16, 2 = sRGB 8-bit)"),
        ));
    };
    if reserved != 0 {
        return Err(inconsistent(
            name,
            at + 4,
            format!("reserved field is {reserved}, must be 0"),
        ));
    }
    let n = mc.stored_samples();
    if count != n {
        return Err(inconsistent(
            name,
            at + 8,
            format!("{count} samples declared, the topology and resolutions store {n}"),
        ));
    }
    let bps = enc.sample_bytes();
    expect_len(
        name,
        at,
        b.len() as u64,
        16 + n * bps,
        &format!("{n} samples of encoding {code}"),
    )?;
    let table = match enc {
        SampleEncoding::Srgb8 => srgb::decode_table(),
        _ => [0.0; 256],
    };
    let st = &mut mc.store;
    let slots = st
        .vertices
        .iter_mut()
        .chain(st.edges.iter_mut())
        .chain(st.faces.iter_mut());
    for (s, (slot, raw)) in slots.zip(b[16..].chunks_exact(bps as usize)).enumerate() {
        let c = decode_sample(enc, raw, &table);
        check_color("sample", s as u64, c)
            .map_err(|e| invalid(name, at + 16 + s as u64 * bps, e))?;
        *slot = c;
    }
    Ok(enc)
}

/// The vertex positions of payload `b` at `at` (its length `8 + (12 or 24) V` checked).
fn positions(at: u64, b: &[u8], nv: u64, limits: &Limits) -> Result<Positions, Error> {
    let name = "positions";
    let mut f = Fields { bytes: b, at: 0 };
    let precision = f.u32();
    let n = f.u32();
    if u64::from(n) != nv {
        return Err(inconsistent(
            name,
            at + 4,
            format!("{n} positions for {nv} vertices"),
        ));
    }
    Ok(match precision {
        0 => Positions::F32(read_positions(
            name,
            at,
            b,
            nv,
            limits,
            (12, "f32 positions"),
            |c| {
                let x = Vec3::new(f32_at(c, 0), f32_at(c, 4), f32_at(c, 8));
                x.is_finite().then_some(x)
            },
        )?),
        1 => Positions::F64(read_positions(
            name,
            at,
            b,
            nv,
            limits,
            (24, "f64 positions"),
            |c| {
                let x = DVec3::new(f64_at(c, 0), f64_at(c, 8), f64_at(c, 16));
                x.is_finite().then_some(x)
            },
        )?),
        other => {
            return Err(inconsistent(
                name,
                at,
                format!("unknown position precision {other} (0 = f32, 1 = f64)"),
            ));
        }
    })
}

/// The per-corner UVs of payload `b` at `at` (its length `4 + 24 F` checked).
fn uvs(at: u64, b: &[u8], nf: u64, limits: &Limits) -> Result<Vec<[Vec2; 3]>, Error> {
    let name = "uvs";
    let n = Fields { bytes: b, at: 0 }.u32();
    if u64::from(n) != nf {
        return Err(inconsistent(
            name,
            at,
            format!("{n} UV triples for {nf} faces"),
        ));
    }
    let mut uvs = limits
        .vec_with_capacity::<[Vec2; 3]>("face-corner UVs (bytes)", nf)
        .map_err(|e| invalid(name, at, e))?;
    for (face, c) in b[4..].chunks_exact(24).enumerate() {
        let t: [Vec2; 3] =
            core::array::from_fn(|k| Vec2::new(f32_at(c, 8 * k), f32_at(c, 8 * k + 4)));
        if !t.iter().all(|uv| uv.is_finite()) {
            return Err(invalid(
                name,
                at + 4 + 24 * face as u64,
                Error::NonFinite {
                    what: "face-corner UVs of face",
                    index: face,
                },
            ));
        }
        uvs.push(t);
    }
    Ok(uvs)
}

/// One sample's bytes (`enc.sample_bytes()` of them) as a color.
fn decode_sample(enc: SampleEncoding, raw: &[u8], srgb: &[f32; 256]) -> Color {
    match enc {
        SampleEncoding::F32 => Color::new(
            f32_at(raw, 0),
            f32_at(raw, 4),
            f32_at(raw, 8),
            f32_at(raw, 12),
        ),
        SampleEncoding::F16 => Color::from_array(core::array::from_fn(|k| {
            f16_bits_to_f32(u16::from_le_bytes([raw[2 * k], raw[2 * k + 1]]))
        })),
        SampleEncoding::Srgb8 => Color::new(
            srgb[raw[0] as usize],
            srgb[raw[1] as usize],
            srgb[raw[2] as usize],
            f32::from(raw[3]) / 255.0,
        ),
    }
}
