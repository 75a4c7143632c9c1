//! Directional albedo of the Phong family: how much of the light arriving
//! from all directions a material sends towards wo,
//!
//!   a(theta_o) = kd + ks a_s(theta_o),   a_s = integral of f_s cos(theta_i) over the hemisphere (ks = 1),
//!
//! from the lobes' formulas in f64 (not from the f32 `eval`), and its
//! maximum over incidence angles, which the scene loader's energy check
//! compares with 1 ([docs/theory/phong.md](../../docs/theory/phong.md#energy-conservation)).

use std::f64::consts::PI;

use glam::Vec3A;

use super::phong::PhongModel;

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
                    let norm = super::phong::blinn_phong_normalization_f64(n);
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
pub fn max_glossy_albedo(model: PhongModel, n: f64) -> f64 {
    match model {
        PhongModel::Phong | PhongModel::BlinnPhong => 1.0,
        PhongModel::PhongClassic => 2.0 * PI / (n + 1.0),
        PhongModel::BlinnPhongClassic => 8.0 * PI * (1.0 - (-(n + 2.0) / 2.0).exp2()) / (n + 2.0),
    }
}

/// The largest directional albedo per channel, kd + ks max a_s: the most a
/// material reflects of uniform incident light, in any direction.
pub fn max_directional_albedo(kd: Vec3A, ks: Vec3A, n: f32, model: PhongModel) -> Vec3A {
    kd + ks * max_glossy_albedo(model, n as f64) as f32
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
}
