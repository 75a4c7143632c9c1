//! The files of a comparison: every image as a PNG with an EXR beside it, the
//! layered `path_traced.exr`, two SVG plots, `metrics.json`, `summary.md` and
//! a self-contained `report.html` (no scripts, no external resources; images
//! beside it, plots inline), all written atomically.
//!
//! `images` makes the images of the planes `compare` computed, `plots.rs`
//! the plots, `pages.rs` the two pages; this module writes the files.

mod images;
mod pages;
mod plots;

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use glam::DVec3;

pub(crate) use images::{AmbientImages, ImageSet, LightImages, MainImages, images};

use super::analysis::{lum, to_plane};
use super::{Comparison, Image, ImageKind};
use crate::falsecolor::signed_map_with_bar;
use crate::film::film_channels;
use crate::image_io::{Channel, write_atomically, write_exr, write_png, write_rgb8_png};

/// An RGB triple as the captions and tables print it.
fn v3(c: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", c[0], c[1], c[2])
}

fn rgb_channels(prefix: &str, v: &[DVec3]) -> [Channel; 3] {
    ["R", "G", "B"].map(|c| {
        let k = match c {
            "R" => 0,
            "G" => 1,
            _ => 2,
        };
        (
            format!("{prefix}{c}"),
            v.iter().map(|p| p[k] as f32).collect(),
        )
    })
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomically(path, |tmp| Ok(std::fs::write(tmp, text)?))
}

fn write_image(dir: &Path, c: &Comparison, img: &Image) -> Result<[PathBuf; 2]> {
    let (w, h) = (c.metrics.width, c.metrics.height);
    let png = dir.join(format!("{}.png", img.stem));
    let exr = dir.join(format!("{}.exr", img.stem));
    let mut channels: Vec<Channel> = if img.stem == "path_traced" {
        film_channels(&c.film, true)
    } else {
        let mut ch: Vec<Channel> = rgb_channels("", &img.rgb).into();
        if let Some(v) = &img.variance {
            ch.extend(rgb_channels("variance.", v));
        }
        ch
    };
    match img.kind {
        ImageKind::Radiance => write_png(&png, w, h, &to_plane(&img.rgb), c.metrics.exposure)?,
        ImageKind::Reflectance => write_png(&png, w, h, &to_plane(&img.rgb), 0.0)?,
        ImageKind::Signed => {
            let l: Vec<f64> = img.rgb.iter().map(|p| lum(*p)).collect();
            channels.push(("Y".into(), l.iter().map(|v| *v as f32).collect()));
            let (bw, bh, bytes) = signed_map_with_bar(&l, w, img.range);
            write_rgb8_png(&png, bw, bh, &bytes)?;
        }
    }
    write_exr(&exr, w, h, channels, &c.provenance.entries)?;
    Ok([png, exr])
}

/// Writes every file of `c` into `dir` (created if needed); returns their paths.
pub fn write(dir: &Path, c: &Comparison) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow!("cannot create {}: {e}", dir.display()))?;
    let mut files = Vec::new();
    for img in &c.images {
        files.extend(write_image(dir, c, img)?);
    }
    let plots = plots::plots(&c.metrics)?;
    for (stem, _, svg) in &plots {
        let p = dir.join(format!("{stem}.svg"));
        write_text(&p, svg)?;
        files.push(p);
    }
    let json = serde_json::to_string_pretty(&c.metrics)?;
    for (name, text) in [
        ("metrics.json", json),
        ("summary.md", pages::markdown(c, &plots)),
        ("report.html", pages::html(c, &plots)),
    ] {
        let p = dir.join(name);
        write_text(&p, &text)?;
        files.push(p);
    }
    Ok(files)
}
