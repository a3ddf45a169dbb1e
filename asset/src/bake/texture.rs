//! Source textures as baking and reference renders read them: RGBA8 images decoded to linear
//! `f32`, read bilinearly with their wrap mode ([`LinearTexture`]), and a box-filtered mip
//! pyramid read trilinearly at a footprint ([`MipTexture`]), as texture hardware reads a UV
//! texture.
//!
//! # Conventions
//! - Texel `(x, y)` (row `y` from the top, as [`Image`] stores it) has its centre at
//!   `u = (x + 0.5) / W`, `v = (y + 0.5) / H`: the convention of glTF, OpenGL and Vulkan.
//! - sRGB-encoded channels are decoded to linear *before* filtering (what an `*_SRGB` texture
//!   format does); alpha is always linear (`a / 255`).
//! - Coordinates are `f64` and so is the filter arithmetic; the texels are the decoded `f32`
//!   values. Bilinear filtering is `lerp(lerp(t00, t10, fx), lerp(t01, t11, fx), fy)` with
//!   `lerp(a, b, t) = a + (b - a) t`, so a constant texture reads back exactly its texel value.

use std::sync::OnceLock;

use glam::{DVec2, DVec4, Vec4};
use meshcolors::Limits;

use super::BakeError;
use crate::{Image, Wrap};

/// The sRGB transfer function's inverse for an 8-bit code: `c / 255` decoded to linear.
fn decode(c: u8) -> f64 {
    let s = f64::from(c) / 255.0;
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// The 256 decoded sRGB codes, rounded once from `f64` to `f32`.
///
/// Why this is the same table on every platform although `powf` comes from the platform's
/// libm: the `f64` result is within a few `f64` ulps (about `1e-15` relative) of the exact
/// value, and a test (`srgb_table_is_far_from_f32_rounding_boundaries`) checks that each of the
/// 256 exact values is at least `1e-12` (relative) away from a point where rounding to `f32`
/// changes, so no platform's `powf` can round differently.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| core::array::from_fn(|c| decode(c as u8) as f32))
}

/// An 8-bit sRGB code decoded to linear (`0 -> 0.0`, `255 -> 1.0`).
pub fn srgb8_to_linear(code: u8) -> f32 {
    srgb_table()[code as usize]
}

/// A linear value encoded as an 8-bit sRGB code: clamped to `[0, 1]` (NaN gives 0), encoded
/// with the sRGB transfer function in `f64`, rounded to nearest. Decoding the result with
/// [`srgb8_to_linear`] gives back the code's value, so `encode(decode(c)) == c` for every code.
pub fn linear_to_srgb8(linear: f32) -> u8 {
    let x = if linear.is_nan() {
        0.0
    } else {
        f64::from(linear).clamp(0.0, 1.0)
    };
    let s = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8
}

/// A linear value in `[0, 1]` (clamped, NaN gives 0) as an 8-bit code, rounded to nearest:
/// the alpha channel, and the color channels of a texture that is not sRGB-encoded.
pub fn linear_to_unorm8(linear: f32) -> u8 {
    let x = if linear.is_nan() {
        0.0
    } else {
        f64::from(linear).clamp(0.0, 1.0)
    };
    (x * 255.0 + 0.5).floor() as u8
}

/// `x.floor()` without a call into libm on targets without a rounding instruction (the
/// x86-64 baseline): exact for every finite `x` (beyond `2^52` every `f64` is an integer).
#[inline]
fn floor(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let t = x as i64 as f64;
        if t > x { t - 1.0 } else { t }
    } else {
        x
    }
}

/// One texture coordinate wrapped onto `0..n` texels.
#[inline]
fn wrap_index(wrap: Wrap, x: f64, n: u32) -> usize {
    let nf = f64::from(n);
    let i = match wrap {
        Wrap::Repeat => x.rem_euclid(nf),
        Wrap::MirroredRepeat => {
            let m = x.rem_euclid(2.0 * nf);
            if m >= nf { 2.0 * nf - 1.0 - m } else { m }
        }
        Wrap::ClampToEdge => x.clamp(0.0, nf - 1.0),
    };
    // `rem_euclid` of a huge coordinate can round up to `n` itself; keep it in range.
    (i as usize).min(n as usize - 1)
}

/// An image decoded to linear RGBA `f32`, with the wrap mode it is read with.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearTexture {
    width: u32,
    height: u32,
    wrap: [Wrap; 2],
    texels: Vec<Vec4>,
}

impl LinearTexture {
    /// Decodes `image` (sRGB channels to linear when [`Image::srgb`]; alpha linear).
    ///
    /// Errors: [`BakeError::BadImage`] for an image with a zero side or whose texel count is
    /// not `width * height`; [`BakeError::Core`] ([`meshcolors::Error::TooLarge`]) when the
    /// decoded texels (16 bytes each) exceed `limits`.
    pub fn from_image(image: &Image, wrap: [Wrap; 2], limits: &Limits) -> Result<Self, BakeError> {
        let bad = |reason: String| BakeError::BadImage {
            name: image.name.clone(),
            reason,
        };
        if image.width == 0 || image.height == 0 {
            return Err(bad(format!("size {}x{}", image.width, image.height)));
        }
        let n = u64::from(image.width) * u64::from(image.height);
        if image.texels.len() as u64 != n {
            return Err(bad(format!(
                "{} texels for {}x{}",
                image.texels.len(),
                image.width,
                image.height
            )));
        }
        let mut texels: Vec<Vec4> = limits.vec_with_capacity("decoded texture (bytes)", n)?;
        let table = srgb_table();
        let lin = |c: u8| f32::from(c) / 255.0;
        texels.extend(image.texels.iter().map(|&[r, g, b, a]| {
            if image.srgb {
                Vec4::new(
                    table[r as usize],
                    table[g as usize],
                    table[b as usize],
                    lin(a),
                )
            } else {
                Vec4::new(lin(r), lin(g), lin(b), lin(a))
            }
        }));
        Ok(LinearTexture {
            width: image.width,
            height: image.height,
            wrap,
            texels,
        })
    }

    /// A texture of the given linear texels, row-major from the top row.
    ///
    /// Errors: [`BakeError::BadImage`] (named `name`) for a zero side, a texel count that is
    /// not `width * height`, or a texel that is not finite.
    pub fn from_linear(
        name: &str,
        width: u32,
        height: u32,
        wrap: [Wrap; 2],
        texels: Vec<Vec4>,
    ) -> Result<Self, BakeError> {
        let bad = |reason: String| BakeError::BadImage {
            name: name.to_string(),
            reason,
        };
        if width == 0 || height == 0 {
            return Err(bad(format!("size {width}x{height}")));
        }
        if texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(bad(format!("{} texels for {width}x{height}", texels.len())));
        }
        if let Some(n) = texels.iter().position(|t| !t.is_finite()) {
            return Err(bad(format!("texel {n} is not finite")));
        }
        Ok(LinearTexture {
            width,
            height,
            wrap,
            texels,
        })
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The wrap modes, `[u, v]`.
    pub fn wrap(&self) -> [Wrap; 2] {
        self.wrap
    }

    /// The decoded texels, row-major from the top row.
    pub fn texels(&self) -> &[Vec4] {
        &self.texels
    }

    /// Texel `(x, y)` after wrapping (any finite coordinates).
    #[inline]
    pub fn texel(&self, x: f64, y: f64) -> Vec4 {
        let xi = wrap_index(self.wrap[0], x, self.width);
        let yi = wrap_index(self.wrap[1], y, self.height);
        self.texels[yi * self.width as usize + xi]
    }

    /// Bilinear filtering at texture coordinates `uv` (finite; `v = 0` is the top row).
    #[inline]
    pub fn bilinear(&self, uv: DVec2) -> DVec4 {
        self.bilinear_texels(DVec2::new(
            uv.x * f64::from(self.width),
            uv.y * f64::from(self.height),
        ))
    }

    /// Bilinear filtering at a position in texel units (`(u W, v H)`), finite.
    #[inline]
    pub fn bilinear_texels(&self, p: DVec2) -> DVec4 {
        let x = p.x - 0.5;
        let y = p.y - 0.5;
        let (x0, y0) = (floor(x), floor(y));
        let (fx, fy) = (x - x0, y - y0);
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let [t00, t10, t01, t11] = if x0 >= 0.0 && y0 >= 0.0 && x0 + 1.0 < w && y0 + 1.0 < h {
            // All four texels inside: no wrapping (the common case).
            let n = y0 as usize * self.width as usize + x0 as usize;
            let row = self.width as usize;
            [n, n + 1, n + row, n + row + 1].map(|i| self.texels[i])
        } else {
            [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .map(|(dx, dy)| self.texel(x0 + dx, y0 + dy))
        };
        let lerp = |a: DVec4, b: DVec4, t: f64| a + (b - a) * t;
        let top = lerp(t00.as_dvec4(), t10.as_dvec4(), fx);
        let bottom = lerp(t01.as_dvec4(), t11.as_dvec4(), fx);
        lerp(top, bottom, fy)
    }

    /// The next coarser mip level: `max(1, W / 2) x max(1, H / 2)` (sides rounded down), each
    /// texel the mean of the 2x2 block it covers (indices clamped into the image, so a side of
    /// 1 averages the texels it has). Wrap modes are kept.
    fn half(&self) -> LinearTexture {
        let w = (self.width / 2).max(1);
        let h = (self.height / 2).max(1);
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        let at = |x: u32, y: u32| {
            let x = x.min(self.width - 1) as usize;
            let y = y.min(self.height - 1) as usize;
            self.texels[y * self.width as usize + x].as_dvec4()
        };
        for y in 0..h {
            for x in 0..w {
                let (x2, y2) = (2 * x, 2 * y);
                let s = at(x2, y2) + at(x2 + 1, y2) + at(x2, y2 + 1) + at(x2 + 1, y2 + 1);
                texels.push((s * 0.25).as_vec4());
            }
        }
        LinearTexture {
            width: w,
            height: h,
            wrap: self.wrap,
            texels,
        }
    }
}

/// A [`LinearTexture`] and its mip pyramid (2x2 box reductions down to 1x1), read trilinearly
/// at a screen-space footprint: the reference for a UV-textured mesh rendered by texture
/// hardware.
#[derive(Debug, Clone, PartialEq)]
pub struct MipTexture {
    levels: Vec<LinearTexture>,
}

impl MipTexture {
    /// The pyramid of `base`. Its memory (4/3 of `base`'s) is checked against `limits`.
    ///
    /// Errors: [`BakeError::Core`] ([`meshcolors::Error::TooLarge`]) over `limits`.
    pub fn new(base: LinearTexture, limits: &Limits) -> Result<Self, BakeError> {
        let n = base.texels.len() as u64;
        limits.check("texture mip pyramid (bytes)", n + n / 3 + 64, 16)?;
        let mut levels = vec![base];
        while let Some(last) = levels.last()
            && (last.width > 1 || last.height > 1)
        {
            let next = last.half();
            levels.push(next);
        }
        Ok(MipTexture { levels })
    }

    /// The levels, finest first.
    pub fn levels(&self) -> &[LinearTexture] {
        &self.levels
    }

    /// The level of detail of a footprint: `log2` of the longer of `duv_dx` and `duv_dy`
    /// measured in texels of the finest level (what texture hardware computes, without
    /// anisotropy); `-inf` for a zero footprint.
    pub fn lod(&self, duv_dx: DVec2, duv_dy: DVec2) -> f64 {
        let base = &self.levels[0];
        let s = DVec2::new(f64::from(base.width), f64::from(base.height));
        let a = (duv_dx * s).length_squared();
        let b = (duv_dy * s).length_squared();
        0.5 * a.max(b).log2()
    }

    /// Trilinear filtering at `uv` (finite) for the footprint `duv_dx`, `duv_dy` (the
    /// screen-space derivatives of `uv`): bilinear in levels `floor(lod)` and `floor(lod) + 1`,
    /// blended by the fraction, `lod` ([`MipTexture::lod`]) clamped to the pyramid. A NaN
    /// footprint reads the finest level.
    pub fn trilinear(&self, uv: DVec2, duv_dx: DVec2, duv_dy: DVec2) -> DVec4 {
        let top = (self.levels.len() - 1) as f64;
        let lod = self.lod(duv_dx, duv_dy);
        let l = if lod > top {
            top
        } else if lod > 0.0 {
            lod
        } else {
            0.0
        };
        let m = l.floor();
        let t = l - m;
        let m = m as usize;
        let a = self.levels[m].bilinear(uv);
        if t == 0.0 || m + 1 >= self.levels.len() {
            return a;
        }
        let b = self.levels[m + 1].bilinear(uv);
        a + (b - a) * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The determinism argument of [`srgb_table`]: no exact decoded value lies within `1e-12`
    /// (relative) of a point where rounding to `f32` changes (the midpoint between two
    /// neighbouring `f32`), so a `powf` off by a few `f64` ulps rounds the same.
    #[test]
    fn srgb_table_is_far_from_f32_rounding_boundaries() {
        for c in 0..=255u8 {
            let x = decode(c);
            let f = x as f32;
            if x == 0.0 || x == 1.0 {
                assert_eq!(f64::from(f), x);
                continue;
            }
            let up = f64::from(f32::from_bits(f.to_bits() + 1));
            let down = f64::from(f32::from_bits(f.to_bits() - 1));
            let f = f64::from(f);
            let boundary = [(f + up) / 2.0, (f + down) / 2.0];
            for b in boundary {
                assert!(
                    ((x - b) / x).abs() > 1e-12,
                    "code {c}: {x} is near the rounding boundary {b}"
                );
            }
        }
    }

    #[test]
    fn floor_matches_std_everywhere() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999,
            -2.999,
            1e15 + 0.5,
            -1e15 - 0.5,
            4.6e18,
            -4.6e18,
            1e300,
            -1e300,
        ] {
            assert_eq!(floor(x), x.floor(), "{x}");
        }
    }

    #[test]
    fn srgb_round_trips_every_code() {
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb8_to_linear(c)), c, "code {c}");
            assert_eq!(linear_to_unorm8(f32::from(c) / 255.0), c);
        }
        assert_eq!(srgb8_to_linear(0), 0.0);
        assert_eq!(srgb8_to_linear(255), 1.0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(-1.0), 0);
    }

    fn tex(wrap: [Wrap; 2]) -> LinearTexture {
        // 4x2 texels, value = x + 10 y in red.
        let texels = (0..8)
            .map(|n| Vec4::new((n % 4) as f32 + 10.0 * (n / 4) as f32, 0.0, 0.0, 1.0))
            .collect();
        LinearTexture::from_linear("t", 4, 2, wrap, texels).unwrap()
    }

    #[test]
    fn wrap_modes_pick_the_documented_texel() {
        let r = tex([Wrap::Repeat; 2]);
        assert_eq!(r.texel(-1.0, 0.0).x, 3.0);
        assert_eq!(r.texel(4.0, 3.0).x, 10.0);
        let m = tex([Wrap::MirroredRepeat; 2]);
        assert_eq!(m.texel(-1.0, 0.0).x, 0.0);
        assert_eq!(m.texel(4.0, 0.0).x, 3.0);
        assert_eq!(m.texel(5.0, 2.0).x, 12.0);
        let c = tex([Wrap::ClampToEdge; 2]);
        assert_eq!(c.texel(-7.0, 9.0).x, 10.0);
        assert_eq!(c.texel(1e30, -1e30).x, 3.0);
        // Huge coordinates stay in range for every mode.
        for w in [Wrap::Repeat, Wrap::MirroredRepeat] {
            let t = tex([w; 2]);
            assert!(t.texel(1e300, -1e300).x.is_finite());
        }
    }

    #[test]
    fn bilinear_reproduces_texel_centres_and_interpolates_between_them() {
        let t = tex([Wrap::ClampToEdge; 2]);
        // The centre of texel (1, 0) is u = 1.5 / 4, v = 0.5 / 2.
        assert_eq!(t.bilinear(DVec2::new(1.5 / 4.0, 0.25)).x, 1.0);
        // Halfway between texels (1, 0), (2, 0), (1, 1), (2, 1): (1 + 2 + 11 + 12) / 4.
        assert_eq!(t.bilinear(DVec2::new(0.5, 0.5)).x, 6.5);
        // Repeat blends the last and first columns at u = 0.
        let r = tex([Wrap::Repeat; 2]);
        assert_eq!(r.bilinear(DVec2::new(0.0, 0.25)).x, 1.5);
    }

    #[test]
    fn mip_pyramid_averages_and_trilinear_blends() {
        let t = tex([Wrap::ClampToEdge; 2]);
        let m = MipTexture::new(t, &Limits::DEFAULT).unwrap();
        assert_eq!(m.levels().len(), 3);
        assert_eq!(m.levels()[1].texels()[0].x, (0.0 + 1.0 + 10.0 + 11.0) / 4.0);
        assert_eq!(m.levels()[2].width(), 1);
        let uv = DVec2::new(0.5, 0.5);
        // A footprint of one texel reads level 0; of two texels, level 1.
        let one = DVec2::new(0.25, 0.0);
        assert_eq!(
            m.trilinear(uv, one, DVec2::ZERO),
            m.levels()[0].bilinear(uv)
        );
        assert_eq!(
            m.trilinear(uv, one * 2.0, DVec2::ZERO),
            m.levels()[1].bilinear(uv)
        );
        let mid = m.trilinear(uv, one * 2f64.sqrt(), DVec2::ZERO);
        let want = (m.levels()[0].bilinear(uv) + m.levels()[1].bilinear(uv)) * 0.5;
        assert!((mid - want).abs().max_element() < 1e-12);
    }

    #[test]
    fn bad_images_are_typed_errors() {
        let img = Image {
            name: "x.png".into(),
            width: 2,
            height: 2,
            texels: vec![[0; 4]; 3],
            srgb: true,
        };
        let e = LinearTexture::from_image(&img, [Wrap::Repeat; 2], &Limits::DEFAULT).unwrap_err();
        assert!(matches!(e, BakeError::BadImage { .. }), "{e}");
        let e =
            LinearTexture::from_linear("n", 1, 1, [Wrap::Repeat; 2], vec![Vec4::NAN]).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        let small = Limits { max_bytes: 32 };
        let img = Image {
            texels: vec![[0; 4]; 4],
            ..img
        };
        let e = LinearTexture::from_image(&img, [Wrap::Repeat; 2], &small).unwrap_err();
        assert!(
            matches!(
                e,
                BakeError::Core(meshcolors::Error::TooLarge { size: 64, .. })
            ),
            "{e}"
        );
    }
}
