//! The writer: two passes over each section (checksum and length, then the bytes), so that
//! nothing but a 64 KiB buffer is held.

use std::io::Write;

use super::crc32::Crc32;
use super::{
    ENTRY_BYTES, HEADER_BYTES, MAGIC, Positions, SampleEncoding, VERSION_MAJOR, VERSION_MINOR,
    WriteOptions, io_error, kind, section_name, srgb,
};
use crate::layout::{F16_MAX, f16_bits_to_f32, f32_to_f16_bits};
use crate::{Color, Error, MeshColors};

/// Where a section's bytes go: the checksum pass or the file.
trait Sink {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error>;
}

/// The first pass: CRC-32 and length.
struct Measure {
    crc: Crc32,
    len: u64,
}

impl Sink for Measure {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error> {
        self.crc.update(bytes);
        self.len += bytes.len() as u64;
        Ok(())
    }
}

/// The second pass: buffered writes, the offset kept for errors.
struct Out<'w, W: Write> {
    w: &'w mut W,
    buf: Vec<u8>,
    offset: u64,
    section: &'static str,
}

const CHUNK: usize = 64 << 10;

impl<W: Write> Out<'_, W> {
    fn flush(&mut self) -> Result<(), Error> {
        self.w
            .write_all(&self.buf)
            .map_err(|e| io_error(self.section, self.offset, &e))?;
        self.offset += self.buf.len() as u64;
        self.buf.clear();
        Ok(())
    }
}

impl<W: Write> Sink for Out<'_, W> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if self.buf.len() + bytes.len() > CHUNK {
            self.flush()?;
        }
        self.buf.extend_from_slice(bytes);
        Ok(())
    }
}

/// One section to write.
#[derive(Clone, Copy)]
enum Section<'a> {
    Topology,
    Resolutions,
    Samples(SampleEncoding),
    Positions(&'a Positions),
    Uvs(&'a [[glam::Vec2; 3]]),
}

impl Section<'_> {
    fn kind(&self) -> [u8; 4] {
        match self {
            Section::Topology => kind::TOPOLOGY,
            Section::Resolutions => kind::RESOLUTIONS,
            Section::Samples(_) => kind::SAMPLES,
            Section::Positions(_) => kind::POSITIONS,
            Section::Uvs(_) => kind::UVS,
        }
    }

    /// Feeds the section's bytes to `s`, in the order of the specification.
    fn emit(&self, mc: &MeshColors, s: &mut impl Sink) -> Result<(), Error> {
        let topo = mc.topology();
        match *self {
            Section::Topology => {
                s.put(&topo.vertex_count().to_le_bytes())?;
                s.put(&topo.face_count().to_le_bytes())?;
                for f in topo.faces() {
                    for v in f {
                        s.put(&v.to_le_bytes())?;
                    }
                }
            }
            Section::Resolutions => {
                s.put(&topo.face_count().to_le_bytes())?;
                for chunk in mc.store.face_k.chunks(CHUNK) {
                    s.put(chunk)?;
                }
            }
            Section::Samples(enc) => {
                s.put(&enc.code().to_le_bytes())?;
                s.put(&0u32.to_le_bytes())?;
                s.put(&mc.stored_samples().to_le_bytes())?;
                let st = &mc.store;
                let samples = st.vertices.iter().chain(&st.edges).chain(&st.faces);
                for (n, &c) in samples.enumerate() {
                    encode_sample(enc, n as u64, c, s)?;
                }
            }
            Section::Positions(p) => match p {
                Positions::F32(p) => {
                    s.put(&0u32.to_le_bytes())?;
                    s.put(&(p.len() as u32).to_le_bytes())?;
                    for v in p {
                        for x in v.to_array() {
                            s.put(&x.to_le_bytes())?;
                        }
                    }
                }
                Positions::F64(p) => {
                    s.put(&1u32.to_le_bytes())?;
                    s.put(&(p.len() as u32).to_le_bytes())?;
                    for v in p {
                        for x in v.to_array() {
                            s.put(&x.to_le_bytes())?;
                        }
                    }
                }
            },
            Section::Uvs(uvs) => {
                s.put(&(uvs.len() as u32).to_le_bytes())?;
                for corners in uvs {
                    for uv in corners {
                        s.put(&uv.x.to_le_bytes())?;
                        s.put(&uv.y.to_le_bytes())?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// Encodes sample `n` (file order); [`Error::ValueOutOfRange`] for a channel the encoding
/// cannot hold (an `f16` past 65504 after rounding, an sRGB channel outside `[0, 1]`).
fn encode_sample(enc: SampleEncoding, n: u64, c: Color, s: &mut impl Sink) -> Result<(), Error> {
    let a = c.to_array();
    match enc {
        SampleEncoding::F32 => {
            let mut b = [0u8; 16];
            for (k, x) in a.iter().enumerate() {
                b[4 * k..4 * k + 4].copy_from_slice(&x.to_le_bytes());
            }
            s.put(&b)
        }
        SampleEncoding::F16 => {
            let mut b = [0u8; 8];
            for (k, &x) in a.iter().enumerate() {
                let h = f32_to_f16_bits(x);
                if !f16_bits_to_f32(h).is_finite() {
                    return Err(Error::ValueOutOfRange {
                        what: "sample (f16 encoding; file order)",
                        index: n,
                        value: f64::from(x),
                        limit: f64::from(F16_MAX),
                    });
                }
                b[2 * k..2 * k + 2].copy_from_slice(&h.to_le_bytes());
            }
            s.put(&b)
        }
        SampleEncoding::Srgb8 => {
            let mut b = [0u8; 4];
            for (k, &x) in a.iter().enumerate() {
                if !(0.0..=1.0).contains(&x) {
                    return Err(Error::ValueOutOfRange {
                        what: "sample (sRGB 8-bit encoding, range [0, 1]; file order)",
                        index: n,
                        value: f64::from(x),
                        limit: 1.0,
                    });
                }
                b[k] = if k < 3 {
                    srgb::srgb_encode(x)
                } else {
                    // Alpha is linear: round(255 a), half up, as `TexelFormat::Rgba8Unorm`.
                    crate::math::floor(x * 255.0 + 0.5) as u8
                };
            }
            s.put(&b)
        }
    }
}

/// Writes `colors` (and the positions and UVs of `options`) as a `.meshcolors` file to `w`;
/// returns the bytes written. Nothing is written before every section has been encoded once,
/// so a value the encoding cannot hold is refused with nothing written.
///
/// Errors: [`Error::LengthMismatch`] for positions not one per vertex or UVs not one triple
/// per face; [`Error::NonFinite`] for a non-finite position or UV; [`Error::ValueOutOfRange`]
/// for a sample the encoding cannot hold (`index` is its place in the file's sample order);
/// [`Error::File`] with [`crate::FileProblem::Io`] when `w` fails.
pub fn write(
    colors: &MeshColors,
    options: &WriteOptions<'_>,
    mut w: impl Write,
) -> Result<u64, Error> {
    let topo = colors.topology();
    let mut sections = vec![
        Section::Topology,
        Section::Resolutions,
        Section::Samples(options.encoding),
    ];
    if let Some(p) = options.positions {
        let nv = topo.vertex_count() as usize;
        if p.len() != nv {
            return Err(Error::LengthMismatch {
                what: "vertex positions",
                expected: nv,
                actual: p.len(),
            });
        }
        let bad = match p {
            Positions::F32(p) => p.iter().position(|v| !v.is_finite()),
            Positions::F64(p) => p.iter().position(|v| !v.is_finite()),
        };
        if let Some(index) = bad {
            return Err(Error::NonFinite {
                what: "vertex position",
                index,
            });
        }
        sections.push(Section::Positions(p));
    }
    if let Some(uvs) = options.uvs {
        let nf = topo.face_count() as usize;
        if uvs.len() != nf {
            return Err(Error::LengthMismatch {
                what: "face-corner UVs",
                expected: nf,
                actual: uvs.len(),
            });
        }
        if let Some(index) = uvs.iter().position(|t| !t.iter().all(|uv| uv.is_finite())) {
            return Err(Error::NonFinite {
                what: "face-corner UVs of face",
                index,
            });
        }
        sections.push(Section::Uvs(uvs));
    }

    // Pass 1: checksums and lengths (and every value checked) before a byte is written.
    let mut table = Vec::with_capacity(sections.len());
    for s in &sections {
        let mut m = Measure {
            crc: Crc32::new(),
            len: 0,
        };
        s.emit(colors, &mut m)?;
        table.push((s.kind(), m.crc.finish(), m.len));
    }

    // Pass 2: header, table, its checksum, the sections.
    let mut out = Out {
        w: &mut w,
        buf: Vec::with_capacity(CHUNK),
        offset: 0,
        section: "header",
    };
    let mut head = Vec::with_capacity((HEADER_BYTES + ENTRY_BYTES * table.len() as u64) as usize);
    head.extend_from_slice(&MAGIC);
    head.extend_from_slice(&VERSION_MAJOR.to_le_bytes());
    head.extend_from_slice(&VERSION_MINOR.to_le_bytes());
    head.extend_from_slice(&(table.len() as u32).to_le_bytes());
    for &(k, crc, len) in &table {
        head.extend_from_slice(&k);
        head.extend_from_slice(&crc.to_le_bytes());
        head.extend_from_slice(&len.to_le_bytes());
    }
    let head_crc = super::crc32(&head);
    out.put(&head)?;
    out.put(&head_crc.to_le_bytes())?;
    for s in &sections {
        out.flush()?;
        out.section = section_name(s.kind());
        s.emit(colors, &mut out)?;
    }
    out.flush()?;
    Ok(out.offset)
}
