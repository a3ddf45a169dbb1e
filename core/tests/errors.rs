//! Bad input gives a typed error, never a panic.

mod common;

use common::{Split, grid, res};
use meshcolors::glam::{Vec3, Vec4};
use meshcolors::{
    Capabilities, Error, Filter, FilterSet, MeshColors, MipChain, Query, Requirements, Resolution,
    Topology, filter, validate_batch,
};
use proptest::prelude::*;

/// Two faces sharing edge (1, 2): face 0 at R = 8, face 1 at R = 2, so the edge is stored at
/// R = 2 and face 0's odd points on it are derived.
fn two_faces() -> MeshColors {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    MeshColors::new(topo, &[res(8), res(2)]).unwrap()
}

#[test]
fn invalid_resolutions() {
    for r in [0u32, 3, 6, 12, 16384, u32::MAX] {
        assert!(
            matches!(Resolution::new(r), Err(Error::InvalidResolution { value, .. }) if value == r),
            "{r}"
        );
    }
    // The exponent is reported, not a resolution it cannot be (finding 10 of issue 8).
    assert_eq!(
        Resolution::from_log2(14),
        Err(Error::InvalidResolutionLog2 { log2: 14 })
    );
    assert_eq!(
        Resolution::from_log2(14).unwrap_err().to_string(),
        "invalid resolution 2^14: the exponent is above 13"
    );
    assert_eq!(Resolution::new(8192).unwrap(), Resolution::MAX);
}

#[test]
fn invalid_topology() {
    assert_eq!(Topology::from_triangles(&[], 0), Err(Error::EmptyMesh));
    assert!(matches!(
        Topology::from_triangles(&[[0, 1, 5]], 3),
        Err(Error::VertexOutOfRange {
            face: 0,
            vertex: 5,
            vertex_count: 3
        })
    ));
    assert!(matches!(
        Topology::from_triangles(&[[0, 1, 2], [3, 3, 1]], 4),
        Err(Error::RepeatedVertex { face: 1, vertex: 3 })
    ));
}

#[test]
fn length_mismatches() {
    let (faces, nv, positions) = grid(1, Split::Regular);
    let topo = Topology::from_triangles(&faces, nv).unwrap();
    assert_eq!(
        MeshColors::new(topo.clone(), &[res(4)]),
        Err(Error::LengthMismatch {
            what: "face resolutions",
            expected: 2,
            actual: 1
        })
    );
    assert!(matches!(
        MeshColors::from_fn(topo.clone(), &[res(4); 2], &positions[..3], |_| Vec4::ONE),
        Err(Error::LengthMismatch {
            what: "vertex positions",
            expected: 4,
            actual: 3
        })
    ));
    assert!(matches!(
        MeshColors::from_vertex_colors(topo.clone(), &[res(4); 2], &[Vec4::ONE; 5]),
        Err(Error::LengthMismatch {
            what: "vertex colors",
            expected: 4,
            actual: 5
        })
    ));
    let chain = MipChain::build(&MeshColors::new(topo.clone(), &[res(4); 2]).unwrap());
    let caps = Capabilities {
        filters: FilterSet::ALL,
        formats: vec![],
        max_resolution: Resolution::MAX,
        max_faces: 10,
        mips: true,
        hdr: true,
        max_texture_dimension: None,
        precision: None,
    };
    let q = [Query::new(0, [1.0, 0.0, 0.0], 0.0); 3];
    assert_eq!(
        validate_batch(
            chain.topology(),
            &caps,
            Filter::Linear,
            &q,
            &[Vec4::ZERO; 2]
        ),
        Err(Error::OutputLength {
            expected: 3,
            actual: 2
        })
    );
}

#[test]
fn nan_and_infinite_colors_and_positions() {
    let (faces, nv, mut positions) = grid(1, Split::Regular);
    let topo = Topology::from_triangles(&faces, nv).unwrap();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut vc = vec![Vec4::ONE; 4];
        vc[2].z = bad;
        assert_eq!(
            MeshColors::from_vertex_colors(topo.clone(), &[res(4); 2], &vc),
            Err(Error::NonFinite {
                what: "vertex color",
                index: 2
            })
        );
        let mut n = 0;
        let r = MeshColors::from_fn(topo.clone(), &[res(4); 2], &positions, |_| {
            n += 1;
            if n == 7 {
                Vec4::new(0.0, bad, 0.0, 1.0)
            } else {
                Vec4::ONE
            }
        });
        // The 7th sample visited is face 0's (3, 1): its vertices, local edge 0, then edge 1.
        assert_eq!(
            r,
            Err(Error::AtSample {
                face: 0,
                i: 3,
                j: 1,
                error: Box::new(Error::NonFinite {
                    what: "color channel",
                    index: 1
                })
            })
        );
        let mut mc = MeshColors::new(topo.clone(), &[res(4); 2]).unwrap();
        assert_eq!(
            mc.set(1, 1, 1, Vec4::new(bad, 0.0, 0.0, 0.0)),
            Err(Error::AtSample {
                face: 1,
                i: 1,
                j: 1,
                error: Box::new(Error::NonFinite {
                    what: "color channel",
                    index: 0
                })
            })
        );
        // Nothing was written.
        assert_eq!(mc.get(1, 1, 1), Ok(Vec4::ZERO));
    }
    positions[3].y = f32::NAN;
    assert_eq!(
        MeshColors::from_fn(topo, &[res(4); 2], &positions, |_| Vec4::ONE),
        Err(Error::NonFinite {
            what: "vertex position",
            index: 3
        })
    );
}

#[test]
fn out_of_range_faces_and_samples() {
    let mut mc = two_faces();
    assert_eq!(
        mc.get(2, 0, 0),
        Err(Error::FaceOutOfRange { face: 2, faces: 2 })
    );
    assert_eq!(
        mc.set(u32::MAX, 0, 0, Vec4::ONE),
        Err(Error::FaceOutOfRange {
            face: u32::MAX,
            faces: 2
        })
    );
    assert_eq!(
        mc.get(0, 5, 4),
        Err(Error::SampleOutOfRange {
            face: 0,
            i: 5,
            j: 4,
            resolution: 8
        })
    );
    assert!(matches!(
        mc.get(1, u32::MAX, 1),
        Err(Error::SampleOutOfRange { .. })
    ));
    assert!(matches!(
        mc.set(1, 3, 0, Vec4::ONE),
        Err(Error::SampleOutOfRange { .. })
    ));
    let chain = MipChain::build(&mc);
    assert_eq!(
        chain.get(0, 4, 0, 0),
        Err(Error::LevelOutOfRange {
            face: 0,
            level: 4,
            finest: 3
        })
    );
    assert_eq!(
        chain.get(1, 2, 0, 0),
        Err(Error::LevelOutOfRange {
            face: 1,
            level: 2,
            finest: 1
        })
    );
    assert_eq!(
        chain.get(0, 255, 0, 0),
        Err(Error::LevelOutOfRange {
            face: 0,
            level: 255,
            finest: 3
        })
    );
    assert_eq!(
        chain.get(0, 40, 0, 0).unwrap_err().to_string(),
        "level 40 is above face 0's finest level 3"
    );
    assert!(matches!(
        chain.get(0, 2, 4, 1),
        Err(Error::SampleOutOfRange { .. })
    ));
    assert!(matches!(
        chain.get(7, 0, 0, 0),
        Err(Error::FaceOutOfRange { .. })
    ));
    assert!(chain.get(0, 2, 3, 1).is_ok());
}

#[test]
fn derived_samples_cannot_be_set() {
    let mut mc = two_faces();
    // Face 0's local edge 1 runs v1 -> v2 at (8 - j, j): j odd is between the edge's R = 2
    // samples, j = 4 is its midpoint, which is stored.
    for j in [1u32, 2, 3, 5, 6, 7] {
        assert_eq!(
            mc.set(0, 8 - j, j, Vec4::ONE),
            Err(Error::DerivedSample {
                face: 0,
                i: 8 - j,
                j
            }),
            "j = {j}"
        );
    }
    let c = Vec4::new(0.25, 0.5, 0.75, 1.0);
    mc.set(0, 4, 4, c).unwrap();
    // Stored once: face 1 reads it as its midpoint of the same edge, (1, 0) on its edge 2 -> 1.
    assert_eq!(mc.get(1, 1, 0), Ok(c));
    // Face 0 reads its derived points as the interpolation.
    assert_eq!(mc.get(0, 6, 2), Ok(c * 0.5));
    // Interior samples of the fine face are its own.
    mc.set(0, 1, 1, c).unwrap();
}

#[test]
fn bad_queries() {
    let chain = MipChain::build(&two_faces());
    let topo = chain.topology();
    let cases: [(Query, &str); 7] = [
        (Query::new(2, [1.0, 0.0, 0.0], 0.0), "face id out of range"),
        (
            Query::new(u32::MAX, [1.0, 0.0, 0.0], 0.0),
            "face id out of range",
        ),
        (
            Query::new(0, [f32::NAN, 0.5, 0.5], 0.0),
            "barycentrics are not finite",
        ),
        (
            Query::new(0, [0.5, f32::INFINITY, 0.5], 0.0),
            "barycentrics are not finite",
        ),
        (
            Query::new(0, [0.5, 0.5, f32::NEG_INFINITY], 0.0),
            "barycentrics are not finite",
        ),
        (
            Query::new(0, [0.0, -0.0, -1.0], 0.0),
            "barycentrics have no positive weight",
        ),
        (Query::new(0, [0.2, 0.3, 0.5], f32::NAN), "lod is NaN"),
    ];
    for (q, why) in cases {
        let want = Error::InvalidQuery {
            index: 0,
            reason: why,
        };
        assert_eq!(q.validate(0, topo), Err(want.clone()), "{q:?}");
        for filt in Filter::ALL {
            assert_eq!(filter::sample(&chain, filt, &q), Err(want.clone()));
            assert_eq!(filter::sample_f64(&chain, filt, &q), Err(want.clone()));
        }
        // In a batch, the first bad query is named.
        let mut batch = vec![Query::new(1, [0.2, 0.3, 0.5], 1.0); 10];
        batch[6] = q;
        batch[8] = q;
        let caps = Capabilities {
            filters: FilterSet::ALL,
            formats: vec![],
            max_resolution: Resolution::MAX,
            max_faces: 10,
            mips: true,
            hdr: true,
            max_texture_dimension: None,
            precision: None,
        };
        assert_eq!(
            validate_batch(topo, &caps, Filter::Linear, &batch, &[Vec4::ZERO; 10]),
            Err(Error::InvalidQuery {
                index: 6,
                reason: why
            })
        );
    }
    // Infinite lods are clamped, not errors.
    for lod in [f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30] {
        assert!(
            filter::sample(
                &chain,
                Filter::Trilinear,
                &Query::new(0, [0.2, 0.3, 0.5], lod)
            )
            .is_ok()
        );
    }
}

#[test]
fn unsupported_capabilities_are_named() {
    let caps = Capabilities {
        filters: FilterSet::of(&[Filter::Nearest, Filter::Linear]),
        formats: vec![],
        max_resolution: res(64),
        max_faces: 100,
        mips: false,
        hdr: false,
        max_texture_dimension: None,
        precision: None,
    };
    let ok = Requirements {
        filters: FilterSet::of(&[Filter::Linear]),
        mips: false,
        max_resolution: res(64),
        faces: 100,
        values: Requirements::LDR,
    };
    assert_eq!(caps.check(&ok), Ok(()));
    let unsupported = |r: Requirements| match caps.check(&r) {
        Err(Error::Unsupported(m)) => m,
        other => panic!("{other:?}"),
    };
    assert!(
        unsupported(Requirements {
            filters: FilterSet::ALL,
            ..ok.clone()
        })
        .contains("trilinear")
    );
    assert!(
        unsupported(Requirements {
            mips: true,
            ..ok.clone()
        })
        .contains("mip")
    );
    assert!(
        unsupported(Requirements {
            max_resolution: res(128),
            ..ok.clone()
        })
        .contains("128")
    );
    assert!(
        unsupported(Requirements {
            faces: 101,
            ..ok.clone()
        })
        .contains("101")
    );
    assert!(
        unsupported(Requirements {
            values: [0.0, 8.0],
            ..ok.clone()
        })
        .contains("HDR")
    );
    let chain = MipChain::build(&two_faces());
    assert_eq!(
        validate_batch(chain.topology(), &caps, Filter::Trilinear, &[], &[]),
        Err(Error::Unsupported("filter trilinear".into()))
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// Any index, any color bits: `get`, `set` and `MipChain::get` answer or err, never panic.
    #[test]
    fn arbitrary_accessors_never_panic(
        face in any::<u32>(), i in any::<u32>(), j in any::<u32>(), level in any::<u8>(),
        small in any::<bool>(),
        c in any::<[u32; 4]>(),
    ) {
        let mut mc = two_faces();
        let (face, i, j) = if small { (face % 3, i % 10, j % 10) } else { (face, i, j) };
        let color = Vec4::from_array(c.map(f32::from_bits));
        let set = mc.set(face, i, j, color);
        if !color.is_finite() {
            prop_assert!(set.is_err());
        }
        if set.is_ok() {
            prop_assert_eq!(mc.get(face, i, j), Ok(color));
        }
        let _ = mc.get(face, i, j);
        let chain = MipChain::build(&mc);
        let _ = chain.get(face, level % 16, i, j);
        let _ = chain.get(face, level, i, j);
    }

    /// A mesh with arbitrary indices: a topology or a typed error.
    #[test]
    fn arbitrary_index_buffers_never_panic(
        tris in proptest::collection::vec(any::<[u8; 3]>(), 0..20),
        nv in 0u32..300,
        rs in proptest::collection::vec(0u32..5, 0..20),
    ) {
        let faces: Vec<[u32; 3]> = tris.iter().map(|t| t.map(u32::from)).collect();
        if let Ok(topo) = Topology::from_triangles(&faces, nv) {
            let rs: Vec<Resolution> = rs.iter().map(|&k| res(1 << k)).collect();
            let positions = vec![Vec3::ONE; nv as usize];
            if let Ok(mc) = MeshColors::from_fn(topo, &rs, &positions, |s| s.bary.extend(1.0)) {
                let chain = MipChain::build(&mc);
                for f in 0..chain.topology().face_count() {
                    let c = filter::sample(&chain, Filter::Trilinear, &Query::new(f, [0.2, 0.3, 0.5], 0.4));
                    prop_assert!(c.is_ok());
                }
            }
        }
    }
}
