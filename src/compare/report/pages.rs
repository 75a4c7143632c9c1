//! The report's two pages, `report.html` and `summary.md`: the setup line,
//! the headline, the conventions, the image figures, the plots and the tables.

use std::fmt::Write as _;

use super::v3;
use crate::compare::analysis::{ErrorRow, FitInfo, Metrics};
use crate::compare::{Comparison, Image};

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

pub(super) fn html(c: &Comparison, plots: &[(&str, String, String)]) -> String {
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

pub(super) fn markdown(c: &Comparison, plots: &[(&str, String, String)]) -> String {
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
