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
//!   that [`crate::HardwareShading`] builds the same texture on a caller's device as the
//!   sampler and renderer build on a [`GpuContext`].

use meshcolors::layout::TextureLayout;
use meshcolors::{Error, Filter, FilterPrecision, MipChain, TexelFormat};
use meshcolors_gpu::{HardwarePlan, HwParams, LevelEntry, MAX_LEVELS};

use crate::GpuContext;
use crate::context::{buffer_with_data, error_scoped};
use crate::software::buffer_entry;
use crate::{check_buffer_size, check_texture_size};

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
    /// Lays `chain` out and uploads it to `device` through `queue`, inside error scopes of its
    /// own (installs nothing on the device). Filterability is the caller's to check.
    pub(crate) async fn upload(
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
        let limits = &device.limits();
        let layout = options.build_layout(
            chain,
            format,
            limits.max_texture_dimension_2d,
            limits.max_texture_array_layers,
            "texture array layers (layout pages)",
        )?;
        let pages = layout.page_count();
        let plan = HardwarePlan::new(
            chain,
            &layout,
            mips,
            options.pow2_extent,
            limits.max_texture_dimension_2d,
        );
        let size = plan.size;
        if anisotropy > 1 && plan.mip_count != 1 {
            // The anisotropic sampler picks and blends hardware mips from the derivatives:
            // only a layout of one mip (tight levels) leaves the level to the shader.
            return Err(Error::Unsupported(format!(
                "anisotropic hardware filtering needs the levels in one mip (tight \
                 placement); this layout has {} mips",
                plan.mip_count
            )));
        }
        check_texture_size(limits, "mesh-color layout texture", size[0], size[1])?;
        let frame_bytes = std::mem::size_of_val(layout.frames()) as u64;
        check_buffer_size(limits, "face frames (bytes)", frame_bytes, true)?;
        // A one-page atlas is bound as a plain 2D texture (`shaders::hardware_single_page`):
        // wgpu's GL backend makes a one-layer texture a `TEXTURE_2D`, which a 2D-array view
        // cannot read. For the same reason, on GL a square array of a multiple of six layers
        // (a cube map there) gets one more, unused layer.
        let single_page = pages == 1;
        let cube_guess = device.adapter_info().backend == wgpu::Backend::Gl
            && pages % 6 == 0
            && size[0] == size[1];
        let layers = pages + u32::from(cube_guess);
        let (texture, frames, sampler) = error_scoped(device, "hardware layout upload", || {
            // Level by level: only one level's bytes are held at a time.
            let d = device;
            let texture = d.create_texture(&wgpu::TextureDescriptor {
                label: Some("meshcolors layout"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: layers,
                },
                mip_level_count: plan.mip_count,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu_format(format),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            for u in plan.uploads(&layout) {
                let Some(data) = layout.level_bytes(u.page, u.level)? else {
                    continue;
                };
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: u.mip,
                        origin: wgpu::Origin3d {
                            x: u.offset[0],
                            y: u.offset[1],
                            z: u.page,
                        },
                        aspect: wgpu::TextureAspect::All,
                    },
                    &data,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(u.extent[0] * format.bytes_per_texel()),
                        rows_per_image: Some(u.extent[1]),
                    },
                    wgpu::Extent3d {
                        width: u.extent[0],
                        height: u.extent[1],
                        depth_or_array_layers: 1,
                    },
                );
            }
            let frames = buffer_with_data(
                device,
                queue,
                "meshcolors face frames",
                bytemuck::cast_slice(layout.frames()),
                wgpu::BufferUsages::STORAGE,
            );
            // Anisotropic: wgpu requires every filter linear with a clamp above 1 (one
            // mip, so the mip filter changes nothing).
            let sampler = d.create_sampler(&wgpu::SamplerDescriptor {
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
            Ok::<_, Error>((texture, frames, sampler))
        })
        .await??;
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(view_dimension(single_page)),
            array_layer_count: Some(pages),
            ..Default::default()
        });
        Ok(HwData {
            layout,
            _texture: texture,
            view,
            sampler,
            frames,
            levels: plan.levels,
            bytes: plan.texel_bytes + frame_bytes,
            single_page,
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
