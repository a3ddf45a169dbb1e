use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshcolors-conformance"))
}

#[test]
fn self_test_exits_zero_and_a_failing_run_exits_non_zero() {
    let dir = crate::tmp_dir("cli");
    let out = bin()
        .args([
            "--self-test",
            "--quiet",
            "--scene",
            "icosphere-mixed",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("self-test passed"));
    assert!(
        stdout.contains("broken-shift: 3 of 3 runs failed (caught)"),
        "{stdout}"
    );
    assert!(dir.join("results.json").is_file() && dir.join("index.html").is_file());
}

#[test]
fn a_normal_run_passes_and_prints_the_table() {
    let dir = crate::tmp_dir("cli-run");
    let out = bin()
        .args(["--scene", "triangle-r1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(stdout.starts_with("scene "));
    // 3 filters on cpu and cpu-raster, and on every other backend available here (the
    // cpu-texunit configurations, GPU backends where an adapter exists).
    let last = stdout
        .lines()
        .rev()
        .find(|l| l.contains(" runs, "))
        .unwrap();
    let n: usize = last.split(' ').next().unwrap().parse().unwrap();
    assert!(n >= 6, "{stdout}");
    assert_eq!(last, format!("{n} runs, {n} passed, 0 failed"), "{stdout}");
    // Progress goes to stderr.
    assert!(stderr.contains(&format!("[{n}/{n}]")), "{stderr}");
}

fn stderr_of(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_arguments_and_bad_files_exit_2_with_a_message() {
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    let (code, _, err) = stderr_of(&[os("--scene"), os("nosuch")]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("no scene named \"nosuch\"; scenes: triangle-r1, "),
        "{err}"
    );
    let (code, _, err) = stderr_of(&[os("--backend"), os("nosuch")]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("no backend named \"nosuch\"; backends: cpu, "),
        "{err}"
    );
    let dir = crate::tmp_dir("cli-obj");
    let bad = dir.join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    let (code, _, err) = stderr_of(&[os("--obj"), bad.as_os_str()]);
    assert_eq!(code, Some(2));
    // The file, the line and the element.
    let want = format!(
        "error: {}:2: face 1 references vertex 2, but 1 vertices are defined before it",
        bad.display()
    );
    assert!(err.contains(&want), "{err}");
    let (code, _, err) = stderr_of(&[os("--obj"), bad.as_os_str(), os("--resolution"), os("3")]);
    assert_eq!(code, Some(2));
    assert!(err.contains("invalid resolution 3"), "{err}");
}

/// Finding 10 of issue 8: a `--scene` that names nothing is rejected before any work (here:
/// before the OBJ, which does not exist, is read), and `--resolution` without `--obj` is an
/// error, not ignored.
#[test]
fn names_are_checked_before_any_work_and_resolution_needs_obj() {
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    let (code, _, err) = stderr_of(&[
        os("--obj"),
        os("/nonexistent/bunny.obj"),
        os("--scene"),
        os("bunny"),
    ]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("--scene \"bunny\" with --obj: the OBJ's scene is \"obj-bunny\""),
        "{err}"
    );
    assert!(!err.contains("cannot read"), "{err}");
    let (code, _, err) = stderr_of(&[
        os("--obj"),
        os("/nonexistent/bunny.obj"),
        os("--backend"),
        os("nosuch"),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no backend named"), "{err}");
    let (code, _, err) = stderr_of(&[
        os("--resolution"),
        os("16"),
        os("--scene"),
        os("triangle-r1"),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--obj"), "{err}");
}

/// Findings 9 and 10 of issue 8 through the binary: an OBJ at +-3e38 runs and passes (it
/// said "color of face 0 is not finite"); an OBJ whose only triangle is degenerate fails with
/// "nothing compared" (it said "passed", exit 0).
#[test]
fn hostile_objs_run_or_fail_with_the_reason() {
    let dir = crate::tmp_dir("cli-hostile");
    let huge = dir.join("huge.obj");
    std::fs::write(
        &huge,
        "v -3e38 -3e38 0\nv 3e38 -3e38 0\nv 0 3e38 1e38\nf 1 2 3\n",
    )
    .unwrap();
    let out = bin()
        .arg("--obj")
        .arg(&huge)
        .args(["--backend", "cpu", "-q", "--out"])
        .arg(dir.join("huge"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("9 runs, 9 passed, 0 failed"), "{stdout}");
    let line = dir.join("line.obj");
    std::fs::write(&line, "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n").unwrap();
    let out = bin()
        .arg("--obj")
        .arg(&line)
        .args(["--backend", "cpu", "-q", "--out"])
        .arg(dir.join("line"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("FAIL (nothing compared)"), "{stdout}");
    assert!(
        stdout
            .contains("nothing compared: obj-line cpu sample exact f32 nearest: 0 pixels compared"),
        "{stdout}"
    );
    assert!(stdout.contains("9 runs, 0 passed, 9 failed"), "{stdout}");
    let json = std::fs::read_to_string(dir.join("line/results.json")).unwrap();
    assert!(
        json.contains("\"nothing_compared\": \"0 pixels compared"),
        "{json}"
    );
}

#[test]
fn list_names_every_scene_and_backend() {
    let out = bin().arg("--list").output().unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for name in meshcolors_conformance::scene::CANONICAL {
        assert!(s.contains(name), "{s}");
    }
    for e in meshcolors_conformance::backends::registry() {
        assert!(s.contains(&format!("  {}: ", e.name())), "{s}");
    }
}
