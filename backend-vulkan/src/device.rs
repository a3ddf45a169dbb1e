//! [`VulkanDevice`]: [`meshcolors_gpu::GpuDevice`] on a [`GpuContext`], the device under
//! [`crate::VulkanSampler`] and the renderer's uploads ([`crate::hardware`], `dense.rs`).
//!
//! # Design
//! Every call completes before it returns (each submission waits for the queue), so the
//! futures are ready on their first poll and [`BlockingDevice::block_on`] polls without an
//! executor. Buffers the host writes live in host-visible memory, the ones made with their
//! data in device memory (through a staging copy where needed); a compute pipeline's layout is
//! reflected from its SPIR-V (naga's translation of the WGSL), so the binding kinds the caller
//! declares are checked there, at dispatch, against the resources bound.

use std::future::Future;
use std::pin::pin;
use std::task::{Context as TaskContext, Poll, Waker};

use ash::vk;
use meshcolors::layout::TextureLayout;
use meshcolors::{Error, FilterPrecision, TexelFormat};
use meshcolors_gpu::device::{
    Binding, BindingKind, BufferUse, DeviceLimits, DeviceNames, Resource, SamplerFilter,
    TextureDesc,
};
use meshcolors_gpu::{BlockingDevice, GpuDevice, LevelUpload};

use crate::hardware::{check_filterable, texel_format};
use crate::shader::{Stage, compile};
use crate::{Bind, Buffer, ComputePipeline, GpuContext, Image, ImageDesc, Location, Region};
use crate::{TextureSampler, pipeline};

/// A [`GpuContext`] as a [`GpuDevice`].
#[derive(Debug, Clone)]
pub(crate) struct VulkanDevice {
    ctx: GpuContext,
}

impl VulkanDevice {
    pub(crate) fn new(ctx: &GpuContext) -> Self {
        VulkanDevice { ctx: ctx.clone() }
    }

    /// The context it runs on.
    pub(crate) fn context(&self) -> &GpuContext {
        &self.ctx
    }
}

fn buffer_usage(usage: BufferUse) -> vk::BufferUsageFlags {
    match usage {
        BufferUse::Uniform => vk::BufferUsageFlags::UNIFORM_BUFFER,
        BufferUse::Storage | BufferUse::Output => vk::BufferUsageFlags::STORAGE_BUFFER,
    }
}

impl GpuDevice for VulkanDevice {
    type Buffer = Buffer;
    type Texture = Image;
    type Sampler = TextureSampler;
    type Pipeline = ComputePipeline;

    const NAMES: DeviceNames = DeviceNames {
        backend: "vulkan",
        texture: "image",
        layers: "image array layers (layout pages)",
    };

    // A one-layer 2D-array view reads like any other.
    const ONE_LAYER_AS_2D: bool = false;

    fn describe(&self) -> String {
        let i = self.ctx.info();
        format!("{} (Vulkan {}, {})", i.name, i.api_version, i.device_type)
    }

    fn limits(&self) -> DeviceLimits {
        let l = self.ctx.limits();
        DeviceLimits {
            max_storage_binding: u64::from(l.max_storage_buffer_range),
            // No buffer limit beyond the binding's: `Buffer::new` checks the memory heaps.
            max_buffer: u64::MAX,
            max_workgroups: l.max_compute_work_group_count[0],
            max_texture_dimension: l.max_image_dimension2_d,
            max_texture_layers: l.max_image_array_layers,
        }
    }

    fn filter_precision(&self) -> Option<FilterPrecision> {
        Some(self.ctx.precision())
    }

    fn check_filterable(&self, format: TexelFormat) -> Result<(), Error> {
        check_filterable(&self.ctx, format)
    }

    async fn buffer_with_data(
        &self,
        _label: &str,
        usage: BufferUse,
        data: &[u8],
    ) -> Result<Buffer, Error> {
        Buffer::with_data(&self.ctx, data, buffer_usage(usage), Location::Device)
    }

    async fn buffer(&self, _label: &str, usage: BufferUse, size: u64) -> Result<Buffer, Error> {
        Buffer::new(&self.ctx, size, buffer_usage(usage), Location::Host)
    }

    async fn write_buffer(&self, buffer: &Buffer, data: &[u8]) -> Result<(), Error> {
        buffer.write(&self.ctx, 0, data)
    }

    async fn texture(
        &self,
        _label: &str,
        desc: &TextureDesc,
        layout: &TextureLayout,
        uploads: &[LevelUpload],
    ) -> Result<Image, Error> {
        let image = Image::with_desc(
            &self.ctx,
            &ImageDesc {
                width: desc.size[0],
                height: desc.size[1],
                layers: desc.layers,
                mips: desc.mips,
                format: texel_format(desc.format),
                usage: vk::ImageUsageFlags::SAMPLED,
                array_view: desc.array,
            },
        )?;
        // One staging upload for every region (one submission), so all their bytes are held
        // at once.
        let mut blobs = Vec::new();
        for u in uploads {
            if let Some(data) = layout.level_bytes(u.page, u.level)? {
                blobs.push((u, data));
            }
        }
        let regions: Vec<Region<'_>> = blobs
            .iter()
            .map(|(u, data)| Region {
                mip: u.mip,
                layer: u.page,
                offset: u.offset,
                extent: u.extent,
                data,
            })
            .collect();
        image.upload_regions(
            &self.ctx,
            &regions,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        )?;
        Ok(image)
    }

    async fn sampler(&self, filter: SamplerFilter) -> Result<TextureSampler, Error> {
        let f = match filter {
            SamplerFilter::Nearest => vk::Filter::NEAREST,
            SamplerFilter::Linear => vk::Filter::LINEAR,
        };
        TextureSampler::new(&self.ctx, f)
    }

    async fn compute_pipeline(
        &self,
        _label: &str,
        wgsl: &str,
        entry: &str,
        _bindings: &[(u32, BindingKind)],
    ) -> Result<ComputePipeline, Error> {
        // The layout is the shader's own (reflected), so `_bindings` needs no translation.
        let spirv = compile(wgsl, entry, Stage::Compute)?;
        ComputePipeline::new(&self.ctx, &spirv)
    }

    async fn dispatch(
        &self,
        pipeline: &ComputePipeline,
        bindings: &[Binding<'_, Self>],
        workgroups: u32,
        output: &Buffer,
        bytes: u64,
    ) -> Result<Vec<u8>, Error> {
        let binds: Vec<Bind<'_>> = bindings
            .iter()
            .map(|b| {
                let r = match b.resource {
                    Resource::Buffer(x) => pipeline::Resource::Buffer(x),
                    Resource::Texture(t) => pipeline::Resource::Image(t),
                    Resource::Sampler(s) => pipeline::Resource::Sampler(s),
                };
                Bind::new(0, b.binding, r)
            })
            .collect();
        pipeline.dispatch(&self.ctx, &binds, [workgroups, 1, 1])?;
        let len = usize::try_from(bytes)
            .map_err(|_| Error::Backend(format!("readback of {bytes} bytes")))?;
        let mut out = vec![0u8; len];
        output.read(&self.ctx, 0, &mut out)?;
        Ok(out)
    }
}

impl BlockingDevice for VulkanDevice {
    fn block_on<F: Future>(future: F) -> F::Output {
        // Every future of this device is ready on its first poll (nothing here waits on a
        // waker); the loop only keeps this correct should one ever yield.
        let mut future = pin!(future);
        let mut cx = TaskContext::from_waker(Waker::noop());
        loop {
            if let Poll::Ready(v) = future.as_mut().poll(&mut cx) {
                return v;
            }
            std::thread::yield_now();
        }
    }
}
