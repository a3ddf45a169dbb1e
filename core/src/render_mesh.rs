//! Render meshes: draw a finer mesh than the one that holds the colors.
//!
//! The colors live on a coarse *color mesh* (a [`Topology`] and its [`MeshColors`]); the
//! geometry drawn is a finer *render mesh* whose every triangle lies in one color face. Each
//! render corner carries its render position and the `(color face, barycentrics)` it maps to,
//! so a renderer interpolates the color barycentrics over the render triangle and samples the
//! coarse colors there. Both barycentrics and the hardware path's 4D layout coordinate are
//! affine over a color face, so a render triangle inside one face needs nothing but other
//! per-corner values: the exact path interpolates [`RenderCorner::bary`], the hardware path
//! the layout coordinate at those barycentrics ([`RenderMesh::hardware_coord`]), and the level
//! of detail follows from their screen derivatives as on the color mesh. This is the seed's
//! point: "the number of duplicated colors can be minimized by defining mesh colors using a
//! lower-resolution version of the mesh than the tessellated mesh used for rendering".
//!
//! # Building one
//! - [`RenderMesh::subdivide`] / [`RenderMesh::subdivide_displaced`]: `k` levels of uniform
//!   subdivision of every color face (`4^k` render triangles per face, corners at the
//!   barycentrics `(2^k - i - j, i, j) / 2^k`, exact in `f32`), optionally moved along a normal
//!   by a user closure. Every render vertex is computed once (one per lattice point of the
//!   color mesh at resolution `2^k`, shared by the faces around it), so displacement opens no
//!   crack.
//! - [`RenderMesh::map_onto`]: any triangle mesh mapped onto the color mesh; see its docs for
//!   the mapping, the candidates searched and the splitting of triangles that span faces.
//! - [`RenderMesh::new`]: triangles the caller has mapped, validated.
//!
//! # Limits
//! At most [`MAX_TRIANGLES`] render triangles (`u32::MAX / 3`: a non-indexed draw of three
//! vertices per triangle must count them in `u32`) and `u32::MAX` render vertices; the mesh's
//! bytes (12 per vertex, 52 per triangle, plus the build's temporaries named per builder) are
//! checked against the color topology's [`Limits`] before allocating
//! ([`Error::TooLarge`]).
//!
//! [`MeshColors`]: crate::MeshColors

use alloc::vec::Vec;

use glam::{DVec3, Vec3};

use crate::layout::TextureLayout;
use crate::{Error, Limits, Topology};

/// The most render triangles a [`RenderMesh`] holds: `u32::MAX / 3`, so that the three
/// vertices per triangle of a non-indexed draw count in `u32`.
pub const MAX_TRIANGLES: u64 = (u32::MAX / 3) as u64;

/// The most levels [`RenderMesh::subdivide`] takes (`2^15` per edge already gives `4^15`
/// triangles per face, past [`MAX_TRIANGLES`]); more is [`Error::TooLarge`].
pub const MAX_SUBDIVISION_LEVELS: u32 = 15;

/// How far the color barycentrics of a corner may sum from 1: `2^-21`, eight ulps of 1. Each of
/// the three is rounded once to `f32` from weights summing to 1 (at most `2^-25` each), and the
/// check sums them in `f64`; anything farther is not a point of the face.
pub const BARY_SUM_TOLERANCE: f64 = 1.0 / (1u64 << 21) as f64;

/// How far the pieces [`RenderMesh::map_onto`] cuts from a render triangle may cover more or
/// less than the whole triangle, in units of its area: `2^-30`. The clip runs in `f64`; its
/// rounding is a few `2^-52` per piece vertex, far below this, while a real gap or overlap
/// between color faces' regions is far above it.
pub const COVERAGE_TOLERANCE: f64 = 1.0 / (1u64 << 30) as f64;

/// Bytes of one render triangle.
const TRIANGLE_BYTES: u64 = core::mem::size_of::<RenderTriangle>() as u64;
/// Bytes of one render vertex.
const VERTEX_BYTES: u64 = core::mem::size_of::<Vec3>() as u64;

/// One render triangle: three render vertices, the color face it lies in, and per corner the
/// barycentrics on that face's `(v0, v1, v2)` the corner maps to.
///
/// Corner `c` sits at render vertex `vertices[c]` and maps to `bary[c]`; a point of the
/// triangle with render barycentrics `w` maps to `sum_c w_c bary[c]` of `face`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderTriangle {
    /// Indices into [`RenderMesh::positions`].
    pub vertices: [u32; 3],
    /// The color face.
    pub face: u32,
    /// Per corner, barycentrics on the color face: each at least 0, summing to 1 within
    /// [`BARY_SUM_TOLERANCE`].
    pub bary: [[f32; 3]; 3],
}

/// One corner of a render triangle, as a renderer's vertex buffer takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderCorner {
    /// The render position.
    pub position: Vec3,
    /// The color face.
    pub face: u32,
    /// Barycentrics on the color face.
    pub bary: [f32; 3],
}

/// Which normal [`RenderMesh::subdivide_displaced`] moves a vertex along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Normals {
    /// The unit normal of the color face the vertex is evaluated on
    /// ([`DisplaceSite::face`]); a vertex on a color edge or vertex is computed once, from the
    /// lowest-numbered face around it, so there is no crack, but the surface has a kink there.
    Face,
    /// The unit vertex normals of the color mesh (area-weighted sums of the face normals
    /// around each vertex, winding as given) interpolated by the barycentrics and normalised:
    /// continuous across color edges.
    Interpolated,
}

/// Where [`RenderMesh::subdivide_displaced`] asks for a displacement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplaceSite {
    /// A color face holding the vertex (the lowest-numbered one, for a vertex on an edge or a
    /// color vertex).
    pub face: u32,
    /// Its barycentrics on that face, `(2^k - i - j, i, j) / 2^k`.
    pub bary: [f32; 3],
    /// The undisplaced position: the barycentric combination of the face's vertex positions,
    /// in `f64`.
    pub position: DVec3,
    /// The unit normal it moves along, by [`Normals`]; zero where the color faces around it
    /// are degenerate (zero area), and then the vertex does not move.
    pub normal: DVec3,
}

/// A mesh drawn in place of the color mesh, every triangle inside one color face.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderMesh {
    positions: Vec<Vec3>,
    triangles: Vec<RenderTriangle>,
    color_faces: u32,
}

/// `Ok` unless a position is not finite ([`Error::NonFinite`] naming `what` and its index).
fn check_finite(what: &'static str, positions: &[Vec3]) -> Result<(), Error> {
    match positions.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(Error::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Positions of a color mesh: one per vertex of `topo`, finite.
fn check_color_positions(topo: &Topology, positions: &[Vec3]) -> Result<(), Error> {
    let nv = topo.vertex_count() as usize;
    if positions.len() != nv {
        return Err(Error::LengthMismatch {
            what: "color mesh positions",
            expected: nv,
            actual: positions.len(),
        });
    }
    check_finite("color mesh position", positions)
}

/// `Ok` unless `triangles` exceed [`MAX_TRIANGLES`].
fn check_triangle_count(triangles: u64) -> Result<(), Error> {
    if triangles > MAX_TRIANGLES {
        return Err(Error::TooLarge {
            what: "render triangle count",
            size: triangles,
            limit: MAX_TRIANGLES,
        });
    }
    Ok(())
}

/// An allocator refusal as the crate reports it.
fn oom(what: &str, count: usize) -> Error {
    Error::Backend(alloc::format!(
        "out of memory: {what} needs {count} more elements"
    ))
}

/// `f64` square root, the same bits everywhere (see [`crate::math`]).
#[inline]
fn sqrt64(x: f64) -> f64 {
    libm::sqrt(x)
}

/// `v / |v|`, or zero for a zero (or non-finite-length) vector.
fn unit_or_zero(v: DVec3) -> DVec3 {
    let l = sqrt64(v.dot(v));
    if l > 0.0 && l.is_finite() {
        v / l
    } else {
        DVec3::ZERO
    }
}

impl RenderMesh {
    /// A render mesh from triangles the caller has mapped onto the color mesh `color`,
    /// validated.
    ///
    /// Errors: [`Error::NonFinite`] for a position or barycentric that is not finite;
    /// [`Error::VertexOutOfRange`] for a render vertex index not below `positions.len()`
    /// (`face` names the render triangle); [`Error::FaceOutOfRange`] for a color face not in
    /// `color`; [`Error::ValueOutOfRange`] for a barycentric below 0 or a corner whose
    /// barycentrics sum farther than [`BARY_SUM_TOLERANCE`] from 1 (index: `3 t + c` for
    /// corner `c` of triangle `t`); [`Error::TooLarge`] past [`MAX_TRIANGLES`] or `u32::MAX`
    /// vertices; [`Error::EmptyMesh`] without triangles.
    pub fn new(
        color: &Topology,
        positions: Vec<Vec3>,
        triangles: Vec<RenderTriangle>,
    ) -> Result<Self, Error> {
        if triangles.is_empty() {
            return Err(Error::EmptyMesh);
        }
        check_triangle_count(triangles.len() as u64)?;
        if positions.len() as u64 > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "render vertex count",
                size: positions.len() as u64,
                limit: u64::from(u32::MAX),
            });
        }
        check_finite("render position", &positions)?;
        let nv = positions.len() as u32;
        for (t, tri) in triangles.iter().enumerate() {
            for &v in &tri.vertices {
                if v >= nv {
                    return Err(Error::VertexOutOfRange {
                        face: t as u32,
                        vertex: v,
                        vertex_count: nv,
                    });
                }
            }
            color.check_face(tri.face)?;
            for (c, b) in tri.bary.iter().enumerate() {
                check_corner(3 * t + c, b)?;
            }
        }
        Ok(RenderMesh {
            positions,
            triangles,
            color_faces: color.face_count(),
        })
    }

    /// `levels` levels of uniform subdivision of the color mesh (`color` with one position per
    /// vertex): `4^levels` render triangles per color face, no displacement. `levels = 0`
    /// gives the color mesh itself: the same positions, the faces in order with their own
    /// vertex indices, the corners at `(1,0,0), (0,1,0), (0,0,1)`.
    ///
    /// Errors as [`RenderMesh::subdivide_displaced`].
    pub fn subdivide(color: &Topology, positions: &[Vec3], levels: u32) -> Result<Self, Error> {
        Self::build_subdivided(
            color,
            positions,
            levels,
            None::<(Normals, fn(&DisplaceSite) -> f32)>,
        )
    }

    /// [`RenderMesh::subdivide`] with every render vertex moved by `displace(site)` times the
    /// unit normal of [`Normals`]: `p + d n`, in `f64`, rounded to `f32` once. `displace` is
    /// called once per render vertex that a face uses, in a fixed order (vertices, then edge
    /// points, then face interiors, each from the lowest-numbered face that holds it), so the
    /// result is deterministic and crack-free.
    ///
    /// Render vertices are numbered as the colors' lattice at resolution `2^levels` is: the
    /// color vertices first (index `v` is color vertex `v`), then `2^levels - 1` points per
    /// color edge (canonical direction), then each face's interior row by row; a color vertex
    /// no face uses keeps its position.
    ///
    /// Errors: [`Error::LengthMismatch`] / [`Error::NonFinite`] for the color positions;
    /// [`Error::NonFinite`] for a displacement (index: the render vertex) or a displaced
    /// position that is not finite; [`Error::TooLarge`] past [`MAX_SUBDIVISION_LEVELS`],
    /// [`MAX_TRIANGLES`], `u32::MAX` render vertices or the color topology's limits (12 bytes
    /// per render vertex, 52 per triangle, and while building 1 per render vertex and 24 per
    /// color vertex, 48 with [`Normals::Interpolated`]).
    pub fn subdivide_displaced(
        color: &Topology,
        positions: &[Vec3],
        levels: u32,
        normals: Normals,
        displace: impl FnMut(&DisplaceSite) -> f32,
    ) -> Result<Self, Error> {
        Self::build_subdivided(color, positions, levels, Some((normals, displace)))
    }

    fn build_subdivided(
        topo: &Topology,
        positions: &[Vec3],
        levels: u32,
        mut displace: Option<(Normals, impl FnMut(&DisplaceSite) -> f32)>,
    ) -> Result<Self, Error> {
        check_color_positions(topo, positions)?;
        let nf = u64::from(topo.face_count());
        if levels > MAX_SUBDIVISION_LEVELS {
            return Err(Error::TooLarge {
                what: "subdivision levels",
                size: u64::from(levels),
                limit: u64::from(MAX_SUBDIVISION_LEVELS),
            });
        }
        let n = 1u32 << levels;
        let n64 = u64::from(n);
        let triangles = nf.saturating_mul(n64 * n64);
        check_triangle_count(triangles)?;
        let (nv, ne) = (u64::from(topo.vertex_count()), u64::from(topo.edge_count()));
        let per_edge = n64 - 1;
        let per_face = (n64 - 1) * n64.saturating_sub(2) / 2;
        let vertices = nv + ne * per_edge + nf * per_face;
        if vertices > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "render vertex count",
                size: vertices,
                limit: u64::from(u32::MAX),
            });
        }
        const WHAT: &str = "render mesh (bytes)";
        let limits: Limits = *topo.limits();
        // The color positions in f64, and the vertex normals.
        let normal_bytes = if matches!(displace, Some((Normals::Interpolated, _))) {
            24 * nv
        } else {
            0
        };
        let bytes =
            triangles * TRIANGLE_BYTES + vertices * (VERTEX_BYTES + 1) + 24 * nv + normal_bytes;
        limits.check(WHAT, bytes, 1)?;

        let p64: Vec<DVec3> = positions.iter().map(|p| p.as_dvec3()).collect();
        let face_normal = |f: u32| {
            let [a, b, c] = topo.face(f).map(|v| p64[v as usize]);
            unit_or_zero((b - a).cross(c - a))
        };
        let vertex_normals: Vec<DVec3> = match &displace {
            Some((Normals::Interpolated, _)) => {
                let mut acc = limits.vec_filled(WHAT, nv, DVec3::ZERO)?;
                for f in 0..topo.face_count() {
                    let [a, b, c] = topo.face(f);
                    // Area-weighted: the unnormalised cross product.
                    let (pa, pb, pc) = (p64[a as usize], p64[b as usize], p64[c as usize]);
                    let w = (pb - pa).cross(pc - pa);
                    for v in [a, b, c] {
                        acc[v as usize] += w;
                    }
                }
                acc.into_iter().map(unit_or_zero).collect()
            }
            _ => Vec::new(),
        };

        // Render vertex of lattice point (i, j) of `face` at resolution n.
        let vid = |face: u32, i: u32, j: u32| -> u32 {
            let fv = topo.face(face);
            let edge = |l: usize, p: u32| {
                let fe = topo.face_edges(face)[l];
                let q = if fe.reversed { n - p } else { p };
                (nv + u64::from(fe.edge) * per_edge + u64::from(q - 1)) as u32
            };
            match (i, j) {
                (0, 0) => fv[0],
                _ if i == n && j == 0 => fv[1],
                _ if i == 0 && j == n => fv[2],
                _ if j == 0 => edge(0, i),
                _ if i + j == n => edge(1, j),
                _ if i == 0 => edge(2, n - j),
                _ => {
                    let jm = u64::from(j - 1);
                    let interior = jm * (n64 - 1) - jm * (jm + 1) / 2 + u64::from(i - 1);
                    (nv + ne * per_edge + u64::from(face) * per_face + interior) as u32
                }
            }
        };
        let bary_of = |i: u32, j: u32| {
            let r = n as f32;
            [(n - i - j) as f32 / r, i as f32 / r, j as f32 / r]
        };

        let mut out_pos: Vec<Vec3> = limits.vec_with_capacity(WHAT, vertices)?;
        out_pos.extend_from_slice(positions);
        out_pos.resize(vertices as usize, Vec3::ZERO);
        let mut done: Vec<bool> = limits.vec_filled(WHAT, vertices, false)?;
        // Each render vertex is placed once, from the first face (in order) that holds it;
        // faces are visited in index order, lattice points row by row.
        for face in 0..topo.face_count() {
            let fv = topo.face(face);
            for j in 0..=n {
                for i in 0..=n - j {
                    let v = vid(face, i, j) as usize;
                    if done[v] {
                        continue;
                    }
                    done[v] = true;
                    let bary = bary_of(i, j);
                    let b = bary.map(f64::from);
                    let [a, bb, c] = fv.map(|x| p64[x as usize]);
                    let position = a * b[0] + bb * b[1] + c * b[2];
                    let placed = match &mut displace {
                        None => position,
                        Some((mode, f)) => {
                            let normal = match mode {
                                Normals::Face => face_normal(face),
                                Normals::Interpolated => {
                                    let [na, nb, nc] = fv.map(|x| vertex_normals[x as usize]);
                                    unit_or_zero(na * b[0] + nb * b[1] + nc * b[2])
                                }
                            };
                            let site = DisplaceSite {
                                face,
                                bary,
                                position,
                                normal,
                            };
                            let d = f(&site);
                            if !d.is_finite() {
                                return Err(Error::NonFinite {
                                    what: "displacement of render vertex",
                                    index: v,
                                });
                            }
                            position + normal * f64::from(d)
                        }
                    };
                    let p = placed.as_vec3();
                    if !p.is_finite() {
                        return Err(Error::NonFinite {
                            what: "displaced render position",
                            index: v,
                        });
                    }
                    out_pos[v] = p;
                }
            }
        }
        drop(done);

        let mut tris: Vec<RenderTriangle> = limits.vec_with_capacity(WHAT, triangles)?;
        for face in 0..topo.face_count() {
            let mut push = |pts: [(u32, u32); 3]| {
                tris.push(RenderTriangle {
                    vertices: pts.map(|(i, j)| vid(face, i, j)),
                    face,
                    bary: pts.map(|(i, j)| bary_of(i, j)),
                });
            };
            // Up triangles (i, j), (i+1, j), (i, j+1) and down triangles (i+1, j+1), (i, j+1),
            // (i+1, j): both wound as the face is.
            for j in 0..n {
                for i in 0..n - j {
                    push([(i, j), (i + 1, j), (i, j + 1)]);
                    if i + j + 1 < n {
                        push([(i + 1, j + 1), (i, j + 1), (i + 1, j)]);
                    }
                }
            }
        }
        Ok(RenderMesh {
            positions: out_pos,
            triangles: tris,
            color_faces: topo.face_count(),
        })
    }

    /// The render positions.
    #[inline]
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The render triangles.
    #[inline]
    pub fn triangles(&self) -> &[RenderTriangle] {
        &self.triangles
    }

    /// Number of render triangles.
    #[inline]
    pub fn triangle_count(&self) -> u32 {
        self.triangles.len() as u32
    }

    /// Number of faces of the color mesh it was built against.
    #[inline]
    pub fn color_face_count(&self) -> u32 {
        self.color_faces
    }

    /// Render triangles' vertex indices, as a rasterizer takes them.
    pub fn indices(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.triangles.iter().map(|t| t.vertices)
    }

    /// The corners in draw order, three per triangle: what a non-indexed vertex buffer holds.
    pub fn corners(&self) -> impl Iterator<Item = RenderCorner> + '_ {
        self.triangles.iter().flat_map(move |t| {
            (0..3).map(move |c| RenderCorner {
                position: self.positions[t.vertices[c] as usize],
                face: t.face,
                bary: t.bary[c],
            })
        })
    }

    /// Bytes of heap memory held: 12 per render vertex and 52 per triangle.
    pub fn heap_bytes(&self) -> u64 {
        self.positions.capacity() as u64 * VERTEX_BYTES
            + self.triangles.capacity() as u64 * TRIANGLE_BYTES
    }

    /// `Ok` when this mesh was built against a color mesh of `color`'s face count (the colors
    /// a renderer is given must be those of that mesh); else [`Error::LengthMismatch`].
    pub fn check_colors(&self, color: &Topology) -> Result<(), Error> {
        if color.face_count() != self.color_faces {
            return Err(Error::LengthMismatch {
                what: "color faces of the render mesh",
                expected: self.color_faces as usize,
                actual: color.face_count() as usize,
            });
        }
        Ok(())
    }

    /// The color barycentrics of the point with render barycentrics `w` of `triangle`:
    /// `sum_c w_c bary[c]`, in `f64`. A renderer's interpolation of the corners' barycentrics
    /// computes the same map.
    #[inline]
    pub fn map_bary(triangle: &RenderTriangle, w: [f64; 3]) -> [f64; 3] {
        let b = triangle.bary;
        core::array::from_fn(|m| {
            w[0] * f64::from(b[0][m]) + w[1] * f64::from(b[1][m]) + w[2] * f64::from(b[2][m])
        })
    }

    /// The hardware path's 4D coordinate `[u0.x, u0.y, u_delta.x, u_delta.y]` of a corner:
    /// the face's corner coordinates ([`TextureLayout::corner_coords`]) interpolated at the
    /// corner's barycentrics, `u0 + b1 axis_i + b2 axis_j` in `f64`, rounded once. At a color
    /// corner (`(1,0,0)`, `(0,1,0)`, `(0,0,1)`) it is bit-equal to `corner_coords`.
    ///
    /// Errors: [`Error::FaceOutOfRange`] for a face not in `layout`.
    pub fn hardware_coord(
        layout: &TextureLayout,
        corner: &RenderCorner,
    ) -> Result<[f32; 4], Error> {
        let f = layout.frame(corner.face)?;
        let [_, b1, b2] = corner.bary.map(f64::from);
        let c = |n: usize| {
            (f64::from(f.u0[n]) + b1 * f64::from(f.axis_i[n]) + b2 * f64::from(f.axis_j[n])) as f32
        };
        Ok([c(0), c(1), f.delta[0], f.delta[1]])
    }
}

/// A corner's barycentrics: finite, none below 0, summing to 1 within [`BARY_SUM_TOLERANCE`].
fn check_corner(index: usize, b: &[f32; 3]) -> Result<(), Error> {
    if !b.iter().all(|x| x.is_finite()) {
        return Err(Error::NonFinite {
            what: "render corner barycentrics",
            index,
        });
    }
    if let Some(&x) = b.iter().find(|&&x| x < 0.0) {
        return Err(Error::ValueOutOfRange {
            what: "render corner barycentric (at least 0)",
            index: index as u64,
            value: f64::from(x),
            limit: 0.0,
        });
    }
    let s = b.iter().map(|&x| f64::from(x)).sum::<f64>();
    if (s - 1.0).abs() > BARY_SUM_TOLERANCE {
        return Err(Error::ValueOutOfRange {
            what: "render corner barycentric sum - 1",
            index: index as u64,
            value: s - 1.0,
            limit: BARY_SUM_TOLERANCE,
        });
    }
    Ok(())
}

mod closest;
mod map;
