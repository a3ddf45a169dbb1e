//! The Vulkan backend (`meshcolors-vulkan`) in the suite, behind the `vulkan` feature: a
//! sampler entry (`vulkan`: the software path and the hardware path per filterable format) and
//! a render entry (`vulkan-render`: the device rasterizes and filters the scene itself).
//!
//! One device per process, created on first use and shared by both entries (the suite runs
//! backends one after the other). No loader or no device: both entries are listed as
//! unavailable with the reason and how to get a software Vulkan device.
//!
//! The shaders are the wgpu backend's WGSL, translated by naga: on the same device the two
//! backends run the same SPIR-V-equivalent code, so they are held to the same tolerances.

use std::sync::{Arc, Mutex, OnceLock};

use meshcolors::{
    Color, Error, Filter, MipChain, Query, Requirements, Sampler, SamplerInfo, TexelFormat,
};
use meshcolors_vulkan::{
    GpuContext, GpuPath, HeadlessOptions, RenderOptions, Renderer, SamplerOptions, VulkanSampler,
};

use crate::backends::{
    RenderBackend, RenderedImage, RenderedQueries, SamplerBackend, SamplerConfig,
};
use crate::gpu_tolerance::{
    gpu_path, hardware_scene_tolerance, hardware_tolerance, render_scene_tolerance,
    render_tolerance,
};
use crate::scene::{BACKGROUND, Scene};
use crate::tolerance::NamedTolerance;

static DEVICE: OnceLock<Mutex<Result<GpuContext, String>>> = OnceLock::new();

fn device() -> Result<GpuContext, String> {
    let m = DEVICE.get_or_init(|| {
        Mutex::new(
            GpuContext::headless(&HeadlessOptions::default())
                .map_err(|e| {
                    format!("{e} (lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1`)")
                })
                .and_then(|ctx| crate::expect_adapter(&ctx.info().name).map(|()| ctx)),
        )
    });
    m.lock()
        .map_err(|_| "Vulkan device lock poisoned".to_string())?
        .clone()
}

fn paths() -> Vec<GpuPath> {
    let mut v = vec![GpuPath::Exact];
    v.extend(TexelFormat::ALL.map(GpuPath::Hardware));
    v
}

fn configs_for(backend: &str) -> Vec<SamplerConfig> {
    let Ok(ctx) = device() else {
        return Vec::new();
    };
    let dev = ctx.info();
    paths()
        .into_iter()
        .filter_map(|path| {
            let options = SamplerOptions {
                path,
                ..SamplerOptions::default()
            };
            // A format the device cannot filter is not offered (and says why in the log).
            let caps = match VulkanSampler::capabilities_for(&ctx, options) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{backend}: {path:?} unavailable: {e}");
                    return None;
                }
            };
            let what = match path {
                GpuPath::Exact => "f32 storage buffers".to_string(),
                GpuPath::Hardware(f) => format!("{f} image, default layout"),
            };
            Some(SamplerConfig {
                info: SamplerInfo {
                    backend: backend.into(),
                    path: path.path(),
                    format: path.format(),
                    detail: format!("{what} on {} (Vulkan {})", dev.name, dev.api_version),
                },
                capabilities: caps,
            })
        })
        .collect()
}

/// The `vulkan` sampler entry: a compute dispatch over the suite's per-pixel queries.
#[derive(Debug, Clone, Copy)]
pub struct VulkanSamplers;

impl SamplerBackend for VulkanSamplers {
    fn name(&self) -> &'static str {
        "vulkan"
    }

    fn probe(&self) -> Result<(), String> {
        device().map(|_| ())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        configs_for(self.name())
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        let ctx = device().map_err(Error::Backend)?;
        let options = SamplerOptions {
            path: gpu_path(config, self.name())?,
            // A scene that never minifies gets no mip data.
            mips: requirements.mips,
            ..SamplerOptions::default()
        };
        Ok(Box::new(VulkanSampler::new(&ctx, chain, options)?))
    }

    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        hardware_tolerance(config, filter)
    }

    fn scene_tolerance(
        &self,
        config: &SamplerConfig,
        filter: Filter,
        scene: &Scene,
    ) -> NamedTolerance {
        hardware_scene_tolerance(config, filter, scene)
    }

    fn model_reference(
        &self,
        config: &SamplerConfig,
    ) -> Option<crate::model_reference::ModelReference> {
        hardware_model(config)
    }
}

/// The texture-unit model of `config`'s hardware path on this device: the layout the
/// backends build by default, and the filtering rule calibrated through the device's sampler
/// (the render entry samples with the same texture unit).
fn hardware_model(config: &SamplerConfig) -> Option<crate::model_reference::ModelReference> {
    // The layout `build` uses (the default); the rule is calibrated on the device.
    let hw = meshcolors_vulkan::HardwareOptions::default();
    let ctx = device().ok()?;
    let format = config.info.format?;
    let mut sample = |chain: &MipChain, filter: Filter, qs: &[Query], out: &mut [Color]| {
        let options = SamplerOptions {
            path: GpuPath::Hardware(format),
            mips: true,
            hardware: hw,
        };
        VulkanSampler::new(&ctx, chain, options)?.sample(filter, qs, out)
    };
    crate::model_reference::for_gpu(
        config,
        hw.packing,
        hw.placement,
        hw.unorm,
        &ctx.info().name,
        &mut sample,
    )
}

/// The `vulkan-render` entry: the scene drawn by [`Renderer`] into an offscreen
/// `R32G32B32A32_SFLOAT` target with a `D32_SFLOAT` depth buffer.
#[derive(Debug, Clone, Copy)]
pub struct VulkanRender;

impl RenderBackend for VulkanRender {
    fn name(&self) -> &'static str {
        "vulkan-render"
    }

    fn probe(&self) -> Result<(), String> {
        device().map(|_| ())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        configs_for(self.name())
    }

    fn render(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error> {
        let ctx = device().map_err(Error::Backend)?;
        let options = RenderOptions {
            path: gpu_path(config, self.name())?,
            filter,
            mips: scene.requirements.mips,
            ..RenderOptions::default()
        };
        let r = Renderer::new(&ctx, &scene.chain, &scene.mesh.positions, options)?;
        let img = r.render_offscreen(
            scene.camera.width,
            scene.camera.height,
            scene.camera.view_proj_f32(),
            BACKGROUND,
        )?;
        Ok(RenderedImage {
            width: img.width,
            height: img.height,
            pixels: img.pixels,
        })
    }

    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        render_tolerance(config, filter)
    }

    /// The hardware path's anisotropic mode ([`RenderOptions::anisotropic`]) and trilinear,
    /// measured ([`crate::anisotropic::gpu_methods`]); the software path has none, nor a
    /// device without anisotropic filtering (the reason is the backend's own check).
    fn anisotropic(
        &self,
        config: &SamplerConfig,
        scene: &Scene,
        options: &meshcolors::anisotropic::AnisotropicOptions,
    ) -> Result<Vec<crate::anisotropic::Method>, String> {
        let path = gpu_path(config, self.name()).map_err(|e| e.to_string())?;
        if path == GpuPath::Exact {
            return Err(crate::anisotropic::NO_GPU_EXACT.into());
        }
        let ctx = device()?;
        let n = options.max_anisotropy().floor() as u16;
        let probe = RenderOptions {
            path,
            mips: scene.requirements.mips,
            anisotropic: Some(n),
            ..RenderOptions::default()
        };
        meshcolors_vulkan::check_anisotropic(&ctx, &probe).map_err(|e| e.to_string())?;
        let render: crate::anisotropic::RenderFn = std::rc::Rc::new(move |scene, anisotropic| {
            let ctx = device().map_err(Error::Backend)?;
            let options = RenderOptions {
                path,
                mips: scene.requirements.mips,
                anisotropic,
                ..RenderOptions::default()
            };
            let r = Renderer::new(&ctx, &scene.chain, &scene.mesh.positions, options)?;
            let t = std::time::Instant::now();
            let img = r.render_offscreen(
                scene.camera.width,
                scene.camera.height,
                scene.camera.view_proj_f32(),
                BACKGROUND,
            )?;
            Ok((img.pixels, t.elapsed().as_secs_f64()))
        });
        Ok(crate::anisotropic::gpu_methods(options, render))
    }

    fn scene_tolerance(
        &self,
        config: &SamplerConfig,
        filter: Filter,
        scene: &Scene,
    ) -> NamedTolerance {
        render_scene_tolerance(config, filter, scene)
    }

    fn subpixel_bits(&self) -> Option<u32> {
        device()
            .ok()
            .map(|ctx| ctx.limits().sub_pixel_precision_bits)
    }

    /// The exact path's queries ([`Renderer::render_queries_offscreen`]), the hardware path's
    /// 4D coordinates ([`Renderer::render_coords_offscreen`]) with the device's model.
    fn render_queries(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Option<Result<RenderedQueries, Error>> {
        let path = gpu_path(config, self.name()).ok()?;
        let model = match path {
            GpuPath::Exact => None,
            GpuPath::Hardware(_) => Some(hardware_model(config)?),
        };
        Some((|| {
            let ctx = device().map_err(Error::Backend)?;
            let options = RenderOptions {
                path,
                filter,
                mips: scene.requirements.mips,
                ..RenderOptions::default()
            };
            let r = Renderer::new(&ctx, &scene.chain, &scene.mesh.positions, options)?;
            let (w, h, vp) = (
                scene.camera.width,
                scene.camera.height,
                scene.camera.view_proj_f32(),
            );
            Ok(match model {
                None => RenderedQueries::Exact(r.render_queries_offscreen(w, h, vp)?.pixels),
                Some(model) => RenderedQueries::Hardware {
                    coords: r.render_coords_offscreen(w, h, vp)?.pixels,
                    model,
                },
            })
        })())
    }
}
