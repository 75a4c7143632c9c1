//! Traversal alone, side by side with Embree (through Mitsuba 3) on the same
//! rays: the camera, bounce and shadow rays of `cargo bench --bench bvh`,
//! for any scene, in pixel order and shuffled (a shuffled set is incoherent
//! from ray to ray, as the deeper bounces of a path tracer are).
//!
//! ```sh
//! cargo bench --bench rays -- SCENE.toml OUTDIR   # writes OUTDIR/*.bin, times rendeq
//! python3 benches/peers/mitsuba_rays.py SCENE.toml OUTDIR   # times Embree on them
//! ```
//!
//! Without arguments: the Cornell box, into `target/rays`. Each file holds
//! one ray per 7 little-endian f32: origin, unit direction, tmax (infinite
//! for closest-hit rays; shadow rays stop short of their light point, which
//! the scene's own light sampling picks). rendeq's figure includes its hit
//! record (position, normals, uv, material); Mitsuba's is
//! `ray_intersect_preliminary` (t, primitive, uv) and `ray_test`. Printed:
//! median Mrays/s over 5 timings of at least 50 ms per set, and the number
//! of hits, which must agree between the two.

mod support;

use std::io::Write;
use std::path::PathBuf;

use glam::Vec3A;
use rendeq::light::ShadowEnd;
use rendeq::prepared::PreparedScene;
use rendeq::scene::load_scene;
use support::{make_rays, median, reps_for, scene_path, time_rays, trace};

/// One ray: origin, direction, tmax.
type Ray7 = [f32; 7];

fn main() {
    // cargo bench passes flags such as --bench; the rest are ours
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let scene_file = args
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| scene_path("cornell.toml"));
    let out = args.get(1).map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("target")
            .join("rays")
    });
    let scene = load_scene(&scene_file).unwrap_or_else(|e| panic!("{e:#}"));
    let prepared = PreparedScene::new(&scene);
    let (accel, lights) = (&prepared.accel, &prepared.lights);
    let rays = make_rays(&scene, accel, |o, s| {
        let (sel, u) = (s.next_u32(), s.next_2d_u32());
        lights.sample(o, sel, u).and_then(|ls| match ls.end {
            ShadowEnd::Point { p, .. } => Some(p),
            ShadowEnd::Infinity => None,
        })
    });
    std::fs::create_dir_all(&out).expect("output directory");
    println!(
        "{}: {} primitives; rays in {}",
        scene_file.display(),
        accel.len(),
        out.display()
    );
    let names = ["camera", "bounce", "shadow"];
    for (order, rays) in [("in_order", rays.clone()), ("shuffled", rays.shuffled())] {
        let files: [Vec<Ray7>; 3] = [
            rays.camera
                .iter()
                .map(|&(o, d)| ray7(o, d, f32::INFINITY))
                .collect(),
            rays.bounce
                .iter()
                .map(|&(o, d)| ray7(o, d, f32::INFINITY))
                .collect(),
            rays.shadow.iter().map(|&(o, d, t)| ray7(o, d, t)).collect(),
        ];
        for (name, set) in names.iter().zip(&files) {
            write_rays(&out.join(format!("{name}_{order}.bin")), set);
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let reps = reps_for(accel, &rays, &pool);
            let timings: Vec<[f64; 3]> = (0..5)
                .map(|_| time_rays(accel, &rays, &pool, reps))
                .collect();
            for (set, name) in names.iter().enumerate() {
                let hits = trace(accel, &rays, set, &pool);
                let secs = median(timings.iter().map(|t| t[set]).collect());
                println!(
                    "rendeq {threads}T {name:<6} {order:<8}: {:>7} rays, {hits:>7} hits, {:>6.2} Mrays/s",
                    files[set].len(),
                    files[set].len() as f64 / secs / 1e6
                );
            }
        }
    }
}

fn ray7(o: Vec3A, d: Vec3A, tmax: f32) -> Ray7 {
    [o.x, o.y, o.z, d.x, d.y, d.z, tmax]
}

/// Written whole or not at all: to a temporary file, then renamed.
fn write_rays(path: &std::path::Path, rays: &[Ray7]) {
    let bytes: Vec<u8> = rays
        .as_flattened()
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let tmp = path.with_extension("bin.tmp");
    std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(&bytes))
        .and_then(|_| std::fs::rename(&tmp, path))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}
