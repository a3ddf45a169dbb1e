//! [`Renderer`]: draws a mesh with mesh colors offscreen and reads the image back.
//!
//! # Design
//! One graphics pipeline for the one path it was built for, from the shared WGSL: a
//! non-indexed, interleaved vertex buffer, 3 vertices per face, exactly as the shader headers
//! document it.
//! - Software (`vs_exact`/`fs_exact`): position, barycentrics `(1,0,0), (0,1,0), (0,0,1)`, face
//!   id (flat).
//! - Hardware (`vs_hw`/`fs_hw`): position, the corner's 4D layout coordinate
//!   (`TextureLayout::corner_coords`), face id (flat).
//!
//! The fragment shader takes the level of detail from the screen derivatives of `(b1, b2)`
//! times `R`, as [`meshcolors::filter::lod_from_footprint`]. Only that path's data is
//! uploaded, and the coarser levels only when `mips` is set.

use ash::vk;
use glam::{Mat4, Vec3};
use meshcolors::{Color, CoordQuery, Error, Filter, MipChain, Query};

use crate::dense::{DenseBuffers, Params, filter_code};
use crate::hardware::{HardwareOptions, HwData};
use crate::shader::{Stage, compile};
use crate::{
    Bind, Buffer, GpuContext, GpuPath, GraphicsPipeline, Image, Location, Resource, TargetDesc,
};

// `Renderer::with_render_mesh`: a child module, so that it sets the vertex buffer.
#[path = "render_mesh.rs"]
mod render_mesh;

/// Color formats [`Renderer`] renders into and reads back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// `R8G8B8A8_UNORM`: 8 bits per channel, clamped to `[0, 1]`.
    Rgba8Unorm,
    /// `R32G32B32A32_SFLOAT`: the full `f32` result of the shader.
    Rgba32Float,
}

impl ColorFormat {
    fn vk(self) -> vk::Format {
        match self {
            ColorFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
            ColorFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
        }
    }
}

/// How to build a [`Renderer`].
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// The path.
    pub path: GpuPath,
    /// The filter the fragment shader samples with.
    pub filter: Filter,
    /// Upload the coarser levels. Without them every fragment reads its face's finest level,
    /// as a texture without mips would.
    pub mips: bool,
    /// The color target's format.
    pub color_format: ColorFormat,
    /// A `D32_SFLOAT` depth test (less), or none.
    pub depth: bool,
    /// Cull back faces (counter-clockwise front); off by default, since an OBJ's winding is not
    /// known.
    pub cull_back: bool,
    /// Layout choices of the hardware path (ignored by the software path).
    pub hardware: HardwareOptions,
    /// Hardware anisotropic filtering with this clamp (1 to 16 and at most the device's
    /// `maxSamplerAnisotropy`; `None`, the default: off). Only on the hardware path, with
    /// [`Filter::Trilinear`] and a layout of one mip (tight levels), on a device with
    /// `samplerAnisotropy` ([`GpuContext::max_sampler_anisotropy`]): the fragment shader
    /// (`fs_hw_aniso`) picks the levels as the CPU texture-unit model's rule does
    /// (`lod - log2(N)`) and reads each with `textureSampleGrad` through an anisotropic
    /// sampler, the device placing and weighing the probes (so it is not bit-equal to the
    /// model: lavapipe filters an ellipse with Gaussian weights).
    pub anisotropic: Option<u16>,
}

/// The largest anisotropy clamp [`RenderOptions::anisotropic`] takes.
pub const MAX_ANISOTROPY: u16 = 16;

/// Whether `options` can render anisotropically on `ctx`: [`Error::Unsupported`] naming why
/// not (no `samplerAnisotropy`, a clamp outside 1 to [`MAX_ANISOTROPY`] or above the device's,
/// the software path, a filter other than trilinear). `Ok` for `anisotropic: None`.
pub fn check_anisotropic(ctx: &GpuContext, options: &RenderOptions) -> Result<(), Error> {
    let Some(n) = options.anisotropic else {
        return Ok(());
    };
    if !(1..=MAX_ANISOTROPY).contains(&n) {
        return Err(Error::Unsupported(format!(
            "max anisotropy {n} (1 to {MAX_ANISOTROPY})"
        )));
    }
    if !matches!(options.path, GpuPath::Hardware(_)) {
        return Err(Error::Unsupported(
            "anisotropic rendering on the software path: the exact anisotropic kernel \
             (meshcolors::anisotropic, walking across edges) is CPU only"
                .into(),
        ));
    }
    if options.filter != Filter::Trilinear {
        return Err(Error::Unsupported(format!(
            "anisotropic rendering with {} filtering (it refines trilinear)",
            options.filter.name()
        )));
    }
    match ctx.max_sampler_anisotropy() {
        None => Err(Error::Unsupported(format!(
            "{} has no samplerAnisotropy",
            ctx.info().name
        ))),
        Some(max) if f32::from(n) > max => Err(Error::Unsupported(format!(
            "max anisotropy {n} above the device's {max}"
        ))),
        Some(_) => Ok(()),
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            path: GpuPath::Exact,
            filter: Filter::Trilinear,
            mips: true,
            color_format: ColorFormat::Rgba32Float,
            depth: true,
            cull_back: false,
            hardware: HardwareOptions::default(),
            anisotropic: None,
        }
    }
}

/// Per pixel, the query the exact path filtered there, or `None` where no face was drawn:
/// [`Renderer::render_queries_offscreen`].
#[derive(Debug, Clone, PartialEq)]
pub struct QueryFrame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top row.
    pub pixels: Vec<Option<Query>>,
}

/// Per pixel, what the hardware path filtered there (the face, the interpolated 4D coordinate
/// and the lod), or `None` where no face was drawn: [`Renderer::render_coords_offscreen`].
#[derive(Debug, Clone, PartialEq)]
pub struct CoordFrame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top row.
    pub pixels: Vec<Option<CoordQuery>>,
}

/// An image read back from the device: row-major, top row first, linear RGBA.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` colors.
    pub pixels: Vec<Color>,
}

impl Frame {
    /// The pixel at `(x, y)`, `None` outside.
    pub fn get(&self, x: u32, y: u32) -> Option<Color> {
        if x >= self.width || y >= self.height {
            return None;
        }
        self.pixels.get((y * self.width + x) as usize).copied()
    }

    /// 8-bit RGBA, each channel clamped to `[0, 1]` and rounded (for PNG output).
    pub fn to_rgba8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|c| {
                c.to_array()
                    .map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
            })
            .collect()
    }
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ExactVertex {
    position: [f32; 3],
    bary: [f32; 3],
    face: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct HwVertex {
    position: [f32; 3],
    coord: [f32; 4],
    face: u32,
}

/// The data of one path.
#[derive(Debug)]
enum Scene {
    Exact(DenseBuffers),
    Hardware(Box<HwData>),
}

/// Draws one mesh with mesh colors.
#[derive(Debug)]
pub struct Renderer {
    ctx: GpuContext,
    options: RenderOptions,
    pipeline: GraphicsPipeline,
    scene: Scene,
    params: Buffer,
    camera: Buffer,
    vertices: Buffer,
    vertex_count: u32,
}

impl Renderer {
    /// Uploads what `options` needs of `chain`, with one position per vertex, and builds the
    /// pipeline of `options.path`.
    ///
    /// Errors: [`Error::LengthMismatch`] / [`Error::NonFinite`] for bad positions,
    /// [`Error::TooLarge`] over a device limit, [`Error::Unsupported`] for a format the device
    /// cannot render to or (hardware path) filter, and for an anisotropic mode the device or
    /// the options cannot do ([`check_anisotropic`]), [`Error::Backend`] for device failures.
    pub fn new(
        ctx: &GpuContext,
        chain: &MipChain,
        positions: &[Vec3],
        options: RenderOptions,
    ) -> Result<Self, Error> {
        check_anisotropic(ctx, &options)?;
        let topo = chain.topology();
        let nv = topo.vertex_count() as usize;
        if positions.len() != nv {
            return Err(Error::LengthMismatch {
                what: "vertex positions",
                expected: nv,
                actual: positions.len(),
            });
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite {
                what: "vertex position",
                index: i,
            });
        }
        let color = options.color_format.vk();
        let need = vk::FormatFeatureFlags::COLOR_ATTACHMENT;
        if !ctx.format_features(color).contains(need) {
            return Err(Error::Unsupported(format!(
                "{color:?} is not a render target here"
            )));
        }
        let faces = topo.face_count();
        let vertex_count = u64::from(faces) * 3;
        if vertex_count > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "vertex count",
                size: vertex_count,
                limit: u64::from(u32::MAX),
            });
        }
        let uniform = vk::BufferUsageFlags::UNIFORM_BUFFER;
        let vb = vk::BufferUsageFlags::VERTEX_BUFFER;
        let (scene, vertices, params, src, entries) = match options.path {
            GpuPath::Exact => {
                let dense = DenseBuffers::upload(ctx, chain, options.mips)?;
                let bary = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                let verts: Vec<ExactVertex> = (0..faces)
                    .flat_map(|f| {
                        let v = topo.face(f);
                        (0..3).map(move |c| (f, v[c], bary[c]))
                    })
                    .map(|(face, v, bary)| ExactVertex {
                        position: positions[v as usize].to_array(),
                        bary,
                        face,
                    })
                    .collect();
                let vertices =
                    Buffer::with_data(ctx, bytemuck::cast_slice(&verts), vb, Location::Device)?;
                let params = Params {
                    count: 0,
                    filter: filter_code(options.filter),
                    face_count: faces,
                    mips: u32::from(options.mips),
                };
                let params =
                    Buffer::with_data(ctx, bytemuck::bytes_of(&params), uniform, Location::Device)?;
                let src = meshcolors_gpu::shaders::EXACT;
                (
                    Scene::Exact(dense),
                    vertices,
                    params,
                    src,
                    ("vs_exact", "fs_exact"),
                )
            }
            GpuPath::Hardware(format) => {
                let data = HwData::new(
                    ctx,
                    chain,
                    format,
                    options.hardware,
                    options.mips,
                    options.anisotropic,
                )?;
                let mut verts = Vec::with_capacity(vertex_count as usize);
                for f in 0..faces {
                    let coords = data.layout.corner_coords(f)?;
                    for (c, v) in topo.face(f).into_iter().enumerate() {
                        verts.push(HwVertex {
                            position: positions[v as usize].to_array(),
                            coord: coords[c],
                            face: f,
                        });
                    }
                }
                let vertices =
                    Buffer::with_data(ctx, bytemuck::cast_slice(&verts), vb, Location::Device)?;
                let params = data
                    .params(0, options.filter)
                    .with_anisotropy(u32::from(options.anisotropic.unwrap_or(1)));
                let params =
                    Buffer::with_data(ctx, bytemuck::bytes_of(&params), uniform, Location::Device)?;
                let src = meshcolors_gpu::shaders::HARDWARE;
                let fragment = if options.anisotropic.is_some() {
                    "fs_hw_aniso"
                } else {
                    "fs_hw"
                };
                (
                    Scene::Hardware(Box::new(data)),
                    vertices,
                    params,
                    src,
                    ("vs_hw", fragment),
                )
            }
        };
        let camera = Buffer::new(ctx, 64, uniform, Location::Host)?;
        let vs = compile(src, entries.0, Stage::Vertex)?;
        let fs = compile(src, entries.1, Stage::Fragment)?;
        let pipeline = GraphicsPipeline::new(
            ctx,
            &vs,
            &fs,
            TargetDesc {
                color,
                depth: options.depth,
                cull_back: options.cull_back,
            },
        )?;
        Ok(Renderer {
            ctx: ctx.clone(),
            options,
            pipeline,
            scene,
            params,
            camera,
            vertices,
            vertex_count: vertex_count as u32,
        })
    }

    /// The options it was built with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Bytes of mesh-color data uploaded (not counting vertices).
    pub fn uploaded_bytes(&self) -> u64 {
        match &self.scene {
            Scene::Exact(d) => d.bytes,
            Scene::Hardware(h) => h.bytes,
        }
    }

    /// Renders into a new `width x height` target cleared to `clear`, with `view_proj` (world
    /// to clip space, wgpu's conventions: y up, depth `0..1`), and reads it back.
    pub fn render_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Frame, Error> {
        self.offscreen(
            &self.pipeline,
            self.options.color_format,
            width,
            height,
            view_proj,
            clear,
        )
    }

    /// What the exact path filters at each pixel of a `width x height` render: the face, the
    /// interpolated barycentrics and the lod `fs_exact` computes, from two more draws of the
    /// same mesh with the same state into `R32G32B32A32_SFLOAT` targets (`fs_exact_query`,
    /// `fs_exact_face`: the same fragments). Feeding these queries to the CPU reference checks
    /// the render's sampling apart from its rasterization.
    ///
    /// Errors: [`Error::Unsupported`] on the hardware path (its fragments filter a 4D texture
    /// coordinate, not barycentrics: [`Renderer::render_coords_offscreen`]) or without an
    /// `R32G32B32A32_SFLOAT` render target; those of [`Renderer::render_offscreen`].
    pub fn render_queries_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<QueryFrame, Error> {
        if !matches!(self.scene, Scene::Exact(_)) {
            return Err(Error::Unsupported(
                "barycentric queries of a hardware-path render (it filters a 4D texture \
                 coordinate: Renderer::render_coords_offscreen)"
                    .into(),
            ));
        }
        let [q, f] = self.query_draws(
            meshcolors_gpu::shaders::EXACT,
            ("vs_exact", ["fs_exact_query", "fs_exact_face"]),
            width,
            height,
            view_proj,
        )?;
        let pixels = q
            .pixels
            .iter()
            .zip(&f.pixels)
            .map(|(&q, &f)| Query::from_readback(q, f))
            .collect();
        Ok(QueryFrame {
            width,
            height,
            pixels,
        })
    }

    /// What the hardware path filters at each pixel of a `width x height` render: the face,
    /// the interpolated 4D coordinate and the lod `fs_hw` computes, from two more draws of the
    /// same mesh with the same state into `R32G32B32A32_SFLOAT` targets (`fs_hw_query`,
    /// `fs_hw_face`: the same fragments). Without mips ([`RenderOptions::mips`] off) every
    /// fragment reads its face's finest level, which a lod of `-inf` selects, so that is the
    /// lod reported. Feeding these to the CPU texture-unit model
    /// (`meshcolors_cpu::TextureUnitSampler::sample_coords`) checks the render's sampling apart
    /// from its rasterization.
    ///
    /// Errors: [`Error::Unsupported`] on the exact path (use
    /// [`Renderer::render_queries_offscreen`]) or without an `R32G32B32A32_SFLOAT` render
    /// target; those of [`Renderer::render_offscreen`].
    pub fn render_coords_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<CoordFrame, Error> {
        if !matches!(self.scene, Scene::Hardware(_)) {
            return Err(Error::Unsupported(
                "4D coordinates of an exact-path render (it filters barycentrics: \
                 Renderer::render_queries_offscreen)"
                    .into(),
            ));
        }
        let [q, f] = self.query_draws(
            meshcolors_gpu::shaders::HARDWARE,
            ("vs_hw", ["fs_hw_query", "fs_hw_face"]),
            width,
            height,
            view_proj,
        )?;
        let mips = self.options.mips;
        let pixels = q
            .pixels
            .iter()
            .zip(&f.pixels)
            .map(|(&q, &f)| CoordQuery::from_readback(q, f, mips))
            .collect();
        Ok(CoordFrame {
            width,
            height,
            pixels,
        })
    }

    /// Two draws of the mesh with the render's state but the fragment entries `fs` of `src`
    /// into `R32G32B32A32_SFLOAT` targets cleared to `(0, 0, 0, -1)` (no fragment writes
    /// `w = -1`).
    fn query_draws(
        &self,
        src: &str,
        (vs, fs): (&str, [&str; 2]),
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<[Frame; 2], Error> {
        let format = ColorFormat::Rgba32Float;
        let need = vk::FormatFeatureFlags::COLOR_ATTACHMENT;
        if !self.ctx.format_features(format.vk()).contains(need) {
            return Err(Error::Unsupported(format!(
                "{:?} is not a render target here",
                format.vk()
            )));
        }
        let vs = compile(src, vs, Stage::Vertex)?;
        let target = TargetDesc {
            color: format.vk(),
            depth: self.options.depth,
            cull_back: self.options.cull_back,
        };
        let none = Color::new(0.0, 0.0, 0.0, -1.0);
        let draw = |fs: &str| -> Result<Frame, Error> {
            let fs = compile(src, fs, Stage::Fragment)?;
            let pipeline = GraphicsPipeline::new(&self.ctx, &vs, &fs, target)?;
            self.offscreen(&pipeline, format, width, height, view_proj, none)
        };
        Ok([draw(fs[0])?, draw(fs[1])?])
    }

    /// Draws with `pipeline` into a new `format` target cleared to `clear` and reads it back.
    fn offscreen(
        &self,
        pipeline: &GraphicsPipeline,
        color_format: ColorFormat,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Frame, Error> {
        if !view_proj.is_finite() {
            return Err(Error::NonFinite {
                what: "view-projection matrix",
                index: 0,
            });
        }
        let ctx = &self.ctx;
        let format = color_format.vk();
        let target = Image::new(
            ctx,
            width,
            height,
            format,
            vk::ImageUsageFlags::COLOR_ATTACHMENT,
        )?;
        let depth = if self.options.depth {
            Some(Image::new(
                ctx,
                width,
                height,
                vk::Format::D32_SFLOAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            )?)
        } else {
            None
        };
        self.camera.write(ctx, 0, bytemuck::bytes_of(&view_proj))?;
        let binds: Vec<Bind<'_>> = match &self.scene {
            Scene::Exact(dense) => vec![
                Bind::new(0, 0, Resource::Buffer(&dense.colors)),
                Bind::new(0, 1, Resource::Buffer(&dense.faces)),
                Bind::new(0, 2, Resource::Buffer(&self.params)),
                Bind::new(0, 5, Resource::Buffer(&self.camera)),
            ],
            Scene::Hardware(hw) => vec![
                Bind::new(0, 0, Resource::Buffer(&hw.frames)),
                Bind::new(0, 1, Resource::Image(&hw.image)),
                Bind::new(0, 2, Resource::Sampler(hw.sampler(self.options.filter))),
                Bind::new(0, 3, Resource::Buffer(&self.params)),
                Bind::new(0, 6, Resource::Buffer(&self.camera)),
            ],
        };
        pipeline.draw(
            ctx,
            &target,
            depth.as_ref(),
            clear.to_array(),
            &binds,
            Some(&self.vertices),
            self.vertex_count,
        )?;
        let raw = target.read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)?;
        let pixels: Vec<Color> = match color_format {
            ColorFormat::Rgba32Float => raw
                .chunks_exact(16)
                .map(|c| {
                    Color::from_array(core::array::from_fn(|n| {
                        f32::from_le_bytes([c[4 * n], c[4 * n + 1], c[4 * n + 2], c[4 * n + 3]])
                    }))
                })
                .collect(),
            ColorFormat::Rgba8Unorm => raw
                .chunks_exact(4)
                .map(|c| Color::new(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32) / 255.0)
                .collect(),
        };
        Ok(Frame {
            width,
            height,
            pixels,
        })
    }
}
