//! The Phong family of glossy BRDFs (derivations in
//! [docs/theory/phong.md](../../docs/theory/phong.md)): a Lambertian lobe `kd/pi` plus one glossy
//! lobe, in the local shading frame (z = normal), with `wo` towards the viewer.
//!
//! | model | glossy lobe f_s (without cosine) | physical? |
//! |---|---|---|
//! | [`PhongModel::Phong`] | ks (n+2)/(2 pi) cos^n(alpha) | yes (Lafortune and Willems 1994; Lewis 1994) |
//! | [`PhongModel::BlinnPhong`] | ks C(n) cos^n(theta_h), C(n) = (n+2)(n+4) / (8 pi (2^(-n/2) + n)) | yes (Giesen 2009 factor) |
//! | [`PhongModel::PhongClassic`] | ks cos^n(alpha) / cos(theta_i) | no: not reciprocal, not energy conserving |
//! | [`PhongModel::BlinnPhongClassic`] | ks cos^n(theta_h) / cos(theta_i) | no: not reciprocal, not energy conserving |
//!
//! alpha is the angle between wi and the mirror direction of wo about the normal,
//! theta_h the angle between the half vector (wo + wi)/|wo + wi| and the normal.
//! The classic models are the lecture's terms `ks max(v.r, 0)^n` and
//! `ks max(n.h, 0)^n` read as BRDFs: they give the reflected radiance per unit
//! incident radiance *without* the cosine of the light direction, so
//! f = term / cos(theta_i).
//!
//! Sampling (Lafortune and Willems 1994; Mitsuba 0.6 `phong.cpp`): the lobe is
//! chosen with probability proportional to the luminance of kd and ks; the Phong
//! lobes draw wi about the mirror direction with cos(alpha) = u^(1/(n+1)), pdf
//! (n+1)/(2 pi) cos^n(alpha); the Blinn lobes draw the half vector the same way
//! about the normal, pdf_h / (4 wo.h) in wi. Directions that land below the
//! surface carry no energy and are rejected; the pdf is *not* renormalized for
//! them, so `pdf()` integrates to less than 1 over the hemisphere by exactly the
//! rejected fraction. `pdf()` is always the mixture density.

use std::f32::consts::{FRAC_1_PI, PI};

use glam::{Vec2, Vec3A};

use super::{BsdfFlags, BsdfModel, BsdfSample, TextureValues};
use crate::color::luminance;
use crate::frame::Frame;
use crate::warp::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};

/// Which glossy lobe a [`PhongBrdf`] has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhongModel {
    /// Normalized (modified) Phong, `type = "phong"`.
    Phong,
    /// The lecture's Phong term as a BRDF, `type = "phong_classic"`.
    PhongClassic,
    /// Normalized Blinn-Phong with Giesen's exact normal-incidence factor, `type = "blinn_phong"`.
    BlinnPhong,
    /// The lecture's Blinn-Phong term as a BRDF, `type = "blinn_phong_classic"`.
    BlinnPhongClassic,
}

impl PhongModel {
    /// The scene-file `type` of this model.
    pub fn type_name(self) -> &'static str {
        match self {
            PhongModel::Phong => "phong",
            PhongModel::PhongClassic => "phong_classic",
            PhongModel::BlinnPhong => "blinn_phong",
            PhongModel::BlinnPhongClassic => "blinn_phong_classic",
        }
    }

    /// True for the two models that are normalized, reciprocal and energy
    /// conserving when kd + ks <= 1.
    pub(crate) fn is_physical(self) -> bool {
        matches!(self, PhongModel::Phong | PhongModel::BlinnPhong)
    }

    fn uses_half_vector(self) -> bool {
        matches!(self, PhongModel::BlinnPhong | PhongModel::BlinnPhongClassic)
    }

    /// Normalization factor of the glossy lobe for exponent n.
    pub(crate) fn normalization(self, n: f32) -> f32 {
        match self {
            // (n+2)/(2 pi): integral of cos^n(theta) cos(theta) over the hemisphere is 2 pi/(n+2)
            PhongModel::Phong => (n + 2.0) / (2.0 * PI),
            PhongModel::BlinnPhong => blinn_phong_normalization(n),
            PhongModel::PhongClassic | PhongModel::BlinnPhongClassic => 1.0,
        }
    }
}

/// Giesen (2009), "Derivation of Phong and Blinn-Phong BRDF normalization
/// factors": (n+2)(n+4) / (8 pi (2^(-n/2) + n)) makes the normal-incidence
/// albedo of cos^n(theta_h) exactly 1. Unlike the common (n+8)/(8 pi), it never
/// overshoots (that one gives 1.075 at n = 10).
pub(crate) fn blinn_phong_normalization(n: f32) -> f32 {
    blinn_phong_normalization_f64(n as f64) as f32
}

/// [`blinn_phong_normalization`] in f64 (for the albedo quadrature).
pub(crate) fn blinn_phong_normalization_f64(n: f64) -> f64 {
    (n + 2.0) * (n + 4.0) / (8.0 * std::f64::consts::PI * ((-n / 2.0).exp2() + n))
}

/// A diffuse + glossy BRDF of the Phong family with its sampling weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhongBrdf {
    pub kd: Vec3A,
    pub ks: Vec3A,
    /// The exponent n >= 0 (`shininess`).
    pub exponent: f32,
    pub model: PhongModel,
    /// ks times the lobe's normalization factor.
    ks_norm: Vec3A,
    /// Probability of sampling the glossy lobe: lum(ks) / (lum(kd) + lum(ks)).
    glossy_prob: f32,
}

/// cos^n(x) for x > 0, and 0 otherwise (0^0 counts as 1 only for x > 0).
#[inline]
fn pow_lobe(c: f32, n: f32) -> f32 {
    if c > 0.0 { c.powf(n) } else { 0.0 }
}

/// Mirror direction of `w` about the local normal +z.
#[inline]
fn reflect_z(w: Vec3A) -> Vec3A {
    Vec3A::new(-w.x, -w.y, w.z)
}

/// Direction about +z with cos(theta) = u.x^(1/(n+1)): density (n+1)/(2 pi) cos^n(theta).
#[inline]
fn sample_power_cosine(u: Vec2, n: f32) -> Vec3A {
    // cos = exp(ln(u)/(n+1)); 1 - cos^2 through expm1 keeps precision for large n
    let l = u.x.max(f32::MIN_POSITIVE).ln() / (n + 1.0);
    let cos_t = l.exp();
    let sin_t = (-(2.0 * l).exp_m1()).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3A::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
}

/// The density of [`sample_power_cosine`] at cos(theta) = `cos_t`.
#[inline]
fn power_cosine_pdf(cos_t: f32, n: f32) -> f32 {
    power_cosine_density(pow_lobe(cos_t, n), n)
}

/// (n+1)/(2 pi) times `pow` = cos^n(theta): the density from the power
/// `eval` needs too.
#[inline]
fn power_cosine_density(pow: f32, n: f32) -> f32 {
    (n + 1.0) * (0.5 * FRAC_1_PI) * pow
}

impl PhongBrdf {
    pub fn new(kd: Vec3A, ks: Vec3A, exponent: f32, model: PhongModel) -> Self {
        let (ld, ls) = (luminance(kd), luminance(ks));
        let glossy_prob = if ld + ls > 0.0 { ls / (ld + ls) } else { 0.0 };
        Self {
            kd,
            ks,
            exponent,
            model,
            ks_norm: ks * model.normalization(exponent),
            glossy_prob,
        }
    }

    /// The glossy lobe's cosine (alpha or theta_h); both directions above the surface.
    #[inline]
    fn lobe_cos(&self, wo: Vec3A, wi: Vec3A) -> f32 {
        if self.model.uses_half_vector() {
            (wo + wi).normalize_or_zero().z
        } else {
            wi.dot(reflect_z(wo))
        }
    }

    /// Density of the glossy lobe's sampling routine at wi (above the surface).
    #[inline]
    fn glossy_pdf(&self, wo: Vec3A, wi: Vec3A) -> f32 {
        if self.model.uses_half_vector() {
            let h = (wo + wi).normalize_or_zero();
            let wo_h = wo.dot(h);
            if wo_h <= 0.0 {
                return 0.0;
            }
            power_cosine_pdf(h.z, self.exponent) / (4.0 * wo_h)
        } else {
            power_cosine_pdf(wi.dot(reflect_z(wo)), self.exponent)
        }
    }

    /// The glossy lobe's cos^n and the density of sampling it at (wo, wi),
    /// from one power: the values of `lobe_cos` + `pow_lobe` and of
    /// `glossy_pdf`, to the bit.
    #[inline]
    fn glossy_lobe(&self, wo: Vec3A, wi: Vec3A) -> (f32, f32) {
        let n = self.exponent;
        if self.model.uses_half_vector() {
            let h = (wo + wi).normalize_or_zero();
            let lobe = pow_lobe(h.z, n);
            let wo_h = wo.dot(h);
            let pdf = if wo_h <= 0.0 {
                0.0
            } else {
                power_cosine_density(lobe, n) / (4.0 * wo_h)
            };
            (lobe, pdf)
        } else {
            let lobe = pow_lobe(wi.dot(reflect_z(wo)), n);
            (lobe, power_cosine_density(lobe, n))
        }
    }

    /// The model with another diffuse colour; the glossy lobe's
    /// normalization stands, only the lobe choice follows kd.
    #[inline]
    fn with_kd(&self, kd: Vec3A) -> Self {
        let (ld, ls) = (luminance(kd), luminance(self.ks));
        Self {
            kd,
            glossy_prob: if ld + ls > 0.0 { ls / (ld + ls) } else { 0.0 },
            ..*self
        }
    }

    /// Draws wi: `uc` chooses the lobe, `u` the direction. `None` if the
    /// direction is below the surface (no energy).
    #[inline]
    fn sample_direction(&self, wo: Vec3A, uc: f32, u: Vec2) -> Option<(Vec3A, bool)> {
        let glossy = uc < self.glossy_prob;
        let wi = if glossy {
            let local = sample_power_cosine(u, self.exponent);
            if self.model.uses_half_vector() {
                let h = local;
                let wo_h = wo.dot(h);
                if wo_h <= 0.0 {
                    return None;
                }
                2.0 * wo_h * h - wo
            } else {
                Frame::from_normal(reflect_z(wo)).to_world(local)
            }
        } else {
            square_to_cosine_hemisphere(u)
        };
        (wi.z > 0.0).then_some((wi, glossy))
    }
}

impl BsdfModel for PhongBrdf {
    /// f(wo, wi) without the cosine; both directions must be above the surface.
    #[inline]
    fn eval(&self, wo: Vec3A, wi: Vec3A) -> Vec3A {
        let mut lobe = pow_lobe(self.lobe_cos(wo, wi), self.exponent);
        if !self.model.is_physical() {
            lobe /= wi.z;
        }
        self.kd * FRAC_1_PI + self.ks_norm * lobe
    }

    /// Mixture density of the sampling routine (both directions above the surface).
    #[inline]
    fn pdf(&self, wo: Vec3A, wi: Vec3A) -> f32 {
        let p = self.glossy_prob;
        let glossy = if p > 0.0 {
            self.glossy_pdf(wo, wi)
        } else {
            0.0
        };
        p * glossy + (1.0 - p) * cosine_hemisphere_pdf(wi.z)
    }

    #[inline]
    fn sample(&self, wo: Vec3A, uc: f32, u: Vec2) -> Option<BsdfSample> {
        let (wi, glossy) = self.sample_direction(wo, uc, u)?;
        let (f, pdf) = self.eval_pdf(wo, wi);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample {
            wi,
            f,
            pdf,
            weight: f * (wi.z / pdf),
            flags: if glossy {
                BsdfFlags::GLOSSY_REFLECTION
            } else {
                BsdfFlags::DIFFUSE_REFLECTION
            },
        })
    }

    #[inline]
    fn eval_pdf(&self, wo: Vec3A, wi: Vec3A) -> (Vec3A, f32) {
        let (lobe, glossy_pdf) = self.glossy_lobe(wo, wi);
        let lobe = if self.model.is_physical() {
            lobe
        } else {
            lobe / wi.z
        };
        let p = self.glossy_prob;
        let glossy = if p > 0.0 { glossy_pdf } else { 0.0 };
        (
            self.kd * FRAC_1_PI + self.ks_norm * lobe,
            p * glossy + (1.0 - p) * cosine_hemisphere_pdf(wi.z),
        )
    }

    #[inline]
    fn flags(&self) -> BsdfFlags {
        let mut flags = BsdfFlags::REFLECTION;
        if self.kd != Vec3A::ZERO {
            flags = flags | BsdfFlags::DIFFUSE;
        }
        if self.ks != Vec3A::ZERO {
            flags = flags | BsdfFlags::GLOSSY;
        }
        flags
    }

    fn diffuse(&self) -> Vec3A {
        self.kd
    }

    #[inline]
    fn textured(&self, t: &TextureValues) -> Self {
        if t.specular.is_none() && t.exponent.is_none() {
            return match t.diffuse {
                Some(kd) => self.with_kd(self.kd * kd),
                None => *self,
            };
        }
        PhongBrdf::new(
            t.diffuse.map_or(self.kd, |k| self.kd * k),
            t.specular.map_or(self.ks, |k| self.ks * k),
            t.exponent.map_or(self.exponent, |e| self.exponent * e),
            self.model,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn giesen_factor_limits() {
        // n = 0: (2)(4)/(8 pi (1 + 0)) = 1/pi, the Lambertian value
        assert!((blinn_phong_normalization(0.0) - FRAC_1_PI).abs() < 1e-6);
        // large n: tends to (n+6)/(8 pi)
        let n = 1.0e4f32;
        let r = blinn_phong_normalization(n) / ((n + 6.0) / (8.0 * PI));
        assert!((r - 1.0).abs() < 1e-3, "{r}");
    }

    const MODELS: [PhongModel; 4] = [
        PhongModel::Phong,
        PhongModel::PhongClassic,
        PhongModel::BlinnPhong,
        PhongModel::BlinnPhongClassic,
    ];

    /// A lobe of probability 0 is never drawn, and one of probability 1
    /// always: the lobe choice is `uc < glossy_prob` over uc in [0, 1), so
    /// its frequency is the probability the mixture pdf divides by, also at
    /// uc = 0 (a `<=` there drew the glossy lobe of a material without one).
    #[test]
    fn the_lobe_choice_has_the_mixture_probability_at_its_ends() {
        let wo = Vec3A::new(0.3, 0.2, 0.9).normalize();
        let u = Vec2::new(0.37, 0.81);
        for model in MODELS {
            let diffuse_only = PhongBrdf::new(Vec3A::splat(0.5), Vec3A::ZERO, 20.0, model);
            let s = diffuse_only.sample(wo, 0.0, u).unwrap();
            assert_eq!(s.wi, square_to_cosine_hemisphere(u), "{model:?}: uc = 0");
            let glossy_only = PhongBrdf::new(Vec3A::ZERO, Vec3A::splat(0.5), 20.0, model);
            let s = glossy_only.sample(wo, crate::warp::ONE_MINUS_EPSILON, u);
            assert!(
                s.is_none_or(|s| s.wi != square_to_cosine_hemisphere(u)),
                "{model:?}: uc just below 1 draws the glossy lobe"
            );
        }
    }

    /// No sample carries a weight that is not finite, at the corners of the
    /// sample square, for lobes down to n = 0, with and without a diffuse
    /// part, from grazing to normal incidence: a direction whose density
    /// rounds to 0 is refused, not divided by.
    #[test]
    fn sample_weights_are_finite_at_the_edges_of_the_sample_square() {
        let edges = [
            0.0f32,
            1e-30,
            1e-7,
            0.5,
            1.0 - 1e-7,
            crate::warp::ONE_MINUS_EPSILON,
        ];
        for model in MODELS {
            for n in [0.0f32, 1.0, 1000.0] {
                for kd in [0.0f32, 0.3] {
                    let b = PhongBrdf::new(Vec3A::splat(kd), Vec3A::splat(0.6), n, model);
                    for cos_o in [1.0f32, 0.5, 1e-3] {
                        let wo = Vec3A::new((1.0 - cos_o * cos_o).sqrt(), 0.0, cos_o);
                        for &ux in &edges {
                            for &uy in &edges {
                                for uc in [0.0f32, 0.99] {
                                    let Some(s) = b.sample(wo, uc, Vec2::new(ux, uy)) else {
                                        continue;
                                    };
                                    assert!(
                                        s.weight.is_finite() && s.pdf > 0.0,
                                        "{model:?} n {n} kd {kd} cos_o {cos_o} u ({ux}, {uy}) uc {uc}: {s:?}"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn power_cosine_samples_stay_normalized_for_sharp_lobes() {
        for n in [0.0f32, 1.0, 1000.0, 1.0e6] {
            for i in 0..16 {
                let u = Vec2::new((i as f32 + 0.5) / 16.0, 0.3);
                let w = sample_power_cosine(u, n);
                assert!((w.length() - 1.0).abs() < 1e-5, "n {n}: {w}");
                assert!(w.z > 0.0);
            }
        }
    }
}
