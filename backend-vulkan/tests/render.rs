//! The renderer, both paths, on a real device, pixel by pixel against the CPU models.

mod common;
#[path = "common/scene.rs"]
mod scene;

use common::with_context;
use meshcolors::glam::{Mat4, Vec3, Vec4};
use meshcolors::{
    Error, Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat, Topology, filter,
};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_vulkan::{ColorFormat, GpuPath, RenderOptions, Renderer};
use scene::{Rng, colored_sphere};

/// One triangle in the `z = 0.5` plane under an identity camera: every pixel's barycentrics
/// and lod follow from its centre, so the image can be checked against a CPU model pixel by
/// pixel. Pixels within 1.5 px of an edge are left out (coverage and derivative quads there).
const TRI: [Vec3; 3] = [
    Vec3::new(-0.9, -0.9, 0.5),
    Vec3::new(0.9, -0.9, 0.5),
    Vec3::new(-0.9, 0.9, 0.5),
];

fn random_triangle(res: u32) -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let mut rng = Rng::new(3);
    let mc = MeshColors::from_fn(topo, &[Resolution::new(res).unwrap()], &TRI, |_| {
        Vec4::new(rng.f32(), rng.f32(), rng.f32(), 1.0)
    })
    .unwrap();
    MipChain::build(&mc)
}

struct Stats {
    max: f32,
    checked: usize,
    over: usize,
    background: usize,
}

/// Renders `chain` on `TRI` with `path` and `filter` and compares each interior pixel with
/// `reference(query)`; nearest also accepts the pick at a point 1e-5 away (a pixel centre
/// within rounding of a tie may pick either sample).
fn flat_triangle(
    ctx: &meshcolors_vulkan::Context,
    chain: &MipChain,
    path: GpuPath,
    f: Filter,
    tol: f32,
    reference: &mut dyn FnMut(&Query) -> Vec4,
) -> Stats {
    let (w, h) = (96u32, 80u32);
    let opts = RenderOptions {
        filter: f,
        path,
        ..RenderOptions::default()
    };
    let rend = Renderer::new(ctx, chain, &TRI, opts).unwrap();
    let img = rend
        .render_offscreen(w, h, Mat4::IDENTITY, Vec4::new(0.0, 0.0, 0.0, 0.0))
        .unwrap();
    // b1 grows with x, b2 with y (NDC): x = -0.9 + 1.8 b1, y = -0.9 + 1.8 b2.
    let (db1_dx, db2_dy) = (2.0 / w as f32 / 1.8, -2.0 / h as f32 / 1.8);
    let lod = filter::lod_from_footprint(chain.resolution(0), [db1_dx, 0.0], [0.0, db2_dy]);
    let mut st = Stats {
        max: 0.0,
        checked: 0,
        over: 0,
        background: 0,
    };
    let margin = 1.5 * 2.0 / w.min(h) as f32 / 1.8;
    for y in 0..h {
        for x in 0..w {
            let nx = 2.0 * (x as f32 + 0.5) / w as f32 - 1.0;
            let ny = 1.0 - 2.0 * (y as f32 + 0.5) / h as f32;
            let b1 = (nx + 0.9) / 1.8;
            let b2 = (ny + 0.9) / 1.8;
            let b0 = 1.0 - b1 - b2;
            let got = img.get(x, y).unwrap();
            if b0 < -margin || b1 < -margin || b2 < -margin {
                st.background += usize::from(got == Vec4::ZERO);
                continue;
            }
            if b0 < margin || b1 < margin || b2 < margin {
                continue;
            }
            let mut d = (got - reference(&Query::new(0, [b0, b1, b2], lod)))
                .abs()
                .max_element();
            if f == Filter::Nearest && d > tol {
                let e = 1e-5;
                for (d1, d2) in [(e, 0.0), (-e, 0.0), (0.0, e), (0.0, -e), (e, -e), (-e, e)] {
                    let q = Query::new(0, [b0 - d1 - d2, b1 + d1, b2 + d2], lod);
                    d = d.min((got - reference(&q)).abs().max_element());
                }
            }
            st.max = st.max.max(d);
            st.checked += 1;
            st.over += usize::from(d > tol);
        }
    }
    eprintln!(
        "{path:?} R={} {}: lod {lod:.3}, {} pixels checked, max |diff| {:e}, over {tol:e}: {}, background ok {}",
        chain.resolution(0).get(),
        f.name(),
        st.checked,
        st.max,
        st.over,
        st.background
    );
    assert!(st.checked > 2000);
    assert!(st.background > 2000);
    st
}

#[test]
fn flat_triangle_matches_the_cpu_model_per_pixel() {
    with_context("flat_triangle_matches_the_cpu_model_per_pixel", |ctx| {
        // 16: magnified (lod < 0); 256: minified, trilinear blends two levels.
        for res in [16, 256] {
            let chain = random_triangle(res);
            for f in Filter::ALL {
                // Barycentrics interpolated by the rasterizer differ from ours by rounding: a
                // few ulps of position times the colors' slope.
                let st = flat_triangle(ctx, &chain, GpuPath::Software, f, 1e-5, &mut |q| {
                    filter::sample(&chain, f, q).unwrap()
                });
                assert_eq!(st.over, 0);
            }
        }
    });
}

/// The hardware renderer against the CPU texture-unit model. The rasterizer interpolates the
/// corners' layout coordinates; the model forms them from the barycentrics: the two differ by
/// rounding, so a UNORM result may land one 8-bit step (or one sub-texel weight step) away.
#[test]
fn hardware_renderer_matches_the_texture_unit_model_per_pixel() {
    with_context(
        "hardware_renderer_matches_the_texture_unit_model_per_pixel",
        |ctx| {
            for res in [16, 256] {
                let chain = random_triangle(res);
                for format in meshcolors_vulkan::filterable_formats(ctx) {
                    let hw = meshcolors_vulkan::HardwareOptions::default();
                    let config = common::model_config(ctx, format, hw);
                    let mut model = TextureUnitSampler::new(&chain, config).unwrap();
                    let (tol, allowed) = match format {
                        // One 8-bit step plus one sub-texel weight step of a full-range texel pair.
                        TexelFormat::Rgba8Unorm => (2.0 / 255.0 + 1e-6, 0),
                        _ => (2e-4, 0),
                    };
                    for f in Filter::ALL {
                        let st = flat_triangle(
                            ctx,
                            &chain,
                            GpuPath::Hardware(format),
                            f,
                            tol,
                            &mut |q| {
                                let mut o = [Vec4::ZERO];
                                model.sample(f, std::slice::from_ref(q), &mut o).unwrap();
                                o[0]
                            },
                        );
                        assert!(
                            st.over <= allowed,
                            "{format} {}: {} over",
                            f.name(),
                            st.over
                        );
                    }
                }
            }
        },
    );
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
    });
}

/// The render's sampling apart from its rasterization: the queries the device's fragments
/// filter (its own face, interpolated barycentrics and lod), fed to the CPU reference, give
/// the rendered colors bit for bit, on any device.
#[test]
fn rendered_colors_are_the_cpu_filter_of_the_renders_own_queries() {
    with_context(
        "rendered_colors_are_the_cpu_filter_of_the_renders_own_queries",
        |ctx| {
            let chain = random_triangle(16);
            let w = 64;
            // A tilted camera, so that lods vary across the image.
            let cam = Mat4::perspective_rh(0.9, 1.0, 0.1, 10.0)
                * Mat4::look_at_rh(Vec3::new(0.3, -1.2, 1.6), Vec3::new(0.0, 0.0, 0.5), Vec3::Z);
            for f in Filter::ALL {
                let o = RenderOptions {
                    filter: f,
                    color_format: ColorFormat::Rgba32Float,
                    ..RenderOptions::default()
                };
                let r = Renderer::new(ctx, &chain, &TRI, o).unwrap();
                let img = r.render_offscreen(w, w, cam, Vec4::ZERO).unwrap();
                let qs = r.render_queries_offscreen(w, w, cam).unwrap();
                assert_eq!((qs.width, qs.height), (w, w));
                let mut drawn = 0;
                for (q, c) in qs.pixels.iter().zip(&img.pixels) {
                    let Some(q) = q else {
                        assert_eq!(*c, Vec4::ZERO, "a pixel without a query was drawn");
                        continue;
                    };
                    drawn += 1;
                    let want = filter::sample(&chain, f, q).unwrap();
                    assert_eq!(
                        want.to_array().map(f32::to_bits),
                        c.to_array().map(f32::to_bits),
                        "{f:?} at {q:?}"
                    );
                }
                assert!(drawn > (w * w / 8) as usize, "{drawn} pixels drawn");
            }
            let o = RenderOptions {
                path: GpuPath::Hardware(TexelFormat::Rgba16Float),
                ..RenderOptions::default()
            };
            let r = Renderer::new(ctx, &chain, &TRI, o).unwrap();
            assert!(matches!(
                r.render_queries_offscreen(8, 8, Mat4::IDENTITY),
                Err(Error::Unsupported(_))
            ));
        },
    );
}
