//! The renderer on a real device against CPU sampling of the same pixels.

mod common;

use common::{gpu, grid_mesh, model_config};
use glam::{Mat4, Vec2, Vec3, Vec4};
use meshcolors::{Color, Error, Filter, MipChain, Query, filter::lod_from_footprint};
use meshcolors::{Sampler, TexelFormat};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_wgpu::{
    GpuContext, GpuPath, HardwareOptions, Image, RenderOptions, Renderer, SamplerOptions,
    WgpuSampler,
};

/// The grid mesh seen face-on, scaled so that it leaves a border: clip = (0.8 x, 0.8 y, 0.5).
fn camera() -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)) * Mat4::from_scale(Vec3::new(0.8, 0.8, 1.0))
}

fn bary2(p: Vec2, a: Vec2, b: Vec2, c: Vec2) -> [f32; 3] {
    // In f64: the reference should not add its own rounding.
    let (p, a, b, c) = (p.as_dvec2(), a.as_dvec2(), b.as_dvec2(), c.as_dvec2());
    let d = (b - a).perp_dot(c - a);
    let b1 = (p - a).perp_dot(c - a) / d;
    let b2 = (b - a).perp_dot(p - a) / d;
    [(1.0 - b1 - b2) as f32, b1 as f32, b2 as f32]
}

struct Reference {
    color: Option<Color>,
    /// Nearest filtering jumps at cell boundaries: the colors at points 1e-4 (in
    /// barycentrics) around the pixel centre are accepted too.
    alternatives: Vec<Color>,
    near_edge: bool,
}

/// What each pixel should show: the face under its centre sampled with the lod of the face's
/// (constant) screen-space derivatives.
fn reference(
    chain: &MipChain,
    pos: &[Vec3],
    tris: &[[u32; 3]],
    f: Filter,
    w: u32,
    h: u32,
) -> Vec<Reference> {
    reference_with(chain, pos, tris, f, w, h, &mut |q| {
        meshcolors::filter::sample(chain, f, &q).unwrap()
    })
}

/// [`reference`] with another sampler (the CPU texture-unit model for the hardware path).
fn reference_with(
    chain: &MipChain,
    pos: &[Vec3],
    tris: &[[u32; 3]],
    f: Filter,
    w: u32,
    h: u32,
    sample: &mut dyn FnMut(Query) -> Color,
) -> Vec<Reference> {
    let vp = camera();
    let to_px = |p: Vec3| {
        let c = vp.project_point3(p);
        Vec2::new((c.x + 1.0) * 0.5 * w as f32, (1.0 - c.y) * 0.5 * h as f32)
    };
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let mut r = Reference {
                color: None,
                alternatives: Vec::new(),
                near_edge: false,
            };
            for (face, t) in tris.iter().enumerate() {
                let [a, b, c] = t.map(|v| to_px(pos[v as usize]));
                let bc = bary2(p, a, b, c);
                let inside = bc.iter().all(|&v| v >= 0.0);
                // Within 1 pixel of an outer edge: coverage may go either way.
                let m = bary2(p + Vec2::new(1.0, 1.0), a, b, c);
                let edge_scale = (m[1] - bc[1]).abs().max((m[2] - bc[2]).abs()) + 1e-6;
                if bc.iter().all(|&v| v >= -1.5 * edge_scale) && !inside {
                    r.near_edge = true;
                }
                let lod_of = |bc: [f32; 3]| {
                    let dx = bary2(p + Vec2::X, a, b, c);
                    let dy = bary2(p + Vec2::Y, a, b, c);
                    lod_from_footprint(
                        chain.resolution(face as u32),
                        [dx[1] - bc[1], dx[2] - bc[2]],
                        [dy[1] - bc[1], dy[2] - bc[2]],
                    )
                };
                let primary = inside && r.color.is_none();
                if f == Filter::Nearest && !primary && bc.iter().all(|&v| v >= -1e-3) {
                    // On a shared edge the rasterizer may give the pixel to either face, and
                    // nearest is discontinuous between faces of different R.
                    let q = Query::new(face as u32, bc, lod_of(bc));
                    r.alternatives.push(sample(q));
                }
                if primary {
                    let dx = bary2(p + Vec2::X, a, b, c);
                    let dy = bary2(p + Vec2::Y, a, b, c);
                    let res = chain.resolution(face as u32);
                    let lod = lod_from_footprint(
                        res,
                        [dx[1] - bc[1], dx[2] - bc[2]],
                        [dy[1] - bc[1], dy[2] - bc[2]],
                    );
                    let q = Query::new(face as u32, bc, lod);
                    r.color = Some(sample(q));
                    if f == Filter::Nearest {
                        let e = 1e-4;
                        for d in [[e, 0.0], [-e, 0.0], [0.0, e], [0.0, -e], [e, -e], [-e, e]] {
                            let b = [bc[0] - d[0] - d[1], bc[1] + d[0], bc[2] + d[1]];
                            let q = Query::new(face as u32, b, lod);
                            r.alternatives.push(sample(q));
                        }
                    }
                }
            }
            out.push(r);
        }
    }
    out
}

/// (max difference over pixels both cover, pixels over `tol` away from the silhouette,
/// pixels over `tol` next to it).
fn compare(img: &Image, refs: &[Reference], clear: Color, tol: f32) -> (f32, usize, usize) {
    let (mut max, mut over, mut edge) = (0.0f32, 0, 0);
    for (got, r) in img.pixels.iter().zip(refs) {
        let want = r.color.unwrap_or(clear);
        let d = std::iter::once(want)
            .chain(r.alternatives.iter().copied())
            .map(|w| (*got - w).abs().max_element())
            .fold(f32::INFINITY, f32::min);
        if d > tol {
            if r.near_edge {
                edge += 1;
            } else {
                over += 1;
            }
        } else {
            max = max.max(d);
        }
    }
    (max, over, edge)
}

fn render(ctx: &GpuContext, chain: &MipChain, pos: &[Vec3], o: RenderOptions, w: u32) -> Image {
    let r = Renderer::new(ctx, chain, pos, o).unwrap();
    r.render_offscreen(w, w, camera(), Vec4::new(0.0, 0.0, 0.0, 0.0))
        .unwrap()
}

/// Whether the device renders to the `Rgba32Float` target these tests compare with `f32`
/// references; prints `skipped: <test>: <reason>` when not (wgpu's GL backend on llvmpipe).
/// Not a failure even with `MESHCOLORS_REQUIRE_GPU`: the device is there, and says what it
/// cannot do.
fn renders_f32(ctx: &GpuContext, test: &str) -> bool {
    let target = wgpu::TextureFormat::Rgba32Float;
    let ok = ctx
        .format_features(target)
        .allowed_usages
        .contains(wgpu::TextureUsages::RENDER_ATTACHMENT);
    if !ok {
        let reason = format!("{target:?} is not a render target on {}", ctx.describe());
        common::skipped(test, &reason);
    }
    ok
}

#[test]
fn software_renderer_matches_cpu_sampling_magnified_and_minified() {
    let Some(g) = gpu("software_renderer_matches_cpu_sampling") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !renders_f32(ctx, "software_renderer_matches_cpu_sampling") {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[4, 8, 16, 32]);
    // 96 px: faces about 26 px, lod < 0 (magnified) everywhere; 40 px: faces about 11 px,
    // R = 16 and 32 minified (lod 0.6 and 1.6, away from the nearest-level boundaries).
    for w in [96u32, 40] {
        for f in Filter::ALL {
            let o = RenderOptions {
                filter: f,
                ..Default::default()
            };
            let img = render(ctx, &chain, &pos, o, w);
            let refs = reference(&chain, &pos, &tris, f, w, w);
            let covered = refs.iter().filter(|r| r.color.is_some()).count();
            let (max, over, edge) = compare(&img, &refs, Color::ZERO, 1e-4);
            eprintln!(
                "software render {w}px {}: {covered} px covered, max diff {max:e}, \
                 {over} px over 1e-4 inside, {edge} on the silhouette",
                f.name()
            );
            assert!(covered > (w * w / 3) as usize);
            assert_eq!(over, 0, "{w}px {}: {over} pixels over tolerance", f.name());
            assert!(edge <= (4 * w) as usize, "silhouette pixels {edge}");
        }
    }
}

#[test]
fn renderer_without_mips_uploads_only_the_finest_level() {
    let Some(g) = gpu("renderer_without_mips_uploads_only_the_finest_level") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !renders_f32(ctx, "renderer_without_mips_uploads_only_the_finest_level") {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[8]);
    let o = RenderOptions {
        mips: false,
        filter: Filter::Linear,
        ..Default::default()
    };
    let r = Renderer::new(ctx, &chain, &pos, o.clone()).unwrap();
    // 45 colors per face at R = 8, and the 16-byte face entry.
    assert_eq!(r.uploaded_bytes(), tris.len() as u64 * (45 * 16 + 16));
    let w = 96;
    let img = r.render_offscreen(w, w, camera(), Color::ZERO).unwrap();
    // Magnified: the finest level is what the CPU reads too.
    let refs = reference(&chain, &pos, &tris, Filter::Linear, w, w);
    let (_, over, _) = compare(&img, &refs, Color::ZERO, 1e-4);
    assert_eq!(over, 0);
}

#[test]
fn renderer_errors_are_typed() {
    let Some(g) = gpu("renderer_errors_are_typed") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !renders_f32(ctx, "renderer_errors_are_typed") {
        return;
    }
    let (mut pos, _, chain) = grid_mesh(&[4]);
    let o = RenderOptions::default();
    assert!(matches!(
        Renderer::new(ctx, &chain, &pos[1..], o.clone()),
        Err(Error::LengthMismatch { .. })
    ));
    let r = Renderer::new(ctx, &chain, &pos, o.clone()).unwrap();
    let max = ctx.limits().max_texture_dimension_2d;
    assert_eq!(
        r.render_offscreen(max + 1, 4, camera(), Color::ZERO),
        Err(Error::TooLarge {
            what: "offscreen target",
            size: u64::from(max) + 1,
            limit: u64::from(max)
        })
    );
    assert!(matches!(
        r.render_offscreen(8, 8, Mat4::NAN, Color::ZERO),
        Err(Error::NonFinite { .. })
    ));
    let bgra = RenderOptions {
        color_format: wgpu::TextureFormat::Bgra8Unorm,
        ..o
    };
    let r = Renderer::new(ctx, &chain, &pos, bgra).unwrap();
    assert!(matches!(
        r.render_offscreen(8, 8, camera(), Color::ZERO),
        Err(Error::Unsupported(_))
    ));
    pos[3].x = f32::NAN;
    assert_eq!(
        Renderer::new(ctx, &chain, &pos, RenderOptions::default()).err(),
        Some(Error::NonFinite {
            what: "vertex position",
            index: 3
        })
    );
    // The device is still healthy after all of it.
    ctx.check_health().unwrap();
}

#[test]
fn hardware_renderer_matches_the_cpu_texture_unit_model() {
    let Some(g) = gpu("hardware_renderer_matches_the_cpu_texture_unit_model") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !renders_f32(ctx, "hardware_renderer_matches_the_cpu_texture_unit_model") {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[4, 8, 16, 32]);
    let w = 96;
    for format in [TexelFormat::Rgba8Unorm, TexelFormat::Rgba32Float] {
        // The model of the layout the renderer builds (the default), with the rule calibrated
        // on the device.
        let caps = WgpuSampler::capabilities_for(
            ctx,
            SamplerOptions {
                path: GpuPath::Hardware(format),
                ..SamplerOptions::default()
            },
        )
        .unwrap();
        let config = model_config(ctx, format, HardwareOptions::default(), caps.precision);
        let mut model = TextureUnitSampler::new(&chain, config).unwrap();
        let f = Filter::Linear;
        let o = RenderOptions {
            path: GpuPath::Hardware(format),
            filter: f,
            ..RenderOptions::default()
        };
        let img = render(ctx, &chain, &pos, o, w);
        let refs = reference_with(&chain, &pos, &tris, f, w, w, &mut |q| {
            let mut c = [Color::ZERO];
            model.sample(f, &[q], &mut c).unwrap();
            c[0]
        });
        // The GPU interpolates the corners' 4D coordinates, the model maps barycentrics
        // to the same coordinate: a few ulps apart, which on Rgba8Unorm can cross an 8-bit
        // weight step; the two also round differently (one 8-bit step, see tests/hardware.rs).
        // Measured: at most one step.
        let tol = match format {
            TexelFormat::Rgba8Unorm => 1.0 / 255.0 + 1e-6,
            _ => 1e-4,
        };
        let (max, over, edge) = compare(&img, &refs, Color::ZERO, tol);
        eprintln!(
            "hardware render {format} {}: max diff {max:e} within tolerance, {over} px over \
             {tol:e} inside, {edge} on the silhouette",
            f.name()
        );
        assert_eq!(over, 0, "{format}: {over} pixels over tolerance");
    }
}

/// The render's sampling apart from its rasterization: the queries the GPU's fragments filter
/// (its own face, interpolated barycentrics and lod), fed to the CPU reference, give the
/// rendered colors bit for bit, on any device: the GPU's rasterizer may differ from the
/// suite's, its exact filter may not.
#[test]
fn rendered_colors_are_the_cpu_filter_of_the_renders_own_queries() {
    let Some(g) = gpu("rendered_colors_are_the_cpu_filter_of_the_renders_own_queries") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !renders_f32(
        ctx,
        "rendered_colors_are_the_cpu_filter_of_the_renders_own_queries",
    ) {
        return;
    }
    let (pos, _, chain) = grid_mesh(&[2, 4, 8, 16]);
    let w = 96;
    for f in Filter::ALL {
        let o = RenderOptions {
            filter: f,
            ..RenderOptions::default()
        };
        let r = Renderer::new(ctx, &chain, &pos, o).unwrap();
        // A tilted camera, so that lods vary across the image.
        let cam = Mat4::perspective_rh(0.9, 1.0, 0.1, 10.0)
            * Mat4::look_at_rh(Vec3::new(0.3, -1.6, 1.4), Vec3::ZERO, Vec3::Z);
        let img = r.render_offscreen(w, w, cam, Color::ZERO).unwrap();
        let qs = r.render_queries_offscreen(w, w, cam).unwrap();
        assert_eq!((qs.width, qs.height), (w, w));
        let mut drawn = 0;
        for (q, c) in qs.pixels.iter().zip(&img.pixels) {
            let Some(q) = q else {
                assert_eq!(*c, Color::ZERO, "a pixel without a query was drawn");
                continue;
            };
            drawn += 1;
            let want = meshcolors::filter::sample(&chain, f, q).unwrap();
            assert_eq!(
                want.to_array().map(f32::to_bits),
                c.to_array().map(f32::to_bits),
                "{f:?} at {q:?}"
            );
        }
        assert!(drawn > (w * w / 4) as usize, "{drawn} pixels drawn");
    }
    // The hardware path filters a 4D coordinate, not barycentrics: refused, typed.
    let o = RenderOptions {
        path: GpuPath::Hardware(TexelFormat::Rgba16Float),
        ..RenderOptions::default()
    };
    let r = Renderer::new(ctx, &chain, &pos, o).unwrap();
    assert!(matches!(
        r.render_queries_offscreen(8, 8, camera()),
        Err(Error::Unsupported(_))
    ));
}
