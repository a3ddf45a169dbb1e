//! CPU readbacks of renders, shared by every GPU backend: [`Frame`] (colors), [`QueryFrame`]
//! (what the exact path filtered per pixel) and [`CoordFrame`] (what the hardware path
//! filtered per pixel), and the decoding of a color target's bytes ([`ReadbackFormat`]).
//!
//! # Color space
//! A [`Frame`] holds **linear** RGBA in `f32`, whatever the target's format was: an sRGB
//! target's codes are decoded through the sRGB curve ([`meshcolors::srgb::srgb_decode`]) on
//! readback, so the same scene reads back as (nearly) the same linear values from a linear and
//! an sRGB target. [`Frame::to_rgba8`] encodes sRGB, the encoding PNG viewers assume;
//! [`Frame::to_rgba8_linear`] keeps the linear values (for data images such as masks).

use alloc::vec::Vec;

use crate::GpuPath;
use meshcolors::srgb::srgb_encode;
use meshcolors::{Color, CoordQuery, Error, Query};

/// An image read back from a device: row-major, top row first, linear RGBA with straight
/// alpha.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` colors.
    pub pixels: Vec<Color>,
}

impl Frame {
    /// The pixel at `(x, y)`, `None` outside.
    pub fn get(&self, x: u32, y: u32) -> Option<Color> {
        if x >= self.width || y >= self.height {
            return None;
        }
        self.pixels.get((y * self.width + x) as usize).copied()
    }

    /// 8-bit RGBA for PNG output, **sRGB-encoded**: red, green and blue through the sRGB
    /// transfer function of IEC 61966-2-1 ([`meshcolors::srgb::srgb_encode`]: clamped to
    /// `[0, 1]`, rounded to the nearest code), alpha linear (`round(255 a)`, clamped), a NaN
    /// channel 0. A frame read back from an sRGB target gives that target's bytes again
    /// (every code survives decode then encode).
    pub fn to_rgba8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|c| {
                [
                    srgb_encode(c.x),
                    srgb_encode(c.y),
                    srgb_encode(c.z),
                    unorm8(c.w),
                ]
            })
            .collect()
    }

    /// 8-bit RGBA with every channel linear: clamped to `[0, 1]`, `round(255 v)` (half up),
    /// a NaN channel 0. The bytes an `Rgba8Unorm` target would hold; not what a PNG viewer
    /// expects for colors ([`Frame::to_rgba8`]).
    pub fn to_rgba8_linear(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|c| c.to_array().map(unorm8))
            .collect()
    }

    /// Decodes a readback of a `format` target: `height` rows of `bytes_per_row` bytes
    /// (at least `width` pixels each; a device pads rows), top row first.
    ///
    /// Errors: [`Error::LengthMismatch`] when `bytes` is shorter than the rows or a row
    /// shorter than `width` pixels.
    pub fn from_rows(
        width: u32,
        height: u32,
        format: ReadbackFormat,
        bytes: &[u8],
        bytes_per_row: usize,
    ) -> Result<Frame, Error> {
        let bpp = format.bytes_per_pixel();
        let row_bytes = width as usize * bpp;
        if bytes_per_row < row_bytes {
            return Err(Error::LengthMismatch {
                what: "readback row (bytes)",
                expected: row_bytes,
                actual: bytes_per_row,
            });
        }
        let needed = match height as usize {
            0 => 0,
            h => (h - 1) * bytes_per_row + row_bytes,
        };
        if bytes.len() < needed {
            return Err(Error::LengthMismatch {
                what: "readback (bytes)",
                expected: needed,
                actual: bytes.len(),
            });
        }
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height as usize {
            let row = &bytes[y * bytes_per_row..][..row_bytes];
            pixels.extend(row.chunks_exact(bpp).map(|px| format.decode(px)));
        }
        Ok(Frame {
            width,
            height,
            pixels,
        })
    }
}

/// `round(255 v)` of `v` clamped to `[0, 1]`, half up; NaN is 0 (`as` saturates it to 0).
fn unorm8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// The byte layouts of color targets a backend reads back into a [`Frame`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ReadbackFormat {
    /// 8-bit unorm RGBA, linear: `code / 255`.
    Rgba8Unorm,
    /// 8-bit RGBA, red, green and blue sRGB-encoded (decoded through the sRGB curve), alpha
    /// linear.
    Rgba8UnormSrgb,
    /// 8-bit unorm BGRA, linear.
    Bgra8Unorm,
    /// 8-bit BGRA, sRGB-encoded as [`ReadbackFormat::Rgba8UnormSrgb`].
    Bgra8UnormSrgb,
    /// IEEE half-float RGBA, little-endian (exact: every half is an `f32`).
    Rgba16Float,
    /// `f32` RGBA, little-endian.
    Rgba32Float,
    /// `u32` RGBA, little-endian, each the bit pattern of an `f32` (decoded as
    /// [`ReadbackFormat::Rgba32Float`]): what the shaders' `_bits` fragment entries write into
    /// an `Rgba32Uint` target where `Rgba32Float` is no render target.
    Rgba32FloatBits,
}

impl ReadbackFormat {
    /// Bytes per pixel.
    pub const fn bytes_per_pixel(self) -> usize {
        match self {
            Self::Rgba8Unorm | Self::Rgba8UnormSrgb | Self::Bgra8Unorm | Self::Bgra8UnormSrgb => 4,
            Self::Rgba16Float => 8,
            Self::Rgba32Float | Self::Rgba32FloatBits => 16,
        }
    }

    /// Whether red, green and blue are sRGB-encoded.
    pub const fn is_srgb(self) -> bool {
        matches!(self, Self::Rgba8UnormSrgb | Self::Bgra8UnormSrgb)
    }

    /// The linear color of one pixel's bytes (`px` holds [`Self::bytes_per_pixel`] of them).
    fn decode(self, px: &[u8]) -> Color {
        let unorm = |c: u8| f32::from(c) / 255.0;
        let srgb = meshcolors::srgb::srgb_decode;
        match self {
            Self::Rgba8Unorm => Color::new(unorm(px[0]), unorm(px[1]), unorm(px[2]), unorm(px[3])),
            Self::Bgra8Unorm => Color::new(unorm(px[2]), unorm(px[1]), unorm(px[0]), unorm(px[3])),
            Self::Rgba8UnormSrgb => Color::new(srgb(px[0]), srgb(px[1]), srgb(px[2]), unorm(px[3])),
            Self::Bgra8UnormSrgb => Color::new(srgb(px[2]), srgb(px[1]), srgb(px[0]), unorm(px[3])),
            Self::Rgba16Float => Color::from_array(core::array::from_fn(|c| {
                meshcolors::layout::f16_bits_to_f32(u16::from_le_bytes([px[2 * c], px[2 * c + 1]]))
            })),
            Self::Rgba32Float | Self::Rgba32FloatBits => {
                Color::from_array(core::array::from_fn(|c| {
                    f32::from_le_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
                }))
            }
        }
    }
}

/// Whether a render of `path` can read back what it filters as `what`: an exact-path render
/// filters barycentric queries ([`QueryFrame`]), a hardware-path render a 4D coordinate
/// ([`CoordFrame`]); asking a render for the other is [`Error::Unsupported`] naming the right
/// call, in every backend's `Renderer::render_queries_offscreen` /
/// `render_coords_offscreen`.
pub fn check_readback(path: GpuPath, what: Filtered) -> Result<(), Error> {
    match (path, what) {
        (GpuPath::Exact, Filtered::Queries) | (GpuPath::Hardware(_), Filtered::Coords) => Ok(()),
        (GpuPath::Hardware(_), Filtered::Queries) => Err(Error::Unsupported(
            "barycentric queries of a hardware-path render (it filters a 4D texture \
             coordinate: Renderer::render_coords_offscreen)"
                .into(),
        )),
        (GpuPath::Exact, Filtered::Coords) => Err(Error::Unsupported(
            "4D coordinates of an exact-path render (it filters barycentrics: \
             Renderer::render_queries_offscreen)"
                .into(),
        )),
    }
}

/// What a render's fragments filter, read back by [`check_readback`]'s caller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filtered {
    /// Barycentric queries ([`QueryFrame`]).
    Queries,
    /// 4D texture coordinates ([`CoordFrame`]).
    Coords,
}

/// Per pixel, the query the exact path filtered there, or `None` where no face was drawn
/// (a renderer's `render_queries_offscreen`).
#[derive(Debug, Clone, PartialEq)]
pub struct QueryFrame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top row.
    pub pixels: Vec<Option<Query>>,
}

impl QueryFrame {
    /// The queries of the exact path's two query draws, pixel by pixel
    /// ([`Query::from_readback`]): `bary_lod` the `fs_exact_query` frame, `face` the
    /// `fs_exact_face` one. Errors: [`Error::LengthMismatch`] when their sizes differ.
    pub fn from_readback(bary_lod: &Frame, face: &Frame) -> Result<QueryFrame, Error> {
        same_size(bary_lod, face)?;
        Ok(QueryFrame {
            width: face.width,
            height: face.height,
            pixels: bary_lod
                .pixels
                .iter()
                .zip(&face.pixels)
                .map(|(&q, &f)| Query::from_readback(q, f))
                .collect(),
        })
    }

    /// The query at `(x, y)`, `None` outside or where no face was drawn.
    pub fn get(&self, x: u32, y: u32) -> Option<Query> {
        if x >= self.width || y >= self.height {
            return None;
        }
        self.pixels
            .get((y * self.width + x) as usize)
            .copied()
            .flatten()
    }
}

/// Per pixel, what the hardware path filtered there (the face, the interpolated 4D coordinate
/// and the lod), or `None` where no face was drawn (a renderer's `render_coords_offscreen`).
#[derive(Debug, Clone, PartialEq)]
pub struct CoordFrame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top row.
    pub pixels: Vec<Option<CoordQuery>>,
}

impl CoordFrame {
    /// The coordinates of the hardware path's two query draws, pixel by pixel
    /// ([`CoordQuery::from_readback`], `mips` as the render's): `coord` the `fs_hw_query`
    /// frame, `face_lod` the `fs_hw_face` one. Errors: [`Error::LengthMismatch`] when their
    /// sizes differ.
    pub fn from_readback(coord: &Frame, face_lod: &Frame, mips: bool) -> Result<CoordFrame, Error> {
        same_size(coord, face_lod)?;
        Ok(CoordFrame {
            width: face_lod.width,
            height: face_lod.height,
            pixels: coord
                .pixels
                .iter()
                .zip(&face_lod.pixels)
                .map(|(&c, &f)| CoordQuery::from_readback(c, f, mips))
                .collect(),
        })
    }

    /// The coordinate at `(x, y)`, `None` outside or where no face was drawn.
    pub fn get(&self, x: u32, y: u32) -> Option<CoordQuery> {
        if x >= self.width || y >= self.height {
            return None;
        }
        self.pixels
            .get((y * self.width + x) as usize)
            .copied()
            .flatten()
    }
}

fn same_size(a: &Frame, b: &Frame) -> Result<(), Error> {
    if (a.width, a.height) != (b.width, b.height) || a.pixels.len() != b.pixels.len() {
        return Err(Error::LengthMismatch {
            what: "query readback pixels",
            expected: a.pixels.len(),
            actual: b.pixels.len(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_path_reads_back_what_it_filters() {
        let hw = GpuPath::Hardware(meshcolors::TexelFormat::Rgba8Unorm);
        assert!(check_readback(GpuPath::Exact, Filtered::Queries).is_ok());
        assert!(check_readback(hw, Filtered::Coords).is_ok());
        for (path, what, names) in [
            (hw, Filtered::Queries, "render_coords_offscreen"),
            (GpuPath::Exact, Filtered::Coords, "render_queries_offscreen"),
        ] {
            match check_readback(path, what) {
                Err(Error::Unsupported(m)) => assert!(m.contains(names), "{m}"),
                other => panic!("{path:?} {what:?}: {other:?}"),
            }
        }
    }
    use alloc::vec;

    fn frame(pixels: Vec<Color>) -> Frame {
        Frame {
            width: pixels.len() as u32,
            height: 1,
            pixels,
        }
    }

    #[test]
    fn to_rgba8_encodes_srgb_and_keeps_alpha_linear() {
        let f = frame(vec![
            Color::new(0.0, 1.0, 2.0, -1.0),
            // Linear 0.5 is sRGB 0.73536, 187.5 codes: 188; alpha 0.5 stays 128.
            Color::new(0.5, 0.5, 0.5, 0.5),
            Color::new(f32::NAN, 0.0031308, 0.0, f32::NAN),
        ]);
        // 0.0031308 * 12.92 * 255 = 10.31: code 10 (the curve's linear toe).
        assert_eq!(
            f.to_rgba8(),
            [0, 255, 255, 0, 188, 188, 188, 128, 0, 10, 0, 0]
        );
        assert_eq!(
            f.to_rgba8_linear(),
            [0, 255, 255, 0, 128, 128, 128, 128, 0, 1, 0, 0]
        );
        assert_eq!(f.get(1, 0), Some(Color::splat(0.5)));
        assert_eq!(f.get(3, 0), None);
        assert_eq!(f.get(0, 1), None);
    }

    #[test]
    fn srgb_readbacks_decode_to_linear_and_encode_back_to_their_bytes() {
        let bytes: Vec<u8> = (0..=255u8).flat_map(|c| [c, 255 - c, c / 2, c]).collect();
        let f = Frame::from_rows(256, 1, ReadbackFormat::Rgba8UnormSrgb, &bytes, 1024).unwrap();
        assert_eq!(f.to_rgba8(), bytes);
        assert_eq!(f.get(255, 0).unwrap().x, 1.0);
        // BGRA swaps red and blue.
        let g = Frame::from_rows(256, 1, ReadbackFormat::Bgra8UnormSrgb, &bytes, 1024).unwrap();
        assert_eq!(g.get(10, 0).unwrap().z, f.get(10, 0).unwrap().x);
        let lin = Frame::from_rows(256, 1, ReadbackFormat::Rgba8Unorm, &bytes, 1024).unwrap();
        assert_eq!(lin.to_rgba8_linear(), bytes);
    }

    #[test]
    fn rows_skip_their_padding_and_short_input_is_an_error() {
        // Two rows of one Rgba32Float pixel, padded to 32 bytes a row.
        let mut bytes = vec![0u8; 48];
        for (i, v) in [1.0f32, 2.0, 3.0, 4.0].iter().enumerate() {
            bytes[4 * i..][..4].copy_from_slice(&v.to_le_bytes());
            bytes[32 + 4 * i..][..4].copy_from_slice(&(v * 10.0).to_le_bytes());
        }
        let f = Frame::from_rows(1, 2, ReadbackFormat::Rgba32Float, &bytes, 32).unwrap();
        assert_eq!(
            f.pixels,
            [
                Color::new(1.0, 2.0, 3.0, 4.0),
                Color::new(10.0, 20.0, 30.0, 40.0)
            ]
        );
        let half = [0x00, 0x3c, 0x00, 0xc0, 0x55, 0x35, 0x00, 0x7c];
        let h = Frame::from_rows(1, 1, ReadbackFormat::Rgba16Float, &half, 8).unwrap();
        assert_eq!(
            h.pixels,
            [Color::new(1.0, -2.0, 0.333_251_95, f32::INFINITY)]
        );
        assert!(matches!(
            Frame::from_rows(1, 2, ReadbackFormat::Rgba32Float, &bytes[..40], 32),
            Err(Error::LengthMismatch {
                expected: 48,
                actual: 40,
                ..
            })
        ));
        assert!(matches!(
            Frame::from_rows(2, 1, ReadbackFormat::Rgba32Float, &bytes, 16),
            Err(Error::LengthMismatch {
                expected: 32,
                actual: 16,
                ..
            })
        ));
    }

    #[test]
    fn query_frames_decode_pixel_by_pixel() {
        let q = frame(vec![Color::new(0.5, 0.25, 0.25, 1.5), Color::ZERO]);
        let f = frame(vec![
            Color::new(3.0, 0.0, 0.0, 1.0),
            Color::new(0.0, 0.0, 0.0, -1.0),
        ]);
        let qf = QueryFrame::from_readback(&q, &f).unwrap();
        assert_eq!(
            qf.pixels,
            [Some(Query::new(3, [0.5, 0.25, 0.25], 1.5)), None]
        );
        assert_eq!(qf.get(0, 0), Some(Query::new(3, [0.5, 0.25, 0.25], 1.5)));
        let fl = frame(vec![
            Color::new(3.0, 2.5, 0.0, 1.0),
            Color::new(0.0, 0.0, 0.0, -1.0),
        ]);
        let cf = CoordFrame::from_readback(&q, &fl, true).unwrap();
        assert_eq!(cf.get(0, 0).map(|c| (c.face, c.lod)), Some((3, 2.5)));
        assert_eq!(cf.get(1, 0), None);
        let no_mips = CoordFrame::from_readback(&q, &fl, false).unwrap();
        assert_eq!(no_mips.get(0, 0).unwrap().lod, f32::NEG_INFINITY);
        assert!(matches!(
            QueryFrame::from_readback(&q, &frame(vec![Color::ZERO])),
            Err(Error::LengthMismatch { .. })
        ));
    }
}
