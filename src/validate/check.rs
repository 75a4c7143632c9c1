//! One row of a validation report and how a run of rows is judged.
//!
//! Each row is one statistical test: a z-test (the worst of `tests`
//! sub-tests, e.g. every block and channel of an image), a chi-square
//! p-value, or an exact comparison. A run of m rows is judged at a
//! family-wise false-alarm rate alpha with a Šidák correction: each row gets
//! alpha' = 1 - (1 - alpha)^(1/m), shared among its sub-tests the same way,
//! so a correct renderer fails a whole run with probability alpha.

use serde::Serialize;

use super::stats::{sidak, t_threshold, z_of_upper_p};

/// What a row's statistic is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Statistic {
    /// The largest |z| of `tests` two-sided tests, each z (or Student t, with
    /// `dof` degrees of freedom, infinite for a normal z) of its own.
    Z { tests: usize, dof: f64 },
    /// An upper-tail p-value (chi-square); `z` is its one-sided normal quantile.
    P { p: f64 },
    /// `measured` must equal `expected` exactly (determinism).
    Exact,
}

/// A row of the report: the JSON object of `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub name: String,
    /// The family: furnace, analytic, environment, shadows, mis, agreement, chi2,
    /// convergence, determinism, integrator.
    pub family: &'static str,
    /// Where the expected value comes from: closed form, quadrature, another estimator.
    pub expected_from: String,
    pub expected: f64,
    pub measured: f64,
    pub stderr: f64,
    pub z: f64,
    pub statistic: Statistic,
    /// The row's threshold on |z| (or on z for a p-value), after Šidák.
    pub threshold: f64,
    pub pass: bool,
    /// Some sub-test beyond its threshold could not be trusted (a
    /// heavy-tailed estimate at this sample count, see
    /// `super::stats::mean_skewness`): no evidence either way, so the
    /// row neither fails nor passes; `detail` names the spp that decides it.
    pub inconclusive: bool,
    /// Where the worst sub-test is, and anything else a reader needs.
    pub detail: String,
}

impl Check {
    /// A z-test row: `measured` and `expected` with the standard error of
    /// their difference, `z` the worst of `tests` sub-tests.
    #[allow(clippy::too_many_arguments)]
    pub fn z(
        family: &'static str,
        name: impl Into<String>,
        expected_from: impl Into<String>,
        expected: f64,
        measured: f64,
        stderr: f64,
        z: f64,
        tests: usize,
        detail: impl Into<String>,
    ) -> Check {
        Check {
            name: name.into(),
            family,
            expected_from: expected_from.into(),
            expected,
            measured,
            stderr,
            z,
            statistic: Statistic::Z {
                tests: tests.max(1),
                dof: f64::INFINITY,
            },
            threshold: f64::NAN,
            pass: false,
            inconclusive: false,
            detail: detail.into(),
        }
    }

    /// The same row with Student's t at `dof` degrees of freedom.
    pub(crate) fn with_dof(mut self, d: f64) -> Check {
        if let Statistic::Z { tests, .. } = self.statistic {
            self.statistic = Statistic::Z { tests, dof: d };
        }
        self
    }

    /// A chi-square row.
    pub fn chi2(
        name: impl Into<String>,
        statistic: f64,
        dof: usize,
        p: f64,
        detail: impl Into<String>,
    ) -> Check {
        Check {
            name: name.into(),
            family: "chi2",
            expected_from: "pdf() by quadrature".into(),
            expected: dof as f64,
            measured: statistic,
            stderr: (2.0 * dof as f64).sqrt(),
            z: z_of_upper_p(p),
            statistic: Statistic::P { p },
            threshold: f64::NAN,
            pass: false,
            inconclusive: false,
            detail: detail.into(),
        }
    }

    /// An exact row.
    pub fn exact(
        family: &'static str,
        name: impl Into<String>,
        expected_from: impl Into<String>,
        expected: f64,
        measured: f64,
        detail: impl Into<String>,
    ) -> Check {
        Check {
            name: name.into(),
            family,
            expected_from: expected_from.into(),
            expected,
            measured,
            stderr: 0.0,
            z: if measured == expected {
                0.0
            } else {
                f64::INFINITY
            },
            statistic: Statistic::Exact,
            threshold: 0.0,
            pass: false,
            inconclusive: false,
            detail: detail.into(),
        }
    }

    /// `FAIL`, `inconclusive` or `pass`.
    pub fn verdict(&self) -> &'static str {
        match (self.pass, self.inconclusive) {
            (false, _) => "FAIL",
            (true, true) => "inconclusive",
            (true, false) => "pass",
        }
    }

    /// Sets the threshold and the verdict at the per-row rate `alpha_row`.
    pub fn judge(&mut self, alpha_row: f64) {
        match self.statistic {
            Statistic::Z { tests, dof } => {
                self.threshold = t_threshold(alpha_row, tests, dof);
                self.pass = self.z.abs() <= self.threshold;
            }
            Statistic::P { p } => {
                self.threshold = z_of_upper_p(alpha_row);
                // a broken routine (a sample where pdf() is zero) has p = 0
                self.pass = p > alpha_row;
            }
            Statistic::Exact => self.pass = self.measured == self.expected,
        }
    }
}

/// Judges every row at a family-wise rate `alpha` (Šidák over the rows) and
/// returns the per-row rate.
pub fn judge_all(checks: &mut [Check], alpha: f64) -> f64 {
    let statistical = checks
        .iter()
        .filter(|c| !matches!(c.statistic, Statistic::Exact))
        .count();
    let per_row = sidak(alpha, statistical.max(1));
    for c in checks.iter_mut() {
        c.judge(per_row);
    }
    per_row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_is_judged_with_sidak_over_its_rows() {
        let mut rows = vec![
            Check::z("furnace", "a", "closed form", 1.0, 1.0, 0.01, 0.0, 3, ""),
            Check::z("furnace", "b", "closed form", 1.0, 1.05, 0.01, 5.0, 3, ""),
            Check::chi2("c", 100.0, 99, 0.5, ""),
            Check::chi2("d", 300.0, 99, 1e-12, ""),
            Check::exact("determinism", "e", "1 thread", 0.0, 0.0, ""),
        ];
        let per_row = judge_all(&mut rows, 0.01);
        assert!((per_row - sidak(0.01, 4)).abs() < 1e-15);
        let pass: Vec<bool> = rows.iter().map(|c| c.pass).collect();
        assert_eq!(pass, [true, false, true, false, true]);
        // the z row's threshold is Šidák over its 3 sub-tests at the row's rate
        assert!(
            (rows[0].threshold - crate::validate::stats::z_threshold(per_row, 3)).abs() < 1e-12
        );
    }
}
