//! [`RenderMesh::map_onto`]: any triangle mesh mapped onto the color mesh, triangles that span
//! color faces split so that each piece lies in one.

use alloc::vec::Vec;

use glam::{DVec3, Vec3};

use super::closest::{self, Closest};
use super::{
    RenderMesh, RenderTriangle, TRIANGLE_BYTES, VERTEX_BYTES, check_color_positions, check_finite,
    check_triangle_count, oom, unit_or_zero,
};
use crate::{Error, Topology};

/// Signed distances to a region plane within `2^-21` of the largest coordinate magnitude of the
/// render triangle's and the color face's corners are taken as 0 (the point is on the plane).
/// The positions are `f32`: a point meant to lie on a plane (a render vertex on a color edge,
/// as a finer mesh of the same surface has) is off it by the rounding of its three coordinates
/// and of the plane's corners, each half an ulp (`2^-24` of the magnitude), a few ulps in all.
/// Without the snap such a vertex would clip slivers a few ulps wide off its triangle.
const SNAP: f64 = 1.0 / (1u64 << 21) as f64;

/// A color face's geometry: its corners, unit normal, and the three planes bounding its
/// region (plane `l` through local edge `l`, unit normal pointing into the region).
#[derive(Debug, Clone, Copy)]
struct FaceRegion {
    corners: [DVec3; 3],
    /// Zero for a degenerate (zero-area) face, which is never mapped onto.
    normal: DVec3,
    planes: [(DVec3, DVec3); 3],
}

impl FaceRegion {
    /// Signed distances of `x` to the three region planes (at least 0 inside).
    #[inline]
    fn sides(&self, x: DVec3) -> [f64; 3] {
        self.planes.map(|(o, m)| m.dot(x - o))
    }
}

/// A vertex of a piece being clipped: its render barycentrics `t` on the render triangle, and
/// the render corner it is (if it is one). Signed distances to any plane are affine in `t`.
#[derive(Debug, Clone, Copy)]
struct ClipVertex {
    t: [f64; 3],
    corner: Option<usize>,
}

/// The signed distance at `t` of the plane whose distances at the render corners are
/// `at_corners`, taken as 0 within `snap` (see [`SNAP`]).
#[inline]
fn side(at_corners: [f64; 3], t: &[f64; 3], snap: f64) -> f64 {
    let s = t[0] * at_corners[0] + t[1] * at_corners[1] + t[2] * at_corners[2];
    if s.abs() <= snap { 0.0 } else { s }
}

/// Sutherland-Hodgman: the part of `poly` where `sign * side >= 0`.
fn clip(poly: &[ClipVertex], at_corners: [f64; 3], sign: f64, snap: f64) -> Vec<ClipVertex> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    if poly.len() < 3 {
        return out;
    }
    let s: Vec<f64> = poly
        .iter()
        .map(|v| sign * side(at_corners, &v.t, snap))
        .collect();
    for (k, &a) in poly.iter().enumerate() {
        let k1 = (k + 1) % poly.len();
        let b = poly[k1];
        let (sa, sb) = (s[k], s[k1]);
        if sa >= 0.0 {
            out.push(a);
        }
        if (sa >= 0.0) != (sb >= 0.0) && sa != 0.0 && sb != 0.0 {
            let alpha = sa / (sa - sb);
            out.push(ClipVertex {
                t: core::array::from_fn(|n| a.t[n] + alpha * (b.t[n] - a.t[n])),
                corner: None,
            });
        }
    }
    out
}

/// Twice the signed area of a polygon in the `(t1, t2)` plane of render barycentrics: the
/// fraction of the render triangle it covers (the whole triangle has area 1/2 there).
fn area_fraction(poly: &[ClipVertex]) -> f64 {
    let mut a = 0.0;
    for (k, p) in poly.iter().enumerate() {
        let q = poly[(k + 1) % poly.len()];
        a += p.t[1] * q.t[2] - q.t[1] * p.t[2];
    }
    a
}

/// The regions of every color face. Plane `l` of face `f` goes through its local edge `l`:
/// for an edge with exactly two non-degenerate faces, the plane through the edge containing the
/// sum of their unit normals (the second flipped when the faces walk the edge the same way,
/// i.e. disagree on winding), shared by both faces with opposite orientations, so their regions
/// meet without gap or overlap; for a boundary edge, an edge of three or more faces, or two
/// faces folded onto one side, the plane through the edge perpendicular to the face.
fn regions(topo: &Topology, p: &[DVec3]) -> Vec<FaceRegion> {
    let corners = |f: u32| topo.face(f).map(|v| p[v as usize]);
    let normal = |f: u32| {
        let [a, b, c] = corners(f);
        unit_or_zero((b - a).cross(c - a))
    };
    let mut out: Vec<FaceRegion> = (0..topo.face_count())
        .map(|f| FaceRegion {
            corners: corners(f),
            normal: normal(f),
            planes: [(DVec3::ZERO, DVec3::ZERO); 3],
        })
        .collect();
    // Orients `m` so that the face's opposite corner is on its positive side.
    let oriented = |f: u32, l: usize, o: DVec3, m: DVec3| {
        let opp = corners(f)[(l + 2) % 3];
        if m.dot(opp - o) >= 0.0 { m } else { -m }
    };
    for e in 0..topo.edge_count() {
        let [lo, hi] = topo.edge(e);
        let (o, dir) = (p[lo as usize], p[hi as usize] - p[lo as usize]);
        let faces = topo.edge_faces(e);
        let mut shared = None;
        if let [(f0, l0), (f1, l1)] = *faces {
            let (n0, n1) = (out[f0 as usize].normal, out[f1 as usize].normal);
            if n0 != DVec3::ZERO && n1 != DVec3::ZERO {
                let same_way = topo.face_edges(f0)[l0 as usize].reversed
                    == topo.face_edges(f1)[l1 as usize].reversed;
                let d = if same_way { n0 - n1 } else { n0 + n1 };
                let m = unit_or_zero(dir.cross(d));
                let (m0, m1) = (
                    oriented(f0, l0 as usize, o, m),
                    oriented(f1, l1 as usize, o, m),
                );
                // The two faces on opposite sides: one plane, opposite orientations (exact:
                // negation), so a point's sides from the two faces are exact negatives.
                if m != DVec3::ZERO && m0 == -m1 {
                    shared = Some(m);
                    out[f0 as usize].planes[l0 as usize] = (o, m0);
                    out[f1 as usize].planes[l1 as usize] = (o, m1);
                }
            }
        }
        if shared.is_none() {
            for &(f, l) in faces {
                let n = out[f as usize].normal;
                let m = unit_or_zero(dir.cross(n));
                out[f as usize].planes[l as usize] = (o, oriented(f, l as usize, o, m));
            }
        }
    }
    out
}

/// Barycentrics on face `f` of the point `x` of a piece that lies on the planes `on`: on one
/// plane, the orthogonal projection onto that edge (computed from the edge's canonical ends,
/// so the face on the other side gets the same point); on two, their common corner; else the
/// orthogonal projection onto the face's plane, negative weights clamped to 0 and the rest
/// renormalised.
fn face_bary(topo: &Topology, p: &[DVec3], reg: &FaceRegion, f: u32, x: DVec3, on: u8) -> [f64; 3] {
    let mut b = [0.0; 3];
    match on.count_ones() {
        0 => {
            let [a, bb, c] = reg.corners;
            let (v0, v1, v2) = (bb - a, c - a, x - a);
            let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
            let (d20, d21) = (v2.dot(v0), v2.dot(v1));
            let denom = d00 * d11 - d01 * d01;
            let b1 = (d11 * d20 - d01 * d21) / denom;
            let b2 = (d00 * d21 - d01 * d20) / denom;
            let raw = [1.0 - b1 - b2, b1, b2].map(|w: f64| w.max(0.0));
            let s = raw[0] + raw[1] + raw[2];
            b = raw.map(|w| w / s);
        }
        1 => {
            let l = on.trailing_zeros() as usize;
            let fe = topo.face_edges(f)[l];
            let [lo, hi] = topo.edge(fe.edge);
            let (o, d) = (p[lo as usize], p[hi as usize] - p[lo as usize]);
            let t = ((x - o).dot(d) / d.dot(d)).clamp(0.0, 1.0);
            // The face walks lo -> hi unless reversed: its corner l is lo.
            let (wl, wn) = if fe.reversed {
                (t, 1.0 - t)
            } else {
                (1.0 - t, t)
            };
            b[l] = wl;
            b[(l + 1) % 3] = wn;
        }
        _ => {
            // Planes l and l + 1 meet at corner l + 1; planes 2 and 0 at corner 0.
            let corner = match on & 0b111 {
                0b011 => 1,
                0b110 => 2,
                _ => 0,
            };
            b[corner] = 1.0;
        }
    }
    b
}

impl RenderMesh {
    /// The triangle mesh `(positions, triangles)` mapped onto the color mesh `color` with
    /// `color_positions`, every triangle that spans color faces split into pieces that each
    /// lie in one.
    ///
    /// # The map
    /// Each color face owns a region of space bounded by three planes through its edges (see
    /// below); inside face `F`'s region a point maps to its orthogonal projection onto `F`'s
    /// plane (weights outside `F` clamped to 0, renormalised), and a point on a region plane to
    /// its orthogonal projection onto that edge, which is the same point seen from either face,
    /// so the colors are continuous across pieces. Where the closest point of the color mesh
    /// is inside a face and the point is in that face's region, this is the closest point.
    /// The region planes: for an edge shared by exactly two faces, the plane through it that
    /// bisects the faces' normals (one plane for both, so neighbouring regions neither overlap
    /// nor leave a gap); for boundary edges, non-manifold edges (three or more faces) and faces
    /// folded onto the same side of an edge, the plane through the edge perpendicular to each
    /// face. Degenerate (zero-area) color faces are never mapped onto.
    ///
    /// # Candidates and splitting
    /// Each render vertex's closest color face (ties go to the lower face id) is found in a
    /// bounding-volume hierarchy over the color faces, searched branch and bound. The *candidates* for a render triangle are the faces sharing a
    /// color vertex with one of its corners' closest faces (their 1-rings), in face order. The
    /// triangle is clipped, in its own barycentric plane, against each candidate's region (the
    /// signed distances to the planes are affine over it, so the clip is exact up to `f64`
    /// rounding, and a degenerate render triangle clips too); every point goes to the first
    /// candidate whose region holds it (what a candidate does not take is cut along its planes
    /// into convex parts for the next). Each piece of non-zero area is fan-triangulated,
    /// keeping the winding, and its vertices map to its face by the rule above. A triangle
    /// inside one region comes out unchanged, with its own vertex indices; a clip vertex is a
    /// new render vertex, computed by each triangle that needs it in `f64` and rounded to `f32`.
    ///
    /// Around a color vertex the region planes of the faces there need not meet in one line,
    /// so points off the surface near it can lie in two regions (the first candidate takes
    /// them) or in none: such a part goes to the face closest to its centroid (searched over
    /// all faces) if that face is a candidate and the centroid is not beyond one of its
    /// boundary edges. Across these parts, and only there, the map jumps by at most the width
    /// of the overlap or gap, which grows with the render mesh's distance from the color mesh
    /// (`tests/render_mesh.rs`: a unit icosphere of 5120 faces on one of 80, up to 0.05 apart,
    /// jumps by at most 1.8e-3; a mesh parallel to a flat one never).
    ///
    /// Errors: [`Error::NotCovered`] for a triangle with a part in no region whose closest
    /// face is not a candidate (it reaches past the 1-rings searched) or lies beyond a
    /// boundary edge (past the color mesh), or with no non-degenerate face near it; those of
    /// [`RenderMesh::new`] for the input (non-finite positions, indices out of range, no
    /// triangles, counts over the limits); [`Error::TooLarge`] when the result or the build
    /// would exceed the color topology's limits (12 bytes per vertex and 52 per triangle, and
    /// while building 32 per input render vertex, 24 per color vertex, 440 per color face).
    pub fn map_onto(
        color: &Topology,
        color_positions: &[Vec3],
        positions: &[Vec3],
        triangles: &[[u32; 3]],
    ) -> Result<Self, Error> {
        check_color_positions(color, color_positions)?;
        if triangles.is_empty() {
            return Err(Error::EmptyMesh);
        }
        check_triangle_count(triangles.len() as u64)?;
        let nr = positions.len() as u64;
        if nr > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "render vertex count",
                size: nr,
                limit: u64::from(u32::MAX),
            });
        }
        check_finite("render position", positions)?;
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| u64::from(v) >= nr) {
                return Err(Error::VertexOutOfRange {
                    face: t as u32,
                    vertex: v,
                    vertex_count: nr as u32,
                });
            }
        }
        let nf = u64::from(color.face_count());
        const WHAT: &str = "render mesh (bytes)";
        let limits = *color.limits();
        let nv = u64::from(color.vertex_count());
        // Positions in f64 and the closest faces (32 per render vertex), color positions in
        // f64 (24 per vertex), regions (240 per face), faces around vertices (4 per corner),
        // the search hierarchy and its copy of the corners.
        let temp = 32 * nr
            + 24 * nv
            + 240 * nf
            + 4 * (nv + 1)
            + 12 * nf
            + (closest::BYTES_PER_FACE + 72) * nf;
        let base = nr * VERTEX_BYTES + triangles.len() as u64 * TRIANGLE_BYTES;
        limits.check(WHAT, temp + base, 1)?;

        let cp: Vec<DVec3> = color_positions.iter().map(|p| p.as_dvec3()).collect();
        let regions = regions(color, &cp);
        // Faces around each color vertex (CSR).
        let mut start = limits.vec_filled(WHAT, nv + 1, 0u32)?;
        for f in color.faces() {
            for &v in f {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..nv as usize {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut around = limits.vec_filled(WHAT, 3 * nf, 0u32)?;
        for (f, vs) in color.faces().iter().enumerate() {
            for &v in vs {
                around[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        drop(fill);

        let rp: Vec<DVec3> = positions.iter().map(|p| p.as_dvec3()).collect();
        let search = Closest::new(
            regions.iter().map(|r| r.corners).collect(),
            |f| regions[f].normal != DVec3::ZERO,
            &limits,
            WHAT,
        )?;
        let closest: Vec<Option<u32>> =
            rp.iter().map(|&x| search.find(x).map(|(_, f)| f)).collect();

        let mut out_pos: Vec<Vec3> = limits.vec_with_capacity(WHAT, nr)?;
        out_pos.extend_from_slice(positions);
        let mut out_tris: Vec<RenderTriangle> =
            limits.vec_with_capacity(WHAT, triangles.len() as u64)?;
        let boundary = |f: u32, l: usize| {
            let e = color.face_edges(f)[l].edge;
            color.edge_faces(e).len() == 1
        };
        let mut candidates: Vec<u32> = Vec::new();
        for (t, tri) in triangles.iter().enumerate() {
            candidates.clear();
            for &v in tri {
                if let Some(f0) = closest[v as usize] {
                    for &cv in &color.face(f0) {
                        let (a, b) = (start[cv as usize] as usize, start[cv as usize + 1] as usize);
                        candidates.extend_from_slice(&around[a..b]);
                    }
                }
            }
            candidates.retain(|&f| regions[f as usize].normal != DVec3::ZERO);
            candidates.sort_unstable();
            candidates.dedup();
            let corners = tri.map(|v| rp[v as usize]);
            // Per candidate: the planes' distances at the render corners, and the snap.
            let planes: Vec<([[f64; 3]; 3], f64)> = candidates
                .iter()
                .map(|&f| {
                    let reg = &regions[f as usize];
                    let scale = corners
                        .iter()
                        .chain(&reg.corners)
                        .map(|x| x.abs().max_element())
                        .fold(0.0f64, f64::max);
                    let at = corners.map(|x| reg.sides(x));
                    (core::array::from_fn(|l| at.map(|s| s[l])), scale * SNAP)
                })
                .collect();
            let whole: Vec<ClipVertex> = (0..3)
                .map(|c| {
                    let mut tc = [0.0; 3];
                    tc[c] = 1.0;
                    ClipVertex {
                        t: tc,
                        corner: Some(c),
                    }
                })
                .collect();
            // Each point goes to the first candidate whose region holds it: a candidate takes
            // its region's part of what earlier ones left, the rest is cut along its planes
            // into convex parts for the next.
            let mut left = alloc::vec![whole];
            let mut pieces: Vec<(usize, Vec<ClipVertex>)> = Vec::new();
            for (ci, &(at, snap)) in planes.iter().enumerate() {
                let mut rest = Vec::new();
                for poly in left {
                    let inside = at
                        .iter()
                        .fold(poly.clone(), |p, &plane| clip(&p, plane, 1.0, snap));
                    if area_fraction(&inside).is_nan() || area_fraction(&inside) <= 0.0 {
                        // Untouched: cut nothing along this candidate's planes.
                        rest.push(poly);
                        continue;
                    }
                    let mut part = poly;
                    for plane in at {
                        let out = clip(&part, plane, -1.0, snap);
                        if area_fraction(&out) > 0.0 {
                            rest.push(out);
                        }
                        part = clip(&part, plane, 1.0, snap);
                    }
                    pieces.push((ci, inside));
                }
                left = rest;
            }
            let mut covered: f64 = pieces.iter().map(|(_, p)| area_fraction(p)).sum();
            // What lies in no candidate's region: near a color vertex the planes around it
            // need not meet in one line, so points off the surface there can fall between
            // regions. Such a part goes to the face closest to its centroid (searched over all
            // faces) when that face is a candidate and the centroid is not beyond one of its
            // boundary edges; else the triangle reaches past the color mesh or the faces
            // searched.
            for gap in left {
                let g = gap.len() as f64;
                let tc: [f64; 3] =
                    core::array::from_fn(|n| gap.iter().map(|v| v.t[n]).sum::<f64>() / g);
                let x = corners[0] * tc[0] + corners[1] * tc[1] + corners[2] * tc[2];
                let best = search.find(x);
                let fill = best.and_then(|(_, f)| {
                    let ci = candidates.binary_search(&f).ok()?;
                    let (at, snap) = planes[ci];
                    let beyond = (0..3).any(|l| boundary(f, l) && side(at[l], &tc, snap) < 0.0);
                    (!beyond).then_some(ci)
                });
                let Some(ci) = fill else {
                    return Err(Error::NotCovered {
                        triangle: t as u32,
                        covered,
                    });
                };
                covered += area_fraction(&gap);
                pieces.push((ci, gap));
            }
            if covered.is_nan() || (covered - 1.0).abs() > super::COVERAGE_TOLERANCE {
                return Err(Error::NotCovered {
                    triangle: t as u32,
                    covered,
                });
            }
            for (ci, poly) in pieces {
                let f = candidates[ci];
                let (at, snap) = planes[ci];
                let reg = &regions[f as usize];
                let mut verts = Vec::with_capacity(poly.len());
                for v in &poly {
                    let x = corners[0] * v.t[0] + corners[1] * v.t[1] + corners[2] * v.t[2];
                    let on = (0..3)
                        .filter(|&l| side(at[l], &v.t, snap) == 0.0)
                        .fold(0u8, |m, l| m | (1 << l));
                    let b = face_bary(color, &cp, reg, f, x, on).map(|w| w as f32);
                    let id = match v.corner {
                        Some(c) => tri[c],
                        None => {
                            if out_pos.len() as u64 >= u64::from(u32::MAX) {
                                return Err(Error::TooLarge {
                                    what: "render vertex count",
                                    size: out_pos.len() as u64 + 1,
                                    limit: u64::from(u32::MAX),
                                });
                            }
                            out_pos.try_reserve(1).map_err(|_| oom(WHAT, 1))?;
                            out_pos.push(x.as_vec3());
                            out_pos.len() as u32 - 1
                        }
                    };
                    verts.push((id, b));
                }
                for k in 1..poly.len() - 1 {
                    let fan = [0, k, k + 1];
                    if area_fraction(&fan.map(|n| poly[n])) <= 0.0 {
                        continue;
                    }
                    check_triangle_count(out_tris.len() as u64 + 1)?;
                    let bytes = (out_tris.len() as u64 + 1) * TRIANGLE_BYTES
                        + out_pos.len() as u64 * VERTEX_BYTES;
                    limits.check(WHAT, bytes + temp, 1)?;
                    out_tris.try_reserve(1).map_err(|_| oom(WHAT, 1))?;
                    out_tris.push(RenderTriangle {
                        vertices: fan.map(|n| verts[n].0),
                        face: f,
                        bary: fan.map(|n| verts[n].1),
                    });
                }
            }
        }
        RenderMesh::new(color, out_pos, out_tris)
    }
}
