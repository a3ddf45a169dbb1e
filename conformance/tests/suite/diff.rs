use glam::{DVec4, Vec4};
use meshcolors::{Error, Filter, Path, SamplerInfo};
use meshcolors_conformance::diff::diff;
use meshcolors_conformance::{AppliedTolerance, NamedTolerance, Tolerance, ToleranceOverride};

fn known() -> (Vec<DVec4>, Vec<Vec4>) {
    let expected = vec![DVec4::splat(0.5); 4];
    let mut actual = vec![Vec4::splat(0.5); 4];
    actual[1].x += 0.125; // R off by 1/8
    actual[2].w -= 0.25; // A off by 1/4
    actual[3] = Vec4::new(0.5, 0.5625, 0.5, 0.5); // G off by 1/16
    (expected, actual)
}

#[test]
fn known_images_give_known_statistics() {
    let (e, a) = known();
    let s = diff(&e, &a, 0.1, None).unwrap();
    assert_eq!(s.max_abs_error, 0.25);
    assert_eq!(s.max_abs_error_channel, [0.125, 0.0625, 0.0, 0.25]);
    let rms = ((0.125f64.powi(2) + 0.25f64.powi(2) + 0.0625f64.powi(2)) / 16.0).sqrt();
    assert!((s.rms_error - rms).abs() < 1e-15);
    assert_eq!(s.pixels_compared, 4);
    assert_eq!(s.pixels_over, 2);
    assert_eq!(s.over, vec![false, true, true, false]);
    assert!(s.passes(&Tolerance::new(0.1, 2)));
    assert!(!s.passes(&Tolerance::new(0.1, 1)));
    // At the exact threshold a pixel is not over.
    assert_eq!(diff(&e, &a, 0.125, None).unwrap().pixels_over, 1);
    assert_eq!(diff(&e, &a, 0.25, None).unwrap().pixels_over, 0);
    assert_eq!(diff(&e, &a, 0.0, None).unwrap().pixels_over, 3);
}

#[test]
fn excluded_pixels_are_counted_separately() {
    let (e, a) = known();
    let ex = [false, false, true, true];
    let s = diff(&e, &a, 0.1, Some(&ex)).unwrap();
    assert_eq!(s.pixels_compared, 2);
    assert_eq!(s.pixels_over, 1);
    assert_eq!(s.pixels_excluded, 2);
    assert_eq!(s.excluded_over, 1);
    assert_eq!(s.max_abs_error, 0.125);
    assert!((s.rms_error - (0.125f64.powi(2) / 8.0).sqrt()).abs() < 1e-15);
}

#[test]
fn non_finite_output_is_over_any_tolerance() {
    let e = vec![DVec4::ZERO; 2];
    let a = vec![Vec4::ZERO, Vec4::new(0.0, f32::NAN, 0.0, 0.0)];
    let s = diff(&e, &a, 1e9, None).unwrap();
    assert_eq!(s.pixels_over, 1);
    assert!(s.max_abs_error.is_infinite());
}

#[test]
fn mismatched_lengths_are_typed_errors() {
    let e = vec![DVec4::ZERO; 2];
    assert!(matches!(
        diff(&e, &[Vec4::ZERO], 0.0, None),
        Err(Error::LengthMismatch {
            expected: 2,
            actual: 1,
            ..
        })
    ));
    assert!(matches!(
        diff(&e, &[Vec4::ZERO; 2], 0.0, Some(&[true])),
        Err(Error::LengthMismatch {
            expected: 2,
            actual: 1,
            ..
        })
    ));
}

#[test]
fn overrides_add_to_the_default_where_they_match() {
    let info = SamplerInfo {
        backend: "wgpu".into(),
        path: Path::Hardware,
        format: Some(meshcolors::TexelFormat::Rgba8Unorm),
        detail: String::new(),
    };
    let default = NamedTolerance {
        name: "8-bit weights",
        tolerance: Tolerance::new(0.01, 3),
    };
    let ov = |backend, filter, reason: &str| ToleranceOverride {
        backend,
        path: None,
        format: None,
        filter,
        add: Tolerance::new(0.5, 10),
        reason: reason.into(),
    };
    let overrides = [
        ov(Some("wgpu"), Some(Filter::Nearest), "nearest ties"),
        ov(Some("vulkan"), None, "other backend"),
        ov(None, None, "everyone"),
    ];
    let t = AppliedTolerance::resolve(&default, &overrides, &info, Filter::Nearest);
    assert_eq!(t.tolerance, Tolerance::new(1.01, 23));
    assert_eq!(t.reasons, vec!["nearest ties", "everyone"]);
    let t = AppliedTolerance::resolve(&default, &overrides, &info, Filter::Linear);
    assert_eq!(t.tolerance, Tolerance::new(0.51, 13));
    assert_eq!(t.name, "8-bit weights");
    let exact_only = ToleranceOverride {
        format: Some(None),
        ..ov(None, None, "exact")
    };
    assert!(!exact_only.matches(&info, Filter::Linear));
}
