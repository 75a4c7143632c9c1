//! A textbook path tracer (`--integrator simple`), written in the order of
//! the equations, as pbrt-v4 keeps `SimplePathIntegrator` beside
//! `PathIntegrator`: at each vertex, first the emitted radiance the ray
//! found, then direct light (one light sample, traced at once, and the
//! punctual lights), then the next direction from the BSDF, then Russian
//! roulette, then the next ray. The tuned [`PathIntegrator`] computes the
//! same estimator (`docs/theory/rendering-equation.md#the-path-tracing-estimator`)
//! with its work reordered to hide latency (the bounce sampled before the
//! shadow ray, the bounce ray traced before the shadow ray); `rendeq
//! validate` z-tests the two against each other on every bundled scene, so a
//! reordering that changed the expectation would show.
//!
//! It shares with the tuned integrator only the definitions of the
//! estimator's parts: the vertex frame, the MIS weight of light found by a
//! ray, the punctual-light sum, the depth rule. It draws its random numbers
//! in another order, so its images differ in their noise, not their mean.

use glam::Vec3A;

use super::{PathIntegrator, VertexFrame, power_heuristic};
use crate::film::PathSample;
use crate::prepared::PreparedScene;
use crate::sampler::Sampler;
use crate::settings::Strategy;
use crate::shape::offset_ray_origin;

/// The textbook path tracer over the same scene and settings as a
/// [`PathIntegrator`].
pub struct SimplePathIntegrator<'a> {
    base: PathIntegrator<'a>,
}

impl<'a> SimplePathIntegrator<'a> {
    pub fn new(scene: &'a PreparedScene) -> Self {
        Self {
            base: PathIntegrator::new(scene),
        }
    }

    /// Traces one camera path from `origin` along unit direction `dir`.
    pub fn sample(&self, origin: Vec3A, dir: Vec3A, sampler: &mut Sampler) -> PathSample {
        let it = &self.base;
        let mut out = PathSample::default();
        if it.max_depth == 0 {
            return out; // no vertex, not even the camera ray's
        }
        let mut beta = Vec3A::ONE;
        let (mut ray_o, mut ray_d) = (origin, dir);
        // the previous vertex and the BSDF density of the direction that left it
        let (mut prev_p, mut prev_pdf) = (origin, 0.0f32);
        let mut depth = 0u32; // index of the vertex the ray finds (1 = first hit)
        loop {
            out.rays += 1;
            let Some(hit) = it.accel.intersect(ray_o, ray_d, f32::INFINITY) else {
                // L_e of the environment along the escaped ray
                if let Some(env) = it.lights.environment() {
                    let at = env.locate(ray_d);
                    let le = env.radiance_at(&at);
                    let w = it.found_light_weight(depth == 0, prev_pdf, || {
                        it.lights.environment_pdf_at(&at)
                    });
                    out.add(depth + 1, beta * le * w);
                }
                break;
            };
            depth += 1;
            let mat = &it.materials[hit.material as usize];
            let bsdf = mat.bsdf_at(hit.uv);
            let wo = -ray_d;
            if depth == 1 {
                out.albedo = bsdf.albedo();
                out.normal = hit.ns;
            }

            // 1. L_e(x, wo): emission found by the ray
            if mat.is_emissive() {
                let le = mat.emitted(hit.ng, wo);
                let w = it.found_light_weight(depth == 1, prev_pdf, || it.lights.pdf(prev_p, &hit));
                out.add(depth, beta * le * w);
            }
            if !it.allows(depth + 1) {
                out.truncated = it.max_depth < 0;
                break;
            }
            let sh = VertexFrame::new(&hit, wo);
            let wo_local = sh.frame.to_local(wo);
            let origin = offset_ray_origin(hit.p, sh.ng);

            // 2. direct light: one light sample, f cos L / pdf, shadow ray traced now
            if it.strategy != Strategy::Bsdf {
                // the light and its point are chosen from 32 bits each: see `AliasTable`
                let (u_sel, u_light) = (sampler.next_u32(), sampler.next_2d_u32());
                if let Some(ls) = it.lights.sample(hit.p, u_sel, u_light)
                    && ls.wi.dot(sh.ng) > 0.0
                {
                    let wi_local = sh.frame.to_local(ls.wi);
                    let f = bsdf.eval(wo_local, wi_local) * wi_local.z.max(0.0);
                    let d = offset_ray_origin(ls.p, ls.n) - origin;
                    let dist = d.length();
                    if f != Vec3A::ZERO && dist > 0.0 {
                        out.rays += 1;
                        if !it.accel.occluded(origin, d / dist, dist) {
                            let w = match it.strategy {
                                Strategy::Mis => {
                                    power_heuristic(ls.pdf, bsdf.pdf(wo_local, wi_local))
                                }
                                _ => 1.0,
                            };
                            out.add(depth + 1, beta * f * ls.li * (w / ls.pdf));
                        }
                    }
                }
            }
            // ... and the punctual lights, each with one shadow ray
            let (l_delta, rays) = it.delta_lights(&hit, &sh, &bsdf, wo_local, origin);
            out.add(depth + 1, beta * l_delta);
            out.rays += rays;

            // 3. the next direction, from the BSDF: beta *= f cos / pdf
            let (uc, u) = (sampler.next_1d(), sampler.next_2d());
            let Some(bs) = bsdf.sample(wo_local, uc, u) else {
                break;
            };
            let wi = sh.frame.to_world(bs.wi);
            if wi.dot(sh.ng) <= 0.0 {
                break; // below the geometric surface: no energy
            }
            beta *= bs.weight;

            // 4. Russian roulette: survive with q = max(beta) (capped at 1), reweight by 1/q
            if depth >= it.rr_depth {
                let q = beta.max_element().min(1.0);
                if q <= 0.0 || sampler.next_1d() >= q {
                    break;
                }
                beta /= q;
            }
            if beta == Vec3A::ZERO {
                break;
            }

            // 5. the next ray
            (prev_p, prev_pdf) = (hit.p, bs.pdf);
            (ray_o, ray_d) = (origin, wi);
        }
        out
    }
}
