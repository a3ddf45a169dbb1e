//! A render checked for its rasterization apart from its sampling.
//!
//! The suite's image diff compares a GPU render with the suite's own rasterizer, so a device
//! that rasterizes a little differently fails it without any sampling fault. A backend that
//! reports what its fragments filtered ([`crate::backends::RenderBackend::render_queries`])
//! gets the two checks of [`meshcolors_cpu::render_split`] instead (the bounds and their
//! derivation are there):
//! - **sampling**: the exact path's queries through the CPU exact filter
//!   ([`meshcolors::filter::sample`]), the hardware path's 4D coordinates through the CPU
//!   texture-unit model calibrated on the device
//!   ([`meshcolors_cpu::TextureUnitSampler::sample_coords`]): the rendered colors bit for bit;
//! - **rasterization**: the GPU's sample points (a hardware fragment's coordinate mapped back
//!   to barycentrics) against the suite rasterizer's, per pixel: coverage and face only within
//!   a pixel of an edge, the barycentric shift within [`SHIFT_BOUND_PX`], the lod within
//!   [`lod_bound`].

use glam::Vec4;
use meshcolors::{CoordQuery, Error, Filter, Query};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_cpu::render_split::{self, Split};
pub use meshcolors_cpu::render_split::{SHIFT_BOUND_PX, lod_bound};
use serde::Serialize;

use crate::Scene;

/// [`RasterSplit::reference`] of an exact-path render.
const EXACT_REFERENCE: &str = "CPU exact filter";

/// What the split found for one render: [`Split`] (its fields, through `Deref`) and what the
/// colors were held to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RasterSplit {
    /// What the colors were held to: `"CPU exact filter"` or the texture-unit model's name.
    pub reference: String,
    /// The split.
    #[serde(flatten)]
    pub split: Split,
}

impl std::ops::Deref for RasterSplit {
    type Target = Split;
    fn deref(&self) -> &Split {
        &self.split
    }
}

impl RasterSplit {
    fn new(reference: String, split: Split) -> Self {
        RasterSplit { reference, split }
    }

    /// Holds the rasterization to the bound of a device with `bits` of sub-pixel precision
    /// ([`Split::with_subpixel_bits`]).
    pub fn with_subpixel_bits(self, bits: u32) -> Self {
        let split = self.split.with_subpixel_bits(bits);
        RasterSplit::new(self.reference, split)
    }

    /// Whether the rasterization differs from the suite's only as conformant rasterizers may
    /// ([`Split::rasterization_within_bounds`]).
    pub fn within_bounds(&self) -> bool {
        self.split.rasterization_within_bounds()
    }

    /// Whether the colors were held to a texture-unit model (a hardware-path render).
    pub fn is_model(&self) -> bool {
        self.reference != EXACT_REFERENCE
    }

    /// One line for reports.
    pub fn describe(&self) -> String {
        format!("{} (reference: {})", self.split.describe(), self.reference)
    }
}

/// Splits an exact-path render of `scene` with `filter` whose pixels are `image` and whose
/// fragments filtered `queries` (both row-major, the scene's image size); the colors are held
/// to the CPU exact filter of those queries ([`meshcolors_cpu::render_split::split_exact`]).
///
/// Errors: [`Error::LengthMismatch`] for images of another size; a query the core refuses
/// (a face out of range) is [`Error::FaceOutOfRange`] or [`Error::InvalidQuery`].
pub fn split(
    scene: &Scene,
    filter: Filter,
    queries: &[Option<Query>],
    image: &[Vec4],
) -> Result<RasterSplit, Error> {
    let s = render_split::split_exact(&scene.gbuffer, &scene.chain, filter, queries, image)?;
    Ok(RasterSplit::new(EXACT_REFERENCE.into(), s))
}

/// Splits a hardware-path render whose fragments filtered `coords`; the colors are held to
/// `model` (the texture-unit model of the device, named `model_name`) filtering those
/// coordinates ([`meshcolors_cpu::render_split::split_hardware`]).
///
/// Errors: as [`split`]; a coordinate the model refuses is [`Error::InvalidQuery`].
pub fn split_hardware(
    scene: &Scene,
    filter: Filter,
    model: &TextureUnitSampler,
    model_name: &str,
    coords: &[Option<CoordQuery>],
    image: &[Vec4],
) -> Result<RasterSplit, Error> {
    let s =
        render_split::split_hardware(&scene.gbuffer, &scene.chain, model, filter, coords, image)?;
    Ok(RasterSplit::new(model_name.to_string(), s))
}
