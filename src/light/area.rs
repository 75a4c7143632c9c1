//! Area lights: the emissive triangles and spheres of the scene, each with
//! the constant radiance of its material, on one side (the geometric
//! normal's) or both. A shape samples a point as seen from the reference
//! point ([`super::triangle`]: by solid angle or by area; [`super::sphere`]: in the
//! cone it subtends); here that point becomes a [`LightSample`].

use std::f32::consts::PI;

use glam::{Vec2, Vec3A};

use super::{LightSample, ShadowEnd, SphereLight, TriangleLight};
use crate::color::luminance;

/// The geometry of an area light, in world space.
#[derive(Debug, Clone, Copy)]
pub enum AreaShape {
    Triangle(TriangleLight),
    Sphere(SphereLight),
}

/// An emissive shape: its geometry, its radiance and its sidedness.
#[derive(Debug, Clone, Copy)]
pub struct AreaLight {
    pub shape: AreaShape,
    pub radiance: Vec3A,
    pub two_sided: bool,
}

impl AreaLight {
    pub fn area(&self) -> f32 {
        match self.shape {
            AreaShape::Triangle(t) => t.area,
            AreaShape::Sphere(s) => s.area(),
        }
    }

    /// Emitted power (luminance of radiant flux): pi * A * L, twice for two-sided emitters.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        PI * self.area() * luminance(self.radiance) * sides
    }

    /// Radiance leaving the light's surface (geometric normal `ng`) towards `wo`.
    #[inline]
    pub fn radiance(&self, ng: Vec3A, wo: Vec3A) -> Vec3A {
        if self.two_sided || ng.dot(wo) > 0.0 {
            self.radiance
        } else {
            Vec3A::ZERO
        }
    }

    /// Samples a point on the light as seen from `p_ref`; density without selection probability.
    // always inlined into the light sampler, as before the light interface:
    // called, the Cornell box renders 5 to 10 % slower
    #[inline(always)]
    pub(super) fn sample(&self, p_ref: Vec3A, u: Vec2) -> Option<LightSample> {
        let (p, n, pdf) = match &self.shape {
            // every point of a triangle faces `p_ref` or none does: a
            // one-sided triangle seen from behind need not be sampled
            AreaShape::Triangle(t) if !self.two_sided && t.n.dot(t.p0 - p_ref) >= 0.0 => {
                return None;
            }
            AreaShape::Triangle(t) => t.sample(p_ref, u),
            AreaShape::Sphere(s) => s.sample(p_ref, u),
        };
        let d = p - p_ref;
        // the side is read off d, not wi: a shadow ray towards the light needs
        // only the facing normal, so it need not wait for the normalization
        let facing = n.dot(d) < 0.0;
        if !(pdf > 0.0 && pdf.is_finite() && (facing || self.two_sided)) {
            return None;
        }
        Some(LightSample {
            wi: d.normalize(),
            end: ShadowEnd::Point {
                p,
                n: if facing { n } else { -n },
            },
            li: self.radiance,
            falloff: 1.0,
            pdf,
        })
    }

    /// Density (without selection probability) of sampling the point `p_light`
    /// (normal `n_light`) from `p_ref` with [`AreaLight::sample`].
    #[inline]
    pub(super) fn pdf(&self, p_ref: Vec3A, p_light: Vec3A, n_light: Vec3A) -> f32 {
        match &self.shape {
            AreaShape::Triangle(t) => t.pdf(p_ref, p_light, n_light),
            AreaShape::Sphere(s) => s.pdf(p_ref, p_light, n_light),
        }
    }
}
