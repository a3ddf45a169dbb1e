//! The exact path's data on the device for the renderer and shading: the dense per-face,
//! per-level lattice that [`meshcolors_gpu::shaders::EXACT`] documents in its header, uploaded
//! by the shared [`meshcolors_gpu::ExactData::upload`] (the sampler's, and the wgpu backend's:
//! the same bytes).

use meshcolors::{Error, MipChain};
use meshcolors_gpu::{BlockingDevice, ExactData};

use crate::device::VulkanDevice;
use crate::{Buffer, GpuContext};

/// The dense lattice on the device.
#[derive(Debug)]
pub(crate) struct DenseBuffers {
    pub(crate) colors: Buffer,
    pub(crate) faces: Buffer,
    /// Bytes uploaded.
    pub(crate) bytes: u64,
}

impl DenseBuffers {
    /// Builds and uploads the dense layout of `chain` (all levels when `mips`, else each
    /// face's finest), after checking the sizes against the device's limits.
    pub(crate) fn upload(ctx: &GpuContext, chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let d = VulkanDevice::block_on(ExactData::upload(&VulkanDevice::new(ctx), chain, mips))?;
        Ok(DenseBuffers {
            colors: d.colors,
            faces: d.faces,
            bytes: d.bytes,
        })
    }
}
