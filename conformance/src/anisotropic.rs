//! Anisotropic runs: the scenes that need anisotropic filtering ([`crate::Scene::anisotropic`],
//! [`crate::scene::ANISOTROPIC`]) filtered from their pixels' footprints by every backend
//! configuration that can, against the exact anisotropic path's `f64` gold.
//!
//! # Gold and footprints
//! Each covered pixel of the scene's rasterization is a [`FootprintQuery`]: its face and
//! barycentrics, and the `dpdxFine`/`dpdyFine` derivatives of the barycentrics the
//! rasterizer reports (the same pixels, in the same order, as [`crate::Scene::queries`]). The
//! gold is [`anisotropic::sample_f64`] with the scene's [`AnisotropicOptions`]: trilinear
//! probes along the footprint's major axis, walked across edges through the topology, so no
//! edge is a seam ([`meshcolors::anisotropic`]).
//!
//! # Methods, checks and measurements
//! A backend lists its [`Method`]s for a configuration
//! ([`crate::backends::SamplerBackend::anisotropic`],
//! [`crate::backends::RenderBackend::anisotropic`]), or says why it has none: the suite
//! records that as skipped, with the reason. Each method is one of:
//! - **checked** ([`Check::Bound`]): held to a derived bound, like any run. It is also a run
//!   of [`crate::Report::runs`] (filter `anisotropic`), so it counts in the pass/fail total.
//!   The exact path in `f32` ([`anisotropic::sample`]) is: it reads the very probes of the gold
//!   (the probe set is computed in `f64` by the same function), each a trilinear lookup in
//!   `f32` within [`exact_f32_bound`] of its `f64` value, so their mean is within that bound,
//!   plus one rounding of the mean to `f32` (`2^-24 max |c|`; the `f64` sums of at most 64
//!   probes add below `1e-14`). The gold rounded to `f32`: half an ulp.
//! - **measured** ([`Check::Measured`]): no bound can be derived, so the error against the
//!   gold is reported and not judged; the reason is in the record. The hardware anisotropic
//!   filtering of the texture-unit model (plain, and the seed's proposed change under both
//!   placements) is another kernel than the exact one (the texel metric of the layout instead
//!   of the lattice metric, `N = ceil(Pmax / Pmin)` probes at `i / (N + 1)` of the major
//!   derivative instead of probes spanning the ellipse, and no walk across edges): past an
//!   edge plain hardware reads whatever texels lie there (other faces' blocks, the layout's
//!   gaps), and the proposed change reads nothing of the neighbouring faces the footprint
//!   covers, so the only bound is the range of the colors, which would compare nothing
//!   ([`crate::diff::DiffStats::nothing_compared`]). Trilinear on the same pixels is measured
//!   against the same gold for comparison, and is each configuration's cost baseline. A GPU
//!   renderer's anisotropic mode (`wgpu-render` and `vulkan-render`, hardware path:
//!   `RenderOptions::anisotropic`, the levels picked by the model's rule, each read by
//!   `textureSampleGrad` through an anisotropic sampler) is another kernel again, the
//!   device's own (the specification leaves the scheme to the implementation; lavapipe's is
//!   Gaussian weights over an ellipse, not the specification's probes), so it is measured
//!   too, and cannot be bit-compared with the model. Its frames are compared outside the
//!   plane's outline only ([`outline_mask`]). Measured on `grazing-plane`: SwiftShader
//!   about as close to the gold as the model's plain hardware, lavapipe (Mesa 22.3) farther
//!   from it than trilinear, on both renderers and every format.
//!
//! A measured method still fails the suite when the backend errs, returns a non-finite
//! value, or gives different bits for the same input twice.
//!
//! # Reported per method ([`AnisotropicRecord`])
//! RMS and largest error against the gold over all pixels, and split by whether the exact
//! footprint crosses a face edge (some exact probe's walk leaves the pixel's face: where the
//! hardware's probes leave the shaded triangle); the time, and the cost relative to the same
//! configuration's trilinear (time ratio, and for the CPU paths the level reads per pixel, a
//! count that does not depend on the machine: 1 or 2 per trilinear probe).

use std::fmt::Write as _;
use std::time::Instant;

use glam::{DVec4, Vec4};
use meshcolors::anisotropic::{self, AnisotropicOptions, FootprintQuery};
use meshcolors::{Color, Error, Filter, MipChain, filter};
use serde::Serialize;

use crate::HarnessError;
use crate::backends::{Entry, SamplerConfig};
use crate::diff::diff;
use crate::output::{Picture, file_part};
use crate::runner::{Report, RunImages, RunKind, RunOptions, RunRecord, Skipped};
use crate::scene::{BACKGROUND, Scene};
use crate::tolerance::{AppliedTolerance, NamedTolerance, Tolerance, exact_f32_bound};

/// The filter name of the anisotropic runs.
pub const FILTER: &str = "anisotropic";

/// Why a backend that filters points has no anisotropic method: the default of the backend
/// traits.
pub const NO_FOOTPRINTS: &str = "no anisotropic filtering: it filters a point at a level of \
                                 detail (a Query), not a pixel footprint";

/// How a method is judged.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// Held to this derived bound (a run of [`Report::runs`] too).
    Bound(NamedTolerance),
    /// No bound can be derived: measured, not judged; why.
    Measured(String),
}

/// What a method computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Filtered {
    /// One color per query ([`RunKind::Sample`]) or per pixel of the image, row-major
    /// ([`RunKind::Render`]).
    pub colors: Vec<Color>,
    /// Seconds the filtering (or the render) took, building excluded.
    pub seconds: f64,
    /// Levels read, all pixels together (a bilinear lookup of the layout, or a linear read of
    /// one level on the exact path), where the method can count them.
    pub level_reads: Option<u64>,
}

/// The filtering of one method: the scene and its footprints (in [`crate::Scene::queries`]
/// order) in, [`Filtered`] out.
pub type FilterFn = Box<dyn FnMut(&Scene, &[FootprintQuery]) -> Result<Filtered, Error>>;

/// One way a backend configuration filters a scene's footprints.
pub struct Method {
    /// [`FILTER`], or `"trilinear"` for the comparison (and cost baseline) of the
    /// configuration.
    pub filter: &'static str,
    /// What it is, e.g. `"exact, f32 probes"`, `"model, probes clamped to the triangle"`.
    pub name: String,
    /// Queries filtered, or a frame rendered.
    pub kind: RunKind,
    /// How it is judged.
    pub check: Check,
    /// The filtering.
    pub run: FilterFn,
}

impl std::fmt::Debug for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Method")
            .field("filter", &self.filter)
            .field("name", &self.name)
            .field("kind", &self.kind)
            .field("check", &self.check)
            .finish_non_exhaustive()
    }
}

/// The result of one method on one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnisotropicRecord {
    /// Scene name.
    pub scene: String,
    /// Backend name.
    pub backend: String,
    /// Sample or render.
    pub kind: RunKind,
    /// `"exact"` or `"hardware"`.
    pub path: String,
    /// The texel format, `"f32"` for the exact path.
    pub format: String,
    /// The configuration's detail string.
    pub detail: String,
    /// [`FILTER`] or `"trilinear"`.
    pub filter: String,
    /// [`Method::name`].
    pub method: String,
    /// The scene's anisotropy clamp.
    pub max_anisotropy: f32,
    /// The derived bound, for a checked method; `null` for a measurement.
    pub tolerance: Option<AppliedTolerance>,
    /// Why there is no bound, for a measurement.
    pub measured: Option<String>,
    /// Whether it passed: a checked method within its bound, a measurement without error.
    pub passed: bool,
    /// Largest absolute channel error against the gold.
    pub max_abs_error: f64,
    /// RMS error over every channel of every compared pixel.
    pub rms_error: f64,
    /// RMS error over the pixels whose exact footprint stays in the pixel's face.
    pub rms_in_face: f64,
    /// RMS error over the pixels whose exact footprint crosses a face edge.
    pub rms_crossing: f64,
    /// Pixels compared.
    pub pixels_compared: usize,
    /// Of those, pixels whose exact footprint crosses an edge.
    pub pixels_crossing: usize,
    /// Render runs: pixels within 1 px of the outline ([`outline_mask`]), left out.
    pub silhouette_pixels: Option<usize>,
    /// Seconds (best of 2 to 5 identical calls for a sample method).
    pub seconds: f64,
    /// Pixels per second.
    pub samples_per_second: f64,
    /// Time relative to the same configuration's trilinear method (1 for that one).
    pub cost_vs_trilinear: Option<f64>,
    /// Levels read per pixel, where the method counts them.
    pub level_reads_per_pixel: Option<f64>,
    /// The backend's error, or a non-finite or unrepeatable result.
    pub error: Option<String>,
    /// A one-line verdict.
    pub message: String,
    /// Image files.
    pub images: RunImages,
}

impl AnisotropicRecord {
    /// `"sample"` or `"render"`.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            RunKind::Sample => "sample",
            RunKind::Render => "render",
        }
    }
}

/// The scene's footprints: one per covered pixel, in [`crate::Scene::queries`] order.
pub fn footprints(scene: &Scene) -> Vec<FootprintQuery> {
    scene
        .gbuffer
        .pixels
        .iter()
        .flatten()
        .map(|f| FootprintQuery::new(f.face, f.bary, f.db_dx, f.db_dy))
        .collect()
}

/// Levels a trilinear lookup of `face` at `lod` reads: 2 while it blends, else 1.
pub fn trilinear_reads(chain: &MipChain, face: u32, lod: f32) -> u64 {
    let b = filter::select_levels(Filter::Trilinear, chain.face_level(face), lod);
    if b.t > 0.0 { 2 } else { 1 }
}

/// The gold of a scene: per query, and what the runs are split by.
#[derive(Debug, Clone)]
pub struct Gold {
    /// [`anisotropic::sample_f64`] per query.
    pub per_query: Vec<DVec4>,
    /// Per query, whether some exact probe's walk left the pixel's face.
    pub crossing: Vec<bool>,
    /// Levels the exact kernel reads, all pixels together.
    pub level_reads: u64,
}

/// The gold of `queries` on `chain` under `options`.
///
/// Errors: those of [`anisotropic::probes`] (a bad face or barycentrics, NaN derivatives).
pub fn gold(
    chain: &MipChain,
    queries: &[FootprintQuery],
    options: &AnisotropicOptions,
) -> Result<Gold, Error> {
    let mut g = Gold {
        per_query: Vec::with_capacity(queries.len()),
        crossing: Vec::with_capacity(queries.len()),
        level_reads: 0,
    };
    for q in queries {
        let set = anisotropic::probes(chain, q, options)?;
        g.crossing.push(set.crossings() > 0);
        g.level_reads += set
            .as_slice()
            .iter()
            .map(|p| trilinear_reads(chain, p.query.face, p.query.lod))
            .sum::<u64>();
        g.per_query
            .push(anisotropic::sample_f64(chain, q, options)?);
    }
    Ok(g)
}

/// Levels the exact kernel reads for `queries`, all together (for cost).
///
/// Errors: those of [`anisotropic::probes`].
pub fn exact_level_reads(
    chain: &MipChain,
    queries: &[FootprintQuery],
    options: &AnisotropicOptions,
) -> Result<u64, Error> {
    let mut n = 0;
    for q in queries {
        let set = anisotropic::probes(chain, q, options)?;
        n += set
            .as_slice()
            .iter()
            .map(|p| trilinear_reads(chain, p.query.face, p.query.lod))
            .sum::<u64>();
    }
    Ok(n)
}

/// The bound of the exact path in `f32` against the gold on `scene` (see the
/// [module docs](self)): [`exact_f32_bound`] at the scene's largest resolution and color
/// magnitude, plus one rounding of the mean.
pub fn exact_f32_anisotropic_bound(scene: &Scene) -> f32 {
    let [lo, hi] = scene.requirements.values;
    let max_abs = lo.abs().max(hi.abs()).max(1.0);
    let r = scene.requirements.max_resolution.get();
    exact_f32_bound(r, max_abs) + f32::EPSILON / 2.0 * max_abs
}

/// The name of [`exact_f32_anisotropic_bound`] as a tolerance (no pixel over).
pub const EXACT_F32_PROBES: &str =
    "f32 probes: the exact f32 bound of each trilinear probe, plus one rounding of their mean";

/// Filters `n` items by `f` on all threads (chunks in order), for the parallel CPU
/// configuration: the same bits as one thread, each item being independent.
pub fn par_map<T: Sync, U: Send + Default + Clone>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> Result<U, Error> + Sync,
) -> Result<Vec<U>, Error> {
    let threads = threads.max(1);
    let chunk = items.len().div_ceil(threads).max(1);
    let mut out = vec![U::default(); items.len()];
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .zip(out.chunks_mut(chunk))
            .map(|(ins, outs)| {
                s.spawn(move || {
                    for (i, o) in ins.iter().zip(outs.iter_mut()) {
                        *o = f(i)?;
                    }
                    Ok::<(), Error>(())
                })
            })
            .collect();
        for h in handles {
            h.join()
                .map_err(|_| Error::Backend("a filtering thread panicked".into()))??;
        }
        Ok::<(), Error>(())
    })?;
    Ok(out)
}

/// Per pixel, whether a pixel within 1 px of it (its 3x3 neighbourhood within the image)
/// differs in coverage:
/// the outline of what the scene draws, left out of a render's comparison (another rasterizer
/// may cover other pixels there). Unlike [`crate::raster::GBuffer::edge_mask`], edges between
/// faces are kept: the colors are continuous across them, and they are where footprints
/// cross edges, which the anisotropic runs are about; a face picked across an edge there
/// shows the same surface point.
pub fn outline_mask(scene: &Scene) -> Vec<bool> {
    let g = &scene.gbuffer;
    let (w, h) = (i64::from(g.width), i64::from(g.height));
    let covered = |x: i64, y: i64| g.pixels[(y * w + x) as usize].is_some();
    (0..w * h)
        .map(|n| {
            let (x, y) = (n % w, n / w);
            let c = covered(x, y);
            // Neighbours inside the image only: its border clips every rasterizer alike.
            (y.max(1) - 1..=(y + 1).min(h - 1))
                .any(|ny| (x.max(1) - 1..=(x + 1).min(w - 1)).any(|nx| covered(nx, ny) != c))
        })
        .collect()
}

/// RMS and largest error against the gold, split by crossing.
#[derive(Debug, Default, Clone, Copy)]
struct Split {
    sum_sq: [f64; 2],
    n: [usize; 2],
    max: f64,
}

impl Split {
    fn add(&mut self, crossing: bool, got: Vec4, gold: DVec4) {
        let k = usize::from(crossing);
        for c in 0..4 {
            let d = f64::from(got[c]) - gold[c];
            self.sum_sq[k] += d * d;
            self.max = self.max.max(d.abs());
        }
        self.n[k] += 1;
    }
    fn rms(&self, k: Option<usize>) -> f64 {
        let (s, n) = match k {
            Some(k) => (self.sum_sq[k], self.n[k]),
            None => (self.sum_sq[0] + self.sum_sq[1], self.n[0] + self.n[1]),
        };
        if n == 0 {
            f64::NAN
        } else {
            (s / (4 * n) as f64).sqrt()
        }
    }
}

/// Runs every method of every configuration of `active` on `scene` (which needs anisotropic
/// filtering with `options`), pushing the records, the checked runs and the skipped
/// configurations into `report`.
///
/// Errors: the gold failing (a bug of the scene), and I/O.
pub fn scene_runs(
    scene: &Scene,
    options: &AnisotropicOptions,
    active: &[&mut Entry],
    configs: &[Vec<SamplerConfig>],
    opts: &RunOptions,
    report: &mut Report,
) -> Result<(), HarnessError> {
    let queries = footprints(scene);
    let gold = gold(&scene.chain, &queries, options)?;
    let gold_image = scene.to_image(&gold.per_query, BACKGROUND.as_dvec4());
    let crossing_image = scene.to_image(&gold.crossing, false);
    let (w, h) = (scene.gbuffer.width, scene.gbuffer.height);
    let dir = file_part(&scene.name);
    let save = |rel: String, pic: &Picture| -> Result<Option<String>, HarnessError> {
        match &opts.out_dir {
            Some(d) => {
                pic.save(&d.join(&rel))?;
                Ok(Some(rel))
            }
            None => Ok(None),
        }
    };
    let lin: Vec<Vec4> = gold_image.iter().map(|c| c.as_vec4()).collect();
    let expected = save(
        format!("{dir}/{FILTER}_expected.png"),
        &Picture::from_linear(w, h, &lin),
    )?;
    let covered: Vec<bool> = scene.gbuffer.pixels.iter().map(Option::is_some).collect();
    let silhouette = outline_mask(scene);
    let first = report.anisotropic.len();
    for (entry, cs) in active.iter().zip(configs) {
        for config in cs {
            if config.capabilities.check(&scene.requirements).is_err() {
                // Already listed as skipped by the filter runs, with the reason.
                continue;
            }
            let methods = match &**entry {
                Entry::Sampler(b) => b.anisotropic(config, scene, options),
                Entry::Render(b) => b.anisotropic(config, scene, options),
            };
            let methods = match methods {
                Ok(m) => m,
                Err(reason) => {
                    report.skipped.push(Skipped {
                        scene: scene.name.clone(),
                        backend: config.info.backend.clone(),
                        config: format!(
                            "{} {} {FILTER}",
                            config.info.path.name(),
                            format_of(config)
                        ),
                        reason,
                    });
                    continue;
                }
            };
            for mut m in methods {
                let rec = run_method(
                    scene,
                    options,
                    config,
                    &mut m,
                    &queries,
                    &crossing_image,
                    &gold_image,
                    &covered,
                    &silhouette,
                    &expected,
                    &save,
                    report,
                )?;
                if opts.progress {
                    eprintln!(
                        "[{FILTER}] {} {} {} {}: {}",
                        scene.name, rec.backend, rec.method, rec.format, rec.message
                    );
                }
                report.anisotropic.push(rec);
            }
        }
    }
    // Cost relative to the same configuration's trilinear.
    let recs = &mut report.anisotropic[first..];
    for i in 0..recs.len() {
        let base = recs.iter().find(|b| {
            b.filter == "trilinear"
                && b.backend == recs[i].backend
                && b.detail == recs[i].detail
                && b.error.is_none()
                && b.seconds > 0.0
        });
        let cost = base
            .filter(|_| recs[i].error.is_none())
            .map(|b| recs[i].seconds / b.seconds);
        recs[i].cost_vs_trilinear = cost;
    }
    Ok(())
}

fn format_of(config: &SamplerConfig) -> String {
    config
        .info
        .format
        .map_or_else(|| "f32".to_string(), |f| f.name().to_string())
}

/// Saves a picture under the output folder, returning its relative path (`None`: no folder).
type SaveFn<'a> = dyn Fn(String, &Picture) -> Result<Option<String>, HarnessError> + 'a;

#[expect(
    clippy::too_many_arguments,
    reason = "the per-scene state of scene_runs, passed down once"
)]
fn run_method(
    scene: &Scene,
    options: &AnisotropicOptions,
    config: &SamplerConfig,
    m: &mut Method,
    queries: &[FootprintQuery],
    crossing_image: &[bool],
    gold_image: &[DVec4],
    covered: &[bool],
    silhouette: &[bool],
    expected: &Option<String>,
    save: &SaveFn<'_>,
    report: &mut Report,
) -> Result<AnisotropicRecord, HarnessError> {
    let format = format_of(config);
    let render = m.kind == RunKind::Render;
    // Sample methods: the best of 2 to 5 calls within about 50 ms, which must agree.
    let mut best: Option<Filtered> = None;
    let mut error = None;
    let (mut spent, calls) = (0.0, if render { 1 } else { 5 });
    for call in 0..calls {
        match (m.run)(scene, queries) {
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
            Ok(f) => {
                spent += f.seconds;
                match &mut best {
                    None => best = Some(f),
                    Some(b) => {
                        let same = b.colors.len() == f.colors.len()
                            && b.colors.iter().zip(&f.colors).all(|(x, y)| {
                                x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)
                            });
                        if !same {
                            error = Some(
                                "two calls with the same footprints gave different results".into(),
                            );
                            break;
                        }
                        b.seconds = b.seconds.min(f.seconds);
                    }
                }
            }
        }
        if call >= 1 && spent > 0.05 {
            break;
        }
    }
    let expected_len = if render {
        gold_image.len()
    } else {
        queries.len()
    };
    if let Some(b) = &best
        && error.is_none()
    {
        if b.colors.len() != expected_len {
            error = Some(format!(
                "{} colors for {expected_len} {}",
                b.colors.len(),
                if render { "pixels" } else { "footprints" }
            ));
        } else if b.colors.iter().any(|c| !c.is_finite()) {
            error = Some("a non-finite color".into());
        }
    }
    let (tolerance, measured) = match &m.check {
        Check::Bound(t) => (
            Some(AppliedTolerance {
                name: t.name.to_string(),
                tolerance: t.tolerance,
                reasons: Vec::new(),
            }),
            None,
        ),
        Check::Measured(why) => (None, Some(why.clone())),
    };
    let mut rec = AnisotropicRecord {
        scene: scene.name.clone(),
        backend: config.info.backend.clone(),
        kind: m.kind,
        path: config.info.path.name().to_string(),
        format: format.clone(),
        detail: config.info.detail.clone(),
        filter: m.filter.to_string(),
        method: m.name.clone(),
        max_anisotropy: options.max_anisotropy(),
        tolerance: tolerance.clone(),
        measured,
        passed: false,
        max_abs_error: f64::NAN,
        rms_error: f64::NAN,
        rms_in_face: f64::NAN,
        rms_crossing: f64::NAN,
        pixels_compared: 0,
        pixels_crossing: 0,
        silhouette_pixels: None,
        seconds: best.as_ref().map_or(f64::NAN, |b| b.seconds),
        samples_per_second: f64::NAN,
        cost_vs_trilinear: None,
        level_reads_per_pixel: None,
        error: error.clone(),
        message: String::new(),
        images: RunImages {
            expected: expected.clone(),
            ..RunImages::default()
        },
    };
    let base = format!(
        "{}/{FILTER}_{}_{}_{}_{}",
        file_part(&scene.name),
        file_part(&rec.backend),
        file_part(&format),
        file_part(&rec.detail),
        file_part(&rec.method)
    );
    // The per-pixel image, whatever the method's kind.
    let actual: Option<Vec<Vec4>> = match (&best, &error) {
        (Some(b), None) if render => Some(b.colors.clone()),
        (Some(b), None) => Some(scene.to_image(&b.colors, BACKGROUND)),
        _ => None,
    };
    let mut stats = None;
    if let (Some(img), Some(b)) = (&actual, &best) {
        let exclude = render.then_some(silhouette);
        let max_diff = tolerance
            .as_ref()
            .map_or(f32::INFINITY, |t| t.tolerance.max_diff);
        let st = diff(gold_image, img, max_diff, exclude).map_err(HarnessError::Core)?;
        let mut split = Split::default();
        for (p, (g, a)) in gold_image.iter().zip(img).enumerate() {
            if covered[p] && !exclude.is_some_and(|e| e[p]) {
                split.add(crossing_image[p], *a, *g);
            }
        }
        rec.max_abs_error = st.max_abs_error;
        rec.rms_error = split.rms(None);
        rec.rms_in_face = split.rms(Some(0));
        rec.rms_crossing = split.rms(Some(1));
        rec.pixels_compared = split.n[0] + split.n[1];
        rec.pixels_crossing = split.n[1];
        rec.silhouette_pixels = render.then_some(st.pixels_excluded);
        let samples = if render {
            gold_image.len()
        } else {
            queries.len()
        };
        rec.samples_per_second = if b.seconds > 0.0 {
            samples as f64 / b.seconds
        } else {
            f64::NAN
        };
        rec.level_reads_per_pixel = b
            .level_reads
            .map(|n| n as f64 / queries.len().max(1) as f64);
        let scale = tolerance.as_ref().map_or(0.1, |t| t.tolerance.max_diff);
        rec.images.actual = save(
            format!("{base}_actual.png"),
            &Picture::from_linear(scene.gbuffer.width, scene.gbuffer.height, img),
        )?;
        rec.images.mask = save(
            format!("{base}_mask.png"),
            &Picture::mask(
                scene.gbuffer.width,
                scene.gbuffer.height,
                covered,
                &st.error,
                &st.over,
                exclude,
                scale,
            ),
        )?;
        stats = Some(st);
    }
    rec.passed = match (&tolerance, &stats) {
        (_, None) => false,
        (None, Some(_)) => true,
        (Some(t), Some(st)) => {
            st.passes(&t.tolerance) && st.nothing_compared(&t.tolerance).is_none()
        }
    };
    let cost = |r: &AnisotropicRecord| {
        r.level_reads_per_pixel
            .map_or_else(String::new, |n| format!(", {n:.2} level reads per pixel"))
    };
    rec.message = match (&error, &tolerance, &stats) {
        (Some(e), ..) => format!("FAILED: {e}"),
        (None, Some(t), Some(st)) if rec.passed => format!(
            "ok: max error {:.3e} within {:e}, rms {:.3e}{}",
            st.max_abs_error,
            t.tolerance.max_diff,
            rec.rms_error,
            cost(&rec)
        ),
        (None, Some(t), Some(st)) => format!(
            "FAILED: {} of {} pixels over {:e}, max error {:.3e}{}; rerun: cargo run --release \
             -p meshcolors-conformance -- --scene {} --backend {}",
            st.pixels_over,
            st.pixels_compared,
            t.tolerance.max_diff,
            st.max_abs_error,
            st.nothing_compared(&t.tolerance)
                .map_or_else(String::new, |w| format!(" (nothing compared: {w})")),
            scene.name,
            rec.backend
        ),
        (None, None, Some(_)) => format!(
            "measured (no derived bound): rms {:.3e} (in face {:.3e}, crossing an edge {:.3e}), \
             max {:.3e}{}",
            rec.rms_error,
            rec.rms_in_face,
            rec.rms_crossing,
            rec.max_abs_error,
            cost(&rec)
        ),
        (None, _, None) => "FAILED: no result".into(),
    };
    if let Some(t) = &tolerance {
        report
            .runs
            .push(checked_run(&rec, t, stats.as_ref(), scene.gbuffer.len()));
    }
    Ok(rec)
}

/// The run of [`Report::runs`] of a checked method.
fn checked_run(
    rec: &AnisotropicRecord,
    t: &AppliedTolerance,
    stats: Option<&crate::diff::DiffStats>,
    pixels: usize,
) -> RunRecord {
    RunRecord {
        scene: rec.scene.clone(),
        backend: rec.backend.clone(),
        kind: rec.kind,
        path: rec.path.clone(),
        filter: rec.filter.clone(),
        format: rec.format.clone(),
        detail: rec.detail.clone(),
        max_abs_error: stats.map_or(f64::NAN, |s| s.max_abs_error),
        max_abs_error_channel: stats.map_or([f64::NAN; 4], |s| s.max_abs_error_channel),
        rms_error: stats.map_or(f64::NAN, |s| s.rms_error),
        pixels_compared: stats.map_or(0, |s| s.pixels_compared),
        pixels_over: stats.map_or(0, |s| s.pixels_over),
        silhouette_pixels: rec.silhouette_pixels,
        silhouette_over: stats
            .and(rec.silhouette_pixels)
            .and(stats.map(|s| s.excluded_over)),
        tolerance: t.clone(),
        model: None,
        model_max_abs_error: None,
        model_pixels_over: None,
        model_pixels_differing: None,
        model_tolerance: None,
        nothing_compared: stats.and_then(|s| s.nothing_compared(&t.tolerance)),
        passed: rec.passed,
        samples: if rec.kind == RunKind::Render {
            pixels
        } else {
            rec.pixels_compared
        },
        seconds: rec.seconds,
        samples_per_second: rec.samples_per_second,
        error: rec.error.clone(),
        images: rec.images.clone(),
        message: format!("{}: {}", rec.method, rec.message),
        expected_failure: None,
        raster: None,
    }
}

/// The exact path's methods for the `cpu` backend's configurations: anisotropic in `f32`
/// on `threads` threads (checked), or the gold rounded to `f32` (`gold_rounded`, checked to
/// half an ulp), and trilinear on the same pixels (measured, the cost baseline).
pub fn exact_methods(
    scene: &Scene,
    options: &AnisotropicOptions,
    threads: usize,
    gold_rounded: bool,
) -> Vec<Method> {
    let opts = *options;
    let aniso: FilterFn = Box::new(move |scene, qs| {
        let t = Instant::now();
        let colors = if gold_rounded {
            par_map(qs, threads, |q| {
                anisotropic::sample_f64(&scene.chain, q, &opts).map(|c| c.as_vec4())
            })?
        } else {
            par_map(qs, threads, |q| anisotropic::sample(&scene.chain, q, &opts))?
        };
        let seconds = t.elapsed().as_secs_f64();
        Ok(Filtered {
            colors,
            seconds,
            level_reads: Some(exact_level_reads(&scene.chain, qs, &opts)?),
        })
    });
    let trilinear: FilterFn = Box::new(move |scene, _| {
        let t = Instant::now();
        let colors = par_map(&scene.queries, threads, |q| {
            if gold_rounded {
                filter::sample_f64(&scene.chain, Filter::Trilinear, q).map(|c| c.as_vec4())
            } else {
                filter::sample(&scene.chain, Filter::Trilinear, q)
            }
        })?;
        let seconds = t.elapsed().as_secs_f64();
        let reads = scene
            .queries
            .iter()
            .map(|q| trilinear_reads(&scene.chain, q.face, q.lod))
            .sum();
        Ok(Filtered {
            colors,
            seconds,
            level_reads: Some(reads),
        })
    });
    let (name, check) = if gold_rounded {
        (
            "exact, f64 probes rounded to f32",
            Check::Bound(crate::backends::GOLD_ROUNDED),
        )
    } else {
        (
            "exact, f32 probes",
            Check::Bound(NamedTolerance {
                name: EXACT_F32_PROBES,
                tolerance: Tolerance::new(exact_f32_anisotropic_bound(scene), 0),
            }),
        )
    };
    vec![
        Method {
            filter: "trilinear",
            name: if gold_rounded {
                "trilinear, f64 rounded to f32".into()
            } else {
                "trilinear, f32".into()
            },
            kind: RunKind::Sample,
            check: Check::Measured(TRILINEAR_MEASURED.into()),
            run: trilinear,
        },
        Method {
            filter: FILTER,
            name: name.into(),
            kind: RunKind::Sample,
            check,
            run: aniso,
        },
    ]
}

/// A GPU renderer's frame of a scene with its hardware path, anisotropic with the given
/// clamp or trilinear (`None`): the pixels (row-major) and the seconds of the render alone.
pub type RenderFn = std::rc::Rc<dyn Fn(&Scene, Option<u16>) -> Result<(Vec<Color>, f64), Error>>;

/// Why the exact path of a GPU renderer has no anisotropic method.
pub const NO_GPU_EXACT: &str = "no anisotropic exact path on the GPU: the exact kernel \
     (meshcolors::anisotropic) walks across edges through the topology, on the CPU only";

/// Why a GPU renderer's anisotropic filtering is measured, not checked.
pub const GPU_MEASURED: &str = "no derived bound: the device's anisotropic filter is its own \
     kernel (the specification leaves the scheme to the implementation; lavapipe weighs an \
     ellipse from the quad's coordinates with Gaussian weights), with plain hardware's probes \
     past face edges, so it can neither be bit-compared with the model nor bounded below the \
     range of the colors";

/// The methods of a GPU renderer's hardware configuration: trilinear (the cost baseline) and
/// anisotropic with the scene's clamp, both frames rendered by `render` and measured.
pub fn gpu_methods(options: &AnisotropicOptions, render: RenderFn) -> Vec<Method> {
    let n = options.max_anisotropy().floor() as u16;
    let frame = |aniso: Option<u16>| -> FilterFn {
        let render = render.clone();
        Box::new(move |scene, _| {
            let (colors, seconds) = render(scene, aniso)?;
            Ok(Filtered {
                colors,
                seconds,
                level_reads: None,
            })
        })
    };
    vec![
        Method {
            filter: "trilinear",
            name: "GPU, trilinear".into(),
            kind: RunKind::Render,
            check: Check::Measured(TRILINEAR_MEASURED.into()),
            run: frame(None),
        },
        Method {
            filter: FILTER,
            name: format!("GPU, hardware anisotropic (clamp {n})"),
            kind: RunKind::Render,
            check: Check::Measured(GPU_MEASURED.into()),
            run: frame(Some(n)),
        },
    ]
}

/// Why trilinear is measured, not checked, against the anisotropic gold.
pub const TRILINEAR_MEASURED: &str = "trilinear is another kernel (a round footprint as wide \
     as the major axis): measured against the anisotropic gold for comparison, and the cost \
     baseline of its configuration";

/// Why the hardware anisotropic model is measured, not checked.
pub const MODEL_MEASURED: &str = "no derived bound: hardware anisotropic filtering is another \
     kernel (texel metric, N = ceil(Pmax / Pmin) probes at i / (N + 1) of the major derivative, \
     no walk across edges); past an edge plain hardware reads whatever texels lie there and \
     the proposed change reads none of the neighbouring faces the footprint covers, so only \
     the range of the colors bounds the error, which would compare nothing";

/// The table lines of the anisotropic records, after the runs' table.
pub fn table(records: &[AnisotropicRecord]) -> String {
    let mut s = String::new();
    if records.is_empty() {
        return s;
    }
    let measured = records.iter().filter(|r| r.measured.is_some()).count();
    let _ = writeln!(
        s,
        "anisotropic: {} methods against the exact anisotropic gold ({} checked, also runs above; \
         {measured} measured: no derived bound, not judged)",
        records.len(),
        records.len() - measured
    );
    for r in records {
        let _ = writeln!(
            s,
            "  {} {} {} {} {} [{}]: rms {} (in face {}, crossing {}), max {}, cost vs trilinear {}, \
             reads/px {}: {}",
            r.scene,
            r.backend,
            r.path,
            r.format,
            r.method,
            r.detail,
            sci(r.rms_error),
            sci(r.rms_in_face),
            sci(r.rms_crossing),
            sci(r.max_abs_error),
            r.cost_vs_trilinear
                .map_or("-".into(), |c| format!("{c:.2}")),
            r.level_reads_per_pixel
                .map_or("-".into(), |c| format!("{c:.2}")),
            if r.error.is_some() {
                "FAIL"
            } else if r.measured.is_some() {
                "measured"
            } else if r.passed {
                "ok"
            } else {
                "FAIL"
            }
        );
    }
    s
}

fn sci(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else {
        format!("{x:.2e}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The `index.html` section of the anisotropic records.
pub fn html(records: &[AnisotropicRecord]) -> String {
    let mut h = String::new();
    if records.is_empty() {
        return h;
    }
    h.push_str(
        "<h2>Anisotropic filtering</h2><p>Every method against the exact anisotropic path's f64 \
         gold (meshcolors::anisotropic::sample_f64). Checked methods are held to a derived \
         bound (and are runs in the table above); measured ones have no bound that could \
         fail and are reported, not judged (the reason is in the row's title). \"crossing\": \
         pixels whose exact footprint crosses a face edge. Cost: time relative to the same \
         configuration's trilinear, and level reads per pixel.</p><table><tr><th>scene</th>\
         <th>backend</th><th>kind</th><th>path</th><th>format</th><th>method</th><th>rms</th>\
         <th>rms in face</th><th>rms crossing (pixels)</th><th>max</th><th>cost vs trilinear</th>\
         <th>reads/px</th><th>result</th><th>detail</th></tr>",
    );
    for r in records {
        let why = r.measured.clone().unwrap_or_else(|| {
            r.tolerance.as_ref().map_or_else(String::new, |t| {
                format!("{} ({:e})", t.name, t.tolerance.max_diff)
            })
        });
        let _ = write!(
            h,
            "<tr class={}><td>{}</td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td class=n>{}</td><td class=n>{}</td><td class=n>{} ({})</td><td class=n>{}</td>\
             <td class=n>{}</td><td class=n>{}</td><td title=\"{}\">{}</td><td>{}</td></tr>",
            if r.passed { "ok" } else { "fail" },
            esc(&r.scene),
            esc(&r.backend),
            r.kind,
            esc(&r.path),
            esc(&r.format),
            esc(&r.method),
            sci(r.rms_error),
            sci(r.rms_in_face),
            sci(r.rms_crossing),
            r.pixels_crossing,
            sci(r.max_abs_error),
            r.cost_vs_trilinear
                .map_or("-".into(), |c| format!("{c:.2}")),
            r.level_reads_per_pixel
                .map_or("-".into(), |c| format!("{c:.2}")),
            esc(&why),
            esc(&r.message),
            esc(&r.detail)
        );
    }
    h.push_str("</table>");
    h
}
