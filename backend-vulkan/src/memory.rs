//! Buffers, images and their memory.
//!
//! # Design
//! One `VkDeviceMemory` per buffer or image (a dedicated allocation). The backend creates a
//! handful of objects per mesh, far below `maxMemoryAllocationCount` (at least 4096), so a
//! sub-allocator would add code without saving anything measurable. Sizes are checked against
//! the device's limits and its memory heaps *before* calling Vulkan, so an oversized request
//! is [`Error::TooLarge`], not a driver failure.

use std::sync::Arc;

use ash::vk;
use meshcolors::Error;

use crate::GpuContext;
use crate::context::Shared;
use crate::conv::{vk_err, vk_result};

/// Where a buffer's memory lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Location {
    /// Host-visible and coherent: written and read by mapping.
    Host,
    /// Device-local when the device has such memory that is not host-visible; filled and read
    /// through staging copies.
    Device,
}

fn find_memory_type(
    mem: &vk::PhysicalDeviceMemoryProperties,
    bits: u32,
    want: vk::MemoryPropertyFlags,
) -> Option<u32> {
    (0..mem.memory_type_count).find(|&i| {
        bits & (1 << i) != 0 && mem.memory_types[i as usize].property_flags.contains(want)
    })
}

/// Allocates memory for `req`, checking the heap size first.
fn allocate(
    sh: &Shared,
    req: vk::MemoryRequirements,
    location: Location,
    what: &'static str,
) -> Result<(vk::DeviceMemory, bool), Error> {
    let host = vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
    let (ty, mapped) = match location {
        Location::Host => (
            find_memory_type(&sh.memory, req.memory_type_bits, host),
            true,
        ),
        Location::Device => {
            match find_memory_type(
                &sh.memory,
                req.memory_type_bits,
                vk::MemoryPropertyFlags::DEVICE_LOCAL,
            ) {
                Some(t) => {
                    let f = sh.memory.memory_types[t as usize].property_flags;
                    (Some(t), f.contains(host))
                }
                None => (
                    find_memory_type(&sh.memory, req.memory_type_bits, host),
                    true,
                ),
            }
        }
    };
    let ty = ty.ok_or_else(|| Error::Unsupported(format!("no suitable memory type for {what}")))?;
    let heap = sh.memory.memory_types[ty as usize].heap_index;
    let heap_size = sh.memory.memory_heaps[heap as usize].size;
    if req.size > heap_size {
        return Err(Error::TooLarge {
            what,
            size: req.size,
            limit: heap_size,
        });
    }
    let info = vk::MemoryAllocateInfo::default()
        .allocation_size(req.size)
        .memory_type_index(ty);
    // SAFETY: the device is valid and the memory is freed by the owning object's drop.
    let m = unsafe { sh.device.allocate_memory(&info, None) }
        .map_err(|r| vk_err(r, "vkAllocateMemory"))?;
    Ok((m, mapped))
}

/// A buffer and its memory, destroyed on drop.
#[derive(Debug)]
pub(crate) struct Buffer {
    sh: Arc<Shared>,
    pub(crate) raw: vk::Buffer,
    memory: vk::DeviceMemory,
    size: u64,
    mapped: bool,
    pub(crate) usage: vk::BufferUsageFlags,
}

impl Buffer {
    /// A buffer of `size` bytes (at least 1) for `usage`. Errors: [`Error::TooLarge`] when the
    /// size exceeds the memory heap (or, for storage buffers, `maxStorageBufferRange`),
    /// [`Error::Backend`] when Vulkan fails (out of memory included).
    pub(crate) fn new(
        ctx: &GpuContext,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: Location,
    ) -> Result<Buffer, Error> {
        let sh = &ctx.shared;
        let size = size.max(4);
        let lim = &sh.props.limits;
        if usage.contains(vk::BufferUsageFlags::STORAGE_BUFFER)
            && size > u64::from(lim.max_storage_buffer_range)
        {
            return Err(Error::TooLarge {
                what: "storage buffer",
                size,
                limit: u64::from(lim.max_storage_buffer_range),
            });
        }
        if usage.contains(vk::BufferUsageFlags::UNIFORM_BUFFER)
            && size > u64::from(lim.max_uniform_buffer_range)
        {
            return Err(Error::TooLarge {
                what: "uniform buffer",
                size,
                limit: u64::from(lim.max_uniform_buffer_range),
            });
        }
        // Larger than every heap: refused here, so the caller gets the sizes, not a driver
        // failure (some drivers fail vkCreateBuffer itself with OUT_OF_DEVICE_MEMORY).
        let heaps = &sh.memory.memory_heaps[..sh.memory.memory_heap_count as usize];
        let largest = heaps.iter().map(|h| h.size).max().unwrap_or(0);
        if size > largest {
            return Err(Error::TooLarge {
                what: "buffer (bytes, largest memory heap)",
                size,
                limit: largest,
            });
        }
        let usage = usage | vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info; destroyed on every failure path and in drop.
        let raw = unsafe { sh.device.create_buffer(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateBuffer"))?;
        // SAFETY: `raw` is a buffer of this device.
        let req = unsafe { sh.device.get_buffer_memory_requirements(raw) };
        let (memory, mapped) = match allocate(sh, req, location, "buffer memory") {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: `raw` is unused and unbound.
                unsafe { sh.device.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        // SAFETY: fresh memory of a type allowed by `req`, offset 0.
        if let Err(r) = unsafe { sh.device.bind_buffer_memory(raw, memory, 0) } {
            // SAFETY: neither object is in use.
            unsafe {
                sh.device.destroy_buffer(raw, None);
                sh.device.free_memory(memory, None);
            }
            return Err(vk_err(r, "vkBindBufferMemory"));
        }
        Ok(Buffer {
            sh: sh.clone(),
            raw,
            memory,
            size,
            mapped,
            usage,
        })
    }

    /// A buffer holding `data`.
    pub(crate) fn with_data(
        ctx: &GpuContext,
        data: &[u8],
        usage: vk::BufferUsageFlags,
        location: Location,
    ) -> Result<Buffer, Error> {
        let b = Buffer::new(ctx, data.len() as u64, usage, location)?;
        b.write(ctx, 0, data)?;
        Ok(b)
    }

    fn check_range(&self, offset: u64, len: usize) -> Result<(), Error> {
        let end = offset.checked_add(len as u64);
        if end.is_none_or(|e| e > self.size) {
            return Err(Error::TooLarge {
                what: "buffer access end",
                size: end.unwrap_or(u64::MAX),
                limit: self.size,
            });
        }
        Ok(())
    }

    /// Writes `data` at `offset`, through a staging buffer when the memory is not mappable.
    /// The caller must not have GPU work using the range in flight (every submit here waits).
    pub(crate) fn write(&self, ctx: &GpuContext, offset: u64, data: &[u8]) -> Result<(), Error> {
        self.check_range(offset, data.len())?;
        if data.is_empty() {
            return Ok(());
        }
        if self.mapped {
            let d = &self.sh.device;
            // SAFETY: host-visible coherent memory, range checked above, not mapped elsewhere
            // (this crate maps only for the duration of a copy); no GPU work is in flight
            // because every submission waits for completion.
            unsafe {
                let p = vk_result(
                    d.map_memory(
                        self.memory,
                        offset,
                        data.len() as u64,
                        vk::MemoryMapFlags::empty(),
                    ),
                    "vkMapMemory",
                )?;
                std::ptr::copy_nonoverlapping(data.as_ptr(), p.cast::<u8>(), data.len());
                d.unmap_memory(self.memory);
            }
            return Ok(());
        }
        let staging = Buffer::with_data(ctx, data, vk::BufferUsageFlags::empty(), Location::Host)?;
        let d = &self.sh.device;
        ctx.submit(|cmd| {
            let region = [vk::BufferCopy::default()
                .src_offset(0)
                .dst_offset(offset)
                .size(data.len() as u64)];
            // SAFETY: both buffers are alive until `submit` returns, ranges checked.
            unsafe { d.cmd_copy_buffer(cmd, staging.raw, self.raw, &region) };
            Ok(())
        })
    }

    /// Reads `out.len()` bytes from `offset`.
    pub(crate) fn read(&self, ctx: &GpuContext, offset: u64, out: &mut [u8]) -> Result<(), Error> {
        self.check_range(offset, out.len())?;
        if out.is_empty() {
            return Ok(());
        }
        if self.mapped {
            let d = &self.sh.device;
            // SAFETY: as in `write`; coherent memory needs no invalidate.
            unsafe {
                let p = vk_result(
                    d.map_memory(
                        self.memory,
                        offset,
                        out.len() as u64,
                        vk::MemoryMapFlags::empty(),
                    ),
                    "vkMapMemory",
                )?;
                std::ptr::copy_nonoverlapping(p.cast::<u8>(), out.as_mut_ptr(), out.len());
                d.unmap_memory(self.memory);
            }
            return Ok(());
        }
        let staging = Buffer::new(
            ctx,
            out.len() as u64,
            vk::BufferUsageFlags::empty(),
            Location::Host,
        )?;
        let d = &self.sh.device;
        ctx.submit(|cmd| {
            let region = [vk::BufferCopy::default()
                .src_offset(offset)
                .dst_offset(0)
                .size(out.len() as u64)];
            // SAFETY: both buffers are alive until `submit` returns, ranges checked.
            unsafe { d.cmd_copy_buffer(cmd, self.raw, staging.raw, &region) };
            Ok(())
        })?;
        staging.read(ctx, 0, out)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: every submission waits for completion, so the GPU no longer uses them.
        unsafe {
            self.sh.device.destroy_buffer(self.raw, None);
            self.sh.device.free_memory(self.memory, None);
        }
    }
}

/// A 2D image (one mip level, one layer, optimal tiling), its memory and a view; destroyed on
/// drop. It is kept in `SHADER_READ_ONLY_OPTIMAL` (sampled images) or `GENERAL` between uses.
#[derive(Debug)]
pub(crate) struct Image {
    sh: Arc<Shared>,
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    memory: vk::DeviceMemory,
    /// Width and height in texels.
    pub(crate) extent: vk::Extent2D,
    pub(crate) format: vk::Format,
    pub(crate) aspect: vk::ImageAspectFlags,
    pub(crate) usage: vk::ImageUsageFlags,
    pub(crate) layers: u32,
    pub(crate) mips: u32,
}

/// How to create an [`Image`] with layers or mip levels ([`Image::with_desc`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ImageDesc {
    /// Width of mip 0.
    pub(crate) width: u32,
    /// Height of mip 0.
    pub(crate) height: u32,
    /// Array layers.
    pub(crate) layers: u32,
    /// Mip levels.
    pub(crate) mips: u32,
    /// The format.
    pub(crate) format: vk::Format,
    /// The usage.
    pub(crate) usage: vk::ImageUsageFlags,
    /// View it as a 2D array (`texture_2d_array`) rather than a 2D image.
    pub(crate) array_view: bool,
}

/// One rectangle to upload with [`Image::upload_regions`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Region<'a> {
    /// The mip level.
    pub(crate) mip: u32,
    /// The array layer.
    pub(crate) layer: u32,
    /// Texel offset in the mip.
    pub(crate) offset: [u32; 2],
    /// Width and height.
    pub(crate) extent: [u32; 2],
    /// Tightly packed texels, `extent[0] * extent[1]` of them.
    pub(crate) data: &'a [u8],
}

/// Bytes per texel of the formats this crate reads and writes.
pub(crate) fn format_bytes(f: vk::Format) -> Option<u32> {
    Some(match f {
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB | vk::Format::D32_SFLOAT => 4,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT => 16,
        _ => return None,
    })
}

impl Image {
    /// A `width x height` image of `format` for `usage`. Errors: [`Error::TooLarge`] past
    /// `maxImageDimension2D`, [`Error::Unsupported`] when the format lacks a feature `usage`
    /// needs, [`Error::Backend`] on Vulkan failure.
    pub(crate) fn new(
        ctx: &GpuContext,
        width: u32,
        height: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> Result<Image, Error> {
        Image::with_desc(
            ctx,
            &ImageDesc {
                width,
                height,
                layers: 1,
                mips: 1,
                format,
                usage,
                array_view: false,
            },
        )
    }

    /// An image with layers and mips. Errors as [`Image::new`], plus [`Error::TooLarge`] past
    /// `maxImageArrayLayers` or more mips than the size has.
    pub(crate) fn with_desc(ctx: &GpuContext, desc: &ImageDesc) -> Result<Image, Error> {
        Image::create(ctx, desc, vk::SampleCountFlags::TYPE_1)
    }

    /// A one-layer, one-mip attachment of `samples` samples (a multisampled target the tests
    /// render into; never sampled, copied or read back).
    #[cfg(test)]
    pub(crate) fn multisampled(
        ctx: &GpuContext,
        (width, height): (u32, u32),
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        samples: vk::SampleCountFlags,
    ) -> Result<Image, Error> {
        let desc = ImageDesc {
            width,
            height,
            layers: 1,
            mips: 1,
            format,
            usage,
            array_view: false,
        };
        Image::create(ctx, &desc, samples)
    }

    fn create(
        ctx: &GpuContext,
        desc: &ImageDesc,
        samples: vk::SampleCountFlags,
    ) -> Result<Image, Error> {
        let &ImageDesc {
            width,
            height,
            layers,
            mips,
            format,
            usage,
            array_view,
        } = desc;
        let sh = &ctx.shared;
        let max_layers = sh.props.limits.max_image_array_layers;
        if layers > max_layers || layers == 0 {
            return Err(Error::TooLarge {
                what: "image array layers",
                size: u64::from(layers),
                limit: u64::from(max_layers),
            });
        }
        let max_mips = 32 - width.max(height).max(1).leading_zeros();
        if mips > max_mips || mips == 0 {
            return Err(Error::TooLarge {
                what: "image mip levels",
                size: u64::from(mips),
                limit: u64::from(max_mips),
            });
        }
        let max = sh.props.limits.max_image_dimension2_d;
        for (what, v) in [("image width", width), ("image height", height)] {
            if v > max {
                return Err(Error::TooLarge {
                    what,
                    size: u64::from(v),
                    limit: u64::from(max),
                });
            }
            if v == 0 {
                return Err(Error::Backend(format!("{what} is 0")));
            }
        }
        let feats = ctx.format_features(format);
        let needs = [
            (
                vk::ImageUsageFlags::SAMPLED,
                vk::FormatFeatureFlags::SAMPLED_IMAGE,
            ),
            (
                vk::ImageUsageFlags::STORAGE,
                vk::FormatFeatureFlags::STORAGE_IMAGE,
            ),
            (
                vk::ImageUsageFlags::COLOR_ATTACHMENT,
                vk::FormatFeatureFlags::COLOR_ATTACHMENT,
            ),
            (
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT,
            ),
        ];
        for (u, f) in needs {
            if usage.contains(u) && !feats.contains(f) {
                return Err(Error::Unsupported(format!("{format:?} lacks {f:?}")));
            }
        }
        let aspect = if format == vk::Format::D32_SFLOAT {
            vk::ImageAspectFlags::DEPTH
        } else {
            vk::ImageAspectFlags::COLOR
        };
        let usage = usage | vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(mips)
            .array_layers(layers)
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info; destroyed on failure paths and in drop.
        let raw = unsafe { sh.device.create_image(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateImage"))?;
        // SAFETY: `raw` is an image of this device.
        let req = unsafe { sh.device.get_image_memory_requirements(raw) };
        let memory = match allocate(sh, req, Location::Device, "image memory") {
            Ok((m, _)) => m,
            Err(e) => {
                // SAFETY: `raw` is unused.
                unsafe { sh.device.destroy_image(raw, None) };
                return Err(e);
            }
        };
        // SAFETY: fresh memory of an allowed type.
        let bound = unsafe { sh.device.bind_image_memory(raw, memory, 0) };
        let view = bound.and_then(|()| {
            let vinfo = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(if array_view {
                    vk::ImageViewType::TYPE_2D_ARRAY
                } else {
                    vk::ImageViewType::TYPE_2D
                })
                .format(format)
                .subresource_range(full_range(aspect, mips, layers));
            // SAFETY: `raw` is bound to memory.
            unsafe { sh.device.create_image_view(&vinfo, None) }
        });
        let view = match view {
            Ok(v) => v,
            Err(r) => {
                // SAFETY: neither object is in use.
                unsafe {
                    sh.device.destroy_image(raw, None);
                    sh.device.free_memory(memory, None);
                }
                return Err(vk_err(r, "vkBindImageMemory/vkCreateImageView"));
            }
        };
        Ok(Image {
            sh: sh.clone(),
            raw,
            view,
            memory,
            extent: vk::Extent2D { width, height },
            format,
            aspect,
            usage,
            layers,
            mips,
        })
    }

    fn byte_len(&self) -> Result<usize, Error> {
        if self.layers != 1 || self.mips != 1 {
            return Err(Error::Unsupported(
                "whole-image upload or read of a layered or mipmapped image (use upload_regions)"
                    .into(),
            ));
        }
        let bpt = format_bytes(self.format)
            .ok_or_else(|| Error::Unsupported(format!("texel size of {:?}", self.format)))?;
        Ok(self.extent.width as usize * self.extent.height as usize * bpt as usize)
    }

    #[cfg(test)]
    /// Uploads tightly packed texels (row-major) of a one-layer, one-mip image and leaves it in
    /// `final_layout`.
    pub(crate) fn upload(
        &self,
        ctx: &GpuContext,
        data: &[u8],
        final_layout: vk::ImageLayout,
    ) -> Result<(), Error> {
        let n = self.byte_len()?;
        if data.len() != n {
            return Err(Error::LengthMismatch {
                what: "image bytes",
                expected: n,
                actual: data.len(),
            });
        }
        let staging = Buffer::with_data(ctx, data, vk::BufferUsageFlags::empty(), Location::Host)?;
        let d = &self.sh.device;
        ctx.submit(|cmd| {
            barrier(
                d,
                cmd,
                self,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            );
            let region = [self.copy_region()];
            // SAFETY: the staging buffer holds exactly the image's texels; the image is in
            // TRANSFER_DST_OPTIMAL after the barrier above.
            unsafe {
                d.cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw,
                    self.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &region,
                )
            };
            barrier(
                d,
                cmd,
                self,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                final_layout,
            );
            Ok(())
        })
    }

    /// Clears every texel of every layer and mip to zero, uploads `regions`, and leaves the
    /// image in `final_layout`. Zeroing first means texels no region covers hold 0, not
    /// whatever the memory held (which, in a float format, could be NaN and poison a filter
    /// weight of 0).
    pub(crate) fn upload_regions(
        &self,
        ctx: &GpuContext,
        regions: &[Region<'_>],
        final_layout: vk::ImageLayout,
    ) -> Result<(), Error> {
        let bpt = format_bytes(self.format)
            .ok_or_else(|| Error::Unsupported(format!("texel size of {:?}", self.format)))?;
        let mut staging_data = Vec::new();
        let mut copies = Vec::with_capacity(regions.len());
        for r in regions {
            let mw = (self.extent.width >> r.mip).max(1);
            let mh = (self.extent.height >> r.mip).max(1);
            let fits = r.mip < self.mips
                && r.layer < self.layers
                && u64::from(r.offset[0]) + u64::from(r.extent[0]) <= u64::from(mw)
                && u64::from(r.offset[1]) + u64::from(r.extent[1]) <= u64::from(mh);
            if !fits {
                return Err(Error::Backend(format!(
                    "upload region {r:?} outside the image",
                    r = (r.mip, r.layer, r.offset, r.extent)
                )));
            }
            let n = r.extent[0] as usize * r.extent[1] as usize * bpt as usize;
            if r.data.len() != n {
                return Err(Error::LengthMismatch {
                    what: "region bytes",
                    expected: n,
                    actual: r.data.len(),
                });
            }
            if n == 0 {
                continue;
            }
            // Buffer offsets of image copies must be multiples of the texel size (and 4).
            while staging_data.len() % 16 != 0 {
                staging_data.push(0);
            }
            copies.push(
                vk::BufferImageCopy::default()
                    .buffer_offset(staging_data.len() as u64)
                    .image_subresource(vk::ImageSubresourceLayers {
                        aspect_mask: self.aspect,
                        mip_level: r.mip,
                        base_array_layer: r.layer,
                        layer_count: 1,
                    })
                    .image_offset(vk::Offset3D {
                        x: r.offset[0] as i32,
                        y: r.offset[1] as i32,
                        z: 0,
                    })
                    .image_extent(vk::Extent3D {
                        width: r.extent[0],
                        height: r.extent[1],
                        depth: 1,
                    }),
            );
            staging_data.extend_from_slice(r.data);
        }
        let staging = if staging_data.is_empty() {
            None
        } else {
            Some(Buffer::with_data(
                ctx,
                &staging_data,
                vk::BufferUsageFlags::empty(),
                Location::Host,
            )?)
        };
        let d = &self.sh.device;
        ctx.submit(|cmd| {
            barrier(
                d,
                cmd,
                self,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            );
            let zero = vk::ClearColorValue { float32: [0.0; 4] };
            let all = [full_range(self.aspect, self.mips, self.layers)];
            // SAFETY: the image is in TRANSFER_DST_OPTIMAL (a valid clear layout) and has
            // TRANSFER_DST usage; a full-pipeline barrier orders the clear before the copies.
            unsafe {
                d.cmd_clear_color_image(
                    cmd,
                    self.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &zero,
                    &all,
                )
            };
            barrier(
                d,
                cmd,
                self,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            );
            if let Some(st) = &staging {
                // SAFETY: every region was checked to lie inside the image and its bytes inside
                // the staging buffer.
                unsafe {
                    d.cmd_copy_buffer_to_image(
                        cmd,
                        st.raw,
                        self.raw,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &copies,
                    )
                };
            }
            barrier(
                d,
                cmd,
                self,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                final_layout,
            );
            Ok(())
        })
    }

    fn copy_region(&self) -> vk::BufferImageCopy {
        vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: self.aspect,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            })
    }

    /// Reads the texels of a one-layer, one-mip image back, tightly packed; `layout` is the
    /// layout the image is in now, and it is left in that layout.
    pub(crate) fn read(&self, ctx: &GpuContext, layout: vk::ImageLayout) -> Result<Vec<u8>, Error> {
        let n = self.byte_len()?;
        let staging = Buffer::new(ctx, n as u64, vk::BufferUsageFlags::empty(), Location::Host)?;
        let d = &self.sh.device;
        ctx.submit(|cmd| {
            barrier(d, cmd, self, layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
            let region = [self.copy_region()];
            // SAFETY: the image is in TRANSFER_SRC_OPTIMAL; the buffer holds `n` bytes.
            unsafe {
                d.cmd_copy_image_to_buffer(
                    cmd,
                    self.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    staging.raw,
                    &region,
                )
            };
            barrier(d, cmd, self, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, layout);
            Ok(())
        })?;
        let mut out = vec![0u8; n];
        staging.read(ctx, 0, &mut out)?;
        Ok(out)
    }
}

pub(crate) fn full_range(
    aspect: vk::ImageAspectFlags,
    mips: u32,
    layers: u32,
) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: mips,
        base_array_layer: 0,
        layer_count: layers,
    }
}

/// A full pipeline barrier for a layout transition. Coarse (all commands to all commands): the
/// backend submits one batch at a time, so finer stages would not overlap anything.
pub(crate) fn barrier(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    img: &Image,
    from: vk::ImageLayout,
    to: vk::ImageLayout,
) {
    let b = [vk::ImageMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::MEMORY_WRITE)
        .dst_access_mask(vk::AccessFlags::MEMORY_READ | vk::AccessFlags::MEMORY_WRITE)
        .old_layout(from)
        .new_layout(to)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(img.raw)
        .subresource_range(full_range(img.aspect, img.mips, img.layers))];
    // SAFETY: `cmd` is recording; the image is alive for the submission.
    unsafe {
        d.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::ALL_COMMANDS,
            vk::PipelineStageFlags::ALL_COMMANDS,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &b,
        )
    };
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: every submission waits for completion, so the GPU no longer uses them.
        unsafe {
            self.sh.device.destroy_image_view(self.view, None);
            self.sh.device.destroy_image(self.raw, None);
            self.sh.device.free_memory(self.memory, None);
        }
    }
}

/// A `VkSampler`, destroyed on drop.
#[derive(Debug)]
pub(crate) struct TextureSampler {
    sh: Arc<Shared>,
    pub(crate) raw: vk::Sampler,
}

impl TextureSampler {
    /// A sampler with `filter` for magnification and minification, nearest mip selection (the
    /// shaders name the mip explicitly), clamp to edge, normalised coordinates.
    pub(crate) fn new(ctx: &GpuContext, filter: vk::Filter) -> Result<TextureSampler, Error> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .min_lod(0.0)
            .max_lod(vk::LOD_CLAMP_NONE);
        // SAFETY: valid device; destroyed in drop.
        let raw = unsafe { ctx.shared.device.create_sampler(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateSampler"))?;
        Ok(TextureSampler {
            sh: ctx.shared.clone(),
            raw,
        })
    }

    /// An anisotropic sampler: linear magnification, minification and mip filters,
    /// anisotropy on with clamp `max_anisotropy`, clamp to edge. The device must have had
    /// `samplerAnisotropy` enabled ([`GpuContext::max_sampler_anisotropy`]).
    pub(crate) fn anisotropic(
        ctx: &GpuContext,
        max_anisotropy: f32,
    ) -> Result<TextureSampler, Error> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .anisotropy_enable(true)
            .max_anisotropy(max_anisotropy)
            .min_lod(0.0)
            .max_lod(vk::LOD_CLAMP_NONE);
        // SAFETY: valid device with samplerAnisotropy enabled (checked by the callers);
        // destroyed in drop.
        let raw = unsafe { ctx.shared.device.create_sampler(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateSampler"))?;
        Ok(TextureSampler {
            sh: ctx.shared.clone(),
            raw,
        })
    }
}

impl Drop for TextureSampler {
    fn drop(&mut self) {
        // SAFETY: no submission is in flight (every submit waits).
        unsafe { self.sh.device.destroy_sampler(self.raw, None) };
    }
}
