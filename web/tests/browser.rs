//! The browser pass: the canonical scenes' sample runs on the page's WebGPU device
//! (wasm32 only; `scripts/browser-pass.sh` runs it in headless Chromium through
//! `wasm-bindgen-test-runner` and chromedriver). No adapter fails the test: a browser pass
//! that ran on nothing must not pass.
#![cfg(target_arch = "wasm32")]

use meshcolors::TexelFormat;
use meshcolors_conformance::scene::all_canonical;
use meshcolors_web::{calibrate_format, render_checks, scene_checks};
use meshcolors_wgpu::{GpuContext, HeadlessOptions, check_filterable};
use wasm_bindgen_test::{console_log, wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

/// The page's device; no adapter fails the test. `MESHCOLORS_EXPECT_ADAPTER`, when set at
/// build time (the browser has no environment), must be part of the device's description, as
/// in the native GPU passes.
async fn context() -> GpuContext {
    let ctx = match GpuContext::headless_async(&HeadlessOptions::default()).await {
        Ok(ctx) => ctx,
        Err(e) => panic!("no WebGPU adapter in this browser: {e}"),
    };
    if let Some(want) = option_env!("MESHCOLORS_EXPECT_ADAPTER") {
        let device = ctx.describe();
        assert!(
            device.contains(want),
            "the device is {device}, but MESHCOLORS_EXPECT_ADAPTER={want}"
        );
    }
    ctx
}

#[wasm_bindgen_test]
async fn canonical_sample_runs_match_the_cpu_reference() {
    let ctx = context().await;
    console_log!("device: {}", ctx.describe());
    let mut rules = Vec::new();
    for format in TexelFormat::ALL {
        if let Err(e) = check_filterable(&ctx, format) {
            console_log!("hardware {format}: not filterable here: {e}");
            continue;
        }
        let c = calibrate_format(&ctx, format)
            .await
            .unwrap_or_else(|e| panic!("calibration of {format}: {e}"));
        console_log!("calibration {format}: {}", c.describe());
        rules.push((format, c));
    }
    let scenes = all_canonical().expect("the canonical scenes build");
    let mut failed = Vec::new();
    let mut runs = 0;
    for scene in &scenes {
        let report = scene_checks(&ctx, scene, &rules)
            .await
            .unwrap_or_else(|e| panic!("{}: {e}", scene.name));
        for s in &report.skipped {
            console_log!("skipped: {s}");
        }
        for c in &report.checks {
            console_log!("{}", c.line());
            runs += 1;
            if !c.passed() {
                failed.push(c.line());
            }
        }
    }
    let mut renders = 0;
    for scene in &scenes {
        let checks = render_checks(&ctx, scene, &rules)
            .await
            .unwrap_or_else(|e| panic!("{} render: {e}", scene.name));
        for c in &checks {
            console_log!("{}", c.line());
            renders += 1;
            if !c.passed() {
                failed.push(c.line());
            }
        }
    }
    console_log!(
        "{runs} sample runs and {renders} renders on {}, {} failed",
        ctx.describe(),
        failed.len()
    );
    assert!(runs > 0 && renders > 0, "nothing ran");
    assert!(failed.is_empty(), "failed runs:\n{}", failed.join("\n"));
}
