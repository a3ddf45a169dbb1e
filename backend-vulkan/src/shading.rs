//! Mesh colors in the caller's own shaders: [`ExactShading`] and [`HardwareShading`], a
//! chain's data on the device with the descriptor set layout and the descriptor set that the
//! WGSL libraries of [`meshcolors_gpu::shaders`] read, at the caller's set index. The Vulkan
//! counterparts of the wgpu backend's `ExactShading` / `HardwareShading`.
//!
//! # Use
//! 1. Concatenate [`ExactShading::wgsl`] (or [`HardwareShading::wgsl`]) with the shader's own
//!    WGSL and translate it with [`crate::compile_wgsl`] (naga, this crate's options: the
//!    WGSL `@group` is the descriptor set).
//! 2. Put [`ExactShading::set_layout`] at index [`ExactShading::set_index`] of the pipeline
//!    layout (`VkPipelineLayoutCreateInfo::pSetLayouts`); the caller's own sets elsewhere.
//! 3. Bind [`ExactShading::descriptor_set`] at that index before drawing or dispatching.
//!
//! In a fragment shader, `mc_sample_exact(face, bary, mc_fragment_lod(face, bary))` is the
//! built-in renderer's `fs_exact` and `mc_sample_hardware(face, coord,
//! mc_hardware_fragment_lod(face, coord))` its `fs_hw`, bit for bit on the same device (the
//! same text, translated with the same options).
//!
//! # Descriptor set layout
//! Exact ([`ExactShading::layout_bindings`]): binding [`EXACT_COLORS_BINDING`] and
//! [`EXACT_FACES_BINDING`] `STORAGE_BUFFER` (read only), [`EXACT_PARAMS_BINDING`]
//! `UNIFORM_BUFFER`. Hardware ([`HardwareShading::layout_bindings`]):
//! [`HARDWARE_FRAMES_BINDING`] `STORAGE_BUFFER`, [`HARDWARE_ATLAS_BINDING`] `SAMPLED_IMAGE` (a
//! 2D array view, one layer per layout page, in `SHADER_READ_ONLY_OPTIMAL`),
//! [`HARDWARE_SAMPLER_BINDING`] `SAMPLER`, [`HARDWARE_PARAMS_BINDING`] `UNIFORM_BUFFER`. One
//! descriptor each, read by [`ShadingOptions::stages`].
//!
//! # Lifetime
//! The set and everything it references live as long as the shading; the caller keeps it alive
//! until the command buffers that bind its set have completed (as for any Vulkan object).

use std::sync::Arc;

use ash::vk;
use meshcolors::layout::TextureLayout;
use meshcolors::{Error, Filter, MipChain, TexelFormat};
use meshcolors_gpu::shaders::{
    EXACT_COLORS_BINDING, EXACT_FACES_BINDING, EXACT_PARAMS_BINDING, HARDWARE_ATLAS_BINDING,
    HARDWARE_FRAMES_BINDING, HARDWARE_PARAMS_BINDING, HARDWARE_SAMPLER_BINDING, exact_library,
    hardware_library,
};
use meshcolors_gpu::{ExactParams, HardwareOptions};

use crate::GpuContext;
use crate::context::Shared;
use crate::conv::vk_err;
use crate::dense::DenseBuffers;
use crate::hardware::HwData;
use crate::memory::{Buffer, Location};
use crate::pipeline::{Resource, write_descriptors};

/// How to build an [`ExactShading`] or a [`HardwareShading`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadingOptions {
    /// The descriptor set index: the `@group` of the WGSL and where the caller's pipeline
    /// layout puts [`ExactShading::set_layout`]. Below the device's `maxBoundDescriptorSets`
    /// (at least 4).
    pub set: u32,
    /// The filter `mc_sample_exact` uses (`mc_sample_exact_with` takes one per call), or
    /// `mc_sample_hardware` (fixed when built: the sampler goes with it).
    pub filter: Filter,
    /// Upload the coarser levels. Without them every lookup reads its face's finest level.
    pub mips: bool,
    /// The stages that read the bindings (`stageFlags` of every binding).
    pub stages: vk::ShaderStageFlags,
}

impl Default for ShadingOptions {
    /// Set 0, trilinear, with mips, fragment and compute stages.
    fn default() -> Self {
        ShadingOptions {
            set: 0,
            filter: Filter::Trilinear,
            mips: true,
            stages: vk::ShaderStageFlags::FRAGMENT | vk::ShaderStageFlags::COMPUTE,
        }
    }
}

/// A descriptor set layout, a pool and the one set allocated from it; destroyed on drop.
struct SetObjects {
    sh: Arc<Shared>,
    layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
}

impl std::fmt::Debug for SetObjects {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SetObjects")
            .field("layout", &self.layout)
            .field("set", &self.set)
            .finish_non_exhaustive()
    }
}

impl SetObjects {
    /// The layout of `bindings`, and a set of it with `resources` (one per binding) written.
    fn new(
        ctx: &GpuContext,
        bindings: &[vk::DescriptorSetLayoutBinding<'_>],
        resources: &[Resource<'_>],
    ) -> Result<SetObjects, Error> {
        let sh = &ctx.shared;
        let d = &sh.device;
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
        // SAFETY: valid device and create info; destroyed by `SetObjects::drop` (the struct is
        // built before anything else can fail).
        let layout = unsafe { d.create_descriptor_set_layout(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateDescriptorSetLayout"))?;
        let mut objects = SetObjects {
            sh: sh.clone(),
            layout,
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
        };
        let sizes: Vec<vk::DescriptorPoolSize> = bindings
            .iter()
            .map(|b| vk::DescriptorPoolSize {
                ty: b.descriptor_type,
                descriptor_count: 1,
            })
            .collect();
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid device; destroyed by `SetObjects::drop`.
        objects.pool = unsafe { d.create_descriptor_pool(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateDescriptorPool"))?;
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(objects.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for this one layout.
        objects.set = unsafe { d.allocate_descriptor_sets(&alloc) }
            .map_err(|r| vk_err(r, "vkAllocateDescriptorSets"))?[0];
        let writes: Vec<_> = bindings
            .iter()
            .zip(resources)
            .map(|(b, r)| (objects.set, b.binding, b.descriptor_type, *r))
            .collect();
        // SAFETY: the set, buffers, views and samplers are alive; each write's descriptor type
        // is its binding's in the layout.
        unsafe { write_descriptors(d, &writes) };
        Ok(objects)
    }
}

impl Drop for SetObjects {
    fn drop(&mut self) {
        // SAFETY: the owner's contract: no command buffer using the set is pending. Destroying
        // the pool frees the set; null handles are ignored.
        unsafe {
            self.sh.device.destroy_descriptor_pool(self.pool, None);
            self.sh
                .device
                .destroy_descriptor_set_layout(self.layout, None);
        }
    }
}

/// [`Error::Unsupported`] when `set` is not below the device's `maxBoundDescriptorSets`.
fn check_set(ctx: &GpuContext, set: u32) -> Result<(), Error> {
    let max = ctx.limits().max_bound_descriptor_sets;
    if set >= max {
        return Err(Error::Unsupported(format!(
            "descriptor set {set} (the device binds {max} sets)"
        )));
    }
    Ok(())
}

fn binding(
    binding: u32,
    ty: vk::DescriptorType,
    stages: vk::ShaderStageFlags,
) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default()
        .binding(binding)
        .descriptor_type(ty)
        .descriptor_count(1)
        .stage_flags(stages)
}

/// The exact filter's data on the device, bound for the caller's shaders
/// ([`meshcolors_gpu::shaders::exact_library`]).
#[derive(Debug)]
pub struct ExactShading {
    ctx: GpuContext,
    options: ShadingOptions,
    // Dropped first: the set references the buffers below.
    set: SetObjects,
    dense: DenseBuffers,
    params: Buffer,
    face_count: u32,
}

impl ExactShading {
    /// The WGSL library for descriptor set `set` ([`meshcolors_gpu::shaders::exact_library`]:
    /// its functions, contract and bindings), to concatenate with the caller's shader.
    pub fn wgsl_for_set(set: u32) -> String {
        exact_library(set)
    }

    /// The library's bindings (colors, faces, params), read by `stages`, for a caller who
    /// creates the set layout itself.
    pub fn layout_bindings(
        stages: vk::ShaderStageFlags,
    ) -> [vk::DescriptorSetLayoutBinding<'static>; 3] {
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        [
            binding(EXACT_COLORS_BINDING, storage, stages),
            binding(EXACT_FACES_BINDING, storage, stages),
            binding(
                EXACT_PARAMS_BINDING,
                vk::DescriptorType::UNIFORM_BUFFER,
                stages,
            ),
        ]
    }

    /// Uploads what `options` needs of `chain` (the dense lattice, [`meshcolors_gpu::DenseLattice`],
    /// and [`meshcolors_gpu::ExactParams`]) and builds the set layout and the set. Waits for the
    /// uploads.
    ///
    /// # Errors
    /// `options.set` at or above `maxBoundDescriptorSets`: [`Error::Unsupported`]; the lattice
    /// over `maxStorageBufferRange`: [`Error::TooLarge`] (before anything is allocated);
    /// Vulkan failures: [`Error::Backend`].
    pub fn new(ctx: &GpuContext, chain: &MipChain, options: ShadingOptions) -> Result<Self, Error> {
        check_set(ctx, options.set)?;
        let dense = DenseBuffers::upload(ctx, chain, options.mips)?;
        let face_count = chain.topology().face_count();
        let params = ExactParams::new(0, options.filter, face_count, options.mips);
        let params = Buffer::with_data(
            ctx,
            bytemuck::bytes_of(&params),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            Location::Device,
        )?;
        let set = SetObjects::new(
            ctx,
            &Self::layout_bindings(options.stages),
            &[
                Resource::Buffer(&dense.colors),
                Resource::Buffer(&dense.faces),
                Resource::Buffer(&params),
            ],
        )?;
        Ok(ExactShading {
            ctx: ctx.clone(),
            options,
            set,
            dense,
            params,
            face_count,
        })
    }

    /// [`ExactShading::wgsl_for_set`] of this shading's set index.
    pub fn wgsl(&self) -> String {
        exact_library(self.options.set)
    }

    /// The descriptor set index the WGSL and the pipeline layout use.
    pub fn set_index(&self) -> u32 {
        self.options.set
    }

    /// The options it was built with (the filter as last set).
    pub fn options(&self) -> ShadingOptions {
        self.options
    }

    /// The descriptor set layout, for the caller's pipeline layout at
    /// [`ExactShading::set_index`] (owned by the shading: keep it alive while the pipeline
    /// layout is in use).
    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set.layout
    }

    /// The descriptor set, to bind at [`ExactShading::set_index`].
    pub fn descriptor_set(&self) -> vk::DescriptorSet {
        self.set.set
    }

    /// Faces uploaded (`mc_face_count()`).
    pub fn face_count(&self) -> u32 {
        self.face_count
    }

    /// Bytes uploaded: colors and face table.
    pub fn uploaded_bytes(&self) -> u64 {
        self.dense.bytes
    }

    /// Changes the filter of `mc_sample_exact`: a copy into the uniform, submitted and waited
    /// for. Not while a command buffer that binds the set is pending. Errors: Vulkan failures,
    /// [`Error::Backend`].
    pub fn set_filter(&mut self, filter: Filter) -> Result<(), Error> {
        let p = ExactParams::new(0, filter, self.face_count, self.options.mips);
        self.params.write(&self.ctx, 0, bytemuck::bytes_of(&p))?;
        self.options.filter = filter;
        Ok(())
    }
}

/// The hardware path's data on the device (the core texture layout in a 2D array image and
/// its sampler), bound for the caller's shaders ([`meshcolors_gpu::shaders::hardware_library`]).
///
/// The caller's vertices carry each face corner's 4D coordinate,
/// [`HardwareShading::corner_coords`] (non-indexed: a corner's coordinate belongs to its face).
/// The filter is fixed at creation ([`ShadingOptions::filter`]): the sampler goes with it.
#[derive(Debug)]
pub struct HardwareShading {
    options: ShadingOptions,
    // Dropped first: the set references the image, sampler and buffers below.
    set: SetObjects,
    data: HwData,
    _params: Buffer,
    face_count: u32,
}

impl HardwareShading {
    /// The library's bindings (frames, atlas, sampler, params), read by `stages`, for a caller
    /// who creates the set layout itself.
    pub fn layout_bindings(
        stages: vk::ShaderStageFlags,
    ) -> [vk::DescriptorSetLayoutBinding<'static>; 4] {
        [
            binding(
                HARDWARE_FRAMES_BINDING,
                vk::DescriptorType::STORAGE_BUFFER,
                stages,
            ),
            binding(
                HARDWARE_ATLAS_BINDING,
                vk::DescriptorType::SAMPLED_IMAGE,
                stages,
            ),
            binding(
                HARDWARE_SAMPLER_BINDING,
                vk::DescriptorType::SAMPLER,
                stages,
            ),
            binding(
                HARDWARE_PARAMS_BINDING,
                vk::DescriptorType::UNIFORM_BUFFER,
                stages,
            ),
        ]
    }

    /// The WGSL library for descriptor set `set` (the 2D array atlas this backend binds).
    pub fn wgsl_for_set(set: u32) -> String {
        hardware_library(set, false)
    }

    /// Lays `chain` out in an image of `format` (layout choices `hardware`), uploads what
    /// `options` needs and builds the set layout and the set. Waits for the uploads.
    ///
    /// # Errors
    /// `options.set` at or above `maxBoundDescriptorSets`, or `format` without linear
    /// filtering here: [`Error::Unsupported`]; a layout over the image limits:
    /// [`Error::TooLarge`], and the layout's own errors; Vulkan failures: [`Error::Backend`].
    pub fn new(
        ctx: &GpuContext,
        chain: &MipChain,
        format: TexelFormat,
        hardware: HardwareOptions,
        options: ShadingOptions,
    ) -> Result<Self, Error> {
        Self::with_anisotropy(ctx, chain, (format, hardware), options, None)
    }

    /// [`HardwareShading::new`] for the built-in renderer's anisotropic mode too: with
    /// `anisotropic`, the anisotropic sampler and the uniform's clamp (`fs_hw_aniso`).
    pub(crate) fn with_anisotropy(
        ctx: &GpuContext,
        chain: &MipChain,
        (format, hardware): (TexelFormat, HardwareOptions),
        options: ShadingOptions,
        anisotropic: Option<u16>,
    ) -> Result<Self, Error> {
        check_set(ctx, options.set)?;
        let data = HwData::new(ctx, chain, format, hardware, options.mips, anisotropic)?;
        let params = data
            .params(0, options.filter)
            .with_anisotropy(u32::from(anisotropic.unwrap_or(1)));
        let params = Buffer::with_data(
            ctx,
            bytemuck::bytes_of(&params),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            Location::Device,
        )?;
        let set = SetObjects::new(
            ctx,
            &Self::layout_bindings(options.stages),
            &[
                Resource::Buffer(&data.frames),
                Resource::Image(&data.image),
                Resource::Sampler(data.sampler(options.filter)),
                Resource::Buffer(&params),
            ],
        )?;
        Ok(HardwareShading {
            options,
            set,
            data,
            _params: params,
            face_count: chain.topology().face_count(),
        })
    }

    /// [`HardwareShading::wgsl_for_set`] of this shading's set index.
    pub fn wgsl(&self) -> String {
        hardware_library(self.options.set, false)
    }

    /// The per-corner 4D coordinates `[u0.x, u0.y, delta.x, delta.y]` of `face`'s corners, in
    /// the order of [`meshcolors::Topology::face`]. [`Error::FaceOutOfRange`] past the last
    /// face.
    pub fn corner_coords(&self, face: u32) -> Result<[[f32; 4]; 3], Error> {
        self.data.layout.corner_coords(face)
    }

    /// The texture layout uploaded.
    pub fn texture_layout(&self) -> &TextureLayout {
        &self.data.layout
    }

    /// The descriptor set index the WGSL and the pipeline layout use.
    pub fn set_index(&self) -> u32 {
        self.options.set
    }

    /// The options it was built with.
    pub fn options(&self) -> ShadingOptions {
        self.options
    }

    /// The descriptor set layout, for the caller's pipeline layout at
    /// [`HardwareShading::set_index`].
    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set.layout
    }

    /// The descriptor set, to bind at [`HardwareShading::set_index`].
    pub fn descriptor_set(&self) -> vk::DescriptorSet {
        self.set.set
    }

    /// Faces uploaded (`mc_hardware_face_count()`).
    pub fn face_count(&self) -> u32 {
        self.face_count
    }

    /// Bytes uploaded: texels and face frames.
    pub fn uploaded_bytes(&self) -> u64 {
        self.data.bytes
    }
}
