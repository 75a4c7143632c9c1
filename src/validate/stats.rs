//! The statistics behind every verdict rendeq prints (`validate`, `diff`,
//! `converge`) and behind the test suite's assertions (`tests/common/`
//! re-exports these): z thresholds with a Šidák correction, the standard
//! error of an image mean, block z-tests between two films, and a
//! least-squares line with the confidence interval of its slope. The
//! reasoning is in `docs/testing.md#how-the-statistical-tests-decide`.

use glam::DVec3;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

use crate::film::Film;

/// Per-test false-alarm rate that gives a family-wise rate `alpha` over `m`
/// independent tests (Šidák 1967): 1 - (1 - alpha)^(1/m).
pub fn sidak(alpha: f64, m: usize) -> f64 {
    // -expm1(ln(1 - alpha) / m) keeps precision when alpha / m is tiny
    -((-alpha).ln_1p() / m.max(1) as f64).exp_m1()
}

/// Two-sided normal p-value of `z`: P(|Z| > |z|).
pub(crate) fn normal_p_value(z: f64) -> f64 {
    statrs::function::erf::erfc(z.abs() / std::f64::consts::SQRT_2)
}

/// Two-sided normal quantile for a family-wise false-alarm rate `alpha` over
/// `m` independent z-tests (Šidák), by bisection on the complementary error function.
pub fn z_threshold(alpha: f64, m: usize) -> f64 {
    let per_test = sidak(alpha, m);
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if normal_p_value(mid) > per_test {
            lo = mid
        } else {
            hi = mid
        }
    }
    hi
}

/// Two-sided Student-t quantile with `dof` degrees of freedom for a
/// family-wise rate `alpha` over `m` tests (Šidák). With few samples (a
/// variance estimated from a handful of independent renders) the statistic
/// is t- not normally distributed, and the normal threshold would be too small.
pub fn t_threshold(alpha: f64, m: usize, dof: f64) -> f64 {
    if !(dof.is_finite()) || dof > 1e6 {
        return z_threshold(alpha, m);
    }
    let per_test = sidak(alpha, m);
    let t = StudentsT::new(0.0, 1.0, dof.max(1e-3)).expect("positive degrees of freedom");
    t.inverse_cdf(1.0 - per_test / 2.0)
}

/// The normal z with the same tail probability as Student's t at `dof`
/// degrees of freedom, sign kept: a statistic whose standard error is
/// estimated with few degrees of freedom (a pixel of the Sobol sampler, 3) is
/// t-distributed, and this puts it on the scale of one normal threshold
/// shared with pixels of any other count. Infinite dof leave it as it is.
pub fn t_as_z(t: f64, dof: f64) -> f64 {
    if !t.is_finite() || t == 0.0 || !dof.is_finite() || dof > 1e6 {
        return t;
    }
    let tail = StudentsT::new(0.0, 1.0, dof.max(1e-3))
        .expect("positive degrees of freedom")
        .sf(t.abs());
    // Φ⁻¹(1 - tail), from the upper tail so that small tails keep their precision
    let z = -Normal::standard().inverse_cdf(tail);
    t.signum() * z
}

/// Upper-tail p-value of a chi-square statistic: Q(dof/2, x^2/2), the
/// regularized upper incomplete gamma function.
pub(crate) fn chi2_p_value(statistic: f64, dof: usize) -> f64 {
    statrs::function::gamma::gamma_ur(dof.max(1) as f64 / 2.0, statistic.max(0.0) / 2.0)
}

/// The z (one-sided normal quantile) of an upper-tail p-value, so chi-square
/// rows can be read on the same scale as the others.
pub(crate) fn z_of_upper_p(p: f64) -> f64 {
    if !(p < 1.0) {
        return f64::NEG_INFINITY;
    }
    if !(p > 0.0) {
        return f64::INFINITY;
    }
    // P(Z > z) = erfc(z / sqrt 2) / 2, decreasing in z
    let (mut lo, mut hi) = (-40.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 0.5 * statrs::function::erf::erfc(mid / std::f64::consts::SQRT_2) > p {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Mean over all pixels with its standard error (pixels are independent):
/// se^2 = sum of the pixels' variances of the mean / N^2.
pub fn image_mean_and_se(film: &Film) -> (DVec3, DVec3) {
    let n = film.pixels.len() as f64;
    let mean = film.image_mean();
    let var: DVec3 = film.pixels.iter().map(|p| p.beauty.variance).sum::<DVec3>() / (n * n);
    (mean, var.map(f64::sqrt))
}

/// The skewness of the mean of the samples of `pixels`, per channel,
/// estimated from each pixel's first two moments: the signature of a heavy
/// tail, and what decides whether the mean's z-test can be trusted.
///
/// A pixel whose n samples have effective count n_eff = (Σ x)² / Σ x²
/// (Kish's effective sample size: n / (1 + v²) for a coefficient of
/// variation v, about k for an estimate dominated by k rare large samples)
/// has a mean of skewness about 1/√n_eff, the skewness of a Poisson count of
/// n_eff events. The third cumulants of independent pixels add, so the
/// pooled mean's skewness is
///
/// γ = Σ σᵢ³ / √n_eff,ᵢ / (Σ σᵢ²)^(3/2),
///
/// with σᵢ² the variance of pixel i's mean. Unlike one effective count over
/// all the samples, γ is large whenever the variance is carried by a few
/// rare samples, however many ordinary samples surround them, and stays
/// small for a block of smooth pixels of very different brightness. 0 for a
/// channel without variance (docs/guide/validation.md#heavy-tails-and-inconclusive-blocks).
pub(crate) fn mean_skewness<'a>(pixels: impl IntoIterator<Item = &'a crate::film::Pixel>) -> DVec3 {
    let (mut k3, mut var) = (DVec3::ZERO, DVec3::ZERO);
    for p in pixels {
        if p.n < 2 {
            continue;
        }
        let n = p.n as f64;
        let m = p.beauty.mean;
        let sum_sq = p.beauty.m2 + m * m * n;
        for c in 0..3 {
            if sum_sq[c] <= 0.0 {
                continue;
            }
            let n_eff = (n * m[c]).powi(2) / sum_sq[c];
            let s2 = p.beauty.m2[c] / (n * (n - 1.0));
            var[c] += s2;
            k3[c] += s2 * s2.sqrt() / n_eff.max(1.0).sqrt();
        }
    }
    DVec3::from_array(std::array::from_fn(|c| {
        if var[c] > 0.0 {
            k3[c] / var[c].powf(1.5)
        } else {
            0.0
        }
    }))
}

/// The largest skewness of a mean ([`mean_skewness`]) at which
/// `validate SCENE` trusts its z-test. The one-term Edgeworth expansion
/// changes a normal tail probability by the factor 1 + γ (z² − 1) / 6; at the
/// Šidák thresholds of an image (|z| ≈ 4 to 5) that stays within a third for
/// γ ≤ 0.1, so a correct renderer's false-alarm rate stays near alpha. It is
/// the skewness of a Poisson count of 100 events.
pub(crate) const MAX_SKEWNESS: f64 = 0.1;

/// One z-test of an estimate against an expected value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZTest {
    pub measured: f64,
    pub expected: f64,
    pub stderr: f64,
    /// (measured - expected) / stderr, after a known deterministic bias
    /// `floor` is allowed for (see [`ZTest::new`]).
    pub z: f64,
}

impl ZTest {
    /// `floor` is a documented deterministic bias bound: differences within it
    /// count as zero (pass 0 when there is none).
    pub fn new(measured: f64, expected: f64, stderr: f64, floor: f64) -> Self {
        let d = measured - expected;
        let d = d.signum() * (d.abs() - floor).max(0.0);
        let z = if d == 0.0 {
            0.0
        } else if stderr > 0.0 {
            d / stderr
        } else {
            d.signum() * f64::INFINITY
        };
        Self {
            measured,
            expected,
            stderr,
            z: if measured.is_finite() { z } else { f64::NAN },
        }
    }

    /// The test with its z read as Student's t at `dof` degrees of freedom
    /// ([`t_as_z`]): for a standard error estimated from few of them.
    pub fn with_dof(self, dof: f64) -> Self {
        Self {
            z: t_as_z(self.z, dof),
            ..self
        }
    }

    /// Within `threshold` standard errors (NaN fails).
    pub fn passes(&self, threshold: f64) -> bool {
        self.z.abs() <= threshold
    }
}

/// The worst of a family of z-tests and how many there were.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Worst {
    pub test: ZTest,
    /// Where it is, e.g. a pixel or block index and a channel.
    pub index: usize,
    pub channel: usize,
    pub tests: usize,
}

impl Worst {
    /// The largest |z| of `tests` (NaN counts as the worst).
    pub fn of(tests: impl IntoIterator<Item = (usize, usize, ZTest)>) -> Option<Worst> {
        let mut worst: Option<Worst> = None;
        let mut count = 0;
        for (index, channel, t) in tests {
            count += 1;
            let key = |t: &ZTest| {
                if t.z.is_nan() {
                    f64::INFINITY
                } else {
                    t.z.abs()
                }
            };
            if worst.as_ref().is_none_or(|w| key(&t) > key(&w.test)) {
                worst = Some(Worst {
                    test: t,
                    index,
                    channel,
                    tests: 0,
                });
            }
        }
        worst.map(|w| Worst { tests: count, ..w })
    }
}

/// Every pixel of `film`, and its image mean, against `expected`: the tests
/// of [`film_equals`].
#[derive(Debug, Clone, Copy)]
pub struct FilmEquals {
    pub worst_pixel: Worst,
    /// The image mean's worst channel.
    pub mean: Worst,
    /// Thresholds for the pixels and for the mean.
    pub z_pixels: f64,
    pub z_mean: f64,
}

impl FilmEquals {
    pub fn pass(&self) -> bool {
        self.worst_pixel.test.passes(self.z_pixels) && self.mean.test.passes(self.z_mean)
    }
}

/// Every pixel, and the image mean, of `film` against `expected`. The
/// false-alarm rate `alpha` is split in halves: one for the pixels (Šidák over
/// all pixels and channels), one for the image mean's three channels, so the
/// mean, whose standard error is the smallest, is tested with its own,
/// tighter threshold (a small bias, such as a leak, shows there first).
/// `rel_floor` allows for an exactly known, documented deterministic bias
/// (relative to `expected`).
pub fn film_equals(film: &Film, expected: DVec3, rel_floor: f64, alpha: f64) -> FilmEquals {
    let z_pixels = z_threshold(alpha / 2.0, film.pixels.len() * 3);
    let z_mean = z_threshold(alpha / 2.0, 3);
    let pixels = film.pixels.iter().enumerate().flat_map(|(i, p)| {
        let se = p.beauty.variance.map(f64::sqrt);
        (0..3).map(move |c| {
            // 1e-6: f32 rounding of the samples
            let floor = rel_floor * expected[c] + 1e-6;
            (
                i,
                c,
                ZTest::new(p.beauty.mean[c], expected[c], se[c], floor).with_dof(p.beauty.dof),
            )
        })
    });
    let (mean, se) = image_mean_and_se(film);
    let means = (0..3).map(|c| {
        let floor = rel_floor * expected[c] + 1e-7;
        (0, c, ZTest::new(mean[c], expected[c], se[c], floor))
    });
    FilmEquals {
        worst_pixel: Worst::of(pixels).expect("a film has pixels"),
        mean: Worst::of(means).expect("three channels"),
        z_pixels,
        z_mean,
    }
}

/// Per-pixel inputs of a block z-test: the difference of two estimates, the
/// variance of that difference, and the degrees of freedom of the variance
/// estimate (n - 1 for a pixel's own Welford variance over n samples, K - 1
/// for a spread over K independent renders; infinite if the variance is known).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelDiff {
    pub diff: DVec3,
    pub var: DVec3,
    pub dof: f64,
}

/// Block means of the difference of two images and their variances, for
/// z-tests. Pixels are independent, so a block's variance is the sum of its
/// pixels' variances over n^2; its degrees of freedom follow Welch and
/// Satterthwaite: (sum v)^2 / sum (v^2 / dof).
#[derive(Debug, Clone)]
pub struct BlockStats {
    pub block: u32,
    pub(crate) blocks_x: u32,
    pub(crate) blocks_y: u32,
    /// Per block: mean difference, its variance and degrees of freedom, per channel.
    pub diff: Vec<DVec3>,
    pub var: Vec<DVec3>,
    pub dof: Vec<DVec3>,
}

/// One block and channel beyond its threshold (or the worst one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockTest {
    pub block: usize,
    pub channel: usize,
    pub z: f64,
    /// The Šidák threshold for this block's degrees of freedom.
    pub threshold: f64,
}

impl BlockTest {
    pub fn over(&self) -> bool {
        !(self.z.abs() <= self.threshold)
    }
}

/// Splits a `width` x `height` image into `block` x `block` blocks and
/// accumulates the difference of every pixel the closure gives (`None`:
/// leave the pixel out, e.g. not finite). The last row and column of blocks
/// take the remainder (they are `block` to 2 `block` - 1 pixels wide), so no
/// block is a sliver with too few samples for the central limit theorem.
pub(crate) fn block_stats(
    width: u32,
    height: u32,
    block: u32,
    pixel: impl Fn(usize) -> Option<PixelDiff>,
) -> BlockStats {
    let block = block.max(1);
    let (bx, by) = ((width / block).max(1), (height / block).max(1));
    let nb = (bx * by) as usize;
    let (mut sum, mut var, mut var2) = (
        vec![DVec3::ZERO; nb],
        vec![DVec3::ZERO; nb],
        vec![DVec3::ZERO; nb],
    );
    let mut count = vec![0u32; nb];
    for y in 0..height {
        for x in 0..width {
            let b = ((y / block).min(by - 1) * bx + (x / block).min(bx - 1)) as usize;
            let Some(p) = pixel((y * width + x) as usize) else {
                continue;
            };
            sum[b] += p.diff;
            var[b] += p.var;
            var2[b] += p.var * p.var / p.dof;
            count[b] += 1;
        }
    }
    let mut dof = vec![DVec3::ZERO; nb];
    for b in 0..nb {
        let n = count[b] as f64;
        dof[b] = var[b] * var[b] / var2[b];
        sum[b] /= n;
        var[b] /= n * n;
    }
    BlockStats {
        block,
        blocks_x: bx,
        blocks_y: by,
        diff: sum,
        var,
        dof,
    }
}

/// Block z-tests of two films of one scene rendered independently (e.g. two
/// estimators): per block and channel, z = (mean_a - mean_b) / sqrt(var_a + var_b).
pub(crate) fn film_block_stats(a: &Film, b: &Film, block: u32) -> BlockStats {
    block_stats(a.width, a.height, block, |i| {
        let (p, q) = (&a.pixels[i], &b.pixels[i]);
        Some(PixelDiff {
            diff: p.beauty.mean - q.beauty.mean,
            var: p.beauty.variance + q.beauty.variance,
            dof: p.beauty.dof.min(q.beauty.dof).max(1.0),
        })
    })
}

impl BlockStats {
    pub fn count(&self) -> usize {
        self.diff.len()
    }

    /// Blocks with a known variance in every channel (the tested ones).
    pub fn tested(&self) -> usize {
        self.var.iter().filter(|v| v.is_finite()).count()
    }

    /// z of block `b`, channel `c`: NaN when the block has no pixel or an
    /// unknown variance, infinite when the variance is zero and the means differ.
    pub fn z(&self, b: usize, c: usize) -> f64 {
        ZTest::new(self.diff[b][c], 0.0, self.var[b][c].max(0.0).sqrt(), 0.0).z
    }

    /// Every block and channel tested at a family-wise rate `alpha` over
    /// `tests` tests in all (at least this image's blocks x 3): the blocks
    /// beyond their thresholds, and the worst block (largest |z| / threshold).
    /// Blocks without a pixel with a known variance are left out.
    pub fn judge(&self, alpha: f64, tests: usize) -> (Vec<BlockTest>, Option<BlockTest>) {
        let mut over = Vec::new();
        let mut worst: Option<BlockTest> = None;
        for b in 0..self.count() {
            for c in 0..3 {
                // a block without a tested pixel has no variance: not a test
                if !self.var[b][c].is_finite() {
                    continue;
                }
                let t = BlockTest {
                    block: b,
                    channel: c,
                    z: self.z(b, c),
                    threshold: t_threshold(alpha, tests, self.dof[b][c]),
                };
                let ratio = |t: &BlockTest| {
                    if t.z.is_nan() {
                        f64::INFINITY
                    } else {
                        t.z.abs() / t.threshold
                    }
                };
                if worst.as_ref().is_none_or(|w| ratio(&t) > ratio(w)) {
                    worst = Some(t);
                }
                if t.over() {
                    over.push(t);
                }
            }
        }
        (over, worst)
    }

    /// The signed z of largest magnitude over the block's channels, per block
    /// (for a z map); NaN blocks stay NaN.
    pub fn block_z(&self) -> Vec<f64> {
        (0..self.count())
            .map(|b| {
                let zs = [self.z(b, 0), self.z(b, 1), self.z(b, 2)];
                if zs.iter().any(|z| z.is_nan()) {
                    return f64::NAN;
                }
                zs.into_iter()
                    .max_by(|a, b| a.abs().total_cmp(&b.abs()))
                    .unwrap_or(0.0)
            })
            .collect()
    }

    /// The top-left pixel of block `b`.
    pub(crate) fn block_origin(&self, b: usize) -> (u32, u32) {
        let (bx, by) = (b as u32 % self.blocks_x, b as u32 / self.blocks_x);
        (bx * self.block, by * self.block)
    }

    /// The block pixel (x, y) falls into.
    pub(crate) fn block_of(&self, x: u32, y: u32) -> usize {
        ((y / self.block).min(self.blocks_y - 1) * self.blocks_x
            + (x / self.block).min(self.blocks_x - 1)) as usize
    }
}

/// A least-squares line y = intercept + slope x with the standard error of
/// the slope from the residuals (n - 2 degrees of freedom).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LineFit {
    pub slope: f64,
    pub(crate) intercept: f64,
    pub(crate) slope_se: f64,
    pub dof: usize,
}

impl LineFit {
    /// Fits the points; `None` for fewer than three points or equal x.
    pub fn fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
        let n = x.len().min(y.len());
        if n < 3 {
            return None;
        }
        let mx = x[..n].iter().sum::<f64>() / n as f64;
        let my = y[..n].iter().sum::<f64>() / n as f64;
        let sxx: f64 = x[..n].iter().map(|v| (v - mx).powi(2)).sum();
        if !(sxx > 0.0) {
            return None;
        }
        let sxy: f64 = (0..n).map(|i| (x[i] - mx) * (y[i] - my)).sum();
        let slope = sxy / sxx;
        let intercept = my - slope * mx;
        let rss: f64 = (0..n)
            .map(|i| (y[i] - intercept - slope * x[i]).powi(2))
            .sum();
        let dof = n - 2;
        Some(LineFit {
            slope,
            intercept,
            slope_se: (rss / dof as f64 / sxx).sqrt(),
            dof,
        })
    }

    /// Half-width of the two-sided confidence interval of the slope at level
    /// 1 - alpha (Student t with n - 2 degrees of freedom).
    pub(crate) fn slope_half_width(&self, alpha: f64) -> f64 {
        t_threshold(alpha, 1, self.dof as f64) * self.slope_se
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pixel whose moments are those of `samples` (the same in R, G, B).
    fn pixel_of(samples: &[f64]) -> crate::film::Pixel {
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let m2 = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
        let mut p = crate::film::Pixel {
            n: samples.len() as u32,
            ..Default::default()
        };
        p.beauty.mean = DVec3::splat(mean);
        p.beauty.m2 = DVec3::splat(m2);
        p
    }

    #[test]
    fn skewness_sees_rare_samples_and_not_contrast() {
        // smooth samples, half the pixels 100 times brighter: a block of a
        // sunlit and a shadowed floor
        let smooth: Vec<_> = (0..256)
            .map(|i| {
                let scale = if i % 2 == 0 { 100.0 } else { 1.0 };
                pixel_of(
                    &(0..64)
                        .map(|j| scale * (0.5 + (j as f64 + 0.5) / 64.0))
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        assert!(
            mean_skewness(&smooth).x < 0.02,
            "{}",
            mean_skewness(&smooth).x
        );
        // the same block with k = 4 rare samples of 1000 in four pixels: the
        // block mean is then about a Poisson count of 4, skewness 1/sqrt(4)
        let mut rare = smooth
            .iter()
            .map(|_| pixel_of(&[0.01; 64]))
            .collect::<Vec<_>>();
        for i in [3, 70, 140, 200] {
            let mut v = vec![0.01; 64];
            v[7] = 1000.0;
            rare[i] = pixel_of(&v);
        }
        let g = mean_skewness(&rare).x;
        assert!((g - 0.5).abs() < 0.05, "{g}");
        // no variance: nothing to judge
        assert_eq!(mean_skewness(&[pixel_of(&[1.0; 8])]).x, 0.0);
    }

    #[test]
    fn thresholds_match_tables() {
        // two-sided 1 %: 2.5758; Šidák over 3 tests at 1e-3 / 2: 3.76 (docs/testing.md)
        assert!((z_threshold(0.01, 1) - 2.575_829).abs() < 1e-5);
        assert!((z_threshold(5e-4, 3) - 3.76).abs() < 5e-3);
        // t_as_z: the t quantile maps to the normal one of the same tail
        let t99 = t_threshold(0.01, 1, 3.0);
        assert!((t_as_z(t99, 3.0) - z_threshold(0.01, 1)).abs() < 1e-6);
        assert!((t_as_z(-t99, 3.0) + z_threshold(0.01, 1)).abs() < 1e-6);
        assert_eq!(t_as_z(2.0, f64::INFINITY), 2.0);
        assert!(t_as_z(50.0, 3.0) > 4.0 && t_as_z(50.0, 3.0) < 50.0);
        // t with 9 dof, two-sided 5 %: 2.2622
        assert!((t_threshold(0.05, 1, 9.0) - 2.262_157).abs() < 1e-5);
        assert!((sidak(0.01, 39) - 2.5767e-4).abs() < 1e-7);
        assert!((z_of_upper_p(0.5)).abs() < 1e-9 && (z_of_upper_p(0.025) - 1.959_964).abs() < 1e-5);
        assert!((chi2_p_value(23.2093, 10) - 0.01).abs() < 1e-5);
    }

    #[test]
    fn line_fit_recovers_a_line_and_its_slope_error() {
        let x: Vec<f64> = (0..11).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 0.5 * v).collect();
        let f = LineFit::fit(&x, &y).unwrap();
        assert!((f.slope + 0.5).abs() < 1e-12 && (f.intercept - 2.0).abs() < 1e-12);
        assert!(f.slope_se < 1e-12);
        // residuals +-1 alternating: rss = 11, sxx = 110, se = sqrt(11/9/110)
        let y2: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let f2 = LineFit::fit(&x, &y2).unwrap();
        let sxy_shift: f64 = (0..11)
            .map(|i| (i as f64 - 5.0) * if i % 2 == 0 { 1.0 } else { -1.0 })
            .sum::<f64>()
            / 110.0;
        assert!((f2.slope - (-0.5 + sxy_shift)).abs() < 1e-12);
        assert!(f2.slope_se > 0.0);
    }

    #[test]
    fn ztest_floor_and_nan() {
        assert_eq!(ZTest::new(1.01, 1.0, 0.01, 0.011).z, 0.0);
        assert!((ZTest::new(1.03, 1.0, 0.01, 0.01).z - 2.0).abs() < 1e-9);
        assert!(!ZTest::new(f64::NAN, 1.0, 0.01, 0.0).passes(5.0));
        assert!(!ZTest::new(1.1, 1.0, 0.0, 0.0).passes(1e9));
    }
}
