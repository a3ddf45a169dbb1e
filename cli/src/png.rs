//! PNG output: linear RGBA colors to an sRGB-encoded 8-bit RGBA PNG.

use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use meshcolors::Color;
use meshcolors::file::srgb_encode;

use crate::fail::Failure;
use crate::output::Output;

/// A linear color as sRGB 8-bit RGBA: red, green and blue through the sRGB transfer curve
/// (`meshcolors::file::srgb_encode`, the curve of the `.meshcolors` sRGB encoding), alpha
/// linearly; every channel clamped to `[0, 1]` first (a non-finite channel becomes 0).
pub(crate) fn srgb8(c: Color) -> [u8; 4] {
    let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
    let a = finite(c.w).clamp(0.0, 1.0);
    [
        srgb_encode(finite(c.x)),
        srgb_encode(finite(c.y)),
        srgb_encode(finite(c.z)),
        // Half up, as `srgb_encode` rounds.
        (a * 255.0 + 0.5).floor() as u8,
    ]
}

/// Encodes `pixels` (row-major, top row first, linear RGBA, straight alpha) as an sRGB PNG
/// and commits it to `out`.
pub(crate) fn write_linear(
    out: Output,
    width: u32,
    height: u32,
    pixels: &[Color],
) -> Result<(), Failure> {
    let bytes: Vec<u8> = pixels.iter().flat_map(|&c| srgb8(c)).collect();
    write_srgb8(out, width, height, &bytes)
}

/// Encodes sRGB 8-bit RGBA bytes (`4 * width * height`) as a PNG and commits it to `out`.
pub(crate) fn write_srgb8(
    mut out: Output,
    width: u32,
    height: u32,
    rgba: &[u8],
) -> Result<(), Failure> {
    let path = out.path().to_path_buf();
    PngEncoder::new(out.writer())
        .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| Failure::output(&path, e))?;
    out.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb8_encodes_the_curve_and_clamps() {
        assert_eq!(srgb8(Color::new(0.0, 1.0, 2.0, -1.0)), [0, 255, 255, 0]);
        // Linear 0.5 is sRGB 0.7354 -> 187.5 -> 188; alpha stays linear: 0.5 -> 128.
        assert_eq!(srgb8(Color::new(0.5, 0.5, 0.5, 0.5)), [188, 188, 188, 128]);
        assert_eq!(
            srgb8(Color::new(f32::NAN, f32::INFINITY, 0.0, 1.0)),
            [0, 0, 0, 255]
        );
        // The curve's linear toe: 0.0031308 * 12.92 * 255 = 10.31 -> 10.
        assert_eq!(srgb8(Color::new(0.0031308, 0.0, 0.0, 1.0))[0], 10);
    }
}
