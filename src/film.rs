//! The film: per-pixel running statistics of the samples, in f64.
//!
//! Each pixel is the plain mean of its samples (a box filter over the pixel),
//! and carries Welford's running variance (Welford 1962; Knuth TAOCP vol. 2,
//! 4.2.2), so every pixel has a standard error: sqrt(variance / n).

use glam::{DVec3, Vec3A};

use crate::image_io::{Channel, Plane, rgb_channels};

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

/// Running mean and sum of squared deviations of an RGB quantity.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Welford {
    pub mean: DVec3,
    pub m2: DVec3,
}

impl Welford {
    /// Adds the `n`-th sample, given `inv_n = 1/n` (n counts this one; the
    /// caller computes the reciprocal once for all of a pixel's accumulators).
    #[inline]
    pub fn push(&mut self, inv_n: f64, x: Vec3A) {
        let x = DVec3::new(x.x as f64, x.y as f64, x.z as f64);
        let delta = x - self.mean;
        self.mean += delta * inv_n;
        self.m2 += delta * (x - self.mean);
    }

    /// Unbiased sample variance of one sample; NaN (unknown) for fewer than
    /// two samples, where zero would claim an exact pixel.
    pub fn sample_variance(&self, n: u32) -> DVec3 {
        if n < 2 {
            DVec3::NAN
        } else {
            self.m2 / (n - 1) as f64
        }
    }

    /// Estimated variance of the mean: sample variance / n (NaN for n < 2).
    pub fn variance_of_mean(&self, n: u32) -> DVec3 {
        self.sample_variance(n) / n as f64
    }
}

/// Everything one pixel accumulates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pixel {
    pub n: u32,
    pub beauty: Welford,
    pub emitted: Welford,
    pub direct: Welford,
    pub indirect: Welford,
    pub albedo: DVec3,
    pub normal: DVec3,
}

impl Pixel {
    /// Adds one sample; the light decomposition only if `layers` is set.
    #[inline]
    pub fn add(&mut self, s: &PathSample, layers: bool) {
        self.n += 1;
        let k = 1.0 / self.n as f64;
        self.beauty.push(k, s.radiance());
        if layers {
            self.emitted.push(k, s.emitted);
            self.direct.push(k, s.direct);
            self.indirect.push(k, s.indirect);
        }
        // AOVs are plain means
        self.albedo +=
            (DVec3::new(s.albedo.x as f64, s.albedo.y as f64, s.albedo.z as f64) - self.albedo) * k;
        self.normal +=
            (DVec3::new(s.normal.x as f64, s.normal.y as f64, s.normal.z as f64) - self.normal) * k;
    }
}

/// A width x height grid of pixels, rows top to bottom.
#[derive(Debug, Clone)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Pixel>,
}

impl Film {
    /// An empty film, or an error if its memory cannot be had (a resolution
    /// far too large for the machine must not abort the process).
    pub fn new(width: u32, height: u32) -> anyhow::Result<Self> {
        let n = width as usize * height as usize;
        let mut pixels = Vec::new();
        pixels.try_reserve_exact(n).map_err(|_| {
            anyhow::anyhow!(
                "cannot allocate the film for resolution {width}x{height} ({:.1} GB at {} bytes per pixel)",
                (n * std::mem::size_of::<Pixel>()) as f64 / 1e9,
                std::mem::size_of::<Pixel>()
            )
        })?;
        pixels.resize(n, Pixel::default());
        Ok(Self {
            width,
            height,
            pixels,
        })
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

    /// Fewest and most samples any pixel has (they differ after an interruption).
    pub fn sample_range(&self) -> (u32, u32) {
        let min = self.pixels.iter().map(|p| p.n).min().unwrap_or(0);
        let max = self.pixels.iter().map(|p| p.n).max().unwrap_or(0);
        (min, max)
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
        &film.plane(|p| p.beauty.variance_of_mean(p.n)),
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
        type Get = fn(&Pixel) -> &Welford;
        let parts: [(&str, Get); 3] = [
            ("emitted", |p| &p.emitted),
            ("direct", |p| &p.direct),
            ("indirect", |p| &p.indirect),
        ];
        for (name, get) in parts {
            ch.extend(rgb_channels(
                name,
                &film.plane(|p| get(p).mean),
                ["R", "G", "B"],
            ));
            ch.extend(rgb_channels(
                &format!("{name}_variance"),
                &film.plane(|p| get(p).variance_of_mean(p.n)),
                ["R", "G", "B"],
            ));
        }
    }
    ch
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn welford_matches_two_pass_statistics() {
        let xs = [1.0f32, 4.0, 2.5, 8.0, -3.0];
        let mut w = Welford::default();
        for (i, &x) in xs.iter().enumerate() {
            w.push(1.0 / (i + 1) as f64, Vec3A::splat(x));
        }
        let mean = xs.iter().map(|&x| x as f64).sum::<f64>() / 5.0;
        let var = xs.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / 4.0;
        assert!((w.mean.x - mean).abs() < 1e-12);
        assert!((w.sample_variance(5).y - var).abs() < 1e-12);
        assert!((w.variance_of_mean(5).z - var / 5.0).abs() < 1e-12);
    }

    #[test]
    fn one_sample_has_unknown_variance() {
        let mut w = Welford::default();
        w.push(1.0, Vec3A::ONE);
        assert!(w.sample_variance(1).is_nan() && w.variance_of_mean(1).is_nan());
        assert!(w.variance_of_mean(0).is_nan());
    }
}
