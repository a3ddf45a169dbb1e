//! Exact anisotropic filtering: a pixel footprint that is long and thin on the surface,
//! filtered by trilinear probes along its major axis, continuing across edges into the
//! neighbouring faces through the topology, so that no edge is a seam.
//!
//! # Input
//! A point (`face`, barycentrics) and its footprint: the screen-space derivatives
//! `db/dx = (d b1/dx, d b2/dx)` and `db/dy` of the barycentrics `b1, b2` (what
//! [`crate::filter::lod_from_footprint`] takes, and what `meshcolors_cpu::raster` reports per
//! pixel). The footprint ellipse is `{ s db/dx + t db/dy : s^2 + t^2 <= 1 }` around the point.
//!
//! # The metric: lattice spacings
//! The ellipse's axes need a length. Lengths here are measured in the **lattice metric**: the
//! one in which every face is an equilateral triangle of side 1, so a direction `v = (v1, v2)`
//! in `(b1, b2)` has length `sqrt(v1^2 + v1 v2 + v2^2)`, and `R` times that in lattice
//! spacings of a face of resolution `R`. Why this metric and not the Euclidean one of
//! `(b1, b2)` (the texel metric of the 2D layout, which hardware uses):
//! - it is the only metric (up to scale) that the walk across edges preserves: the
//!   parallelogram unfolding below and the renumbering of a face's vertices are isometries of
//!   it, so a footprint carried across an edge has the same axes, the same probe count and the
//!   same level of detail on both sides. In the `(b1, b2)` metric the same footprint has
//!   different lengths in the two faces, and the level of detail would jump at every edge;
//! - it is the metric in which the mip chain's filter is round: the hat of [`crate::MipChain`]
//!   weighs the six lattice neighbours alike, and they are the six unit vectors of this metric.
//!
//! Along the axes `b1` and `b2` it agrees with the `(b1, b2)` metric; in other directions a
//! length differs by a factor from `1/sqrt(2)` (along `(1, -1)`, the edge `v1 v2`) to
//! `sqrt(3/2)` (along `(1, 1)`), so a level of detail taken in one metric is up to 0.5 level
//! below or 0.29 level above the other's. Which metric is physically right depends on the
//! shape of the triangles in 3D (equilateral: this one; right isosceles: the texel one),
//! which the mesh-colors data does not know.
//!
//! # Kernel
//! With `sigma1 >= sigma2` the semi-axes of the ellipse in the lattice metric (the singular
//! values of the derivative matrix) and `a` the major semi-axis vector:
//! - the ratio is clamped, `rho = min(sigma1 / sigma2, max_anisotropy)`, and the minor axis
//!   widened to `m = sigma1 / rho` (so the level of detail rises where the clamp bites);
//! - `N` probes ([`ProbeRule`]): `ceil(rho - 1/256)` (at least 1), or a fixed count;
//! - probe `k` of `N >= 2` sits at `p + o_k a / sigma1` with
//!   `o_k = (k / (N - 1) - 1/2) (sigma1 - m)`: evenly spaced along the major axis, the outer
//!   two at `+-(sigma1 - m) / 2`, so that the probes' own footprints (each `m` wide) span
//!   the pixel's `sigma1` along the axis. The spacing `(sigma1 - m) / (N - 1)` is at most `m`
//!   for `N = ceil(rho)`, so the probes overlap and leave no gap. One probe sits at `p`;
//! - every probe is [`Filter::Trilinear`] at `lod = log2(R_f m)`, `R_f` the finest resolution
//!   of the face the probe lands in (faces may differ), formed as `log2(m) + log2(R_f)` so
//!   that the fraction of the level, and so the absolute level read, is the same in every face;
//! - equal weights: the result is the mean of the probes, summed in `f64` and rounded once.
//!
//! A footprint whose axes differ by less than `1/256` (`rho <= 1 + 1/256`) takes one probe at
//! `p` itself, with the query's own barycentrics: [`sample`] is then **bit-equal** to
//! [`filter::sample`] with [`Filter::Trilinear`] at that level of detail (tested).
//! Like hardware's rule, the probe count is a step function of the ratio: at the ratios where
//! it steps the result moves by a fraction of the local color variation.
//!
//! # Crossing edges
//! A probe is reached by walking the straight segment from `p` to its position, in barycentric
//! coordinates. Where the segment leaves the face through the edge `(a, b)` (the weight of the
//! third vertex `c` reaches 0), it continues in the face across that edge, `(a, b, d)`, by
//! parallelogram unfolding: the point with weights `(wa, wb, wc)` on `(a, b, c)` is
//! `(wa + wc, wb + wc, -wc)` on `(a, b, d)`, renumbered to that face's own vertex order; the
//! rest of the segment is mapped the same way and the walk repeats. So the probe lands where
//! the footprint lies on the mesh, whatever faces it crosses.
//! - **Boundary edge** (one face): the probe stops where the segment meets the edge (clamped
//!   to the edge), and is read there.
//! - **Non-manifold edge** (three or more faces): the walk goes into the first other face in
//!   [`Topology::edge_faces`] order. Deterministic, but any choice is arbitrary there.
//! - **Through a vertex** (two weights reach 0 together): the lower vertex index of the face
//!   (`v0` before `v1` before `v2`) decides which edge is crossed. Around a vertex of valence
//!   other than 6 the unfolded faces do not close up (in the lattice metric every corner is
//!   60 degrees: a cone), so a probe that passes close to such a vertex lands on different
//!   sides of it for a small change of the footprint, and a footprint centred *on* such a
//!   vertex reads differently from each face around it. Across edges, and at vertices of
//!   valence 6, there is no seam (`core/tests/anisotropic.rs`).
//! - At most [`MAX_CROSSINGS`] edges per probe: a probe that needs more stops at its last
//!   crossing (counted in [`Probe::clamped`]). Only footprints spanning dozens of faces reach
//!   it.
//!
//! # Input rules
//! Barycentrics as [`Query`] takes them (any finite weights, one positive; clamped and
//! normalised). Derivatives: a NaN is [`Error::InvalidQuery`] (as a NaN level of detail is for
//! [`filter::sample`]); an infinite one (no NaN) is an infinite footprint, read as
//! [`filter`] reads `lod = +inf`: one probe at `p`, at the face's vertex colors. A zero
//! footprint is one probe at `p` at `lod = -inf` (the finest level).
//!
//! # Arithmetic
//! The footprint's axes and the walk are computed in `f64` (plain IEEE operations and
//! `libm`'s `sqrt` and `log2`, so the same bits everywhere); a probe's barycentrics are then
//! rounded to `f32` for its [`Query`]. [`sample`] reads the probes with [`filter::sample`]
//! (`f32`), [`sample_f64`] with [`filter::sample_f64`] (the gold reference).
//!
//! # Cost
//! `N` trilinear lookups (up to 2N levels read) and at most `N` walks; [`ProbeSet`] reports
//! the count and the crossings, so cost can be counted without timing.

use glam::DVec4;

use crate::filter::{self, Filter, clamp_weights};
use crate::{Color, Error, MipChain, Query, Topology};

/// The most probes one sample takes, and the largest `max_anisotropy`.
pub const MAX_PROBES: usize = 64;

/// The most edges one probe's walk crosses (see the [module docs](self), "Crossing edges").
pub const MAX_CROSSINGS: u32 = 64;

/// A ratio at most this far above the next integer below takes no extra probe: `1/256`.
pub const RATIO_SLACK: f64 = 1.0 / 256.0;

/// `sqrt(3) / 2`: the height of the lattice metric's unit triangle.
const H: f64 = 0.866_025_403_784_438_6;

/// How many probes a footprint takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProbeRule {
    /// `max(1, ceil(rho - 1/256))` for the clamped ratio `rho` of the axes (hardware's
    /// `N = ceil(Pmax / Pmin)`, with slack for ratios a rounding above an integer).
    Ratio,
    /// Always this many (1 to [`MAX_PROBES`]), spread over the major axis as the rule's are:
    /// a denser reference kernel, continuous in the footprint.
    Fixed(u8),
}

/// The options of anisotropic filtering: the anisotropy clamp and the probe rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnisotropicOptions {
    max_anisotropy: f32,
    probes: ProbeRule,
}

impl Default for AnisotropicOptions {
    /// `max_anisotropy` 16 (what desktop GPUs offer at most), [`ProbeRule::Ratio`].
    fn default() -> Self {
        AnisotropicOptions {
            max_anisotropy: 16.0,
            probes: ProbeRule::Ratio,
        }
    }
}

impl AnisotropicOptions {
    /// Options with ratio clamp `max_anisotropy` (1 to [`MAX_PROBES`]; 1 is trilinear at the
    /// major axis' level) and probe rule `probes`.
    ///
    /// Errors: [`Error::Unsupported`] for `max_anisotropy` NaN or outside `[1, 64]`, and for
    /// [`ProbeRule::Fixed`] with 0 or more than [`MAX_PROBES`] probes.
    pub fn new(max_anisotropy: f32, probes: ProbeRule) -> Result<Self, Error> {
        if !(1.0..=MAX_PROBES as f32).contains(&max_anisotropy) {
            return Err(Error::Unsupported(alloc::format!(
                "max anisotropy {max_anisotropy} (it must be in [1, {MAX_PROBES}])"
            )));
        }
        if let ProbeRule::Fixed(n) = probes
            && (n == 0 || usize::from(n) > MAX_PROBES)
        {
            return Err(Error::Unsupported(alloc::format!(
                "{n} fixed probes (1 to {MAX_PROBES})"
            )));
        }
        Ok(AnisotropicOptions {
            max_anisotropy,
            probes,
        })
    }

    /// The ratio clamp.
    #[inline]
    pub fn max_anisotropy(&self) -> f32 {
        self.max_anisotropy
    }

    /// The probe rule.
    #[inline]
    pub fn probes(&self) -> ProbeRule {
        self.probes
    }
}

/// A point and its pixel footprint: the input of [`sample`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootprintQuery {
    /// The face.
    pub face: u32,
    /// Barycentric weights on the face's `(v0, v1, v2)`, as [`Query::bary`].
    pub bary: [f32; 3],
    /// `(d b1/dx, d b2/dx)`: the barycentrics' change over one pixel along screen x.
    pub db_dx: [f32; 2],
    /// `(d b1/dy, d b2/dy)`.
    pub db_dy: [f32; 2],
}

impl FootprintQuery {
    /// A query.
    #[inline]
    pub const fn new(face: u32, bary: [f32; 3], db_dx: [f32; 2], db_dy: [f32; 2]) -> Self {
        FootprintQuery {
            face,
            bary,
            db_dx,
            db_dy,
        }
    }
}

/// The footprint ellipse in the lattice metric (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// The major semi-axis length `sigma1`, in face units (multiply by `R` for lattice
    /// spacings).
    pub major: f64,
    /// The minor semi-axis length `sigma2 <= sigma1`.
    pub minor: f64,
    /// The major semi-axis as a barycentric displacement `(d0, d1, d2)`, summing to 0, of
    /// length `major`; its sign is arbitrary. Zero for a zero footprint.
    pub axis: [f64; 3],
}

impl Ellipse {
    /// The ellipse of the derivatives `db_dx`, `db_dy` (finite).
    pub fn of(db_dx: [f32; 2], db_dy: [f32; 2]) -> Ellipse {
        // Into the lattice metric's orthonormal frame: v -> (v1 + v2 / 2, v2 sqrt(3) / 2).
        let e = |v: [f32; 2]| {
            let (v1, v2) = (f64::from(v[0]), f64::from(v[1]));
            [v1 + 0.5 * v2, H * v2]
        };
        let (p, q) = (e(db_dx), e(db_dy));
        // A = M M^T for M = [p q]: its eigenvalues are the squared semi-axes.
        let a = p[0] * p[0] + q[0] * q[0];
        let c = p[1] * p[1] + q[1] * q[1];
        let b = p[0] * p[1] + q[0] * q[1];
        let half = 0.5 * (a - c);
        let l1 = 0.5 * (a + c) + libm::sqrt(half * half + b * b);
        // Finite inputs: `l1` is 0 only for a zero footprint.
        if l1 <= 0.0 {
            return Ellipse {
                major: 0.0,
                minor: 0.0,
                axis: [0.0; 3],
            };
        }
        let major = libm::sqrt(l1);
        // sigma2 = |det M| / sigma1: no cancellation for thin ellipses.
        let det = (p[0] * q[1] - p[1] * q[0]).abs();
        let minor = (det / major).min(major);
        // The eigenvector of l1, from the better conditioned row of (A - l1 I).
        let u = if a >= c { [l1 - c, b] } else { [b, l1 - a] };
        let n = libm::sqrt(u[0] * u[0] + u[1] * u[1]);
        let u = if n > 0.0 {
            [u[0] / n, u[1] / n]
        } else {
            [1.0, 0.0]
        };
        // Back to (b1, b2): v2 = y / h, v1 = x - v2 / 2.
        let v2 = major * u[1] / H;
        let v1 = major * u[0] - 0.5 * v2;
        Ellipse {
            major,
            minor,
            axis: [-(v1 + v2), v1, v2],
        }
    }
}

/// Where a walk ends: see [`walk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkEnd {
    /// The face it ends in.
    pub face: u32,
    /// Barycentrics there (non-negative, summing to 1 up to rounding).
    pub bary: [f64; 3],
    /// Edges crossed.
    pub crossings: u32,
    /// Whether it stopped short: at a boundary edge, or after [`MAX_CROSSINGS`].
    pub clamped: bool,
}

/// Walks from the point `start` of `face` (barycentrics, non-negative, summing to 1) along the
/// barycentric displacement `delta` (summing to 0), across edges by parallelogram unfolding
/// (see the [module docs](self), "Crossing edges"). Inputs off those rules (weights that
/// do not sum to 1, a displacement that does not sum to 0) are walked as given, without a
/// panic, to a point that means nothing.
///
/// # Panics
/// If `face` is out of range; [`Topology::check_face`] says whether it is.
pub fn walk(topo: &Topology, face: u32, start: [f64; 3], delta: [f64; 3]) -> WalkEnd {
    let (mut f, mut p, mut d) = (face, start, delta);
    let mut crossings = 0;
    loop {
        // The first weight to reach 0 along the segment, among those that end negative.
        let mut exit: Option<(usize, f64)> = None;
        for i in 0..3 {
            if p[i] + d[i] < 0.0 {
                let t = p[i] / -d[i];
                if exit.is_none_or(|(_, te)| t < te) {
                    exit = Some((i, t));
                }
            }
        }
        let Some((i, t)) = exit else {
            let q = core::array::from_fn(|n| (p[n] + d[n]).max(0.0));
            return WalkEnd {
                face: f,
                bary: q,
                crossings,
                clamped: false,
            };
        };
        let t = t.clamp(0.0, 1.0);
        let mut x: [f64; 3] = core::array::from_fn(|n| (p[n] + t * d[n]).max(0.0));
        x[i] = 0.0;
        let stop = |x: [f64; 3], f: u32, crossings: u32| WalkEnd {
            face: f,
            bary: x,
            crossings,
            clamped: true,
        };
        if crossings == MAX_CROSSINGS {
            return stop(x, f, crossings);
        }
        let rest: [f64; 3] = core::array::from_fn(|n| (1.0 - t) * d[n]);
        // The crossed edge runs v_(i+1) -> v_(i+2): local edge (i + 1) mod 3.
        let (ia, ib) = ((i + 1) % 3, (i + 2) % 3);
        let e = topo.face_edges(f)[ia].edge;
        let Some(&(g, _)) = topo.edge_faces(e).iter().find(|&&(g, _)| g != f) else {
            return stop(x, f, crossings);
        };
        let vf = topo.face(f);
        let vg = topo.face(g);
        let pos = |v: u32| vg.iter().position(|&w| w == v).unwrap_or(0);
        let (ga, gb) = (pos(vf[ia]), pos(vf[ib]));
        let gc = 3 - ga - gb;
        let mut np = [0.0; 3];
        np[ga] = x[ia];
        np[gb] = x[ib];
        let mut nd = [0.0; 3];
        nd[ga] = rest[ia] + rest[i];
        nd[gb] = rest[ib] + rest[i];
        nd[gc] = -rest[i];
        f = g;
        p = np;
        d = nd;
        crossings += 1;
    }
}

/// One probe of a footprint: a trilinear query and how its walk went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The trilinear query it reads (face, barycentrics, level of detail).
    pub query: Query,
    /// Edges its walk crossed.
    pub crossings: u32,
    /// Whether its walk stopped short (boundary edge, or [`MAX_CROSSINGS`]).
    pub clamped: bool,
}

/// The probes of one footprint, equally weighted.
#[derive(Debug, Clone, Copy)]
pub struct ProbeSet {
    probes: [Probe; MAX_PROBES],
    len: usize,
    /// The footprint's ellipse.
    pub ellipse: Ellipse,
    /// The clamped ratio `rho` of its axes (1 for an isotropic, zero or infinite footprint).
    pub ratio: f64,
}

impl ProbeSet {
    /// The probes.
    #[inline]
    pub fn as_slice(&self) -> &[Probe] {
        &self.probes[..self.len]
    }

    /// Their number `N`.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Never true: a footprint has at least one probe.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Edges crossed by all probes together.
    pub fn crossings(&self) -> u32 {
        self.as_slice().iter().map(|p| p.crossings).sum()
    }
}

/// The probes of `query` under `options`, as [`sample`] reads them.
///
/// Errors: those of [`Query::validate`] (index 0: face out of range, barycentrics not finite
/// or without a positive weight), and [`Error::InvalidQuery`] for a NaN derivative.
pub fn probes(
    chain: &MipChain,
    query: &FootprintQuery,
    options: &AnisotropicOptions,
) -> Result<ProbeSet, Error> {
    let topo = chain.topology();
    let f = query.face;
    Query::new(f, query.bary, 0.0).validate(0, topo)?;
    let d = [
        query.db_dx[0],
        query.db_dx[1],
        query.db_dy[0],
        query.db_dy[1],
    ];
    if d.iter().any(|v| v.is_nan()) {
        return Err(Error::InvalidQuery {
            index: 0,
            reason: "footprint derivatives are NaN",
        });
    }
    let none = Probe {
        query: Query::new(f, query.bary, 0.0),
        crossings: 0,
        clamped: false,
    };
    let mut set = ProbeSet {
        probes: [none; MAX_PROBES],
        len: 1,
        ellipse: Ellipse {
            major: 0.0,
            minor: 0.0,
            axis: [0.0; 3],
        },
        ratio: 1.0,
    };
    if d.iter().any(|v| v.is_infinite()) {
        set.probes[0].query.lod = f32::INFINITY;
        return Ok(set);
    }
    let el = Ellipse::of(query.db_dx, query.db_dy);
    set.ellipse = el;
    if el.major == 0.0 {
        set.probes[0].query.lod = f32::NEG_INFINITY;
        return Ok(set);
    }
    let max_ratio = f64::from(options.max_anisotropy);
    let ratio = if el.minor * max_ratio > el.major {
        el.major / el.minor
    } else {
        max_ratio
    };
    // The widened minor axis: sigma2 itself below the clamp (no division, no rounding).
    let m = if ratio < max_ratio {
        el.minor
    } else {
        el.major / max_ratio
    };
    set.ratio = ratio;
    let n = match options.probes {
        ProbeRule::Ratio => {
            let c = libm::ceil(ratio - RATIO_SLACK);
            if c > 1.0 { c as usize } else { 1 }
        }
        ProbeRule::Fixed(n) => usize::from(n),
    }
    .min(MAX_PROBES);
    let log_m = libm::log2(m);
    let lod_in = |face: u32| (log_m + f64::from(chain.face_level(face))) as f32;
    if n == 1 {
        set.probes[0].query.lod = lod_in(f);
        return Ok(set);
    }
    set.len = n;
    let b = clamp_weights(query.bary.map(f64::from));
    let s = b[0] + b[1] + b[2];
    let p = b.map(|w| w / s);
    let scale = (el.major - m) / el.major;
    for k in 0..n {
        let o = (k as f64 / (n - 1) as f64 - 0.5) * scale;
        let probe = if o == 0.0 {
            // The centre probe reads the query's own barycentrics, as trilinear would.
            Probe {
                query: Query::new(f, query.bary, lod_in(f)),
                crossings: 0,
                clamped: false,
            }
        } else {
            let delta = el.axis.map(|a| o * a);
            let end = walk(topo, f, p, delta);
            Probe {
                query: Query::new(end.face, end.bary.map(|w| w as f32), lod_in(end.face)),
                crossings: end.crossings,
                clamped: end.clamped,
            }
        };
        set.probes[k] = probe;
    }
    Ok(set)
}

fn mean(
    set: &ProbeSet,
    mut read: impl FnMut(&Query) -> Result<DVec4, Error>,
) -> Result<DVec4, Error> {
    let mut acc = DVec4::ZERO;
    for p in set.as_slice() {
        acc += read(&p.query)?;
    }
    Ok(acc / set.len() as f64)
}

/// Filters `query` anisotropically, in `f32` probes (see the [module docs](self)).
///
/// Errors: those of [`probes`].
pub fn sample(
    chain: &MipChain,
    query: &FootprintQuery,
    options: &AnisotropicOptions,
) -> Result<Color, Error> {
    let set = probes(chain, query, options)?;
    if set.len() == 1 {
        return filter::sample(chain, Filter::Trilinear, &set.as_slice()[0].query);
    }
    mean(&set, |q| {
        filter::sample(chain, Filter::Trilinear, q).map(|c| c.as_dvec4())
    })
    .map(|c| c.as_vec4())
}

/// [`sample`] with every probe read by [`filter::sample_f64`]: the gold reference.
pub fn sample_f64(
    chain: &MipChain,
    query: &FootprintQuery,
    options: &AnisotropicOptions,
) -> Result<DVec4, Error> {
    let set = probes(chain, query, options)?;
    mean(&set, |q| filter::sample_f64(chain, Filter::Trilinear, q))
}
