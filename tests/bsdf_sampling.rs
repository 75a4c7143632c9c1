//! The BSDF sampling routines against their pdfs (chi-square), per-sample
//! consistency of sample/eval/pdf, reciprocity, and the directional albedo of
//! the Phong family by quadrature against the table in
//! docs/theory/phong.md#directional-albedo-of-the-normalized-models.

mod common;

use common::chi2::{SphereGrid, assert_chi2, u2, uc};
use glam::{DVec3, Vec2, Vec3A};
use rendeq::bsdf::Bsdf;
use rendeq::bsdf::{PhongBrdf, PhongModel};
use rendeq::sampler::Sampler;

fn phong(kd: f32, ks: f32, n: f32, model: PhongModel) -> Bsdf {
    Bsdf::Phong(PhongBrdf::new(Vec3A::splat(kd), Vec3A::splat(ks), n, model))
}

/// wo at `deg` degrees from the normal, in the xz plane.
fn wo_at(deg: f32) -> Vec3A {
    let t = deg.to_radians();
    Vec3A::new(t.sin(), 0.0, t.cos())
}

fn mirror(wo: Vec3A) -> Vec3A {
    Vec3A::new(-wo.x, -wo.y, wo.z)
}

/// One chi-square case: `bsdf.sample` against `bsdf.pdf` for one wo, on
/// `grid` with `ires` x `ires` quadrature points per cell.
struct BsdfCase {
    name: String,
    bsdf: Bsdf,
    wo: Vec3A,
    grid: SphereGrid,
    ires: usize,
}

fn case(name: impl Into<String>, bsdf: Bsdf, wo: Vec3A, grid: SphereGrid, ires: usize) -> BsdfCase {
    BsdfCase {
        name: name.into(),
        bsdf,
        wo,
        grid,
        ires,
    }
}

/// Chi-square of the case, plus the check that the accepted fraction equals
/// the pdf's mass.
fn check_bsdf(c: &BsdfCase) {
    let (bsdf, wo) = (c.bsdf, c.wo);
    let out = assert_chi2(
        &c.name,
        &c.grid,
        c.ires,
        |u| bsdf.sample(wo, uc(u), u2(u)).map(|s| s.wi),
        |wi| bsdf.pdf(wo, wi) as f64,
    );
    out.assert_mass_consistent(&c.name, 2e-4);
}

fn lambert_cases() -> Vec<BsdfCase> {
    let b = Bsdf::lambert(Vec3A::splat(0.7));
    [0.0, 60.0]
        .map(|deg| {
            case(
                format!("lambert wo {deg}"),
                b,
                wo_at(deg),
                SphereGrid::equal_area(),
                4,
            )
        })
        .into()
}

fn phong_broad_lobe_cases() -> Vec<BsdfCase> {
    // n = 1 and 10: the equal-area grid about the normal resolves the lobe
    let mut v = Vec::new();
    for n in [1.0, 10.0] {
        for deg in [0.0, 30.0, 60.0, 80.0] {
            v.push(case(
                format!("phong n {n} wo {deg}"),
                phong(0.0, 1.0, n, PhongModel::Phong),
                wo_at(deg),
                SphereGrid::equal_area(),
                8,
            ));
        }
    }
    v
}

fn phong_sharp_lobe_cases() -> Vec<BsdfCase> {
    // n = 100 and 1000: a grid concentrated on the mirror direction
    let mut v = Vec::new();
    for n in [100.0, 1000.0] {
        for deg in [0.0, 30.0, 60.0] {
            let wo = wo_at(deg);
            v.push(case(
                format!("phong n {n} wo {deg}"),
                phong(0.0, 1.0, n, PhongModel::Phong),
                wo,
                SphereGrid::about(mirror(wo), 3.0),
                8,
            ));
        }
    }
    // grazing: the lobe is cut by the horizon; the horizon-aligned grid, finer integration
    v.push(case(
        "phong n 100 wo 80",
        phong(0.0, 1.0, 100.0, PhongModel::Phong),
        wo_at(80.0),
        SphereGrid::equal_area(),
        16,
    ));
    v
}

fn phong_mixture_cases() -> Vec<BsdfCase> {
    let wo = wo_at(30.0);
    // coloured lobes: the lobe choice follows luminance, not a channel
    let coloured = Bsdf::Phong(PhongBrdf::new(
        Vec3A::new(0.6, 0.1, 0.05),
        Vec3A::new(0.1, 0.3, 0.4),
        20.0,
        PhongModel::Phong,
    ));
    vec![
        case(
            "phong mixture kd 0.5 ks 0.5 n 10 wo 45",
            phong(0.5, 0.5, 10.0, PhongModel::Phong),
            wo_at(45.0),
            SphereGrid::equal_area(),
            8,
        ),
        case(
            "phong mixture kd 0.3 ks 0.6 n 200 wo 30",
            phong(0.3, 0.6, 200.0, PhongModel::Phong),
            wo,
            SphereGrid::about(mirror(wo), 3.0),
            8,
        ),
        case(
            "phong mixture coloured n 20 wo 50",
            coloured,
            wo_at(50.0),
            SphereGrid::equal_area(),
            8,
        ),
    ]
}

fn blinn_phong_and_classic_cases() -> Vec<BsdfCase> {
    let mut v = Vec::new();
    for (n, deg) in [(10.0, 30.0), (10.0, 70.0)] {
        v.push(case(
            format!("blinn_phong n {n} wo {deg}"),
            phong(0.0, 1.0, n, PhongModel::BlinnPhong),
            wo_at(deg),
            SphereGrid::equal_area(),
            8,
        ));
    }
    let wo = wo_at(30.0);
    v.extend([
        case(
            "blinn_phong n 1000 wo 30",
            phong(0.0, 1.0, 1000.0, PhongModel::BlinnPhong),
            wo,
            SphereGrid::about(mirror(wo), 3.0),
            8,
        ),
        case(
            "blinn_phong mixture kd 0.4 ks 0.6 n 50 wo 20",
            phong(0.4, 0.6, 50.0, PhongModel::BlinnPhong),
            wo_at(20.0),
            SphereGrid::equal_area(),
            8,
        ),
        case(
            "phong_classic n 10 wo 45",
            phong(0.2, 0.5, 10.0, PhongModel::PhongClassic),
            wo_at(45.0),
            SphereGrid::equal_area(),
            8,
        ),
        case(
            "blinn_phong_classic n 50 wo 45",
            phong(0.2, 0.5, 50.0, PhongModel::BlinnPhongClassic),
            wo_at(45.0),
            SphereGrid::equal_area(),
            8,
        ),
    ]);
    v
}

#[test]
fn chi2_lambert() {
    lambert_cases().iter().for_each(check_bsdf);
}

#[test]
fn chi2_phong_broad_lobes() {
    phong_broad_lobe_cases().iter().for_each(check_bsdf);
}

#[test]
fn chi2_phong_sharp_lobes() {
    phong_sharp_lobe_cases().iter().for_each(check_bsdf);
}

#[test]
fn chi2_phong_diffuse_glossy_mixture() {
    phong_mixture_cases().iter().for_each(check_bsdf);
}

#[test]
fn chi2_blinn_phong_and_classic_models() {
    blinn_phong_and_classic_cases().iter().for_each(check_bsdf);
}

/// The suite's Sidak count lists exactly the cases above
/// ([`common::chi2::BSDF_CASES`]).
#[test]
fn the_sidak_count_lists_every_bsdf_case() {
    let names: Vec<String> = [
        lambert_cases(),
        phong_broad_lobe_cases(),
        phong_sharp_lobe_cases(),
        phong_mixture_cases(),
        blinn_phong_and_classic_cases(),
    ]
    .into_iter()
    .flatten()
    .map(|c| c.name)
    .collect();
    common::chi2::assert_cases_listed(&names, common::chi2::BSDF_CASES);
}

/// Every BSDF the suite knows, for the per-sample checks.
fn all_bsdfs() -> Vec<(String, Bsdf)> {
    let mut v = vec![(
        "lambert".to_string(),
        Bsdf::lambert(Vec3A::new(0.2, 0.5, 0.9)),
    )];
    for model in [
        PhongModel::Phong,
        PhongModel::PhongClassic,
        PhongModel::BlinnPhong,
        PhongModel::BlinnPhongClassic,
    ] {
        for (kd, ks, n) in [
            (0.0, 1.0, 1.0),
            (0.3, 0.6, 10.0),
            (0.5, 0.5, 100.0),
            (0.0, 1.0, 1000.0),
        ] {
            v.push((
                format!("{} kd {kd} ks {ks} n {n}", model.type_name()),
                phong(kd, ks, n, model),
            ));
        }
        v.push((
            format!("{} coloured", model.type_name()),
            Bsdf::Phong(PhongBrdf::new(
                Vec3A::new(0.5, 0.2, 0.1),
                Vec3A::new(0.1, 0.4, 0.6),
                0.0,
                model,
            )),
        ));
    }
    v
}

/// f(wo, wi) and the sampling density of `b` from the formulas of
/// docs/theory/phong.md (and Lambert's albedo / pi, cos / pi), in f64 and
/// without the BSDF code: the lobe choice w_s = lum(ks) / (lum(kd) + lum(ks))
/// with Rec. 709 luminance, the Phong lobes' pdf (n+1)/(2 pi) cos^n(alpha),
/// the Blinn lobes' (n+1)/(2 pi) cos^n(theta_h) / (4 wo.h). Both directions
/// above the surface.
fn reference_f_and_pdf(b: &Bsdf, wo: Vec3A, wi: Vec3A) -> (DVec3, f64) {
    use std::f64::consts::PI;
    let (wo, wi) = (wo.as_dvec3(), wi.as_dvec3());
    let cosine = wi.z / PI;
    let p = match b {
        Bsdf::Lambert(l) => return (l.albedo.as_dvec3() / PI, cosine),
        Bsdf::Phong(p) => p,
    };
    let (kd, ks, n) = (p.kd.as_dvec3(), p.ks.as_dvec3(), p.exponent as f64);
    let lobe = |c: f64| if c > 0.0 { c.powf(n) } else { 0.0 };
    let h = (wo + wi).normalize();
    let mirror = DVec3::new(-wo.x, -wo.y, wo.z);
    let (f_s, pdf_s) = match p.model {
        PhongModel::Phong | PhongModel::PhongClassic => {
            let c = wi.dot(mirror);
            let norm = if p.model == PhongModel::Phong {
                (n + 2.0) / (2.0 * PI)
            } else {
                1.0 / wi.z
            };
            (norm * lobe(c), (n + 1.0) / (2.0 * PI) * lobe(c))
        }
        PhongModel::BlinnPhong | PhongModel::BlinnPhongClassic => {
            let norm = if p.model == PhongModel::BlinnPhong {
                (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-n / 2.0).exp2() + n))
            } else {
                1.0 / wi.z
            };
            let wo_h = wo.dot(h);
            let pdf = if wo_h > 0.0 {
                (n + 1.0) / (2.0 * PI) * lobe(h.z) / (4.0 * wo_h)
            } else {
                0.0
            };
            (norm * lobe(h.z), pdf)
        }
    };
    let lum = |c: DVec3| c.dot(DVec3::new(0.2126, 0.7152, 0.0722));
    let w_s = if lum(kd) + lum(ks) > 0.0 {
        lum(ks) / (lum(kd) + lum(ks))
    } else {
        0.0
    };
    (kd / PI + ks * f_s, w_s * pdf_s + (1.0 - w_s) * cosine)
}

/// Relative difference, with `floor` for values near zero.
fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

/// Every BSDF's sample (its f, pdf and weight f cos / pdf), eval and pdf
/// equal [`reference_f_and_pdf`], to f32 rounding (2e-4 relative: cos^1000
/// in f32 is good to about n ulps), for sampled directions and for random
/// pairs; below the surface both are zero.
#[test]
fn sample_eval_and_pdf_follow_the_formulas() {
    let mut rng = Sampler::new(1, 2, 3);
    let tol = 2e-4;
    for (name, b) in all_bsdfs() {
        for deg in [0.0, 20.0, 45.0, 70.0, 85.0] {
            let wo = wo_at(deg);
            for _ in 0..4000 {
                let (uc, u) = (rng.next_1d(), rng.next_2d());
                let Some(s) = b.sample(wo, uc, u) else {
                    continue;
                };
                assert!(s.wi.z > 0.0, "{name}: sample below the surface");
                let (f, pdf) = reference_f_and_pdf(&b, wo, s.wi);
                let w = f * s.wi.z as f64 / pdf;
                for c in 0..3 {
                    assert!(
                        rel(s.f[c] as f64, f[c], 1e-6) < tol
                            && rel(s.weight[c] as f64, w[c], 1e-6) < tol,
                        "{name} wo {deg} wi {}: f {} vs {f}, weight {} vs f cos/pdf {w}",
                        s.wi,
                        s.f,
                        s.weight
                    );
                }
                assert!(
                    rel(s.pdf as f64, pdf, 1e-6) < tol,
                    "{name} wo {deg}: sample pdf {} vs {pdf}",
                    s.pdf
                );
            }
            for _ in 0..2000 {
                let wi = random_upper(&mut rng);
                let (f, pdf) = reference_f_and_pdf(&b, wo, wi);
                let (got_f, got_pdf) = (b.eval(wo, wi), b.pdf(wo, wi) as f64);
                for c in 0..3 {
                    assert!(
                        rel(got_f[c] as f64, f[c], 1e-6) < tol,
                        "{name} wo {deg} wi {wi}: eval {got_f} vs {f}"
                    );
                }
                assert!(
                    rel(got_pdf, pdf, 1e-6) < tol,
                    "{name} wo {deg} wi {wi}: pdf {got_pdf} vs {pdf}"
                );
            }
            // below the surface: no value, no density
            let below = Vec3A::new(0.3, 0.2, -0.5).normalize();
            assert_eq!(b.eval(wo, below), Vec3A::ZERO, "{name}");
            assert_eq!(b.pdf(wo, below), 0.0, "{name}");
        }
    }
}

fn random_upper(rng: &mut Sampler) -> Vec3A {
    let w = rendeq::warp::square_to_uniform_sphere(rng.next_2d());
    Vec3A::new(w.x, w.y, w.z.abs().max(1e-3)).normalize()
}

/// Largest relative asymmetry |f(a,b) - f(b,a)| / max over random pairs.
fn max_asymmetry(b: &Bsdf, pairs: usize) -> f32 {
    let mut rng = Sampler::new(9, 9, 9);
    let mut worst = 0.0f32;
    for _ in 0..pairs {
        let (a, c) = (random_upper(&mut rng), random_upper(&mut rng));
        let (f1, f2) = (b.eval(a, c), b.eval(c, a));
        let m = f1.max(f2).max_element();
        if m > 1e-6 {
            worst = worst.max((f1 - f2).abs().max_element() / m);
        }
    }
    worst
}

#[test]
fn reciprocity() {
    let physical = [
        ("lambert", Bsdf::lambert(Vec3A::splat(0.6))),
        ("phong n 10", phong(0.3, 0.6, 10.0, PhongModel::Phong)),
        ("phong n 500", phong(0.0, 1.0, 500.0, PhongModel::Phong)),
        (
            "blinn_phong n 30",
            phong(0.3, 0.6, 30.0, PhongModel::BlinnPhong),
        ),
    ];
    for (name, b) in physical {
        let a = max_asymmetry(&b, 20_000);
        assert!(a < 1e-4, "{name} is not reciprocal: relative asymmetry {a}");
    }
    // the classic models divide by cos(theta_i): not reciprocal, as the lecture says
    for (name, b) in [
        (
            "phong_classic",
            phong(0.0, 1.0, 10.0, PhongModel::PhongClassic),
        ),
        (
            "blinn_phong_classic",
            phong(0.0, 1.0, 10.0, PhongModel::BlinnPhongClassic),
        ),
    ] {
        let a = max_asymmetry(&b, 20_000);
        assert!(
            a > 0.5,
            "{name} should not be reciprocal, but the largest relative asymmetry is {a}"
        );
    }
}

/// Directional albedo a(wo) = integral of f cos(theta_i) over the hemisphere, by
/// quadrature on a grid concentrated on the lobe.
fn albedo(b: &Bsdf, wo: Vec3A, axis: Vec3A) -> f64 {
    let grid = SphereGrid {
        res_theta: 400,
        res_phi: 200,
        ..SphereGrid::about(axis, 3.0)
    };
    grid.integrate(4, &|wi| (b.eval(wo, wi).x * wi.z.max(0.0)) as f64)
}

/// The documented table (docs/theory/phong.md#directional-albedo-of-the-normalized-models):
/// glossy-lobe albedo with ks = 1, kd = 0, rows n = 1, 10, 100, 1000, columns
/// theta_o = 0, 30, 45, 60, 75, 85 degrees.
const ANGLES: [f32; 6] = [0.0, 30.0, 45.0, 60.0, 75.0, 85.0];
const EXPONENTS: [f32; 4] = [1.0, 10.0, 100.0, 1000.0];
// the formulas' values (`albedo_tables_are_derived_from_the_formulas`);
// 0.7071 is cos 45 deg because a_s -> cos(theta_o) for large n
#[allow(clippy::approx_constant)]
const PHONG_TABLE: [[f64; 6]; 4] = [
    [1.0000, 0.8808, 0.7554, 0.6090, 0.4584, 0.3631],
    [1.0000, 0.8660, 0.7074, 0.5047, 0.2919, 0.1713],
    [1.0000, 0.8660, 0.7071, 0.5000, 0.2589, 0.0976],
    [1.0000, 0.8660, 0.7071, 0.5000, 0.2588, 0.0872],
];
const BLINN_TABLE: [[f64; 6]; 4] = [
    [1.0000, 0.9548, 0.8983, 0.8189, 0.7159, 0.6326],
    [1.0000, 0.8046, 0.6070, 0.4003, 0.2240, 0.1349],
    [1.0000, 0.7550, 0.5100, 0.2651, 0.0861, 0.0246],
    [1.0000, 0.7505, 0.5010, 0.2515, 0.0689, 0.0096],
];

/// The normalized Phong lobe's albedo from its formula alone, in f64 and
/// without the BSDF code: ks = 1, f cos = (n+2)/(2 pi) cos^n(alpha) cos(theta_i)
/// over the upper hemisphere. About the mirror direction (polar angle theta_o),
/// with u = cos alpha, the azimuthal integral of max(0, cos theta_i) =
/// max(0, A + B cos phi), A = u cos theta_o, B = sin alpha sin theta_o, has a
/// closed form; the rest is a 1D integral, taken in v = u^(n+1), where it is
/// smooth, by the midpoint rule.
fn phong_albedo_from_formula(n: f64, theta_o_deg: f64) -> f64 {
    let t = theta_o_deg.to_radians();
    let azimuthal = |u: f64| {
        let (a, b) = (u * t.cos(), (1.0 - u * u).max(0.0).sqrt() * t.sin());
        if a >= b {
            2.0 * std::f64::consts::PI * a
        } else if a <= -b {
            0.0
        } else {
            let phi0 = (-a / b).acos();
            2.0 * (a * phi0 + b * phi0.sin())
        }
    };
    let steps = 200_000;
    let sum: f64 = (0..steps)
        .map(|i| azimuthal(((i as f64 + 0.5) / steps as f64).powf(1.0 / (n + 1.0))))
        .sum();
    (n + 2.0) / (2.0 * std::f64::consts::PI * (n + 1.0)) * sum / steps as f64
}

/// The normalized Blinn-Phong lobe's albedo from its formula alone, in f64:
/// ks = 1, f cos = N(n) cos^n(theta_h) cos(theta_i), N = Giesen's
/// (n+2)(n+4) / (8 pi (2^(-n/2) + n)). Integrated over the half vector h
/// (dw_i = 4 (w_o.h) dw_h), with v = cos^(n+1)(theta_h), where the lobe is
/// smooth, by a 2D midpoint rule.
fn blinn_albedo_from_formula(n: f64, theta_o_deg: f64, res: usize) -> f64 {
    use std::f64::consts::PI;
    let norm = (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-n / 2.0).exp2() + n));
    let t = theta_o_deg.to_radians();
    let wo = glam::DVec3::new(t.sin(), 0.0, t.cos());
    let (nv, nphi) = (res, res);
    let mut sum = 0.0;
    for i in 0..nv {
        let v = (i as f64 + 0.5) / nv as f64;
        let cos_h = v.powf(1.0 / (n + 1.0));
        let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
        for j in 0..nphi {
            let phi = 2.0 * PI * (j as f64 + 0.5) / nphi as f64;
            let h = glam::DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let wo_h = wo.dot(h);
            let cos_i = 2.0 * wo_h * h.z - wo.z; // (reflect wo about h).z
            if wo_h > 0.0 && cos_i > 0.0 {
                sum += cos_i * 4.0 * wo_h;
            }
        }
    }
    // cos^n(theta_h) sin(theta_h) d theta_h d phi = dv d phi / (n + 1)
    norm * sum / (nv * nphi) as f64 * 2.0 * PI / (n + 1.0)
}

/// The albedo tables are the formulas', not a snapshot of the code: every
/// entry equals the independent integrals above to its 4 printed decimals
/// (5e-5), plus the integral's own error, bounded by the difference between
/// two resolutions (the 1D integral's is below 1e-6).
#[test]
fn albedo_tables_are_derived_from_the_formulas() {
    for (r, &n) in EXPONENTS.iter().enumerate() {
        for (c, &deg) in ANGLES.iter().enumerate() {
            let (n, deg) = (n as f64, deg as f64);
            let blinn = blinn_albedo_from_formula(n, deg, 1200);
            let blinn_err = (blinn - blinn_albedo_from_formula(n, deg, 600)).abs();
            for (name, a, err, table) in [
                (
                    "phong",
                    phong_albedo_from_formula(n, deg),
                    1e-6,
                    PHONG_TABLE[r][c],
                ),
                ("blinn_phong", blinn, blinn_err, BLINN_TABLE[r][c]),
            ] {
                assert!(
                    (a - table).abs() <= 5e-5 + err,
                    "{name} n {n} theta_o {deg}: formula {a:.6} (+- {err:.1e}), table {table}"
                );
            }
        }
    }
}

#[test]
fn directional_albedo_matches_documented_table() {
    for (model, table) in [
        (PhongModel::Phong, PHONG_TABLE),
        (PhongModel::BlinnPhong, BLINN_TABLE),
    ] {
        for (r, &n) in EXPONENTS.iter().enumerate() {
            let b = phong(0.0, 1.0, n, model);
            let mut prev = f64::INFINITY;
            let mut row = Vec::new();
            for (c, &deg) in ANGLES.iter().enumerate() {
                let wo = wo_at(deg);
                let a = albedo(&b, wo, mirror(wo));
                row.push(format!("{a:.4}"));
                // and the library's f64 quadrature of the formula (bsdf::albedo,
                // which the energy check and a material report use)
                let cos_o = (deg as f64).to_radians().cos();
                let lib = rendeq::bsdf::albedo::glossy_albedo(model, n as f64, cos_o, 1024);
                assert!(
                    (lib - table[r][c]).abs() <= 5e-5,
                    "{} n {n} theta_o {deg}: bsdf::albedo {lib:.6}, table {}",
                    model.type_name(),
                    table[r][c]
                );
                assert!(
                    (a - table[r][c]).abs() < 1.5e-4,
                    "{} n {n} theta_o {deg}: quadrature {a:.5}, table {}",
                    model.type_name(),
                    table[r][c]
                );
                assert!(a <= 1.0 + 1e-4, "albedo above 1");
                assert!(a <= prev + 1e-6, "albedo must fall towards grazing");
                prev = a;
            }
            eprintln!("{} n {n}: {}", model.type_name(), row.join(" | "));
        }
    }
}

#[test]
fn mixture_albedo_is_kd_plus_ks_times_lobe_albedo() {
    // a = kd + ks a_s(wo): the energy bound kd + ks <= 1 follows from a_s <= 1
    let wo = wo_at(45.0);
    let b = phong(0.4, 0.6, 10.0, PhongModel::Phong);
    let a = albedo(&b, wo, Vec3A::Z);
    let expected = 0.4 + 0.6 * PHONG_TABLE[1][2];
    assert!((a - expected).abs() < 2e-4, "{a} vs {expected}");
}

#[test]
fn classic_models_gain_energy() {
    // with ks = 1 the classic Phong reflects more than it receives: its lobe
    // albedo at normal incidence is 2 pi/(n+1) (n = 1: pi)
    let b = phong(0.0, 1.0, 1.0, PhongModel::PhongClassic);
    let a = albedo(&b, Vec3A::Z, Vec3A::Z);
    assert!((a - std::f64::consts::PI).abs() < 1e-3, "{a}");
    // the Monte Carlo estimate through sample() agrees with the quadrature
    let mut rng = Sampler::new(4, 5, 6);
    let n = 200_000;
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let w = b
            .sample(
                Vec3A::Z,
                rng.next_1d(),
                Vec2::new(rng.next_1d(), rng.next_1d()),
            )
            .map_or(0.0, |s| s.weight.x as f64);
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    let se = ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
    // at normal incidence every weight is 2 pi/(n+1): zero variance, float rounding only
    assert!(
        (mean - a).abs() < 4.0 * se + 1e-5 * a,
        "{mean} +- {se} vs {a}"
    );
}

#[test]
fn chi2_harness_rejects_a_wrong_pdf() {
    // negative controls: the harness must catch a density that is slightly off
    let wo = wo_at(30.0);
    let sampled = phong(0.0, 1.0, 10.0, PhongModel::Phong);
    let claimed = phong(0.0, 1.0, 11.0, PhongModel::Phong);
    let out = common::chi2::chi2_test(
        "control: n 10 sampled, n 11 claimed",
        &SphereGrid::equal_area(),
        8,
        1_000_000,
        7,
        |u| sampled.sample(wo, uc(u), u2(u)).map(|s| s.wi),
        |wi| claimed.pdf(wo, wi) as f64,
    );
    assert!(out.p_value < 1e-6, "p = {}", out.p_value);
    // cosine-weighted samples claimed to be uniform on the hemisphere
    let lambert = Bsdf::lambert(Vec3A::ONE);
    let out = common::chi2::chi2_test(
        "control: cosine sampled, uniform claimed",
        &SphereGrid::equal_area(),
        4,
        1_000_000,
        8,
        |u| lambert.sample(wo, uc(u), u2(u)).map(|s| s.wi),
        |wi| {
            if wi.z > 0.0 {
                1.0 / (2.0 * std::f64::consts::PI)
            } else {
                0.0
            }
        },
    );
    assert!(out.p_value < 1e-6, "p = {}", out.p_value);
}
