//! What an import produces: one triangle mesh whose faces index shared positions (so a UV or
//! normal seam does not split a vertex), with the per-corner attributes and materials that
//! baking needs, and a summary of everything the import changed or left out.

use glam::{Vec2, Vec3, Vec4};

/// A triangle mesh read from a file, ready for mesh colors.
///
/// # Contract
/// - `faces[f]` indexes `positions`; every position is used by some face and is finite.
/// - Per-corner attributes (`uvs`, `colors`) are per face corner, `[corner 0, 1, 2]` of
///   `faces[f]`, so that a vertex on a UV seam keeps both sides' UVs. Each is `None` when no face
///   of the file has it; a face without it in a file where others have it gets `None` in
///   `face_uvs` / `face_colors` (and the [`ImportSummary`] counts it).
/// - `face_material[f]` indexes `materials`, or is `None` for the default material.
#[derive(Debug, Clone, PartialEq)]
pub struct Asset {
    /// The file it came from, as given, for messages.
    pub source: String,
    /// Vertex positions, after node transforms (glTF) and the optional weld.
    pub positions: Vec<Vec3>,
    /// Triangles: three indices into `positions` each.
    pub faces: Vec<[u32; 3]>,
    /// Texture coordinates per face corner (the material's base color set), if any.
    pub face_uvs: Option<Vec<Option<[Vec2; 3]>>>,
    /// Vertex colors per face corner, linear RGBA (glTF `COLOR_0`, OBJ `v x y z r g b`), if any.
    pub face_colors: Option<Vec<Option<[Vec4; 3]>>>,
    /// The material of each face.
    pub face_material: Vec<Option<u32>>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Images the materials refer to, decoded.
    pub images: Vec<Image>,
    /// What the import changed or left out.
    pub summary: ImportSummary,
}

impl Asset {
    /// Checks the [contract](Asset#contract) every import's result keeps: at least one face;
    /// faces index positions and repeat no vertex; every position is used and finite; the
    /// per-face arrays (`face_material`, `face_uvs`, `face_colors`) have one entry per face,
    /// hold some value when present, and are finite and in range; the summary counts the
    /// triangles and the faces without UVs; materials are finite and their textures name
    /// images; each image holds `width * height` sRGB texels. For an asset built or edited by
    /// hand, before baking it; the importers' tests and fuzz harnesses assert it.
    ///
    /// Errors: the first broken rule, in words (naming [`Asset::source`]).
    pub fn check_contract(&self) -> Result<(), String> {
        let name = &self.source;
        let fail = |what: String| Err(format!("{name}: {what}"));
        let n = self.positions.len();
        if self.faces.is_empty() {
            return fail("no faces".into());
        }
        if let Some(p) = self.positions.iter().position(|p| !p.is_finite()) {
            return fail(format!("position {p} is not finite: {}", self.positions[p]));
        }
        let mut used = vec![false; n];
        for (f, t) in self.faces.iter().enumerate() {
            if !t.iter().all(|&v| (v as usize) < n) {
                return fail(format!("face {f} {t:?} is out of range of {n} positions"));
            }
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return fail(format!("face {f} {t:?} repeats a vertex"));
            }
            t.iter().for_each(|&v| used[v as usize] = true);
        }
        if let Some(v) = used.iter().position(|&u| !u) {
            return fail(format!("position {v} is used by no face"));
        }
        let nf = self.faces.len();
        if self.summary.triangles != nf {
            return fail(format!(
                "summary.triangles is {}, for {nf} faces",
                self.summary.triangles
            ));
        }
        if self.face_material.len() != nf {
            return fail(format!(
                "{} face materials for {nf} faces",
                self.face_material.len()
            ));
        }
        if let Some(m) = self
            .face_material
            .iter()
            .flatten()
            .find(|&&m| m as usize >= self.materials.len())
        {
            return fail(format!("material {m} of {}", self.materials.len()));
        }
        if let Some(uvs) = &self.face_uvs {
            if uvs.len() != nf || !uvs.iter().any(Option::is_some) {
                return fail(format!(
                    "{} face UVs for {nf} faces, or none set",
                    uvs.len()
                ));
            }
            if !uvs.iter().flatten().flatten().all(|uv| uv.is_finite()) {
                return fail("a UV is not finite".into());
            }
            let without = uvs.iter().filter(|u| u.is_none()).count();
            if self.summary.faces_without_uvs != without {
                return fail(format!(
                    "summary.faces_without_uvs is {}, but {without} faces have none",
                    self.summary.faces_without_uvs
                ));
            }
        }
        if let Some(colors) = &self.face_colors {
            if colors.len() != nf || !colors.iter().any(Option::is_some) {
                return fail(format!(
                    "{} face colors for {nf} faces, or none set",
                    colors.len()
                ));
            }
            if !colors.iter().flatten().flatten().all(|c| c.is_finite()) {
                return fail("a vertex color is not finite".into());
            }
        }
        for m in &self.materials {
            if !m.base_color.is_finite() {
                return fail(format!(
                    "material {:?}: base color {}",
                    m.name, m.base_color
                ));
            }
            if let Some(t) = m
                .base_color_texture
                .filter(|t| t.image as usize >= self.images.len())
            {
                return fail(format!(
                    "material {:?}: image {} of {}",
                    m.name,
                    t.image,
                    self.images.len()
                ));
            }
        }
        for img in &self.images {
            let texels = u64::from(img.width) * u64::from(img.height);
            if img.width == 0 || img.height == 0 || img.texels.len() as u64 != texels {
                return fail(format!(
                    "image {}: {}x{} with {} texels",
                    img.name,
                    img.width,
                    img.height,
                    img.texels.len()
                ));
            }
            if !img.srgb {
                return fail(format!("image {}: base color images are sRGB", img.name));
            }
        }
        Ok(())
    }
}

/// The part of a material baking uses: the base color.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The material's name in the file (empty when it has none).
    pub name: String,
    /// Base color factor, linear RGBA (glTF `baseColorFactor`, OBJ `Kd` with alpha `d`).
    pub base_color: Vec4,
    /// The base color texture, multiplied by `base_color`, if any.
    pub base_color_texture: Option<TextureRef>,
}

/// A material's use of an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureRef {
    /// Index into [`Asset::images`].
    pub image: u32,
    /// How coordinates outside `[0, 1]` wrap, `[u, v]`.
    pub wrap: [Wrap; 2],
}

/// Texture coordinate wrapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Repeat (the default of both OBJ and glTF).
    #[default]
    Repeat,
    /// Mirrored repeat.
    MirroredRepeat,
    /// Clamp to the edge texel.
    ClampToEdge,
}

/// A decoded image: 8-bit RGBA rows, top row first (`v = 0` at the top row as glTF and, after
/// the flip the OBJ importer applies to `vt`, OBJ).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Where it came from (a path, or `"<embedded N>"`).
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height` texels, RGBA8, row-major from the top row.
    pub texels: Vec<[u8; 4]>,
    /// Whether the RGB channels are sRGB-encoded (base color textures are; alpha is linear).
    pub srgb: bool,
}

/// What an import changed or left out, so that nothing is lost silently.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportSummary {
    /// Triangles in the result.
    pub triangles: usize,
    /// Polygons with more than three corners, triangulated (OBJ fans; glTF strips and fans count
    /// as converted primitives instead).
    pub polygons_triangulated: usize,
    /// glTF triangle strips and fans converted to triangle lists.
    pub primitives_converted: usize,
    /// Points dropped (OBJ `p`, glTF `POINTS` primitives: counted in points).
    pub points_dropped: usize,
    /// Line segments dropped (OBJ `l`, glTF `LINES`/`LINE_STRIP`/`LINE_LOOP`).
    pub lines_dropped: usize,
    /// Triangles dropped because they repeat a vertex (after the weld too).
    pub degenerate_dropped: usize,
    /// Positions merged into another by the weld.
    pub welded: usize,
    /// Positions defined in the file that no face uses (left out).
    pub unused_vertices: usize,
    /// Meshes / groups / primitives merged into the one mesh.
    pub parts: usize,
    /// Faces without UVs in a file where other faces have them.
    pub faces_without_uvs: usize,
    /// Faces without vertex colors in a file where other faces have them (an OBJ face with a
    /// corner whose `v` has no color, a glTF primitive without `COLOR_0`).
    pub faces_without_colors: usize,
    /// Vertex normals in the file (OBJ `vn` statements, glTF `NORMAL` elements of the
    /// primitives imported): read for this count only, not stored (mesh colors need none).
    pub normals: usize,
    /// Anything else worth telling the user, one line each (a texture file that could not be
    /// read and was replaced by its material's factor, an unsupported extension, ...).
    pub notes: Vec<String>,
}

/// How to import.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// Merge positions closer than this (absolute, in the file's units after transforms);
    /// `None` merges only bit-identical positions (glTF files repeat positions per primitive
    /// and per seam; OBJ files index shared positions already). Negative or non-finite is an
    /// error.
    pub weld_epsilon: Option<f32>,
    /// Size limits for everything the import allocates, and for every file it reads (each is
    /// read through a cap of `max_bytes`, counted as the bytes arrive).
    pub limits: meshcolors::Limits,
    /// Which files the asset may make the import read: by default its own folder only (see
    /// [`FileAccess`](crate::import::FileAccess) and the [policy](crate::import::access)).
    pub access: crate::import::FileAccess,
    /// The most texels an image may declare (width times height), checked from its header
    /// before it is decoded; more is [`ImportErrorKind::Limit`](crate::import::ImportErrorKind::Limit).
    /// Default [`ImportOptions::DEFAULT_MAX_IMAGE_TEXELS`].
    pub max_image_texels: u64,
}

impl ImportOptions {
    /// 2^26 texels (8192 x 8192, or 16384 x 4096): 256 MiB as the RGBA8 an image is stored
    /// in. A decoder holds up to 8 bytes a texel on top (16-bit RGBA), so one image stays
    /// under 1 GiB; a larger one is refused before a byte of it is decoded.
    pub const DEFAULT_MAX_IMAGE_TEXELS: u64 = 1 << 26;
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            weld_epsilon: None,
            limits: meshcolors::Limits::DEFAULT,
            access: crate::import::FileAccess::default(),
            max_image_texels: ImportOptions::DEFAULT_MAX_IMAGE_TEXELS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One triangle with a UV per corner, a material and a 1x1 image, as an import gives it.
    fn triangle() -> Asset {
        Asset {
            source: "t".into(),
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            faces: vec![[0, 1, 2]],
            face_uvs: Some(vec![Some([Vec2::ZERO, Vec2::X, Vec2::Y])]),
            face_colors: None,
            face_material: vec![Some(0)],
            materials: vec![Material {
                name: "m".into(),
                base_color: Vec4::ONE,
                base_color_texture: Some(TextureRef {
                    image: 0,
                    wrap: [Wrap::Repeat; 2],
                }),
            }],
            images: vec![Image {
                name: "i".into(),
                width: 1,
                height: 1,
                texels: vec![[1, 2, 3, 4]],
                srgb: true,
            }],
            summary: ImportSummary {
                triangles: 1,
                ..ImportSummary::default()
            },
        }
    }

    #[test]
    fn the_contract_check_finds_every_broken_rule() {
        assert_eq!(triangle().check_contract(), Ok(()));
        type Breaking = fn(&mut Asset);
        let broken: [(&str, Breaking); 10] = [
            ("no faces", |a| a.faces.clear()),
            ("not finite", |a| a.positions[1].x = f32::NAN),
            ("out of range", |a| a.faces[0][2] = 3),
            ("repeats a vertex", |a| a.faces[0][2] = 1),
            ("used by no face", |a| a.positions.push(Vec3::ONE)),
            ("summary.triangles", |a| a.summary.triangles = 2),
            ("material 1 of 1", |a| a.face_material[0] = Some(1)),
            ("UV is not finite", |a| {
                a.face_uvs = Some(vec![Some([Vec2::NAN, Vec2::X, Vec2::Y])])
            }),
            ("image 1 of 1", |a| {
                a.materials[0].base_color_texture.as_mut().unwrap().image = 1
            }),
            ("1x1 with 2 texels", |a| a.images[0].texels.push([0; 4])),
        ];
        for (says, breaking) in broken {
            let mut a = triangle();
            breaking(&mut a);
            let e = a.check_contract().unwrap_err();
            assert!(e.contains(says), "{says}: {e}");
        }
    }
}
