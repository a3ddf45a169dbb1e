//! A render mesh (a finer mesh, here a displaced subdivision) drawn with the colors of its
//! coarse mesh, the case both GPU backends run (`tests/render_mesh.rs` in each), split as
//! their `tests/render.rs` split renders: each drawn pixel's color is the CPU reference at the
//! fragment's own coarse face and barycentrics, bit for bit (exact: `filter::sample` of the
//! coarse mesh; hardware: the texture-unit model), and the fragments' coarse-mesh points are
//! within rasterization bounds of `meshcolors_cpu::raster::rasterize_render_mesh`'s. At level 0
//! the renders are those of the color mesh, bit for bit.

use meshcolors::glam::{Mat4, Vec3, Vec4};
use meshcolors::render_mesh::{Normals, RenderMesh};
use meshcolors::{Filter, MeshColors, MipChain, Resolution, TexelFormat, Topology, shapes};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_cpu::raster::{Derivatives, rasterize_render_mesh};
use meshcolors_cpu::render_split;
use meshcolors_gpu::{GpuPath, HardwareOptions};

use super::render::{Geometry, RenderCase, SceneRenderer};

/// Smooth bands in `[0, 1]`.
fn bands(p: Vec3) -> Vec4 {
    let w = |x: f32| 0.5 + 0.5 * x.sin();
    Vec4::new(
        w(7.0 * p.x + 1.0),
        w(5.0 * p.y - 2.0 * p.z),
        w(9.0 * p.z),
        1.0,
    )
}

/// See the module docs.
pub fn render_mesh_draws_the_coarse_colors_exact_and_hardware(b: &dyn SceneRenderer) {
    let s = shapes::icosphere(1);
    let topo = Topology::from_triangles(&s.faces, s.vertex_count()).unwrap();
    let res = vec![Resolution::new(16).unwrap(); s.faces.len()];
    let mc = MeshColors::from_fn(topo, &res, &s.positions, |site| {
        bands(site.position.as_vec3() * 1.5)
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
    let geometry = Geometry::RenderMesh(&mesh);

    for f in [Filter::Linear, Filter::Trilinear] {
        let case = RenderCase::exact(f);
        let img = b.render(&chain, geometry, case, cam, (w, w)).unwrap();
        let qs = b
            .render_queries(&chain, geometry, case, cam, (w, w))
            .unwrap();
        let split = render_split::split_exact(&ours, &chain, f, &qs.pixels, &img.pixels).unwrap();
        eprintln!("render mesh exact {}: {}", f.name(), split.describe());
        assert!(split.passes(), "exact {}: {}", f.name(), split.describe());
        assert!(split.drawn > (w * w / 4) as usize);
    }

    let format = TexelFormat::Rgba8Unorm;
    let config = b.model_config(format, HardwareOptions::default());
    let model = TextureUnitSampler::new(&chain, config).unwrap();
    let case = RenderCase::hardware(format, Filter::Trilinear);
    let img = b.render(&chain, geometry, case, cam, (w, w)).unwrap();
    let coords = b
        .render_coords(&chain, geometry, case, cam, (w, w))
        .unwrap();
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
        let case = RenderCase {
            path,
            ..RenderCase::exact(Filter::Trilinear)
        };
        let bits = |g: Geometry<'_>| -> Vec<[u32; 4]> {
            let frame = b.render(&chain, g, case, cam, (w, w)).unwrap();
            frame
                .pixels
                .iter()
                .map(|c| c.to_array().map(f32::to_bits))
                .collect()
        };
        assert_eq!(
            bits(Geometry::Positions(&s.positions)),
            bits(Geometry::RenderMesh(&level0)),
            "{path:?} at level 0"
        );
    }
}
