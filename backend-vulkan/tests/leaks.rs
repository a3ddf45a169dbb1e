//! The harness itself: a leaked object and a misused API must show up in the validation log,
//! so that a clean log means something. Its own process: it destroys devices on purpose.

mod common;

use ash::vk;
use meshcolors_vulkan::{GpuContext, HeadlessOptions, Validation};

fn context() -> Option<GpuContext> {
    match GpuContext::headless(&HeadlessOptions {
        validation: Validation::IfAvailable,
        ..HeadlessOptions::default()
    }) {
        Ok(c) => Some(c),
        Err(e) => {
            assert!(!common::require_gpu(), "MESHCOLORS_REQUIRE_GPU=1 but {e}");
            common::skipped("leaks_and_misuse_reach_the_log", &e.to_string());
            None
        }
    }
}

#[test]
fn leaks_and_misuse_reach_the_log() {
    // One device at a time: the two checks run one after the other in this test.
    let Some(ctx) = context() else { return };
    if !common::layer_installed(&ctx) {
        common::skipped(
            "leaks_and_misuse_reach_the_log",
            "the validation layer is not installed",
        );
        return;
    }
    assert!(ctx.validation_enabled());
    let log = ctx.validation_log();
    // Leak a raw buffer the crate does not know about.
    let info = vk::BufferCreateInfo::default()
        .size(64)
        .usage(vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: a valid device and create info; the buffer is deliberately never destroyed.
    let _leaked = unsafe { ctx.device().create_buffer(&info, None) }.expect("buffer");
    assert!(log.messages().is_empty(), "{:?}", log.messages());
    drop(ctx);
    let msgs = log.take();
    eprintln!("leak report: {msgs:#?}");
    assert!(
        msgs.iter()
            .any(|m| m.severity == "error" && m.text.contains("VkBuffer")),
        "no leak report: {msgs:?}"
    );

    // Misuse: a buffer with zero size is invalid usage.
    let Some(ctx) = context() else { return };
    let log = ctx.validation_log();
    let bad = vk::BufferCreateInfo::default()
        .size(0)
        .usage(vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: deliberately invalid (size 0) but harmless on lavapipe; destroyed at once when
    // the driver returns a handle.
    unsafe {
        if let Ok(b) = ctx.device().create_buffer(&bad, None) {
            ctx.device().destroy_buffer(b, None);
        }
    }
    drop(ctx);
    let msgs = log.take();
    assert!(
        msgs.iter().any(|m| m.severity == "error"),
        "invalid usage not reported: {msgs:?}"
    );
}
