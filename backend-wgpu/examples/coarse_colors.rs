//! Draws a finer mesh than the one that holds the colors (`meshcolors::render_mesh`): an
//! icosphere subdivided `k` levels and displaced along its interpolated normals, colored from
//! its coarse mesh at resolution `R`, against the same detail stored on the render mesh
//! itself (resolution `R / 2^k`, the same sample spacing). Prints the layout memory of both
//! and the render cost of both, checks that the exact path is bit-equal to sampling the coarse
//! mesh directly at each fragment's face and barycentrics, and writes an sRGB PNG. Without a GPU it
//! draws with the CPU reference (`meshcolors_cpu::raster::rasterize_render_mesh`).
//!
//! ```text
//! cargo run --release -p meshcolors-wgpu --example coarse_colors -- [--out coarse_colors.png]
//!     [--size 512] [--levels 3] [--resolution 64] [--frames 20] [--cpu]
//! ```
//!
//! `--cpu` draws with the CPU reference even where there is a GPU.

use std::process::ExitCode;
use std::time::Instant;

use glam::{Mat4, Vec3, Vec4};
use meshcolors::render_mesh::{Normals, RenderMesh};
use meshcolors::{
    Color, Error, Filter, FilterSet, LayoutOptions, LevelPlacement, MeshColors, MipChain, Packing,
    Requirements, Resolution, Sampler, TexelFormat, TextureLayout, Topology, filter, shapes,
};
use meshcolors_cpu::raster::{Derivatives, rasterize_render_mesh};
use meshcolors_cpu::{CpuSampler, Levels, Mode};
use meshcolors_wgpu::{Frame, GpuContext, GpuPath, HeadlessOptions, RenderOptions, Renderer};

fn color(p: Vec3) -> Color {
    let s = |x: f32| 0.5 + 0.5 * x.sin();
    Vec4::new(
        s(13.0 * p.x + 2.0 * p.y),
        s(11.0 * p.y - 7.0 * p.z),
        s(17.0 * p.z + 5.0 * p.x),
        1.0,
    )
}

fn bump(p: glam::DVec3) -> f32 {
    (0.06 * (9.0 * p.x).sin() * (8.0 * p.y).cos() * (7.0 * p.z + 1.0).sin()) as f32
}

fn arg(args: &[String], name: &str, default: u32) -> Result<u32, String> {
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .ok_or(format!("{name} takes a number")),
    }
}

/// Median seconds of `frames` calls each of `a` and `b`, alternated (`a`, `b`, `a`, ...) so
/// that both see the same machine load, and the median of the per-pair ratios `a / b`.
fn paired(
    frames: u32,
    mut a: impl FnMut() -> Result<(), Error>,
    mut b: impl FnMut() -> Result<(), Error>,
) -> Result<(f64, f64, f64), Error> {
    a()?;
    b()?;
    let time = |f: &mut dyn FnMut() -> Result<(), Error>| {
        let s = Instant::now();
        f().map(|()| s.elapsed().as_secs_f64())
    };
    let (mut ta, mut tb, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..frames.max(1) {
        let (x, y) = (time(&mut a)?, time(&mut b)?);
        ta.push(x);
        tb.push(y);
        r.push(x / y);
    }
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok((med(ta), med(tb), med(r)))
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size = arg(&args, "--size", 512)?;
    let k = arg(&args, "--levels", 3)?;
    let r = arg(&args, "--resolution", 64)?;
    let frames = arg(&args, "--frames", 20)?;
    let out = match args.iter().position(|a| a == "--out") {
        Some(i) => args.get(i + 1).cloned().ok_or("--out takes a path")?,
        None => "coarse_colors.png".into(),
    };
    let fine_r = r >> k;
    if fine_r == 0 || fine_r << k != r {
        return Err(format!(
            "--resolution {r} must be a multiple of 2^levels = {}",
            1 << k
        ));
    }
    let e = |e: Error| e.to_string();

    // The coarse color mesh, and the render mesh: k levels of subdivision, displaced.
    let coarse = shapes::icosphere(2);
    let topo = Topology::from_triangles(&coarse.faces, coarse.vertex_count()).map_err(e)?;
    let res = vec![Resolution::new(r).map_err(e)?; coarse.faces.len()];
    let mesh =
        RenderMesh::subdivide_displaced(&topo, &coarse.positions, k, Normals::Interpolated, |s| {
            bump(s.position)
        })
        .map_err(e)?;
    // Colors of the undisplaced surface point, so both meshes hold the same function.
    let coarse_colors = MeshColors::from_fn(topo.clone(), &res, &coarse.positions, |s| {
        color(s.position.as_vec3())
    })
    .map_err(e)?;
    let coarse_chain = MipChain::build(&coarse_colors);
    // The same detail on the render mesh: its own topology at R / 2^k. Its samples sit at the
    // displaced positions; the color function reads the surface point under them.
    let fine_faces: Vec<[u32; 3]> = mesh.indices().collect();
    let fine_topo =
        Topology::from_triangles(&fine_faces, mesh.positions().len() as u32).map_err(e)?;
    let fine_res = vec![Resolution::new(fine_r).map_err(e)?; fine_faces.len()];
    let undisplaced = RenderMesh::subdivide(&topo, &coarse.positions, k).map_err(e)?;
    let fine_colors = MeshColors::from_fn(fine_topo, &fine_res, undisplaced.positions(), |s| {
        color(s.position.as_vec3())
    })
    .map_err(e)?;
    let fine_chain = MipChain::build(&fine_colors);
    let fine_render =
        RenderMesh::subdivide(fine_chain.topology(), mesh.positions(), 0).map_err(e)?;

    println!(
        "color mesh: {} faces at R = {r}; render mesh: {} triangles (k = {k}); same detail on the render mesh: R = {fine_r}",
        coarse.faces.len(),
        mesh.triangle_count()
    );
    println!("| colors on | samples (all levels) | MeshColors bytes |");
    println!("|---|---|---|");
    for (name, chain, mc) in [
        ("coarse mesh", &coarse_chain, &coarse_colors),
        ("render mesh", &fine_chain, &fine_colors),
    ] {
        println!(
            "| {name} | {} | {} |",
            chain.stored_samples(),
            mc.heap_bytes()
        );
    }
    // The layout duplicates each face's edge and vertex samples (and adds corrections), so it
    // grows with the face count at a fixed sample count: the seed's reason for coarse colors.
    println!(
        "| layout (Rgba8Unorm) | allocated bytes, coarse | allocated bytes, render | render / coarse | used texels, coarse | used texels, render | render / coarse |"
    );
    println!("|---|---|---|---|---|---|---|");
    for packing in [Packing::Block, Packing::Paired, Packing::Quad] {
        for placement in LevelPlacement::ALL {
            let format = TexelFormat::Rgba8Unorm;
            let options = LayoutOptions {
                packing,
                placement,
                format,
                ..LayoutOptions::default()
            };
            // Allocated bytes, and texels holding a sample or a correction (all levels).
            let measure = |chain: &MipChain| {
                TextureLayout::build(chain, options).map(|l| {
                    let m = l.memory();
                    (m.bytes(format), m.used_texels.iter().sum::<u64>())
                })
            };
            let (a, ua) = measure(&coarse_chain).map_err(e)?;
            let (b, ub) = measure(&fine_chain).map_err(e)?;
            println!(
                "| {packing:?}, {placement:?} | {a} | {b} | {:.2} | {ua} | {ub} | {:.2} |",
                b as f64 / a as f64,
                ub as f64 / ua as f64
            );
        }
    }

    let eye = Vec3::new(0.9, 0.7, 2.6);
    let cam =
        Mat4::perspective_rh(0.75, 1.0, 0.5, 10.0) * Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
    let gpu = if args.iter().any(|a| a == "--cpu") {
        Err("--cpu".to_string())
    } else {
        GpuContext::headless(&HeadlessOptions::default()).map_err(|e| e.to_string())
    };
    match gpu {
        Ok(ctx) => {
            println!("device: {}", ctx.describe());
            for path in [GpuPath::Exact, GpuPath::Hardware(TexelFormat::Rgba8Unorm)] {
                let o = RenderOptions {
                    path,
                    ..RenderOptions::default()
                };
                let a =
                    Renderer::with_render_mesh(&ctx, &coarse_chain, &mesh, o.clone()).map_err(e)?;
                let b =
                    Renderer::with_render_mesh(&ctx, &fine_chain, &fine_render, o).map_err(e)?;
                let (ta, tb, ratio) = paired(
                    frames,
                    || a.render_offscreen(size, size, cam, Color::ZERO).map(drop),
                    || b.render_offscreen(size, size, cam, Color::ZERO).map(drop),
                )
                .map_err(e)?;
                println!(
                    "{path:?}: {size}x{size} render with readback, median of {frames} alternated: coarse colors {:.3} ms, render-mesh colors {:.3} ms, median ratio {ratio:.3}",
                    ta * 1e3,
                    tb * 1e3,
                );
                if path == GpuPath::Exact {
                    let img = a
                        .render_offscreen(size, size, cam, Color::ZERO)
                        .map_err(e)?;
                    let qs = a.render_queries_offscreen(size, size, cam).map_err(e)?;
                    let mut drawn = 0;
                    for (q, c) in qs.pixels.iter().zip(&img.pixels) {
                        let Some(q) = q else { continue };
                        let direct =
                            filter::sample(&coarse_chain, Filter::Trilinear, q).map_err(e)?;
                        if direct.to_array().map(f32::to_bits) != c.to_array().map(f32::to_bits) {
                            return Err(format!(
                                "pixel differs from the coarse mesh sampled at {q:?}"
                            ));
                        }
                        drawn += 1;
                    }
                    println!(
                        "exact path: {drawn} pixels, each bit-equal to the coarse mesh sampled at its face and barycentrics"
                    );
                    image::save_buffer(&out, &img.to_rgba8(), size, size, image::ColorType::Rgba8)
                        .map_err(|e| e.to_string())?;
                    println!("wrote {out}");
                }
            }
        }
        Err(err) => {
            println!("no GPU ({err}): the CPU reference draws");
            let vp = cam.as_dmat4();
            let req = |mc: &MeshColors| Requirements::for_colors(mc, FilterSet::ALL);
            let mut sa = CpuSampler::new(
                &coarse_chain,
                Levels::for_requirements(&req(&coarse_colors)),
                Mode::Exact,
            )
            .map_err(e)?;
            let mut sb = CpuSampler::new(
                &fine_chain,
                Levels::for_requirements(&req(&fine_colors)),
                Mode::Exact,
            )
            .map_err(e)?;
            let draw = |m: &RenderMesh, chain: &MipChain, s: &mut CpuSampler| {
                let g = rasterize_render_mesh(m, &vp, size, size, Derivatives::QuadFine)?;
                let (q, idx) = g.queries(chain)?;
                let mut c = vec![Color::ZERO; q.len()];
                s.sample(Filter::Trilinear, &q, &mut c)?;
                Ok::<_, Error>((q, idx, c))
            };
            let (ta, tb, ratio) = paired(
                frames,
                || draw(&mesh, &coarse_chain, &mut sa).map(drop),
                || draw(&fine_render, &fine_chain, &mut sb).map(drop),
            )
            .map_err(e)?;
            println!(
                "CPU {size}x{size} raster + exact trilinear, median of {frames} alternated: coarse colors {:.3} ms, render-mesh colors {:.3} ms, median ratio {ratio:.3}",
                ta * 1e3,
                tb * 1e3,
            );
            let (q, idx, c) = draw(&mesh, &coarse_chain, &mut sa).map_err(e)?;
            let mut pixels = vec![Color::ZERO; (size * size) as usize];
            for ((q, &i), c) in q.iter().zip(&idx).zip(&c) {
                let direct = filter::sample(&coarse_chain, Filter::Trilinear, q).map_err(e)?;
                if direct.to_array().map(f32::to_bits) != c.to_array().map(f32::to_bits) {
                    return Err(format!(
                        "pixel differs from the coarse mesh sampled at {q:?}"
                    ));
                }
                pixels[i as usize] = *c;
            }
            // sRGB-encoded, as the GPU path's frame.
            let px = Frame {
                width: size,
                height: size,
                pixels,
            }
            .to_rgba8();
            println!(
                "exact path: {} pixels, each bit-equal to the coarse mesh sampled at its face and barycentrics",
                q.len()
            );
            image::save_buffer(&out, &px, size, size, image::ColorType::Rgba8)
                .map_err(|e| e.to_string())?;
            println!("wrote {out}");
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(m) => {
            eprintln!("coarse_colors: {m}");
            ExitCode::FAILURE
        }
    }
}
