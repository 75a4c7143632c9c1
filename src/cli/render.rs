//! `rendeq render`: path-trace a scene to an EXR (with per-pixel variance and
//! AOVs) and a PNG.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::ValueEnum;

use rendeq::film::film_channels;
use rendeq::image_io::{write_exr, write_png};
use rendeq::integrator::Strategy;
use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::scene::{Scene, load_scene};

use super::{apply_common_overrides, parse_resolution, stop_flag};

#[derive(Clone, Copy, ValueEnum)]
enum StrategyArg {
    /// Light sampling and BSDF sampling combined by MIS.
    Mis,
    /// Light sampling (next-event estimation) only.
    Nee,
    /// BSDF sampling only.
    Bsdf,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output EXR (default: the scene's name with .exr, in the current directory).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Output PNG (default: the EXR's path with .png).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Samples per pixel (overrides [render] spp).
    #[arg(long)]
    spp: Option<u32>,
    /// Path vertices after the camera: 0 = nothing (black), 1 = emitters only,
    /// 2 = direct light, -1 = unlimited.
    #[arg(long, allow_hyphen_values = true)]
    max_depth: Option<i32>,
    /// Path vertex from which Russian roulette may end a path (overrides
    /// [render] rr_depth, default 3; Mitsuba 3's rr_depth, whose default is 5).
    #[arg(long, allow_hyphen_values = true)]
    rr_depth: Option<i64>,
    /// Random seed (overrides [render] seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Image size as WxH (overrides [camera] resolution).
    #[arg(long, value_parser = parse_resolution)]
    resolution: Option<(u32, u32)>,
    /// PNG exposure in stops (the PNG shows radiance * 2^exposure).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f32,
    /// Estimator: MIS (default), light sampling only, or BSDF sampling only.
    #[arg(long, value_enum, default_value_t = StrategyArg::Mis)]
    strategy: StrategyArg,
    /// Also write the emitted / direct / indirect light layers into the EXR.
    #[arg(long)]
    layers: bool,
    /// Random numbers: independent (default; honest per-pixel variance) or
    /// sobol (Owen-scrambled Sobol for the first dimensions; faster convergence).
    #[arg(long, value_enum)]
    sampler: Option<SamplerArg>,
}

#[derive(Clone, Copy, ValueEnum)]
enum SamplerArg {
    Independent,
    Sobol,
}

fn apply_overrides(scene: &mut Scene, a: &RenderArgs) -> Result<()> {
    apply_common_overrides(scene, a.spp, a.seed, a.resolution)?;
    if let Some(d) = a.max_depth {
        if d < -1 {
            bail!("--max-depth must be -1 (unlimited) or >= 0 (0 renders nothing), got {d}");
        }
        scene.render.max_depth = d;
    }
    if let Some(d) = a.rr_depth {
        if !(1..=u32::MAX as i64).contains(&d) {
            bail!(
                "--rr-depth must be between 1 and {} (the path vertex from which Russian roulette may end a path), got {d}",
                u32::MAX
            );
        }
        scene.render.rr_depth = d as u32;
    }
    if let Some(s) = a.sampler {
        scene.render.sampler = match s {
            SamplerArg::Independent => rendeq::sampler::SamplerKind::Independent,
            SamplerArg::Sobol => rendeq::sampler::SamplerKind::Sobol,
        };
    }
    Ok(())
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_else(|| "render".into());
    PathBuf::from(stem).with_extension("exr")
}

pub fn run(a: RenderArgs) -> Result<()> {
    if a.threads == Some(0) {
        bail!("--threads must be >= 1");
    }
    let mut scene = load_scene(&a.scene)?;
    apply_overrides(&mut scene, &a)?;
    let exr_path = a.output.clone().unwrap_or_else(|| default_output(&a.scene));
    let png_path = a
        .png
        .clone()
        .unwrap_or_else(|| exr_path.with_extension("png"));
    if png_path == exr_path {
        bail!(
            "the EXR and the PNG would both be written to {} (give -o a .exr path, or --png another one)",
            exr_path.display()
        );
    }
    let strategy = match a.strategy {
        StrategyArg::Mis => Strategy::Mis,
        StrategyArg::Nee => Strategy::Nee,
        StrategyArg::Bsdf => Strategy::Bsdf,
    };
    let opts = RenderOptions {
        threads: a.threads,
        strategy,
        layers: a.layers,
        progress: true,
        stop: Some(stop_flag()),
    };
    let (film, stats) = path_trace_scene(&scene, &opts)?;
    let (w, h) = scene.resolution();
    write_exr(&exr_path, w, h, film_channels(&film, a.layers))?;
    write_png(&png_path, w, h, &film.beauty(), a.exposure).with_context(|| "writing the PNG")?;
    let threads = a.threads.unwrap_or_else(rayon::current_num_threads);
    let (lo, hi) = film.sample_range();
    if stats.interrupted {
        eprintln!(
            "warning: interrupted; pixels hold {lo} to {hi} samples (see the EXR's samples.Y channel)"
        );
    }
    if stats.truncated > 0 {
        eprintln!(
            "warning: {} paths reached {} vertices and were cut there, a bias: the scene may have no finite solution (a closed room of albedo 1, or a BRDF that gains energy)",
            stats.truncated,
            rendeq::integrator::MAX_VERTICES
        );
    }
    if stats.nonfinite > 0 {
        eprintln!(
            "warning: {} samples have a non-finite radiance (an overflowing path throughput); the pixels they fell in are NaN or infinite",
            stats.nonfinite
        );
    }
    let mean = film.image_mean();
    eprintln!("wrote {} and {}", exr_path.display(), png_path.display());
    eprintln!(
        "image mean RGB ({:.6}, {:.6}, {:.6}){}",
        mean.x,
        mean.y,
        mean.z,
        if lo == 0 {
            " over the pixels with samples"
        } else {
            ""
        }
    );
    let spp = if lo == hi {
        format!("{hi} spp")
    } else {
        format!("{lo} to {hi} spp (of {})", scene.render.spp)
    };
    println!(
        "rendered {w}x{h} at {spp}, max_depth {}, rr_depth {}, {threads} thread(s): {:.3} s wall (+{:.2} ms BVH build), {:.3} M samples/s, {:.3} M rays/s",
        scene.render.max_depth,
        scene.render.rr_depth,
        stats.wall.as_secs_f64(),
        stats.bvh_build.as_secs_f64() * 1e3,
        stats.samples_per_second() / 1e6,
        stats.rays_per_second() / 1e6,
    );
    Ok(())
}
