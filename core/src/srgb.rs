//! The sRGB transfer curve (IEC 61966-2-1) between linear values and 8-bit codes: the
//! `.meshcolors` file's sRGB sample encoding and every sRGB image the GPU layer writes
//! (`meshcolors_gpu::frame`). In `f64` through `libm`, so that the codes are the same on
//! every platform (no_std).

/// Linear `[0, 1]` to the sRGB code `round(255 oetf(x))`, rounding half up; `x` outside
/// `[0, 1]` is clamped (the writer refuses such values before it gets here).
pub fn srgb_encode(x: f32) -> u8 {
    let x = f64::from(x).clamp(0.0, 1.0);
    let s = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * libm::pow(x, 1.0 / 2.4) - 0.055
    };
    // s * 255 + 0.5 lies in [0, 256) up to rounding; the clamp keeps 1.0 at 255.
    libm::floor(s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
}

/// The linear value of sRGB code `c`: `eotf(c / 255)` rounded once to `f32`.
pub fn srgb_decode(c: u8) -> f32 {
    let s = f64::from(c) / 255.0;
    let l = if s <= 0.040_45 {
        s / 12.92
    } else {
        libm::pow((s + 0.055) / 1.055, 2.4)
    };
    l as f32
}

/// [`srgb_decode`] of every code (the file reader's table).
#[cfg(feature = "file")]
pub(crate) fn decode_table() -> [f32; 256] {
    core::array::from_fn(|c| srgb_decode(c as u8))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_round_trips_and_the_ends_are_exact() {
        for c in 0..=255u8 {
            assert_eq!(srgb_encode(srgb_decode(c)), c, "code {c}");
        }
        assert_eq!(srgb_decode(0), 0.0);
        assert_eq!(srgb_decode(255), 1.0);
        assert_eq!(srgb_encode(0.0), 0);
        assert_eq!(srgb_encode(1.0), 255);
        // Mid-grey: linear 0.5 is sRGB 0.73536, 187.516 codes: 188.
        assert_eq!(srgb_encode(0.5), 188);
    }
}
