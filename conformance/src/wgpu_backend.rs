//! The wgpu backend (`meshcolors-wgpu`) in the suite, behind the `wgpu` feature: a sampler
//! entry (`wgpu`: the exact path and the hardware path per filterable format) and a render
//! entry (`wgpu-render`: the GPU rasterizes and filters the scene itself, exact path and
//! hardware path per format), both written once for the GPU backends in
//! `gpu_backend.rs`; this file is how wgpu makes, names and drives its device.
//!
//! One device per process, created on first use and shared by both entries (the suite runs
//! backends one after the other). No adapter: both entries are listed as unavailable with the
//! reason and how to get a software Vulkan device.

use std::sync::{Mutex, OnceLock};

use meshcolors_wgpu::{GpuContext, HeadlessOptions, RenderOptions, RenderTarget};

use crate::gpu_backend::{GpuApi, GpuRenderEntry, cached_device};

static DEVICE: OnceLock<Mutex<Result<GpuContext, String>>> = OnceLock::new();

/// The `wgpu` sampler entry: a compute pass over the suite's per-pixel queries.
#[derive(Debug, Clone, Copy)]
pub struct WgpuSamplers;

/// The `wgpu-render` entry: the scene drawn by [`meshcolors_wgpu::Renderer`] into an offscreen
/// target of [`RenderTarget::exact`]'s format (`Rgba32Float`, or `Rgba32Uint` holding the
/// `f32` bits on wgpu's GL backend) with a depth buffer.
#[derive(Debug, Clone, Copy)]
pub struct WgpuRender;

impl GpuRenderEntry for WgpuRender {
    type Api = WgpuSamplers;
    const NAME: &'static str = "wgpu-render";
}

impl GpuApi for WgpuSamplers {
    crate::gpu_backend::same_api!(meshcolors_wgpu, WgpuSampler);

    const SAMPLER_ENTRY: &'static str = "wgpu";
    const TEXTURE_NOUN: &'static str = "texture";

    fn device() -> Result<GpuContext, String> {
        cached_device(&DEVICE, "wgpu", || {
            // The backend's error already says how to get lavapipe.
            GpuContext::headless(&HeadlessOptions::default())
                .map_err(|e| e.to_string())
                .and_then(|ctx| crate::expect_adapter(&ctx.describe()).map(|()| ctx))
        })
    }

    fn describe(ctx: &GpuContext) -> String {
        ctx.describe()
    }

    fn device_name(ctx: &GpuContext) -> String {
        ctx.describe()
    }

    /// Needs a render target that keeps the `f32` bits (the comparison is against `f32`
    /// references): [`RenderTarget::exact`]'s `Rgba32Float` or `Rgba32Uint`.
    fn render_probe(ctx: &GpuContext) -> Result<(), String> {
        let target = RenderTarget::exact(ctx).color_format;
        let usages = ctx.format_features(target).allowed_usages;
        if !usages.contains(meshcolors_wgpu::wgpu::TextureUsages::RENDER_ATTACHMENT) {
            return Err(format!(
                "{target:?} is not a render target on {}: the render comparison needs f32 images",
                ctx.describe()
            ));
        }
        Ok(())
    }
}

/// [`RenderOptions::exact`] (see `same_api!`).
fn exact_render_options(ctx: &GpuContext) -> RenderOptions {
    RenderOptions::exact(ctx)
}
