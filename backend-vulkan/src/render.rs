//! [`Renderer`]: draws a mesh with mesh colors, recorded into the caller's command buffer
//! inside the caller's render pass ([`Renderer::set_render_pass`], [`Renderer::prepare`],
//! [`Renderer::record`]), or offscreen with readback ([`Renderer::render_offscreen`]).
//!
//! # Recording into the caller's render pass
//! - [`Renderer::set_render_pass`] builds the pipeline for subpass `subpass` of the caller's
//!   `VkRenderPass` (or any render pass compatible with it): its color attachment 0 has
//!   [`RenderTarget::sample_count`] samples (any format: the pipeline writes one `vec4<f32>`
//!   and the attachment converts it, sRGB encoding included); a depth attachment of that sample
//!   count when [`RenderTarget::depth_format`] is set (the test and write of
//!   [`RenderTarget::depth_compare`], [`RenderTarget::depth_write`]), none otherwise. Dynamic
//!   rendering instead: [`Renderer::set_dynamic_rendering`] (the device needs it enabled,
//!   [`GpuContext::dynamic_rendering`]; a headless context enables `VK_KHR_dynamic_rendering`
//!   where the device has it).
//! - [`Renderer::prepare`] takes the frame's cameras ([`View`]) and model matrices
//!   ([`Instance`]): one 64-byte uniform buffer and descriptor set (set 1) per view and
//!   instance holding `view_proj * model`, multiplied on the CPU in `f32`. Made for a handful
//!   of views and instances.
//! - [`Renderer::record`] binds the pipeline, sets 0 and 1 and vertex bindings 0 and 1, and
//!   draws every instance as seen from one view. The viewport and scissor are dynamic state
//!   the caller sets (a [`View`] with a viewport sets it); the caller's bound pipeline, sets 0
//!   and 1 and vertex buffers 0 and 1 are replaced.
//!
//! # Design
//! A convenience on top of the composable shading: the mesh-color data is an
//! [`ExactShading`] or a [`HardwareShading`] at descriptor set 0, read by the built-in
//! fragment entries of [`meshcolors_gpu::shaders::EXACT`] / [`meshcolors_gpu::shaders::HARDWARE`]
//! (`fs_exact`, `fs_hw`, `fs_hw_aniso`, and the query entries), the text and entries the
//! wgpu backend's renderer compiles. The vertex stage is both backends' too,
//! [`meshcolors_gpu::shaders::RENDER_VERTEX`] (`mc_vs_exact` / `mc_vs_hardware`, the view
//! uniform at set 1): binding 0 a non-indexed vertex buffer, 3 vertices per face
//! ([`meshcolors_gpu::ExactVertex`]: position, barycentrics `(1,0,0), (0,1,0), (0,0,1)`, face;
//! [`meshcolors_gpu::HwVertex`]: position, the corner's 4D layout coordinate, face); binding 1
//! one per-instance element, a zero normal and the identity instance, since the model is
//! already in the view's matrix and the built-in fragments read no normal. With the identity
//! model the clip position is `view_proj * p` bit for bit, so the renders are those of the
//! wgpu renderer on the same device.
//!
//! The fragment shader takes the level of detail from the screen derivatives of `(b1, b2)`
//! times `R`, as [`meshcolors::filter::lod_from_footprint`]. Only that path's data is
//! uploaded, and the coarser levels only when `mips` is set.

use ash::vk;
use glam::{Mat4, Vec3};
use meshcolors::{Color, Error, Filter, MipChain};
use meshcolors_gpu::check_anisotropic_options;
use meshcolors_gpu::frame::{Filtered, check_readback};
use meshcolors_gpu::scene::{exact_vertices, hardware_vertices};
use meshcolors_gpu::{CoordFrame, Frame, Instance, QueryFrame, ReadbackFormat, View};

use meshcolors_gpu::shaders::{EXACT, HARDWARE, RENDER_VERTEX};

use crate::hardware::HardwareOptions;
use crate::pipeline::{DescriptorSets, PassTarget, RasterState};
use crate::shader::{Spirv, Stage, compile};
use crate::{Bind, Buffer, ExactShading, GpuContext, GpuPath, GraphicsPipeline, HardwareShading};
use crate::{Image, Location, Resource, ShadingOptions};

// `Renderer::with_render_mesh`: a child module, so that it sets the vertex buffer.
#[path = "render_mesh.rs"]
mod render_mesh;

/// Color formats [`Renderer`] renders into and reads back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// `R8G8B8A8_UNORM`: 8 bits per channel, clamped to `[0, 1]`.
    Rgba8Unorm,
    /// `R8G8B8A8_SRGB`: 8 bits per channel, red, green and blue sRGB-encoded by the device
    /// (decoded back to linear on readback).
    Rgba8UnormSrgb,
    /// `R32G32B32A32_SFLOAT`: the full `f32` result of the shader.
    Rgba32Float,
}

impl ColorFormat {
    fn vk(self) -> vk::Format {
        match self {
            ColorFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
            ColorFormat::Rgba8UnormSrgb => vk::Format::R8G8B8A8_SRGB,
            ColorFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
        }
    }

    fn readback(self) -> ReadbackFormat {
        match self {
            ColorFormat::Rgba8Unorm => ReadbackFormat::Rgba8Unorm,
            ColorFormat::Rgba8UnormSrgb => ReadbackFormat::Rgba8UnormSrgb,
            ColorFormat::Rgba32Float => ReadbackFormat::Rgba32Float,
        }
    }
}

/// The pass a [`Renderer`] draws into: what its pipelines fix (the wgpu backend's
/// `RenderTarget`, in Vulkan's terms).
#[derive(Debug, Clone, Copy)]
pub struct RenderTarget {
    /// The color format of offscreen renders ([`Renderer::render_offscreen`]); a recorded
    /// draw writes whatever the caller's attachment is (sRGB formats encode the shader's linear
    /// output, as for any Vulkan pipeline).
    pub color_format: ColorFormat,
    /// The depth attachment's format, `None` for a pass without one. Offscreen renders support
    /// `D32_SFLOAT`; a recorded draw only needs the caller's subpass to have a depth
    /// attachment (the format is the render pass's).
    pub depth_format: Option<vk::Format>,
    /// The depth test, with a depth attachment.
    pub depth_compare: vk::CompareOp,
    /// Whether fragments write depth, with a depth attachment.
    pub depth_write: bool,
    /// Samples per pixel of the caller's attachments ([`Renderer::set_render_pass`]): a
    /// count the device supports for color (and depth) attachments. The fragment shader runs
    /// once per pixel, so a pixel whose samples one face covers gets the single-sample bits.
    /// Offscreen renders are single-sampled: [`Error::Unsupported`] for other counts.
    pub sample_count: u32,
    /// The color attachment's blend state, `None` to write the color as is.
    pub blend: Option<vk::PipelineColorBlendAttachmentState>,
}

impl RenderTarget {
    /// `color_format`, no depth, one sample, no blending.
    pub fn new(color_format: ColorFormat) -> Self {
        RenderTarget {
            color_format,
            depth_format: None,
            depth_compare: vk::CompareOp::LESS,
            depth_write: true,
            sample_count: 1,
            blend: None,
        }
    }

    /// With a depth attachment of `format`: test `LESS`, writes on.
    pub fn with_depth(mut self, format: vk::Format) -> Self {
        self.depth_format = Some(format);
        self.depth_compare = vk::CompareOp::LESS;
        self.depth_write = true;
        self
    }

    /// With `count` samples per pixel.
    pub fn with_samples(mut self, count: u32) -> Self {
        self.sample_count = count;
        self
    }

    /// With `blend`.
    pub fn with_blend(mut self, blend: vk::PipelineColorBlendAttachmentState) -> Self {
        self.blend = Some(blend);
        self
    }
}

impl Default for RenderTarget {
    /// `Rgba32Float` color (the tests' exact readback), `D32_SFLOAT` depth with `LESS` and
    /// writes, one sample, no blending.
    fn default() -> Self {
        RenderTarget::new(ColorFormat::Rgba32Float).with_depth(vk::Format::D32_SFLOAT)
    }
}

/// How to build a [`Renderer`]. Field names follow the wgpu backend's `RenderOptions` where
/// they mean the same.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// The path.
    pub path: GpuPath,
    /// The filter the fragment shader samples with.
    pub filter: Filter,
    /// Upload the coarser levels. Without them every fragment reads its face's finest level,
    /// as a texture without mips would.
    pub mips: bool,
    /// The attachments the pipeline draws into and its depth, sample and blend state.
    pub target: RenderTarget,
    /// Faces to cull (counter-clockwise front faces, wgpu's convention); `NONE` by default,
    /// since an OBJ's winding is not known.
    pub cull_mode: vk::CullModeFlags,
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

/// Whether `options` can render anisotropically on `ctx`: [`Error::Unsupported`] naming why
/// not (no `samplerAnisotropy`, a clamp above the device's, or what
/// [`meshcolors_gpu::check_anisotropic_options`] refuses). `Ok` for `anisotropic: None`.
pub fn check_anisotropic(ctx: &GpuContext, options: &RenderOptions) -> Result<(), Error> {
    check_anisotropic_options(options.anisotropic, options.path, options.filter)?;
    let Some(n) = options.anisotropic else {
        return Ok(());
    };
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
            target: RenderTarget::default(),
            cull_mode: vk::CullModeFlags::NONE,
            hardware: HardwareOptions::default(),
            anisotropic: None,
        }
    }
}

/// The descriptor set of the mesh-color data: the shading's, the `@group(0)` of the built-in
/// fragment shaders.
const SHADING_SET: u32 = 0;

/// The descriptor set of the view uniform (`RENDER_VERTEX`'s `mc_view`).
const VIEW_SET: u32 = 1;

/// The first location of `RENDER_VERTEX`'s vertex binding 1, per instance (the normal and
/// the instance; locations 0 to 2 are binding 0's, per vertex).
const INSTANCED: u32 = 3;

/// Vertex binding 1's one element (locations 3 to 10): a zero normal, the identity model and
/// the identity normal matrix, by column.
fn identity_instance() -> [f32; 31] {
    let mut e = [0.0; 31];
    let model = Mat4::IDENTITY.to_cols_array();
    e[3..19].copy_from_slice(&model);
    for c in 0..3 {
        e[19 + 4 * c + c] = 1.0;
    }
    e
}

/// The shading of one path: its data, set layout and set.
#[derive(Debug)]
enum Scene {
    Exact(ExactShading),
    Hardware(Box<HardwareShading>),
}

impl Scene {
    /// The shading's set layout and set (at [`SHADING_SET`]).
    fn shading(&self) -> (vk::DescriptorSetLayout, vk::DescriptorSet) {
        match self {
            Scene::Exact(s) => (s.set_layout(), s.descriptor_set()),
            Scene::Hardware(s) => (s.set_layout(), s.descriptor_set()),
        }
    }

    /// The shading's set, as the pipelines take the sets given from outside.
    fn set(&self) -> [(u32, vk::DescriptorSet); 1] {
        [(SHADING_SET, self.shading().1)]
    }

    /// A pipeline of `stages` for `target` with `state`, on the shading's set layout and the
    /// vertex bindings of `RENDER_VERTEX`.
    fn pipeline(
        &self,
        ctx: &GpuContext,
        stages: (&Spirv, &Spirv),
        target: PassTarget,
        state: RasterState,
    ) -> Result<GraphicsPipeline, Error> {
        let layout = [(SHADING_SET, self.shading().0)];
        GraphicsPipeline::with_bindings(ctx, stages, target, state, &layout, Some(INSTANCED))
    }
}

/// One view and instance of [`Renderer::prepare`]: its matrix and the set that binds it.
#[derive(Debug)]
struct Prepared {
    // Dropped first: the sets reference the buffer.
    sets: DescriptorSets,
    camera: Buffer,
}

/// The pipeline of the caller's render pass and the prepared views and instances.
#[derive(Debug)]
struct Recording {
    pipeline: GraphicsPipeline,
    /// `views * instances`, view-major.
    prepared: Vec<Prepared>,
    /// Per view, the viewport to set.
    viewports: Vec<Option<[f32; 4]>>,
    views: usize,
    instances: usize,
}

/// Draws one mesh with mesh colors: into the caller's render pass ([`Renderer::record`]) or
/// offscreen ([`Renderer::render_offscreen`]).
#[derive(Debug)]
pub struct Renderer {
    // Dropped first: its sets reference the buffers below.
    recording: Option<Recording>,
    ctx: GpuContext,
    options: RenderOptions,
    pipeline: GraphicsPipeline,
    /// The vertex and fragment stages, for [`Renderer::set_render_pass`].
    stages: Box<(Spirv, Spirv)>,
    scene: Scene,
    camera: Buffer,
    vertices: Buffer,
    /// Vertex binding 1: [`identity_instance`].
    instance: Buffer,
    vertex_count: u32,
}

/// The fixed-function state of `options` at `samples`.
fn raster_state(options: &RenderOptions, samples: vk::SampleCountFlags) -> RasterState {
    RasterState {
        cull_mode: options.cull_mode,
        depth_test: options.target.depth_format.is_some(),
        depth_write: options.target.depth_write,
        depth_compare: options.target.depth_compare,
        blend: options.target.blend,
        samples,
    }
}

/// The sample count flag of `options.target.sample_count`, [`Error::Unsupported`] unless the device
/// has it for color attachments (and depth attachments, with depth).
fn sample_flags(ctx: &GpuContext, options: &RenderOptions) -> Result<vk::SampleCountFlags, Error> {
    let n = options.target.sample_count;
    let flag = vk::SampleCountFlags::from_raw(n);
    let limits = ctx.limits();
    let mut have = limits.framebuffer_color_sample_counts;
    if options.target.depth_format.is_some() {
        have &= limits.framebuffer_depth_sample_counts;
    }
    if !n.is_power_of_two() || !have.contains(flag) {
        return Err(Error::Unsupported(format!(
            "sample count {n} (the device's attachments take {have:?})"
        )));
    }
    Ok(flag)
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
        sample_flags(ctx, &options)?;
        if let Some(f) = options.target.depth_format {
            let need = vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT;
            if !ctx.format_features(f).contains(need) {
                return Err(Error::Unsupported(format!(
                    "{f:?} is not a depth attachment here"
                )));
            }
        }
        let topo = chain.topology();
        meshcolors_gpu::scene::check_positions(topo, positions)?;
        let color = options.target.color_format.vk();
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
        let vb = vk::BufferUsageFlags::VERTEX_BUFFER;
        let shading = ShadingOptions {
            set: SHADING_SET,
            filter: options.filter,
            mips: options.mips,
            stages: vk::ShaderStageFlags::FRAGMENT,
        };
        let (scene, vertices, src, entries) = match options.path {
            GpuPath::Exact => {
                let shading = ExactShading::new(ctx, chain, shading)?;
                let verts = exact_vertices(topo, positions);
                let vertices =
                    Buffer::with_data(ctx, bytemuck::cast_slice(&verts), vb, Location::Device)?;
                let entries = ("mc_vs_exact", "fs_exact");
                (Scene::Exact(shading), vertices, EXACT, entries)
            }
            GpuPath::Hardware(format) => {
                let shading = HardwareShading::with_anisotropy(
                    ctx,
                    chain,
                    (format, options.hardware),
                    shading,
                    options.anisotropic,
                )?;
                let verts = hardware_vertices(topo, positions, shading.texture_layout())?;
                let vertices =
                    Buffer::with_data(ctx, bytemuck::cast_slice(&verts), vb, Location::Device)?;
                let fragment = if options.anisotropic.is_some() {
                    "fs_hw_aniso"
                } else {
                    "fs_hw"
                };
                let entries = ("mc_vs_hardware", fragment);
                (
                    Scene::Hardware(Box::new(shading)),
                    vertices,
                    HARDWARE,
                    entries,
                )
            }
        };
        let instance = bytemuck::cast_slice(&identity_instance()).to_vec();
        let instance = Buffer::with_data(ctx, &instance, vb, Location::Device)?;
        let uniform = vk::BufferUsageFlags::UNIFORM_BUFFER;
        let camera = Buffer::new(ctx, 64, uniform, Location::Host)?;
        let vs = compile(RENDER_VERTEX, entries.0, Stage::Vertex)?;
        let fs = compile(src, entries.1, Stage::Fragment)?;
        let target = PassTarget::Offscreen {
            color,
            depth: options.target.depth_format,
        };
        let state = raster_state(&options, vk::SampleCountFlags::TYPE_1);
        let pipeline = scene.pipeline(ctx, (&vs, &fs), target, state)?;
        Ok(Renderer {
            recording: None,
            ctx: ctx.clone(),
            options,
            pipeline,
            stages: Box::new((vs, fs)),
            scene,
            camera,
            vertices,
            instance,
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
            Scene::Exact(s) => s.uploaded_bytes(),
            Scene::Hardware(s) => s.uploaded_bytes(),
        }
    }

    /// Builds the pipeline that [`Renderer::record`] uses, for subpass `subpass` of
    /// `render_pass` (the caller's; any render pass compatible with it then works): color
    /// attachment 0 and, with [`RenderTarget::depth_format`], a depth attachment, both of
    /// [`RenderTarget::sample_count`] samples (see the module docs). Replaces an earlier
    /// render pass's pipeline and forgets the prepared views and instances.
    ///
    /// # Safety
    /// `render_pass` is a valid render pass of this renderer's device, with subpass `subpass`
    /// as described (pipeline creation reads it; it may be destroyed afterwards). No command
    /// buffer recorded by [`Renderer::record`] may still be pending: the old pipeline and sets
    /// are destroyed.
    ///
    /// Errors: [`Error::Unsupported`] for a sample count the device lacks; [`Error::Backend`]
    /// when pipeline creation fails.
    pub unsafe fn set_render_pass(
        &mut self,
        render_pass: vk::RenderPass,
        subpass: u32,
    ) -> Result<(), Error> {
        self.set_target(PassTarget::External {
            render_pass,
            subpass,
        })
    }

    /// [`Renderer::set_render_pass`] for the caller's dynamic rendering
    /// (`vkCmdBeginRendering`, no render pass): [`Renderer::record`] then records between
    /// the caller's begin and end of rendering with one color attachment of `color_format`
    /// (view mask 0) and, with [`RenderTarget::depth_format`], a depth attachment of that
    /// format, all of [`RenderTarget::sample_count`] samples.
    ///
    /// # Safety
    /// No command buffer recorded by [`Renderer::record`] may still be pending: the old
    /// pipeline and sets are destroyed.
    ///
    /// Errors: [`Error::Unsupported`] when the device has no dynamic rendering enabled
    /// ([`GpuContext::dynamic_rendering`]) or lacks the sample count; [`Error::Backend`] when
    /// pipeline creation fails.
    pub unsafe fn set_dynamic_rendering(&mut self, color_format: vk::Format) -> Result<(), Error> {
        if !self.ctx.dynamic_rendering() {
            return Err(Error::Unsupported(format!(
                "dynamic rendering on {} (not enabled on the device: a render pass is needed, \
                 Renderer::set_render_pass)",
                self.ctx.describe()
            )));
        }
        self.set_target(PassTarget::Dynamic {
            color: color_format,
            depth: self.options.target.depth_format,
        })
    }

    fn set_target(&mut self, target: PassTarget) -> Result<(), Error> {
        let samples = sample_flags(&self.ctx, &self.options)?;
        self.recording = None;
        let (vs, fs) = &*self.stages;
        let state = raster_state(&self.options, samples);
        let pipeline = self.scene.pipeline(&self.ctx, (vs, fs), target, state)?;
        self.recording = Some(Recording {
            pipeline,
            prepared: Vec::new(),
            viewports: Vec::new(),
            views: 0,
            instances: 0,
        });
        Ok(())
    }

    /// Sets the frame's views ([`View`]: a camera and an optional viewport) and instances
    /// ([`Instance`]: a model matrix), for [`Renderer::record`]: instance `i` seen from view
    /// `v` is drawn with `views[v].view_proj * instances[i].model` (multiplied here in `f32`;
    /// an identity model gives the view's matrix bit for bit). The buffers and sets are kept
    /// while the counts stay the same (the matrices are rewritten in place: host-visible
    /// memory), and rebuilt when they change.
    ///
    /// # Safety
    /// No command buffer recorded by [`Renderer::record`] may still be pending: its matrices
    /// are overwritten (or its sets destroyed).
    ///
    /// Errors: [`Error::NonFinite`] for a view or model matrix (or viewport) with a non-finite
    /// entry (`index` the view's or the instance's); [`Error::Unsupported`] before [`Renderer::set_render_pass`];
    /// [`Error::Backend`] for device failures.
    pub unsafe fn prepare(&mut self, views: &[View], instances: &[Instance]) -> Result<(), Error> {
        let bad_view = |v: &View| {
            !v.view_proj.is_finite() || v.viewport.is_some_and(|p| p.iter().any(|x| !x.is_finite()))
        };
        if let Some(index) = views.iter().position(bad_view) {
            return Err(Error::NonFinite {
                what: "view",
                index,
            });
        }
        if let Some(index) = instances.iter().position(|i| !i.model.is_finite()) {
            return Err(Error::NonFinite {
                what: "instance model matrix",
                index,
            });
        }
        let mut recording = self.recording.take().ok_or_else(|| {
            Error::Unsupported("prepare before set_render_pass (no pipeline to record)".into())
        })?;
        let matrices = views
            .iter()
            .flat_map(|v| instances.iter().map(move |i| v.view_proj * i.model));
        let result = if recording.views == views.len() && recording.instances == instances.len() {
            matrices
                .zip(&recording.prepared)
                .try_for_each(|(m, p)| p.camera.write(&self.ctx, 0, bytemuck::bytes_of(&m)))
        } else {
            recording.prepared.clear();
            recording.views = 0;
            recording.instances = 0;
            let uniform = vk::BufferUsageFlags::UNIFORM_BUFFER;
            matrices
                .map(|m| {
                    let camera = Buffer::with_data(
                        &self.ctx,
                        bytemuck::bytes_of(&m),
                        uniform,
                        Location::Host,
                    )?;
                    let sets = recording
                        .pipeline
                        .descriptor_sets(&self.binds(&camera), &self.scene.set())?;
                    Ok(Prepared { sets, camera })
                })
                .collect::<Result<Vec<_>, Error>>()
                .map(|p| {
                    recording.prepared = p;
                    recording.views = views.len();
                    recording.instances = instances.len();
                })
        };
        recording.viewports = views.iter().map(|v| v.viewport).collect();
        self.recording = Some(recording);
        result
    }

    /// Records into `cmd` the draws of every instance of [`Renderer::prepare`] seen from view
    /// `view`: binds the pipeline, descriptor sets 0 and 1 and vertex bindings 0 and 1
    /// (replacing the caller's) and draws the mesh once per instance. Viewport and scissor are the caller's
    /// (dynamic state).
    ///
    /// # Safety
    /// `cmd` is a command buffer of this renderer's device in the recording state, inside
    /// subpass `subpass` of a render pass compatible with the one given to
    /// [`Renderer::set_render_pass`] (or inside dynamic rendering with the attachments
    /// [`Renderer::set_dynamic_rendering`] names), with viewport and scissor set. The renderer outlives the
    /// execution of `cmd`, and neither [`Renderer::prepare`] nor
    /// [`Renderer::set_render_pass`] is called before it completes.
    ///
    /// Errors: [`Error::Unsupported`] before [`Renderer::set_render_pass`] and
    /// [`Renderer::prepare`]; [`Error::Backend`] naming `view` when it is not below the
    /// prepared view count.
    pub unsafe fn record(&self, cmd: vk::CommandBuffer, view: usize) -> Result<(), Error> {
        let Some(r) = &self.recording else {
            return Err(Error::Unsupported(
                "record before set_render_pass (no pipeline for the caller's pass)".into(),
            ));
        };
        if view >= r.views {
            return Err(Error::Backend(format!(
                "view {view} of {} prepared (Renderer::prepare)",
                r.views
            )));
        }
        let d = &self.ctx.shared.device;
        if let Some([x, y, width, height]) = r.viewports[view] {
            let viewport = vk::Viewport {
                x,
                y,
                width,
                height,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            // SAFETY: the caller's contract for `cmd`.
            unsafe { d.cmd_set_viewport(cmd, 0, &[viewport]) };
        }
        for p in &r.prepared[view * r.instances..][..r.instances] {
            // SAFETY: the caller's contract for `cmd`; the sets and the vertex buffer live in
            // `self`, which outlives the execution.
            unsafe {
                r.pipeline.record(
                    d,
                    cmd,
                    &p.sets.sets,
                    &[self.vertices.raw, self.instance.raw],
                    self.vertex_count,
                );
            }
        }
        Ok(())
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
            self.options.target.color_format,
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
        check_readback(self.options.path, Filtered::Queries)?;
        let [q, f] = self.query_draws(
            (EXACT, ["fs_exact_query", "fs_exact_face"]),
            width,
            height,
            view_proj,
        )?;
        QueryFrame::from_readback(&q, &f)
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
        check_readback(self.options.path, Filtered::Coords)?;
        let [q, f] = self.query_draws(
            (HARDWARE, ["fs_hw_query", "fs_hw_face"]),
            width,
            height,
            view_proj,
        )?;
        CoordFrame::from_readback(&q, &f, self.options.mips)
    }

    /// Two draws of the mesh with the render's vertex stage and state but the fragment entries
    /// `fs` of `src` into `R32G32B32A32_SFLOAT` targets cleared to `(0, 0, 0, -1)` (no
    /// fragment writes `w = -1`).
    fn query_draws(
        &self,
        (src, fs): (&str, [&str; 2]),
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
        let vs = &self.stages.0;
        let target = PassTarget::Offscreen {
            color: format.vk(),
            depth: self.options.target.depth_format,
        };
        // The render's state but no blending: the queries are data.
        let state = RasterState {
            blend: None,
            ..raster_state(&self.options, vk::SampleCountFlags::TYPE_1)
        };
        let none = Color::new(0.0, 0.0, 0.0, -1.0);
        let draw = |fs: &str| -> Result<Frame, Error> {
            let fs = compile(src, fs, Stage::Fragment)?;
            let pipeline = self.scene.pipeline(&self.ctx, (vs, &fs), target, state)?;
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
        if self.options.target.sample_count != 1 {
            return Err(Error::Unsupported(format!(
                "offscreen renders with {} samples (they are single-sampled; record into a \
                 multisampled render pass: Renderer::set_render_pass)",
                self.options.target.sample_count
            )));
        }
        let depth_format = match self.options.target.depth_format {
            None => None,
            Some(vk::Format::D32_SFLOAT) => Some(vk::Format::D32_SFLOAT),
            Some(f) => {
                return Err(Error::Unsupported(format!(
                    "offscreen depth format {f:?} (offscreen renders use D32_SFLOAT)"
                )));
            }
        };
        let ctx = &self.ctx;
        let format = color_format.vk();
        let target = Image::new(
            ctx,
            width,
            height,
            format,
            vk::ImageUsageFlags::COLOR_ATTACHMENT,
        )?;
        let depth = depth_format
            .map(|f| {
                Image::new(
                    ctx,
                    width,
                    height,
                    f,
                    vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                )
            })
            .transpose()?;
        self.camera.write(ctx, 0, bytemuck::bytes_of(&view_proj))?;
        pipeline.draw_buffers(
            ctx,
            (&target, depth.as_ref(), clear.to_array()),
            (&self.binds(&self.camera), &self.scene.set()),
            &[&self.vertices, &self.instance],
            self.vertex_count,
        )?;
        let raw = target.read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)?;
        let row = width as usize * color_format.readback().bytes_per_pixel();
        Frame::from_rows(width, height, color_format.readback(), &raw, row)
    }

    /// The bindings of the renderer's own set: `camera` as the view uniform.
    fn binds<'a>(&'a self, camera: &'a Buffer) -> [Bind<'a>; 1] {
        [Bind::new(VIEW_SET, 0, Resource::Buffer(camera))]
    }
}
