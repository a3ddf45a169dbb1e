//! Loads an OBJ, glTF or GLB file (or, without a path, generates an icosphere), builds mesh colors from a
//! procedural function, draws them with wgpu offscreen and writes an sRGB-encoded PNG.
//!
//! ```text
//! cargo run -p meshcolors-wgpu --example wgpu_render_obj -- [mesh.obj|.gltf|.glb] [--out out.png]
//!     [--resolution 16] [--size 512] [--hardware Rgba8Unorm|Rgba16Float|Rgba32Float]
//!     [--filter nearest|linear|trilinear]
//! ```

use std::process::ExitCode;

use glam::{Mat4, Vec3, Vec4};
use meshcolors::{Error, Filter, MeshColors, MipChain, Resolution, TexelFormat, Topology};
use meshcolors_wgpu::{
    GpuContext, GpuPath, HeadlessOptions, RenderOptions, RenderTarget, Renderer,
};

struct Args {
    obj: Option<String>,
    out: String,
    resolution: u32,
    size: u32,
    path: GpuPath,
    filter: Filter,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        obj: None,
        out: "wgpu_render_obj.png".into(),
        resolution: 16,
        size: 512,
        path: GpuPath::Exact,
        filter: Filter::Trilinear,
    };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        let mut val = || it.next().ok_or(format!("{s} needs a value"));
        match s.as_str() {
            "--out" => a.out = val()?,
            "--resolution" => a.resolution = val()?.parse().map_err(|e| format!("{e}"))?,
            "--size" => a.size = val()?.parse().map_err(|e| format!("{e}"))?,
            "--hardware" => {
                let v = val()?;
                let f = TexelFormat::ALL
                    .into_iter()
                    .find(|f| f.name().eq_ignore_ascii_case(&v))
                    .ok_or(format!("unknown format {v}"))?;
                a.path = GpuPath::Hardware(f);
            }
            "--filter" => {
                let v = val()?;
                a.filter = Filter::ALL
                    .into_iter()
                    .find(|f| f.name() == v)
                    .ok_or(format!("unknown filter {v}"))?;
            }
            "-h" | "--help" => return Err("usage: wgpu_render_obj [mesh.obj] [--out out.png] [--resolution R] [--size N] [--hardware FORMAT] [--filter F]".into()),
            _ if a.obj.is_none() && !s.starts_with("--") => a.obj = Some(s),
            _ => return Err(format!("unknown argument {s}")),
        }
    }
    Ok(a)
}

/// The positions and triangles of an OBJ, glTF or GLB file, read by `meshcolors-asset`: faces
/// index positions, so UV and normal seams do not split the surface (and its mesh colors).
fn load_mesh(path: &str) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), Error> {
    let asset = meshcolors_asset::import::load(
        std::path::Path::new(path),
        &meshcolors_asset::ImportOptions::default(),
    )
    .map_err(|e| Error::Malformed(e.to_string()))?;
    Ok((asset.positions, asset.faces))
}

fn procedural(p: Vec3) -> Vec4 {
    let s = |x: f32| 0.5 + 0.5 * x.sin();
    let stripes = s(24.0 * p.y + 4.0 * (3.0 * p.x).sin());
    Vec4::new(
        0.15 + 0.8 * stripes * s(5.0 * p.x),
        0.2 + 0.6 * s(7.0 * p.z + 1.0),
        0.3 + 0.7 * (1.0 - stripes),
        1.0,
    )
}

fn run(a: &Args) -> Result<(), Error> {
    let (pos, faces) = match &a.obj {
        Some(p) => load_mesh(p)?,
        None => {
            let s = meshcolors::shapes::icosphere(2);
            (s.positions, s.faces)
        }
    };
    // Frame the mesh: centre it and scale it into the unit sphere.
    let (lo, hi) = pos.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    let centre = (lo + hi) * 0.5;
    let radius = pos
        .iter()
        .map(|p| (*p - centre).length())
        .fold(1e-6, f32::max);
    let pos: Vec<Vec3> = pos.iter().map(|p| (*p - centre) / radius).collect();
    let topo = Topology::from_triangles(&faces, pos.len() as u32)?;
    let res = vec![Resolution::new(a.resolution)?; faces.len()];
    let colors = MeshColors::from_fn(topo, &res, &pos, |s| procedural(s.position.as_vec3()))?;
    let chain = MipChain::try_build(&colors)?;
    let ctx = GpuContext::headless(&HeadlessOptions::default())?;
    let renderer = Renderer::new(
        &ctx,
        &chain,
        &pos,
        RenderOptions {
            path: a.path,
            filter: a.filter,
            mips: true,
            // The GPU encodes sRGB; the frame decodes it, `to_rgba8` gives the same codes back.
            target: RenderTarget::new(wgpu::TextureFormat::Rgba8UnormSrgb)
                .with_depth(wgpu::TextureFormat::Depth32Float),
            ..RenderOptions::default()
        },
    )?;
    let view = Mat4::look_at_rh(Vec3::new(1.6, 1.1, 2.2), Vec3::ZERO, Vec3::Y);
    let proj = Mat4::perspective_rh(40f32.to_radians(), 1.0, 0.1, 10.0);
    let img = renderer.render_offscreen(
        a.size,
        a.size,
        proj * view,
        Vec4::new(0.05, 0.05, 0.08, 1.0),
    )?;
    image::save_buffer(
        &a.out,
        &img.to_rgba8(),
        img.width,
        img.height,
        image::ColorType::Rgba8,
    )
    .map_err(|e| Error::Backend(format!("writing {}: {e}", a.out)))?;
    println!(
        "{} faces at R = {}, {:?} {}, on {}: wrote {}",
        faces.len(),
        a.resolution,
        a.path,
        a.filter.name(),
        ctx.describe(),
        a.out
    );
    Ok(())
}

fn main() -> ExitCode {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    match run(&a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
