//! The registry contract: skipping on capabilities, unavailable backends, and the render
//! comparison with its silhouette allowance.

use std::sync::Arc;

use meshcolors::{Color, Error, Filter, FilterSet, MipChain, Requirements, Sampler};
use meshcolors_conformance::backends::{
    CoreExactSampler, CpuExact, CpuRaster, EXACT_F32, Entry, RenderBackend, RenderedImage,
    SamplerBackend, SamplerConfig, registry,
};
use meshcolors_conformance::{NamedTolerance, Required, RunKind, RunOptions, Scene, run, scene};

/// The exact sampler, claiming only some filters, or unavailable.
#[derive(Debug)]
struct Limited {
    filters: FilterSet,
    available: bool,
}

impl SamplerBackend for Limited {
    fn name(&self) -> &'static str {
        "limited"
    }
    fn probe(&self) -> Result<(), String> {
        if self.available {
            Ok(())
        } else {
            Err("limited: no device; install the driver".into())
        }
    }
    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = CpuExact.configs();
        c[0].info.backend = "limited".into();
        c[0].capabilities.filters = self.filters;
        c.truncate(1);
        c
    }
    fn build<'a>(
        &self,
        _config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        _requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        Ok(Box::new(CoreExactSampler::new(chain)))
    }
    fn tolerance(&self, _config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        EXACT_F32
    }
}

fn two_scenes() -> Vec<Scene> {
    vec![
        scene::canonical("triangle-r8-checker").unwrap(),
        scene::canonical("icosphere-mixed").unwrap(),
    ]
}

#[test]
fn a_backend_lacking_a_required_filter_is_skipped_with_the_reason() {
    let mut reg = vec![Entry::Sampler(Box::new(Limited {
        filters: FilterSet::of(&[Filter::Nearest, Filter::Linear]),
        available: true,
    }))];
    let rep = run(&two_scenes(), &mut reg, &RunOptions::default()).unwrap();
    // The checker scene needs nearest and linear only: it runs.
    assert_eq!(rep.runs.len(), 2);
    assert!(
        rep.runs
            .iter()
            .all(|r| r.scene == "triangle-r8-checker" && r.passed)
    );
    assert_eq!(rep.skipped.len(), 1);
    let s = &rep.skipped[0];
    assert_eq!(
        (s.scene.as_str(), s.backend.as_str()),
        ("icosphere-mixed", "limited")
    );
    assert!(s.reason.contains("trilinear"), "{}", s.reason);
}

#[test]
fn an_unavailable_backend_is_listed_with_its_reason_and_not_run() {
    let mut reg = vec![
        Entry::Sampler(Box::new(Limited {
            filters: FilterSet::ALL,
            available: false,
        })),
        Entry::Sampler(Box::new(CpuExact)),
    ];
    let rep = run(&two_scenes(), &mut reg, &RunOptions::default()).unwrap();
    assert_eq!(rep.unavailable.len(), 1);
    assert_eq!(rep.unavailable[0].backend, "limited");
    assert!(rep.unavailable[0].reason.contains("install"));
    assert!(rep.runs.iter().all(|r| r.backend == "cpu"));
    // All runs pass, but a run that requires every backend does not.
    assert!(rep.passed() && rep.passed_requiring(&Required::Nothing));
    assert!(!rep.passed_requiring(&Required::Every));
    // A list requires the backends it names, no others.
    assert!(!rep.passed_requiring(&Required::parse("cpu, limited")));
    assert!(rep.passed_requiring(&Required::parse("wgpu")));
    // Three cpu configurations.
    assert_eq!(rep.runs.len(), 3 * (2 + 3));
}

#[test]
fn backend_selection_by_name_and_unknown_names() {
    let opts = RunOptions {
        backend: Some("cpu-raster".into()),
        ..RunOptions::default()
    };
    let rep = run(&two_scenes(), &mut registry(), &opts).unwrap();
    assert!(!rep.runs.is_empty());
    assert!(rep.runs.iter().all(|r| r.kind == RunKind::Render));
    let opts = RunOptions {
        backend: Some("nosuch".into()),
        ..RunOptions::default()
    };
    let e = run(&two_scenes(), &mut registry(), &opts).unwrap_err();
    assert!(e.to_string().contains("cpu-raster"), "{e}");
}

/// A renderer: the CPU one, then a change on some pixels.
#[derive(Debug)]
enum Perturb {
    /// Every pixel within 1 px of a face change gets a wrong color.
    Silhouette,
    /// One pixel away from any face change gets a wrong color.
    OneInterior,
    /// The image is one row short.
    WrongSize,
    /// The backend fails.
    Fails,
}

#[derive(Debug)]
struct Perturbed(Perturb);

impl RenderBackend for Perturbed {
    fn name(&self) -> &'static str {
        "perturbed"
    }
    fn probe(&self) -> Result<(), String> {
        Ok(())
    }
    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = CpuRaster.configs();
        c[0].info.backend = "perturbed".into();
        c
    }
    fn render(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error> {
        let mut img = CpuRaster.render(config, scene, filter)?;
        let edges = scene.gbuffer.edge_mask();
        match self.0 {
            Perturb::Silhouette => {
                for (p, &e) in img.pixels.iter_mut().zip(&edges) {
                    if e {
                        *p = Color::new(1.0, 0.0, 1.0, 1.0);
                    }
                }
            }
            Perturb::OneInterior => {
                let n = (0..edges.len())
                    .find(|&n| !edges[n] && scene.gbuffer.pixels[n].is_some())
                    .unwrap();
                img.pixels[n] += Color::splat(0.25);
            }
            Perturb::WrongSize => {
                img.height -= 1;
                img.pixels.truncate((img.width * img.height) as usize);
            }
            Perturb::Fails => return Err(Error::Backend("device lost".into())),
        }
        Ok(img)
    }
    fn tolerance(&self, _config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        EXACT_F32
    }
}

fn render_report(p: Perturb) -> meshcolors_conformance::Report {
    let scenes = vec![scene::canonical("icosphere-mixed").unwrap()];
    let mut reg = vec![Entry::Render(Box::new(Perturbed(p)))];
    run(&scenes, &mut reg, &RunOptions::default()).unwrap()
}

#[test]
fn silhouette_differences_are_counted_separately_and_pass() {
    let rep = render_report(Perturb::Silhouette);
    assert_eq!(rep.runs.len(), 3);
    for r in &rep.runs {
        assert!(r.passed, "{}", r.message);
        let sil = r.silhouette_pixels.unwrap();
        assert!(sil > 1000, "{sil}");
        assert_eq!(r.silhouette_over, Some(sil));
        assert_eq!(r.pixels_compared + sil, 256 * 256);
    }
}

#[test]
fn an_interior_difference_fails_the_render_run() {
    let rep = render_report(Perturb::OneInterior);
    for r in &rep.runs {
        assert!(!r.passed);
        assert_eq!(r.pixels_over, 1);
        assert!((r.max_abs_error - 0.25).abs() < 1e-5, "{}", r.max_abs_error);
        assert!(
            r.images.strip.is_none(),
            "no images without an output folder"
        );
    }
}

#[test]
fn a_wrong_size_or_a_backend_error_is_a_failed_run_not_a_crash() {
    for p in [Perturb::WrongSize, Perturb::Fails] {
        let rep = render_report(p);
        assert_eq!(rep.runs.len(), 3);
        for r in &rep.runs {
            assert!(!r.passed);
            assert!(r.error.is_some(), "{}", r.message);
        }
    }
}

#[test]
fn canonical_scenes_declare_what_they_need() {
    let s = scene::all_canonical().unwrap();
    let by = |n: &str| s.iter().find(|x| x.name == n).unwrap();
    let a = by("triangle-r1");
    assert_eq!(a.requirements.max_resolution.get(), 1);
    assert!(!a.requirements.mips && !a.requirements.hdr());
    let b = by("triangle-r8-checker");
    assert_eq!(
        b.requirements.filters,
        FilterSet::of(&[Filter::Nearest, Filter::Linear])
    );
    assert!(!b.requirements.mips);
    let c = by("icosphere-mixed");
    assert!(c.requirements.mips && !c.requirements.hdr());
    assert_eq!(c.requirements.max_resolution.get(), 32);
    // Both magnification and minification, with background above the horizon.
    assert!(c.queries.iter().any(|q| q.lod < -1.0));
    assert!(c.queries.iter().any(|q| q.lod > 1.0));
    assert!(c.gbuffer.covered() < 256 * 256);
    // Mixed resolutions 4..32 on a closed mesh: every edge has exactly two faces.
    let topo = c.chain.topology();
    assert!((0..topo.edge_count()).all(|e| topo.edge_faces(e).len() == 2));
    let mut rs: Vec<u32> = (0..topo.face_count())
        .map(|f| c.chain.resolution(f).get())
        .collect();
    rs.sort_unstable();
    rs.dedup();
    assert_eq!(rs, vec![4, 8, 16, 32]);
    let d = by("hdr-plane");
    assert!(d.requirements.hdr() && d.requirements.mips);
    assert!(scene::canonical("nosuch").is_err());
}

/// The exact sampler, with a result that changes from one call to the next.
#[derive(Debug)]
struct Flaky;

#[derive(Debug)]
struct FlakySampler<'a> {
    inner: CoreExactSampler<'a>,
    calls: u32,
}

impl Sampler for FlakySampler<'_> {
    fn info(&self) -> meshcolors::SamplerInfo {
        let mut i = self.inner.info();
        i.backend = "flaky".into();
        i
    }
    fn capabilities(&self) -> &meshcolors::Capabilities {
        self.inner.capabilities()
    }
    fn sample(
        &mut self,
        filter: Filter,
        queries: &[meshcolors::Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        self.inner.sample(filter, queries, out)?;
        // Each call a little different, as a race in a backend would be.
        self.calls += 1;
        out[0].x += 1e-3 * self.calls as f32;
        Ok(())
    }
}

impl SamplerBackend for Flaky {
    fn name(&self) -> &'static str {
        "flaky"
    }
    fn probe(&self) -> Result<(), String> {
        Ok(())
    }
    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = CpuExact.configs();
        c.truncate(1);
        c[0].info.backend = "flaky".into();
        c
    }
    fn build<'a>(
        &self,
        _config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        _requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        Ok(Box::new(FlakySampler {
            inner: CoreExactSampler::new(chain),
            calls: 0,
        }))
    }
    fn tolerance(&self, _config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        EXACT_F32
    }
}

#[test]
fn a_sampler_whose_repeated_calls_differ_fails() {
    let scenes = vec![scene::canonical("triangle-r1").unwrap()];
    let mut reg = vec![Entry::Sampler(Box::new(Flaky))];
    let rep = run(&scenes, &mut reg, &RunOptions::default()).unwrap();
    assert_eq!(rep.runs.len(), 3);
    for r in &rep.runs {
        assert!(!r.passed);
        assert!(
            r.error.as_deref().unwrap().contains("different results"),
            "{:?}",
            r.error
        );
    }
}

#[test]
fn a_required_list_names_the_backends_it_requires() {
    let r = Required::parse("wgpu, vulkan-render");
    assert!(r.requires("wgpu") && r.requires("vulkan-render"));
    assert!(!r.requires("wgpu-render") && !r.requires("vulkan") && !r.requires("cpu"));
    assert_eq!(Required::parse(""), Required::Nothing);
    assert_eq!(Required::parse("0"), Required::Nothing);
    assert_eq!(Required::parse("1"), Required::Every);
}
