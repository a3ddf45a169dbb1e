//! Vulkan against wgpu: the same WGSL (translated by naga for both), the same layout choices,
//! and, on lavapipe, the same device underneath, so the two must agree, and give the same bits
//! when they run on the same adapter. The two devices live one after the other, never at once.

mod common;
#[path = "common/scene.rs"]
mod scene;

use meshcolors::glam::{Mat4, Vec3, Vec4};
use meshcolors::{Color, Filter, MipChain, Query, Sampler, TexelFormat};
use scene::{Rng, colored_sphere};

fn queries(chain: &MipChain, n: usize) -> Vec<Query> {
    let faces = chain.topology().face_count();
    let mut rng = Rng::new(5);
    (0..n)
        .map(|k| {
            let face = (rng.next_u64() % u64::from(faces)) as u32;
            let (a, b) = (rng.f32(), rng.f32());
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            let bary = if k % 5 == 0 {
                [1.0 - a, a, 0.0]
            } else {
                [1.0 - a - b, a, b]
            };
            Query::new(face, bary, rng.f32() * 7.0 - 1.0)
        })
        .collect()
}

/// Every configuration compared: the software path and the hardware path per format.
fn configs() -> Vec<Option<TexelFormat>> {
    let mut v = vec![None];
    v.extend(TexelFormat::ALL.map(Some));
    v
}

struct Run {
    adapter: String,
    samples: Vec<(Option<TexelFormat>, Filter, Option<Vec<Color>>)>,
    images: Vec<(Option<TexelFormat>, Filter, Option<Vec<Color>>)>,
}

const W: u32 = 96;
const H: u32 = 96;

fn camera() -> Mat4 {
    Mat4::perspective_rh(0.8, 1.0, 0.1, 10.0)
        * Mat4::look_at_rh(Vec3::new(1.2, 0.9, 2.4), Vec3::ZERO, Vec3::Y)
}

fn run_wgpu(chain: &MipChain, pos: &[Vec3], qs: &[Query]) -> Option<Run> {
    use meshcolors_wgpu::{
        GpuContext, GpuPath, HeadlessOptions, RenderOptions, Renderer, SamplerOptions, WgpuSampler,
    };
    let ctx = match GpuContext::headless(&HeadlessOptions::default()) {
        Ok(c) => c,
        Err(e) => {
            assert!(
                !common::require_gpu(),
                "MESHCOLORS_REQUIRE_GPU=1 but wgpu: {e}"
            );
            common::skipped("vulkan_and_wgpu_agree (wgpu side)", &format!("wgpu: {e}"));
            return None;
        }
    };
    let mut run = Run {
        adapter: ctx.adapter_info().name.clone(),
        samples: Vec::new(),
        images: Vec::new(),
    };
    for fmt in configs() {
        let path = fmt.map_or(GpuPath::Exact, GpuPath::Hardware);
        for f in Filter::ALL {
            let opts = SamplerOptions {
                path,
                ..SamplerOptions::default()
            };
            let out = WgpuSampler::new(&ctx, chain, opts).ok().map(|mut s| {
                let mut out = vec![Color::ZERO; qs.len()];
                s.sample(f, qs, &mut out).unwrap();
                out
            });
            run.samples.push((fmt, f, out));
            let ro = RenderOptions {
                path,
                filter: f,
                ..RenderOptions::default()
            };
            let img = Renderer::new(&ctx, chain, pos, ro).ok().map(|r| {
                r.render_offscreen(W, H, camera(), Vec4::ZERO)
                    .unwrap()
                    .pixels
            });
            run.images.push((fmt, f, img));
        }
    }
    Some(run)
}

fn run_vulkan(chain: &MipChain, pos: &[Vec3], qs: &[Query]) -> Option<Run> {
    use meshcolors_vulkan::{GpuPath, RenderOptions, Renderer, SamplerOptions, VulkanSampler};
    common::with_context("vs_wgpu (vulkan half)", |ctx| {
        let mut run = Run {
            adapter: ctx.info().name,
            samples: Vec::new(),
            images: Vec::new(),
        };
        for fmt in configs() {
            let path = fmt.map_or(GpuPath::Exact, GpuPath::Hardware);
            for f in Filter::ALL {
                let opts = SamplerOptions {
                    path,
                    ..SamplerOptions::default()
                };
                let out = VulkanSampler::new(ctx, chain, opts).ok().map(|mut s| {
                    let mut out = vec![Color::ZERO; qs.len()];
                    s.sample(f, qs, &mut out).unwrap();
                    out
                });
                run.samples.push((fmt, f, out));
                let ro = RenderOptions {
                    path,
                    filter: f,
                    ..RenderOptions::default()
                };
                let img = Renderer::new(ctx, chain, pos, ro).ok().map(|r| {
                    r.render_offscreen(W, H, camera(), Vec4::ZERO)
                        .unwrap()
                        .pixels
                });
                run.images.push((fmt, f, img));
            }
        }
        run
    })
}

fn diff(a: &[Color], b: &[Color]) -> (f32, usize, usize) {
    let mut max = 0.0f32;
    let mut equal = 0;
    let mut over = 0;
    for (x, y) in a.iter().zip(b) {
        let d = (*x - *y).abs().max_element();
        max = max.max(d);
        equal += usize::from(x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
        over += usize::from(d > 1e-6);
    }
    (max, equal, over)
}

#[test]
fn vulkan_agrees_with_wgpu() {
    let (pos, _, mc) = colored_sphere(2, &[4, 8, 16]).unwrap();
    let chain = MipChain::build(&mc);
    let qs = queries(&chain, 5000);
    let Some(w) = run_wgpu(&chain, &pos, &qs) else {
        return;
    };
    let Some(v) = run_vulkan(&chain, &pos, &qs) else {
        return;
    };
    let same_adapter = w.adapter == v.adapter;
    eprintln!("wgpu on {:?}, vulkan on {:?}", w.adapter, v.adapter);
    for (kind, wl, vl) in [
        ("sampler", &w.samples, &v.samples),
        ("render", &w.images, &v.images),
    ] {
        for ((fmt, f, a), (_, _, b)) in wl.iter().zip(vl.iter()) {
            let name = format!(
                "{kind} {} {}",
                fmt.map_or("software", TexelFormat::name),
                f.name()
            );
            match (a, b) {
                (Some(a), Some(b)) => {
                    let (max, equal, over) = diff(a, b);
                    eprintln!(
                        "{name}: max |vulkan - wgpu| {max:e}, bit-equal {equal}/{}, over 1e-6: {over}",
                        a.len()
                    );
                    assert_eq!(a.len(), b.len());
                    // Not a trivially equal pair: the sphere covers a good part of the frame.
                    let lit = b.iter().filter(|c| c.abs().max_element() > 0.0).count();
                    assert!(lit > b.len() / 5, "{name}: {lit} non-zero");
                    if same_adapter {
                        // Same driver, same shader source, same data: the same bits.
                        assert_eq!(equal, a.len(), "{name}");
                    } else {
                        // Different devices: held to the backends' own tolerances elsewhere;
                        // here only that they roughly agree.
                        assert!(max <= 0.5, "{name}: {max}");
                    }
                }
                (None, None) => eprintln!("{name}: unavailable on both"),
                _ => panic!("{name}: available on one backend only"),
            }
        }
    }
}
