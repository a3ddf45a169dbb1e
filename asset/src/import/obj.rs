//! Wavefront OBJ (+ MTL) import.
//!
//! # Why not tobj
//! This is the crate's own parser rather than tobj: tobj's errors carry no line or index (a
//! bad file gives "parse error" without saying where), and it loads `nan`, `inf` and values
//! past the `f32` range silently (as NaN or infinity), which would reach the mesh colors as
//! non-finite positions. Here every error is an [`ImportError`] naming the file, the line and
//! the element, and every number is checked.
//!
//! # What is read
//! - `v x y z [w]`: a position (`w` is read and ignored); `v x y z r g b`: a position and a
//!   vertex color (linear RGB, alpha 1). Coordinates must be finite and within `f32`.
//! - `vt u [v [w]]`: a texture coordinate (`v` defaults to 0, `w` is ignored). OBJ's `v`
//!   points up; the importer stores `1 - v` so that `v = 0` is an image's top row, as the
//!   [`Asset`] contract says.
//! - `vn`: counted ([`ImportSummary::normals`](crate::ImportSummary::normals)), not read:
//!   mesh colors need no normals. Face corners' normal indices are still checked.
//! - `f c1 c2 c3 ...`: a polygon of at least three corners, each `v`, `v/vt`, `v//vn` or
//!   `v/vt/vn`; either every corner of a face has a `vt` or none has. Indices start at 1; a
//!   negative index counts back from the last element defined so far (`-1` is the last); an
//!   index must refer to an element defined before the face, as the format says. Faces index
//!   *positions*: a position shared by faces is one vertex whatever its `vt` and `vn` in each
//!   face, and the UVs are kept per face corner. Polygons are triangulated as a fan from their
//!   first corner (exact for convex polygons; a concave one gets overlapping triangles).
//! - `usemtl NAME` and `mtllib FILE...`: materials from MTL files next to the OBJ (see
//!   [MTL](#mtl) for what of a material is read), read through the
//!   [file-access policy](super::access): a library or texture outside the OBJ's folder (an
//!   absolute path, `..` out of it, a symlink leading out), or one that is not a regular file,
//!   is an [`ImportErrorKind::Access`] error; a library named again (by any spelling) is read
//!   once. A library or texture that is not there or cannot be decoded is a note in the
//!   summary, and its materials keep their `Kd`; an image that declares more texels than
//!   [`ImportOptions::max_image_texels`](crate::ImportOptions::max_image_texels) is an error; a `usemtl` naming no material
//!   gives its faces the default material (`None`), with a note. Only the materials some face
//!   uses are in the asset (and only their textures are decoded).
//! - `o` and `g` start a new part ([`ImportSummary::parts`](crate::ImportSummary::parts):
//!   those with faces); all parts are merged into one mesh.
//! - `p` and `l`: counted as dropped points and line segments.
//! - Free-form geometry (`curv`, `surf`, ...): skipped, with a note. Everything else (`s`,
//!   comments from `#`, unknown statements) is skipped.
//!
//! A line ending in `\` continues on the next. A UTF-8 byte order mark is skipped; a file that
//! starts with a UTF-16 byte order mark (and an ASCII character) is decoded as UTF-16 first. Names (materials, files)
//! are read as UTF-8, invalid bytes replaced.
//!
//! # MTL
//! Read: `newmtl NAME` (the rest of the line, trimmed: names may hold spaces), `Kd r [g b]`
//! (one number is gray; 1 when absent), `d [-halo] a` (alpha), `Tr t` (alpha `1 - t`, when no
//! `d`), and `map_Kd [options] FILE` (the file name is the rest of the line after the options,
//! relative to the MTL file; `\` is read as `/`, for files written on Windows). Of `map_Kd`'s
//! options, `-o u [v [w]]` and `-s u [v [w]]` (offset and scale of the texture coordinates:
//! applied to the UVs of the material's faces, `uv' = o + s uv`, before the flip) and
//! `-clamp on` are honoured; the others (`-blendu`, `-blendv`, `-bm`, `-boost`, `-cc`,
//! `-imfchan`, `-mm`, `-t`, `-texres`, `-type`) are skipped with a note. Every other statement
//! (`Ka`, `Ks`, `Ns`, `illum`, other maps, ...) does not affect the base color and is skipped.
//! The texture is multiplied by `Kd`, as the format says.
//!
//! `Kd` is taken as linear RGB. The format does not say; renderers that read it, and
//! exporters that write it from a linear shading parameter, treat it as linear, while `map_Kd`
//! images are sRGB-encoded like every color image (decoded as PNG or JPEG into
//! [`Image`]s with `srgb: true`).
//!
//! Then the [weld]: equal positions are one vertex (some exporters repeat `v`
//! lines per group), triangles that repeat a vertex are dropped, positions no face uses are
//! left out. Elements are numbered from 1 in messages, as OBJ indices are.
//!
//! # Limits
//! Every array the parser grows is checked against
//! [`ImportOptions::limits`](crate::ImportOptions::limits) before it grows, and grown with
//! `try_reserve`: a file that would need more is an [`ImportErrorKind::Limit`], never an
//! abort. A mesh may have at most `u32::MAX` vertices (the core's index type).

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};
use meshcolors::{Error, Limits};

use super::access::{Files, read_start};
use super::mtl::{self, MapKd, MtlMaterial};
use super::texture::{self, DecodeError};
use super::{ImportError, ImportErrorKind, folder_of, push, weld};
use crate::{Asset, Image, ImportOptions, ImportSummary, Material, TextureRef, Wrap};

/// No index (a face without texture coordinates, a face of the default material).
const NONE: u32 = u32::MAX;

fn utf8(token: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(token)
        .map_err(|_| format!("{:?} is not UTF-8 text", token.escape_ascii().to_string()))
}

/// The rest of a statement after its keyword, trimmed, as text (invalid UTF-8 replaced).
fn rest_of(line: &[u8], keyword: &[u8]) -> String {
    let start = line
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(line.len());
    let rest = &line[(start + keyword.len()).min(line.len())..];
    String::from_utf8_lossy(rest).trim().to_string()
}

/// The statements skipped as free-form geometry (noted, since they are geometry).
const FREE_FORM: &[&[u8]] = &[
    b"vp", b"cstype", b"deg", b"bmat", b"step", b"curv", b"curv2", b"surf", b"parm", b"trim",
    b"hole", b"scrv", b"sp", b"end", b"con",
];

struct Parser<'a> {
    file: &'a str,
    limits: &'a Limits,
    line: usize,
    /// Every `v`, in file order.
    positions: Vec<Vec3>,
    /// The color of each `v` once some `v` has one (empty before).
    colors: Vec<Option<Vec4>>,
    /// Every `vt`, as written (`v` up).
    texcoords: Vec<Vec2>,
    normals: usize,
    /// Triangles, as 0-based indices into `positions`.
    faces: Vec<[u32; 3]>,
    /// Texture coordinate indices per triangle corner (`NONE`), once some face has them
    /// (`any_uv`).
    face_uv: Vec<[u32; 3]>,
    any_uv: bool,
    /// The `usemtl` name index of each triangle (`NONE`), once some face has one (`any_mat`).
    face_mat: Vec<u32>,
    any_mat: bool,
    material: u32,
    /// `usemtl` names in first-use order, with the line of that use.
    material_names: Vec<(String, usize)>,
    material_index: HashMap<String, u32>,
    /// `mtllib` statements: the rest of the line, and the line.
    mtllibs: Vec<(String, usize)>,
    face_statements: usize,
    polygons: usize,
    parts: usize,
    group_has_faces: bool,
    points: usize,
    lines: usize,
    free_form: usize,
    /// Scratch: the corners of the face being read, `(position, texcoord)`.
    corners: Vec<(u32, u32)>,
}

impl Parser<'_> {
    fn err(&self, kind: ImportErrorKind) -> ImportError {
        ImportError::new(self.file, Some(format!("line {}", self.line)), kind)
    }

    fn limit(&self, e: Error) -> ImportError {
        self.err(ImportErrorKind::Limit(e))
    }

    /// A coordinate or color channel `axis` of vertex `vertex`: finite, within f32.
    fn number(&self, vertex: usize, axis: char, token: &[u8]) -> Result<f32, ImportError> {
        let s = utf8(token)
            .map_err(|reason| self.err(ImportErrorKind::BadVertex { vertex, reason }))?;
        let what = if matches!(axis, 'x' | 'y' | 'z' | 'w') {
            "coordinate"
        } else {
            "color channel"
        };
        let x: f64 = s.parse().map_err(|_| {
            self.err(ImportErrorKind::BadVertex {
                vertex,
                reason: format!("{what} {axis} {s:?} is not a number"),
            })
        })?;
        if !x.is_finite() {
            return Err(self.err(ImportErrorKind::NonFinite {
                vertex,
                axis,
                value: s.to_string(),
            }));
        }
        // Rounded to the nearest f32: past `f32::MAX` by more than half an ulp it is inf.
        let y = x as f32;
        if !y.is_finite() {
            return Err(self.err(ImportErrorKind::OutOfRange {
                vertex,
                axis,
                value: x,
            }));
        }
        Ok(y)
    }

    fn vertex(&mut self, tokens: &[&[u8]]) -> Result<(), ImportError> {
        let vertex = self.positions.len() + 1;
        if !matches!(tokens.len(), 3 | 4 | 6) {
            let reason = if tokens.len() < 3 {
                format!("{} coordinates, expected 3", tokens.len())
            } else {
                format!(
                    "{} numbers, expected 3 (x y z), 4 (x y z w) or 6 (x y z r g b)",
                    tokens.len()
                )
            };
            return Err(self.err(ImportErrorKind::BadVertex { vertex, reason }));
        }
        let mut p = [0f32; 3];
        for (n, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
            p[n] = self.number(vertex, axis, tokens[n])?;
        }
        // `w` (rational curves' weight) is checked as a number but not used.
        if tokens.len() == 4 {
            self.number(vertex, 'w', tokens[3])?;
        }
        let color = if tokens.len() == 6 {
            let mut c = [1f32; 4];
            for (n, axis) in ['r', 'g', 'b'].into_iter().enumerate() {
                c[n] = self.number(vertex, axis, tokens[3 + n])?;
            }
            Some(Vec4::from(c))
        } else {
            None
        };
        if self.positions.len() >= u32::MAX as usize {
            return Err(self.limit(Error::TooLarge {
                what: "OBJ vertex count",
                size: self.positions.len() as u64 + 1,
                limit: u64::from(u32::MAX),
            }));
        }
        push(
            &mut self.positions,
            Vec3::from(p),
            "OBJ positions",
            self.limits,
        )
        .map_err(|e| self.limit(e))?;
        if color.is_some() && self.colors.is_empty() {
            // The first colored vertex: the ones before it have none.
            self.colors = self
                .limits
                .vec_filled("OBJ vertex colors", vertex as u64 - 1, None)
                .map_err(|e| self.limit(e))?;
        }
        if color.is_some() || !self.colors.is_empty() {
            push(&mut self.colors, color, "OBJ vertex colors", self.limits)
                .map_err(|e| self.limit(e))?;
        }
        Ok(())
    }

    fn texcoord(&mut self, tokens: &[&[u8]]) -> Result<(), ImportError> {
        let index = self.texcoords.len() + 1;
        let bad = |reason: String| self.err(ImportErrorKind::BadTexcoord { index, reason });
        if tokens.is_empty() || tokens.len() > 3 {
            return Err(bad(format!("{} numbers, expected 1 to 3", tokens.len())));
        }
        let mut uv = [0f32; 2];
        for (n, t) in tokens.iter().enumerate() {
            let s = utf8(t).map_err(bad)?;
            let x: f32 = s
                .parse()
                .map_err(|_| bad(format!("{s:?} is not a number")))?;
            if !x.is_finite() {
                return Err(bad(format!("{s:?} is not finite (or beyond f32)")));
            }
            if n < 2 {
                uv[n] = x;
            }
        }
        if self.texcoords.len() >= u32::MAX as usize - 1 {
            return Err(self.limit(Error::TooLarge {
                what: "OBJ texture coordinate count",
                size: self.texcoords.len() as u64 + 1,
                limit: u64::from(u32::MAX - 1),
            }));
        }
        push(
            &mut self.texcoords,
            Vec2::from(uv),
            "OBJ texture coordinates",
            self.limits,
        )
        .map_err(|e| self.limit(e))
    }

    /// The 0-based element of index token `token` (`what` of `defined` so far) of face `face`.
    fn index(
        &self,
        face: usize,
        token: &str,
        defined: usize,
        attribute: Option<&'static str>,
    ) -> Result<u32, ImportError> {
        let bad = |reason: String| self.err(ImportErrorKind::BadFace { face, reason });
        let name = attribute.unwrap_or("vertex");
        let index: i64 = token
            .parse()
            .map_err(|_| bad(format!("{name} index {token:?} is not an integer")))?;
        let out_of_range = || {
            self.err(match attribute {
                None => ImportErrorKind::IndexOutOfRange {
                    face,
                    index,
                    vertices: defined,
                },
                Some(attribute) => ImportErrorKind::AttributeIndexOutOfRange {
                    face,
                    attribute,
                    index,
                    defined,
                },
            })
        };
        let resolved = match index {
            0 => return Err(bad(format!("{name} index 0 (OBJ indices start at 1)"))),
            i if i > 0 => i - 1,
            i => (defined as i64).checked_add(i).ok_or_else(out_of_range)?,
        };
        if resolved < 0 || resolved >= defined as i64 {
            return Err(out_of_range());
        }
        // `defined <= u32::MAX`, so the index fits.
        Ok(resolved as u32)
    }

    fn face(&mut self, tokens: &[&[u8]]) -> Result<(), ImportError> {
        self.face_statements += 1;
        let face = self.face_statements;
        let bad = |p: &Self, reason: String| p.err(ImportErrorKind::BadFace { face, reason });
        if tokens.len() < 3 {
            return Err(bad(
                self,
                format!("{} vertices, expected at least 3", tokens.len()),
            ));
        }
        let mut corners = std::mem::take(&mut self.corners);
        corners.clear();
        let mut with_uv = None;
        for (n, t) in tokens.iter().enumerate() {
            let s = utf8(t).map_err(|reason| bad(self, reason))?;
            let mut parts = s.split('/');
            let v = parts.next().unwrap_or_default();
            let vt = parts.next().filter(|x| !x.is_empty());
            let vn = parts.next().filter(|x| !x.is_empty());
            if parts.next().is_some() {
                return Err(bad(self, format!("corner {s:?} has more than 3 parts")));
            }
            let p = self.index(face, v, self.positions.len(), None)?;
            let uv = match vt {
                Some(vt) => {
                    self.index(face, vt, self.texcoords.len(), Some("texture coordinate"))?
                }
                None => NONE,
            };
            if let Some(vn) = vn {
                self.index(face, vn, self.normals, Some("normal"))?;
            }
            match with_uv {
                None => with_uv = Some(vt.is_some()),
                Some(w) if w != vt.is_some() => {
                    return Err(bad(
                        self,
                        if w {
                            format!(
                                "corner {} has no texture coordinate but corner 1 has one",
                                n + 1
                            )
                        } else {
                            format!(
                                "corner {} has a texture coordinate but corner 1 has none",
                                n + 1
                            )
                        },
                    ));
                }
                Some(_) => {}
            }
            push(&mut corners, (p, uv), "OBJ face corners", self.limits)
                .map_err(|e| self.limit(e))?;
        }
        let with_uv = with_uv == Some(true);
        if with_uv && !self.any_uv {
            self.any_uv = true;
            self.face_uv = self
                .limits
                .vec_filled(
                    "OBJ face texture coordinates",
                    self.faces.len() as u64,
                    [NONE; 3],
                )
                .map_err(|e| self.limit(e))?;
        }
        if self.material != NONE && !self.any_mat {
            self.any_mat = true;
            self.face_mat = self
                .limits
                .vec_filled("OBJ face materials", self.faces.len() as u64, NONE)
                .map_err(|e| self.limit(e))?;
        }
        let (a, ta) = corners[0];
        for w in corners[1..].windows(2) {
            let [(b, tb), (c, tc)] = [w[0], w[1]];
            push(&mut self.faces, [a, b, c], "OBJ triangles", self.limits)
                .map_err(|e| self.limit(e))?;
            if self.any_uv {
                let uv = if with_uv { [ta, tb, tc] } else { [NONE; 3] };
                push(
                    &mut self.face_uv,
                    uv,
                    "OBJ face texture coordinates",
                    self.limits,
                )
                .map_err(|e| self.limit(e))?;
            }
            if self.any_mat {
                push(
                    &mut self.face_mat,
                    self.material,
                    "OBJ face materials",
                    self.limits,
                )
                .map_err(|e| self.limit(e))?;
            }
        }
        self.polygons += usize::from(corners.len() > 3);
        self.corners = corners;
        self.group_has_faces = true;
        Ok(())
    }

    fn use_material(&mut self, line: &[u8]) -> Result<(), ImportError> {
        let name = rest_of(line, b"usemtl");
        self.material = match self.material_index.get(&name) {
            Some(&m) => m,
            None => {
                let m = self.material_names.len() as u32;
                push(
                    &mut self.material_names,
                    (name.clone(), self.line),
                    "OBJ materials",
                    self.limits,
                )
                .map_err(|e| self.limit(e))?;
                self.material_index.insert(name, m);
                m
            }
        };
        Ok(())
    }

    fn statement(&mut self, line: &[u8]) -> Result<(), ImportError> {
        let line = match line.iter().position(|&b| b == b'#') {
            Some(c) => &line[..c],
            None => line,
        };
        let mut tokens = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        let Some(keyword) = tokens.next() else {
            return Ok(());
        };
        match keyword {
            b"v" | b"vt" | b"f" => {
                // At most 8 tokens are looked at for `v`/`vt`; a face's corners all.
                let mut args: Vec<&[u8]> = Vec::new();
                for t in tokens {
                    if keyword != b"f" && args.len() > 8 {
                        break;
                    }
                    push(&mut args, t, "OBJ statement tokens", self.limits)
                        .map_err(|e| self.limit(e))?;
                }
                match keyword {
                    b"v" => self.vertex(&args),
                    b"vt" => self.texcoord(&args),
                    _ => self.face(&args),
                }
            }
            b"vn" => {
                self.normals += 1;
                Ok(())
            }
            b"o" | b"g" => {
                if self.group_has_faces {
                    self.parts += 1;
                    self.group_has_faces = false;
                }
                Ok(())
            }
            b"usemtl" => self.use_material(line),
            b"mtllib" => {
                let names = rest_of(line, b"mtllib");
                push(
                    &mut self.mtllibs,
                    (names, self.line),
                    "OBJ mtllib statements",
                    self.limits,
                )
                .map_err(|e| self.limit(e))
            }
            b"p" => {
                self.points += tokens.count();
                Ok(())
            }
            b"l" => {
                self.lines += tokens.count().saturating_sub(1);
                Ok(())
            }
            k if FREE_FORM.contains(&k) => {
                self.free_form += 1;
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// `bytes` as UTF-8-compatible text: a UTF-8 byte order mark skipped, UTF-16 (with its byte
/// order mark) decoded.
fn text<'b>(bytes: &'b [u8], limits: &Limits) -> Result<Cow<'b, [u8]>, Error> {
    if let Some(rest) = bytes.strip_prefix(b"\xef\xbb\xbf") {
        return Ok(Cow::Borrowed(rest));
    }
    // A byte order mark followed by an ASCII character in that byte order: bytes that only
    // start like a mark (binary junk) are left to the parser, which names the bad line.
    let big_endian = match bytes {
        [0xfe, 0xff, 0, c, ..] if c.is_ascii() => true,
        [0xff, 0xfe, c, 0, ..] if c.is_ascii() => false,
        _ => return Ok(Cow::Borrowed(bytes)),
    };
    let units = bytes[2..].chunks_exact(2).map(|u| {
        let u = [u[0], u[1]];
        if big_endian {
            u16::from_be_bytes(u)
        } else {
            u16::from_le_bytes(u)
        }
    });
    // At most 3 UTF-8 bytes per UTF-16 unit.
    let mut out =
        limits.vec_with_capacity::<u8>("OBJ text (from UTF-16)", bytes.len() as u64 / 2 * 3)?;
    for c in char::decode_utf16(units) {
        let c = c.unwrap_or(char::REPLACEMENT_CHARACTER);
        let mut buf = [0u8; 4];
        out.extend_from_slice(c.encode_utf8(&mut buf).as_bytes());
    }
    Ok(Cow::Owned(out))
}

/// The lines of `text` with `\`-continued lines joined, each with the number of its first
/// line: calls `f` for each.
fn for_each_line(
    text: &[u8],
    limits: &Limits,
    mut f: impl FnMut(usize, &[u8]) -> Result<(), ImportError>,
    limit_err: impl Fn(usize, Error) -> ImportError,
) -> Result<(), ImportError> {
    let mut joined: Vec<u8> = Vec::new();
    let mut first = 0;
    for (n, line) in text.split(|&b| b == b'\n').enumerate() {
        let trimmed = line.trim_ascii_end();
        let continues = trimmed.ends_with(b"\\");
        if joined.is_empty() && !continues {
            f(n + 1, line)?;
            continue;
        }
        if joined.is_empty() {
            first = n + 1;
        }
        let part = if continues {
            &trimmed[..trimmed.len() - 1]
        } else {
            line
        };
        limits
            .check(
                "OBJ continued line",
                (joined.len() + part.len() + 1) as u64,
                1,
            )
            .map_err(|e| limit_err(first, e))?;
        joined.extend_from_slice(part);
        joined.push(b' ');
        if !continues {
            f(first, &joined)?;
            joined.clear();
        }
    }
    if !joined.is_empty() {
        f(first, &joined)?;
    }
    Ok(())
}

/// A library read for the materials: its file (for messages), folder (for textures) and
/// materials.
struct LoadedLibrary {
    file: String,
    dir: PathBuf,
    materials: Vec<MtlMaterial>,
}

/// The materials an OBJ's faces use.
struct Resolved {
    /// The asset's materials, one per `usemtl` name found in a library.
    materials: Vec<Material>,
    /// The asset material of each `usemtl` name (`None`: not found).
    of_name: Vec<Option<u32>>,
    /// The decoded `map_Kd` images.
    images: Vec<Image>,
    /// The `map_Kd` of each asset material (for its UV offset and scale).
    maps: Vec<Option<MapKd>>,
}

/// The materials of `used` (names and the line of their first `usemtl`) from the `mtllib`
/// statements, read through the file-access policy `files` (relative to the asset's folder).
/// The first definition of a name wins; a library named twice (or by two spellings of one
/// path) is read once.
///
/// Errors: a reference the policy refuses ([`ImportErrorKind::Access`]), a file or image over
/// the limits ([`ImportErrorKind::Limit`]), an MTL statement that cannot be read. A library or
/// texture that is not there, or cannot be decoded, is a note.
fn resolve_materials(
    file: &str,
    mtllibs: &[(String, usize)],
    used: &[(String, usize)],
    files: &Files,
    options: &ImportOptions,
    notes: &mut Vec<String>,
) -> Result<Resolved, ImportError> {
    let limits = &options.limits;
    let at = |line: usize, kind| ImportError::new(file, Some(format!("line {line}")), kind);
    let mut libraries = Vec::new();
    let mut read_libraries: HashSet<PathBuf> = HashSet::new();
    let mut repeated = 0usize;
    for (names, line) in mtllibs {
        let Some(base) = files.folder() else {
            notes.push(format!(
                "{file}:line {line}: mtllib {names} not read (the OBJ was parsed without a \
                 folder to find it in): its materials use the default"
            ));
            continue;
        };
        // A name with spaces is one file if it exists as such; else the names are split.
        let whole = names.replace('\\', "/");
        let files_named: Vec<String> = if files.resolve(&whole, base, "mtllib").is_ok() {
            vec![whole]
        } else {
            names
                .split_ascii_whitespace()
                .map(|n| n.replace('\\', "/"))
                .collect()
        };
        for name in files_named {
            let read = match files.resolve(&name, base, "mtllib") {
                Ok(path) if read_libraries.contains(&path) => {
                    repeated += 1;
                    continue;
                }
                Ok(path) => files.read_resolved(path, &name, "mtllib"),
                Err(e) => Err(e),
            };
            let read = match read {
                Ok(r) => r,
                Err(e @ ImportErrorKind::Read(_)) => {
                    notes.push(format!(
                        "{file}:line {line}: mtllib {name}: {e}; its materials use the default"
                    ));
                    continue;
                }
                Err(kind) => return Err(at(*line, kind)),
            };
            let shown = read.path.display().to_string();
            let lib = mtl::parse(&shown, &String::from_utf8_lossy(&read.bytes), limits)?;
            notes.extend(lib.notes);
            read_libraries.insert(read.path.clone());
            libraries.push(LoadedLibrary {
                file: shown,
                dir: read
                    .path
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_default(),
                materials: lib.materials,
            });
        }
    }
    if repeated > 0 {
        notes.push(format!(
            "{file}: {repeated} mtllib references to libraries already read (each read once)"
        ));
    }
    let mut by_name: HashMap<&str, (&LoadedLibrary, &MtlMaterial)> = HashMap::new();
    for lib in &libraries {
        for m in &lib.materials {
            by_name.entry(m.name.as_str()).or_insert((lib, m));
        }
    }
    let mut materials = Vec::new();
    let mut maps = Vec::new();
    let mut of_name = Vec::new();
    let mut images = Vec::new();
    let mut image_of_path: HashMap<PathBuf, Option<u32>> = HashMap::new();
    for (name, line) in used {
        let Some(&(lib, m)) = by_name.get(name.as_str()) else {
            notes.push(format!(
                "{file}:line {line}: usemtl {name:?}: no material of that name in the MTL files \
                 read; its faces use the default material"
            ));
            push(&mut of_name, None, "OBJ materials", limits).map_err(|e| limit(file, e))?;
            continue;
        };
        let kd = m.kd.unwrap_or([1.0; 3]);
        let mut material = Material {
            name: name.clone(),
            base_color: Vec4::new(kd[0], kd[1], kd[2], m.alpha.unwrap_or(1.0)),
            base_color_texture: None,
        };
        if let Some(map) = &m.map_kd {
            let in_mtl = |kind| ImportError::new(&lib.file, None, kind);
            let missing = |e: &dyn std::fmt::Display| {
                format!(
                    "{}: material {name:?}: map_Kd {}: {e}; the material uses its Kd",
                    lib.file, map.file
                )
            };
            let image = match files.resolve(&map.file, &lib.dir, "map_Kd") {
                Ok(path) => match image_of_path.get(&path) {
                    Some(&i) => i,
                    None => {
                        let i = match files.read_resolved(path.clone(), &map.file, "map_Kd") {
                            Ok(read) => {
                                let shown = read.path.display().to_string();
                                match texture::decode(
                                    &read.bytes,
                                    shown,
                                    options.max_image_texels,
                                    limits,
                                ) {
                                    Ok(img) => {
                                        push(&mut images, img, "OBJ images", limits)
                                            .map_err(|e| limit(file, e))?;
                                        Some(images.len() as u32 - 1)
                                    }
                                    Err(DecodeError::TooLarge(e)) => {
                                        return Err(in_mtl(ImportErrorKind::Limit(e)));
                                    }
                                    Err(DecodeError::Invalid(e)) => {
                                        notes.push(missing(&e));
                                        None
                                    }
                                }
                            }
                            Err(e @ ImportErrorKind::Read(_)) => {
                                notes.push(missing(&e));
                                None
                            }
                            Err(kind) => return Err(in_mtl(kind)),
                        };
                        image_of_path.insert(path, i);
                        i
                    }
                },
                Err(e @ ImportErrorKind::Read(_)) => {
                    notes.push(missing(&e));
                    None
                }
                Err(kind) => return Err(in_mtl(kind)),
            };
            material.base_color_texture = image.map(|image| TextureRef {
                image,
                wrap: [if map.clamp {
                    Wrap::ClampToEdge
                } else {
                    Wrap::Repeat
                }; 2],
            });
        }
        push(&mut materials, material, "OBJ materials", limits).map_err(|e| limit(file, e))?;
        push(&mut maps, m.map_kd.clone(), "OBJ materials", limits).map_err(|e| limit(file, e))?;
        push(
            &mut of_name,
            Some(materials.len() as u32 - 1),
            "OBJ materials",
            limits,
        )
        .map_err(|e| limit(file, e))?;
    }
    Ok(Resolved {
        materials,
        of_name,
        images,
        maps,
    })
}

fn limit(file: &str, e: Error) -> ImportError {
    ImportError::new(file, None, ImportErrorKind::Limit(e))
}

/// Parses the OBJ text `bytes` of the file named `file` (the name is used in messages and as
/// [`Asset::source`]). `mtllib` files, and their textures, are read relative to `base_dir`;
/// with `None` they are not read (a note says so).
///
/// Errors: an [`ImportError`] naming `file`, the line and the element: a vertex that is not
/// three finite `f32` numbers (or six with a color), a texture coordinate that is not one to
/// three finite numbers, a face with fewer than three corners, an index that is not an
/// integer or refers to nothing defined before it, corners that disagree on having texture
/// coordinates; a file without faces or with only degenerate ones; an MTL statement that
/// cannot be read (naming the MTL file); a bad weld epsilon; memory or vertex counts over the
/// limits. Never panics, on any bytes.
pub fn parse(
    file: &str,
    bytes: &[u8],
    base_dir: Option<&Path>,
    options: &ImportOptions,
) -> Result<Asset, ImportError> {
    let limits = &options.limits;
    let whole = |kind| ImportError::new(file, None, kind);
    let files = Files::new(base_dir, &options.access, limits).map_err(whole)?;
    let text = text(bytes, limits).map_err(|e| whole(ImportErrorKind::Limit(e)))?;
    let mut p = Parser {
        file,
        limits,
        line: 0,
        positions: Vec::new(),
        colors: Vec::new(),
        texcoords: Vec::new(),
        normals: 0,
        faces: Vec::new(),
        face_uv: Vec::new(),
        any_uv: false,
        face_mat: Vec::new(),
        any_mat: false,
        material: NONE,
        material_names: Vec::new(),
        material_index: HashMap::new(),
        mtllibs: Vec::new(),
        face_statements: 0,
        polygons: 0,
        parts: 0,
        group_has_faces: false,
        points: 0,
        lines: 0,
        free_form: 0,
        corners: Vec::new(),
    };
    for_each_line(
        &text,
        limits,
        |n, line| {
            p.line = n;
            p.statement(line)
        },
        |n, e| ImportError::new(file, Some(format!("line {n}")), ImportErrorKind::Limit(e)),
    )?;
    if p.faces.is_empty() {
        return Err(whole(if p.points + p.lines > 0 {
            ImportErrorKind::OnlyPointsAndLines {
                points: p.points,
                lines: p.lines,
            }
        } else {
            ImportErrorKind::NoFaces
        }));
    }
    let mut summary = ImportSummary {
        polygons_triangulated: p.polygons,
        points_dropped: p.points,
        lines_dropped: p.lines,
        parts: p.parts + usize::from(p.group_has_faces),
        normals: p.normals,
        ..ImportSummary::default()
    };
    if p.free_form > 0 {
        summary.notes.push(format!(
            "{file}: {} free-form geometry statements (curv, surf, ...) skipped: not supported",
            p.free_form
        ));
    }
    let Resolved {
        materials,
        of_name,
        images,
        maps,
    } = resolve_materials(
        file,
        &p.mtllibs,
        &p.material_names,
        &files,
        options,
        &mut summary.notes,
    )?;
    let face_material = if !p.any_mat {
        limits.vec_filled("OBJ face materials", p.faces.len() as u64, None)
    } else {
        let mut v = limits.vec_with_capacity("OBJ face materials", p.faces.len() as u64);
        if let Ok(v) = &mut v {
            v.extend(p.face_mat.iter().map(
                |&m| {
                    if m == NONE { None } else { of_name[m as usize] }
                },
            ));
        }
        v
    }
    .map_err(|e| whole(ImportErrorKind::Limit(e)))?;
    let face_uvs = if !p.any_uv {
        None
    } else {
        let mut uvs = limits
            .vec_with_capacity("OBJ face texture coordinates", p.faces.len() as u64)
            .map_err(|e| whole(ImportErrorKind::Limit(e)))?;
        for (f, t) in p.face_uv.iter().enumerate() {
            if t[0] == NONE {
                uvs.push(None);
                continue;
            }
            let map = face_material[f].and_then(|m| maps[m as usize].as_ref());
            uvs.push(Some(t.map(|i| {
                let mut uv = p.texcoords[i as usize];
                if let Some(map) = map {
                    uv = Vec2::from(map.offset) + Vec2::from(map.scale) * uv;
                }
                Vec2::new(uv.x, 1.0 - uv.y)
            })));
        }
        Some(uvs)
    };
    let face_colors = if p.colors.is_empty() {
        None
    } else {
        let mut colors = limits
            .vec_with_capacity("OBJ face colors", p.faces.len() as u64)
            .map_err(|e| whole(ImportErrorKind::Limit(e)))?;
        colors.extend(p.faces.iter().map(|t| {
            let c = t.map(|v| p.colors[v as usize]);
            match c {
                [Some(a), Some(b), Some(c)] => Some([a, b, c]),
                _ => None,
            }
        }));
        Some(colors)
    };
    let mut asset = Asset {
        source: file.to_string(),
        positions: p.positions,
        faces: p.faces,
        face_uvs,
        face_colors,
        face_material,
        materials,
        images,
        summary,
    };
    weld::weld(&mut asset, options.weld_epsilon, limits).map_err(whole)?;
    Ok(asset)
}

/// Reads and imports the OBJ file at `path` (its `mtllib` files and textures relative to its
/// folder): errors as [`parse`], and [`ImportErrorKind::Read`] when the file cannot be read,
/// [`ImportErrorKind::Limit`] when it is larger than the limit (checked before reading it).
pub fn load(path: &Path, options: &ImportOptions) -> Result<Asset, ImportError> {
    let file = path.display().to_string();
    let bytes = read_start(path, "OBJ file", &options.limits)
        .map_err(|kind| ImportError::new(file.clone(), None, kind))?;
    parse(&file, &bytes, Some(folder_of(path)), options)
}
