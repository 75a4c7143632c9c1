//! A generic chi-square goodness-of-fit test for sampling routines on the
//! sphere, after Mitsuba 3's `chi2.py` (`ChiSquareTest` with a `SphericalDomain`):
//!
//! 1. draw N directions from the routine under test (samples it rejects are
//!    dropped, as the renderer drops them);
//! 2. bin them on a grid over (cos theta, phi) in a chosen frame;
//! 3. integrate the routine's `pdf()` over every cell numerically (midpoint
//!    rule on an ires x ires sub-grid, with the grid's Jacobian), times N, to
//!    get the expected counts;
//! 4. sort cells by expected count and pool those below 5 (a pooled term is
//!    emitted each time the pool reaches 5);
//! 5. Pearson's X^2 with dof = terms - 1; p-value = Q(dof/2, X^2/2).
//!
//! A sample in a cell whose expected count is zero fails the test at once
//! (after re-integrating that cell on a 64 x 64 sub-grid, so a cell that a
//! surface horizon cuts is not misjudged by a coarse sub-grid), and so does a
//! sample that is not a unit direction. The caller decides the significance
//! (the test suite and `rendeq validate` both use a Šidák correction over
//! their cases); see `docs/testing.md#the-chi-square-harness`.
//!
//! The grid maps (x, y) in [0, 1)^2 to cos(theta') = 1 - 2 x^k, phi' = 2 pi y
//! about an axis: k = 1 is Mitsuba's equal-area grid; k > 1 concentrates cells
//! near the axis, which sharp lobes (Phong n >= 100) need to be resolved.

use glam::Vec3A;

use crate::frame::Frame;
use crate::sampler::Sampler;

/// A grid over the sphere about `frame.n`.
#[derive(Clone, Copy)]
pub struct SphereGrid {
    pub frame: Frame,
    /// Exponent k of the cos(theta) mapping (1 = equal area).
    pub power: f64,
    /// Cells along x (theta) and y (phi).
    pub res_theta: usize,
    pub res_phi: usize,
    /// If set, a cell whose points' values span more than this ratio is
    /// integrated again on an 8x finer sub-grid, like a cell cut by the
    /// support's edge (for piecewise-constant pdfs with strong jumps, such as
    /// an environment map with a small sun).
    pub jump_ratio: Option<f64>,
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
            jump_ratio: None,
        }
    }

    /// A grid concentrated about `axis` (for sharp lobes).
    pub fn about(axis: Vec3A, power: f64) -> Self {
        Self {
            frame: Frame::from_normal(axis.normalize()),
            power,
            res_theta: 100,
            res_phi: 50,
            jump_ratio: None,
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
    pub(crate) fn cell_of(&self, d: Vec3A) -> usize {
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
    pub(crate) fn integrate_cell(
        &self,
        cell: usize,
        ires: usize,
        f: &impl Fn(Vec3A) -> f64,
    ) -> f64 {
        let (sum, zeros, lo, hi) = self.midpoint(cell, ires, f);
        let jump = self.jump_ratio.is_some_and(|r| hi > r * lo);
        if (zeros > 0 && zeros < ires * ires) || jump {
            self.midpoint(cell, 8 * ires, f).0
        } else {
            sum
        }
    }

    /// Midpoint rule on one cell; also returns how many points were zero and
    /// the smallest and largest value.
    fn midpoint(
        &self,
        cell: usize,
        ires: usize,
        f: &impl Fn(Vec3A) -> f64,
    ) -> (f64, usize, f64, f64) {
        let (i, j) = (cell / self.res_phi, cell % self.res_phi);
        let dx = 1.0 / self.res_theta as f64;
        let dy = 1.0 / self.res_phi as f64;
        let mut sum = 0.0;
        let mut zeros = 0;
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for a in 0..ires {
            let x = (i as f64 + (a as f64 + 0.5) / ires as f64) * dx;
            let jac = self.jacobian(x);
            for b in 0..ires {
                let y = (j as f64 + (b as f64 + 0.5) / ires as f64) * dy;
                let v = f(self.direction(x, y));
                if v == 0.0 {
                    zeros += 1;
                }
                (lo, hi) = (lo.min(v), hi.max(v));
                sum += v * jac;
            }
        }
        (sum * dx * dy / (ires * ires) as f64, zeros, lo, hi)
    }

    /// Integral of `f` over the whole sphere.
    pub fn integrate(&self, ires: usize, f: &impl Fn(Vec3A) -> f64) -> f64 {
        (0..self.cells())
            .map(|c| self.integrate_cell(c, ires, f))
            .sum()
    }
}

/// A sample that lands where the routine's `pdf()` says it cannot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpossibleSample {
    pub cell: usize,
    pub theta_bin: usize,
    pub phi_bin: usize,
    pub count: u64,
}

/// The outcome of one chi-square case.
#[derive(Debug, Clone)]
pub struct Chi2Outcome {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// Samples the routine returned (not rejected).
    pub accepted: usize,
    pub samples: usize,
    /// Integral of pdf() over the sphere (the expected accepted fraction).
    pub pdf_mass: f64,
    /// Samples that are not finite unit directions (a broken routine).
    pub not_unit: usize,
    /// The first cell with samples but zero density, if any.
    pub impossible: Option<ImpossibleSample>,
    /// Observed and expected counts per cell (for histograms).
    pub(crate) observed: Vec<u64>,
    pub expected: Vec<f64>,
}

impl Chi2Outcome {
    /// False when the routine produced something its pdf rules out (a sample
    /// in a zero-density cell, a non-unit direction, or a pdf of mass > 1):
    /// no p-value can excuse that.
    pub(crate) fn is_consistent(&self) -> bool {
        self.impossible.is_none() && self.not_unit == 0 && self.pdf_mass < 1.0 + 1e-2
    }

    /// Passes at the per-case significance `alpha`.
    pub fn passes(&self, alpha: f64) -> bool {
        self.is_consistent() && self.p_value > alpha
    }

    /// The accepted fraction against the pdf's mass: (fraction, binomial
    /// standard error). They must agree within a few standard errors plus
    /// the quadrature's error (see [`Chi2Outcome::mass_consistent`]).
    pub fn accepted_fraction(&self) -> (f64, f64) {
        let n = self.samples as f64;
        let m = self.pdf_mass.clamp(0.0, 1.0);
        (self.accepted as f64 / n, (m * (1.0 - m) / n).sqrt())
    }

    /// True if the accepted fraction equals the pdf's mass (1, or less by a
    /// documented below-horizon loss) within 4 binomial standard errors plus
    /// `quadrature_tol`.
    pub fn mass_consistent(&self, quadrature_tol: f64) -> bool {
        let (frac, se) = self.accepted_fraction();
        (frac - self.pdf_mass).abs() <= 4.0 * se + quadrature_tol
    }

    /// Observed and expected counts summed over phi, per theta bin (a 1D
    /// histogram along the grid's axis).
    pub(crate) fn theta_histogram(&self, res_phi: usize) -> (Vec<f64>, Vec<f64>) {
        let bins = self.observed.len() / res_phi.max(1);
        let mut o = vec![0.0; bins];
        let mut e = vec![0.0; bins];
        for c in 0..self.observed.len() {
            o[c / res_phi] += self.observed[c] as f64;
            e[c / res_phi] += self.expected[c];
        }
        (o, e)
    }
}

/// Runs one chi-square case with `samples` draws seeded by `seed`.
/// `sample(u3)` maps three uniform 32-bit samples (floats by [`u2`] and
/// [`uc`], as the sampler makes them) to a direction (or `None` for a
/// rejected sample); `pdf(d)` is the density it claims, per steradian.
pub fn chi2_test(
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
    let (mut accepted, mut not_unit) = (0usize, 0usize);
    for _ in 0..samples {
        let u = [sampler.next_u32(), sampler.next_u32(), sampler.next_u32()];
        if let Some(d) = sample(u) {
            if !(d.is_finite() && (d.length() - 1.0).abs() < 1e-3) {
                not_unit += 1;
                continue;
            }
            observed[grid.cell_of(d)] += 1;
            accepted += 1;
        }
    }
    let mut expected: Vec<f64> = (0..cells)
        .map(|c| grid.integrate_cell(c, ires, &pdf) * samples as f64)
        .collect();
    let mut impossible = None;
    for c in 0..cells {
        if expected[c] == 0.0 && observed[c] > 0 {
            expected[c] = grid.integrate_cell(c, 64, &pdf) * samples as f64;
            if expected[c] == 0.0 && impossible.is_none() {
                impossible = Some(ImpossibleSample {
                    cell: c,
                    theta_bin: c / grid.res_phi,
                    phi_bin: c % grid.res_phi,
                    count: observed[c],
                });
            }
        }
    }
    let pdf_mass = expected.iter().sum::<f64>() / samples as f64;
    let (statistic, dof) = pearson(&observed, &expected);
    Chi2Outcome {
        statistic,
        dof,
        p_value: crate::validate::stats::chi2_p_value(statistic, dof),
        accepted,
        samples,
        pdf_mass,
        not_unit,
        impossible,
        observed,
        expected,
    }
}

/// Pearson's statistic with cells of expected count < 5 pooled (Mitsuba 3
/// `math.chi2`), and its degrees of freedom (terms - 1).
pub(crate) fn pearson(observed: &[u64], expected: &[f64]) -> (f64, usize) {
    let mut order: Vec<usize> = (0..observed.len()).collect();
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
    let statistic: f64 = terms
        .iter()
        .map(|(o, e)| if *e > 0.0 { (o - e) * (o - e) / e } else { 0.0 })
        .sum();
    (statistic, terms.len().saturating_sub(1).max(1))
}

/// A case's seed from its name (FNV-1a), mixed with `base` (the test suite's
/// `RENDEQ_TEST_SEED`, `rendeq validate --seed`), so every case has its own
/// samples and all of them can be redrawn at once.
pub fn seed_of(name: &str, base: u64) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64 ^ base, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// The first two of a case's three uniform 32-bit samples as a point of
/// [0, 1)^2 (the floats the sampler makes of them).
pub fn u2(u: [u32; 3]) -> glam::Vec2 {
    crate::sampler::unit_vec2([u[0], u[1]])
}

/// The third sample as a float in [0, 1) (a BSDF's lobe choice).
pub fn uc(u: [u32; 3]) -> f32 {
    crate::sampler::unit_f32(u[2])
}
