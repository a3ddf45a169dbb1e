//! The wgpu backend (`meshcolors-wgpu`) in the suite, behind the `wgpu` feature: a sampler
//! entry (`wgpu`: the software path and the hardware path per filterable format) and a render
//! entry (`wgpu-render`: the GPU rasterizes and filters the scene itself, software path and
//! hardware path per format).
//!
//! One device per process, created on first use and shared by both entries (the suite runs
//! backends one after the other). No adapter: both entries are listed as unavailable with the
//! reason and how to get a software Vulkan device.

use std::sync::{Arc, Mutex, OnceLock};

use meshcolors::{Error, Filter, MipChain, Path, Requirements, Sampler, SamplerInfo, TexelFormat};
use meshcolors_wgpu::{
    GpuContext, GpuPath, HeadlessOptions, RenderOptions, Renderer, SamplerOptions, WgpuSampler,
};

use crate::backends::{EXACT_F32, RenderBackend, RenderedImage, SamplerBackend, SamplerConfig};
use crate::scene::{BACKGROUND, Scene};
use crate::tolerance::{NamedTolerance, Tolerance};

static DEVICE: OnceLock<Mutex<Result<GpuContext, String>>> = OnceLock::new();

fn device() -> Result<GpuContext, String> {
    let m = DEVICE.get_or_init(|| {
        Mutex::new(
            // The backend's error already says how to get lavapipe.
            GpuContext::headless(&HeadlessOptions::default()).map_err(|e| e.to_string()),
        )
    });
    m.lock()
        .map_err(|_| "wgpu device lock poisoned".to_string())?
        .clone()
}

fn paths() -> Vec<GpuPath> {
    let mut v = vec![GpuPath::Software];
    v.extend(TexelFormat::ALL.map(GpuPath::Hardware));
    v
}

fn configs_for(backend: &str) -> Vec<SamplerConfig> {
    let Ok(ctx) = device() else {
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
            let caps = match WgpuSampler::capabilities_for(&ctx, options) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{backend}: {path:?} unavailable: {e}");
                    return None;
                }
            };
            Some(SamplerConfig {
                info: SamplerInfo {
                    backend: backend.into(),
                    path: path.path(),
                    format: path.format(),
                    detail: format!("{} on {}", path_name(path), ctx.describe()),
                },
                capabilities: caps,
            })
        })
        .collect()
}

fn path_name(path: GpuPath) -> String {
    match path {
        GpuPath::Software => "f32 storage buffers".into(),
        GpuPath::Hardware(f) => format!("{f} texture, default layout"),
    }
}

fn gpu_path(config: &SamplerConfig) -> Result<GpuPath, Error> {
    match (config.info.path, config.info.format) {
        (Path::Exact, None) => Ok(GpuPath::Software),
        (Path::Hardware, Some(f)) => Ok(GpuPath::Hardware(f)),
        _ => Err(Error::Unsupported(format!(
            "wgpu configuration {:?}",
            config.info
        ))),
    }
}

/// Quantisation of a texel format for colors in `[0, 1]` (one step).
fn quantum(format: Option<TexelFormat>) -> f32 {
    match format {
        Some(TexelFormat::Rgba8Unorm) => 1.0 / 255.0,
        Some(TexelFormat::Rgba16Float) => 1.0 / 2048.0,
        _ => 1e-6,
    }
}

/// The hardware path against the exact gold, as for the CPU texture-unit model
/// ([`crate::cpu_texture_unit`], which this backend matches bit for bit on lavapipe, checked
/// on every sample run: [`crate::model_reference`]): inside a lattice cell the texture unit
/// filters bilinearly, not by the two-triangle rule, off by `u v (c0 + c3 - c1 - c2)`, at most
/// 1/2 for colors in `[0, 1]`; nearest picks the nearest texel centre (square cells), which
/// differs on 1/6 of every cell. Worst-case bounds of the method, not fits: the report logs
/// the measured error of every run.
fn tolerance_for(config: &SamplerConfig, filter: Filter) -> NamedTolerance {
    let q = quantum(config.info.format);
    match (config.info.path, filter) {
        (Path::Exact, _) => EXACT_F32,
        (Path::Hardware, Filter::Nearest) => NamedTolerance {
            name: "hardware nearest: square cells, 1/6 of each cell differs (20% of 256x256)",
            tolerance: Tolerance::new(q, 256 * 256 / 5),
        },
        (Path::Hardware, _) => NamedTolerance {
            name: "bilinear cells: |c0 + c3 - c1 - c2| / 4 <= 0.5 for colors in [0, 1]",
            tolerance: Tolerance::new(0.5 + q, 0),
        },
    }
}

/// The `wgpu` sampler entry: a compute pass over the suite's per-pixel queries.
#[derive(Debug, Clone, Copy)]
pub struct WgpuSamplers;

impl SamplerBackend for WgpuSamplers {
    fn name(&self) -> &'static str {
        "wgpu"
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
            path: gpu_path(config)?,
            // A scene that never minifies gets no mip data.
            mips: requirements.mips,
            ..SamplerOptions::default()
        };
        Ok(Box::new(WgpuSampler::new(&ctx, chain, options)?))
    }

    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        tolerance_for(config, filter)
    }

    fn model_reference(
        &self,
        config: &SamplerConfig,
    ) -> Option<crate::model_reference::ModelReference> {
        // The layout `build` uses (the default), and whether the device is lavapipe, whose
        // filter rule the model implements.
        let hw = meshcolors_wgpu::HardwareOptions::default();
        let lavapipe = device().is_ok_and(|ctx| ctx.adapter_info().driver == "llvmpipe");
        crate::model_reference::for_gpu(config, hw.packing, hw.placement, hw.unorm, lavapipe)
    }
}

/// The GPU rasterizes with its own rules and interpolates barycentrics in `f32`,
/// perspective-correct, and takes the lod from `dpdxFine`/`dpdyFine`: the rule of the suite's
/// rasterizer ([`crate::raster::Derivatives::QuadFine`], attribute planes from unsnapped
/// positions as here), so the two differ by `f32` interpolation only: about 1e-6 of a face
/// times the color gradient `2 R max|c|`, and a level-boundary tie where that moves the lod
/// across one. Measured on lavapipe (llvmpipe), 256 x 256, outside silhouettes, nearest /
/// linear / trilinear: max error 0 / 3.1e-4 / 3.1e-4 on `hdr-plane` (R = 16, |c| <= 8),
/// 0 / 1.8e-5 / 1.6e-5 on `icosphere-mixed`, at most 2.1e-6 on the triangles; no pixel over
/// 1e-3 (before the suite used the same rule: up to 913 pixels over it, errors up to 2.0).
/// Allowance: 5e-4 (1.6x the measured 3.1e-4), and 16 pixels (0.025% of the frame) for lod
/// ties, where none was measured.
const RENDER_EXACT: NamedTolerance = NamedTolerance {
    name: "GPU rasterizer: f32 perspective interpolation, dpdxFine lod as the suite",
    tolerance: Tolerance::new(5e-4, 16),
};

/// The `wgpu-render` entry: the scene drawn by [`Renderer`] into an offscreen `Rgba32Float`
/// target with a depth buffer.
#[derive(Debug, Clone, Copy)]
pub struct WgpuRender;

impl RenderBackend for WgpuRender {
    fn name(&self) -> &'static str {
        "wgpu-render"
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
            path: gpu_path(config)?,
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
        match config.info.path {
            Path::Exact => RENDER_EXACT,
            Path::Hardware => tolerance_for(config, filter),
        }
    }
}
