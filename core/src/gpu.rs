//! Host-side data of the GPU paths, shared by every GPU backend (`meshcolors-wgpu`,
//! `meshcolors-vulkan`): the buffers' structs, byte for byte those of the WGSL in
//! [`crate::shaders`], how the exact path's dense lattice and the hardware path's level table
//! are built, and how a batch is cut into dispatches. Nothing here touches a device: a backend
//! uploads what this module computes, so two backends on the same device get the same bytes
//! and agree bit for bit.
//!
//! # Exact path ([`crate::shaders::EXACT`])
//! [`DenseLattice`]: every face's whole lattice for each stored level, row by row in `j`,
//! vertex and edge samples duplicated and edge-rule points precomputed by
//! [`MipChain::point`], plus a [`FaceEntry`] per face; [`ExactParams`] is the uniform.
//! Flattening makes a fetch one index computation, at `(r+1)(r+2)/2` colors per face per
//! level instead of about `r^2/2` shared: under 2x for `r >= 8`, a third more for the mips.
//!
//! # Hardware path ([`crate::shaders::HARDWARE`])
//! [`HardwarePlan`]: the texture extent, mip count and [`LevelEntry`] table for a
//! [`TextureLayout`], which levels to upload, and the bytes written and allocated;
//! [`HwParams`] is the uniform.

use alloc::borrow::Cow;
use alloc::format;
use alloc::vec;
use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};

use crate::filter::select_levels;
use crate::layout::{LayoutOptions, LevelPlacement, Packing, TextureLayout, UnormStrategy};
use crate::{Capabilities, Error, Filter, FilterSet, MipChain, Path, Query, Resolution};
use crate::{FilterPrecision, TexelFormat};

/// Queries per workgroup of both compute kernels (`@workgroup_size(64)`).
pub const WORKGROUP: u32 = 64;

/// Entries of the hardware shader's level table (`array<Level, 14>`): one per level
/// `0..=Resolution::MAX_LOG2`.
pub const MAX_LEVELS: usize = 14;

/// Bytes of a face frame in the hardware path's `frames` buffer ([`crate::layout::FaceFrame`]),
/// which bounds how many faces a storage binding holds.
pub const FACE_FRAME_BYTES: u64 = 40;

/// Bytes of a color in the storage buffers (`vec4<f32>`).
pub const COLOR_BYTES: u64 = 16;

/// Bytes of a [`Query`] in the `queries` buffer (the shaders' `Query`, array stride 20).
pub const QUERY_BYTES: u64 = core::mem::size_of::<Query>() as u64;

/// The shader code of a filter (`Params.mode` / `HwParams.mode`).
pub fn filter_code(f: Filter) -> u32 {
    match f {
        Filter::Nearest => 0,
        Filter::Linear => 1,
        Filter::Trilinear => 2,
    }
}

/// `FaceEntry` of the exact shader: where a face's levels start in the dense colors.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct FaceEntry {
    /// Index of the face's first color (its coarsest stored level, `j = 0`, `i = 0`).
    pub base: u32,
    /// The face's finest level.
    pub level: u32,
    /// The face's coarsest stored level (0 with mips, else `level`).
    pub first: u32,
    /// Padding to 16 bytes.
    pub pad: u32,
}

/// `Params` of the exact shader (a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct ExactParams {
    /// Queries in this dispatch (0 when rendering).
    pub count: u32,
    /// [`filter_code`] (the WGSL's `mode`).
    pub filter: u32,
    /// Faces of the mesh.
    pub face_count: u32,
    /// 1 when the coarser levels are stored.
    pub mips: u32,
}

impl ExactParams {
    /// The parameters of a dispatch of `count` queries.
    pub fn new(count: u32, filter: Filter, face_count: u32, mips: bool) -> Self {
        ExactParams {
            count,
            filter: filter_code(filter),
            face_count,
            mips: u32::from(mips),
        }
    }
}

/// Colors of level `k` of one face in the dense layout.
fn dense_level_len(k: u8) -> u64 {
    let r = 1u64 << k;
    (r + 1) * (r + 2) / 2
}

/// Colors of the dense layout of `chain` (all levels when `mips`, else each face's finest),
/// counted without building it, for the size checks.
pub fn dense_len(chain: &MipChain, mips: bool) -> u64 {
    (0..chain.topology().face_count())
        .map(|f| {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            (first..=kf).map(dense_level_len).sum::<u64>()
        })
        .sum()
}

/// The exact path's buffers: the dense colors and the face table.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLattice {
    /// Every face's levels, coarsest first, each row by row in `j`, `i` fastest.
    pub colors: Vec<[f32; 4]>,
    /// One entry per face.
    pub faces: Vec<FaceEntry>,
}

impl DenseLattice {
    /// Builds the dense layout of `chain`: all levels when `mips`, else each face's finest.
    ///
    /// Errors: [`Error::TooLarge`] when the colors do not fit the shader's `u32` indices, or
    /// their bytes (16 per color and per face) exceed the topology's
    /// [`Limits`](crate::Limits), both checked before allocating; [`Error::Backend`] when the
    /// allocator refuses memory under the limit. Check [`dense_len`] against the device's
    /// limits before calling this.
    pub fn build(chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let n = dense_len(chain, mips);
        if n > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "dense mesh-color count",
                size: n,
                limit: u64::from(u32::MAX),
            });
        }
        const WHAT: &str = "dense lattice (bytes)";
        let faces = chain.topology().face_count();
        let limits = chain.topology().limits();
        limits.check(WHAT, n + u64::from(faces), COLOR_BYTES)?;
        let mut colors: Vec<[f32; 4]> = limits.vec_with_capacity(WHAT, n)?;
        let mut table = limits.vec_with_capacity(WHAT, u64::from(faces))?;
        for f in 0..faces {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            // `n <= u32::MAX` (checked above), so every base fits.
            table.push(FaceEntry {
                base: colors.len() as u32,
                level: u32::from(kf),
                first: u32::from(first),
                pad: 0,
            });
            for k in first..=kf {
                let r = 1u32 << k;
                for j in 0..=r {
                    for i in 0..=r - j {
                        colors.push(chain.point(f, k, i, j).to_array());
                    }
                }
            }
        }
        Ok(DenseLattice {
            colors,
            faces: table,
        })
    }

    /// Bytes of both buffers.
    pub fn bytes(&self) -> u64 {
        (self.colors.len() as u64 + self.faces.len() as u64) * COLOR_BYTES
    }
}

/// `Level` of the hardware shader: where a level sits in the texture.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LevelEntry {
    /// Texel offset `x, y` of the level, then the width and height coordinates are
    /// normalised by (the texture's, or for halving levels its mip's).
    pub offset_size: [f32; 4],
    /// `x`: the mip the level lives in; `y, z`: the level's width and height in texels, so
    /// that a lookup clamps its coordinate into the level's rectangle (see the shader's
    /// `lookup`); `w` is padding.
    pub mip: [f32; 4],
}

/// `HwParams` of the hardware shader (a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct HwParams {
    /// Queries in this dispatch (0 when rendering).
    pub count: u32,
    /// [`filter_code`].
    pub mode: u32,
    /// Faces of the mesh.
    pub face_count: u32,
    /// 1 when the coarser levels are stored.
    pub mips: u32,
    /// Per-channel factor that decodes a texel ([`crate::layout::Decode::scale`]).
    pub scale: [f32; 4],
    /// Per-channel offset that decodes a texel ([`crate::layout::Decode::bias`]).
    pub bias: [f32; 4],
    /// Every level's place.
    pub levels: [LevelEntry; MAX_LEVELS],
    /// `x`: the anisotropy clamp of the hardware render's anisotropic mode (`fs_hw_aniso`),
    /// 1 otherwise; `y, z, w`: padding (a uniform's size is a multiple of 16 bytes).
    pub anisotropy: [u32; 4],
}

impl HwParams {
    /// The uniform of a dispatch of `count` queries (0 when rendering) on `layout`, with the
    /// level table of its [`HardwarePlan`].
    pub fn new(
        layout: &TextureLayout,
        levels: &[LevelEntry; MAX_LEVELS],
        count: u32,
        filter: Filter,
        mips: bool,
    ) -> Self {
        let dec = layout.decode();
        HwParams {
            count,
            mode: filter_code(filter),
            face_count: layout.frames().len() as u32,
            mips: u32::from(mips),
            scale: dec.scale,
            bias: dec.bias,
            levels: *levels,
            anisotropy: [1, 0, 0, 0],
        }
    }

    /// The same uniform with the anisotropy clamp `max_anisotropy` (1 or more) for
    /// `fs_hw_aniso`.
    pub fn with_anisotropy(mut self, max_anisotropy: u32) -> Self {
        self.anisotropy[0] = max_anisotropy.max(1);
        self
    }
}

/// How the hardware path lays the colors out (see [`crate::layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HardwareOptions {
    /// How faces share texel rectangles.
    pub packing: Packing,
    /// Where the mip levels go.
    pub placement: LevelPlacement,
    /// What `Rgba8Unorm` does with out-of-range corrections.
    pub unorm: UnormStrategy,
    /// Round the texture's width and height up to powers of two (within the device limit).
    /// The shader hands the texture unit `uv / size`, which the unit multiplies by `size`
    /// again: exact only for a power of two. Otherwise that round trip can move a coordinate
    /// by an ulp across a sub-texel rounding step or a texel edge (a different 8-bit weight,
    /// or a different nearest texel). Costs up to 4x the texture memory; the extra texels are
    /// zero and never read with a non-zero weight.
    pub pow2_extent: bool,
}

impl Default for HardwareOptions {
    /// The layout's defaults (paired, tight, clamp) and power-of-two extents.
    fn default() -> Self {
        let d = LayoutOptions::default();
        HardwareOptions {
            packing: d.packing,
            placement: d.placement,
            unorm: d.unorm,
            pow2_extent: true,
        }
    }
}

impl HardwareOptions {
    /// Builds the [`TextureLayout`] of `chain` with these options in `format`, for a device
    /// whose textures are at most `max_dimension` wide and high and `max_layers` layers deep.
    ///
    /// Errors: those of [`TextureLayout::build`], and [`Error::TooLarge`] (named `what`) when
    /// the layout has more pages than `max_layers`.
    pub fn build_layout(
        &self,
        chain: &MipChain,
        format: TexelFormat,
        max_dimension: u32,
        max_layers: u32,
        what: &'static str,
    ) -> Result<TextureLayout, Error> {
        let layout = TextureLayout::build(
            chain,
            LayoutOptions {
                packing: self.packing,
                placement: self.placement,
                format,
                unorm: self.unorm,
                max_dimension,
            },
        )?;
        let pages = layout.page_count();
        if pages > max_layers {
            return Err(Error::TooLarge {
                what,
                size: u64::from(pages),
                limit: u64::from(max_layers),
            });
        }
        Ok(layout)
    }

    /// A few words for a sampler's detail line: format, packing, placement and, for
    /// `Rgba8Unorm`, the UNORM strategy; `what` names the texture object ("texture", "image").
    pub fn describe(&self, format: TexelFormat, what: &str) -> alloc::string::String {
        let unorm = if format == TexelFormat::Rgba8Unorm {
            format!(", unorm {}", self.unorm.name())
        } else {
            alloc::string::String::new()
        };
        format!(
            "{format} {what}, {} packing, {} levels{unorm}",
            self.packing.name(),
            self.placement.name(),
        )
    }
}

/// Which path a GPU sampler or renderer takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GpuPath {
    /// Exact filtering in WGSL `f32` from storage buffers (the dense lattice).
    Software,
    /// The core 2D texture layout in a texture of this format, filtered by the texture unit.
    Hardware(TexelFormat),
}

impl GpuPath {
    /// The core [`Path`].
    pub fn path(self) -> Path {
        match self {
            GpuPath::Software => Path::Exact,
            GpuPath::Hardware(_) => Path::Hardware,
        }
    }

    /// The texel format of a hardware path.
    pub fn format(self) -> Option<TexelFormat> {
        match self {
            GpuPath::Software => None,
            GpuPath::Hardware(f) => Some(f),
        }
    }
}

/// How to build a GPU sampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SamplerOptions {
    /// The path.
    pub path: GpuPath,
    /// Upload the coarser levels. Without them a query that would read one is refused
    /// ([`Error::Unsupported`]) rather than answered from the finest level.
    pub mips: bool,
    /// Layout choices of the hardware path (ignored by the software path).
    pub hardware: HardwareOptions,
}

impl Default for SamplerOptions {
    /// The software path with mips.
    fn default() -> Self {
        SamplerOptions {
            path: GpuPath::Software,
            mips: true,
            hardware: HardwareOptions::default(),
        }
    }
}

/// One rectangle to copy from [`TextureLayout::level_bytes`] into the texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LevelUpload {
    /// Layer of the texture array (the layout's page).
    pub page: u32,
    /// The layout level.
    pub level: u8,
    /// The texture mip it goes to.
    pub mip: u32,
    /// Texel offset in that mip.
    pub offset: [u32; 2],
    /// Width and height in texels (both non-zero).
    pub extent: [u32; 2],
}

/// What the hardware path puts on the device for a [`TextureLayout`].
#[derive(Debug, Clone, PartialEq)]
pub struct HardwarePlan {
    /// Per layout level: uploaded (all with mips, else those that are some face's finest).
    pub need: Vec<bool>,
    /// Texture width and height: the whole page, or for tight levels only the bounding box of
    /// the levels needed, rounded up to powers of two when asked (and within `max_dimension`).
    pub size: [u32; 2],
    /// Texture mips: 1 for tight levels, else from 0 down to the coarsest level needed.
    pub mip_count: u32,
    /// The shader's level table.
    pub levels: [LevelEntry; MAX_LEVELS],
    /// Texel bytes written (every page).
    pub texel_bytes: u64,
    /// Texel bytes the texture allocates (every mip and page, padding included).
    pub allocated_bytes: u64,
}

fn level_size(layout: &TextureLayout, l: u8) -> [u32; 2] {
    layout.level_size(l).unwrap_or([0, 0])
}

fn level_offset(layout: &TextureLayout, l: u8) -> [u32; 2] {
    layout.level_offset(l).unwrap_or([0, 0])
}

impl HardwarePlan {
    /// The plan for `layout` (built from `chain`), with or without mips, for a device whose
    /// textures are at most `max_dimension` texels wide and high.
    pub fn new(
        chain: &MipChain,
        layout: &TextureLayout,
        mips: bool,
        pow2_extent: bool,
        max_dimension: u32,
    ) -> Self {
        let n = layout.level_count() as usize;
        let need = if mips {
            vec![true; n]
        } else {
            let mut need = vec![false; n];
            for f in 0..chain.topology().face_count() {
                if let Some(x) = need.get_mut(chain.face_level(f) as usize) {
                    *x = true;
                }
            }
            need
        };
        let needed = |l: u8| need.get(l as usize).copied().unwrap_or(false);
        let bpp = u64::from(layout.format().bytes_per_texel());
        let pages = u64::from(layout.page_count());
        let (size, mip_count) = match layout.options().placement {
            LevelPlacement::Tight => {
                let (mut w, mut h) = (0, 0);
                for l in (0..layout.level_count()).filter(|&l| needed(l)) {
                    let (o, s) = (level_offset(layout, l), level_size(layout, l));
                    w = w.max(o[0] + s[0]);
                    h = h.max(o[1] + s[1]);
                }
                ([w, h], 1)
            }
            LevelPlacement::Halving => {
                let coarsest = (0..layout.level_count())
                    .find(|&l| needed(l))
                    .unwrap_or(layout.max_level());
                (layout.page_size(), u32::from(layout.mip_of(coarsest)) + 1)
            }
        };
        // A mesh has a face, so some level is needed and the extent is never 0; the `max(1)`
        // only keeps a texture description valid.
        let size = size.map(|s| {
            let s = s.max(1);
            match s.checked_next_power_of_two() {
                Some(p) if pow2_extent && p <= max_dimension => p,
                _ => s,
            }
        });
        let mut texel_bytes = 0u64;
        let mut levels = [LevelEntry::zeroed(); MAX_LEVELS];
        for l in 0..layout.level_count() {
            let s = level_size(layout, l);
            let o = level_offset(layout, l);
            let norm = match layout.options().placement {
                LevelPlacement::Tight => size,
                // Mip m of the (possibly enlarged) texture.
                LevelPlacement::Halving => {
                    let m = u32::from(layout.mip_of(l));
                    [(size[0] >> m).max(1), (size[1] >> m).max(1)]
                }
            };
            if let Some(e) = levels.get_mut(l as usize) {
                *e = LevelEntry {
                    offset_size: [o[0] as f32, o[1] as f32, norm[0] as f32, norm[1] as f32],
                    mip: [f32::from(layout.mip_of(l)), s[0] as f32, s[1] as f32, 0.0],
                };
            }
            if needed(l) {
                texel_bytes += u64::from(s[0]) * u64::from(s[1]) * bpp * pages;
            }
        }
        let allocated_bytes: u64 = (0..mip_count)
            .map(|m| u64::from((size[0] >> m).max(1)) * u64::from((size[1] >> m).max(1)))
            .sum::<u64>()
            * bpp
            * pages;
        HardwarePlan {
            need,
            size,
            mip_count,
            levels,
            texel_bytes,
            allocated_bytes,
        }
    }

    /// The rectangles to copy, page by page, level by level (empty levels left out). Their
    /// texels are [`TextureLayout::level_bytes`]`(page, level)`.
    pub fn uploads(&self, layout: &TextureLayout) -> Vec<LevelUpload> {
        let mut out = Vec::new();
        for page in 0..layout.page_count() {
            for l in 0..layout.level_count() {
                let s = level_size(layout, l);
                if !self.need.get(l as usize).copied().unwrap_or(false) || s[0] == 0 || s[1] == 0 {
                    continue;
                }
                out.push(LevelUpload {
                    page,
                    level: l,
                    mip: u32::from(layout.mip_of(l)),
                    offset: level_offset(layout, l),
                    extent: s,
                });
            }
        }
        out
    }
}

/// Largest number of queries one dispatch takes: at most `max_workgroups` workgroups of
/// [`WORKGROUP`], and queries (`query_bytes` each) and results (16 bytes each) within
/// `max_binding` bytes. At least 1.
pub fn chunk_capacity(max_workgroups: u32, max_binding: u64, query_bytes: u64) -> u64 {
    let groups = u64::from(max_workgroups) * u64::from(WORKGROUP);
    groups
        .min(max_binding / query_bytes.max(1))
        .min(max_binding / COLOR_BYTES)
        .max(1)
}

/// Replaces infinite lods (allowed by [`Query`]) by finite ones selecting the same levels:
/// WGSL lets an implementation assume there are no infinities.
pub fn finite_lods(queries: &[Query]) -> Cow<'_, [Query]> {
    if queries.iter().all(|q| q.lod.is_finite()) {
        return Cow::Borrowed(queries);
    }
    Cow::Owned(
        queries
            .iter()
            .map(|q| Query {
                lod: q.lod.clamp(-1.0e9, 1.0e9),
                ..*q
            })
            .collect(),
    )
}

/// [`Error::Unsupported`] for the first query that would read a level coarser than its
/// face's finest (`face_levels[face]`) when the sampler was built without mips; `Ok` with mips.
/// The queries are already validated ([`crate::validate_batch`]); a face out of range is
/// [`Error::FaceOutOfRange`] all the same.
pub fn check_levels(
    face_levels: &[u8],
    mips: bool,
    filter: Filter,
    queries: &[Query],
) -> Result<(), Error> {
    if mips {
        return Ok(());
    }
    for (n, q) in queries.iter().enumerate() {
        let Some(&kf) = face_levels.get(q.face as usize) else {
            return Err(Error::FaceOutOfRange {
                face: q.face,
                faces: face_levels.len() as u32,
            });
        };
        let b = select_levels(filter, kf, q.lod);
        if b.fine != kf || b.t != 0.0 {
            return Err(Error::Unsupported(format!(
                "query {n} reads a coarser level (lod {}), but the sampler was built \
                 without mips",
                q.lod
            )));
        }
    }
    Ok(())
}

/// What the exact path can do when a storage binding holds `max_binding` bytes.
pub fn software_capabilities(max_binding: u64, mips: bool) -> Capabilities {
    Capabilities {
        filters: FilterSet::ALL,
        formats: Vec::new(),
        max_resolution: Resolution::MAX,
        max_faces: (max_binding / COLOR_BYTES).min(u64::from(u32::MAX)) as u32,
        mips,
        hdr: true,
        max_texture_dimension: None,
        precision: None,
    }
}

/// What the hardware path with `format` and `options` can do on a device with textures up to
/// `max_dimension` and storage bindings up to `max_binding` bytes. `hdr` is
/// `format.holds_hdr()`, for every UNORM strategy: scale-bias can store any range, but 256
/// steps across an HDR range are too coarse to call it supported (the CPU texture-unit model
/// and both GPU backends agree on this).
pub fn hardware_capabilities(
    format: TexelFormat,
    options: HardwareOptions,
    mips: bool,
    max_dimension: u32,
    max_binding: u64,
    precision: Option<FilterPrecision>,
) -> Capabilities {
    let k = crate::layout::max_fitting_level(options.packing, options.placement, max_dimension)
        .unwrap_or(0);
    Capabilities {
        filters: FilterSet::ALL,
        formats: vec![format],
        max_resolution: Resolution::from_log2(k).unwrap_or(Resolution::ONE),
        max_faces: (max_binding / FACE_FRAME_BYTES).min(u64::from(u32::MAX)) as u32,
        mips,
        hdr: format.holds_hdr(),
        max_texture_dimension: Some(max_dimension),
        precision,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MeshColors, Topology};
    use alloc::string::{String, ToString};
    use core::mem::{offset_of, size_of};

    /// The fields of `struct name` in `wgsl`, as `(field, type)`, comments dropped.
    fn wgsl_fields(wgsl: &str, name: &str) -> Vec<(String, String)> {
        let head = format!("struct {name} {{");
        let start = wgsl.find(&head).unwrap_or_else(|| panic!("no {head}")) + head.len();
        let body = &wgsl[start..start + wgsl[start..].find('}').unwrap()];
        body.lines()
            .map(|l| l.split("//").next().unwrap().trim().trim_end_matches(','))
            .filter(|l| !l.is_empty())
            .map(|l| {
                let (f, t) = l.split_once(':').unwrap();
                (f.trim().to_string(), t.trim().to_string())
            })
            .collect()
    }

    /// WGSL (uniform and storage) alignment and size of a type used by the shaders' structs.
    fn wgsl_layout(wgsl: &str, ty: &str) -> (usize, usize) {
        match ty {
            "u32" | "f32" | "i32" => (4, 4),
            "vec2<f32>" => (8, 8),
            "vec4<f32>" | "vec4<u32>" => (16, 16),
            _ if ty.starts_with("array<") => {
                let inner = &ty["array<".len()..ty.len() - 1];
                let (elem, n) = inner.rsplit_once(',').unwrap();
                let (align, size) = wgsl_layout(wgsl, elem.trim());
                let stride = size.next_multiple_of(align);
                (align, stride * n.trim().parse::<usize>().unwrap())
            }
            _ => {
                let offsets = wgsl_offsets(wgsl, ty);
                let align = wgsl_fields(wgsl, ty)
                    .iter()
                    .map(|(_, t)| wgsl_layout(wgsl, t).0)
                    .max()
                    .unwrap();
                let (_, last_off, last_size) = offsets.last().cloned().unwrap();
                (align, (last_off + last_size).next_multiple_of(align))
            }
        }
    }

    /// `(field, offset, size)` of every field of WGSL `struct name`.
    fn wgsl_offsets(wgsl: &str, name: &str) -> Vec<(String, usize, usize)> {
        let mut at = 0usize;
        wgsl_fields(wgsl, name)
            .into_iter()
            .map(|(f, t)| {
                let (align, size) = wgsl_layout(wgsl, &t);
                at = at.next_multiple_of(align);
                let r = (f, at, size);
                at += size;
                r
            })
            .collect()
    }

    #[test]
    fn exact_structs_match_the_wgsl_byte_for_byte() {
        let w = crate::shaders::EXACT;
        assert_eq!(
            wgsl_offsets(w, "FaceEntry"),
            [
                ("base".into(), offset_of!(FaceEntry, base), 4),
                ("level".into(), offset_of!(FaceEntry, level), 4),
                ("first".into(), offset_of!(FaceEntry, first), 4),
                ("pad".into(), offset_of!(FaceEntry, pad), 4),
            ]
        );
        assert_eq!(wgsl_layout(w, "FaceEntry").1, size_of::<FaceEntry>());
        assert_eq!(size_of::<FaceEntry>(), 16);
        assert_eq!(
            wgsl_offsets(w, "Params"),
            [
                ("count".into(), offset_of!(ExactParams, count), 4),
                ("mode".into(), offset_of!(ExactParams, filter), 4),
                ("face_count".into(), offset_of!(ExactParams, face_count), 4),
                ("mips".into(), offset_of!(ExactParams, mips), 4),
            ]
        );
        assert_eq!(wgsl_layout(w, "Params").1, size_of::<ExactParams>());
        assert_eq!(wgsl_layout(w, "Query").1, size_of::<Query>());
        assert_eq!(QUERY_BYTES, 20);
    }

    #[test]
    fn hardware_structs_match_the_wgsl_byte_for_byte() {
        let w = crate::shaders::HARDWARE;
        assert_eq!(
            wgsl_offsets(w, "Level"),
            [
                (
                    "offset_size".into(),
                    offset_of!(LevelEntry, offset_size),
                    16
                ),
                ("mip".into(), offset_of!(LevelEntry, mip), 16),
            ]
        );
        assert_eq!(wgsl_layout(w, "Level").1, size_of::<LevelEntry>());
        let hw = wgsl_offsets(w, "HwParams");
        let rust = [
            ("count", offset_of!(HwParams, count)),
            ("mode", offset_of!(HwParams, mode)),
            ("face_count", offset_of!(HwParams, face_count)),
            ("mips", offset_of!(HwParams, mips)),
            ("scale", offset_of!(HwParams, scale)),
            ("bias", offset_of!(HwParams, bias)),
            ("levels", offset_of!(HwParams, levels)),
            ("anisotropy", offset_of!(HwParams, anisotropy)),
        ];
        assert_eq!(hw.len(), rust.len());
        for ((f, off, _), (rf, roff)) in hw.iter().zip(rust) {
            assert_eq!((f.as_str(), *off), (rf, roff));
        }
        assert_eq!(hw[6].2, MAX_LEVELS * size_of::<LevelEntry>());
        assert_eq!(wgsl_layout(w, "HwParams").1, size_of::<HwParams>());
        // 16 (4 u32) + 16 (scale) + 16 (bias) + 14 levels of 32 bytes + 16 (anisotropy).
        assert_eq!(size_of::<HwParams>(), 48 + 14 * 32 + 16);
        assert_eq!(MAX_LEVELS, usize::from(Resolution::MAX_LOG2) + 1);
        assert_eq!(
            wgsl_layout(w, "FaceFrame").1 as u64,
            size_of::<crate::layout::FaceFrame>() as u64
        );
        assert_eq!(
            size_of::<crate::layout::FaceFrame>() as u64,
            FACE_FRAME_BYTES
        );
    }

    fn two_faces() -> MipChain {
        let topo = Topology::from_triangles(&[[0, 1, 2], [0, 2, 3]], 4).unwrap();
        let res = [Resolution::new(4).unwrap(), Resolution::new(1).unwrap()];
        let c = MeshColors::from_fn(topo, &res, &[glam::Vec3::ZERO; 4], |s| {
            glam::Vec4::new(s.bary.x, s.bary.y, s.bary.z, 1.0)
        })
        .unwrap();
        MipChain::build(&c)
    }

    #[test]
    fn dense_len_counts_every_level() {
        let chain = two_faces();
        // Face 0: levels 0..=2: 3 + 6 + 15; face 1: level 0: 3.
        assert_eq!(dense_len(&chain, true), 3 + 6 + 15 + 3);
        assert_eq!(dense_len(&chain, false), 15 + 3);
    }

    #[test]
    fn dense_lattice_is_row_by_row_per_level() {
        let chain = two_faces();
        for mips in [true, false] {
            let d = DenseLattice::build(&chain, mips).unwrap();
            assert_eq!(d.colors.len() as u64, dense_len(&chain, mips));
            assert_eq!(d.bytes(), (d.colors.len() as u64 + 2) * 16);
            let first = if mips { 0 } else { 2 };
            assert_eq!(
                d.faces[0],
                FaceEntry {
                    base: 0,
                    level: 2,
                    first,
                    pad: 0
                }
            );
            // Face 1 starts right after face 0's levels.
            let face0 = if mips { 3 + 6 + 15 } else { 15 };
            assert_eq!(d.faces[1].base, face0);
            assert_eq!((d.faces[1].level, d.faces[1].first), (0, 0));
            // Finest level of face 0: row j, column i at base + offset of the row.
            let base = if mips { 3 + 6 } else { 0 };
            let (mut at, r) = (base, 4u32);
            for j in 0..=r {
                for i in 0..=r - j {
                    assert_eq!(d.colors[at], chain.point(0, 2, i, j).to_array(), "{i} {j}");
                    at += 1;
                }
            }
        }
    }

    #[test]
    fn dense_lattice_is_refused_over_the_limits() {
        let mut chain = two_faces();
        let n = dense_len(&chain, true);
        let bytes = (n + 2) * COLOR_BYTES;
        let mut topo = chain.topology().clone();
        topo.set_limits(crate::Limits {
            max_bytes: bytes - 1,
        });
        let c = MeshColors::new(topo, &[Resolution::new(4).unwrap(), Resolution::ONE]).unwrap();
        chain = MipChain::build(&c);
        assert_eq!(
            DenseLattice::build(&chain, true),
            Err(Error::TooLarge {
                what: "dense lattice (bytes)",
                size: bytes,
                limit: bytes - 1
            })
        );
        assert!(DenseLattice::build(&chain, false).is_ok());
    }

    #[test]
    fn filter_codes_are_the_shaders() {
        assert_eq!(Filter::ALL.map(filter_code), [0, 1, 2]);
        let p = ExactParams::new(7, Filter::Trilinear, 9, true);
        assert_eq!(bytemuck::cast::<_, [u32; 4]>(p), [7, 2, 9, 1]);
    }

    #[test]
    fn chunks_respect_workgroup_and_binding_limits() {
        assert_eq!(chunk_capacity(65_535, 128 << 20, 20), 65_535 * 64);
        assert_eq!(chunk_capacity(65_535, 1 << 20, 20), (1 << 20) / 20);
        assert_eq!(chunk_capacity(65_535, 1000, 20), 50);
        // Results (16 bytes) bound it when queries are smaller.
        assert_eq!(chunk_capacity(65_535, 1600, 8), 100);
        assert_eq!(chunk_capacity(0, 0, 20), 1);
    }

    #[test]
    fn infinite_lods_become_finite_and_select_the_same_levels() {
        let qs = [
            Query::new(0, [1.0, 0.0, 0.0], f32::INFINITY),
            Query::new(0, [1.0, 0.0, 0.0], f32::NEG_INFINITY),
            Query::new(0, [1.0, 0.0, 0.0], 0.25),
        ];
        let f = finite_lods(&qs);
        assert!(f.iter().all(|q| q.lod.is_finite()));
        for (a, b) in qs.iter().zip(f.iter()) {
            for filter in Filter::ALL {
                assert_eq!(
                    select_levels(filter, 5, a.lod),
                    select_levels(filter, 5, b.lod)
                );
            }
        }
        assert!(matches!(finite_lods(&qs[2..]), Cow::Borrowed(_)));
    }

    #[test]
    fn without_mips_only_the_finest_level_is_answered() {
        let levels = [2u8, 0];
        let fine = Query::new(0, [1.0, 0.0, 0.0], 0.0);
        let coarse = Query::new(0, [1.0, 0.0, 0.0], 1.5);
        assert!(check_levels(&levels, false, Filter::Linear, &[fine]).is_ok());
        assert!(matches!(
            check_levels(&levels, false, Filter::Trilinear, &[fine, coarse]),
            Err(Error::Unsupported(m)) if m.starts_with("query 1 ")
        ));
        assert!(check_levels(&levels, true, Filter::Trilinear, &[coarse]).is_ok());
        assert_eq!(
            check_levels(
                &levels,
                false,
                Filter::Linear,
                &[Query::new(5, [1.0, 0.0, 0.0], 0.0)]
            ),
            Err(Error::FaceOutOfRange { face: 5, faces: 2 })
        );
    }

    #[test]
    fn hardware_plan_sizes_levels_and_uploads() {
        let chain = two_faces();
        for placement in [LevelPlacement::Tight, LevelPlacement::Halving] {
            let layout = TextureLayout::build(
                &chain,
                LayoutOptions {
                    placement,
                    ..LayoutOptions::default()
                },
            )
            .unwrap();
            let bpp = u64::from(layout.format().bytes_per_texel());
            for mips in [true, false] {
                let plan = HardwarePlan::new(&chain, &layout, mips, true, 1 << 14);
                assert!(plan.size.iter().all(|s| s.is_power_of_two()), "{plan:?}");
                assert_eq!(plan.need.len(), usize::from(layout.level_count()));
                // Faces at levels 2 and 0: without mips level 1 is left out.
                assert_eq!(plan.need[1], mips);
                let ups = plan.uploads(&layout);
                assert!(ups.iter().all(|u| plan.need[usize::from(u.level)]));
                let written: u64 = ups
                    .iter()
                    .map(|u| u64::from(u.extent[0]) * u64::from(u.extent[1]) * bpp)
                    .sum();
                assert_eq!(written, plan.texel_bytes);
                assert!(plan.allocated_bytes >= plan.texel_bytes);
                for u in &ups {
                    let e = plan.levels[usize::from(u.level)];
                    assert_eq!(e.offset_size[..2], [u.offset[0] as f32, u.offset[1] as f32]);
                    assert_eq!(e.mip[0], u.mip as f32);
                    // Every level fits its mip of the texture.
                    let m = [
                        (plan.size[0] >> u.mip).max(1),
                        (plan.size[1] >> u.mip).max(1),
                    ];
                    assert!(u.offset[0] + u.extent[0] <= m[0] && u.offset[1] + u.extent[1] <= m[1]);
                }
                let p = HwParams::new(&layout, &plan.levels, 5, Filter::Nearest, mips);
                assert_eq!(
                    (p.count, p.mode, p.face_count, p.mips),
                    (5, 0, 2, u32::from(mips))
                );
                assert_eq!(p.levels, plan.levels);
                let exact = HardwarePlan::new(&chain, &layout, mips, false, 1 << 14);
                assert!(exact.size[0] <= plan.size[0] && exact.size[1] <= plan.size[1]);
                assert_eq!(exact.texel_bytes, plan.texel_bytes);
            }
        }
    }

    #[test]
    fn layouts_are_refused_past_the_layer_limit() {
        let chain = two_faces();
        let o = HardwareOptions::default();
        let l = o
            .build_layout(&chain, TexelFormat::Rgba8Unorm, 1 << 14, 2048, "layers")
            .unwrap();
        assert_eq!(l.options().packing, o.packing);
        assert_eq!(l.format(), TexelFormat::Rgba8Unorm);
        assert_eq!(
            o.build_layout(&chain, TexelFormat::Rgba8Unorm, 1 << 14, 0, "layers"),
            Err(Error::TooLarge {
                what: "layers",
                size: u64::from(l.page_count()),
                limit: 0
            })
        );
    }

    #[test]
    fn capabilities_follow_the_limits() {
        let s = software_capabilities(1600, false);
        assert_eq!((s.max_faces, s.mips, s.hdr), (100, false, true));
        let h = hardware_capabilities(
            TexelFormat::Rgba8Unorm,
            HardwareOptions::default(),
            true,
            4096,
            4000,
            None,
        );
        assert_eq!((h.max_faces, h.hdr), (100, false));
        assert_eq!(h.formats, [TexelFormat::Rgba8Unorm]);
        assert_eq!(h.max_texture_dimension, Some(4096));
        assert!(
            hardware_capabilities(
                TexelFormat::Rgba16Float,
                HardwareOptions::default(),
                true,
                4096,
                4000,
                None
            )
            .hdr
        );
        let d = HardwareOptions::default().describe(TexelFormat::Rgba8Unorm, "image");
        let o = HardwareOptions::default();
        assert_eq!(
            d,
            format!(
                "{} image, {} packing, {} levels, unorm {}",
                TexelFormat::Rgba8Unorm,
                o.packing.name(),
                o.placement.name(),
                o.unorm.name()
            )
        );
        assert!(
            !o.describe(TexelFormat::Rgba16Float, "texture")
                .contains("unorm")
        );
    }
}
