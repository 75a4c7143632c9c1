//! BVH benchmark: build time, and closest-hit and shadow-ray throughput in
//! Mrays/s on the Cornell box (36 triangles) and a 131k-triangle heightfield,
//! for rendeq's 4-wide BVH (the default), obvhs's 8-wide CWBVH and its binary BVH, on 1 and 2 threads.
//! Figures are medians of 5 runs. Run: `cargo bench --bench bvh`.

mod support;

use glam::Vec3A;
use rayon::prelude::*;
use rendeq::accel::{Accel, BvhKind, default_build_params};
use rendeq::frame::Frame;
use rendeq::sampler::Sampler;
use rendeq::sampling::square_to_cosine_hemisphere;
use rendeq::scene::{Scene, load_scene};
use rendeq::shape::offset_ray_origin;
use support::{median_seconds, scene_path, terrain_scene};

struct Rays {
    camera: Vec<(Vec3A, Vec3A)>,
    bounce: Vec<(Vec3A, Vec3A)>,
    /// origin, unit direction, distance
    shadow: Vec<(Vec3A, Vec3A, f32)>,
}

/// Camera rays through every pixel; cosine-distributed bounce rays from their
/// hits; shadow rays from the hits to a point 1000 units up, (almost) all unoccluded on
/// the terrain, to the light on the Cornell box.
fn make_rays(scene: &Scene, accel: &Accel, target: impl Fn(&mut Sampler) -> Vec3A) -> Rays {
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
                let to = target(&mut s) - o;
                let dist = to.length();
                shadow.push((o, to / dist, dist * (1.0 - 1e-4)));
            }
        }
    }
    Rays {
        camera,
        bounce,
        shadow,
    }
}

fn mrays(n: usize, secs: f64) -> f64 {
    n as f64 / secs / 1e6
}

fn bench_scene(name: &str, scene: &Scene, target: impl Fn(&mut Sampler) -> Vec3A + Copy) {
    for kind in BvhKind::ALL {
        let build = median_seconds(5, || {
            std::hint::black_box(Accel::build_with(scene, kind, default_build_params()));
        });
        let accel = Accel::build_with(scene, kind, default_build_params());
        let rays = make_rays(scene, &accel, target);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let closest = |r: &[(Vec3A, Vec3A)]| {
                median_seconds(5, || {
                    let hits: usize = pool.install(|| {
                        r.par_chunks(1024)
                            .map(|c| {
                                c.iter()
                                    .filter(|(o, d)| {
                                        accel.intersect(*o, *d, f32::INFINITY).is_some()
                                    })
                                    .count()
                            })
                            .sum()
                    });
                    std::hint::black_box(hits);
                })
            };
            let cam = closest(&rays.camera);
            let bounce = closest(&rays.bounce);
            let shadow = median_seconds(5, || {
                let occ: usize = pool.install(|| {
                    rays.shadow
                        .par_chunks(1024)
                        .map(|c| {
                            c.iter()
                                .filter(|(o, d, t)| accel.occluded(*o, *d, *t))
                                .count()
                        })
                        .sum()
                });
                std::hint::black_box(occ);
            });
            println!(
                "{name:<10} {:>7} tris  {kind:<6?}  build {:>8.2} ms  {threads} thread(s): camera {:>6.2}  bounce {:>6.2}  shadow {:>6.2} Mrays/s",
                accel.len(),
                build * 1e3,
                mrays(rays.camera.len(), cam),
                mrays(rays.bounce.len(), bounce),
                mrays(rays.shadow.len(), shadow),
            );
        }
    }
}

fn main() {
    println!("median of 5 runs; closest-hit for camera and bounce rays, any-hit for shadow rays");
    let cornell = load_scene(scene_path("cornell.toml")).expect("cornell scene");
    bench_scene("cornell", &cornell, |s| {
        let u = s.next_2d();
        Vec3A::new(213.0 + 130.0 * u.x, 548.7, 227.0 + 105.0 * u.y)
    });
    let terrain = terrain_scene(256);
    bench_scene("terrain", &terrain, |_| Vec3A::new(300.0, 1000.0, 200.0));
}
