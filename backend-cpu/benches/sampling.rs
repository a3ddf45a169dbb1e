//! Exact mesh-color sampling against plain bilinear (and trilinear) sampling of a 2D texture
//! with the same number of texels.
//!
//! - Mesh: a 100 x 100 grid of quads, 20 000 triangles, every face at `R = 32`, colors from a
//!   smooth function of position plus noise. [`CpuSampler`] built with mip levels.
//! - Texture: RGBA `f32`, as many texels as the mesh colors store (shared storage, finest
//!   level: `V + 31 E + 465 F` = 10 246 401), in a near-square `W x H`; clamp-to-edge
//!   bilinear filtering, written the way a careful software sampler would be (no allocation,
//!   4-wide SIMD per texel, `floor` of a value known to be `>= -1` by integer conversion, the
//!   same as the mesh path). The trilinear baseline adds a 2x2 box-filtered mip pyramid.
//! - Queries: 2^20 per batch, random faces, barycentrics uniform on the triangle, lods uniform
//!   in `[0, log2 R]` (`lod0` variants: the finest level only, the like-for-like comparison
//!   with bilinear at full size); texture queries are random `(u, v)` with lods drawn from
//!   the same `[0, log2 R]`, so both sides read each level below their finest equally often.
//!   Queries are generated once, outside the timing.
//!
//! - Controls: `texture_bilinear_same_bytes` filters a texture as large as the expanded
//!   lattice (same bytes rather than same texels), and `meshcolors_linear_lod0_finest_only` a
//!   sampler built with `Requirements::mips = false` (finest levels only: 561 colors a face
//!   against 783 with mips and about 512 in the shared storage).
//!
//! - Ptex's query stream (`ptex/...`): SplitMix64 seeded `0x5eed0001`, three draws a query:
//!   face `(r0 >> 32) % F`, `u = (r1 >> 40) 2^-24`, `v` likewise, folded into the triangle
//!   (`u, v = 1 - u, 1 - v`) when `u + v > 1`, barycentrics `(1 - u - v, u, v)`. Lods, where
//!   they are random, come from a second stream (seed `0x5eed0002`, uniform in `[0, log2 R]`)
//!   so that faces and points are exactly Ptex's. Each of nearest, linear at the finest level,
//!   linear at random lods and trilinear runs with every kernel: `grouped`, the scalar kernel
//!   kept as the baseline, `pipelined`, the default, and `sorted`, the coherent order (see
//!   `meshcolors_cpu::Kernel`). `coherent/...`: linear and trilinear on the same queries sorted
//!   by face (a coherent stream, as a renderer's pass over faces would send), every kernel.
//!
//! Each variant runs single-threaded (`seq`) and over rayon's pool (`par`); throughput is in
//! queries, so criterion prints the time per query directly. The paired ratios printed after
//! criterion's runs (see `paired`) are the figures to quote on a shared machine: pipelined
//! against grouped, every filter's pipelined kernel against plain 2D bilinear, trilinear
//! against linear, sorted against pipelined, two threads against one (also in process CPU
//! time, which tells what the threads cost each other apart from how much core time the pool
//! got), huge pages against none, and a coherent stream (the same queries sorted by face)
//! with the pipelined and sorted kernels against the random one.
//!
//! `cargo bench -p meshcolors-cpu --bench sampling -- --warm-up-time 1 --measurement-time 3`;
//! Ptex's stream alone: `SAMPLING_PTEX_ONLY=1 cargo bench -p meshcolors-cpu --bench sampling --
//! --warm-up-time 1 --measurement-time 2 ptex/` (a filter that matches no criterion bench,
//! such as `ptex/none`, prints the paired ratios alone). For the memory system's limits and
//! instruction and miss counts a query, see `examples/kernel_profile.rs`.

use criterion::{Criterion, Throughput, criterion_main};
use meshcolors::glam::Vec4;
use meshcolors::shapes::{self, Shape};
use meshcolors::{
    Filter, FilterSet, MeshColors, Query, Requirements, Resolution, Sampler, Topology,
};
use meshcolors_cpu::{CpuSampler, Kernel, Levels, Mode};
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

const GRID: u32 = 100;
const R: u32 = 32;
const QUERIES: usize = 1 << 20;
const CHUNK: usize = 2048;
const KERNELS: [Kernel; 3] = [Kernel::Grouped, Kernel::Pipelined, Kernel::Sorted];

/// SplitMix64, so every run times the same queries.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn mesh() -> MeshColors {
    let Shape { positions, faces } = shapes::grid(GRID);
    let topo = Topology::from_triangles(&faces, (GRID + 1) * (GRID + 1)).expect("valid grid");
    let res = vec![Resolution::new(R).expect("power of two"); faces.len()];
    let mut rng = Rng(1);
    MeshColors::from_fn(topo, &res, &positions, |s| {
        let p = s.position.as_vec3();
        Vec4::new(
            0.5 + 0.5 * (p.x * 0.37).sin(),
            0.5 + 0.5 * (p.y * 0.23).cos(),
            rng.unit(),
            1.0,
        )
    })
    .expect("finite colors")
}

fn mesh_queries(faces: u32, lod_max: f32, seed: u64) -> Vec<Query> {
    let mut rng = Rng(seed);
    (0..QUERIES)
        .map(|_| {
            let face = (rng.next() % u64::from(faces)) as u32;
            let (mut b1, mut b2) = (rng.unit(), rng.unit());
            if b1 + b2 > 1.0 {
                (b1, b2) = (1.0 - b1, 1.0 - b2);
            }
            Query::new(face, [1.0 - b1 - b2, b1, b2], rng.unit() * lod_max)
        })
        .collect()
}

/// Ptex's query stream (see the module docs): `QUERIES` queries, lods uniform in `[0, lod_max]`
/// from a second stream.
fn ptex_queries(faces: u32, lod_max: f32) -> Vec<Query> {
    let mut rng = Rng(0x5eed_0001);
    let mut lods = Rng(0x5eed_0002);
    let unit = |r: u64| (r >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
    (0..QUERIES)
        .map(|_| {
            let face = ((rng.next() >> 32) % u64::from(faces)) as u32;
            let (mut u, mut v) = (unit(rng.next()), unit(rng.next()));
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            Query::new(face, [1.0 - u - v, u, v], lods.unit() * lod_max)
        })
        .collect()
}

/// One level of an RGBA `f32` texture.
struct Level {
    w: u32,
    h: u32,
    texels: Vec<Vec4>,
}

impl Level {
    /// Clamp-to-edge bilinear filtering at normalised `(u, v)`, texel centres at half
    /// integers.
    #[inline(always)]
    fn bilinear(&self, u: f32, v: f32) -> Vec4 {
        let x = u * self.w as f32 - 0.5;
        let y = v * self.h as f32 - 0.5;
        // x, y >= -0.5: truncating x + 1 is floor(x) + 1.
        let xi = (x + 1.0) as i32 - 1;
        let yi = (y + 1.0) as i32 - 1;
        let fx = x - xi as f32;
        let fy = y - yi as f32;
        let (wm, hm) = (self.w as i32 - 1, self.h as i32 - 1);
        let x0 = xi.clamp(0, wm) as usize;
        let x1 = (xi + 1).clamp(0, wm) as usize;
        let r0 = yi.clamp(0, hm) as usize * self.w as usize;
        let r1 = (yi + 1).clamp(0, hm) as usize * self.w as usize;
        let t = &self.texels;
        let (c00, c10, c01, c11) = (t[r0 + x0], t[r0 + x1], t[r1 + x0], t[r1 + x1]);
        let top = c00 + (c10 - c00) * fx;
        let bottom = c01 + (c11 - c01) * fx;
        top + (bottom - top) * fy
    }
}

/// A plain 2D texture with a 2x2 box-filtered mip pyramid.
struct Texture {
    levels: Vec<Level>,
}

impl Texture {
    fn new(texels: u64) -> Texture {
        let w = (texels as f64).sqrt().ceil() as u32;
        let h = texels.div_ceil(u64::from(w)) as u32;
        let mut rng = Rng(2);
        let base = Level {
            w,
            h,
            texels: (0..w * h)
                .map(|n| {
                    let (x, y) = ((n % w) as f32, (n / w) as f32);
                    Vec4::new(
                        0.5 + 0.5 * (x * 0.01).sin(),
                        0.5 + 0.5 * (y * 0.02).cos(),
                        rng.unit(),
                        1.0,
                    )
                })
                .collect(),
        };
        let mut levels = vec![base];
        while let Some(l) = levels.last().filter(|l| l.w > 1 || l.h > 1) {
            let (w2, h2) = (l.w.div_ceil(2), l.h.div_ceil(2));
            let at = |x: u32, y: u32| l.texels[(y.min(l.h - 1) * l.w + x.min(l.w - 1)) as usize];
            let texels = (0..w2 * h2)
                .map(|n| {
                    let (x, y) = (2 * (n % w2), 2 * (n / w2));
                    (at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1)) * 0.25
                })
                .collect();
            levels.push(Level {
                w: w2,
                h: h2,
                texels,
            });
        }
        Texture { levels }
    }

    #[inline(always)]
    fn trilinear(&self, u: f32, v: f32, lod: f32) -> Vec4 {
        let top = (self.levels.len() - 1) as f32;
        let l = lod.clamp(0.0, top);
        let m = l as usize;
        let t = l - m as f32;
        let a = self.levels[m].bilinear(u, v);
        if t == 0.0 {
            return a;
        }
        let c = self.levels[m + 1].bilinear(u, v);
        a + (c - a) * t
    }
}

fn run_texture(
    qs: &[[f32; 3]],
    out: &mut [Vec4],
    parallel: bool,
    f: impl Fn(&[f32; 3]) -> Vec4 + Sync,
) {
    if parallel {
        qs.par_chunks(CHUNK)
            .zip(out.par_chunks_mut(CHUNK))
            .for_each(|(qs, os)| {
                for (q, o) in qs.iter().zip(os) {
                    *o = f(q);
                }
            });
    } else {
        for (q, o) in qs.iter().zip(out.iter_mut()) {
            *o = f(q);
        }
    }
}

fn sampling(c: &mut Criterion) {
    let colors = mesh();
    let faces = colors.topology().face_count();
    let texels = colors.stored_samples();
    let req = Requirements {
        filters: FilterSet::ALL,
        mips: true,
        max_resolution: Resolution::new(R).expect("power of two"),
        faces,
        values: Requirements::LDR,
    };
    let mut sampler = CpuSampler::from_colors(&colors, Levels::for_requirements(&req), Mode::Exact)
        .expect("fits");
    let finest_req = Requirements {
        mips: false,
        ..req.clone()
    };
    let mut finest =
        CpuSampler::from_colors(&colors, Levels::for_requirements(&finest_req), Mode::Exact)
            .expect("fits");
    drop(colors);
    let big = Texture::new(sampler.lattice_bytes() / 16);
    let texture = Texture::new(texels);
    let lod_max = R.trailing_zeros() as f32;
    let q_lod0 = mesh_queries(faces, 0.0, 3);
    let q_rand = mesh_queries(faces, lod_max, 4);
    let p_rand = ptex_queries(faces, lod_max);
    let p_lod0: Vec<Query> = p_rand
        .iter()
        .map(|q| Query::new(q.face, q.bary, 0.0))
        .collect();
    // Ptex's queries in face order (stable): a coherent stream.
    let mut p_sorted = p_rand.clone();
    p_sorted.sort_by_key(|q| q.face);
    let mut rng = Rng(5);
    // The same lod distribution as the mesh queries, so that both sides read their finest
    // level, the next, ... with the same probabilities.
    let tq: Vec<[f32; 3]> = (0..QUERIES)
        .map(|_| [rng.unit(), rng.unit(), rng.unit() * lod_max])
        .collect();
    eprintln!(
        "mesh: {faces} faces at R = {R}, lattice {} MiB (huge pages advised: {}, {}); \
         texture {} x {} = {} texels (mesh colors store {texels}), {} levels; {QUERIES} \
         queries, {} threads",
        sampler.lattice_bytes() >> 20,
        sampler.huge_pages(),
        anon_huge_pages(),
        texture.levels[0].w,
        texture.levels[0].h,
        texture.levels[0].w * texture.levels[0].h,
        texture.levels.len(),
        rayon::current_num_threads()
    );

    let mut out = vec![Vec4::ZERO; QUERIES];
    let mut group = c.benchmark_group("sampling");
    group.throughput(Throughput::Elements(QUERIES as u64));
    for (parallel, name) in [(false, "seq"), (true, "par")] {
        group.bench_function(format!("texture_bilinear/{name}"), |b| {
            let base = &texture.levels[0];
            b.iter(|| {
                run_texture(&tq, &mut out, parallel, |q| base.bilinear(q[0], q[1]));
                black_box(&mut out);
            })
        });
        group.bench_function(format!("texture_trilinear/{name}"), |b| {
            b.iter(|| {
                run_texture(&tq, &mut out, parallel, |q| {
                    texture.trilinear(q[0], q[1], q[2])
                });
                black_box(&mut out);
            })
        });
        group.bench_function(format!("texture_bilinear_same_bytes/{name}"), |b| {
            let base = &big.levels[0];
            b.iter(|| {
                run_texture(&tq, &mut out, parallel, |q| base.bilinear(q[0], q[1]));
                black_box(&mut out);
            })
        });
        finest.set_parallel(parallel);
        group.bench_function(format!("meshcolors_linear_lod0_finest_only/{name}"), |b| {
            b.iter(|| {
                finest
                    .sample(Filter::Linear, &q_lod0, &mut out)
                    .expect("valid batch");
                black_box(&mut out);
            })
        });
        sampler.set_parallel(parallel);
        for (filter, qs, id) in [
            (Filter::Linear, &q_lod0, "meshcolors_linear_lod0"),
            (Filter::Linear, &q_rand, "meshcolors_linear"),
            (Filter::Trilinear, &q_rand, "meshcolors_trilinear"),
        ] {
            group.bench_function(format!("{id}/{name}"), |b| {
                b.iter(|| {
                    sampler.sample(filter, qs, &mut out).expect("valid batch");
                    black_box(&mut out);
                })
            });
        }
    }
    sampler.set_parallel(false);
    for (parallel, name) in [(false, "seq"), (true, "par")] {
        sampler.set_parallel(parallel);
        for kernel in KERNELS {
            sampler.set_kernel(kernel);
            for (filter, qs, id) in [
                (Filter::Nearest, &p_lod0, "ptex/nearest"),
                (Filter::Linear, &p_lod0, "ptex/linear_lod0"),
                (Filter::Linear, &p_rand, "ptex/linear"),
                (Filter::Trilinear, &p_rand, "ptex/trilinear"),
                (Filter::Linear, &p_sorted, "coherent/linear"),
                (Filter::Trilinear, &p_sorted, "coherent/trilinear"),
            ] {
                group.bench_function(format!("{id}/{}/{name}", kernel.name()), |b| {
                    b.iter(|| {
                        sampler.sample(filter, qs, &mut out).expect("valid batch");
                        black_box(&mut out);
                    })
                });
            }
        }
    }
    sampler.set_kernel(Kernel::default());
    group.finish();

    // Paired rounds: this machine may be shared, and load that comes and goes between two
    // criterion runs skews their ratio. Alternating short bursts of the two sides and taking
    // the median of the per-round ratios cancels load that changes more slowly than a round.
    eprintln!("paired ratios (median of {ROUNDS} interleaved rounds of {BURST} queries each):");
    let out = &mut out[..BURST];
    ptex_paired(&mut sampler, &p_lod0, &p_rand, &texture.levels[0], &tq, out);
    if std::env::var_os("SAMPLING_PTEX_ONLY").is_some() {
        return;
    }
    for parallel in [false, true] {
        sampler.set_parallel(parallel);
        let name = if parallel { "par" } else { "seq" };
        let base = &texture.levels[0];
        let mut bilinear =
            |o: &mut [Vec4]| run_texture(&tq[..BURST], o, parallel, |q| base.bilinear(q[0], q[1]));
        let mut trilinear = |o: &mut [Vec4]| {
            run_texture(&tq[..BURST], o, parallel, |q| {
                texture.trilinear(q[0], q[1], q[2])
            })
        };
        for (filter, qs, label, is_tri) in [
            (Filter::Linear, &q_lod0, "linear lod0", false),
            (Filter::Linear, &q_rand, "linear     ", false),
            (Filter::Trilinear, &q_rand, "trilinear  ", false),
            (Filter::Trilinear, &q_rand, "trilinear  ", true),
        ] {
            let mut mesh = |o: &mut [Vec4]| {
                sampler
                    .sample(filter, &qs[..BURST], o)
                    .expect("valid batch")
            };
            let (r, a, b) = if is_tri {
                paired(&mut mesh, &mut trilinear, out)
            } else {
                paired(&mut mesh, &mut bilinear, out)
            };
            let against = if is_tri { "trilinear" } else { "bilinear " };
            eprintln!(
                "  {name}: meshcolors {label} {a:6.1} ns/query, texture {against} {b:6.1} ns/query, ratio {r:.2}"
            );
        }
    }
}

/// The paired ratios of Ptex's stream: each line is the median over interleaved rounds of the
/// time of the first side over the second's.
fn ptex_paired(
    sampler: &mut CpuSampler,
    p_lod0: &[Query],
    p_rand: &[Query],
    base: &Level,
    tq: &[[f32; 3]],
    out: &mut [Vec4],
) {
    let setup = |s: &mut CpuSampler, kernel: Kernel, parallel: bool| {
        s.set_kernel(kernel);
        s.set_parallel(parallel);
    };
    let burst = |s: &mut CpuSampler, filter: Filter, qs: &[Query], o: &mut [Vec4]| {
        s.sample(filter, &qs[..o.len()], o).expect("valid batch")
    };
    // The queries of a burst, in face order: a coherent stream with the same queries.
    let mut sorted = p_rand[..out.len()].to_vec();
    sorted.sort_by_key(|q| q.face);
    let cell = std::cell::RefCell::new(sampler);
    let filters = [
        (Filter::Nearest, p_lod0, "nearest    "),
        (Filter::Linear, p_lod0, "linear lod0"),
        (Filter::Linear, p_rand, "linear     "),
        (Filter::Trilinear, p_rand, "trilinear  "),
    ];
    eprintln!("ptex stream, paired (time of the first over the second):");
    for parallel in [false, true] {
        let name = if parallel { "par" } else { "seq" };
        for (filter, qs, label) in filters {
            let mut a = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, Kernel::Pipelined, parallel);
                burst(s, filter, qs, o)
            };
            let mut b = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, Kernel::Grouped, parallel);
                burst(s, filter, qs, o)
            };
            let (r, ta, tb) = paired(&mut a, &mut b, out);
            eprintln!(
                "  {name}: {label} pipelined {ta:6.1} ns/query, grouped {tb:6.1}: ratio {r:.2} \
                 (speed-up {:.2}x)",
                1.0 / r
            );
        }
        for (filter, qs, label) in filters {
            let mut a = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, Kernel::Sorted, parallel);
                burst(s, filter, qs, o)
            };
            let mut b = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, Kernel::Pipelined, parallel);
                burst(s, filter, qs, o)
            };
            let (r, ta, tb) = paired(&mut a, &mut b, out);
            eprintln!(
                "  {name}: {label} sorted {ta:6.1} ns/query, pipelined {tb:6.1}: ratio {r:.2}"
            );
        }
        let mut bilinear = |o: &mut [Vec4]| {
            run_texture(&tq[..o.len()], o, parallel, |q| base.bilinear(q[0], q[1]))
        };
        for (filter, qs, label) in filters {
            let mut a = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, Kernel::Pipelined, parallel);
                burst(s, filter, qs, o)
            };
            let (r, ta, tb) = paired(&mut a, &mut bilinear, out);
            eprintln!(
                "  {name}: {label} pipelined {ta:6.1} ns/query against plain 2D bilinear \
                 {tb:6.1}: ratio {r:.2}"
            );
        }
        for kernel in [Kernel::Pipelined, Kernel::Grouped] {
            let mut a = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, kernel, parallel);
                burst(s, Filter::Linear, p_lod0, o)
            };
            let (r, ta, tb) = paired(&mut a, &mut bilinear, out);
            eprintln!(
                "  {name}: linear lod0 {} {ta:6.1} ns/query against plain 2D bilinear {tb:6.1}: \
                 ratio {r:.2}",
                kernel.name()
            );
        }
        for kernel in [Kernel::Pipelined, Kernel::Grouped, Kernel::Sorted] {
            let mut tri = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, kernel, parallel);
                burst(s, Filter::Trilinear, p_rand, o)
            };
            let mut lin = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, kernel, parallel);
                burst(s, Filter::Linear, p_rand, o)
            };
            let (r, ta, tb) = paired(&mut tri, &mut lin, out);
            eprintln!(
                "  {name}: {} trilinear {ta:6.1} ns/query against linear {tb:6.1}: ratio {r:.2}",
                kernel.name()
            );
        }
        for (filter, label) in [
            (Filter::Linear, "linear   "),
            (Filter::Trilinear, "trilinear"),
        ] {
            for kernel in [Kernel::Pipelined, Kernel::Sorted] {
                let mut coherent = |o: &mut [Vec4]| {
                    let s = &mut *cell.borrow_mut();
                    setup(s, kernel, parallel);
                    burst(s, filter, &sorted, o)
                };
                let mut random = |o: &mut [Vec4]| {
                    let s = &mut *cell.borrow_mut();
                    setup(s, Kernel::Pipelined, parallel);
                    burst(s, filter, p_rand, o)
                };
                let (r, ta, tb) = paired(&mut coherent, &mut random, out);
                eprintln!(
                    "  {name}: {label} {}, stream sorted by face {ta:6.1} ns/query against \
                     pipelined on the random one {tb:6.1}: ratio {r:.2}",
                    kernel.name()
                );
            }
        }
    }
    for (filter, qs, label) in filters {
        for kernel in [Kernel::Pipelined, Kernel::Grouped, Kernel::Sorted] {
            let mut two = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, kernel, true);
                burst(s, filter, qs, o)
            };
            let mut one = |o: &mut [Vec4]| {
                let s = &mut *cell.borrow_mut();
                setup(s, kernel, false);
                burst(s, filter, qs, o)
            };
            let (r, ta, tb) = paired(&mut one, &mut two, out);
            // The process's CPU time a query, summed over its threads: on a machine whose
            // other cores are busy the wall-clock speed-up says how much core time the pool
            // got; this says how much the threads slow each other down (sharing the memory
            // system), and `threads * one / many` what the speed-up would be on free cores,
            // as far as the threads did run at once (the cores the pool ran on says it).
            let (c1, cn, cores) = cpu_per_query(&mut one, &mut two, out);
            let threads = rayon::current_num_threads();
            eprintln!(
                "  {label} {}: one thread {ta:6.1} ns/query, {threads} threads {tb:6.1}: \
                 speed-up {r:.2}x; CPU time {c1:6.1} and {cn:6.1} ns/query, so {:.2}x on \
                 {threads} free cores (the pool ran on {cores:.2} cores)",
                kernel.name(),
                threads as f64 * c1 / cn
            );
        }
    }
    // Huge pages: the lattice is copied into an allocation advised against them, measured,
    // and copied back; each side is measured in its own rounds (a copy between bursts would
    // dominate), alternating.
    let s = &mut *cell.borrow_mut();
    setup(s, Kernel::Pipelined, false);
    for kernel in [Kernel::Pipelined, Kernel::Grouped] {
        s.set_kernel(kernel);
        let mut with = Vec::new();
        let mut without = Vec::new();
        for n in 0..6 {
            let on = n % 2 == 0;
            let taken = s.set_huge_pages(on).expect("memory for a copy");
            let t: Vec<f64> = (0..5)
                .map(|_| time(&mut |o| burst(s, Filter::Linear, p_rand, o), out))
                .collect();
            let m = median(t);
            if on {
                with.push((m, taken, anon_huge_pages()));
            } else {
                without.push(m);
            }
        }
        s.set_huge_pages(true).expect("memory for a copy");
        eprintln!(
            "  seq: linear {} with huge pages {:?} ns/query (advice taken, AnonHugePages), \
             without {:?}",
            kernel.name(),
            with,
            without
        );
    }
    s.set_kernel(Kernel::default());
}

/// `AnonHugePages` of this process (Linux), or `"?"`.
fn anon_huge_pages() -> String {
    std::fs::read_to_string("/proc/self/smaps_rollup")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("AnonHugePages"))
                .map(|l| l.split_whitespace().skip(1).collect::<Vec<_>>().join(" "))
        })
        .unwrap_or_else(|| "?".into())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Queries a paired round filters: the whole stream, as criterion's runs do. Shorter bursts
/// filter the same first queries round after round, which is not the stream criterion times
/// (measured with 2^18: two threads 1.51-1.65x one for linear and trilinear, where
/// criterion's runs of the whole stream gave 1.85-1.97x).
const BURST: usize = QUERIES;
const ROUNDS: usize = 9;

/// Nanoseconds per query of one burst.
fn time(f: &mut dyn FnMut(&mut [Vec4]), out: &mut [Vec4]) -> f64 {
    let t = Instant::now();
    f(out);
    black_box(&mut *out);
    t.elapsed().as_secs_f64() * 1e9 / out.len() as f64
}

/// CPU time of this process (every thread), in seconds; 0 where unknown.
fn cpu_seconds() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `clock_gettime` writes the struct it is given.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) } == 0 {
            return t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9;
        }
    }
    0.0
}

/// Medians over interleaved rounds of the CPU time a query (all threads) of `a` and `b`, and
/// of the cores `b` ran on (its CPU time over its wall-clock time: below 2 for two threads
/// when other processes held the cores).
fn cpu_per_query(
    a: &mut dyn FnMut(&mut [Vec4]),
    b: &mut dyn FnMut(&mut [Vec4]),
    out: &mut [Vec4],
) -> (f64, f64, f64) {
    let (mut ca, mut cb, mut cores) = (Vec::new(), Vec::new(), Vec::new());
    let one = |f: &mut dyn FnMut(&mut [Vec4]), out: &mut [Vec4]| {
        let (t, w) = (cpu_seconds(), Instant::now());
        f(out);
        black_box(&mut *out);
        let cpu = cpu_seconds() - t;
        (
            cpu * 1e9 / out.len() as f64,
            cpu / w.elapsed().as_secs_f64(),
        )
    };
    for _ in 0..ROUNDS {
        ca.push(one(a, out).0);
        let (c, k) = one(b, out);
        cb.push(c);
        cores.push(k);
    }
    (median(ca), median(cb), median(cores))
}

/// Median over interleaved rounds of `a / b`, and the medians of `a` and `b` (ns per query).
fn paired(
    a: &mut dyn FnMut(&mut [Vec4]),
    b: &mut dyn FnMut(&mut [Vec4]),
    out: &mut [Vec4],
) -> (f64, f64, f64) {
    let (mut r, mut ta, mut tb) = (Vec::new(), Vec::new(), Vec::new());
    for n in 0..ROUNDS {
        // Alternate which side goes first.
        let (x, y) = if n % 2 == 0 {
            let x = time(a, out);
            (x, time(b, out))
        } else {
            let y = time(b, out);
            (time(a, out), y)
        };
        r.push(x / y);
        ta.push(x);
        tb.push(y);
    }
    (median(r), median(ta), median(tb))
}

/// The criterion group. Its generated `pub fn` has no docs; in a private module it needs
/// none.
mod group {
    criterion::criterion_group!(benches, super::sampling);
}

criterion_main!(group::benches);
