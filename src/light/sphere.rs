//! Spherical area lights, sampled uniformly in the cone they subtend from
//! the reference point (pbrt-v4 `Sphere::Sample(ctx, u)`), or uniformly by
//! area from inside. The cone pdf 1 / (2 pi (1 - cos theta_max)), and how
//! 1 - cos is kept exact for small cones, are derived in
//! [docs/theory/rendering-equation.md](../../docs/theory/rendering-equation.md#sphere-lights-the-cone-pdf).

use std::f32::consts::PI;

use glam::{Vec2, Vec3A};

use super::area_to_solid_angle;
use crate::frame::Frame;
use crate::warp::square_to_uniform_sphere;

/// An emitting sphere in world space.
#[derive(Debug, Clone, Copy)]
pub struct SphereLight {
    pub center: Vec3A,
    pub radius: f32,
}

/// 1 - cos(theta_max) of the cone a sphere subtends, from sin^2(theta_max),
/// as sin^2 / (1 + cos): the same value as 1 - sqrt(1 - sin^2), without its
/// cancellation (which loses all digits for small cones; a Taylor series
/// would need a branch, and pbrt-v4's, with its sin^2 / 2, is 1e-4 off at
/// 50 radii).
#[inline]
fn cone_one_minus_cos(sin2_max: f32) -> f32 {
    sin2_max / (1.0 + (1.0 - sin2_max).max(0.0).sqrt())
}

impl SphereLight {
    pub fn area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }

    /// True if `p` is inside (or on) the sphere, where cone sampling is undefined.
    fn contains(&self, p: Vec3A) -> bool {
        (p - self.center).length_squared() <= self.radius * self.radius * (1.0 + 1e-4)
    }

    /// A point on the sphere, its outward normal and its solid-angle density seen from `p_ref`.
    #[inline]
    pub fn sample(&self, p_ref: Vec3A, u: Vec2) -> (Vec3A, Vec3A, f32) {
        let (center, radius) = (self.center, self.radius);
        if self.contains(p_ref) {
            let n = square_to_uniform_sphere(u);
            let p = center + radius * n;
            return (p, n, area_to_solid_angle(p_ref, p, n, self.area()));
        }
        // uniform in the subtended cone: pbrt-v4 Sphere::Sample(ctx, u), with
        // 1 - cos(theta) uniform on [0, 1 - cos(theta_max)] and sin^2(theta)
        // taken from it, (1 - cos)(1 + cos), so that neither cancels in a small cone
        let dc = (center - p_ref).length();
        let sin_max = radius / dc;
        let sin2_max = sin_max * sin_max;
        let one_minus_cos_max = cone_one_minus_cos(sin2_max);
        let one_minus_cos_t = one_minus_cos_max * u.x;
        let cos_t = 1.0 - one_minus_cos_t;
        let sin2_t = one_minus_cos_t * (2.0 - one_minus_cos_t);
        let cos_a = sin2_t / sin_max + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        let w = Vec3A::new(sin_a * phi.cos(), sin_a * phi.sin(), cos_a);
        let frame = Frame::from_normal((center - p_ref) / dc);
        let n = frame.to_world(-w);
        let p = center + radius * n;
        (p, n, 1.0 / (2.0 * PI * one_minus_cos_max))
    }

    /// Density of [`SphereLight::sample`] producing `p_light` (normal `n_light`).
    #[inline]
    pub fn pdf(&self, p_ref: Vec3A, p_light: Vec3A, n_light: Vec3A) -> f32 {
        if self.contains(p_ref) {
            area_to_solid_angle(p_ref, p_light, n_light, self.area())
        } else {
            let sin2_max = self.radius * self.radius / (self.center - p_ref).length_squared();
            1.0 / (2.0 * PI * cone_one_minus_cos(sin2_max))
        }
    }
}
