//! The second reference of a GPU hardware-path run: the CPU texture-unit model
//! ([`meshcolors_cpu::TextureUnitSampler`]) built with the GPU's own layout (texel format, UNORM
//! strategy, packing, placement, device texture limit) and the filter rule *calibrated* on
//! that device ([`meshcolors_cpu::texture_unit::calibrate`]): probes sampled through the
//! backend itself, matched against every modelled rule. Never a default, never a device name.
//!
//! The gold diff of a hardware run measures what the user trades for speed (bilinear cells,
//! 8-bit texels); its tolerance has to hold that trade (`max_diff` above 0.37), so it catches
//! little. The model diff measures whether the GPU filtered the layout the way the model
//! says a texture unit does, and its tolerance is tight: zero, with the rule the calibration
//! found to have the device's bits on every probe (lavapipe and llvmpipe GL:
//! [`meshcolors_cpu::WeightRule::Lavapipe`]; SwiftShader: [`meshcolors_cpu::WeightRule::SwiftShader`]).
//! A device no modelled rule matches fails every model diff, naming the closest rule.
//!
//! Sample runs are diffed against the model at the suite's queries. A render run rasterizes on
//! the GPU, so its sample points are not the suite's: its hardware-path renders read back each
//! fragment's own 4D coordinate and lod instead, and the model filters those
//! ([`crate::raster_split::split_hardware`]), bit for bit as well.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use meshcolors::{Filter, LayoutOptions, LevelPlacement, Packing, UnormStrategy};
use meshcolors_cpu::TextureUnitConfig;
pub use meshcolors_cpu::texture_unit::calibrate::DeviceSampling;
use meshcolors_cpu::texture_unit::calibrate::{Calibration, calibrate};

use crate::backends::SamplerConfig;
use crate::tolerance::{NamedTolerance, Tolerance};

/// The model a hardware-path configuration is diffed against, and how close it must be.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelReference {
    /// The model's configuration: the device's layout and its calibrated rule.
    pub config: TextureUnitConfig,
    /// What the calibration found, or why it failed (then every model diff fails with it).
    pub calibration: Result<Calibration, String>,
}

impl ModelReference {
    /// The limit of the GPU's difference from the model: [`CALIBRATED_RULE`], bit-exact. A
    /// calibration that found no rule with the device's bits fails every model diff instead
    /// (the runner does not build the model), because any looser limit would have to come
    /// from the device's own output and would excuse a fault in the hardware path.
    pub fn tolerance(&self, _filter: Filter) -> NamedTolerance {
        CALIBRATED_RULE
    }

    /// The model's name in reports: its configuration, and `uncalibrated` when no rule
    /// matched the device.
    pub fn name(&self) -> String {
        match &self.calibration {
            Ok(c) if c.matched => self.config.name(),
            Ok(_) => format!("{} (no rule matched)", self.config.name()),
            Err(_) => format!("{} (calibration failed)", self.config.name()),
        }
    }
}

/// Calibrations done in this process, by backend, device and layout: probing a device once.
type CalibrationCache = HashMap<(String, String, LayoutOptions), Result<Calibration, String>>;
static CALIBRATIONS: OnceLock<Mutex<CalibrationCache>> = OnceLock::new();

/// The model of a GPU's hardware-path configuration `config` laid out with `packing`,
/// `placement` and `unorm` (what the backend uses), with the rule calibrated on `device`
/// (`device_name` keys the cache; `device` samples through the backend). `None` unless
/// `config` is a hardware path with a texel format.
pub fn for_gpu(
    config: &SamplerConfig,
    packing: Packing,
    placement: LevelPlacement,
    unorm: UnormStrategy,
    device_name: &str,
    device: &mut DeviceSampling<'_>,
) -> Option<ModelReference> {
    if config.info.path != meshcolors::Path::Hardware {
        return None;
    }
    let format = config.info.format?;
    let caps = &config.capabilities;
    let layout = LayoutOptions {
        packing,
        placement,
        format,
        unorm,
        max_dimension: caps
            .max_texture_dimension
            .unwrap_or(LayoutOptions::default().max_dimension),
    };
    // The precision the device reports is only the first candidate; GL reports none.
    let reported = caps.precision.unwrap_or_default();
    let key = (config.info.backend.clone(), device_name.to_string(), layout);
    let cache = CALIBRATIONS.get_or_init(|| Mutex::new(HashMap::new()));
    let known = cache.lock().ok().and_then(|c| c.get(&key).cloned());
    let calibration = known.unwrap_or_else(|| {
        let c = calibrate(layout, reported, device).map_err(|e| e.to_string());
        if let Ok(mut m) = cache.lock() {
            m.insert(key, c.clone());
        }
        c
    });
    let config = match &calibration {
        Ok(c) => c.config,
        // Reported as failed; the model is never used then.
        Err(_) => meshcolors_cpu::texture_unit::calibrate::candidates(layout, reported)[0],
    };
    Some(ModelReference {
        config,
        calibration,
    })
}

/// Every probe of the calibration had the device's bits: the model is the device's rule, so
/// the limit is bit-exactness. Measured: lavapipe (Vulkan, Mesa 22.3.6) and llvmpipe through
/// wgpu's GL backend calibrate to lavapipe's rule on every format, and then every pixel of
/// every hardware sample run has the model's bits.
pub const CALIBRATED_RULE: NamedTolerance = NamedTolerance {
    name: "the device's calibrated filter rule: bit-exact",
    tolerance: Tolerance::EXACT,
};

#[cfg(test)]
mod tests {
    use super::*;
    use meshcolors::{
        Capabilities, Color, Error, FilterPrecision, FilterSet, MipChain, Path, Query, Resolution,
        SamplerInfo, TexelFormat,
    };
    use meshcolors_cpu::WeightRule;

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

    /// A device that is the model under `weights` at `bits` sub-texel bits.
    fn modelled(
        layout_of: TexelFormat,
        weights: WeightRule,
        bits: u8,
    ) -> impl FnMut(&MipChain, Filter, &[Query], &mut [Color]) -> Result<(), Error> {
        move |chain, f, q, out| {
            let config = TextureUnitConfig {
                layout: LayoutOptions {
                    packing: Packing::Quad,
                    placement: LevelPlacement::Halving,
                    unorm: UnormStrategy::ScaleBias,
                    format: layout_of,
                    max_dimension: 1024,
                },
                precision: FilterPrecision {
                    sub_texel_bits: bits,
                    mipmap_bits: 6,
                },
                weights,
                ..TextureUnitConfig::default()
            };
            meshcolors::Sampler::sample(
                &mut meshcolors_cpu::TextureUnitSampler::new(chain, config)?,
                f,
                q,
                out,
            )
        }
    }

    #[test]
    fn the_model_takes_the_devices_layout_and_its_calibrated_rule() {
        let c = gpu_config(Path::Hardware, Some(TexelFormat::Rgba8Unorm));
        // The device reports 4 sub-texel bits but filters with 6 under the fixed-point rule.
        let mut dev = modelled(TexelFormat::Rgba8Unorm, WeightRule::FixedPoint, 6);
        let m = for_gpu(
            &c,
            Packing::Quad,
            LevelPlacement::Halving,
            UnormStrategy::ScaleBias,
            "test device a",
            &mut dev,
        )
        .unwrap();
        assert_eq!(m.config.layout.max_dimension, 1024);
        assert_eq!(m.config.layout.packing, Packing::Quad);
        assert_eq!(m.config.layout.placement, LevelPlacement::Halving);
        assert_eq!(m.config.layout.unorm, UnormStrategy::ScaleBias);
        assert_eq!(m.config.precision.sub_texel_bits, 6, "found, not reported");
        assert_eq!(m.config.weights, WeightRule::FixedPoint);
        assert!(m.calibration.as_ref().unwrap().matched);
        for f in Filter::ALL {
            assert_eq!(m.tolerance(f).tolerance, Tolerance::EXACT);
        }
        // The exact path has no model.
        assert!(
            for_gpu(
                &gpu_config(Path::Exact, None),
                Packing::Paired,
                LevelPlacement::Tight,
                UnormStrategy::Clamp,
                "test device a",
                &mut dev,
            )
            .is_none()
        );
    }

    #[test]
    fn a_device_no_rule_matches_is_reported_as_such() {
        let c = gpu_config(Path::Hardware, Some(TexelFormat::Rgba8Unorm));
        let mut inner = modelled(TexelFormat::Rgba8Unorm, WeightRule::Lavapipe, 4);
        // One result in 50 a last bit off.
        let mut dev = |chain: &MipChain, f: Filter, q: &[Query], out: &mut [Color]| {
            inner(chain, f, q, out)?;
            for c in out.iter_mut().step_by(50) {
                c.y = f32::from_bits(c.y.to_bits() ^ 1);
            }
            Ok(())
        };
        let m = for_gpu(
            &c,
            Packing::Quad,
            LevelPlacement::Halving,
            UnormStrategy::ScaleBias,
            "test device b",
            &mut dev,
        )
        .unwrap();
        let cal = m.calibration.clone().unwrap();
        assert!(!cal.matched && cal.mismatches > 0);
        assert!(cal.max_diff > 0.0 && cal.max_diff < 1e-6);
        assert!(m.name().ends_with("(no rule matched)"));
        // The limit stays bit-exactness: the runner fails such a model diff outright.
        assert_eq!(m.tolerance(Filter::Linear).tolerance, Tolerance::EXACT);
        // A failing device: the calibration error is kept, not replaced by a default.
        let mut broken = |_: &MipChain, _: Filter, _: &[Query], _: &mut [Color]| {
            Err(Error::Backend("device lost".into()))
        };
        let m = for_gpu(
            &c,
            Packing::Quad,
            LevelPlacement::Halving,
            UnormStrategy::ScaleBias,
            "test device c",
            &mut broken,
        )
        .unwrap();
        assert!(m.calibration.unwrap_err().contains("device lost"));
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
                    tolerance: Tolerance::share(1.0 / 255.0, 0.2),
                },
                _ => NamedTolerance {
                    name: "bilinear cells",
                    tolerance: Tolerance::new(0.5 + 1.0 / 255.0, 0),
                },
            }
        }

        fn model_reference(&self, config: &SamplerConfig) -> Option<ModelReference> {
            let d = LayoutOptions::default();
            let unit = self.unit();
            let mut sample = |chain: &MipChain, f: Filter, q: &[Query], out: &mut [Color]| {
                let mut s = meshcolors_cpu::TextureUnitSampler::new(chain, unit)?;
                meshcolors::Sampler::sample(&mut s, f, q, out)
            };
            let name = format!("fake {}", self.0.name());
            for_gpu(config, d.packing, d.placement, d.unorm, &name, &mut sample)
        }
    }

    #[test]
    fn each_fake_device_is_compared_with_its_own_calibrated_rule() {
        let scenes = vec![crate::scene::canonical("triangle-r8-checker").unwrap()];
        let opts = crate::RunOptions::default();
        let mut reg = vec![
            crate::backends::Entry::Sampler(Box::new(FakeGpu(WeightRule::FixedPoint))),
            crate::backends::Entry::Sampler(Box::new(FakeGpu(WeightRule::Lavapipe))),
        ];
        let rep = crate::run(&scenes, &mut reg, &opts).unwrap();
        assert_eq!(rep.runs.len(), 2 * scenes[0].filters().count());
        for r in &rep.runs {
            // The model is the rule the fake device follows, found by calibration (a model
            // with lavapipe's rule would differ from the fixed-point device by 8-bit steps).
            let rule = r.detail.rsplit('/').next().unwrap();
            assert!(
                r.model.as_deref().is_some_and(|m| m.ends_with(rule)),
                "{:?} for {}",
                r.model,
                r.detail
            );
            assert_eq!(
                (r.model_pixels_over, r.model_pixels_differing),
                (Some(0), Some(0)),
                "{}",
                r.message
            );
            assert!(r.passed, "{}", r.message);
        }
        let table = crate::report::table(&rep);
        assert!(table.contains("vs model"), "{table}");
    }
}
