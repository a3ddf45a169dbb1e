//! The hardware path in the caller's own shaders: [`HardwareShading`], the texture layout of a
//! chain on the caller's device, with the bind group layout and bind group that
//! [`meshcolors_gpu::shaders::hardware_library`] (the WGSL to include) reads, at the caller's group.
//! The counterpart of [`crate::ExactShading`], built the same way (no handler installed, its
//! own error scopes, nothing blocking on wasm).
//!
//! # What the caller's vertices carry
//! The hardware filter reads a fragment's 4D coordinate (u0, delta), interpolated from its
//! face's corners: [`HardwareShading::corner_coords`] gives the three corners' values (a
//! `Float32x4` vertex attribute, with the face id flat beside it), in the order of
//! [`meshcolors::Topology::face`]'s vertices. Faces are not indexed: a corner's coordinate
//! belongs to its face, not to the shared vertex.

use meshcolors::layout::TextureLayout;
use meshcolors::{Error, MipChain, TexelFormat};
use meshcolors_gpu::HardwareOptions;
use meshcolors_gpu::shaders::hardware_library;

use crate::ShadingOptions;
use crate::context::{buffer_with_data, error_scoped};
use crate::hardware::{
    HwData, HwRequest, check_filterable_on, layout_entries, sampler_mode, view_dimension,
};

/// The hardware path's data on the caller's device, bound for the caller's shaders.
///
/// Include [`HardwareShading::wgsl`] in the shader, give each corner of a face its
/// [`HardwareShading::corner_coords`] as a vertex attribute, put [`HardwareShading::layout`]
/// at index [`HardwareShading::group`] of the pipeline layout and set
/// [`HardwareShading::bind_group`] there before drawing; in the fragment shader,
/// `mc_sample_hardware(face, coord, mc_hardware_fragment_lod(face, coord))` is the built-in
/// renderer's `fs_hw`, bit for bit on the same device.
///
/// The filter is fixed at creation ([`ShadingOptions::filter`]): the sampler in the bind group
/// (nearest or linear) goes with it.
#[derive(Debug)]
pub struct HardwareShading {
    options: ShadingOptions,
    layout: wgpu::BindGroupLayout,
    bind_group: wgpu::BindGroup,
    data: HwData,
    _params: wgpu::Buffer,
    face_count: u32,
}

impl HardwareShading {
    /// The bind group layout entries of the library: frames, atlas, sampler, params at the
    /// bindings [`meshcolors_gpu::shaders`] names (`HARDWARE_FRAMES_BINDING`,
    /// `HARDWARE_ATLAS_BINDING`, `HARDWARE_SAMPLER_BINDING`, `HARDWARE_PARAMS_BINDING`), read
    /// by `visibility`; the atlas a 2D view for a
    /// `single_page` layout, else a 2D array.
    pub fn layout_entries(
        visibility: wgpu::ShaderStages,
        single_page: bool,
    ) -> [wgpu::BindGroupLayoutEntry; 4] {
        layout_entries(visibility, single_page)
    }

    /// Lays `chain` out in a texture of `format` (layout choices `hardware`), uploads what
    /// `options` needs to `device` through `queue` and builds the bind group, blocking
    /// ([`HardwareShading::new_async`] run to completion; native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        format: TexelFormat,
        hardware: HardwareOptions,
        options: ShadingOptions,
    ) -> Result<Self, Error> {
        pollster::block_on(Self::new_async(
            device, queue, chain, format, hardware, options,
        ))
    }

    /// [`HardwareShading::new`] without blocking.
    ///
    /// # Errors
    /// - `options.group` at or above the device's `max_bind_groups`: [`Error::Unsupported`];
    /// - `format` not filterable by what WebGPU guarantees for the device's features
    ///   (`Rgba32Float` needs `FLOAT32_FILTERABLE`): [`Error::Unsupported`];
    /// - the layout's pages over `max_texture_array_layers`, its texture over
    ///   `max_texture_dimension_2d` or the frames over the buffer limits: [`Error::TooLarge`]
    ///   (checked before anything is created), and the layout's own errors;
    /// - a validation, out-of-memory or internal error while creating or uploading (its own
    ///   error scopes): [`Error::Backend`].
    pub async fn new_async(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        format: TexelFormat,
        hardware: HardwareOptions,
        options: ShadingOptions,
    ) -> Result<Self, Error> {
        let groups = device.limits().max_bind_groups;
        if options.group >= groups {
            return Err(Error::Unsupported(format!(
                "bind group {} (the device has {groups} bind groups)",
                options.group
            )));
        }
        check_filterable_on(device, format)?;
        let req = HwRequest {
            format,
            options: hardware,
            filter_mode: sampler_mode(options.filter),
            mips: options.mips,
            anisotropy: 1,
        };
        let data = HwData::upload(device, queue, chain, req).await?;
        let params = data.params(0, options.filter);
        let (layout, bind_group, params) =
            error_scoped(device, "mesh-color hardware shading bind group", || {
                let params = buffer_with_data(
                    device,
                    queue,
                    "meshcolors hardware shading params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                );
                let (layout, bind_group) = data.bind_group(
                    device,
                    "meshcolors hardware shading",
                    options.visibility,
                    &params,
                );
                (layout, bind_group, params)
            })
            .await?;
        Ok(HardwareShading {
            options,
            layout,
            bind_group,
            data,
            _params: params,
            face_count: chain.topology().face_count(),
        })
    }

    /// The WGSL library for this bind group's index and atlas binding
    /// ([`meshcolors_gpu::shaders::hardware_library`]: its functions, contract and bindings), to
    /// concatenate with the caller's shader.
    pub fn wgsl(&self) -> String {
        hardware_library(self.options.group, self.data.single_page)
    }

    /// Whether the layout has one page, so that the atlas is bound as a `texture_2d<f32>`
    /// (view dimension 2D) rather than a `texture_2d_array<f32>` (wgpu's GL backend cannot
    /// read a one-layer texture through an array view).
    pub fn single_page(&self) -> bool {
        self.data.single_page
    }

    /// The atlas' view dimension in [`HardwareShading::layout`].
    pub fn view_dimension(&self) -> wgpu::TextureViewDimension {
        view_dimension(self.data.single_page)
    }

    /// The per-corner 4D coordinates `[u0.x, u0.y, delta.x, delta.y]` of `face`'s corners, in
    /// the order of [`meshcolors::Topology::face`]: the vertex attribute the library's
    /// `coord` is interpolated from. [`Error::FaceOutOfRange`] past the last face.
    pub fn corner_coords(&self, face: u32) -> Result<[[f32; 4]; 3], Error> {
        self.data.layout.corner_coords(face)
    }

    /// The texture layout uploaded (pages, frames, levels).
    pub fn texture_layout(&self) -> &TextureLayout {
        &self.data.layout
    }

    /// The bind group index the WGSL and the pipeline layout use.
    pub fn group(&self) -> u32 {
        self.options.group
    }

    /// The options it was built with.
    pub fn options(&self) -> ShadingOptions {
        self.options
    }

    /// The bind group layout, for the caller's pipeline layout at [`HardwareShading::group`].
    pub fn layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    /// The bind group, to set at [`HardwareShading::group`].
    pub fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// Faces uploaded (`mc_hardware_face_count()`).
    pub fn face_count(&self) -> u32 {
        self.face_count
    }

    /// Bytes uploaded: texels and face frames.
    pub fn uploaded_bytes(&self) -> u64 {
        self.data.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both variants of the library parse and validate with a caller's shader that declares
    /// the names of the shared text unprefixed, and with the exact library in the same module
    /// (another group).
    #[test]
    fn the_hardware_library_validates_beside_the_exact_one_and_the_shaders_names() {
        let user = "
struct FaceFrame { x: u32 }
struct Level { x: u32 }
struct HwParams { x: u32 }
fn lookup() {}
fn query_uv() {}
fn decode() {}
fn level_blend() {}
fn sample_bary() {}
fn coord_uv() {}
fn sample_coord() {}
fn coord_lod() {}
fn fragment_lod() {}
@group(0) @binding(0) var<storage, read> frames: array<u32>;
@group(0) @binding(1) var<uniform> params: vec4<u32>;

struct V { @builtin(position) p: vec4<f32>, @location(0) c: vec4<f32>, @location(1) b: vec3<f32>, @location(2) @interpolate(flat) f: u32 }

@fragment
fn fs(v: V) -> @location(0) vec4<f32> {
    let lod = mc_hardware_fragment_lod(v.f, v.c);
    let a = mc_sample_hardware(v.f, v.c, lod);
    let b = mc_sample_hardware_bary(v.f, v.b, mc_hardware_lod(v.f, vec4<f32>(0.1), vec4<f32>(0.2)));
    let e = mc_sample_exact(v.f, v.b, mc_fragment_lod(v.f, v.b));
    return a + b + e + vec4<f32>(f32(frames[0] + params.x + mc_hardware_face_count()));
}
";
        for single_page in [false, true] {
            let src = format!(
                "{}{}{user}",
                meshcolors_gpu::shaders::exact_library(1),
                hardware_library(2, single_page)
            );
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
            assert_eq!(groups, [(2, 0), (2, 1), (2, 2), (2, 3)]);
        }
    }
}
