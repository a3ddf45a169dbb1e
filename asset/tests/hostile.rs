//! Hostile assets, as a stranger's download would be: references outside the asset's folder,
//! devices and FIFOs, offsets near 2^64, images that claim billions of texels. Every one is a
//! typed error naming the reference and the rule (or the field), never a panic, a hang or a
//! read outside the folder; and the policy's widening lets through exactly what it names.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use meshcolors::Limits;
use meshcolors::file::TargetKind;
use meshcolors_asset::import::{self, AccessRule, FileAccess, ImportError, ImportErrorKind, gltf};
use meshcolors_asset::{Asset, ImportOptions};
use meshcolors_test_support::hostile::{triangle_bin, triangle_gltf};

/// A fresh folder for files of test `name`.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("hostile")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `model.gltf` (and `tri.bin`) into `d` and imports it.
fn import_gltf(d: &Path, text: &str, options: &ImportOptions) -> Result<Asset, ImportError> {
    std::fs::write(d.join("tri.bin"), triangle_bin()).unwrap();
    std::fs::write(d.join("model.gltf"), text).unwrap();
    import::load(&d.join("model.gltf"), options)
}

/// The refusal of `r`: its rule, after checking the message names the reference.
fn refusal(r: Result<Asset, ImportError>, reference: &str) -> AccessRule {
    let e = r.expect_err("a hostile reference was accepted");
    let ImportErrorKind::Access(a) = &e.kind else {
        panic!("{reference}: not an access refusal: {e}");
    };
    let shown = e.to_string();
    assert!(shown.contains(&format!("{reference:?}")), "{shown}");
    assert!(shown.contains("refused"), "{shown}");
    a.rule.clone()
}

/// Runs `f` on a thread and fails if it takes longer than `secs` (a FIFO opened for reading
/// blocks until a writer comes: without the policy, such a test would hang, not fail).
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs))
        .expect("the import hung (a FIFO or device read?)")
}

#[test]
fn buffer_and_image_uris_outside_the_folder_are_refused() {
    let d = dir("uris");
    let o = ImportOptions::default();
    // The good case: the same document with its own buffer imports.
    let a = import_gltf(&d, &triangle_gltf("tri.bin", None), &o).unwrap();
    assert_eq!(a.faces.len(), 1);
    for (uri, rule) in [
        ("/etc/passwd", AccessRule::Absolute),
        ("/proc/self/environ", AccessRule::Absolute),
        ("../../../../etc/passwd", AccessRule::Outside),
        ("..%2F..%2F..%2F..%2Fetc%2Fpasswd", AccessRule::Outside),
        ("sub/../../tri.bin", AccessRule::Outside),
    ] {
        let shown = uri.replace("%2F", "/");
        let got = refusal(import_gltf(&d, &triangle_gltf(uri, None), &o), &shown);
        assert_eq!(got, rule, "{uri}");
    }
    for uri in ["file:///etc/passwd", "http://example.com/tri.bin"] {
        let got = refusal(import_gltf(&d, &triangle_gltf(uri, None), &o), uri);
        assert!(matches!(got, AccessRule::Scheme(_)), "{uri}: {got:?}");
    }
    // A symlink inside the folder that points outside it: refused once resolved, and the
    // message names where it led.
    let outside = dir("uris-outside");
    std::fs::write(outside.join("tri.bin"), triangle_bin()).unwrap();
    std::os::unix::fs::symlink(outside.join("tri.bin"), d.join("link.bin")).unwrap();
    let e = import_gltf(&d, &triangle_gltf("link.bin", None), &o).unwrap_err();
    assert!(e.to_string().contains("uris-outside"), "{e}");
    assert_eq!(refusal(Err(e), "link.bin"), AccessRule::Outside);
    // Images: the geometry is fine, the image URI is not; an error, not a note.
    for uri in ["/etc/passwd", "../uris-outside/tri.bin"] {
        let text = triangle_gltf("tri.bin", Some(uri));
        let r = import_gltf(&d, &text, &o);
        refusal(r, uri);
    }
}

#[test]
fn mtllib_and_map_kd_outside_the_folder_are_refused() {
    let d = dir("mtl");
    let outside = dir("mtl-outside");
    std::fs::write(outside.join("x.mtl"), "newmtl m\nKd 1 0 0\n").unwrap();
    let write_obj = |mtllib: &str| {
        let p = d.join("m.obj");
        std::fs::write(
            &p,
            format!("mtllib {mtllib}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n"),
        )
        .unwrap();
        p
    };
    let o = ImportOptions::default();
    for (lib, rule) in [
        ("/etc/passwd", AccessRule::Absolute),
        ("../mtl-outside/x.mtl", AccessRule::Outside),
    ] {
        let e = import::load(&write_obj(lib), &o).unwrap_err();
        assert_eq!(e.line(), Some(1), "{e}");
        assert_eq!(refusal(Err(e), lib), rule);
    }
    // map_Kd, absolute or climbing out, in an MTL inside the folder.
    for map in ["/etc/passwd", "../mtl-outside/x.mtl", "../../../etc/passwd"] {
        std::fs::write(d.join("in.mtl"), format!("newmtl m\nmap_Kd {map}\n")).unwrap();
        let e = import::load(&write_obj("in.mtl"), &o).unwrap_err();
        assert!(e.file.ends_with("in.mtl"), "{e}");
        refusal(Err(e), map);
    }
    // A missing texture inside the folder stays a note (the material keeps its Kd).
    std::fs::write(d.join("in.mtl"), "newmtl m\nKd 1 0 0\nmap_Kd none.png\n").unwrap();
    let a = import::load(&write_obj("in.mtl"), &o).unwrap();
    assert!(
        a.summary.notes.iter().any(|n| n.contains("none.png")),
        "{:?}",
        a.summary.notes
    );
}

#[test]
fn an_allowed_root_widens_the_policy_to_exactly_that_root() {
    let d = dir("widen");
    let shared = dir("widen-shared");
    std::fs::write(shared.join("tri.bin"), triangle_bin()).unwrap();
    let text = triangle_gltf("../widen-shared/tri.bin", None);
    // Refused by default...
    let r = import_gltf(&d, &text, &ImportOptions::default());
    assert_eq!(refusal(r, "../widen-shared/tri.bin"), AccessRule::Outside);
    // ...read once the root is allowed, by a relative or an absolute reference.
    let widened = ImportOptions {
        access: FileAccess::asset_folder_only().allow(&shared),
        ..ImportOptions::default()
    };
    assert_eq!(import_gltf(&d, &text, &widened).unwrap().faces.len(), 1);
    let absolute = triangle_gltf(shared.join("tri.bin").to_str().unwrap(), None);
    assert_eq!(import_gltf(&d, &absolute, &widened).unwrap().faces.len(), 1);
    // The widening is that root only: /etc stays out, climbing or absolute.
    let r = import_gltf(&d, &triangle_gltf("/etc/passwd", None), &widened);
    assert_eq!(refusal(r, "/etc/passwd"), AccessRule::Absolute);
    let r = import_gltf(
        &d,
        &triangle_gltf("../../../../../etc/passwd", None),
        &widened,
    );
    assert_eq!(refusal(r, "../../../../../etc/passwd"), AccessRule::Outside);
    // A reference out of every allowed folder is refused whether or not its target exists:
    // the refusal tells nothing about what is outside.
    for o in [&ImportOptions::default(), &widened] {
        let r = import_gltf(&d, &triangle_gltf("../no-such-folder/x.bin", None), o);
        assert_eq!(refusal(r, "../no-such-folder/x.bin"), AccessRule::Outside);
    }
    // An allowed root that does not exist is a bad option.
    let bad = ImportOptions {
        access: FileAccess::default().allow(d.join("no-such-folder")),
        ..ImportOptions::default()
    };
    let e = import_gltf(&d, &triangle_gltf("tri.bin", None), &bad).unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::BadOption(_)), "{e}");
}

#[test]
fn devices_fifos_and_folders_are_refused_without_being_read() {
    let d = dir("devices");
    // With /dev allowed, a symlink to /dev/zero resolves inside an allowed root: refused as a
    // character device, not read until memory runs out.
    let dev = ImportOptions {
        access: FileAccess::default().allow("/dev"),
        ..ImportOptions::default()
    };
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.bin")).unwrap();
    let r = import_gltf(&d, &triangle_gltf("zero.bin", None), &dev);
    assert_eq!(
        refusal(r, "zero.bin"),
        AccessRule::NotRegular(TargetKind::CharDevice)
    );
    // Without it, the same symlink leads outside the folder.
    let r = import_gltf(
        &d,
        &triangle_gltf("zero.bin", None),
        &ImportOptions::default(),
    );
    assert_eq!(refusal(r, "zero.bin"), AccessRule::Outside);
    // A folder named as a buffer.
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let r = import_gltf(&d, &triangle_gltf("sub", None), &ImportOptions::default());
    assert_eq!(
        refusal(r, "sub"),
        AccessRule::NotRegular(TargetKind::Directory)
    );
    // A FIFO named in mtllib: refused at once (opening it would block for a writer).
    let fifo = d.join("pipe.mtl");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    std::fs::write(
        d.join("m.obj"),
        "mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let obj = d.join("m.obj");
    let r = within(10, move || import::load(&obj, &ImportOptions::default()));
    assert_eq!(
        refusal(r, "pipe.mtl"),
        AccessRule::NotRegular(TargetKind::Fifo)
    );
    // The file the import starts on: an OBJ that is a symlink to /dev/zero.
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    let zero = d.join("zero.obj");
    let r = within(10, move || import::load(&zero, &ImportOptions::default()));
    let rule = refusal(r, &d.join("zero.obj").display().to_string());
    assert_eq!(rule, AccessRule::NotRegular(TargetKind::CharDevice));
}

#[test]
fn reads_are_capped_by_the_bytes_read_and_a_repeated_mtllib_is_read_once() {
    let d = dir("caps");
    std::fs::write(d.join("tri.bin"), triangle_bin()).unwrap();
    std::fs::write(d.join("model.gltf"), triangle_gltf("tri.bin", None)).unwrap();
    // A limit below the glTF's own size: the cap refuses it (a Limit error, not a read).
    let size = std::fs::metadata(d.join("model.gltf")).unwrap().len();
    let tight = ImportOptions {
        limits: Limits {
            max_bytes: size - 1,
        },
        ..ImportOptions::default()
    };
    let e = import::load(&d.join("model.gltf"), &tight).unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Limit(_)), "{e}");
    let fits = ImportOptions {
        limits: Limits { max_bytes: size },
        ..ImportOptions::default()
    };
    assert!(import::load(&d.join("model.gltf"), &fits).is_ok());
    // `mtllib big.mtl` 20 000 times (and under another spelling): parsed once.
    std::fs::write(d.join("big.mtl"), "newmtl m\nKd 0.5 0.25 1\n".repeat(2000)).unwrap();
    let mut obj = "mtllib big.mtl\nmtllib ./big.mtl\n".repeat(10_000);
    obj.push_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
    std::fs::write(d.join("m.obj"), obj).unwrap();
    let a = import::load(&d.join("m.obj"), &ImportOptions::default()).unwrap();
    assert_eq!(a.materials.len(), 1);
    assert!(
        a.summary
            .notes
            .iter()
            .any(|n| n.contains("19999 mtllib references to libraries already read")),
        "{:?}",
        a.summary.notes
    );
}

/// The triangle document with its buffer as a data URI (44 bytes), and a sparse accessor 0
/// (one substitution: index 0 of view 1, the value of vertex 0 from view 0, so it changes
/// nothing) so that the sparse fields are reached too.
fn embedded_triangle() -> serde_json::Value {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in triangle_bin().chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            s.push(if k <= c.len() {
                char::from(A[(n >> (18 - 6 * k)) as usize & 63])
            } else {
                '='
            });
        }
    }
    let text = triangle_gltf(&format!("data:application/octet-stream;base64,{s}"), None);
    let mut root: serde_json::Value = serde_json::from_str(&text).unwrap();
    root["accessors"][0]["sparse"] = serde_json::json!({
        "count": 1,
        "indices": {"bufferView": 1, "componentType": 5123},
        "values": {"bufferView": 0}
    });
    root
}

/// [`embedded_triangle`] with the field at JSON `pointer` set to the literal `value` (added
/// when absent), as text.
fn with_field(pointer: &str, value: &str) -> String {
    let mut root = embedded_triangle();
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let literal: serde_json::Value = serde_json::from_str(value).unwrap();
    root.pointer_mut(parent).unwrap()[key] = literal;
    root.to_string()
}

#[test]
fn every_offset_length_stride_and_count_field_at_the_extremes_is_a_typed_error() {
    const HUGE: [&str; 5] = [
        "4294967295",
        "4294967296",
        "18446744073709551615",
        "18446744073709551600",
        "9223372036854775807",
    ];
    let fields = [
        "/bufferViews/0/byteOffset",
        "/bufferViews/0/byteLength",
        "/bufferViews/1/byteOffset",
        "/bufferViews/1/byteLength",
        "/bufferViews/0/byteStride",
        "/accessors/0/byteOffset",
        "/accessors/0/count",
        "/accessors/1/byteOffset",
        "/accessors/1/count",
        "/accessors/0/sparse/count",
        "/accessors/0/sparse/indices/byteOffset",
        "/accessors/0/sparse/indices/bufferView",
        "/accessors/0/sparse/values/byteOffset",
        "/buffers/0/byteLength",
        "/meshes/0/primitives/0/indices",
    ];
    let o = ImportOptions::default();
    // The base document imports (the sparse substitution changes nothing).
    let base = gltf::parse(
        "t.gltf",
        embedded_triangle().to_string().as_bytes(),
        None,
        &o,
    );
    assert_eq!(base.unwrap().faces.len(), 1);
    let mut refused = 0;
    for field in fields {
        for value in ["0", "1", "3", "7"].iter().chain(HUGE.iter()) {
            let text = with_field(field, value);
            let r = gltf::parse("t.gltf", text.as_bytes(), None, &o);
            match (r, HUGE.contains(value)) {
                (Err(e), _) => {
                    // Typed, and about the document: never a limit hit by allocating first.
                    assert!(
                        matches!(
                            e.kind,
                            ImportErrorKind::Gltf(_)
                                | ImportErrorKind::BadAccessor(_)
                                | ImportErrorKind::Resource { .. }
                                | ImportErrorKind::VertexIndexOutOfRange { .. }
                                | ImportErrorKind::NoFaces
                                | ImportErrorKind::AllDegenerate { .. }
                        ),
                        "{field} = {value}: {e}"
                    );
                    refused += 1;
                }
                (Ok(a), false) => assert!(!a.faces.is_empty()),
                (Ok(_), true) => panic!("{field} = {value} imported"),
            }
        }
    }
    assert!(refused >= fields.len() * HUGE.len());
    // The three reported panics (unchecked u64 adds), by what their errors name.
    let cases = [
        (
            "/bufferViews/0/byteOffset",
            "18446744073709551600",
            "byteOffset",
        ),
        ("/accessors/0/byteOffset", "18446744073709551615", "need"),
        (
            "/accessors/0/sparse/indices/byteOffset",
            "18446744073709551600",
            "sparse indices",
        ),
    ];
    for (field, value, says) in cases {
        let e = gltf::parse("t.gltf", with_field(field, value).as_bytes(), None, &o).unwrap_err();
        assert!(
            matches!(e.kind, ImportErrorKind::BadAccessor(_)),
            "{field}: {e}"
        );
        assert!(e.to_string().contains(says), "{field}: {e}");
    }
    let mut root = embedded_triangle();
    // A count without a buffer view (zeros but for the sparse elements) larger than the file
    // describes.
    root["accessors"][0] = serde_json::json!({
        "componentType": 5126, "count": 1u64 << 40, "type": "VEC3",
        "sparse": {
            "count": 1,
            "indices": {"bufferView": 1, "componentType": 5123},
            "values": {"bufferView": 0}
        }
    });
    let e = gltf::parse("t.gltf", root.to_string().as_bytes(), None, &o).unwrap_err();
    assert!(
        matches!(e.kind, ImportErrorKind::BadAccessor(_))
            && e.to_string().contains("without a bufferView"),
        "{e}"
    );
}

/// `json` as a GLB of one JSON chunk, its header claiming `claimed` bytes (`None`: the truth).
fn glb(json: &str, claimed: Option<u32>) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len();
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend(claimed.unwrap_or(total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out
}

#[test]
fn glb_framing_and_gltf_1_are_typed_errors() {
    let o = ImportOptions::default();
    let text = embedded_triangle().to_string();
    let good = glb(&text, None);
    assert!(gltf::parse("t.glb", &good, None, &o).is_ok());
    let n = good.len() as u32;
    for claimed in [0, 11, 12, 13, 20, n - 1, n + 1, u32::MAX] {
        let e = gltf::parse("t.glb", &glb(&text, Some(claimed)), None, &o).unwrap_err();
        assert!(matches!(e.kind, ImportErrorKind::Gltf(_)), "{claimed}: {e}");
        assert!(
            e.to_string().contains("GLB header claims"),
            "{claimed}: {e}"
        );
    }
    // The JSON chunk's length at every value but the true one: past the file, short of it
    // (the rest is no whole chunk header), zero.
    let true_len = u32::from_le_bytes([good[12], good[13], good[14], good[15]]);
    for len in [
        0,
        1,
        3,
        7,
        true_len - 4,
        true_len + 1,
        n,
        u32::MAX - 7,
        u32::MAX,
    ] {
        let mut bad = good.clone();
        bad[12..16].copy_from_slice(&len.to_le_bytes());
        let e = gltf::parse("t.glb", &bad, None, &o).unwrap_err();
        assert!(matches!(e.kind, ImportErrorKind::Gltf(_)), "{len}: {e}");
    }
    // A first chunk that is not JSON.
    let mut bin_first = good.clone();
    bin_first[16..20].copy_from_slice(b"BIN\0");
    let e = gltf::parse("t.glb", &bin_first, None, &o).unwrap_err();
    assert!(e.to_string().contains("not JSON"), "{e}");
    // glTF 1.0, JSON and binary.
    let v1 = r#"{"asset":{"version":"1.0"},"meshes":{"m":{"primitives":[]}}}"#;
    let e = gltf::parse("old.gltf", v1.as_bytes(), None, &o).unwrap_err();
    assert_eq!(e.kind, ImportErrorKind::GltfVersion("1.0".into()));
    assert!(e.to_string().contains("glTF 1.0 is not supported"), "{e}");
    let mut b1 = glb(v1, None);
    b1[4..8].copy_from_slice(&1u32.to_le_bytes());
    let e = gltf::parse("old.glb", &b1, None, &o).unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::GltfVersion(_)), "{e}");
}

/// A valid 1x1 PNG with its IHDR patched to claim `w` x `h` (CRC recomputed).
fn png_claiming(w: u32, h: u32) -> Vec<u8> {
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 0, 0, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    // Signature (8), IHDR length (4), "IHDR" (4) at 12, width at 16, height at 20, CRC at 29.
    png[16..20].copy_from_slice(&w.to_be_bytes());
    png[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = meshcolors::file::crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

/// A valid 8x8 baseline JPEG with its SOF0 patched to claim `w` x `h`.
fn jpeg_claiming(w: u16, h: u16) -> Vec<u8> {
    let mut jpg = Vec::new();
    image::RgbImage::from_pixel(8, 8, image::Rgb([0, 128, 255]))
        .write_to(
            &mut std::io::Cursor::new(&mut jpg),
            image::ImageFormat::Jpeg,
        )
        .unwrap();
    let sof = jpg
        .windows(2)
        .position(|m| m == [0xFF, 0xC0])
        .expect("a baseline JPEG has SOF0");
    // FFC0, length (2), precision (1), height (2), width (2).
    jpg[sof + 5..sof + 7].copy_from_slice(&h.to_be_bytes());
    jpg[sof + 7..sof + 9].copy_from_slice(&w.to_be_bytes());
    jpg
}

#[test]
fn images_that_claim_too_many_texels_are_refused_before_decoding() {
    let d = dir("images");
    let o = ImportOptions::default();
    let huge_png = png_claiming(40_000, 40_000);
    assert!(huge_png.len() < 100, "{} bytes", huge_png.len());
    for (name, bytes) in [
        ("huge.png", huge_png),
        ("huge.jpg", jpeg_claiming(65_000, 65_000)),
    ] {
        std::fs::write(d.join(name), &bytes).unwrap();
        // Through a glTF image URI.
        let text = triangle_gltf("tri.bin", Some(name));
        let e = import_gltf(&d, &text, &o).unwrap_err();
        let ImportErrorKind::Limit(meshcolors::Error::TooLarge { size, limit, .. }) = e.kind else {
            panic!("{name}: {e}");
        };
        assert!(
            size > limit && limit == ImportOptions::DEFAULT_MAX_IMAGE_TEXELS,
            "{name}"
        );
        assert!(e.to_string().contains(name), "{e}");
        // Through an MTL map_Kd.
        std::fs::write(d.join("in.mtl"), format!("newmtl m\nmap_Kd {name}\n")).unwrap();
        std::fs::write(
            d.join("m.obj"),
            "mtllib in.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n",
        )
        .unwrap();
        let e = import::load(&d.join("m.obj"), &o).unwrap_err();
        assert!(matches!(e.kind, ImportErrorKind::Limit(_)), "{name}: {e}");
    }
    // The limit is the option: 64 texels pass at 64 and fail at 63, on the header's claim.
    std::fs::write(d.join("small.png"), png_claiming(8, 8)).unwrap();
    let text = triangle_gltf("tri.bin", Some("small.png"));
    let at = |max_image_texels| ImportOptions {
        max_image_texels,
        ..ImportOptions::default()
    };
    let e = import_gltf(&d, &text, &at(63)).unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Limit(_)), "{e}");
    // At 64 the claim passes; the patched PNG has one texel of data, so it is a corrupt
    // image: a note, and the material keeps its factor.
    let a = import_gltf(&d, &text, &at(64)).unwrap();
    assert!(a.images.is_empty());
    assert!(
        a.summary.notes.iter().any(|n| n.contains("small.png")),
        "{:?}",
        a.summary.notes
    );
    // A real image under the limit decodes.
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(4, 2, image::Rgba([1, 2, 3, 4]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    std::fs::write(d.join("small.png"), png).unwrap();
    let a = import_gltf(&d, &text, &at(8)).unwrap();
    assert_eq!((a.images[0].width, a.images[0].height), (4, 2));
}

#[test]
fn instancing_a_mesh_past_the_limits_is_refused_before_reading_it() {
    // One triangle instanced by many nodes: each node is a dozen bytes of JSON, each instance
    // 12 bytes of faces and 36 of positions in the asset. Under a 64 KiB limit, 64 instances
    // import; 6000 (72 KB of faces) are refused from the counts alone, before a primitive is
    // read, with the error naming the instances (not an array that grew to the limit).
    let nodes = |n: usize| {
        let mut root = embedded_triangle();
        root["accessors"][0]
            .as_object_mut()
            .unwrap()
            .remove("sparse");
        root["nodes"] = (0..n).map(|_| serde_json::json!({"mesh": 0})).collect();
        root["scenes"][0]["nodes"] = (0..n).collect();
        root.to_string()
    };
    let o = ImportOptions {
        limits: Limits { max_bytes: 1 << 16 },
        ..ImportOptions::default()
    };
    let a = gltf::parse("t.gltf", nodes(64).as_bytes(), None, &o).unwrap();
    assert_eq!(a.faces.len(), 64);
    let e = gltf::parse("t.gltf", nodes(6000).as_bytes(), None, &o).unwrap_err();
    let ImportErrorKind::Limit(meshcolors::Error::TooLarge { what, size, .. }) = e.kind else {
        panic!("{e}");
    };
    assert!(what.contains("every mesh instance"), "{what}");
    assert_eq!(size, 6000 * 12, "{what}");
}
