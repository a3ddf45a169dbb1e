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

#[test]
fn gltf_import_regressions_hold() {
    replay("gltf_import", fuzzing::gltf_import);
}

#[test]
fn image_import_regressions_hold() {
    replay("image_import", fuzzing::image_import);
}

/// The framing of `gltf_import` inputs: written and read back; a chunk cut short by the end
/// of the input is what remains, and the main file is then empty.
#[test]
fn gltf_import_framing_round_trips() {
    let case = fuzzing::GltfCase {
        glb: true,
        buffer: Some(vec![1, 2, 3]),
        image: Some(b"png".to_vec()),
        jpeg_name: false,
        main: b"glTF...".to_vec(),
    };
    let bytes = case.encode();
    assert_eq!(&bytes[..5], &[0b0111, 3, 0, 0, 0]);
    assert_eq!(fuzzing::GltfCase::decode(&bytes), Some(case));
    let cut = fuzzing::GltfCase::decode(&[0b0110, 9, 0, 0, 0, 7, 7]).unwrap();
    assert_eq!(cut.buffer.as_deref(), Some(&[7u8, 7][..]));
    assert_eq!(cut.image.as_deref(), Some(&[][..]));
    assert!(cut.main.is_empty() && !cut.glb && cut.main_name() == "model.gltf");
    assert_eq!(fuzzing::GltfCase::decode(&[]), None);
    let plain = fuzzing::GltfCase::decode(b"\x00{}").unwrap();
    assert_eq!(
        (plain.buffer, plain.image, plain.main),
        (None, None, b"{}".to_vec())
    );
}

/// What `gltf_import` counts as a URI naming a file outside the scratch folder.
#[test]
#[cfg(unix)]
fn escapes_tells_paths_outside_the_folder() {
    let dir = std::env::temp_dir().canonicalize().unwrap();
    let inside = dir.join("meshcolors-escapes-test");
    std::fs::create_dir_all(&inside).unwrap();
    std::fs::write(inside.join("buffer.bin"), b"x").unwrap();
    for uri in [
        "/",
        "..",
        "../../../../../../../../..",
        "..%2F..%2F..%2F..%2F..%2F..%2F..%2F..",
        "file:///",
        "%2F",
        "..\\..",
    ] {
        assert!(fuzzing::escapes(&inside, uri), "{uri}");
    }
    for uri in [
        "buffer.bin",
        "./buffer.bin",
        "missing.bin",
        "../meshcolors-escapes-test/buffer.bin",
        "data:application/octet-stream;base64,AAAA",
        "",
    ] {
        assert!(!fuzzing::escapes(&inside, uri), "{uri}");
    }
    std::fs::remove_dir_all(&inside).unwrap();
}
