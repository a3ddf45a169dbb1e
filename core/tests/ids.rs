//! Ids out of range and values out of bounds: a typed error naming the offending value, or a
//! documented panic beside a checked alternative (finding 10 of issue 8, core part).

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::limits::MAX_COLOR;
use meshcolors::{Error, MeshColors, MipChain, Resolution, Topology};
use proptest::prelude::*;

/// Two faces sharing edge (1, 2), and vertex 4 that no face uses.
fn mesh() -> MeshColors {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 5).unwrap();
    let r = |r| Resolution::new(r).unwrap();
    MeshColors::new(topo, &[r(8), r(2)]).unwrap()
}

#[test]
fn checks_name_the_id_and_the_count() {
    let mc = mesh();
    let t = mc.topology();
    assert_eq!(t.edge_count(), 5);
    assert_eq!(t.check_edge(4), Ok(()));
    assert_eq!(
        t.check_edge(99),
        Err(Error::EdgeOutOfRange { edge: 99, edges: 5 })
    );
    assert_eq!(
        t.check_edge(99).unwrap_err().to_string(),
        "edge 99 is out of range: the mesh has 5 edges"
    );
    assert_eq!(t.check_vertex(4), Ok(()));
    assert!(t.vertex_edges(4).is_empty());
    assert_eq!(
        t.check_vertex(99).unwrap_err().to_string(),
        "vertex 99 is out of range: the mesh has 5 vertices"
    );
    assert_eq!(
        t.check_face(2).unwrap_err().to_string(),
        "face 2 is out of range: the mesh has 2 faces"
    );
}

#[test]
#[should_panic]
fn edge_resolution_out_of_range_panics_as_documented() {
    let _ = mesh().edge_resolution(99);
}

#[test]
#[should_panic]
fn edge_faces_out_of_range_panics_as_documented() {
    let _ = mesh().topology().edge_faces(99);
}

#[test]
fn levels_and_exponents_are_reported_as_given() {
    assert_eq!(
        Resolution::from_log2(14).unwrap_err().to_string(),
        "invalid resolution 2^14: the exponent is above 13"
    );
    assert_eq!(
        Resolution::from_log2(u8::MAX),
        Err(Error::InvalidResolutionLog2 { log2: 255 })
    );
    let chain = MipChain::build(&mesh());
    assert_eq!(
        chain.get(0, 40, 0, 0),
        Err(Error::LevelOutOfRange {
            face: 0,
            level: 40,
            finest: 3
        })
    );
    assert_eq!(
        chain.get(1, 2, 0, 0).unwrap_err().to_string(),
        "level 2 is above face 1's finest level 1"
    );
}

#[test]
fn colors_beyond_the_bound_name_the_sample_channel_and_value() {
    let mut mc = mesh();
    let limit = f64::from(MAX_COLOR);
    // At the bound, accepted (both signs).
    mc.set(0, 1, 1, Vec4::new(MAX_COLOR, -MAX_COLOR, 0.0, 1.0))
        .unwrap();
    let big = Vec4::new(0.5, -3e38, 0.0, 1.0);
    let e = mc.set(0, 2, 3, big).unwrap_err();
    assert_eq!(
        e,
        Error::AtSample {
            face: 0,
            i: 2,
            j: 3,
            error: Box::new(Error::ValueOutOfRange {
                what: "color channel",
                index: 1,
                value: f64::from(-3e38f32),
                limit
            })
        }
    );
    assert_eq!(
        e.to_string(),
        format!(
            "sample (2, 3) of face 0: color channel 1 is {:e}, beyond the limit of +-{limit:e}",
            f64::from(-3e38f32)
        )
    );
    // Just past the bound (one ulp), refused too.
    let past = f32::from_bits(MAX_COLOR.to_bits() + 1);
    assert!(matches!(
        mc.set(1, 0, 1, Vec4::new(0.0, 0.0, past, 0.0)),
        Err(Error::AtSample { face: 1, i: 0, j: 1, ref error })
            if matches!(**error, Error::ValueOutOfRange { index: 2, .. })
    ));
    let e = mc
        .set(0, 1, 2, Vec4::new(0.0, 0.0, 0.0, f32::NAN))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "sample (1, 2) of face 0: color channel 3 is not finite"
    );
    // Nothing was written.
    assert_eq!(mc.get(0, 2, 3), Ok(Vec4::ZERO));

    // From a color function: the sample it was asked for, with its value.
    let topo = mc.topology().clone();
    let rs = [Resolution::new(8).unwrap(), Resolution::new(2).unwrap()];
    let r = MeshColors::from_fn(topo.clone(), &rs, &[Vec3::ZERO; 5], |s| {
        if s.face == 1 {
            Vec4::splat(3e38)
        } else {
            Vec4::ONE
        }
    });
    let Err(Error::AtSample { face: 1, error, .. }) = r else {
        panic!("{r:?}");
    };
    assert!(
        matches!(*error, Error::ValueOutOfRange { index: 0, value, .. } if value == f64::from(3e38f32))
    );
    // Vertex colors name the vertex.
    let mut vc = [Vec4::ONE; 5];
    vc[3] = Vec4::new(0.0, 0.0, -1e20, 1.0);
    assert_eq!(
        MeshColors::from_vertex_colors(topo, &rs, &vc),
        Err(Error::ValueOutOfRange {
            what: "vertex color",
            index: 3,
            value: f64::from(-1e20f32),
            limit
        })
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The checks agree with the counts, and what they accept the accessors take without panic.
    #[test]
    fn checks_accept_exactly_the_ids_in_range(id in any::<u32>(), small in 0u32..8) {
        let mc = mesh();
        let t = mc.topology();
        for id in [id, small] {
            prop_assert_eq!(t.check_face(id).is_ok(), id < t.face_count());
            prop_assert_eq!(t.check_edge(id).is_ok(), id < t.edge_count());
            prop_assert_eq!(t.check_vertex(id).is_ok(), id < t.vertex_count());
            if t.check_face(id).is_ok() {
                let _ = (t.face(id), t.face_edges(id), mc.resolution(id));
            }
            if t.check_edge(id).is_ok() {
                let _ = (t.edge(id), t.edge_faces(id), mc.edge_resolution(id));
            }
            if t.check_vertex(id).is_ok() {
                let _ = t.vertex_edges(id);
            }
        }
    }
}
