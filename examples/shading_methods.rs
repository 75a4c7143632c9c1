//! Renders `scenes/shading.toml` with flat, Gouraud and Phong shading (left to
//! right) and writes them side by side to `docs/shading_methods.png`.
//! Top row: the scene as bundled (Lambert materials, diffuse only). Bottom row:
//! the same with a specular term (k_s = 0.5, shi = 40) given to the sphere and
//! the torus through the rasterizer's material inputs, to show how Gouraud
//! shading misses highlights that fall between vertices.
//!
//!   cargo run --release --example shading_methods [OUT.png]

use std::path::PathBuf;

use anyhow::Result;
use glam::Vec3A;
use rendeq::output::write_png;
use rendeq::raster::{FrameOptions, RasterScene, Shading, no_environment, render};
use rendeq::scene::load_scene;

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/shading_methods.png"));
    let mut scene = load_scene(root.join("scenes/shading.toml"))?;
    scene.set_resolution(200, 150)?;
    scene.raster.supersampling = 2;
    let (w, h) = scene.resolution();
    let methods = [Shading::Flat, Shading::Gouraud, Shading::Phong];
    let mut grid = vec![[0.0f32; 3]; (3 * w * 2 * h) as usize];
    for row in 0..2 {
        let mut rs = RasterScene::from_scene(&scene);
        if row == 1 {
            for (m, src) in rs.materials.iter_mut().zip(&scene.materials) {
                if src.name != "floor" {
                    m.ks = Vec3A::splat(0.5);
                    m.shininess = 40.0;
                }
            }
        }
        for (col, &shading) in methods.iter().enumerate() {
            rs.settings.shading = shading;
            let img = render(
                &rs,
                &scene.camera,
                &no_environment,
                &FrameOptions::default(),
            );
            for y in 0..h {
                for x in 0..w {
                    let gx = col as u32 * w + x;
                    let gy = row * h + y;
                    grid[(gy * 3 * w + gx) as usize] = img.color[(y * w + x) as usize];
                }
            }
        }
    }
    write_png(&out, 3 * w, 2 * h, &grid, 0.0)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
