//! The shading libraries inside a caller's own shaders, at a group other than 0: the exact one
//! ([`ExactShading`], `meshcolors_gpu::shaders::exact_library`), its sampling against the CPU exact
//! filter and the built-in exact path and its fragment shading against the built-in
//! `fs_exact`; the hardware one ([`HardwareShading`], `hardware_library`), its fragment shading
//! against the built-in `fs_hw`.

mod common;

use common::{Rng, f32_target_or_skip, gpu, grid_mesh, random_queries};
use glam::{Mat4, Vec3};
use meshcolors::{Color, Error, Filter, MipChain, Query, Sampler, TexelFormat, filter};
use meshcolors_gpu::{filter_code, finite_lods};
use meshcolors_wgpu::{
    ExactShading, GpuContext, GpuPath, HardwareOptions, HardwareShading, RenderOptions,
    RenderTarget, Renderer, SamplerOptions, ShadingOptions, WgpuSampler,
};

/// The caller's compute shader: its own query struct and bindings in group 0, the library in
/// group 1. Writes `mc_sample_exact` (the bind group's filter) and `mc_sample_exact_with` (the
/// filter of the dispatch's uniform) side by side.
const COMPUTE: &str = "
struct Q { face: u32, b0: f32, b1: f32, b2: f32, lod: f32 }
@group(0) @binding(0) var<storage, read> qs: array<Q>;
@group(0) @binding(1) var<storage, read_write> res: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> mode: vec4<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = id.x;
    if (n >= arrayLength(&qs)) {
        return;
    }
    let q = qs[n];
    let b = vec3<f32>(q.b0, q.b1, q.b2);
    res[2u * n] = mc_sample_exact(q.face, b, q.lod);
    res[2u * n + 1u] = mc_sample_exact_with(q.face, b, q.lod, mode.x);
}
";

fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// The software drivers of the CI passes (lavapipe, llvmpipe GL, SwiftShader), where the
/// exact path is bit-equal to the CPU (measured: every query of these tests); a hardware GPU's
/// fused multiply-adds and division may differ from the CPU, never from the built-in path.
fn bit_exact_driver(ctx: &GpuContext) -> bool {
    let name = &ctx.adapter_info().name;
    name.contains("llvmpipe") || name.contains("SwiftShader")
}

/// Per query, the two results of the caller's compute shader (the library's bind group at
/// `group`).
fn dispatch(
    ctx: &GpuContext,
    (group, bind_group): (u32, &wgpu::BindGroup),
    pipeline: &wgpu::ComputePipeline,
    queries: &[Query],
    f: Filter,
) -> Vec<[Color; 2]> {
    let d = ctx.device();
    let out_bytes = queries.len() as u64 * 32;
    let (enc, readback) = ctx
        .scoped("shading dispatch", || {
            let storage = wgpu::BufferUsages::STORAGE;
            let qs = ctx.buffer_with_data("queries", bytemuck::cast_slice(queries), storage);
            let mode = ctx.buffer_with_data(
                "mode",
                bytemuck::cast_slice(&[filter_code(f), 0, 0, 0]),
                wgpu::BufferUsages::UNIFORM,
            );
            let out = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("out"),
                size: out_bytes,
                usage: storage | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let readback = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: out_bytes,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            let own = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("caller's group"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: qs.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: out.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: mode.as_entire_binding(),
                    },
                ],
            });
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &own, &[]);
                pass.set_bind_group(group, bind_group, &[]);
                pass.dispatch_workgroups((queries.len() as u32).div_ceil(64), 1, 1);
            }
            enc.copy_buffer_to_buffer(&out, 0, &readback, 0, out_bytes);
            (enc, readback)
        })
        .unwrap();
    ctx.submit_and_wait("shading dispatch", enc).unwrap();
    let bytes = ctx.read_buffer(&readback, out_bytes).unwrap();
    let colors: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
    colors
        .chunks_exact(2)
        .map(|p| [Color::from_array(p[0]), Color::from_array(p[1])])
        .collect()
}

/// `mc_sample_exact` and `mc_sample_exact_with`, called from a caller's compute shader with the
/// library at group 1, give the built-in exact path's bits for every query and filter on every
/// device (the same shader text, the same device), and on the CI's software drivers the CPU
/// exact filter's.
#[test]
fn shading_library_samples_bit_equal_to_the_exact_path_and_the_cpu() {
    let name = "shading_library_samples_bit_equal_to_the_exact_path_and_the_cpu";
    let Some(g) = gpu(name) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let options = ShadingOptions {
        group: 1,
        visibility: wgpu::ShaderStages::COMPUTE,
        ..ShadingOptions::default()
    };
    let mut shading = ExactShading::new(ctx.device(), ctx.queue(), &chain, options).unwrap();
    assert_eq!(shading.face_count(), chain.topology().face_count());
    let src = format!("{}{COMPUTE}", shading.wgsl());
    let pipeline = compute_pipeline(ctx, src, shading.layout());
    let mut rng = Rng(31);
    let qs = random_queries(&mut rng, chain.topology().face_count(), 20_000);
    // WGSL may assume no infinities: the same finite lods the samplers upload.
    let gpu_qs = finite_lods(&qs);
    let mut builtin = WgpuSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
    let exact_driver = bit_exact_driver(ctx);
    for f in Filter::ALL {
        shading.set_filter(ctx.queue(), f);
        let bound = (shading.group(), shading.bind_group());
        let got = dispatch(ctx, bound, &pipeline, &gpu_qs, f);
        let mut want = vec![Color::splat(f32::NAN); qs.len()];
        builtin.sample(f, &qs, &mut want).unwrap();
        let mut cpu_equal = 0;
        for ((q, [a, b]), w) in qs.iter().zip(&got).zip(&want) {
            assert_eq!(bits(*a), bits(*w), "{f:?} {q:?}: mc_sample_exact");
            assert_eq!(bits(*b), bits(*w), "{f:?} {q:?}: mc_sample_exact_with");
            let cpu = filter::sample(&chain, f, q).unwrap();
            cpu_equal += usize::from(bits(*a) == bits(cpu));
            if exact_driver {
                assert_eq!(bits(*a), bits(cpu), "{f:?} {q:?}: against the CPU");
            }
        }
        eprintln!(
            "shading library {}: {} queries equal to the exact path, {cpu_equal} bit-equal to the CPU on {}",
            f.name(),
            qs.len(),
            ctx.describe()
        );
    }
}

/// The caller's compute pipeline: `src` (entry point `main`) with its own group 0 (queries,
/// results, a uniform) and `library` at group 1.
fn compute_pipeline(
    ctx: &GpuContext,
    src: String,
    library: &wgpu::BindGroupLayout,
) -> wgpu::ComputePipeline {
    ctx.scoped("caller's compute pipeline", || {
        let d = ctx.device();
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("caller's shader"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let mut uniform = storage(2, true);
        uniform.ty = wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let own = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("caller's group"),
            entries: &[storage(0, true), storage(1, false), uniform],
        });
        let layout = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("caller's layout"),
            bind_group_layouts: &[Some(&own), Some(library)],
            immediate_size: 0,
        });
        d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("caller's pipeline"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        })
    })
    .unwrap()
}

/// The caller's compute shader for the hardware library (group 1): `mc_sample_hardware_bary`,
/// and the face count and clamped face id beside it. (`mode` is the caller's group's, unused.)
const COMPUTE_HW: &str = "
struct Q { face: u32, b0: f32, b1: f32, b2: f32, lod: f32 }
@group(0) @binding(0) var<storage, read> qs: array<Q>;
@group(0) @binding(1) var<storage, read_write> res: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> mode: vec4<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = id.x;
    if (n >= arrayLength(&qs)) {
        return;
    }
    let q = qs[n];
    res[2u * n] = mc_sample_hardware_bary(q.face, vec3<f32>(q.b0, q.b1, q.b2), q.lod);
    let count = f32(mc_hardware_face_count());
    res[2u * n + 1u] = vec4<f32>(count, f32(mc_hardware_valid_face(q.face)), f32(mode.y), 0.0);
}
";

/// `mc_sample_hardware_bary`, called from a caller's compute shader with the library at group
/// 1, gives the built-in hardware sampler's (`cs_sample_hw`'s) bits for every query, filter
/// and the two formats every device filters (the same text on the same device); a face id
/// past the last is clamped to it.
#[test]
fn hardware_shading_library_samples_bit_equal_to_the_hardware_path() {
    let name = "hardware_shading_library_samples_bit_equal_to_the_hardware_path";
    let Some(g) = gpu(name) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let faces = chain.topology().face_count();
    let mut rng = Rng(47);
    // The same finite lods on both sides (the sampler passes its queries' lods as they are).
    let raw = random_queries(&mut rng, faces, 10_000);
    let qs = finite_lods(&raw);
    for format in [TexelFormat::Rgba8Unorm, TexelFormat::Rgba16Float] {
        let sampler_options = SamplerOptions {
            path: GpuPath::Hardware(format),
            ..SamplerOptions::default()
        };
        let mut builtin = WgpuSampler::new(ctx, &chain, sampler_options).unwrap();
        for f in Filter::ALL {
            let options = ShadingOptions {
                group: 1,
                filter: f,
                visibility: wgpu::ShaderStages::COMPUTE,
                ..ShadingOptions::default()
            };
            let (d, q) = (ctx.device(), ctx.queue());
            let hardware = sampler_options.hardware;
            let shading = HardwareShading::new(d, q, &chain, format, hardware, options).unwrap();
            let src = format!("{}{COMPUTE_HW}", shading.wgsl());
            let pipeline = compute_pipeline(ctx, src, shading.layout());
            let mut want = vec![Color::splat(f32::NAN); qs.len()];
            builtin.sample(f, &qs, &mut want).unwrap();
            let got = dispatch(ctx, (1, shading.bind_group()), &pipeline, &qs, f);
            for ((q, [a, info]), w) in qs.iter().zip(&got).zip(&want) {
                assert_eq!(bits(*a), bits(*w), "{format} {f:?} {q:?}");
                assert_eq!(info.x, faces as f32);
                assert_eq!(info.y, q.face as f32);
            }
            eprintln!(
                "hardware shading library {format} {}: {} queries equal to cs_sample_hw on {}",
                f.name(),
                qs.len(),
                ctx.describe()
            );
        }
        // Out of range: clamped to the last face, as fs_hw does.
        let shading = HardwareShading::new(
            ctx.device(),
            ctx.queue(),
            &chain,
            format,
            sampler_options.hardware,
            ShadingOptions {
                group: 1,
                visibility: wgpu::ShaderStages::COMPUTE,
                ..ShadingOptions::default()
            },
        )
        .unwrap();
        let src = format!("{}{COMPUTE_HW}", shading.wgsl());
        let pipeline = compute_pipeline(ctx, src, shading.layout());
        let last = Query::new(faces - 1, [0.2, 0.3, 0.5], 0.5);
        let past = Query {
            face: faces + 7,
            ..last
        };
        let got = dispatch(
            ctx,
            (1, shading.bind_group()),
            &pipeline,
            &[last, past],
            Filter::Trilinear,
        );
        assert_eq!(bits(got[0][0]), bits(got[1][0]));
        assert_eq!(got[1][1].y, (faces - 1) as f32);
    }
}

/// The caller's fragment shader: the built-in renderer's vertex layout and camera, the
/// library at group 1, `mc_fragment_lod` and `mc_sample_exact`.
const RENDER: &str = "
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) bary: vec3<f32>,
    @location(1) @interpolate(flat) face: u32,
}
@group(0) @binding(0) var<uniform> view_proj: mat4x4<f32>;

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) bary: vec3<f32>, @location(2) face: u32) -> Out {
    return Out(view_proj * vec4<f32>(p, 1.0), bary, face);
}

fn color(v: Out) -> vec4<f32> {
    return mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary));
}

@fragment
fn fs(v: Out) -> @location(0) vec4<f32> {
    return color(v);
}

@fragment
fn fs_bits(v: Out) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(color(v));
}
";

/// A render through the library in the caller's own pipeline gives `fs_exact`'s image bit for
/// bit (the same triangles rasterize to the same fragments; lod and filter are the same text),
/// under magnification and minification, for every filter.
#[test]
fn shading_library_fragments_equal_fs_exact() {
    let name = "shading_library_fragments_equal_fs_exact";
    let Some(g) = gpu(name) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !f32_target_or_skip(ctx, name) {
        return;
    }
    let (pos, _, chain) = grid_mesh(&[1, 4, 16, 32]);
    let (w, h) = (96, 80);
    for f in Filter::ALL {
        let render = RenderOptions {
            filter: f,
            target: RenderTarget::exact(ctx),
            ..RenderOptions::default()
        };
        let renderer = Renderer::new(ctx, &chain, &pos, render).unwrap();
        let options = ShadingOptions {
            group: 1,
            filter: f,
            ..ShadingOptions::default()
        };
        let shading = ExactShading::new(ctx.device(), ctx.queue(), &chain, options).unwrap();
        // Near: magnified; far: the finer faces minified (lod up to 1.3 at R = 32), so trilinear
        // blends two levels.
        for eye in [Vec3::new(0.3, -0.5, 2.2), Vec3::new(0.0, -1.5, 5.0)] {
            let view = Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
            let view_proj = Mat4::perspective_rh(0.8, w as f32 / h as f32, 0.1, 100.0) * view;
            let want = renderer
                .render_offscreen(w, h, view_proj, Color::ZERO)
                .unwrap();
            let got = own_render(ctx, &shading, &chain, &pos, view_proj, (w, h));
            let drawn = want.pixels.iter().filter(|c| c.w > 0.0).count();
            assert!(drawn > 500, "{f:?}: only {drawn} pixels drawn");
            let differing = want
                .pixels
                .iter()
                .zip(&got)
                .filter(|(a, b)| bits(**a) != bits(**b))
                .count();
            eprintln!(
                "{} eye {eye}: {drawn} pixels drawn, {differing} differ from fs_exact on {}",
                f.name(),
                ctx.describe()
            );
            assert_eq!(differing, 0, "{f:?} eye {eye}");
        }
    }
}

/// Draws `chain`'s faces with [`RENDER`], the vertices as the built-in renderer's, into a
/// cleared target of [`RenderTarget::exact`]'s format and reads it back (rows top first).
fn own_render(
    ctx: &GpuContext,
    shading: &ExactShading,
    chain: &MipChain,
    pos: &[Vec3],
    view_proj: Mat4,
    wh: (u32, u32),
) -> Vec<Color> {
    #[repr(C)]
    #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
    struct Vertex {
        p: [f32; 3],
        bary: [f32; 3],
        face: u32,
    }
    let corners = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let topo = chain.topology();
    let vertices: Vec<Vertex> = (0..topo.face_count())
        .flat_map(|face| {
            let t = topo.face(face);
            (0..3).map(move |k| Vertex {
                p: pos[t[k] as usize].to_array(),
                bary: corners[k],
                face,
            })
        })
        .collect();
    let library = Library {
        wgsl: shading.wgsl(),
        layout: shading.layout(),
        bind_group: shading.bind_group(),
        group: shading.group(),
    };
    let mesh = Mesh {
        bytes: bytemuck::cast_slice(&vertices),
        stride: std::mem::size_of::<Vertex>() as u64,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32],
        count: vertices.len() as u32,
    };
    draw(ctx, &library, RENDER, &mesh, view_proj, wh)
}

/// A shading library as the caller's pipeline sees it (at group 1, its own camera at 0).
struct Library<'a> {
    wgsl: String,
    layout: &'a wgpu::BindGroupLayout,
    bind_group: &'a wgpu::BindGroup,
    group: u32,
}

/// Non-indexed vertices, locations 0 (position), 1 and 2.
struct Mesh<'a> {
    bytes: &'a [u8],
    stride: u64,
    attributes: &'a [wgpu::VertexAttribute],
    count: u32,
}

/// Draws `mesh` with `shader` (entry points `vs` and `fs`, or `fs_bits` where the device's
/// [`RenderTarget::exact`] is `Rgba32Uint`; the camera at group 0 binding 0) and `library`
/// prepended, into a cleared target of that format, and reads it back (rows top first): the
/// same bytes either way.
fn draw(
    ctx: &GpuContext,
    library: &Library,
    shader: &str,
    mesh: &Mesh,
    view_proj: Mat4,
    (w, h): (u32, u32),
) -> Vec<Color> {
    assert_eq!(
        library.group, 1,
        "the pipeline layout puts the library at 1"
    );
    let format = RenderTarget::exact(ctx).color_format;
    let fs = match format {
        wgpu::TextureFormat::Rgba32Uint => "fs_bits",
        _ => "fs",
    };
    let row = (w * 16).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let size = wgpu::Extent3d {
        width: w,
        height: h,
        depth_or_array_layers: 1,
    };
    let src = format!("{}{shader}", library.wgsl);
    let (enc, readback) = ctx
        .scoped("caller's render", || {
            let d = ctx.device();
            let vb = ctx.buffer_with_data("vertices", mesh.bytes, wgpu::BufferUsages::VERTEX);
            let camera = ctx.buffer_with_data(
                "camera",
                bytemuck::bytes_of(&view_proj),
                wgpu::BufferUsages::UNIFORM,
            );
            let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("caller's shader"),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            });
            let own = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("caller's camera"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            });
            let layout = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[Some(&own), Some(library.layout)],
                immediate_size: 0,
            });
            let pipeline = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("caller's pipeline"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: mesh.stride,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: mesh.attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache: None,
            });
            let own_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &own,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: camera.as_entire_binding(),
                }],
            });
            let target = d.create_texture(&wgpu::TextureDescriptor {
                label: Some("caller's target"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = target.create_view(&Default::default());
            let readback = d.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: u64::from(row * h),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("caller's pass"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &own_group, &[]);
                pass.set_bind_group(library.group, library.bind_group, &[]);
                pass.set_vertex_buffer(0, vb.slice(..));
                pass.draw(0..mesh.count, 0..1);
            }
            enc.copy_texture_to_buffer(
                target.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &readback,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(h),
                    },
                },
                size,
            );
            (enc, readback)
        })
        .unwrap();
    ctx.submit_and_wait("caller's render", enc).unwrap();
    let bytes = ctx.read_buffer(&readback, u64::from(row * h)).unwrap();
    (0..h)
        .flat_map(|y| {
            let r: &[[f32; 4]] =
                bytemuck::cast_slice(&bytes[(y * row) as usize..][..(w * 16) as usize]);
            r.iter().map(|c| Color::from_array(*c)).collect::<Vec<_>>()
        })
        .collect()
}

/// The caller's fragment shader for the hardware library: the built-in renderer's hardware
/// vertex layout (position, the corner's 4D coordinate, face), `mc_hardware_fragment_lod` and
/// `mc_sample_hardware`.
const RENDER_HW: &str = "
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) coord: vec4<f32>,
    @location(1) @interpolate(flat) face: u32,
}
@group(0) @binding(0) var<uniform> view_proj: mat4x4<f32>;

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) coord: vec4<f32>, @location(2) face: u32) -> Out {
    return Out(view_proj * vec4<f32>(p, 1.0), coord, face);
}

fn color(v: Out) -> vec4<f32> {
    return mc_sample_hardware(v.face, v.coord, mc_hardware_fragment_lod(v.face, v.coord));
}

@fragment
fn fs(v: Out) -> @location(0) vec4<f32> {
    return color(v);
}

@fragment
fn fs_bits(v: Out) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(color(v));
}
";

/// A render through the hardware library in the caller's own pipeline, its vertices carrying
/// [`HardwareShading::corner_coords`], gives `fs_hw`'s image bit for bit (the same fragments,
/// the same lod and lookups: the same text), under magnification and minification, for every
/// filter and the two formats every device filters.
#[test]
fn hardware_shading_library_fragments_equal_fs_hw() {
    let name = "hardware_shading_library_fragments_equal_fs_hw";
    let Some(g) = gpu(name) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !f32_target_or_skip(ctx, name) {
        return;
    }
    #[repr(C)]
    #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
    struct Vertex {
        p: [f32; 3],
        coord: [f32; 4],
        face: u32,
    }
    let (pos, _, chain) = grid_mesh(&[1, 4, 16, 32]);
    let topo = chain.topology();
    let (w, h) = (64, 56);
    // The test device's layout fits one page (the atlas a 2D texture); a second device of the
    // same adapter with 2D textures of at most 64 texels (the image's width) has several (a
    // 2D array). Not on wgpu's GL backend: there every device of an adapter shares its one GL
    // context, a device binds its own vertex array when it opens and deletes it when it is
    // dropped (wgpu-hal 30.0.2, gles/adapter.rs and gles/mod.rs), so after a second device
    // the process's shared device draws nothing (measured: 0 pixels in the next test).
    let gl = ctx.adapter_info().backend == wgpu::Backend::Gl;
    let small = (!gl).then(|| small_textures(ctx, 64));
    if gl {
        eprintln!(
            "{name}: the several-page layout on a second device skipped: wgpu's GL backend \
             unbinds the shared device's vertex array when a second device drops"
        );
    }
    let mut pages_seen = Vec::new();
    let runs = [
        Some((ctx, TexelFormat::Rgba8Unorm)),
        Some((ctx, TexelFormat::Rgba16Float)),
        small.as_ref().map(|s| (s, TexelFormat::Rgba8Unorm)),
    ];
    for (ctx, format) in runs.into_iter().flatten() {
        for f in Filter::ALL {
            let render = RenderOptions {
                path: GpuPath::Hardware(format),
                filter: f,
                target: RenderTarget::exact(ctx),
                ..RenderOptions::default()
            };
            let renderer = Renderer::new(ctx, &chain, &pos, render.clone()).unwrap();
            let options = ShadingOptions {
                group: 1,
                filter: f,
                ..ShadingOptions::default()
            };
            let (d, q) = (ctx.device(), ctx.queue());
            let shading =
                HardwareShading::new(d, q, &chain, format, render.hardware, options).unwrap();
            assert_eq!(shading.face_count(), topo.face_count());
            assert_eq!(render.hardware, HardwareOptions::default());
            let mut vertices = Vec::new();
            for face in 0..topo.face_count() {
                let coords = shading.corner_coords(face).unwrap();
                for (k, v) in topo.face(face).into_iter().enumerate() {
                    vertices.push(Vertex {
                        p: pos[v as usize].to_array(),
                        coord: coords[k],
                        face,
                    });
                }
            }
            assert!(shading.corner_coords(topo.face_count()).is_err());
            let pages = shading.texture_layout().page_count();
            assert_eq!(shading.single_page(), pages == 1);
            pages_seen.push(pages);
            let library = Library {
                wgsl: shading.wgsl(),
                layout: shading.layout(),
                bind_group: shading.bind_group(),
                group: shading.group(),
            };
            let mesh = Mesh {
                bytes: bytemuck::cast_slice(&vertices),
                stride: std::mem::size_of::<Vertex>() as u64,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4, 2 => Uint32],
                count: vertices.len() as u32,
            };
            for eye in [Vec3::new(0.3, -0.5, 2.2), Vec3::new(0.0, -1.5, 5.0)] {
                let view = Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
                let view_proj = Mat4::perspective_rh(0.8, w as f32 / h as f32, 0.1, 100.0) * view;
                let want = renderer
                    .render_offscreen(w, h, view_proj, Color::ZERO)
                    .unwrap();
                let got = draw(ctx, &library, RENDER_HW, &mesh, view_proj, (w, h));
                let drawn = want.pixels.iter().filter(|c| c.w > 0.0).count();
                assert!(drawn > 300, "{format} {f:?}: only {drawn} pixels drawn");
                let differing = want
                    .pixels
                    .iter()
                    .zip(&got)
                    .filter(|(a, b)| bits(**a) != bits(**b))
                    .count();
                eprintln!(
                    "{format} {} eye {eye}: {drawn} pixels drawn, {differing} differ from fs_hw ({pages} pages) \
                     (single page: {}) on {}",
                    f.name(),
                    shading.single_page(),
                    ctx.describe()
                );
                assert_eq!(differing, 0, "{format} {f:?} eye {eye}");
            }
        }
    }
    assert!(
        pages_seen.contains(&1) && (gl || pages_seen.iter().any(|&p| p > 1)),
        "{pages_seen:?}"
    );
}

/// A second device of `ctx`'s adapter whose 2D textures are at most `dim` texels wide and
/// high (so layouts spread over several pages), with `ctx`'s features.
fn small_textures(ctx: &GpuContext, dim: u32) -> GpuContext {
    let adapter = ctx.adapter();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("small textures"),
        required_features: ctx.features(),
        required_limits: wgpu::Limits {
            max_texture_dimension_2d: dim,
            ..adapter.limits()
        },
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .unwrap();
    GpuContext::from_device(adapter, device, queue)
}

/// A group the device does not have is [`Error::Unsupported`] before anything is created
/// (for both shadings), and so is `Rgba32Float` on a device without `FLOAT32_FILTERABLE`;
/// building leaves the caller's error handling alone: an error scope the caller pushed around
/// it catches nothing, and the uncaptured-error handler the caller installed (here
/// [`GpuContext`]'s) still receives a later error.
#[test]
fn shading_errors_are_typed_and_the_callers_error_handling_stays() {
    let name = "shading_errors_are_typed_and_the_callers_error_handling_stays";
    let Some(g) = gpu(name) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (d, q) = (ctx.device(), ctx.queue());
    let (_, _, chain) = grid_mesh(&[2, 4]);
    let groups = d.limits().max_bind_groups;
    let bad = ShadingOptions {
        group: groups,
        ..ShadingOptions::default()
    };
    match ExactShading::new(d, q, &chain, bad) {
        Err(Error::Unsupported(m)) => assert!(m.contains(&format!("{groups} bind groups")), "{m}"),
        other => panic!("expected Error::Unsupported, got {other:?}"),
    }
    let hw = HardwareOptions::default();
    match HardwareShading::new(d, q, &chain, TexelFormat::Rgba8Unorm, hw, bad) {
        Err(Error::Unsupported(m)) => assert!(m.contains(&format!("{groups} bind groups")), "{m}"),
        other => panic!("expected Error::Unsupported, got {other:?}"),
    }
    let caller = d.push_error_scope(wgpu::ErrorFilter::Validation);
    let last = ShadingOptions {
        group: groups - 1,
        ..ShadingOptions::default()
    };
    let shading = ExactShading::new(d, q, &chain, last).unwrap();
    assert_eq!(shading.group(), groups - 1);
    assert!(shading.wgsl().contains(&format!("@group({})", groups - 1)));
    let format = TexelFormat::Rgba8Unorm;
    let hardware = HardwareShading::new(d, q, &chain, format, hw, last).unwrap();
    assert_eq!(hardware.group(), groups - 1);
    assert!(hardware.wgsl().contains(&format!("@group({})", groups - 1)));
    if let Some(e) = pollster::block_on(caller.pop()) {
        panic!("the caller's scope caught {e}");
    }
    ctx.check_health().unwrap();
    // MAP_READ with MAP_WRITE is a validation error, outside any scope: the handler's.
    let _ = d.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
        mapped_at_creation: false,
    });
    match ctx.check_health() {
        Err(Error::Backend(m)) => assert!(m.contains("uncaptured"), "{m}"),
        other => panic!("the caller's handler saw nothing: {other:?}"),
    }
    // A device without FLOAT32_FILTERABLE: a second one of the adapter asking for no
    // features, or on wgpu's GL backend the shared one, which has none there (a second device
    // there unbinds the shared one's vertex array when it drops: see
    // `hardware_shading_library_fragments_equal_fs_hw`).
    let (plain, plain_queue) = if ctx.adapter_info().backend == wgpu::Backend::Gl {
        (ctx.device().clone(), ctx.queue().clone())
    } else {
        pollster::block_on(ctx.adapter().request_device(&Default::default())).unwrap()
    };
    assert!(
        !plain
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE)
    );
    let f32_format = TexelFormat::Rgba32Float;
    let shading = ShadingOptions::default();
    match HardwareShading::new(&plain, &plain_queue, &chain, f32_format, hw, shading) {
        Err(Error::Unsupported(m)) => assert!(m.contains("FLOAT32_FILTERABLE"), "{m}"),
        other => panic!("expected Error::Unsupported, got {other:?}"),
    }
}
