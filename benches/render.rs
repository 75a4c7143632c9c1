//! Render throughput: the Cornell box at 256x256, max_depth -1 (unlimited,
//! Russian roulette), MIS, on 1 and 2 threads; median of 5 runs of 16 spp.
//! Then the same with the light split into 32,768 triangles (a many-light
//! case for light selection). Prints samples/s and rays/s. Run: `cargo bench --bench render`.
//! `RENDEQ_BENCH_SPP` changes the spp per run.

mod support;

use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::scene::{Scene, load_scene};
use support::{scene_path, subdivide};

fn main() {
    let mut scene = load_scene(scene_path("cornell.toml")).expect("cornell scene");
    scene.set_resolution(256, 256).unwrap();
    scene.render.max_depth = -1;
    scene.render.spp = std::env::var("RENDEQ_BENCH_SPP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16);
    bench("cornell", &scene);

    // the same box with its light split into 2 x 4^7 = 32,768 emissive
    // triangles: light selection must not grow with the number of emitters
    let light = scene
        .meshes
        .iter()
        .position(|m| scene.materials[m.material as usize].is_emissive())
        .expect("the Cornell box has a light");
    scene.meshes[light] = subdivide(&scene.meshes[light], 7);
    bench("cornell, light of 32768 triangles", &scene);
}

fn bench(name: &str, scene: &Scene) {
    for threads in [1, 2] {
        let opts = RenderOptions {
            threads: Some(threads),
            progress: false,
            stop: None,
        };
        let mut runs: Vec<_> = (0..5)
            .map(|_| path_trace_scene(scene, &opts).expect("render").1)
            .collect();
        runs.sort_by_key(|r| r.wall);
        let m = &runs[runs.len() / 2];
        println!(
            "{name} 256x256 spp {} max_depth -1, {threads} thread(s): median {:.3} s  {:.3} M samples/s  {:.2} M rays/s  ({:.2} rays/sample)",
            scene.render.spp,
            m.wall.as_secs_f64(),
            m.samples_per_second() / 1e6,
            m.rays_per_second() / 1e6,
            m.rays as f64 / m.samples as f64
        );
    }
}
