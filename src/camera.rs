//! Pinhole camera with a horizontal field of view (Mitsuba's `fov_axis = "x"`).

use glam::{Mat4, Vec3, Vec3A};

/// A pinhole camera. Image rows go down, columns go right; pixel (x, y) covers
/// film coordinates [x, x+1) x [y, y+1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub position: Vec3A,
    /// Unit vectors of the camera frame in world space: `forward` looks into the
    /// scene, `right` and `up` span the image plane.
    pub forward: Vec3A,
    pub right: Vec3A,
    pub up: Vec3A,
    /// Horizontal field of view in degrees.
    pub fov_x: f32,
    pub width: u32,
    pub height: u32,
    /// tan(fov_x / 2) and the same for the vertical axis.
    tan_half_x: f32,
    tan_half_y: f32,
}

impl Camera {
    /// Builds a camera looking from `position` at `look_at`. Errors if the frame
    /// is degenerate or the field of view is outside (0, 180) degrees.
    pub fn look_at(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        fov_x: f32,
        width: u32,
        height: u32,
    ) -> Result<Self, String> {
        if !(fov_x > 0.0 && fov_x < 180.0) {
            return Err(format!("fov must be in (0, 180) degrees, got {fov_x}"));
        }
        if width == 0 || height == 0 {
            return Err(format!(
                "resolution must be at least [1, 1], got [{width}, {height}]"
            ));
        }
        let forward = (look_at - position).normalize_or_zero();
        if forward == Vec3::ZERO {
            return Err("position and look_at are the same point".into());
        }
        let right = forward.cross(up).normalize_or_zero();
        if right == Vec3::ZERO || !right.is_finite() {
            return Err("up is parallel to the viewing direction (or zero)".into());
        }
        let true_up = right.cross(forward);
        let tan_half_x = (fov_x.to_radians() * 0.5).tan();
        Ok(Self {
            position: position.into(),
            forward: forward.into(),
            right: right.into(),
            up: true_up.into(),
            fov_x,
            width,
            height,
            tan_half_x,
            tan_half_y: tan_half_x * height as f32 / width as f32,
        })
    }

    /// The same camera with another resolution and the same horizontal field of view.
    pub(crate) fn with_resolution(&self, width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            tan_half_y: self.tan_half_x * height as f32 / width as f32,
            ..*self
        }
    }

    /// World-space unit direction through film point (fx, fy) in pixels.
    #[inline]
    pub fn direction(&self, fx: f32, fy: f32) -> Vec3A {
        let sx = (2.0 * fx / self.width as f32 - 1.0) * self.tan_half_x;
        let sy = (1.0 - 2.0 * fy / self.height as f32) * self.tan_half_y;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }

    /// Vertical field of view in radians (for a projection matrix).
    pub(crate) fn fov_y_radians(&self) -> f32 {
        2.0 * self.tan_half_y.atan()
    }

    /// World-to-eye (view) matrix, right-handed, camera looking down -Z.
    pub fn view_matrix(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(
            self.position.into(),
            (self.position + self.forward).into(),
            self.up.into(),
        )
    }
}
