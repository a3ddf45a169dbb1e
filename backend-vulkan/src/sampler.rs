//! [`VulkanSampler`]: [`meshcolors::Sampler`] as a compute dispatch over a batch of queries.
//!
//! # Design
//! The batch is validated on the host first (a bad query is an error before any GPU work),
//! then cut into chunks that respect `maxComputeWorkGroupCount[0]` (workgroups of 64) and
//! `maxStorageBufferRange`. Each chunk is written as raw [`Query`] bytes (`Pod`, 20 bytes, the
//! shader's struct), dispatched, and read back from host-visible memory.

use std::borrow::Cow;
use std::sync::Arc;

use ash::vk;
use meshcolors::{
    Capabilities, Color, Error, Filter, FilterSet, MipChain, Path, Query, Resolution, Sampler,
    SamplerInfo, TexelFormat, Topology, filter::select_levels, validate_batch,
};

use crate::dense::{DenseBuffers, Params, filter_code};
use crate::hardware::{HardwareOptions, HwData};
use crate::shader::{Stage, compile};
use crate::{Bind, Buffer, ComputePipeline, Context, Location, Resource};

/// Which path a sampler or renderer takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GpuPath {
    /// Exact filtering in WGSL `f32` from storage buffers (the dense lattice).
    Software,
    /// The core 2D texture layout in an image of this format, filtered by the texture unit.
    Hardware(TexelFormat),
}

impl GpuPath {
    /// The core [`Path`].
    pub fn path(self) -> Path {
        match self {
            GpuPath::Software => Path::Exact,
            GpuPath::Hardware(_) => Path::Hardware,
        }
    }

    /// The texel format of a hardware path.
    pub fn format(self) -> Option<TexelFormat> {
        match self {
            GpuPath::Software => None,
            GpuPath::Hardware(f) => Some(f),
        }
    }
}

/// How to build a [`VulkanSampler`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SamplerOptions {
    /// The path.
    pub path: GpuPath,
    /// Upload the coarser levels. Without them a query that would read one is refused
    /// ([`Error::Unsupported`]) rather than answered from the finest level.
    pub mips: bool,
    /// Layout choices of the hardware path (ignored by the software path).
    pub hardware: HardwareOptions,
}

impl Default for SamplerOptions {
    fn default() -> Self {
        SamplerOptions {
            path: GpuPath::Software,
            mips: true,
            hardware: HardwareOptions::default(),
        }
    }
}

const WORKGROUP: u32 = 64;

/// Largest number of queries one dispatch takes.
pub(crate) fn chunk_capacity(limits: &vk::PhysicalDeviceLimits, query_bytes: u64) -> u64 {
    let groups = u64::from(limits.max_compute_work_group_count[0]) * u64::from(WORKGROUP);
    let binding = u64::from(limits.max_storage_buffer_range);
    groups.min(binding / query_bytes).min(binding / 16).max(1)
}

/// Replaces infinite lods (allowed by [`Query`]) by finite ones selecting the same levels:
/// WGSL lets an implementation assume there are no infinities.
pub(crate) fn finite_lods(queries: &[Query]) -> Cow<'_, [Query]> {
    if queries.iter().all(|q| q.lod.is_finite()) {
        return Cow::Borrowed(queries);
    }
    Cow::Owned(
        queries
            .iter()
            .map(|q| Query {
                lod: q.lod.clamp(-1.0e9, 1.0e9),
                ..*q
            })
            .collect(),
    )
}

/// The pipeline and data of one path.
#[derive(Debug)]
enum Kernel {
    Exact(DenseBuffers),
    Hardware(Box<HwData>),
}

#[derive(Debug)]
struct Batch {
    params: Buffer,
    queries: Buffer,
    out: Buffer,
    capacity: u64,
}

impl Batch {
    fn new(ctx: &Context, capacity: u64) -> Result<Batch, Error> {
        let s = vk::BufferUsageFlags::STORAGE_BUFFER;
        Ok(Batch {
            // Large enough for either path's parameters.
            params: Buffer::new(
                ctx,
                std::mem::size_of::<crate::hardware::HwParams>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                Location::Host,
            )?,
            queries: Buffer::new(ctx, capacity * 20, s, Location::Host)?,
            out: Buffer::new(ctx, capacity * 16, s, Location::Host)?,
            capacity,
        })
    }
}

/// [`meshcolors::Sampler`] on a Vulkan device.
#[derive(Debug)]
pub struct VulkanSampler {
    ctx: Context,
    topo: Arc<Topology>,
    face_levels: Vec<u8>,
    options: SamplerOptions,
    caps: Capabilities,
    pipeline: ComputePipeline,
    kernel: Kernel,
    batch: Option<Batch>,
}

fn software_capabilities(ctx: &Context, mips: bool) -> Capabilities {
    Capabilities {
        filters: FilterSet::ALL,
        formats: Vec::new(),
        max_resolution: Resolution::MAX,
        max_faces: (u64::from(ctx.limits().max_storage_buffer_range) / 16).min(u64::from(u32::MAX))
            as u32,
        mips,
        hdr: true,
        max_texture_dimension: None,
        precision: None,
    }
}

impl VulkanSampler {
    /// What a sampler built with `options` would report, without building one: for a
    /// registry that lists configurations before it has a mesh. Errors:
    /// [`Error::Unsupported`] for a hardware format the device cannot filter.
    pub fn capabilities_for(ctx: &Context, options: SamplerOptions) -> Result<Capabilities, Error> {
        match options.path {
            GpuPath::Software => Ok(software_capabilities(ctx, options.mips)),
            GpuPath::Hardware(format) => {
                crate::hardware::check_filterable(ctx, format)?;
                Ok(crate::hardware::capabilities(
                    ctx,
                    format,
                    options.hardware,
                    options.mips,
                ))
            }
        }
    }

    /// Uploads `chain` for `options.path` and builds only that path's pipeline.
    ///
    /// Errors: [`Error::TooLarge`] when the data exceeds the device's limits,
    /// [`Error::Unsupported`] for the hardware path (see the crate docs), [`Error::Backend`]
    /// for device failures.
    pub fn new(ctx: &Context, chain: &MipChain, options: SamplerOptions) -> Result<Self, Error> {
        let topo = chain.shared_topology().clone();
        let faces = topo.face_count();
        let face_levels: Vec<u8> = (0..faces).map(|f| chain.face_level(f)).collect();
        let (kernel, spirv, caps) = match options.path {
            GpuPath::Software => {
                let dense = DenseBuffers::upload(ctx, chain, options.mips)?;
                let spirv = compile(
                    meshcolors::shaders::EXACT,
                    "cs_sample_exact",
                    Stage::Compute,
                )?;
                let caps = software_capabilities(ctx, options.mips);
                (Kernel::Exact(dense), spirv, caps)
            }
            GpuPath::Hardware(format) => {
                let data = HwData::new(ctx, chain, format, options.hardware, options.mips)?;
                let spirv = compile(
                    meshcolors::shaders::HARDWARE,
                    "cs_sample_hw",
                    Stage::Compute,
                )?;
                let caps = data.capabilities(ctx);
                (Kernel::Hardware(Box::new(data)), spirv, caps)
            }
        };
        let pipeline = ComputePipeline::new(ctx, &spirv)?;
        Ok(VulkanSampler {
            ctx: ctx.clone(),
            topo,
            face_levels,
            options,
            caps,
            pipeline,
            kernel,
            batch: None,
        })
    }

    /// The options it was built with.
    pub fn options(&self) -> SamplerOptions {
        self.options
    }

    /// Bytes uploaded for the mesh (colors and face table, or texels and frames).
    pub fn uploaded_bytes(&self) -> u64 {
        match &self.kernel {
            Kernel::Exact(d) => d.bytes,
            Kernel::Hardware(h) => h.bytes,
        }
    }

    /// Bytes the device allocates for the mesh: for the hardware path the whole image (every
    /// layer and mip, power-of-two padding included), which is more than the texels written.
    pub fn allocated_bytes(&self) -> u64 {
        match &self.kernel {
            Kernel::Exact(d) => d.bytes,
            Kernel::Hardware(h) => h.allocated,
        }
    }

    /// The texture layout of the hardware path.
    pub fn layout(&self) -> Option<&meshcolors::layout::TextureLayout> {
        match &self.kernel {
            Kernel::Exact(_) => None,
            Kernel::Hardware(h) => Some(&h.layout),
        }
    }

    /// The device it runs on.
    pub fn context(&self) -> &Context {
        &self.ctx
    }

    fn check_levels(&self, filter: Filter, queries: &[Query]) -> Result<(), Error> {
        if self.options.mips {
            return Ok(());
        }
        for (n, q) in queries.iter().enumerate() {
            let kf = self.face_levels[q.face as usize];
            let b = select_levels(filter, kf, q.lod);
            if b.fine != kf || b.t != 0.0 {
                return Err(Error::Unsupported(format!(
                    "query {n} reads a coarser level (lod {}), but the sampler was built \
                     without mips",
                    q.lod
                )));
            }
        }
        Ok(())
    }
}

impl Sampler for VulkanSampler {
    fn info(&self) -> SamplerInfo {
        let i = self.ctx.info();
        let what = match &self.kernel {
            Kernel::Exact(_) => "f32 storage buffers".to_string(),
            Kernel::Hardware(h) => h.detail(),
        };
        SamplerInfo {
            backend: "vulkan".into(),
            path: self.options.path.path(),
            format: self.options.path.format(),
            detail: format!(
                "{what} on {} (Vulkan {}, {})",
                i.name, i.api_version, i.device_type
            ),
        }
    }

    fn capabilities(&self) -> &Capabilities {
        &self.caps
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        validate_batch(&self.topo, &self.caps, filter, queries, out)?;
        self.check_levels(filter, queries)?;
        if queries.is_empty() {
            return Ok(());
        }
        let cap = chunk_capacity(self.ctx.limits(), 20);
        let need = (queries.len() as u64).min(cap);
        if self.batch.as_ref().is_none_or(|b| b.capacity < need) {
            self.batch = None;
            self.batch = Some(Batch::new(&self.ctx, need)?);
        }
        let Some(batch) = self.batch.as_ref() else {
            return Err(Error::Backend("batch buffers missing".into()));
        };
        let faces = self.topo.face_count();
        for (qs, os) in queries
            .chunks(cap as usize)
            .zip(out.chunks_mut(cap as usize))
        {
            let n = qs.len() as u32;
            let qs = finite_lods(qs);
            batch
                .queries
                .write(&self.ctx, 0, bytemuck::cast_slice(&qs))?;
            let groups = [n.div_ceil(WORKGROUP), 1, 1];
            match &self.kernel {
                Kernel::Exact(dense) => {
                    let params = Params {
                        count: n,
                        filter: filter_code(filter),
                        face_count: faces,
                        mips: u32::from(self.options.mips),
                    };
                    batch
                        .params
                        .write(&self.ctx, 0, bytemuck::bytes_of(&params))?;
                    let binds = [
                        Bind::new(0, 0, Resource::Buffer(&dense.colors)),
                        Bind::new(0, 1, Resource::Buffer(&dense.faces)),
                        Bind::new(0, 2, Resource::Buffer(&batch.params)),
                        Bind::new(0, 3, Resource::Buffer(&batch.queries)),
                        Bind::new(0, 4, Resource::Buffer(&batch.out)),
                    ];
                    self.pipeline.dispatch(&self.ctx, &binds, groups)?;
                }
                Kernel::Hardware(hw) => {
                    let params = hw.params(n, filter);
                    batch
                        .params
                        .write(&self.ctx, 0, bytemuck::bytes_of(&params))?;
                    let binds = [
                        Bind::new(0, 0, Resource::Buffer(&hw.frames)),
                        Bind::new(0, 1, Resource::Image(&hw.image)),
                        Bind::new(0, 2, Resource::Sampler(hw.sampler(filter))),
                        Bind::new(0, 3, Resource::Buffer(&batch.params)),
                        Bind::new(0, 4, Resource::Buffer(&batch.queries)),
                        Bind::new(0, 5, Resource::Buffer(&batch.out)),
                    ];
                    self.pipeline.dispatch(&self.ctx, &binds, groups)?;
                }
            }
            let mut colors = vec![[0f32; 4]; n as usize];
            batch
                .out
                .read(&self.ctx, 0, bytemuck::cast_slice_mut(&mut colors))?;
            for (o, c) in os.iter_mut().zip(&colors) {
                *o = Color::from_array(*c);
            }
        }
        Ok(())
    }
}
