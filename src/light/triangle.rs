//! Triangle area lights, sampled uniformly by area (Heitz's low-distortion
//! square-to-triangle map); the area density converts to solid angle at the
//! reference point ([docs/theory/rendering-equation.md](../../docs/theory/rendering-equation.md#area-to-solid-angle-conversion)).

use glam::{Vec2, Vec3A};

use super::area_to_solid_angle;
use crate::warp::square_to_triangle;

/// An emitting triangle in world space: p = p0 + b1 e1 + b2 e2.
#[derive(Debug, Clone, Copy)]
pub struct TriangleLight {
    pub p0: Vec3A,
    pub e1: Vec3A,
    pub e2: Vec3A,
    /// The unit winding normal.
    pub n: Vec3A,
    pub area: f32,
}

impl TriangleLight {
    /// A point on the triangle, its normal and its solid-angle density seen from `p_ref`.
    #[inline]
    pub fn sample(&self, p_ref: Vec3A, u: Vec2) -> (Vec3A, Vec3A, f32) {
        let b = square_to_triangle(u);
        let p = self.p0 + b.x * self.e1 + b.y * self.e2;
        (p, self.n, area_to_solid_angle(p_ref, p, self.n, self.area))
    }

    /// Density of [`TriangleLight::sample`] producing `p_light` (normal `n_light`).
    #[inline]
    pub fn pdf(&self, p_ref: Vec3A, p_light: Vec3A, n_light: Vec3A) -> f32 {
        area_to_solid_angle(p_ref, p_light, n_light, self.area)
    }
}
