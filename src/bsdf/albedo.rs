//! Directional albedo, the fraction of light arriving uniformly from the
//! hemisphere that a surface reflects towards wo,
//!
//!   a(wo) = \int_{H^2} f(wo, wi) cos(theta_i) dwi,
//!
//! two ways:
//! - of the Phong family from its lobes' formulas in f64 (not from the f32
//!   `eval`): a(theta_o) = kd + ks a_s(theta_o) ([`glossy_albedo`]), and its
//!   maximum over incidence angles, which the scene loader's energy check
//!   compares with 1 ([docs/theory/phong.md](../../docs/theory/phong.md#energy-conservation));
//! - of any [`Bsdf`] by quadrature of its own `eval` (`directional_albedo`),
//!   so that `rendeq material` measures the implementation, not its formula;
//! - of any [`Bsdf`] by the same quadrature of its *formula* in f64
//!   (`formula_f`, `formula_reflectance_clipped`), written apart from the
//!   BSDF code, and `formula_directional_albedo` (the closed form for
//!   Lambert, [`glossy_albedo`] for the Phong family): the expected values of
//!   `rendeq validate`'s furnace rows, which must not come from the `eval`
//!   they check (a wrong normalization in `eval` would move both). A material conserves energy iff
//!   a(wo) <= 1 for every wo; the classic Phong models, which divide by
//!   cos(theta_i), do not
//!   ([docs/theory/phong.md](../../docs/theory/phong.md#directional-albedo-of-the-normalized-models)).

use std::f64::consts::PI;

use glam::{DVec3, Vec3A};

use super::Bsdf;
use super::phong::PhongModel;
use crate::frame::Frame;

/// a_s(theta_o) of the glossy lobe with ks = 1, for cos(theta_o) in [0, 1],
/// by quadrature: the azimuth in closed form, the polar angle by the midpoint
/// rule in v = c^(n+1), c the cosine of the angle to the mirror direction
/// (Phong lobes) or of the half vector (Blinn lobes), in which the lobe is
/// smooth, on `steps` points between each pair of the angles where the
/// horizon starts or stops cutting the azimuth (there the integrand has a
/// kink or, at normal incidence, a jump). 1024 steps give about 1e-7.
pub fn glossy_albedo(model: PhongModel, n: f64, cos_theta_o: f64, steps: usize) -> f64 {
    let co = cos_theta_o.clamp(0.0, 1.0);
    let so = (1.0 - co * co).sqrt();
    let theta_o = co.acos();
    // c where a = +-b below (Phong: alpha = 90 deg - theta_o; Blinn:
    // 2 theta_h = 90 deg -+ theta_o)
    let breaks: Vec<f64> = match model {
        PhongModel::Phong | PhongModel::PhongClassic => vec![so],
        PhongModel::BlinnPhong | PhongModel::BlinnPhongClassic => vec![
            ((PI / 2.0 - theta_o) / 2.0).cos(),
            ((PI / 2.0 + theta_o) / 2.0).cos(),
        ],
    };
    // the lobe's cosine c, with the rest of the integrand integrated over the azimuth
    let azimuthal = |c: f64| {
        let s = (1.0 - c * c).max(0.0).sqrt();
        match model {
            // about the mirror direction: cos(theta_i) = A + B cos(phi)
            PhongModel::Phong => positive_part(c * co, s * so) * (n + 2.0) / (2.0 * PI),
            PhongModel::PhongClassic => positive_measure(c * co, s * so),
            // about the normal, over the half vector h (d omega_i = 4 wo.h d omega_h):
            // wo.h = t(phi) = A + B cos(phi), cos(theta_i) = 2 t c - cos(theta_o) > 0
            PhongModel::BlinnPhong | PhongModel::BlinnPhongClassic => {
                let (a, b) = (c * co, s * so);
                let t0 = if c > 0.0 {
                    co / (2.0 * c)
                } else {
                    f64::INFINITY
                };
                let phi0 = half_arc(a - t0, b);
                let int_t = 2.0 * (a * phi0 + b * phi0.sin());
                if model == PhongModel::BlinnPhongClassic {
                    4.0 * int_t
                } else {
                    let int_t2 = 2.0
                        * (a * a * phi0
                            + 2.0 * a * b * phi0.sin()
                            + b * b * (phi0 / 2.0 + (2.0 * phi0).sin() / 4.0));
                    let norm = giesen_normalization(n);
                    norm * (8.0 * c * int_t2 - 4.0 * co * int_t)
                }
            }
        }
    };
    // integral of c^n g(c) dc over [0, 1] = integral of g(v^(1/(n+1))) dv / (n+1)
    let mut v: Vec<f64> = breaks
        .iter()
        .map(|c| c.clamp(0.0, 1.0).powf(n + 1.0))
        .collect();
    v.extend([0.0, 1.0]);
    v.sort_by(f64::total_cmp);
    // each piece in v = v0 + L (3 s^2 - 2 s^3), which crowds the points at
    // its ends, where the integrand goes like sqrt (and like v^(1/(n+1)) at 0)
    let mut sum = 0.0;
    for w in v.windows(2) {
        let len = w[1] - w[0];
        if len > 0.0 {
            sum += (0..steps)
                .map(|i| {
                    let t = (i as f64 + 0.5) / steps as f64;
                    let v = w[0] + len * t * t * (3.0 - 2.0 * t);
                    azimuthal(v.powf(1.0 / (n + 1.0))) * 6.0 * t * (1.0 - t)
                })
                .sum::<f64>()
                * len
                / steps as f64;
        }
    }
    sum / (n + 1.0)
}

/// The largest a_s over incidence angles, which all four lobes reach at
/// normal incidence (checked against [`glossy_albedo`] from 0 to 89 degrees
/// for exponents 0 to 10^4): 1 for the normalized models, by their
/// normalization; 2 pi / (n + 1) for `phong_classic` (the lobe's integral
/// over the whole cap about the mirror direction, which the hemisphere cuts
/// unless theta_o = 0); 8 pi (1 - 2^(-(n+2)/2)) / (n + 2) for
/// `blinn_phong_classic` (cos^n(theta_i / 2) over the hemisphere).
pub(crate) fn max_glossy_albedo(model: PhongModel, n: f64) -> f64 {
    match model {
        PhongModel::Phong | PhongModel::BlinnPhong => 1.0,
        PhongModel::PhongClassic => 2.0 * PI / (n + 1.0),
        PhongModel::BlinnPhongClassic => 8.0 * PI * (1.0 - (-(n + 2.0) / 2.0).exp2()) / (n + 2.0),
    }
}

/// The largest directional albedo per channel, kd + ks max a_s: the most a
/// material reflects of uniform incident light, in any direction.
pub(crate) fn max_directional_albedo(kd: Vec3A, ks: Vec3A, n: f32, model: PhongModel) -> Vec3A {
    kd + ks * max_glossy_albedo(model, n as f64) as f32
}

/// Giesen's normalization of the Blinn-Phong lobe, (n+2)(n+4) / (8 pi
/// (2^(-n/2) + n)), written here again rather than taken from the BSDF code,
/// so that the expected values stay independent of the code they check.
fn giesen_normalization(n: f64) -> f64 {
    (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-n / 2.0).exp2() + n))
}

/// f(wo, wi) (without the cosine) of a Phong-family material from its
/// formula in f64, in the local frame (z = normal), both directions above
/// the surface: kd / pi + ks N(n) cos^n(lobe), divided by cos(theta_i) for
/// the classic models (the table of `bsdf/phong.rs`). Independent of
/// [`crate::bsdf::PhongBrdf`]'s code.
pub(crate) fn phong_formula(
    kd: DVec3,
    ks: DVec3,
    n: f64,
    model: PhongModel,
    wo: DVec3,
    wi: DVec3,
) -> DVec3 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return DVec3::ZERO;
    }
    let c = match model {
        PhongModel::Phong | PhongModel::PhongClassic => wi.dot(DVec3::new(-wo.x, -wo.y, wo.z)),
        PhongModel::BlinnPhong | PhongModel::BlinnPhongClassic => (wo + wi).normalize_or_zero().z,
    };
    let lobe = if c > 0.0 { c.powf(n) } else { 0.0 };
    let lobe = match model {
        PhongModel::Phong => lobe * (n + 2.0) / (2.0 * PI),
        PhongModel::BlinnPhong => lobe * giesen_normalization(n),
        PhongModel::PhongClassic | PhongModel::BlinnPhongClassic => lobe / wi.z,
    };
    kd / PI + ks * lobe
}

/// f(wo, wi) of `bsdf` from its formula ([`phong_formula`]; albedo / pi for
/// Lambert), read off the material's parameters, not its `eval`.
pub(crate) fn formula_f(bsdf: &Bsdf, wo: DVec3, wi: DVec3) -> DVec3 {
    match bsdf {
        Bsdf::Lambert(l) => {
            if wo.z <= 0.0 || wi.z <= 0.0 {
                DVec3::ZERO
            } else {
                l.albedo.as_dvec3() / PI
            }
        }
        Bsdf::Phong(p) => phong_formula(
            p.kd.as_dvec3(),
            p.ks.as_dvec3(),
            p.exponent as f64,
            p.model,
            wo,
            wi,
        ),
    }
}

/// The directional albedo of `bsdf` from its formula: the albedo itself for
/// Lambert (closed form), kd + ks a_s(theta_o) for the Phong family
/// ([`glossy_albedo`], 1024 steps, about 1e-7).
pub(crate) fn formula_directional_albedo(bsdf: &Bsdf, cos_theta_o: f64) -> [f64; 3] {
    match bsdf {
        Bsdf::Lambert(l) => l.albedo.as_dvec3().to_array(),
        Bsdf::Phong(p) => {
            let a = glossy_albedo(p.model, p.exponent as f64, cos_theta_o, 1024);
            (p.kd.as_dvec3() + p.ks.as_dvec3() * a).to_array()
        }
    }
}

/// [`reflectance_clipped`] of the formula ([`formula_f`]) instead of `eval`.
pub(crate) fn formula_reflectance_clipped(bsdf: &Bsdf, wo: DVec3, clip: DVec3) -> [f64; 3] {
    reflectance_clipped_of(&|wo, wi| formula_f(bsdf, wo, wi), wo, clip)
}

/// Half the arc length of {phi: a + b cos(phi) > 0} (b >= 0): pi, 0, or acos(-a/b).
fn half_arc(a: f64, b: f64) -> f64 {
    if a >= b {
        PI
    } else if a <= -b {
        0.0
    } else {
        (-a / b).acos()
    }
}

/// The integral over phi in [0, 2 pi) of max(0, a + b cos(phi)), b >= 0.
fn positive_part(a: f64, b: f64) -> f64 {
    let phi0 = half_arc(a, b);
    2.0 * (a * phi0 + b * phi0.sin())
}

/// The measure of {phi in [0, 2 pi): a + b cos(phi) > 0}, b >= 0.
fn positive_measure(a: f64, b: f64) -> f64 {
    2.0 * half_arc(a, b)
}

// The integral is taken over the whole sphere of wi on a grid about the
// mirror direction of wo, with cos(theta') = 1 - 2 x^3 (cells crowd about the
// lobe, so n = 1000 is resolved), by the midpoint rule; cells that the
// horizon cuts are integrated again on a finer sub-grid. Only the BSDF's
// evaluation is in f32, as the renderer's.

/// Cells along theta and phi, and midpoint points per cell side.
const RES_THETA: usize = 240;
const RES_PHI: usize = 120;
const IRES: usize = 3;
/// Refinement of the cells the horizon (or the clip plane) cuts.
const IRES_EDGE: usize = 24;

/// Directional albedo of `bsdf` (RGB) at cos(theta_o) = `cos_theta_o`, wo in
/// the local xz plane.
pub(crate) fn directional_albedo(bsdf: &Bsdf, cos_theta_o: f64) -> [f64; 3] {
    let c = cos_theta_o.clamp(0.0, 1.0);
    let wo = DVec3::new((1.0 - c * c).max(0.0).sqrt(), 0.0, c);
    reflectance_clipped(bsdf, wo, DVec3::Z)
}

/// \int f(wo, wi) max(0, cos theta_i) dwi over the directions wi with
/// wi . `clip` > 0, in the BSDF's local frame (z = shading normal). With
/// `clip` = z this is the directional albedo; with `clip` the geometric
/// normal it is what the path tracer integrates at a vertex whose shading
/// normal differs from its geometric one (light below the geometric surface
/// is rejected: `docs/theory/rendering-equation.md#shading-normals`).
pub(crate) fn reflectance_clipped(bsdf: &Bsdf, wo: DVec3, clip: DVec3) -> [f64; 3] {
    let eval = |wo: DVec3, wi: DVec3| bsdf.eval(wo.as_vec3a(), wi.as_vec3a()).as_dvec3();
    reflectance_clipped_of(&eval, wo, clip)
}

/// The quadrature of [`reflectance_clipped`] for any f(wo, wi) (without the cosine).
pub(crate) fn reflectance_clipped_of(
    f: &dyn Fn(DVec3, DVec3) -> DVec3,
    wo: DVec3,
    clip: DVec3,
) -> [f64; 3] {
    let wo = wo.normalize();
    let clip = clip.normalize();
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
        // d omega = 2 * 3 x^2 * 2 pi dx dy
        let jac = 12.0 * std::f64::consts::PI * x * x;
        f(wo, wi) * (wi.z * jac)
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

    const MODELS: [PhongModel; 4] = [
        PhongModel::Phong,
        PhongModel::PhongClassic,
        PhongModel::BlinnPhong,
        PhongModel::BlinnPhongClassic,
    ];

    /// At normal incidence the quadrature gives the closed forms, among them
    /// the pi (phong_classic, n = 1) and 2.06 (blinn_phong_classic, n = 10).
    #[test]
    fn quadrature_at_normal_incidence_is_the_closed_form() {
        for model in MODELS {
            for n in [0.0, 0.3, 1.0, 10.0, 100.0, 1e4] {
                let q = glossy_albedo(model, n, 1.0, 1024);
                let c = max_glossy_albedo(model, n);
                assert!((q - c).abs() < 1e-5 * c, "{model:?} n {n}: {q} vs {c}");
            }
        }
        assert!((max_glossy_albedo(PhongModel::PhongClassic, 1.0) - PI).abs() < 1e-12);
        let b = max_glossy_albedo(PhongModel::BlinnPhongClassic, 10.0);
        assert!((b - 2.0617).abs() < 1e-4, "{b}");
    }

    /// No incidence angle reflects more than normal incidence, for any model
    /// and exponents from 0 to 10^4, so the maximum is the closed form.
    #[test]
    fn the_maximum_over_incidence_angles_is_at_normal_incidence() {
        for model in MODELS {
            for n in [
                0.0, 0.05, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0, 1000.0, 1e4,
            ] {
                let max = max_glossy_albedo(model, n);
                for deg in 1..90 {
                    let a = glossy_albedo(model, n, (deg as f64).to_radians().cos(), 1024);
                    assert!(
                        a <= max * (1.0 + 1e-6),
                        "{model:?} n {n} at {deg} degrees: {a} > {max}"
                    );
                }
            }
        }
    }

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
            (PhongModel::Phong, 10.0, 0.0f64, 1.0000),
            (PhongModel::Phong, 10.0, 45.0, 0.7074),
            (PhongModel::Phong, 10.0, 85.0, 0.1713),
            (PhongModel::Phong, 1000.0, 0.0, 1.0000),
            (PhongModel::Phong, 1000.0, 60.0, 0.5000),
            (PhongModel::BlinnPhong, 10.0, 45.0, 0.6070),
            (PhongModel::BlinnPhong, 100.0, 60.0, 0.2651),
        ] {
            let a = directional_albedo(&phong(0.0, 1.0, n, model), deg.to_radians().cos())[0];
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

    /// The formula quadrature and the `eval` quadrature agree (so the formula
    /// copy is the model the code implements), for every model, clipped and not.
    #[test]
    fn the_formula_and_the_eval_quadratures_agree() {
        let t = 20f64.to_radians();
        let clip = DVec3::new(t.sin(), 0.0, t.cos());
        for model in MODELS {
            for (kd, ks, n) in [(0.0, 1.0, 1.0), (0.3, 0.6, 10.0), (0.2, 0.7, 300.0)] {
                let b = phong(kd, ks, n, model);
                for deg in [0.0f64, 30.0, 70.0] {
                    let wo = DVec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
                    for c in [DVec3::Z, clip] {
                        let (e, f) = (
                            reflectance_clipped(&b, wo, c)[0],
                            formula_reflectance_clipped(&b, wo, c)[0],
                        );
                        assert!(
                            (e - f).abs() < 2e-5 * f.max(1.0),
                            "{model:?} n {n} {deg} deg: {e} vs {f}"
                        );
                    }
                    let a = formula_directional_albedo(&b, wo.z)[0];
                    let f = formula_reflectance_clipped(&b, wo, DVec3::Z)[0];
                    assert!(
                        (a - f).abs() < 3e-4 * a.max(1.0),
                        "{model:?} n {n} {deg} deg: {a} vs {f}"
                    );
                }
            }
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
