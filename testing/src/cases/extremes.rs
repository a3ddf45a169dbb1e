//! The extreme-input cases every GPU sampler runs (`backend-wgpu/tests/extremes.rs`,
//! `backend-vulkan/tests/extremes.rs`), written once: exact ties of the nearest rule, huge and
//! negative weights, infinite lods and colors at `+-MAX_COLOR`, against the CPU `f32` path (the
//! exact path) and the texture-unit model (the hardware path).

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::limits::MAX_COLOR;
use meshcolors::{
    Color, Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat, Topology, filter,
};
use meshcolors_cpu::TextureUnitSampler;
use meshcolors_gpu::{GpuPath, HardwareOptions, SamplerOptions};

use super::backend::SamplerBackend;
use crate::SplitMix64;

/// The exact path's declared tolerance against the CPU `f32` path, relative to the result's
/// magnitude: only fused multiply-adds may differ (a few ulps).
pub const REL_TOL: f32 = 4.0e-7;

/// One triangle at `R = 8` whose sample `(i, j)` has the color `(i, j, 0, 1)`.
pub fn labelled() -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let mc = MeshColors::from_fn(topo, &[Resolution::new(8).unwrap()], &p, |s| {
        Vec4::new(s.bary.y * 8.0, s.bary.z * 8.0, 0.0, 1.0)
    })
    .unwrap();
    MipChain::build(&mc)
}

/// The documented rule on a dyadic point `(x, y) / d` of the `R = 8` lattice: the largest hat
/// weight, ties to the smaller `j`, then the smaller `i`.
pub fn rule(d: i64, x: i64, y: i64) -> (u32, u32) {
    let (i0, j0) = (x / d, y / d);
    let mut best: Option<((i64, i64), i64)> = None;
    for j in (j0 - 1).max(0)..=j0 + 1 {
        for i in (i0 - 1).max(0)..=i0 + 1 {
            if i + j > 8 {
                continue;
            }
            let (dx, dy) = (x - i * d, y - j * d);
            let w = d - dx.abs().max(dy.abs()).max((dx + dy).abs());
            // Visited in (j, i) order, so a later candidate must be strictly larger.
            if best.is_none_or(|b| w > b.1) {
                best = Some(((i, j), w));
            }
        }
    }
    let ((i, j), _) = best.unwrap();
    (i as u32, j as u32)
}

/// Exact ties (every point of a 1/8 grid, weights summing to 1, to 3, and scaled past `2^64`),
/// the reported `[0.3, 0.3, 0.4]`, equal input weights, and huge weights; with the sample
/// the rule picks where it is known.
pub fn tie_queries() -> Vec<(Query, Option<(u32, u32)>)> {
    let d = 8i64;
    let mut v = Vec::new();
    for y in 0..=8 * d {
        for x in 0..=8 * d - y {
            let b = [(64 - x - y) as f32, x as f32, y as f32].map(|w| w / 64.0);
            for s in [1.0f32, 3.0, 2f32.powi(100), 3.0 * 2f32.powi(90)] {
                v.push((Query::new(0, b.map(|w| w * s), 0.0), Some(rule(d, x, y))));
            }
        }
    }
    v.push((Query::new(0, [0.3, 0.3, 0.4], 0.0), Some((2, 3))));
    let mut rng = SplitMix64(8);
    for n in 0..3000 {
        let (a, c) = (rng.unit() * 0.5, rng.unit());
        let b = match n % 3 {
            0 => [a, a, c],
            1 => [a, c, a],
            _ => [c, a, a],
        };
        v.push((Query::new(0, b, 0.0), None));
    }
    for w in [1e38f32, f32::MAX, 1e35, 2f32.powi(64)] {
        v.push((Query::new(0, [w; 3], 0.0), None));
        v.push((Query::new(0, [w, w / 3.0, 0.0], 0.0), None));
        v.push((Query::new(0, [-w, w, w * 0.25], 0.0), None));
    }
    v
}

/// Colors at `+-MAX_COLOR` (and some ordinary ones) on two faces of different resolution.
pub fn extreme_chain() -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
    let m = MAX_COLOR;
    let mut n = 0u32;
    let mc = MeshColors::from_fn(
        topo,
        &[Resolution::new(8).unwrap(), Resolution::new(4).unwrap()],
        &p,
        |_| {
            n += 1;
            match n % 4 {
                0 => Vec4::new(m, -m, m, -m),
                1 => Vec4::new(-m, m, 0.5, m),
                2 => Vec4::new(0.25, 0.5, -m, 1.0),
                _ => Vec4::splat(m),
            }
        },
    )
    .unwrap();
    MipChain::build(&mc)
}

/// Huge, tiny and negative weights at every lod, including `+-inf`.
pub fn extreme_queries() -> Vec<Query> {
    let mut rng = SplitMix64(21);
    let huge = [f32::MAX, 1e38, 1e35, 2f32.powi(64), 1.0];
    let lods = [f32::NEG_INFINITY, f32::INFINITY, 0.0, 0.7, 1.5, 2.25];
    (0..3000)
        .map(|n| {
            let h = huge[n % huge.len()];
            let (u, w) = (rng.unit(), rng.unit());
            let b = match n % 4 {
                0 => [h; 3],
                1 => [h * u, h * w, h * (1.0 - u)],
                2 => [-f32::MAX, u, w],
                _ => [u, w, 1.0 - u],
            };
            Query::new((n % 2) as u32, b, lods[n % lods.len()])
        })
        .collect()
}

/// The bits of a color, for bit-equality checks that tell -0 from 0 and compare NaNs.
pub fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// The exact path: nearest gives the CPU's sample on every query and the documented sample
/// at every exact tie; linear and trilinear stay within [`REL_TOL`] of the CPU on ties, huge
/// weights and colors at the bound.
pub fn exact_path_ties_huge_weights_and_extreme_colors(b: &dyn SamplerBackend) {
    let chain = labelled();
    let cases = tie_queries();
    let qs: Vec<Query> = cases.iter().map(|c| c.0).collect();
    let mut s = b.sampler(&chain, SamplerOptions::default()).unwrap();
    let mut out = vec![Color::splat(f32::NAN); qs.len()];
    s.sample(Filter::Nearest, &qs, &mut out).unwrap();
    let mut documented = 0;
    for ((q, want), o) in cases.iter().zip(&out) {
        assert_eq!(
            bits(*o),
            bits(filter::sample(&chain, Filter::Nearest, q).unwrap()),
            "{q:?}"
        );
        if let Some((i, j)) = *want {
            assert_eq!(*o, Vec4::new(i as f32, j as f32, 0.0, 1.0), "{q:?}");
            documented += 1;
        }
    }
    assert!(documented > 0, "no documented tie was checked");
    eprintln!(
        "nearest: {} queries equal to the CPU, {documented} at exact ties",
        qs.len()
    );
    let ext = extreme_chain();
    let eq = extreme_queries();
    let mut es = b.sampler(&ext, SamplerOptions::default()).unwrap();
    for (chain, s, qs) in [(&chain, &mut s, &qs), (&ext, &mut es, &eq)] {
        for f in Filter::ALL {
            let mut out = vec![Color::splat(f32::NAN); qs.len()];
            s.sample(f, qs, &mut out).unwrap();
            let mut equal = 0;
            for (q, o) in qs.iter().zip(&out) {
                let c = filter::sample(chain, f, q).unwrap();
                assert!(o.is_finite(), "{f:?} {q:?}: {o}");
                let tol = REL_TOL * c.abs().max_element().max(1.0);
                assert!(
                    (*o - c).abs().max_element() <= tol,
                    "{f:?} {q:?}: {o} vs {c}"
                );
                equal += usize::from(bits(*o) == bits(c));
            }
            eprintln!("{}: bit-equal to the CPU {equal}/{}", f.name(), qs.len());
            if f == Filter::Nearest {
                assert_eq!(equal, qs.len());
            }
        }
    }
}

/// The hardware path against the texture-unit model calibrated on the device, for every
/// format the device filters, on huge weights, ties and colors at the bound: finite
/// everywhere, and bit-equal on lavapipe. Returns how many formats were compared.
pub fn hardware_path_huge_weights_and_extreme_colors_match_the_model(
    b: &dyn SamplerBackend,
) -> usize {
    let ties: Vec<Query> = tie_queries().into_iter().map(|c| c.0).collect();
    let mut compared = 0;
    for (chain, qs) in [(labelled(), ties), (extreme_chain(), extreme_queries())] {
        for format in TexelFormat::ALL {
            if let Err(e) = b.check_filterable(format) {
                eprintln!("skipped format {format}: {e}");
                continue;
            }
            let hw = HardwareOptions::default();
            let opts = SamplerOptions {
                path: GpuPath::Hardware(format),
                mips: true,
                hardware: hw,
            };
            let mut gpu_s = b.sampler(&chain, opts).unwrap();
            let config = b.model_config(format, hw);
            let mut model = TextureUnitSampler::new(&chain, config).unwrap();
            for f in Filter::ALL {
                let mut a = vec![Color::ZERO; qs.len()];
                let mut m = vec![Color::ZERO; qs.len()];
                gpu_s.sample(f, &qs, &mut a).unwrap();
                model.sample(f, &qs, &mut m).unwrap();
                let differing = a
                    .iter()
                    .zip(&m)
                    .filter(|(x, y)| bits(**x) != bits(**y))
                    .count();
                assert!(a.iter().all(|c| c.is_finite()), "{format} {f:?}");
                eprintln!(
                    "hardware {format} {}: {differing}/{} differ from the model",
                    f.name(),
                    qs.len()
                );
                if b.is_lavapipe() {
                    assert_eq!(differing, 0, "{format} {f:?}");
                }
            }
            compared += 1;
        }
    }
    compared
}
