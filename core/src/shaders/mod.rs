//! WGSL sources of the GPU backends, shared so that every backend runs the same shader text
//! (the wgpu backend compiles it directly; the Vulkan backend translates it to SPIR-V with naga).
//!
//! Each file opens with its bindings and entry points; `common.wgsl` (the `Query` and `Camera`
//! structs, `clamp0`, `select_levels`) is prepended to the exact and hardware shaders. Only plain WGSL is used: storage
//! buffers, uniforms, textures and samplers, no extensions and no override constants.

/// Exact filtering (the software path): the dense per-face per-level lattice in storage
/// buffers; entry points `cs_sample_exact` (compute, a batch of [`crate::Query`]s), `vs_exact`
/// and `fs_exact` (rendering). A port of [`crate::filter::sample`].
pub const EXACT: &str = concat!(include_str!("common.wgsl"), include_str!("exact.wgsl"));

/// Hardware filtering (the hardware path): the 2D texture layout of [`crate::layout`] in a 2D
/// array texture; entry points `cs_sample_hw` (compute), `vs_hw` and `fs_hw` (rendering).
pub const HARDWARE: &str = concat!(include_str!("common.wgsl"), include_str!("hardware.wgsl"));

/// Benchmark baseline: a plain mipmapped 2D texture sampled by the same kind of compute
/// kernel (entry point `cs_sample_plain`), for throughput ratios.
pub const PLAIN: &str = include_str!("plain.wgsl");
