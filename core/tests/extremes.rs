//! The extremes suite: every quantity a user controls, at the ends of its range, against a bound
//! derived from the arithmetic. Each test prints one `extremes |` row (quantity, range, bound,
//! measured worst) for the table in the crate docs and the README
//! (`cargo test -p meshcolors --test extremes -- --nocapture | grep '^extremes'`), then
//! asserts the bound.
//!
//! Notation: `u = 2^-24` is the unit roundoff of `f32` (half its epsilon), `R` the face's
//! resolution, `|c|` the largest color magnitude.

mod common;

use std::sync::OnceLock;

use common::{Rng, bits, edge_bary, lattice_bary, max_diff, res};
use meshcolors::glam::{DVec3, DVec4, Vec3, Vec4};
use meshcolors::layout::LayoutOptions;
use meshcolors::limits::MAX_COLOR;
use meshcolors::{
    Error, Filter, MeshColors, MipChain, Query, Resolution, TextureLayout, Topology, filter,
};

const U: f64 = 1.0 / 16_777_216.0;

fn row(quantity: &str, range: &str, bound: f64, worst: f64) {
    println!("extremes | {quantity} | {range} | {bound:.3e} | {worst:.3e}");
    assert!(
        worst <= bound,
        "{quantity} ({range}): measured {worst:e} over the bound {bound:e}"
    );
}

/// Two faces sharing edge 1-2: face 0 at `r0`, face 1 at `r1`, random colors in `[-1, 1]`.
fn two_faces(r0: u32, r1: u32, seed: u64) -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let mut rng = Rng(seed);
    let colors = MeshColors::from_fn(topo, &[res(r0), res(r1)], &[Vec3::ZERO; 4], |_| {
        rng.color() * 2.0 - Vec4::ONE
    })
    .unwrap();
    MipChain::try_build(&colors).unwrap()
}

/// The largest face this crate accepts, `R = 8192` (33.6 M samples), next to an `R = 2` face;
/// built once for the tests that need it.
fn huge() -> &'static MipChain {
    static CHAIN: OnceLock<MipChain> = OnceLock::new();
    CHAIN.get_or_init(|| two_faces(Resolution::MAX.get(), 2, 1))
}

/// `|a - b|` over channels, `a` in `f32` against the gold in `f64`.
fn err(a: Vec4, gold: DVec4) -> f64 {
    (a.as_dvec4() - gold).abs().max_element()
}

#[test]
fn every_resolution_from_1_to_the_maximum() {
    // f32 against the f64 gold: `x = R b1 / s` carries 2 roundings (2u relative, so 2u R
    // absolute), and so does `y`; the differences of colors are at most 2|c|, and the
    // combination adds 6 roundings of |c|: |f32 - gold| <= u (8 R + 6) |c| per level, plus
    // the same again for the second level and the blend of trilinear.
    let mut worst_ratio = 0.0f64;
    for k in 0..=Resolution::MAX_LOG2 {
        let r = 1u32 << k;
        let chain = if k == Resolution::MAX_LOG2 {
            huge().clone()
        } else {
            two_faces(r, 2, 10 + u64::from(k))
        };
        let mut rng = Rng(20 + u64::from(k));
        for _ in 0..4000 {
            let q = Query::new(0, rng.bary(), rng.unit() * (f32::from(k) + 2.0) - 1.0);
            for filt in [Filter::Linear, Filter::Trilinear] {
                let a = filter::sample(&chain, filt, &q).unwrap();
                let g = filter::sample_f64(&chain, filt, &q).unwrap();
                let levels = if filt == Filter::Trilinear { 2.0 } else { 1.0 };
                let bound = U * (8.0 * f64::from(r) + 6.0) * levels + 4.0 * U;
                worst_ratio = worst_ratio.max(err(a, g) / bound);
            }
        }
    }
    row(
        "f32 filter vs f64 gold, per resolution",
        "R = 1 .. 8192, linear and trilinear",
        1.0,
        worst_ratio,
    );
}

#[test]
fn on_vertices_on_edges_and_one_ulp_inside() {
    let chain = huge();
    let kf = Resolution::MAX_LOG2;
    // On a vertex: the stored vertex color, bit for bit, at every level and filter.
    let mut vertex_mismatches = 0;
    for k in 0..=kf {
        let r = 1u32 << k;
        for (c, (i, j)) in [(0, 0), (r, 0), (0, r)].into_iter().enumerate() {
            let mut b = [0.0f32; 3];
            b[c] = 1.0;
            for filt in Filter::ALL {
                let got =
                    filter::sample(chain, filt, &Query::new(0, b, f32::from(kf - k))).unwrap();
                if bits(got) != bits(chain.point(0, k, i, j)) {
                    vertex_mismatches += 1;
                }
            }
        }
    }
    row(
        "on a vertex: differs from the stored vertex color",
        "R = 8192, every level and filter",
        0.0,
        f64::from(vertex_mismatches),
    );

    // One ulp inside a vertex: the point moves by R ulp(1) < 2^-10 lattice spacings, so the
    // color moves by at most that times the largest difference of neighbours (2), plus the
    // rounding of the combination (4u).
    let mut worst = 0.0f64;
    let mut bound = 0.0f64;
    for k in [0u8, 6, kf] {
        let r = f64::from(1u32 << k);
        let lod = f32::from(kf - k);
        let below_one = f32::from_bits(1.0f32.to_bits() - 1);
        let tiny = 1.0 - below_one;
        for (c, i, j) in [(0usize, 0u32, 0u32), (1, 1 << k, 0), (2, 0, 1 << k)] {
            let v = chain.point(0, k, i, j);
            for other in 0..3 {
                if other == c {
                    continue;
                }
                let mut b = [0.0f32; 3];
                b[c] = below_one;
                b[other] = tiny;
                let got = filter::sample(chain, Filter::Linear, &Query::new(0, b, lod)).unwrap();
                worst = worst.max(f64::from(max_diff(got, v)));
                bound = bound.max(r * f64::from(tiny) * 2.0 + 4.0 * U);
            }
        }
    }
    row(
        "one ulp inside a vertex: moves the color by",
        "R = 1, 64, 8192",
        bound,
        worst,
    );

    // On the shared edge: the R = 8192 face and the R = 2 face give the same color at the
    // levels both have (the edge is stored at R = 2, so both interpolate the same 3 points;
    // each side rounds its own weights: 8u).
    let topo = chain.topology();
    let edge_bary = |f: u32, t: f32| edge_bary(topo, f, [1, 2], t);
    let mut worst = 0.0f32;
    let mut rng = Rng(30);
    for k in 0..=1u8 {
        for n in 0..2000 {
            // Exact dyadic points, random points and points one ulp from the ends.
            let t = match n % 3 {
                0 => (n % 1024) as f32 / 1024.0,
                1 => rng.unit(),
                _ => f32::from_bits(((n % 7) + 1) as u32),
            };
            let a = filter::sample(
                chain,
                Filter::Linear,
                &Query::new(0, edge_bary(0, t), f32::from(kf - k)),
            )
            .unwrap();
            let b = filter::sample(
                chain,
                Filter::Linear,
                &Query::new(1, edge_bary(1, t), f32::from(1 - k)),
            )
            .unwrap();
            worst = worst.max(max_diff(a, b));
        }
    }
    row(
        "on an edge: the two faces differ by",
        "R = 8192 beside R = 2, levels 0-1",
        8.0 * U,
        f64::from(worst),
    );
}

#[test]
fn positions_from_1e_minus_20_to_1e20_and_far_from_the_origin() {
    // Colors are an affine function of the position in the triangle's own frame,
    // `(p - o) / s`, computed by the color function from the f64 sample position. The exact
    // value at lattice point (i, j) is the same affine function of its barycentrics. The f64
    // combination of the vertex positions and the subtraction of `o` cost a few f64
    // roundings relative to `|o| / s + 1`; storing the result in f32 costs u |c|.
    let corners = [DVec3::new(0.0, 0.0, 0.0), DVec3::X, DVec3::Y];
    let field = |q: DVec3| DVec4::new(q.x, q.y, 1.0 - q.x - q.y, 0.5 * q.x + 0.25);
    let mut worst_ratio = 0.0f64;
    let mut cases = 0;
    for (scale, offset) in [
        (1e-20, 0.0),
        (1e-10, 0.0),
        (1.0, 0.0),
        (1e10, 0.0),
        (1e20, 0.0),
        (1.0, 1e6),
        (1e-3, 1e6),
    ] {
        let o = DVec3::splat(offset);
        let positions: Vec<DVec3> = corners.iter().map(|&c| o + c * scale).collect();
        let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
        let r = 64;
        let colors = MeshColors::from_fn_f64(topo, &[res(r)], &positions, |s| {
            field((s.position - o) / scale).as_vec4()
        })
        .unwrap();
        let f64_err = 8.0 * (f64::EPSILON / 2.0) * (offset / scale + 1.0);
        for j in 0..=r {
            for i in 0..=r - j {
                let b = lattice_bary(r, i, j);
                let exact = field(DVec3::new(f64::from(b[1]), f64::from(b[2]), 0.0));
                let got = colors.get(0, i, j).unwrap();
                let bound = U * exact.abs().max_element() + 2.0 * f64_err;
                worst_ratio = worst_ratio.max(err(got, exact) / bound);
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 7 * 65 * 66 / 2);
    row(
        "sample colors from f64 positions vs the exact field",
        "scale 1e-20 .. 1e20, offset 1e6 at scale 1 and 1e-3",
        1.0,
        worst_ratio,
    );
}

#[test]
fn lod_at_plus_and_minus_infinity() {
    // -inf reads the finest level, +inf vertex colors: the same bits as the clamped ends.
    let chain = two_faces(64, 2, 40);
    let mut rng = Rng(41);
    let mut mismatches = 0;
    for _ in 0..2000 {
        let b = rng.bary();
        for filt in Filter::ALL {
            let s = |lod| filter::sample(&chain, filt, &Query::new(0, b, lod)).unwrap();
            mismatches += usize::from(bits(s(f32::NEG_INFINITY)) != bits(s(0.0)));
            mismatches += usize::from(bits(s(-1e30)) != bits(s(0.0)));
            mismatches += usize::from(bits(s(f32::INFINITY)) != bits(s(6.0)));
            mismatches += usize::from(bits(s(f32::MAX)) != bits(s(6.0)));
        }
    }
    row(
        "lod +-inf, +-f32::MAX: differs from the clamped level",
        "every filter, R = 64",
        0.0,
        mismatches as f64,
    );
    assert!(matches!(
        filter::sample(
            &chain,
            Filter::Linear,
            &Query::new(0, [1.0, 0.0, 0.0], f32::NAN)
        ),
        Err(Error::InvalidQuery { .. })
    ));
}

#[test]
fn weights_from_1e_minus_38_to_1e38() {
    // Scaling the weights by s changes x = R s b1 / (s b0 + s b1 + s b2) only by rounding:
    // 3 products and 2 sums before the division (6u relative on each side), so the point
    // moves by at most 12u R lattice spacings along each axis, the color by 2 |dc| 12u R (two
    // axes, neighbours differ by at most |dc| = 2), plus the rounding of the combination 4u.
    let chain = two_faces(256, 2, 50);
    let r = 256.0f64;
    let bound = 2.0 * 2.0 * 12.0 * U * r + 8.0 * U;
    let mut rng = Rng(51);
    let mut worst = 0.0f32;
    let scales = [
        1e-38f32,
        1e-30,
        1e-10,
        1.0,
        7.0,
        1e10,
        1e30,
        1e38,
        f32::MAX / 3.0,
        f32::MAX,
    ];
    for _ in 0..3000 {
        let b = rng.bary();
        let lod = rng.unit() * 9.0 - 1.0;
        let plain = filter::sample(&chain, Filter::Trilinear, &Query::new(0, b, lod)).unwrap();
        for s in scales {
            // f32::MAX * b can overflow a weight of 1; such a query is rejected, which the
            // test checks separately.
            let sb = b.map(|x| x * s);
            if sb.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let got = filter::sample(&chain, Filter::Trilinear, &Query::new(0, sb, lod))
                .unwrap_or_else(|e| panic!("weights {sb:?}: {e}"));
            assert!(got.is_finite());
            worst = worst.max(max_diff(got, plain));
        }
    }
    row(
        "weights scaled by s: moves the color by",
        "s = 1e-38 .. f32::MAX, trilinear, R = 256",
        bound,
        f64::from(worst),
    );
    // The largest finite weights, all three equal: the centroid.
    let centroid =
        filter::sample_f64(&chain, Filter::Linear, &Query::new(0, [1.0 / 3.0; 3], 0.0)).unwrap();
    let got = filter::sample(&chain, Filter::Linear, &Query::new(0, [f32::MAX; 3], 0.0)).unwrap();
    assert!(err(got, centroid) <= bound, "{got} vs {centroid}");
}

#[test]
fn colors_up_to_the_bound() {
    // Colors anywhere in [-MAX_COLOR, MAX_COLOR]: every filter stays finite, and the f32 path
    // keeps the relative error bound of every_resolution_... scaled by |c|.
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let mut rng = Rng(60);
    let m = MAX_COLOR;
    let colors = MeshColors::from_fn(topo, &[res(32), res(4)], &[Vec3::ZERO; 4], |_| {
        // Half of the channels at the bound itself, with either sign.
        (rng.color() * 2.0 - Vec4::ONE).map(|x| {
            if x.abs() > 0.5 {
                m * x.signum()
            } else {
                x * 2.0 * m
            }
        })
    })
    .unwrap();
    let chain = MipChain::try_build(&colors).unwrap();
    let mut worst_ratio = 0.0f64;
    let mut non_finite = 0;
    for _ in 0..20_000 {
        let f = rng.below(2);
        let q = Query::new(f, rng.bary(), rng.unit() * 8.0 - 1.0);
        for filt in Filter::ALL {
            let a = filter::sample(&chain, filt, &q).unwrap();
            let g = filter::sample_f64(&chain, filt, &q).unwrap();
            non_finite += usize::from(!a.is_finite() || !g.is_finite());
            let bound = (U * (8.0 * 32.0 + 6.0) * 2.0 + 4.0 * U) * f64::from(m);
            worst_ratio = worst_ratio.max(err(a, g) / bound);
        }
    }
    row(
        "colors at +-MAX_COLOR (2^64): non-finite results",
        "every filter",
        0.0,
        non_finite as f64,
    );
    row(
        "colors at +-MAX_COLOR: f32 vs gold, relative to the bound",
        "every filter, R = 32 beside 4",
        1.0,
        worst_ratio,
    );
    // Just past the bound: refused, naming the sample and the value.
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let mut mc = MeshColors::new(topo, &[res(4)]).unwrap();
    let past = f32::from_bits(m.to_bits() + 1);
    let e = mc.set(0, 1, 1, Vec4::new(0.0, past, 0.0, 1.0)).unwrap_err();
    let Error::AtSample {
        face: 0,
        i: 1,
        j: 1,
        error,
    } = &e
    else {
        panic!("{e:?}");
    };
    assert!(
        matches!(**error, Error::ValueOutOfRange { value, .. } if value == f64::from(past)),
        "{e:?}"
    );
}

#[test]
fn footprints_zero_tiny_huge_and_infinite() {
    let r = res(64);
    let lod = |d: f32| filter::lod_from_footprint(r, [d, 0.0], [0.0, d]);
    // One lattice spacing is lod 0 exactly; a zero or underflowing footprint -inf (finest);
    // an overflowing or infinite one +inf (vertex colors); a NaN one NaN, which a query
    // refuses.
    assert_eq!(lod(1.0 / 64.0), 0.0);
    assert_eq!(lod(1.0 / 32.0), 1.0);
    assert_eq!(lod(0.0), f32::NEG_INFINITY);
    assert_eq!(lod(1e-45), f32::NEG_INFINITY);
    assert_eq!(lod(f32::MAX), f32::INFINITY);
    assert_eq!(lod(f32::INFINITY), f32::INFINITY);
    assert!(lod(f32::NAN).is_nan());
    // From 1e-30 to 1e30 the lod is log2(R d) to within the rounding of log2 (a few ulps of
    // the result, which is at most 106 in magnitude here).
    let mut worst = 0.0f64;
    let mut d = 1e-18f32;
    while d < 1e18 {
        let want = (64.0 * f64::from(d)).log2();
        worst = worst.max((f64::from(lod(d)) - want).abs());
        d *= 3.7;
    }
    row(
        "lod of a footprint vs log2(R d)",
        "d = 1e-18 .. 1e18 (squares stay normal)",
        4.0 * 64.0 * U,
        worst,
    );
}

#[test]
fn an_atlas_at_the_device_limit() {
    // 40 faces at R = 16; a device that allows exactly what one page needs gets one page, one
    // texel less gets more pages, and every lattice point is in its page and holds its
    // sample (Rgba32Float keeps it bit for bit).
    let shape = meshcolors::shapes::icosphere(1);
    let topo = Topology::from_triangles(&shape.faces, shape.vertex_count()).unwrap();
    let nf = topo.face_count() as usize;
    let mut rng = Rng(70);
    let colors =
        MeshColors::from_fn(topo, &vec![res(16); nf], &shape.positions, |_| rng.color()).unwrap();
    let chain = MipChain::try_build(&colors).unwrap();
    let unlimited = TextureLayout::build(&chain, LayoutOptions::default()).unwrap();
    assert_eq!(unlimited.page_count(), 1);
    let need = unlimited.page_size()[0].max(unlimited.page_size()[1]);
    let mut checked = 0u64;
    let mut bad = 0u64;
    for (max_dimension, pages_at_least) in [(need, 1), (need - 1, 2)] {
        let options = LayoutOptions {
            max_dimension,
            ..LayoutOptions::default()
        };
        let layout = TextureLayout::build(&chain, options).unwrap();
        assert!(layout.page_count() >= pages_at_least, "{max_dimension}");
        let [pw, ph] = layout.page_size();
        assert!(pw <= max_dimension && ph <= max_dimension);
        for f in 0..nf as u32 {
            for k in 0..=4u8 {
                let r = 1u32 << k;
                for j in 0..=r {
                    for i in 0..=r - j {
                        let (page, [x, y]) = layout.sample_texel(f, k, i, j).unwrap();
                        let [lw, lh] = layout.level_size(k).unwrap();
                        checked += 1;
                        if page >= layout.page_count() || x >= lw || y >= lh {
                            bad += 1;
                            continue;
                        }
                        let texels = layout.level_texels(page, k).unwrap();
                        let t = texels[(y * lw + x) as usize];
                        bad += u64::from(bits(t) != bits(chain.point(f, k, i, j)));
                    }
                }
            }
        }
    }
    assert_eq!(checked, 2 * nf as u64 * (3 + 6 + 15 + 45 + 153));
    // A device too small for one face's block: TooLarge, naming the size and the limit.
    let options = LayoutOptions {
        max_dimension: 8,
        ..LayoutOptions::default()
    };
    match TextureLayout::build(&chain, options) {
        Err(Error::TooLarge { size, limit, .. }) => assert!(size > limit && limit == 8),
        other => panic!("a 17-texel block in an 8-texel device: {other:?}"),
    }
    row(
        "atlas at the device limit: lattice points not in their page or not bit-equal",
        "max dimension = what one page needs, and one less",
        0.0,
        bad as f64,
    );
}
