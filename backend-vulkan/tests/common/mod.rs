//! Shared test harness: one device at a time per process, validation on when installed, and
//! every validation warning or error (leak reports at device destruction included) fails.
#![allow(dead_code, reason = "each test binary uses a different subset")]

use std::sync::{Mutex, OnceLock};

use meshcolors::TexelFormat;
use meshcolors_cpu::TextureUnitConfig;
use meshcolors_test_support::cases::render::{self, SceneRenderer};
use meshcolors_test_support::cases::{DeviceFacts, SamplerBackend};
use meshcolors_vulkan::{
    GpuContext, HardwareOptions, HeadlessOptions, InitError, Validation, ValidationMessage,
};

static LOCK: OnceLock<Mutex<()>> = OnceLock::new();

/// The process-wide device lock, for a test that creates its own device.
pub(crate) fn lock() -> std::sync::MutexGuard<'static, ()> {
    LOCK.get_or_init(|| Mutex::new(()))
        .lock()
        .unwrap_or_else(|p| p.into_inner())
}

/// Whether `MESHCOLORS_REQUIRE_GPU` requires this backend (`1`, or a list naming `vulkan`).
pub(crate) fn require_gpu() -> bool {
    meshcolors_test_support::require_gpu("vulkan")
}

/// Whether the Khronos layer is installed (then every test runs under it), as the loader sees
/// it.
pub(crate) fn layer_installed(ctx: &GpuContext) -> bool {
    // SAFETY: a plain loader query with no preconditions.
    let layers = unsafe { ctx.entry().enumerate_instance_layer_properties() }.unwrap_or_default();
    layers
        .iter()
        .any(|l| l.layer_name_as_c_str() == Ok(meshcolors_vulkan::VALIDATION_LAYER))
}

/// [`meshcolors_test_support::log_gpu_test`] for this crate (`vulkan`).
pub(crate) fn log_gpu_test(outcome: &str, test: &str, detail: &str) {
    meshcolors_test_support::log_gpu_test("vulkan", outcome, test, detail);
}

/// Records and prints that `test` was skipped, and why.
pub(crate) fn skipped(test: &str, reason: &str) {
    meshcolors_test_support::skipped("vulkan", test, reason);
}

/// Runs `f` with a fresh context under the process-wide lock, destroys the context, and fails
/// on any validation message. Returns `None` (after printing `skipped: ...`) when there is no
/// Vulkan and `MESHCOLORS_REQUIRE_GPU` is not `1`.
pub(crate) fn with_context<R>(name: &str, f: impl FnOnce(&GpuContext) -> R) -> Option<R> {
    let _guard = lock();
    let desc = HeadlessOptions {
        validation: Validation::IfAvailable,
        ..HeadlessOptions::default()
    };
    let ctx = match GpuContext::headless(&desc) {
        Ok(c) => c,
        Err(e @ (InitError::NoLoader(_) | InitError::NoDevice(_))) => {
            assert!(!require_gpu(), "{name}: MESHCOLORS_REQUIRE_GPU=1 but {e}");
            skipped(name, &e.to_string());
            return None;
        }
        Err(e) => panic!("{name}: context creation failed: {e}"),
    };
    log_gpu_test("ran", name, &ctx.info().name);
    let layer = layer_installed(&ctx);
    if layer {
        assert!(
            ctx.validation_enabled(),
            "{name}: layer installed but not enabled"
        );
    }
    let log = ctx.validation_log();
    let out = f(&ctx);
    drop(ctx);
    let msgs: Vec<ValidationMessage> = log.take();
    assert!(msgs.is_empty(), "{name}: validation messages: {msgs:#?}");
    eprintln!(
        "{name}: validation {} and clean",
        if layer {
            "on"
        } else {
            "off (layer not installed)"
        }
    );
    Some(out)
}

/// The CPU texture-unit model of a hardware-path sampler built with `format` and `hw` on
/// `ctx`, calibrated on the device starting from the precision it reports
/// (`meshcolors_test_support::cases::backend`).
pub(crate) fn model_config(
    ctx: &GpuContext,
    format: TexelFormat,
    hw: HardwareOptions,
) -> TextureUnitConfig {
    Vulkan(ctx).model_config(format, hw)
}

/// The Vulkan backend under the shared test cases (`meshcolors_test_support::cases`).
pub(crate) struct Vulkan<'a>(pub(crate) &'a GpuContext);

impl DeviceFacts for Vulkan<'_> {
    fn describe(&self) -> String {
        self.0.describe()
    }
    fn max_texture_dimension(&self) -> u32 {
        self.0.limits().max_image_dimension2_d
    }
    fn is_lavapipe(&self) -> bool {
        self.0.info().name.starts_with("llvmpipe")
    }
    /// Every Vulkan device renders the `Rgba32Float` targets the cases read.
    fn render_unsupported(&self) -> Option<String> {
        None
    }
}

impl Vulkan<'_> {
    /// The render cases' options: the defaults, whose `Rgba32Float` target every Vulkan
    /// device renders to.
    fn exact_options(&self) -> meshcolors_vulkan::RenderOptions {
        meshcolors_vulkan::RenderOptions::default()
    }
}

meshcolors_test_support::gpu_backend!(Vulkan, meshcolors_vulkan, VulkanSampler);

/// Runs the shared render case `case` (`meshcolors_test_support::cases`) on a fresh device,
/// unless there is none or it cannot render the cases (`anisotropic`: the anisotropic ones);
/// a skip names the test and the reason.
pub(crate) fn run_render_case(name: &str, anisotropic: bool, case: fn(&dyn SceneRenderer)) {
    with_context(name, |ctx| {
        render::run(&Vulkan(ctx), anisotropic, |why| skipped(name, why), case);
    });
}
