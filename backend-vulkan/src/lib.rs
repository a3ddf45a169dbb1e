//! Vulkan backend for mesh colors, on [`ash`].
//!
//! It creates its own headless instance and device ([`GpuContext::headless`]) or wraps the
//! caller's ([`GpuContext::from_raw`]), and runs the workspace's one set of WGSL shaders,
//! translated to SPIR-V by naga at run time, with descriptor layouts taken from the shaders'
//! own `@group`/`@binding` declarations.
//!
//! # Public API
//! - The context: [`GpuContext`] ([`HeadlessOptions`], [`GpuContext::from_raw`] with
//!   [`RawHandles`], [`GpuContext::describe`], validation: [`Validation`], [`ValidationLog`]).
//! - The sampler: [`VulkanSampler`] ([`SamplerOptions`], [`GpuPath`], [`HardwareOptions`]).
//! - The renderer: [`Renderer`] ([`RenderOptions`], [`RenderTarget`], [`View`],
//!   [`Instance`]), recorded into the caller's command buffer or offscreen with readbacks
//!   ([`Frame`], [`QueryFrame`], [`CoordFrame`], shared with the wgpu backend).
//! - Mesh colors in the caller's own shaders: [`ExactShading`], [`HardwareShading`]
//!   ([`ShadingOptions`]), whose WGSL [`compile_wgsl`] translates.
//! - [`ash`], re-exported: the version this crate's handles belong to.
//!
//! # Usage
//! ```no_run
//! use meshcolors::glam::Vec4;
//! use meshcolors::{Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat, Topology};
//! use meshcolors_vulkan::{GpuContext, HeadlessOptions, GpuPath, SamplerOptions, VulkanSampler};
//!
//! let ctx = GpuContext::headless(&HeadlessOptions::default())?;
//! println!("{}", ctx.describe());
//! let topo = Topology::from_triangles(&[[0, 1, 2]], 3)?;
//! let colors = MeshColors::from_vertex_colors(
//!     topo,
//!     &[Resolution::new(8)?],
//!     &[Vec4::X, Vec4::Y, Vec4::Z],
//! )?;
//! let chain = MipChain::build(&colors);
//! let options = SamplerOptions {
//!     path: GpuPath::Hardware(TexelFormat::Rgba16Float),
//!     ..SamplerOptions::default()
//! };
//! let mut sampler = VulkanSampler::new(&ctx, &chain, options)?;
//! let mut out = [Vec4::ZERO];
//! sampler.sample(Filter::Trilinear, &[Query::new(0, [0.5, 0.25, 0.25], 0.5)], &mut out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Errors
//! No Vulkan loader and no usable device are [`InitError::NoLoader`] and
//! [`InitError::NoDevice`] (the loader is opened at run time, `ash`'s `loaded` feature, so a
//! machine without Vulkan still runs the binary). Sizes over a device limit or memory heap are
//! [`Error::TooLarge`] before anything is allocated; formats and features the device lacks are
//! [`Error::Unsupported`]; Vulkan failures (out of memory, device lost) are [`Error::Backend`]
//! naming the call and the `VkResult`. Every object is destroyed when dropped, also on error
//! paths.
//!
//! # Features
//! None.
//!
//! # Current state
//! - [`VulkanSampler`] ([`meshcolors::Sampler`]) on both paths: [`GpuPath::Exact`] (exact
//!   `f32` filtering from storage buffers, `cs_sample_exact`; bit-equal to
//!   `meshcolors::filter::sample` on lavapipe) and [`GpuPath::Hardware`] (the core 2D texture
//!   layout in a 2D array image with a linear `VkSampler`, `cs_sample_hw`), on every texel
//!   format the device can filter (`SAMPLED_IMAGE_FILTER_LINEAR`; others are
//!   [`Error::Unsupported`]). The hardware path reports `subTexelPrecisionBits` and
//!   `mipmapPrecisionBits` in [`meshcolors::Capabilities::precision`].
//! - [`Renderer`]: either path (`mc_vs_exact`/`fs_exact`, `mc_vs_hardware`/`fs_hw`, on the
//!   shading of [`ExactShading`] / [`HardwareShading`]), recorded into the
//!   caller's render pass or dynamic rendering ([`Renderer::record`]; several views and
//!   instances per frame, any sample count the device has) or offscreen with readback
//!   (single-sampled).
//! - [`ExactShading`] / [`HardwareShading`]: the filter libraries' descriptor sets at the
//!   caller's set index, bit-equal to `fs_exact` / `fs_hw` in the caller's shader.
//! - The device layer underneath (buffers, images, samplers, pipelines with layouts reflected
//!   from WGSL) is private: one allocation per buffer or image (no sub-allocator); every
//!   submission of this crate waits for completion; one queue.
//!
//! [`Error::TooLarge`]: meshcolors::Error::TooLarge
//! [`Error::Unsupported`]: meshcolors::Error::Unsupported
//! [`Error::Backend`]: meshcolors::Error::Backend

#![deny(clippy::undocumented_unsafe_blocks)]

mod context;
mod conv;
mod dense;
mod device;
mod hardware;
mod memory;
mod pipeline;
mod render;
mod sampler;
mod shader;
mod shading;
#[cfg(test)]
mod tests;

// The shared test harness (`tests/common`) names this crate by its name.
#[cfg(test)]
extern crate self as meshcolors_vulkan;

pub use ash;
pub use context::{
    DeviceInfo, DeviceSelector, GpuContext, HeadlessOptions, InitError, RawHandles,
    VALIDATION_LAYER, Validation, ValidationLog, ValidationMessage,
};
pub use hardware::{HardwareOptions, check_filterable, filterable_formats};
pub use meshcolors_gpu::{CoordFrame, Frame, QueryFrame};
pub use meshcolors_gpu::{Instance, MAX_ANISOTROPY, View};
pub use render::{ColorFormat, RenderOptions, RenderTarget, Renderer, check_anisotropic};
pub use sampler::{GpuPath, SamplerOptions, VulkanSampler};
pub use shader::compile_wgsl;
pub use shading::{ExactShading, HardwareShading, ShadingOptions};

// The device layer, for the crate's own modules.
pub(crate) use memory::{Buffer, Image, ImageDesc, Location, Region, TextureSampler};
pub(crate) use pipeline::{Bind, ComputePipeline, GraphicsPipeline, Resource};
