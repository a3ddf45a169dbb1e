//! Mesh colors in the caller's own shaders: [`ExactShading`], the exact filter's data on the
//! caller's device, with the bind group layout and bind group that
//! [`meshcolors_gpu::shaders::exact_library`] (the WGSL to include) reads, at the caller's group.
//!
//! # Design
//! - The caller's device, untouched: no uncaptured-error handler or device-lost callback is
//!   installed (unlike [`crate::GpuContext`]). Creation runs inside error scopes pushed and
//!   popped by [`ExactShading::new_async`] itself, so what goes wrong comes back as its
//!   [`Error`] and the caller's own scopes and handlers see nothing of it.
//! - Nothing blocks on wasm: [`ExactShading::new_async`] only awaits the scopes (there the
//!   browser completes them); [`ExactShading::new`] runs it with `pollster` on native.
//! - Only what the options need is uploaded: the coarser levels only with `mips`.
//! - The same bytes as the built-in exact path ([`meshcolors_gpu::DenseLattice`],
//!   [`meshcolors_gpu::ExactParams`]), so the library's `mc_sample_exact` gives that path's
//!   bits for the same query on the same device.
//!
//! The hardware path's counterpart, built the same way from the same [`ShadingOptions`] plus
//! a texel format and layout choices, is [`crate::HardwareShading`]
//! ([`meshcolors_gpu::shaders::hardware_library`], `mc_sample_hardware`).

use meshcolors::{Error, Filter, MipChain};
use meshcolors_gpu::shaders::{
    EXACT_COLORS_BINDING, EXACT_FACES_BINDING, EXACT_PARAMS_BINDING, exact_library,
};
use meshcolors_gpu::{DenseLattice, ExactParams};

use crate::context::{buffer_with_data, error_scoped};
use crate::device::device_limits;
use crate::software::buffer_entry;

/// How to build an [`ExactShading`] or a [`crate::HardwareShading`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadingOptions {
    /// The bind group index: the `@group` of the WGSL ([`ExactShading::wgsl`],
    /// [`crate::HardwareShading::wgsl`]) and where the caller's pipeline layout puts the
    /// shading's layout. Below the device's `max_bind_groups` (at least 4).
    pub group: u32,
    /// The filter `mc_sample_exact` uses (`mc_sample_exact_with` takes one per call), or
    /// `mc_sample_hardware` (fixed when built: the sampler goes with it).
    pub filter: Filter,
    /// Upload the coarser levels. Without them every lookup reads its face's finest level.
    pub mips: bool,
    /// The stages that read the bindings. The default, `FRAGMENT | COMPUTE`, avoids
    /// `VERTEX`: storage buffers in vertex shaders are an optional downlevel feature
    /// (`VERTEX_STORAGE`, absent on GL ES / WebGL).
    pub visibility: wgpu::ShaderStages,
}

impl Default for ShadingOptions {
    /// Group 0, trilinear, with mips, fragment and compute stages.
    fn default() -> Self {
        ShadingOptions {
            group: 0,
            filter: Filter::Trilinear,
            mips: true,
            visibility: wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE,
        }
    }
}

/// The exact filter's data on the caller's device, bound for the caller's shaders.
///
/// Include [`ExactShading::wgsl`] in the shader, put [`ExactShading::layout`] at index
/// [`ExactShading::group`] of the pipeline layout, and set [`ExactShading::bind_group`] at
/// that index before drawing or dispatching. For the hardware path (a texture the texture
/// unit filters, far less memory than the dense lattice) see [`crate::HardwareShading`].
#[derive(Debug)]
pub struct ExactShading {
    options: ShadingOptions,
    layout: wgpu::BindGroupLayout,
    bind_group: wgpu::BindGroup,
    params: wgpu::Buffer,
    face_count: u32,
    bytes: u64,
}

impl ExactShading {
    /// The WGSL library for bind group `group` ([`meshcolors_gpu::shaders::exact_library`]: its
    /// functions, contract and bindings), to concatenate with the caller's shader.
    pub fn wgsl_for_group(group: u32) -> String {
        exact_library(group)
    }

    /// The bind group layout entries of the library: colors, faces, params at
    /// [`EXACT_COLORS_BINDING`], [`EXACT_FACES_BINDING`], [`EXACT_PARAMS_BINDING`], read by
    /// `visibility`.
    pub fn layout_entries(visibility: wgpu::ShaderStages) -> [wgpu::BindGroupLayoutEntry; 3] {
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        [
            buffer_entry(EXACT_COLORS_BINDING, visibility, storage),
            buffer_entry(EXACT_FACES_BINDING, visibility, storage),
            buffer_entry(
                EXACT_PARAMS_BINDING,
                visibility,
                wgpu::BufferBindingType::Uniform,
            ),
        ]
    }

    /// Uploads what `options` needs of `chain` to `device` through `queue` and builds the bind
    /// group, blocking ([`ExactShading::new_async`] run to completion; native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        options: ShadingOptions,
    ) -> Result<Self, Error> {
        pollster::block_on(Self::new_async(device, queue, chain, options))
    }

    /// [`ExactShading::new`] without blocking.
    ///
    /// # Errors
    /// - `options.group` at or above the device's `max_bind_groups`: [`Error::Unsupported`];
    /// - the lattice over `max_buffer_size` or `max_storage_buffer_binding_size`:
    ///   [`Error::TooLarge`] (checked before anything is created), more than `u32::MAX`
    ///   colors: the error of [`DenseLattice::build`];
    /// - a validation, out-of-memory or internal error while creating or uploading (its own
    ///   error scopes): [`Error::Backend`].
    pub async fn new_async(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        options: ShadingOptions,
    ) -> Result<Self, Error> {
        error_scoped(device, "mesh-color shading bind group", || {
            Self::create(device, queue, chain, options)
        })
        .await?
    }

    /// [`ExactShading::new_async`] without error scopes and without awaiting anything: what
    /// goes wrong in the device's calls (out of memory, say) reaches the caller's error scopes
    /// or the device's uncaptured-error handler, as the caller's own creations do. The checks
    /// before any creation are the same, typed.
    pub fn create(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        options: ShadingOptions,
    ) -> Result<Self, Error> {
        let limits = device.limits();
        if options.group >= limits.max_bind_groups {
            return Err(Error::Unsupported(format!(
                "bind group {} (the device has {} bind groups)",
                options.group, limits.max_bind_groups
            )));
        }
        let face_count = chain.topology().face_count();
        let lattice = DenseLattice::build_within(chain, options.mips, &device_limits(&limits))?;
        let params = ExactParams::new(0, options.filter, face_count, options.mips);
        let buffer =
            |label, data: &[u8], usage| buffer_with_data(device, queue, label, data, usage);
        let storage = wgpu::BufferUsages::STORAGE;
        let colors = buffer(
            "meshcolors shading colors",
            bytemuck::cast_slice(&lattice.colors),
            storage,
        );
        let faces = buffer(
            "meshcolors shading faces",
            bytemuck::cast_slice(&lattice.faces),
            storage,
        );
        let params = buffer(
            "meshcolors shading params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::UNIFORM,
        );
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("meshcolors shading"),
            entries: &Self::layout_entries(options.visibility),
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("meshcolors shading"),
            layout: &layout,
            entries: &[
                entry(EXACT_COLORS_BINDING, &colors),
                entry(EXACT_FACES_BINDING, &faces),
                entry(EXACT_PARAMS_BINDING, &params),
            ],
        });
        Ok(ExactShading {
            options,
            layout,
            bind_group,
            params,
            face_count,
            bytes: lattice.bytes(),
        })
    }

    /// [`ExactShading::wgsl_for_group`] of this bind group's index.
    pub fn wgsl(&self) -> String {
        exact_library(self.options.group)
    }

    /// The bind group index the WGSL and the pipeline layout use.
    pub fn group(&self) -> u32 {
        self.options.group
    }

    /// The options it was built with (the filter as last set).
    pub fn options(&self) -> ShadingOptions {
        self.options
    }

    /// The bind group layout, for the caller's pipeline layout at [`ExactShading::group`].
    pub fn layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    /// The bind group, to set at [`ExactShading::group`].
    pub fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// Faces uploaded (`mc_face_count()`).
    pub fn face_count(&self) -> u32 {
        self.face_count
    }

    /// Bytes uploaded: colors and face table.
    pub fn uploaded_bytes(&self) -> u64 {
        self.bytes
    }

    /// Changes the filter of `mc_sample_exact` through `queue` (a uniform write: it applies to
    /// submissions after this call, as any queue write).
    pub fn set_filter(&mut self, queue: &wgpu::Queue, filter: Filter) {
        self.options.filter = filter;
        let p = ExactParams::new(0, filter, self.face_count, self.options.mips);
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library parses and validates with a caller's shader that declares every name the
    /// shared text uses unprefixed (so none leaked), at a group other than 0.
    #[test]
    fn the_library_validates_beside_the_shaders_own_names() {
        let user = "
struct FaceEntry { x: u32 }
struct Params { x: u32 }
struct Cell { x: u32 }
struct Blend { x: u32 }
struct Query { x: u32 }
struct Camera { x: u32 }
fn clamp0() {}
fn clamp_weights() {}
fn select_levels() {}
fn locate() {}
fn nearest() {}
fn level_size() {}
fn level_base() {}
fn fetch() {}
fn level_color() {}
fn sample_exact() {}
fn footprint_lod() {}
@group(0) @binding(0) var<storage, read> colors: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> faces: array<u32>;
@group(0) @binding(2) var<uniform> params: vec4<u32>;

struct V { @builtin(position) p: vec4<f32>, @location(0) b: vec3<f32>, @location(1) @interpolate(flat) f: u32 }

@fragment
fn fs(v: V) -> @location(0) vec4<f32> {
    let lod = mc_fragment_lod(v.f, v.b);
    let a = mc_sample_exact(v.f, v.b, lod);
    let c = mc_sample_exact_with(v.f, v.b, mc_lod(v.f, vec3<f32>(0.1), vec3<f32>(0.2)), MC_NEAREST);
    return a + c + colors[0] + vec4<f32>(f32(faces[0] + params.x + mc_face_count()));
}
";
        let src = format!("{}{user}", ExactShading::wgsl_for_group(2));
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| {
            panic!("{}", e.emit_to_string(&src));
        });
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        let groups: Vec<(u32, u32)> = module
            .global_variables
            .iter()
            .filter_map(|(_, g)| g.binding.as_ref().map(|b| (b.group, b.binding)))
            .filter(|(g, _)| *g == 2)
            .collect();
        assert_eq!(groups, [(2, 0), (2, 1), (2, 2)]);
    }
}
