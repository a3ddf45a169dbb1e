//! Test bodies every GPU backend runs, written once (as vello's cross-backend tests are): a
//! backend's test file builds its context, wraps it in a [`SamplerBackend`] or a
//! [`render::SceneRenderer`] and calls the case, so the backends cannot drift apart in what
//! they check.

pub mod anisotropic;
pub mod extremes;
pub mod model;
pub mod render;
pub mod render_mesh;

pub use extremes::SamplerBackend;
