//! The texture-unit model a GPU test compares a hardware-path sampler with, calibrated on the
//! device (both GPU backends' tests).

use meshcolors::{Color, Error, Filter, FilterPrecision, LayoutOptions, MipChain, Query};
use meshcolors::{Sampler, TexelFormat};
use meshcolors_cpu::TextureUnitConfig;
use meshcolors_cpu::texture_unit::calibrate::calibrate;
use meshcolors_gpu::{GpuPath, HardwareOptions, SamplerOptions};

/// The CPU texture-unit model of a hardware-path sampler built with `format` and `hw` on a
/// device whose textures reach `max_dimension`: the layout it builds, and the filter rule
/// calibrated on the device through `sampler` (`meshcolors_cpu::texture_unit::calibrate`,
/// starting from `reported`, the precision the sampler reports, or the default where it
/// reports none, as GL), never a default. Calibrated with power-of-two extents: the rule
/// belongs to the device, while the extra rounding of a non-power-of-two extent
/// (`uv / size * size`) is not modelled (the `pow2_extent` tests measure it). Panics (fails
/// the test) when no modelled rule has the device's bits on every probe; `device` names it.
pub fn calibrated_config<'a>(
    device: &str,
    max_dimension: u32,
    format: TexelFormat,
    hw: HardwareOptions,
    reported: Option<FilterPrecision>,
    mut sampler: impl FnMut(&MipChain, SamplerOptions) -> Result<Box<dyn Sampler + 'a>, Error>,
) -> TextureUnitConfig {
    let layout = LayoutOptions {
        packing: hw.packing,
        placement: hw.placement,
        format,
        unorm: hw.unorm,
        max_dimension,
    };
    let mut run = |chain: &MipChain, f: Filter, q: &[Query], out: &mut [Color]| {
        let options = SamplerOptions {
            path: GpuPath::Hardware(format),
            mips: true,
            hardware: HardwareOptions {
                pow2_extent: true,
                ..hw
            },
        };
        sampler(chain, options)?.sample(f, q, out)
    };
    let c = calibrate(layout, reported.unwrap_or_default(), &mut run)
        .unwrap_or_else(|e| panic!("calibration on {device}: {e}"));
    assert!(c.matched, "{format:?} on {device}: {}", c.describe());
    c.config
}
