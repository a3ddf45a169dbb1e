//! [`VulkanSampler`]: [`meshcolors::Sampler`] as a compute dispatch over a batch of queries,
//! the shared [`meshcolors_gpu::GpuSampler`] on this crate's
//! [`GpuDevice`](meshcolors_gpu::GpuDevice) (`device.rs`). Validation, chunking
//! (`maxComputeWorkGroupCount[0]` workgroups of 64, `maxStorageBufferRange`), upload, dispatch
//! and decoding are written there once for both GPU backends; this file keeps the public names.

use meshcolors::layout::TextureLayout;
use meshcolors::{Capabilities, Color, Error, Filter, MipChain, Query, Sampler, SamplerInfo};
use meshcolors_gpu::{BlockingDevice, GpuSampler};

use crate::GpuContext;
use crate::device::VulkanDevice;

/// Which path a sampler or renderer takes, and how to build a [`VulkanSampler`]: shared
/// with the wgpu backend.
pub use meshcolors_gpu::{GpuPath, SamplerOptions};

/// [`meshcolors::Sampler`] on a Vulkan device.
#[derive(Debug)]
pub struct VulkanSampler(GpuSampler<VulkanDevice>);

impl VulkanSampler {
    /// What a sampler built with `options` would report, without building one: for a
    /// registry that lists configurations before it has a mesh. Errors:
    /// [`Error::Unsupported`] for a hardware format the device cannot filter.
    pub fn capabilities_for(
        ctx: &GpuContext,
        options: SamplerOptions,
    ) -> Result<Capabilities, Error> {
        meshcolors_gpu::capabilities_for(&VulkanDevice::new(ctx), options)
    }

    /// Uploads `chain` for `options.path` and builds only that path's pipeline.
    ///
    /// Errors: [`Error::TooLarge`] when the data exceeds the device's limits,
    /// [`Error::Unsupported`] for the hardware path (see the crate docs), [`Error::Backend`]
    /// for device failures.
    pub fn new(ctx: &GpuContext, chain: &MipChain, options: SamplerOptions) -> Result<Self, Error> {
        VulkanDevice::block_on(GpuSampler::new(VulkanDevice::new(ctx), chain, options))
            .map(VulkanSampler)
    }

    /// The options it was built with.
    pub fn options(&self) -> SamplerOptions {
        self.0.options()
    }

    /// Bytes uploaded for the mesh (colors and face table, or texels and frames).
    pub fn uploaded_bytes(&self) -> u64 {
        self.0.uploaded_bytes()
    }

    /// Bytes the device allocates for the mesh: for the hardware path the whole image (every
    /// layer and mip, power-of-two padding included), which is more than the texels written.
    pub fn allocated_bytes(&self) -> u64 {
        self.0.allocated_bytes()
    }

    /// Width and height of the hardware path's image; `None` for the exact path.
    pub fn texture_size(&self) -> Option<[u32; 2]> {
        self.0.texture_size()
    }

    /// The texture layout of the hardware path.
    pub fn layout(&self) -> Option<&TextureLayout> {
        self.0.layout()
    }

    /// The device it runs on.
    pub fn context(&self) -> &GpuContext {
        self.0.device().context()
    }
}

impl Sampler for VulkanSampler {
    fn info(&self) -> SamplerInfo {
        self.0.info()
    }

    fn capabilities(&self) -> &Capabilities {
        self.0.capabilities()
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        Sampler::sample(&mut self.0, filter, queries, out)
    }
}
