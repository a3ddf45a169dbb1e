//! The hardware path (the core 2D layout in a 2D array image, linear `VkSampler`) on a real
//! device, against the CPU model of the texture unit (`meshcolors_cpu::TextureUnitSampler`)
//! configured with the device's own precision, and against the exact filter.

mod common;
#[path = "common/scene.rs"]
mod scene;

use common::with_context;
use meshcolors::layout::{LevelPlacement, Packing, UnormStrategy};
use meshcolors::{Color, Error, Filter, MipChain, Query, Sampler, TexelFormat};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_vulkan::{
    GpuContext, GpuPath, HardwareOptions, SamplerOptions, VulkanSampler, filterable_formats,
};
use scene::{Rng, colored_sphere};

fn queries(chain: &MipChain, n: usize, seed: u64) -> Vec<Query> {
    let faces = chain.topology().face_count();
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|k| {
            let face = (rng.next_u64() % u64::from(faces)) as u32;
            let (a, b) = (rng.f32(), rng.f32());
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            let bary = match k % 6 {
                0 => [1.0 - a, a, 0.0],
                1 => [0.5, 0.25, 0.25],
                _ => [1.0 - a - b, a, b],
            };
            Query::new(face, bary, rng.f32() * 7.0 - 1.0)
        })
        .collect()
}

/// Declared tolerance against the CPU texture-unit model (`WeightRule::Lavapipe`). On
/// lavapipe the model is lavapipe's measured rule: every result is bit-equal (measured: all
/// 6 000 lookups, every format, filter and layout). Elsewhere that rule is not expected to
/// hold: float formats may order the bilinear `f32` operations differently (a few ulps), and
/// `Rgba8Unorm` may round the fixed-point sum differently, one step (1/255), times the scale
/// of a scale-bias encoding.
fn tolerance(lavapipe: bool, format: TexelFormat, unorm: UnormStrategy) -> f32 {
    match (lavapipe, format, unorm) {
        (true, _, _) => 0.0,
        (false, TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => 3.0 / 255.0 + 1e-6,
        (false, TexelFormat::Rgba8Unorm, _) => 1.0 / 255.0 + 1e-6,
        (false, _, _) => 1e-6,
    }
}

fn compare(
    ctx: &GpuContext,
    chain: &MipChain,
    format: TexelFormat,
    hw: HardwareOptions,
    qs: &[Query],
) -> Result<(), Error> {
    let mut gpu = VulkanSampler::new(
        ctx,
        chain,
        SamplerOptions {
            path: GpuPath::Hardware(format),
            mips: true,
            hardware: hw,
        },
    )?;
    let caps = gpu.capabilities().clone();
    assert_eq!(caps.precision, Some(ctx.precision()));
    assert_eq!(caps.formats, vec![format]);
    let config = common::model_config(ctx, format, hw);
    let mut model = TextureUnitSampler::new(chain, config)?;
    let lavapipe = ctx.info().name.starts_with("llvmpipe");
    let tol = tolerance(lavapipe, format, hw.unorm);
    for f in Filter::ALL {
        let mut a = vec![Color::ZERO; qs.len()];
        let mut b = vec![Color::ZERO; qs.len()];
        gpu.sample(f, qs, &mut a)?;
        model.sample(f, qs, &mut b)?;
        let mut max = 0.0f32;
        let mut over = 0;
        let mut equal = 0;
        let mut close = 0;
        let mut max_exact = 0.0f32;
        for ((x, y), q) in a.iter().zip(&b).zip(qs) {
            let d = (*x - *y).abs().max_element();
            max = max.max(d);
            over += usize::from(d > tol);
            equal += usize::from(x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
            close += usize::from(d <= 1e-6);
            let e = meshcolors::filter::sample(chain, f, q)?;
            max_exact = max_exact.max((*x - e).abs().max_element());
        }
        eprintln!(
            "{}: {format} {}/{}/{} {}: vs CPU texture-unit model max {max:e}, bit-equal {equal}/{n}, within 1e-6 {close}/{n}, over {tol:e}: {over}; vs exact max {max_exact:e}",
            gpu.info().detail.split(" on ").next().unwrap_or(""),
            hw.packing.name(),
            hw.placement.name(),
            hw.unorm.name(),
            f.name(),
            n = qs.len()
        );
        assert_eq!(over, 0, "{format} {} {}", hw.placement.name(), f.name());
        if lavapipe {
            assert_eq!(equal, qs.len(), "{format} {hw:?} {}: bit-equal", f.name());
        }
    }
    Ok(())
}

#[test]
fn hardware_path_matches_the_texture_unit_model() {
    with_context("hardware_path_matches_the_texture_unit_model", |ctx| {
        let (_, _, mc) = colored_sphere(1, &[2, 4, 8, 16]).unwrap();
        let chain = MipChain::build(&mc);
        let qs = queries(&chain, 6000, 11);
        let formats = filterable_formats(ctx);
        eprintln!("filterable formats: {formats:?}");
        assert!(!formats.is_empty());
        for &format in &formats {
            for packing in Packing::ALL {
                for placement in LevelPlacement::ALL {
                    let hw = HardwareOptions {
                        packing,
                        placement,
                        ..HardwareOptions::default()
                    };
                    compare(ctx, &chain, format, hw, &qs).unwrap();
                }
            }
        }
        if formats.contains(&TexelFormat::Rgba8Unorm) {
            for unorm in [UnormStrategy::Adjust, UnormStrategy::ScaleBias] {
                let hw = HardwareOptions {
                    unorm,
                    packing: Packing::Block,
                    ..HardwareOptions::default()
                };
                compare(ctx, &chain, TexelFormat::Rgba8Unorm, hw, &qs).unwrap();
            }
        }
    });
}

#[test]
fn unfilterable_formats_and_oversized_layouts_are_typed() {
    with_context(
        "unfilterable_formats_and_oversized_layouts_are_typed",
        |ctx| {
            let (_, _, mc) = colored_sphere(0, &[4]).unwrap();
            let chain = MipChain::build(&mc);
            for f in TexelFormat::ALL {
                let r = VulkanSampler::new(
                    ctx,
                    &chain,
                    SamplerOptions {
                        path: GpuPath::Hardware(f),
                        ..SamplerOptions::default()
                    },
                );
                match meshcolors_vulkan::check_filterable(ctx, f) {
                    Ok(()) => assert!(r.is_ok(), "{f}: {:?}", r.err()),
                    Err(e) => {
                        assert!(matches!(e, Error::Unsupported(_)));
                        assert!(matches!(r, Err(Error::Unsupported(_))));
                    }
                }
            }
            // The largest resolution is what the layout fits in the device's largest image, and a
            // scene above it is refused by the capability check (building one would take gigabytes).
            let s = VulkanSampler::new(
                ctx,
                &chain,
                SamplerOptions {
                    path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
                    ..SamplerOptions::default()
                },
            )
            .unwrap();
            let caps = s.capabilities();
            let hw = HardwareOptions::default();
            let max = ctx.limits().max_image_dimension2_d;
            let k = meshcolors::layout::max_fitting_level(hw.packing, hw.placement, max).unwrap();
            assert_eq!(caps.max_resolution.log2(), k);
            assert_eq!(caps.max_texture_dimension, Some(max));
            eprintln!(
                "maxImageDimension2D {max}: largest resolution {}",
                caps.max_resolution.get()
            );
            if k < meshcolors::Resolution::MAX_LOG2 {
                let req = meshcolors::Requirements {
                    filters: meshcolors::FilterSet::ALL,
                    mips: true,
                    max_resolution: meshcolors::Resolution::from_log2(k + 1).unwrap(),
                    faces: 1,
                    values: meshcolors::Requirements::LDR,
                };
                assert!(matches!(caps.check(&req), Err(Error::Unsupported(_))));
            }
            // UNORM cannot hold HDR values.
            assert!(!caps.hdr);
        },
    );
}
