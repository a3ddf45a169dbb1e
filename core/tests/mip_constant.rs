//! A constant color survives the mip chain and every filter bit for bit, HDR included.

mod common;

use common::{Rng, Split, bits, grid, resolutions};
use meshcolors::glam::Vec4;
use meshcolors::{Filter, MeshColors, MipChain, Query, Topology, filter};

fn constant_values() -> Vec<Vec4> {
    let mut out = Vec::new();
    // The largest puts channel 2 at the stored-color bound `MAX_COLOR` (2^64).
    let top = meshcolors::limits::MAX_COLOR / 4.0;
    for v in [
        0.0f32, 1.0, 0.5, 0.1, 1e4, 1e-30, 1e-40, -7.5, 123.456, 3e18, top,
    ] {
        // Distinct channels, none of them -0 (which `c + 0` would turn into +0).
        out.push(Vec4::new(v, 0.25 * v, 4.0 * v, 1.0));
    }
    out
}

/// A mesh with a boundary, a non-manifold edge, valences 3 to 8 and resolutions 1 to 32.
fn mesh(seed: u64) -> (Topology, Vec<meshcolors::Resolution>) {
    let (mut faces, nv, _) = grid(4, Split::Mixed);
    // A fin on the edge (0, 1): three faces around it.
    faces.push([0, 1, nv]);
    let topo = Topology::from_triangles(&faces, nv + 1).unwrap();
    let mut rng = Rng(seed);
    let rs = resolutions(faces.len(), &[1, 2, 4, 8, 32], &mut rng);
    (topo, rs)
}

#[test]
fn every_level_of_a_constant_mesh_is_that_constant() {
    for c in constant_values() {
        let (topo, rs) = mesh(1);
        let positions = vec![meshcolors::glam::Vec3::ZERO; topo.vertex_count() as usize];
        let colors = MeshColors::from_fn(topo, &rs, &positions, |_| c).unwrap();
        let chain = MipChain::build(&colors);
        for f in 0..chain.topology().face_count() {
            for k in 0..=chain.face_level(f) {
                let r = 1u32 << k;
                for j in 0..=r {
                    for i in 0..=r - j {
                        let got = chain.point(f, k, i, j);
                        assert_eq!(
                            bits(got),
                            bits(c),
                            "{c}: face {f} level {k} ({i}, {j}) = {got}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn every_filter_returns_the_constant_exactly() {
    let mut rng = Rng(2);
    for c in constant_values() {
        let (topo, rs) = mesh(3);
        let positions = vec![meshcolors::glam::Vec3::ZERO; topo.vertex_count() as usize];
        let colors = MeshColors::from_fn(topo, &rs, &positions, |_| c).unwrap();
        let chain = MipChain::build(&colors);
        let faces = chain.topology().face_count();
        for _ in 0..3000 {
            let q = Query::new(rng.below(faces), rng.bary(), rng.unit() * 7.0 - 1.0);
            for filt in Filter::ALL {
                let got = filter::sample(&chain, filt, &q).unwrap();
                assert_eq!(bits(got), bits(c), "{c}: {filt:?} {q:?} = {got}");
                let g = filter::sample_f64(&chain, filt, &q).unwrap();
                assert_eq!(bits(g.as_vec4()), bits(c), "{c}: f64 {filt:?} {q:?}");
            }
        }
    }
}

#[test]
fn a_constant_set_sample_by_sample_survives_too() {
    // Built with `set` instead of `from_fn`: every face writes every one of its points, so
    // shared samples are written several times.
    let c = Vec4::new(1e4, 2.5e-30, 0.75, 1.0);
    let (topo, rs) = mesh(4);
    let mut colors = MeshColors::new(topo, &rs).unwrap();
    for f in 0..colors.topology().face_count() {
        let r = colors.resolution(f).get();
        for j in 0..=r {
            for i in 0..=r - j {
                match colors.set(f, i, j, c) {
                    Ok(()) | Err(meshcolors::Error::DerivedSample { .. }) => {}
                    Err(e) => panic!("{e}"),
                }
            }
        }
    }
    let chain = MipChain::build(&colors);
    for f in 0..chain.topology().face_count() {
        for k in 0..=chain.face_level(f) {
            let r = 1u32 << k;
            for j in 0..=r {
                for i in 0..=r - j {
                    assert_eq!(bits(chain.point(f, k, i, j)), bits(c));
                }
            }
        }
    }
}
