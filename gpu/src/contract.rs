//! The buffers' structs and constants, byte for byte those of the WGSL in [`crate::shaders`]
//! (checked against the shader text by this crate's tests).

use bytemuck::{Pod, Zeroable};

use meshcolors::layout::TextureLayout;
use meshcolors::{Filter, Query};

use crate::*;

/// Queries per workgroup of both compute kernels (`@workgroup_size(64)`).
pub const WORKGROUP: u32 = 64;

/// Entries of the hardware shader's level table (`array<Level, 14>`): one per level
/// `0..=Resolution::MAX_LOG2`.
pub const MAX_LEVELS: usize = 14;

/// Bytes of a face frame in the hardware path's `frames` buffer ([`meshcolors::layout::FaceFrame`]),
/// which bounds how many faces a storage binding holds.
pub const FACE_FRAME_BYTES: u64 = 40;

/// Bytes of a color in the storage buffers (`vec4<f32>`).
pub const COLOR_BYTES: u64 = 16;

/// Bytes of a [`Query`] in the `queries` buffer (the shaders' `Query`, array stride 20).
pub const QUERY_BYTES: u64 = core::mem::size_of::<Query>() as u64;

/// The shader code of a filter (`Params.mode` / `HwParams.mode`).
pub fn filter_code(f: Filter) -> u32 {
    match f {
        Filter::Nearest => 0,
        Filter::Linear => 1,
        Filter::Trilinear => 2,
    }
}

/// `FaceEntry` of the exact shader: where a face's levels start in the dense colors.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct FaceEntry {
    /// Index of the face's first color (its coarsest stored level, `j = 0`, `i = 0`).
    pub base: u32,
    /// The face's finest level.
    pub level: u32,
    /// The face's coarsest stored level (0 with mips, else `level`).
    pub first: u32,
    /// Padding to 16 bytes.
    pub pad: u32,
}

/// `Params` of the exact shader (a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct ExactParams {
    /// Queries in this dispatch (0 when rendering).
    pub count: u32,
    /// [`filter_code`] (the WGSL's `mode`).
    pub filter: u32,
    /// Faces of the mesh.
    pub face_count: u32,
    /// 1 when the coarser levels are stored.
    pub mips: u32,
}

impl ExactParams {
    /// The parameters of a dispatch of `count` queries.
    pub fn new(count: u32, filter: Filter, face_count: u32, mips: bool) -> Self {
        ExactParams {
            count,
            filter: filter_code(filter),
            face_count,
            mips: u32::from(mips),
        }
    }
}

/// `Level` of the hardware shader: where a level sits in the texture.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LevelEntry {
    /// Texel offset `x, y` of the level, then the width and height coordinates are
    /// normalised by (the texture's, or for halving levels its mip's).
    pub offset_size: [f32; 4],
    /// `x`: the mip the level lives in; `y, z`: the level's width and height in texels, so
    /// that a lookup clamps its coordinate into the level's rectangle (see the shader's
    /// `lookup`); `w` is padding.
    pub mip: [f32; 4],
}

/// `HwParams` of the hardware shader (a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct HwParams {
    /// Queries in this dispatch (0 when rendering).
    pub count: u32,
    /// [`filter_code`].
    pub mode: u32,
    /// Faces of the mesh.
    pub face_count: u32,
    /// 1 when the coarser levels are stored.
    pub mips: u32,
    /// Per-channel factor that decodes a texel ([`meshcolors::layout::Decode::scale`]).
    pub scale: [f32; 4],
    /// Per-channel offset that decodes a texel ([`meshcolors::layout::Decode::bias`]).
    pub bias: [f32; 4],
    /// Every level's place.
    pub levels: [LevelEntry; MAX_LEVELS],
    /// `x`: the anisotropy clamp of the hardware render's anisotropic mode (`fs_hw_aniso`),
    /// 1 otherwise; `y, z, w`: padding (a uniform's size is a multiple of 16 bytes).
    pub anisotropy: [u32; 4],
}

impl HwParams {
    /// The uniform of a dispatch of `count` queries (0 when rendering) on `layout`, with the
    /// level table of its [`HardwarePlan`].
    pub fn new(
        layout: &TextureLayout,
        levels: &[LevelEntry; MAX_LEVELS],
        count: u32,
        filter: Filter,
        mips: bool,
    ) -> Self {
        let dec = layout.decode();
        HwParams {
            count,
            mode: filter_code(filter),
            face_count: layout.frames().len() as u32,
            mips: u32::from(mips),
            scale: dec.scale,
            bias: dec.bias,
            levels: *levels,
            anisotropy: [1, 0, 0, 0],
        }
    }

    /// The same uniform with the anisotropy clamp `max_anisotropy` (1 or more) for
    /// `fs_hw_aniso`.
    pub fn with_anisotropy(mut self, max_anisotropy: u32) -> Self {
        self.anisotropy[0] = max_anisotropy.max(1);
        self
    }
}
