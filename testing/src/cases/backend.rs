//! What a GPU backend gives the shared cases: a few facts about its device written by hand
//! ([`DeviceFacts`]), and its sampler and renderer mapped onto the cases' vocabulary by
//! [`crate::gpu_backend!`] (both GPU backends' crates have the same shape, so that mapping is
//! written once).

use meshcolors::{Capabilities, Error, MipChain, Sampler, TexelFormat};
use meshcolors_cpu::TextureUnitConfig;
use meshcolors_gpu::{GpuPath, HardwareOptions, SamplerOptions};

use super::model::calibrated_config;

/// The facts of a backend's device the cases need, written by hand per backend.
pub trait DeviceFacts {
    /// The device, in words.
    fn describe(&self) -> String;
    /// The largest 2D texture dimension.
    fn max_texture_dimension(&self) -> u32;
    /// Whether the device is lavapipe, where the hardware path must equal the model bit for bit.
    fn is_lavapipe(&self) -> bool;
    /// Why the device cannot run the render cases (they read `Rgba32Float` renders back), or
    /// `None`.
    fn render_unsupported(&self) -> Option<String>;
}

/// A backend's sampler under the cases ([`crate::gpu_backend!`] writes it).
pub trait SamplerBackend: DeviceFacts {
    /// A sampler of `chain` built with `options`.
    fn sampler<'a>(
        &'a self,
        chain: &MipChain,
        options: SamplerOptions,
    ) -> Result<Box<dyn Sampler + 'a>, Error>;
    /// What a sampler built with `options` can do on the device.
    fn capabilities_for(&self, options: SamplerOptions) -> Result<Capabilities, Error>;
    /// `Ok` when the device filters `format` (else the reason to skip it).
    fn check_filterable(&self, format: TexelFormat) -> Result<(), Error>;

    /// The texture-unit model of the hardware path with `format` and `hw`, calibrated on the
    /// device through its sampler, starting from the precision the sampler reports
    /// ([`calibrated_config`]).
    fn model_config(&self, format: TexelFormat, hw: HardwareOptions) -> TextureUnitConfig {
        let options = SamplerOptions {
            path: GpuPath::Hardware(format),
            hardware: hw,
            ..SamplerOptions::default()
        };
        let reported = self
            .capabilities_for(options)
            .unwrap_or_else(|e| panic!("{format} on {}: {e}", self.describe()))
            .precision;
        calibrated_config(
            &self.describe(),
            self.max_texture_dimension(),
            format,
            hw,
            reported,
            |chain, options| self.sampler(chain, options),
        )
    }
}

/// Implements [`SamplerBackend`] and [`super::render::SceneRenderer`] for `$ty` (a tuple
/// struct whose field 0 is the backend's `&GpuContext`, with [`DeviceFacts`] written by hand)
/// through the backend crate `$k`: its sampler type `$sampler`, `Renderer`, `RenderOptions`,
/// `check_filterable` and `check_anisotropic`, which both GPU backends shape alike. `$ty` also
/// has, written by hand, `fn exact_options(&self) -> $k::RenderOptions`: the options the
/// render cases start from, whose color target keeps every `f32` bit on the device.
#[macro_export]
macro_rules! gpu_backend {
    ($ty:ident, $k:ident, $sampler:ident) => {
        impl $crate::cases::backend::SamplerBackend for $ty<'_> {
            fn sampler<'a>(
                &'a self,
                chain: &meshcolors::MipChain,
                options: $k::SamplerOptions,
            ) -> Result<Box<dyn meshcolors::Sampler + 'a>, meshcolors::Error> {
                Ok(Box::new($k::$sampler::new(self.0, chain, options)?))
            }
            fn capabilities_for(
                &self,
                options: $k::SamplerOptions,
            ) -> Result<meshcolors::Capabilities, meshcolors::Error> {
                $k::$sampler::capabilities_for(self.0, options)
            }
            fn check_filterable(
                &self,
                format: meshcolors::TexelFormat,
            ) -> Result<(), meshcolors::Error> {
                $k::check_filterable(self.0, format)
            }
        }

        $crate::scene_renderer!($ty, $k);
    };
}
