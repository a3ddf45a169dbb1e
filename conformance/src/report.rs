//! The report: a text table, `results.json` and `index.html`.

use std::fmt::Write as _;
use std::path::Path;

use crate::HarnessError;
use crate::runner::{Report, RunKind};

/// The version of the `results.json` layout.
pub const RESULTS_VERSION: u32 = 1;

#[derive(serde::Serialize)]
struct Results<'a> {
    version: u32,
    passed: bool,
    #[serde(flatten)]
    report: &'a Report,
}

/// `results.json`: `{version, passed, gold, scenes, runs, unavailable, skipped, layouts, bake,
/// anisotropic}` (`anisotropic`: see [`crate::anisotropic::AnisotropicRecord`]), one
/// record per run in `runs` (see [`crate::RunRecord`]; GPU hardware-path sample runs also
/// carry `model`, `model_max_abs_error`, `model_pixels_over`, `model_pixels_differing` and
/// `model_tolerance`, the diff against the CPU texture-unit model, `null` elsewhere;
/// `nothing_compared` is the reason a run could not have failed, `null` for a real
/// comparison), one per
/// hardware layout in `layouts`
/// (see [`crate::cpu_texture_unit::LayoutRecord`]), and the bake report in `bake`
/// (`{records, skipped}`, see [`crate::bake_report::BakeRecord`]; empty when it did not run).
pub fn to_json(report: &Report) -> String {
    serde_json::to_string_pretty(&Results {
        version: RESULTS_VERSION,
        passed: report.passed(),
        report,
    })
    .expect("the report holds only serialisable data")
}

fn sci(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else {
        format!("{x:.2e}")
    }
}

/// The table printed at the end of a run: one line per run (columns as wide as their widest
/// entry), then the runs that compared nothing (with the reason), unavailable backends and
/// skipped pairs, then a summary line.
pub fn table(report: &Report) -> String {
    let header = [
        "scene",
        "backend",
        "kind",
        "path",
        "filter",
        "format",
        "max err",
        "rms",
        "over/allowed",
        "vs model (max, over/allowed)",
        "silhouette",
        "samples/s",
        "result",
        "detail",
    ];
    let rows: Vec<[String; 14]> = report
        .runs
        .iter()
        .map(|r| {
            let sil = match (r.silhouette_pixels, r.silhouette_over) {
                (Some(p), Some(o)) => format!("{o}/{p}"),
                _ => "-".into(),
            };
            [
                r.scene.clone(),
                r.backend.clone(),
                match r.kind {
                    RunKind::Sample => "sample".into(),
                    RunKind::Render => "render".into(),
                },
                r.path.clone(),
                r.filter.clone(),
                r.format.clone(),
                sci(r.max_abs_error),
                sci(r.rms_error),
                format!(
                    "{}/{}",
                    r.pixels_over,
                    r.tolerance.tolerance.allowed(r.pixels_compared)
                ),
                model_cell(r),
                sil,
                format!("{:.3e}", r.samples_per_second),
                if r.expected_failure.is_some() {
                    "xfail"
                } else if r.passed {
                    "ok"
                } else if r.nothing_compared.is_some() {
                    "FAIL (nothing compared)"
                } else {
                    "FAIL"
                }
                .into(),
                r.detail.clone(),
            ]
        })
        .collect();
    let mut width = header.map(str::len);
    for row in &rows {
        for (w, c) in width.iter_mut().zip(row) {
            *w = (*w).max(c.len());
        }
    }
    // Numbers right-aligned, text left-aligned; the last column is not padded.
    let numeric = |c: usize| (6..=11).contains(&c);
    let mut s = String::new();
    let mut line = |cells: &[&str]| {
        let mut l = String::new();
        for (c, cell) in cells.iter().enumerate() {
            if c + 1 == cells.len() {
                l.push_str(cell);
            } else if numeric(c) {
                let _ = write!(l, "{cell:>w$}  ", w = width[c]);
            } else {
                let _ = write!(l, "{cell:<w$}  ", w = width[c]);
            }
        }
        s.push_str(l.trim_end());
        s.push('\n');
    };
    line(&header);
    for row in &rows {
        let cells: Vec<&str> = row.iter().map(String::as_str).collect();
        line(&cells);
    }
    for r in &report.runs {
        if let Some(why) = &r.nothing_compared {
            let _ = writeln!(
                s,
                "nothing compared: {} {} {} {} {} {}: {why}",
                r.scene,
                r.backend,
                match r.kind {
                    RunKind::Sample => "sample",
                    RunKind::Render => "render",
                },
                r.path,
                r.format,
                r.filter
            );
        }
    }
    for u in &report.unavailable {
        let _ = writeln!(s, "unavailable: {}: {}", u.backend, u.reason);
    }
    for k in &report.skipped {
        let _ = writeln!(
            s,
            "skipped: {} on {} ({}): {}",
            k.scene, k.backend, k.config, k.reason
        );
    }
    s.push_str(&crate::anisotropic::table(&report.anisotropic));
    s.push_str(&crate::bake_report::table(&report.bake));
    let failed = report.failures().count();
    let _ = writeln!(
        s,
        "{} runs, {} passed, {} failed",
        report.runs.len(),
        report.runs.len() - failed,
        failed
    );
    s
}

/// The model-diff cell of a run: `max over/allowed`, `-` without a model diff, `error` when
/// the model gave no result.
fn model_cell(r: &crate::RunRecord) -> String {
    match (
        &r.model,
        r.model_max_abs_error,
        r.model_pixels_over,
        &r.model_tolerance,
    ) {
        (None, ..) => "-".into(),
        (Some(_), Some(m), Some(o), Some(t)) => {
            format!("{} {o}/{}", sci(m), t.tolerance.allowed(r.pixels_compared))
        }
        (Some(_), ..) => "error".into(),
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn model_html(r: &crate::RunRecord) -> String {
    match &r.model_tolerance {
        Some(t) if r.model_max_abs_error.is_some() => {
            format!("{} ({:e})", model_cell(r), t.tolerance.max_diff)
        }
        _ => model_cell(r),
    }
}

fn model_title(r: &crate::RunRecord) -> String {
    match (&r.model, &r.model_tolerance) {
        (Some(m), Some(t)) => format!(
            "{m}: {}; {} pixels with different bits",
            t.name,
            r.model_pixels_differing
                .map_or_else(|| "-".to_string(), |d| d.to_string())
        ),
        _ => String::new(),
    }
}

/// `index.html`: the table, then every run's expected, actual and mask images side by side.
pub fn to_html(report: &Report) -> String {
    let mut h = String::new();
    h.push_str(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>meshcolors conformance</title>\
         <style>body{font-family:sans-serif;margin:1em}table{border-collapse:collapse}\
         td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}td.n{text-align:right}\
         tr.fail{background:#fdd}tr.ok{background:#efe}\
         figure{display:inline-block;margin:4px}figcaption{font-size:12px}\
         img{image-rendering:pixelated;background:repeating-conic-gradient(#999 0 25%,#bbb 0 50%) 0 0/16px 16px}\
         .run{margin:8px 0;border-top:1px solid #ddd}</style></head><body>",
    );
    let _ = write!(
        h,
        "<h1>meshcolors conformance: {}</h1><p>Gold reference: {}. {} runs, {} failed.</p>",
        if report.passed() { "passed" } else { "FAILED" },
        esc(&report.gold),
        report.runs.len(),
        report.failures().count()
    );
    h.push_str("<h2>Scenes</h2><table><tr><th>scene</th><th>description</th><th>faces</th><th>max R</th><th>filters</th><th>mips</th><th>hdr</th><th>pixels</th><th>lod range</th></tr>");
    for sc in &report.scenes {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=n>{}</td><td class=n>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=n>{}</td><td>{:.2} .. {:.2}</td></tr>",
            esc(&sc.name),
            esc(&sc.description),
            sc.faces,
            sc.max_resolution,
            sc.filters.join(", "),
            sc.mips,
            sc.hdr,
            sc.covered_pixels,
            sc.lod_range[0],
            sc.lod_range[1]
        );
    }
    h.push_str("</table><h2>Runs</h2><table><tr><th>scene</th><th>backend</th><th>kind</th><th>path</th><th>filter</th><th>format</th><th>max abs error</th><th>rms error</th><th>pixels over / allowed</th><th>max diff</th><th>vs CPU texture-unit model: max, over / allowed (max diff)</th><th>silhouette over / pixels</th><th>samples/s</th><th>tolerance</th><th>result</th><th>detail</th></tr>");
    for (n, r) in report.runs.iter().enumerate() {
        let sil = match (r.silhouette_pixels, r.silhouette_over) {
            (Some(p), Some(o)) => format!("{o} / {p}"),
            _ => "-".into(),
        };
        let mut tol = esc(&r.tolerance.name);
        for reason in &r.tolerance.reasons {
            let _ = write!(tol, "; + {}", esc(reason));
        }
        let _ = write!(
            h,
            "<tr class={}><td><a href=\"#run{n}\">{}</a></td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td class=n>{}</td><td class=n>{}</td><td class=n>{} / {}</td><td class=n>{:e}</td><td class=n title=\"{}\">{}</td><td class=n>{}</td><td class=n>{:.3e}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            if r.passed { "ok" } else { "fail" },
            esc(&r.scene),
            esc(&r.backend),
            r.kind,
            esc(&r.path),
            esc(&r.filter),
            esc(&r.format),
            sci(r.max_abs_error),
            sci(r.rms_error),
            r.pixels_over,
            r.tolerance.tolerance.allowed(r.pixels_compared),
            r.tolerance.tolerance.max_diff,
            esc(&model_title(r)),
            esc(&model_html(r)),
            sil,
            r.samples_per_second,
            tol,
            match (&r.nothing_compared, r.passed) {
                _ if r.expected_failure.is_some() => format!(
                    "expected failure, until {}",
                    esc(r.expected_failure.as_deref().unwrap_or_default())
                ),
                (_, true) => "ok".to_string(),
                (Some(why), false) => format!("FAIL: nothing compared: {}", esc(why)),
                (None, false) => "FAIL".to_string(),
            },
            esc(&r.detail)
        );
    }
    h.push_str("</table>");
    if !report.unavailable.is_empty() {
        h.push_str("<h2>Unavailable backends</h2><ul>");
        for u in &report.unavailable {
            let _ = write!(h, "<li>{}: {}</li>", esc(&u.backend), esc(&u.reason));
        }
        h.push_str("</ul>");
    }
    if !report.skipped.is_empty() {
        h.push_str("<h2>Skipped</h2><ul>");
        for k in &report.skipped {
            let _ = write!(
                h,
                "<li>{} on {} ({}): {}</li>",
                esc(&k.scene),
                esc(&k.backend),
                esc(&k.config),
                esc(&k.reason)
            );
        }
        h.push_str("</ul>");
    }
    h.push_str(&crate::anisotropic::html(&report.anisotropic));
    h.push_str(&crate::plot::html(report));
    h.push_str(&crate::cpu_texture_unit::html(&report.layouts));
    h.push_str(&crate::bake_report::html(&report.bake));
    h.push_str("<h2>Images</h2><p>Mask: black background, gray ramp = error up to the tolerance, red = over; blue = silhouette allowance (light blue: differs).</p>");
    for (n, r) in report.runs.iter().enumerate() {
        let _ = write!(
            h,
            "<div class=run id=run{n}><p><b>{} / {} {:?} {} {} {}</b> ({}): {}</p>",
            esc(&r.scene),
            esc(&r.backend),
            r.kind,
            esc(&r.path),
            esc(&r.format),
            esc(&r.filter),
            esc(&r.detail),
            esc(&r.message)
        );
        for (cap, img) in [
            ("expected", &r.images.expected),
            ("actual", &r.images.actual),
            ("mask", &r.images.mask),
        ] {
            if let Some(f) = img {
                let _ = write!(
                    h,
                    "<figure><img src=\"{0}\" width=256><figcaption>{cap}</figcaption></figure>",
                    esc(f)
                );
            }
        }
        h.push_str("</div>");
    }
    h.push_str("</body></html>\n");
    h
}

/// Writes `results.json` and `index.html` into `dir`.
pub fn write(report: &Report, dir: &Path) -> Result<(), HarnessError> {
    std::fs::create_dir_all(dir).map_err(|e| HarnessError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    for (name, text) in [
        ("results.json", to_json(report)),
        ("index.html", to_html(report)),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| HarnessError::Io { path: p, source: e })?;
    }
    Ok(())
}
