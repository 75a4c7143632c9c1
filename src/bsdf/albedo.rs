//! Directional albedo by quadrature, in f64:
//!
//!   a(wo) = \int_{H^2} f(wo, wi) cos(theta_i) dwi
//!
//! the fraction of light arriving uniformly from the hemisphere that a
//! surface reflects towards wo (equivalently, by reciprocity for the
//! physical models, the energy a ray from wo keeps after one bounce). A
//! material conserves energy iff a(wo) <= 1 for every wo; the classic Phong
//! models, which divide by cos(theta_i), do not
//! ([docs/theory/phong.md](../../docs/theory/phong.md#directional-albedo-of-the-normalized-models)).
//!
//! The integral is taken over the whole sphere of wi on a grid about the
//! mirror direction of wo, with cos(theta') = 1 - 2 x^3 (cells crowd about the
//! lobe, so n = 1000 is resolved), by the midpoint rule; cells that the
//! horizon cuts are integrated again on a finer sub-grid. Only the BSDF's
//! evaluation is in f32, as the renderer's.

use glam::DVec3;

use super::Bsdf;
use crate::frame::Frame;

/// Cells along theta and phi, and midpoint points per cell side.
const RES_THETA: usize = 240;
const RES_PHI: usize = 120;
const IRES: usize = 3;
/// Refinement of the cells the horizon (or the clip plane) cuts.
const IRES_EDGE: usize = 24;

/// Directional albedo of `bsdf` (RGB) at cos(theta_o) = `cos_theta_o`, wo in
/// the local xz plane.
pub fn directional_albedo(bsdf: &Bsdf, cos_theta_o: f64) -> [f64; 3] {
    let c = cos_theta_o.clamp(0.0, 1.0);
    let wo = DVec3::new((1.0 - c * c).max(0.0).sqrt(), 0.0, c);
    reflectance_clipped(bsdf, wo, DVec3::Z)
}

/// \int f(wo, wi) max(0, cos theta_i) dwi over the directions wi with
/// wi . `clip` > 0, in the BSDF's local frame (z = shading normal). With
/// `clip` = z this is the directional albedo; with `clip` the geometric
/// normal it is what the path tracer integrates at a vertex whose shading
/// normal differs from its geometric one (light below the geometric surface
/// is rejected: `docs/theory/rendering-equation.md#shading-frames-and-sidedness`).
pub fn reflectance_clipped(bsdf: &Bsdf, wo: DVec3, clip: DVec3) -> [f64; 3] {
    let wo = wo.normalize();
    let clip = clip.normalize();
    let wo_f = wo.as_vec3a();
    let mirror = DVec3::new(-wo.x, -wo.y, wo.z);
    let frame = Frame::from_normal(mirror.as_vec3a());
    let (fx, fy, fz) = (frame.s.as_dvec3(), frame.t.as_dvec3(), frame.n.as_dvec3());
    let integrand = |x: f64, y: f64| -> DVec3 {
        let cos_t = 1.0 - 2.0 * x * x * x;
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * std::f64::consts::PI * y;
        let wi = fx * (sin_t * phi.cos()) + fy * (sin_t * phi.sin()) + fz * cos_t;
        if wi.z <= 0.0 || wi.dot(clip) <= 0.0 {
            return DVec3::ZERO;
        }
        let f = bsdf.eval(wo_f, wi.as_vec3a());
        // d omega = 2 * 3 x^2 * 2 pi dx dy
        let jac = 12.0 * std::f64::consts::PI * x * x;
        DVec3::new(f.x as f64, f.y as f64, f.z as f64) * (wi.z * jac)
    };
    let (dx, dy) = (1.0 / RES_THETA as f64, 1.0 / RES_PHI as f64);
    let cell = |i: usize, j: usize, ires: usize| -> (DVec3, usize) {
        let mut sum = DVec3::ZERO;
        let mut zeros = 0;
        for a in 0..ires {
            let x = (i as f64 + (a as f64 + 0.5) / ires as f64) * dx;
            for b in 0..ires {
                let y = (j as f64 + (b as f64 + 0.5) / ires as f64) * dy;
                let v = integrand(x, y);
                zeros += (v == DVec3::ZERO) as usize;
                sum += v;
            }
        }
        (sum * (dx * dy / (ires * ires) as f64), zeros)
    };
    let mut total = DVec3::ZERO;
    for i in 0..RES_THETA {
        for j in 0..RES_PHI {
            let (v, zeros) = cell(i, j, IRES);
            total += if zeros > 0 && zeros < IRES * IRES {
                cell(i, j, IRES_EDGE).0
            } else {
                v
            };
        }
    }
    total.to_array()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{PhongBrdf, PhongModel};
    use glam::Vec3A;

    fn phong(kd: f32, ks: f32, n: f32, model: PhongModel) -> Bsdf {
        Bsdf::Phong(PhongBrdf::new(Vec3A::splat(kd), Vec3A::splat(ks), n, model))
    }

    #[test]
    fn lambert_albedo_is_its_colour_at_every_angle() {
        let b = Bsdf::lambert(Vec3A::new(0.2, 0.5, 0.9));
        for deg in [0.0f64, 30.0, 60.0, 85.0] {
            let a = directional_albedo(&b, deg.to_radians().cos());
            for (c, want) in [0.2, 0.5, 0.9].into_iter().enumerate() {
                assert!((a[c] - want).abs() < 2e-4 * want + 1e-6, "{deg}: {a:?}");
            }
        }
    }

    #[test]
    fn normalized_phong_matches_the_documented_table() {
        // docs/theory/phong.md (derived there from the formulas in f64):
        // n = 10 at 0, 45, 85 degrees; n = 1000 at 0, 60 degrees; Blinn n = 10 at 45
        for (model, n, deg, want) in [
            (PhongModel::Phong, 10.0, 0.0, 1.0000),
            (PhongModel::Phong, 10.0, 45.0, 0.7074),
            (PhongModel::Phong, 10.0, 85.0, 0.1713),
            (PhongModel::Phong, 1000.0, 0.0, 1.0000),
            (PhongModel::Phong, 1000.0, 60.0, 0.5000),
            (PhongModel::BlinnPhong, 10.0, 45.0, 0.6070),
            (PhongModel::BlinnPhong, 100.0, 60.0, 0.2651),
        ] {
            let a =
                directional_albedo(&phong(0.0, 1.0, n, model), (deg as f64).to_radians().cos())[0];
            assert!(
                (a - want).abs() < 3e-4,
                "{} n {n} at {deg} deg: {a:.5} vs {want}",
                model.type_name()
            );
        }
        // a mixture is kd + ks a_s
        let a = directional_albedo(
            &phong(0.4, 0.6, 10.0, PhongModel::Phong),
            (45f64).to_radians().cos(),
        );
        assert!((a[0] - (0.4 + 0.6 * 0.7074)).abs() < 3e-4, "{a:?}");
    }

    #[test]
    fn classic_phong_gains_energy_as_the_formula_says() {
        // ks cos^n(alpha) / cos(theta_i) times cos(theta_i), at normal
        // incidence: 2 pi / (n + 1), above 1 for n < 2 pi - 1
        for n in [1.0f32, 3.0, 10.0] {
            let a = directional_albedo(&phong(0.0, 1.0, n, PhongModel::PhongClassic), 1.0)[0];
            let want = 2.0 * std::f64::consts::PI / (n as f64 + 1.0);
            assert!((a - want).abs() < 1e-3 * want, "n {n}: {a} vs {want}");
        }
    }

    #[test]
    fn clipping_by_the_geometric_normal_removes_what_lies_below_it() {
        // Lambert with the clip plane tilted by 90 degrees keeps half of the
        // cosine lobe: the half with wi.x > 0 holds exactly half of it
        let b = Bsdf::lambert(Vec3A::ONE);
        let a = reflectance_clipped(&b, DVec3::Z, DVec3::X)[0];
        assert!((a - 0.5).abs() < 2e-4, "{a}");
        // a clip plane tilted by t keeps (1 + cos t) / 2 of the cosine lobe
        let t = 30f64.to_radians();
        let a = reflectance_clipped(&b, DVec3::Z, DVec3::new(t.sin(), 0.0, t.cos()))[0];
        assert!((a - (1.0 + t.cos()) / 2.0).abs() < 2e-4, "{a}");
    }
}
