//! The CPU backends at the numerical extremes and the size limits (issue 8): `CpuSampler` stays
//! bit-identical to `meshcolors::filter` on huge, tiny and tied weights and on colors at
//! `MAX_COLOR`; the texture-unit model normalises huge weights like the layout, stays finite
//! at the color bound in every configuration, and checks its memory against the limits.

mod common;

use common::Rng;

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::layout::{LayoutOptions, LevelPlacement, Packing, UnormStrategy};
use meshcolors::limits::MAX_COLOR;
use meshcolors::{
    Color, Error, Filter, FilterPrecision, Limits, MeshColors, MipChain, Query, Resolution,
    Sampler, TexelFormat, TextureLayout, Topology, filter,
};
use meshcolors_cpu::{
    CpuSampler, Levels, Mode, TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule,
};

fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// Two faces sharing an edge at resolutions `r0`, `r1`, colors from `color`.
fn two_faces(
    r0: u32,
    r1: u32,
    limits: Limits,
    mut color: impl FnMut(u32) -> Color,
) -> Result<MipChain, Error> {
    let topo = Topology::with_limits(&[[0, 1, 2], [2, 1, 3]], 4, limits)?;
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
    let res = [Resolution::new(r0)?, Resolution::new(r1)?];
    let mut n = 0;
    let mc = MeshColors::from_fn(topo, &res, &p, |_| {
        n += 1;
        color(n)
    })?;
    MipChain::try_build(&mc)
}

/// Colors at `+-MAX_COLOR`, alternating, with some ordinary ones in between.
fn extreme_color(n: u32) -> Color {
    let m = MAX_COLOR;
    match n % 5 {
        0 => Vec4::new(m, -m, m, -m),
        1 => Vec4::new(-m, m, -m, m),
        2 => Vec4::splat(m),
        3 => Vec4::new(0.25, 0.5, -3.0, 1.0),
        _ => Vec4::splat(-m),
    }
}

/// Queries where the arithmetic is at its limits: weights near `f32::MAX`, past `2^64`,
/// subnormal, negative; dyadic exact ties and equal input weights; lattice points; every lod
/// including `+-inf`.
fn extreme_queries(faces: u32, rng: &mut Rng) -> Vec<Query> {
    let mut qs = Vec::new();
    let lods = [
        f32::NEG_INFINITY,
        f32::INFINITY,
        -f32::MAX,
        f32::MAX,
        0.0,
        0.5,
        1.25,
        2.75,
    ];
    let huge = [f32::MAX, 1e38, 3e37, 1e35, 2f32.powi(64), 1e20];
    for n in 0..4000u32 {
        let face = rng.below(faces);
        let lod = lods[(n % lods.len() as u32) as usize];
        let (u, v) = (rng.unit(), rng.unit());
        let b = match n % 8 {
            0 => [huge[rng.below(6) as usize]; 3],
            1 => {
                let h = huge[rng.below(6) as usize];
                [h * u, h * v, h * (1.0 - u)]
            }
            2 => [1e-45 * (1 + rng.below(3)) as f32, 1e-45, 0.0],
            3 => [-f32::MAX, u, v],
            4 => {
                // Dyadic: an exact tie or lattice point somewhere, at multiples of 1/16.
                let (x, y) = (rng.below(129) as f32 / 16.0, rng.below(129) as f32 / 16.0);
                let (x, y) = if x + y > 8.0 {
                    (8.0 - x, 8.0 - y)
                } else {
                    (x, y)
                };
                [1.0 - (x + y) / 8.0, x / 8.0, y / 8.0]
            }
            5 => [0.3, 0.3, 0.4],
            6 => [u, u, v],
            _ => [u, v, 1.0 - u],
        };
        qs.push(Query::new(face, b, lod));
    }
    qs
}

/// `CpuSampler` in both modes against `filter::sample` / `filter::sample_f64` on the extreme
/// queries over colors at `MAX_COLOR`: the same bits, and finite.
#[test]
fn cpu_sampler_is_bit_identical_at_the_extremes() {
    for (r0, r1) in [(8, 16), (1, 4), (2, 2)] {
        let chain = two_faces(r0, r1, Limits::DEFAULT, extreme_color).unwrap();
        let qs = extreme_queries(2, &mut Rng(u64::from(r0 * 31 + r1)));
        let mut exact = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
        let gold = CpuSampler::new(&chain, Levels::All, Mode::Gold).unwrap();
        for filt in Filter::ALL {
            let mut out = vec![Color::splat(f32::NAN); qs.len()];
            exact.sample(filt, &qs, &mut out).unwrap();
            let mut g = vec![meshcolors::glam::DVec4::NAN; qs.len()];
            gold.sample_f64(filt, &qs, &mut g).unwrap();
            for (n, q) in qs.iter().enumerate() {
                let want = filter::sample(&chain, filt, q).unwrap();
                assert_eq!(bits(out[n]), bits(want), "{filt:?} {q:?}");
                assert!(out[n].is_finite() && out[n].abs().max_element() <= MAX_COLOR);
                assert_eq!(g[n], filter::sample_f64(&chain, filt, q).unwrap(), "{q:?}");
                assert!(g[n].is_finite());
            }
        }
    }
}

fn configs() -> Vec<TextureUnitConfig> {
    let mut v = Vec::new();
    for format in TexelFormat::ALL {
        for unorm in UnormStrategy::ALL {
            if format != TexelFormat::Rgba8Unorm && unorm != UnormStrategy::Clamp {
                continue;
            }
            for packing in Packing::ALL {
                for placement in LevelPlacement::ALL {
                    for weights in [
                        WeightRule::Lavapipe,
                        WeightRule::FixedPoint,
                        WeightRule::SwiftShader,
                    ] {
                        for trilinear in TrilinearMode::ALL {
                            v.push(TextureUnitConfig {
                                layout: LayoutOptions {
                                    packing,
                                    placement,
                                    format,
                                    unorm,
                                    max_dimension: 4096,
                                },
                                trilinear,
                                precision: FilterPrecision::default(),
                                weights,
                            });
                        }
                    }
                }
            }
        }
    }
    v
}

/// Finding 2 in the texture-unit model: colors at `+-MAX_COLOR` (corrections `3 MAX_COLOR`,
/// clamped by `Rgba16Float` and `Rgba8Unorm`, encoded by scale-bias) and the extreme queries:
/// every configuration gives finite colors. Finding 1: huge weights give the bits of the same
/// weights scaled down by `2^-100` (exact), in every configuration.
#[test]
fn texture_unit_model_is_finite_and_normalises_huge_weights() {
    let chain = two_faces(8, 4, Limits::DEFAULT, extreme_color).unwrap();
    let mut rng = Rng(99);
    let qs = extreme_queries(2, &mut rng);
    let scaled: Vec<Query> = qs
        .iter()
        .filter(|q| q.bary.iter().any(|b| b.abs() >= 2f32.powi(64)))
        .map(|q| Query::new(q.face, q.bary.map(|b| b * 2f32.powi(-100)), q.lod))
        .collect();
    let huge: Vec<Query> = qs
        .iter()
        .copied()
        .filter(|q| q.bary.iter().any(|b| b.abs() >= 2f32.powi(64)))
        .collect();
    assert!(huge.len() > 500);
    for cfg in configs() {
        let mut s = TextureUnitSampler::new(&chain, cfg).unwrap();
        for filt in Filter::ALL {
            let mut out = vec![Color::ZERO; qs.len()];
            s.sample(filt, &qs, &mut out).unwrap();
            for (q, o) in qs.iter().zip(&out) {
                assert!(o.is_finite(), "{} {filt:?} {q:?}: {o}", cfg.name());
            }
            let (mut a, mut b) = (vec![Color::ZERO; huge.len()], vec![Color::ZERO; huge.len()]);
            s.sample(filt, &huge, &mut a).unwrap();
            s.sample(filt, &scaled, &mut b).unwrap();
            for n in 0..huge.len() {
                assert_eq!(
                    bits(a[n]),
                    bits(b[n]),
                    "{} {filt:?} {:?}",
                    cfg.name(),
                    huge[n]
                );
            }
        }
    }
}

/// The reported case in the model: `[1e38; 3]` at R = 8 read `v1`; it is the centroid.
#[test]
fn texture_unit_model_reads_the_centroid_of_huge_weights() {
    let colors = [Vec4::X, Vec4::Y, Vec4::Z, Vec4::ONE];
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let mc =
        MeshColors::from_vertex_colors(topo, &[Resolution::new(8).unwrap(); 2], &colors).unwrap();
    let chain = MipChain::build(&mc);
    let mut s = TextureUnitSampler::new(&chain, TextureUnitConfig::default()).unwrap();
    let mut out = [Color::ZERO];
    s.sample(Filter::Linear, &[Query::new(0, [1e38; 3], 0.0)], &mut out)
        .unwrap();
    // Rgba32Float with f32 weights: the corrections make the bilinear lookup the plane of the
    // linear colors, up to a few f32 roundings. (It was v1's color, green.)
    assert!(
        (out[0] - Vec4::new(1.0, 1.0, 1.0, 0.0) / 3.0)
            .abs()
            .max_element()
            < 1e-6,
        "{}",
        out[0]
    );
}

/// Finding 4, layout and model: sizes are checked against the topology's limits before
/// anything is allocated, with an error naming what, the bytes and the limit.
#[test]
fn the_cpu_lattice_is_checked_against_the_limits() {
    // With mips, face f's block holds every level 0..=k_f, each (r+1)(r+2)/2 points of 16
    // bytes: one byte under that is refused before allocating, exactly that is accepted.
    let points = |k: u32| -> u64 {
        (0..=k)
            .map(|m| ((1u64 << m) + 1) * ((1u64 << m) + 2) / 2)
            .sum()
    };
    let bytes = 16 * (points(9) + points(8));
    for (max_bytes, ok) in [(bytes - 1, false), (bytes, true)] {
        let chain = two_faces(512, 256, Limits { max_bytes }, |_| Vec4::splat(0.5)).unwrap();
        let got = CpuSampler::new(&chain, Levels::All, Mode::Exact);
        if ok {
            assert!(got.is_ok(), "{:?}", got.err());
        } else {
            assert_eq!(
                got.unwrap_err(),
                Error::TooLarge {
                    what: "CPU expanded lattice (bytes)",
                    size: bytes,
                    limit: bytes - 1
                }
            );
        }
    }
}

#[test]
fn layout_and_model_memory_is_checked_against_the_limits() {
    let unorm = TextureUnitConfig {
        layout: LayoutOptions {
            packing: Packing::Block,
            placement: LevelPlacement::Halving,
            format: TexelFormat::Rgba8Unorm,
            unorm: UnormStrategy::Clamp,
            max_dimension: 4096,
        },
        ..TextureUnitConfig::default()
    };
    // Sizes under no limit: the layout's texels (16 bytes each), the model's images (20 each
    // for Rgba8Unorm: decoded texel and bytes, the same texels in a halving chain).
    let free = two_faces(512, 256, Limits::ADDRESS_SPACE, |_| Vec4::splat(0.5)).unwrap();
    let lay = TextureLayout::build(&free, unorm.layout).unwrap();
    let texels: u64 = (0..=lay.max_level())
        .map(|l| {
            let [w, h] = lay.level_size(l).unwrap();
            u64::from(w) * u64::from(h)
        })
        .sum::<u64>()
        * u64::from(lay.page_count());
    // The layout needs 16 bytes a texel: one byte less is refused, before allocating.
    let tight = Limits {
        max_bytes: texels * 16 - 1,
    };
    let chain = two_faces(512, 256, tight, |_| Vec4::splat(0.5)).unwrap();
    assert_eq!(
        TextureLayout::build(&chain, unorm.layout),
        Err(Error::TooLarge {
            what: "texture layout texels (bytes)",
            size: texels * 16,
            limit: texels * 16 - 1
        })
    );
    assert_eq!(
        TextureUnitSampler::new(&chain, unorm).unwrap_err(),
        Error::TooLarge {
            what: "texture layout texels (bytes)",
            size: texels * 16,
            limit: texels * 16 - 1
        }
    );
    // Enough for the layout, not for the model's images.
    let mid = Limits {
        max_bytes: texels * 16,
    };
    let chain = two_faces(512, 256, mid, |_| Vec4::splat(0.5)).unwrap();
    assert!(TextureLayout::build(&chain, unorm.layout).is_ok());
    assert_eq!(
        TextureUnitSampler::new(&chain, unorm).unwrap_err(),
        Error::TooLarge {
            what: "texture-unit model images (bytes)",
            size: texels * 20,
            limit: texels * 16
        }
    );
    // The tight atlas of a page is checked when it is asked for.
    let tight_lay = TextureLayout::build(
        &chain,
        LayoutOptions {
            placement: LevelPlacement::Tight,
            ..unorm.layout
        },
    );
    if let Ok(l) = tight_lay {
        let [w, h] = l.page_size();
        let atlas = u64::from(w) * u64::from(h) * 16;
        match l.atlas_texels(0) {
            Ok(Some(t)) => assert!(atlas <= texels * 16 && t.len() as u64 * 16 == atlas),
            Err(e) => assert_eq!(
                e,
                Error::TooLarge {
                    what: "texture atlas page (bytes)",
                    size: atlas,
                    limit: texels * 16
                }
            ),
            Ok(None) => panic!("page 0 of a tight layout"),
        }
    }
}

mod property {
    use super::*;
    use proptest::prelude::*;

    fn channel() -> impl Strategy<Value = f32> {
        prop_oneof![
            Just(MAX_COLOR),
            Just(-MAX_COLOR),
            (-1.0f32..=1.0).prop_map(|t| t * MAX_COLOR),
            (-1.0f32..=1.0).prop_map(|t| t * 4.0 * 65504.0),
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
            -2.0f32..6.0,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Finding 2 for the texture-unit model, as a property: colors anywhere within
        /// `+-MAX_COLOR`, any finite weights, any lod: every configuration (format, UNORM
        /// strategy, packing, placement, weight rule, trilinear mode) gives finite colors, and
        /// `CpuSampler` gives the bits of `filter::sample`.
        #[test]
        fn finite_input_never_gives_nan_or_inf_in_the_model(
            k in prop::collection::vec(0u32..=3, 2),
            colors in prop::collection::vec(prop::array::uniform4(channel()), 1..24),
            queries in prop::collection::vec((0u32..2, prop::array::uniform3(weight()), lod()), 1..24),
        ) {
            let chain = two_faces(1 << k[0], 1 << k[1], Limits::DEFAULT, |n| {
                Color::from_array(colors[n as usize % colors.len()])
            })
            .unwrap();
            let qs: Vec<Query> = queries
                .iter()
                .filter(|(_, b, _)| b.iter().any(|&v| v > 0.0))
                .map(|&(f, b, l)| Query::new(f, b, l))
                .collect();
            let mut exact = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
            for cfg in configs() {
                let mut s = TextureUnitSampler::new(&chain, cfg).unwrap();
                for filt in Filter::ALL {
                    let mut out = vec![Color::ZERO; qs.len()];
                    s.sample(filt, &qs, &mut out).unwrap();
                    for (q, o) in qs.iter().zip(&out) {
                        prop_assert!(o.is_finite(), "{} {filt:?} {q:?}: {o}", cfg.name());
                    }
                }
            }
            for filt in Filter::ALL {
                let mut out = vec![Color::ZERO; qs.len()];
                exact.sample(filt, &qs, &mut out).unwrap();
                for (q, o) in qs.iter().zip(&out) {
                    let want = filter::sample(&chain, filt, q).unwrap();
                    prop_assert_eq!(bits(*o), bits(want));
                    prop_assert!(o.is_finite());
                }
            }
        }
    }
}
