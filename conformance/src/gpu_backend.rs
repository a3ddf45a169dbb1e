//! The GPU backends in the suite, written once: a sampler entry (the exact path and the
//! hardware path per filterable format) and a render entry (the device rasterizes and filters
//! the scene itself) for any backend that implements [`GpuApi`], the little that differs
//! between `meshcolors-wgpu` and `meshcolors-vulkan` (how the device is made and named, their
//! sampler and renderer types).
//!
//! Both backends run the same WGSL (Vulkan through naga) and share
//! [`meshcolors_gpu::GpuSampler`], so they map configurations to paths the same way, are held to
//! the same tolerances ([`crate::gpu_tolerance`]) and have the same texture-unit model.

use std::sync::{Arc, Mutex, OnceLock};

use meshcolors::{
    Capabilities, Color, CoordQuery, Error, Filter, MipChain, Query, Requirements, Sampler,
    SamplerInfo, TexelFormat,
};
use meshcolors_gpu::{GpuPath, HardwareOptions, SamplerOptions};

use crate::backends::{
    RenderBackend, RenderedImage, RenderedQueries, SamplerBackend, SamplerConfig,
};
use crate::gpu_tolerance::{
    gpu_path, hardware_scene_tolerance, hardware_tolerance, render_scene_tolerance,
    render_tolerance,
};
use crate::scene::Scene;
use crate::tolerance::NamedTolerance;

/// What a GPU backend provides to the suite; [`SamplerBackend`] and (through [`GpuRenderEntry`])
/// [`RenderBackend`] are implemented once on top of it.
pub(crate) trait GpuApi: std::fmt::Debug {
    /// The backend's device.
    type Context: Clone + 'static;
    /// Its renderer.
    type Renderer;
    /// The sampler entry's name (`--backend`).
    const SAMPLER_ENTRY: &'static str;
    /// What the backend calls a hardware path's GPU texture in a configuration's detail.
    const TEXTURE_NOUN: &'static str;

    /// The process's device (created on first use), or why there is none.
    fn device() -> Result<Self::Context, String>;
    /// The device in a configuration's [`SamplerInfo::detail`] (after `on`).
    fn describe(ctx: &Self::Context) -> String;
    /// The device's name for the texture-unit model's report.
    fn device_name(ctx: &Self::Context) -> String;
    /// What a sampler with `options` would report.
    fn capabilities_for(
        ctx: &Self::Context,
        options: SamplerOptions,
    ) -> Result<Capabilities, Error>;
    /// A sampler of `chain`.
    fn sampler(
        ctx: &Self::Context,
        chain: &MipChain,
        options: SamplerOptions,
    ) -> Result<Box<dyn Sampler>, Error>;
    /// Whether the render entry can run on `ctx` (beyond having the device).
    fn render_probe(_ctx: &Self::Context) -> Result<(), String> {
        Ok(())
    }
    /// The rasterizer's sub-pixel precision, where the backend reports it.
    fn subpixel_bits(_ctx: &Self::Context) -> Option<u32> {
        None
    }
    /// A renderer of `scene` on `path` with `filter` (the backend's default when `None`) and
    /// the anisotropic mode's clamp.
    fn renderer(
        ctx: &Self::Context,
        scene: &Scene,
        path: GpuPath,
        filter: Option<Filter>,
        anisotropic: Option<u16>,
    ) -> Result<Self::Renderer, Error>;
    /// The backend's own check that the anisotropic mode with clamp `n` runs on `path`.
    fn check_anisotropic(
        ctx: &Self::Context,
        scene: &Scene,
        path: GpuPath,
        n: u16,
    ) -> Result<(), Error>;
    /// The scene's frame (its camera, [`crate::scene::BACKGROUND`]): pixels row by row.
    fn render(r: &Self::Renderer, scene: &Scene) -> Result<Vec<Color>, Error>;
    /// The exact path's per-pixel queries.
    fn render_queries(r: &Self::Renderer, scene: &Scene) -> Result<Vec<Option<Query>>, Error>;
    /// The hardware path's per-pixel 4D coordinates.
    fn render_coords(r: &Self::Renderer, scene: &Scene) -> Result<Vec<Option<CoordQuery>>, Error>;
}

/// A render entry (`<backend>-render`) of the backend `Api`.
pub(crate) trait GpuRenderEntry: std::fmt::Debug {
    /// The backend.
    type Api: GpuApi;
    /// The entry's name (`--backend`).
    const NAME: &'static str;
}

/// The device in `cell`, made by `make` on first use (one per process, shared by a backend's
/// entries), or why there is none; `backend` names it when the lock is poisoned.
pub(crate) fn cached_device<C: Clone>(
    cell: &OnceLock<Mutex<Result<C, String>>>,
    backend: &str,
    make: impl FnOnce() -> Result<C, String>,
) -> Result<C, String> {
    cell.get_or_init(|| Mutex::new(make()))
        .lock()
        .map_err(|_| format!("{backend} device lock poisoned"))?
        .clone()
}

/// The part of a [`GpuApi`] implementation that reads the same for both backends, whose
/// crates name their items alike (`GpuContext`, `Renderer`, `RenderOptions`,
/// `check_anisotropic`) but are different types: expanded inside `impl GpuApi for ...` with
/// the backend's crate and its sampler type. The module that expands it defines
/// `exact_render_options(&GpuContext) -> RenderOptions`: the default options with a color
/// target that keeps every `f32` bit on the device.
macro_rules! same_api {
    ($backend:ident, $sampler:ident) => {
        type Context = $backend::GpuContext;
        type Renderer = $backend::Renderer;

        fn capabilities_for(
            ctx: &Self::Context,
            options: meshcolors_gpu::SamplerOptions,
        ) -> Result<meshcolors::Capabilities, meshcolors::Error> {
            $backend::$sampler::capabilities_for(ctx, options)
        }

        fn sampler(
            ctx: &Self::Context,
            chain: &meshcolors::MipChain,
            options: meshcolors_gpu::SamplerOptions,
        ) -> Result<Box<dyn meshcolors::Sampler>, meshcolors::Error> {
            Ok(Box::new($backend::$sampler::new(ctx, chain, options)?))
        }

        fn renderer(
            ctx: &Self::Context,
            scene: &crate::scene::Scene,
            path: meshcolors_gpu::GpuPath,
            filter: Option<meshcolors::Filter>,
            anisotropic: Option<u16>,
        ) -> Result<Self::Renderer, meshcolors::Error> {
            // The backend module's options whose target keeps every f32 bit on `ctx`.
            let d = exact_render_options(ctx);
            let options = $backend::RenderOptions {
                path,
                filter: filter.unwrap_or(d.filter),
                mips: scene.requirements.mips,
                anisotropic,
                ..d
            };
            $backend::Renderer::new(ctx, &scene.chain, &scene.mesh.positions, options)
        }

        fn check_anisotropic(
            ctx: &Self::Context,
            scene: &crate::scene::Scene,
            path: meshcolors_gpu::GpuPath,
            n: u16,
        ) -> Result<(), meshcolors::Error> {
            let probe = $backend::RenderOptions {
                path,
                mips: scene.requirements.mips,
                anisotropic: Some(n),
                ..$backend::RenderOptions::default()
            };
            $backend::check_anisotropic(ctx, &probe)
        }

        fn render(
            r: &Self::Renderer,
            scene: &crate::scene::Scene,
        ) -> Result<Vec<meshcolors::Color>, meshcolors::Error> {
            let c = &scene.camera;
            let bg = crate::scene::BACKGROUND;
            Ok(
                r.render_offscreen(c.width, c.height, c.view_proj_f32(), bg)?
                    .pixels,
            )
        }

        fn render_queries(
            r: &Self::Renderer,
            scene: &crate::scene::Scene,
        ) -> Result<Vec<Option<meshcolors::Query>>, meshcolors::Error> {
            let c = &scene.camera;
            Ok(
                r.render_queries_offscreen(c.width, c.height, c.view_proj_f32())?
                    .pixels,
            )
        }

        fn render_coords(
            r: &Self::Renderer,
            scene: &crate::scene::Scene,
        ) -> Result<Vec<Option<meshcolors::CoordQuery>>, meshcolors::Error> {
            let c = &scene.camera;
            Ok(
                r.render_coords_offscreen(c.width, c.height, c.view_proj_f32())?
                    .pixels,
            )
        }
    };
}
pub(crate) use same_api;

fn paths() -> Vec<GpuPath> {
    let mut v = vec![GpuPath::Exact];
    v.extend(TexelFormat::ALL.map(GpuPath::Hardware));
    v
}

/// Every path the device offers, as configurations of the entry `backend`.
fn configs_for<A: GpuApi>(backend: &str) -> Vec<SamplerConfig> {
    let Ok(ctx) = A::device() else {
        return Vec::new();
    };
    paths()
        .into_iter()
        .filter_map(|path| {
            let options = SamplerOptions {
                path,
                ..SamplerOptions::default()
            };
            // A format the device cannot filter is not offered (and says why in the log).
            let caps = match A::capabilities_for(&ctx, options) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{backend}: {path:?} unavailable: {e}");
                    return None;
                }
            };
            let what = match path {
                GpuPath::Exact => "f32 storage buffers".to_string(),
                GpuPath::Hardware(f) => format!("{f} {}, default layout", A::TEXTURE_NOUN),
            };
            Some(SamplerConfig {
                info: SamplerInfo {
                    backend: backend.into(),
                    path: path.path(),
                    format: path.format(),
                    detail: format!("{what} on {}", A::describe(&ctx)),
                },
                capabilities: caps,
            })
        })
        .collect()
}

/// The texture-unit model of `config`'s hardware path on this device: the layout the
/// backends build by default, and the filtering rule calibrated through the device's sampler
/// (the render entry samples with the same texture unit).
fn hardware_model<A: GpuApi>(
    config: &SamplerConfig,
) -> Option<crate::model_reference::ModelReference> {
    // The layout `build` uses (the default); the rule is calibrated on the device.
    let hw = HardwareOptions::default();
    let ctx = A::device().ok()?;
    let format = config.info.format?;
    let mut sample = |chain: &MipChain, filter: Filter, qs: &[Query], out: &mut [Color]| {
        let options = SamplerOptions {
            path: GpuPath::Hardware(format),
            mips: true,
            hardware: hw,
        };
        A::sampler(&ctx, chain, options)?.sample(filter, qs, out)
    };
    crate::model_reference::for_gpu(
        config,
        hw.packing,
        hw.placement,
        hw.unorm,
        &A::device_name(&ctx),
        &mut sample,
    )
}

/// The sampler entry: a compute dispatch over the suite's per-pixel queries.
impl<A: GpuApi> SamplerBackend for A {
    fn name(&self) -> &'static str {
        A::SAMPLER_ENTRY
    }

    fn probe(&self) -> Result<(), String> {
        A::device().map(|_| ())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        configs_for::<A>(A::SAMPLER_ENTRY)
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        let ctx = A::device().map_err(Error::Backend)?;
        let options = SamplerOptions {
            path: gpu_path(config, A::SAMPLER_ENTRY)?,
            // A scene that never minifies gets no mip data.
            mips: requirements.mips,
            ..SamplerOptions::default()
        };
        A::sampler(&ctx, chain, options)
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
        hardware_model::<A>(config)
    }
}

/// The render entry: the scene drawn by the backend's renderer into an offscreen `f32` target
/// with a depth buffer.
impl<E: GpuRenderEntry> RenderBackend for E {
    fn name(&self) -> &'static str {
        E::NAME
    }

    fn probe(&self) -> Result<(), String> {
        E::Api::render_probe(&E::Api::device()?)
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        configs_for::<E::Api>(E::NAME)
    }

    fn render(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error> {
        let ctx = E::Api::device().map_err(Error::Backend)?;
        let path = gpu_path(config, E::NAME)?;
        let r = E::Api::renderer(&ctx, scene, path, Some(filter), None)?;
        Ok(RenderedImage {
            width: scene.camera.width,
            height: scene.camera.height,
            pixels: E::Api::render(&r, scene)?,
        })
    }

    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        render_tolerance(config, filter)
    }

    /// The hardware path's anisotropic mode and trilinear, measured
    /// ([`crate::anisotropic::gpu_methods`]); the exact path has none, nor a device without
    /// anisotropic filtering (the reason is the backend's own check).
    fn anisotropic(
        &self,
        config: &SamplerConfig,
        scene: &Scene,
        options: &meshcolors::anisotropic::AnisotropicOptions,
    ) -> Result<Vec<crate::anisotropic::Method>, String> {
        let path = gpu_path(config, E::NAME).map_err(|e| e.to_string())?;
        if path == GpuPath::Exact {
            return Err(crate::anisotropic::NO_GPU_EXACT.into());
        }
        let ctx = E::Api::device()?;
        let n = options.max_anisotropy().floor() as u16;
        E::Api::check_anisotropic(&ctx, scene, path, n).map_err(|e| e.to_string())?;
        let render: crate::anisotropic::RenderFn = std::rc::Rc::new(move |scene, anisotropic| {
            let ctx = E::Api::device().map_err(Error::Backend)?;
            let r = E::Api::renderer(&ctx, scene, path, None, anisotropic)?;
            let t = std::time::Instant::now();
            let pixels = E::Api::render(&r, scene)?;
            Ok((pixels, t.elapsed().as_secs_f64()))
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

    /// The exact path's queries, the hardware path's 4D coordinates with the device's model.
    fn render_queries(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Option<Result<RenderedQueries, Error>> {
        let path = gpu_path(config, E::NAME).ok()?;
        let model = match path {
            GpuPath::Exact => None,
            GpuPath::Hardware(_) => Some(hardware_model::<E::Api>(config)?),
        };
        Some((|| {
            let ctx = E::Api::device().map_err(Error::Backend)?;
            let r = E::Api::renderer(&ctx, scene, path, Some(filter), None)?;
            Ok(match model {
                None => RenderedQueries::Exact(E::Api::render_queries(&r, scene)?),
                Some(model) => RenderedQueries::Hardware {
                    coords: E::Api::render_coords(&r, scene)?,
                    model,
                },
            })
        })())
    }

    fn subpixel_bits(&self) -> Option<u32> {
        E::Api::device()
            .ok()
            .and_then(|ctx| E::Api::subpixel_bits(&ctx))
    }
}
