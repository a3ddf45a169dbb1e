//! A color field linear in position is reproduced by linear filtering at every level.
//!
//! The hat filter of the mip chain is symmetric, so it keeps a linear field wherever a
//! sample's whole neighbourhood is present and regular: inside every face (an interior sample
//! only ever gathers interior samples of the finer level), along edges between two faces
//! whose lattices continue each other, and at interior vertices of a regular grid. On the
//! boundary a sample lacks half its neighbours and the renormalised filter moves it towards
//! the inside; that bias stays on the boundary samples (no interior or edge sample reads a
//! coarser boundary one), so faces that do not touch the boundary are exact at every level.

mod common;

use common::{Rng, Split, grid, resolutions};
use meshcolors::glam::{DVec4, Vec3, Vec4};
use meshcolors::{Filter, MeshColors, MipChain, Query, Topology, filter};

/// Dyadic coefficients, so that every sample of the field is exact in `f32`.
fn field(p: Vec3) -> Vec4 {
    Vec4::new(
        0.25 + 0.125 * p.x - 0.0625 * p.y,
        1.0 - 0.03125 * p.x + 0.25 * p.y,
        -2.0 + 0.5 * p.x,
        0.5,
    )
}

fn field64(p: [f64; 2]) -> DVec4 {
    DVec4::new(
        0.25 + 0.125 * p[0] - 0.0625 * p[1],
        1.0 - 0.03125 * p[0] + 0.25 * p[1],
        -2.0 + 0.5 * p[0],
        0.5,
    )
}

const N: u32 = 6;

fn touches_boundary(topo: &Topology, f: u32) -> bool {
    topo.face(f).iter().any(|&v| {
        let (x, y) = (v % (N + 1), v / (N + 1));
        x == 0 || y == 0 || x == N || y == N
    })
}

/// Checks linear filtering at every level of every face against the field; returns the
/// worst error in units of the field's largest value's ulp.
fn check(colors: &MeshColors, positions: &[Vec3], seed: u64) -> f32 {
    let chain = MipChain::build(colors);
    let topo = chain.topology();
    let mut rng = Rng(seed);
    let mut worst = 0.0f32;
    let mut interior_faces = 0;
    for f in 0..topo.face_count() {
        let kf = chain.face_level(f);
        let interior = !touches_boundary(topo, f);
        interior_faces += u32::from(interior);
        // Boundary faces are exact at their finest level only (see the module docs).
        let lowest = if interior { 0 } else { kf };
        let v = topo.face(f).map(|v| positions[v as usize]);
        for k in lowest..=kf {
            for _ in 0..200 {
                let b = rng.bary();
                let q = Query::new(f, b, f32::from(kf - k));
                let got = filter::sample(&chain, Filter::Linear, &q).unwrap();
                // The point `locate` reads: the weights as given, normalised.
                let s = f64::from(b[0]) + f64::from(b[1]) + f64::from(b[2]);
                let w = b.map(|x| f64::from(x) / s);
                let p = [0usize, 1].map(|d| (0..3).map(|c| w[c] * f64::from(v[c][d])).sum::<f64>());
                let want = field64(p);
                let err = (got.as_dvec4() - want).abs().max_element() as f32;
                // The field reaches about 3 here; a few ulps of that.
                let tol = 8.0 * f32::EPSILON * 4.0;
                assert!(
                    err <= tol,
                    "face {f} (R = {}) level {k}, {b:?}: {got} vs {want} ({err})",
                    1 << kf
                );
                worst = worst.max(err / (4.0 * f32::EPSILON));
            }
        }
        if interior && kf > 0 {
            // Trilinear blends two exact levels.
            for _ in 0..100 {
                let b = rng.bary();
                let q = Query::new(f, b, rng.unit() * f32::from(kf));
                let got = filter::sample(&chain, Filter::Trilinear, &q).unwrap();
                let p = [0usize, 1].map(|d| {
                    (0..3)
                        .map(|c| f64::from(b[c]) * f64::from(v[c][d]))
                        .sum::<f64>()
                });
                let err = (got.as_dvec4() - field64(p)).abs().max_element() as f32;
                assert!(
                    err <= 16.0 * f32::EPSILON * 4.0,
                    "trilinear face {f}: {err}"
                );
            }
        }
    }
    assert!(interior_faces >= 2 * (N - 2) * (N - 2));
    worst
}

#[test]
fn linear_field_from_fn_is_reproduced_at_every_level() {
    let (faces, nv, positions) = grid(N, Split::Regular);
    for (seed, choices) in [
        (1, &[16u32][..]),
        (2, &[2, 4, 8, 16, 32][..]),
        (3, &[1, 8][..]),
    ] {
        let mut rng = Rng(seed);
        let rs = resolutions(faces.len(), choices, &mut rng);
        let topo = Topology::from_triangles(&faces, nv).unwrap();
        let colors =
            MeshColors::from_fn(topo, &rs, &positions, |s| field(s.position.as_vec3())).unwrap();
        let worst = check(&colors, &positions, seed);
        eprintln!("linear field, resolutions {choices:?}: worst {worst:.2} ulps");
    }
}

#[test]
fn vertex_colors_of_a_linear_field_are_reproduced_at_every_level() {
    let (faces, nv, positions) = grid(N, Split::Regular);
    let mut rng = Rng(4);
    let rs = resolutions(faces.len(), &[4, 8, 32], &mut rng);
    let topo = Topology::from_triangles(&faces, nv).unwrap();
    let vc: Vec<Vec4> = positions.iter().map(|&p| field(p)).collect();
    let colors = MeshColors::from_vertex_colors(topo, &rs, &vc).unwrap();
    let worst = check(&colors, &positions, 5);
    eprintln!("linear vertex colors: worst {worst:.2} ulps");
}
