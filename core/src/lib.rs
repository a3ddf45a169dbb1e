//! Mesh colors: colors stored on a triangle mesh's vertices, edges and faces, with no UV mapping,
//! no seams, and mipmaps that are correct all the way down to vertex colors
//! (Yuksel, Keyser, House 2010; Yuksel 2016 for the hardware-filtering layout).
//!
//! This crate is the data model and the exact filtering math shared by every backend:
//!
//! - [`Topology`]: unique edges and per-face edge ids and directions, from an index buffer.
//! - [`MeshColors`]: the colors, stored once and shared (vertex, edge and face-interior arrays),
//!   addressed by `(face, i, j)`, at a per-face [`Resolution`].
//! - [`MipChain`]: every level from the finest down to vertex colors, seam-free
//!   ([`MipChain::try_build`] for colors from user input).
//! - [`Limits`] ([`limits`]): every structure checks its size in bytes against the limits its
//!   [`Topology`] carries before allocating, and every stored color is finite and within
//!   [`limits::MAX_COLOR`]; ids out of range are typed errors, or documented panics beside a
//!   check ([`Topology::check_face`], [`Topology::check_edge`], [`Topology::check_vertex`]).
//! - [`filter`]: nearest, linear and trilinear filtering at a level of detail, and the level of
//!   detail of a screen-space footprint.
//! - [`anisotropic`]: exact anisotropic filtering of a footprint, probes walking across edges.
//! - [`layout`]: the 2D texture layout of the poster, for texture hardware to filter.
//! - [`shapes`]: procedural meshes (icosphere, grid) for tests, examples and benches.
//! - [`render_mesh`]: a finer mesh drawn with the colors of a coarser one (subdivided and
//!   displaced, or any mesh mapped onto it), each render triangle inside one color face.
//!
//! Nothing here knows a GPU: the GPU layer (the WGSL shaders, their buffers' structs, the
//! upload plans) is the crate `meshcolors-gpu`, shared by the GPU backends.
//! - [`Sampler`]: the batch interface every backend implements, with the [`Capabilities`] a
//!   backend reports and the [`Requirements`] a scene declares.
//!
//! # Colors
//! Colors are linear RGBA `f32` with *straight* (not premultiplied) alpha, as [`Color`]
//! (`glam::Vec4`). Values outside `[0, 1]` (HDR) are kept as they are by the data model and by
//! every float path; formats that cannot hold them say so in their capabilities.
//!
//! # Determinism
//! All math here is plain IEEE-754 arithmetic in a fixed order; `floor`, `log2` and `sqrt`
//! come from `libm` even when `std` is enabled, so results are the same bits on every platform
//! and for any thread count. We chose this over std's (possibly faster) intrinsics because
//! the CPU backend is the reference that every other backend is diffed against.
//!
//! # Features
//! - `std` (default): implements `std::error::Error` for [`Error`]. Without it the crate is
//!   `no_std` + `alloc`.
//! - `file` (implies `std`): the `.meshcolors` file format, `file` (write to any
//!   `std::io::Write`, read from any `std::io::Read`, specified in `docs/file-format.md`).
//!
//! # Current state
//! Done: triangle meshes of any topology, per-face power-of-two resolution up to
//! [`Resolution::MAX`] with the edge rule of [`MeshColors`], the seam-free mip chain, exact
//! nearest/linear/trilinear filtering in `f32` and `f64`, exact anisotropic filtering
//! ([`anisotropic`]), the 2D texture layout in three
//! formats with three UNORM strategies, the `.meshcolors` file format (feature `file`). Not
//! yet: quads (the 2010 paper's quad faces), editing a [`MipChain`] in
//! place (rebuild it after changing [`MeshColors`]).
//!
//! # Usage
//! ```
//! use meshcolors::{Topology, MeshColors, MipChain, Resolution, Filter, Query, filter};
//! use glam::{Vec3, Vec4};
//! let topo = Topology::from_triangles(&[[0, 1, 2]], 3)?;
//! let colors = MeshColors::from_vertex_colors(
//!     topo,
//!     &[Resolution::new(8)?],
//!     &[Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::new(0.0, 1.0, 0.0, 1.0), Vec4::new(0.0, 0.0, 1.0, 1.0)],
//! )?;
//! let chain = MipChain::build(&colors);
//! let c = filter::sample(&chain, Filter::Linear, &Query::new(0, [0.5, 0.25, 0.25], 0.0))?;
//! assert!((c - Vec4::new(0.5, 0.25, 0.25, 1.0)).abs().max_element() < 1e-6);
//! # Ok::<(), meshcolors::Error>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

pub mod anisotropic;
mod capabilities;
mod colors;
mod error;
#[cfg(feature = "file")]
pub mod file;
pub mod filter;
mod lattice;
pub mod layout;
pub mod limits;
pub mod math;
mod mip;
mod query;
pub mod render_mesh;
mod resolution;
mod sampler;
pub mod shapes;
pub mod srgb;
mod topology;

pub use capabilities::{Capabilities, FilterPrecision, FilterSet, Requirements, TexelFormat};
pub use colors::{MeshColors, SampleSite};
pub use error::{Error, FileProblem};
pub use filter::Filter;
pub use lattice::LatticePoint;
pub use layout::{
    CoordQuery, LayoutOptions, LevelPlacement, Packing, TextureLayout, UnormStrategy,
};
pub use limits::Limits;
pub use mip::MipChain;
pub use query::Query;
pub use resolution::Resolution;
pub use sampler::{Path, Sampler, SamplerInfo, validate_batch};
pub use topology::{EdgeId, FaceEdge, Topology};

/// A linear RGBA color with straight alpha.
pub type Color = glam::Vec4;

pub use glam;
