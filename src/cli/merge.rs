//! `rendeq merge`: the render states of sample ranges of one render, merged
//! into the EXR and PNG `rendeq render` writes (the same bits when the ranges
//! cover 0..N), or, with `--status`, what each range holds.

use std::path::PathBuf;

use anyhow::{Result, bail};

use rendeq::render_state::{Part, RenderState, merge, problems};

use super::{png_path, write_images};

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Render states of one render (`rendeq render --samples A..B`), in any order.
    #[arg(required = true, value_name = "STATE")]
    states: Vec<PathBuf>,
    /// Output EXR.
    #[arg(short, long, required_unless_present = "status")]
    output: Option<PathBuf>,
    /// Output PNG (default: the EXR's path with .png).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Also write the merged render state (to merge further, or to check).
    #[arg(long, value_name = "FILE")]
    state: Option<PathBuf>,
    /// Merge even if samples are missing (a range no part holds, or an
    /// unfinished part); the EXR's samples.Y says what each pixel has.
    #[arg(long)]
    allow_gaps: bool,
    /// Only print how many of its requested samples each state holds, and
    /// what a merge would be missing; write nothing.
    #[arg(long)]
    status: bool,
    /// PNG exposure in stops (the PNG shows radiance * 2^exposure).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f32,
}

fn read_parts(paths: &[PathBuf]) -> Result<Vec<Part>> {
    paths
        .iter()
        .map(|p| {
            Ok(Part {
                path: p.clone(),
                state: RenderState::read(p)?,
            })
        })
        .collect()
}

fn status(parts: &[Part]) {
    for p in parts {
        let (lo, hi) = p.state.film.sample_range();
        let want = p.state.requested();
        let ranges: Vec<String> = p.state.ranges.iter().map(|r| r.to_string()).collect();
        let held = if lo == hi {
            format!("{lo} of {want} spp in every pixel")
        } else {
            format!("{lo} to {hi} of {want} spp")
        };
        println!(
            "{}: samples {}: {held} ({:.1}%){}",
            p.path.display(),
            ranges.join(", "),
            100.0 * lo as f64 / want.max(1) as f64,
            if lo as u64 == want { ", complete" } else { "" }
        );
    }
    let found = problems(parts);
    if found.is_empty() {
        let total: u64 = parts.iter().map(|p| p.state.requested()).sum();
        println!("complete: {total} spp, ready to merge");
    }
    for p in found {
        println!("missing or wrong: {p}");
    }
}

pub fn run(a: MergeArgs) -> Result<()> {
    let parts = read_parts(&a.states)?;
    if a.status {
        status(&parts);
        return Ok(());
    }
    let Some(exr_path) = a.output.clone() else {
        bail!("give the output EXR with -o");
    };
    let png_path = png_path(&exr_path, a.png.as_deref())?;
    super::output::check_file(&exr_path, "-o", &["exr"])?;
    super::output::check_file(&png_path, "--png", &["png"])?;
    super::output::check_optional(a.state.as_deref(), "--state", &[])?;
    for p in &parts {
        if [&exr_path, &png_path].contains(&&p.path) || a.state.as_ref() == Some(&p.path) {
            bail!("{} is an input; it would be overwritten", p.path.display());
        }
    }
    let count = parts.len();
    let merged = merge(parts, a.allow_gaps)?;
    let film = merged.film.film()?;
    write_images(
        &exr_path,
        &png_path,
        &film,
        (&merged.identity, &merged.ranges),
        a.exposure,
    )?;
    if let Some(s) = &a.state {
        merged.write(s)?;
    }
    let ranges: Vec<String> = merged.ranges.iter().map(|r| r.to_string()).collect();
    let (lo, hi) = film.sample_range();
    if merged.film.truncated > 0 || merged.film.nonfinite > 0 {
        eprintln!(
            "warning: the parts hold {} paths cut at the vertex limit and {} samples of non-finite radiance (see `rendeq render`'s warnings)",
            merged.film.truncated, merged.film.nonfinite
        );
    }
    println!(
        "merged {count} part(s), samples {}: {} in every pixel; wrote {} and {}{}",
        ranges.join(", "),
        if lo == hi {
            format!("{lo} spp")
        } else {
            format!("{lo} to {hi} spp (gaps allowed; see samples.Y)")
        },
        exr_path.display(),
        png_path.display(),
        a.state
            .as_ref()
            .map(|s| format!(" and {}", s.display()))
            .unwrap_or_default()
    );
    Ok(())
}
