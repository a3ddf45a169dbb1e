//! The hardware path on a real device against the CPU texture-unit model
//! (`meshcolors_cpu::TextureUnitSampler`), per format, filter and layout.

mod common;

use common::{Rng, gpu, grid_mesh, model_config, random_queries};
use meshcolors::{
    Color, Error, Filter, LevelPlacement, Packing, Sampler, TexelFormat, UnormStrategy,
};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_wgpu::{GpuContext, GpuPath, HardwareOptions, SamplerOptions, WgpuSampler};

/// Largest difference to the CPU model (`WeightRule::Lavapipe`) allowed, in color units.
///
/// On lavapipe the model is lavapipe's measured rule, so every format is bit-equal
/// (measured: 0 of 20 000 lookups differ per format, filter and layout; see
/// `meshcolors_cpu::WeightRule::Lavapipe`). On any other device the rule is not expected to
/// hold: one 8-bit step of a different rounding order (times the scale-bias scale, at most
/// ~3 here), a neighbouring texel for nearest within a rounding step of a texel edge, and
/// a few ulps on float formats.
fn tolerance(lavapipe: bool, f: TexelFormat, filter: Filter) -> f32 {
    match (lavapipe, f, filter) {
        (true, _, _) => 0.0,
        (false, TexelFormat::Rgba8Unorm, Filter::Nearest) => 1.0,
        (false, TexelFormat::Rgba8Unorm, _) => 3.0 / 255.0 + 1e-6,
        (false, _, _) => 1e-6,
    }
}

struct Measured {
    /// Largest difference.
    max: f32,
    /// Results whose bits differ.
    differing: usize,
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
    // Reported on Vulkan; GL reports none (the calibration finds it either way).
    let _precision = gpu_s.capabilities().precision;
    let mut cpu_s = TextureUnitSampler::new(chain, model_config(ctx, format, hw)).unwrap();
    let mut a = vec![Color::ZERO; qs.len()];
    let mut b = vec![Color::ZERO; qs.len()];
    gpu_s.sample(filter, qs, &mut a).unwrap();
    cpu_s.sample(filter, qs, &mut b).unwrap();
    let mut m = Measured {
        max: 0.0,
        differing: 0,
    };
    for (x, y) in a.iter().zip(&b) {
        if x.to_array().map(f32::to_bits) != y.to_array().map(f32::to_bits) {
            m.differing += 1;
        }
        m.max = m.max.max((*x - *y).abs().max_element());
    }
    m
}

/// Every layout the backend offers: each packing and placement (clamp), and the other UNORM
/// strategies on the default layout.
fn layouts() -> Vec<HardwareOptions> {
    let mut v = Vec::new();
    for packing in Packing::ALL {
        for placement in LevelPlacement::ALL {
            v.push(HardwareOptions {
                packing,
                placement,
                unorm: UnormStrategy::Clamp,
                pow2_extent: true,
            });
        }
    }
    for unorm in [UnormStrategy::Adjust, UnormStrategy::ScaleBias] {
        v.push(HardwareOptions {
            unorm,
            ..HardwareOptions::default()
        });
    }
    v
}

#[test]
fn hardware_path_matches_the_cpu_texture_unit_model_per_format() {
    let Some(g) = gpu("hardware_path_matches_the_cpu_texture_unit_model_per_format") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let lavapipe = ctx.adapter_info().driver == "llvmpipe";
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let mut rng = Rng(11);
    let qs = random_queries(&mut rng, chain.topology().face_count(), 20_000);
    let mut failures = Vec::new();
    for format in TexelFormat::ALL {
        if let Err(e) = meshcolors_wgpu::check_filterable(ctx, format) {
            eprintln!("skipped format {format}: {e}");
            continue;
        }
        for hw in layouts() {
            if hw.unorm != UnormStrategy::Clamp && format != TexelFormat::Rgba8Unorm {
                continue;
            }
            for filter in Filter::ALL {
                let m = compare(ctx, &chain, format, hw, filter, &qs);
                eprintln!(
                    "hardware {format} {}/{}/{} {}: max |gpu - model| = {:e}, {} of {} not \
                     bit-identical",
                    hw.packing.name(),
                    hw.placement.name(),
                    hw.unorm.name(),
                    filter.name(),
                    m.max,
                    m.differing,
                    qs.len(),
                );
                let tol = tolerance(lavapipe, format, filter);
                if m.max > tol || (tol == 0.0 && m.differing > 0) {
                    failures.push(format!(
                        "{format} {hw:?} {filter:?}: max {}, {} differ",
                        m.max, m.differing
                    ));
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

/// The power-of-two extent is what makes the model bit-exact: without it the unit's
/// `uv / size * size` round trip moves some coordinates by an ulp across a rounding step.
#[test]
fn pow2_extent_is_needed_for_bit_exact_unorm_lookups() {
    let Some(g) = gpu("pow2_extent_is_needed_for_bit_exact_unorm_lookups") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let mut rng = Rng(5);
    let qs = random_queries(&mut rng, chain.topology().face_count(), 20_000);
    for pow2 in [true, false] {
        let hw = HardwareOptions {
            pow2_extent: pow2,
            ..HardwareOptions::default()
        };
        let size = WgpuSampler::new(
            ctx,
            &chain,
            SamplerOptions {
                path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
                mips: true,
                hardware: hw,
            },
        )
        .unwrap()
        .texture_size()
        .unwrap();
        for filter in [Filter::Nearest, Filter::Linear] {
            let m = compare(ctx, &chain, TexelFormat::Rgba8Unorm, hw, filter, &qs);
            eprintln!(
                "hardware Rgba8Unorm {} vs the model, pow2_extent {pow2} (texture {}x{}): {} \
                 of {} differ, max {:e}",
                filter.name(),
                size[0],
                size[1],
                m.differing,
                qs.len(),
                m.max
            );
            if pow2 {
                assert_eq!(m.differing, 0, "{filter:?}");
            } else {
                // The `uv / size * size` round trip moves a coordinate by an ulp, which matters
                // only within an ulp of a texel edge or a weight step: the queries that
                // `random_queries` puts on exact grid points (vertices, edges, lattice points:
                // 3 of every 10) can sit there, a random point with odds of about 2^-20. So at
                // most 3/10 of the queries may differ (measured: 0.6% on lavapipe, 1.6% of
                // nearest lookups on SwiftShader).
                assert!(
                    m.differing * 10 <= qs.len() * 3,
                    "{filter:?}: {}",
                    m.differing
                );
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
