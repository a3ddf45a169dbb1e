//! Helpers shared by the integration tests: a deterministic random stream and grid meshes.

#![allow(
    dead_code,
    reason = "each test binary uses a different subset of the helpers"
)]

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::shapes::{self, Shape};
use meshcolors::{MeshColors, Resolution, Topology};

/// SplitMix64: deterministic, so a failure reproduces.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`, 24 bits.
    pub(crate) fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub(crate) fn below(&mut self, n: u32) -> u32 {
        (self.next() % u64::from(n)) as u32
    }
    /// A uniform point of the triangle, as barycentrics.
    pub(crate) fn bary(&mut self) -> [f32; 3] {
        let (mut b1, mut b2) = (self.unit(), self.unit());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        [1.0 - b1 - b2, b1, b2]
    }
    pub(crate) fn color(&mut self) -> Vec4 {
        Vec4::new(self.unit(), self.unit(), self.unit(), self.unit())
    }
}

/// How the quads of a grid are split.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Split {
    /// Every quad along the same diagonal, every face counter-clockwise from its lower-left
    /// corner: the faces' lattices join into one regular affine lattice.
    Regular,
    /// Diagonals and windings vary, so that edges are walked in both directions and corners
    /// have valence 4 to 8.
    Mixed,
}

/// An `n x n` grid of unit quads in the plane `z = 0`, two triangles each: `(faces, vertex
/// count, positions)`.
pub(crate) fn grid(n: u32, split: Split) -> (Vec<[u32; 3]>, u32, Vec<Vec3>) {
    let Shape { positions, faces } = shapes::grid(n);
    let faces = match split {
        Split::Regular => faces,
        Split::Mixed => {
            let v = |x: u32, y: u32| y * (n + 1) + x;
            let mut faces = Vec::new();
            for y in 0..n {
                for x in 0..n {
                    let (a, b, c, d) = (v(x, y), v(x + 1, y), v(x, y + 1), v(x + 1, y + 1));
                    if (x + y) % 2 == 0 {
                        faces.push([a, b, d]);
                        faces.push([d, c, a]);
                    } else if (x + 2 * y) % 3 == 0 {
                        faces.push([b, a, c]);
                        faces.push([b, c, d]);
                    } else {
                        faces.push([c, a, b]);
                        faces.push([c, b, d]);
                    }
                }
            }
            faces
        }
    };
    (faces, (n + 1) * (n + 1), positions)
}

pub(crate) fn res(r: u32) -> Resolution {
    Resolution::new(r).unwrap()
}

/// Resolutions drawn from `choices`.
pub(crate) fn resolutions(faces: usize, choices: &[u32], rng: &mut Rng) -> Vec<Resolution> {
    (0..faces)
        .map(|_| res(choices[rng.below(choices.len() as u32) as usize]))
        .collect()
}

/// A grid with random colors in `[0, 1]` at resolutions drawn from `choices`.
pub(crate) fn random_grid(n: u32, split: Split, choices: &[u32], seed: u64) -> MeshColors {
    let (faces, nv, positions) = grid(n, split);
    let mut rng = Rng(seed);
    let rs = resolutions(faces.len(), choices, &mut rng);
    let topo = Topology::from_triangles(&faces, nv).unwrap();
    MeshColors::from_fn(topo, &rs, &positions, |_| rng.color()).unwrap()
}

/// Barycentrics of lattice point `(i, j)` at resolution `r`: exact in `f32` (dyadic).
pub(crate) fn lattice_bary(r: u32, i: u32, j: u32) -> [f32; 3] {
    let r_f = r as f32;
    [(r - i - j) as f32 / r_f, i as f32 / r_f, j as f32 / r_f]
}

/// Barycentrics on `face` of the point `(1 - t) a + t b` of its edge between vertices
/// `a = edge[0]` and `b = edge[1]`. Panics if the face does not have both vertices.
pub(crate) fn edge_bary(topo: &Topology, face: u32, edge: [u32; 2], t: f32) -> [f32; 3] {
    let v = topo.face(face);
    let mut b = [0.0; 3];
    b[v.iter().position(|&x| x == edge[0]).unwrap()] = 1.0 - t;
    b[v.iter().position(|&x| x == edge[1]).unwrap()] = t;
    b
}

/// A mixed-diagonal grid whose faces take resolutions 8, 2, 32, 1, 4 in a pattern that puts
/// `R = 8` next to `R = 2` and next to `R = 32`, with random colors (one channel up to 4, so
/// a tolerance is relative to a real scale).
pub(crate) fn mixed_mesh(seed: u64) -> MeshColors {
    let (faces, nv, positions) = grid(4, Split::Mixed);
    let pattern = [8, 2, 32, 8, 1, 4, 32, 2, 8, 16];
    let rs: Vec<Resolution> = (0..faces.len())
        .map(|f| res(pattern[f % pattern.len()]))
        .collect();
    let topo = Topology::from_triangles(&faces, nv).unwrap();
    let mut rng = Rng(seed);
    MeshColors::from_fn(topo, &rs, &positions, |_| {
        rng.color() * Vec4::new(1.0, 4.0, 0.5, 1.0)
    })
    .unwrap()
}

pub(crate) fn bits(c: Vec4) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// Largest per-channel absolute difference.
pub(crate) fn max_diff(a: Vec4, b: Vec4) -> f32 {
    (a - b).abs().max_element()
}
