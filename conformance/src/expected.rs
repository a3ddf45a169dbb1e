//! Failures declared per device: a run that is known to fail on a device, with what it fails
//! until. Such a run is reported as an *expected failure* and does not fail the suite; if it
//! passes, the declaration is stale and the run fails as an *unexpected pass*, so a fix is
//! noticed and the declaration removed. Nothing else is excused: each entry names the device
//! (a substring of the run's device description), the kind, path, scenes and filters.

use crate::RunKind;

/// One declared failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpectedFailure {
    /// A substring of the run's detail (which names the device), e.g. `"SwiftShader"`.
    pub device: &'static str,
    /// Sample or render runs.
    pub kind: RunKind,
    /// `"exact"` or `"hardware"`.
    pub path: &'static str,
    /// The scenes it fails on.
    pub scenes: &'static [&'static str],
    /// The filters it fails with.
    pub filters: &'static [&'static str],
    /// Why, and until when: what would make it pass.
    pub until: &'static str,
}

impl ExpectedFailure {
    /// Whether this declaration covers a run.
    pub fn covers(
        &self,
        detail: &str,
        kind: RunKind,
        path: &str,
        scene: &str,
        filter: &str,
    ) -> bool {
        detail.contains(self.device)
            && kind == self.kind
            && path == self.path
            && self.scenes.contains(&scene)
            && self.filters.contains(&filter)
    }
}

/// Every declared failure.
/// None today: SwiftShader's exact renders, declared here until renders were checked for
/// rasterization apart from sampling, now pass by [`crate::raster_split`].
pub const EXPECTED_FAILURES: &[ExpectedFailure] = &[];

/// The declaration of `declared` covering a run, if any.
pub fn expected_failure<'a>(
    declared: &'a [ExpectedFailure],
    detail: &str,
    kind: RunKind,
    path: &str,
    scene: &str,
    filter: &str,
) -> Option<&'a ExpectedFailure> {
    declared
        .iter()
        .find(|e| e.covers(detail, kind, path, scene, filter))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What SwiftShader's Vulkan renders were declared as before renders were split.
    const EXAMPLE: ExpectedFailure = ExpectedFailure {
        device: "SwiftShader Device (Subzero) (Vulkan 1.3.0)",
        kind: RunKind::Render,
        path: "exact",
        scenes: &["triangle-r8-checker", "icosphere-mixed", "hdr-plane"],
        filters: &["nearest", "linear", "trilinear"],
        until: "an example",
    };

    #[test]
    fn a_declaration_covers_only_its_device_kind_path_scenes_and_filters() {
        let d = "f32 storage buffers on SwiftShader Device (Subzero) (Vulkan 1.3.0)";
        let covers = |detail: &str, kind, path: &str, scene: &str, filter: &str| {
            expected_failure(&[EXAMPLE], detail, kind, path, scene, filter).is_some()
        };
        assert!(covers(
            d,
            RunKind::Render,
            "exact",
            "icosphere-mixed",
            "linear"
        ));
        assert!(!covers(
            d,
            RunKind::Sample,
            "exact",
            "icosphere-mixed",
            "linear"
        ));
        assert!(!covers(
            d,
            RunKind::Render,
            "hardware",
            "icosphere-mixed",
            "linear"
        ));
        assert!(!covers(
            d,
            RunKind::Render,
            "exact",
            "triangle-r1",
            "linear"
        ));
        let wgpu =
            "f32 storage buffers on SwiftShader Device (Subzero) (SwiftShader driver, Vulkan)";
        assert!(!covers(
            wgpu,
            RunKind::Render,
            "exact",
            "icosphere-mixed",
            "linear"
        ));
        let lavapipe = "f32 storage buffers on llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan 1.3.230)";
        assert!(!covers(
            lavapipe,
            RunKind::Render,
            "exact",
            "icosphere-mixed",
            "linear"
        ));
    }
}
