//! Validation as a library: the statistics and checks behind `rendeq
//! validate`, `rendeq validate SCENE`, `rendeq diff`, `rendeq converge` and
//! `rendeq material`. The test suite calls the same code (`tests/common/`
//! re-exports [`stats`] and [`chi2`]; `tests/validate.rs` runs the suite), so
//! the two never drift apart.
//!
//! The suite ([`run_suite`]) is a list of rows ([`check::Check`]), each one
//! statistical test, judged together at a family-wise false-alarm rate of
//! 0.01 with a Šidák correction over the rows ([`check::judge_all`]).

pub mod against;
pub mod agreement;
pub mod analytic;
pub mod check;
pub mod chi2;
pub mod convergence;
pub mod environment;
pub mod error_bars;
pub(crate) mod furnace;
pub mod image_diff;
pub mod material;
pub mod mis;
pub mod report;
pub(crate) mod sampling;
pub mod scene;
pub mod shadows;
pub mod stats;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use glam::DVec3;

use crate::film::Film;
use crate::parallel::with_threads;
use crate::render::{RenderOptions, path_trace_scene};
use crate::sampler::SamplerKind;
use crate::scene::{Scene, load_scene};
use crate::settings::IntegratorKind;
use crate::settings::Strategy;
use check::Check;

/// Family-wise false-alarm rate of a validation run.
pub const ALPHA: f64 = 0.01;

/// How thorough a run is: `--quick` (at most a minute on 2 cores) or `--full`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    Quick,
    Full,
}

/// Settings of a suite run.
#[derive(Debug, Clone)]
pub struct SuiteOptions {
    pub level: Level,
    /// Mixed into every render's and chi-square case's seed.
    pub seed: u64,
    pub threads: Option<usize>,
    /// The bundled scenes (`scenes/` of the source tree).
    pub scenes: PathBuf,
    /// Called with the name of each family as it starts.
    pub progress: Option<fn(&str)>,
}

/// The outcome of a run, with what the report's plots need.
pub struct SuiteReport {
    pub level: Level,
    pub seed: u64,
    pub checks: Vec<Check>,
    /// The per-row false-alarm rate after Šidák.
    pub alpha_row: f64,
    pub seconds: f64,
    /// CPU seconds of the process (user + system), where the OS tells.
    pub(crate) cpu_seconds: Option<f64>,
    pub(crate) chi2_histograms: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// Material label, measured, expected (the sky furnace at 30 degrees).
    pub(crate) furnace_bars: Vec<(String, f64, f64)>,
    pub convergence: Option<convergence::Convergence>,
}

impl SuiteReport {
    pub fn failed(&self) -> usize {
        self.checks.iter().filter(|c| !c.pass).count()
    }
}

/// `scene` rendered with these settings and the suite's seed added. (The
/// statistical rows take the independent sampler, whose samples are
/// independent, see docs/testing.md; the error-bar rows take both.)
fn render_with(
    scene: &Scene,
    sampler: SamplerKind,
    strategy: Strategy,
    integrator: IntegratorKind,
    threads: Option<usize>,
    seed: u64,
) -> Result<Film> {
    let mut s = scene.clone();
    s.render.seed = s.render.seed.wrapping_add(seed);
    s.render.sampler = sampler;
    s.render.strategy = strategy;
    s.render.integrator = integrator;
    let opts = RenderOptions {
        threads,
        ..Default::default()
    };
    Ok(path_trace_scene(&s, &opts)?.0)
}

/// Runs the physics suite.
pub fn run_suite(opts: &SuiteOptions) -> Result<SuiteReport> {
    let start = Instant::now();
    let scenes = opts.scenes.as_path();
    anyhow::ensure!(
        scenes.join("cornell.toml").is_file(),
        "{} holds no cornell.toml: --scenes must name a copy of rendeq's scenes/ folder (without --scenes the suite renders the scenes built into rendeq)",
        scenes.display()
    );
    let (t, seed, level) = (opts.threads, opts.seed, opts.level);
    let step = |name: &str| {
        if let Some(p) = opts.progress {
            p(name)
        }
    };
    use crate::sampler::SamplerKind::Independent;
    let render =
        |s: &Scene| render_with(s, Independent, Strategy::Mis, IntegratorKind::Path, t, seed);
    let render_s =
        |s: &Scene, st: Strategy| render_with(s, Independent, st, IntegratorKind::Path, t, seed);
    let render_si =
        |s: &Scene, st: Strategy, i: IntegratorKind| render_with(s, Independent, st, i, t, seed);
    // keeps the scene's sampler
    let render_any = |s: &Scene| {
        render_with(
            s,
            s.render.sampler,
            Strategy::Mis,
            IntegratorKind::Path,
            t,
            seed,
        )
    };

    let mut checks = Vec::new();
    step("chi-square tests of the sampling routines");
    let chi2 = with_threads(t, || sampling::all(scenes, level, seed))??;
    let mut chi2_histograms = Vec::new();
    for r in chi2 {
        chi2_histograms.push((r.check.name.clone(), r.histogram.0, r.histogram.1));
        checks.push(r.check);
    }
    step("furnaces");
    checks.extend(furnace::closed(scenes, level, &render)?);
    let (sky, furnace_bars) = furnace::sky(level, &render)?;
    checks.extend(sky);
    step("analytic lights");
    checks.extend(analytic::lights(scenes, level, &render_s)?);
    step("environment conventions");
    checks.extend(environment::rows(seed));
    step("shadow rays");
    checks.extend(shadows::rows(shadows::spp_scale(level), &render_s)?);
    step("MIS under large, close lights");
    checks.extend(mis::rows(level, &render_s)?);
    step("estimator agreement");
    checks.extend(agreement::strategies(scenes, level, &render_si)?);
    step("tuned against textbook integrator");
    checks.extend(agreement::integrators(scenes, level, &render_si)?);
    step("error bars against the spread of independent renders");
    checks.extend(error_bars::rows(scenes, level, &render_any)?);
    step("convergence");
    let (conv_row, conv) = convergence_check(scenes, level, t, seed)?;
    checks.push(conv_row);
    step("determinism");
    checks.extend(determinism(scenes, seed)?);

    let alpha_row = check::judge_all(&mut checks, ALPHA);
    Ok(SuiteReport {
        level,
        seed,
        checks,
        alpha_row,
        seconds: start.elapsed().as_secs_f64(),
        cpu_seconds: cpu_seconds(),
        chi2_histograms,
        furnace_bars,
        convergence: Some(conv),
    })
}

/// RMSE of the rectangle-lit patch (light sampling: a bounded estimator)
/// against its closed form over spp = 1, 2, 4, ..., 1024: the log-log slope
/// must be -0.5 within its confidence interval.
fn convergence_check(
    scenes: &Path,
    level: Level,
    threads: Option<usize>,
    seed: u64,
) -> Result<(Check, convergence::Convergence)> {
    let mut scene = load_scene(scenes.join("rect_light.toml"))?;
    let (res, seeds) = match level {
        Level::Quick => (16, 1),
        Level::Full => (32, 4),
    };
    scene.set_resolution(res, res)?;
    scene.render.seed = scene.render.seed.wrapping_add(seed);
    scene.render.sampler = crate::sampler::SamplerKind::Independent;
    scene.render.strategy = Strategy::Nee;
    let (rho, l) = (0.8, 5.0);
    scene.materials[0].bsdf = crate::bsdf::Bsdf::lambert(glam::Vec3A::splat(rho as f32));
    scene.materials[1].emission = glam::Vec3A::splat(l as f32);
    let expected = rho * l * 4.0 * analytic::form_factor_corner(1.0, 0.5, 1.0);
    let spp: Vec<u32> = (0..=10).map(|k| 1 << k).collect();
    let opts = RenderOptions {
        threads,
        ..Default::default()
    };
    let c = convergence::measure(
        &scene,
        &convergence::Reference::Constant(DVec3::splat(expected)),
        &spp,
        seeds,
        &opts,
    )?;
    let f = c
        .slope_spp
        .context("the convergence fit needs three points")?;
    let row = Check::z(
        "convergence",
        "RMSE of the rectangle-lit patch (nee) against spp 1..1024: log-log slope",
        "independent samples: -1/2",
        -0.5,
        f.slope,
        f.stderr,
        (f.slope + 0.5) / f.stderr,
        1,
        format!(
            "95 % CI [{:+.4}, {:+.4}], {} dof, {} px, {} seed(s) per count",
            f.ci95[0],
            f.ci95[1],
            f.dof,
            res * res,
            seeds
        ),
    )
    .with_dof(f.dof as f64);
    Ok((row, c))
}

/// The Cornell box on 1 and 2 threads, and as two sample ranges merged:
/// the same bits as one render, with each sampler.
fn determinism(scenes: &Path, seed: u64) -> Result<Vec<Check>> {
    let mut scene = load_scene(scenes.join("cornell.toml"))?;
    scene.set_resolution(24, 20)?;
    scene.render.spp = 9;
    let mut rows = Vec::new();
    for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
        let render = |threads| {
            render_with(
                &scene,
                sampler,
                Strategy::Mis,
                IntegratorKind::Path,
                Some(threads),
                seed,
            )
        };
        let a = render(1)?;
        let differing = |b: &Film| {
            a.pixels
                .iter()
                .zip(&b.pixels)
                .filter(|(p, q)| p != q)
                .count()
        };
        let name = sampler.name();
        rows.push(Check::exact(
            "determinism",
            format!("Cornell box, {name} sampler, on 1 and 2 threads: pixels that differ"),
            "the same bits",
            0.0,
            differing(&render(2)?) as f64,
            format!("{} pixels compared bit for bit", a.pixels.len()),
        ));
        // samples 0..4 and 4..9 rendered apart and merged
        let mut s = scene.clone();
        s.render.seed = s.render.seed.wrapping_add(seed);
        s.render.sampler = sampler;
        let part = |start: u32, end: u32| -> Result<crate::film::Accumulator> {
            let job = crate::render::RenderJob {
                range: crate::sampler::SampleRange { start, end },
                ..crate::render::RenderJob::whole(end)
            };
            Ok(crate::render::render_job(&s, &RenderOptions::default(), job)?.0)
        };
        let mut merged = part(0, 4)?;
        merged.merge(&part(4, 9)?);
        rows.push(Check::exact(
            "determinism",
            format!(
                "Cornell box, {name} sampler, as samples 0..4 and 4..9, merged: pixels that differ"
            ),
            "the same bits",
            0.0,
            differing(&merged.film()?) as f64,
            format!("{} pixels compared bit for bit", a.pixels.len()),
        ));
    }
    Ok(rows)
}

/// User + system CPU time of this process, from /proc (Linux), in seconds.
pub(crate) fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the parenthesised command name: utime and stime are 14 and 15
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    // USER_HZ is 100 on every Linux ABI rendeq runs on
    Some(ticks / 100.0)
}
