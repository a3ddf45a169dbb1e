//! [`WgpuDevice`]: [`meshcolors_gpu::GpuDevice`] on a [`GpuContext`], the device under
//! [`crate::WgpuSampler`] (and [`crate::PlainTextureSampler`]).
//!
//! # Design
//! Each method's wgpu calls run inside the context's error scopes
//! ([`GpuContext::scoped_async`], which also checks the device's health before and after), so
//! a validation error, an allocation failure or a lost device comes back as
//! [`Error::Backend`] naming the operation. Nothing blocks: the scopes, the submission and the
//! readback are awaited (on native wgpu completes them by `Device::poll`, in a browser the
//! WebGPU promises do); [`meshcolors_gpu::BlockingDevice`] (native only) runs them with `pollster`.
//!
//! An [`BufferUse::Output`] buffer carries a second, mappable buffer the dispatch copies into:
//! WebGPU does not let a storage buffer be mapped.

use meshcolors::layout::TextureLayout;
use meshcolors::{Error, FilterPrecision, TexelFormat};
use meshcolors_gpu::device::{
    Binding, BindingKind, BufferUse, DeviceLimits, DeviceNames, Resource, SamplerFilter,
    TextureDesc,
};
use meshcolors_gpu::{GpuDevice, LevelUpload};

use crate::GpuContext;
use crate::hardware::{check_filterable, query_precision, wgpu_format};
use crate::software::buffer_entry;

/// A [`GpuContext`] as a [`GpuDevice`].
#[derive(Debug, Clone)]
pub(crate) struct WgpuDevice {
    ctx: GpuContext,
}

impl WgpuDevice {
    pub(crate) fn new(ctx: &GpuContext) -> Self {
        WgpuDevice { ctx: ctx.clone() }
    }

    /// The context it runs on.
    pub(crate) fn context(&self) -> &GpuContext {
        &self.ctx
    }
}

/// A buffer, and for [`BufferUse::Output`] the mappable buffer it is read back through.
#[derive(Debug)]
pub(crate) struct WgpuBuffer {
    buffer: wgpu::Buffer,
    readback: Option<wgpu::Buffer>,
}

/// A sampled texture and the view it is bound by.
#[derive(Debug)]
pub(crate) struct WgpuTexture {
    /// Kept alive for the view.
    pub(crate) _texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
}

/// A compute pipeline and its `@group(0)` layout.
#[derive(Debug)]
pub(crate) struct WgpuPipeline {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// The [`DeviceLimits`] of wgpu's `limits`.
pub(crate) fn device_limits(l: &wgpu::Limits) -> DeviceLimits {
    DeviceLimits {
        max_storage_binding: l.max_storage_buffer_binding_size,
        max_buffer: l.max_buffer_size,
        max_workgroups: l.max_compute_workgroups_per_dimension,
        max_texture_dimension: l.max_texture_dimension_2d,
        max_texture_layers: l.max_texture_array_layers,
    }
}

/// [`GpuDevice::texture`] on a bare device and queue (call inside an error scope): the texture
/// of `desc`, each of `uploads` written from `layout` level by level (only one level's bytes
/// are held at a time), and its view.
pub(crate) fn layout_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    desc: &TextureDesc,
    layout: &TextureLayout,
    uploads: &[LevelUpload],
) -> Result<WgpuTexture, Error> {
    let [width, height] = desc.size;
    // On GL a square array of a multiple of six layers is a cube map: one more, unused layer
    // keeps it an array.
    let cube_guess = desc.array
        && device.adapter_info().backend == wgpu::Backend::Gl
        && desc.layers.is_multiple_of(6)
        && width == height;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: desc.layers + u32::from(cube_guess),
        },
        mip_level_count: desc.mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu_format(desc.format),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for u in uploads {
        let Some(data) = layout.level_bytes(u.page, u.level)? else {
            continue;
        };
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: u.mip,
                origin: wgpu::Origin3d {
                    x: u.offset[0],
                    y: u.offset[1],
                    z: u.page,
                },
                aspect: wgpu::TextureAspect::All,
            },
            &data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(u.extent[0] * desc.format.bytes_per_texel()),
                rows_per_image: Some(u.extent[1]),
            },
            wgpu::Extent3d {
                width: u.extent[0],
                height: u.extent[1],
                depth_or_array_layers: 1,
            },
        );
    }
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(if desc.array {
            wgpu::TextureViewDimension::D2Array
        } else {
            wgpu::TextureViewDimension::D2
        }),
        array_layer_count: Some(desc.layers),
        ..Default::default()
    });
    Ok(WgpuTexture {
        _texture: texture,
        view,
    })
}

fn layout_entry(binding: u32, kind: BindingKind) -> wgpu::BindGroupLayoutEntry {
    use wgpu::BufferBindingType as B;
    let c = wgpu::ShaderStages::COMPUTE;
    let ty = match kind {
        BindingKind::Storage => return buffer_entry(binding, c, B::Storage { read_only: true }),
        BindingKind::Output => return buffer_entry(binding, c, B::Storage { read_only: false }),
        BindingKind::Uniform => return buffer_entry(binding, c, B::Uniform),
        BindingKind::Texture { array } => wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: if array {
                wgpu::TextureViewDimension::D2Array
            } else {
                wgpu::TextureViewDimension::D2
            },
            multisampled: false,
        },
        BindingKind::Sampler => wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
    };
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: c,
        ty,
        count: None,
    }
}

impl GpuDevice for WgpuDevice {
    type Buffer = WgpuBuffer;
    type Texture = WgpuTexture;
    type Sampler = wgpu::Sampler;
    type Pipeline = WgpuPipeline;

    const NAMES: DeviceNames = DeviceNames {
        backend: "wgpu",
        texture: "texture",
        layers: "texture array layers (layout pages)",
    };

    // wgpu's GL backend makes a one-layer texture a `TEXTURE_2D`, which a 2D-array view cannot
    // read; the other backends take either, so one rule serves all.
    const ONE_LAYER_AS_2D: bool = true;

    fn describe(&self) -> String {
        self.ctx.describe()
    }

    fn limits(&self) -> DeviceLimits {
        device_limits(self.ctx.limits())
    }

    fn filter_precision(&self) -> Option<FilterPrecision> {
        query_precision(&self.ctx)
    }

    fn check_filterable(&self, format: TexelFormat) -> Result<(), Error> {
        check_filterable(&self.ctx, format)
    }

    async fn buffer_with_data(
        &self,
        label: &str,
        usage: BufferUse,
        data: &[u8],
    ) -> Result<WgpuBuffer, Error> {
        let usage = match usage {
            BufferUse::Uniform => wgpu::BufferUsages::UNIFORM,
            _ => wgpu::BufferUsages::STORAGE,
        };
        let buffer = self
            .ctx
            .scoped_async(label, || self.ctx.buffer_with_data(label, data, usage))
            .await?;
        Ok(WgpuBuffer {
            buffer,
            readback: None,
        })
    }

    async fn buffer(&self, label: &str, usage: BufferUse, size: u64) -> Result<WgpuBuffer, Error> {
        use wgpu::BufferUsages as U;
        let d = self.ctx.device();
        let mk = |label: &str, size, usage| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        // Queue writes and copies need sizes that are multiples of 4.
        let size = size.next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        self.ctx
            .scoped_async(label, || match usage {
                BufferUse::Storage => WgpuBuffer {
                    buffer: mk(label, size, U::STORAGE | U::COPY_DST),
                    readback: None,
                },
                BufferUse::Uniform => WgpuBuffer {
                    buffer: mk(label, size, U::UNIFORM | U::COPY_DST),
                    readback: None,
                },
                BufferUse::Output => WgpuBuffer {
                    buffer: mk(label, size, U::STORAGE | U::COPY_SRC),
                    readback: Some(mk("meshcolors readback", size, U::MAP_READ | U::COPY_DST)),
                },
            })
            .await
    }

    async fn write_buffer(&self, buffer: &WgpuBuffer, data: &[u8]) -> Result<(), Error> {
        let align = wgpu::COPY_BUFFER_ALIGNMENT as usize;
        let padded;
        let data = if data.len().is_multiple_of(align) {
            data
        } else {
            let mut v = data.to_vec();
            v.resize(data.len().next_multiple_of(align), 0);
            padded = v;
            &padded
        };
        self.ctx
            .scoped_async("buffer write", || {
                self.ctx.queue().write_buffer(&buffer.buffer, 0, data)
            })
            .await
    }

    async fn texture(
        &self,
        label: &str,
        desc: &TextureDesc,
        layout: &TextureLayout,
        uploads: &[LevelUpload],
    ) -> Result<WgpuTexture, Error> {
        let ctx = &self.ctx;
        ctx.scoped_async(label, || {
            layout_texture(ctx.device(), ctx.queue(), label, desc, layout, uploads)
        })
        .await?
    }

    async fn sampler(&self, filter: SamplerFilter) -> Result<wgpu::Sampler, Error> {
        let (label, mode) = match filter {
            SamplerFilter::Nearest => ("meshcolors sampler (nearest)", wgpu::FilterMode::Nearest),
            SamplerFilter::Linear => ("meshcolors sampler (linear)", wgpu::FilterMode::Linear),
        };
        self.ctx
            .scoped_async(label, || {
                self.ctx.device().create_sampler(&wgpu::SamplerDescriptor {
                    label: Some(label),
                    address_mode_u: wgpu::AddressMode::ClampToEdge,
                    address_mode_v: wgpu::AddressMode::ClampToEdge,
                    address_mode_w: wgpu::AddressMode::ClampToEdge,
                    mag_filter: mode,
                    min_filter: mode,
                    mipmap_filter: wgpu::MipmapFilterMode::Nearest,
                    ..Default::default()
                })
            })
            .await
    }

    async fn compute_pipeline(
        &self,
        label: &str,
        wgsl: &str,
        entry: &str,
        bindings: &[(u32, BindingKind)],
    ) -> Result<WgpuPipeline, Error> {
        self.ctx
            .scoped_async(label, || {
                let d = self.ctx.device();
                let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Wgsl(wgsl.into()),
                });
                let entries: Vec<_> = bindings
                    .iter()
                    .map(|&(b, kind)| layout_entry(b, kind))
                    .collect();
                let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some(label),
                    entries: &entries,
                });
                let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(label),
                    bind_group_layouts: &[Some(&layout)],
                    immediate_size: 0,
                });
                let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(label),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                });
                WgpuPipeline { pipeline, layout }
            })
            .await
    }

    async fn dispatch(
        &self,
        pipeline: &WgpuPipeline,
        bindings: &[Binding<'_, Self>],
        workgroups: u32,
        output: &WgpuBuffer,
        bytes: u64,
    ) -> Result<Vec<u8>, Error> {
        let Some(readback) = &output.readback else {
            return Err(Error::Backend(
                "dispatch: the output is not an Output buffer".into(),
            ));
        };
        let ctx = &self.ctx;
        let encoder = ctx
            .scoped_async("compute dispatch", || {
                let d = ctx.device();
                let entries: Vec<_> = bindings
                    .iter()
                    .map(|b| wgpu::BindGroupEntry {
                        binding: b.binding,
                        resource: match b.resource {
                            Resource::Buffer(x) => x.buffer.as_entire_binding(),
                            Resource::Texture(t) => wgpu::BindingResource::TextureView(&t.view),
                            Resource::Sampler(s) => wgpu::BindingResource::Sampler(s),
                        },
                    })
                    .collect();
                let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("meshcolors compute"),
                    layout: &pipeline.layout,
                    entries: &entries,
                });
                let mut enc = d.create_command_encoder(&Default::default());
                {
                    let mut pass = enc.begin_compute_pass(&Default::default());
                    pass.set_pipeline(&pipeline.pipeline);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.dispatch_workgroups(workgroups, 1, 1);
                }
                enc.copy_buffer_to_buffer(&output.buffer, 0, readback, 0, bytes);
                enc
            })
            .await?;
        ctx.submit_and_wait_async("compute dispatch", encoder)
            .await?;
        ctx.read_buffer_async(readback, bytes).await
    }
}

#[cfg(not(target_arch = "wasm32"))]
impl meshcolors_gpu::BlockingDevice for WgpuDevice {
    fn block_on<F: std::future::Future>(future: F) -> F::Output {
        pollster::block_on(future)
    }
}
