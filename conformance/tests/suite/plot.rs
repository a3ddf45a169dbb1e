//! The error-versus-cost SVG of `index.html`.

use meshcolors_conformance::backends::{CpuExact, CpuRaster, Entry};
use meshcolors_conformance::plot::{self, LogScale};
use meshcolors_conformance::{Report, RunKind, RunOptions, cpu_texture_unit, report, run, scene};

/// A real report: the CPU sampler, the CPU renderer and every texture-unit model on two small
/// scenes.
fn cpu_report() -> Report {
    let scenes = vec![
        scene::canonical("triangle-r1").unwrap(),
        scene::canonical("triangle-r8-checker").unwrap(),
    ];
    let mut reg = vec![
        Entry::Sampler(Box::new(CpuExact)),
        Entry::Render(Box::new(CpuRaster)),
    ];
    reg.extend(
        cpu_texture_unit::backends()
            .into_iter()
            .map(|b| Entry::Sampler(Box::new(b))),
    );
    let opts = RunOptions {
        backend: None,
        out_dir: None,
        progress: false,
        ..RunOptions::default()
    };
    run(&scenes, &mut reg, &opts).unwrap()
}

/// Checks that `s` is well-formed XML as far as the SVG writer can go wrong: one root element,
/// balanced and properly nested tags, quoted attributes, no stray `<`, `>` or `&` in text or
/// attribute values. Returns the number of elements.
fn check_xml(s: &str) -> usize {
    let b = s.as_bytes();
    let mut stack: Vec<&str> = Vec::new();
    let mut elements = 0;
    let mut roots = 0;
    let mut i = 0;
    let check_text = |t: &str| {
        assert!(!t.contains('>'), "raw '>' in text {t:?}");
        let mut rest = t;
        while let Some(p) = rest.find('&') {
            let end = rest[p..].find(';').expect("unterminated entity");
            let ent = &rest[p + 1..p + end];
            assert!(
                ["amp", "lt", "gt", "quot", "apos"].contains(&ent),
                "unknown entity &{ent};"
            );
            rest = &rest[p + end + 1..];
        }
    };
    while i < b.len() {
        if b[i] != b'<' {
            let next = s[i..].find('<').map_or(s.len(), |p| i + p);
            let text = &s[i..next];
            if stack.is_empty() {
                assert!(text.trim().is_empty(), "text outside the root: {text:?}");
            }
            check_text(text);
            i = next;
            continue;
        }
        let end = i + s[i..].find('>').expect("unterminated tag");
        let tag = &s[i + 1..end];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop(), Some(name.trim()), "closing tag </{name}>");
        } else {
            let self_closing = tag.ends_with('/');
            let tag = tag.trim_end_matches('/');
            let name_end = tag.find(char::is_whitespace).unwrap_or(tag.len());
            let name = &tag[..name_end];
            assert!(
                !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-'),
                "bad element name {name:?}"
            );
            // Attributes: name="value" pairs separated by whitespace.
            let mut attrs = tag[name_end..].trim();
            while !attrs.is_empty() {
                let eq = attrs.find('=').expect("attribute without value");
                let an = &attrs[..eq];
                assert!(
                    an.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == ':'),
                    "bad attribute name {an:?} in <{name}>"
                );
                let rest = &attrs[eq + 1..];
                assert!(rest.starts_with('"'), "unquoted attribute {an} in <{name}>");
                let close = rest[1..].find('"').expect("unterminated attribute") + 1;
                let value = &rest[1..close];
                assert!(!value.contains('<'), "'<' in attribute {an}");
                check_text(value);
                attrs = rest[close + 1..].trim_start();
            }
            if stack.is_empty() {
                roots += 1;
            }
            elements += 1;
            if !self_closing {
                stack.push(name);
            }
        }
        i = end + 1;
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
    assert_eq!(roots, 1, "one root element");
    elements
}

/// `(x, y)` of every `<g class="{class}" transform="translate(x,y)">`, in document order.
fn markers(svg: &str, class: &str) -> Vec<(f64, f64)> {
    let pat = format!("<g class=\"{class}\" transform=\"translate(");
    svg.match_indices(&pat)
        .map(|(p, _)| {
            let rest = &svg[p + pat.len()..];
            let close = rest.find(')').unwrap();
            let (x, y) = rest[..close].split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

#[test]
fn one_well_formed_svg_per_scene_with_one_marker_per_sample_run_and_layout() {
    let rep = cpu_report();
    let html = report::to_html(&rep);
    assert!(html.contains("<h2>Error versus cost</h2>"));
    for sc in &rep.scenes {
        let svg = plot::scene_svg(&rep, &sc.name).expect("the cpu baseline ran");
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(html.contains(&svg), "{} in index.html", sc.name);
        assert!(check_xml(&svg) > 50);
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
        // Every sample run of the scene is eligible here (all measured); render runs are not.
        let samples = rep
            .runs
            .iter()
            .filter(|r| r.scene == sc.name && r.kind == RunKind::Sample)
            .count();
        let renders = rep
            .runs
            .iter()
            .filter(|r| r.scene == sc.name && r.kind == RunKind::Render)
            .count();
        assert!(samples > 10 && renders > 0);
        assert_eq!(plot::cost_points(&rep, &sc.name).len(), samples);
        assert_eq!(markers(&svg, "pt").len(), samples, "{}", sc.name);
        let layouts = rep.layouts.iter().filter(|l| l.scene == sc.name).count();
        assert!(layouts > 0);
        assert_eq!(markers(&svg, "lt").len(), layouts, "{}", sc.name);
        // The zero floor is labelled.
        assert!(svg.contains(">0</text>"));
    }
    // The baseline is the parallel exact f32 run with the linear filter, of cost 1.
    let base = plot::baseline(&rep, "triangle-r8-checker").unwrap();
    assert_eq!(
        (
            base.backend.as_str(),
            base.detail.as_str(),
            base.filter.as_str()
        ),
        ("cpu", "exact-f32, parallel", "linear")
    );
    let pts = plot::cost_points(&rep, "triangle-r8-checker");
    assert!(
        pts.iter()
            .any(|p| std::ptr::eq(&rep.runs[p.run], base) && p.cost == 1.0)
    );
    // Rendering it to a file lets a person look at it (`rsvg-convert plot.svg`).
    let dir = crate::tmp_dir("plot");
    std::fs::write(
        dir.join("plot.svg"),
        plot::scene_svg(&rep, "triangle-r8-checker").unwrap(),
    )
    .unwrap();
}

#[test]
fn marker_positions_are_monotone_on_both_log_axes_and_zeros_lie_on_the_floor() {
    let mut rep = cpu_report();
    let scene = "triangle-r1".to_string();
    let base_sps = plot::baseline(&rep, &scene).unwrap().samples_per_second;
    // Synthetic runs over many decades of cost and error, including zero errors, cloned from a
    // real record so that every other field is valid.
    let template = rep
        .runs
        .iter()
        .find(|r| r.scene == scene && r.backend == "cpu-texunit")
        .unwrap()
        .clone();
    for (i, (cost, rms)) in [
        (0.05, 3e-7),
        (0.3, 0.0),
        (0.7, 2e-2),
        (4.0, 5e-5),
        (40.0, 0.0),
        (900.0, 0.4),
        (2.5, 1e-9),
    ]
    .into_iter()
    .enumerate()
    {
        let mut r = template.clone();
        r.backend = format!("synthetic-{i}");
        r.samples_per_second = base_sps / cost;
        r.rms_error = rms;
        rep.runs.push(r);
    }
    // Runs that cannot be placed are left out: no throughput, no error measured.
    let mut broken = template.clone();
    broken.samples_per_second = 0.0;
    rep.runs.push(broken);
    let mut failed = template;
    failed.rms_error = f64::NAN;
    failed.error = Some("device lost".into());
    rep.runs.push(failed);

    let pts = plot::cost_points(&rep, &scene);
    let svg = plot::scene_svg(&rep, &scene).unwrap();
    check_xml(&svg);
    let pos = markers(&svg, "pt");
    assert_eq!(pos.len(), pts.len());
    let samples = rep
        .runs
        .iter()
        .filter(|r| r.scene == scene && r.kind == RunKind::Sample)
        .count();
    assert_eq!(pts.len(), samples - 2);
    for (p, (x, y)) in pts.iter().zip(&pos) {
        assert!(x.is_finite() && y.is_finite());
        let c = base_sps / rep.runs[p.run].samples_per_second;
        assert!((p.cost - c).abs() <= 1e-12 * c);
        assert_eq!(p.rms, rep.runs[p.run].rms_error);
    }
    let pairs: Vec<_> = pts.iter().zip(&pos).collect();
    let floor = pairs
        .iter()
        .filter(|(p, _)| p.rms == 0.0)
        .map(|(_, (_, y))| *y)
        .collect::<Vec<_>>();
    assert!(floor.len() >= 2);
    assert!(floor.iter().all(|y| *y == floor[0]), "one floor line");
    for (a, (ax, ay)) in &pairs {
        for (b, (bx, by)) in &pairs {
            // x grows with cost; strictly where the costs differ by more than the 0.01 px
            // the SVG is written with (real timings can be that close).
            if a.cost < b.cost {
                assert!(ax <= bx, "cost {} at {ax}, {} at {bx}", a.cost, b.cost);
            }
            if a.cost * 1.01 < b.cost {
                assert!(ax < bx, "cost {} at {ax}, {} at {bx}", a.cost, b.cost);
            }
            // y (downwards on screen) falls as the error grows; zero is below everything.
            if a.rms < b.rms {
                assert!(ay >= by, "rms {} at {ay}, {} at {by}", a.rms, b.rms);
            }
            if a.rms * 1.01 < b.rms {
                assert!(ay > by, "rms {} at {ay}, {} at {by}", a.rms, b.rms);
            }
        }
    }
    assert!(
        svg.contains("synthetic-5"),
        "legend names the synthetic backends"
    );
}

#[test]
fn log_scale_maps_decades_evenly_and_rejects_bad_ranges() {
    let s = LogScale::new(1e-3, 10.0, 100.0, 500.0).unwrap();
    assert!((s.position(1e-3) - 100.0).abs() < 1e-9);
    assert!((s.position(10.0) - 500.0).abs() < 1e-9);
    // Four decades over 400 px: 100 px each.
    assert!((s.position(1e-2) - 200.0).abs() < 1e-9);
    assert!((s.position(1.0) - 400.0).abs() < 1e-9);
    let mut last = f64::NEG_INFINITY;
    for k in 0..=40 {
        let v = 1e-3 * 10f64.powf(f64::from(k) / 10.0);
        let p = s.position(v);
        assert!(p > last);
        last = p;
    }
    // A downward axis (y): larger values higher up.
    let y = LogScale::new(1e-8, 1.0, 300.0, 20.0).unwrap();
    assert!(y.position(1e-4) < y.position(1e-6));
    assert!((y.position(1e-4) - 160.0).abs() < 1e-9);
    assert_eq!(LogScale::new(0.0, 1.0, 0.0, 1.0), None);
    assert_eq!(LogScale::new(1.0, 1.0, 0.0, 1.0), None);
    assert_eq!(LogScale::new(2.0, 1.0, 0.0, 1.0), None);
    assert_eq!(LogScale::new(1.0, f64::INFINITY, 0.0, 1.0), None);
    assert_eq!(LogScale::new(1.0, 10.0, 5.0, 5.0), None);
}

#[test]
fn no_picture_without_the_cpu_baseline() {
    let mut rep = cpu_report();
    rep.runs.retain(|r| r.backend != "cpu");
    for sc in &rep.scenes {
        assert!(plot::baseline(&rep, &sc.name).is_none());
        assert!(plot::cost_points(&rep, &sc.name).is_empty());
        assert!(plot::scene_svg(&rep, &sc.name).is_none());
    }
    assert_eq!(plot::html(&rep), "");
    assert!(!report::to_html(&rep).contains("Error versus cost"));
}
