//! Hardware anisotropic filtering in the texture-unit model (`texture_unit::anisotropic`):
//! one probe is the trilinear path bit for bit, the seed's proposed change differs from plain
//! hardware only where a probe leaves the face and keeps what plain hardware breaks there,
//! and, on grazing-angle planes, the error of both against the exact anisotropic path
//! (`meshcolors::anisotropic`), near face edges and overall.

mod common;

use common::Rng;
use meshcolors::anisotropic::{self, AnisotropicOptions, FootprintQuery};
use meshcolors::glam::{DVec3, Vec3, Vec4};
use meshcolors::shapes;
use meshcolors::{
    Error, Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat, Topology, filter,
};
use meshcolors_cpu::texture_unit::anisotropic::{HardwareAnisotropy, ProbePlacement};
use meshcolors_cpu::{Camera, TextureUnitConfig, TextureUnitSampler, TrilinearMode, raster};

fn bits(c: Vec4) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// A flat grid of `n x n` quads of side `size / n`, every face at resolution `r`, colored by
/// `color(position)`.
fn square_grid(
    n: u32,
    size: f32,
    r: u32,
    color: impl FnMut(DVec3) -> Vec4,
) -> (MipChain, Vec<Vec3>, Vec<[u32; 3]>) {
    let shape = shapes::grid(n);
    let positions: Vec<Vec3> = shape
        .positions
        .iter()
        .map(|p| *p * (size / n as f32))
        .collect();
    build(positions, shape.faces, r, color)
}

/// A flat grid of equilateral triangles, `n` rows of `2 n` triangles, side `size / n`.
fn equilateral_grid(
    n: u32,
    size: f32,
    r: u32,
    color: impl FnMut(DVec3) -> Vec4,
) -> (MipChain, Vec<Vec3>, Vec<[u32; 3]>) {
    let side = size / n as f32;
    let h = side * 3f32.sqrt() / 2.0;
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            let shift = if y % 2 == 1 { 0.5 } else { 0.0 };
            positions.push(Vec3::new((x as f32 + shift) * side, y as f32 * h, 0.0));
        }
    }
    let v = |x: u32, y: u32| y * (n + 1) + x;
    let mut faces = Vec::new();
    for y in 0..n {
        for x in 0..n {
            if y % 2 == 0 {
                faces.push([v(x, y), v(x + 1, y), v(x, y + 1)]);
                if x + 1 < n {
                    faces.push([v(x + 1, y), v(x + 1, y + 1), v(x, y + 1)]);
                }
            } else {
                faces.push([v(x, y), v(x + 1, y + 1), v(x, y + 1)]);
                faces.push([v(x, y), v(x + 1, y), v(x + 1, y + 1)]);
            }
        }
    }
    build(positions, faces, r, color)
}

fn build(
    positions: Vec<Vec3>,
    faces: Vec<[u32; 3]>,
    r: u32,
    mut color: impl FnMut(DVec3) -> Vec4,
) -> (MipChain, Vec<Vec3>, Vec<[u32; 3]>) {
    let topo = Topology::from_triangles(&faces, positions.len() as u32).unwrap();
    let rs = vec![Resolution::new(r).unwrap(); faces.len()];
    let colors = MeshColors::from_fn(topo, &rs, &positions, |site| color(site.position)).unwrap();
    (MipChain::build(&colors), positions, faces)
}

/// A smooth pattern with detail a few lattice spacings wide at `R = 16` per unit face.
fn pattern(p: DVec3) -> Vec4 {
    let w = |fx: f64, fy: f64, phase: f64| {
        (0.5 + 0.4 * (std::f64::consts::TAU * (fx * p.x + fy * p.y) + phase).sin()) as f32
    };
    Vec4::new(w(1.3, 0.45, 0.0), w(0.35, 1.1, 1.0), w(0.9, -0.8, 2.0), 1.0)
}

fn unit(config: TextureUnitConfig, chain: &MipChain) -> TextureUnitSampler {
    TextureUnitSampler::new(chain, config).unwrap()
}

fn configs() -> Vec<TextureUnitConfig> {
    let mut out = Vec::new();
    for format in TexelFormat::ALL {
        for trilinear in TrilinearMode::ALL {
            let mut c = TextureUnitConfig::default();
            c.layout.format = format;
            c.trilinear = trilinear;
            out.push(c);
        }
    }
    out
}

/// The rule's probe barycentrics for `q` (see the module docs of the model).
fn probe_barys(
    unit: &TextureUnitSampler,
    q: &FootprintQuery,
    a: &HardwareAnisotropy,
) -> Vec<[f32; 3]> {
    let p = unit.anisotropic_probes(q, a).unwrap();
    let n = p.count;
    let [m1, m2] = p.major;
    let d = [-(m1 + m2), m1, m2];
    (1..=n)
        .map(|i| {
            if n == 1 {
                return q.bary;
            }
            let delta = i as f32 / (n + 1) as f32 - 0.5;
            std::array::from_fn(|c| q.bary[c] + delta * d[c])
        })
        .collect()
}

#[test]
fn one_probe_is_the_trilinear_path_bit_for_bit() {
    let (chain, _, _) = square_grid(4, 4.0, 16, pattern);
    let topo = chain.topology();
    let mut rng = Rng(1);
    let queries: Vec<FootprintQuery> = (0..600)
        .map(|n| {
            let s = 2f32.powf(-9.0 + 8.0 * rng.unit());
            // Equal texel lengths (N = 1), or any footprint under a clamp of 1.
            let (dx, dy) = if n % 2 == 0 {
                ([s, 0.0], [0.0, -s])
            } else {
                ([s, 0.3 * s], [-0.1 * s, 0.05 * s])
            };
            let (b1, b2) = (rng.unit(), rng.unit());
            let (b1, b2) = if b1 + b2 > 1.0 {
                (1.0 - b1, 1.0 - b2)
            } else {
                (b1, b2)
            };
            FootprintQuery::new(
                rng.below(topo.face_count()),
                [1.0 - b1 - b2, b1, b2],
                dx,
                dy,
            )
        })
        .collect();
    for config in configs() {
        let mut u = unit(config, &chain);
        for placement in ProbePlacement::ALL {
            for max in [1, 16] {
                let a = HardwareAnisotropy::new(max, placement).unwrap();
                let qs: Vec<_> = queries
                    .iter()
                    .enumerate()
                    .filter(|(n, _)| max == 1 || n % 2 == 0)
                    .map(|(_, q)| *q)
                    .collect();
                let mut got = vec![Vec4::ZERO; qs.len()];
                u.sample_anisotropic(&qs, &a, &mut got).unwrap();
                let tri: Vec<Query> = qs
                    .iter()
                    .map(|q| {
                        let r = chain.resolution(q.face);
                        Query::new(
                            q.face,
                            q.bary,
                            filter::lod_from_footprint(r, q.db_dx, q.db_dy),
                        )
                    })
                    .collect();
                let mut want = vec![Vec4::ZERO; qs.len()];
                u.sample(Filter::Trilinear, &tri, &mut want).unwrap();
                for (n, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(
                        bits(*g),
                        bits(*w),
                        "{} {placement:?} max {max} query {n}",
                        config.name()
                    );
                }
            }
        }
    }
}

/// A random point of a random face with a footprint of size `2^lo` to `2^hi` barycentric
/// units and axis ratio up to `2^thin`.
fn random_query(rng: &mut Rng, faces: u32, lo: f32, hi: f32, thin: f32) -> FootprintQuery {
    let s = 2f32.powf(lo + (hi - lo) * rng.unit());
    let a = rng.unit() * std::f32::consts::TAU;
    let k = 2f32.powf(-thin * rng.unit());
    let dx = [s * a.cos(), s * a.sin()];
    let dy = [-dx[1] * k, dx[0] * k];
    let (b1, b2) = (rng.unit(), rng.unit());
    let (b1, b2) = if b1 + b2 > 1.0 {
        (1.0 - b1, 1.0 - b2)
    } else {
        (b1, b2)
    };
    FootprintQuery::new(rng.below(faces), [1.0 - b1 - b2, b1, b2], dx, dy)
}

fn sample_with(u: &TextureUnitSampler, q: &FootprintQuery, p: ProbePlacement) -> Vec4 {
    let mut out = [Vec4::ZERO];
    let a = HardwareAnisotropy::new(16, p).unwrap();
    u.sample_anisotropic(&[*q], &a, &mut out).unwrap();
    out[0]
}

#[test]
fn placements_differ_only_where_a_probe_leaves_the_face() {
    let (chain, _, _) = square_grid(4, 4.0, 16, pattern);
    let faces = chain.topology().face_count();
    let mut rng = Rng(2);
    let plain = HardwareAnisotropy::new(16, ProbePlacement::Extrapolated).unwrap();
    for config in configs() {
        let u = unit(config, &chain);
        let (mut inside, mut outside, mut differ) = (0, 0, 0);
        for _ in 0..2000 {
            let q = random_query(&mut rng, faces, -8.0, -1.0, 4.0);
            let c = ProbePlacement::ALL.map(|p| bits(sample_with(&u, &q, p)));
            let leaves = probe_barys(&u, &q, &plain)
                .iter()
                .any(|b| b.iter().any(|&w| w < 0.0));
            if leaves {
                outside += 1;
                differ += usize::from(c[0] != c[1] && c[0] != c[2]);
            } else {
                inside += 1;
                assert_eq!(c[0], c[1], "{}: {q:?}", config.name());
                assert_eq!(c[0], c[2], "{}: {q:?}", config.name());
            }
        }
        assert!(
            inside > 100 && outside > 100,
            "{inside} inside, {outside} outside"
        );
        assert!(
            differ > outside / 2,
            "{}: only {differ} of {outside} differ",
            config.name()
        );
    }
}

#[test]
fn a_constant_survives_the_proposed_change_and_breaks_under_plain_hardware() {
    // 0.375 and 0.75 have few bits: N of them sum exactly in f32 and divide back exactly.
    let c = Vec4::new(0.375, 0.75, 0.5, 1.0);
    let (chain, _, _) = square_grid(4, 4.0, 8, |_| c);
    let faces = chain.topology().face_count();
    let mut config = TextureUnitConfig::default();
    let mut rng = Rng(3);
    for trilinear in TrilinearMode::ALL {
        config.trilinear = trilinear;
        let u = unit(config, &chain);
        let mut broken = 0;
        for _ in 0..1000 {
            let q = random_query(&mut rng, faces, -6.0, 0.0, 4.0);
            for p in [
                ProbePlacement::ClampedToTriangle,
                ProbePlacement::DiscardOutside,
            ] {
                assert_eq!(bits(sample_with(&u, &q, p)), bits(c), "{p:?}: {q:?}");
            }
            let got = sample_with(&u, &q, ProbePlacement::Extrapolated);
            broken += usize::from((got - c).abs().max_element() > 1e-3);
        }
        // Past an edge, plain hardware reads the correction texels and the partner face's
        // block (the constant too, here), the gap of the paired rectangle (zero) or the image
        // edge: the constant is lost where a probe reaches the gap.
        eprintln!("{trilinear:?}: plain hardware lost the constant in {broken} of 1000");
        assert!(broken > 0, "{trilinear:?}");
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let (chain, _, _) = square_grid(2, 2.0, 4, pattern);
    let u = unit(TextureUnitConfig::default(), &chain);
    let a = HardwareAnisotropy::new(8, ProbePlacement::Extrapolated).unwrap();
    let good = FootprintQuery::new(0, [0.2, 0.3, 0.5], [0.01, 0.0], [0.0, 0.1]);
    let mut out = [Vec4::ZERO; 2];
    assert_eq!(
        u.sample_anisotropic(&[good], &a, &mut out),
        Err(Error::OutputLength {
            expected: 1,
            actual: 2
        })
    );
    let nan = FootprintQuery::new(0, [0.2, 0.3, 0.5], [f32::NAN, 0.0], [0.0, 0.1]);
    assert!(matches!(
        u.sample_anisotropic(&[good, nan], &a, &mut out),
        Err(Error::InvalidQuery { index: 1, .. })
    ));
    assert_eq!(out, [Vec4::ZERO; 2], "nothing is written on error");
    let far = FootprintQuery::new(8, [0.2, 0.3, 0.5], [0.01, 0.0], [0.0, 0.1]);
    assert!(matches!(
        u.sample_anisotropic(&[far, good], &a, &mut out),
        Err(Error::InvalidQuery { index: 0, .. })
    ));
    for max in [0, 65] {
        assert!(matches!(
            HardwareAnisotropy::new(max, ProbePlacement::Extrapolated),
            Err(Error::Unsupported(_))
        ));
    }
    // Infinite and huge footprints: one probe at the face's vertex colors, as trilinear at
    // lod = +inf.
    for d in [f32::INFINITY, 1e20] {
        let q = FootprintQuery::new(0, [0.2, 0.3, 0.5], [d, 0.0], [0.0, 0.1]);
        let mut got = [Vec4::ZERO];
        u.sample_anisotropic(&[q], &a, &mut got).unwrap();
        let mut want = [Vec4::ZERO];
        let mut u2 = u.clone();
        u2.sample(
            Filter::Trilinear,
            &[Query::new(0, q.bary, f32::INFINITY)],
            &mut want,
        )
        .unwrap();
        assert_eq!(bits(got[0]), bits(want[0]));
    }
}

/// Errors of one path against the gold, over a set of pixels.
#[derive(Default)]
struct Stats {
    n: usize,
    sum_sq: f64,
    max: f64,
}

impl Stats {
    fn add(&mut self, got: Vec4, gold: meshcolors::glam::DVec4) {
        for c in 0..3 {
            let d = f64::from(got[c]) - gold[c];
            self.sum_sq += d * d;
            self.max = self.max.max(d.abs());
        }
        self.n += 3;
    }
    fn rms(&self) -> f64 {
        (self.sum_sq / self.n.max(1) as f64).sqrt()
    }
}

struct Scene {
    name: &'static str,
    chain: MipChain,
    positions: Vec<Vec3>,
    faces: Vec<[u32; 3]>,
}

/// The error table: per scene, per path (trilinear hardware, anisotropic hardware, the
/// proposed change, the exact path in f32), RMS and max against the exact path's f64 gold,
/// over pixels seen at 80 degrees or more from the normal, split by whether a hardware probe
/// leaves the pixel's face ("near edges").
#[test]
fn grazing_planes_error_against_the_exact_path() {
    let size = 16.0;
    let scenes = [
        Scene {
            name: "square grid",
            ..scene(square_grid(16, size, 16, pattern))
        },
        Scene {
            name: "equilateral grid",
            ..scene(equilateral_grid(16, size, 16, pattern))
        },
        // Every sample random (shared samples are still shared: the field is continuous), so
        // texels of another block have nothing to do with the face across the edge.
        Scene {
            name: "square grid, noise",
            ..scene(square_grid(16, size, 16, {
                let mut rng = Rng(4);
                move |_| Vec4::new(rng.unit(), rng.unit(), rng.unit(), 1.0)
            }))
        },
    ];
    let exact_opts = AnisotropicOptions::default();
    let plain = HardwareAnisotropy::new(16, ProbePlacement::Extrapolated).unwrap();
    for s in &scenes {
        // Each face's sample range over all its levels, per channel.
        let range: Vec<(Vec4, Vec4)> = (0..s.chain.topology().face_count())
            .map(|f| {
                let (mut lo, mut hi) = (Vec4::splat(f32::MAX), Vec4::splat(f32::MIN));
                for l in 0..=s.chain.face_level(f) {
                    let r = 1u32 << l;
                    for j in 0..=r {
                        for i in 0..=r - j {
                            let c = s.chain.point(f, l, i, j);
                            lo = lo.min(c);
                            hi = hi.max(c);
                        }
                    }
                }
                (lo, hi)
            })
            .collect();
        // The eye 0.5 above the plane, 1 before its near edge, looking across it: a ray that
        // meets the plane at distance d is 90 - atan(0.5 / d) degrees from the normal.
        let eye = Vec3::new(size / 2.0, -1.0, 0.5);
        let camera = Camera {
            eye,
            target: Vec3::new(size / 2.0, size * 0.6, 0.0),
            up: Vec3::Z,
            fov_y_degrees: 30.0,
            width: 192,
            height: 96,
            near: 0.05,
            far: 100.0,
        };
        let gbuf = raster::rasterize(
            &s.positions,
            &s.faces,
            &camera.view_proj(),
            camera.width,
            camera.height,
        )
        .unwrap();
        let topo = s.chain.topology();
        let mut queries = Vec::new();
        for frag in gbuf.pixels.iter().flatten() {
            let v = topo.face(frag.face);
            let p: DVec3 = (0..3)
                .map(|k| s.positions[v[k] as usize].as_dvec3() * f64::from(frag.bary[k]))
                .sum();
            let ray = (p - eye.as_dvec3()).normalize();
            // Angle from the normal: acos |ray . z|.
            if ray.z.abs().acos().to_degrees() >= 80.0 {
                queries.push(FootprintQuery::new(
                    frag.face, frag.bary, frag.db_dx, frag.db_dy,
                ));
            }
        }
        assert!(queries.len() > 5000, "{}: {} pixels", s.name, queries.len());
        for format in [TexelFormat::Rgba32Float, TexelFormat::Rgba8Unorm] {
            let mut config = TextureUnitConfig::default();
            config.layout.format = format;
            let mut u = unit(config, &s.chain);
            // The model's paths: plain hardware, then both forms of the proposed change.
            let hw: Vec<Vec<Vec4>> = ProbePlacement::ALL
                .iter()
                .map(|&p| {
                    let a = HardwareAnisotropy::new(16, p).unwrap();
                    let mut out = vec![Vec4::ZERO; queries.len()];
                    u.sample_anisotropic(&queries, &a, &mut out).unwrap();
                    out
                })
                .collect();
            let tri_q: Vec<Query> = queries
                .iter()
                .map(|q| {
                    let r = s.chain.resolution(q.face);
                    Query::new(
                        q.face,
                        q.bary,
                        filter::lod_from_footprint(r, q.db_dx, q.db_dy),
                    )
                })
                .collect();
            let mut tri = vec![Vec4::ZERO; queries.len()];
            u.sample(Filter::Trilinear, &tri_q, &mut tri).unwrap();
            let names = [
                "hw trilinear",
                "hw anisotropic",
                "proposed, clamped",
                "proposed, discard",
                "exact, in-face",
                "exact f32",
            ];
            // [path] x [near edges, away, all]
            let mut st: Vec<[Stats; 3]> = (0..names.len()).map(|_| Default::default()).collect();
            let (mut hw_probes, mut exact_probes, mut crossings, mut near_n) =
                (0u64, 0u64, 0u64, 0);
            let (mut tri_reads, mut hw_reads, mut exact_reads) = (0u64, 0u64, 0u64);
            let mut outside_range = [0usize; 3];
            for (k, q) in queries.iter().enumerate() {
                let gold = anisotropic::sample_f64(&s.chain, q, &exact_opts).unwrap();
                let exact = anisotropic::sample(&s.chain, q, &exact_opts).unwrap();
                let set = anisotropic::probes(&s.chain, q, &exact_opts).unwrap();
                let in_face = exact_in_face(&s.chain, q, &set);
                exact_probes += set.len() as u64;
                crossings += u64::from(set.crossings());
                // Cost in level reads (a bilinear lookup on the model, a linear read of one
                // level on the exact path): 1 or 2 per trilinear probe.
                let levels = |face: u32, lod: f32| {
                    let b = filter::select_levels(Filter::Trilinear, s.chain.face_level(face), lod);
                    if b.t > 0.0 { 2 } else { 1 }
                };
                for p in set.as_slice() {
                    exact_reads += levels(p.query.face, p.query.lod);
                }
                let rule = u.anisotropic_probes(q, &plain).unwrap();
                hw_probes += u64::from(rule.count);
                tri_reads += levels(q.face, tri_q[k].lod);
                hw_reads += u64::from(rule.count) * levels(q.face, rule.lod);
                let near = probe_barys(&u, q, &plain)
                    .iter()
                    .any(|b| b.iter().any(|&w| w < 0.0));
                near_n += usize::from(near);
                if !near {
                    assert_eq!(bits(hw[0][k]), bits(hw[1][k]), "{}: {q:?}", s.name);
                    assert_eq!(bits(hw[0][k]), bits(hw[2][k]), "{}: {q:?}", s.name);
                }
                if format == TexelFormat::Rgba32Float {
                    // Only the shaded triangle's texels: within its samples' range, up to the
                    // f32 roundings of the lerps and the mean (a few ulps of 1).
                    let (lo, hi) = &range[q.face as usize];
                    for (p, c) in hw.iter().enumerate() {
                        let c = c[k];
                        let out = (0..3).any(|n| c[n] < lo[n] - 1e-6 || c[n] > hi[n] + 1e-6);
                        outside_range[p] += usize::from(out);
                    }
                }
                let paths = [tri[k], hw[0][k], hw[1][k], hw[2][k], in_face, exact];
                for (path, c) in paths.into_iter().enumerate() {
                    st[path][usize::from(!near)].add(c, gold);
                    st[path][2].add(c, gold);
                }
            }
            let n = queries.len() as f64;
            eprintln!(
                "{} ({}), {} pixels at >= 80 degrees, {} near edges ({:.1}%):",
                s.name,
                format.name(),
                queries.len(),
                near_n,
                100.0 * near_n as f64 / n
            );
            for (path, name) in names.iter().enumerate() {
                let [ne, aw, all] = &st[path];
                eprintln!(
                    "  {name:18} near edges rms {:.5} max {:.4} | away rms {:.5} max {:.4} | all rms {:.5} max {:.4}",
                    ne.rms(),
                    ne.max,
                    aw.rms(),
                    aw.max,
                    all.rms(),
                    all.max
                );
            }
            eprintln!(
                "  cost per pixel (level reads): hw trilinear {:.2}; hw anisotropic {:.2} probes, \
                 {:.2} reads ({:.2}x trilinear); exact {:.2} probes, {:.2} reads ({:.2}x), {:.2} \
                 edge crossings",
                tri_reads as f64 / n,
                hw_probes as f64 / n,
                hw_reads as f64 / n,
                hw_reads as f64 / tri_reads as f64,
                exact_probes as f64 / n,
                exact_reads as f64 / n,
                exact_reads as f64 / tri_reads as f64,
                crossings as f64 / n
            );
            if format == TexelFormat::Rgba32Float {
                eprintln!("  outside the face's range: {outside_range:?}");
                assert_eq!(
                    outside_range[1], 0,
                    "{}: clamped probes left the face",
                    s.name
                );
                assert_eq!(outside_range[2], 0, "{}: kept probes left the face", s.name);
            }
            assert!(
                near_n > queries.len() / 20,
                "{}: {near_n} pixels near edges",
                s.name
            );
            // Anisotropic filtering is what a grazing view needs: away from edges, where all
            // its probes are the face's, the model is far closer to the exact path than
            // trilinear is (the footprints are up to 16 times longer than wide).
            assert!(st[1][1].rms() < st[0][1].rms(), "{}", s.name);
        }
    }
}

/// The exact path's kernel with the proposed change's clamp instead of the walk: every probe
/// at `p + o_k a` in the pixel's own face, its barycentrics clamped to the face as the model's
/// clamped probes are. What the proposed change could reach with the exact kernel: the part of
/// the error near edges that comes from not reading the neighbouring faces at all.
fn exact_in_face(chain: &MipChain, q: &FootprintQuery, set: &anisotropic::ProbeSet) -> Vec4 {
    let n = set.len();
    let el = set.ellipse;
    let m = if n > 1 {
        el.major / set.ratio
    } else {
        el.major
    };
    let b = q.bary.map(f64::from);
    let s = b[0] + b[1] + b[2];
    let mut acc = meshcolors::glam::DVec4::ZERO;
    for (k, p) in set.as_slice().iter().enumerate() {
        let bary = if n == 1 {
            q.bary
        } else {
            let o = (k as f64 / (n - 1) as f64 - 0.5) * (el.major - m) / el.major;
            std::array::from_fn(|c| (b[c] / s + o * el.axis[c]) as f32)
        };
        // The same absolute level in the pixel's face (filter clamps the weights).
        let lod = p.query.lod - f32::from(chain.face_level(p.query.face))
            + f32::from(chain.face_level(q.face));
        let probe = Query::new(q.face, bary, lod);
        acc += filter::sample_f64(chain, Filter::Trilinear, &probe).unwrap();
    }
    (acc / n as f64).as_vec4()
}

fn scene((chain, positions, faces): (MipChain, Vec<Vec3>, Vec<[u32; 3]>)) -> Scene {
    Scene {
        name: "",
        chain,
        positions,
        faces,
    }
}
