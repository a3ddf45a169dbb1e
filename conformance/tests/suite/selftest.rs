use meshcolors_conformance::backends::Entry;
use meshcolors_conformance::selftest::{Broken, FakeHardware, Fault, HwFault, self_test};
use meshcolors_conformance::{RunOptions, run, scene};

#[test]
fn deliberately_wrong_samplers_fail_the_diff() {
    let scenes = scene::all_canonical().unwrap();
    let st = self_test(&scenes, &RunOptions::default()).unwrap();
    assert!(st.passed, "{:?}", st.detected);
    let all = &st.report.runs;
    let runs = |b: &'static str| all.iter().filter(move |r| r.backend == b);
    // The reference passes everything.
    assert!(runs("cpu").count() == 3 * 11 && runs("cpu").all(|r| r.passed));
    // A barycentric offset of 1/64 shows everywhere, far above f32 rounding.
    assert_eq!(runs("broken-shift").count(), 11);
    for r in runs("broken-shift") {
        assert!(!r.passed, "{} {}", r.scene, r.filter);
        assert!(r.max_abs_error > 1e-3);
    }
    // Reading one level too coarse shows only where levels are read: not on the two
    // magnified triangles, always on the minified scenes.
    for r in runs("broken-lod") {
        let magnified = r.scene.starts_with("triangle");
        assert_eq!(r.passed, magnified, "{} {}", r.scene, r.filter);
    }
    // The fake GPU without a fault calibrates to its own rule: bit-exact on every run.
    assert!(runs(FakeHardware::REFERENCE).count() > 0);
    for r in runs(FakeHardware::REFERENCE) {
        assert!(r.passed, "{}", r.message);
        assert_eq!(r.model_pixels_differing, Some(0), "{}", r.message);
    }
    // Each hardware fault is calibrated through the faulty path like a real GPU would be, so
    // no modelled rule has its bits and every model diff fails, whatever the gold diff says.
    for f in HwFault::ALL
        .into_iter()
        .filter(|&f| f != HwFault::WrongPage)
    {
        assert!(runs(f.name()).count() > 0);
        for r in runs(f.name()) {
            assert!(!r.passed, "{} {} {}", f.name(), r.scene, r.filter);
            assert!(
                r.message.contains("no modelled rule matches"),
                "{}: {}",
                f.name(),
                r.message
            );
        }
    }
    // A wrong page shows only where there is another page: the calibration probes fit one
    // (so it calibrates clean), the icosphere does not, and there the model diff fails.
    for r in runs(HwFault::WrongPage.name()) {
        let paged = r.scene == "icosphere-mixed";
        assert_eq!(r.passed, !paged, "{} {}: {}", r.scene, r.filter, r.message);
        if paged {
            assert!(
                r.message.contains("differ from the CPU texture-unit model"),
                "{}",
                r.message
            );
        }
    }
}

#[test]
fn a_failure_writes_a_strip_and_names_it() {
    let dir = crate::tmp_dir("selftest-strip");
    let scenes = vec![scene::canonical("triangle-r8-checker").unwrap()];
    let mut reg = vec![Entry::Sampler(Box::new(Broken(Fault::ShiftedBarycentrics)))];
    let opts = RunOptions {
        backend: None,
        out_dir: Some(dir.clone()),
        progress: false,
        ..RunOptions::default()
    };
    let rep = run(&scenes, &mut reg, &opts).unwrap();
    assert!(!rep.passed());
    for r in &rep.runs {
        let strip = r.images.strip.as_deref().unwrap();
        assert!(r.message.contains(strip), "{}", r.message);
        assert!(r.message.contains("--scene triangle-r8-checker"));
        let img = image::open(dir.join(strip)).unwrap();
        assert_eq!((img.width(), img.height()), (3 * 256 + 2 * 4, 256));
    }
}
