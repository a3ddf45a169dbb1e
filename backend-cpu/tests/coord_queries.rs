//! `TextureUnitSampler::sample_coords`: a hardware fragment's own query (face, interpolated 4D
//! coordinate, lod) filtered as `fs_hw` does, against the barycentric path of the same model.

mod common;

use common::Rng;
use meshcolors::shapes::icosphere;
use meshcolors::{
    Color, CoordQuery, Error, Filter, LayoutOptions, LevelPlacement, MeshColors, MipChain, Query,
    Resolution, Sampler, TexelFormat, Topology,
};
use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler, WeightRule};

fn chain() -> MipChain {
    let s = icosphere(1);
    let topo = Topology::from_triangles(&s.faces, s.vertex_count()).unwrap();
    let res: Vec<Resolution> = (0..topo.face_count())
        .map(|f| Resolution::new([2, 4, 8, 16][f as usize % 4]).unwrap())
        .collect();
    let mc = MeshColors::from_fn(topo, &res, &s.positions, |site| {
        let p = site.position.as_vec3();
        Color::new(p.x.sin(), (3.0 * p.y).cos(), p.z * p.z, 1.0)
    })
    .unwrap();
    MipChain::build(&mc)
}

fn bits(c: Color) -> [u32; 4] {
    c.to_array().map(f32::to_bits)
}

/// At a lattice point of any level the interpolated coordinate is dyadic and both ways of
/// forming the texel coordinate are exact, so the two entry points must agree bit for bit, in
/// every format, placement and weight rule, for every filter and lod (nearest included).
#[test]
fn coordinate_queries_at_lattice_points_match_barycentric_queries_bit_for_bit() {
    let chain = chain();
    let mut rng = Rng(0x5eed_c00d);
    let mut checked = 0;
    for format in TexelFormat::ALL {
        for placement in LevelPlacement::ALL {
            for weights in [
                WeightRule::Lavapipe,
                WeightRule::FixedPoint,
                WeightRule::SwiftShader,
            ] {
                let config = TextureUnitConfig {
                    layout: LayoutOptions {
                        format,
                        placement,
                        ..LayoutOptions::default()
                    },
                    weights,
                    ..TextureUnitConfig::default()
                };
                let mut model = TextureUnitSampler::new(&chain, config).unwrap();
                let mut qs = Vec::new();
                let mut cs = Vec::new();
                for _ in 0..400 {
                    let face = rng.below(chain.topology().face_count());
                    let r = chain.resolution(face).get();
                    let (i, j) = (rng.below(r + 1), 0);
                    let j = j + rng.below(r - i + 1);
                    let b = [(r - i - j) as f32, i as f32, j as f32].map(|x| x / r as f32);
                    let lod = rng.unit() * 6.0 - 1.0;
                    let corners = model.layout().corner_coords(face).unwrap();
                    let coord = std::array::from_fn(|n| {
                        // Exact: dyadic weights times small dyadic corners.
                        b[0] * corners[0][n] + b[1] * corners[1][n] + b[2] * corners[2][n]
                    });
                    qs.push(Query::new(face, b, lod));
                    cs.push(CoordQuery { face, coord, lod });
                }
                for f in Filter::ALL {
                    let mut want = vec![Color::ZERO; qs.len()];
                    let mut got = vec![Color::ZERO; qs.len()];
                    model.sample(f, &qs, &mut want).unwrap();
                    model.sample_coords(f, &cs, &mut got).unwrap();
                    for n in 0..qs.len() {
                        assert_eq!(
                            bits(got[n]),
                            bits(want[n]),
                            "{} {f:?} {:?}",
                            config.name(),
                            qs[n]
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert_eq!(checked, 3 * 2 * 3 * 400 * 3);
}

#[test]
fn coordinate_queries_refuse_bad_input_typed() {
    let chain = chain();
    let model = TextureUnitSampler::new(&chain, TextureUnitConfig::default()).unwrap();
    let good = CoordQuery {
        face: 0,
        coord: model.layout().corner_coords(0).unwrap()[1],
        lod: 0.0,
    };
    let mut out = [Color::ZERO];
    model
        .sample_coords(Filter::Linear, &[good], &mut out)
        .unwrap();
    assert!(out[0].is_finite());
    let faces = chain.topology().face_count();
    for (q, reason) in [
        (
            CoordQuery {
                face: faces,
                ..good
            },
            "face id out of range",
        ),
        (
            CoordQuery {
                coord: [f32::NAN, 0.0, 0.0, 0.0],
                ..good
            },
            "4D coordinate is not finite",
        ),
        (
            CoordQuery {
                coord: [0.0, 0.0, f32::INFINITY, 0.0],
                ..good
            },
            "4D coordinate is not finite",
        ),
        (
            CoordQuery {
                lod: f32::NAN,
                ..good
            },
            "lod is NaN",
        ),
    ] {
        assert_eq!(
            model.sample_coords(Filter::Linear, &[good, q], &mut [Color::ZERO; 2]),
            Err(Error::InvalidQuery { index: 1, reason })
        );
    }
    assert_eq!(
        model.sample_coords(Filter::Linear, &[good, good], &mut out),
        Err(Error::OutputLength {
            expected: 2,
            actual: 1
        })
    );
    // A lod of +-inf is the clamped level, as for barycentric queries.
    for lod in [f32::INFINITY, f32::NEG_INFINITY] {
        let mut a = [Color::ZERO];
        model
            .sample_coords(Filter::Trilinear, &[CoordQuery { lod, ..good }], &mut a)
            .unwrap();
        assert!(a[0].is_finite());
    }
}
