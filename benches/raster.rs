//! Rasterizer frame rate at 512x512, Phong shading (per-pixel Blinn-Phong):
//! the Cornell box (32 triangles, lit by a point light under the lamp plus
//! the lamp's own emission) and a generated heightfield of 130 050 triangles
//! (256 x 256 vertices) under a point and a directional light.
//!
//!   cargo bench --bench raster
//!
//! Prints the median frame time of repeated frames (after two warm-up frames)
//! and frames per second, with one worker thread and with all of them.

use std::path::Path;
use std::time::{Duration, Instant};

use glam::{Affine3A, Vec2, Vec3A};
use rendeq::light::punctual::{PunctualKind, PunctualLight};
use rendeq::raster::{DrawOptions, RasterScene, ShadingMethod, no_environment, rasterize};
use rendeq::scene::{Mesh, Scene, load_scene};

fn point(position: Vec3A, intensity: f32) -> PunctualLight {
    PunctualLight {
        kind: PunctualKind::Point {
            position,
            attenuation: [0.0, 0.0, 1.0],
        },
        intensity: Vec3A::splat(intensity),
    }
}

fn cornell() -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = load_scene(root.join("scenes/cornell.toml")).expect("cornell scene");
    s.punctual_lights
        .push(point(Vec3A::new(278.0, 500.0, 279.0), 60_000.0));
    s
}

/// A 256 x 256 vertex heightfield of sines over [-2, 2]^2 with analytic normals.
fn heightfield() -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = load_scene(root.join("scenes/shading.toml")).expect("shading scene");
    let n = 256usize;
    let h = |x: f32, z: f32| 0.15 * (3.0 * x).sin() * (2.0 * z).cos();
    let mut positions = Vec::with_capacity(n * n);
    let mut normals = Vec::with_capacity(n * n);
    let mut uvs = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
            let (x, z) = (-2.0 + 4.0 * u, 2.0 - 4.0 * v);
            positions.push(glam::Vec3::new(x, h(x, z), z));
            let dx = 0.45 * (3.0 * x).cos() * (2.0 * z).cos();
            let dz = -0.3 * (3.0 * x).sin() * (2.0 * z).sin();
            normals.push(glam::Vec3::new(-dx, 1.0, -dz).normalize());
            uvs.push(Vec2::new(u, v));
        }
    }
    let mut indices = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32 + 1, a + n as u32);
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    s.meshes = vec![Mesh {
        name: "heightfield".into(),
        positions,
        normals,
        uvs,
        indices,
        material: 2,
        to_world: Affine3A::IDENTITY,
    }];
    s.spheres.clear();
    s.punctual_lights = vec![
        point(Vec3A::new(0.5, 1.2, 0.8), 2.0),
        PunctualLight {
            kind: PunctualKind::Directional {
                direction: Vec3A::new(-0.3, -1.0, -0.4).normalize(),
            },
            intensity: Vec3A::splat(0.6),
        },
    ];
    s
}

fn bench(name: &str, mut scene: Scene) {
    scene.set_resolution(512, 512).unwrap();
    scene.raster.settings.shading = ShadingMethod::Phong;
    let t = Instant::now();
    let rs = RasterScene::from_scene(&scene).expect("raster scene");
    let setup = t.elapsed();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, cores] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let frame = || {
            let t = Instant::now();
            let img = pool.install(|| {
                rasterize(&rs, &scene.camera, &no_environment, &DrawOptions::default())
            });
            std::hint::black_box(&img);
            t.elapsed()
        };
        frame();
        frame();
        let mut times: Vec<Duration> = Vec::new();
        let start = Instant::now();
        while times.len() < 5 || (start.elapsed() < Duration::from_secs(3) && times.len() < 200) {
            times.push(frame());
        }
        times.sort();
        let median = times[times.len() / 2];
        println!(
            "{name:<12} {:>7} triangles  512x512 Phong  {threads} thread(s): median {:7.2} ms/frame = {:6.1} fps  ({} frames; scene setup {:.1} ms)",
            rs.triangle_count(),
            median.as_secs_f64() * 1e3,
            1.0 / median.as_secs_f64(),
            times.len(),
            setup.as_secs_f64() * 1e3,
        );
        if threads == cores {
            break;
        }
    }
}

fn main() {
    // `cargo test --benches` passes --bench-less flags; run only under `cargo bench`
    if std::env::args().any(|a| a == "--test") {
        return;
    }
    bench("cornell", cornell());
    bench("heightfield", heightfield());
}
