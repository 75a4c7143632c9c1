//! `rendeq render`: path-trace a scene to an EXR (with per-pixel variance and
//! AOVs) and a PNG.

use std::path::{Path, PathBuf};

use anyhow::Result;

use rendeq::render::RenderOptions;
use rendeq::sampler::{REPLICATES, SamplerKind};
use rendeq::scene::{Overrides, Scene};
use rendeq::settings::{IntegratorKind, Strategy};

use super::flags::{Resolution, Threads};
use super::job::JobArgs;
use super::{Interrupt, output, png_path, write_images};

#[derive(clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    defines: super::flags::Defines,
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output EXR (default: the scene's name with .exr, in the current
    /// directory); a directory, or a path ending in /, writes that name inside it.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Output PNG (default: the EXR's path with .png).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Samples per pixel (overrides [render] spp).
    #[arg(long, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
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
    #[arg(long, value_parser = super::parse_seed, allow_negative_numbers = true)]
    seed: Option<u64>,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    resolution: Resolution,
    /// PNG exposure in stops (the PNG shows radiance * 2^exposure).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f32,
    /// Estimator: MIS (default), light sampling only, or BSDF sampling only.
    #[arg(long, value_enum, default_value_t = Strategy::Mis)]
    strategy: Strategy,
    /// Path tracer: the tuned one (default) or the textbook one, written in
    /// the order of the equations (same expectation, another noise).
    #[arg(long, value_enum, default_value_t = IntegratorKind::Path)]
    integrator: IntegratorKind,
    /// Also write the emitted / direct / indirect light layers into the EXR.
    #[arg(long)]
    layers: bool,
    /// Random numbers: sobol (Owen-scrambled Sobol in 4 replicates per
    /// pixel: faster convergence, and a variance from the replicates'
    /// spread) or independent (PCG32). Default: the scene's, else sobol.
    #[arg(long, value_enum)]
    sampler: Option<SamplerKind>,
    /// Sample ranges, checkpoints, resumption and time budgets.
    #[command(flatten)]
    job: JobArgs,
}

fn apply_overrides(scene: &mut Scene, a: &RenderArgs) -> Result<()> {
    Overrides {
        spp: a.spp,
        seed: a.seed,
        resolution: a.resolution.resolution,
        max_depth: a.max_depth,
        rr_depth: a.rr_depth,
        sampler: a.sampler,
        strategy: Some(a.strategy),
        integrator: Some(a.integrator),
        layers: Some(a.layers),
    }
    .apply(scene, rendeq::scene::Naming::Flags)
}

/// `cornell.toml` -> `cornell.exr`: `rendeq raster` writes `cornell_raster.*`,
/// so the two never overwrite each other.
fn default_output(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_else(|| "render".into());
    PathBuf::from(stem).with_extension("exr")
}

pub fn run(a: RenderArgs) -> Result<()> {
    let mut scene = a.defines.load(&a.scene)?;
    apply_overrides(&mut scene, &a)?;
    if !scene.has_light() {
        eprintln!(
            "warning: {}: nothing emits light (no emissive shape, no [[light]], no [environment]): the image will be black",
            a.scene.display()
        );
    }
    let exr_path = output::file_in(a.output.as_deref(), &default_output(&a.scene))?;
    output::check_file(&exr_path, "-o", &["exr"])?;
    let png_path = png_path(&exr_path, a.png.as_deref())?;
    output::check_file(&png_path, "--png", &["png"])?;
    let interrupt = Interrupt::install()?;
    let opts = RenderOptions {
        threads: a.threads.threads,
        progress: true,
        stop: Some(interrupt.stop_flag()),
    };
    let plan = a.job.plan(&scene, a.spp, [&exr_path, &png_path])?;
    let identity = plan.identity.clone();
    let (sums, stats, range, state_path) = plan.render(&scene, &opts)?;
    scene.render.spp = range.len();
    let film = sums.film()?;
    // the state is written; the images need the film alone, and the sums
    // are most of the process's memory
    drop(sums);
    let (w, h) = scene.resolution();
    write_images(
        &exr_path,
        &png_path,
        &film,
        (&identity, &[range]),
        a.exposure,
    )?;
    if let Some(p) = &state_path {
        eprintln!("wrote render state {} (samples {range})", p.display());
    }
    if stats.budget_spent {
        eprintln!(
            "time budget spent: {} spp reached in every pixel",
            film.sample_range().0
        );
    }
    let threads = a.threads.threads.unwrap_or_else(rayon::current_num_threads);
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
    // the summary on stdout; progress and warnings on stderr
    let mean = film.image_mean();
    let se = film.image_mean_standard_error();
    println!("wrote {} and {}", exr_path.display(), png_path.display());
    let error_bar = if se.is_finite() {
        format!(", standard error ({:.6}, {:.6}, {:.6})", se.x, se.y, se.z)
    } else if scene.render.sampler.has_replicates() {
        format!(
            " (no standard error: a replicate of some pixels is empty; the {} sampler needs at least {REPLICATES} samples per pixel)",
            scene.render.sampler.name()
        )
    } else {
        " (no standard error: some pixels have fewer than two samples)".to_string()
    };
    println!(
        "image mean RGB ({:.6}, {:.6}, {:.6}){error_bar}{}",
        mean.x,
        mean.y,
        mean.z,
        if lo == 0 {
            "; over the pixels with samples"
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
    interrupt.check()
}
