//! Test and example scenes: an icosphere, procedural colors and a deterministic generator.
#![allow(dead_code, reason = "each binary uses a different subset")]

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::shapes::{Shape, icosphere};
use meshcolors::{Color, Error, MeshColors, Resolution, SampleSite, Topology};

/// xorshift64*: deterministic, no dependency.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `[0, 1)`.
    pub(crate) fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A procedural color of a position: smooth bands plus a checker, inside `[0, 1]`.
pub(crate) fn procedural(p: Vec3) -> Color {
    let s = |x: f32| 0.5 + 0.5 * x.sin();
    let checker =
        if ((p.x * 4.0).floor() + (p.y * 4.0).floor() + (p.z * 4.0).floor()) as i32 % 2 == 0 {
            0.15
        } else {
            0.0
        };
    Vec4::new(
        (s(7.0 * p.x + 1.0) * 0.85 + checker).min(1.0),
        (s(9.0 * p.y + 2.0) * 0.85 + checker).min(1.0),
        (s(11.0 * p.z + 3.0) * 0.85 + checker).min(1.0),
        1.0,
    )
}

/// Positions, faces and their mesh colors.
pub(crate) type ColoredMesh = (Vec<Vec3>, Vec<[u32; 3]>, MeshColors);

/// An icosphere with mesh colors from [`procedural`]; face `f` gets resolution
/// `resolutions[f % len]` (mixed resolutions exercise the edge rule).
pub(crate) fn colored_sphere(subdivisions: u32, resolutions: &[u32]) -> Result<ColoredMesh, Error> {
    let Shape {
        positions: v,
        faces: f,
    } = icosphere(subdivisions);
    let topo = Topology::from_triangles(&f, v.len() as u32)?;
    let res: Vec<Resolution> = (0..f.len())
        .map(|i| Resolution::new(resolutions[i % resolutions.len()]))
        .collect::<Result<_, _>>()?;
    let mc = MeshColors::from_fn(topo, &res, &v, |s: SampleSite| {
        procedural(s.position.as_vec3())
    })?;
    Ok((v, f, mc))
}
