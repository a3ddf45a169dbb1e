//! Test bodies every GPU backend runs, written once (as vello's cross-backend tests are): a
//! backend's test file builds its context, implements [`DeviceFacts`] for it, lets
//! [`crate::gpu_backend!`] write the rest and calls the case, so the backends cannot drift apart in what
//! they check.

pub mod anisotropic;
pub mod backend;
pub mod extremes;
pub mod model;
pub mod render;
pub mod render_mesh;

pub use backend::{DeviceFacts, SamplerBackend};
