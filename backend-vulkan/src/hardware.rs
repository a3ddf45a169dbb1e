//! The hardware path: the core 2D texture layout ([`meshcolors::layout::TextureLayout`]) in a
//! 2D array image (one layer per page), filtered by a linear `VkSampler`; shader
//! [`meshcolors::shaders::HARDWARE`], whose header documents the bindings used here.
//!
//! # Design
//! - Formats follow the device: a format without `SAMPLED_IMAGE_FILTER_LINEAR` is
//!   [`Error::Unsupported`], never a silent change of format.
//! - Levels are read with explicit mips (`textureSampleLevel`): tight levels live in one atlas
//!   (one mip) at per-level offsets; a halving chain in ordinary mips. Trilinear is two bilinear
//!   lookups and an `f32` lerp in the shader, so `mipmapPrecisionBits` never enters;
//!   `subTexelPrecisionBits` does (8-bit weights on lavapipe for UNORM), and both are reported
//!   in [`Capabilities::precision`], read from the device.
//! - Without mips only the levels that are some face's finest are uploaded.
//! - The same choices as the wgpu backend (level table, power-of-two extent, zeroed texels
//!   outside the layout), so the two agree bit for bit on the same device.

use ash::vk;
use bytemuck::{Pod, Zeroable};
use meshcolors::layout::{LayoutOptions, LevelPlacement, Packing, TextureLayout, UnormStrategy};
use meshcolors::{Capabilities, Error, Filter, FilterSet, MipChain, Resolution, TexelFormat};

use crate::dense::filter_code;
use crate::{Buffer, Context, Image, ImageDesc, Location, Region, TextureSampler};

/// How the hardware path lays the colors out (see [`meshcolors::layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HardwareOptions {
    /// How faces share texel rectangles.
    pub packing: Packing,
    /// Where the mip levels go.
    pub placement: LevelPlacement,
    /// What `Rgba8Unorm` does with out-of-range corrections.
    pub unorm: UnormStrategy,
    /// Round the image's width and height up to powers of two (within the device limit). The
    /// shader hands the texture unit `uv / size`, which it multiplies by `size` again: exact
    /// only for a power of two; otherwise a coordinate can move by an ulp across a sub-texel
    /// rounding step. Costs up to 4x the memory; the extra texels are zero and never read with
    /// a non-zero weight.
    pub pow2_extent: bool,
}

impl Default for HardwareOptions {
    /// The layout's defaults (paired, tight, clamp) and power-of-two extents.
    fn default() -> Self {
        let d = LayoutOptions::default();
        HardwareOptions {
            packing: d.packing,
            placement: d.placement,
            unorm: d.unorm,
            pow2_extent: true,
        }
    }
}

const MAX_LEVELS: usize = 14;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct LevelEntry {
    offset_size: [f32; 4],
    mip: [f32; 4],
}

/// `HwParams` of the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct HwParams {
    count: u32,
    mode: u32,
    face_count: u32,
    mips: u32,
    scale: [f32; 4],
    bias: [f32; 4],
    levels: [LevelEntry; MAX_LEVELS],
}

/// The Vulkan format of a layout texel format.
pub(crate) const fn texel_format(f: TexelFormat) -> vk::Format {
    match f {
        TexelFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
        TexelFormat::Rgba16Float => vk::Format::R16G16B16A16_SFLOAT,
        TexelFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// [`Error::Unsupported`] unless the device can sample `format` with a linear filter.
pub fn check_filterable(ctx: &Context, format: TexelFormat) -> Result<(), Error> {
    let need = vk::FormatFeatureFlags::SAMPLED_IMAGE
        | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR
        | vk::FormatFeatureFlags::TRANSFER_DST;
    let have = ctx.format_features(texel_format(format));
    if !have.contains(need) {
        return Err(Error::Unsupported(format!(
            "{format}: {:?} lacks {:?} on {}",
            texel_format(format),
            need & !have,
            ctx.info().name
        )));
    }
    Ok(())
}

/// The formats the device can filter, of [`TexelFormat::ALL`].
pub fn filterable_formats(ctx: &Context) -> Vec<TexelFormat> {
    TexelFormat::ALL
        .into_iter()
        .filter(|f| check_filterable(ctx, *f).is_ok())
        .collect()
}

/// What the hardware path with `format` and `options` can do on `ctx`'s device (the format
/// is not checked here: see [`check_filterable`]).
pub(crate) fn capabilities(
    ctx: &Context,
    format: TexelFormat,
    options: HardwareOptions,
    mips: bool,
) -> Capabilities {
    let max_dim = ctx.limits().max_image_dimension2_d;
    let k = meshcolors::layout::max_fitting_level(options.packing, options.placement, max_dim)
        .unwrap_or(0);
    Capabilities {
        filters: FilterSet::ALL,
        formats: vec![format],
        max_resolution: Resolution::from_log2(k).unwrap_or(Resolution::ONE),
        max_faces: (u64::from(ctx.limits().max_storage_buffer_range) / 40).min(u64::from(u32::MAX))
            as u32,
        mips,
        hdr: format.holds_hdr(),
        max_texture_dimension: Some(max_dim),
        precision: Some(ctx.precision()),
    }
}

fn needed_levels(chain: &MipChain, layout: &TextureLayout, mips: bool) -> Vec<bool> {
    let n = layout.level_count() as usize;
    if mips {
        return vec![true; n];
    }
    let mut need = vec![false; n];
    for f in 0..chain.topology().face_count() {
        need[chain.face_level(f) as usize] = true;
    }
    need
}

fn level_size(layout: &TextureLayout, l: u8) -> [u32; 2] {
    layout.level_size(l).unwrap_or([0, 0])
}

fn level_offset(layout: &TextureLayout, l: u8) -> [u32; 2] {
    layout.level_offset(l).unwrap_or([0, 0])
}

/// The layout on the device: image, samplers, frames and level table.
#[derive(Debug)]
pub(crate) struct HwData {
    pub(crate) layout: TextureLayout,
    pub(crate) image: Image,
    pub(crate) linear: TextureSampler,
    pub(crate) nearest: TextureSampler,
    pub(crate) frames: Buffer,
    levels: [LevelEntry; MAX_LEVELS],
    pub(crate) bytes: u64,
    pub(crate) allocated: u64,
    mips: bool,
    pub(crate) format: TexelFormat,
    options: HardwareOptions,
}

impl HwData {
    pub(crate) fn new(
        ctx: &Context,
        chain: &MipChain,
        format: TexelFormat,
        options: HardwareOptions,
        mips: bool,
    ) -> Result<Self, Error> {
        check_filterable(ctx, format)?;
        let limits = *ctx.limits();
        let layout = TextureLayout::build(
            chain,
            LayoutOptions {
                packing: options.packing,
                placement: options.placement,
                format,
                unorm: options.unorm,
                max_dimension: limits.max_image_dimension2_d,
            },
        )?;
        let pages = layout.page_count();
        if pages > limits.max_image_array_layers {
            return Err(Error::TooLarge {
                what: "image array layers (layout pages)",
                size: u64::from(pages),
                limit: u64::from(limits.max_image_array_layers),
            });
        }
        let need = needed_levels(chain, &layout, mips);
        let bpp = u64::from(format.bytes_per_texel());
        let (size, mip_count) = match options.placement {
            LevelPlacement::Tight => {
                let (mut w, mut h) = (0, 0);
                for l in 0..layout.level_count() {
                    if need[l as usize] {
                        let (o, s) = (level_offset(&layout, l), level_size(&layout, l));
                        w = w.max(o[0] + s[0]);
                        h = h.max(o[1] + s[1]);
                    }
                }
                ([w, h], 1)
            }
            LevelPlacement::Halving => {
                let coarsest = (0..layout.level_count())
                    .find(|&l| need[l as usize])
                    .unwrap_or(layout.max_level());
                (layout.page_size(), u32::from(layout.mip_of(coarsest)) + 1)
            }
        };
        let max_dim = limits.max_image_dimension2_d;
        let size = if options.pow2_extent {
            size.map(|s| {
                let p = s.max(1).next_power_of_two();
                if p <= max_dim { p } else { s }
            })
        } else {
            size.map(|s| s.max(1))
        };
        let mut bytes = 0u64;
        let mut levels = [LevelEntry::zeroed(); MAX_LEVELS];
        for l in 0..layout.level_count() {
            let s = level_size(&layout, l);
            let o = level_offset(&layout, l);
            let norm = match options.placement {
                LevelPlacement::Tight => size,
                LevelPlacement::Halving => {
                    let m = u32::from(layout.mip_of(l));
                    [(size[0] >> m).max(1), (size[1] >> m).max(1)]
                }
            };
            levels[l as usize] = LevelEntry {
                offset_size: [o[0] as f32, o[1] as f32, norm[0] as f32, norm[1] as f32],
                mip: [f32::from(layout.mip_of(l)), 0.0, 0.0, 0.0],
            };
            if need[l as usize] {
                bytes += u64::from(s[0]) * u64::from(s[1]) * bpp * u64::from(pages);
            }
        }
        let allocated: u64 = (0..mip_count)
            .map(|m| u64::from((size[0] >> m).max(1)) * u64::from((size[1] >> m).max(1)))
            .sum::<u64>()
            * bpp
            * u64::from(pages);
        let image = Image::with_desc(
            ctx,
            &ImageDesc {
                width: size[0],
                height: size[1],
                layers: pages,
                mips: mip_count,
                format: texel_format(format),
                usage: vk::ImageUsageFlags::SAMPLED,
                array_view: true,
            },
        )?;
        let mut blobs = Vec::new();
        for page in 0..pages {
            for l in 0..layout.level_count() {
                let s = level_size(&layout, l);
                if !need[l as usize] || s[0] == 0 || s[1] == 0 {
                    continue;
                }
                if let Some(data) = layout.level_bytes(page, l) {
                    blobs.push((page, l, s, data));
                }
            }
        }
        let regions: Vec<Region<'_>> = blobs
            .iter()
            .map(|(page, l, s, data)| Region {
                mip: u32::from(layout.mip_of(*l)),
                layer: *page,
                offset: level_offset(&layout, *l),
                extent: *s,
                data,
            })
            .collect();
        image.upload_regions(ctx, &regions, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)?;
        let frame_bytes = std::mem::size_of_val(layout.frames()) as u64;
        let frames = Buffer::with_data(
            ctx,
            bytemuck::cast_slice(layout.frames()),
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Device,
        )?;
        Ok(HwData {
            layout,
            image,
            linear: TextureSampler::new(ctx, vk::Filter::LINEAR)?,
            nearest: TextureSampler::new(ctx, vk::Filter::NEAREST)?,
            frames,
            levels,
            bytes: bytes + frame_bytes,
            allocated: allocated + frame_bytes,
            mips,
            format,
            options,
        })
    }

    pub(crate) fn params(&self, count: u32, filter: Filter) -> HwParams {
        let dec = self.layout.decode();
        HwParams {
            count,
            mode: filter_code(filter),
            face_count: self.layout.frames().len() as u32,
            mips: u32::from(self.mips),
            scale: dec.scale,
            bias: dec.bias,
            levels: self.levels,
        }
    }

    /// The sampler the shader's `samp` gets for `filter`.
    pub(crate) fn sampler(&self, filter: Filter) -> &TextureSampler {
        match filter {
            Filter::Nearest => &self.nearest,
            _ => &self.linear,
        }
    }

    pub(crate) fn capabilities(&self, ctx: &Context) -> Capabilities {
        capabilities(ctx, self.format, self.options, self.mips)
    }

    pub(crate) fn detail(&self) -> String {
        format!(
            "{} image, {} packing, {} levels{}",
            self.format,
            self.options.packing.name(),
            self.options.placement.name(),
            if self.format == TexelFormat::Rgba8Unorm {
                format!(", unorm {}", self.options.unorm.name())
            } else {
                String::new()
            }
        )
    }
}
