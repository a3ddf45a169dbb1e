//! The one error type of the crate and of every backend.

use alloc::boxed::Box;
use alloc::string::String;

/// Everything that can go wrong, in the data model and in a backend.
///
/// Variants name the offending item (face, vertex, query index) so that a caller with a large
/// mesh can find it. Nothing in this workspace panics on bad input: it returns one of these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The index buffer has no triangles.
    #[error("the mesh has no faces")]
    EmptyMesh,
    /// A face references a vertex index not below the vertex count.
    #[error("face {face} references vertex {vertex}, but the mesh has {vertex_count} vertices")]
    VertexOutOfRange {
        /// The face.
        face: u32,
        /// The vertex index it references.
        vertex: u32,
        /// The number of vertices.
        vertex_count: u32,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} repeats vertex {vertex}")]
    RepeatedVertex {
        /// The face.
        face: u32,
        /// The repeated vertex.
        vertex: u32,
    },
    /// A resolution that is zero, not a power of two, or above [`crate::Resolution::MAX`].
    #[error("invalid resolution {value}: {reason}")]
    InvalidResolution {
        /// The value given.
        value: u32,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A slice has the wrong length (one entry per face, per vertex, ...).
    #[error("{what}: expected {expected} entries, got {actual}")]
    LengthMismatch {
        /// What the slice holds.
        what: &'static str,
        /// The expected length.
        expected: usize,
        /// The length given.
        actual: usize,
    },
    /// A resolution exponent above [`crate::Resolution::MAX_LOG2`].
    #[error("invalid resolution 2^{log2}: the exponent is above {max}", max = crate::Resolution::MAX_LOG2)]
    InvalidResolutionLog2 {
        /// The exponent given.
        log2: u8,
    },
    /// A level (a resolution exponent) above the finest level of the face it is asked of.
    #[error("level {level} is above face {face}'s finest level {finest}")]
    LevelOutOfRange {
        /// The face.
        face: u32,
        /// The level asked for.
        level: u8,
        /// The face's finest level.
        finest: u8,
    },
    /// A face id not below the face count.
    #[error("face {face} is out of range: the mesh has {faces} faces")]
    FaceOutOfRange {
        /// The face id.
        face: u32,
        /// The number of faces.
        faces: u32,
    },
    /// An edge id not below the edge count.
    #[error("edge {edge} is out of range: the mesh has {edges} edges")]
    EdgeOutOfRange {
        /// The edge id.
        edge: u32,
        /// The number of edges.
        edges: u32,
    },
    /// A vertex id not below the vertex count.
    #[error("vertex {vertex} is out of range: the mesh has {vertices} vertices")]
    VertexIdOutOfRange {
        /// The vertex id.
        vertex: u32,
        /// The number of vertices.
        vertices: u32,
    },
    /// A lattice index `(i, j)` outside the face at its resolution (`i + j > R`).
    #[error("sample ({i}, {j}) is outside face {face} of resolution {resolution}")]
    SampleOutOfRange {
        /// The face.
        face: u32,
        /// First lattice index.
        i: u32,
        /// Second lattice index.
        j: u32,
        /// The face's resolution.
        resolution: u32,
    },
    /// The lattice point lies on an edge stored at a coarser resolution than the face (the
    /// edge rule), so its color is interpolated, not stored, and cannot be set.
    #[error(
        "sample ({i}, {j}) of face {face} lies on an edge of coarser resolution: it is derived, not stored"
    )]
    DerivedSample {
        /// The face.
        face: u32,
        /// First lattice index.
        i: u32,
        /// Second lattice index.
        j: u32,
    },
    /// A NaN or infinite value where a finite one is needed.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// What holds the value (a color, a position, a query's barycentrics).
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// A finite value beyond what the library accepts (a color channel past
    /// [`crate::limits::MAX_COLOR`], ...).
    #[error("{what} {index} is {value:e}, beyond the limit of +-{limit:e}")]
    ValueOutOfRange {
        /// What holds the value.
        what: &'static str,
        /// Its index (a face, a vertex, a sample).
        index: u64,
        /// The value.
        value: f64,
        /// The largest magnitude accepted.
        limit: f64,
    },
    /// A value refused at one sample of a face: `error` says what is wrong with it (a color
    /// channel not finite, [`Error::NonFinite`], or beyond
    /// [`crate::limits::MAX_COLOR`], [`Error::ValueOutOfRange`], with the channel as index).
    #[error("sample ({i}, {j}) of face {face}: {error}")]
    AtSample {
        /// The face.
        face: u32,
        /// First lattice index.
        i: u32,
        /// Second lattice index.
        j: u32,
        /// What is wrong with the value.
        #[source]
        error: Box<Error>,
    },
    /// A query that cannot be answered.
    #[error("query {index}: {reason}")]
    InvalidQuery {
        /// The query's index in the batch.
        index: usize,
        /// Why.
        reason: &'static str,
    },
    /// The output slice does not match the query batch.
    #[error("output has {actual} colors for {expected} queries")]
    OutputLength {
        /// The number of queries.
        expected: usize,
        /// The output length.
        actual: usize,
    },
    /// A size over a limit (a device limit, a texture dimension, an index range).
    #[error("{what} is {size}, over the limit of {limit}")]
    TooLarge {
        /// What is too large.
        what: &'static str,
        /// The size requested.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// The backend cannot do what was asked (a filter, a format, a feature); the message says
    /// what is missing.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A malformed input file (OBJ, ...), with the reason.
    #[error("malformed input: {0}")]
    Malformed(String),
    /// A backend failure a caller cannot foresee: no adapter, device lost, out of memory.
    #[error("backend error: {0}")]
    Backend(String),
    /// A `.meshcolors` file that cannot be read or written (the `file` feature): the section
    /// and the absolute byte offset in the file where the problem is, and what it is.
    #[error("meshcolors file, {section} at byte {offset}: {problem}")]
    File {
        /// The part of the file: `"header"`, `"section table"`, or a section's name
        /// (`"topology"`, `"resolutions"`, `"samples"`, `"positions"`, `"uvs"`, ...).
        section: &'static str,
        /// Byte offset from the start of the file.
        offset: u64,
        /// What is wrong.
        problem: FileProblem,
    },
    /// A render triangle mapped onto a color mesh
    /// ([`RenderMesh::map_onto`](crate::render_mesh::RenderMesh::map_onto)) that the color
    /// faces searched do not cover exactly once: `covered` is the fraction of its area the
    /// pieces cut from them cover (below 1: part of it maps to no face searched; above 1:
    /// regions of folded faces overlap).
    #[error(
        "render triangle {triangle}: the color faces searched cover {covered} of its area, not all of it once"
    )]
    NotCovered {
        /// The render triangle.
        triangle: u32,
        /// The fraction of its area covered.
        covered: f64,
    },
}

/// What is wrong with a `.meshcolors` file ([`Error::File`]); the format is specified in
/// `docs/file-format.md`. Defined without the `file` feature too, so that [`Error`] has the
/// same shape whatever the features.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FileProblem {
    /// The first 8 bytes are not the format's magic.
    #[error("not a meshcolors file (wrong magic)")]
    WrongMagic,
    /// A major version this reader does not know (newer, or 0).
    #[error("format version {major}.{minor}, this reader reads major version {supported}")]
    UnsupportedVersion {
        /// The file's major version.
        major: u16,
        /// The file's minor version.
        minor: u16,
        /// The major version this reader reads.
        supported: u16,
    },
    /// The file ends before the bytes its header declares.
    #[error("truncated: {needed} more bytes expected, {available} available")]
    Truncated {
        /// Bytes still expected from this offset.
        needed: u64,
        /// Bytes there were.
        available: u64,
    },
    /// Bytes after the last section the header declares.
    #[error("{extra} bytes after the last section")]
    TrailingBytes {
        /// How many (at least).
        extra: u64,
    },
    /// A stored CRC-32 differs from the one computed over the bytes it covers.
    #[error("checksum mismatch: stored {stored:#010x}, computed {computed:#010x}")]
    Checksum {
        /// The CRC-32 in the file.
        stored: u32,
        /// The CRC-32 of the bytes read.
        computed: u32,
    },
    /// A field with a value the format does not define, or that contradicts another field
    /// (a count, a length, an encoding, a section order); the message says which.
    #[error("{0}")]
    Inconsistent(String),
    /// The bytes are well formed but the data model refuses what they say (an index out of
    /// range, a resolution exponent past 13, a NaN color, a size over the [`crate::Limits`]).
    #[error("{0}")]
    Invalid(#[source] Box<Error>),
    /// The reader or writer failed (not an end of file: that is [`FileProblem::Truncated`]).
    #[error("I/O error: {0}")]
    Io(String),
}
