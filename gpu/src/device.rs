//! [`GpuDevice`]: the little a GPU backend offers so that the compute sampler
//! ([`crate::GpuSampler`]) is written once: buffers, a 2D (array) texture filled from a
//! [`HardwarePlan`]'s regions, samplers, compute pipelines from WGSL, one dispatch with
//! readback, and the device's limits.
//!
//! # Contract
//! In the spirit of wgpu-hal: the caller ([`crate::GpuSampler`]) validates everything it can
//! foresee before calling (sizes against [`DeviceLimits`], formats with
//! [`GpuDevice::check_filterable`], bindings against the shader it compiled), so a method's
//! only errors are what a caller cannot foresee: [`Error::Backend`] for a device failure
//! (validation the backend still catches, out of memory, device lost), [`Error::TooLarge`]
//! where a backend has a limit [`DeviceLimits`] does not name (a memory heap), and
//! [`Error::Unsupported`] from [`GpuDevice::check_filterable`]. Misuse (a binding the shader
//! lacks, a write past a buffer's end) is a caller's bug, reported as [`Error::Backend`],
//! never a panic.
//!
//! Two backends implementing this contract on the same device give the same bytes to the same
//! shaders, so their results agree bit for bit.
//!
//! The methods are `async` so that a backend that must not block (wgpu in a browser) awaits its
//! error scopes and readbacks; a backend whose calls complete at once (Vulkan, which waits for
//! every submission) returns futures that are ready on their first poll.

use alloc::string::String;
use alloc::vec::Vec;
use core::fmt::Debug;
use core::future::Future;

use meshcolors::layout::TextureLayout;
use meshcolors::{Error, FilterPrecision, TexelFormat};

#[cfg(doc)]
use crate::HardwarePlan;
use crate::LevelUpload;

/// The device limits the sampler sizes its work by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceLimits {
    /// Bytes a buffer bound whole as a storage buffer may hold.
    pub max_storage_binding: u64,
    /// Bytes any buffer may hold (`u64::MAX` where only the binding limit applies).
    pub max_buffer: u64,
    /// Workgroups of one dispatch in `x`.
    pub max_workgroups: u32,
    /// Width and height of a 2D texture.
    pub max_texture_dimension: u32,
    /// Layers of a 2D array texture.
    pub max_texture_layers: u32,
}

impl DeviceLimits {
    /// [`Error::TooLarge`] naming `what` unless a buffer of `size` bytes fits
    /// [`DeviceLimits::max_buffer`] and, when `storage` (bound whole as a storage buffer),
    /// [`DeviceLimits::max_storage_binding`].
    pub fn check_buffer(&self, what: &'static str, size: u64, storage: bool) -> Result<(), Error> {
        if size > self.max_buffer {
            return Err(Error::TooLarge {
                what,
                size,
                limit: self.max_buffer,
            });
        }
        if storage && size > self.max_storage_binding {
            return Err(Error::TooLarge {
                what,
                size,
                limit: self.max_storage_binding,
            });
        }
        Ok(())
    }

    /// [`Error::TooLarge`] unless a `width x height` texture fits
    /// [`DeviceLimits::max_texture_dimension`]; [`Error::Unsupported`] when it is empty.
    pub fn check_texture(&self, what: &'static str, width: u32, height: u32) -> Result<(), Error> {
        let big = width.max(height);
        if big > self.max_texture_dimension {
            return Err(Error::TooLarge {
                what,
                size: u64::from(big),
                limit: u64::from(self.max_texture_dimension),
            });
        }
        if width == 0 || height == 0 {
            return Err(Error::Unsupported(alloc::format!(
                "{what}: empty ({width} x {height})"
            )));
        }
        Ok(())
    }

    /// Largest number of queries of `query_bytes` one dispatch takes
    /// ([`crate::chunk_capacity`] on these limits).
    pub fn chunk_capacity(&self, query_bytes: u64) -> u64 {
        crate::chunk_capacity(
            self.max_workgroups,
            self.max_storage_binding.min(self.max_buffer),
            query_bytes,
        )
    }
}

/// The words a backend's reports use, so that its sampler's [`meshcolors::SamplerInfo`] and
/// errors read as they always did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceNames {
    /// [`meshcolors::SamplerInfo::backend`] (`"wgpu"`, `"vulkan"`).
    pub backend: &'static str,
    /// What the backend calls a sampled GPU texture in [`crate::HardwareOptions::describe`].
    pub texture: &'static str,
    /// The `what` of [`Error::TooLarge`] when a layout has more pages than the device has
    /// texture layers.
    pub layers: &'static str,
}

/// What a buffer is for; it decides where it lives and how it may be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BufferUse {
    /// Read by shaders as a read-only storage buffer.
    Storage,
    /// Read by shaders as a uniform buffer.
    Uniform,
    /// Written by a dispatch (read-write storage) and read back by [`GpuDevice::dispatch`].
    Output,
}

/// How a compute pipeline's `@group(0)` binding is declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BindingKind {
    /// `var<storage, read>`.
    Storage,
    /// `var<storage, read_write>`.
    Output,
    /// `var<uniform>`.
    Uniform,
    /// A filterable float `texture_2d` (`array: false`) or `texture_2d_array`.
    Texture {
        /// A 2D array view.
        array: bool,
    },
    /// A filtering `sampler`.
    Sampler,
}

/// A sampled texture's description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextureDesc {
    /// Texel format (checked filterable by the caller).
    pub format: TexelFormat,
    /// Width and height of mip 0 (within [`DeviceLimits::max_texture_dimension`], non-zero).
    pub size: [u32; 2],
    /// Layers (at most [`DeviceLimits::max_texture_layers`]).
    pub layers: u32,
    /// Mip levels (a full chain at most).
    pub mips: u32,
    /// Bound as a 2D array (else as a plain 2D texture, `layers` is then 1).
    pub array: bool,
}

/// A sampler's filter; addressing is clamp-to-edge, mips nearest (the shaders pick levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SamplerFilter {
    /// Nearest texel.
    Nearest,
    /// Bilinear.
    Linear,
}

/// A resource bound at a binding of `@group(0)`.
#[derive(Debug)]
pub enum Resource<'a, D: GpuDevice + ?Sized> {
    /// A whole buffer.
    Buffer(&'a D::Buffer),
    /// A texture (its whole view).
    Texture(&'a D::Texture),
    /// A sampler.
    Sampler(&'a D::Sampler),
}

/// `@group(0) @binding(binding)` gets `resource`.
#[derive(Debug)]
pub struct Binding<'a, D: GpuDevice + ?Sized> {
    /// `@binding`.
    pub binding: u32,
    /// The resource.
    pub resource: Resource<'a, D>,
}

impl<'a, D: GpuDevice + ?Sized> Binding<'a, D> {
    /// A buffer at `binding`.
    pub fn buffer(binding: u32, buffer: &'a D::Buffer) -> Self {
        Binding {
            binding,
            resource: Resource::Buffer(buffer),
        }
    }

    /// A texture at `binding`.
    pub fn texture(binding: u32, texture: &'a D::Texture) -> Self {
        Binding {
            binding,
            resource: Resource::Texture(texture),
        }
    }

    /// A sampler at `binding`.
    pub fn sampler(binding: u32, sampler: &'a D::Sampler) -> Self {
        Binding {
            binding,
            resource: Resource::Sampler(sampler),
        }
    }
}

/// A GPU device as the compute sampler uses it. See the [module docs](self) for the contract
/// every method follows; each method's docs say what the caller has checked.
pub trait GpuDevice: Debug {
    /// A buffer (freed on drop).
    type Buffer: Debug;
    /// A sampled 2D or 2D-array texture with its view (freed on drop).
    type Texture: Debug;
    /// A texture sampler.
    type Sampler: Debug;
    /// A compute pipeline with its binding layout.
    type Pipeline: Debug;

    /// The backend's words in reports.
    const NAMES: DeviceNames;

    /// Whether a one-layer texture must be bound as a plain 2D texture (wgpu's GL backend makes
    /// a one-layer texture a `TEXTURE_2D`, which a 2D-array view cannot read); the sampler then
    /// builds the single-page shader ([`crate::shaders::hardware_single_page`]).
    const ONE_LAYER_AS_2D: bool;

    /// The device in words, for [`meshcolors::SamplerInfo::detail`] (`"<name> (...)"`).
    fn describe(&self) -> String;

    /// The limits every size check reads.
    fn limits(&self) -> DeviceLimits;

    /// The texture unit's precision where the backend can ask (`None` otherwise).
    fn filter_precision(&self) -> Option<FilterPrecision>;

    /// [`Error::Unsupported`] unless the device can sample `format` with a linear filter.
    fn check_filterable(&self, format: TexelFormat) -> Result<(), Error>;

    /// A buffer holding `data` (non-empty), never written again; `usage` is
    /// [`BufferUse::Storage`] or [`BufferUse::Uniform`]. The caller checked the size against
    /// [`DeviceLimits`].
    fn buffer_with_data(
        &self,
        label: &str,
        usage: BufferUse,
        data: &[u8],
    ) -> impl Future<Output = Result<Self::Buffer, Error>>;

    /// A buffer of `size` bytes (non-zero, checked against [`DeviceLimits`]) that
    /// [`GpuDevice::write_buffer`] fills ([`BufferUse::Storage`], [`BufferUse::Uniform`]) or a
    /// dispatch writes ([`BufferUse::Output`]).
    fn buffer(
        &self,
        label: &str,
        usage: BufferUse,
        size: u64,
    ) -> impl Future<Output = Result<Self::Buffer, Error>>;

    /// Writes `data` at the start of `buffer` (made by [`GpuDevice::buffer`], at least
    /// `data.len()` bytes). No dispatch using it is in flight ([`GpuDevice::dispatch`] waits).
    fn write_buffer(
        &self,
        buffer: &Self::Buffer,
        data: &[u8],
    ) -> impl Future<Output = Result<(), Error>>;

    /// A texture of `desc`, every texel zero, then each of `uploads` written with
    /// [`TextureLayout::level_bytes`]`(page, level)` of `layout` at its mip, layer (page) and
    /// offset (tightly packed rows of `extent[0]` texels). The caller checked the size, layers
    /// and format; the regions lie within their mips. An implementation may hold only one
    /// region's bytes at a time; errors of `level_bytes` are returned as they are.
    fn texture(
        &self,
        label: &str,
        desc: &TextureDesc,
        layout: &TextureLayout,
        uploads: &[LevelUpload],
    ) -> impl Future<Output = Result<Self::Texture, Error>>;

    /// A sampler filtering with `filter`.
    fn sampler(&self, filter: SamplerFilter) -> impl Future<Output = Result<Self::Sampler, Error>>;

    /// The compute pipeline of `entry` in the WGSL module `wgsl` (workgroups of
    /// [`crate::WORKGROUP`]), whose `@group(0)` declares exactly `bindings`. A shader the
    /// backend's compiler refuses is [`Error::Backend`].
    fn compute_pipeline(
        &self,
        label: &str,
        wgsl: &str,
        entry: &str,
        bindings: &[(u32, BindingKind)],
    ) -> impl Future<Output = Result<Self::Pipeline, Error>>;

    /// Binds `bindings` (one for each of the pipeline's), dispatches `workgroups` workgroups in
    /// `x` (1 to [`DeviceLimits::max_workgroups`]), waits for the device and returns the first
    /// `bytes` bytes of `output` (a [`BufferUse::Output`] buffer among the bindings, at least
    /// `bytes` long).
    fn dispatch(
        &self,
        pipeline: &Self::Pipeline,
        bindings: &[Binding<'_, Self>],
        workgroups: u32,
        output: &Self::Buffer,
        bytes: u64,
    ) -> impl Future<Output = Result<Vec<u8>, Error>>;
}

/// A [`GpuDevice`] that can wait for its own futures: the blocking [`meshcolors::Sampler`] of
/// [`crate::GpuSampler`] runs on it. Not implemented where nothing may block (wgpu in a
/// browser).
pub trait BlockingDevice: GpuDevice {
    /// Runs `future` (one of this device's) to completion.
    fn block_on<F: Future>(future: F) -> F::Output;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> DeviceLimits {
        DeviceLimits {
            max_storage_binding: 128 << 20,
            max_buffer: 256 << 20,
            max_workgroups: 65_535,
            max_texture_dimension: 8192,
            max_texture_layers: 256,
        }
    }

    #[test]
    fn chunks_respect_workgroup_binding_and_buffer_limits() {
        let mut l = limits();
        assert_eq!(l.chunk_capacity(20), 65_535 * 64);
        l.max_storage_binding = 1 << 20;
        assert_eq!(l.chunk_capacity(20), (1 << 20) / 20);
        l.max_buffer = 1000;
        assert_eq!(l.chunk_capacity(20), 50);
    }

    #[test]
    fn size_checks_name_the_limit_hit() {
        let l = limits();
        assert_eq!(l.check_buffer("b", 128 << 20, true), Ok(()));
        assert_eq!(
            l.check_buffer("b", (128 << 20) + 1, true),
            Err(Error::TooLarge {
                what: "b",
                size: (128 << 20) + 1,
                limit: 128 << 20
            })
        );
        assert_eq!(l.check_buffer("b", (128 << 20) + 1, false), Ok(()));
        assert_eq!(
            l.check_buffer("b", (256 << 20) + 1, false),
            Err(Error::TooLarge {
                what: "b",
                size: (256 << 20) + 1,
                limit: 256 << 20
            })
        );
        assert_eq!(l.check_texture("t", 8192, 1), Ok(()));
        assert_eq!(
            l.check_texture("t", 1, 8193),
            Err(Error::TooLarge {
                what: "t",
                size: 8193,
                limit: 8192
            })
        );
        assert!(matches!(
            l.check_texture("t", 0, 4),
            Err(Error::Unsupported(_))
        ));
    }
}
