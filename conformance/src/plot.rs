//! The error-versus-cost picture of `index.html`: the speed-for-accuracy trade a user chooses
//! from, as inline SVG (no script, no external asset).
//!
//! One picture per scene. The left panel has one marker per sample run ([`cost_points`]):
//! x = time per sample relative to the scene's exact CPU `f32` run ([`baseline`]), y = RMS
//! error against the gold reference. The right panel has one marker per hardware layout
//! ([`crate::cpu_texture_unit::LayoutRecord`]): x = allocated texels per shared sample, y = the
//! largest seam difference. Both axes are logarithmic; an error of exactly zero has no place on
//! a log axis, so it is drawn on a floor line below the axis, labelled "0".
//!
//! Render runs are left out: their time includes rasterization, so it is not a cost per
//! sample of the filter.

use std::fmt::Write as _;

use crate::cpu_texture_unit::LayoutRecord;
use crate::runner::{Report, RunKind, RunRecord};

/// A logarithmic axis: maps `[lo, hi]` (both positive) onto pixels `[px_lo, px_hi]`.
///
/// `px_hi < px_lo` is allowed (a y axis, where larger values are drawn higher up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogScale {
    log_lo: f64,
    log_hi: f64,
    px_lo: f64,
    px_hi: f64,
}

impl LogScale {
    /// The scale, or `None` unless `0 < lo < hi` are finite and the pixels differ.
    pub fn new(lo: f64, hi: f64, px_lo: f64, px_hi: f64) -> Option<Self> {
        let ok = lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo && px_lo != px_hi;
        ok.then(|| Self {
            log_lo: lo.log10(),
            log_hi: hi.log10(),
            px_lo,
            px_hi,
        })
    }

    /// The smallest value of the axis.
    pub fn lo(&self) -> f64 {
        10f64.powf(self.log_lo)
    }

    /// The largest value of the axis.
    pub fn hi(&self) -> f64 {
        10f64.powf(self.log_hi)
    }

    /// The pixel coordinate of `v` (not clamped: a value outside the axis lands outside).
    pub fn position(&self, v: f64) -> f64 {
        let t = (v.log10() - self.log_lo) / (self.log_hi - self.log_lo);
        self.px_lo + t * (self.px_hi - self.px_lo)
    }
}

/// One sample run of the left panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostPoint {
    /// Index of the run in [`Report::runs`].
    pub run: usize,
    /// The baseline run's samples per second divided by this run's: relative time per sample.
    pub cost: f64,
    /// [`RunRecord::rms_error`] against the gold reference (may be zero).
    pub rms: f64,
}

/// The scene's cost baseline: the `cpu` backend's exact `f32` run (`exact-f32, parallel`),
/// linear filter, falling back to the first exact `f32` run of `cpu` with any filter.
pub fn baseline<'a>(report: &'a Report, scene: &str) -> Option<&'a RunRecord> {
    let exact_cpu = |r: &&RunRecord| {
        r.scene == scene
            && r.kind == RunKind::Sample
            && r.backend == "cpu"
            && r.path == "exact"
            && r.format == "f32"
            && r.detail.starts_with("exact-f32")
            && r.samples_per_second.is_finite()
            && r.samples_per_second > 0.0
    };
    let mut candidates = report.runs.iter().filter(exact_cpu);
    let first = candidates.clone().next();
    candidates
        .find(|r| r.detail == "exact-f32, parallel" && r.filter == "linear")
        .or(first)
}

/// The runs of the left panel: every sample run of `scene` that measured a throughput and an
/// error, in [`Report::runs`] order; empty without a [`baseline`].
pub fn cost_points(report: &Report, scene: &str) -> Vec<CostPoint> {
    let Some(base) = baseline(report, scene) else {
        return Vec::new();
    };
    report
        .runs
        .iter()
        .enumerate()
        .filter(|(_, r)| {
            r.scene == scene
                && r.kind == RunKind::Sample
                && r.error.is_none()
                && r.rms_error.is_finite()
                && r.rms_error >= 0.0
                && r.samples_per_second.is_finite()
                && r.samples_per_second > 0.0
        })
        .map(|(run, r)| CostPoint {
            run,
            cost: base.samples_per_second / r.samples_per_second,
            rms: r.rms_error,
        })
        .collect()
}

// Geometry of one picture, in SVG user units (= CSS pixels).
const WIDTH: f64 = 1000.0;
const TOP: f64 = 24.0;
/// Bottom of the logarithmic part of the y axis.
const LOG_BOTTOM: f64 = 318.0;
/// The floor line for zero errors, below the log part.
const FLOOR: f64 = 342.0;
/// Bottom of the frame.
const FRAME_BOTTOM: f64 = 354.0;
const MAIN: (f64, f64) = (78.0, 600.0);
const MEMORY: (f64, f64) = (700.0, 975.0);
/// Space between the frame and the ends of an axis, so that no marker is cut by the frame.
const PAD: f64 = 10.0;
const LEGEND_TOP: f64 = 418.0;
const ROW: f64 = 18.0;

const PALETTE: [&str; 14] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#393b79", "#a55194", "#637939", "#843c39",
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Marker shapes, one per texel format; `f32` is the exact path's shared storage.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Circle,
    Triangle,
    Square,
    Diamond,
    Cross,
}

const FORMATS: [(&str, Shape); 4] = [
    ("f32", Shape::Circle),
    ("Rgba8Unorm", Shape::Triangle),
    ("Rgba16Float", Shape::Square),
    ("Rgba32Float", Shape::Diamond),
];

fn shape_of(format: &str) -> Shape {
    FORMATS
        .iter()
        .find(|(f, _)| *f == format)
        .map_or(Shape::Cross, |(_, s)| *s)
}

/// How a marker is filled: the filter of a sample run (nearest hollow, linear solid,
/// trilinear solid with a white centre), solid for a layout.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fill {
    Hollow,
    Solid,
    Dotted,
}

const FILTERS: [(&str, Fill); 3] = [
    ("nearest", Fill::Hollow),
    ("linear", Fill::Solid),
    ("trilinear", Fill::Dotted),
];

fn fill_of(filter: &str) -> Fill {
    FILTERS
        .iter()
        .find(|(f, _)| *f == filter)
        .map_or(Fill::Solid, |(_, s)| *s)
}

/// The SVG elements of a marker centred on the origin.
fn marker(shape: Shape, fill: Fill, colour: &str) -> String {
    let d = match shape {
        Shape::Circle => "M-5,0a5,5 0 1,0 10,0a5,5 0 1,0 -10,0Z",
        Shape::Triangle => "M0,-6L5.5,4L-5.5,4Z",
        Shape::Square => "M-4.5,-4.5H4.5V4.5H-4.5Z",
        Shape::Diamond => "M0,-6L6,0L0,6L-6,0Z",
        Shape::Cross => "M-5,-5L5,5M-5,5L5,-5",
    };
    let (paint, opacity) = match (shape, fill) {
        (Shape::Cross, _) | (_, Fill::Hollow) => ("none", "1"),
        _ => (colour, "0.75"),
    };
    let mut s = format!(
        "<path d=\"{d}\" fill=\"{paint}\" fill-opacity=\"{opacity}\" stroke=\"{colour}\" stroke-width=\"1.5\"/>"
    );
    if fill == Fill::Dotted && shape != Shape::Cross {
        s.push_str("<circle r=\"1.8\" fill=\"#fff\"/>");
    }
    s
}

/// `1`, `2`, `5` times a power of ten at or below `v` (`up = false`) or at or above it.
fn nice(v: f64, up: bool) -> f64 {
    let k = v.log10().floor();
    let p = 10f64.powf(k);
    let m = v / p;
    // A relative tolerance, so that 2.0000000001 still counts as 2.
    let eps = 1e-9;
    if up {
        [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .find(|c| *c >= m - eps)
            .unwrap_or(10.0)
            * p
    } else {
        [5.0, 2.0, 1.0]
            .into_iter()
            .find(|c| *c <= m + eps)
            .unwrap_or(1.0)
            * p
    }
}

/// Tick values of a cost axis: 1-2-5 steps up to three decades, decades beyond.
fn cost_ticks(s: &LogScale) -> Vec<f64> {
    let decades_only = s.log_hi - s.log_lo > 3.0 + 1e-9;
    let mut v = Vec::new();
    let mut k = s.log_lo.floor();
    while k <= s.log_hi.ceil() {
        let mantissas: &[f64] = if decades_only {
            &[1.0]
        } else {
            &[1.0, 2.0, 5.0]
        };
        for m in mantissas {
            let t = m * 10f64.powf(k);
            if t >= s.lo() * (1.0 - 1e-9) && t <= s.hi() * (1.0 + 1e-9) {
                v.push(t);
            }
        }
        k += 1.0;
    }
    v
}

/// Decade ticks of an error axis, every second decade beyond ten.
fn decade_ticks(s: &LogScale) -> Vec<f64> {
    let lo = s.log_lo.round();
    let hi = s.log_hi.round();
    let step = if hi - lo > 10.0 { 2.0 } else { 1.0 };
    let mut v = Vec::new();
    let mut k = lo;
    while k <= hi {
        v.push(k);
        k += step;
    }
    v
}

/// A cost tick label: plain decimals (`0.05`, `2`, `100`), powers of ten when far from 1.
fn cost_label(v: f64) -> String {
    let k = v.log10().floor();
    if !(-3.0..=4.0).contains(&k) {
        return format!("{v:.0e}");
    }
    let digits = if k < 0.0 { (-k) as usize } else { 0 };
    format!("{v:.digits$}")
}

/// `10` with the exponent raised.
fn power_label(k: f64) -> String {
    if k == 0.0 {
        "1".into()
    } else {
        format!("10<tspan dy=\"-6\" font-size=\"9\">{k:.0}</tspan>")
    }
}

/// The decade-aligned error axis over the positive values of `errors`.
fn error_scale(errors: impl Iterator<Item = f64>) -> Option<LogScale> {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for e in errors.filter(|e| e.is_finite() && *e > 0.0) {
        lo = lo.min(e);
        hi = hi.max(e);
    }
    if hi == 0.0 {
        // Only zeros: any decade range will do, the markers are all on the floor.
        (lo, hi) = (1e-8, 1e-1);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let mut hi = 10f64.powf(hi.log10().ceil());
    if hi <= lo {
        hi = lo * 10.0;
    }
    LogScale::new(lo, hi, LOG_BOTTOM, TOP + PAD)
}

fn cost_scale(costs: impl Iterator<Item = f64>, px: (f64, f64)) -> Option<LogScale> {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for c in costs.filter(|c| c.is_finite() && *c > 0.0) {
        lo = lo.min(c);
        hi = hi.max(c);
    }
    if hi == 0.0 {
        return None;
    }
    let lo = nice(lo, false);
    let mut hi = nice(hi, true);
    if hi <= lo {
        hi = nice(lo * 1.5, true);
    }
    LogScale::new(lo, hi, px.0 + PAD, px.1 - PAD)
}

/// The y coordinate of an error: on the log axis, or on the floor line for zero.
fn y_of(s: &LogScale, e: f64) -> f64 {
    if e > 0.0 { s.position(e) } else { FLOOR }
}

/// Frame, grid, ticks, the zero floor and the axis titles of one panel.
fn axes(
    h: &mut String,
    px: (f64, f64),
    x: &LogScale,
    xticks: &[f64],
    y: &LogScale,
    titles: [&str; 2],
) {
    let (x0, x1) = px;
    let _ = write!(
        h,
        "<rect x=\"{x0}\" y=\"{TOP}\" width=\"{w}\" height=\"{hgt}\" fill=\"#fff\" stroke=\"#444\"/>",
        w = x1 - x0,
        hgt = FRAME_BOTTOM - TOP
    );
    for k in decade_ticks(y) {
        let py = y.position(10f64.powf(k));
        let _ = write!(
            h,
            "<line x1=\"{x0}\" y1=\"{py:.1}\" x2=\"{x1}\" y2=\"{py:.1}\" stroke=\"#ddd\"/>\
             <text x=\"{tx}\" y=\"{ty:.1}\" text-anchor=\"end\">{}</text>",
            power_label(k),
            tx = x0 - 6.0,
            ty = py + 4.0
        );
    }
    // The floor for zero errors, set apart from the log axis by a break.
    let _ = write!(
        h,
        "<line x1=\"{x0}\" y1=\"{FLOOR}\" x2=\"{x1}\" y2=\"{FLOOR}\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\
         <text x=\"{tx}\" y=\"{ty}\" text-anchor=\"end\">0</text>\
         <path d=\"M{a},{b1}l8,-4M{a},{b2}l8,-4\" stroke=\"#444\"/>",
        tx = x0 - 6.0,
        ty = FLOOR + 4.0,
        a = x0 - 4.0,
        b1 = (LOG_BOTTOM + FLOOR) / 2.0 + 1.0,
        b2 = (LOG_BOTTOM + FLOOR) / 2.0 + 5.0,
    );
    for &t in xticks {
        let px = x.position(t);
        let _ = write!(
            h,
            "<line x1=\"{px:.1}\" y1=\"{TOP}\" x2=\"{px:.1}\" y2=\"{FRAME_BOTTOM}\" stroke=\"#eee\"/>\
             <line x1=\"{px:.1}\" y1=\"{FRAME_BOTTOM}\" x2=\"{px:.1}\" y2=\"{tb}\" stroke=\"#444\"/>\
             <text x=\"{px:.1}\" y=\"{ty}\" text-anchor=\"middle\">{}</text>",
            cost_label(t),
            tb = FRAME_BOTTOM + 4.0,
            ty = FRAME_BOTTOM + 17.0
        );
    }
    let _ = write!(
        h,
        "<text x=\"{cx}\" y=\"{ty}\" text-anchor=\"middle\">{}</text>\
         <text transform=\"translate({lx},{cy}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
        esc(titles[0]),
        esc(titles[1]),
        cx = (x0 + x1) / 2.0,
        ty = FRAME_BOTTOM + 36.0,
        lx = x0 - 52.0,
        cy = (TOP + FRAME_BOTTOM) / 2.0
    );
}

/// Ticks of a memory-ratio axis: 1-2-5 steps, plus its ends when it spans less than a step.
fn memory_ticks(s: &LogScale) -> Vec<f64> {
    let t = cost_ticks(s);
    if t.len() >= 2 {
        t
    } else {
        vec![s.lo(), s.hi()]
    }
}

/// Colour keys (`backend/path`) in the order they first appear in the report, so that a
/// backend keeps its colour in every scene's picture.
fn colour_keys(report: &Report) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for r in report.runs.iter().filter(|r| r.kind == RunKind::Sample) {
        let k = format!("{}/{}", r.backend, r.path);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys
}

fn colour(keys: &[String], key: &str) -> &'static str {
    keys.iter()
        .position(|k| k == key)
        .map_or("#000", |i| PALETTE[i % PALETTE.len()])
}

/// Colours of the layout panel, one per packing/placement.
fn layout_keys(layouts: &[&LayoutRecord]) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for l in layouts {
        let k = format!("{}/{}", l.packing, l.placement);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys
}

/// Legend entries laid out left to right in rows, each as wide as its label; returns the y
/// below the last row.
fn legend_row(h: &mut String, y: f64, title: &str, entries: &[(String, String)]) -> f64 {
    const LEFT: f64 = 130.0;
    // Wide enough for 12 px sans-serif text of that many characters.
    let width = |label: &str| 12.0 + 7.0 * label.chars().count() as f64 + 22.0;
    let _ = write!(
        h,
        "<text x=\"10\" y=\"{ty}\" font-weight=\"bold\">{}</text>",
        esc(title),
        ty = y + 4.0
    );
    let mut x = LEFT;
    let mut y = y;
    for (mark, label) in entries {
        if x > LEFT && x + width(label) > WIDTH {
            x = LEFT;
            y += ROW;
        }
        let _ = write!(
            h,
            "<g transform=\"translate({x},{y})\">{mark}</g><text x=\"{tx}\" y=\"{ty}\">{}</text>",
            esc(label),
            tx = x + 12.0,
            ty = y + 4.0
        );
        x += width(label).max(110.0);
    }
    y + ROW + 4.0
}

/// The picture of one scene: `None` when the scene has no [`cost_points`].
pub fn scene_svg(report: &Report, scene: &str) -> Option<String> {
    let points = cost_points(report, scene);
    let base = baseline(report, scene)?;
    if points.is_empty() {
        return None;
    }
    let layouts: Vec<&LayoutRecord> = report.layouts.iter().filter(|l| l.scene == scene).collect();
    let xs = cost_scale(points.iter().map(|p| p.cost), MAIN)?;
    let ys = error_scale(points.iter().map(|p| p.rms))?;
    let keys = colour_keys(report);

    let mut body = String::new();
    axes(
        &mut body,
        MAIN,
        &xs,
        &cost_ticks(&xs),
        &ys,
        [
            &format!(
                "time per sample relative to {} {}, {} ({:.3e} samples/s = 1; log)",
                base.backend, base.detail, base.filter, base.samples_per_second
            ),
            "RMS error vs gold f64 (log)",
        ],
    );
    // The baseline's own cost.
    let bx = xs.position(1.0);
    let _ = write!(
        body,
        "<line x1=\"{bx:.1}\" y1=\"{TOP}\" x2=\"{bx:.1}\" y2=\"{FRAME_BOTTOM}\" stroke=\"#888\" stroke-dasharray=\"2 2\"/>\
         <text x=\"{tx:.1}\" y=\"{ty}\" font-size=\"10\" fill=\"#666\">baseline</text>",
        tx = bx + 3.0,
        ty = LOG_BOTTOM + 14.0
    );
    let _ = write!(
        body,
        "<text x=\"{MAIN_X}\" y=\"14\" font-weight=\"bold\">error versus cost: {} sample runs</text>",
        points.len(),
        MAIN_X = MAIN.0
    );
    for p in &points {
        let r = &report.runs[p.run];
        let key = format!("{}/{}", r.backend, r.path);
        let _ = write!(
            body,
            "<g class=\"pt\" transform=\"translate({:.2},{:.2})\"><title>{}</title>{}</g>",
            xs.position(p.cost),
            y_of(&ys, p.rms),
            esc(&format!(
                "{} {} {} {} ({}): rms {:.3e}, max {:.3e}, {:.3e} samples/s, cost {:.3}{}",
                r.backend,
                r.path,
                r.filter,
                r.format,
                r.detail,
                r.rms_error,
                r.max_abs_error,
                r.samples_per_second,
                p.cost,
                if r.passed { "" } else { ", FAILED" }
            )),
            marker(shape_of(&r.format), fill_of(&r.filter), colour(&keys, &key))
        );
    }

    let mut legend_y = LEGEND_TOP;
    let mut used_keys: Vec<String> = Vec::new();
    for p in &points {
        let r = &report.runs[p.run];
        let k = format!("{}/{}", r.backend, r.path);
        if !used_keys.contains(&k) {
            used_keys.push(k);
        }
    }
    let entries: Vec<(String, String)> = used_keys
        .iter()
        .map(|k| {
            (
                marker(Shape::Circle, Fill::Solid, colour(&keys, k)),
                k.clone(),
            )
        })
        .collect();
    legend_y = legend_row(&mut body, legend_y, "backend/path", &entries);
    let entries: Vec<(String, String)> = FORMATS
        .iter()
        .map(|(f, s)| (marker(*s, Fill::Solid, "#555"), (*f).to_string()))
        .collect();
    legend_y = legend_row(&mut body, legend_y, "format", &entries);
    let entries: Vec<(String, String)> = FILTERS
        .iter()
        .map(|(f, s)| (marker(Shape::Circle, *s, "#555"), (*f).to_string()))
        .collect();
    legend_y = legend_row(&mut body, legend_y, "filter", &entries);

    if let (Some(ms), Some(mys)) = (
        cost_scale(layouts.iter().map(|l| l.allocated_ratio), MEMORY),
        error_scale(layouts.iter().map(|l| l.seam_linear.max(l.seam_trilinear))),
    ) {
        let lkeys = layout_keys(&layouts);
        axes(
            &mut body,
            MEMORY,
            &ms,
            &memory_ticks(&ms),
            &mys,
            [
                "allocated texels per shared sample (log)",
                "largest seam difference (log)",
            ],
        );
        let _ = write!(
            body,
            "<text x=\"{x}\" y=\"14\" font-weight=\"bold\">memory versus seams: {} layouts</text>",
            layouts.len(),
            x = MEMORY.0
        );
        for l in &layouts {
            let key = format!("{}/{}", l.packing, l.placement);
            let c = lkeys
                .iter()
                .position(|k| *k == key)
                .map_or("#000", |i| PALETTE[(PALETTE.len() - 1 - i) % PALETTE.len()]);
            let seam = l.seam_linear.max(l.seam_trilinear);
            let format = l.config.split('/').next().unwrap_or("");
            let _ = write!(
                body,
                "<g class=\"lt\" transform=\"translate({:.2},{:.2})\"><title>{}</title>{}</g>",
                ms.position(l.allocated_ratio),
                y_of(&mys, seam),
                esc(&format!(
                    "{}: {:.3} texels/sample, {} bytes, seam {:.3e}",
                    l.config, l.allocated_ratio, l.bytes, seam
                )),
                marker(shape_of(format), Fill::Solid, c)
            );
        }
        let entries: Vec<(String, String)> = lkeys
            .iter()
            .enumerate()
            .map(|(i, k)| {
                (
                    marker(
                        Shape::Circle,
                        Fill::Solid,
                        PALETTE[(PALETTE.len() - 1 - i) % PALETTE.len()],
                    ),
                    k.clone(),
                )
            })
            .collect();
        legend_y = legend_row(&mut body, legend_y, "layout (right)", &entries);
    }

    let height = legend_y + 4.0;
    Some(format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{height}\" \
         viewBox=\"0 0 {WIDTH} {height}\" font-family=\"sans-serif\" font-size=\"12\" \
         role=\"img\"><title>{}: error versus cost</title>\
         <rect width=\"{WIDTH}\" height=\"{height}\" fill=\"#fafafa\"/>{body}</svg>",
        esc(scene)
    ))
}

/// The anisotropic picture of one scene ([`crate::anisotropic`]): one marker per method with
/// an error and a cost; x = time relative to the same configuration's trilinear
/// ([`crate::anisotropic::AnisotropicRecord::cost_vs_trilinear`]), y = RMS error against the
/// exact anisotropic gold; colour per method (the texture-unit model's configurations share
/// their method's colour), shape per format, trilinear dotted. `None` without such methods.
pub fn anisotropic_svg(report: &Report, scene: &str) -> Option<String> {
    let recs: Vec<&crate::anisotropic::AnisotropicRecord> = report
        .anisotropic
        .iter()
        .filter(|r| {
            r.scene == scene
                && r.error.is_none()
                && r.rms_error.is_finite()
                && r.cost_vs_trilinear
                    .is_some_and(|c| c.is_finite() && c > 0.0)
        })
        .collect();
    if recs.is_empty() {
        return None;
    }
    let cost = |r: &crate::anisotropic::AnisotropicRecord| r.cost_vs_trilinear.unwrap_or(1.0);
    let xs = cost_scale(recs.iter().map(|r| cost(r)), MAIN)?;
    let ys = error_scale(recs.iter().map(|r| r.rms_error))?;
    // The method without the configuration: what the colour stands for.
    let key =
        |r: &crate::anisotropic::AnisotropicRecord| format!("{}: {}", r.kind_name(), r.method);
    let mut keys: Vec<String> = Vec::new();
    for r in &recs {
        let k = key(r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut body = String::new();
    axes(
        &mut body,
        MAIN,
        &xs,
        &cost_ticks(&xs),
        &ys,
        [
            "time relative to the same configuration's trilinear (log)",
            "RMS error vs exact anisotropic gold f64 (log)",
        ],
    );
    let _ = write!(
        body,
        "<text x=\"{x}\" y=\"14\" font-weight=\"bold\">anisotropic filtering: error versus cost, \
         {} methods</text>",
        recs.len(),
        x = MAIN.0
    );
    for r in &recs {
        let k = key(r);
        let fill = if r.filter == "trilinear" {
            Fill::Dotted
        } else {
            Fill::Solid
        };
        let _ = write!(
            body,
            "<g class=\"pt\" transform=\"translate({:.2},{:.2})\"><title>{}</title>{}</g>",
            xs.position(cost(r)),
            y_of(&ys, r.rms_error),
            esc(&format!(
                "{} {} {} ({}): rms {:.3e} (in face {:.3e}, crossing {:.3e}), max {:.3e}, cost {:.3}{}",
                r.backend,
                r.method,
                r.format,
                r.detail,
                r.rms_error,
                r.rms_in_face,
                r.rms_crossing,
                r.max_abs_error,
                cost(r),
                if r.measured.is_some() {
                    ", measured"
                } else {
                    ", checked"
                }
            )),
            marker(shape_of(&r.format), fill, colour(&keys, &k))
        );
    }
    let entries: Vec<(String, String)> = keys
        .iter()
        .map(|k| {
            (
                marker(Shape::Circle, Fill::Solid, colour(&keys, k)),
                k.clone(),
            )
        })
        .collect();
    let mut legend_y = legend_row(&mut body, LEGEND_TOP, "method", &entries);
    let entries: Vec<(String, String)> = FORMATS
        .iter()
        .map(|(f, s)| (marker(*s, Fill::Solid, "#555"), (*f).to_string()))
        .collect();
    legend_y = legend_row(&mut body, legend_y, "format", &entries);
    let height = legend_y + 4.0;
    Some(format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{height}\" \
         viewBox=\"0 0 {WIDTH} {height}\" font-family=\"sans-serif\" font-size=\"12\" \
         role=\"img\"><title>{}: anisotropic error versus cost</title>\
         <rect width=\"{WIDTH}\" height=\"{height}\" fill=\"#fafafa\"/>{body}</svg>",
        esc(scene)
    ))
}

/// The `index.html` section: a heading, a note on how to read it, one [`scene_svg`] per scene
/// of the report that has one; empty when none has.
pub fn html(report: &Report) -> String {
    let svgs: Vec<(String, String)> = report
        .scenes
        .iter()
        .filter_map(|s| scene_svg(report, &s.name).map(|svg| (s.name.clone(), svg)))
        .collect();
    if svgs.is_empty() {
        return String::new();
    }
    let mut h = String::from(
        "<h2>Error versus cost</h2><p>Left: one marker per sample run; x = time per sample \
         relative to the scene's exact CPU f32 run (its samples/s over the run's), y = RMS error \
         against the gold reference; zero errors lie on the dashed floor line \"0\". Right: one \
         marker per hardware layout; x = allocated texels per shared sample, y = the larger of \
         the linear and trilinear seam differences. Lower left is better; hover a marker for the \
         run. Timings are single measurements on this machine.</p>",
    );
    for (name, svg) in svgs {
        let _ = write!(h, "<h3>{}</h3>{svg}", esc(&name));
        if let Some(a) = anisotropic_svg(report, &name) {
            let _ = write!(
                h,
                "<p>{}: anisotropic methods against the exact anisotropic gold; x = time \
                 relative to the same configuration's trilinear (dotted markers, at 1).</p>{a}",
                esc(&name)
            );
        }
    }
    h
}
