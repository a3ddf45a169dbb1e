//! The texture-unit calibration (`meshcolors_cpu::texture_unit::calibrate`) on the device:
//! every format finds a modelled rule with the device's bits on every probe, and on the two
//! devices whose rule has been read from their source and measured, it is that rule.

mod common;

use common::gpu;
use meshcolors::{Color, Filter, LayoutOptions, MipChain, Query, Sampler, TexelFormat};
use meshcolors_cpu::WeightRule;
use meshcolors_cpu::texture_unit::calibrate::{calibrate, probe_chain};
use meshcolors_wgpu::{GpuContext, GpuPath, HardwareOptions, SamplerOptions, WgpuSampler};

/// The rule documented for a device this project has measured (see `WeightRule`'s variants),
/// `None` for any other. Only the test's expectation: the model itself always comes from the
/// calibration.
fn documented_rule(ctx: &GpuContext) -> Option<WeightRule> {
    let info = ctx.adapter_info();
    // lavapipe reports its driver; llvmpipe behind GL (the same sampler code) only its name.
    if info.driver == "llvmpipe" || info.name.starts_with("llvmpipe") {
        Some(WeightRule::Lavapipe)
    } else if info.name.contains("SwiftShader") {
        Some(WeightRule::SwiftShader)
    } else {
        None
    }
}

#[test]
fn calibration_finds_the_devices_rule_on_every_format() {
    let test = "calibration_finds_the_devices_rule_on_every_format";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let documented = documented_rule(ctx);
    let mut failures = Vec::new();
    for format in TexelFormat::ALL {
        if let Err(e) = meshcolors_wgpu::check_filterable(ctx, format) {
            eprintln!("skipped format {format}: {e}");
            continue;
        }
        let options = SamplerOptions {
            path: GpuPath::Hardware(format),
            mips: true,
            hardware: HardwareOptions {
                pow2_extent: true,
                ..HardwareOptions::default()
            },
        };
        let hw = options.hardware;
        let layout = LayoutOptions {
            packing: hw.packing,
            placement: hw.placement,
            format,
            unorm: hw.unorm,
            max_dimension: ctx.limits().max_texture_dimension_2d,
        };
        // What the device reports (none on GL: the default, as the backends use).
        let reported = WgpuSampler::new(ctx, &probe_chain().unwrap(), options)
            .unwrap()
            .capabilities()
            .precision
            .unwrap_or_default();
        let mut device = |chain: &MipChain, f: Filter, q: &[Query], out: &mut [Color]| {
            WgpuSampler::new(ctx, chain, options)?.sample(f, q, out)
        };
        let c = calibrate(layout, reported, &mut device).unwrap();
        eprintln!(
            "calibration {format} on {}: {}",
            ctx.describe(),
            c.describe()
        );
        if !c.matched {
            failures.push(format!("{format}: {}", c.describe()));
        } else if let Some(rule) = documented
            && c.config.weights != rule
        {
            failures.push(format!(
                "{format}: found {}, documented {}",
                c.config.weights.name(),
                rule.name()
            ));
        }
    }
    assert!(failures.is_empty(), "on {}: {failures:#?}", ctx.describe());
}
