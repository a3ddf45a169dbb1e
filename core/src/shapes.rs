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

use alloc::vec::Vec;

use glam::Vec3;

use crate::{Error, Limits, math};

/// The most faces a [`crate::Topology`] takes, which bounds every generator.
const MAX_FACES: u64 = (u32::MAX / 3) as u64;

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
/// # Panics
/// Where [`try_icosphere`] under [`Limits::DEFAULT`] fails: above 11 subdivisions (7 is
/// already 327 680 faces). Take [`try_icosphere`] for a count from user input.
pub fn icosphere(subdivisions: u32) -> Shape {
    try_icosphere(subdivisions, &Limits::DEFAULT).unwrap_or_else(|e| panic!("icosphere: {e}"))
}

/// [`icosphere`], or [`Error::TooLarge`] before allocating: above 13 subdivisions (more faces
/// than a [`crate::Topology`] takes), or when the build (at most 27 bytes per final face and
/// 12 per vertex) exceeds `limits`; [`Error::Backend`] when the allocator refuses.
pub fn try_icosphere(subdivisions: u32, limits: &Limits) -> Result<Shape, Error> {
    const WHAT: &str = "icosphere (bytes)";
    let faces_after = |n: u32| {
        n.checked_mul(2)
            .and_then(|s| 1u64.checked_shl(s))
            .map_or(u64::MAX, |p| p.saturating_mul(20))
    };
    let nf = faces_after(subdivisions);
    if nf > MAX_FACES {
        return Err(Error::TooLarge {
            what: "face count",
            size: nf,
            limit: MAX_FACES,
        });
    }
    let nv = nf / 2 + 2;
    // The last subdivision holds the faces before and after (12 + 48 bytes per old face) and
    // two entries per half-edge (12 + 4 bytes, three per old face): 27 bytes per new face.
    limits.check(WHAT, 27 * nf + 12 * nv, 1)?;
    let mut positions: Vec<Vec3> = limits.vec_with_capacity(WHAT, 12)?;
    positions.extend(
        icosahedron_corners()
            .iter()
            .map(|&(x, y, z)| Vec3::new(x, y, z).normalize()),
    );
    let mut faces: Vec<[u32; 3]> = limits.vec_with_capacity(WHAT, 20)?;
    faces.extend_from_slice(&ICOSAHEDRON_FACES);
    for _ in 0..subdivisions {
        // Half-edge `3 f + l` is edge `l` (`ab`, `bc`, `ca`) of face `f`. Sorted by endpoints,
        // the lowest half-edge of each edge is where the face walk meets it first; midpoints
        // are numbered in that order, as a map filled during the walk would number them.
        let nh = faces.len() * 3;
        let mut half: Vec<(u32, u32, u32)> = limits.vec_with_capacity(WHAT, nh as u64)?;
        for (f, &[a, b, c]) in faces.iter().enumerate() {
            for (l, (p, q)) in [(a, b), (b, c), (c, a)].into_iter().enumerate() {
                half.push((p.min(q), p.max(q), (3 * f + l) as u32));
            }
        }
        half.sort_unstable();
        // `mid[h]`: first the lowest half-edge of `h`'s edge, then its midpoint's vertex.
        let mut mid: Vec<u32> = limits.vec_filled(WHAT, nh as u64, 0)?;
        let mut first = 0;
        for (n, &(lo, hi, h)) in half.iter().enumerate() {
            if n == 0 || (half[n - 1].0, half[n - 1].1) != (lo, hi) {
                first = h;
            }
            mid[h as usize] = first;
        }
        drop(half);
        let new = (0..nh).filter(|&h| mid[h] as usize == h).count();
        let mut grown = limits.vec_with_capacity(WHAT, (positions.len() + new) as u64)?;
        grown.extend_from_slice(&positions);
        positions = grown;
        for h in 0..nh {
            let rep = mid[h] as usize;
            mid[h] = if rep == h {
                let f = faces[h / 3];
                let (a, b) = (f[h % 3], f[(h + 1) % 3]);
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            } else {
                // `rep < h`: already replaced by its vertex.
                mid[rep]
            };
        }
        let mut next = limits.vec_with_capacity(WHAT, 4 * faces.len() as u64)?;
        for (f, &[a, b, c]) in faces.iter().enumerate() {
            let [ab, bc, ca] = [mid[3 * f], mid[3 * f + 1], mid[3 * f + 2]];
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    Ok(Shape { positions, faces })
}

/// An `n x n` grid of unit quads in the plane `z = 0`, two triangles each, every quad cut
/// along the same diagonal: an open, flat mesh whose faces' lattices join into one regular
/// affine lattice.
///
/// Vertex `y * (n + 1) + x` is at `(x, y, 0)` for `x, y` in `0..=n`. Quad `(x, y)` (row by
/// row, `x` fastest) with corners `a = (x, y)`, `b = (x + 1, y)`, `c = (x, y + 1)`,
/// `d = (x + 1, y + 1)` gives faces `[a, b, d]` and `[a, d, c]`, both counter-clockwise seen
/// from `+z`. `n = 0` gives one vertex and no faces.
///
/// # Panics
/// Where [`try_grid`] under [`Limits::DEFAULT`] fails (`n` above 26 754). Take [`try_grid`]
/// for a size from user input.
pub fn grid(n: u32) -> Shape {
    try_grid(n, &Limits::DEFAULT).unwrap_or_else(|e| panic!("grid: {e}"))
}

/// [`grid`], or [`Error::TooLarge`] before allocating: more faces (`2 n^2`) than a
/// [`crate::Topology`] takes, or more bytes (24 per face, 12 per vertex) than `limits`;
/// [`Error::Backend`] when the allocator refuses.
pub fn try_grid(n: u32, limits: &Limits) -> Result<Shape, Error> {
    const WHAT: &str = "grid (bytes)";
    let n64 = u64::from(n);
    // `n^2 < 2^64`; twice that saturates.
    let nf = (n64 * n64).saturating_mul(2);
    if nf > MAX_FACES {
        return Err(Error::TooLarge {
            what: "face count",
            size: nf,
            limit: MAX_FACES,
        });
    }
    // Under the face limit, `n + 1 <= 26 755`: the vertex indices fit `u32`.
    let nv = (n64 + 1) * (n64 + 1);
    limits.check(WHAT, 12 * nf + 12 * nv, 1)?;
    let v = |x: u32, y: u32| y * (n + 1) + x;
    let mut faces = limits.vec_with_capacity(WHAT, nf)?;
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (v(x, y), v(x + 1, y), v(x, y + 1), v(x + 1, y + 1));
            faces.push([a, b, d]);
            faces.push([a, d, c]);
        }
    }
    let mut positions = limits.vec_with_capacity(WHAT, nv)?;
    positions.extend(
        (0..(n + 1) * (n + 1)).map(|i| Vec3::new((i % (n + 1)) as f32, (i / (n + 1)) as f32, 0.0)),
    );
    Ok(Shape { positions, faces })
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::collections::BTreeMap;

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

    /// The midpoint numbering of a map filled during the face walk, as the generator had it
    /// before it sorted half-edges instead (to allocate with `try_reserve` only).
    fn icosphere_by_map(subdivisions: u32) -> Shape {
        let mut positions: Vec<Vec3> = icosahedron_corners()
            .iter()
            .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
            .collect();
        let mut faces: Vec<[u32; 3]> = ICOSAHEDRON_FACES.to_vec();
        for _ in 0..subdivisions {
            let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
            let mut next = Vec::new();
            let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    positions
                        .push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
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

    #[test]
    fn icosphere_numbers_midpoints_in_face_walk_order() {
        for n in 0..5 {
            assert_eq!(icosphere(n), icosphere_by_map(n), "subdivisions {n}");
        }
    }

    #[test]
    fn generators_refuse_sizes_before_allocating() {
        let d = Limits::DEFAULT;
        assert_eq!(
            try_icosphere(14, &d),
            Err(Error::TooLarge {
                what: "face count",
                size: 20 << 28,
                limit: MAX_FACES
            })
        );
        assert!(matches!(
            try_icosphere(u32::MAX, &d),
            Err(Error::TooLarge { size: u64::MAX, .. })
        ));
        // 13 subdivisions fit a topology but not 8 GiB: 27 * 20 * 4^13 + 12 * (10 * 4^13 + 2).
        let nf = 20u64 << 26;
        assert_eq!(
            try_icosphere(13, &d),
            Err(Error::TooLarge {
                what: "icosphere (bytes)",
                size: 27 * nf + 12 * (nf / 2 + 2),
                limit: d.max_bytes
            })
        );
        let small = Limits { max_bytes: 1000 };
        assert!(try_icosphere(0, &small).is_ok());
        assert!(matches!(
            try_icosphere(1, &small),
            Err(Error::TooLarge {
                what: "icosphere (bytes)",
                ..
            })
        ));
        assert_eq!(
            try_grid(u32::MAX, &d),
            Err(Error::TooLarge {
                what: "face count",
                size: u64::MAX,
                limit: MAX_FACES
            })
        );
        assert!(matches!(
            try_grid(26_754, &d),
            Err(Error::TooLarge {
                what: "grid (bytes)",
                ..
            })
        ));
        assert!(matches!(
            try_grid(26_755, &d),
            Err(Error::TooLarge {
                what: "face count",
                ..
            })
        ));
        assert_eq!(try_grid(3, &small).map(|g| g.faces.len()), Ok(18));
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
