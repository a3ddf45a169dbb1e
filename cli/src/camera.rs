//! The render camera: [`Camera::framing`] by default, or the user's eye, target and field of
//! view, with near and far planes around the model's bounding sphere.

use glam::{DVec3, Vec3};
use meshcolors_cpu::Camera;

use crate::fail::Failure;

/// The direction the default camera looks from (towards the eye): front, right and above.
pub(crate) const DEFAULT_FROM: Vec3 = Vec3::new(0.6, 0.45, 1.0);

/// The field of view of [`Camera::framing`], in degrees.
pub(crate) const DEFAULT_FOV: f32 = 45.0;

/// The axis-aligned bounds of `positions` (which the caller has checked are not empty).
pub(crate) fn bounds(positions: &[Vec3]) -> (Vec3, Vec3) {
    positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        })
}

/// The camera for a model with bounds `[min, max]`: exactly [`Camera::framing`] from
/// [`DEFAULT_FROM`] when none of `eye`, `target`, `fov` is given; otherwise `target` defaults
/// to the bounds' centre, `fov` to 45 degrees and `eye` to the framing distance for that
/// field of view along [`DEFAULT_FROM`] from the target.
///
/// Near and far enclose the bounding sphere as seen from the eye (the CPU rasterizer does not
/// clip: a triangle with a vertex in front of the near plane is not drawn, so an eye inside
/// the model shows only the faces wholly in front of it).
///
/// Fails (exit 2) when the eye is at the target.
pub(crate) fn camera(
    min: Vec3,
    max: Vec3,
    eye: Option<Vec3>,
    target: Option<Vec3>,
    fov: Option<f32>,
    width: u32,
    height: u32,
) -> Result<Camera, Failure> {
    if eye.is_none() && target.is_none() && fov.is_none() {
        return Ok(Camera::framing(min, max, DEFAULT_FROM, width, height));
    }
    let centre = (min.as_dvec3() + max.as_dvec3()) * 0.5;
    let radius = ((max.as_dvec3() - min.as_dvec3()).length() * 0.5).max(1e-6);
    let target = target.map_or(centre, |t| t.as_dvec3());
    let fov = f64::from(fov.unwrap_or(DEFAULT_FOV));
    let eye = match eye {
        Some(e) => e.as_dvec3(),
        None => {
            // The distance at which a sphere around the target holding the bounding sphere fits
            // the narrower field of view, as `Camera::framing` computes it.
            let aspect = f64::from(width) / f64::from(height.max(1));
            let half_y = (fov.to_radians() * 0.5).tan();
            let half = half_y.min(half_y * aspect).atan();
            let r = radius + (centre - target).length();
            let dir = DEFAULT_FROM.as_dvec3().normalize();
            target + dir * (r / half.sin() * 1.05)
        }
    };
    let view = target - eye;
    // Finite inputs give a finite length.
    if view.length() <= 0.0 {
        return Err(Failure::usage(
            "--eye",
            "the eye is at the target: no view direction",
        ));
    }
    let dir = view.normalize();
    let up = if dir.cross(DVec3::Y).length() < 1e-3 {
        DVec3::Z
    } else {
        DVec3::Y
    };
    // Depth range: the bounding sphere along the view direction.
    let d = (centre - eye).dot(dir);
    let far = (d + radius * 1.02).max(radius * 1e-2);
    let near = (d - radius * 1.02).max(far * 1e-4);
    Ok(Camera {
        eye: eye.as_vec3(),
        target: target.as_vec3(),
        up: up.as_vec3(),
        fov_y_degrees: fov as f32,
        width,
        height,
        near: near as f32,
        far: far as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_framing() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 1.0, 4.0));
        let c = camera(lo, hi, None, None, None, 640, 480).unwrap();
        assert_eq!(c, Camera::framing(lo, hi, DEFAULT_FROM, 640, 480));
    }

    #[test]
    fn an_explicit_fov_of_45_keeps_the_framing_eye() {
        let (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
        let framed = Camera::framing(lo, hi, DEFAULT_FROM, 300, 200);
        let c = camera(lo, hi, None, None, Some(45.0), 300, 200).unwrap();
        assert!((c.eye - framed.eye).length() < 1e-5);
        assert!(c.near > 0.0 && c.near < c.far);
        // Every corner of the box lies between the planes.
        for k in 0..8 {
            let p = Vec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            let depth = (p - c.eye).dot((c.target - c.eye).normalize());
            assert!(depth > c.near && depth < c.far, "{p}: {depth}");
        }
    }

    #[test]
    fn an_eye_at_the_target_is_a_usage_error() {
        let e = camera(
            Vec3::ZERO,
            Vec3::ONE,
            Some(Vec3::splat(0.5)),
            None,
            None,
            8,
            8,
        )
        .unwrap_err();
        assert_eq!(e.exit.code(), 2);
    }
}
