//! The hardware path's upload plan, and how a batch is cut into dispatches.

use alloc::borrow::Cow;
use alloc::format;
use alloc::vec;
use alloc::vec::Vec;

use bytemuck::Zeroable;

use meshcolors::filter::select_levels;
use meshcolors::layout::{LevelPlacement, TextureLayout};
use meshcolors::{Error, Filter, MipChain, Query};

use crate::*;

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
/// The queries are already validated ([`meshcolors::validate_batch`]); a face out of range is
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
