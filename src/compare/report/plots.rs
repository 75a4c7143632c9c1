//! The report's two SVG plots: the scanline profile and the per-object bars.

use anyhow::Result;
use plotters::style::RGBColor;
use std::path::Path;

use crate::compare::analysis::Metrics;
use crate::plot::{Series, bar_chart_svg, line_plot_svg};

const RED: RGBColor = RGBColor(200, 40, 40);
const BLUE: RGBColor = RGBColor(40, 90, 200);
const GREEN: RGBColor = RGBColor(40, 150, 60);
const GREY: RGBColor = RGBColor(120, 120, 120);

/// The two plots: the scanline profile and the per-object bars.
pub(super) fn plots(m: &Metrics) -> Result<Vec<(&'static str, String, String)>> {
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
