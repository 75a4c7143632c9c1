//! Direct lighting at a path vertex, written once for both path tracers (as
//! pbrt-v4's `PathIntegrator::SampleLd`): next-event estimation on one light
//! chosen by the light sampler, weighted against BSDF sampling by the power
//! heuristic, and the delta lights, each with one shadow ray. The estimator
//! is derived in `docs/theory/rendering-equation.md#next-event-estimation`.
//!
//! The functions here return the shadow segment instead of tracing it, so
//! that each integrator decides when to trace: the textbook one at once, the
//! tuned one after the bounce ray, whose latency it hides.

use glam::Vec3A;

use super::{PathContext, Strategy, VertexFrame, power_heuristic};
use crate::bsdf::Bsdf;
use crate::light::{LightSample, ShadowEnd};
use crate::sampler::Sampler;
use crate::shape::offset_ray_origin;

/// A path vertex as direct lighting sees it.
pub(super) struct ShadingPoint<'v> {
    /// The hit point.
    pub p: Vec3A,
    pub sh: &'v VertexFrame,
    pub bsdf: &'v Bsdf,
    /// The direction towards the previous vertex, in the BSDF's frame.
    pub wo_local: Vec3A,
    /// The offset origin every ray leaving the vertex starts from.
    pub origin: Vec3A,
}

/// A shadow segment from a vertex's offset origin, and the radiance it
/// carries to the path (throughput included) if nothing blocks it.
#[derive(Debug, Clone, Copy)]
pub(super) struct ShadowRay {
    pub dir: Vec3A,
    /// The segment's length (infinity towards a directional light).
    pub dist: f32,
    pub l: Vec3A,
}

/// What a light sample reflects at a vertex, and its shadow segment.
struct Reflected {
    /// f cos(theta_i), not yet times the light's `li`.
    f_cos: Vec3A,
    /// The BSDF's density of the light's direction (when asked for: 0 otherwise).
    bsdf_pdf: f32,
    dir: Vec3A,
    dist: f32,
}

/// What the light sample `ls` reflects at the vertex `v`, with the shadow
/// segment from its origin (and the BSDF's density of `ls.wi` if
/// `with_pdf`, for the MIS weight: [`Bsdf::eval_pdf`] computes both at once).
/// `None` where it reflects nothing: light from below the geometric surface
/// (even if the shading normal allows it), a zero BSDF, or a light at the
/// origin itself.
#[inline(always)]
fn reflected(ls: &LightSample, v: &ShadingPoint, with_pdf: bool) -> Option<Reflected> {
    let (sh, bsdf, wo_local, origin) = (v.sh, v.bsdf, v.wo_local, v.origin);
    if ls.wi.dot(sh.ng) <= 0.0 {
        return None;
    }
    let wi_local = sh.frame.to_local(ls.wi);
    let (f, bsdf_pdf) = if with_pdf {
        bsdf.eval_pdf(wo_local, wi_local)
    } else {
        (bsdf.eval(wo_local, wi_local), 0.0)
    };
    let f_cos = f * wi_local.z.max(0.0);
    if f_cos == Vec3A::ZERO {
        return None;
    }
    let (dir, dist) = match ls.end {
        ShadowEnd::Point { p, n } => {
            // end at the light point moved towards the vertex by the
            // ray-origin offset: the light's own surface does not shadow it
            let d = offset_ray_origin(p, n) - origin;
            let dist = d.length();
            if !(dist > 0.0) {
                return None;
            }
            (d / dist, dist)
        }
        ShadowEnd::Infinity => (ls.wi, f32::INFINITY),
    };
    Some(Reflected {
        f_cos,
        bsdf_pdf,
        dir,
        dist,
    })
}

impl PathContext<'_> {
    /// Next-event estimation at a vertex: one light sample (two sampler
    /// draws: the light, then its point), its contribution
    /// beta f cos L w / pdf with the MIS weight w of the strategy, and the
    /// shadow segment that decides it. `None` (and no draws) under
    /// [`Strategy::Bsdf`].
    // always inlined, as when it was written in the loop: called, it costs
    // 2 to 3 % of a render
    #[inline(always)]
    pub(super) fn sample_direct(
        &self,
        v: &ShadingPoint,
        beta: Vec3A,
        sampler: &mut Sampler,
    ) -> Option<ShadowRay> {
        if self.strategy == Strategy::Bsdf {
            return None;
        }
        // lights and environment texels are chosen from 32 bits: see `distribution`
        let (u_sel, u_light) = (sampler.next_u32(), sampler.next_2d_u32());
        let ls = self.lights.sample(v.p, u_sel, u_light)?;
        let mis = self.strategy == Strategy::Mis;
        let r = reflected(&ls, v, mis)?;
        let w = if mis {
            power_heuristic(ls.pdf, r.bsdf_pdf)
        } else {
            1.0
        };
        Some(ShadowRay {
            dir: r.dir,
            dist: r.dist,
            l: beta * r.f_cos * ls.li * (ls.falloff * w / ls.pdf),
        })
    }

    /// Reflected radiance from every delta light at the vertex `v` (before
    /// the path throughput) and the number of shadow rays traced from it: sum_k f(wo, l_k) cos(theta_k) I_k c_spot d(r), over
    /// the unoccluded lights. Exact: a delta light has no sampling noise.
    #[inline]
    pub(super) fn delta_lights(&self, v: &ShadingPoint) -> (Vec3A, u32) {
        let mut l = Vec3A::ZERO;
        let mut rays = 0;
        for light in self.lights.delta() {
            let Some(ls) = light.sample_li(v.p, [0, 0]) else {
                continue;
            };
            let Some(r) = reflected(&ls, v, false) else {
                continue;
            };
            rays += 1;
            if !self.accel.occluded(v.origin, r.dir, r.dist) {
                l += r.f_cos * ls.li * ls.falloff;
            }
        }
        (l, rays)
    }
}
