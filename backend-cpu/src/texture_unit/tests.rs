//! The texture-unit model against the layout and the exact filter. Tolerances are the error
//! bounds the model predicts (named where they are used), checked to be reached, not loose.

use std::collections::HashMap;

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::shapes::{Shape, icosphere};
use meshcolors::{
    Color, Error, Filter, FilterPrecision, LayoutOptions, LevelPlacement, MeshColors, MipChain,
    Packing, Query, Resolution, Sampler, TexelFormat, Topology, UnormStrategy, filter,
};

use super::{TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule};

/// Colors in [0, 1] with detail at every scale.
fn noisy(p: Vec3) -> Color {
    let h = |k: Vec3| {
        let s = (p.dot(k) * 12.9898).sin() * 43758.547;
        s - s.floor()
    };
    Vec4::new(
        h(Vec3::new(1.0, 7.1, 3.3)),
        h(Vec3::new(5.2, 1.3, 9.7)),
        0.5 + 0.5 * (4.0 * p.x).sin(),
        1.0,
    )
}

fn chain(n: u32, res: impl Fn(u32) -> u32) -> MipChain {
    let Shape {
        positions: p,
        faces: f,
    } = icosphere(n);
    let topo = Topology::from_triangles(&f, p.len() as u32).unwrap();
    let rs: Vec<Resolution> = (0..f.len() as u32)
        .map(|i| Resolution::new(res(i)).unwrap())
        .collect();
    MipChain::build(&MeshColors::from_fn(topo, &rs, &p, |s| noisy(s.position.as_vec3())).unwrap())
}

/// A small deterministic generator (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn config(format: TexelFormat, unorm: UnormStrategy) -> TextureUnitConfig {
    TextureUnitConfig {
        layout: LayoutOptions {
            format,
            unorm,
            ..LayoutOptions::default()
        },
        ..TextureUnitConfig::default()
    }
}

fn all_configs() -> Vec<TextureUnitConfig> {
    let mut v = Vec::new();
    for format in TexelFormat::ALL {
        for unorm in UnormStrategy::ALL {
            if format != TexelFormat::Rgba8Unorm && unorm != UnormStrategy::Clamp {
                continue;
            }
            for packing in Packing::ALL {
                for placement in LevelPlacement::ALL {
                    let mut c = config(format, unorm);
                    c.layout.packing = packing;
                    c.layout.placement = placement;
                    v.push(c);
                }
            }
        }
    }
    v
}

fn one(s: &mut TextureUnitSampler, filter: Filter, q: Query) -> Color {
    let mut out = [Color::ZERO];
    s.sample(filter, &[q], &mut out).unwrap();
    out[0]
}

/// Linear filtering exactly on a lattice point reads that texel alone: the stored color,
/// within half a quantum of the format (times the scale of a scale-bias encoding).
#[test]
fn lattice_points_read_back_at_every_level() {
    let ch = chain(0, |f| [16, 8, 4, 2, 1][f as usize % 5]);
    for cfg in all_configs() {
        let mut s = TextureUnitSampler::new(&ch, cfg).unwrap();
        let scale = Color::from_array(s.layout().decode().scale);
        let adj = s.layout().stats().max_adjustment;
        for f in 0..20 {
            let kf = ch.face_level(f);
            for l in 0..=kf {
                let r = 1u32 << l;
                for j in 0..=r {
                    for i in 0..=r - j {
                        let b = [(r - i - j) as f32, i as f32, j as f32].map(|x| x / r as f32);
                        let q = Query::new(f, b, f32::from(kf - l));
                        let want = ch.point(f, l, i, j);
                        let tol = cfg.layout.format.quantum(want) * scale * 0.5 + 1e-6;
                        let moved = cfg.layout.format == TexelFormat::Rgba8Unorm
                            && cfg.layout.unorm == UnormStrategy::Adjust
                            && i + j + 1 == r
                            && i > 0
                            && j > 0;
                        let tol = if moved { tol + adj } else { tol };
                        for filt in [Filter::Linear, Filter::Nearest] {
                            let got = one(&mut s, filt, q);
                            assert!(
                                (got - want).abs().cmple(tol).all(),
                                "{} {filt:?} face {f} level {l} ({i},{j}): {got} vs {want}",
                                cfg.name()
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Random points on every edge of the mesh, read from both faces at every level.
fn seam_error(s: &mut TextureUnitSampler, ch: &MipChain, filter: Filter, n: usize) -> f32 {
    let topo = ch.topology();
    let mut rng = Rng(7);
    let mut worst = 0.0f32;
    for e in 0..topo.edge_count() {
        let faces = topo.edge_faces(e);
        let [lo, hi] = topo.edge(e);
        for _ in 0..n {
            let t = rng.unit();
            let lod = rng.unit() * 5.0 - 0.5;
            let mut vals = Vec::new();
            for &(f, _) in faces {
                let v = topo.face(f);
                let b: [f32; 3] = std::array::from_fn(|c| {
                    if v[c] == lo {
                        1.0 - t
                    } else if v[c] == hi {
                        t
                    } else {
                        0.0
                    }
                });
                vals.push(one(s, filter, Query::new(f, b, lod)));
            }
            for v in &vals[1..] {
                worst = worst.max((*v - vals[0]).abs().max_element());
            }
        }
    }
    worst
}

/// Both faces of every edge filter to the same color, at every level and lod. The bounds:
/// - `Rgba32Float`: `f32` rounding of the coordinate and of the lerps, well under `1e-5`.
/// - `Rgba16Float`: the correction `c3` (in `[-1, 2]`) is rounded to `f16`, off by at most
///   half an ulp (`2^-11` for values in `[1, 2)`), which moves the diagonal by `u v` times
///   that, `u v <= 1/4`: `2^-13`, plus `f32` rounding. (Measured: `2^-13` is reached.)
/// - `Rgba8Unorm` with scale-bias: each side is rounded to 8 bits once (half a quantum each),
///   and the 8-bit weights move the point by `2^-9` texel per axis; decoded by the scale (at
///   most 3 for colors in [0, 1]): `(1 + 2 * 2^-9 * 2) * scale / 255` per lookup side.
/// - `Rgba8Unorm` clamped: a clamped correction opens a real seam, up to a quarter of the
///   clamped amount (at most 1/4); adjust leaves seams only at the diagonals' end cells.
#[test]
fn shared_edges_give_the_same_color_from_both_sides() {
    let ch = chain(1, |_| 8);
    let mut seams = HashMap::new();
    for cfg in all_configs() {
        let mut s = TextureUnitSampler::new(&ch, cfg).unwrap();
        let scale = Color::from_array(s.layout().decode().scale).max_element();
        for filt in [Filter::Linear, Filter::Trilinear] {
            let e = seam_error(&mut s, &ch, filt, 8);
            let bound = match (cfg.layout.format, cfg.layout.unorm) {
                (TexelFormat::Rgba32Float, _) => 1e-5,
                (TexelFormat::Rgba16Float, _) => 2f32.powi(-13) + 1e-5,
                (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => {
                    (1.0 + 4.0 / 512.0) * scale / 255.0 * 1.001
                }
                (TexelFormat::Rgba8Unorm, _) => 0.25 + 1.0 / 255.0,
            };
            assert!(e <= bound, "{} {filt:?}: seam {e} over {bound}", cfg.name());
            seams.insert(
                (
                    cfg.layout.unorm,
                    cfg.layout.format,
                    cfg.layout.packing,
                    filt,
                ),
                e,
            );
        }
    }
    let lin = |u, f| seams[&(u, f, Packing::Paired, Filter::Linear)];
    // The ranking the strategies promise: clamping opens visible seams (tens of quanta),
    // adjusting fewer, scale-bias none beyond rounding.
    let u8n = TexelFormat::Rgba8Unorm;
    assert!(lin(UnormStrategy::Clamp, u8n) > 10.0 / 255.0);
    assert!(lin(UnormStrategy::Adjust, u8n) <= lin(UnormStrategy::Clamp, u8n));
    assert!(lin(UnormStrategy::ScaleBias, u8n) < 4.0 / 255.0);
    assert!(lin(UnormStrategy::Clamp, TexelFormat::Rgba32Float) < 1e-5);
}

/// In a cell cut by the diagonal, bilinear filtering with the correction texel is the exact
/// linear interpolant; in the other cells it is bilinear, not the two-triangle rule, and
/// differs from it. The only error in diagonal cells is `f32` rounding: the texel coordinate
/// `base + x` is rounded to the ulp of its magnitude (half an ulp of position, times the
/// cell's largest color step), plus a few ulps of the lerps.
#[test]
fn diagonal_cells_reproduce_the_linear_interpolant() {
    let ch = chain(0, |_| 16);
    // Quads have no corrections (their shared diagonal is read bilinearly by design).
    for packing in [Packing::Block, Packing::Paired] {
        let mut cfg = config(TexelFormat::Rgba32Float, UnormStrategy::Clamp);
        cfg.layout.packing = packing;
        let mut s = TextureUnitSampler::new(&ch, cfg).unwrap();
        let mut rng = Rng(3);
        let (mut diag, mut inner) = (0.0f64, 0.0f64);
        for _ in 0..20000 {
            let f = (rng.next() % 20) as u32;
            let l = (rng.next() % 5) as u8;
            let r = 1u32 << l;
            let i = (rng.next() % u64::from(r)) as u32;
            let on_diag = rng.next().is_multiple_of(2) || r == 1;
            let j = if on_diag {
                r - 1 - i
            } else if r - 1 - i >= 2 {
                (rng.next() % u64::from(r - 1 - i - 1)) as u32
            } else {
                continue;
            };
            // A point of the upward sub-triangle of cell (i, j).
            let (mut fx, mut fy) = (rng.unit(), rng.unit());
            if fx + fy > 1.0 {
                (fx, fy) = (1.0 - fx, 1.0 - fy);
            }
            let b1 = (i as f32 + fx) / r as f32;
            let b2 = (j as f32 + fy) / r as f32;
            let q = Query::new(f, [1.0 - b1 - b2, b1, b2], f32::from(4 - l));
            let got = one(&mut s, Filter::Linear, q).as_dvec4();
            let want = filter::sample_f64(&ch, Filter::Linear, &q).unwrap();
            let d = (got - want).abs().max_element();
            if on_diag {
                let uv = s.layout().texel_coord(f, q.bary, l).unwrap().uv;
                let c0 = ch.point(f, l, i, j);
                let step = (ch.point(f, l, i + 1, j) - c0)
                    .abs()
                    .max((ch.point(f, l, i, j + 1) - c0).abs())
                    .max_element();
                let pos = f64::from(uv[0].max(uv[1])) * 2f64.powi(-24);
                let tol = 2.0 * pos * f64::from(step) + 4.0 * 2f64.powi(-24);
                assert!(
                    d <= tol,
                    "{packing:?}: diagonal cell off by {d}, over {tol}"
                );
                diag = diag.max(d);
            } else {
                inner = inner.max(d);
            }
        }
        assert!(diag < 1e-4, "{packing:?}: diagonal cells off by {diag}");
        assert!(
            inner > 1e-3,
            "{packing:?}: inner cells should be bilinear ({inner})"
        );
    }
}

/// The proposed single lookup equals the two lookups up to the rounding of the mip blend
/// (`2^-(mipmap_bits+1)` of the two levels' difference) and, on UNORM, one 8-bit rounding
/// instead of two (one quantum, scaled).
#[test]
fn single_lookup_matches_two_lookups() {
    let ch = chain(1, |f| if f % 4 == 0 { 4 } else { 16 });
    for format in TexelFormat::ALL {
        for bits in [8u8, 4] {
            let mut a = config(format, UnormStrategy::ScaleBias);
            a.precision = FilterPrecision {
                sub_texel_bits: 8,
                mipmap_bits: bits,
            };
            let mut b = a;
            b.trilinear = TrilinearMode::SingleLookup;
            let mut sa = TextureUnitSampler::new(&ch, a).unwrap();
            let mut sb = TextureUnitSampler::new(&ch, b).unwrap();
            let scale = Color::from_array(sa.layout().decode().scale).max_element();
            let mut rng = Rng(11);
            let mut worst_excess = f32::MIN;
            let mut worst = 0.0f32;
            for _ in 0..5000 {
                let f = (rng.next() % 80) as u32;
                let (b1, b2) = (rng.unit(), rng.unit());
                let bary = [1.0 - b1.max(b2), b1.min(b2), b2.max(b1) - b1.min(b2)];
                let lod = rng.unit() * 4.5;
                let q = Query::new(f, bary, lod);
                let (ca, cb) = (
                    one(&mut sa, Filter::Trilinear, q),
                    one(&mut sb, Filter::Trilinear, q),
                );
                // Bound from the two levels read separately.
                let kf = ch.face_level(f);
                let lv = filter::select_levels(Filter::Trilinear, kf, lod);
                let fine = one(
                    &mut sa,
                    Filter::Linear,
                    Query::new(f, bary, f32::from(kf - lv.fine)),
                );
                let coarse = if lv.fine > 0 {
                    one(
                        &mut sa,
                        Filter::Linear,
                        Query::new(f, bary, f32::from(kf - lv.fine + 1)),
                    )
                } else {
                    fine
                };
                let q8 = if format == TexelFormat::Rgba8Unorm {
                    scale / 255.0
                } else {
                    1e-3 * 2f32.powi(-10)
                };
                let bound = (fine - coarse).abs() * 2f32.powi(-i32::from(bits) - 1)
                    + Vec4::splat(q8 + 1e-6);
                let d = (ca - cb).abs();
                assert!(
                    d.cmple(bound).all(),
                    "{format:?} {bits}: {ca} vs {cb}, bound {bound}"
                );
                worst_excess = worst_excess.max((d - bound).max_element());
                worst = worst.max(d.max_element());
            }
            // The modes are not identical: mip-blend rounding shows.
            assert!(worst > 0.0, "{format:?} {bits}");
            assert!(worst_excess <= 0.0);
        }
    }
}

/// Fixed-point weights: between two texels, `sub_texel_bits` give `2^bits + 1` positions, so
/// an 8-bit ramp from 0 to 1 across one texel takes at most that many distinct values.
#[test]
fn sub_texel_bits_limit_the_distinct_outputs() {
    let (f, p) = (vec![[0u32, 1, 2]], vec![Vec3::ZERO; 3]);
    let topo = Topology::from_triangles(&f, 3).unwrap();
    let mc = MeshColors::from_vertex_colors(
        topo,
        &[Resolution::ONE],
        &[Vec4::ZERO, Vec4::ONE, Vec4::ZERO],
    )
    .unwrap();
    let _ = p;
    let ch = MipChain::build(&mc);
    for (format, bits, weights, expect) in [
        (TexelFormat::Rgba8Unorm, 8u8, WeightRule::Lavapipe, 256usize),
        (TexelFormat::Rgba8Unorm, 4, WeightRule::Lavapipe, 17),
        (TexelFormat::Rgba32Float, 4, WeightRule::FixedPoint, 17),
        (TexelFormat::Rgba32Float, 4, WeightRule::Lavapipe, 4096),
    ] {
        let mut c = config(format, UnormStrategy::Clamp);
        c.precision.sub_texel_bits = bits;
        c.weights = weights;
        let mut s = TextureUnitSampler::new(&ch, c).unwrap();
        let mut seen = std::collections::HashSet::new();
        for n in 0..4096 {
            let t = n as f32 / 4096.0;
            seen.insert(
                one(
                    &mut s,
                    Filter::Linear,
                    Query::new(0, [1.0 - t, t, 0.0], 0.0),
                )
                .y
                .to_bits(),
            );
        }
        // 8 bits: 257 positions but only 256 8-bit outputs are reachable below 1.
        assert_eq!(seen.len(), expect, "{format:?} {bits} {weights:?}");
    }
}

/// A small device limit spills the layout onto pages; the filtered colors stay the same up to
/// the rounding of the `f32` texel coordinate, which is half an ulp of its magnitude (at most
/// the page size, `2^-24` of it) on each side, times a color step per texel (at most 2 with
/// corrections of colors in [0, 1]).
#[test]
fn pages_filter_like_one_texture() {
    let ch = chain(2, |f| [16, 8, 4][f as usize % 3]);
    for placement in LevelPlacement::ALL {
        let mut big = config(TexelFormat::Rgba32Float, UnormStrategy::Clamp);
        big.layout.placement = placement;
        let mut small = big;
        small.layout.max_dimension = 100;
        let mut a = TextureUnitSampler::new(&ch, big).unwrap();
        let mut b = TextureUnitSampler::new(&ch, small).unwrap();
        assert_eq!(a.layout().page_count(), 1);
        assert!(b.layout().page_count() > 4, "{}", b.layout().page_count());
        let mut rng = Rng(5);
        let qs: Vec<Query> = (0..4000)
            .map(|_| {
                let (x, y) = (rng.unit(), rng.unit());
                let bary = [1.0 - x.max(y), x.min(y), x.max(y) - x.min(y)];
                Query::new((rng.next() % 320) as u32, bary, rng.unit() * 4.0)
            })
            .collect();
        let [wa, ha] = a.layout().page_size();
        let [wb, hb] = b.layout().page_size();
        let tol = (wa.max(ha) + wb.max(hb)) as f32 * 2f32.powi(-24) * 2.0 + 1e-6;
        for filt in [Filter::Linear, Filter::Trilinear] {
            let (mut oa, mut ob) = (vec![Color::ZERO; qs.len()], vec![Color::ZERO; qs.len()]);
            a.sample(filt, &qs, &mut oa).unwrap();
            b.sample(filt, &qs, &mut ob).unwrap();
            for (x, y) in oa.iter().zip(&ob) {
                let d = (*x - *y).abs().max_element();
                assert!(d <= tol, "{placement:?} {x} {y}: {d} over {tol}");
            }
        }
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let ch = chain(0, |_| 64);
    let mut c = config(TexelFormat::Rgba8Unorm, UnormStrategy::Clamp);
    c.layout.max_dimension = 64;
    assert!(matches!(
        TextureUnitSampler::new(&ch, c),
        Err(Error::TooLarge { limit: 64, .. })
    ));
    c.layout.max_dimension = 4096;
    c.precision.sub_texel_bits = 17;
    assert!(matches!(
        TextureUnitSampler::new(&ch, c),
        Err(Error::Unsupported(_))
    ));
    c.precision.sub_texel_bits = 8;
    let mut s = TextureUnitSampler::new(&ch, c).unwrap();
    assert_eq!(s.capabilities().max_resolution.get(), 2048);
    let q = [
        Query::new(0, [1.0, 0.0, 0.0], 0.0),
        Query::new(20, [1.0, 0.0, 0.0], 0.0),
    ];
    let mut out = [Color::ZERO; 2];
    assert!(matches!(
        s.sample(Filter::Linear, &q, &mut out),
        Err(Error::InvalidQuery { index: 1, .. })
    ));
    assert!(matches!(
        s.sample(Filter::Linear, &q[..1], &mut out),
        Err(Error::OutputLength { .. })
    ));
    let info = s.info();
    assert_eq!(info.path, meshcolors::Path::Hardware);
    assert_eq!(info.format, Some(TexelFormat::Rgba8Unorm));
}

/// The two weight rules on hand-computed `Rgba8Unorm` lookups between texels 0 and 255 (a
/// 2x1 image, so y adds nothing), 8 sub-texel bits.
/// - `s = u - 0.5 = 130.5 / 256`: lavapipe rounds the tie to even (`w = 130`), lerps to
///   `(255 * 130 + 128) >> 8 = 129` and the y lerp (weight 0) keeps it; the generic unit
///   rounds half up (`w = 131`) and rounds `131 * 256 * 255 / 2^16 = 130.5...` once: 130.
/// - Texels 1, 2 over 2, 3 at the cell's centre (`w = 128` both ways): lavapipe's rows give
///   `(1 + 2 + 1) / 2 -> 2` and `(2 + 3 + 1) / 2 -> 3`, then `(2 + 3 + 1) / 2 -> 3`; the
///   single rounding of the exact 2.0 gives 2.
/// - Nearest at `u = 1 - 2^-10`: lavapipe takes `floor(u)` (texel 0), the generic unit
///   rounds `u - 0.5` to 128/256 first and lands on texel 1.
#[test]
fn weight_rules_round_as_documented() {
    let ch = chain(0, |_| 4);
    let t = |v: &[f32]| -> Vec<Color> { v.iter().map(|&x| Vec4::splat(x / 255.0)).collect() };
    for (rule, ramp, centre, near) in [
        (WeightRule::Lavapipe, 129u8, 3u8, 0u8),
        (WeightRule::FixedPoint, 130, 2, 255),
    ] {
        let mut c = config(TexelFormat::Rgba8Unorm, UnormStrategy::Clamp);
        c.weights = rule;
        let s = TextureUnitSampler::new(&ch, c).unwrap();
        let to8 = |v: [f32; 4]| (v[0] * 255.0).round() as u8;
        let image = |w: u32, h: u32, v: &[f32]| {
            let texels = t(v);
            super::Image::new(
                &meshcolors::Limits::DEFAULT,
                TexelFormat::Rgba8Unorm,
                rule,
                [w, h],
                &[([0, 0], [w, h], &texels)],
            )
            .unwrap()
        };
        let img = image(2, 1, &[0.0, 255.0]);
        let u = 0.5 + 130.5 / 256.0;
        assert_eq!(
            to8(s.bilinear(&img, [u, 0.5]).finish(rule)),
            ramp,
            "{rule:?}"
        );
        assert_eq!(
            to8(s.nearest(&img, [1.0 - 1.0 / 1024.0, 0.5])),
            near,
            "{rule:?}"
        );
        let img = image(2, 2, &[1.0, 2.0, 2.0, 3.0]);
        assert_eq!(
            to8(s.bilinear(&img, [1.0, 1.0]).finish(rule)),
            centre,
            "{rule:?}"
        );
    }
}

/// [`WeightRule::SwiftShader`] on hand-computed cells (SwiftShader's `sampleFloat2D`: `f32`
/// weights, `t0 + f (t1 - t0)` unfused, no 8-bit rounding), where each other rule differs:
/// - `Rgba8Unorm` texels 0, 255 at `u = 0.5 + 261/512` (weight `w = 261/512`, x only):
///   `0 + w * 255 = 66555/512` exactly in `f32` (17 significant bits), then one rounding of
///   its product with `f32(1/255)` (exact in `f64`: 17 + 24 bits), about `129.99 / 255`: not an
///   8-bit value. lavapipe rounds the weight to `130.5/256 -> 130/256` (8 bits, ties to even)
///   and gets `129 / 255`; the generic unit's single rounding gives `130 / 255`.
/// - `Rgba8Unorm` texels 1, 2 over 2, 3 at the cell's centre: `1.5` and `2.5`, then `2.0`,
///   exactly `2 * f32(1/255)` (lavapipe's per-lerp rounding gives 3).
/// - `Rgba32Float` texels 1, `f32(1.1)` at weight `37/64`: `37/64 * (f32(1.1) - 1)` rounds
///   (down) before the add, so the result is `0x3f87_6666`; the fused lerp (lavapipe's) rounds
///   once, to `0x3f87_6667`, one ulp up (both found by evaluating the two expressions).
/// - Nearest at `u = 1 - 2^-10` is texel `floor(u) = 0`, as lavapipe's.
#[test]
fn swiftshader_rule_lerps_in_f32_unfused_and_unrounded() {
    let ch = chain(0, |_| 4);
    let image = |format: TexelFormat, w: u32, h: u32, v: &[f32]| {
        let texels: Vec<Color> = v.iter().map(|&x| Vec4::splat(x)).collect();
        super::Image::new(
            &meshcolors::Limits::DEFAULT,
            format,
            WeightRule::SwiftShader,
            [w, h],
            &[([0, 0], [w, h], &texels)],
        )
        .unwrap()
    };
    let sampler = |format: TexelFormat, rule: WeightRule| {
        let mut c = config(format, UnormStrategy::Clamp);
        c.weights = rule;
        TextureUnitSampler::new(&ch, c).unwrap()
    };
    let red = |s: &TextureUnitSampler, rule: WeightRule, img: &super::Image, uv: [f32; 2]| {
        s.bilinear(img, uv).finish(rule)[0]
    };
    let u8n = TexelFormat::Rgba8Unorm;
    let ss = sampler(u8n, WeightRule::SwiftShader);
    let ramp = image(u8n, 2, 1, &[0.0, 1.0]);
    let u = [0.5 + 261.0 / 512.0, 0.5];
    let want = (66555.0f64 / 512.0 * f64::from(1.0f32 / 255.0)) as f32;
    assert_eq!(red(&ss, WeightRule::SwiftShader, &ramp, u), want);
    assert!(
        ((want * 255.0) - 66555.0 / 512.0).abs() < 1e-4,
        "{}",
        want * 255.0
    );
    for (rule, k) in [(WeightRule::Lavapipe, 129u8), (WeightRule::FixedPoint, 130)] {
        let s = sampler(u8n, rule);
        let got = red(&s, rule, &ramp, u);
        assert_eq!((got * 255.0).round() as u8, k, "{rule:?}");
        assert_ne!(got, want, "{rule:?}");
    }
    let cell = image(u8n, 2, 2, &[1.0, 2.0, 2.0, 3.0].map(|k| k / 255.0));
    assert_eq!(
        red(&ss, WeightRule::SwiftShader, &cell, [1.0, 1.0]),
        2.0 * (1.0 / 255.0)
    );
    assert_eq!(
        ss.nearest(&ramp, [1.0 - 1.0 / 1024.0, 0.5])[0],
        0.0,
        "nearest: floor(u)"
    );

    let f32x = TexelFormat::Rgba32Float;
    let ramp = image(f32x, 2, 1, &[1.0, 1.1]);
    let u = [0.5 + 37.0 / 64.0, 0.5];
    let ss = sampler(f32x, WeightRule::SwiftShader);
    let got = red(&ss, WeightRule::SwiftShader, &ramp, u);
    assert_eq!(got.to_bits(), 0x3f87_6666, "{got:e}");
    let lp = sampler(f32x, WeightRule::Lavapipe);
    let fused = red(&lp, WeightRule::Lavapipe, &ramp, u);
    assert_eq!(fused.to_bits(), 0x3f87_6667, "{fused:e}");
}

/// Hardware nearest's own tie rule (every weight rule): a coordinate exactly between two
/// texel centres goes to the texel with the larger coordinate. In sample terms that is
/// `i + 1` on a face whose `i` axis steps `+x` and `i` on one stepping `-x` (the second face
/// of a paired rectangle). The exact filter breaks the same tie to the smaller `i`: they are
/// different filters, and the model follows the hardware.
#[test]
fn hardware_nearest_ties_go_to_the_larger_texel_coordinate() {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
    let mc = MeshColors::from_fn(topo, &[Resolution::new(8).unwrap(); 2], &p, |s| {
        noisy(s.position.as_vec3() * 7.0)
    })
    .unwrap();
    let ch = MipChain::build(&mc);
    let mut signs = Vec::new();
    for rule in [
        WeightRule::Lavapipe,
        WeightRule::FixedPoint,
        WeightRule::SwiftShader,
    ] {
        let mut c = config(TexelFormat::Rgba32Float, UnormStrategy::Clamp);
        c.weights = rule;
        c.layout.packing = Packing::Paired;
        let mut s = TextureUnitSampler::new(&ch, c).unwrap();
        for face in 0..2 {
            let axis = s.layout().frame(face).unwrap().axis_i[0];
            signs.push(axis);
            for (i0, j0) in [(0u32, 0u32), (3, 2), (6, 0), (2, 5)] {
                // x = i0 + 1/2 exactly (dyadic weights summing to 1), y = j0: on the edge
                // between samples (i0, j0) and (i0 + 1, j0), where both filters tie.
                let (x, y) = (i0 as f32 + 0.5, j0 as f32);
                let q = Query::new(face, [1.0 - (x + y) / 8.0, x / 8.0, y / 8.0], 0.0);
                let uv = s.layout().texel_coord(face, q.bary, 3).unwrap().uv;
                assert_eq!(uv[0].fract(), 0.0, "{uv:?}: not on a texel boundary");
                let want_i = if axis > 0.0 { i0 + 1 } else { i0 };
                assert_eq!(
                    one(&mut s, Filter::Nearest, q),
                    ch.point(face, 3, want_i, j0),
                    "{rule:?} face {face} ({i0}, {j0})"
                );
                assert_eq!(
                    filter::sample(&ch, Filter::Nearest, &q).unwrap(),
                    ch.point(face, 3, i0, j0),
                    "the exact rule: smaller i"
                );
            }
        }
    }
    assert!(signs.contains(&1.0) && signs.contains(&-1.0), "{signs:?}");
}

/// The deliberate faults change what they say and nothing else: lattice points (a texel
/// centre, weight 1 on the sample's own texel) read back through a unit missing its extra
/// texels; a wrong page is invisible on one page and visible on several.
#[cfg(feature = "faults")]
#[test]
fn faults_break_only_what_they_name() {
    use super::Fault;
    let ch = chain(2, |f| [4, 8][f as usize % 2]);
    let cfg = config(TexelFormat::Rgba32Float, UnormStrategy::Clamp);
    let mut good = TextureUnitSampler::new(&ch, cfg).unwrap();
    let mut missing = TextureUnitSampler::with_fault(&ch, cfg, Fault::MissingExtraTexels).unwrap();
    let (mut same_lattice, mut differ_inside) = (0, 0);
    for f in 0..ch.topology().face_count() {
        let r = ch.resolution(f).get();
        for j in 0..=r {
            for i in 0..=r - j {
                let b = [
                    1.0 - (i + j) as f32 / r as f32,
                    i as f32 / r as f32,
                    j as f32 / r as f32,
                ];
                let q = Query::new(f, b, 0.0);
                let (a, m) = (
                    one(&mut good, Filter::Linear, q),
                    one(&mut missing, Filter::Linear, q),
                );
                same_lattice += usize::from(a == m);
                // A point inside a diagonal cell reads the correction texel.
                if i + j + 1 == r {
                    let (x, y) = ((i as f32 + 0.6) / r as f32, (j as f32 + 0.35) / r as f32);
                    let q = Query::new(f, [1.0 - x - y, x, y], 0.0);
                    let (a, m) = (
                        one(&mut good, Filter::Linear, q),
                        one(&mut missing, Filter::Linear, q),
                    );
                    differ_inside += usize::from(a != m);
                }
            }
        }
    }
    let lattice: u32 = (0..ch.topology().face_count())
        .map(|f| {
            let r = ch.resolution(f).get();
            (r + 1) * (r + 2) / 2
        })
        .sum();
    assert_eq!(
        same_lattice as u32, lattice,
        "lattice points read their own texel"
    );
    assert!(
        differ_inside > 0,
        "the corrections are read inside diagonal cells"
    );

    // One page: the next page is the same page.
    let mut wrong = TextureUnitSampler::with_fault(&ch, cfg, Fault::WrongPage).unwrap();
    assert_eq!(wrong.layout().page_count(), 1);
    let q = Query::new(0, [0.3, 0.3, 0.4], 0.0);
    assert_eq!(
        one(&mut good, Filter::Linear, q),
        one(&mut wrong, Filter::Linear, q)
    );
    // Several pages (a 16-texel limit): another face's texels.
    let small = TextureUnitConfig {
        layout: meshcolors::LayoutOptions {
            max_dimension: 16,
            ..cfg.layout
        },
        ..cfg
    };
    let mut good = TextureUnitSampler::new(&ch, small).unwrap();
    let mut wrong = TextureUnitSampler::with_fault(&ch, small, Fault::WrongPage).unwrap();
    assert!(good.layout().page_count() > 1);
    let differ = (0..ch.topology().face_count())
        .filter(|&f| {
            one(
                &mut good,
                Filter::Linear,
                Query::new(f, [0.3, 0.3, 0.4], 0.0),
            ) != one(
                &mut wrong,
                Filter::Linear,
                Query::new(f, [0.3, 0.3, 0.4], 0.0),
            )
        })
        .count();
    assert!(differ > 0);
}
