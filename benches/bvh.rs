//! BVH benchmark: build time, and closest-hit and shadow-ray throughput in
//! Mrays/s on the Cornell box (32 triangles) and a 131k-triangle heightfield,
//! for every [`BvhKind`] (rendeq's 8- and 4-wide BVHs from either binary tree),
//! on 1 and 2 threads. The kinds are timed in
//! interleaved rounds and compared by paired ratios, since the host's speed
//! drifts by more than the differences. Run: `cargo bench --bench bvh`.

mod support;

use glam::Vec3A;
use rendeq::accel::{Accel, BvhKind};
use rendeq::sampler::Sampler;
use rendeq::scene::{Scene, load_scene};

use support::{make_rays, median, median_seconds, reps_for, scene_path, terrain_scene, time_rays};

fn mrays(n: usize, secs: f64) -> f64 {
    n as f64 / secs / 1e6
}

/// Every [`BvhKind`] on one scene: build time (median of 5), then
/// [`ROUNDS`] rounds in which each kind traces the same rays in turn
/// (rotating the order), so that the host's drift hits all kinds alike; prints
/// each kind's median Mrays/s and its median ratio to the first kind's in
/// the same round.
fn bench_scene(
    name: &str,
    scene: &Scene,
    target: impl Fn(Vec3A, &mut Sampler) -> Option<Vec3A> + Copy,
) {
    let built: Vec<(BvhKind, f64, Accel)> = BvhKind::ALL
        .iter()
        .map(|&kind| {
            let build = median_seconds(5, || {
                std::hint::black_box(Accel::build_with(scene, kind));
            });
            (kind, build, Accel::build_with(scene, kind))
        })
        .collect();
    let rays = make_rays(scene, &built[0].2, target);
    let counts = [rays.camera.len(), rays.bounce.len(), rays.shadow.len()];
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let k = built.len();
        // passes per timing: at least 50 ms for each ray set, so that
        // scheduling noise does not dominate the small scene
        let reps = reps_for(&built[0].2, &rays, &pool);
        // secs[round][kind][ray set]
        let mut secs = vec![vec![[0.0; 3]; k]; ROUNDS];
        for (round, row) in secs.iter_mut().enumerate() {
            for i in 0..k {
                let j = (round + i) % k;
                row[j] = time_rays(&built[j].2, &rays, &pool, reps);
            }
        }
        for (j, (kind, build, accel)) in built.iter().enumerate() {
            let rate = |set: usize| {
                let m = median((0..ROUNDS).map(|r| secs[r][j][set]).collect());
                let ratio = median(
                    (0..ROUNDS)
                        .map(|r| secs[r][0][set] / secs[r][j][set])
                        .collect(),
                );
                (mrays(counts[set], m), ratio)
            };
            let [(c, cr), (b, br), (s, sr)] = [rate(0), rate(1), rate(2)];
            println!(
                "{name:<8} {:>6} tris  {kind:<8?}  build {:>7.2} ms  {threads}T: camera {c:>6.2} ({cr:.2}x)  bounce {b:>6.2} ({br:.2}x)  shadow {s:>6.2} ({sr:.2}x) Mrays/s",
                accel.len(),
                build * 1e3,
            );
        }
    }
}

/// Rounds of the interleaved ray timings.
const ROUNDS: usize = 7;

fn main() {
    println!(
        "closest-hit for camera and bounce rays, any-hit for shadow rays; median Mrays/s over {ROUNDS} interleaved rounds, (ratio to Auto's in the same round, median)"
    );
    let cornell = load_scene(scene_path("cornell.toml")).expect("cornell scene");
    bench_scene("cornell", &cornell, |_, s| {
        let u = s.next_2d();
        Some(Vec3A::new(213.0 + 130.0 * u.x, 548.7, 227.0 + 105.0 * u.y))
    });
    let terrain = terrain_scene(256);
    bench_scene("terrain", &terrain, |_, _| {
        Some(Vec3A::new(300.0, 1000.0, 200.0))
    });
}
