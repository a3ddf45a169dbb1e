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
///   the face, or weights off by rounding, are read at the nearest point of the face.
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

    /// Checks the query against `topology`: face in range, finite barycentrics with a positive
    /// sum once negatives are clamped, `lod` not NaN. `index` names the query in the error.
    pub fn validate(&self, index: usize, topology: &Topology) -> Result<(), Error> {
        if self.face >= topology.face_count() {
            return Err(Error::InvalidQuery {
                index,
                reason: "face id out of range",
            });
        }
        if !self.bary.iter().all(|b| b.is_finite()) {
            return Err(Error::InvalidQuery {
                index,
                reason: "barycentrics are not finite",
            });
        }
        let s: f32 = self.bary.iter().map(|b| b.max(0.0)).sum();
        if s <= 0.0 || !s.is_finite() {
            return Err(Error::InvalidQuery {
                index,
                reason: "barycentrics have no positive weight",
            });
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
