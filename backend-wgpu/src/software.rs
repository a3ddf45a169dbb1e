//! The software (exact) path's data on the GPU: the dense per-face, per-level lattice of
//! [`meshcolors_gpu::shaders::EXACT`], built by [`meshcolors_gpu::DenseLattice`] (the same bytes
//! as the Vulkan backend; its docs say why dense per face), and its GPU buffers.

use meshcolors::{Error, MipChain};
use meshcolors_gpu::{COLOR_BYTES, DenseLattice, dense_len};

pub(crate) use meshcolors_gpu::{ExactParams as Params, filter_code};

use crate::GpuContext;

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
        let n = dense_len(chain, mips);
        let color_bytes = n * COLOR_BYTES;
        ctx.check_buffer("dense mesh-color buffer (bytes)", color_bytes, true)?;
        let face_bytes = u64::from(chain.topology().face_count()) * COLOR_BYTES;
        ctx.check_buffer("face table (bytes)", face_bytes, true)?;
        // Indices are u32 in the shader; the binding limit (at most 4 GiB) keeps n * 16 in
        // range, but a device could report a larger one: `build` refuses more than u32::MAX.
        let lattice = DenseLattice::build(chain, mips)?;
        let (colors, faces) = ctx
            .scoped_async("upload dense mesh colors", || {
                (
                    ctx.buffer_with_data(
                        "meshcolors dense colors",
                        bytemuck::cast_slice(&lattice.colors),
                        wgpu::BufferUsages::STORAGE,
                    ),
                    ctx.buffer_with_data(
                        "meshcolors face table",
                        bytemuck::cast_slice(&lattice.faces),
                        wgpu::BufferUsages::STORAGE,
                    ),
                )
            })
            .await?;
        Ok(DenseBuffers {
            colors,
            faces,
            bytes: lattice.bytes(),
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
