//! Hardware anisotropic rendering on a grazing plane, the cases both GPU backends run
//! (`backend-wgpu/tests/anisotropic.rs`, `backend-vulkan/tests/anisotropic.rs`): it renders, its
//! options are checked, and it is compared with the exact anisotropic path
//! (`meshcolors::anisotropic`).

use meshcolors::anisotropic::{self, AnisotropicOptions, FootprintQuery};
use meshcolors::glam::{DVec4, Vec3, Vec4};
use meshcolors::{Error, Filter, MeshColors, MipChain, Resolution, TexelFormat, Topology, shapes};
use meshcolors_cpu::Camera;
use meshcolors_cpu::raster::rasterize;
use meshcolors_gpu::{GpuPath, HardwareOptions};

use super::render::{Geometry, RenderCase, SceneRenderer};

/// The hardware path with `format` and the anisotropy clamp `anisotropic`, trilinear.
pub fn hardware(format: TexelFormat, anisotropic: Option<u16>) -> RenderCase {
    RenderCase {
        anisotropic,
        ..RenderCase::hardware(format, Filter::Trilinear)
    }
}

/// The linear pixels of the grazing plane rendered with `case`.
fn render(
    b: &dyn SceneRenderer,
    chain: &MipChain,
    positions: &[Vec3],
    cam: &Camera,
    case: RenderCase,
) -> Result<Vec<Vec4>, Error> {
    let size = (cam.width, cam.height);
    let frame = b.render(
        chain,
        Geometry::Positions(positions),
        case,
        cam.view_proj_f32(),
        size,
    )?;
    Ok(frame.pixels)
}

/// The conformance suite's `grazing-plane`: 16 x 16 unit quads at R = 16, smooth waves, seen
/// from 0.5 above and 3 before the near edge (every pixel 80.5 degrees or more from the
/// normal), 256 x 128.
pub fn grazing() -> (MipChain, Vec<Vec3>, Vec<[u32; 3]>, Camera) {
    let shape = shapes::grid(16);
    let topo = Topology::from_triangles(&shape.faces, shape.positions.len() as u32).unwrap();
    let rs = vec![Resolution::new(16).unwrap(); shape.faces.len()];
    let colors = MeshColors::from_fn(topo, &rs, &shape.positions, |s| {
        let p = s.position;
        let w = |fx: f64, fy: f64, phase: f64| {
            (0.5 + 0.4 * (std::f64::consts::TAU * (fx * p.x + fy * p.y) + phase).sin()) as f32
        };
        Vec4::new(w(1.3, 0.45, 0.0), w(0.35, 1.1, 1.0), w(0.9, -0.8, 2.0), 1.0)
    })
    .unwrap();
    let camera = Camera {
        eye: Vec3::new(8.0, -3.0, 0.5),
        target: Vec3::new(8.0, 6.0, 0.0),
        up: Vec3::Z,
        fov_y_degrees: 16.0,
        width: 256,
        height: 128,
        near: 0.05,
        far: 40.0,
    };
    (
        MipChain::build(&colors),
        shape.positions,
        shape.faces,
        camera,
    )
}

/// Per pixel, the exact anisotropic gold of the CPU rasterizer's footprint, `None` for the
/// background and for pixels within 1 px of it (the plane's outline, where another
/// rasterizer may cover another set of pixels).
pub fn gold(
    chain: &MipChain,
    positions: &[Vec3],
    faces: &[[u32; 3]],
    cam: &Camera,
) -> Vec<Option<DVec4>> {
    let g = rasterize(positions, faces, &cam.view_proj(), cam.width, cam.height).unwrap();
    let (w, h) = (cam.width as i64, cam.height as i64);
    let covered = |x: i64, y: i64| {
        (0..w).contains(&x) && (0..h).contains(&y) && g.pixels[(y * w + x) as usize].is_some()
    };
    let opts = AnisotropicOptions::default();
    (0..w * h)
        .map(|n| {
            let (x, y) = (n % w, n / w);
            let inner = (-1..=1).all(|dy| (-1..=1).all(|dx| covered(x + dx, y + dy)));
            let f = g.pixels[n as usize].filter(|_| inner)?;
            let q = FootprintQuery::new(f.face, f.bary, f.db_dx, f.db_dy);
            Some(anisotropic::sample_f64(chain, &q, &opts).unwrap())
        })
        .collect()
}

/// The RMS difference of `img` from `gold` over the pixels with a gold value, and their count.
pub fn rms(gold: &[Option<DVec4>], img: &[Vec4]) -> (f64, usize) {
    let (mut s, mut n) = (0.0, 0);
    for (g, c) in gold.iter().zip(img) {
        if let Some(g) = g {
            let d = c.as_dvec4() - *g;
            s += d.dot(d);
            n += 1;
        }
    }
    ((s / (4 * n.max(1)) as f64).sqrt(), n)
}

/// The anisotropic mode draws the same pixels as trilinear; with a clamp of 1 it is trilinear
/// bit for bit (one probe; the layout has one mip, so the sampler's own level of detail picks
/// nothing); with 16 it filters differently on most of the plane. Its error against the exact
/// anisotropic path is printed, not asserted: the device's scheme is its own (measured in the
/// conformance suite: SwiftShader as close as the CPU model's plain hardware, lavapipe 22.3
/// farther than trilinear), so no direction holds on every device.
pub fn anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear(b: &dyn SceneRenderer) {
    {
        let (chain, positions, faces, cam) = grazing();
        let gold = gold(&chain, &positions, &faces, &cam);
        for format in [TexelFormat::Rgba32Float, TexelFormat::Rgba8Unorm] {
            // Rgba8Unorm filters everywhere; Rgba32Float needs FLOAT32_FILTERABLE (not on GL).
            if let Err(e) = b.check_filterable(format) {
                assert_ne!(format, TexelFormat::Rgba8Unorm, "{e}");
                eprintln!("skipped format {format}: {e}");
                continue;
            }
            let tri = render(b, &chain, &positions, &cam, hardware(format, None)).unwrap();
            let one = render(b, &chain, &positions, &cam, hardware(format, Some(1))).unwrap();
            let an = render(b, &chain, &positions, &cam, hardware(format, Some(16))).unwrap();
            let bits = |c: &Vec4| c.to_array().map(f32::to_bits);
            assert!(
                tri.iter().zip(&one).all(|(a, b)| bits(a) == bits(b)),
                "{format:?}: a clamp of 1 is not trilinear"
            );
            // Coverage: the background (zero alpha) is the same; the plane's alpha is 1.
            assert!(
                tri.iter()
                    .zip(&an)
                    .all(|(a, b)| (a.w == 0.0) == (b.w == 0.0))
            );
            let (mut covered, mut differ) = (0, 0);
            for (g, (a, b)) in gold.iter().zip(tri.iter().zip(&an)) {
                if g.is_some() {
                    covered += 1;
                    differ += usize::from((*a - *b).abs().max_element() > 1e-3);
                }
            }
            assert!(covered > 10_000, "{covered} pixels");
            // Footprints thinner than 1:2 everywhere but the nearest rows: anisotropic
            // filtering reads other texels there.
            assert!(
                differ > covered / 2,
                "{format:?}: {differ} of {covered} differ"
            );
            let (e_tri, _) = rms(&gold, &tri);
            let (e_an, _) = rms(&gold, &an);
            eprintln!(
                "{} {format:?}: {covered} pixels, rms vs the exact anisotropic path: trilinear \
                 {e_tri:.4e}, anisotropic {e_an:.4e}",
                b.describe()
            );
        }
    }
}

/// Bad anisotropic options are a typed error before anything is built. On `Rgba8Unorm`, which
/// every device filters, so that nothing else refuses them.
pub fn anisotropic_options_the_renderer_cannot_do_are_unsupported(b: &dyn SceneRenderer) {
    {
        let (chain, positions, _, cam) = grazing();
        let good = render(
            b,
            &chain,
            &positions,
            &cam,
            hardware(TexelFormat::Rgba8Unorm, Some(16)),
        );
        assert!(good.is_ok(), "{good:?}");
        let bad = [
            RenderCase {
                path: GpuPath::Exact,
                ..hardware(TexelFormat::Rgba8Unorm, Some(16))
            },
            RenderCase {
                filter: Filter::Linear,
                ..hardware(TexelFormat::Rgba8Unorm, Some(16))
            },
            hardware(TexelFormat::Rgba8Unorm, Some(0)),
            hardware(TexelFormat::Rgba8Unorm, Some(17)),
            RenderCase {
                hardware: HardwareOptions {
                    placement: meshcolors::LevelPlacement::Halving,
                    ..Default::default()
                },
                ..hardware(TexelFormat::Rgba8Unorm, Some(16))
            },
        ];
        for o in bad {
            let got = render(b, &chain, &positions, &cam, o);
            assert!(matches!(got, Err(Error::Unsupported(_))), "{o:?}: {got:?}");
        }
    }
}
