//! The renderer in a caller's frame: several views (cameras, viewports) and instances drawn
//! into the caller's own pass, each draw seeing its own view; the caller's fragment shader
//! with the library prepended; sRGB targets.
//!
//! The reference for a view or an instance is a render the crate already checks against the
//! CPU (`Renderer::render_offscreen`, tests/render.rs) of the same scene made exact: a half of
//! the caller's target through an integer viewport offset rasterizes as a target of its own,
//! and an instance translated by a small power-of-two step moves positions that are multiples
//! of 1/2 exactly, so the translated draw is the draw of the translated positions, bit for bit.

mod common;

use common::{Readback, gpu, pattern, readback};
use glam::{Mat4, Vec3, Vec4};
use meshcolors::srgb::srgb_encode;
use meshcolors::{Color, Error, MeshColors, MipChain, Resolution, TexelFormat, Topology};
use meshcolors_wgpu::{
    FragmentShader, Frame, GpuContext, GpuPath, Instance, RenderOptions, RenderTarget, Renderer,
    TargetTextures, View, read_texture, wgpu,
};

/// A 2 x 2 grid of quads over [-0.5, 0.5]^2 (positions multiples of 1/2) whose centre is lifted
/// to z = 0.5, so that the faces' normals differ; 8 faces at R = 8.
fn pyramid() -> (Vec<Vec3>, MipChain) {
    let mut pos = Vec::new();
    for y in 0..3 {
        for x in 0..3 {
            let z = if (x, y) == (1, 1) { 0.5 } else { 0.0 };
            pos.push(Vec3::new(-0.5 + 0.5 * x as f32, -0.5 + 0.5 * y as f32, z));
        }
    }
    let id = |x: u32, y: u32| y * 3 + x;
    let mut tris = Vec::new();
    for y in 0..2 {
        for x in 0..2 {
            tris.push([id(x, y), id(x + 1, y), id(x, y + 1)]);
            tris.push([id(x + 1, y + 1), id(x, y + 1), id(x + 1, y)]);
        }
    }
    let topo = Topology::from_triangles(&tris, 9).unwrap();
    let res = vec![Resolution::new(8).unwrap(); tris.len()];
    let colors =
        MeshColors::from_fn(topo, &res, &pos, |s| pattern(s.position.as_vec3() * 2.0)).unwrap();
    (pos, MipChain::build(&colors))
}

/// Clip = (s x, s y, 0.5 - 0.25 z): the pyramid filling 80% of the view at s = 1.6 (and,
/// at s = 0.6, with instances a step of 1 to either side), depth in (0, 1).
fn camera_scaled(s: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)) * Mat4::from_scale(Vec3::new(s, s, -0.25))
}

fn camera() -> Mat4 {
    camera_scaled(1.6)
}

/// The same, tilted about x: another picture of the same mesh.
fn tilted() -> Mat4 {
    camera() * Mat4::from_rotation_x(0.6)
}

fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// A caller's frame: a `width x height` target of the readback format `rb` and its depth,
/// cleared, the renderer's draws of the views `draws` recorded into one pass, submitted once,
/// read back; and what each draw returned.
fn caller_frame(
    ctx: &GpuContext,
    rb: Readback,
    r: &Renderer,
    (width, height): (u32, u32),
    draws: &[usize],
) -> (Frame, Vec<Result<(), Error>>) {
    let d = ctx.device();
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = |format, usage| {
        d.create_texture(&wgpu::TextureDescriptor {
            label: Some("caller's target"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | usage,
            view_formats: &[],
        })
    };
    let color = texture(rb.format, wgpu::TextureUsages::COPY_SRC);
    let depth = texture(
        wgpu::TextureFormat::Depth32Float,
        wgpu::TextureUsages::empty(),
    );
    let (cv, dv) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut enc = d.create_command_encoder(&Default::default());
    let results;
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &cv,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &dv,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        results = draws.iter().map(|&v| r.draw(&mut pass, v)).collect();
    }
    ctx.submit_and_wait("caller's frame", enc).unwrap();
    (read_texture(ctx, &color).unwrap(), results)
}

fn paths() -> [GpuPath; 2] {
    [GpuPath::Exact, GpuPath::Hardware(TexelFormat::Rgba8Unorm)]
}

/// Two views in one pass, each through its own camera, drawn into one submission: the frame
/// is each camera's offscreen render where it drew, bit for bit (with one camera uniform
/// written through the queue both draws would show the last camera). The cameras put the
/// mesh in the two halves of one `2w x w` target, so that no viewport changes the
/// rasterization.
#[test]
fn two_views_in_one_pass_each_see_their_own_camera() {
    let test = "two_views_in_one_pass_each_see_their_own_camera";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let rb = readback(ctx);
    let (pos, chain) = pyramid();
    let w = 48u32;
    // Clip x spans 2w pixels: half the y scale keeps the mesh square.
    let side = |dx: f32, tilt: f32| {
        Mat4::from_translation(Vec3::new(dx, 0.0, 0.5))
            * Mat4::from_scale(Vec3::new(0.8, 1.6, -0.25))
            * Mat4::from_rotation_x(tilt)
    };
    let cams = [side(-0.5, 0.0), side(0.5, 0.6)];
    for path in paths() {
        let o = RenderOptions {
            path,
            target: rb.target(),
            ..RenderOptions::default()
        };
        let reference = Renderer::new(ctx, &chain, &pos, o.clone()).unwrap();
        let want = cams.map(|c| {
            reference
                .render_offscreen(2 * w, w, c, Color::ZERO)
                .unwrap()
        });
        let mut r = Renderer::from_device(ctx.device(), ctx.queue(), &chain, &pos, o).unwrap();
        // Offscreen renders need the context the renderer was not given.
        assert!(matches!(
            r.render_offscreen(w, w, camera(), Color::ZERO),
            Err(Error::Unsupported(_))
        ));
        // Drawing before preparing is refused, typed (nothing recorded), and so is a view past
        // those prepared.
        let (_, res) = caller_frame(ctx, rb, &r, (2 * w, w), &[0]);
        assert!(matches!(res[..], [Err(Error::TooLarge { .. })]), "{res:?}");
        r.prepare(ctx.queue(), &cams.map(View::new), &[Instance::IDENTITY])
            .unwrap();
        assert_eq!(r.view_count(), 2);
        let (got, res) = caller_frame(ctx, rb, &r, (2 * w, w), &[0, 1, 2]);
        let past = Err(Error::TooLarge {
            what: "view index (views prepared)",
            size: 2,
            limit: 1,
        });
        assert_eq!(res, [Ok(()), Ok(()), past]);
        let mut drawn = [0; 2];
        for (k, c) in got.pixels.iter().enumerate() {
            let [a, b] = [want[0].pixels[k], want[1].pixels[k]];
            assert!(a.w == 0.0 || b.w == 0.0, "the views overlap at {k}");
            let expected = if a.w > 0.0 { a } else { b };
            assert_eq!(bits(*c), bits(expected), "{path:?} pixel {k}");
            drawn[0] += usize::from(a.w > 0.0);
            drawn[1] += usize::from(b.w > 0.0);
        }
        eprintln!("{path:?}: pixels drawn per view {drawn:?}");
        assert!(drawn.iter().all(|&n| n > (w * w / 8) as usize), "{drawn:?}");
        ctx.check_health().unwrap();
    }
}

/// Views with viewports: each draws into its own viewport (the halves of the target), as the
/// offscreen render of its camera at the viewport's size. Not bit for bit: the offset moves
/// the framebuffer positions the rasterizer interpolates from (rounded at 72 pixels instead
/// of 24, an ulp of 2^-17 instead of 2^-19 pixels), which moves the barycentrics by under
/// 1e-6 and a color (at most R = 8 steps of at most 1 per unit of barycentrics) by under 1e-5;
/// 1e-4 bounds that with the level of detail's own change. Both renders are then rounded to
/// the readback format ([`Readback::rounding`]): each stored value is within its rounding of
/// the shader's, so the stored ones differ by at most 1e-4 plus both roundings (nothing for
/// `Rgba32Float`; for `Rgba16Float`, 2^-11 of each value, under 2^-11 = 4.9e-4 for colors in
/// [0, 1]). Compared where the pixel and its 8 neighbours are all drawn or all not in the
/// reference (a silhouette pixel can flip).
#[test]
fn views_draw_into_their_viewports() {
    let test = "views_draw_into_their_viewports";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let rb = readback(ctx);
    let (pos, chain) = pyramid();
    let w = 48u32;
    for path in paths() {
        let o = RenderOptions {
            path,
            target: rb.target(),
            ..RenderOptions::default()
        };
        let mut r = Renderer::new(ctx, &chain, &pos, o).unwrap();
        let want = [camera(), tilted()].map(|c| r.render_offscreen(w, w, c, Color::ZERO).unwrap());
        let views = [
            View::new(camera()).with_viewport(0.0, 0.0, w as f32, w as f32),
            View::new(tilted()).with_viewport(w as f32, 0.0, w as f32, w as f32),
        ];
        r.prepare(ctx.queue(), &views, &[Instance::IDENTITY])
            .unwrap();
        let (got, res) = caller_frame(ctx, rb, &r, (2 * w, w), &[0, 1]);
        assert!(res.iter().all(Result::is_ok), "{res:?}");
        let mut compared = [0; 2];
        for (v, want) in want.iter().enumerate() {
            let drawn = |x: i64, y: i64| {
                let inside = (0..i64::from(w)).contains(&x) && (0..i64::from(w)).contains(&y);
                inside && want.get(x as u32, y as u32).unwrap().w > 0.0
            };
            for y in 0..w {
                for x in 0..w {
                    let d = drawn(i64::from(x), i64::from(y));
                    let uniform = (-1..=1).all(|dy| {
                        (-1..=1).all(|dx| drawn(i64::from(x) + dx, i64::from(y) + dy) == d)
                    });
                    if !uniform {
                        continue;
                    }
                    let (a, b) = (
                        got.get(x + v as u32 * w, y).unwrap(),
                        want.get(x, y).unwrap(),
                    );
                    for (a, b) in a.to_array().into_iter().zip(b.to_array()) {
                        let bound = 1e-4 + rb.rounding(a) + rb.rounding(b);
                        assert!(
                            (a - b).abs() <= bound,
                            "{path:?} view {v} ({x}, {y}): {a} vs {b} (bound {bound:e})"
                        );
                    }
                    compared[v] += usize::from(d);
                }
            }
        }
        eprintln!("{path:?}: interior pixels compared per view {compared:?}");
        assert!(
            compared.iter().all(|&n| n > (w * w / 8) as usize),
            "{compared:?}"
        );
    }
}

/// Two instances, translated a step of 1 to the left and right (exact on these positions),
/// drawn through one view: the frame is the offscreen renders of the translated positions,
/// bit for bit, side by side. Non-finite views and singular instances are refused, typed.
#[test]
fn instances_are_drawn_with_their_own_transforms() {
    let test = "instances_are_drawn_with_their_own_transforms";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let rb = readback(ctx);
    let (pos, chain) = pyramid();
    let w = 64u32;
    let steps = [-1.0f32, 1.0];
    for path in paths() {
        let o = RenderOptions {
            path,
            target: rb.target(),
            ..RenderOptions::default()
        };
        let want = steps.map(|dx| {
            let moved: Vec<Vec3> = pos.iter().map(|p| *p + Vec3::X * dx).collect();
            Renderer::new(ctx, &chain, &moved, o.clone())
                .unwrap()
                .render_offscreen(w, w, camera_scaled(0.6), Color::ZERO)
                .unwrap()
        });
        let mut r = Renderer::new(ctx, &chain, &pos, o).unwrap();
        let bad = r.prepare(ctx.queue(), &[View::new(Mat4::NAN)], &[Instance::IDENTITY]);
        assert!(matches!(
            bad,
            Err(Error::NonFinite {
                what: "view",
                index: 0
            })
        ));
        let singular = Instance::new(Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)));
        let bad = r.prepare(
            ctx.queue(),
            &[View::new(camera())],
            &[Instance::IDENTITY, singular],
        );
        assert!(matches!(bad, Err(Error::NonFinite { index: 1, .. })));
        let instances = steps.map(|dx| Instance::new(Mat4::from_translation(Vec3::X * dx)));
        r.prepare(ctx.queue(), &[View::new(camera_scaled(0.6))], &instances)
            .unwrap();
        let (got, res) = caller_frame(ctx, rb, &r, (w, w), &[0]);
        assert!(res.iter().all(Result::is_ok), "{res:?}");
        let mut drawn = [0; 2];
        for (k, c) in got.pixels.iter().enumerate() {
            let [a, b] = [want[0].pixels[k], want[1].pixels[k]];
            assert!(a.w == 0.0 || b.w == 0.0, "the instances overlap at {k}");
            let expected = if a.w > 0.0 { a } else { b };
            assert_eq!(bits(*c), bits(expected), "{path:?} pixel {k}");
            drawn[0] += usize::from(a.w > 0.0);
            drawn[1] += usize::from(b.w > 0.0);
        }
        eprintln!("{path:?}: pixels per instance {drawn:?}");
        assert!(
            drawn.iter().all(|&n| n > (w * w / 16) as usize),
            "{drawn:?}"
        );
    }
}

/// The caller's fragment shader: one that calls the library as `fs_exact` (or `fs_hw`) does
/// gives its bits;
/// one that writes the normal it is handed writes the face's normal (the fragment's own face,
/// written with it), within the rounding of interpolating three equal unit vectors and of the
/// readback format.
#[test]
fn callers_fragment_shader_gets_the_library_and_the_normals() {
    let test = "callers_fragment_shader_gets_the_library_and_the_normals";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let rb = readback(ctx);
    let (pos, chain) = pyramid();
    let w = 64u32;
    let own = |wgsl: &str| RenderOptions {
        fragment: Some(FragmentShader::new(wgsl, "fs")),
        target: rb.target(),
        ..RenderOptions::default()
    };
    let builtin_options = RenderOptions {
        target: rb.target(),
        ..RenderOptions::default()
    };
    let builtin = Renderer::new(ctx, &chain, &pos, builtin_options).unwrap();
    let want = builtin
        .render_offscreen(w, w, tilted(), Color::ZERO)
        .unwrap();
    let sample = "@fragment fn fs(v: McFragment) -> @location(0) vec4<f32> {
        return mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary)); }";
    let r = Renderer::new(ctx, &chain, &pos, own(sample)).unwrap();
    assert!(r.fragment_prelude().contains("struct McFragment"));
    let got = r.render_offscreen(w, w, tilted(), Color::ZERO).unwrap();
    assert_eq!(
        got.pixels.iter().map(|c| bits(*c)).collect::<Vec<_>>(),
        want.pixels.iter().map(|c| bits(*c)).collect::<Vec<_>>()
    );
    // The face in alpha, plus one (0 is the clear): face indices below 8 are exact in any
    // float format.
    let normal = "@fragment fn fs(v: McFragment) -> @location(0) vec4<f32> {
        return vec4<f32>(v.normal, f32(v.face + 1u)); }";
    let r = Renderer::new(ctx, &chain, &pos, own(normal)).unwrap();
    let got = r.render_offscreen(w, w, tilted(), Color::ZERO).unwrap();
    let topo = chain.topology();
    let mut checked = 0;
    for c in &got.pixels {
        if c.w == 0.0 {
            assert_eq!(*c, Color::ZERO);
            continue;
        }
        let id = c.w as u32;
        assert!(
            c.w.fract() == 0.0 && (1..=topo.face_count()).contains(&id),
            "{c}"
        );
        let face = id - 1;
        let [a, b, cc] = topo.face(face).map(|v| pos[v as usize]);
        let n = (b - a).cross(cc - a).normalize();
        // Three equal values interpolated with weights summing to 1 within f32 rounding: a few
        // ulps of a unit vector's components; then the readback format's rounding of the
        // stored component (`Readback::rounding`: none for `Rgba32Float`, 2^-11 of it, at most
        // 2^-11, for `Rgba16Float`).
        for (g, n) in c.truncate().to_array().into_iter().zip(n.to_array()) {
            let bound = 4.0 * f32::EPSILON + rb.rounding(g);
            assert!(
                (g - n).abs() <= bound,
                "face {face}: {c} vs {n} (bound {bound:e})"
            );
        }
        checked += 1;
    }
    assert!(checked > (w * w / 8) as usize, "{checked}");
    // The hardware path's library and inputs: `fs_hw`'s bits.
    let hw = RenderOptions {
        path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
        target: rb.target(),
        ..RenderOptions::default()
    };
    let want = Renderer::new(ctx, &chain, &pos, hw.clone())
        .unwrap()
        .render_offscreen(w, w, tilted(), Color::ZERO)
        .unwrap();
    let sample = "@fragment fn fs(v: McHardwareFragment) -> @location(0) vec4<f32> {
        return mc_sample_hardware(v.face, v.coord, mc_hardware_fragment_lod(v.face, v.coord)); }";
    let own_hw = RenderOptions {
        fragment: Some(FragmentShader::new(sample, "fs")),
        ..hw
    };
    let got = Renderer::new(ctx, &chain, &pos, own_hw)
        .unwrap()
        .render_offscreen(w, w, tilted(), Color::ZERO)
        .unwrap();
    assert!(got.pixels.iter().filter(|c| c.w > 0.0).count() > (w * w / 8) as usize);
    assert_eq!(
        got.pixels.iter().map(|c| bits(*c)).collect::<Vec<_>>(),
        want.pixels.iter().map(|c| bits(*c)).collect::<Vec<_>>()
    );
    // A shader that does not compile: through a context, the renderer's own scopes make it a
    // typed error; from a bare device, it is the device's error, in the caller's own scope.
    let broken = own("@fragment fn fs() -> nonsense");
    let e = Renderer::new(ctx, &chain, &pos, broken.clone());
    assert!(matches!(e, Err(Error::Backend(_))), "{e:?}");
    let scope = ctx.device().push_error_scope(wgpu::ErrorFilter::Validation);
    let r = Renderer::from_device(ctx.device(), ctx.queue(), &chain, &pos, broken);
    let caught = pollster::block_on(scope.pop());
    assert!(r.is_ok(), "the device's error is the caller's to catch");
    assert!(caught.is_some(), "the caller's scope saw no error");
    drop(r);
    ctx.check_health().unwrap();
}

/// sRGB targets: the bytes of an `Rgba8UnormSrgb` / `Bgra8UnormSrgb` render (the frame decodes
/// them; `to_rgba8` encodes them back exactly) are the sRGB encoding of the linear render in
/// the readback format within one 8-bit step, alpha exactly; plain `Rgba8Unorm` renders round
/// linearly, within one step too. The device encodes the shader's value to within 0.6 of a
/// step, as Vulkan and D3D require of sRGB conversion, the CPU's `srgb_encode` the stored
/// linear value to within 0.5. An `Rgba32Float` value is the shader's; an `Rgba16Float` one
/// is within 2^-11 of it, relative (`Readback::rounding`), which moves its sRGB encoding
/// `1.055 v^(1/2.4) - 0.055` by at most `v s'(v) 2^-11 = 1.055 / 2.4 v^(1/2.4) 2^-11`, under
/// 0.44 * 2^-11 * 255 = 0.055 of a step for v <= 1 (the linear segment below 0.0031308, 12.92
/// v, moves less; the absolute 2^-25 near zero by 12.92 * 255 * 2^-25, nothing), and its
/// linear code by 255 * 2^-11 = 0.125 of a step. So the codes differ by at most
/// 0.6 + 0.5 + 0.125 < 2 steps: by at most 1.
#[test]
fn srgb_targets_hold_the_srgb_encoding_of_the_linear_render() {
    let test = "srgb_targets_hold_the_srgb_encoding_of_the_linear_render";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let rb = readback(ctx);
    let (pos, chain) = pyramid();
    let w = 64u32;
    let render = |format| {
        let o = RenderOptions {
            target: RenderTarget {
                color_format: format,
                ..rb.target()
            },
            ..RenderOptions::default()
        };
        Renderer::new(ctx, &chain, &pos, o)
            .unwrap()
            .render_offscreen(w, w, tilted(), Color::ZERO)
            .unwrap()
    };
    let linear = render(rb.format);
    let unorm8 = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    let want_srgb: Vec<u8> = linear
        .pixels
        .iter()
        .flat_map(|c| {
            [
                srgb_encode(c.x),
                srgb_encode(c.y),
                srgb_encode(c.z),
                unorm8(c.w),
            ]
        })
        .collect();
    assert_eq!(linear.to_rgba8(), want_srgb);
    let drawn = linear.pixels.iter().filter(|c| c.w > 0.0).count();
    assert!(drawn > (w * w / 8) as usize, "{drawn}");
    for format in [
        wgpu::TextureFormat::Rgba8UnormSrgb,
        wgpu::TextureFormat::Bgra8UnormSrgb,
    ] {
        let got = render(format).to_rgba8();
        let worst = got
            .iter()
            .zip(&want_srgb)
            .enumerate()
            .map(|(i, (a, b))| {
                let d = a.abs_diff(*b);
                assert!(d <= 1, "{format:?} byte {i}: {a} vs {b}");
                if i % 4 == 3 {
                    assert_eq!(a, b, "{format:?} alpha at {i}");
                }
                d
            })
            .max();
        eprintln!("{format:?}: largest code difference {worst:?}");
    }
    let plain = render(wgpu::TextureFormat::Rgba8Unorm).to_rgba8_linear();
    for (a, b) in plain.iter().zip(linear.to_rgba8_linear()) {
        assert!(a.abs_diff(b) <= 1, "{a} vs {b}");
    }
    // The sRGB bytes differ from the linear ones where the colors are mid-tones.
    assert_ne!(linear.to_rgba8(), linear.to_rgba8_linear());
}

/// The caller's fragment shader with a bind group of its own (a tint uniform at group
/// `FIRST_USER_GROUP`): the renderer sets it in its draws, and a queue write to it shows in the
/// next render. Tints of powers of two scale each channel exactly, so the frames are the
/// built-in render's times the tint, bit for bit, where the readback format's rounding
/// commutes with the scale: always in `Rgba32Float`, where both the built-in channel and its
/// scaled value are normal numbers (`Readback::min_normal`) in `Rgba16Float`. Elsewhere (a
/// channel within a few `f16` subnormal steps of 0) the frame is within both roundings
/// (`Readback::rounding`) of it: `|got - t w| <= |got - t v| + t |v - w|` for the shader's
/// unscaled value `v` and the built-in render's stored `w`.
#[test]
fn callers_fragment_shader_binds_its_own_groups() {
    let test = "callers_fragment_shader_binds_its_own_groups";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let rb = readback(ctx);
    let (d, q) = (ctx.device(), ctx.queue());
    let (pos, chain) = pyramid();
    let w = 48u32;
    let builtin = RenderOptions {
        target: rb.target(),
        ..RenderOptions::default()
    };
    let want = Renderer::new(ctx, &chain, &pos, builtin)
        .unwrap()
        .render_offscreen(w, w, tilted(), Color::ZERO)
        .unwrap();
    let wgsl = "@group(2) @binding(0) var<uniform> tint: vec4<f32>;
        @fragment fn fs(v: McFragment) -> @location(0) vec4<f32> {
            return tint * mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary)); }";
    let uniform = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("caller's tint"),
        entries: &[uniform(0)],
    });
    let tint = d.create_buffer(&wgpu::BufferDescriptor {
        label: Some("caller's tint"),
        size: 16,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("caller's tint"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: tint.as_entire_binding(),
        }],
    });
    let o = RenderOptions {
        fragment: Some(FragmentShader::new(wgsl, "fs").with_bind_group(layout, group)),
        target: rb.target(),
        ..RenderOptions::default()
    };
    let r = Renderer::new(ctx, &chain, &pos, o).unwrap();
    for t in [
        Vec4::new(0.5, 0.25, 1.0, 1.0),
        Vec4::new(2.0, 1.0, 0.5, 1.0),
    ] {
        q.write_buffer(&tint, 0, bytemuck::bytes_of(&t));
        let got = r.render_offscreen(w, w, tilted(), Color::ZERO).unwrap();
        let drawn = want.pixels.iter().filter(|c| c.w > 0.0).count();
        assert!(drawn > (w * w / 8) as usize, "{drawn}");
        let mut inexact = 0;
        for (k, (a, b)) in got.pixels.iter().zip(&want.pixels).enumerate() {
            let channels = a.to_array().into_iter().zip(b.to_array()).zip(t.to_array());
            for (c, ((a, b), t)) in channels.enumerate() {
                let normal = |x: f32| x.abs() > rb.min_normal();
                if rb.exact() || (normal(b) && normal(b * t)) {
                    assert_eq!(a.to_bits(), (b * t).to_bits(), "tint {t}: pixel {k}.{c}");
                } else {
                    let bound = rb.rounding(a) + t * rb.rounding(b);
                    assert!(
                        (a - b * t).abs() <= bound,
                        "tint {t}: pixel {k}.{c}: {a} vs {b} * {t} (bound {bound:e})"
                    );
                    inexact += usize::from(b != 0.0);
                }
            }
        }
        eprintln!("tint {t}: nonzero channels compared within the rounding: {inexact}");
    }
    // More groups than the device has are refused, typed.
    let many = (0..ctx.limits().max_bind_groups).fold(FragmentShader::new(wgsl, "fs"), |f, _| {
        let l = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[],
        });
        let b = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &l,
            entries: &[],
        });
        f.with_bind_group(l, b)
    });
    let o = RenderOptions {
        fragment: Some(many),
        ..RenderOptions::default()
    };
    assert!(matches!(
        Renderer::new(ctx, &chain, &pos, o),
        Err(Error::Unsupported(_))
    ));
    ctx.check_health().unwrap();
}

/// `read_texture` refuses, typed, what it cannot read: a multisampled texture, one without
/// `COPY_SRC`, a format a `Frame` does not hold; `TargetTextures` of a 4x target give a
/// single-sampled output it reads.
#[test]
fn read_texture_refuses_what_it_cannot_read() {
    let test = "read_texture_refuses_what_it_cannot_read";
    let Some(g) = gpu(test) else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let d = ctx.device();
    let texture = |samples, format, usage| {
        d.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: 8,
                height: 8,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | usage,
            view_formats: &[],
        })
    };
    let rgba8 = wgpu::TextureFormat::Rgba8Unorm;
    let copy = wgpu::TextureUsages::COPY_SRC;
    for t in [
        texture(4, rgba8, wgpu::TextureUsages::empty()),
        texture(1, rgba8, wgpu::TextureUsages::empty()),
        texture(1, wgpu::TextureFormat::Rgb10a2Unorm, copy),
    ] {
        assert!(matches!(read_texture(ctx, &t), Err(Error::Unsupported(_))));
    }
    let target = RenderTarget::new(wgpu::TextureFormat::Rgba8UnormSrgb)
        .with_depth(wgpu::TextureFormat::Depth32Float)
        .with_samples(4);
    let t = TargetTextures::new(d, &target, 8, 8);
    assert_eq!(t.output().sample_count(), 1);
    let mut enc = d.create_command_encoder(&Default::default());
    drop(t.begin_pass(&mut enc, wgpu::Color::RED));
    ctx.submit_and_wait("clear", enc).unwrap();
    let f = read_texture(ctx, t.output()).unwrap();
    assert!(
        f.pixels
            .iter()
            .all(|c| *c == Color::new(1.0, 0.0, 0.0, 1.0))
    );
    ctx.check_health().unwrap();
}
