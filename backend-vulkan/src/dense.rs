//! The exact path's data: the dense per-face, per-level lattice that
//! [`meshcolors::shaders::EXACT`] documents in its header, and its buffers.
//!
//! The layout is the shader's contract, written once in the WGSL file: every face's whole
//! lattice for each stored level, row by row in `j`, vertex and edge samples duplicated and
//! edge-rule points precomputed by [`MipChain::point`], plus a 16-byte `FaceEntry` per face.

use ash::vk;
use bytemuck::{Pod, Zeroable};
use meshcolors::{Error, MipChain};

use crate::{Buffer, Context, Location};

/// `FaceEntry` of the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct FaceEntry {
    pub(crate) base: u32,
    pub(crate) level: u32,
    pub(crate) first: u32,
    pub(crate) pad: u32,
}

/// `Params` of the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct Params {
    pub(crate) count: u32,
    pub(crate) filter: u32,
    pub(crate) face_count: u32,
    pub(crate) mips: u32,
}

fn level_size(k: u8) -> u64 {
    let r = 1u64 << k;
    (r + 1) * (r + 2) / 2
}

/// Colors of the dense layout, counted without building it (for the size checks).
pub(crate) fn dense_len(chain: &MipChain, mips: bool) -> u64 {
    (0..chain.topology().face_count())
        .map(|f| {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            (first..=kf).map(level_size).sum::<u64>()
        })
        .sum()
}

/// The shader's filter code.
pub(crate) fn filter_code(f: meshcolors::Filter) -> u32 {
    match f {
        meshcolors::Filter::Nearest => 0,
        meshcolors::Filter::Linear => 1,
        meshcolors::Filter::Trilinear => 2,
    }
}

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
    pub(crate) fn upload(ctx: &Context, chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let n = dense_len(chain, mips);
        let limit = u64::from(ctx.limits().max_storage_buffer_range);
        let color_bytes = n.saturating_mul(16);
        if color_bytes > limit {
            return Err(Error::TooLarge {
                what: "dense mesh-color buffer (bytes)",
                size: color_bytes,
                limit,
            });
        }
        let faces = chain.topology().face_count();
        let face_bytes = u64::from(faces) * 16;
        if face_bytes > limit {
            return Err(Error::TooLarge {
                what: "face table (bytes)",
                size: face_bytes,
                limit,
            });
        }
        let mut colors: Vec<[f32; 4]> = Vec::with_capacity(n as usize);
        let mut table = Vec::with_capacity(faces as usize);
        for f in 0..faces {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            // `n * 16 <= maxStorageBufferRange < 2^32`, so indices fit in u32.
            table.push(FaceEntry {
                base: colors.len() as u32,
                level: u32::from(kf),
                first: u32::from(first),
                pad: 0,
            });
            for k in first..=kf {
                let r = 1u32 << k;
                for j in 0..=r {
                    for i in 0..=r - j {
                        colors.push(chain.point(f, k, i, j).to_array());
                    }
                }
            }
        }
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let colors =
            Buffer::with_data(ctx, bytemuck::cast_slice(&colors), usage, Location::Device)?;
        let faces = Buffer::with_data(ctx, bytemuck::cast_slice(&table), usage, Location::Device)?;
        Ok(DenseBuffers {
            colors,
            faces,
            bytes: color_bytes + face_bytes,
        })
    }
}
