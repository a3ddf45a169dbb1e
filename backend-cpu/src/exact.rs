//! The dense per-face lattice and the exact filtering kernels that read it.
//!
//! # Layout
//! Every face owns one contiguous block of colors. With mip levels the block holds the face's
//! levels `0..=k_f` *coarsest first*, so level `k` starts at the fixed offset
//! [`LEVEL_START`]`[k]` whatever the face's finest level `k_f`; without mip levels it holds
//! level `k_f` alone. A level of resolution `r` holds all `(r+1)(r+2)/2` lattice points, row by
//! row in `j`: point `(i, j)` is at `row(r, j) + i` with `row(r, j) = j (2r + 3 - j) / 2`, and
//! row `j + 1` starts `r + 1 - j` points after row `j`. Vertex and edge samples (and the points
//! a finer face interpolates on a coarser edge) are copied into every face that uses them, so a
//! query is a table lookup, a `locate` and three loads, with no branch on the kind of element.
//!
//! # Exactness
//! The `f32` kernels here are [`meshcolors::filter::sample`] specialised: the same operations
//! in the same order on the same stored values, so they give the same bits (the crate's tests
//! check it query by query). Two things differ only in *how* they compute, not in what:
//! `floor` of a value known to be in `[0, 2^13]` is an integer conversion (truncation equals
//! floor for non-negative values), and the sub-triangle is picked with selects instead of a
//! branch. The `f64` (gold) kernels call the generic functions of [`meshcolors::filter`]
//! directly.

use meshcolors::filter::{self, Cell, LevelBlend};
use meshcolors::glam::{DVec4, Vec4};
use meshcolors::{Color, Error, Filter, Limits, Query, Resolution};

use crate::huge_pages;

/// Points in a level of absolute level `k` (resolution `2^k`): `(r+1)(r+2)/2`.
pub(crate) const fn level_points(k: u8) -> usize {
    let r = 1usize << k;
    (r + 1) * (r + 2) / 2
}

/// `LEVEL_START[k]`: where level `k` starts in a face block that holds levels `0..=k_f`
/// coarsest first; `LEVEL_START[k_f + 1]` is the size of such a block.
pub(crate) const LEVEL_START: [usize; Resolution::MAX_LOG2 as usize + 2] = {
    let mut s = [0usize; Resolution::MAX_LOG2 as usize + 2];
    let mut k = 1;
    while k < s.len() {
        s[k] = s[k - 1] + level_points((k - 1) as u8);
        k += 1;
    }
    s
};

/// Offset of row `j` in a level of resolution `r`.
#[inline(always)]
fn row(r: u32, j: u32) -> usize {
    (j as usize * (2 * r as usize + 3 - j as usize)) / 2
}

/// One face's block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FaceBlock {
    /// Where the block starts in [`Lattice::colors`].
    pub(crate) base: usize,
    /// The face's finest absolute level.
    pub(crate) level: u8,
}

/// A [`FaceBlock`] in 8 bytes (level in the low byte), so that the face table of a large
/// mesh stays in cache.
#[inline(always)]
fn pack(f: FaceBlock) -> u64 {
    ((f.base as u64) << 8) | u64::from(f.level)
}

#[inline(always)]
pub(crate) fn unpack(p: u64) -> FaceBlock {
    FaceBlock {
        base: (p >> 8) as usize,
        level: p as u8,
    }
}

/// Every face's lattice at every level it needs, expanded.
///
/// Invariant, relied on by the unchecked loads of the AVX2 kernel (`pipeline/avx2.rs`): each
/// face's block, `LEVEL_START[level + 1]` colors with mips and `level_points(level)` without,
/// from its `base`, lies inside `colors`. [`Lattice::build`] lays the blocks out end to end
/// and nothing changes `faces`, `mips` or the length of `colors` afterwards.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Lattice {
    /// Packed [`FaceBlock`]s.
    pub(crate) faces: Vec<u64>,
    pub(crate) colors: Vec<Vec4>,
    /// Whether blocks hold all levels (else the finest only).
    pub(crate) mips: bool,
    /// Whether `colors` was advised for huge pages and the OS took the advice.
    pub(crate) huge_pages: bool,
}

impl Lattice {
    /// Builds the lattice of `face_levels.len()` faces; `point(face, level, i, j)` gives the
    /// color of a lattice point (`i + j <= 2^level`, `level <= face_levels[face]`). The
    /// colors are advised for huge pages (or against them) before they are written.
    ///
    /// Errors: [`Error::TooLarge`] when the lattice would take more than `limits` allow (the
    /// mesh's [`Topology::limits`](meshcolors::Topology::limits)) or overflow the address
    /// space, checked before allocating; [`Error::Backend`] when the allocation fails, and
    /// whatever `point` returns.
    pub(crate) fn build(
        face_levels: &[u8],
        mips: bool,
        huge: bool,
        limits: &Limits,
        mut point: impl FnMut(u32, u8, u32, u32) -> Result<Color, Error>,
    ) -> Result<Lattice, Error> {
        limits.check(
            "CPU lattice face table (bytes)",
            face_levels.len() as u64,
            size_of::<u64>() as u64,
        )?;
        let mut faces = Vec::new();
        faces
            .try_reserve_exact(face_levels.len())
            .map_err(|e| Error::Backend(format!("face table: {e}")))?;
        let mut total: usize = 0;
        for &k in face_levels {
            if k > Resolution::MAX_LOG2 {
                return Err(Error::InvalidResolutionLog2 { log2: k });
            }
            faces.push(pack(FaceBlock {
                base: total,
                level: k,
            }));
            let n = if mips {
                LEVEL_START[k as usize + 1]
            } else {
                level_points(k)
            };
            total = total.checked_add(n).ok_or(Error::TooLarge {
                what: "expanded lattice colors",
                size: u64::MAX,
                limit: usize::MAX as u64,
            })?;
        }
        limits.check(
            "CPU expanded lattice (bytes)",
            total as u64,
            size_of::<Vec4>() as u64,
        )?;
        // The packed face table keeps 56 bits of offset (in u64: a 32-bit usize, as on wasm32,
        // is the smaller bound then).
        let limit =
            ((isize::MAX as usize / size_of::<Vec4>()) as u64).min((1u64 << 56) - 1) as usize;
        if total > limit {
            return Err(Error::TooLarge {
                what: "expanded lattice colors",
                size: total as u64,
                limit: limit as u64,
            });
        }
        let mut colors = Vec::new();
        colors.try_reserve_exact(total).map_err(|e| {
            Error::Backend(format!(
                "out of memory for the expanded lattice ({} bytes): {e}",
                total as u64 * size_of::<Vec4>() as u64
            ))
        })?;
        let huge_pages = huge_pages::advise(&colors, huge) && huge;
        for (f, &kf) in face_levels.iter().enumerate() {
            let levels = if mips { 0..=kf } else { kf..=kf };
            for k in levels {
                let r = 1u32 << k;
                for j in 0..=r {
                    for i in 0..=r - j {
                        colors.push(point(f as u32, k, i, j)?);
                    }
                }
            }
        }
        debug_assert_eq!(colors.len(), total);
        Ok(Lattice {
            faces,
            colors,
            mips,
            huge_pages,
        })
    }

    /// Moves the colors into a fresh allocation, advised for huge pages (`huge`) or against
    /// them before it is written. Errors: [`Error::Backend`] when the allocation fails (the
    /// lattice is then unchanged).
    pub(crate) fn reback(&mut self, huge: bool) -> Result<(), Error> {
        let mut colors = Vec::new();
        colors
            .try_reserve_exact(self.colors.len())
            .map_err(|e| Error::Backend(format!("out of memory copying the lattice: {e}")))?;
        self.huge_pages = huge_pages::advise(&colors, huge) && huge;
        colors.extend_from_slice(&self.colors);
        self.colors = colors;
        Ok(())
    }

    /// Bytes held.
    pub(crate) fn bytes(&self) -> u64 {
        (self.colors.len() * size_of::<Vec4>() + self.faces.len() * size_of::<u64>()) as u64
    }

    /// Where level `k` of `face` starts; `k` is the face's finest level when blocks hold only
    /// that.
    #[inline(always)]
    fn level_start(&self, face: FaceBlock, k: u8) -> usize {
        if self.mips {
            face.base + LEVEL_START[k as usize]
        } else {
            face.base
        }
    }

    /// Lattice point `(i, j)` of `face` at level `k`.
    #[inline(always)]
    fn load(&self, face: FaceBlock, k: u8, i: u32, j: u32) -> Vec4 {
        self.colors[self.level_start(face, k) + row(1 << k, j) + i as usize]
    }

    // ---- f32: the same bits as `filter::sample` ----

    /// Where linear filtering of one level reads, and with which weights.
    #[inline(always)]
    fn linear_tap(&self, face: FaceBlock, k: u8, b: [f32; 3]) -> Tap {
        let r = 1u32 << k;
        let start = self.level_start(face, k);
        let (i, j, fx, fy, _, kind) = locate_f32(r, b);
        let row0 = start + row(r, j) + i as usize;
        if kind == Kind::Point {
            return Tap::point(row0);
        }
        let row1 = row0 + (r + 1 - j) as usize;
        // Up: a = (i,j), b = (i+1,j), c = (i,j+1), weights (fx, fy).
        // Down: a = (i+1,j+1), b = (i,j+1), c = (i+1,j), weights (1-fx, 1-fy).
        // Selects rather than a branch: which one a query needs is a coin toss.
        let down = kind == Kind::Down;
        Tap {
            a: if down { row1 + 1 } else { row0 },
            b: if down { row1 } else { row0 + 1 },
            c: if down { row0 + 1 } else { row1 },
            u: if down { 1.0 - fx } else { fx },
            v: if down { 1.0 - fy } else { fy },
            point: false,
        }
    }

    /// Where nearest filtering of one level reads.
    #[inline(always)]
    fn nearest_tap(&self, face: FaceBlock, k: u8, b: [f32; 3]) -> Tap {
        let r = 1u32 << k;
        let (i, j, fx, fy, g, kind) = locate_f32(r, b);
        let cell = match kind {
            Kind::Point => Cell::Point(i, j),
            Kind::Up => Cell::Up(i, j, fx, fy, g),
            Kind::Down => Cell::Down(i, j, fx, fy, g),
        };
        let (i, j) = filter::nearest(cell);
        Tap::point(self.level_start(face, k) + row(r, j) + i as usize)
    }

    /// The taps of one query, validated by the caller (and, without mip levels, known to read
    /// only the finest level).
    #[inline(always)]
    fn taps(&self, filter: Filter, q: &Query) -> Taps {
        let face = unpack(self.faces[q.face as usize]);
        let blend = select_levels_f32(filter, face.level, q.lod);
        let tap = |k: u8| match filter {
            Filter::Nearest => self.nearest_tap(face, k, q.bary),
            Filter::Linear | Filter::Trilinear => self.linear_tap(face, k, q.bary),
        };
        let fine = tap(blend.fine);
        let coarse = if blend.t == 0.0 {
            fine
        } else {
            tap(blend.fine - 1)
        };
        Taps {
            fine,
            coarse,
            t: blend.t,
        }
    }

    #[inline(always)]
    fn apply_tap(&self, t: &Tap) -> Vec4 {
        let ca = self.colors[t.a];
        if t.point {
            return ca;
        }
        let (cb, cc) = (self.colors[t.b], self.colors[t.c]);
        ca + (cb - ca) * t.u + (cc - ca) * t.v
    }

    #[inline(always)]
    fn apply(&self, t: &Taps) -> Vec4 {
        let a = self.apply_tap(&t.fine);
        if t.t == 0.0 {
            return a;
        }
        let c = self.apply_tap(&t.coarse);
        a + (c - a) * t.t
    }

    /// The indices in `colors` that filtering the validated `q` reads, whatever the kernel:
    /// the fine level's taps `a`, `b`, `c`, then the coarse level's. A point's three are its
    /// one color, and a query that reads one level (`t = 0`) repeats its fine taps.
    pub(crate) fn read_indices(&self, filter: Filter, q: &Query) -> [usize; 6] {
        let taps = self.taps(filter, q);
        let three = |t: &Tap| if t.point { [t.a; 3] } else { [t.a, t.b, t.c] };
        let ([a, b, c], [d, e, f]) = (three(&taps.fine), three(&taps.coarse));
        [a, b, c, d, e, f]
    }

    /// Filters validated `queries` into `out` (same length) in `f32`.
    ///
    /// Queries go in groups of [`GROUP`]: first every address of the group, then every load.
    /// The loads of a group are independent of each other, so the CPU has them all in flight
    /// at once; one query at a time, each waits on its own face-table entry first and the
    /// memory system sits idle (measured: 2.7x slower per query on the bench's 239 MiB lattice).
    #[inline]
    pub(crate) fn sample_f32(&self, filter: Filter, queries: &[Query], out: &mut [Color]) {
        let mut taps = [Taps::default(); GROUP];
        for (qs, os) in queries.chunks(GROUP).zip(out.chunks_mut(GROUP)) {
            for (q, t) in qs.iter().zip(taps.iter_mut()) {
                *t = self.taps(filter, q);
            }
            for (t, o) in taps.iter().zip(os.iter_mut()) {
                *o = self.apply(t);
            }
        }
    }

    // ---- f64: the gold reference, the same bits as `filter::sample_f64` ----

    fn level_f64(&self, face: FaceBlock, k: u8, filter: Filter, b: [f64; 3]) -> [f64; 4] {
        let cell = filter::locate(1u32 << k, b);
        match filter {
            Filter::Nearest => {
                let (i, j) = filter::nearest(cell);
                self.load(face, k, i, j).as_dvec4().to_array()
            }
            Filter::Linear | Filter::Trilinear => {
                filter::linear(cell, |i, j| self.load(face, k, i, j).as_dvec4().to_array())
            }
        }
    }

    /// One query in `f64`, validated by the caller.
    pub(crate) fn sample_f64(&self, filter: Filter, q: &Query) -> DVec4 {
        let face = unpack(self.faces[q.face as usize]);
        let b = q.bary.map(f64::from);
        let blend = filter::select_levels(filter, face.level, q.lod);
        let a = self.level_f64(face, blend.fine, filter, b);
        if blend.t == 0.0 {
            return DVec4::from_array(a);
        }
        let c = self.level_f64(face, blend.fine - 1, filter, b);
        let t = f64::from(blend.t);
        DVec4::from_array(core::array::from_fn(|n| a[n] + (c[n] - a[n]) * t))
    }

    /// Whether a (validated) query reads only levels this lattice holds.
    #[inline]
    pub(crate) fn holds_levels(&self, filter: Filter, q: &Query) -> bool {
        if self.mips {
            return true;
        }
        let kf = unpack(self.faces[q.face as usize]).level;
        let blend = filter::select_levels(filter, kf, q.lod);
        blend.fine == kf && blend.t == 0.0
    }
}

/// Queries whose addresses are computed before any of their colors is loaded.
const GROUP: usize = 16;

/// Three colors and two weights: `a + (b - a) u + (c - a) v`, or `a` alone for a point.
#[derive(Debug, Clone, Copy, Default)]
struct Tap {
    a: usize,
    b: usize,
    c: usize,
    u: f32,
    v: f32,
    point: bool,
}

impl Tap {
    #[inline(always)]
    fn point(n: usize) -> Tap {
        Tap {
            a: n,
            b: n,
            c: n,
            u: 0.0,
            v: 0.0,
            point: true,
        }
    }
}

/// A query's taps at its two levels, blended `fine + (coarse - fine) t`; `t = 0` reads `fine`
/// only.
#[derive(Debug, Clone, Copy, Default)]
struct Taps {
    fine: Tap,
    coarse: Tap,
    t: f32,
}

/// The kind of [`Cell`], with its fields kept apart so that the kernel can select on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Point,
    Up,
    Down,
}

/// [`filter::locate`] for `f32`: the same operations in the same order. Returns
/// `(i, j, fx, fy, g, kind)`, `g` the third weight [`filter::nearest`] compares (unused, and
/// optimised away, in the linear kernel).
#[inline(always)]
fn locate_f32(r: u32, b: [f32; 3]) -> (u32, u32, f32, f32, f32, Kind) {
    let [b0, b1, b2] = filter::clamp_weights(b);
    let s = b0 + b1 + b2;
    let rr = r as f32;
    let mut x = rr * b1 / s;
    if x > rr {
        x = rr;
    }
    let mut y = rr * b2 / s;
    let ymax = rr - x;
    if y > ymax {
        y = ymax;
    }
    // x and y are in [0, r] (not -0: clamp_weights gives +0), where truncation is floor.
    let i = x as u32;
    let j = y as u32;
    let fx = x - i as f32;
    let fy = y - j as f32;
    if i + j >= r || (fx == 0.0 && fy == 0.0) {
        // On a lattice point, or pushed onto the long edge past it by the rounding of `r - x`
        // (see `filter::locate`).
        return (i, r.min(i + j) - i, 0.0, 0.0, 0.0, Kind::Point);
    }
    let x0 = rr * b0 / s;
    let k = (r - 1 - i - j) as f32;
    if fx + fy > 1.0 && i + j + 2 <= r {
        (i, j, fx, fy, k - x0, Kind::Down)
    } else {
        (i, j, fx, fy, x0 - k, Kind::Up)
    }
}

/// [`filter::select_levels`] with `floor` of a non-negative value as truncation.
#[inline(always)]
pub(crate) fn select_levels_f32(filter: Filter, face_level: u8, lod: f32) -> LevelBlend {
    let kf = f32::from(face_level);
    let l = if lod > kf {
        kf
    } else if lod > 0.0 {
        lod
    } else {
        0.0
    };
    match filter {
        Filter::Nearest | Filter::Linear => {
            let m = ((l + 0.5) as u8).min(face_level);
            LevelBlend {
                fine: face_level - m,
                t: 0.0,
            }
        }
        Filter::Trilinear => {
            let m = l as u8;
            let t = l - f32::from(m);
            if m >= face_level {
                LevelBlend { fine: 0, t: 0.0 }
            } else {
                LevelBlend {
                    fine: face_level - m,
                    t,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_start_is_the_running_sum_of_level_sizes() {
        assert_eq!(LEVEL_START[0], 0);
        assert_eq!(LEVEL_START[1], 3);
        assert_eq!(LEVEL_START[2], 3 + 6);
        assert_eq!(LEVEL_START[3], 3 + 6 + 15);
        assert_eq!(LEVEL_START[6], 3 + 6 + 15 + 45 + 153 + 561);
    }

    #[test]
    fn rows_are_dense() {
        for k in 0..6u8 {
            let r = 1u32 << k;
            let mut next = 0usize;
            for j in 0..=r {
                assert_eq!(row(r, j), next);
                next += (r + 1 - j) as usize;
            }
            assert_eq!(next, level_points(k));
        }
    }

    #[test]
    fn select_levels_matches_core_bit_for_bit() {
        let mut lods = vec![
            f32::NEG_INFINITY,
            f32::INFINITY,
            -0.0,
            0.0,
            0.5,
            f32::from_bits(0.5f32.to_bits() - 1),
            1.5,
            13.0,
            14.0,
        ];
        for n in 0..2000 {
            lods.push(-1.0 + n as f32 * 0.00773);
        }
        for filter in Filter::ALL {
            for kf in 0..=Resolution::MAX_LOG2 {
                for &lod in &lods {
                    let a = filter::select_levels(filter, kf, lod);
                    let b = select_levels_f32(filter, kf, lod);
                    assert_eq!(a.fine, b.fine, "{filter:?} kf={kf} lod={lod}");
                    assert_eq!(a.t.to_bits(), b.t.to_bits(), "{filter:?} kf={kf} lod={lod}");
                }
            }
        }
    }
}
