//! Reading a color texture back into a [`Frame`]: what [`crate::Renderer::render_offscreen`]
//! does with its target, and what a caller who drew into their own target needs to check it.

use meshcolors::Error;
use meshcolors_gpu::{Frame, ReadbackFormat};

use crate::GpuContext;

/// The [`ReadbackFormat`] of a wgpu color format, [`Error::Unsupported`] for the formats a
/// [`Frame`] cannot hold (anything but 8-bit RGBA / BGRA, unorm or sRGB, `Rgba16Float`,
/// `Rgba32Float`, and `Rgba32Uint`, read as the bit patterns of `f32` colors:
/// [`ReadbackFormat::Rgba32FloatBits`], what the renderer's built-in fragment shaders write
/// into an `Rgba32Uint` target).
pub fn readback_format(format: wgpu::TextureFormat) -> Result<ReadbackFormat, Error> {
    use wgpu::TextureFormat as F;
    Ok(match format {
        F::Rgba8Unorm => ReadbackFormat::Rgba8Unorm,
        F::Rgba8UnormSrgb => ReadbackFormat::Rgba8UnormSrgb,
        F::Bgra8Unorm => ReadbackFormat::Bgra8Unorm,
        F::Bgra8UnormSrgb => ReadbackFormat::Bgra8UnormSrgb,
        F::Rgba16Float => ReadbackFormat::Rgba16Float,
        F::Rgba32Float => ReadbackFormat::Rgba32Float,
        F::Rgba32Uint => ReadbackFormat::Rgba32FloatBits,
        other => {
            return Err(Error::Unsupported(format!(
                "reading back {other:?} (8-bit RGBA or BGRA, unorm or sRGB, Rgba16Float, \
                 Rgba32Float, or Rgba32Uint holding f32 bits)"
            )));
        }
    })
}

/// Copies mip 0, layer 0 of `texture` (single-sampled, with `COPY_SRC`, of a
/// [`readback_format`]) to the CPU as linear colors (an sRGB texture's codes decoded through
/// the sRGB curve), blocking ([`read_texture_async`] run to completion; native only).
#[cfg(not(target_arch = "wasm32"))]
pub fn read_texture(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Frame, Error> {
    pollster::block_on(read_texture_async(ctx, texture))
}

/// [`read_texture`] awaiting the copy and the map.
///
/// Errors: [`Error::Unsupported`] for a multisampled texture (resolve it first), one without
/// `COPY_SRC` or of another format; [`Error::TooLarge`] when the readback buffer is over the
/// device's limits; [`Error::Backend`] for device failures.
pub async fn read_texture_async(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Frame, Error> {
    let format = readback_format(texture.format())?;
    if texture.sample_count() != 1 {
        return Err(Error::Unsupported(
            "reading back a multisampled texture (resolve it into a single-sampled one)".into(),
        ));
    }
    if !texture.usage().contains(wgpu::TextureUsages::COPY_SRC) {
        return Err(Error::Unsupported(
            "reading back a texture without TextureUsages::COPY_SRC".into(),
        ));
    }
    let (width, height) = (texture.width(), texture.height());
    let bpp = format.bytes_per_pixel() as u32;
    let row = (width * bpp).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let size = u64::from(row) * u64::from(height);
    ctx.check_buffer("readback (bytes)", size, false)?;
    let (enc, buffer) = ctx
        .scoped_async("texture readback", || {
            let d = ctx.device();
            let buffer = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("meshcolors readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let mut enc = d.create_command_encoder(&Default::default());
            enc.copy_texture_to_buffer(
                texture.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(height),
                    },
                },
                wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
            );
            (enc, buffer)
        })
        .await?;
    ctx.submit_and_wait_async("texture readback", enc).await?;
    let bytes = ctx.read_buffer_async(&buffer, size).await?;
    Frame::from_rows(width, height, format, &bytes, row as usize)
}
