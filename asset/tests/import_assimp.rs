//! Every OBJ and glTF 2.0 file of Debian's `assimp-testmodels` (real exports, and files made to
//! be malformed): each loads, keeping the [`Asset`] contract, or gives the typed error its
//! defect calls for; none panics. Then facts of single models: welded counts, textures, UVs.

mod import_common;

use std::collections::BTreeMap;
use std::path::Path;

use glam::{Vec2, Vec4};
use import_common::{check_contract, model_files, relative, require_models};
use meshcolors_asset::import::{self, ImportError, ImportErrorKind};
use meshcolors_asset::{Asset, ImportOptions, Wrap};

fn load(dir: &Path, rel: &str) -> Result<Asset, ImportError> {
    import::load(&dir.join(rel), &ImportOptions::default())
}

fn ok(dir: &Path, rel: &str) -> Asset {
    load(dir, rel).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// An expected error: why, and a test of the kind.
type Expected = (&'static str, fn(&ImportErrorKind) -> bool);

/// The error each malformed (or unsupported) file must give, and why; `None`: it must load.
fn expected_error(rel: &str) -> Option<Expected> {
    use ImportErrorKind as K;
    let gltf: Expected = ("invalid glTF JSON or schema", |k| matches!(k, K::Gltf(_)));
    let only: Expected = ("only points or lines", |k| {
        matches!(k, K::OnlyPointsAndLines { .. })
    });
    Some(match rel {
        // `3.1+e2` is not a number.
        "OBJ/number_formats.obj" => (
            "a bad number",
            |k| matches!(k, K::BadVertex { vertex: 8, reason } if reason.contains("\"3.1+e2\"")),
        ),
        // `v` and `vn` lines only.
        "OBJ/point_cloud.obj" => ("no faces", |k| matches!(k, K::NoFaces)),
        // Six `l` of 4 vertices: 3 segments each; six `p` of 4 points.
        "OBJ/testline.obj" => ("18 line segments", |k| {
            matches!(
                k,
                K::OnlyPointsAndLines {
                    points: 0,
                    lines: 18
                }
            )
        }),
        "OBJ/testpoints.obj" => ("24 points", |k| {
            matches!(
                k,
                K::OnlyPointsAndLines {
                    points: 24,
                    lines: 0
                }
            )
        }),
        "glTF2/BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf" => (
            "KHR_technique_webgl",
            |k| matches!(k, K::UnsupportedExtension(e) if e == "KHR_technique_webgl"),
        ),
        "glTF2/draco/2CylinderEngine.gltf" => (
            "KHR_draco_mesh_compression",
            |k| matches!(k, K::UnsupportedExtension(e) if e == "KHR_draco_mesh_compression"),
        ),
        "glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb" => {
            ("a non-finite position", |k| {
                matches!(k, K::NonFinite { .. })
            })
        }
        "glTF2/IndexOutOfRange/IndexOutOfRange.gltf"
        | "glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf" => {
            ("an index past the vertices", |k| {
                matches!(k, K::VertexIndexOutOfRange { vertices: 24, .. })
            })
        }
        "glTF2/MissingBin/BoxTextured.gltf" => (
            "a missing buffer file",
            |k| matches!(k, K::Resource { what, .. } if what.contains("BoxTextured0.bin")),
        ),
        "glTF2/RecursiveNodes/RecursiveNodes.gltf" => {
            ("a node cycle", |k| matches!(k, K::BadNode(_)))
        }
        // `"scene": 0` without scenes; a scene without its `nodes` (which gltf-json requires).
        "glTF2/SchemaFailures/sceneWrongType.gltf"
        | "glTF2/TestNoRootNode/NoScene.gltf"
        | "glTF2/TestNoRootNode/SceneWithoutNodes.gltf" => gltf,
        r if r.starts_with("glTF2/wrongTypes/") => gltf,
        // Modes 0-3 (points, lines, line loop, line strip), with and without indices.
        r if r.starts_with("glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_") => {
            let n: u32 = r[r.len() - 7..r.len() - 5].parse().ok()?;
            if matches!(n, 0..=3 | 7..=10) {
                only
            } else {
                return None;
            }
        }
        _ => return None,
    })
}

#[test]
fn every_model_loads_or_gives_the_typed_error_its_defect_calls_for() {
    let Some(dir) =
        require_models("every_model_loads_or_gives_the_typed_error_its_defect_calls_for")
    else {
        return;
    };
    let files = model_files(&dir);
    let mut loaded = 0;
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    let (mut faces, mut vertices, mut welded) = (0, 0, 0);
    for path in &files {
        let rel = relative(&dir, path);
        let result = import::load(path, &ImportOptions::default());
        match (result, expected_error(&rel)) {
            (Ok(a), None) => {
                check_contract(&a);
                assert_eq!(a.source, path.display().to_string());
                loaded += 1;
                faces += a.faces.len();
                vertices += a.positions.len();
                welded += a.summary.welded;
            }
            (Ok(_), Some((why, _))) => panic!("{rel} loaded, but should fail: {why}"),
            (Err(e), expected) => {
                assert_eq!(e.file, path.display().to_string(), "{e}");
                let shown = e.to_string();
                assert!(!shown.contains('\n'), "{shown}");
                assert!(shown.starts_with(&e.file), "{shown}");
                match expected {
                    Some((why, is)) => assert!(is(&e.kind), "{rel}: expected {why}, got {e}"),
                    None => panic!("{rel}: {e}"),
                }
                let kind = format!("{:?}", e.kind);
                let kind = kind
                    .split(['(', ' ', '{'])
                    .next()
                    .unwrap_or_default()
                    .to_string();
                *kinds.entry(kind).or_default() += 1;
            }
        }
    }
    let failed: usize = kinds.values().sum();
    eprintln!(
        "assimp-testmodels: {} files, {loaded} loaded ({faces} triangles, {vertices} vertices, \
         {welded} positions welded), {failed} typed errors: {kinds:?}",
        files.len()
    );
    // Both folders are there and were read (the package has 22 OBJ and 46 glTF files).
    assert!(
        files
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "obj"))
            .count()
            >= 20
    );
    assert!(files.len() >= 60, "{}", files.len());
    assert!(loaded >= 40, "{loaded}");
}

/// A cube: 8 vertices, 12 triangles, 18 edges.
fn assert_cube(a: &Asset, rel: &str) {
    let topo = import::to_topology(a).unwrap();
    assert_eq!(
        (a.positions.len(), a.faces.len(), topo.edge_count()),
        (8, 12, 18),
        "{rel}"
    );
}

#[test]
fn cubes_are_eight_vertices_and_eighteen_edges_whatever_their_normals() {
    let Some(dir) =
        require_models("cubes_are_eight_vertices_and_eighteen_edges_whatever_their_normals")
    else {
        return;
    };
    for rel in [
        "OBJ/box.obj",
        "OBJ/box_UTF16BE.obj",
        "OBJ/box_without_lineending.obj",
        "OBJ/box_mat_with_spaces.obj",
        "OBJ/testmixed.obj",
        "OBJ/cube_usemtl.obj",
        "OBJ/cube_with_vertexcolors.obj",
        "OBJ/cube_mtllib_after_g.obj",
    ] {
        assert_cube(&ok(&dir, rel), rel);
    }
    // A face of 936 corners `1 2 3 4 1 2 3 4 ...` (a line of over 1024 characters) and five
    // quads. Its fan from vertex 1 has 934 triangles `(1, a, b)` with `(a, b)` cycling through
    // (2, 3), (3, 4), (4, 1), (1, 2): the second half repeat vertex 1 and are dropped (466);
    // 468 + 5 * 2 triangles stay, on the cube's 8 vertices and 18 edges.
    let a = ok(&dir, "OBJ/box_longline.obj");
    assert_eq!((a.faces.len(), a.summary.degenerate_dropped), (478, 466));
    assert_eq!(a.positions.len(), 8);
    assert_eq!(import::to_topology(&a).unwrap().edge_count(), 18);
    // `p` and `l` next to the faces are counted, not kept.
    let m = ok(&dir, "OBJ/testmixed.obj");
    assert_eq!(
        (m.summary.points_dropped, m.summary.lines_dropped),
        (24, 18)
    );
    // Normals are counted (the cube files have 6 `vn`), and do not split vertices.
    let c = ok(&dir, "OBJ/cube_usemtl.obj");
    assert_eq!(c.summary.normals, 6);
    // `mtl3` is used but not defined: its faces get the default material, with a note.
    assert_eq!(c.materials.len(), 2);
    assert_eq!(c.face_material[0], None);
    assert!(c.summary.notes.iter().any(|n| n.contains("mtl3")));
}

#[test]
fn obj_vertex_colors_reach_every_face_corner() {
    let Some(dir) = require_models("obj_vertex_colors_reach_every_face_corner") else {
        return;
    };
    let a = ok(&dir, "OBJ/cube_with_vertexcolors.obj");
    let colors = a.face_colors.as_ref().expect("vertex colors");
    assert_eq!(a.summary.faces_without_colors, 0);
    // `f 1//2 7//2 5//2`: vertex 1 is `v 0 0 0 0.48627 0.43137 0.47059`.
    assert_eq!(a.positions[a.faces[0][0] as usize], glam::Vec3::ZERO);
    assert_eq!(
        colors[0].unwrap()[0],
        Vec4::new(0.48627, 0.43137, 0.47059, 1.0)
    );
    // Vertex 7 is `v 1.0 1.0 0.0 0.30588 0.03922 0.19608`.
    assert_eq!(
        a.positions[a.faces[0][1] as usize],
        glam::Vec3::new(1.0, 1.0, 0.0)
    );
    assert_eq!(
        colors[0].unwrap()[1],
        Vec4::new(0.30588, 0.03922, 0.19608, 1.0)
    );
}

#[test]
fn box_textured_keeps_its_texture_and_uvs_and_welds_24_vertices_to_8() {
    let Some(dir) =
        require_models("box_textured_keeps_its_texture_and_uvs_and_welds_24_vertices_to_8")
    else {
        return;
    };
    let variants = [
        "glTF2/BoxTextured-glTF/BoxTextured.gltf",
        "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
        "glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf",
        "glTF2/BoxTextured-glTF-pbrSpecularGlossiness/BoxTextured.gltf",
    ];
    let first = ok(&dir, variants[0]);
    for rel in variants {
        let a = ok(&dir, rel);
        assert_cube(&a, rel);
        // 24 glTF vertices (4 per side, for the UV seams), 16 welded into the other 8.
        assert_eq!(
            (a.summary.welded, a.summary.unused_vertices),
            (16, 0),
            "{rel}"
        );
        assert_eq!(a.summary.normals, 24, "{rel}");
        assert_eq!(a.materials.len(), 1, "{rel}");
        let m = &a.materials[0];
        assert_eq!(m.base_color, Vec4::ONE, "{rel}");
        let t = m.base_color_texture.expect("the Cesium logo texture");
        // The sampler: in BoxTextured-glTF wrapS 33648 (mirrored repeat) and wrapT 33071
        // (clamp to edge), in the others 10497 (repeat) for both.
        let wrap = if rel == variants[0] {
            [Wrap::MirroredRepeat, Wrap::ClampToEdge]
        } else {
            [Wrap::Repeat; 2]
        };
        assert_eq!(t.wrap, wrap, "{rel}");
        let img = &a.images[t.image as usize];
        assert_eq!((img.width, img.height), (211, 211), "{rel}");
        assert!(img.srgb);
        let uvs = a.face_uvs.as_ref().expect("UVs");
        assert!(uvs.iter().all(Option::is_some), "{rel}");
        // The same file in four packagings: the same geometry, UVs and texels.
        assert_eq!(a.positions, first.positions, "{rel}");
        assert_eq!(a.faces, first.faces, "{rel}");
        assert_eq!(a.face_uvs, first.face_uvs, "{rel}");
        assert_eq!(img.texels, first.images[0].texels, "{rel}");
    }
    // Every corner of the box is on a UV seam: its faces see it with different UVs.
    let uvs = first.face_uvs.as_ref().unwrap();
    let mut seen: Vec<Vec<Vec2>> = vec![Vec::new(); 8];
    for (f, t) in first.faces.iter().enumerate() {
        for (c, &v) in t.iter().enumerate() {
            let uv = uvs[f].unwrap()[c];
            if !seen[v as usize].contains(&uv) {
                seen[v as usize].push(uv);
            }
        }
    }
    assert!(seen.iter().all(|s| s.len() >= 2), "{seen:?}");
    // The UVs are the file's (accessor 3: min [0, 0], max [6, 1]), not made up.
    let (lo, hi) = uvs
        .iter()
        .flatten()
        .flatten()
        .fold((Vec2::MAX, Vec2::MIN), |(l, h), uv| {
            (l.min(*uv), h.max(*uv))
        });
    assert_eq!((lo, hi), (Vec2::ZERO, Vec2::new(6.0, 1.0)));
    // The node's matrix rotates by -90 degrees about x: the box stays [-0.5, 0.5]^3.
    for p in &first.positions {
        assert!(p.abs().max_element() <= 0.5 + 1e-6, "{p}");
    }
}

#[test]
fn malformed_gltf_files_name_the_element() {
    let Some(dir) = require_models("malformed_gltf_files_name_the_element") else {
        return;
    };
    let e = load(&dir, "glTF2/IndexOutOfRange/IndexOutOfRange.gltf").unwrap_err();
    assert_eq!(
        e.location.as_deref(),
        Some("mesh 0 primitive 0 accessor 0 index 0")
    );
    assert_eq!(
        e.kind,
        ImportErrorKind::VertexIndexOutOfRange {
            index: 255,
            vertices: 24
        }
    );
    let e = load(
        &dir,
        "glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
    )
    .unwrap_err();
    assert!(
        e.location
            .as_deref()
            .unwrap()
            .starts_with("mesh 0 primitive 0 accessor "),
        "{e}"
    );
    assert!(matches!(&e.kind, ImportErrorKind::NonFinite { value, .. } if value.contains("inf")));
    let e = load(&dir, "glTF2/MissingBin/BoxTextured.gltf").unwrap_err();
    assert_eq!(e.location.as_deref(), Some("buffer 0"));
    let e = load(&dir, "glTF2/RecursiveNodes/RecursiveNodes.gltf").unwrap_err();
    assert!(e.location.as_deref().unwrap().starts_with("node "), "{e}");
}

#[test]
fn spider_obj_has_its_textures_and_uvs() {
    let Some(dir) = require_models("spider_obj_has_its_textures_and_uvs") else {
        return;
    };
    let a = ok(&dir, "OBJ/spider.obj");
    // spider.mtl names its maps `.\wal67ar_small.jpg` etc. (Windows separators).
    let mut names: Vec<&str> = a
        .images
        .iter()
        .map(|i| i.name.rsplit('/').next().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "SpiderTex.jpg",
            "drkwood2.jpg",
            "engineflare1.jpg",
            "wal67ar_small.jpg"
        ]
    );
    let size = |n: &str| {
        let i = a.images.iter().find(|i| i.name.ends_with(n)).unwrap();
        (i.width, i.height)
    };
    assert_eq!(size("SpiderTex.jpg"), (249, 250));
    assert_eq!(size("drkwood2.jpg"), (768, 768));
    assert_eq!(a.materials.len(), 4);
    assert!(a.materials.iter().all(|m| m.base_color_texture.is_some()));
    // `Kd 0.827451 0.792157 0.772549` of Skin, linear, alpha 1.
    let skin = a.materials.iter().find(|m| m.name == "Skin").unwrap();
    assert_eq!(
        skin.base_color,
        Vec4::new(0.827451, 0.792157, 0.772549, 1.0)
    );
    let uvs = a.face_uvs.as_ref().unwrap();
    assert_eq!(a.summary.faces_without_uvs, 0);
    assert!(uvs.iter().all(Option::is_some));
    assert!(a.face_material.iter().all(Option::is_some));
    assert!(a.summary.parts > 1 && a.summary.normals > 0);
    // No note: every library and texture was read.
    assert!(a.summary.notes.is_empty(), "{:?}", a.summary.notes);
}

#[test]
fn real_files_with_repeated_positions_are_welded() {
    let Some(dir) = require_models("real_files_with_repeated_positions_are_welded") else {
        return;
    };
    // regr01.obj (a Max2Obj house) repeats `v` lines per group.
    let a = ok(&dir, "OBJ/regr01.obj");
    assert!(a.summary.welded > 0);
    assert_eq!(a.materials.len(), 12);
    // A weld epsilon merges at least as much, and never more vertices than exist.
    let loose = import::load(
        &dir.join("OBJ/regr01.obj"),
        &ImportOptions {
            weld_epsilon: Some(1e-3),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    check_contract(&loose);
    assert!(loose.summary.welded >= a.summary.welded);
    assert!(loose.positions.len() <= a.positions.len());
    // glTF repeats positions per primitive: the engine's 115 primitives share vertices again.
    let e = ok(
        &dir,
        "glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
    );
    assert!(e.summary.welded > 0 && e.summary.parts > 1);
    assert!(e.materials.len() > 1);
}

#[test]
fn strips_fans_scenes_without_default_and_notes() {
    let Some(dir) = require_models("strips_fans_scenes_without_default_and_notes") else {
        return;
    };
    let g = "glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode";
    // 04: a triangle strip, 05: a triangle fan, of one quad.
    for n in ["04", "05", "11", "12"] {
        let a = ok(&dir, &format!("{g}/Mesh_PrimitiveMode_{n}.gltf"));
        assert_eq!(a.summary.primitives_converted, 1, "{n}");
        assert_eq!((a.positions.len(), a.faces.len()), (4, 2), "{n}");
    }
    // Cameras.gltf has no `scene`: its root nodes are used.
    let c = ok(&dir, "glTF2/cameras/Cameras.gltf");
    assert_eq!(c.faces.len(), 2);
    let skin = ok(&dir, "glTF2/simple_skin/simple_skin.gltf");
    assert!(skin.summary.notes.iter().any(|n| n.contains("skinned")));
    let morph = ok(
        &dir,
        "glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf",
    );
    assert!(
        morph
            .summary
            .notes
            .iter()
            .any(|n| n.contains("morph targets"))
    );
    // A missing MTL is a note, not an error.
    let m = ok(&dir, "OBJ/cube_mtllib_after_g.obj");
    assert!(
        m.summary
            .notes
            .iter()
            .any(|n| n.contains("cube_mtllib_after_g.mat") && n.contains("cannot read")),
        "{:?}",
        m.summary.notes
    );
}
