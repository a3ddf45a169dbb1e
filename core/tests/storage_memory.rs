//! Memory held is the samples stored plus a fixed overhead per element (finding 7 of issue 8:
//! every level used to keep a color and a flag for every vertex of the mesh, used or not).

mod common;

use common::{Split, grid};
use meshcolors::glam::Vec4;
use meshcolors::{MeshColors, MipChain, Resolution, Topology, shapes};

/// The documented bound: 16 bytes per stored color, 9 per vertex, edge and face.
fn bound(topo: &Topology, stored: u64) -> u64 {
    let elements = u64::from(topo.vertex_count() + topo.edge_count() + topo.face_count());
    16 * stored + 9 * elements
}

#[test]
fn unused_vertices_hold_no_colors() {
    // One face using 3 of a million vertices, R = 1024 (11 levels). Storing a color and a
    // flag per vertex and level, as before, would be 11 * 17 MB for the chain alone.
    let nv = 1_000_000;
    let r = Resolution::new(1024).unwrap();
    let topo = Topology::from_triangles(&[[7, 500_000, 999_999]], nv).unwrap();
    let mc = MeshColors::new(topo, &[r]).unwrap();
    assert_eq!(mc.stored_samples(), r.face_samples());
    assert_eq!(mc.heap_bytes(), bound(mc.topology(), mc.stored_samples()));
    let chain = MipChain::build(&mc);
    let per_level: u64 = (0..=10u8)
        .map(|k| Resolution::from_log2(k).unwrap().face_samples())
        .sum();
    assert_eq!(chain.stored_samples(), per_level);
    // The unused vertices cost their 9 bytes each, not a color per level.
    assert_eq!(chain.heap_bytes(), bound(chain.topology(), per_level));
}

/// The finest level of each element, as the edge rule defines it: the smallest resolution
/// of the faces around it.
fn element_levels(topo: &Topology, rs: &[Resolution]) -> (Vec<Option<u8>>, Vec<u8>) {
    let mut v = vec![None::<u8>; topo.vertex_count() as usize];
    let mut e = vec![u8::MAX; topo.edge_count() as usize];
    for f in 0..topo.face_count() {
        let k = rs[f as usize].log2();
        for x in topo.face(f) {
            let s = &mut v[x as usize];
            *s = Some(s.map_or(k, |s| s.min(k)));
        }
        for fe in topo.face_edges(f) {
            e[fe.edge as usize] = e[fe.edge as usize].min(k);
        }
    }
    (v, e)
}

/// Every element holds exactly its levels: a vertex one color per level up to its own, an
/// edge `2^m - 1` per level, a face interior `(2^m - 1)(2^m - 2)/2`, with nothing per level
/// for elements absent there.
#[test]
fn mixed_resolutions_hold_exactly_each_elements_levels() {
    let sphere = shapes::icosphere(2);
    let (gf, gnv, _) = grid(5, Split::Mixed);
    // A grid plus unused vertices at the end.
    let meshes = [
        (sphere.faces.clone(), sphere.vertex_count()),
        (gf, gnv + 40),
    ];
    for (faces, nv) in meshes {
        let topo = Topology::from_triangles(&faces, nv).unwrap();
        let rs: Vec<Resolution> = (0..topo.face_count())
            .map(|f| Resolution::from_log2((f * 7 % 6) as u8).unwrap())
            .collect();
        let (vk, ek) = element_levels(&topo, &rs);
        let lv = |k: u8| Resolution::from_log2(k).unwrap();
        let finest = vk.iter().flatten().count() as u64
            + ek.iter().map(|&k| lv(k).edge_samples()).sum::<u64>()
            + rs.iter().map(|r| r.interior_samples()).sum::<u64>();
        let all = vk.iter().flatten().map(|&k| u64::from(k) + 1).sum::<u64>()
            + ek.iter()
                .map(|&k| (0..=k).map(|m| lv(m).edge_samples()).sum::<u64>())
                .sum::<u64>()
            + rs.iter()
                .map(|r| {
                    (0..=r.log2())
                        .map(|m| lv(m).interior_samples())
                        .sum::<u64>()
                })
                .sum::<u64>();
        let mc = MeshColors::from_vertex_colors(topo.clone(), &rs, &vec![Vec4::ONE; nv as usize])
            .unwrap();
        assert_eq!(mc.stored_samples(), finest);
        assert_eq!(mc.heap_bytes(), bound(&topo, finest));
        let chain = MipChain::build(&mc);
        assert_eq!(chain.stored_samples(), all);
        assert_eq!(chain.heap_bytes(), bound(&topo, all));
    }
}
