//! Loading a user's OBJ file into a scene.
//!
//! # What is read
//! The parser is the suite's own, so that every error can name the file, the line and the
//! element; it reads only what mesh colors need:
//! - `v x y z [w]` (and the `v x y z r g b` extension): the first three numbers, the position.
//! - `f a b c ...`: a polygon of at least three vertices, each `v`, `v/vt`, `v//vn` or
//!   `v/vt/vn`; only the position index is used. Indices start at 1; a negative index counts
//!   back from the last vertex defined so far (`-1` is the last). An index must refer to a
//!   vertex defined before the face, as the OBJ format says. Polygons are triangulated as a
//!   fan from their first vertex.
//! - `o` and `g` start a new model; all models are merged into one mesh.
//! - Everything else (`vt`, `vn`, `l`, `p`, `s`, `mtllib`, `usemtl`, comments, unknown
//!   statements) is skipped: colors are procedural ([`procedural_color`]).
//!
//! Triangles that repeat a vertex (zero area by construction, as a fan of a polygon with a
//! repeated index gives) are dropped and counted; vertices no face uses are left out. Elements
//! are numbered from 1 in messages, as OBJ indices are.
//!
//! # Limits
//! Every array the parser grows is checked against [`Limits::max_bytes`] before it grows, and
//! grown with `try_reserve`: a file that would need more is an [`ObjErrorKind::Limit`], never
//! an abort. A mesh may have at most `u32::MAX` vertices (the core's index type).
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

use crate::Camera;
use crate::scene::{IMAGE_SIZE, Mesh, Scene, SceneDesc};

/// A mesh read from an OBJ file.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    /// The name of the file (its path as given), for messages.
    pub file: String,
    /// The merged geometry: the vertices some face uses, in file order, and the triangles.
    pub mesh: Mesh,
    /// Models (`o`/`g` groups with faces) merged.
    pub models: usize,
    /// Triangles dropped because they repeat a vertex (zero-area after triangulation).
    pub dropped_degenerate: usize,
    /// Vertices defined in the file that no face uses (left out of `mesh`).
    pub unused_vertices: usize,
}

/// Why an OBJ file cannot be used, with where: [`ObjError::file`] and, for an error on one
/// statement, its [`ObjError::line`] (from 1).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {kind}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ObjError {
    /// The file (as given to [`load_obj`] or [`parse_obj`]).
    pub file: String,
    /// The line of the offending statement, when there is one.
    pub line: Option<usize>,
    /// What is wrong.
    pub kind: ObjErrorKind,
}

/// What is wrong with an OBJ file. Vertices and faces are numbered from 1, in file order.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ObjErrorKind {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Read(String),
    /// A `v` statement that is not three to seven numbers.
    #[error("vertex {vertex}: {reason}")]
    BadVertex {
        /// The vertex.
        vertex: usize,
        /// Why.
        reason: String,
    },
    /// A coordinate that is NaN or infinite (as written, e.g. `nan`, `inf`).
    #[error("vertex {vertex}: coordinate {axis} is {value}, not finite")]
    NonFinite {
        /// The vertex.
        vertex: usize,
        /// `'x'`, `'y'` or `'z'`.
        axis: char,
        /// The value as written.
        value: String,
    },
    /// A finite coordinate that rounds past the `f32` range (about `+-3.4e38`) of positions.
    #[error(
        "vertex {vertex}: coordinate {axis} is {value:e}, beyond the f32 range of +-{:e}",
        f32::MAX
    )]
    OutOfRange {
        /// The vertex.
        vertex: usize,
        /// `'x'`, `'y'` or `'z'`.
        axis: char,
        /// The value.
        value: f64,
    },
    /// An `f` statement with fewer than three vertices or an index that is not an integer.
    #[error("face {face}: {reason}")]
    BadFace {
        /// The face (the `f` statement, from 1).
        face: usize,
        /// Why.
        reason: String,
    },
    /// A face index that refers to no vertex defined before the face.
    #[error("face {face} references vertex {index}, but {vertices} vertices are defined before it")]
    IndexOutOfRange {
        /// The face (the `f` statement, from 1).
        face: usize,
        /// The index as written.
        index: i64,
        /// Vertices defined before the face.
        vertices: usize,
    },
    /// No `f` statement.
    #[error("no faces")]
    NoFaces,
    /// Every triangle repeats a vertex.
    #[error("all {faces} triangles repeat a vertex (degenerate)")]
    AllDegenerate {
        /// Triangles dropped.
        faces: usize,
    },
    /// The file needs more memory than [`Limits::max_bytes`], or more vertices than `u32`
    /// indices reach ([`Error::TooLarge`]).
    #[error("{0}")]
    Limit(Error),
    /// The mesh was read but the scene could not be built from it (the core or the
    /// rasterizer refused it).
    #[error("the mesh cannot be used: {0}")]
    Scene(Error),
}

/// Grows `v` by one element, checking the new length against `limits` first and reserving
/// with `try_reserve` (at most doubling, never past the limit).
fn push<T>(v: &mut Vec<T>, x: T, what: &'static str, limits: &Limits) -> Result<(), Error> {
    if v.len() == v.capacity() {
        let size = std::mem::size_of::<T>().max(1) as u64;
        let need = v.len() as u64 + 1;
        limits.check(what, need, size)?;
        let most = limits.max_bytes.min(isize::MAX as u64) / size;
        let want = (v.len() as u64)
            .saturating_mul(2)
            .max(64)
            .min(most)
            .max(need);
        v.try_reserve_exact((want - v.len() as u64) as usize)
            .map_err(|_| Error::TooLarge {
                what,
                size: want.saturating_mul(size),
                limit: limits.max_bytes,
            })?;
    }
    v.push(x);
    Ok(())
}

fn utf8(token: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(token)
        .map_err(|_| format!("{:?} is not UTF-8 text", token.escape_ascii().to_string()))
}

struct Parser<'a> {
    file: &'a str,
    limits: &'a Limits,
    /// Every `v`, in file order.
    positions: Vec<Vec3>,
    /// Triangles, as 0-based indices into `positions`.
    faces: Vec<[u32; 3]>,
    face_statements: usize,
    dropped: usize,
    models: usize,
    group_has_faces: bool,
    line: usize,
}

impl Parser<'_> {
    fn err(&self, kind: ObjErrorKind) -> ObjError {
        ObjError {
            file: self.file.to_string(),
            line: Some(self.line),
            kind,
        }
    }

    fn vertex<'t>(&mut self, mut tokens: impl Iterator<Item = &'t [u8]>) -> Result<(), ObjError> {
        let vertex = self.positions.len() + 1;
        let mut p = [0f32; 3];
        for (n, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
            let Some(t) = tokens.next() else {
                return Err(self.err(ObjErrorKind::BadVertex {
                    vertex,
                    reason: format!("{n} coordinates, expected 3"),
                }));
            };
            let s =
                utf8(t).map_err(|reason| self.err(ObjErrorKind::BadVertex { vertex, reason }))?;
            let x: f64 = s.parse().map_err(|_| {
                self.err(ObjErrorKind::BadVertex {
                    vertex,
                    reason: format!("coordinate {axis} {s:?} is not a number"),
                })
            })?;
            if !x.is_finite() {
                return Err(self.err(ObjErrorKind::NonFinite {
                    vertex,
                    axis,
                    value: s.to_string(),
                }));
            }
            // Rounded to the nearest f32: past `f32::MAX` by more than half an ulp it is inf.
            let y = x as f32;
            if !y.is_finite() {
                return Err(self.err(ObjErrorKind::OutOfRange {
                    vertex,
                    axis,
                    value: x,
                }));
            }
            p[n] = y;
        }
        // `w`, or the `r g b` extension: numbers, but not used.
        if let Some(extra) = tokens.nth(4) {
            let reason = format!(
                "more than 7 numbers (from {:?})",
                extra.escape_ascii().to_string()
            );
            return Err(self.err(ObjErrorKind::BadVertex { vertex, reason }));
        }
        if self.positions.len() >= u32::MAX as usize {
            return Err(self.err(ObjErrorKind::Limit(Error::TooLarge {
                what: "OBJ vertex count",
                size: self.positions.len() as u64 + 1,
                limit: u64::from(u32::MAX),
            })));
        }
        push(
            &mut self.positions,
            Vec3::from(p),
            "OBJ positions",
            self.limits,
        )
        .map_err(|e| self.err(ObjErrorKind::Limit(e)))
    }

    /// The 0-based vertex of one index token of face `face`.
    fn index(&self, face: usize, token: &[u8]) -> Result<u32, ObjError> {
        let bad = |reason: String| self.err(ObjErrorKind::BadFace { face, reason });
        let s = utf8(token).map_err(bad)?;
        let v = s.split('/').next().unwrap_or_default();
        let index: i64 = v
            .parse()
            .map_err(|_| bad(format!("vertex index {s:?} is not an integer")))?;
        let defined = self.positions.len();
        let out_of_range = || {
            self.err(ObjErrorKind::IndexOutOfRange {
                face,
                index,
                vertices: defined,
            })
        };
        let resolved = match index {
            0 => return Err(bad("vertex index 0 (OBJ indices start at 1)".into())),
            i if i > 0 => i - 1,
            i => (defined as i64).checked_add(i).ok_or_else(out_of_range)?,
        };
        if resolved < 0 || resolved >= defined as i64 {
            return Err(out_of_range());
        }
        // `defined <= u32::MAX`, so the index fits.
        Ok(resolved as u32)
    }

    fn face<'t>(&mut self, tokens: impl Iterator<Item = &'t [u8]>) -> Result<(), ObjError> {
        self.face_statements += 1;
        let face = self.face_statements;
        let mut first = None;
        let mut prev = None;
        let mut count = 0usize;
        for t in tokens {
            let v = self.index(face, t)?;
            count += 1;
            match (first, prev) {
                (None, _) => first = Some(v),
                (Some(_), None) => prev = Some(v),
                (Some(a), Some(b)) => {
                    if a == b || b == v || v == a {
                        self.dropped += 1;
                    } else {
                        push(&mut self.faces, [a, b, v], "OBJ triangles", self.limits)
                            .map_err(|e| self.err(ObjErrorKind::Limit(e)))?;
                    }
                    prev = Some(v);
                }
            }
        }
        if count < 3 {
            return Err(self.err(ObjErrorKind::BadFace {
                face,
                reason: format!("{count} vertices, expected at least 3"),
            }));
        }
        self.group_has_faces = true;
        Ok(())
    }

    fn statement(&mut self, line: &[u8]) -> Result<(), ObjError> {
        let line = match line.iter().position(|&b| b == b'#') {
            Some(c) => &line[..c],
            None => line,
        };
        let mut tokens = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        match tokens.next() {
            Some(b"v") => self.vertex(tokens),
            Some(b"f") => self.face(tokens),
            Some(b"o" | b"g") => {
                if self.group_has_faces {
                    self.models += 1;
                    self.group_has_faces = false;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Parses the OBJ text `bytes` of the file named `file` (the name is only used in errors),
/// under `limits`.
///
/// Errors: an [`ObjError`] naming `file`, the line and the element: a vertex that is not
/// three finite `f32` numbers, a face with fewer than three vertices or an index that is not
/// an integer or refers to no vertex defined before it, a file without faces or with only
/// degenerate ones, and memory or vertex counts over the limits. Never panics, on any bytes.
pub fn parse_obj_with(file: &str, bytes: &[u8], limits: &Limits) -> Result<ObjMesh, ObjError> {
    let mut p = Parser {
        file,
        limits,
        positions: Vec::new(),
        faces: Vec::new(),
        face_statements: 0,
        dropped: 0,
        models: 0,
        group_has_faces: false,
        line: 0,
    };
    for (n, line) in bytes.split(|&b| b == b'\n').enumerate() {
        p.line = n + 1;
        p.statement(line)?;
    }
    let whole = |kind| ObjError {
        file: file.to_string(),
        line: None,
        kind,
    };
    if p.faces.is_empty() {
        return Err(whole(if p.dropped > 0 {
            ObjErrorKind::AllDegenerate { faces: p.dropped }
        } else {
            ObjErrorKind::NoFaces
        }));
    }
    let models = p.models + usize::from(p.group_has_faces);
    // Keep the vertices some face uses, in file order: an unused vertex would only widen the
    // bounding box the camera frames.
    let mut remap: Vec<u32> = Vec::new();
    limits
        .check("OBJ vertex map", p.positions.len() as u64, 4)
        .and_then(|()| {
            remap
                .try_reserve_exact(p.positions.len())
                .map_err(|_| Error::TooLarge {
                    what: "OBJ vertex map",
                    size: p.positions.len() as u64 * 4,
                    limit: limits.max_bytes,
                })
        })
        .map_err(|e| whole(ObjErrorKind::Limit(e)))?;
    remap.resize(p.positions.len(), u32::MAX);
    for t in &p.faces {
        for &v in t {
            remap[v as usize] = 0;
        }
    }
    let mut kept = 0u32;
    let mut positions = Vec::new();
    for (v, slot) in remap.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = kept;
            kept += 1;
            push(&mut positions, p.positions[v], "OBJ positions", limits)
                .map_err(|e| whole(ObjErrorKind::Limit(e)))?;
        }
    }
    let mut faces = p.faces;
    for t in &mut faces {
        *t = t.map(|v| remap[v as usize]);
    }
    Ok(ObjMesh {
        file: file.to_string(),
        unused_vertices: p.positions.len() - positions.len(),
        mesh: Mesh { positions, faces },
        models,
        dropped_degenerate: p.dropped,
    })
}

/// [`parse_obj_with`] under [`Limits::DEFAULT`].
pub fn parse_obj(file: &str, bytes: &[u8]) -> Result<ObjMesh, ObjError> {
    parse_obj_with(file, bytes, &Limits::DEFAULT)
}

/// Reads and parses an OBJ file under `limits`: errors as [`parse_obj_with`], and
/// [`ObjErrorKind::Read`] when the file cannot be read, [`ObjErrorKind::Limit`] when it is
/// larger than the limit (checked before reading it).
pub fn load_obj_with(path: &Path, limits: &Limits) -> Result<ObjMesh, ObjError> {
    let file = path.display().to_string();
    let err = |kind| ObjError {
        file: file.clone(),
        line: None,
        kind,
    };
    let len = std::fs::metadata(path)
        .map_err(|e| err(ObjErrorKind::Read(e.to_string())))?
        .len();
    limits
        .check("OBJ file", len, 1)
        .map_err(|e| err(ObjErrorKind::Limit(e)))?;
    let bytes = std::fs::read(path).map_err(|e| err(ObjErrorKind::Read(e.to_string())))?;
    parse_obj_with(&file, &bytes, limits)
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
/// Errors: [`ObjErrorKind::Scene`] naming the file, with the error of [`Scene::build`] (e.g. a
/// mesh whose size the core refuses).
pub fn obj_scene(name: &str, obj: ObjMesh, resolution: Resolution) -> Result<Scene, ObjError> {
    let file = obj.file;
    let scene_err = |e| ObjError {
        file: file.clone(),
        line: None,
        kind: ObjErrorKind::Scene(e),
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
