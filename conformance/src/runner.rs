//! Running every (scene, backend configuration, filter) and recording the result.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use glam::{DVec4, Vec4};
use meshcolors::{Color, Error, Filter, Sampler};
use meshcolors_cpu::TextureUnitSampler;
use serde::Serialize;

use crate::HarnessError;
use crate::backends::{Entry, GoldReference, RenderBackend, SamplerBackend, SamplerConfig, gold};
use crate::diff::{DiffStats, diff};
use crate::model_reference::ModelReference;
use crate::output::{Picture, file_part};
use crate::scene::{BACKGROUND, Scene};
use crate::tolerance::{AppliedTolerance, NamedTolerance};

/// What to run and where to write.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Only the backend of this name (`None`: every backend).
    pub backend: Option<String>,
    /// Where PNGs go (`None`: no images are written).
    pub out_dir: Option<PathBuf>,
    /// Print progress to stderr.
    pub progress: bool,
    /// The failures declared per device ([`crate::expected`]; default: its
    /// [`EXPECTED_FAILURES`](crate::expected::EXPECTED_FAILURES)).
    pub expected_failures: &'static [crate::expected::ExpectedFailure],
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            backend: None,
            out_dir: None,
            progress: false,
            expected_failures: crate::expected::EXPECTED_FAILURES,
        }
    }
}

/// Whether a run fed queries to a sampler or had a backend render the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunKind {
    /// The suite's queries through [`meshcolors::Sampler::sample`].
    Sample,
    /// A whole frame from a [`RenderBackend`].
    Render,
}

/// Image files of one run, relative to the output folder.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RunImages {
    /// The gold reference.
    pub expected: Option<String>,
    /// The backend's result.
    pub actual: Option<String>,
    /// The error mask.
    pub mask: Option<String>,
    /// `expected | mask | actual`, written on failure.
    pub strip: Option<String>,
}

/// The result of one run: one scene, one backend configuration, one filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// Scene name.
    pub scene: String,
    /// Backend name.
    pub backend: String,
    /// Sample or render.
    pub kind: RunKind,
    /// `"exact"` or `"hardware"`.
    pub path: String,
    /// `"nearest"`, `"linear"` or `"trilinear"`.
    pub filter: String,
    /// The texel format of a hardware path, `"f32"` for the exact path's shared storage.
    pub format: String,
    /// The configuration's detail string.
    pub detail: String,
    /// Largest absolute channel error (`null` in JSON when infinite or when the run errored).
    pub max_abs_error: f64,
    /// Largest absolute error per channel, RGBA.
    pub max_abs_error_channel: [f64; 4],
    /// RMS error over every channel of every compared pixel.
    pub rms_error: f64,
    /// Pixels compared.
    pub pixels_compared: usize,
    /// Compared pixels over the tolerance's `max_diff`.
    pub pixels_over: usize,
    /// Render runs: pixels within 1 px of a face-id change, left out of the comparison.
    pub silhouette_pixels: Option<usize>,
    /// Render runs: how many of those differ by more than `max_diff` (reported, not failing).
    pub silhouette_over: Option<usize>,
    /// The limit.
    pub tolerance: AppliedTolerance,
    /// GPU hardware-path sample runs: the CPU texture-unit model of the same configuration
    /// ([`crate::model_reference`], [`meshcolors_cpu::TextureUnitConfig::name`]) that the
    /// run is also diffed against; `null` for every other run.
    pub model: Option<String>,
    /// Largest absolute channel difference from the model (`null`: no model diff).
    pub model_max_abs_error: Option<f64>,
    /// Compared pixels differing from the model by more than `model_tolerance.max_diff`.
    pub model_pixels_over: Option<usize>,
    /// Compared pixels whose bits differ from the model's at all.
    pub model_pixels_differing: Option<usize>,
    /// The limit of the model diff (scene overrides do not apply: they are about the gold).
    pub model_tolerance: Option<AppliedTolerance>,
    /// Why the comparison with the gold could not have failed, when it could not: no pixel
    /// compared, or a tolerance not below the range of the gold values compared
    /// ([`DiffStats::nothing_compared`]). Such a run fails: a suite that compares nothing
    /// must not pass.
    pub nothing_compared: Option<String>,
    /// Whether `pixels_over <= tolerance.allowed(pixels_compared)`, something was compared
    /// (`nothing_compared` is `null`), the model diff (when there is one) within
    /// `model_tolerance`, and the backend did not fail.
    pub passed: bool,
    /// Samples (or pixels, for a render) computed.
    pub samples: usize,
    /// Seconds the backend took (sampling or rendering only; for a sample run the best of 2
    /// to 5 identical calls).
    pub seconds: f64,
    /// `samples / seconds`.
    pub samples_per_second: f64,
    /// The backend's error, when it failed instead of answering.
    pub error: Option<String>,
    /// Image files.
    pub images: RunImages,
    /// A one-line verdict; on failure it names the strip image.
    pub message: String,
    /// Set when the run failed as declared for its device ([`crate::expected`]): what it
    /// fails until. Such a run counts as passed; its `message` keeps the failure.
    pub expected_failure: Option<String>,
    /// A render whose backend reported the queries its fragments filtered: the sampling and
    /// rasterization checks ([`crate::raster_split`]).
    pub raster: Option<crate::raster_split::RasterSplit>,
}

/// A backend that cannot run here.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unavailable {
    /// Its name.
    pub backend: String,
    /// Why, and what would fix it.
    pub reason: String,
}

/// A (scene, configuration) pair not run because the configuration lacks a requirement, or
/// a (scene, configuration, filter) run that the gold cannot check
/// ([`SamplerBackend::unchecked`](crate::backends::SamplerBackend::unchecked)).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    /// Scene name.
    pub scene: String,
    /// Backend name.
    pub backend: String,
    /// Path and format of the configuration (and the filter, for an unchecked run).
    pub config: String,
    /// What [`meshcolors::Capabilities::check`] said, or why the run cannot be checked.
    pub reason: String,
}

/// A scene, as the report describes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneSummary {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Faces.
    pub faces: u32,
    /// Largest resolution.
    pub max_resolution: u32,
    /// Filters it runs.
    pub filters: Vec<String>,
    /// Whether it reads coarser levels.
    pub mips: bool,
    /// Whether it holds HDR values.
    pub hdr: bool,
    /// Covered pixels (= queries per run).
    pub covered_pixels: usize,
    /// Smallest and largest finite lod of its queries.
    pub lod_range: [f32; 2],
    /// Gold reference throughput, samples per second (all filters together).
    pub gold_samples_per_second: f64,
}

/// Everything a run of the suite found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Who computed the gold reference.
    pub gold: String,
    /// The scenes.
    pub scenes: Vec<SceneSummary>,
    /// One record per run.
    pub runs: Vec<RunRecord>,
    /// Backends that cannot run here.
    pub unavailable: Vec<Unavailable>,
    /// (scene, configuration) pairs skipped for a missing capability.
    pub skipped: Vec<Skipped>,
    /// The hardware path's layout per scene (memory, seams), when a `cpu-texunit` backend ran.
    pub layouts: Vec<crate::cpu_texture_unit::LayoutRecord>,
    /// The bake report ([`crate::bake_report`]), when it ran (the binary's default run);
    /// empty otherwise.
    pub bake: crate::bake_report::BakeReport,
    /// The anisotropic methods of the scenes that need anisotropic filtering
    /// ([`crate::anisotropic`]): checked and measured; the checked ones are also in `runs`.
    pub anisotropic: Vec<crate::anisotropic::AnisotropicRecord>,
}

impl Report {
    /// Whether every run passed.
    pub fn passed(&self) -> bool {
        self.runs.iter().all(|r| r.passed) && self.anisotropic.iter().all(|a| a.passed)
    }

    /// The runs that failed.
    pub fn failures(&self) -> impl Iterator<Item = &RunRecord> {
        self.runs.iter().filter(|r| !r.passed)
    }

    /// [`Report::passed`], and no backend unavailable that `required` names: with
    /// `MESHCOLORS_REQUIRE_GPU` set ([`required_backends`]) a missing adapter fails the suite
    /// instead of silently running fewer backends.
    pub fn passed_requiring(&self, required: &Required) -> bool {
        self.passed()
            && !self
                .unavailable
                .iter()
                .any(|u| required.requires(&u.backend))
    }
}

/// Which backends must be available, from `MESHCOLORS_REQUIRE_GPU`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Required {
    /// Unset (or empty): an unavailable backend is listed, not a failure.
    Nothing,
    /// `1`: every backend.
    Every,
    /// A comma-separated list of backend names (`wgpu,vulkan,vulkan-render`): on a device that
    /// some entries cannot use (GL only: no Vulkan driver, no `Rgba32Float` render target),
    /// the others are required.
    These(Vec<String>),
}

impl Required {
    /// Parses the variable's value.
    pub fn parse(value: &str) -> Required {
        match value.trim() {
            "" | "0" => Required::Nothing,
            "1" => Required::Every,
            list => Required::These(
                list.split(',')
                    .map(|n| n.trim().to_string())
                    .filter(|n| !n.is_empty())
                    .collect(),
            ),
        }
    }

    /// Whether backend `name` must be available.
    pub fn requires(&self, name: &str) -> bool {
        match self {
            Required::Nothing => false,
            Required::Every => true,
            Required::These(names) => names.iter().any(|n| n == name),
        }
    }
}

/// `Ok` unless `MESHCOLORS_EXPECT_ADAPTER` is set and `description` (a GPU backend's device,
/// as its reports name it) does not contain it: a CI pass meant for one device (`Gl`,
/// `SwiftShader`) fails when wgpu or the loader picked another one instead of quietly testing
/// the wrong device.
pub fn expect_adapter(description: &str) -> Result<(), String> {
    match std::env::var("MESHCOLORS_EXPECT_ADAPTER") {
        Ok(want) if !want.is_empty() && !description.contains(want.as_str()) => Err(format!(
            "the device is {description}, but MESHCOLORS_EXPECT_ADAPTER={want}"
        )),
        _ => Ok(()),
    }
}

/// What the environment requires (`MESHCOLORS_REQUIRE_GPU`, see [`Required`]).
pub fn required_backends() -> Required {
    std::env::var("MESHCOLORS_REQUIRE_GPU").map_or(Required::Nothing, |v| Required::parse(&v))
}

fn config_label(c: &SamplerConfig) -> (String, String) {
    let format = c
        .info
        .format
        .map_or_else(|| "f32".to_string(), |f| f.name().to_string());
    (c.info.path.name().to_string(), format)
}

struct Ctx<'a> {
    opts: &'a RunOptions,
    done: usize,
    total: usize,
}

impl Ctx<'_> {
    fn progress(&mut self, what: &str) {
        self.done += 1;
        if self.opts.progress {
            eprintln!("[{}/{}] {what}", self.done, self.total);
        }
    }
}

/// The gold colors of one scene and filter, per query and as an image.
struct GoldImage {
    filter: Filter,
    per_query: Vec<DVec4>,
    image: Vec<DVec4>,
    file: Option<String>,
}

fn save(opts: &RunOptions, rel: &str, pic: &Picture) -> Result<Option<String>, HarnessError> {
    match &opts.out_dir {
        Some(dir) => {
            pic.save(&dir.join(rel))?;
            Ok(Some(rel.to_string()))
        }
        None => Ok(None),
    }
}

/// Runs every scene on every (matching, available) backend of `registry` and every filter the
/// scene declares. Images go to `opts.out_dir` when set.
///
/// Errors: the gold reference failing (a bug), an unknown `opts.backend`, and I/O. A backend
/// failing is not an error: it is a failed run.
pub fn run(
    scenes: &[Scene],
    registry: &mut [Entry],
    opts: &RunOptions,
) -> Result<Report, HarnessError> {
    if let Some(name) = &opts.backend
        && !registry.iter().any(|e| e.name() == name)
    {
        let names: Vec<&str> = registry.iter().map(Entry::name).collect();
        return Err(HarnessError::Core(Error::Unsupported(format!(
            "no backend named {name:?}; backends: {}",
            names.join(", ")
        ))));
    }
    let mut unavailable = Vec::new();
    let mut active: Vec<&mut Entry> = Vec::new();
    for e in registry.iter_mut() {
        if opts.backend.as_deref().is_some_and(|n| n != e.name()) {
            continue;
        }
        match e.probe() {
            Ok(()) => active.push(e),
            Err(reason) => unavailable.push(Unavailable {
                backend: e.name().to_string(),
                reason,
            }),
        }
    }
    let configs: Vec<Vec<SamplerConfig>> = active
        .iter()
        .map(|e| match e {
            Entry::Sampler(b) => b.configs(),
            Entry::Render(b) => b.configs(),
        })
        .collect();
    let mut total = 0;
    for s in scenes {
        for (e, cs) in active.iter().zip(&configs) {
            for c in cs {
                if c.capabilities.check(&s.requirements).is_ok() {
                    total += s
                        .filters()
                        .filter(|&f| unchecked(e, c, f).is_none())
                        .count();
                }
            }
        }
    }
    let mut ctx = Ctx {
        opts,
        done: 0,
        total,
    };
    let mut report = Report {
        gold: String::new(),
        scenes: Vec::new(),
        runs: Vec::new(),
        unavailable,
        skipped: Vec::new(),
        layouts: Vec::new(),
        bake: crate::bake_report::BakeReport::default(),
        anisotropic: Vec::new(),
    };
    let texunit = active.iter().any(|e| e.name().starts_with("cpu-texunit"));
    for scene in scenes {
        if let Some(dir) = &opts.out_dir {
            clear_pngs(&dir.join(file_part(&scene.name)))?;
        }
        let chain = scene.chain.clone();
        let mut g = gold(&chain, &scene.requirements)?;
        report.gold = g.describe();
        let (golds, gold_sps) = gold_images(scene, g.as_mut(), opts)?;
        report.scenes.push(summary(scene, gold_sps));
        for (entry, cs) in active.iter_mut().zip(&configs) {
            for config in cs {
                if let Err(e) = config.capabilities.check(&scene.requirements) {
                    let (path, format) = config_label(config);
                    report.skipped.push(Skipped {
                        scene: scene.name.clone(),
                        backend: config.info.backend.clone(),
                        config: format!("{path} {format}"),
                        reason: e.to_string(),
                    });
                    continue;
                }
                match &mut **entry {
                    Entry::Sampler(b) => {
                        sample_runs(scene, &chain, &**b, config, &golds, &mut ctx, &mut report)?
                    }
                    Entry::Render(b) => {
                        render_runs(scene, &mut **b, config, &golds, &mut ctx, &mut report)?
                    }
                }
            }
        }
        if let Some(options) = &scene.anisotropic {
            crate::anisotropic::scene_runs(scene, options, &active, &configs, opts, &mut report)?;
        }
    }
    if texunit {
        report.layouts = crate::cpu_texture_unit::layout_records(scenes);
    }
    Ok(report)
}

/// Why `entry` cannot check runs of `config` with `filter` against the gold, if so
/// ([`SamplerBackend::unchecked`]).
fn unchecked(entry: &Entry, config: &SamplerConfig, filter: Filter) -> Option<String> {
    match entry {
        Entry::Sampler(b) => b.unchecked(config, filter),
        Entry::Render(_) => None,
    }
}

/// Removes the PNGs of an earlier run of a scene, so that a stale failure strip cannot be
/// mistaken for this run's. Only `*.png` files directly in `dir` are touched.
fn clear_pngs(dir: &std::path::Path) -> Result<(), HarnessError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "png") && p.is_file() {
            std::fs::remove_file(&p).map_err(|source| HarnessError::Io { path: p, source })?;
        }
    }
    Ok(())
}

fn gold_images(
    scene: &Scene,
    g: &mut dyn GoldReference,
    opts: &RunOptions,
) -> Result<(Vec<GoldImage>, f64), HarnessError> {
    let mut out = Vec::new();
    let mut secs = 0.0;
    for filter in scene.filters() {
        let mut per_query = vec![DVec4::ZERO; scene.queries.len()];
        let t = Instant::now();
        g.sample_f64(filter, &scene.queries, &mut per_query)?;
        secs += t.elapsed().as_secs_f64();
        let image = scene.to_image(&per_query, BACKGROUND.as_dvec4());
        let lin: Vec<Vec4> = image.iter().map(|c| c.as_vec4()).collect();
        let pic = Picture::from_linear(scene.gbuffer.width, scene.gbuffer.height, &lin);
        let rel = format!("{}/{}_expected.png", file_part(&scene.name), filter.name());
        let file = save(opts, &rel, &pic)?;
        out.push(GoldImage {
            filter,
            per_query,
            image,
            file,
        });
    }
    let n = (scene.queries.len() * out.len()) as f64;
    Ok((out, if secs > 0.0 { n / secs } else { 0.0 }))
}

fn summary(scene: &Scene, gold_sps: f64) -> SceneSummary {
    let finite = scene
        .queries
        .iter()
        .map(|q| q.lod)
        .filter(|l| l.is_finite());
    let lod_range = finite.fold([f32::INFINITY, f32::NEG_INFINITY], |[lo, hi], l| {
        [lo.min(l), hi.max(l)]
    });
    SceneSummary {
        name: scene.name.clone(),
        description: scene.description.clone(),
        faces: scene.requirements.faces,
        max_resolution: scene.requirements.max_resolution.get(),
        filters: scene.filters().map(|f| f.name().to_string()).collect(),
        mips: scene.requirements.mips,
        hdr: scene.requirements.hdr(),
        covered_pixels: scene.queries.len(),
        lod_range,
        gold_samples_per_second: gold_sps,
    }
}

/// A 24-bit FNV-1a hash: short, stable across runs and platforms.
fn fnv24(s: &str) -> u32 {
    let mut h = 0x811c_9dc5u32;
    for b in s.bytes() {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    (h >> 8) ^ (h & 0xff)
}

struct Outcome<'a> {
    scene: &'a Scene,
    config: &'a SamplerConfig,
    kind: RunKind,
    gold: &'a GoldImage,
    default: NamedTolerance,
    samples: usize,
    seconds: f64,
    model: Option<ModelDiff>,
    /// A render's split into sampling and rasterization, when the backend reports its
    /// queries ([`crate::raster_split`]).
    raster: Option<Result<crate::raster_split::RasterSplit, String>>,
}

/// A run's diff against the CPU texture-unit model ([`crate::model_reference`]).
struct ModelDiff {
    /// The model's configuration name.
    name: String,
    tolerance: AppliedTolerance,
    /// The stats and the number of pixels whose bits differ, or why the model gave none.
    result: Result<(DiffStats, usize), String>,
}

#[expect(
    clippy::too_many_arguments,
    reason = "one call site per run kind; a struct adds nothing"
)]
fn record(
    o: Outcome<'_>,
    result: Result<(DiffStats, Vec<Vec4>), String>,
    covered: &[bool],
    excluded: Option<&[bool]>,
    full_image: bool,
    ctx: &mut Ctx<'_>,
    report: &mut Report,
    label: &str,
) -> Result<(), HarnessError> {
    let filter = o.gold.filter;
    let tol = AppliedTolerance::resolve(&o.default, &o.scene.overrides, &o.config.info, filter);
    let (path, format) = config_label(o.config);
    let backend = o.config.info.backend.clone();
    // Two configurations of one backend may share path and format (the cpu backend's
    // parallel and sequential runs): a hash of the detail string keeps their files apart.
    let base = format!(
        "{}/{}_{}_{}_{:06x}_{}{}",
        file_part(&o.scene.name),
        file_part(&backend),
        path,
        file_part(&format),
        fnv24(&o.config.info.detail),
        filter.name(),
        if o.kind == RunKind::Render {
            "_render"
        } else {
            ""
        }
    );
    let (w, h) = (o.scene.gbuffer.width, o.scene.gbuffer.height);
    let mut images = RunImages {
        expected: o.gold.file.clone(),
        ..RunImages::default()
    };
    let mut rec = RunRecord {
        scene: o.scene.name.clone(),
        backend,
        kind: o.kind,
        path,
        filter: filter.name().to_string(),
        format,
        detail: o.config.info.detail.clone(),
        max_abs_error: f64::NAN,
        max_abs_error_channel: [f64::NAN; 4],
        rms_error: f64::NAN,
        pixels_compared: 0,
        pixels_over: 0,
        silhouette_pixels: None,
        silhouette_over: None,
        tolerance: tol.clone(),
        model: None,
        model_max_abs_error: None,
        model_pixels_over: None,
        model_pixels_differing: None,
        model_tolerance: None,
        nothing_compared: None,
        passed: false,
        samples: o.samples,
        seconds: o.seconds,
        samples_per_second: if o.seconds > 0.0 {
            o.samples as f64 / o.seconds
        } else {
            0.0
        },
        error: None,
        images: RunImages::default(),
        message: String::new(),
        expected_failure: None,
        raster: None,
    };
    match result {
        Err(e) => {
            rec.error = Some(e.clone());
            rec.message = format!("FAILED: backend error: {e}");
        }
        Ok((stats, actual)) => {
            let actual_img = if full_image {
                actual
            } else {
                o.scene.to_image(&actual, BACKGROUND)
            };
            let (over_img, err_img) = if full_image {
                (stats.over.clone(), stats.error.clone())
            } else {
                (
                    o.scene.to_image(&stats.over, false),
                    o.scene.to_image(&stats.error, 0.0),
                )
            };
            let act = Picture::from_linear(w, h, &actual_img);
            let mask = Picture::mask(
                w,
                h,
                covered,
                &err_img,
                &over_img,
                excluded,
                tol.tolerance.max_diff,
            );
            images.actual = save(ctx.opts, &format!("{base}_actual.png"), &act)?;
            images.mask = save(ctx.opts, &format!("{base}_mask.png"), &mask)?;
            rec.nothing_compared = stats.nothing_compared(&tol.tolerance);
            let gold_passed = stats.passes(&tol.tolerance) && rec.nothing_compared.is_none();
            // The model verdict: `None` without a model, else `Ok(())` or why it failed.
            let model_verdict = o.model.map(|m| {
                rec.model = Some(m.name.clone());
                rec.model_tolerance = Some(m.tolerance.clone());
                match m.result {
                    Ok((ms, differing)) => {
                        rec.model_max_abs_error = Some(ms.max_abs_error);
                        rec.model_pixels_over = Some(ms.pixels_over);
                        rec.model_pixels_differing = Some(differing);
                        if ms.passes(&m.tolerance.tolerance) {
                            Ok(())
                        } else {
                            Err(format!(
                                "{} pixels differ from the CPU texture-unit model ({}) by more \
                                 than {:e} (allowed {}), max {:.3e}",
                                ms.pixels_over,
                                m.name,
                                m.tolerance.tolerance.max_diff,
                                m.tolerance.tolerance.allowed(ms.pixels_compared),
                                ms.max_abs_error
                            ))
                        }
                    }
                    Err(e) => Err(format!(
                        "the CPU texture-unit model ({}) failed: {e}",
                        m.name
                    )),
                }
            });
            rec.passed = gold_passed && !matches!(model_verdict, Some(Err(_)));
            // A render split into sampling and rasterization: its colors must be the CPU
            // filter of its own queries bit for bit, and then an image that differs from the
            // suite's only where the rasterizers disagree (another face within a pixel of an
            // edge, other barycentrics or lods) is the right image for that rasterization.
            let mut raster_note = String::new();
            let mut by_split = false;
            match o.raster {
                Some(Ok(sp)) => {
                    raster_note = format!("; {}", sp.describe());
                    if sp.is_model() {
                        // A hardware render's sampling is its model diff: each pixel against
                        // the model of the fragment's own coordinate, bit for bit.
                        rec.model = Some(sp.reference.clone());
                        rec.model_pixels_differing = Some(sp.sampling_differing);
                    }
                    if sp.sampling_differing > 0 || !sp.within_bounds() {
                        rec.passed = false;
                    } else if !gold_passed && rec.nothing_compared.is_none() {
                        rec.passed = true;
                        by_split = true;
                    }
                    rec.raster = Some(sp);
                }
                Some(Err(e)) => {
                    rec.passed = false;
                    raster_note = format!("; the render's queries could not be checked: {e}");
                }
                None => {}
            }
            if !rec.passed {
                let lin: Vec<Vec4> = o.gold.image.iter().map(|c| c.as_vec4()).collect();
                let exp = Picture::from_linear(w, h, &lin);
                images.strip = save(
                    ctx.opts,
                    &format!("{base}_strip.png"),
                    &Picture::strip(&[&exp, &mask, &act]),
                )?;
            }
            rec.max_abs_error = stats.max_abs_error;
            rec.max_abs_error_channel = stats.max_abs_error_channel;
            rec.rms_error = stats.rms_error;
            rec.pixels_compared = stats.pixels_compared;
            rec.pixels_over = stats.pixels_over;
            if excluded.is_some() {
                rec.silhouette_pixels = Some(stats.pixels_excluded);
                rec.silhouette_over = Some(stats.excluded_over);
            }
            let model_note = match (&model_verdict, &rec.model_max_abs_error) {
                (Some(Err(e)), _) => format!("; {e}"),
                (Some(Ok(())), Some(m)) => format!(
                    "; vs CPU model max {m:.3e}, {} pixels differ",
                    rec.model_pixels_differing.unwrap_or(0)
                ),
                _ => String::new(),
            };
            rec.message = if by_split {
                format!(
                    "ok: the image differs from the suite rasterizer's ({} of {} pixels over \
                     {:e}, max error {:.3e}) only where the rasterizations differ{raster_note}",
                    stats.pixels_over,
                    stats.pixels_compared,
                    tol.tolerance.max_diff,
                    stats.max_abs_error
                )
            } else if rec.passed {
                format!(
                    "ok: max error {:.3e}, {} of {} pixels over {:e} (allowed {}){model_note}{raster_note}",
                    stats.max_abs_error,
                    stats.pixels_over,
                    stats.pixels_compared,
                    tol.tolerance.max_diff,
                    tol.tolerance.allowed(stats.pixels_compared)
                )
            } else if let Some(why) = &rec.nothing_compared {
                format!(
                    "FAILED: nothing compared: {why}{model_note}; rerun: cargo run --release -p \
                     meshcolors-conformance -- --scene {} --backend {}",
                    o.scene.name, rec.backend
                )
            } else if gold_passed {
                format!(
                    "FAILED{model_note}{raster_note}; rerun: cargo run --release -p \
                     meshcolors-conformance -- --scene {} --backend {}",
                    o.scene.name, rec.backend
                )
            } else {
                format!(
                    "FAILED: {} pixels over {:e} (allowed {}), max error {:.3e}{model_note}\
                     {raster_note}; see {} (expected | mask | actual); rerun: cargo run --release -p \
                     meshcolors-conformance -- --scene {} --backend {}",
                    stats.pixels_over,
                    tol.tolerance.max_diff,
                    tol.tolerance.allowed(stats.pixels_compared),
                    stats.max_abs_error,
                    images.strip.as_deref().unwrap_or("(no images written)"),
                    o.scene.name,
                    rec.backend
                )
            };
        }
    }
    rec.images = images;
    if let Some(e) = crate::expected::expected_failure(
        ctx.opts.expected_failures,
        &rec.detail,
        rec.kind,
        &rec.path,
        &rec.scene,
        &rec.filter,
    ) {
        if rec.passed {
            rec.passed = false;
            rec.message = format!(
                "FAILED: unexpected pass: declared to fail on {} until {} (remove the \
                 declaration in conformance/src/expected.rs)",
                e.device, e.until
            );
        } else {
            rec.passed = true;
            rec.expected_failure = Some(e.until.to_string());
            rec.message = format!("expected failure on {}: {}", e.device, rec.message);
        }
    }
    ctx.progress(&format!("{label}: {}", rec.message));
    report.runs.push(rec);
    Ok(())
}

fn same_bits(a: &[Color], b: &[Color]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits))
}

fn sample_runs(
    scene: &Scene,
    chain: &Arc<meshcolors::MipChain>,
    backend: &dyn SamplerBackend,
    config: &SamplerConfig,
    golds: &[GoldImage],
    ctx: &mut Ctx<'_>,
    report: &mut Report,
) -> Result<(), HarnessError> {
    let covered: Vec<bool> = scene.gbuffer.pixels.iter().map(Option::is_some).collect();
    let mut sampler = backend.build(config, chain, &scene.requirements);
    let mut model = backend.model_reference(config).map(|m| {
        // Without a rule that has the device's bits there is nothing tight to hold the
        // device to (a fault in the hardware path would be calibrated in): the model diff
        // fails, naming the closest rule, unless the device declares that failure.
        let unit = match &m.calibration {
            Ok(c) if c.matched => TextureUnitSampler::new(chain, m.config),
            Ok(c) => Err(Error::Unsupported(c.describe())),
            Err(e) => Err(Error::Backend(format!("the calibration failed: {e}"))),
        };
        (unit, m)
    });
    for g in golds {
        if let Some(reason) = backend.unchecked(config, g.filter) {
            let (path, format) = config_label(config);
            report.skipped.push(Skipped {
                scene: scene.name.clone(),
                backend: config.info.backend.clone(),
                config: format!("{path} {format} {}", g.filter.name()),
                reason,
            });
            continue;
        }
        let label = format!(
            "{} {} {} {}",
            scene.name,
            config.info.backend,
            config.info.path.name(),
            g.filter.name()
        );
        let mut out = vec![Color::ZERO; scene.queries.len()];
        // Throughput is the best of 2 to 5 calls within about 50 ms: one call is noisy
        // (thread-pool start-up, cold caches, a busy machine). Repeated calls must give the
        // same bits: a backend that does not is reported as failing.
        let mut seconds = f64::INFINITY;
        let mut spent = 0.0;
        let mut first: Option<Vec<Color>> = None;
        let mut res = Ok(());
        for call in 0..5 {
            let t = Instant::now();
            res = match &mut sampler {
                Ok(s) => s.sample(g.filter, &scene.queries, &mut out),
                Err(e) => Err(e.clone()),
            };
            let dt = t.elapsed().as_secs_f64();
            seconds = seconds.min(dt);
            spent += dt;
            if res.is_err() {
                break;
            }
            match &first {
                None => first = Some(out.clone()),
                Some(f) if !same_bits(f, &out) => {
                    res = Err(Error::Backend(
                        "two calls with the same queries gave different results".into(),
                    ));
                    break;
                }
                Some(_) => {}
            }
            if call >= 1 && spent > 0.05 {
                break;
            }
        }
        let default = backend.scene_tolerance(config, g.filter, scene);
        let tol = AppliedTolerance::resolve(&default, &scene.overrides, &config.info, g.filter);
        let model_diff = match (&res, &mut model) {
            (Ok(()), Some((unit, m))) => Some(diff_model(unit, m, scene, g.filter, &out)),
            _ => None,
        };
        let result = match res {
            Ok(()) => diff(&g.per_query, &out, tol.tolerance.max_diff, None)
                .map(|s| (s, out))
                .map_err(|e| e.to_string()),
            Err(e) => Err(e.to_string()),
        };
        record(
            Outcome {
                scene,
                config,
                kind: RunKind::Sample,
                gold: g,
                default,
                samples: scene.queries.len(),
                seconds,
                model: model_diff,
                raster: None,
            },
            result,
            &covered,
            None,
            false,
            ctx,
            report,
            &label,
        )?;
    }
    Ok(())
}

/// Filters the scene's queries with the model `unit` and diffs the backend's `out` against
/// them.
fn diff_model(
    unit: &mut Result<TextureUnitSampler, Error>,
    m: &ModelReference,
    scene: &Scene,
    filter: Filter,
    out: &[Color],
) -> ModelDiff {
    let t = m.tolerance(filter);
    let tolerance = AppliedTolerance {
        name: t.name.to_string(),
        tolerance: t.tolerance,
        reasons: Vec::new(),
    };
    let result = match unit {
        Ok(unit) => {
            let mut want = vec![Color::ZERO; scene.queries.len()];
            unit.sample(filter, &scene.queries, &mut want)
                .map_err(|e| e.to_string())
                .and_then(|()| {
                    let expected: Vec<DVec4> = want.iter().map(|c| c.as_dvec4()).collect();
                    let differing = want
                        .iter()
                        .zip(out)
                        .filter(|(a, b)| {
                            a.to_array().map(f32::to_bits) != b.to_array().map(f32::to_bits)
                        })
                        .count();
                    diff(&expected, out, tolerance.tolerance.max_diff, None)
                        .map(|s| (s, differing))
                        .map_err(|e| e.to_string())
                })
        }
        Err(e) => Err(e.to_string()),
    };
    ModelDiff {
        name: m.name(),
        tolerance,
        result,
    }
}

/// A render's split into sampling and rasterization ([`crate::raster_split`]): exact-path
/// queries against the CPU exact filter, hardware-path coordinates against the device's
/// texture-unit model (which, as for sample runs, must have matched the device's bits in the
/// calibration: else the split fails with the calibration's finding).
fn split_render(
    scene: &Scene,
    filter: Filter,
    queries: Result<crate::backends::RenderedQueries, Error>,
    pixels: &[Vec4],
) -> Result<crate::raster_split::RasterSplit, String> {
    use crate::backends::RenderedQueries;
    match queries.map_err(|e| e.to_string())? {
        RenderedQueries::Exact(qs) => crate::raster_split::split(scene, filter, &qs, pixels),
        RenderedQueries::Hardware { coords, model } => {
            let unit = match &model.calibration {
                Ok(c) if c.matched => TextureUnitSampler::new(&scene.chain, model.config)
                    .map_err(|e| e.to_string())?,
                Ok(c) => return Err(format!("no texture-unit model: {}", c.describe())),
                Err(e) => {
                    return Err(format!(
                        "no texture-unit model: the calibration failed: {e}"
                    ));
                }
            };
            crate::raster_split::split_hardware(
                scene,
                filter,
                &unit,
                &model.name(),
                &coords,
                pixels,
            )
        }
    }
    .map_err(|e| e.to_string())
}

fn render_runs(
    scene: &Scene,
    backend: &mut dyn RenderBackend,
    config: &SamplerConfig,
    golds: &[GoldImage],
    ctx: &mut Ctx<'_>,
    report: &mut Report,
) -> Result<(), HarnessError> {
    let covered: Vec<bool> = scene.gbuffer.pixels.iter().map(Option::is_some).collect();
    let silhouette = scene.gbuffer.edge_mask();
    for g in golds {
        let label = format!(
            "{} {} render {}",
            scene.name,
            config.info.backend,
            g.filter.name()
        );
        let t = Instant::now();
        let res = backend.render(config, scene, g.filter);
        let seconds = t.elapsed().as_secs_f64();
        let default = backend.scene_tolerance(config, g.filter, scene);
        let tol = AppliedTolerance::resolve(&default, &scene.overrides, &config.info, g.filter);
        let result = res.map_err(|e| e.to_string()).and_then(|img| {
            if (img.width, img.height) != (scene.gbuffer.width, scene.gbuffer.height) {
                return Err(format!(
                    "rendered {}x{}, expected {}x{}",
                    img.width, img.height, scene.gbuffer.width, scene.gbuffer.height
                ));
            }
            let stats = diff(
                &g.image,
                &img.pixels,
                tol.tolerance.max_diff,
                Some(&silhouette),
            )
            .map_err(|e| e.to_string())?;
            Ok((stats, img.pixels))
        });
        // The render's own queries, where the backend reports them: its sampling checked
        // apart from its rasterization.
        let raster = match &result {
            Ok((_, pixels)) => backend
                .render_queries(config, scene, g.filter)
                .map(|qs| split_render(scene, g.filter, qs, pixels))
                .map(|sp| {
                    sp.map(|sp| match backend.subpixel_bits() {
                        Some(b) => sp.with_subpixel_bits(b),
                        None => sp,
                    })
                }),
            Err(_) => None,
        };
        record(
            Outcome {
                scene,
                config,
                kind: RunKind::Render,
                gold: g,
                default,
                samples: scene.gbuffer.len(),
                seconds,
                model: None,
                raster,
            },
            result,
            &covered,
            Some(&silhouette),
            true,
            ctx,
            report,
            &label,
        )?;
    }
    Ok(())
}
