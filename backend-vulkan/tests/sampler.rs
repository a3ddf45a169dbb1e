//! The exact path against the CPU model (`meshcolors::filter::sample`, what the CPU backend
//! computes) on a real device, under the validation layer.

mod common;
#[path = "common/scene.rs"]
mod scene;

use common::with_context;
use meshcolors::{Color, Error, Filter, MipChain, Query, Sampler, filter};
use meshcolors_vulkan::{GpuPath, SamplerOptions, VulkanSampler};
use scene::{Rng, colored_sphere};

/// Declared tolerance of the exact path against the `f32` CPU model: the shader runs the same
/// operations in the same order, so only fused multiply-adds may differ (a few ulps of values
/// in `[0, 1]`).
const TOL_F32: f32 = 4.0e-7;

fn queries(chain: &MipChain, n: usize, seed: u64) -> Vec<Query> {
    let faces = chain.topology().face_count();
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|k| {
            let face = (rng.next_u64() % u64::from(faces)) as u32;
            let (a, b) = (rng.f32(), rng.f32());
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            let mut bary = [1.0 - a - b, a, b];
            match k % 8 {
                // On an edge, a vertex, a lattice point.
                0 => bary = [1.0 - a, a, 0.0],
                1 => bary = [0.0, 1.0, 0.0],
                2 => bary = [0.5, 0.25, 0.25],
                // Weights that do not sum to 1, and a slightly negative one.
                3 => bary = bary.map(|x| x * 1.37),
                4 => bary = [bary[0] + 1e-6, bary[1], -1e-7],
                _ => {}
            }
            let lod = match k % 11 {
                0 => f32::INFINITY,
                1 => f32::NEG_INFINITY,
                _ => rng.f32() * 8.0 - 1.5,
            };
            Query::new(face, bary, lod)
        })
        .collect()
}

#[test]
fn exact_path_matches_the_cpu_model() {
    with_context("exact_path_matches_the_cpu_model", |ctx| {
        let (_, _, mc) = colored_sphere(1, &[1, 2, 4, 8, 16, 32]).unwrap();
        let chain = MipChain::build(&mc);
        let mut s = VulkanSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
        let info = s.info();
        assert_eq!(info.backend, "vulkan");
        assert!(s.capabilities().precision.is_none());
        assert_eq!(
            &VulkanSampler::capabilities_for(ctx, SamplerOptions::default()).unwrap(),
            s.capabilities()
        );
        let qs = queries(&chain, 20_000, 7);
        for f in Filter::ALL {
            let mut out = vec![Color::ZERO; qs.len()];
            s.sample(f, &qs, &mut out).unwrap();
            let mut max32 = 0.0f32;
            let mut max64 = 0.0f64;
            let mut equal = 0usize;
            let mut over = 0usize;
            for (q, o) in qs.iter().zip(&out) {
                let c = filter::sample(&chain, f, q).unwrap();
                let g = filter::sample_f64(&chain, f, q).unwrap();
                let d = (*o - c).abs().max_element();
                max32 = max32.max(d);
                max64 = max64.max((o.as_dvec4() - g).abs().max_element());
                equal +=
                    usize::from(o.to_array().map(f32::to_bits) == c.to_array().map(f32::to_bits));
                over += usize::from(d > TOL_F32);
            }
            eprintln!(
                "{}: vs CPU f32 max {max32:e}, bit-equal {equal}/{}, over {TOL_F32:e}: {over}; vs f64 max {max64:e}",
                f.name(),
                qs.len()
            );
            assert_eq!(over, 0, "{}", f.name());
            // Nearest picks a sample: no arithmetic, so exactly the CPU's sample.
            if f == Filter::Nearest {
                assert_eq!(equal, qs.len());
            }
        }
    });
}

#[test]
fn without_mips_coarser_reads_are_refused() {
    with_context("without_mips_coarser_reads_are_refused", |ctx| {
        let (_, _, mc) = colored_sphere(0, &[8]).unwrap();
        let chain = MipChain::build(&mc);
        let opts = SamplerOptions {
            path: GpuPath::Exact,
            mips: false,
            ..SamplerOptions::default()
        };
        let mut s = VulkanSampler::new(ctx, &chain, opts).unwrap();
        assert!(!s.capabilities().mips);
        let full = VulkanSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
        assert!(s.uploaded_bytes() < full.uploaded_bytes());
        drop(full);
        let fine = [Query::new(3, [0.2, 0.3, 0.5], 0.0)];
        let mut out = [Color::ZERO];
        s.sample(Filter::Linear, &fine, &mut out).unwrap();
        let want = filter::sample(&chain, Filter::Linear, &fine[0]).unwrap();
        assert!((out[0] - want).abs().max_element() <= TOL_F32);
        let coarse = [fine[0], Query::new(3, [0.2, 0.3, 0.5], 2.0)];
        let mut out = [Color::ZERO; 2];
        let e = s.sample(Filter::Trilinear, &coarse, &mut out).unwrap_err();
        assert!(
            matches!(e, Error::Unsupported(ref m) if m.contains("query 1")),
            "{e}"
        );
    });
}

#[test]
fn bad_batches_are_typed_errors() {
    with_context("bad_batches_are_typed_errors", |ctx| {
        let (_, _, mc) = colored_sphere(0, &[4]).unwrap();
        let chain = MipChain::build(&mc);
        let mut s = VulkanSampler::new(ctx, &chain, SamplerOptions::default()).unwrap();
        let ok = Query::new(0, [1.0, 0.0, 0.0], 0.0);
        let mut out = vec![Color::ZERO; 2];
        let e = s.sample(Filter::Linear, &[ok], &mut out).unwrap_err();
        assert_eq!(
            e,
            Error::OutputLength {
                expected: 1,
                actual: 2
            }
        );
        let bad = [ok, Query::new(20, [1.0, 0.0, 0.0], 0.0)];
        let e = s.sample(Filter::Linear, &bad, &mut out).unwrap_err();
        assert!(matches!(e, Error::InvalidQuery { index: 1, .. }), "{e}");
        let nan = [ok, Query::new(0, [f32::NAN, 0.0, 0.0], 0.0)];
        let e = s.sample(Filter::Linear, &nan, &mut out).unwrap_err();
        assert!(matches!(e, Error::InvalidQuery { index: 1, .. }), "{e}");
        // An empty batch is fine.
        s.sample(Filter::Nearest, &[], &mut []).unwrap();
    });
}
