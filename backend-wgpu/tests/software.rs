//! The software (exact) path on a real device against `meshcolors::filter::sample`.

mod common;

use common::{Rng, gpu, grid_mesh, random_queries};
use meshcolors::{Color, Error, Filter, Query, Sampler, filter};
use meshcolors_wgpu::{GpuPath, SamplerOptions, WgpuSampler};

const TOL: f32 = 1e-5;

fn max_diff(chain: &meshcolors::MipChain, filter: Filter, qs: &[Query], got: &[Color]) -> f32 {
    qs.iter()
        .zip(got)
        .map(|(q, g)| {
            let want = filter::sample(chain, filter, q).unwrap();
            (want - *g).abs().max_element()
        })
        .fold(0.0, f32::max)
}

#[test]
fn software_path_equals_cpu_on_random_queries_every_filter_mixed_r() {
    let Some(g) = gpu("software_path_equals_cpu_on_random_queries_every_filter_mixed_r") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[1, 2, 4, 8, 16, 32]);
    let mut s = WgpuSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
    let mut rng = Rng(7);
    let qs = random_queries(&mut rng, chain.topology().face_count(), 20_000);
    for f in Filter::ALL {
        let mut out = vec![Color::splat(f32::NAN); qs.len()];
        s.sample(f, &qs, &mut out).unwrap();
        let d = max_diff(&chain, f, &qs, &out);
        let exact = qs
            .iter()
            .zip(&out)
            .filter(|(q, o)| filter::sample(&chain, f, q).unwrap() == **o)
            .count();
        eprintln!(
            "software {}: max |gpu - cpu| = {d:e}, bit-identical {exact}/{}",
            f.name(),
            qs.len()
        );
        assert!(d <= TOL, "{}: max difference {d}", f.name());
    }
}

#[test]
fn vertices_and_lattice_points_are_exact() {
    let Some(g) = gpu("vertices_and_lattice_points_are_exact") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[4, 8, 16]);
    let mut s = WgpuSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
    let mut qs = Vec::new();
    for face in 0..chain.topology().face_count() {
        let r = chain.resolution(face).get();
        for j in 0..=r {
            for i in 0..=r - j {
                let (fi, fj) = (i as f32 / r as f32, j as f32 / r as f32);
                qs.push(Query::new(face, [1.0 - fi - fj, fi, fj], 0.0));
            }
        }
    }
    for f in [Filter::Nearest, Filter::Linear] {
        let mut out = vec![Color::ZERO; qs.len()];
        s.sample(f, &qs, &mut out).unwrap();
        for (q, o) in qs.iter().zip(&out) {
            assert_eq!(filter::sample(&chain, f, q).unwrap(), *o, "{f:?} {q:?}");
        }
    }
}

#[test]
fn batches_larger_than_one_dispatch_are_split() {
    let Some(g) = gpu("batches_larger_than_one_dispatch_are_split") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[8]);
    let mut s = WgpuSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
    // Over 65 535 workgroups of 64: at least two dispatches.
    let n = 65_535 * 64 + 1000;
    let mut rng = Rng(3);
    let mut qs = random_queries(&mut rng, chain.topology().face_count(), 4096);
    let base = qs.clone();
    while qs.len() < n {
        qs.extend_from_slice(&base[..(n - qs.len()).min(base.len())]);
    }
    let mut out = vec![Color::splat(f32::NAN); n];
    s.sample(Filter::Trilinear, &qs, &mut out).unwrap();
    // The tail (second dispatch) must hold real results, equal to the CPU's.
    let tail = &qs[n - 5000..];
    let d = max_diff(&chain, Filter::Trilinear, tail, &out[n - 5000..]);
    assert!(d <= TOL, "tail max difference {d}");
    assert!(out.iter().all(|c| c.is_finite()));
}

#[test]
fn bad_queries_are_typed_errors() {
    let Some(g) = gpu("bad_queries_are_typed_errors") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[4]);
    let faces = chain.topology().face_count();
    let mut s = WgpuSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
    let good = Query::new(0, [0.2, 0.3, 0.5], 0.0);
    let mut out = vec![Color::ZERO; 3];
    let cases = [
        (
            Query::new(faces, [0.2, 0.3, 0.5], 0.0),
            "face id out of range",
        ),
        (
            Query::new(0, [f32::NAN, 0.3, 0.5], 0.0),
            "barycentrics are not finite",
        ),
        (Query::new(0, [0.2, 0.3, 0.5], f32::NAN), "lod is NaN"),
        (
            Query::new(0, [-1.0, 0.0, 0.0], 0.0),
            "barycentrics have no positive weight",
        ),
    ];
    for (bad, reason) in cases {
        let r = s.sample(Filter::Linear, &[good, good, bad], &mut out);
        assert_eq!(r, Err(Error::InvalidQuery { index: 2, reason }));
    }
    assert_eq!(
        s.sample(Filter::Linear, &[good], &mut out),
        Err(Error::OutputLength {
            expected: 1,
            actual: 3
        })
    );
    // The sampler still works after the errors.
    s.sample(Filter::Linear, &[good; 3], &mut out).unwrap();
    let want = filter::sample(&chain, Filter::Linear, &good).unwrap();
    assert!((out[0] - want).abs().max_element() <= TOL);
}

#[test]
fn without_mips_only_the_finest_level_is_uploaded_and_coarser_reads_are_refused() {
    let Some(g) = gpu("without_mips_only_the_finest_level_is_uploaded") else {
        return;
    };
    let ctx = g.as_ref().unwrap();
    let (_, _, chain) = grid_mesh(&[16]);
    let opts = SamplerOptions {
        path: GpuPath::Exact,
        mips: false,
        ..SamplerOptions::default()
    };
    let mut s = WgpuSampler::new(ctx, &chain, opts).unwrap();
    let with = WgpuSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
    let faces = u64::from(chain.topology().face_count());
    // 153 colors per face at R = 16, plus the 16-byte face table entry.
    assert_eq!(s.uploaded_bytes(), faces * (153 * 16 + 16));
    assert_eq!(
        with.uploaded_bytes(),
        faces * ((153 + 45 + 15 + 6 + 3) * 16 + 16)
    );
    assert!(!s.capabilities().mips);
    let q = Query::new(1, [0.1, 0.6, 0.3], -1.0);
    let mut out = [Color::ZERO];
    s.sample(Filter::Trilinear, &[q], &mut out).unwrap();
    let want = filter::sample(&chain, Filter::Trilinear, &q).unwrap();
    assert!((out[0] - want).abs().max_element() <= TOL);
    let far = Query::new(1, [0.1, 0.6, 0.3], 2.0);
    assert!(matches!(
        s.sample(Filter::Linear, &[far], &mut out),
        Err(Error::Unsupported(_))
    ));
}
