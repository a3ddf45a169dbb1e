//! A render checked for its rasterization apart from its sampling.
//!
//! A GPU render mixes two things: which face, barycentrics and level of detail its rasterizer
//! gives each pixel, and how its shader filters that query. The suite's image diff compares
//! the sum with the suite's own rasterizer, so a device that rasterizes a little differently
//! (another fill rule tie, other interpolation roundings) fails it without any sampling fault.
//! A backend that can report the queries its fragments filtered
//! ([`crate::backends::RenderBackend::render_queries`]) gets two checks instead:
//! - **sampling**: those queries through the CPU exact filter ([`meshcolors::filter::sample`])
//!   must give the rendered colors bit for bit, as tight as compute sampling;
//! - **rasterization**: those queries against the suite rasterizer's, per pixel: coverage,
//!   face, and the largest barycentric and lod differences where the face agrees, held to
//!   [`RasterSplit::within_bounds`]: another face or coverage only within a pixel of an edge
//!   (fill-rule ties and snapping), and a barycentric shift of at most [`SHIFT_BOUND_PX`].
//!
//! # The shift bound
//! A rasterizer snaps vertices to `2^-b` pixel (`subPixelPrecisionBits`, at least 4 in
//! Vulkan, `GL_SUBPIXEL_BITS` at least 4 in GL), moving each by at most `2^-(b+1)` per axis,
//! `|delta| <= 2^-(b+1) sqrt 2`. Barycentrics are affine in screen space with weights summing
//! to 1, so moving the vertices by at most `|delta|` moves every `b_k` at a pixel by at most
//! `|grad b_k| |delta|`; with `|grad b_k| <= 2 sqrt 2 g` (`g` the largest per-pixel change of
//! `b1` or `b2` in x or y, `b0 = 1 - b1 - b2`), the difference is at most `2^(1-b) g`: a
//! shift of `2^(1-b)` pixels. At the API's minimum `b = 4`: [`SHIFT_BOUND_PX`] = 1/8 pixel,
//! for any conformant device (a device's own `b` is tighter: measured 0.052 pixel on
//! SwiftShader, which reports 4; 5e-4 on lavapipe, which reports 8). The lod follows the
//! barycentric derivatives and is reported, not bounded: the sampling check already holds the
//! colors to the filter of the GPU's own lod.

use glam::Vec4;
use meshcolors::{Error, Filter, Query};
use serde::Serialize;

use crate::Scene;

/// The largest barycentric shift, in pixels, two conformant rasterizers may disagree by
/// ([module docs](self)): `2^(1-4)`.
pub const SHIFT_BOUND_PX: f64 = 0.125;

/// What the split found for one render.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RasterSplit {
    /// Pixels where the GPU drew a face.
    pub drawn: usize,
    /// Drawn pixels whose color is not the CPU filter of the GPU's own query, bit for bit.
    pub sampling_differing: usize,
    /// Pixels covered by one rasterizer and not the other.
    pub coverage_differs: usize,
    /// Of those, the ones not within a pixel of an edge of the suite's image.
    pub coverage_differs_off_edges: usize,
    /// Pixels both cover, with another face.
    pub face_differs: usize,
    /// Of those, the ones not within a pixel of an edge of the suite's image
    /// ([`crate::raster::GBuffer::edge_mask`]).
    pub face_differs_off_edges: usize,
    /// The largest barycentric difference where both show the same face.
    pub max_bary_diff: f64,
    /// The largest lod difference where both show the same face (finite lods).
    pub max_lod_diff: f64,
    /// The largest barycentric difference in pixels: `|delta b|` over the suite rasterizer's
    /// barycentric change per pixel (`max(|db/dx|, |db/dy|)`) at that pixel, so how far, in
    /// pixels, the GPU's sample point or attribute plane sits from the suite's.
    pub max_shift_px: f64,
}

impl RasterSplit {
    /// Whether the rasterization differs from the suite's only as conformant rasterizers may:
    /// coverage and face only within a pixel of an edge, barycentrics by at most
    /// [`SHIFT_BOUND_PX`].
    pub fn within_bounds(&self) -> bool {
        self.coverage_differs_off_edges == 0
            && self.face_differs_off_edges == 0
            && self.max_shift_px <= SHIFT_BOUND_PX
    }

    /// One line for reports.
    pub fn describe(&self) -> String {
        format!(
            "sampling: {} of {} drawn pixels differ from the CPU filter of the GPU's own \
             queries; rasterization: {} pixels covered differently, {} with another face ({} \
             off edges), max barycentric difference {:.2e} ({:.2e} pixels), max lod difference \
             {:.2e}",
            self.sampling_differing,
            self.drawn,
            self.coverage_differs,
            self.face_differs,
            self.face_differs_off_edges,
            self.max_bary_diff,
            self.max_shift_px,
            self.max_lod_diff
        )
    }
}

/// Splits a render of `scene` with `filter` whose pixels are `image` and whose fragments
/// filtered `queries` (both row-major, the scene's image size).
///
/// Errors: [`Error::LengthMismatch`] for images of another size; a query the core refuses
/// (a face out of range) is [`Error::FaceOutOfRange`] or [`Error::InvalidQuery`].
pub fn split(
    scene: &Scene,
    filter: Filter,
    queries: &[Option<Query>],
    image: &[Vec4],
) -> Result<RasterSplit, Error> {
    let n = scene.gbuffer.len();
    for (what, len) in [
        ("render queries", queries.len()),
        ("render image", image.len()),
    ] {
        if len != n {
            return Err(Error::LengthMismatch {
                what,
                expected: n,
                actual: len,
            });
        }
    }
    let edges = scene.gbuffer.edge_mask();
    let mut cpu: Vec<Option<Query>> = vec![None; n];
    for (q, &p) in scene.queries.iter().zip(&scene.query_pixels) {
        cpu[p as usize] = Some(*q);
    }
    let mut s = RasterSplit {
        drawn: 0,
        sampling_differing: 0,
        coverage_differs: 0,
        coverage_differs_off_edges: 0,
        face_differs: 0,
        face_differs_off_edges: 0,
        max_bary_diff: 0.0,
        max_lod_diff: 0.0,
        max_shift_px: 0.0,
    };
    for (k, (gpu, cpu)) in queries.iter().zip(&cpu).enumerate() {
        if let Some(q) = gpu {
            s.drawn += 1;
            let want = meshcolors::filter::sample(&scene.chain, filter, q)?;
            if want.to_array().map(f32::to_bits) != image[k].to_array().map(f32::to_bits) {
                s.sampling_differing += 1;
            }
        }
        match (gpu, cpu) {
            (Some(g), Some(c)) if g.face == c.face => {
                let d = g
                    .bary
                    .iter()
                    .zip(&c.bary)
                    .map(|(a, b)| f64::from((a - b).abs()))
                    .fold(0.0, f64::max);
                s.max_bary_diff = s.max_bary_diff.max(d);
                if let Some(f) = &scene.gbuffer.pixels[k] {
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
                if g.lod.is_finite() && c.lod.is_finite() {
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
