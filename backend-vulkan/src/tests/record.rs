//! [`Renderer::record`] into a caller's render pass and command buffer: two views (the halves
//! of one target) and two instances, bit-equal to the offscreen renders of the same matrices;
//! the typed errors of the recording API.

use ash::vk;
use glam::{Mat4, Vec3};
use meshcolors::{Color, Error, MipChain};

use super::common::with_context;
use super::scene::colored_sphere;
use crate::memory::Image;
use crate::{GpuContext, Instance, RenderOptions, RenderTarget, Renderer, View};

const W: u32 = 64;
const H: u32 = 48;
const COLOR: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
const DEPTH: vk::Format = vk::Format::D32_SFLOAT;
/// No fragment writes `w = -1` (the colors' alpha is 1).
const CLEAR: Color = Color::new(0.0, 0.0, 0.0, -1.0);

/// The caller's render pass: one color and one depth attachment of `samples` samples, cleared,
/// the color left in `TRANSFER_SRC_OPTIMAL` for the readback.
fn render_pass(ctx: &GpuContext, samples: vk::SampleCountFlags) -> vk::RenderPass {
    let att = |format, layout| {
        vk::AttachmentDescription::default()
            .format(format)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(layout)
    };
    let atts = [
        att(COLOR, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
        att(DEPTH, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
    ];
    let color = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let sub = [vk::SubpassDescription::default()
        .color_attachments(&color)
        .depth_stencil_attachment(&depth)];
    let dep = [vk::SubpassDependency::default()
        .src_subpass(0)
        .dst_subpass(vk::SUBPASS_EXTERNAL)
        .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
        .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
        .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
        .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&atts)
        .subpasses(&sub)
        .dependencies(&dep);
    // SAFETY: a valid create info; destroyed by the test.
    unsafe { ctx.device().create_render_pass(&info, None) }.expect("render pass")
}

fn cameras() -> [View; 2] {
    let proj = Mat4::perspective_rh(0.9, (W / 2) as f32 / H as f32, 0.1, 20.0);
    [
        View::new(proj * Mat4::look_at_rh(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y)),
        View::new(proj * Mat4::look_at_rh(Vec3::new(0.8, 1.5, 4.5), Vec3::ZERO, Vec3::Y)),
    ]
}

fn instances() -> [Instance; 2] {
    [
        Instance::new(Mat4::from_translation(Vec3::new(-1.1, 0.0, 0.0))),
        Instance::new(Mat4::from_scale_rotation_translation(
            Vec3::splat(0.6),
            glam::Quat::from_rotation_z(0.7),
            Vec3::new(1.2, 0.1, -0.5),
        )),
    ]
}

fn sphere() -> (Vec<Vec3>, MipChain) {
    let (v, _, mc) = colored_sphere(1, &[8, 4]).expect("sphere");
    (v, MipChain::build(&mc))
}

fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// Records both prepared views into one command buffer (one render pass instance and target
/// each, at the window coordinates of the offscreen renders: a viewport offset would change
/// the rasterizer's rounding, not the renderer's) and reads the targets back.
fn record_views(ctx: &GpuContext, renderer: &Renderer, pass: vk::RenderPass) -> Vec<Vec<Color>> {
    let d = ctx.device();
    let targets: Vec<(Image, Image, vk::Framebuffer)> = (0..2)
        .map(|_| {
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            let color = Image::new(ctx, W, H, COLOR, usage).unwrap();
            let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
            let depth = Image::new(ctx, W, H, DEPTH, usage).unwrap();
            let views = [color.view, depth.view];
            let fb_info = vk::FramebufferCreateInfo::default()
                .render_pass(pass)
                .attachments(&views)
                .width(W)
                .height(H)
                .layers(1);
            // SAFETY: the views match the render pass; destroyed below.
            let fb = unsafe { d.create_framebuffer(&fb_info, None) }.unwrap();
            (color, depth, fb)
        })
        .collect();
    let clears = [
        vk::ClearValue {
            color: vk::ClearColorValue {
                float32: CLEAR.to_array(),
            },
        },
        vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        },
    ];
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: W,
            height: H,
        },
    };
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: W as f32,
        height: H as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    ctx.submit(|cmd| {
        for (v, (_, _, fb)) in targets.iter().enumerate() {
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(pass)
                .framebuffer(*fb)
                .render_area(area)
                .clear_values(&clears);
            // SAFETY: `cmd` records inside the pass with viewport and scissor set; the
            // renderer outlives the submission, which `submit` waits for.
            unsafe {
                d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
                d.cmd_set_viewport(cmd, 0, &[viewport]);
                d.cmd_set_scissor(cmd, 0, &[area]);
                renderer.record(cmd, v)?;
                d.cmd_end_render_pass(cmd);
            }
        }
        Ok(())
    })
    .unwrap();
    targets
        .into_iter()
        .map(|(color, _, fb)| {
            // SAFETY: the submission completed.
            unsafe { d.destroy_framebuffer(fb, None) };
            let raw = color
                .read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .unwrap();
            bytemuck::cast_slice::<u8, [f32; 4]>(&raw)
                .iter()
                .map(|c| Color::from_array(*c))
                .collect()
        })
        .collect()
}

#[test]
fn recorded_views_and_instances_are_the_offscreen_renders() {
    with_context(
        "recorded_views_and_instances_are_the_offscreen_renders",
        |ctx| {
            let (positions, chain) = sphere();
            let options = RenderOptions {
                ..RenderOptions::default()
            };
            let mut renderer = Renderer::new(ctx, &chain, &positions, options).unwrap();
            let pass = render_pass(ctx, vk::SampleCountFlags::TYPE_1);
            let cameras = cameras();
            let instances = instances();
            // SAFETY: a valid render pass of this device; nothing recorded is pending.
            unsafe {
                renderer.set_render_pass(pass, 0).unwrap();
                renderer.prepare(&cameras, &instances).unwrap();
            }
            let recorded = record_views(ctx, &renderer, pass);
            for (v, camera) in cameras.iter().enumerate() {
                // The instances, each alone offscreen with the matrix `prepare` multiplies; they
                // do not overlap on screen, so the frame is whichever drew.
                let alone: Vec<_> = instances
                    .iter()
                    .map(|m| {
                        renderer
                            .render_offscreen(W, H, camera.view_proj * m.model, CLEAR)
                            .unwrap()
                    })
                    .collect();
                let mut drawn = [0; 2];
                for y in 0..H {
                    for x in 0..W {
                        let got = recorded[v][(y * W + x) as usize];
                        let a = alone[0].get(x, y).unwrap();
                        let b = alone[1].get(x, y).unwrap();
                        assert!(
                            a.w < 0.0 || b.w < 0.0,
                            "view {v} ({x}, {y}): the instances overlap"
                        );
                        let want = if a.w >= 0.0 { a } else { b };
                        assert_eq!(
                            bits(got),
                            bits(want),
                            "view {v} ({x}, {y}): {got} vs {want}"
                        );
                        drawn[0] += usize::from(a.w >= 0.0);
                        drawn[1] += usize::from(b.w >= 0.0);
                    }
                }
                assert!(
                    drawn.iter().all(|&n| n > 50),
                    "view {v}: pixels per instance {drawn:?}"
                );
                eprintln!("view {v}: {drawn:?} pixels per instance, bit-equal to offscreen");
            }
            // The same counts again, the cameras swapped: rewritten in place, and recorded anew.
            // SAFETY: nothing recorded is pending (`record_views` waited).
            unsafe {
                renderer
                    .prepare(&[cameras[1], cameras[0]], &instances)
                    .unwrap();
            }
            let swapped = record_views(ctx, &renderer, pass);
            assert!(swapped[0] == recorded[1] && swapped[1] == recorded[0]);
            assert!(recorded[0] != recorded[1], "the views differ");
            // SAFETY: nothing recorded is pending.
            unsafe { ctx.device().destroy_render_pass(pass, None) };
        },
    );
}

#[test]
fn recording_errors_are_typed() {
    with_context("recording_errors_are_typed", |ctx| {
        let (positions, chain) = sphere();
        let mut renderer =
            Renderer::new(ctx, &chain, &positions, RenderOptions::default()).unwrap();
        // SAFETY: nothing is recorded (every call fails before recording); the render pass
        // is valid.
        unsafe {
            let e = renderer
                .prepare(&[View::new(Mat4::IDENTITY)], &[Instance::IDENTITY])
                .unwrap_err();
            assert!(matches!(e, Error::Unsupported(_)), "{e}");
            let e = renderer.record(vk::CommandBuffer::null(), 0).unwrap_err();
            assert!(matches!(e, Error::Unsupported(_)), "{e}");
            let pass = render_pass(ctx, vk::SampleCountFlags::TYPE_1);
            renderer.set_render_pass(pass, 0).unwrap();
            let nan = Mat4::from_cols_array(&[f32::NAN; 16]);
            let e = renderer
                .prepare(&[View::new(Mat4::IDENTITY)], &[Instance::new(nan)])
                .unwrap_err();
            assert!(matches!(e, Error::NonFinite { index: 0, .. }), "{e}");
            let off = View::new(Mat4::IDENTITY).with_viewport(0.0, f32::NAN, 8.0, 8.0);
            let e = renderer.prepare(&[View::new(Mat4::IDENTITY), off], &[Instance::IDENTITY]);
            assert!(matches!(e, Err(Error::NonFinite { index: 1, .. })), "{e:?}");
            renderer
                .prepare(&[View::new(Mat4::IDENTITY)], &[Instance::IDENTITY])
                .unwrap();
            let e = renderer.record(vk::CommandBuffer::null(), 1).unwrap_err();
            assert!(matches!(e, Error::Backend(_)), "{e}");
            ctx.device().destroy_render_pass(pass, None);
        }
        let three = RenderOptions {
            target: RenderTarget::default().with_samples(3),
            ..RenderOptions::default()
        };
        let e = Renderer::new(ctx, &chain, &positions, three).unwrap_err();
        assert!(matches!(e, Error::Unsupported(_)), "{e}");
        let four = RenderOptions {
            target: RenderTarget::default().with_samples(4),
            ..RenderOptions::default()
        };
        // Four samples: every Vulkan device has them for color and depth attachments.
        let r = Renderer::new(ctx, &chain, &positions, four).unwrap();
        let e = r
            .render_offscreen(8, 8, Mat4::IDENTITY, Color::ZERO)
            .unwrap_err();
        assert!(matches!(e, Error::Unsupported(_)), "{e}");
    });
}

/// A 4x multisampled render pass resolving into a single-sample target: color and depth of
/// four samples, the resolve left in `TRANSFER_SRC_OPTIMAL`.
fn msaa_render_pass(ctx: &GpuContext) -> vk::RenderPass {
    let four = vk::SampleCountFlags::TYPE_4;
    let att = |format, samples, load, layout| {
        vk::AttachmentDescription::default()
            .format(format)
            .samples(samples)
            .load_op(load)
            .store_op(vk::AttachmentStoreOp::STORE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(layout)
    };
    let clear = vk::AttachmentLoadOp::CLEAR;
    let atts = [
        att(
            COLOR,
            four,
            clear,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        ),
        att(
            DEPTH,
            four,
            clear,
            vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        ),
        att(
            COLOR,
            vk::SampleCountFlags::TYPE_1,
            vk::AttachmentLoadOp::DONT_CARE,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        ),
    ];
    let r = |attachment, layout| [vk::AttachmentReference { attachment, layout }];
    let color = r(0, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    let depth = r(1, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    let resolve = r(2, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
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
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&atts)
        .subpasses(&sub)
        .dependencies(&dep);
    // SAFETY: a valid create info; destroyed by the test.
    unsafe { ctx.device().create_render_pass(&info, None) }.expect("render pass")
}

/// Recorded at 4 samples into a caller's multisampled pass and resolved: a pixel whose 3x3
/// neighbourhood's centres lie on one face (so, the face being convex, all its samples do)
/// is the single-sample offscreen render's color (the fragment shader runs once per pixel, at
/// its centre, and a resolve of four equal samples is that sample), up to the interpolation's
/// rounding: lavapipe's 4x rasterizer evaluates the barycentrics a few ULPs away from its 1x
/// one (measured: 12 of 610 interior pixels bit-equal, the worst channel 1.2e-6 off), which
/// the bound [`msaa_tolerance`] covers; pixels on the silhouette are mixed with the background.
/// The largest per-channel difference a barycentric (and lod) rounding of 16 ULPs (`2^-20`
/// relative) makes in a color of the chain (channels in `[0, 1]`): the linear filter has slope
/// at most `2 R` per unit of barycentric on the finest level `R`, the level blend at most 1
/// per unit of lod, and a lod moves by the log2 of a relative derivative error (`/ ln 2`).
fn msaa_tolerance(chain: &MipChain) -> f32 {
    let r = (0..chain.topology().face_count())
        .map(|f| chain.resolution(f).get())
        .max()
        .unwrap_or(1) as f32;
    (2.0 * r + std::f32::consts::LOG2_E) * 2f32.powi(-20)
}

#[test]
fn four_samples_recorded_are_the_single_sample_render_inside_faces() {
    with_context(
        "four_samples_recorded_are_the_single_sample_render_inside_faces",
        |ctx| {
            let (positions, chain) = sphere();
            let four = vk::SampleCountFlags::TYPE_4;
            let options = RenderOptions {
                target: RenderTarget::default().with_samples(4),
                ..RenderOptions::default()
            };
            let mut renderer = Renderer::new(ctx, &chain, &positions, options).unwrap();
            let single = Renderer::new(ctx, &chain, &positions, RenderOptions::default()).unwrap();
            let pass = msaa_render_pass(ctx);
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            let color = Image::multisampled(ctx, (W, H), COLOR, usage, four).unwrap();
            let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
            let depth = Image::multisampled(ctx, (W, H), DEPTH, usage, four).unwrap();
            let resolved =
                Image::new(ctx, W, H, COLOR, vk::ImageUsageFlags::COLOR_ATTACHMENT).unwrap();
            let views = [color.view, depth.view, resolved.view];
            let fb_info = vk::FramebufferCreateInfo::default()
                .render_pass(pass)
                .attachments(&views)
                .width(W)
                .height(H)
                .layers(1);
            let d = ctx.device();
            // SAFETY: the views match the render pass; destroyed below.
            let fb = unsafe { d.create_framebuffer(&fb_info, None) }.unwrap();
            // Close enough for the sphere to fill most of the frame.
            let proj = Mat4::perspective_rh(0.9, W as f32 / H as f32, 0.1, 20.0);
            let eye = Mat4::look_at_rh(Vec3::new(0.3, 0.2, 2.4), Vec3::ZERO, Vec3::Y);
            let view = View::new(proj * eye).with_viewport(0.0, 0.0, W as f32, H as f32);
            // SAFETY: a valid render pass of this device; nothing recorded is pending.
            unsafe {
                renderer.set_render_pass(pass, 0).unwrap();
                renderer.prepare(&[view], &[Instance::IDENTITY]).unwrap();
            }
            let clears = [
                vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: CLEAR.to_array(),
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
            ctx.submit(|cmd| {
                let begin = vk::RenderPassBeginInfo::default()
                    .render_pass(pass)
                    .framebuffer(fb)
                    .render_area(area)
                    .clear_values(&clears);
                // SAFETY: `cmd` records inside the pass; the view sets the viewport, the
                // scissor is set here; `submit` waits.
                unsafe {
                    d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
                    d.cmd_set_scissor(cmd, 0, &[area]);
                    renderer.record(cmd, 0)?;
                    d.cmd_end_render_pass(cmd);
                }
                Ok(())
            })
            .unwrap();
            let raw = resolved
                .read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .unwrap();
            let got: Vec<Color> = bytemuck::cast_slice::<u8, [f32; 4]>(&raw)
                .iter()
                .map(|c| Color::from_array(*c))
                .collect();
            let one = single
                .render_offscreen(W, H, view.view_proj, CLEAR)
                .unwrap();
            let faces = single
                .render_queries_offscreen(W, H, view.view_proj)
                .unwrap();
            let tol = msaa_tolerance(&chain);
            let (mut inside, mut equal, mut worst, mut mixed) = (0, 0, 0f32, 0);
            for y in 1..H - 1 {
                for x in 1..W - 1 {
                    let n = (y * W + x) as usize;
                    let face = faces.get(x, y).map(|q| q.face);
                    let interior = face.is_some()
                        && (0..9).all(|k| {
                            faces.get(x + k % 3 - 1, y + k / 3 - 1).map(|q| q.face) == face
                        });
                    if interior {
                        let d = (got[n] - one.pixels[n]).abs().max_element();
                        assert!(
                            d <= tol,
                            "({x}, {y}): {} vs {}, {d} > {tol}",
                            got[n],
                            one.pixels[n]
                        );
                        worst = worst.max(d);
                        equal += usize::from(bits(got[n]) == bits(one.pixels[n]));
                        inside += 1;
                    } else if face.is_some() != faces.get(x + 1, y).is_some() {
                        // A silhouette edge: 4 samples mix face and background.
                        mixed += usize::from(got[n].w > -1.0 && got[n].w < 1.0);
                    }
                }
            }
            assert!(inside > 300, "{inside} interior pixels");
            assert!(
                mixed > 10,
                "{mixed} silhouette pixels mixed with the background"
            );
            eprintln!(
                "4x: {inside} interior pixels within {tol:e} of 1x ({equal} bit-equal, worst \
                 {worst:e}), {mixed} silhouette pixels mixed"
            );
            // SAFETY: the submission completed.
            unsafe {
                d.destroy_framebuffer(fb, None);
                d.destroy_render_pass(pass, None);
            }
        },
    );
}

/// A layout transition of a whole one-mip, one-layer `image`.
fn transition(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    image: &Image,
    aspect: vk::ImageAspectFlags,
    (old, new): (vk::ImageLayout, vk::ImageLayout),
    (src, dst): (vk::PipelineStageFlags, vk::PipelineStageFlags),
    (src_access, dst_access): (vk::AccessFlags, vk::AccessFlags),
) {
    let barrier = vk::ImageMemoryBarrier::default()
        .old_layout(old)
        .new_layout(new)
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw)
        .subresource_range(vk::ImageSubresourceRange {
            aspect_mask: aspect,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        });
    // SAFETY: `cmd` is recording outside a render pass; the image is alive.
    unsafe {
        d.cmd_pipeline_barrier(
            cmd,
            src,
            dst,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[barrier],
        );
    }
}

/// Recorded inside the caller's dynamic rendering (`VK_KHR_dynamic_rendering`, which a headless
/// context enables where the device has it: lavapipe does): two instances, bit-equal to the
/// offscreen renders of the same matrices. Without dynamic rendering on the device,
/// `set_dynamic_rendering` is `Unsupported`.
#[test]
fn recorded_in_dynamic_rendering_is_the_offscreen_render() {
    with_context(
        "recorded_in_dynamic_rendering_is_the_offscreen_render",
        |ctx| {
            let (positions, chain) = sphere();
            let mut renderer =
                Renderer::new(ctx, &chain, &positions, RenderOptions::default()).unwrap();
            if !ctx.dynamic_rendering() {
                assert!(
                    !ctx.info().name.starts_with("llvmpipe"),
                    "lavapipe has VK_KHR_dynamic_rendering"
                );
                // SAFETY: nothing is recorded.
                let e = unsafe { renderer.set_dynamic_rendering(COLOR) }.unwrap_err();
                assert!(matches!(e, Error::Unsupported(_)), "{e}");
                return;
            }
            let view = cameras()[0];
            let instances = instances();
            // SAFETY: nothing recorded is pending.
            unsafe {
                renderer.set_dynamic_rendering(COLOR).unwrap();
                renderer.prepare(&[view], &instances).unwrap();
            }
            let color =
                Image::new(ctx, W, H, COLOR, vk::ImageUsageFlags::COLOR_ATTACHMENT).unwrap();
            let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
            let depth = Image::new(ctx, W, H, DEPTH, usage).unwrap();
            let d = ctx.device();
            let khr = ash::khr::dynamic_rendering::Device::new(ctx.instance(), d);
            let area = vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: vk::Extent2D {
                    width: W,
                    height: H,
                },
            };
            let color_att = [vk::RenderingAttachmentInfo::default()
                .image_view(color.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: CLEAR.to_array(),
                    },
                })];
            let depth_att = vk::RenderingAttachmentInfo::default()
                .image_view(depth.view)
                .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                });
            let rendering = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&color_att)
                .depth_attachment(&depth_att);
            let viewport = vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: W as f32,
                height: H as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            let top = vk::PipelineStageFlags::TOP_OF_PIPE;
            let color_out = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
            let tests = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
                | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
            let none = vk::AccessFlags::empty();
            let undefined = vk::ImageLayout::UNDEFINED;
            ctx.submit(|cmd| {
                transition(
                    d,
                    cmd,
                    &color,
                    vk::ImageAspectFlags::COLOR,
                    (undefined, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
                    (top, color_out),
                    (none, vk::AccessFlags::COLOR_ATTACHMENT_WRITE),
                );
                transition(
                    d,
                    cmd,
                    &depth,
                    vk::ImageAspectFlags::DEPTH,
                    (undefined, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
                    (top, tests),
                    (none, vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE),
                );
                // SAFETY: `cmd` records; the attachments are in the layouts named; the renderer
                // outlives the submission, which `submit` waits for.
                unsafe {
                    khr.cmd_begin_rendering(cmd, &rendering);
                    d.cmd_set_viewport(cmd, 0, &[viewport]);
                    d.cmd_set_scissor(cmd, 0, &[area]);
                    renderer.record(cmd, 0)?;
                    khr.cmd_end_rendering(cmd);
                }
                transition(
                    d,
                    cmd,
                    &color,
                    vk::ImageAspectFlags::COLOR,
                    (
                        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ),
                    (color_out, vk::PipelineStageFlags::TRANSFER),
                    (
                        vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                        vk::AccessFlags::TRANSFER_READ,
                    ),
                );
                Ok(())
            })
            .unwrap();
            let raw = color
                .read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .unwrap();
            let got: Vec<Color> = bytemuck::cast_slice::<u8, [f32; 4]>(&raw)
                .iter()
                .map(|c| Color::from_array(*c))
                .collect();
            let alone: Vec<_> = instances
                .iter()
                .map(|m| {
                    renderer
                        .render_offscreen(W, H, view.view_proj * m.model, CLEAR)
                        .unwrap()
                })
                .collect();
            let mut drawn = [0; 2];
            for (n, g) in got.iter().enumerate() {
                let (a, b) = (alone[0].pixels[n], alone[1].pixels[n]);
                assert!(a.w < 0.0 || b.w < 0.0, "pixel {n}: the instances overlap");
                let want = if a.w >= 0.0 { a } else { b };
                assert_eq!(bits(*g), bits(want), "pixel {n}: {g} vs {want}");
                drawn[0] += usize::from(a.w >= 0.0);
                drawn[1] += usize::from(b.w >= 0.0);
            }
            assert!(
                drawn.iter().all(|&n| n > 50),
                "pixels per instance {drawn:?}"
            );
            eprintln!("dynamic rendering: {drawn:?} pixels per instance, bit-equal to offscreen");
        },
    );
}
