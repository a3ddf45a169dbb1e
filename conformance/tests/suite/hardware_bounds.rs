//! `Scene::hardware_bounds`: the hardware path's error bounds, derived from a scene's colors.

use glam::Vec3;
use meshcolors::{Color, FilterSet, Resolution};
use meshcolors_conformance::scene::{Mesh, SceneDesc};
use meshcolors_conformance::{Camera, Scene, scene};

fn quad_scene(r: u32, color: impl FnMut(meshcolors::SampleSite) -> Color) -> Scene {
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ],
        faces: vec![[0, 1, 2], [3, 2, 1]],
    };
    let camera = Camera::framing(
        Vec3::splat(-1.0),
        Vec3::ONE,
        Vec3::new(0.0, 0.0, 3.0),
        64,
        64,
    );
    let desc = SceneDesc {
        name: "quad",
        description: "two faces",
        mesh,
        resolutions: vec![Resolution::new(r).unwrap(); 2],
        camera,
        filters: FilterSet::ALL,
        overrides: Vec::new(),
    };
    Scene::build(desc, color).unwrap()
}

#[test]
fn linear_colors_have_no_cell_error_and_one_bump_costs_a_quarter_of_itself() {
    // Colors linear in position: every square's second difference vanishes (up to the f32
    // rounding of the stored colors), at every level.
    let lin = |s: meshcolors::SampleSite| {
        let p = s.position.as_vec3();
        Color::new(0.25 + 0.2 * p.x, 0.5 + 0.1 * p.y, 0.3, 1.0)
    };
    let b = quad_scene(8, lin).hardware_bounds();
    assert!(b.cell < 1e-6, "{b:?}");
    assert_eq!(
        b.unorm_clamp, 0.0,
        "corrections of these colors stay in [0, 1]"
    );
    // One interior sample raised by 0.4: squares around it have a second difference of 0.4.
    let bump = |s: meshcolors::SampleSite| {
        let c = lin(s);
        // Face 0's interior sample (i, j) = (3, 2) of R = 8.
        if s.face == 0
            && (s.bary - glam::Vec3::new(3.0 / 8.0, 3.0 / 8.0, 2.0 / 8.0))
                .abs()
                .max_element()
                < 1e-6
        {
            c + Color::new(0.4, 0.0, 0.0, 0.0)
        } else {
            c
        }
    };
    let b = quad_scene(8, bump).hardware_bounds();
    assert!((b.cell - 0.1).abs() < 1e-6, "{b:?}");
}

#[test]
fn corrections_past_one_count_as_clamped() {
    // c10 + c01 - c00 = 0.9 + 0.9 - 0.2 = 1.6 on the diagonal of an R = 1 face: clamped by 0.6.
    let b = quad_scene(1, |s| {
        let v = if s.position.x < -0.5 && s.position.y < -0.5 {
            0.2
        } else {
            0.9
        };
        Color::new(v, v, v, 1.0)
    })
    .hardware_bounds();
    assert_eq!(b.cell, 0.0, "R = 1 has no square of four samples");
    assert!((b.unorm_clamp - 0.15).abs() < 1e-6, "{b:?}");
}

#[test]
fn the_canonical_checker_is_bounded_by_its_own_colors() {
    let b = scene::canonical("triangle-r8-checker")
        .unwrap()
        .hardware_bounds();
    // Colors in [0, 1]: never more than the textbook 1/2, and far from 0 on a checker.
    assert!(b.cell > 0.1 && b.cell <= 0.5, "{b:?}");
}
