//! A query exactly on a lattice point returns the stored color, bit for bit, at every level.

mod common;

use common::{Split, bits, lattice_bary, random_grid};
use meshcolors::{Filter, MipChain, Query, filter};

#[test]
fn every_lattice_point_of_every_level_returns_its_color_exactly() {
    for split in [Split::Regular, Split::Mixed] {
        let colors = random_grid(3, split, &[1, 2, 4, 8, 32], 11);
        let chain = MipChain::build(&colors);
        let mut checked = 0u32;
        for f in 0..chain.topology().face_count() {
            let kf = chain.face_level(f);
            for k in 0..=kf {
                let r = 1u32 << k;
                // The lod whose nearest level is k (Nearest, Linear) and whose trilinear blend
                // weight is 0.
                let lod = f32::from(kf - k);
                for j in 0..=r {
                    for i in 0..=r - j {
                        let expected = chain.get(f, k, i, j).unwrap();
                        assert_eq!(bits(expected), bits(chain.point(f, k, i, j)));
                        let q = Query::new(f, lattice_bary(r, i, j), lod);
                        for filt in Filter::ALL {
                            let c = filter::sample(&chain, filt, &q).unwrap();
                            assert_eq!(
                                bits(c),
                                bits(expected),
                                "{filt:?} face {f} level {k} ({i}, {j}): {c} vs {expected}"
                            );
                            let g = filter::sample_f64(&chain, filt, &q).unwrap();
                            assert_eq!(bits(g.as_vec4()), bits(expected), "{filt:?} f64");
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 2000, "{checked}");
    }
}

#[test]
fn the_finest_level_is_the_stored_colors() {
    let colors = random_grid(3, Split::Mixed, &[1, 2, 8, 32], 12);
    let chain = MipChain::build(&colors);
    for f in 0..chain.topology().face_count() {
        let kf = chain.face_level(f);
        assert_eq!(chain.resolution(f), colors.resolution(f));
        let r = 1u32 << kf;
        for j in 0..=r {
            for i in 0..=r - j {
                assert_eq!(
                    bits(chain.get(f, kf, i, j).unwrap()),
                    bits(colors.get(f, i, j).unwrap())
                );
            }
        }
    }
}

#[test]
fn unnormalised_weights_on_a_lattice_point_still_hit_it_exactly() {
    // Scaling all three weights by a power of two keeps `r b / s` exact.
    let colors = random_grid(2, Split::Mixed, &[4, 16], 13);
    let chain = MipChain::build(&colors);
    for f in 0..chain.topology().face_count() {
        let kf = chain.face_level(f);
        let r = 1u32 << kf;
        for (i, j) in [
            (0, 0),
            (r, 0),
            (0, r),
            (1, 1),
            (r / 2, r / 2),
            (r - 1, 0),
            (1, r - 2),
        ] {
            let expected = chain.point(f, kf, i, j);
            for scale in [0.25f32, 2.0, 1024.0] {
                let b = lattice_bary(r, i, j).map(|x| x * scale);
                for filt in [Filter::Nearest, Filter::Linear] {
                    let c = filter::sample(&chain, filt, &Query::new(f, b, 0.0)).unwrap();
                    assert_eq!(bits(c), bits(expected), "face {f} ({i},{j}) x{scale}");
                }
            }
        }
    }
}
