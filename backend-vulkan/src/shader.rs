//! WGSL to SPIR-V with naga, and the bindings an entry point uses.
//!
//! The WGSL is the one source the wgpu backend also compiles (`meshcolors_gpu::shaders`): naga
//! parses and validates it here, writes SPIR-V for one entry point, and reports the resources
//! that entry point uses with their `@group`/`@binding`, which become descriptor set and binding
//! numbers unchanged. So the Vulkan pipeline layout is derived from the shader, not restated.

use ash::vk;
use meshcolors::Error;
use naga::back::spv;
use naga::valid::{Capabilities, ValidationFlags, Validator};

/// The shader stage of an entry point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stage {
    /// `@compute`.
    Compute,
    /// `@vertex`.
    Vertex,
    /// `@fragment`.
    Fragment,
}

impl Stage {
    fn naga(self) -> naga::ShaderStage {
        match self {
            Stage::Compute => naga::ShaderStage::Compute,
            Stage::Vertex => naga::ShaderStage::Vertex,
            Stage::Fragment => naga::ShaderStage::Fragment,
        }
    }

    pub(crate) fn vk(self) -> vk::ShaderStageFlags {
        match self {
            Stage::Compute => vk::ShaderStageFlags::COMPUTE,
            Stage::Vertex => vk::ShaderStageFlags::VERTEX,
            Stage::Fragment => vk::ShaderStageFlags::FRAGMENT,
        }
    }
}

/// The kind of a resource binding, as Vulkan needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BindingKind {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    StorageRead,
    /// `var<storage, read_write>`.
    StorageReadWrite,
    /// `texture_2d<f32>` and other sampled textures.
    SampledImage,
    /// `texture_storage_2d<..>`.
    StorageImage,
    /// `sampler`.
    Sampler,
}

impl BindingKind {
    pub(crate) fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            BindingKind::Uniform => vk::DescriptorType::UNIFORM_BUFFER,
            BindingKind::StorageRead | BindingKind::StorageReadWrite => {
                vk::DescriptorType::STORAGE_BUFFER
            }
            BindingKind::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
            BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
            BindingKind::Sampler => vk::DescriptorType::SAMPLER,
        }
    }
}

/// One resource an entry point uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct BindingInfo {
    /// `@group`.
    pub(crate) group: u32,
    /// `@binding`.
    pub(crate) binding: u32,
    /// Its kind.
    pub(crate) kind: BindingKind,
    /// The WGSL variable name.
    pub(crate) name: String,
}

/// A vertex input of a vertex entry point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct VertexInput {
    /// `@location`.
    pub(crate) location: u32,
    /// The Vulkan format of the attribute.
    pub(crate) format: vk::Format,
    /// Its size in bytes.
    pub(crate) size: u32,
}

/// SPIR-V for one entry point and what it binds.
#[derive(Debug, Clone)]
pub(crate) struct Spirv {
    /// The SPIR-V words.
    pub(crate) words: Vec<u32>,
    /// The entry point name.
    pub(crate) entry: String,
    /// The stage.
    pub(crate) stage: Stage,
    /// Resources used, sorted by `(group, binding)`.
    pub(crate) bindings: Vec<BindingInfo>,
    /// `@workgroup_size` of a compute entry point.
    pub(crate) workgroup_size: [u32; 3],
    /// Vertex inputs of a vertex entry point, sorted by location.
    pub(crate) vertex_inputs: Vec<VertexInput>,
    /// Number of color outputs of a fragment entry point.
    pub(crate) color_outputs: u32,
}

fn io_format(module: &naga::Module, ty: naga::Handle<naga::Type>) -> Option<(vk::Format, u32)> {
    use naga::{ScalarKind as K, TypeInner as T, VectorSize as V};
    let (n, s) = match module.types[ty].inner {
        T::Scalar(s) => (1, s),
        T::Vector { size, scalar } => (
            match size {
                V::Bi => 2,
                V::Tri => 3,
                V::Quad => 4,
            },
            scalar,
        ),
        _ => return None,
    };
    if s.width != 4 {
        return None;
    }
    let f = match (s.kind, n) {
        (K::Float, 1) => vk::Format::R32_SFLOAT,
        (K::Float, 2) => vk::Format::R32G32_SFLOAT,
        (K::Float, 3) => vk::Format::R32G32B32_SFLOAT,
        (K::Float, 4) => vk::Format::R32G32B32A32_SFLOAT,
        (K::Uint, 1) => vk::Format::R32_UINT,
        (K::Uint, 2) => vk::Format::R32G32_UINT,
        (K::Uint, 3) => vk::Format::R32G32B32_UINT,
        (K::Uint, 4) => vk::Format::R32G32B32A32_UINT,
        (K::Sint, 1) => vk::Format::R32_SINT,
        (K::Sint, 2) => vk::Format::R32G32_SINT,
        (K::Sint, 3) => vk::Format::R32G32B32_SINT,
        (K::Sint, 4) => vk::Format::R32G32B32A32_SINT,
        _ => return None,
    };
    Some((f, 4 * n))
}

fn push_locations(
    module: &naga::Module,
    ty: naga::Handle<naga::Type>,
    binding: Option<&naga::Binding>,
    out: &mut Vec<(u32, naga::Handle<naga::Type>)>,
) {
    match binding {
        Some(naga::Binding::Location { location, .. }) => out.push((*location, ty)),
        Some(naga::Binding::BuiltIn(_)) => {}
        None => {
            if let naga::TypeInner::Struct { members, .. } = &module.types[ty].inner {
                for m in members {
                    push_locations(module, m.ty, m.binding.as_ref(), out);
                }
            }
        }
    }
}

/// The SPIR-V writer's options of every module of this crate, the built-in pipelines' and the
/// caller's ([`compile_wgsl`]) alike.
fn spv_options(module: &naga::Module) -> spv::Options<'static> {
    let bounds = naga::proc::BoundsCheckPolicies {
        index: naga::proc::BoundsCheckPolicy::Restrict,
        buffer: naga::proc::BoundsCheckPolicy::Restrict,
        image_load: naga::proc::BoundsCheckPolicy::Restrict,
        binding_array: naga::proc::BoundsCheckPolicy::Restrict,
    };
    // `@group` is the descriptor set and `@binding` the binding, unchanged: the WGSL header is
    // the one description of the layout, for both backends.
    let binding_map: spv::BindingMap = module
        .global_variables
        .iter()
        .filter_map(|(_, v)| v.binding)
        .map(|rb| {
            let info = spv::BindingInfo {
                descriptor_set: rb.group,
                binding: rb.binding,
                binding_array_size: None,
            };
            (rb, info)
        })
        .collect();
    spv::Options {
        binding_map,
        lang_version: (1, 0),
        // No `DEBUG`: it emits an `OpSource` with the WGSL language tag, which older
        // validation layers reject ("Invalid source language operand").
        flags: spv::WriterFlags::ADJUST_COORDINATE_SPACE
            | spv::WriterFlags::LABEL_VARYINGS
            | spv::WriterFlags::CLAMP_FRAG_DEPTH,
        fake_missing_bindings: false,
        bounds_check_policies: bounds,
        ..spv::Options::default()
    }
}

fn parse(source: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), Error> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| Error::Backend(format!("WGSL parse: {}", e.emit_to_string(source))))?;
    let info = Validator::new(ValidationFlags::all(), Capabilities::all())
        .validate(&module)
        .map_err(|e| Error::Backend(format!("WGSL validation: {}", e.emit_to_string(source))))?;
    Ok((module, info))
}

/// A caller's WGSL module (typically the shading library of [`crate::ExactShading::wgsl`] or
/// [`crate::HardwareShading::wgsl`] followed by the caller's own entry points) as SPIR-V words
/// for `vkCreateShaderModule`, every entry point in it, named as in the WGSL.
///
/// Written with the options of this crate's own pipelines, so the library's functions run
/// the operations of the built-in `fs_exact` / `fs_hw`:
/// - `@group(g) @binding(b)` is descriptor set `g`, binding `b`, unchanged;
/// - clip space is wgpu's: naga's `ADJUST_COORDINATE_SPACE` negates the vertex output's `y`,
///   so a WGSL vertex shader written for wgpu (y up, depth `0..1`) draws the same image here,
///   with counter-clockwise front faces;
/// - out-of-bounds indices are clamped (naga's `Restrict` policy); SPIR-V 1.0.
///
/// Errors: [`Error::Backend`] with naga's message when the WGSL does not parse or validate or
/// the SPIR-V writer fails.
pub fn compile_wgsl(source: &str) -> Result<Vec<u32>, Error> {
    let (module, info) = parse(source)?;
    spv::write_vec(&module, &info, &spv_options(&module), None)
        .map_err(|e| Error::Backend(format!("SPIR-V output: {e}")))
}

/// Parses and validates `source` (WGSL), and writes SPIR-V for `entry` of `stage`.
///
/// Errors are [`Error::Backend`] with naga's message (a shader that does not parse or validate
/// is a bug in this workspace, not something a caller can fix), or [`Error::Unsupported`] for
/// a resource kind this backend does not bind (binding arrays, push constants).
pub(crate) fn compile(source: &str, entry: &str, stage: Stage) -> Result<Spirv, Error> {
    let (module, info) = parse(source)?;
    let (ep_index, ep) = module
        .entry_points
        .iter()
        .enumerate()
        .find(|(_, e)| e.name == entry && e.stage == stage.naga())
        .ok_or_else(|| Error::Backend(format!("no {stage:?} entry point {entry:?}")))?;
    let ep_info = info.get_entry_point(ep_index);
    let mut bindings = Vec::new();
    for (h, var) in module.global_variables.iter() {
        if ep_info[h].is_empty() {
            continue;
        }
        let Some(rb) = &var.binding else { continue };
        let kind = match (var.space, &module.types[var.ty].inner) {
            (naga::AddressSpace::Uniform, _) => BindingKind::Uniform,
            (naga::AddressSpace::Storage { access }, _) => {
                if access.contains(naga::StorageAccess::STORE) {
                    BindingKind::StorageReadWrite
                } else {
                    BindingKind::StorageRead
                }
            }
            (naga::AddressSpace::Handle, naga::TypeInner::Sampler { .. }) => BindingKind::Sampler,
            (
                naga::AddressSpace::Handle,
                naga::TypeInner::Image {
                    class: naga::ImageClass::Storage { .. },
                    ..
                },
            ) => BindingKind::StorageImage,
            (naga::AddressSpace::Handle, naga::TypeInner::Image { .. }) => {
                BindingKind::SampledImage
            }
            (space, _) => {
                return Err(Error::Unsupported(format!(
                    "binding {:?} in address space {space:?}",
                    var.name
                )));
            }
        };
        bindings.push(BindingInfo {
            group: rb.group,
            binding: rb.binding,
            kind,
            name: var.name.clone().unwrap_or_default(),
        });
    }
    bindings.sort_by_key(|b| (b.group, b.binding));
    let mut vertex_inputs = Vec::new();
    let mut color_outputs = 0;
    match stage {
        Stage::Vertex => {
            let mut locs = Vec::new();
            for a in &ep.function.arguments {
                push_locations(&module, a.ty, a.binding.as_ref(), &mut locs);
            }
            locs.sort_by_key(|l| l.0);
            for (location, ty) in locs {
                let (format, size) = io_format(&module, ty).ok_or_else(|| {
                    Error::Unsupported(format!("vertex input type at location {location}"))
                })?;
                vertex_inputs.push(VertexInput {
                    location,
                    format,
                    size,
                });
            }
        }
        Stage::Fragment => {
            if let Some(r) = &ep.function.result {
                let mut locs = Vec::new();
                push_locations(&module, r.ty, r.binding.as_ref(), &mut locs);
                color_outputs = locs.len() as u32;
            }
        }
        Stage::Compute => {}
    }
    let options = spv_options(&module);
    let pipeline = spv::PipelineOptions {
        shader_stage: stage.naga(),
        entry_point: entry.to_string(),
    };
    let words = spv::write_vec(&module, &info, &options, Some(&pipeline))
        .map_err(|e| Error::Backend(format!("SPIR-V output: {e}")))?;
    Ok(Spirv {
        words,
        entry: entry.to_string(),
        stage,
        bindings,
        workgroup_size: ep.workgroup_size,
        vertex_inputs,
        color_outputs,
    })
}
