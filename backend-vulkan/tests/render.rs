//! The renderer, both paths, on a real device, pixel by pixel against the CPU models.

mod common;
#[path = "common/scene.rs"]
mod scene;

use common::with_context;
use meshcolors::glam::{DMat4, Mat4, Vec3, Vec4};
use meshcolors::{Error, Filter, MeshColors, MipChain, Resolution, TexelFormat, Topology, filter};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_cpu::raster::rasterize;
use meshcolors_cpu::render_split::{self, Split};
use meshcolors_vulkan::{ColorFormat, GpuPath, RenderOptions, RenderTarget, Renderer};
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

/// Renders `chain` on `TRI` with `path` and `filter` at 96x80 and splits the image into
/// sampling and rasterization (`meshcolors_cpu::render_split`): every drawn pixel the CPU
/// reference of the fragment's own query bit for bit (the exact filter of its barycentric
/// query; the texture-unit `model` of its 4D coordinate on the hardware path), and the
/// fragments' sample points within the bounds any conformant rasterizer meets against
/// `meshcolors_cpu::raster`'s. Also: the background is untouched where nothing was drawn.
fn flat_triangle(
    ctx: &meshcolors_vulkan::GpuContext,
    chain: &MipChain,
    path: GpuPath,
    f: Filter,
    model: Option<&TextureUnitSampler>,
) -> Split {
    let (w, h) = (96u32, 80u32);
    let opts = RenderOptions {
        filter: f,
        path,
        ..RenderOptions::default()
    };
    let rend = Renderer::new(ctx, chain, &TRI, opts).unwrap();
    let clear = Vec4::ZERO;
    let img = rend.render_offscreen(w, h, Mat4::IDENTITY, clear).unwrap();
    let ours = rasterize(&TRI, &[[0, 1, 2]], &DMat4::IDENTITY, w, h).unwrap();
    let (s, drawn): (Split, Vec<bool>) = match (path, model) {
        (GpuPath::Exact, None) => {
            let qs = rend.render_queries_offscreen(w, h, Mat4::IDENTITY).unwrap();
            let s = render_split::split_exact(&ours, chain, f, &qs.pixels, &img.pixels);
            (s.unwrap(), qs.pixels.iter().map(Option::is_some).collect())
        }
        (GpuPath::Hardware(_), Some(model)) => {
            let cs = rend.render_coords_offscreen(w, h, Mat4::IDENTITY).unwrap();
            let s = render_split::split_hardware(&ours, chain, model, f, &cs.pixels, &img.pixels);
            (s.unwrap(), cs.pixels.iter().map(Option::is_some).collect())
        }
        _ => panic!("the hardware path needs its model, the exact path none"),
    };
    // Held to this device's own snapping bound, not only the APIs' minimum.
    let s = s.with_subpixel_bits(ctx.limits().sub_pixel_precision_bits);
    eprintln!(
        "{path:?} R={} {}: {}",
        chain.resolution(0).get(),
        f.name(),
        s.describe()
    );
    let background = drawn
        .iter()
        .zip(&img.pixels)
        .filter(|(d, c)| !**d && **c == clear)
        .count();
    assert_eq!(background, drawn.iter().filter(|d| !**d).count());
    // The triangle covers half the NDC square at 0.9 of its side: 0.405 of the frame.
    assert!(s.drawn > (w * h) as usize * 2 / 5, "{} drawn", s.drawn);
    assert!(background > 2000);
    s
}

#[test]
fn flat_triangle_matches_the_cpu_model_per_pixel() {
    with_context("flat_triangle_matches_the_cpu_model_per_pixel", |ctx| {
        // 16: magnified (lod < 0); 256: minified, trilinear blends two levels.
        for res in [16, 256] {
            let chain = random_triangle(res);
            for f in Filter::ALL {
                let s = flat_triangle(ctx, &chain, GpuPath::Exact, f, None);
                assert!(s.passes(), "{}", s.describe());
            }
        }
    });
}

/// The hardware renderer against the CPU texture-unit model (the layout it builds, the rule
/// calibrated on the device) of each fragment's own 4D coordinate and lod, bit for bit.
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
                    let model = TextureUnitSampler::new(&chain, config).unwrap();
                    for f in Filter::ALL {
                        let path = GpuPath::Hardware(format);
                        let s = flat_triangle(ctx, &chain, path, f, Some(&model));
                        assert!(s.passes(), "{format} {}: {}", f.name(), s.describe());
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
            target: RenderTarget {
                color_format: ColorFormat::Rgba8Unorm,
                ..RenderTarget::default()
            },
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
                    target: RenderTarget::default(),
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
