//! `meshcolors render`: a `.meshcolors` file (or an asset, baked first) to an sRGB PNG, on the
//! CPU reference or a GPU.

use std::path::Path;

use glam::Vec3;
use meshcolors::{
    Color, Filter, FilterSet, LayoutOptions, MeshColors, MipChain, Requirements, Sampler,
    TexelFormat,
};
use meshcolors_cpu::raster;
use meshcolors_cpu::{Camera, CpuSampler, Levels, Mode, TextureUnitConfig, TextureUnitSampler};

use crate::args::{Backend, Format, PathArg, RenderArgs};
use crate::fail::{Exit, Failure};
use crate::input::{self, Kind};
use crate::output::Output;
use crate::png;
use crate::progress::Verbosity;

/// The hardware path's texel format without `--format`: filterable on every device wgpu and
/// Vulkan expose, and it holds HDR colors (up to 65504).
pub(crate) const DEFAULT_FORMAT: Format = Format::Rgba16float;

/// The background: transparent black.
pub(crate) const BACKGROUND: Color = Color::ZERO;

/// Queries per sampler call on the CPU (one progress step each).
const BATCH: usize = 1 << 16;

/// What is drawn: the colors and one position per vertex.
#[derive(Debug)]
pub(crate) struct Model {
    /// The colors.
    pub(crate) colors: MeshColors,
    /// Vertex positions, one per vertex of the colors' topology.
    pub(crate) positions: Vec<Vec3>,
}

/// One frame to draw: what every backend needs.
#[derive(Debug, Clone, Copy)]
struct Job<'a> {
    /// The colors' mip chain.
    chain: &'a MipChain,
    /// One position per vertex.
    positions: &'a [Vec3],
    /// The filtering path.
    path: RenderPath,
    /// The filter.
    filter: Filter,
    /// The camera (and image size).
    cam: &'a Camera,
    /// Progress display.
    v: Verbosity,
}

/// What a backend drew.
#[derive(Debug, Default)]
struct Frame {
    /// Linear colors, row-major from the top row.
    pixels: Vec<Color>,
    /// The device, for GPU backends.
    device: Option<String>,
}

/// Which filtering path, as the backends name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RenderPath {
    /// Exact filtering.
    Exact,
    /// The 2D layout in a texture of this format through a texture unit.
    Hardware(TexelFormat),
}

impl RenderPath {
    /// For messages.
    fn describe(self) -> String {
        match self {
            RenderPath::Exact => "exact".into(),
            RenderPath::Hardware(f) => format!("hardware {}", f.name()),
        }
    }
}

/// Runs `render`.
pub(crate) fn run(a: &RenderArgs, v: Verbosity) -> Result<(), Failure> {
    let path = match (a.path, a.format) {
        (PathArg::Exact, Some(_)) => {
            return Err(Failure::usage(
                "--format",
                "selects the hardware path's texel format: use it with --path hardware",
            ));
        }
        (PathArg::Exact, None) => RenderPath::Exact,
        (PathArg::Hardware, f) => RenderPath::Hardware(f.unwrap_or(DEFAULT_FORMAT).texel()),
    };
    // Before any work: a backend compiled out fails at once.
    backend_available(a.backend)?;
    let (w, h) = a.size;
    check_image_memory(w, h)?;
    let out = Output::create(&a.output, &[&a.input])?;
    let model = load_model(&a.input, &a.access, v)?;
    let (lo, hi) = crate::camera::bounds(&model.positions);
    let cam = crate::camera::camera(lo, hi, a.eye, a.target, a.fov, w, h)?;
    let chain = MipChain::try_build(&model.colors).map_err(|e| Failure::input(&a.input, e))?;
    check_range(&model.colors, path)?;
    let filter = a.filter.filter();
    let job = Job {
        chain: &chain,
        positions: &model.positions,
        path,
        filter,
        cam: &cam,
        v,
    };
    let frame = match a.backend {
        Backend::Cpu => {
            // Coarser levels are read whenever the model is minified, whatever the filter.
            let req =
                Requirements::for_colors(&model.colors, FilterSet::of(&[filter])).with_mips(true);
            Frame {
                pixels: render_cpu(&a.input, &job, &req)?,
                device: None,
            }
        }
        Backend::Wgpu => gpu::wgpu(&job)?,
        Backend::Vulkan => gpu::vulkan(&job)?,
    };
    let covered = frame.pixels.iter().filter(|c| **c != BACKGROUND).count();
    png::write_linear(out, w, h, &frame.pixels)?;
    v.note(format!(
        "wrote {}: {w}x{h}, {} {} {}{}, {} faces, {covered} pixels not background",
        a.output.display(),
        a.backend.name(),
        path.describe(),
        filter.name(),
        frame.device.map(|d| format!(" on {d}")).unwrap_or_default(),
        model.colors.topology().face_count(),
    ));
    Ok(())
}

/// Bytes a pixel takes at most while rendering on the CPU: its fragment in the G-buffer, its
/// query, the query's pixel index, the sampled color, the image's color and the PNG's bytes.
const PIXEL_BYTES: u64 = (std::mem::size_of::<Option<raster::Fragment>>()
    + std::mem::size_of::<meshcolors::Query>()
    + std::mem::size_of::<u32>()
    + 2 * std::mem::size_of::<Color>()
    + 4) as u64;

/// Fails (exit 2) when a `width x height` image would need more memory than the default
/// [`Limits`](meshcolors::Limits) allow (checked before allocating, as the library does).
fn check_image_memory(width: u32, height: u32) -> Result<(), Failure> {
    meshcolors::Limits::DEFAULT
        .check(
            "render memory (bytes)",
            u64::from(width) * u64::from(height),
            PIXEL_BYTES,
        )
        .map_err(|e| Failure::usage("--size", e))
}

/// Fails (exit 3) when `backend` was compiled out.
fn backend_available(backend: Backend) -> Result<(), Failure> {
    let compiled = match backend {
        Backend::Cpu => true,
        Backend::Wgpu => cfg!(feature = "wgpu"),
        Backend::Vulkan => cfg!(feature = "vulkan"),
    };
    if compiled {
        return Ok(());
    }
    let name = backend.name();
    Err(Failure::new(
        Exit::Backend,
        name,
        format!(
            "this meshcolors was built without the `{name}` feature \
             (reinstall with `cargo install --path cli --features {name}`)"
        ),
    ))
}

/// The colors and positions of `path`: a `.meshcolors` file with positions, or an asset
/// baked with the default options.
pub(crate) fn load_model(
    path: &Path,
    access: &crate::args::AccessArgs,
    v: Verbosity,
) -> Result<Model, Failure> {
    match input::sniff(path)? {
        Kind::MeshColors => {
            let file = input::load_file(path)?;
            let positions = file.positions.as_ref().ok_or_else(|| {
                Failure::input(
                    path,
                    "stores no vertex positions, which rendering needs \
                     (files written by `meshcolors bake` have them)",
                )
            })?;
            let positions = match positions {
                meshcolors::file::Positions::F32(p) => p.clone(),
                meshcolors::file::Positions::F64(p) => p.iter().map(|p| p.as_vec3()).collect(),
            };
            if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
                return Err(Failure::input(
                    path,
                    format!("vertex position {i} is not finite in f32"),
                ));
            }
            Ok(Model {
                colors: file.colors,
                positions,
            })
        }
        Kind::Asset => crate::bake::bake_for_render(path, access, v),
    }
}

/// Fails (exit 3) when the hardware path's format cannot hold the colors' values (it would
/// clamp them: `rgba8unorm` holds `[0, 1]`, `rgba16float` `+-65504`).
fn check_range(colors: &MeshColors, path: RenderPath) -> Result<(), Failure> {
    let RenderPath::Hardware(format) = path else {
        return Ok(());
    };
    let [lo, hi] = colors.value_range();
    let [a, b] = format.range();
    if lo >= a && hi <= b {
        return Ok(());
    }
    Err(Failure::new(
        Exit::Backend,
        format!("--format {}", format.name().to_ascii_lowercase()),
        format!(
            "holds values in [{a}, {b}] but the colors range over [{lo}, {hi}]; \
             use a float format"
        ),
    ))
}

/// The CPU reference: the rasterizer (2x2-quad derivatives, as the GPU shaders) and, per
/// covered pixel, one query to `CpuSampler` (exact) or `TextureUnitSampler` (hardware, the
/// model of a texture unit filtering the 2D layout with lavapipe's weight rule).
fn render_cpu(input: &Path, job: &Job<'_>, req: &Requirements) -> Result<Vec<Color>, Failure> {
    let Job {
        chain,
        positions,
        path,
        filter,
        cam,
        v,
    } = *job;
    let cpu = |e: meshcolors::Error| Failure::new(Exit::Backend, "cpu", e);
    let gb = {
        let _spin = v.spinner("rasterizing");
        raster::rasterize(
            positions,
            chain.topology().faces(),
            &cam.view_proj(),
            cam.width,
            cam.height,
        )
        .map_err(|e| Failure::input(input, e))?
    };
    let (queries, index) = gb.queries(chain).map_err(|e| Failure::input(input, e))?;
    let mut sampler: Box<dyn Sampler> = match path {
        RenderPath::Exact => Box::new(
            CpuSampler::new(chain, Levels::for_requirements(req), Mode::Exact).map_err(cpu)?,
        ),
        RenderPath::Hardware(format) => {
            let config = TextureUnitConfig {
                layout: LayoutOptions {
                    format,
                    ..LayoutOptions::default()
                },
                ..TextureUnitConfig::default()
            };
            TextureUnitSampler::capabilities_for(&config)
                .check(req)
                .map_err(cpu)?;
            Box::new(TextureUnitSampler::new(chain, config).map_err(cpu)?)
        }
    };
    let mut out = vec![Color::ZERO; queries.len()];
    let bar = v.bar("sampling", queries.len() as u64);
    for (q, o) in queries.chunks(BATCH).zip(out.chunks_mut(BATCH)) {
        sampler.sample(filter, q, o).map_err(cpu)?;
        bar.inc(q.len() as u64);
    }
    drop(bar);
    let mut pixels = vec![BACKGROUND; gb.len()];
    for (c, &i) in out.iter().zip(&index) {
        pixels[i as usize] = *c;
    }
    Ok(pixels)
}

/// The GPU renderers, each behind its feature.
mod gpu {
    use super::*;

    /// The wgpu renderer (exact: WGSL from storage buffers; hardware: the 2D layout through a
    /// linear sampler), into an `Rgba32Float` target read back, or `Rgba16Float` where the
    /// device cannot render to `Rgba32Float` (GL): its 11 significant bits are finer than
    /// the 8-bit sRGB steps of the PNG everywhere (a code step is at least 0.9% of the value).
    #[cfg(feature = "wgpu")]
    pub(super) fn wgpu(job: &Job<'_>) -> Result<Frame, Failure> {
        use meshcolors_wgpu::wgpu::{TextureFormat, TextureUsages};
        use meshcolors_wgpu::{
            GpuContext, GpuPath, HeadlessOptions, RenderOptions, RenderTarget, Renderer,
        };
        let Job {
            chain,
            positions,
            path,
            filter,
            cam,
            v,
        } = *job;
        let fail = |e: meshcolors::Error| Failure::new(Exit::Backend, "wgpu", e);
        let _spin = v.spinner("rendering (wgpu)");
        let ctx = GpuContext::headless(&HeadlessOptions::default()).map_err(fail)?;
        let renders = |f: TextureFormat| {
            ctx.format_features(f)
                .allowed_usages
                .contains(TextureUsages::RENDER_ATTACHMENT)
        };
        let color_format = [TextureFormat::Rgba32Float, TextureFormat::Rgba16Float]
            .into_iter()
            .find(|&f| renders(f))
            .unwrap_or(TextureFormat::Rgba32Float);
        let options = RenderOptions {
            path: match path {
                RenderPath::Exact => GpuPath::Exact,
                RenderPath::Hardware(f) => GpuPath::Hardware(f),
            },
            filter,
            mips: true,
            target: RenderTarget {
                color_format,
                ..RenderTarget::default()
            },
            ..RenderOptions::default()
        };
        let r = Renderer::new(&ctx, chain, positions, options).map_err(fail)?;
        let img = r
            .render_offscreen(cam.width, cam.height, cam.view_proj_f32(), BACKGROUND)
            .map_err(fail)?;
        Ok(Frame {
            pixels: img.pixels,
            device: Some(ctx.describe()),
        })
    }

    /// Without the `wgpu` feature: refused before any work by `backend_available`.
    #[cfg(not(feature = "wgpu"))]
    pub(super) fn wgpu(_: &Job<'_>) -> Result<Frame, Failure> {
        backend_available(Backend::Wgpu).map(|()| Frame::default())
    }

    /// The Vulkan renderer (the same WGSL through naga), into an `R32G32B32A32_SFLOAT`
    /// target read back.
    #[cfg(feature = "vulkan")]
    pub(super) fn vulkan(job: &Job<'_>) -> Result<Frame, Failure> {
        use meshcolors_vulkan::{GpuContext, GpuPath, HeadlessOptions, RenderOptions, Renderer};
        let Job {
            chain,
            positions,
            path,
            filter,
            cam,
            v,
        } = *job;
        let fail = |e: meshcolors::Error| Failure::new(Exit::Backend, "vulkan", e);
        let _spin = v.spinner("rendering (vulkan)");
        let ctx = GpuContext::headless(&HeadlessOptions::default())
            .map_err(|e| Failure::new(Exit::Backend, "vulkan", e))?;
        let options = RenderOptions {
            path: match path {
                RenderPath::Exact => GpuPath::Exact,
                RenderPath::Hardware(f) => GpuPath::Hardware(f),
            },
            filter,
            mips: true,
            ..RenderOptions::default()
        };
        let r = Renderer::new(&ctx, chain, positions, options).map_err(fail)?;
        let frame = r
            .render_offscreen(cam.width, cam.height, cam.view_proj_f32(), BACKGROUND)
            .map_err(fail)?;
        let info = ctx.info();
        Ok(Frame {
            pixels: frame.pixels,
            device: Some(format!("{} ({})", info.name, info.device_type)),
        })
    }

    /// Without the `vulkan` feature: refused before any work by `backend_available`.
    #[cfg(not(feature = "vulkan"))]
    pub(super) fn vulkan(_: &Job<'_>) -> Result<Frame, Failure> {
        backend_available(Backend::Vulkan).map(|()| Frame::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_backend_compiled_out_is_exit_3_on_one_line() {
        for (backend, compiled) in [
            (Backend::Cpu, true),
            (Backend::Wgpu, cfg!(feature = "wgpu")),
            (Backend::Vulkan, cfg!(feature = "vulkan")),
        ] {
            match backend_available(backend) {
                Ok(()) => assert!(compiled, "{backend:?}"),
                Err(f) => {
                    assert!(!compiled, "{backend:?}");
                    assert_eq!(f.exit.code(), 3);
                    let line = f.to_string();
                    assert!(line.starts_with(&format!("meshcolors: {}: ", backend.name())));
                    assert!(line.contains("--features"), "{line}");
                    assert_eq!(line.lines().count(), 1);
                }
            }
        }
    }

    #[test]
    fn the_pixel_budget_counts_every_buffer() {
        // 44-byte fragments, 20-byte queries, 4-byte indices, two 16-byte colors, 4 PNG bytes.
        assert_eq!(PIXEL_BYTES, 104);
        assert!(check_image_memory(8192, 8192).is_ok());
        assert_eq!(check_image_memory(16384, 16384).unwrap_err().exit.code(), 2);
    }
}
