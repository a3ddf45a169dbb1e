//! The numerical extremes (findings 1, 2 and the query part of 10 of issue 8): huge finite
//! weights are normalised without overflow, colors up to `MAX_COLOR` filter and lay out
//! without overflow in every format and strategy, and query validation names the real reason.

mod common;

use std::sync::atomic::{AtomicU32, Ordering};

use common::Rng;
use meshcolors::glam::{Vec3, Vec4};
use meshcolors::layout::{LayoutOptions, LevelPlacement, Packing, UnormStrategy};
use meshcolors::limits::MAX_COLOR;
use meshcolors::{
    Color, Error, Filter, MeshColors, MipChain, Query, Resolution, TexelFormat, TextureLayout,
    Topology, filter,
};
use proptest::prelude::*;

fn bits(c: Vec4) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// Two faces sharing an edge, vertex colors red, green, blue, white.
fn two_faces(r: u32) -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let c = [Vec4::X, Vec4::Y, Vec4::Z, Vec4::ONE];
    let mc = MeshColors::from_vertex_colors(topo, &[Resolution::new(r).unwrap(); 2], &c).unwrap();
    MipChain::build(&mc)
}

/// Finding 1: `[1e38; 3]` at R = 8 read `v1` (`r * b1` overflowed, then `inf / inf`); it is the
/// centroid, in `f32` and `f64`, for every filter, bit for bit what the same weights scaled
/// down by a power of two give (the scaling is exact, so it moves nothing).
#[test]
fn huge_equal_weights_are_the_centroid() {
    let chain = two_faces(8);
    let down = 2f32.powi(-100);
    for w in [1e38f32, f32::MAX, 3e37, 1e35, 2f32.powi(64), 1.0e20] {
        for filt in Filter::ALL {
            let q = Query::new(0, [w; 3], 0.0);
            let small = Query::new(0, [w * down; 3], 0.0);
            let c = filter::sample(&chain, filt, &q).unwrap();
            let c_small = filter::sample(&chain, filt, &small).unwrap();
            assert_eq!(bits(c), bits(c_small), "{w:e} {filt:?}");
            let g = filter::sample_f64(&chain, filt, &q).unwrap();
            assert_eq!(g, filter::sample_f64(&chain, filt, &small).unwrap());
            // f32 and gold agree to the rounding of a few operations on values below 1.
            assert!(
                (c.as_dvec4() - g).abs().max_element() < 1e-6,
                "{w:e} {filt:?}"
            );
        }
        // Linear colors: the centroid of red, green, blue (was green, v1's color).
        let c = filter::sample(&chain, Filter::Linear, &Query::new(0, [w; 3], 0.0)).unwrap();
        assert!(
            (c - Vec4::new(1.0, 1.0, 1.0, 0.0) / 3.0)
                .abs()
                .max_element()
                < 1e-6
        );
    }
}

/// Finding 1 at R = 4096 (`[1e35; 3]`, where `r b` overflows though the sum does not), and at
/// every resolution: the cell of `b` scaled by any power of two is the cell of `b`, bit for
/// bit, on both sides of the `2^64` rescale.
#[test]
fn the_cell_is_invariant_under_power_of_two_scaling() {
    // It read v1 (x overflowed to inf and was clamped to r); the centroid is in the upward
    // cell (1365, 1365).
    let c = filter::locate(4096, [1e35f32; 3]);
    assert!(matches!(c, filter::Cell::Up(1365, 1365, ..)), "{c:?}");
    assert_eq!(c, filter::locate(4096, [1e35f32 * 2f32.powi(-100); 3]));
    let mut rng = Rng(17);
    for n in 0..20_000u32 {
        let r = 1u32 << (n % 14);
        // Weights of comparable size, so that no scaled one becomes subnormal.
        let b = [rng.unit(), rng.unit(), rng.unit()].map(|v| 1e-3 + v);
        let base = filter::locate(r, b);
        let base64 = filter::locate(r, b.map(f64::from));
        for e in [-100, -60, 1, 30, 63, 64, 65, 90, 120, 126] {
            let k = 2f32.powi(e);
            let bs = b.map(|v| v * k);
            if !bs.iter().all(|v| v.is_finite() && v.is_normal()) {
                continue;
            }
            assert_eq!(filter::locate(r, bs), base, "r={r} b={b:?} 2^{e}");
            assert_eq!(
                filter::locate(r, bs.map(f64::from)),
                base64,
                "r={r} b={b:?} 2^{e}"
            );
        }
    }
}

/// Finding 1 in the layout: the texel coordinate of huge weights is that of the same weights
/// scaled down by a power of two (exactly: their ratios).
#[test]
fn huge_weights_have_the_texel_coordinate_of_their_ratios() {
    let chain = two_faces(8);
    for packing in Packing::ALL {
        let lay = TextureLayout::build(
            &chain,
            LayoutOptions {
                packing,
                ..LayoutOptions::default()
            },
        )
        .unwrap();
        for w in [1e38f32, f32::MAX, 1e35] {
            for l in 0..=3 {
                for b in [[w; 3], [w, w / 4.0, 0.0], [-w, w, w / 2.0]] {
                    let norm = b.map(|v| v * 2f32.powi(-100));
                    assert_eq!(
                        lay.texel_coord(1, b, l).unwrap(),
                        lay.texel_coord(1, norm, l).unwrap(),
                        "{packing:?} {b:?} level {l}"
                    );
                }
            }
        }
    }
}

/// The query part of finding 10: weights whose sum overflows are valid (they were reported as
/// having no positive weight); the reasons left are the real ones.
#[test]
fn validation_names_the_real_reason() {
    let chain = two_faces(4);
    let topo = chain.topology();
    for b in [
        [f32::MAX, f32::MAX, 0.0],
        [f32::MAX; 3],
        [-f32::MAX, f32::MAX, 1.0],
        [1e-45, 0.0, 0.0],
        [0.0, -0.0, 1e-45],
    ] {
        let q = Query::new(0, b, 0.0);
        assert_eq!(q.validate(0, topo), Ok(()), "{b:?}");
        for filt in Filter::ALL {
            assert!(filter::sample(&chain, filt, &q).unwrap().is_finite());
            assert!(filter::sample_f64(&chain, filt, &q).unwrap().is_finite());
        }
    }
    // A lone subnormal weight is that vertex.
    let c = filter::sample(
        &chain,
        Filter::Linear,
        &Query::new(0, [0.0, 1e-45, 0.0], 0.0),
    )
    .unwrap();
    assert_eq!(c, Vec4::Y);
    let lay = TextureLayout::build(&chain, LayoutOptions::default()).unwrap();
    for (b, why) in [
        ([0.0, -0.0, -1.0], "barycentrics have no positive weight"),
        (
            [-f32::MAX, -0.0, 0.0],
            "barycentrics have no positive weight",
        ),
        (
            [f32::MAX, f32::INFINITY, 0.0],
            "barycentrics are not finite",
        ),
        ([f32::NAN, 1.0, 0.0], "barycentrics are not finite"),
    ] {
        let want = Err(Error::InvalidQuery {
            index: 3,
            reason: why,
        });
        assert_eq!(Query::new(0, b, 0.0).validate(3, topo), want, "{b:?}");
        assert_eq!(
            lay.texel_coord(0, b, 2),
            Err(Error::InvalidQuery {
                index: 0,
                reason: why
            }),
            "{b:?}"
        );
    }
}

/// Finding 2: samples at `+-MAX_COLOR` (`c1 - c0` is `2 MAX_COLOR`, a correction `3 MAX_COLOR`):
/// every filter, both precisions, is finite and exact where it must be (lattice points), and
/// every layout's texels and decode are finite.
#[test]
fn colors_at_the_bound_filter_and_lay_out_without_overflow() {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let m = MAX_COLOR;
    let verts = [
        Vec4::new(m, -m, m, -m),
        Vec4::new(-m, m, -m, m),
        Vec4::new(m, m, -m, -m),
        Vec4::new(-m, -m, m, m),
    ];
    // Alternating signs inside the faces too.
    let mut n = 0u32;
    let mc = MeshColors::from_fn(
        topo,
        &[Resolution::new(4).unwrap(); 2],
        &[Vec3::ZERO; 4],
        |s| {
            n += 1;
            match s.point {
                meshcolors::LatticePoint::Vertex(v) => verts[v as usize],
                _ if n.is_multiple_of(2) => Vec4::splat(m),
                _ => Vec4::splat(-m),
            }
        },
    )
    .unwrap();
    let chain = MipChain::build(&mc);
    let mut rng = Rng(3);
    for _ in 0..5000 {
        let q = Query::new(rng.below(2), rng.bary(), rng.unit() * 4.0 - 1.0);
        for filt in Filter::ALL {
            let c = filter::sample(&chain, filt, &q).unwrap();
            assert!(c.is_finite() && c.abs().max_element() <= m, "{q:?} {c}");
            assert!(filter::sample_f64(&chain, filt, &q).unwrap().is_finite());
        }
    }
    for q in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
        let c = filter::sample(&chain, Filter::Linear, &Query::new(0, q, 0.0)).unwrap();
        assert!(verts.contains(&c));
    }
    for (format, unorm) in formats() {
        for packing in Packing::ALL {
            for placement in LevelPlacement::ALL {
                let lay = TextureLayout::build(&chain, options(packing, placement, format, unorm))
                    .unwrap();
                check_layout(&lay);
            }
        }
    }
}

fn formats() -> Vec<(TexelFormat, UnormStrategy)> {
    let mut v = vec![
        (TexelFormat::Rgba16Float, UnormStrategy::Clamp),
        (TexelFormat::Rgba32Float, UnormStrategy::Clamp),
    ];
    for s in UnormStrategy::ALL {
        v.push((TexelFormat::Rgba8Unorm, s));
    }
    v
}

fn options(
    packing: Packing,
    placement: LevelPlacement,
    format: TexelFormat,
    unorm: UnormStrategy,
) -> LayoutOptions {
    LayoutOptions {
        packing,
        placement,
        format,
        unorm,
        max_dimension: 16384,
    }
}

/// The largest `|texel| / MAX_COLOR` over every `Rgba32Float` layout checked (f32 bits), and
/// the largest `|f32 result| / max |color|` of the property test.
static WORST_TEXEL: AtomicU32 = AtomicU32::new(0);
static WORST_RESULT: AtomicU32 = AtomicU32::new(0);

fn record(slot: &AtomicU32, v: f32) {
    slot.fetch_max(v.to_bits(), Ordering::Relaxed);
}

/// Every texel finite, the decode map finite, every decoded texel finite.
fn check_layout(lay: &TextureLayout) {
    let d = lay.decode();
    assert!(
        d.scale.iter().chain(&d.bias).all(|v| v.is_finite()),
        "{d:?}"
    );
    for page in 0..lay.page_count() {
        for l in 0..=lay.max_level() {
            for t in lay.level_texels(page, l).unwrap() {
                assert!(t.is_finite(), "{:?}: texel {t}", lay.options());
                assert!(d.apply(*t).is_finite(), "{:?}: decoded {t}", lay.options());
                if lay.format() == TexelFormat::Rgba32Float {
                    record(&WORST_TEXEL, t.abs().max_element() / MAX_COLOR);
                }
            }
        }
    }
    let st = lay.stats();
    assert!(st.max_correction_clamp.is_finite() && st.max_sample_clamp.is_finite());
}

fn color_channel() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(MAX_COLOR),
        Just(-MAX_COLOR),
        Just(0.0),
        (-1.0f32..=1.0).prop_map(|t| t * MAX_COLOR),
        (-1.0f32..=1.0).prop_map(|t| t * 65504.0 * 4.0),
        -2.0f32..2.0,
    ]
}

/// Any finite weight: huge, tiny, subnormal, zero, negative.
fn weight() -> impl Strategy<Value = f32> {
    prop_oneof![
        prop::num::f32::POSITIVE
            | prop::num::f32::NEGATIVE
            | prop::num::f32::NORMAL
            | prop::num::f32::SUBNORMAL
            | prop::num::f32::ZERO,
        Just(f32::MAX),
        0.0f32..1.0,
    ]
}

fn lod() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(f32::MAX),
        Just(-f32::MAX),
        -2.0f32..6.0,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(192))]

    /// Finding 2 as a property: colors anywhere within `+-MAX_COLOR`, any finite weights, any
    /// lod including `+-inf`: the `f32` and `f64` filters give finite colors (no larger than
    /// the largest color, up to rounding), and every layout format and strategy finite texels.
    #[test]
    fn finite_input_never_gives_nan_or_inf(
        k in prop::collection::vec(0u8..=3, 2),
        colors in prop::collection::vec(prop::array::uniform4(color_channel()), 1..40),
        queries in prop::collection::vec((0u32..2, prop::array::uniform3(weight()), lod()), 1..40),
    ) {
        let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
        let res: Vec<Resolution> = k.iter().map(|&k| Resolution::from_log2(k).unwrap()).collect();
        let mut n = 0usize;
        let mc = MeshColors::from_fn(topo, &res, &[Vec3::ZERO; 4], |_| {
            n += 1;
            Color::from_array(colors[n % colors.len()])
        })
        .unwrap();
        let chain = MipChain::build(&mc);
        let cmax = colors
            .iter()
            .flat_map(|c| c.iter().map(|v| v.abs()))
            .fold(0.0f32, f32::max);
        for &(face, b, lod) in &queries {
            let q = Query::new(face, b, lod);
            if !b.iter().any(|&v| v > 0.0) {
                prop_assert!(filter::sample(&chain, Filter::Linear, &q).is_err());
                continue;
            }
            for filt in Filter::ALL {
                let c = filter::sample(&chain, filt, &q).unwrap();
                prop_assert!(c.is_finite(), "{q:?} {filt:?}: {c}");
                // A convex combination, up to its roundings: a linear tap rounds 5 times on
                // values below 2 max|c| (at most 8 u max|c|, u = eps / 2), trilinear blends two
                // such taps with 3 more roundings: below 10 eps max|c|; 16 eps is the bound.
                prop_assert!(c.abs().max_element() <= cmax * (1.0 + 16.0 * f32::EPSILON), "{q:?}: {c}");
                if cmax > 0.0 {
                    record(&WORST_RESULT, c.abs().max_element() / cmax);
                }
                prop_assert!(filter::sample_f64(&chain, filt, &q).unwrap().is_finite());
            }
        }
        for (format, unorm) in formats() {
            for packing in Packing::ALL {
                let lay = TextureLayout::build(
                    &chain,
                    options(packing, LevelPlacement::Tight, format, unorm),
                )
                .unwrap();
                check_layout(&lay);
                for &(face, b, _) in &queries {
                    if let Ok(t) = lay.texel_coord(face, b, 3) {
                        prop_assert!(t.uv[0].is_finite() && t.uv[1].is_finite());
                    }
                }
            }
        }
    }
}

/// Reports what the checks above saw (the test binary runs it with the others; its numbers
/// are only meaningful after them, so it asserts the bounds, not the values).
#[test]
fn zz_report_worst_cases() {
    // Run the property test here as well, so the numbers exist whatever the test order.
    finite_input_never_gives_nan_or_inf();
    colors_at_the_bound_filter_and_lay_out_without_overflow();
    let t = f32::from_bits(WORST_TEXEL.load(Ordering::Relaxed));
    let r = f32::from_bits(WORST_RESULT.load(Ordering::Relaxed));
    eprintln!("largest Rgba32Float texel: {t} MAX_COLOR; largest |f32 result| / max |color|: {r}");
    // Corrections c1 + c2 - c0 reach 3 MAX_COLOR at most; results never leave the hull.
    assert!((1.0..=3.0).contains(&t), "{t}");
    assert!(r <= 1.0 + 16.0 * f32::EPSILON, "{r}");
}
