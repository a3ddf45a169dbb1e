//! The exact renderer (`vs_exact` / `fs_exact` of the shared WGSL) on a real device.

mod common;
#[path = "common/scene.rs"]
mod scene;

use common::with_context;
use meshcolors::glam::{Mat4, Vec3, Vec4};
use meshcolors::{Error, Filter, MeshColors, MipChain, Query, Resolution, Topology, filter};
use meshcolors_vulkan::{ColorFormat, GpuPath, RenderOptions, Renderer};
use scene::{Rng, colored_sphere};

/// One triangle in the `z = 0.5` plane under an identity camera: every pixel's barycentrics
/// and lod follow from its centre, so the image can be checked against the CPU model pixel by
/// pixel. Pixels within 1.5 px of an edge are left out (coverage and derivative quads there).
#[test]
fn flat_triangle_matches_the_cpu_model_per_pixel() {
    with_context("flat_triangle_matches_the_cpu_model_per_pixel", |ctx| {
        let p = [
            Vec3::new(-0.9, -0.9, 0.5),
            Vec3::new(0.9, -0.9, 0.5),
            Vec3::new(-0.9, 0.9, 0.5),
        ];
        // 16: magnified (lod < 0); 256: minified, trilinear blends two levels.
        for res in [16, 256] {
            let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
            let r = Resolution::new(res).unwrap();
            let mut rng = Rng::new(3);
            let mc = MeshColors::from_fn(topo, &[r], &p, |_| {
                Vec4::new(rng.f32(), rng.f32(), rng.f32(), 1.0)
            })
            .unwrap();
            let chain = MipChain::build(&mc);
            let (w, h) = (96u32, 80u32);
            for f in [Filter::Nearest, Filter::Linear, Filter::Trilinear] {
                let opts = RenderOptions {
                    filter: f,
                    ..RenderOptions::default()
                };
                let rend = Renderer::new(ctx, &chain, &p, opts).unwrap();
                let img = rend
                    .render_offscreen(w, h, Mat4::IDENTITY, Vec4::new(0.0, 0.0, 0.0, 0.0))
                    .unwrap();
                // b1 grows with x, b2 with y (NDC): x = -0.9 + 1.8 b1, y = -0.9 + 1.8 b2.
                let (db1_dx, db2_dy) = (2.0 / w as f32 / 1.8, -2.0 / h as f32 / 1.8);
                let lod = filter::lod_from_footprint(r, [db1_dx, 0.0], [0.0, db2_dy]);
                let mut max = 0.0f32;
                let mut checked = 0;
                let mut over = 0;
                let mut bg = 0;
                for y in 0..h {
                    for x in 0..w {
                        let nx = 2.0 * (x as f32 + 0.5) / w as f32 - 1.0;
                        let ny = 1.0 - 2.0 * (y as f32 + 0.5) / h as f32;
                        let b1 = (nx + 0.9) / 1.8;
                        let b2 = (ny + 0.9) / 1.8;
                        let b0 = 1.0 - b1 - b2;
                        let margin = 1.5 * 2.0 / w.min(h) as f32 / 1.8;
                        let got = img.get(x, y).unwrap();
                        if b0 < -margin || b1 < -margin || b2 < -margin {
                            bg += usize::from(got == Vec4::ZERO);
                            continue;
                        }
                        if b0 < margin || b1 < margin || b2 < margin {
                            continue;
                        }
                        let want =
                            filter::sample(&chain, f, &Query::new(0, [b0, b1, b2], lod)).unwrap();
                        let mut d = (got - want).abs().max_element();
                        if f == Filter::Nearest && d > 0.0 {
                            // A pixel centre within rounding of a tie between two samples may pick
                            // either: accept the CPU's pick at a point 1e-5 away.
                            let e = 1e-5;
                            for (d1, d2) in
                                [(e, 0.0), (-e, 0.0), (0.0, e), (0.0, -e), (e, -e), (-e, e)]
                            {
                                let q = Query::new(0, [b0 - d1 - d2, b1 + d1, b2 + d2], lod);
                                let alt = filter::sample(&chain, f, &q).unwrap();
                                d = d.min((got - alt).abs().max_element());
                            }
                        }
                        max = max.max(d);
                        checked += 1;
                        // Barycentrics interpolated by the rasterizer differ from ours by rounding:
                        // a few ulps of position times the colors' slope (16 samples per unit).
                        over += usize::from(d > 1e-5);
                    }
                }
                eprintln!(
                    "R={res} {}: lod {lod:.3}, {checked} pixels checked, max |diff| {max:e}, over 1e-5: {over}, background ok {bg}",
                    f.name()
                );
                assert!(checked > 2000);
                assert!(bg > 2000);
                assert_eq!(over, 0, "{} pixels over", over);
            }
        }
    });
}

#[test]
fn sphere_renders_and_bad_input_is_typed() {
    with_context("sphere_renders_and_bad_input_is_typed", |ctx| {
        let (v, _, mc) = colored_sphere(2, &[8, 16]).unwrap();
        let chain = MipChain::build(&mc);
        let proj = Mat4::perspective_rh(0.8, 1.0, 0.1, 10.0);
        let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y);
        let opts = RenderOptions {
            color_format: ColorFormat::Rgba8Unorm,
            ..RenderOptions::default()
        };
        let rend = Renderer::new(ctx, &chain, &v, opts).unwrap();
        let img = rend
            .render_offscreen(64, 64, proj * view, Vec4::new(0.0, 0.0, 0.0, 1.0))
            .unwrap();
        let covered = img.pixels.iter().filter(|c| c.x + c.y + c.z > 0.0).count();
        // The unit sphere seen from distance 3 has an angular radius of asin(1/3), so a disc of
        // NDC radius tan(asin(1/3)) / tan(0.4) = 0.836: pi 0.836^2 / 4 = 0.549 of the frame.
        let frac = covered as f32 / (64.0 * 64.0);
        eprintln!("sphere covers {frac:.3} of the frame");
        assert!((0.52..0.56).contains(&frac), "{frac}");
        assert_eq!(img.get(0, 0), Some(Vec4::new(0.0, 0.0, 0.0, 1.0)));
        let e = Renderer::new(ctx, &chain, &v[1..], RenderOptions::default()).unwrap_err();
        assert!(matches!(e, Error::LengthMismatch { .. }), "{e}");
        let mut bad = v.clone();
        bad[3].x = f32::NAN;
        let e = Renderer::new(ctx, &chain, &bad, RenderOptions::default()).unwrap_err();
        assert!(matches!(e, Error::NonFinite { index: 3, .. }), "{e}");
        let e = rend
            .render_offscreen(64, 64, Mat4::from_cols_array(&[f32::NAN; 16]), Vec4::ZERO)
            .unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }), "{e}");
        let e = rend
            .render_offscreen(1 << 20, 4, proj * view, Vec4::ZERO)
            .unwrap_err();
        assert!(matches!(e, Error::TooLarge { .. }), "{e}");
        let hw = RenderOptions {
            path: GpuPath::Hardware(meshcolors::TexelFormat::Rgba16Float),
            ..RenderOptions::default()
        };
        assert!(matches!(
            Renderer::new(ctx, &chain, &v, hw).unwrap_err(),
            Error::Unsupported(_)
        ));
    });
}
