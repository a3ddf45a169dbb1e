//! [`GpuSampler`]: [`meshcolors::Sampler`] as a compute dispatch over a batch of queries,
//! written once over a [`GpuDevice`].
//!
//! # Design
//! - The batch is validated on the host first ([`validate_batch`], [`check_levels`]), so a bad
//!   query is an error before any GPU work.
//! - It is cut into chunks that respect the dispatch and storage-binding limits
//!   ([`DeviceLimits::chunk_capacity`]); each chunk is written as raw [`Query`] bytes (`Pod`,
//!   20 bytes, the shaders' struct) with infinite lods made finite ([`finite_lods`]: WGSL may
//!   assume there are none), dispatched, read back and decoded.
//! - The per-batch buffers (queries, results, parameters) are kept and grown, not made per
//!   call.
//! - Only the path asked for is uploaded and compiled: [`ExactData`] and `EXACT`, or
//!   [`HardwareData`] and `HARDWARE` with a nearest and a linear sampler.

use alloc::boxed::Box;
use alloc::format;
use alloc::string::String;
use alloc::sync::Arc;
use alloc::vec::Vec;

use meshcolors::layout::TextureLayout;
use meshcolors::{
    Capabilities, Color, Error, Filter, MipChain, Query, Sampler, SamplerInfo, TexelFormat,
    Topology, validate_batch,
};

use crate::device::{
    Binding, BindingKind, BlockingDevice, BufferUse, DeviceLimits, GpuDevice, SamplerFilter,
    TextureDesc,
};
use crate::shaders::{
    EXACT_COLORS_BINDING, EXACT_FACES_BINDING, EXACT_PARAMS_BINDING, HARDWARE_ATLAS_BINDING,
    HARDWARE_FRAMES_BINDING, HARDWARE_PARAMS_BINDING, HARDWARE_SAMPLER_BINDING,
};
use crate::*;

/// The exact path's data on a device: the [`DenseLattice`] in two storage buffers.
#[derive(Debug)]
pub struct ExactData<D: GpuDevice> {
    /// The dense colors ([`DenseLattice::colors`]).
    pub colors: D::Buffer,
    /// The face table ([`DenseLattice::faces`]).
    pub faces: D::Buffer,
    /// Bytes uploaded (colors and face table).
    pub bytes: u64,
}

impl<D: GpuDevice> ExactData<D> {
    /// Builds and uploads the dense layout of `chain` (all levels when `mips`, else each face's
    /// finest), after checking its sizes against the device's limits (before building it).
    ///
    /// Errors: [`Error::TooLarge`] over a buffer limit (or [`DenseLattice::build`]'s),
    /// [`Error::Backend`] for device failures.
    pub async fn upload(device: &D, chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let lattice = DenseLattice::build_within(chain, mips, &device.limits())?;
        let colors = device
            .buffer_with_data(
                "meshcolors dense colors",
                BufferUse::Storage,
                bytemuck::cast_slice(&lattice.colors),
            )
            .await?;
        let faces = device
            .buffer_with_data(
                "meshcolors face table",
                BufferUse::Storage,
                bytemuck::cast_slice(&lattice.faces),
            )
            .await?;
        Ok(ExactData {
            colors,
            faces,
            bytes: lattice.bytes(),
        })
    }
}

/// The hardware path's data on a device: the [`TextureLayout`] in a texture (one layer per
/// page), its face frames and level table.
#[derive(Debug)]
pub struct HardwareData<D: GpuDevice> {
    /// The layout.
    pub layout: TextureLayout,
    /// Its texture.
    pub texture: D::Texture,
    /// The face frames (a storage buffer).
    pub frames: D::Buffer,
    /// The level table of [`HwParams`].
    pub levels: [LevelEntry; MAX_LEVELS],
    /// Texel and frame bytes written.
    pub bytes: u64,
    /// Texel bytes allocated (every mip and layer, padding included) and frame bytes.
    pub allocated: u64,
    /// The texture's width and height ([`HardwarePlan::size`]).
    pub size: [u32; 2],
    /// The texture's mips.
    pub mip_count: u32,
    /// Bound as a plain 2D texture ([`GpuDevice::ONE_LAYER_AS_2D`] and one page): the shader
    /// is then [`shaders::hardware_single_page`].
    pub single_page: bool,
    /// Whether the coarser levels are stored.
    pub mips: bool,
    /// The texel format.
    pub format: TexelFormat,
    /// The layout options.
    pub options: HardwareOptions,
}

/// What the hardware path puts on a device for a chain, planned within the device's limits
/// before anything is created: the layout, its [`HardwarePlan`], the texture's description and
/// the frame table's size. [`HardwareData::upload`] creates what it describes; a backend that
/// uploads without a [`GpuDevice`] (wgpu on a caller's device) starts from it too.
#[derive(Debug, Clone)]
pub struct HardwareLayout {
    /// The layout.
    pub layout: TextureLayout,
    /// Its upload plan.
    pub plan: HardwarePlan,
    /// The texture to create ([`TextureDesc::array`] false for a single page bound as 2D).
    pub texture: TextureDesc,
    /// Bytes of the face frames.
    pub frame_bytes: u64,
}

impl HardwareLayout {
    /// Lays `chain` out in `format` by `options` within `limits` (`layers_what` names the
    /// layer limit in its error, [`DeviceNames::layers`](crate::device::DeviceNames)), with
    /// all levels when `mips`, else each face's finest; a single page is bound as a plain 2D
    /// texture when `one_layer_as_2d` ([`GpuDevice::ONE_LAYER_AS_2D`]). The format's
    /// filterability is the caller's to check.
    ///
    /// Errors: [`Error::TooLarge`] past the texture or buffer limits (and those of
    /// [`HardwareOptions::build_layout`]).
    pub fn new(
        limits: &DeviceLimits,
        layers_what: &'static str,
        one_layer_as_2d: bool,
        chain: &MipChain,
        format: TexelFormat,
        options: HardwareOptions,
        mips: bool,
    ) -> Result<Self, Error> {
        let layout = options.build_layout(
            chain,
            format,
            limits.max_texture_dimension,
            limits.max_texture_layers,
            layers_what,
        )?;
        let pages = layout.page_count();
        let plan = HardwarePlan::new(
            chain,
            &layout,
            mips,
            options.pow2_extent,
            limits.max_texture_dimension,
        );
        let size = plan.size;
        limits.check_texture("mesh-color layout texture", size[0], size[1])?;
        let frame_bytes = core::mem::size_of_val(layout.frames()) as u64;
        limits.check_buffer("face frames (bytes)", frame_bytes, true)?;
        let texture = TextureDesc {
            format,
            size,
            layers: pages,
            mips: plan.mip_count,
            array: !(one_layer_as_2d && pages == 1),
        };
        Ok(HardwareLayout {
            layout,
            plan,
            texture,
            frame_bytes,
        })
    }
}

impl<D: GpuDevice> HardwareData<D> {
    /// Lays `chain` out in `format` by `options` within the device's limits
    /// ([`HardwareLayout::new`]) and uploads it.
    ///
    /// Errors: [`Error::Unsupported`] when the device cannot filter `format`,
    /// [`Error::TooLarge`] past the texture or buffer limits, [`Error::Backend`] for device
    /// failures.
    pub async fn upload(
        device: &D,
        chain: &MipChain,
        format: TexelFormat,
        options: HardwareOptions,
        mips: bool,
    ) -> Result<Self, Error> {
        device.check_filterable(format)?;
        let HardwareLayout {
            layout,
            plan,
            texture: desc,
            frame_bytes,
        } = HardwareLayout::new(
            &device.limits(),
            D::NAMES.layers,
            D::ONE_LAYER_AS_2D,
            chain,
            format,
            options,
            mips,
        )?;
        let texture = device
            .texture("meshcolors layout", &desc, &layout, &plan.uploads(&layout))
            .await?;
        let frames = device
            .buffer_with_data(
                "meshcolors face frames",
                BufferUse::Storage,
                bytemuck::cast_slice(layout.frames()),
            )
            .await?;
        Ok(HardwareData {
            layout,
            texture,
            frames,
            levels: plan.levels,
            bytes: plan.texel_bytes + frame_bytes,
            allocated: plan.allocated_bytes + frame_bytes,
            size: plan.size,
            mip_count: plan.mip_count,
            single_page: !desc.array,
            mips,
            format,
            options,
        })
    }

    /// The uniform of a dispatch of `count` queries (0 when rendering).
    pub fn params(&self, count: u32, filter: Filter) -> HwParams {
        HwParams::new(&self.layout, &self.levels, count, filter, self.mips)
    }

    /// The hardware shader for this texture's binding.
    pub fn shader(&self) -> alloc::borrow::Cow<'static, str> {
        if self.single_page {
            shaders::hardware_single_page().into()
        } else {
            shaders::HARDWARE.into()
        }
    }

    /// `"<format> <placement> ... texture"` for reports.
    pub fn detail(&self) -> String {
        self.options.describe(self.format, D::NAMES.texture)
    }
}

/// What a sampler built with `options` on `device` reports, without building it:
/// [`Error::Unsupported`] for a hardware format the device cannot filter.
pub fn capabilities_for<D: GpuDevice>(
    device: &D,
    options: SamplerOptions,
) -> Result<Capabilities, Error> {
    let limits = device.limits();
    match options.path {
        GpuPath::Exact => Ok(software_capabilities(
            limits.max_storage_binding,
            options.mips,
        )),
        GpuPath::Hardware(format) => {
            device.check_filterable(format)?;
            Ok(hardware_capabilities(
                format,
                options.hardware,
                options.mips,
                limits.max_texture_dimension,
                limits.max_storage_binding,
                device.filter_precision(),
            ))
        }
    }
}

/// The data of one path.
#[derive(Debug)]
enum Kernel<D: GpuDevice> {
    Exact(ExactData<D>),
    // Boxed: the hardware data carries its layout and level table.
    Hardware {
        data: Box<HardwareData<D>>,
        nearest: D::Sampler,
        linear: D::Sampler,
    },
}

/// Per-batch buffers, sized for one chunk.
#[derive(Debug)]
struct Batch<D: GpuDevice> {
    queries: D::Buffer,
    out: D::Buffer,
    capacity: u64,
}

/// [`meshcolors::Sampler`] on a [`GpuDevice`]: the exact path (the dense lattice read by
/// [`shaders::EXACT`], bit-equal to the CPU `f32` path on a conforming device) or the hardware
/// path (the texture layout filtered by the texture unit, [`shaders::HARDWARE`]).
#[derive(Debug)]
pub struct GpuSampler<D: GpuDevice> {
    device: D,
    topo: Arc<Topology>,
    face_levels: Vec<u8>,
    options: SamplerOptions,
    caps: Capabilities,
    pipeline: D::Pipeline,
    kernel: Kernel<D>,
    params: D::Buffer,
    batch: Option<Batch<D>>,
}

impl<D: GpuDevice> GpuSampler<D> {
    /// Uploads `chain` for `options.path` and compiles only that path's kernel.
    ///
    /// Errors: [`Error::TooLarge`] when the data exceeds the device's buffer or texture limits,
    /// [`Error::Unsupported`] when the device cannot filter the hardware path's format,
    /// [`Error::Backend`] for device failures.
    pub async fn new(device: D, chain: &MipChain, options: SamplerOptions) -> Result<Self, Error> {
        let topo = chain.shared_topology().clone();
        let face_levels: Vec<u8> = (0..topo.face_count())
            .map(|f| chain.face_level(f))
            .collect();
        let caps = capabilities_for(&device, options)?;
        use BindingKind as K;
        let (kernel, pipeline, params_bytes) = match options.path {
            GpuPath::Exact => {
                let data = ExactData::upload(&device, chain, options.mips).await?;
                let pipeline = device
                    .compute_pipeline(
                        "meshcolors exact compute",
                        shaders::EXACT,
                        "cs_sample_exact",
                        &[
                            (EXACT_COLORS_BINDING, K::Storage),
                            (EXACT_FACES_BINDING, K::Storage),
                            (EXACT_PARAMS_BINDING, K::Uniform),
                            (3, K::Storage),
                            (4, K::Output),
                        ],
                    )
                    .await?;
                let bytes = core::mem::size_of::<ExactParams>();
                (Kernel::Exact(data), pipeline, bytes)
            }
            GpuPath::Hardware(format) => {
                let data =
                    HardwareData::upload(&device, chain, format, options.hardware, options.mips)
                        .await?;
                let pipeline = device
                    .compute_pipeline(
                        "meshcolors hardware compute",
                        &data.shader(),
                        "cs_sample_hw",
                        &[
                            (HARDWARE_FRAMES_BINDING, K::Storage),
                            (
                                HARDWARE_ATLAS_BINDING,
                                K::Texture {
                                    array: !data.single_page,
                                },
                            ),
                            (HARDWARE_SAMPLER_BINDING, K::Sampler),
                            (HARDWARE_PARAMS_BINDING, K::Uniform),
                            (4, K::Storage),
                            (5, K::Output),
                        ],
                    )
                    .await?;
                let nearest = device.sampler(SamplerFilter::Nearest).await?;
                let linear = device.sampler(SamplerFilter::Linear).await?;
                let kernel = Kernel::Hardware {
                    data: Box::new(data),
                    nearest,
                    linear,
                };
                (kernel, pipeline, core::mem::size_of::<HwParams>())
            }
        };
        let params = device
            .buffer("meshcolors params", BufferUse::Uniform, params_bytes as u64)
            .await?;
        Ok(GpuSampler {
            device,
            topo,
            face_levels,
            options,
            caps,
            pipeline,
            kernel,
            params,
            batch: None,
        })
    }

    /// Who this sampler is ([`meshcolors::Sampler::info`]).
    pub fn info(&self) -> SamplerInfo {
        let what = match &self.kernel {
            Kernel::Exact(_) => String::from("f32 storage buffers"),
            Kernel::Hardware { data, .. } => data.detail(),
        };
        SamplerInfo {
            backend: D::NAMES.backend.into(),
            path: self.options.path.path(),
            format: self.options.path.format(),
            detail: format!("{what} on {}", self.device.describe()),
        }
    }

    /// What it can do ([`meshcolors::Sampler::capabilities`]).
    pub fn capabilities(&self) -> &Capabilities {
        &self.caps
    }

    /// The options it was built with.
    pub fn options(&self) -> SamplerOptions {
        self.options
    }

    /// Bytes of mesh-color data uploaded (buffers or texture, with the face tables).
    pub fn uploaded_bytes(&self) -> u64 {
        match &self.kernel {
            Kernel::Exact(d) => d.bytes,
            Kernel::Hardware { data, .. } => data.bytes,
        }
    }

    /// Bytes the device allocates for the mesh-color data: for the hardware path the whole
    /// texture (every layer and mip, power-of-two padding included), which is more than the
    /// texels written; [`GpuSampler::uploaded_bytes`] for the exact path.
    pub fn allocated_bytes(&self) -> u64 {
        match &self.kernel {
            Kernel::Exact(d) => d.bytes,
            Kernel::Hardware { data, .. } => data.allocated,
        }
    }

    /// Width and height of the hardware path's texture; `None` for the exact path.
    pub fn texture_size(&self) -> Option<[u32; 2]> {
        match &self.kernel {
            Kernel::Exact(_) => None,
            Kernel::Hardware { data, .. } => Some(data.size),
        }
    }

    /// The hardware path's texture layout; `None` for the exact path.
    pub fn layout(&self) -> Option<&TextureLayout> {
        match &self.kernel {
            Kernel::Exact(_) => None,
            Kernel::Hardware { data, .. } => Some(&data.layout),
        }
    }

    /// The device it runs on.
    pub fn device(&self) -> &D {
        &self.device
    }

    /// Filters `queries` into `out` ([`meshcolors::Sampler::sample`], awaiting each chunk's
    /// dispatch and readback).
    ///
    /// Errors: those of [`validate_batch`] and [`check_levels`] before any GPU work,
    /// [`Error::Backend`] for device failures.
    pub async fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        validate_batch(&self.topo, &self.caps, filter, queries, out)?;
        check_levels(&self.face_levels, self.options.mips, filter, queries)?;
        if queries.is_empty() {
            return Ok(());
        }
        let limits: DeviceLimits = self.device.limits();
        let cap = limits.chunk_capacity(QUERY_BYTES);
        let need = (queries.len() as u64).min(cap);
        if self.batch.as_ref().is_none_or(|b| b.capacity < need) {
            // The old buffers go first: both need not be alive at once.
            self.batch = None;
            self.batch = Some(self.batch_buffers(&limits, need).await?);
        }
        let Some(batch) = self.batch.as_ref() else {
            return Err(Error::Backend("batch buffers missing".into()));
        };
        let faces = self.topo.face_count();
        for (qs, os) in queries
            .chunks(cap as usize)
            .zip(out.chunks_mut(cap as usize))
        {
            // `cap` is at most `max_workgroups * WORKGROUP`, within `u32`.
            let n = qs.len() as u32;
            let qs = finite_lods(qs);
            let d = &self.device;
            d.write_buffer(&batch.queries, bytemuck::cast_slice(&qs))
                .await?;
            let groups = n.div_ceil(WORKGROUP);
            let bytes = u64::from(n) * COLOR_BYTES;
            let read = match &self.kernel {
                Kernel::Exact(dense) => {
                    let params = ExactParams::new(n, filter, faces, self.options.mips);
                    d.write_buffer(&self.params, bytemuck::bytes_of(&params))
                        .await?;
                    let binds = [
                        Binding::buffer(EXACT_COLORS_BINDING, &dense.colors),
                        Binding::buffer(EXACT_FACES_BINDING, &dense.faces),
                        Binding::buffer(EXACT_PARAMS_BINDING, &self.params),
                        Binding::buffer(3, &batch.queries),
                        Binding::buffer(4, &batch.out),
                    ];
                    d.dispatch(&self.pipeline, &binds, groups, &batch.out, bytes)
                        .await?
                }
                Kernel::Hardware {
                    data,
                    nearest,
                    linear,
                } => {
                    let params = data.params(n, filter);
                    d.write_buffer(&self.params, bytemuck::bytes_of(&params))
                        .await?;
                    let sampler = match filter {
                        Filter::Nearest => nearest,
                        _ => linear,
                    };
                    let binds = [
                        Binding::buffer(HARDWARE_FRAMES_BINDING, &data.frames),
                        Binding::texture(HARDWARE_ATLAS_BINDING, &data.texture),
                        Binding::sampler(HARDWARE_SAMPLER_BINDING, sampler),
                        Binding::buffer(HARDWARE_PARAMS_BINDING, &self.params),
                        Binding::buffer(4, &batch.queries),
                        Binding::buffer(5, &batch.out),
                    ];
                    d.dispatch(&self.pipeline, &binds, groups, &batch.out, bytes)
                        .await?
                }
            };
            decode_colors(&read, os)?;
        }
        Ok(())
    }

    async fn batch_buffers(&self, limits: &DeviceLimits, capacity: u64) -> Result<Batch<D>, Error> {
        let query_bytes = capacity * QUERY_BYTES;
        let result_bytes = capacity * COLOR_BYTES;
        limits.check_buffer("query chunk (bytes)", query_bytes, true)?;
        limits.check_buffer("result chunk (bytes)", result_bytes, true)?;
        let d = &self.device;
        Ok(Batch {
            queries: d
                .buffer("meshcolors queries", BufferUse::Storage, query_bytes)
                .await?,
            out: d
                .buffer("meshcolors results", BufferUse::Output, result_bytes)
                .await?,
            capacity,
        })
    }
}

/// Decodes read-back `vec4<f32>` results into `out` (one per query); [`Error::Backend`] when
/// the device returned fewer bytes than asked for.
fn decode_colors(bytes: &[u8], out: &mut [Color]) -> Result<(), Error> {
    let want = out.len() * COLOR_BYTES as usize;
    if bytes.len() < want {
        return Err(Error::Backend(format!(
            "readback: {} bytes, {want} expected",
            bytes.len()
        )));
    }
    // Unaligned reads: a byte vector promises no alignment for `f32`.
    for (o, c) in out.iter_mut().zip(bytes.chunks_exact(COLOR_BYTES as usize)) {
        *o = Color::from_array(bytemuck::pod_read_unaligned(c));
    }
    Ok(())
}

/// The blocking sampler: each call runs [`GpuSampler::sample`] to completion on the device.
impl<D: BlockingDevice> Sampler for GpuSampler<D> {
    fn info(&self) -> SamplerInfo {
        GpuSampler::info(self)
    }

    fn capabilities(&self) -> &Capabilities {
        GpuSampler::capabilities(self)
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        D::block_on(GpuSampler::sample(self, filter, queries, out))
    }
}

/// Declares a backend's public sampler type `$name`: a newtype over [`GpuSampler`] on the
/// backend's (crate-private) device `$device`, made from the backend's context `$context`
/// (`$device::new(&$context)`), with the shared sampler's whole API and
/// [`meshcolors::Sampler`] where the device can block. Written once here so that both GPU
/// backends offer the same sampler API and no forwarding code is written twice.
#[macro_export]
macro_rules! backend_sampler {
    ($(#[$meta:meta])* $name:ident, $device:ty, $context:ty) => {
        $(#[$meta])*
        #[derive(Debug)]
        pub struct $name($crate::GpuSampler<$device>);

        impl $name {
            /// The capabilities a sampler built with `options` on `ctx` will report, without
            /// building it. [`Error::Unsupported`](meshcolors::Error::Unsupported) when the
            /// device cannot filter the hardware path's format.
            pub fn capabilities_for(
                ctx: &$context,
                options: $crate::SamplerOptions,
            ) -> Result<$crate::meshcolors::Capabilities, $crate::meshcolors::Error> {
                $crate::capabilities_for(&<$device>::new(ctx), options)
            }

            /// Uploads `chain` for `options.path` and compiles only that path's kernel,
            /// blocking ([`Self::new_async`] run to completion; native only).
            ///
            /// Errors: [`Error::TooLarge`](meshcolors::Error::TooLarge) when the data exceeds
            /// the device's buffer or texture limits,
            /// [`Error::Unsupported`](meshcolors::Error::Unsupported) when the device cannot
            /// filter the hardware path's format,
            /// [`Error::Backend`](meshcolors::Error::Backend) for device failures.
            #[cfg(not(target_arch = "wasm32"))]
            pub fn new(
                ctx: &$context,
                chain: &$crate::meshcolors::MipChain,
                options: $crate::SamplerOptions,
            ) -> Result<Self, $crate::meshcolors::Error> {
                <$device as $crate::BlockingDevice>::block_on(Self::new_async(ctx, chain, options))
            }

            /// [`Self::new`] without blocking (the way to build one in a browser). Same
            /// errors.
            pub async fn new_async(
                ctx: &$context,
                chain: &$crate::meshcolors::MipChain,
                options: $crate::SamplerOptions,
            ) -> Result<Self, $crate::meshcolors::Error> {
                $crate::GpuSampler::new(<$device>::new(ctx), chain, options)
                    .await
                    .map($name)
            }

            /// Who this sampler is ([`meshcolors::Sampler::info`], on every target).
            pub fn info(&self) -> $crate::meshcolors::SamplerInfo {
                self.0.info()
            }

            /// What it can do ([`meshcolors::Sampler::capabilities`], on every target).
            pub fn capabilities(&self) -> &$crate::meshcolors::Capabilities {
                self.0.capabilities()
            }

            /// Filters `queries` into `out` ([`meshcolors::Sampler::sample`] without blocking:
            /// each chunk's dispatch and readback are awaited). The way to sample in a
            /// browser; same checks and errors, same results.
            pub async fn sample_async(
                &mut self,
                filter: $crate::meshcolors::Filter,
                queries: &[$crate::meshcolors::Query],
                out: &mut [$crate::meshcolors::Color],
            ) -> Result<(), $crate::meshcolors::Error> {
                self.0.sample(filter, queries, out).await
            }

            /// The options it was built with.
            pub fn options(&self) -> $crate::SamplerOptions {
                self.0.options()
            }

            /// Bytes of mesh-color data uploaded (buffers or texture, with the face tables).
            pub fn uploaded_bytes(&self) -> u64 {
                self.0.uploaded_bytes()
            }

            /// Bytes the device allocates for the mesh-color data: for the hardware path the
            /// whole texture (every layer and mip, power-of-two padding included), which is
            /// more than the texels written; [`Self::uploaded_bytes`] for the exact path.
            pub fn allocated_bytes(&self) -> u64 {
                self.0.allocated_bytes()
            }

            /// Width and height of the hardware path's texture (the layout's page, or for
            /// tight levels without mips the rectangle needed, rounded up to powers of two
            /// when [`HardwareOptions::pow2_extent`]($crate::HardwareOptions::pow2_extent));
            /// `None` for the exact path.
            pub fn texture_size(&self) -> Option<[u32; 2]> {
                self.0.texture_size()
            }

            /// The hardware path's texture layout; `None` for the exact path.
            pub fn layout(&self) -> Option<&$crate::meshcolors::layout::TextureLayout> {
                self.0.layout()
            }

            /// The device it runs on.
            pub fn context(&self) -> &$context {
                self.0.device().context()
            }
        }

        /// Blocking: [`Self::sample_async`] run to completion. Native only: a browser cannot
        /// block, and there the inherent `info`, `capabilities` and `sample_async` stand in.
        #[cfg(not(target_arch = "wasm32"))]
        impl $crate::meshcolors::Sampler for $name {
            fn info(&self) -> $crate::meshcolors::SamplerInfo {
                self.0.info()
            }

            fn capabilities(&self) -> &$crate::meshcolors::Capabilities {
                self.0.capabilities()
            }

            fn sample(
                &mut self,
                filter: $crate::meshcolors::Filter,
                queries: &[$crate::meshcolors::Query],
                out: &mut [$crate::meshcolors::Color],
            ) -> Result<(), $crate::meshcolors::Error> {
                $crate::meshcolors::Sampler::sample(&mut self.0, filter, queries, out)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    //! The shared sampler on a fake device that answers each query with the query itself
    //! (`(face, b1, b2, lod)`), so that validation, chunking, parameters, bindings and decoding
    //! are checked without a GPU.

    use super::*;
    use alloc::vec;
    use core::cell::RefCell;
    use core::pin::pin;
    use core::task::{Context, Poll, Waker};

    use meshcolors::{MeshColors, Resolution};

    use crate::device::{Resource, TextureDesc};

    type Bindings = Vec<(u32, BindingKind)>;

    #[derive(Debug, Default)]
    struct State {
        buffers: Vec<Vec<u8>>,
        textures: Vec<TextureDesc>,
        /// Per dispatch: workgroups, the parameters' `count`, and the samplers bound.
        dispatches: Vec<(u32, u32, Vec<SamplerFilter>)>,
        /// Per pipeline: its WGSL, entry point and declared bindings.
        pipelines: Vec<(String, String, Bindings)>,
    }

    #[derive(Debug)]
    struct Fake {
        limits: DeviceLimits,
        refuse: Option<TexelFormat>,
        /// Return fewer bytes than asked for.
        short: bool,
        state: RefCell<State>,
    }

    impl Fake {
        fn new(max_workgroups: u32) -> Self {
            Fake {
                limits: DeviceLimits {
                    max_storage_binding: 1 << 27,
                    max_buffer: 1 << 28,
                    max_workgroups,
                    max_texture_dimension: 8192,
                    max_texture_layers: 256,
                },
                refuse: None,
                short: false,
                state: RefCell::default(),
            }
        }

        fn store(&self, data: Vec<u8>) -> usize {
            let mut s = self.state.borrow_mut();
            s.buffers.push(data);
            s.buffers.len() - 1
        }
    }

    impl GpuDevice for Fake {
        type Buffer = usize;
        type Texture = usize;
        type Sampler = SamplerFilter;
        type Pipeline = String;

        const NAMES: crate::device::DeviceNames = crate::device::DeviceNames {
            backend: "fake",
            texture: "texture",
            layers: "fake layers",
        };
        const ONE_LAYER_AS_2D: bool = true;

        fn describe(&self) -> String {
            "fake device".into()
        }

        fn limits(&self) -> DeviceLimits {
            self.limits
        }

        fn filter_precision(&self) -> Option<meshcolors::FilterPrecision> {
            None
        }

        fn check_filterable(&self, format: TexelFormat) -> Result<(), Error> {
            match self.refuse {
                Some(f) if f == format => Err(Error::Unsupported(format!("{format}: refused"))),
                _ => Ok(()),
            }
        }

        async fn buffer_with_data(
            &self,
            _: &str,
            _: BufferUse,
            data: &[u8],
        ) -> Result<usize, Error> {
            Ok(self.store(data.to_vec()))
        }

        async fn buffer(&self, _: &str, _: BufferUse, size: u64) -> Result<usize, Error> {
            Ok(self.store(vec![0; size as usize]))
        }

        async fn write_buffer(&self, buffer: &usize, data: &[u8]) -> Result<(), Error> {
            let mut s = self.state.borrow_mut();
            let b = &mut s.buffers[*buffer];
            if data.len() > b.len() {
                return Err(Error::Backend("write past the end".into()));
            }
            b[..data.len()].copy_from_slice(data);
            Ok(())
        }

        async fn texture(
            &self,
            _: &str,
            desc: &TextureDesc,
            _: &TextureLayout,
            _: &[LevelUpload],
        ) -> Result<usize, Error> {
            let mut s = self.state.borrow_mut();
            s.textures.push(*desc);
            Ok(s.textures.len() - 1)
        }

        async fn sampler(&self, filter: SamplerFilter) -> Result<SamplerFilter, Error> {
            Ok(filter)
        }

        async fn compute_pipeline(
            &self,
            _: &str,
            wgsl: &str,
            entry: &str,
            bindings: &[(u32, BindingKind)],
        ) -> Result<String, Error> {
            self.state
                .borrow_mut()
                .pipelines
                .push((wgsl.into(), entry.into(), bindings.to_vec()));
            Ok(entry.into())
        }

        async fn dispatch(
            &self,
            pipeline: &String,
            bindings: &[Binding<'_, Self>],
            workgroups: u32,
            output: &usize,
            bytes: u64,
        ) -> Result<Vec<u8>, Error> {
            let (params_at, queries_at) = if pipeline == "cs_sample_exact" {
                (EXACT_PARAMS_BINDING, 3)
            } else {
                (HARDWARE_PARAMS_BINDING, 4)
            };
            let buffer = |at: u32| {
                bindings.iter().find_map(|b| match b.resource {
                    Resource::Buffer(x) if b.binding == at => Some(*x),
                    _ => None,
                })
            };
            let samplers = bindings
                .iter()
                .filter_map(|b| match b.resource {
                    Resource::Sampler(s) => Some(*s),
                    _ => None,
                })
                .collect();
            let mut s = self.state.borrow_mut();
            let count: u32 =
                bytemuck::pod_read_unaligned(&s.buffers[buffer(params_at).unwrap()][..4]);
            let queries = s.buffers[buffer(queries_at).unwrap()].clone();
            let out: Vec<u8> = queries
                .chunks_exact(QUERY_BYTES as usize)
                .take(count as usize)
                .flat_map(|c| {
                    let q: Query = bytemuck::pod_read_unaligned(c);
                    let echo = [q.face as f32, q.bary[1], q.bary[2], q.lod];
                    bytemuck::bytes_of(&echo).to_vec()
                })
                .collect();
            s.buffers[*output][..out.len()].copy_from_slice(&out);
            s.dispatches.push((workgroups, count, samplers));
            let n = if self.short { bytes - 16 } else { bytes } as usize;
            Ok(s.buffers[*output][..n].to_vec())
        }
    }

    impl BlockingDevice for Fake {
        fn block_on<F: core::future::Future>(future: F) -> F::Output {
            let mut future = pin!(future);
            match future
                .as_mut()
                .poll(&mut Context::from_waker(Waker::noop()))
            {
                Poll::Ready(v) => v,
                Poll::Pending => panic!("the fake device's futures are ready at once"),
            }
        }
    }

    fn chain() -> MipChain {
        let topo = Topology::from_triangles(&[[0, 1, 2], [0, 2, 3]], 4).unwrap();
        let res = [Resolution::new(4).unwrap(), Resolution::new(2).unwrap()];
        let c = MeshColors::from_fn(topo, &res, &[glam::Vec3::ZERO; 4], |s| {
            glam::Vec4::new(s.bary.x, s.bary.y, s.bary.z, 1.0)
        })
        .unwrap();
        MipChain::build(&c)
    }

    fn queries(n: u32) -> Vec<Query> {
        (0..n)
            .map(|i| {
                let t = i as f32 / n as f32;
                let lod = if i == 7 { f32::INFINITY } else { t * 3.0 };
                Query::new(i % 2, [1.0 - t, t * 0.5, t * 0.5], lod)
            })
            .collect()
    }

    fn sample(s: &mut GpuSampler<Fake>, f: Filter, qs: &[Query]) -> Result<Vec<Color>, Error> {
        let mut out = vec![Color::ZERO; qs.len()];
        Sampler::sample(s, f, qs, &mut out)?;
        Ok(out)
    }

    #[test]
    fn batches_are_cut_into_dispatches_in_order_with_finite_lods() {
        // Two workgroups a dispatch: 128 queries.
        let mut s = Fake::block_on(GpuSampler::new(
            Fake::new(2),
            &chain(),
            SamplerOptions::default(),
        ))
        .unwrap();
        let qs = queries(300);
        let out = sample(&mut s, Filter::Trilinear, &qs).unwrap();
        for (q, o) in qs.iter().zip(&out) {
            let lod = q.lod.clamp(-1.0e9, 1.0e9);
            assert_eq!(o.to_array(), [q.face as f32, q.bary[1], q.bary[2], lod]);
        }
        let st = s.device().state.borrow();
        let d: Vec<(u32, u32)> = st.dispatches.iter().map(|d| (d.0, d.1)).collect();
        assert_eq!(d, [(2, 128), (2, 128), (1, 44)]);
        // The exact kernel, its five bindings, and the dense lattice's bytes uploaded.
        assert_eq!(st.pipelines.len(), 1);
        assert_eq!(st.pipelines[0].0, shaders::EXACT);
        assert_eq!(st.pipelines[0].2.len(), 5);
        let lattice = DenseLattice::build(&chain(), true).unwrap();
        assert_eq!(s.uploaded_bytes(), lattice.bytes());
        assert_eq!(
            st.buffers[0],
            bytemuck::cast_slice::<_, u8>(&lattice.colors)
        );
    }

    #[test]
    fn bad_batches_fail_before_any_dispatch() {
        let mut s = Fake::block_on(GpuSampler::new(
            Fake::new(2),
            &chain(),
            SamplerOptions {
                mips: false,
                ..SamplerOptions::default()
            },
        ))
        .unwrap();
        let mut out = vec![Color::ZERO; 3];
        assert_eq!(
            Sampler::sample(&mut s, Filter::Linear, &queries(2), &mut out),
            Err(Error::OutputLength {
                expected: 2,
                actual: 3
            })
        );
        let bad = [Query::new(9, [1.0, 0.0, 0.0], 0.0)];
        assert!(matches!(
            sample(&mut s, Filter::Linear, &bad),
            Err(Error::InvalidQuery { index: 0, .. })
        ));
        // No mips: a coarser read is refused.
        let coarse = [Query::new(0, [1.0, 0.0, 0.0], 2.0)];
        assert!(matches!(
            sample(&mut s, Filter::Trilinear, &coarse),
            Err(Error::Unsupported(_))
        ));
        assert_eq!(sample(&mut s, Filter::Linear, &[]), Ok(vec![]));
        assert!(s.device().state.borrow().dispatches.is_empty());
    }

    #[test]
    fn a_short_readback_is_a_backend_error() {
        let mut fake = Fake::new(2);
        fake.short = true;
        let mut s =
            Fake::block_on(GpuSampler::new(fake, &chain(), SamplerOptions::default())).unwrap();
        assert!(matches!(
            sample(&mut s, Filter::Linear, &queries(10)),
            Err(Error::Backend(_))
        ));
    }

    #[test]
    fn hardware_path_binds_the_filters_sampler_and_a_single_page_as_2d() {
        let options = SamplerOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
            ..SamplerOptions::default()
        };
        let mut s = Fake::block_on(GpuSampler::new(Fake::new(2), &chain(), options)).unwrap();
        let layout = s.layout().unwrap().clone();
        assert_eq!(layout.page_count(), 1);
        let qs = queries(5);
        for f in [Filter::Nearest, Filter::Linear] {
            let out = sample(&mut s, f, &qs).unwrap();
            assert_eq!(out[3].to_array()[0], 1.0);
        }
        let st = s.device().state.borrow();
        assert_eq!(st.textures.len(), 1);
        assert!(!st.textures[0].array);
        assert_eq!(Some(st.textures[0].size), s.texture_size());
        assert_eq!(st.pipelines[0].0, shaders::hardware_single_page());
        assert!(st.pipelines[0].2.contains(&(
            HARDWARE_ATLAS_BINDING,
            BindingKind::Texture { array: false }
        )));
        let bound: Vec<_> = st.dispatches.iter().map(|d| d.2.clone()).collect();
        assert_eq!(
            bound,
            [vec![SamplerFilter::Nearest], vec![SamplerFilter::Linear]]
        );
        let plan = HardwarePlan::new(&chain(), &layout, true, true, 8192);
        let frames = core::mem::size_of_val(layout.frames()) as u64;
        assert_eq!(s.uploaded_bytes(), plan.texel_bytes + frames);
        assert_eq!(s.allocated_bytes(), plan.allocated_bytes + frames);
        let what = HardwareOptions::default().describe(TexelFormat::Rgba8Unorm, "texture");
        assert_eq!(s.info().detail, format!("{what} on fake device"));
        assert_eq!(s.info().backend, "fake");
    }

    #[test]
    fn an_unfilterable_format_is_refused_before_any_upload() {
        let mut fake = Fake::new(2);
        fake.refuse = Some(TexelFormat::Rgba32Float);
        let options = SamplerOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba32Float),
            ..SamplerOptions::default()
        };
        assert!(matches!(
            capabilities_for(&fake, options),
            Err(Error::Unsupported(_))
        ));
        let r = Fake::block_on(GpuSampler::new(fake, &chain(), options));
        assert!(matches!(r, Err(Error::Unsupported(_))));
    }
}
