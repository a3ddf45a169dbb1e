//! [`PlainTextureSampler`]: an ordinary mipmapped 2D texture sampled by the same kind of
//! compute kernel as the mesh-color paths ([`meshcolors_gpu::shaders::PLAIN`]), so that benchmarks
//! can report mesh-color throughput as a ratio to plain texturing on the same device.

use meshcolors::{Color, Error, Filter, Query, TexelFormat};

use crate::GpuContext;
use crate::hardware::{check_filterable, wgpu_format};
use crate::sampler::{BatchBuffers, bind, chunk_capacity};
use crate::software::{buffer_entry, filter_code};

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PlainParams {
    count: u32,
    mode: u32,
    levels: u32,
    pad: u32,
}

/// A `size x size` texture of `format` with a full mip chain and a smooth procedural
/// pattern, sampled at `uv = (b1, b2)` of each [`Query`] (the face is ignored).
#[derive(Debug)]
pub struct PlainTextureSampler {
    ctx: GpuContext,
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    linear: wgpu::Sampler,
    nearest: wgpu::Sampler,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    levels: u32,
    batch: Option<BatchBuffers>,
}

impl PlainTextureSampler {
    /// Creates and fills the texture, blocking ([`PlainTextureSampler::new_async`] run to
    /// completion; native only). Errors: [`Error::Unsupported`] for a format the device
    /// cannot filter, [`Error::TooLarge`] over the texture limit.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(ctx: &GpuContext, format: TexelFormat, size: u32) -> Result<Self, Error> {
        pollster::block_on(Self::new_async(ctx, format, size))
    }

    /// [`PlainTextureSampler::new`] without blocking on the error scopes. Same errors.
    pub async fn new_async(
        ctx: &GpuContext,
        format: TexelFormat,
        size: u32,
    ) -> Result<Self, Error> {
        check_filterable(ctx, format)?;
        ctx.check_texture("plain texture", size, size)?;
        let levels = 32 - size.leading_zeros();
        let texture = ctx
            .scoped_async("plain texture", || {
                ctx.device().create_texture(&wgpu::TextureDescriptor {
                    label: Some("meshcolors plain texture"),
                    size: wgpu::Extent3d {
                        width: size,
                        height: size,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: levels,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu_format(format),
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                })
            })
            .await?;
        for m in 0..levels {
            let s = (size >> m).max(1);
            let texels: Vec<Color> = (0..s * s)
                .map(|n| {
                    let (x, y) = ((n % s) as f32 / s as f32, (n / s) as f32 / s as f32);
                    Color::new(
                        0.5 + 0.5 * (9.0 * x).sin(),
                        0.5 + 0.5 * (7.0 * y).cos(),
                        x * y,
                        1.0,
                    )
                })
                .collect();
            let bytes = format.encode(&texels)?;
            ctx.scoped_async("plain texture upload", || {
                ctx.queue().write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: m,
                        origin: wgpu::Origin3d::ZERO,
                        aspect: wgpu::TextureAspect::All,
                    },
                    &bytes,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(s * format.bytes_per_texel()),
                        rows_per_image: Some(s),
                    },
                    wgpu::Extent3d {
                        width: s,
                        height: s,
                        depth_or_array_layers: 1,
                    },
                )
            })
            .await?;
        }
        let view = texture.create_view(&Default::default());
        let (linear, nearest, pipeline, layout, params) = ctx
            .scoped_async("plain pipeline", || {
                let d = ctx.device();
                let sampler = |f| {
                    d.create_sampler(&wgpu::SamplerDescriptor {
                        label: Some("meshcolors plain sampler"),
                        mag_filter: f,
                        min_filter: f,
                        ..Default::default()
                    })
                };
                let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("meshcolors plain"),
                    source: wgpu::ShaderSource::Wgsl(meshcolors_gpu::shaders::PLAIN.into()),
                });
                use wgpu::BufferBindingType as B;
                let c = wgpu::ShaderStages::COMPUTE;
                let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("meshcolors plain"),
                    entries: &[
                        wgpu::BindGroupLayoutEntry {
                            binding: 0,
                            visibility: c,
                            ty: wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                                view_dimension: wgpu::TextureViewDimension::D2,
                                multisampled: false,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 1,
                            visibility: c,
                            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                            count: None,
                        },
                        buffer_entry(2, c, B::Uniform),
                        buffer_entry(3, c, B::Storage { read_only: true }),
                        buffer_entry(4, c, B::Storage { read_only: false }),
                    ],
                });
                let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("meshcolors plain"),
                    bind_group_layouts: &[Some(&layout)],
                    immediate_size: 0,
                });
                let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("meshcolors plain"),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some("cs_sample_plain"),
                    compilation_options: Default::default(),
                    cache: None,
                });
                let params = d.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("meshcolors plain params"),
                    size: 16,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                (
                    sampler(wgpu::FilterMode::Linear),
                    sampler(wgpu::FilterMode::Nearest),
                    pipeline,
                    layout,
                    params,
                )
            })
            .await?;
        Ok(PlainTextureSampler {
            ctx: ctx.clone(),
            _texture: texture,
            view,
            linear,
            nearest,
            pipeline,
            layout,
            params,
            levels,
            batch: None,
        })
    }

    /// Samples `queries` into `out` (same lengths, else [`Error::OutputLength`]), blocking
    /// ([`PlainTextureSampler::sample_async`] run to completion; native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        pollster::block_on(self.sample_async(filter, queries, out))
    }

    /// [`PlainTextureSampler::sample`] awaiting each chunk's submission and readback.
    pub async fn sample_async(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        if out.len() != queries.len() {
            return Err(Error::OutputLength {
                expected: queries.len(),
                actual: out.len(),
            });
        }
        if queries.is_empty() {
            return Ok(());
        }
        let ctx = &self.ctx;
        let cap = chunk_capacity(ctx.limits(), 20);
        let need = (queries.len() as u64).min(cap);
        if self.batch.as_ref().is_none_or(|b| b.capacity < need) {
            self.batch = Some(BatchBuffers::new(ctx, need, 20).await?);
        }
        let Some(batch) = self.batch.as_ref() else {
            return Err(Error::Backend("batch buffers missing".into()));
        };
        let sampler = if filter == Filter::Nearest {
            &self.nearest
        } else {
            &self.linear
        };
        for (qs, os) in queries
            .chunks(cap as usize)
            .zip(out.chunks_mut(cap as usize))
        {
            let n = qs.len() as u32;
            let params = PlainParams {
                count: n,
                mode: filter_code(filter),
                levels: self.levels,
                pad: 0,
            };
            let enc = ctx
                .scoped_async("plain dispatch", || {
                    ctx.queue()
                        .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
                    ctx.queue()
                        .write_buffer(&batch.queries, 0, bytemuck::cast_slice(qs));
                    let d = ctx.device();
                    let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("meshcolors plain"),
                        layout: &self.layout,
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: wgpu::BindingResource::TextureView(&self.view),
                            },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: wgpu::BindingResource::Sampler(sampler),
                            },
                            bind(2, &self.params),
                            bind(3, &batch.queries),
                            bind(4, &batch.out),
                        ],
                    });
                    let mut enc = d.create_command_encoder(&Default::default());
                    {
                        let mut pass = enc.begin_compute_pass(&Default::default());
                        pass.set_pipeline(&self.pipeline);
                        pass.set_bind_group(0, &bg, &[]);
                        pass.dispatch_workgroups(n.div_ceil(64), 1, 1);
                    }
                    enc.copy_buffer_to_buffer(&batch.out, 0, &batch.readback, 0, u64::from(n) * 16);
                    enc
                })
                .await?;
            ctx.submit_and_wait_async("plain sampling", enc).await?;
            let bytes = ctx
                .read_buffer_async(&batch.readback, u64::from(n) * 16)
                .await?;
            let colors: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
            for (o, c) in os.iter_mut().zip(colors) {
                *o = Color::from_array(*c);
            }
        }
        Ok(())
    }
}
