//! The grazing-angle scene and the anisotropic runs: what the scene declares, the exact path
//! checked within its bound, the model measured, and a wrong anisotropic path failing.

use std::sync::Arc;

use glam::DVec3;
use meshcolors::anisotropic::{self, AnisotropicOptions, FootprintQuery};
use meshcolors::{Error, Filter, MipChain, Requirements, Sampler};
use meshcolors_conformance::anisotropic::{
    Check, FILTER, Filtered, Method, NO_FOOTPRINTS, footprints,
};
use meshcolors_conformance::backends::{CpuExact, Entry, SamplerBackend, SamplerConfig, registry};
use meshcolors_conformance::{NamedTolerance, RunKind, RunOptions, Scene, Tolerance, run, scene};

fn grazing() -> Scene {
    scene::canonical("grazing-plane").unwrap()
}

#[test]
fn the_grazing_plane_is_seen_at_80_degrees_or_more_and_needs_anisotropic_filtering() {
    let sc = grazing();
    assert!(scene::ANISOTROPIC.contains(&"grazing-plane"));
    assert!(!scene::CANONICAL.contains(&"grazing-plane"));
    let options = sc
        .anisotropic
        .expect("the scene declares its anisotropic need");
    assert_eq!(options, AnisotropicOptions::default());
    assert!(sc.queries.len() > 10_000, "{} pixels", sc.queries.len());
    let eye = scene::GRAZING_EYE.as_dvec3();
    let topo = sc.chain.topology();
    let fps = footprints(&sc);
    assert_eq!(fps.len(), sc.queries.len());
    let (mut clamped, mut thin, mut crossing, mut minified) = (0, 0, 0, 0);
    for (q, f) in sc.queries.iter().zip(&fps) {
        // The footprints are the queries' pixels, in the same order.
        assert_eq!((q.face, q.bary), (f.face, f.bary));
        let v = topo.face(f.face);
        let p: DVec3 = (0..3)
            .map(|k| sc.mesh.positions[v[k] as usize].as_dvec3() * f64::from(f.bary[k]))
            .sum();
        let ray = (p - eye).normalize();
        let degrees = ray.z.abs().acos().to_degrees();
        assert!(degrees >= scene::GRAZING_MIN_DEGREES, "{degrees} at {p}");
        let set = anisotropic::probes(&sc.chain, f, &options).unwrap();
        let el = set.ellipse;
        clamped += usize::from(el.major > el.minor * f64::from(options.max_anisotropy()));
        thin += usize::from(el.major > 4.0 * el.minor);
        crossing += usize::from(set.crossings() > 0);
        minified += usize::from(q.lod > 1.0);
    }
    let n = fps.len();
    // Long thin footprints everywhere, the clamp reached at the far end, trilinear reading
    // coarse levels, and both pixels whose footprint crosses an edge and pixels whose stays.
    assert!(thin > n * 9 / 10, "{thin} of {n} thinner than 1:4");
    assert!(clamped > n / 20, "{clamped} of {n} past the clamp");
    assert!(
        minified > n / 2,
        "{minified} of {n} read level 1 or coarser"
    );
    assert!(
        crossing > n / 5 && crossing < n * 4 / 5,
        "{crossing} of {n}"
    );
}

fn run_on(backend: &str) -> meshcolors_conformance::Report {
    let opts = RunOptions {
        backend: Some(backend.into()),
        ..RunOptions::default()
    };
    run(&[grazing()], &mut registry(), &opts).unwrap()
}

#[test]
fn the_exact_path_is_checked_within_its_bound_and_trilinear_is_measured() {
    let rep = run_on("cpu");
    assert!(rep.passed());
    let checked: Vec<_> = rep.runs.iter().filter(|r| r.filter == FILTER).collect();
    assert_eq!(checked.len(), 3);
    for r in &checked {
        assert!(r.passed && r.nothing_compared.is_none(), "{}", r.message);
        assert!(r.pixels_compared > 10_000);
        // The bound: the exact f32 bound at R = 16 plus one rounding (or half an ulp).
        assert!(r.tolerance.tolerance.max_diff < 5e-6, "{:?}", r.tolerance);
        assert!(r.max_abs_error <= f64::from(r.tolerance.tolerance.max_diff));
    }
    assert_eq!(rep.anisotropic.len(), 6);
    for a in &rep.anisotropic {
        assert!(a.passed && a.error.is_none(), "{}", a.message);
        assert_eq!(
            a.measured.is_some(),
            a.filter == "trilinear",
            "{}",
            a.method
        );
        assert!(a.cost_vs_trilinear.is_some());
        if a.filter == "trilinear" {
            // What the scene is for: trilinear is far from the anisotropic gold.
            assert!(a.rms_error > 0.03, "{}", a.message);
            assert_eq!(a.cost_vs_trilinear, Some(1.0));
        } else {
            // Up to 16 probes of up to 2 levels each.
            let reads = a.level_reads_per_pixel.unwrap();
            assert!((4.0..=32.0).contains(&reads), "{reads}");
        }
    }
}

#[test]
fn the_model_is_measured_with_both_placements_of_the_proposed_change() {
    let rep = run_on("cpu-texunit");
    assert!(rep.passed());
    // No checked run of the model: its anisotropic filtering has no derived bound.
    assert!(rep.runs.iter().all(|r| r.filter != FILTER));
    let of = |format: &str, method: &str| {
        rep.anisotropic
            .iter()
            .find(|a| a.format == format && a.method.contains(method))
            .unwrap_or_else(|| panic!("{format} {method}"))
    };
    for format in ["Rgba32Float", "Rgba16Float", "Rgba8Unorm"] {
        let tri = of(format, "trilinear");
        let plain = of(format, "plain hardware");
        let clamped = of(format, "clamped to the triangle");
        let discard = of(format, "discarded");
        for a in [tri, plain, clamped, discard] {
            assert!(a.measured.is_some() && a.tolerance.is_none());
            assert!(a.passed && a.error.is_none(), "{}", a.message);
            assert!(a.message.starts_with("measured"), "{}", a.message);
        }
        // Where all its probes stay in the face the three placements read the same texels,
        // and anisotropic hardware is far closer to the exact path than trilinear there.
        assert_eq!(plain.rms_in_face, clamped.rms_in_face);
        assert_eq!(plain.rms_in_face, discard.rms_in_face);
        assert!(plain.rms_in_face < tri.rms_in_face / 4.0, "{format}");
        // Near edges they differ.
        assert_ne!(plain.rms_crossing, clamped.rms_crossing);
    }
    let skipped = run_on("cpu-raster");
    assert!(
        skipped
            .skipped
            .iter()
            .any(|s| s.config.ends_with(FILTER) && s.reason == NO_FOOTPRINTS),
        "{:?}",
        skipped.skipped
    );
}

/// The exact sampler with a faulty anisotropic path.
#[derive(Debug)]
struct Faulty(Fault);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// Half the anisotropy clamp, claiming the exact path's bound.
    HalfClamp,
    /// A measured method that errs.
    Errs,
    /// A measured method whose second call differs.
    Unrepeatable,
    /// A measured method with a NaN.
    Nan,
}

impl SamplerBackend for Faulty {
    fn name(&self) -> &'static str {
        "faulty"
    }
    fn probe(&self) -> Result<(), String> {
        Ok(())
    }
    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = CpuExact.configs();
        c.truncate(1);
        c[0].info.backend = "faulty".into();
        c
    }
    fn build<'a>(
        &self,
        _config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        CpuExact.build(&CpuExact.configs()[0], chain, requirements)
    }
    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        CpuExact.tolerance(config, filter)
    }
    fn anisotropic(
        &self,
        _config: &SamplerConfig,
        scene: &Scene,
        options: &AnisotropicOptions,
    ) -> Result<Vec<Method>, String> {
        let fault = self.0;
        let half = AnisotropicOptions::new(options.max_anisotropy() / 2.0, options.probes())
            .map_err(|e| e.to_string())?;
        let bound = meshcolors_conformance::anisotropic::exact_f32_anisotropic_bound(scene);
        let mut calls = 0;
        let run = Box::new(move |sc: &Scene, qs: &[FootprintQuery]| {
            calls += 1;
            let mut colors = Vec::with_capacity(qs.len());
            for q in qs {
                colors.push(anisotropic::sample(&sc.chain, q, &half)?);
            }
            match fault {
                Fault::Errs => return Err(Error::Backend("the device was lost".into())),
                Fault::Unrepeatable if calls == 2 => colors[7].x += 0.25,
                Fault::Nan => colors[3].y = f32::NAN,
                _ => {}
            }
            Ok(Filtered {
                colors,
                seconds: 1e-3,
                level_reads: None,
            })
        });
        let check = if fault == Fault::HalfClamp {
            Check::Bound(NamedTolerance {
                name: "the exact bound",
                tolerance: Tolerance::new(bound, 0),
            })
        } else {
            Check::Measured("a test".into())
        };
        Ok(vec![Method {
            filter: FILTER,
            name: "faulty".into(),
            kind: RunKind::Sample,
            check,
            run,
        }])
    }
}

#[test]
fn a_wrong_anisotropic_path_fails_the_suite() {
    let sc = grazing();
    // The fault is visible: a clamp of 8 is far from one of 16 on this scene.
    let fps = footprints(&sc);
    let half = AnisotropicOptions::new(8.0, anisotropic::ProbeRule::Ratio).unwrap();
    let differs = fps.iter().any(|q| {
        let a = anisotropic::sample(&sc.chain, q, &half).unwrap();
        let b = anisotropic::sample(&sc.chain, q, &AnisotropicOptions::default()).unwrap();
        (a - b).abs().max_element() > 1e-3
    });
    assert!(differs);
    for fault in [
        Fault::HalfClamp,
        Fault::Errs,
        Fault::Unrepeatable,
        Fault::Nan,
    ] {
        let mut reg = vec![Entry::Sampler(Box::new(Faulty(fault)))];
        let rep = run(std::slice::from_ref(&sc), &mut reg, &RunOptions::default()).unwrap();
        assert!(!rep.passed(), "{fault:?}");
        let a = &rep.anisotropic[0];
        assert!(
            !a.passed && a.message.starts_with("FAILED"),
            "{fault:?}: {}",
            a.message
        );
        if fault == Fault::HalfClamp {
            let r = rep.runs.iter().find(|r| r.filter == FILTER).unwrap();
            assert!(!r.passed && r.pixels_over > 0, "{}", r.message);
        } else {
            assert!(a.error.is_some(), "{fault:?}");
        }
    }
}

#[test]
fn a_render_is_compared_up_to_the_outline_only() {
    let sc = grazing();
    let outline = meshcolors_conformance::anisotropic::outline_mask(&sc);
    let edges = sc.gbuffer.edge_mask();
    // The outline is where coverage changes: part of the silhouette allowance of the filter
    // runs, which also leaves out every edge between faces.
    assert!(outline.iter().zip(&edges).all(|(o, e)| !o || *e));
    assert!(outline.iter().any(|&o| o));
    let inner = edges
        .iter()
        .zip(&outline)
        .filter(|&(e, o)| *e && !*o)
        .count();
    // A quarter of the plane lies within a pixel of a face edge: those pixels are compared.
    assert!(
        inner > sc.queries.len() / 4,
        "{inner} of {}",
        sc.queries.len()
    );
}
