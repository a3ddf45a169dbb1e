//! The exact path's data on the GPU for the renderer: the dense per-face, per-level lattice
//! of [`meshcolors_gpu::shaders::EXACT`], uploaded by the shared
//! [`meshcolors_gpu::ExactData::upload`] (the sampler's, and the Vulkan backend's; the
//! [`meshcolors_gpu::DenseLattice`] docs say why dense per face).

use meshcolors::{Error, MipChain};
use meshcolors_gpu::ExactData;

pub(crate) use meshcolors_gpu::{ExactParams as Params, filter_code};

use crate::GpuContext;
use crate::device::WgpuDevice;

/// The dense lattice on the GPU.
#[derive(Debug)]
pub(crate) struct DenseBuffers {
    pub(crate) colors: wgpu::Buffer,
    pub(crate) faces: wgpu::Buffer,
    /// Bytes uploaded (colors + face table).
    pub(crate) bytes: u64,
}

impl DenseBuffers {
    /// Builds and uploads the dense layout of `chain`, all levels when `mips`, else only each
    /// face's finest. Sizes are checked against the device limits first.
    pub(crate) async fn upload(
        ctx: &GpuContext,
        chain: &MipChain,
        mips: bool,
    ) -> Result<Self, Error> {
        let d = ExactData::upload(&WgpuDevice::new(ctx), chain, mips).await?;
        Ok(DenseBuffers {
            colors: d.colors.into_inner(),
            faces: d.faces.into_inner(),
            bytes: d.bytes,
        })
    }
}

/// A bind group layout entry for a buffer.
pub(crate) fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
