//! Mesh colors in a host's own wgpu pass: its Lambert shader (`lit.wgsl`), 4x MSAA, two
//! instances, two cameras; writes a PNG (sRGB; default `wgpu-host.png`) and checks it.
use meshcolors::glam::{EulerRot::YXZ, Mat4, Vec3, Vec4};
use meshcolors::{Filter::Trilinear, MeshColors, MipChain, Query, Resolution, Topology, filter};
use meshcolors::{shapes::icosphere, srgb::srgb_encode};
use meshcolors_wgpu::{FragmentShader, GpuContext, Instance, RenderOptions, RenderTarget, wgpu};
use meshcolors_wgpu::{Renderer, TargetTextures, View, read_texture};
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::headless(&Default::default())?;
    let (d, q, (w, h)) = (ctx.device(), ctx.queue(), (384u32, 192u32));
    let (ico, res) = (icosphere(0), [Resolution::new(8)?; 20]);
    let topo = Topology::from_triangles(&ico.faces, 12)?;
    let rgb = |f: f32| Vec4::new(0.3 + f / 32.0, 0.9 - f / 40.0, 0.5, 1.0); // face f's interior
    let mc = MeshColors::from_fn(topo, &res, &ico.positions, |s| rgb(s.face as f32))?;
    let chain = MipChain::build(&mc);
    let mut o = RenderOptions::default();
    let t = RenderTarget::new(wgpu::TextureFormat::Rgba8UnormSrgb).with_samples(4);
    o.target = t.with_depth(wgpu::TextureFormat::Depth32Float);
    o.fragment = Some(FragmentShader::new(include_str!("lit.wgsl"), "fs"));
    let mut r = Renderer::from_device(d, q, &chain, &ico.positions, o)?;
    let turn = |x: f32| Mat4::from_translation(Vec3::X * x) * Mat4::from_euler(YXZ, x, 0.5, 0.0);
    let (models, s) = ([turn(-1.2), turn(1.2)], h as f32);
    let look =
        |e| Mat4::perspective_rh(0.9, 1.0, 0.1, 9.0) * Mat4::look_at_rh(e, Vec3::ZERO, Vec3::Y);
    let cam = |(x, e)| View::new(look(e)).with_viewport(x, 0.0, s, s);
    let views = [(0.0, Vec3::Z * 5.0), (s, Vec3::new(0.0, 3.5, 3.5))].map(cam);
    r.prepare(q, &views, &models.map(Instance::new))?;
    // The host's frame: its textures, its encoder, its pass with one draw per camera.
    let textures = TargetTextures::new(d, &r.options().target, w, h);
    let mut enc = d.create_command_encoder(&Default::default());
    let mut pass = textures.begin_pass(&mut enc, wgpu::Color::TRANSPARENT);
    (0..2).try_for_each(|v| r.draw(&mut pass, v))?;
    drop(pass);
    ctx.submit_and_wait("host frame", enc)?;
    let px = read_texture(&ctx, textures.output())?.to_rgba8();
    let out = std::env::args().nth(1).unwrap_or("wgpu-host.png".into());
    image::save_buffer(&out, &px, w, h, image::ColorType::Rgba8)?;
    // Face interiors (3x3 equal): CPU exact color x Lambert, sRGB, to 1 code (GPU 0.6 + CPU 0.5).
    let exact = |f| filter::sample(&chain, Trilinear, &Query::new(f, [1.0 / 3.0; 3], 0.0));
    let centre = (0..20).map(exact).collect::<Result<Vec<_>, _>>()?;
    let p = |t: &[u32; 3], c: usize| ico.positions[t[c] as usize];
    let normal = |m: &Mat4, t| m.transform_vector3((p(t, 1) - p(t, 0)).cross(p(t, 2) - p(t, 0)));
    let light = Vec3::new(3.0, 4.0, 12.0) / 13.0;
    let lambert = |m, t| 0.2 + 0.8 * normal(m, t).normalize().dot(light).max(0.0);
    let at = |x: u32, y: u32| &px[((y * w + x) * 4) as usize..][..4];
    let mut seen = [0u32; 4]; // per view and instance, a bit per face (5 face a camera at least)
    for (x, y) in (1..w - 1).flat_map(|x| (1..h - 1).map(move |y| (x, y))) {
        let px = at(x, y);
        if px[3] == 255 && (0..9).all(|k| at(x + k % 3 - 1, y + k / 3 - 1) == px) {
            let m = &models[usize::from(x % h >= h / 2)];
            let same = |c: Vec3| (0..3).all(|i| srgb_encode(c[i]).abs_diff(px[i]) <= 1);
            let f = (0..20).position(|f| same(centre[f].truncate() * lambert(m, &ico.faces[f])));
            seen[(2 * x / h) as usize] |= 1 << f.ok_or(format!("{x},{y}: {px:?} wrong"))?;
        }
    }
    let n = seen.map(u32::count_ones);
    println!("faces right per view and instance: {n:?}");
    assert!(n.iter().all(|&k| k >= 5), "a view misses an instance");
    Ok(())
}
