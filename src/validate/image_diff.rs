//! `rendeq diff`: the error of an image against a reference, and, where the
//! noise of either is known, a verdict on whether they are estimates of the
//! same image.
//!
//! - The metrics (RMSE, relative MSE, MAE, means) over the pixels finite in
//!   both images ([`crate::metrics`]); non-finite pixels are counted, located,
//!   and fail the comparison.
//! - FLIP on the images tone-mapped as the PNGs are ([`crate::flip`]).
//! - The noise of a side comes from rendeq's `variance.R/G/B` layers (each
//!   pixel's variance of its mean, with `samples.Y` - 1 degrees of freedom),
//!   or from K >= 2 independent renders (`--image-runs`, `--reference-runs`:
//!   the pixel's variance of the mean is the spread of the runs / K, with
//!   K - 1 degrees of freedom). A side with neither counts as exact.
//! - A z-test per block of `block` x `block` pixels and channel, and one of
//!   the image mean per channel. The family-wise false-alarm rate `alpha` is
//!   split in halves: one for the blocks (Šidák over blocks and channels),
//!   one for the mean's three channels. Each threshold is Student's t at the
//!   Welch-Satterthwaite degrees of freedom of its variance estimate, so a
//!   variance taken from four runs is not trusted like one from 1000 samples.
//!   The derivation is in `docs/testing.md#rendeq-diff-and-rendeq-validate-scene`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use glam::DVec3;
use serde::Serialize;

use super::stats::{BlockStats, BlockTest, PixelDiff, block_stats, t_threshold};
use crate::film::Film;
use crate::flip::{Flip, flip};
use crate::image_io::{Plane, read_exr};
use crate::metrics::{ImageError, image_error, nonfinite_pixels, read_rgb};

/// One side of a comparison: an estimate, and its noise if known.
#[derive(Debug, Clone)]
pub struct Side {
    /// What it was read from, for messages.
    pub label: String,
    pub width: u32,
    pub height: u32,
    pub rgb: Plane,
    /// Per pixel, the variance of the estimate (of the mean) and its degrees
    /// of freedom; `None` when the noise is unknown (counted as exact).
    pub variance: Option<Vec<(DVec3, f64)>>,
}

fn to_d(p: [f32; 3]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

impl Side {
    /// An EXR: its R, G, B, and rendeq's `variance.R/G/B` (with `samples.Y`)
    /// if it has them.
    pub fn from_exr(path: &Path) -> Result<Side> {
        let (w, h, rgb) = read_rgb(path)?;
        let (_, _, ch) = read_exr(path)?;
        let variance = match (
            ch.get("variance.R"),
            ch.get("variance.G"),
            ch.get("variance.B"),
        ) {
            (Some(r), Some(g), Some(b)) => {
                let samples = ch.get("samples.Y");
                Some(
                    (0..r.len())
                        .map(|i| {
                            let dof = samples.map_or(f64::INFINITY, |s| s[i] as f64 - 1.0);
                            (to_d([r[i], g[i], b[i]]), dof)
                        })
                        .collect(),
                )
            }
            _ => None,
        };
        Ok(Side {
            label: path.display().to_string(),
            width: w,
            height: h,
            rgb,
            variance,
        })
    }

    /// The mean of K >= 2 independent renders, with the variance of that mean
    /// estimated from their spread: s^2 / K with K - 1 degrees of freedom.
    pub fn from_runs(paths: &[PathBuf]) -> Result<Side> {
        ensure!(
            paths.len() >= 2,
            "a variance from runs needs at least 2 independent renders, got {}",
            paths.len()
        );
        let mut runs = Vec::new();
        for p in paths {
            let (w, h, rgb) = read_rgb(p)?;
            if let Some((w0, h0, _)) = runs.first() {
                ensure!(
                    (w, h) == (*w0, *h0),
                    "{} is {w}x{h} but {} is {w0}x{h0}",
                    p.display(),
                    paths[0].display()
                );
            }
            runs.push((w, h, rgb));
        }
        let (w, h) = (runs[0].0, runs[0].1);
        let k = runs.len() as f64;
        let mut rgb = Vec::with_capacity(runs[0].2.len());
        let mut variance = Vec::with_capacity(runs[0].2.len());
        for i in 0..runs[0].2.len() {
            let xs: Vec<DVec3> = runs.iter().map(|r| to_d(r.2[i])).collect();
            let mean = xs.iter().sum::<DVec3>() / k;
            let s2 = xs.iter().map(|x| (*x - mean) * (*x - mean)).sum::<DVec3>() / (k - 1.0);
            rgb.push(mean.as_vec3().to_array());
            variance.push((s2 / k, k - 1.0));
        }
        Ok(Side {
            label: format!(
                "the mean of {} runs ({}, ...)",
                paths.len(),
                paths[0].display()
            ),
            width: w,
            height: h,
            rgb,
            variance: Some(variance),
        })
    }

    /// A film, with each pixel's variance of the mean (n - 1 degrees of freedom).
    pub fn from_film(film: &Film, label: &str) -> Side {
        Side {
            label: label.to_string(),
            width: film.width,
            height: film.height,
            rgb: film.beauty(),
            variance: Some(
                film.pixels
                    .iter()
                    .map(|p| (p.beauty.variance, p.beauty.dof))
                    .collect(),
            ),
        }
    }

    /// Pixel `i`'s variance and degrees of freedom (zero and infinite when unknown).
    fn var(&self, i: usize) -> (DVec3, f64) {
        self.variance
            .as_ref()
            .map_or((DVec3::ZERO, f64::INFINITY), |v| v[i])
    }
}

/// Settings of a comparison.
#[derive(Debug, Clone, Copy)]
pub struct DiffOptions {
    /// Block side in pixels.
    pub block: u32,
    /// Family-wise false-alarm rate of the verdict.
    pub alpha: f64,
    /// Exposure (stops) of the tone mapping FLIP sees.
    pub exposure: f32,
}

impl Default for DiffOptions {
    fn default() -> Self {
        Self {
            block: 16,
            alpha: 0.01,
            exposure: 0.0,
        }
    }
}

/// Pixels with a NaN or infinite channel in one image.
#[derive(Debug, Clone, Serialize)]
pub struct NonFinite {
    pub count: usize,
    /// The first few, as [x, y].
    pub first: Vec<[u32; 2]>,
}

/// The worst block: where it is and how far beyond its threshold.
#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct WorstBlock {
    /// Top-left pixel of the block.
    pub x: u32,
    pub y: u32,
    pub channel: usize,
    pub z: f64,
    pub threshold: f64,
}

/// Everything `rendeq diff` reports (the JSON of `--json`).
#[derive(Debug, Clone, Serialize)]
pub struct DiffReport {
    pub rmse: f64,
    pub rel_mse: f64,
    pub mae: f64,
    pub flip: f64,
    /// Means over the pixels finite in both, over all channels.
    pub mean: f64,
    pub reference_mean: f64,
    /// z of the image mean per channel (null without a known noise).
    pub image_z: Option<[f64; 3]>,
    /// Blocks tested, and blocks with a channel beyond its threshold.
    pub blocks: usize,
    pub blocks_over: usize,
    /// The block z of largest |z| / threshold.
    pub worst_z: Option<f64>,
    /// The verdict: null when neither side's noise is known.
    pub agree: Option<bool>,
    pub block: u32,
    pub alpha: f64,
    /// The image mean's thresholds, per channel.
    pub(crate) image_z_threshold: Option<[f64; 3]>,
    pub(crate) worst_block: Option<WorstBlock>,
    /// Pixels compared (finite in both).
    pub pixels: usize,
    pub image_nonfinite: NonFinite,
    pub(crate) reference_nonfinite: NonFinite,
    /// Where the noise came from, per side.
    pub(crate) image_noise: String,
    pub(crate) reference_noise: String,
    #[serde(skip)]
    pub flip_map: Option<Flip>,
    #[serde(skip)]
    pub(crate) block_stats: Option<BlockStats>,
    #[serde(skip)]
    pub width: u32,
    #[serde(skip)]
    pub height: u32,
}

fn nonfinite(side: &Side) -> NonFinite {
    let idx = nonfinite_pixels(&side.rgb);
    NonFinite {
        count: idx.len(),
        first: idx
            .iter()
            .take(5)
            .map(|&i| [i as u32 % side.width, i as u32 / side.width])
            .collect(),
    }
}

fn noise(side: &Side) -> String {
    match &side.variance {
        None => "unknown (counted as exact)".into(),
        Some(v) => {
            let dof = v.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            if dof.is_finite() {
                format!("per-pixel variance, >= {dof} degrees of freedom")
            } else {
                "per-pixel variance".into()
            }
        }
    }
}

/// Compares `image` with `reference`.
pub fn diff(image: &Side, reference: &Side, opts: &DiffOptions) -> Result<DiffReport> {
    if (image.width, image.height) != (reference.width, reference.height) {
        bail!(
            "{} is {}x{} but {} is {}x{}",
            image.label,
            image.width,
            image.height,
            reference.label,
            reference.width,
            reference.height
        );
    }
    ensure!(opts.block >= 1, "--block must be >= 1");
    ensure!(
        opts.alpha > 0.0 && opts.alpha < 1.0,
        "--alpha must be in (0, 1), got {}",
        opts.alpha
    );
    let (w, h) = (image.width, image.height);
    let e: ImageError = image_error(&image.rgb, &reference.rgb)
        .with_context(|| format!("comparing {} with {}", image.label, reference.label))?;
    let f = flip(&image.rgb, &reference.rgb, w, h, opts.exposure);
    let mut report = DiffReport {
        rmse: e.rmse,
        rel_mse: e.rel_mse,
        mae: e.mae,
        flip: f.mean,
        mean: e.mean,
        reference_mean: e.reference_mean,
        image_z: None,
        blocks: 0,
        blocks_over: 0,
        worst_z: None,
        agree: None,
        block: opts.block,
        alpha: opts.alpha,
        image_z_threshold: None,
        worst_block: None,
        pixels: e.pixels,
        image_nonfinite: nonfinite(image),
        reference_nonfinite: nonfinite(reference),
        image_noise: noise(image),
        reference_noise: noise(reference),
        flip_map: Some(f),
        block_stats: None,
        width: w,
        height: h,
    };
    if image.variance.is_none() && reference.variance.is_none() {
        return Ok(report);
    }
    // a pixel is tested when both estimates and their variances are finite
    let pixel = |i: usize| -> Option<PixelDiff> {
        let (a, b) = (to_d(image.rgb[i]), to_d(reference.rgb[i]));
        let ((va, na), (vb, nb)) = (image.var(i), reference.var(i));
        let var = va + vb + rounding_variance(a, b);
        (a.is_finite() && b.is_finite() && var.is_finite() && na > 0.0 && nb > 0.0).then(|| {
            // Satterthwaite: the pixel's combined variance counts with the dof
            // of its parts; block_stats combines the pixels the same way
            let dof = combined_dof(va, na, vb, nb);
            PixelDiff {
                diff: a - b,
                var,
                dof,
            }
        })
    };
    let stats = block_stats(w, h, opts.block, pixel);
    let tested = stats.tested();
    if tested == 0 {
        return Ok(report);
    }
    let (over, worst) = stats.judge(opts.alpha / 2.0, 3 * tested);
    let over_blocks: std::collections::BTreeSet<usize> =
        over.iter().map(|t: &BlockTest| t.block).collect();
    // the image mean: one block of the whole image
    let whole = block_stats(w, h, w.max(h), pixel);
    let mut image_z = [0.0; 3];
    let mut image_thr = [0.0; 3];
    let mut mean_ok = true;
    for c in 0..3 {
        image_z[c] = whole.z(0, c);
        image_thr[c] = t_threshold(opts.alpha / 2.0, 3, whole.dof[0][c]);
        mean_ok &= image_z[c].abs() <= image_thr[c];
    }
    report.image_z = Some(image_z);
    report.image_z_threshold = Some(image_thr);
    report.blocks = tested;
    report.blocks_over = over_blocks.len();
    report.worst_z = worst.map(|t| t.z);
    report.worst_block = worst.map(|t| {
        let (x, y) = stats.block_origin(t.block);
        WorstBlock {
            x,
            y,
            channel: t.channel,
            z: t.z,
            threshold: t.threshold,
        }
    });
    report.agree = Some(over.is_empty() && mean_ok);
    report.block_stats = Some(stats);
    Ok(report)
}

/// The variance a pixel's difference carries from f32 arithmetic alone, at
/// least: the standard deviation 2^-16 max(|a|, |b|). A splatting film sums
/// each pixel's weighted samples in f32 (hundreds to thousands of terms:
/// sqrt(n) times the f32 epsilon is 1e-6 to 5e-5 of the value), so two
/// exact renders of a sky pixel differ by a few ulps with a spread across
/// runs of as little; without this floor that difference is "30 standard
/// errors". It is far below any pixel noise a render has (1e-3 of the value
/// and more), so it changes no verdict on noisy pixels.
fn rounding_variance(a: DVec3, b: DVec3) -> DVec3 {
    let s = a.abs().max(b.abs()) * (1.0 / 65536.0);
    s * s
}

/// Welch-Satterthwaite degrees of freedom of va + vb (per channel, the
/// smallest; a side with infinite dof is exact in its variance).
fn combined_dof(va: DVec3, na: f64, vb: DVec3, nb: f64) -> f64 {
    (0..3)
        .map(|c| {
            let v = va[c] + vb[c];
            let den = va[c] * va[c] / na + vb[c] * vb[c] / nb;
            if den > 0.0 {
                v * v / den
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

impl DiffReport {
    /// No non-finite pixel, and not `differ`.
    pub fn pass(&self) -> bool {
        self.image_nonfinite.count == 0
            && self.reference_nonfinite.count == 0
            && self.agree != Some(false)
    }

    /// The human-readable report.
    pub fn table(&self) -> String {
        let mut s = format!(
            "rmse {:.6e}  rel_mse {:.6e}  mae {:.6e}  mean {:.6} (reference {:.6}, ratio {:.5})\n",
            self.rmse,
            self.rel_mse,
            self.mae,
            self.mean,
            self.reference_mean,
            self.mean / self.reference_mean
        );
        s += &format!(
            "flip {:.6}  (LDR-FLIP of the tone-mapped images, 67 pixels per degree)\n",
            self.flip
        );
        for (what, n) in [
            ("image", &self.image_nonfinite),
            ("reference", &self.reference_nonfinite),
        ] {
            if n.count > 0 {
                let at: Vec<String> = n
                    .first
                    .iter()
                    .map(|p| format!("({}, {})", p[0], p[1]))
                    .collect();
                s += &format!(
                    "NON-FINITE: {} pixels of the {what} are NaN or infinite, first at {}; the metrics are over the other {} pixels\n",
                    n.count,
                    at.join(", "),
                    self.pixels
                );
            }
        }
        s += &format!(
            "noise: image {}; reference {}\n",
            self.image_noise, self.reference_noise
        );
        match (self.image_z, self.image_z_threshold) {
            (Some(z), Some(t)) => {
                s += &format!(
                    "image mean z  R {:+.2}  G {:+.2}  B {:+.2}  (thresholds {:.2} {:.2} {:.2})\n",
                    z[0], z[1], z[2], t[0], t[1], t[2]
                );
                s += &format!(
                    "blocks {}x{}: {} tested, {} beyond their thresholds (Sidak over blocks and channels, alpha {} split between blocks and mean)\n",
                    self.block, self.block, self.blocks, self.blocks_over, self.alpha
                );
                if let Some(b) = self.worst_block {
                    s += &format!(
                        "worst block at pixel ({}, {}) channel {}: z {:+.2} (threshold {:.2})\n",
                        b.x,
                        b.y,
                        ["R", "G", "B"][b.channel],
                        b.z,
                        b.threshold
                    );
                }
            }
            _ => {
                s += "no verdict: neither image carries variance layers (give --image-runs or --reference-runs)\n"
            }
        }
        let verdict = match self.agree {
            _ if !self.pass() && self.agree != Some(false) => "differ (non-finite pixels)",
            Some(true) => "agree",
            Some(false) => "differ",
            None => "no verdict",
        };
        s += &format!("verdict: {verdict}\n");
        s
    }

    /// The z map: every pixel coloured by its block's signed z on the
    /// diverging scale, saturated at the blocks' threshold (black: untested),
    /// with the scale bar below. (width, height, RGB8 bytes).
    pub fn z_map_rgb8(&self) -> Option<(u32, u32, Vec<u8>)> {
        let stats = self.block_stats.as_ref()?;
        let zb = stats.block_z();
        let range = self.worst_block.map_or(1.0, |b| b.threshold);
        Some(block_z_map(stats, &zb, self.width, self.height, range))
    }
}

/// A per-pixel image of per-block values in false colour with a scale bar.
pub fn block_z_map(
    stats: &BlockStats,
    zb: &[f64],
    width: u32,
    height: u32,
    range: f64,
) -> (u32, u32, Vec<u8>) {
    let values: Vec<f64> = (0..width * height)
        .map(|i| zb[stats.block_of(i % width, i / width)])
        .collect();
    crate::falsecolor::signed_map_with_bar(&values, width, range)
}
