//! SVG plots for the reports (`compare`, `validate`, `converge`): plotters'
//! SVG backend, so a figure is text and needs no font files.

use anyhow::{Result, anyhow};
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One line of a plot.
pub(crate) struct Series<'a> {
    pub label: &'a str,
    pub values: &'a [f64],
    pub color: RGBColor,
}

type Chart<'a, 'b, X, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>;
type Area<'b> = DrawingArea<SVGBackend<'b>, plotters::coord::Shift>;

/// The legend's label font (plotters' default).
const LEGEND_FONT: (&str, u32) = ("sans-serif", 12);
/// Pixels between the chart and its legend, and inside the legend's box.
const LEGEND_GAP: i32 = 10;
/// A legend's rows, and the width of a swatch with the space after it.
const LEGEND_ROW: i32 = 18;
const SWATCH: i32 = 26;

/// How a series shows in the legend: a short line, or a bar's colour.
#[derive(Clone, Copy)]
enum Swatch {
    Line,
    Bar,
}

/// Draws a figure: `chart` draws into an area of `size`, which returns the
/// top of its plotting area, and the legend of `entries` goes in a column
/// to its right, level with that top, so that it covers no curve or bar
/// wherever the data lie.
fn figure(
    size: (u32, u32),
    entries: &[(&str, RGBColor)],
    swatch: Swatch,
    chart: impl FnOnce(&Area) -> Result<i32>,
) -> Result<String> {
    let font = LEGEND_FONT.into_font();
    let text = entries
        .iter()
        .map(|(l, _)| font.box_size(l).map_or(0, |(w, _)| w as i32))
        .max()
        .unwrap_or(0);
    let legend = LEGEND_GAP * 3 + SWATCH + text;
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (size.0 + legend as u32, size.1)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let (plot, side) = root.split_horizontally(size.0);
        let top = chart(&plot)?;
        draw_legend(&side, entries, swatch, top).map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    Ok(svg)
}

/// The legend's box from `top` down, a swatch and a label per entry.
fn draw_legend(
    area: &Area,
    entries: &[(&str, RGBColor)],
    swatch: Swatch,
    top: i32,
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    let right = area.dim_in_pixel().0 as i32 - LEGEND_GAP;
    let bottom = top + 2 * LEGEND_GAP + LEGEND_ROW * entries.len() as i32;
    area.draw(&Rectangle::new([(0, top), (right, bottom)], BLACK))?;
    let style = TextStyle::from(LEGEND_FONT.into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, (label, color)) in entries.iter().enumerate() {
        let (x, y) = (
            LEGEND_GAP,
            top + LEGEND_GAP + LEGEND_ROW * k as i32 + LEGEND_ROW / 2,
        );
        match swatch {
            Swatch::Line => area.draw(&PathElement::new(
                vec![(x, y), (x + 18, y)],
                color.stroke_width(2),
            ))?,
            Swatch::Bar => area.draw(&Rectangle::new(
                [(x, y - 5), (x + 14, y + 5)],
                color.filled(),
            ))?,
        }
        area.draw(&Text::new(*label, (x + SWATCH, y), style.clone()))?;
    }
    Ok(())
}

/// A chart with a title over the axes `x`, `y`.
fn canvas<'a, 'b, X: AsRangedCoord, Y: AsRangedCoord>(
    area: &'a Area<'b>,
    title: &str,
    x_label_area: u32,
    (x, y): (X, Y),
) -> Result<Chart<'a, 'b, X::CoordDescType, Y::CoordDescType>> {
    ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(x_label_area)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y)
        .map_err(|e| anyhow!("{e}"))
}

/// The top of a chart's plotting area, where its legend starts.
fn top<X: Ranged, Y: Ranged>(chart: &Chart<X, Y>) -> i32 {
    chart.plotting_area().get_base_pixel().1
}

/// A line plot of several series over x = 0, 1, 2, ... (e.g. pixel columns of a scanline).
pub(crate) fn line_plot_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<String> {
    let n = series
        .iter()
        .map(|s| s.values.len())
        .max()
        .unwrap_or(0)
        .max(2);
    let (mut lo, mut hi) = series
        .iter()
        .flat_map(|s| s.values.iter().copied())
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if hi - lo <= 0.0 {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    let entries: Vec<_> = series.iter().map(|s| (s.label, s.color)).collect();
    figure((720, 360), &entries, Swatch::Line, |area| {
        let mut chart = canvas(area, title, 36, (0f64..(n - 1) as f64, lo..hi))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for s in series {
            chart
                .draw_series(LineSeries::new(
                    s.values.iter().enumerate().map(|(i, v)| (i as f64, *v)),
                    s.color.stroke_width(2),
                ))
                .map_err(|e| anyhow!("{e}"))?;
        }
        Ok(top(&chart))
    })
}

/// One line of an x-y plot, optionally with a marker at each point.
pub(crate) struct XySeries<'a> {
    pub label: &'a str,
    pub points: &'a [(f64, f64)],
    pub color: RGBColor,
    pub(crate) markers: bool,
}

/// Which points an x-y plot shows: finite ones, and on log axes positive ones.
type Shown = fn(&(f64, f64)) -> bool;

/// The smallest and largest of `get` over the points of `series` that are `shown`.
fn extent(series: &[XySeries], shown: Shown, get: fn(&(f64, f64)) -> f64) -> Option<(f64, f64)> {
    series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| shown(p))
        .map(get)
        .fold(None, |r, v| match r {
            None => Some((v, v)),
            Some((a, b)) => Some((v.min(a), v.max(b))),
        })
}

/// A line plot of series of (x, y) points on linear axes.
pub(crate) fn xy_plot_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[XySeries],
) -> Result<String> {
    let shown: Shown = |p| p.0.is_finite() && p.1.is_finite();
    let range = |get| {
        let (lo, hi) = extent(series, shown, get).unwrap_or((0.0, 1.0));
        let pad = 0.05 * (hi - lo).max(1e-9);
        (lo - pad)..(hi + pad)
    };
    let axes = (range(|p| p.0), range(|p| p.1));
    xy_svg(title, (x_label, y_label), series, shown, axes, None)
}

/// A line plot of series of (x, y) points on logarithmic axes, labelled
/// with the values themselves (1, 10, 100; 0.01, 0.02, 0.05, 0.1); points
/// that are not positive are left out.
pub(crate) fn log_log_plot_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[XySeries],
) -> Result<String> {
    let shown: Shown = |p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite();
    let axis = |get| {
        let (lo, hi) = extent(series, shown, get).unwrap_or((1.0, 10.0));
        let (lo, hi, ticks, grid) = log_axis(lo.log10(), hi.log10());
        (10f64.powf(lo)..10f64.powf(hi))
            .log_scale()
            .with_key_points(ticks)
            .with_light_points(grid)
    };
    let axes = (axis(|p| p.0), axis(|p| p.1));
    xy_svg(
        title,
        (x_label, y_label),
        series,
        shown,
        axes,
        Some(&|v| format!("{v}")),
    )
}

/// A log axis over data from 10^`lo` to 10^`hi`: its extent (log10: 5 %
/// of the span more on each side, and down to the power of ten below if
/// that holds no labelled tick), its labelled ticks (1, 2 and 5 times the
/// powers of ten; the powers alone over more than 3 decades) and its grid
/// lines (every whole multiple of each power of ten).
fn log_axis(lo: f64, hi: f64) -> (f64, f64, Vec<f64>, Vec<f64>) {
    let pad = 0.05 * (hi - lo).max(1e-9);
    let (mut lo, hi) = (lo - pad, hi + pad);
    let labelled: &[f64] = if hi - lo > 3.0 {
        &[1.0]
    } else {
        &[1.0, 2.0, 5.0]
    };
    let values = |lo: f64, mantissas: &[f64]| -> Vec<f64> {
        (lo.floor() as i32..=hi.ceil() as i32)
            .flat_map(|e| mantissas.iter().map(move |&m| times_power_of_ten(m, e)))
            .filter(|v| (lo..=hi).contains(&v.log10()))
            .collect()
    };
    if values(lo, labelled).is_empty() {
        lo = lo.floor();
    }
    let grid: Vec<f64> = (1..10).map(f64::from).collect();
    (lo, hi, values(lo, labelled), values(lo, &grid))
}

/// m 10^e, as near as f64 holds it (0.005, not 0.005000000000000001), so
/// that its label reads as typed.
fn times_power_of_ten(m: f64, e: i32) -> f64 {
    if e < 0 {
        m / 10f64.powi(-e)
    } else {
        m * 10f64.powi(e)
    }
}

/// An x-y plot over the axes `x`, `y` (linear or log) of the points that
/// are `shown`, its ticks labelled by `labels` (plotters' labels if none).
fn xy_svg<X, Y>(
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[XySeries],
    shown: Shown,
    axes: (X, Y),
    labels: Option<&dyn Fn(&f64) -> String>,
) -> Result<String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let entries: Vec<_> = series.iter().map(|s| (s.label, s.color)).collect();
    figure((720, 400), &entries, Swatch::Line, |area| {
        let mut chart = canvas(area, title, 40, axes)?;
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(x_label).y_desc(y_label);
        if let Some(l) = labels {
            mesh.x_label_formatter(l).y_label_formatter(l);
        }
        mesh.draw().map_err(|e| anyhow!("{e}"))?;
        for s in series {
            let style = s.color.stroke_width(2);
            let points: Vec<(f64, f64)> = s.points.iter().copied().filter(shown).collect();
            chart
                .draw_series(LineSeries::new(points.clone(), style))
                .map_err(|e| anyhow!("{e}"))?;
            if s.markers {
                chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, 3, s.color.filled())))
                    .map_err(|e| anyhow!("{e}"))?;
            }
        }
        Ok(top(&chart))
    })
}

/// A grouped bar chart: one group per category, one bar per series in each.
pub(crate) fn bar_chart_svg(
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[Series],
) -> Result<String> {
    let n = categories.len().max(1);
    let hi = series
        .iter()
        .flat_map(|s| s.values.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let hi = if hi > 0.0 { hi * 1.1 } else { 1.0 };
    let bars = series.len().max(1) as f64;
    let entries: Vec<_> = series.iter().map(|s| (s.label, s.color)).collect();
    figure((720, 400), &entries, Swatch::Bar, |area| {
        let mut chart = canvas(area, title, 64, (0f64..n as f64, 0f64..hi))?;
        let names: Vec<String> = categories.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x| {
                // labels sit at the group centres k + 1/2
                let k = (x - 0.5).round();
                if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
                    names[k as usize].clone()
                } else {
                    String::new()
                }
            })
            .y_desc(y_label)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for (j, s) in series.iter().enumerate() {
            chart
                .draw_series(s.values.iter().enumerate().map(|(k, v)| {
                    let x0 = k as f64 + 0.1 + 0.8 * j as f64 / bars;
                    let x1 = x0 + 0.8 / bars;
                    Rectangle::new([(x0, 0.0), (x1, v.max(0.0))], s.color.filled())
                }))
                .map_err(|e| anyhow!("{e}"))?;
        }
        Ok(top(&chart))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn plot_contains_its_labels() {
        let a = [0.0, 1.0, 0.5];
        let svg = line_plot_svg(
            "t",
            "x",
            "y",
            &[Series {
                label: "indirect",
                values: &a,
                color: RED,
            }],
        )
        .unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("indirect") && svg.contains("<polyline"));
    }

    #[test]
    fn a_log_axis_has_labelled_ticks_whatever_its_range() {
        // 0.3 to 0.45 holds no 1, 2 or 5 times a power of ten: the axis
        // reaches down to 0.1
        let (lo, _, ticks, _) = log_axis(0.3f64.log10(), 0.45f64.log10());
        assert_eq!((lo, ticks), (-1.0, vec![0.1, 0.2]));
        // over more than 3 decades only the powers are labelled, and the
        // grid has every whole multiple
        let (_, _, ticks, grid) = log_axis(0.0, 1024f64.log10());
        assert_eq!(ticks, [1.0, 10.0, 100.0, 1000.0]);
        assert!(grid.contains(&2.0) && grid.contains(&900.0), "{grid:?}");
    }

    #[test]
    fn bar_chart_has_a_bar_per_value_and_the_category_names() {
        let a = [1.0, 2.0];
        let b = [0.5, 0.0];
        let svg = bar_chart_svg(
            "t",
            "y",
            &["floor".into(), "wall".into()],
            &[
                Series {
                    label: "indirect",
                    values: &a,
                    color: RED,
                },
                Series {
                    label: "ambient",
                    values: &b,
                    color: BLUE,
                },
            ],
        )
        .unwrap();
        assert!(svg.contains("floor") && svg.contains("wall") && svg.contains("ambient"));
        // 4 bars + 2 legend swatches + the background
        assert!(svg.matches("<rect").count() >= 6, "{svg}");
    }
}
