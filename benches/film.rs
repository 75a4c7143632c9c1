//! Film micro-benchmark (divan): what the exact sums cost per sample, with
//! the render loop's access pattern (a row of pixels, each pixel's samples of
//! one pass one after another). Run: `cargo bench --bench film`. Each
//! iteration adds 8 samples to each of 256 pixels, so ns per sample =
//! reported time / 2048.
//!
//! The samples are a render's mix: mostly dim radiance with a rare bright
//! one (a firefly moves a sum's window), albedos in [0, 1], unit normals.

use glam::Vec3A;
use rendeq::film::{Accumulator, PathSample};

const WIDTH: u32 = 256;
const PASS: u64 = 8;

fn main() {
    divan::main();
}

fn samples() -> Vec<PathSample> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..WIDTH as u64 * PASS)
        .map(|i| {
            let firefly = if i % 101 == 0 { 300.0 } else { 1.0 };
            let l = Vec3A::new(u(), u(), u()) * firefly;
            let n = Vec3A::new(u() - 0.5, u(), u() - 0.5).normalize();
            PathSample {
                emitted: Vec3A::ZERO,
                direct: l * 0.7,
                indirect: l * 0.3,
                albedo: Vec3A::new(u(), u(), u()),
                normal: n,
                rays: 3,
                truncated: false,
            }
        })
        .collect()
}

/// `layers`: the light decomposition too; `replicates`: the Sobol sampler's
/// replicate sums (its default).
#[divan::bench(args = [(false, false), (false, true), (true, true)])]
fn add_pass(bencher: divan::Bencher, (layers, replicates): (bool, bool)) {
    let samples = samples();
    let mut film = Accumulator::new(WIDTH, 1, layers, replicates).unwrap();
    let mut first = 0u64;
    bencher.bench_local(|| {
        let mut rows = film.rows_mut();
        let row = &mut rows[0];
        for x in 0..WIDTH as usize {
            for k in 0..PASS {
                let s = &samples[x * PASS as usize + k as usize];
                row.add(x, first + k, s);
            }
        }
        first += PASS;
    });
}
