//! Hardware anisotropic filtering in the texture-unit model, and the seed's proposed change
//! (probes kept inside the shaded triangle), so that both can be measured against the exact
//! anisotropic path ([`meshcolors::anisotropic`]).
//!
//! # Rule
//! The reference scheme of the Vulkan specification ("Texel Anisotropic Filtering", the same
//! as OpenGL 4.6 and `EXT_texture_filter_anisotropic`), in `f32`, on the seed's layout. With
//! `du`, `dv` the texel-space derivatives of the face's finest level (`R` times the
//! barycentric derivatives mapped by the face's block steps, [`FaceFrame::axis_i`] and
//! [`FaceFrame::axis_j`]; for [`meshcolors::Packing::Block`] and
//! [`meshcolors::Packing::Paired`] these are `R (db/dx)` up to signs and a swap):
//! - `Px = |du|`, `Py = |dv|`, `Pmax = max`, `Pmin = min`;
//! - `N = min(ceil(Pmax / Pmin), max_anisotropy)` probes (`max_anisotropy` when `Pmin = 0`,
//!   1 when `Pmax = 0`);
//! - level of detail `lambda' = log2(Pmax / N)`, formed as
//!   [`meshcolors::filter::lod_from_footprint`]` - log2(N)`, so that one probe gives exactly
//!   the level the trilinear path reads; the levels and blend follow
//!   [`select_levels`] with [`Filter::Trilinear`];
//! - probe `i = 1..=N` at the pixel's point plus `(i / (N + 1) - 1/2)` times the major
//!   derivative (`db/dx` when `Px > Py`, else `db/dy`), each probe a trilinear lookup of the
//!   model at `lambda'` ([`TrilinearMode`] as configured), all weighted `1/N`: the finished
//!   probe values summed in `f32` in probe order and divided by `N`, per level for
//!   [`TrilinearMode::TwoLookups`] (a shader's two `textureSampleGrad` calls on single-level
//!   views, then its `f32` lerp), per probe for [`TrilinearMode::SingleLookup`].
//!
//! The specification leaves the scheme to the implementation; the accumulation order and
//! precision here are the model's choice, not a device's. In particular lavapipe (Mesa 22.3,
//! `lp_build_sample_aniso`) filters an elliptical footprint taken from the coordinates'
//! differences across the pixel quad with Gaussian weights, not this scheme, so a GPU
//! anisotropic path on lavapipe is not expected to match this model bit for bit.
//!
//! # Probe positions ([`ProbePlacement`])
//! A probe is placed by its barycentrics `b + delta (d0, d1, d2)` (`d0 = -(d1 + d2)`) and read
//! at their texel coordinate, the same affine map a GPU applies to `u + delta du`:
//! - [`ProbePlacement::Extrapolated`], today's hardware: a probe past the face's edge keeps
//!   its extrapolated barycentrics, so its texel coordinate leaves the face's triangle in the
//!   layout and reads what lies there: the correction texels beyond the diagonal, the
//!   partner face or the gap of a paired rectangle, a neighbouring block, or the image's edge.
//!   This is the seed's "anisotropic filtering across seams can produce incorrect results".
//! - [`ProbePlacement::ClampedToTriangle`], the seed's proposed change ("avoid barycentric
//!   extrapolation ... only sample the part of the texture that corresponds to the shaded
//!   triangle"): a probe's barycentrics are clamped as every query's are
//!   ([`meshcolors::filter::clamp_weights`]: negative weights to 0, then renormalised), which
//!   puts a probe that left through one edge onto that edge, seen from the opposite vertex.
//!   The weights stay `1/N`.
//! - [`ProbePlacement::DiscardOutside`], the proposed change read the other way: a probe with
//!   a negative weight is dropped and the `M` probes left are weighted `1/M` (when none is
//!   left, the pixel's own point is read, as trilinear reads it).
//!
//! Neither form of the proposed change reads the footprint's part beyond the edge: that part
//! of the surface lies in another face, elsewhere in the layout, which only a walk through
//! the topology reaches (the exact path). They trade the plain hardware's wrong texels for
//! missing ones; the error table (`backend-cpu/tests/anisotropic.rs`) measures both.
//!
//! A probe whose barycentrics are all non-negative is read through
//! [`TextureLayout::texel_coord_unchecked`](meshcolors::TextureLayout::texel_coord_unchecked)
//! under every placement, so they differ only where a probe leaves the face, and a
//! footprint of one probe is bit-equal to the model's trilinear path at `lambda'` (tested).
//!
//! # Measured
//! `backend-cpu/tests/anisotropic.rs` renders grazing planes (every pixel counted is seen at
//! 80 degrees or more from the normal; unit faces at `R = 16`, `max_anisotropy` 16) and
//! compares each path with the exact path's `f64` gold. Away from face edges anisotropic
//! hardware is within 0.005 RMS of the exact path (trilinear: 0.12). Near edges (about half
//! the pixels: some probe leaves the face) plain hardware is 0.08 RMS off on a square grid,
//! and the proposed change does not remove that: clamped 0.08, discarding 0.11; on an
//! equilateral grid 0.076, 0.059 and 0.10. The exact kernel itself, clamped to the pixel's
//! face, is as far off (0.086 and 0.058): the error near edges is the part of the footprint
//! that lies in the neighbouring faces, which no placement inside the shaded triangle reads.
//! Cost: about 10.6 probes per pixel, 7.7 times trilinear's bilinear lookups.
//!
//! # Input rules
//! As [`meshcolors::anisotropic`]: NaN derivatives are [`Error::InvalidQuery`]; a footprint
//! whose squared texel length overflows `f32` (a derivative above about `1.8e19`, or
//! infinite) is one probe at `lod = +inf`.

use meshcolors::anisotropic::FootprintQuery;
use meshcolors::filter::{LevelBlend, select_levels};
use meshcolors::layout::FaceFrame;
use meshcolors::{Color, Error, Filter, Query, math};

use super::{Raw, TextureUnitSampler, TrilinearMode};

/// Where the probes of a footprint that crosses the face's edge are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProbePlacement {
    /// Today's hardware: wherever the extrapolated barycentrics fall in the layout.
    Extrapolated,
    /// The seed's proposed change, one way: clamped to the shaded triangle in barycentric
    /// space.
    ClampedToTriangle,
    /// The seed's proposed change, the other way: probes outside the shaded triangle dropped,
    /// the rest weighted equally.
    DiscardOutside,
}

impl ProbePlacement {
    /// All placements.
    pub const ALL: [ProbePlacement; 3] = [
        ProbePlacement::Extrapolated,
        ProbePlacement::ClampedToTriangle,
        ProbePlacement::DiscardOutside,
    ];

    /// `"extrapolated"`, `"clamped-to-triangle"` or `"discard-outside"`.
    pub const fn name(self) -> &'static str {
        match self {
            ProbePlacement::Extrapolated => "extrapolated",
            ProbePlacement::ClampedToTriangle => "clamped-to-triangle",
            ProbePlacement::DiscardOutside => "discard-outside",
        }
    }
}

/// The sampler state of hardware anisotropic filtering: the clamp and the probe placement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HardwareAnisotropy {
    max_anisotropy: u32,
    placement: ProbePlacement,
}

impl HardwareAnisotropy {
    /// The largest clamp accepted, as [`meshcolors::anisotropic::MAX_PROBES`].
    pub const MAX: u32 = meshcolors::anisotropic::MAX_PROBES as u32;

    /// `maxAnisotropy` of `max_anisotropy` (1 to [`HardwareAnisotropy::MAX`]; GPUs offer up
    /// to 16) with probes placed by `placement`.
    ///
    /// Errors: [`Error::Unsupported`] for a clamp of 0 or above the maximum.
    pub fn new(max_anisotropy: u32, placement: ProbePlacement) -> Result<Self, Error> {
        if max_anisotropy == 0 || max_anisotropy > Self::MAX {
            return Err(Error::Unsupported(format!(
                "max anisotropy {max_anisotropy} (1 to {})",
                Self::MAX
            )));
        }
        Ok(HardwareAnisotropy {
            max_anisotropy,
            placement,
        })
    }

    /// The clamp.
    #[inline]
    pub fn max_anisotropy(&self) -> u32 {
        self.max_anisotropy
    }

    /// The placement.
    #[inline]
    pub fn placement(&self) -> ProbePlacement {
        self.placement
    }
}

/// What the rule makes of one footprint: see the [module docs](self), "Rule".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardwareProbes {
    /// The probe count `N`.
    pub count: u32,
    /// The level of detail `lambda'` every probe is read at.
    pub lod: f32,
    /// The major derivative, `(d b1, d b2)` per pixel.
    pub major: [f32; 2],
}

/// The rule of the [module docs](self) for a footprint on a face with frame `f`, finest
/// level `level`: derivatives not NaN (an infinite one gives one probe at `lod = +inf`).
pub fn hardware_probes(
    f: &FaceFrame,
    level: u8,
    db_dx: [f32; 2],
    db_dy: [f32; 2],
    max_anisotropy: u32,
) -> HardwareProbes {
    let texel = |d: [f32; 2]| {
        core::array::from_fn::<f32, 2, _>(|n| d[0] * f.axis_i[n] + d[1] * f.axis_j[n])
    };
    let one = HardwareProbes {
        count: 1,
        lod: f32::INFINITY,
        major: db_dx,
    };
    if [db_dx, db_dy].iter().flatten().any(|d| d.is_infinite()) {
        return one;
    }
    let (du, dv) = (texel(db_dx), texel(db_dy));
    let lx = du[0] * du[0] + du[1] * du[1];
    let ly = dv[0] * dv[0] + dv[1] * dv[1];
    if lx.max(ly).is_infinite() {
        return one;
    }
    let (px, py) = (math::sqrt(lx), math::sqrt(ly));
    let (pmax, pmin) = (px.max(py), px.min(py));
    let max = max_anisotropy as f32;
    let n = if pmax == 0.0 {
        1.0
    } else if pmin == 0.0 {
        max
    } else {
        // `ceil` is exact: std's is the same bits everywhere.
        (pmax / pmin).ceil().min(max)
    };
    // `lod_from_footprint`'s expression on the texel lengths: for blocks and pairs (unit axis
    // steps) `lx` and `ly` are its very sums, so one probe reads its level bit for bit.
    let lod = 0.5 * math::log2(lx.max(ly)) + f32::from(level);
    HardwareProbes {
        count: n as u32,
        lod: lod - math::log2(n),
        major: if px > py { db_dx } else { db_dy },
    }
}

impl TextureUnitSampler {
    /// Filters each footprint of `queries` with hardware anisotropic filtering under `aniso`
    /// (see the [module docs](self)), into `out`.
    ///
    /// Errors: [`Error::OutputLength`]; for the first bad query, [`Error::InvalidQuery`] with
    /// its index (face out of range, barycentrics as [`Query::validate`] refuses them, NaN
    /// derivatives). Nothing is written on error.
    pub fn sample_anisotropic(
        &self,
        queries: &[FootprintQuery],
        aniso: &HardwareAnisotropy,
        out: &mut [Color],
    ) -> Result<(), Error> {
        if queries.len() != out.len() {
            return Err(Error::OutputLength {
                expected: queries.len(),
                actual: out.len(),
            });
        }
        for (index, q) in queries.iter().enumerate() {
            Query::new(q.face, q.bary, 0.0).validate(index, &self.topo)?;
            let d = [q.db_dx[0], q.db_dx[1], q.db_dy[0], q.db_dy[1]];
            if d.iter().any(|v| v.is_nan()) {
                return Err(Error::InvalidQuery {
                    index,
                    reason: "footprint derivatives are NaN",
                });
            }
        }
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = self.anisotropic_one(q, aniso);
        }
        Ok(())
    }

    /// The probes the rule takes for one footprint (validated as
    /// [`TextureUnitSampler::sample_anisotropic`] does): for counting cost.
    pub fn anisotropic_probes(
        &self,
        q: &FootprintQuery,
        aniso: &HardwareAnisotropy,
    ) -> Result<HardwareProbes, Error> {
        let f = self.layout.frame(q.face)?;
        if [q.db_dx, q.db_dy].iter().flatten().any(|v| v.is_nan()) {
            return Err(Error::InvalidQuery {
                index: 0,
                reason: "footprint derivatives are NaN",
            });
        }
        Ok(hardware_probes(
            f,
            f.max_level as u8,
            q.db_dx,
            q.db_dy,
            aniso.max_anisotropy,
        ))
    }

    /// The probe's raw bilinear value at `level`.
    fn probe_lookup(&self, f: &FaceFrame, b: [f32; 3], level: u8, clamp: bool) -> Raw {
        let t = if clamp || b.iter().all(|&w| w >= 0.0) {
            self.layout.texel_coord_unchecked(f, b, level)
        } else {
            // `texel_coord_unchecked` without its clamps: the extrapolated coordinate.
            let mut t = self.layout.texel_coord_unchecked(f, [1.0, 0.0, 0.0], level);
            let r = (1u32 << t.level) as f32;
            let s = b[0] + b[1] + b[2];
            let (x, y) = (r * b[1] / s, r * b[2] / s);
            let off = self.layout.level_offset(t.level).unwrap_or([0, 0]);
            t.uv = core::array::from_fn(|n| {
                let base = (r * f.u0[n] + f.delta[n]) + off[n] as f32;
                (base + x * f.axis_i[n]) + y * f.axis_j[n]
            });
            t
        };
        self.bilinear(self.image(&t), t.uv)
    }

    /// The barycentrics of the probes `anisotropic_one` reads for `q` under `aniso`, into
    /// `out`; their number. See the [module docs](self), "Probe positions".
    fn probe_barys(
        q: &FootprintQuery,
        rule: &HardwareProbes,
        placement: ProbePlacement,
        out: &mut [[f32; 3]; HardwareAnisotropy::MAX as usize],
    ) -> usize {
        let n = rule.count;
        if n == 1 {
            out[0] = q.bary;
            return 1;
        }
        let [m1, m2] = rule.major;
        let d = [-(m1 + m2), m1, m2];
        let mut kept = 0;
        for i in 1..=n {
            let delta = i as f32 / (n + 1) as f32 - 0.5;
            let b: [f32; 3] = core::array::from_fn(|c| q.bary[c] + delta * d[c]);
            if placement == ProbePlacement::DiscardOutside && b.iter().any(|&w| w < 0.0) {
                continue;
            }
            out[kept] = b;
            kept += 1;
        }
        if kept == 0 {
            // Every probe left the face: the pixel's own point, as trilinear reads it.
            out[0] = q.bary;
            kept = 1;
        }
        kept
    }

    fn anisotropic_one(&self, q: &FootprintQuery, aniso: &HardwareAnisotropy) -> Color {
        let f = &self.layout.frames()[q.face as usize];
        let rule = hardware_probes(f, f.max_level as u8, q.db_dx, q.db_dy, aniso.max_anisotropy);
        let blend = select_levels(Filter::Trilinear, f.max_level as u8, rule.lod);
        let clamp = aniso.placement != ProbePlacement::Extrapolated;
        let mut barys = [[0.0f32; 3]; HardwareAnisotropy::MAX as usize];
        let n = Self::probe_barys(q, &rule, aniso.placement, &mut barys);
        let barys = &barys[..n];
        let w = self.config.weights;
        // The finished probe values summed in f32 in probe order, divided by their number.
        let mean = |value: &mut dyn FnMut([f32; 3]) -> [f32; 4]| -> [f32; 4] {
            let mut acc = value(barys[0]);
            for &b in &barys[1..] {
                let v = value(b);
                for c in 0..4 {
                    acc[c] += v[c];
                }
            }
            if n > 1 {
                acc.map(|a| a / n as f32)
            } else {
                acc
            }
        };
        let value = if blend.t == 0.0 {
            mean(&mut |b| self.probe_lookup(f, b, blend.fine, clamp).finish(w))
        } else {
            match self.config.trilinear {
                TrilinearMode::TwoLookups => {
                    let a = mean(&mut |b| self.probe_lookup(f, b, blend.fine, clamp).finish(w));
                    let c = mean(&mut |b| self.probe_lookup(f, b, blend.fine - 1, clamp).finish(w));
                    let t = blend.t;
                    core::array::from_fn(|k| a[k] + (c[k] - a[k]) * t)
                }
                TrilinearMode::SingleLookup => mean(&mut |b| {
                    self.single_lookup(
                        self.probe_lookup(f, b, blend.fine, clamp),
                        self.probe_lookup(f, b, blend.fine - 1, clamp),
                        blend,
                    )
                }),
            }
        };
        self.decode(value)
    }

    /// One lookup of the seed's proposed trilinear hardware, before decoding: as the
    /// [`TrilinearMode::SingleLookup`] branch of the model's trilinear path.
    fn single_lookup(&self, fine: Raw, coarse: Raw, blend: LevelBlend) -> [f32; 4] {
        let w = self.config.weights;
        let m = u32::from(self.config.precision.mipmap_bits);
        let one = 1u64 << m;
        let tq = math::floor(blend.t * one as f32 + 0.5) as u64;
        if tq == 0 {
            return fine.finish(w);
        }
        if tq >= one {
            return coarse.finish(w);
        }
        match (fine, coarse) {
            (Raw::Fixed(a, s), Raw::Fixed(c, _)) => {
                let sum = core::array::from_fn(|n| a[n] * (one - tq) + c[n] * tq);
                Raw::Fixed(sum, s + m).finish(w)
            }
            (a, c) => {
                let (a, c) = (a.finish(w), c.finish(w));
                let t = tq as f32 / one as f32;
                core::array::from_fn(|n| a[n] + (c[n] - a[n]) * t)
            }
        }
    }
}
