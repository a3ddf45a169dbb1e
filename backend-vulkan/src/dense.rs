//! The exact path's data on the device: the dense per-face, per-level lattice that
//! [`meshcolors_gpu::shaders::EXACT`] documents in its header, built by
//! [`meshcolors_gpu::DenseLattice`] (the same bytes as the wgpu backend), and its buffers.

use ash::vk;
use meshcolors::{Error, MipChain};
use meshcolors_gpu::{COLOR_BYTES, DenseLattice, dense_len};

pub(crate) use meshcolors_gpu::{ExactParams as Params, filter_code};

use crate::{Buffer, GpuContext, Location};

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
        let n = dense_len(chain, mips);
        let limit = u64::from(ctx.limits().max_storage_buffer_range);
        let color_bytes = n.saturating_mul(COLOR_BYTES);
        if color_bytes > limit {
            return Err(Error::TooLarge {
                what: "dense mesh-color buffer (bytes)",
                size: color_bytes,
                limit,
            });
        }
        let face_bytes = u64::from(chain.topology().face_count()) * COLOR_BYTES;
        if face_bytes > limit {
            return Err(Error::TooLarge {
                what: "face table (bytes)",
                size: face_bytes,
                limit,
            });
        }
        let lattice = DenseLattice::build(chain, mips)?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let colors = Buffer::with_data(
            ctx,
            bytemuck::cast_slice(&lattice.colors),
            usage,
            Location::Device,
        )?;
        let faces = Buffer::with_data(
            ctx,
            bytemuck::cast_slice(&lattice.faces),
            usage,
            Location::Device,
        )?;
        Ok(DenseBuffers {
            colors,
            faces,
            bytes: lattice.bytes(),
        })
    }
}
