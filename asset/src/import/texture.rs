//! Decoding the images materials refer to (PNG or JPEG, whatever the name says).

use std::io::Cursor;

use meshcolors::{Error, Limits};

use crate::Image;

/// Why an image was not decoded.
#[derive(Debug)]
pub(crate) enum DecodeError {
    /// Its header declares more texels than allowed, or decoding it would allocate more than
    /// the limits: an import error ([`ImportErrorKind::Limit`](super::ImportErrorKind::Limit)),
    /// never an abort.
    TooLarge(Error),
    /// Not a PNG or JPEG, or corrupt: a note (the material keeps its factor).
    Invalid(String),
}

/// Decodes `bytes` (PNG or JPEG, told apart by their content) into an RGBA8 [`Image`] named
/// `name`, marked sRGB (every image the importers decode is a base color texture).
///
/// The declared width and height are read from the header first (the `image` crate's
/// [`ImageReader::into_dimensions`](image::ImageReader::into_dimensions)) and their product
/// checked against `max_texels` before a texel is decoded; the decoder then runs under the
/// `image` crate's [`Limits`](image::Limits): that width and height, and at most 8 bytes a
/// declared texel (16-bit RGBA, the widest layout it produces) within `limits`. Gray,
/// gray-alpha, RGB and 16-bit images are converted to 8-bit RGBA (16-bit channels rounded to
/// 8 bits: the model stores 8).
pub(crate) fn decode(
    bytes: &[u8],
    name: String,
    max_texels: u64,
    limits: &Limits,
) -> Result<Image, DecodeError> {
    let invalid = |e: image::ImageError| DecodeError::Invalid(e.to_string());
    let reader = || {
        image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| DecodeError::Invalid(e.to_string()))
    };
    if reader()?.format().is_none() {
        return Err(DecodeError::Invalid("not a PNG or JPEG image".into()));
    }
    let (width, height) = reader()?.into_dimensions().map_err(invalid)?;
    let count = u64::from(width) * u64::from(height);
    if count > max_texels {
        return Err(DecodeError::TooLarge(Error::TooLarge {
            what: "texture texels (width x height declared by the image header)",
            size: count,
            limit: max_texels,
        }));
    }
    limits
        .check("texture texels", count, 4)
        .map_err(DecodeError::TooLarge)?;
    let mut decoder_limits = image::Limits::default();
    decoder_limits.max_image_width = Some(width);
    decoder_limits.max_image_height = Some(height);
    // 8 bytes a texel (16-bit RGBA), and 1 MiB for the decoder's own tables on tiny images.
    let max_alloc = count.saturating_mul(8).max(1 << 20).min(limits.max_bytes);
    decoder_limits.max_alloc = Some(max_alloc);
    let mut reader = reader()?;
    reader.limits(decoder_limits);
    let rgba = reader
        .decode()
        .map_err(|e| match e {
            image::ImageError::Limits(_) => DecodeError::TooLarge(Error::TooLarge {
                what: "texture decoding (8 bytes a declared texel)",
                size: count.saturating_mul(8),
                limit: max_alloc,
            }),
            e => invalid(e),
        })?
        .into_rgba8();
    let (width, height) = rgba.dimensions();
    let mut texels = limits
        .vec_with_capacity::<[u8; 4]>("texture texels", u64::from(width) * u64::from(height))
        .map_err(DecodeError::TooLarge)?;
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
