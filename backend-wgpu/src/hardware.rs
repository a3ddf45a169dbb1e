//! The hardware path: the core 2D texture layout ([`meshcolors::layout::TextureLayout`]) in a
//! 2D array texture (one layer per page), filtered by the texture unit; shader
//! [`meshcolors_gpu::shaders::HARDWARE`].
//!
//! # Design
//! - Formats follow the device: a format whose texture cannot be filtered (for `Rgba32Float`,
//!   no `FLOAT32_FILTERABLE`) is [`Error::Unsupported`], never a silent change of format.
//! - Levels are read with explicit mips (`textureSampleLevel`): tight levels live in one atlas
//!   (one mip) at per-level offsets; a halving chain in ordinary mips. Trilinear is two
//!   bilinear lookups and an `f32` lerp in the shader, so the texture unit's
//!   `mipmapPrecisionBits` never enter; its `subTexelPrecisionBits` do (8-bit weights on
//!   lavapipe for UNORM), and are reported in [`Capabilities::precision`] where the backend can
//!   query them (Vulkan).
//! - Without mips only the levels that are some face's finest are uploaded (a texture of just
//!   that rectangle when all faces share one resolution).
//! - The upload (`HwData::upload`) takes a bare device and queue and its own error scopes, so
//!   that [`crate::HardwareShading`] and the renderer build on a caller's device the same
//!   texture as the sampler ([`meshcolors_gpu::HardwareData`]): both start from the shared
//!   [`HardwareLayout`] and write it with `device.rs`'s `layout_texture`.

use meshcolors::layout::TextureLayout;
use meshcolors::{Error, Filter, FilterPrecision, MipChain, TexelFormat};
use meshcolors_gpu::{GpuDevice, HardwareLayout, HwParams, LevelEntry, MAX_LEVELS};

use crate::GpuContext;
use crate::context::{buffer_with_data, error_scoped};
use crate::device::{WgpuDevice, device_limits, layout_texture};
use crate::software::buffer_entry;

/// How the hardware path lays the colors out; shared with the Vulkan backend.
pub use meshcolors_gpu::HardwareOptions;

pub(crate) fn wgpu_format(f: TexelFormat) -> wgpu::TextureFormat {
    match f {
        TexelFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        TexelFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        TexelFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
    }
}

/// [`Error::Unsupported`] unless `ctx`'s device can sample and linearly filter `format`.
pub fn check_filterable(ctx: &GpuContext, format: TexelFormat) -> Result<(), Error> {
    let wf = wgpu_format(format);
    if format == TexelFormat::Rgba32Float
        && !ctx.features().contains(wgpu::Features::FLOAT32_FILTERABLE)
    {
        return Err(Error::Unsupported(format!(
            "{format}: the device has no FLOAT32_FILTERABLE ({})",
            ctx.describe()
        )));
    }
    let ff = ctx.format_features(wf);
    if !ff
        .allowed_usages
        .contains(wgpu::TextureUsages::TEXTURE_BINDING)
        || !ff
            .flags
            .contains(wgpu::TextureFormatFeatureFlags::FILTERABLE)
    {
        return Err(Error::Unsupported(format!(
            "{format}: not a filterable texture on {}",
            ctx.describe()
        )));
    }
    Ok(())
}

/// [`Error::Unsupported`] unless `format` is filterable on `device` by what WebGPU guarantees
/// for its features (for a caller's device, whose adapter is not at hand: the adapter may
/// offer more, never less; for `Rgba32Float`, `FLOAT32_FILTERABLE` enabled).
pub(crate) fn check_filterable_on(device: &wgpu::Device, format: TexelFormat) -> Result<(), Error> {
    let features = device.features();
    let ff = wgpu_format(format).guaranteed_format_features(features);
    let usable = ff
        .allowed_usages
        .contains(wgpu::TextureUsages::TEXTURE_BINDING)
        && ff
            .flags
            .contains(wgpu::TextureFormatFeatureFlags::FILTERABLE);
    if format == TexelFormat::Rgba32Float && !features.contains(wgpu::Features::FLOAT32_FILTERABLE)
    {
        return Err(Error::Unsupported(format!(
            "{format}: the device was created without FLOAT32_FILTERABLE"
        )));
    }
    if !usable {
        return Err(Error::Unsupported(format!(
            "{format}: not a filterable texture with the device's features"
        )));
    }
    Ok(())
}

/// `subTexelPrecisionBits` and `mipmapPrecisionBits`, where the backend lets us ask (Vulkan).
pub(crate) fn query_precision(ctx: &GpuContext) -> Option<FilterPrecision> {
    #[cfg(any(target_os = "linux", target_os = "windows", target_os = "android"))]
    {
        // SAFETY: only reads the adapter's cached physical-device properties; nothing is
        // created or destroyed through the handle.
        let hal = unsafe { ctx.adapter().as_hal::<wgpu::hal::api::Vulkan>() }?;
        let l = hal.physical_device_capabilities().properties().limits;
        Some(FilterPrecision {
            sub_texel_bits: l.sub_texel_precision_bits.min(255) as u8,
            mipmap_bits: l.mipmap_precision_bits.min(255) as u8,
        })
    }
    #[cfg(not(any(target_os = "linux", target_os = "windows", target_os = "android")))]
    {
        let _ = ctx;
        None
    }
}

/// The layout in a texture, with its frames and level table.
#[derive(Debug)]
pub(crate) struct HwData {
    pub(crate) layout: TextureLayout,
    _texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
    pub(crate) sampler: wgpu::Sampler,
    pub(crate) frames: wgpu::Buffer,
    levels: [LevelEntry; MAX_LEVELS],
    pub(crate) bytes: u64,
    /// One page, bound as a 2D texture ([`view_dimension`]).
    pub(crate) single_page: bool,
    mips: bool,
}

/// What [`HwData::upload`] lays out and how it is sampled.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HwRequest {
    pub(crate) format: TexelFormat,
    pub(crate) options: HardwareOptions,
    pub(crate) filter_mode: wgpu::FilterMode,
    pub(crate) mips: bool,
    /// The sampler's anisotropy clamp (1: none).
    pub(crate) anisotropy: u16,
}

impl HwData {
    /// The bind group layout and bind group of the hardware library's bindings (frames,
    /// atlas, sampler, `params`), visible to `visibility`: what the renderer's group 0 and
    /// [`crate::HardwareShading`] bind.
    pub(crate) fn bind_group(
        &self,
        device: &wgpu::Device,
        label: &str,
        visibility: wgpu::ShaderStages,
        params: &wgpu::Buffer,
    ) -> (wgpu::BindGroupLayout, wgpu::BindGroup) {
        use meshcolors_gpu::shaders::{
            HARDWARE_ATLAS_BINDING, HARDWARE_FRAMES_BINDING, HARDWARE_PARAMS_BINDING,
            HARDWARE_SAMPLER_BINDING,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &layout_entries(visibility, self.single_page),
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: HARDWARE_FRAMES_BINDING,
                    resource: self.frames.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: HARDWARE_ATLAS_BINDING,
                    resource: wgpu::BindingResource::TextureView(&self.view),
                },
                wgpu::BindGroupEntry {
                    binding: HARDWARE_SAMPLER_BINDING,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
                wgpu::BindGroupEntry {
                    binding: HARDWARE_PARAMS_BINDING,
                    resource: params.as_entire_binding(),
                },
            ],
        });
        (layout, group)
    }

    /// Lays `chain` out and uploads it to `device` through `queue`, inside error scopes of its
    /// own (installs nothing on the device). Filterability is the caller's to check.
    pub(crate) async fn upload(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        req: HwRequest,
    ) -> Result<Self, Error> {
        error_scoped(device, "hardware layout upload", || {
            Self::create(device, queue, chain, req)
        })
        .await?
    }

    /// [`HwData::upload`] without error scopes (the caller's, or the device's handler, see
    /// what goes wrong in the device's calls): nothing awaited, for creation that must not
    /// wait on the device (`Renderer::from_device`). The size checks and the layout's errors
    /// are typed as in `upload`.
    pub(crate) fn create(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        req: HwRequest,
    ) -> Result<Self, Error> {
        let HwRequest {
            format,
            options,
            filter_mode,
            mips,
            anisotropy,
        } = req;
        let HardwareLayout {
            layout,
            plan,
            texture: desc,
            frame_bytes,
        } = HardwareLayout::new(
            &device_limits(&device.limits()),
            WgpuDevice::NAMES.layers,
            WgpuDevice::ONE_LAYER_AS_2D,
            chain,
            format,
            options,
            mips,
        )?;
        if anisotropy > 1 && plan.mip_count != 1 {
            // The anisotropic sampler picks and blends hardware mips from the derivatives:
            // only a layout of one mip (tight levels) leaves the level to the shader.
            return Err(Error::Unsupported(format!(
                "anisotropic hardware filtering needs the levels in one mip (tight \
                 placement); this layout has {} mips",
                plan.mip_count
            )));
        }
        let (texture, frames, sampler) = {
            let uploads = plan.uploads(&layout);
            let texture =
                layout_texture(device, queue, "meshcolors layout", &desc, &layout, &uploads)?;
            let frames = buffer_with_data(
                device,
                queue,
                "meshcolors face frames",
                bytemuck::cast_slice(layout.frames()),
                wgpu::BufferUsages::STORAGE,
            );
            // Anisotropic: wgpu requires every filter linear with a clamp above 1 (one
            // mip, so the mip filter changes nothing).
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("meshcolors layout sampler"),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                address_mode_w: wgpu::AddressMode::ClampToEdge,
                mag_filter: filter_mode,
                min_filter: filter_mode,
                mipmap_filter: if anisotropy > 1 {
                    wgpu::MipmapFilterMode::Linear
                } else {
                    wgpu::MipmapFilterMode::Nearest
                },
                anisotropy_clamp: anisotropy.max(1),
                ..Default::default()
            });
            (texture, frames, sampler)
        };
        Ok(HwData {
            layout,
            _texture: texture._texture,
            view: texture.view,
            sampler,
            frames,
            levels: plan.levels,
            bytes: plan.texel_bytes + frame_bytes,
            single_page: !desc.array,
            mips,
        })
    }

    pub(crate) fn params(&self, count: u32, filter: Filter) -> HwParams {
        HwParams::new(&self.layout, &self.levels, count, filter, self.mips)
    }
}

/// How the atlas is bound: 2D for one page, else a 2D array.
pub(crate) fn view_dimension(single_page: bool) -> wgpu::TextureViewDimension {
    if single_page {
        wgpu::TextureViewDimension::D2
    } else {
        wgpu::TextureViewDimension::D2Array
    }
}

/// The hardware shader for the atlas' binding ([`view_dimension`]).
pub(crate) fn shader_source(single_page: bool) -> std::borrow::Cow<'static, str> {
    if single_page {
        meshcolors_gpu::shaders::hardware_single_page().into()
    } else {
        meshcolors_gpu::shaders::HARDWARE.into()
    }
}

/// The bindings of [`meshcolors_gpu::shaders::hardware_library`] (and of `HARDWARE`'s group 0):
/// frames, atlas, sampler, params, read by `stage`.
pub(crate) fn layout_entries(
    stage: wgpu::ShaderStages,
    single_page: bool,
) -> [wgpu::BindGroupLayoutEntry; 4] {
    use meshcolors_gpu::shaders::{
        HARDWARE_ATLAS_BINDING, HARDWARE_FRAMES_BINDING, HARDWARE_PARAMS_BINDING,
        HARDWARE_SAMPLER_BINDING,
    };
    use wgpu::BufferBindingType as B;
    [
        buffer_entry(
            HARDWARE_FRAMES_BINDING,
            stage,
            B::Storage { read_only: true },
        ),
        wgpu::BindGroupLayoutEntry {
            binding: HARDWARE_ATLAS_BINDING,
            visibility: stage,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: view_dimension(single_page),
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: HARDWARE_SAMPLER_BINDING,
            visibility: stage,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
        buffer_entry(HARDWARE_PARAMS_BINDING, stage, B::Uniform),
    ]
}

pub(crate) fn sampler_mode(filter: Filter) -> wgpu::FilterMode {
    match filter {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        _ => wgpu::FilterMode::Linear,
    }
}
