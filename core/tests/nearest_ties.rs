//! Nearest filtering's tie rule (finding 6 of issue 8): the largest weight of the containing
//! sub-triangle, ties to the smaller `j`, then the smaller `i`, in `f32` and `f64` alike.
//!
//! A tie in the input is a tie in the arithmetic: equal input weights (`[0.3, 0.3, 0.4]`) and
//! dyadic points whose weights tie exactly give the documented sample in both precisions.
//! What can still differ between `f32` and the `f64` gold are near-ties, exact weights closer
//! than the coordinates' rounding; the last test measures how many on adversarial queries and
//! checks that every one is such a near-tie.

mod common;

use common::Rng;
use meshcolors::glam::Vec4;
use meshcolors::{Filter, MeshColors, MipChain, Query, Resolution, Topology, filter};

fn pick_f32(r: u32, b: [f32; 3]) -> (u32, u32) {
    filter::nearest(filter::locate(r, b))
}

fn pick_f64(r: u32, b: [f32; 3]) -> (u32, u32) {
    filter::nearest(filter::locate(r, b.map(f64::from)))
}

/// What the former formula (`w0 = 1 - fx - fy`, `w3 = fx + fy - 1`: two roundings) picked, from
/// the same cell: the baseline the new one is measured against.
fn pick_f32_former(r: u32, b: [f32; 3]) -> (u32, u32) {
    match filter::locate(r, b) {
        filter::Cell::Point(i, j) => (i, j),
        filter::Cell::Up(i, j, fx, fy, _) => {
            let mut best = ((i, j), 1.0 - fx - fy);
            if fx > best.1 {
                best = ((i + 1, j), fx);
            }
            if fy > best.1 {
                best = ((i, j + 1), fy);
            }
            best.0
        }
        filter::Cell::Down(i, j, fx, fy, _) => {
            let mut best = ((i + 1, j), 1.0 - fy);
            if 1.0 - fx > best.1 {
                best = ((i, j + 1), 1.0 - fx);
            }
            if fx + fy - 1.0 > best.1 {
                best = ((i + 1, j + 1), fx + fy - 1.0);
            }
            best.0
        }
    }
}

/// The hat function of sample `(i, j)` at lattice coordinates `(x, y)`: its weight in linear
/// filtering, `max(0, 1 - max(|dx|, |dy|, |dx + dy|))`.
fn hat(x: f64, y: f64, (i, j): (u32, u32)) -> f64 {
    let (dx, dy) = (x - f64::from(i), y - f64::from(j));
    (1.0 - dx.abs().max(dy.abs()).max((dx + dy).abs())).max(0.0)
}

/// The exact rule on integer coordinates `(X, Y)` in units of `1/d` lattice spacing: the sample
/// of largest hat weight, ties to the smaller `j`, then the smaller `i`.
fn rule_exact(r: u32, d: i64, x: i64, y: i64) -> (u32, u32) {
    let (i0, j0) = (x.div_euclid(d), y.div_euclid(d));
    let mut best: Option<((u32, u32), i64)> = None;
    let mut cands = Vec::new();
    for j in (j0 - 1).max(0)..=j0 + 1 {
        for i in (i0 - 1).max(0)..=i0 + 1 {
            if i + j <= i64::from(r) {
                cands.push((i, j));
            }
        }
    }
    // Tie order: j, then i.
    cands.sort_by_key(|&(i, j)| (j, i));
    for (i, j) in cands {
        let (dx, dy) = (x - i * d, y - j * d);
        let w = d - dx.abs().max(dy.abs()).max((dx + dy).abs());
        if best.is_none_or(|b| w > b.1) {
            best = Some(((i as u32, j as u32), w));
        }
    }
    best.unwrap().0
}

/// One triangle at resolution `r` whose sample `(i, j)` has the color `(i, j, 0, 1)`, so that
/// a result names the sample it read.
fn labelled(r: u32) -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let p = [
        meshcolors::glam::Vec3::ZERO,
        meshcolors::glam::Vec3::X,
        meshcolors::glam::Vec3::Y,
    ];
    let rf = r as f32;
    let mc = MeshColors::from_fn(topo, &[Resolution::new(r).unwrap()], &p, |s| {
        Vec4::new(s.bary.y * rf, s.bary.z * rf, 0.0, 1.0)
    })
    .unwrap();
    MipChain::build(&mc)
}

fn sampled(chain: &MipChain, b: [f32; 3]) -> (u32, u32) {
    let q = Query::new(0, b, f32::NEG_INFINITY);
    let c = filter::sample(chain, Filter::Nearest, &q).unwrap();
    let g = filter::sample_f64(chain, Filter::Nearest, &q).unwrap();
    assert_eq!(c.as_dvec4(), g, "{b:?}: f32 and f64 read different samples");
    (c.x as u32, c.y as u32)
}

/// The reported case, `R = 8`: the point is in the upward cell `(2, 3)` with weights 0.4 on
/// `(2, 3)` (from `b0`), 0.4 on `(3, 3)` (from `b1`) and 0.2 on `(2, 4)`; `b0 == b1` makes the
/// first two tie, and the rule (same `j`, smaller `i`) gives `(2, 3)`. The former `f32`
/// formula rounded `1 - fx - fy` twice and picked `(3, 3)`.
#[test]
fn the_reported_equal_weights_pick_the_documented_sample() {
    let b = [0.3f32, 0.3, 0.4];
    assert_eq!(pick_f32_former(8, b), (3, 3), "the former formula's pick");
    assert_eq!(pick_f32(8, b), (2, 3));
    assert_eq!(pick_f64(8, b), (2, 3));
    assert_eq!(sampled(&labelled(8), b), (2, 3));
    // The weights themselves tie bit for bit: (2, 3) has x0 - 2 and (3, 3) has x - 2, with
    // x0 and x the same operations on equal inputs.
    let filter::Cell::Up(2, 3, fx, _, g) = filter::locate(8, b) else {
        panic!("not the upward cell (2, 3)");
    };
    assert_eq!(fx.to_bits(), g.to_bits());
}

/// Every exact tie of a dyadic grid (points at multiples of 1/8 lattice spacing), at
/// resolutions 1 to 8192, with weights summing to 1, to 3 (so every coordinate is divided), to
/// `2^100` and `3 * 2^90` (rescaled first): `f32`, `f64` and the sampled color all follow the
/// exact rule.
#[test]
fn dyadic_ties_pick_the_documented_sample_in_f32_and_f64() {
    let d = 8i64;
    let mut rng = Rng(11);
    let mut ties = 0u64;
    for k in [0u8, 1, 2, 3, 6, 13] {
        let r = 1u32 << k;
        let chain = labelled(r.min(64));
        let rd = i64::from(r) * d;
        // Every point for small r; for large r, 40 random cells with every point of each.
        let cells: Vec<(i64, i64)> = if r <= 8 {
            (0..i64::from(r))
                .flat_map(|j| (0..i64::from(r) - j).map(move |i| (i, j)))
                .collect()
        } else {
            (0..40)
                .map(|_| {
                    let i = i64::from(rng.below(r));
                    (i, i64::from(rng.below(r - i as u32)))
                })
                .collect()
        };
        for (ci, cj) in cells {
            for fy in 0..=d {
                for fx in 0..=d {
                    let (x, y) = (ci * d + fx, cj * d + fy);
                    if x + y > rd {
                        continue;
                    }
                    let want = rule_exact(r, d, x, y);
                    // Weights sum exactly to 1: multiples of 2^-16 below 2.
                    let b = [(rd - x - y) as f32, x as f32, y as f32].map(|v| v / rd as f32);
                    for scale in [1.0f32, 3.0, 2f32.powi(100), 3.0 * 2f32.powi(90)] {
                        let bs = b.map(|v| v * scale);
                        assert_eq!(pick_f32(r, bs), want, "f32 r={r} X={x} Y={y} x{scale}");
                        assert_eq!(pick_f64(r, bs), want, "f64 r={r} X={x} Y={y} x{scale}");
                        if r <= 64 {
                            assert_eq!(sampled(&chain, bs), want, "sampled r={r} X={x} Y={y}");
                        }
                    }
                    let (i, j) = (x.div_euclid(d), y.div_euclid(d));
                    let h: Vec<i64> = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
                        .iter()
                        .map(|&(a, c)| {
                            let (dx, dy) = (x - a * d, y - c * d);
                            d - dx.abs().max(dy.abs()).max((dx + dy).abs())
                        })
                        .collect();
                    let top = *h.iter().max().unwrap();
                    if h.iter().filter(|&&w| w == top).count() > 1 {
                        ties += 1;
                    }
                }
            }
        }
    }
    // The grid holds ties of every kind (two-way in both cells, three-way ones cannot be
    // dyadic); make sure they were exercised.
    assert!(ties > 1000, "only {ties} ties");
}

/// `v * 2^64` as an integer, for `v` zero or in `[2^-40, 2]` (exact there: 24 bits of
/// mantissa at an exponent of at least `-63`); `None` outside.
fn fixed(v: f32) -> Option<i128> {
    if v == 0.0 {
        return Some(0);
    }
    if !(2f32.powi(-40)..=2.0).contains(&v) {
        return None;
    }
    let x = f64::from(v) * 2f64.powi(64);
    debug_assert_eq!(x.fract(), 0.0);
    Some(x as i128)
}

/// The documented rule in exact rational arithmetic on the `f32` inputs (each zero or in
/// `[2^-40, 2]`, else `None`): the pick, and whether the largest weight was tied.
fn rule_rational(r: u32, b: [f32; 3]) -> Option<((u32, u32), bool)> {
    let [b0, b1, b2] = [fixed(b[0])?, fixed(b[1])?, fixed(b[2])?];
    let s = b0 + b1 + b2;
    let r = i128::from(r);
    // Lattice coordinates times s: X = r b1, Y = r b2.
    let (x, y) = (r * b1, r * b2);
    let (i, j) = (x / s, y / s);
    let (fx, fy) = (x - i * s, y - j * s);
    if fx == 0 && fy == 0 {
        return Some(((i as u32, j as u32), false));
    }
    // Weights times s, candidates in tie order (j, then i).
    let cands: [((i128, i128), i128); 3] = if fx + fy <= s {
        [((i, j), s - fx - fy), ((i + 1, j), fx), ((i, j + 1), fy)]
    } else {
        [
            ((i + 1, j), s - fy),
            ((i, j + 1), s - fx),
            ((i + 1, j + 1), fx + fy - s),
        ]
    };
    let mut best = cands[0];
    for c in &cands[1..] {
        if c.1 > best.1 {
            best = *c;
        }
    }
    let tied = cands.iter().filter(|c| c.1 == best.1).count() > 1;
    Some((((best.0).0 as u32, (best.0).1 as u32), tied))
}

/// Equal input weights `[a, a, c]` in every arrangement, at every resolution: wherever the
/// largest exact weight is tied (decided in rational arithmetic), `f32` and `f64` both pick
/// the documented sample. The former `f32` formula did not, on some of them.
#[test]
fn equal_input_weights_tie_exactly_in_f32() {
    let mut rng = Rng(5);
    let (mut ties, mut former_wrong, mut checked) = (0u32, 0u32, 0u32);
    for n in 0..60_000u32 {
        let r = 1u32 << (n % 14);
        // Decimal-looking weights like 0.3 (never dyadic), and plain random ones.
        let a = if n % 2 == 0 {
            let m = 10u32.pow(1 + rng.below(5));
            (1 + rng.below(m / 2 - 1)) as f32 / m as f32
        } else {
            0.001 + rng.unit() * 0.499
        };
        let c = if n % 4 == 0 {
            1.0 - 2.0 * a
        } else {
            0.001 + rng.unit()
        };
        let b = match n % 3 {
            0 => [a, a, c],
            1 => [a, c, a],
            _ => [c, a, a],
        };
        let Some((want, tied)) = rule_rational(r, b) else {
            continue;
        };
        checked += 1;
        if !tied {
            continue;
        }
        ties += 1;
        assert_eq!(pick_f32(r, b), want, "f32 r={r} b={b:?}");
        assert_eq!(pick_f64(r, b), want, "f64 r={r} b={b:?}");
        if pick_f32_former(r, b) != want {
            former_wrong += 1;
        }
    }
    eprintln!(
        "equal input weights: {checked} queries, {ties} exact ties at the top, the former \
         formula wrong on {former_wrong}"
    );
    assert!(ties > 1000, "only {ties} exact ties exercised");
    assert!(
        former_wrong > 0,
        "the former formula got every tie right: no test of it"
    );
}

/// The coordinates' rounding bound: `x = r b1 / s` in `f32` is off by at most `3u x` (two
/// roundings in `s`, one in the division; `u = 2^-24`), `y` clamped to `r - x` by one more `u r`,
/// and `1 - t` one more `u`: each weight is within `4 u r + u` of its exact value, so two picks
/// can only differ where the exact weights are within twice that, `<= 10 u r`.
fn near_tie_bound(r: u32) -> f64 {
    10.0 * f64::from(r) * f64::from(f32::EPSILON) / 2.0
}

/// Adversarial queries: points on and near the tie lines of sub-triangles, equal input
/// weights, weights not summing to 1, huge and tiny scales, lattice points a few ulps off.
/// Each query comes with its kind: 0 on a tie line (rounded to `f32`), 1 equal input weights,
/// 2 scaled (sum not 1, huge or tiny), 3 a few ulps off a tie line, 4 near a lattice point or
/// cell edge.
fn adversarial(n: usize, seed: u64) -> Vec<(usize, u32, [f32; 3])> {
    let mut rng = Rng(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let r = 1u32 << rng.below(14);
        let rf = f64::from(r);
        // A cell and a tie in it: (x, y) in lattice units, in f64.
        let i = rng.below(r);
        let j = rng.below(r - i);
        let t = f64::from(rng.unit()) * 0.5;
        let down = i + j + 2 <= r && rng.below(2) == 1;
        let (fx, fy) = match (down, rng.below(4)) {
            // Up: w0 = 1 - fx - fy, w1 = fx, w2 = fy.
            (false, 0) => (t, 1.0 - 2.0 * t),
            (false, 1) => (1.0 - 2.0 * t, t),
            (false, 2) => (t, t),
            (false, _) => (1.0 / 3.0, 1.0 / 3.0),
            // Down: (i+1, j) 1 - fy, (i, j+1) 1 - fx, (i+1, j+1) fx + fy - 1.
            (true, 0) => (1.0 - t, 1.0 - t),
            (true, 1) => (1.0 - t, 2.0 * t),
            (true, 2) => (2.0 * t, 1.0 - t),
            (true, _) => (2.0 / 3.0, 2.0 / 3.0),
        };
        let (x, y) = (f64::from(i) + fx, f64::from(j) + fy);
        let mut b = [(rf - x - y) / rf, x / rf, y / rf].map(|v| v as f32);
        let kind = rng.below(5) as usize;
        match kind {
            0 => {}
            1 => {
                // Equal input weights instead.
                let a = b[rng.below(3) as usize];
                let k = rng.below(3) as usize;
                b = [a; 3];
                b[k] = (1.0 - 2.0 * f64::from(a)) as f32;
            }
            2 => {
                let s = [0.37f32, 3.0, 1e-20, 1e30, 3e37][rng.below(5) as usize];
                b = b.map(|v| v * s);
            }
            3 => {
                // A few ulps off.
                for v in &mut b {
                    let k = rng.below(7) as i32 - 3;
                    *v = f32::from_bits((v.to_bits() as i32 + k).max(0) as u32);
                }
            }
            _ => {
                // On a lattice point or an edge of the cell, a few ulps off.
                let (a, c) = (f64::from(i) + f64::from(rng.below(2)), f64::from(j));
                let e = f64::from(rng.unit()) * 1e-6;
                b = [(rf - a - c - e) / rf, (a + e) / rf, c / rf].map(|v| v as f32);
            }
        }
        if b.iter().all(|v| v.is_finite()) && b.iter().any(|&v| v > 0.0) {
            out.push((kind, r, b));
        }
    }
    out
}

/// What [`measure`] found: differences between `f32` and gold per kind of query, now and with
/// the former formula, and which side the exact rule takes.
#[derive(Debug, Default)]
struct Disagreements {
    now: [u32; 5],
    former: [u32; 5],
    f32_right: u32,
    gold_right: u32,
    neither: u32,
    unknown: u32,
    /// Largest hat gap between the two picks, in units of `r`.
    worst: f64,
}

/// Counts the nearest picks where `f32` and the `f64` gold differ, checks that every one is a
/// near-tie (the exact hats of the two picks within the rounding bound), and, where the
/// inputs allow the exact rational rule, records which of the two it agrees with.
fn measure(qs: &[(usize, u32, [f32; 3])]) -> Disagreements {
    let mut d = Disagreements::default();
    for &(kind, r, b) in qs {
        let g = pick_f64(r, b);
        if pick_f32_former(r, b) != g {
            d.former[kind] += 1;
        }
        let p = pick_f32(r, b);
        if p == g {
            continue;
        }
        d.now[kind] += 1;
        let bd = filter::clamp_weights(b.map(f64::from));
        let s = bd[0] + bd[1] + bd[2];
        let (x, y) = (f64::from(r) * bd[1] / s, f64::from(r) * bd[2] / s);
        let gap = (hat(x, y, g) - hat(x, y, p)).abs();
        d.worst = d.worst.max(gap / f64::from(r));
        assert!(
            gap <= near_tie_bound(r),
            "r={r} b={b:?}: f32 {p:?}, gold {g:?}, hat gap {gap:e} beyond {:e}",
            near_tie_bound(r)
        );
        match rule_rational(r, b) {
            Some((want, _)) if want == p => d.f32_right += 1,
            Some((want, _)) if want == g => d.gold_right += 1,
            Some(_) => d.neither += 1,
            None => d.unknown += 1,
        }
    }
    let (total, former) = (d.now.iter().sum::<u32>(), d.former.iter().sum::<u32>());
    eprintln!(
        "{} queries: {total} nearest picks differ from gold (former formula: {former}); by \
         kind {:?} (former {:?}); the exact rule sides with f32 on {}, with gold on {}, with \
         neither on {} (three-way ties), unknown (inputs outside [2^-40, 2]) on {}; largest \
         hat gap {:e} r",
        qs.len(),
        d.now,
        d.former,
        d.f32_right,
        d.gold_right,
        d.neither,
        d.unknown,
        d.worst
    );
    d
}

/// 400 000 queries built on tie lines (the hardest case there is: every one a near-tie, the
/// kinds of [`adversarial`]): only near-ties differ, fewer than with the former formula. A
/// near-tie, or a tie that is exact in the input but not formed from equal weights (like
/// `b0 = 4 b1` at `R = 2`, whose weights are coordinates of different magnitudes, rounded
/// differently), can be decided wrongly by `f64` as well as by `f32`.
#[test]
fn f32_and_gold_differ_only_at_near_ties() {
    let d = measure(&adversarial(400_000, 2024));
    let (total, former) = (d.now.iter().sum::<u32>(), d.former.iter().sum::<u32>());
    assert!(total < former, "{total} differences now, {former} before");
}

/// 400 000 mixed hostile queries (kinds: 0 uniform points, 1 equal input weights with decimal
/// values like 0.3, 2 lattice points a few ulps off, 3 points on edges, 4 weights not summing
/// to 1, huge or tiny): the equal weights agree with gold now, and whatever still differs is a
/// near-tie.
#[test]
fn mixed_hostile_queries_differ_from_gold_only_at_near_ties() {
    let mut rng = Rng(77);
    let mut qs = Vec::with_capacity(400_000);
    while qs.len() < 400_000 {
        let r = 1u32 << rng.below(14);
        let kind = rng.below(5) as usize;
        let b = match kind {
            0 => rng.bary(),
            1 => {
                let m = 10u32.pow(1 + rng.below(4));
                let a = (1 + rng.below(m / 2 - 1)) as f32 / m as f32;
                let mut b = [a; 3];
                b[rng.below(3) as usize] = 1.0 - 2.0 * a;
                b
            }
            2 => {
                let i = rng.below(r + 1);
                let j = rng.below(r + 1 - i);
                let rf = r as f32;
                let mut b = [(r - i - j) as f32 / rf, i as f32 / rf, j as f32 / rf];
                for v in &mut b {
                    let k = rng.below(5) as i32 - 2;
                    *v = f32::from_bits((v.to_bits() as i32 + k).max(0) as u32);
                }
                b
            }
            3 => {
                let t = rng.unit();
                let mut b = [0.0; 3];
                let z = rng.below(3) as usize;
                b[(z + 1) % 3] = t;
                b[(z + 2) % 3] = 1.0 - t;
                b
            }
            _ => {
                let s = [0.37f32, 3.0, 1e-20, 1e30][rng.below(4) as usize];
                rng.bary().map(|v| v * s)
            }
        };
        if b.iter().any(|&v| v > 0.0) {
            qs.push((kind, r, b));
        }
    }
    let d = measure(&qs);
    assert_eq!(d.now[1], 0, "equal input weights still differ: {d:?}");
    assert!(
        d.former[1] > 0,
        "the former formula got every equal weight right: {d:?}"
    );
}
