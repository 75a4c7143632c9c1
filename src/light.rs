//! Lights for next-event estimation. Area lights are the emissive primitives
//! (triangles sampled uniformly by area, spheres by the solid angle they subtend);
//! one light is chosen per estimate with probability proportional to its power
//! (an alias table: O(1) whatever the number of emissive triangles).
//!
//! Punctual (delta) lights ([`crate::punctual`]) are kept beside the area lights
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

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Vec2, Vec3A};

use crate::color::luminance;
use crate::distribution::AliasTable;
use crate::environment::Environment;
use crate::frame::Frame;
use crate::punctual::PunctualLight;
use crate::scene::Scene;
use crate::shape::Hit;
use crate::warp::{square_to_triangle, square_to_uniform_sphere};

/// The geometry of an area light, in world space.
#[derive(Debug, Clone, Copy)]
pub enum AreaShape {
    /// p = p0 + b1 e1 + b2 e2; `n` is the unit winding normal.
    Triangle {
        p0: Vec3A,
        e1: Vec3A,
        e2: Vec3A,
        n: Vec3A,
        area: f32,
    },
    Sphere {
        center: Vec3A,
        radius: f32,
    },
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

/// Below this sin^2 of the cone's half-angle (1.5 degrees), 1 - cos is taken
/// from its Taylor expansion, as in pbrt-v4 `Sphere::Sample`.
const SMALL_CONE_SIN2: f32 = 0.000_685_23;

/// 1 - cos(theta_max) of the cone a sphere subtends, from sin^2(theta_max).
#[inline]
fn cone_one_minus_cos(sin2_max: f32) -> f32 {
    if sin2_max < SMALL_CONE_SIN2 {
        sin2_max / 2.0
    } else {
        1.0 - (1.0 - sin2_max).max(0.0).sqrt()
    }
}

/// Converts a density per unit area at `p` (normal `n`) into a solid-angle
/// density seen from `p_ref`: dist^2 / (|cos theta_l| area). 0 if degenerate.
#[inline]
fn area_to_solid_angle(p_ref: Vec3A, p: Vec3A, n: Vec3A, area: f32) -> f32 {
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
            AreaShape::Triangle { area, .. } => area,
            AreaShape::Sphere { radius, .. } => 4.0 * PI * radius * radius,
        }
    }

    /// Emitted power (luminance of radiant flux): pi * A * L, twice for two-sided emitters.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        PI * self.area() * luminance(self.radiance) * sides
    }

    /// True if `p` is inside (or on) the sphere, where cone sampling is undefined.
    fn inside_sphere(center: Vec3A, radius: f32, p: Vec3A) -> bool {
        (p - center).length_squared() <= radius * radius * (1.0 + 1e-4)
    }

    /// Samples a point on the light as seen from `p_ref`; density without selection probability.
    fn sample(&self, p_ref: Vec3A, u: Vec2) -> Option<LightSample> {
        let (p, n, pdf) = match self.shape {
            AreaShape::Triangle {
                p0,
                e1,
                e2,
                n,
                area,
            } => {
                let b = square_to_triangle(u);
                let p = p0 + b.x * e1 + b.y * e2;
                (p, n, area_to_solid_angle(p_ref, p, n, area))
            }
            AreaShape::Sphere { center, radius } => {
                if Self::inside_sphere(center, radius, p_ref) {
                    let n = square_to_uniform_sphere(u);
                    let p = center + radius * n;
                    (p, n, area_to_solid_angle(p_ref, p, n, self.area()))
                } else {
                    // uniform in the subtended cone: pbrt-v4 Sphere::Sample(ctx, u)
                    let dc = (center - p_ref).length();
                    let sin_max = radius / dc;
                    let sin2_max = sin_max * sin_max;
                    let one_minus_cos_max = cone_one_minus_cos(sin2_max);
                    let mut cos_t = 1.0 - one_minus_cos_max * u.x;
                    let mut sin2_t = 1.0 - cos_t * cos_t;
                    if sin2_max < SMALL_CONE_SIN2 {
                        // small cone: Taylor expansion keeps precision
                        sin2_t = sin2_max * u.x;
                        cos_t = (1.0 - sin2_t).sqrt();
                    }
                    let cos_a =
                        sin2_t / sin_max + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
                    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                    let phi = 2.0 * PI * u.y;
                    let w = Vec3A::new(sin_a * phi.cos(), sin_a * phi.sin(), cos_a);
                    let frame = Frame::from_normal((center - p_ref) / dc);
                    let n = frame.to_world(-w);
                    let p = center + radius * n;
                    (p, n, 1.0 / (2.0 * PI * one_minus_cos_max))
                }
            }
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
    fn pdf(&self, p_ref: Vec3A, p_light: Vec3A, n_light: Vec3A) -> f32 {
        match self.shape {
            AreaShape::Triangle { area, .. } => area_to_solid_angle(p_ref, p_light, n_light, area),
            AreaShape::Sphere { center, radius } => {
                if Self::inside_sphere(center, radius, p_ref) {
                    area_to_solid_angle(p_ref, p_light, n_light, self.area())
                } else {
                    let sin2_max = radius * radius / (center - p_ref).length_squared();
                    1.0 / (2.0 * PI * cone_one_minus_cos(sin2_max))
                }
            }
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

/// Bounding sphere (centre, radius) of every mesh and sphere of the scene.
fn scene_bounds(scene: &Scene) -> (Vec3A, f32) {
    let mut lo = Vec3A::splat(f32::INFINITY);
    let mut hi = Vec3A::splat(f32::NEG_INFINITY);
    for mesh in &scene.meshes {
        for p in mesh.world_positions() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    for s in &scene.spheres {
        lo = lo.min(s.center - Vec3A::splat(s.radius));
        hi = hi.max(s.center + Vec3A::splat(s.radius));
    }
    if lo.x > hi.x {
        return (Vec3A::ZERO, 0.0);
    }
    let c = 0.5 * (lo + hi);
    (c, (hi - c).length())
}

impl LightSet {
    /// Collects every emissive triangle and sphere, numbered like the
    /// acceleration structure's canonical ids (triangles mesh by mesh, then spheres).
    pub fn build(scene: &Scene) -> Self {
        let mut lights = Vec::new();
        let mut light_of_prim = Vec::with_capacity(scene.triangle_count() + scene.spheres.len());
        for mesh in &scene.meshes {
            let mat = &scene.materials[mesh.material as usize];
            let p: Vec<Vec3A> = mesh.world_positions().collect();
            for &[a, b, c] in &mesh.indices {
                if !mat.is_emissive() {
                    light_of_prim.push(u32::MAX);
                    continue;
                }
                let (p0, p1, p2) = (p[a as usize], p[b as usize], p[c as usize]);
                let (e1, e2) = (p1 - p0, p2 - p0);
                let cross = e1.cross(e2);
                let area = 0.5 * cross.length();
                if !(area > 0.0) {
                    light_of_prim.push(u32::MAX);
                    continue;
                }
                light_of_prim.push(lights.len() as u32);
                lights.push(AreaLight {
                    shape: AreaShape::Triangle {
                        p0,
                        e1,
                        e2,
                        n: cross.normalize(),
                        area,
                    },
                    radiance: mat.emission,
                    two_sided: mat.two_sided,
                });
            }
        }
        for s in &scene.spheres {
            let mat = &scene.materials[s.material as usize];
            if mat.is_emissive() {
                light_of_prim.push(lights.len() as u32);
                lights.push(AreaLight {
                    shape: AreaShape::Sphere {
                        center: s.center,
                        radius: s.radius,
                    },
                    radiance: mat.emission,
                    two_sided: mat.two_sided,
                });
            } else {
                light_of_prim.push(u32::MAX);
            }
        }
        let bounds = scene_bounds(scene);
        let mut powers: Vec<f32> = lights.iter().map(|l| l.power()).collect();
        if let Some(env) = &scene.environment {
            let r = if bounds.1 > 0.0 { bounds.1 } else { 1.0 };
            powers.push(4.0 * PI * PI * r * r * env.mean_luminance());
        }
        Self {
            select: AliasTable::new(&powers),
            lights,
            light_of_prim,
            punctual: scene.lights.clone(),
            environment: scene.environment.clone(),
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
        match (&self.environment, &self.select) {
            (Some(env), Some(select)) => select.pmf(self.lights.len()) * env.pdf(dir),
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
    /// samples a point on it as seen from `p_ref`.
    #[inline]
    pub fn sample(&self, p_ref: Vec3A, u_select: u32, u: Vec2) -> Option<LightSample> {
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
        let mut s = self.lights[i].sample(p_ref, u)?;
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
