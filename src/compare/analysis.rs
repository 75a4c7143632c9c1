//! The numbers of the comparison: errors of the raster images against the
//! path tracer, the ambient fits (global, per object, per material), the share
//! of the light that is indirect, probe pixels and the scanline profile. All of
//! it is plain data ([`Metrics`]) that `metrics.json` stores as is.

use glam::{DVec3, Vec3A};
use serde::Serialize;

use super::ambient::{AmbientFit, fit_ambient};
use super::estimate::ImageEstimate;
use super::pixels::PixelHit;
use crate::color::luminance;
use crate::image_io::Plane;
use crate::metrics::image_error;

/// Rec. 709 luminance of an f64 colour.
pub fn lum(c: DVec3) -> f64 {
    luminance(Vec3A::from(c.as_vec3())) as f64
}

pub(crate) fn to_plane(v: &[DVec3]) -> Plane {
    v.iter().map(|c| c.as_vec3().to_array()).collect()
}

pub(crate) fn from_plane(p: &Plane) -> Vec<DVec3> {
    p.iter()
        .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
        .collect()
}

fn rgb(c: DVec3) -> [f64; 3] {
    c.to_array()
}

/// One least-squares ambient, in the units of `[raster] ambient`.
#[derive(Debug, Clone, Serialize)]
pub struct FitInfo {
    /// I_amb per channel: what `[raster] ambient` must be (an irradiance: the
    /// radiometric raster adds k_amb/pi (x) I_amb).
    pub intensity: [f64; 3],
    /// The same as the uniform incident radiance it stands for, I_amb / pi.
    pub radiance: [f64; 3],
    pub pixels: usize,
    /// RMS of the residual (target - k_amb/pi (x) I_amb) over the region's pixels.
    pub(crate) rms_residual: [f64; 3],
}

impl From<AmbientFit> for FitInfo {
    fn from(f: AmbientFit) -> Self {
        Self {
            intensity: rgb(f.intensity),
            radiance: rgb(f.intensity / std::f64::consts::PI),
            pixels: f.pixels,
            rms_residual: rgb(f.rms_residual),
        }
    }
}

/// An ambient fitted over the pixels of one object or material.
#[derive(Debug, Clone, Serialize)]
pub struct RegionFit {
    pub name: String,
    pub fit: FitInfo,
}

/// RMSE, relative MSE and MAE of one image against a reference (all pixels, RGB).
#[derive(Debug, Clone, Serialize)]
pub struct ErrorRow {
    /// File stem of the image judged.
    pub image: String,
    /// File stem of the reference.
    pub reference: String,
    pub rmse: f64,
    pub rel_mse: f64,
    pub mae: f64,
    pub mean: f64,
    pub reference_mean: f64,
}

pub(crate) fn error_row(image: &str, est: &[DVec3], reference: &str, r: &[DVec3]) -> ErrorRow {
    let e = image_error(&to_plane(est), &to_plane(r)).expect("images of one size");
    ErrorRow {
        image: image.into(),
        reference: reference.into(),
        rmse: e.rmse,
        rel_mse: e.rel_mse,
        mae: e.mae,
        mean: e.mean,
        reference_mean: e.reference_mean,
    }
}

/// How much of the light is indirect, from sums of luminance over pixels.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyShare {
    pub name: String,
    pub pixels: usize,
    /// sum indirect / sum beauty (emitters seen directly included).
    pub(crate) indirect_of_total: f64,
    /// sum indirect / sum (direct + indirect): the reflected light that is indirect.
    pub indirect_of_reflected: f64,
    /// sum target / sum (direct + indirect): the reflected light local lighting
    /// cannot produce (indirect, plus sky light when there is an environment).
    pub(crate) target_of_reflected: f64,
    /// Means of the luminance over the region: target, and the ambient terms.
    pub(crate) mean_target: f64,
    pub(crate) mean_ambient_scene: f64,
    pub(crate) mean_ambient_fitted: f64,
    pub(crate) mean_ambient_region: f64,
}

/// The per-pixel planes the shares and probes are read from.
pub(crate) struct Planes<'a> {
    pub beauty: &'a [DVec3],
    pub direct: &'a [DVec3],
    pub indirect: &'a [DVec3],
    /// What the ambient must fake, with its noise (the probes' error bars).
    pub target: &'a ImageEstimate,
    /// The ambient contributions of three raster images.
    pub ambient_scene: &'a [DVec3],
    pub ambient_fitted: &'a [DVec3],
    pub(crate) ambient_region: &'a [DVec3],
}

impl Planes<'_> {
    pub fn share(&self, name: &str, include: impl Fn(usize) -> bool) -> EnergyShare {
        let mut s = [0.0f64; 7];
        let mut n = 0usize;
        for i in (0..self.beauty.len()).filter(|&i| include(i)) {
            n += 1;
            let v = [
                self.beauty[i],
                self.direct[i] + self.indirect[i],
                self.indirect[i],
                self.target.mean[i],
                self.ambient_scene[i],
                self.ambient_fitted[i],
                self.ambient_region[i],
            ];
            for (acc, c) in s.iter_mut().zip(v) {
                *acc += lum(c);
            }
        }
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        let mean = |a: f64| ratio(a, n as f64);
        EnergyShare {
            name: name.into(),
            pixels: n,
            indirect_of_total: ratio(s[2], s[0]),
            indirect_of_reflected: ratio(s[2], s[1]),
            target_of_reflected: ratio(s[3], s[1]),
            mean_target: mean(s[3]),
            mean_ambient_scene: mean(s[4]),
            mean_ambient_fitted: mean(s[5]),
            mean_ambient_region: mean(s[6]),
        }
    }
}

/// Fits per region: `label(p)` is the region of pixel p.
pub(crate) fn region_fits(
    names: &[String],
    target: &[DVec3],
    k_over_pi: &[DVec3],
    label: impl Fn(usize) -> Option<u32>,
) -> Vec<(u32, RegionFit)> {
    (0..names.len() as u32)
        .filter_map(|r| {
            let f = fit_ambient(target, k_over_pi, |p| label(p) == Some(r));
            (f.pixels > 0).then(|| {
                (
                    r,
                    RegionFit {
                        name: names[r as usize].clone(),
                        fit: f.into(),
                    },
                )
            })
        })
        .collect()
}

/// A probe pixel: what the path tracer says the ambient must be there, and
/// what each ambient gives.
#[derive(Debug, Clone, Serialize)]
pub struct Probe {
    /// `crevice`, `open`, `colour bleeding`, `brightest indirect`.
    pub kind: String,
    /// Why this pixel was picked, in plain words.
    pub rule: String,
    pub x: u32,
    pub y: u32,
    pub object: String,
    /// Fraction of the cosine-weighted hemisphere free within the openness radius.
    pub(crate) openness: f32,
    /// Path-traced target (indirect [+ sky]) radiance and its standard error.
    pub target: [f64; 3],
    pub(crate) target_stderr: [f64; 3],
    pub ambient_scene: [f64; 3],
    pub ambient_fitted: [f64; 3],
    pub(crate) ambient_region: [f64; 3],
    /// lum(target) / lum(fitted global ambient): > 1 where the ambient is too dark.
    pub(crate) target_over_fitted: f64,
}

impl Planes<'_> {
    pub(crate) fn probe(&self, site: &ProbeSite, width: u32, object: String) -> Probe {
        let i = (site.y * width + site.x) as usize;
        let ratio = lum(self.ambient_fitted[i]);
        Probe {
            kind: site.kind.into(),
            rule: site.rule.into(),
            x: site.x,
            y: site.y,
            object,
            openness: site.openness,
            target: rgb(self.target.mean[i]),
            target_stderr: rgb(self.target.variance[i].map(f64::sqrt)),
            ambient_scene: rgb(self.ambient_scene[i]),
            ambient_fitted: rgb(self.ambient_fitted[i]),
            ambient_region: rgb(self.ambient_region[i]),
            target_over_fitted: if ratio > 0.0 {
                lum(self.target.mean[i]) / ratio
            } else {
                0.0
            },
        }
    }

    /// Luminance profiles along image row `row`.
    pub fn scanline(&self, row: u32, width: u32, why: &str) -> Scanline {
        let r = (row * width) as usize..((row + 1) * width) as usize;
        let l = |v: &[DVec3]| v[r.clone()].iter().map(|c| lum(*c)).collect();
        Scanline {
            row,
            why: why.into(),
            target: l(&self.target.mean),
            ambient_scene: l(self.ambient_scene),
            ambient_fitted: l(self.ambient_fitted),
            ambient_region: l(self.ambient_region),
        }
    }
}

/// A chosen probe pixel (see [`super::probes`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ProbeSite {
    pub kind: &'static str,
    pub rule: &'static str,
    pub x: u32,
    pub y: u32,
    pub(crate) openness: f32,
}

/// Luminance along one image row.
#[derive(Debug, Clone, Serialize)]
pub struct Scanline {
    pub row: u32,
    pub why: String,
    pub target: Vec<f64>,
    pub ambient_scene: Vec<f64>,
    pub ambient_fitted: Vec<f64>,
    pub(crate) ambient_region: Vec<f64>,
}

/// The emitters and their punctual stand-ins.
#[derive(Debug, Clone, Serialize)]
pub struct EmitterInfo {
    pub name: String,
    pub radiance: [f64; 3],
    pub area: f64,
    pub centroid: [f64; 3],
    /// `None` for spheres and curved meshes.
    pub normal: Option<[f64; 3]>,
    /// Radiant intensity L A of the centroid light (normal direction).
    pub intensity: [f64; 3],
}

/// Every number of the report.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Samples per pixel of the delta-light (point light, VPL) direct renders.
    pub(crate) delta_light_spp: u32,
    pub max_depth: i32,
    pub seed: u64,
    pub(crate) raster_shading: String,
    pub(crate) raster_model: String,
    pub(crate) raster_supersampling: u32,
    /// PNG exposure of the radiance images, in stops.
    pub exposure: f32,
    pub environment: bool,
    pub emitters: Vec<EmitterInfo>,
    pub vpls: Option<u32>,
    /// `[raster] ambient` of the scene (a_glob).
    pub(crate) scene_ambient: [f64; 3],
    /// Whether any `[[light]]` has an `ambient` term.
    pub(crate) scene_light_ambients: bool,
    pub fitted_ambient: FitInfo,
    pub fitted_by_object: Vec<RegionFit>,
    pub(crate) fitted_by_material: Vec<RegionFit>,
    /// Raster images against the path-traced beauty.
    pub errors: Vec<ErrorRow>,
    /// Direct light of the approximations against the path tracer's.
    pub(crate) direct_errors: Vec<ErrorRow>,
    /// Ambient terms against the target they fake.
    pub(crate) ambient_errors: Vec<ErrorRow>,
    pub energy: EnergyShare,
    pub(crate) energy_by_object: Vec<EnergyShare>,
    pub(crate) energy_by_material: Vec<EnergyShare>,
    pub probes: Vec<Probe>,
    pub(crate) openness_radius: f32,
    pub scanline: Scanline,
    pub seconds: Timings,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Timings {
    pub path_traced: f64,
    pub(crate) delta_light_renders: f64,
    pub raster: f64,
    pub(crate) analysis: f64,
}

/// The object label of every pixel.
pub(crate) fn object_labels(hits: &[Option<PixelHit>]) -> Vec<Option<u32>> {
    hits.iter().map(|h| h.map(|h| h.object)).collect()
}

/// The material label of every pixel.
pub(crate) fn material_labels(hits: &[Option<PixelHit>]) -> Vec<Option<u32>> {
    hits.iter().map(|h| h.map(|h| h.material)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_are_ratios_of_luminance_sums() {
        let one = vec![DVec3::ONE; 4];
        let half = vec![DVec3::splat(0.5); 4];
        let zero = vec![DVec3::ZERO; 4];
        let beauty = vec![DVec3::splat(2.0); 4];
        let p = Planes {
            beauty: &beauty,
            direct: &one,
            indirect: &half,
            target: &ImageEstimate {
                mean: half.clone(),
                variance: zero.clone(),
            },
            ambient_scene: &zero,
            ambient_fitted: &half,
            ambient_region: &one,
        };
        let s = p.share("all", |i| i < 2);
        assert_eq!(s.pixels, 2);
        assert!((s.indirect_of_total - 0.25).abs() < 1e-6);
        assert!((s.indirect_of_reflected - 1.0 / 3.0).abs() < 1e-6);
        assert!((s.mean_ambient_region - 1.0).abs() < 1e-6);
        let fits = region_fits(
            &["a".into(), "b".into(), "empty".into()],
            &half,
            &one,
            |i| Some((i % 2) as u32),
        );
        assert_eq!(fits.len(), 2, "regions without pixels are left out");
        assert!((fits[1].1.fit.intensity[0] - 0.5).abs() < 1e-12);
    }
}
