//! A scene's lights and its light sampler: the lights that can be found by a
//! ray (area lights and the environment) are chosen in proportion to their
//! power, one per estimate (an alias table, O(1) whatever the number of
//! emissive triangles; the environment's power is pbrt-v4's
//! `ImageInfiniteLight::Phi`, [`EnvironmentLight::power`]), and the delta
//! lights are listed apart, each estimated at every vertex (see the
//! [module docs](super)).

use std::sync::Arc;

use glam::Vec3A;

use super::environment::{EnvPoint, Environment, EnvironmentLight};
use super::punctual::PunctualLight;
use super::{AreaLight, Light, LightSample};
use crate::distribution::AliasTable;
use crate::shape::Hit;

/// All lights of a scene and the distribution that picks among them.
pub struct LightSet {
    /// The lights chosen by power: the area lights, then the environment
    /// (if any); then the delta lights, which are not chosen.
    lights: Vec<Light>,
    /// How many of `lights` the selection picks from.
    sampled: usize,
    select: Option<AliasTable>,
    /// Canonical primitive id -> light index (u32::MAX if not an emitter).
    light_of_prim: Vec<u32>,
    /// Index of the environment in `lights`, if the scene has one.
    environment: Option<usize>,
    /// The environment's map (also held by its light), for escaped rays
    /// without a lookup through `lights`.
    environment_map: Option<Arc<Environment>>,
}

impl LightSet {
    /// The light set of the area lights `areas` (`light_of_prim` maps each
    /// canonical primitive id of the acceleration structure to its index in
    /// `areas`, or `u32::MAX`), the delta lights and the environment, seen by
    /// a scene whose bounding sphere is `bounds`.
    pub fn new(
        areas: Vec<AreaLight>,
        light_of_prim: Vec<u32>,
        punctual: Vec<PunctualLight>,
        environment: Option<Arc<Environment>>,
        bounds: (Vec3A, f32),
    ) -> Self {
        let mut lights: Vec<Light> = areas.into_iter().map(Light::Area).collect();
        let environment_map = environment.clone();
        let environment = environment.map(|env| {
            lights.push(Light::Environment(EnvironmentLight { env, bounds }));
            lights.len() - 1
        });
        let sampled = lights.len();
        lights.extend(punctual.into_iter().map(Light::Punctual));
        let powers: Vec<f32> = lights[..sampled].iter().map(Light::power).collect();
        Self {
            select: AliasTable::new(&powers),
            lights,
            sampled,
            light_of_prim,
            environment,
            environment_map,
        }
    }

    /// The environment map, if the scene has one.
    #[inline]
    pub fn environment(&self) -> Option<&Environment> {
        self.environment_map.as_deref()
    }

    /// Density with which [`LightSet::sample`] produces the environment
    /// direction `dir` (unit, world), selection probability included.
    #[inline]
    pub fn environment_pdf(&self, dir: Vec3A) -> f32 {
        match self.environment() {
            Some(env) => self.environment_pdf_at(&env.locate(dir)),
            None => 0.0,
        }
    }

    /// [`LightSet::environment_pdf`] at a direction already located on the map.
    #[inline]
    pub(crate) fn environment_pdf_at(&self, at: &EnvPoint) -> f32 {
        match (self.environment, &self.environment_map, &self.select) {
            (Some(i), Some(env), Some(select)) => select.pmf(i) * env.pdf_at(at),
            _ => 0.0,
        }
    }

    /// The delta lights, each to be estimated at every vertex.
    #[inline]
    pub fn delta(&self) -> &[Light] {
        &self.lights[self.sampled..]
    }

    /// Every light: those chosen by power, then the delta lights.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The area light a primitive belongs to, if it emits.
    #[inline]
    pub(crate) fn area_light(&self, prim: u32) -> Option<&AreaLight> {
        match self
            .lights
            .get(*self.light_of_prim.get(prim as usize)? as usize)
        {
            Some(Light::Area(l)) => Some(l),
            _ => None,
        }
    }

    /// Light found by a ray that escapes the scene along the unit world
    /// direction `dir`: the environment's radiance, and where `dir` falls on
    /// its map (for `LightSet::environment_pdf_at`). `None` without an
    /// environment or where it is black.
    #[inline]
    pub fn escaped(&self, dir: Vec3A) -> Option<(Vec3A, EnvPoint)> {
        let env = self.environment()?;
        let at = env.locate(dir);
        let le = env.radiance_at(&at);
        (le != Vec3A::ZERO).then_some((le, at))
    }

    /// Light found by a ray at `hit`, leaving towards `wo`: the radiance of
    /// the area light there (zero if the primitive is no light).
    #[inline]
    pub fn emitted(&self, hit: &Hit, wo: Vec3A) -> Vec3A {
        self.area_light(hit.prim)
            .map_or(Vec3A::ZERO, |l| l.radiance(hit.ng, wo))
    }

    /// Picks a light by power (`u_select`: a uniform 32-bit fraction) and
    /// samples it as seen from `p_ref` (`u`: two more, [`Light::sample_li`]);
    /// the density includes the selection probability.
    #[inline]
    pub fn sample(&self, p_ref: Vec3A, u_select: u32, u: [u32; 2]) -> Option<LightSample> {
        let (i, pmf) = self.select.as_ref()?.pick(u_select);
        let mut s = self.lights[i].sample_li(p_ref, u)?;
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
        match self.lights.get(li as usize) {
            Some(Light::Area(l)) => select.pmf(li as usize) * l.pdf(p_ref, hit.p, hit.ng),
            _ => 0.0,
        }
    }
}
