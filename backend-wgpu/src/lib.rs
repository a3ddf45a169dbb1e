//! wgpu backend for mesh colors: sampling batches of queries and rendering meshes on any GPU
//! wgpu reaches (Vulkan, Metal, DX12, GL), or on a CPU Vulkan driver such as lavapipe.
//!
//! Two paths, chosen by the caller ([`GpuPath`]) and reported in
//! [`meshcolors::Capabilities`]:
//! - **Software** ([`GpuPath::Exact`]): the colors and their mips in storage buffers (the
//!   dense per-face, per-level lattice: `(r+1)(r+2)/2` colors per face per level), filtered in
//!   WGSL `f32` by a port of [`meshcolors::filter`] (same locate/clamp/normalise rules, nearest
//!   tie rule, level selection and lerp form). On lavapipe it gives the CPU's bits exactly.
//! - **Hardware** ([`GpuPath::Hardware`]): the core 2D texture layout
//!   ([`meshcolors::layout`]) in a 2D array texture of the chosen [`meshcolors::TexelFormat`],
//!   bilinear through a linear sampler, trilinear as two `textureSampleLevel` lookups and an
//!   `f32` lerp. A format the device cannot filter is [`meshcolors::Error::Unsupported`],
//!   never a silent fallback.
//!
//! Shaders are [`meshcolors_gpu::shaders`] (shared with the Vulkan backend, which translates the
//! same WGSL with naga).
//!
//! # Usage
//! ```no_run
//! use meshcolors::{Filter, MeshColors, MipChain, Query, Resolution, Sampler, Topology};
//! use meshcolors_wgpu::{GpuContext, HeadlessOptions, SamplerOptions, WgpuSampler};
//! # fn main() -> Result<(), meshcolors::Error> {
//! let topo = Topology::from_triangles(&[[0, 1, 2]], 3)?;
//! let colors = MeshColors::from_vertex_colors(
//!     topo,
//!     &[Resolution::new(8)?],
//!     &[glam::Vec4::X, glam::Vec4::Y, glam::Vec4::Z],
//! )?;
//! let chain = MipChain::build(&colors);
//! let ctx = GpuContext::headless(&HeadlessOptions::default())?; // or GpuContext::from_device
//! let mut sampler = WgpuSampler::new(&ctx, &chain, SamplerOptions::default())?;
//! let queries = [Query::new(0, [0.5, 0.25, 0.25], 0.0)];
//! let mut out = [glam::Vec4::ZERO];
//! sampler.sample(Filter::Trilinear, &queries, &mut out)?;
//! # Ok(()) }
//! ```
//! In a browser (wasm32, wgpu's WebGPU backend) nothing may block, so only the async API
//! exists there: [`GpuContext::headless_async`], [`WgpuSampler::new_async`],
//! [`WgpuSampler::sample_async`], [`Renderer::new_async`],
//! [`Renderer::render_offscreen_async`] (the same checks, errors and results). On native both
//! exist, the blocking functions being the async ones run by `pollster::block_on`.
//!
//! Rendering, as the ecosystem's renderers (glyphon, egui-wgpu) do: [`Renderer::from_device`]
//! on your device and queue (no handler installed, never blocking) with [`RenderOptions`]: the
//! path, the filter, and the [`RenderTarget`] of the pass it will draw into (color format,
//! optional `wgpu::DepthStencilState`, `wgpu::MultisampleState` with 1 or 4 samples, optional
//! blend state; sRGB color formats encode as any wgpu pipeline's). Each frame,
//! [`Renderer::prepare`] writes the [`View`]s (a camera each, optionally a viewport) and the
//! [`Instance`]s (model transforms), then [`Renderer::draw`] records one view's draw into your
//! `&mut wgpu::RenderPass`: several draws in one pass or submission each see their own camera.
//! [`Renderer::new`] (on a [`GpuContext`]) adds the adapter's format checks and
//! [`Renderer::render_offscreen`] for a [`Frame`] (linear colors; [`Frame::to_rgba8`] encodes
//! sRGB for PNGs). [`TargetTextures`] makes a target's attachments for your own offscreen pass,
//! [`read_texture`] reads one back. Only what the options need is uploaded and compiled: one
//! pipeline for the one path, and no mip data with `mips: false`.
//!
//! Your own fragment shader in the renderer: [`RenderOptions::fragment`], a [`FragmentShader`]
//! whose entry takes `McFragment` (barycentrics, face, world normal and position) and calls the
//! library, which the renderer prepends ([`Renderer::fragment_prelude`]). The example crate
//! `examples/wgpu-host` (outside the workspace, as a user's crate) draws its own Lambert shader
//! that way, with 4x MSAA, two instances and two cameras in its own pass.
//!
//! Your own pipelines: [`ExactShading`] uploads a chain to your device for the bind group index
//! you choose; prepend [`ExactShading::wgsl`] (`meshcolors_gpu::shaders::exact_library`) to your
//! WGSL and call `mc_sample_exact(face, bary, mc_fragment_lod(face, bary))` in your fragment
//! shader (the exact path's bits), with [`ExactShading::layout`] in your pipeline layout and
//! [`ExactShading::bind_group`] set in your pass. The hardware path's counterpart is
//! [`HardwareShading`]: the texture layout of a [`meshcolors::TexelFormat`] on your device,
//! [`HardwareShading::wgsl`] (`meshcolors_gpu::shaders::hardware_library`) to prepend, each
//! corner's [`HardwareShading::corner_coords`] as a `Float32x4` vertex attribute, and
//! `mc_sample_hardware(face, coord, mc_hardware_fragment_lod(face, coord))` in your fragment
//! shader (the bits of the built-in renderer's `fs_hw`). The two libraries share no names and
//! can live in one module at two groups.
//!
//! # Errors
//! Nothing panics on bad input or device failure; every failure is a typed
//! [`meshcolors::Error`]:
//! - no adapter: [`meshcolors::Error::Backend`], with how to get lavapipe
//!   (`apt-get install mesa-vulkan-drivers`);
//! - device lost, validation or out-of-memory errors (caught by error scopes, a device-lost
//!   callback and an uncaptured-error handler): [`meshcolors::Error::Backend`];
//! - buffers or textures over the device's limits (checked against
//!   [`wgpu::Device::limits`] before creating them): [`meshcolors::Error::TooLarge`];
//! - bad queries (face out of range, NaN, no positive weight): the errors of
//!   [`meshcolors::validate_batch`], before any GPU work;
//! - a format the device cannot filter or render to, or a coarser level read from a sampler
//!   built without mips: [`meshcolors::Error::Unsupported`].
//!
//! # Batches
//! [`WgpuSampler`]'s [`Sampler::sample`](meshcolors::Sampler::sample) cuts a batch into dispatches of at most
//! `max_compute_workgroups_per_dimension` (65 535) workgroups of 64 queries, and of at most the
//! storage-binding and buffer size limits; each chunk is uploaded as raw [`meshcolors::Query`]
//! bytes, dispatched and read back.
//!
//! # Features
//! None of its own; wgpu's default features (all native backends, WGSL).
//!
//! # Current state
//! - Measured on lavapipe (Mesa 22.3.6, llvmpipe): the software path is bit-identical to
//!   [`meshcolors::filter::sample`] on 20 000 random queries for every filter; the hardware
//!   path matches the CPU texture-unit model of `meshcolors-cpu` within 1 ulp on the float
//!   formats and within one 8-bit step on `Rgba8Unorm` (the model rounds the four-texel sum
//!   once; lavapipe lerps twice, rounding each, and takes nearest texels by `floor` of the
//!   float coordinate; see `tests/hardware.rs`, which also checks that rule bit for bit).
//! - The renderer's lod comes from `dpdxFine`/`dpdyFine` of the barycentrics (or of the 4D
//!   coordinate): 2x2-quad differences, the rule the conformance suite's rasterizer uses too,
//!   so the exact path's frames match its gold images within `f32` interpolation (measured on
//!   lavapipe: at most 3.1e-4, no pixel over 1e-3 outside silhouettes).
//! - Not done: the seed's single-lookup trilinear (a 4D coordinate over non-halving levels)
//!   has no hardware to run on; the timestamp-query timing of kernels alone (throughput is
//!   measured per whole batch, upload and readback included).

mod baseline;
mod completion;
mod context;
mod device;
mod hardware;
mod hardware_shading;
mod readback;
mod render;
mod render_hardware;
mod sampler;
mod shading;
mod software;
mod target;

/// The wgpu this crate is built against, so that a caller's types match its major version.
pub use wgpu;

pub use baseline::PlainTextureSampler;
pub use context::{GpuContext, HeadlessOptions, check_buffer_size, check_texture_size};
pub use hardware::{HardwareOptions, check_filterable};
pub use hardware_shading::HardwareShading;
/// The CPU readbacks of renders, shared with the Vulkan backend.
pub use meshcolors_gpu::frame::{CoordFrame, Frame, QueryFrame, ReadbackFormat};
pub use meshcolors_gpu::{Instance, MAX_ANISOTROPY, View};
#[cfg(not(target_arch = "wasm32"))]
pub use readback::read_texture;
pub use readback::{read_texture_async, readback_format};
pub use render::{
    FIRST_USER_GROUP, FragmentShader, RenderOptions, RenderTarget, Renderer, SHADING_GROUP,
    check_anisotropic,
};
pub use sampler::{GpuPath, SamplerOptions, WgpuSampler};
pub use shading::{ExactShading, ShadingOptions};
pub use target::TargetTextures;
