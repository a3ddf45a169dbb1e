//! The hardware path: the core 2D texture layout in textures, filtered by the texture unit.

use meshcolors::{Capabilities, Error, Filter, MipChain, Query, TexelFormat};

use crate::GpuContext;
use crate::sampler::BatchBuffers;

/// The hardware kernel (not available until the core layout exists).
#[derive(Debug)]
pub(crate) struct HardwareKernel {
    format: TexelFormat,
}

impl HardwareKernel {
    pub(crate) fn new(
        _ctx: &GpuContext,
        _chain: &MipChain,
        format: TexelFormat,
        _mips: bool,
    ) -> Result<Self, Error> {
        Err(Error::Unsupported(format!(
            "hardware path ({format}): the core 2D texture layout is not available yet"
        )))
    }
    pub(crate) fn capabilities(&self, _ctx: &GpuContext) -> Capabilities {
        unreachable_caps(self.format)
    }
    pub(crate) fn bytes(&self) -> u64 {
        0
    }
    pub(crate) fn detail(&self) -> String {
        self.format.to_string()
    }
    pub(crate) fn query_bytes(&self) -> u64 {
        20
    }
    pub(crate) fn run(
        &self,
        _ctx: &GpuContext,
        _batch: &BatchBuffers,
        _filter: Filter,
        _qs: &[Query],
    ) -> Result<(), Error> {
        Err(Error::Unsupported("hardware path".into()))
    }
}

/// The hardware path's render resources (not available until the core layout exists).
#[derive(Debug)]
pub(crate) struct HardwareScene {
    pub(crate) pipeline: wgpu::RenderPipeline,
    pub(crate) bind_group: wgpu::BindGroup,
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) vertex_count: u32,
    pub(crate) bytes: u64,
}

impl HardwareScene {
    pub(crate) fn new(
        _ctx: &GpuContext,
        _chain: &MipChain,
        _positions: &[glam::Vec3],
        format: TexelFormat,
        _options: &crate::RenderOptions,
        _camera: &wgpu::Buffer,
    ) -> Result<Self, Error> {
        Err(Error::Unsupported(format!(
            "hardware path ({format}): the core 2D texture layout is not available yet"
        )))
    }
}

fn unreachable_caps(format: TexelFormat) -> Capabilities {
    Capabilities {
        filters: meshcolors::FilterSet::EMPTY,
        formats: vec![format],
        max_resolution: meshcolors::Resolution::ONE,
        max_faces: 0,
        mips: false,
        hdr: false,
        max_texture_dimension: None,
        precision: None,
    }
}
