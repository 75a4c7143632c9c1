//! The film: per-pixel sums of the samples, and the estimates made of them.
//!
//! Each pixel is the plain mean of its samples (a box filter over the pixel)
//! with its sum of squared deviations, so every pixel has a standard error:
//! sqrt(variance / n). The [`Accumulator`] keeps exact (reproducible) sums
//! of the samples and of their squares rather than Welford's running mean
//! (Welford 1962): a running f64 mean depends on the order of the samples,
//! exact sums do not, so a render split into sample ranges and merged, or
//! interrupted and resumed, gives the same bits as one render
//! ([why](../docs/guide/render-state.md#why-exact-sums)). [`Film`] holds the
//! estimates in f64, computed once from the sums.
//!
//! With a randomised-QMC sampler the samples of a pixel are not independent,
//! and their spread overstates the error of the mean. The film then keeps
//! exact sums per replicate ([`crate::sampler::REPLICATES`] independent
//! randomisations of the point set), and a pixel's variance of the mean is
//! the spread of its replicate means, with R - 1 degrees of freedom
//! ([theory](../docs/theory/rendering-equation.md#replicates)). The
//! replicates' sums, merged, are the exact sum of all the pixel's samples,
//! so a replicated film keeps no second sum of them: its [`PixelSums`] and
//! [`LayerSums`] hold only the squares.
//!
//! The first-hit AOVs are bounded, and are summed in fixed point
//! ([`FixedSum3`]): as exact and order-free, at a fraction of the cost.

use glam::{DVec3, Vec3A};

use crate::image_io::{Channel, Plane, rgb_channels};
use crate::repro_sum::{FixedSum3, ReproMoments3, ReproSum3};
use crate::sampler::{REPLICATES, replicate_of};

/// One camera path's estimate, split by the number of path vertices between
/// the camera and the emitter (the light decomposition). `emitted + direct +
/// indirect` is the full radiance, exactly, sample by sample.
#[derive(Debug, Clone, Copy, Default)]
pub struct PathSample {
    /// Emitters seen directly (light vertex 1).
    pub emitted: Vec3A,
    /// One bounce (light vertex 2).
    pub direct: Vec3A,
    /// Two and more bounces (light vertex >= 3).
    pub indirect: Vec3A,
    /// Diffuse albedo and shading normal at the first hit (zero on a miss).
    pub albedo: Vec3A,
    pub normal: Vec3A,
    /// Rays traced for this sample (camera, bounce and shadow rays).
    pub rays: u32,
    /// The path was cut at [`crate::integrator::MAX_VERTICES`] (only possible
    /// with max_depth -1).
    pub truncated: bool,
}

impl PathSample {
    #[inline]
    pub fn radiance(&self) -> Vec3A {
        self.emitted + self.direct + self.indirect
    }

    /// Adds light that reached the camera over `light_vertex` path vertices.
    #[inline]
    pub fn add(&mut self, light_vertex: u32, l: Vec3A) {
        match light_vertex {
            0 | 1 => self.emitted += l,
            2 => self.direct += l,
            _ => self.indirect += l,
        }
    }
}

/// A pixel's estimate of an RGB quantity: the mean of its samples, the sum
/// of their squared deviations from it (Welford's M2), and the estimated
/// variance of the mean with its degrees of freedom, in f64.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    pub mean: DVec3,
    pub m2: DVec3,
    /// Estimated variance of the mean (its squared standard error); NaN
    /// when unknown.
    pub variance: DVec3,
    /// Degrees of freedom of `variance`.
    pub dof: f64,
}

impl Moments {
    /// The moments of `n` independent samples from their exact sums: the
    /// variance of the mean is M2 / (n (n - 1)), with n - 1 degrees of
    /// freedom (NaN, unknown, for fewer than two samples, where zero would
    /// claim an exact pixel).
    pub fn of(sums: &ReproMoments3, n: u32) -> Self {
        let m2 = sums.m2(n);
        let variance = if n < 2 {
            DVec3::NAN
        } else {
            m2 / (n as f64 * (n - 1) as f64)
        };
        Self {
            mean: sums.mean(n),
            m2,
            variance,
            dof: n.saturating_sub(1) as f64,
        }
    }

    /// The moments of samples drawn in independent replicates of `counts[r]`
    /// samples with sums `replicates[r]`: the variance of the mean is the
    /// variance of the replicate means over R, with R - 1 degrees of freedom
    /// (unbiased when the replicates hold equal counts, i.e. spp a multiple of
    /// R; NaN while a replicate is empty).
    pub fn of_replicates(
        sums: &ReproMoments3,
        n: u32,
        counts: &[u32; REPLICATES],
        replicates: &ReplicateSums,
    ) -> Self {
        let r = REPLICATES as f64;
        let variance = if counts.contains(&0) {
            DVec3::NAN
        } else {
            let means: [DVec3; REPLICATES] =
                std::array::from_fn(|i| replicates[i].value() / counts[i] as f64);
            let grand = means.iter().sum::<DVec3>() / r;
            means.iter().map(|m| (*m - grand).powf(2.0)).sum::<DVec3>() / (r * (r - 1.0))
        };
        Self {
            variance,
            dof: r - 1.0,
            ..Self::of(sums, n)
        }
    }

    /// Unbiased sample variance of one sample; NaN (unknown) for fewer than
    /// two samples.
    pub fn sample_variance(&self, n: u32) -> DVec3 {
        if n < 2 {
            DVec3::NAN
        } else {
            self.m2 / (n - 1) as f64
        }
    }
}

/// Everything one pixel estimates but the light decomposition
/// ([`PixelLayers`], kept apart so that a film without it does not carry it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pixel {
    pub n: u32,
    pub beauty: Moments,
    pub albedo: DVec3,
    pub normal: DVec3,
}

/// A pixel's light decomposition (`--layers`): the estimates of the light
/// seen directly, after one bounce, and after more.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PixelLayers {
    pub emitted: Moments,
    pub direct: Moments,
    pub indirect: Moments,
}

/// What one pixel accumulates: its sample count and the exact sums of its
/// samples (the film's state; see [`crate::repro_sum`] for why exact).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PixelSums {
    pub n: u32,
    /// The beauty's sums; with replicates `beauty.sum` stays empty and
    /// the replicates' total is the sum.
    pub beauty: ReproMoments3,
    /// First-hit AOVs: plain means of bounded values, so fixed-point sums
    /// without squares.
    pub albedo: FixedSum3,
    pub normal: FixedSum3,
}

/// The light decomposition of a pixel (`--layers`), kept apart from
/// [`PixelSums`] so that a film without layers does not carry them. With
/// replicates the `sum`s stay empty, as the beauty's do.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LayerSums {
    pub emitted: ReproMoments3,
    pub direct: ReproMoments3,
    pub indirect: ReproMoments3,
}

/// Exact sums of one RGB quantity, one per replicate.
pub type ReplicateSums = [ReproSum3; REPLICATES];

/// What one pixel accumulates per replicate of a randomised-QMC sampler:
/// the replicates' sample counts and the sums of their samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PixelReplicates {
    pub n: [u32; REPLICATES],
    pub beauty: ReplicateSums,
}

/// The light decomposition's sums per replicate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LayerReplicates {
    pub emitted: ReplicateSums,
    pub direct: ReplicateSums,
    pub indirect: ReplicateSums,
}

impl PixelSums {
    /// Adds one sample of a film without replicates, and its light
    /// decomposition to `layers` if given.
    #[inline]
    pub(crate) fn add(&mut self, s: &PathSample, layers: Option<&mut LayerSums>) {
        self.n += 1;
        self.beauty.add(s.radiance());
        if let Some(l) = layers {
            l.emitted.add(s.emitted);
            l.direct.add(s.direct);
            l.indirect.add(s.indirect);
        }
        self.add_aovs(s);
    }

    /// Adds one sample of replicate `r`: its sums go to the replicate's,
    /// its squares to the pixel's (and so for the layers, if given).
    #[inline]
    fn add_replicated(
        &mut self,
        s: &PathSample,
        r: usize,
        replicates: &mut PixelReplicates,
        layers: Option<(&mut LayerSums, &mut LayerReplicates)>,
    ) {
        self.n += 1;
        replicates.n[r] += 1;
        replicates.beauty[r].add_f32(s.radiance(), Some(&mut self.beauty.squares));
        if let Some((l, lr)) = layers {
            lr.emitted[r].add_f32(s.emitted, Some(&mut l.emitted.squares));
            lr.direct[r].add_f32(s.direct, Some(&mut l.direct.squares));
            lr.indirect[r].add_f32(s.indirect, Some(&mut l.indirect.squares));
        }
        self.add_aovs(s);
    }

    #[inline]
    fn add_aovs(&mut self, s: &PathSample) {
        self.albedo.add(s.albedo);
        self.normal.add(s.normal);
    }
}

/// The exact sum of all of a pixel's replicates' terms.
fn total(replicates: &ReplicateSums) -> ReproSum3 {
    let mut t = replicates[0];
    for r in &replicates[1..] {
        t.merge(r);
    }
    t
}

/// The path tracer's film: a width x height grid of [`PixelSums`], rows top to
/// bottom. The sums are exact, so any split of the samples into parts
/// accumulated apart and merged ([`Accumulator::merge`]) gives the same bits.
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulator {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<PixelSums>,
    /// One entry per pixel when the light decomposition is kept.
    pub layers: Option<Vec<LayerSums>>,
    /// One entry per pixel when the sampler draws replicates.
    pub replicates: Option<Vec<PixelReplicates>>,
    /// One entry per pixel with both layers and replicates.
    pub layer_replicates: Option<Vec<LayerReplicates>>,
    /// Samples whose path was cut at [`crate::integrator::MAX_VERTICES`].
    pub truncated: u64,
    /// Samples whose radiance is not finite.
    pub nonfinite: u64,
}

/// Fewest and most of the pixels' sample counts ((0, 0) for no pixels).
fn count_range(counts: impl Iterator<Item = u32>) -> (u32, u32) {
    counts
        .fold(None, |r: Option<(u32, u32)>, n| {
            Some(r.map_or((n, n), |(lo, hi)| (lo.min(n), hi.max(n))))
        })
        .unwrap_or((0, 0))
}

/// `n` default values, or an error if their memory cannot be had (a
/// resolution far too large for the machine must not abort the process).
fn grid<T: Clone + Default>(width: u32, height: u32) -> anyhow::Result<Vec<T>> {
    let n = width as usize * height as usize;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        anyhow::anyhow!(
            "cannot allocate the film for resolution {width}x{height} ({:.1} GB at {} bytes per pixel)",
            (n * std::mem::size_of::<T>()) as f64 / 1e9,
            std::mem::size_of::<T>()
        )
    })?;
    v.resize(n, T::default());
    Ok(v)
}

/// The rows of an optional grid (all `None` without it).
fn rows_of<T>(grid: &mut Option<Vec<T>>, width: u32, height: u32) -> Vec<Option<&mut [T]>> {
    match grid {
        Some(g) => g.chunks_mut(width as usize).map(Some).collect(),
        None => (0..height).map(|_| None).collect(),
    }
}

/// One row of an [`Accumulator`], every grid of it, for the worker that
/// renders the row.
pub struct FilmRow<'a> {
    pub pixels: &'a mut [PixelSums],
    layers: Option<&'a mut [LayerSums]>,
    replicates: Option<&'a mut [PixelReplicates]>,
    layer_replicates: Option<&'a mut [LayerReplicates]>,
}

impl FilmRow<'_> {
    /// Asks the cache for every grid's entry of pixel `x` (a no-op past the
    /// row's end). A pass touches each pixel's sums once, a few hundred
    /// bytes from memory, and the render loop calls this a pixel ahead so
    /// that its first samples' adds do not wait for them.
    #[inline]
    pub fn prefetch(&self, x: usize) {
        if x >= self.pixels.len() {
            return;
        }
        prefetch(&self.pixels[x]);
        if let Some(l) = self.layers.as_deref() {
            prefetch(&l[x]);
        }
        if let Some(r) = self.replicates.as_deref() {
            prefetch(&r[x]);
        }
        if let Some(r) = self.layer_replicates.as_deref() {
            prefetch(&r[x]);
        }
    }

    /// Adds sample `sample_index` of pixel `x`.
    #[inline]
    pub fn add(&mut self, x: usize, sample_index: u64, s: &PathSample) {
        let layers = self.layers.as_deref_mut().map(|l| &mut l[x]);
        match self.replicates.as_deref_mut() {
            None => self.pixels[x].add(s, layers),
            Some(reps) => {
                let (r, _) = replicate_of(sample_index);
                let lr = self.layer_replicates.as_deref_mut().map(|l| &mut l[x]);
                self.pixels[x].add_replicated(s, r, &mut reps[x], layers.zip(lr));
            }
        }
    }
}

/// Prefetches the cache lines of `value` into every cache level.
#[inline(always)]
fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = value as *const T as *const i8;
        let size = std::mem::size_of::<T>();
        // the last byte too: `value` need not start on a line
        for offset in (0..size).step_by(64).chain([size.saturating_sub(1)]) {
            // SAFETY: a prefetch is a hint that never faults, and the
            // addresses lie within `value`
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(offset)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

/// Adds `b`'s replicate sums to `a`'s.
fn merge_replicates(a: &mut ReplicateSums, b: &ReplicateSums) {
    for (a, b) in a.iter_mut().zip(b) {
        a.merge(b);
    }
}

impl Accumulator {
    /// An empty film; with `layers`, it keeps the light decomposition too,
    /// with `replicates`, the sums of each replicate.
    pub fn new(width: u32, height: u32, layers: bool, replicates: bool) -> anyhow::Result<Self> {
        Ok(Self {
            width,
            height,
            pixels: grid(width, height)?,
            layers: layers.then(|| grid(width, height)).transpose()?,
            replicates: replicates.then(|| grid(width, height)).transpose()?,
            layer_replicates: (layers && replicates)
                .then(|| grid(width, height))
                .transpose()?,
            truncated: 0,
            nonfinite: 0,
        })
    }

    /// The film's rows, each with every grid.
    pub fn rows_mut(&mut self) -> Vec<FilmRow<'_>> {
        let (w, h) = (self.width, self.height);
        let layers = rows_of(&mut self.layers, w, h);
        let replicates = rows_of(&mut self.replicates, w, h);
        let layer_replicates = rows_of(&mut self.layer_replicates, w, h);
        self.pixels
            .chunks_mut(w as usize)
            .zip(layers)
            .zip(replicates.into_iter().zip(layer_replicates))
            .map(
                |((pixels, layers), (replicates, layer_replicates))| FilmRow {
                    pixels,
                    layers,
                    replicates,
                    layer_replicates,
                },
            )
            .collect()
    }

    /// Adds the samples of `other`, a film of the same size and layers.
    pub fn merge(&mut self, other: &Self) {
        assert_eq!(
            (
                self.width,
                self.height,
                self.layers.is_some(),
                self.replicates.is_some()
            ),
            (
                other.width,
                other.height,
                other.layers.is_some(),
                other.replicates.is_some()
            ),
            "merging films of different layouts"
        );
        for (a, b) in self.pixels.iter_mut().zip(&other.pixels) {
            a.n += b.n;
            a.beauty.merge(&b.beauty);
            a.albedo.merge(&b.albedo);
            a.normal.merge(&b.normal);
        }
        if let (Some(a), Some(b)) = (&mut self.layers, &other.layers) {
            for (a, b) in a.iter_mut().zip(b) {
                a.emitted.merge(&b.emitted);
                a.direct.merge(&b.direct);
                a.indirect.merge(&b.indirect);
            }
        }
        if let (Some(a), Some(b)) = (&mut self.replicates, &other.replicates) {
            for (a, b) in a.iter_mut().zip(b) {
                for (n, m) in a.n.iter_mut().zip(b.n) {
                    *n += m;
                }
                merge_replicates(&mut a.beauty, &b.beauty);
            }
        }
        if let (Some(a), Some(b)) = (&mut self.layer_replicates, &other.layer_replicates) {
            for (a, b) in a.iter_mut().zip(b) {
                merge_replicates(&mut a.emitted, &b.emitted);
                merge_replicates(&mut a.direct, &b.direct);
                merge_replicates(&mut a.indirect, &b.indirect);
            }
        }
        self.truncated += other.truncated;
        self.nonfinite += other.nonfinite;
    }

    /// Fewest and most samples any pixel has (they differ after an interruption).
    pub fn sample_range(&self) -> (u32, u32) {
        count_range(self.pixels.iter().map(|p| p.n))
    }

    /// The per-pixel estimates (means, M2, variances of the mean, AOV
    /// means) in f64.
    pub fn film(&self) -> anyhow::Result<Film> {
        let mut pixels = grid::<Pixel>(self.width, self.height)?;
        let mut layers = match &self.layers {
            Some(_) => grid::<PixelLayers>(self.width, self.height)?,
            None => Vec::new(),
        };
        for (i, (out, p)) in pixels.iter_mut().zip(&self.pixels).enumerate() {
            let n = p.n;
            let mean = |s: &FixedSum3| {
                if n == 0 {
                    DVec3::ZERO
                } else {
                    s.value() / n as f64
                }
            };
            let counts = self.replicates.as_ref().map(|r| &r[i].n);
            let moments = |sums: &ReproMoments3, reps: Option<&ReplicateSums>| match (counts, reps)
            {
                (Some(c), Some(r)) => {
                    // the replicates' total is the sum; the pixel keeps the squares
                    let sums = ReproMoments3 {
                        sum: total(r),
                        squares: sums.squares,
                    };
                    Moments::of_replicates(&sums, n, c, r)
                }
                _ => Moments::of(sums, n),
            };
            *out = Pixel {
                n,
                beauty: moments(&p.beauty, self.replicates.as_ref().map(|r| &r[i].beauty)),
                albedo: mean(&p.albedo),
                normal: mean(&p.normal),
            };
            if let Some(l) = &self.layers {
                let lr = self.layer_replicates.as_ref().map(|r| &r[i]);
                layers[i] = PixelLayers {
                    emitted: moments(&l[i].emitted, lr.map(|r| &r.emitted)),
                    direct: moments(&l[i].direct, lr.map(|r| &r.direct)),
                    indirect: moments(&l[i].indirect, lr.map(|r| &r.indirect)),
                };
            }
        }
        Ok(Film {
            width: self.width,
            height: self.height,
            pixels,
            layers,
        })
    }
}

/// A width x height grid of pixel estimates, rows top to bottom.
#[derive(Debug, Clone)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Pixel>,
    /// One per pixel with the light decomposition, else empty.
    pub layers: Vec<PixelLayers>,
}

impl Film {
    /// Pixel `i`'s light decomposition (zero estimates in a film without
    /// it).
    pub fn layer(&self, i: usize) -> PixelLayers {
        self.layers.get(i).copied().unwrap_or_default()
    }

    /// A plane of the light decomposition (zeros in a film without it).
    pub fn layer_plane(&self, f: impl Fn(&PixelLayers) -> DVec3) -> Plane {
        (0..self.pixels.len())
            .map(|i| f(&self.layer(i)).as_vec3().to_array())
            .collect()
    }

    pub fn plane(&self, f: impl Fn(&Pixel) -> DVec3) -> Plane {
        self.pixels
            .iter()
            .map(|p| f(p).as_vec3().to_array())
            .collect()
    }

    /// The mean image (the estimate of the pixel integrals).
    pub fn beauty(&self) -> Plane {
        self.plane(|p| p.beauty.mean)
    }

    /// Mean of the whole image, per channel, over the pixels that have
    /// samples (after an interruption some may have none).
    pub fn image_mean(&self) -> DVec3 {
        let (sum, n) = self
            .pixels
            .iter()
            .filter(|p| p.n > 0)
            .fold((DVec3::ZERO, 0usize), |(s, n), p| {
                (s + p.beauty.mean, n + 1)
            });
        sum / n.max(1) as f64
    }

    /// The standard error of [`Film::image_mean`], per channel: pixels are
    /// independent estimates, so the variance of their average is the sum
    /// of the variances of their means over the count squared. NaN when a
    /// pixel's variance is unknown (fewer than two samples).
    pub fn image_mean_standard_error(&self) -> DVec3 {
        let (sum, n) = self
            .pixels
            .iter()
            .filter(|p| p.n > 0)
            .fold((DVec3::ZERO, 0usize), |(s, n), p| {
                (s + p.beauty.variance, n + 1)
            });
        DVec3::new(sum.x.sqrt(), sum.y.sqrt(), sum.z.sqrt()) / n.max(1) as f64
    }

    /// Fewest and most samples any pixel has (they differ after an interruption).
    pub fn sample_range(&self) -> (u32, u32) {
        count_range(self.pixels.iter().map(|p| p.n))
    }
}

/// The channels rendeq writes for a path-traced film:
/// - `R G B`: mean radiance (beauty);
/// - `variance.R/G/B`: variance of each pixel's mean (its squared standard error);
/// - `albedo.R/G/B`, `normal.X/Y/Z`: first-hit AOVs (means);
/// - `samples.Y`: samples in the pixel;
/// - with `layers`: `emitted`, `direct`, `indirect` (`.R/G/B`) and their
///   `emitted_variance`, `direct_variance`, `indirect_variance`.
pub fn film_channels(film: &Film, layers: bool) -> Vec<Channel> {
    let mut ch = Vec::new();
    ch.extend(rgb_channels("", &film.beauty(), ["R", "G", "B"]));
    ch.extend(rgb_channels(
        "variance",
        &film.plane(|p| p.beauty.variance),
        ["R", "G", "B"],
    ));
    ch.extend(rgb_channels(
        "albedo",
        &film.plane(|p| p.albedo),
        ["R", "G", "B"],
    ));
    ch.extend(rgb_channels(
        "normal",
        &film.plane(|p| p.normal),
        ["X", "Y", "Z"],
    ));
    ch.push((
        "samples.Y".into(),
        film.pixels.iter().map(|p| p.n as f32).collect(),
    ));
    if layers {
        type Get = fn(&PixelLayers) -> &Moments;
        let parts: [(&str, Get); 3] = [
            ("emitted", |p| &p.emitted),
            ("direct", |p| &p.direct),
            ("indirect", |p| &p.indirect),
        ];
        for (name, get) in parts {
            ch.extend(rgb_channels(
                name,
                &film.layer_plane(|p| get(p).mean),
                ["R", "G", "B"],
            ));
            ch.extend(rgb_channels(
                &format!("{name}_variance"),
                &film.layer_plane(|p| get(p).variance),
                ["R", "G", "B"],
            ));
        }
    }
    ch
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(r: f32) -> PathSample {
        PathSample {
            direct: Vec3A::splat(r),
            albedo: Vec3A::ONE,
            normal: Vec3A::Y,
            ..Default::default()
        }
    }

    /// The range of sample counts a film reports (after an interruption
    /// the pixels differ), on the accumulator and on its film alike.
    #[test]
    fn sample_range_is_the_fewest_and_most_samples_of_any_pixel() {
        let mut a = Accumulator::new(3, 1, false, false).unwrap();
        for (px, n) in a.pixels.iter_mut().zip([3, 5, 4]) {
            for _ in 0..n {
                px.add(&sample(1.0), None);
            }
        }
        assert_eq!(a.sample_range(), (3, 5));
        assert_eq!(a.film().unwrap().sample_range(), (3, 5));
        assert_eq!(
            Accumulator::new(0, 0, false, false).unwrap().sample_range(),
            (0, 0)
        );
    }

    /// The image mean's standard error is sqrt(sum of the pixels' variances
    /// of the mean) / pixel count: two pixels of samples {0, 2} and
    /// {1, 1, 4}: variances of the mean 2/2 = 1 and 3/3 = 1, so sqrt(2) / 2.
    #[test]
    fn image_mean_standard_error_adds_the_pixel_variances() {
        let mut a = Accumulator::new(2, 1, false, false).unwrap();
        for (px, xs) in a
            .pixels
            .iter_mut()
            .zip([&[0.0f32, 2.0][..], &[1.0, 1.0, 4.0]])
        {
            for &x in xs {
                px.add(&sample(x), None);
            }
        }
        let se = a.film().unwrap().image_mean_standard_error();
        assert!(
            (se - DVec3::splat(2f64.sqrt() / 2.0)).abs().max_element() < 1e-12,
            "{se}"
        );
    }

    /// A merge adds the counts of cut and non-finite paths, as one render
    /// of both parts would have counted them.
    #[test]
    fn merge_adds_the_path_counts() {
        let mut a = Accumulator::new(1, 1, false, false).unwrap();
        let mut b = a.clone();
        (a.truncated, a.nonfinite) = (2, 7);
        (b.truncated, b.nonfinite) = (3, 1);
        a.merge(&b);
        assert_eq!((a.truncated, a.nonfinite), (5, 8));
    }

    #[test]
    fn one_sample_has_unknown_variance() {
        let mut a = Accumulator::new(1, 1, true, false).unwrap();
        let l = a.layers.as_mut().map(|l| &mut l[0]);
        a.pixels[0].add(&sample(1.0), l);
        let f = a.film().unwrap();
        let p = &f.pixels[0];
        assert_eq!(
            (p.beauty.mean, f.layer(0).direct.mean),
            (DVec3::ONE, DVec3::ONE)
        );
        assert!(p.beauty.sample_variance(1).is_nan() && p.beauty.variance.is_nan());
        assert!(Moments::of(&ReproMoments3::default(), 0).variance.is_nan());
    }

    /// A replicated pixel's variance of the mean is the spread of its
    /// replicate means over R: samples 1, 2, 3, 4 in the four replicates give
    /// means 1 to 4 around 2.5, squared deviations 5, so 5 / (4 x 3), with 3
    /// degrees of freedom, whatever the samples' own spread (here also 5 / 3,
    /// over n = 4 the same; a fifth sample of 2.5 in replicate 0 changes it).
    /// An empty replicate leaves it unknown.
    #[test]
    fn replicated_variance_is_the_spread_of_replicate_means() {
        let mut a = Accumulator::new(1, 1, false, true).unwrap();
        for (i, x) in [1.0f32, 2.0, 3.0, 4.0].into_iter().enumerate() {
            a.rows_mut()[0].add(0, i as u64, &sample(x));
        }
        let p = a.film().unwrap().pixels[0];
        assert!(
            (p.beauty.variance - DVec3::splat(5.0 / 12.0))
                .abs()
                .max_element()
                < 1e-15
        );
        assert_eq!(p.beauty.dof, 3.0);
        // replicate 0 now holds 1 and 2.5: means 1.75, 2, 3, 4 around 2.6875
        a.rows_mut()[0].add(0, 4, &sample(2.5));
        let p = a.film().unwrap().pixels[0];
        let means = [1.75, 2.0, 3.0, 4.0];
        let want = means.iter().map(|m| (m - 2.6875f64).powi(2)).sum::<f64>() / 12.0;
        assert!(
            (p.beauty.variance.x - want).abs() < 1e-15,
            "{}",
            p.beauty.variance
        );
        let mut b = Accumulator::new(1, 1, false, true).unwrap();
        for i in 0..3 {
            b.rows_mut()[0].add(0, i, &sample(1.0));
        }
        assert!(b.film().unwrap().pixels[0].beauty.variance.is_nan());
    }

    /// The bytes per pixel docs/guide/render-state.md gives for the sums.
    #[test]
    fn sums_take_the_documented_memory() {
        assert_eq!(std::mem::size_of::<PixelSums>(), 248);
        // and the f64 estimates made of them
        assert_eq!(std::mem::size_of::<Pixel>(), 136);
        assert_eq!(std::mem::size_of::<PixelLayers>(), 240);
        assert_eq!(
            std::mem::size_of::<PixelSums>() + std::mem::size_of::<LayerSums>(),
            776
        );
        assert_eq!(std::mem::size_of::<PixelReplicates>(), 368);
        assert_eq!(
            std::mem::size_of::<PixelReplicates>() + std::mem::size_of::<LayerReplicates>(),
            1424
        );
    }

    #[test]
    fn merged_films_equal_one_film() {
        let xs = [0.3f32, 7.0, 1e-3, 2.5, 0.0, 11.0];
        let mut whole = Accumulator::new(1, 1, true, false).unwrap();
        let (mut a, mut b) = (whole.clone(), whole.clone());
        for (i, &x) in xs.iter().enumerate() {
            let part = if i < 2 { &mut a } else { &mut b };
            for f in [&mut whole, part] {
                let l = f.layers.as_mut().map(|l| &mut l[0]);
                f.pixels[0].add(&sample(x), l);
            }
        }
        b.merge(&a);
        assert_eq!(b, whole);
        let p = whole.film().unwrap().pixels[0];
        let mean = xs.iter().map(|&x| x as f64).sum::<f64>() / 6.0;
        assert!((p.beauty.mean.x - mean).abs() < 1e-15);
        assert_eq!(p.normal, DVec3::Y);
    }
}
