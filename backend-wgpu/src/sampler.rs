//! [`WgpuSampler`]: [`meshcolors::Sampler`] as a compute pass over a batch of queries, the
//! shared [`meshcolors_gpu::GpuSampler`] on this crate's
//! [`GpuDevice`](meshcolors_gpu::GpuDevice) (`device.rs`), declared by
//! [`meshcolors_gpu::backend_sampler`]. Validation, chunking (65 535 workgroups of 64 queries,
//! the storage-binding and buffer size limits), upload, dispatch and decoding are written there
//! once for both GPU backends.

use crate::GpuContext;
use crate::device::WgpuDevice;

/// Which path a sampler or renderer takes, and how to build a [`WgpuSampler`]: shared with
/// the Vulkan backend.
pub use meshcolors_gpu::{GpuPath, SamplerOptions};

meshcolors_gpu::backend_sampler!(
    /// [`meshcolors::Sampler`] on a wgpu device.
    WgpuSampler,
    WgpuDevice,
    GpuContext
);
