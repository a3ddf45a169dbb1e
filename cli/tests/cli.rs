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

/// Asserts exit code `code` with exactly one line on stderr, `meshcolors: <subject>: ...`
/// (commands that print an import summary run with `-q` here, which leaves only errors).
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
    // An image whose CPU render would need more than the library's default memory limit
    // (16384^2 pixels at 100 bytes each): refused before anything is read or allocated.
    let o = run(&["render", s(&file), "-o", s(&out), "--size", "16384x16384"]);
    assert_fails(&o, 2, "--size");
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

use meshcolors_test_support::{check_adapter, require_gpu};

/// [`meshcolors_test_support::log_gpu_test`] for this crate (`cli`).
fn log_gpu_test(outcome: &str, test: &str, detail: &str) {
    meshcolors_test_support::log_gpu_test("cli", outcome, test, detail);
}

/// Renders with a GPU backend, or returns `None` (after printing and logging why) when the
/// backend is unavailable (exit 3) and `MESHCOLORS_REQUIRE_GPU` does not require it. The
/// device the command names must contain `MESHCOLORS_EXPECT_ADAPTER`, when set.
fn gpu_render(test: &str, backend: &str, args: &[&str]) -> Option<Output> {
    let mut all = args.to_vec();
    all.extend(["--backend", backend]);
    let o = run(&all);
    let test = format!("{test}/{backend}");
    if o.status.code() == Some(3) {
        let reason = stderr(&o);
        let line = reason
            .lines()
            .last()
            .expect("a reason on stderr")
            .to_owned();
        assert!(
            line.starts_with(&format!("meshcolors: {backend}: ")),
            "{reason}"
        );
        assert!(
            !require_gpu(backend),
            "{test}: MESHCOLORS_REQUIRE_GPU requires {backend}, but it is unavailable: {line}"
        );
        meshcolors_test_support::skipped("cli", &test, &line);
        return None;
    }
    let note = stderr(&o);
    let device = note
        .lines()
        .find_map(|l| l.split_once(" on ").map(|(_, d)| d))
        // `... on <device>, <n> faces, <m> pixels not background`
        .and_then(|d| d.rsplitn(3, ", ").last())
        .map(str::to_owned)
        .unwrap_or_default();
    check_adapter(&test, &device);
    log_gpu_test("ran", &test, &device);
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
            let test = format!("render_on_gpus_matches_the_cpu_reference/{path}");
            let Some(o) = gpu_render(&test, backend, &a) else {
                continue;
            };
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            let img = png(&out);
            assert_render(&img, 80, 60);
            assert_matches_cpu(&img, &cpu);
        }
    }
}

/// The texture of the asset fixture: 16 x 16 sRGB texels, red rising to the right, green
/// downwards, blue constant.
fn texel(x: u32, y: u32) -> [u8; 4] {
    [(x * 16 + 8) as u8, (y * 16 + 8) as u8, 96, 255]
}

/// Writes an OBJ cube (8 shared positions, 12 triangles, every side mapped onto the whole
/// texture, so every edge is a UV seam) with its MTL and a PNG texture into `dir`; returns the
/// OBJ's path.
fn write_asset(dir: &Path) -> PathBuf {
    let tex = image::RgbaImage::from_fn(16, 16, |x, y| image::Rgba(texel(x, y)));
    tex.save(dir.join("tex.png")).unwrap();
    std::fs::write(
        dir.join("cube.mtl"),
        "newmtl skin\nKd 1 1 1\nmap_Kd tex.png\n",
    )
    .unwrap();
    let mut obj = String::from("mtllib cube.mtl\nusemtl skin\n");
    for k in 0..8 {
        let c = |bit: u32| if k & bit == 0 { -1.0 } else { 1.0 };
        obj += &format!("v {} {} {}\n", c(1), c(2), c(4));
    }
    obj += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n";
    // Each side as a quad of positions (1-based), counter-clockwise from outside.
    for [a, b, c, d] in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        obj += &format!("f {a}/1/1 {b}/2/1 {c}/3/1\nf {a}/1/1 {c}/3/1 {d}/4/1\n");
    }
    let path = dir.join("cube.obj");
    std::fs::write(&path, obj).unwrap();
    path
}

/// The fixture imported and baked by the library, as `meshcolors bake` should.
fn library_bake(
    obj: &Path,
    resolution: meshcolors_asset::bake::ResolutionChoice,
) -> (meshcolors_asset::Asset, MeshColors) {
    let asset =
        meshcolors_asset::import::load(obj, &meshcolors_asset::ImportOptions::default()).unwrap();
    let options = meshcolors_asset::bake::BakeOptions {
        resolution,
        ..Default::default()
    };
    let baked = meshcolors_asset::bake::bake(&asset, &options).unwrap();
    (asset, baked.colors)
}

/// Every stored sample, read through the faces (the same order for equal topologies).
fn samples(c: &MeshColors) -> Vec<[u32; 4]> {
    let t = c.topology();
    (0..t.face_count())
        .flat_map(|f| {
            let r = c.resolution(f).get();
            (0..=r).flat_map(move |j| (0..=r - j).map(move |i| (f, i, j)))
        })
        .map(|(f, i, j)| c.get(f, i, j).unwrap().to_array().map(f32::to_bits))
        .collect()
}

#[test]
fn bake_writes_what_the_library_bakes_with_positions_and_uvs() {
    let d = dir("bake");
    let obj = write_asset(&d);
    let out = d.join("cube.meshcolors");
    let o = run(&["bake", s(&obj), "--resolution", "8", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        !err.contains('\x1b') && !err.contains('\r'),
        "no progress off a terminal"
    );
    // The import summary: 12 triangles on 8 shared positions (no seam splits a vertex).
    assert!(
        err.contains(&format!("import: {}: 12 triangles, 8 vertices", s(&obj))),
        "{err}"
    );
    assert!(err.contains("1 normals read"), "{err}");
    let file = meshcolors::file::load(&out, &meshcolors::Limits::DEFAULT).unwrap();
    let (asset, colors) = library_bake(&obj, meshcolors_asset::bake::ResolutionChoice::Fixed(8));
    assert_eq!(file.colors.topology().faces(), &asset.faces[..]);
    assert_eq!(samples(&file.colors), samples(&colors), "f32: bit-exact");
    assert_eq!(
        file.positions,
        Some(Positions::F32(asset.positions.clone()))
    );
    let uvs: Vec<[Vec2; 3]> = asset
        .face_uvs
        .unwrap()
        .into_iter()
        .map(Option::unwrap)
        .collect();
    assert_eq!(file.uvs, Some(uvs));
    // The result line: faces, samples, bytes.
    let line = String::from_utf8(o.stdout).unwrap();
    let bytes = std::fs::metadata(&out).unwrap().len();
    assert!(
        line.starts_with(&format!(
            "wrote {}: 12 faces, {} samples, {bytes} bytes (f32), baked in ",
            s(&out),
            colors.stored_samples()
        )),
        "{line}"
    );
    assert_eq!(line.lines().count(), 1);

    // info on the baked file: its numbers.
    let j: Value = serde_json::from_slice(&run(&["info", "--json", s(&out)]).stdout).unwrap();
    assert_eq!(j["faces"], 12);
    assert_eq!(j["vertices"], 8);
    assert_eq!(j["edges"], 18);
    assert_eq!(j["resolutions"], serde_json::json!([{"r": 8, "faces": 12}]));
    assert_eq!(j["stored_samples"], colors.stored_samples());
    assert_eq!(j["uvs"], true);
    // Closed mesh at uniform R: V + E (R - 1) + F (R - 1)(R - 2) / 2.
    assert_eq!(colors.stored_samples(), 8 + 18 * 7 + 12 * 21);
}

#[test]
fn bake_options_reach_the_bake() {
    let d = dir("bake-options");
    let obj = write_asset(&d);
    // Automatic density, capped.
    let auto = d.join("auto.meshcolors");
    let o = run(&[
        "bake",
        s(&obj),
        "--density",
        "auto",
        "--max-resolution",
        "4",
        "-o",
        s(&auto),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = meshcolors::file::load(&auto, &meshcolors::Limits::DEFAULT).unwrap();
    let (_, colors) = library_bake(
        &obj,
        meshcolors_asset::bake::ResolutionChoice::Auto {
            max: 4,
            budget_bytes: None,
        },
    );
    assert_eq!(samples(&file.colors), samples(&colors));
    // A 16-texel texture over each side: R = 16 by density, capped at 4.
    assert!((0..12).all(|f| file.colors.resolution(f).get() == 4));
    // sRGB 8-bit samples: 4 bytes each, named by info.
    let srgb = d.join("srgb.meshcolors");
    let o = run(&[
        "bake",
        s(&obj),
        "--resolution",
        "4",
        "--encoding",
        "srgb8",
        "-o",
        s(&srgb),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0));
    assert!(o.stdout.is_empty() && o.stderr.is_empty(), "-q");
    let j: Value = serde_json::from_slice(&run(&["info", "--json", s(&srgb)]).stdout).unwrap();
    assert_eq!(j["encoding"], "srgb8");
    assert_eq!(j["sample_bytes"], 4);
    // A budget below every face at R = 1: the bake's typed error, exit 1.
    let o = run(&[
        "bake",
        s(&obj),
        "--budget",
        "0.000001",
        "-q",
        "-o",
        s(&d.join("b.meshcolors")),
    ]);
    assert_fails(&o, 1, s(&obj));
    // Vertex colors from an asset that has none.
    let o = run(&[
        "bake",
        s(&obj),
        "--source",
        "vertex-colors",
        "-q",
        "-o",
        s(&d.join("v.meshcolors")),
    ]);
    assert_fails(&o, 1, s(&obj));
    assert!(stderr(&o).contains("vertex colors"), "{}", stderr(&o));
    // Options out of range are usage errors, before any work.
    for args in [
        ["--resolution", "3"],
        ["--max-resolution", "0"],
        ["--weld", "-1"],
        ["--budget", "-5"],
    ] {
        let out = d.join("never.meshcolors");
        let mut a = vec!["bake", s(&obj), "-o", s(&out)];
        a.extend(args);
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn bake_of_a_bad_asset_names_the_file_and_line() {
    let d = dir("bake-bad");
    let obj = d.join("bad.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap();
    let out = d.join("bad.meshcolors");
    let o = run(&["bake", s(&obj), "-o", s(&out)]);
    assert_fails(&o, 1, s(&obj));
    assert!(stderr(&o).contains("line 4"), "{}", stderr(&o));
    assert!(!out.exists());
    let odd = d.join("model.fbx");
    std::fs::write(&odd, "whatever").unwrap();
    assert_fails(&run(&["bake", s(&odd), "-o", s(&out)]), 1, s(&odd));
    let missing = d.join("missing.obj");
    assert_fails(&run(&["bake", s(&missing), "-o", s(&out)]), 1, s(&missing));
    // An unwritable output is found before the import.
    let nowhere = d.join("no-such-dir").join("x.meshcolors");
    assert_fails(&run(&["bake", s(&obj), "-o", s(&nowhere)]), 4, s(&nowhere));
}

#[test]
fn render_of_an_asset_bakes_it_first() {
    let d = dir("render-asset");
    let obj = write_asset(&d);
    let out = d.join("cube.png");
    let o = run(&["render", s(&obj), "-o", s(&out), "--size", "64x48"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("import: "),
        "the import summary is printed"
    );
    let img = png(&out);
    assert_eq!(img.dimensions(), (64, 48));
    let cov = covered(&img);
    assert!(cov.len() > 200, "{} pixels", cov.len());
    let first = img.get_pixel(cov[0].0, cov[0].1);
    assert!(cov.iter().any(|&(x, y)| img.get_pixel(x, y) != first));
    // Blue is constant in the texture (sRGB 96): the bake and the render keep it, up to the
    // 8-bit rounding of the way back.
    for &(x, y) in &cov {
        let b = img.get_pixel(x, y)[2];
        assert!(b.abs_diff(96) <= 1, "({x}, {y}): blue {b}");
    }
}

/// Reads a PNG's texels as RGBA8.
fn png_bytes(path: &Path) -> Vec<u8> {
    png(path).into_raw()
}

#[test]
fn export_texture_writes_what_the_library_exports() {
    let d = dir("export");
    let obj = write_asset(&d);
    let file = d.join("cube.meshcolors");
    assert_eq!(
        run(&["bake", s(&obj), "--resolution", "8", "-o", s(&file), "-q"])
            .status
            .code(),
        Some(0)
    );
    // The UVs stored in the file.
    let stored = d.join("stored.png");
    let o = run(&[
        "export-texture",
        s(&file),
        "--size",
        "32",
        "--gutter",
        "2",
        "-o",
        s(&stored),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let img = png(&stored);
    assert_eq!(img.dimensions(), (32, 32));
    let mf = meshcolors::file::load(&file, &meshcolors::Limits::DEFAULT).unwrap();
    let uvs: Vec<Option<[Vec2; 3]>> = mf.uvs.clone().unwrap().into_iter().map(Some).collect();
    let tex = meshcolors_asset::export::export_texture(
        &mf.mips().unwrap(),
        &uvs,
        &meshcolors_asset::export::ExportOptions {
            size: 32,
            gutter: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let expect: Vec<u8> = tex.to_srgb8().into_iter().flatten().collect();
    assert_eq!(img.as_raw(), &expect);
    // Every texel is covered (each side maps onto the whole square), and the texture comes
    // back: red rises to the right, green downwards, blue stays.
    assert!(img.pixels().all(|p| p[3] == 255));
    assert!(img.get_pixel(28, 16)[0] > img.get_pixel(3, 16)[0] + 100);
    assert!(img.get_pixel(16, 28)[1] > img.get_pixel(16, 3)[1] + 100);
    assert!(img.pixels().all(|p| p[2].abs_diff(96) <= 1));
    // The asset's UVs give the same texture.
    let from_asset = d.join("asset.png");
    let o = run(&[
        "export-texture",
        s(&file),
        "--uv-from",
        s(&obj),
        "--size",
        "32",
        "--gutter",
        "2",
        "-o",
        s(&from_asset),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(png_bytes(&from_asset), png_bytes(&stored));
    // A file without UVs needs --uv-from.
    let bare = d.join("bare.meshcolors");
    write_fixture(&bare, true, false);
    let o = run(&[
        "export-texture",
        s(&bare),
        "--size",
        "8",
        "-o",
        s(&d.join("x.png")),
    ]);
    assert_fails(&o, 1, s(&bare));
    assert!(stderr(&o).contains("--uv-from"));
    // UVs of another mesh do not fit.
    let o = run(&[
        "export-texture",
        s(&bare),
        "--uv-from",
        s(&obj),
        "--size",
        "8",
        "-q",
        "-o",
        s(&d.join("x.png")),
    ]);
    assert_fails(&o, 1, s(&obj));
    assert!(!d.join("x.png").exists());
    // Sizes out of range are usage errors.
    let o = run(&[
        "export-texture",
        s(&file),
        "--size",
        "0",
        "-o",
        s(&d.join("x.png")),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// Debian's `assimp-testmodels` (or `MESHCOLORS_ASSIMP_MODELS`), or `None` after printing why;
/// with `MESHCOLORS_REQUIRE_ASSETS=1` their absence fails the test.
fn assimp_models(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("MESHCOLORS_ASSIMP_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/assimp/models"));
    if dir.join("glTF2").is_dir() && dir.join("OBJ").is_dir() {
        return Some(dir);
    }
    let reason = format!(
        "{} has no OBJ and glTF2 folders (install assimp-testmodels or set \
         MESHCOLORS_ASSIMP_MODELS)",
        dir.display()
    );
    if std::env::var("MESHCOLORS_REQUIRE_ASSETS").as_deref() == Ok("1") {
        panic!("{test}: MESHCOLORS_REQUIRE_ASSETS=1 but {reason}");
    }
    eprintln!("skipped: {test}: {reason}");
    None
}

#[test]
fn the_readme_workflow_on_assimp_models() {
    let Some(models) = assimp_models("the_readme_workflow_on_assimp_models") else {
        return;
    };
    let d = dir("readme");
    for (asset, faces) in [
        ("glTF2/BoxTextured-glTF/BoxTextured.gltf", 12),
        ("glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", 12),
        ("OBJ/spider.obj", 1312),
    ] {
        let asset = models.join(asset);
        let file = d.join("model.meshcolors");
        let o = run(&["bake", s(&asset), "--resolution", "4", "-o", s(&file)]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let j: Value = serde_json::from_slice(&run(&["info", "--json", s(&file)]).stdout).unwrap();
        assert_eq!(j["faces"], faces);
        assert_eq!(
            j["resolutions"],
            serde_json::json!([{"r": 4, "faces": faces}])
        );
        let out = d.join("model.png");
        let o = run(&["render", s(&file), "-o", s(&out), "--size", "64x64"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let img = png(&out);
        assert_eq!(img.dimensions(), (64, 64));
        let cov = covered(&img);
        assert!(!cov.is_empty());
        let first = img.get_pixel(cov[0].0, cov[0].1);
        assert!(
            cov.iter().any(|&(x, y)| img.get_pixel(x, y) != first),
            "{}",
            s(&asset)
        );
    }
}
