//! The pipelined kernel in AVX2 intrinsics: every step of a block, from loading its queries to
//! storing its colors, is 8 lanes wide.
//!
//! - Loads: the block's queries are gathered field by field (`vpgatherdd`), the face-table
//!   entries likewise (`vpgatherdq`).
//! - Addresses: level selection, `locate` and the tap selection as 8-lane compares and blends
//!   (the lane arithmetic of `pipeline.rs`, whose scalar reading it follows line by line).
//! - Filtering: two queries to a 256-bit register (one color in each half), so that
//!   `a + (b - a) u + (c - a) v` is 5 instructions for two queries, and the colors go out with
//!   one 256-bit store.
//!
//! # Exactness
//! Each lane performs its query's IEEE single operations in the scalar order: `vaddps`,
//! `vsubps`, `vmulps`, `vdivps` are the correctly rounded `+ - * /` (no FMA), `vcvttps2dq` is
//! `as i32` for the values in `[0, 2^14)` it is given, and every `if a > b { b } else { a }`
//! of the scalar code is `vminps(b, a)` (`b < a ? b : a`, the same value for every input, NaN
//! included), every `v > 0 ? v : 0` is `vmaxps(v, 0)`. Where the scalar code returns a color
//! unblended (a point, `t = 0`), a blend selects it here, so that `-0` stays `-0`.
//!
//! # Safety of the unchecked loads
//! Every index is clamped before it is used, with one unsigned minimum a lane, to what the
//! lattice's layout makes valid: a face index to the face table, a color offset to the face's
//! block. For validated queries the clamps change nothing (the arithmetic keeps every tap
//! inside its face's lattice, see `filter::locate`); for anything else they keep the loads in
//! bounds, so that with the lattice's invariant (every face block inside the colors, see
//! `exact::Lattice`) the kernel is sound for any input.
//!
//! Batches are validated here too ([`all_valid`]), 8 queries at a time without gathers.

use core::arch::x86_64::*;
use core::mem::offset_of;

use meshcolors::filter::{WEIGHT_RESCALE, WEIGHT_RESCALE_AT};
use meshcolors::{Color, Filter, Query};

use crate::exact::Lattice;

/// Queries a block: 8 `f32` lanes of a 256-bit register.
const LANES: usize = 8;

/// How many blocks ahead the taps are computed and their lines prefetched into L2.
const AHEAD: usize = 6;

/// How many blocks ahead the face-table entries are prefetched.
const FACES_AHEAD: usize = 2 * AHEAD;

/// A query as 32-bit words: the gathers' stride.
const WORDS: i32 = (size_of::<Query>() / 4) as i32;
const _: () = assert!(size_of::<Query>().is_multiple_of(4) && align_of::<Query>() >= 4);

/// One level's taps of a block: byte offsets in the colors of `a`, `b`, `c` (all `a` where
/// the lane is a point; bytes rather than indices, so that a load needs no scaling), the
/// weights, and the lanes that read `a` alone.
#[derive(Clone, Copy)]
struct Level {
    a: [u64; LANES],
    b: [u64; LANES],
    c: [u64; LANES],
    u: __m256,
    v: __m256,
    point: __m256,
}

/// A block's taps at both levels and the blend `t` (`coarse` equals `fine` where `t = 0`,
/// so that it costs no miss).
#[derive(Clone, Copy)]
struct Block {
    fine: Level,
    coarse: Level,
    t: __m256,
}

/// Offsets of one level, relative to the face blocks, before the clamp.
struct Offsets {
    a: __m256i,
    b: __m256i,
    c: __m256i,
    u: __m256,
    v: __m256,
    point: __m256,
}

/// What a block's levels share: the faces' blocks and the clamped weights.
struct Faces {
    /// Face-block starts, lanes 0..4 and 4..8 (64-bit).
    base: [__m256i; 2],
    /// The last valid offset in each lane's face block.
    last: __m256i,
    b: [__m256; 3],
    s: __m256,
}

#[target_feature(enable = "avx2")]
fn empty_level() -> Level {
    Level {
        a: [0; LANES],
        b: [0; LANES],
        c: [0; LANES],
        u: _mm256_setzero_ps(),
        v: _mm256_setzero_ps(),
        point: _mm256_setzero_ps(),
    }
}

/// `LEVEL_START[k]` lane by lane, in closed form (see `pipeline::level_start`).
#[target_feature(enable = "avx2")]
fn level_start(k: __m256i) -> __m256i {
    let one = _mm256_set1_epi32(1);
    let four_k = _mm256_sllv_epi32(one, _mm256_add_epi32(k, k));
    let third = _mm256_mullo_epi32(
        _mm256_sub_epi32(four_k, one),
        _mm256_set1_epi32(0xAAAA_AAABu32 as i32),
    );
    let two_k = _mm256_sub_epi32(_mm256_sllv_epi32(one, k), one);
    let three = _mm256_add_epi32(_mm256_add_epi32(two_k, two_k), two_k);
    let sum = _mm256_add_epi32(_mm256_add_epi32(third, three), _mm256_add_epi32(k, k));
    _mm256_srli_epi32::<1>(sum)
}

/// `c ? a : b` on 32-bit lanes, `c` all ones or all zeros a lane.
#[target_feature(enable = "avx2")]
fn pick(c: __m256i, a: __m256i, b: __m256i) -> __m256i {
    _mm256_blendv_epi8(b, a, c)
}

/// `c ? a : b` on `f32` lanes, `c` all ones or all zeros a lane.
#[target_feature(enable = "avx2")]
fn pickf(c: __m256, a: __m256, b: __m256) -> __m256 {
    _mm256_blendv_ps(b, a, c)
}

/// Filters validated `queries` into `out` (same length): the same bits as
/// `Lattice::sample_f32` (see the module docs).
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn sample(
    lattice: &Lattice,
    filter: Filter,
    queries: &[Query],
    out: &mut [Color],
) {
    debug_assert_eq!(queries.len(), out.len());
    let len = queries.len().min(out.len());
    let blocks = len / LANES;
    if blocks == 0 || lattice.faces.is_empty() {
        return lattice.sample_f32(filter, &queries[..len], &mut out[..len]);
    }
    let mut ring = [Block {
        fine: empty_level(),
        coarse: empty_level(),
        t: _mm256_setzero_ps(),
    }; AHEAD + 1];
    for (n, slot) in ring.iter_mut().enumerate().take(blocks.min(AHEAD)) {
        block(lattice, filter, &queries[n * LANES..][..LANES], slot);
        prefetch(lattice, filter, slot);
    }
    let (mut now, mut next) = (0, AHEAD % (AHEAD + 1));
    for n in 0..blocks {
        if let Some(qs) = queries.get((n + FACES_AHEAD) * LANES..(n + FACES_AHEAD + 1) * LANES) {
            for q in qs {
                crate::prefetch::read(lattice.faces.as_ptr().wrapping_add(q.face as usize));
            }
        }
        if n + AHEAD < blocks {
            block(
                lattice,
                filter,
                &queries[(n + AHEAD) * LANES..][..LANES],
                &mut ring[next],
            );
            prefetch(lattice, filter, &ring[next]);
            next = if next == AHEAD { 0 } else { next + 1 };
        }
        apply(lattice, filter, &ring[now], &mut out[n * LANES..][..LANES]);
        now = if now == AHEAD { 0 } else { now + 1 };
    }
    let done = blocks * LANES;
    lattice.sample_f32(filter, &queries[done..len], &mut out[done..len]);
}

/// The taps of a block of `LANES` queries, written in place (a block is 600 bytes: no copy).
#[target_feature(enable = "avx2")]
fn block(lattice: &Lattice, filter: Filter, qs: &[Query], out: &mut Block) {
    assert_eq!(qs.len(), LANES);
    let words = _mm256_mullo_epi32(
        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        _mm256_set1_epi32(WORDS),
    );
    let p = qs.as_ptr().cast::<u8>();
    // SAFETY: lane l reads the 4 bytes at `offset` in `qs[l]`, inside the slice (LANES
    // queries, checked above), aligned to 4 (asserted at compile time).
    let (face, b, lod) = unsafe {
        let gi = |offset: usize| _mm256_i32gather_epi32::<4>(p.add(offset).cast::<i32>(), words);
        let gf = |offset: usize| _mm256_i32gather_ps::<4>(p.add(offset).cast::<f32>(), words);
        let bary = offset_of!(Query, bary);
        (
            gi(offset_of!(Query, face)),
            [gf(bary), gf(bary + 4), gf(bary + 8)],
            gf(offset_of!(Query, lod)),
        )
    };
    // The face index clamped to the table (`faces` is not empty: checked by `sample`).
    let face = _mm256_min_epu32(face, _mm256_set1_epi32((lattice.faces.len() - 1) as i32));
    let table = lattice.faces.as_ptr().cast::<i64>();
    // SAFETY: every index is at most `faces.len() - 1` (clamped just above); `faces` is
    // `u64`, read with scale 8.
    let packed = unsafe {
        [
            _mm256_i32gather_epi64::<8>(table, _mm256_castsi256_si128(face)),
            _mm256_i32gather_epi64::<8>(table, _mm256_extracti128_si256::<1>(face)),
        ]
    };
    // The low 32 bits of each 64-bit entry, as 8 lanes: the level is their low byte.
    let low = {
        let evens = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
        let lo = _mm256_permutevar8x32_epi32(packed[0], evens);
        let hi = _mm256_permutevar8x32_epi32(packed[1], evens);
        _mm256_permute2x128_si256::<0x20>(lo, hi)
    };
    let level = _mm256_and_si256(low, _mm256_set1_epi32(0xff));
    let one = _mm256_set1_epi32(1);
    // The size of a face's block: levels 0..=level, or the finest alone.
    let size = if lattice.mips {
        level_start(_mm256_add_epi32(level, one))
    } else {
        let r = _mm256_sllv_epi32(one, level);
        let r1 = _mm256_add_epi32(r, one);
        let r2 = _mm256_add_epi32(r1, one);
        _mm256_srli_epi32::<1>(_mm256_mullo_epi32(r1, r2))
    };
    let faces = {
        let zero = _mm256_setzero_ps();
        let b = b.map(|w| _mm256_max_ps(w, zero));
        let m = _mm256_max_ps(b[2], _mm256_max_ps(b[1], b[0]));
        let big = _mm256_cmp_ps::<_CMP_GE_OQ>(m, _mm256_set1_ps(WEIGHT_RESCALE_AT));
        let k = _mm256_set1_ps(WEIGHT_RESCALE);
        let b = b.map(|w| pickf(big, _mm256_mul_ps(w, k), w));
        Faces {
            base: packed.map(|p| _mm256_srli_epi64::<8>(p)),
            last: _mm256_sub_epi32(size, one),
            s: _mm256_add_ps(_mm256_add_ps(b[0], b[1]), b[2]),
            b,
        }
    };
    // `exact::select_levels_f32`.
    let kf = _mm256_cvtepi32_ps(level);
    let x = _mm256_min_ps(kf, _mm256_max_ps(lod, _mm256_setzero_ps()));
    let (fine, t) = if filter == Filter::Trilinear {
        let m = _mm256_cvttps_epi32(x);
        let frac = _mm256_sub_ps(x, _mm256_cvtepi32_ps(m));
        // m >= level.
        let coarsest = _mm256_xor_si256(_mm256_cmpgt_epi32(level, m), _mm256_set1_epi32(-1));
        (
            pick(coarsest, _mm256_setzero_si256(), _mm256_sub_epi32(level, m)),
            pickf(_mm256_castsi256_ps(coarsest), _mm256_setzero_ps(), frac),
        )
    } else {
        let m = _mm256_cvttps_epi32(_mm256_add_ps(x, _mm256_set1_ps(0.5)));
        (
            _mm256_sub_epi32(level, _mm256_min_epi32(m, level)),
            _mm256_setzero_ps(),
        )
    };
    let nearest = filter == Filter::Nearest;
    let f = offsets(lattice.mips, nearest, &faces, fine);
    absolute(&faces, &f, &mut out.fine);
    out.t = t;
    if filter == Filter::Trilinear {
        let k = _mm256_max_epi32(_mm256_sub_epi32(fine, one), _mm256_setzero_si256());
        let c = offsets(lattice.mips, false, &faces, k);
        // Where t = 0 the coarse taps are the fine ones: read from cache, never blended in.
        let same = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_EQ_OQ>(t, _mm256_setzero_ps()));
        absolute(
            &faces,
            &Offsets {
                a: pick(same, f.a, c.a),
                b: pick(same, f.b, c.b),
                c: pick(same, f.c, c.c),
                ..c
            },
            &mut out.coarse,
        );
    }
}

/// One level's offsets, lane `l` at level `k[l]`: `exact::locate_f32` and the linear (or,
/// with `nearest`, the nearest) tap selection.
#[target_feature(enable = "avx2")]
fn offsets(mips: bool, nearest: bool, faces: &Faces, k: __m256i) -> Offsets {
    let one = _mm256_set1_epi32(1);
    let onef = _mm256_set1_ps(1.0);
    let r = _mm256_sllv_epi32(one, k);
    let start = if mips {
        level_start(k)
    } else {
        _mm256_setzero_si256()
    };
    let [b0, b1, b2] = faces.b;
    let s = faces.s;
    let rr = _mm256_cvtepi32_ps(r);
    let x = _mm256_min_ps(rr, _mm256_div_ps(_mm256_mul_ps(rr, b1), s));
    let ymax = _mm256_sub_ps(rr, x);
    let y = _mm256_min_ps(ymax, _mm256_div_ps(_mm256_mul_ps(rr, b2), s));
    let i = _mm256_cvttps_epi32(x);
    let j = _mm256_cvttps_epi32(y);
    let fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(i));
    let fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(j));
    let ij = _mm256_add_epi32(i, j);
    let zero = _mm256_setzero_ps();
    // ij >= r, or exactly on a lattice point.
    let on_point = _mm256_castps_si256(_mm256_and_ps(
        _mm256_cmp_ps::<_CMP_EQ_OQ>(fx, zero),
        _mm256_cmp_ps::<_CMP_EQ_OQ>(fy, zero),
    ));
    let is_point = _mm256_or_si256(
        _mm256_xor_si256(_mm256_cmpgt_epi32(r, ij), _mm256_set1_epi32(-1)),
        on_point,
    );
    let jp = pick(is_point, _mm256_sub_epi32(_mm256_min_epi32(r, ij), i), j);
    // fx + fy > 1 and ij + 2 <= r, not a point.
    let down = _mm256_andnot_si256(
        is_point,
        _mm256_andnot_si256(
            _mm256_cmpgt_epi32(_mm256_add_epi32(ij, _mm256_set1_epi32(2)), r),
            _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_add_ps(fx, fy), onef)),
        ),
    );
    // row(r, jp) = jp (2r + 3 - jp) / 2, then + i.
    let row = _mm256_srli_epi32::<1>(_mm256_mullo_epi32(
        jp,
        _mm256_sub_epi32(
            _mm256_add_epi32(_mm256_add_epi32(r, r), _mm256_set1_epi32(3)),
            jp,
        ),
    ));
    let row0 = _mm256_add_epi32(_mm256_add_epi32(start, row), i);
    // Row j + 1 starts r + 1 - j points after row j.
    let step = _mm256_sub_epi32(_mm256_add_epi32(r, one), jp);
    let row1 = _mm256_add_epi32(row0, step);
    if nearest {
        let x0 = _mm256_div_ps(_mm256_mul_ps(rr, b0), s);
        let kk = _mm256_cvtepi32_ps(_mm256_sub_epi32(_mm256_sub_epi32(r, one), ij));
        let downf = _mm256_castsi256_ps(down);
        let g = pickf(downf, _mm256_sub_ps(kk, x0), _mm256_sub_ps(x0, kk));
        let gt = |a: __m256, b: __m256| _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(a, b));
        let z = _mm256_setzero_si256();
        // `filter::nearest`, upward cell: candidates (0,0) weight g, (1,0) fx, (0,1) fy.
        let m = _mm256_max_ps(fx, g);
        let up_j = gt(fy, m);
        let up_i = _mm256_andnot_si256(up_j, gt(fx, g));
        // Downward: (1,0) weight 1 - fy, (0,1) 1 - fx, (1,1) g.
        let w0 = _mm256_sub_ps(onef, fy);
        let w1 = _mm256_sub_ps(onef, fx);
        let best = _mm256_max_ps(w1, w0);
        let dn_11 = gt(g, best);
        let dn_01 = gt(w1, w0);
        let dn_i = _mm256_or_si256(dn_11, _mm256_andnot_si256(dn_01, one));
        let dn_j = _mm256_or_si256(dn_11, dn_01);
        // Masks as 0/1, then the down and point selections.
        let bit = |m: __m256i| _mm256_and_si256(m, one);
        let di = pick(down, bit(dn_i), bit(up_i));
        let dj = pick(down, bit(dn_j), bit(up_j));
        let di = pick(is_point, z, di);
        let dj = pick(is_point, z, dj);
        let a = _mm256_add_epi32(_mm256_add_epi32(row0, di), _mm256_mullo_epi32(dj, step));
        return Offsets {
            a,
            b: a,
            c: a,
            u: zero,
            v: zero,
            point: _mm256_castsi256_ps(_mm256_set1_epi32(-1)),
        };
    }
    let a = pick(down, _mm256_add_epi32(row1, one), row0);
    let b = pick(down, row1, _mm256_add_epi32(row0, one));
    let c = pick(down, _mm256_add_epi32(row0, one), row1);
    let downf = _mm256_castsi256_ps(down);
    Offsets {
        a,
        // A point reads `a` alone: its other taps are `a` too, so that they cost no miss.
        b: pick(is_point, a, b),
        c: pick(is_point, a, c),
        u: pickf(downf, _mm256_sub_ps(onef, fx), fx),
        v: pickf(downf, _mm256_sub_ps(onef, fy), fy),
        point: _mm256_castsi256_ps(is_point),
    }
}

/// Offsets clamped to their face blocks and made absolute, into `out`.
#[target_feature(enable = "avx2")]
fn absolute(faces: &Faces, o: &Offsets, out: &mut Level) {
    let abs = |off: __m256i, out: &mut [u64; LANES]| {
        // Unsigned: a negative offset clamps to the block's end as well.
        let off = _mm256_min_epu32(off, faces.last);
        // In bytes: 16 a color.
        let lo = _mm256_slli_epi64::<4>(_mm256_add_epi64(
            faces.base[0],
            _mm256_cvtepu32_epi64(_mm256_castsi256_si128(off)),
        ));
        let hi = _mm256_slli_epi64::<4>(_mm256_add_epi64(
            faces.base[1],
            _mm256_cvtepu32_epi64(_mm256_extracti128_si256::<1>(off)),
        ));
        // SAFETY: `out` holds 8 u64, two unaligned 256-bit stores.
        unsafe {
            _mm256_storeu_si256(out.as_mut_ptr().cast(), lo);
            _mm256_storeu_si256(out.as_mut_ptr().add(4).cast(), hi);
        }
    };
    abs(o.a, &mut out.a);
    abs(o.b, &mut out.b);
    abs(o.c, &mut out.c);
    (out.u, out.v, out.point) = (o.u, o.v, o.point);
}

/// Asks for the lines of a block's taps, into L2: far enough ahead for many misses to be in
/// flight, which the L2's request queue allows and L1's fill buffers would not.
#[target_feature(enable = "avx2")]
fn prefetch(lattice: &Lattice, filter: Filter, blk: &Block) {
    let p = lattice.colors.as_ptr().cast::<u8>();
    let levels: &[&Level] = if filter == Filter::Trilinear {
        &[&blk.fine, &blk.coarse]
    } else {
        &[&blk.fine]
    };
    for t in levels {
        for l in 0..LANES {
            // A point's `b` and `c` are its `a`: a second request for a line is merged.
            for n in [t.a[l], t.b[l], t.c[l]] {
                crate::prefetch::read_l2(p.wrapping_add(n as usize));
            }
        }
    }
}

/// Two lanes' colors at `n[l]` and `n[l + 1]`, one in each half.
#[target_feature(enable = "avx2")]
fn load2(lattice: &Lattice, n: &[u64; LANES], l: usize) -> __m256 {
    let p = lattice.colors.as_ptr().cast::<u8>();
    // SAFETY: every offset is 16 times an index clamped inside its face's block
    // (`absolute`), and every face block lies inside `colors` (the lattice's layout).
    unsafe {
        _mm256_loadu2_m128(
            p.add(n[l + 1] as usize).cast::<f32>(),
            p.add(n[l] as usize).cast::<f32>(),
        )
    }
}

/// One level's colors of lanes `l` and `l + 1`: `exact::Lattice::apply_tap`.
#[target_feature(enable = "avx2")]
fn apply_level(lattice: &Lattice, t: &Level, l: usize, spread: __m256i) -> __m256 {
    let ca = load2(lattice, &t.a, l);
    let cb = load2(lattice, &t.b, l);
    let cc = load2(lattice, &t.c, l);
    let u = _mm256_permutevar8x32_ps(t.u, spread);
    let v = _mm256_permutevar8x32_ps(t.v, spread);
    let point = _mm256_permutevar8x32_ps(t.point, spread);
    let c = _mm256_add_ps(
        _mm256_add_ps(ca, _mm256_mul_ps(_mm256_sub_ps(cb, ca), u)),
        _mm256_mul_ps(_mm256_sub_ps(cc, ca), v),
    );
    pickf(point, ca, c)
}

/// Filters a block into `out` (`LANES` colors): `exact::Lattice::apply`.
#[target_feature(enable = "avx2")]
fn apply(lattice: &Lattice, filter: Filter, blk: &Block, out: &mut [Color]) {
    assert_eq!(out.len(), LANES);
    let o = out.as_mut_ptr().cast::<f32>();
    for l in (0..LANES).step_by(2) {
        let c = if filter == Filter::Nearest {
            load2(lattice, &blk.fine.a, l)
        } else {
            let lo = l as i32;
            let spread = _mm256_setr_epi32(lo, lo, lo, lo, lo + 1, lo + 1, lo + 1, lo + 1);
            let a = apply_level(lattice, &blk.fine, l, spread);
            if filter == Filter::Trilinear {
                let c = apply_level(lattice, &blk.coarse, l, spread);
                let t = _mm256_permutevar8x32_ps(blk.t, spread);
                let blend = _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(c, a), t));
                pickf(
                    _mm256_cmp_ps::<_CMP_EQ_OQ>(t, _mm256_setzero_ps()),
                    a,
                    blend,
                )
            } else {
                a
            }
        };
        // SAFETY: `out` holds LANES colors of 4 f32 (checked above); lanes l and l + 1.
        unsafe { _mm256_storeu_ps(o.add(4 * l), c) };
    }
}

/// Whether every query passes `Query::validate` for `faces` faces (the face is in range, every
/// weight finite and one positive, the lod not NaN): `sampler::plainly_valid` of each, 8
/// queries at a time.
///
/// No gathers: 8 queries are 40 words, five 256-bit loads in which word `w` is field `w % 5`
/// (face, three weights, lod: the layout asserted below), so each word is checked for its
/// field in place; only "one weight positive" spans words, combined on the bit masks.
///
/// # Safety
/// The CPU must have AVX2.
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn all_valid(queries: &[Query], faces: u32) -> bool {
    const _: () = assert!(
        size_of::<Query>() == 20
            && offset_of!(Query, face) == 0
            && offset_of!(Query, bary) == 4
            && offset_of!(Query, lod) == 16
    );
    if faces == 0 {
        return queries.is_empty();
    }
    // Lanes of load k that hold field f, as a mask: word 8k + l is field (8k + l) % 5.
    let field = |k: i32, f: i32| {
        let w = _mm256_add_epi32(
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
            _mm256_set1_epi32(8 * k),
        );
        // w % 5 for w < 40: w - 5 * floor(w * 205 / 1024).
        let q = _mm256_srli_epi32::<10>(_mm256_mullo_epi32(w, _mm256_set1_epi32(205)));
        let m = _mm256_sub_epi32(w, _mm256_mullo_epi32(q, _mm256_set1_epi32(5)));
        _mm256_cmpeq_epi32(m, _mm256_set1_epi32(f))
    };
    let face_w: [__m256i; 5] = core::array::from_fn(|k| field(k as i32, 0));
    let lod_w: [__m256i; 5] = core::array::from_fn(|k| field(k as i32, 4));
    let bary_w: [__m256i; 5] = core::array::from_fn(|k| {
        _mm256_andnot_si256(
            face_w[k],
            _mm256_andnot_si256(lod_w[k], _mm256_set1_epi32(-1)),
        )
    });
    // Bit 5q + 1 of each query q of a block: where its weights' "positive" bits start.
    let first: u64 = (0..LANES as u64).map(|q| 1u64 << (5 * q + 1)).sum();
    let last = _mm256_set1_epi32((faces - 1) as i32);
    let exponent = _mm256_set1_epi32(0x7f80_0000);
    let zero = _mm256_setzero_ps();
    let mut bad = _mm256_setzero_si256();
    let mut positive_ok = true;
    let blocks = queries.chunks_exact(LANES);
    let tail = blocks.remainder();
    for qs in blocks {
        let p = qs.as_ptr().cast::<__m256i>();
        let mut positive = 0u64;
        for k in 0..5 {
            // SAFETY: a block is 8 queries, 160 bytes: five unaligned 32-byte loads.
            let r = unsafe { _mm256_loadu_si256(p.add(k)) };
            let face_ok = _mm256_cmpeq_epi32(_mm256_min_epu32(r, last), r);
            let infinite = _mm256_cmpeq_epi32(_mm256_and_si256(r, exponent), exponent);
            let nan = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_UNORD_Q>(
                _mm256_castsi256_ps(r),
                _mm256_castsi256_ps(r),
            ));
            bad = _mm256_or_si256(
                bad,
                _mm256_or_si256(
                    _mm256_andnot_si256(face_ok, face_w[k]),
                    _mm256_or_si256(
                        _mm256_and_si256(infinite, bary_w[k]),
                        _mm256_and_si256(nan, lod_w[k]),
                    ),
                ),
            );
            let gt = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_castsi256_ps(r), zero));
            let bits = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_and_si256(gt, bary_w[k])));
            positive |= u64::from(bits as u8) << (8 * k);
        }
        let any = positive | (positive >> 1) | (positive >> 2);
        positive_ok &= any & first == first;
    }
    _mm256_testz_si256(bad, bad) == 1
        && positive_ok
        && tail.iter().all(|q| crate::sampler::plainly_valid(q, faces))
}
