use meshcolors::{Error, Resolution};
use meshcolors_conformance::backends::registry;
use meshcolors_conformance::obj::{load_obj, obj_scene, parse_obj, procedural_color};
use meshcolors_conformance::{RunOptions, run};

fn parse(s: &str) -> Result<meshcolors_conformance::obj::ObjMesh, Error> {
    parse_obj(&mut s.as_bytes())
}

fn malformed(s: &str) -> String {
    match parse(s) {
        Err(Error::Malformed(m)) => m,
        other => panic!("{s:?}: expected Malformed, got {other:?}"),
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
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
o tri
v 3 0 0
v 4 0 0
v 3 1 0
f -3 -2 -1
";

#[test]
fn quads_are_triangulated_and_models_merged() {
    let m = parse(CUBE).unwrap();
    assert_eq!(m.models, 2);
    assert_eq!(m.mesh.faces.len(), 13);
    assert_eq!(m.mesh.positions.len(), 11);
    // The second model's indices are offset past the first's vertices.
    assert_eq!(m.mesh.faces[12], [8, 9, 10]);
    assert_eq!(m.dropped_degenerate, 0);
}

#[test]
fn malformed_files_are_typed_errors() {
    assert!(malformed("").contains("no faces"));
    assert!(malformed("v 0 0 0\nv 1 0 0\nv 0 1 0\n").contains("no faces"));
    assert!(malformed("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").contains("out of bounds"));
    malformed("v 0 zero 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    malformed("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    malformed("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(malformed("v 0 0 0\nv 1 0 0\nf 1 1 2\n").contains("degenerate"));
    malformed("\u{0}\u{1}\u{2}garbage\nf 1 2 3\n");
}

#[test]
fn degenerate_faces_are_dropped_and_counted() {
    let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 1 2\n").unwrap();
    assert_eq!(m.mesh.faces.len(), 1);
    assert_eq!(m.dropped_degenerate, 1);
}

#[test]
fn a_missing_file_is_a_typed_error() {
    let e = load_obj(std::path::Path::new("/nonexistent/mesh.obj")).unwrap_err();
    assert!(matches!(e, Error::Malformed(m) if m.contains("cannot read")));
}

#[test]
fn an_obj_scene_frames_the_mesh_and_passes_on_the_cpu() {
    let path = crate::tmp_dir("obj").join("cube.obj");
    std::fs::write(&path, CUBE).unwrap();
    let m = load_obj(&path).unwrap();
    let sc = obj_scene("obj-cube", m, Resolution::new(16).unwrap()).unwrap();
    assert_eq!(sc.requirements.faces, 13);
    assert_eq!(sc.requirements.max_resolution.get(), 16);
    assert!(!sc.requirements.hdr);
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
    let opts = RunOptions {
        backend: Some("cpu".into()),
        ..RunOptions::default()
    };
    let rep = run(&[sc], &mut registry(), &opts).unwrap();
    assert!(rep.passed(), "{:?}", rep.failures().next());
}

#[test]
fn procedural_color_is_bounded_and_varies() {
    let a = procedural_color(glam::Vec3::new(0.1, 0.2, 0.3));
    let b = procedural_color(glam::Vec3::new(0.2, 0.2, 0.3));
    assert!(a.min_element() >= 0.0 && a.max_element() <= 1.0);
    assert_ne!(a, b);
    assert_eq!(a.w, 1.0);
}
