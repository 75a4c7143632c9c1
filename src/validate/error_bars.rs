//! Error bars: the film's variance layer (each pixel's estimated variance of
//! its mean, [`crate::film::Moments::variance`]) against the spread
//! of independent renders, and `rendeq diff`'s z against its distribution.
//!
//! K renders of the Cornell box with the independent sampler and K seeds, at
//! 2, 4 and 64 spp (`SPP`). For one sample count, split the K renders in
//! two halves; per pixel i, channel c and half h:
//!
//! - S, the sample variance of the half's K/2 pixel means (K/2 - 1 dof):
//!   unbiased for the variance of one render's pixel mean, sigma^2;
//! - V, the mean over the half of the stored variance of the mean: unbiased
//!   for the same sigma^2 when the film is right (at 2 spp each stored value
//!   rests on one degree of freedom, but its expectation is still right);
//! - a weight w = n / s^2, s^2 the pooled variance of one sample over every
//!   render outside the half, so w is independent of S and V and w sigma^2 is
//!   about 1: every pixel counts alike, however bright.
//!
//! D_i = sum over h and c of w (S - V) has expectation 0 in every pixel when
//! the film is right; pixels are independent, so the mean of D_i over the N
//! pixels over its standard error s_D / sqrt(N) is Student's t with N - 1
//! dof (a one-sample t-test: the pixels need not share a distribution, only
//! an expectation of 0). The row reports the ratio R = sum w S / sum w V (1
//! when the error bars are right, the square of their error otherwise),
//! with the standard error s_D / (sqrt(N) mean w V).
//!
//! For normal samples the interval is the chi-square one: (K/2 - 1) S /
//! sigma^2 is chi-square with K/2 - 1 dof, so Var(w S) = 2 / (K/2 - 1), and
//! Var(w V) = 2 / (K/2 (n - 1)); the detail gives that standard error beside
//! the measured one. Path-traced samples are not normal (at 2 spp a pixel's
//! samples are a few light paths, heavy-tailed) and the channels are
//! correlated, so the row's interval takes Var(D_i) from the pixels' own
//! spread instead: the chi-square variance with the samples' real kurtosis.
//! The derivation is in `docs/testing.md#error-bars`.
//!
//! The `diff` row pairs the 64-spp renders (two independent films of one
//! image) and runs `rendeq diff`'s own statistics on them
//! ([`super::image_diff::diff`], 4 x 4 blocks): each block's z is Student's t
//! with its Welch-Satterthwaite dof nu, so E\[z^2\] = nu / (nu - 2). Per block
//! the three channels' z^2 are averaged, and the mean over blocks is t-tested
//! against the mean of nu / (nu - 2), with the standard error from the
//! blocks' spread: error bars too small by a factor make z^2 too large by
//! its square.

use std::path::Path;

use anyhow::{Result, ensure};
use glam::DVec3;

use super::Level;
use super::check::Check;
use super::image_diff::{DiffOptions, Side, diff};
use crate::film::Film;
use crate::sampler::{REPLICATES, SamplerKind};
use crate::scene::{Scene, load_scene};

/// Sample counts of the renders with `sampler`: the Sobol sampler's
/// variance needs every replicate filled, so its counts are multiples of them.
pub(crate) fn spp(sampler: SamplerKind) -> [u32; 3] {
    match sampler {
        SamplerKind::Independent => [2, 4, 64],
        SamplerKind::Sobol => [REPLICATES as u32, 4 * REPLICATES as u32, 64],
    }
}

/// Resolution (square) and renders per sample count of a level.
pub fn settings(level: Level) -> (u32, usize) {
    match level {
        Level::Quick => (32, 16),
        Level::Full => (64, 16),
    }
}

/// The renders: for each sample count of `spp`, K films of the Cornell box with
/// `sampler` at the level's resolution, each with its own seed (`render`
/// adds the suite's, and keeps the scene's sampler).
pub fn render_films(
    scenes: &Path,
    level: Level,
    sampler: SamplerKind,
    render: &dyn Fn(&Scene) -> Result<Film>,
) -> Result<Vec<(u32, Vec<Film>)>> {
    let (res, k) = settings(level);
    render_films_at(scenes, res, k, sampler, render)
}

/// [`render_films`] at `res` x `res` pixels with `k` renders per sample count.
pub(crate) fn render_films_at(
    scenes: &Path,
    res: u32,
    k: usize,
    sampler: SamplerKind,
    render: &dyn Fn(&Scene) -> Result<Film>,
) -> Result<Vec<(u32, Vec<Film>)>> {
    let mut scene = load_scene(scenes.join("cornell.toml"))?;
    scene.set_resolution(res, res)?;
    scene.render.sampler = sampler;
    let base = scene.render.seed;
    let mut out = Vec::new();
    for (j, &spp) in spp(sampler).iter().enumerate() {
        let mut films = Vec::new();
        for r in 0..k {
            let mut s = scene.clone();
            s.render.spp = spp;
            s.render.seed = base.wrapping_add(0x5eed_0000 + (j * 1000 + r) as u64);
            films.push(render(&s)?);
        }
        out.push((spp, films));
    }
    Ok(out)
}

/// Mean and sample standard deviation.
fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// Per pixel, the sums over `films` of M2 and of the degrees of freedom n - 1:
/// their ratio is the pooled variance of one sample.
fn m2_sums<'a>(films: impl Iterator<Item = &'a Film>, np: usize) -> Vec<(DVec3, f64)> {
    let mut out = vec![(DVec3::ZERO, 0.0); np];
    for f in films {
        for (o, p) in out.iter_mut().zip(&f.pixels) {
            if p.n >= 2 {
                o.0 += p.beauty.m2;
                o.1 += p.n as f64 - 1.0;
            }
        }
    }
    out
}

/// The measurement of one spread row ([`spread`]).
#[derive(Debug, Clone, Copy)]
pub struct Spread {
    /// sum w S / sum w V: 1 when the error bars are right.
    pub ratio: f64,
    /// Its standard error, from the pixels' spread of w (S - V).
    pub stderr: f64,
    /// Student's t of the mean of w (S - V) (pixels - 1 dof).
    pub t: f64,
    /// Pixels tested.
    pub pixels: usize,
    /// The standard error of `ratio` for normal samples and independent
    /// channels (chi-square variances), for comparison.
    pub(crate) stderr_normal: f64,
}

/// The stored variance of the mean of the renders `groups[j]` against their
/// spread. Each group's renders are split in two halves; per pixel i,
/// channel c and half h:
///
/// - S, the sample variance of the half's pixel means (K/2 - 1 dof);
/// - V, the mean over the half of the stored variance of the mean;
/// - w = n / s^2, s^2 the pooled variance of one sample over every
///   render *outside* the half (every group's: a sample's variance does not
///   depend on the sample count), so w is independent of S and V and
///   E\[w (S - V)\] = 0 when the film is right. w, about 1 / E\[S\], makes
///   each pixel count alike however bright (w S has mean about 1 and a
///   variance about 2 / (K/2 - 1) in every pixel); pixels with s^2 = 0 are
///   left out.
///
/// D_i = sum over h and c of w (S - V): independent across pixels, of mean 0;
/// the t of their mean is the row's statistic.
pub fn spread(groups: &[(u32, Vec<Film>)], j: usize) -> Result<Spread> {
    let (spp, films) = (&groups[j].0, &groups[j].1);
    let k = films.len();
    ensure!(
        k >= 4,
        "the spread of renders needs at least 4 of them, got {k}"
    );
    let np = films[0].pixels.len();
    let all = m2_sums(groups.iter().flat_map(|g| g.1.iter()), np);
    let halves = [&films[..k / 2], &films[k / 2..]];
    let own: Vec<_> = halves.iter().map(|h| m2_sums(h.iter(), np)).collect();
    let n = *spp as f64;
    let (mut num, mut den) = (0.0, 0.0);
    let mut d = Vec::with_capacity(np);
    'pixel: for i in 0..np {
        let (mut ni, mut vi, mut di) = (0.0, 0.0, 0.0);
        for (h, half) in halves.iter().enumerate() {
            let kh = half.len() as f64;
            let (m2, dof) = (all[i].0 - own[h][i].0, all[i].1 - own[h][i].1);
            let mean = half.iter().map(|f| f.pixels[i].beauty.mean).sum::<DVec3>() / kh;
            let s = half
                .iter()
                .map(|f| (f.pixels[i].beauty.mean - mean).powf(2.0))
                .sum::<DVec3>()
                / (kh - 1.0);
            let v = half
                .iter()
                .map(|f| f.pixels[i].beauty.variance)
                .sum::<DVec3>()
                / kh;
            for c in 0..3 {
                let s2 = m2[c] / dof;
                if !(s2 > 0.0 && s2.is_finite() && s[c].is_finite() && v[c].is_finite()) {
                    continue 'pixel;
                }
                let w = n / s2;
                ni += w * s[c];
                vi += w * v[c];
                di += w * (s[c] - v[c]);
            }
        }
        num += ni;
        den += vi;
        d.push(di);
    }
    let pixels = d.len();
    ensure!(pixels >= 2 && den > 0.0, "no pixel with a known variance");
    let (d_mean, d_sd) = mean_sd(&d);
    let se_d = d_sd / (pixels as f64).sqrt();
    // chi-square: Var(w S) = 2 / (K/2 - 1), Var(w V) = 2 / (K/2 (n - 1)), per
    // half and channel, with w sigma^2 = 1
    let dof = films[0].pixels[0].beauty.dof;
    let var_normal: f64 = halves
        .iter()
        .map(|h| {
            let kh = h.len() as f64;
            3.0 * (2.0 / (kh - 1.0) + 2.0 / (kh * dof))
        })
        .sum();
    let mean_den = den / pixels as f64;
    Ok(Spread {
        stderr_normal: (var_normal / pixels as f64).sqrt() / mean_den,
        ratio: num / den,
        stderr: se_d / mean_den,
        t: d_mean / se_d,
        pixels,
    })
}

/// The stored variance of the mean against the spread of the renders of
/// `groups[j]` (one sample count) as a row ([`spread`]).
pub(crate) fn spread_row(
    groups: &[(u32, Vec<Film>)],
    j: usize,
    sampler: SamplerKind,
) -> Result<Check> {
    let (spp, k) = (groups[j].0, groups[j].1.len());
    let m = spread(groups, j)?;
    Ok(Check::z(
        "error bars",
        format!(
            "Cornell box, {} sampler, at {spp} spp: spread of {k} renders / stored variance of the mean",
            sampler.name()
        ),
        "independent renders: their sample variance, ratio 1",
        1.0,
        m.ratio,
        m.stderr,
        m.t,
        1,
        format!(
            "{} px x 3 channels, 2 halves of {} seeds, weights from the other renders; error bars {:+.1} % off; chi-square stderr {:.4}",
            m.pixels,
            k / 2,
            (m.ratio.sqrt() - 1.0) * 100.0,
            m.stderr_normal
        ),
    )
    .with_dof((m.pixels - 1) as f64))
}

/// `rendeq diff`'s z^2 between pairs of independent renders against E\[t^2\].
pub(crate) fn diff_row(spp: u32, films: &[Film], sampler: SamplerKind) -> Result<Check> {
    let block = 4;
    let opts = DiffOptions {
        block,
        ..DiffOptions::default()
    };
    let (mut u, mut e) = (Vec::new(), Vec::new());
    for pair in films.chunks_exact(2) {
        let a = Side::from_film(&pair[0], "render a");
        let b = Side::from_film(&pair[1], "render b");
        let r = diff(&a, &b, &opts)?;
        let Some(stats) = r.block_stats else {
            continue;
        };
        for bl in 0..stats.count() {
            let z2: Vec<f64> = (0..3).map(|c| stats.z(bl, c).powi(2)).collect();
            let nu = stats.dof[bl];
            if z2.iter().any(|z| !z.is_finite()) || nu.min_element() <= 2.0 {
                continue;
            }
            u.push(z2.iter().sum::<f64>() / 3.0);
            e.push((0..3).map(|c| nu[c] / (nu[c] - 2.0)).sum::<f64>() / 3.0);
        }
    }
    let n = u.len();
    ensure!(n >= 2, "no block tested");
    let dd: Vec<f64> = u.iter().zip(&e).map(|(u, e)| u - e).collect();
    let (d_mean, d_sd) = mean_sd(&dd);
    let se = d_sd / (n as f64).sqrt();
    let (um, em) = (
        u.iter().sum::<f64>() / n as f64,
        e.iter().sum::<f64>() / n as f64,
    );
    Ok(Check::z(
        "error bars",
        format!(
            "diff of independent renders, {} sampler, at {spp} spp: mean z^2 of {block}x{block} blocks",
            sampler.name()
        ),
        "Student t at the blocks' dof: E[z^2] = nu / (nu - 2)",
        em,
        um,
        se,
        d_mean / se,
        1,
        format!(
            "{n} blocks of {} pairs of renders (diff's z, 3 channels averaged per block)",
            films.len() / 2
        ),
    )
    .with_dof((n - 1) as f64))
}

/// The rows of renders already made ([`render_films`]): one spread row per
/// sample count and the `diff` row at the largest.
pub fn rows_of(films: &[(u32, Vec<Film>)], sampler: SamplerKind) -> Result<Vec<Check>> {
    let mut rows = Vec::new();
    for j in 0..films.len() {
        rows.push(spread_row(films, j, sampler)?);
    }
    if let Some((spp, f)) = films.last() {
        rows.push(diff_row(*spp, f, sampler)?);
    }
    Ok(rows)
}

/// The error-bar rows of the suite, for both samplers.
pub fn rows(
    scenes: &Path,
    level: Level,
    render: &dyn Fn(&Scene) -> Result<Film>,
) -> Result<Vec<Check>> {
    let mut rows = Vec::new();
    for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
        rows.extend(rows_of(
            &render_films(scenes, level, sampler, render)?,
            sampler,
        )?);
    }
    Ok(rows)
}
