//! The BSDF family, pbrt-v4 style (`base/bxdf.h` + one model per file): every
//! model works in the local shading frame (z = shading normal) and offers
//! - `eval(wo, wi)`: f(wo, wi) **without** the cosine,
//! - `sample(wo, uc, u)`: a direction wi with its pdf and the weight f·cos/pdf,
//! - `pdf(wo, wi)`: the solid-angle density `sample` draws wi with,
//!
//! and all three must agree (the chi-square and consistency tests in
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
//! Models: [`lambert`] (f = albedo / pi) and [`phong`] (the Phong family:
//! normalized Phong and Blinn-Phong, and the lecture's classic models);
//! [`albedo`] integrates the Phong family's directional albedo.

pub mod albedo;
pub mod lambert;
pub mod phong;

use glam::{Vec2, Vec3A};

pub use lambert::Lambert;
pub use phong::{PhongBrdf, PhongModel};

/// What a BSDF model offers, in the local shading frame with both
/// directions above the surface (the [`Bsdf`] wrapper checks that).
pub trait BsdfModel {
    /// f(wo, wi) without the cosine factor.
    fn eval(&self, wo: Vec3A, wi: Vec3A) -> Vec3A;
    /// Solid-angle density with which [`BsdfModel::sample`] produces `wi`.
    fn pdf(&self, wo: Vec3A, wi: Vec3A) -> f32;
    /// Draws wi given `wo`; `uc` picks a lobe (unused by single-lobe models),
    /// `u` places the direction. `None` when the sample carries no energy.
    fn sample(&self, wo: Vec3A, uc: f32, u: Vec2) -> Option<BsdfSample>;
    /// The diffuse colour (what a diffuse texture multiplies; the albedo AOV).
    fn diffuse(&self) -> Vec3A;
    /// The same model with its diffuse colour replaced (a texture lookup).
    fn with_diffuse(&self, kd: Vec3A) -> Self;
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
}

/// A BSDF evaluated at one surface point (textures already looked up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// Lambert: f = albedo / pi, sampled cosine-weighted ([`lambert`]).
    Lambert(Lambert),
    /// Diffuse + glossy lobe of the Phong family (normalized Phong, normalized
    /// Blinn-Phong, and the lecture's classic models); see [`phong`].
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

    /// The albedo shown in the albedo AOV (the diffuse colour).
    pub fn albedo(&self) -> Vec3A {
        match self {
            Bsdf::Lambert(b) => b.diffuse(),
            Bsdf::Phong(b) => b.diffuse(),
        }
    }

    /// The same BSDF with its diffuse colour replaced (a texture lookup).
    #[inline]
    pub fn with_diffuse(&self, kd: Vec3A) -> Self {
        match self {
            Bsdf::Lambert(b) => Bsdf::Lambert(b.with_diffuse(kd)),
            Bsdf::Phong(b) => Bsdf::Phong(b.with_diffuse(kd)),
        }
    }
}
