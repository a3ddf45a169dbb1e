//! [`Renderer`]: draws a mesh with mesh colors into the caller's render pass (several views and
//! instances a frame), or offscreen into a [`Frame`].
//!
//! # Shape
//! As the ecosystem's renderers (glyphon, egui-wgpu): built from the caller's device and queue
//! ([`Renderer::from_device`]) with the state of the pass it will draw into
//! ([`RenderTarget`]: color format, optional `wgpu::DepthStencilState`, a
//! `wgpu::MultisampleState`, an optional blend state); [`Renderer::prepare`] writes the frame's
//! per-view data ([`View`]: a camera, optionally a viewport) and per-instance model transforms
//! ([`Instance`]) before the pass; [`Renderer::draw`] records one view's draw of every instance
//! into the caller's `&mut wgpu::RenderPass`. Each view has its own slot in a uniform buffer,
//! bound with a dynamic offset, so two draws of one submission see their own cameras (a
//! single camera buffer written through the queue would give both the last one).
//!
//! # Composable
//! The fragment stage is the built-in one (`fs_exact` / `fs_hw` of
//! [`meshcolors_gpu::shaders`]) or the caller's ([`RenderOptions::fragment`]): WGSL that
//! receives [`McFragment`](Renderer::fragment_prelude) (barycentrics or 4D coordinate, face,
//! world normal, world position) and calls the mesh-colors library (`mc_sample_exact`,
//! `mc_sample_hardware`, the lod helpers), which the renderer prepends at group 0 with the
//! input structs ([`Renderer::fragment_prelude`]). The same library is what
//! [`crate::ExactShading`] / [`crate::HardwareShading`] bind for a caller's own pipeline; the
//! renderer's exact path is built on [`crate::ExactShading`].
//!
//! # Design
//! One pipeline, for the one path the renderer was built for; only that path's data is
//! uploaded, and the coarser levels only when the scene minifies (`mips`). The vertex stage
//! (`render_vertex.wgsl`) is the renderer's: per corner the position, the barycentrics (exact)
//! or the layout's 4D coordinate (hardware), the face and the face's normal; per instance the
//! model and normal matrices; per view the view-projection. With the identity model the clip
//! positions are those of the built-in shaders' own vertex entries bit for bit, so the exact
//! path still equals the CPU, and the hardware path the texture-unit model, pixel for pixel.
//! The fragment shader takes the level of detail from the screen derivatives of `(b1, b2)` times
//! `R`, as [`meshcolors::filter::lod_from_footprint`].

use glam::{Mat3, Mat4, Vec3};
use meshcolors::{Color, Error, Filter, MipChain};
use meshcolors_gpu::check_anisotropic_options;
use meshcolors_gpu::frame::{Filtered, check_readback};
use meshcolors_gpu::scene::{exact_vertices, hardware_vertices};
use meshcolors_gpu::{CoordFrame, ExactVertex, Frame, HwVertex, Instance, QueryFrame, View};

use crate::context::buffer_with_data;
use crate::hardware::HardwareOptions;
use crate::readback::{read_texture_async, readback_format};
use crate::render_hardware::HardwareScene;
use crate::target::TargetTextures;
use crate::{ExactShading, GpuContext, GpuPath, ShadingOptions, check_buffer_size};

// `Renderer::with_render_mesh`: a child module, so that it sets the vertex buffers.
#[path = "render_mesh.rs"]
mod render_mesh;

/// The renderer's vertex stage (`mc_vs_exact`, `mc_vs_hardware`).
const VERTEX_WGSL: &str = meshcolors_gpu::shaders::RENDER_VERTEX;

/// The bind group index of the mesh-color data in the renderer's pipelines, the `@group` of the
/// library [`Renderer::fragment_prelude`] declares.
pub const SHADING_GROUP: u32 = 0;

/// The bind group index of the per-view uniform (read by the vertex stage only).
const VIEW_GROUP: u32 = 1;

/// The pass a [`Renderer`] draws into: what its pipeline fixes.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderTarget {
    /// The color target's format. sRGB formats (`Rgba8UnormSrgb`, `Bgra8UnormSrgb`) encode
    /// the shader's linear output, as for any wgpu pipeline. With `Rgba32Uint` the built-in
    /// fragment shaders write the bit patterns of their `f32` colors (the shaders' `_bits`
    /// entries), which [`read_texture`](crate::read_texture) and the offscreen renders read
    /// back as those colors: every bit, where `Rgba32Float` is no render target
    /// ([`RenderTarget::exact`]); a caller's own fragment shader then writes `vec4<u32>`.
    pub color_format: wgpu::TextureFormat,
    /// The depth (and stencil) state, `None` for a pass without a depth attachment.
    pub depth_stencil: Option<wgpu::DepthStencilState>,
    /// Samples per pixel: 1 or 4, WebGPU's two counts. The fragment shader runs once per
    /// pixel, so a pixel whose samples are all covered by one face gets the bits of the
    /// single-sample render.
    pub multisample: wgpu::MultisampleState,
    /// The color target's blend state, `None` to replace.
    pub blend: Option<wgpu::BlendState>,
}

impl RenderTarget {
    /// `color_format`, no depth, one sample, no blending.
    pub fn new(color_format: wgpu::TextureFormat) -> Self {
        RenderTarget {
            color_format,
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            blend: None,
        }
    }

    /// With a depth attachment of `format`: test `Less`, writes on.
    pub fn with_depth(mut self, format: wgpu::TextureFormat) -> Self {
        self.depth_stencil = Some(wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        });
        self
    }

    /// With `count` samples per pixel.
    pub fn with_samples(mut self, count: u32) -> Self {
        self.multisample.count = count;
        self
    }

    /// With `blend`.
    pub fn with_blend(mut self, blend: wgpu::BlendState) -> Self {
        self.blend = Some(blend);
        self
    }

    /// Samples per pixel.
    pub fn sample_count(&self) -> u32 {
        self.multisample.count
    }

    /// The depth attachment's format, if any.
    pub fn depth_format(&self) -> Option<wgpu::TextureFormat> {
        self.depth_stencil.as_ref().map(|d| d.format)
    }

    /// [`RenderTarget::default`] with the color format that keeps every bit of the built-in
    /// fragment shaders' `f32` colors on `ctx`'s device: `Rgba32Float` where it is a render
    /// target, else `Rgba32Uint` holding their bit patterns (wgpu's GL backend on llvmpipe
    /// has no `Rgba32Float` target; every GL ES 3.0 device renders to `Rgba32Uint`). What a
    /// comparison with the CPU reference renders into.
    pub fn exact(ctx: &GpuContext) -> Self {
        RenderTarget {
            color_format: exact_color_format(ctx),
            ..RenderTarget::default()
        }
    }
}

/// `Rgba32Float` where `ctx` renders to it, else `Rgba32Uint` (see [`RenderTarget::exact`]).
fn exact_color_format(ctx: &GpuContext) -> wgpu::TextureFormat {
    let f32_target = ctx
        .format_features(wgpu::TextureFormat::Rgba32Float)
        .allowed_usages
        .contains(wgpu::TextureUsages::RENDER_ATTACHMENT);
    if f32_target {
        wgpu::TextureFormat::Rgba32Float
    } else {
        wgpu::TextureFormat::Rgba32Uint
    }
}

/// The built-in fragment entry `entry` for a target of `format`: its `_bits` twin for
/// `Rgba32Uint` (see [`RenderTarget::color_format`]).
fn builtin_entry(entry: &str, format: wgpu::TextureFormat) -> String {
    if format == wgpu::TextureFormat::Rgba32Uint {
        format!("{entry}_bits")
    } else {
        entry.to_owned()
    }
}

impl Default for RenderTarget {
    /// `Rgba32Float` color (the tests' exact readback), `Depth32Float` depth with `Less` and
    /// writes, one sample, no blending.
    fn default() -> Self {
        RenderTarget::new(wgpu::TextureFormat::Rgba32Float)
            .with_depth(wgpu::TextureFormat::Depth32Float)
    }
}

/// A caller's fragment shader for the [`Renderer`]: WGSL whose entry point `entry_point` takes
/// `McFragment` (exact path) or `McHardwareFragment` (hardware path) and writes location 0.
/// The renderer prepends [`Renderer::fragment_prelude`] (the mesh-colors library at
/// [`SHADING_GROUP`] and the input structs), so the text declares neither. The shader's own
/// resources (lights, materials) are its bind groups from [`FIRST_USER_GROUP`] on, which the
/// renderer sets in every draw (update them through the queue, as any uniform).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FragmentShader {
    /// The WGSL.
    pub wgsl: String,
    /// The `@fragment` entry point.
    pub entry_point: String,
    /// The shader's bind groups with their layouts, at groups [`FIRST_USER_GROUP`],
    /// `FIRST_USER_GROUP + 1`, ... (up to the device's `max_bind_groups`).
    pub bind_groups: Vec<(wgpu::BindGroupLayout, wgpu::BindGroup)>,
}

impl FragmentShader {
    /// `wgsl` with the entry point `entry_point`, no bind groups of its own.
    pub fn new(wgsl: impl Into<String>, entry_point: impl Into<String>) -> Self {
        FragmentShader {
            wgsl: wgsl.into(),
            entry_point: entry_point.into(),
            bind_groups: Vec::new(),
        }
    }

    /// With `bind_group` (of `layout`) at the next group from [`FIRST_USER_GROUP`] on.
    pub fn with_bind_group(
        mut self,
        layout: wgpu::BindGroupLayout,
        bind_group: wgpu::BindGroup,
    ) -> Self {
        self.bind_groups.push((layout, bind_group));
        self
    }
}

/// The first bind group index of a [`FragmentShader`]'s own bind groups (after the mesh
/// colors' at [`SHADING_GROUP`] and the renderer's per-view uniform).
pub const FIRST_USER_GROUP: u32 = 2;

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
    /// The pass drawn into: color format, depth state, multisampling, blending.
    /// [`Renderer::draw`] needs a pass with those attachments; the offscreen renders make
    /// them (a multisampled target is resolved before it is read: the color format must
    /// support resolving, `Rgba8Unorm`, `Rgba8UnormSrgb` and `Rgba16Float` do,
    /// `Rgba32Float` does not in WebGPU).
    pub target: RenderTarget,
    /// Faces to cull, `None` for none (the default: an OBJ's winding is not known).
    pub cull_mode: Option<wgpu::Face>,
    /// Layout choices of the hardware path (ignored by the exact path).
    pub hardware: HardwareOptions,
    /// Hardware anisotropic filtering with this clamp (1 to 16; `None`, the default: off).
    /// Only on the hardware path, with [`Filter::Trilinear`] and a layout of one mip (tight
    /// levels), on a device with anisotropic filtering: the fragment shader (`fs_hw_aniso`)
    /// picks the levels as the CPU texture-unit model's rule does (`lod - log2(N)`) and reads
    /// each with `textureSampleGrad`, the device placing and weighing the probes (so it is
    /// not bit-equal to the model: lavapipe filters an ellipse with Gaussian weights).
    pub anisotropic: Option<u16>,
    /// The caller's fragment shader, `None` (the default) for the built-in one.
    pub fragment: Option<FragmentShader>,
}

impl RenderOptions {
    /// [`RenderOptions::default`] with [`RenderTarget::exact`]: the options whose renders keep
    /// every `f32` bit on `ctx`'s device, for comparing them with the CPU reference.
    pub fn exact(ctx: &GpuContext) -> Self {
        RenderOptions {
            target: RenderTarget::exact(ctx),
            ..RenderOptions::default()
        }
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            path: GpuPath::Exact,
            filter: Filter::Trilinear,
            mips: true,
            target: RenderTarget::default(),
            cull_mode: None,
            hardware: HardwareOptions::default(),
            anisotropic: None,
            fragment: None,
        }
    }
}

/// The vertex-buffer form of `instance`; `None` when the model or its normal matrix is not
/// finite (a singular model).
fn instance_raw(instance: &Instance) -> Option<InstanceRaw> {
    let n = Mat3::from_mat4(instance.model).inverse().transpose();
    let ok = instance.model.is_finite() && n.is_finite();
    ok.then(|| InstanceRaw {
        model: instance.model.to_cols_array_2d(),
        normal: [n.x_axis, n.y_axis, n.z_axis].map(|c| c.extend(0.0).to_array()),
    })
}

/// An [`Instance`] as `render_vertex.wgsl`'s `McInstance` reads it (locations 4 to 10).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct InstanceRaw {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 3],
}

/// Whether `options`' sample count is one WebGPU has: [`Error::Unsupported`] if not.
fn check_sample_count_value(options: &RenderOptions) -> Result<(), Error> {
    let n = options.target.sample_count();
    if n != 1 && n != 4 {
        return Err(Error::Unsupported(format!(
            "sample count {n} (WebGPU offers 1 and 4)"
        )));
    }
    Ok(())
}

/// Whether `options`' sample count works on `ctx` with its color (and depth) format:
/// [`Error::Unsupported`] naming why not.
fn check_sample_count(ctx: &GpuContext, options: &RenderOptions) -> Result<(), Error> {
    check_sample_count_value(options)?;
    let n = options.target.sample_count();
    let formats = std::iter::once(options.target.color_format).chain(options.target.depth_format());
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

/// Whether `options` can render anisotropically on `ctx`: [`Error::Unsupported`] naming why
/// not (no anisotropic filtering on the device, or what
/// [`meshcolors_gpu::check_anisotropic_options`] refuses). `Ok` for `anisotropic: None`.
pub fn check_anisotropic(ctx: &GpuContext, options: &RenderOptions) -> Result<(), Error> {
    check_anisotropic_options(options.anisotropic, options.path, options.filter)?;
    if options.anisotropic.is_none() {
        return Ok(());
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

#[derive(Debug)]
enum Scene {
    Exact {
        shading: ExactShading,
        /// The built-in fragment shaders (`fs_exact`, and the query entries).
        module: wgpu::ShaderModule,
    },
    // Boxed: the hardware scene carries its layout.
    Hardware(Box<HardwareScene>),
}

impl Scene {
    /// The mesh-color bind group layout (group 0).
    fn layout(&self) -> &wgpu::BindGroupLayout {
        match self {
            Scene::Exact { shading, .. } => shading.layout(),
            Scene::Hardware(hw) => &hw.layout,
        }
    }

    fn bind_group(&self) -> &wgpu::BindGroup {
        match self {
            Scene::Exact { shading, .. } => shading.bind_group(),
            Scene::Hardware(hw) => &hw.bind_group,
        }
    }

    /// The built-in fragment module.
    fn module(&self) -> &wgpu::ShaderModule {
        match self {
            Scene::Exact { module, .. } => module,
            Scene::Hardware(hw) => &hw.module,
        }
    }

    /// The vertex entry, slot 0's stride and attributes.
    fn vertex(&self) -> (&'static str, u64, &'static [wgpu::VertexAttribute]) {
        const EXACT: [wgpu::VertexAttribute; 3] =
            wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32];
        const HARDWARE: [wgpu::VertexAttribute; 3] =
            wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4, 2 => Uint32];
        match self {
            Scene::Exact { .. } => (
                "mc_vs_exact",
                std::mem::size_of::<ExactVertex>() as u64,
                &EXACT,
            ),
            Scene::Hardware(_) => (
                "mc_vs_hardware",
                std::mem::size_of::<HwVertex>() as u64,
                &HARDWARE,
            ),
        }
    }

    /// The library and input structs a caller's fragment shader gets.
    fn prelude(&self) -> String {
        match self {
            Scene::Exact { .. } => {
                meshcolors_gpu::shaders::exact_library(SHADING_GROUP) + fragment_inputs()
            }
            Scene::Hardware(hw) => {
                meshcolors_gpu::shaders::hardware_library(SHADING_GROUP, hw.single_page)
                    + fragment_inputs()
            }
        }
    }
}

/// The input structs of `render_vertex.wgsl` (between its markers).
fn fragment_inputs() -> &'static str {
    let begin = "// MC_FRAGMENT_INPUTS_BEGIN\n";
    let start = VERTEX_WGSL.find(begin).map_or(0, |i| i + begin.len());
    let end = VERTEX_WGSL
        .find("// MC_FRAGMENT_INPUTS_END")
        .unwrap_or(VERTEX_WGSL.len());
    &VERTEX_WGSL[start..end]
}

/// What [`Renderer::prepare`] wrote: a uniform slot per view and the instances.
#[derive(Debug)]
struct Prepared {
    views: wgpu::Buffer,
    view_group: wgpu::BindGroup,
    view_capacity: usize,
    viewports: Vec<Option<[f32; 4]>>,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    instance_count: u32,
}

/// Draws one mesh with mesh colors, in several views and instances a frame.
#[derive(Debug)]
pub struct Renderer {
    device: wgpu::Device,
    /// The context of [`Renderer::new`]: the offscreen renders submit and read back through it.
    ctx: Option<GpuContext>,
    options: RenderOptions,
    pipeline: wgpu::RenderPipeline,
    vertex_module: wgpu::ShaderModule,
    view_layout: wgpu::BindGroupLayout,
    /// Bytes between two views' uniform slots (the device's dynamic-offset alignment).
    view_stride: u64,
    vertices: wgpu::Buffer,
    normals: wgpu::Buffer,
    vertex_count: u32,
    /// One identity instance, for the offscreen renders.
    identity: wgpu::Buffer,
    prepared: Option<Prepared>,
    scene: Scene,
}

fn check_positions(chain: &MipChain, positions: &[Vec3]) -> Result<(), Error> {
    meshcolors_gpu::scene::check_positions(chain.topology(), positions)
}

/// Per corner of a triangle list (three positions a face), the face's unit normal (zero for a
/// degenerate face): `(p1 - p0) x (p2 - p0)`, counter-clockwise front.
pub(crate) fn face_normals(corners: &[Vec3]) -> Vec<[f32; 3]> {
    corners
        .chunks_exact(3)
        .flat_map(|t| {
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            [n.to_array(); 3]
        })
        .collect()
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

fn view_layout_entry() -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: true,
            min_binding_size: wgpu::BufferSize::new(64),
        },
        count: None,
    }
}

impl Renderer {
    /// Uploads what `options` needs of `chain`, with one position per vertex, and builds the
    /// one pipeline of `options.path`, blocking ([`Renderer::new_async`] run to completion;
    /// native only).
    ///
    /// Errors: [`Error::LengthMismatch`] / [`Error::NonFinite`] for bad positions,
    /// [`Error::TooLarge`] over a device limit, [`Error::Unsupported`] for a format the
    /// device cannot render to or filter, a sample count it does not have, and for an
    /// anisotropic mode the device or the options cannot do ([`check_anisotropic`]),
    /// [`Error::Backend`] for device failures (a caller's fragment shader that does not
    /// compile among them).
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
        color_target_check(ctx, options.target.color_format)?;
        check_anisotropic(ctx, &options)?;
        check_sample_count(ctx, &options)?;
        if let GpuPath::Hardware(format) = options.path {
            crate::check_filterable(ctx, format)?;
        }
        let (d, q) = (ctx.device(), ctx.queue());
        // One set of error scopes around the whole creation (`scoped_async` checks the
        // device's health before and after).
        let mut r = ctx
            .scoped_async("renderer", || Self::build(d, q, chain, positions, options))
            .await??;
        r.ctx = Some(ctx.clone());
        Ok(r)
    }

    /// A renderer on the caller's device, for drawing into the caller's passes
    /// ([`Renderer::prepare`], [`Renderer::draw`]), as glyphon's and egui-wgpu's are made:
    /// synchronous, nothing awaited or blocked on (the same on native and in a browser), no
    /// handler installed and no error scope pushed. The checks that need no device call come
    /// back typed, as for [`Renderer::new`]; what goes wrong in the device's own calls (out of
    /// memory, a fragment shader that does not compile, a format the device cannot render to
    /// or multisample: its format support is not known without its adapter) is the device's
    /// error, seen by the caller's error scopes around this call or by the device's
    /// uncaptured-error handler, as for the caller's own creations. The offscreen renders need
    /// a [`GpuContext`] ([`Renderer::new`]).
    ///
    /// Errors: [`Error::LengthMismatch`] / [`Error::NonFinite`] for bad positions,
    /// [`Error::TooLarge`] over a device limit, [`Error::Unsupported`] for a texel format the
    /// device's features do not make filterable, a sample count other than 1 and 4, and
    /// anisotropic options the renderer cannot do.
    pub fn from_device(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        positions: &[Vec3],
        options: RenderOptions,
    ) -> Result<Self, Error> {
        if let GpuPath::Hardware(format) = options.path {
            crate::hardware::check_filterable_on(device, format)?;
        }
        Self::build(device, queue, chain, positions, options)
    }

    /// [`Renderer::from_device`] after the format checks (the adapter's, or the guaranteed
    /// ones of the device's features); error scopes are the caller's.
    fn build(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        positions: &[Vec3],
        options: RenderOptions,
    ) -> Result<Self, Error> {
        check_positions(chain, positions)?;
        check_anisotropic_options(options.anisotropic, options.path, options.filter)?;
        check_sample_count_value(&options)?;
        let user_groups = options.fragment.as_ref().map_or(0, |f| f.bind_groups.len());
        let max_groups = device.limits().max_bind_groups;
        if FIRST_USER_GROUP as usize + user_groups > max_groups as usize {
            return Err(Error::Unsupported(format!(
                "{user_groups} bind groups of the fragment shader from group {FIRST_USER_GROUP} \
                 (the device has {max_groups})"
            )));
        }
        let topo = chain.topology();
        let faces = topo.face_count();
        let vertex_count = u64::from(faces) * 3;
        if vertex_count > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "vertex count",
                size: vertex_count,
                limit: u64::from(u32::MAX),
            });
        }
        let limits = device.limits();
        let stride = std::mem::size_of::<HwVertex>().max(std::mem::size_of::<ExactVertex>());
        check_buffer_size(
            &limits,
            "vertex buffer (bytes)",
            vertex_count * stride as u64,
            false,
        )?;
        let (scene, vertex_bytes) = match options.path {
            GpuPath::Exact => {
                let shading = ShadingOptions {
                    group: SHADING_GROUP,
                    filter: options.filter,
                    mips: options.mips,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                };
                let shading = ExactShading::create(device, queue, chain, shading)?;
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors exact"),
                    source: wgpu::ShaderSource::Wgsl(meshcolors_gpu::shaders::EXACT.into()),
                });
                let verts = exact_vertices(topo, positions);
                let bytes = bytemuck::cast_slice(&verts).to_vec();
                (Scene::Exact { shading, module }, bytes)
            }
            GpuPath::Hardware(format) => {
                let hw = HardwareScene::new(device, queue, chain, format, &options)?;
                let verts = hardware_vertices(topo, positions, &hw.data.layout)?;
                let bytes = bytemuck::cast_slice(&verts).to_vec();
                (Scene::Hardware(Box::new(hw)), bytes)
            }
        };
        let corners: Vec<Vec3> = (0..faces)
            .flat_map(|f| topo.face(f).map(|v| positions[v as usize]))
            .collect();
        let normals = face_normals(&corners);
        // The dynamic offsets of the view slots must be multiples of this (256 on most devices).
        let view_stride = u64::from(limits.min_uniform_buffer_offset_alignment).max(64);
        let built = {
            let buffer =
                |label, data: &[u8], usage| buffer_with_data(device, queue, label, data, usage);
            let vertices = buffer(
                "meshcolors vertices",
                &vertex_bytes,
                wgpu::BufferUsages::VERTEX,
            );
            let normals = buffer(
                "meshcolors normals",
                bytemuck::cast_slice(&normals),
                wgpu::BufferUsages::VERTEX,
            );
            // The identity's normal matrix is the identity: `raw` is `Some`.
            let raw =
                [instance_raw(&Instance::IDENTITY).unwrap_or_else(bytemuck::Zeroable::zeroed)];
            let identity = buffer(
                "meshcolors identity instance",
                bytemuck::cast_slice(&raw),
                wgpu::BufferUsages::VERTEX,
            );
            let vertex_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("meshcolors render vertex"),
                source: wgpu::ShaderSource::Wgsl(VERTEX_WGSL.into()),
            });
            let view_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("meshcolors views"),
                entries: &[view_layout_entry()],
            });
            let own = options.fragment.as_ref().map(|f| {
                let src = scene.prelude() + &f.wgsl;
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors caller's fragment shader"),
                    source: wgpu::ShaderSource::Wgsl(src.into()),
                });
                (module, f.entry_point.as_str())
            });
            let builtin = builtin_entry(
                match &scene {
                    Scene::Exact { .. } => "fs_exact",
                    Scene::Hardware(hw) => hw.fragment,
                },
                options.target.color_format,
            );
            let user: Vec<wgpu::BindGroupLayout> = options
                .fragment
                .iter()
                .flat_map(|f| f.bind_groups.iter().map(|(l, _)| l.clone()))
                .collect();
            let fragment = own
                .as_ref()
                .map_or((scene.module(), builtin.as_str(), &[][..]), |(m, e)| {
                    (m, *e, &user[..])
                });
            let pipeline = make_pipeline(
                device,
                (&vertex_module, &view_layout, &scene),
                fragment,
                &options.target,
                options.cull_mode,
            );
            (
                vertices,
                normals,
                identity,
                vertex_module,
                view_layout,
                pipeline,
            )
        };
        let (vertices, normals, identity, vertex_module, view_layout, pipeline) = built;
        Ok(Renderer {
            device: device.clone(),
            ctx: None,
            options,
            pipeline,
            vertex_module,
            view_layout,
            view_stride,
            vertices,
            normals,
            vertex_count: vertex_count as u32,
            identity,
            prepared: None,
            scene,
        })
    }

    /// The options it was built with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Bytes of mesh-color data uploaded (not counting vertices).
    pub fn uploaded_bytes(&self) -> u64 {
        match &self.scene {
            Scene::Exact { shading, .. } => shading.uploaded_bytes(),
            Scene::Hardware(h) => h.data.bytes,
        }
    }

    /// What the renderer prepends to a caller's [`FragmentShader`]: the mesh-colors library at
    /// [`SHADING_GROUP`] (exact path: `mc_sample_exact`, `mc_sample_exact_with`,
    /// `mc_fragment_lod`, `mc_lod`; hardware path: `mc_sample_hardware`,
    /// `mc_hardware_fragment_lod`, `mc_hardware_lod`; see
    /// [`meshcolors_gpu::shaders::exact_library`] / [`meshcolors_gpu::shaders::hardware_library`])
    /// and the fragment inputs:
    /// ```wgsl
    /// struct McFragment {              // exact path
    ///     @builtin(position) clip: vec4<f32>,
    ///     @location(0) bary: vec3<f32>,                // (b0, b1, b2) on the color face
    ///     @location(1) @interpolate(flat) face: u32,
    ///     @location(2) normal: vec3<f32>,              // world space, not normalized
    ///     @location(3) world: vec3<f32>,               // world-space position
    /// }
    /// struct McHardwareFragment {      // hardware path: `coord: vec4<f32>` at location 0
    ///     ...
    /// }
    /// ```
    /// A shader that calls `mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary))`
    /// gets the bits of the built-in `fs_exact`.
    pub fn fragment_prelude(&self) -> String {
        self.scene.prelude()
    }

    /// Writes this frame's views (a uniform slot each) and instances, through `queue`, for the
    /// [`Renderer::draw`]s recorded after it (queue writes land before the next submission, so
    /// prepare once per frame, before submitting its passes). Grows its buffers on the
    /// renderer's device when a frame has more views or instances than the last (no error
    /// scope: a failure there reaches the device's handlers, as the caller's own creations).
    ///
    /// Errors: [`Error::NonFinite`] for a view or instance that is not finite (an instance
    /// whose model is singular has no normal matrix), before anything is written.
    pub fn prepare(
        &mut self,
        queue: &wgpu::Queue,
        views: &[View],
        instances: &[Instance],
    ) -> Result<(), Error> {
        if let Some(i) = views.iter().position(|v| {
            !v.view_proj.is_finite() || v.viewport.is_some_and(|p| p.iter().any(|x| !x.is_finite()))
        }) {
            return Err(Error::NonFinite {
                what: "view",
                index: i,
            });
        }
        let raw = instances
            .iter()
            .enumerate()
            .map(|(i, inst)| {
                instance_raw(inst).ok_or(Error::NonFinite {
                    what: "instance model matrix",
                    index: i,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let d = &self.device;
        let (view_cap, inst_cap) = self
            .prepared
            .as_ref()
            .map_or((0, 0), |p| (p.view_capacity, p.instance_capacity));
        let view_capacity = view_cap.max(views.len()).max(1);
        let instance_capacity = inst_cap.max(instances.len()).max(1);
        if view_capacity > view_cap || instance_capacity > inst_cap {
            let views_buf = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("meshcolors views"),
                size: self.view_stride * view_capacity as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let instances_buf = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("meshcolors instances"),
                size: (std::mem::size_of::<InstanceRaw>() * instance_capacity) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let view_group = self.view_group(&views_buf);
            self.prepared = Some(Prepared {
                views: views_buf,
                view_group,
                view_capacity,
                viewports: Vec::new(),
                instances: instances_buf,
                instance_capacity,
                instance_count: 0,
            });
        }
        let Some(p) = self.prepared.as_mut() else {
            unreachable!("prepared above");
        };
        for (k, v) in views.iter().enumerate() {
            queue.write_buffer(
                &p.views,
                self.view_stride * k as u64,
                bytemuck::bytes_of(&v.view_proj),
            );
        }
        if !raw.is_empty() {
            queue.write_buffer(&p.instances, 0, bytemuck::cast_slice(&raw));
        }
        p.viewports = views.iter().map(|v| v.viewport).collect();
        p.instance_count = raw.len() as u32;
        Ok(())
    }

    /// Views written by the last [`Renderer::prepare`].
    pub fn view_count(&self) -> usize {
        self.prepared.as_ref().map_or(0, |p| p.viewports.len())
    }

    /// Records the draw of every prepared instance through prepared view `view` into `pass`
    /// (whose attachments are those of [`RenderOptions::target`]): sets the renderer's
    /// pipeline, its bind groups 0 and 1, its vertex buffers 0 to 2 and the view's viewport,
    /// if it has one. Several draws in one pass (or in passes of one submission) each see their
    /// own view.
    ///
    /// Errors: [`Error::TooLarge`] for a view past those prepared (nothing recorded).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, view: usize) -> Result<(), Error> {
        let Some(p) = self.prepared.as_ref().filter(|p| view < p.viewports.len()) else {
            return Err(Error::TooLarge {
                what: "view index (views prepared)",
                size: view as u64,
                limit: self.view_count().saturating_sub(1) as u64,
            });
        };
        if let Some([x, y, w, h]) = p.viewports[view] {
            pass.set_viewport(x, y, w, h, 0.0, 1.0);
        }
        let offset = self.view_stride * view as u64;
        self.record(
            pass,
            &self.pipeline,
            (&p.view_group, offset as u32),
            (&p.instances, p.instance_count),
        );
        Ok(())
    }

    fn record(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        pipeline: &wgpu::RenderPipeline,
        (view_group, offset): (&wgpu::BindGroup, u32),
        (instances, count): (&wgpu::Buffer, u32),
    ) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(SHADING_GROUP, self.scene.bind_group(), &[]);
        pass.set_bind_group(VIEW_GROUP, view_group, &[offset]);
        // Only the main pipeline's layout has the caller's groups (the query pipelines run the
        // built-in fragment entries).
        if std::ptr::eq(pipeline, &self.pipeline) {
            let user = self.options.fragment.iter().flat_map(|f| &f.bind_groups);
            for (k, (_, group)) in user.enumerate() {
                pass.set_bind_group(FIRST_USER_GROUP + k as u32, group, &[]);
            }
        }
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, self.normals.slice(..));
        pass.set_vertex_buffer(2, instances.slice(..));
        pass.draw(0..self.vertex_count, 0..count);
    }

    fn view_group(&self, views: &wgpu::Buffer) -> wgpu::BindGroup {
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("meshcolors views"),
            layout: &self.view_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: views,
                    offset: 0,
                    size: wgpu::BufferSize::new(64),
                }),
            }],
        })
    }

    fn ctx(&self) -> Result<&GpuContext, Error> {
        self.ctx.as_ref().ok_or_else(|| {
            Error::Unsupported(
                "offscreen rendering of a renderer built by Renderer::from_device (it \
                 submits and reads back through a GpuContext: Renderer::new)"
                    .into(),
            )
        })
    }

    /// Renders into a new `width x height` target of the target's color format cleared to
    /// `clear` through `view_proj` (world to clip space, wgpu conventions: depth `0..1`), one
    /// identity instance, and reads it back (resolved first when multisampled), blocking
    /// ([`Renderer::render_offscreen_async`] run to completion; native only). The frame holds
    /// linear colors whatever the format: an sRGB target's codes are decoded.
    ///
    /// Errors: [`Error::NonFinite`] for a non-finite matrix, [`Error::TooLarge`] over the
    /// device's texture or buffer limits, [`Error::Unsupported`] for a format a [`Frame`]
    /// cannot hold or the device cannot resolve, and without a [`GpuContext`]
    /// ([`Renderer::from_device`]), [`Error::Backend`] for device failures.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn render_offscreen(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Frame, Error> {
        pollster::block_on(self.render_offscreen_async(width, height, view_proj, clear))
    }

    /// [`Renderer::render_offscreen`] awaiting the submission and the readback. Same
    /// errors, same frame.
    pub async fn render_offscreen_async(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Frame, Error> {
        self.offscreen(
            &self.pipeline,
            &self.options.target,
            (width, height),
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
    ) -> Result<QueryFrame, Error> {
        pollster::block_on(self.render_queries_offscreen_async(width, height, view_proj))
    }

    /// [`Renderer::render_queries_offscreen`] awaiting the submissions and readbacks.
    pub async fn render_queries_offscreen_async(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<QueryFrame, Error> {
        check_readback(self.options.path, Filtered::Queries)?;
        let entries = ["fs_exact_query", "fs_exact_face"];
        let [q, f] = self.query_draws(entries, width, height, view_proj).await?;
        QueryFrame::from_readback(&q, &f)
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
    ) -> Result<CoordFrame, Error> {
        pollster::block_on(self.render_coords_offscreen_async(width, height, view_proj))
    }

    /// [`Renderer::render_coords_offscreen`] awaiting the submissions and readbacks.
    pub async fn render_coords_offscreen_async(
        &self,
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<CoordFrame, Error> {
        check_readback(self.options.path, Filtered::Coords)?;
        let entries = ["fs_hw_query", "fs_hw_face"];
        let [q, f] = self.query_draws(entries, width, height, view_proj).await?;
        CoordFrame::from_readback(&q, &f, self.options.mips)
    }

    /// Two draws of the mesh with the render's state but the built-in fragment entries `fs`
    /// into targets of [`RenderTarget::exact`]'s format cleared to `(0, 0, 0, -1)` (no
    /// fragment writes `w = -1`).
    async fn query_draws(
        &self,
        fs: [&str; 2],
        width: u32,
        height: u32,
        view_proj: Mat4,
    ) -> Result<[Frame; 2], Error> {
        let ctx = self.ctx()?;
        let format = exact_color_format(ctx);
        color_target_check(ctx, format)?;
        // Single-sample and unblended: a query is a pixel's own fragment, not a mix.
        let target = RenderTarget {
            color_format: format,
            multisample: wgpu::MultisampleState::default(),
            blend: None,
            ..self.options.target.clone()
        };
        let pipelines = ctx
            .scoped_async("render query pipelines", || {
                fs.map(|fs| {
                    make_pipeline(
                        &self.device,
                        (&self.vertex_module, &self.view_layout, &self.scene),
                        (self.scene.module(), &builtin_entry(fs, format), &[]),
                        &target,
                        self.options.cull_mode,
                    )
                })
            })
            .await?;
        let none = Color::new(0.0, 0.0, 0.0, -1.0);
        let size = (width, height);
        let q = self
            .offscreen(&pipelines[0], &target, size, view_proj, none)
            .await?;
        let f = self
            .offscreen(&pipelines[1], &target, size, view_proj, none)
            .await?;
        Ok([q, f])
    }

    /// Draws with `pipeline` (built for `target`) into a new target cleared to `clear` and
    /// reads it back; a multisampled draw goes to a multisampled target resolved into the one
    /// read.
    async fn offscreen(
        &self,
        pipeline: &wgpu::RenderPipeline,
        target: &RenderTarget,
        (width, height): (u32, u32),
        view_proj: Mat4,
        clear: Color,
    ) -> Result<Frame, Error> {
        let ctx = self.ctx()?;
        if !view_proj.is_finite() {
            return Err(Error::NonFinite {
                what: "view-projection matrix",
                index: 0,
            });
        }
        ctx.check_texture("offscreen target", width, height)?;
        let format = target.color_format;
        readback_format(format)?;
        let samples = target.sample_count();
        if samples > 1
            && !ctx
                .format_features(format)
                .flags
                .contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
        {
            return Err(Error::Unsupported(format!(
                "resolving a multisampled {format:?} target on {} (render with Rgba8Unorm, \
                 Rgba8UnormSrgb or Rgba16Float, or draw into your own pass)",
                ctx.describe()
            )));
        }
        let (enc, textures) = ctx
            .scoped_async("offscreen render", || {
                let d = ctx.device();
                let textures = TargetTextures::new(d, target, width, height);
                let raw = [view_proj];
                let camera = buffer_with_data(
                    d,
                    ctx.queue(),
                    "meshcolors offscreen view",
                    bytemuck::cast_slice(&raw),
                    wgpu::BufferUsages::UNIFORM,
                );
                let view_group = self.view_group(&camera);
                let mut enc = d.create_command_encoder(&Default::default());
                // An `Rgba32Uint` target holds `f32` bits: it is cleared to their patterns.
                let value = |c: f32| {
                    if format == wgpu::TextureFormat::Rgba32Uint {
                        f64::from(c.to_bits())
                    } else {
                        f64::from(c)
                    }
                };
                let clear = wgpu::Color {
                    r: value(clear.x),
                    g: value(clear.y),
                    b: value(clear.z),
                    a: value(clear.w),
                };
                {
                    let mut pass = textures.begin_pass(&mut enc, clear);
                    self.record(&mut pass, pipeline, (&view_group, 0), (&self.identity, 1));
                }
                (enc, textures)
            })
            .await?;
        ctx.submit_and_wait_async("offscreen render", enc).await?;
        read_texture_async(ctx, textures.output()).await
    }
}

/// A pipeline of the renderer's vertex stage (`vertex_module`'s entry for `scene`'s path, the
/// view layout at group 1, the scene's layout at group 0) and `fragment`, for `target`.
fn make_pipeline(
    d: &wgpu::Device,
    (vertex_module, view_layout, scene): (&wgpu::ShaderModule, &wgpu::BindGroupLayout, &Scene),
    (fragment_module, fs, user): (&wgpu::ShaderModule, &str, &[wgpu::BindGroupLayout]),
    target: &RenderTarget,
    cull_mode: Option<wgpu::Face>,
) -> wgpu::RenderPipeline {
    let layouts: Vec<Option<&wgpu::BindGroupLayout>> = [scene.layout(), view_layout]
        .into_iter()
        .chain(user)
        .map(Some)
        .collect();
    let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("meshcolors render"),
        bind_group_layouts: &layouts,
        immediate_size: 0,
    });
    let (vs, stride, attrs) = scene.vertex();
    let normal = wgpu::vertex_attr_array![3 => Float32x3];
    let instance = wgpu::vertex_attr_array![
        4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4,
        8 => Float32x4, 9 => Float32x4, 10 => Float32x4
    ];
    let buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: stride,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: attrs,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &normal,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<InstanceRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &instance,
        }),
    ];
    d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("meshcolors render"),
        layout: Some(&pl),
        vertex: wgpu::VertexState {
            module: vertex_module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode,
            ..Default::default()
        },
        depth_stencil: target.depth_stencil.clone(),
        multisample: target.multisample,
        fragment: Some(wgpu::FragmentState {
            module: fragment_module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: target.color_format,
                blend: target.blend,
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

    /// The vertex stage and the fragment inputs parse and validate: the stage alone, and the
    /// inputs beside each library with a fragment shader that reads every field.
    #[test]
    fn the_vertex_stage_and_the_fragment_prelude_validate() {
        let exact = "@fragment fn fs(v: McFragment) -> @location(0) vec4<f32> {
            let c = mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary));
            return c * dot(normalize(v.normal), v.world) + v.clip; }";
        let hw = "@fragment fn fs(v: McHardwareFragment) -> @location(0) vec4<f32> {
            let c = mc_sample_hardware(v.face, v.coord, mc_hardware_fragment_lod(v.face, v.coord));
            return c * dot(normalize(v.normal), v.world) + v.clip; }";
        let sources = [
            VERTEX_WGSL.to_string(),
            meshcolors_gpu::shaders::exact_library(SHADING_GROUP) + fragment_inputs() + exact,
            meshcolors_gpu::shaders::hardware_library(SHADING_GROUP, true) + fragment_inputs() + hw,
        ];
        for src in sources {
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::empty(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        }
        assert!(fragment_inputs().starts_with("// What the renderer's vertex stage"));
        assert!(fragment_inputs().contains("struct McHardwareFragment"));
        assert!(!fragment_inputs().contains("@vertex"));
    }

    #[test]
    fn instances_carry_the_normal_matrix_and_refuse_singular_models() {
        let m = Mat4::from_scale(Vec3::new(2.0, 1.0, 4.0));
        let raw = instance_raw(&Instance::new(m)).unwrap();
        assert_eq!(
            raw.normal,
            [
                [0.5, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 0.25, 0.0]
            ]
        );
        assert_eq!(raw.model, m.to_cols_array_2d());
        assert!(instance_raw(&Instance::new(Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)))).is_none());
        assert!(instance_raw(&Instance::new(Mat4::NAN)).is_none());
        let n = face_normals(&[Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ZERO, Vec3::X, Vec3::X]);
        assert_eq!(n[..3], [[0.0, 0.0, 1.0]; 3]);
        assert_eq!(n[3..], [[0.0; 3]; 3]);
    }
}
