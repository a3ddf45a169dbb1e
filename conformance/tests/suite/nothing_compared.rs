//! Finding 9 of issue 8: a run that compares nothing must fail, not pass. Zero pixels
//! compared (a degenerate mesh, geometry too small to cover a pixel) or a tolerance not below
//! the range of the gold values compared both fail with "nothing compared" and the reason, in
//! the record, the table, `results.json` and the verdict.

use glam::{DVec4, Vec3, Vec4};
use meshcolors::{Color, FilterSet, Resolution};
use meshcolors_conformance::backends::{CpuExact, CpuRaster, Entry};
use meshcolors_conformance::diff::diff;
use meshcolors_conformance::obj::{obj_scene, parse_obj};
use meshcolors_conformance::scene::{self, Mesh, SceneDesc};
use meshcolors_conformance::{
    Camera, Report, RunKind, RunOptions, Scene, Tolerance, ToleranceOverride, report, run,
};
use serde_json::Value;

fn cpu_entries() -> Vec<Entry> {
    vec![
        Entry::Sampler(Box::new(CpuExact)),
        Entry::Render(Box::new(CpuRaster)),
    ]
}

fn run_cpu(sc: Scene) -> Report {
    run(&[sc], &mut cpu_entries(), &RunOptions::default()).unwrap()
}

/// Every run failed for nothing compared, with a reason containing `sample` (sample runs) or
/// `render` (render runs); the table and the JSON say so.
fn assert_nothing_compared(rep: &Report, sample: &str, render: &str) {
    assert!(!rep.runs.is_empty());
    assert!(!rep.passed());
    for r in &rep.runs {
        let why = r.nothing_compared.as_deref().unwrap_or_else(|| {
            panic!(
                "{} {} {} compared something: {}",
                r.backend, r.path, r.filter, r.message
            )
        });
        let want = if r.kind == RunKind::Sample {
            sample
        } else {
            render
        };
        assert!(why.contains(want), "{why}");
        assert!(!r.passed);
        assert!(
            r.message.starts_with("FAILED: nothing compared: "),
            "{}",
            r.message
        );
    }
    let table = report::table(rep);
    let n = rep.runs.len();
    assert!(table.contains("FAIL (nothing compared)"), "{table}");
    assert_eq!(table.matches("\nnothing compared: ").count(), n, "{table}");
    assert!(
        table.ends_with(&format!("{n} runs, 0 passed, {n} failed\n")),
        "{table}"
    );
    let v: Value = serde_json::from_str(&report::to_json(rep)).unwrap();
    assert_eq!(v["passed"], false);
    for r in v["runs"].as_array().unwrap() {
        assert!(r["nothing_compared"].is_string(), "{r}");
        assert_eq!(r["passed"], false);
    }
}

#[test]
fn an_obj_whose_only_triangle_is_degenerate_compares_nothing() {
    // Three distinct, collinear vertices: a valid topology of zero area.
    let m = parse_obj("line.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let sc = obj_scene("obj-line", m, Resolution::new(8).unwrap()).unwrap();
    assert_eq!(sc.gbuffer.covered(), 0);
    assert_eq!(sc.gbuffer.stats.fragments, 0);
    let rep = run_cpu(sc);
    assert_eq!(rep.scenes[0].covered_pixels, 0);
    // Samples: none at all. Renders: a whole frame of background, one value.
    assert_nothing_compared(&rep, "0 pixels compared", "not below the value range 0e0");
}

#[test]
fn a_valid_triangle_at_1e_30_compares_nothing() {
    // Not through the OBJ path (which rescales): the camera of a unit-sized scene sees a
    // triangle of 1e-30 as no pixel at all.
    let s = 1e-30f32;
    let sc = Scene::build(
        SceneDesc {
            name: "tiny",
            description: "a valid triangle at 1e-30",
            mesh: Mesh {
                positions: vec![Vec3::ZERO, Vec3::X * s, Vec3::Y * s],
                faces: vec![[0, 1, 2]],
            },
            resolutions: vec![Resolution::new(4).unwrap()],
            camera: Camera {
                eye: Vec3::new(0.0, 0.0, 2.5),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_degrees: 50.0,
                width: scene::IMAGE_SIZE,
                height: scene::IMAGE_SIZE,
                near: 0.1,
                far: 10.0,
            },
            filters: FilterSet::ALL,
            overrides: Vec::new(),
        },
        |site| Color::new(site.bary.x, site.bary.y, site.bary.z, 1.0),
    )
    .unwrap();
    assert_eq!(sc.gbuffer.covered(), 0);
    assert_nothing_compared(
        &run_cpu(sc),
        "0 pixels compared",
        "not below the value range 0e0",
    );
}

#[test]
fn a_tolerance_above_the_value_range_compares_nothing() {
    let mut sc = scene::canonical("triangle-r1").unwrap();
    // Gold values of triangle-r1 lie in [0.1, 1] (and 0 for the background of a render): a
    // difference of 1 is within any tolerance of 1 or more.
    sc.overrides.push(ToleranceOverride {
        backend: None,
        path: None,
        format: None,
        filter: None,
        add: Tolerance::new(1.0, 0),
        reason: "a test: wider than the colors".into(),
    });
    assert_nothing_compared(
        &run_cpu(sc),
        "not below the value range",
        "not below the value range",
    );
}

#[test]
fn a_constant_scene_compares_nothing_at_any_tolerance() {
    // Every gold sample is 0.5: the value range is 0, and every tolerance (even 0) is at it.
    let sc = Scene::build(
        SceneDesc {
            name: "constant",
            description: "one color everywhere",
            mesh: scene::icosphere(1),
            resolutions: vec![Resolution::new(4).unwrap(); 80],
            camera: Camera::framing(Vec3::splat(-1.0), Vec3::ONE, Vec3::Z, 64, 64),
            filters: FilterSet::ALL,
            overrides: Vec::new(),
        },
        |_| Color::splat(0.5),
    )
    .unwrap();
    let rep = run(
        &[sc],
        &mut [Entry::Sampler(Box::new(CpuExact))],
        &RunOptions::default(),
    )
    .unwrap();
    assert_nothing_compared(&rep, "not below the value range 0e0", "-");
}

#[test]
fn the_verdict_is_exact_at_the_boundaries() {
    let expected = [DVec4::ZERO, DVec4::splat(0.25), DVec4::splat(0.125)];
    let actual: Vec<Vec4> = expected.iter().map(|c| c.as_vec4()).collect();
    let stats = diff(&expected, &actual, 0.0, None).unwrap();
    assert_eq!(stats.value_range, 0.25);
    assert_eq!(stats.pixels_compared, 3);
    let why = stats.nothing_compared(&Tolerance::new(0.25, 0)).unwrap();
    assert!(
        why.contains("2.5e-1 is not below the value range 2.5e-1"),
        "{why}"
    );
    assert_eq!(stats.nothing_compared(&Tolerance::new(0.2499, 0)), None);
    // Pixels allowed over: all three could be wrong with 3, not with 2.
    let why = stats.nothing_compared(&Tolerance::new(0.0, 3)).unwrap();
    assert!(
        why.contains("3 pixels are allowed over the tolerance, of 3 compared"),
        "{why}"
    );
    assert_eq!(stats.nothing_compared(&Tolerance::new(0.0, 2)), None);
    // The range is the widest channel's, not pooled across channels (colors under an alpha
    // of 1 do not make the range 1), and excluded pixels do not count.
    let expected = [
        DVec4::new(0.0, 0.5, 0.0, 1.0),
        DVec4::new(0.125, 0.5, 0.25, 1.0),
        DVec4::splat(9.0),
    ];
    let actual: Vec<Vec4> = expected.iter().map(|c| c.as_vec4()).collect();
    let stats = diff(&expected, &actual, 0.0, Some(&[false, false, true])).unwrap();
    assert_eq!((stats.value_range, stats.pixels_compared), (0.25, 2));
    let none = diff(&[], &[], 0.0, None).unwrap();
    assert!(
        none.nothing_compared(&Tolerance::EXACT)
            .unwrap()
            .starts_with("0 pixels compared")
    );
}

/// A configuration whose only error bound is the trivial one (the adjust UNORM strategy:
/// samples move by up to the value range) is not run against the gold for those filters: it
/// is listed as skipped, with the reason, and its nearest runs are still checked.
#[test]
fn a_configuration_without_a_bound_below_the_range_is_skipped_with_the_reason() {
    let opts = RunOptions {
        backend: Some("cpu-texunit-adjust".into()),
        ..RunOptions::default()
    };
    let sc = scene::canonical("triangle-r1").unwrap();
    let rep = run(
        &[sc],
        &mut meshcolors_conformance::backends::registry(),
        &opts,
    )
    .unwrap();
    // Every filter of the adjusted layout is skipped with the reason (nearest too: the share
    // of pixels reading an adjusted sample is not bounded), and nothing runs.
    assert!(rep.runs.is_empty());
    let skipped: Vec<&str> = rep.skipped.iter().map(|k| k.config.as_str()).collect();
    assert_eq!(
        skipped,
        [
            "hardware Rgba8Unorm nearest",
            "hardware Rgba8Unorm linear",
            "hardware Rgba8Unorm trilinear"
        ]
    );
    assert!(
        rep.skipped
            .iter()
            .all(|k| k.reason.starts_with("not checked against the gold"))
    );
}
