//! The hardware path: the core 2D texture layout ([`meshcolors::layout::TextureLayout`]) in a
//! 2D array texture (one layer per page), filtered by the texture unit; shader
//! [`meshcolors::shaders::HARDWARE`].
//!
//! # Design
//! - Formats follow the device: a format whose texture cannot be filtered (for `Rgba32Float`,
//!   no `FLOAT32_FILTERABLE`) is [`Error::Unsupported`], never a silent change of format.
//! - Levels are read with explicit mips (`textureSampleLevel`): tight levels live in one atlas
//!   (one mip) at per-level offsets; a halving chain in ordinary mips. Trilinear is two
//!   bilinear lookups and an `f32` lerp in the shader, so the texture unit's
//!   `mipmapPrecisionBits` never enter; its `subTexelPrecisionBits` do (8-bit weights on
//!   lavapipe for UNORM), and are reported in [`Capabilities::precision`] where the backend can
//!   query them (Vulkan).
//! - Without mips only the levels that are some face's finest are uploaded (a texture of just
//!   that rectangle when all faces share one resolution).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use meshcolors::layout::{
    LayoutOptions, LevelPlacement, Packing, TextureLayout, UnormStrategy, max_fitting_level,
};
use meshcolors::{
    Capabilities, Error, Filter, FilterPrecision, FilterSet, MipChain, Query, Resolution,
    TexelFormat,
};

use crate::GpuContext;
use crate::render::{RenderOptions, make_pipeline};
use crate::sampler::{BatchBuffers, bind};
use crate::software::{buffer_entry, filter_code};

/// How the hardware path lays the colors out (see [`meshcolors::layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HardwareOptions {
    /// How faces share texel rectangles.
    pub packing: Packing,
    /// Where the mip levels go.
    pub placement: LevelPlacement,
    /// What `Rgba8Unorm` does with out-of-range corrections.
    pub unorm: UnormStrategy,
    /// Round the texture's width and height up to powers of two (within the device limit).
    /// The shader hands the texture unit `uv / size`, which the unit multiplies by `size`
    /// again: exact only for a power of two. Otherwise that round trip can move a coordinate
    /// by an ulp across a sub-texel rounding step or a texel edge (a different 8-bit weight,
    /// or a different nearest texel). Costs up to 4x the texture memory; the extra texels are
    /// never read with a non-zero weight.
    pub pow2_extent: bool,
}

impl Default for HardwareOptions {
    /// The layout's defaults: paired, tight, clamp.
    fn default() -> Self {
        let d = LayoutOptions::default();
        HardwareOptions {
            packing: d.packing,
            placement: d.placement,
            unorm: d.unorm,
            pow2_extent: true,
        }
    }
}

const MAX_LEVELS: usize = 14;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct LevelEntry {
    offset_size: [f32; 4],
    mip: [f32; 4],
}

/// `HwParams` of the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct HwParams {
    count: u32,
    mode: u32,
    face_count: u32,
    mips: u32,
    scale: [f32; 4],
    bias: [f32; 4],
    levels: [LevelEntry; MAX_LEVELS],
}

pub(crate) fn wgpu_format(f: TexelFormat) -> wgpu::TextureFormat {
    match f {
        TexelFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        TexelFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        TexelFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
    }
}

/// [`Error::Unsupported`] unless `ctx`'s device can sample and linearly filter `format`.
pub fn check_filterable(ctx: &GpuContext, format: TexelFormat) -> Result<(), Error> {
    let wf = wgpu_format(format);
    if format == TexelFormat::Rgba32Float
        && !ctx.features().contains(wgpu::Features::FLOAT32_FILTERABLE)
    {
        return Err(Error::Unsupported(format!(
            "{format}: the device has no FLOAT32_FILTERABLE ({})",
            ctx.describe()
        )));
    }
    let ff = ctx.format_features(wf);
    if !ff
        .allowed_usages
        .contains(wgpu::TextureUsages::TEXTURE_BINDING)
        || !ff
            .flags
            .contains(wgpu::TextureFormatFeatureFlags::FILTERABLE)
    {
        return Err(Error::Unsupported(format!(
            "{format}: not a filterable texture on {}",
            ctx.describe()
        )));
    }
    Ok(())
}

/// `subTexelPrecisionBits` and `mipmapPrecisionBits`, where the backend lets us ask (Vulkan).
fn query_precision(ctx: &GpuContext) -> Option<FilterPrecision> {
    #[cfg(any(target_os = "linux", target_os = "windows", target_os = "android"))]
    {
        // SAFETY: only reads the adapter's cached physical-device properties; nothing is
        // created or destroyed through the handle.
        let hal = unsafe { ctx.adapter().as_hal::<wgpu::hal::api::Vulkan>() }?;
        let l = hal.physical_device_capabilities().properties().limits;
        Some(FilterPrecision {
            sub_texel_bits: l.sub_texel_precision_bits.min(255) as u8,
            mipmap_bits: l.mipmap_precision_bits.min(255) as u8,
        })
    }
    #[cfg(not(any(target_os = "linux", target_os = "windows", target_os = "android")))]
    {
        let _ = ctx;
        None
    }
}

/// What the hardware path can do on `ctx` with `format` (checked filterable by the caller).
pub(crate) fn hardware_capabilities(
    ctx: &GpuContext,
    format: TexelFormat,
    options: HardwareOptions,
    mips: bool,
    precision: Option<FilterPrecision>,
) -> Capabilities {
    let max_dim = ctx.limits().max_texture_dimension_2d;
    let k = max_fitting_level(options.packing, options.placement, max_dim).unwrap_or(0);
    Capabilities {
        filters: FilterSet::ALL,
        formats: vec![format],
        max_resolution: Resolution::from_log2(k).unwrap_or(Resolution::ONE),
        max_faces: (ctx.limits().max_storage_buffer_binding_size / 40).min(u64::from(u32::MAX))
            as u32,
        mips,
        // Scale-bias stores any range in UNORM.
        hdr: format.holds_hdr() || options.unorm == UnormStrategy::ScaleBias,
        max_texture_dimension: Some(max_dim),
        precision,
    }
}

/// [`hardware_capabilities`] with the device's precision, for a configuration not yet built.
pub(crate) fn hardware_capabilities_for(
    ctx: &GpuContext,
    format: TexelFormat,
    options: HardwareOptions,
    mips: bool,
) -> Result<Capabilities, Error> {
    check_filterable(ctx, format)?;
    Ok(hardware_capabilities(
        ctx,
        format,
        options,
        mips,
        query_precision(ctx),
    ))
}

/// Levels to upload: all, or those that are some face's finest.
fn needed_levels(chain: &MipChain, layout: &TextureLayout, mips: bool) -> Vec<bool> {
    let n = layout.level_count() as usize;
    if mips {
        return vec![true; n];
    }
    let mut need = vec![false; n];
    for f in 0..chain.topology().face_count() {
        need[chain.face_level(f) as usize] = true;
    }
    need
}

/// The layout in a texture, with its frames and level table.
#[derive(Debug)]
struct HwData {
    layout: TextureLayout,
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
    frames: wgpu::Buffer,
    levels: [LevelEntry; MAX_LEVELS],
    bytes: u64,
    allocated: u64,
    size: [u32; 2],
    mips: bool,
    format: TexelFormat,
    options: HardwareOptions,
}

impl HwData {
    fn new(
        ctx: &GpuContext,
        chain: &MipChain,
        format: TexelFormat,
        options: HardwareOptions,
        filter_mode: wgpu::FilterMode,
        mips: bool,
    ) -> Result<Self, Error> {
        check_filterable(ctx, format)?;
        let limits = ctx.limits();
        let layout = TextureLayout::build(
            chain,
            LayoutOptions {
                packing: options.packing,
                placement: options.placement,
                format,
                unorm: options.unorm,
                max_dimension: limits.max_texture_dimension_2d,
            },
        )?;
        let pages = layout.page_count();
        if pages > limits.max_texture_array_layers {
            return Err(Error::TooLarge {
                what: "texture array layers (layout pages)",
                size: u64::from(pages),
                limit: u64::from(limits.max_texture_array_layers),
            });
        }
        let need = needed_levels(chain, &layout, mips);
        let bpp = u64::from(format.bytes_per_texel());
        // The texture: the whole page, or for tight levels without mips only the bounding box
        // of the levels needed; for a halving chain, mips from 0 down to the coarsest needed.
        let (size, mip_count) = match options.placement {
            LevelPlacement::Tight => {
                let mut w = 0;
                let mut h = 0;
                for l in 0..layout.level_count() {
                    if need[l as usize] {
                        let (o, s) = (level_offset(&layout, l), level_size(&layout, l));
                        w = w.max(o[0] + s[0]);
                        h = h.max(o[1] + s[1]);
                    }
                }
                ([w, h], 1)
            }
            LevelPlacement::Halving => {
                let coarsest = (0..layout.level_count())
                    .find(|&l| need[l as usize])
                    .unwrap_or(layout.max_level());
                (layout.page_size(), u32::from(layout.mip_of(coarsest)) + 1)
            }
        };
        let max_dim = limits.max_texture_dimension_2d;
        let size = if options.pow2_extent {
            size.map(|s| {
                let p = s.max(1).next_power_of_two();
                if p <= max_dim { p } else { s }
            })
        } else {
            size
        };
        ctx.check_texture("mesh-color layout texture", size[0], size[1])?;
        let mut bytes = 0u64;
        let mut levels = [LevelEntry::zeroed(); MAX_LEVELS];
        for l in 0..layout.level_count() {
            let s = level_size(&layout, l);
            let o = level_offset(&layout, l);
            let norm = match options.placement {
                LevelPlacement::Tight => size,
                // Mip m of the (possibly enlarged) texture.
                LevelPlacement::Halving => {
                    let m = u32::from(layout.mip_of(l));
                    [(size[0] >> m).max(1), (size[1] >> m).max(1)]
                }
            };
            levels[l as usize] = LevelEntry {
                offset_size: [o[0] as f32, o[1] as f32, norm[0] as f32, norm[1] as f32],
                mip: [f32::from(layout.mip_of(l)), 0.0, 0.0, 0.0],
            };
            if need[l as usize] {
                bytes += u64::from(s[0]) * u64::from(s[1]) * bpp * u64::from(pages);
            }
        }
        // What the texture allocates (every mip), which is more than the texels written.
        let allocated: u64 = (0..mip_count)
            .map(|m| u64::from((size[0] >> m).max(1)) * u64::from((size[1] >> m).max(1)))
            .sum::<u64>()
            * bpp
            * u64::from(pages);
        let frame_bytes = std::mem::size_of_val(layout.frames()) as u64;
        ctx.check_buffer("face frames (bytes)", frame_bytes, true)?;
        let (texture, frames, sampler) = ctx.scoped("hardware layout upload", || {
            let d = ctx.device();
            let texture = d.create_texture(&wgpu::TextureDescriptor {
                label: Some("meshcolors layout"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: pages,
                },
                mip_level_count: mip_count,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu_format(format),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            for page in 0..pages {
                for l in 0..layout.level_count() {
                    if !need[l as usize] {
                        continue;
                    }
                    let s = level_size(&layout, l);
                    if s[0] == 0 || s[1] == 0 {
                        continue;
                    }
                    let Some(data) = layout.level_bytes(page, l) else {
                        continue;
                    };
                    let o = level_offset(&layout, l);
                    ctx.queue().write_texture(
                        wgpu::TexelCopyTextureInfo {
                            texture: &texture,
                            mip_level: u32::from(layout.mip_of(l)),
                            origin: wgpu::Origin3d {
                                x: o[0],
                                y: o[1],
                                z: page,
                            },
                            aspect: wgpu::TextureAspect::All,
                        },
                        &data,
                        wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(s[0] * format.bytes_per_texel()),
                            rows_per_image: Some(s[1]),
                        },
                        wgpu::Extent3d {
                            width: s[0],
                            height: s[1],
                            depth_or_array_layers: 1,
                        },
                    );
                }
            }
            let frames = ctx.buffer_with_data(
                "meshcolors face frames",
                bytemuck::cast_slice(layout.frames()),
                wgpu::BufferUsages::STORAGE,
            );
            let sampler = d.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("meshcolors layout sampler"),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                address_mode_w: wgpu::AddressMode::ClampToEdge,
                mag_filter: filter_mode,
                min_filter: filter_mode,
                mipmap_filter: wgpu::MipmapFilterMode::Nearest,
                ..Default::default()
            });
            (texture, frames, sampler)
        })?;
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Ok(HwData {
            layout,
            _texture: texture,
            view,
            sampler,
            frames,
            levels,
            bytes: bytes + frame_bytes,
            allocated: allocated + frame_bytes,
            size,
            mips,
            format,
            options,
        })
    }

    fn params(&self, count: u32, filter: Filter) -> HwParams {
        let dec = self.layout.decode();
        HwParams {
            count,
            mode: filter_code(filter),
            face_count: self.layout.frames().len() as u32,
            mips: u32::from(self.mips),
            scale: dec.scale,
            bias: dec.bias,
            levels: self.levels,
        }
    }

    fn detail(&self) -> String {
        format!(
            "{} texture, {} packing, {} levels{}",
            self.format,
            self.options.packing.name(),
            self.options.placement.name(),
            if self.format == TexelFormat::Rgba8Unorm {
                format!(", unorm {}", self.options.unorm.name())
            } else {
                String::new()
            }
        )
    }
}

fn level_size(layout: &TextureLayout, l: u8) -> [u32; 2] {
    layout.level_size(l).unwrap_or([0, 0])
}

fn level_offset(layout: &TextureLayout, l: u8) -> [u32; 2] {
    layout.level_offset(l).unwrap_or([0, 0])
}

fn layout_entries(stage: wgpu::ShaderStages) -> [wgpu::BindGroupLayoutEntry; 4] {
    use wgpu::BufferBindingType as B;
    [
        buffer_entry(0, stage, B::Storage { read_only: true }),
        wgpu::BindGroupLayoutEntry {
            binding: 1,
            visibility: stage,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: 2,
            visibility: stage,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
        buffer_entry(3, stage, B::Uniform),
    ]
}

fn sampler_mode(filter: Filter) -> wgpu::FilterMode {
    match filter {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        _ => wgpu::FilterMode::Linear,
    }
}

/// The hardware compute kernel of a [`crate::WgpuSampler`]: one layout, two samplers (nearest
/// and linear) and one pipeline.
#[derive(Debug)]
pub(crate) struct HardwareKernel {
    data: HwData,
    nearest: wgpu::Sampler,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    precision: Option<FilterPrecision>,
}

impl HardwareKernel {
    pub(crate) fn new(
        ctx: &GpuContext,
        chain: &MipChain,
        format: TexelFormat,
        options: HardwareOptions,
        mips: bool,
    ) -> Result<Self, Error> {
        let data = HwData::new(ctx, chain, format, options, wgpu::FilterMode::Linear, mips)?;
        let (nearest, pipeline, layout, params) =
            ctx.scoped("hardware compute pipeline", || {
                let d = ctx.device();
                let nearest = d.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("meshcolors layout sampler (nearest)"),
                    ..Default::default()
                });
                let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors hardware"),
                    source: wgpu::ShaderSource::Wgsl(meshcolors::shaders::HARDWARE.into()),
                });
                use wgpu::BufferBindingType as B;
                let c = wgpu::ShaderStages::COMPUTE;
                let mut entries = layout_entries(c).to_vec();
                entries.push(buffer_entry(4, c, B::Storage { read_only: true }));
                entries.push(buffer_entry(5, c, B::Storage { read_only: false }));
                let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("meshcolors hardware compute"),
                    entries: &entries,
                });
                let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("meshcolors hardware compute"),
                    bind_group_layouts: &[Some(&layout)],
                    immediate_size: 0,
                });
                let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("meshcolors hardware compute"),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some("cs_sample_hw"),
                    compilation_options: Default::default(),
                    cache: None,
                });
                let params = d.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("meshcolors hardware params"),
                    size: std::mem::size_of::<HwParams>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                (nearest, pipeline, layout, params)
            })?;
        Ok(HardwareKernel {
            data,
            nearest,
            pipeline,
            layout,
            params,
            precision: query_precision(ctx),
        })
    }

    pub(crate) fn capabilities(&self, ctx: &GpuContext) -> Capabilities {
        hardware_capabilities(
            ctx,
            self.data.format,
            self.data.options,
            self.data.mips,
            self.precision,
        )
    }

    pub(crate) fn bytes(&self) -> u64 {
        self.data.bytes
    }

    pub(crate) fn texture_size(&self) -> [u32; 2] {
        self.data.size
    }

    pub(crate) fn allocated(&self) -> u64 {
        self.data.allocated
    }

    pub(crate) fn detail(&self) -> String {
        self.data.detail()
    }

    pub(crate) fn layout(&self) -> &TextureLayout {
        &self.data.layout
    }

    pub(crate) fn run(
        &self,
        ctx: &GpuContext,
        batch: &BatchBuffers,
        filter: Filter,
        qs: &[Query],
    ) -> Result<(), Error> {
        let n = qs.len() as u32;
        let params = self.data.params(n, filter);
        let sampler = match filter {
            Filter::Nearest => &self.nearest,
            _ => &self.data.sampler,
        };
        let encoder = ctx.scoped("hardware dispatch", || {
            let q = ctx.queue();
            q.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
            q.write_buffer(&batch.queries, 0, bytemuck::cast_slice(qs));
            let d = ctx.device();
            let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("meshcolors hardware compute"),
                layout: &self.layout,
                entries: &[
                    bind(0, &self.data.frames),
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&self.data.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::Sampler(sampler),
                    },
                    bind(3, &self.params),
                    bind(4, &batch.queries),
                    bind(5, &batch.out),
                ],
            });
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(n.div_ceil(64), 1, 1);
            }
            enc.copy_buffer_to_buffer(&batch.out, 0, &batch.readback, 0, u64::from(n) * 16);
            enc
        })?;
        ctx.submit_and_wait("hardware sampling", encoder)
    }
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct HwVertex {
    position: [f32; 3],
    coord: [f32; 4],
    face: u32,
}

/// The hardware path's render resources.
#[derive(Debug)]
pub(crate) struct HardwareScene {
    pub(crate) pipeline: wgpu::RenderPipeline,
    pub(crate) bind_group: wgpu::BindGroup,
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) vertex_count: u32,
    pub(crate) bytes: u64,
    _data: HwData,
    _params: wgpu::Buffer,
}

impl HardwareScene {
    pub(crate) fn new(
        ctx: &GpuContext,
        chain: &MipChain,
        positions: &[Vec3],
        format: TexelFormat,
        options: &RenderOptions,
        camera: &wgpu::Buffer,
    ) -> Result<Self, Error> {
        let data = HwData::new(
            ctx,
            chain,
            format,
            options.hardware,
            sampler_mode(options.filter),
            options.mips,
        )?;
        let topo = chain.topology();
        let faces = topo.face_count();
        let vertex_count = u64::from(faces) * 3;
        let vbytes = vertex_count * std::mem::size_of::<HwVertex>() as u64;
        ctx.check_buffer("vertex buffer (bytes)", vbytes, false)?;
        if vertex_count > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "vertex count",
                size: vertex_count,
                limit: u64::from(u32::MAX),
            });
        }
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
        let params = data.params(0, options.filter);
        let (vertices, params_buf, bind_group, pipeline) =
            ctx.scoped("hardware render pipeline", || {
                let d = ctx.device();
                let vertices = ctx.buffer_with_data(
                    "meshcolors hardware vertices",
                    bytemuck::cast_slice(&verts),
                    wgpu::BufferUsages::VERTEX,
                );
                let params_buf = ctx.buffer_with_data(
                    "meshcolors hardware render params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                );
                let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors hardware"),
                    source: wgpu::ShaderSource::Wgsl(meshcolors::shaders::HARDWARE.into()),
                });
                let mut entries = layout_entries(wgpu::ShaderStages::FRAGMENT).to_vec();
                entries.push(buffer_entry(
                    6,
                    wgpu::ShaderStages::VERTEX,
                    wgpu::BufferBindingType::Uniform,
                ));
                let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("meshcolors hardware render"),
                    entries: &entries,
                });
                let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("meshcolors hardware render"),
                    layout: &layout,
                    entries: &[
                        bind(0, &data.frames),
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&data.view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&data.sampler),
                        },
                        bind(3, &params_buf),
                        bind(6, camera),
                    ],
                });
                let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4, 2 => Uint32];
                let pipeline = make_pipeline(
                    d,
                    &layout,
                    &module,
                    ("vs_hw", "fs_hw"),
                    &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<HwVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                    options,
                );
                (vertices, params_buf, bind_group, pipeline)
            })?;
        Ok(HardwareScene {
            pipeline,
            bind_group,
            vertices,
            vertex_count: vertex_count as u32,
            bytes: data.bytes,
            _data: data,
            _params: params_buf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_match_the_wgsl_uniform_layout() {
        // 16 (4 u32) + 16 (scale) + 16 (bias) + 14 levels of 32 bytes.
        assert_eq!(std::mem::size_of::<HwParams>(), 48 + 14 * 32);
        assert_eq!(std::mem::size_of::<meshcolors::layout::FaceFrame>(), 40);
    }
}
