//! The Lambertian BRDF f = albedo / pi, sampled cosine-weighted (Malley's
//! method), so its sample weight f·cos/pdf is the albedo exactly.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3A};

use super::{BsdfFlags, BsdfModel, BsdfSample, TextureValues};
use crate::warp::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};

/// A Lambertian reflector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lambert {
    /// The directional albedo, the same at every incidence angle.
    pub albedo: Vec3A,
}

impl BsdfModel for Lambert {
    #[inline]
    fn eval(&self, _wo: Vec3A, _wi: Vec3A) -> Vec3A {
        self.albedo * FRAC_1_PI
    }

    #[inline]
    fn pdf(&self, _wo: Vec3A, wi: Vec3A) -> f32 {
        cosine_hemisphere_pdf(wi.z)
    }

    #[inline]
    fn sample(&self, _wo: Vec3A, _uc: f32, u: Vec2) -> Option<BsdfSample> {
        let wi = square_to_cosine_hemisphere(u);
        let pdf = cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        // f cos / pdf = (albedo/pi) cos / (cos/pi) = albedo exactly
        Some(BsdfSample {
            wi,
            f: self.albedo * FRAC_1_PI,
            pdf,
            weight: self.albedo,
            flags: BsdfFlags::DIFFUSE_REFLECTION,
        })
    }

    #[inline]
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION
    }

    fn diffuse(&self) -> Vec3A {
        self.albedo
    }

    #[inline]
    fn textured(&self, t: &TextureValues) -> Self {
        match t.diffuse {
            Some(kd) => Lambert {
                albedo: self.albedo * kd,
            },
            None => *self,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::Bsdf;

    #[test]
    fn lambert_sample_matches_eval_and_pdf() {
        let b = Bsdf::lambert(Vec3A::new(0.2, 0.5, 0.9));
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
