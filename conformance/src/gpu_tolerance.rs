//! What the two GPU backends (`wgpu`, `vulkan`) share in the suite: they run the same WGSL
//! (the Vulkan backend translates it with naga), so they map configurations to paths the same
//! way and are held to the same tolerances.

use meshcolors::{Error, Filter, Path, TexelFormat};
use meshcolors_gpu::GpuPath;

use crate::backends::{EXACT_F32, SamplerConfig};
use crate::tolerance::{NamedTolerance, Tolerance};

/// The GPU path of a registry configuration of `backend`.
pub(crate) fn gpu_path(config: &SamplerConfig, backend: &str) -> Result<GpuPath, Error> {
    match (config.info.path, config.info.format) {
        (Path::Exact, None) => Ok(GpuPath::Exact),
        (Path::Hardware, Some(f)) => Ok(GpuPath::Hardware(f)),
        _ => Err(Error::Unsupported(format!(
            "{backend} configuration {:?}",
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
/// ([`crate::cpu_texture_unit`], which both backends match bit for bit on lavapipe, checked
/// on every sample run: [`crate::model_reference`]): inside a lattice cell the texture unit
/// filters bilinearly, not by the two-triangle rule, off by `u v (c0 + c3 - c1 - c2)`, at most
/// 1/2 for colors in `[0, 1]`; nearest picks the nearest texel centre (square cells), which
/// differs on 1/6 of every cell. Worst-case bounds of the method, not fits: the report logs
/// the measured error of every run.
pub(crate) fn hardware_tolerance(config: &SamplerConfig, filter: Filter) -> NamedTolerance {
    let q = quantum(config.info.format);
    match (config.info.path, filter) {
        (Path::Exact, _) => EXACT_F32,
        (Path::Hardware, Filter::Nearest) => NamedTolerance {
            name: "hardware nearest: square cells, 1/6 of each cell differs (20% of the pixels)",
            tolerance: Tolerance::share(q, 0.2),
        },
        (Path::Hardware, _) => NamedTolerance {
            name: "bilinear cells: |c0 + c3 - c1 - c2| / 4 <= 0.5 for colors in [0, 1]",
            tolerance: Tolerance::new(0.5 + q, 0),
        },
    }
}

/// The GPU rasterizes with its own rules and interpolates barycentrics in `f32`,
/// perspective-correct, and takes the lod from `dpdxFine`/`dpdyFine`: the rule of the suite's
/// rasterizer ([`crate::raster::Derivatives::QuadFine`], attribute planes from unsnapped
/// positions as here), so the two differ by `f32` interpolation only: about 1e-6 of a face
/// times the color gradient `2 R max|c|`, and a level-boundary tie where that moves the lod
/// across one. Measured on lavapipe (llvmpipe), 256 x 256, outside silhouettes, nearest /
/// linear / trilinear, the same for `wgpu-render` and `vulkan-render`: max error 0 / 3.1e-4 /
/// 3.1e-4 on `hdr-plane` (R = 16, |c| <= 8), 0 / 1.8e-5 / 1.6e-5 on `icosphere-mixed`, at most
/// 2.1e-6 on the triangles; no pixel over 1e-3 (before the suite used the same rule: up to 913
/// pixels over it, errors up to 2.0). Allowance: 5e-4 (1.6x the measured 3.1e-4), and 16
/// pixels (0.025% of the frame) for lod ties, where none was measured.
const RENDER_EXACT: NamedTolerance = NamedTolerance {
    name: "GPU rasterizer: f32 perspective interpolation, dpdxFine lod as the suite",
    tolerance: Tolerance::new(5e-4, 16),
};

/// A GPU renderer's image against the suite's: [`RENDER_EXACT`] on the exact path, the
/// sampler's method bounds on the hardware path.
pub(crate) fn render_tolerance(config: &SamplerConfig, filter: Filter) -> NamedTolerance {
    match config.info.path {
        Path::Exact => RENDER_EXACT,
        Path::Hardware => hardware_tolerance(config, filter),
    }
}

/// [`hardware_tolerance`] on `scene`: linear and trilinear on the hardware path are held to
/// [`crate::tolerance::bilinear_cells`] of the scene's colors (the backends' default layout
/// clamps `Rgba8Unorm` corrections), with the format's quantum.
pub(crate) fn hardware_scene_tolerance(
    config: &SamplerConfig,
    filter: Filter,
    scene: &crate::Scene,
) -> NamedTolerance {
    if config.info.path != Path::Hardware || filter == Filter::Nearest {
        return hardware_tolerance(config, filter);
    }
    let unorm = config.info.format == Some(TexelFormat::Rgba8Unorm);
    // A filtered UNORM result: three 8-bit steps (texel rounding, result roundings, 8-bit
    // weights; see `cpu_texture_unit::filtered_quantisation`).
    let q = if unorm {
        3.0 / 255.0
    } else {
        quantum(config.info.format)
    };
    crate::tolerance::bilinear_cells(&scene.hardware_bounds(), unorm, q)
}

/// [`render_tolerance`] on `scene`: the hardware path's linear and trilinear renders are held
/// to [`hardware_scene_tolerance`] plus [`RENDER_EXACT`] (the rasterizers' interpolation
/// difference, with its pixel allowance for lod ties).
pub(crate) fn render_scene_tolerance(
    config: &SamplerConfig,
    filter: Filter,
    scene: &crate::Scene,
) -> NamedTolerance {
    if config.info.path != Path::Hardware || filter == Filter::Nearest {
        return render_tolerance(config, filter);
    }
    let t = hardware_scene_tolerance(config, filter, scene);
    NamedTolerance {
        name: "this scene's bilinear cells (derived from its colors), quantisation, and the \
               rasterizers' f32 interpolation",
        tolerance: t.tolerance + RENDER_EXACT.tolerance,
    }
}
