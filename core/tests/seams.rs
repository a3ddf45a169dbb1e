//! Along every shared edge the faces on either side give the same color, at every level and
//! across resolutions, with linear and with trilinear filtering.

mod common;

use common::{Rng, edge_bary, max_diff, mixed_mesh, res};
use meshcolors::glam::Vec4;
use meshcolors::{Filter, MeshColors, MipChain, Query, Topology, filter};

/// Parameters along an edge: dyadic ones (exact `1 - t`), the ends, and random ones.
fn params(rng: &mut Rng) -> Vec<f32> {
    let mut ts: Vec<f32> = (0..=128).map(|m| m as f32 / 128.0).collect();
    ts.extend((0..64).map(|_| rng.unit()));
    ts
}

/// Every pair of distinct faces around every edge, with the edge's endpoints.
fn face_pairs(topo: &Topology) -> Vec<(u32, u32, u32, u32)> {
    let mut out = Vec::new();
    for e in 0..topo.edge_count() {
        let [lo, hi] = topo.edge(e);
        let fs = topo.edge_faces(e);
        for (n, &(a, _)) in fs.iter().enumerate() {
            for &(b, _) in &fs[n + 1..] {
                out.push((a, b, lo, hi));
            }
        }
    }
    out
}

#[test]
fn the_mesh_has_the_resolution_pairs_we_test() {
    let colors = mixed_mesh(1);
    let chain = MipChain::build(&colors);
    let pairs: Vec<(u32, u32)> = face_pairs(chain.topology())
        .iter()
        .map(|&(a, b, _, _)| {
            let (ra, rb) = (chain.resolution(a).get(), chain.resolution(b).get());
            (ra.min(rb), ra.max(rb))
        })
        .collect();
    for want in [(2, 8), (8, 32), (2, 32), (8, 8)] {
        assert!(
            pairs.contains(&want),
            "no edge between R = {} and R = {}",
            want.0,
            want.1
        );
    }
    assert!(
        pairs.iter().any(|p| p.0 == 1 && p.1 > 1),
        "no edge next to vertex colors"
    );
}

#[test]
fn linear_agrees_across_every_edge_at_every_level() {
    let colors = mixed_mesh(2);
    let chain = MipChain::build(&colors);
    let topo = chain.topology();
    let mut rng = Rng(3);
    let mut worst = 0.0f32;
    let mut worst_dyadic = 0.0f32;
    let mut compared = 0u32;
    for (a, b, lo, hi) in face_pairs(topo) {
        let (ka, kb) = (chain.face_level(a), chain.face_level(b));
        // The edge is stored at the smaller level: at or above it both faces read the edge's
        // own piecewise-linear function, so any two such levels agree; below it, the same
        // absolute level does.
        let ke = ka.min(kb);
        for la in 0..=ka {
            for lb in 0..=kb {
                if la != lb && (la < ke || lb < ke) {
                    continue;
                }
                for (n, t) in params(&mut rng).into_iter().enumerate() {
                    let qa = Query::new(a, edge_bary(topo, a, [lo, hi], t), f32::from(ka - la));
                    let qb = Query::new(b, edge_bary(topo, b, [lo, hi], t), f32::from(kb - lb));
                    let ca = filter::sample(&chain, Filter::Linear, &qa).unwrap();
                    let cb = filter::sample(&chain, Filter::Linear, &qb).unwrap();
                    let d = max_diff(ca, cb);
                    let scale = ca.abs().max_element().max(1.0);
                    if n <= 128 {
                        // Dyadic t: both faces see the same exact point; only the order of
                        // the interpolation's roundings differs.
                        assert!(
                            d <= 8.0 * f32::EPSILON * scale,
                            "faces {a} (R={}) and {b} (R={}), levels {la}/{lb}, t={t}: {ca} vs {cb}",
                            1 << ka,
                            1 << kb
                        );
                        worst_dyadic = worst_dyadic.max(d / scale);
                    } else {
                        // Random t: `1 - t` rounds, moving the point by up to half an ulp;
                        // the color moves by that times the slope (up to R * 4 per unit).
                        let r = f32::from(1u16 << ka.max(kb));
                        assert!(
                            d <= (8.0 + 4.0 * r) * f32::EPSILON * scale,
                            "faces {a} and {b}, levels {la}/{lb}, t={t}: {ca} vs {cb}"
                        );
                    }
                    worst = worst.max(d / scale);
                    compared += 1;
                }
            }
        }
    }
    eprintln!(
        "seams, linear: {compared} pairs, worst {:.2} ulps (dyadic t {:.2} ulps)",
        worst / f32::EPSILON,
        worst_dyadic / f32::EPSILON
    );
    assert!(compared > 20_000);
}

#[test]
fn trilinear_agrees_across_every_edge_with_lods_from_one_footprint() {
    let colors = mixed_mesh(4);
    let chain = MipChain::build(&colors);
    let topo = chain.topology();
    let mut rng = Rng(5);
    let mut worst = 0.0f32;
    let mut compared = 0u32;
    // Footprints from 1/1024 to 2 barycentric units per pixel, in non-dyadic steps so that
    // the blend weights take many values.
    let footprints: Vec<f32> = (0..60)
        .map(|n| 2f32.powf(-10.0 + n as f32 * 0.19))
        .collect();
    for (a, b, lo, hi) in face_pairs(topo) {
        let (ra, rb) = (chain.resolution(a), chain.resolution(b));
        for &s in &footprints {
            let (dx, dy) = ([s, 0.3 * s], [-0.2 * s, 0.7 * s]);
            let la = filter::lod_from_footprint(ra, dx, dy);
            let lb = filter::lod_from_footprint(rb, dx, dy);
            let step = f32::from(ra.log2()) - f32::from(rb.log2());
            assert!(
                ((la - lb) - step).abs() <= 4.0 * f32::EPSILON * la.abs().max(1.0),
                "lods {la} and {lb} differ by {} for R {} and {}",
                la - lb,
                ra.get(),
                rb.get()
            );
            for t in params(&mut rng).into_iter().step_by(5) {
                let qa = Query::new(a, edge_bary(topo, a, [lo, hi], t), la);
                let qb = Query::new(b, edge_bary(topo, b, [lo, hi], t), lb);
                let ca = filter::sample(&chain, Filter::Trilinear, &qa).unwrap();
                let cb = filter::sample(&chain, Filter::Trilinear, &qb).unwrap();
                let scale = ca.abs().max_element().max(1.0);
                let d = max_diff(ca, cb) / scale;
                // Rounding of the point (see the linear test) plus that of the blend weight,
                // whose integer part differs between the faces.
                let r = f32::from(1u16 << ra.log2().max(rb.log2()));
                assert!(
                    d <= (16.0 + 4.0 * r) * f32::EPSILON,
                    "faces {a} (R={}) and {b} (R={}), lods {la}/{lb}, t={t}: {ca} vs {cb}",
                    ra.get(),
                    rb.get()
                );
                worst = worst.max(d);
                compared += 1;
            }
        }
    }
    eprintln!(
        "seams, trilinear: {compared} pairs, worst {:.2} ulps",
        worst / f32::EPSILON
    );
    assert!(compared > 10_000);
}

#[test]
fn non_manifold_and_reversed_edges_agree_too() {
    // Three faces on edge (0, 1), wound both ways, at resolutions 4, 16 and 2.
    let topo = Topology::from_triangles(&[[0, 1, 2], [1, 0, 3], [0, 1, 4]], 5).unwrap();
    let mut rng = Rng(6);
    let colors = MeshColors::from_fn(
        topo,
        &[res(4), res(16), res(2)],
        &[meshcolors::glam::Vec3::ZERO; 5],
        |_| rng.color(),
    )
    .unwrap();
    let chain = MipChain::build(&colors);
    let topo = chain.topology();
    for k in 0..=1u8 {
        for m in 0..=64 {
            let t = m as f32 / 64.0;
            let c: Vec<Vec4> = (0..3)
                .map(|f| {
                    let lod = f32::from(chain.face_level(f) - k);
                    let q = Query::new(f, edge_bary(topo, f, [0, 1], t), lod);
                    filter::sample(&chain, Filter::Linear, &q).unwrap()
                })
                .collect();
            assert!(max_diff(c[0], c[1]) <= 4.0 * f32::EPSILON, "{c:?}");
            assert!(max_diff(c[0], c[2]) <= 4.0 * f32::EPSILON, "{c:?}");
        }
    }
}
