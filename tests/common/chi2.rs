//! A generic chi-square goodness-of-fit test for sampling routines on the
//! sphere, after Mitsuba 3's `chi2.py` (`ChiSquareTest` with a `SphericalDomain`):
//!
//! 1. draw N = 10^6 directions from the routine under test (samples it
//!    rejects are dropped, as the renderer drops them);
//! 2. bin them on a grid over (cos theta, phi) in a chosen frame;
//! 3. integrate the routine's `pdf()` over every cell numerically (midpoint
//!    rule on an ires x ires sub-grid, with the grid's Jacobian), times N, to
//!    get the expected counts;
//! 4. sort cells by expected count and pool those below 5 (a pooled term is
//!    emitted each time the pool reaches 5);
//! 5. Pearson's X^2 with dof = terms - 1; p-value = Q(dof/2, X^2/2), the
//!    regularized upper incomplete gamma function (statrs `gamma_ur`);
//! 6. reject at significance 0.01 with a Sidak correction over every chi-square
//!    case of the suite ([`SUITE_CASES`]).
//!
//! A sample in a cell whose expected count is zero fails the test at once
//! (after re-integrating that cell on a 64 x 64 sub-grid, so a cell that a
//! surface horizon cuts is not misjudged by a coarse sub-grid).
//!
//! The grid maps (x, y) in [0, 1)^2 to cos(theta') = 1 - 2 x^k, phi' = 2 pi y
//! about an axis: k = 1 is Mitsuba's equal-area grid; k > 1 concentrates cells
//! near the axis, which sharp lobes (Phong n >= 100) need to be resolved.

use glam::{Vec2, Vec3A};
use rendeq::frame::Frame;
use rendeq::sampler::Sampler;

/// Number of chi-square cases in the whole test suite (all test binaries):
/// the m of the Sidak correction. Update it when adding cases.
pub const SUITE_CASES: u32 = 39;

/// Significance of the whole suite's chi-square tests.
pub const ALPHA: f64 = 0.01;

/// Per-case significance: 1 - (1 - alpha)^(1/m).
pub fn sidak_alpha() -> f64 {
    1.0 - (1.0 - ALPHA).powf(1.0 / SUITE_CASES as f64)
}

/// A grid over the sphere about `frame.n`.
#[derive(Clone, Copy)]
pub struct SphereGrid {
    pub frame: Frame,
    /// Exponent k of the cos(theta) mapping (1 = equal area).
    pub power: f64,
    /// Cells along x (theta) and y (phi).
    pub res_theta: usize,
    pub res_phi: usize,
}

impl SphereGrid {
    /// Mitsuba's equal-area grid about +z: 100 cos(theta) x 50 phi cells, so the
    /// surface horizon (cos theta = 0) is a cell boundary.
    pub fn equal_area() -> Self {
        Self {
            frame: Frame::from_normal(Vec3A::Z),
            power: 1.0,
            res_theta: 100,
            res_phi: 50,
        }
    }

    /// A grid concentrated about `axis` (for sharp lobes).
    pub fn about(axis: Vec3A, power: f64) -> Self {
        Self {
            frame: Frame::from_normal(axis.normalize()),
            power,
            res_theta: 100,
            res_phi: 50,
        }
    }

    pub fn cells(&self) -> usize {
        self.res_theta * self.res_phi
    }

    /// Direction at grid coordinates (x, y).
    pub fn direction(&self, x: f64, y: f64) -> Vec3A {
        let cos_t = 1.0 - 2.0 * x.powf(self.power);
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * std::f64::consts::PI * y;
        let local = Vec3A::new(
            (sin_t * phi.cos()) as f32,
            (sin_t * phi.sin()) as f32,
            cos_t as f32,
        );
        self.frame.to_world(local)
    }

    /// d omega / (dx dy).
    pub fn jacobian(&self, x: f64) -> f64 {
        2.0 * self.power * x.powf(self.power - 1.0) * 2.0 * std::f64::consts::PI
    }

    /// The cell a direction falls into.
    pub fn cell_of(&self, d: Vec3A) -> usize {
        let l = self.frame.to_local(d.normalize());
        let cos_t = (l.z as f64).clamp(-1.0, 1.0);
        let x = ((1.0 - cos_t) / 2.0).max(0.0).powf(1.0 / self.power);
        let mut y = (l.y as f64).atan2(l.x as f64) / (2.0 * std::f64::consts::PI);
        if y < 0.0 {
            y += 1.0;
        }
        let i = ((x * self.res_theta as f64) as usize).min(self.res_theta - 1);
        let j = ((y * self.res_phi as f64) as usize).min(self.res_phi - 1);
        i * self.res_phi + j
    }

    /// Integral of `f` over one cell, midpoint rule on ires x ires points. A
    /// cell that straddles the edge of f's support (some points zero, some
    /// not: a light's silhouette, a surface horizon) is integrated again on an
    /// 8x finer sub-grid, since there the midpoint rule is only first-order.
    pub fn integrate_cell(&self, cell: usize, ires: usize, f: &impl Fn(Vec3A) -> f64) -> f64 {
        let (sum, zeros) = self.midpoint(cell, ires, f);
        if zeros > 0 && zeros < ires * ires {
            self.midpoint(cell, 8 * ires, f).0
        } else {
            sum
        }
    }

    /// Midpoint rule on one cell; also returns how many points were zero.
    fn midpoint(&self, cell: usize, ires: usize, f: &impl Fn(Vec3A) -> f64) -> (f64, usize) {
        let (i, j) = (cell / self.res_phi, cell % self.res_phi);
        let dx = 1.0 / self.res_theta as f64;
        let dy = 1.0 / self.res_phi as f64;
        let mut sum = 0.0;
        let mut zeros = 0;
        for a in 0..ires {
            let x = (i as f64 + (a as f64 + 0.5) / ires as f64) * dx;
            let jac = self.jacobian(x);
            for b in 0..ires {
                let y = (j as f64 + (b as f64 + 0.5) / ires as f64) * dy;
                let v = f(self.direction(x, y));
                if v == 0.0 {
                    zeros += 1;
                }
                sum += v * jac;
            }
        }
        (sum * dx * dy / (ires * ires) as f64, zeros)
    }

    /// Integral of `f` over the whole sphere.
    pub fn integrate(&self, ires: usize, f: &impl Fn(Vec3A) -> f64) -> f64 {
        (0..self.cells())
            .map(|c| self.integrate_cell(c, ires, f))
            .sum()
    }
}

/// The outcome of one chi-square case.
#[derive(Debug)]
pub struct Chi2Outcome {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// Samples the routine returned (not rejected).
    pub accepted: usize,
    pub samples: usize,
    /// Integral of pdf() over the sphere (the expected accepted fraction).
    pub pdf_mass: f64,
}

impl Chi2Outcome {
    /// Asserts that the fraction of accepted samples equals the pdf's mass
    /// (1, or less by the documented below-horizon loss) within 4 binomial
    /// standard errors plus `quadrature_tol`.
    pub fn assert_mass_consistent(&self, name: &str, quadrature_tol: f64) {
        let n = self.samples as f64;
        let frac = self.accepted as f64 / n;
        let m = self.pdf_mass.clamp(0.0, 1.0);
        let se = (m * (1.0 - m) / n).sqrt();
        assert!(
            (frac - self.pdf_mass).abs() <= 4.0 * se + quadrature_tol,
            "{name}: accepted fraction {frac:.6} but pdf integrates to {:.6} (4 se = {:.2e})",
            self.pdf_mass,
            4.0 * se
        );
    }
}

/// Runs one chi-square case. `sample(u3)` maps three uniform 32-bit samples
/// (floats by [`u2`] and [`uc`], as the sampler makes them) to a direction (or
/// `None` for a rejected sample); `pdf(d)` is the density it claims, per
/// steradian.
pub fn chi2_test(
    name: &str,
    grid: &SphereGrid,
    ires: usize,
    samples: usize,
    seed: u64,
    mut sample: impl FnMut([u32; 3]) -> Option<Vec3A>,
    pdf: impl Fn(Vec3A) -> f64,
) -> Chi2Outcome {
    let cells = grid.cells();
    let mut observed = vec![0u64; cells];
    let mut sampler = Sampler::new(seed, 0x0c41_2000, 0);
    let mut accepted = 0usize;
    for _ in 0..samples {
        let u = [sampler.next_u32(), sampler.next_u32(), sampler.next_u32()];
        if let Some(d) = sample(u) {
            assert!(
                d.is_finite() && (d.length() - 1.0).abs() < 1e-3,
                "{name}: sample {d} is not a unit direction"
            );
            observed[grid.cell_of(d)] += 1;
            accepted += 1;
        }
    }
    let mut expected: Vec<f64> = (0..cells)
        .map(|c| grid.integrate_cell(c, ires, &pdf) * samples as f64)
        .collect();
    for c in 0..cells {
        if expected[c] == 0.0 && observed[c] > 0 {
            expected[c] = grid.integrate_cell(c, 64, &pdf) * samples as f64;
            assert!(
                expected[c] > 0.0,
                "{name}: {} samples in cell {c} (theta bin {}, phi bin {}) where pdf() is zero",
                observed[c],
                c / grid.res_phi,
                c % grid.res_phi
            );
        }
    }
    let pdf_mass = expected.iter().sum::<f64>() / samples as f64;
    assert!(
        pdf_mass < 1.0 + 1e-2,
        "{name}: pdf integrates to {pdf_mass} > 1"
    );

    // pool cells with small expectations (Mitsuba 3 `math.chi2`)
    let mut order: Vec<usize> = (0..cells).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let mut terms: Vec<(f64, f64)> = Vec::new();
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for &c in &order {
        let (o, e) = (observed[c] as f64, expected[c]);
        if e < 5.0 || pool_e > 0.0 {
            pool_o += o;
            pool_e += e;
            if pool_e >= 5.0 {
                terms.push((pool_o, pool_e));
                pool_o = 0.0;
                pool_e = 0.0;
            }
        } else {
            terms.push((o, e));
        }
    }
    if pool_e > 0.0 || pool_o > 0.0 {
        match terms.last_mut() {
            Some(t) => {
                t.0 += pool_o;
                t.1 += pool_e;
            }
            None => terms.push((pool_o, pool_e)),
        }
    }
    let statistic: f64 = terms.iter().map(|(o, e)| (o - e) * (o - e) / e).sum();
    let dof = terms.len().saturating_sub(1).max(1);
    let p_value = statrs::function::gamma::gamma_ur(dof as f64 / 2.0, statistic / 2.0);
    Chi2Outcome {
        statistic,
        dof,
        p_value,
        accepted,
        samples,
        pdf_mass,
    }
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
    // per case, from its name; RENDEQ_TEST_SEED (as for the renders) reseeds all cases
    let base = std::env::var("RENDEQ_TEST_SEED")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(0);
    let seed = name.bytes().fold(0xcbf2_9ce4_8422_2325u64 ^ base, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    let out = chi2_test(name, grid, ires, 1_000_000, seed, sample, pdf);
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

/// The first two samples as a point of [0, 1)^2.
pub fn u2(u: [u32; 3]) -> Vec2 {
    rendeq::sampler::unit_vec2([u[0], u[1]])
}

/// The third sample as a float in [0, 1) (a BSDF's lobe choice).
pub fn uc(u: [u32; 3]) -> f32 {
    rendeq::sampler::unit_f32(u[2])
}
