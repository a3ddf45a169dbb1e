//! The glTF importer on handwritten documents: primitive modes, node transforms, attributes,
//! materials and texture transforms, sparse accessors, GLB; a typed error naming the element for
//! every kind of malformed input; mutated files never make it panic. Two tests show the `gltf`
//! crate's own panics that made the importer check GLB headers and decode URIs itself.

mod import_common;

use std::io::Cursor;
use std::path::Path;

use glam::{Vec2, Vec3, Vec4};
use import_common::check_contract;
use meshcolors_asset::import::{self, ImportError, ImportErrorKind, gltf};
use meshcolors_asset::{Asset, ImportOptions, Wrap};
use proptest::prelude::*;

/// Standard base64 with padding.
fn b64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(char::from(A[(n >> (18 - 6 * k)) as usize & 63]));
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn u16s(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A glTF document under construction: one buffer, its views and accessors.
#[derive(Default)]
struct Doc {
    bin: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
}

impl Doc {
    /// A buffer view of `bytes` (4-byte aligned), with `more` JSON fields.
    fn view(&mut self, bytes: &[u8], more: &str) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(format!(
            r#"{{"buffer":0,"byteOffset":{},"byteLength":{}{more}}}"#,
            self.bin.len(),
            bytes.len()
        ));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// An accessor with these JSON fields.
    fn accessor(&mut self, fields: &str) -> usize {
        self.accessors.push(format!("{{{fields}}}"));
        self.accessors.len() - 1
    }

    /// A POSITION accessor (with its min and max) of `p`.
    fn positions(&mut self, p: &[[f32; 3]]) -> usize {
        let v = self.view(&f32s(&p.concat()), "");
        let (lo, hi) = p.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(l, h), q| {
            (
                [0, 1, 2].map(|i| l[i].min(q[i])),
                [0, 1, 2].map(|i| h[i].max(q[i])),
            )
        });
        self.accessor(&format!(
            r#""bufferView":{v},"componentType":5126,"count":{},"type":"VEC3","min":{lo:?},"max":{hi:?}"#,
            p.len()
        ))
    }

    /// A float accessor of `n`-vectors.
    fn floats(&mut self, v: &[f32], n: usize) -> usize {
        let view = self.view(&f32s(v), "");
        let ty = ["SCALAR", "VEC2", "VEC3", "VEC4"][n - 1];
        self.accessor(&format!(
            r#""bufferView":{view},"componentType":5126,"count":{},"type":"{ty}""#,
            v.len() / n
        ))
    }

    /// An unsigned short index accessor.
    fn indices(&mut self, i: &[u16]) -> usize {
        let view = self.view(&u16s(i), "");
        self.accessor(&format!(
            r#""bufferView":{view},"componentType":5123,"count":{},"type":"SCALAR""#,
            i.len()
        ))
    }

    /// The document: the buffer as a data URI, and `rest` (meshes, nodes, ...).
    fn json(&self, rest: &str) -> String {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],"bufferViews":[{}],"accessors":[{}],{rest}}}"#,
            self.bin.len(),
            b64(&self.bin),
            self.views.join(","),
            self.accessors.join(",")
        )
    }

    /// The document as GLB: the JSON chunk (the buffer without a URI) and the BIN chunk.
    fn glb(&self, rest: &str) -> Vec<u8> {
        let mut json = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{}}}],"bufferViews":[{}],"accessors":[{}],{rest}}}"#,
            self.bin.len(),
            self.views.join(","),
            self.accessors.join(",")
        )
        .into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }
}

const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];

/// One node with mesh 0 in the default scene.
const ONE_NODE: &str = r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0"#;

fn parse(text: &str) -> Result<Asset, ImportError> {
    gltf::parse("t.gltf", text.as_bytes(), None, &ImportOptions::default())
}

fn ok(text: &str) -> Asset {
    let a = parse(text).unwrap_or_else(|e| panic!("{e}"));
    check_contract(&a);
    a
}

/// The error of `text`, with its location.
fn error(text: &str) -> (Option<String>, ImportErrorKind) {
    let e = parse(text).expect_err("an error");
    assert_eq!(e.file, "t.gltf");
    assert!(e.to_string().starts_with("t.gltf"), "{e}");
    (e.location, e.kind)
}

#[test]
fn triangle_modes_are_converted_and_points_and_lines_counted() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let list = d.indices(&[0, 1, 2, 0, 2, 3]);
    let fan = d.indices(&[0, 1, 2, 3]);
    let prim = |mode: u32, indices: Option<usize>| {
        let i = indices
            .map(|i| format!(r#","indices":{i}"#))
            .unwrap_or_default();
        format!(r#"{{"attributes":{{"POSITION":{p}}},"mode":{mode}{i}}}"#)
    };
    let prims = [
        prim(4, Some(list)),
        prim(5, None),
        prim(6, Some(fan)),
        prim(0, None),
        prim(1, None),
        prim(3, None),
        prim(2, Some(fan)),
    ]
    .join(",");
    let a = ok(&d.json(&format!(
        r#""meshes":[{{"primitives":[{prims}]}}],{ONE_NODE}"#
    )));
    // A strip (v0 v1 v2 v3) is (0 1 2), (2 1 3); a fan (0 1 2 3) is (1 2 0), (2 3 0). The
    // three primitives repeat the same four positions: welded to four vertices.
    assert_eq!(
        a.faces,
        [
            [0, 1, 2],
            [0, 2, 3],
            [0, 1, 2],
            [2, 1, 3],
            [1, 2, 0],
            [2, 3, 0]
        ]
    );
    assert_eq!(a.positions.len(), 4);
    let s = &a.summary;
    assert_eq!((s.primitives_converted, s.parts, s.welded), (2, 3, 8));
    // 4 points; lines: 4 / 2, a strip of 4 has 3, a loop of 4 has 4.
    assert_eq!((s.points_dropped, s.lines_dropped), (4, 2 + 3 + 4));
    // Without triangles: a typed error with the counts.
    let (_, k) = error(&d.json(&format!(
        r#""meshes":[{{"primitives":[{},{}]}}],{ONE_NODE}"#,
        prim(0, None),
        prim(1, None)
    )));
    assert_eq!(
        k,
        ImportErrorKind::OnlyPointsAndLines {
            points: 4,
            lines: 2
        }
    );
}

#[test]
fn an_index_past_the_vertices_is_an_error_naming_mesh_primitive_accessor_and_index() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let i = d.indices(&[0, 1, 2, 0, 2, 7]);
    let (at, k) = error(&d.json(&format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}],{ONE_NODE}"#
    )));
    assert_eq!(at.as_deref(), Some("mesh 0 primitive 0 accessor 1 index 5"));
    assert_eq!(
        k,
        ImportErrorKind::VertexIndexOutOfRange {
            index: 7,
            vertices: 4
        }
    );
}

#[test]
fn vertex_colors_of_every_storage_become_linear_rgba() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let v8 = d.view(
        &[255, 0, 0, 0, 51, 0, 0, 0, 0, 0, 255, 0, 0, 0, 0, 0],
        r#","byteStride":4"#,
    );
    let c8 = d.accessor(&format!(
        r#""bufferView":{v8},"componentType":5121,"normalized":true,"count":4,"type":"VEC3""#
    ));
    let v16 = d.view(
        &u16s(&[
            65535, 0, 0, 32768, 0, 65535, 0, 65535, 0, 0, 65535, 0, 1, 2, 3, 4,
        ]),
        "",
    );
    let c16 = d.accessor(&format!(
        r#""bufferView":{v16},"componentType":5123,"normalized":true,"count":4,"type":"VEC4""#
    ));
    let cf = d.floats(
        &[
            0.5, 0.25, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.1, 0.2, 0.3, 0.4,
        ],
        4,
    );
    let i = d.indices(&[0, 1, 2]);
    let prim =
        |c: usize| format!(r#"{{"attributes":{{"POSITION":{p},"COLOR_0":{c}}},"indices":{i}}}"#);
    for (c, want) in [
        (
            c8,
            [
                Vec4::new(1.0, 0.0, 0.0, 1.0),
                Vec4::new(0.2, 0.0, 0.0, 1.0),
                Vec4::new(0.0, 0.0, 1.0, 1.0),
            ],
        ),
        (
            c16,
            [
                Vec4::new(1.0, 0.0, 0.0, (32768.0f64 / 65535.0) as f32),
                Vec4::new(0.0, 1.0, 0.0, 1.0),
                Vec4::new(0.0, 0.0, 1.0, 0.0),
            ],
        ),
        (cf, [Vec4::new(0.5, 0.25, 2.0, 1.0), Vec4::ZERO, Vec4::ONE]),
    ] {
        let a = ok(&d.json(&format!(
            r#""meshes":[{{"primitives":[{}]}}],{ONE_NODE}"#,
            prim(c)
        )));
        assert_eq!(
            a.face_colors.as_ref().unwrap()[0],
            Some(want),
            "accessor {c}"
        );
    }
    // Integer colors must be normalized.
    let raw = d.accessor(&format!(
        r#""bufferView":{v8},"componentType":5121,"count":4,"type":"VEC3""#
    ));
    let (at, k) = error(&d.json(&format!(
        r#""meshes":[{{"primitives":[{}]}}],{ONE_NODE}"#,
        prim(raw)
    )));
    assert_eq!(
        at.as_deref(),
        Some(format!("mesh 0 primitive 0 accessor {raw}").as_str())
    );
    assert!(
        matches!(&k, ImportErrorKind::BadAccessor(m) if m.contains("COLOR_0")),
        "{k}"
    );
}

#[test]
fn node_transforms_compose_in_the_scene_and_mirrors_keep_the_winding() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let i = d.indices(&[0, 1, 2]);
    let mesh = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}]"#
    );
    // Node 0: translate (10, 0, 0), scale 2, with child 1: the mesh, moved by a matrix (0, 0, 5).
    // Node 2: the mesh mirrored in x. Node 3 is in no scene.
    let nodes = r#""nodes":[
        {"translation":[10,0,0],"scale":[2,2,2],"children":[1]},
        {"mesh":0,"matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1]},
        {"mesh":0,"scale":[-1,1,1]},
        {"mesh":0,"translation":[100,0,0]}],
        "scenes":[{"nodes":[0,2]}],"scene":0"#;
    let a = ok(&d.json(&format!("{mesh},{nodes}")));
    assert_eq!(a.summary.parts, 2);
    assert_eq!(
        a.positions,
        [
            Vec3::new(10.0, 0.0, 10.0),
            Vec3::new(12.0, 0.0, 10.0),
            Vec3::new(12.0, 2.0, 10.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ]
    );
    // The mirrored triangle (0 1 2) is stored (0 2 1), as the spec says for a negative
    // determinant: both instances' triangles face +z, as the mesh's does.
    let n = |f: usize| {
        let t = a.faces[f].map(|v| a.positions[v as usize]);
        (t[1] - t[0]).cross(t[2] - t[0])
    };
    assert!(n(0).z > 0.0 && n(1).z > 0.0, "{} {}", n(0), n(1));
    // Vertex 3 of the mesh (only in the quad, not in the triangle) is not used: left out.
    assert_eq!(a.summary.unused_vertices, 2);
    // Without `scene`, every root node: 0, 2 and 3 (node 1 is 0's child).
    let roots = nodes.replace(r#","scene":0"#, "");
    let b = ok(&d.json(&format!("{mesh},{roots}")));
    assert_eq!(b.summary.parts, 3);
    assert!(b.summary.notes.is_empty(), "{:?}", b.summary.notes);
    // With `scene`, node 3's mesh is instanced elsewhere; a mesh in no node at all is noted.
    let two = mesh.replace("]}]", "]},{\"primitives\":[]}]");
    let c = ok(&d.json(&format!("{two},{nodes}")));
    assert!(
        c.summary
            .notes
            .iter()
            .any(|n| n.contains("1 meshes are in no node")),
        "{:?}",
        c.summary.notes
    );
}

#[test]
fn bad_node_hierarchies_and_transforms_are_errors_naming_the_node() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let mesh = format!(r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}}}}]}}]"#);
    for (nodes, node, what) in [
        (
            r#""nodes":[{"children":[1]},{"children":[0],"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0"#,
            "node 0",
            "reached twice",
        ),
        (
            r#""nodes":[{"children":[1]},{"mesh":0}],"scenes":[{"nodes":[0,1]}],"scene":0"#,
            "node 1",
            "reached twice",
        ),
        (
            r#""nodes":[{"mesh":0,"rotation":[0,0,0,0]}],"scenes":[{"nodes":[0]}],"scene":0"#,
            "node 0",
            "not a rotation",
        ),
        (
            r#""nodes":[{"mesh":0,"translation":[1e39,0,0]}],"scenes":[{"nodes":[0]}],"scene":0"#,
            "node 0",
            "not finite",
        ),
    ] {
        let (at, k) = error(&d.json(&format!("{mesh},{nodes}")));
        assert_eq!(at.as_deref(), Some(node), "{nodes}: {k}");
        assert!(
            matches!(&k, ImportErrorKind::BadNode(m) if m.contains(what)),
            "{nodes}: {k}"
        );
    }
    // Transforms that take a finite position past f32: 3e38 times 2 (composed in f64).
    let (at, k) = error(&d.json(&format!(
        r#"{mesh},"nodes":[{{"scale":[3e38,3e38,3e38],"children":[1]}},{{"mesh":0,"scale":[2,2,2]}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
    )));
    assert_eq!(
        at.as_deref(),
        Some("mesh 0 primitive 0 accessor 0 (node 1)")
    );
    assert!(
        matches!(
            k,
            ImportErrorKind::OutOfRange {
                vertex: 1,
                axis: 'x',
                ..
            }
        ),
        "{k}"
    );
}

/// A PNG of `w x h` texels, each `(x, y, 0, 255)`.
fn png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba([x as u8, y as u8, 0, 255]));
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

#[test]
fn materials_textures_samplers_and_the_texture_transform() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let uv0 = d.floats(&[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0], 2);
    let uv1 = d.floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.5, 0.5], 2);
    let i = d.indices(&[0, 1, 2, 0, 2, 3]);
    let image_view = d.view(&png(3, 2), "");
    let prim = |m: usize| {
        format!(
            r#"{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{uv0},"TEXCOORD_1":{uv1}}},"indices":{i},"material":{m}}}"#
        )
    };
    // Material 0: a factor, a texture from a buffer view with clamp / mirror, and a transform
    // (offset (0.5, 0), rotation pi/2, scale (2, 1), texCoord 1). Material 1: a data-URI
    // image on set 0. Material 2: an image that is not there.
    let rest = format!(
        r#""meshes":[{{"primitives":[{},{},{}]}}],{ONE_NODE},
        "extensionsUsed":["KHR_texture_transform"],
        "materials":[
          {{"name":"m0","pbrMetallicRoughness":{{"baseColorFactor":[0.5,0.25,1,0.5],
            "baseColorTexture":{{"index":0,"extensions":{{"KHR_texture_transform":
              {{"offset":[0.5,0],"rotation":1.5707963267948966,"scale":[2,1],"texCoord":1}}}}}}}}}},
          {{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":1}}}}}},
          {{"pbrMetallicRoughness":{{"baseColorFactor":[0,1,0,1],"baseColorTexture":{{"index":2}}}}}}],
        "textures":[{{"source":0,"sampler":0}},{{"source":1}},{{"source":2}}],
        "samplers":[{{"wrapS":33071,"wrapT":33648}}],
        "images":[{{"bufferView":{image_view},"mimeType":"image/png"}},
                  {{"uri":"data:image/png;base64,{}"}},{{"uri":"missing.png"}}]"#,
        prim(0),
        prim(1),
        prim(2),
        b64(&png(1, 1)),
    );
    let a = ok(&d.json(&rest));
    assert_eq!(a.materials.len(), 3);
    let m0 = &a.materials[0];
    assert_eq!(m0.name, "m0");
    assert_eq!(m0.base_color, Vec4::new(0.5, 0.25, 1.0, 0.5));
    let t = m0.base_color_texture.unwrap();
    assert_eq!(t.wrap, [Wrap::ClampToEdge, Wrap::MirroredRepeat]);
    let img = &a.images[t.image as usize];
    assert_eq!(
        (img.width, img.height, img.name.as_str()),
        (3, 2, "<embedded 0>")
    );
    // Top row first: texel (x, y) is (x, y, 0, 255).
    assert_eq!(img.texels[4], [1, 1, 0, 255]);
    // Set 1 transformed: u' = 0.5 + c 2 u + s v, v' = -s 2 u + c v with c = cos, s = sin of
    // pi/2 (glTF issue 1563's sign): (1, 0) -> (0.5, -2), (0, 1) -> (1.5, 0).
    let uv = a.face_uvs.as_ref().unwrap()[0].unwrap();
    let near = |a: Vec2, b: Vec2| (a - b).abs().max_element() <= 4.0 * f32::EPSILON;
    assert!(near(uv[0], Vec2::new(0.5, 0.0)), "{uv:?}");
    assert!(near(uv[1], Vec2::new(0.5, -2.0)), "{uv:?}");
    assert!(near(uv[2], Vec2::new(1.5, 0.0)), "{uv:?}");
    // Material 1 reads set 0, untransformed.
    assert_eq!(
        a.face_uvs.as_ref().unwrap()[2].unwrap(),
        [Vec2::ZERO, Vec2::X, Vec2::ONE]
    );
    let t1 = a.materials[1].base_color_texture.unwrap();
    assert_eq!(t1.wrap, [Wrap::Repeat; 2]);
    assert_eq!(a.images[t1.image as usize].width, 1);
    // The missing image: a note, and the material keeps its factor.
    assert!(a.materials[2].base_color_texture.is_none());
    assert_eq!(a.materials[2].base_color, Vec4::new(0.0, 1.0, 0.0, 1.0));
    assert!(
        a.summary
            .notes
            .iter()
            .any(|n| n.contains("missing.png") && n.contains("base color factor")),
        "{:?}",
        a.summary.notes
    );
    assert_eq!(
        a.face_material,
        [Some(0), Some(0), Some(1), Some(1), Some(2), Some(2)]
    );
}

#[test]
fn sparse_accessors_and_accessors_without_a_view() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let si = d.view(&u16s(&[2]), "");
    let sv = d.view(&f32s(&[5.0, 5.0, 5.0]), "");
    let sparse = format!(
        r#""sparse":{{"count":1,"indices":{{"bufferView":{si},"componentType":5123}},"values":{{"bufferView":{sv}}}}}"#
    );
    let base = d.accessors[p].trim_end_matches('}').to_string();
    let with_sparse = d.accessor(&format!("{},{sparse}", &base[1..]));
    // No view: zeros, then the sparse values.
    let zeros = d.accessor(&format!(
        r#""componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[5,5,5],{sparse}"#
    ));
    let i = d.indices(&[0, 1, 2, 0, 2, 3]);
    let mesh = |acc: usize| {
        format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{acc}}},"indices":{i}}}]}}],{ONE_NODE}"#
        )
    };
    let a = ok(&d.json(&mesh(with_sparse)));
    assert_eq!(a.positions[2], Vec3::splat(5.0));
    assert_eq!(a.positions[3], Vec3::Y);
    // Zeros everywhere but vertex 2: the triangles (0 1 2) and (0 2 3) repeat vertex 0.
    let (_, k) = error(&d.json(&mesh(zeros)));
    assert_eq!(k, ImportErrorKind::AllDegenerate { faces: 2 });
    // A sparse index past the count.
    let far = d.view(&u16s(&[9]), "");
    let bad = d.accessor(&format!(
        r#"{},"sparse":{{"count":1,"indices":{{"bufferView":{far},"componentType":5123}},"values":{{"bufferView":{sv}}}}}"#,
        &base[1..]
    ));
    let (at, k) = error(&d.json(&mesh(bad)));
    assert_eq!(
        at.as_deref(),
        Some(format!("mesh 0 primitive 0 accessor {bad}").as_str())
    );
    assert!(
        matches!(&k, ImportErrorKind::BadAccessor(m) if m.contains("sparse index 9")),
        "{k}"
    );
}

#[test]
fn malformed_accessors_and_buffers_are_errors_naming_them() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let pv = 0;
    let i = d.indices(&[0, 1, 2]);
    let one = |acc: &str| {
        format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{{acc}}},"indices":{i}}}]}}],{ONE_NODE}"#
        )
    };
    let minmax = r#""min":[0,0,0],"max":[1,1,1]"#;
    let short = d.accessor(&format!(
        r#""bufferView":{pv},"byteOffset":4,"componentType":5126,"count":4,"type":"VEC3",{minmax}"#
    ));
    let narrow_view = d.view(&f32s(&QUAD.concat()), r#","byteStride":4"#);
    let narrow = d.accessor(&format!(
        r#""bufferView":{narrow_view},"componentType":5126,"count":4,"type":"VEC3",{minmax}"#
    ));
    let flat = d.floats(&[0.0; 8], 2);
    let uv3 = d.floats(&[0.0; 6], 2);
    let float_indices = d.floats(&[0.0, 1.0, 2.0], 1);
    for (attrs, indices, what) in [
        (
            format!(r#""POSITION":{short}"#),
            i,
            "need 52 bytes, but the buffer view has 48",
        ),
        (
            format!(r#""POSITION":{narrow}"#),
            i,
            "byteStride 4 is below the element size 12",
        ),
        (
            format!(r#""POSITION":{flat}"#),
            i,
            "POSITION: Vec2 elements, expected VEC3",
        ),
        (
            format!(r#""POSITION":{p},"TEXCOORD_0":{uv3}"#),
            i,
            "TEXCOORD_0 has 3 elements but POSITION has 4",
        ),
        (
            format!(r#""POSITION":{p}"#),
            float_indices,
            "indices: Scalar of F32",
        ),
    ] {
        let text = d.json(&one(&attrs).replace(
            &format!(r#""indices":{i}"#),
            &format!(r#""indices":{indices}"#),
        ));
        let (at, k) = error(&text);
        assert!(
            at.as_deref()
                .unwrap()
                .starts_with("mesh 0 primitive 0 accessor "),
            "{at:?}"
        );
        assert!(
            matches!(&k, ImportErrorKind::BadAccessor(m) if m.contains(what)),
            "{what}: {k}"
        );
    }
    // A view past its buffer's byteLength.
    let mut e = Doc::default();
    e.positions(&QUAD);
    e.views[0] = e.views[0].replace(r#""byteLength":48"#, r#""byteLength":52"#);
    let (at, k) =
        error(&e.json(&one(r#""POSITION":0"#).replace(&format!(r#","indices":{i}"#), "")));
    assert_eq!(at.as_deref(), Some("buffer view 0"));
    assert!(
        matches!(&k, ImportErrorKind::BadAccessor(m) if m.contains("past the 48 bytes")),
        "{k}"
    );
    // A buffer shorter than its byteLength; a buffer file that is not there.
    let text = e
        .json(&one(r#""POSITION":0"#).replace(&format!(r#","indices":{i}"#), ""))
        .replace(r#""byteLength":48,"uri""#, r#""byteLength":60,"uri""#);
    let (at, k) = error(&text);
    assert_eq!(at.as_deref(), Some("buffer 0"));
    assert!(
        matches!(&k, ImportErrorKind::Resource { reason, .. } if reason.contains("48 bytes, shorter than its byteLength 60")),
        "{k}"
    );
    let external = text.replace(
        &format!("data:application/octet-stream;base64,{}", b64(&e.bin)),
        "box.bin",
    );
    let (_, k) = error(&external);
    assert!(
        matches!(&k, ImportErrorKind::Resource { what, reason } if what.contains("box.bin") && reason.contains("without a folder")),
        "{k}"
    );
}

#[test]
fn required_extensions_schema_and_glb_framing() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let i = d.indices(&[0, 1, 2]);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}],{ONE_NODE}"#
    );
    let (_, k) = error(&d.json(&format!(
        r#"{rest},"extensionsRequired":["EXT_meshopt_compression"]"#
    )));
    assert_eq!(
        k,
        ImportErrorKind::UnsupportedExtension("EXT_meshopt_compression".into())
    );
    ok(&d.json(&format!(
        r#"{rest},"extensionsRequired":["KHR_texture_transform"],"extensionsUsed":["KHR_texture_transform"]"#
    )));
    let noted = ok(&d.json(&format!(
        r#"{rest},"extensionsUsed":["KHR_materials_sheen"]"#
    )));
    assert!(
        noted.summary.notes[0].contains("KHR_materials_sheen"),
        "{:?}",
        noted.summary.notes
    );
    // POSITION without min/max (required by the spec, often omitted): imported, with a note.
    let mut m = Doc::default();
    m.positions(&QUAD);
    m.accessors[0] = m.accessors[0]
        .split(r#","min""#)
        .next()
        .unwrap()
        .to_string()
        + "}";
    m.indices(&[0, 1, 2]);
    let a = ok(&m.json(&format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],{ONE_NODE}"#
    )));
    assert!(
        a.summary.notes[0].contains("1 POSITION attributes lack"),
        "{:?}",
        a.summary.notes
    );
    // Schema errors name the problem.
    let (_, k) = error(&d.json(&rest.replace(r#""scene":0"#, r#""scene":3"#)));
    assert!(
        matches!(&k, ImportErrorKind::Gltf(m) if m.contains("scene")),
        "{k}"
    );
    let (_, k) = error("{not json");
    assert!(matches!(k, ImportErrorKind::Gltf(_)));
    // The same document as GLB, its buffer in the BIN chunk.
    let glb = d.glb(&rest);
    let a = gltf::parse("t.glb", &glb, None, &ImportOptions::default()).unwrap();
    assert_eq!(a.positions, ok(&d.json(&rest)).positions);
    // Truncated, or a header that claims fewer bytes than itself.
    for bytes in [glb[..30].to_vec(), glb[..10].to_vec(), {
        let mut b = glb.clone();
        b[8..12].copy_from_slice(&4u32.to_le_bytes());
        b
    }] {
        let e = gltf::parse("t.glb", &bytes, None, &ImportOptions::default()).unwrap_err();
        assert!(matches!(e.kind, ImportErrorKind::Gltf(_)), "{e}");
    }
    // `.glb` dispatches to the same importer.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("import_gltf");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("Quad.GLB"), &glb).unwrap();
    let b = import::load(&dir.join("Quad.GLB"), &ImportOptions::default()).unwrap();
    assert_eq!(b.positions, a.positions);
}

/// gltf 1.4.1 computes a GLB's content length as `header.length - 12` unchecked: in a debug
/// build a header that claims fewer than 12 bytes panics (overflow) inside
/// `Gltf::from_slice`. The importer checks the header first (above: a typed error). If this
/// test fails, upstream has fixed it and the check may go.
#[test]
#[cfg(debug_assertions)]
fn upstream_gltf_panics_on_a_short_glb_header_length() {
    let mut d = Doc::default();
    d.positions(&QUAD);
    let mut glb = d.glb(r#""meshes":[]"#);
    glb[8..12].copy_from_slice(&4u32.to_le_bytes());
    let panicked = std::panic::catch_unwind(|| {
        let _ = ::gltf::Gltf::from_slice(&glb);
    })
    .is_err();
    assert!(
        panicked,
        "gltf::Gltf::from_slice no longer panics on a GLB length below 12"
    );
}

/// `gltf::import` decodes a relative URI with `urlencoding::decode(uri).unwrap()`: a
/// percent-encoding that is not UTF-8 panics (in any build). The importer decodes URIs itself
/// and gives a typed error. If this test fails, upstream has fixed it.
#[test]
fn upstream_gltf_import_panics_on_a_percent_encoding_that_is_not_utf8() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let text = d
        .json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}}}}]}}],{ONE_NODE}"#
        ))
        .replace(
            &format!("data:application/octet-stream;base64,{}", b64(&d.bin)),
            "%FF.bin",
        );
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("import_gltf");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("percent.gltf");
    std::fs::write(&path, &text).unwrap();
    let panicked = std::panic::catch_unwind(|| {
        let _ = ::gltf::import(&path);
    })
    .is_err();
    assert!(panicked, "gltf::import no longer panics on %FF");
    let e = import::load(&path, &ImportOptions::default()).unwrap_err();
    assert_eq!(e.location.as_deref(), Some("buffer 0"));
    assert!(
        matches!(&e.kind, ImportErrorKind::Resource { reason, .. } if reason.contains("not UTF-8")),
        "{e}"
    );
}

/// A small valid document (with a texture) and its GLB, for the mutation test.
fn seed() -> (String, Vec<u8>) {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let uv = d.floats(&[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0], 2);
    let i = d.indices(&[0, 1, 2, 0, 2, 3]);
    let img = d.view(&png(2, 2), "");
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{uv}}},"indices":{i},"material":0,"mode":4}}]}}],
        "nodes":[{{"children":[1]}},{{"mesh":0,"scale":[1,2,3]}}],"scenes":[{{"nodes":[0]}}],"scene":0,
        "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
        "textures":[{{"source":0}}],"images":[{{"bufferView":{img},"mimeType":"image/png"}}]"#
    );
    (d.json(&rest), d.glb(&rest))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(384))]

    /// Byte edits of a valid glTF and GLB: each parses (keeping the contract) or gives a
    /// typed error; none panics.
    #[test]
    fn mutated_files_never_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
        binary in any::<bool>(),
    ) {
        let (text, glb) = seed();
        let mut bytes = if binary { glb } else { text.into_bytes() };
        for (at, b) in edits {
            let n = at.index(bytes.len());
            bytes[n] = b;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len()));
        }
        match gltf::parse("fuzz.gltf", &bytes, None, &ImportOptions::default()) {
            Ok(a) => check_contract(&a),
            Err(e) => prop_assert_eq!(e.file, "fuzz.gltf"),
        }
    }

    /// Digits in the JSON changed: indices, counts, offsets and strides take wild values.
    #[test]
    fn mutated_numbers_never_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0u8..10), 1..5),
    ) {
        let (text, _) = seed();
        let mut bytes = text.into_bytes();
        let digits: Vec<usize> = bytes
            .iter()
            .enumerate()
            .filter(|(_, b)| b.is_ascii_digit())
            .map(|(n, _)| n)
            .collect();
        for (at, d) in edits {
            bytes[digits[at.index(digits.len())]] = b'0' + d;
        }
        match gltf::parse("fuzz.gltf", &bytes, None, &ImportOptions::default()) {
            Ok(a) => check_contract(&a),
            Err(e) => prop_assert_eq!(e.file, "fuzz.gltf"),
        }
    }
}

/// The two panics of gltf 1.4.1 the mutation tests found, as plain cases: gltf-json's
/// validation reads a POSITION accessor before checking its index, and `Image::source` unwraps
/// a `uri` that validation does not require. Both are a typed error or a note here.
#[test]
fn a_position_index_past_the_accessors_and_an_image_without_a_source() {
    let mut d = Doc::default();
    let p = d.positions(&QUAD);
    let i = d.indices(&[0, 1, 2]);
    let (at, k) = error(&d.json(&format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":7}},"indices":{i}}}]}}],{ONE_NODE}"#
    )));
    assert_eq!(at, None);
    assert!(
        matches!(&k, ImportErrorKind::Gltf(m) if m.contains(r#"meshes[0].primitives[0].attributes["POSITION"]: accessor 7 of 2"#)),
        "{k}"
    );
    let a = ok(&d.json(&format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i},"material":0}}]}}],{ONE_NODE},
        "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
        "textures":[{{"source":0}}],"images":[{{"name":"nothing"}}]"#
    )));
    assert!(a.materials[0].base_color_texture.is_none());
    assert!(
        a.summary
            .notes
            .iter()
            .any(|n| n.contains("neither a uri nor a bufferView")),
        "{:?}",
        a.summary.notes
    );
}
