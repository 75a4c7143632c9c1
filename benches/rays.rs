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
//! median Mrays/s over 5 timings of at least 50 ms each, and the number of
//! hits, which must agree between the two.

mod support;

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use glam::Vec3A;
use rayon::prelude::*;
use rendeq::accel::Accel;
use rendeq::light::LightSet;
use rendeq::scene::load_scene;
use support::{make_rays, scene_path};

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
    let accel = Accel::build(&scene);
    let lights = LightSet::build(&scene);
    let rays = make_rays(&scene, &accel, |o, s| {
        let (sel, u) = (s.next_u32(), s.next_2d());
        lights.sample(o, sel, u).map(|ls| ls.p)
    });
    let closest = |v: &[(Vec3A, Vec3A)]| -> Vec<Ray7> {
        v.iter()
            .map(|(o, d)| [o.x, o.y, o.z, d.x, d.y, d.z, f32::INFINITY])
            .collect()
    };
    let shadow: Vec<Ray7> = rays
        .shadow
        .iter()
        .map(|(o, d, t)| [o.x, o.y, o.z, d.x, d.y, d.z, *t])
        .collect();
    std::fs::create_dir_all(&out).expect("output directory");
    println!(
        "{}: {} primitives; rays in {}",
        scene_file.display(),
        accel.len(),
        out.display()
    );
    for (name, set, is_closest) in [
        ("camera", closest(&rays.camera), true),
        ("bounce", closest(&rays.bounce), true),
        ("shadow", shadow, false),
    ] {
        for (order, set) in [("in_order", set.clone()), ("shuffled", shuffled(&set))] {
            let file = out.join(format!("{name}_{order}.bin"));
            write_rays(&file, &set);
            for threads in [1, 2] {
                let (mrays, hits) = time(&accel, &set, is_closest, threads);
                println!(
                    "rendeq {threads}T {name:<6} {order:<8}: {:>7} rays, {hits:>7} hits, {mrays:>6.2} Mrays/s",
                    set.len()
                );
            }
        }
    }
}

/// The rays in a fixed pseudo-random order (sorted by a hash of their index).
fn shuffled(rays: &[Ray7]) -> Vec<Ray7> {
    let mut keyed: Vec<(u64, Ray7)> = rays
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

/// Median Mrays/s over 5 timings (of at least 50 ms each) and the hit count.
fn time(accel: &Accel, rays: &[Ray7], closest: bool, threads: usize) -> (f64, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let pass = || -> usize {
        pool.install(|| {
            rays.par_chunks(1024)
                .map(|c| {
                    c.iter()
                        .filter(|r| {
                            let o = Vec3A::new(r[0], r[1], r[2]);
                            let d = Vec3A::new(r[3], r[4], r[5]);
                            if closest {
                                accel.intersect(o, d, r[6]).is_some()
                            } else {
                                accel.occluded(o, d, r[6])
                            }
                        })
                        .count()
                })
                .sum()
        })
    };
    let start = Instant::now();
    let hits = pass();
    let reps = (0.05 / start.elapsed().as_secs_f64()).ceil().max(1.0) as usize;
    let mut secs: Vec<f64> = (0..5)
        .map(|_| {
            let s = Instant::now();
            for _ in 0..reps {
                std::hint::black_box(pass());
            }
            s.elapsed().as_secs_f64() / reps as f64
        })
        .collect();
    secs.sort_by(|a, b| a.total_cmp(b));
    (rays.len() as f64 / secs[2] / 1e6, hits)
}
