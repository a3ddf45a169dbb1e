//! One sampling query.

use bytemuck::{Pod, Zeroable};

use crate::{Error, Topology};

/// A point on a face and a level of detail: the unit of work of a [`crate::Sampler`].
///
/// `repr(C)` and [`Pod`], 20 bytes, so a batch uploads to a GPU buffer as it is
/// (WGSL: `struct { face: u32, b0: f32, b1: f32, b2: f32, lod: f32 }`).
///
/// - `bary`: weights on the face's `(v0, v1, v2)`. They need not sum to exactly 1: negative
///   weights are clamped to 0 and the rest divided by their sum, so a point a few ulps outside
///   the face, or weights off by rounding, are read at the nearest point of the face. Any
///   finite magnitude works (`[1e38; 3]` is the centroid).
/// - `lod`: level of detail in lattice spacings of the face's *finest* level, `log2` of the
///   footprint (see [`crate::filter::lod_from_footprint`]): `0` or below reads the finest
///   level, `log2(R)` or above reads vertex colors. `-inf` and `+inf` are allowed (clamped).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Query {
    /// The face.
    pub face: u32,
    /// Barycentric weights on `(v0, v1, v2)`.
    pub bary: [f32; 3],
    /// Level of detail, `0` = the face's finest level.
    pub lod: f32,
}

impl Query {
    /// A query.
    #[inline]
    pub const fn new(face: u32, bary: [f32; 3], lod: f32) -> Self {
        Query { face, bary, lod }
    }

    /// A pixel of the exact path's query readback: `bary_lod` the `fs_exact_query` target's
    /// pixel (`(b0, b1, b2, lod)`), `face` the `fs_exact_face` one's (`(face, 0, 0, 1)`,
    /// `w = 1` where a fragment was drawn; the targets are cleared to `w = -1`). `None` where
    /// nothing was drawn.
    pub fn from_readback(bary_lod: crate::Color, face: crate::Color) -> Option<Query> {
        (face.w == 1.0).then(|| {
            Query::new(
                face.x as u32,
                [bary_lod.x, bary_lod.y, bary_lod.z],
                bary_lod.w,
            )
        })
    }

    /// Checks the query against `topology`: face in range, finite barycentrics of which at
    /// least one is positive (any finite magnitude: [`crate::filter::clamp_weights`] keeps
    /// their sum from overflowing), `lod` not NaN. `index` names the query in the error.
    pub fn validate(&self, index: usize, topology: &Topology) -> Result<(), Error> {
        if self.face >= topology.face_count() {
            return Err(Error::InvalidQuery {
                index,
                reason: "face id out of range",
            });
        }
        if let Err(reason) = check_bary(&self.bary) {
            return Err(Error::InvalidQuery { index, reason });
        }
        if self.lod.is_nan() {
            return Err(Error::InvalidQuery {
                index,
                reason: "lod is NaN",
            });
        }
        Ok(())
    }
}

/// Whether barycentrics can be located: all finite, and at least one positive (the rest are
/// clamped to 0). The reason otherwise, as [`Query::validate`] reports it.
pub(crate) fn check_bary(bary: &[f32; 3]) -> Result<(), &'static str> {
    if !bary.iter().all(|b| b.is_finite()) {
        return Err("barycentrics are not finite");
    }
    if !bary.iter().any(|&b| b > 0.0) {
        return Err("barycentrics have no positive weight");
    }
    Ok(())
}
