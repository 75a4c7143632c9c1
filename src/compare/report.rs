//! The files of a comparison: every image as a PNG with an EXR beside it, the
//! layered `path_traced.exr`, two SVG plots, `metrics.json`, `summary.md` and
//! a self-contained `report.html` (no scripts, no external resources; images
//! beside it, plots inline), all written atomically.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use glam::DVec3;
use plotters::style::RGBColor;

use super::analysis::{ErrorRow, FitInfo, Metrics, lum, to_plane};
use super::estimate::ImageEstimate;
use super::{Comparison, Image, ImageKind};
use crate::falsecolor::{robust_range, signed_map_with_bar};
use crate::film::film_channels;
use crate::image_io::{Channel, write_atomically, write_exr, write_png, write_rgb8_png};
use crate::plot::{Series, bar_chart_svg, line_plot_svg};

/// The planes [`images`] turns into the report's images.
pub struct ImageSet<'a> {
    pub metrics: &'a Metrics,
    pub beauty: ImageEstimate,
    pub emitted: ImageEstimate,
    pub direct: ImageEstimate,
    pub indirect: ImageEstimate,
    /// Direct light without the environment (scenes with one).
    pub direct_local: Option<ImageEstimate>,
    pub target: ImageEstimate,
    /// Direct light of the centroid point lights (scenes with emitters).
    pub direct_point: Option<ImageEstimate>,
    pub direct_vpl: Option<ImageEstimate>,
    pub raster_none: Vec<DVec3>,
    pub raster_scene: Vec<DVec3>,
    pub raster_fitted: Vec<DVec3>,
    pub raster_regions: Vec<DVec3>,
    pub raster_direct: Vec<DVec3>,
    /// With VPLs: the full raster image and its direct light.
    pub raster_vpl: Option<(Vec<DVec3>, Vec<DVec3>)>,
    pub k_amb: Vec<DVec3>,
    pub ambient_scene: Vec<DVec3>,
    pub ambient_fitted: Vec<DVec3>,
    pub ambient_region: Vec<DVec3>,
    pub residual: Vec<DVec3>,
    pub shadows_missing: Vec<DVec3>,
    pub hard_shadows: Option<Vec<DVec3>>,
    pub area_vs_point: Option<Vec<DVec3>>,
}

fn v3(c: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", c[0], c[1], c[2])
}

/// The images in report order, with plain-words captions.
pub fn images(s: ImageSet) -> Vec<Image> {
    let m = s.metrics;
    let sky = if m.environment {
        " plus the sky's direct light (the rasterizer has no diffuse sky light)"
    } else {
        ""
    };
    let pt = |stem, title, caption: String, e: ImageEstimate| Image {
        stem,
        title,
        caption,
        kind: ImageKind::Radiance,
        rgb: e.mean,
        variance: Some(e.variance),
        range: 0.0,
        main: false,
    };
    let ras = |stem, title, caption: String, rgb: Vec<DVec3>| Image {
        stem,
        title,
        caption,
        kind: ImageKind::Radiance,
        rgb,
        variance: None,
        range: 0.0,
        main: false,
    };
    let signed = |stem, title, caption: &str, rgb: Vec<DVec3>, range: f64| Image {
        stem,
        title,
        caption: format!(
            "{caption} Luminance in false colour; the scale bar below runs from -{range:.3e} (blue) through 0 (white) to +{range:.3e} (red)."
        ),
        kind: ImageKind::Signed,
        rgb,
        variance: None,
        range,
        main: false,
    };
    let lum_range = |v: &[&[DVec3]]| {
        let l: Vec<f64> = v.iter().flat_map(|p| p.iter().map(|c| lum(*c))).collect();
        robust_range(&l)
    };
    let scene_amb = if m.scene_ambient == [0.0; 3] && !m.scene_light_ambients {
        "The scene sets no ambient term, so this equals the image without ambient.".to_string()
    } else {
        format!(
            "[raster] ambient = {}{}.",
            v3(m.scene_ambient),
            if m.scene_light_ambients {
                ", plus the lights' own ambient terms"
            } else {
                ""
            }
        )
    };
    let stand_in = if m.emitters.is_empty() {
        String::new()
    } else {
        " Area lights are point lights at their centroids (intensity L x A, cosine falloff).".into()
    };
    let mut out = vec![
        pt(
            "path_traced",
            "Path traced",
            format!(
                "The full solution of the rendering equation: every light path, {} samples per pixel.",
                m.spp
            ),
            s.beauty,
        ),
        pt(
            "direct",
            "Direct light",
            "Light that came straight from a light source (or the sky) and bounced once towards the camera, with shadows and soft penumbras.".into(),
            s.direct,
        ),
        pt(
            "indirect",
            "Indirect light",
            "Light that bounced off at least one other surface first: colour bleeding, light in the shadows. This is what the ambient term stands in for.".into(),
            s.indirect,
        ),
        ras(
            "raster_ambient_scene",
            "Raster, scene's ambient",
            format!("The rasterizer (radiometric mode) with the scene's own ambient term. {scene_amb}{stand_in}"),
            s.raster_scene,
        ),
        ras(
            "raster_no_ambient",
            "Raster, no ambient",
            format!("Local lighting alone: whatever no light reaches directly is black, and nothing casts a shadow.{stand_in}"),
            s.raster_none,
        ),
        ras(
            "raster_ambient_fitted",
            "Raster, fitted ambient",
            format!(
                "Local lighting plus the one constant ambient that best explains the path-traced indirect light{sky}: I_amb = {} (least squares over all surface pixels).",
                v3(m.fitted_ambient.intensity)
            ),
            s.raster_fitted,
        ),
    ];
    let r = lum_range(&[&s.residual]);
    out.push(signed(
        "residual",
        "Residual of the fitted ambient",
        &format!("What the path tracer's indirect light{sky} has beyond the fitted ambient. Red: the ambient is too dark there (light bounces in, e.g. colour bleeding); blue: it is too bright (corners and crevices that little light reaches)."),
        s.residual,
        r,
    ));
    let mut maps: Vec<&[DVec3]> = vec![&s.shadows_missing];
    maps.extend(s.hard_shadows.as_deref());
    maps.extend(s.area_vs_point.as_deref());
    let r = lum_range(&maps);
    out.push(signed(
        "shadows_missing",
        "Shadows missing",
        "Path-traced direct light minus the rasterizer's direct light. Blue: the rasterizer lights what is in shadow; red: the path tracer has more direct light (the extent of an area light).",
        s.shadows_missing,
        r,
    ));
    for i in &mut out {
        i.main = true;
    }
    if let Some(d) = s.direct_local {
        out.push(pt(
            "direct_local",
            "Direct light without the sky",
            "The direct light of the scene's lights alone: the path tracer without the environment.".into(),
            d,
        ));
    }
    out.push(pt(
        "ambient_target",
        "What the ambient must fake",
        format!("The path tracer's indirect light{sky}: the light local lighting cannot compute."),
        s.target,
    ));
    out.push(pt(
        "emitted",
        "Emitted light",
        "Light sources (and the sky) seen directly by the camera.".into(),
        s.emitted,
    ));
    out.push(ras(
        "raster_direct",
        "Raster, direct light only",
        "The rasterizer's direct light (no emission, no ambient, no sky): what its local lighting computes.".into(),
        s.raster_direct,
    ));
    if let Some(d) = s.direct_point {
        out.push(pt(
            "direct_point_light",
            "Path traced, point light",
            format!("The path tracer's direct light with each area light replaced by the rasterizer's point light: hard shadows, no penumbra ({} samples per pixel).", m.delta_light_spp),
            d,
        ));
    }
    if let Some(d) = s.hard_shadows {
        out.push(signed(
            "hard_shadows",
            "Only the shadows",
            "Point-light direct light with shadows minus the rasterizer's (the same point light without): exactly the shadows local lighting leaves out.",
            d,
            r,
        ));
    }
    if let Some(d) = s.area_vs_point {
        out.push(signed(
            "area_vs_point",
            "Area light vs point light",
            "The area light's direct light minus its point stand-in's, both with shadows: soft penumbras and the light's extent, which a point light cannot have.",
            d,
            r,
        ));
    }
    if let Some(d) = s.direct_vpl {
        out.push(pt(
            "direct_vpl",
            "Path traced, VPLs",
            format!(
                "The path tracer's direct light with each area light replaced by {} virtual point lights: many hard shadows approach the penumbra.",
                m.vpls.unwrap_or(0)
            ),
            d,
        ));
    }
    if let Some((full, direct)) = s.raster_vpl {
        let n = m.vpls.unwrap_or(0);
        out.push(ras(
            "raster_vpl",
            "Raster, VPLs",
            format!("Local lighting with {n} virtual point lights per area light, no ambient: smoother light, still no shadows."),
            full,
        ));
        out.push(ras(
            "raster_vpl_direct",
            "Raster, VPLs, direct only",
            format!("The rasterizer's direct light from {n} virtual point lights per area light."),
            direct,
        ));
    }
    out.push(ras(
        "raster_ambient_regions",
        "Raster, ambient per object",
        "Local lighting plus one fitted ambient per object: better than one constant, but still flat within each object.".into(),
        s.raster_regions,
    ));
    out.push(ras(
        "ambient_fitted",
        "Fitted ambient term",
        "The fitted ambient term alone, k_amb/pi x I_amb: the constant light it adds everywhere."
            .into(),
        s.ambient_fitted,
    ));
    out.push(ras(
        "ambient_regions",
        "Ambient per object",
        "The per-object ambient terms alone.".into(),
        s.ambient_region,
    ));
    out.push(ras(
        "ambient_scene",
        "Scene's ambient term",
        "The scene's own ambient term alone.".into(),
        s.ambient_scene,
    ));
    out.push(Image {
        stem: "k_amb",
        title: "Ambient reflectance",
        caption: "k_amb, the reflectance the ambient term multiplies (shown as is, not exposed)."
            .into(),
        kind: ImageKind::Reflectance,
        rgb: s.k_amb,
        variance: None,
        range: 0.0,
        main: false,
    });
    out
}

fn rgb_channels(prefix: &str, v: &[DVec3]) -> [Channel; 3] {
    ["R", "G", "B"].map(|c| {
        let k = match c {
            "R" => 0,
            "G" => 1,
            _ => 2,
        };
        (
            format!("{prefix}{c}"),
            v.iter().map(|p| p[k] as f32).collect(),
        )
    })
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomically(path, |tmp| Ok(std::fs::write(tmp, text)?))
}

fn write_image(dir: &Path, c: &Comparison, img: &Image) -> Result<[PathBuf; 2]> {
    let (w, h) = (c.metrics.width, c.metrics.height);
    let png = dir.join(format!("{}.png", img.stem));
    let exr = dir.join(format!("{}.exr", img.stem));
    let mut channels: Vec<Channel> = if img.stem == "path_traced" {
        film_channels(&c.film, true)
    } else {
        let mut ch: Vec<Channel> = rgb_channels("", &img.rgb).into();
        if let Some(v) = &img.variance {
            ch.extend(rgb_channels("variance.", v));
        }
        ch
    };
    match img.kind {
        ImageKind::Radiance => write_png(&png, w, h, &to_plane(&img.rgb), c.metrics.exposure)?,
        ImageKind::Reflectance => write_png(&png, w, h, &to_plane(&img.rgb), 0.0)?,
        ImageKind::Signed => {
            let l: Vec<f64> = img.rgb.iter().map(|p| lum(*p)).collect();
            channels.push(("Y".into(), l.iter().map(|v| *v as f32).collect()));
            let (bw, bh, bytes) = signed_map_with_bar(&l, w, img.range);
            write_rgb8_png(&png, bw, bh, &bytes)?;
        }
    }
    write_exr(&exr, w, h, channels)?;
    Ok([png, exr])
}

const RED: RGBColor = RGBColor(200, 40, 40);
const BLUE: RGBColor = RGBColor(40, 90, 200);
const GREEN: RGBColor = RGBColor(40, 150, 60);
const GREY: RGBColor = RGBColor(120, 120, 120);

/// The two plots: the scanline profile and the per-object bars.
fn plots(m: &Metrics) -> Result<Vec<(&'static str, String, String)>> {
    let s = &m.scanline;
    let mut series = vec![
        Series {
            label: "path-traced target (indirect)",
            values: &s.target,
            color: RED,
        },
        Series {
            label: "fitted ambient",
            values: &s.ambient_fitted,
            color: BLUE,
        },
        Series {
            label: "ambient per object",
            values: &s.ambient_region,
            color: GREEN,
        },
    ];
    if s.ambient_scene.iter().any(|v| *v != 0.0) {
        series.push(Series {
            label: "scene's ambient",
            values: &s.ambient_scene,
            color: GREY,
        });
    }
    let line = line_plot_svg(
        &format!("Row {}: indirect light vs ambient", s.row),
        "pixel column",
        "luminance (radiance)",
        &series,
    )?;
    let objs = &m.energy_by_object;
    let names: Vec<String> = objs.iter().map(|o| bar_label(&o.name)).collect();
    let t: Vec<f64> = objs.iter().map(|o| o.mean_target).collect();
    let f: Vec<f64> = objs.iter().map(|o| o.mean_ambient_fitted).collect();
    let r: Vec<f64> = objs.iter().map(|o| o.mean_ambient_region).collect();
    let bars = bar_chart_svg(
        "Mean indirect light and ambient per object",
        "mean luminance (radiance)",
        &names,
        &[
            Series {
                label: "path-traced target",
                values: &t,
                color: RED,
            },
            Series {
                label: "fitted ambient",
                values: &f,
                color: BLUE,
            },
            Series {
                label: "ambient per object",
                values: &r,
                color: GREEN,
            },
        ],
    )?;
    Ok(vec![
        (
            "scanline",
            format!(
                "Luminance along {} (row {}): the path tracer's indirect light against the ambient terms. A constant ambient follows only the reflectance; the indirect light falls into corners and rises near bright, coloured surfaces.",
                s.why, s.row
            ),
            line,
        ),
        (
            "objects",
            "Mean luminance per object of the indirect light and of the fitted ambients.".into(),
            bars,
        ),
    ])
}

/// A short bar label: a shape's own name as it is; an unnamed shape's label
/// `shape #3 (obj "cornell/floor.obj")`, with an optional `:object` suffix,
/// as `#3 floor` (`#3 floor:object`).
fn bar_label(name: &str) -> String {
    let short = name.strip_prefix("shape #").and_then(|rest| {
        let (n, rest) = rest.split_once(" (")?;
        let (kind, object) = rest.rsplit_once(')')?;
        let kind = match kind.strip_prefix("obj \"") {
            Some(file) => Path::new(file.trim_end_matches('"'))
                .file_stem()?
                .to_str()?,
            None => kind,
        };
        Some(format!("#{n} {kind}{object}"))
    });
    short.unwrap_or_else(|| name.to_string())
}

/// Writes every file of `c` into `dir` (created if needed); returns their paths.
pub fn write(dir: &Path, c: &Comparison) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow!("cannot create {}: {e}", dir.display()))?;
    let mut files = Vec::new();
    for img in &c.images {
        files.extend(write_image(dir, c, img)?);
    }
    let plots = plots(&c.metrics)?;
    for (stem, _, svg) in &plots {
        let p = dir.join(format!("{stem}.svg"));
        write_text(&p, svg)?;
        files.push(p);
    }
    let json = serde_json::to_string_pretty(&c.metrics)?;
    for (name, text) in [
        ("metrics.json", json),
        ("summary.md", markdown(c, &plots)),
        ("report.html", html(c, &plots)),
    ] {
        let p = dir.join(name);
        write_text(&p, &text)?;
        files.push(p);
    }
    Ok(files)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn e3(x: f64) -> String {
    format!("{x:.3e}")
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// A table as rows of cells; the first row is the header.
struct Table(Vec<Vec<String>>);

impl Table {
    fn html(&self) -> String {
        let mut s = String::from("<table>\n");
        for (i, row) in self.0.iter().enumerate() {
            let tag = if i == 0 { "th" } else { "td" };
            s.push_str("<tr>");
            for c in row {
                let _ = write!(s, "<{tag}>{}</{tag}>", esc(c));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</table>\n");
        s
    }

    fn markdown(&self) -> String {
        let mut s = String::new();
        for (i, row) in self.0.iter().enumerate() {
            let _ = writeln!(s, "| {} |", row.join(" | "));
            if i == 0 {
                let _ = writeln!(s, "|{}", " --- |".repeat(row.len()));
            }
        }
        s
    }
}

fn error_table(rows: &[ErrorRow]) -> Table {
    let mut t = vec![
        [
            "image",
            "against",
            "RMSE",
            "relative MSE",
            "MAE",
            "mean",
            "reference mean",
        ]
        .map(String::from)
        .to_vec(),
    ];
    for r in rows {
        t.push(vec![
            r.image.clone(),
            r.reference.clone(),
            e3(r.rmse),
            e3(r.rel_mse),
            e3(r.mae),
            format!("{:.5}", r.mean),
            format!("{:.5}", r.reference_mean),
        ]);
    }
    Table(t)
}

fn fit_row(name: &str, f: &FitInfo) -> Vec<String> {
    vec![
        name.to_string(),
        f.pixels.to_string(),
        v3(f.intensity),
        v3(f.radiance),
        v3(f.rms_residual),
    ]
}

/// The report's tables, with their headings.
fn tables(m: &Metrics) -> Vec<(&'static str, String, Table)> {
    let mut fits = vec![
        [
            "region",
            "pixels",
            "I_amb ([raster] ambient)",
            "as radiance I_amb/pi",
            "RMS residual",
        ]
        .map(String::from)
        .to_vec(),
        fit_row("whole image", &m.fitted_ambient),
    ];
    for r in &m.fitted_by_object {
        fits.push(fit_row(&format!("object {}", r.name), &r.fit));
    }
    for r in &m.fitted_by_material {
        fits.push(fit_row(&format!("material {}", r.name), &r.fit));
    }
    let mut energy = vec![
        [
            "region",
            "pixels",
            "indirect / all light",
            "indirect / reflected light",
            "target / reflected light",
            "mean target",
            "mean fitted ambient",
            "mean ambient per object",
        ]
        .map(String::from)
        .to_vec(),
    ];
    let rows = std::iter::once(&m.energy)
        .chain(&m.energy_by_object)
        .chain(&m.energy_by_material);
    for (k, e) in rows.enumerate() {
        let kind = if k == 0 {
            ""
        } else if k <= m.energy_by_object.len() {
            "object "
        } else {
            "material "
        };
        energy.push(vec![
            format!("{kind}{}", e.name),
            e.pixels.to_string(),
            pct(e.indirect_of_total),
            pct(e.indirect_of_reflected),
            pct(e.target_of_reflected),
            e3(e.mean_target),
            e3(e.mean_ambient_fitted),
            e3(e.mean_ambient_region),
        ]);
    }
    let mut probes = vec![
        [
            "probe",
            "pixel (x, y)",
            "object",
            "openness",
            "path-traced target ± standard error",
            "fitted ambient",
            "ambient per object",
            "scene's ambient",
            "target / fitted",
        ]
        .map(String::from)
        .to_vec(),
    ];
    for p in &m.probes {
        probes.push(vec![
            p.kind.clone(),
            format!("({}, {})", p.x, p.y),
            p.object.clone(),
            format!("{:.3}", p.openness),
            format!("{} ± {}", v3(p.target), v3(p.target_stderr)),
            v3(p.ambient_fitted),
            v3(p.ambient_region),
            v3(p.ambient_scene),
            format!("{:.3}", p.target_over_fitted),
        ]);
    }
    let probe_rules = m
        .probes
        .iter()
        .map(|p| format!("{}: {}.", p.kind, p.rule))
        .collect::<Vec<_>>()
        .join(" ");
    vec![
        (
            "Raster images against the path tracer",
            "Every raster image against the path-traced beauty, over all pixels and channels. Relative MSE is (x - r)^2 / (r^2 + 0.01), averaged.".into(),
            error_table(&m.errors),
        ),
        (
            "Direct light: what the point lights and the missing shadows change",
            "direct_local is the path tracer's direct light of the scene's lights (without sky); direct_point_light replaces each area light by its point stand-in, with shadows; raster_direct is the same point light without shadows.".into(),
            error_table(&m.direct_errors),
        ),
        (
            "Ambient terms against what they fake",
            "Each ambient term alone against the path-traced target (indirect light, plus the sky's direct light when there is one).".into(),
            error_table(&m.ambient_errors),
        ),
        (
            "Fitted ambient",
            "The least-squares I_amb = sum k(p) t(p) / sum k(p)^2 per channel, with k = k_amb/pi and t the target, over the region's pixels (labels from a ray through each pixel centre).".into(),
            Table(fits),
        ),
        (
            "How much of the light is indirect",
            "Sums of luminance over the region's pixels. Reflected light = direct + indirect (no emitters seen directly).".into(),
            Table(energy),
        ),
        (
            "Probe pixels",
            format!(
                "Chosen automatically among pixels away from object edges. {probe_rules} Openness: the fraction of the cosine-weighted hemisphere with no geometry within {:.4} scene units (10 % of the scene's diagonal).",
                m.openness_radius
            ),
            Table(probes),
        ),
    ]
}

fn setup_line(m: &Metrics) -> String {
    format!(
        "Scene {}, {}x{} pixels, {} samples per pixel (max_depth {}, seed {}); raster: {} shading, {} model, {}x{} supersampling, radiometric mode; radiance PNGs at exposure {:+.1} stops; emitters: {}{}.",
        m.scene,
        m.width,
        m.height,
        m.spp,
        m.max_depth,
        m.seed,
        m.raster_shading,
        m.raster_model,
        m.raster_supersampling,
        m.raster_supersampling,
        m.exposure,
        m.emitters.len(),
        m.vpls
            .map(|n| format!(", {n} virtual point lights each"))
            .unwrap_or_default()
    )
}

fn headline(m: &Metrics) -> String {
    let find = |stem: &str| m.errors.iter().find(|e| e.image == stem);
    let (none, fit) = (find("raster_no_ambient"), find("raster_ambient_fitted"));
    let mut s = format!(
        "{} of the reflected light (luminance) is indirect. ",
        pct(m.energy.indirect_of_reflected)
    );
    if let (Some(a), Some(b)) = (none, fit) {
        let _ = write!(
            s,
            "Against the path tracer, the raster has RMSE {} without ambient and {} with the best constant ambient I_amb = {}.",
            e3(a.rmse),
            e3(b.rmse),
            v3(m.fitted_ambient.intensity)
        );
    }
    s
}

const CONVENTIONS: &str = "Conventions: the rasterizer runs in its radiometric mode, in which its direct term for a punctual light equals the path tracer's direct light without shadows (diffuse k_d/pi I cos d, the material's normalized specular lobe times n.l, no clamp). The ambient term adds k_amb/pi x I_amb, i.e. I_amb is the irradiance of uniform surroundings. Area lights become point lights at their centroids with intensity L x A and a cosine falloff about the emitter's normal (the lecture: they are \"assumed to be point-shaped\", \"als punktförmig angenommen\"). The ambient target is the path tracer's indirect light, plus, under an environment, the sky's direct light, which local lighting cannot compute either.";

fn html(c: &Comparison, plots: &[(&str, String, String)]) -> String {
    let m = &c.metrics;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>rendeq compare: {title}</title>
<style>
body {{ font-family: sans-serif; max-width: 1400px; margin: 1em auto; padding: 0 1em; color: #222; }}
.grid {{ display: grid; grid-template-columns: repeat(auto-fill, minmax(300px, 1fr)); gap: 1em; }}
figure {{ margin: 0; }}
figure img {{ width: 100%; image-rendering: pixelated; border: 1px solid #ccc; }}
figcaption {{ font-size: 0.9em; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }}
th {{ background: #eee; }}
td:first-child {{ text-align: left; }}
</style>
</head>
<body>
<h1>What the ambient term fakes: {title}</h1>
<p>{setup}</p>
<p><strong>{headline}</strong></p>
<p>{conventions}</p>
"#,
        title = esc(&m.scene),
        setup = esc(&setup_line(m)),
        headline = esc(&headline(m)),
        conventions = esc(CONVENTIONS),
    );
    let figure = |s: &mut String, img: &Image| {
        let _ = writeln!(
            s,
            "<figure><img src=\"{stem}.png\" alt=\"{title}\"><figcaption><strong>{title}.</strong> {cap} <a href=\"{stem}.exr\">EXR</a></figcaption></figure>",
            stem = img.stem,
            title = esc(img.title),
            cap = esc(&img.caption)
        );
    };
    s.push_str("<h2>The image grid</h2>\n<div class=\"grid\">\n");
    for img in c.images.iter().filter(|i| i.main) {
        figure(&mut s, img);
    }
    s.push_str(
        "</div>\n<h2>Area lights, the sky and the ambient, one by one</h2>\n<div class=\"grid\">\n",
    );
    for img in c.images.iter().filter(|i| !i.main) {
        figure(&mut s, img);
    }
    s.push_str("</div>\n<p>The layered EXR of the path tracer (beauty, variance, albedo, normal, emitted, direct, indirect and their variances): <a href=\"path_traced.exr\">path_traced.exr</a>. All numbers: <a href=\"metrics.json\">metrics.json</a>; the same in markdown: <a href=\"summary.md\">summary.md</a>.</p>\n<h2>Plots</h2>\n");
    for (_, caption, svg) in plots {
        let _ = writeln!(
            s,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            esc(caption)
        );
    }
    for (heading, text, table) in tables(m) {
        let _ = write!(
            s,
            "<h2>{}</h2>\n<p>{}</p>\n{}",
            esc(heading),
            esc(&text),
            table.html()
        );
    }
    s.push_str("</body>\n</html>\n");
    s
}

fn markdown(c: &Comparison, plots: &[(&str, String, String)]) -> String {
    let m = &c.metrics;
    let mut s = format!(
        "# What the ambient term fakes: {}\n\n{}\n\n**{}**\n\n{}\n\n## The image grid\n\n",
        m.scene,
        setup_line(m),
        headline(m),
        CONVENTIONS
    );
    let figure = |s: &mut String, img: &Image| {
        let _ = write!(
            s,
            "![{t}]({stem}.png)\n\n**{t}.** {cap} ([EXR]({stem}.exr))\n\n",
            t = img.title,
            stem = img.stem,
            cap = img.caption
        );
    };
    for img in c.images.iter().filter(|i| i.main) {
        figure(&mut s, img);
    }
    s.push_str("## Area lights, the sky and the ambient, one by one\n\n");
    for img in c.images.iter().filter(|i| !i.main) {
        figure(&mut s, img);
    }
    s.push_str("## Plots\n\n");
    for (stem, caption, _) in plots {
        let _ = write!(s, "![{stem}]({stem}.svg)\n\n{caption}\n\n");
    }
    for (heading, text, table) in tables(m) {
        let _ = write!(s, "## {heading}\n\n{text}\n\n{}\n", table.markdown());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::bar_label;

    #[test]
    fn bar_labels_shorten_unnamed_shapes_and_keep_given_names() {
        assert_eq!(bar_label("shape #7 (sphere)"), "#7 sphere");
        assert_eq!(
            bar_label("shape #3 (obj \"cornell/floor.obj\")"),
            "#3 floor"
        );
        assert_eq!(bar_label("shape #2 (obj \"m.obj\"):lid"), "#2 m:lid");
        assert_eq!(bar_label("short block"), "short block");
    }
}
