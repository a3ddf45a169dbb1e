//! Mesh colors in your own shader (`own_shader.wgsl`, Lambert-lit) in your own render pass:
//! 4x MSAA, two instances, two cameras (a viewport each). Writes `own_shader.png` (or the path
//! given; sRGB-encoded) and checks it: every pixel inside a face is that face's red and green
//! times its Lambert term, its blue within the face's blue range times it, to one 8-bit step.
use meshcolors::glam::{EulerRot, Mat4, Vec3, Vec4};
use meshcolors::{MeshColors, MipChain, Resolution, Topology};
use meshcolors_wgpu::wgpu::{self, util::DeviceExt};
use meshcolors_wgpu::{ExactShading, GpuContext, ShadingOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::headless(&Default::default())?;
    let (d, q, (w, h)) = (ctx.device(), ctx.queue(), (384u32, 192u32));
    // An icosahedron as a triangle soup (flat normals); face f's red and green are constant.
    let ico = meshcolors::shapes::icosphere(0);
    let pos: Vec<Vec3> = ico
        .faces
        .iter()
        .flat_map(|t| t.map(|v| ico.positions[v as usize]))
        .collect();
    let normal = |f: usize| (pos[3 * f + 1] - pos[3 * f]).cross(pos[3 * f + 2] - pos[3 * f]);
    let rg = |f: usize| [0.2 + 0.2 * (f % 5) as f32, 0.25 + 0.25 * (f / 5) as f32];
    let tris: Vec<[u32; 3]> = (0..20).map(|f| [3 * f, 3 * f + 1, 3 * f + 2]).collect();
    let colors = MeshColors::from_fn(
        Topology::from_triangles(&tris, 60)?,
        &[Resolution::new(16)?; 20],
        &pos,
        |s| {
            let b = 0.75 + 0.25 * (s.position.x * 20.0 + s.position.y * 13.0).sin() as f32;
            Vec4::new(rg(s.face as usize)[0], rg(s.face as usize)[1], b, 1.0)
        },
    )?;
    let options = ShadingOptions {
        group: 1,
        ..Default::default()
    };
    let shading = ExactShading::new(d, q, &MipChain::build(&colors), options)?;
    let verts: Vec<[Vec3; 2]> = pos
        .iter()
        .enumerate()
        .map(|(v, p)| [*p, normal(v / 3).normalize()])
        .collect();
    let models = [-1.2f32, 1.2].map(|x| {
        Mat4::from_translation(Vec3::X * x) * Mat4::from_euler(EulerRot::YXZ, x, 0.5, 0.0)
    });
    let proj = Mat4::perspective_rh(0.9, 1.0, 0.1, 20.0);
    let cams = [Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 3.5, 3.5)]
        .map(|e| proj * Mat4::look_at_rh(e, Vec3::ZERO, Vec3::Y));
    let inst: Vec<[Mat4; 2]> = cams.iter().flat_map(|c| models.map(|m| [*c, m])).collect();
    let buf = |data: &[u8], usage| {
        d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: data,
            usage,
        })
    };
    let (vb, ib) = (
        buf(bytemuck::cast_slice(&verts), wgpu::BufferUsages::VERTEX),
        buf(bytemuck::cast_slice(&inst), wgpu::BufferUsages::VERTEX),
    );
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl((shading.wgsl() + include_str!("own_shader.wgsl")).into()),
    });
    let layout = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[None, Some(shading.layout())],
        immediate_size: 0,
    });
    let vertex = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let instance = wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4];
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let pipeline = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: Some(&layout),
        depth_stencil: None,
        multiview_mask: None,
        cache: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: 24,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &vertex,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: 128,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &instance,
                }),
            ],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        multisample: wgpu::MultisampleState {
            count: 4,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
    });
    let target = |samples, usage| {
        d.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let (msaa, resolved) = (
        target(4, wgpu::TextureUsages::RENDER_ATTACHMENT),
        target(
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        ),
    );
    let readback = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(w * h * 4),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = d.create_command_encoder(&Default::default());
    {
        let (view, resolve) = (
            msaa.create_view(&Default::default()),
            resolved.create_view(&Default::default()),
        );
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                resolve_target: Some(&resolve),
                depth_slice: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            ..Default::default()
        });
        // The caller's pass: its pipeline and buffers, the mesh colors at group 1.
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(1, shading.bind_group(), &[]);
        pass.set_vertex_buffer(0, vb.slice(..));
        pass.set_vertex_buffer(1, ib.slice(..));
        for view in 0..2 {
            pass.set_viewport((view * h) as f32, 0.0, h as f32, h as f32, 0.0, 1.0);
            pass.draw(0..pos.len() as u32, 2 * view..2 * view + 2);
        }
    }
    enc.copy_texture_to_buffer(
        resolved.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * 4),
                rows_per_image: None,
            },
        },
        resolved.size(),
    );
    ctx.submit_and_wait("own shader", enc)?;
    let px = ctx.read_buffer(&readback, u64::from(w * h * 4))?;
    let out = std::env::args().nth(1).unwrap_or("own_shader.png".into());
    image::save_buffer(out, &px, w, h, image::ColorType::Rgba8)?;
    // A pixel whose 3x3 neighbourhood is covered (alpha 1) and of one red and green is inside
    // a face: its codes must be the CPU's Lambert term of a face of the instance on that side
    // times the face's red, green and blue range, sRGB-encoded, to one step (the GPU's f32
    // rounding, ~1e-6, and its sRGB encoding, within 0.6 step as D3D requires, move a code by
    // at most one).
    let srgb = |x: f32| {
        255.0
            * if x <= 0.0031308 {
                12.92 * x
            } else {
                1.055 * x.powf(1.0 / 2.4) - 0.055
            }
    };
    let light = Vec3::new(3.0, 4.0, 12.0) / 13.0;
    let lit = |m: &Mat4, f| {
        0.2 + 0.8
            * m.transform_vector3(normal(f))
                .normalize()
                .dot(light)
                .max(0.0)
    };
    let at = |x: u32, y: u32| &px[((y * w + x) * 4) as usize..][..4];
    let mut seen = [0u32; 4]; // per view and instance, a bit per face found
    for (x, y) in (1..w - 1).flat_map(|x| (1..h - 1).map(move |y| (x, y))) {
        let p = at(x, y);
        if (0..9).any(|k| {
            at(x + k % 3 - 1, y + k / 3 - 1)[..2] != p[..2]
                || at(x + k % 3 - 1, y + k / 3 - 1)[3] != 255
        }) {
            continue;
        }
        let (m, e) = (&models[usize::from(x % h >= h / 2)], |c: usize, v: f32| {
            (f32::from(p[c]) - v).abs() <= 1.0
        });
        let face = (0..20).find(|&f| {
            let l = lit(m, f);
            e(0, srgb(rg(f)[0] * l))
                && e(1, srgb(rg(f)[1] * l))
                && (srgb(0.5 * l) - 1.0..=srgb(l) + 1.0).contains(&f32::from(p[2]))
        });
        seen[(2 * x / h) as usize] |=
            1 << face.ok_or(format!("pixel ({x}, {y}) {p:?}: no face's lit color"))?;
    }
    let faces = seen.map(u32::count_ones);
    println!("faces checked per view and instance: {faces:?}");
    // The five faces around the vertex nearest a camera face it, each many pixels wide.
    assert!(
        faces.iter().all(|&n| n >= 5),
        "an instance is missing from a view"
    );
    Ok(())
}
