//! The closest color face to a point: a bounding-volume hierarchy over the faces, searched
//! branch and bound, so [`super::RenderMesh::map_onto`] costs `O(log F)` per render vertex on
//! well-spread meshes instead of `O(F)`.

use alloc::vec::Vec;

use glam::DVec3;

use crate::{Error, Limits};

/// Faces per leaf.
const LEAF: usize = 4;

/// Bytes per face the hierarchy holds at most: the face order (4) and fewer than two nodes per
/// leaf of at least one face (2 * 56).
pub(super) const BYTES_PER_FACE: u64 = 4 + 2 * 56;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: the range of `order`; inner: `first` is the left child (the right is next to it
    /// in a separate slot), `count` is 0.
    first: u32,
    count: u32,
}

/// A hierarchy over triangles.
#[derive(Debug)]
pub(super) struct Closest {
    nodes: Vec<Node>,
    order: Vec<u32>,
    corners: Vec<[DVec3; 3]>,
}

impl Closest {
    /// Over the triangles `corners` for which `keep` holds (the others are never returned).
    /// Deterministic: splits at the median along the widest axis of the centroids, ties by
    /// face id.
    pub(super) fn new(
        corners: Vec<[DVec3; 3]>,
        keep: impl Fn(usize) -> bool,
        limits: &Limits,
        what: &'static str,
    ) -> Result<Self, Error> {
        let n = corners.len() as u64;
        let mut order: Vec<u32> = limits.vec_with_capacity(what, n)?;
        order.extend((0..corners.len() as u32).filter(|&f| keep(f as usize)));
        let mut nodes: Vec<Node> = limits.vec_with_capacity(what, 2 * n.max(1))?;
        let centroid = |f: u32| {
            let [a, b, c] = corners[f as usize];
            (a + b + c) / 3.0
        };
        if !order.is_empty() {
            // (node, start, end) to fill; children are allocated in pairs.
            nodes.push(Node {
                lo: DVec3::ZERO,
                hi: DVec3::ZERO,
                first: 0,
                count: 0,
            });
            let mut stack = alloc::vec![(0usize, 0usize, order.len())];
            while let Some((node, s, e)) = stack.pop() {
                let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
                for &f in &order[s..e] {
                    for p in corners[f as usize] {
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                }
                nodes[node].lo = lo;
                nodes[node].hi = hi;
                if e - s <= LEAF {
                    nodes[node].first = s as u32;
                    nodes[node].count = (e - s) as u32;
                    continue;
                }
                let (mut clo, mut chi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
                for &f in &order[s..e] {
                    let c = centroid(f);
                    clo = clo.min(c);
                    chi = chi.max(c);
                }
                let ext = chi - clo;
                let axis = if ext.x >= ext.y && ext.x >= ext.z {
                    0
                } else if ext.y >= ext.z {
                    1
                } else {
                    2
                };
                order[s..e].sort_unstable_by(|&a, &b| {
                    centroid(a)[axis]
                        .total_cmp(&centroid(b)[axis])
                        .then(a.cmp(&b))
                });
                let m = s + (e - s) / 2;
                let left = nodes.len();
                let blank = Node {
                    lo: DVec3::ZERO,
                    hi: DVec3::ZERO,
                    first: 0,
                    count: 0,
                };
                nodes.push(blank);
                nodes.push(blank);
                nodes[node].first = left as u32;
                stack.push((left, s, m));
                stack.push((left + 1, m, e));
            }
        }
        Ok(Closest {
            nodes,
            order,
            corners,
        })
    }

    /// The closest kept triangle to `x` and its squared distance, ties to the lower face id;
    /// `None` when none is kept.
    pub(super) fn find(&self, x: DVec3) -> Option<(f64, u32)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best: Option<(f64, u32)> = None;
        let mut stack = alloc::vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let d = box_distance2(x, node.lo, node.hi);
            // Visit a box at the best distance too: a lower face id there may tie.
            if best.is_some_and(|(bd, _)| d > bd) {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for &f in &self.order[s..s + node.count as usize] {
                    let df = distance2_to_triangle(x, self.corners[f as usize]);
                    if best.is_none_or(|(bd, bf)| df < bd || (df == bd && f < bf)) {
                        best = Some((df, f));
                    }
                }
            } else {
                let l = node.first as usize;
                // Nearer child last, so it is searched first.
                let (dl, dr) = (
                    box_distance2(x, self.nodes[l].lo, self.nodes[l].hi),
                    box_distance2(x, self.nodes[l + 1].lo, self.nodes[l + 1].hi),
                );
                if dl <= dr {
                    stack.extend([l + 1, l]);
                } else {
                    stack.extend([l, l + 1]);
                }
            }
        }
        best
    }
}

/// Squared distance from `x` to the box `[lo, hi]`.
fn box_distance2(x: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let d = (lo - x).max(DVec3::ZERO).max(x - hi);
    d.dot(d)
}

/// The squared distance from `p` to the triangle `abc` through its closest point (Ericson,
/// Real-Time Collision Detection, 5.1.5).
fn distance2_to_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    let q = if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = p - b;
        let (d3, d4) = (ab.dot(bp), ac.dot(bp));
        let cp = p - c;
        let (d5, d6) = (ab.dot(cp), ac.dot(cp));
        let vc = d1 * d4 - d3 * d2;
        let vb = d5 * d2 - d1 * d6;
        let va = d3 * d6 - d5 * d4;
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            a + ab * (d1 / (d1 - d3))
        } else if d6 >= 0.0 && d5 <= d6 {
            c
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            a + ac * (d2 / (d2 - d6))
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))
        } else {
            let denom = 1.0 / (va + vb + vc);
            a + ab * (vb * denom) + ac * (vc * denom)
        }
    };
    (p - q).length_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hierarchy finds what testing every face finds, ties included.
    #[test]
    fn finds_the_brute_force_answer() {
        let s = crate::shapes::icosphere(3);
        let corners: Vec<[DVec3; 3]> = s
            .faces
            .iter()
            .map(|f| f.map(|v| s.positions[v as usize].as_dvec3()))
            .collect();
        let keep = |f: usize| f % 7 != 3;
        let c = Closest::new(corners.clone(), keep, &Limits::DEFAULT, "t").unwrap();
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
        };
        // Random points, and the vertices themselves (many faces tie at distance 0).
        let mut points: Vec<DVec3> = (0..500)
            .map(|_| DVec3::new(next(), next(), next()))
            .collect();
        points.extend(s.positions.iter().map(|p| p.as_dvec3()));
        for x in points {
            let brute = corners
                .iter()
                .enumerate()
                .filter(|(f, _)| keep(*f))
                .map(|(f, t)| (distance2_to_triangle(x, *t), f as u32))
                .fold(None, |b: Option<(f64, u32)>, c| match b {
                    Some(b) if b.0 < c.0 || (b.0 == c.0 && b.1 < c.1) => Some(b),
                    _ => Some(c),
                });
            assert_eq!(c.find(x), brute, "{x}");
        }
        let none = Closest::new(corners, |_| false, &Limits::DEFAULT, "t").unwrap();
        assert_eq!(none.find(DVec3::ZERO), None);
    }
}
