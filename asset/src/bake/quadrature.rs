//! The hat-weighted integral of a face's color over each of its lattice points' footprints.
//!
//! # What is integrated
//! Linear filtering reconstructs a face's color as `sum_p C_p psi_p(x)`, `psi_p` the hat
//! function of lattice point `p` (1 at `p`, 0 at the other lattice points, linear on each
//! sub-triangle). The bake gives each stored sample the hat-weighted mean of the source over
//! its hat: `C_s = int phi_s T dA / int phi_s dA`, `phi_s` the sample's basis function on the
//! surface. This module computes, per face and lattice point, `int_face psi_p T dA` (up to a
//! per-face scale) and `int_face psi_p dA`; the caller adds them up over the faces around each
//! stored sample ([`super`]).
//!
//! # Quadrature
//! Each of the face's `R^2` sub-triangles is cut into `S^2` congruent micro-triangles (`S` per
//! side); the source is read once at each micro-triangle's centroid, and the read is added to
//! the sub-triangle's three corners weighted by the hat functions there: the centroid's
//! barycentric coordinates in the sub-triangle. Those are `(w0, w1, w2) / (3 S)` with integer
//! `w_k` (`3a + 1` or `3a + 2` for micro-triangle `a` along a side), kept as exact integers in
//! `f64`, so the hat weights of a lattice point sum to exactly `S^3` per sub-triangle it
//! touches and a constant source integrates to exactly that constant times the weight.
//!
//! The centroid rule is exact for a linear integrand on each micro-triangle; the integrand
//! (hat times source) is quadratic where the source is linear, so a single micro-triangle errs
//! by `A_m / 6 * sum_k d_k^T H d_k` (`H` the integrand's Hessian, `d_k` the centroid's offsets
//! to the micro-triangle's edge midpoints): second order in `1 / S`. Around a lattice point
//! whose six sub-triangles all lie in one plane at one scale (the interior of a regular grid)
//! the micro-centroids are symmetric about the point, so a source linear across them has a
//! hat-weighted mean equal to its value at the point, exactly up to rounding.

use glam::{DVec2, DVec4, Vec4};

use super::texture::LinearTexture;

/// What a face's color is, as a function of its barycentrics.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceSource<'a> {
    /// The material's base color factor.
    pub(crate) factor: Vec4,
    /// The base color texture and the face's corner UVs in texel units (`(u W, v H)`).
    pub(crate) texture: Option<(&'a LinearTexture, [DVec2; 3])>,
    /// Per-corner vertex colors.
    pub(crate) colors: Option<[DVec4; 3]>,
}

impl FaceSource<'_> {
    /// Whether the color is the same everywhere on the face (the factor alone).
    pub(crate) fn is_constant(&self) -> bool {
        self.texture.is_none() && self.colors.is_none()
    }
}

/// The micro-triangle centroids of a sub-triangle cut `S` per side: for each, the integer hat
/// weights `(w0, w1, w2)` of the sub-triangle's corners, `w0 + w1 + w2 = 3 S`.
pub(crate) fn micro_pattern(s: u32) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(s as usize * s as usize);
    let s3 = 3 * s;
    for b in 0..s {
        for a in 0..s - b {
            // Upward micro-triangle (a, b): centroid (3a + 1, 3b + 1) / (3 S).
            let (w1, w2) = (3 * a + 1, 3 * b + 1);
            out.push([f64::from(s3 - w1 - w2), f64::from(w1), f64::from(w2)]);
            if a + b + 2 <= s {
                // Downward micro-triangle (a, b): centroid (3a + 2, 3b + 2) / (3 S).
                let (w1, w2) = (3 * a + 2, 3 * b + 2);
                out.push([f64::from(s3 - w1 - w2), f64::from(w1), f64::from(w2)]);
            }
        }
    }
    out
}

/// A lattice point on the face's boundary (a corner or an edge), with its unscaled sums.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoundaryPoint {
    /// Lattice index `i` at the face's resolution.
    pub(crate) i: u32,
    /// Lattice index `j`.
    pub(crate) j: u32,
    /// `sum w T` over the micro-triangles of the sub-triangles it touches.
    pub(crate) weighted: DVec4,
    /// The number of sub-triangles it touches (1 at a corner, 3 on an edge): its hat weights
    /// sum to this times `S^3`.
    pub(crate) touches: u32,
}

/// One face's integrals.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FaceSums {
    /// The finished colors of the face's interior points, row by row in `j`, `i` ascending
    /// (the order of [`meshcolors::MeshColors`]' interior storage): an interior point's hat
    /// lies in this face only, so its mean needs no other face.
    pub(crate) interior: Vec<Vec4>,
    /// The corner and edge points, to be added up with the other faces around them.
    pub(crate) boundary: Vec<BoundaryPoint>,
    /// Source texture lookups (bilinear, 4 texels each).
    pub(crate) lookups: u64,
}

/// The color of `src` at a point given by its texel position `q` (meaningful with a texture)
/// and its interpolated vertex color `c` (meaningful with vertex colors).
#[inline]
fn color_at(src: &FaceSource<'_>, q: DVec2, c: DVec4) -> DVec4 {
    let mut out = src.factor.as_dvec4();
    if let Some((tex, _)) = src.texture {
        out *= tex.bilinear_texels(q);
    }
    if src.colors.is_some() {
        out *= c;
    }
    out
}

/// Integrates `src` over face lattice `r` with the micro-pattern `pattern` of `S = s`.
pub(crate) fn integrate(src: &FaceSource<'_>, r: u32, s: u32, pattern: &[[f64; 3]]) -> FaceSums {
    let interior_len = if r < 3 {
        0
    } else {
        (r as usize - 1) * (r as usize - 2) / 2
    };
    let mut sums = FaceSums {
        interior: Vec::with_capacity(interior_len),
        boundary: Vec::with_capacity(3 * r as usize),
        lookups: 0,
    };
    let s3 = f64::from(s).powi(3);
    let touches = |i: u32, j: u32| -> u32 {
        let corner = (i == 0 && j == 0) || i == r || j == r;
        if corner { 1 } else { 3 }
    };
    if src.is_constant() {
        // The mean of a constant is the constant: no quadrature needed.
        let f = src.factor;
        for j in 0..=r {
            for i in 0..=r - j {
                if j == 0 || i == 0 || i + j == r {
                    let t = touches(i, j);
                    sums.boundary.push(BoundaryPoint {
                        i,
                        j,
                        weighted: f.as_dvec4() * (f64::from(t) * s3),
                        touches: t,
                    });
                } else {
                    sums.interior.push(f);
                }
            }
        }
        return sums;
    }
    let rf = f64::from(r);
    let inv3s = 1.0 / f64::from(3 * s);
    // The texel position and vertex color at lattice point (x, y) (in lattice units).
    let (uv, col) = (
        src.texture.map(|(_, p)| p),
        src.colors.unwrap_or([DVec4::ONE; 3]),
    );
    let corner = |x: u32, y: u32| -> (DVec2, DVec4) {
        let (b1, b2) = (f64::from(x) / rf, f64::from(y) / rf);
        let q = uv.map_or(DVec2::ZERO, |p| {
            p[0] + (p[1] - p[0]) * b1 + (p[2] - p[0]) * b2
        });
        let c = col[0] + (col[1] - col[0]) * b1 + (col[2] - col[0]) * b2;
        (q, c)
    };
    let textured = src.texture.is_some();
    // Adds the micro-triangles of the sub-triangle with lattice corners `k` to `acc`.
    let sub = |k: [(u32, u32); 3], acc: [&mut DVec4; 3], lookups: &mut u64| {
        let (q0, c0) = corner(k[0].0, k[0].1);
        let (q1, c1) = corner(k[1].0, k[1].1);
        let (q2, c2) = corner(k[2].0, k[2].1);
        let (dq1, dq2) = (q1 - q0, q2 - q0);
        let (dc1, dc2) = (c1 - c0, c2 - c0);
        let mut a = [DVec4::ZERO; 3];
        for w in pattern {
            let (t1, t2) = (w[1] * inv3s, w[2] * inv3s);
            let v = color_at(src, q0 + dq1 * t1 + dq2 * t2, c0 + dc1 * t1 + dc2 * t2);
            a[0] += v * w[0];
            a[1] += v * w[1];
            a[2] += v * w[2];
        }
        if textured {
            *lookups += pattern.len() as u64;
        }
        let [p0, p1, p2] = acc;
        *p0 += a[0];
        *p1 += a[1];
        *p2 += a[2];
    };
    // Cell row j touches lattice rows j and j + 1; row j is complete once cell row j is done.
    let mut cur = vec![DVec4::ZERO; r as usize + 1];
    let mut next = vec![DVec4::ZERO; r as usize];
    let mut lookups = 0u64;
    for j in 0..r {
        let n = (r - j) as usize;
        for i in 0..n {
            // Upward: (i, j), (i + 1, j), (i, j + 1).
            let (a, b) = cur.split_at_mut(i + 1);
            let k = [(i as u32, j), (i as u32 + 1, j), (i as u32, j + 1)];
            sub(k, [&mut a[i], &mut b[0], &mut next[i]], &mut lookups);
            if i + 1 < n {
                // Downward: (i + 1, j + 1), (i, j + 1), (i + 1, j).
                let (a, b) = next.split_at_mut(i + 1);
                let k = [(i as u32 + 1, j + 1), (i as u32, j + 1), (i as u32 + 1, j)];
                sub(k, [&mut b[0], &mut a[i], &mut cur[i + 1]], &mut lookups);
            }
        }
        emit(&mut sums, r, j, &cur, s3, touches);
        cur = std::mem::take(&mut next);
        next = vec![DVec4::ZERO; n.saturating_sub(1)];
    }
    emit(&mut sums, r, r, &cur, s3, touches);
    sums.lookups = lookups;
    sums
}

/// Hands on lattice row `j` (complete): interior points as finished colors, the rest as
/// boundary points.
fn emit(
    sums: &mut FaceSums,
    r: u32,
    j: u32,
    row: &[DVec4],
    s3: f64,
    touches: impl Fn(u32, u32) -> u32,
) {
    for (i, &w) in row.iter().enumerate() {
        let i = i as u32;
        if j == 0 || i == 0 || i + j == r {
            sums.boundary.push(BoundaryPoint {
                i,
                j,
                weighted: w,
                touches: touches(i, j),
            });
        } else {
            // Six sub-triangles, each with hat weights summing to S^3.
            sums.interior.push((w / (6.0 * s3)).as_vec4());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Wrap;

    #[test]
    fn micro_pattern_has_s_squared_centroids_with_weights_summing_to_s_cubed() {
        for s in [1u32, 2, 3, 4, 7] {
            let p = micro_pattern(s);
            assert_eq!(p.len() as u32, s * s);
            for k in 0..3 {
                let total: f64 = p.iter().map(|w| w[k]).sum();
                // Each corner's weights sum to S^2 * 3S / 3.
                assert_eq!(total, f64::from(s).powi(3), "S = {s}, corner {k}");
            }
            assert!(p.iter().all(|w| w.iter().sum::<f64>() == f64::from(3 * s)));
        }
    }

    #[test]
    fn a_constant_texture_integrates_to_its_value_at_every_point() {
        let c = Vec4::new(0.25, 0.5, 0.125, 1.0);
        let tex = LinearTexture::from_linear("c", 3, 3, [Wrap::Repeat; 2], vec![c; 9]).unwrap();
        let src = FaceSource {
            factor: Vec4::ONE,
            texture: Some((
                &tex,
                [DVec2::ZERO, DVec2::new(3.0, 0.0), DVec2::new(0.0, 3.0)],
            )),
            colors: None,
        };
        for (r, s) in [(1, 3), (4, 2), (8, 1)] {
            let sums = integrate(&src, r, s, &micro_pattern(s));
            assert!(sums.interior.iter().all(|&x| x == c), "R = {r}");
            let s3 = f64::from(s).powi(3);
            for b in &sums.boundary {
                assert_eq!(b.weighted / (f64::from(b.touches) * s3), c.as_dvec4());
            }
            assert_eq!(sums.boundary.len() as u32, 3 * r);
            assert_eq!(sums.lookups, u64::from(r * r * s * s));
        }
    }
}
