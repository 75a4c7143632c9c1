//! Renders `scenes/shading.toml` with flat, Gouraud and Phong shading (left to
//! right, 2 x 2 supersampling) and writes them side by side to
//! `docs/shading_methods.png`.
//!
//!   cargo run --release --example shading_methods [OUT.png]

use std::path::PathBuf;

use anyhow::Result;
use rendeq::image_io::write_png;
use rendeq::raster::{DrawOptions, RasterScene, ShadingMethod, no_environment, rasterize};
use rendeq::scene::load_scene;

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/shading_methods.png"));
    let mut scene = load_scene(root.join("scenes/shading.toml"))?;
    scene.set_resolution(240, 180)?;
    scene.raster.settings.supersampling = 2;
    let (w, h) = scene.resolution();
    let mut rs = RasterScene::from_scene(&scene)?;
    let mut strip = vec![[0.0f32; 3]; (3 * w * h) as usize];
    for (col, shading) in [
        ShadingMethod::Flat,
        ShadingMethod::Gouraud,
        ShadingMethod::Phong,
    ]
    .into_iter()
    .enumerate()
    {
        rs.settings.shading = shading;
        let img = rasterize(&rs, &scene.camera, &no_environment, &DrawOptions::default());
        for y in 0..h {
            for x in 0..w {
                strip[(y * 3 * w + col as u32 * w + x) as usize] = img.color[(y * w + x) as usize];
            }
        }
    }
    write_png(&out, 3 * w, h, &strip, 0.0)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
