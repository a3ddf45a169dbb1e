//! [`WgpuSampler`]: [`meshcolors::Sampler`] as a compute pass over a batch of queries.
//!
//! # Design
//! A batch is validated on the host first (so a bad query is an error before any GPU work),
//! then cut into chunks that respect `max_compute_workgroups_per_dimension` (65 535 workgroups
//! of 64 queries) and the storage-binding and buffer size limits. Each chunk is uploaded as
//! raw [`Query`] bytes (the type is `Pod`, 20 bytes, and so is the shader's struct), dispatched,
//! copied to a mappable buffer and read back.

use std::sync::Arc;

use meshcolors::{
    Capabilities, Color, Error, Filter, MipChain, Query, SamplerInfo, Topology, validate_batch,
};
use meshcolors_gpu::{QUERY_BYTES, WORKGROUP, check_levels, finite_lods, software_capabilities};

#[cfg(not(target_arch = "wasm32"))]
use meshcolors::Sampler;

use crate::GpuContext;
use crate::hardware::{HardwareKernel, hardware_capabilities_for};
use crate::software::{DenseBuffers, Params, buffer_entry};

/// Which path a sampler or renderer takes, and how to build a [`WgpuSampler`]: shared with
/// the Vulkan backend.
pub use meshcolors_gpu::{GpuPath, SamplerOptions};

/// Largest number of queries one dispatch takes on a device with `limits` (see
/// [`meshcolors_gpu::chunk_capacity`]).
pub(crate) fn chunk_capacity(limits: &wgpu::Limits, query_bytes: u64) -> u64 {
    meshcolors_gpu::chunk_capacity(
        limits.max_compute_workgroups_per_dimension,
        limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size),
        query_bytes,
    )
}

/// A compute pipeline that answers [`Query`]s: the exact kernel or a hardware one.
#[derive(Debug)]
enum Kernel {
    Exact(ExactKernel),
    // Boxed: the hardware kernel carries its level table.
    Hardware(Box<HardwareKernel>),
}

#[derive(Debug)]
struct ExactKernel {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    dense: DenseBuffers,
}

impl ExactKernel {
    async fn new(ctx: &GpuContext, chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let dense = DenseBuffers::upload(ctx, chain, mips).await?;
        let (pipeline, layout) = ctx
            .scoped_async("exact compute pipeline", || {
                let d = ctx.device();
                let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors exact"),
                    source: wgpu::ShaderSource::Wgsl(meshcolors_gpu::shaders::EXACT.into()),
                });
                use wgpu::BufferBindingType as B;
                let c = wgpu::ShaderStages::COMPUTE;
                let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("meshcolors exact compute"),
                    entries: &[
                        buffer_entry(0, c, B::Storage { read_only: true }),
                        buffer_entry(1, c, B::Storage { read_only: true }),
                        buffer_entry(2, c, B::Uniform),
                        buffer_entry(3, c, B::Storage { read_only: true }),
                        buffer_entry(4, c, B::Storage { read_only: false }),
                    ],
                });
                let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("meshcolors exact compute"),
                    bind_group_layouts: &[Some(&layout)],
                    immediate_size: 0,
                });
                let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("meshcolors exact compute"),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some("cs_sample_exact"),
                    compilation_options: Default::default(),
                    cache: None,
                });
                (pipeline, layout)
            })
            .await?;
        Ok(ExactKernel {
            pipeline,
            layout,
            dense,
        })
    }
}

/// Per-batch buffers, sized for one chunk.
#[derive(Debug)]
pub(crate) struct BatchBuffers {
    pub(crate) queries: wgpu::Buffer,
    pub(crate) out: wgpu::Buffer,
    pub(crate) readback: wgpu::Buffer,
    pub(crate) params: wgpu::Buffer,
    pub(crate) capacity: u64,
}

impl BatchBuffers {
    pub(crate) async fn new(
        ctx: &GpuContext,
        capacity: u64,
        query_bytes: u64,
    ) -> Result<Self, Error> {
        ctx.check_buffer("query chunk (bytes)", capacity * query_bytes, true)?;
        ctx.check_buffer("result chunk (bytes)", capacity * 16, true)?;
        ctx.scoped_async("batch buffers", || {
            let d = ctx.device();
            let mk = |label, size, usage| {
                d.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size,
                    usage,
                    mapped_at_creation: false,
                })
            };
            use wgpu::BufferUsages as U;
            BatchBuffers {
                queries: mk(
                    "meshcolors queries",
                    capacity * query_bytes,
                    U::STORAGE | U::COPY_DST,
                ),
                out: mk(
                    "meshcolors results",
                    capacity * 16,
                    U::STORAGE | U::COPY_SRC,
                ),
                readback: mk(
                    "meshcolors readback",
                    capacity * 16,
                    U::MAP_READ | U::COPY_DST,
                ),
                params: mk("meshcolors params", 16, U::UNIFORM | U::COPY_DST),
                capacity,
            }
        })
        .await
    }
}

/// [`meshcolors::Sampler`] on a wgpu device.
#[derive(Debug)]
pub struct WgpuSampler {
    ctx: GpuContext,
    topo: Arc<Topology>,
    face_levels: Vec<u8>,
    options: SamplerOptions,
    caps: Capabilities,
    kernel: Kernel,
    batch: Option<BatchBuffers>,
    uploaded: u64,
}

/// What the software path can do on `ctx`.
fn software_caps(ctx: &GpuContext, mips: bool) -> Capabilities {
    software_capabilities(ctx.limits().max_storage_buffer_binding_size, mips)
}

impl WgpuSampler {
    /// The capabilities a sampler built with `options` on `ctx` will report, without building
    /// it. [`Error::Unsupported`] when the device cannot filter the hardware path's format.
    pub fn capabilities_for(
        ctx: &GpuContext,
        options: SamplerOptions,
    ) -> Result<Capabilities, Error> {
        match options.path {
            GpuPath::Exact => Ok(software_caps(ctx, options.mips)),
            GpuPath::Hardware(format) => {
                hardware_capabilities_for(ctx, format, options.hardware, options.mips)
            }
        }
    }

    /// Uploads `chain` for `options.path` and compiles only that path's kernel, blocking
    /// ([`WgpuSampler::new_async`] run to completion; native only).
    ///
    /// Errors: [`Error::TooLarge`] when the data exceeds the device's buffer or texture limits,
    /// [`Error::Unsupported`] when the device cannot filter the hardware path's format,
    /// [`Error::Backend`] for device failures.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(ctx: &GpuContext, chain: &MipChain, options: SamplerOptions) -> Result<Self, Error> {
        pollster::block_on(Self::new_async(ctx, chain, options))
    }

    /// [`WgpuSampler::new`] without blocking on the error scopes: the way to build one in a
    /// browser. Same errors.
    pub async fn new_async(
        ctx: &GpuContext,
        chain: &MipChain,
        options: SamplerOptions,
    ) -> Result<Self, Error> {
        let topo = chain.shared_topology().clone();
        let faces = topo.face_count();
        let face_levels: Vec<u8> = (0..faces).map(|f| chain.face_level(f)).collect();
        let (kernel, caps, uploaded) = match options.path {
            GpuPath::Exact => {
                let k = ExactKernel::new(ctx, chain, options.mips).await?;
                let caps = software_caps(ctx, options.mips);
                let bytes = k.dense.bytes;
                (Kernel::Exact(k), caps, bytes)
            }
            GpuPath::Hardware(format) => {
                let k =
                    HardwareKernel::new(ctx, chain, format, options.hardware, options.mips).await?;
                let caps = k.capabilities(ctx);
                let bytes = k.bytes();
                (Kernel::Hardware(Box::new(k)), caps, bytes)
            }
        };
        Ok(WgpuSampler {
            ctx: ctx.clone(),
            topo,
            face_levels,
            options,
            caps,
            kernel,
            batch: None,
            uploaded,
        })
    }

    /// Who this sampler is ([`meshcolors::Sampler::info`], which on native returns the same; available
    /// on every target).
    pub fn info(&self) -> SamplerInfo {
        let detail = match &self.kernel {
            Kernel::Exact(_) => format!("f32 storage buffers on {}", self.ctx.describe()),
            Kernel::Hardware(k) => format!("{} on {}", k.detail(), self.ctx.describe()),
        };
        SamplerInfo {
            backend: "wgpu".into(),
            path: self.options.path.path(),
            format: self.options.path.format(),
            detail,
        }
    }

    /// What it can do ([`meshcolors::Sampler::capabilities`], on every target).
    pub fn capabilities(&self) -> &Capabilities {
        &self.caps
    }

    /// Filters `queries` into `out` ([`meshcolors::Sampler::sample`] without blocking: each chunk's
    /// submission and readback are awaited). The way to sample in a browser; same checks and
    /// errors, same results.
    pub async fn sample_async(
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
        // Both kernels read raw `Query`s.
        let query_bytes = QUERY_BYTES;
        let cap = chunk_capacity(self.ctx.limits(), query_bytes);
        let need = (queries.len() as u64).min(cap);
        if self.batch.as_ref().is_none_or(|b| b.capacity < need) {
            self.batch = Some(BatchBuffers::new(&self.ctx, need, query_bytes).await?);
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
            match &self.kernel {
                Kernel::Exact(k) => {
                    let qs = finite_lods(qs);
                    run_exact(&self.ctx, k, batch, filter, &qs, faces, self.options.mips).await?;
                }
                Kernel::Hardware(k) => k.run(&self.ctx, batch, filter, qs).await?,
            }
            let bytes = self
                .ctx
                .read_buffer_async(&batch.readback, u64::from(n) * 16)
                .await?;
            let colors: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
            for (o, c) in os.iter_mut().zip(colors) {
                *o = Color::from_array(*c);
            }
        }
        Ok(())
    }

    /// The options it was built with.
    pub fn options(&self) -> SamplerOptions {
        self.options
    }

    /// Bytes of mesh-color data uploaded (buffers or textures, with the face tables).
    pub fn uploaded_bytes(&self) -> u64 {
        self.uploaded
    }

    /// Bytes the GPU allocates for the mesh-color data (a texture's padding and unwritten
    /// mips included); equal to [`WgpuSampler::uploaded_bytes`] for the software path.
    pub fn allocated_bytes(&self) -> u64 {
        match &self.kernel {
            Kernel::Exact(_) => self.uploaded,
            Kernel::Hardware(k) => k.allocated(),
        }
    }

    /// Width and height of a hardware sampler's texture (the layout's page, or for tight
    /// levels without mips the rectangle needed, rounded up to powers of two when
    /// [`crate::HardwareOptions::pow2_extent`]); `None` for the software path.
    pub fn texture_size(&self) -> Option<[u32; 2]> {
        match &self.kernel {
            Kernel::Exact(_) => None,
            Kernel::Hardware(k) => Some(k.texture_size()),
        }
    }

    /// The texture layout of a hardware sampler, `None` for the software path.
    pub fn layout(&self) -> Option<&meshcolors::layout::TextureLayout> {
        match &self.kernel {
            Kernel::Exact(_) => None,
            Kernel::Hardware(k) => Some(k.layout()),
        }
    }

    /// The device it runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }
}

/// Blocking: [`WgpuSampler::sample_async`] run to completion. Native only: a browser cannot
/// block, and there the inherent `info`, `capabilities` and `sample_async` stand in.
#[cfg(not(target_arch = "wasm32"))]
impl Sampler for WgpuSampler {
    fn info(&self) -> SamplerInfo {
        WgpuSampler::info(self)
    }

    fn capabilities(&self) -> &Capabilities {
        WgpuSampler::capabilities(self)
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        pollster::block_on(self.sample_async(filter, queries, out))
    }
}

async fn run_exact(
    ctx: &GpuContext,
    k: &ExactKernel,
    batch: &BatchBuffers,
    filter: Filter,
    qs: &[Query],
    faces: u32,
    mips: bool,
) -> Result<(), Error> {
    let n = qs.len() as u32;
    let params = Params::new(n, filter, faces, mips);
    let encoder = ctx
        .scoped_async("exact dispatch", || {
            let q = ctx.queue();
            q.write_buffer(&batch.params, 0, bytemuck::bytes_of(&params));
            q.write_buffer(&batch.queries, 0, bytemuck::cast_slice(qs));
            let d = ctx.device();
            let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("meshcolors exact compute"),
                layout: &k.layout,
                entries: &[
                    bind(0, &k.dense.colors),
                    bind(1, &k.dense.faces),
                    bind(2, &batch.params),
                    bind(3, &batch.queries),
                    bind(4, &batch.out),
                ],
            });
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&k.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(n.div_ceil(WORKGROUP), 1, 1);
            }
            enc.copy_buffer_to_buffer(&batch.out, 0, &batch.readback, 0, u64::from(n) * 16);
            enc
        })
        .await?;
    ctx.submit_and_wait_async("exact sampling", encoder).await
}

/// A whole-buffer binding.
pub(crate) fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_respect_workgroup_and_binding_limits() {
        let mut l = wgpu::Limits {
            max_compute_workgroups_per_dimension: 65_535,
            max_storage_buffer_binding_size: 128 << 20,
            max_buffer_size: 256 << 20,
            ..Default::default()
        };
        assert_eq!(chunk_capacity(&l, 20), 65_535 * 64);
        l.max_storage_buffer_binding_size = 1 << 20;
        assert_eq!(chunk_capacity(&l, 20), (1 << 20) / 20);
        l.max_buffer_size = 1000;
        assert_eq!(chunk_capacity(&l, 20), 50);
    }
}
