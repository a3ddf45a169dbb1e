//! Hostile assets through the `meshcolors` binary: a glTF whose buffer names a file outside
//! its folder is refused with exit 1, one line naming the file, the reference and the rule,
//! and nothing is written; `--allow-read DIR` lets exactly DIR in.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use meshcolors_test_support::hostile::{triangle_bin, triangle_gltf};

/// A fresh directory for one test.
fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("meshcolors-cli-hostile")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_meshcolors"))
        .args(args)
        .output()
        .expect("the binary runs");
    eprintln!(
        "$ meshcolors {}\n[exit {:?}]\n{}",
        args.join(" "),
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn a_reference_outside_the_folder_exits_1_naming_it_and_allow_read_widens() {
    let d = dir("outside");
    let shared = dir("outside-shared");
    std::fs::write(shared.join("tri.bin"), triangle_bin()).unwrap();
    let out = d.join("out.meshcolors");
    for (name, uri, rule) in [
        ("abs.gltf", "/etc/passwd", "an absolute path"),
        (
            "up.gltf",
            "..%2F..%2F..%2F..%2Fetc%2Fpasswd",
            "outside the folders",
        ),
        (
            "shared.gltf",
            "../outside-shared/tri.bin",
            "outside the folders",
        ),
    ] {
        std::fs::write(d.join(name), triangle_gltf(uri, None)).unwrap();
        let o = run(&[
            "-q",
            "bake",
            d.join(name).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains(name) && e.contains("buffer URI") && e.contains(rule),
            "{e}"
        );
        assert!(e.contains("--allow-read"), "{e}");
        assert!(!out.exists(), "{name}: an output was written");
    }
    // The shared folder, allowed: the same file bakes.
    let o = run(&[
        "-q",
        "bake",
        d.join("shared.gltf").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--resolution",
        "2",
        "--allow-read",
        shared.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.exists());
    // Allowing the shared folder does not let /etc in.
    let o = run(&[
        "-q",
        "bake",
        d.join("abs.gltf").to_str().unwrap(),
        "-o",
        d.join("abs.meshcolors").to_str().unwrap(),
        "--allow-read",
        shared.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    // An OBJ that is a symlink to /dev/zero is refused, not read until memory runs out.
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    let o = run(&[
        "-q",
        "bake",
        d.join("zero.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a character device"));
}

#[test]
fn import_notes_escape_the_control_characters_a_file_holds() {
    let d = dir("notes");
    // A file name with ESC and a bell (the summary names the file), and a material name with
    // them (the note that no library defines it names it).
    let obj = d.join("e\u{1b}[2J\u{7}.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl \u{1b}[2J\u{7}x\nf 1 2 3\n",
    )
    .unwrap();
    let out = d.join("m.meshcolors");
    let o = run(&[
        "bake",
        obj.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--resolution",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(e.contains(r"e\x1b[2J\x07.obj"), "{e}");
    assert!(e.contains("no material of that name"), "{e}");
    assert!(
        !o.stderr.contains(&0x1b) && !o.stderr.contains(&0x07),
        "{e:?}"
    );
}
