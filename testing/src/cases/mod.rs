//! Test bodies every GPU backend runs, written once (as vello's cross-backend tests are): a
//! backend's test file builds its context, wraps it in a [`SamplerBackend`] and calls the
//! case, so the backends cannot drift apart in what they check.

pub mod anisotropic;
pub mod extremes;
pub mod model;

pub use extremes::SamplerBackend;
