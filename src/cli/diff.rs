//! `rendeq diff`: the error of an image against a reference and, where the
//! noise of either side is known, whether they agree
//! ([`rendeq::validate::image_diff`]).

use std::path::PathBuf;

use anyhow::{Result, bail};

use rendeq::image_io::{read_exr_header, write_rgb8_png};
use rendeq::provenance::Provenance;
use rendeq::validate::image_diff::{DiffOptions, Side, diff};

use super::CheckFailed;
use super::flags::Json;

#[derive(clap::Args)]
pub struct DiffArgs {
    /// The image to judge, then the reference (EXR; R, G, B and, if present,
    /// rendeq's variance.R/G/B). With --image-runs the first is the reference.
    #[arg(num_args = 0..=2)]
    images: Vec<PathBuf>,
    /// Block side in pixels for the per-block z-tests.
    #[arg(long, default_value_t = 16, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    block: u32,
    /// Family-wise false-alarm rate of the verdict (Sidak over blocks and channels).
    #[arg(long, default_value_t = 0.01)]
    alpha: f64,
    /// Write the per-block z map (false colour, saturated at the threshold) as a PNG.
    #[arg(long)]
    z_map: Option<PathBuf>,
    /// Write the FLIP error map (magma scale) as a PNG.
    #[arg(long)]
    flip_map: Option<PathBuf>,
    #[command(flatten)]
    json: Json,
    /// Independent renders of the image side (>= 2): their mean is the image,
    /// their spread its noise. For renderers without variance layers.
    #[arg(long, num_args = 2..)]
    image_runs: Vec<PathBuf>,
    /// Independent renders of the reference side (>= 2), as --image-runs.
    #[arg(long, num_args = 2..)]
    reference_runs: Vec<PathBuf>,
    /// Exposure in stops of the tone mapping FLIP compares (as `render --exposure`).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f32,
}

pub fn run(a: DiffArgs) -> Result<()> {
    // which sides come as positional files, checked before any file is read
    let wanted = a.image_runs.is_empty() as usize + a.reference_runs.is_empty() as usize;
    if a.images.len() < wanted {
        let missing = if a.images.is_empty() && a.image_runs.is_empty() {
            "the image: IMAGE or --image-runs a.exr b.exr ..."
        } else {
            "the reference: REFERENCE or --reference-runs a.exr b.exr ..."
        };
        bail!("give {missing}");
    }
    a.json.check()?;
    super::output::check_optional(a.z_map.as_deref(), "--z-map", &["png"])?;
    super::output::check_optional(a.flip_map.as_deref(), "--flip-map", &["png"])?;
    let mut positional = a.images.iter();
    let image = if !a.image_runs.is_empty() {
        Side::from_runs(&a.image_runs)?
    } else {
        match positional.next() {
            Some(p) => Side::from_exr(p)?,
            None => bail!("give the image: IMAGE or --image-runs a.exr b.exr ..."),
        }
    };
    let reference = if !a.reference_runs.is_empty() {
        Side::from_runs(&a.reference_runs)?
    } else {
        match positional.next() {
            Some(p) => Side::from_exr(p)?,
            None => bail!("give the reference: REFERENCE or --reference-runs a.exr b.exr ..."),
        }
    };
    if let Some(extra) = positional.next() {
        bail!(
            "{} is one image too many: with --image-runs or --reference-runs, give the other side only",
            extra.display()
        );
    }
    warn_unlike(&a);
    let opts = DiffOptions {
        block: a.block,
        alpha: a.alpha,
        exposure: a.exposure,
    };
    let report = diff(&image, &reference, &opts)?;
    print!("{}", report.table());
    a.json.write(&report)?;
    if let Some(path) = &a.z_map {
        match report.z_map_rgb8() {
            Some((w, h, bytes)) => write_rgb8_png(path, w, h, &bytes)?,
            None => bail!("--z-map: no z-test was possible (neither side has a known noise)"),
        }
    }
    if let (Some(path), Some(f)) = (&a.flip_map, &report.flip_map) {
        write_rgb8_png(path, f.width, f.height, &f.magma_rgb8())?;
    }
    if !report.pass() {
        return Err(CheckFailed("the images differ".into()).into());
    }
    Ok(())
}

/// Warns on stderr when the files' headers say they are images of different
/// things: another scene (by its files' hash), `max_depth`, filter or
/// resolution. Seeds, sample counts, samplers and strategies change the
/// noise, not the expectation, and are what a comparison varies. Files
/// without rendeq's provenance (another renderer's) are not compared.
fn warn_unlike(a: &DiffArgs) {
    let files = a
        .images
        .iter()
        .chain(&a.image_runs)
        .chain(&a.reference_runs);
    let known: Vec<(&PathBuf, Provenance)> = files
        .filter_map(|f| {
            let h = read_exr_header(f).ok()?;
            let p = Provenance::from_attributes(&h.text);
            (!p.entries.is_empty()).then_some((f, p))
        })
        .collect();
    let Some((first, base)) = known.first() else {
        return;
    };
    for (f, p) in &known[1..] {
        let d = base.expectation_differences(p);
        if !d.is_empty() {
            eprintln!(
                "warning: {} and {} are not images of the same thing ({}): a difference is expected",
                first.display(),
                f.display(),
                d.join(", ")
            );
        }
    }
}
