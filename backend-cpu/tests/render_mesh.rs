//! The reference rasterizer on render meshes (a finer mesh drawn with the colors of a coarse
//! one): level 0 is the color mesh bit for bit; a flat subdivision finds the coarse mesh's own
//! face, barycentrics and lod; the exact path on a displaced subdivision is bit-equal to
//! sampling the coarse mesh directly at the fragments' faces and barycentrics.

use meshcolors::glam::{DVec3, Vec3, Vec4};
use meshcolors::render_mesh::{Normals, RenderMesh};
use meshcolors::{
    Color, Filter, FilterSet, MeshColors, MipChain, Requirements, Resolution, Sampler, Topology,
    filter, shapes,
};
use meshcolors_cpu::raster::{Derivatives, rasterize_mode, rasterize_render_mesh};
use meshcolors_cpu::{Camera, CpuSampler, Levels, Mode};

/// Colors with detail at every scale: a pattern of the sample's position.
fn colors(s: &shapes::Shape, r: u32) -> (MeshColors, MipChain) {
    let topo = Topology::from_triangles(&s.faces, s.vertex_count()).unwrap();
    let res = vec![Resolution::new(r).unwrap(); s.faces.len()];
    let mc = MeshColors::from_fn(topo, &res, &s.positions, |site| {
        let p = site.position * 9.0;
        Color::new(
            (0.5 + 0.5 * (p.x + 2.0 * p.y).sin()) as f32,
            (0.5 + 0.5 * (p.y * 1.7 - p.z).cos()) as f32,
            (0.5 + 0.5 * (p.x * p.z + p.y).sin()) as f32,
            1.0,
        )
    })
    .unwrap();
    let chain = MipChain::build(&mc);
    (mc, chain)
}

fn camera(s: &shapes::Shape, from: Vec3, side: u32) -> Camera {
    let min = s.positions.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
    let max = s
        .positions
        .iter()
        .fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
    Camera::framing(min, max, from, side, side)
}

#[test]
fn level_zero_is_the_color_mesh_bit_for_bit() {
    let s = shapes::icosphere(2);
    let topo = Topology::from_triangles(&s.faces, s.vertex_count()).unwrap();
    let m = RenderMesh::subdivide(&topo, &s.positions, 0).unwrap();
    let vp = camera(&s, Vec3::new(0.4, 0.3, 1.0), 96).view_proj();
    for mode in [Derivatives::QuadFine, Derivatives::Analytic] {
        let direct = rasterize_mode(&s.positions, &s.faces, &vp, 96, 96, mode).unwrap();
        let render = rasterize_render_mesh(&m, &vp, 96, 96, mode).unwrap();
        assert!(direct.covered() > 1500, "{}", direct.covered());
        assert_eq!(render, direct, "{mode:?}");
    }
}

#[test]
fn a_flat_subdivision_finds_the_coarse_fragments() {
    let s = shapes::grid(2);
    let (_, chain) = colors(&s, 32);
    let topo = chain.topology();
    let side = 128;
    let vp = camera(&s, Vec3::new(0.3, -0.8, 1.0), side).view_proj();
    let coarse = rasterize_mode(
        &s.positions,
        &s.faces,
        &vp,
        side,
        side,
        Derivatives::QuadFine,
    )
    .unwrap();
    let (qc, ic) = coarse.queries(&chain).unwrap();
    let edges = coarse.edge_mask();
    for k in [1u32, 3] {
        let m = RenderMesh::subdivide(topo, &s.positions, k).unwrap();
        let fine = rasterize_render_mesh(&m, &vp, side, side, Derivatives::QuadFine).unwrap();
        let (qf, idx) = fine.queries(&chain).unwrap();
        // Snapping may move a render vertex on a coarse edge off the edge's line by 1/512
        // pixel: coverage can differ only next to coarse edges.
        for (n, (a, b)) in fine.pixels.iter().zip(&coarse.pixels).enumerate() {
            assert!(
                edges[n] || a.is_some() == b.is_some(),
                "level {k}: coverage at {n}"
            );
        }
        // Barycentrics: the render weights rounded to f32 (2^-25 each), mapped through exact
        // dyadic corners (at most 3 * 2^-25) and rounded (2^-25), against one rounding on the
        // coarse mesh (2^-25); the grid's positions are exact in f32 at every level.
        let bary_bound = 5.0 * 2f32.powi(-25);
        // lod: a render triangle's derivatives are 2^k times the face's, so mapping them back
        // cancels up to 3 * 2^k ulps; each side's lod then has relative error at most
        // (3 * 2^k + 2) 2^-24 in the footprint, times 1/ln 2 < 2 in log2.
        let lod_bound = 2.0 * (3.0 * 2f32.powi(k as i32) + 2.0) * 2f32.powi(-24);
        let mut compared = 0;
        let by_pixel: std::collections::HashMap<u32, usize> =
            ic.iter().enumerate().map(|(n, &p)| (p, n)).collect();
        for (q, &p) in qf.iter().zip(&idx) {
            if edges[p as usize] {
                continue;
            }
            let c = qc[by_pixel[&p]];
            assert_eq!(q.face, c.face, "pixel {p}");
            for n in 0..3 {
                assert!(
                    (q.bary[n] - c.bary[n]).abs() <= bary_bound,
                    "pixel {p}: {q:?} {c:?}"
                );
            }
            assert!(
                (q.lod - c.lod).abs() <= lod_bound,
                "pixel {p}: lod {} {}",
                q.lod,
                c.lod
            );
            compared += 1;
        }
        assert!(compared > 3000, "{compared}");
    }
}

#[test]
fn exact_path_on_a_displaced_subdivision_is_the_coarse_mesh_sampled_directly() {
    let s = shapes::icosphere(1);
    let (mc, chain) = colors(&s, 16);
    let topo = chain.topology();
    let m = RenderMesh::subdivide_displaced(topo, &s.positions, 3, Normals::Interpolated, |site| {
        let p = site.position;
        (0.06 * (11.0 * p.x).sin() * (9.0 * p.y).cos() * (7.0 * p.z + 1.0).sin()) as f32
    })
    .unwrap();
    assert_eq!(m.triangle_count(), 80 * 64);
    let side = 160;
    let vp = camera(&s, Vec3::new(0.5, 0.4, 1.0), side).view_proj();
    let g = rasterize_render_mesh(&m, &vp, side, side, Derivatives::QuadFine).unwrap();
    let (queries, _) = g.queries(&chain).unwrap();
    assert!(queries.len() > 4000, "{}", queries.len());
    // The fragments really are coarse-mesh points: each maps (through its coarse face) to
    // within the displacement's reach of the render surface it was drawn from.
    for q in &queries {
        let f = s.faces[q.face as usize].map(|v| s.positions[v as usize].as_dvec3());
        let p: DVec3 = (0..3).map(|n| f[n] * f64::from(q.bary[n])).sum();
        assert!((p.length() - 1.0).abs() < 0.3, "{q:?}");
    }
    let req = Requirements::for_colors(&mc, FilterSet::ALL);
    let mut sampler = CpuSampler::new(&chain, Levels::for_requirements(&req), Mode::Exact).unwrap();
    for f in Filter::ALL {
        let mut out = vec![Vec4::ZERO; queries.len()];
        sampler.sample(f, &queries, &mut out).unwrap();
        for (q, c) in queries.iter().zip(&out) {
            let direct = filter::sample(&chain, f, q).unwrap();
            assert_eq!(
                c.to_array().map(f32::to_bits),
                direct.to_array().map(f32::to_bits)
            );
        }
    }
}
