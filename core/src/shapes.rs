//! Procedural meshes for tests, examples, benches and the conformance scenes.
//!
//! Every generator is deterministic to the bit: the same call gives the same positions in the
//! same order and the same faces, on every platform (the arithmetic is `+ * /` and a correctly
//! rounded square root), so numbers measured on these meshes are comparable between runs and
//! crates.
//!
//! ```
//! use meshcolors::{Topology, shapes};
//! let sphere = shapes::icosphere(2);
//! assert_eq!(sphere.faces.len(), 20 * 16);
//! let topo = Topology::from_triangles(&sphere.faces, sphere.vertex_count())?;
//! assert_eq!(topo.face_count(), 320);
//! # Ok::<(), meshcolors::Error>(())
//! ```

use alloc::collections::BTreeMap;
use alloc::vec::Vec;

use glam::Vec3;

use crate::math;

/// A triangle mesh: vertex positions and counter-clockwise (seen from outside, for closed
/// shapes) index triples into them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Shape {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles, as indices into [`Shape::positions`].
    pub faces: Vec<[u32; 3]>,
}

impl Shape {
    /// Number of vertices, as [`crate::Topology::from_triangles`] takes it.
    pub fn vertex_count(&self) -> u32 {
        // Generators stay far below 2^32 vertices (see their docs).
        self.positions.len() as u32
    }
}

/// The twelve icosahedron corners before normalisation: three orthogonal golden rectangles.
fn icosahedron_corners() -> [(f32, f32, f32); 12] {
    let t = (1.0 + math::sqrt(5.0)) / 2.0;
    [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
}

/// The icosahedron's twenty faces, wound outward.
const ICOSAHEDRON_FACES: [[u32; 3]; 20] = [
    [0, 11, 5],
    [0, 5, 1],
    [0, 1, 7],
    [0, 7, 10],
    [0, 10, 11],
    [1, 5, 9],
    [5, 11, 4],
    [11, 10, 2],
    [10, 7, 6],
    [7, 1, 8],
    [3, 9, 4],
    [3, 4, 2],
    [3, 2, 6],
    [3, 6, 8],
    [3, 8, 9],
    [4, 9, 5],
    [2, 4, 11],
    [6, 2, 10],
    [8, 6, 7],
    [9, 8, 1],
];

/// An icosphere: the icosahedron on the unit sphere, each face split into four
/// `subdivisions` times, with outward winding. Closed (every edge has two faces), genus 0.
///
/// `20 * 4^n` faces and `10 * 4^n + 2` vertices; the first twelve vertices are the
/// icosahedron's, then every subdivision appends its edge midpoints (normalised) in the order
/// the faces are visited, edges `ab`, `bc`, `ca` of face `[a, b, c]`. Face `[a, b, c]` becomes
/// `[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]`.
///
/// Subdivisions above 11 would pass 2^32 indices; keep `subdivisions` small (7 is already
/// 327 680 faces).
pub fn icosphere(subdivisions: u32) -> Shape {
    let mut positions: Vec<Vec3> = icosahedron_corners()
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
    let mut faces: Vec<[u32; 3]> = ICOSAHEDRON_FACES.to_vec();
    for _ in 0..subdivisions {
        // A midpoint's index depends only on when its edge is first met, not on the map's
        // iteration order, so any map gives the same mesh.
        let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut next = Vec::with_capacity(faces.len() * 4);
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        for &[a, b, c] in &faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    Shape { positions, faces }
}

/// An `n x n` grid of unit quads in the plane `z = 0`, two triangles each, every quad cut
/// along the same diagonal: an open, flat mesh whose faces' lattices join into one regular
/// affine lattice.
///
/// Vertex `y * (n + 1) + x` is at `(x, y, 0)` for `x, y` in `0..=n`. Quad `(x, y)` (row by
/// row, `x` fastest) with corners `a = (x, y)`, `b = (x + 1, y)`, `c = (x, y + 1)`,
/// `d = (x + 1, y + 1)` gives faces `[a, b, d]` and `[a, d, c]`, both counter-clockwise seen
/// from `+z`. `n = 0` gives one vertex and no faces.
pub fn grid(n: u32) -> Shape {
    let v = |x: u32, y: u32| y * (n + 1) + x;
    let mut faces = Vec::with_capacity(2 * (n as usize) * (n as usize));
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (v(x, y), v(x + 1, y), v(x, y + 1), v(x + 1, y + 1));
            faces.push([a, b, d]);
            faces.push([a, d, c]);
        }
    }
    let positions = (0..(n + 1) * (n + 1))
        .map(|i| Vec3::new((i % (n + 1)) as f32, (i / (n + 1)) as f32, 0.0))
        .collect();
    Shape { positions, faces }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// How many faces use each undirected edge, and whether any directed edge repeats.
    fn edge_uses(shape: &Shape) -> (BTreeMap<(u32, u32), u32>, bool) {
        let mut uses = BTreeMap::new();
        let mut directed = BTreeMap::new();
        let mut repeated = false;
        for f in &shape.faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
                repeated |= directed.insert((a, b), ()).is_some();
            }
        }
        (uses, repeated)
    }

    #[test]
    fn icosphere_counts_and_closedness() {
        for n in 0..4 {
            let s = icosphere(n);
            let f = 20 * 4usize.pow(n);
            assert_eq!(s.faces.len(), f, "faces at {n}");
            assert_eq!(s.positions.len(), 10 * 4usize.pow(n) + 2, "vertices at {n}");
            let (uses, repeated) = edge_uses(&s);
            assert_eq!(uses.len(), 3 * f / 2, "edges at {n}");
            assert!(
                uses.values().all(|&u| u == 2),
                "every edge has two faces at {n}"
            );
            // Two faces on an edge walk it in opposite directions: consistent winding.
            assert!(!repeated, "consistent winding at {n}");
            let euler = s.positions.len() as i64 - uses.len() as i64 + f as i64;
            assert_eq!(euler, 2, "V - E + F at {n}");
        }
    }

    #[test]
    fn icosphere_is_on_the_unit_sphere_and_wound_outward() {
        let s = icosphere(2);
        for p in &s.positions {
            assert!((p.length() - 1.0).abs() < 1e-6, "{p}");
        }
        for f in &s.faces {
            let [a, b, c] = f.map(|i| s.positions[i as usize]);
            let n = (b - a).cross(c - a);
            assert!(n.dot(a + b + c) > 0.0, "face {f:?} faces inward");
        }
    }

    #[test]
    fn icosphere_keeps_the_icosahedron_and_appends_midpoints() {
        let s0 = icosphere(0);
        let s1 = icosphere(1);
        assert_eq!(s0.faces, ICOSAHEDRON_FACES.to_vec());
        assert_eq!(s1.positions[..12], s0.positions[..]);
        // The first face's first edge (0, 11) gives vertex 12, halfway between them.
        let m = ((s0.positions[0] + s0.positions[11]) * 0.5).normalize();
        assert_eq!(s1.positions[12], m);
        assert_eq!(s1.faces[0], [0, 12, 14]);
        assert_eq!(s1.faces[3], [12, 13, 14]);
    }

    #[test]
    fn grid_counts_positions_and_winding() {
        let g = grid(3);
        assert_eq!(g.positions.len(), 16);
        assert_eq!(g.faces.len(), 18);
        assert_eq!(g.positions[5], Vec3::new(1.0, 1.0, 0.0));
        assert_eq!(g.faces[..2], [[0, 1, 5], [0, 5, 4]]);
        let (uses, repeated) = edge_uses(&g);
        assert!(!repeated);
        // Interior edges have two faces, the 12 boundary edges one.
        assert_eq!(uses.values().filter(|&&u| u == 1).count(), 12);
        assert!(uses.values().all(|&u| u == 1 || u == 2));
        // An open disc: V - E + F = 1.
        let euler = g.positions.len() as i64 - uses.len() as i64 + g.faces.len() as i64;
        assert_eq!(euler, 1);
        for f in &g.faces {
            let [a, b, c] = f.map(|i| g.positions[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "{f:?}");
        }
        let empty = grid(0);
        assert_eq!((empty.positions.len(), empty.faces.len()), (1, 0));
        assert_eq!(empty.positions[0], Vec3::ZERO);
    }
}
