//! Per-face resolution from texel density, and fitting it to a memory budget.
//!
//! # Density
//! A face whose UV triangle covers `A` texels gets `R = 2^round(log2(sqrt(2 A)))`, clamped to
//! `1 ..= max`: its `R^2 / 2` lattice cells (pairs of sub-triangles) then match the `A`
//! texels it reads, one sample per texel. For a right isosceles UV triangle `sqrt(2 A)` is the
//! length of its legs in texels, for an equilateral one 0.93 times its side: "R is the edge
//! length in texels". The rounding is to the nearest power of two in `log2`, so a face gets
//! between 0.71 and 1.41 times the density of its texture.
//!
//! # Budget
//! The memory of mesh colors is what [`meshcolors::MeshColors::heap_bytes`] reports:
//! 16 bytes per stored color (`V` used vertices, `R_e - 1` per edge, `(R - 1)(R - 2) / 2` per
//! face interior, edges at the smallest `R` of their faces) plus 9 per vertex, edge and face.
//! Over a budget, every face of the largest `R` is halved, and again, until it fits: a uniform
//! lowering that keeps the ratios between faces below the top (and the mesh's smallest faces
//! untouched) as long as it can.

use meshcolors::Topology;

use super::BakeError;

/// Bytes per stored color.
const COLOR_BYTES: u64 = 16;
/// Bytes per vertex, edge and face besides its colors (its level and its start).
const ELEMENT_BYTES: u64 = 9;

/// The level of each edge: the smallest level of its faces.
pub(crate) fn edge_levels(topo: &Topology, face_k: &[u8]) -> Vec<u8> {
    let mut edge_k = vec![u8::MAX; topo.edge_count() as usize];
    for (f, &k) in face_k.iter().enumerate() {
        for fe in topo.face_edges(f as u32) {
            let e = &mut edge_k[fe.edge as usize];
            *e = (*e).min(k);
        }
    }
    edge_k
}

/// The level of each vertex (the smallest of its faces), `u8::MAX` for a vertex no face uses.
pub(crate) fn vertex_levels(topo: &Topology, face_k: &[u8]) -> Vec<u8> {
    let mut vertex_k = vec![u8::MAX; topo.vertex_count() as usize];
    for (f, &k) in face_k.iter().enumerate() {
        for v in topo.face(f as u32) {
            let e = &mut vertex_k[v as usize];
            *e = (*e).min(k);
        }
    }
    vertex_k
}

/// Samples strictly inside a face of level `k`.
fn interior(k: u8) -> u64 {
    let r = 1u64 << k;
    if r < 3 { 0 } else { (r - 1) * (r - 2) / 2 }
}

/// Stored colors of mesh colors with these face levels.
pub(crate) fn stored_samples(topo: &Topology, face_k: &[u8]) -> u64 {
    let used = vertex_levels(topo, face_k)
        .iter()
        .filter(|&&k| k != u8::MAX)
        .count() as u64;
    let edges: u64 = edge_levels(topo, face_k)
        .iter()
        .map(|&k| (1u64 << k) - 1)
        .sum();
    let faces: u64 = face_k.iter().map(|&k| interior(k)).sum();
    used + edges + faces
}

/// The bytes [`meshcolors::MeshColors::heap_bytes`] reports for these face levels.
pub(crate) fn mesh_color_bytes(topo: &Topology, face_k: &[u8]) -> u64 {
    let elements = u64::from(topo.vertex_count())
        + u64::from(topo.edge_count())
        + u64::from(topo.face_count());
    stored_samples(topo, face_k)
        .saturating_mul(COLOR_BYTES)
        .saturating_add(elements * ELEMENT_BYTES)
}

/// The level of a face whose UV triangle covers `texel_area` texels, at most `max_k`.
pub(crate) fn density_level(texel_area: f64, max_k: u8) -> u8 {
    let r = (2.0 * texel_area).sqrt();
    // NaN (and anything up to one texel) gets R = 1.
    if r.is_nan() || r <= 1.0 {
        return 0;
    }
    // round(log2 r) = floor(log2 r + 0.5); log2 of a finite positive f64 is finite.
    let k = (r.log2() + 0.5).floor();
    if k >= f64::from(max_k) {
        max_k
    } else {
        k as u8
    }
}

/// Halves every face of the largest level until the mesh colors fit `budget` bytes; returns
/// how many times it halved.
///
/// Errors: [`BakeError::BudgetTooSmall`] when even every face at `R = 1` is over the budget.
pub(crate) fn fit_budget(
    topo: &Topology,
    face_k: &mut [u8],
    budget: u64,
) -> Result<u32, BakeError> {
    let mut halvings = 0;
    loop {
        let bytes = mesh_color_bytes(topo, face_k);
        if bytes <= budget {
            return Ok(halvings);
        }
        let top = face_k.iter().copied().max().unwrap_or(0);
        if top == 0 {
            return Err(BakeError::BudgetTooSmall {
                budget,
                minimum: bytes,
            });
        }
        for k in face_k.iter_mut() {
            if *k == top {
                *k -= 1;
            }
        }
        halvings += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_rounds_to_the_nearest_power_of_two_in_log2() {
        // A right isosceles triangle with legs of L texels covers L^2 / 2.
        let area = |legs: f64| legs * legs / 2.0;
        assert_eq!(density_level(area(16.0), 13), 4);
        assert_eq!(density_level(area(22.0), 13), 4); // 22 < 16 * sqrt(2) = 22.6
        assert_eq!(density_level(area(23.0), 13), 5);
        assert_eq!(density_level(area(1000.0), 6), 6);
        assert_eq!(density_level(0.0, 6), 0);
        assert_eq!(density_level(f64::NAN, 6), 0);
        assert_eq!(density_level(f64::INFINITY, 6), 6);
    }

    #[test]
    fn budget_halves_the_largest_faces_first() {
        // Two triangles sharing an edge.
        let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
        let mut k = [4u8, 2];
        let full = mesh_color_bytes(&topo, &k);
        // (4 vertices + 4 edges at 15 or 3, the shared one at 3 + 105 + 3 interior) * 16
        // + 9 * (4 + 5 + 2).
        assert_eq!(full, (4 + 15 * 2 + 3 * 3 + 105 + 3) * 16 + 9 * 11);
        let halvings = fit_budget(&topo, &mut k, full - 1).unwrap();
        assert_eq!((halvings, k), (1, [3, 2]));
        let min = mesh_color_bytes(&topo, &[0, 0]);
        assert_eq!(
            fit_budget(&topo, &mut k, min - 1),
            Err(BakeError::BudgetTooSmall {
                budget: min - 1,
                minimum: min
            })
        );
        let mut k = [4u8, 2];
        assert_eq!(fit_budget(&topo, &mut k, min), Ok(4));
        assert_eq!(k, [0, 0]);
    }
}
