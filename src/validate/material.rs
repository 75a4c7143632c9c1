//! `rendeq material SCENE NAME`: a material's properties.
//!
//! - Directional albedo a(theta_o) for theta_o = 0 ... 89 degrees, by f64
//!   quadrature ([`crate::bsdf::albedo`]).
//! - Reciprocity: the largest |f(a, b) - f(b, a)| over a grid of direction
//!   pairs (9 polar x 12 azimuthal angles each way).
//! - Energy conservation: a(theta_o) <= 1 at every angle (to the quadrature's
//!   accuracy, 1e-3).
//! - The chi-square of its sampler against its pdf at theta_o = 0, 45 and 80
//!   degrees ([`super::chi2`]), combined into one p-value (Šidák: the
//!   smallest of three independent p-values, 1 - (1 - p_min)^3).
//! - Polar plots of its lobe f cos(theta_i) in the plane of incidence.
//!
//! The normalized models must be reciprocal and conserve energy; the
//! lecture's classic models are neither, and the report shows it (their
//! albedo exceeds 1: they gain energy). A check fails, and the command exits
//! 1, when the sampler disagrees with its pdf, or when a model meant to be
//! physical is not reciprocal or gains energy. A diffuse texture is ignored:
//! the report is of the material's constant colours.

use anyhow::{Result, bail};
use glam::Vec3A;
use plotters::style::RGBColor;
use serde::Serialize;

use super::chi2::SphereGrid;
use super::sampling::bsdf_case;
use crate::bsdf::Bsdf;
use crate::bsdf::albedo::directional_albedo;
use crate::plot::{XySeries, xy_plot_svg};
use crate::scene::Scene;

/// The report (the JSON of `--json`).
#[derive(Debug, Clone, Serialize)]
pub struct MaterialReport {
    pub name: String,
    pub model: String,
    /// Whether the model is meant to be reciprocal and energy conserving.
    pub physical: bool,
    /// [theta_deg, r, g, b] for theta_deg = 0 ... 89.
    pub albedo: Vec<[f64; 4]>,
    pub reciprocity_max: f64,
    /// The same, relative to the larger of the two values.
    pub(crate) reciprocity_max_relative: f64,
    pub energy_conserving: bool,
    /// The largest albedo and where.
    pub(crate) albedo_max: f64,
    pub(crate) albedo_max_theta_deg: f64,
    pub chi2_p: f64,
    /// The per-angle chi-square p-values at 0, 45 and 80 degrees.
    pub(crate) chi2_p_per_angle: Vec<[f64; 2]>,
    pub(crate) chi2_alpha: f64,
    pub pass: bool,
}

/// Significance of the sampler's chi-square test.
pub(crate) const CHI2_ALPHA: f64 = 0.01;
const CHI2_ANGLES: [f32; 3] = [0.0, 45.0, 80.0];

fn model_name(b: &Bsdf) -> (String, bool) {
    match b {
        Bsdf::Lambert(_) => ("lambert".into(), true),
        Bsdf::Phong(p) => (p.model.type_name().into(), p.model.is_physical()),
    }
}

fn dir(theta_deg: f64, phi_deg: f64) -> Vec3A {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3A::new(
        (t.sin() * p.cos()) as f32,
        (t.sin() * p.sin()) as f32,
        t.cos() as f32,
    )
}

/// The material named `name` of `scene`.
pub fn find<'s>(scene: &'s Scene, name: &str) -> Result<&'s crate::material::Material> {
    match scene.materials.iter().find(|m| m.name == name) {
        Some(m) => Ok(m),
        None => bail!(
            "{}: no material named \"{name}\" (it has: {})",
            scene.source.display(),
            scene
                .materials
                .iter()
                .map(|m| format!("\"{}\"", m.name))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Computes the report of `bsdf`; `samples` per chi-square angle.
pub fn report(name: &str, bsdf: &Bsdf, samples: usize, seed: u64) -> MaterialReport {
    let (model, physical) = model_name(bsdf);
    let albedo: Vec<[f64; 4]> = (0..90)
        .map(|d| {
            let a = directional_albedo(bsdf, (d as f64).to_radians().cos());
            [d as f64, a[0], a[1], a[2]]
        })
        .collect();
    let (mut rmax, mut rrel) = (0.0f64, 0.0f64);
    let dirs: Vec<Vec3A> = (0..9)
        .flat_map(|i| (0..12).map(move |j| dir(5.0 + 10.0 * i as f64, 30.0 * j as f64)))
        .collect();
    for &a in &dirs {
        for &b in &dirs {
            let (f1, f2) = (bsdf.eval(a, b), bsdf.eval(b, a));
            let d = (f1 - f2).abs().max_element() as f64;
            rmax = rmax.max(d);
            let m = f1.max(f2).max_element() as f64;
            if m > 0.0 {
                rrel = rrel.max(d / m);
            }
        }
    }
    let (amax, amax_theta) = albedo
        .iter()
        .map(|a| (a[1].max(a[2]).max(a[3]), a[0]))
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |m, v| if v.0 > m.0 { v } else { m },
        );
    let energy_conserving = amax <= 1.0 + 1e-3;
    let ps: Vec<[f64; 2]> = CHI2_ANGLES
        .iter()
        .map(|&deg| {
            let t = deg.to_radians();
            let wo = Vec3A::new(t.sin(), 0.0, t.cos());
            let row = bsdf_case(
                &format!("{name} wo {deg}"),
                bsdf,
                wo,
                &SphereGrid::equal_area(),
                8,
                samples,
                seed,
            );
            let p = match row.check.statistic {
                super::check::Statistic::P { p } => p,
                _ => f64::NAN,
            };
            [deg as f64, p]
        })
        .collect();
    let p_min = ps.iter().map(|p| p[1]).fold(1.0, f64::min);
    let chi2_p = 1.0 - (1.0 - p_min).powi(ps.len() as i32);
    let pass = chi2_p > CHI2_ALPHA && (!physical || (energy_conserving && rrel < 1e-4));
    MaterialReport {
        name: name.to_string(),
        model,
        physical,
        albedo,
        reciprocity_max: rmax,
        reciprocity_max_relative: rrel,
        energy_conserving,
        albedo_max: amax,
        albedo_max_theta_deg: amax_theta,
        chi2_p,
        chi2_p_per_angle: ps,
        chi2_alpha: CHI2_ALPHA,
        pass,
    }
}

impl MaterialReport {
    /// The human-readable report.
    pub fn table(&self) -> String {
        let mut s = format!(
            "material \"{}\": {} ({})\n",
            self.name,
            self.model,
            if self.physical {
                "normalized: should be reciprocal and conserve energy"
            } else {
                "classic: neither reciprocal nor energy conserving, by design"
            }
        );
        s += "theta_o  albedo R   albedo G   albedo B\n";
        for a in self.albedo.iter().step_by(10).chain(self.albedo.last()) {
            s += &format!(
                "{:>7}  {:>8.5}   {:>8.5}   {:>8.5}\n",
                a[0], a[1], a[2], a[3]
            );
        }
        s += &format!(
            "energy conserving: {} (largest albedo {:.5} at {} deg{})\n",
            if self.energy_conserving { "yes" } else { "NO" },
            self.albedo_max,
            self.albedo_max_theta_deg,
            if self.energy_conserving {
                ""
            } else {
                ": it reflects more than it receives, it gains energy"
            }
        );
        s += &format!(
            "reciprocity: largest |f(a, b) - f(b, a)| {:.4e} ({:.2e} relative) over 108 x 108 direction pairs\n",
            self.reciprocity_max, self.reciprocity_max_relative
        );
        let per: Vec<String> = self
            .chi2_p_per_angle
            .iter()
            .map(|p| format!("{} deg p {:.3}", p[0], p[1]))
            .collect();
        s += &format!(
            "sampler chi-square: p = {:.4} (Sidak over {}; {}), {} at alpha {}\n",
            self.chi2_p,
            per.len(),
            per.join(", "),
            if self.chi2_p > self.chi2_alpha {
                "pass"
            } else {
                "FAIL"
            },
            self.chi2_alpha
        );
        s += &format!("verdict: {}\n", if self.pass { "pass" } else { "FAIL" });
        s
    }

    /// The albedo against the incidence angle.
    pub fn albedo_svg(&self) -> Result<String> {
        let series: Vec<Vec<(f64, f64)>> = (1..4)
            .map(|c| self.albedo.iter().map(|a| (a[0], a[c])).collect())
            .collect();
        let one: Vec<(f64, f64)> = vec![(0.0, 1.0), (89.0, 1.0)];
        xy_plot_svg(
            &format!("directional albedo of \"{}\"", self.name),
            "theta_o (degrees)",
            "albedo",
            &[
                XySeries {
                    label: "R",
                    points: &series[0],
                    color: RGBColor(200, 40, 40),
                    markers: false,
                },
                XySeries {
                    label: "G",
                    points: &series[1],
                    color: RGBColor(40, 160, 40),
                    markers: false,
                },
                XySeries {
                    label: "B",
                    points: &series[2],
                    color: RGBColor(40, 40, 200),
                    markers: false,
                },
                XySeries {
                    label: "1 (energy conservation)",
                    points: &one,
                    color: RGBColor(0, 0, 0),
                    markers: false,
                },
            ],
        )
    }
}

/// Polar plot of the lobe: f(wo, wi) cos(theta_i) (luminance-free: the
/// largest channel) for wi in the plane of incidence, at several theta_o;
/// the point at angle theta_i from the normal lies at distance f cos.
pub fn lobe_svg(name: &str, bsdf: &Bsdf) -> Result<String> {
    let colors = [
        RGBColor(200, 40, 40),
        RGBColor(40, 160, 40),
        RGBColor(40, 40, 200),
        RGBColor(160, 100, 0),
    ];
    let angles = [0.0f64, 30.0, 60.0, 80.0];
    let curves: Vec<Vec<(f64, f64)>> = angles
        .iter()
        .map(|&deg| {
            let t = deg.to_radians();
            let wo = Vec3A::new(t.sin() as f32, 0.0, t.cos() as f32);
            (0..=360)
                .map(|i| {
                    // theta_i from -90 (the side of wo) to +90 (the mirror side)
                    let ti = (-90.0 + i as f64 * 0.5).to_radians();
                    let wi = Vec3A::new(-ti.sin() as f32, 0.0, ti.cos() as f32);
                    let r = (bsdf.eval(wo, wi).max_element() * wi.z.max(0.0)) as f64;
                    (r * ti.sin(), r * ti.cos())
                })
                .collect()
        })
        .collect();
    let labels: Vec<String> = angles.iter().map(|d| format!("theta_o {d} deg")).collect();
    let series: Vec<XySeries> = (0..angles.len())
        .map(|k| XySeries {
            label: &labels[k],
            points: &curves[k],
            color: colors[k],
            markers: false,
        })
        .collect();
    xy_plot_svg(
        &format!("lobe of \"{name}\": f cos(theta_i) in the plane of incidence (wo on the left)"),
        "mirror side ->",
        "along the normal",
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The numbers of attribute `name` of an SVG element's text.
    fn attr(element: &str, name: &str) -> Option<String> {
        let start = element.find(&format!(" {name}=\""))? + name.len() + 3;
        Some(element[start..].split('"').next()?.to_string())
    }

    /// The legend's box (x0, y0, x1, y1): the one black-framed rectangle.
    fn legend_box(svg: &str) -> (f64, f64, f64, f64) {
        let rect = svg
            .split("<rect")
            .skip(1)
            .find(|r| r.contains("fill=\"none\" stroke=\"#000000\""))
            .expect("a legend box");
        let n = |k: &str| attr(rect, k).unwrap().parse::<f64>().unwrap();
        (n("x"), n("y"), n("x") + n("width"), n("y") + n("height"))
    }

    /// The points of every curve of colour `stroke` (its polylines 2 wide,
    /// but the legend's swatch, 18 pixels across), 8 points per segment.
    fn curve_points(svg: &str, stroke: &str) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for line in svg.split("<polyline").skip(1) {
            let line = line.split('>').next().unwrap();
            if attr(line, "stroke").as_deref() != Some(stroke)
                || attr(line, "stroke-width").as_deref() != Some("2")
            {
                continue;
            }
            let pts: Vec<(f64, f64)> = attr(line, "points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            if pts.len() == 2 && pts[1].0 - pts[0].0 == 18.0 && pts[1].1 == pts[0].1 {
                continue; // the legend's swatch
            }
            for w in pts.windows(2) {
                for k in 0..8 {
                    let t = k as f64 / 8.0;
                    out.push((
                        w[0].0 + t * (w[1].0 - w[0].0),
                        w[0].1 + t * (w[1].1 - w[0].1),
                    ));
                }
            }
        }
        out
    }

    /// A paint whose blue albedo lies in the middle of the plot's height:
    /// the legend goes where no curve is.
    #[test]
    fn albedo_legend_hides_no_curve() {
        let r = report("paint", &Bsdf::lambert(Vec3A::new(0.2, 0.4, 0.6)), 1000, 0);
        let svg = r.albedo_svg().unwrap();
        let (x0, y0, x1, y1) = legend_box(&svg);
        for stroke in ["#C82828", "#28A028", "#2828C8", "#000000"] {
            let pts = curve_points(&svg, stroke);
            assert!(!pts.is_empty(), "no curve of colour {stroke}");
            for (x, y) in pts {
                assert!(
                    !(x0 <= x && x <= x1 && y0 <= y && y <= y1),
                    "the legend ({x0}, {y0}) - ({x1}, {y1}) hides the {stroke} curve at ({x}, {y})"
                );
            }
        }
    }
}
