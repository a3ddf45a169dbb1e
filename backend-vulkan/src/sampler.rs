//! [`VulkanSampler`]: [`meshcolors::Sampler`] as a compute dispatch over a batch of queries.
//!
//! # Design
//! The batch is validated on the host first (a bad query is an error before any GPU work),
//! then cut into chunks that respect `maxComputeWorkGroupCount[0]` (workgroups of 64) and
//! `maxStorageBufferRange`. Each chunk is written as raw [`Query`] bytes (`Pod`, 20 bytes, the
//! shader's struct), dispatched, and read back from host-visible memory.

use std::sync::Arc;

use ash::vk;
use meshcolors::{
    Capabilities, Color, Error, Filter, MipChain, Query, Sampler, SamplerInfo, Topology,
    validate_batch,
};
use meshcolors_gpu::{
    HwParams, QUERY_BYTES, WORKGROUP, check_levels, finite_lods, software_capabilities,
};

use crate::dense::{DenseBuffers, Params};
use crate::hardware::HwData;
use crate::shader::{Stage, compile};
use crate::{Bind, Buffer, ComputePipeline, GpuContext, Location, Resource};

/// Which path a sampler or renderer takes, and how to build a [`VulkanSampler`]: shared
/// with the wgpu backend.
pub use meshcolors_gpu::{GpuPath, SamplerOptions};

/// Largest number of queries one dispatch takes (see [`meshcolors_gpu::chunk_capacity`]).
pub(crate) fn chunk_capacity(limits: &vk::PhysicalDeviceLimits, query_bytes: u64) -> u64 {
    meshcolors_gpu::chunk_capacity(
        limits.max_compute_work_group_count[0],
        u64::from(limits.max_storage_buffer_range),
        query_bytes,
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
    fn new(ctx: &GpuContext, capacity: u64) -> Result<Batch, Error> {
        let s = vk::BufferUsageFlags::STORAGE_BUFFER;
        Ok(Batch {
            // Large enough for either path's parameters.
            params: Buffer::new(
                ctx,
                std::mem::size_of::<HwParams>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                Location::Host,
            )?,
            queries: Buffer::new(ctx, capacity * QUERY_BYTES, s, Location::Host)?,
            out: Buffer::new(ctx, capacity * 16, s, Location::Host)?,
            capacity,
        })
    }
}

/// [`meshcolors::Sampler`] on a Vulkan device.
#[derive(Debug)]
pub struct VulkanSampler {
    ctx: GpuContext,
    topo: Arc<Topology>,
    face_levels: Vec<u8>,
    options: SamplerOptions,
    caps: Capabilities,
    pipeline: ComputePipeline,
    kernel: Kernel,
    batch: Option<Batch>,
}

fn software_caps(ctx: &GpuContext, mips: bool) -> Capabilities {
    software_capabilities(u64::from(ctx.limits().max_storage_buffer_range), mips)
}

impl VulkanSampler {
    /// What a sampler built with `options` would report, without building one: for a
    /// registry that lists configurations before it has a mesh. Errors:
    /// [`Error::Unsupported`] for a hardware format the device cannot filter.
    pub fn capabilities_for(
        ctx: &GpuContext,
        options: SamplerOptions,
    ) -> Result<Capabilities, Error> {
        match options.path {
            GpuPath::Exact => Ok(software_caps(ctx, options.mips)),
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
    pub fn new(ctx: &GpuContext, chain: &MipChain, options: SamplerOptions) -> Result<Self, Error> {
        let topo = chain.shared_topology().clone();
        let faces = topo.face_count();
        let face_levels: Vec<u8> = (0..faces).map(|f| chain.face_level(f)).collect();
        let (kernel, spirv, caps) = match options.path {
            GpuPath::Exact => {
                let dense = DenseBuffers::upload(ctx, chain, options.mips)?;
                let spirv = compile(
                    meshcolors_gpu::shaders::EXACT,
                    "cs_sample_exact",
                    Stage::Compute,
                )?;
                let caps = software_caps(ctx, options.mips);
                (Kernel::Exact(dense), spirv, caps)
            }
            GpuPath::Hardware(format) => {
                let data = HwData::new(ctx, chain, format, options.hardware, options.mips, None)?;
                let spirv = compile(
                    meshcolors_gpu::shaders::HARDWARE,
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
    pub fn context(&self) -> &GpuContext {
        &self.ctx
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
        check_levels(&self.face_levels, self.options.mips, filter, queries)?;
        if queries.is_empty() {
            return Ok(());
        }
        let cap = chunk_capacity(self.ctx.limits(), QUERY_BYTES);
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
                    let params = Params::new(n, filter, faces, self.options.mips);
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
