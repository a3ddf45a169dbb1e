//! Decoding the images materials refer to (PNG or JPEG, whatever the name says).

use std::io::Cursor;

use meshcolors::Limits;

use crate::Image;

/// Decodes `bytes` (PNG or JPEG, told apart by their content) into an RGBA8 [`Image`] named
/// `name`, marked sRGB (every image the importers decode is a base color texture).
///
/// The decoder's allocations are bounded by `limits`; gray, gray-alpha, RGB and 16-bit images
/// are converted to 8-bit RGBA (16-bit channels rounded to 8 bits: the model stores 8).
///
/// Errors: a message saying why (unknown format, corrupt data, too large), for a summary note.
pub(crate) fn decode(bytes: &[u8], name: String, limits: &Limits) -> Result<Image, String> {
    let mut reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    if reader.format().is_none() {
        return Err("not a PNG or JPEG image".into());
    }
    let mut decoder_limits = image::Limits::default();
    decoder_limits.max_alloc = Some(limits.max_bytes);
    reader.limits(decoder_limits);
    let rgba = reader.decode().map_err(|e| e.to_string())?.into_rgba8();
    let (width, height) = rgba.dimensions();
    let count = u64::from(width) * u64::from(height);
    let mut texels = limits
        .vec_with_capacity::<[u8; 4]>("texture texels", count)
        .map_err(|e| e.to_string())?;
    texels.extend(
        rgba.as_raw()
            .chunks_exact(4)
            .map(|t| [t[0], t[1], t[2], t[3]]),
    );
    Ok(Image {
        name,
        width,
        height,
        texels,
        srgb: true,
    })
}
