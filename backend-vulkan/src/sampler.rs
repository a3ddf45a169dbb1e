//! [`VulkanSampler`]: [`meshcolors::Sampler`] as a compute dispatch over a batch of queries,
//! the shared [`meshcolors_gpu::GpuSampler`] on this crate's
//! [`GpuDevice`](meshcolors_gpu::GpuDevice) (`device.rs`), declared by
//! [`meshcolors_gpu::backend_sampler`]. Validation, chunking (`maxComputeWorkGroupCount[0]`
//! workgroups of 64, `maxStorageBufferRange`), upload, dispatch and decoding are written there
//! once for both GPU backends.

use crate::GpuContext;
use crate::device::VulkanDevice;

/// Which path a sampler or renderer takes, and how to build a [`VulkanSampler`]: shared
/// with the wgpu backend.
pub use meshcolors_gpu::{GpuPath, SamplerOptions};

meshcolors_gpu::backend_sampler!(
    /// [`meshcolors::Sampler`] on a Vulkan device.
    VulkanSampler,
    VulkanDevice,
    GpuContext
);
