//! Per-face resolution.

use crate::Error;

/// A face's resolution `R`: a power of two from 1 (vertex colors) to [`Resolution::MAX`].
///
/// A face of resolution `R` has samples `C(i, j)` with `i + j <= R`, at barycentric weights
/// `(1 - (i+j)/R, i/R, j/R)`. Mip level `m` of it has resolution `R / 2^m`.
///
/// Stored as its base-2 logarithm `k` (`R = 2^k`); level numbers in this crate are such
/// exponents ("absolute levels"): level `k` holds resolution `2^k` for every face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Resolution(u8);

impl Resolution {
    /// The largest exponent, `R = 2^13 = 8192`.
    ///
    /// Why: barycentrics are `f32` with 24 significant bits; at `R = 8192` a query still
    /// resolves 1/2048 of a lattice spacing, about what 8-bit sub-texel hardware keeps. One face
    /// then holds 33.5 M samples.
    pub const MAX_LOG2: u8 = 13;
    /// The largest resolution.
    pub const MAX: Resolution = Resolution(Self::MAX_LOG2);
    /// Vertex colors.
    pub const ONE: Resolution = Resolution(0);

    /// The resolution `r`, which must be a power of two in `1..=8192`.
    pub fn new(r: u32) -> Result<Self, Error> {
        if r == 0 || !r.is_power_of_two() {
            return Err(Error::InvalidResolution {
                value: r,
                reason: "not a power of two",
            });
        }
        let k = r.trailing_zeros();
        if k > u32::from(Self::MAX_LOG2) {
            return Err(Error::InvalidResolution {
                value: r,
                reason: "above the maximum of 8192",
            });
        }
        Ok(Resolution(k as u8))
    }

    /// The resolution `2^k`, `k <= 13`; else [`Error::InvalidResolutionLog2`] with `k`.
    pub fn from_log2(k: u8) -> Result<Self, Error> {
        if k > Self::MAX_LOG2 {
            return Err(Error::InvalidResolutionLog2 { log2: k });
        }
        Ok(Resolution(k))
    }

    /// `R`.
    #[inline]
    pub fn get(self) -> u32 {
        1 << self.0
    }

    /// `log2(R)`, also the number of mip levels below this one.
    #[inline]
    pub fn log2(self) -> u8 {
        self.0
    }

    /// Samples in a face of this resolution, counting its vertices and edges: `(R+1)(R+2)/2`.
    #[inline]
    pub fn face_samples(self) -> u64 {
        let r = u64::from(self.get());
        (r + 1) * (r + 2) / 2
    }

    /// Samples strictly inside a face: `(R-1)(R-2)/2`.
    #[inline]
    pub fn interior_samples(self) -> u64 {
        let r = u64::from(self.get());
        if r < 3 { 0 } else { (r - 1) * (r - 2) / 2 }
    }

    /// Samples strictly inside an edge: `R - 1`.
    #[inline]
    pub fn edge_samples(self) -> u64 {
        u64::from(self.get()) - 1
    }
}
