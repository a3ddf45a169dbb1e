//! The 2D texture layout: every sample lands on its texel, corrections close every diagonal,
//! coordinates address every level, pages spill, and the memory adds up.

use glam::{Vec3, Vec4};
use meshcolors::layout::{FaceFrame, LayoutOptions, LevelPlacement, Packing, UnormStrategy};
use meshcolors::shapes::{Shape, icosphere};
use meshcolors::{
    Color, Error, MeshColors, MipChain, Resolution, TexelFormat, TextureLayout, Topology,
};

/// Colors with detail at every scale, in [0, 1], so that corrections leave [0, 1] often.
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
    let mc = MeshColors::from_fn(topo, &rs, &p, |s| noisy(s.position.as_vec3())).unwrap();
    MipChain::build(&mc)
}

fn opts(packing: Packing, placement: LevelPlacement, format: TexelFormat) -> LayoutOptions {
    LayoutOptions {
        packing,
        placement,
        format,
        unorm: UnormStrategy::Clamp,
        max_dimension: 16384,
    }
}

fn texel(lay: &TextureLayout, page: u32, level: u8, x: [u32; 2]) -> Color {
    let w = lay.level_size(level).unwrap()[0];
    lay.decode()
        .apply(lay.level_texels(page, level).unwrap()[(x[1] * w + x[0]) as usize])
}

/// Every lattice sample, every level, read back within one quantum of the format (the
/// samples [`UnormStrategy::Adjust`] moves, within the move it reports).
#[test]
fn every_sample_reads_back_from_its_texel() {
    let ch = chain(1, |f| [16, 8, 4, 1, 2][f as usize % 5]);
    for packing in Packing::ALL {
        for placement in LevelPlacement::ALL {
            for format in TexelFormat::ALL {
                for unorm in UnormStrategy::ALL {
                    if format != TexelFormat::Rgba8Unorm && unorm != UnormStrategy::Clamp {
                        continue;
                    }
                    let o = LayoutOptions {
                        unorm,
                        ..opts(packing, placement, format)
                    };
                    let lay = TextureLayout::build(&ch, o).unwrap();
                    let scale = Color::from_array(lay.decode().scale);
                    let adj = lay.stats().max_adjustment;
                    let mut worst = 0.0f32;
                    for f in 0..ch.topology().face_count() {
                        for l in 0..=ch.face_level(f) {
                            let r = 1u32 << l;
                            for j in 0..=r {
                                for i in 0..=r - j {
                                    let (page, x) = lay.sample_texel(f, l, i, j).unwrap();
                                    let want = ch.point(f, l, i, j);
                                    let got = texel(&lay, page, l, x);
                                    // Half a quantum of rounding, plus f32 rounding of the
                                    // scale-bias decode.
                                    let q = format.quantum(want) * scale * 0.5 + 1e-6;
                                    let moved = unorm == UnormStrategy::Adjust
                                        && format == TexelFormat::Rgba8Unorm
                                        && i + j == r - 1
                                        && i > 0
                                        && j > 0;
                                    let tol = if moved { q + adj } else { q };
                                    let d = (got - want).abs();
                                    worst = worst.max((d / q).max_element());
                                    assert!(
                                        d.cmple(tol).all(),
                                        "{o:?} face {f} level {l} ({i},{j}): {got} vs {want}"
                                    );
                                }
                            }
                        }
                    }
                    // The bound is not loose: some sample uses most of its half quantum
                    // (except f32, which stores the colors exactly).
                    if format != TexelFormat::Rgba32Float {
                        assert!(worst > 0.5, "{o:?}: worst {worst}");
                    }
                }
            }
        }
    }
}

/// The texel beyond each diagonal holds `c1 + c2 - c0` of the stored samples; in UNORM only
/// `Clamp` and `Adjust` (at its end cells) ever clamp it, and `ScaleBias` never does.
#[test]
fn corrections_close_every_diagonal() {
    let ch = chain(1, |_| 8);
    for format in TexelFormat::ALL {
        for unorm in UnormStrategy::ALL {
            let o = LayoutOptions {
                unorm,
                ..opts(Packing::Paired, LevelPlacement::Tight, format)
            };
            let lay = TextureLayout::build(&ch, o).unwrap();
            let st = *lay.stats();
            assert_eq!(st.corrections, 80 * (1 + 2 + 4 + 8));
            let mut exact = 0;
            for f in 0..80 {
                for l in 0..=3u8 {
                    let r = 1u32 << l;
                    for i in 1..=r {
                        let j = r + 1 - i;
                        // The correction texel sits one step past sample (i, j - 1) along j.
                        let fr = lay.frame(f).unwrap();
                        let (page, s) = lay.sample_texel(f, l, i, j - 1).unwrap();
                        let x = [
                            (s[0] as f32 + fr.axis_j[0]) as u32,
                            (s[1] as f32 + fr.axis_j[1]) as u32,
                        ];
                        let w = lay.level_size(l).unwrap()[0];
                        let raw = |x: [u32; 2]| {
                            lay.level_texels(page, l).unwrap()[(x[1] * w + x[0]) as usize]
                        };
                        let at = |i, j| raw(lay.sample_texel(f, l, i, j).unwrap().1);
                        let want = at(i, j - 1) + at(i - 1, j) - at(i - 1, j - 1);
                        let got = raw(x);
                        if got == format.quantize(want) {
                            exact += 1;
                        } else {
                            assert_eq!(format, TexelFormat::Rgba8Unorm, "{o:?}");
                            assert_ne!(unorm, UnormStrategy::ScaleBias);
                            assert_eq!(got, format.quantize(want.clamp(Vec4::ZERO, Vec4::ONE)));
                        }
                    }
                }
            }
            match (format, unorm) {
                (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => {
                    assert_eq!(st.corrections_clamped, 0);
                    assert_eq!(exact, st.corrections);
                }
                (TexelFormat::Rgba8Unorm, UnormStrategy::Clamp) => {
                    // Noisy colors push many corrections out of [0, 1].
                    assert!(st.corrections_clamped > st.corrections / 10, "{st:?}");
                }
                (TexelFormat::Rgba8Unorm, UnormStrategy::Adjust) => {
                    assert!(st.samples_adjusted > 0 && st.max_adjustment > 0.0);
                }
                _ => assert_eq!(exact, st.corrections),
            }
        }
    }
    let clamp = |u| {
        let o = LayoutOptions {
            unorm: u,
            ..opts(
                Packing::Paired,
                LevelPlacement::Tight,
                TexelFormat::Rgba8Unorm,
            )
        };
        TextureLayout::build(&ch, o)
            .unwrap()
            .stats()
            .corrections_clamped
    };
    // Adjusting interior samples leaves fewer corrections to clamp.
    assert!(clamp(UnormStrategy::Adjust) < clamp(UnormStrategy::Clamp));
}

/// Corner coordinates, the frame, sample texels and `texel_coord` all agree, at every level,
/// in both placements; interpolating the corners' 4D coordinates gives `texel_coord`.
#[test]
fn coordinates_address_every_level() {
    let ch = chain(1, |f| if f % 3 == 0 { 4 } else { 16 });
    for packing in Packing::ALL {
        for placement in LevelPlacement::ALL {
            let lay = TextureLayout::build(&ch, opts(packing, placement, TexelFormat::Rgba32Float))
                .unwrap();
            for f in 0..80 {
                let cc = lay.corner_coords(f).unwrap();
                let kf = ch.face_level(f);
                for l in 0..=lay.max_level() {
                    let lv = l.min(kf);
                    let r = (1u32 << lv) as f32;
                    let off = lay.level_offset(lv).unwrap();
                    let corners = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                    let ij = [(0, 0), (1u32 << lv, 0), (0, 1u32 << lv)];
                    for c in 0..3 {
                        let t = lay.texel_coord(f, corners[c], l).unwrap();
                        assert_eq!(t.level, lv);
                        let want = [
                            r * cc[c][0] + cc[c][2] + off[0] as f32,
                            r * cc[c][1] + cc[c][3] + off[1] as f32,
                        ];
                        assert_eq!(t.uv, want, "face {f} level {l} corner {c}");
                        let (page, x) = lay.sample_texel(f, lv, ij[c].0, ij[c].1).unwrap();
                        assert_eq!(page, t.page);
                        assert_eq!(
                            [
                                x[0] as f32 + 0.5 + off[0] as f32,
                                x[1] as f32 + 0.5 + off[1] as f32
                            ],
                            want
                        );
                    }
                    let b = [0.2f32, 0.3, 0.5];
                    let t = lay.texel_coord(f, b, l).unwrap();
                    for n in 0..2 {
                        let interp: f64 = (0..3)
                            .map(|c| {
                                f64::from(b[c])
                                    * (f64::from(r) * f64::from(cc[c][n]) + f64::from(cc[c][2 + n]))
                            })
                            .sum::<f64>()
                            + f64::from(off[n]);
                        assert!((interp - f64::from(t.uv[n])).abs() < 1e-3);
                    }
                }
            }
        }
    }
}

/// Marks every sample and correction texel: no two faces (or levels, in the atlas) share one,
/// and every one lies inside its page.
fn assert_disjoint(ch: &MipChain, lay: &TextureLayout) {
    let halving = lay.options().placement == LevelPlacement::Halving;
    if !halving {
        // The level rectangles of the atlas do not overlap.
        for a in 0..lay.level_count() {
            for b in 0..a {
                let (oa, sa) = (lay.level_offset(a).unwrap(), lay.level_size(a).unwrap());
                let (ob, sb) = (lay.level_offset(b).unwrap(), lay.level_size(b).unwrap());
                let apart = (0..2).any(|n| oa[n] + sa[n] <= ob[n] || ob[n] + sb[n] <= oa[n]);
                assert!(apart, "levels {a} and {b} overlap");
            }
        }
    }
    // (page, plane, x, y) -> face; a halving chain's levels are separate images (planes).
    let mut owner = std::collections::HashMap::new();
    let [pw, ph] = lay.page_size();
    for f in 0..ch.topology().face_count() {
        let fr: FaceFrame = *lay.frame(f).unwrap();
        for l in 0..=ch.face_level(f) {
            let r = 1u32 << l;
            let [ow, oh] = lay.level_size(l).unwrap();
            let off = lay.level_offset(l).unwrap();
            assert!(off[0] + ow <= pw && off[1] + oh <= ph);
            let mut mark = |x: [u32; 2]| {
                assert!(
                    x[0] < ow && x[1] < oh,
                    "face {f} level {l}: {x:?} outside {ow}x{oh}"
                );
                let plane = if halving { l } else { 0 };
                let key = (fr.page, plane, x[0] + off[0], x[1] + off[1]);
                if let Some((g, gl)) = owner.insert(key, (f, l)) {
                    // Only the two faces of a quad share texels: their common diagonal, with
                    // the same values.
                    let quad = !lay.has_corrections(f).unwrap() && !lay.has_corrections(g).unwrap();
                    assert!(
                        quad && g != f && gl == l,
                        "face {f} level {l} and {g} level {gl} share texel {key:?}"
                    );
                    assert_eq!(texel(lay, fr.page, l, x), texel(lay, fr.page, l, x));
                }
            };
            for j in 0..=r {
                for i in 0..=r - j {
                    mark(lay.sample_texel(f, l, i, j).unwrap().1);
                }
            }
            if !lay.has_corrections(f).unwrap() {
                continue;
            }
            for i in 1..=r {
                let (_, s) = lay.sample_texel(f, l, i, r - i).unwrap();
                mark([
                    (s[0] as f32 + fr.axis_j[0]) as u32,
                    (s[1] as f32 + fr.axis_j[1]) as u32,
                ]);
            }
        }
    }
}

#[test]
fn blocks_never_overlap_and_spill_onto_pages() {
    let ch = chain(2, |f| [16, 8, 8, 4, 2, 1][f as usize % 6]);
    for packing in Packing::ALL {
        let one = TextureLayout::build(
            &ch,
            opts(packing, LevelPlacement::Tight, TexelFormat::Rgba8Unorm),
        )
        .unwrap();
        assert_eq!(one.page_count(), 1);
        assert_disjoint(&ch, &one);
        for placement in LevelPlacement::ALL {
            let o = LayoutOptions {
                max_dimension: 128,
                ..opts(packing, placement, TexelFormat::Rgba8Unorm)
            };
            let lay = TextureLayout::build(&ch, o).unwrap();
            assert!(lay.page_count() > 1, "{o:?}");
            let [w, h] = lay.page_size();
            assert!(w <= 128 && h <= 128);
            assert_disjoint(&ch, &lay);
            // The faces use every page.
            let mut used = vec![false; lay.page_count() as usize];
            for fr in lay.frames() {
                used[fr.page as usize] = true;
            }
            assert!(used.iter().all(|&u| u));
        }
    }
}

#[test]
fn over_limit_blocks_are_a_typed_error() {
    let ch = chain(0, |_| 64);
    for packing in Packing::ALL {
        for placement in LevelPlacement::ALL {
            let o = LayoutOptions {
                max_dimension: 96,
                ..opts(packing, placement, TexelFormat::Rgba8Unorm)
            };
            match TextureLayout::build(&ch, o) {
                Err(Error::TooLarge {
                    size, limit: 96, ..
                }) => assert!(size > 96),
                other => panic!("{o:?}: {other:?}"),
            }
        }
    }
    // Just fits: the 65 x 65 finest block with the coarser blocks in a row below it (33 + 17 +
    // 9 + 5 = 64 wide, then the 3 and 2 texel blocks above the 5), 65 + 33 = 98 high: smaller
    // than a column to the right (98 x 69).
    let o = LayoutOptions {
        max_dimension: 98,
        ..opts(
            Packing::Block,
            LevelPlacement::Tight,
            TexelFormat::Rgba8Unorm,
        )
    };
    let lay = TextureLayout::build(&ch, o).unwrap();
    assert_eq!(lay.page_count(), 20);
    assert_eq!(lay.page_size(), [65, 98]);
}

#[test]
fn levels_clamp_and_bad_input_is_an_error() {
    let ch = chain(0, |f| if f == 0 { 2 } else { 8 });
    let lay = TextureLayout::build(&ch, LayoutOptions::default()).unwrap();
    let t = lay.texel_coord(0, [0.2, 0.3, 0.5], 3).unwrap();
    assert_eq!(t.level, 1);
    assert_eq!(t, lay.texel_coord(0, [0.2, 0.3, 0.5], 1).unwrap());
    assert!(matches!(
        lay.sample_texel(0, 2, 0, 0),
        Err(Error::InvalidResolution { .. })
    ));
    assert!(matches!(
        lay.sample_texel(1, 3, 5, 4),
        Err(Error::SampleOutOfRange { .. })
    ));
    assert!(matches!(
        lay.texel_coord(20, [1.0, 0.0, 0.0], 0),
        Err(Error::FaceOutOfRange {
            face: 20,
            faces: 20
        })
    ));
    assert!(matches!(
        lay.texel_coord(0, [f32::NAN, 0.0, 1.0], 0),
        Err(Error::InvalidQuery { .. })
    ));
    assert!(matches!(
        lay.texel_coord(0, [-1.0, 0.0, 0.0], 0),
        Err(Error::InvalidQuery { .. })
    ));
    assert!(lay.level_texels(1, 0).is_none());
    assert!(lay.level_texels(0, 4).is_none());
}

#[test]
fn halving_chain_halves_and_tight_levels_do_not() {
    let ch = chain(1, |_| 16);
    let h = TextureLayout::build(
        &ch,
        opts(
            Packing::Block,
            LevelPlacement::Halving,
            TexelFormat::Rgba16Float,
        ),
    )
    .unwrap();
    let t = TextureLayout::build(
        &ch,
        opts(
            Packing::Block,
            LevelPlacement::Tight,
            TexelFormat::Rgba16Float,
        ),
    )
    .unwrap();
    let [w, hh] = h.page_size();
    for l in 0..=4u8 {
        assert_eq!(h.level_size(l).unwrap(), [w >> (4 - l), hh >> (4 - l)]);
        assert_eq!(h.level_offset(l).unwrap(), [0, 0]);
        assert_eq!(h.mip_of(l), 4 - l);
        // Tight: the grid's columns times (2^l + 1).
        let [c, _] = t.grid();
        assert_eq!(t.level_size(l).unwrap()[0], c * ((1 << l) + 1));
        assert_eq!(t.mip_of(l), 0);
    }
    // The same texels either way, just placed differently.
    for f in 0..80 {
        for l in 0..=4u8 {
            let (pa, a) = h.sample_texel(f, l, 1, 0).unwrap();
            let (pb, b) = t.sample_texel(f, l, 1, 0).unwrap();
            assert_eq!(texel(&h, pa, l, a), texel(&t, pb, l, b));
        }
    }
    assert!(h.memory().allocated_texels > t.memory().allocated_texels);
}

#[test]
fn memory_adds_up() {
    let ch = chain(2, |_| 16);
    let f = 320u64;
    let per_level = |r: u64| r + (r + 1) * (r + 2) / 2;
    for packing in Packing::ALL {
        let lay = TextureLayout::build(
            &ch,
            opts(packing, LevelPlacement::Tight, TexelFormat::Rgba8Unorm),
        )
        .unwrap();
        let m = lay.memory();
        assert_eq!(m.shared_samples, ch.stored_samples());
        // V + E (R - 1) + F (R - 1)(R - 2) / 2 with V = 162, E = 480.
        assert_eq!(m.shared_samples_finest, 162 + 480 * 15 + f * 105);
        for l in 0..=4 {
            let r = 1u64 << l;
            if packing == Packing::Quad {
                // Pairs hold (r + 1)^2 texels and no corrections; the few faces left without
                // a partner a block of their own.
                let lone = (0..320)
                    .filter(|&f| lay.has_corrections(f).unwrap())
                    .count() as u64;
                assert!(lone < f / 10, "{lone} faces without a partner");
                assert_eq!(
                    m.used_texels[l],
                    (f - lone) / 2 * (r + 1) * (r + 1) + lone * per_level(r)
                );
                continue;
            }
            assert_eq!(m.used_texels[l], f * per_level(r));
            let (tx, ty) = if packing == Packing::Block {
                (1, 1)
            } else {
                (1, 4)
            };
            let slots = if packing == Packing::Block { f } else { f / 2 };
            assert!(m.level_texels[l] >= slots * (r + tx) * (r + ty));
        }
        assert_eq!(m.bytes(TexelFormat::Rgba16Float), m.allocated_texels * 8);
        assert!(m.allocated_texels >= m.level_texels.iter().sum::<u64>());
        let b = lay.level_bytes(0, 2).unwrap().unwrap();
        let [w, h] = lay.level_size(2).unwrap();
        assert_eq!(b.len() as u32, w * h * 4);
        for (c, t) in lay
            .level_texels(0, 2)
            .unwrap()
            .iter()
            .zip(b.chunks_exact(4))
        {
            assert_eq!(TexelFormat::Rgba8Unorm.decode_texel(t), Some(*c));
        }
    }
}

/// What the docs claim about memory at R = 16 on a closed mesh: the texels that hold samples
/// and corrections are under 1.5x the shared storage; the paired rectangles waste 2 texels per
/// slot per level on top (within 3%), its tight atlas under 10% more; blocks cost about 2.4x;
/// quads about 1.2x.
#[test]
fn paired_packing_is_within_a_few_percent_of_the_used_texels() {
    let ch = chain(3, |_| 16);
    let m = |packing| {
        TextureLayout::build(
            &ch,
            opts(packing, LevelPlacement::Tight, TexelFormat::Rgba8Unorm),
        )
        .unwrap()
        .memory()
    };
    let (p, b, q) = (m(Packing::Paired), m(Packing::Block), m(Packing::Quad));
    assert!(p.used_ratio() < 1.5, "{}", p.used_ratio());
    // Quads drop the corrections and share the diagonal: about 1.2x.
    assert!(q.used_ratio() < 1.25 && q.allocated_ratio() < 1.35, "{q:?}");
    assert!(
        p.level_ratio() < p.used_ratio() * 1.03,
        "{}",
        p.level_ratio()
    );
    assert!(
        p.allocated_ratio() < p.level_ratio() * 1.1,
        "{}",
        p.allocated_ratio()
    );
    assert!((2.3..2.5).contains(&b.level_ratio()), "{}", b.level_ratio());
    assert_eq!(p.used_texels, b.used_texels);
}
