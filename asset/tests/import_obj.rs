//! The OBJ + MTL importer on handwritten files: what it reads (per-corner UVs, vertex colors,
//! materials, textures and their options), what it notes, and the typed error of every kind of
//! malformed input; random bytes never make it panic.

mod import_common;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};
use import_common::check_contract;
use meshcolors_asset::import::{self, ImportError, ImportErrorKind, obj};
use meshcolors_asset::{Asset, ImportOptions, Wrap};
use proptest::prelude::*;

fn parse(text: &str) -> Result<Asset, ImportError> {
    obj::parse("t.obj", text.as_bytes(), None, &ImportOptions::default())
}

/// The error of `text`, checked to name `t.obj` and `line` (when given) in both the fields and
/// the message.
fn error(text: &str, line: Option<usize>) -> ImportErrorKind {
    match parse(text) {
        Ok(a) => panic!("{text:?}: expected an error, got {:?}", a.summary),
        Err(e) => {
            assert_eq!(e.file, "t.obj");
            assert_eq!(e.line(), line, "{text:?}: {e}");
            let prefix = match line {
                Some(l) => format!("t.obj:line {l}: "),
                None => "t.obj: ".into(),
            };
            assert!(e.to_string().starts_with(&prefix), "{e}");
            e.kind
        }
    }
}

/// A fresh folder for files of test `name`.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("import_obj")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn uvs_are_per_corner_and_flipped_to_top_row_first() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube_uv_normals.obj");
    let a = obj::load(&path, &ImportOptions::default()).unwrap();
    check_contract(&a);
    assert_eq!(a.source, path.display().to_string());
    assert_eq!(
        (
            a.summary.parts,
            a.summary.polygons_triangulated,
            a.summary.normals
        ),
        (1, 6, 6)
    );
    // `f 1/1/1 4/2/1 3/6/1 2/5/1`: a fan (1, 4, 3), (1, 3, 2); `vt` 1, 2, 6 are (0, 0),
    // (0.333333, 0), (0.333333, 0.5), stored with `v` flipped.
    assert_eq!(a.faces[0], [0, 3, 2]);
    let uv = a.face_uvs.as_ref().unwrap()[0].unwrap();
    assert_eq!(
        uv,
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(0.333333, 1.0),
            Vec2::new(0.333333, 0.5)
        ]
    );
    // Vertex 1 is in three faces, with three different UVs, and is one vertex.
    let uvs_of_v0: Vec<Vec2> = a
        .faces
        .iter()
        .zip(a.face_uvs.as_ref().unwrap())
        .filter_map(|(t, uv)| t.iter().position(|&v| v == 0).map(|c| uv.unwrap()[c]))
        .collect();
    let mut distinct = uvs_of_v0.clone();
    distinct.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    distinct.dedup();
    assert_eq!(distinct.len(), 3, "{uvs_of_v0:?}");
    // The MTL next to it: `Kd 0.5 0.5 0.5`, `d 1`, no texture.
    assert_eq!(a.materials.len(), 1);
    assert_eq!(a.materials[0].name, "atlas");
    assert_eq!(a.materials[0].base_color, Vec4::new(0.5, 0.5, 0.5, 1.0));
    assert!(a.materials[0].base_color_texture.is_none());
    assert!(a.face_material.iter().all(|m| *m == Some(0)));
    assert!(a.summary.notes.is_empty(), "{:?}", a.summary.notes);
}

#[test]
fn vertex_colors_and_faces_without_them() {
    let a =
        parse("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 1 1 0\nf 1 2 3\nf 2 4 3\n").unwrap();
    check_contract(&a);
    let c = a.face_colors.as_ref().unwrap();
    assert_eq!(
        c[0],
        Some([
            Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec4::new(0.0, 1.0, 0.0, 1.0),
            Vec4::new(0.0, 0.0, 1.0, 1.0)
        ])
    );
    // Vertex 4 has no color: the face using it has none, and is counted.
    assert_eq!(c[1], None);
    assert_eq!(a.summary.faces_without_colors, 1);
    // A file without colors has none at all.
    assert!(
        parse(&format!("{TRI}f 1 2 3\n"))
            .unwrap()
            .face_colors
            .is_none()
    );
}

#[test]
fn faces_without_uvs_in_a_file_with_uvs_are_counted() {
    let a = parse(&format!(
        "{TRI}v 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\nf 2 4 3\n"
    ))
    .unwrap();
    let uvs = a.face_uvs.as_ref().unwrap();
    assert!(uvs[0].is_some() && uvs[1].is_none());
    assert_eq!(a.summary.faces_without_uvs, 1);
    // `vt u` alone: v is 0, stored as 1; a third number (w) is ignored. Negative indices count
    // back from the last `vt`.
    let a = parse(&format!("{TRI}vt 0.25\nvt 0.5 0.5 7\nf 1/-2 2/-1 3/1\n")).unwrap();
    assert_eq!(
        a.face_uvs.unwrap()[0].unwrap(),
        [
            Vec2::new(0.25, 1.0),
            Vec2::new(0.5, 0.5),
            Vec2::new(0.25, 1.0)
        ]
    );
}

#[test]
fn points_lines_parts_and_free_form_are_counted() {
    let a = parse(&format!(
        "{TRI}v 1 1 0\np 1 2 3 4\nl 1 2 3\nl 4 1\ng a\nf 1 2 3\ng b\ng c\nf 2 4 3\no d\ncurv 0 1 1 2\nend\n"
    ))
    .unwrap();
    assert_eq!((a.summary.points_dropped, a.summary.lines_dropped), (4, 3));
    assert_eq!(a.summary.parts, 2);
    assert!(
        a.summary.notes.iter().any(|n| n.contains("2 free-form")),
        "{:?}",
        a.summary.notes
    );
}

/// A 2 x 2 PNG: top row red, green; bottom row blue, white with alpha 128.
fn write_png(path: &Path) {
    let img = image::RgbaImage::from_fn(2, 2, |x, y| {
        image::Rgba(match (x, y) {
            (0, 0) => [255, 0, 0, 255],
            (1, 0) => [0, 255, 0, 255],
            (0, 1) => [0, 0, 255, 255],
            _ => [255, 255, 255, 128],
        })
    });
    img.save(path).unwrap();
}

#[test]
fn materials_textures_and_map_options() {
    let d = dir("materials");
    write_png(&d.join("tex.png"));
    image::RgbImage::from_pixel(3, 1, image::Rgb([10, 20, 30]))
        .save(d.join("wood.jpg"))
        .unwrap();
    std::fs::create_dir_all(d.join("maps")).unwrap();
    std::fs::write(d.join("maps/broken.png"), b"not an image").unwrap();
    std::fs::write(
        d.join("lib.mtl"),
        "newmtl plain\nKd 0.25\nTr 0.25\n\
         newmtl textured\nKd 1 0.5 0.25\nd 0.5\nTr 0.9\nmap_Kd -s 2 3 -o 0.5 0.25 -clamp on tex.png\n\
         newmtl jpeg\nmap_Kd -bm 0.5 -blendu off wood.jpg\n\
         newmtl missing\nKd 0.1 0.2 0.3\nmap_Kd nothing here.png\n\
         newmtl broken\nmap_Kd maps\\broken.png\n",
    )
    .unwrap();
    let obj = d.join("m.obj");
    std::fs::write(
        &obj,
        format!(
            "mtllib lib.mtl\n{TRI}vt 0 0\nvt 1 0\nvt 0 1\n\
             usemtl plain\nf 1/1 2/2 3/3\nusemtl textured\nf 1/1 2/2 3/3\nusemtl jpeg\nf 1 2 3\n\
             usemtl missing\nf 1 2 3\nusemtl broken\nf 1 2 3\nusemtl nowhere\nf 1 2 3\n"
        ),
    )
    .unwrap();
    let a = obj::load(&obj, &ImportOptions::default()).unwrap();
    let names: Vec<&str> = a.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["plain", "textured", "jpeg", "missing", "broken"]);
    // `Kd r` alone is gray; alpha is `1 - Tr` without `d`, and `d` wins over a later `Tr`.
    assert_eq!(a.materials[0].base_color, Vec4::new(0.25, 0.25, 0.25, 0.75));
    assert_eq!(a.materials[1].base_color, Vec4::new(1.0, 0.5, 0.25, 0.5));
    // Without Kd the factor is 1 (the texture as it is).
    assert_eq!(a.materials[2].base_color, Vec4::ONE);
    // The PNG: top row first, straight RGBA8, sRGB.
    let t = a.materials[1].base_color_texture.unwrap();
    assert_eq!(t.wrap, [Wrap::ClampToEdge; 2]);
    let img = &a.images[t.image as usize];
    assert_eq!((img.width, img.height), (2, 2));
    assert_eq!(
        img.texels,
        [
            [255, 0, 0, 255],
            [0, 255, 0, 255],
            [0, 0, 255, 255],
            [255, 255, 255, 128]
        ]
    );
    assert!(img.srgb && img.name.ends_with("tex.png"));
    // The JPEG decodes (lossy: near its color), and repeats.
    let j = a.materials[2].base_color_texture.unwrap();
    assert_eq!(j.wrap, [Wrap::Repeat; 2]);
    let jpg = &a.images[j.image as usize];
    assert_eq!((jpg.width, jpg.height), (3, 1));
    for t in &jpg.texels {
        assert!(
            t[..3]
                .iter()
                .zip([10, 20, 30])
                .all(|(&a, b)| a.abs_diff(b) <= 8),
            "{t:?}"
        );
        assert_eq!(t[3], 255);
    }
    // `-s 2 3 -o 0.5 0.25`: uv' = o + s uv before the flip, so `vt 1 0` is (2.5, 0.25) and
    // stored as (2.5, 0.75); the plain material's faces keep their UVs.
    let uvs = a.face_uvs.as_ref().unwrap();
    assert_eq!(uvs[0].unwrap()[1], Vec2::new(1.0, 1.0));
    assert_eq!(
        uvs[1].unwrap(),
        [
            Vec2::new(0.5, 0.75),
            Vec2::new(2.5, 0.75),
            Vec2::new(0.5, -2.25)
        ]
    );
    // A texture that is missing or not an image: a note, and the material keeps its factor.
    assert!(a.materials[3].base_color_texture.is_none());
    assert_eq!(a.materials[3].base_color, Vec4::new(0.1, 0.2, 0.3, 1.0));
    assert!(a.materials[4].base_color_texture.is_none());
    let notes = &a.summary.notes;
    let has = |s: &str| notes.iter().any(|n| n.contains(s));
    assert!(has("nothing here.png") && has("uses its Kd"), "{notes:?}");
    assert!(has("broken.png"), "{notes:?}");
    // Ignored options are noted; an unknown material gives the default, with a note.
    assert!(
        has("-bm 0.5 ignored") && has("-blendu off ignored"),
        "{notes:?}"
    );
    assert!(has("\"nowhere\""), "{notes:?}");
    assert_eq!(a.face_material[5], None);
    assert_eq!(a.images.len(), 2);
}

#[test]
fn a_missing_mtl_is_a_note_and_a_bad_one_an_error_naming_it() {
    let d = dir("mtl-errors");
    let obj = d.join("m.obj");
    std::fs::write(&obj, format!("mtllib gone.mtl\nusemtl x\n{TRI}f 1 2 3\n")).unwrap();
    let a = obj::load(&obj, &ImportOptions::default()).unwrap();
    assert!(
        a.summary
            .notes
            .iter()
            .any(|n| n.contains("gone.mtl") && n.contains("cannot read"))
    );
    assert_eq!(a.face_material, [None]);
    // Parsed from memory, the library is not looked for.
    let a = parse(&format!("mtllib lib.mtl\n{TRI}f 1 2 3\n")).unwrap();
    assert!(
        a.summary.notes[0].contains("not read"),
        "{:?}",
        a.summary.notes
    );

    for (mtl, line, reason) in [
        ("newmtl a\nKd 1 x 0\n", 2, "\"x\" is not a number"),
        ("newmtl a\nKd 1 0\n", 2, "a number is missing"),
        ("Kd 1 1 1\n", 1, "before any newmtl"),
        ("newmtl a\nd nan\n", 2, "not finite"),
        ("newmtl a\nmap_Kd -s\n", 2, "no number"),
        ("newmtl a\nmap_Kd -clamp on\n", 2, "without a file name"),
    ] {
        let mtl_path = d.join("bad.mtl");
        std::fs::write(&mtl_path, mtl).unwrap();
        std::fs::write(&obj, format!("mtllib bad.mtl\nusemtl a\n{TRI}f 1 2 3\n")).unwrap();
        let e = obj::load(&obj, &ImportOptions::default()).unwrap_err();
        assert_eq!(e.file, mtl_path.display().to_string(), "{e}");
        assert_eq!(e.line(), Some(line), "{e}");
        assert!(
            matches!(&e.kind, ImportErrorKind::BadMaterial { reason: r, .. } if r.contains(reason)),
            "{mtl:?}: {e}"
        );
    }
}

#[test]
fn malformed_statements_are_typed_errors_naming_line_and_element() {
    use ImportErrorKind as K;
    assert_eq!(
        error(&format!("{TRI}vt 0 0\nf 1/1 2/2 3/1\n"), Some(5)),
        K::AttributeIndexOutOfRange {
            face: 1,
            attribute: "texture coordinate",
            index: 2,
            defined: 1
        }
    );
    assert_eq!(
        error(&format!("{TRI}vn 0 0 1\nf 1//1 2//-2 3//1\n"), Some(5)),
        K::AttributeIndexOutOfRange {
            face: 1,
            attribute: "normal",
            index: -2,
            defined: 1
        }
    );
    let K::BadFace { face: 1, reason } = error(&format!("{TRI}vt 0 0\nf 1/1 2 3/1\n"), Some(5))
    else {
        panic!()
    };
    assert!(
        reason.contains("corner 2 has no texture coordinate"),
        "{reason}"
    );
    let K::BadFace { face: 2, reason } = error(&format!("{TRI}f 1 2 3\nf 1/1/1/1 2 3\n"), Some(5))
    else {
        panic!()
    };
    assert!(reason.contains("more than 3 parts"), "{reason}");
    let K::BadFace { reason, .. } = error(&format!("{TRI}vt 0 0\nf 1/x 2/1 3/1\n"), Some(5)) else {
        panic!()
    };
    assert!(
        reason.contains("texture coordinate index \"x\""),
        "{reason}"
    );
    let K::BadTexcoord { index: 2, reason } = error("vt 0 0\nvt 1 nan\n", Some(2)) else {
        panic!()
    };
    assert!(reason.contains("not finite"), "{reason}");
    assert!(matches!(
        error("vt 0 0 0 0\n", Some(1)),
        K::BadTexcoord { index: 1, .. }
    ));
    assert!(matches!(error("vt\n", Some(1)), K::BadTexcoord { .. }));
    let K::BadVertex { vertex: 1, reason } = error("v 1 2 3 4 5\n", Some(1)) else {
        panic!()
    };
    assert!(reason.contains("5 numbers"), "{reason}");
    assert_eq!(
        error("v 0 0 0 0.5 nan 1\n", Some(1)),
        K::NonFinite {
            vertex: 1,
            axis: 'g',
            value: "nan".into()
        }
    );
    assert!(matches!(
        error("v 0 0 0 1e39 0 0\n", Some(1)),
        K::OutOfRange { axis: 'r', .. }
    ));
    assert_eq!(
        error(&format!("{TRI}p 1 2\n"), None),
        K::OnlyPointsAndLines {
            points: 2,
            lines: 0
        }
    );
    // A bad weld epsilon, however good the file.
    let e = obj::parse(
        "t.obj",
        format!("{TRI}f 1 2 3\n").as_bytes(),
        None,
        &ImportOptions {
            weld_epsilon: Some(-1.0),
            ..ImportOptions::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e.kind, K::BadOption(_)), "{e}");
}

#[test]
fn encodings_and_continued_lines() {
    let text = format!("{TRI}f 1 2 \\\n 3\n");
    let a = parse(&text).unwrap();
    assert_eq!(a.faces, [[0, 1, 2]]);
    // A continued line's errors name its first line.
    assert_eq!(
        error(&format!("{TRI}f 1 2 \\\n 9\n"), Some(4)),
        ImportErrorKind::IndexOutOfRange {
            face: 1,
            index: 9,
            vertices: 3
        }
    );
    let plain = format!("{TRI}f 1 2 3\nf 3 2 -3 # back\n");
    let want = parse(&plain).unwrap();
    let bom = [b"\xef\xbb\xbf".as_slice(), plain.as_bytes()].concat();
    let le: Vec<u8> = [0xff, 0xfe]
        .into_iter()
        .chain(plain.encode_utf16().flat_map(u16::to_le_bytes))
        .collect();
    let be: Vec<u8> = [0xfe, 0xff]
        .into_iter()
        .chain(plain.encode_utf16().flat_map(u16::to_be_bytes))
        .collect();
    for bytes in [bom, le, be] {
        let a = obj::parse("t.obj", &bytes, None, &ImportOptions::default()).unwrap();
        assert_eq!((&a.positions, &a.faces), (&want.positions, &want.faces));
    }
    // CRLF line ends.
    let a = parse(&plain.replace('\n', "\r\n")).unwrap();
    assert_eq!(a.faces, want.faces);
}

#[test]
fn load_dispatches_on_the_extension_in_any_case() {
    let d = dir("dispatch");
    let upper = d.join("TRI.OBJ");
    std::fs::write(&upper, format!("{TRI}f 1 2 3\n")).unwrap();
    let a = import::load(&upper, &ImportOptions::default()).unwrap();
    assert_eq!(a.faces.len(), 1);
    let other = d.join("tri.stl");
    std::fs::write(&other, "solid").unwrap();
    let e = import::load(&other, &ImportOptions::default()).unwrap_err();
    assert_eq!(
        e.kind,
        ImportErrorKind::UnknownFormat {
            extension: "stl".into(),
            compiled: true
        }
    );
    assert!(e.to_string().contains(".obj, .gltf or .glb"), "{e}");
    let e = import::load(&d.join("none.obj"), &ImportOptions::default()).unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Read(_)), "{e}");
    // Limits: a file larger than the limit is refused before it is read.
    let e = import::load(
        &upper,
        &ImportOptions {
            limits: meshcolors::Limits { max_bytes: 8 },
            ..ImportOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e.kind,
            ImportErrorKind::Limit(meshcolors::Error::TooLarge {
                what: "OBJ file",
                ..
            })
        ),
        "{e}"
    );
}

/// OBJ-like lines from a vocabulary of statements, numbers and indices (good and bad), so
/// that random files reach the parser's deeper paths.
fn obj_like() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        Just("0".to_string()),
        Just("1".to_string()),
        Just("-0.5".to_string()),
        Just("nan".to_string()),
        Just("1e39".to_string()),
        Just("x".to_string()),
        (-4i32..4).prop_map(|i| i.to_string()),
    ];
    let corner = prop_oneof![
        (-6i32..9).prop_map(|v| v.to_string()),
        (-6i32..9, -3i32..4).prop_map(|(v, t)| format!("{v}/{t}")),
        (-6i32..9, -3i32..4).prop_map(|(v, n)| format!("{v}//{n}")),
        (-6i32..9, -3i32..4, -3i32..4).prop_map(|(v, t, n)| format!("{v}/{t}/{n}")),
        Just("/".to_string()),
    ];
    let line = prop_oneof![
        4 => prop::collection::vec(number.clone(), 0..8).prop_map(|n| format!("v {}", n.join(" "))),
        2 => prop::collection::vec(number.clone(), 0..4).prop_map(|n| format!("vt {}", n.join(" "))),
        1 => Just("vn 0 0 1".to_string()),
        4 => prop::collection::vec(corner, 0..6).prop_map(|c| format!("f {}", c.join(" "))),
        1 => prop::collection::vec(-3i32..5, 0..4)
            .prop_map(|c| format!("l {}", c.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "))),
        1 => Just("p 1".to_string()),
        1 => Just("usemtl m".to_string()),
        1 => Just("mtllib m.mtl".to_string()),
        1 => Just("g".to_string()),
        1 => Just("f 1 2 \\".to_string()),
        1 => Just("\u{feff}#".to_string()),
    ];
    prop::collection::vec(line, 0..24).prop_map(|l| l.join("\n"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        match obj::parse("fuzz.obj", &bytes, None, &ImportOptions::default()) {
            Ok(a) => check_contract(&a),
            Err(e) => prop_assert_eq!(e.file, "fuzz.obj"),
        }
    }

    #[test]
    fn random_obj_like_files_load_keeping_the_contract_or_fail_typed(text in obj_like()) {
        let tight = ImportOptions {
            limits: meshcolors::Limits { max_bytes: 4096 },
            ..ImportOptions::default()
        };
        for options in [ImportOptions::default(), tight] {
            match obj::parse("fuzz.obj", text.as_bytes(), None, &options) {
                Ok(a) => {
                    check_contract(&a);
                    prop_assert!(a.positions.iter().all(|p: &Vec3| p.is_finite()));
                }
                Err(e) => {
                    prop_assert_eq!(&e.file, "fuzz.obj");
                    prop_assert!(!e.to_string().contains('\n'));
                }
            }
        }
    }
}
