//! Measures the hardware path (the seed's 2D layout filtered by the texture-unit model)
//! against the exact `f64` gold, and what the layout costs in memory.
//!
//! `cargo run --release -p meshcolors-cpu --example layout_report [-- --json out.json]`
//!
//! Prints markdown tables: per (format, UNORM strategy, filter, precision) the max and RMS
//! error against `meshcolors::filter::sample_f64` and against the unquantised layout
//! (`Rgba32Float`, the same filter: what quantisation alone costs), the seam error, and the
//! throughput relative to the exact `f32` filter; then the memory of each packing and level
//! placement at several resolutions. Meshes: icospheres (closed), colors in `[0, 1]`.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::time::Instant;

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::shapes::{Shape, icosphere};
use meshcolors::{
    Color, Filter, FilterPrecision, LayoutOptions, LevelPlacement, MeshColors, MipChain, Packing,
    Query, Resolution, Sampler, TexelFormat, TextureLayout, Topology, UnormStrategy, filter,
};
use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule};

/// Band-limited colors that reach 0 and 1 (saturated regions make corrections leave [0, 1]).
fn smooth(p: Vec3) -> Color {
    let s = |k: Vec3, ph: f32| (0.5 + 0.6 * (p.dot(k) + ph).sin()).clamp(0.0, 1.0);
    Vec4::new(
        s(Vec3::new(9.0, 4.0, -3.0), 0.3),
        s(Vec3::new(-2.0, 8.0, 5.0), 1.1),
        s(Vec3::new(4.0, -6.0, 9.0), 2.0),
        1.0,
    )
}

/// Independent noise per sample: the worst case for corrections.
fn noise(p: Vec3) -> Color {
    let h = |k: Vec3| {
        let s = (p.dot(k) * 12.9898).sin() * 43758.547;
        s - s.floor()
    };
    Vec4::new(
        h(Vec3::new(1.0, 7.1, 3.3)),
        h(Vec3::new(5.2, 1.3, 9.7)),
        h(Vec3::new(8.5, 2.9, 4.1)),
        1.0,
    )
}

fn chain(subdiv: u32, r: u32, colors: fn(Vec3) -> Color) -> MipChain {
    let Shape {
        positions: p,
        faces: f,
    } = icosphere(subdiv);
    let topo = Topology::from_triangles(&f, p.len() as u32).expect("valid mesh");
    let rs = vec![Resolution::new(r).expect("power of two"); f.len()];
    let mc = MeshColors::from_fn(topo, &rs, &p, |s| colors(s.position.as_vec3())).expect("finite");
    MipChain::build(&mc)
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn random_queries(faces: u32, n: usize, seed: u64) -> Vec<Query> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let (x, y) = (rng.unit(), rng.unit());
            let bary = [1.0 - x.max(y), x.min(y), x.max(y) - x.min(y)];
            Query::new(
                (rng.next() % u64::from(faces)) as u32,
                bary,
                rng.unit() * 5.0 - 0.5,
            )
        })
        .collect()
}

/// Pairs of queries at the same point of an edge, one per face around it.
fn seam_queries(ch: &MipChain, per_edge: usize, seed: u64) -> Vec<(Query, Query)> {
    let topo = ch.topology();
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    for e in 0..topo.edge_count() {
        let faces = topo.edge_faces(e);
        let [lo, hi] = topo.edge(e);
        for _ in 0..per_edge {
            let t = rng.unit();
            let lod = rng.unit() * 5.0 - 0.5;
            let q: Vec<Query> = faces
                .iter()
                .map(|&(f, _)| {
                    let v = topo.face(f);
                    let b = std::array::from_fn(|c| {
                        if v[c] == lo {
                            1.0 - t
                        } else if v[c] == hi {
                            t
                        } else {
                            0.0
                        }
                    });
                    Query::new(f, b, lod)
                })
                .collect();
            for w in q.windows(2) {
                out.push((w[0], w[1]));
            }
        }
    }
    out
}

#[derive(Clone, Copy)]
struct Stats {
    max: f64,
    rms: f64,
}

fn stats(a: &[Color], b: impl Fn(usize) -> Vec4) -> Stats {
    let (mut max, mut sum) = (0.0f64, 0.0f64);
    for (n, c) in a.iter().enumerate() {
        let d = (c.as_dvec4() - b(n).as_dvec4()).abs();
        max = max.max(d.max_element());
        sum += d.x * d.x + d.y * d.y + d.z * d.z + d.w * d.w;
    }
    Stats {
        max,
        rms: (sum / (4.0 * a.len() as f64)).sqrt(),
    }
}

/// Runs the batch `REPEAT` times; the rate is the best run's (the machine is shared, and the
/// fastest run is the one least disturbed).
const REPEAT: usize = 3;

fn run(s: &mut dyn Sampler, f: Filter, q: &[Query]) -> (Vec<Color>, f64) {
    let mut out = vec![Color::ZERO; q.len()];
    let mut best = f64::MAX;
    for _ in 0..REPEAT {
        let t = Instant::now();
        s.sample(f, q, &mut out).expect("valid queries");
        best = best.min(t.elapsed().as_secs_f64());
    }
    (out, q.len() as f64 / best)
}

/// The exact `f32` filter, as the throughput baseline.
fn exact_rate(ch: &MipChain, f: Filter, q: &[Query]) -> f64 {
    let mut best = f64::MAX;
    for _ in 0..REPEAT {
        let t = Instant::now();
        let mut acc = Vec4::ZERO;
        for q in q {
            acc += filter::sample(ch, f, q).expect("valid");
        }
        std::hint::black_box(acc);
        best = best.min(t.elapsed().as_secs_f64());
    }
    q.len() as f64 / best
}

struct Row {
    data: &'static str,
    config: String,
    format: TexelFormat,
    unorm: &'static str,
    filter: &'static str,
    precision: String,
    gold: Stats,
    ideal: Stats,
    seam: Stats,
    rate_ratio: f64,
    mqps: f64,
    clamped: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let json_path = args
        .iter()
        .position(|a| a == "--json")
        .and_then(|i| args.get(i + 1).cloned());
    let nq = 60_000;
    let mut rows: Vec<Row> = Vec::new();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Hardware path: error, seams and throughput\n\nMesh: icosphere, 1280 faces, R = 16, \
         all levels. {nq} random queries (uniform face, point, lod in [-0.5, 4.5]); seams: 4 \
         points per edge x 1920 edges, both faces, random lod. `gold` = against \
         `filter::sample_f64`; `vs f32 layout` = against the same filter on the `Rgba32Float` \
         layout (what quantisation and weight rounding alone cost); `speed` = model throughput \
         / exact `f32` filter throughput (one thread, CPU model, not GPU time).\n"
    );
    for (data, colors) in [("smooth", smooth as fn(Vec3) -> Color), ("noise", noise)] {
        let ch = chain(3, 16, colors);
        let q = random_queries(ch.topology().face_count(), nq, 1);
        let seams = seam_queries(&ch, 4, 2);
        let (sa, sb): (Vec<Query>, Vec<Query>) = seams.iter().copied().unzip();
        let _ = writeln!(
            md,
            "### Colors: {data}\n\n| format | UNORM | filter | sub/mip bits | gold max | gold RMS | \
             vs f32 layout max | vs f32 layout RMS | seam max | seam RMS | clamped corr. | speed | Mq/s |\n\
             |---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        let filters = [
            ("nearest", Filter::Nearest, TrilinearMode::TwoLookups),
            ("linear", Filter::Linear, TrilinearMode::TwoLookups),
            ("trilinear 2x", Filter::Trilinear, TrilinearMode::TwoLookups),
            (
                "trilinear 1x (proposed)",
                Filter::Trilinear,
                TrilinearMode::SingleLookup,
            ),
        ];
        let mut ideal: HashMap<&str, Vec<Color>> = HashMap::new();
        for &(fname, filt, mode) in &filters {
            let c = TextureUnitConfig {
                trilinear: mode,
                ..TextureUnitConfig::default()
            };
            let mut s = TextureUnitSampler::new(&ch, c).expect("fits");
            ideal.insert(fname, run(&mut s, filt, &q).0);
        }
        let gold: HashMap<&str, Vec<Vec4>> = filters
            .iter()
            .map(|&(n, f, _)| {
                (
                    n,
                    q.iter()
                        .map(|q| filter::sample_f64(&ch, f, q).expect("valid").as_vec4())
                        .collect(),
                )
            })
            .collect();
        let base_rate: HashMap<&str, f64> = filters
            .iter()
            .map(|&(n, f, _)| (n, exact_rate(&ch, f, &q)))
            .collect();
        let variants: Vec<(TexelFormat, UnormStrategy)> = vec![
            (TexelFormat::Rgba8Unorm, UnormStrategy::Clamp),
            (TexelFormat::Rgba8Unorm, UnormStrategy::Adjust),
            (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias),
            (TexelFormat::Rgba16Float, UnormStrategy::Clamp),
            (TexelFormat::Rgba32Float, UnormStrategy::Clamp),
        ];
        let precisions = [(8u8, 8u8), (8, 4), (4, 4)];
        for &(format, unorm) in &variants {
            for &(fname, filt, mode) in &filters {
                for &(sb_bits, mb) in &precisions {
                    // Precision matters only where fixed point is used: UNORM weights, and the
                    // single lookup's mip blend.
                    let matters =
                        format == TexelFormat::Rgba8Unorm || mode == TrilinearMode::SingleLookup;
                    if !matters && (sb_bits, mb) != (8, 8) {
                        continue;
                    }
                    if mode != TrilinearMode::SingleLookup
                        && format != TexelFormat::Rgba8Unorm
                        && mb != 8
                    {
                        continue;
                    }
                    let c = TextureUnitConfig {
                        layout: LayoutOptions {
                            format,
                            unorm,
                            ..LayoutOptions::default()
                        },
                        trilinear: mode,
                        precision: FilterPrecision {
                            sub_texel_bits: sb_bits,
                            mipmap_bits: mb,
                        },
                        weights: WeightRule::Lavapipe,
                    };
                    let mut s = TextureUnitSampler::new(&ch, c).expect("fits");
                    let (out, rate) = run(&mut s, filt, &q);
                    let base = base_rate[fname];
                    let g = &gold[fname];
                    let id = &ideal[fname];
                    let (oa, _) = run(&mut s, filt, &sa);
                    let (ob, _) = run(&mut s, filt, &sb);
                    let st = s.layout().stats();
                    let uname = if format == TexelFormat::Rgba8Unorm {
                        unorm.name()
                    } else {
                        "-"
                    };
                    let row = Row {
                        data,
                        config: c.name(),
                        format,
                        unorm: uname,
                        filter: fname,
                        precision: format!("{sb_bits}/{mb}"),
                        gold: stats(&out, |n| g[n]),
                        ideal: stats(&out, |n| id[n]),
                        seam: stats(&oa, |n| ob[n]),
                        rate_ratio: rate / base,
                        mqps: rate / 1e6,
                        clamped: st.corrections_clamped as f64 / (4 * st.corrections) as f64,
                    };
                    let _ = writeln!(
                        md,
                        "| {} | {} | {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.1}% | {:.2} | {:.2} |",
                        format.name(),
                        uname,
                        fname,
                        row.precision,
                        row.gold.max,
                        row.gold.rms,
                        row.ideal.max,
                        row.ideal.rms,
                        row.seam.max,
                        row.seam.rms,
                        100.0 * row.clamped,
                        row.rate_ratio,
                        row.mqps
                    );
                    rows.push(row);
                }
            }
        }
        let _ = writeln!(md);
    }

    // Packings compared on the filter (the layout changes which cells are bilinear).
    let _ = writeln!(
        md,
        "## Packing: error and seams (icosphere 1280 faces, R = 16, linear, 8/8)\n\n| colors | format | UNORM | packing | gold max | gold RMS | seam max | seam RMS | clamped corr. |\n|---|---|---|---|---|---|---|---|---|"
    );
    for (data, colors) in [("smooth", smooth as fn(Vec3) -> Color), ("noise", noise)] {
        let ch = chain(3, 16, colors);
        let q = random_queries(ch.topology().face_count(), nq, 1);
        let g: Vec<Vec4> = q
            .iter()
            .map(|q| {
                filter::sample_f64(&ch, Filter::Linear, q)
                    .expect("valid")
                    .as_vec4()
            })
            .collect();
        let seams = seam_queries(&ch, 4, 2);
        let (sa, sb): (Vec<Query>, Vec<Query>) = seams.iter().copied().unzip();
        for (format, unorm) in [
            (TexelFormat::Rgba32Float, UnormStrategy::Clamp),
            (TexelFormat::Rgba8Unorm, UnormStrategy::Clamp),
            (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias),
        ] {
            for packing in Packing::ALL {
                let c = TextureUnitConfig {
                    layout: LayoutOptions {
                        format,
                        unorm,
                        packing,
                        ..LayoutOptions::default()
                    },
                    ..TextureUnitConfig::default()
                };
                let mut s = TextureUnitSampler::new(&ch, c).expect("fits");
                let (out, _) = run(&mut s, Filter::Linear, &q);
                let (oa, _) = run(&mut s, Filter::Linear, &sa);
                let (ob, _) = run(&mut s, Filter::Linear, &sb);
                let (gs, ss) = (stats(&out, |n| g[n]), stats(&oa, |n| ob[n]));
                let st = s.layout().stats();
                let _ = writeln!(
                    md,
                    "| {data} | {} | {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} / {} |",
                    format.name(),
                    if format == TexelFormat::Rgba8Unorm {
                        unorm.name()
                    } else {
                        "-"
                    },
                    packing.name(),
                    gs.max,
                    gs.rms,
                    ss.max,
                    ss.rms,
                    st.corrections_clamped,
                    4 * st.corrections
                );
            }
        }
    }
    let _ = writeln!(md);

    // Memory.
    let _ = writeln!(
        md,
        "## Memory (icosphere, 1280 faces, closed, all levels)\n\nRatios are texels per shared \
         sample over all levels (`MipChain::stored_samples`). `used`: texels holding a sample \
         or a correction; `levels`: the level rectangles (slots, gaps included); `allocated`: \
         the whole texture (atlas or mip chain, all pages). Bytes for Rgba8Unorm / Rgba16Float \
         / Rgba32Float.\n\n| R | packing | levels | pages | page | shared | used | levels | \
         allocated | finest level used / shared finest | MiB u8 / f16 / f32 |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut mem_rows = Vec::new();
    for r in [4u32, 8, 16, 32, 64] {
        let ch = chain(3, r, smooth);
        for packing in Packing::ALL {
            for placement in LevelPlacement::ALL {
                let o = LayoutOptions {
                    packing,
                    placement,
                    format: TexelFormat::Rgba8Unorm,
                    unorm: UnormStrategy::Clamp,
                    max_dimension: 16384,
                };
                let lay = TextureLayout::build(&ch, o).expect("fits");
                let m = lay.memory();
                let k = lay.max_level() as usize;
                let fine = m.used_texels[k] as f64 / m.shared_samples_finest as f64;
                let mib = |f: TexelFormat| m.bytes(f) as f64 / (1 << 20) as f64;
                let [w, h] = lay.page_size();
                let _ = writeln!(
                    md,
                    "| {r} | {} | {} | {} | {w}x{h} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} / {:.2} / {:.2} |",
                    packing.name(),
                    placement.name(),
                    lay.page_count(),
                    m.shared_samples,
                    m.used_ratio(),
                    m.level_ratio(),
                    m.allocated_ratio(),
                    fine,
                    mib(TexelFormat::Rgba8Unorm),
                    mib(TexelFormat::Rgba16Float),
                    mib(TexelFormat::Rgba32Float)
                );
                mem_rows.push((r, packing, placement, lay.page_count(), [w, h], m));
            }
        }
    }
    print!("{md}");

    if let Some(path) = json_path {
        let mut j = String::from("{\n  \"hardware_path\": [\n");
        for (n, r) in rows.iter().enumerate() {
            let _ = writeln!(
                j,
                "    {{\"colors\": \"{}\", \"config\": \"{}\", \"format\": \"{}\", \"unorm\": \"{}\", \"filter\": \"{}\", \"precision\": \"{}\", \"gold_max\": {:e}, \"gold_rms\": {:e}, \"quant_max\": {:e}, \"quant_rms\": {:e}, \"seam_max\": {:e}, \"seam_rms\": {:e}, \"clamped_corrections\": {:e}, \"speed_vs_exact\": {:.4}, \"mqps\": {:.4}}}{}",
                r.data,
                r.config,
                r.format.name(),
                r.unorm,
                r.filter,
                r.precision,
                r.gold.max,
                r.gold.rms,
                r.ideal.max,
                r.ideal.rms,
                r.seam.max,
                r.seam.rms,
                r.clamped,
                r.rate_ratio,
                r.mqps,
                if n + 1 < rows.len() { "," } else { "" }
            );
        }
        j.push_str("  ],\n  \"memory\": [\n");
        for (n, (r, p, pl, pages, size, m)) in mem_rows.iter().enumerate() {
            let _ = writeln!(
                j,
                "    {{\"resolution\": {r}, \"packing\": \"{}\", \"placement\": \"{}\", \"pages\": {pages}, \"page\": [{}, {}], \"shared_samples\": {}, \"used_ratio\": {:.4}, \"level_ratio\": {:.4}, \"allocated_ratio\": {:.4}, \"bytes_rgba8\": {}}}{}",
                p.name(),
                pl.name(),
                size[0],
                size[1],
                m.shared_samples,
                m.used_ratio(),
                m.level_ratio(),
                m.allocated_ratio(),
                m.bytes(TexelFormat::Rgba8Unorm),
                if n + 1 < mem_rows.len() { "," } else { "" }
            );
        }
        j.push_str("  ]\n}\n");
        std::fs::write(&path, j).expect("writable --json path");
        eprintln!("wrote {path}");
    }
}
