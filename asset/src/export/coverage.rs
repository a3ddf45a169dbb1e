//! Conservative rasterization of UV triangles: which face each texel shows, and where.
//!
//! A texel is covered by a face when the open texel square meets the open UV triangle
//! (separating-axis test on the square's two axes and the triangle's three edge normals, with
//! touching counted as separated): every texel the triangle's interior passes through, not
//! only those whose centre it contains. The texel is evaluated at its centre's barycentrics
//! when the centre is inside the face, else at the point of the face closest to the centre.
//! A texel covered by several faces shows the one whose closest point is nearest to its
//! centre (distance 0 for every face containing it); ties go to the lower face.

use glam::{DVec2, Vec2};

/// No face covers the texel.
pub(crate) const NONE: u32 = u32::MAX;

/// Per texel, the face it shows and where.
#[derive(Debug)]
pub(crate) struct Coverage {
    pub(crate) size: u32,
    pub(crate) face: Vec<u32>,
    pub(crate) bary: Vec<[f32; 3]>,
    dist2: Vec<f64>,
    /// How many faces contain the texel's centre strictly inside (saturating at 2).
    inside: Vec<u8>,
}

/// What rasterizing one face did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FaceCoverage {
    /// The UV triangle has no area: no texel.
    Degenerate,
    /// It covers no texel of the image (it lies outside `[0, 1]^2`).
    Outside,
    /// It covers texels; `clipped` when part of it lies outside the image.
    Covered {
        /// Whether part of it lies outside `[0, 1]^2`.
        clipped: bool,
    },
}

impl Coverage {
    /// An empty `size x size` coverage (the caller checked the memory).
    pub(crate) fn new(size: u32) -> Coverage {
        let n = size as usize * size as usize;
        Coverage {
            size,
            face: vec![NONE; n],
            bary: vec![[0.0; 3]; n],
            dist2: vec![f64::INFINITY; n],
            inside: vec![0; n],
        }
    }

    /// Texels whose centre lies strictly inside more than one face: overlapping UVs.
    pub(crate) fn overlapping(&self) -> u64 {
        self.inside.iter().filter(|&&n| n > 1).count() as u64
    }

    /// Rasterizes face `f` with UVs `uv` (finite).
    pub(crate) fn add(&mut self, f: u32, uv: [Vec2; 3]) -> FaceCoverage {
        let s = f64::from(self.size);
        let p = uv.map(|q| q.as_dvec2() * s);
        let area2 = (p[1] - p[0]).perp_dot(p[2] - p[0]);
        if area2 == 0.0 || !area2.is_finite() {
            return FaceCoverage::Degenerate;
        }
        let sign = area2.signum();
        let area2 = area2.abs();
        // Edge k runs from p[k+1] to p[k+2], opposite vertex k; e_k >= 0 inside, and
        // e_k / area2 is the barycentric weight of vertex k.
        let edge: [(DVec2, DVec2); 3] = core::array::from_fn(|k| {
            let a = p[(k + 1) % 3];
            (a, p[(k + 2) % 3] - a)
        });
        let e = |k: usize, q: DVec2| sign * edge[k].1.perp_dot(q - edge[k].0);
        let reach: [f64; 3] =
            core::array::from_fn(|k| 0.5 * (edge[k].1.x.abs() + edge[k].1.y.abs()));
        let lo = p[0].min(p[1]).min(p[2]);
        let hi = p[0].max(p[1]).max(p[2]);
        let clipped = lo.x < 0.0 || lo.y < 0.0 || hi.x > s || hi.y > s;
        // Texels with x < hi.x and x + 1 > lo.x (open overlap of the bounding boxes).
        let first = |l: f64| l.floor().max(0.0);
        let last = |h: f64| (h.ceil() - 1.0).min(s - 1.0);
        let (x0, x1, y0, y1) = (first(lo.x), last(hi.x), first(lo.y), last(hi.y));
        if x0 > x1 || y0 > y1 {
            return FaceCoverage::Outside;
        }
        let mut any = false;
        for y in y0 as u32..=y1 as u32 {
            for x in x0 as u32..=x1 as u32 {
                let c = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                let ec = [e(0, c), e(1, c), e(2, c)];
                // Separated by an edge's line: even the square's farthest corner is outside.
                if (0..3).any(|k| ec[k] + reach[k] <= 0.0) {
                    continue;
                }
                any = true;
                let t = y as usize * self.size as usize + x as usize;
                let (d2, b) = if ec.iter().all(|&v| v >= 0.0) {
                    if ec.iter().all(|&v| v > 0.0) {
                        self.inside[t] = self.inside[t].saturating_add(1).min(2);
                    }
                    (0.0, ec.map(|v| v / area2))
                } else {
                    let q = closest_point(&p, c);
                    let b = [e(0, q), e(1, q), e(2, q)].map(|v| (v / area2).max(0.0));
                    ((q - c).length_squared(), b)
                };
                if d2 < self.dist2[t] {
                    self.dist2[t] = d2;
                    self.face[t] = f;
                    let sum = b[0] + b[1] + b[2];
                    self.bary[t] = b.map(|v| (v / sum) as f32);
                }
            }
        }
        if any {
            FaceCoverage::Covered { clipped }
        } else {
            FaceCoverage::Outside
        }
    }
}

/// The point of triangle `p` closest to `c`, which lies outside it: the closest point of the
/// nearest of its edges.
fn closest_point(p: &[DVec2; 3], c: DVec2) -> DVec2 {
    let mut best = p[0];
    let mut best_d = f64::INFINITY;
    for k in 0..3 {
        let (a, b) = (p[k], p[(k + 1) % 3]);
        let ab = b - a;
        let t = ((c - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        // A zero-length edge gives NaN: its closest point is its end.
        let q = if t.is_nan() { a } else { a + ab * t };
        let d = (q - c).length_squared();
        if d < best_d {
            best_d = d;
            best = q;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_texel_the_triangle_passes_through_is_covered_even_off_its_centre() {
        // A thin triangle along the top of row 0, centres of row 0 at y = 0.5 outside it.
        let mut c = Coverage::new(8);
        let uv = [
            Vec2::new(0.0, 0.01),
            Vec2::new(1.0, 0.01),
            Vec2::new(0.0, 0.04),
        ];
        assert_eq!(c.add(0, uv), FaceCoverage::Covered { clipped: false });
        // Row 0 (y in [0, 1] texels = [0, 0.125] in v): the triangle spans v 0.01 .. 0.04.
        let covered: Vec<usize> = (0..64).filter(|&t| c.face[t] == 0).collect();
        assert_eq!(covered, (0..8).collect::<Vec<_>>());
        // Every texel's barycentrics are on the face (non-negative, summing to 1).
        for t in covered {
            let b = c.bary[t];
            assert!(b.iter().all(|&x| x >= 0.0));
            assert!((b.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn touching_is_not_covering_and_the_lower_face_wins_a_tie() {
        let mut c = Coverage::new(4);
        // The lower-left half of texels [0, 2) x [0, 2), an edge along the diagonal.
        let a = [Vec2::ZERO, Vec2::new(0.5, 0.0), Vec2::new(0.0, 0.5)];
        let b = [
            Vec2::new(0.5, 0.0),
            Vec2::new(0.5, 0.5),
            Vec2::new(0.0, 0.5),
        ];
        c.add(0, a);
        c.add(1, b);
        // Texel (2, 0) only touches both faces at the corner (2, 0) texels: nothing.
        assert_eq!(c.face[2], NONE);
        // Texels (1, 0) and (0, 1) have their centres on the shared diagonal, in both faces
        // at distance 0: the lower face wins.
        assert_eq!((c.face[1], c.face[4]), (0, 0));
        // Texel (0, 0) only touches face 1 along the diagonal: face 0's alone.
        assert_eq!(c.face[0], 0);
        assert_eq!(c.face[5], 1);
        // A centre on an edge is not strictly inside: no overlap.
        assert_eq!(c.overlapping(), 0);
    }

    #[test]
    fn degenerate_and_outside_faces_cover_nothing() {
        let mut c = Coverage::new(4);
        let line = [Vec2::ZERO, Vec2::ONE, Vec2::splat(0.5)];
        assert_eq!(c.add(0, line), FaceCoverage::Degenerate);
        let away = [Vec2::splat(2.0), Vec2::new(3.0, 2.0), Vec2::new(2.0, 3.0)];
        assert_eq!(c.add(1, away), FaceCoverage::Outside);
        let half = [
            Vec2::new(-1.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 1.0),
        ];
        assert_eq!(c.add(2, half), FaceCoverage::Covered { clipped: true });
    }
}
