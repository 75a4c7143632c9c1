//! `rendeq validate SCENE`: the user's scene rendered with the three
//! strategies (mis, nee, bsdf), which are unbiased estimators of the same
//! image, z-tested against each other block by block
//! ([`super::agreement::pair_row`]). Where they disagree, a pdf does not
//! match its sampler, or the scene combines features some strategy cannot
//! estimate. Non-finite samples and paths cut at the vertex limit are
//! counted: either makes the image wrong, so either fails the run.

use anyhow::Result;

use super::ALPHA;
use super::agreement::pair_row;
use super::analytic::STRATEGIES;
use super::check::{Check, judge_all};
use super::stats::{BlockStats, BlockTest};
use crate::film::Film;
use crate::render::{IntegratorKind, RenderOptions, RenderStats, path_trace_scene};
use crate::scene::Scene;

/// Settings of a scene validation.
#[derive(Debug, Clone)]
pub struct SceneOptions {
    pub spp: u32,
    pub block: u32,
    pub threads: Option<usize>,
    pub integrator: IntegratorKind,
    pub progress: bool,
}

/// One pair of strategies: its row, block statistics and disagreeing blocks.
pub struct Pair {
    pub a: &'static str,
    pub b: &'static str,
    pub stats: BlockStats,
    /// Blocks and channels beyond the row's threshold.
    pub over: Vec<BlockTest>,
}

/// The outcome of a scene validation.
pub struct SceneReport {
    pub checks: Vec<Check>,
    pub pairs: Vec<Pair>,
    pub films: Vec<(&'static str, Film, RenderStats)>,
    pub alpha: f64,
    pub alpha_row: f64,
}

/// Renders `scene` with each strategy and compares them.
pub fn validate_scene(scene: &Scene, opts: &SceneOptions) -> Result<SceneReport> {
    let mut films = Vec::new();
    for (i, (strategy, name)) in STRATEGIES.iter().enumerate() {
        let mut s = scene.clone();
        s.render.spp = opts.spp;
        // independent samples with their own seeds: the z-tests assume both
        s.render.seed = s.render.seed.wrapping_add(i as u64);
        s.render.sampler = crate::sampler::SamplerKind::Independent;
        let ro = RenderOptions {
            threads: opts.threads,
            strategy: *strategy,
            integrator: opts.integrator,
            progress: opts.progress,
            ..Default::default()
        };
        let (film, stats) = path_trace_scene(&s, &ro)?;
        films.push((*name, film, stats));
    }
    Ok(compare_films(films, opts.block, ALPHA))
}

/// The statistics of [`validate_scene`] on films already rendered, at a
/// family-wise rate `alpha` (the tests feed it deliberately biased ones).
pub fn compare_films(
    films: Vec<(&'static str, Film, RenderStats)>,
    block: u32,
    alpha: f64,
) -> SceneReport {
    let mut checks = Vec::new();
    let mut pairs = Vec::new();
    for i in 0..films.len() {
        for j in i + 1..films.len() {
            let name = format!("{} vs {}", films[i].0, films[j].0);
            let (row, stats) = pair_row("agreement", &name, &films[i].1, &films[j].1, block);
            checks.push(row);
            pairs.push(Pair {
                a: films[i].0,
                b: films[j].0,
                stats,
                over: Vec::new(),
            });
        }
    }
    for (name, _, stats) in &films {
        checks.push(Check::exact(
            "samples",
            format!("{name}: non-finite samples"),
            "none",
            0.0,
            stats.nonfinite as f64,
            "NaN or infinite radiance (an overflowing throughput)",
        ));
        checks.push(Check::exact(
            "samples",
            format!("{name}: paths cut at the vertex limit"),
            "none",
            0.0,
            stats.truncated as f64,
            format!(
                "paths reaching {} vertices (no finite solution, or energy gain)",
                crate::integrator::MAX_VERTICES
            ),
        ));
    }
    let alpha_row = judge_all(&mut checks, alpha);
    for p in &mut pairs {
        let tests = 3 * p.stats.count() + 3;
        p.over = p.stats.judge(alpha_row, tests).0;
    }
    SceneReport {
        checks,
        pairs,
        films,
        alpha,
        alpha_row,
    }
}

impl SceneReport {
    pub fn failed(&self) -> usize {
        self.checks.iter().filter(|c| !c.pass).count()
    }

    /// The table, then where each pair disagrees.
    pub fn table(&self) -> String {
        let mut s = super::report::table(&self.checks);
        for p in &self.pairs {
            if p.over.is_empty() {
                continue;
            }
            s += &format!(
                "{} vs {} disagree in {} block-channels:",
                p.a,
                p.b,
                p.over.len()
            );
            for t in p.over.iter().take(8) {
                let (x, y) = p.stats.block_origin(t.block);
                s += &format!(" ({x}, {y}) {} z {:+.1};", ["R", "G", "B"][t.channel], t.z);
            }
            s += "\n";
        }
        s += &format!(
            "{} checks, {} failed; family-wise alpha {}, {:.2e} per row (Sidak)\n",
            self.checks.len(),
            self.failed(),
            self.alpha,
            self.alpha_row
        );
        if self.pairs.iter().any(|p| !p.over.is_empty()) {
            s += "a disagreement is a bug, or a heavy-tailed strategy at this spp: raise --spp; a bias keeps its size (z grows), an under-sampled tail fills in (docs/guide/validation.md)\n";
        }
        s
    }
}
