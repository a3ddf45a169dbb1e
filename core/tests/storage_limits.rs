//! Sizes are checked against the topology's `Limits` before anything is allocated (findings 3
//! and 4 of issue 8), and what is checked is what is held.

use meshcolors::{Error, Limits, MeshColors, MipChain, Resolution, Topology};

/// `n` triangles sharing nothing: every face holds all `(R+1)(R+2)/2` of its samples.
fn disjoint(n: u32) -> Vec<[u32; 3]> {
    (0..n).map(|f| [3 * f, 3 * f + 1, 3 * f + 2]).collect()
}

/// Bytes the colors of `n` disjoint faces at `r` take: 16 per sample, 9 per vertex, edge and
/// face (the documented per-element overhead).
fn disjoint_bytes(n: u64, r: Resolution) -> u64 {
    16 * n * r.face_samples() + 9 * (3 * n + 3 * n + n)
}

#[test]
fn a_topology_of_u32_max_vertices_is_refused_before_allocating() {
    // 168 bytes per face and 8 per vertex (plus 8), as documented: 32 GiB for the vertices.
    let size = 168 + 8 * (u64::from(u32::MAX) + 1);
    assert_eq!(
        Topology::from_triangles(&[[0, 1, 2]], u32::MAX),
        Err(Error::TooLarge {
            what: "topology (bytes)",
            size,
            limit: Limits::DEFAULT.max_bytes
        })
    );
    // The limits given are the ones checked, and the ones kept.
    let need = 168 + 8 * 4;
    let tight = Limits { max_bytes: need };
    let t = Topology::with_limits(&[[0, 1, 2]], 3, tight).unwrap();
    assert_eq!(*t.limits(), tight);
    assert!(t.heap_bytes() <= need);
    assert_eq!(
        Topology::with_limits(
            &[[0, 1, 2]],
            3,
            Limits {
                max_bytes: need - 1
            }
        ),
        Err(Error::TooLarge {
            what: "topology (bytes)",
            size: need,
            limit: need - 1
        })
    );
}

#[test]
fn two_hundred_faces_at_the_maximum_resolution_are_refused_before_allocating() {
    let topo = Topology::from_triangles(&disjoint(200), 600).unwrap();
    let size = disjoint_bytes(200, Resolution::MAX);
    assert!(size > 107_000_000_000);
    assert_eq!(
        MeshColors::new(topo, &[Resolution::MAX; 200]),
        Err(Error::TooLarge {
            what: "mesh colors (bytes)",
            size,
            limit: Limits::DEFAULT.max_bytes
        })
    );
}

/// Finding 3: 129 faces at R = 8192 pass `2^32` samples, where `u32` offsets made later faces
/// alias face 0. The offsets are `u64` now (tested in the crate's unit tests); here, the size
/// is computed in `u64` and refused under the default limits, without allocating 69 GB.
#[test]
fn more_than_2_pow_32_samples_are_counted_in_u64() {
    let topo = Topology::from_triangles(&disjoint(129), 3 * 129).unwrap();
    let size = disjoint_bytes(129, Resolution::MAX);
    assert!((size - 9 * 7 * 129) / 16 > u64::from(u32::MAX));
    let err = MeshColors::new(topo.clone(), &[Resolution::MAX; 129]).unwrap_err();
    assert_eq!(
        err,
        Error::TooLarge {
            what: "mesh colors (bytes)",
            size,
            limit: Limits::DEFAULT.max_bytes
        }
    );
    assert_eq!(
        err.to_string(),
        format!("mesh colors (bytes) is {size}, over the limit of 8589934592")
    );
}

#[test]
fn the_bytes_checked_are_the_bytes_held() {
    let r = Resolution::new(64).unwrap();
    let colors_bytes = disjoint_bytes(1, r);
    // The chain of one face of R = 64: levels 0..=6 of each element.
    let levels = || (0..=6u8).map(|k| Resolution::from_log2(k).unwrap());
    let chain_samples: u64 = 3 * 7
        + 3 * levels().map(|l| l.edge_samples()).sum::<u64>()
        + levels().map(|l| l.interior_samples()).sum::<u64>();
    let chain_bytes = 16 * chain_samples + 9 * 7;

    let limited = |max_bytes| Topology::with_limits(&[[0, 1, 2]], 3, Limits { max_bytes });
    let mc = MeshColors::new(limited(colors_bytes).unwrap(), &[r]).unwrap();
    assert_eq!(mc.heap_bytes(), colors_bytes);
    assert_eq!(mc.stored_samples(), r.face_samples());
    assert_eq!(
        MeshColors::new(limited(colors_bytes - 1).unwrap(), &[r]),
        Err(Error::TooLarge {
            what: "mesh colors (bytes)",
            size: colors_bytes,
            limit: colors_bytes - 1
        })
    );

    let mc = MeshColors::new(limited(chain_bytes).unwrap(), &[r]).unwrap();
    let chain = MipChain::try_build(&mc).unwrap();
    assert_eq!(chain.heap_bytes(), chain_bytes);
    assert_eq!(chain.stored_samples(), chain_samples);
    let mc = MeshColors::new(limited(chain_bytes - 1).unwrap(), &[r]).unwrap();
    assert_eq!(
        MipChain::try_build(&mc),
        Err(Error::TooLarge {
            what: "mip chain (bytes)",
            size: chain_bytes,
            limit: chain_bytes - 1
        })
    );
}

#[test]
#[should_panic(expected = "MipChain::build: mip chain (bytes) is")]
fn build_panics_where_try_build_errs() {
    let r = Resolution::new(8).unwrap();
    let topo = Topology::with_limits(
        &[[0, 1, 2]],
        3,
        Limits {
            max_bytes: disjoint_bytes(1, r),
        },
    )
    .unwrap();
    let _ = MipChain::build(&MeshColors::new(topo, &[r]).unwrap());
}
