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
        let limits = device.limits();
        let n = dense_len(chain, mips);
        let color_bytes = n.saturating_mul(COLOR_BYTES);
        limits.check_buffer("dense mesh-color buffer (bytes)", color_bytes, true)?;
        let face_bytes = u64::from(chain.topology().face_count()) * COLOR_BYTES;
        limits.check_buffer("face table (bytes)", face_bytes, true)?;
        // Indices are u32 in the shader; the binding limit (at most 4 GiB) keeps n * 16 in
        // range, but a device could report a larger one: `build` refuses more than u32::MAX.
        let lattice = DenseLattice::build(chain, mips)?;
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
