//! Welding: one vertex per position, so that faces meeting at a position share it.
//!
//! glTF files repeat a position once per primitive and once per distinct attribute tuple (every
//! UV or normal seam), and some OBJ files repeat `v` lines per group; the surface is only
//! connected for mesh colors once those copies are one vertex. [`weld`] does that, in order:
//!
//! 1. **Merge.** Positions that are equal (as `f32` values: `-0.0` and `0.0` are equal) are
//!    always one vertex. With an epsilon `e > 0`, a position also merges into an earlier kept
//!    position at Euclidean distance `<= e` (computed in `f64`). Positions are visited in index
//!    order and each merges into the *lowest-indexed* kept position within reach, whose value
//!    it takes; so the result is deterministic, and every merged position is within `e` of the
//!    one it became (no chains: a position within `e` of a merged one but farther than `e`
//!    from its survivor stays apart).
//! 2. **Drop degenerate triangles**: those that now repeat a vertex (counted in
//!    [`ImportSummary::degenerate_dropped`]), with their per-corner attributes and material.
//! 3. **Leave out unused positions**, keeping the others in index order.
//!
//! Counts, with `n` the positions before: [`ImportSummary::welded`] is the positions some face
//! used that merged into another, [`ImportSummary::unused_vertices`] the positions left out
//! otherwise (no face used them, or only dropped triangles did), so
//! `n = positions + welded + unused` for the counts this call adds.
//!
//! # Cost
//! Exact merging hashes the bit patterns; epsilon merging hashes each position to a grid cell
//! of side slightly above `e` and searches the 27 cells around it. Both are linear in the
//! positions: kept positions are more than `e` apart, so a cell holds a bounded number of them.

use std::collections::HashMap;

use glam::{DVec3, Vec3};
use meshcolors::{Error, Limits};

use super::ImportErrorKind;
use crate::{Asset, ImportSummary};

/// What one call of [`weld`] changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WeldCounts {
    /// Positions some face used that merged into another.
    pub welded: usize,
    /// Triangles dropped because they repeat a vertex after the merge.
    pub degenerate: usize,
    /// Positions left out because no kept face uses them.
    pub unused: usize,
}

const WHAT: &str = "weld map";

/// Welds `asset` in place (see the [module docs](self)) and adds the counts to its summary;
/// also recounts [`ImportSummary::triangles`], [`ImportSummary::faces_without_uvs`] and
/// [`ImportSummary::faces_without_colors`], and sets [`Asset::face_uvs`] /
/// [`Asset::face_colors`] to `None` when no face is left with them.
///
/// Errors: [`ImportErrorKind::BadOption`] for an `epsilon` that is negative or not finite,
/// [`ImportErrorKind::Limit`] when the maps need more than `limits`, and
/// [`ImportErrorKind::AllDegenerate`] when no triangle is left (an asset with no faces to
/// begin with is [`ImportErrorKind::NoFaces`]).
pub fn weld(
    asset: &mut Asset,
    epsilon: Option<f32>,
    limits: &Limits,
) -> Result<WeldCounts, ImportErrorKind> {
    if let Some(e) = epsilon.filter(|e| !(e.is_finite() && *e >= 0.0)) {
        return Err(ImportErrorKind::BadOption(format!(
            "weld epsilon {e} is not a finite number >= 0"
        )));
    }
    if asset.faces.is_empty() {
        return Err(ImportErrorKind::NoFaces);
    }
    let n = asset.positions.len();
    let limit = |e| ImportErrorKind::Limit(e);
    // Which positions some face uses, before the merge.
    let mut used = limits.vec_filled(WHAT, n as u64, false).map_err(limit)?;
    for t in &asset.faces {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let survivor = match epsilon {
        Some(e) if e > 0.0 => merge_within(&asset.positions, e, limits),
        _ => merge_equal(&asset.positions, limits),
    }
    .map_err(limit)?;

    let mut keep = limits
        .vec_with_capacity::<bool>(WHAT, asset.faces.len() as u64)
        .map_err(limit)?;
    let mut degenerate = 0;
    for t in &mut asset.faces {
        *t = t.map(|v| survivor[v as usize]);
        let ok = t[0] != t[1] && t[1] != t[2] && t[2] != t[0];
        degenerate += usize::from(!ok);
        keep.push(ok);
    }
    if degenerate == asset.faces.len() {
        return Err(ImportErrorKind::AllDegenerate {
            faces: degenerate + asset.summary.degenerate_dropped,
        });
    }
    if degenerate > 0 {
        retain(&mut asset.faces, &keep);
        if let Some(uvs) = &mut asset.face_uvs {
            retain(uvs, &keep);
        }
        if let Some(colors) = &mut asset.face_colors {
            retain(colors, &keep);
        }
        retain(&mut asset.face_material, &keep);
    }

    // New index of each survivor some kept face uses, in index order.
    let mut new_index = limits.vec_filled(WHAT, n as u64, u32::MAX).map_err(limit)?;
    for t in &asset.faces {
        for &v in t {
            new_index[v as usize] = 0;
        }
    }
    let mut kept = 0u32;
    for slot in &mut new_index {
        if *slot == 0 {
            *slot = kept;
            kept += 1;
        }
    }
    let mut positions = limits
        .vec_with_capacity(WHAT, u64::from(kept))
        .map_err(limit)?;
    positions.extend(
        asset
            .positions
            .iter()
            .zip(&new_index)
            .filter(|&(_, &s)| s != u32::MAX)
            .map(|(p, _)| *p),
    );
    for t in &mut asset.faces {
        *t = t.map(|v| new_index[v as usize]);
    }
    let welded = (0..n)
        .filter(|&v| used[v] && survivor[v] != v as u32)
        .count();
    let counts = WeldCounts {
        welded,
        degenerate,
        unused: n - positions.len() - welded,
    };
    asset.positions = positions;
    // The contract: `None` when no face has UVs (or colors), also after dropping faces.
    if asset
        .face_uvs
        .as_ref()
        .is_some_and(|u| u.iter().all(Option::is_none))
    {
        asset.face_uvs = None;
    }
    if asset
        .face_colors
        .as_ref()
        .is_some_and(|c| c.iter().all(Option::is_none))
    {
        asset.face_colors = None;
    }
    let s: &mut ImportSummary = &mut asset.summary;
    s.welded += counts.welded;
    s.degenerate_dropped += counts.degenerate;
    s.unused_vertices += counts.unused;
    s.triangles = asset.faces.len();
    s.faces_without_uvs = asset
        .face_uvs
        .as_ref()
        .map_or(0, |u| u.iter().filter(|x| x.is_none()).count());
    s.faces_without_colors = asset
        .face_colors
        .as_ref()
        .map_or(0, |u| u.iter().filter(|x| x.is_none()).count());
    Ok(counts)
}

/// Keeps `v[i]` where `keep[i]`.
fn retain<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut i = 0;
    v.retain(|_| {
        i += 1;
        keep[i - 1]
    });
}

/// A hash map with room for `n` entries, checked against `limits` (a generous bound of twice
/// the entry size plus the control byte per slot).
fn map_with_capacity<K: std::hash::Hash + Eq, V>(
    n: usize,
    limits: &Limits,
) -> Result<HashMap<K, V>, Error> {
    let entry = (std::mem::size_of::<(K, V)>() + 1) as u64;
    limits.check(WHAT, n as u64, 2 * entry)?;
    let mut m = HashMap::new();
    m.try_reserve(n).map_err(|_| Error::TooLarge {
        what: WHAT,
        size: n as u64 * 2 * entry,
        limit: limits.max_bytes,
    })?;
    Ok(m)
}

/// The survivor of each position when equal positions merge into the lowest index.
fn merge_equal(positions: &[Vec3], limits: &Limits) -> Result<Vec<u32>, Error> {
    let mut first: HashMap<[u32; 3], u32> = map_with_capacity(positions.len(), limits)?;
    let mut survivor = limits.vec_with_capacity(WHAT, positions.len() as u64)?;
    for (v, p) in positions.iter().enumerate() {
        // `+ 0.0` turns `-0.0` into `0.0`: equal values, one key.
        let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits);
        survivor.push(*first.entry(key).or_insert(v as u32));
    }
    Ok(survivor)
}

/// The survivor of each position when positions within `e` (Euclidean, `f64`) merge into the
/// lowest-indexed kept position (see the [module docs](self)).
fn merge_within(positions: &[Vec3], e: f32, limits: &Limits) -> Result<Vec<u32>, Error> {
    // Cells slightly larger than `e`: two positions within `e` then lie in the same or
    // neighbouring cells despite the rounding of `p / side`. That rounding is small: two
    // *distinct* f32 coordinates within `e` of each other are at most about `2^24 e` from 0
    // (f32 spacing is at most `|x| 2^-23`), so `p / side` is below `2^25` there and its f64
    // rounding (`2^-28`) is far below the margin `2^-10`. Equal coordinates give equal cells
    // whatever their size. Cells are keyed by the f64 value of `floor(p / side)` (not an
    // integer cast, which would saturate and pile far-away positions into one cell): distinct
    // f32 coordinates keep distinct cells however large `p / side` is.
    let reach = f64::from(e);
    let side = reach * (1.0 + 1.0 / 1024.0);
    let key = |c: DVec3| -> [u64; 3] { (c + DVec3::ZERO).to_array().map(f64::to_bits) };
    // Kept positions per cell, as a linked list through `next` (newest first).
    let mut head: HashMap<[u64; 3], u32> = map_with_capacity(positions.len(), limits)?;
    let mut next: Vec<u32> = limits.vec_filled(WHAT, positions.len() as u64, u32::MAX)?;
    let mut survivor = limits.vec_with_capacity(WHAT, positions.len() as u64)?;
    for (v, p) in positions.iter().enumerate() {
        let p = p.as_dvec3();
        let c = (p / side).floor();
        let mut best = u32::MAX;
        for dx in [-1.0, 0.0, 1.0] {
            for dy in [-1.0, 0.0, 1.0] {
                for dz in [-1.0, 0.0, 1.0] {
                    // Past 2^53, `c + 1 == c`: the same cell is searched again, harmlessly.
                    let n = key(c + DVec3::new(dx, dy, dz));
                    let mut k = head.get(&n).copied().unwrap_or(u32::MAX);
                    while k != u32::MAX {
                        if k < best && positions[k as usize].as_dvec3().distance(p) <= reach {
                            best = k;
                        }
                        k = next[k as usize];
                    }
                }
            }
        }
        if best == u32::MAX {
            best = v as u32;
            let h = head.entry(key(c)).or_insert(u32::MAX);
            next[v] = *h;
            *h = v as u32;
        }
        survivor.push(best);
    }
    Ok(survivor)
}
