//! Tests that need the crate's internal device layer (buffers, images, pipelines), which is
//! not public: the shading libraries in a caller-style shader, and the infrastructure itself.
//! They share the integration tests' harness (`tests/common`): one device at a time,
//! validation on when installed, any message fails.

#[path = "../../tests/common/mod.rs"]
mod common;
#[path = "../../tests/common/scene.rs"]
mod scene;

mod infra;
mod record;
mod shading;
