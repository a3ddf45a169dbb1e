//! Compute and graphics pipelines whose layouts come from the shaders' own bindings, and the
//! descriptor sets that bind resources to them.
//!
//! # Design
//! Each dispatch or draw gets a fresh descriptor pool, destroyed once the submission has
//! completed: the backend submits one batch at a time and waits, so pooling descriptor sets
//! across batches would buy nothing and would add lifetime bookkeeping.

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;
use meshcolors::Error;

use crate::GpuContext;
use crate::context::{Shared, cstring};
use crate::conv::vk_err;
use crate::memory::{Buffer, Image, TextureSampler};
use crate::shader::{BindingInfo, BindingKind, Spirv};

/// A resource to bind at `(group, binding)`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Resource<'a> {
    /// A uniform or storage buffer (whole buffer).
    Buffer(&'a Buffer),
    /// A sampled image (in `SHADER_READ_ONLY_OPTIMAL`) or storage image (in `GENERAL`).
    Image(&'a Image),
    /// A sampler.
    Sampler(&'a TextureSampler),
}

/// One binding: `@group(group) @binding(binding)` gets `resource`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bind<'a> {
    /// `@group`.
    pub(crate) group: u32,
    /// `@binding`.
    pub(crate) binding: u32,
    /// The resource.
    pub(crate) resource: Resource<'a>,
}

impl<'a> Bind<'a> {
    /// A binding.
    pub(crate) fn new(group: u32, binding: u32, resource: Resource<'a>) -> Self {
        Bind {
            group,
            binding,
            resource,
        }
    }
}

/// A shader module, destroyed on drop.
struct Module {
    sh: Arc<Shared>,
    raw: vk::ShaderModule,
}

impl Module {
    fn new(sh: &Arc<Shared>, spirv: &Spirv) -> Result<Module, Error> {
        let info = vk::ShaderModuleCreateInfo::default().code(&spirv.words);
        // SAFETY: the words are SPIR-V that naga wrote from a validated module.
        let raw = unsafe { sh.device.create_shader_module(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateShaderModule"))?;
        Ok(Module {
            sh: sh.clone(),
            raw,
        })
    }
}

impl Drop for Module {
    fn drop(&mut self) {
        // SAFETY: modules are only needed during pipeline creation, which has returned.
        unsafe { self.sh.device.destroy_shader_module(self.raw, None) };
    }
}

/// Set layouts (one per group `0..=max`, empty for unused groups) and a pipeline layout.
///
/// A group can be given from outside (a shading's set layout: [`crate::ExactShading`]): its
/// layout is used as is, neither created nor destroyed here, and its set is the caller's to
/// bind ([`GraphicsPipeline::draw_with`]).
struct Layout {
    sh: Arc<Shared>,
    sets: Vec<vk::DescriptorSetLayout>,
    /// Per set, whether this layout created (and destroys) it.
    owned: Vec<bool>,
    raw: vk::PipelineLayout,
    /// Every binding of the owned groups with the stages that use it.
    bindings: Vec<(BindingInfo, vk::ShaderStageFlags)>,
}

/// Descriptor sets of every group of a layout (null where the group is given from outside),
/// and the pool they live in (destroyed on drop, freeing them).
pub(crate) struct DescriptorSets {
    _pool: DescriptorPool,
    pub(crate) sets: Vec<vk::DescriptorSet>,
}

impl std::fmt::Debug for DescriptorSets {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DescriptorSets")
            .field("sets", &self.sets)
            .finish_non_exhaustive()
    }
}

impl Layout {
    fn new(
        sh: &Arc<Shared>,
        stages: &[&Spirv],
        external: &[(u32, vk::DescriptorSetLayout)],
    ) -> Result<Layout, Error> {
        let mut merged: BTreeMap<(u32, u32), (BindingInfo, vk::ShaderStageFlags)> = BTreeMap::new();
        for s in stages {
            for b in &s.bindings {
                let e = merged
                    .entry((b.group, b.binding))
                    .or_insert((b.clone(), vk::ShaderStageFlags::empty()));
                if e.0.kind.descriptor_type() != b.kind.descriptor_type() {
                    return Err(Error::Backend(format!(
                        "stages disagree on the kind of @group({}) @binding({})",
                        b.group, b.binding
                    )));
                }
                e.1 |= s.stage.vk();
            }
        }
        let is_external = |g: u32| external.iter().any(|e| e.0 == g);
        let bindings: Vec<_> = merged
            .into_values()
            .filter(|b| !is_external(b.0.group))
            .collect();
        let groups = bindings
            .iter()
            .map(|b| b.0.group + 1)
            .chain(external.iter().map(|e| e.0 + 1))
            .max()
            .unwrap_or(0);
        let max_sets = sh.props.limits.max_bound_descriptor_sets;
        if groups > max_sets {
            return Err(Error::TooLarge {
                what: "bind groups",
                size: u64::from(groups),
                limit: u64::from(max_sets),
            });
        }
        let mut layout = Layout {
            sh: sh.clone(),
            sets: Vec::new(),
            owned: Vec::new(),
            raw: vk::PipelineLayout::null(),
            bindings,
        };
        for g in 0..groups {
            if let Some(e) = external.iter().find(|e| e.0 == g) {
                layout.sets.push(e.1);
                layout.owned.push(false);
                continue;
            }
            let lb: Vec<_> = layout
                .bindings
                .iter()
                .filter(|b| b.0.group == g)
                .map(|(b, st)| {
                    vk::DescriptorSetLayoutBinding::default()
                        .binding(b.binding)
                        .descriptor_type(b.kind.descriptor_type())
                        .descriptor_count(1)
                        .stage_flags(*st)
                })
                .collect();
            let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&lb);
            // SAFETY: valid device; the layout is destroyed by `Layout::drop` (also when a
            // later step fails, since `layout` owns what was created so far).
            let s = unsafe { sh.device.create_descriptor_set_layout(&info, None) }
                .map_err(|r| vk_err(r, "vkCreateDescriptorSetLayout"))?;
            layout.sets.push(s);
            layout.owned.push(true);
        }
        let info = vk::PipelineLayoutCreateInfo::default().set_layouts(&layout.sets);
        // SAFETY: the set layouts are alive.
        layout.raw = unsafe { sh.device.create_pipeline_layout(&info, None) }
            .map_err(|r| vk_err(r, "vkCreatePipelineLayout"))?;
        Ok(layout)
    }

    /// Allocates and writes descriptor sets for `binds` (every binding of the owned groups);
    /// the pool is to be dropped after the submissions using them. Given groups get null sets.
    fn descriptors(&self, binds: &[Bind<'_>]) -> Result<DescriptorSets, Error> {
        let d = &self.sh.device;
        let mut counts: BTreeMap<i32, u32> = BTreeMap::new();
        for (b, _) in &self.bindings {
            *counts.entry(b.kind.descriptor_type().as_raw()).or_default() += 1;
        }
        let sizes: Vec<_> = counts
            .iter()
            .map(|(t, n)| vk::DescriptorPoolSize {
                ty: vk::DescriptorType::from_raw(*t),
                descriptor_count: *n,
            })
            .collect();
        let owned: Vec<vk::DescriptorSetLayout> = self
            .sets
            .iter()
            .zip(&self.owned)
            .filter(|(_, o)| **o)
            .map(|(s, _)| *s)
            .collect();
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(owned.len().max(1) as u32)
            .pool_sizes(&sizes);
        // SAFETY: valid device; the pool is destroyed by `DescriptorPool::drop`.
        let raw = unsafe { d.create_descriptor_pool(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateDescriptorPool"))?;
        let pool = DescriptorPool {
            sh: self.sh.clone(),
            raw,
        };
        if owned.is_empty() {
            return Ok(DescriptorSets {
                _pool: pool,
                sets: vec![vk::DescriptorSet::null(); self.sets.len()],
            });
        }
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(raw)
            .set_layouts(&owned);
        // SAFETY: the pool was sized for exactly these layouts.
        let allocated = unsafe { d.allocate_descriptor_sets(&alloc) }
            .map_err(|r| vk_err(r, "vkAllocateDescriptorSets"))?;
        let mut allocated = allocated.into_iter();
        let sets: Vec<vk::DescriptorSet> = self
            .owned
            .iter()
            .map(|o| match o {
                true => allocated.next().unwrap_or_default(),
                false => vk::DescriptorSet::null(),
            })
            .collect();
        let mut writes = Vec::new();
        for (b, _) in &self.bindings {
            let given = binds
                .iter()
                .find(|x| x.group == b.group && x.binding == b.binding)
                .ok_or_else(|| {
                    Error::Backend(format!(
                        "nothing bound at @group({}) @binding({}) ({})",
                        b.group, b.binding, b.name
                    ))
                })?;
            let ty = b.kind.descriptor_type();
            let usable = match (b.kind, given.resource) {
                (BindingKind::Uniform, Resource::Buffer(x)) => {
                    x.usage.contains(vk::BufferUsageFlags::UNIFORM_BUFFER)
                }
                (BindingKind::StorageRead | BindingKind::StorageReadWrite, Resource::Buffer(x)) => {
                    x.usage.contains(vk::BufferUsageFlags::STORAGE_BUFFER)
                }
                (BindingKind::SampledImage, Resource::Image(x)) => {
                    x.usage.contains(vk::ImageUsageFlags::SAMPLED)
                }
                (BindingKind::StorageImage, Resource::Image(x)) => {
                    x.usage.contains(vk::ImageUsageFlags::STORAGE)
                }
                (BindingKind::Sampler, Resource::Sampler(_)) => true,
                _ => false,
            };
            if !usable {
                return Err(Error::Backend(format!(
                    "@group({}) @binding({}) ({}) needs a {ty:?} resource (a buffer or image \
                     created with that usage, or a sampler)",
                    b.group, b.binding, b.name
                )));
            }
            writes.push((sets[b.group as usize], b.binding, ty, given.resource));
        }
        // SAFETY: every set, buffer, view and sampler referenced is alive; the set layouts
        // match the descriptor types written.
        unsafe { write_descriptors(d, &writes) };
        Ok(DescriptorSets { _pool: pool, sets })
    }
}

/// Writes each `(set, binding, type, resource)`: a buffer whole, an image in
/// `SHADER_READ_ONLY_OPTIMAL` (sampled) or `GENERAL` (storage), a sampler.
///
/// # Safety
/// The sets and resources are alive and each type is its binding's in the set's layout.
pub(crate) unsafe fn write_descriptors(
    d: &ash::Device,
    writes: &[(vk::DescriptorSet, u32, vk::DescriptorType, Resource<'_>)],
) {
    // The info structs first (the writes keep their addresses), then the writes.
    let infos: Vec<_> = writes
        .iter()
        .map(|(_, _, ty, r)| match r {
            Resource::Buffer(b) => (
                vec![vk::DescriptorBufferInfo {
                    buffer: b.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }],
                Vec::new(),
            ),
            Resource::Image(i) => {
                let image_layout = match *ty {
                    vk::DescriptorType::STORAGE_IMAGE => vk::ImageLayout::GENERAL,
                    _ => vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                };
                let info = vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view: i.view,
                    image_layout,
                };
                (Vec::new(), vec![info])
            }
            Resource::Sampler(s) => {
                let info = vk::DescriptorImageInfo {
                    sampler: s.raw,
                    image_view: vk::ImageView::null(),
                    image_layout: vk::ImageLayout::UNDEFINED,
                };
                (Vec::new(), vec![info])
            }
        })
        .collect();
    let writes: Vec<_> = writes
        .iter()
        .zip(&infos)
        .map(|((set, binding, ty, _), (buffers, images))| {
            let w = vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(*binding)
                .descriptor_type(*ty);
            match buffers.is_empty() {
                false => w.buffer_info(buffers),
                true => w.image_info(images),
            }
        })
        .collect();
    // SAFETY: the caller's contract.
    unsafe { d.update_descriptor_sets(&writes, &[]) };
}

impl Drop for Layout {
    fn drop(&mut self) {
        // SAFETY: no pipeline using this layout is executing (every submission waits).
        unsafe {
            if self.raw != vk::PipelineLayout::null() {
                self.sh.device.destroy_pipeline_layout(self.raw, None);
            }
            for (s, owned) in self.sets.iter().zip(&self.owned) {
                if *owned {
                    self.sh.device.destroy_descriptor_set_layout(*s, None);
                }
            }
        }
    }
}

struct DescriptorPool {
    sh: Arc<Shared>,
    raw: vk::DescriptorPool,
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // SAFETY: dropped after the submission using its sets has completed; destroying the
        // pool frees its sets.
        unsafe { self.sh.device.destroy_descriptor_pool(self.raw, None) };
    }
}

/// A compute pipeline, destroyed on drop.
pub(crate) struct ComputePipeline {
    layout: Layout,
    raw: vk::Pipeline,
    workgroup_size: [u32; 3],
}

impl std::fmt::Debug for ComputePipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComputePipeline")
            .field("raw", &self.raw)
            .field("workgroup_size", &self.workgroup_size)
            .finish_non_exhaustive()
    }
}

impl ComputePipeline {
    /// A pipeline for the compute entry point `spirv`, its layout derived from its bindings.
    pub(crate) fn new(ctx: &GpuContext, spirv: &Spirv) -> Result<ComputePipeline, Error> {
        let sh = &ctx.shared;
        let lim = &sh.props.limits;
        let wg = spirv.workgroup_size;
        let inv = u64::from(wg[0]) * u64::from(wg[1]) * u64::from(wg[2]);
        if inv > u64::from(lim.max_compute_work_group_invocations) {
            return Err(Error::TooLarge {
                what: "workgroup invocations",
                size: inv,
                limit: u64::from(lim.max_compute_work_group_invocations),
            });
        }
        let layout = Layout::new(sh, &[spirv], &[])?;
        let module = Module::new(sh, spirv)?;
        let name = cstring(&spirv.entry)?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(&name);
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout.raw)];
        // SAFETY: module, layout and name are alive for the call.
        let raw = unsafe {
            sh.device
                .create_compute_pipelines(vk::PipelineCache::null(), &info, None)
        }
        .map_err(|(_, r)| vk_err(r, "vkCreateComputePipelines"))?[0];
        Ok(ComputePipeline {
            layout,
            raw,
            workgroup_size: wg,
        })
    }

    /// Binds `binds`, dispatches `groups` workgroups and waits. Errors: [`Error::TooLarge`] past
    /// `maxComputeWorkGroupCount`, [`Error::Backend`] for a missing or mismatched binding or a
    /// Vulkan failure.
    pub(crate) fn dispatch(
        &self,
        ctx: &GpuContext,
        binds: &[Bind<'_>],
        groups: [u32; 3],
    ) -> Result<(), Error> {
        let lim = &ctx.shared.props.limits;
        for (n, g) in groups.iter().enumerate() {
            if *g > lim.max_compute_work_group_count[n] {
                return Err(Error::TooLarge {
                    what: "workgroup count",
                    size: u64::from(*g),
                    limit: u64::from(lim.max_compute_work_group_count[n]),
                });
            }
        }
        if groups.contains(&0) {
            return Ok(());
        }
        let sets = self.layout.descriptors(binds)?;
        let sets = &sets.sets;
        let d = &ctx.shared.device;
        ctx.submit(|cmd| {
            // SAFETY: `cmd` is recording; pipeline, layout and sets are alive until the
            // submission completes (`_pool` is dropped after `submit` returns).
            unsafe {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.raw);
                if !sets.is_empty() {
                    d.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::COMPUTE,
                        self.layout.raw,
                        0,
                        sets,
                        &[],
                    );
                }
                d.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
            }
            Ok(())
        })
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: no submission is in flight (every submit waits).
        unsafe { self.layout.sh.device.destroy_pipeline(self.raw, None) };
    }
}

/// A render pass with one color attachment and an optional `D32_SFLOAT` depth attachment,
/// cleared on load and stored.
struct RenderPass {
    sh: Arc<Shared>,
    raw: vk::RenderPass,
}

impl RenderPass {
    fn new(
        sh: &Arc<Shared>,
        color: vk::Format,
        depth: Option<vk::Format>,
    ) -> Result<RenderPass, Error> {
        let mut atts = vec![
            vk::AttachmentDescription::default()
                .format(color)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
        ];
        if let Some(depth) = depth {
            atts.push(
                vk::AttachmentDescription::default()
                    .format(depth)
                    .samples(vk::SampleCountFlags::TYPE_1)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::DONT_CARE)
                    .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                    .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                    .initial_layout(vk::ImageLayout::UNDEFINED)
                    .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
            );
        }
        let color_ref = [vk::AttachmentReference {
            attachment: 0,
            layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        }];
        let depth_ref = vk::AttachmentReference {
            attachment: 1,
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        };
        let mut sub = vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&color_ref);
        if depth.is_some() {
            sub = sub.depth_stencil_attachment(&depth_ref);
        }
        let subs = [sub];
        // The final layout transition to TRANSFER_SRC must complete before the readback copy.
        let deps = [vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
        let info = vk::RenderPassCreateInfo::default()
            .attachments(&atts)
            .subpasses(&subs)
            .dependencies(&deps);
        // SAFETY: valid device; destroyed in drop.
        let raw = unsafe { sh.device.create_render_pass(&info, None) }
            .map_err(|r| vk_err(r, "vkCreateRenderPass"))?;
        Ok(RenderPass {
            sh: sh.clone(),
            raw,
        })
    }
}

impl Drop for RenderPass {
    fn drop(&mut self) {
        // SAFETY: no submission is in flight.
        unsafe { self.sh.device.destroy_render_pass(self.raw, None) };
    }
}

struct Framebuffer {
    sh: Arc<Shared>,
    raw: vk::Framebuffer,
}

impl Drop for Framebuffer {
    fn drop(&mut self) {
        // SAFETY: dropped after the submission using it completed.
        unsafe { self.sh.device.destroy_framebuffer(self.raw, None) };
    }
}

#[cfg(test)]
/// What a [`GraphicsPipeline`] renders into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TargetDesc {
    /// The color format.
    pub(crate) color: vk::Format,
    /// Whether there is a `D32_SFLOAT` depth buffer (test less, write on).
    pub(crate) depth: bool,
    /// Whether to cull back faces (counter-clockwise front faces, as in wgpu's default).
    pub(crate) cull_back: bool,
}

/// The render pass a [`GraphicsPipeline`] is built for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PassTarget {
    /// Its own single-sampled pass (one color attachment, an optional depth attachment, both
    /// cleared), drawn by [`GraphicsPipeline::draw`].
    Offscreen {
        color: vk::Format,
        depth: Option<vk::Format>,
    },
    /// A subpass of the caller's render pass (render pass compatibility is the caller's: one
    /// color attachment of `samples` samples, a depth attachment when the state tests depth),
    /// recorded by [`GraphicsPipeline::record`].
    External {
        render_pass: vk::RenderPass,
        subpass: u32,
    },
    /// The caller's dynamic rendering (`vkCmdBeginRendering`): one color attachment of
    /// `color`, a depth attachment of `depth` (none: `None`), of the state's sample count.
    Dynamic {
        color: vk::Format,
        depth: Option<vk::Format>,
    },
}

/// The fixed-function state of a [`GraphicsPipeline`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct RasterState {
    pub(crate) cull_mode: vk::CullModeFlags,
    pub(crate) depth_test: bool,
    pub(crate) depth_write: bool,
    pub(crate) depth_compare: vk::CompareOp,
    /// The color attachment's blend (`None`: written as is).
    pub(crate) blend: Option<vk::PipelineColorBlendAttachmentState>,
    pub(crate) samples: vk::SampleCountFlags,
}

#[cfg(test)]
impl RasterState {
    fn of(desc: TargetDesc) -> RasterState {
        RasterState {
            cull_mode: if desc.cull_back {
                vk::CullModeFlags::BACK
            } else {
                vk::CullModeFlags::NONE
            },
            depth_test: desc.depth,
            depth_write: desc.depth,
            depth_compare: vk::CompareOp::LESS,
            blend: None,
            samples: vk::SampleCountFlags::TYPE_1,
        }
    }
}

/// A graphics pipeline (triangle list, one color target, dynamic viewport), destroyed on drop.
///
/// Vertex inputs come from one interleaved per-vertex buffer (binding 0: the `@location`s in
/// increasing order, tightly packed, stride = the sum of their sizes), or two with a
/// per-instance buffer (binding 1) from a given location on; a shader that pulls its vertices
/// from storage buffers simply has none.
pub(crate) struct GraphicsPipeline {
    layout: Layout,
    /// The offscreen pass (`None` for a pipeline of the caller's pass).
    pass: Option<RenderPass>,
    raw: vk::Pipeline,
    target: PassTarget,
    /// Vertex buffers a draw binds (0 for a shader without vertex inputs).
    vertex_buffers: usize,
}

impl std::fmt::Debug for GraphicsPipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphicsPipeline")
            .field("raw", &self.raw)
            .field("target", &self.target)
            .finish_non_exhaustive()
    }
}

impl GraphicsPipeline {
    #[cfg(test)]
    /// A pipeline from a vertex and a fragment entry point.
    pub(crate) fn new(
        ctx: &GpuContext,
        vertex: &Spirv,
        fragment: &Spirv,
        desc: TargetDesc,
    ) -> Result<GraphicsPipeline, Error> {
        let target = PassTarget::Offscreen {
            color: desc.color,
            depth: desc.depth.then_some(vk::Format::D32_SFLOAT),
        };
        Self::with_state(ctx, (vertex, fragment), target, RasterState::of(desc), &[])
    }

    /// A pipeline for `target` with `state`, the groups of `external` taking those set layouts
    /// (their sets bound by the caller of [`GraphicsPipeline::draw_with`] / `record`), its
    /// vertex inputs in one interleaved buffer.
    #[cfg(test)]
    pub(crate) fn with_state(
        ctx: &GpuContext,
        stages: (&Spirv, &Spirv),
        target: PassTarget,
        state: RasterState,
        external: &[(u32, vk::DescriptorSetLayout)],
    ) -> Result<GraphicsPipeline, Error> {
        Self::with_bindings(ctx, stages, target, state, external, None)
    }

    /// [`GraphicsPipeline::with_state`] with the vertex inputs from location `instanced` on
    /// (if any) in a second buffer, advanced per instance.
    pub(crate) fn with_bindings(
        ctx: &GpuContext,
        (vertex, fragment): (&Spirv, &Spirv),
        target: PassTarget,
        state: RasterState,
        external: &[(u32, vk::DescriptorSetLayout)],
        instanced: Option<u32>,
    ) -> Result<GraphicsPipeline, Error> {
        let sh = &ctx.shared;
        if fragment.color_outputs != 1 {
            return Err(Error::Unsupported(format!(
                "{} color outputs (one is supported)",
                fragment.color_outputs
            )));
        }
        let layout = Layout::new(sh, &[vertex, fragment], external)?;
        let (pass, render_pass, subpass) = match target {
            PassTarget::Offscreen { color, depth } => {
                let pass = RenderPass::new(sh, color, depth)?;
                let raw = pass.raw;
                (Some(pass), raw, 0)
            }
            PassTarget::External {
                render_pass,
                subpass,
            } => (None, render_pass, subpass),
            PassTarget::Dynamic { .. } => (None, vk::RenderPass::null(), 0),
        };
        let dynamic_colors = match target {
            PassTarget::Dynamic { color, .. } => [color],
            _ => [vk::Format::UNDEFINED],
        };
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&dynamic_colors)
            .depth_attachment_format(match target {
                PassTarget::Dynamic {
                    depth: Some(depth), ..
                } => depth,
                _ => vk::Format::UNDEFINED,
            });
        let vm = Module::new(sh, vertex)?;
        let fm = Module::new(sh, fragment)?;
        let vname = cstring(&vertex.entry)?;
        let fname = cstring(&fragment.entry)?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vm.raw)
                .name(&vname),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fm.raw)
                .name(&fname),
        ];
        // Per binding, its attributes in location order, tightly packed.
        let mut strides = [0u32; 2];
        let va: Vec<_> = vertex
            .vertex_inputs
            .iter()
            .map(|v| {
                let binding = usize::from(instanced.is_some_and(|l| v.location >= l));
                let a = vk::VertexInputAttributeDescription {
                    location: v.location,
                    binding: binding as u32,
                    format: v.format,
                    offset: strides[binding],
                };
                strides[binding] += v.size;
                a
            })
            .collect();
        // The bindings up to the last one with an attribute (none without vertex inputs).
        let used = va.iter().map(|a| a.binding as usize + 1).max().unwrap_or(0);
        let rates = [vk::VertexInputRate::VERTEX, vk::VertexInputRate::INSTANCE];
        let vb: Vec<_> = (0..used)
            .map(|k| vk::VertexInputBindingDescription {
                binding: k as u32,
                stride: strides[k],
                input_rate: rates[k],
            })
            .collect();
        let vi = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&vb)
            .vertex_attribute_descriptions(&va);
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        // naga's ADJUST_COORDINATE_SPACE flips y, so wgpu's counter-clockwise front faces stay
        // counter-clockwise here.
        let rs = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(state.cull_mode)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let ms =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(state.samples);
        let ds = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(state.depth_test)
            .depth_write_enable(state.depth_test && state.depth_write)
            .depth_compare_op(state.depth_compare);
        let blend = [state.blend.unwrap_or(
            vk::PipelineColorBlendAttachmentState::default()
                .blend_enable(false)
                .color_write_mask(vk::ColorComponentFlags::RGBA),
        )];
        let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
        let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dy = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vi)
            .input_assembly_state(&ia)
            .viewport_state(&vp)
            .rasterization_state(&rs)
            .multisample_state(&ms)
            .depth_stencil_state(&ds)
            .color_blend_state(&cb)
            .dynamic_state(&dy)
            .layout(layout.raw)
            .render_pass(render_pass)
            .subpass(subpass)];
        let info = match target {
            PassTarget::Dynamic { .. } => [info[0].push_next(&mut rendering)],
            _ => info,
        };
        // SAFETY: every state struct, module, name, layout and render pass is alive for the
        // call (the caller's render pass: its contract).
        let raw = unsafe {
            sh.device
                .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
        }
        .map_err(|(_, r)| vk_err(r, "vkCreateGraphicsPipelines"))?[0];
        Ok(GraphicsPipeline {
            layout,
            pass,
            raw,
            target,
            vertex_buffers: used,
        })
    }

    /// Descriptor sets for `binds` (the owned groups) with the sets of the groups given from
    /// outside (`(group, set)`: every such group needs one), kept as long as the caller keeps
    /// them.
    pub(crate) fn descriptor_sets(
        &self,
        binds: &[Bind<'_>],
        external: &[(u32, vk::DescriptorSet)],
    ) -> Result<DescriptorSets, Error> {
        let mut sets = self.layout.descriptors(binds)?;
        for (g, owned) in self.layout.owned.iter().enumerate() {
            if *owned {
                continue;
            }
            let set = external
                .iter()
                .find(|e| e.0 as usize == g)
                .ok_or_else(|| Error::Backend(format!("no descriptor set given for set {g}")))?;
            sets.sets[g] = set.1;
        }
        Ok(sets)
    }

    /// Records into `cmd`, inside a render pass this pipeline is compatible with: binds the
    /// pipeline, `sets` from set 0 and `vertices` from binding 0, and draws `vertex_count`
    /// vertices of one instance. Viewport and scissor are the recorder's (dynamic state).
    ///
    /// # Safety
    /// `cmd` is recording inside such a render pass; `sets` are valid sets of this layout and,
    /// with `vertices` (one per vertex binding), outlive the command buffer's execution.
    pub(crate) unsafe fn record(
        &self,
        d: &ash::Device,
        cmd: vk::CommandBuffer,
        sets: &[vk::DescriptorSet],
        vertices: &[vk::Buffer],
        vertex_count: u32,
    ) {
        // SAFETY: the caller's contract.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.raw);
            if !sets.is_empty() {
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.layout.raw,
                    0,
                    sets,
                    &[],
                );
            }
            if !vertices.is_empty() {
                d.cmd_bind_vertex_buffers(cmd, 0, vertices, &vec![0; vertices.len()]);
            }
            if vertex_count > 0 {
                d.cmd_draw(cmd, vertex_count, 1, 0, 0);
            }
        }
    }

    /// Clears `color` (and `depth`) and draws `vertex_count` vertices into them; `color` ends
    /// in `TRANSFER_SRC_OPTIMAL`, ready for [`Image::read`].
    #[cfg(test)]
    #[expect(clippy::too_many_arguments, reason = "one call draws one frame")]
    pub(crate) fn draw(
        &self,
        ctx: &GpuContext,
        color: &Image,
        depth: Option<&Image>,
        clear: [f32; 4],
        binds: &[Bind<'_>],
        vertices: Option<&Buffer>,
        vertex_count: u32,
    ) -> Result<(), Error> {
        self.draw_with(
            ctx,
            (color, depth, clear),
            binds,
            &[],
            vertices,
            vertex_count,
        )
    }

    /// [`GraphicsPipeline::draw`] with the sets of the groups given from outside
    /// (`(group, set)`: every such group needs one).
    #[cfg(test)]
    pub(crate) fn draw_with(
        &self,
        ctx: &GpuContext,
        attachments: (&Image, Option<&Image>, [f32; 4]),
        binds: &[Bind<'_>],
        external: &[(u32, vk::DescriptorSet)],
        vertices: Option<&Buffer>,
        vertex_count: u32,
    ) -> Result<(), Error> {
        let vertices = vertices.as_slice();
        self.draw_buffers(ctx, attachments, (binds, external), vertices, vertex_count)
    }

    /// [`GraphicsPipeline::draw_with`] with one buffer per vertex binding.
    pub(crate) fn draw_buffers(
        &self,
        ctx: &GpuContext,
        (color, depth, clear): (&Image, Option<&Image>, [f32; 4]),
        (binds, external): (&[Bind<'_>], &[(u32, vk::DescriptorSet)]),
        vertices: &[&Buffer],
        vertex_count: u32,
    ) -> Result<(), Error> {
        let (
            Some(pass),
            PassTarget::Offscreen {
                color: fmt,
                depth: dfmt,
            },
        ) = (&self.pass, self.target)
        else {
            return Err(Error::Backend(
                "a pipeline of the caller's render pass is recorded, not drawn offscreen".into(),
            ));
        };
        if vertices.len() != self.vertex_buffers {
            return Err(Error::Backend(format!(
                "the pipeline needs {} vertex buffers, not {}",
                self.vertex_buffers,
                vertices.len()
            )));
        }
        if vertices
            .iter()
            .any(|v| !v.usage.contains(vk::BufferUsageFlags::VERTEX_BUFFER))
        {
            return Err(Error::Backend(
                "vertex buffer created without VERTEX_BUFFER usage".into(),
            ));
        }
        if color.format != fmt || depth.map(|d| d.format) != dfmt {
            return Err(Error::Backend(
                "render target does not match the pipeline's target description".into(),
            ));
        }
        if let Some(dimg) = depth
            && dimg.extent != color.extent
        {
            return Err(Error::Backend(
                "depth image must be of the color size".into(),
            ));
        }
        let sh = &ctx.shared;
        let d = &sh.device;
        let mut views = vec![color.view];
        if let Some(dimg) = depth {
            views.push(dimg.view);
        }
        let fb_info = vk::FramebufferCreateInfo::default()
            .render_pass(pass.raw)
            .attachments(&views)
            .width(color.extent.width)
            .height(color.extent.height)
            .layers(1);
        // SAFETY: the views are alive and match the render pass; destroyed after the submit.
        let raw = unsafe { d.create_framebuffer(&fb_info, None) }
            .map_err(|r| vk_err(r, "vkCreateFramebuffer"))?;
        let fb = Framebuffer {
            sh: sh.clone(),
            raw,
        };
        let sets = self.descriptor_sets(binds, external)?;
        let clears = [
            vk::ClearValue {
                color: vk::ClearColorValue { float32: clear },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            },
        ];
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: color.extent,
        };
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(pass.raw)
            .framebuffer(fb.raw)
            .render_area(area)
            .clear_values(&clears[..views.len()]);
        let viewport = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: color.extent.width as f32,
            height: color.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let vb: Vec<vk::Buffer> = vertices.iter().map(|b| b.raw).collect();
        ctx.submit(|cmd| {
            // SAFETY: `cmd` is recording; every object referenced lives until the submission
            // completes (framebuffer and pool are dropped after `submit` returns).
            unsafe {
                d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
                d.cmd_set_viewport(cmd, 0, &viewport);
                d.cmd_set_scissor(cmd, 0, &[area]);
                self.record(d, cmd, &sets.sets, &vb, vertex_count);
                d.cmd_end_render_pass(cmd);
            }
            Ok(())
        })
    }
}

impl Drop for GraphicsPipeline {
    fn drop(&mut self) {
        // SAFETY: no submission is in flight (every submit waits; a recorded pipeline's
        // command buffers are the owner's to finish first: `Renderer`'s contract).
        unsafe { self.layout.sh.device.destroy_pipeline(self.raw, None) };
    }
}
