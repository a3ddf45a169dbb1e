//! A perspective look-at camera.

use glam::{DMat4, DVec3, Vec3};

/// A right-handed perspective camera looking from `eye` at `target`, with the depth range of
/// wgpu and Vulkan (`z` in `[0, 1]` after the divide) and `y` up in NDC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Where the camera is.
    pub eye: Vec3,
    /// The point it looks at (at the image centre).
    pub target: Vec3,
    /// The world's up direction (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view, in degrees.
    pub fov_y_degrees: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Distance to the near plane (positive).
    pub near: f32,
    /// Distance to the far plane (greater than `near`).
    pub far: f32,
}

impl Camera {
    /// The combined projection-times-view matrix, in `f64` so that the rasterizer's setup
    /// rounds once.
    pub fn view_proj(&self) -> DMat4 {
        let aspect = f64::from(self.width) / f64::from(self.height.max(1));
        let proj = DMat4::perspective_rh(
            f64::from(self.fov_y_degrees).to_radians(),
            aspect,
            f64::from(self.near),
            f64::from(self.far),
        );
        let view = DMat4::look_at_rh(
            self.eye.as_dvec3(),
            self.target.as_dvec3(),
            self.up.as_dvec3(),
        );
        proj * view
    }

    /// [`Camera::view_proj`] in `f32`, for a GPU renderer's uniform.
    pub fn view_proj_f32(&self) -> glam::Mat4 {
        self.view_proj().as_mat4()
    }

    /// A camera that frames the axis-aligned box `[min, max]` completely, seen from direction
    /// `from` (towards the eye), with a 45 degree field of view.
    ///
    /// The eye sits at the distance where the box's bounding sphere fits the narrower field of
    /// view, so every vertex is in front of the near plane (the rasterizer does not clip).
    pub fn framing(min: Vec3, max: Vec3, from: Vec3, width: u32, height: u32) -> Camera {
        let centre = (min.as_dvec3() + max.as_dvec3()) * 0.5;
        let radius = ((max.as_dvec3() - min.as_dvec3()).length() * 0.5).max(1e-6);
        let fov_y = 45.0f64;
        let aspect = f64::from(width) / f64::from(height.max(1));
        let half_y = (fov_y.to_radians() * 0.5).tan();
        let half = half_y.min(half_y * aspect).atan();
        let distance = radius / half.sin() * 1.05;
        let dir = from.as_dvec3().try_normalize().unwrap_or(DVec3::Z);
        let eye = centre + dir * distance;
        // A view straight down the up axis would make look-at degenerate.
        let up = if dir.cross(DVec3::Y).length() < 1e-3 {
            DVec3::Z
        } else {
            DVec3::Y
        };
        Camera {
            eye: eye.as_vec3(),
            target: centre.as_vec3(),
            up: up.as_vec3(),
            fov_y_degrees: fov_y as f32,
            width,
            height,
            near: ((distance - radius * 1.02).max(distance * 1e-3)) as f32,
            far: (distance + radius * 1.02) as f32,
        }
    }
}
