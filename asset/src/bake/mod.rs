//! Baking: mesh colors from an asset's UV textures (or vertex colors), filtered over each
//! sample's footprint on the surface, seam-free by construction.
//!
//! # What a sample gets
//! Linear filtering reconstructs the color on a face as the sum of its lattice samples times
//! their hat functions. A sample's value here is the **hat-weighted mean of the source over
//! the surface the sample's basis function covers**, not a point lookup:
//!
//! `C_s = sum_faces int_face phi_s T dA / sum_faces int_face phi_s dA`
//!
//! - `T` is the source: the material's base color factor times its base color texture read
//!   through the face's own UVs (bilinear, with the texture's wrap mode, sRGB decoded to
//!   linear before filtering) times the interpolated per-corner vertex color where the asset
//!   has one (glTF's definition of the base color: `factor * texture * COLOR_0`). A part that
//!   is missing counts as 1: no texture, no UVs on the face (counted in
//!   [`BakeStats::faces_without_uvs`]), no vertex colors, no material (white).
//! - `phi_s` is the sample's basis function on the surface: on each face around it, the face's
//!   hat at the sample (for a face finer than the sample's edge, the sum of the face's hats on
//!   that edge weighted as the edge rule interpolates them). `dA` is the surface's area
//!   element in 3D, so a face counts by its area.
//! - A sample on an edge or vertex integrates over every face around it, each read through its
//!   own UVs and material: where the edge or vertex is a UV seam, the one shared sample is the
//!   area-weighted mean of what each side sees. There is one value per sample, so nothing can
//!   differ from one side to the other.
//! - The integrals are computed by supersampling: each sub-triangle of the
//!   face's lattice is cut into `S^2` micro-triangles, the source is read at each centroid and
//!   added to the sub-triangle's corners with their hat weights (the centroid rule per
//!   micro-triangle, with integer hat weights so that a constant source stays exact). `S` is
//!   [`BakeOptions::supersampling`], raised on a textured face whose sub-triangles are wider
//!   than a texel so that micro-triangles are at most a texel wide along the face's longest
//!   UV edge (at most [`BakeOptions::max_supersampling`]): the footprint is read at the
//!   texture's own resolution, not aliased.
//! - Colors are straight (not premultiplied) alpha, filtered as texture hardware filters a
//!   straight-alpha texture.
//!
//! # Resolution
//! [`ResolutionChoice::Fixed`]: every face the same `R`. [`ResolutionChoice::Auto`]: per face
//! from texel density (`R ~` the UV edge length in texels, rounded to a power of
//! two in `log2`, capped by `max`), a face without a texture or UVs at `R = 1`, then halving
//! the largest faces until the colors fit `budget_bytes`.
//!
//! # Determinism
//! Every face is integrated alone, in `f64`, in a fixed order; the shared samples add the
//! faces' parts in face order on one thread. So the result is the same bits for any
//! [`BakeOptions::threads`].
//!
//! # Cost
//! `R^2 S^2` source reads per face (4 texels each), [`BakeStats::lookups`]; memory: the mesh
//! colors, 40 bytes per vertex and edge sample for the sums, and the interior colors of a batch
//! of faces (about a million samples) before they are stored.

mod density;
pub(crate) mod par;
mod quadrature;
pub mod texture;

use std::sync::Arc;

use glam::{DVec2, DVec4, Vec4};
use meshcolors::{Color, Limits, MeshColors, Resolution, Topology};

use crate::Asset;
use quadrature::{FaceSource, FaceSums, integrate, micro_pattern};
use texture::LinearTexture;

/// The default of [`BakeOptions::supersampling`]: 4 reads per sub-triangle, 2 per side.
///
/// Why 2: micro-triangles are then half a lattice spacing wide, and the rule that raises `S`
/// on faces wider than their lattice keeps them within a texel. On the conformance bake report
/// (a globe, BoxTextured, the spider) `S = 4` changed no PSNR by more than 0.5 dB and took 2 to
/// 3.5 times as long.
pub const DEFAULT_SUPERSAMPLING: u32 = 2;

/// The default of [`BakeOptions::max_supersampling`].
pub const DEFAULT_MAX_SUPERSAMPLING: u32 = 32;

/// The largest supersampling accepted (a face then reads `65 536 R^2` texels).
pub const MAX_SUPERSAMPLING: u32 = 256;

/// The faces integrated between two writes of their interior colors (bounds the memory held
/// for them): faces are taken until their interior samples pass this many.
const BATCH_SAMPLES: u64 = 1 << 20;

/// How to choose each face's resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResolutionChoice {
    /// Every face at this `R` (a power of two, `1 ..= 8192`).
    Fixed(u32),
    /// Per face from texel density (see the [module docs](self)), at most `max` (a power of
    /// two, `1 ..= 8192`), then lowered until the mesh colors take at most `budget_bytes`
    /// (as [`MeshColors::heap_bytes`] counts them), when given.
    Auto {
        /// The largest `R` a face gets.
        max: u32,
        /// The most bytes the mesh colors may take.
        budget_bytes: Option<u64>,
    },
}

impl Default for ResolutionChoice {
    /// `Auto { max: 256, budget_bytes: None }`.
    fn default() -> Self {
        ResolutionChoice::Auto {
            max: 256,
            budget_bytes: None,
        }
    }
}

/// What the colors come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BakeSource {
    /// The base color: factor times texture (through the face's UVs) times vertex colors, each
    /// where present (see the [module docs](self)).
    #[default]
    Texture,
    /// The per-corner vertex colors alone, interpolated across each face; a face without them
    /// takes its material's base color factor (counted in [`BakeStats::faces_without_colors`]).
    /// The asset must have vertex colors.
    VertexColors,
}

/// How to bake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BakeOptions {
    /// Per-face resolution.
    pub resolution: ResolutionChoice,
    /// The source of the colors.
    pub source: BakeSource,
    /// Micro-triangles per sub-triangle side, `S` (`1 ..=` [`MAX_SUPERSAMPLING`]); each
    /// sample's footprint is read at `S^2` points per sub-triangle it covers. Default
    /// [`DEFAULT_SUPERSAMPLING`].
    pub supersampling: u32,
    /// The most a textured face's `S` is raised to so that micro-triangles are at most a texel
    /// wide (`1 ..=` [`MAX_SUPERSAMPLING`]; below `supersampling` it raises nothing). Default
    /// [`DEFAULT_MAX_SUPERSAMPLING`].
    pub max_supersampling: u32,
    /// Threads (`0`: the machine's available parallelism). The result does not depend on it.
    pub threads: usize,
    /// Size limits for everything the bake allocates (the topology and mesh colors carry them).
    pub limits: Limits,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            resolution: ResolutionChoice::default(),
            source: BakeSource::default(),
            supersampling: DEFAULT_SUPERSAMPLING,
            max_supersampling: DEFAULT_MAX_SUPERSAMPLING,
            threads: 0,
            limits: Limits::DEFAULT,
        }
    }
}

/// What a bake did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BakeStats {
    /// Colors stored ([`MeshColors::stored_samples`]).
    pub samples: u64,
    /// Entry `k`: the faces of `R = 2^k`.
    pub faces_by_resolution: [u32; 14],
    /// Stored samples on a seam: a vertex or edge whose faces read the source differently
    /// there (different UVs or material, or, baking vertex colors, different corner colors);
    /// each took the area-weighted mean of its sides.
    pub seam_samples: u64,
    /// Edges on a seam.
    pub seam_edges: u32,
    /// Vertices on a seam.
    pub seam_vertices: u32,
    /// Bilinear reads of a source texture.
    pub lookups: u64,
    /// Texels read (4 per lookup).
    pub texels_read: u64,
    /// Faces read through a texture.
    pub faces_textured: u32,
    /// Faces whose material has a texture but that have no UVs (baked without the texture).
    pub faces_without_uvs: u32,
    /// [`BakeSource::VertexColors`]: faces without vertex colors (baked at their material's
    /// factor).
    pub faces_without_colors: u32,
    /// Faces whose color is one constant (no texture, no vertex colors).
    pub faces_constant: u32,
    /// The largest supersampling `S` any face was integrated with.
    pub max_supersampling_used: u32,
    /// How many times [`ResolutionChoice::Auto`]'s budget halved the largest faces.
    pub budget_halvings: u32,
    /// Bytes of the mesh colors ([`MeshColors::heap_bytes`]).
    pub mesh_color_bytes: u64,
    /// Bytes of the source images the faces read, as 8-bit RGBA (`4 W H` each, once per image).
    pub source_texture_bytes: u64,
}

/// The result of [`bake`].
#[derive(Debug, Clone, PartialEq)]
pub struct Baked {
    /// The mesh colors, on the asset's faces and positions (face `f` is `asset.faces[f]`).
    pub colors: MeshColors,
    /// What was done.
    pub stats: BakeStats,
}

/// What can go wrong in a bake. Nothing panics on a bad asset or option.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BakeError {
    /// The core refused the mesh or the colors: an empty mesh, a face with a vertex out of
    /// range or repeated, a resolution past [`Resolution::MAX`], a non-finite position, a
    /// structure over the [`Limits`], a color past [`meshcolors::limits::MAX_COLOR`].
    #[error(transparent)]
    Core(#[from] meshcolors::Error),
    /// An option out of its range.
    #[error("bake option {what}: {reason}")]
    InvalidOption {
        /// The option.
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A per-face list of the asset whose length is not the face count.
    #[error("{what}: {actual} entries for {expected} faces")]
    LengthMismatch {
        /// The list.
        what: &'static str,
        /// The face count.
        expected: usize,
        /// Its length.
        actual: usize,
    },
    /// A face's texture coordinate is NaN or infinite.
    #[error("face {face}: the texture coordinate of corner {corner} is not finite")]
    NonFiniteUv {
        /// The face.
        face: u32,
        /// Its corner, 0 to 2.
        corner: u8,
    },
    /// A face's vertex color is NaN or infinite.
    #[error("face {face}: the vertex color of corner {corner} is not finite")]
    NonFiniteColor {
        /// The face.
        face: u32,
        /// Its corner, 0 to 2.
        corner: u8,
    },
    /// A material's base color factor is NaN or infinite.
    #[error("material {material}: the base color factor is not finite")]
    NonFiniteFactor {
        /// The material.
        material: u32,
    },
    /// A face names a material the asset does not have.
    #[error("face {face} uses material {material}, but the asset has {materials}")]
    MaterialOutOfRange {
        /// The face.
        face: u32,
        /// The material index.
        material: u32,
        /// The number of materials.
        materials: usize,
    },
    /// A material names an image the asset does not have.
    #[error("material {material} uses image {image}, but the asset has {images}")]
    ImageOutOfRange {
        /// The material.
        material: u32,
        /// The image index.
        image: u32,
        /// The number of images.
        images: usize,
    },
    /// An image that cannot be read as a texture.
    #[error("image {name}: {reason}")]
    BadImage {
        /// Its name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// [`BakeSource::VertexColors`] on an asset without vertex colors.
    #[error("the asset has no vertex colors to bake")]
    NoVertexColors,
    /// The budget of [`ResolutionChoice::Auto`] is below the mesh colors of every face at
    /// `R = 1`.
    #[error(
        "mesh colors need at least {minimum} bytes (every face at R = 1), over the budget of {budget}"
    )]
    BudgetTooSmall {
        /// The budget.
        budget: u64,
        /// The bytes at `R = 1`.
        minimum: u64,
    },
}

fn invalid(what: &'static str, reason: impl Into<String>) -> BakeError {
    BakeError::InvalidOption {
        what,
        reason: reason.into(),
    }
}

impl BakeOptions {
    fn validate(&self) -> Result<(), BakeError> {
        for (what, s) in [
            ("supersampling", self.supersampling),
            ("max_supersampling", self.max_supersampling),
        ] {
            if !(1..=MAX_SUPERSAMPLING).contains(&s) {
                return Err(invalid(
                    what,
                    format!("{s} is outside 1..={MAX_SUPERSAMPLING}"),
                ));
            }
        }
        match self.resolution {
            ResolutionChoice::Fixed(r) => Resolution::new(r).map(|_| ()),
            ResolutionChoice::Auto { max, .. } => Resolution::new(max).map(|_| ()),
        }?;
        Ok(())
    }
}

/// Where a face reads its texture: which decoded texture, through which UVs.
struct FaceTexture {
    /// Index into the decoded textures.
    texture: usize,
    uv: [glam::Vec2; 3],
}

/// The per-face inputs, checked.
struct Inputs {
    /// Per face: factor, texture, vertex colors.
    factor: Vec<Vec4>,
    texture: Vec<Option<FaceTexture>>,
    colors: Vec<Option<[DVec4; 3]>>,
    /// Decoded textures, one per (image, wrap) pair in use.
    textures: Vec<LinearTexture>,
    /// For seams: what a face reads at each corner, compared bit for bit.
    corner_key: Vec<[[u32; 5]; 3]>,
    stats: BakeStats,
}

/// Checks the asset's per-face lists and gathers what each face reads.
fn gather(asset: &Asset, options: &BakeOptions) -> Result<Inputs, BakeError> {
    let nf = asset.faces.len();
    let check_len = |what, len: usize| {
        if len == nf {
            Ok(())
        } else {
            Err(BakeError::LengthMismatch {
                what,
                expected: nf,
                actual: len,
            })
        }
    };
    check_len("face materials", asset.face_material.len())?;
    if let Some(u) = &asset.face_uvs {
        check_len("face UVs", u.len())?;
    }
    if let Some(c) = &asset.face_colors {
        check_len("face colors", c.len())?;
    }
    for (m, mat) in asset.materials.iter().enumerate() {
        if !mat.base_color.is_finite() {
            return Err(BakeError::NonFiniteFactor { material: m as u32 });
        }
        if let Some(t) = &mat.base_color_texture
            && t.image as usize >= asset.images.len()
        {
            return Err(BakeError::ImageOutOfRange {
                material: m as u32,
                image: t.image,
                images: asset.images.len(),
            });
        }
    }
    let mut inputs = Inputs {
        factor: Vec::with_capacity(nf),
        texture: Vec::with_capacity(nf),
        colors: Vec::with_capacity(nf),
        textures: Vec::new(),
        corner_key: Vec::with_capacity(nf),
        stats: BakeStats::default(),
    };
    // (image, wrap) -> index into `textures`.
    let mut decoded: Vec<((u32, [crate::Wrap; 2]), usize)> = Vec::new();
    let mut images_read: Vec<u32> = Vec::new();
    let vertex_colors = options.source == BakeSource::VertexColors;
    if vertex_colors && asset.face_colors.is_none() {
        return Err(BakeError::NoVertexColors);
    }
    for f in 0..nf {
        let face = f as u32;
        let material = match asset.face_material[f] {
            Some(m) if m as usize >= asset.materials.len() => {
                return Err(BakeError::MaterialOutOfRange {
                    face,
                    material: m,
                    materials: asset.materials.len(),
                });
            }
            Some(m) => Some((m, &asset.materials[m as usize])),
            None => None,
        };
        let factor = material.map_or(Vec4::ONE, |(_, m)| m.base_color);
        let colors = match asset.face_colors.as_ref().and_then(|c| c[f]) {
            Some(c) => {
                if let Some(k) = c.iter().position(|x| !x.is_finite()) {
                    return Err(BakeError::NonFiniteColor {
                        face,
                        corner: k as u8,
                    });
                }
                Some(c.map(|x| x.as_dvec4()))
            }
            None => None,
        };
        let uvs = asset.face_uvs.as_ref().and_then(|u| u[f]);
        let mut key = [[0u32; 5]; 3];
        if vertex_colors {
            if colors.is_none() {
                inputs.stats.faces_without_colors += 1;
            }
            for (k, key) in key.iter_mut().enumerate() {
                let c = colors.map_or(factor, |c| c[k].as_vec4());
                *key = [
                    1,
                    c.x.to_bits(),
                    c.y.to_bits(),
                    c.z.to_bits(),
                    c.w.to_bits(),
                ];
            }
            inputs
                .factor
                .push(if colors.is_some() { Vec4::ONE } else { factor });
            inputs.texture.push(None);
            inputs.colors.push(colors);
        } else {
            let tex_ref = material.and_then(|(m, mat)| mat.base_color_texture.map(|t| (m, t)));
            let texture = match (tex_ref, uvs) {
                (Some((_, t)), Some(uv)) => {
                    for (k, p) in uv.iter().enumerate() {
                        if !p.is_finite() {
                            return Err(BakeError::NonFiniteUv {
                                face,
                                corner: k as u8,
                            });
                        }
                    }
                    let id = (t.image, t.wrap);
                    let index = match decoded.iter().find(|(k, _)| *k == id) {
                        Some(&(_, n)) => n,
                        None => {
                            let img = &asset.images[t.image as usize];
                            let tex = LinearTexture::from_image(img, t.wrap, &options.limits)?;
                            if !images_read.contains(&t.image) {
                                images_read.push(t.image);
                                inputs.stats.source_texture_bytes +=
                                    4 * u64::from(img.width) * u64::from(img.height);
                            }
                            inputs.textures.push(tex);
                            decoded.push((id, inputs.textures.len() - 1));
                            inputs.textures.len() - 1
                        }
                    };
                    inputs.stats.faces_textured += 1;
                    Some(FaceTexture { texture: index, uv })
                }
                (Some(_), None) => {
                    inputs.stats.faces_without_uvs += 1;
                    None
                }
                (None, _) => None,
            };
            let m = material.map_or(u32::MAX, |(m, _)| m);
            for (k, key) in key.iter_mut().enumerate() {
                let uv = texture.as_ref().map_or([0.0; 2], |t| t.uv[k].to_array());
                // A vertex color that differs is a seam too.
                let c = colors.map_or(0, |c| {
                    let c = c[k].as_vec4();
                    c.x.to_bits()
                        ^ c.y.to_bits().rotate_left(8)
                        ^ c.z.to_bits().rotate_left(16)
                        ^ c.w.to_bits().rotate_left(24)
                });
                *key = [m, uv[0].to_bits(), uv[1].to_bits(), c, 0];
            }
            inputs.factor.push(factor);
            inputs.texture.push(texture);
            inputs.colors.push(colors);
        }
        inputs.corner_key.push(key);
    }
    Ok(inputs)
}

/// Each face's level.
fn face_levels(
    asset: &Asset,
    topo: &Topology,
    inputs: &Inputs,
    choice: ResolutionChoice,
    stats: &mut BakeStats,
) -> Result<Vec<u8>, BakeError> {
    match choice {
        ResolutionChoice::Fixed(r) => {
            let k = Resolution::new(r)?.log2();
            Ok(vec![k; asset.faces.len()])
        }
        ResolutionChoice::Auto { max, budget_bytes } => {
            let max_k = Resolution::new(max)?.log2();
            let mut ks: Vec<u8> = inputs
                .texture
                .iter()
                .map(|t| {
                    t.as_ref().map_or(0, |t| {
                        let tex = &inputs.textures[t.texture];
                        let p = texel_uvs(t.uv, tex);
                        let area = 0.5 * (p[1] - p[0]).perp_dot(p[2] - p[0]).abs();
                        density::density_level(area, max_k)
                    })
                })
                .collect();
            if let Some(b) = budget_bytes {
                stats.budget_halvings = density::fit_budget(topo, &mut ks, b)?;
            }
            Ok(ks)
        }
    }
}

/// A face's UVs in texel units of `tex`.
fn texel_uvs(uv: [glam::Vec2; 3], tex: &LinearTexture) -> [DVec2; 3] {
    let s = DVec2::new(f64::from(tex.width()), f64::from(tex.height()));
    uv.map(|p| p.as_dvec2() * s)
}

/// The supersampling of a face: `base`, raised on a textured face so that micro-triangles
/// are at most a texel long along its longest UV edge, at most `cap` (never below `base`).
fn face_supersampling(uv: Option<&[DVec2; 3]>, r: u32, base: u32, cap: u32) -> u32 {
    let Some(p) = uv else { return base };
    let longest = [p[1] - p[0], p[2] - p[1], p[0] - p[2]]
        .iter()
        .map(|d| d.length())
        .fold(0.0f64, f64::max);
    let need = (longest / f64::from(r)).ceil();
    if need > f64::from(cap) {
        base.max(cap)
    } else {
        base.max(need as u32)
    }
}

/// Stored samples on seams: per edge, whether its faces read it alike; per vertex, likewise.
fn seams(topo: &Topology, keys: &[[[u32; 5]; 3]], edge_k: &[u8], stats: &mut BakeStats) {
    // What face f reads at its corner c.
    let key = |f: u32, c: usize| keys[f as usize][c];
    let mut vertex_key: Vec<Option<[u32; 5]>> = vec![None; topo.vertex_count() as usize];
    let mut vertex_seam = vec![false; topo.vertex_count() as usize];
    for f in 0..topo.face_count() {
        for (c, v) in topo.face(f).into_iter().enumerate() {
            let k = key(f, c);
            match vertex_key[v as usize] {
                None => vertex_key[v as usize] = Some(k),
                Some(old) if old != k => vertex_seam[v as usize] = true,
                Some(_) => {}
            }
        }
    }
    for e in 0..topo.edge_count() {
        let [lo, _] = topo.edge(e);
        // The keys at the edge's (lo, hi) ends, as each face sees them.
        let ends = |&(f, l): &(u32, u8)| {
            let (a, b) = (l as usize, (l as usize + 1) % 3);
            if topo.face(f)[a] == lo {
                (key(f, a), key(f, b))
            } else {
                (key(f, b), key(f, a))
            }
        };
        let faces = topo.edge_faces(e);
        let first = faces.first().map(ends);
        if faces.iter().map(ends).any(|k| Some(k) != first) {
            stats.seam_edges += 1;
            stats.seam_samples += (1u64 << edge_k[e as usize]) - 1;
        }
    }
    for &s in &vertex_seam {
        if s {
            stats.seam_vertices += 1;
            stats.seam_samples += 1;
        }
    }
}

/// The sums of one vertex or edge sample over the faces around it: `sum coeff * int psi T`
/// and `sum coeff * int psi`, each face scaled by its area.
type Sum = [f64; 5];

fn add(acc: &mut Sum, n: DVec4, d: f64) {
    acc[0] += n.x;
    acc[1] += n.y;
    acc[2] += n.z;
    acc[3] += n.w;
    acc[4] += d;
}

fn mean(acc: &Sum) -> Color {
    let d = acc[4];
    Color::new(
        (acc[0] / d) as f32,
        (acc[1] / d) as f32,
        (acc[2] / d) as f32,
        (acc[3] / d) as f32,
    )
}

/// Accumulators of the shared (vertex and edge) samples.
struct Shared {
    vertex: Vec<Sum>,
    edge: Vec<Sum>,
    edge_start: Vec<u64>,
}

impl Shared {
    /// Adds face `f`'s boundary point `(i, j)` to the samples it is made of.
    #[allow(clippy::too_many_arguments, reason = "one point's whole context")]
    fn scatter(
        &mut self,
        topo: &Topology,
        edge_k: &[u8],
        f: u32,
        kf: u8,
        i: u32,
        j: u32,
        n: DVec4,
        d: f64,
    ) {
        let r = 1u32 << kf;
        let v = topo.face(f);
        let (local, p) = if i == 0 && j == 0 {
            return add(&mut self.vertex[v[0] as usize], n, d);
        } else if i == r {
            return add(&mut self.vertex[v[1] as usize], n, d);
        } else if j == r {
            return add(&mut self.vertex[v[2] as usize], n, d);
        } else if j == 0 {
            (0, i)
        } else if i + j == r {
            (1, j)
        } else {
            (2, r - j)
        };
        let fe = topo.face_edges(f)[local];
        let index = if fe.reversed { r - p } else { p };
        let ke = edge_k[fe.edge as usize];
        let s = kf - ke;
        let (q, rem) = (index >> s, index & ((1 << s) - 1));
        let [lo, hi] = topo.edge(fe.edge);
        let re = 1u32 << ke;
        let start = self.edge_start[fe.edge as usize] as usize;
        let to = |q: u32, w: f64, this: &mut Shared| {
            let acc = if q == 0 {
                &mut this.vertex[lo as usize]
            } else if q == re {
                &mut this.vertex[hi as usize]
            } else {
                &mut this.edge[start + q as usize - 1]
            };
            add(acc, n * w, d * w);
        };
        if rem == 0 {
            to(q, 1.0, self);
        } else {
            // The edge rule: the face's point is the linear interpolation of the edge's
            // samples q and q + 1, so its hat counts for both with these weights (exact).
            let t = f64::from(rem) / f64::from(1u32 << s);
            to(q, 1.0 - t, self);
            to(q + 1, t, self);
        }
    }
}

/// Bakes mesh colors from `asset` (see the [module docs](self)).
///
/// Errors: [`BakeError`]; nothing is returned half-baked.
pub fn bake(asset: &Asset, options: &BakeOptions) -> Result<Baked, BakeError> {
    options.validate()?;
    let nv = u32::try_from(asset.positions.len()).map_err(|_| meshcolors::Error::TooLarge {
        what: "vertex count",
        size: asset.positions.len() as u64,
        limit: u64::from(u32::MAX),
    })?;
    let topo = Topology::with_limits(&asset.faces, nv, options.limits)?;
    if let Some(v) = asset.positions.iter().position(|p| !p.is_finite()) {
        return Err(meshcolors::Error::NonFinite {
            what: "vertex position",
            index: v,
        }
        .into());
    }
    let mut inputs = gather(asset, options)?;
    let mut stats = std::mem::take(&mut inputs.stats);
    let face_k = face_levels(asset, &topo, &inputs, options.resolution, &mut stats)?;
    let edge_k = density::edge_levels(&topo, &face_k);
    let vertex_k = density::vertex_levels(&topo, &face_k);
    let res: Vec<Resolution> = face_k
        .iter()
        .map(|&k| Resolution::from_log2(k))
        .collect::<Result<_, _>>()?;
    let topo = Arc::new(topo);
    let mut colors = MeshColors::with_shared(topo.clone(), &res)?;
    seams(&topo, &inputs.corner_key, &edge_k, &mut stats);

    // The shared samples' sums.
    let limits = options.limits;
    const SUMS: &str = "bake sums (bytes)";
    let mut edge_start = limits.vec_with_capacity(SUMS, edge_k.len() as u64)?;
    let mut n_edge = 0u64;
    for &k in &edge_k {
        edge_start.push(n_edge);
        n_edge += (1u64 << k) - 1;
    }
    limits.check(SUMS, u64::from(nv) + n_edge, 40)?;
    let mut shared = Shared {
        vertex: limits.vec_filled(SUMS, u64::from(nv), [0.0; 5])?,
        edge: limits.vec_filled(SUMS, n_edge, [0.0; 5])?,
        edge_start,
    };

    // Per face: source, supersampling, area.
    let sources: Vec<FaceSource<'_>> = (0..asset.faces.len())
        .map(|f| FaceSource {
            factor: inputs.factor[f],
            texture: inputs.texture[f].as_ref().map(|t| {
                let tex = &inputs.textures[t.texture];
                (tex, texel_uvs(t.uv, tex))
            }),
            colors: inputs.colors[f],
        })
        .collect();
    let supersampling: Vec<u32> = sources
        .iter()
        .zip(&face_k)
        .map(|(s, &k)| {
            if s.is_constant() {
                options.supersampling
            } else {
                face_supersampling(
                    s.texture.as_ref().map(|t| &t.1),
                    1 << k,
                    options.supersampling,
                    options.max_supersampling,
                )
            }
        })
        .collect();
    let area: Vec<f64> = asset
        .faces
        .iter()
        .map(|t| {
            let p = t.map(|v| asset.positions[v as usize].as_dvec3());
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
        })
        .collect();
    // A face of zero area would weigh nothing; give it a weight far below any real face's, so
    // that a sample only such faces touch still gets their mean.
    let largest = area.iter().copied().fold(0.0f64, f64::max);
    let floor = if largest > 0.0 {
        largest * 2f64.powi(-100)
    } else {
        1.0
    };
    let mut patterns: Vec<(u32, Vec<[f64; 3]>)> = Vec::new();
    for &s in &supersampling {
        if !patterns.iter().any(|(p, _)| *p == s) {
            patterns.push((s, micro_pattern(s)));
        }
    }
    let pattern = |s: u32| {
        patterns
            .iter()
            .find(|(p, _)| *p == s)
            .map_or(&[][..], |(_, v)| v.as_slice())
    };

    // Batches of faces: integrated in parallel, stored in face order.
    let nf = asset.faces.len();
    let mut f0 = 0;
    while f0 < nf {
        let mut f1 = f0;
        let mut batch = 0u64;
        while f1 < nf && (f1 == f0 || batch < BATCH_SAMPLES) {
            batch += Resolution::from_log2(face_k[f1]).map_or(0, |r| r.interior_samples());
            f1 += 1;
        }
        limits.check("bake interior colors (bytes)", batch, 16)?;
        let sums: Vec<FaceSums> = par::map(f1 - f0, options.threads, |n| {
            let f = f0 + n;
            let s = supersampling[f];
            integrate(&sources[f], 1 << face_k[f], s, pattern(s))
        });
        for (n, sum) in sums.into_iter().enumerate() {
            let f = (f0 + n) as u32;
            let kf = face_k[f as usize];
            let r = 1u32 << kf;
            let s = f64::from(supersampling[f as usize]);
            let a = area[f as usize].max(floor);
            // int psi T dA = (A / (3 R^2)) (sum w T) / S^3 and int psi dA = (A / (3 R^2)) t:
            // each micro-triangle has area A / (R^2 S^2), each weight is w / (3 S).
            let unit = a / (3.0 * f64::from(r) * f64::from(r));
            let per_weight = unit / (s * s * s);
            for b in &sum.boundary {
                shared.scatter(
                    &topo,
                    &edge_k,
                    f,
                    kf,
                    b.i,
                    b.j,
                    b.weighted * per_weight,
                    unit * f64::from(b.touches),
                );
            }
            let mut it = sum.interior.into_iter();
            for j in 1..r {
                for i in 1..r - j {
                    if let Some(c) = it.next() {
                        colors.set(f, i, j, c)?;
                    }
                }
            }
            stats.lookups += sum.lookups;
            stats.max_supersampling_used = stats.max_supersampling_used.max(s as u32);
        }
        f0 = f1;
    }

    // The shared samples, set through a face of their own level.
    let mut vertex_site: Vec<Option<(u32, u32, u32)>> = vec![None; nv as usize];
    for f in 0..topo.face_count() {
        let kf = face_k[f as usize];
        let r = 1u32 << kf;
        for (c, v) in topo.face(f).into_iter().enumerate() {
            let site = &mut vertex_site[v as usize];
            if site.is_none() && vertex_k[v as usize] == kf {
                let (i, j) = [(0, 0), (r, 0), (0, r)][c];
                *site = Some((f, i, j));
            }
        }
    }
    for (v, site) in vertex_site.iter().enumerate() {
        if let Some((f, i, j)) = *site {
            colors.set(f, i, j, mean(&shared.vertex[v]))?;
        }
    }
    for e in 0..topo.edge_count() {
        let ke = edge_k[e as usize];
        let re = 1u32 << ke;
        let Some(&(f, l)) = topo
            .edge_faces(e)
            .iter()
            .find(|&&(f, _)| face_k[f as usize] == ke)
        else {
            continue;
        };
        let reversed = topo.face_edges(f)[l as usize].reversed;
        let start = shared.edge_start[e as usize] as usize;
        for q in 1..re {
            let p = if reversed { re - q } else { q };
            let (i, j) = match l {
                0 => (p, 0),
                1 => (re - p, p),
                _ => (0, re - p),
            };
            colors.set(f, i, j, mean(&shared.edge[start + q as usize - 1]))?;
        }
    }

    for &k in &face_k {
        stats.faces_by_resolution[k as usize] += 1;
    }
    stats.faces_constant = sources.iter().filter(|s| s.is_constant()).count() as u32;
    stats.texels_read = 4 * stats.lookups;
    stats.samples = colors.stored_samples();
    stats.mesh_color_bytes = colors.heap_bytes();
    Ok(Baked { colors, stats })
}
