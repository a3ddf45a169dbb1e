//! Points on edges and vertices, weights that are a few ulps off, negative weights and huge
//! resolutions: no panic, the result in range, and continuous.

mod common;

use common::{Rng, Split, bits, edge_bary, lattice_bary, max_diff, random_grid, res};
use meshcolors::glam::{Vec3, Vec4};
use meshcolors::{Filter, MeshColors, MipChain, Query, Topology, filter};
use proptest::prelude::*;

fn ulps(x: f32, k: i32) -> f32 {
    // Steps through the representable values (x >= 0 here).
    f32::from_bits((x.to_bits() as i64 + i64::from(k)).max(0) as u32)
}

/// Colors are in [0, 1]; a convex combination stays there up to one rounding.
fn in_range(c: Vec4) -> bool {
    c.is_finite() && c.min_element() >= -1e-6 && c.max_element() <= 1.0 + 1e-6
}

#[test]
fn corners_return_the_vertex_colors_and_edges_stay_on_the_edge() {
    let colors = random_grid(3, Split::Mixed, &[1, 2, 4, 8, 32], 1);
    let chain = MipChain::build(&colors);
    let mut rng = Rng(2);
    for f in 0..chain.topology().face_count() {
        let kf = chain.face_level(f);
        for k in 0..=kf {
            let r = 1u32 << k;
            let lod = f32::from(kf - k);
            for (c, (i, j)) in [(0, 0), (r, 0), (0, r)].into_iter().enumerate() {
                let mut b = [0.0f32; 3];
                b[c] = 1.0;
                for filt in Filter::ALL {
                    let got = filter::sample(&chain, filt, &Query::new(f, b, lod)).unwrap();
                    assert_eq!(bits(got), bits(chain.point(f, k, i, j)));
                }
            }
            // On edge v0-v1 (b2 = 0) the result depends on (b0, b1) only: the v2 side is
            // never read, so changing every sample off the edge would not move it. Check
            // against the 1D interpolation of the edge's lattice points.
            for _ in 0..50 {
                let t = rng.unit();
                let got = filter::sample(
                    &chain,
                    Filter::Linear,
                    &Query::new(f, [1.0 - t, t, 0.0], lod),
                )
                .unwrap();
                let x = r as f32 * t / ((1.0 - t) + t);
                let i = (x as u32).min(r - 1);
                let (a, b) = (chain.point(f, k, i, 0), chain.point(f, k, i + 1, 0));
                let want = a + (b - a) * (x - i as f32);
                assert!(max_diff(got, want) <= 4.0 * f32::EPSILON, "{got} vs {want}");
            }
        }
    }
}

#[test]
fn weights_a_few_ulps_off_or_slightly_negative_move_the_result_by_ulps() {
    let colors = random_grid(3, Split::Mixed, &[1, 2, 8, 32], 3);
    let chain = MipChain::build(&colors);
    let mut rng = Rng(4);
    let faces = chain.topology().face_count();
    let mut worst = 0.0f32;
    for _ in 0..20_000 {
        let f = rng.below(faces);
        let r = chain.resolution(f).get() as f32;
        let mut b = rng.bary();
        // Half the time, start exactly on a lattice point, an edge or a vertex, where the
        // choice of cell is decided by the rounding.
        match rng.below(4) {
            0 => {
                let rr = chain.resolution(f).get();
                let i = rng.below(rr + 1);
                let j = rng.below(rr + 1 - i);
                b = lattice_bary(rr, i, j);
            }
            1 => b[rng.below(3) as usize] = 0.0,
            _ => {}
        }
        let lod = rng.unit() * 6.0 - 0.5;
        let q = Query::new(f, b, lod);
        let off = Query::new(
            f,
            [
                ulps(b[0], rng.below(9) as i32 - 4),
                ulps(b[1], rng.below(9) as i32 - 4),
                ulps(b[2], rng.below(9) as i32 - 4),
            ],
            lod,
        );
        // One weight a hair below 0, and the same hair above: a point just outside an edge
        // and its mirror inside.
        let mut z = rng.below(3) as usize;
        if (0..3).all(|n| n == z || b[n] == 0.0) {
            // On a vertex: the other weights must keep the point in the face.
            z = (z + 1) % 3;
        }
        let hair = f32::EPSILON * rng.unit();
        let (mut nb, mut pb) = (b, b);
        nb[z] = -hair;
        pb[z] = hair;
        let neg = Query::new(f, nb, lod);
        let pos = Query::new(f, pb, lod);
        let s: f32 = pb.iter().sum();
        for filt in [Filter::Linear, Filter::Trilinear] {
            let c = filter::sample(&chain, filt, &q).unwrap();
            let co = filter::sample(&chain, filt, &off).unwrap();
            let cn = filter::sample(&chain, filt, &neg).unwrap();
            assert!(
                in_range(c) && in_range(co) && in_range(cn),
                "{q:?}: {c} {co} {cn}"
            );
            // 4 ulps of weight move the point by 4 r ulps of a lattice spacing; the colors
            // change by at most 1 per spacing.
            let d = max_diff(c, co);
            assert!(
                d <= (8.0 + 8.0 * r) * f32::EPSILON,
                "{q:?} vs {off:?}: {c} vs {co}"
            );
            worst = worst.max(d / f32::EPSILON);
            // A negative weight of up to 1 ulp is clamped to 0: the point moves by that.
            let b0 = Query::new(f, neg.bary.map(|x| x.max(0.0)), lod);
            let c0 = filter::sample(&chain, filt, &b0).unwrap();
            assert_eq!(bits(cn), bits(c0), "negative weights are read as 0");
            // Across the edge the result is continuous: the hair moves the (normalised) point
            // by at most r hair / s lattice spacings.
            let cp = filter::sample(&chain, filt, &pos).unwrap();
            assert!(
                max_diff(cn, cp) <= (8.0 + 4.0 * r / s) * f32::EPSILON,
                "{neg:?} vs {pos:?}: {cn} vs {cp}"
            );
        }
        let n = filter::sample(&chain, Filter::Nearest, &off).unwrap();
        assert!(in_range(n));
    }
    eprintln!("few-ulp weight changes moved colors by at most {worst:.1} ulps");
}

#[test]
fn rounding_past_the_long_edge_stays_in_the_face() {
    // `r - x` rounds up when x is tiny, so y may reach r with x > 0: once an out-of-face read
    // (a panic in debug builds). These points are within an ulp of vertex v2.
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    for r in [2u32, 8, 64, 1024] {
        let mut rng = Rng(u64::from(r));
        let colors = MeshColors::from_fn(topo.clone(), &[res(r), res(1)], &[Vec3::ZERO; 4], |_| {
            rng.color()
        })
        .unwrap();
        let chain = MipChain::build(&colors);
        let v2 = chain.point(0, chain.face_level(0), 0, r);
        for b in [
            [0.0, 1e-8, 1.0],
            [0.0, 1e-12, 1.0],
            [1e-9, 1e-9, 1.0],
            [0.0, 3e-8, 0.99999994],
            [0.0, 1.0, 1e-9],
            [1e-9, 1.0, 1e-9],
        ] {
            for filt in Filter::ALL {
                let c = filter::sample(&chain, filt, &Query::new(0, b, 0.0)).unwrap();
                assert!(in_range(c), "R={r} {b:?}: {c}");
                if b[2] == 1.0 {
                    assert!(max_diff(c, v2) <= 1e-4, "R={r} {b:?}: {c} vs {v2}");
                }
            }
        }
    }
}

#[test]
fn a_huge_face_is_continuous_and_in_range() {
    // R = 4096 (8.4 M samples) next to R = 2, sharing an edge.
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let mut rng = Rng(5);
    let colors = MeshColors::from_fn(topo, &[res(4096), res(2)], &[Vec3::ZERO; 4], |_| {
        rng.color()
    })
    .unwrap();
    let chain = MipChain::build(&colors);
    let r = 4096.0f32;
    for _ in 0..20_000 {
        let f = rng.below(2);
        let mut b = rng.bary();
        if rng.below(4) == 0 {
            // Onto an edge, renormalised so that the step below is one in the face's own
            // coordinates.
            b[rng.below(3) as usize] = 0.0;
            let s = b[0] + b[1] + b[2];
            b = b.map(|x| x / s);
        }
        let lod = rng.unit() * 14.0 - 1.0;
        let q = Query::new(f, b, lod);
        // A step of 2^-20 in the weights: 1/256 of a lattice spacing at R = 4096.
        let h = 1.0 / (1u32 << 20) as f32;
        let q2 = Query::new(f, [b[0] - h, b[1] + h, b[2]], lod);
        for filt in [Filter::Linear, Filter::Trilinear] {
            let c = filter::sample(&chain, filt, &q).unwrap();
            let c2 = filter::sample(&chain, filt, &q2).unwrap();
            assert!(in_range(c) && in_range(c2), "{q:?}: {c}");
            // Colors differ by at most 1 between neighbours: the step moves the result by at
            // most 2 r h (two weights change), plus rounding.
            assert!(
                max_diff(c, c2) <= 2.0 * r * h + 1e-5,
                "{q:?} vs {q2:?}: {c} vs {c2}"
            );
        }
        assert!(in_range(
            filter::sample(&chain, Filter::Nearest, &q).unwrap()
        ));
    }
    // Across the shared edge the two faces agree at every level the small face has.
    let topo = chain.topology();
    let edge_bary = |f: u32, t: f32| edge_bary(topo, f, [1, 2], t);
    for k in 0..=1u8 {
        for m in 0..=256 {
            let t = m as f32 / 256.0;
            let a = filter::sample(
                &chain,
                Filter::Linear,
                &Query::new(0, edge_bary(0, t), f32::from(12 - k)),
            )
            .unwrap();
            let b = filter::sample(
                &chain,
                Filter::Linear,
                &Query::new(1, edge_bary(1, t), f32::from(1 - k)),
            )
            .unwrap();
            assert!(
                max_diff(a, b) <= 8.0 * f32::EPSILON,
                "level {k}, t={t}: {a} vs {b}"
            );
        }
    }
}

fn small_chain() -> MipChain {
    MipChain::build(&random_grid(2, Split::Mixed, &[1, 2, 4, 8], 6))
}

/// Finding 8 of issue 8: the color function sees each sample's position as the `f64`
/// barycentric combination of the vertex positions, not one rounded to `f32`. On a triangle
/// near 10 (where an `f32` ulp is 9.5e-7) with a field of slope 10, rounding the position to
/// `f32` moves the color by up to about 5e-6; from the `f64` position, the color is the field's
/// value rounded once to `f32`.
#[test]
fn color_functions_see_f64_positions() {
    use meshcolors::glam::DVec3;
    let p = [
        DVec3::new(10.0 + 1e-9, 10.0, 10.0),
        DVec3::new(10.1, 10.0 + 3e-9, 9.9),
        DVec3::new(10.03, 10.2, 10.0 + 7e-9),
    ];
    let field = |q: DVec3| (10.0 * (q.x + q.y + q.z)).sin();
    let exact = |b: Vec3| {
        let b = b.as_dvec3();
        p[0] * b.x + p[1] * b.y + p[2] * b.z
    };
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let r = res(64);
    let mut worst_f32_positions = 0.0f64;
    let mut sites = 0;
    let mc = MeshColors::from_fn_f64(topo.clone(), &[r], &p, |s| {
        assert_eq!(s.position, exact(s.bary), "{s:?}");
        let rounded = s.position.as_vec3().as_dvec3();
        worst_f32_positions = worst_f32_positions.max((field(rounded) - field(s.position)).abs());
        sites += 1;
        Vec4::new(field(s.position) as f32, 0.0, 0.0, 1.0)
    })
    .unwrap();
    assert_eq!(sites, r.face_samples());
    assert!(worst_f32_positions > 1e-6, "{worst_f32_positions}");
    let n = r.get();
    for j in 0..=n {
        for i in 0..=n - j {
            let b = Vec3::new((n - i - j) as f32, i as f32, j as f32) / n as f32;
            let got = mc.get(0, i, j).unwrap().x;
            // One rounding of a value in [-1, 1]: half an ulp of 1.
            let err = (f64::from(got) - field(exact(b))).abs();
            assert!(err <= f64::from(f32::EPSILON) / 2.0, "({i}, {j}): {err}");
        }
    }
    // `f32` positions are widened exactly and combined in `f64` too.
    let p32: Vec<Vec3> = p.iter().map(|q| q.as_vec3()).collect();
    let mut finer = 0;
    MeshColors::from_fn(topo, &[r], &p32, |s| {
        let b = s.bary.as_dvec3();
        let want = p32[0].as_dvec3() * b.x + p32[1].as_dvec3() * b.y + p32[2].as_dvec3() * b.z;
        assert_eq!(s.position, want);
        finer += usize::from(s.position != s.position.as_vec3().as_dvec3());
        Vec4::ONE
    })
    .unwrap();
    assert!(finer > 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Any finite weights (huge, tiny, subnormal, negative) and any lod: a color in range or
    /// a typed error, never a panic.
    #[test]
    fn any_query_gives_a_color_in_range_or_an_error(
        face in 0u32..8,
        b0 in any::<f32>(), b1 in any::<f32>(), b2 in any::<f32>(),
        lod in any::<f32>(),
    ) {
        thread_local!(static CHAIN: MipChain = small_chain());
        CHAIN.with(|chain| {
            let q = Query::new(face, [b0, b1, b2], lod);
            for filt in Filter::ALL {
                match (q.validate(0, chain.topology()), filter::sample(chain, filt, &q)) {
                    (Ok(()), Ok(c)) => prop_assert!(in_range(c), "{q:?}: {c}"),
                    (Err(e), Err(e2)) => {
                        prop_assert_eq!(&e, &e2);
                        let is_invalid = matches!(e, meshcolors::Error::InvalidQuery { .. });
                        prop_assert!(is_invalid);
                    }
                    (v, s) => prop_assert!(false, "validate {v:?} but sample {s:?}"),
                }
                if let Ok(g) = filter::sample_f64(chain, filt, &q) {
                    prop_assert!(in_range(g.as_vec4()));
                }
            }
            Ok(())
        })?;
    }

    /// Moving a point by a tiny step moves the color by a bounded amount: the filter is
    /// continuous, across cell, sub-triangle and face-edge boundaries alike.
    #[test]
    fn linear_filtering_is_lipschitz(
        face in 0u32..8,
        b1 in 0.0f32..1.0, b2 in 0.0f32..1.0,
        d1 in -1e-4f32..1e-4, d2 in -1e-4f32..1e-4,
        lod in -1.0f32..5.0,
    ) {
        thread_local!(static CHAIN: MipChain = small_chain());
        CHAIN.with(|chain| {
            let (b1, b2) = if b1 + b2 > 1.0 { (1.0 - b1, 1.0 - b2) } else { (b1, b2) };
            let p = Query::new(face, [1.0 - b1 - b2, b1, b2], lod);
            let (c1, c2) = ((b1 + d1).max(0.0), (b2 + d2).max(0.0));
            let q = Query::new(face, [(1.0 - c1 - c2).max(0.0), c1, c2], lod);
            let r = chain.resolution(face).get() as f32;
            for filt in [Filter::Linear, Filter::Trilinear] {
                let a = filter::sample(chain, filt, &p).unwrap();
                let b = filter::sample(chain, filt, &q).unwrap();
                // Each weight moves by at most |d1| + |d2| (the third one absorbs both);
                // a color changes by at most 1 per lattice spacing of 1/r.
                let step = (d1.abs() + d2.abs()) * 2.0;
                prop_assert!(max_diff(a, b) <= r * step * 2.0 + 1e-5, "{p:?} {q:?}: {a} {b}");
            }
            Ok(())
        })?;
    }
}
