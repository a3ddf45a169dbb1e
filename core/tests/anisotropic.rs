//! Exact anisotropic filtering (`meshcolors::anisotropic`): no seam at any edge or level, one
//! probe for an isotropic footprint (bit-equal to trilinear), constants kept exactly, linear
//! fields reproduced, walks that follow the true geometry of a flat grid, typed errors.

mod common;

use common::{Rng, bits, edge_bary, max_diff, mixed_mesh, res};
use meshcolors::anisotropic::{
    self, AnisotropicOptions, Ellipse, FootprintQuery, MAX_PROBES, ProbeRule, RATIO_SLACK,
};
use meshcolors::glam::{DVec3, Vec3, Vec4};
use meshcolors::shapes;
use meshcolors::{Error, Filter, MeshColors, MipChain, Query, Topology, filter};

const EPS: f32 = f32::EPSILON;

/// A `(b1, b2)` derivative of `face_a` carried across its edge `(lo, hi)` into `face_b` by
/// parallelogram unfolding, written out here independently of the library: with `c` the third
/// vertex of `face_a` and `d` that of `face_b`, weights `(wa, wb, wc)` become
/// `(wa + wc, wb + wc, -wc)` on `(lo, hi, d)`.
fn transport(topo: &Topology, face_a: u32, face_b: u32, lo: u32, hi: u32, v: [f32; 2]) -> [f32; 2] {
    let va = topo.face(face_a);
    let vb = topo.face(face_b);
    let w = [-(v[0] + v[1]), v[0], v[1]];
    let at = |verts: [u32; 3], x: u32| verts.iter().position(|&y| y == x).unwrap();
    let (a_lo, a_hi) = (at(va, lo), at(va, hi));
    let a_c = 3 - a_lo - a_hi;
    let (b_lo, b_hi) = (at(vb, lo), at(vb, hi));
    let b_d = 3 - b_lo - b_hi;
    let mut out = [0.0f32; 3];
    out[b_lo] = w[a_lo] + w[a_c];
    out[b_hi] = w[a_hi] + w[a_c];
    out[b_d] = -w[a_c];
    [out[1], out[2]]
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
fn anisotropic_filtering_has_no_seam_at_any_edge_or_level() {
    let colors = mixed_mesh(7);
    let chain = MipChain::build(&colors);
    let topo = chain.topology();
    let options = AnisotropicOptions::default();
    let mut rng = Rng(8);
    let mut compared = 0u32;
    let mut crossed = 0u32;
    let mut worst = 0.0f32;
    let mut multi = 0u32;
    let mut levels_read = [false; 6];
    for (a, b, lo, hi) in face_pairs(topo) {
        for m in 1..16 {
            // Dyadic t: the point is exact in both faces' barycentrics. Not the ends: at a
            // vertex of valence other than 6 a straight walk has no unique continuation (see
            // the module docs), `vertices_of_valence_six_are_seamless_too` tests them.
            let t = m as f32 / 16.0;
            // Footprints from 2^-9 to 2 face units, ratios from 1 to 64 (clamped at 16).
            for _ in 0..20 {
                let size = 2f32.powf(-9.0 + 10.0 * rng.unit());
                let thin = 2f32.powf(-6.0 * rng.unit());
                let angle = rng.unit() * std::f32::consts::TAU;
                let (c, s) = (angle.cos(), angle.sin());
                let u = [c * size, s * size];
                let w = [-s * size * thin, c * size * thin];
                let mix = rng.unit();
                let dx = [dyadic_of(u[0]), dyadic_of(u[1])];
                let dy = [dyadic_of(w[0] + mix * u[0]), dyadic_of(w[1] + mix * u[1])];
                let qa = FootprintQuery::new(a, edge_bary(topo, a, [lo, hi], t), dx, dy);
                let qb = FootprintQuery::new(
                    b,
                    edge_bary(topo, b, [lo, hi], t),
                    transport(topo, a, b, lo, hi, dx),
                    transport(topo, a, b, lo, hi, dy),
                );
                let pa = anisotropic::probes(&chain, &qa, &options).unwrap();
                let pb = anisotropic::probes(&chain, &qb, &options).unwrap();
                // The lattice metric is preserved by the unfolding: the same ellipse.
                let (ea, eb) = (pa.ellipse, pb.ellipse);
                assert!(
                    (ea.major - eb.major).abs() <= 1e-12 * ea.major
                        && (ea.minor - eb.minor).abs() <= 1e-12 * ea.major,
                    "faces {a}/{b}: ellipse {ea:?} vs {eb:?}"
                );
                if pa.len() != pb.len() {
                    // The probe count steps at ratios `k + 1/256`: only there may the two
                    // sides' roundings pick different counts.
                    let step = (pa.ratio - RATIO_SLACK).fract();
                    assert!(
                        !(1e-9..=1.0 - 1e-9).contains(&step),
                        "faces {a}/{b}: {} vs {} probes at ratio {}",
                        pa.len(),
                        pb.len(),
                        pa.ratio
                    );
                    continue;
                }
                if pa.len() > 1 {
                    multi += 1;
                }
                crossed += u32::from(pa.crossings() > 0);
                let mut r_max = 1u32;
                for p in pa.as_slice().iter().chain(pb.as_slice()) {
                    let kf = chain.face_level(p.query.face);
                    r_max = r_max.max(1 << kf);
                    let blend = filter::select_levels(Filter::Trilinear, kf, p.query.lod);
                    levels_read[blend.fine as usize] = true;
                    if blend.t > 0.0 {
                        levels_read[blend.fine as usize - 1] = true;
                    }
                }
                let ca = anisotropic::sample(&chain, &qa, &options).unwrap();
                let cb = anisotropic::sample(&chain, &qb, &options).unwrap();
                let scale = ca.abs().max_element().max(1.0);
                let d = max_diff(ca, cb) / scale;
                // Each probe lands on the same surface point from both faces, up to the f64
                // walk (relative 1e-15, negligible) and the rounding of its barycentrics to
                // f32 in each face's coordinates. As in `seams.rs`, that moves the point by
                // an ulp and the color by the slope (R * 4 per unit, R the finest face a
                // probe reads) plus 8 ulps of the interpolation's own roundings; the blend
                // weight, from a level of detail rounded to f32 in each face, adds at most an
                // ulp of the level times the level difference (8 ulps); the two means
                // round once each (1 ulp).
                let bound = (25.0 + 4.0 * r_max as f32) * EPS;
                assert!(
                    d <= bound,
                    "faces {a} (R={}) and {b} (R={}), t={t}, {} probes: {ca} vs {cb}",
                    chain.resolution(a).get(),
                    chain.resolution(b).get(),
                    pa.len()
                );
                worst = worst.max(d);
                compared += 1;
            }
        }
    }
    eprintln!(
        "anisotropic seams: {compared} pairs ({multi} with several probes, {crossed} crossing \
         an edge), worst {:.2} ulps",
        worst / EPS
    );
    assert!(compared > 10_000);
    assert!(multi > compared / 2, "too few anisotropic footprints");
    assert!(crossed > compared / 2, "too few probes leave the face");
    assert!(
        levels_read.iter().all(|&r| r),
        "some level is never read: {levels_read:?}"
    );
}

/// `x` rounded to a multiple of `2^-19`, `|k| < 2^20`: the sums of up to three such
/// components that [`transport`] forms are below 6 and multiples of `2^-19`, 22 bits, so they
/// are exact in `f32` and the footprint reaches the other face without rounding.
fn dyadic_of(x: f32) -> f32 {
    let k = (x * 524_288.0).round().clamp(-1_048_575.0, 1_048_575.0);
    k / 524_288.0
}

/// A footprint that is a circle of radius `sigma` in the lattice metric, turned by `angle`:
/// the lattice frame's `(x, y)` is `(b1 + b2 / 2, b2 sqrt(3) / 2)`.
fn round_footprint(sigma: f64, angle: f64) -> ([f32; 2], [f32; 2]) {
    let h = 3f64.sqrt() / 2.0;
    let back = |x: f64, y: f64| {
        let b2 = y / h;
        [(x - 0.5 * b2) as f32, b2 as f32]
    };
    let (c, s) = (angle.cos() * sigma, angle.sin() * sigma);
    (back(c, s), back(-s, c))
}

#[test]
fn an_isotropic_footprint_is_one_trilinear_probe_bit_equal_to_filter() {
    let chain = MipChain::build(&mixed_mesh(9));
    let topo = chain.topology();
    let options = AnisotropicOptions::default();
    let mut rng = Rng(10);
    let mut levels = Vec::new();
    for n in 0..2000 {
        let face = rng.below(topo.face_count());
        let bary = rng.bary();
        let sigma = 2f64.powf(-8.0 + 9.0 * f64::from(rng.unit()));
        let (dx, dy) = round_footprint(sigma, f64::from(rng.unit()) * 7.0);
        let q = FootprintQuery::new(face, bary, dx, dy);
        let set = anisotropic::probes(&chain, &q, &options).unwrap();
        // Rounding the derivatives to f32 leaves the axes equal to about 1e-7, far inside
        // the 1/256 slack.
        assert_eq!(set.len(), 1, "query {n}: {:?}", set.ellipse);
        let probe = set.as_slice()[0].query;
        assert_eq!(probe.face, face);
        assert_eq!(bits_of(probe.bary), bits_of(bary));
        // The level of detail is log2(R sigma), to the rounding of the derivatives
        // (relative 2^-24 of sigma: 1e-7 of a level) and of the f32 result.
        let want = (f64::from(chain.face_level(face)) + sigma.log2()) as f32;
        assert!(
            (probe.lod - want).abs() <= 1e-6,
            "query {n}: lod {} for {want}",
            probe.lod
        );
        let got = anisotropic::sample(&chain, &q, &options).unwrap();
        let tri = filter::sample(&chain, Filter::Trilinear, &probe).unwrap();
        assert_eq!(bits(got), bits(tri), "query {n}");
        let gold = anisotropic::sample_f64(&chain, &q, &options).unwrap();
        let tri64 = filter::sample_f64(&chain, Filter::Trilinear, &probe).unwrap();
        assert_eq!(gold, tri64, "query {n}");
        levels.push(probe.lod);
    }
    assert!(levels.iter().any(|&l| l < 0.0) && levels.iter().any(|&l| l > 5.0));
}

fn bits_of(b: [f32; 3]) -> [u32; 3] {
    b.map(f32::to_bits)
}

#[test]
fn probe_count_follows_the_ratio_and_the_clamp_raises_the_level() {
    let chain = MipChain::build(&mixed_mesh(11));
    let face = 0;
    let kf = f64::from(chain.face_level(face));
    let q = |dx: [f32; 2], dy: [f32; 2]| FootprintQuery::new(face, [0.4, 0.3, 0.3], dx, dy);
    // Along the leg b1 the lattice metric is the (b1, b2) one: dx = (s, 0) has length s; dy
    // perpendicular in the lattice frame, (-1/2, 1) t, has length t sqrt(3)/2.
    let h = 3f64.sqrt() / 2.0;
    for (ratio, max, want) in [
        (1.003, 16.0, 1),
        (1.01, 16.0, 2),
        (2.0, 16.0, 2),
        (2.5, 16.0, 3),
        (7.2, 16.0, 8),
        (40.0, 16.0, 16),
        (40.0, 4.0, 4),
        (40.0, 1.0, 1),
    ] {
        let s = 1.0 / 64.0;
        let t = s / ratio / h;
        let dx = [s as f32, 0.0];
        let dy = [(-0.5 * t) as f32, t as f32];
        let options = AnisotropicOptions::new(max as f32, ProbeRule::Ratio).unwrap();
        let set = anisotropic::probes(&chain, &q(dx, dy), &options).unwrap();
        assert_eq!(set.len(), want, "ratio {ratio}, max {max}");
        let rho = ratio.min(max);
        assert!(
            (set.ratio - rho).abs() <= 1e-5 * rho,
            "{} vs {rho}",
            set.ratio
        );
        // Every probe at the level of the (widened) minor axis, s / rho.
        let lod = (kf + (s / rho).log2()) as f32;
        for p in set.as_slice() {
            assert!(
                (p.query.lod - lod).abs() <= 1e-5,
                "{} vs {lod}",
                p.query.lod
            );
        }
        // Fixed counts take that many whatever the ratio.
        let fixed = AnisotropicOptions::new(max as f32, ProbeRule::Fixed(5)).unwrap();
        assert_eq!(
            anisotropic::probes(&chain, &q(dx, dy), &fixed)
                .unwrap()
                .len(),
            5
        );
    }
}

#[test]
fn probes_are_spread_symmetrically_over_the_major_axis() {
    // One big face so that no probe leaves it: the probes' barycentrics are then p + o_k a.
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let colors = MeshColors::from_vertex_colors(topo, &[res(64)], &[Vec4::ONE; 3]).unwrap();
    let chain = MipChain::build(&colors);
    let (s, t) = (0.08f32, 0.01f32);
    let q = FootprintQuery::new(0, [0.4, 0.3, 0.3], [s, 0.0], [0.0, t]);
    let el = Ellipse::of(q.db_dx, q.db_dy);
    let set = anisotropic::probes(&chain, &q, &AnisotropicOptions::default()).unwrap();
    let n = set.len();
    assert!(n >= 6, "{n} probes for {el:?}");
    let m = el.major / set.ratio;
    for (k, p) in set.as_slice().iter().enumerate() {
        assert_eq!(p.query.face, 0);
        assert_eq!(p.crossings, 0);
        let o = (k as f64 / (n - 1) as f64 - 0.5) * (el.major - m) / el.major;
        for c in 0..3 {
            let want = [0.4, 0.3, 0.3][c] + o * el.axis[c];
            assert!(
                (f64::from(p.query.bary[c]) - want).abs() <= 1e-7,
                "probe {k}: {:?}, offset {o}",
                p.query.bary
            );
        }
    }
    // The major axis has the ellipse's length in the lattice metric.
    let [_, a1, a2] = el.axis;
    let len = (a1 * a1 + a1 * a2 + a2 * a2).sqrt();
    assert!((len - el.major).abs() <= 1e-12 * el.major);
}

/// A flat `n x n` grid of unit quads (every quad cut the same way, so each face's neighbour is
/// the parallelogram unfolding of it) at resolution `r`, colored by `color(position)`.
fn flat_grid(n: u32, r: u32, mut color: impl FnMut(DVec3) -> Vec4) -> (MipChain, Vec<Vec3>) {
    let shape = shapes::grid(n);
    let topo = Topology::from_triangles(&shape.faces, shape.positions.len() as u32).unwrap();
    let rs = vec![res(r); shape.faces.len()];
    let colors =
        MeshColors::from_fn(topo, &rs, &shape.positions, |site| color(site.position)).unwrap();
    (MipChain::build(&colors), shape.positions)
}

fn position(topo: &Topology, positions: &[Vec3], face: u32, b: [f64; 3]) -> DVec3 {
    let v = topo.face(face);
    (0..3)
        .map(|k| positions[v[k] as usize].as_dvec3() * b[k])
        .sum()
}

#[test]
fn walks_follow_the_true_geometry_of_a_flat_grid() {
    let (chain, positions) = flat_grid(10, 4, |_| Vec4::ONE);
    let topo = chain.topology();
    let mut rng = Rng(12);
    let mut far = 0;
    for _ in 0..3000 {
        let face = rng.below(topo.face_count());
        let b = rng.bary().map(f64::from);
        let s = b.iter().sum::<f64>();
        let b = b.map(|w| w / s);
        let d1 = (f64::from(rng.unit()) - 0.5) * 6.0;
        let d2 = (f64::from(rng.unit()) - 0.5) * 6.0;
        let delta = [-(d1 + d2), d1, d2];
        let start = position(topo, &positions, face, b);
        let want = start + position(topo, &positions, face, delta);
        let end = anisotropic::walk(topo, face, b, delta);
        let got = position(topo, &positions, end.face, end.bary);
        let inside = (0.0..=10.0).contains(&want.x) && (0.0..=10.0).contains(&want.y);
        if inside {
            assert!(!end.clamped);
            assert!(
                (got - want).length() <= 1e-12,
                "from face {face} {b:?} by {delta:?}: {got} vs {want}"
            );
            assert!(end.bary.iter().all(|&w| w >= 0.0));
            far += u32::from(end.crossings >= 3);
        } else {
            // Off the grid: stopped on its boundary, where the segment leaves it.
            assert!(end.clamped);
            assert!(
                got.x.abs() < 1e-12
                    || got.y.abs() < 1e-12
                    || (got.x - 10.0).abs() < 1e-12
                    || (got.y - 10.0).abs() < 1e-12,
                "{got}"
            );
            let along = (got - start).cross(want - start).length();
            assert!(
                along <= 1e-9 * (want - start).length(),
                "off the segment: {got}"
            );
        }
    }
    assert!(far > 300, "{far} walks crossed three edges or more");
}

#[test]
fn a_constant_field_gives_the_constant_exactly() {
    let c = Vec4::new(0.3, 0.7, 0.123_456_7, 1.0);
    let (chain, _) = flat_grid(6, 8, |_| c);
    let topo = chain.topology();
    let mut rng = Rng(13);
    let options = AnisotropicOptions::new(64.0, ProbeRule::Ratio).unwrap();
    let mut clamped = 0;
    for _ in 0..3000 {
        let face = rng.below(topo.face_count());
        let s = 2f32.powf(-8.0 + 10.0 * rng.unit());
        let dx = [s * (rng.unit() - 0.5), s * (rng.unit() - 0.5)];
        let thin = 2f32.powf(-7.0 * rng.unit());
        let dy = [-dx[1] * thin, dx[0] * thin];
        let q = FootprintQuery::new(face, rng.bary(), dx, dy);
        let got = anisotropic::sample(&chain, &q, &options).unwrap();
        assert_eq!(bits(got), bits(c), "{q:?}");
        let gold = anisotropic::sample_f64(&chain, &q, &options).unwrap();
        assert_eq!(gold, c.as_dvec4(), "{q:?}");
        let set = anisotropic::probes(&chain, &q, &options).unwrap();
        clamped += set.as_slice().iter().filter(|p| p.clamped).count();
    }
    assert!(clamped > 100, "{clamped} probes stopped at the boundary");
}

#[test]
fn a_linear_field_is_reproduced_in_the_interior() {
    // A linear field on a flat grid whose vertices all have valence 6 inside: every mip level
    // keeps it (the hat weighs opposite neighbours alike), each probe reads it at its point,
    // and the probes are symmetric about the centre, so their mean is the field there.
    let field = |p: DVec3| {
        Vec4::new(
            (0.1 + 0.05 * p.x) as f32,
            (0.9 - 0.04 * p.y) as f32,
            (0.2 + 0.02 * p.x + 0.03 * p.y) as f32,
            1.0,
        )
    };
    let n = 12;
    let (chain, positions) = flat_grid(n, 8, field);
    let topo = chain.topology();
    let options = AnisotropicOptions::default();
    let mut rng = Rng(14);
    let mut tested = 0;
    let mut worst = 0.0f32;
    for _ in 0..12_000 {
        let face = rng.below(topo.face_count());
        let bary = rng.bary();
        let b = bary.map(f64::from);
        let centre = position(topo, &positions, face, b);
        let s = 2f32.powf(-6.0 + 7.0 * rng.unit());
        let dx = [s * (rng.unit() - 0.5), s * (rng.unit() - 0.5)];
        let thin = 2f32.powf(-5.0 * rng.unit());
        let dy = [-dx[1] * thin, dx[0] * thin];
        let q = FootprintQuery::new(face, bary, dx, dy);
        let set = anisotropic::probes(&chain, &q, &options).unwrap();
        // Keep footprints whose probes lie in [4, 8]^2. A level-l value depends on level-l+1
        // samples at most sqrt(2) 2^-(l+1) away, so the boundary's renormalised hats reach
        // at most sqrt(2) sum 2^-(l+1) < 1.42 units in; a probe's samples at any level are
        // within its face (1 unit), so they all lie in [3, 9]^2, clear of that zone.
        let inside = set.as_slice().iter().all(|p| {
            let x = position(topo, &positions, p.query.face, p.query.bary.map(f64::from));
            (4.0..=8.0).contains(&x.x) && (4.0..=8.0).contains(&x.y)
        });
        if !inside || set.len() < 2 {
            continue;
        }
        let got = anisotropic::sample(&chain, &q, &options).unwrap();
        let want = field(centre);
        // Roundings, in units u = 2^-24 of colors below 1: stored samples 1 u, one per mip
        // level (3 at R = 8) 3 u, the f32 interpolation 5 u, the f32 barycentrics and the
        // cell coordinates moving the point (slope 0.05 per unit) under 1 u, the trilinear
        // blend 3 u, the mean 1 u, the expected value 1 u: 15 u. The f64 walk adds 1e-15.
        let bound = 16.0 * EPS / 2.0;
        let d = max_diff(got, want);
        assert!(d <= bound, "{q:?}: {got} vs {want} ({} probes)", set.len());
        worst = worst.max(d);
        tested += 1;
    }
    eprintln!(
        "linear field: {tested} anisotropic footprints, worst {:.2} u",
        worst / (EPS / 2.0)
    );
    assert!(tested > 500, "{tested}");
}

/// The `(b1, b2)` derivative on `face` of the in-plane displacement `v` of a flat grid of
/// unit right triangles: the legs are unit axis steps, so the solve is exact.
fn face_derivative(topo: &Topology, positions: &[Vec3], face: u32, v: [f32; 2]) -> [f32; 2] {
    let p = topo.face(face).map(|k| positions[k as usize]);
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let det = e1.x * e2.y - e1.y * e2.x;
    [
        (v[0] * e2.y - v[1] * e2.x) / det,
        (e1.x * v[1] - e1.y * v[0]) / det,
    ]
}

#[test]
fn vertices_of_valence_six_are_seamless_too() {
    // On a flat regular grid every inner vertex has valence 6, the faces' unfoldings close up
    // around it, and a footprint given in the plane is the same footprint in every face.
    let mut rng = Rng(17);
    let (chain, positions) = flat_grid(6, 8, |_| rng.color());
    let topo = chain.topology();
    let options = AnisotropicOptions::default();
    let mut rng = Rng(18);
    let mut compared = 0;
    let mut worst = 0.0f32;
    for v in 0..topo.vertex_count() {
        let p = positions[v as usize];
        if p.x < 1.0 || p.y < 1.0 || p.x > 5.0 || p.y > 5.0 {
            continue;
        }
        let faces: Vec<u32> = (0..topo.face_count())
            .filter(|&f| topo.face(f).contains(&v))
            .collect();
        assert_eq!(faces.len(), 6);
        for _ in 0..40 {
            let size = 2f32.powf(-8.0 + 8.0 * rng.unit());
            let angle = rng.unit() * std::f32::consts::TAU;
            let thin = 2f32.powf(-5.0 * rng.unit());
            let u = [dyadic_of(angle.cos() * size), dyadic_of(angle.sin() * size)];
            let w = [dyadic_of(-u[1] * thin), dyadic_of(u[0] * thin)];
            let c: Vec<Vec4> = faces
                .iter()
                .map(|&f| {
                    let mut b = [0.0; 3];
                    b[topo.face(f).iter().position(|&x| x == v).unwrap()] = 1.0;
                    let dx = face_derivative(topo, &positions, f, u);
                    let dy = face_derivative(topo, &positions, f, w);
                    let q = FootprintQuery::new(f, b, dx, dy);
                    anisotropic::sample(&chain, &q, &options).unwrap()
                })
                .collect();
            for x in &c[1..] {
                let d = max_diff(c[0], *x);
                // As in the edge test, with R = 8.
                assert!(d <= (25.0 + 4.0 * 8.0) * EPS, "vertex {v}: {c:?}");
                worst = worst.max(d);
            }
            compared += 1;
        }
    }
    eprintln!(
        "anisotropic seams at vertices: {compared} footprints, worst {:.2} ulps",
        worst / EPS
    );
    assert!(compared >= 25 * 40);
}

#[test]
fn infinite_zero_and_nan_footprints() {
    let chain = MipChain::build(&mixed_mesh(15));
    let options = AnisotropicOptions::default();
    let bary = [0.2, 0.5, 0.3];
    for (dx, dy, lod) in [
        ([f32::INFINITY, 0.0], [0.0, 0.1], f32::INFINITY),
        ([0.0, f32::NEG_INFINITY], [0.0, 0.1], f32::INFINITY),
        ([0.0, 0.0], [0.0, 0.0], f32::NEG_INFINITY),
    ] {
        let q = FootprintQuery::new(3, bary, dx, dy);
        let set = anisotropic::probes(&chain, &q, &options).unwrap();
        assert_eq!(set.len(), 1);
        assert_eq!(set.as_slice()[0].query.lod, lod);
        let tri = filter::sample(&chain, Filter::Trilinear, &Query::new(3, bary, lod)).unwrap();
        assert_eq!(
            bits(anisotropic::sample(&chain, &q, &options).unwrap()),
            bits(tri)
        );
    }
    let nan = FootprintQuery::new(3, bary, [f32::NAN, 0.0], [0.0, 0.1]);
    assert!(matches!(
        anisotropic::sample(&chain, &nan, &options),
        Err(Error::InvalidQuery { index: 0, .. })
    ));
    let faces = chain.topology().face_count();
    let out = FootprintQuery::new(faces, bary, [0.1, 0.0], [0.0, 0.1]);
    assert_eq!(
        anisotropic::sample(&chain, &out, &options),
        Err(Error::InvalidQuery {
            index: 0,
            reason: "face id out of range"
        })
    );
    let bad = FootprintQuery::new(0, [f32::NAN, 0.5, 0.5], [0.1, 0.0], [0.0, 0.1]);
    assert!(matches!(
        anisotropic::sample_f64(&chain, &bad, &options),
        Err(Error::InvalidQuery { index: 0, .. })
    ));
}

#[test]
fn bad_options_are_typed_errors() {
    for max in [f32::NAN, 0.5, 0.0, -2.0, 65.0, f32::INFINITY] {
        assert!(
            matches!(
                AnisotropicOptions::new(max, ProbeRule::Ratio),
                Err(Error::Unsupported(_))
            ),
            "{max}"
        );
    }
    for n in [0u8, MAX_PROBES as u8 + 1, 255] {
        assert!(matches!(
            AnisotropicOptions::new(4.0, ProbeRule::Fixed(n)),
            Err(Error::Unsupported(_))
        ));
    }
    let ok = AnisotropicOptions::new(1.0, ProbeRule::Fixed(MAX_PROBES as u8)).unwrap();
    assert_eq!(ok.max_anisotropy(), 1.0);
    assert_eq!(ok.probes(), ProbeRule::Fixed(64));
}

#[test]
fn the_boundary_clamps_probes_onto_the_edge() {
    // One face: every probe that would leave it stops on its edge.
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let mut rng = Rng(16);
    let colors = MeshColors::from_fn(topo, &[res(16)], &[Vec3::ZERO; 3], |_| rng.color()).unwrap();
    let chain = MipChain::build(&colors);
    let q = FootprintQuery::new(0, [0.1, 0.8, 0.1], [0.0, 0.6], [0.01, 0.0]);
    let set = anisotropic::probes(&chain, &q, &AnisotropicOptions::default()).unwrap();
    let clamped: Vec<_> = set.as_slice().iter().filter(|p| p.clamped).collect();
    assert!(!clamped.is_empty());
    for p in clamped {
        assert!(p.query.bary.contains(&0.0), "{:?}", p.query.bary);
    }
    let c = anisotropic::sample(&chain, &q, &AnisotropicOptions::default()).unwrap();
    assert!(c.is_finite());
}

#[test]
fn walks_cross_non_manifold_edges_into_the_first_other_face() {
    // Edge (0, 1) has three faces; from face 1 a walk across it goes into face 0 (the first
    // other face listed), from face 0 into face 1.
    let topo = Topology::from_triangles(&[[0, 1, 2], [1, 0, 3], [0, 1, 4]], 5).unwrap();
    let e = topo.face_edges(0)[0].edge;
    assert_eq!(
        topo.edge_faces(e)
            .iter()
            .map(|&(f, _)| f)
            .collect::<Vec<_>>(),
        [0, 1, 2]
    );
    // In face 1 = (1, 0, 3): from the middle of its edge (1, 0) away from vertex 3.
    let end = anisotropic::walk(&topo, 1, [0.4, 0.4, 0.2], [0.2, 0.2, -0.4]);
    assert_eq!(end.face, 0);
    assert_eq!(end.crossings, 1);
    // Unfolded: (w1, w0, w3) = (0.6, 0.6, -0.2) becomes 0.4, 0.4 on the edge and 0.2 on
    // vertex 2.
    for (got, want) in end.bary.iter().zip([0.4, 0.4, 0.2]) {
        assert!((got - want).abs() < 1e-12, "{:?}", end.bary);
    }
    let end = anisotropic::walk(&topo, 2, [0.4, 0.4, 0.2], [0.2, 0.2, -0.4]);
    assert_eq!(end.face, 0);
    let end = anisotropic::walk(&topo, 0, [0.4, 0.4, 0.2], [0.2, 0.2, -0.4]);
    assert_eq!(end.face, 1);
}
