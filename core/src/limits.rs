//! Size and value limits: what this crate refuses before it allocates or computes.
//!
//! Every structure whose memory grows with its input (topology, colors, mip chain, texture
//! layout, the backends' copies) computes its size in `u64` *before* allocating, compares it
//! with [`Limits::max_bytes`], and returns [`Error::TooLarge`] naming what, how many bytes and
//! the limit. Allocation itself goes through `try_reserve`, so an allocator that refuses a
//! size under the limit gives an error, not an abort.
//!
//! The limits travel with the [`Topology`](crate::Topology): everything built from it
//! ([`MeshColors`](crate::MeshColors), [`MipChain`](crate::MipChain), layouts, backends) reads
//! [`Topology::limits`](crate::Topology::limits). Set them with
//! [`Topology::set_limits`](crate::Topology::set_limits) or
//! [`Topology::with_limits`](crate::Topology::with_limits).
//!
//! # Colors
//! Every stored color channel is finite with magnitude at most [`MAX_COLOR`] (`2^64`). Within
//! that bound every filter in `f32` is free of overflow: a linear tap `c0 + fx (c1 - c0) +
//! fy (c2 - c0)` stays below `5 MAX_COLOR`, a correction texel `c1 + c2 - c0` below
//! `3 MAX_COLOR`, far from `f32::MAX` (about `2^128`). A color beyond it is refused with
//! [`Error::ValueOutOfRange`]; the bound is far above any HDR use (`f16` ends at 65504).
//!
//! # Limits and numerical bounds
//! `u = 2^-24` is the unit roundoff of `f32`, `R` a face's resolution, `|c|` the largest color
//! magnitude. Each row is asserted by a test (`tests/extremes.rs` unless named); "measured" is
//! the worst case that test saw.
//!
//! | quantity | range | bound | measured worst |
//! |---|---|---|---|
//! | face resolution `R` | 1 ..= 8192 ([`Resolution::MAX`](crate::Resolution::MAX)) | larger: [`Error::InvalidResolution`] | - |
//! | bytes per structure | [`Limits::max_bytes`], default 8 GiB | larger: [`Error::TooLarge`] before allocating | 200 faces at `R = 8192`: refused at 107 GB (`tests/storage_limits.rs`) |
//! | color channel | finite, `|c| <= 2^64` | else [`Error::AtSample`](crate::Error::AtSample) / [`Error::ValueOutOfRange`] | - |
//! | f32 filter vs the f64 gold | `R` = 1 ..= 8192, linear and trilinear | `u (8R + 6)` per level `+ 4u`, times `|c|` | 0.095 of the bound |
//! | colors at `+-2^64` | every filter | finite; f32 vs gold as above | 0 non-finite; 0.0037 of the bound |
//! | on a vertex | every level, filter, `R` | the stored vertex color, bit for bit | 0 differ |
//! | one ulp inside a vertex | `R` = 1, 64, 8192 | `2 R ulp(1) + 4u` | 5.8e-4 (bound 9.8e-4) |
//! | an edge read from both faces | `R = 8192` beside `R = 2` | `8u` | `2u` (1.2e-7) |
//! | weights scaled by `s` | `s` = 1e-38 ..= `f32::MAX` | `48 u R + 8u` (`R = 256`: 7.3e-4) | 4.0e-5 |
//! | weights past `2^64` | up to `[f32::MAX; 3]` | rescaled by `2^-64`, exact: the centroid | - |
//! | lod | `+-inf`, `+-f32::MAX` | the clamped level, bit for bit | 0 differ |
//! | footprint `d` | 0, `1e-45` (underflow), `f32::MAX`, inf, NaN | `-inf`, `-inf`, `+inf`, `+inf`, NaN (refused by the query) | exact |
//! | lod of a footprint | `d` = 1e-18 ..= 1e18 | `log2(R d)` within `256u` | 2.7e-6 (bound 1.5e-5) |
//! | positions (f64 at the color function) | scale 1e-20 ..= 1e20, offset 1e6 at scale 1 and 1e-3 | `u |c| + 16 (2^-53)(|o|/s + 1)` | 0.099 of the bound |
//! | atlas at the device limit | max dimension = one page, and one less | every lattice point in its page, bit-equal | 0 wrong |
//! | nearest, f32 vs gold | exact ties (equal weights, dyadic) | the documented sample in both | 0 differ (`tests/nearest_ties.rs`); 6 of 400 000 hostile queries differ, all near-ties within `10 u R` |

use alloc::format;
use alloc::vec::Vec;

use crate::Error;

/// The largest magnitude of a stored color channel, `2^64` (about `1.8e19`).
pub const MAX_COLOR: f32 = 18_446_744_073_709_551_616.0;

/// Memory limits checked before allocating. [`Limits::default`] fits a workstation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Limits {
    /// The most bytes one structure (a topology, a set of colors, a mip chain, a layout's
    /// texels, a backend's copy) may allocate. Default: 8 GiB.
    pub max_bytes: u64,
}

impl Limits {
    /// 8 GiB per structure.
    pub const DEFAULT: Limits = Limits { max_bytes: 8 << 30 };

    /// No limit but the address space (`isize::MAX` bytes).
    pub const ADDRESS_SPACE: Limits = Limits {
        max_bytes: isize::MAX as u64,
    };

    /// `Ok` when `count` elements of `element_bytes` bytes each fit the limit and the address
    /// space; else [`Error::TooLarge`] for `what`, with the size in bytes. Computed in `u64`
    /// without overflow (a product past `u64::MAX` reports `u64::MAX`).
    pub fn check(&self, what: &'static str, count: u64, element_bytes: u64) -> Result<(), Error> {
        let size = count.saturating_mul(element_bytes);
        let limit = self.max_bytes.min(isize::MAX as u64);
        if size > limit {
            return Err(Error::TooLarge { what, size, limit });
        }
        Ok(())
    }

    /// An empty vector with room for `count` elements, after [`Limits::check`] of their bytes
    /// for `what`. An allocator that refuses is [`Error::Backend`] ("out of memory") with the
    /// byte count: never an abort.
    pub fn vec_with_capacity<T>(&self, what: &'static str, count: u64) -> Result<Vec<T>, Error> {
        let element = core::mem::size_of::<T>() as u64;
        self.check(what, count, element)?;
        let mut v = Vec::new();
        // `check` bounded the bytes by `isize::MAX`, so the count fits `usize`.
        v.try_reserve_exact(count as usize).map_err(|_| {
            Error::Backend(format!(
                "out of memory: {what} needs {} bytes",
                count * element
            ))
        })?;
        Ok(v)
    }

    /// `count` copies of `value`, allocated as by [`Limits::vec_with_capacity`].
    pub fn vec_filled<T: Clone>(
        &self,
        what: &'static str,
        count: u64,
        value: T,
    ) -> Result<Vec<T>, Error> {
        let mut v = self.vec_with_capacity(what, count)?;
        v.resize(count as usize, value);
        Ok(v)
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// `Ok` unless a channel of `c` is not finite ([`Error::NonFinite`]) or beyond [`MAX_COLOR`]
/// ([`Error::ValueOutOfRange`] with the first such channel's value, sign included); `what` and
/// `index` name it in the error.
pub fn check_color(what: &'static str, index: u64, c: crate::Color) -> Result<(), Error> {
    if !c.is_finite() {
        return Err(Error::NonFinite {
            what,
            index: index as usize,
        });
    }
    if let Some(&x) = c.as_ref().iter().find(|x| x.abs() > MAX_COLOR) {
        return Err(Error::ValueOutOfRange {
            what,
            index,
            value: f64::from(x),
            limit: f64::from(MAX_COLOR),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_reports_bytes_and_saturates() {
        let l = Limits { max_bytes: 100 };
        assert_eq!(l.check("x", 10, 10), Ok(()));
        assert_eq!(
            l.check("x", 11, 10),
            Err(Error::TooLarge {
                what: "x",
                size: 110,
                limit: 100
            })
        );
        assert_eq!(
            Limits::ADDRESS_SPACE.check("x", u64::MAX, 16),
            Err(Error::TooLarge {
                what: "x",
                size: u64::MAX,
                limit: isize::MAX as u64
            })
        );
    }

    #[test]
    fn allocations_are_checked_and_a_refusal_is_an_error() {
        let l = Limits { max_bytes: 64 };
        assert_eq!(l.vec_filled("x", 8, 7u64), Ok(alloc::vec![7u64; 8]));
        assert_eq!(
            l.vec_with_capacity::<u64>("x", 9),
            Err(Error::TooLarge {
                what: "x",
                size: 72,
                limit: 64
            })
        );
        // Under the limit but beyond any address space (2^63 - 16 bytes): no allocator grants
        // it, and the refusal is an error carrying the size, not an abort.
        let n = isize::MAX as u64 / 16;
        match Limits::ADDRESS_SPACE.vec_with_capacity::<[f32; 4]>("samples", n) {
            Err(Error::Backend(m)) => {
                assert_eq!(m, format!("out of memory: samples needs {} bytes", n * 16));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn colors_beyond_the_bound_are_refused_with_the_value() {
        let ok = crate::Color::splat(MAX_COLOR);
        assert_eq!(check_color("c", 0, ok), Ok(()));
        assert_eq!(check_color("c", 0, -ok), Ok(()));
        let big = crate::Color::new(0.0, 3e38, 0.0, 1.0);
        let Err(Error::ValueOutOfRange {
            value, index: 7, ..
        }) = check_color("c", 7, big)
        else {
            panic!("3e38 accepted");
        };
        assert_eq!(value, f64::from(3e38f32));
        assert!(matches!(
            check_color("c", 1, crate::Color::splat(f32::NAN)),
            Err(Error::NonFinite { index: 1, .. })
        ));
    }
}
