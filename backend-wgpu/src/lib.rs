//! wgpu backend for mesh colors.
#![doc = "tmp"]

mod baseline;
mod context;
mod hardware;
mod render;
mod sampler;
mod software;

pub use baseline::PlainTextureSampler;
pub use context::{GpuContext, HeadlessOptions, check_buffer_size, check_texture_size};
pub use hardware::{HardwareOptions, check_filterable};
pub use render::{Image, RenderOptions, Renderer};
pub use sampler::{GpuPath, SamplerOptions, WgpuSampler};
