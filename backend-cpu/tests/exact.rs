//! `CpuSampler` against the core's reference functions, bit for bit.

mod common;

use common::Rng;

use meshcolors::glam::{DVec4, Vec3, Vec4};
use meshcolors::{
    Error, Filter, FilterSet, MeshColors, MipChain, Query, Resolution, Sampler, Topology, filter,
    validate_batch,
};
use meshcolors_cpu::{CpuSampler, Levels, Mode};

/// An `n x n` grid of quads split into triangles, with resolutions drawn from `res`.
fn grid(n: u32, res: &[u32], seed: u64) -> MeshColors {
    let mut faces = Vec::new();
    let v = |x: u32, y: u32| y * (n + 1) + x;
    for y in 0..n {
        for x in 0..n {
            // Alternate the diagonal, and the winding of every third quad, so that edges are
            // walked in both directions.
            let (a, b, c, d) = (v(x, y), v(x + 1, y), v(x, y + 1), v(x + 1, y + 1));
            if (x + y) % 2 == 0 {
                faces.push([a, b, d]);
                faces.push([a, d, c]);
            } else if (x + 2 * y) % 3 == 0 {
                faces.push([b, a, c]);
                faces.push([b, c, d]);
            } else {
                faces.push([a, b, c]);
                faces.push([c, b, d]);
            }
        }
    }
    let topo = Topology::from_triangles(&faces, (n + 1) * (n + 1)).unwrap();
    let mut rng = Rng(seed);
    let resolutions: Vec<Resolution> = (0..topo.face_count())
        .map(|_| Resolution::new(res[rng.below(res.len() as u32) as usize]).unwrap())
        .collect();
    let positions: Vec<Vec3> = (0..(n + 1) * (n + 1))
        .map(|i| Vec3::new((i % (n + 1)) as f32, (i / (n + 1)) as f32, 0.0))
        .collect();
    MeshColors::from_fn(topo, &resolutions, &positions, |_| {
        // HDR and signed values too: the exact path keeps them.
        Vec4::new(
            rng.unit(),
            rng.unit() * 20.0 - 10.0,
            rng.unit() * 1e-3,
            rng.unit(),
        )
    })
    .unwrap()
}

/// Random queries plus the cases where rounding decides: lattice points at every level,
/// edges, vertices, weights that do not sum to 1, slightly negative weights, the long-edge
/// rounding case, and every kind of lod.
fn queries(faces: u32, n: usize, seed: u64) -> Vec<Query> {
    let mut rng = Rng(seed);
    let lods = [
        f32::NEG_INFINITY,
        -1.0,
        0.0,
        0.5,
        f32::from_bits(0.5f32.to_bits() - 1),
        1.0,
        1.5,
        2.25,
        3.0,
        4.999,
        5.0,
        7.0,
        f32::INFINITY,
    ];
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let face = rng.below(faces);
        let lod = if rng.below(3) == 0 {
            lods[rng.below(lods.len() as u32) as usize]
        } else {
            rng.unit() * 7.0 - 1.0
        };
        let (mut b1, mut b2) = (rng.unit(), rng.unit());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        let bary = match rng.below(10) {
            0 => {
                // A lattice point of some level.
                let r = 1u32 << rng.below(6);
                let i = rng.below(r + 1);
                let j = rng.below(r + 1 - i);
                [
                    (r - i - j) as f32 / r as f32,
                    i as f32 / r as f32,
                    j as f32 / r as f32,
                ]
            }
            1 => [1.0 - b1, b1, 0.0],
            2 => [0.0, b1, 1.0 - b1],
            3 => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]][rng.below(3) as usize],
            4 => {
                // Off by a few ulps.
                let b0 = 1.0 - b1 - b2;
                let ulp = |x: f32, k: i32| f32::from_bits((x.to_bits() as i32 + k).max(0) as u32);
                [ulp(b0, rng.below(7) as i32 - 3), ulp(b1, 2), ulp(b2, -1)]
            }
            5 => [-1e-7, b1, 1.0 - b1 + 1e-7],
            6 => [0.0, 1e-8, 1.0],
            7 => [2.0 * (1.0 - b1 - b2), 2.0 * b1, 2.0 * b2],
            _ => [1.0 - b1 - b2, b1, b2],
        };
        out.push(Query::new(face, bary, lod));
    }
    out
}

fn bits(c: Vec4) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

fn bits64(c: DVec4) -> [u64; 4] {
    c.to_array().map(f64::to_bits)
}

#[test]
fn exact_mode_gives_the_bits_of_filter_sample() {
    let colors = grid(6, &[1, 2, 4, 8, 32], 1);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let qs = queries(faces, 20_000, 2);
    for parallel in [false, true] {
        let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
        s.set_parallel(parallel);
        for f in Filter::ALL {
            let mut out = vec![Vec4::ZERO; qs.len()];
            s.sample(f, &qs, &mut out).unwrap();
            for (q, c) in qs.iter().zip(&out) {
                let r = filter::sample(&chain, f, q).unwrap();
                assert_eq!(bits(*c), bits(r), "{f:?} {q:?}: {c} vs {r}");
            }
        }
    }
}

#[test]
fn gold_mode_gives_the_bits_of_filter_sample_f64() {
    let colors = grid(4, &[1, 4, 8, 32], 3);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let qs = queries(faces, 10_000, 4);
    let mut gold = CpuSampler::new(&chain, Levels::All, Mode::Gold).unwrap();
    let exact = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    for f in Filter::ALL {
        let mut d = vec![DVec4::ZERO; qs.len()];
        gold.sample_f64(f, &qs, &mut d).unwrap();
        let mut d2 = vec![DVec4::ZERO; qs.len()];
        exact.sample_f64(f, &qs, &mut d2).unwrap();
        let mut out = vec![Vec4::ZERO; qs.len()];
        gold.sample(f, &qs, &mut out).unwrap();
        for n in 0..qs.len() {
            let r = filter::sample_f64(&chain, f, &qs[n]).unwrap();
            assert_eq!(bits64(d[n]), bits64(r), "{f:?} {:?}", qs[n]);
            assert_eq!(bits64(d2[n]), bits64(r));
            assert_eq!(bits(out[n]), bits(r.as_vec4()));
        }
    }
}

#[cfg(feature = "parallel")]
#[test]
fn results_are_the_same_bits_for_1_2_and_4_threads() {
    let colors = grid(5, &[2, 8, 32], 5);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    // Not a multiple of the chunk size, so the last chunk is partial.
    let qs = queries(faces, 3 * 2048 * 4 + 777, 6);
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    assert!(s.is_parallel());
    let g = CpuSampler::new(&chain, Levels::All, Mode::Gold).unwrap();
    for f in Filter::ALL {
        let mut results = Vec::new();
        for threads in [1, 2, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = vec![Vec4::ZERO; qs.len()];
            let mut d = vec![DVec4::ZERO; qs.len()];
            pool.install(|| {
                s.sample(f, &qs, &mut out).unwrap();
                g.sample_f64(f, &qs, &mut d).unwrap();
            });
            results.push((
                out.iter().map(|c| bits(*c)).collect::<Vec<_>>(),
                d.iter().map(|c| bits64(*c)).collect::<Vec<_>>(),
            ));
        }
        s.set_parallel(false);
        let mut seq = vec![Vec4::ZERO; qs.len()];
        s.sample(f, &qs, &mut seq).unwrap();
        s.set_parallel(true);
        let seq: Vec<_> = seq.iter().map(|c| bits(*c)).collect();
        assert_eq!(results[0], results[1], "{f:?}: 1 vs 2 threads");
        assert_eq!(results[0], results[2], "{f:?}: 1 vs 4 threads");
        assert_eq!(results[0].0, seq, "{f:?}: pool vs sequential");
    }
}

#[test]
fn without_mips_only_the_finest_level_is_built_and_read() {
    let colors = grid(3, &[1, 2, 8, 32], 7);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let with = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    let mut without = CpuSampler::from_colors(&colors, Levels::Finest, Mode::Exact).unwrap();
    let mut from_chain = CpuSampler::new(&chain, Levels::Finest, Mode::Exact).unwrap();
    assert!(without.lattice_bytes() < with.lattice_bytes());
    assert_eq!(without.lattice_bytes(), from_chain.lattice_bytes());
    assert!(!without.capabilities().mips && with.capabilities().mips);
    // Finest-level queries agree with the reference.
    let mut qs = queries(faces, 5000, 8);
    for q in &mut qs {
        q.lod = if q.lod.is_nan() { 0.0 } else { q.lod.min(0.49) };
    }
    for f in Filter::ALL {
        let qs: Vec<Query> = qs
            .iter()
            .map(|q| Query {
                lod: if f == Filter::Trilinear {
                    q.lod.min(0.0)
                } else {
                    q.lod
                },
                ..*q
            })
            .collect();
        for s in [&mut without, &mut from_chain] {
            for parallel in [false, true] {
                s.set_parallel(parallel);
                let mut out = vec![Vec4::ZERO; qs.len()];
                s.sample(f, &qs, &mut out).unwrap();
                for (q, c) in qs.iter().zip(&out) {
                    assert_eq!(bits(*c), bits(filter::sample(&chain, f, q).unwrap()));
                }
            }
        }
    }
    // A query that needs a coarser level is refused, naming it, before any output is written.
    let mut qs = vec![Query::new(0, [0.2, 0.3, 0.5], 0.0); 10_000];
    let coarse = (0..faces).find(|&f| chain.face_level(f) >= 1).unwrap();
    qs[7000] = Query::new(coarse, [0.2, 0.3, 0.5], 0.7);
    qs[9000] = Query::new(coarse, [0.2, 0.3, 0.5], 3.0);
    for parallel in [false, true] {
        without.set_parallel(parallel);
        let mut out = vec![Vec4::splat(7.0); qs.len()];
        match without.sample(Filter::Linear, &qs, &mut out) {
            Err(Error::Unsupported(m)) => assert!(m.starts_with("query 7000:"), "{m}"),
            r => panic!("expected Unsupported, got {r:?}"),
        }
        assert!(out.iter().all(|c| *c == Vec4::splat(7.0)));
        // Trilinear reads the next level for any lod above 0.
        qs[7000].lod = 0.25;
        assert!(matches!(
            without.sample(Filter::Trilinear, &qs, &mut out),
            Err(Error::Unsupported(_))
        ));
        assert!(
            without
                .sample(Filter::Linear, &qs[..9000], &mut out[..9000])
                .is_ok()
        );
        qs[7000].lod = 0.7;
    }
}

#[test]
fn bad_batches_give_the_errors_validate_batch_gives() {
    let colors = grid(2, &[4, 8], 9);
    let chain = MipChain::build(&colors);
    let faces = chain.topology().face_count();
    let mut s = CpuSampler::new(&chain, Levels::All, Mode::Exact).unwrap();
    let good = Query::new(0, [0.3, 0.3, 0.4], 0.5);
    let bad = [
        Query::new(faces, [0.3, 0.3, 0.4], 0.0),
        Query::new(0, [f32::NAN, 0.3, 0.4], 0.0),
        Query::new(0, [f32::INFINITY, 0.3, 0.4], 0.0),
        Query::new(0, [-1.0, -0.0, 0.0], 0.0),
        Query::new(0, [0.3, 0.3, 0.4], f32::NAN),
    ];
    for b in bad {
        let mut qs = vec![good; 20_000];
        qs[12_345] = b;
        qs[19_999] = b;
        let out0 = vec![Vec4::ONE; qs.len()];
        let expected = validate_batch(
            chain.topology(),
            s.capabilities(),
            Filter::Linear,
            &qs,
            &out0,
        )
        .unwrap_err();
        assert!(matches!(
            expected,
            Error::InvalidQuery { index: 12_345, .. }
        ));
        for parallel in [false, true] {
            s.set_parallel(parallel);
            let mut out = out0.clone();
            assert_eq!(
                s.sample(Filter::Linear, &qs, &mut out),
                Err(expected.clone())
            );
            assert_eq!(out, out0, "nothing written on error");
            let mut d = vec![DVec4::ZERO; qs.len()];
            assert_eq!(
                s.sample_f64(Filter::Linear, &qs, &mut d),
                Err(expected.clone())
            );
        }
    }
    for parallel in [false, true] {
        s.set_parallel(parallel);
        let mut out = vec![Vec4::ZERO; 3];
        assert_eq!(
            s.sample(Filter::Nearest, &[good; 4], &mut out),
            Err(Error::OutputLength {
                expected: 4,
                actual: 3
            })
        );
        let mut d = vec![DVec4::ZERO; 5];
        assert_eq!(
            s.sample_f64(Filter::Nearest, &[good; 4], &mut d),
            Err(Error::OutputLength {
                expected: 4,
                actual: 5
            })
        );
        assert_eq!(s.sample(Filter::Linear, &[], &mut []), Ok(()));
    }
}

#[test]
fn capabilities_and_info_are_reported_honestly() {
    let colors = grid(1, &[8], 10);
    let s = CpuSampler::from_colors(&colors, Levels::Finest, Mode::Gold).unwrap();
    let c = s.capabilities();
    assert_eq!(c.filters, FilterSet::ALL);
    assert!(c.formats.is_empty());
    assert!(c.hdr);
    assert!(!c.mips);
    assert_eq!(c.max_resolution, Resolution::MAX);
    assert_eq!(c.precision, None);
    assert_eq!(c.max_texture_dimension, None);
    let info = s.info();
    assert_eq!(info.backend, "cpu");
    assert_eq!(info.path, meshcolors::Path::Exact);
    assert_eq!(info.format, None);
    assert!(info.detail.contains("gold-f64"), "{}", info.detail);
    // 2 faces at R = 8, finest level only: 45 colors each.
    assert_eq!(s.lattice_bytes(), 2 * 45 * 16 + 2 * 8);
    let m = CpuSampler::from_colors(&colors, Levels::All, Mode::Exact).unwrap();
    assert!(m.capabilities().mips);
    assert_eq!(m.lattice_bytes(), 2 * (3 + 6 + 15 + 45) * 16 + 2 * 8);
    assert_eq!(m.mode(), Mode::Exact);
}
