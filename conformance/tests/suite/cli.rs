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

#[test]
fn bad_arguments_and_bad_files_exit_2_with_a_message() {
    let out = bin().args(["--scene", "nosuch"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no scene named"));
    let dir = crate::tmp_dir("cli-obj");
    let bad = dir.join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    let out = bin().arg("--obj").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("malformed input"));
    let out = bin()
        .arg("--obj")
        .arg(&bad)
        .args(["--resolution", "3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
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
