use glam::Vec3;
use meshcolors::{MeshColors, MipChain, Resolution, Topology};
use meshcolors_conformance::Camera;
use meshcolors_conformance::raster::{Derivatives, rasterize, rasterize_mode};

/// Pixel size at distance `d` for a 60 degree, 256-pixel-high view.
fn pixel_size(d: f64) -> f64 {
    2.0 * d * (30f64.to_radians()).tan() / 256.0
}

fn facing_camera(d: f32) -> Camera {
    Camera {
        eye: Vec3::new(0.0, 0.0, d),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 60.0,
        width: 256,
        height: 256,
        near: 0.1,
        far: 20.0,
    }
}

/// A right triangle facing the camera, legs `l` along +x and +y, `v0` at `(-l/2, -l/2)`.
fn triangle(l: f32) -> Vec<Vec3> {
    vec![
        Vec3::new(-l / 2.0, -l / 2.0, 0.0),
        Vec3::new(l / 2.0, -l / 2.0, 0.0),
        Vec3::new(-l / 2.0, l / 2.0, 0.0),
    ]
}

fn lods(r: u32, leg_texels: f64, d: f32) -> Vec<f32> {
    // One lattice spacing is `leg_texels`^-1 of the leg: with the leg `r` pixels long at
    // distance 2, a spacing is one pixel there.
    let l = (pixel_size(2.0) * leg_texels) as f32;
    let p = triangle(l);
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let res = Resolution::new(r).unwrap();
    let colors = MeshColors::new(topo, &[res]).unwrap();
    let chain = MipChain::build(&colors);
    let cam = facing_camera(d);
    let gb = rasterize(&p, &[[0, 1, 2]], &cam.view_proj(), 256, 256).unwrap();
    let (q, _) = gb.queries(&chain).unwrap();
    assert!(q.len() > 20, "{} pixels", q.len());
    // Footprint derivatives: b1 grows to the right, b2 grows upwards (screen y down).
    let f = gb.pixels.iter().flatten().next().unwrap();
    let s = (pixel_size(f64::from(d)) / f64::from(l)) as f32;
    assert!((f.db_dx[0] - s).abs() < 1e-4 * s && f.db_dx[1].abs() < 1e-6);
    assert!((f.db_dy[1] + s).abs() < 1e-4 * s && f.db_dy[0].abs() < 1e-6);
    q.iter().map(|q| q.lod).collect()
}

#[test]
fn one_lattice_spacing_per_pixel_is_lod_zero() {
    for l in lods(16, 16.0, 2.0) {
        assert!(l.abs() < 1e-3, "lod {l}");
    }
}

#[test]
fn lod_grows_by_one_per_halving_of_density() {
    // Twice the resolution on the same triangle: two spacings per pixel.
    for l in lods(32, 16.0, 2.0) {
        assert!((l - 1.0).abs() < 1e-3, "lod {l}");
    }
    // Twice as far: also two spacings per pixel.
    for l in lods(16, 16.0, 4.0) {
        assert!((l - 1.0).abs() < 1e-3, "lod {l}");
    }
    // A triangle 4x larger: a quarter spacing per pixel, magnified.
    for l in lods(16, 64.0, 2.0) {
        assert!((l + 2.0).abs() < 1e-3, "lod {l}");
    }
}

/// A triangle seen at a steep angle: the footprint varies across it.
fn perspective_triangle() -> ([Vec3; 3], Camera) {
    let p = [
        Vec3::new(-1.5, -1.0, 0.5),
        Vec3::new(1.5, -1.2, -2.5),
        Vec3::new(-0.5, 1.4, -1.5),
    ];
    let cam = Camera {
        eye: Vec3::new(0.5, 0.2, 2.0),
        target: Vec3::new(0.0, 0.0, -0.5),
        up: Vec3::Y,
        fov_y_degrees: 60.0,
        width: 200,
        height: 160,
        near: 0.1,
        far: 20.0,
    };
    (p, cam)
}

#[test]
fn analytic_derivatives_match_finite_differences_under_perspective() {
    let (p, cam) = perspective_triangle();
    let gb = rasterize_mode(
        &p,
        &[[0, 1, 2]],
        &cam.view_proj(),
        cam.width,
        cam.height,
        Derivatives::Analytic,
    )
    .unwrap();
    let w = cam.width as usize;
    let at = |x: usize, y: usize| gb.pixels[y * w + x];
    let mut checked = 0;
    for y in 1..cam.height as usize - 1 {
        for x in 1..w - 1 {
            let (Some(c), Some(l), Some(r), Some(u), Some(d)) = (
                at(x, y),
                at(x - 1, y),
                at(x + 1, y),
                at(x, y - 1),
                at(x, y + 1),
            ) else {
                continue;
            };
            for k in 0..2 {
                let fx = (r.bary[k + 1] - l.bary[k + 1]) / 2.0;
                let fy = (d.bary[k + 1] - u.bary[k + 1]) / 2.0;
                let scale = c.db_dx[k].abs().max(c.db_dy[k].abs()).max(1e-4);
                // Central differences of a rational function: second-order accurate.
                assert!(
                    (fx - c.db_dx[k]).abs() < 2e-2 * scale,
                    "dx {fx} vs {}",
                    c.db_dx[k]
                );
                assert!(
                    (fy - c.db_dy[k]).abs() < 2e-2 * scale,
                    "dy {fy} vs {}",
                    c.db_dy[k]
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 3000, "{checked}");
}

#[test]
fn quad_fine_derivatives_are_differences_within_the_2x2_quad() {
    let (p, cam) = perspective_triangle();
    let vp = cam.view_proj();
    let (w, h) = (cam.width, cam.height);
    let fine = rasterize(&p, &[[0, 1, 2]], &vp, w, h).unwrap();
    let same = rasterize_mode(&p, &[[0, 1, 2]], &vp, w, h, Derivatives::QuadFine).unwrap();
    assert_eq!(fine, same, "QuadFine is the default");
    let analytic = rasterize_mode(&p, &[[0, 1, 2]], &vp, w, h, Derivatives::Analytic).unwrap();
    let at = |x: u32, y: u32| fine.pixels[(y * w + x) as usize];
    let (mut inside, mut helpers, mut differs) = (0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let Some(c) = at(x, y) else { continue };
            let a = analytic.pixels[(y * w + x) as usize].unwrap();
            assert_eq!((c.bary, c.face, c.depth), (a.bary, a.face, a.depth));
            // Both partners covered: the derivative is the difference of their barycentrics
            // (each rounded to f32 once, hence the 2e-7 slack).
            let pairs = [
                (at(x & !1, y), at(x | 1, y), c.db_dx),
                (at(x, y & !1), at(x, y | 1), c.db_dy),
            ];
            for (lo, hi, d) in pairs {
                match (lo, hi) {
                    (Some(lo), Some(hi)) => {
                        for (k, dk) in d.into_iter().enumerate() {
                            let f = hi.bary[k + 1] - lo.bary[k + 1];
                            assert!((f - dk).abs() < 2e-7, "({x}, {y}): {f} vs {dk}");
                        }
                        inside += 1;
                    }
                    // A helper pixel: the face's plane extrapolated, a forward or backward
                    // one-pixel difference, within first order of the analytic derivative.
                    _ => helpers += 1,
                }
            }
            for (d, e) in [(c.db_dx, a.db_dx), (c.db_dy, a.db_dy)] {
                let scale = a.db_dx[0]
                    .abs()
                    .max(a.db_dx[1].abs())
                    .max(a.db_dy[0].abs())
                    .max(a.db_dy[1].abs());
                for k in 0..2 {
                    assert!(
                        (d[k] - e[k]).abs() < 5e-2 * scale,
                        "({x}, {y}): {} vs analytic {}",
                        d[k],
                        e[k]
                    );
                    if (d[k] - e[k]).abs() > 1e-4 * scale {
                        differs += 1;
                    }
                }
            }
        }
    }
    assert!(inside > 6000 && helpers > 100, "{inside} {helpers}");
    // Under perspective a one-pixel difference is not the derivative at the centre.
    assert!(differs > 1000, "{differs}");
}

#[test]
fn helper_pixels_extrapolate_the_face_not_the_neighbour() {
    // Two faces of a quad in one plane but with different barycentric parametrizations: on
    // pixels along their shared diagonal, a quad partner lies on the other face. Each face's
    // derivatives must be those of its own plane (the analytic ones, exactly, since the plane
    // faces the camera and the barycentrics are affine in screen space).
    let q = [
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
    ];
    let faces = [[0, 1, 2], [2, 3, 0]];
    let cam = facing_camera(3.0);
    let vp = cam.view_proj();
    let fine = rasterize(&q, &faces, &vp, 256, 256).unwrap();
    let analytic = rasterize_mode(&q, &faces, &vp, 256, 256, Derivatives::Analytic).unwrap();
    let mut mixed_quads = 0;
    for (n, (f, a)) in fine.pixels.iter().zip(&analytic.pixels).enumerate() {
        let (Some(f), Some(a)) = (f, a) else { continue };
        let (x, y) = (n as u32 % 256, n as u32 / 256);
        let partner = fine.pixels[(y * 256 + (x ^ 1)) as usize];
        if partner.is_some_and(|p| p.face != f.face) {
            mixed_quads += 1;
        }
        for k in 0..2 {
            let s = a.db_dx[k].abs().max(a.db_dy[k].abs()).max(1e-3);
            assert!((f.db_dx[k] - a.db_dx[k]).abs() < 1e-5 * s, "({x}, {y})");
            assert!((f.db_dy[k] - a.db_dy[k]).abs() < 1e-5 * s, "({x}, {y})");
        }
    }
    assert!(mixed_quads > 50, "{mixed_quads}");
}
