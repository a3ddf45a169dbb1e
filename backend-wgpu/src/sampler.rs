//! [`WgpuSampler`]: [`meshcolors::Sampler`] as a compute pass over a batch of queries, the
//! shared [`meshcolors_gpu::GpuSampler`] on this crate's [`GpuDevice`](meshcolors_gpu::GpuDevice)
//! (`device.rs`). Validation, chunking (65 535 workgroups of 64 queries, the storage-binding
//! and buffer size limits), upload, dispatch and decoding are written there once for both GPU
//! backends; this file keeps the public names and the blocking entry points.

use meshcolors::layout::TextureLayout;
use meshcolors::{Capabilities, Color, Error, Filter, MipChain, Query, SamplerInfo};
use meshcolors_gpu::GpuSampler;

#[cfg(not(target_arch = "wasm32"))]
use meshcolors::Sampler;

use crate::GpuContext;
use crate::device::WgpuDevice;

/// Which path a sampler or renderer takes, and how to build a [`WgpuSampler`]: shared with
/// the Vulkan backend.
pub use meshcolors_gpu::{GpuPath, SamplerOptions};

/// [`meshcolors::Sampler`] on a wgpu device.
#[derive(Debug)]
pub struct WgpuSampler(GpuSampler<WgpuDevice>);

impl WgpuSampler {
    /// The capabilities a sampler built with `options` on `ctx` will report, without building
    /// it. [`Error::Unsupported`] when the device cannot filter the hardware path's format.
    pub fn capabilities_for(
        ctx: &GpuContext,
        options: SamplerOptions,
    ) -> Result<Capabilities, Error> {
        meshcolors_gpu::capabilities_for(&WgpuDevice::new(ctx), options)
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
        GpuSampler::new(WgpuDevice::new(ctx), chain, options)
            .await
            .map(WgpuSampler)
    }

    /// Who this sampler is ([`meshcolors::Sampler::info`], which on native returns the same;
    /// available on every target).
    pub fn info(&self) -> SamplerInfo {
        self.0.info()
    }

    /// What it can do ([`meshcolors::Sampler::capabilities`], on every target).
    pub fn capabilities(&self) -> &Capabilities {
        self.0.capabilities()
    }

    /// Filters `queries` into `out` ([`meshcolors::Sampler::sample`] without blocking: each
    /// chunk's submission and readback are awaited). The way to sample in a browser; same
    /// checks and errors, same results.
    pub async fn sample_async(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        self.0.sample(filter, queries, out).await
    }

    /// The options it was built with.
    pub fn options(&self) -> SamplerOptions {
        self.0.options()
    }

    /// Bytes of mesh-color data uploaded (buffers or textures, with the face tables).
    pub fn uploaded_bytes(&self) -> u64 {
        self.0.uploaded_bytes()
    }

    /// Bytes the GPU allocates for the mesh-color data (a texture's padding and unwritten
    /// mips included); equal to [`WgpuSampler::uploaded_bytes`] for the exact path.
    pub fn allocated_bytes(&self) -> u64 {
        self.0.allocated_bytes()
    }

    /// Width and height of a hardware sampler's texture (the layout's page, or for tight
    /// levels without mips the rectangle needed, rounded up to powers of two when
    /// [`crate::HardwareOptions::pow2_extent`]); `None` for the exact path.
    pub fn texture_size(&self) -> Option<[u32; 2]> {
        self.0.texture_size()
    }

    /// The texture layout of a hardware sampler, `None` for the exact path.
    pub fn layout(&self) -> Option<&TextureLayout> {
        self.0.layout()
    }

    /// The device it runs on.
    pub fn context(&self) -> &GpuContext {
        self.0.device().context()
    }
}

/// Blocking: [`WgpuSampler::sample_async`] run to completion. Native only: a browser cannot
/// block, and there the inherent `info`, `capabilities` and `sample_async` stand in.
#[cfg(not(target_arch = "wasm32"))]
impl Sampler for WgpuSampler {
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

