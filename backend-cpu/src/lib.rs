//! The CPU backend of mesh colors (being written): for now the texture-unit model of the
//! hardware path, [`texture_unit`].

pub mod texture_unit;

pub use texture_unit::{TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule};
