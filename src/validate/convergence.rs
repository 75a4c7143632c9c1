//! Error against a reference as a function of the sample count and of the
//! wall time (`rendeq converge`, and the suite's convergence check).
//!
//! At each sample count the scene is rendered with K seeds; the mean squared
//! error over pixels and channels is averaged over the seeds, and RMSE =
//! sqrt of that mean. Every (sample count, seed) pair gets its own seed, so
//! the points are independent and the least-squares line through
//! (log spp, log RMSE) has an honest confidence interval (Student t with
//! n - 2 degrees of freedom from its residuals). Monte Carlo with independent
//! samples converges as spp^(-1/2): slope -0.5.

use anyhow::{Result, ensure};
use glam::DVec3;
use plotters::style::RGBColor;
use serde::Serialize;

use super::stats::LineFit;
use crate::image_io::Plane;
use crate::metrics::image_error;
use crate::plot::{XySeries, log_log_plot_svg};
use crate::prepared::PreparedScene;
use crate::render::{RenderOptions, path_trace};
use crate::scene::Scene;

/// What the error is measured against.
pub enum Reference {
    /// The same value in every pixel (an analytic scene).
    Constant(DVec3),
    /// A converged image of the same size.
    Image(Plane),
}

/// One sample count's error, averaged over the seeds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Point {
    pub spp: u32,
    /// Mean wall time of one render (sampling only).
    pub seconds: f64,
    pub rmse: f64,
    pub rel_mse: f64,
}

/// An error curve and its fitted slopes.
#[derive(Debug, Clone, Serialize)]
pub struct Convergence {
    pub seeds: u32,
    pub points: Vec<Point>,
    /// log RMSE against log spp, and against log seconds.
    pub slope_spp: Option<Slope>,
    pub(crate) slope_time: Option<Slope>,
}

/// A fitted log-log slope with its 95 % confidence interval.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Slope {
    pub slope: f64,
    pub stderr: f64,
    pub dof: usize,
    pub ci95: [f64; 2],
    #[serde(skip)]
    pub(crate) intercept: f64,
}

impl Slope {
    fn of(x: &[f64], y: &[f64]) -> Option<Slope> {
        let f = LineFit::fit(x, y)?;
        let h = f.slope_half_width(0.05);
        Some(Slope {
            slope: f.slope,
            stderr: f.slope_se,
            dof: f.dof,
            ci95: [f.slope - h, f.slope + h],
            intercept: f.intercept,
        })
    }
}

/// The seed of render `k` at sample-count index `level`: all distinct.
fn seed(base: u64, level: usize, k: u32) -> u64 {
    base.wrapping_add(1 + level as u64 * 7919 + k as u64 * 104_729)
}

/// Renders `scene` at every count in `spp` with `seeds` seeds each.
pub fn measure(
    scene: &Scene,
    reference: &Reference,
    spp: &[u32],
    seeds: u32,
    opts: &RenderOptions,
) -> Result<Convergence> {
    ensure!(
        !spp.is_empty() && spp.iter().all(|&s| s >= 1),
        "--spp needs counts >= 1"
    );
    ensure!(seeds >= 1, "--seeds must be >= 1");
    let (w, h) = scene.resolution();
    let reference: Plane = match reference {
        Reference::Constant(c) => vec![c.as_vec3().to_array(); (w * h) as usize],
        Reference::Image(p) => {
            ensure!(
                p.len() == (w * h) as usize,
                "the reference has {} pixels but the render {w}x{h} has {}",
                p.len(),
                w * h
            );
            p.clone()
        }
    };
    let accel = std::sync::Arc::new(crate::accel::Accel::build(scene));
    let mut points = Vec::new();
    for (level, &n) in spp.iter().enumerate() {
        let (mut mse, mut rel, mut secs) = (0.0, 0.0, 0.0);
        for k in 0..seeds {
            let mut s = scene.clone();
            s.render.spp = n;
            s.render.seed = seed(scene.render.seed, level, k);
            let prepared = PreparedScene::with_accel(&s, accel.clone());
            let (film, stats) = path_trace(&prepared, opts)?;
            let e = image_error(&film.beauty(), &reference)?;
            mse += e.rmse * e.rmse;
            rel += e.rel_mse;
            secs += stats.wall.as_secs_f64();
        }
        let k = seeds as f64;
        points.push(Point {
            spp: n,
            seconds: secs / k,
            rmse: (mse / k).sqrt(),
            rel_mse: rel / k,
        });
    }
    let logs =
        |f: &dyn Fn(&Point) -> f64| -> Vec<f64> { points.iter().map(|p| f(p).ln()).collect() };
    let ly = logs(&|p| p.rmse);
    Ok(Convergence {
        seeds,
        slope_spp: Slope::of(&logs(&|p| p.spp as f64), &ly),
        slope_time: Slope::of(&logs(&|p| p.seconds.max(1e-9)), &ly),
        points,
    })
}

impl Convergence {
    /// CSV: spp, seconds, rmse, rel_mse.
    pub fn csv(&self) -> String {
        let mut s = String::from("spp,seconds,rmse,rel_mse\n");
        for p in &self.points {
            s += &format!(
                "{},{:.6e},{:.6e},{:.6e}\n",
                p.spp, p.seconds, p.rmse, p.rel_mse
            );
        }
        s
    }

    /// The human-readable table and the fits.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:>8}  {:>11}  {:>12}  {:>12}   (mean over {} seeds)\n",
            "spp", "seconds", "rmse", "rel_mse", self.seeds
        );
        for p in &self.points {
            s += &format!(
                "{:>8}  {:>11.4e}  {:>12.5e}  {:>12.5e}\n",
                p.spp, p.seconds, p.rmse, p.rel_mse
            );
        }
        for (what, f) in [("spp", &self.slope_spp), ("wall time", &self.slope_time)] {
            if let Some(f) = f {
                s += &format!(
                    "log-log slope of RMSE against {what}: {:+.4} +- {:.4} (95 % CI [{:+.4}, {:+.4}], {} dof; independent samples give -0.5)\n",
                    f.slope, f.stderr, f.ci95[0], f.ci95[1], f.dof
                );
            }
        }
        s
    }

    /// Log-log plots of RMSE against spp and against seconds, with the fits.
    pub fn svg(&self, against_time: bool) -> Result<String> {
        let x = |p: &Point| {
            if against_time {
                p.seconds.max(1e-9)
            } else {
                p.spp as f64
            }
        };
        let measured: Vec<(f64, f64)> = self.points.iter().map(|p| (x(p), p.rmse)).collect();
        let fit = if against_time {
            &self.slope_time
        } else {
            &self.slope_spp
        };
        // the fit is a line in (ln x, ln RMSE)
        let fitted: Vec<(f64, f64)> = match fit {
            Some(f) => self
                .points
                .iter()
                .map(|p| (x(p), (f.intercept + f.slope * x(p).ln()).exp()))
                .collect(),
            None => Vec::new(),
        };
        let label = match fit {
            Some(f) => format!("fit: slope {:+.3}", f.slope),
            None => "fit".into(),
        };
        log_log_plot_svg(
            if against_time {
                "RMSE against wall time"
            } else {
                "RMSE against samples per pixel"
            },
            if against_time {
                "seconds"
            } else {
                "samples per pixel"
            },
            "RMSE",
            &[
                XySeries {
                    label: "measured",
                    points: &measured,
                    color: RGBColor(200, 40, 40),
                    markers: true,
                },
                XySeries {
                    label: &label,
                    points: &fitted,
                    color: RGBColor(40, 40, 200),
                    markers: false,
                },
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text of every `<text>` element of an SVG.
    fn texts(svg: &str) -> Vec<&str> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| t.split_once('>').map(|(_, rest)| rest))
            .filter_map(|t| t.split_once("</text>").map(|(label, _)| label.trim()))
            .collect()
    }

    /// RMSE 0.5 / sqrt(spp) over spp 1 ... 1024, 1 ms per sample.
    fn curve() -> Convergence {
        let points: Vec<Point> = (0..=10)
            .map(|k| {
                let spp = 1u32 << k;
                Point {
                    spp,
                    seconds: 1e-3 * spp as f64,
                    rmse: 0.5 / (spp as f64).sqrt(),
                    rel_mse: 0.0,
                }
            })
            .collect();
        let logs =
            |f: &dyn Fn(&Point) -> f64| -> Vec<f64> { points.iter().map(|p| f(p).ln()).collect() };
        let ly = logs(&|p| p.rmse);
        Convergence {
            seeds: 1,
            slope_spp: Slope::of(&logs(&|p| p.spp as f64), &ly),
            slope_time: Slope::of(&logs(&|p| p.seconds), &ly),
            points,
        }
    }

    /// Both plots have log axes labelled with the values themselves (spp 1,
    /// 10, 100, 1000; seconds 0.001 ... 1; RMSE 0.1), not their logarithms.
    #[test]
    fn plots_have_log_axes_labelled_with_real_values() {
        let c = curve();
        for (against_time, x_ticks) in [
            (false, &["1", "10", "100", "1000"][..]),
            (true, &["0.001", "0.01", "0.1", "1"]),
        ] {
            let svg = c.svg(against_time).unwrap();
            let labels = texts(&svg);
            for t in x_ticks.iter().chain(&["0.1"]) {
                assert!(labels.contains(t), "no tick label {t}: {labels:?}");
            }
            assert!(
                !labels
                    .iter()
                    .any(|l| l.starts_with('-') || l.contains("log10")),
                "logarithms on the axes: {labels:?}"
            );
        }
    }
}
