//! The hardware path: the core 2D texture layout ([`meshcolors::layout::TextureLayout`]) in a
//! 2D array image (one layer per page), filtered by a linear `VkSampler`; shader
//! [`meshcolors_gpu::shaders::HARDWARE`], whose header documents the bindings used here.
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
use meshcolors::layout::TextureLayout;
use meshcolors::{Capabilities, Error, Filter, MipChain, TexelFormat};
use meshcolors_gpu::{HardwarePlan, HwParams, LevelEntry, MAX_LEVELS};

use crate::{Buffer, GpuContext, Image, ImageDesc, Location, Region, TextureSampler};

/// How the hardware path lays the colors out; shared with the wgpu backend.
pub use meshcolors_gpu::HardwareOptions;

/// The Vulkan format of a layout texel format.
pub(crate) const fn texel_format(f: TexelFormat) -> vk::Format {
    match f {
        TexelFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
        TexelFormat::Rgba16Float => vk::Format::R16G16B16A16_SFLOAT,
        TexelFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// [`Error::Unsupported`] unless the device can sample `format` with a linear filter.
pub fn check_filterable(ctx: &GpuContext, format: TexelFormat) -> Result<(), Error> {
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
pub fn filterable_formats(ctx: &GpuContext) -> Vec<TexelFormat> {
    TexelFormat::ALL
        .into_iter()
        .filter(|f| check_filterable(ctx, *f).is_ok())
        .collect()
}

/// What the hardware path with `format` and `options` can do on `ctx`'s device (the format
/// is not checked here: see [`check_filterable`]).
pub(crate) fn capabilities(
    ctx: &GpuContext,
    format: TexelFormat,
    options: HardwareOptions,
    mips: bool,
) -> Capabilities {
    meshcolors_gpu::hardware_capabilities(
        format,
        options,
        mips,
        ctx.limits().max_image_dimension2_d,
        u64::from(ctx.limits().max_storage_buffer_range),
        Some(ctx.precision()),
    )
}

/// The layout on the device: image, samplers, frames and level table.
#[derive(Debug)]
pub(crate) struct HwData {
    pub(crate) layout: TextureLayout,
    pub(crate) image: Image,
    pub(crate) linear: TextureSampler,
    pub(crate) nearest: TextureSampler,
    /// The anisotropic sampler of a render in the anisotropic mode.
    anisotropic: Option<TextureSampler>,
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
        ctx: &GpuContext,
        chain: &MipChain,
        format: TexelFormat,
        options: HardwareOptions,
        mips: bool,
        anisotropic: Option<u16>,
    ) -> Result<Self, Error> {
        check_filterable(ctx, format)?;
        let limits = *ctx.limits();
        let layout = options.build_layout(
            chain,
            format,
            limits.max_image_dimension2_d,
            limits.max_image_array_layers,
            "image array layers (layout pages)",
        )?;
        let pages = layout.page_count();
        let plan = HardwarePlan::new(
            chain,
            &layout,
            mips,
            options.pow2_extent,
            limits.max_image_dimension2_d,
        );
        let size = plan.size;
        if anisotropic.is_some() && plan.mip_count != 1 {
            // The anisotropic sampler picks and blends hardware mips from the derivatives:
            // only a layout of one mip (tight levels) leaves the level to the shader.
            return Err(Error::Unsupported(format!(
                "anisotropic hardware filtering needs the levels in one mip (tight \
                 placement); this layout has {} mips",
                plan.mip_count
            )));
        }
        let image = Image::with_desc(
            ctx,
            &ImageDesc {
                width: size[0],
                height: size[1],
                layers: pages,
                mips: plan.mip_count,
                format: texel_format(format),
                usage: vk::ImageUsageFlags::SAMPLED,
                array_view: true,
            },
        )?;
        let uploads = plan.uploads(&layout);
        let mut blobs = Vec::new();
        for u in &uploads {
            if let Some(data) = layout.level_bytes(u.page, u.level)? {
                blobs.push((u, data));
            }
        }
        let regions: Vec<Region<'_>> = blobs
            .iter()
            .map(|(u, data)| Region {
                mip: u.mip,
                layer: u.page,
                offset: u.offset,
                extent: u.extent,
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
            anisotropic: anisotropic
                .map(|n| TextureSampler::anisotropic(ctx, f32::from(n)))
                .transpose()?,
            frames,
            levels: plan.levels,
            bytes: plan.texel_bytes + frame_bytes,
            allocated: plan.allocated_bytes + frame_bytes,
            mips,
            format,
            options,
        })
    }

    pub(crate) fn params(&self, count: u32, filter: Filter) -> HwParams {
        HwParams::new(&self.layout, &self.levels, count, filter, self.mips)
    }

    /// The sampler the shader's `samp` gets for `filter`.
    /// The anisotropic one when the layout was built for the anisotropic mode.
    pub(crate) fn sampler(&self, filter: Filter) -> &TextureSampler {
        if let Some(a) = &self.anisotropic {
            return a;
        }
        match filter {
            Filter::Nearest => &self.nearest,
            _ => &self.linear,
        }
    }

    pub(crate) fn capabilities(&self, ctx: &GpuContext) -> Capabilities {
        capabilities(ctx, self.format, self.options, self.mips)
    }

    pub(crate) fn detail(&self) -> String {
        self.options.describe(self.format, "image")
    }
}
