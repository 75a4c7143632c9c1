//! Shared benchmark helpers: timing with medians, and the generated test mesh.
#![allow(dead_code)]

use std::time::Instant;

use glam::{Vec2, Vec3, Vec3A};
use rayon::prelude::*;
use rendeq::accel::Accel;
use rendeq::frame::Frame;
use rendeq::sampler::Sampler;
use rendeq::scene::{Mesh, Scene, parse_scene};
use rendeq::shape::offset_ray_origin;
use rendeq::warp::square_to_cosine_hemisphere;

/// Median wall time in seconds of `runs` calls of `f` (after one warm-up call).
pub fn median_seconds(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(|a, b| a.total_cmp(b));
    t[t.len() / 2]
}

/// Ray sets for traversal benchmarks.
#[derive(Clone)]
pub struct Rays {
    /// origin, unit direction
    pub camera: Vec<(Vec3A, Vec3A)>,
    pub bounce: Vec<(Vec3A, Vec3A)>,
    /// origin, unit direction, distance
    pub shadow: Vec<(Vec3A, Vec3A, f32)>,
}

/// Camera rays through every pixel centre; from each camera hit, a
/// cosine-distributed bounce ray and a shadow ray to `target(origin,
/// sampler)` (none where it gives none), stopping just short of the target.
pub fn make_rays(
    scene: &Scene,
    accel: &Accel,
    target: impl Fn(Vec3A, &mut Sampler) -> Option<Vec3A>,
) -> Rays {
    let cam = &scene.camera;
    let (mut camera, mut bounce, mut shadow) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..cam.height {
        for x in 0..cam.width {
            let mut s = Sampler::new(1, (y * cam.width + x) as u64, 0);
            let d = cam.direction(x as f32 + 0.5, y as f32 + 0.5);
            camera.push((cam.position, d));
            if let Some(h) = accel.intersect(cam.position, d, f32::INFINITY) {
                let n = if h.ng.dot(d) < 0.0 { h.ng } else { -h.ng };
                let o = offset_ray_origin(h.p, n);
                bounce.push((
                    o,
                    Frame::from_normal(n).to_world(square_to_cosine_hemisphere(s.next_2d())),
                ));
                if let Some(t) = target(o, &mut s) {
                    let to = t - o;
                    let dist = to.length();
                    shadow.push((o, to / dist, dist * (1.0 - 1e-4)));
                }
            }
        }
    }
    Rays {
        camera,
        bounce,
        shadow,
    }
}

impl Rays {
    /// The same rays, each set in a fixed pseudo-random order: incoherent from
    /// ray to ray, as a path tracer's deeper bounces are.
    pub fn shuffled(&self) -> Rays {
        fn shuffle<T: Copy>(v: &[T]) -> Vec<T> {
            let mut keyed: Vec<(u64, T)> = v
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    (
                        (i as u64)
                            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
                            .rotate_left(29),
                        *r,
                    )
                })
                .collect();
            keyed.sort_by_key(|k| k.0);
            keyed.into_iter().map(|k| k.1).collect()
        }
        Rays {
            camera: shuffle(&self.camera),
            bounce: shuffle(&self.bounce),
            shadow: shuffle(&self.shadow),
        }
    }
}

/// One pass of ray set `set` (0 camera, 1 bounce: closest hit; 2 shadow:
/// any hit) through `accel` on `pool`: its hits.
pub fn trace(accel: &Accel, rays: &Rays, set: usize, pool: &rayon::ThreadPool) -> usize {
    let closest = |r: &[(Vec3A, Vec3A)]| -> usize {
        r.par_chunks(1024)
            .map(|c| {
                c.iter()
                    .filter(|(o, d)| accel.intersect(*o, *d, f32::INFINITY).is_some())
                    .count()
            })
            .sum()
    };
    pool.install(|| match set {
        0 => closest(&rays.camera),
        1 => closest(&rays.bounce),
        _ => rays
            .shadow
            .par_chunks(1024)
            .map(|c| {
                c.iter()
                    .filter(|(o, d, t)| accel.occluded(*o, *d, *t))
                    .count()
            })
            .sum(),
    })
}

/// Seconds per pass of each ray set through `accel`, over `reps` passes.
pub fn time_rays(accel: &Accel, rays: &Rays, pool: &rayon::ThreadPool, reps: usize) -> [f64; 3] {
    [0, 1, 2].map(|set| {
        let s = Instant::now();
        for _ in 0..reps {
            std::hint::black_box(trace(accel, rays, set, pool));
        }
        s.elapsed().as_secs_f64() / reps as f64
    })
}

/// Passes per timing so that each ray set takes at least 50 ms (scheduling
/// noise would dominate a small scene's single pass).
pub fn reps_for(accel: &Accel, rays: &Rays, pool: &rayon::ThreadPool) -> usize {
    let one = time_rays(accel, rays, pool, 1);
    (0.05 / one.iter().copied().fold(f64::INFINITY, f64::min))
        .ceil()
        .max(1.0) as usize
}

pub fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(|a, b| a.total_cmp(b));
    x[x.len() / 2]
}

pub fn scene_path(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// A rolling heightfield of `2 n^2` triangles over [-1, 1]^2 (n = 256: 131,072
/// triangles), lit by nothing; camera above it looking down at an angle.
pub fn terrain_scene(n: u32) -> Scene {
    let text = r#"
[camera]
position = [0, 1.2, -1.8]
look_at = [0, 0, 0]
fov = 60
resolution = [256, 256]
[[material]]
name = "ground"
type = "lambert"
albedo = [0.5, 0.5, 0.5]
"#;
    let mut scene = parse_scene(text, "terrain.toml".as_ref(), ".".as_ref()).expect("valid scene");
    let h = |x: f32, z: f32| {
        0.08 * (7.0 * x).sin() * (5.0 * z).cos() + 0.03 * (23.0 * x + 11.0 * z).sin()
    };
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
            let (x, z) = (2.0 * u - 1.0, 2.0 * v - 1.0);
            positions.push(Vec3::new(x, h(x, z), z));
            uvs.push(Vec2::new(u, v));
        }
    }
    let mut indices = Vec::new();
    let idx = |i: u32, j: u32| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            indices.push([idx(i, j), idx(i, j + 1), idx(i + 1, j)]);
            indices.push([idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1)]);
        }
    }
    scene.meshes.push(Mesh {
        name: "terrain".into(),
        positions,
        normals: Vec::new(),
        uvs,
        indices,
        material: 0,
        to_world: glam::Affine3A::IDENTITY,
    });
    scene
}

/// `mesh` with every triangle split into 4^levels by repeated midpoint
/// subdivision (same surface; vertices are not shared, normals and uvs dropped).
pub fn subdivide(mesh: &Mesh, levels: u32) -> Mesh {
    let mut tris: Vec<[Vec3; 3]> = mesh
        .indices
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize]))
        .collect();
    for _ in 0..levels {
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = ((a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0);
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    Mesh {
        name: format!("{} subdivided", mesh.name),
        positions: tris.iter().flatten().copied().collect(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: (0..tris.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect(),
        material: mesh.material,
        to_world: mesh.to_world,
    }
}
