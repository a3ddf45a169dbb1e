//! Declared failures: excused only where declared, and a stale declaration fails the run.

use meshcolors::{Error, Filter};
use meshcolors_conformance::backends::{
    CpuRaster, Entry, RenderBackend, RenderedImage, SamplerConfig,
};
use meshcolors_conformance::expected::ExpectedFailure;
use meshcolors_conformance::{NamedTolerance, RunKind, RunOptions, Scene, run, scene};

/// A declaration for the test: the exact renders of one scene on a device named "TestDevice".
static DECLARED: [ExpectedFailure; 1] = [ExpectedFailure {
    device: "TestDevice",
    kind: RunKind::Render,
    path: "exact",
    scenes: &["triangle-r8-checker"],
    filters: &["nearest", "linear", "trilinear"],
    until: "the test ends",
}];

/// The suite's own rasterizer, but reporting itself as running on a device with a declared
/// exact-render failure ([`DECLARED`]): it passes, so each covered run must fail as an
/// unexpected pass, and every other run must pass as usual.
#[derive(Debug)]
struct OnTestDevice(CpuRaster);

impl RenderBackend for OnTestDevice {
    fn name(&self) -> &'static str {
        "test-device-render"
    }
    fn probe(&self) -> Result<(), String> {
        Ok(())
    }
    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = self.0.configs();
        for c in &mut c {
            c.info.backend = self.name().into();
            c.info.detail = "f32 storage buffers on TestDevice".into();
        }
        c
    }
    fn render(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error> {
        self.0.render(config, scene, filter)
    }
    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        self.0.tolerance(config, filter)
    }
}

#[test]
fn a_declared_failure_that_passes_fails_as_an_unexpected_pass() {
    let scenes = vec![
        scene::canonical("triangle-r1").unwrap(),
        scene::canonical("triangle-r8-checker").unwrap(),
    ];
    let mut reg = vec![Entry::Render(Box::new(OnTestDevice(CpuRaster)))];
    let opts = RunOptions {
        expected_failures: &DECLARED,
        ..RunOptions::default()
    };
    let rep = run(&scenes, &mut reg, &opts).unwrap();
    let renders: Vec<_> = rep
        .runs
        .iter()
        .filter(|r| r.kind == RunKind::Render)
        .collect();
    assert!(!renders.is_empty());
    for r in renders {
        if r.scene == "triangle-r1" {
            // Not declared: an ordinary pass.
            assert!(r.passed && r.expected_failure.is_none(), "{}", r.message);
        } else {
            assert!(!r.passed, "{}", r.message);
            assert!(r.message.contains("unexpected pass"), "{}", r.message);
        }
    }
    assert!(!rep.passed());
}
