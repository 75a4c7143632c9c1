//! `rendeq validate SCENE`: the user's scene rendered with the three
//! strategies (mis, nee, bsdf), which are unbiased estimators of the same
//! image, z-tested against each other block by block
//! ([`super::agreement::pair_row`]). Where they disagree, a pdf does not
//! match its sampler, or the scene combines features some strategy cannot
//! estimate. Non-finite samples and paths cut at the vertex limit are
//! counted: either makes the image wrong, so either fails the run.
//!
//! A z-test is only as good as the normal approximation of the means it
//! compares. BSDF sampling of a small bright light is heavy-tailed: at a
//! finite spp a block's mean and its estimated variance are both too small,
//! and a correct renderer would fail. So each film's tail is measured first
//! (the skewness of each block's mean, `stats::mean_skewness`); a block's
//! test is not trusted where it or a neighbour is more skewed than
//! `MAX_SKEWNESS`, and a disagreement that only such sub-tests show makes
//! the row *inconclusive*, with the spp at which that film would be trusted
//! ([docs](../../docs/guide/validation.md#heavy-tails-and-inconclusive-blocks)).

use anyhow::Result;

use glam::DVec3;

use super::ALPHA;
use super::agreement::pair_row_of;
use super::analytic::STRATEGIES;
use super::check::{Check, judge_all};
use super::stats::{
    self, BlockStats, BlockTest, MAX_SKEWNESS, ZTest, film_block_stats, image_mean_and_se,
    t_threshold,
};
use crate::film::Film;
use crate::render::{RenderOptions, RenderStats, path_trace_scene};
use crate::scene::Scene;
use crate::settings::RenderSettings;

/// Settings of a scene validation (the integrator is the scene's).
#[derive(Debug, Clone)]
pub struct SceneOptions {
    pub spp: u32,
    pub block: u32,
    pub threads: Option<usize>,
    pub progress: bool,
}

/// One pair of strategies: its row, block statistics and disagreeing blocks.
pub struct Pair {
    pub a: &'static str,
    pub b: &'static str,
    pub stats: BlockStats,
    /// Trusted blocks and channels beyond the row's threshold.
    pub over: Vec<BlockTest>,
    /// Blocks and channels beyond it that could not be trusted.
    pub inconclusive: Vec<BlockTest>,
}

/// How far a film's estimates can be trusted: the skewness of each block's
/// mean and of the whole image's mean, per channel
/// ([`stats::mean_skewness`]).
#[derive(Debug, Clone)]
pub(crate) struct Tail {
    blocks_x: usize,
    blocks_y: usize,
    blocks: Vec<DVec3>,
    image: DVec3,
}

impl Tail {
    /// The tail of `film` over the blocks of `stats`.
    pub fn of(film: &Film, stats: &BlockStats) -> Tail {
        let mut blocks: Vec<Vec<&crate::film::Pixel>> = vec![Vec::new(); stats.count()];
        for (i, p) in film.pixels.iter().enumerate() {
            let (x, y) = (i as u32 % film.width, i as u32 / film.width);
            blocks[stats.block_of(x, y)].push(p);
        }
        Tail {
            blocks_x: stats.blocks_x as usize,
            blocks_y: stats.blocks_y as usize,
            blocks: blocks
                .iter()
                .map(|b| stats::mean_skewness(b.iter().copied()))
                .collect(),
            image: stats::mean_skewness(&film.pixels),
        }
    }

    /// The skewness that decides block `b`'s test (`b` = the block count:
    /// the image mean's), channel `c`: the largest over the block and its
    /// eight neighbours, since a tail seen in one block is a tail its
    /// neighbour may have missed altogether (its mean and variance then
    /// both too small, and nothing in its own samples showing it).
    pub(crate) fn skewness(&self, b: usize, c: usize) -> f64 {
        if b == self.blocks.len() {
            return self.image[c];
        }
        let (bx, by) = ((b % self.blocks_x) as isize, (b / self.blocks_x) as isize);
        let mut g: f64 = 0.0;
        for y in by - 1..=by + 1 {
            for x in bx - 1..=bx + 1 {
                if (0..self.blocks_x as isize).contains(&x)
                    && (0..self.blocks_y as isize).contains(&y)
                {
                    g = g.max(self.blocks[y as usize * self.blocks_x + x as usize][c]);
                }
            }
        }
        g
    }

    /// Whether the test of block `b`, channel `c` can be trusted.
    pub(crate) fn trusted(&self, b: usize, c: usize) -> bool {
        self.skewness(b, c) <= MAX_SKEWNESS
    }
}

/// The spp at which a skewness `g` measured at `spp` falls to
/// [`MAX_SKEWNESS`] (a mean's skewness falls as 1/√spp), as a power of two.
fn spp_to_trust(g: f64, spp: u32) -> u32 {
    let ratio = g / MAX_SKEWNESS;
    let need = (spp as f64 * ratio * ratio).ceil();
    (need.min(u32::MAX as f64 / 2.0) as u32)
        .next_power_of_two()
        .max(spp)
}

/// The outcome of a scene validation.
pub struct SceneReport {
    pub checks: Vec<Check>,
    pub pairs: Vec<Pair>,
    pub films: Vec<(&'static str, Film, RenderStats)>,
    pub alpha: f64,
    pub alpha_row: f64,
}

/// The settings of `scene`'s render with strategy number `i` of
/// `STRATEGIES` (mis, nee, bsdf): independent samples with their own seeds, as the
/// z-tests assume.
pub fn strategy_settings(scene: &Scene, opts: &SceneOptions, i: usize) -> RenderSettings {
    RenderSettings {
        spp: opts.spp,
        seed: scene.render.seed.wrapping_add(i as u64),
        sampler: crate::sampler::SamplerKind::Independent,
        strategy: STRATEGIES[i].0,
        ..scene.render
    }
}

/// Renders `scene` with each strategy and compares them.
pub fn validate_scene(scene: &Scene, opts: &SceneOptions) -> Result<SceneReport> {
    let mut films = Vec::new();
    for (i, (_, name)) in STRATEGIES.iter().enumerate() {
        let mut s = scene.clone();
        s.render = strategy_settings(scene, opts, i);
        let ro = RenderOptions {
            threads: opts.threads,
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
    let mut tails = Vec::new();
    for i in 0..films.len() {
        for j in i + 1..films.len() {
            let (fa, fb) = (&films[i].1, &films[j].1);
            let stats = film_block_stats(fa, fb, block);
            let (ta, tb) = (Tail::of(fa, &stats), Tail::of(fb, &stats));
            let trusted = |b: usize, c: usize| ta.trusted(b, c) && tb.trusted(b, c);
            let name = format!("{} vs {}", films[i].0, films[j].0);
            checks.push(pair_row_of("agreement", &name, fa, fb, &stats, &trusted));
            pairs.push((i, j, stats));
            tails.push((ta, tb));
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
    let mut judged = Vec::new();
    for (k, ((i, j, stats), (ta, tb))) in pairs.into_iter().zip(tails).enumerate() {
        let tests = 3 * stats.count() + 3;
        let (fa, fb) = (&films[i].1, &films[j].1);
        let mut beyond = stats.judge(alpha_row, tests).0;
        // the image mean's sub-tests, as pair_row_of makes them
        let ((ma, sa), (mb, sb)) = (image_mean_and_se(fa), image_mean_and_se(fb));
        for c in 0..3 {
            let z = ZTest::new(
                ma[c] - mb[c],
                0.0,
                (sa[c] * sa[c] + sb[c] * sb[c]).sqrt(),
                0.0,
            )
            .z;
            let t = BlockTest {
                block: stats.count(),
                channel: c,
                z,
                threshold: t_threshold(alpha_row, tests, f64::INFINITY),
            };
            if t.over() {
                beyond.push(t);
            }
        }
        let (over, inconclusive): (Vec<BlockTest>, Vec<BlockTest>) = beyond
            .into_iter()
            .partition(|t| ta.trusted(t.block, t.channel) && tb.trusted(t.block, t.channel));
        let row = &mut checks[k];
        if row.pass && !inconclusive.is_empty() {
            row.inconclusive = true;
            let mut untrusted = Vec::new();
            for (name, tail) in [(films[i].0, &ta), (films[j].0, &tb)] {
                let g = inconclusive
                    .iter()
                    .map(|t| tail.skewness(t.block, t.channel))
                    .fold(0.0, f64::max);
                if g > MAX_SKEWNESS {
                    let spp = films
                        .iter()
                        .find(|f| f.0 == name)
                        .map_or(0, |f| f.1.sample_range().1);
                    untrusted.push(format!(
                        "{name} is heavy-tailed there at {spp} spp (skewness of a block mean up to {g:.2}, {MAX_SKEWNESS} trusted): rerun with --spp {}",
                        spp_to_trust(g, spp)
                    ));
                }
            }
            row.detail = format!(
                "{} block-channel(s) beyond the limit where the estimate is heavy-tailed; {}",
                inconclusive.len(),
                untrusted.join("; ")
            );
        }
        judged.push(Pair {
            a: films[i].0,
            b: films[j].0,
            stats,
            over,
            inconclusive,
        });
    }
    SceneReport {
        checks,
        pairs: judged,
        films,
        alpha,
        alpha_row,
    }
}

impl SceneReport {
    pub fn failed(&self) -> usize {
        self.checks.iter().filter(|c| !c.pass).count()
    }

    /// Rows that did not fail but could not be decided at this spp.
    pub fn inconclusive(&self) -> usize {
        self.checks
            .iter()
            .filter(|c| c.pass && c.inconclusive)
            .count()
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
        for c in self.checks.iter().filter(|c| c.pass && c.inconclusive) {
            s += &format!("{}: inconclusive: {}\n", c.name, c.detail);
        }
        s += &format!(
            "{} checks, {} failed, {} inconclusive; family-wise alpha {}, {:.2e} per row (Sidak)\n",
            self.checks.len(),
            self.failed(),
            self.inconclusive(),
            self.alpha,
            self.alpha_row
        );
        if self.pairs.iter().any(|p| !p.over.is_empty()) {
            s += "a disagreement of trusted blocks is a bug: a bias keeps its size as --spp grows (z grows with its square root) (docs/guide/validation.md)\n";
        }
        s
    }
}
