//! The `.meshcolors` file format: mesh colors (topology, per-face resolutions, every stored
//! sample) with optional vertex positions and per-corner UVs, written to any
//! [`std::io::Write`] and read back from any [`std::io::Read`].
//!
//! The format is specified byte by byte in `docs/file-format.md` (in the repository); this
//! module is its reference implementation. In short: an 8-byte magic, a version, a section
//! table (kind, CRC-32, length per section) protected by its own CRC-32, then the sections
//! back to back. Samples are stored in the order [`MeshColors`] keeps them (vertices, edges
//! in canonical direction at their stored level, face interiors row by row), as `f32`
//! (bit-exact), `f16` or UNORM8 sRGB ([`SampleEncoding`]).
//!
//! # Why a feature
//! The crate is `no_std` + `alloc` so that it can run where there is no file system and no
//! `std::io`. Reading and writing files needs `std::io`, so it lives behind the `file`
//! feature (which turns on `std`): a `no_std` user compiles none of it, and the core gains no
//! dependency (the CRC-32 and the sRGB curve are here, a few lines each). The error types it
//! reports ([`Error::File`], [`FileProblem`]) are defined without the feature, so that
//! [`Error`] has one shape.
//!
//! # Reading hostile files
//! [`read()`] checks every length against what the earlier bytes imply and against the
//! [`Limits`] before allocating; [`read_with_len`] (and [`load`], which asks the file system)
//! also checks the declared total against the file's size first, so a header that claims more
//! than the file holds is refused before anything is read past the section table. Without a
//! size, a section is read in chunks of at most 64 KiB, so the memory held never runs more
//! than a chunk ahead of the bytes actually present. Every byte of a file is covered by a
//! checksum or checked for an exact value: truncation, a flipped byte, a newer major version
//! or a foreign file is an [`Error::File`] naming the section and the byte offset, never a
//! panic.
//!
//! A file whose checksums hold may still state counts its sections contradict. Every count
//! that sizes an allocation is cross-checked against the section table before anything
//! proportional to it is allocated, and refused as [`FileProblem::Inconsistent`] at the
//! contradicting section's offset:
//! - the face count `F` against the topology section's length (`8 + 12 F`);
//! - once the topology's counts are read, and before the topology is built, the table's
//!   lengths of the resolutions (`4 + F`), the positions (`8 + 12 V` or `8 + 24 V`: so a
//!   vertex count `V` is paid for by the file when it has positions), the UVs (`4 + 24 F`)
//!   and the samples (at least their 16-byte header);
//! - before the colors are allocated, the samples the topology and the resolution exponents
//!   store ([`MeshColors::stored_samples`], counted without allocating) against the samples
//!   section's length (`16 + 16, 8 or 4` bytes a sample): every exponent at 13 in a small file
//!   is refused there, not after allocating gigabytes;
//! - every count a section repeats (resolutions, samples, positions, UVs) against the count it
//!   repeats.
//!
//! And nothing is built from a count until every critical section's bytes have been read and
//! their checksums checked, so a stream whose table promises sections it does not hold
//! allocates nothing for them: it ends [`FileProblem::Truncated`].
//!
//! # Mip levels
//! A file holds the finest samples only; the mip chain is a deterministic function of them
//! ([`MipChain::try_build`], the same bits on every platform), rebuilt on load by
//! [`MeshFile::mips`]. Version 1 defines no mip section (see the specification for why).
//!
//! # Memory
//! For an input of `N` bytes (those actually read, when the size is not known) whose topology
//! declares `V` vertices, the reader never holds more heap than
//!
//! ```text
//! peak <= 15 N + 13 V' + 68 KiB     V' = 0 when the file has a positions section, else V
//! ```
//!
//! the [`MeshFile`] it returns included ([`load`] adds its 8 KiB read buffer). With
//! positions, `V` is paid for by the file (12 or 24 bytes a vertex, which `15 N` covers); the
//! format allows vertices no face uses, and without positions nothing in the file pays for
//! them: they cost the data model 13 bytes each (4 in the [`Topology`](crate::Topology), 9
//! in the [`MeshColors`]), bounded only by the [`Limits`] (which bound every structure on top
//! of this). The derivation, with `T = 8 + 12 F` the topology section's length and
//! `E <= 3 F` edges:
//! - the critical sections' payloads are held until each is decoded: at most `N` (exactly
//!   their lengths with the size known; up to twice, growing by doubling, without);
//! - building the topology: the index buffer copied out (`12 F`) and the build
//!   ([`Topology::with_limits`](crate::Topology::with_limits): at most `168 F + 8 V + 8`),
//!   beside the other payloads: at most `N + 14 T + 8 V`, the largest term (`180 F = 15 T -
//!   120`), hence the `15`;
//! - then the topology held (`60 F + 20 E + 4 V + 8 <= 10 T + 4 V`), the colors (9 bytes a
//!   vertex, edge and face, `<= 3 T + 9 V`, and 16 bytes a sample: at most 4 times the
//!   samples section, whose length the count was checked against), the positions and UVs
//!   (each as long as its section, beside it while decoded): at most `13 T + 6 x samples +
//!   2 x (positions + UVs + resolutions) + 13 V`;
//! - `68 KiB`: the 64 KiB chunk an ancillary section is checked through, and the section
//!   table.
//!
//! `core/tests/file_hostile.rs` measures the bound with a counting allocator. The mip chain
//! is not built by the reader: [`MeshFile::mips`] allocates at most 14 times the colors'
//! samples (a vertex keeps its every level, 14 at most; an edge's levels take at most twice
//! its finest, a face interior's three times) plus 9 bytes an element.
//!
//! The writer holds a 64 KiB buffer and encodes every section twice (once for its checksum,
//! once to write it) instead of holding it.

mod atomic;
mod crc32;
mod read;
mod write;

use std::path::Path;

use glam::{DVec3, Vec2, Vec3};

use crate::{Error, FileProblem, Limits, MeshColors, MipChain};

pub use atomic::{AtomicFile, AtomicFileError, TargetKind};
pub use crc32::crc32;
pub use read::{read, read_with_len};
// The curve lives outside this feature (`crate::srgb`); read and write reach it as `super::srgb`.
use crate::srgb;
pub use crate::srgb::{srgb_decode, srgb_encode};
pub use write::write;

/// The first 8 bytes of every file: `\x89 M C L \r \n \x1a \n`. The non-ASCII first byte and
/// the line endings catch a file that went through a text-mode transfer.
pub const MAGIC: [u8; 8] = *b"\x89MCL\r\n\x1a\n";

/// The major version this module writes and reads. A reader refuses any other major version;
/// a newer minor version only adds ancillary sections, which it skips.
pub const VERSION_MAJOR: u16 = 1;

/// The minor version this module writes.
pub const VERSION_MINOR: u16 = 0;

/// The most sections a file may declare (the table is read before anything is allocated).
pub const MAX_SECTIONS: u32 = 64;

/// Bytes before the section table: magic, major, minor, section count.
pub const HEADER_BYTES: u64 = 16;

/// Bytes of one section-table entry: kind, CRC-32, length.
pub const ENTRY_BYTES: u64 = 16;

/// Section kinds (four ASCII bytes). An uppercase first letter marks a critical section, one
/// a reader must understand; a lowercase first letter (bit `0x20` set) an ancillary one, which
/// a reader that does not know it skips after checking its checksum.
pub mod kind {
    /// Topology: vertex count, face count, index buffer.
    pub const TOPOLOGY: [u8; 4] = *b"TOPO";
    /// Per-face resolution exponents.
    pub const RESOLUTIONS: [u8; 4] = *b"RESL";
    /// The stored samples.
    pub const SAMPLES: [u8; 4] = *b"SMPL";
    /// Vertex positions (optional).
    pub const POSITIONS: [u8; 4] = *b"POSN";
    /// Per-corner UVs (optional).
    pub const UVS: [u8; 4] = *b"UVCO";
}

/// How the samples are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SampleEncoding {
    /// RGBA as IEEE binary32: bit-exact, 16 bytes a sample.
    #[default]
    F32,
    /// RGBA as IEEE binary16, rounded to nearest even: 8 bytes a sample; error at most half
    /// an `f16` ulp (`2^-11 |c|`, or `2^-25` below `2^-14`). Channels that round past 65504
    /// are refused by the writer.
    F16,
    /// RGB through the sRGB transfer curve and alpha linearly, each rounded to 8 bits: 4 bytes
    /// a sample; error at most half a code step through the curve. Channels outside `[0, 1]`
    /// are refused by the writer.
    Srgb8,
}

impl SampleEncoding {
    /// Every encoding, in the order of their codes.
    pub const ALL: [SampleEncoding; 3] = [
        SampleEncoding::F32,
        SampleEncoding::F16,
        SampleEncoding::Srgb8,
    ];

    /// The code the file stores (`0`, `1`, `2`).
    pub fn code(self) -> u32 {
        match self {
            SampleEncoding::F32 => 0,
            SampleEncoding::F16 => 1,
            SampleEncoding::Srgb8 => 2,
        }
    }

    /// The encoding of a code, if the format defines it.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.code() == code)
    }

    /// Bytes per stored sample (four channels).
    pub fn sample_bytes(self) -> u64 {
        match self {
            SampleEncoding::F32 => 16,
            SampleEncoding::F16 => 8,
            SampleEncoding::Srgb8 => 4,
        }
    }
}

/// Vertex positions, one per vertex of the topology, at the precision the file stores.
#[derive(Debug, Clone, PartialEq)]
pub enum Positions {
    /// `f32` per coordinate (code 0).
    F32(Vec<Vec3>),
    /// `f64` per coordinate (code 1).
    F64(Vec<DVec3>),
}

impl Positions {
    /// The number of positions.
    pub fn len(&self) -> usize {
        match self {
            Positions::F32(p) => p.len(),
            Positions::F64(p) => p.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The positions widened (or kept) to `f64`.
    pub fn to_f64(&self) -> Vec<DVec3> {
        match self {
            Positions::F32(p) => p.iter().map(|v| v.as_dvec3()).collect(),
            Positions::F64(p) => p.clone(),
        }
    }
}

/// What [`write()`] stores besides the colors.
#[derive(Debug, Clone, Copy, Default)]
pub struct WriteOptions<'a> {
    /// How the samples are stored.
    pub encoding: SampleEncoding,
    /// Vertex positions, one per vertex (finite), or none.
    pub positions: Option<&'a Positions>,
    /// UVs per face corner (`[corner 0, 1, 2]` of each face, finite), or none. Per corner, not
    /// per vertex, so that a UV seam (one vertex, different UVs on each side) is kept.
    pub uvs: Option<&'a [[Vec2; 3]]>,
}

/// What [`read()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    /// The colors, under the [`Limits`] given to the reader (in their topology).
    pub colors: MeshColors,
    /// How the file stored the samples.
    pub encoding: SampleEncoding,
    /// The vertex positions, if the file has them.
    pub positions: Option<Positions>,
    /// The per-corner UVs, if the file has them.
    pub uvs: Option<Vec<[Vec2; 3]>>,
    /// The file's version, `(major, minor)`.
    pub version: (u16, u16),
    /// The kinds of the ancillary sections the reader did not know and skipped (their
    /// checksums were checked), in file order: nothing is dropped without a trace.
    pub skipped: Vec<[u8; 4]>,
}

impl MeshFile {
    /// The mip chain of the colors, rebuilt ([`MipChain::try_build`]): the same bits as the
    /// writer's chain when the samples are `f32`.
    pub fn mips(&self) -> Result<MipChain, Error> {
        MipChain::try_build(&self.colors)
    }
}

/// Writes `colors` to the file at `path` through a buffer, atomically ([`AtomicFile`]): to a
/// new temporary file in the same folder, synced and renamed over `path` when complete, so that
/// a failure leaves no partial file and an existing file untouched; an existing file's
/// permissions are kept. Returns the bytes written.
///
/// Errors: those of [`write()`], and [`Error::File`] with [`FileProblem::Io`] when the file
/// cannot be created, written, synced or renamed, or when `path` names something other than a
/// regular file or a new path (a directory, a symbolic link, a FIFO, a device: refused, not
/// replaced).
pub fn save(
    path: impl AsRef<Path>,
    colors: &MeshColors,
    options: &WriteOptions<'_>,
) -> Result<u64, Error> {
    let f = AtomicFile::create(path.as_ref()).map_err(|e| io_error("header", 0, &e.into()))?;
    let mut w = std::io::BufWriter::new(f);
    let n = write(colors, options, &mut w)?;
    let f = w
        .into_inner()
        .map_err(|e| io_error("header", n, e.error()))?;
    f.commit().map_err(|e| io_error("header", n, &e.into()))?;
    Ok(n)
}

/// Reads the file at `path` under `limits`, checking the declared size against the file's
/// size first ([`read_with_len`]).
pub fn load(path: impl AsRef<Path>, limits: &Limits) -> Result<MeshFile, Error> {
    let f = std::fs::File::open(path.as_ref()).map_err(|e| io_error("header", 0, &e))?;
    let len = f.metadata().map_err(|e| io_error("header", 0, &e))?.len();
    read_with_len(std::io::BufReader::new(f), len, limits)
}

/// An I/O failure at `offset` of `section`.
pub(crate) fn io_error(section: &'static str, offset: u64, e: &std::io::Error) -> Error {
    Error::File {
        section,
        offset,
        problem: FileProblem::Io(format!("{:?}: {e}", e.kind())),
    }
}

/// The name of a section kind in errors.
pub(crate) fn section_name(kind: [u8; 4]) -> &'static str {
    match kind {
        kind::TOPOLOGY => "topology",
        kind::RESOLUTIONS => "resolutions",
        kind::SAMPLES => "samples",
        kind::POSITIONS => "positions",
        kind::UVS => "uvs",
        k if is_ancillary(k) => "ancillary section",
        _ => "unknown section",
    }
}

/// Whether a kind is ancillary (lowercase first letter).
pub(crate) fn is_ancillary(kind: [u8; 4]) -> bool {
    kind[0].is_ascii_lowercase()
}
