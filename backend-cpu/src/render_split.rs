//! A GPU render checked for its rasterization apart from its sampling.
//!
//! A GPU render mixes two things: which face, sample point and level of detail its rasterizer
//! gives each pixel, and how its shader filters there. An image diff against this crate's
//! rasterizer ([`crate::raster`]) compares the sum, so a device that rasterizes a little
//! differently (another fill-rule tie, other interpolation roundings, fewer sub-pixel bits)
//! fails it without any sampling fault. A renderer that reports what its fragments filtered
//! (the exact path's barycentric [`Query`]s, the hardware path's [`CoordQuery`]s) gets two
//! checks instead, which [`split`] makes:
//! - **sampling**: each drawn pixel's color against the CPU reference of the GPU's *own*
//!   query, bit for bit (the caller says which reference: the exact filter, or the
//!   texture-unit model of the device);
//! - **rasterization**: those sample points against this crate's rasterizer's, per pixel:
//!   coverage and face, which may differ only within a pixel of an edge (fill-rule ties and
//!   snapping), the barycentric shift, at most [`SHIFT_BOUND_PX`], and the lod, at most
//!   [`lod_bound`] apart.
//!
//! # The shift bound
//! A rasterizer snaps vertices to `2^-b` pixel (`subPixelPrecisionBits`, at least 4 in
//! Vulkan, `GL_SUBPIXEL_BITS` at least 4 in GL), moving each by at most `2^-(b+1)` per axis,
//! `|delta| <= 2^-(b+1) sqrt 2`. Barycentrics are affine in screen space with weights summing
//! to 1, so moving the vertices by at most `|delta|` moves every `b_k` at a pixel by at most
//! `|grad b_k| |delta|`; with `|grad b_k| <= 2 sqrt 2 g` (`g` the largest per-pixel change of
//! `b1` or `b2` in x or y, `b0 = 1 - b1 - b2`), the difference is at most `2^(1-b) g`: a
//! shift of `2^(1-b)` pixels ([`shift_bound_px`]). At the API's minimum `b = 4`:
//! [`SHIFT_BOUND_PX`] = 1/8 pixel, for any conformant device; a device that reports its `b`
//! (Vulkan) is held to its own, [`Split::with_subpixel_bits`] (measured 0.052 pixel on
//! SwiftShader, which reports 4: bound 1/8; 8e-4 on lavapipe, which reports 8: bound 1/128).
//!
//! # The lod bound
//! Both rasterizers take the lod from the 2x2-quad differences of their barycentrics. Snapping
//! moves a point *inside* a triangle by at most `|delta|` (a convex combination of the vertex
//! moves), so where all four pixels of the quad lie inside the pixel's triangle (in our
//! rasterization: the same [`crate::raster::Fragment::primitive`]), each component of the GPU's
//! barycentrics is within `s = shift g` of ours at both pixels of a difference, each component
//! of the difference within `2 s`, the 2-vector within `2 sqrt 2 s`, and the vector itself is at
//! least `g` long (its largest component), so its length changes by a factor in
//! `[1 - 2 sqrt 2 shift, 1 + ...]`: the lod (its `log2`) by at most
//! `-log2(1 - 2 sqrt 2 shift)` ([`lod_bound_for`]; 0.630 at [`SHIFT_BOUND_PX`], 0.032 at 8
//! sub-pixel bits). It catches a wrong level (a whole level off is 1.0). A quad that reaches
//! outside its triangle extrapolates the plane there, where snapping moves points by more, and
//! without bound for a triangle of a pixel or less (a finely subdivided render mesh: measured 3.4
//! levels on SwiftShader): its lod is not compared ([`Split::lod_compared`] counts those that
//! are), and its colors are still held to the filter of the GPU's own lod by the sampling check.

use meshcolors::{Color, CoordQuery, Error, Filter, MipChain, Query, TextureLayout};

use crate::TextureUnitSampler;
use crate::raster::GBuffer;

/// The largest barycentric shift, in pixels, two conformant rasterizers may disagree by
/// ([module docs](self)): `2^(1-4)`, at the APIs' minimum of 4 sub-pixel bits.
pub const SHIFT_BOUND_PX: f64 = 0.125;

/// The shift bound of a device that snaps vertices to `subpixel_bits` bits (Vulkan's
/// `subPixelPrecisionBits`): `2^(1-b)` pixels ([module docs](self)); `b` below 4 (no conformant
/// device) is taken as 4.
pub fn shift_bound_px(subpixel_bits: u32) -> f64 {
    2f64.powi(1 - subpixel_bits.clamp(4, 30) as i32)
}

/// The largest lod difference a shift bound `shift_px` allows ([module docs](self)):
/// `-log2(1 - 2 sqrt 2 shift_px)`.
pub fn lod_bound_for(shift_px: f64) -> f64 {
    -(1.0 - 2.0 * core::f64::consts::SQRT_2 * shift_px).log2()
}

/// [`lod_bound_for`] at [`SHIFT_BOUND_PX`]: 0.630.
pub fn lod_bound() -> f64 {
    lod_bound_for(SHIFT_BOUND_PX)
}

/// Where a GPU fragment sampled: its face, its barycentrics on that face (`f64`, so that a
/// hardware fragment's 4D coordinate maps back without another rounding) and its lod.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderedPoint {
    /// The face.
    pub face: u32,
    /// Barycentrics on the face's `(v0, v1, v2)`.
    pub bary: [f64; 3],
    /// The lod the fragment filtered with.
    pub lod: f32,
}

impl From<&Query> for RenderedPoint {
    fn from(q: &Query) -> Self {
        RenderedPoint {
            face: q.face,
            bary: q.bary.map(f64::from),
            lod: q.lod,
        }
    }
}

impl RenderedPoint {
    /// A hardware fragment's point: its 4D coordinate mapped back to barycentrics by
    /// `layout` ([`TextureLayout::coord_bary`]). Errors: [`Error::FaceOutOfRange`].
    pub fn of_coord(layout: &TextureLayout, q: &CoordQuery) -> Result<Self, Error> {
        Ok(RenderedPoint {
            face: q.face,
            bary: layout.coord_bary(q.face, q.coord)?,
            lod: q.lod,
        })
    }
}

/// What [`split`] found for one render.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Split {
    /// Pixels where the GPU drew a face.
    pub drawn: usize,
    /// Drawn pixels whose color is not the reference of the GPU's own query, bit for bit.
    pub sampling_differing: usize,
    /// Pixels covered by one rasterizer and not the other.
    pub coverage_differs: usize,
    /// Of those, the ones not within a pixel of an edge of our image
    /// ([`GBuffer::edge_mask`]).
    pub coverage_differs_off_edges: usize,
    /// Pixels both cover, with another face.
    pub face_differs: usize,
    /// Of those, the ones not within a pixel of an edge of our image.
    pub face_differs_off_edges: usize,
    /// The largest barycentric difference where both show the same face.
    pub max_bary_diff: f64,
    /// The largest lod difference where both show the same face, over the pixels whose 2x2 quad
    /// lies inside the pixel's triangle in our rasterization (finite lods; see the
    /// [module docs](self)).
    pub max_lod_diff: f64,
    /// Pixels whose lods were compared.
    pub lod_compared: usize,
    /// The largest barycentric difference in pixels: `|delta b|` over our barycentric change
    /// per pixel (`max(|db/dx|, |db/dy|)`) at that pixel, so how far, in pixels, the GPU's
    /// sample point or attribute plane sits from ours.
    pub max_shift_px: f64,
    /// The shift bound the rasterization is held to: [`SHIFT_BOUND_PX`] for any conformant
    /// device, or the device's own ([`Split::with_subpixel_bits`]).
    pub shift_bound_px: f64,
}

impl Split {
    /// Holds the rasterization to the bound of a device that reports `bits` of sub-pixel
    /// precision ([`shift_bound_px`]) instead of the APIs' minimum.
    pub fn with_subpixel_bits(mut self, bits: u32) -> Self {
        self.shift_bound_px = shift_bound_px(bits);
        self
    }

    /// Whether the rasterization differs from ours only as conformant rasterizers may:
    /// coverage and face only within a pixel of an edge, barycentrics by at most
    /// [`Split::shift_bound_px`], lods by at most [`lod_bound_for`] of it.
    pub fn rasterization_within_bounds(&self) -> bool {
        self.coverage_differs_off_edges == 0
            && self.face_differs_off_edges == 0
            && self.max_shift_px <= self.shift_bound_px
            && self.max_lod_diff <= lod_bound_for(self.shift_bound_px)
    }

    /// Both checks: every drawn pixel the reference of its own query, and the rasterization
    /// within bounds.
    pub fn passes(&self) -> bool {
        self.sampling_differing == 0 && self.rasterization_within_bounds()
    }

    /// One line for reports.
    pub fn describe(&self) -> String {
        format!(
            "sampling: {} of {} drawn pixels differ from the reference of the GPU's own \
             queries; rasterization: {} pixels covered differently, {} with another face ({} \
             off edges), max barycentric difference {:.2e} ({:.2e} pixels, bound {}), max lod \
             difference {:.2e} (bound {:.3}, {} pixels inside their quads' triangle)",
            self.sampling_differing,
            self.drawn,
            self.coverage_differs,
            self.face_differs,
            self.face_differs_off_edges,
            self.max_bary_diff,
            self.max_shift_px,
            self.shift_bound_px,
            self.max_lod_diff,
            lod_bound_for(self.shift_bound_px),
            self.lod_compared
        )
    }
}

/// Splits a render whose fragments sampled at `points` (row-major, `None` where the GPU drew
/// nothing) against our rasterization `ours` of the same mesh and camera, with `chain` for the
/// lods ([`GBuffer::queries`]). `same_bits(k)` says whether drawn pixel `k`'s color is the
/// reference of `points[k]` bit for bit.
///
/// Errors: [`Error::LengthMismatch`] for `points` of another size than `ours`; those of
/// [`GBuffer::queries`] and of `same_bits`.
pub fn split(
    ours: &GBuffer,
    chain: &MipChain,
    points: &[Option<RenderedPoint>],
    mut same_bits: impl FnMut(usize) -> Result<bool, Error>,
) -> Result<Split, Error> {
    let n = ours.len();
    if points.len() != n {
        return Err(Error::LengthMismatch {
            what: "render queries",
            expected: n,
            actual: points.len(),
        });
    }
    let edges = ours.edge_mask();
    let (queries, pixels) = ours.queries(chain)?;
    let mut cpu: Vec<Option<Query>> = vec![None; n];
    for (q, &p) in queries.iter().zip(&pixels) {
        cpu[p as usize] = Some(*q);
    }
    let mut s = Split {
        drawn: 0,
        sampling_differing: 0,
        coverage_differs: 0,
        coverage_differs_off_edges: 0,
        face_differs: 0,
        face_differs_off_edges: 0,
        max_bary_diff: 0.0,
        max_lod_diff: 0.0,
        lod_compared: 0,
        max_shift_px: 0.0,
        shift_bound_px: SHIFT_BOUND_PX,
    };
    for (k, (gpu, cpu)) in points.iter().zip(&cpu).enumerate() {
        if gpu.is_some() {
            s.drawn += 1;
            if !same_bits(k)? {
                s.sampling_differing += 1;
            }
        }
        match (gpu, cpu) {
            (Some(g), Some(c)) if g.face == c.face => {
                let d = g
                    .bary
                    .iter()
                    .zip(&c.bary)
                    .map(|(a, &b)| (a - f64::from(b)).abs())
                    .fold(0.0, f64::max);
                s.max_bary_diff = s.max_bary_diff.max(d);
                if let Some(f) = &ours.pixels[k] {
                    let per_px = f
                        .db_dx
                        .iter()
                        .chain(&f.db_dy)
                        .map(|x| f64::from(x.abs()))
                        .fold(0.0, f64::max);
                    if per_px > 0.0 {
                        s.max_shift_px = s.max_shift_px.max(d / per_px);
                    }
                }
                if g.lod.is_finite() && c.lod.is_finite() && quad_inside(ours, k) {
                    s.lod_compared += 1;
                    s.max_lod_diff = s.max_lod_diff.max(f64::from((g.lod - c.lod).abs()));
                }
            }
            (Some(_), Some(_)) => {
                s.face_differs += 1;
                s.face_differs_off_edges += usize::from(!edges[k]);
            }
            (None, None) => {}
            _ => {
                s.coverage_differs += 1;
                s.coverage_differs_off_edges += usize::from(!edges[k]);
            }
        }
    }
    Ok(s)
}

/// Whether the four pixels of pixel `k`'s 2x2 quad are all drawn with `k`'s triangle in `ours`.
fn quad_inside(ours: &GBuffer, k: usize) -> bool {
    let w = ours.width as usize;
    let (x, y) = (k % w, k / w);
    let Some(p) = ours.pixels[k].map(|f| f.primitive) else {
        return false;
    };
    let (x0, y0) = (x & !1, y & !1);
    [(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)]
        .iter()
        .all(|&(qx, qy)| {
            qx < w
                && (qy as u32) < ours.height
                && ours.pixels[qy * w + qx].is_some_and(|f| f.primitive == p)
        })
}

fn check_image(ours: &GBuffer, image: &[Color]) -> Result<(), Error> {
    if image.len() != ours.len() {
        return Err(Error::LengthMismatch {
            what: "render image",
            expected: ours.len(),
            actual: image.len(),
        });
    }
    Ok(())
}

fn same_bits(a: Color, b: Color) -> bool {
    a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
}

/// [`split`] of an exact-path render with `filter` whose pixels are `image` and whose
/// fragments filtered `queries` (both row-major, `ours`'s size): the colors held to the CPU
/// exact filter ([`meshcolors::filter::sample`]) of those queries.
///
/// Errors: [`Error::LengthMismatch`] for another size; a query the core refuses (a face out
/// of range) is [`Error::FaceOutOfRange`] or [`Error::InvalidQuery`].
pub fn split_exact(
    ours: &GBuffer,
    chain: &MipChain,
    filter: Filter,
    queries: &[Option<Query>],
    image: &[Color],
) -> Result<Split, Error> {
    check_image(ours, image)?;
    let points: Vec<Option<RenderedPoint>> =
        queries.iter().map(|q| q.as_ref().map(Into::into)).collect();
    split(ours, chain, &points, |k| {
        // `split` asks only for drawn pixels, which have a query.
        let Some(q) = &queries[k] else {
            return Ok(false);
        };
        Ok(same_bits(
            meshcolors::filter::sample(chain, filter, q)?,
            image[k],
        ))
    })
}

/// [`split`] of a hardware-path render whose fragments filtered `coords`: the colors held to
/// `model` (the texture-unit model of the device's layout and rule) filtering those
/// coordinates ([`TextureUnitSampler::sample_coords`]); the points are the coordinates mapped
/// back to barycentrics by the model's layout, which must be the render's.
///
/// Errors: as [`split_exact`]; a coordinate the model refuses is [`Error::InvalidQuery`].
pub fn split_hardware(
    ours: &GBuffer,
    chain: &MipChain,
    model: &TextureUnitSampler,
    filter: Filter,
    coords: &[Option<CoordQuery>],
    image: &[Color],
) -> Result<Split, Error> {
    check_image(ours, image)?;
    let points = coords
        .iter()
        .map(|c| {
            c.as_ref()
                .map(|c| RenderedPoint::of_coord(model.layout(), c))
                .transpose()
        })
        .collect::<Result<Vec<_>, Error>>()?;
    split(ours, chain, &points, |k| {
        let Some(c) = coords[k] else {
            return Ok(false);
        };
        let mut out = [Color::ZERO];
        model.sample_coords(filter, &[c], &mut out)?;
        Ok(same_bits(out[0], image[k]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lod_bound_is_the_formula() {
        let b = lod_bound();
        assert!((b - 0.6295).abs() < 1e-3, "{b}");
        // A whole level off is caught.
        assert!(b < 1.0);
        assert_eq!(shift_bound_px(4), SHIFT_BOUND_PX);
        assert_eq!(shift_bound_px(8), 1.0 / 128.0);
        assert_eq!(shift_bound_px(0), SHIFT_BOUND_PX);
        assert!((lod_bound_for(shift_bound_px(8)) - 0.0323).abs() < 1e-3);
    }
}
