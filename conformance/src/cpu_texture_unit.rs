//! The CPU model of the hardware path ([`meshcolors_cpu::texture_unit`]): the seed's 2D
//! layout filtered by a model of texture hardware, one backend per (UNORM strategy, trilinear
//! mode), each with one configuration per texel format it applies to. Its tolerances are the
//! error bounds of the model, checked against what `layout_report` measured (numbers below).
//!
//! # Why the tolerances are this wide
//! The hardware path is not the exact filter: inside a cell not cut by a diagonal, texture
//! hardware interpolates the four texels *bilinearly*, where the exact filter splits the cell
//! into two triangles. The difference is `u v (c0 + c3 - c1 - c2)` in the lower triangle and
//! `(1-u)(1-v)(c0 + c3 - c1 - c2)` in the upper, at most a quarter of the cell's mixed second
//! difference: for colors in `[0, 1]` at most `2 / 4 = 0.5`. That is a property of the method
//! (the speed-for-accuracy trade of the seed), so the tolerance holds it and the quantisation
//! of each format on top; the report logs the measured error of every run so that a scene
//! with smooth colors shows how far below the bound it stays. Measured with
//! `cargo run --release -p meshcolors-cpu --example layout_report` (icosphere, 1280 faces,
//! R = 16, 60 000 random queries): linear max error against the gold 0.058 (smooth colors)
//! and 0.42 (independent noise per sample) on `Rgba32Float`; 8-bit quantisation adds up to
//! 0.008 with scale-bias; clamping corrections adds seams up to 0.18.
//!
//! Nearest on the layout picks the nearest texel *centre* (square cells), the exact filter the
//! largest barycentric weight of the sub-triangle (triangular cells); the two disagree on 1/6
//! of every cell's area, where the error is a whole color step. The tolerance counts pixels:
//! up to 20% of a 256 x 256 frame may differ, the rest must match within quantisation.

use std::sync::Arc;

use meshcolors::{
    Error, Filter, LayoutOptions, MipChain, Path, Requirements, Sampler, SamplerInfo, TexelFormat,
    UnormStrategy,
};
use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler, TrilinearMode};

use crate::backends::{SamplerBackend, SamplerConfig};
use crate::tolerance::{NamedTolerance, Tolerance};

/// One backend: a UNORM strategy and a trilinear mode.
#[derive(Debug, Clone, Copy)]
pub struct CpuTextureUnit {
    name: &'static str,
    unorm: UnormStrategy,
    mode: TrilinearMode,
}

/// Every configuration, as backends: `cpu-texunit[-adjust|-scalebias][-1x]`. The plain
/// backends also carry the float formats (the strategy does not apply to them).
pub fn backends() -> Vec<CpuTextureUnit> {
    let mut v = Vec::new();
    for (mode, names) in [
        (
            TrilinearMode::TwoLookups,
            ["cpu-texunit", "cpu-texunit-adjust", "cpu-texunit-scalebias"],
        ),
        (
            TrilinearMode::SingleLookup,
            [
                "cpu-texunit-1x",
                "cpu-texunit-adjust-1x",
                "cpu-texunit-scalebias-1x",
            ],
        ),
    ] {
        for (unorm, name) in UnormStrategy::ALL.into_iter().zip(names) {
            v.push(CpuTextureUnit { name, unorm, mode });
        }
    }
    v
}

impl CpuTextureUnit {
    fn unit_configs(&self) -> Vec<TextureUnitConfig> {
        let formats: &[TexelFormat] = if self.unorm == UnormStrategy::Clamp {
            &TexelFormat::ALL
        } else {
            &[TexelFormat::Rgba8Unorm]
        };
        formats
            .iter()
            .map(|&format| TextureUnitConfig {
                layout: LayoutOptions {
                    format,
                    unorm: self.unorm,
                    ..LayoutOptions::default()
                },
                trilinear: self.mode,
                ..TextureUnitConfig::default()
            })
            .collect()
    }

    fn find(&self, config: &SamplerConfig) -> Result<TextureUnitConfig, Error> {
        self.unit_configs()
            .into_iter()
            .find(|c| c.name() == config.info.detail)
            .ok_or_else(|| Error::Unsupported(format!("no configuration {}", config.info.detail)))
    }
}

/// Quantisation allowance of a configuration, on top of the model's bound, for colors in
/// `[0, 1]`: what a texel's rounding and the result's rounding can add.
fn quantisation(c: &TextureUnitConfig) -> f32 {
    match (c.layout.format, c.layout.unorm) {
        // f32 texels; the coordinate's rounding (half an ulp of at most 16384 texels, times a
        // color step of at most 2 per texel) bounds the rest.
        (TexelFormat::Rgba32Float, _) => 2.0e-3,
        // Half an f16 ulp of values below 2 (2^-11), texels and corrections.
        (TexelFormat::Rgba16Float, _) => 2.0e-3,
        // Half a quantum per texel and half for the 8-bit result.
        (TexelFormat::Rgba8Unorm, UnormStrategy::Clamp | UnormStrategy::Adjust) => 1.0 / 255.0,
        // The same, decoded by a scale of at most 3 (corrections of [0, 1] colors lie in
        // [-1, 2]), plus the widening margin of 4 quanta.
        (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => 3.1 / 255.0 * 1.02,
    }
}

impl SamplerBackend for CpuTextureUnit {
    fn name(&self) -> &'static str {
        self.name
    }

    fn probe(&self) -> Result<(), String> {
        Ok(())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        self.unit_configs()
            .iter()
            .map(|c| SamplerConfig {
                info: SamplerInfo {
                    backend: self.name.into(),
                    path: Path::Hardware,
                    format: Some(c.layout.format),
                    detail: c.name(),
                },
                capabilities: TextureUnitSampler::capabilities_for(c),
            })
            .collect()
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        _requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        Ok(Box::new(TextureUnitSampler::new(
            chain,
            self.find(config)?,
        )?))
    }

    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        let Ok(c) = self.find(config) else {
            return NamedTolerance {
                name: "unknown configuration",
                tolerance: Tolerance::EXACT,
            };
        };
        let q = quantisation(&c);
        match filter {
            Filter::Nearest => NamedTolerance {
                name: "hardware nearest: square cells, 1/6 of each cell differs (20% of 256x256)",
                tolerance: Tolerance::new(q, 256 * 256 / 5),
            },
            _ if c.layout.format == TexelFormat::Rgba8Unorm
                && c.layout.unorm == UnormStrategy::Adjust =>
            {
                // Adjusting moves a sample inside the face by up to the whole range: only the
                // trivial bound of colors in [0, 1] holds (measured 0.77 on noise colors).
                NamedTolerance {
                    name: "adjusted samples (colors in [0, 1])",
                    tolerance: Tolerance::new(1.0 + q, 0),
                }
            }
            _ => NamedTolerance {
                name: "bilinear cells: |c0 + c3 - c1 - c2| / 4 <= 0.5 for colors in [0, 1]",
                tolerance: Tolerance::new(0.5 + q, 0),
            },
        }
    }
}
