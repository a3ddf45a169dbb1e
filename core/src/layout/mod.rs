//! The seed's 2D texture layout: mesh colors copied into texel blocks so that texture hardware
//! can filter them (Yuksel 2016), with every mip level down to vertex colors.
//!
//! # What goes where
//! - Each face's samples at level `l` (resolution `r = 2^l`) are copied into a right-triangle
//!   block: sample `(i, j)` sits on the centre of texel `P0 + i a_i + j a_j`, where `P0` is the
//!   texel of `v0` and `a_i`, `a_j` are integer steps (perpendicular unit steps, `v1` along
//!   `a_i` and `v2` along `a_j`, except in a [`Packing::Quad`]). Vertex and edge samples are
//!   duplicated into every block that uses them.
//! - Beyond the diagonal (the edge `v1 v2`), texel `(i, j)` with `i + j = r + 1` holds the
//!   correction `c3 = c1 + c2 - c0` of the cell it closes (`c1 = (i, j-1)`, `c2 = (i-1, j)`,
//!   `c0 = (i-1, j-1)`): bilinear filtering of a cell cut by the diagonal is then the exact
//!   linear interpolant, and on the diagonal a function of the two edge samples only, which is
//!   what the face across that edge computes. Corrections are formed from the samples *as the
//!   format stores them*, so they are exact whenever the format can hold them.
//! - [`Packing::Block`]: one `(r+1) x (r+1)` block per face. [`Packing::Paired`]: two faces
//!   of equal resolution share an `(r+1) x (r+4)` rectangle, the second rotated by 180 degrees;
//!   the `+4` keeps the two diagonals and their corrections apart. [`Packing::Quad`]: two
//!   adjacent faces share an `(r+1) x (r+1)` quad across their common edge, with no
//!   corrections there (the right angle of each is the corner opposite that edge, so `v0` is
//!   not always at the block corner: [`FaceFrame`] gives the steps).
//! - Faces are sorted by resolution, largest first, and their slots filled row by row, page by
//!   page. A face of resolution `R = 2^k` has levels `0..=k` only; a query for a finer level
//!   reads level `k` ([`TextureLayout::texel_coord`] clamps).
//!
//! # Coordinates (what a shader replicates)
//! Texel coordinates are **non-normalised, in texels**, with texel centres at `+0.5`: texel
//! `(x, y)` covers `[x, x+1) x [y, y+1)` and its centre is `(x + 0.5, y + 0.5)`. Rows go along
//! `x`, so texel `(x, y)` of a `w`-wide image is element `y * w + x` of its texel slice.
//!
//! Every corner `c` of a face has one 4D coordinate `(u0_c, u_delta_c)`
//! ([`TextureLayout::corner_coords`]), and level `l` (absolute: resolution `2^l`, `0` = vertex
//! colors, the seed's "0 is the coarsest") is read at `u_l = 2^l u0 + u_delta`, plus the
//! level's offset in the atlas ([`TextureLayout::level_offset`]). Interpolating the corners'
//! coordinates with the barycentrics gives the point's texel coordinate, which is what a
//! rasteriser does with them as vertex attributes.
//!
//! For a query, interpolating large coordinates in `f32` loses bits, so the layout defines
//! the coordinate from the face's [`FaceFrame`] (corner 0's 4D coordinate and the two steps),
//! in `f32`, in this order ([`TextureLayout::texel_coord`] is the reference):
//!
//! ```text
//! l     = min(level, frame.max_level)         r = 2^l (exact)
//! b     = max(bary, 0);  if max(b) >= 2^64 { b = b * 2^-64 }   (filter::clamp_weights)
//! s     = b0 + b1 + b2                        (left to right)
//! x     = r * b1 / s;    if x > r { x = r }
//! y     = r * b2 / s;    if y > r - x { y = r - x }
//! base  = (r * frame.u0 + frame.delta) + level_offset[l]      (exact: integers + 0.5)
//! uv    = (base + x * frame.axis_i) + y * frame.axis_j
//! ```
//!
//! `x` and `y` are the same numbers [`crate::filter::locate`] forms; the steps are `0` or `+-1`
//! per component. In [`Packing::Block`] and [`Packing::Paired`] one of the two steps is `0` in
//! each component, so `uv` is one rounding away from exact; in a [`Packing::Quad`] a face whose
//! `v0` is not the right angle has one diagonal step, and `uv` two roundings.
//!
//! # Pages and levels
//! A page is one layer of a 2D array texture; every page has the same size.
//! - [`LevelPlacement::Tight`]: each level is its own rectangle of the page (an atlas), at
//!   [`TextureLayout::level_offset`]; level `l` is more than half level `l + 1`, which is why
//!   a hardware mip chain cannot hold it. The texture has one mip level; a shader adds the
//!   offset and samples that level.
//! - [`LevelPlacement::Halving`]: an ordinary mip chain, hardware mip `m = max_level - l` holds
//!   level `l` at offset `(0, 0)`; mip 0 is enlarged until the coarsest level fits after
//!   halving, which wastes texels (reported by [`TextureLayout::memory`]). Normalised
//!   coordinates are `uv / level_size(l)`.
//!
//! # Unsigned formats
//! `c1 + c2 - c0` lies in `[-1, 2]` for colors in `[0, 1]`. [`UnormStrategy`] says what
//! happens to a correction `Rgba8Unorm` cannot hold; the layout counts what it did
//! ([`LayoutStats`]). With [`UnormStrategy::ScaleBias`], texels hold `(c - bias) / scale`
//! and a shader computes `bias + scale * filtered` ([`TextureLayout::decode`]).
//!
//! # Memory
//! [`TextureLayout::memory`] counts texels per level, allocated bytes per format, and the
//! ratio to the shared storage. On a closed mesh at `R = 16` with every level (measured by
//! `backend-cpu/examples/layout_report.rs`, icosphere of 1280 faces), per shared sample:
//!
//! | packing | used texels | level rectangles | tight atlas | halving chain |
//! |---|---|---|---|---|
//! | [`Packing::Block`] | 1.48 | 2.39 | 2.59 | 8.0 |
//! | [`Packing::Paired`] | 1.48 | 1.51 | 1.60 | 10.0 |
//! | [`Packing::Quad`] | 1.21 | 1.23 | 1.34 | 4.1 |
//!
//! 1.48 is the floor of any layout with one triangle and its corrections per block: every
//! vertex is copied about 6 times and every edge twice, which weighs most at the coarse
//! levels (at `R = 1` a face needs 4 texels for half a shared sample). Paired rectangles add 2
//! texels per slot per level. Quads drop the corrections and store each shared diagonal once,
//! at a price in accuracy: the cells across the diagonal span a mesh edge, which is bent in
//! 3D, so their bilinear error is first order in the dihedral angle (measured: max error
//! 0.18 against 0.06 for paired on smooth colors). A halving chain must make mip 0
//! `2^max_level` times the coarsest level.
//!
//! # Current state
//! All three packings, both placements, pages, all three formats and the three UNORM
//! strategies are complete and tested (`core/tests/layout.rs`). Not done: a global adjustment
//! of the shared colors that would let [`UnormStrategy::Adjust`] avoid clamping at the
//! diagonals' ends.

mod pack;
mod texel;

use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};

pub use texel::{F16_MAX, f16_bits_to_f32, f32_to_f16_bits};

use crate::{Color, Error, Limits, MipChain, TexelFormat, Topology};
use pack::Geometry;

/// How faces share texel rectangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Packing {
    /// One `(r+1) x (r+1)` block per face: `2 (r+1)^2 / r^2` texels per shared sample.
    Block,
    /// Two faces of equal resolution per `(r+1) x (r+4)` rectangle.
    Paired,
    /// Two *adjacent* faces of equal resolution per `(r+1) x (r+1)` quad, their shared edge on
    /// the quad's diagonal (faces left without a partner, a few percent on a closed mesh, get a
    /// block of their own). No correction texels: the cells cut by the shared diagonal are read
    /// bilinearly from both faces' samples, so the two faces agree along it (they read the
    /// same texels) but the color there is not the edge's linear interpolant (off by a quarter
    /// of the cell's mixed difference, which across a bent edge is first order).
    Quad,
}

impl Packing {
    /// Both packings.
    pub const ALL: [Packing; 3] = [Packing::Block, Packing::Paired, Packing::Quad];

    /// `"block"` or `"paired"`.
    pub const fn name(self) -> &'static str {
        match self {
            Packing::Block => "block",
            Packing::Paired => "paired",
            Packing::Quad => "quad",
        }
    }
}

/// Where the mip levels go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LevelPlacement {
    /// Tight levels (each more than half the next), all in one atlas at per-level offsets.
    Tight,
    /// A standard halving mip chain in one ordinary mipmapped texture.
    Halving,
}

impl LevelPlacement {
    /// Both placements.
    pub const ALL: [LevelPlacement; 2] = [LevelPlacement::Tight, LevelPlacement::Halving];

    /// `"tight"` or `"halving"`.
    pub const fn name(self) -> &'static str {
        match self {
            LevelPlacement::Tight => "tight",
            LevelPlacement::Halving => "halving",
        }
    }
}

/// What [`TexelFormat::Rgba8Unorm`] does with values outside `[0, 1]`, above all the
/// corrections `c1 + c2 - c0` beyond each diagonal. Ignored by the float formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UnormStrategy {
    /// Clamp every texel to `[0, 1]`. A clamped correction leaves a seam along the diagonal
    /// of up to a quarter of the clamped amount.
    Clamp,
    /// Move the sample `c0` inside the face, minimally per channel, so that `c1 + c2 - c0` is
    /// in `[0, 1]`: a seam-free change, paid as error inside the face. Where `c0` is itself on
    /// an edge (the two end cells of every diagonal, and every cell at `r <= 2`), moving it
    /// would open a seam on that other edge, so the correction is clamped there instead.
    Adjust,
    /// Store `(c - bias) / scale` with `bias` and `scale` per channel chosen (over the whole
    /// layout) so that every sample and correction fits, and undo it after filtering
    /// ([`TextureLayout::decode`]). Seam-free; the quantisation step grows by `scale`.
    ScaleBias,
}

impl UnormStrategy {
    /// All strategies.
    pub const ALL: [UnormStrategy; 3] = [
        UnormStrategy::Clamp,
        UnormStrategy::Adjust,
        UnormStrategy::ScaleBias,
    ];

    /// `"clamp"`, `"adjust"` or `"scale-bias"`.
    pub const fn name(self) -> &'static str {
        match self {
            UnormStrategy::Clamp => "clamp",
            UnormStrategy::Adjust => "adjust",
            UnormStrategy::ScaleBias => "scale-bias",
        }
    }
}

/// How to build a [`TextureLayout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LayoutOptions {
    /// How faces share rectangles.
    pub packing: Packing,
    /// Where the levels go.
    pub placement: LevelPlacement,
    /// The texel format the texture will have; texels are rounded to it.
    pub format: TexelFormat,
    /// What `Rgba8Unorm` does with out-of-range values.
    pub unorm: UnormStrategy,
    /// The largest texture width and height (a device limit, e.g. `maxImageDimension2D`).
    pub max_dimension: u32,
}

impl Default for LayoutOptions {
    /// Paired, tight, `Rgba32Float`, clamp, 16384.
    fn default() -> Self {
        LayoutOptions {
            packing: Packing::Paired,
            placement: LevelPlacement::Tight,
            format: TexelFormat::Rgba32Float,
            unorm: UnormStrategy::Clamp,
            max_dimension: 16384,
        }
    }
}

/// Where one face lies in the layout: corner 0's 4D coordinate and the texel steps along
/// `i` (towards `v1`) and `j` (towards `v2`).
///
/// `repr(C)`, [`Pod`], 40 bytes, for a GPU storage buffer (WGSL: `struct { u0: vec2<f32>,
/// delta: vec2<f32>, axis_i: vec2<f32>, axis_j: vec2<f32>, page: u32, max_level: u32 }`).
/// Corner `c`'s 4D coordinate is `(u0 + 2^0 step_c, delta)` with `step_0 = 0`,
/// `step_1 = axis_i`, `step_2 = axis_j` (see [`TextureLayout::corner_coords`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FaceFrame {
    /// `u0` of corner 0 (`v0`): in units of `2^l` texels.
    pub u0: [f32; 2],
    /// `u_delta` of corner 0, in texels, including the `+0.5` of the texel centre.
    pub delta: [f32; 2],
    /// Texel step from sample `(i, j)` to `(i + 1, j)`.
    pub axis_i: [f32; 2],
    /// Texel step from sample `(i, j)` to `(i, j + 1)`.
    pub axis_j: [f32; 2],
    /// The page (array layer).
    pub page: u32,
    /// The face's finest absolute level, `log2 R`.
    pub max_level: u32,
}

/// What a hardware-path fragment filters: its face, the 4D coordinate `(u0, u_delta)` the
/// rasterizer interpolated from the face's [`TextureLayout::corner_coords`], and the lod the
/// fragment computed. The query of a hardware render, as the GPU backends read it back
/// (`fs_hw_query` / `fs_hw_face`) and the CPU texture-unit model filters it, so that a render's
/// sampling can be checked apart from its rasterization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoordQuery {
    /// The face.
    pub face: u32,
    /// `[u0.x, u0.y, u_delta.x, u_delta.y]`: level `l` reads `2^l u0 + u_delta` plus the
    /// level's offset.
    pub coord: [f32; 4],
    /// The level of detail, as in [`crate::Query::lod`].
    pub lod: f32,
}

impl CoordQuery {
    /// A pixel of the hardware path's query readback: `coord` the `fs_hw_query` target's
    /// pixel, `face_lod` the `fs_hw_face` one's (`(face, lod, 0, 1)`, `w = 1` where a fragment
    /// was drawn; the targets are cleared to `w = -1`). `None` where nothing was drawn. Without
    /// mips (`mips` false) every fragment reads its face's finest level, which a lod of `-inf`
    /// selects, so that is the lod returned.
    pub fn from_readback(coord: Color, face_lod: Color, mips: bool) -> Option<CoordQuery> {
        (face_lod.w == 1.0).then(|| CoordQuery {
            face: face_lod.x as u32,
            coord: coord.to_array(),
            lod: if mips { face_lod.y } else { f32::NEG_INFINITY },
        })
    }

    /// Checks the query against `layout`: a face it holds, a finite coordinate, a lod that is
    /// not NaN. Errors: [`Error::InvalidQuery`] with `index` and the reason.
    pub fn validate(&self, index: usize, layout: &TextureLayout) -> Result<(), Error> {
        let reason = if self.face as usize >= layout.frames().len() {
            "face id out of range"
        } else if !self.coord.iter().all(|c| c.is_finite()) {
            "4D coordinate is not finite"
        } else if self.lod.is_nan() {
            "lod is NaN"
        } else {
            return Ok(());
        };
        Err(Error::InvalidQuery { index, reason })
    }
}

/// A point's place in the layout, from [`TextureLayout::texel_coord`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TexelCoord {
    /// The page (array layer).
    pub page: u32,
    /// The absolute level read (after clamping to the face's finest).
    pub level: u8,
    /// The hardware mip level that holds it: 0 for [`LevelPlacement::Tight`],
    /// `max_level - level` for [`LevelPlacement::Halving`].
    pub mip: u8,
    /// Non-normalised texel coordinate in the image sampled (the atlas for tight levels, the
    /// mip image for a halving chain), texel centres at `+0.5`.
    pub uv: [f32; 2],
}

/// The affine map a shader applies after filtering: `color = bias + scale * filtered`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decode {
    /// Per channel factor.
    pub scale: [f32; 4],
    /// Per channel offset.
    pub bias: [f32; 4],
}

impl Decode {
    /// The identity.
    pub const IDENTITY: Decode = Decode {
        scale: [1.0; 4],
        bias: [0.0; 4],
    };

    /// Applies the map.
    #[inline]
    pub fn apply(&self, c: Color) -> Color {
        Color::from_array(self.bias) + Color::from_array(self.scale) * c
    }
}

/// What building the layout did to the colors. Every clamp to the format's
/// [`TexelFormat::range`] is counted here: `Rgba8Unorm` outside `[0, 1]` (after the
/// scale-bias encoding, if any), `Rgba16Float` beyond `+-65504`; `Rgba32Float` holds every
/// color the data model stores, so it never clamps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LayoutStats {
    /// Correction texels written, all levels.
    pub corrections: u64,
    /// Correction channels that did not fit the format and were clamped.
    pub corrections_clamped: u64,
    /// Largest amount a correction channel was clamped by (in color units).
    pub max_correction_clamp: f32,
    /// Sample channels moved by [`UnormStrategy::Adjust`].
    pub samples_adjusted: u64,
    /// Largest move of a sample channel (in color units).
    pub max_adjustment: f32,
    /// Sample channels (every copy, all levels) outside what the format holds, clamped: HDR
    /// values in UNORM, values beyond 65504 in `Rgba16Float`.
    pub samples_clamped: u64,
    /// Largest amount a sample channel was clamped by (in color units).
    pub max_sample_clamp: f32,
}

impl LayoutStats {
    /// Clamps `c` (in the encoded domain) to `format`'s range, counting the channels it moved
    /// into `count` and the largest move, times `scale` (back in color units), into `max`.
    fn clamp(format: TexelFormat, c: Color, scale: Color, count: &mut u64, max: &mut f32) -> Color {
        let [lo, hi] = format.range();
        let cl = c.clamp(Color::splat(lo), Color::splat(hi));
        let d = (cl - c).abs() * scale;
        *count += d.to_array().iter().filter(|&&x| x > 0.0).count() as u64;
        *max = max.max(d.max_element());
        cl
    }
}

/// The memory a layout costs, next to the shared storage of the mesh colors.
#[derive(Debug, Clone, PartialEq)]
pub struct MemoryReport {
    /// Per absolute level, texels of the level images over all pages (what the level's
    /// rectangles or mip images hold).
    pub level_texels: Vec<u64>,
    /// Per absolute level, texels holding a sample or a correction.
    pub used_texels: Vec<u64>,
    /// Texels allocated: pages times the atlas (tight) or the whole mip chain (halving).
    pub allocated_texels: u64,
    /// Shared samples over all levels ([`MipChain::stored_samples`]).
    pub shared_samples: u64,
    /// Shared samples of the finest level of every element (what `MeshColors` stores).
    pub shared_samples_finest: u64,
}

impl MemoryReport {
    /// Bytes of the allocated texture in `format`.
    pub fn bytes(&self, format: TexelFormat) -> u64 {
        self.allocated_texels * u64::from(format.bytes_per_texel())
    }

    /// Texels in the level images, all levels, per shared sample (all levels).
    pub fn level_ratio(&self) -> f64 {
        self.level_texels.iter().sum::<u64>() as f64 / self.shared_samples as f64
    }

    /// Allocated texels per shared sample (all levels).
    pub fn allocated_ratio(&self) -> f64 {
        self.allocated_texels as f64 / self.shared_samples as f64
    }

    /// Used texels (samples and corrections), all levels, per shared sample (all levels).
    pub fn used_ratio(&self) -> f64 {
        self.used_texels.iter().sum::<u64>() as f64 / self.shared_samples as f64
    }
}

/// The finest level (`log2 R`) of a face whose block, with all its coarser levels, fits one
/// page of `max_dimension` texels a side; `None` when not even vertex colors fit.
pub fn max_fitting_level(
    packing: Packing,
    placement: LevelPlacement,
    max_dimension: u32,
) -> Option<u8> {
    (0..=crate::Resolution::MAX_LOG2)
        .rev()
        .find(|&k| pack::choose(packing, placement, &[k], max_dimension).is_ok())
}

/// The seed's 2D texture layout of a [`MipChain`]: texel arrays per page and level, the
/// per-face coordinates that address them, and the map from a point to its texel coordinate.
/// See the [module docs](self) for the conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureLayout {
    options: LayoutOptions,
    geom: Geometry,
    frames: Vec<FaceFrame>,
    /// `[page][level]`, row-major, `level_size(level)` each.
    images: Vec<Vec<Vec<Color>>>,
    used: Vec<u64>,
    decode: Decode,
    stats: LayoutStats,
    shared: u64,
    shared_finest: u64,
    topo_faces: u32,
    /// Per face: whether its block has correction texels (not for the faces of a quad).
    corrected: Vec<bool>,
    /// The topology's limits, for what the layout allocates later (atlas, bytes).
    limits: Limits,
}

/// Bytes the layout's per-face tables take while it is built (order, slots, places, frames,
/// flags, the quad matching): checked against [`Limits`] before any of them is allocated.
const FACE_TABLE_BYTES: u64 = (size_of::<u32>()
    + size_of::<([u32; 2], u8, u8, [u8; 2])>()
    + 1
    + size_of::<Option<(u32, u8, u8)>>()
    + size_of::<Place>()
    + 1
    + size_of::<FaceFrame>()
    + 1
    + 1) as u64;

/// Integer placement of one face.
#[derive(Debug, Clone, Copy)]
struct Place {
    page: u32,
    k: u8,
    /// Corner 0 at level l is `2^l a + b` (level-image texel indices).
    a: [i64; 2],
    b: [i64; 2],
    di: [i64; 2],
    dj: [i64; 2],
}

impl Place {
    #[inline]
    fn texel(&self, l: u8, i: u32, j: u32) -> [i64; 2] {
        let r = 1i64 << l;
        let (i, j) = (i64::from(i), i64::from(j));
        core::array::from_fn(|n| r * self.a[n] + self.b[n] + i * self.di[n] + j * self.dj[n])
    }
}

fn shared_finest(chain: &MipChain) -> u64 {
    let topo: &Topology = chain.topology();
    let mut vertex = alloc::vec![false; topo.vertex_count() as usize];
    let mut edge_k = alloc::vec![u8::MAX; topo.edge_count() as usize];
    let mut n = 0u64;
    for f in 0..topo.face_count() {
        let k = chain.face_level(f);
        for v in topo.face(f) {
            vertex[v as usize] = true;
        }
        for fe in topo.face_edges(f) {
            let e = &mut edge_k[fe.edge as usize];
            *e = (*e).min(k);
        }
        n += chain.resolution(f).interior_samples();
    }
    n += vertex.iter().filter(|&&v| v).count() as u64;
    n += edge_k.iter().map(|&k| (1u64 << k) - 1).sum::<u64>();
    n
}

impl TextureLayout {
    /// Lays out every level of `chain`.
    ///
    /// Errors: [`Error::TooLarge`] when one block with its mip levels does not fit a page of
    /// `options.max_dimension`, the layout would need more than `u32::MAX` pages, or its
    /// per-face tables or its texels (16 bytes each, all pages and levels) exceed the
    /// topology's [`Limits`] (checked before allocating them); [`Error::Backend`] when the
    /// allocator refuses a size within the limits.
    pub fn build(chain: &MipChain, options: LayoutOptions) -> Result<Self, Error> {
        let topo = chain.topology();
        let limits = *topo.limits();
        let nf = topo.face_count();
        let table_bytes = u64::from(nf) * FACE_TABLE_BYTES
            + u64::from(topo.vertex_count())
            + u64::from(topo.edge_count());
        limits.check("texture layout tables (bytes)", table_bytes, 1)?;
        let mut order =
            limits.vec_filled("texture layout face order (bytes)", u64::from(nf), 0u32)?;
        for (n, f) in order.iter_mut().enumerate() {
            *f = n as u32;
        }
        order.sort_by_key(|&f| (core::cmp::Reverse(chain.face_level(f)), f));
        // Slots: faces (one or two), how many, the slot's level, and for a quad the local edge
        // each face shares with the other.
        let mut slots: Vec<([u32; 2], u8, u8, [u8; 2])> =
            limits.vec_with_capacity("texture layout slots (bytes)", u64::from(nf))?;
        let mut taken = limits.vec_filled("texture layout flags (bytes)", u64::from(nf), false)?;
        let mate = if options.packing == Packing::Quad {
            quad_matching(chain, &order)
        } else {
            Vec::new()
        };
        let mut n = 0;
        while n < order.len() {
            let f = order[n];
            let k = chain.face_level(f);
            match options.packing {
                Packing::Paired => {
                    if n + 1 < order.len() && chain.face_level(order[n + 1]) == k {
                        slots.push(([f, order[n + 1]], 2, k, [0; 2]));
                        n += 2;
                    } else {
                        slots.push(([f, f], 1, k, [0; 2]));
                        n += 1;
                    }
                }
                Packing::Quad => {
                    n += 1;
                    if taken[f as usize] {
                        continue;
                    }
                    taken[f as usize] = true;
                    match mate[f as usize] {
                        Some((g, l, lg)) => {
                            taken[g as usize] = true;
                            slots.push(([f, g], 2, k, [l, lg]));
                        }
                        None => slots.push(([f, f], 1, k, [0; 2])),
                    }
                }
                Packing::Block => {
                    slots.push(([f, f], 1, k, [0; 2]));
                    n += 1;
                }
            }
        }
        let slot_levels: Vec<u8> = slots.iter().map(|s| s.2).collect();
        let geom = pack::choose(
            options.packing,
            options.placement,
            &slot_levels,
            options.max_dimension,
        )?;
        let per_page = geom.cols * geom.rows;
        let unplaced = Place {
            page: 0,
            k: 0,
            a: [0; 2],
            b: [0; 2],
            di: [0; 2],
            dj: [0; 2],
        };
        let mut places =
            limits.vec_filled("texture layout places (bytes)", u64::from(nf), unplaced)?;
        // 1 or 2 for the first or second face of a quad (no correction texels), else 0.
        let mut quad =
            limits.vec_filled("texture layout quad flags (bytes)", u64::from(nf), 0u8)?;
        for (s, &(faces, count, k, shared)) in slots.iter().enumerate() {
            let s = s as u32;
            let (page, t) = (s / per_page, s % per_page);
            let g = [i64::from(t % geom.cols), i64::from(t / geom.cols)];
            let b = [g[0] * i64::from(geom.tx), g[1] * i64::from(geom.ty)];
            if options.packing == Packing::Quad && count == 2 {
                // Corner positions in units of 2^l texels, relative to the slot: the first
                // face's apex (the corner opposite the shared edge) at (0, 0), the second's at
                // (1, 1), the shared edge's ends at (1, 0) and (0, 1).
                let fa = topo.face(faces[0]);
                let (p, q) = (fa[shared[0] as usize], fa[(shared[0] as usize + 1) % 3]);
                for (m, &face) in faces.iter().enumerate() {
                    let v = topo.face(face);
                    let pos: [[i64; 2]; 3] = core::array::from_fn(|c| {
                        if v[c] == p {
                            [1, 0]
                        } else if v[c] == q {
                            [0, 1]
                        } else if m == 0 {
                            [0, 0]
                        } else {
                            [1, 1]
                        }
                    });
                    let d = |c: usize| [pos[c][0] - pos[0][0], pos[c][1] - pos[0][1]];
                    places[face as usize] = Place {
                        page,
                        k,
                        a: [g[0] + pos[0][0], g[1] + pos[0][1]],
                        b,
                        di: d(1),
                        dj: d(2),
                    };
                    quad[face as usize] = m as u8 + 1;
                }
                continue;
            }
            places[faces[0] as usize] = Place {
                page,
                k,
                a: g,
                b,
                di: [1, 0],
                dj: [0, 1],
            };
            if count == 2 {
                // Rotated by 180 degrees: v0 at (r, r + 3) of the slot.
                places[faces[1] as usize] = Place {
                    page,
                    k,
                    a: [g[0] + 1, g[1] + 1],
                    b: [b[0], b[1] + 3],
                    di: [-1, 0],
                    dj: [0, -1],
                };
            }
        }
        let mut frames: Vec<FaceFrame> =
            limits.vec_with_capacity("texture layout frames (bytes)", u64::from(nf))?;
        frames.extend(places.iter().map(|p| FaceFrame {
            u0: [p.a[0] as f32, p.a[1] as f32],
            delta: [p.b[0] as f32 + 0.5, p.b[1] as f32 + 0.5],
            axis_i: [p.di[0] as f32, p.di[1] as f32],
            axis_j: [p.dj[0] as f32, p.dj[1] as f32],
            page: p.page,
            max_level: u32::from(p.k),
        }));

        let unorm = options.format == TexelFormat::Rgba8Unorm;
        let decode = if unorm && options.unorm == UnormStrategy::ScaleBias {
            scale_bias_range(chain)
        } else {
            Decode::IDENTITY
        };
        let levels = geom.level_size.len();
        let level_texels: u64 = geom
            .level_size
            .iter()
            .map(|s| u64::from(s[0]) * u64::from(s[1]))
            .sum();
        limits.check(
            "texture layout texels (bytes)",
            u64::from(geom.pages).saturating_mul(level_texels),
            size_of::<Color>() as u64,
        )?;
        let mut images: Vec<Vec<Vec<Color>>> = Vec::new();
        for _ in 0..geom.pages {
            let mut page = Vec::with_capacity(levels);
            for sz in &geom.level_size {
                let n = u64::from(sz[0]) * u64::from(sz[1]);
                page.push(limits.vec_filled(
                    "texture layout level image (bytes)",
                    n,
                    Color::ZERO,
                )?);
            }
            images.push(page);
        }
        let mut used = alloc::vec![0u64; levels];
        let mut stats = LayoutStats::default();
        let scale = Color::from_array(decode.scale);
        let inv_scale = scale.recip();
        let bias = Color::from_array(decode.bias);
        let format = options.format;
        // Scratch: one face's samples at one level, triangular, row j holds r + 1 - j.
        let mut tri: Vec<Color> = Vec::new();
        for f in 0..nf {
            let p = places[f as usize];
            for l in 0..=p.k {
                let r = 1u32 << l;
                let w = geom.level_size[l as usize][0] as i64;
                let img = &mut images[p.page as usize][l as usize];
                let row = |j: u32| (j * (2 * r + 3 - j) / 2) as usize;
                tri.clear();
                for j in 0..=r {
                    for i in 0..=r - j {
                        let raw = (chain.point(f, l, i, j) - bias) * inv_scale;
                        let cl = LayoutStats::clamp(
                            format,
                            raw,
                            scale,
                            &mut stats.samples_clamped,
                            &mut stats.max_sample_clamp,
                        );
                        tri.push(format.quantize(cl));
                    }
                }
                let at = |tri: &[Color], i: u32, j: u32| tri[row(j) + i as usize];
                if unorm && options.unorm == UnormStrategy::Adjust && quad[f as usize] == 0 {
                    // Cells (i, r-1-i) whose c0 is inside the face: 1 <= i <= r - 2.
                    for i in 1..r.saturating_sub(1) {
                        let j = r - 1 - i;
                        let (c1, c2) = (at(&tri, i + 1, j), at(&tri, i, j + 1));
                        let c0 = at(&tri, i, j);
                        let s = c1 + c2;
                        // c3 = s - c0 in [0, 1]  <=>  c0 in [s - 1, s]; a multiple of 1/255
                        // stays one, and the interval meets [0, 1] since c1, c2 are in [0, 1].
                        let moved = c0.clamp(s - Color::ONE, s);
                        let d = (moved - c0).abs();
                        stats.samples_adjusted +=
                            d.to_array().iter().filter(|&&x| x > 0.0).count() as u64;
                        stats.max_adjustment = stats.max_adjustment.max(d.max_element());
                        tri[row(j) + i as usize] = moved;
                    }
                }
                let mut put = |x: [i64; 2], c: Color| {
                    img[(x[1] * w + x[0]) as usize] = c;
                };
                for j in 0..=r {
                    for i in 0..=r - j {
                        put(p.texel(l, i, j), at(&tri, i, j));
                    }
                }
                let samples = u64::from((r + 1) * (r + 2) / 2);
                if quad[f as usize] != 0 {
                    // The shared diagonal's r + 1 texels are written by both faces, with the
                    // same values (the same shared samples); count them once.
                    let shared = if quad[f as usize] == 2 {
                        u64::from(r + 1)
                    } else {
                        0
                    };
                    used[l as usize] += samples - shared;
                    continue;
                }
                for i in 1..=r {
                    let j = r + 1 - i;
                    let c3 = at(&tri, i, j - 1) + at(&tri, i - 1, j) - at(&tri, i - 1, j - 1);
                    let cl = LayoutStats::clamp(
                        format,
                        c3,
                        scale,
                        &mut stats.corrections_clamped,
                        &mut stats.max_correction_clamp,
                    );
                    put(p.texel(l, i, j), format.quantize(cl));
                }
                stats.corrections += u64::from(r);
                used[l as usize] += u64::from(r) + samples;
            }
        }
        Ok(TextureLayout {
            options,
            geom,
            frames,
            images,
            used,
            decode,
            stats,
            shared: chain.stored_samples(),
            shared_finest: shared_finest(chain),
            topo_faces: nf,
            corrected: quad.iter().map(|&q| q == 0).collect(),
            limits,
        })
    }

    /// The options it was built with.
    #[inline]
    pub fn options(&self) -> &LayoutOptions {
        &self.options
    }

    /// The texel format.
    #[inline]
    pub fn format(&self) -> TexelFormat {
        self.options.format
    }

    /// Number of pages (array layers).
    #[inline]
    pub fn page_count(&self) -> u32 {
        self.geom.pages
    }

    /// Number of levels, `max_level + 1`.
    #[inline]
    pub fn level_count(&self) -> u8 {
        self.geom.level_size.len() as u8
    }

    /// The finest absolute level of any face.
    #[inline]
    pub fn max_level(&self) -> u8 {
        self.level_count() - 1
    }

    /// Size of one page: the atlas holding every level (tight), or mip 0 (halving).
    #[inline]
    pub fn page_size(&self) -> [u32; 2] {
        self.geom.page_size
    }

    /// Size of level `level`'s image (its rectangle of the atlas, or its mip image);
    /// `None` past [`TextureLayout::max_level`].
    #[inline]
    pub fn level_size(&self, level: u8) -> Option<[u32; 2]> {
        self.geom.level_size.get(level as usize).copied()
    }

    /// Where level `level`'s image starts on the page: its atlas offset for tight levels,
    /// `(0, 0)` for a halving chain; `None` past [`TextureLayout::max_level`].
    #[inline]
    pub fn level_offset(&self, level: u8) -> Option<[u32; 2]> {
        self.geom.level_offset.get(level as usize).copied()
    }

    /// The hardware mip level holding absolute level `level`: 0 (tight) or
    /// `max_level - level` (halving).
    #[inline]
    pub fn mip_of(&self, level: u8) -> u8 {
        match self.options.placement {
            LevelPlacement::Tight => 0,
            LevelPlacement::Halving => self.max_level().saturating_sub(level),
        }
    }

    /// The slot grid of a page: `(columns, rows)`.
    #[inline]
    pub fn grid(&self) -> [u32; 2] {
        [self.geom.cols, self.geom.rows]
    }

    /// Level `level`'s texels on `page`, row-major, [`TextureLayout::level_size`] wide, as
    /// `f32` RGBA values the format holds exactly (already rounded, and for
    /// [`UnormStrategy::ScaleBias`] already in the encoded domain): `format().encode(..)` gives
    /// the bytes to upload. `None` for a page or level out of range.
    #[inline]
    pub fn level_texels(&self, page: u32, level: u8) -> Option<&[Color]> {
        self.images
            .get(page as usize)?
            .get(level as usize)
            .map(|v| v.as_slice())
    }

    /// Level `level` of `page` as the bytes of [`TextureLayout::format`]; `Ok(None)` for a
    /// page or level out of range.
    ///
    /// Errors: [`Error::Backend`] when the allocator refuses the bytes (at most the level's
    /// texels, which the build checked against the [`Limits`]).
    pub fn level_bytes(&self, page: u32, level: u8) -> Result<Option<Vec<u8>>, Error> {
        self.level_texels(page, level)
            .map(|t| self.options.format.encode(t))
            .transpose()
    }

    /// The whole page as one image of [`TextureLayout::page_size`] (tight levels: every level
    /// at its offset, the rest zero). `Ok(None)` for a halving chain (upload its levels as
    /// mips) or a page out of range.
    ///
    /// Errors: [`Error::TooLarge`] when the page's texels (16 bytes each) exceed the
    /// topology's [`Limits`], [`Error::Backend`] when the allocator refuses them.
    pub fn atlas_texels(&self, page: u32) -> Result<Option<Vec<Color>>, Error> {
        if self.options.placement != LevelPlacement::Tight {
            return Ok(None);
        }
        let Some(levels) = self.images.get(page as usize) else {
            return Ok(None);
        };
        let [pw, ph] = self.geom.page_size;
        let n = u64::from(pw) * u64::from(ph);
        let mut out = self
            .limits
            .vec_filled("texture atlas page (bytes)", n, Color::ZERO)?;
        for (l, img) in levels.iter().enumerate() {
            let [w, _] = self.geom.level_size[l];
            let [ox, oy] = self.geom.level_offset[l];
            if w == 0 {
                continue;
            }
            for (y, row) in img.chunks_exact(w as usize).enumerate() {
                let s = (oy as usize + y) * pw as usize + ox as usize;
                out[s..s + w as usize].copy_from_slice(row);
            }
        }
        Ok(Some(out))
    }

    /// The per-face frames, indexed by face: upload as a storage buffer.
    #[inline]
    pub fn frames(&self) -> &[FaceFrame] {
        &self.frames
    }

    /// One face's frame.
    pub fn frame(&self, face: u32) -> Result<&FaceFrame, Error> {
        self.frames.get(face as usize).ok_or(Error::FaceOutOfRange {
            face,
            faces: self.topo_faces,
        })
    }

    /// The seed's per-corner 4D coordinates `[u0.x, u0.y, u_delta.x, u_delta.y]` of `face`'s
    /// corners `(v0, v1, v2)`: level `l` reads corner `c` at `2^l u0 + u_delta` (plus the
    /// level's offset). For vertex attributes; queries use [`TextureLayout::texel_coord`].
    pub fn corner_coords(&self, face: u32) -> Result<[[f32; 4]; 3], Error> {
        let f = self.frame(face)?;
        let c = |s: [f32; 2]| [f.u0[0] + s[0], f.u0[1] + s[1], f.delta[0], f.delta[1]];
        Ok([c([0.0, 0.0]), c(f.axis_i), c(f.axis_j)])
    }

    /// The texel coordinate of the point `bary` of `face` at absolute level `level` (clamped to
    /// the face's finest), by the formula in the [module docs](self).
    ///
    /// Errors: [`Error::FaceOutOfRange`]; [`Error::InvalidQuery`] (index 0) for barycentrics
    /// that are not finite or have no positive weight.
    pub fn texel_coord(&self, face: u32, bary: [f32; 3], level: u8) -> Result<TexelCoord, Error> {
        let f = *self.frame(face)?;
        crate::query::check_bary(&bary)
            .map_err(|reason| Error::InvalidQuery { index: 0, reason })?;
        Ok(self.texel_coord_unchecked(&f, bary, level))
    }

    /// [`TextureLayout::texel_coord`] for a frame of this layout and validated barycentrics.
    #[inline]
    pub fn texel_coord_unchecked(&self, f: &FaceFrame, bary: [f32; 3], level: u8) -> TexelCoord {
        let l = level.min(f.max_level as u8);
        let r = (1u32 << l) as f32;
        let b = crate::filter::clamp_weights(bary);
        let s = b[0] + b[1] + b[2];
        let mut x = r * b[1] / s;
        if x > r {
            x = r;
        }
        let mut y = r * b[2] / s;
        if y > r - x {
            y = r - x;
        }
        let off = self.geom.level_offset[l as usize];
        let uv = core::array::from_fn(|n| {
            let base = (r * f.u0[n] + f.delta[n]) + off[n] as f32;
            (base + x * f.axis_i[n]) + y * f.axis_j[n]
        });
        TexelCoord {
            page: f.page,
            level: l,
            mip: self.mip_of(l),
            uv,
        }
    }

    /// The texel coordinate a hardware fragment reads at absolute level `level` (clamped to
    /// the face's finest) from its interpolated 4D coordinate: `(2^l u0 + u_delta) + offset`,
    /// in `f32` in that order, as `fs_hw` forms it. For a validated [`CoordQuery`] of a face
    /// of this layout.
    #[inline]
    pub fn coord_texel(&self, f: &FaceFrame, coord: [f32; 4], level: u8) -> TexelCoord {
        let l = level.min(f.max_level as u8);
        let r = (1u32 << l) as f32;
        let off = self.geom.level_offset[l as usize];
        TexelCoord {
            page: f.page,
            level: l,
            mip: self.mip_of(l),
            uv: [
                (r * coord[0] + coord[2]) + off[0] as f32,
                (r * coord[1] + coord[3]) + off[1] as f32,
            ],
        }
    }

    /// The barycentrics of `face` whose interpolated corner coordinates are `coord`'s `u0`, in
    /// `f64` (the inverse of the interpolation of [`TextureLayout::corner_coords`]; `u_delta`
    /// is the same at every corner and does not enter). For comparing a hardware render's
    /// rasterization with another's barycentrics. Errors: [`Error::FaceOutOfRange`].
    pub fn coord_bary(&self, face: u32, coord: [f32; 4]) -> Result<[f64; 3], Error> {
        let f = self.frame(face)?;
        let d = [
            f64::from(coord[0]) - f64::from(f.u0[0]),
            f64::from(coord[1]) - f64::from(f.u0[1]),
        ];
        let (a, b) = (f.axis_i.map(f64::from), f.axis_j.map(f64::from));
        // d = b1 a + b2 b; the axes are independent unit steps, so the determinant is +-1.
        let det = a[0] * b[1] - a[1] * b[0];
        let b1 = (d[0] * b[1] - d[1] * b[0]) / det;
        let b2 = (a[0] * d[1] - a[1] * d[0]) / det;
        Ok([1.0 - b1 - b2, b1, b2])
    }

    /// The texel holding sample `(i, j)` of `face` at `level`, as `(page, [x, y])` in the
    /// level's image (add [`TextureLayout::level_offset`] for the atlas).
    ///
    /// Errors: [`Error::FaceOutOfRange`], [`Error::InvalidResolution`] for a level above the
    /// face's finest, [`Error::SampleOutOfRange`].
    pub fn sample_texel(
        &self,
        face: u32,
        level: u8,
        i: u32,
        j: u32,
    ) -> Result<(u32, [u32; 2]), Error> {
        let f = self.frame(face)?;
        if u32::from(level) > f.max_level {
            return Err(Error::InvalidResolution {
                value: 1u32 << level.min(31),
                reason: "level above the face's finest",
            });
        }
        let r = 1u32 << level;
        if i.checked_add(j).is_none_or(|s| s > r) {
            return Err(Error::SampleOutOfRange {
                face,
                i,
                j,
                resolution: r,
            });
        }
        let rr = r as f32;
        let at = |n: usize| {
            rr * f.u0[n] + (f.delta[n] - 0.5) + i as f32 * f.axis_i[n] + j as f32 * f.axis_j[n]
        };
        Ok((f.page, [at(0) as u32, at(1) as u32]))
    }

    /// Whether `face`'s block has correction texels beyond its diagonal: true except for the
    /// two faces of a [`Packing::Quad`] quad, whose shared diagonal needs none.
    pub fn has_corrections(&self, face: u32) -> Result<bool, Error> {
        self.frame(face)?;
        Ok(self.corrected[face as usize])
    }

    /// The map a shader applies after filtering (identity unless
    /// [`UnormStrategy::ScaleBias`] on `Rgba8Unorm`).
    #[inline]
    pub fn decode(&self) -> Decode {
        self.decode
    }

    /// What building did to the colors.
    #[inline]
    pub fn stats(&self) -> &LayoutStats {
        &self.stats
    }

    /// The memory it costs.
    pub fn memory(&self) -> MemoryReport {
        let pages = u64::from(self.geom.pages);
        MemoryReport {
            level_texels: self
                .geom
                .level_size
                .iter()
                .map(|s| pages * u64::from(s[0]) * u64::from(s[1]))
                .collect(),
            used_texels: self.used.clone(),
            allocated_texels: pages * self.geom.page_texels,
            shared_samples: self.shared,
            shared_samples_finest: self.shared_finest,
        }
    }
}

/// Pairs adjacent faces of equal level across manifold edges: `mate[f] = (g, local edge of f,
/// local edge of g)`. Greedy in `order`, then one round of augmenting paths of length 3 (a
/// lone face takes a paired neighbour whose partner finds another lone neighbour), which on
/// closed meshes leaves a few percent of the faces alone instead of about 10%.
fn quad_matching(chain: &MipChain, order: &[u32]) -> Vec<Option<(u32, u8, u8)>> {
    let topo = chain.topology();
    let nf = topo.face_count() as usize;
    let mut mate: Vec<Option<(u32, u8, u8)>> = alloc::vec![None; nf];
    // The faces across f's manifold edges that have f's level: (g, local edge of f, of g).
    let across = |f: u32| {
        (0..3u8).filter_map(move |l| {
            let e = topo.face_edges(f)[l as usize].edge;
            let around = topo.edge_faces(e);
            if around.len() != 2 {
                return None;
            }
            let (g, lg) = if around[0].0 == f {
                around[1]
            } else {
                around[0]
            };
            (g != f && chain.face_level(g) == chain.face_level(f)).then_some((g, l, lg))
        })
    };
    for &f in order {
        if mate[f as usize].is_some() {
            continue;
        }
        if let Some((g, l, lg)) = across(f).find(|&(g, _, _)| mate[g as usize].is_none()) {
            mate[f as usize] = Some((g, l, lg));
            mate[g as usize] = Some((f, lg, l));
        }
    }
    for &f in order {
        if mate[f as usize].is_some() {
            continue;
        }
        'search: for (g, l, lg) in across(f) {
            let Some((h, _, _)) = mate[g as usize] else {
                continue;
            };
            for (f2, lh, l2) in across(h) {
                if f2 != f && f2 != g && mate[f2 as usize].is_none() {
                    mate[f as usize] = Some((g, l, lg));
                    mate[g as usize] = Some((f, lg, l));
                    mate[h as usize] = Some((f2, lh, l2));
                    mate[f2 as usize] = Some((h, l2, lh));
                    break 'search;
                }
            }
        }
    }
    mate
}

/// Per-channel range of every sample and (unquantised) correction over all levels, widened
/// by two quanta each side so that corrections formed from *quantised* encoded samples
/// (off by up to 1.5 quanta) still fit.
fn scale_bias_range(chain: &MipChain) -> Decode {
    let mut lo = Color::splat(f32::MAX);
    let mut hi = Color::splat(f32::MIN);
    let topo = chain.topology();
    for f in 0..topo.face_count() {
        for l in 0..=chain.face_level(f) {
            let r = 1u32 << l;
            for j in 0..=r {
                for i in 0..=r - j {
                    let c = chain.point(f, l, i, j);
                    lo = lo.min(c);
                    hi = hi.max(c);
                }
            }
            for i in 1..=r {
                let j = r + 1 - i;
                let c3 = chain.point(f, l, i, j - 1) + chain.point(f, l, i - 1, j)
                    - chain.point(f, l, i - 1, j - 1);
                lo = lo.min(c3);
                hi = hi.max(c3);
            }
        }
    }
    let span = (hi - lo).max(Color::splat(1e-6));
    let margin = span * (2.0 / 255.0);
    let lo = lo - margin;
    let span = span + margin * 2.0;
    Decode {
        scale: span.to_array(),
        bias: lo.to_array(),
    }
}
