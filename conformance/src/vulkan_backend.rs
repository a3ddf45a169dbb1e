//! The Vulkan backend (`meshcolors-vulkan`) in the suite, behind the `vulkan` feature: a
//! sampler entry (`vulkan`: the exact path and the hardware path per filterable format) and
//! a render entry (`vulkan-render`: the device rasterizes and filters the scene itself), both
//! written once for the GPU backends in `gpu_backend.rs`; this file is how Vulkan makes,
//! names and drives its device.
//!
//! One device per process, created on first use and shared by both entries (the suite runs
//! backends one after the other). No loader or no device: both entries are listed as
//! unavailable with the reason and how to get a software Vulkan device.
//!
//! The shaders are the wgpu backend's WGSL, translated by naga: on the same device the two
//! backends run the same SPIR-V-equivalent code, so they are held to the same tolerances.

use std::sync::{Mutex, OnceLock};

use meshcolors_vulkan::{GpuContext, HeadlessOptions};

use crate::gpu_backend::{GpuApi, GpuRenderEntry, cached_device};

static DEVICE: OnceLock<Mutex<Result<GpuContext, String>>> = OnceLock::new();

/// The `vulkan` sampler entry: a compute dispatch over the suite's per-pixel queries.
#[derive(Debug, Clone, Copy)]
pub struct VulkanSamplers;

/// The `vulkan-render` entry: the scene drawn by [`meshcolors_vulkan::Renderer`] into an offscreen
/// `R32G32B32A32_SFLOAT` target with a `D32_SFLOAT` depth buffer.
#[derive(Debug, Clone, Copy)]
pub struct VulkanRender;

impl GpuRenderEntry for VulkanRender {
    type Api = VulkanSamplers;
    const NAME: &'static str = "vulkan-render";
}

impl GpuApi for VulkanSamplers {
    crate::gpu_backend::same_api!(meshcolors_vulkan, VulkanSampler);

    const SAMPLER_ENTRY: &'static str = "vulkan";
    const TEXTURE_NOUN: &'static str = "image";

    fn device() -> Result<GpuContext, String> {
        cached_device(&DEVICE, "Vulkan", || {
            GpuContext::headless(&HeadlessOptions::default())
                .map_err(|e| {
                    format!("{e} (lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1`)")
                })
                .and_then(|ctx| crate::expect_adapter(&ctx.info().name).map(|()| ctx))
        })
    }

    fn describe(ctx: &GpuContext) -> String {
        let dev = ctx.info();
        format!("{} (Vulkan {})", dev.name, dev.api_version)
    }

    fn device_name(ctx: &GpuContext) -> String {
        ctx.info().name
    }

    fn subpixel_bits(ctx: &GpuContext) -> Option<u32> {
        Some(ctx.limits().sub_pixel_precision_bits)
    }
}

/// The default options: their `Rgba32Float` target keeps every `f32` bit on every Vulkan
/// device (see `same_api!`).
fn exact_render_options(_ctx: &GpuContext) -> meshcolors_vulkan::RenderOptions {
    meshcolors_vulkan::RenderOptions::default()
}
