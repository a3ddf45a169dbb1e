//! Real assets in and out of mesh colors.
//!
//! - [`import`]: OBJ (+ MTL) and glTF 2.0 files into one [`Asset`]: a triangle mesh whose
//!   faces index shared positions (a UV or normal seam does not split a vertex, so mesh colors
//!   stay seam-free), per-corner UVs and vertex colors, base color materials and their images.
//! - [`bake`]: mesh colors from an asset's UV textures (or vertex colors), filtered over each
//!   sample's footprint on the surface, seam-free by construction.
//! - [`export`]: mesh colors back into a UV texture for engines without mesh colors.
//!
//! Saving and loading mesh colors is the core's `.meshcolors` format (`meshcolors::file`).
//!
//! # Why a crate of its own
//! The core is `no_std`; importing and baking need `std`, an image decoder and a glTF parser.
//! A no_std user (or one who only samples) should not compile any of that, so it lives here.

pub mod bake;
pub mod export;
pub mod import;
mod model;

pub use model::{Asset, Image, ImportOptions, ImportSummary, Material, TextureRef, Wrap};
