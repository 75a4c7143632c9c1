//! `rendeq compare`: its command line.

use std::path::PathBuf;

use anyhow::{Result, bail};

use rendeq::compare::{CompareOptions, compare, report};

use super::flags::{Resolution, Threads};

#[derive(clap::Args)]
pub struct CompareArgs {
    #[command(flatten)]
    defines: super::flags::Defines,
    /// The scene file (TOML).
    scene: PathBuf,
    /// Directory for the report, its images and numbers (created if needed;
    /// default: the scene's name with _compare, in the current directory).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Samples per pixel of the path tracer (overrides [render] spp).
    #[arg(long, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    spp: Option<u32>,
    /// Random seed (overrides [render] seed).
    #[arg(long, value_parser = super::parse_seed, allow_negative_numbers = true)]
    seed: Option<u64>,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    resolution: Resolution,
    /// Also approximate each area light by N virtual point lights.
    #[arg(long, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    vpls: Option<u32>,
    /// The rasterizer's n x n samples per pixel (1..=16).
    #[arg(long, default_value_t = 4, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    supersampling: u32,
    /// Exposure of the radiance PNGs in stops (default: the brightest lit
    /// surfaces just below white).
    #[arg(long, allow_hyphen_values = true)]
    exposure: Option<f32>,
}

pub fn run(a: CompareArgs) -> Result<()> {
    if !(1..=16).contains(&a.supersampling) {
        bail!("--supersampling must be in 1..=16, got {}", a.supersampling);
    }
    if let Some(n) = a.vpls.filter(|n| !(1..=4096).contains(n)) {
        bail!("--vpls must be in 1..=4096, got {n}");
    }
    if let Some(e) = a.exposure.filter(|e| !e.is_finite()) {
        bail!("--exposure must be a finite number of stops, got {e}");
    }
    let out = a.out.clone().unwrap_or_else(|| {
        let mut name = a
            .scene
            .file_stem()
            .unwrap_or("scene".as_ref())
            .to_os_string();
        name.push("_compare");
        PathBuf::from(name)
    });
    let mut scene = a.defines.load(&a.scene)?;
    super::apply_common_overrides(&mut scene, a.spp, a.seed, &a.resolution)?;
    super::output::prepare_dir(&out, "--out")?;
    let opts = CompareOptions {
        threads: a.threads.threads,
        vpls: a.vpls,
        supersampling: a.supersampling,
        exposure: a.exposure,
        progress: true,
    };
    let c = compare(&scene, &opts)?;
    let files = report::write(&out, &c)?;
    let m = &c.metrics;
    println!(
        "wrote {} files into {} (open report.html)",
        files.len(),
        out.display()
    );
    let i = m.fitted_ambient.intensity;
    println!(
        "indirect share of the reflected light {:.1} %; fitted ambient I_amb = ({:.4}, {:.4}, {:.4})",
        100.0 * m.energy.indirect_of_reflected,
        i[0],
        i[1],
        i[2]
    );
    for e in &m.errors {
        println!(
            "{:<24} vs {}: rmse {:.4e}  rel_mse {:.4e}  mae {:.4e}",
            e.image, e.reference, e.rmse, e.rel_mse, e.mae
        );
    }
    Ok(())
}
