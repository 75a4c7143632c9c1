//! BSDFs in the local shading frame (z = shading normal), pbrt-v4 style:
//! `eval` returns f(wo, wi) **without** the cosine, `sample` draws wi and returns
//! its pdf and the weight f·cos/pdf, `pdf` returns the density `sample` uses.
//! All three must agree; the chi-square and consistency tests check that.
//!
//! Directions point away from the surface; `wo` is towards the viewer and must be
//! in the upper hemisphere (the integrator flips the frame to make it so).
//! These are reflection-only BRDFs: wi below the surface gives f = 0, pdf = 0.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3A};

use crate::phong::PhongBrdf;
use crate::sampling::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};

/// A direction drawn by [`Bsdf::sample`].
#[derive(Debug, Clone, Copy)]
pub struct BsdfSample {
    /// Sampled incident direction, local frame.
    pub wi: Vec3A,
    /// f(wo, wi), without the cosine.
    pub f: Vec3A,
    /// Solid-angle density of `wi`, the same value `pdf(wo, wi)` returns.
    pub pdf: f32,
    /// f·cos(theta_i)/pdf, the throughput multiplier.
    pub weight: Vec3A,
}

/// A BSDF evaluated at one surface point (textures already looked up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// Lambert: f = albedo / pi, sampled cosine-weighted.
    Lambert { albedo: Vec3A },
    /// Diffuse + glossy lobe of the Phong family (normalized Phong, normalized
    /// Blinn-Phong, and the lecture's classic models); see [`crate::phong`].
    Phong(PhongBrdf),
}

impl Bsdf {
    /// f(wo, wi) without the cosine factor.
    #[inline]
    pub fn eval(&self, wo: Vec3A, wi: Vec3A) -> Vec3A {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3A::ZERO;
        }
        match *self {
            Bsdf::Lambert { albedo } => albedo * FRAC_1_PI,
            Bsdf::Phong(ref p) => p.eval(wo, wi),
        }
    }

    /// Solid-angle density with which [`Bsdf::sample`] produces `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3A, wi: Vec3A) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        match *self {
            Bsdf::Lambert { .. } => cosine_hemisphere_pdf(wi.z),
            Bsdf::Phong(ref p) => p.pdf(wo, wi),
        }
    }

    /// Draws wi given `wo`; `uc` picks a lobe (unused by single-lobe BSDFs),
    /// `u` places the direction. `None` when the sample carries no energy.
    #[inline]
    pub fn sample(&self, wo: Vec3A, uc: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        match *self {
            Bsdf::Lambert { albedo } => {
                let wi = square_to_cosine_hemisphere(u);
                let pdf = cosine_hemisphere_pdf(wi.z);
                if pdf <= 0.0 {
                    return None;
                }
                // f cos / pdf = (albedo/pi) cos / (cos/pi) = albedo exactly
                Some(BsdfSample {
                    wi,
                    f: albedo * FRAC_1_PI,
                    pdf,
                    weight: albedo,
                })
            }
            Bsdf::Phong(ref p) => {
                let wi = p.sample(wo, uc, u)?;
                let pdf = p.pdf(wo, wi);
                if !(pdf > 0.0) {
                    return None;
                }
                let f = p.eval(wo, wi);
                Some(BsdfSample {
                    wi,
                    f,
                    pdf,
                    weight: f * (wi.z / pdf),
                })
            }
        }
    }

    /// The albedo shown in the albedo AOV (the diffuse colour).
    pub fn albedo(&self) -> Vec3A {
        match *self {
            Bsdf::Lambert { albedo } => albedo,
            Bsdf::Phong(ref p) => p.kd,
        }
    }

    /// The same BSDF with its diffuse colour replaced (a texture lookup).
    #[inline]
    pub fn with_diffuse(&self, kd: Vec3A) -> Self {
        match *self {
            Bsdf::Lambert { .. } => Bsdf::Lambert { albedo: kd },
            Bsdf::Phong(ref p) => Bsdf::Phong(p.with_kd(kd)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_sample_matches_eval_and_pdf() {
        let b = Bsdf::Lambert {
            albedo: Vec3A::new(0.2, 0.5, 0.9),
        };
        let wo = Vec3A::new(0.3, 0.1, 0.9).normalize();
        for i in 0..32 {
            for j in 0..32 {
                let u = Vec2::new((i as f32 + 0.5) / 32.0, (j as f32 + 0.5) / 32.0);
                let s = b.sample(wo, 0.5, u).unwrap();
                assert!((s.pdf - b.pdf(wo, s.wi)).abs() <= 1e-5 * s.pdf);
                let w = b.eval(wo, s.wi) * s.wi.z / s.pdf;
                assert!((w - s.weight).abs().max_element() < 1e-4);
            }
        }
        assert_eq!(b.eval(wo, Vec3A::new(0.0, 0.0, -1.0)), Vec3A::ZERO);
        assert_eq!(b.pdf(wo, Vec3A::new(0.0, 0.6, -0.8)), 0.0);
    }
}
