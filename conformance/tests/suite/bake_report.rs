//! The bake report: its two renders agree where the bake is exact, disagree by the amount a
//! wrong bake is off, improve with the resolution, and write their records and images.

use glam::{Vec3, Vec4};
use meshcolors_asset::Asset;
use meshcolors_asset::bake::{BakeOptions, ResolutionChoice};
use meshcolors_conformance::bake_report::{
    self, BakeCase, BakeReportOptions, IMAGE_SIZE, default_cases, difference, globe,
};
use meshcolors_conformance::report;

/// A small globe (120 faces: 12 caps and 48 quads) for debug-build tests.
fn small_globe() -> Asset {
    globe(12, 6, 64, 64)
}

/// The globe with every texel the same sRGB code.
fn constant(code: [u8; 4]) -> Asset {
    let mut a = small_globe();
    for t in &mut a.images[0].texels {
        *t = code;
    }
    a
}

const FROM: Vec3 = Vec3::new(1.0, 0.45, 0.55);
const ZOOM: f32 = 0.577_350_26;

fn fixed(r: u32) -> BakeOptions {
    BakeOptions {
        resolution: ResolutionChoice::Fixed(r),
        ..BakeOptions::default()
    }
}

/// A constant texture bakes to exactly its value, and the textured render reads exactly that
/// value through every mip level (box means of equal texels): both renders agree to the bit,
/// at every pixel, for every resolution. So the comparison itself adds no error.
#[test]
fn a_constant_texture_renders_identically_baked_and_textured() {
    let a = constant([180, 90, 30, 255]);
    for o in [
        fixed(1),
        fixed(8),
        BakeOptions {
            resolution: ResolutionChoice::Auto {
                max: 64,
                budget_bytes: None,
            },
            ..BakeOptions::default()
        },
    ] {
        let d = difference(&a, &a, FROM, ZOOM, &o).unwrap();
        assert!(d.pixels > (IMAGE_SIZE * IMAGE_SIZE / 2) as usize, "{d:?}");
        assert_eq!((d.max, d.max_finest), (0.0, 0.0), "{o:?}");
        assert_eq!(d.psnr_db, f64::INFINITY);
    }
}

/// A control that must fail: baked from one constant, compared with another. The difference
/// is the two decoded values' difference exactly (both are exact in each render), on every
/// pixel.
#[test]
fn a_wrong_bake_is_off_by_exactly_its_error() {
    let baked = constant([180, 90, 30, 255]);
    let shown = constant([180, 100, 30, 255]);
    let d = difference(&baked, &shown, FROM, ZOOM, &fixed(4)).unwrap();
    let lin = meshcolors_asset::bake::texture::srgb8_to_linear;
    let want = f64::from(lin(100)) - f64::from(lin(90));
    assert_eq!(d.max, want);
    assert!((d.rms - want / 3f64.sqrt()).abs() < 1e-12, "{d:?}");
    // Different geometry cannot be compared.
    assert!(difference(&small_globe(), &globe(8, 4, 64, 64), FROM, ZOOM, &fixed(4)).is_err());
}

/// The real texture: a finer lattice reproduces it better, in both comparisons; the records
/// carry the bake's numbers, and their images are written.
#[test]
fn the_report_improves_with_resolution_and_writes_records_and_images() {
    let dir = crate::tmp_dir("bake-report");
    let case = BakeCase {
        name: "small globe".into(),
        asset: small_globe(),
        from: FROM,
        zoom: ZOOM,
        choices: vec![
            ResolutionChoice::Fixed(2),
            ResolutionChoice::Fixed(8),
            ResolutionChoice::Auto {
                max: 64,
                budget_bytes: None,
            },
        ],
    };
    let opts = BakeReportOptions {
        out_dir: Some(dir.clone()),
        progress: false,
    };
    let rep = bake_report::measure(&[case], &opts).unwrap();
    assert_eq!(rep.records.len(), 3);
    let (r2, r8, auto) = (&rep.records[0], &rep.records[1], &rep.records[2]);
    assert!(r8.psnr_db > r2.psnr_db, "{} vs {}", r8.psnr_db, r2.psnr_db);
    assert!(r8.psnr_finest_db > r2.psnr_finest_db);
    assert_eq!(
        (r2.resolution.as_str(), auto.resolution.as_str()),
        ("R=2", "auto<=64")
    );
    // 64 x 64 texels over 12 x 6 cells: legs of 5.3 and 10.7 texels, sqrt(2 A) = 7.5, R = 8
    // everywhere (the caps' triangles have the same base and height).
    assert_eq!(auto.faces_by_resolution, vec![(8, 120)]);
    // The round trip (one square texture): better at R = 8 than at R = 2.
    let (t2, t8) = (
        r2.round_trip.as_ref().unwrap(),
        r8.round_trip.as_ref().unwrap(),
    );
    assert!(t8.psnr_db > t2.psnr_db, "{} vs {}", t8.psnr_db, t2.psnr_db);
    assert_eq!((t2.size, t2.texels), (64, t8.texels));
    assert!(
        t2.texels > 64 * 64 / 2 && t2.texels <= 64 * 64,
        "{}",
        t2.texels
    );
    let f = t8.image.as_ref().unwrap();
    assert_eq!(image::image_dimensions(dir.join(f)).unwrap(), (64, 64));
    for r in &rep.records {
        assert_eq!(r.faces, 120);
        assert_eq!(r.texture_bytes, 64 * 64 * 4);
        assert_eq!(r.mesh_color_bytes_rgba8, 4 * r.samples);
        assert_eq!(
            r.memory_ratio,
            (4 * r.samples) as f64 / (64 * 64 * 4) as f64
        );
        // The seam meridian (6 edges, 5 inner vertices) and the two poles.
        assert!(r.seam_samples >= 7, "{}", r.seam_samples);
        assert!(r.pixels > 0 && r.psnr_db.is_finite() && r.max > 0.0);
        assert!(r.rms <= r.max && r.rms_finest <= r.max_finest);
        assert!(r.bake_seconds >= 0.0 && r.lookups > 0);
        for img in [&r.images.baked, &r.images.textured, &r.images.diff] {
            let f = img.as_ref().expect("an image");
            let size = image::image_dimensions(dir.join(f)).unwrap();
            assert_eq!(size, (IMAGE_SIZE, IMAGE_SIZE), "{f}");
        }
    }
    let table = bake_report::table(&rep);
    assert!(
        table.contains("small globe") && table.contains("auto<=64"),
        "{table}"
    );
    assert!(
        !table.contains(" runs, "),
        "the suite's summary line stays last: {table}"
    );
    let html = bake_report::html(&rep);
    assert!(html.contains(rep.records[0].images.baked.as_deref().unwrap()));
}

/// The records go into `results.json` and `index.html` with the rest of the suite.
#[test]
fn the_bake_report_is_in_results_json_and_the_html() {
    let dir = crate::tmp_dir("bake-results");
    let opts = meshcolors_conformance::RunOptions::default();
    let mut rep = meshcolors_conformance::run(&[], &mut [], &opts).unwrap();
    let case = BakeCase {
        name: "g".into(),
        asset: small_globe(),
        from: FROM,
        zoom: ZOOM,
        choices: vec![ResolutionChoice::Fixed(4)],
    };
    rep.bake = bake_report::measure(&[case], &BakeReportOptions::default()).unwrap();
    report::write(&rep, &dir).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let rec = &v["bake"]["records"][0];
    for key in ["asset", "source", "resolution"] {
        assert!(rec[key].is_string(), "{key} in {rec}");
    }
    for key in [
        "samples",
        "mesh_color_bytes",
        "texture_bytes",
        "memory_ratio",
        "bake_seconds",
        "seconds_per_million_samples",
        "rms",
        "max",
        "psnr_db",
        "psnr_srgb_db",
        "psnr_finest_db",
    ] {
        assert!(rec[key].is_number(), "{key} in {rec}");
    }
    assert_eq!(rec["samples"], rep.bake.records[0].samples);
    assert!(rec["round_trip"]["psnr_db"].is_number(), "{rec}");
    // Without an output folder no image is written.
    assert!(rec["images"]["baked"].is_null());
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("<h2>Bake report</h2>"));
    assert!(report::table(&rep).contains("bake report"));
}

/// The default cases: the globe always; each assimp model either loaded or skipped with the
/// file it looked for.
#[test]
fn the_default_cases_name_what_they_skip() {
    let (cases, skipped) = default_cases();
    assert_eq!(cases[0].name, "globe");
    for name in ["box-textured", "spider"] {
        let loaded = cases.iter().any(|c| c.name == name);
        let skip = skipped.iter().find(|s| s.asset == name);
        assert!(loaded != skip.is_some(), "{name}");
        if let Some(s) = skip {
            assert!(
                s.reason.contains(bake_report::ASSIMP_MODELS),
                "{}",
                s.reason
            );
        }
    }
    // The globe's texture is opaque and its factor white: what the bake reads is the texture.
    let g = &cases[0].asset;
    assert_eq!(g.materials[0].base_color, Vec4::ONE);
    assert!(g.images[0].texels.iter().all(|t| t[3] == 255));
}
