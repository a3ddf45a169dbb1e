//! Where slots go: the slot grid, the pages, and the levels' places on a page.
//!
//! A *slot* holds one face ([`Packing::Block`]) or two ([`Packing::Paired`],
//! [`Packing::Quad`]). At level `l`
//! (resolution `r = 2^l`) a slot is `(r + tx) x (r + ty)` texels, and slot `(gx, gy)` of a page
//! starts at `(gx (r + tx), gy (r + ty)) = r (gx, gy) + (gx tx, gy ty)`: an affine function of
//! `2^l`, which is what lets one 4D coordinate `(u0, u_delta)` per corner address every level.
//!
//! Slots are sorted by resolution, largest first, and filled row by row, page by page. A slot
//! of resolution `2^k` only has levels `0..=k`; because of the sort, the slots present at level
//! `l` are a prefix of every row and every page, so no slot of a coarser face shifts a finer
//! one. Level images are sized for page 0 (which holds the largest slots) and shared by every
//! page, so all pages are layers of one array texture.

use alloc::vec;
use alloc::vec::Vec;

use super::{LevelPlacement, Packing};
use crate::Error;

/// The grid and the level rectangles of one layout.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Geometry {
    pub(crate) tx: u32,
    pub(crate) ty: u32,
    pub(crate) cols: u32,
    pub(crate) rows: u32,
    pub(crate) pages: u32,
    /// Per absolute level: the level image's size.
    pub(crate) level_size: Vec<[u32; 2]>,
    /// Per absolute level: where the level image sits on the page (tight atlas); zero for a
    /// halving chain, whose levels are separate mip images.
    pub(crate) level_offset: Vec<[u32; 2]>,
    /// The page: the atlas (tight) or mip 0 (halving).
    pub(crate) page_size: [u32; 2],
    /// Texels allocated per page, all levels.
    pub(crate) page_texels: u64,
}

pub(crate) fn slot_extra(packing: Packing) -> (u32, u32) {
    match packing {
        Packing::Block | Packing::Quad => (1, 1),
        // Two triangles rotated by 180 degrees: their diagonals plus correction texels need
        // width r + 1 and height r + 4 so that neither's corrections touch the other's samples.
        Packing::Paired => (1, 4),
    }
}

/// (does not fit, texels, larger side): smaller is better.
type Key = (bool, u64, u64);

struct Plan {
    level_size: Vec<[u64; 2]>,
    level_offset: Vec<[u64; 2]>,
    page: [u64; 2],
    page_texels: u64,
}

/// `present[l]`: slots (of all pages) whose resolution is at least `2^l`, sorted largest first.
fn plan(
    placement: LevelPlacement,
    (tx, ty): (u32, u32),
    present: &[u64],
    cols: u64,
    rows: u64,
    max_dim: u64,
) -> Plan {
    let kmax = present.len() - 1;
    let per_page = cols * rows;
    let mut size = Vec::with_capacity(present.len());
    for (l, &n) in present.iter().enumerate() {
        let n = n.min(per_page);
        let r = 1u64 << l;
        let w = n.min(cols) * (r + u64::from(tx));
        let h = n.div_ceil(cols) * (r + u64::from(ty));
        size.push([w, h]);
    }
    match placement {
        LevelPlacement::Tight => {
            // The level rectangles, finest (largest) first, packed bottom-left on a skyline
            // for a few page widths: the finest level's width plus the widths of the next
            // coarser levels side by side. The smallest page that fits `max_dim` wins.
            let order: Vec<usize> = (0..=kmax).rev().collect();
            let mut widths = vec![size[kmax][0]];
            let mut acc = size[kmax][0];
            for &l in &order[1..] {
                acc += size[l][0];
                widths.push(acc);
            }
            let mut best: Option<(Key, Vec<[u64; 2]>, [u64; 2])> = None;
            for w in widths {
                let (offset, page) = skyline(&order, &size, w);
                let fits = page[0] <= max_dim && page[1] <= max_dim;
                let key = (!fits, page[0] * page[1], page[0].max(page[1]));
                if best.as_ref().is_none_or(|b| key < b.0) {
                    best = Some((key, offset, page));
                }
            }
            let ((_, texels, _), offset, page) = best.expect("at least one width");
            Plan {
                level_size: size,
                level_offset: offset,
                page,
                page_texels: texels,
            }
        }
        LevelPlacement::Halving => {
            // One ordinary mip chain: mip m = kmax - l is mip 0 halved m times (floor), so mip 0
            // must be large enough that every level still fits after halving.
            let mut page = [1u64, 1u64];
            for (l, s) in size.iter().enumerate() {
                let m = (kmax - l) as u32;
                page[0] = page[0].max(s[0] << m);
                page[1] = page[1].max(s[1] << m);
            }
            let mut level_size = Vec::with_capacity(size.len());
            let mut texels = 0;
            for l in 0..=kmax {
                let m = (kmax - l) as u32;
                let s = [(page[0] >> m).max(1), (page[1] >> m).max(1)];
                texels += s[0] * s[1];
                level_size.push(s);
            }
            Plan {
                level_size,
                level_offset: alloc::vec![[0, 0]; present.len()],
                page,
                page_texels: texels,
            }
        }
    }
}

/// Chooses the grid for `slot_levels` (each slot's finest level, sorted descending) under
/// `max_dim`, minimising pages, then allocated texels, then the page's aspect ratio.
pub(crate) fn choose(
    packing: Packing,
    placement: LevelPlacement,
    slot_levels: &[u8],
    max_dim: u32,
) -> Result<Geometry, Error> {
    let extra = slot_extra(packing);
    let kmax = slot_levels.first().copied().unwrap_or(0) as usize;
    let total = slot_levels.len() as u64;
    let present: Vec<u64> = (0..=kmax)
        .map(|l| slot_levels.iter().filter(|&&k| k as usize >= l).count() as u64)
        .collect();
    let d = u64::from(max_dim);
    let fits = |p: &Plan| p.page[0] <= d && p.page[1] <= d;
    let single = plan(placement, extra, &present, 1, 1, d);
    if !fits(&single) {
        return Err(Error::TooLarge {
            what: "texture page holding one block and its mip levels",
            size: single.page[0].max(single.page[1]),
            limit: d,
        });
    }
    // (pages, texels, aspect, cols, rows)
    let mut best: Option<(u64, u64, u64, u64, u64)> = None;
    let mut cols = 1u64;
    while cols <= total {
        if !fits(&plan(placement, extra, &present, cols, 1, d)) {
            break;
        }
        // Largest row count that fits: the page grows with rows, so bisect.
        let (mut lo, mut hi) = (1u64, total.div_ceil(cols));
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            if fits(&plan(placement, extra, &present, cols, mid, d)) {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        let rows = lo;
        let pages = total.div_ceil(cols * rows);
        let p = plan(placement, extra, &present, cols, rows, d);
        // Texels, with a penalty of 1/64 per unit of aspect ratio, so that a page only turns
        // into a long strip when that saves real memory (a strip has large coordinates, which
        // f32 resolves more coarsely, and is awkward to inspect).
        let (lo, hi) = (p.page[0].min(p.page[1]).max(1), p.page[0].max(p.page[1]));
        let texels = pages * p.page_texels;
        let key = (pages, texels + texels * (hi / lo) / 64, hi - lo, cols, rows);
        if best.is_none_or(|b| (key.0, key.1, key.2) < (b.0, b.1, b.2)) {
            best = Some(key);
        }
        cols += 1;
    }
    let (pages, _, _, cols, rows) = best.expect("the single-slot page fits");
    let p = plan(placement, extra, &present, cols, rows, d);
    // Everything fits under max_dim (a u32), so the narrowing below is lossless.
    let to32 = |v: [u64; 2]| [v[0] as u32, v[1] as u32];
    let pages = u32::try_from(pages).map_err(|_| Error::TooLarge {
        what: "texture pages",
        size: pages,
        limit: u64::from(u32::MAX),
    })?;
    Ok(Geometry {
        tx: extra.0,
        ty: extra.1,
        cols: cols as u32,
        rows: rows as u32,
        pages,
        level_size: p.level_size.into_iter().map(to32).collect(),
        level_offset: p.level_offset.into_iter().map(to32).collect(),
        page_size: to32(p.page),
        page_texels: p.page_texels,
    })
}

/// Bottom-left skyline packing of the rectangles `size[l]` for `l` in `order`, in a strip
/// `width` wide: each goes where its top is lowest (then leftmost). Returns the offsets by
/// level and the page size.
fn skyline(order: &[usize], size: &[[u64; 2]], width: u64) -> (Vec<[u64; 2]>, [u64; 2]) {
    // Segments (x, y): the skyline's height is y from x to the next segment's x.
    let mut sky: Vec<(u64, u64)> = vec![(0, 0)];
    let mut offset = vec![[0u64; 2]; size.len()];
    let (mut pw, mut ph) = (0u64, 0u64);
    for &l in order {
        let [w, h] = size[l];
        let mut best: Option<(u64, u64)> = None;
        for &(x, _) in &sky {
            if x + w > width && x > 0 {
                continue;
            }
            let y = sky
                .iter()
                .enumerate()
                .filter(|&(n, &(sx, _))| {
                    let end = sky.get(n + 1).map_or(u64::MAX, |s| s.0);
                    sx < x + w && end > x
                })
                .map(|(_, &(_, sy))| sy)
                .max()
                .unwrap_or(0);
            if best.is_none_or(|(by, bx)| (y + h, x) < (by + size[l][1], bx)) {
                best = Some((y, x));
            }
        }
        let (y, x) = best.expect("x = 0 is always a candidate");
        offset[l] = [x, y];
        pw = pw.max(x + w);
        ph = ph.max(y + h);
        // Raise [x, x + w) to y + h.
        let end = x + w;
        let after = sky
            .iter()
            .rev()
            .find(|&&(sx, _)| sx <= end)
            .map_or(0, |s| s.1);
        sky.retain(|&(sx, _)| sx < x || sx > end);
        sky.push((x, y + h));
        if !sky.iter().any(|&(sx, _)| sx == end) {
            sky.push((end, after));
        }
        sky.sort_unstable();
        sky.dedup_by(|b, a| a.1 == b.1);
    }
    (offset, [pw, ph])
}
