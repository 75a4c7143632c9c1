//! Lights, pbrt-v4 style (`base/light.h`: `SampleLi`, `PDF_Li`, `L`, `Le`,
//! `Type`; Mitsuba 3's `Emitter`): one type, [`Light`], whose methods every
//! kind of light implements, so that the integrator samples, weighs and
//! evaluates lights without knowing which kind it holds. One family per file:
//! - `area`: emissive triangles (`triangle`: sampled by solid angle or by area)
//!   and spheres (`sphere`: by the solid angle they subtend);
//! - [`environment`]: the environment map, an infinite light;
//! - [`punctual`]: point, spot and directional lights, delta lights.
//!
//! `set` holds a scene's lights and is its light sampler: among the area
//! lights and the environment, one light is chosen per estimate with
//! probability proportional to its power (an alias table: O(1) whatever the
//! number of emissive triangles). Delta lights are not part of that
//! selection: the integrator estimates each of them at every vertex with one
//! shadow ray ([`LightSet::delta`]), which is exact (zero variance) for their
//! unoccluded contribution and needs no MIS, since BSDF sampling can never
//! hit them.
//!
//! All densities are solid-angle densities at the reference point; those of
//! [`LightSet`] include the probability of choosing the light, so the
//! integrator can use them directly in MIS weights.
//!
//! Adding a light: a file here with its sampling and density, a variant of
//! [`Light`] that dispatches to it, and its construction in `prepared.rs`
//! (see `docs/architecture.md#where-things-go`).

pub(crate) mod area;
pub mod environment;
pub mod punctual;
pub(crate) mod set;
pub(crate) mod sphere;
pub(crate) mod triangle;

use glam::Vec3A;

use crate::sampler::unit_vec2;
pub use area::{AreaLight, AreaShape};
use environment::EnvironmentLight;
use punctual::PunctualLight;
pub use set::LightSet;
pub use sphere::SphereLight;
pub use triangle::TriangleLight;

/// What kind of light, as pbrt-v4's `LightType`: it decides how the
/// integrator may find the light (delta lights only by light sampling,
/// infinite lights by rays that escape the scene).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightType {
    /// Emits from a single point (point and spot lights).
    DeltaPosition,
    /// Emits along a single direction (directional lights).
    DeltaDirection,
    /// Emits from a surface of the scene, found by rays that hit it.
    Area,
    /// Emits from infinitely far away, found by rays that escape the scene.
    Infinite,
}

impl LightType {
    /// True for lights no sampled direction can reach.
    #[inline]
    pub fn is_delta(self) -> bool {
        matches!(self, LightType::DeltaPosition | LightType::DeltaDirection)
    }
}

/// Where a shadow ray towards a light sample ends.
#[derive(Debug, Clone, Copy)]
pub enum ShadowEnd {
    /// At a point with unit normal `n` turned towards the reference point;
    /// the ray stops short of it by the ray-origin offset, so the light's own
    /// surface does not shadow it.
    Point { p: Vec3A, n: Vec3A },
    /// Nowhere: light from a direction (a directional light), blocked by
    /// anything along the ray.
    Infinity,
}

/// A light sample seen from a reference point.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction from the reference point to the light.
    pub wi: Vec3A,
    /// Where the shadow ray ends.
    pub end: ShadowEnd,
    /// What arrives along `wi` if unoccluded, before `falloff`: radiance for
    /// area and infinite lights; for delta lights the intensity (point, spot)
    /// or the irradiance of a facing surface (directional).
    pub li: Vec3A,
    /// The delta lights' spot ramp times distance attenuation at the point,
    /// c_spot d; 1 for other lights. Apart from `li` so that the reflected
    /// term is formed as the lecture writes it, f I c_spot d.
    pub falloff: f32,
    /// Solid-angle density of `wi` (1 for delta lights, whose "density" is
    /// a Dirac delta that cancels against the one in their radiance).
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

/// A light of any kind, dispatched by `match` (no virtual calls on the hot path).
#[derive(Debug, Clone)]
pub enum Light {
    Area(AreaLight),
    Environment(EnvironmentLight),
    Punctual(PunctualLight),
}

impl Light {
    #[inline]
    pub fn light_type(&self) -> LightType {
        match self {
            Light::Area(_) => LightType::Area,
            Light::Environment(_) => LightType::Infinite,
            Light::Punctual(l) if l.position().is_some() => LightType::DeltaPosition,
            Light::Punctual(_) => LightType::DeltaDirection,
        }
    }

    /// Samples the light as seen from `p_ref` from two uniform 32-bit
    /// numbers (the environment chooses a texel from all their bits, area
    /// lights use them as floats, `unit_vec2`; delta lights need none).
    /// The density does not include the light's selection probability.
    /// `None` if the light sends nothing towards `p_ref` from this sample.
    // always inlined: at the integrator's delta-light loop the match then
    // folds into the punctual arm (measured: called, 3 % of a render with
    // two punctual lights)
    #[inline(always)]
    pub fn sample_li(&self, p_ref: Vec3A, u: [u32; 2]) -> Option<LightSample> {
        match self {
            Light::Area(l) => l.sample(p_ref, unit_vec2(u)),
            Light::Environment(l) => l.sample_li(p_ref, u),
            Light::Punctual(l) => l.sample_li(p_ref),
        }
    }

    /// Emitted power (luminance of radiant flux), by which the light sampler
    /// chooses among the lights that are not delta lights.
    pub fn power(&self) -> f32 {
        match self {
            Light::Area(l) => l.power(),
            Light::Environment(l) => l.power(),
            // never chosen by power: estimated at every vertex instead
            Light::Punctual(_) => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::punctual::PunctualKind;
    use super::*;

    /// A delta light's sample is its incidence: direction, intensity and
    /// falloff, density 1, the shadow ray ending at the light (or nowhere
    /// for a directional light); and its type says it is delta.
    #[test]
    fn delta_lights_sample_their_incidence() {
        let p = Vec3A::new(0.5, 0.0, 0.25);
        let point = PunctualLight {
            kind: PunctualKind::Point {
                position: Vec3A::new(0.0, 2.0, 0.0),
                attenuation: [0.0, 0.0, 1.0],
            },
            intensity: Vec3A::new(3.0, 2.0, 1.0),
        };
        let sun = PunctualLight {
            kind: PunctualKind::Directional {
                direction: Vec3A::new(0.0, -1.0, 0.0),
            },
            intensity: Vec3A::ONE,
        };
        for (light, ty) in [
            (point, LightType::DeltaPosition),
            (sun, LightType::DeltaDirection),
        ] {
            let inc = light.incidence(p).unwrap();
            let l = Light::Punctual(light);
            assert_eq!(l.light_type(), ty);
            assert!(ty.is_delta());
            assert_eq!(l.power(), 0.0, "delta lights are not chosen by power");
            let s = l.sample_li(p, [7, 9]).unwrap();
            assert_eq!(
                (s.wi, s.li, s.falloff, s.pdf),
                (inc.l, light.intensity, inc.factor, 1.0)
            );
            match (s.end, light.position()) {
                (ShadowEnd::Point { p: end, n }, Some(pos)) => {
                    assert_eq!((end, n), (pos, -inc.l));
                }
                (ShadowEnd::Infinity, None) => {}
                (end, pos) => panic!("shadow end {end:?} for a light at {pos:?}"),
            }
        }
        assert!(!LightType::Area.is_delta() && !LightType::Infinite.is_delta());
    }
}
