//! One kernel on Ptex's query stream, for profilers: what the `sampling` bench times, in a
//! process small enough to run under `valgrind --tool=cachegrind`, plus probes of the memory
//! system the kernels are bound by. Times are this thread's CPU time (a shared machine's other
//! processes do not stretch them, though their memory traffic still counts).
//!
//! `kernel_profile FILTER KERNEL [FACES] [QUERIES] [REPS] [STREAM]`
//! - `FILTER`: `nearest`, `linear0` (linear, finest level), `linear` (random lods), `trilinear`;
//! - `KERNEL`: `grouped`, `pipelined`, `sorted`, `paired` (grouped and pipelined alternated,
//!   batch by batch, with the median of the per-batch ratios), `all` (grouped, pipelined and
//!   sorted alternated, each one's median and the medians of the per-round ratios),
//!   `trilin` (trilinear against linear with each kernel, alternated, at the random lods of
//!   `FILTER` `linear` or `trilinear`), `threads` (the pipelined and sorted kernels on one
//!   thread and on a pool of two, alternated, in wall-clock time, with the cores the pool
//!   got), `floor` (the memory floor of the stream: each query's distinct lattice lines,
//!   from `CpuSampler::read_offsets`, loaded in stream order with prefetches and no
//!   arithmetic, alternated with the pipelined and grouped kernels; with `trilinear`, linear
//!   too, so that the floors' ratio bounds trilinear over linear), or `none` (builds
//!   everything, filters nothing: the baseline a profile subtracts);
//! - `FACES` (default 20 000) faces at `R = 32` on a grid, as in the bench (128 faces, a 1.5
//!   MiB lattice, fit L2: the kernel's arithmetic alone); `QUERIES` (default 2^20) queries of
//!   Ptex's stream; `REPS` (default 5) batches, the median printed;
//! - `STREAM`: `ptex` (default: Ptex's random faces and points) or `coherent` (the same
//!   queries sorted by face, stably: what a renderer's face-ordered pass would send).
//!
//! `kernel_profile chase BYTES CHAINS`: `CHAINS` independent random pointer chases through a
//! huge-page-advised buffer of `BYTES`, one cache line a step: the latency of one miss
//! (`CHAINS = 1`) and how many misses a core overlaps (the time a line as `CHAINS` grows).
//!
//! `kernel_profile prefetched BYTES AHEAD HINT BUDDY`: random lines of such a buffer, each
//! prefetched `AHEAD` lines before it is read (`HINT` 0 to 3: `prefetcht0`, `t1`, `t2`,
//! `nta`); with `BUDDY = 1` the other line of each 128-byte pair is read too, unprefetched
//! (whether the hardware fetches pairs). The fewest nanoseconds a random line one core can
//! reach when it knows its addresses early, as the pipelined kernel does.
//!
//! Cachegrind: the difference between a kernel's run and `none`'s, over the queries filtered,
//! is that kernel's instructions and simulated cache misses a query, e.g.
//! `valgrind --tool=cachegrind --cache-sim=yes --LL=33554432,16,64
//! target/release/examples/kernel_profile linear pipelined 20000 65536 1`.

use meshcolors::glam::Vec4;
use meshcolors::shapes::{self, Shape};
use meshcolors::{
    Filter, FilterSet, MeshColors, Query, Requirements, Resolution, Sampler, Topology,
};
use meshcolors_cpu::{CpuSampler, Kernel, Levels, Mode};
use std::hint::black_box;
use std::time::Instant;

const R: u32 = 32;

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// Ptex's stream, as in the bench: faces and points from seed `0x5eed0001`, lods uniform in
/// `[0, lod_max]` from seed `0x5eed0002`.
fn ptex_queries(faces: u32, n: usize, lod_max: f32) -> Vec<Query> {
    let mut rng = Rng(0x5eed_0001);
    let mut lods = Rng(0x5eed_0002);
    let unit = |r: u64| (r >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
    (0..n)
        .map(|_| {
            let face = ((rng.next() >> 32) % u64::from(faces)) as u32;
            let (mut u, mut v) = (unit(rng.next()), unit(rng.next()));
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            Query::new(face, [1.0 - u - v, u, v], unit(lods.next()) * lod_max)
        })
        .collect()
}

/// This thread's CPU time in seconds: unlike the wall clock, not stretched when another
/// process shares the core (a shared machine), though its cache and memory traffic still
/// count.
fn cpu_time() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` is a valid timespec to write.
        unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
        t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
    }
    #[cfg(not(target_os = "linux"))]
    {
        std::time::UNIX_EPOCH
            .elapsed()
            .map_or(0.0, |d| d.as_secs_f64())
    }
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

/// CPU time of the whole process (every thread), in seconds.
fn process_cpu_time() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` is a valid timespec to write.
        unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
        t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
    }
    #[cfg(not(target_os = "linux"))]
    {
        0.0
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn chase(bytes: usize, chains: usize) {
    const LINE: usize = 64;
    let lines = bytes / LINE;
    // One `usize` a line (the rest of the line is padding): a random cyclic permutation.
    let mut next: Vec<usize> = Vec::with_capacity(lines * (LINE / size_of::<usize>()));
    #[cfg(target_os = "linux")]
    {
        let start = (next.as_ptr() as usize).next_multiple_of(2 << 20);
        let end = (next.as_ptr() as usize + bytes) / (2 << 20) * (2 << 20);
        if end > start {
            // SAFETY: inside the allocation; the advice only picks the page size.
            unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
        }
    }
    next.resize(lines * (LINE / size_of::<usize>()), 0);
    let mut order: Vec<usize> = (0..lines).collect();
    let mut rng = Rng(7);
    for n in (1..lines).rev() {
        order.swap(n, (rng.next() % (n as u64 + 1)) as usize);
    }
    for w in 0..lines {
        next[order[w] * 8] = order[(w + 1) % lines] * 8;
    }
    let steps = 1 << 22;
    let mut at: Vec<usize> = (0..chains).map(|c| order[c * lines / chains] * 8).collect();
    let mut times = Vec::new();
    for _ in 0..5 {
        let t = cpu_time();
        for _ in 0..steps / chains {
            for a in at.iter_mut() {
                *a = next[*a];
            }
        }
        black_box(&at);
        times.push((cpu_time() - t) * 1e9 / steps as f64);
    }
    println!("AnonHugePages {}", anon_huge_pages());
    println!(
        "chase: {} MiB, {chains} chains: {:.2} ns a line ({:.1} ns a step of one chain)",
        bytes >> 20,
        median(times.clone()),
        median(times) * chains as f64
    );
}

/// `len` colors (all ones) in an allocation advised for huge pages, as the sampler's lattice
/// is.
fn huge_colors(len: usize) -> Vec<Vec4> {
    let mut buf: Vec<Vec4> = Vec::with_capacity(len);
    #[cfg(target_os = "linux")]
    {
        let bytes = len * size_of::<Vec4>();
        let start = (buf.as_ptr() as usize).next_multiple_of(2 << 20);
        let end = (buf.as_ptr() as usize + bytes) / (2 << 20) * (2 << 20);
        if end > start {
            // SAFETY: inside the allocation; the advice only picks the page size.
            unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
        }
    }
    buf.resize(len, Vec4::ONE);
    buf
}

/// Random lines of a `bytes` buffer read through a software prefetch `ahead` lines before
/// each load (`hint`: 0 for `prefetcht0`, 1 for `prefetcht1`, 2 for `prefetcht2`, 3 for
/// `prefetchnta`): the most lines a second one core fetches when the addresses are known
/// early, as the pipelined kernel's are.
fn prefetched(bytes: usize, ahead: usize, hint: usize, buddy: bool) {
    let lines = bytes / 64;
    let buf = huge_colors(lines * 4);
    let mut rng = Rng(9);
    let n = 1 << 22;
    let idx: Vec<u32> = (0..n)
        .map(|_| (rng.next() % lines as u64) as u32 * 4)
        .collect();
    let mut times = Vec::new();
    for _ in 0..5 {
        let t = cpu_time();
        let mut acc = Vec4::ZERO;
        for k in 0..n {
            #[cfg(target_arch = "x86_64")]
            if let Some(&a) = idx.get(k + ahead) {
                use core::arch::x86_64::*;
                let p = buf.as_ptr().wrapping_add(a as usize).cast::<i8>();
                // SAFETY: prefetches never fault.
                unsafe {
                    match hint {
                        0 => _mm_prefetch::<_MM_HINT_T0>(p),
                        1 => _mm_prefetch::<_MM_HINT_T1>(p),
                        2 => _mm_prefetch::<_MM_HINT_T2>(p),
                        _ => _mm_prefetch::<_MM_HINT_NTA>(p),
                    }
                }
            }
            acc += buf[idx[k] as usize];
            if buddy {
                // The other line of its 128-byte pair, never prefetched.
                acc += buf[(idx[k] ^ 4) as usize];
            }
        }
        black_box(acc);
        times.push((cpu_time() - t) * 1e9 / n as f64);
    }
    println!("AnonHugePages {}", anon_huge_pages());
    println!(
        "prefetched: {} MiB, {ahead} lines ahead, hint {hint}, buddy line read too: {buddy}: \
         {:.2} ns a line",
        bytes >> 20,
        median(times)
    );
}

/// The memory floor of `qs`: each query's distinct cache lines (from
/// [`CpuSampler::read_offsets`]) loaded in stream order from a buffer laid out as the lattice
/// (same size, same offsets, huge pages advised), every line prefetched into L2 a number of
/// queries before it is loaded (each of [`FLOOR_AHEAD`]; the fastest is the floor), and
/// nothing computed but a sum. What the pipelined kernel would take if its arithmetic cost
/// nothing; alternated, round by round, with the kernels on the same queries. With `Trilinear`, linear runs on the same queries too: the ratio of
/// their floors bounds the ratio of their times for any kernel that reads these lines.
fn floor(sampler: &mut CpuSampler, filter: Filter, qs: &[Query], out: &mut [Vec4], reps: usize) {
    let filters: &[Filter] = if filter == Filter::Trilinear {
        &[Filter::Trilinear, Filter::Linear]
    } else {
        &[filter]
    };
    let buf = huge_colors((sampler.lattice_bytes() as usize).div_ceil(size_of::<Vec4>()));
    // Per filter: the first color of each distinct line, query by query, and where each
    // query's lines end.
    let traces: Vec<(Vec<u32>, Vec<usize>)> = filters
        .iter()
        .map(|&f| {
            let (mut lines, mut ends, mut pages) = (Vec::new(), Vec::new(), 0);
            for q in qs {
                let off = sampler.read_offsets(f, q).expect("valid query");
                let distinct = |shift: u32| {
                    let mut v: Vec<u64> = off.iter().map(|o| o >> shift).collect();
                    v.sort_unstable();
                    v.dedup();
                    v
                };
                lines.extend(distinct(6).iter().map(|&l| (l * 4) as u32));
                pages += distinct(12).len();
                ends.push(lines.len());
            }
            println!(
                "{f:?}: {:.3} distinct lines and {:.3} distinct 4 KiB pages a query",
                lines.len() as f64 / qs.len() as f64,
                pages as f64 / qs.len() as f64
            );
            (lines, ends)
        })
        .collect();
    let replay = |(lines, ends): &(Vec<u32>, Vec<usize>), ahead: usize| -> f64 {
        let t = cpu_time();
        // Four sums, so that the adds are no chain to wait on.
        let mut acc = [Vec4::ZERO; 4];
        let mut start = 0;
        for n in 0..ends.len() {
            #[cfg(target_arch = "x86_64")]
            if n + ahead < ends.len() {
                use core::arch::x86_64::*;
                for &l in &lines[ends[n + ahead - 1]..ends[n + ahead]] {
                    let p = buf.as_ptr().wrapping_add(l as usize).cast::<i8>();
                    // SAFETY: prefetches never fault.
                    unsafe { _mm_prefetch::<_MM_HINT_T1>(p) };
                }
            }
            for (k, &l) in lines[start..ends[n]].iter().enumerate() {
                acc[k & 3] += buf[l as usize];
            }
            start = ends[n];
        }
        black_box(acc);
        (cpu_time() - t) * 1e9 / ends.len() as f64
    };
    let mut kernel = |k: Kernel, f: Filter, out: &mut [Vec4]| {
        sampler.set_kernel(k);
        let t = cpu_time();
        sampler.sample(f, qs, out).expect("valid batch");
        black_box(&mut *out);
        (cpu_time() - t) * 1e9 / qs.len() as f64
    };
    // Per filter: pipelined, grouped, then a replay for each distance.
    const RUNS: usize = 2 + FLOOR_AHEAD.len();
    let mut times = vec![[const { Vec::new() }; RUNS]; filters.len()];
    for _ in 0..reps {
        for (n, &f) in filters.iter().enumerate() {
            times[n][0].push(kernel(Kernel::Pipelined, f, out));
            times[n][1].push(kernel(Kernel::Grouped, f, out));
            for (k, &ahead) in FLOOR_AHEAD.iter().enumerate() {
                times[n][2 + k].push(replay(&traces[n], ahead));
            }
        }
    }
    let m: Vec<[f64; 3]> = times
        .into_iter()
        .zip(filters)
        .map(|(t, f)| {
            let t = t.map(median);
            println!(
                "{f:?}: replays {:.2?} ns a query, prefetched {FLOOR_AHEAD:?} queries ahead",
                &t[2..]
            );
            let best = t[2..].iter().copied().fold(f64::INFINITY, f64::min);
            [best, t[0], t[1]]
        })
        .collect();
    for (n, f) in filters.iter().enumerate() {
        let [fl, p, g] = m[n];
        println!(
            "{f:?}: memory floor {fl:.2} ns, pipelined {p:.2} ns ({:.2}x the floor), grouped \
             {g:.2} ns a query; a 3x speed-up needs {:.2} ns, {:.2}x the floor (medians of \
             {reps})",
            p / fl,
            g / 3.0,
            g / 3.0 / fl
        );
    }
    if filters.len() == 2 {
        println!(
            "trilinear over linear: floors {:.2}, pipelined {:.2}, grouped {:.2}",
            m[0][0] / m[1][0],
            m[0][1] / m[1][1],
            m[0][2] / m[1][2]
        );
    }
}

/// How many queries ahead the floor's replays prefetch: the pipelined kernel's 48 (6 blocks
/// of 8), and shorter and longer distances.
const FLOOR_AHEAD: [usize; 4] = [8, 24, 48, 128];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |n: usize, d: usize| args.get(n).map_or(d, |s| s.parse().expect("a number"));
    if args.first().map(String::as_str) == Some("chase") {
        return chase(arg(1, 256 << 20), arg(2, 1));
    }
    if args.first().map(String::as_str) == Some("prefetched") {
        return prefetched(arg(1, 256 << 20), arg(2, 32), arg(3, 0), arg(4, 0) == 1);
    }
    let (filter, lod0) = match args.first().map(String::as_str) {
        Some("nearest") => (Filter::Nearest, true),
        Some("linear0") => (Filter::Linear, true),
        Some("linear") => (Filter::Linear, false),
        Some("trilinear") => (Filter::Trilinear, false),
        _ => panic!("FILTER: nearest, linear0, linear or trilinear"),
    };
    let kernel = match args.get(1).map(String::as_str) {
        Some("grouped") => Some(Kernel::Grouped),
        Some("pipelined") => Some(Kernel::Pipelined),
        Some("sorted") => Some(Kernel::Sorted),
        Some("none") => None,
        Some("paired" | "all" | "trilin" | "threads" | "floor") => Some(Kernel::Grouped),
        _ => panic!(
            "KERNEL: grouped, pipelined, sorted, paired, all, trilin, threads, floor or none"
        ),
    };
    let coherent = match args.get(5).map(String::as_str) {
        None | Some("ptex") => false,
        Some("coherent") => true,
        _ => panic!("STREAM: ptex or coherent"),
    };
    let faces = arg(2, 20_000);
    let queries = arg(3, 1 << 20);
    let reps = arg(4, 5);
    // A grid of n x n quads has 2 n^2 faces: the smallest grid with at least `faces`.
    let n = ((faces as f64 / 2.0).sqrt().ceil() as u32).max(1);
    let Shape { positions, faces } = shapes::grid(n);
    let topo = Topology::from_triangles(&faces, (n + 1) * (n + 1)).expect("valid grid");
    let res = vec![Resolution::new(R).expect("power of two"); faces.len()];
    let mut rng = Rng(1);
    let colors = MeshColors::from_fn(topo, &res, &positions, |s| {
        let p = s.position.as_vec3();
        let noise = (rng.next() >> 40) as f32 / (1u64 << 24) as f32;
        Vec4::new(p.x.sin(), p.y.cos(), noise, 1.0)
    })
    .expect("finite colors");
    let faces = colors.topology().face_count();
    let req = Requirements {
        filters: FilterSet::ALL,
        mips: true,
        max_resolution: Resolution::new(R).expect("power of two"),
        faces,
        values: Requirements::LDR,
    };
    let mut sampler = CpuSampler::from_colors(&colors, Levels::for_requirements(&req), Mode::Exact)
        .expect("fits");
    drop(colors);
    sampler.set_parallel(false);
    println!(
        "huge pages advised: {}, AnonHugePages {}",
        sampler.huge_pages(),
        anon_huge_pages()
    );
    let lod_max = if lod0 { 0.0 } else { R.trailing_zeros() as f32 };
    let mut qs = ptex_queries(faces, queries, lod_max);
    if coherent {
        qs.sort_by_key(|q| q.face);
    }
    let stream = if coherent { "coherent" } else { "ptex" };
    let mut out = vec![Vec4::ZERO; qs.len()];
    let Some(kernel) = kernel else {
        println!("{faces} faces, {queries} queries: built, nothing filtered");
        return;
    };
    if args.get(1).map(String::as_str) == Some("floor") {
        return floor(&mut sampler, filter, &qs, &mut out, reps);
    }
    if args.get(1).map(String::as_str) == Some("threads") {
        // Each kernel on one thread and on a pool of two, alternated: wall-clock speed-up,
        // and the cores the pool ran on (process CPU time over wall time).
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a pool");
        for kernel in [Kernel::Pipelined, Kernel::Sorted] {
            sampler.set_kernel(kernel);
            let (mut one, mut two, mut cores) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..reps {
                for parallel in [false, true] {
                    sampler.set_parallel(parallel);
                    let (t, c) = (Instant::now(), process_cpu_time());
                    pool.install(|| sampler.sample(filter, &qs, &mut out).expect("valid batch"));
                    black_box(&mut out);
                    let (wall, cpu) = (t.elapsed().as_secs_f64(), process_cpu_time() - c);
                    if parallel {
                        two.push(wall * 1e9 / qs.len() as f64);
                        cores.push(cpu / wall);
                    } else {
                        one.push(wall * 1e9 / qs.len() as f64);
                    }
                }
            }
            let (a, b) = (median(one), median(two));
            println!(
                "{faces} faces, {queries} queries ({stream}), {filter:?} {}: one thread {a:.2} \
                 ns, two {b:.2} ns a query (wall clock), speed-up {:.2}x, the pool on {:.2} \
                 cores (medians of {reps})",
                kernel.name(),
                a / b,
                median(cores)
            );
        }
        return;
    }
    if let Some(mode @ ("all" | "trilin")) = args.get(1).map(String::as_str) {
        // Rounds of batches alternated: `all`, one batch of each kernel (ratios to grouped);
        // `trilin`, trilinear then linear with each kernel (ratios trilinear over linear).
        let kernels = [Kernel::Grouped, Kernel::Pipelined, Kernel::Sorted];
        let runs: Vec<(Kernel, Filter)> = if mode == "all" {
            kernels.iter().map(|&k| (k, filter)).collect()
        } else {
            kernels
                .iter()
                .flat_map(|&k| [(k, Filter::Trilinear), (k, Filter::Linear)])
                .collect()
        };
        assert!(
            mode == "all" || !lod0,
            "trilin: FILTER linear or trilinear (random lods)"
        );
        let qs = &qs;
        let mut times = vec![Vec::new(); runs.len()];
        let mut ratios = vec![Vec::new(); runs.len()];
        let mut to_pipelined = vec![Vec::new(); runs.len()];
        for _ in 0..reps {
            let t: Vec<f64> = runs
                .iter()
                .map(|&(k, f)| {
                    sampler.set_kernel(k);
                    let t = cpu_time();
                    sampler.sample(f, qs, &mut out).expect("valid batch");
                    black_box(&mut out);
                    (cpu_time() - t) * 1e9 / qs.len() as f64
                })
                .collect();
            for (n, &x) in t.iter().enumerate() {
                times[n].push(x);
                // `all`: grouped over this one (speed-up); `trilin`: trilinear over linear.
                ratios[n].push(if mode == "all" {
                    t[0] / x
                } else {
                    x / t[n | 1]
                });
                to_pipelined[n].push(x / t[1]);
            }
        }
        println!(
            "{faces} faces ({} MiB), {queries} queries ({stream}), thread CPU time, medians of \
             {reps} rounds:",
            sampler.lattice_bytes() >> 20
        );
        for (n, &(k, f)) in runs.iter().enumerate() {
            if mode == "all" {
                println!(
                    "  {f:?} {:9}: {:7.2} ns a query, speed-up over grouped {:.2}x, time over \
                     pipelined {:.3}",
                    k.name(),
                    median(times[n].clone()),
                    median(ratios[n].clone()),
                    median(to_pipelined[n].clone())
                );
            } else if f == Filter::Trilinear {
                println!(
                    "  {:9}: trilinear {:7.2} ns, linear {:7.2} ns a query, ratio {:.2}",
                    k.name(),
                    median(times[n].clone()),
                    median(times[n + 1].clone()),
                    median(ratios[n].clone())
                );
            }
        }
        return;
    }
    if args.get(1).map(String::as_str) == Some("paired") {
        // Grouped and pipelined batches alternated, the median of the per-round ratios.
        let (mut g, mut p, mut r) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..reps {
            let mut one = |k: Kernel| {
                sampler.set_kernel(k);
                let t = cpu_time();
                sampler.sample(filter, &qs, &mut out).expect("valid batch");
                black_box(&mut out);
                (cpu_time() - t) * 1e9 / qs.len() as f64
            };
            let (a, b) = (one(Kernel::Grouped), one(Kernel::Pipelined));
            g.push(a);
            p.push(b);
            r.push(a / b);
        }
        println!(
            "{faces} faces ({} MiB), {queries} queries, {filter:?}: grouped {:.2} ns, pipelined \
             {:.2} ns a query, speed-up {:.2}x (paired, median of {reps})",
            sampler.lattice_bytes() >> 20,
            median(g),
            median(p),
            median(r)
        );
        return;
    }
    sampler.set_kernel(kernel);
    let times: Vec<f64> = (0..reps)
        .map(|_| {
            let t = cpu_time();
            sampler.sample(filter, &qs, &mut out).expect("valid batch");
            black_box(&mut out);
            (cpu_time() - t) * 1e9 / qs.len() as f64
        })
        .collect();
    println!(
        "{faces} faces ({} MiB), {queries} queries ({stream}), {filter:?} {}: {:.2} ns a query \
         (thread CPU time, median of {reps})",
        sampler.lattice_bytes() >> 20,
        kernel.name(),
        median(times)
    );
}
