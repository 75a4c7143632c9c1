//! The suite's outputs: the table on stdout, `report.json` (one object per
//! check: `name`, `expected`, `measured`, `stderr`, `z`, `pass`, and how it
//! was judged) and `report.html` (the table and the plots: convergence,
//! chi-square histograms, furnace per material), written atomically.

use std::path::Path;

use anyhow::Result;
use plotters::style::RGBColor;
use serde::Serialize;

use super::check::{Check, Statistic};
use super::{ALPHA, Level, SuiteReport};
use crate::image_io::write_atomically;
use crate::plot::{Series, XySeries, bar_chart_svg, xy_plot_svg};

/// A number for the table: fixed for ordinary magnitudes, scientific otherwise.
fn num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.5}")
    } else {
        format!("{v:.4e}")
    }
}

/// One line per check, aligned.
pub fn table(checks: &[Check]) -> String {
    let w = checks
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(10)
        .min(80);
    let mut s = format!(
        "{:<w$}  {:>12}  {:>26}  {:>8}  {:>7}  verdict\n",
        "check", "expected", "measured +- stderr", "z", "limit"
    );
    for c in checks {
        let measured = match c.statistic {
            Statistic::Exact => num(c.measured),
            _ => format!("{} +- {}", num(c.measured), num(c.stderr)),
        };
        let limit = match c.statistic {
            Statistic::Exact => "exact".to_string(),
            _ => format!("{:.2}", c.threshold),
        };
        s += &format!(
            "{:<w$}  {:>12}  {:>26}  {:>8.2}  {:>7}  {}\n",
            c.name,
            num(c.expected),
            measured,
            c.z,
            limit,
            c.verdict()
        );
    }
    s
}

/// The summary line under the table.
pub fn summary(r: &SuiteReport) -> String {
    let cpu = r
        .cpu_seconds
        .map_or(String::new(), |c| format!(", {c:.1} s CPU"));
    format!(
        "{} checks, {} failed ({:?}, seed {}); family-wise alpha {ALPHA} with Sidak over the statistical rows: {:.2e} per row; {:.1} s wall{cpu}\n",
        r.checks.len(),
        r.failed(),
        r.level,
        r.seed,
        r.alpha_row,
        r.seconds
    )
}

#[derive(Serialize)]
struct Json<'a> {
    level: Level,
    seed: u64,
    alpha: f64,
    alpha_per_check: f64,
    passed: bool,
    seconds: f64,
    cpu_seconds: Option<f64>,
    checks: &'a [Check],
}

/// `report.json`.
pub fn json(r: &SuiteReport) -> Result<String> {
    Ok(serde_json::to_string_pretty(&Json {
        level: r.level,
        seed: r.seed,
        alpha: ALPHA,
        alpha_per_check: r.alpha_row,
        passed: r.failed() == 0,
        seconds: r.seconds,
        cpu_seconds: r.cpu_seconds,
        checks: &r.checks,
    })?)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

const RED: RGBColor = RGBColor(200, 40, 40);
const BLUE: RGBColor = RGBColor(40, 40, 200);

/// `report.html`: the table, then the plots inline.
pub fn html(r: &SuiteReport) -> Result<String> {
    let mut h = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>rendeq validate</title>\
         <style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}\
         td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:right}td.n{text-align:left}\
         .fail{background:#fdd}</style></head><body>\n<h1>rendeq validate</h1>\n",
    );
    h += &format!("<p>{}</p>\n", escape(&summary(r)));
    h += "<table><tr><th>check</th><th>expected from</th><th>expected</th><th>measured</th><th>stderr</th><th>z</th><th>limit</th><th>verdict</th><th>detail</th></tr>\n";
    for c in &r.checks {
        h += &format!(
            "<tr{}><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td><td class=\"n\">{}</td></tr>\n",
            if c.pass { "" } else { " class=\"fail\"" },
            escape(&c.name),
            escape(&c.expected_from),
            num(c.expected),
            num(c.measured),
            num(c.stderr),
            c.z,
            c.threshold,
            c.verdict(),
            escape(&c.detail)
        );
    }
    h += "</table>\n";
    if let Some(c) = &r.convergence {
        h += "<h2>Convergence</h2>\n";
        h += &c.svg(false)?;
    }
    if !r.furnace_bars.is_empty() {
        h += "<h2>Sky furnace per material (30 degrees)</h2>\n";
        let names: Vec<String> = r.furnace_bars.iter().map(|b| b.0.clone()).collect();
        let measured: Vec<f64> = r.furnace_bars.iter().map(|b| b.1).collect();
        let expected: Vec<f64> = r.furnace_bars.iter().map(|b| b.2).collect();
        h += &bar_chart_svg(
            "measured radiance and directional albedo",
            "radiance",
            &names,
            &[
                Series {
                    label: "measured",
                    values: &measured,
                    color: RED,
                },
                Series {
                    label: "albedo by quadrature",
                    values: &expected,
                    color: BLUE,
                },
            ],
        )?;
    }
    h += "<h2>Chi-square histograms</h2>\n<p>Samples per bin of the grid's polar coordinate (summed over the azimuth): observed against the counts pdf() predicts.</p>\n";
    for (name, obs, exp) in &r.chi2_histograms {
        let o: Vec<(f64, f64)> = obs
            .iter()
            .enumerate()
            .map(|(i, v)| (i as f64, *v))
            .collect();
        let e: Vec<(f64, f64)> = exp
            .iter()
            .enumerate()
            .map(|(i, v)| (i as f64, *v))
            .collect();
        h += &xy_plot_svg(
            name,
            "theta bin",
            "samples",
            &[
                XySeries {
                    label: "observed",
                    points: &o,
                    color: RED,
                    markers: false,
                },
                XySeries {
                    label: "expected",
                    points: &e,
                    color: BLUE,
                    markers: false,
                },
            ],
        )?;
        h += "\n";
    }
    h += "</body></html>\n";
    Ok(h)
}

/// Writes `report.json` and `report.html` into `dir`.
pub fn write(dir: &Path, r: &SuiteReport) -> Result<()> {
    let json = json(r)?;
    let html = html(r)?;
    write_atomically(&dir.join("report.json"), |t| {
        Ok(std::fs::write(t, json + "\n")?)
    })?;
    write_atomically(&dir.join("report.html"), |t| Ok(std::fs::write(t, html)?))
}
