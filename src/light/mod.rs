//! Lights for next-event estimation, one family per file: area lights are the
//! emissive primitives ([`triangle`]: sampled uniformly by area; [`sphere`]:
//! by the solid angle it subtends), the [`environment`] is an infinite light,
//! and [`punctual`] lights are delta lights. Among the area lights and the
//! environment,
//! one light is chosen per estimate with probability proportional to its
//! power (an alias table: O(1) whatever the number of emissive triangles).
//!
//! Punctual (delta) lights are kept beside the area lights
//! and are not part of the selection: the integrator estimates each of them at
//! every vertex with one shadow ray ([`LightSet::punctual`]), which is exact
//! (zero variance) for their unoccluded contribution and needs no MIS, since
//! BSDF sampling can never hit them.
//!
//! The `[environment]`, if any, is one more light of the set (an infinite
//! light, pbrt-v4 style), chosen with probability proportional to its power
//! 4 pi^2 R^2 L_mean (R the radius of the scene's bounding sphere; pbrt-v4
//! `ImageInfiniteLight::Phi`).
//!
//! All densities returned here are solid-angle densities at the reference point
//! and include the probability of choosing the light, so the integrator can use
//! them directly in MIS weights.

pub mod environment;
pub mod punctual;
pub mod sphere;
pub mod triangle;

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Vec2, Vec3A};

use crate::color::luminance;
use crate::distribution::AliasTable;
use crate::sampler::unit_vec2;
use crate::shape::Hit;
use environment::{EnvPoint, Environment};
use punctual::PunctualLight;
pub use sphere::SphereLight;
pub use triangle::TriangleLight;

/// The geometry of an area light, in world space.
#[derive(Debug, Clone, Copy)]
pub enum AreaShape {
    Triangle(TriangleLight),
    Sphere(SphereLight),
}

#[derive(Debug, Clone, Copy)]
pub struct AreaLight {
    pub shape: AreaShape,
    pub radiance: Vec3A,
    pub two_sided: bool,
}

/// A light sample seen from a reference point.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction from the reference point to the light point.
    pub wi: Vec3A,
    pub p: Vec3A,
    /// Unit normal at the light point, turned to face the reference point.
    pub n: Vec3A,
    /// Radiance arriving along `wi` if unoccluded.
    pub li: Vec3A,
    /// Solid-angle density, including the light-selection probability.
    pub pdf: f32,
}

/// Converts a density per unit area at `p` (normal `n`) into a solid-angle
/// density seen from `p_ref`: dist^2 / (|cos theta_l| area). 0 if degenerate.
#[inline]
pub(crate) fn area_to_solid_angle(p_ref: Vec3A, p: Vec3A, n: Vec3A, area: f32) -> f32 {
    let d = p - p_ref;
    let dist2 = d.length_squared();
    let cos_l = n.dot(d).abs() / dist2.sqrt();
    if cos_l > 0.0 && dist2 > 0.0 {
        dist2 / (cos_l * area)
    } else {
        0.0
    }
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

    /// Samples a point on the light as seen from `p_ref`; density without selection probability.
    #[inline]
    fn sample(&self, p_ref: Vec3A, u: Vec2) -> Option<LightSample> {
        let (p, n, pdf) = match &self.shape {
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
            p,
            n: if facing { n } else { -n },
            li: self.radiance,
            pdf,
        })
    }

    /// Density (without selection probability) of sampling the point `p_light`
    /// (normal `n_light`) from `p_ref` with [`AreaLight::sample`].
    #[inline]
    fn pdf(&self, p_ref: Vec3A, p_light: Vec3A, n_light: Vec3A) -> f32 {
        match &self.shape {
            AreaShape::Triangle(t) => t.pdf(p_ref, p_light, n_light),
            AreaShape::Sphere(s) => s.pdf(p_ref, p_light, n_light),
        }
    }
}

/// All lights of a scene and the distribution that picks among them.
pub struct LightSet {
    lights: Vec<AreaLight>,
    select: Option<AliasTable>,
    /// Canonical primitive id -> light index (u32::MAX if not an emitter).
    light_of_prim: Vec<u32>,
    /// Delta lights, each estimated deterministically (see the module docs).
    punctual: Vec<PunctualLight>,
    /// The environment light; its selection index is `lights.len()`.
    environment: Option<Arc<Environment>>,
    /// Centre and radius of the scene's bounding sphere (environment shadow rays
    /// end beyond it).
    bounds: (Vec3A, f32),
}

impl LightSet {
    /// The light set of the area lights `lights` (`light_of_prim` maps each
    /// canonical primitive id of the acceleration structure to its light, or
    /// `u32::MAX`), the delta lights and the environment, whose power is
    /// taken over a sphere of radius `bounds.1`: one light is chosen per
    /// estimate in proportion to its power (see the module docs).
    pub fn new(
        lights: Vec<AreaLight>,
        light_of_prim: Vec<u32>,
        punctual: Vec<PunctualLight>,
        environment: Option<Arc<Environment>>,
        bounds: (Vec3A, f32),
    ) -> Self {
        let mut powers: Vec<f32> = lights.iter().map(|l| l.power()).collect();
        if let Some(env) = &environment {
            let r = if bounds.1 > 0.0 { bounds.1 } else { 1.0 };
            powers.push(4.0 * PI * PI * r * r * env.mean_luminance());
        }
        Self {
            select: AliasTable::new(&powers),
            lights,
            light_of_prim,
            punctual,
            environment,
            bounds,
        }
    }

    /// The environment light, if the scene has one.
    #[inline]
    pub fn environment(&self) -> Option<&Environment> {
        self.environment.as_deref()
    }

    /// Density with which [`LightSet::sample`] produces the environment
    /// direction `dir` (unit, world), selection probability included.
    #[inline]
    pub fn environment_pdf(&self, dir: Vec3A) -> f32 {
        match &self.environment {
            Some(env) => self.environment_pdf_at(&env.locate(dir)),
            None => 0.0,
        }
    }

    /// [`LightSet::environment_pdf`] at a direction already located on the map.
    #[inline]
    pub fn environment_pdf_at(&self, at: &EnvPoint) -> f32 {
        match (&self.environment, &self.select) {
            (Some(env), Some(select)) => select.pmf(self.lights.len()) * env.pdf_at(at),
            _ => 0.0,
        }
    }

    /// The punctual (delta) lights; not counted by [`LightSet::len`].
    pub fn punctual(&self) -> &[PunctualLight] {
        &self.punctual
    }

    pub fn len(&self) -> usize {
        self.lights.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    pub fn lights(&self) -> &[AreaLight] {
        &self.lights
    }

    /// Picks a light by power (`u_select`: a uniform 32-bit fraction) and
    /// samples a point on it as seen from `p_ref` (`u`: two more; the
    /// environment chooses a texel from their 32 bits, area lights use them
    /// as floats, [`unit_vec2`]).
    #[inline]
    pub fn sample(&self, p_ref: Vec3A, u_select: u32, u: [u32; 2]) -> Option<LightSample> {
        let select = self.select.as_ref()?;
        let (i, pmf) = select.pick(u_select);
        if i == self.lights.len() {
            let env = self.environment.as_ref()?.sample(u)?;
            // a point beyond the scene's bounding sphere, so the shadow ray is an
            // ordinary finite segment that any geometry blocks
            let (c, r) = self.bounds;
            let far = 2.0 * r + (p_ref - c).length() + 1.0;
            return Some(LightSample {
                wi: env.wi,
                p: p_ref + env.wi * far,
                n: -env.wi,
                li: env.li,
                pdf: env.pdf * pmf,
            });
        }
        let mut s = self.lights[i].sample(p_ref, unit_vec2(u))?;
        s.pdf *= pmf;
        Some(s)
    }

    /// Density with which [`LightSet::sample`] from `p_ref` produces the emitter
    /// point `hit` (found by a BSDF-sampled ray); 0 if `hit` is not on a light.
    #[inline]
    pub fn pdf(&self, p_ref: Vec3A, hit: &Hit) -> f32 {
        let (Some(select), Some(&li)) = (
            self.select.as_ref(),
            self.light_of_prim.get(hit.prim as usize),
        ) else {
            return 0.0;
        };
        if li == u32::MAX {
            return 0.0;
        }
        select.pmf(li as usize) * self.lights[li as usize].pdf(p_ref, hit.p, hit.ng)
    }
}
