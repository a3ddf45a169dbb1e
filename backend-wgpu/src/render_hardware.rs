//! The hardware path's render resources for [`crate::Renderer`]: the texture layout on the
//! device ([`HwData`], the sampler's upload), the built-in fragment shaders
//! ([`meshcolors_gpu::shaders::HARDWARE`], `fs_hw` / `fs_hw_aniso` and the query entries) and
//! the group-0 bind group of the library's bindings (frames, atlas, sampler, params). The
//! vertices and the pipeline are the renderer's.

use meshcolors::{Error, MipChain, TexelFormat};

use crate::RenderOptions;
use crate::context::buffer_with_data;
use crate::hardware::{HwData, HwRequest, sampler_mode, shader_source};

/// The hardware path's render resources.
#[derive(Debug)]
pub(crate) struct HardwareScene {
    pub(crate) bind_group: wgpu::BindGroup,
    /// The built-in fragment shaders (the whole `HARDWARE` text for the atlas' binding).
    pub(crate) module: wgpu::ShaderModule,
    pub(crate) layout: wgpu::BindGroupLayout,
    /// The built-in fragment entry: `fs_hw`, or `fs_hw_aniso` when anisotropic.
    pub(crate) fragment: &'static str,
    /// One page: the atlas bound as a 2D texture (the library's `single_page` variant).
    pub(crate) single_page: bool,
    pub(crate) data: HwData,
    _params: wgpu::Buffer,
}

impl HardwareScene {
    /// Lays `chain` out in `format` and uploads it, with the render's filter, mips,
    /// anisotropy and layout choices, without error scopes (the renderer's caller has them, or
    /// the device's handler). Filterability is the caller's to check (with the adapter when it
    /// has one, else `check_filterable_on`).
    pub(crate) fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        chain: &MipChain,
        format: TexelFormat,
        options: &RenderOptions,
    ) -> Result<Self, Error> {
        let anisotropy = options.anisotropic.unwrap_or(1);
        let req = HwRequest {
            format,
            options: options.hardware,
            filter_mode: sampler_mode(options.filter),
            mips: options.mips,
            anisotropy,
        };
        let data = HwData::create(device, queue, chain, req)?;
        let params = data
            .params(0, options.filter)
            .with_anisotropy(u32::from(anisotropy));
        let fragment = if options.anisotropic.is_some() {
            "fs_hw_aniso"
        } else {
            "fs_hw"
        };
        let single_page = data.single_page;
        let (bind_group, module, layout, params) = {
            let params = buffer_with_data(
                device,
                queue,
                "meshcolors hardware render params",
                bytemuck::bytes_of(&params),
                wgpu::BufferUsages::UNIFORM,
            );
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("meshcolors hardware"),
                source: wgpu::ShaderSource::Wgsl(shader_source(single_page)),
            });
            let (layout, bind_group) = data.bind_group(
                device,
                "meshcolors hardware render",
                wgpu::ShaderStages::FRAGMENT,
                &params,
            );
            (bind_group, module, layout, params)
        };
        Ok(HardwareScene {
            bind_group,
            module,
            layout,
            fragment,
            single_page,
            data,
            _params: params,
        })
    }
}
