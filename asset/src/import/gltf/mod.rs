//! glTF 2.0 import: `.gltf` (JSON, with external or `data:` URI buffers) and `.glb`.
//!
//! # What is read
//! - **Scene.** The default scene (`scene`), or, when the file names none, every root node
//!   (a node that is no node's child). Nodes are walked from there with their transforms
//!   composed in `f64` (`matrix`, or `translation * rotation * scale` with the quaternion
//!   normalised); a mesh is imported once per node that instances it. A node reached twice
//!   (a cycle, or a node with two parents) is an error, as is a transform that is not finite.
//!   A node with a negative-determinant transform has its triangles' winding reversed (as the
//!   spec says), so front faces stay front faces.
//! - **Primitives.** `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` become triangles
//!   (strips and fans counted in [`ImportSummary::primitives_converted`]); `POINTS` and the
//!   `LINES` modes are dropped and counted. Without `indices`, vertices are used in order.
//!   Every index is checked against the primitive's vertex count
//!   ([`ImportErrorKind::VertexIndexOutOfRange`], naming mesh, primitive, accessor and index).
//!   A primitive without `POSITION` is skipped with a note.
//! - **Attributes.** `POSITION` (finite, after the transform within `f32`); the `TEXCOORD_n`
//!   set the material's base color texture uses (`TEXCOORD_0` without a texture), with
//!   `KHR_texture_transform` applied; `COLOR_0` (floats or normalized unsigned bytes or shorts,
//!   RGB or RGBA, linear as the spec defines it; RGB gets alpha 1). `NORMAL` is counted, not
//!   read. Morph targets and skins are not applied (the base shape and bind pose are imported,
//!   with a note).
//! - **Materials.** `pbrMetallicRoughness.baseColorFactor` (linear RGBA) and
//!   `baseColorTexture`, its image decoded (PNG or JPEG, from a file, a `data:` URI or a buffer
//!   view) and its sampler's wrap modes. An image that is not there or cannot be decoded is a
//!   note; its material keeps its factor. An image whose header declares more texels than
//!   [`ImportOptions::max_image_texels`](crate::ImportOptions::max_image_texels) is an error.
//! - **Files.** Buffer and image URIs are percent-decoded, then read through the
//!   [file-access policy](super::access): a URI with a scheme (`file:`, `http:`), an absolute
//!   path, one that resolves outside the glTF's folder, or anything but a regular file is an
//!   [`ImportErrorKind::Access`] error. A GLB's header length must equal the file's and its
//!   chunks fill it exactly; a file that declares glTF 1.0 is
//!   [`ImportErrorKind::GltfVersion`].
//!
//! `KHR_texture_transform` follows the ratified extension with the rotation's sign as
//! implementations and the sample model use it (glTF issue 1563: the listing's matrix rotates
//! the other way in glTF's `v`-down space): `u' = ox + c sx u + s sy v`,
//! `v' = oy - s sx u + c sy v` with `c, s` the cosine and sine of the rotation.
//!
//! Then the [weld]: glTF repeats a position once per primitive and once per
//! distinct attribute tuple (every UV or normal seam); equal positions are one vertex again.
//!
//! # Errors and robustness
//! The file is parsed and validated by the `gltf` crate (`Gltf::from_slice_without_validation`,
//! then its validation, relaxed only for `POSITION` accessors without `min`/`max`, which many
//! exporters omit and nothing here reads), after a check of the GLB header's length (gltf 1.4.1 computes
//! `length - 12` unchecked, which overflows for a header that claims less than 12 bytes).
//! A required extension other than `KHR_texture_transform` is
//! [`ImportErrorKind::UnsupportedExtension`]. Buffers, accessors, images and URIs are then read
//! by this module, not by `gltf::import`, the crate's accessor reader or `Image::source`, which
//! panic on some malformed input (see below); every offset, stride, count and
//! index is checked. The panics found in gltf 1.4.1 / gltf-json 1.4.1, each avoided by a check
//! here and shown by a test in `tests/import_gltf.rs` (the last two found by its mutation
//! tests): a GLB header length below 12 (overflow), a relative URI whose percent-encoding is
//! not UTF-8 (`unwrap`), a `POSITION` index past the accessors (validation indexes before it
//! checks), an image with neither `uri` nor `bufferView` (`unwrap`). Nothing is wrapped in
//! `catch_unwind`.

mod accessor;
mod uri;

use std::collections::HashMap;
use std::path::Path;

use super::access::{Files, read_start};
use super::texture::DecodeError;

use glam::{DMat4, DQuat, DVec3, Vec2, Vec4};
use gltf::Document;
use gltf::mesh::{Mode, Semantic};
use gltf::scene::Transform;
use gltf::texture::WrappingMode;

use self::accessor::{Buffers, Storage};
use super::{ImportError, ImportErrorKind, folder_of, push, texture, weld};
use crate::{Asset, ImportOptions, ImportSummary, Material, TextureRef, Wrap};

/// The extensions this importer interprets (others in `extensionsRequired` are an error).
const INTERPRETED: &[&str] = &["KHR_texture_transform"];

/// Reads and imports the glTF or GLB file at `path` (external buffers and images relative to
/// its folder): errors as [`parse`], and [`ImportErrorKind::Read`] when the file cannot be
/// read, [`ImportErrorKind::Limit`] when it is larger than the limit (checked before reading).
pub fn load(path: &Path, options: &ImportOptions) -> Result<Asset, ImportError> {
    let file = path.display().to_string();
    let bytes = read_start(path, "glTF file", &options.limits)
        .map_err(|kind| ImportError::new(file.clone(), None, kind))?;
    parse(&file, &bytes, Some(folder_of(path)), options)
}

/// The `gltf` crate's error as a message (validation errors listed, at most 8).
fn gltf_message(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Validation(errors) => {
            let mut parts: Vec<String> = errors
                .iter()
                .take(8)
                .map(|(path, error)| format!("{path}: {error}"))
                .collect();
            if errors.len() > 8 {
                parts.push(format!("and {} more", errors.len() - 8));
            }
            parts.join("; ")
        }
        e => e.to_string(),
    }
}

/// Checks a GLB's framing before the `gltf` crate reads it (gltf 1.4.1 computes
/// `length - 12` unchecked, which overflows for a header that claims fewer than 12 bytes, and
/// ignores a header length that disagrees with the chunks): the 12-byte header, version 2, the
/// header's `length` equal to the bytes given, and the chunks (an 8-byte header each, the first
/// `JSON`) filling exactly that length. Bytes that do not start with `glTF` are not a GLB and
/// pass.
fn check_glb_header(bytes: &[u8]) -> Result<(), ImportErrorKind> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let bad = |m: String| Err(ImportErrorKind::Gltf(m));
    let Some(header) = bytes.get(..12) else {
        return bad(format!(
            "a GLB of {} bytes, shorter than its 12-byte header",
            bytes.len()
        ));
    };
    let word = |b: &[u8], at: usize| u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
    let version = word(header, 4);
    if version != 2 {
        return Err(ImportErrorKind::GltfVersion(format!("{version} (binary)")));
    }
    let length = word(header, 8);
    if length < 12 {
        return bad(format!(
            "the GLB header claims {length} bytes, fewer than the 12-byte header"
        ));
    }
    if u64::from(length) != bytes.len() as u64 {
        return bad(format!(
            "the GLB header claims {length} bytes, but the file has {}",
            bytes.len()
        ));
    }
    let mut at = 12usize;
    let mut chunk = 0;
    while at < bytes.len() {
        let Some(head) = bytes.get(at..at + 8) else {
            return bad(format!(
                "chunk {chunk} at byte {at}: {} bytes left, fewer than a chunk header",
                bytes.len() - at
            ));
        };
        let (len, kind) = (word(head, 0) as usize, word(head, 4));
        if chunk == 0 && kind != 0x4E4F_534A {
            return bad(format!(
                "the first chunk is of type {kind:#010x}, not JSON (0x4e4f534a)"
            ));
        }
        let Some(end) = (at + 8).checked_add(len).filter(|&e| e <= bytes.len()) else {
            return bad(format!(
                "chunk {chunk} at byte {at} claims {len} bytes, past the {} bytes of the file",
                bytes.len()
            ));
        };
        at = end;
        chunk += 1;
    }
    if chunk == 0 {
        return bad("a GLB without a JSON chunk".into());
    }
    Ok(())
}

/// The JSON of a glTF file: the whole of a `.gltf`, the first chunk of a GLB (whose framing
/// [`check_glb_header`] has checked).
fn json_text(bytes: &[u8]) -> &[u8] {
    if !bytes.starts_with(b"glTF") || bytes.len() < 20 {
        return bytes;
    }
    let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    bytes.get(20..20 + len).unwrap_or_default()
}

/// The first integer past `u32::MAX` where the `gltf` crate reads a `u32`: its `Index` (every
/// reference to a buffer, view, accessor, node, ...) and its enums take `value as u32`
/// (gltf-json 1.4.1, `root.rs`), so that `"bufferView": 4294967296` would silently be view 0.
/// Only `byteOffset`, `byteLength` and `count` are 64-bit in the schema; `extras` are the
/// application's own and not read.
fn truncated_integer(v: &serde_json::Value, path: &mut String) -> Option<String> {
    use serde_json::Value;
    match v {
        Value::Number(n) => n
            .as_u64()
            .filter(|&x| x > u64::from(u32::MAX))
            .map(|x| format!("{path}: {x} does not fit the 32 bits glTF indices and enums have")),
        Value::Array(items) => items.iter().enumerate().find_map(|(i, item)| {
            let len = path.len();
            path.push_str(&format!("[{i}]"));
            let found = truncated_integer(item, path);
            path.truncate(len);
            found
        }),
        Value::Object(fields) => fields.iter().find_map(|(key, item)| {
            if matches!(
                key.as_str(),
                "byteOffset" | "byteLength" | "count" | "extras"
            ) {
                return None;
            }
            let len = path.len();
            path.push('.');
            path.push_str(key);
            let found = truncated_integer(item, path);
            path.truncate(len);
            found
        }),
        _ => None,
    }
}

/// Checks what the `gltf` crate would read wrongly rather than refuse: integers it truncates
/// to 32 bits ([`truncated_integer`]). JSON that does not parse passes (the `gltf` crate
/// names its syntax error).
fn check_integers(bytes: &[u8]) -> Result<(), ImportErrorKind> {
    let Ok(json) = serde_json::from_slice::<serde_json::Value>(json_text(bytes)) else {
        return Ok(());
    };
    match truncated_integer(&json, &mut String::new()) {
        Some(m) => Err(ImportErrorKind::Gltf(m.trim_start_matches('.').to_string())),
        None => Ok(()),
    }
}

/// The version a glTF JSON document that the `gltf` crate refused declares, when it is not
/// 2.x (glTF 1.0 files fail its schema with a serde message that does not say why).
fn declared_version(bytes: &[u8]) -> Option<String> {
    let json: serde_json::Value = serde_json::from_slice(json_text(bytes)).ok()?;
    let version = json.get("asset")?.get("version")?;
    let shown: String = match version {
        serde_json::Value::String(v) => v.chars().take(32).collect(),
        v => v.to_string().chars().take(32).collect(),
    };
    (!shown.starts_with("2.") && shown != "2").then_some(shown)
}

/// The validated document of `root`. The spec's requirement that a `POSITION` accessor has
/// `min` and `max` is relaxed (many exporters omit them; nothing here reads them): a file
/// whose only validation errors are such is imported, with a note.
fn validate(
    root: gltf::json::Root,
    file: &str,
    notes: &mut Vec<String>,
) -> Result<Document, ImportErrorKind> {
    use gltf::json::validation::{Checked, Error, Validate};
    // gltf-json 1.4.1's validation reads a primitive's POSITION accessor as
    // `root.accessors[index]` before checking the index (a panic for an index past the
    // accessors; `tests/import_gltf.rs` found it by mutating numbers): checked here first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let position = Checked::Valid(gltf::json::mesh::Semantic::Positions);
            let bad = prim.attributes.get(&position).map(|i| i.value());
            if let Some(index) = bad.filter(|&i| i >= root.accessors.len()) {
                return Err(ImportErrorKind::Gltf(format!(
                    "meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {index} of \
                     {}: Index out of bounds",
                    root.accessors.len()
                )));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(&root, gltf::json::Path::new, &mut |path, error| {
        errors.push((path(), error))
    });
    let tolerated = |(path, error): &(gltf::json::Path, Error)| {
        let p = path.as_str();
        *error == Error::Missing
            && p.contains(".attributes[\"POSITION\"]")
            && (p.ends_with(".min") || p.ends_with(".max"))
    };
    let (relaxed, fatal): (Vec<_>, Vec<_>) = errors.into_iter().partition(tolerated);
    if !fatal.is_empty() {
        return Err(ImportErrorKind::Gltf(gltf_message(
            &gltf::Error::Validation(fatal),
        )));
    }
    let mut attributes: Vec<&str> = relaxed
        .iter()
        .map(|(p, _)| p.as_str().trim_end_matches(".min").trim_end_matches(".max"))
        .collect();
    attributes.dedup();
    if !attributes.is_empty() {
        notes.push(format!(
            "{file}: {} POSITION attributes lack the accessor min and max the spec requires \
             (not needed here)",
            attributes.len()
        ));
    }
    Ok(Document::from_json_without_validation(root))
}

/// Checks, before any primitive is read, that the triangles and positions of every mesh
/// instance together fit `limits` (12 bytes a triangle, 12 a position: the asset's own
/// arrays). A mesh is stored once in the file but imported once per node that instances it,
/// so a small file can declare far more than it holds; this refuses it from the accessor
/// counts alone, instead of growing the arrays to the limit first. Counts are upper bounds
/// (a strip's or fan's triangles counted as its vertices).
fn check_instanced_size(
    doc: &Document,
    instances: &[Instance],
    described: u64,
    limits: &meshcolors::Limits,
) -> Result<(), ImportErrorKind> {
    let held = |a: gltf::Accessor<'_>| held(&a, described);
    let (mut triangles, mut positions) = (0u64, 0u64);
    for inst in instances {
        let Some(mesh) = doc.meshes().nth(inst.mesh) else {
            continue;
        };
        for prim in mesh.primitives() {
            let vertices = prim.get(&Semantic::Positions).map_or(0, held);
            let corners = prim.indices().map_or(vertices, held);
            let t = match prim.mode() {
                Mode::Triangles => corners / 3,
                Mode::TriangleStrip | Mode::TriangleFan => corners,
                _ => 0,
            };
            triangles = triangles.saturating_add(t);
            positions = positions.saturating_add(vertices);
        }
    }
    limits
        .check("glTF triangles of every mesh instance", triangles, 12)
        .and_then(|()| limits.check("glTF positions of every mesh instance", positions, 12))
        .map_err(ImportErrorKind::Limit)
}

/// The count of accessor `a` when its buffer view can hold that many elements (without a
/// view: when it is at most `described`, the file's bytes), else 0: the accessor reader
/// refuses it, naming the accessor, a better error than a size limit.
fn held(a: &gltf::Accessor<'_>, described: u64) -> u64 {
    let count = a.count() as u64;
    let Some(view) = a.view() else {
        return if count <= described { count } else { 0 };
    };
    let element = (a.size() as u64).max(1);
    let stride = view.stride().map_or(element, |s| s as u64).max(1);
    let room = (view.length() as u64).saturating_sub(a.offset() as u64);
    let fits = count == 0 || room >= element && (room - element) / stride >= count - 1;
    if fits { count } else { 0 }
}

/// A mesh instance: the node, its mesh and its world transform.
struct Instance {
    node: usize,
    mesh: usize,
    world: DMat4,
}

/// The mesh instances of the default scene (or of every root node), in depth-first order.
fn instances(
    doc: &Document,
    file: &str,
    notes: &mut Vec<String>,
) -> Result<Vec<Instance>, ImportError> {
    let roots: Vec<usize> = match doc.default_scene() {
        Some(scene) => scene.nodes().map(|n| n.index()).collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    child[c.index()] = true;
                }
            }
            (0..child.len()).filter(|&n| !child[n]).collect()
        }
    };
    let nodes: Vec<gltf::Node<'_>> = doc.nodes().collect();
    let mut visited = vec![false; nodes.len()];
    let mut out = Vec::new();
    // Depth first, children in order: a stack of (node, parent's world), pushed reversed.
    let mut stack: Vec<(usize, DMat4)> =
        roots.iter().rev().map(|&n| (n, DMat4::IDENTITY)).collect();
    let bad = |node: usize, reason: String| {
        ImportError::new(
            file,
            Some(format!("node {node}")),
            ImportErrorKind::BadNode(reason),
        )
    };
    while let Some((n, parent)) = stack.pop() {
        if visited[n] {
            return Err(bad(
                n,
                format!(
                    "node {n} is reached twice from the scene: the node hierarchy has a cycle \
                     or a node with two parents"
                ),
            ));
        }
        visited[n] = true;
        let node = &nodes[n];
        let local = match node.transform() {
            Transform::Matrix { matrix } => {
                DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
            }
            Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => {
                let q = DQuat::from_array(rotation.map(f64::from));
                let len = q.length();
                if !(len.is_finite() && len > 0.0) {
                    return Err(bad(
                        n,
                        format!("node {n}: rotation {rotation:?} is not a rotation"),
                    ));
                }
                DMat4::from_scale_rotation_translation(
                    DVec3::from_array(scale.map(f64::from)),
                    q / len,
                    DVec3::from_array(translation.map(f64::from)),
                )
            }
        };
        let world = parent * local;
        if !world.is_finite() {
            return Err(bad(n, format!("node {n}: the transform is not finite")));
        }
        if node.skin().is_some() {
            notes.push(format!(
                "{file}: node {n} is skinned: its mesh is imported in the bind pose"
            ));
        }
        if let Some(mesh) = node.mesh() {
            out.push(Instance {
                node: n,
                mesh: mesh.index(),
                world,
            });
        }
        for c in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((c.index(), world));
        }
    }
    Ok(out)
}

/// Applies `KHR_texture_transform` (see the [module docs](self)) to `uv`.
fn transform_uv(uv: Vec2, t: &gltf::texture::TextureTransform<'_>) -> Vec2 {
    let (s, c) = f64::from(t.rotation()).sin_cos();
    let [sx, sy] = t.scale().map(f64::from);
    let [ox, oy] = t.offset().map(f64::from);
    let (x, y) = (f64::from(uv.x) * sx, f64::from(uv.y) * sy);
    Vec2::new((ox + c * x + s * y) as f32, (oy - s * x + c * y) as f32)
}

fn wrap(mode: WrappingMode) -> Wrap {
    match mode {
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::Repeat => Wrap::Repeat,
    }
}

/// Builds the asset while the primitives are read.
struct Builder<'d> {
    doc: &'d Document,
    file: &'d str,
    files: &'d Files,
    max_image_texels: u64,
    buffers: Buffers<'d>,
    asset: Asset,
    /// Per-face UVs and colors, for every face (turned into `None` at the end if no face has
    /// them).
    uvs: Vec<Option<[Vec2; 3]>>,
    colors: Vec<Option<[Vec4; 3]>>,
    /// The asset material of each glTF material, once made.
    material_of: HashMap<usize, u32>,
    /// The asset image of each glTF image, once decoded (`None`: it failed).
    image_of: HashMap<usize, Option<u32>>,
}

impl Builder<'_> {
    fn limit(&self, location: Option<String>, e: meshcolors::Error) -> ImportError {
        ImportError::new(self.file, location, ImportErrorKind::Limit(e))
    }

    fn note(&mut self, line: String) {
        self.asset.summary.notes.push(line);
    }

    /// The asset image of glTF image `index`, decoded on first use; `None` (with a note) when
    /// it cannot be read or decoded.
    fn image(&mut self, index: usize, material: usize) -> Result<Option<u32>, ImportError> {
        if let Some(&i) = self.image_of.get(&index) {
            return Ok(i);
        }
        // Read from the JSON, not `Image::source`, which in gltf 1.4.1 unwraps a `uri` or a
        // `mimeType` that validation does not require (a panic for an image with neither).
        let json = &self.doc.as_json().images[index];
        let limits = *self.buffers.limits();
        let (name, bytes): (String, Result<Vec<u8>, String>) =
            match (json.buffer_view, json.uri.as_deref()) {
                (Some(view), _) => {
                    let view = self
                        .doc
                        .views()
                        .nth(view.value())
                        .expect("view indices come from the validated document");
                    (
                        format!("<embedded {index}>"),
                        self.buffers
                            .view(&view)
                            .map(<[u8]>::to_vec)
                            .map_err(|e| e.kind.to_string()),
                    )
                }
                (None, Some(u)) => match uri::parse(u) {
                    Ok(uri::Uri::Data(b)) => (format!("<embedded {index}>"), Ok(b)),
                    Ok(uri::Uri::Relative(path)) => (
                        path.clone(),
                        match self.files.folder() {
                            Some(base) => match self.files.read(&path, base, "image URI") {
                                Ok(read) => Ok(read.bytes),
                                Err(e @ ImportErrorKind::Read(_)) => Err(e.to_string()),
                                // A refusal or a limit is an error, not a note.
                                Err(kind) => {
                                    return Err(ImportError::new(
                                        self.file,
                                        Some(format!("image {index}")),
                                        kind,
                                    ));
                                }
                            },
                            None => Err("not read: the glTF was parsed without a folder".into()),
                        },
                    ),
                    Err(uri::Refused::Scheme(scheme)) => {
                        return Err(ImportError::new(
                            self.file,
                            Some(format!("image {index}")),
                            accessor::scheme_refused("image URI", u, scheme, self.files),
                        ));
                    }
                    Err(uri::Refused::Malformed(e)) => (u.chars().take(64).collect(), Err(e)),
                },
                (None, None) => (
                    format!("<image {index}>"),
                    Err("the image has neither a uri nor a bufferView".into()),
                ),
            };
        let decoded = bytes
            .map_err(DecodeError::Invalid)
            .and_then(|b| texture::decode(&b, name.clone(), self.max_image_texels, &limits));
        let result = match decoded {
            Ok(img) => {
                push(&mut self.asset.images, img, "glTF images", &limits)
                    .map_err(|e| self.limit(Some(format!("image {index}")), e))?;
                Some(self.asset.images.len() as u32 - 1)
            }
            Err(DecodeError::TooLarge(e)) => {
                return Err(self.limit(Some(format!("image {index} ({name})")), e));
            }
            Err(DecodeError::Invalid(e)) => {
                self.note(format!(
                    "{}:image {index} ({name}): {e}; material {material} uses its base color \
                     factor",
                    self.file
                ));
                None
            }
        };
        self.image_of.insert(index, result);
        Ok(result)
    }

    /// The asset material of glTF material `m` (`None`: the default material).
    fn material(&mut self, m: &gltf::Material<'_>) -> Result<Option<u32>, ImportError> {
        let Some(index) = m.index() else {
            return Ok(None);
        };
        if let Some(&a) = self.material_of.get(&index) {
            return Ok(Some(a));
        }
        let pbr = m.pbr_metallic_roughness();
        let factor = Vec4::from(pbr.base_color_factor());
        if !factor.is_finite() {
            return Err(ImportError::new(
                self.file,
                Some(format!("material {index}")),
                ImportErrorKind::Gltf(format!("baseColorFactor {factor} is not finite")),
            ));
        }
        let texture = match pbr.base_color_texture() {
            Some(info) => {
                let t = info.texture();
                let sampler = t.sampler();
                self.image(t.source().index(), index)?
                    .map(|image| TextureRef {
                        image,
                        wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
                    })
            }
            None => None,
        };
        let material = Material {
            name: m.name().unwrap_or_default().to_string(),
            base_color: factor,
            base_color_texture: texture,
        };
        let limits = *self.buffers.limits();
        push(
            &mut self.asset.materials,
            material,
            "glTF materials",
            &limits,
        )
        .map_err(|e| self.limit(Some(format!("material {index}")), e))?;
        let a = self.asset.materials.len() as u32 - 1;
        self.material_of.insert(index, a);
        Ok(Some(a))
    }

    /// Adds primitive `prim` of `inst`'s mesh.
    fn primitive(
        &mut self,
        inst: &Instance,
        prim: &gltf::Primitive<'_>,
    ) -> Result<(), ImportError> {
        let loc = format!("mesh {} primitive {}", inst.mesh, prim.index());
        let at = |a: &gltf::Accessor<'_>| format!("{loc} accessor {}", a.index());
        let vertices_of_mode = prim
            .indices()
            .or_else(|| prim.get(&Semantic::Positions))
            .map_or(0, |a| a.count());
        let s = &mut self.asset.summary;
        match prim.mode() {
            Mode::Points => {
                s.points_dropped += vertices_of_mode;
                return Ok(());
            }
            Mode::Lines => {
                s.lines_dropped += vertices_of_mode / 2;
                return Ok(());
            }
            Mode::LineStrip => {
                s.lines_dropped += vertices_of_mode.saturating_sub(1);
                return Ok(());
            }
            Mode::LineLoop => {
                s.lines_dropped += if vertices_of_mode >= 2 {
                    vertices_of_mode
                } else {
                    0
                };
                return Ok(());
            }
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
        }
        let Some(pos) = prim.get(&Semantic::Positions) else {
            self.note(format!(
                "{}:{loc}: no POSITION attribute: skipped",
                self.file
            ));
            return Ok(());
        };
        let limits = *self.buffers.limits();
        let (raw, _) = accessor::floats(
            &mut self.buffers,
            &pos,
            &at(&pos),
            "POSITION",
            &[3],
            Storage::Any,
        )?;
        let n = pos.count();
        let base = self.asset.positions.len();
        if base as u64 + n as u64 > u64::from(u32::MAX) {
            return Err(self.limit(
                Some(loc),
                meshcolors::Error::TooLarge {
                    what: "glTF vertex count",
                    size: base as u64 + n as u64,
                    limit: u64::from(u32::MAX),
                },
            ));
        }
        for (v, p) in raw.chunks_exact(3).enumerate() {
            for (c, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
                if !p[c].is_finite() {
                    return Err(ImportError::new(
                        self.file,
                        Some(at(&pos)),
                        ImportErrorKind::NonFinite {
                            vertex: v,
                            axis,
                            value: p[c].to_string(),
                        },
                    ));
                }
            }
            let world =
                inst.world
                    .transform_point3(DVec3::new(p[0].into(), p[1].into(), p[2].into()));
            let q = world.as_vec3();
            for (c, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
                if !q[c].is_finite() {
                    return Err(ImportError::new(
                        self.file,
                        Some(format!("{} (node {})", at(&pos), inst.node)),
                        ImportErrorKind::OutOfRange {
                            vertex: v,
                            axis,
                            value: world[c],
                        },
                    ));
                }
            }
            push(&mut self.asset.positions, q, "glTF positions", &limits)
                .map_err(|e| self.limit(Some(loc.clone()), e))?;
        }

        let indices: Vec<u32> = match prim.indices() {
            Some(acc) => {
                let idx = accessor::indices(&mut self.buffers, &acc, &at(&acc))?;
                if let Some((i, &bad)) = idx.iter().enumerate().find(|&(_, &x)| x as usize >= n) {
                    return Err(ImportError::new(
                        self.file,
                        Some(format!("{} index {i}", at(&acc))),
                        ImportErrorKind::VertexIndexOutOfRange {
                            index: u64::from(bad),
                            vertices: n,
                        },
                    ));
                }
                idx
            }
            // `n <= u32::MAX`, checked above.
            None => (0..n as u32).collect(),
        };
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        let k = indices.len();
        match prim.mode() {
            Mode::TriangleStrip => {
                self.asset.summary.primitives_converted += 1;
                for i in 0..k.saturating_sub(2) {
                    let (a, b, c) = (indices[i], indices[i + 1], indices[i + 2]);
                    let t = if i % 2 == 0 { [a, b, c] } else { [b, a, c] };
                    push(&mut triangles, t, "glTF triangles", &limits)
                        .map_err(|e| self.limit(Some(loc.clone()), e))?;
                }
            }
            Mode::TriangleFan => {
                self.asset.summary.primitives_converted += 1;
                for i in 1..k.saturating_sub(1) {
                    let t = [indices[i], indices[i + 1], indices[0]];
                    push(&mut triangles, t, "glTF triangles", &limits)
                        .map_err(|e| self.limit(Some(loc.clone()), e))?;
                }
            }
            _ => {
                if !k.is_multiple_of(3) {
                    self.note(format!(
                        "{}:{loc}: {} indices left over after the last whole triangle",
                        self.file,
                        k % 3
                    ));
                }
                for t in indices.chunks_exact(3) {
                    push(
                        &mut triangles,
                        [t[0], t[1], t[2]],
                        "glTF triangles",
                        &limits,
                    )
                    .map_err(|e| self.limit(Some(loc.clone()), e))?;
                }
            }
        }
        if triangles.is_empty() {
            return Ok(());
        }

        // The UV set: the base color texture's (or its transform's override), else set 0.
        let material = prim.material();
        let info = material.pbr_metallic_roughness().base_color_texture();
        let transform = info.as_ref().and_then(|i| i.texture_transform());
        let set = transform
            .as_ref()
            .and_then(|t| t.tex_coord())
            .or(info.as_ref().map(|i| i.tex_coord()))
            .unwrap_or(0);
        let uvs = match prim.get(&Semantic::TexCoords(set)) {
            Some(acc) => {
                let (v, _) = accessor::floats(
                    &mut self.buffers,
                    &acc,
                    &at(&acc),
                    &format!("TEXCOORD_{set}"),
                    &[2],
                    Storage::Any,
                )?;
                self.check_count(&acc, &at(&acc), n, &format!("TEXCOORD_{set}"))?;
                let mut uv: Vec<Vec2> = v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect();
                if let Some(t) = &transform {
                    uv.iter_mut().for_each(|x| *x = transform_uv(*x, t));
                }
                if let Some((e, _)) = uv.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return Err(ImportError::new(
                        self.file,
                        Some(format!("{} element {e}", at(&acc))),
                        ImportErrorKind::BadAccessor(format!(
                            "TEXCOORD_{set}: not finite (after KHR_texture_transform)"
                        )),
                    ));
                }
                Some(uv)
            }
            None => None,
        };
        let colors = match prim.get(&Semantic::Colors(0)) {
            Some(acc) => {
                let (v, dims) = accessor::floats(
                    &mut self.buffers,
                    &acc,
                    &at(&acc),
                    "COLOR_0",
                    &[3, 4],
                    Storage::FloatOrUnorm,
                )?;
                self.check_count(&acc, &at(&acc), n, "COLOR_0")?;
                let mut out = Vec::with_capacity(n);
                for (e, c) in v.chunks_exact(dims).enumerate() {
                    let rgba = Vec4::new(c[0], c[1], c[2], if dims == 4 { c[3] } else { 1.0 });
                    for (ch, axis) in ['r', 'g', 'b', 'a'].into_iter().enumerate() {
                        if !rgba[ch].is_finite() {
                            return Err(ImportError::new(
                                self.file,
                                Some(at(&acc)),
                                ImportErrorKind::NonFinite {
                                    vertex: e,
                                    axis,
                                    value: rgba[ch].to_string(),
                                },
                            ));
                        }
                    }
                    out.push(rgba);
                }
                Some(out)
            }
            None => None,
        };
        if let Some(normals) = prim.get(&Semantic::Normals) {
            self.asset.summary.normals += normals.count();
        }
        let targets = prim.morph_targets().len();
        if targets > 0 {
            self.note(format!(
                "{}:{loc}: {targets} morph targets not applied: the base shape is imported",
                self.file
            ));
        }
        let material = self.material(&material)?;
        // A mirroring transform turns the winding around; swap two corners to keep it.
        let flip = inst.world.determinant() < 0.0;
        for t in triangles {
            let t = if flip { [t[0], t[2], t[1]] } else { t };
            let face = t.map(|v| (base as u32) + v);
            push(&mut self.asset.faces, face, "glTF triangles", &limits)
                .map_err(|e| self.limit(Some(loc.clone()), e))?;
            let uv = uvs.as_ref().map(|u| t.map(|v| u[v as usize]));
            push(&mut self.uvs, uv, "glTF face texture coordinates", &limits)
                .map_err(|e| self.limit(Some(loc.clone()), e))?;
            let c = colors.as_ref().map(|c| t.map(|v| c[v as usize]));
            push(&mut self.colors, c, "glTF face colors", &limits)
                .map_err(|e| self.limit(Some(loc.clone()), e))?;
            push(
                &mut self.asset.face_material,
                material,
                "glTF face materials",
                &limits,
            )
            .map_err(|e| self.limit(Some(loc.clone()), e))?;
        }
        self.asset.summary.parts += 1;
        Ok(())
    }

    /// An attribute's count must be the positions'.
    fn check_count(
        &self,
        acc: &gltf::Accessor<'_>,
        location: &str,
        n: usize,
        what: &str,
    ) -> Result<(), ImportError> {
        if acc.count() == n {
            return Ok(());
        }
        Err(ImportError::new(
            self.file,
            Some(location.to_string()),
            ImportErrorKind::BadAccessor(format!(
                "{what} has {} elements but POSITION has {n}",
                acc.count()
            )),
        ))
    }
}

/// Imports the glTF JSON or GLB `bytes` of the file named `file` (the name is used in
/// messages and as [`Asset::source`]). External buffers and images are read relative to
/// `base_dir`; with `None`, only embedded ones (`data:` URIs, the GLB binary chunk) are.
///
/// Errors: an [`ImportError`] naming `file` and the element: [`ImportErrorKind::Gltf`] for a
/// file the `gltf` crate rejects (JSON, schema, references, GLB framing),
/// [`ImportErrorKind::UnsupportedExtension`], [`ImportErrorKind::Resource`] for a buffer that
/// cannot be read, [`ImportErrorKind::BadAccessor`], [`ImportErrorKind::VertexIndexOutOfRange`],
/// [`ImportErrorKind::NonFinite`] / [`ImportErrorKind::OutOfRange`] positions,
/// [`ImportErrorKind::BadNode`]; [`ImportErrorKind::NoFaces`] or
/// [`ImportErrorKind::OnlyPointsAndLines`] when the scene has no triangle; a bad weld epsilon;
/// sizes over the limits. Never panics, on any bytes.
pub fn parse(
    file: &str,
    bytes: &[u8],
    base_dir: Option<&Path>,
    options: &ImportOptions,
) -> Result<Asset, ImportError> {
    let whole = |kind| ImportError::new(file, None, kind);
    check_glb_header(bytes).map_err(whole)?;
    check_integers(bytes).map_err(whole)?;
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| {
        whole(match declared_version(bytes) {
            Some(v) => ImportErrorKind::GltfVersion(v),
            None => ImportErrorKind::Gltf(gltf_message(&e)),
        })
    })?;
    let gltf::Gltf { document, blob } = gltf;
    if let Some(ext) = document
        .extensions_required()
        .find(|e| !INTERPRETED.contains(e))
    {
        return Err(whole(ImportErrorKind::UnsupportedExtension(
            ext.to_string(),
        )));
    }
    let mut notes = Vec::new();
    let doc = validate(document.into_json(), file, &mut notes).map_err(whole)?;
    for ext in doc.extensions_used().filter(|e| !INTERPRETED.contains(e)) {
        notes.push(format!(
            "{file}: extension {ext} is used but not interpreted (mesh colors take the base \
             color only)"
        ));
    }
    let instances = instances(&doc, file, &mut notes)?;
    check_instanced_size(&doc, &instances, bytes.len() as u64, &options.limits).map_err(whole)?;
    let mut instanced = vec![false; doc.meshes().len()];
    for i in &instances {
        instanced[i.mesh] = true;
    }
    let orphans = instanced.iter().filter(|&&x| !x).count();
    if orphans > 0 {
        notes.push(format!(
            "{file}: {orphans} meshes are in no node of the scene: not imported"
        ));
    }
    let limits = options.limits;
    let files = Files::new(base_dir, &options.access, &limits).map_err(whole)?;
    let mut b = Builder {
        doc: &doc,
        file,
        files: &files,
        max_image_texels: options.max_image_texels,
        buffers: Buffers::new(&doc, bytes.len() as u64, blob, file, &files, &limits),
        asset: Asset {
            source: file.to_string(),
            positions: Vec::new(),
            faces: Vec::new(),
            face_uvs: None,
            face_colors: None,
            face_material: Vec::new(),
            materials: Vec::new(),
            images: Vec::new(),
            summary: ImportSummary {
                notes,
                ..ImportSummary::default()
            },
        },
        uvs: Vec::new(),
        colors: Vec::new(),
        material_of: HashMap::new(),
        image_of: HashMap::new(),
    };
    for inst in &instances {
        let mesh = doc
            .meshes()
            .nth(inst.mesh)
            .expect("mesh indices come from the validated document");
        for prim in mesh.primitives() {
            b.primitive(inst, &prim)?;
        }
    }
    let Builder {
        mut asset,
        uvs,
        colors,
        ..
    } = b;
    if asset.faces.is_empty() {
        let s = &asset.summary;
        return Err(whole(if s.points_dropped + s.lines_dropped > 0 {
            ImportErrorKind::OnlyPointsAndLines {
                points: s.points_dropped,
                lines: s.lines_dropped,
            }
        } else {
            ImportErrorKind::NoFaces
        }));
    }
    if uvs.iter().any(Option::is_some) {
        asset.face_uvs = Some(uvs);
    }
    if colors.iter().any(Option::is_some) {
        asset.face_colors = Some(colors);
    }
    weld::weld(&mut asset, options.weld_epsilon, &limits).map_err(whole)?;
    Ok(asset)
}
