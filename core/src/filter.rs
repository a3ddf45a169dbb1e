//! Exact filtering of mesh colors, and the level of detail of a footprint.
//!
//! # Within one level
//! With barycentrics `b` on `(v0, v1, v2)` and a level of resolution `r`, let `x = r b1`,
//! `y = r b2`, `i = floor x`, `j = floor y`, `fx = x - i`, `fy = y - j`. The point lies in the
//! "upward" sub-triangle `C(i,j), C(i+1,j), C(i,j+1)` when `fx + fy <= 1`, else in the
//! "downward" one `C(i+1,j+1), C(i,j+1), C(i+1,j)`; linear filtering interpolates it linearly:
//!
//! - up: `C(i,j) + fx (C(i+1,j) - C(i,j)) + fy (C(i,j+1) - C(i,j))`
//! - down: `C(i+1,j+1) + (1-fx)(C(i,j+1) - C(i+1,j+1)) + (1-fy)(C(i+1,j) - C(i+1,j+1))`
//!
//! This never forms `b0 = 1 - b1 - b2`. Robustness rules, so that the result is continuous and
//! never reads outside the face:
//! - negative weights are clamped to 0 and the weights divided by their sum; when the largest
//!   clamped weight is at least `2^64` ([`WEIGHT_RESCALE_AT`]) all three are first multiplied
//!   by `2^-64` (exact: a power of two), so that neither the sum nor `r b` overflows for any
//!   finite weights ([`clamp_weights`]); every weight below `2^64` is used as it is, so the
//!   rescaling changes no bit of an ordinary query;
//! - `x` is clamped to `[0, r]` and `y` to `[0, r - x]`; when the rounding of `r - x` still
//!   lets `floor x + floor y` reach `r`, the point is on the long edge within an ulp and is read
//!   as the lattice point `(floor x, r - floor x)`;
//! - a point exactly on a lattice point (`fx = fy = 0`) returns that sample exactly;
//! - on the face's long edge (`i + j = r - 1`) the downward triangle does not exist, and the
//!   upward one is used even when rounding gives `fx + fy` a hair above 1.
//!
//! # Nearest
//! Nearest picks the sample of the containing sub-triangle with the largest weight; ties go
//! to the sample with the smaller `j`, then the smaller `i`. The three weights are formed so
//! that a tie in the input is a tie in the arithmetic: with `x0 = r b0 / s` (formed like `x`
//! and `y`, one rounding each) and `k = r - 1 - i - j`,
//!
//! | cell | sample | weight |
//! |---|---|---|
//! | up | `(i, j)` | `x0 - k` |
//! | up | `(i+1, j)` | `x - i = fx` |
//! | up | `(i, j+1)` | `y - j = fy` |
//! | down | `(i+1, j)` | `(j+1) - y = 1 - fy` |
//! | down | `(i, j+1)` | `(i+1) - x = 1 - fx` |
//! | down | `(i+1, j+1)` | `k - x0` |
//!
//! Each is one rounded coordinate minus an integer (or an integer minus it), a subtraction
//! that is exact by Sterbenz's lemma except `1 - t` for `t < 1/2`, which rounds but keeps the
//! order and the ties of `t`. So equal input weights (`b0 = b1`, say) give bit-equal weights wherever the exact ones are
//! equal, and dyadic inputs whose weights tie exactly tie exactly here. The former
//! `1 - fx - fy` rounded twice and broke such ties (at `b = [0.3, 0.3, 0.4]`, `R = 8` it
//! picked `(3, 3)` where the rule gives `(2, 3)`). What is left are *near* ties: exact
//! weights closer than the coordinates' rounding (a few ulps of `r`), which `f32` and `f64`
//! may decide differently (`core/tests/nearest_ties.rs` measures how often).
//!
//! # Across levels
//! The query's `lod` is `log2` of the footprint in lattice spacings of the face's finest level
//! `k_f`. [`Filter::Nearest`] and [`Filter::Linear`] read level `k_f - m` with
//! `m = floor(lod + 0.5)` clamped to `[0, k_f]` (mipmap nearest). [`Filter::Trilinear`] reads
//! `m = floor(lod)` and `m + 1` and blends `c_m + t (c_(m+1) - c_m)`, `t = lod - m`, with
//! `lod` clamped to `[0, k_f]`.

use core::ops::{Add, Div, Mul, Sub};

use glam::DVec4;

use crate::{Color, Error, MipChain, Query, math};

/// How to filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Filter {
    /// The nearest sample, at the nearest level.
    Nearest,
    /// Linear within the nearest level.
    Linear,
    /// Linear within the two nearest levels, blended.
    Trilinear,
}

impl Filter {
    /// All filters.
    pub const ALL: [Filter; 3] = [Filter::Nearest, Filter::Linear, Filter::Trilinear];

    /// `"nearest"`, `"linear"` or `"trilinear"`.
    pub const fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Linear => "linear",
            Filter::Trilinear => "trilinear",
        }
    }
}

/// The arithmetic the filter is written in: `f32` (every backend) or `f64` (the gold
/// reference).
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// From an `f32`, exactly.
    fn from_f32(x: f32) -> Self;
    /// From a `u32` (exact up to `2^24` in `f32`).
    fn from_u32(x: u32) -> Self;
    /// `floor`, as an integer (the caller keeps `x` in `[0, 2^13]`).
    fn floor_u32(self) -> u32;
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn from_f32(x: f32) -> Self {
        x
    }
    #[inline]
    fn from_u32(x: u32) -> Self {
        x as f32
    }
    #[inline]
    fn floor_u32(self) -> u32 {
        math::floor(self) as u32
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn from_f32(x: f32) -> Self {
        f64::from(x)
    }
    #[inline]
    fn from_u32(x: u32) -> Self {
        f64::from(x)
    }
    #[inline]
    fn floor_u32(self) -> u32 {
        math::floor64(self) as u32
    }
}

/// The largest clamped weight at or above which [`clamp_weights`] rescales: `2^64`.
pub const WEIGHT_RESCALE_AT: f32 = 18_446_744_073_709_551_616.0;

/// The factor [`clamp_weights`] rescales by: `2^-64`.
pub const WEIGHT_RESCALE: f32 = 1.0 / WEIGHT_RESCALE_AT;

/// The weights [`locate`] (and [`crate::layout::TextureLayout::texel_coord`], and both WGSL
/// shaders) divide by their sum: negatives clamped to `+0` (`v > 0 ? v : 0`, so `-0` becomes
/// `+0`), then, when the largest is at least [`WEIGHT_RESCALE_AT`] (`2^64`), all three
/// multiplied by [`WEIGHT_RESCALE`] (`2^-64`).
///
/// Why: `s = b0 + b1 + b2` overflows `f32` for weights near `f32::MAX`, and `r b` for weights
/// above `f32::MAX / 2^13`; either turned a finite query into a wrong cell (`[1e38; 3]` read
/// `v1`). After the rescale every weight is below `2^64`, so `s < 3 * 2^64` and `r b < 2^77`.
/// Multiplying by a power of two is exact (but for weights that become subnormal, `2^126`
/// times smaller than the largest, whose share of `r b / s` is below `2^-113` anyway), so the
/// ratios `r b / s` are unchanged; weights below `2^64` are not touched at all.
#[inline]
pub fn clamp_weights<T: Real>(b: [T; 3]) -> [T; 3] {
    let clamp0 = |v: T| if v > T::ZERO { v } else { T::ZERO };
    let (b0, b1, b2) = (clamp0(b[0]), clamp0(b[1]), clamp0(b[2]));
    let m01 = if b1 > b0 { b1 } else { b0 };
    let m = if b2 > m01 { b2 } else { m01 };
    if m >= T::from_f32(WEIGHT_RESCALE_AT) {
        let k = T::from_f32(WEIGHT_RESCALE);
        [b0 * k, b1 * k, b2 * k]
    } else {
        [b0, b1, b2]
    }
}

/// Where a point falls in a level's lattice.
///
/// Besides the fractions `fx = x - i` and `fy = y - j`, a sub-triangle carries `g`, the weight
/// of its third corner formed from `b0` (see the [module docs](self), "Nearest"): what
/// [`nearest`] compares; [`linear`] needs only `fx` and `fy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell<T> {
    /// Exactly on sample `(i, j)`.
    Point(u32, u32),
    /// In the upward sub-triangle of cell `(i, j)`: `(i, j, fx, fy, g)`, `g = x0 - k` the
    /// weight of `(i, j)`.
    Up(u32, u32, T, T, T),
    /// In the downward sub-triangle of cell `(i, j)`: `(i, j, fx, fy, g)`, `g = k - x0` the
    /// weight of `(i+1, j+1)`.
    Down(u32, u32, T, T, T),
}

/// Locates barycentrics `b` (validated: finite, a positive weight) in the lattice of
/// resolution `r`.
#[inline]
pub fn locate<T: Real>(r: u32, b: [T; 3]) -> Cell<T> {
    let [b0, b1, b2] = clamp_weights(b);
    let s = b0 + b1 + b2;
    let rr = T::from_u32(r);
    // For weights that already sum to 1, `r * b / 1` is exact (r is a power of two).
    let mut x = rr * b1 / s;
    if x > rr {
        x = rr;
    }
    let mut y = rr * b2 / s;
    let ymax = rr - x;
    if y > ymax {
        y = ymax;
    }
    let i = x.floor_u32();
    let j = y.floor_u32();
    let fx = x - T::from_u32(i);
    let fy = y - T::from_u32(j);
    if i + j >= r {
        // `r - x` can round up (x tiny, r large), letting `y` reach `r` with `x > 0`: the point
        // is on the long edge within rounding. Snap to the lattice point there; without this
        // the upward cell `(i, r - i)` would read `(i, r - i + 1)`, outside the face.
        return Cell::Point(i, r - i);
    }
    if fx == T::ZERO && fy == T::ZERO {
        return Cell::Point(i, j);
    }
    // Here i + j <= r - 1; only nearest reads `x0`.
    let x0 = rr * b0 / s;
    let k = T::from_u32(r - 1 - i - j);
    if fx + fy > T::ONE && i + j + 2 <= r {
        Cell::Down(i, j, fx, fy, k - x0)
    } else {
        Cell::Up(i, j, fx, fy, x0 - k)
    }
}

/// The sample nearest filtering picks in `cell`: the largest weight, ties to the smaller `j`,
/// then the smaller `i` (weights as in the [module docs](self), "Nearest").
#[inline]
pub fn nearest<T: Real>(cell: Cell<T>) -> (u32, u32) {
    match cell {
        Cell::Point(i, j) => (i, j),
        Cell::Up(i, j, fx, fy, g) => {
            // Candidates in tie order: smaller j, then smaller i; a later one must be larger.
            let mut best = ((i, j), g);
            if fx > best.1 {
                best = ((i + 1, j), fx);
            }
            if fy > best.1 {
                best = ((i, j + 1), fy);
            }
            best.0
        }
        Cell::Down(i, j, fx, fy, g) => {
            // `1 - fy` is `(j + 1) - y` exactly (fy = y - j is exact), likewise `1 - fx`.
            let mut best = ((i + 1, j), T::ONE - fy);
            let w = T::ONE - fx;
            if w > best.1 {
                best = ((i, j + 1), w);
            }
            if g > best.1 {
                best = ((i + 1, j + 1), g);
            }
            best.0
        }
    }
}

/// Linear interpolation in `cell` of the samples `fetch(i, j)`.
#[inline]
pub fn linear<T: Real>(cell: Cell<T>, mut fetch: impl FnMut(u32, u32) -> [T; 4]) -> [T; 4] {
    match cell {
        Cell::Point(i, j) => fetch(i, j),
        Cell::Up(i, j, fx, fy, _) => {
            let (c0, c1, c2) = (fetch(i, j), fetch(i + 1, j), fetch(i, j + 1));
            core::array::from_fn(|n| c0[n] + fx * (c1[n] - c0[n]) + fy * (c2[n] - c0[n]))
        }
        Cell::Down(i, j, fx, fy, _) => {
            let (c3, c2, c1) = (fetch(i + 1, j + 1), fetch(i, j + 1), fetch(i + 1, j));
            let (gx, gy) = (T::ONE - fx, T::ONE - fy);
            core::array::from_fn(|n| c3[n] + gx * (c2[n] - c3[n]) + gy * (c1[n] - c3[n]))
        }
    }
}

/// Which levels a query reads and how it blends them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelBlend {
    /// The finer absolute level read.
    pub fine: u8,
    /// The blend weight `t` of the next coarser level `fine - 1`; 0 when only `fine` is read.
    pub t: f32,
}

/// The levels `filter` reads for a face whose finest absolute level is `face_level`, at `lod`
/// (not NaN).
#[inline]
pub fn select_levels(filter: Filter, face_level: u8, lod: f32) -> LevelBlend {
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
            let m = (math::floor(l + 0.5) as u8).min(face_level);
            LevelBlend {
                fine: face_level - m,
                t: 0.0,
            }
        }
        Filter::Trilinear => {
            let m = math::floor(l);
            let t = l - m;
            let m = m as u8;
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

/// Level of detail of a footprint, for [`Query::lod`]: `log2(R max(|db/dx|, |db/dy|))`, with
/// `db/dx = (d b1/dx, d b2/dx)` the screen-space derivatives of the barycentrics `b1, b2` and
/// `R` the face's finest resolution. The lattice of the face in `(R b1, R b2)` is the texel grid
/// of the face's block in the 2D layout, so this is the lod texture hardware computes there.
/// A zero footprint gives `-inf` (finest level).
#[inline]
pub fn lod_from_footprint(resolution: crate::Resolution, db_dx: [f32; 2], db_dy: [f32; 2]) -> f32 {
    let lx = db_dx[0] * db_dx[0] + db_dx[1] * db_dx[1];
    let ly = db_dy[0] * db_dy[0] + db_dy[1] * db_dy[1];
    // log2(sqrt(a)) = log2(a) / 2; adding log2(R) as an integer keeps the fraction of the lod
    // identical for faces of different R, so both sides of an edge blend alike.
    0.5 * math::log2(lx.max(ly)) + f32::from(resolution.log2())
}

fn level_color<T: Real>(
    chain: &MipChain,
    face: u32,
    level: u8,
    filter: Filter,
    b: [T; 3],
    conv: impl Fn(Color) -> [T; 4],
) -> [T; 4] {
    let cell = locate(1u32 << level, b);
    match filter {
        Filter::Nearest => {
            let (i, j) = nearest(cell);
            conv(chain.point(face, level, i, j))
        }
        _ => linear(cell, |i, j| conv(chain.point(face, level, i, j))),
    }
}

fn sample_generic<T: Real>(
    chain: &MipChain,
    filter: Filter,
    q: &Query,
    conv: impl Fn(Color) -> [T; 4] + Copy,
) -> Result<[T; 4], Error> {
    q.validate(0, chain.topology())?;
    let b = q.bary.map(T::from_f32);
    let blend = select_levels(filter, chain.face_level(q.face), q.lod);
    let a = level_color(chain, q.face, blend.fine, filter, b, conv);
    if blend.t == 0.0 {
        return Ok(a);
    }
    let c = level_color(chain, q.face, blend.fine - 1, filter, b, conv);
    let t = T::from_f32(blend.t);
    Ok(core::array::from_fn(|n| a[n] + (c[n] - a[n]) * t))
}

/// Filters one query exactly, in `f32`. Errors are those of [`Query::validate`] (with index 0).
pub fn sample(chain: &MipChain, filter: Filter, query: &Query) -> Result<Color, Error> {
    sample_generic(chain, filter, query, |c| c.to_array()).map(Color::from_array)
}

/// Filters one query exactly, in `f64`: the gold reference. Samples are the stored `f32`
/// colors; only the filter arithmetic is `f64`.
pub fn sample_f64(chain: &MipChain, filter: Filter, query: &Query) -> Result<DVec4, Error> {
    sample_generic(chain, filter, query, |c| c.as_dvec4().to_array()).map(DVec4::from_array)
}
