//! The software (exact) path's data: the dense per-face, per-level lattice of
//! [`meshcolors::shaders::EXACT`], and its GPU buffers.
//!
//! # Why dense per face
//! The shared storage of [`meshcolors::MeshColors`] needs topology lookups and the edge rule's
//! interpolation on every fetch. Flattening every face's lattice (vertex and edge samples
//! duplicated, edge-rule points precomputed by [`MipChain::point`]) makes a fetch one index
//! computation, at `(r+1)(r+2)/2` colors per face per level instead of about `r^2/2` shared:
//! under 2x for `r >= 8`, a third more for the mips.

use bytemuck::{Pod, Zeroable};
use meshcolors::{Error, MipChain};

use crate::GpuContext;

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

/// Colors of the dense layout, without building it: for the size check.
pub(crate) fn dense_len(chain: &MipChain, mips: bool) -> u64 {
    (0..chain.topology().face_count())
        .map(|f| {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            (first..=kf).map(level_size).sum::<u64>()
        })
        .sum()
}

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
    pub(crate) fn upload(ctx: &GpuContext, chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let n = dense_len(chain, mips);
        let color_bytes = n * 16;
        ctx.check_buffer("dense mesh-color buffer (bytes)", color_bytes, true)?;
        let faces = chain.topology().face_count();
        let face_bytes = u64::from(faces) * 16;
        ctx.check_buffer("face table (bytes)", face_bytes, true)?;
        // Indices are u32 in the shader; the binding limit (at most 4 GiB) keeps n * 16 in
        // range, but a device could report a larger one.
        if n > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "dense mesh-color count",
                size: n,
                limit: u64::from(u32::MAX),
            });
        }
        let mut colors: Vec<[f32; 4]> = Vec::with_capacity(n as usize);
        let mut table = Vec::with_capacity(faces as usize);
        for f in 0..faces {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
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
        let (colors, faces) = ctx.scoped("upload dense mesh colors", || {
            (
                ctx.buffer_with_data(
                    "meshcolors dense colors",
                    bytemuck::cast_slice(&colors),
                    wgpu::BufferUsages::STORAGE,
                ),
                ctx.buffer_with_data(
                    "meshcolors face table",
                    bytemuck::cast_slice(&table),
                    wgpu::BufferUsages::STORAGE,
                ),
            )
        })?;
        Ok(DenseBuffers {
            colors,
            faces,
            bytes: color_bytes + face_bytes,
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

/// The shader's filter code.
pub(crate) fn filter_code(f: meshcolors::Filter) -> u32 {
    match f {
        meshcolors::Filter::Nearest => 0,
        meshcolors::Filter::Linear => 1,
        meshcolors::Filter::Trilinear => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshcolors::{MeshColors, Resolution, Topology};

    #[test]
    fn dense_len_counts_every_level() {
        let topo = Topology::from_triangles(&[[0, 1, 2], [0, 2, 3]], 4).unwrap();
        let res = [Resolution::new(4).unwrap(), Resolution::new(1).unwrap()];
        let c = MeshColors::new(topo, &res).unwrap();
        let chain = MipChain::build(&c);
        // Face 0: levels 0..=2: 3 + 6 + 15; face 1: level 0: 3.
        assert_eq!(dense_len(&chain, true), 3 + 6 + 15 + 3);
        assert_eq!(dense_len(&chain, false), 15 + 3);
    }
}
