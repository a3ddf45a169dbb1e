use meshcolors::{Error, Limits, Resolution};
use meshcolors_conformance::backends::registry;
use meshcolors_conformance::obj::{
    ObjError, ObjErrorKind, ObjMesh, load_obj, load_obj_with, normalized_positions, obj_scene,
    parse_obj, parse_obj_with, procedural_color,
};
use meshcolors_conformance::{RunOptions, run};

fn parse(s: &str) -> Result<ObjMesh, ObjError> {
    parse_obj("t.obj", s.as_bytes())
}

/// The error of `s`, checked to name the file (and the line, when `line` is given).
fn error(s: &str, line: Option<usize>) -> ObjErrorKind {
    match parse(s) {
        Err(e) => {
            assert_eq!(e.file, "t.obj");
            assert_eq!(e.line, line, "{s:?}: {e}");
            let shown = e.to_string();
            let prefix = match line {
                Some(l) => format!("t.obj:{l}: "),
                None => "t.obj: ".into(),
            };
            assert!(shown.starts_with(&prefix), "{shown}");
            e.kind
        }
        Ok(m) => panic!("{s:?}: expected an error, got {m:?}"),
    }
}

const CUBE: &str = "\
o cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vn 0 0 1
vt 0.5 0.5
f 1//1 4//1 3//1 2//1
f 5/1 6/1 7/1 8/1
f 1/1/1 2/1/1 6/1/1 5/1/1
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
s off
usemtl whatever
o tri
v 3 0 0 1
v 4 0 0
v 3 1 0 0.5 0.5 0.5
f -3 -2 -1 # a comment
";

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn quads_are_triangulated_and_models_merged() {
    let m = parse(CUBE).unwrap();
    assert_eq!(m.file, "t.obj");
    assert_eq!(m.models, 2);
    assert_eq!(m.mesh.faces.len(), 13);
    assert_eq!(m.mesh.positions.len(), 11);
    // A quad is a fan from its first vertex.
    assert_eq!(&m.mesh.faces[..2], &[[0, 3, 2], [0, 2, 1]]);
    // Negative indices count back from the last vertex defined.
    assert_eq!(m.mesh.faces[12], [8, 9, 10]);
    assert_eq!(m.mesh.positions[10], glam::Vec3::new(3.0, 1.0, 0.0));
    assert_eq!((m.dropped_degenerate, m.unused_vertices), (0, 0));
}

#[test]
fn malformed_files_are_typed_errors_naming_line_and_element() {
    assert_eq!(error("", None), ObjErrorKind::NoFaces);
    assert_eq!(error(TRI, None), ObjErrorKind::NoFaces);
    assert_eq!(
        error(&format!("{TRI}f 1 2 9\n"), Some(4)),
        ObjErrorKind::IndexOutOfRange {
            face: 1,
            index: 9,
            vertices: 3
        }
    );
    assert_eq!(
        error(&format!("{TRI}f 1 2 3\nf -4 1 2\n"), Some(5)),
        ObjErrorKind::IndexOutOfRange {
            face: 2,
            index: -4,
            vertices: 3
        }
    );
    // A face may only refer to vertices defined before it.
    assert_eq!(
        error("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", Some(1)),
        ObjErrorKind::IndexOutOfRange {
            face: 1,
            index: 1,
            vertices: 0
        }
    );
    let ObjErrorKind::BadVertex { vertex: 2, reason } =
        error("v 0 0 0\nv 0 zero 0\nv 0 1 0\nf 1 2 3\n", Some(2))
    else {
        panic!()
    };
    assert!(reason.contains("\"zero\""), "{reason}");
    let ObjErrorKind::BadVertex { vertex: 1, reason } = error("v 1 2\n", Some(1)) else {
        panic!()
    };
    assert!(reason.contains("2 coordinates"), "{reason}");
    let ObjErrorKind::BadFace { face: 1, reason } = error(&format!("{TRI}f 1 2 x\n"), Some(4))
    else {
        panic!()
    };
    assert!(reason.contains("\"x\""), "{reason}");
    let ObjErrorKind::BadFace { face: 1, reason } = error(&format!("{TRI}f 1 2\n"), Some(4)) else {
        panic!()
    };
    assert!(reason.contains("2 vertices"), "{reason}");
    let ObjErrorKind::BadFace { face: 1, reason } = error(&format!("{TRI}f 0 1 2\n"), Some(4))
    else {
        panic!()
    };
    assert!(reason.contains("index 0"), "{reason}");
    // Past i64: not an integer, no overflow.
    assert!(matches!(
        error(&format!("{TRI}f 99999999999999999999 1 2\n"), Some(4)),
        ObjErrorKind::BadFace { face: 1, .. }
    ));
    assert!(matches!(
        error(&format!("{TRI}f -9223372036854775808 1 2\n"), Some(4)),
        ObjErrorKind::IndexOutOfRange { face: 1, .. }
    ));
    assert!(matches!(
        error("v 0 0 0\nv 1 \u{ff}\u{fe} 0\n", Some(2)),
        ObjErrorKind::BadVertex { vertex: 2, .. }
    ));
    assert_eq!(
        error("v 0 0 0\nv 1 0 0\nf 1 1 2\n", None),
        ObjErrorKind::AllDegenerate { faces: 1 }
    );
    assert!(matches!(
        error("\u{0}\u{1}\u{2}garbage\nf 1 2 3\n", Some(2)),
        ObjErrorKind::IndexOutOfRange { vertices: 0, .. }
    ));
    // Not valid UTF-8 at all, in a statement that is skipped, then in a face.
    let bytes = b"\xff\xfe v\n v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \xc3\n";
    let e = parse_obj("t.obj", bytes).unwrap_err();
    assert_eq!(e.line, Some(5));
    assert!(
        matches!(e.kind, ObjErrorKind::BadFace { face: 1, .. }),
        "{e}"
    );
}

#[test]
fn non_finite_and_out_of_range_coordinates_are_refused() {
    for (text, axis, value) in [
        ("v nan 0 0", 'x', "nan"),
        ("v 0 inf 0", 'y', "inf"),
        ("v 0 0 -infinity", 'z', "-infinity"),
    ] {
        assert_eq!(
            error(&format!("v 0 0 0\n{text}\n"), Some(2)),
            ObjErrorKind::NonFinite {
                vertex: 2,
                axis,
                value: value.into()
            }
        );
    }
    // Finite as written, but past f32.
    assert_eq!(
        error("v 0 0 1e39\n", Some(1)),
        ObjErrorKind::OutOfRange {
            vertex: 1,
            axis: 'z',
            value: 1e39
        }
    );
    // The largest f32 is accepted.
    let m = parse(&format!(
        "v {0} 0 0\nv 0 {0} 0\nv 0 0 -{0}\nf 1 2 3\n",
        f32::MAX
    ))
    .unwrap();
    assert_eq!(m.mesh.positions[2].z, -f32::MAX);
}

#[test]
fn sizes_over_the_limits_are_typed_errors() {
    let tiny = Limits { max_bytes: 100 };
    // 12 bytes per position: the ninth vertex of a file needs more than 100.
    let many: String = (0..9).map(|n| format!("v {n} 0 0\n")).collect();
    let e = parse_obj_with("t.obj", many.as_bytes(), &tiny).unwrap_err();
    assert_eq!(e.line, Some(9));
    assert_eq!(
        e.kind,
        ObjErrorKind::Limit(Error::TooLarge {
            what: "OBJ positions",
            size: 108,
            limit: 100
        })
    );
    // 12 bytes per triangle: the ninth face of the same triangle needs 108.
    let faces = format!("{TRI}{}", "f 1 2 3\n".repeat(10));
    let e = parse_obj_with("t.obj", faces.as_bytes(), &tiny).unwrap_err();
    assert_eq!(e.line, Some(3 + 9));
    assert_eq!(
        e.kind,
        ObjErrorKind::Limit(Error::TooLarge {
            what: "OBJ triangles",
            size: 108,
            limit: 100
        })
    );
    let m = parse_obj_with("t.obj", faces.as_bytes(), &Limits { max_bytes: 120 }).unwrap();
    assert_eq!(m.mesh.faces.len(), 10);
    // A file larger than the limit is refused before it is read.
    let path = crate::tmp_dir("obj-limit").join("big.obj");
    std::fs::write(&path, &faces).unwrap();
    let e = load_obj_with(&path, &Limits { max_bytes: 64 }).unwrap_err();
    assert_eq!(e.file, path.display().to_string());
    assert!(
        matches!(e.kind, ObjErrorKind::Limit(Error::TooLarge { what: "OBJ file", size, limit: 64 }) if size == faces.len() as u64),
        "{e}"
    );
}

#[test]
fn degenerate_faces_are_dropped_and_unused_vertices_left_out() {
    let m = parse("v 0 0 0\nv 9 9 9\nv 1 0 0\nv 0 1 0\nf 1 3 4\nf 1 1 3\n").unwrap();
    assert_eq!(m.mesh.faces, vec![[0, 1, 2]]);
    assert_eq!(m.dropped_degenerate, 1);
    assert_eq!(m.unused_vertices, 1);
    assert_eq!(m.mesh.positions.len(), 3);
    assert_eq!(m.mesh.positions[1], glam::Vec3::X);
}

#[test]
fn a_missing_file_is_a_typed_error_naming_it() {
    let e = load_obj(std::path::Path::new("/nonexistent/mesh.obj")).unwrap_err();
    assert_eq!(e.file, "/nonexistent/mesh.obj");
    assert!(matches!(e.kind, ObjErrorKind::Read(_)));
    assert!(
        e.to_string()
            .starts_with("/nonexistent/mesh.obj: cannot read"),
        "{e}"
    );
}

fn cpu_run(sc: meshcolors_conformance::Scene) -> meshcolors_conformance::Report {
    let opts = RunOptions {
        backend: Some("cpu".into()),
        ..RunOptions::default()
    };
    run(&[sc], &mut registry(), &opts).unwrap()
}

#[test]
fn an_obj_scene_frames_the_mesh_and_passes_on_the_cpu() {
    let path = crate::tmp_dir("obj").join("cube.obj");
    std::fs::write(&path, CUBE).unwrap();
    let m = load_obj(&path).unwrap();
    let sc = obj_scene("obj-cube", m, Resolution::new(16).unwrap()).unwrap();
    assert_eq!(sc.requirements.faces, 13);
    assert_eq!(sc.requirements.max_resolution.get(), 16);
    assert!(!sc.requirements.hdr());
    // Framing: the whole mesh is in view, nothing dropped, a good part of the image covered.
    assert_eq!(
        sc.gbuffer.stats.culled_near + sc.gbuffer.stats.culled_guard_band,
        0
    );
    let cov = sc.gbuffer.covered();
    assert!(cov > 256 * 256 / 20 && cov < 256 * 256, "{cov}");
    let w = sc.gbuffer.width as usize;
    for (n, p) in sc.gbuffer.pixels.iter().enumerate() {
        let border = n % w == 0 || n % w == w - 1 || n / w == 0 || n / w == w - 1;
        assert!(
            !(border && p.is_some()),
            "mesh touches the image border at {n}"
        );
    }
    let rep = cpu_run(sc);
    assert!(rep.passed(), "{:?}", rep.failures().next());
    assert!(rep.runs.iter().all(|r| r.pixels_compared == cov));
}

/// A tetrahedron with corners at 0 and `s` on each axis.
fn tetrahedron(s: f32) -> String {
    format!("v 0 0 0\nv {s:e} 0 0\nv 0 {s:e} 0\nv 0 0 {s:e}\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
}

/// Finding 9 and 10 of issue 8: at `1e-30` the scene covered no pixel (and passed); at
/// `+-3e38` the colors overflowed ("color of face 0 is not finite"). Moved into `[-1, 1]^3`
/// in `f64`, every finite scale gives the same scene as scale 1 (corners at `0` and `s` map
/// to exactly `-1` and `1`), and it compares pixels.
#[test]
fn obj_scenes_at_extreme_scales_are_the_scene_at_scale_one() {
    let scene = |text: &str| {
        let m = parse(text).unwrap();
        obj_scene("obj-t", m, Resolution::new(8).unwrap()).unwrap()
    };
    let one = scene(&tetrahedron(1.0));
    assert!(one.gbuffer.covered() > 256 * 256 / 10);
    for s in [1e-30f32, 3e-39, 1e30, 3e38] {
        let sc = scene(&tetrahedron(s));
        assert_eq!(sc.mesh, one.mesh, "scale {s:e}");
        assert_eq!(sc.gbuffer, one.gbuffer, "scale {s:e}");
        assert_eq!(sc.chain, one.chain, "scale {s:e}");
    }
    // Opposite extremes in one mesh: the extent (6e38) overflows f32, not f64.
    let wide = "v -3e38 -3e38 -3e38\nv 3e38 -3e38 -3e38\nv -3e38 3e38 -3e38\nv -3e38 -3e38 3e38\n\
                f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
    let sc = scene(wide);
    assert_eq!(sc.mesh, one.mesh);
    let cov = sc.gbuffer.covered();
    let rep = cpu_run(sc);
    assert!(rep.passed(), "{:?}", rep.failures().next());
    assert!(rep.runs.iter().all(|r| r.pixels_compared == cov && cov > 0));
}

#[test]
fn normalized_positions_fill_the_unit_cube() {
    let p = normalized_positions(&[
        glam::Vec3::new(1e6, 5.0, 0.0),
        glam::Vec3::new(1e6 + 4.0, 7.0, 1.0),
    ]);
    assert_eq!(
        p,
        vec![
            glam::Vec3::new(-1.0, -0.5, -0.25),
            glam::Vec3::new(1.0, 0.5, 0.25)
        ]
    );
    // One point: no side to scale by, it goes to the centre.
    assert_eq!(
        normalized_positions(&[glam::Vec3::splat(-3e38)]),
        vec![glam::Vec3::ZERO]
    );
    assert!(normalized_positions(&[]).is_empty());
}

#[test]
fn procedural_color_is_bounded_and_varies() {
    let a = procedural_color(glam::DVec3::new(0.1, 0.2, 0.3));
    let b = procedural_color(glam::DVec3::new(0.2, 0.2, 0.3));
    assert!(a.min_element() >= 0.0 && a.max_element() <= 1.0);
    assert_ne!(a, b);
    assert_eq!(a.w, 1.0);
    // Any finite input, even far outside the box, gives a color in [0, 1].
    for p in [1e300, -1e300, 3e38, -1e-300] {
        let c = procedural_color(glam::DVec3::splat(p));
        assert!(
            c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0,
            "{p}: {c}"
        );
    }
}
