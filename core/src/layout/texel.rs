//! Texel encodings: what each [`TexelFormat`] stores, as bytes, and the `f16` conversion.
//!
//! Encodings are little-endian, four channels RGBA per texel, rows tightly packed (no row
//! padding: a GPU upload that needs aligned rows pads them itself).
//!
//! - [`TexelFormat::Rgba8Unorm`]: `round(clamp(c, 0, 1) * 255)`, rounding half up.
//! - [`TexelFormat::Rgba16Float`]: IEEE binary16, rounded to nearest even; values beyond the
//!   largest finite half (65504) are clamped to it, so that no texel filters to infinity
//!   ([`crate::layout::TextureLayout`] counts every such clamp in its `LayoutStats`).
//! - [`TexelFormat::Rgba32Float`]: the `f32` bits as they are.

use alloc::vec::Vec;

use crate::{Color, Error, Limits, TexelFormat, math};

/// The largest finite `f16`, 65504.
pub const F16_MAX: f32 = 65504.0;

/// Converts `x` to IEEE binary16 bits, rounding to nearest, ties to even (the rounding a GPU's
/// `f32 -> f16` conversion uses). NaN stays NaN (quiet), infinities stay infinite, values too
/// large for a finite half become infinite; subnormal halves are produced, not flushed.
pub fn f32_to_f16_bits(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x7f_ffff;
    if exp == 0xff {
        let nan = if man != 0 {
            0x200 | (man >> 13) as u16
        } else {
            0
        };
        return sign | 0x7c00 | nan;
    }
    // Exponent rebased from f32's bias (127) to f16's (15).
    let e = exp - 112;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        // Subnormal half (or zero): the value in units of 2^-24 is m * 2^(e - 14), with the
        // implicit bit restored; everything below half the smallest subnormal rounds to zero.
        if e < -10 {
            return sign;
        }
        let m = man | 0x80_0000;
        let shift = (14 - e) as u32;
        let q = m >> shift;
        let rem = m & ((1 << shift) - 1);
        let half = 1 << (shift - 1);
        let r = if rem > half || (rem == half && q & 1 == 1) {
            q + 1
        } else {
            q
        };
        // A carry out of the subnormal range lands on the smallest normal, as it should.
        return sign | r as u16;
    }
    let h = ((e as u32) << 10) | (man >> 13);
    let rem = man & 0x1fff;
    // A carry out of the mantissa increments the exponent (and reaches infinity at the top),
    // which is the correct rounding.
    let h = if rem > 0x1000 || (rem == 0x1000 && h & 1 == 1) {
        h + 1
    } else {
        h
    };
    sign | h as u16
}

/// Converts IEEE binary16 bits to `f32` (exact: every half is an `f32`).
pub fn f16_bits_to_f32(h: u16) -> f32 {
    let sign = u32::from(h & 0x8000) << 16;
    let exp = u32::from((h >> 10) & 0x1f);
    let man = u32::from(h & 0x3ff);
    let bits = if exp == 0x1f {
        sign | 0x7f80_0000 | (man << 13)
    } else if exp == 0 {
        if man == 0 {
            sign
        } else {
            // Subnormal: man * 2^-24, exact in f32.
            let v = man as f32 * (1.0 / 16_777_216.0);
            return if sign != 0 { -v } else { v };
        }
    } else {
        sign | ((exp + 112) << 23) | (man << 13)
    };
    f32::from_bits(bits)
}

fn unorm8(x: f32) -> u8 {
    let c = if x > 0.0 {
        if x < 1.0 { x } else { 1.0 }
    } else {
        0.0
    };
    // c * 255 + 0.5 is below 256 and non-negative, so the cast is exact.
    math::floor(c * 255.0 + 0.5) as u8
}

fn half(x: f32) -> u16 {
    f32_to_f16_bits(x.clamp(-F16_MAX, F16_MAX))
}

impl TexelFormat {
    /// The value the format stores for `c`, as `f32`: `decode(encode(c))`.
    pub fn quantize(self, c: Color) -> Color {
        match self {
            TexelFormat::Rgba8Unorm => {
                Color::from_array(c.to_array().map(|x| f32::from(unorm8(x)) / 255.0))
            }
            TexelFormat::Rgba16Float => {
                Color::from_array(c.to_array().map(|x| f16_bits_to_f32(half(x))))
            }
            TexelFormat::Rgba32Float => c,
        }
    }

    /// The smallest step of the format near `c`, per channel: `1/255` for UNORM, the `f16` or
    /// `f32` unit in the last place of `c`'s channels for the float formats.
    pub fn quantum(self, c: Color) -> Color {
        match self {
            TexelFormat::Rgba8Unorm => Color::splat(1.0 / 255.0),
            TexelFormat::Rgba16Float => Color::from_array(c.to_array().map(|x| {
                let a = x.abs().max(6.103_515_6e-5);
                // ulp of a normal half with a's exponent: 2^(floor(log2 a) - 10).
                let e = (a.to_bits() >> 23) as i32 - 127;
                f32::from_bits(((e - 10 + 127) as u32) << 23)
            })),
            TexelFormat::Rgba32Float => Color::from_array(c.to_array().map(|x| {
                let a = x.abs().max(f32::MIN_POSITIVE);
                let e = (a.to_bits() >> 23) as i32 - 127;
                f32::from_bits(((e - 23 + 127).max(1) as u32) << 23)
            })),
        }
    }

    /// Writes one texel's bytes into `out` (`bytes_per_texel` long).
    ///
    /// Panics if `out` is shorter than [`TexelFormat::bytes_per_texel`]; [`TexelFormat::encode`]
    /// sizes its output itself.
    pub fn encode_texel(self, c: Color, out: &mut [u8]) {
        let a = c.to_array();
        match self {
            TexelFormat::Rgba8Unorm => {
                for n in 0..4 {
                    out[n] = unorm8(a[n]);
                }
            }
            TexelFormat::Rgba16Float => {
                for n in 0..4 {
                    out[2 * n..2 * n + 2].copy_from_slice(&half(a[n]).to_le_bytes());
                }
            }
            TexelFormat::Rgba32Float => {
                for n in 0..4 {
                    out[4 * n..4 * n + 4].copy_from_slice(&a[n].to_le_bytes());
                }
            }
        }
    }

    /// The bytes of `texels`, row after row, as a GPU texture of this format holds them.
    ///
    /// Errors: [`Error::TooLarge`] past the address space, [`Error::Backend`] when the
    /// allocator refuses the bytes (never more than `texels` itself takes: at most 16 bytes a
    /// texel).
    pub fn encode(self, texels: &[Color]) -> Result<Vec<u8>, Error> {
        let bpt = self.bytes_per_texel() as usize;
        let n = texels.len() as u64 * bpt as u64;
        let mut out = Limits::ADDRESS_SPACE.vec_filled("encoded texels (bytes)", n, 0u8)?;
        for (c, o) in texels.iter().zip(out.chunks_exact_mut(bpt)) {
            self.encode_texel(*c, o);
        }
        Ok(out)
    }

    /// Reads one texel from `bytes` (at least `bytes_per_texel` long); `None` if too short.
    pub fn decode_texel(self, bytes: &[u8]) -> Option<Color> {
        if bytes.len() < self.bytes_per_texel() as usize {
            return None;
        }
        let mut a = [0.0f32; 4];
        for (n, v) in a.iter_mut().enumerate() {
            *v = match self {
                TexelFormat::Rgba8Unorm => f32::from(bytes[n]) / 255.0,
                TexelFormat::Rgba16Float => {
                    f16_bits_to_f32(u16::from_le_bytes([bytes[2 * n], bytes[2 * n + 1]]))
                }
                TexelFormat::Rgba32Float => f32::from_le_bytes([
                    bytes[4 * n],
                    bytes[4 * n + 1],
                    bytes[4 * n + 2],
                    bytes[4 * n + 3],
                ]),
            };
        }
        Some(Color::from_array(a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_half_round_trips_through_f32() {
        for h in 0..=u16::MAX {
            let f = f16_bits_to_f32(h);
            if f.is_nan() {
                assert!(f16_bits_to_f32(f32_to_f16_bits(f)).is_nan());
            } else {
                assert_eq!(f32_to_f16_bits(f), h, "half {h:#06x} -> {f}");
            }
        }
    }

    #[test]
    fn ties_round_to_even_and_overflow_to_infinity() {
        // 1 + 2^-11 is halfway between 1 and 1 + 2^-10: ties to the even 1.0.
        assert_eq!(f32_to_f16_bits(1.0 + 1.0 / 2048.0), 0x3c00);
        // 1 + 3 * 2^-11 is halfway between 1 + 2^-10 (odd) and 1 + 2^-9: up.
        assert_eq!(f32_to_f16_bits(1.0 + 3.0 / 2048.0), 0x3c02);
        assert_eq!(f32_to_f16_bits(65520.0), 0x7c00);
        assert_eq!(f32_to_f16_bits(65519.0), 0x7bff);
        // Half the smallest subnormal ties to zero; just above rounds up to it.
        assert_eq!(f32_to_f16_bits(f32::from_bits(102 << 23)), 0);
        assert_eq!(f32_to_f16_bits(f32::from_bits((102 << 23) + 1)), 1);
        assert_eq!(f32_to_f16_bits(-0.0), 0x8000);
    }
}
