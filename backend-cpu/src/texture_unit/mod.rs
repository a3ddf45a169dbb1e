//! A CPU model of the texture hardware filtering the seed's 2D layout
//! ([`meshcolors::layout`]): the hardware path ([`Path::Hardware`]) as a GPU computes it, so
//! that its cost in accuracy can be measured without a GPU and a GPU backend can be checked
//! against it.
//!
//! # Model
//! - **Texels** are what the texture holds: the layout is encoded to the format's bytes and
//!   decoded again, so every texel is quantised as the format quantises it.
//! - **Coordinates** come from [`TextureLayout::texel_coord_unchecked`], the formula every GPU
//!   shader replicates (non-normalised texels, centres at `+0.5`).
//! - **Bilinear weights** follow [`WeightRule`]: [`WeightRule::Lavapipe`] is the rule measured
//!   on lavapipe (bit-equal to its `Rgba8Unorm` results; see the rule's docs),
//!   [`WeightRule::SwiftShader`] the rule of SwiftShader as Chromium builds it (read from its
//!   source, measured bit-equal: `f32` weights and lerps, no 8-bit rounding), and
//!   [`WeightRule::FixedPoint`] a generic fixed-point unit (weights of `sub_texel_bits` bits,
//!   the exact four-texel sum rounded once), which no device has been measured to follow.
//! - **Addressing** clamps to the edge of the image (a weight-0 neighbour past a block's last
//!   row or column reads the edge texel).
//! - **Nearest** is hardware nearest on the layout. Under [`WeightRule::Lavapipe`] and
//!   [`WeightRule::SwiftShader`] it is texel `floor(u)` of the `f32` coordinate (measured; nearest has no weights to quantise); under
//!   [`WeightRule::FixedPoint`] `u - 0.5` is first rounded to the sub-texel grid. It picks the
//!   nearest texel centre (square cells), not the exact filter's sub-triangle rule. Its ties:
//!   a coordinate exactly between two texel centres (`u` an integer) goes to the texel with
//!   the *larger* coordinate under every rule (`floor(u) = u`; the fixed-point rounding is
//!   half up), in `x` and in `y`. Which sample that is depends on the face's axes (`i + 1`
//!   where the `i` axis steps `+x`, `i` where it steps `-x`), so it is not the exact filter's
//!   "smaller `j`, then smaller `i`" (tested by
//!   `hardware_nearest_ties_go_to_the_larger_texel_coordinate`). At the exact midpoint of a
//!   diagonal cell's diagonal the tie goes to the correction texel, and with fixed-point
//!   coordinates every point within half a sub-texel step of that midpoint rounds onto it.
//! - **Levels** follow [`meshcolors::filter::select_levels`], so a GPU shader can do the same.
//!   [`TrilinearMode::TwoLookups`] is the seed's trilinear: two bilinear lookups at the two
//!   levels' coordinates, each a finished (for UNORM: 8-bit) result, blended in `f32` with the
//!   exact `t`. [`TrilinearMode::SingleLookup`] models the seed's proposed hardware: one lookup
//!   with a 4D coordinate over non-halving levels; `t` is rounded to `mipmap_bits`, and on
//!   UNORM the two levels' exact fixed-point sums are blended before the one final rounding.
//! - **Scale-bias** ([`UnormStrategy::ScaleBias`]): the filtered value is decoded with
//!   [`meshcolors::layout::Decode`] in `f32`, as a shader would.
//!
//! Results are deterministic: integer arithmetic and `f32` in a fixed order (fused
//! multiply-adds are correctly rounded, so they are the same everywhere), `floor` from `libm`
//! ([`meshcolors::math`]), one query at a time.
//!
//! # Current state
//! Nearest, bilinear and both trilinear modes on every format, layout and precision, tested
//! in `texture_unit/tests.rs` (lattice read-back, seams, diagonal cells, single vs two
//! lookups, sub-texel steps, pages, the weight rules' roundings) and measured by
//! `examples/layout_report.rs`. Under [`WeightRule::Lavapipe`] it is bit-equal to lavapipe's
//! hardware path through wgpu and Vulkan on every format, and under
//! [`WeightRule::SwiftShader`] to SwiftShader's (Chromium's build). Anisotropic filtering
//! under the Vulkan specification's reference scheme, with and without the seed's proposed
//! probe clamp, is in [`anisotropic`] (a documented rule, not a measured device). Not
//! modelled: normalised coordinates (a GPU using them adds one
//! rounding of `uv / size`, exact when the texture's extent is a power of two, which is why
//! the GPU backends round it up), the rounding order of any filter unit other than
//! lavapipe's and SwiftShader's (measured) and threads.
//!
//! [`UnormStrategy::ScaleBias`]: meshcolors::UnormStrategy::ScaleBias

pub mod anisotropic;
pub mod calibrate;
#[cfg(test)]
mod tests;

use std::fmt::Write as _;
use std::sync::Arc;

use meshcolors::filter::select_levels;
use meshcolors::layout::{Decode, FaceFrame, TexelCoord, max_fitting_level};
use meshcolors::{
    Capabilities, Color, CoordQuery, Error, Filter, FilterPrecision, FilterSet, LayoutOptions,
    LevelPlacement, Limits, MipChain, Path, Query, Resolution, Sampler, SamplerInfo, TexelFormat,
    TextureLayout, Topology, math, validate_batch,
};

/// How trilinear filtering reads two levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TrilinearMode {
    /// Today's hardware, as the seed does it: two bilinear lookups and a shader `f32` lerp.
    TwoLookups,
    /// The seed's proposed hardware: one trilinear lookup with a 4D coordinate over
    /// non-halving levels, the mip blend rounded to `mipmap_bits`.
    SingleLookup,
}

impl TrilinearMode {
    /// Both modes.
    pub const ALL: [TrilinearMode; 2] = [TrilinearMode::TwoLookups, TrilinearMode::SingleLookup];

    /// `"two-lookups"` or `"single-lookup"`.
    pub const fn name(self) -> &'static str {
        match self {
            TrilinearMode::TwoLookups => "two-lookups",
            TrilinearMode::SingleLookup => "single-lookup",
        }
    }
}

/// How the texture unit weighs the texels it filters: the rounding rule of its filter.
///
/// Two devices have been measured: lavapipe (Mesa llvmpipe behind Vulkan) and SwiftShader
/// (Chromium's build); [`WeightRule::FixedPoint`] is a generic fixed-point unit for other
/// hardware. The rule a device follows is found by [`calibrate::calibrate`], never from its
/// name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WeightRule {
    /// lavapipe's rule, measured bit for bit (Mesa 22.3 llvmpipe; the wgpu and Vulkan
    /// hardware tests compare every `Rgba8Unorm` lookup's bits with it):
    /// - `Rgba8Unorm` linear: `s = u - 0.5` (in `f32`) is rounded to `b = sub_texel_bits`
    ///   fractional bits with ties to even; its integer part picks the cell, its fraction `w`
    ///   is the weight; `lerp(v0, v1, w) = (v0 (2^b - w) + v1 w + 2^(b-1)) >> b` on the 8-bit
    ///   texels, first along x for both rows, then along y, so the result is rounded to 8 bits
    ///   after each lerp (three roundings, not one). The 8-bit result `k` becomes
    ///   `k * (1/255)` in `f32` (a multiply by the `f32` reciprocal, as llvmpipe converts).
    /// - Float formats: `f32` weights, `a = s - floor s`, each lerp one fused multiply-add
    ///   `fma(a, t1 - t0, t0)` (llvmpipe's `lerp`), x then y.
    /// - Nearest (every format): texel `floor(u)` of the `f32` coordinate.
    ///
    /// Measured bit-equal on lavapipe for every format, filter (nearest, linear, trilinear as
    /// two lookups), packing, placement and UNORM strategy (`backend-wgpu/tests/hardware.rs`,
    /// `backend-vulkan/tests/hardware.rs`), with power-of-two texture extents. Every detail
    /// counts: dividing by 255 instead of multiplying by `f32(1/255)` changes the last bit of
    /// 76-95% of `Rgba8Unorm` results, and multiply-then-add instead of the fused lerp 20-28%
    /// of float results (1 ulp, up to 1.2e-7, each); rounding the four-texel sum once
    /// instead of after each lerp moves some results by one 8-bit step.
    ///
    /// Thought to match only lavapipe (and llvmpipe in OpenGL, which shares the sampler
    /// code); other GPUs have their own filter units.
    Lavapipe,
    /// A generic fixed-point unit, "`sub_texel_bits`-bit weights, single rounding": `u - 0.5`
    /// rounded to nearest (half up) on the sub-texel grid on every format, integer weights
    /// `(2^b - a)(2^b - c), a (2^b - c), ...`, and on `Rgba8Unorm` the exact weighted sum of
    /// the four 8-bit texels rounded once to 8 bits (half up), `k / 255`; float formats
    /// interpolate in `f32` with the quantised weights (multiply, then add). Nearest rounds
    /// `u - 0.5` to the grid first. This is the textbook reading of the Vulkan spec's
    /// `subTexelPrecisionBits` and how dedicated texture units are usually described
    /// (desktop GPUs report 8 bits); it has not been measured on any device, so which GPU
    /// it matches, if any, is unknown.
    FixedPoint,
    /// SwiftShader's rule (Google's Vulkan on the CPU) as Chromium builds it, with
    /// `SWIFTSHADER_HIGH_PRECISION_FILTERING` (`src/Vulkan/BUILD.gn`, `build_with_chromium`):
    /// every non-nearest lookup takes the 32-bit float filter (`SamplerCore::sampleTexture128`:
    /// `force32BitFiltering`, then `sampleFloatFilter` and `sampleFloat2D`).
    /// - Coordinates (`SamplerCore::address`, clamp to edge): the normalised coordinate is
    ///   clamped to `[0, 1)`, times the extent, minus `0.5`, all in `f32`; `floor` picks the
    ///   cell and the weight is the `f32` fraction `f = s - floor s`, not quantised: the
    ///   sub-texel bits do not enter (the device reports 8).
    /// - Each lerp is `t0 + f * (t1 - t0)`, a multiply and an add (not fused), x for both rows,
    ///   then y (`sampleFloat2D`'s blend).
    /// - `Rgba8Unorm`: a texel is read as the 16-bit value `k << 8` (`SamplerCore::sampleTexel`,
    ///   `UnpackLow` with zero), converted to `f32` exactly, filtered as above, and the result
    ///   multiplied by `f32(1 / 65280)` (`getComponentScale`: `0xFF00`). Scaling by 256 is exact
    ///   throughout, so this is the lerp on the bytes `k` as `f32`, times `f32(1/255)`: the
    ///   result is *not* rounded to 8 bits. Float formats: the same lerp on the `f32` texels.
    /// - Nearest (every format): texel `floor(u)`, as [`WeightRule::Lavapipe`] (the `Rgba8Unorm`
    ///   point sampler keeps the 16-bit path, whose 16-bit coordinate gives the same texel for
    ///   power-of-two extents; `k << 8` times `f32(1/65280)` is `k * f32(1/255)`).
    ///
    /// Read from SwiftShader's `src/Pipeline/SamplerCore.cpp` (upstream commit `7868bf37`,
    /// 2026-06-30; the revision inside a given Chromium may differ) and measured bit-equal on
    /// the SwiftShader of Debian's `chromium` 156.0.8078.149 ("SwiftShader Device (Subzero)",
    /// whose JIT does not contract multiply-adds) on every format, filter (nearest, linear,
    /// trilinear as two lookups), packing, placement and UNORM strategy: 20 000 queries each
    /// through wgpu and 6 000 through Vulkan (`backend-wgpu/tests/hardware.rs`,
    /// `backend-vulkan/tests/hardware.rs`), with power-of-two extents. Before this rule, the
    /// closest candidate ([`WeightRule::Lavapipe`] at 12 sub-texel bits) was up to about one
    /// 8-bit step off on many `Rgba8Unorm` results and its fused lerps 1-8 ulps off on the
    /// float formats (issue 11). A
    /// SwiftShader built without that define (the CMake build) filters `Rgba8Unorm` in 16-bit
    /// fixed point instead (`sampleQuad2D`, `bilinearInterpolate`: 16-bit weights from
    /// `MulHigh`), which this rule does not model and which has not been measured.
    SwiftShader,
}

impl WeightRule {
    /// `"lavapipe"`, `"fixed-point"` or `"swiftshader"`.
    pub const fn name(self) -> &'static str {
        match self {
            WeightRule::Lavapipe => "lavapipe",
            WeightRule::FixedPoint => "fixed-point",
            WeightRule::SwiftShader => "swiftshader",
        }
    }
}

/// A texture unit configuration: the layout it filters and how it filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TextureUnitConfig {
    /// The layout: packing, level placement, format, UNORM strategy, device limit.
    pub layout: LayoutOptions,
    /// How trilinear reads two levels.
    pub trilinear: TrilinearMode,
    /// Sub-texel and mip-blend precision.
    pub precision: FilterPrecision,
    /// The filter's rounding rule.
    pub weights: WeightRule,
}

impl Default for TextureUnitConfig {
    /// The default layout, two lookups, 8 and 8 bits, lavapipe's weight rule.
    fn default() -> Self {
        TextureUnitConfig {
            layout: LayoutOptions::default(),
            trilinear: TrilinearMode::TwoLookups,
            precision: FilterPrecision::default(),
            weights: WeightRule::Lavapipe,
        }
    }
}

impl TextureUnitConfig {
    /// A short name for reports: `format/strategy/packing/placement/mode/sub-mip/weights`.
    pub fn name(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "{}/{}/{}/{}/{}/{}-{}/{}",
            self.layout.format.name(),
            if self.layout.format == TexelFormat::Rgba8Unorm {
                self.layout.unorm.name()
            } else {
                "-"
            },
            self.layout.packing.name(),
            self.layout.placement.name(),
            self.trilinear.name(),
            self.precision.sub_texel_bits,
            self.precision.mipmap_bits,
            self.weights.name()
        );
        s
    }
}

/// One image the unit samples: an atlas page (tight levels) or one mip of a page (halving).
#[derive(Debug, Clone)]
struct Image {
    w: u32,
    h: u32,
    /// Decoded texels.
    texels: Vec<[f32; 4]>,
    /// `Rgba8Unorm` only: the stored bytes.
    bytes: Vec<[u8; 4]>,
}

impl Image {
    /// Bytes one texel takes in the model: the decoded texel, and for `Rgba8Unorm` its bytes.
    fn texel_bytes(format: TexelFormat) -> u64 {
        let decoded = std::mem::size_of::<[f32; 4]>() as u64;
        if format == TexelFormat::Rgba8Unorm {
            decoded + 4
        } else {
            decoded
        }
    }

    /// A `w x h` image holding each `(offset, size, texels)` rectangle (a level, row-major)
    /// at its offset and zero elsewhere, every texel encoded to `format`'s bytes and decoded
    /// as the unit reads them. Allocated through `limits` (checked, then `try_reserve`).
    fn new(
        limits: &Limits,
        format: TexelFormat,
        rule: WeightRule,
        [w, h]: [u32; 2],
        rects: &[([u32; 2], [u32; 2], &[Color])],
    ) -> Result<Image, Error> {
        let n = u64::from(w) * u64::from(h);
        let unorm = format == TexelFormat::Rgba8Unorm;
        let mut texels = limits.vec_with_capacity("texture-unit image texels (bytes)", n)?;
        let mut bytes = limits.vec_with_capacity(
            "texture-unit image bytes (bytes)",
            if unorm { n } else { 0 },
        )?;
        let mut buf = [0u8; 16];
        let mut put = |c: Color, t: &mut [f32; 4], b: &mut [u8; 4]| {
            format.encode_texel(c, &mut buf);
            if unorm {
                // The texture unit's own conversion, so that nearest matches it.
                *b = [buf[0], buf[1], buf[2], buf[3]];
                *t = b.map(|k| unorm_to_f32(rule, u64::from(k)));
            } else {
                *t = format
                    .decode_texel(&buf)
                    .expect("16 bytes hold any texel")
                    .to_array();
            }
        };
        let (mut t0, mut b0) = ([0.0f32; 4], [0u8; 4]);
        put(Color::ZERO, &mut t0, &mut b0);
        // Reserved above: `n` fits a usize.
        texels.resize(n as usize, t0);
        if unorm {
            bytes.resize(n as usize, b0);
        }
        for &([ox, oy], [rw, rh], src) in rects {
            if rw == 0 {
                continue;
            }
            for (y, row) in src.chunks_exact(rw as usize).take(rh as usize).enumerate() {
                let s = (oy as usize + y) * w as usize + ox as usize;
                for (x, c) in row.iter().enumerate() {
                    let (mut t, mut b) = ([0.0f32; 4], [0u8; 4]);
                    put(*c, &mut t, &mut b);
                    texels[s + x] = t;
                    if unorm {
                        bytes[s + x] = b;
                    }
                }
            }
        }
        Ok(Image {
            w,
            h,
            texels,
            bytes,
        })
    }

    #[inline]
    fn index(&self, x: i64, y: i64) -> usize {
        let x = x.clamp(0, i64::from(self.w) - 1);
        let y = y.clamp(0, i64::from(self.h) - 1);
        (y * i64::from(self.w) + x) as usize
    }
}

/// An 8-bit UNORM value as the unit converts it to `f32` (see [`WeightRule`]).
#[inline]
fn unorm_to_f32(rule: WeightRule, k: u64) -> f32 {
    match rule {
        WeightRule::Lavapipe | WeightRule::SwiftShader => k as f32 * (1.0 / 255.0),
        WeightRule::FixedPoint => k as f32 / 255.0,
    }
}

/// A bilinear result before the format's final rounding.
#[derive(Debug, Clone, Copy)]
enum Raw {
    /// `f32` weights: the value.
    Float([f32; 4]),
    /// Fixed-point: `sum / (255 * 2^shift)` per channel.
    Fixed([u64; 4], u32),
}

impl Raw {
    /// Rounds a fixed-point sum to 8 bits (to nearest, half up) and converts it as `rule` does.
    #[inline]
    fn finish(self, rule: WeightRule) -> [f32; 4] {
        match self {
            Raw::Float(c) => c,
            Raw::Fixed(s, shift) => s.map(|v| unorm_to_f32(rule, round_shift(v, shift))),
        }
    }
}

/// `v / 2^shift` rounded to nearest, half up.
#[inline]
fn round_shift(v: u64, shift: u32) -> u64 {
    if shift == 0 {
        v
    } else {
        (v + (1 << (shift - 1))) >> shift
    }
}

/// The hardware path on the CPU: the seed's layout filtered by a model of texture hardware.
/// See the [module docs](self).
///
/// # Usage
/// ```
/// use meshcolors::{Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat,
///     Topology, glam::Vec4};
/// use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler};
///
/// let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4)?;
/// let res = [Resolution::new(8)?; 2];
/// let colors = MeshColors::from_vertex_colors(topo, &res, &[Vec4::X, Vec4::Y, Vec4::Z, Vec4::W])?;
/// let chain = MipChain::build(&colors);
/// let mut config = TextureUnitConfig::default();
/// config.layout.format = TexelFormat::Rgba8Unorm;
/// let mut unit = TextureUnitSampler::new(&chain, config)?;
/// let mut out = [Vec4::ZERO];
/// unit.sample(Filter::Linear, &[Query::new(0, [0.5, 0.25, 0.25], 0.0)], &mut out)?;
/// // Linear colors: the layout reproduces them up to 8-bit rounding.
/// assert!((out[0] - Vec4::new(0.5, 0.25, 0.25, 0.0)).abs().max_element() <= 1.0 / 255.0);
/// # Ok::<(), meshcolors::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct TextureUnitSampler {
    topo: Arc<Topology>,
    layout: TextureLayout,
    config: TextureUnitConfig,
    caps: Capabilities,
    /// Tight: one image per page. Halving: `levels` images per page, by mip.
    images: Vec<Image>,
    levels: usize,
    decode: Decode,
    identity_decode: bool,
    /// A deliberate bug ([`TextureUnitSampler::with_fault`]), or none.
    fault: Option<Fault>,
}

/// A deliberate bug in a texture unit, for test harnesses that must show they catch one
/// (the conformance suite's self-test): behind the `faults` feature, never in a real sampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fault {
    /// Every texel that is not some face's own lattice sample (the correction texel beyond
    /// each diagonal, the duplicated edge and vertex texels) reads as zero: a layout whose
    /// extra texels were never written.
    MissingExtraTexels,
    /// Every lookup reads the next page (array layer) of the texture, the same place: a wrong
    /// layer index. Visible only on a layout of more than one page.
    WrongPage,
}

impl TextureUnitSampler {
    /// Lays `chain` out with `config.layout` and uploads it to the model.
    ///
    /// Errors: those of [`TextureLayout::build`] ([`Error::TooLarge`] for a block over the
    /// device limit or a layout over the topology's [`meshcolors::Limits`]),
    /// [`Error::TooLarge`] when the model's images (16 bytes a texel, 20 for `Rgba8Unorm`)
    /// exceed those limits (checked before allocating them), [`Error::Backend`] when the
    /// allocator refuses them, and [`Error::Unsupported`] for precision bits above 16.
    pub fn new(chain: &MipChain, config: TextureUnitConfig) -> Result<Self, Error> {
        let p = config.precision;
        if p.sub_texel_bits > 16 || p.mipmap_bits > 16 {
            return Err(Error::Unsupported(format!(
                "filter precision {} / {} bits (at most 16 each)",
                p.sub_texel_bits, p.mipmap_bits
            )));
        }
        let layout = TextureLayout::build(chain, config.layout)?;
        let format = config.layout.format;
        let levels = layout.level_count() as usize;
        let per_page: u64 = match config.layout.placement {
            LevelPlacement::Tight => {
                let [w, h] = layout.page_size();
                u64::from(w) * u64::from(h)
            }
            LevelPlacement::Halving => (0..levels as u8)
                .filter_map(|l| layout.level_size(l))
                .map(|[w, h]| u64::from(w) * u64::from(h))
                .sum(),
        };
        let limits = chain.topology().limits();
        limits.check(
            "texture-unit model images (bytes)",
            u64::from(layout.page_count()).saturating_mul(per_page),
            Image::texel_bytes(format),
        )?;
        let mut images = Vec::new();
        for page in 0..layout.page_count() {
            let level = |l: u8| {
                let size = layout.level_size(l).expect("level in range");
                let texels = layout
                    .level_texels(page, l)
                    .expect("page and level in range");
                (size, texels)
            };
            match config.layout.placement {
                LevelPlacement::Tight => {
                    // The atlas, assembled from the levels at their offsets (what a GPU backend
                    // uploads), without a copy of the whole page first.
                    let rects: Vec<_> = (0..levels as u8)
                        .map(|l| {
                            let (size, texels) = level(l);
                            let offset = layout.level_offset(l).expect("level in range");
                            (offset, size, texels)
                        })
                        .collect();
                    images.push(Image::new(
                        limits,
                        format,
                        config.weights,
                        layout.page_size(),
                        &rects,
                    )?);
                }
                LevelPlacement::Halving => {
                    for mip in 0..levels {
                        let (size, texels) = level((levels - 1 - mip) as u8);
                        images.push(Image::new(
                            limits,
                            format,
                            config.weights,
                            size,
                            &[([0, 0], size, texels)],
                        )?);
                    }
                }
            }
        }
        let caps = Self::capabilities_for(&config);
        let decode = layout.decode();
        Ok(TextureUnitSampler {
            topo: chain.shared_topology().clone(),
            identity_decode: decode == Decode::IDENTITY,
            decode,
            layout,
            config,
            caps,
            images,
            levels,
            fault: None,
        })
    }

    /// [`TextureUnitSampler::new`] with a deliberate bug ([`Fault`]), for a harness that must
    /// catch it. Errors: those of [`TextureUnitSampler::new`].
    #[cfg(feature = "faults")]
    pub fn with_fault(
        chain: &MipChain,
        config: TextureUnitConfig,
        fault: Fault,
    ) -> Result<Self, Error> {
        let mut s = Self::new(chain, config)?;
        if fault == Fault::MissingExtraTexels {
            s.clear_extra_texels(chain)?;
        }
        s.fault = Some(fault);
        Ok(s)
    }

    /// Zeroes every texel that no face's lattice sample maps to ([`Fault::MissingExtraTexels`]).
    #[cfg(feature = "faults")]
    fn clear_extra_texels(&mut self, chain: &MipChain) -> Result<(), Error> {
        let mut keep: Vec<Vec<bool>> = self
            .images
            .iter()
            .map(|img| vec![false; img.texels.len()])
            .collect();
        for f in 0..chain.topology().face_count() {
            for l in 0..=chain.face_level(f) {
                let r = 1u32 << l;
                for j in 0..=r {
                    for i in 0..=r - j {
                        let (page, [x, y]) = self.layout.sample_texel(f, l, i, j)?;
                        let (n, [ox, oy]) = match self.config.layout.placement {
                            LevelPlacement::Tight => {
                                (page as usize, self.layout.level_offset(l).unwrap_or([0, 0]))
                            }
                            LevelPlacement::Halving => (
                                page as usize * self.levels + self.layout.mip_of(l) as usize,
                                [0, 0],
                            ),
                        };
                        let img = &self.images[n];
                        let k = img.index(i64::from(x + ox), i64::from(y + oy));
                        keep[n][k] = true;
                    }
                }
            }
        }
        for (img, keep) in self.images.iter_mut().zip(keep) {
            for (k, keep) in keep.into_iter().enumerate() {
                if !keep {
                    img.texels[k] = [0.0; 4];
                    if let Some(b) = img.bytes.get_mut(k) {
                        *b = [0; 4];
                    }
                }
            }
        }
        Ok(())
    }

    /// What a sampler of `config` can do, before it is built: every filter, mips, the one
    /// format, HDR on the float formats only (scale-bias lets `Rgba8Unorm` hold any range, but
    /// with 256 steps over it, which is not what a scene asking for HDR needs), resolutions
    /// whose block fits the device limit, and the configured precision.
    pub fn capabilities_for(config: &TextureUnitConfig) -> Capabilities {
        let o = config.layout;
        let max_k = max_fitting_level(o.packing, o.placement, o.max_dimension).unwrap_or(0);
        Capabilities {
            filters: FilterSet::ALL,
            formats: vec![o.format],
            max_resolution: Resolution::from_log2(max_k).unwrap_or(Resolution::ONE),
            max_faces: u32::MAX / 3,
            mips: true,
            hdr: o.format.holds_hdr(),
            max_texture_dimension: Some(o.max_dimension),
            precision: Some(config.precision),
        }
    }

    /// The layout it filters (for its memory report and statistics).
    #[inline]
    pub fn layout(&self) -> &TextureLayout {
        &self.layout
    }

    /// Its configuration.
    #[inline]
    pub fn config(&self) -> &TextureUnitConfig {
        &self.config
    }

    /// Filters hardware-render fragments' own queries ([`CoordQuery`]: face, interpolated 4D
    /// coordinate, lod) the way `fs_hw` does: level `l` read at `(2^l u0 + u_delta) + offset`
    /// ([`TextureLayout::coord_texel`]), the levels chosen from the query's lod, then the same
    /// texture-unit rule as [`Sampler::sample`]. With a GPU hardware render read back by
    /// `fs_hw_query` / `fs_hw_face`, this checks the render's sampling apart from its
    /// rasterization, bit for bit on a device whose rule the model has.
    ///
    /// Errors: [`Error::OutputLength`] for `out` of another length, [`Error::InvalidQuery`]
    /// ([`CoordQuery::validate`]), [`Error::Unsupported`] for a filter the configuration does
    /// not offer.
    pub fn sample_coords(
        &self,
        filter: Filter,
        queries: &[CoordQuery],
        out: &mut [Color],
    ) -> Result<(), Error> {
        if queries.len() != out.len() {
            return Err(Error::OutputLength {
                expected: queries.len(),
                actual: out.len(),
            });
        }
        if !self.caps.filters.contains(filter) {
            return Err(Error::Unsupported(format!("filter {}", filter.name())));
        }
        for (i, q) in queries.iter().enumerate() {
            q.validate(i, &self.layout)?;
        }
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            let f = &self.layout.frames()[q.face as usize];
            *o = self.filter_at(filter, f, q.lod, |l| self.layout.coord_texel(f, q.coord, l));
        }
        Ok(())
    }

    fn image(&self, t: &TexelCoord) -> &Image {
        let mut page = t.page as usize;
        if self.fault == Some(Fault::WrongPage) {
            page = (page + 1) % self.layout.page_count() as usize;
        }
        let n = match self.config.layout.placement {
            LevelPlacement::Tight => page,
            LevelPlacement::Halving => page * self.levels + t.mip as usize,
        };
        &self.images[n]
    }

    /// `u - 0.5` rounded to nearest (half up) on the sub-texel grid, as an integer in units of
    /// `2^-bits` texel ([`WeightRule::FixedPoint`]).
    #[inline]
    fn quantise(&self, u: f32) -> i64 {
        let b = self.config.precision.sub_texel_bits;
        let s = f64::from(u) - 0.5;
        math::floor64(s * f64::from(1u32 << b) + 0.5) as i64
    }

    /// The four texels of the cell at `(x0, y0)`: `t00, t10, t01, t11`.
    #[inline]
    fn cell(img: &Image, x0: i64, y0: i64) -> [usize; 4] {
        [
            img.index(x0, y0),
            img.index(x0 + 1, y0),
            img.index(x0, y0 + 1),
            img.index(x0 + 1, y0 + 1),
        ]
    }

    fn bilinear(&self, img: &Image, uv: [f32; 2]) -> Raw {
        let b = u32::from(self.config.precision.sub_texel_bits);
        let unorm = self.config.layout.format == TexelFormat::Rgba8Unorm;
        let mask = (1i64 << b) - 1;
        let one = 1u64 << b;
        match (self.config.weights, unorm) {
            (WeightRule::Lavapipe, true) => {
                // `u - 0.5` in f32, scaled by 2^b (exact), ties to even: llvmpipe's 8.8
                // coordinate. Each lerp rounds to 8 bits.
                let fix = |u: f32| ((u - 0.5) * (1u32 << b) as f32).round_ties_even() as i64;
                let (qx, qy) = (fix(uv[0]), fix(uv[1]));
                let (a, c) = ((qx & mask) as u64, (qy & mask) as u64);
                let t = Self::cell(img, qx >> b, qy >> b).map(|i| img.bytes[i]);
                let lerp = |v0: u8, v1: u8, w: u64| {
                    round_shift(u64::from(v0) * (one - w) + u64::from(v1) * w, b)
                };
                Raw::Fixed(
                    std::array::from_fn(|n| {
                        let r0 = lerp(t[0][n], t[1][n], a);
                        let r1 = lerp(t[2][n], t[3][n], a);
                        // r0, r1 are 8-bit values again.
                        round_shift(r0 * (one - c) + r1 * c, b)
                    }),
                    0,
                )
            }
            (WeightRule::Lavapipe, false) => {
                let (sx, sy) = (uv[0] - 0.5, uv[1] - 0.5);
                let (ix, iy) = (math::floor(sx), math::floor(sy));
                let (fx, fy) = (sx - ix, sy - iy);
                let t = Self::cell(img, ix as i64, iy as i64).map(|i| img.texels[i]);
                Raw::Float(std::array::from_fn(|n| {
                    let r0 = fx.mul_add(t[1][n] - t[0][n], t[0][n]);
                    let r1 = fx.mul_add(t[3][n] - t[2][n], t[2][n]);
                    fy.mul_add(r1 - r0, r0)
                }))
            }
            (WeightRule::SwiftShader, unorm) => {
                // SwiftShader's `address`: the f32 fraction of `u - 0.5` is the weight.
                let (sx, sy) = (uv[0] - 0.5, uv[1] - 0.5);
                let (ix, iy) = (math::floor(sx), math::floor(sy));
                let (fx, fy) = (sx - ix, sy - iy);
                let cell = Self::cell(img, ix as i64, iy as i64);
                // Multiply, then add: Rust does not contract `a + b * c` into a fused
                // multiply-add, and neither does SwiftShader's JIT.
                let lerp = |t: [f32; 4]| {
                    let r0 = t[0] + fx * (t[1] - t[0]);
                    let r1 = t[2] + fx * (t[3] - t[2]);
                    r0 + fy * (r1 - r0)
                };
                Raw::Float(std::array::from_fn(|n| {
                    if unorm {
                        // The bytes as f32 (SwiftShader's `k << 8`, scaled by 2^-8 exactly),
                        // unrounded, times f32(1/255) (its f32(1/65280), scaled by 2^8).
                        lerp(cell.map(|i| f32::from(img.bytes[i][n]))) * (1.0 / 255.0)
                    } else {
                        lerp(cell.map(|i| img.texels[i][n]))
                    }
                }))
            }
            (WeightRule::FixedPoint, true) => {
                let (qx, qy) = (self.quantise(uv[0]), self.quantise(uv[1]));
                let (a, c) = ((qx & mask) as u64, (qy & mask) as u64);
                let w = [(one - a) * (one - c), a * (one - c), (one - a) * c, a * c];
                let mut sum = [0u64; 4];
                for (w, i) in w.iter().zip(Self::cell(img, qx >> b, qy >> b)) {
                    let t = img.bytes[i];
                    for n in 0..4 {
                        sum[n] += w * u64::from(t[n]);
                    }
                }
                Raw::Fixed(sum, 2 * b)
            }
            (WeightRule::FixedPoint, false) => {
                let (qx, qy) = (self.quantise(uv[0]), self.quantise(uv[1]));
                let scale = 1.0 / (1u32 << b) as f32;
                let (fx, fy) = ((qx & mask) as f32 * scale, (qy & mask) as f32 * scale);
                let t = Self::cell(img, qx >> b, qy >> b).map(|i| img.texels[i]);
                Raw::Float(std::array::from_fn(|n| {
                    let r0 = t[0][n] + fx * (t[1][n] - t[0][n]);
                    let r1 = t[2][n] + fx * (t[3][n] - t[2][n]);
                    r0 + fy * (r1 - r0)
                }))
            }
        }
    }

    fn nearest(&self, img: &Image, uv: [f32; 2]) -> [f32; 4] {
        let (x, y) = match self.config.weights {
            WeightRule::FixedPoint => {
                let b = u32::from(self.config.precision.sub_texel_bits);
                let half = if b == 0 { 0 } else { 1i64 << (b - 1) };
                let q = |u| (self.quantise(u) + half) >> b;
                (q(uv[0]), q(uv[1]))
            }
            WeightRule::Lavapipe | WeightRule::SwiftShader => {
                (math::floor(uv[0]) as i64, math::floor(uv[1]) as i64)
            }
        };
        img.texels[img.index(x, y)]
    }

    fn lookup(&self, t: &TexelCoord) -> Raw {
        self.bilinear(self.image(t), self.clamp_to_level(t))
    }

    /// `t.uv` clamped to the centres of its level's outermost texels, as the hardware shader's
    /// `lookup` does: a coordinate a rounding outside the level's rectangle (a rendered
    /// fragment's extrapolated attribute) reads the border texel, not the GPU texture's
    /// padding. Inside a face it changes nothing.
    #[inline]
    fn clamp_to_level(&self, t: &TexelCoord) -> [f32; 2] {
        let o = self.layout.level_offset(t.level).unwrap_or([0, 0]);
        let s = self.layout.level_size(t.level).unwrap_or([1, 1]);
        core::array::from_fn(|n| {
            let lo = o[n] as f32 + 0.5;
            let hi = (o[n] + s[n]) as f32 - 0.5;
            t.uv[n].clamp(lo, hi.max(lo))
        })
    }

    fn decode(&self, c: [f32; 4]) -> Color {
        let c = Color::from_array(c);
        if self.identity_decode {
            c
        } else {
            self.decode.apply(c)
        }
    }

    /// Filters one validated query.
    fn sample_one(&self, filter: Filter, q: &Query) -> Color {
        let f = &self.layout.frames()[q.face as usize];
        self.filter_at(filter, f, q.lod, |l| {
            self.layout.texel_coord_unchecked(f, q.bary, l)
        })
    }

    /// Filters with `filter` at the levels `lod` selects on face frame `f`, reading level `l`
    /// at `at(l)`: the query's barycentrics mapped by the layout, or a fragment's 4D coordinate.
    fn filter_at(
        &self,
        filter: Filter,
        f: &FaceFrame,
        lod: f32,
        at: impl Fn(u8) -> TexelCoord,
    ) -> Color {
        let blend = select_levels(filter, f.max_level as u8, lod);
        match filter {
            Filter::Nearest => {
                let t = at(blend.fine);
                self.decode(self.nearest(self.image(&t), self.clamp_to_level(&t)))
            }
            Filter::Linear => self.decode(self.lookup(&at(blend.fine)).finish(self.config.weights)),
            Filter::Trilinear => {
                if blend.t == 0.0 {
                    return self.decode(self.lookup(&at(blend.fine)).finish(self.config.weights));
                }
                let fine = self.lookup(&at(blend.fine));
                let coarse = self.lookup(&at(blend.fine - 1));
                match self.config.trilinear {
                    TrilinearMode::TwoLookups => {
                        let (a, c) = (
                            fine.finish(self.config.weights),
                            coarse.finish(self.config.weights),
                        );
                        let t = blend.t;
                        self.decode(std::array::from_fn(|n| a[n] + (c[n] - a[n]) * t))
                    }
                    TrilinearMode::SingleLookup => {
                        let m = u32::from(self.config.precision.mipmap_bits);
                        let one = 1u64 << m;
                        let tq = math::floor(blend.t * one as f32 + 0.5) as u64;
                        if tq == 0 {
                            return self.decode(fine.finish(self.config.weights));
                        }
                        if tq >= one {
                            return self.decode(coarse.finish(self.config.weights));
                        }
                        match (fine, coarse) {
                            (Raw::Fixed(a, s), Raw::Fixed(c, _)) => {
                                let sum = std::array::from_fn(|n| a[n] * (one - tq) + c[n] * tq);
                                self.decode(Raw::Fixed(sum, s + m).finish(self.config.weights))
                            }
                            (a, c) => {
                                let (a, c) =
                                    (a.finish(self.config.weights), c.finish(self.config.weights));
                                let t = tq as f32 / one as f32;
                                self.decode(std::array::from_fn(|n| a[n] + (c[n] - a[n]) * t))
                            }
                        }
                    }
                }
            }
        }
    }
}

impl Sampler for TextureUnitSampler {
    fn info(&self) -> SamplerInfo {
        SamplerInfo {
            backend: "cpu".into(),
            path: Path::Hardware,
            format: Some(self.config.layout.format),
            detail: format!("texture-unit model {}", self.config.name()),
        }
    }

    fn capabilities(&self) -> &Capabilities {
        &self.caps
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        validate_batch(&self.topo, &self.caps, filter, queries, out)?;
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = self.sample_one(filter, q);
        }
        Ok(())
    }
}
