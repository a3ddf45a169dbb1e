//! The second reference of a GPU hardware-path run: the CPU texture-unit model
//! ([`meshcolors_cpu::TextureUnitSampler`]) built with the GPU's own configuration (texel
//! format, UNORM strategy, packing, placement, device texture limit, and the
//! `subTexelPrecisionBits`/`mipmapPrecisionBits` the device reports).
//!
//! The gold diff of a hardware run measures what the user trades for speed (bilinear cells,
//! 8-bit texels); its tolerance has to hold that trade (`max_diff` above 0.37), so it catches
//! little. The model diff measures whether the GPU filtered the layout the way the model
//! says a texture unit does, and its tolerance is tight: on lavapipe, whose rule the model
//! implements ([`WeightRule::Lavapipe`]), it is zero on every format.
//!
//! Only sample runs get it: a render run rasterizes on the GPU, so its barycentrics and lods
//! are not the suite's queries and a bit-level comparison does not apply.

use meshcolors::{Filter, LayoutOptions, LevelPlacement, Packing, TexelFormat, UnormStrategy};
use meshcolors_cpu::{TextureUnitConfig, TrilinearMode, WeightRule};

use crate::backends::SamplerConfig;
use crate::tolerance::{NamedTolerance, Tolerance};

/// The model a hardware-path configuration is diffed against, and how close it must be.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelReference {
    /// The model's configuration.
    pub config: TextureUnitConfig,
    /// Whether the device is lavapipe, whose rule the model implements.
    pub lavapipe: bool,
}

impl ModelReference {
    /// The limit of the GPU's difference from the model with `filter`: [`LAVAPIPE_RULE`] on
    /// lavapipe, else [`UNMEASURED_FLOAT`] or [`unmeasured`].
    pub fn tolerance(&self, filter: Filter) -> NamedTolerance {
        match (
            self.lavapipe,
            self.config.layout.format,
            self.config.layout.unorm,
        ) {
            (true, _, _) => LAVAPIPE_RULE,
            (false, TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => unmeasured(filter, 3.1),
            (false, TexelFormat::Rgba8Unorm, _) => unmeasured(filter, 1.0),
            (false, _, _) => UNMEASURED_FLOAT,
        }
    }
}

/// The model of a GPU's hardware-path configuration `config` laid out with `packing`,
/// `placement` and `unorm` (what the backend uses). `lavapipe`: the device is lavapipe, whose
/// filter rule the model implements, so the limit is bit-exactness; any other device gets
/// [`unmeasured`] limits. `None` unless `config` is a hardware path with a texel format.
///
/// The weight rule is [`WeightRule::Lavapipe`] on every device: it is the only measured one.
pub fn for_gpu(
    config: &SamplerConfig,
    packing: Packing,
    placement: LevelPlacement,
    unorm: UnormStrategy,
    lavapipe: bool,
) -> Option<ModelReference> {
    if config.info.path != meshcolors::Path::Hardware {
        return None;
    }
    let format = config.info.format?;
    let caps = &config.capabilities;
    let model = TextureUnitConfig {
        layout: LayoutOptions {
            packing,
            placement,
            format,
            unorm,
            max_dimension: caps
                .max_texture_dimension
                .unwrap_or(LayoutOptions::default().max_dimension),
        },
        // The GPU shaders blend two bilinear lookups in f32.
        trilinear: TrilinearMode::TwoLookups,
        precision: caps.precision.unwrap_or_default(),
        weights: WeightRule::Lavapipe,
    };
    Some(ModelReference {
        config: model,
        lavapipe,
    })
}

/// On lavapipe: bit-exact, every format and filter. Measured with
/// `cargo run --release -p meshcolors-conformance` on llvmpipe (LLVM 15.0.6, Mesa 22.3): all
/// 60 wgpu and Vulkan hardware sample runs (every canonical scene, `Rgba8Unorm`,
/// `Rgba16Float`, `Rgba32Float`, nearest, linear, trilinear) have the model's bits in every
/// one of their 2 001 522 pixels; the backends' tests find the same over every packing,
/// placement and UNORM strategy.
pub const LAVAPIPE_RULE: NamedTolerance = NamedTolerance {
    name: "lavapipe's measured filter rule: bit-exact",
    tolerance: Tolerance::EXACT,
};

/// Float formats on a device whose rule was not measured: the bilinear `f32` operations in
/// another order or unfused, a few ulps of values up to 16 (`4 * 2^-23 * 16 = 7.6e-6`).
pub const UNMEASURED_FLOAT: NamedTolerance = NamedTolerance {
    name: "unmeasured device: f32 lerp order (4 ulps at |c| <= 16)",
    tolerance: Tolerance::new(8.0e-6, 0),
};

/// `Rgba8Unorm` on a device whose rule was not measured: a different rounding of the
/// fixed-point sum moves a result by one 8-bit step (times `scale`, the scale-bias decode's
/// largest scale); nearest may take the neighbouring texel within a rounding step of a texel
/// edge, in at most 1% of a 256 x 256 frame.
pub fn unmeasured(filter: Filter, scale: f32) -> NamedTolerance {
    let step = scale / 255.0 + 1e-6;
    match filter {
        Filter::Nearest => NamedTolerance {
            name: "unmeasured device: one 8-bit step; nearest texel edges (1% of 256x256)",
            tolerance: Tolerance::new(step, 256 * 256 / 100),
        },
        _ => NamedTolerance {
            name: "unmeasured device: one 8-bit step of another rounding order",
            tolerance: Tolerance::new(step, 0),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshcolors::{Capabilities, FilterPrecision, FilterSet, Path, Resolution, SamplerInfo};

    fn gpu_config(path: Path, format: Option<TexelFormat>) -> SamplerConfig {
        SamplerConfig {
            info: SamplerInfo {
                backend: "gpu".into(),
                path,
                format,
                detail: String::new(),
            },
            capabilities: Capabilities {
                filters: FilterSet::ALL,
                formats: format.into_iter().collect(),
                max_resolution: Resolution::MAX,
                max_faces: 1000,
                mips: true,
                hdr: false,
                max_texture_dimension: Some(1024),
                precision: Some(FilterPrecision {
                    sub_texel_bits: 4,
                    mipmap_bits: 6,
                }),
            },
        }
    }

    #[test]
    fn the_model_takes_the_devices_configuration() {
        let c = gpu_config(Path::Hardware, Some(TexelFormat::Rgba8Unorm));
        let m = for_gpu(
            &c,
            Packing::Quad,
            LevelPlacement::Halving,
            UnormStrategy::ScaleBias,
            true,
        )
        .unwrap();
        assert_eq!(m.config.layout.max_dimension, 1024);
        assert_eq!(m.config.layout.packing, Packing::Quad);
        assert_eq!(m.config.layout.placement, LevelPlacement::Halving);
        assert_eq!(m.config.layout.unorm, UnormStrategy::ScaleBias);
        assert_eq!(m.config.precision.sub_texel_bits, 4);
        assert_eq!(m.config.precision.mipmap_bits, 6);
        assert_eq!(m.config.weights, WeightRule::Lavapipe);
        for f in Filter::ALL {
            assert_eq!(m.tolerance(f).tolerance, Tolerance::EXACT);
        }
        let other = for_gpu(
            &c,
            Packing::Quad,
            LevelPlacement::Halving,
            UnormStrategy::ScaleBias,
            false,
        )
        .unwrap();
        let t = other.tolerance(Filter::Linear).tolerance;
        assert!(
            t.max_diff > 3.0 / 255.0 && t.max_diff < 4.0 / 255.0,
            "{t:?}"
        );
        // The exact path has no model.
        assert!(
            for_gpu(
                &gpu_config(Path::Exact, None),
                Packing::Paired,
                LevelPlacement::Tight,
                UnormStrategy::Clamp,
                true
            )
            .is_none()
        );
    }

    /// A "GPU" that is the model with another weight rule: the generic single-rounding unit.
    /// Its gold diff passes (one 8-bit step is far inside the bilinear-cell allowance); the
    /// model diff must catch it. The same backend with lavapipe's rule must pass bit-exact.
    #[derive(Debug)]
    struct FakeGpu(WeightRule);

    impl FakeGpu {
        fn unit(&self) -> TextureUnitConfig {
            TextureUnitConfig {
                layout: LayoutOptions {
                    format: TexelFormat::Rgba8Unorm,
                    ..LayoutOptions::default()
                },
                weights: self.0,
                ..TextureUnitConfig::default()
            }
        }
    }

    impl crate::backends::SamplerBackend for FakeGpu {
        fn name(&self) -> &'static str {
            "fake-gpu"
        }

        fn probe(&self) -> Result<(), String> {
            Ok(())
        }

        fn configs(&self) -> Vec<SamplerConfig> {
            let c = self.unit();
            vec![SamplerConfig {
                info: SamplerInfo {
                    backend: "fake-gpu".into(),
                    path: Path::Hardware,
                    format: Some(TexelFormat::Rgba8Unorm),
                    detail: c.name(),
                },
                capabilities: meshcolors_cpu::TextureUnitSampler::capabilities_for(&c),
            }]
        }

        fn build<'a>(
            &self,
            _config: &SamplerConfig,
            chain: &'a std::sync::Arc<meshcolors::MipChain>,
            _requirements: &meshcolors::Requirements,
        ) -> Result<Box<dyn meshcolors::Sampler + 'a>, meshcolors::Error> {
            Ok(Box::new(meshcolors_cpu::TextureUnitSampler::new(
                chain,
                self.unit(),
            )?))
        }

        fn tolerance(&self, _config: &SamplerConfig, filter: Filter) -> NamedTolerance {
            match filter {
                Filter::Nearest => NamedTolerance {
                    name: "square cells",
                    tolerance: Tolerance::new(1.0 / 255.0, 256 * 256 / 5),
                },
                _ => NamedTolerance {
                    name: "bilinear cells",
                    tolerance: Tolerance::new(0.5 + 1.0 / 255.0, 0),
                },
            }
        }

        fn model_reference(&self, config: &SamplerConfig) -> Option<ModelReference> {
            let d = LayoutOptions::default();
            for_gpu(config, d.packing, d.placement, d.unorm, true)
        }
    }

    #[test]
    fn the_model_diff_catches_what_the_gold_diff_cannot() {
        let scenes = vec![crate::scene::canonical("triangle-r8-checker").unwrap()];
        let opts = crate::RunOptions::default();
        let mut reg = vec![
            crate::backends::Entry::Sampler(Box::new(FakeGpu(WeightRule::FixedPoint))),
            crate::backends::Entry::Sampler(Box::new(FakeGpu(WeightRule::Lavapipe))),
        ];
        let rep = crate::run(&scenes, &mut reg, &opts).unwrap();
        assert_eq!(rep.runs.len(), 2 * scenes[0].filters().count());
        let gold_limit =
            |r: &crate::RunRecord| r.pixels_over <= r.tolerance.tolerance.max_pixels as usize;
        for r in &rep.runs {
            assert!(gold_limit(r), "{}", r.message);
            assert!(r.model.as_deref().is_some_and(|m| m.ends_with("/lavapipe")));
            let over = r.model_pixels_over.unwrap();
            if r.detail.ends_with("/fixed-point") {
                // Linear: a different rounding moves results by one 8-bit step. Nearest:
                // rounding `u - 0.5` first lands on the other texel near texel edges.
                assert!(over > 0, "{} {}", r.filter, r.message);
                assert!(
                    !r.passed && r.message.contains("CPU texture-unit model"),
                    "{}",
                    r.message
                );
                assert!(r.model_max_abs_error.unwrap() > 0.0);
            } else {
                assert_eq!(
                    (over, r.model_pixels_differing),
                    (0, Some(0)),
                    "{}",
                    r.message
                );
                assert!(r.passed, "{}", r.message);
            }
        }
        let table = crate::report::table(&rep);
        assert!(table.contains("vs model"), "{table}");
    }
}
