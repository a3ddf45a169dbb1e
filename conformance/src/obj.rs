//! Loading a user's OBJ file into a scene.
//!
//! # What is read
//! The parser is `meshcolors-asset`'s OBJ importer ([`meshcolors_asset::import::obj`]), so
//! that the suite loads a file exactly as the library's users do: every error names the file,
//! the line and the element; faces index positions (a UV or normal seam does not split a
//! vertex); polygons are triangulated as a fan from their first vertex; `o` and `g` start a
//! new model and all models are merged into one mesh. Of what it reads the suite uses the
//! positions and triangles only: colors are procedural ([`procedural_color`]). A file parsed
//! from bytes ([`parse_obj`]) reads no `mtllib`; a file loaded from a path ([`load_obj`])
//! reads its MTL files and textures too (which only the importer's summary sees).
//!
//! Equal positions are one vertex (the importer's weld), triangles that repeat a vertex are
//! dropped and counted, vertices no face uses are left out. Elements are numbered from 1 in
//! messages, as OBJ indices are.
//!
//! # Limits
//! Every array the importer grows is checked against [`Limits::max_bytes`] before it grows,
//! and grown with `try_reserve`: a file that would need more is an [`ObjErrorKind::Limit`],
//! never an abort. A mesh may have at most `u32::MAX` vertices (the core's index type).
//!
//! # Scenes
//! [`obj_scene`] first moves the mesh into the cube `[-1, 1]^3` (centred, uniformly scaled,
//! in `f64`), so that the rasterizer, the camera and a GPU renderer see the same well-scaled
//! geometry whatever the file's scale or offset (a triangle at `1e-30` or at `+-3e38` renders
//! as one at 1); colors come from [`procedural_color`] of the position normalised to the
//! bounding box, which the scaling does not change.

use std::path::Path;

use glam::{DVec3, Vec3};
use meshcolors::{Color, Error, FilterSet, Limits, Resolution};
use meshcolors_asset::import::{self, ImportError};
use meshcolors_asset::{Asset, ImportOptions};

use crate::Camera;
use crate::scene::{IMAGE_SIZE, Mesh, Scene, SceneDesc};

/// What is wrong with an OBJ file: the importer's error kinds. Vertices and faces are numbered
/// from 1, in file order. [`obj_scene`] adds [`ObjErrorKind::Mesh`] for a mesh the core or the
/// rasterizer refuses.
pub use meshcolors_asset::import::ImportErrorKind as ObjErrorKind;

/// A mesh read from an OBJ file.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    /// The name of the file (its path as given), for messages.
    pub file: String,
    /// The merged geometry: the vertices some face uses, in file order, and the triangles.
    pub mesh: Mesh,
    /// Models (`o`/`g` groups with faces) merged.
    pub models: usize,
    /// Triangles dropped because they repeat a vertex (zero-area after triangulation, or after
    /// equal positions became one vertex).
    pub dropped_degenerate: usize,
    /// Vertices defined in the file that no face uses (left out of `mesh`).
    pub unused_vertices: usize,
    /// Vertices merged into an earlier vertex at the same position.
    pub welded: usize,
}

/// Why an OBJ file cannot be used, with where: [`ObjError::file`] and, for an error on one
/// statement, its [`ObjError::line`] (from 1).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {kind}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ObjError {
    /// The file (as given to [`load_obj`] or [`parse_obj`]; for an error in an MTL file it
    /// reads, that file).
    pub file: String,
    /// The line of the offending statement, when there is one.
    pub line: Option<usize>,
    /// What is wrong.
    pub kind: ObjErrorKind,
}

impl From<ImportError> for ObjError {
    fn from(e: ImportError) -> Self {
        ObjError {
            line: e.line(),
            file: e.file,
            kind: e.kind,
        }
    }
}

fn obj_mesh(asset: Asset) -> ObjMesh {
    ObjMesh {
        file: asset.source,
        mesh: Mesh {
            positions: asset.positions,
            faces: asset.faces,
        },
        models: asset.summary.parts,
        dropped_degenerate: asset.summary.degenerate_dropped,
        unused_vertices: asset.summary.unused_vertices,
        welded: asset.summary.welded,
    }
}

fn options(limits: &Limits) -> ImportOptions {
    ImportOptions {
        limits: *limits,
        ..ImportOptions::default()
    }
}

/// Parses the OBJ text `bytes` of the file named `file` (the name is only used in errors),
/// under `limits`.
///
/// Errors: an [`ObjError`] naming `file`, the line and the element: a vertex that is not
/// three finite `f32` numbers, a face with fewer than three vertices or an index that is not
/// an integer or refers to no vertex defined before it, a file without faces or with only
/// degenerate ones, and memory or vertex counts over the limits (see
/// [`meshcolors_asset::import::obj::parse`]). Never panics, on any bytes.
pub fn parse_obj_with(file: &str, bytes: &[u8], limits: &Limits) -> Result<ObjMesh, ObjError> {
    Ok(obj_mesh(import::obj::parse(
        file,
        bytes,
        None,
        &options(limits),
    )?))
}

/// [`parse_obj_with`] under [`Limits::DEFAULT`].
pub fn parse_obj(file: &str, bytes: &[u8]) -> Result<ObjMesh, ObjError> {
    parse_obj_with(file, bytes, &Limits::DEFAULT)
}

/// Reads and parses an OBJ file under `limits`: errors as [`parse_obj_with`], and
/// [`ObjErrorKind::Read`] when the file cannot be read, [`ObjErrorKind::Limit`] when it is
/// larger than the limit (checked before reading it).
pub fn load_obj_with(path: &Path, limits: &Limits) -> Result<ObjMesh, ObjError> {
    Ok(obj_mesh(import::obj::load(path, &options(limits))?))
}

/// [`load_obj_with`] under [`Limits::DEFAULT`].
pub fn load_obj(path: &Path) -> Result<ObjMesh, ObjError> {
    load_obj_with(path, &Limits::DEFAULT)
}

/// The color of a point at position `p` normalised to the mesh's bounding box (each coordinate
/// in `[0, 1]`), computed in `f64`:
///
/// - red `0.5 + 0.5 sin(2 pi (3 x + y))`, green `0.5 + 0.5 sin(2 pi (5 y - 2 z))`: smooth bands
///   at two scales;
/// - blue: a 3D checker of 8 cells per axis, 0.9 or 0.1;
/// - alpha 1.
///
/// Every channel is in `[0, 1]` for any finite `p` (and outside the box too: the bands and the
/// checker repeat).
pub fn procedural_color(p: DVec3) -> Color {
    use std::f64::consts::TAU;
    let cells = (p * 8.0).floor();
    // Saturating casts: any finite `p` gives some parity, none panics.
    let parity = (cells.x as i64)
        .wrapping_add(cells.y as i64)
        .wrapping_add(cells.z as i64)
        .rem_euclid(2);
    Color::new(
        (0.5 + 0.5 * (TAU * (3.0 * p.x + p.y)).sin()) as f32,
        (0.5 + 0.5 * (TAU * (5.0 * p.y - 2.0 * p.z)).sin()) as f32,
        if parity == 0 { 0.9 } else { 0.1 },
        1.0,
    )
}

/// The bounding box of `positions` in `f64`; `None` without positions.
fn bounds_f64(positions: &[Vec3]) -> Option<(DVec3, DVec3)> {
    let first = positions.first()?.as_dvec3();
    Some(positions.iter().fold((first, first), |(lo, hi), p| {
        (lo.min(p.as_dvec3()), hi.max(p.as_dvec3()))
    }))
}

/// `positions` moved into the cube `[-1, 1]^3`: centred on the bounding box and scaled by 2
/// over its largest side, in `f64` (a single point stays where the centre goes).
pub fn normalized_positions(positions: &[Vec3]) -> Vec<Vec3> {
    let Some((lo, hi)) = bounds_f64(positions) else {
        return Vec::new();
    };
    let centre = (lo + hi) * 0.5;
    let side = (hi - lo).max_element();
    let scale = if side > 0.0 { 2.0 / side } else { 1.0 };
    positions
        .iter()
        .map(|p| ((p.as_dvec3() - centre) * scale).as_vec3())
        .collect()
}

/// A scene of `obj` at uniform `resolution`, all filters, colors from [`procedural_color`],
/// framed from the direction `(1, 0.6, 1.4)`. The geometry is first moved into `[-1, 1]^3`
/// ([`normalized_positions`]; see the [module docs](self)).
///
/// Errors: [`ObjErrorKind::Mesh`] naming the file, with the error of [`Scene::build`] (e.g. a
/// mesh whose size the core refuses).
pub fn obj_scene(name: &str, obj: ObjMesh, resolution: Resolution) -> Result<Scene, ObjError> {
    let file = obj.file;
    let scene_err = |e| ObjError {
        file: file.clone(),
        line: None,
        kind: ObjErrorKind::Mesh(e),
    };
    let positions = normalized_positions(&obj.mesh.positions);
    let (lo, hi) = bounds_f64(&positions).ok_or_else(|| scene_err(Error::EmptyMesh))?;
    // A flat mesh has a zero side: that coordinate is then constant, and normalised to 0.
    let side = hi - lo;
    let extent = DVec3::select(side.cmpgt(DVec3::ZERO), side, DVec3::ONE);
    let camera = Camera::framing(
        lo.as_vec3(),
        hi.as_vec3(),
        Vec3::new(1.0, 0.6, 1.4),
        IMAGE_SIZE,
        IMAGE_SIZE,
    );
    let faces = obj.mesh.faces.len();
    Scene::build(
        SceneDesc {
            name,
            description: "user OBJ, procedural colors",
            mesh: Mesh {
                positions,
                faces: obj.mesh.faces,
            },
            resolutions: vec![resolution; faces],
            camera,
            filters: FilterSet::ALL,
            overrides: Vec::new(),
        },
        |s| procedural_color((s.position - lo) / extent),
    )
    .map_err(scene_err)
}
