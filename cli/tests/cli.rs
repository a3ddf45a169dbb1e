//! The `meshcolors` binary, run as a user runs it: on files the tests write (a `.meshcolors`
//! file built with the core, an OBJ with UVs and a PNG texture written with `image`), asserting
//! on what the commands print and write and on their exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::{Vec2, Vec3, Vec4};
use meshcolors::file::{Positions, SampleEncoding, WriteOptions};
use meshcolors::{MeshColors, MipChain, Resolution, Topology};
use serde_json::Value;

/// A fresh directory for one test.
fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("meshcolors-cli")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `meshcolors args...`.
fn run(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_meshcolors"))
        .args(args)
        .output()
        .expect("the binary runs");
    eprintln!(
        "$ meshcolors {}\n[exit {:?}]\n{}{}",
        args.join(" "),
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit code `code` with exactly one line on stderr, `meshcolors: <subject>: ...`.
fn assert_fails(o: &Output, code: i32, subject: &str) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
    let e = stderr(o);
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {e:?}");
    assert!(
        lines[0].starts_with(&format!("meshcolors: {subject}: ")),
        "{e:?} names {subject}"
    );
}

/// The mesh of the `.meshcolors` fixture: an icosphere (80 faces) with resolutions cycling
/// through 1, 2, 4, 8, 16 (mixed R, so the edge rule and the level counts are exercised).
fn fixture_colors() -> (MeshColors, Vec<Vec3>) {
    let shape = meshcolors::shapes::icosphere(1);
    let topo = Topology::from_triangles(&shape.faces, shape.vertex_count()).unwrap();
    let res: Vec<Resolution> = (0..shape.faces.len())
        .map(|f| Resolution::new(1 << (f % 5)).unwrap())
        .collect();
    // Red and green vary over the sphere, blue and alpha are constant: their bounds are known.
    let colors = MeshColors::from_fn(topo, &res, &shape.positions, |site| {
        let p = site.position.as_vec3();
        Vec4::new(0.5 + 0.5 * p.x, 0.5 + 0.5 * (3.0 * p.y).sin(), 0.25, 1.0)
    })
    .unwrap();
    (colors, shape.positions)
}

/// Writes the fixture to `path`, with positions (and per-corner UVs when `uvs`).
fn write_fixture(path: &Path, positions: bool, uvs: bool) -> MeshColors {
    let (colors, pos) = fixture_colors();
    let pos = Positions::F32(pos);
    let corner_uvs: Vec<[Vec2; 3]> = (0..colors.topology().face_count())
        .map(|f| {
            let (x, y) = ((f % 9) as f32 / 9.0, (f / 9) as f32 / 9.0);
            let d = 1.0 / 9.0 - 0.01;
            [Vec2::new(x, y), Vec2::new(x + d, y), Vec2::new(x, y + d)]
        })
        .collect();
    let options = WriteOptions {
        encoding: SampleEncoding::F32,
        positions: positions.then_some(&pos),
        uvs: uvs.then_some(&corner_uvs[..]),
    };
    meshcolors::file::save(path, &colors, &options).unwrap();
    colors
}

/// Reads a PNG as 8-bit RGBA.
fn png(path: &Path) -> image::RgbaImage {
    image::open(path).expect("a PNG").to_rgba8()
}

#[test]
fn info_reports_the_files_numbers() {
    let d = dir("info");
    let file = d.join("sphere.meshcolors");
    let colors = write_fixture(&file, true, false);
    let o = run(&["info", "--json", s(&file)]);
    assert_eq!(o.status.code(), Some(0));
    let j: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    let topo = colors.topology();
    assert_eq!(j["faces"], topo.face_count());
    assert_eq!(j["vertices"], topo.vertex_count());
    assert_eq!(j["edges"], topo.edge_count());
    assert_eq!(j["unused_vertices"], 0);
    assert_eq!(j["stored_samples"], colors.stored_samples());
    assert_eq!(j["stored_bytes"], colors.stored_samples() * 16);
    assert_eq!(j["encoding"], "f32");
    assert_eq!(j["version"], "1.0");
    assert_eq!(j["positions"], "f32");
    assert_eq!(j["uvs"], false);
    assert_eq!(j["skipped_sections"], Value::Array(vec![]));
    assert_eq!(j["file_bytes"], std::fs::metadata(&file).unwrap().len());
    // The R histogram: faces f with R = 2^(f mod 5), 80 faces: 16 at each R.
    let hist: Vec<(u64, u64)> = j["resolutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| (h["r"].as_u64().unwrap(), h["faces"].as_u64().unwrap()))
        .collect();
    assert_eq!(hist, vec![(1, 16), (2, 16), (4, 16), (8, 16), (16, 16)]);
    // Memory by level: the levels add up to the mip chain the core builds.
    let chain = MipChain::try_build(&colors).unwrap();
    let levels = j["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 5, "levels 0..=4");
    let sum: u64 = levels.iter().map(|l| l["samples"].as_u64().unwrap()).sum();
    assert_eq!(sum, chain.stored_samples());
    assert_eq!(j["mip_samples"], chain.stored_samples());
    for (k, l) in levels.iter().enumerate() {
        assert_eq!(l["level"], k);
        assert_eq!(l["r"], 1u64 << k);
        assert_eq!(l["bytes"], l["samples"].as_u64().unwrap() * 16);
        // Faces reaching level k: those with R >= 2^k, 16 per R.
        assert_eq!(l["faces"], 16 * (5 - k as u64));
    }
    // Level 0 is one sample per vertex.
    assert_eq!(levels[0]["samples"], topo.vertex_count());
    // Bounds: blue and alpha are constant; the extremes over all channels are the colors'.
    let b = &j["bounds"];
    let ch = |m: &str, n: usize| b[m][n].as_f64().unwrap() as f32;
    assert_eq!((ch("min", 2), ch("max", 2)), (0.25, 0.25));
    assert_eq!((ch("min", 3), ch("max", 3)), (1.0, 1.0));
    let [lo, hi] = colors.value_range();
    let all_min = (0..4).map(|n| ch("min", n)).fold(f32::INFINITY, f32::min);
    let all_max = (0..4)
        .map(|n| ch("max", n))
        .fold(f32::NEG_INFINITY, f32::max);
    assert_eq!((all_min, all_max), (lo, hi));
    assert!(ch("min", 0) < ch("max", 0), "red varies");

    // The text form says the same.
    let t = run(&["info", s(&file)]);
    assert_eq!(t.status.code(), Some(0));
    let text = String::from_utf8(t.stdout).unwrap();
    assert!(
        text.contains(&format!("faces:            {}\n", topo.face_count())),
        "{text}"
    );
    assert!(
        text.contains("R=1: 16, R=2: 16, R=4: 16, R=8: 16, R=16: 16"),
        "{text}"
    );
    assert!(text.contains("positions:        stored (f32)"), "{text}");
    assert!(text.contains("uvs:              not stored"), "{text}");
}

#[test]
fn bad_input_is_exit_1_on_one_line_naming_the_file() {
    let d = dir("bad-input");
    let garbage = d.join("garbage.meshcolors");
    std::fs::write(&garbage, b"not a mesh colors file at all, but long enough").unwrap();
    assert_fails(&run(&["info", s(&garbage)]), 1, s(&garbage));
    let missing = d.join("missing.meshcolors");
    assert_fails(&run(&["info", s(&missing)]), 1, s(&missing));
    // A truncated file: the reader's typed error.
    let file = d.join("t.meshcolors");
    write_fixture(&file, true, false);
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
    let o = run(&["info", s(&file)]);
    assert_fails(&o, 1, s(&file));
    // A file without positions cannot be rendered.
    let bare = d.join("bare.meshcolors");
    write_fixture(&bare, false, false);
    let out = d.join("bare.png");
    let o = run(&["render", s(&bare), "-o", s(&out)]);
    assert_fails(&o, 1, s(&bare));
    assert!(stderr(&o).contains("positions"), "{}", stderr(&o));
    assert!(!out.exists(), "no output on failure");
}

#[test]
fn usage_errors_are_exit_2() {
    let d = dir("usage");
    let file = d.join("s.meshcolors");
    write_fixture(&file, true, false);
    let out = d.join("o.png");
    for args in [
        vec!["render", s(&file), "-o", s(&out), "--backend", "opengl"],
        vec!["render", s(&file), "-o", s(&out), "--size", "0x10"],
        vec!["render", s(&file), "-o", s(&out), "--fov", "200"],
        vec!["render", s(&file), "-o", s(&out), "--eye", "1,2"],
        vec!["render", s(&file)],
        vec!["frobnicate"],
        vec![
            "bake",
            "a.obj",
            "-o",
            "b.meshcolors",
            "--resolution",
            "8",
            "--density",
            "auto",
        ],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    // A check clap cannot express: --format only selects the hardware path's format.
    let o = run(&["render", s(&file), "-o", s(&out), "--format", "rgba8unorm"]);
    assert_fails(&o, 2, "--format");
    assert!(!out.exists());
    // The eye at the target.
    let o = run(&[
        "render",
        s(&file),
        "-o",
        s(&out),
        "--eye",
        "0,0,0",
        "--target",
        "0,0,0",
    ]);
    assert_fails(&o, 2, "--eye");
    // --help documents the exit codes.
    let h = run(&["--help"]);
    assert_eq!(h.status.code(), Some(0));
    let help = String::from_utf8(h.stdout).unwrap();
    for line in [
        "0  success",
        "1  bad input",
        "2  usage error",
        "3  backend unavailable",
        "4  an output",
    ] {
        assert!(help.contains(line), "{help}");
    }
}

#[test]
fn an_unwritable_output_is_exit_4() {
    let d = dir("unwritable");
    let file = d.join("s.meshcolors");
    write_fixture(&file, true, false);
    let out = d.join("no-such-dir").join("o.png");
    assert_fails(&run(&["render", s(&file), "-o", s(&out)]), 4, s(&out));
}

/// The pixels some face covers (alpha > 0: the background is transparent, the colors opaque).
fn covered(img: &image::RgbaImage) -> Vec<(u32, u32)> {
    img.enumerate_pixels()
        .filter(|(_, _, p)| p[3] > 0)
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// Asserts a render of the fixture: the requested size, transparent corners (the framed
/// sphere does not reach them), a covered area that is a good part of the image, and covered
/// pixels that are not all one color.
fn assert_render(img: &image::RgbaImage, w: u32, h: u32) {
    assert_eq!(img.dimensions(), (w, h));
    for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)] {
        assert_eq!(img.get_pixel(x, y).0, [0, 0, 0, 0], "corner ({x}, {y})");
    }
    let cov = covered(img);
    // The bounding sphere fills the narrower side: the unit sphere covers pi/4 of a square
    // of that side, shrunk by the framing's 5% margin and the box's sqrt(3) diagonal.
    let side = f64::from(w.min(h));
    let expect = std::f64::consts::FRAC_PI_4 * (side / 1.05 / 3f64.sqrt()).powi(2);
    assert!(
        (cov.len() as f64) > 0.5 * expect,
        "{} covered pixels, about {expect:.0} expected",
        cov.len()
    );
    let first = img.get_pixel(cov[0].0, cov[0].1);
    assert!(
        cov.iter().any(|&(x, y)| img.get_pixel(x, y) != first),
        "covered pixels are not all one color"
    );
    // Opaque colors: every covered pixel has alpha 1; blue is linear 0.25 = sRGB 137.
    for &(x, y) in &cov {
        let p = img.get_pixel(x, y).0;
        assert_eq!((p[2], p[3]), (137, 255), "pixel ({x}, {y})");
    }
}

#[test]
fn render_on_the_cpu_writes_the_requested_png() {
    let d = dir("render-cpu");
    let file = d.join("s.meshcolors");
    write_fixture(&file, true, false);
    for (path, format) in [
        ("exact", None),
        ("hardware", Some("rgba8unorm")),
        ("hardware", None),
    ] {
        let out = d.join(format!("{path}-{}.png", format.unwrap_or("default")));
        let mut args = vec![
            "render",
            s(&file),
            "-o",
            s(&out),
            "--size",
            "96x64",
            "--path",
            path,
        ];
        if let Some(f) = format {
            args.extend(["--format", f]);
        }
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_render(&png(&out), 96, 64);
    }
    // Every filter, and an explicit camera.
    for filter in ["nearest", "linear", "trilinear"] {
        let out = d.join(format!("{filter}.png"));
        let o = run(&[
            "render",
            s(&file),
            "-o",
            s(&out),
            "--size",
            "48x48",
            "--filter",
            filter,
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(0));
        assert!(o.stderr.is_empty(), "-q prints nothing: {}", stderr(&o));
        assert_render(&png(&out), 48, 48);
    }
    let out = d.join("eye.png");
    let o = run(&[
        "render",
        s(&file),
        "-o",
        s(&out),
        "--size",
        "40x40",
        "--eye",
        "0,0,4",
        "--target",
        "0,0,0",
        "--fov",
        "40",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let img = png(&out);
    // Looking down -z at the unit sphere from 4: it is centred and round.
    assert_eq!(img.get_pixel(20, 20)[3], 255);
    assert_eq!(img.get_pixel(20, 1)[3], 0);
    // The same command twice gives the same bytes (the CPU reference is deterministic).
    let again = d.join("eye2.png");
    run(&[
        "render",
        s(&file),
        "-o",
        s(&again),
        "--size",
        "40x40",
        "--eye",
        "0,0,4",
        "--target",
        "0,0,0",
        "--fov",
        "40",
    ]);
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
}

/// Renders with a GPU backend, or returns `None` (after printing why) when the backend is
/// unavailable (exit 3) and `MESHCOLORS_REQUIRE_GPU` is not `1`.
fn gpu_render(backend: &str, args: &[&str]) -> Option<Output> {
    let mut all = args.to_vec();
    all.extend(["--backend", backend]);
    let o = run(&all);
    if o.status.code() == Some(3) {
        let reason = stderr(&o);
        assert_eq!(reason.lines().count(), 1, "{reason}");
        assert!(
            reason.starts_with(&format!("meshcolors: {backend}: ")),
            "{reason}"
        );
        if std::env::var("MESHCOLORS_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!("MESHCOLORS_REQUIRE_GPU=1 but {backend} is unavailable: {reason}");
        }
        eprintln!("skipped: {backend}: {reason}");
        return None;
    }
    Some(o)
}

/// Compares a GPU frame with the CPU reference's frame of the same camera: coverage differs
/// only on the CPU image's silhouette (another rasterizer may pick the other side of an
/// edge), and where both cover a pixel's whole 3x3 neighbourhood the GPU color lies within
/// the range of the CPU colors of that neighbourhood, widened by one 8-bit step: the two
/// interpolate barycentrics differently (`f32` plane equations against the CPU's `f64`), by far
/// less than a pixel, and the colors are filtered linearly over the surface, so a sample
/// moved by less than a pixel lands between the neighbouring pixels' samples.
fn assert_matches_cpu(gpu: &image::RgbaImage, cpu: &image::RgbaImage) {
    assert_eq!(gpu.dimensions(), cpu.dimensions());
    let (w, h) = cpu.dimensions();
    let at = |img: &image::RgbaImage, x: i64, y: i64| {
        (x >= 0 && y >= 0 && x < i64::from(w) && y < i64::from(h))
            .then(|| img.get_pixel(x as u32, y as u32).0)
    };
    let mut interior = 0;
    for y in 0..i64::from(h) {
        for x in 0..i64::from(w) {
            let near: Vec<([u8; 4], [u8; 4])> = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (x + dx, y + dy)))
                .filter_map(|(nx, ny)| Some((at(cpu, nx, ny)?, at(gpu, nx, ny)?)))
                .collect();
            let (c, g) = (at(cpu, x, y).unwrap(), at(gpu, x, y).unwrap());
            let cpu_edge = near.iter().any(|(n, _)| n[3] != c[3]);
            if c[3] != g[3] {
                assert!(
                    cpu_edge,
                    "coverage differs off the silhouette at ({x}, {y})"
                );
                continue;
            }
            if near.len() < 9 || near.iter().any(|(n, m)| n[3] == 0 || m[3] == 0) {
                continue;
            }
            interior += 1;
            for ch in 0..3 {
                let lo = near.iter().map(|(n, _)| n[ch]).min().unwrap();
                let hi = near.iter().map(|(n, _)| n[ch]).max().unwrap();
                assert!(
                    g[ch].saturating_add(1) >= lo && g[ch] <= hi.saturating_add(1),
                    "({x}, {y}) channel {ch}: gpu {} outside cpu [{lo}, {hi}]",
                    g[ch]
                );
            }
        }
    }
    assert!(interior > 100, "{interior} interior pixels compared");
}

#[test]
fn render_on_gpus_matches_the_cpu_reference() {
    let d = dir("render-gpu");
    let file = d.join("s.meshcolors");
    write_fixture(&file, true, false);
    for (path, format) in [("exact", None), ("hardware", Some("rgba8unorm"))] {
        let cpu_out = d.join(format!("cpu-{path}.png"));
        let mut args = vec!["render", s(&file), "--size", "80x60", "--path", path];
        if let Some(f) = format {
            args.extend(["--format", f]);
        }
        let mut cpu_args = args.clone();
        cpu_args.extend(["-o", s(&cpu_out)]);
        assert_eq!(run(&cpu_args).status.code(), Some(0));
        let cpu = png(&cpu_out);
        for backend in ["wgpu", "vulkan"] {
            let out = d.join(format!("{backend}-{path}.png"));
            let mut a = args.clone();
            a.extend(["-o", s(&out)]);
            let Some(o) = gpu_render(backend, &a) else {
                continue;
            };
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            let img = png(&out);
            assert_render(&img, 80, 60);
            assert_matches_cpu(&img, &cpu);
        }
    }
}
