use glam::{DMat4, DVec3, Vec3};
use meshcolors::Error;
use meshcolors_conformance::Camera;
use meshcolors_conformance::raster::{rasterize, rasterize_with};

fn coverage(positions: &[Vec3], faces: &[[u32; 3]], vp: &DMat4, w: u32, h: u32) -> Vec<u32> {
    let mut count = vec![0u32; (w * h) as usize];
    rasterize_with(positions, faces, vp, w, h, |x, y, _| {
        count[(y * w + x) as usize] += 1
    })
    .unwrap();
    count
}

#[test]
fn full_screen_quad_covers_every_pixel_once() {
    // Identity view-projection: positions are clip coordinates. The quad's diagonal passes
    // exactly through pixel centres when the image is square, which exercises the fill rule.
    let p = [
        Vec3::new(-1.0, -1.0, 0.5),
        Vec3::new(1.0, -1.0, 0.5),
        Vec3::new(1.0, 1.0, 0.5),
        Vec3::new(-1.0, 1.0, 0.5),
    ];
    for (w, h) in [(64, 64), (37, 23), (1, 1), (256, 3)] {
        for faces in [
            [[0, 1, 2], [0, 2, 3]],
            [[0, 2, 1], [3, 2, 0]],
            [[1, 3, 0], [1, 2, 3]],
        ] {
            let c = coverage(&p, &faces, &DMat4::IDENTITY, w, h);
            assert!(c.iter().all(|&n| n == 1), "{w}x{h} {faces:?}: {c:?}");
        }
    }
}

#[test]
fn fan_with_mixed_winding_has_no_gaps_or_double_coverage() {
    // A convex 11-gon around an off-centre point, vertices not on any sub-pixel grid, every
    // other triangle wound the other way.
    let n = 11;
    let (w, h) = (97u32, 71u32);
    let centre = Vec3::new(0.13, -0.07, 0.5);
    let mut p = vec![centre];
    for k in 0..n {
        let a = k as f32 / n as f32 * std::f32::consts::TAU + 0.3;
        p.push(Vec3::new(
            0.83 * a.cos() + 0.011,
            0.77 * a.sin() - 0.007,
            0.5,
        ));
    }
    let faces: Vec<[u32; 3]> = (0..n as u32)
        .map(|k| {
            let (a, b) = (1 + k, 1 + (k + 1) % n as u32);
            if k % 2 == 0 { [0, a, b] } else { [0, b, a] }
        })
        .collect();
    let c = coverage(&p, &faces, &DMat4::IDENTITY, w, h);
    assert!(c.iter().all(|&k| k <= 1), "double coverage");
    // Every pixel centre well inside the polygon is covered.
    let screen: Vec<(f64, f64)> = p[1..]
        .iter()
        .map(|v| {
            (
                (f64::from(v.x) * 0.5 + 0.5) * f64::from(w),
                (0.5 - f64::from(v.y) * 0.5) * f64::from(h),
            )
        })
        .collect();
    let mut inside = 0;
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let deep = (0..n).all(|k| {
                let (a, b) = (screen[k], screen[(k + 1) % n]);
                let cross = (b.0 - a.0) * (py - a.1) - (b.1 - a.1) * (px - a.0);
                let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                // Counter-clockwise in NDC is clockwise on the y-down screen: cross < 0 inside.
                -cross / len > 0.01
            });
            if deep {
                inside += 1;
                assert_eq!(c[(y * w + x) as usize], 1, "gap at ({x}, {y})");
            }
        }
    }
    assert!(inside > 2000, "the polygon covers {inside} pixels");
}

#[test]
fn perspective_grid_covers_the_screen_exactly_once() {
    // A 9 x 7 grid of quads in a plane, larger than the view, seen at an angle.
    let (nx, ny) = (9u32, 7u32);
    let mut p = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            p.push(Vec3::new(
                -6.0 + 12.0 * i as f32 / nx as f32,
                -6.0 + 12.0 * j as f32 / ny as f32,
                0.0,
            ));
        }
    }
    let mut faces = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let a = j * (nx + 1) + i;
            let (b, c, d) = (a + 1, a + nx + 1, a + nx + 2);
            faces.push([a, b, d]);
            faces.push([a, d, c]);
        }
    }
    let cam = Camera {
        eye: Vec3::new(0.3, -0.4, 2.0),
        target: Vec3::new(0.0, 0.2, 0.0),
        up: Vec3::Y,
        fov_y_degrees: 50.0,
        width: 120,
        height: 90,
        near: 0.1,
        far: 10.0,
    };
    let c = coverage(&p, &faces, &cam.view_proj(), cam.width, cam.height);
    assert!(c.iter().all(|&k| k == 1));
}

fn triangle_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.4, 0.3, 2.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 60.0,
        width: 128,
        height: 96,
        near: 0.1,
        far: 10.0,
    }
}

#[test]
fn barycentrics_are_perspective_correct() {
    // A tilted triangle: the point the barycentrics name must project to the pixel centre.
    let p = [
        Vec3::new(-1.0, -0.8, -0.5),
        Vec3::new(1.2, -0.6, 0.4),
        Vec3::new(-0.2, 1.0, -1.2),
    ];
    let cam = triangle_camera();
    let vp = cam.view_proj();
    let gb = rasterize(&p, &[[0, 1, 2]], &vp, cam.width, cam.height).unwrap();
    assert!(gb.covered() > 2000);
    let mut worst = 0f64;
    for (n, f) in gb.pixels.iter().enumerate() {
        let Some(f) = f else { continue };
        let b = f.bary.map(f64::from);
        assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-6);
        let world: DVec3 = p
            .iter()
            .zip(b)
            .map(|(v, w)| v.as_dvec3() * w)
            .fold(DVec3::ZERO, |a, x| a + x);
        let c = vp * world.extend(1.0);
        let sx = (c.x / c.w * 0.5 + 0.5) * f64::from(cam.width);
        let sy = (0.5 - c.y / c.w * 0.5) * f64::from(cam.height);
        let (x, y) = (
            (n as u32 % cam.width) as f64 + 0.5,
            (n as u32 / cam.width) as f64 + 0.5,
        );
        worst = worst.max((sx - x).abs().max((sy - y).abs()));
    }
    // Vertices are snapped to 1/256 pixel and weights rounded to f32.
    assert!(worst < 0.01, "reprojection error {worst} px");
}

#[test]
fn depth_test_keeps_the_nearer_face_in_any_order() {
    let cam = triangle_camera();
    let vp = cam.view_proj();
    let near = [
        Vec3::new(-1.0, -1.0, 0.5),
        Vec3::new(1.0, -1.0, 0.5),
        Vec3::new(0.0, 1.0, 0.5),
    ];
    let far = near.map(|v| v - Vec3::new(0.0, 0.0, 1.0));
    let mut p = near.to_vec();
    p.extend_from_slice(&far);
    for faces in [[[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]] {
        let gb = rasterize(&p, &faces, &vp, cam.width, cam.height).unwrap();
        let near_face = faces.iter().position(|f| f[0] == 0).unwrap() as u32;
        let centre = gb.pixels[(48 * cam.width + 64) as usize].unwrap();
        assert_eq!(centre.face, near_face);
        assert!(centre.depth > 0.0 && centre.depth < 1.0);
    }
}

#[test]
fn triangles_in_front_of_the_near_plane_are_dropped_and_counted() {
    let cam = triangle_camera();
    let p = [
        Vec3::new(-1.0, -1.0, 3.0),
        Vec3::new(1.0, -1.0, 3.0),
        Vec3::new(0.0, 1.0, 3.0),
    ];
    let gb = rasterize(&p, &[[0, 1, 2]], &cam.view_proj(), cam.width, cam.height).unwrap();
    assert_eq!(gb.covered(), 0);
    assert_eq!(gb.stats.culled_near, 1);
    let flat = [Vec3::ZERO, Vec3::X, Vec3::X];
    let gb = rasterize(&flat, &[[0, 1, 2]], &cam.view_proj(), cam.width, cam.height).unwrap();
    assert_eq!(gb.stats.culled_degenerate, 1);
}

#[test]
fn bad_input_is_a_typed_error() {
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let vp = DMat4::IDENTITY;
    assert_eq!(
        rasterize(&p, &[[0, 1, 3]], &vp, 8, 8).unwrap_err(),
        Error::VertexOutOfRange {
            face: 0,
            vertex: 3,
            vertex_count: 3
        }
    );
    assert!(matches!(
        rasterize(&p, &[[0, 1, 2]], &vp, 0, 8),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        rasterize(&p, &[[0, 1, 2]], &vp, 8, 100_000),
        Err(Error::TooLarge { .. })
    ));
}

#[test]
fn edge_mask_marks_pixels_next_to_a_face_change() {
    let p = [
        Vec3::new(-1.0, -1.0, 0.5),
        Vec3::new(1.0, -1.0, 0.5),
        Vec3::new(1.0, 1.0, 0.5),
        Vec3::new(-1.0, 1.0, 0.5),
    ];
    let gb = rasterize(&p, &[[0, 1, 2], [0, 2, 3]], &DMat4::IDENTITY, 16, 16).unwrap();
    let m = gb.edge_mask();
    // The diagonal runs from the bottom-left to the top-right corner, through the centres of
    // the pixels with x + y = 15; the fill rule gives them to one of the two faces.
    let face = |x: u32, y: u32| gb.pixels[(y * 16 + x) as usize].unwrap().face;
    let ties_to_lower_right = face(7, 8) == face(15, 15);
    let range = if ties_to_lower_right { -2..=1 } else { -1..=2 };
    for y in 0..16u32 {
        for x in 0..16u32 {
            let d = (x + y) as i32 - 15;
            let expect = range.contains(&d);
            assert_eq!(m[(y * 16 + x) as usize], expect, "({x}, {y}) d={d}");
        }
    }
}
