//! `rendeq raster`: the rasterizer's command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use super::flags::{Resolution, Threads};
use super::output;
use clap::ValueEnum;

use rendeq::image_io::{Channel, rgb_channels, write_exr, write_png};
use rendeq::provenance::Provenance;
use rendeq::raster::{LightingModel, OutputMode, ShadingMethod, raster_scene, rasterize_frame};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AreaLightsArg {
    /// Area lights light nothing; only their own emission shows.
    None,
    /// Each area light lights the scene as a point light at its centroid
    /// (intensity L x A, cosine falloff), as `rendeq compare` does.
    Point,
}

#[derive(clap::Args)]
pub struct RasterArgs {
    #[command(flatten)]
    defines: super::flags::Defines,
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output image, .png or .exr; the other format is written beside it
    /// (default: the scene's name with _raster.png, in the current directory;
    /// a directory, or a path ending in /, writes that name inside it).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Shading method (overrides [raster] shading).
    #[arg(long, value_enum)]
    shading: Option<ShadingMethod>,
    /// Specular term (overrides [raster] model).
    #[arg(long, value_enum)]
    model: Option<LightingModel>,
    #[command(flatten)]
    resolution: Resolution,
    /// true: clamp colours to 1; false: scale them down by their largest channel
    /// (overrides [raster] clamp).
    #[arg(long)]
    clamp: Option<bool>,
    /// n x n samples per pixel (overrides [raster] supersampling).
    #[arg(long, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    supersampling: Option<u32>,
    #[command(flatten)]
    threads: Threads,
    /// Radiometric mode: radiance comparable with the path tracer's direct
    /// light (diffuse and ambient / pi, normalized specular times n.l, no clamp).
    #[arg(long)]
    radiometric: bool,
    /// How emissive shapes light the frame: not at all (the local lighting
    /// model knows only punctual lights) or as point-light stand-ins.
    #[arg(long, value_enum, default_value_t = AreaLightsArg::None)]
    area_lights: AreaLightsArg,
}

/// The PNG and EXR paths: the extension of `-o` picks the primary file. The
/// default, `cornell_raster.png` for `cornell.toml`, never overwrites what
/// `rendeq render` writes (`cornell.png`).
fn output_paths(a: &RasterArgs) -> Result<(PathBuf, PathBuf)> {
    let stem = a.scene.file_stem().unwrap_or("scene".as_ref());
    let mut name = stem.to_os_string();
    name.push("_raster.png");
    let primary = output::file_in(a.output.as_deref(), Path::new(&name))?;
    output::check_file(&primary, "-o", &["png", "exr"])?;
    let ext = primary
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    Ok(match ext.as_deref() {
        Some("exr") => (primary.with_extension("png"), primary),
        _ => (primary.clone(), primary.with_extension("exr")),
    })
}

pub fn run(a: RasterArgs) -> Result<()> {
    if let Some(n) = a.supersampling.filter(|n| !(1..=16).contains(n)) {
        bail!("--supersampling must be in 1..=16, got {n}");
    }
    let (png_path, exr_path) = output_paths(&a)?;
    let mut scene = a.defines.load(&a.scene)?;
    a.resolution.apply(&mut scene)?;
    let s = &mut scene.raster.settings;
    if let Some(sh) = a.shading {
        s.shading = sh;
    }
    if let Some(m) = a.model {
        s.model = m;
    }
    if let Some(c) = a.clamp {
        s.output = if c {
            OutputMode::Clamp
        } else {
            OutputMode::Scale
        };
    }
    if let Some(n) = a.supersampling {
        s.supersampling = n;
    }
    s.radiometric |= a.radiometric;

    let t0 = Instant::now();
    let rs = raster_scene(&scene, a.area_lights == AreaLightsArg::Point)?;
    let t_build = t0.elapsed();
    if !rs.has_light() {
        let hint = if scene.has_emitters() {
            "area lights do not light the rasterizer; `--area-lights point` stands each in as a point light"
        } else {
            "add a [[light]], or `headlight = true` or an `ambient` under [raster]"
        };
        eprintln!(
            "warning: {}: the rasterizer has no light (no [[light]], headlight or ambient), only emission will show: {hint}",
            a.scene.display()
        );
    }
    let t1 = Instant::now();
    let img = rasterize_frame(&rs, &scene, a.threads.threads)?;
    let t_frame = t1.elapsed();

    let (w, h) = (img.width, img.height);
    let mut channels: Vec<Channel> = rgb_channels("", &img.color, ["R", "G", "B"]).into();
    channels.extend(rgb_channels("raw", &img.raw, ["R", "G", "B"]));
    let provenance = Provenance::of_scene(&scene)?
        .0
        .with("raster", format!("{:?}", scene.raster.settings))
        .with("resolution", format!("{w}x{h}"))
        .with_command();
    write_exr(&exr_path, w, h, channels, &provenance.entries)?;
    write_png(&png_path, w, h, &img.color, 0.0).context("writing the PNG")?;
    let s = &scene.raster.settings;
    println!("wrote {} and {}", png_path.display(), exr_path.display());
    println!(
        "rasterized {w}x{h} ({:?} shading, {:?}, {}x{} supersampling): {} triangles ({} after clipping and culling), {:.2} ms per frame (+{:.2} ms scene setup)",
        s.shading,
        s.model,
        s.supersampling,
        s.supersampling,
        img.triangles,
        img.rasterized,
        t_frame.as_secs_f64() * 1e3,
        t_build.as_secs_f64() * 1e3,
    );
    Ok(())
}
