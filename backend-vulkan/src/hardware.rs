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
use meshcolors::{Error, Filter, MipChain, TexelFormat};
use meshcolors_gpu::{BlockingDevice, HardwareData, HwParams, LevelEntry, MAX_LEVELS};

use crate::device::VulkanDevice;
use crate::{Buffer, GpuContext, Image, TextureSampler};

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

/// The layout on the device: image, samplers, frames and level table (the shared
/// [`HardwareData`], uploaded as the sampler's, with the renderer's samplers).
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
    mips: bool,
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
        let device = VulkanDevice::new(ctx);
        let data =
            VulkanDevice::block_on(HardwareData::upload(&device, chain, format, options, mips))?;
        if anisotropic.is_some() && data.mip_count != 1 {
            // The anisotropic sampler picks and blends hardware mips from the derivatives:
            // only a layout of one mip (tight levels) leaves the level to the shader.
            return Err(Error::Unsupported(format!(
                "anisotropic hardware filtering needs the levels in one mip (tight \
                 placement); this layout has {} mips",
                data.mip_count
            )));
        }
        Ok(HwData {
            layout: data.layout,
            image: data.texture,
            linear: TextureSampler::new(ctx, vk::Filter::LINEAR)?,
            nearest: TextureSampler::new(ctx, vk::Filter::NEAREST)?,
            anisotropic: anisotropic
                .map(|n| TextureSampler::anisotropic(ctx, f32::from(n)))
                .transpose()?,
            frames: data.frames,
            levels: data.levels,
            bytes: data.bytes,
            mips,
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
}
