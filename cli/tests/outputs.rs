//! What `-o` accepts and what an interrupted or failing write leaves, for every command that
//! writes (`bake`, `render`, `export-texture`), run as a user (or a hostile neighbour) runs
//! them: planted links at temporary names, FIFOs, devices, links and directories as outputs, an
//! existing file's permissions, the command's own input as its output, SIGINT / SIGTERM /
//! SIGHUP during a long bake, `ulimit -f`, a full disk; and `info`'s text output of a file
//! whose section names hold control characters.
#![cfg(unix)]

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use glam::{Vec2, Vec4};
use meshcolors::file::{MAGIC, Positions, WriteOptions, crc32};
use meshcolors::{MeshColors, Resolution, Topology};

/// A fresh directory for one test.
fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("meshcolors-cli-outputs")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `meshcolors -q args...` in `cwd`, with SIGINT, SIGTERM and SIGHUP at their default action
/// (a test runner started in the background of a script may have them ignored, and the command
/// keeps a signal ignored that was ignored when it started).
fn command(cwd: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_meshcolors"));
    c.arg("-q").args(args).current_dir(cwd);
    default_signals(&mut c);
    c
}

/// Resets SIGINT, SIGTERM and SIGHUP to their default action in the child.
fn default_signals(c: &mut Command) {
    // SAFETY: only `signal`, which is async-signal-safe, runs between fork and exec.
    unsafe {
        c.pre_exec(|| {
            for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                libc::signal(s, libc::SIG_DFL);
            }
            Ok(())
        });
    }
}

/// Runs `meshcolors -q args...` in `cwd` to the end.
fn run(cwd: &Path, args: &[&str]) -> Output {
    let out = command(cwd, args).output().expect("the binary runs");
    log(args, &out);
    out
}

fn log(args: &[&str], out: &Output) {
    eprintln!(
        "$ meshcolors -q {}\n[{:?}]\n{}{}",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit 4 with one line on stderr, `meshcolors: <subject>: ...<words>...`.
fn assert_refused(o: &Output, subject: &str, words: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(4), "{e}");
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {e:?}");
    assert!(
        lines[0].starts_with(&format!("meshcolors: {subject}: ")),
        "{e:?} names {subject}"
    );
    assert!(lines[0].contains(words), "{e:?} says {words:?}");
}

/// The temporary files in `d` (`.NAME.<random>.tmp`; the old `.NAME.PID.tmp` too).
fn temps(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// Writes an OBJ cube with vertex colors (bake it with `--source vertex-colors`: no texture).
fn write_cube(d: &Path) -> PathBuf {
    let mut obj = String::new();
    for k in 0..8 {
        let c = |bit: u32| if k & bit == 0 { -1.0 } else { 1.0 };
        let t = |bit: u32| if k & bit == 0 { 0.2 } else { 0.9 };
        obj += &format!("v {} {} {} {} {} {}\n", c(1), c(2), c(4), t(1), t(2), t(4));
    }
    for [a, b, c, e] in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        obj += &format!("f {a} {b} {c}\nf {a} {c} {e}\n");
    }
    let p = d.join("cube.obj");
    std::fs::write(&p, obj).unwrap();
    p
}

/// Writes a `.meshcolors` icosphere (80 faces at R = 4) with positions and per-corner UVs.
fn write_file(path: &Path) {
    let shape = meshcolors::shapes::icosphere(1);
    let topo = Topology::from_triangles(&shape.faces, shape.vertex_count()).unwrap();
    let res = vec![Resolution::new(4).unwrap(); shape.faces.len()];
    let colors = MeshColors::from_fn(topo, &res, &shape.positions, |site| {
        let p = site.position.as_vec3();
        Vec4::new(0.5 + 0.5 * p.x, 0.5 + 0.5 * p.y, 0.25, 1.0)
    })
    .unwrap();
    let uvs: Vec<[Vec2; 3]> = (0..shape.faces.len())
        .map(|f| {
            let (x, y) = ((f % 9) as f32 / 9.0, (f / 9) as f32 / 9.0);
            let d = 1.0 / 9.0 - 0.01;
            [Vec2::new(x, y), Vec2::new(x + d, y), Vec2::new(x, y + d)]
        })
        .collect();
    let positions = Positions::F32(shape.positions);
    let options = WriteOptions {
        positions: Some(&positions),
        uvs: Some(&uvs),
        ..WriteOptions::default()
    };
    meshcolors::file::save(path, &colors, &options).unwrap();
}

/// The three writing commands in `d`, each with its output replaced by `out`: the input files
/// they read are written there first.
fn commands(d: &Path, out: &Path) -> Vec<Vec<String>> {
    let cube = write_cube(d);
    let file = d.join("sphere.meshcolors");
    write_file(&file);
    let o = s(out).to_owned();
    let v = |a: &[&str]| a.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        v(&[
            "bake",
            s(&cube),
            "--source",
            "vertex-colors",
            "--resolution",
            "4",
            "-o",
            &o,
        ]),
        v(&["render", s(&file), "--size", "32x32", "-o", &o]),
        v(&["export-texture", s(&file), "--size", "32", "-o", &o]),
    ]
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn outputs_that_are_not_regular_files_are_refused() {
    let d = dir("not-regular");
    let victim = d.join("victim");
    std::fs::write(&victim, b"precious").unwrap();
    let link = d.join("link.out");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let dangling = d.join("dangling.out");
    std::os::unix::fs::symlink(d.join("nowhere"), &dangling).unwrap();
    let fifo = d.join("fifo.out");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let sub = d.join("sub.out");
    std::fs::create_dir(&sub).unwrap();
    // A character device of the test's own (root may make one: the old writer would have
    // replaced it, harmlessly here); else /dev/null, which only root could have replaced.
    let null = d.join("null.out");
    let own_device = Command::new("mknod")
        .args([s(&null), "c", "1", "3"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success());
    let device = if own_device {
        null.clone()
    } else {
        PathBuf::from("/dev/null")
    };
    let cases: [(&Path, &str); 5] = [
        (&link, "is a symbolic link, not a regular file: refused"),
        (&dangling, "is a symbolic link, not a regular file: refused"),
        (&fifo, "is a FIFO, not a regular file: refused"),
        (&sub, "is a directory, not a regular file: refused"),
        (
            &device,
            "is a character device, not a regular file: refused",
        ),
    ];
    for (out, words) in cases {
        for args in commands(&d, out) {
            assert_refused(&run(&d, &strs(&args)), s(out), words);
        }
    }
    // Each is still what it was, nothing was written through the links, and no temporary file
    // was left (none was created).
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert_eq!(std::fs::read_link(&link).unwrap(), victim);
    assert!(!d.join("nowhere").exists());
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    assert!(std::fs::symlink_metadata(&sub).unwrap().is_dir());
    assert!(
        std::fs::symlink_metadata(&device)
            .unwrap()
            .file_type()
            .is_char_device()
    );
    assert_eq!(temps(&d), Vec::<String>::new());
    assert_eq!(std::fs::read_dir(&sub).unwrap().count(), 0);
    // And /dev/null itself, once a device of the test's own has shown the refusal (so that a
    // writer that replaces devices never gets to replace this one).
    if own_device {
        let null = Path::new("/dev/null");
        for args in commands(&d, null) {
            assert_refused(&run(&d, &strs(&args)), "/dev/null", "is a character device");
        }
        assert!(
            std::fs::symlink_metadata(null)
                .unwrap()
                .file_type()
                .is_char_device()
        );
    }
}

/// The pid the next process will likely get (Linux), for planting at the old predictable name.
fn next_pid() -> Option<u32> {
    let last = std::fs::read_to_string("/proc/sys/kernel/ns_last_pid").ok()?;
    Some(last.trim().parse::<u32>().ok()? + 1)
}

#[test]
fn links_planted_at_temporary_names_are_not_followed() {
    let d = dir("planted");
    let victim = d.join("victim");
    let out = d.join("out.meshcolors");
    let cube = write_cube(&d);
    let args = [
        "bake",
        s(&cube),
        "--source",
        "vertex-colors",
        "--resolution",
        "4",
        "-o",
        s(&out),
    ];
    // The old writer created `.out.meshcolors.PID.tmp` with `File::create`, which follows a
    // link there: plant one for each pid the command may get, and retry while it gets another
    // (other tests start processes too).
    const SPAN: u32 = 256;
    let mut hit = false;
    for _ in 0..5 {
        std::fs::write(&victim, b"precious").unwrap();
        let _ = std::fs::remove_file(&out);
        let Some(first) = next_pid() else {
            eprintln!("no /proc/sys/kernel/ns_last_pid: the planted names cannot be predicted");
            break;
        };
        for pid in first..first + SPAN {
            let _ =
                std::os::unix::fs::symlink(&victim, d.join(format!(".out.meshcolors.{pid}.tmp")));
        }
        let child = command(&d, &args).spawn().unwrap();
        let pid = child.id();
        let o = child.wait_with_output().unwrap();
        log(&args, &o);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(
            std::fs::read(&victim).unwrap() == b"precious",
            "the victim was written through a link (pid {pid})"
        );
        let meta = std::fs::symlink_metadata(&out).unwrap();
        assert!(meta.is_file(), "the output is a file, not the planted link");
        assert_eq!(std::fs::read(&out).unwrap()[..8], MAGIC);
        let planted = d.join(format!(".out.meshcolors.{pid}.tmp"));
        if let Ok(target) = std::fs::read_link(&planted) {
            assert_eq!(target, victim, "the planted link is left alone");
            hit = true;
            break;
        }
    }
    if !hit {
        eprintln!("the command's pid was never one planted for: only the random names checked");
    }
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
}

#[test]
fn an_existing_outputs_permissions_are_kept() {
    let d = dir("modes");
    for (n, mode) in [0o600, 0o640].into_iter().enumerate() {
        let out = d.join(format!("out{n}"));
        for args in commands(&d, &out) {
            std::fs::write(&out, b"old").unwrap();
            std::fs::set_permissions(&out, std::fs::Permissions::from_mode(mode)).unwrap();
            let o = run(&d, &strs(&args));
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            let m = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
            assert_eq!(m, mode, "{:o} after {}", m, args[0]);
            assert_ne!(std::fs::read(&out).unwrap(), b"old", "replaced");
        }
    }
    assert_eq!(temps(&d), Vec::<String>::new());
}

#[test]
fn the_commands_own_input_is_refused_as_its_output() {
    let d = dir("own-input");
    let cube = write_cube(&d);
    let file = d.join("sphere.meshcolors");
    write_file(&file);
    let hard = d.join("hard.meshcolors");
    std::fs::hard_link(&file, &hard).unwrap();
    let hard_obj = d.join("hard.obj");
    std::fs::hard_link(&cube, &hard_obj).unwrap();
    let (cube_bytes, file_bytes) = (std::fs::read(&cube).unwrap(), std::fs::read(&file).unwrap());
    let words = "is the same file as the input";
    fn bake(out: &str) -> Vec<&str> {
        vec!["bake", "cube.obj", "--source", "vertex-colors", "-o", out]
    }
    // The same name, another spelling of it, a hard link: refused, relative to the folder.
    for out in [
        "cube.obj",
        "./cube.obj",
        "../own-input/cube.obj",
        "hard.obj",
    ] {
        assert_refused(&run(&d, &bake(out)), out, words);
    }
    assert_refused(&run(&d, &bake(s(&cube))), s(&cube), words);
    for out in [
        "sphere.meshcolors",
        "./sphere.meshcolors",
        "hard.meshcolors",
    ] {
        assert_refused(
            &run(&d, &["render", "sphere.meshcolors", "-o", out]),
            out,
            words,
        );
        assert_refused(
            &run(
                &d,
                &[
                    "export-texture",
                    "sphere.meshcolors",
                    "--size",
                    "8",
                    "-o",
                    out,
                ],
            ),
            out,
            words,
        );
    }
    // The asset of --uv-from is an input too.
    assert_refused(
        &run(
            &d,
            &[
                "export-texture",
                "sphere.meshcolors",
                "--uv-from",
                "cube.obj",
                "--size",
                "8",
                "-o",
                "./cube.obj",
            ],
        ),
        "./cube.obj",
        words,
    );
    assert_eq!(std::fs::read(&cube).unwrap(), cube_bytes);
    assert_eq!(std::fs::read(&file).unwrap(), file_bytes);
    assert_eq!(temps(&d), Vec::<String>::new());
    // Another file is fine.
    let o = run(&d, &bake("baked.meshcolors"));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// Debian's `assimp-testmodels` (or `MESHCOLORS_ASSIMP_MODELS`), or `None` after printing why;
/// with `MESHCOLORS_REQUIRE_ASSETS=1` their absence fails the test.
fn assimp_models(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("MESHCOLORS_ASSIMP_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/assimp/models"));
    if dir.join("OBJ").join("spider.obj").is_file() {
        return Some(dir);
    }
    let reason = format!(
        "{} has no OBJ/spider.obj (install assimp-testmodels or set MESHCOLORS_ASSIMP_MODELS)",
        dir.display()
    );
    if std::env::var("MESHCOLORS_REQUIRE_ASSETS").as_deref() == Ok("1") {
        panic!("{test}: MESHCOLORS_REQUIRE_ASSETS=1 but {reason}");
    }
    eprintln!("skipped: {test}: {reason}");
    None
}

/// Starts a bake of the spider at R = 256 (minutes in a debug build, 688 MB) into `out` and
/// waits until its temporary file is in `d`, then a little longer (into the import or the bake).
fn start_long_bake(d: &Path, spider: &Path, out: &Path, setup: impl Fn(&mut Command)) -> Child {
    let mut c = command(d, &["bake", s(spider), "--resolution", "256", "-o", s(out)]);
    setup(&mut c);
    let mut child = c.stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    while temps(d).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the bake ended before its temporary file was seen"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary file"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    child
}

/// Waits up to a minute for `child` (killing it after that: the signal did not end it).
fn wait(mut child: Child) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the command outlived its signal by a minute");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

fn send(child: &Child, signal: libc::c_int) {
    // SAFETY: `kill` with the pid of a child not yet waited for (so not reused).
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
}

#[test]
fn signals_during_a_long_bake_leave_no_temporary_file() {
    let Some(models) = assimp_models("signals_during_a_long_bake_leave_no_temporary_file") else {
        return;
    };
    let spider = models.join("OBJ").join("spider.obj");
    for (signal, name) in [
        (libc::SIGINT, "SIGINT"),
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGHUP, "SIGHUP"),
    ] {
        let d = dir(&format!("signal-{name}"));
        let out = d.join("spider.meshcolors");
        // An existing output stays as it was.
        std::fs::write(&out, b"old").unwrap();
        let child = start_long_bake(&d, &spider, &out, |_| {});
        send(&child, signal);
        let o = wait(child);
        eprintln!("{name}: {:?} {}", o.status, stderr(&o));
        assert_eq!(o.status.signal(), Some(signal), "{name}: {:?}", o.status);
        assert_eq!(temps(&d), Vec::<String>::new(), "{name}");
        assert_eq!(std::fs::read(&out).unwrap(), b"old", "{name}");
    }
}

#[test]
fn a_signal_ignored_at_the_start_stays_ignored() {
    let Some(models) = assimp_models("a_signal_ignored_at_the_start_stays_ignored") else {
        return;
    };
    let spider = models.join("OBJ").join("spider.obj");
    let d = dir("nohup");
    let out = d.join("spider.meshcolors");
    // As `nohup` starts it: SIGHUP ignored.
    let child = start_long_bake(&d, &spider, &out, |c| {
        // SAFETY: only `signal`, which is async-signal-safe, runs between fork and exec (after
        // the reset to the defaults, which runs first).
        unsafe {
            c.pre_exec(|| {
                libc::signal(libc::SIGHUP, libc::SIG_IGN);
                Ok(())
            });
        }
    });
    let mut child = child;
    send(&child, libc::SIGHUP);
    std::thread::sleep(Duration::from_millis(500));
    assert!(child.try_wait().unwrap().is_none(), "SIGHUP stayed ignored");
    assert_eq!(temps(&d).len(), 1);
    send(&child, libc::SIGTERM);
    let o = wait(child);
    assert_eq!(o.status.signal(), Some(libc::SIGTERM), "{:?}", o.status);
    assert_eq!(temps(&d), Vec::<String>::new());
    assert!(!out.exists());
}

/// Runs `meshcolors -q args...` in `d` under `ulimit -f 1` (512 or 1024 bytes, by the shell).
fn run_limited(d: &Path, args: &[&str]) -> Output {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg("ulimit -f 1 && exec \"$0\" -q \"$@\"")
        .arg(env!("CARGO_BIN_EXE_meshcolors"))
        .args(args)
        .current_dir(d);
    default_signals(&mut c);
    let o = c.output().unwrap();
    log(args, &o);
    o
}

#[test]
fn a_file_size_limit_fails_the_write_and_leaves_no_temporary_file() {
    let d = dir("ulimit");
    let out = d.join("out");
    for args in commands(&d, &out) {
        // Outputs past the limit (checked below): 12 faces at R = 4, 256 x 256 pixels.
        let mut args = strs(&args);
        match args[0] {
            "render" => args[3] = "256x256",
            "export-texture" => args[3] = "256",
            _ => {}
        }
        std::fs::write(&out, b"old").unwrap();
        let o = run_limited(&d, &args);
        assert_refused(&o, s(&out), "File too large");
        assert_eq!(std::fs::read(&out).unwrap(), b"old", "{}", args[0]);
        assert_eq!(temps(&d), Vec::<String>::new(), "{}", args[0]);
        // The same command without the limit writes more than the limit.
        let _ = std::fs::remove_file(&out);
        let o = run(&d, &args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(std::fs::metadata(&out).unwrap().len() > 1024, "{}", args[0]);
    }
}

/// A 64 KiB tmpfs mounted at `at` while alive (root only).
struct SmallDisk(PathBuf);

impl SmallDisk {
    fn mount(at: &Path) -> Option<SmallDisk> {
        std::fs::create_dir_all(at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "meshcolors-test", s(at)])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|st| st.success());
        ok.then(|| SmallDisk(at.to_path_buf()))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_exit_4_and_leaves_no_temporary_file() {
    let d = dir("full");
    let cube = write_cube(&d);
    let Some(disk) = SmallDisk::mount(&d.join("disk")) else {
        eprintln!("skipped: a_full_disk_is_exit_4_and_leaves_no_temporary_file: cannot mount");
        return;
    };
    let out = disk.0.join("cube.meshcolors");
    std::fs::write(&out, b"old").unwrap();
    // 12 faces at R = 64: about 400 KB.
    let o = run(
        &d,
        &[
            "bake",
            s(&cube),
            "--source",
            "vertex-colors",
            "--resolution",
            "64",
            "-o",
            s(&out),
        ],
    );
    assert_refused(&o, s(&out), "No space left on device");
    assert_eq!(std::fs::read(&out).unwrap(), b"old");
    assert_eq!(temps(&disk.0), Vec::<String>::new());
}

/// `bytes` (a `.meshcolors` file) with one more section, `kind` holding `payload`, at the end.
fn with_section(bytes: &[u8], kind: [u8; 4], payload: &[u8]) -> Vec<u8> {
    let n = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let table_end = 16 + 16 * n;
    let mut b = bytes[..12].to_vec();
    b.extend_from_slice(&(n as u32 + 1).to_le_bytes());
    b.extend_from_slice(&bytes[16..table_end]);
    b.extend_from_slice(&kind);
    b.extend_from_slice(&crc32(payload).to_le_bytes());
    b.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    let c = crc32(&b);
    b.extend_from_slice(&c.to_le_bytes());
    b.extend_from_slice(&bytes[table_end + 4..]);
    b.extend_from_slice(payload);
    b
}

#[test]
fn info_text_escapes_control_characters() {
    let d = dir("info");
    let plain = d.join("plain.meshcolors");
    write_file(&plain);
    // An ancillary kind (lowercase first letter) of ESC, NUL and a C1 byte, under a name with
    // ESC in it.
    let file = d.join("e\x1b[2J.meshcolors");
    let b = with_section(&std::fs::read(&plain).unwrap(), *b"a\x1b\0z", b"hostile");
    std::fs::write(&file, b).unwrap();
    let o = run(&d, &["info", s(&file)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        !o.stdout.iter().any(|&c| c < 0x20 && c != b'\n'),
        "no raw control bytes"
    );
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("skipped sections: a\\x1b\\x00z\n"), "{text}");
    assert!(text.contains("e\\x1b[2J.meshcolors ("), "{text}");
    // --json escapes them its own way, as before.
    let o = run(&d, &["info", "--json", s(&file)]);
    assert!(!o.stdout.iter().any(|&c| c < 0x20 && c != b'\n'));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["skipped_sections"][0], "a\x1b\0z");
    // A failure naming such a file escapes it too.
    let bad = d.join("bad\x1b]0;x\x07.meshcolors");
    std::fs::write(&bad, b"not a meshcolors file").unwrap();
    let o = run(&d, &["info", bad.file_name().unwrap().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        !o.stderr.iter().any(|&c| c < 0x20 && c != b'\n'),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).starts_with("meshcolors: bad\\x1b]0;x\\x07.meshcolors: "));
}
