//! Mesh colors inside a host's own Vulkan renderer: the host's Lambert-lit WGSL includes the
//! exact filter library ([`ExactShading`]), draws two instances of a sphere with different
//! transforms from two cameras (the two halves of the frame) into its own 4x multisampled
//! render pass, recorded into its own command buffer; the resolved sRGB image is written as a
//! PNG and checked.
//!
//! `cargo run -p meshcolors-vulkan --example vulkan_host [-- out.png]`; exits non-zero when the
//! image is wrong: each view and instance must cover pixels, and every pixel inside a face
//! (its 3x3 neighbourhood's centres on the same face, so all its samples are) must be the CPU
//! exact filter of the query the built-in renderer reports there
//! ([`Renderer::render_queries_offscreen`], same matrix, same rasterization) times the same
//! Lambert term, within one sRGB code (derivation at [`TOLERANCE_CODES`]).

use ash::vk;
use meshcolors::glam::{Mat4, Quat, Vec3, Vec4};
use meshcolors::shapes::icosphere;
use meshcolors::srgb::srgb_encode;
use meshcolors::{Filter, MeshColors, MipChain, Resolution, Topology, filter};
use meshcolors_vulkan::{
    ExactShading, GpuContext, HeadlessOptions, RenderOptions, Renderer, ShadingOptions, Validation,
    compile_wgsl,
};

const W: u32 = 384;
const H: u32 = 192;
const FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
const SAMPLES: vk::SampleCountFlags = vk::SampleCountFlags::TYPE_4;
/// The host's shader; the library (set 0) is prepended.
const HOST_WGSL: &str = "
struct Draw { mvp: mat4x4<f32>, model: mat4x4<f32> }
var<immediate> draw: Draw;
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) bary: vec3<f32>,
    @location(2) @interpolate(flat) face: u32,
}
@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @location(2) b: vec3<f32>,
      @location(3) f: u32) -> Out {
    return Out(draw.mvp * vec4<f32>(p, 1.0), (draw.model * vec4<f32>(n, 0.0)).xyz, b, f);
}
@fragment
fn fs(v: Out) -> @location(0) vec4<f32> {
    let albedo = mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary));
    let lambert = 0.2 + 0.8 * max(dot(normalize(v.normal), normalize(vec3<f32>(0.4, 0.7, 0.6))), 0.0);
    return vec4<f32>(albedo.rgb * lambert, 1.0);
}
";
/// Allowed difference per channel, in sRGB codes. The GPU's linear value differs from the
/// CPU's by the `f32` rounding of the normal's interpolation, normalisation and dot product,
/// and by that of the barycentrics: the 4x rasterizer (and, in the right half, the viewport
/// offset) interpolates them a few ULPs away from the single-sample query render (the albedo
/// is otherwise bit-equal: the library is the CPU exact filter bit for bit on lavapipe, and a
/// resolve of four equal samples is that sample). Bounded as in the crate's MSAA test
/// (16 ULPs of the barycentrics, the filter's slope 2R per unit, R = 16): 3.2e-5 linear, so
/// 0.11 code even where the sRGB curve is steepest (12.92 x 255 per unit). Both sides round to
/// the nearest code, so they differ by at most 1 code (plus the device's encoding error, which
/// Vulkan bounds below one code).
const TOLERANCE_CODES: i32 = 1;

fn main() {
    if let Err(e) = run() {
        eprintln!("vulkan_host: {e}");
        std::process::exit(1);
    }
}

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn run() -> Res<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "vulkan_host.png".into());
    let options = HeadlessOptions {
        validation: Validation::IfAvailable,
        ..HeadlessOptions::default()
    };
    let ctx = GpuContext::headless(&options)?;
    // The scene: a sphere with mesh colors, two instances, two cameras.
    let shape = icosphere(1);
    let topo = Topology::from_triangles(&shape.faces, shape.positions.len() as u32)?;
    let res = vec![Resolution::new(16)?; shape.faces.len()];
    let colors = MeshColors::from_fn(topo, &res, &shape.positions, |s| {
        let p = s.position.as_vec3() * 6.0;
        Vec4::new(
            0.5 + 0.5 * p.x.sin(),
            0.5 + 0.5 * p.y.cos(),
            0.5 + 0.5 * (p.z + p.x).sin(),
            1.0,
        )
    })?;
    let chain = MipChain::build(&colors);
    let instances = [
        Mat4::from_translation(Vec3::new(-1.0, 0.0, 0.0)),
        Mat4::from_scale_rotation_translation(
            Vec3::splat(0.7),
            Quat::from_rotation_y(1.0),
            Vec3::new(1.2, 0.2, 0.0),
        ),
    ];
    let proj = Mat4::perspective_rh(0.9, (W / 2) as f32 / H as f32, 0.1, 20.0);
    let views = [
        proj * Mat4::look_at_rh(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
        proj * Mat4::look_at_rh(Vec3::new(0.5, 2.0, 3.8), Vec3::ZERO, Vec3::Y),
    ];
    // Mesh colors in the host's pipeline: the library's set layout at set 0, push constants.
    let shading = ExactShading::new(&ctx, &chain, ShadingOptions::default())?;
    let words = compile_wgsl(&format!("{}{HOST_WGSL}", shading.wgsl()))?;
    let mut vertices: Vec<f32> = Vec::new();
    for (f, face) in shape.faces.iter().enumerate() {
        for (c, &v) in face.iter().enumerate() {
            let p = shape.positions[v as usize];
            let mut b = [0.0; 3];
            b[c] = 1.0;
            vertices.extend(
                p.to_array()
                    .into_iter()
                    .chain(p.normalize().to_array())
                    .chain(b),
            );
            vertices.push(f32::from_bits(f as u32));
        }
    }
    let host = Host::new(
        &ctx,
        &words,
        shading.set_layout(),
        bytemuck::cast_slice(&vertices),
    )?;
    let cmd = host.begin(&ctx)?;
    let d = ctx.device();
    for (v, view) in views.iter().enumerate() {
        let viewport = vk::Viewport {
            x: (v as u32 * W / 2) as f32,
            y: 0.0,
            width: (W / 2) as f32,
            height: H as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let scissor = vk::Rect2D {
            offset: vk::Offset2D {
                x: (v as u32 * W / 2) as i32,
                y: 0,
            },
            extent: vk::Extent2D {
                width: W / 2,
                height: H,
            },
        };
        // SAFETY: `cmd` records inside the host's render pass with its pipeline bound; the
        // set and the vertex buffer outlive the submission (waited for below).
        unsafe {
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[scissor]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                host.layout,
                shading.set_index(),
                &[shading.descriptor_set()],
                &[],
            );
            for model in &instances {
                let push = [*view * *model, *model];
                d.cmd_push_constants(
                    cmd,
                    host.layout,
                    vk::ShaderStageFlags::VERTEX,
                    0,
                    bytemuck::cast_slice(&push),
                );
                d.cmd_draw(cmd, vertices.len() as u32 / 10, 1, 0, 0);
            }
        }
    }
    let srgb = host.finish(&ctx, cmd)?;
    image::save_buffer(&out, &srgb, W, H, image::ExtendedColorType::Rgba8)?;
    // The check, against the CPU exact filter of the built-in renderer's queries.
    let renderer = Renderer::new(&ctx, &chain, &shape.positions, RenderOptions::default())?;
    let light = Vec3::new(0.4, 0.7, 0.6).normalize();
    let (mut worst, mut checked) = (0, [[0u32; 2]; 2]);
    for (v, view) in views.iter().enumerate() {
        for (i, model) in instances.iter().enumerate() {
            let q = renderer.render_queries_offscreen(W / 2, H, *view * *model)?;
            for y in 1..H - 1 {
                for x in 1..W / 2 - 1 {
                    let Some(query) = q.get(x, y) else { continue };
                    let inside = (0..9).all(|k| {
                        q.get(x + k % 3 - 1, y + k / 3 - 1)
                            .is_some_and(|n| n.face == query.face)
                    });
                    if !inside {
                        continue;
                    }
                    let albedo = filter::sample(&chain, Filter::Trilinear, &query)?;
                    let corners = shape.faces[query.face as usize]
                        .map(|c| shape.positions[c as usize].normalize());
                    let n = (0..3)
                        .map(|c| model.transform_vector3(corners[c]) * query.bary[c])
                        .sum::<Vec3>();
                    let lambert = 0.2 + 0.8 * n.normalize().dot(light).max(0.0);
                    let px = ((y * W + v as u32 * W / 2 + x) * 4) as usize;
                    for c in 0..3 {
                        let diff = (i32::from(srgb[px + c])
                            - i32::from(srgb_encode(albedo[c] * lambert)))
                        .abs();
                        worst = worst.max(diff);
                    }
                    checked[v][i] += 1;
                }
            }
        }
    }
    drop((renderer, host, shading));
    let messages = ctx.validation_log().take();
    println!(
        "wrote {out} ({W}x{H}, 4x MSAA, sRGB) on {}: interior pixels checked per view and instance {checked:?}, worst difference {worst} codes (allowed {TOLERANCE_CODES}), {} validation messages",
        ctx.describe(),
        messages.len()
    );
    if worst > TOLERANCE_CODES || checked.iter().flatten().any(|&n| n < 200) || !messages.is_empty()
    {
        return Err(format!(
            "wrong image: worst {worst} codes, coverage {checked:?}, validation {messages:?}"
        )
        .into());
    }
    Ok(())
}

/// The host's own objects: a 4x render pass with depth and a single-sample resolve target, its
/// framebuffer, the pipeline, a vertex buffer, a readback buffer, a command pool.
struct Host {
    device: ash::Device,
    images: Vec<(vk::Image, vk::ImageView, vk::DeviceMemory)>,
    buffers: Vec<(vk::Buffer, vk::DeviceMemory)>,
    pass: vk::RenderPass,
    framebuffer: vk::Framebuffer,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    pool: vk::CommandPool,
}

impl Host {
    fn new(
        ctx: &GpuContext,
        words: &[u32],
        set: vk::DescriptorSetLayout,
        vertices: &[u8],
    ) -> Res<Host> {
        let d = ctx.device().clone();
        let mut host = Host {
            device: d.clone(),
            images: vec![],
            buffers: vec![],
            pass: vk::RenderPass::null(),
            framebuffer: vk::Framebuffer::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            pool: vk::CommandPool::null(),
        };
        let att = |format, samples, final_layout| {
            vk::AttachmentDescription::default()
                .format(format)
                .samples(samples)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(final_layout)
        };
        let atts = [
            att(FORMAT, SAMPLES, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            att(
                vk::Format::D32_SFLOAT,
                SAMPLES,
                vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            ),
            att(
                FORMAT,
                vk::SampleCountFlags::TYPE_1,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            )
            .load_op(vk::AttachmentLoadOp::DONT_CARE),
        ];
        let r = |attachment, layout| [vk::AttachmentReference { attachment, layout }];
        let (color, depth, resolve) = (
            r(0, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            r(1, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
            r(2, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
        );
        let sub = [vk::SubpassDescription::default()
            .color_attachments(&color)
            .depth_stencil_attachment(&depth[0])
            .resolve_attachments(&resolve)];
        let dep = [vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
        // SAFETY (this and every block below): valid create infos on the context's device;
        // everything created is destroyed in `Drop`, after the queue is idle.
        unsafe {
            host.pass = d.create_render_pass(
                &vk::RenderPassCreateInfo::default()
                    .attachments(&atts)
                    .subpasses(&sub)
                    .dependencies(&dep),
                None,
            )?;
            let color_usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            let views = [
                host.image(ctx, FORMAT, SAMPLES, color_usage)?,
                host.image(
                    ctx,
                    vk::Format::D32_SFLOAT,
                    SAMPLES,
                    vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                )?,
                host.image(
                    ctx,
                    FORMAT,
                    vk::SampleCountFlags::TYPE_1,
                    color_usage | vk::ImageUsageFlags::TRANSFER_SRC,
                )?,
            ];
            host.framebuffer = d.create_framebuffer(
                &vk::FramebufferCreateInfo::default()
                    .render_pass(host.pass)
                    .attachments(&views)
                    .width(W)
                    .height(H)
                    .layers(1),
                None,
            )?;
            let sets = [set];
            let push = [vk::PushConstantRange {
                stage_flags: vk::ShaderStageFlags::VERTEX,
                offset: 0,
                size: 128,
            }];
            host.layout = d.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(&sets)
                    .push_constant_ranges(&push),
                None,
            )?;
            let module =
                d.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(words), None)?;
            let stages = [
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::VERTEX)
                    .module(module)
                    .name(c"vs"),
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(module)
                    .name(c"fs"),
            ];
            let binding = [vk::VertexInputBindingDescription {
                binding: 0,
                stride: 40,
                input_rate: vk::VertexInputRate::VERTEX,
            }];
            let attr = |location, format, offset| vk::VertexInputAttributeDescription {
                location,
                binding: 0,
                format,
                offset,
            };
            let vec3 = vk::Format::R32G32B32_SFLOAT;
            let attrs = [
                attr(0, vec3, 0),
                attr(1, vec3, 12),
                attr(2, vec3, 24),
                attr(3, vk::Format::R32_UINT, 36),
            ];
            let blend = [vk::PipelineColorBlendAttachmentState::default()
                .color_write_mask(vk::ColorComponentFlags::RGBA)];
            let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
            let pipeline = d.create_graphics_pipelines(
                vk::PipelineCache::null(),
                &[vk::GraphicsPipelineCreateInfo::default()
                    .stages(&stages)
                    .vertex_input_state(
                        &vk::PipelineVertexInputStateCreateInfo::default()
                            .vertex_binding_descriptions(&binding)
                            .vertex_attribute_descriptions(&attrs),
                    )
                    .input_assembly_state(
                        &vk::PipelineInputAssemblyStateCreateInfo::default()
                            .topology(vk::PrimitiveTopology::TRIANGLE_LIST),
                    )
                    .viewport_state(
                        &vk::PipelineViewportStateCreateInfo::default()
                            .viewport_count(1)
                            .scissor_count(1),
                    )
                    .rasterization_state(
                        &vk::PipelineRasterizationStateCreateInfo::default().line_width(1.0),
                    )
                    .multisample_state(
                        &vk::PipelineMultisampleStateCreateInfo::default()
                            .rasterization_samples(SAMPLES),
                    )
                    .depth_stencil_state(
                        &vk::PipelineDepthStencilStateCreateInfo::default()
                            .depth_test_enable(true)
                            .depth_write_enable(true)
                            .depth_compare_op(vk::CompareOp::LESS),
                    )
                    .color_blend_state(
                        &vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend),
                    )
                    .dynamic_state(
                        &vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic),
                    )
                    .layout(host.layout)
                    .render_pass(host.pass)],
                None,
            );
            d.destroy_shader_module(module, None);
            host.pipeline = pipeline.map_err(|(_, e)| e)?[0];
            host.buffer(
                ctx,
                vertices.len() as u64,
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )?;
            let memory = host.buffers[0].1;
            let map = d.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())?;
            std::ptr::copy_nonoverlapping(vertices.as_ptr(), map.cast(), vertices.len());
            d.unmap_memory(memory);
            host.buffer(
                ctx,
                u64::from(W * H * 4),
                vk::BufferUsageFlags::TRANSFER_DST,
            )?;
            host.pool = d.create_command_pool(
                &vk::CommandPoolCreateInfo::default().queue_family_index(ctx.queue_family_index()),
                None,
            )?;
        }
        Ok(host)
    }

    /// A `W x H` image with its own memory and a view; returns the view.
    unsafe fn image(
        &mut self,
        ctx: &GpuContext,
        format: vk::Format,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
    ) -> Res<vk::ImageView> {
        let d = &self.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: W,
                height: H,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(samples)
            .usage(usage);
        // SAFETY: as in `Host::new`.
        unsafe {
            let image = d.create_image(&info, None)?;
            let memory = allocate(
                ctx,
                d.get_image_memory_requirements(image),
                vk::MemoryPropertyFlags::empty(),
            )?;
            d.bind_image_memory(image, memory, 0)?;
            let aspect = if format == vk::Format::D32_SFLOAT {
                vk::ImageAspectFlags::DEPTH
            } else {
                vk::ImageAspectFlags::COLOR
            };
            let range = vk::ImageSubresourceRange {
                aspect_mask: aspect,
                base_mip_level: 0,
                level_count: 1,
                base_array_layer: 0,
                layer_count: 1,
            };
            let view = d.create_image_view(
                &vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(range),
                None,
            )?;
            self.images.push((image, view, memory));
            Ok(view)
        }
    }

    /// A host-visible buffer of `size` bytes.
    unsafe fn buffer(
        &mut self,
        ctx: &GpuContext,
        size: u64,
        usage: vk::BufferUsageFlags,
    ) -> Res<()> {
        let d = &self.device;
        // SAFETY: as in `Host::new`.
        unsafe {
            let buffer = d.create_buffer(
                &vk::BufferCreateInfo::default().size(size).usage(usage),
                None,
            )?;
            let host =
                vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
            let memory = allocate(ctx, d.get_buffer_memory_requirements(buffer), host)?;
            d.bind_buffer_memory(buffer, memory, 0)?;
            self.buffers.push((buffer, memory));
        }
        Ok(())
    }

    /// The host's command buffer, recording inside its render pass with its pipeline and
    /// vertex buffer bound.
    fn begin(&self, ctx: &GpuContext) -> Res<vk::CommandBuffer> {
        let d = &self.device;
        let clear = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: [0.02, 0.02, 0.03, 1.0],
                },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            },
            vk::ClearValue::default(),
        ];
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: vk::Extent2D {
                width: W,
                height: H,
            },
        };
        // SAFETY: as in `Host::new`; the command buffer is freed with the pool.
        unsafe {
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(self.pool)
                .command_buffer_count(1);
            let cmd = d.allocate_command_buffers(&alloc)?[0];
            d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())?;
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(self.pass)
                .framebuffer(self.framebuffer)
                .render_area(area)
                .clear_values(&clear);
            d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            d.cmd_bind_vertex_buffers(cmd, 0, &[self.buffers[0].0], &[0]);
            let _ = ctx;
            Ok(cmd)
        }
    }

    /// Ends the pass, copies the resolved image into the readback buffer, submits to the
    /// context's queue, waits, and returns the sRGB bytes.
    fn finish(&self, ctx: &GpuContext, cmd: vk::CommandBuffer) -> Res<Vec<u8>> {
        let d = &self.device;
        let (readback, memory) = self.buffers[1];
        let layers = vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        };
        let copy = vk::BufferImageCopy::default()
            .image_subresource(layers)
            .image_extent(vk::Extent3D {
                width: W,
                height: H,
                depth: 1,
            });
        // SAFETY: as in `Host::new`; the queue is idle when the buffer is read.
        unsafe {
            d.cmd_end_render_pass(cmd);
            d.cmd_copy_image_to_buffer(
                cmd,
                self.images[2].0,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback,
                &[copy],
            );
            d.end_command_buffer(cmd)?;
            let cmds = [cmd];
            d.queue_submit(
                ctx.queue(),
                &[vk::SubmitInfo::default().command_buffers(&cmds)],
                vk::Fence::null(),
            )?;
            d.queue_wait_idle(ctx.queue())?;
            let map = d.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())?;
            let bytes = std::slice::from_raw_parts(map.cast::<u8>(), (W * H * 4) as usize).to_vec();
            d.unmap_memory(memory);
            Ok(bytes)
        }
    }
}

/// Memory of a type `req` allows with `flags`.
fn allocate(
    ctx: &GpuContext,
    req: vk::MemoryRequirements,
    flags: vk::MemoryPropertyFlags,
) -> Res<vk::DeviceMemory> {
    // SAFETY: a plain query of the context's physical device.
    let props = unsafe {
        ctx.instance()
            .get_physical_device_memory_properties(ctx.physical_device())
    };
    let ty = (0..props.memory_type_count)
        .find(|&i| {
            req.memory_type_bits & (1 << i) != 0
                && props.memory_types[i as usize]
                    .property_flags
                    .contains(flags)
        })
        .ok_or("no memory type")?;
    let info = vk::MemoryAllocateInfo::default()
        .allocation_size(req.size)
        .memory_type_index(ty);
    // SAFETY: valid allocate info; freed in `Drop`.
    Ok(unsafe { ctx.device().allocate_memory(&info, None)? })
}

impl Drop for Host {
    fn drop(&mut self) {
        let d = &self.device;
        // SAFETY: the queue is idle (`finish` waited); null handles are ignored.
        unsafe {
            d.destroy_command_pool(self.pool, None);
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_framebuffer(self.framebuffer, None);
            d.destroy_render_pass(self.pass, None);
            for (image, view, memory) in self.images.drain(..) {
                d.destroy_image_view(view, None);
                d.destroy_image(image, None);
                d.free_memory(memory, None);
            }
            for (buffer, memory) in self.buffers.drain(..) {
                d.destroy_buffer(buffer, None);
                d.free_memory(memory, None);
            }
        }
    }
}
