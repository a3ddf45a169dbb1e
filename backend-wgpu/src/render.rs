//! [`Renderer`]: draws a mesh with mesh colors, into the caller's render pass or offscreen.
//!
//! # Design
//! One pipeline, for the one path the renderer was built for; only that path's data is
//! uploaded, and the coarser levels only when the scene minifies (`mips`). The fragment shader
//! takes the level of detail from the screen derivatives of `(b1, b2)` times `R`, as
//! [`meshcolors::filter::lod_from_footprint`].
//!
//! - Software path: a non-indexed vertex buffer, 3 vertices per face, carrying the position,
//!   the barycentrics `(1,0,0), (0,1,0), (0,0,1)` and the face id (flat).
//! - Hardware path: a vertex buffer with each corner's 4D layout coordinate (see
//!   [`crate::hardware`]).

use glam::{Mat4, Vec3};
use meshcolors::{Color, CoordQuery, Error, Filter, MipChain, Query};

use crate::hardware::{HardwareOptions, HardwareScene, HwVertex};
use crate::software::{DenseBuffers, Params, buffer_entry, filter_code};
use crate::{GpuContext, GpuPath, sampler::bind};

// `Renderer::with_render_mesh`: a child module, so that it sets the vertex buffer.
#[path = "render_mesh.rs"]
mod render_mesh;

/// How to build a [`Renderer`].
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// The path.
    pub path: GpuPath,
    /// The filter the fragment shader samples with.
    pub filter: Filter,
    /// Upload the coarser levels. Without them (a scene that never minifies) every fragment
    /// reads its face's finest level, as a texture without mips would.
    pub mips: bool,
    /// The color target's format.
    pub color_format: wgpu::TextureFormat,
    /// The depth target's format, `None` for no depth test.
    pub depth_format: Option<wgpu::TextureFormat>,
    /// Faces to cull, `None` for none (the default: an OBJ's winding is not known).
    pub cull_mode: Option<wgpu::Face>,
    /// Layout choices of the hardware path (ignored by the software path).
    pub hardware: HardwareOptions,
    /// Hardware anisotropic filtering with this clamp (1 to 16; `None`, the default: off).
    /// Only on the hardware path, with [`Filter::Trilinear`] and a layout of one mip (tight
    /// levels), on a device with anisotropic filtering: the fragment shader (`fs_hw_aniso`)
    /// picks the levels as the CPU texture-unit model's rule does (`lod - log2(N)`) and reads
    /// each with `textureSampleGrad`, the device placing and weighing the probes (so it is
    /// not bit-equal to the model: lavapipe filters an ellipse with Gaussian weights).
    pub anisotropic: Option<u16>,
    /// Samples per pixel of the color (and depth) target: 1 (the default) or 4, WebGPU's two
    /// counts. [`Renderer::draw`] needs a pass of that count; [`Renderer::render_offscreen`]
    /// renders into a multisampled target and resolves it (the color format must support
    /// resolving: `Rgba8Unorm` and `Rgba16Float` do, `Rgba32Float` does not in WebGPU). The
    /// fragment shader runs once per pixel, so a pixel whose samples are all covered by one face
    /// gets the bits of the single-sample render.
    pub sample_count: u32,
    /// The depth test's comparison (default `Less`).
    pub depth_compare: wgpu::CompareFunction,
    /// Whether the depth test writes depth (default `true`).
    pub depth_write: bool,
    /// The color target's blend state, `None` (the default) to replace.
    pub blend: Option<wgpu::BlendState>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            path: GpuPath::Exact,
            filter: Filter::Trilinear,
            mips: true,
            color_format: wgpu::TextureFormat::Rgba32Float,
            depth_format: Some(wgpu::TextureFormat::Depth32Float),
            cull_mode: None,
            hardware: HardwareOptions::default(),
            anisotropic: None,
            sample_count: 1,
            depth_compare: wgpu::CompareFunction::Less,
            depth_write: true,
            blend: None,
        }
    }
}

/// Whether `options`' sample count works on `ctx` with its color (and depth) format:
/// [`Error::Unsupported`] naming why not.
fn check_sample_count(ctx: &GpuContext, options: &RenderOptions) -> Result<(), Error> {
    let n = options.sample_count;
    if n != 1 && n != 4 {
        return Err(Error::Unsupported(format!(
            "sample count {n} (WebGPU offers 1 and 4)"
        )));
    }
    let formats = std::iter::once(options.color_format).chain(options.depth_format);
    for f in formats {
        if !ctx.format_features(f).flags.sample_count_supported(n) {
            return Err(Error::Unsupported(format!(
                "{n} samples of {f:?} on {}",
                ctx.describe()
            )));
        }
    }
    Ok(())
}

/// The largest anisotropy clamp [`RenderOptions::anisotropic`] takes (what wgpu and Vulkan
/// devices offer at most).
pub const MAX_ANISOTROPY: u16 = 16;

/// Whether `options` can render anisotropically on `ctx`: [`Error::Unsupported`] naming why
/// not (no anisotropic filtering on the device, the software path, a filter other than
/// trilinear, a clamp outside 1 to [`MAX_ANISOTROPY`]). `Ok` for `anisotropic: None`.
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
    let flags = ctx.adapter().get_downlevel_capabilities().flags;
    if !flags.contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING) {
        return Err(Error::Unsupported(format!(
            "{} has no anisotropic filtering",
            ctx.describe()
        )));
    }
    Ok(())
}

/// Per pixel, the query the exact path filtered there, or `None` where no face was drawn:
/// [`Renderer::render_queries_offscreen`].
#[derive(Debug, Clone, PartialEq)]
pub struct QueryImage {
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
pub struct CoordImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top row.
    pub pixels: Vec<Option<CoordQuery>>,
}

/// An image read back from the GPU: row-major, top row first, linear RGBA.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` colors.
    pub pixels: Vec<Color>,
}

impl Image {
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

#[derive(Debug)]
enum Scene {
    Exact {
        _dense: DenseBuffers,
        _params: wgpu::Buffer,
        /// For [`Renderer::render_queries_offscreen`]: the draw's shader and bind group
        /// layout, so that its query pipelines share every other piece of state.
        module: wgpu::ShaderModule,
        layout: wgpu::BindGroupLayout,
    },
    // Boxed: the hardware scene carries its layout.
    Hardware(Box<HardwareScene>),
}

/// Draws one mesh with mesh colors.
#[derive(Debug)]
pub struct Renderer {
    ctx: GpuContext,
    options: RenderOptions,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    camera: wgpu::Buffer,
    vertices: wgpu::Buffer,
    vertex_count: u32,
    scene: Scene,
}

fn check_positions(chain: &MipChain, positions: &[Vec3]) -> Result<(), Error> {
    let nv = chain.topology().vertex_count() as usize;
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
    Ok(())
}

/// Formats [`Renderer::render_offscreen`] reads back.
fn readable(format: wgpu::TextureFormat) -> Result<u32, Error> {
    use wgpu::TextureFormat as F;
    match format {
        F::Rgba8Unorm => Ok(4),
        F::Rgba16Float => Ok(8),
        F::Rgba32Float => Ok(16),
        other => Err(Error::Unsupported(format!(
            "offscreen readback of {other:?} (use Rgba8Unorm, Rgba16Float or Rgba32Float)"
        ))),
    }
}

pub(crate) fn color_target_check(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
) -> Result<(), Error> {
    let f = ctx.format_features(format);
    if !f
        .allowed_usages
        .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
    {
        return Err(Error::Unsupported(format!(
            "{format:?} is not a render target on {}",
            ctx.describe()
        )));
    }
    Ok(())
}

impl Renderer {
    /// Uploads what `options` needs of `chain`, with one position per vertex, and builds the
    /// one pipeline of `options.path`, blocking ([`Renderer::new_async`] run to completion;
    /// native only).
    ///
    /// Errors: [`Error::LengthMismatch`] / [`Error::NonFinite`] for bad positions,
    /// [`Error::TooLarge`] over a device limit, [`Error::Unsupported`] for a format the
    /// device cannot render to or filter, and for an anisotropic mode the device or the options
    /// cannot do ([`check_anisotropic`]), [`Error::Backend`] for device failures.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(
        ctx: &GpuContext,
        chain: &MipChain,
        positions: &[Vec3],
        options: RenderOptions,
    ) -> Result<Self, Error> {
        pollster::block_on(Self::new_async(ctx, chain, positions, options))
    }

    /// [`Renderer::new`] without blocking on the error scopes: the way to build one in a
    /// browser. Same errors.
    pub async fn new_async(
        ctx: &GpuContext,
        chain: &MipChain,
        positions: &[Vec3],
        options: RenderOptions,
    ) -> Result<Self, Error> {
        check_positions(chain, positions)?;
        color_target_check(ctx, options.color_format)?;
        check_anisotropic(ctx, &options)?;
        check_sample_count(ctx, &options)?;
        let camera = ctx
            .scoped_async("camera buffer", || {
                ctx.device().create_buffer(&wgpu::BufferDescriptor {
                    label: Some("meshcolors camera"),
                    size: 64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .await?;
        match options.path {
            GpuPath::Exact => Self::new_exact(ctx, chain, positions, options, camera).await,
            GpuPath::Hardware(format) => {
                let hw =
                    HardwareScene::new(ctx, chain, positions, format, &options, &camera).await?;
                Ok(Renderer {
                    ctx: ctx.clone(),
                    pipeline: hw.pipeline.clone(),
                    bind_group: hw.bind_group.clone(),
                    vertices: hw.vertices.clone(),
                    vertex_count: hw.vertex_count,
                    camera,
                    options,
                    scene: Scene::Hardware(Box::new(hw)),
                })
            }
        }
    }

    async fn new_exact(
        ctx: &GpuContext,
        chain: &MipChain,
        positions: &[Vec3],
        options: RenderOptions,
        camera: wgpu::Buffer,
    ) -> Result<Self, Error> {
        let topo = chain.topology();
        let faces = topo.face_count();
        let vertex_count = u64::from(faces) * 3;
        let vbytes = vertex_count * std::mem::size_of::<ExactVertex>() as u64;
        ctx.check_buffer("vertex buffer (bytes)", vbytes, false)?;
        if vertex_count > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "vertex count",
                size: vertex_count,
                limit: u64::from(u32::MAX),
            });
        }
        let dense = DenseBuffers::upload(ctx, chain, options.mips).await?;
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
        let params = Params {
            count: 0,
            filter: filter_code(options.filter),
            face_count: faces,
            mips: u32::from(options.mips),
        };
        let built = ctx
            .scoped_async("exact render pipeline", || {
                let d = ctx.device();
                let vertices = ctx.buffer_with_data(
                    "meshcolors exact vertices",
                    bytemuck::cast_slice(&verts),
                    wgpu::BufferUsages::VERTEX,
                );
                let params_buf = ctx.buffer_with_data(
                    "meshcolors render params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                );
                let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors exact"),
                    source: wgpu::ShaderSource::Wgsl(meshcolors_gpu::shaders::EXACT.into()),
                });
                use wgpu::BufferBindingType as B;
                use wgpu::ShaderStages as S;
                let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("meshcolors exact render"),
                    entries: &[
                        buffer_entry(0, S::FRAGMENT, B::Storage { read_only: true }),
                        buffer_entry(1, S::FRAGMENT, B::Storage { read_only: true }),
                        buffer_entry(2, S::FRAGMENT, B::Uniform),
                        buffer_entry(5, S::VERTEX, B::Uniform),
                    ],
                });
                let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("meshcolors exact render"),
                    layout: &layout,
                    entries: &[
                        bind(0, &dense.colors),
                        bind(1, &dense.faces),
                        bind(2, &params_buf),
                        bind(5, &camera),
                    ],
                });
                let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32];
                let pipeline = make_pipeline(
                    d,
                    &layout,
                    &module,
                    ("vs_exact", "fs_exact"),
                    &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<ExactVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                    &options,
                );
                (vertices, params_buf, bind_group, pipeline, module, layout)
            })
            .await?;
        let (vertices, params_buf, bind_group, pipeline, module, layout) = built;
        Ok(Renderer {
            ctx: ctx.clone(),
            options,
            pipeline,
            bind_group,
            camera,
            vertices,
            vertex_count: vertex_count as u32,
            scene: Scene::Exact {
                _dense: dense,
                _params: params_buf,
                module,
                layout,
            },
        })
    }

    /// The options it was built with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Bytes of mesh-color data uploaded (not counting vertices).
    pub fn uploaded_bytes(&self) -> u64 {
        match &self.scene {
            Scene::Exact { _dense, .. } => _dense.bytes,
            Scene::Hardware(h) => h.bytes,
        }
    }

    /// Sets the view-projection matrix (world to clip space, wgpu conventions: depth 0..1)
    /// used by the next draws. A non-finite matrix is [`Error::NonFinite`].
    pub fn set_camera(&self, view_proj: Mat4) -> Result<(), Error> {
        if !view_proj.is_finite() {
            return Err(Error::NonFinite {
                what: "view-projection matrix",
                index: 0,
            });
        }
        self.ctx
            .queue()
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(&view_proj));
        self.ctx.check_health()
    }

    /// Records the draw into `pass`, whose color target has `options.color_format` and whose
    /// depth target (if any) `options.depth_format`. Call [`Renderer::set_camera`] first.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.draw(0..self.vertex_count, 0..1);
    }

    /// Renders into a new `width x height` target of `options.color_format` cleared to
    /// `clear`, and reads it back, blocking ([`Renderer::render_offscreen_async`] run to
    /// completion; native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn render_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Image, Error> {
        pollster::block_on(self.render_offscreen_async(width, height, view_proj, clear))
    }

    /// [`Renderer::render_offscreen`] awaiting the submission and the readback. Same
    /// errors, same image.
    pub async fn render_offscreen_async(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Image, Error> {
        let format = self.options.color_format;
        self.offscreen(
            &self.pipeline,
            self.options.sample_count,
            format,
            width,
            height,
            view_proj,
            clear,
        )
        .await
    }

    /// What the exact path filters at each pixel of a `width x height` render: the face, the
    /// interpolated barycentrics and the lod that `fs_exact` computes, from two more draws of
    /// the same mesh with the same state into `Rgba32Float` targets (`fs_exact_query`,
    /// `fs_exact_face`: the same fragments), blocking ([`Renderer::render_queries_offscreen_async`]
    /// run to completion; native only). Feeding these queries to the CPU reference checks the
    /// render's sampling apart from its rasterization.
    ///
    /// Errors: [`Error::Unsupported`] on the hardware path (its fragments filter a 4D texture
    /// coordinate, not barycentrics: [`Renderer::render_coords_offscreen`]) or without an
    /// `Rgba32Float` render target; those of [`Renderer::render_offscreen`].
    #[cfg(not(target_arch = "wasm32"))]
    pub fn render_queries_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<QueryImage, Error> {
        pollster::block_on(self.render_queries_offscreen_async(width, height, view_proj))
    }

    /// [`Renderer::render_queries_offscreen`] awaiting the submissions and readbacks.
    pub async fn render_queries_offscreen_async(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<QueryImage, Error> {
        let Scene::Exact { module, layout, .. } = &self.scene else {
            return Err(Error::Unsupported(
                "barycentric queries of a hardware-path render (it filters a 4D texture \
                 coordinate: Renderer::render_coords_offscreen)"
                    .into(),
            ));
        };
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32];
        let stride = std::mem::size_of::<ExactVertex>() as u64;
        let entries = ("vs_exact", ["fs_exact_query", "fs_exact_face"]);
        let [q, f] = self
            .query_draws(
                module, layout, entries, &attrs, stride, width, height, view_proj,
            )
            .await?;
        let pixels = q
            .pixels
            .iter()
            .zip(&f.pixels)
            .map(|(&q, &f)| Query::from_readback(q, f))
            .collect();
        Ok(QueryImage {
            width,
            height,
            pixels,
        })
    }

    /// What the hardware path filters at each pixel of a `width x height` render: the face,
    /// the interpolated 4D coordinate and the lod that `fs_hw` computes, from two more draws
    /// of the same mesh with the same state into `Rgba32Float` targets (`fs_hw_query`,
    /// `fs_hw_face`: the same fragments), blocking (native only). Without mips
    /// ([`RenderOptions::mips`] off) every fragment reads its face's finest level, which a lod
    /// of `-inf` selects, so that is the lod reported. Feeding these to the CPU texture-unit
    /// model (`meshcolors_cpu::TextureUnitSampler::sample_coords`) checks the render's sampling
    /// apart from its rasterization.
    ///
    /// Errors: [`Error::Unsupported`] on the exact path (use
    /// [`Renderer::render_queries_offscreen`]) or without an `Rgba32Float` render target;
    /// those of [`Renderer::render_offscreen`].
    #[cfg(not(target_arch = "wasm32"))]
    pub fn render_coords_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<CoordImage, Error> {
        pollster::block_on(self.render_coords_offscreen_async(width, height, view_proj))
    }

    /// [`Renderer::render_coords_offscreen`] awaiting the submissions and readbacks.
    pub async fn render_coords_offscreen_async(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<CoordImage, Error> {
        let Scene::Hardware(hw) = &self.scene else {
            return Err(Error::Unsupported(
                "4D coordinates of an exact-path render (it filters barycentrics: \
                 Renderer::render_queries_offscreen)"
                    .into(),
            ));
        };
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4, 2 => Uint32];
        let stride = std::mem::size_of::<HwVertex>() as u64;
        let entries = ("vs_hw", ["fs_hw_query", "fs_hw_face"]);
        let [q, f] = self
            .query_draws(
                &hw.module, &hw.layout, entries, &attrs, stride, width, height, view_proj,
            )
            .await?;
        let mips = self.options.mips;
        let pixels = q
            .pixels
            .iter()
            .zip(&f.pixels)
            .map(|(&q, &f)| CoordQuery::from_readback(q, f, mips))
            .collect();
        Ok(CoordImage {
            width,
            height,
            pixels,
        })
    }

    /// Two draws of the mesh with the render's state but the fragment entries `fs` into
    /// `Rgba32Float` targets cleared to `(0, 0, 0, -1)` (no fragment writes `w = -1`).
    #[allow(
        clippy::too_many_arguments,
        reason = "private: the two query readbacks"
    )]
    async fn query_draws(
        &self,
        module: &wgpu::ShaderModule,
        layout: &wgpu::BindGroupLayout,
        (vs, fs): (&str, [&str; 2]),
        attrs: &[wgpu::VertexAttribute],
        stride: u64,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<[Image; 2], Error> {
        let format = wgpu::TextureFormat::Rgba32Float;
        color_target_check(&self.ctx, format)?;
        // Single-sample and unblended: a query is a pixel's own fragment, not a mix.
        let options = RenderOptions {
            color_format: format,
            sample_count: 1,
            blend: None,
            ..self.options.clone()
        };
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: stride,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: attrs,
        })];
        let pipelines = self
            .ctx
            .scoped_async("render query pipelines", || {
                let d = self.ctx.device();
                fs.map(|fs| make_pipeline(d, layout, module, (vs, fs), &buffers, &options))
            })
            .await?;
        let none = Color::new(0.0, 0.0, 0.0, -1.0);
        let q = self
            .offscreen(&pipelines[0], 1, format, width, height, view_proj, none)
            .await?;
        let f = self
            .offscreen(&pipelines[1], 1, format, width, height, view_proj, none)
            .await?;
        Ok([q, f])
    }

    /// Draws with `pipeline` (built for `samples` samples a pixel) into a new `format` target
    /// cleared to `clear` and reads it back; a multisampled draw goes to a multisampled target
    /// resolved into the one read.
    #[allow(
        clippy::too_many_arguments,
        reason = "private: the target's whole description"
    )]
    async fn offscreen(
        &self,
        pipeline: &wgpu::RenderPipeline,
        samples: u32,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Image, Error> {
        let ctx = &self.ctx;
        ctx.check_texture("offscreen target", width, height)?;
        let bpp = readable(format)?;
        if samples > 1
            && !ctx
                .format_features(format)
                .flags
                .contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
        {
            return Err(Error::Unsupported(format!(
                "resolving a multisampled {format:?} target on {} (render with Rgba8Unorm or \
                 Rgba16Float, or draw into your own pass)",
                ctx.describe()
            )));
        }
        let row = (width * bpp).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback_size = u64::from(row) * u64::from(height);
        ctx.check_buffer("offscreen readback (bytes)", readback_size, false)?;
        self.set_camera(view_proj)?;
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let encoder = ctx
            .scoped_async("offscreen render", || {
                let d = ctx.device();
                let target = d.create_texture(&wgpu::TextureDescriptor {
                    label: Some("meshcolors offscreen"),
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                    view_formats: &[],
                });
                let view = target.create_view(&Default::default());
                let msaa = (samples > 1).then(|| {
                    d.create_texture(&wgpu::TextureDescriptor {
                        label: Some("meshcolors offscreen multisampled"),
                        size,
                        mip_level_count: 1,
                        sample_count: samples,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
                });
                let depth = self.options.depth_format.map(|df| {
                    d.create_texture(&wgpu::TextureDescriptor {
                        label: Some("meshcolors offscreen depth"),
                        size,
                        mip_level_count: 1,
                        sample_count: samples,
                        dimension: wgpu::TextureDimension::D2,
                        format: df,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
                });
                let readback = d.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("meshcolors offscreen readback"),
                    size: readback_size,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let mut enc = d.create_command_encoder(&Default::default());
                {
                    let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: Some("meshcolors offscreen"),
                        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                            view: msaa.as_ref().unwrap_or(&view),
                            depth_slice: None,
                            resolve_target: msaa.as_ref().map(|_| &view),
                            ops: wgpu::Operations {
                                load: wgpu::LoadOp::Clear(wgpu::Color {
                                    r: f64::from(clear.x),
                                    g: f64::from(clear.y),
                                    b: f64::from(clear.z),
                                    a: f64::from(clear.w),
                                }),
                                store: wgpu::StoreOp::Store,
                            },
                        })],
                        depth_stencil_attachment: depth.as_ref().map(|v| {
                            wgpu::RenderPassDepthStencilAttachment {
                                view: v,
                                depth_ops: Some(wgpu::Operations {
                                    load: wgpu::LoadOp::Clear(1.0),
                                    store: wgpu::StoreOp::Discard,
                                }),
                                stencil_ops: None,
                            }
                        }),
                        timestamp_writes: None,
                        occlusion_query_set: None,
                        multiview_mask: None,
                    });
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, &self.bind_group, &[]);
                    pass.set_vertex_buffer(0, self.vertices.slice(..));
                    pass.draw(0..self.vertex_count, 0..1);
                }
                enc.copy_texture_to_buffer(
                    target.as_image_copy(),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &readback,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(row),
                            rows_per_image: Some(height),
                        },
                    },
                    size,
                );
                (enc, readback)
            })
            .await?;
        let (enc, readback) = encoder;
        ctx.submit_and_wait_async("offscreen render", enc).await?;
        let bytes = ctx.read_buffer_async(&readback, readback_size).await?;
        let mut pixels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            let r = &bytes[(y * row) as usize..][..(width * bpp) as usize];
            for px in r.chunks_exact(bpp as usize) {
                pixels.push(decode_pixel(format, px));
            }
        }
        Ok(Image {
            width,
            height,
            pixels,
        })
    }
}

fn decode_pixel(format: wgpu::TextureFormat, px: &[u8]) -> Color {
    use wgpu::TextureFormat as F;
    match format {
        F::Rgba8Unorm => Color::from_array(std::array::from_fn(|c| f32::from(px[c]) / 255.0)),
        F::Rgba16Float => Color::from_array(std::array::from_fn(|c| {
            f16_to_f32(u16::from_le_bytes([px[2 * c], px[2 * c + 1]]))
        })),
        _ => Color::from_array(std::array::from_fn(|c| {
            f32::from_le_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
        })),
    }
}

/// IEEE half to single, exactly (every half is a single).
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let e = i32::from((h >> 10) & 0x1f);
    let m = f32::from(h & 0x3ff);
    match e {
        0 => sign * m * (2.0f32).powi(-24),
        31 if m == 0.0 => sign * f32::INFINITY,
        31 => f32::NAN,
        _ => sign * (1.0 + m / 1024.0) * (2.0f32).powi(e - 15),
    }
}

pub(crate) fn make_pipeline(
    d: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
    (vs, fs): (&str, &str),
    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
    options: &RenderOptions,
) -> wgpu::RenderPipeline {
    let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("meshcolors render"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("meshcolors render"),
        layout: Some(&pl),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: options.cull_mode,
            ..Default::default()
        },
        depth_stencil: options.depth_format.map(|format| wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(options.depth_write),
            depth_compare: Some(options.depth_compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: options.sample_count,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: options.color_format,
                blend: options.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_decode_exactly() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x3555), 0.333_251_95);
        assert_eq!(f16_to_f32(0x0001), 2.0f32.powi(-24));
        assert_eq!(f16_to_f32(0x7bff), 65504.0);
        assert_eq!(f16_to_f32(0x7c00), f32::INFINITY);
        assert!(f16_to_f32(0x7e00).is_nan());
    }
}
