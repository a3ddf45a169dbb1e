//! Why a file cannot be imported, and where.

use meshcolors::Error;

use super::access::AccessError;

/// An import that failed: the file, where in it ([`ImportError::location`]) and what is wrong
/// ([`ImportError::kind`]).
///
/// Displays as `file: kind` or `file:location: kind`, in one line, e.g.
/// `box.obj:line 12: face 3 references vertex 9, but 8 vertices are defined before it` or
/// `Box.gltf:mesh 0 primitive 1 accessor 3 index 7: index 24 is past the 24 vertices`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {kind}", location.as_ref().map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ImportError {
    /// The file the error is in, as given (for an MTL error, the MTL file; for a glTF buffer or
    /// image that cannot be read, the glTF file, with the URI in the kind).
    pub file: String,
    /// Where in the file: `line N` (OBJ and MTL, from 1), or the glTF element path such as
    /// `mesh 0 primitive 1 accessor 3 index 7`, `node 4`, `buffer 0`. `None` for an error
    /// about the whole file.
    pub location: Option<String>,
    /// What is wrong.
    pub kind: ImportErrorKind,
}

impl ImportError {
    /// An error in `file` at `location`.
    pub fn new(file: impl Into<String>, location: Option<String>, kind: ImportErrorKind) -> Self {
        ImportError {
            file: file.into(),
            location,
            kind,
        }
    }

    /// The line of an OBJ or MTL error: `N` when [`ImportError::location`] is `line N`,
    /// else `None`.
    pub fn line(&self) -> Option<usize> {
        self.location
            .as_deref()?
            .strip_prefix("line ")?
            .parse()
            .ok()
    }
}

/// What `axis` of a vertex names: a position coordinate or a color channel.
fn component(axis: char) -> &'static str {
    if matches!(axis, 'x' | 'y' | 'z' | 'w') {
        "coordinate"
    } else {
        "color channel"
    }
}

/// What is wrong with a file. Elements are numbered as their format numbers them in messages:
/// OBJ vertices, faces and lines from 1, glTF indices from 0.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImportErrorKind {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Read(String),
    /// A file the asset refers to (or the file itself, when it is not a regular file) that the
    /// [file-access policy](super::access) refuses: the reference, what it resolved to and
    /// the rule it broke.
    #[error("{0}")]
    Access(Box<AccessError>),
    /// The file name's extension is not one the importer knows (or its support is not
    /// compiled in).
    #[error("unknown file type {extension:?}: expected .obj, .gltf or .glb{}", if *.compiled { "" } else { " (not compiled in)" })]
    UnknownFormat {
        /// The extension as written (empty when there is none).
        extension: String,
        /// `false` when the extension is known but its feature (`obj`, `gltf`) is off.
        compiled: bool,
    },
    /// An [`ImportOptions`](crate::ImportOptions) value that cannot be used.
    #[error("bad option: {0}")]
    BadOption(String),
    /// The file needs more memory than the [`Limits`](meshcolors::Limits) of the
    /// [`ImportOptions`](crate::ImportOptions) allow, or more vertices than `u32` indices reach
    /// ([`Error::TooLarge`]).
    #[error("{0}")]
    Limit(Error),
    /// No faces at all (nor points or lines).
    #[error("no faces")]
    NoFaces,
    /// Points or lines but no triangle: nothing mesh colors can hold.
    #[error("no triangles: only {points} points and {lines} line segments, which are dropped")]
    OnlyPointsAndLines {
        /// Points dropped.
        points: usize,
        /// Line segments dropped.
        lines: usize,
    },
    /// Every triangle repeats a vertex (before or after the weld).
    #[error("all {faces} triangles repeat a vertex (degenerate)")]
    AllDegenerate {
        /// Triangles dropped.
        faces: usize,
    },
    /// The file was read, but the core refuses its mesh. The importers do not return it; it is
    /// for callers that build core structures from an [`Asset`](crate::Asset) (e.g. with
    /// [`to_topology`](super::to_topology)) and report the refusal with the file's name.
    #[error("the mesh cannot be used: {0}")]
    Mesh(Error),

    /// OBJ: a `v` statement that is not 3, 4 (`x y z w`), 6 (`x y z r g b`) or 7
    /// (`x y z r g b a`) numbers.
    #[error("vertex {vertex}: {reason}")]
    BadVertex {
        /// The vertex (from 1).
        vertex: usize,
        /// Why.
        reason: String,
    },
    /// A position coordinate or a vertex color channel that is NaN or infinite (OBJ: as
    /// written, e.g. `nan`, `inf`; glTF: the float read).
    #[error("vertex {vertex}: {} {axis} is {value}, not finite", component(*axis))]
    NonFinite {
        /// The vertex (OBJ: from 1; glTF: the element of the accessor, from 0).
        vertex: usize,
        /// `'x'`, `'y'`, `'z'`, or a color channel `'r'`, `'g'`, `'b'`, `'a'`.
        axis: char,
        /// The value as written (OBJ) or printed (glTF).
        value: String,
    },
    /// A finite coordinate that rounds past the `f32` range (about `+-3.4e38`), as written
    /// (OBJ) or after the node transforms (glTF).
    #[error(
        "vertex {vertex}: {} {axis} is {value:e}, beyond the f32 range of +-{:e}",
        component(*axis),
        f32::MAX
    )]
    OutOfRange {
        /// The vertex (OBJ: from 1; glTF: the element of the accessor, from 0).
        vertex: usize,
        /// `'x'`, `'y'`, `'z'`, or a color channel `'r'`, `'g'`, `'b'`, `'a'`.
        axis: char,
        /// The value.
        value: f64,
    },
    /// OBJ: a `vt` statement that is not one to three finite numbers.
    #[error("texture coordinate {index}: {reason}")]
    BadTexcoord {
        /// The texture coordinate (from 1).
        index: usize,
        /// Why.
        reason: String,
    },
    /// OBJ: an `f` statement with fewer than three vertices, an index that is not an integer,
    /// or corners that disagree on which attributes they have.
    #[error("face {face}: {reason}")]
    BadFace {
        /// The face (the `f` statement, from 1).
        face: usize,
        /// Why.
        reason: String,
    },
    /// OBJ: a face's position index that refers to no vertex defined before the face.
    #[error("face {face} references vertex {index}, but {vertices} vertices are defined before it")]
    IndexOutOfRange {
        /// The face (the `f` statement, from 1).
        face: usize,
        /// The index as written.
        index: i64,
        /// Vertices defined before the face.
        vertices: usize,
    },
    /// OBJ: a face's texture coordinate or normal index that refers to none defined before
    /// the face.
    #[error("face {face} references {attribute} {index}, but {defined} are defined before it")]
    AttributeIndexOutOfRange {
        /// The face (the `f` statement, from 1).
        face: usize,
        /// `"texture coordinate"` or `"normal"`.
        attribute: &'static str,
        /// The index as written.
        index: i64,
        /// How many of that attribute are defined before the face.
        defined: usize,
    },
    /// MTL: a statement of a material that cannot be read (a color that is not numbers, ...).
    #[error("material {material:?}: {reason}")]
    BadMaterial {
        /// The material (`newmtl` name; empty before the first `newmtl`).
        material: String,
        /// Why.
        reason: String,
    },

    /// glTF: the file is not valid glTF 2.0 (JSON syntax, schema, references, GLB framing),
    /// as the `gltf` crate or this importer's own checks found.
    #[error("invalid glTF: {0}")]
    Gltf(String),
    /// glTF: a file of another version than 2.0 (`asset.version` of the JSON, or a GLB header's
    /// version): glTF 1.0 has another schema, which this importer does not read.
    #[error(
        "glTF {0} is not supported: only glTF 2.0 is (convert the file, e.g. with gltf-pipeline)"
    )]
    GltfVersion(String),
    /// glTF: the file requires an extension this importer does not implement (e.g.
    /// `KHR_draco_mesh_compression`).
    #[error("requires the unsupported extension {0}")]
    UnsupportedExtension(String),
    /// glTF: a buffer the geometry needs cannot be had (a missing file, a bad data URI, a
    /// buffer shorter than its `byteLength`).
    #[error("{what}: {reason}")]
    Resource {
        /// The buffer, with its URI when it has one.
        what: String,
        /// Why.
        reason: String,
    },
    /// glTF: an accessor that cannot be read as what it is used for (its type, its component
    /// type, its bounds in the buffer view and buffer, a count that disagrees with the
    /// positions').
    #[error("{0}")]
    BadAccessor(String),
    /// glTF: a vertex index past the primitive's vertices.
    #[error("index {index} is past the {vertices} vertices")]
    VertexIndexOutOfRange {
        /// The index value.
        index: u64,
        /// The primitive's vertex count (its `POSITION` accessor's count).
        vertices: usize,
    },
    /// glTF: the node hierarchy is not a forest (a node reached twice: a cycle, or a node with
    /// two parents), or a node's transform is not finite.
    #[error("{0}")]
    BadNode(String),
}
