//! The shading libraries inside a caller's own WGSL, at descriptor sets other than 0, beside
//! the caller's own set 0 (a camera uniform), translated by [`crate::compile_wgsl`]: the exact
//! library's fragments bit-equal to the built-in `fs_exact` and to the CPU exact filter of
//! the queries `fs_exact` filters, the hardware library's bit-equal to the built-in `fs_hw`.

use ash::vk;
use glam::{Mat4, Vec3};
use meshcolors::{Color, Filter, MipChain, TexelFormat, filter};

use super::common::with_context;
use super::scene::colored_sphere;
use crate::memory::{Buffer, Image, Location};
use crate::pipeline::{Bind, GraphicsPipeline, PassTarget, RasterState, Resource};
use crate::shader::{Spirv, Stage, compile};
use crate::{
    ExactShading, GpuContext, GpuPath, HardwareOptions, HardwareShading, RenderOptions, Renderer,
    ShadingOptions, compile_wgsl,
};

const W: u32 = 96;
const H: u32 = 96;

/// The caller's part of the exact shader: its own camera at set 0, its own vertex layout
/// (position, barycentrics, face), the library's lod and filter in the fragment stage.
const USER_EXACT: &str = "
struct Cam { view_proj: mat4x4<f32> }
@group(0) @binding(0) var<uniform> cam: Cam;
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) bary: vec3<f32>,
    @location(1) @interpolate(flat) face: u32,
}
@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) b: vec3<f32>, @location(2) f: u32) -> Out {
    var o: Out;
    o.clip = cam.view_proj * vec4<f32>(p, 1.0);
    o.bary = b;
    o.face = f;
    return o;
}
@fragment
fn fs(v: Out) -> @location(0) vec4<f32> {
    return mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary));
}
";

/// The same for the hardware library: the corner's 4D coordinate instead of barycentrics.
const USER_HARDWARE: &str = "
struct Cam { view_proj: mat4x4<f32> }
@group(0) @binding(0) var<uniform> cam: Cam;
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) coord: vec4<f32>,
    @location(1) @interpolate(flat) face: u32,
}
@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) c: vec4<f32>, @location(2) f: u32) -> Out {
    var o: Out;
    o.clip = cam.view_proj * vec4<f32>(p, 1.0);
    o.coord = c;
    o.face = f;
    return o;
}
@fragment
fn fs(v: Out) -> @location(0) vec4<f32> {
    return mc_sample_hardware(v.face, v.coord, mc_hardware_fragment_lod(v.face, v.coord));
}
";

fn camera() -> Mat4 {
    Mat4::perspective_rh(0.8, 1.0, 0.1, 10.0)
        * Mat4::look_at_rh(Vec3::new(0.4, 0.3, 2.6), Vec3::ZERO, Vec3::Y)
}

/// An icosphere with mixed resolutions (so faces minify to different levels).
fn sphere() -> (Vec<Vec3>, MipChain) {
    let (v, _, mc) = colored_sphere(2, &[8, 16, 4]).expect("sphere");
    (v, MipChain::build(&mc))
}

/// What the caller does with its module: the words of [`compile_wgsl`] (every entry point),
/// with the reflection this crate's pipeline builder reads for the named entry.
fn stage(src: &str, entry: &str, stage: Stage) -> Spirv {
    let words = compile_wgsl(src).expect("the caller's module translates");
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    Spirv {
        words,
        ..compile(src, entry, stage).expect("reflects")
    }
}

/// Draws `vertices` (per corner: position, 16-byte attribute, face) with the caller-style
/// `src` at `W x H` into an `R32G32B32A32_SFLOAT` target with depth, the shading's set at
/// `set`, and reads the pixels back.
fn user_draw(
    ctx: &GpuContext,
    src: &str,
    (index, layout, set): (u32, vk::DescriptorSetLayout, vk::DescriptorSet),
    vertices: &[u8],
    count: u32,
) -> Vec<Color> {
    let vs = stage(src, "vs", Stage::Vertex);
    let fs = stage(src, "fs", Stage::Fragment);
    let color = vk::Format::R32G32B32A32_SFLOAT;
    let depth = vk::Format::D32_SFLOAT;
    let state = RasterState {
        cull_mode: vk::CullModeFlags::NONE,
        depth_test: true,
        depth_write: true,
        depth_compare: vk::CompareOp::LESS,
        blend: None,
        samples: vk::SampleCountFlags::TYPE_1,
    };
    let target = PassTarget::Offscreen {
        color,
        depth: Some(depth),
    };
    let pipeline = GraphicsPipeline::with_state(ctx, (&vs, &fs), target, state, &[(index, layout)])
        .expect("pipeline with the shading's set layout");
    let image = Image::new(ctx, W, H, color, vk::ImageUsageFlags::COLOR_ATTACHMENT).unwrap();
    let zbuf = Image::new(
        ctx,
        W,
        H,
        depth,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    )
    .unwrap();
    let cam = Buffer::with_data(
        ctx,
        bytemuck::bytes_of(&camera()),
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        Location::Host,
    )
    .unwrap();
    let vb = Buffer::with_data(
        ctx,
        vertices,
        vk::BufferUsageFlags::VERTEX_BUFFER,
        Location::Device,
    )
    .unwrap();
    pipeline
        .draw_with(
            ctx,
            (&image, Some(&zbuf), [0.0; 4]),
            &[Bind::new(0, 0, Resource::Buffer(&cam))],
            &[(index, set)],
            Some(&vb),
            count,
        )
        .expect("draw");
    let raw = image
        .read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .unwrap();
    bytemuck::cast_slice::<u8, [f32; 4]>(&raw)
        .iter()
        .map(|c| Color::from_array(*c))
        .collect()
}

fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// Per corner of every face: position, the 16-byte attribute `attr(face, corner)`, face id.
fn corners(chain: &MipChain, positions: &[Vec3], attr: impl Fn(u32, usize) -> [f32; 4]) -> Vec<u8> {
    let topo = chain.topology();
    let mut out = Vec::new();
    for f in 0..topo.face_count() {
        for (c, v) in topo.face(f).into_iter().enumerate() {
            out.extend_from_slice(bytemuck::cast_slice(&positions[v as usize].to_array()));
            out.extend_from_slice(bytemuck::cast_slice(&attr(f, c)[..]));
            out.extend_from_slice(&f.to_le_bytes());
        }
    }
    out
}

#[test]
fn exact_library_in_a_callers_shader_is_fs_exact_and_the_cpu() {
    with_context(
        "exact_library_in_a_callers_shader_is_fs_exact_and_the_cpu",
        |ctx| {
            let (positions, chain) = sphere();
            for filter in [Filter::Trilinear, Filter::Nearest] {
                let options = ShadingOptions {
                    set: 1,
                    filter,
                    ..ShadingOptions::default()
                };
                let shading = ExactShading::new(ctx, &chain, options).expect("shading");
                assert_eq!(shading.face_count(), chain.topology().face_count());
                assert!(shading.wgsl().contains("@group(1)"));
                let src = format!("{}{USER_EXACT}", shading.wgsl());
                let eye = |_: u32, c: usize| {
                    let mut b = [0.0; 4];
                    b[c] = 1.0;
                    b
                };
                // The 16-byte attribute holds vec3 barycentrics and 4 padding bytes the vertex
                // layout does not have: build the 28-byte vertex of the caller's layout instead.
                let verts: Vec<u8> = corners(&chain, &positions, eye)
                    .chunks_exact(32)
                    .flat_map(|v| [&v[..24], &v[28..]].concat())
                    .collect();
                let count = chain.topology().face_count() * 3;
                let set = (1, shading.set_layout(), shading.descriptor_set());
                let ours = user_draw(ctx, &src, set, &verts, count);
                let renderer = Renderer::new(
                    ctx,
                    &chain,
                    &positions,
                    RenderOptions {
                        filter,
                        ..RenderOptions::default()
                    },
                )
                .unwrap();
                let builtin = renderer
                    .render_offscreen(W, H, camera(), Color::ZERO)
                    .unwrap();
                let queries = renderer.render_queries_offscreen(W, H, camera()).unwrap();
                let mut covered = 0;
                for (n, ((a, b), q)) in ours
                    .iter()
                    .zip(&builtin.pixels)
                    .zip(&queries.pixels)
                    .enumerate()
                {
                    assert_eq!(
                        bits(*a),
                        bits(*b),
                        "{filter:?} pixel {n}: {a} vs fs_exact {b}"
                    );
                    if let Some(q) = q {
                        let cpu = filter::sample(&chain, filter, q).unwrap();
                        assert_eq!(
                            bits(*a),
                            bits(cpu),
                            "{filter:?} pixel {n}: {a} vs CPU {cpu}"
                        );
                        covered += 1;
                    }
                }
                // The sphere covers a good part of the frame (radius 1 at distance ~2.7).
                assert!(covered > (W * H / 5) as usize, "{covered} pixels covered");
                eprintln!("{filter:?}: {covered} covered pixels bit-equal to fs_exact and the CPU");
            }
        },
    );
}

#[test]
fn hardware_library_in_a_callers_shader_is_fs_hw() {
    with_context("hardware_library_in_a_callers_shader_is_fs_hw", |ctx| {
        let (positions, chain) = sphere();
        let format = TexelFormat::Rgba16Float;
        for filter in [Filter::Trilinear, Filter::Linear] {
            let options = ShadingOptions {
                set: 2,
                filter,
                ..ShadingOptions::default()
            };
            let hw = HardwareOptions::default();
            let shading = HardwareShading::new(ctx, &chain, format, hw, options).expect("shading");
            let src = format!("{}{USER_HARDWARE}", shading.wgsl());
            let verts = corners(&chain, &positions, |f, c| {
                shading.corner_coords(f).expect("face in range")[c]
            });
            let count = chain.topology().face_count() * 3;
            let set = (2, shading.set_layout(), shading.descriptor_set());
            let ours = user_draw(ctx, &src, set, &verts, count);
            let renderer = Renderer::new(
                ctx,
                &chain,
                &positions,
                RenderOptions {
                    path: GpuPath::Hardware(format),
                    filter,
                    hardware: hw,
                    ..RenderOptions::default()
                },
            )
            .unwrap();
            let builtin = renderer
                .render_offscreen(W, H, camera(), Color::ZERO)
                .unwrap();
            let coords = renderer.render_coords_offscreen(W, H, camera()).unwrap();
            let mut covered = 0;
            for (n, (a, b)) in ours.iter().zip(&builtin.pixels).enumerate() {
                assert_eq!(bits(*a), bits(*b), "{filter:?} pixel {n}: {a} vs fs_hw {b}");
                covered += usize::from(coords.pixels[n].is_some());
            }
            assert!(covered > (W * H / 5) as usize, "{covered} pixels covered");
            eprintln!("{filter:?}: {covered} covered pixels bit-equal to fs_hw");
        }
    });
}

#[test]
fn shading_sets_past_the_device_limit_are_unsupported() {
    with_context(
        "shading_sets_past_the_device_limit_are_unsupported",
        |ctx| {
            let (_, chain) = sphere();
            let set = ctx.limits().max_bound_descriptor_sets;
            let options = ShadingOptions {
                set,
                ..ShadingOptions::default()
            };
            let e = ExactShading::new(ctx, &chain, options).unwrap_err();
            assert!(matches!(e, meshcolors::Error::Unsupported(_)), "{e}");
            let e = HardwareShading::new(
                ctx,
                &chain,
                TexelFormat::Rgba16Float,
                HardwareOptions::default(),
                options,
            )
            .unwrap_err();
            assert!(matches!(e, meshcolors::Error::Unsupported(_)), "{e}");
        },
    );
}
