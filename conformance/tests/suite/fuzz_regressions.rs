//! Replays every input kept in `fuzz/regressions/<target>/` through the harness its cargo-fuzz
//! target runs (`meshcolors_conformance::fuzzing`), so that an input that once crashed stays a
//! test on a stable toolchain. A harness panics only on a broken contract; each input is run
//! on its own, and every failing one is named.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use meshcolors_conformance::fuzzing;

fn replay(target: &str, harness: fn(&[u8])) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/regressions")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != "README.md"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no inputs in {}", dir.display());
    let mut failed = Vec::new();
    for f in &files {
        let data = std::fs::read(f).unwrap();
        if let Err(e) = catch_unwind(AssertUnwindSafe(|| harness(&data))) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failed.push(format!("{}: {msg}", f.display()));
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} inputs fail:\n{}",
        failed.len(),
        files.len(),
        failed.join("\n")
    );
}

#[test]
fn mesh_colors_regressions_hold() {
    replay("mesh_colors", fuzzing::mesh_colors);
}

#[test]
fn obj_loader_regressions_hold() {
    replay("obj_loader", fuzzing::obj_loader);
}

#[test]
fn file_reader_regressions_hold() {
    replay("file_reader", fuzzing::file_reader);
}
