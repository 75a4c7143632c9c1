//! The chi-square harness of the test suite: the library's
//! [`rendeq::validate::chi2`] (the same code `rendeq validate` runs), with the
//! suite's significance and assertions. See that module for the method.
//!
//! The significance is 0.01 with a Sidak correction over every chi-square
//! case of the suite ([`SUITE_CASES`], counted from the lists of cases).

use std::ops::Deref;

use glam::Vec3A;
use rendeq::validate::chi2 as lib;

pub use rendeq::validate::chi2::SphereGrid;

/// The chi-square cases of `tests/bsdf_sampling.rs`, by name (a case's seed
/// is a hash of its name).
pub const BSDF_CASES: &[&str] = &[
    "lambert wo 0",
    "lambert wo 60",
    "phong n 1 wo 0",
    "phong n 1 wo 30",
    "phong n 1 wo 60",
    "phong n 1 wo 80",
    "phong n 10 wo 0",
    "phong n 10 wo 30",
    "phong n 10 wo 60",
    "phong n 10 wo 80",
    "phong n 100 wo 0",
    "phong n 100 wo 30",
    "phong n 100 wo 60",
    "phong n 1000 wo 0",
    "phong n 1000 wo 30",
    "phong n 1000 wo 60",
    "phong n 100 wo 80",
    "phong mixture kd 0.5 ks 0.5 n 10 wo 45",
    "phong mixture kd 0.3 ks 0.6 n 200 wo 30",
    "phong mixture coloured n 20 wo 50",
    "blinn_phong n 10 wo 30",
    "blinn_phong n 10 wo 70",
    "blinn_phong n 1000 wo 30",
    "blinn_phong mixture kd 0.4 ks 0.6 n 50 wo 20",
    "phong_classic n 10 wo 45",
    "blinn_phong_classic n 50 wo 45",
];

/// The chi-square cases of `tests/light_sampling.rs`, by name.
pub const LIGHT_CASES: &[&str] = &[
    "quad light from below",
    "quad light from the side",
    "quad light almost touching",
    "quad light far, on its plane (0.054 sr)",
    "quad light far, on its plane (0.089 sr)",
    "two unequal quad lights",
    "small cone sphere light",
    "sphere light from outside (far)",
    "sphere light from outside (near)",
    "sphere light from inside",
    "latlong 64x32",
    "latlong 48x20 rotated 30 deg, scale 2",
    "cubemap 6x16^2",
    "cubemap 6x7^2 rotated -75 deg",
    "constant environment",
    "quad light + constant environment",
];

/// Number of chi-square cases in the whole test suite (all test binaries):
/// the m of the Sidak correction. It is counted from the lists above, which
/// [`case_alpha`] (so [`assert_chi2`]) refuses to run a case outside of, and
/// which each of the two test files checks against the cases it makes
/// ([`assert_cases_listed`]): a case cannot be added, or removed, without
/// the count following.
pub const SUITE_CASES: usize = BSDF_CASES.len() + LIGHT_CASES.len();

/// Significance of the whole suite's chi-square tests.
pub const ALPHA: f64 = 0.01;

/// Per-case significance: 1 - (1 - alpha)^(1/m).
pub fn sidak_alpha() -> f64 {
    rendeq::validate::stats::sidak(ALPHA, SUITE_CASES)
}

/// The significance case `name` is judged at, [`sidak_alpha`]; panics unless
/// the case is listed in [`BSDF_CASES`] or [`LIGHT_CASES`], so that it counts
/// in the correction.
pub fn case_alpha(name: &str) -> f64 {
    assert!(
        BSDF_CASES.contains(&name) || LIGHT_CASES.contains(&name),
        "chi-square case `{name}` is not listed in tests/common/chi2.rs, so the \
         Sidak correction does not count it: add it to BSDF_CASES or LIGHT_CASES"
    );
    sidak_alpha()
}

/// Asserts that the cases a test file makes, `names`, are exactly its list
/// `listed`: each once, none missing, none extra.
pub fn assert_cases_listed(names: &[String], listed: &[&str]) {
    let mut made: Vec<&str> = names.iter().map(String::as_str).collect();
    made.sort_unstable();
    let mut want = listed.to_vec();
    want.sort_unstable();
    assert_eq!(
        made, want,
        "the chi-square cases made differ from the list in tests/common/chi2.rs"
    );
}

/// The library's outcome, with the suite's assertion on the accepted mass.
#[derive(Debug)]
pub struct Chi2Outcome(pub lib::Chi2Outcome);

impl Deref for Chi2Outcome {
    type Target = lib::Chi2Outcome;
    fn deref(&self) -> &lib::Chi2Outcome {
        &self.0
    }
}

impl Chi2Outcome {
    /// Asserts that the fraction of accepted samples equals the pdf's mass
    /// (1, or less by the documented below-horizon loss) within 4 binomial
    /// standard errors plus `quadrature_tol`.
    pub fn assert_mass_consistent(&self, name: &str, quadrature_tol: f64) {
        let (frac, se) = self.accepted_fraction();
        assert!(
            self.mass_consistent(quadrature_tol),
            "{name}: accepted fraction {frac:.6} but pdf integrates to {:.6} (4 se = {:.2e})",
            self.pdf_mass,
            4.0 * se
        );
    }
}

/// Runs one chi-square case and asserts that the routine produced nothing
/// its pdf rules out (a non-unit direction, a sample where pdf() is zero, a
/// pdf of mass above 1); the caller judges the p-value.
pub fn chi2_test(
    name: &str,
    grid: &SphereGrid,
    ires: usize,
    samples: usize,
    seed: u64,
    sample: impl FnMut([u32; 3]) -> Option<Vec3A>,
    pdf: impl Fn(Vec3A) -> f64,
) -> Chi2Outcome {
    let out = lib::chi2_test(grid, ires, samples, seed, sample, pdf);
    assert_eq!(
        out.not_unit, 0,
        "{name}: samples that are not unit directions"
    );
    if let Some(i) = out.impossible {
        panic!(
            "{name}: {} samples in cell {} (theta bin {}, phi bin {}) where pdf() is zero",
            i.count, i.cell, i.theta_bin, i.phi_bin
        );
    }
    assert!(
        out.pdf_mass < 1.0 + 1e-2,
        "{name}: pdf integrates to {} > 1",
        out.pdf_mass
    );
    Chi2Outcome(out)
}

/// Runs [`chi2_test`] with 10^6 samples and asserts the p-value exceeds the
/// Sidak-corrected significance. Returns the outcome for further checks.
pub fn assert_chi2(
    name: &str,
    grid: &SphereGrid,
    ires: usize,
    sample: impl FnMut([u32; 3]) -> Option<Vec3A>,
    pdf: impl Fn(Vec3A) -> f64,
) -> Chi2Outcome {
    // a case outside the lists would not count in the correction
    case_alpha(name);
    // per case, from its name; RENDEQ_TEST_SEED (as for the renders) reseeds all cases
    let base = std::env::var("RENDEQ_TEST_SEED")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(0);
    let out = chi2_test(
        name,
        grid,
        ires,
        1_000_000,
        lib::seed_of(name, base),
        sample,
        pdf,
    );
    let alpha = sidak_alpha();
    eprintln!(
        "chi2 {name}: X^2 = {:.1}, dof = {}, p = {:.4} (alpha' = {alpha:.2e}), accepted {:.4}, pdf mass {:.4}",
        out.statistic,
        out.dof,
        out.p_value,
        out.accepted as f64 / out.samples as f64,
        out.pdf_mass
    );
    assert!(
        out.p_value > alpha,
        "{name}: chi-square rejects the sampling routine: X^2 = {:.1} with {} dof, p = {:.3e} < {alpha:.3e}",
        out.statistic,
        out.dof,
        out.p_value
    );
    out
}

#[allow(unused_imports)] // not every test binary samples BSDFs
pub use rendeq::validate::chi2::{u2, uc};
