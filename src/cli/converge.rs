//! `rendeq converge`: error against a reference as a function of spp and of
//! wall time ([`rendeq::validate::convergence`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use rendeq::image_io::write_atomically;
use rendeq::metrics::read_rgb;
use rendeq::render::RenderOptions;
use rendeq::validate::convergence::{Reference, measure};

use rendeq::sampler::SamplerKind;
use rendeq::settings::{IntegratorKind, Strategy};

use super::CheckFailed;
use super::flags::{Json, Resolution, Threads};

#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Write the points and fits as JSON")))]
#[command(mut_arg("resolution", |a| {
    a.help("Image size as WxH (overrides [camera] resolution; must match the reference)")
}))]
pub struct ConvergeArgs {
    #[command(flatten)]
    defines: super::flags::Defines,
    /// The scene file (TOML).
    scene: PathBuf,
    /// A converged render of the scene (EXR, same size).
    #[arg(long)]
    reference: PathBuf,
    /// Sample counts, comma-separated.
    #[arg(
        long,
        default_value = "1,2,4,8,16,32,64,128,256,512,1024",
        value_delimiter = ',',
        value_parser = super::parse_count::<u32>,
        allow_negative_numbers = true
    )]
    spp: Vec<u32>,
    /// Independent renders per sample count (their mean squared errors are averaged).
    #[arg(long, default_value_t = 1, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    seeds: u32,
    /// Write convergence.csv, convergence.svg (against spp) and convergence_time.svg.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    json: Json,
    /// Estimator: mis (default), nee or bsdf.
    #[arg(long, value_enum, default_value_t = Strategy::Mis)]
    strategy: Strategy,
    /// Path tracer: the tuned one (default) or the textbook one.
    #[arg(long, value_enum, default_value_t = IntegratorKind::Path)]
    integrator: IntegratorKind,
    /// Random numbers: sobol (default) or independent.
    #[arg(long, value_enum)]
    sampler: Option<SamplerKind>,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    resolution: Resolution,
}

pub fn run(a: ConvergeArgs) -> Result<()> {
    a.json.check()?;
    let mut scene = a.defines.load(&a.scene)?;
    super::output::prepare_optional_dir(a.out.as_deref(), "--out")?;
    a.resolution.apply(&mut scene)?;
    if let Some(s) = a.sampler {
        scene.render.sampler = s;
    }
    scene.render.strategy = a.strategy;
    scene.render.integrator = a.integrator;
    let (rw, rh, reference) = read_rgb(&a.reference)?;
    let (w, h) = scene.resolution();
    if (rw, rh) != (w, h) {
        bail!(
            "{} is {rw}x{rh} but {} renders at {w}x{h} (give --resolution {rw}x{rh})",
            a.reference.display(),
            a.scene.display()
        );
    }
    let nonfinite = rendeq::metrics::nonfinite_pixels(&reference);
    if !nonfinite.is_empty() {
        bail!(
            "{}: {} pixels are NaN or infinite",
            a.reference.display(),
            nonfinite.len()
        );
    }
    let opts = RenderOptions {
        threads: a.threads.threads,
        ..Default::default()
    };
    let c = measure(&scene, &Reference::Image(reference), &a.spp, a.seeds, &opts)?;
    print!("{}", c.table());
    if let Some(dir) = &a.out {
        let (csv, spp_svg, time_svg) = (c.csv(), c.svg(false)?, c.svg(true)?);
        write_atomically(&dir.join("convergence.csv"), |t| {
            Ok(std::fs::write(t, csv)?)
        })?;
        write_atomically(&dir.join("convergence.svg"), |t| {
            Ok(std::fs::write(t, spp_svg)?)
        })?;
        write_atomically(&dir.join("convergence_time.svg"), |t| {
            Ok(std::fs::write(t, time_svg)?)
        })?;
    }
    a.json.write(&c)?;
    // the error must fall: a biased render against a correct reference levels off
    let f = c
        .slope_spp
        .context("a slope needs three sample counts or more")?;
    // a NaN bound (a NaN error) does not fall either
    if f.ci95[1] >= 0.0 || f.ci95[1].is_nan() {
        return Err(CheckFailed(format!(
            "the error does not fall with spp: slope {:+.3}, 95 % CI [{:+.3}, {:+.3}] (a bias, or a wrong reference?)",
            f.slope, f.ci95[0], f.ci95[1]
        ))
        .into());
    }
    Ok(())
}
