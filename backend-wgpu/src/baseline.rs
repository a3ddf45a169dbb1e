//! [`PlainTextureSampler`]: an ordinary mipmapped 2D texture sampled by the same kind of
//! compute kernel as the mesh-color paths ([`meshcolors_gpu::shaders::PLAIN`]), so that benchmarks
//! can report mesh-color throughput as a ratio to plain texturing on the same device. Its
//! buffers, samplers, pipeline and dispatch go through the same [`GpuDevice`] as the sampler's;
//! only the procedural texture is made here.

use meshcolors::{Color, Error, Filter, Query, TexelFormat};
use meshcolors_gpu::device::{Binding, BindingKind, BufferUse, SamplerFilter};
use meshcolors_gpu::{COLOR_BYTES, GpuDevice, QUERY_BYTES, WORKGROUP, filter_code};

use crate::GpuContext;
use crate::device::{WgpuBuffer, WgpuDevice, WgpuPipeline, WgpuTexture};
use crate::hardware::{check_filterable, wgpu_format};

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PlainParams {
    count: u32,
    mode: u32,
    levels: u32,
    pad: u32,
}

/// Per-batch buffers, sized for one chunk.
#[derive(Debug)]
struct Batch {
    queries: WgpuBuffer,
    out: WgpuBuffer,
    capacity: u64,
}

/// A `size x size` texture of `format` with a full mip chain and a smooth procedural
/// pattern, sampled at `uv = (b1, b2)` of each [`Query`] (the face is ignored).
#[derive(Debug)]
pub struct PlainTextureSampler {
    device: WgpuDevice,
    texture: WgpuTexture,
    linear: wgpu::Sampler,
    nearest: wgpu::Sampler,
    pipeline: WgpuPipeline,
    params: WgpuBuffer,
    levels: u32,
    batch: Option<Batch>,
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
        let device = WgpuDevice::new(ctx);
        use BindingKind as K;
        let pipeline = device
            .compute_pipeline(
                "meshcolors plain",
                meshcolors_gpu::shaders::PLAIN,
                "cs_sample_plain",
                &[
                    (0, K::Texture { array: false }),
                    (1, K::Sampler),
                    (2, K::Uniform),
                    (3, K::Storage),
                    (4, K::Output),
                ],
            )
            .await?;
        let params = device
            .buffer("meshcolors plain params", BufferUse::Uniform, 16)
            .await?;
        Ok(PlainTextureSampler {
            linear: device.sampler(SamplerFilter::Linear).await?,
            nearest: device.sampler(SamplerFilter::Nearest).await?,
            device,
            texture: WgpuTexture {
                _texture: texture,
                view,
            },
            pipeline,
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
        let d = &self.device;
        let limits = d.limits();
        let cap = limits.chunk_capacity(QUERY_BYTES);
        let need = (queries.len() as u64).min(cap);
        if self.batch.as_ref().is_none_or(|b| b.capacity < need) {
            self.batch = None;
            self.batch = Some(Batch {
                queries: d
                    .buffer("meshcolors queries", BufferUse::Storage, need * QUERY_BYTES)
                    .await?,
                out: d
                    .buffer("meshcolors results", BufferUse::Output, need * COLOR_BYTES)
                    .await?,
                capacity: need,
            });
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
            d.write_buffer(&self.params, bytemuck::bytes_of(&params))
                .await?;
            d.write_buffer(&batch.queries, bytemuck::cast_slice(qs))
                .await?;
            let binds = [
                Binding::texture(0, &self.texture),
                Binding::sampler(1, sampler),
                Binding::buffer(2, &self.params),
                Binding::buffer(3, &batch.queries),
                Binding::buffer(4, &batch.out),
            ];
            let bytes = d
                .dispatch(
                    &self.pipeline,
                    &binds,
                    n.div_ceil(WORKGROUP),
                    &batch.out,
                    u64::from(n) * COLOR_BYTES,
                )
                .await?;
            for (o, c) in os.iter_mut().zip(bytes.chunks_exact(COLOR_BYTES as usize)) {
                *o = Color::from_array(bytemuck::pod_read_unaligned(c));
            }
        }
        Ok(())
    }
}
