//! The canonical scenes' sample runs of `meshcolors-wgpu` on whatever WebGPU device the page
//! gets, checked against the CPU reference: the browser pass of the conformance suite.
//!
//! Everything here is `async` and uses only the non-blocking API of `meshcolors-wgpu`
//! ([`GpuContext::headless_async`], [`WgpuSampler::new_async`],
//! [`WgpuSampler::sample_async`]), so it runs on wasm32 in a browser, where nothing may block;
//! on native it runs the same way under any executor. `tests/browser.rs` runs it in headless
//! Chromium's WebGPU through `wasm-bindgen-test` (`scripts/browser-pass.sh`).
//!
//! # What is checked
//! For each canonical scene ([`meshcolors_conformance::scene::all_canonical`]: the suite's
//! scenes and their per-pixel queries, built by the suite's own code) and each filter the
//! scene declares:
//! - **exact path** ([`GpuPath::Exact`]): every query's color has the bits of the CPU `f32`
//!   path, [`meshcolors::filter::sample`] (as the native GPU tests require on lavapipe);
//! - **hardware path**, every format the device can filter ([`GpuPath::Hardware`]): the
//!   device's filter rule is calibrated through the device itself ([`calibrate_format`], the
//!   probes of [`meshcolors_cpu::texture_unit::calibrate`]); when a modelled rule reproduces
//!   every probe, every query's color has the bits of the CPU texture-unit model
//!   ([`meshcolors_cpu::TextureUnitSampler`]) under that rule. When none does, there is no
//!   model to hold the device to: the run is compared with the `f64` gold under the suite's
//!   hardware-path tolerance ([`hardware_gold_tolerance`]) and its [`Check::reference`] says
//!   so, with the calibration's [`Calibration::describe`].
//!
//! A configuration whose capabilities do not meet the scene's requirements (an HDR scene on
//! `Rgba8Unorm`) is skipped with the reason, as the suite does.
//!
//! # Renders
//! The renderer runs in the browser too ([`render_checks`]: [`Renderer::new_async`],
//! [`Renderer::render_offscreen_async`]). Its coverage away from edges must be the suite's;
//! then the render is split into sampling and rasterization
//! ([`meshcolors_conformance::raster_split`], as the suite does): each drawn pixel is the CPU
//! reference of what the fragment filtered (its barycentric query, or on the hardware path its
//! 4D coordinate through the calibrated model), bit for bit, and the fragments' sample points
//! are a conformant rasterization of the scene. The colors' difference from the suite's own
//! image is reported, not held to a limit: it mixes the two rasterizations.

use std::sync::Arc;

use glam::DVec4;
use meshcolors::{
    Capabilities, Color, Error, Filter, LayoutOptions, MipChain, Query, Sampler, TexelFormat,
    filter,
};
use meshcolors_conformance::diff::diff;
use meshcolors_conformance::raster_split::{self, RasterSplit};
use meshcolors_conformance::scene::Scene;
use meshcolors_conformance::tolerance::{AppliedTolerance, NamedTolerance, Tolerance};
use meshcolors_cpu::TextureUnitSampler;
pub use meshcolors_cpu::texture_unit::calibrate::Calibration;
use meshcolors_cpu::texture_unit::calibrate::{calibrate, probe_chain, probe_queries};
use meshcolors_wgpu::{
    GpuContext, GpuPath, HardwareOptions, RenderOptions, Renderer, SamplerOptions, WgpuSampler,
};

/// The filters [`calibrate`] probes, in the order it asks for them.
const PROBE_FILTERS: [Filter; 3] = [Filter::Nearest, Filter::Linear, Filter::Trilinear];

/// The layout a hardware-path sampler built with `options` on a device with `caps` uses: what
/// the model has to be built with (as the suite's `model_reference::for_gpu`).
fn layout_of(format: TexelFormat, hw: HardwareOptions, caps: &Capabilities) -> LayoutOptions {
    LayoutOptions {
        packing: hw.packing,
        placement: hw.placement,
        format,
        unorm: hw.unorm,
        max_dimension: caps
            .max_texture_dimension
            .unwrap_or(LayoutOptions::default().max_dimension),
    }
}

/// Calibrates the device's filter rule for `format`, laid out with the default
/// [`HardwareOptions`] (what [`scene_checks`] samples with), through the device itself.
///
/// [`calibrate`] asks for its probes through a blocking closure; here the probes
/// ([`probe_chain`], [`probe_queries`]) are sampled first, awaiting the device, and the
/// closure replays them, refusing (with [`Error::Unsupported`]) any other request.
///
/// Errors: [`Error::Unsupported`] when the device cannot filter `format`, and those of
/// building and running the sampler.
pub async fn calibrate_format(ctx: &GpuContext, format: TexelFormat) -> Result<Calibration, Error> {
    let hw = HardwareOptions::default();
    let options = SamplerOptions {
        path: GpuPath::Hardware(format),
        mips: true,
        hardware: hw,
    };
    let caps = WgpuSampler::capabilities_for(ctx, options)?;
    let chain = probe_chain()?;
    let faces = chain.topology().face_count();
    let queries = probe_queries(faces);
    let mut sampler = WgpuSampler::new_async(ctx, &chain, options).await?;
    let mut seen = Vec::with_capacity(PROBE_FILTERS.len());
    for f in PROBE_FILTERS {
        let mut out = vec![Color::ZERO; queries.len()];
        sampler.sample_async(f, &queries, &mut out).await?;
        seen.push((f, out));
    }
    let mut replay = |c: &MipChain, f: Filter, q: &[Query], out: &mut [Color]| {
        let sampled = seen.iter().find(|(g, _)| *g == f).map(|(_, o)| o);
        match sampled {
            Some(o)
                if c.topology().face_count() == faces && q == queries && out.len() == o.len() =>
            {
                out.copy_from_slice(o);
                Ok(())
            }
            _ => Err(Error::Unsupported(format!(
                "the calibration asked for {} probes of {} other than those sampled in advance",
                q.len(),
                f.name()
            ))),
        }
    };
    calibrate(
        layout_of(format, hw, &caps),
        caps.precision.unwrap_or_default(),
        &mut replay,
    )
}

/// The suite's tolerance of a hardware-path run against the `f64` gold (conformance's
/// `gpu_tolerance::hardware_tolerance`, restated: that module is private to the suite): inside
/// a lattice cell the texture unit filters bilinearly where the exact filter splits the cell
/// in two triangles, off by at most 1/2 for colors in `[0, 1]`, plus one step of the format;
/// nearest picks the nearest texel centre, which differs on 1/6 of every cell, so 20% of the
/// pixels may differ by more than a step. Bounds of the method, not fits: the only check of a
/// device with no modelled rule, and a weak one, which is why [`Check::reference`] says so.
pub fn hardware_gold_tolerance(format: TexelFormat, filter: Filter) -> NamedTolerance {
    let q = match format {
        TexelFormat::Rgba8Unorm => 1.0 / 255.0,
        TexelFormat::Rgba16Float => 1.0 / 2048.0,
        TexelFormat::Rgba32Float => 1e-6,
    };
    match filter {
        Filter::Nearest => NamedTolerance {
            name: "hardware nearest: square cells, 1/6 of each cell differs (20% of the pixels)",
            tolerance: Tolerance::share(q, 0.2),
        },
        _ => NamedTolerance {
            name: "bilinear cells: |c0 + c3 - c1 - c2| / 4 <= 0.5 for colors in [0, 1]",
            tolerance: Tolerance::new(0.5 + q, 0),
        },
    }
}

/// One run: a scene, a path and a filter, compared with its reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// The scene's name.
    pub scene: String,
    /// The path sampled.
    pub path: GpuPath,
    /// The filter.
    pub filter: Filter,
    /// What the colors were compared with, and under which rule.
    pub reference: String,
    /// Queries compared (the scene's covered pixels).
    pub compared: usize,
    /// The largest absolute channel difference from the reference.
    pub max_error: f64,
    /// Queries whose bits differ from the reference's.
    pub differing: usize,
    /// Queries over the rule's limit (equal to `differing` for a bit-exact rule).
    pub over: usize,
    /// Queries allowed over it.
    pub allowed: usize,
    /// Why the rule compared nothing, if it could not have failed (then the run fails).
    pub vacuous: Option<String>,
}

impl Check {
    /// Whether the run meets its rule.
    pub fn passed(&self) -> bool {
        self.vacuous.is_none() && self.over <= self.allowed
    }

    /// One line for the log: scene, path, filter, verdict, max error, pixels differing.
    pub fn line(&self) -> String {
        let path = match self.path {
            GpuPath::Exact => "exact".to_string(),
            GpuPath::Hardware(f) => format!("hardware {f}"),
        };
        let verdict = if self.passed() { "ok" } else { "FAILED" };
        let vacuous = self
            .vacuous
            .as_ref()
            .map(|v| format!("; compares nothing: {v}"))
            .unwrap_or_default();
        format!(
            "{} {path} {}: {verdict}: max error {:.3e}, {} of {} pixels differ in bits, {} over \
             the limit (allowed {}), vs {}{vacuous}",
            self.scene,
            self.filter.name(),
            self.max_error,
            self.differing,
            self.compared,
            self.over,
            self.allowed,
            self.reference
        )
    }
}

/// What [`scene_checks`] ran: the checks, and the configurations skipped with the reason.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneReport {
    /// One per path and filter run.
    pub checks: Vec<Check>,
    /// `"<scene> <path>: <reason>"` for each configuration the scene's requirements exclude.
    pub skipped: Vec<String>,
}

/// The largest channel difference of two colors; a NaN channel (which `max_element` would
/// skip) is infinitely wrong.
fn channel_error(a: &Color, b: &Color) -> f64 {
    let d = (a.as_dvec4() - b.as_dvec4()).abs();
    if d.is_nan() {
        f64::INFINITY
    } else {
        d.max_element()
    }
}

/// A bit-exact comparison of `got` with `want`.
fn bit_check(
    scene: &str,
    path: GpuPath,
    filter: Filter,
    reference: String,
    want: &[Color],
    got: &[Color],
) -> Check {
    let differing = want
        .iter()
        .zip(got)
        .filter(|(a, b)| a.to_array().map(f32::to_bits) != b.to_array().map(f32::to_bits))
        .count();
    let max_error = want
        .iter()
        .zip(got)
        .map(|(a, b)| channel_error(a, b))
        .fold(0.0, f64::max);
    Check {
        scene: scene.to_string(),
        path,
        filter,
        reference,
        compared: want.len(),
        max_error,
        differing,
        over: differing,
        allowed: 0,
        vacuous: (want.is_empty()).then(|| "0 pixels compared".to_string()),
    }
}

/// The scene's sample runs on `ctx` ([crate docs](crate)): the exact path, and the hardware
/// path for each `(format, calibration)` in `rules` (from [`calibrate_format`]).
///
/// Errors: those of building and running the samplers, the CPU reference and the model (a
/// check that fails is a [`Check`] that did not pass, not an error).
pub async fn scene_checks(
    ctx: &GpuContext,
    scene: &Scene,
    rules: &[(TexelFormat, Calibration)],
) -> Result<SceneReport, Error> {
    let mut report = SceneReport::default();
    let chain: &Arc<MipChain> = &scene.chain;
    let queries = &scene.queries;
    let mips = scene.requirements.mips;
    let mut got = vec![Color::ZERO; queries.len()];

    let options = SamplerOptions {
        path: GpuPath::Exact,
        mips,
        ..SamplerOptions::default()
    };
    let mut exact = WgpuSampler::new_async(ctx, chain, options).await?;
    for f in scene.filters() {
        exact.sample_async(f, queries, &mut got).await?;
        let want = queries
            .iter()
            .map(|q| filter::sample(chain, f, q))
            .collect::<Result<Vec<_>, _>>()?;
        report.checks.push(bit_check(
            &scene.name,
            GpuPath::Exact,
            f,
            "the CPU f32 path (meshcolors::filter::sample), bit-exact".into(),
            &want,
            &got,
        ));
    }
    drop(exact);

    let mut gold_colors: Vec<(Filter, Vec<DVec4>)> = Vec::new();
    for (format, calibration) in rules {
        let path = GpuPath::Hardware(*format);
        let options = SamplerOptions {
            path,
            mips,
            ..SamplerOptions::default()
        };
        let caps = WgpuSampler::capabilities_for(ctx, options)?;
        if let Err(e) = caps.check(&scene.requirements) {
            report
                .skipped
                .push(format!("{} hardware {format}: {e}", scene.name));
            continue;
        }
        let mut sampler = WgpuSampler::new_async(ctx, chain, options).await?;
        let mut model = if calibration.matched {
            Some(TextureUnitSampler::new(chain, calibration.config)?)
        } else {
            None
        };
        for f in scene.filters() {
            sampler.sample_async(f, queries, &mut got).await?;
            let check = match model.as_mut() {
                Some(model) => {
                    let mut want = vec![Color::ZERO; queries.len()];
                    model.sample(f, queries, &mut want)?;
                    // The calibration's own line is the caller's to log once.
                    let reference = format!(
                        "the CPU texture-unit model ({}) under the rule calibrated on the \
                         device, bit-exact",
                        calibration.config.name()
                    );
                    bit_check(&scene.name, path, f, reference, &want, &got)
                }
                None => {
                    if !gold_colors.iter().any(|(g, _)| *g == f) {
                        let mut g =
                            meshcolors_conformance::backends::gold(chain, &scene.requirements)?;
                        let mut out = vec![DVec4::ZERO; queries.len()];
                        g.sample_f64(f, queries, &mut out)?;
                        gold_colors.push((f, out));
                    }
                    let want = gold_colors
                        .iter()
                        .find(|(g, _)| *g == f)
                        .map(|(_, w)| w.as_slice())
                        .unwrap_or_default();
                    let default = hardware_gold_tolerance(*format, f);
                    let t =
                        AppliedTolerance::resolve(&default, &scene.overrides, &sampler.info(), f);
                    let stats = diff(want, &got, t.tolerance.max_diff, None)?;
                    let differing = want
                        .iter()
                        .zip(&got)
                        .filter(|(w, g)| w.as_vec4() != **g)
                        .count();
                    Check {
                        scene: scene.name.clone(),
                        path,
                        filter: f,
                        reference: format!(
                            "the f64 gold within {} ({:e}) -- no modelled rule matches the \
                             device ({}), so there is no bit-exact model to hold it to",
                            t.name,
                            t.tolerance.max_diff,
                            calibration.describe()
                        ),
                        compared: stats.pixels_compared,
                        max_error: stats.max_abs_error,
                        differing,
                        over: stats.pixels_over,
                        allowed: t.tolerance.allowed(stats.pixels_compared),
                        vacuous: stats.nothing_compared(&t.tolerance),
                    }
                }
            };
            report.checks.push(check);
        }
    }
    Ok(report)
}

/// Pixels whose render colors [`RenderCheck`] reports as over: `1e-3`, twice the suite's
/// limit for an exact render on lavapipe (`5e-4`), so a pixel counted here is far from `f32`
/// interpolation noise.
pub const RENDER_REPORT_DIFF: f32 = 1e-3;

/// One render: a scene drawn by [`Renderer`] on the device, against the suite's rasterizer.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderCheck {
    /// The scene's name.
    pub scene: String,
    /// The path drawn.
    pub path: GpuPath,
    /// The filter.
    pub filter: Filter,
    /// Pixels compared: those at least one pixel away from any silhouette or face edge of
    /// the suite's rasterization ([`meshcolors_cpu::raster::GBuffer::edge_mask`]).
    pub compared: usize,
    /// Compared pixels that one image covers and the other does not: the check (must be 0).
    pub coverage_mismatch: usize,
    /// The largest channel difference from the suite's render of the same path (the CPU
    /// reference at the suite's queries) over the compared pixels both cover: reported only.
    pub max_error: f64,
    /// Compared pixels over [`RENDER_REPORT_DIFF`]: reported only.
    pub over: usize,
    /// The render split into sampling and rasterization
    /// ([`meshcolors_conformance::raster_split`]): each drawn pixel the CPU reference of the
    /// fragment's own query (exact path) or 4D coordinate (hardware path, the model under the
    /// rule calibrated on the device), bit for bit, and the rasterization within the bounds of
    /// any conformant device. `Err` says why there is none (no modelled rule matched the
    /// device: then the colors are only reported).
    pub split: Result<RasterSplit, String>,
}

impl RenderCheck {
    /// Whether the device covered exactly the pixels the suite's rasterizer covers away from
    /// edges and, where there is a split, its sampling is bit-exact and its rasterization
    /// within bounds. Without a split (no model of the device's filtering) the colors are
    /// reported, not held to a limit.
    pub fn passed(&self) -> bool {
        let split_ok = match &self.split {
            Ok(s) => s.sampling_differing == 0 && s.within_bounds() && s.drawn > 0,
            Err(_) => true,
        };
        self.compared > 0 && self.coverage_mismatch == 0 && split_ok
    }

    /// One line for the log.
    pub fn line(&self) -> String {
        let path = match self.path {
            GpuPath::Exact => "exact".to_string(),
            GpuPath::Hardware(f) => format!("hardware {f}"),
        };
        let verdict = if self.passed() { "ok" } else { "FAILED" };
        let split = match &self.split {
            Ok(s) => s.describe(),
            Err(e) => format!("no split: {e}; colors reported, not checked"),
        };
        format!(
            "{} render {path} {}: {verdict}: {} of {} pixels away from edges covered \
             differently; against the suite's image: max error {:.3e}, {} pixels over {:e}; {split}",
            self.scene,
            self.filter.name(),
            self.coverage_mismatch,
            self.compared,
            self.max_error,
            self.over,
            RENDER_REPORT_DIFF
        )
    }
}

/// The renderer in the browser: `scene` drawn by [`Renderer::new_async`] and
/// [`Renderer::render_offscreen_async`] into an `Rgba32Float` target cleared to the suite's
/// background, on the exact path with every filter the scene declares, and on the hardware
/// path for each `(format, calibration)` of `rules` the scene's requirements allow, with its
/// last filter (the colors compared with the model under that calibration, or with the exact
/// reference when none matched). See [`RenderCheck`] for what is checked.
///
/// Errors: those of the renderer ([`Error::Unsupported`] where `Rgba32Float` is not a render
/// target) and of the references.
pub async fn render_checks(
    ctx: &GpuContext,
    scene: &Scene,
    rules: &[(TexelFormat, Calibration)],
) -> Result<Vec<RenderCheck>, Error> {
    let edges = scene.gbuffer.edge_mask();
    let mut runs: Vec<(GpuPath, Filter, Option<&Calibration>)> =
        scene.filters().map(|f| (GpuPath::Exact, f, None)).collect();
    if let Some(last) = scene.filters().last() {
        for (format, calibration) in rules {
            let options = SamplerOptions {
                path: GpuPath::Hardware(*format),
                mips: scene.requirements.mips,
                ..SamplerOptions::default()
            };
            if WgpuSampler::capabilities_for(ctx, options)?
                .check(&scene.requirements)
                .is_ok()
            {
                runs.push((GpuPath::Hardware(*format), last, Some(calibration)));
            }
        }
    }
    let mut checks = Vec::with_capacity(runs.len());
    for (path, filter, calibration) in runs {
        let options = RenderOptions {
            path,
            filter,
            mips: scene.requirements.mips,
            ..RenderOptions::default()
        };
        let r = Renderer::new_async(ctx, &scene.chain, &scene.mesh.positions, options).await?;
        let img = r
            .render_offscreen_async(
                scene.camera.width,
                scene.camera.height,
                scene.camera.view_proj_f32(),
                meshcolors_conformance::scene::BACKGROUND,
            )
            .await?;
        let (w, h, vp) = (
            scene.camera.width,
            scene.camera.height,
            scene.camera.view_proj_f32(),
        );
        let mut model = match calibration {
            Some(c) if c.matched => Some(TextureUnitSampler::new(&scene.chain, c.config)?),
            _ => None,
        };
        let split = match (path, &model, calibration) {
            (GpuPath::Exact, _, _) => {
                let qs = r.render_queries_offscreen_async(w, h, vp).await?;
                Ok(raster_split::split(scene, filter, &qs.pixels, &img.pixels)?)
            }
            (GpuPath::Hardware(_), Some(m), Some(c)) => {
                let cs = r.render_coords_offscreen_async(w, h, vp).await?;
                let name = c.config.name();
                Ok(raster_split::split_hardware(
                    scene,
                    filter,
                    m,
                    &name,
                    &cs.pixels,
                    &img.pixels,
                )?)
            }
            (GpuPath::Hardware(_), _, c) => Err(format!(
                "no modelled rule matches the device{}",
                c.map(|c| format!(" ({})", c.describe()))
                    .unwrap_or_default()
            )),
        };
        let mut want = vec![Color::ZERO; scene.queries.len()];
        match model.as_mut() {
            Some(m) => m.sample(filter, &scene.queries, &mut want)?,
            _ => {
                for (w, q) in want.iter_mut().zip(&scene.queries) {
                    *w = filter::sample(&scene.chain, filter, q)?;
                }
            }
        }
        let want = scene.to_image(&want, meshcolors_conformance::scene::BACKGROUND);
        let mut check = RenderCheck {
            scene: scene.name.clone(),
            path,
            filter,
            compared: 0,
            coverage_mismatch: 0,
            max_error: 0.0,
            over: 0,
            split,
        };
        for ((cpu, gpu), (&edge, frag)) in want
            .iter()
            .zip(&img.pixels)
            .zip(edges.iter().zip(&scene.gbuffer.pixels))
        {
            // A covered pixel whose reference is the background color cannot tell coverage.
            if edge || (frag.is_some() && *cpu == meshcolors_conformance::scene::BACKGROUND) {
                continue;
            }
            check.compared += 1;
            let gpu_covered = *gpu != meshcolors_conformance::scene::BACKGROUND;
            if gpu_covered != frag.is_some() {
                check.coverage_mismatch += 1;
            } else if gpu_covered {
                let d = channel_error(cpu, gpu);
                check.max_error = check.max_error.max(d);
                check.over += usize::from(d > f64::from(RENDER_REPORT_DIFF));
            }
        }
        checks.push(check);
    }
    Ok(checks)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(want: &[Color], got: &[Color]) -> Check {
        bit_check("s", GpuPath::Exact, Filter::Linear, "r".into(), want, got)
    }

    #[test]
    fn a_bit_check_counts_every_differing_bit_pattern() {
        let a = Color::new(0.25, 0.5, 0.75, 1.0);
        let c = check(&[a, a], &[a, a]);
        assert!(c.passed());
        assert_eq!((c.differing, c.max_error), (0, 0.0));
        // One ulp, and a sign of zero: both differ in bits.
        let ulp = Color::new(f32::from_bits(0.25f32.to_bits() + 1), 0.5, 0.75, 1.0);
        let zero = Color::new(0.0, 0.0, 0.0, 0.0);
        let neg = Color::new(-0.0, 0.0, 0.0, 0.0);
        let c = check(&[a, zero], &[ulp, neg]);
        assert!(!c.passed());
        assert_eq!((c.differing, c.over, c.allowed), (2, 2, 0));
        assert_eq!(c.max_error, f64::from(ulp.x) - 0.25);
    }

    #[test]
    fn a_nan_is_infinitely_wrong_and_nothing_compared_fails() {
        let a = Color::new(0.25, 0.5, 0.75, 1.0);
        let c = check(&[a], &[Color::new(f32::NAN, 0.5, 0.75, 1.0)]);
        assert_eq!(c.max_error, f64::INFINITY);
        assert!(!c.passed());
        let empty = check(&[], &[]);
        assert!(empty.vacuous.is_some());
        assert!(!empty.passed());
    }

    #[test]
    fn a_render_passes_only_with_pixels_compared_and_equal_coverage() {
        let mut r = RenderCheck {
            scene: "s".into(),
            path: GpuPath::Exact,
            filter: Filter::Nearest,
            compared: 10,
            coverage_mismatch: 0,
            // Colors against the suite's image are reported, not checked.
            max_error: 0.9,
            over: 10,
            split: Err("no model".into()),
        };
        assert!(r.passed());
        r.coverage_mismatch = 1;
        assert!(!r.passed());
        r.coverage_mismatch = 0;
        r.compared = 0;
        assert!(!r.passed());
    }

    #[test]
    fn the_gold_tolerance_is_the_suites_bound_plus_one_format_step() {
        let t = hardware_gold_tolerance(TexelFormat::Rgba8Unorm, Filter::Linear).tolerance;
        assert_eq!(
            (t.max_diff, t.max_pixels, t.fraction),
            (0.5 + 1.0 / 255.0, 0, 0.0)
        );
        let n = hardware_gold_tolerance(TexelFormat::Rgba16Float, Filter::Nearest).tolerance;
        assert_eq!(
            (n.max_diff, n.max_pixels, n.fraction),
            (1.0 / 2048.0, 0, 0.2)
        );
    }
}
