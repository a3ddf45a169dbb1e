//! Conformance suite for mesh colors backends.
//!
//! Canonical scenes ([`scene`]), each declaring what it requires, are rasterized on the CPU
//! ([`raster`]: perspective-correct barycentrics, top-left fill rule, depth buffer, footprints
//! from 2x2-quad differences as `dpdxFine`/`dpdyFine`); every pixel becomes a
//! [`meshcolors::Query`], and every available backend of the [`backends::registry`] filters
//! them. Each (scene, backend, path, filter, format) run is
//! diffed against the gold reference, the exact filter in `f64` ([`diff`]), and held to the
//! backend's named tolerance plus the scene's overrides ([`tolerance`]). Backends that render a
//! whole frame themselves are compared with the rasterizer's gold image, with a silhouette
//! allowance. Results go to a table, `results.json` and `index.html` with PNGs ([`report`]).
//!
//! # Usage
//! ```text
//! cargo run --release -p meshcolors-conformance                 # everything available
//! cargo run --release -p meshcolors-conformance -- --scene icosphere-mixed --backend cpu
//! cargo run --release -p meshcolors-conformance -- --obj bunny.obj --resolution 16
//! cargo run --release -p meshcolors-conformance -- --self-test  # the harness catches bugs
//! ```
//! The exit code is non-zero when any run fails its tolerance, or compares nothing (no pixel
//! compared, or a tolerance not below the range of the gold values compared: such a run
//! could not have failed, see [`diff::DiffStats::nothing_compared`]), or the self-test does
//! not catch every deliberate bug.
//!
//! OBJ files are read by the suite's own parser ([`obj`]): every error names the file, the
//! line and the element. [`fuzzing`] holds the hostile-input harnesses the `cargo fuzz`
//! targets in `fuzz/` run, and that the tests replay on the inputs kept in
//! `fuzz/regressions/`.
//!
//! ```
//! use meshcolors_conformance::{RunOptions, backends, run, scene};
//! let scenes = vec![scene::canonical("triangle-r1")?];
//! let opts = RunOptions { backend: Some("cpu".into()), ..RunOptions::default() };
//! let report = run(&scenes, &mut backends::registry(), &opts)?;
//! assert!(report.passed());
//! # Ok::<(), meshcolors_conformance::HarnessError>(())
//! ```
//!
//! # Features
//! - `wgpu` (default): the `wgpu` and `wgpu-render` entries (`meshcolors-wgpu`); without an
//!   adapter at run time they are listed as unavailable, with the reason.
//! - `vulkan` (default): the `vulkan` and `vulkan-render` entries (`meshcolors-vulkan`); the
//!   same without a Vulkan loader or device.
//!
//! With `MESHCOLORS_REQUIRE_GPU=1` the binary fails when any backend is unavailable, so that a
//! CI machine that lost its driver cannot pass by running fewer backends.
//!
//! # Current state
//! Backends: `cpu` (`meshcolors-cpu`'s exact sampler: parallel, sequential, and the gold
//! reference rounded to `f32`), `cpu-raster` (a CPU renderer, the test of the render
//! comparison), the `cpu-texunit*` texture-unit models of the hardware path, and, behind their
//! features, `wgpu`/`wgpu-render` and `vulkan`/`vulkan-render`. The gold reference is
//! `meshcolors-cpu` in `f64`, checked bit for bit against `meshcolors::filter::sample_f64`.

pub mod anisotropic;
pub mod backends;
pub mod bake_report;
pub mod cpu_texture_unit;
pub mod diff;
pub mod expected;
pub mod fuzzing;
#[cfg(any(feature = "wgpu", feature = "vulkan"))]
mod gpu_backend;
#[cfg(any(feature = "wgpu", feature = "vulkan"))]
mod gpu_tolerance;
pub mod model_reference;
pub mod obj;
pub mod output;
pub mod plot;
pub mod raster_split;
/// The CPU rasterizer, now in `meshcolors-cpu` (re-exported so the suite's paths stay).
pub use meshcolors_cpu::raster;
pub mod report;
mod runner;
pub mod scene;
pub mod selftest;
pub mod tolerance;
#[cfg(feature = "vulkan")]
pub mod vulkan_backend;
#[cfg(feature = "wgpu")]
pub mod wgpu_backend;

pub use meshcolors_cpu::Camera;
pub use runner::{
    Report, Required, RunImages, RunKind, RunOptions, RunRecord, SceneSummary, Skipped,
    Unavailable, expect_adapter, required_backends, run,
};
pub use scene::{Mesh, Scene};
pub use tolerance::{AppliedTolerance, NamedTolerance, Tolerance, ToleranceOverride};

use std::path::PathBuf;

/// What can stop the suite itself (as opposed to a backend failing a run).
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    /// A typed error of the core or of scene construction (unknown scene or backend name,
    /// the gold reference rejecting a query).
    #[error(transparent)]
    Core(#[from] meshcolors::Error),
    /// An OBJ file that cannot be read, parsed or turned into a scene; the error names the
    /// file, the line and the element.
    #[error(transparent)]
    Obj(#[from] obj::ObjError),
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A bake of the bake report failed ([`bake_report`]).
    #[error(transparent)]
    Bake(#[from] meshcolors_asset::bake::BakeError),
    /// An export of the bake report's round trip failed ([`bake_report::RoundTrip`]).
    #[error(transparent)]
    Export(#[from] meshcolors_asset::export::ExportError),
    /// A PNG could not be encoded or written.
    #[error("{}: {message}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}
