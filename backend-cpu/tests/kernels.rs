//! Every [`Kernel`] of [`CpuSampler`]'s exact path against `meshcolors::filter::sample`, bit
//! for bit, on adversarial queries, for every filter, batch length and thread count.

mod common;

use common::Rng;

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::{Filter, MeshColors, MipChain, Query, Resolution, Sampler, Topology, filter};
use meshcolors_cpu::{CpuSampler, Kernel, Levels, Mode};

const KERNELS: [Kernel; 3] = [Kernel::Grouped, Kernel::Pipelined, Kernel::Sorted];

/// A strip of `n` quads (2n triangles) with resolutions drawn from `res`, signed HDR colors.
fn strip(n: u32, res: &[u32], seed: u64) -> MeshColors {
    let faces: Vec<[u32; 3]> = (0..n)
        .flat_map(|x| {
            let (a, b, c, d) = (x, x + 1, n + 1 + x, n + 2 + x);
            [[a, b, c], [c, b, d]]
        })
        .collect();
    let topo = Topology::from_triangles(&faces, 2 * (n + 1)).unwrap();
    let mut rng = Rng(seed);
    let resolutions: Vec<Resolution> = (0..topo.face_count())
        .map(|_| Resolution::new(res[rng.below(res.len() as u32) as usize]).unwrap())
        .collect();
    let positions: Vec<Vec3> = (0..2 * (n + 1))
        .map(|i| Vec3::new((i % (n + 1)) as f32, (i / (n + 1)) as f32, 0.0))
        .collect();
    MeshColors::from_fn(topo, &resolutions, &positions, |_| {
        Vec4::new(
            rng.unit() * 200.0 - 100.0,
            -rng.unit(),
            rng.unit() * 1e-30,
            if rng.below(4) == 0 { -0.0 } else { rng.unit() },
        )
    })
    .unwrap()
}

/// `x` moved by `k` ulps (towards +inf for positive `k`, on the bit pattern of `|x|`), kept
/// non-negative.
fn ulps(x: f32, k: i32) -> f32 {
    f32::from_bits((x.to_bits() as i64 + i64::from(k)).clamp(0, 0x7f7f_ffff) as u32)
}

/// Queries where rounding decides: lattice points of every level and one ulp either side of
/// them, points on edges and vertices, huge and tiny (subnormal) weights, weights that do not
/// sum to 1, and lods at and one ulp beside every level and half level, and +-inf.
fn adversarial(faces: u32, n: usize, seed: u64, mips: bool) -> Vec<Query> {
    let mut rng = Rng(seed);
    let mut lods = vec![f32::NEG_INFINITY, f32::INFINITY, -0.0, 0.0, -1e30, 1e30];
    // Every half level up to past the largest R the tests use (1024).
    for h in 0..=24 {
        let x = h as f32 * 0.5;
        lods.extend([x, ulps(x, -1), ulps(x, 1)]);
    }
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let face = rng.below(faces);
        let lod = if !mips {
            // A sampler without mip levels reads the finest level only.
            [f32::NEG_INFINITY, -1.0, -0.0, 0.0][rng.below(4) as usize]
        } else if rng.below(2) == 0 {
            lods[rng.below(lods.len() as u32) as usize]
        } else {
            rng.unit() * 12.0 - 1.0
        };
        let r = 1u32 << rng.below(11);
        let i = rng.below(r + 1);
        let j = rng.below(r + 1 - i);
        let lattice = [
            (r - i - j) as f32 / r as f32,
            i as f32 / r as f32,
            j as f32 / r as f32,
        ];
        let (mut b1, mut b2) = (rng.unit(), rng.unit());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        let scale =
            [1.0, 1e30, f32::MAX, 3.0e38, 1.8446744e19, 1e-40, 1e-45][rng.below(7) as usize];
        let bary = match rng.below(9) {
            0 => lattice,
            1 => lattice.map(|b| ulps(b, rng.below(3) as i32 - 1)),
            2 => [1.0 - b1, b1, 0.0],
            3 => [0.0, b1, ulps(1.0 - b1, rng.below(3) as i32 - 1)],
            4 => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]][rng.below(3) as usize],
            5 => lattice.map(|b| b * scale),
            6 => [1.0 - b1 - b2, b1, b2].map(|b| b * scale),
            7 => [-1e-7, b1, 1.0 - b1 + 1e-7],
            _ => [f32::MAX, f32::MAX * b1, 1e-45],
        };
        let q = Query::new(face, bary, lod);
        // Products of huge weights may overflow: only queries the core accepts.
        if bary.iter().all(|b| b.is_finite()) && bary.iter().any(|&b| b > 0.0) {
            out.push(q);
        }
    }
    out
}

fn bits(c: Vec4) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// Checks every kernel and filter on `qs`, sequential and on pools of 1, 2 and 4 threads.
fn check(chain: &MipChain, s: &mut CpuSampler, qs: &[Query]) {
    for f in Filter::ALL {
        let want: Vec<[u32; 4]> = qs
            .iter()
            .map(|q| bits(filter::sample(chain, f, q).unwrap()))
            .collect();
        for kernel in KERNELS {
            s.set_kernel(kernel);
            assert_eq!(s.kernel(), kernel);
            for threads in [0, 1, 2, 4] {
                s.set_parallel(threads > 0);
                let mut out = vec![Vec4::splat(f32::NAN); qs.len()];
                if threads == 0 {
                    s.sample(f, qs, &mut out).unwrap();
                } else {
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap()
                        .install(|| s.sample(f, qs, &mut out).unwrap());
                }
                for (n, (c, w)) in out.iter().zip(&want).enumerate() {
                    assert_eq!(
                        bits(*c),
                        *w,
                        "{f:?} {kernel:?} threads {threads}: query {n} {:?}",
                        qs[n]
                    );
                }
            }
        }
    }
}

#[test]
fn every_kernel_gives_the_bits_of_filter_sample_on_adversarial_queries() {
    let colors = strip(12, &[1, 2, 4, 8, 32], 11);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let qs = adversarial(faces, 3 * 2048 + 13, 12, true);
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    check(&chain, &mut s, &qs);
}

#[test]
fn every_kernel_gives_the_bits_of_filter_sample_without_mip_levels() {
    let colors = strip(9, &[1, 4, 16, 32], 21);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let qs = adversarial(faces, 4000, 22, false);
    let mut s = CpuSampler::from_colors(&colors, Levels::Finest, Mode::Exact).unwrap();
    check(&chain, &mut s, &qs);
}

#[test]
fn every_batch_length_around_the_block_size_is_filtered_whole() {
    // Blocks of 8, 2 or 6 blocks ahead, groups of 16, sorting from 64 queries: lengths on and
    // beside every boundary, so that the prologue, the tail and an empty batch are all
    // exercised.
    let colors = strip(4, &[2, 8, 32], 31);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let all = adversarial(faces, 80, 32, true);
    assert!(
        faces < 64,
        "batches of 64 and more are sorted with a bucket a face"
    );
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    for len in (0..=34).chain([47, 48, 49, 63, 64, 65, 79, 80]) {
        check(&chain, &mut s, &all[..len]);
    }
}

#[test]
fn huge_pages_keep_every_result() {
    let colors = strip(6, &[8, 32], 41);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let qs = adversarial(faces, 1000, 42, true);
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    let bytes = s.lattice_bytes();
    for on in [false, true, false] {
        let taken = s.set_huge_pages(on).unwrap();
        // Advice against huge pages is never reported as huge pages.
        assert!(on || !taken);
        assert_eq!(s.huge_pages(), taken);
        assert_eq!(s.lattice_bytes(), bytes);
        check(&chain, &mut s, &qs);
    }
}

#[test]
fn every_kernel_gives_the_bits_of_filter_sample_at_high_resolution() {
    // Faces up to R = 1024: offsets, rows and level starts far past those of the small
    // meshes (the kernels' integer arithmetic is 32-bit), beside faces of R = 1 and 8.
    let colors = strip(2, &[1024, 8, 1], 51);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let qs = adversarial(faces, 2 * 2048 + 5, 52, true);
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    check(&chain, &mut s, &qs);
}

#[test]
fn batches_at_any_alignment_are_filtered_whole() {
    // Queries and colors that start 1 to 3 elements into their allocations: the vector
    // kernels gather and store at any address.
    let colors = strip(4, &[2, 8, 32], 61);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let all = adversarial(faces, 300, 62, true);
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    for f in Filter::ALL {
        for kernel in KERNELS {
            s.set_kernel(kernel);
            for (q0, o0) in [(1, 0), (0, 1), (3, 2), (2, 3)] {
                let qs = &all[q0..];
                let mut out = vec![Vec4::splat(f32::NAN); o0 + qs.len() + 1];
                s.sample(f, qs, &mut out[o0..o0 + qs.len()]).unwrap();
                for (n, q) in qs.iter().enumerate() {
                    let want = bits(filter::sample(&chain, f, q).unwrap());
                    assert_eq!(bits(out[o0 + n]), want, "{f:?} {kernel:?} query {n} {q:?}");
                }
                // Nothing written outside the output.
                assert!(
                    out[..o0]
                        .iter()
                        .chain(&out[o0 + qs.len()..])
                        .all(|c| c.x.is_nan())
                );
            }
        }
    }
}

#[test]
fn the_sorted_kernel_gives_the_bits_over_many_chunks_and_on_coherent_streams() {
    // Batches of several sort chunks (4096 queries) and around their boundaries, random and
    // already in face order (sorting is then the identity), on more faces than a short batch
    // has queries (several faces a bucket) and fewer.
    let colors = strip(150, &[1, 2, 4, 8], 71);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let random = adversarial(faces, 2 * 4096 + 77, 72, true);
    let mut coherent = random.clone();
    coherent.sort_by_key(|q| q.face);
    // Descending faces: every query moves.
    let mut reversed = coherent.clone();
    reversed.reverse();
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    for qs in [&random, &coherent, &reversed] {
        check(&chain, &mut s, qs);
    }
    for len in [100, 299, 4095, 4096, 4097] {
        assert!(len > 64);
        check(&chain, &mut s, &random[..len]);
    }
    // Every query on one face, and on the last face.
    let one: Vec<Query> = random.iter().map(|q| Query { face: 7, ..*q }).collect();
    check(&chain, &mut s, &one[..5000]);
    let last: Vec<Query> = random
        .iter()
        .map(|q| Query {
            face: faces - 1,
            ..*q
        })
        .collect();
    check(&chain, &mut s, &last[..700]);
}

#[test]
fn every_kernel_reports_the_same_first_error_and_writes_nothing() {
    // Validation comes before any sorting: a bad query is reported by its index in the
    // caller's batch, the first one when there are several, whatever the kernel and threads.
    let colors = strip(8, &[2, 8, 32], 81);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let good = adversarial(faces, 5000, 82, true);
    let bad = [
        Query::new(faces, [1.0, 0.0, 0.0], 0.0),
        Query::new(u32::MAX, [1.0, 0.0, 0.0], 0.0),
        Query::new(0, [1.0, f32::NAN, 0.0], 0.0),
        Query::new(1, [0.0, 0.0, -1.0], 0.0),
        Query::new(2, [f32::INFINITY, 0.0, 0.0], 0.0),
        Query::new(3, [1.0, 0.0, 0.0], f32::NAN),
    ];
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    let mut finest = CpuSampler::from_colors(&colors, Levels::Finest, Mode::Exact).unwrap();
    for (at, b) in [
        (0, 0),
        (63, 1),
        (64, 2),
        (4095, 3),
        (4096, 4),
        (4999, 5),
        (1, 0),
    ] {
        let mut qs = good.clone();
        qs[at] = bad[b];
        let len = if at == 1 { 2 } else { qs.len() };
        // A later bad query too, a sort chunk on where there is room: the first is reported.
        let later = if at + 4097 < len { at + 4097 } else { at + 1 };
        if later < len {
            qs[later] = bad[(b + 1) % bad.len()];
        }
        let qs = &qs[..len];
        for f in Filter::ALL {
            let mut want = None;
            for kernel in KERNELS {
                s.set_kernel(kernel);
                for parallel in [false, true] {
                    s.set_parallel(parallel);
                    let mut out = vec![Vec4::splat(f32::NAN); qs.len()];
                    let e = s.sample(f, qs, &mut out).unwrap_err();
                    assert!(
                        matches!(e, meshcolors::Error::InvalidQuery { index, .. } if index == at),
                        "{f:?} {kernel:?} parallel {parallel}: {e:?} for query {at}"
                    );
                    assert_eq!(*want.get_or_insert_with(|| e.clone()), e);
                    assert!(out.iter().all(|c| c.x.is_nan()), "nothing written");
                }
            }
        }
    }
    // Wrong output lengths, and a coarse level asked of a sampler without mip levels (the
    // lowest such query), the same errors for every kernel.
    let mut coarse = adversarial(faces, 5000, 83, false);
    coarse[4100].lod = 1.5;
    coarse[4200].lod = 3.0;
    for f in [Filter::Linear, Filter::Trilinear] {
        let mut errors = Vec::new();
        for kernel in KERNELS {
            for sampler in [&mut s, &mut finest] {
                sampler.set_kernel(kernel);
                for parallel in [false, true] {
                    sampler.set_parallel(parallel);
                    let mut out = vec![Vec4::ZERO; good.len() - 1];
                    errors.push(sampler.sample(f, &good, &mut out).unwrap_err());
                }
            }
            for parallel in [false, true] {
                finest.set_parallel(parallel);
                let mut out = vec![Vec4::splat(f32::NAN); coarse.len()];
                let e = finest.sample(f, &coarse, &mut out).unwrap_err();
                assert!(
                    matches!(&e, meshcolors::Error::Unsupported(m) if m.starts_with("query 4100:")),
                    "{e:?}"
                );
                assert!(out.iter().all(|c| c.x.is_nan()));
            }
        }
        assert!(errors.iter().all(|e| *e == errors[0]
            && matches!(
                e,
                meshcolors::Error::OutputLength {
                    expected: 5000,
                    actual: 4999
                }
            )));
    }
}

#[test]
fn read_offsets_are_colors_inside_the_lattice_and_bad_queries_are_refused() {
    let colors = strip(6, &[1, 8, 32], 51);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    let colors_bytes = s.lattice_bytes() - 8 * u64::from(faces);
    for filter in Filter::ALL {
        for q in adversarial(faces, 500, 52, true) {
            let off = s.read_offsets(filter, &q).unwrap();
            assert!(
                off.iter().all(|&o| o % 16 == 0 && o < colors_bytes),
                "{filter:?} {q:?}: {off:?} outside {colors_bytes} bytes of colors"
            );
            // A query that reads one level repeats its fine taps.
            if filter != Filter::Trilinear {
                assert_eq!(off[..3], off[3..], "{filter:?} {q:?}");
            }
        }
    }
    for bad in [
        Query::new(faces, [1.0, 0.0, 0.0], 0.0),
        Query::new(0, [f32::NAN, 1.0, 0.0], 0.0),
        Query::new(0, [1.0, 0.0, 0.0], f32::NAN),
    ] {
        assert!(
            matches!(
                s.read_offsets(Filter::Linear, &bad),
                Err(meshcolors::Error::InvalidQuery { .. })
            ),
            "{bad:?}"
        );
    }
}
