//! The pipelined kernel of [`Mode::Exact`](crate::Mode::Exact): blocks of [`LANES`] queries,
//! their addresses computed lane by lane (vectorised across queries) and prefetched blocks
//! before their colors are filtered.
//!
//! # Why
//! A random query costs two things: the arithmetic that finds its taps (a face-table load, the
//! level selection, `locate`: three divisions, conversions, compares) and two or three cache
//! misses. One query at a time the misses do not overlap, and the arithmetic of a query waits
//! for nothing but is done with scalar instructions. Here the taps of block `n + AHEAD` are
//! computed and their cache lines prefetched (see [`crate::prefetch`]) before block `n` is
//! filtered, so that a steady number of misses is in flight while the CPU works, instead of
//! one group's that then drain.
//!
//! # Two implementations
//! - `avx2` (`x86_64` with AVX2, detected at run time; the one measured): intrinsics for every
//!   step, from gathering a block's queries and face-table entries to storing two colors a
//!   256-bit register; taps prefetched into L2 (`prefetcht1`) 6 blocks (48 queries, about 100
//!   lines) ahead, which keeps more misses in flight than L1's fill buffers allow; loads
//!   unchecked behind unsigned clamps that keep them in bounds for any input. It also
//!   validates batches 8 queries at a time ([`all_valid_avx2`]). See its module docs.
//! - portable (below; every other target): the lane arithmetic written as straight-line
//!   selects over arrays for the compiler to vectorise, prefetched [`AHEAD`] blocks ahead into
//!   L1. Measured on `x86_64` the compiler vectorised little of it (372 scalar float compares in
//!   the AVX2 build): 203 instructions a linear query against 74 for `avx2` (cachegrind).
//!
//! # Exactness
//! Every lane performs, on its own query, the same IEEE operations in the same order as the
//! scalar kernel ([`Lattice::sample_f32`], itself [`meshcolors::filter::sample`] specialised):
//! `x = r b1 / s`, the clamps as selects, truncation of values in `[0, 2^13]` (as `i32` here,
//! as `u32` there: the same integer), the same sub-triangle test and the same interpolation
//! `a + (b - a) u + (c - a) v`. SIMD lanes are IEEE single operations (no fused multiply-add:
//! Rust never contracts `a * b + c`, and FMA is not enabled), so the bits are the same; the
//! tests compare every filter query by query with the core, and both implementations with the
//! scalar kernel. Integer offsets inside a face block are `i32`: the largest, for a block of
//! levels `0..=13`, is under `4.5 * 10^7`.

use meshcolors::glam::Vec4;
use meshcolors::{Color, Filter, Query, filter};

use crate::exact::{Lattice, unpack};
use crate::prefetch;

#[cfg(target_arch = "x86_64")]
mod avx2;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::all_valid as all_valid_avx2;

/// Queries whose taps are computed together, one SIMD lane each (8 `f32` fill an AVX2
/// register).
const LANES: usize = 8;

/// How many blocks ahead the taps are computed and prefetched: `AHEAD * LANES` queries, about
/// 40 to 60 cache lines in flight, enough to keep the line fill buffers of a core busy and few
/// enough that a prefetched line is still in L1 when its query is filtered.
const AHEAD: usize = 2;

/// How many blocks ahead the face-table entries are prefetched: before the taps of their
/// block are computed, `FACES_AHEAD - AHEAD` blocks later.
const FACES_AHEAD: usize = 8 * AHEAD;

/// One level's taps of a block, lane by lane: colors `a`, `b`, `c` blended
/// `a + (b - a) u + (c - a) v`, or `a` alone where `point`.
#[derive(Debug, Clone, Copy, Default)]
struct Level {
    a: [usize; LANES],
    b: [usize; LANES],
    c: [usize; LANES],
    u: [f32; LANES],
    v: [f32; LANES],
    point: [bool; LANES],
}

/// A block's taps at both levels, blended `fine + (coarse - fine) t`; `t = 0` reads `fine`
/// only (and `coarse` is then not meaningful).
#[derive(Debug, Clone, Copy, Default)]
struct Block {
    fine: Level,
    coarse: Level,
    t: [f32; LANES],
}

/// `LEVEL_START[k]` in closed form, so that a lane computes it instead of gathering from a
/// table: `sum_{m<k} (2^m+1)(2^m+2)/2 = ((4^k - 1)/3 + 3 (2^k - 1) + 2k) / 2`. `4^k - 1` is a
/// multiple of 3, and exact division by 3 is multiplication by its inverse modulo 2^32.
#[inline(always)]
fn level_start(k: i32) -> i32 {
    let third = ((1u32 << (2 * k)) - 1).wrapping_mul(0xAAAA_AAAB) as i32;
    (third + 3 * ((1 << k) - 1) + 2 * k) / 2
}

/// Offset of row `j` in a level of resolution `r` (as `exact::row`, in `i32`).
#[inline(always)]
fn row(r: i32, j: i32) -> i32 {
    j * (2 * r + 3 - j) / 2
}

impl Lattice {
    /// Filters validated `queries` into `out` (same length) in `f32`, the same bits as
    /// [`Lattice::sample_f32`] (see the module docs), with AVX2 when the CPU has it.
    #[inline]
    pub(crate) fn sample_f32_pipelined(
        &self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { avx2::sample(self, filter, queries, out) };
        }
        self.pipelined(filter, queries, out)
    }

    #[inline(always)]
    fn pipelined(&self, filter: Filter, queries: &[Query], out: &mut [Color]) {
        debug_assert_eq!(queries.len(), out.len());
        let blocks = queries.len() / LANES;
        let block = |n: usize| -> &[Query; LANES] {
            queries[n * LANES..][..LANES]
                .try_into()
                .expect("a block is LANES queries")
        };
        // AHEAD blocks in flight plus the one being filtered.
        let mut ring = [Block::default(); AHEAD + 1];
        for (n, slot) in ring.iter_mut().enumerate().take(blocks.min(AHEAD)) {
            *slot = self.block(filter, block(n));
            self.prefetch(slot);
        }
        let (mut now, mut next) = (0, AHEAD);
        for (n, os) in out.chunks_exact_mut(LANES).enumerate() {
            // The face-table entries of a later block: the table is small, but the stream of
            // lattice lines evicts it from L1 and L2, and every tap address depends on it.
            if let Some(qs) = queries.get((n + FACES_AHEAD) * LANES..(n + FACES_AHEAD + 1) * LANES)
            {
                for q in qs {
                    prefetch::read(self.faces.as_ptr().wrapping_add(q.face as usize));
                }
            }
            if n + AHEAD < blocks {
                ring[next] = self.block(filter, block(n + AHEAD));
                self.prefetch(&ring[next]);
                next = if next == AHEAD { 0 } else { next + 1 };
            }
            self.apply_block(&ring[now], os);
            now = if now == AHEAD { 0 } else { now + 1 };
        }
        // Fewer than LANES queries left: the scalar kernel.
        let done = blocks * LANES;
        self.sample_f32(filter, &queries[done..], &mut out[done..]);
    }

    /// The taps of a block of validated queries.
    #[inline(always)]
    fn block(&self, filter: Filter, qs: &[Query; LANES]) -> Block {
        // Loads first (a face-table entry and the query's fields), then the arithmetic lane by
        // lane, so that the compiler can vectorise it.
        let mut packed = [0u64; LANES];
        let mut lod = [0f32; LANES];
        let mut raw = [[0f32; LANES]; 3];
        for (l, q) in qs.iter().enumerate() {
            packed[l] = self.faces[q.face as usize];
            lod[l] = q.lod;
            (raw[0][l], raw[1][l], raw[2][l]) = (q.bary[0], q.bary[1], q.bary[2]);
        }
        let mut fine = [0i32; LANES];
        let mut t = [0f32; LANES];
        let mut b = [[0f32; LANES]; 3];
        for l in 0..LANES {
            // `exact::select_levels_f32`, in `i32` (every value is in [0, 13.5]).
            let level = i32::from(packed[l] as u8);
            let kf = level as f32;
            let x = lod[l];
            let x = if x > kf {
                kf
            } else if x > 0.0 {
                x
            } else {
                0.0
            };
            if filter == Filter::Trilinear {
                let m = x as i32;
                let frac = x - m as f32;
                let coarsest = m >= level;
                fine[l] = if coarsest { 0 } else { level - m };
                t[l] = if coarsest { 0.0 } else { frac };
            } else {
                fine[l] = level - ((x + 0.5) as i32).min(level);
            }
            let [b0, b1, b2] = filter::clamp_weights([raw[0][l], raw[1][l], raw[2][l]]);
            (b[0][l], b[1][l], b[2][l]) = (b0, b1, b2);
        }
        let base = packed.map(|p| unpack(p).base);
        let nearest = filter == Filter::Nearest;
        let fine_taps = self.level(nearest, &base, &fine, &b);
        let coarse = if filter == Filter::Trilinear {
            // Where t = 0 the coarse level is not read (and fine may be 0).
            let k = fine.map(|k| (k - 1).max(0));
            self.level(false, &base, &k, &b)
        } else {
            Level::default()
        };
        Block {
            fine: fine_taps,
            coarse,
            t,
        }
    }

    /// One level's taps, lane `l` at level `k[l]` of the face block at `base[l]`, with
    /// clamped weights `b[..][l]`: `exact::locate_f32` and then the linear (or, with
    /// `nearest`, the nearest) tap selection, as selects.
    #[inline(always)]
    fn level(
        &self,
        nearest: bool,
        base: &[usize; LANES],
        k: &[i32; LANES],
        b: &[[f32; LANES]; 3],
    ) -> Level {
        let mut oa = [0i32; LANES];
        let mut ob = [0i32; LANES];
        let mut oc = [0i32; LANES];
        let mut u = [0f32; LANES];
        let mut v = [0f32; LANES];
        let mut point = [false; LANES];
        for l in 0..LANES {
            let r = 1i32 << k[l];
            let start = if self.mips { level_start(k[l]) } else { 0 };
            let (b0, b1, b2) = (b[0][l], b[1][l], b[2][l]);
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
            // In [0, r]: truncation is floor, and `as i32` is `as u32`.
            let i = x as i32;
            let j = y as i32;
            let fx = x - i as f32;
            let fy = y - j as f32;
            let ij = i + j;
            let is_point = ij >= r || (fx == 0.0 && fy == 0.0);
            let jp = if is_point { r.min(ij) - i } else { j };
            let x0 = rr * b0 / s;
            let kk = (r - 1 - ij) as f32;
            let down = !is_point && fx + fy > 1.0 && ij + 2 <= r;
            let row0 = start + row(r, jp) + i;
            let row1 = row0 + (r + 1 - jp);
            point[l] = is_point;
            if nearest {
                // `filter::nearest`: candidates in tie order, a later one must be larger.
                let g = if down { kk - x0 } else { x0 - kk };
                let (up_i, up_j) = if fy > (if fx > g { fx } else { g }) {
                    (0, 1)
                } else if fx > g {
                    (1, 0)
                } else {
                    (0, 0)
                };
                let w0 = 1.0 - fy;
                let w1 = 1.0 - fx;
                let best = if w1 > w0 { w1 } else { w0 };
                let (dn_i, dn_j) = if g > best {
                    (1, 1)
                } else if w1 > w0 {
                    (0, 1)
                } else {
                    (1, 0)
                };
                let (di, dj) = if is_point {
                    (0, 0)
                } else if down {
                    (dn_i, dn_j)
                } else {
                    (up_i, up_j)
                };
                // Row j + 1 starts r + 1 - j points after row j.
                oa[l] = row0 + di + dj * (r + 1 - jp);
                point[l] = true;
            } else {
                oa[l] = if down { row1 + 1 } else { row0 };
                ob[l] = if down { row1 } else { row0 + 1 };
                oc[l] = if down { row0 + 1 } else { row1 };
                u[l] = if down { 1.0 - fx } else { fx };
                v[l] = if down { 1.0 - fy } else { fy };
            }
        }
        let mut out = Level {
            u,
            v,
            point,
            ..Level::default()
        };
        for l in 0..LANES {
            // A point reads `a` alone; `b` and `c` are kept in the block for the prefetch.
            let (a, bb, c) = if out.point[l] {
                (oa[l], oa[l], oa[l])
            } else {
                (oa[l], ob[l], oc[l])
            };
            out.a[l] = base[l] + a as usize;
            out.b[l] = base[l] + bb as usize;
            out.c[l] = base[l] + c as usize;
        }
        out
    }

    /// Asks for the cache lines of a block's taps.
    #[inline(always)]
    fn prefetch(&self, blk: &Block) {
        // Addresses only, never dereferenced here (`wrapping_add` keeps this safe code).
        let p = self.colors.as_ptr();
        let level = |t: &Level, l: usize| {
            prefetch::read(p.wrapping_add(t.a[l]));
            if !t.point[l] {
                prefetch::read(p.wrapping_add(t.b[l]));
                prefetch::read(p.wrapping_add(t.c[l]));
            }
        };
        for l in 0..LANES {
            level(&blk.fine, l);
            if blk.t[l] != 0.0 {
                level(&blk.coarse, l);
            }
        }
    }

    /// One level's color of lane `l`: `exact::Lattice::apply_tap`.
    #[inline(always)]
    fn apply_level(&self, t: &Level, l: usize) -> Vec4 {
        let ca = self.colors[t.a[l]];
        if t.point[l] {
            return ca;
        }
        let (cb, cc) = (self.colors[t.b[l]], self.colors[t.c[l]]);
        ca + (cb - ca) * t.u[l] + (cc - ca) * t.v[l]
    }

    /// Filters a block into `out` (`LANES` colors): `exact::Lattice::apply`.
    #[inline(always)]
    fn apply_block(&self, blk: &Block, out: &mut [Color]) {
        for (l, o) in out.iter_mut().enumerate() {
            let a = self.apply_level(&blk.fine, l);
            *o = if blk.t[l] == 0.0 {
                a
            } else {
                let c = self.apply_level(&blk.coarse, l);
                a + (c - a) * blk.t[l]
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::LEVEL_START;

    #[test]
    fn level_start_in_closed_form_is_the_table() {
        for (k, &s) in LEVEL_START.iter().enumerate() {
            assert_eq!(level_start(k as i32) as usize, s, "k = {k}");
        }
    }

    /// SplitMix64.
    fn next(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A lattice of `levels.len()` faces with random signed colors (some `-0`), and queries on
    /// lattice points, edges and vertices, with huge, tiny and unnormalised weights and lods
    /// at and beside every half level.
    fn lattice_and_queries(levels: &[u8], mips: bool, n: usize) -> (Lattice, Vec<Query>) {
        let mut rng = 5u64;
        let lattice = Lattice::build(
            levels,
            mips,
            false,
            &meshcolors::Limits::DEFAULT,
            |_, _, _, _| {
                let r = next(&mut rng);
                let c = (r >> 40) as f32 / (1u64 << 24) as f32 * 64.0 - 32.0;
                Ok(Vec4::new(
                    c,
                    -c,
                    if r & 3 == 0 { -0.0 } else { c * 1e-30 },
                    1.0,
                ))
            },
        )
        .unwrap();
        let mut qs = Vec::with_capacity(n);
        while qs.len() < n {
            let r = next(&mut rng);
            let face = (r % levels.len() as u64) as u32;
            let k = if mips { (r >> 8) % 14 } else { 13 };
            let res = 1u32 << ((r >> 16) % 7);
            let i = (next(&mut rng) % u64::from(res + 1)) as u32;
            let j = (next(&mut rng) % u64::from(res + 1 - i)) as u32;
            let p = [(res - i - j) as f32, i as f32, j as f32].map(|w| w / res as f32);
            let u = (next(&mut rng) >> 40) as f32 / (1u64 << 24) as f32;
            let scale = [1.0, 1e30, 3.0e38, 1.8446744e19, 1e-40][(r >> 24) as usize % 5];
            let bary = match (r >> 32) % 6 {
                0 => p,
                1 => p.map(|w| f32::from_bits(w.to_bits().saturating_add(1))),
                2 => [1.0 - u, u, 0.0],
                3 => p.map(|w| w * scale),
                4 => [-1e-7, u, 1.0 - u + 1e-7],
                _ => [f32::MAX, f32::MAX * u, 1e-45],
            };
            let lod = match k {
                13 => [f32::NEG_INFINITY, -0.0][(r >> 40) as usize % 2],
                _ => {
                    let x = k as f32 * 0.5;
                    [
                        x,
                        f32::from_bits(x.to_bits().wrapping_sub(1)),
                        f32::INFINITY,
                    ][(r >> 40) as usize % 3]
                }
            };
            let q = Query::new(face, bary, lod);
            if q.bary.iter().all(|b| b.is_finite()) && q.bary.iter().any(|&b| b > 0.0) {
                qs.push(q);
            }
        }
        (lattice, qs)
    }

    /// The portable pipelined kernel (the fallback off AVX2) and the AVX2 one give the scalar
    /// kernel's bits (that one is compared with the core by the integration tests).
    #[test]
    fn portable_and_avx2_kernels_give_the_scalar_bits() {
        for mips in [true, false] {
            let (lattice, qs) = lattice_and_queries(&[0, 1, 3, 5, 6, 2, 5, 4, 10], mips, 5003);
            for filter in Filter::ALL {
                let mut want = vec![Vec4::ZERO; qs.len()];
                lattice.sample_f32(filter, &qs, &mut want);
                let bits = |v: &[Vec4]| -> Vec<[u32; 4]> {
                    v.iter().map(|c| c.to_array().map(f32::to_bits)).collect()
                };
                let mut got = vec![Vec4::NAN; qs.len()];
                lattice.pipelined(filter, &qs, &mut got);
                assert_eq!(bits(&got), bits(&want), "portable {filter:?} mips {mips}");
                #[cfg(target_arch = "x86_64")]
                if std::is_x86_feature_detected!("avx2") {
                    let mut got = vec![Vec4::NAN; qs.len()];
                    // SAFETY: the CPU has AVX2.
                    unsafe { avx2::sample(&lattice, filter, &qs, &mut got) };
                    assert_eq!(bits(&got), bits(&want), "avx2 {filter:?} mips {mips}");
                }
            }
        }
    }

    /// `read_indices` names exactly the colors a query's filtering reads: with every other
    /// color NaN the result keeps its bits, and with any one of them NaN it is NaN (a NaN
    /// color reaches the result even through a zero weight).
    #[test]
    fn read_indices_are_exactly_the_colors_read() {
        let (lattice, qs) = lattice_and_queries(&[0, 1, 3, 5, 6, 2, 5, 4, 10], true, 3001);
        let mut poisoned = lattice.clone();
        poisoned.colors.fill(Vec4::NAN);
        let mut one_nan = lattice.clone();
        let one = |l: &Lattice, filter: Filter, q: &Query| {
            let mut c = [Vec4::ZERO];
            l.sample_f32(filter, core::slice::from_ref(q), &mut c);
            c[0].to_array().map(f32::to_bits)
        };
        let mut reads = 0;
        for filter in Filter::ALL {
            for q in &qs {
                let want = one(&lattice, filter, q);
                let idx = lattice.read_indices(filter, q);
                for &n in &idx {
                    poisoned.colors[n] = lattice.colors[n];
                }
                assert_eq!(one(&poisoned, filter, q), want, "{filter:?} {q:?}: {idx:?}");
                for &n in &idx {
                    poisoned.colors[n] = Vec4::NAN;
                }
                for &n in &idx {
                    one_nan.colors[n] = Vec4::NAN;
                    let got = one(&one_nan, filter, q);
                    assert!(
                        got.iter().any(|&b| f32::from_bits(b).is_nan()),
                        "{filter:?} {q:?}: index {n} of {idx:?} not read"
                    );
                    one_nan.colors[n] = lattice.colors[n];
                    reads += 1;
                }
            }
        }
        assert!(reads > 3 * qs.len());
    }

    #[test]
    fn the_avx2_validation_is_plainly_valid() {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // Each weight alone positive, every face, extreme lods.
            let goods = [
                Query::new(2, [0.0, 0.0, 1e-45], f32::NEG_INFINITY),
                Query::new(0, [1.0, -0.0, -3.0], f32::INFINITY),
                Query::new(1, [-1.0, f32::MAX, 0.0], -0.0),
            ];
            let bad = [
                Query::new(3, [1.0, 0.0, 0.0], 0.0),
                Query::new(u32::MAX, [1.0, 0.0, 0.0], 0.0),
                Query::new(0, [0.0, -0.0, -1.0], 0.0),
                Query::new(0, [f32::INFINITY, 1.0, 0.0], 0.0),
                Query::new(0, [1.0, f32::NAN, 0.0], 0.0),
                Query::new(0, [1.0, 0.0, f32::NEG_INFINITY], 0.0),
                Query::new(0, [1.0, 0.0, 0.0], f32::NAN),
            ];
            for len in [0, 1, 7, 8, 9, 16, 23] {
                let mut qs: Vec<Query> = (0..len).map(|n| goods[n % 3]).collect();
                // SAFETY: the CPU has AVX2.
                assert!(unsafe { all_valid_avx2(&qs, 3) });
                assert_eq!(unsafe { all_valid_avx2(&qs, 0) }, len == 0);
                for at in 0..len {
                    for b in bad {
                        qs[at] = b;
                        assert!(!crate::sampler::plainly_valid(&b, 3));
                        assert!(!unsafe { all_valid_avx2(&qs, 3) }, "{b:?} at {at} of {len}");
                        qs[at] = goods[at % 3];
                    }
                }
            }
        }
    }
}
