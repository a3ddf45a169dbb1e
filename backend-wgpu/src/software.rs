//! Bind group layout helpers of the exact path (the renderer's exact data is
//! [`crate::ExactShading`]; the sampler's, [`meshcolors_gpu::ExactData::upload`]).

/// A bind group layout entry for a buffer.
pub(crate) fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
