use serde_json::Value;

use meshcolors_conformance::backends::{CpuExact, CpuRaster, Entry, registry};
use meshcolors_conformance::{RunOptions, report, run, scene};

#[test]
fn results_json_has_one_record_per_run_with_the_documented_fields() {
    let dir = crate::tmp_dir("results");
    let scenes = vec![
        scene::canonical("triangle-r1").unwrap(),
        scene::canonical("triangle-r8-checker").unwrap(),
    ];
    let opts = RunOptions {
        backend: None,
        out_dir: Some(dir.clone()),
        progress: false,
        ..RunOptions::default()
    };
    // The CPU entries only: the schema is the suite's, and GPU backends have their own tests.
    let mut reg = vec![
        Entry::Sampler(Box::new(CpuExact)),
        Entry::Render(Box::new(CpuRaster)),
    ];
    let rep = run(&scenes, &mut reg, &opts).unwrap();
    report::write(&rep, &dir).unwrap();
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(v["version"], report::RESULTS_VERSION);
    assert_eq!(v["passed"], true);
    let runs = v["runs"].as_array().unwrap();
    // 3 + 2 filters, on the cpu sampler's three configurations (parallel, sequential, gold
    // rounded) and the cpu-raster renderer.
    assert_eq!(runs.len(), 3 * 5 + 5);
    assert_eq!(runs.len(), rep.runs.len());
    for r in runs {
        for key in [
            "scene", "backend", "path", "filter", "format", "kind", "message",
        ] {
            assert!(r[key].is_string(), "{key} in {r}");
        }
        for key in [
            "max_abs_error",
            "rms_error",
            "samples_per_second",
            "seconds",
        ] {
            assert!(r[key].as_f64().is_some_and(|x| x >= 0.0), "{key} in {r}");
        }
        assert!(r["pixels_over"].is_u64());
        assert!(r["passed"].is_boolean());
        let t = &r["tolerance"];
        assert!(t["max_diff"].is_f64() && t["max_pixels"].is_u64() && t["name"].is_string());
        assert!(t["reasons"].is_array());
        for img in ["expected", "actual", "mask"] {
            let f = r["images"][img].as_str().unwrap();
            assert!(dir.join(f).is_file(), "{f}");
        }
        assert!(r["images"]["strip"].is_null());
        let kind = r["kind"].as_str().unwrap();
        assert!(kind == "sample" || kind == "render");
        assert_eq!(r["silhouette_pixels"].is_u64(), kind == "render");
        // No GPU hardware path here: the model diff's fields are present and null.
        for key in [
            "model",
            "model_max_abs_error",
            "model_pixels_over",
            "model_pixels_differing",
            "model_tolerance",
        ] {
            assert!(r.get(key).is_some_and(Value::is_null), "{key} in {r}");
        }
    }
    assert!(v["unavailable"].is_array() && v["skipped"].is_array());
    assert_eq!(v["scenes"].as_array().unwrap().len(), 2);
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for r in &rep.runs {
        assert!(html.contains(r.images.actual.as_deref().unwrap()));
        assert!(html.contains(r.images.mask.as_deref().unwrap()));
    }
    // The table has a header, one line per run, and a summary.
    let table = report::table(&rep);
    assert_eq!(table.lines().count(), 1 + rep.runs.len() + 1);
    assert!(table.ends_with("20 runs, 20 passed, 0 failed\n"));
}

#[test]
fn pngs_decode_at_the_image_size() {
    let dir = crate::tmp_dir("pngs");
    let scenes = vec![scene::canonical("hdr-plane").unwrap()];
    let opts = RunOptions {
        backend: Some("cpu".into()),
        out_dir: Some(dir.clone()),
        progress: false,
        ..RunOptions::default()
    };
    let rep = run(&scenes, &mut registry(), &opts).unwrap();
    let r = &rep.runs[0];
    for f in [&r.images.expected, &r.images.actual, &r.images.mask] {
        let img = image::open(dir.join(f.as_deref().unwrap())).unwrap();
        assert_eq!((img.width(), img.height()), (256, 256));
    }
}

#[test]
fn every_run_has_its_own_image_files() {
    let dir = crate::tmp_dir("unique-files");
    let scenes = vec![scene::canonical("triangle-r8-checker").unwrap()];
    let opts = RunOptions {
        backend: Some("cpu".into()),
        out_dir: Some(dir),
        progress: false,
        ..RunOptions::default()
    };
    let rep = run(&scenes, &mut registry(), &opts).unwrap();
    let mut files: Vec<&str> = rep
        .runs
        .iter()
        .flat_map(|r| [r.images.actual.as_deref(), r.images.mask.as_deref()])
        .map(Option::unwrap)
        .collect();
    let n = files.len();
    files.sort_unstable();
    files.dedup();
    assert_eq!(files.len(), n, "{files:?}");
}
