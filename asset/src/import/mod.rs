//! Importing OBJ (+ MTL) and glTF 2.0 files into one [`Asset`].
//!
//! [`load`] picks the importer by the file's extension (`.obj`, `.gltf`, `.glb`, any case);
//! [`obj`] and [`gltf`] can be called directly too. Both end with the same [`weld`]: positions
//! that are equal are one vertex (and, with [`ImportOptions::weld_epsilon`], positions within
//! the epsilon), triangles that then repeat a vertex are dropped, positions no face uses are
//! left out, and the [`ImportSummary`](crate::ImportSummary) counts each of these.
//!
//! # Why faces index positions
//! Mesh colors store one sample per lattice point of the *surface*: a vertex or edge shared
//! by two faces is stored once, so both faces read the same colors along it. A loader that
//! splits a vertex wherever its UV or normal differs (tobj's `single_index`, or glTF's one
//! index per attribute tuple) cuts the surface at every UV and normal seam, and the mesh colors
//! then jump there. Here faces index positions only; UVs and vertex colors are kept per face
//! corner, so a vertex on a UV seam is one vertex with a different UV in each face.
//!
//! # Errors
//! Every error is an [`ImportError`] naming the file, where in it (`line N`, or a glTF element
//! path such as `mesh 0 primitive 1 accessor 3 index 7`) and what is wrong
//! ([`ImportErrorKind`]). No input makes an importer panic. What is dropped or not understood
//! (points, lines, a texture that cannot be decoded, an extension that is not interpreted) is
//! not an error: it is counted or noted in the summary.
//!
//! # Limits
//! Everything an import allocates is checked against [`ImportOptions::limits`] first
//! (`Limits::max_bytes` per array, as in the core) and grown with `try_reserve`: a file that
//! would need more is [`ImportErrorKind::Limit`], never an abort. Every file is read through
//! a cap of the same `max_bytes`, counted as the bytes arrive (not the length the file system
//! reports, which is 0 for `/proc` files and devices), and every image's declared size is
//! checked against [`ImportOptions::max_image_texels`] before it is decoded.
//!
//! # Files an asset names
//! Every file an asset refers to (MTL libraries, textures, glTF buffers and images) is read
//! through the [file-access policy](access): by default it must resolve, after `..`,
//! percent-decoding and symlinks, to a regular file inside the asset's own folder.
//! [`ImportOptions::access`] widens it ([`FileAccess::allow`]).

pub mod access;
mod error;
#[cfg(feature = "gltf")]
pub mod gltf;
#[cfg(feature = "obj")]
mod mtl;
#[cfg(feature = "obj")]
pub mod obj;
#[cfg(any(feature = "obj", feature = "gltf"))]
mod texture;
pub mod weld;

pub use access::{AccessError, AccessRule, FileAccess};
pub use error::{ImportError, ImportErrorKind};

use std::path::Path;

use meshcolors::{Error, Limits, Topology};

use crate::{Asset, ImportOptions};

/// Imports the file at `path`, by its extension (case-insensitive): `.obj` with
/// [`obj::load`], `.gltf` and `.glb` with [`gltf::load`].
///
/// Errors: [`ImportErrorKind::UnknownFormat`] for any other extension (or one whose feature is
/// not compiled in), else those of the importer.
pub fn load(path: &Path, options: &ImportOptions) -> Result<Asset, ImportError> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    let unknown = |compiled| {
        ImportError::new(
            path.display().to_string(),
            None,
            ImportErrorKind::UnknownFormat {
                extension: extension.clone(),
                compiled,
            },
        )
    };
    #[cfg(not(any(feature = "obj", feature = "gltf")))]
    let _ = options;
    match extension.to_ascii_lowercase().as_str() {
        #[cfg(feature = "obj")]
        "obj" => obj::load(path, options),
        #[cfg(not(feature = "obj"))]
        "obj" => Err(unknown(false)),
        #[cfg(feature = "gltf")]
        "gltf" | "glb" => gltf::load(path, options),
        #[cfg(not(feature = "gltf"))]
        "gltf" | "glb" => Err(unknown(false)),
        _ => Err(unknown(true)),
    }
}

/// The core's [`Topology`] of `asset`'s faces, under [`Limits::DEFAULT`].
///
/// An imported asset always gives one (its faces index its positions and repeat no vertex);
/// the errors are the core's size limits ([`Error::TooLarge`]). To report one with the file's
/// name, wrap it: `ImportError::new(&asset.source, None, ImportErrorKind::Mesh(e))`.
pub fn to_topology(asset: &Asset) -> Result<Topology, Error> {
    to_topology_with(asset, Limits::DEFAULT)
}

/// [`to_topology`] under `limits`.
pub fn to_topology_with(asset: &Asset, limits: Limits) -> Result<Topology, Error> {
    let vertices = u32::try_from(asset.positions.len()).map_err(|_| Error::TooLarge {
        what: "vertex count",
        size: asset.positions.len() as u64,
        limit: u64::from(u32::MAX),
    })?;
    Topology::with_limits(&asset.faces, vertices, limits)
}

#[cfg(any(feature = "obj", feature = "gltf"))]
/// Grows `v` by one element, checking the new length against `limits` first and reserving
/// with `try_reserve` (at most doubling, never past the limit), so that a huge file is an
/// [`Error::TooLarge`] naming `what`, not an abort.
pub(crate) fn push<T>(
    v: &mut Vec<T>,
    x: T,
    what: &'static str,
    limits: &Limits,
) -> Result<(), Error> {
    if v.len() == v.capacity() {
        let size = std::mem::size_of::<T>().max(1) as u64;
        let need = v.len() as u64 + 1;
        limits.check(what, need, size)?;
        let most = limits.max_bytes.min(isize::MAX as u64) / size;
        let want = (v.len() as u64)
            .saturating_mul(2)
            .max(64)
            .min(most)
            .max(need);
        v.try_reserve_exact((want - v.len() as u64) as usize)
            .map_err(|_| Error::TooLarge {
                what,
                size: want.saturating_mul(size),
                limit: limits.max_bytes,
            })?;
    }
    v.push(x);
    Ok(())
}

#[cfg(any(feature = "obj", feature = "gltf"))]
/// The folder the files referenced by the asset at `path` are resolved from: its parent (`.`
/// for a bare file name).
pub(crate) fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}
