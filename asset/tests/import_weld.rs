//! The weld: equal positions always merge, positions within an epsilon merge into the
//! lowest-indexed kept one (checked against a brute-force reference), degenerate triangles and
//! unused positions go, with their counts.

use glam::{Vec2, Vec3};
use meshcolors::Limits;
use meshcolors_asset::import::ImportErrorKind;
use meshcolors_asset::import::weld::{WeldCounts, weld};
use meshcolors_asset::{Asset, ImportSummary};
use proptest::prelude::*;

fn asset(positions: Vec<Vec3>, faces: Vec<[u32; 3]>) -> Asset {
    let n = faces.len();
    Asset {
        source: "t".into(),
        positions,
        faces,
        face_uvs: None,
        face_colors: None,
        face_material: vec![None; n],
        materials: Vec::new(),
        images: Vec::new(),
        summary: ImportSummary::default(),
    }
}

fn run(a: &mut Asset, e: Option<f32>) -> WeldCounts {
    weld(a, e, &Limits::DEFAULT).unwrap()
}

#[test]
fn equal_positions_merge_into_the_lowest_index_and_minus_zero_is_zero() {
    let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
    // Two triangles of a quad, the second with its own copies of the shared corners (as glTF
    // writes a seam), and -0.0 for 0.0.
    let mut a = asset(
        vec![
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0),
            p(-0.0, 0.0),
            p(1.0, 1.0),
            p(0.0, 1.0),
        ],
        vec![[0, 1, 2], [3, 4, 5]],
    );
    a.face_uvs = Some(vec![
        Some([Vec2::ZERO, Vec2::X, Vec2::ONE]),
        Some([Vec2::splat(0.5), Vec2::ONE, Vec2::Y]),
    ]);
    let c = run(&mut a, None);
    assert_eq!(
        c,
        WeldCounts {
            welded: 2,
            degenerate: 0,
            unused: 0
        }
    );
    assert_eq!(
        a.positions,
        [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]
    );
    assert_eq!(a.faces, [[0, 1, 2], [0, 2, 3]]);
    // The survivor keeps its value (+0.0), and UVs stay per corner.
    assert!(a.positions[0].x.is_sign_positive());
    assert_eq!(
        a.face_uvs.as_ref().unwrap()[1].unwrap()[0],
        Vec2::splat(0.5)
    );
    assert_eq!(
        (
            a.summary.welded,
            a.summary.triangles,
            a.summary.faces_without_uvs
        ),
        (2, 2, 0)
    );
}

#[test]
fn degenerate_triangles_go_with_their_attributes_and_unused_positions_are_counted() {
    let mut a = asset(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::splat(9.0),
            Vec3::X * 1.001,
            Vec3::Z,
        ],
        vec![[0, 1, 2], [0, 1, 4], [1, 2, 5]],
    );
    a.face_material = vec![Some(0), Some(1), Some(2)];
    a.face_uvs = Some(vec![None, Some([Vec2::ONE; 3]), None]);
    // Within 0.01: position 4 merges into 1; the second triangle then repeats vertex 1.
    let c = run(&mut a, Some(0.01));
    assert_eq!(
        c,
        WeldCounts {
            welded: 1,
            degenerate: 1,
            unused: 1
        }
    );
    // Kept: positions 0, 1, 2 and 5 (the Z corner), renumbered in order.
    assert_eq!(a.faces, [[0, 1, 2], [1, 2, 3]]);
    assert_eq!(a.face_material, [Some(0), Some(2)]);
    // The only face with UVs is gone: the asset has none.
    assert_eq!(a.face_uvs, None);
    assert_eq!(a.summary.faces_without_uvs, 0);
    assert_eq!(a.positions.len(), 6 - 1 - 1);
    assert_eq!(a.positions[3], Vec3::Z);
    // Without the epsilon nothing merges.
    let mut b = asset(vec![Vec3::ZERO, Vec3::X, Vec3::X * 1.001], vec![[0, 1, 2]]);
    assert_eq!(run(&mut b, None).welded, 0);
    assert_eq!(run(&mut b, Some(0.0)).welded, 0);
}

#[test]
fn within_the_epsilon_means_within_of_the_survivor_not_a_chain() {
    // 0, 0.6 e, 1.2 e on a line: the second merges into the first; the third is 1.2 e from
    // the survivor and stays, though it is 0.6 e from the merged one.
    let e = 0.5f32;
    let mut a = asset(
        vec![Vec3::ZERO, Vec3::X * 0.3, Vec3::X * 0.6, Vec3::Y, Vec3::Z],
        vec![[0, 3, 4], [1, 3, 4], [2, 3, 4]],
    );
    let c = run(&mut a, Some(e));
    assert_eq!(c.welded, 1);
    assert_eq!(c.degenerate, 0);
    assert_eq!(a.positions, [Vec3::ZERO, Vec3::X * 0.6, Vec3::Y, Vec3::Z]);
    // Exactly at the epsilon merges; a rounding above does not.
    let mut b = asset(vec![Vec3::ZERO, Vec3::X * 0.5, Vec3::Y], vec![[0, 1, 2]]);
    assert!(matches!(
        weld(&mut b, Some(0.5), &Limits::DEFAULT),
        Err(ImportErrorKind::AllDegenerate { faces: 1 })
    ));
    let mut b = asset(
        vec![Vec3::ZERO, Vec3::X * 0.5f32.next_up(), Vec3::Y],
        vec![[0, 1, 2]],
    );
    assert_eq!(run(&mut b, Some(0.5)).welded, 0);
}

#[test]
fn bad_epsilons_and_empty_or_fully_degenerate_meshes_are_typed_errors() {
    for e in [-1.0, f32::NAN, f32::INFINITY, (-0.0f32).next_down()] {
        let mut a = asset(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        assert!(
            matches!(
                weld(&mut a, Some(e), &Limits::DEFAULT),
                Err(ImportErrorKind::BadOption(_))
            ),
            "{e}"
        );
    }
    let mut a = asset(vec![Vec3::ZERO], vec![]);
    assert_eq!(
        weld(&mut a, None, &Limits::DEFAULT),
        Err(ImportErrorKind::NoFaces)
    );
    let mut a = asset(vec![Vec3::ZERO, Vec3::ZERO, Vec3::Y], vec![[0, 1, 2]]);
    assert_eq!(
        weld(&mut a, None, &Limits::DEFAULT),
        Err(ImportErrorKind::AllDegenerate { faces: 1 })
    );
    // The maps are checked against the limits.
    let mut a = asset(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
    assert!(matches!(
        weld(&mut a, Some(0.1), &Limits { max_bytes: 8 }),
        Err(ImportErrorKind::Limit(meshcolors::Error::TooLarge { .. }))
    ));
}

#[test]
fn far_from_the_origin_a_tiny_epsilon_still_merges_only_what_is_within() {
    // Positions near 1e30 are 2^76 apart at least (f32 spacing there): a 1e-3 epsilon merges
    // only equal ones, and does not pile every position into one grid cell (the cells are
    // keyed by the f64 value of floor(p / cell), not an integer cast that saturates).
    let base = 1e30f32;
    let positions: Vec<Vec3> = (0..200)
        .map(|i| {
            let mut x = base;
            for _ in 0..i {
                x = x.next_up();
            }
            Vec3::new(x, 0.0, 0.0)
        })
        .chain([Vec3::new(base, 1e30, 0.0), Vec3::new(base, 0.0, 1e30)])
        .collect();
    let faces: Vec<[u32; 3]> = (0..200).map(|i| [i, 200, 201]).collect();
    let mut a = asset(positions.clone(), faces.clone());
    let c = run(&mut a, Some(1e-3));
    assert_eq!(c.welded, 0);
    // The same positions doubled: each copy merges into its original.
    let mut doubled = positions.clone();
    doubled.extend(positions.iter().take(200));
    let mut faces2 = faces;
    faces2.extend((0..200).map(|i| [202 + i, 200, 201]));
    let mut b = asset(doubled, faces2);
    let c = run(&mut b, Some(1e-3));
    assert_eq!(c.welded, 200);
    assert_eq!(b.positions, positions);
}

/// The weld's result by brute force: position `i` merges into the lowest kept `j < i` within
/// `e` (exactly equal ones always).
fn reference(positions: &[Vec3], e: f32) -> Vec<u32> {
    let mut survivor: Vec<u32> = Vec::new();
    for (i, p) in positions.iter().enumerate() {
        let s = (0..i)
            .filter(|&j| survivor[j] == j as u32)
            .find(|&j| {
                let d = positions[j].as_dvec3().distance(p.as_dvec3());
                d <= f64::from(e) || positions[j] == *p
            })
            .unwrap_or(i);
        survivor.push(s as u32);
    }
    survivor
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Against the brute-force reference: the same survivors, so the same positions, faces
    /// and counts, for random clustered points and epsilons.
    #[test]
    fn the_grid_weld_is_the_brute_force_weld(
        points in prop::collection::vec((0u8..6, 0u8..6, 0u8..6, 0u8..4), 3..80),
        e in prop_oneof![Just(0.0f32), Just(0.05), Just(0.25), Just(0.5), Just(1.0), Just(3.0)],
        jitter in 0.0f32..0.4,
    ) {
        let positions: Vec<Vec3> = points
            .iter()
            .enumerate()
            .map(|(n, &(x, y, z, j))| {
                // Lattice points at spacing 0.5, some nudged, some exact copies.
                let wobble = jitter * f32::from(j) * ((n as f32) * 0.37).sin();
                Vec3::new(f32::from(x) * 0.5 + wobble, f32::from(y) * 0.5, f32::from(z) * 0.5)
            })
            .collect();
        let n = positions.len() as u32;
        let faces: Vec<[u32; 3]> = (0..n).map(|i| [i, (i + 1) % n, (i + 2) % n]).collect();
        let want = reference(&positions, e);
        let mut a = asset(positions.clone(), faces.clone());
        let result = weld(&mut a, Some(e), &Limits::DEFAULT);
        let mapped: Vec<[u32; 3]> = faces.iter().map(|t| t.map(|v| want[v as usize])).collect();
        let kept: Vec<&[u32; 3]> = mapped
            .iter()
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[2] != t[0])
            .collect();
        match result {
            Err(ImportErrorKind::AllDegenerate { .. }) => prop_assert!(kept.is_empty()),
            Err(other) => prop_assert!(false, "{other}"),
            Ok(c) => {
                prop_assert_eq!(c.degenerate, mapped.len() - kept.len());
                // The faces, through the survivors' positions.
                let got: Vec<[Vec3; 3]> =
                    a.faces.iter().map(|t| t.map(|v| a.positions[v as usize])).collect();
                let expect: Vec<[Vec3; 3]> =
                    kept.iter().map(|t| t.map(|v| positions[v as usize])).collect();
                prop_assert_eq!(got, expect);
                let welded = (0..n as usize).filter(|&v| want[v] != v as u32).count();
                prop_assert_eq!(c.welded, welded);
                prop_assert_eq!(positions.len(), a.positions.len() + c.welded + c.unused);
            }
        }
    }
}
