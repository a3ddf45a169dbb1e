//! Export: mesh colors back into a UV texture, for engines without mesh colors.
//!
//! # What a texel gets
//! Each face's UV triangle is rasterized into a `size x size` texture (`v = 0` the top row,
//! texel `(x, y)` centred at `((x + 0.5) / size, (y + 0.5) / size)`, as [`crate::Image`]):
//! - **Coverage is conservative**: a texel is covered when the triangle's interior meets the
//!   texel's square, not only when it contains the centre, so that bilinear reads inside the
//!   triangle never see an unwritten texel. A texel covered by several faces shows the face
//!   nearest to its centre (the one containing it, if any; ties to the lower face).
//! - **The value is the exact filter** ([`meshcolors::filter::sample`]) at the centre's
//!   barycentrics, or, for a centre outside the face, at the face's point closest to the
//!   centre (the barycentrics clamped into the face). [`ExportFilter::Finest`] (the default)
//!   reads the finest level linearly. [`ExportFilter::Footprint`] filters trilinearly at the
//!   level of detail of the texel's footprint on the face (`lod_from_footprint` of the
//!   barycentrics' derivatives per texel, constant on a face), the mip levels a renderer would
//!   read: for a texture much coarser than the mesh colors, where reading the finest level
//!   would alias.
//!
//!   Why the finest level by default: the footprint's level is isotropic in the lattice and
//!   takes the texel's longer side, and each mip level is hat-filtered, so it blurs more than
//!   a texture of that size needs. Measured on the conformance bake report's globe (mesh
//!   colors at R = 64 baked from a 256 x 256 texture, exported at 256 x 256): PSNR 34.7 dB
//!   against the source with the finest level, 21.6 dB with the footprint's.
//! - **Gutters**: `gutter` passes of dilation outwards, each giving every empty texel with a
//!   written 8-neighbour the mean of those neighbours, so that bilinear and mip reads across a
//!   UV island's border blend with the island's own colors, not the background.
//! - Texels neither covered nor in a gutter are transparent black.
//!
//! UVs outside `[0, 1]` are not wrapped: the part of a face outside the texture is left out
//! (counted in [`ExportStats::faces_clipped`]). Overlapping UVs (a texel inside several faces)
//! are counted in [`ExportStats::overlapping_texels`]: such a texture cannot hold both.
//!
//! The result is linear `f32` ([`ExportedTexture::linear`]); [`ExportedTexture::to_srgb8`]
//! encodes it as 8-bit sRGB (alpha linear), [`ExportedTexture::save_png`] writes that as a PNG.

mod coverage;

use std::path::Path;

use glam::{DVec2, Vec2, Vec4};
use meshcolors::{Filter, Limits, MipChain, Query, filter};

use crate::bake::par;
use crate::bake::texture::{linear_to_srgb8, linear_to_unorm8};
use coverage::{Coverage, FaceCoverage};

/// The largest texture side [`export_texture`] writes.
pub const MAX_SIZE: u32 = 16384;

/// [`ExportedTexture::face`] of a texel no face covers.
pub const NO_FACE: u32 = coverage::NONE;

/// Bytes held per texel while exporting (value, masks, face, barycentrics, distance).
const BYTES_PER_TEXEL: u64 = 16 + 1 + 1 + 4 + 12 + 8 + 1;

/// How a covered texel reads the mesh colors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExportFilter {
    /// Linear, at the finest level.
    #[default]
    Finest,
    /// Trilinear, at the level of detail of the texel's footprint on the face.
    Footprint,
}

/// How to export.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    /// Width and height in texels, `1 ..=` [`MAX_SIZE`]. Default 1024.
    pub size: u32,
    /// Texels of dilation around every UV island. Default 4.
    pub gutter: u32,
    /// How covered texels read the mesh colors. Default [`ExportFilter::Finest`].
    pub filter: ExportFilter,
    /// Threads (`0`: the machine's available parallelism); the result does not depend on it.
    pub threads: usize,
    /// The export's memory (about 43 bytes a texel) is checked against these.
    pub limits: Limits,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            size: 1024,
            gutter: 4,
            filter: ExportFilter::default(),
            threads: 0,
            limits: Limits::DEFAULT,
        }
    }
}

/// What an export did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExportStats {
    /// Texels some face covers.
    pub covered_texels: u64,
    /// Texels written by the gutter's dilation.
    pub gutter_texels: u64,
    /// Texels whose centre lies strictly inside more than one face (overlapping UVs).
    pub overlapping_texels: u64,
    /// Faces without UVs (not in the texture).
    pub faces_without_uvs: u32,
    /// Faces whose UV triangle has no area (not in the texture).
    pub faces_degenerate: u32,
    /// Faces partly outside `[0, 1]^2` (that part is not in the texture).
    pub faces_clipped: u32,
    /// Faces wholly outside `[0, 1]^2` (not in the texture).
    pub faces_outside: u32,
}

/// A texture exported from mesh colors.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedTexture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Linear RGBA per texel, row-major from the top row; transparent black where nothing
    /// was written.
    pub linear: Vec<[f32; 4]>,
    /// Whether a face covers the texel.
    pub covered: Vec<bool>,
    /// Whether the gutter's dilation wrote the texel.
    pub gutter: Vec<bool>,
    /// The face a covered texel shows, [`NO_FACE`] elsewhere.
    pub face: Vec<u32>,
    /// What was done.
    pub stats: ExportStats,
}

/// What can go wrong in an export. Nothing panics on bad input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// The core refused: the texture over the [`Limits`], a query the filter rejects.
    #[error(transparent)]
    Core(#[from] meshcolors::Error),
    /// A texture side of 0 or over [`MAX_SIZE`].
    #[error("texture size {size}: must be 1..={max}", max = MAX_SIZE)]
    InvalidSize {
        /// The size asked for.
        size: u32,
    },
    /// Not one UV entry per face of the mesh colors.
    #[error("{actual} UV entries for {expected} faces")]
    LengthMismatch {
        /// The face count.
        expected: usize,
        /// The UV entries.
        actual: usize,
    },
    /// A face's texture coordinate is NaN or infinite.
    #[error("face {face}: the texture coordinate of corner {corner} is not finite")]
    NonFiniteUv {
        /// The face.
        face: u32,
        /// Its corner, 0 to 2.
        corner: u8,
    },
    /// No face has UVs: there is nothing to export.
    #[error("no face has UVs")]
    NoUvs,
    /// Two textures of different sizes compared.
    #[error("texture sizes differ: {expected:?} and {actual:?}")]
    SizeMismatch {
        /// The exported texture's `(width, height)`.
        expected: (u32, u32),
        /// The other's.
        actual: (u32, u32),
    },
    /// A file could not be written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        message: String,
    },
}

/// Rasterizes `colors` into a UV texture through `uvs` (one entry per face, `None` for a face
/// without UVs), as the [module docs](self) describe.
///
/// Errors: [`ExportError`]: a size of 0 or over [`MAX_SIZE`], a UV list of the wrong length,
/// a non-finite UV, no UVs at all, the texture's memory over `options.limits`.
pub fn export_texture(
    colors: &MipChain,
    uvs: &[Option<[Vec2; 3]>],
    options: &ExportOptions,
) -> Result<ExportedTexture, ExportError> {
    let size = options.size;
    if size == 0 || size > MAX_SIZE {
        return Err(ExportError::InvalidSize { size });
    }
    let nf = colors.topology().face_count() as usize;
    if uvs.len() != nf {
        return Err(ExportError::LengthMismatch {
            expected: nf,
            actual: uvs.len(),
        });
    }
    for (f, uv) in uvs.iter().enumerate() {
        if let Some(uv) = uv
            && let Some(k) = uv.iter().position(|p| !p.is_finite())
        {
            return Err(ExportError::NonFiniteUv {
                face: f as u32,
                corner: k as u8,
            });
        }
    }
    if uvs.iter().all(Option::is_none) {
        return Err(ExportError::NoUvs);
    }
    let n = u64::from(size) * u64::from(size);
    options
        .limits
        .check("exported texture (bytes)", n, BYTES_PER_TEXEL)?;

    let mut stats = ExportStats::default();
    let mut cover = Coverage::new(size);
    // Per face: the filter's level of detail (constant on a face: UVs are affine in it).
    let mut lods = vec![f32::NEG_INFINITY; nf];
    for (f, uv) in uvs.iter().enumerate() {
        let Some(uv) = uv else {
            stats.faces_without_uvs += 1;
            continue;
        };
        match cover.add(f as u32, *uv) {
            FaceCoverage::Degenerate => stats.faces_degenerate += 1,
            FaceCoverage::Outside => stats.faces_outside += 1,
            FaceCoverage::Covered { clipped } => stats.faces_clipped += u32::from(clipped),
        }
        if options.filter == ExportFilter::Footprint {
            lods[f] = footprint_lod(colors, f as u32, uv, size);
        }
    }
    stats.overlapping_texels = cover.overlapping();

    let filter_kind = match options.filter {
        ExportFilter::Finest => Filter::Linear,
        ExportFilter::Footprint => Filter::Trilinear,
    };
    let width = size as usize;
    // Rows in parallel; each texel depends on its own query only.
    let rows: Vec<Result<Vec<[f32; 4]>, meshcolors::Error>> =
        par::map(size as usize, options.threads, |y| {
            let mut row = Vec::with_capacity(width);
            for x in 0..width {
                let t = y * width + x;
                let f = cover.face[t];
                if f == NO_FACE {
                    row.push([0.0; 4]);
                    continue;
                }
                let q = Query::new(f, cover.bary[t], lods[f as usize]);
                row.push(filter::sample(colors, filter_kind, &q)?.to_array());
            }
            Ok(row)
        });
    let mut linear = Vec::with_capacity(n as usize);
    for row in rows {
        linear.extend(row?);
    }
    let covered: Vec<bool> = cover.face.iter().map(|&f| f != NO_FACE).collect();
    stats.covered_texels = covered.iter().filter(|&&c| c).count() as u64;
    let mut filled = covered.clone();
    let mut gutter = vec![false; n as usize];
    stats.gutter_texels = dilate(
        size as usize,
        &mut linear,
        &mut filled,
        &mut gutter,
        options.gutter,
    );
    Ok(ExportedTexture {
        width: size,
        height: size,
        linear,
        covered,
        gutter,
        face: cover.face,
        stats,
    })
}

/// The level of detail of one texel's footprint on face `f`: the barycentrics' derivatives per
/// texel, `d(b1, b2)/dx` and `d(b1, b2)/dy`, are the columns of the inverse of the UV
/// triangle's edge matrix in texels.
fn footprint_lod(colors: &MipChain, f: u32, uv: &[Vec2; 3], size: u32) -> f32 {
    let s = f64::from(size);
    let p = uv.map(|q| q.as_dvec2() * s);
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let det = e1.perp_dot(e2);
    if det == 0.0 || !det.is_finite() {
        return f32::NEG_INFINITY;
    }
    // [e1 e2]^-1 = [[e2.y, -e2.x], [-e1.y, e1.x]] / det.
    let dx = DVec2::new(e2.y, -e1.y) / det;
    let dy = DVec2::new(-e2.x, e1.x) / det;
    filter::lod_from_footprint(
        colors.resolution(f),
        [dx.x as f32, dx.y as f32],
        [dy.x as f32, dy.y as f32],
    )
}

/// Up to `passes` rounds of dilation: each empty texel with a filled 8-neighbour becomes the
/// mean of those neighbours (in a fixed order) and is marked in `gutter`. Returns the texels
/// written. Each round reads only the previous rounds' texels, so the result does not depend
/// on the order texels are visited.
fn dilate(
    size: usize,
    linear: &mut [[f32; 4]],
    filled: &mut [bool],
    gutter: &mut [bool],
    passes: u32,
) -> u64 {
    let neighbours = |t: usize| {
        let (x, y) = ((t % size) as i64, (t / size) as i64);
        let s = size as i64;
        (-1..=1i64)
            .flat_map(move |dy| (-1..=1i64).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| (nx, ny) != (x, y) && nx >= 0 && ny >= 0 && nx < s && ny < s)
            .map(move |(nx, ny)| ny as usize * size + nx as usize)
    };
    // The empty texels beside a filled one.
    let mut front: Vec<usize> = (0..filled.len())
        .filter(|&t| !filled[t] && neighbours(t).any(|n| filled[n]))
        .collect();
    let mut queued = vec![false; filled.len()];
    let mut written = 0u64;
    for _ in 0..passes {
        if front.is_empty() {
            break;
        }
        let values: Vec<[f32; 4]> = front
            .iter()
            .map(|&t| {
                let mut sum = Vec4::ZERO;
                let mut count = 0u32;
                for n in neighbours(t) {
                    if filled[n] {
                        sum += Vec4::from_array(linear[n]);
                        count += 1;
                    }
                }
                (sum / count as f32).to_array()
            })
            .collect();
        for (&t, v) in front.iter().zip(values) {
            linear[t] = v;
            filled[t] = true;
            gutter[t] = true;
        }
        written += front.len() as u64;
        let mut next = Vec::new();
        for &t in &front {
            for n in neighbours(t) {
                if !filled[n] && !queued[n] {
                    queued[n] = true;
                    next.push(n);
                }
            }
        }
        next.sort_unstable();
        for &t in &next {
            queued[t] = false;
        }
        front = next;
    }
    written
}

/// The error of an exported texture against a reference, over the texels a face covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureError {
    /// Texels compared.
    pub texels: u64,
    /// RMS of the RGB channel differences (linear).
    pub rms: f64,
    /// Largest RGB channel difference (linear).
    pub max: f64,
    /// `10 log10(1 / mse)` with a peak of 1 (linear RGB); infinite for identical textures.
    pub psnr_db: f64,
}

impl ExportedTexture {
    /// The texels as 8-bit RGBA: RGB encoded as sRGB, alpha linear (both rounded to nearest,
    /// clamped to `[0, 1]`); texels nothing wrote are `[0, 0, 0, 0]`.
    pub fn to_srgb8(&self) -> Vec<[u8; 4]> {
        self.linear
            .iter()
            .zip(self.covered.iter().zip(&self.gutter))
            .map(|(c, (&cov, &gut))| {
                if cov || gut {
                    [
                        linear_to_srgb8(c[0]),
                        linear_to_srgb8(c[1]),
                        linear_to_srgb8(c[2]),
                        linear_to_unorm8(c[3]),
                    ]
                } else {
                    [0; 4]
                }
            })
            .collect()
    }

    /// Writes [`ExportedTexture::to_srgb8`] as an 8-bit RGBA PNG at `path`.
    ///
    /// Errors: [`ExportError::Io`] naming the file when it cannot be encoded or written.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), ExportError> {
        let path = path.as_ref();
        let bytes: Vec<u8> = self.to_srgb8().into_iter().flatten().collect();
        image::save_buffer_with_format(
            path,
            &bytes,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .map_err(|e| ExportError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// The error of the covered texels against `reference` (linear RGBA of the same size,
    /// row-major from the top row, as [`crate::bake::texture::LinearTexture::texels`]):
    /// RGB channels only.
    ///
    /// Errors: [`ExportError::SizeMismatch`] when `reference` is not `width x height`.
    pub fn error_against(
        &self,
        reference: &crate::bake::texture::LinearTexture,
    ) -> Result<TextureError, ExportError> {
        if (reference.width(), reference.height()) != (self.width, self.height) {
            return Err(ExportError::SizeMismatch {
                expected: (self.width, self.height),
                actual: (reference.width(), reference.height()),
            });
        }
        let mut sum = 0.0f64;
        let mut max = 0.0f64;
        let mut texels = 0u64;
        for ((c, r), &cov) in self
            .linear
            .iter()
            .zip(reference.texels())
            .zip(&self.covered)
        {
            if !cov {
                continue;
            }
            texels += 1;
            for k in 0..3 {
                let d = f64::from(c[k]) - f64::from(r[k]);
                sum += d * d;
                max = max.max(d.abs());
            }
        }
        let mse = if texels > 0 {
            sum / (3 * texels) as f64
        } else {
            0.0
        };
        Ok(TextureError {
            texels,
            rms: mse.sqrt(),
            max,
            psnr_db: psnr(mse),
        })
    }
}

/// `10 log10(1 / mse)`: peak signal-to-noise ratio in dB for a peak of 1.
pub fn psnr(mse: f64) -> f64 {
    if mse > 0.0 {
        -10.0 * mse.log10()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilation_grows_islands_by_the_mean_of_their_neighbours() {
        // 5 x 5, one filled texel in the middle.
        let mut linear = vec![[0.0; 4]; 25];
        linear[12] = [1.0, 0.5, 0.25, 1.0];
        let mut filled = vec![false; 25];
        filled[12] = true;
        let mut gutter = vec![false; 25];
        let n = dilate(5, &mut linear, &mut filled, &mut gutter, 1);
        assert_eq!(n, 8);
        assert!(gutter.iter().filter(|&&g| g).count() == 8 && !gutter[12]);
        assert_eq!(linear[6], [1.0, 0.5, 0.25, 1.0]);
        assert!(!filled[0]);
        let n = dilate(5, &mut linear, &mut filled, &mut gutter, 5);
        // One more round fills the border; the rest stop early.
        assert_eq!(n, 16);
        assert!(filled.iter().all(|&f| f));
        assert_eq!(linear[0], [1.0, 0.5, 0.25, 1.0]);
    }
}
