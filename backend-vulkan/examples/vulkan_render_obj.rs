//! Renders a mesh with procedural mesh colors offscreen on Vulkan and writes a PNG.
//!
//! ```text
//! cargo run -p meshcolors-vulkan --example vulkan_render_obj -- [--obj FILE.obj|.gltf|.glb] [--out out.png]
//!     [--size 512x512] [--res 16] [--subdiv 3] [--filter nearest|linear|trilinear]
//!     [--path software|rgba8unorm|rgba16float|rgba32float] [--validation]
//! ```
//! Without `--obj` it renders a generated icosphere. Colors are a smooth function of the
//! position, sampled at every face's lattice (resolution `--res`). `--path` picks the exact
//! software path (default) or the hardware path in a texture of that format.

#[path = "../tests/common/scene.rs"]
mod scene;

use std::process::ExitCode;

use meshcolors::glam::{Mat4, Vec3, Vec4};
use meshcolors::{Filter, MeshColors, MipChain, Resolution, TexelFormat, Topology};
use meshcolors_vulkan::{
    GpuContext, GpuPath, HeadlessOptions, RenderOptions, Renderer, Validation,
};

struct Args {
    obj: Option<String>,
    out: String,
    size: (u32, u32),
    res: u32,
    subdiv: u32,
    filter: Filter,
    path: GpuPath,
    validation: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        obj: None,
        out: "vulkan_render_obj.png".into(),
        size: (512, 512),
        res: 16,
        subdiv: 3,
        filter: Filter::Trilinear,
        path: GpuPath::Exact,
        validation: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or_else(|| format!("{k} needs a value"));
        match k.as_str() {
            "--obj" => a.obj = Some(val()?),
            "--out" => a.out = val()?,
            "--size" => {
                let v = val()?;
                let (w, h) = v.split_once('x').ok_or("--size is WxH")?;
                a.size = (
                    w.parse().map_err(|e| format!("--size: {e}"))?,
                    h.parse().map_err(|e| format!("--size: {e}"))?,
                );
            }
            "--res" => a.res = val()?.parse().map_err(|e| format!("--res: {e}"))?,
            "--subdiv" => a.subdiv = val()?.parse().map_err(|e| format!("--subdiv: {e}"))?,
            "--filter" => {
                a.filter = match val()?.as_str() {
                    "nearest" => Filter::Nearest,
                    "linear" => Filter::Linear,
                    "trilinear" => Filter::Trilinear,
                    o => return Err(format!("unknown filter {o}")),
                }
            }
            "--path" => {
                a.path = match val()?.as_str() {
                    "software" => GpuPath::Exact,
                    "rgba8unorm" => GpuPath::Hardware(TexelFormat::Rgba8Unorm),
                    "rgba16float" => GpuPath::Hardware(TexelFormat::Rgba16Float),
                    "rgba32float" => GpuPath::Hardware(TexelFormat::Rgba32Float),
                    o => return Err(format!("unknown path {o}")),
                }
            }
            "--validation" => a.validation = true,
            o => return Err(format!("unknown argument {o}")),
        }
    }
    Ok(a)
}

/// The positions and triangles of an OBJ, glTF or GLB file, read by `meshcolors-asset`: faces
/// index positions, so UV and normal seams do not split the surface (and its mesh colors), and
/// degenerate triangles are already dropped (the summary counts them).
fn load_mesh(path: &str) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), String> {
    let asset = meshcolors_asset::import::load(
        std::path::Path::new(path),
        &meshcolors_asset::ImportOptions::default(),
    )
    .map_err(|e| e.to_string())?;
    Ok((asset.positions, asset.faces))
}

fn run() -> Result<(), String> {
    let a = parse()?;
    let (mut pos, faces) = match &a.obj {
        Some(p) => load_mesh(p)?,
        None => {
            let s = meshcolors::shapes::try_icosphere(a.subdiv, &meshcolors::Limits::DEFAULT)
                .map_err(|e| e.to_string())?;
            (s.positions, s.faces)
        }
    };
    // Centre and scale into the unit sphere, so the camera and the color pattern fit any mesh.
    let (lo, hi) = pos
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(l, h), p| (l.min(*p), h.max(*p)));
    let centre = (lo + hi) * 0.5;
    let radius = pos
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0f32, f32::max)
        .max(1e-6);
    for p in &mut pos {
        *p = (*p - centre) / radius;
    }
    let topo = Topology::from_triangles(&faces, pos.len() as u32).map_err(|e| e.to_string())?;
    let r = Resolution::new(a.res).map_err(|e| e.to_string())?;
    let res = vec![r; faces.len()];
    let mc = MeshColors::from_fn(topo, &res, &pos, |s| {
        scene::procedural(s.position.as_vec3())
    })
    .map_err(|e| e.to_string())?;
    let chain = MipChain::try_build(&mc).map_err(|e| e.to_string())?;
    let ctx = GpuContext::headless(&HeadlessOptions {
        validation: if a.validation {
            Validation::Required
        } else {
            Validation::Off
        },
        ..HeadlessOptions::default()
    })
    .map_err(|e| e.to_string())?;
    let info = ctx.info();
    eprintln!(
        "device: {} ({}, Vulkan {})",
        info.name, info.device_type, info.api_version
    );
    let opts = RenderOptions {
        filter: a.filter,
        path: a.path,
        ..RenderOptions::default()
    };
    let rend = Renderer::new(&ctx, &chain, &pos, opts).map_err(|e| e.to_string())?;
    let (w, h) = a.size;
    let proj = Mat4::perspective_rh(0.8, w as f32 / h as f32, 0.1, 10.0);
    let view = Mat4::look_at_rh(Vec3::new(1.2, 0.9, 2.4), Vec3::ZERO, Vec3::Y);
    let uploaded = rend.uploaded_bytes();
    let img = rend
        .render_offscreen(w, h, proj * view, Vec4::new(0.05, 0.05, 0.08, 1.0))
        .map_err(|e| e.to_string())?;
    image::save_buffer(
        &a.out,
        &img.to_rgba8(),
        w,
        h,
        image::ExtendedColorType::Rgba8,
    )
    .map_err(|e| format!("{}: {e}", a.out))?;
    drop(rend);
    let msgs = ctx.validation_log().take();
    drop(ctx);
    eprintln!(
        "wrote {} ({w}x{h}, {:?}, {} faces, R = {}, {} shared samples, {uploaded} bytes uploaded, {} validation messages)",
        a.out,
        a.path,
        faces.len(),
        a.res,
        mc.stored_samples(),
        msgs.len()
    );
    for m in &msgs {
        eprintln!("  {}: {}", m.severity, m.text);
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
