//! The renderer on a real device against CPU sampling of the same pixels, split into
//! sampling (each drawn pixel the CPU reference of the fragment's own query, bit for bit) and
//! rasterization (the fragments' sample points against `meshcolors_cpu::raster`'s, within the
//! bounds any conformant rasterizer meets: `meshcolors_cpu::render_split`), so that a device
//! with another rasterizer (SwiftShader's 4 sub-pixel bits) is held to the same checks.

mod common;

use common::{gpu, grid_mesh, model_config};
use glam::{Mat4, Vec3};
use meshcolors::TexelFormat;
use meshcolors::{Color, Error, Filter, MipChain, Query};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_cpu::raster::GBuffer;
use meshcolors_cpu::render_split::{self, Split};
use meshcolors_wgpu::{
    GpuContext, GpuPath, HardwareOptions, RenderOptions, RenderTarget, Renderer, SamplerOptions,
    WgpuSampler,
};

/// The grid mesh seen face-on, scaled so that it leaves a border: clip = (0.8 x, 0.8 y, 0.5).
fn camera() -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)) * Mat4::from_scale(Vec3::new(0.8, 0.8, 1.0))
}

/// Our rasterization ([`meshcolors_cpu::raster`]) of the mesh seen by `cam` at `w x w`.
fn ours(pos: &[Vec3], tris: &[[u32; 3]], cam: Mat4, w: u32) -> GBuffer {
    meshcolors_cpu::raster::rasterize(pos, tris, &cam.as_dmat4(), w, w).unwrap()
}

/// Renders with `o` through `cam` and splits the image into sampling and rasterization
/// ([`render_split::split_exact`]): every drawn pixel the CPU exact filter of the fragment's
/// own query bit for bit, the rasterization within the bounds any conformant device meets.
/// Also: nothing drawn where no fragment was. Returns the split and the queries.
fn exact_split(
    ctx: &GpuContext,
    chain: &MipChain,
    (pos, tris): (&[Vec3], &[[u32; 3]]),
    o: RenderOptions,
    cam: Mat4,
    w: u32,
) -> (Split, Vec<Option<Query>>) {
    let f = o.filter;
    let r = Renderer::new(ctx, chain, pos, o).unwrap();
    let img = r.render_offscreen(w, w, cam, Color::ZERO).unwrap();
    let qs = r.render_queries_offscreen(w, w, cam).unwrap();
    assert_eq!((qs.width, qs.height), (w, w));
    for (q, c) in qs.pixels.iter().zip(&img.pixels) {
        if q.is_none() {
            assert_eq!(*c, Color::ZERO, "a pixel without a query was drawn");
        }
    }
    let s = render_split::split_exact(&ours(pos, tris, cam, w), chain, f, &qs.pixels, &img.pixels)
        .unwrap();
    eprintln!("exact render {w}px {}: {}", f.name(), s.describe());
    assert!(s.passes(), "{}: {}", f.name(), s.describe());
    (s, qs.pixels)
}

#[test]
fn software_renderer_matches_cpu_sampling_magnified_and_minified() {
    let test = "software_renderer_matches_cpu_sampling_magnified_and_minified";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !common::f32_target_or_skip(ctx, test) {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[4, 8, 16, 32]);
    // 96 px: faces about 26 px, magnified (lod < 0) at R <= 16, lod 0.32 at R = 32; 40 px:
    // faces about 11 px, R = 16 and 32 minified (lod 0.6 and 1.6).
    for w in [96u32, 40] {
        for f in Filter::ALL {
            let o = RenderOptions {
                filter: f,
                ..RenderOptions::exact(ctx)
            };
            let (s, qs) = exact_split(ctx, &chain, (&pos, &tris), o, camera(), w);
            assert!(s.drawn > (w * w / 3) as usize, "{} drawn", s.drawn);
            let lods = qs.iter().flatten().map(|q| q.lod);
            let (lo, hi) = lods.fold((f32::MAX, f32::MIN), |(a, b), l| (a.min(l), b.max(l)));
            if w == 96 {
                assert!(lo < -1.0 && hi < 0.5, "magnified: lods {lo}..{hi}");
            } else {
                assert!(hi > 1.5, "minified: lods {lo}..{hi}");
            }
        }
    }
}

#[test]
fn renderer_without_mips_uploads_only_the_finest_level() {
    let Some(g) = gpu("renderer_without_mips_uploads_only_the_finest_level") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !common::f32_target_or_skip(ctx, "renderer_without_mips_uploads_only_the_finest_level") {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[8]);
    let o = RenderOptions {
        mips: false,
        filter: Filter::Linear,
        ..RenderOptions::exact(ctx)
    };
    let r = Renderer::new(ctx, &chain, &pos, o.clone()).unwrap();
    // 45 colors per face at R = 8, and the 16-byte face entry.
    assert_eq!(r.uploaded_bytes(), tris.len() as u64 * (45 * 16 + 16));
    drop(r);
    // Magnified: the finest level is what the CPU reads too.
    exact_split(ctx, &chain, (&pos, &tris), o, camera(), 96);
}

#[test]
fn renderer_errors_are_typed() {
    let Some(g) = gpu("renderer_errors_are_typed") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !common::f32_target_or_skip(ctx, "renderer_errors_are_typed") {
        return;
    }
    let (mut pos, _, chain) = grid_mesh(&[4]);
    let o = RenderOptions::exact(ctx);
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
    // A render target a `Frame` cannot hold: the readback is refused, typed.
    let packed = RenderOptions {
        target: RenderTarget::new(wgpu::TextureFormat::Rgb10a2Unorm),
        ..o
    };
    let r = Renderer::new(ctx, &chain, &pos, packed).unwrap();
    assert!(matches!(
        r.render_offscreen(8, 8, camera(), Color::ZERO),
        Err(Error::Unsupported(_))
    ));
    pos[3].x = f32::NAN;
    assert_eq!(
        Renderer::new(ctx, &chain, &pos, RenderOptions::exact(ctx)).err(),
        Some(Error::NonFinite {
            what: "vertex position",
            index: 3
        })
    );
    // The device is still healthy after all of it.
    ctx.check_health().unwrap();
}

/// The hardware renderer split into sampling and rasterization: every drawn pixel is the CPU
/// texture-unit model (the layout the renderer builds, the rule calibrated on the device) of
/// the fragment's own 4D coordinate and lod, bit for bit, and the coordinates, mapped back to
/// barycentrics, are a conformant rasterization.
#[test]
fn hardware_renderer_matches_the_cpu_texture_unit_model() {
    let test = "hardware_renderer_matches_the_cpu_texture_unit_model";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    if !common::f32_target_or_skip(ctx, test) {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[4, 8, 16, 32]);
    let w = 96;
    // Face-on and magnified, then tilted (lods vary, trilinear blends levels).
    let tilted = Mat4::perspective_rh(0.9, 1.0, 0.1, 10.0)
        * Mat4::look_at_rh(Vec3::new(0.3, -1.6, 1.4), Vec3::ZERO, Vec3::Z);
    for format in [TexelFormat::Rgba8Unorm, TexelFormat::Rgba32Float] {
        // Rgba8Unorm filters everywhere; Rgba32Float needs FLOAT32_FILTERABLE (not on GL).
        if let Err(e) = meshcolors_wgpu::check_filterable(ctx, format) {
            assert_ne!(format, TexelFormat::Rgba8Unorm, "{e}");
            eprintln!("skipped format {format}: {e}");
            continue;
        }
        let _caps = WgpuSampler::capabilities_for(
            ctx,
            SamplerOptions {
                path: GpuPath::Hardware(format),
                ..SamplerOptions::default()
            },
        )
        .unwrap();
        let config = model_config(ctx, format, HardwareOptions::default());
        let model = TextureUnitSampler::new(&chain, config).unwrap();
        for (cam, filters) in [
            (camera(), &[Filter::Linear][..]),
            (tilted, &Filter::ALL[..]),
        ] {
            for &f in filters {
                let o = RenderOptions {
                    path: GpuPath::Hardware(format),
                    filter: f,
                    ..RenderOptions::exact(ctx)
                };
                let r = Renderer::new(ctx, &chain, &pos, o).unwrap();
                let img = r.render_offscreen(w, w, cam, Color::ZERO).unwrap();
                let coords = r.render_coords_offscreen(w, w, cam).unwrap();
                let s = render_split::split_hardware(
                    &ours(&pos, &tris, cam, w),
                    &chain,
                    &model,
                    f,
                    &coords.pixels,
                    &img.pixels,
                )
                .unwrap();
                eprintln!("hardware render {format} {}: {}", f.name(), s.describe());
                assert!(s.passes(), "{format} {}: {}", f.name(), s.describe());
                assert!(s.drawn > (w * w / 4) as usize, "{} drawn", s.drawn);
            }
        }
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
    if !common::f32_target_or_skip(
        ctx,
        "rendered_colors_are_the_cpu_filter_of_the_renders_own_queries",
    ) {
        return;
    }
    let (pos, tris, chain) = grid_mesh(&[2, 4, 8, 16]);
    let w = 96;
    // A tilted camera, so that lods vary across the image.
    let cam = Mat4::perspective_rh(0.9, 1.0, 0.1, 10.0)
        * Mat4::look_at_rh(Vec3::new(0.3, -1.6, 1.4), Vec3::ZERO, Vec3::Z);
    for f in Filter::ALL {
        let o = RenderOptions {
            filter: f,
            ..RenderOptions::exact(ctx)
        };
        let (s, _) = exact_split(ctx, &chain, (&pos, &tris), o, cam, w);
        assert!(s.drawn > (w * w / 4) as usize, "{} pixels drawn", s.drawn);
    }
    // The hardware path filters a 4D coordinate, not barycentrics: refused, typed.
    let o = RenderOptions {
        path: GpuPath::Hardware(TexelFormat::Rgba16Float),
        ..RenderOptions::exact(ctx)
    };
    let r = Renderer::new(ctx, &chain, &pos, o).unwrap();
    assert!(matches!(
        r.render_queries_offscreen(8, 8, camera()),
        Err(Error::Unsupported(_))
    ));
    // And the exact path has no 4D coordinates.
    let r = Renderer::new(ctx, &chain, &pos, RenderOptions::exact(ctx)).unwrap();
    assert!(matches!(
        r.render_coords_offscreen(8, 8, camera()),
        Err(Error::Unsupported(_))
    ));
}

/// The pipeline state a host's renderer sets: 4x MSAA resolved offscreen, where each pixel
/// whose samples one face covers gets the single-sample render's bits (the fragment shader runs
/// once per pixel, at its centre) and silhouette pixels are mixed; additive blending onto the
/// clear color; `Equal` depth with writes off drawing nothing new over a cleared depth of 1.
#[test]
fn renderer_multisamples_blends_and_takes_the_depth_state() {
    let test = "renderer_multisamples_blends_and_takes_the_depth_state";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (pos, tris, chain) = grid_mesh(&[4, 8]);
    let w = 64;
    let cam = camera();
    // Rgba16Float: resolvable and blendable everywhere WebGPU runs.
    let base = RenderOptions {
        target: RenderTarget {
            color_format: wgpu::TextureFormat::Rgba16Float,
            ..RenderTarget::default()
        },
        filter: Filter::Linear,
        ..RenderOptions::default()
    };
    let one = Renderer::new(ctx, &chain, &pos, base.clone()).unwrap();
    let img1 = one.render_offscreen(w, w, cam, Color::ZERO).unwrap();
    let four = Renderer::new(
        ctx,
        &chain,
        &pos,
        RenderOptions {
            target: base.target.clone().with_samples(4),
            ..base.clone()
        },
    )
    .unwrap();
    let img4 = four.render_offscreen(w, w, cam, Color::ZERO).unwrap();
    // Interior: the pixel and its 8 neighbours on one face of our rasterization.
    let gb = ours(&pos, &tris, cam, w);
    let face = |x: i64, y: i64| -> Option<u32> {
        if x < 0 || y < 0 || x >= i64::from(w) || y >= i64::from(w) {
            return None;
        }
        gb.pixels[(y * i64::from(w) + x) as usize].map(|f| f.face)
    };
    let (mut interior, mut edges_differing) = (0, 0);
    for y in 0..i64::from(w) {
        for x in 0..i64::from(w) {
            let k = (y * i64::from(w) + x) as usize;
            let c = face(x, y);
            let inside =
                c.is_some() && (-1..=1).all(|dy| (-1..=1).all(|dx| face(x + dx, y + dy) == c));
            let bits = |c: Color| c.to_array().map(f32::to_bits);
            if inside {
                interior += 1;
                assert_eq!(bits(img4.pixels[k]), bits(img1.pixels[k]), "pixel {x},{y}");
            } else if bits(img4.pixels[k]) != bits(img1.pixels[k]) {
                edges_differing += 1;
            }
        }
    }
    eprintln!("4x MSAA: {interior} interior pixels equal, {edges_differing} edge pixels mixed");
    assert!(interior > (w * w / 3) as usize, "{interior}");
    assert!(edges_differing > 0, "MSAA changed nothing at edges");
    // Sample counts WebGPU does not have are refused, typed.
    let bad = RenderOptions {
        target: base.target.clone().with_samples(2),
        ..base.clone()
    };
    assert!(matches!(
        Renderer::new(ctx, &chain, &pos, bad),
        Err(Error::Unsupported(_))
    ));
    // Additive blending onto the clear color: each drawn pixel is its color plus the clear, to
    // the rounding of the f16 target (half an f16 ulp of the sum, plus the one of the term).
    let clear = Color::new(0.25, 0.25, 0.25, 0.0);
    let add = wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    };
    let blended = Renderer::new(
        ctx,
        &chain,
        &pos,
        RenderOptions {
            target: base.target.clone().with_blend(wgpu::BlendState {
                color: add,
                alpha: add,
            }),
            ..base.clone()
        },
    )
    .unwrap();
    let imgb = blended.render_offscreen(w, w, cam, clear).unwrap();
    let mut drawn = 0;
    // The same device rasterizes both renders, so every pixel compares (background too:
    // nothing drawn there, the clear stays).
    for (k, got) in imgb.pixels.iter().enumerate() {
        let want = img1.pixels[k] + clear;
        // An f16 ulp is 2^-10 below 2 and 2^-9 up to 4: the sum's rounding plus the term's.
        let d = (*got - want).abs().max_element();
        assert!(d <= 2.0f32.powi(-9), "pixel {k}: {got} vs {want} ({d:e})");
        drawn += usize::from(gb.pixels[k].is_some());
    }
    assert!(drawn > (w * w / 3) as usize, "{drawn}");
    // `Equal` against the cleared depth of 1 with writes off: no face passes.
    let equal = Renderer::new(
        ctx,
        &chain,
        &pos,
        RenderOptions {
            target: RenderTarget {
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Equal),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                ..base.target.clone()
            },
            ..base.clone()
        },
    )
    .unwrap();
    let imge = equal.render_offscreen(w, w, cam, clear).unwrap();
    assert!(imge.pixels.iter().all(|c| *c == clear));
}
