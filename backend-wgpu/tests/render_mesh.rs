//! A render mesh (a finer mesh, here a displaced subdivision) drawn with the colors of its
//! coarse mesh on a real device, split as `tests/render.rs` splits renders: each drawn pixel's
//! color is the CPU reference at the fragment's own coarse face and barycentrics, bit for bit
//! (exact: `filter::sample` of the coarse mesh; hardware: the texture-unit model), and the
//! fragments' coarse-mesh points are within rasterization bounds of
//! `meshcolors_cpu::raster::rasterize_render_mesh`'s. At level 0 the renders are those of the
//! color mesh, bit for bit.

mod common;

use common::{gpu, model_config, pattern};
use glam::{Mat4, Vec3};
use meshcolors::render_mesh::{Normals, RenderMesh};
use meshcolors::{Color, Filter, MeshColors, MipChain, Resolution, TexelFormat, Topology, shapes};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_cpu::raster::{Derivatives, rasterize_render_mesh};
use meshcolors_cpu::render_split;
use meshcolors_wgpu::{
    GpuPath, HardwareOptions, RenderOptions, Renderer, SamplerOptions, WgpuSampler,
};

#[test]
fn render_mesh_draws_the_coarse_colors_exact_and_hardware() {
    let test = "render_mesh_draws_the_coarse_colors_exact_and_hardware";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let target = wgpu::TextureFormat::Rgba32Float;
    if !ctx
        .format_features(target)
        .allowed_usages
        .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
    {
        let reason = format!("{target:?} is not a render target on {}", ctx.describe());
        common::skipped(test, &reason);
        return;
    }
    let s = shapes::icosphere(1);
    let topo = Topology::from_triangles(&s.faces, s.vertex_count()).unwrap();
    let res = vec![Resolution::new(16).unwrap(); s.faces.len()];
    let mc = MeshColors::from_fn(topo, &res, &s.positions, |site| {
        pattern(site.position.as_vec3() * 1.5)
    })
    .unwrap();
    let chain = MipChain::build(&mc);
    let mesh = RenderMesh::subdivide_displaced(
        chain.topology(),
        &s.positions,
        2,
        Normals::Interpolated,
        |site| (0.08 * (9.0 * site.position.x).sin() * (7.0 * site.position.y).cos()) as f32,
    )
    .unwrap();
    let w = 96;
    let cam = Mat4::perspective_rh(0.8, 1.0, 0.5, 10.0)
        * Mat4::look_at_rh(Vec3::new(0.6, 0.9, 3.0), Vec3::ZERO, Vec3::Y);
    let ours = rasterize_render_mesh(&mesh, &cam.as_dmat4(), w, w, Derivatives::QuadFine).unwrap();
    assert!(ours.covered() > (w * w / 4) as usize);

    for f in [Filter::Linear, Filter::Trilinear] {
        let o = RenderOptions {
            filter: f,
            ..RenderOptions::default()
        };
        let r = Renderer::with_render_mesh(ctx, &chain, &mesh, o).unwrap();
        let img = r.render_offscreen(w, w, cam, Color::ZERO).unwrap();
        let qs = r.render_queries_offscreen(w, w, cam).unwrap();
        let split = render_split::split_exact(&ours, &chain, f, &qs.pixels, &img.pixels).unwrap();
        eprintln!("render mesh exact {}: {}", f.name(), split.describe());
        assert!(split.passes(), "exact {}: {}", f.name(), split.describe());
        assert!(split.drawn > (w * w / 4) as usize);
    }

    let format = TexelFormat::Rgba8Unorm;
    let caps = WgpuSampler::capabilities_for(
        ctx,
        SamplerOptions {
            path: GpuPath::Hardware(format),
            ..SamplerOptions::default()
        },
    )
    .unwrap();
    let config = model_config(ctx, format, HardwareOptions::default(), caps.precision);
    let model = TextureUnitSampler::new(&chain, config).unwrap();
    let o = RenderOptions {
        path: GpuPath::Hardware(format),
        filter: Filter::Trilinear,
        ..RenderOptions::default()
    };
    let r = Renderer::with_render_mesh(ctx, &chain, &mesh, o).unwrap();
    let img = r.render_offscreen(w, w, cam, Color::ZERO).unwrap();
    let coords = r.render_coords_offscreen(w, w, cam).unwrap();
    let split = render_split::split_hardware(
        &ours,
        &chain,
        &model,
        Filter::Trilinear,
        &coords.pixels,
        &img.pixels,
    )
    .unwrap();
    eprintln!("render mesh hardware {format}: {}", split.describe());
    assert!(split.passes(), "hardware: {}", split.describe());

    // Level 0 is the color mesh: the same images as `Renderer::new`, bit for bit.
    let level0 = RenderMesh::subdivide(chain.topology(), &s.positions, 0).unwrap();
    for path in [GpuPath::Exact, GpuPath::Hardware(format)] {
        let o = RenderOptions {
            path,
            ..RenderOptions::default()
        };
        let a = Renderer::new(ctx, &chain, &s.positions, o.clone())
            .unwrap()
            .render_offscreen(w, w, cam, Color::ZERO)
            .unwrap();
        let b = Renderer::with_render_mesh(ctx, &chain, &level0, o)
            .unwrap()
            .render_offscreen(w, w, cam, Color::ZERO)
            .unwrap();
        let bits = |i: &meshcolors_wgpu::Frame| -> Vec<[u32; 4]> {
            i.pixels
                .iter()
                .map(|c| c.to_array().map(f32::to_bits))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b), "{path:?} at level 0");
    }
}
