//! GPU sampling throughput of each path and format, beside a plain 2D texture sampled by the
//! same kind of compute kernel ([`meshcolors_wgpu::PlainTextureSampler`]), reported as ratios.
//!
//! Each measurement is one `Sampler::sample` call on a batch of 262 144 queries: upload, one
//! dispatch, readback. On lavapipe these are CPU timings: only the ratios mean anything, and
//! only for the device that produced them (printed with the table).
//!
//! `cargo bench -p meshcolors-wgpu --bench gpu_sampling` (criterion), then a ratio table on
//! stdout. No adapter: prints `skipped: <reason>` and exits 0.

use std::time::Instant;

use criterion::{Criterion, Throughput};
use glam::{Vec3, Vec4};
use meshcolors::{
    Color, Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat, Topology,
};
use meshcolors_wgpu::{
    GpuContext, GpuPath, HeadlessOptions, PlainTextureSampler, SamplerOptions, WgpuSampler,
};

const N: usize = 1 << 18;

fn mesh() -> MipChain {
    // 16 x 16 quads (512 faces) at R = 32: about the texel count of a 512^2 texture.
    let n = 16u32;
    let mut pos = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            pos.push(Vec3::new(x as f32 / n as f32, y as f32 / n as f32, 0.0));
        }
    }
    let id = |x: u32, y: u32| y * (n + 1) + x;
    let mut tris = Vec::new();
    for y in 0..n {
        for x in 0..n {
            tris.push([id(x, y), id(x + 1, y), id(x, y + 1)]);
            tris.push([id(x + 1, y + 1), id(x, y + 1), id(x + 1, y)]);
        }
    }
    let topo = Topology::from_triangles(&tris, pos.len() as u32).expect("valid grid");
    let res = vec![Resolution::new(32).expect("power of two"); tris.len()];
    let colors = MeshColors::from_fn(topo, &res, &pos, |s| {
        let p = s.position.as_vec3();
        Vec4::new(
            0.5 + 0.5 * (20.0 * p.x).sin(),
            0.5 + 0.5 * (17.0 * p.y).cos(),
            p.x * p.y,
            1.0,
        )
    })
    .expect("finite colors");
    MipChain::build(&colors)
}

fn queries(faces: u32) -> Vec<Query> {
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..N)
        .map(|k| {
            let (a, b) = (next(), next());
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            Query::new(k as u32 % faces, [1.0 - a - b, a, b], 4.0 * next())
        })
        .collect()
}

enum Subject {
    Mesh(WgpuSampler),
    Plain(PlainTextureSampler),
}

impl Subject {
    fn run(&mut self, f: Filter, qs: &[Query], out: &mut [Color]) {
        let r = match self {
            Subject::Mesh(s) => s.sample(f, qs, out),
            Subject::Plain(s) => s.sample(f, qs, out),
        };
        r.expect("sampling succeeds");
    }
}

fn subjects(ctx: &GpuContext, chain: &MipChain) -> Vec<(String, Option<TexelFormat>, Subject)> {
    let mut v = Vec::new();
    let sw = WgpuSampler::new(ctx, chain, SamplerOptions::default()).expect("software sampler");
    v.push(("software".to_string(), None, Subject::Mesh(sw)));
    for format in TexelFormat::ALL {
        let opts = SamplerOptions {
            path: GpuPath::Hardware(format),
            ..SamplerOptions::default()
        };
        match WgpuSampler::new(ctx, chain, opts) {
            Ok(s) => v.push((format!("hardware/{format}"), Some(format), Subject::Mesh(s))),
            Err(e) => println!("hardware/{format}: unavailable: {e}"),
        }
        match PlainTextureSampler::new(ctx, format, 512) {
            Ok(s) => v.push((format!("plain/{format}"), Some(format), Subject::Plain(s))),
            Err(e) => println!("plain/{format}: unavailable: {e}"),
        }
    }
    v
}

/// Median seconds of `reps` runs.
fn median(s: &mut Subject, f: Filter, qs: &[Query], out: &mut [Color], reps: usize) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            s.run(f, qs, out);
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let ctx = match GpuContext::headless(&HeadlessOptions::default()) {
        Ok(c) => c,
        Err(e) => {
            println!("skipped: {e}");
            return;
        }
    };
    let chain = mesh();
    let qs = queries(chain.topology().face_count());
    let mut out = vec![Color::ZERO; qs.len()];
    let mut subs = subjects(&ctx, &chain);
    let mut c = Criterion::default().configure_from_args().sample_size(10);
    for f in [Filter::Linear, Filter::Trilinear] {
        let mut g = c.benchmark_group(format!("gpu_sampling/{}", f.name()));
        g.throughput(Throughput::Elements(N as u64));
        for (name, _, s) in &mut subs {
            g.bench_function(name.as_str(), |b| b.iter(|| s.run(f, &qs, &mut out)));
        }
        g.finish();
    }
    c.final_summary();

    println!();
    println!("device: {}", ctx.describe());
    println!(
        "queries per batch: {N}; median of 7 batches; ratio = time / plain texture time of the same format (plain Rgba8Unorm for software)"
    );
    println!(
        "{:<24} {:<10} {:>12} {:>10}",
        "subject", "filter", "Mquery/s", "ratio"
    );
    for f in [Filter::Linear, Filter::Trilinear] {
        let times: Vec<(String, Option<TexelFormat>, bool, f64)> = subs
            .iter_mut()
            .map(|(name, fmt, s)| {
                let plain = matches!(s, Subject::Plain(_));
                (name.clone(), *fmt, plain, median(s, f, &qs, &mut out, 7))
            })
            .collect();
        for (name, fmt, _, t) in &times {
            let base_fmt = fmt.unwrap_or(TexelFormat::Rgba8Unorm);
            let base = times
                .iter()
                .find(|(_, bf, plain, _)| *plain && *bf == Some(base_fmt))
                .map(|x| x.3);
            let ratio = base.map_or("n/a".to_string(), |b| format!("{:.2}", t / b));
            println!(
                "{:<24} {:<10} {:>12.2} {:>10}",
                name,
                f.name(),
                N as f64 / t / 1e6,
                ratio
            );
        }
    }
}
