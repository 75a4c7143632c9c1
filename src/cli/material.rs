//! `rendeq material SCENE NAME`: a material's property report
//! ([`rendeq::validate::material`]).

use std::path::PathBuf;

use anyhow::Result;

use rendeq::image_io::write_atomically;
use rendeq::validate::material::{find, lobe_svg, report};

use super::CheckFailed;
use super::flags::Json;

#[derive(clap::Args)]
pub struct MaterialArgs {
    #[command(flatten)]
    defines: super::flags::Defines,
    /// The scene file (TOML) that defines the material.
    scene: PathBuf,
    /// The material's name.
    name: String,
    #[command(flatten)]
    json: Json,
    /// Write albedo.svg and lobe.svg (polar plots of the lobe) into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Samples per incidence angle of the sampler's chi-square test.
    #[arg(long, default_value_t = 1_000_000, value_parser = super::parse_count::<usize>, allow_negative_numbers = true)]
    samples: usize,
    /// Seed of the chi-square samples.
    #[arg(long, default_value_t = 0, value_parser = super::parse_seed, allow_negative_numbers = true)]
    seed: u64,
}

pub fn run(a: MaterialArgs) -> Result<()> {
    a.json.check()?;
    let scene = a.defines.load(&a.scene)?;
    let m = find(&scene, &a.name)?;
    super::output::prepare_optional_dir(a.out.as_deref(), "--out")?;
    let r = report(&m.name, &m.bsdf, a.samples.max(1000), a.seed);
    print!("{}", r.table());
    a.json.write(&r)?;
    if let Some(dir) = &a.out {
        let albedo = r.albedo_svg()?;
        let lobe = lobe_svg(&m.name, &m.bsdf)?;
        write_atomically(&dir.join("albedo.svg"), |t| Ok(std::fs::write(t, albedo)?))?;
        write_atomically(&dir.join("lobe.svg"), |t| Ok(std::fs::write(t, lobe)?))?;
    }
    if !r.pass {
        return Err(CheckFailed(format!("material \"{}\" fails its checks", m.name)).into());
    }
    Ok(())
}
