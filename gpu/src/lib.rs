//! Host-side data of the GPU paths, shared by every GPU backend (`meshcolors-wgpu`,
//! `meshcolors-vulkan`): the buffers' structs, byte for byte those of the WGSL in
//! [`crate::shaders`], how the exact path's dense lattice and the hardware path's level table
//! are built, and how a batch is cut into dispatches. Nothing here touches a device: a backend
//! uploads what this module computes, so two backends on the same device get the same bytes
//! and agree bit for bit.
//!
//! # Exact path ([`crate::shaders::EXACT`])
//! [`DenseLattice`]: every face's whole lattice for each stored level, row by row in `j`,
//! vertex and edge samples duplicated and edge-rule points precomputed by
//! [`MipChain::point`](meshcolors::MipChain::point), plus a [`FaceEntry`] per face; [`ExactParams`] is the uniform.
//! Flattening makes a fetch one index computation, at `(r+1)(r+2)/2` colors per face per
//! level instead of about `r^2/2` shared: under 2x for `r >= 8`, a third more for the mips.
//!
//! # Hardware path ([`crate::shaders::HARDWARE`])
//! [`HardwarePlan`]: the texture extent, mip count and [`LevelEntry`] table for a
//! [`TextureLayout`](meshcolors::layout::TextureLayout), which levels to upload, and the bytes written and allocated;
//! [`HwParams`] is the uniform.
//!
//! # Sampler
//! [`GpuSampler`] is the compute [`meshcolors::Sampler`] written once over [`GpuDevice`] (a small
//! backend contract: buffers, a texture from the hardware plan, samplers, compute pipelines,
//! dispatch with readback); each GPU backend implements the trait.
//!
//! # Readbacks ([`frame`])
//! [`Frame`] (linear RGBA; [`Frame::to_rgba8`] sRGB-encodes for PNGs), [`QueryFrame`] and
//! [`CoordFrame`] (what the exact and hardware paths filtered per pixel), and the decoding of a
//! color target's rows ([`ReadbackFormat`]): what both backends' renderers return.
//!
//! # Layers
//! `meshcolors` (the core) holds the data model, the 2D texture layout and the filter math and
//! knows nothing of GPUs; this crate holds what every GPU backend shares (the WGSL contract and
//! the upload plan); `meshcolors-wgpu` and `meshcolors-vulkan` put it on a device.

#![no_std]

extern crate alloc;

mod capabilities;
mod contract;
mod dense;
pub mod device;
pub mod frame;
mod options;
mod plan;
mod sampler;
pub mod scene;
pub mod shaders;
#[cfg(test)]
mod tests;

pub use capabilities::{hardware_capabilities, software_capabilities};
pub use contract::*;
pub use dense::{DenseLattice, dense_len};
pub use device::{BlockingDevice, GpuDevice};
pub use frame::{CoordFrame, Frame, QueryFrame, ReadbackFormat};
pub use options::{
    GpuPath, HardwareOptions, MAX_ANISOTROPY, SamplerOptions, check_anisotropic_options,
};
pub use plan::{HardwarePlan, LevelUpload, check_levels, chunk_capacity, finite_lods};
pub use sampler::{ExactData, GpuSampler, HardwareData, HardwareLayout, capabilities_for};
pub use scene::{ExactVertex, HwVertex, Instance, View};

/// The core crate this one is built on, so a user names one version.
pub use meshcolors;
