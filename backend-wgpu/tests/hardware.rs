//! The hardware path on a real device against the CPU texture-unit model
//! (`meshcolors_cpu::TextureUnitSampler`), per format, filter and layout.

mod common;

use common::{Rng, gpu, grid_mesh, random_queries};
use meshcolors::{
    Color, Error, Filter, LayoutOptions, LevelPlacement, Packing, Sampler, TexelFormat,
    UnormStrategy,
};
use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule};
use meshcolors_wgpu::{GpuContext, GpuPath, HardwareOptions, SamplerOptions, WgpuSampler};

/// Largest difference to the CPU model allowed per format and filter, in color units.
///
/// - Float formats: both interpolate in `f32` (`t00 + a (t10 - t00)` ...); measured 1 ulp
///   (1.2e-7) from the order of operations / fused multiply-adds.
/// - `Rgba8Unorm` linear and trilinear: one 8-bit step. The model forms the exact
///   fixed-point sum of the four weighted texels and rounds once; lavapipe lerps twice (along
///   x, then y), rounding to 8 bits after each lerp (see [`lavapipe_unorm`]), which differs by
///   one step in about 13% of lookups.
/// - `Rgba8Unorm` nearest: the model rounds the coordinate to the sub-texel grid before taking
///   the texel, lavapipe takes `floor(u)` of the float coordinate: within 1/512 texel below a
///   texel edge they pick neighbouring texels (about 0.3% of random queries); anything goes.
fn tolerance(f: TexelFormat, filter: Filter) -> f32 {
    match (f, filter) {
        (TexelFormat::Rgba8Unorm, Filter::Nearest) => 1.0,
        // One step of the encoded value, times the scale-bias scale (at most ~3 here).
        (TexelFormat::Rgba8Unorm, _) => 3.0 / 255.0 + 1e-6,
        _ => 1e-6,
    }
}

/// lavapipe's `Rgba8Unorm` filtering (Mesa 22.3 llvmpipe), found by matching 20 000 lookups
/// bit for bit: the coordinate `u - 0.5` in 8.8 fixed point, rounded to nearest with ties to
/// even; 8-bit weights; `lerp(v0, v1, w) = (v0 (256 - w) + v1 w + 128) >> 8`, first along x
/// for both rows, then along y; nearest is the texel `floor(u)` of the float coordinate.
/// Returns the 8-bit result.
fn lavapipe_unorm(
    img: &[meshcolors::Color],
    size: [u32; 2],
    uv: [f32; 2],
    nearest: bool,
) -> [i64; 4] {
    let tex = |x: i64, y: i64| -> [i64; 4] {
        let x = x.clamp(0, i64::from(size[0]) - 1);
        let y = y.clamp(0, i64::from(size[1]) - 1);
        img[(y * i64::from(size[0]) + x) as usize]
            .to_array()
            .map(|v| (v * 255.0).round() as i64)
    };
    if nearest {
        return tex(uv[0].floor() as i64, uv[1].floor() as i64);
    }
    let fix = |u: f32| ((u - 0.5) * 256.0).round_ties_even() as i64;
    let (qx, qy) = (fix(uv[0]), fix(uv[1]));
    let (x0, y0, ax, ay) = (qx >> 8, qy >> 8, qx & 255, qy & 255);
    let lerp = |v0: i64, v1: i64, w: i64| (v0 * (256 - w) + v1 * w + 128) >> 8;
    let (t00, t10) = (tex(x0, y0), tex(x0 + 1, y0));
    let (t01, t11) = (tex(x0, y0 + 1), tex(x0 + 1, y0 + 1));
    std::array::from_fn(|n| {
        let r0 = lerp(t00[n], t10[n], ax);
        let r1 = lerp(t01[n], t11[n], ax);
        lerp(r0, r1, ay)
    })
}

struct Measured {
    /// Largest difference.
    max: f32,
    /// Results whose bits differ.
    differing: usize,
    /// Results more than 1e-6 apart (beyond the ulp-level difference of a UNORM decode:
    /// lavapipe multiplies by 1/255, the model divides by 255).
    over_ulp: usize,
}

fn compare(
    ctx: &GpuContext,
    chain: &meshcolors::MipChain,
    format: TexelFormat,
    hw: HardwareOptions,
    filter: Filter,
    qs: &[meshcolors::Query],
) -> Measured {
    let opts = SamplerOptions {
        path: GpuPath::Hardware(format),
        mips: true,
        hardware: hw,
    };
    let mut gpu_s = WgpuSampler::new(ctx, chain, opts).unwrap();
    let precision = gpu_s
        .capabilities()
        .precision
        .expect("Vulkan reports its filter precision");
    let config = TextureUnitConfig {
        layout: LayoutOptions {
            packing: hw.packing,
            placement: hw.placement,
            format,
            unorm: hw.unorm,
            max_dimension: ctx.limits().max_texture_dimension_2d,
        },
        trilinear: TrilinearMode::TwoLookups,
        precision,
        weights: WeightRule::Lavapipe,
    };
    let mut cpu_s = TextureUnitSampler::new(chain, config).unwrap();
    let mut a = vec![Color::ZERO; qs.len()];
    let mut b = vec![Color::ZERO; qs.len()];
    gpu_s.sample(filter, qs, &mut a).unwrap();
    cpu_s.sample(filter, qs, &mut b).unwrap();
    let mut m = Measured {
        max: 0.0,
        differing: 0,
        over_ulp: 0,
    };
    for (x, y) in a.iter().zip(&b) {
        let d = (*x - *y).abs().max_element();
        if d > 0.0 {
            m.differing += 1;
        }
        if d > 1e-6 {
            m.over_ulp += 1;
        }
        m.max = m.max.max(d);
    }
    m
}

#[test]
fn hardware_path_matches_the_cpu_texture_unit_model_per_format() {
    let Some(g) = gpu("hardware_path_matches_the_cpu_texture_unit_model_per_format") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let mut rng = Rng(11);
    let qs = random_queries(&mut rng, chain.topology().face_count(), 20_000);
    let layouts = [
        HardwareOptions::default(),
        HardwareOptions {
            packing: Packing::Block,
            placement: LevelPlacement::Halving,
            unorm: UnormStrategy::Clamp,
            pow2_extent: true,
        },
        HardwareOptions {
            unorm: UnormStrategy::ScaleBias,
            ..HardwareOptions::default()
        },
    ];
    let mut failures = Vec::new();
    for format in TexelFormat::ALL {
        if let Err(e) = meshcolors_wgpu::check_filterable(ctx, format) {
            eprintln!("skipped format {format}: {e}");
            continue;
        }
        for hw in layouts {
            if hw.unorm != UnormStrategy::Clamp && format != TexelFormat::Rgba8Unorm {
                continue;
            }
            for filter in Filter::ALL {
                let m = compare(ctx, &chain, format, hw, filter, &qs);
                eprintln!(
                    "hardware {format} {}/{}/{} {}: max |gpu - model| = {:e}, {} of {} over \
                     1e-6, {} not bit-identical",
                    hw.packing.name(),
                    hw.placement.name(),
                    hw.unorm.name(),
                    filter.name(),
                    m.max,
                    m.over_ulp,
                    qs.len(),
                    m.differing,
                );
                if m.max > tolerance(format, filter) {
                    failures.push(format!("{format} {hw:?} {filter:?}: {}", m.max));
                }
            }
        }
    }
    assert!(failures.is_empty(), "over tolerance: {failures:#?}");
}

#[test]
fn hardware_without_mips_uploads_less_and_refuses_coarser_reads() {
    let Some(g) = gpu("hardware_without_mips_uploads_less") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[16]);
    let mk = |mips| SamplerOptions {
        path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
        mips,
        hardware: HardwareOptions::default(),
    };
    let mut lean = WgpuSampler::new(ctx, &chain, mk(false)).unwrap();
    let full = WgpuSampler::new(ctx, &chain, mk(true)).unwrap();
    let layout = full.layout().unwrap();
    let [w, h] = layout.level_size(4).unwrap();
    let frames = chain.topology().face_count() as u64 * 40;
    // Only the finest level's image, 4 bytes a texel.
    assert_eq!(
        lean.uploaded_bytes(),
        u64::from(w) * u64::from(h) * 4 * u64::from(layout.page_count()) + frames
    );
    assert!(full.uploaded_bytes() > lean.uploaded_bytes());
    let q = meshcolors::Query::new(0, [0.2, 0.3, 0.5], 3.0);
    let mut out = [Color::ZERO];
    assert!(matches!(
        lean.sample(Filter::Trilinear, &[q], &mut out),
        Err(Error::Unsupported(_))
    ));
}

#[test]
fn unorm_lookups_are_bit_exact_against_the_lavapipe_rule() {
    let Some(g) = gpu("unorm_lookups_are_bit_exact_against_the_lavapipe_rule") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if ctx.adapter_info().driver != "llvmpipe" {
        eprintln!(
            "skipped: the rule is lavapipe's; this is {}",
            ctx.describe()
        );
        return;
    }
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let mut rng = Rng(5);
    let qs = random_queries(&mut rng, chain.topology().face_count(), 20_000);
    for pow2 in [true, false] {
        let opts = SamplerOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
            mips: true,
            hardware: HardwareOptions {
                pow2_extent: pow2,
                ..HardwareOptions::default()
            },
        };
        let mut s = WgpuSampler::new(ctx, &chain, opts).unwrap();
        let layout = s.layout().unwrap().clone();
        let pages: Vec<_> = (0..layout.page_count())
            .map(|p| layout.atlas_texels(p).unwrap())
            .collect();
        let size = s.texture_size().unwrap();
        // The texture is the page padded to powers of two; padding texels are zero.
        let padded: Vec<Vec<Color>> = pages
            .iter()
            .map(|img| {
                let [pw, ph] = layout.page_size();
                let mut out = vec![Color::ZERO; (size[0] * size[1]) as usize];
                for y in 0..ph {
                    for x in 0..pw {
                        out[(y * size[0] + x) as usize] = img[(y * pw + x) as usize];
                    }
                }
                out
            })
            .collect();
        for filter in [Filter::Nearest, Filter::Linear] {
            let mut got = vec![Color::ZERO; qs.len()];
            s.sample(filter, &qs, &mut got).unwrap();
            let mut mismatches = 0;
            for (q, g) in qs.iter().zip(&got) {
                let f = layout.frames()[q.face as usize];
                let b = meshcolors::filter::select_levels(filter, f.max_level as u8, q.lod);
                let t = layout.texel_coord_unchecked(&f, q.bary, b.fine);
                let want = lavapipe_unorm(
                    &padded[t.page as usize],
                    size,
                    t.uv,
                    filter == Filter::Nearest,
                );
                if g.to_array().map(|v| (v * 255.0).round() as i64) != want {
                    mismatches += 1;
                }
            }
            eprintln!(
                "hardware Rgba8Unorm {} vs the lavapipe rule, pow2_extent {pow2}: {mismatches} \
             of {} differ",
                filter.name(),
                qs.len()
            );
            if pow2 {
                assert_eq!(mismatches, 0, "{filter:?}");
            } else {
                // `uv / size * size` is not exact for a size that is not a power of two: a
                // coordinate an ulp off can land on the other side of a rounding step.
                assert!(mismatches * 100 <= qs.len(), "{filter:?}: {mismatches}");
            }
        }
    }
}

#[test]
fn pow2_extent_memory_is_reported() {
    let Some(g) = gpu("pow2_extent_memory_is_reported") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    for pow2 in [false, true] {
        let opts = SamplerOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
            mips: true,
            hardware: HardwareOptions {
                pow2_extent: pow2,
                ..HardwareOptions::default()
            },
        };
        let s = WgpuSampler::new(ctx, &chain, opts).unwrap();
        let layout = s.layout().unwrap();
        let [tw, th] = s.texture_size().unwrap();
        let [pw, ph] = layout.page_size();
        let frames = u64::from(chain.topology().face_count()) * 40;
        let pages = u64::from(layout.page_count());
        // One mip (tight levels), 4 bytes a texel, plus the frame table.
        assert_eq!(
            s.allocated_bytes(),
            u64::from(tw) * u64::from(th) * 4 * pages + frames
        );
        if pow2 {
            assert!(tw.is_power_of_two() && th.is_power_of_two() && tw >= pw && th >= ph);
        } else {
            assert_eq!([tw, th], [pw, ph]);
        }
        assert!(s.uploaded_bytes() <= s.allocated_bytes());
        eprintln!(
            "pow2_extent {pow2}: page {pw}x{ph}, texture {tw}x{th}, uploaded {} B, allocated {} B",
            s.uploaded_bytes(),
            s.allocated_bytes()
        );
    }
}
