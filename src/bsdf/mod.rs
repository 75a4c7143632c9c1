//! The BSDF family, pbrt-v4 style (`base/bxdf.h` + one model per file): every
//! model works in the local shading frame (z = shading normal) and offers
//! - `eval(wo, wi)`: f(wo, wi) **without** the cosine,
//! - `sample(wo, uc, u)`: a direction wi with its pdf, the weight f·cos/pdf
//!   and the kind of lobe it came from,
//! - `pdf(wo, wi)`: the solid-angle density `sample` draws wi with,
//! - `eval_pdf(wo, wi)`: both at once (Mitsuba 3's `eval_pdf`), sharing what
//!   they have in common,
//! - `flags()`: the kinds of lobe it has ([`BsdfFlags`], pbrt-v4's
//!   `BxDFFlags`: reflection or transmission; diffuse, glossy or delta),
//! - `textured(t)`: the model at one surface point, its parameters
//!   multiplied by the textures' values there ([`TextureValues`]); a
//!   material builds its BSDF at each hit this way ([`crate::material`]),
//!
//! and `eval`, `pdf` and `sample` must agree (the chi-square and consistency tests in
//! `tests/bsdf_sampling.rs` check that). [`Bsdf`] dispatches over the models
//! by `match` (no virtual calls on the path tracer's hot path).
//!
//! Directions point away from the surface; `wo` is towards the viewer. These
//! are reflection-only BRDFs: [`Bsdf`] returns f = 0, pdf = 0 and no sample
//! when wo or wi is below the shading surface, so a model only ever sees both
//! directions above it. The integrator turns the frame so that wo is above
//! it (the shading normal on wo's side, or the geometric normal at a
//! silhouette where wo is below the shading normal's plane); the rule is in
//! [docs/theory/rendering-equation.md](../../docs/theory/rendering-equation.md#shading-normals).
//!
//! Models: `lambert` (f = albedo / pi) and `phong` (the Phong family:
//! normalized Phong and Blinn-Phong, and the lecture's classic models);
//! [`albedo`] computes directional albedo (the fraction of light a BSDF
//! reflects, not its diffuse colour, which [`Bsdf::diffuse`] returns).
//!
//! Every model here is a reflection-only BRDF evaluated for radiance
//! transport (paths traced from the camera); a model whose value depends on
//! the direction of transport (refraction, or a light tracer reading the
//! non-reciprocal classic models) would add pbrt-v4's `TransportMode` to
//! `eval` and `sample`.

pub mod albedo;
pub(crate) mod lambert;
pub(crate) mod phong;

use std::ops::BitOr;

use glam::{Vec2, Vec3A};

pub use lambert::Lambert;
pub use phong::{PhongBrdf, PhongModel};

/// The kinds of scattering a BSDF has, or one of its samples came from
/// (pbrt-v4 `BxDFFlags`, Mitsuba 3 `BSDFFlags`): a side (reflection,
/// transmission) and a kind of lobe (diffuse, glossy, delta).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BsdfFlags(u8);

impl BsdfFlags {
    pub const NONE: Self = Self(0);
    pub const REFLECTION: Self = Self(1);
    pub const TRANSMISSION: Self = Self(2);
    pub const DIFFUSE: Self = Self(4);
    pub const GLOSSY: Self = Self(8);
    /// A lobe that scatters into a single direction (a mirror): no light
    /// sample can find it, and its pdf is a Dirac delta.
    pub const DELTA: Self = Self(16);
    pub const DIFFUSE_REFLECTION: Self = Self(1 | 4);
    pub const GLOSSY_REFLECTION: Self = Self(1 | 8);

    /// True if every flag of `other` is set.
    #[inline]
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// True if some lobe is diffuse or glossy: light sampling can find it,
    /// so next-event estimation applies.
    #[inline]
    pub const fn has_non_delta(self) -> bool {
        self.0 & (Self::DIFFUSE.0 | Self::GLOSSY.0) != 0
    }
}

impl BitOr for BsdfFlags {
    type Output = Self;
    #[inline]
    fn bitor(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }
}

/// What textures multiply at one surface point: each parameter's texture
/// value there, `None` where the parameter is not textured. A model reads
/// the parameters it has.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TextureValues {
    /// Multiplies the diffuse colour (`kd`, a Lambertian albedo).
    pub diffuse: Option<Vec3A>,
    /// Multiplies the specular colour (`ks`).
    pub specular: Option<Vec3A>,
    /// Multiplies the glossy exponent.
    pub exponent: Option<f32>,
}

impl TextureValues {
    /// True if no parameter is textured.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.diffuse.is_none() && self.specular.is_none() && self.exponent.is_none()
    }
}

/// What a BSDF model offers, in the local shading frame with both
/// directions above the surface (the [`Bsdf`] wrapper checks that).
pub trait BsdfModel: Sized {
    /// f(wo, wi) without the cosine factor.
    fn eval(&self, wo: Vec3A, wi: Vec3A) -> Vec3A;
    /// Solid-angle density with which [`BsdfModel::sample`] produces `wi`.
    fn pdf(&self, wo: Vec3A, wi: Vec3A) -> f32;
    /// [`BsdfModel::eval`] and [`BsdfModel::pdf`] at once; a model
    /// overrides it where the two share work (the same values, to the bit).
    #[inline]
    fn eval_pdf(&self, wo: Vec3A, wi: Vec3A) -> (Vec3A, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }
    /// Draws wi given `wo`; `uc` picks a lobe (unused by single-lobe models),
    /// `u` places the direction. `None` when the sample carries no energy.
    fn sample(&self, wo: Vec3A, uc: f32, u: Vec2) -> Option<BsdfSample>;
    /// The kinds of lobe the model has with its parameters.
    fn flags(&self) -> BsdfFlags;
    /// The diffuse colour (what a diffuse texture multiplies; the albedo AOV).
    fn diffuse(&self) -> Vec3A;
    /// The model with its parameters multiplied by the texture values `t`.
    fn textured(&self, t: &TextureValues) -> Self;
}

/// A direction drawn by [`BsdfModel::sample`].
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
    /// The lobe the direction was drawn from.
    pub flags: BsdfFlags,
}

/// A BSDF evaluated at one surface point (textures already looked up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// Lambert: f = albedo / pi, sampled cosine-weighted (`lambert`).
    Lambert(Lambert),
    /// Diffuse + glossy lobe of the Phong family (normalized Phong, normalized
    /// Blinn-Phong, and the lecture's classic models); see `phong`.
    Phong(PhongBrdf),
}

impl Bsdf {
    /// A Lambertian BSDF of the given albedo.
    pub const fn lambert(albedo: Vec3A) -> Self {
        Bsdf::Lambert(Lambert { albedo })
    }

    /// f(wo, wi) without the cosine factor.
    #[inline]
    pub fn eval(&self, wo: Vec3A, wi: Vec3A) -> Vec3A {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3A::ZERO;
        }
        match self {
            Bsdf::Lambert(b) => b.eval(wo, wi),
            Bsdf::Phong(b) => b.eval(wo, wi),
        }
    }

    /// Solid-angle density with which [`Bsdf::sample`] produces `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3A, wi: Vec3A) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        match self {
            Bsdf::Lambert(b) => b.pdf(wo, wi),
            Bsdf::Phong(b) => b.pdf(wo, wi),
        }
    }

    /// Draws wi given `wo`; `uc` picks a lobe (unused by single-lobe BSDFs),
    /// `u` places the direction. `None` when the sample carries no energy.
    #[inline]
    pub fn sample(&self, wo: Vec3A, uc: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        match self {
            Bsdf::Lambert(b) => b.sample(wo, uc, u),
            Bsdf::Phong(b) => b.sample(wo, uc, u),
        }
    }

    /// [`Bsdf::eval`] and [`Bsdf::pdf`] at once, sharing their work.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3A, wi: Vec3A) -> (Vec3A, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Vec3A::ZERO, 0.0);
        }
        match self {
            Bsdf::Lambert(b) => b.eval_pdf(wo, wi),
            Bsdf::Phong(b) => b.eval_pdf(wo, wi),
        }
    }

    /// The kinds of lobe this BSDF has.
    #[inline]
    pub fn flags(&self) -> BsdfFlags {
        match self {
            Bsdf::Lambert(b) => b.flags(),
            Bsdf::Phong(b) => b.flags(),
        }
    }

    /// The diffuse colour: what the albedo AOV shows, and what a diffuse
    /// texture multiplies (not the directional albedo of [`albedo`]).
    pub fn diffuse(&self) -> Vec3A {
        match self {
            Bsdf::Lambert(b) => b.diffuse(),
            Bsdf::Phong(b) => b.diffuse(),
        }
    }

    /// The BSDF at one surface point: its parameters multiplied by the
    /// texture values there.
    #[inline]
    pub fn textured(&self, t: &TextureValues) -> Self {
        match self {
            Bsdf::Lambert(b) => Bsdf::Lambert(b.textured(t)),
            Bsdf::Phong(b) => Bsdf::Phong(b.textured(t)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;

    fn models() -> Vec<Bsdf> {
        let (kd, ks) = (Vec3A::new(0.5, 0.3, 0.2), Vec3A::new(0.3, 0.4, 0.5));
        let mut v = vec![Bsdf::lambert(kd)];
        for model in [
            PhongModel::Phong,
            PhongModel::PhongClassic,
            PhongModel::BlinnPhong,
            PhongModel::BlinnPhongClassic,
        ] {
            v.push(Bsdf::Phong(PhongBrdf::new(kd, ks, 30.0, model)));
            v.push(Bsdf::Phong(PhongBrdf::new(Vec3A::ZERO, ks, 3.0, model)));
        }
        v
    }

    /// `eval_pdf` is `eval` and `pdf` to the bit (the integrator uses it for
    /// MIS, so a difference would change images), and a sample's density,
    /// value and flags are the BSDF's own.
    #[test]
    fn eval_pdf_and_samples_agree_with_eval_pdf_and_flags() {
        let mut s = Sampler::new(3, 0, 0);
        for b in models() {
            for _ in 0..20_000 {
                let wo = crate::warp::square_to_uniform_sphere(s.next_2d());
                let wi = crate::warp::square_to_uniform_sphere(s.next_2d());
                let (f, pdf) = b.eval_pdf(wo, wi);
                assert_eq!(f, b.eval(wo, wi), "{b:?} at {wo}, {wi}");
                assert_eq!(pdf.to_bits(), b.pdf(wo, wi).to_bits(), "{b:?}");
                if let Some(bs) = b.sample(wo, s.next_1d(), s.next_2d()) {
                    assert_eq!((bs.f, bs.pdf), b.eval_pdf(wo, bs.wi), "{b:?}");
                    assert!(bs.flags.contains(BsdfFlags::REFLECTION));
                    assert!(b.flags().contains(bs.flags), "{b:?}: {:?}", bs.flags);
                }
            }
        }
    }

    #[test]
    fn flags_name_the_lobes_a_bsdf_has() {
        let lambert = Bsdf::lambert(Vec3A::splat(0.5));
        assert_eq!(lambert.flags(), BsdfFlags::DIFFUSE_REFLECTION);
        let glossy = Bsdf::Phong(PhongBrdf::new(
            Vec3A::ZERO,
            Vec3A::splat(0.5),
            10.0,
            PhongModel::Phong,
        ));
        assert_eq!(glossy.flags(), BsdfFlags::GLOSSY_REFLECTION);
        let both = Bsdf::Phong(PhongBrdf::new(
            Vec3A::splat(0.2),
            Vec3A::splat(0.5),
            10.0,
            PhongModel::Phong,
        ));
        assert!(
            both.flags()
                .contains(BsdfFlags::DIFFUSE | BsdfFlags::GLOSSY)
        );
        assert!(!both.flags().contains(BsdfFlags::TRANSMISSION));
        assert!(both.flags().has_non_delta() && !BsdfFlags::DELTA.has_non_delta());
    }

    /// A textured BSDF is the model built from its parameters times the
    /// texture values: the same f everywhere as `PhongBrdf::new` of them.
    #[test]
    fn textured_multiplies_each_parameter() {
        let (kd, ks) = (Vec3A::new(0.4, 0.3, 0.2), Vec3A::new(0.2, 0.3, 0.4));
        let t = TextureValues {
            diffuse: Some(Vec3A::new(0.5, 1.0, 0.25)),
            specular: Some(Vec3A::new(1.0, 0.5, 0.5)),
            exponent: Some(0.5),
        };
        for model in [PhongModel::Phong, PhongModel::BlinnPhong] {
            let b = Bsdf::Phong(PhongBrdf::new(kd, ks, 40.0, model)).textured(&t);
            let want = Bsdf::Phong(PhongBrdf::new(
                kd * t.diffuse.unwrap(),
                ks * t.specular.unwrap(),
                20.0,
                model,
            ));
            assert_eq!(b, want, "{model:?}");
        }
        let only_kd = TextureValues {
            diffuse: Some(Vec3A::splat(0.5)),
            ..TextureValues::default()
        };
        assert_eq!(
            Bsdf::lambert(kd).textured(&only_kd),
            Bsdf::lambert(kd * 0.5)
        );
        assert!(TextureValues::default().is_empty());
        let b = Bsdf::lambert(kd);
        assert_eq!(b.textured(&TextureValues::default()), b);
        assert_eq!(b.diffuse(), kd);
    }
}
