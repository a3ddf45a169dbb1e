//! Loading a user's OBJ file into a scene.
//!
//! The file is read with `tobj` (polygons triangulated, one index per vertex), every model in
//! it merged into one mesh. Colors come from [`procedural_color`], a fixed function of the
//! position normalised to the mesh's bounding box, so any mesh gets detail at every scale; the
//! camera frames the bounding box ([`Camera::framing`]).

use std::io::BufRead;
use std::path::Path;

use glam::Vec3;
use meshcolors::{Color, Error, FilterSet, Resolution};

use crate::Camera;
use crate::scene::{IMAGE_SIZE, Mesh, Scene, SceneDesc};

/// A mesh read from an OBJ file.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    /// The merged geometry.
    pub mesh: Mesh,
    /// Models (`o`/`g` groups) merged.
    pub models: usize,
    /// Faces dropped because they repeat a vertex (zero-area after triangulation).
    pub dropped_degenerate: usize,
}

fn options() -> tobj::LoadOptions {
    tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..tobj::LoadOptions::default()
    }
}

/// Parses OBJ text. Materials are not read (colors are procedural).
///
/// Errors: [`Error::Malformed`] for anything `tobj` rejects (unparsable numbers, face indices
/// out of bounds), for a file with no faces, for indices past the positions, and for
/// non-finite positions.
pub fn parse_obj(reader: &mut impl BufRead) -> Result<ObjMesh, Error> {
    let (models, _materials) =
        tobj::load_obj_buf(reader, &options(), |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| Error::Malformed(format!("OBJ: {e}")))?;
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    let mut dropped = 0;
    for (m, model) in models.iter().enumerate() {
        let mesh = &model.mesh;
        if mesh.positions.len() % 3 != 0 {
            return Err(Error::Malformed(format!(
                "OBJ model {m}: {} position coordinates, not a multiple of 3",
                mesh.positions.len()
            )));
        }
        let base = positions.len();
        let count = mesh.positions.len() / 3;
        for (v, p) in mesh.positions.chunks_exact(3).enumerate() {
            let p = Vec3::new(p[0], p[1], p[2]);
            if !p.is_finite() {
                return Err(Error::Malformed(format!(
                    "OBJ model {m}: vertex {v} is not finite"
                )));
            }
            positions.push(p);
        }
        if mesh.indices.len() % 3 != 0 {
            return Err(Error::Malformed(format!(
                "OBJ model {m}: {} indices after triangulation, not a multiple of 3",
                mesh.indices.len()
            )));
        }
        for (f, tri) in mesh.indices.chunks_exact(3).enumerate() {
            if let Some(&bad) = tri.iter().find(|&&i| i as usize >= count) {
                return Err(Error::Malformed(format!(
                    "OBJ model {m}: face {f} references vertex {bad}, but the model has {count}"
                )));
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
                dropped += 1;
                continue;
            }
            let t = [tri[0], tri[1], tri[2]].map(|i| (i as usize + base) as u32);
            faces.push(t);
        }
    }
    if faces.is_empty() {
        return Err(Error::Malformed(if dropped > 0 {
            format!("OBJ: all {dropped} faces are degenerate")
        } else {
            "OBJ: no faces".into()
        }));
    }
    Ok(ObjMesh {
        mesh: Mesh { positions, faces },
        models: models.len(),
        dropped_degenerate: dropped,
    })
}

/// Reads and parses an OBJ file. Errors as [`parse_obj`], and [`Error::Malformed`] naming the
/// file when it cannot be read.
pub fn load_obj(path: &Path) -> Result<ObjMesh, Error> {
    let bytes = std::fs::read(path)
        .map_err(|e| Error::Malformed(format!("cannot read {}: {e}", path.display())))?;
    parse_obj(&mut bytes.as_slice())
}

/// The color of a point at position `p` normalised to the mesh's bounding box (each coordinate
/// in `[0, 1]`):
///
/// - red `0.5 + 0.5 sin(2 pi (3 x + y))`, green `0.5 + 0.5 sin(2 pi (5 y - 2 z))`: smooth bands
///   at two scales;
/// - blue: a 3D checker of 8 cells per axis, 0.9 or 0.1;
/// - alpha 1.
pub fn procedural_color(p: Vec3) -> Color {
    use std::f32::consts::TAU;
    let cells = (p * 8.0).floor();
    let parity = (cells.x + cells.y + cells.z) as i64 % 2;
    Color::new(
        0.5 + 0.5 * (TAU * (3.0 * p.x + p.y)).sin(),
        0.5 + 0.5 * (TAU * (5.0 * p.y - 2.0 * p.z)).sin(),
        if parity == 0 { 0.9 } else { 0.1 },
        1.0,
    )
}

/// A scene of `obj` at uniform `resolution`, all filters, colors from [`procedural_color`],
/// framed from the direction `(1, 0.6, 1.4)`.
///
/// Errors: those of [`Scene::build`] (typed; e.g. a mesh whose faces the core rejects).
pub fn obj_scene(name: &str, obj: ObjMesh, resolution: Resolution) -> Result<Scene, Error> {
    let (lo, hi) = obj
        .mesh
        .bounds()
        .ok_or_else(|| Error::Malformed("OBJ: no vertices".into()))?;
    let extent = (hi - lo).max(Vec3::splat(1e-12));
    let camera = Camera::framing(lo, hi, Vec3::new(1.0, 0.6, 1.4), IMAGE_SIZE, IMAGE_SIZE);
    let faces = obj.mesh.faces.len();
    Scene::build(
        SceneDesc {
            name,
            description: "user OBJ, procedural colors",
            mesh: obj.mesh,
            resolutions: vec![resolution; faces],
            camera,
            filters: FilterSet::ALL,
            overrides: Vec::new(),
        },
        |s| procedural_color((s.position - lo) / extent),
    )
}
