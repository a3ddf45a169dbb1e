//! The conformance crate's own tests: one binary, one module per topic.

mod anisotropic;
mod bake_report;
mod cli;
mod cpu;
mod diff;
mod expected;
mod fuzz_regressions;
mod hardware_bounds;
mod lod;
mod nothing_compared;
mod obj;
mod plot;
mod raster;
mod raster_split;
mod registry;
mod results;
mod selftest;

use std::path::PathBuf;

/// A fresh folder under Cargo's per-target temporary folder.
pub(crate) fn tmp_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create a temporary folder");
    d
}
