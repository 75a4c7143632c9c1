//! `rendeq bench`: a fixed suite of bundled scenes rendered at fixed
//! settings, with what a user benchmarking on a small machine compares:
//! speed (samples/s, rays/s, time per sample), noise (variance per sample,
//! from the film's own Welford statistics) and their product, the
//! efficiency 1 / (variance of one render x its time) of Veach's thesis
//! (1997, §2.4.2: the efficiency of an estimator is 1 / (σ² T)). Loading,
//! BVH build and memory are reported per scene, so that large meshes show
//! where their time goes. The table and the JSON keys are documented in
//! `docs/guide/command-line.md#rendeq-bench`, and kept stable.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::parallel::with_threads;
use crate::prepared::PreparedScene;
use crate::render::{RenderOptions, path_trace};
use crate::sampler::SamplerKind;
use crate::scene::load_scene;
use crate::settings::{IntegratorKind, Strategy};

/// One scene of the suite: its file under `scenes/` and its samples per pixel.
#[derive(Debug, Clone, Copy)]
pub struct SuiteScene {
    pub name: &'static str,
    pub file: &'static str,
    pub spp: u32,
    /// Samples per pixel with `--quick`.
    pub quick_spp: u32,
}

/// The suite: the Cornell box, the box with a real mesh of 138,902
/// triangles, a real mesh with vertex normals under the lat-long sky, the
/// cubemap environment, the Phong spheres, a textured scan, and 1,111,216
/// triangles.
pub const SUITE: [SuiteScene; 7] = [
    SuiteScene {
        name: "cornell",
        file: "cornell.toml",
        spp: 64,
        quick_spp: 8,
    },
    SuiteScene {
        name: "cornell_bunnies",
        file: "bench/cornell_bunnies.toml",
        spp: 64,
        quick_spp: 8,
    },
    SuiteScene {
        name: "bunny_sky",
        file: "bench/bunny_sky.toml",
        spp: 64,
        quick_spp: 8,
    },
    SuiteScene {
        name: "environment_cubemap",
        file: "environment_cubemap.toml",
        spp: 64,
        quick_spp: 8,
    },
    SuiteScene {
        name: "phong_spheres",
        file: "phong_spheres.toml",
        spp: 64,
        quick_spp: 8,
    },
    SuiteScene {
        name: "spot_sky",
        file: "bench/spot_sky.toml",
        spp: 64,
        quick_spp: 8,
    },
    SuiteScene {
        name: "bunnies_million",
        file: "bench/bunnies_million.toml",
        spp: 16,
        quick_spp: 2,
    },
];

/// The machine and build a report was measured on.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo.
    pub cpu: String,
    pub threads: usize,
    /// The BVH's width and the instructions of its node test.
    pub simd: String,
    /// The git commit rendeq was built from (`unknown` outside a checkout).
    pub commit: String,
    pub version: String,
}

/// What one scene measured.
#[derive(Debug, Clone, Serialize)]
pub struct SceneResult {
    pub name: String,
    pub file: String,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub triangles: usize,
    /// Reading and checking the scene file and what it loads (s).
    pub load_seconds: f64,
    /// Building the BVH and the light set (s).
    pub build_seconds: f64,
    /// The render itself (s).
    pub render_seconds: f64,
    pub samples_per_second: f64,
    pub rays_per_second: f64,
    /// Render wall time per camera sample (ns).
    pub ns_per_sample: f64,
    /// spp times the film's variance of each pixel's mean, averaged over
    /// pixels and channels: for independent samples the variance of one
    /// sample's radiance, for the Sobol sampler its equivalent (what one
    /// independent sample would need to match the render).
    pub variance_per_sample: f64,
    /// 1 / (variance of the render's pixel means x render time), in 1/s.
    pub efficiency: f64,
    /// Bytes the BVH holds per triangle.
    pub bvh_bytes_per_triangle: f64,
    pub image_mean: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub machine: Machine,
    pub quick: bool,
    pub scenes: Vec<SceneResult>,
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Renders each of `scenes` (from `dir`) with MIS and the independent
/// sampler at its fixed spp, on `threads` workers; `say` gets a line per scene.
/// The variance of one render's pixel means, averaged over pixels and
/// channels: the film's own estimate (the replicates' spread for the Sobol
/// sampler, whose samples' spread would overstate it).
fn variance_of_render(film: &crate::film::Film) -> f64 {
    film.pixels
        .iter()
        .map(|p| p.beauty.variance.element_sum() / 3.0)
        .sum::<f64>()
        / film.pixels.len() as f64
}

pub fn run(
    dir: &Path,
    scenes: &[SuiteScene],
    quick: bool,
    threads: Option<usize>,
    say: impl Fn(&str),
) -> Result<Report> {
    let mut results = Vec::new();
    let mut simd = String::new();
    for s in scenes {
        let path = dir.join(s.file);
        let t = Instant::now();
        let mut scene = load_scene(&path).with_context(|| format!("bench scene {}", s.name))?;
        let load_seconds = t.elapsed().as_secs_f64();
        scene.render.spp = if quick { s.quick_spp } else { s.spp };
        scene.render.seed = 0;
        scene.render.sampler = SamplerKind::Independent;
        scene.render.strategy = Strategy::Mis;
        scene.render.integrator = IntegratorKind::Path;
        scene.render.layers = false;
        say(&format!(
            "{}: {} triangles, {} spp",
            s.name,
            scene.triangle_count(),
            scene.render.spp
        ));
        let t = Instant::now();
        let prepared = with_threads(threads, || PreparedScene::new(&scene))?;
        let build_seconds = t.elapsed().as_secs_f64();
        simd = prepared.accel.kind_name().to_string();
        let opts = RenderOptions {
            threads,
            progress: false,
            stop: None,
        };
        let (film, stats) = path_trace(&prepared, &opts)?;
        let render_seconds = stats.wall.as_secs_f64();
        let variance_of_render = variance_of_render(&film);
        let variance_per_sample = variance_of_render * scene.render.spp as f64;
        let triangles = scene.triangle_count();
        results.push(SceneResult {
            name: s.name.into(),
            file: s.file.into(),
            width: film.width,
            height: film.height,
            spp: scene.render.spp,
            triangles,
            load_seconds,
            build_seconds,
            render_seconds,
            samples_per_second: stats.samples_per_second(),
            rays_per_second: stats.rays_per_second(),
            ns_per_sample: render_seconds * 1e9 / stats.samples.max(1) as f64,
            variance_per_sample,
            efficiency: 1.0 / (variance_of_render * render_seconds),
            bvh_bytes_per_triangle: prepared.accel.memory_bytes() as f64 / triangles.max(1) as f64,
            image_mean: film.image_mean().to_array(),
        });
    }
    Ok(Report {
        machine: Machine {
            cpu: cpu_model(),
            threads: threads.unwrap_or_else(rayon::current_num_threads),
            simd,
            commit: env!("RENDEQ_COMMIT").into(),
            version: env!("CARGO_PKG_VERSION").into(),
        },
        quick,
        scenes: results,
    })
}

/// What the table's columns that are not plain counts or seconds mean, one
/// line each under the table, so that it reads without the docs.
const LEGEND: &[&str] = &[
    "load s, build s, render s: seconds to read the scene and its files, to build the BVH and lights, to render",
    "Msample/s, Mrays/s: millions of camera samples, and of camera, bounce and shadow rays, per second",
    "ns/smp: render wall time per camera sample, in nanoseconds",
    "var/sample L²: spp x the variance of the pixel mean, in L², averaged over pixels and channels (for independent samples the variance of one sample's radiance)",
    "efficiency 1/s: 1 / (variance of the pixel mean x render s), Veach's 1/(σ² T); higher is better",
    "B/tri: BVH bytes per triangle",
];

/// Where the suite is compared with other renderers.
const PEERS: &str =
    "Peers (Mitsuba 3, Cycles) side by side: benches/peers/suite.py (docs/performance.md)";

impl Report {
    /// The human-readable table `rendeq bench` prints: machine facts, the
    /// columns with their units, then the legend and the peers' pointer.
    pub fn table(&self) -> String {
        let m = &self.machine;
        let mut out = format!(
            "rendeq {} (commit {}) on {}, {} thread(s), {}{}\n",
            m.version,
            m.commit,
            m.cpu,
            m.threads,
            m.simd,
            if self.quick { ", --quick" } else { "" }
        );
        out += &format!(
            "{:<20} {:>9} {:>4} {:>7} {:>7} {:>8} {:>9} {:>8} {:>8} {:>13} {:>14} {:>6}\n",
            "scene",
            "triangles",
            "spp",
            "load s",
            "build s",
            "render s",
            "Msample/s",
            "Mrays/s",
            "ns/smp",
            "var/sample L²",
            "efficiency 1/s",
            "B/tri"
        );
        for r in &self.scenes {
            out += &format!(
                "{:<20} {:>9} {:>4} {:>7.3} {:>7.3} {:>8.3} {:>9.3} {:>8.2} {:>8.1} {:>13.3e} {:>14.3e} {:>6.0}\n",
                r.name,
                r.triangles,
                r.spp,
                r.load_seconds,
                r.build_seconds,
                r.render_seconds,
                r.samples_per_second / 1e6,
                r.rays_per_second / 1e6,
                r.ns_per_sample,
                r.variance_per_sample,
                r.efficiency,
                r.bvh_bytes_per_triangle
            );
        }
        out += "\n";
        for line in LEGEND.iter().chain([&PEERS]) {
            out += line;
            out += "\n";
        }
        out
    }
}

/// `rendeq bench --list`: a header, then per scene its name, its file under
/// `scenes/`, its spp and its spp with `--quick`, in aligned columns (what
/// `benches/peers/suite.py` reads).
pub fn list(suite: &[SuiteScene]) -> String {
    let row = |name: &str, file: &str, spp: &str, quick: &str| {
        format!("{name:<20} {file:<32} {spp:>4} {quick:>9}\n")
    };
    let mut out = row("scene", "file", "spp", "quick_spp");
    for s in suite {
        out += &row(s.name, s.file, &s.spp.to_string(), &s.quick_spp.to_string());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{Accumulator, PathSample};
    use glam::Vec3A;

    /// A replicated film's variance is its replicates' spread: samples 1, 2,
    /// 3, 4 twice, one value per replicate, give replicate means 1 to 4 and
    /// 5 / 12, where the samples' own spread over n would give 10/7 / 8.
    #[test]
    fn the_variance_of_a_render_is_the_films_own() {
        let mut a = Accumulator::new(1, 1, false, true).unwrap();
        for i in 0..8u64 {
            let x = (i % 4 + 1) as f32;
            let s = PathSample {
                direct: Vec3A::splat(x),
                ..Default::default()
            };
            a.rows_mut()[0].add(0, i, &s);
        }
        let v = variance_of_render(&a.film().unwrap());
        assert!((v - 5.0 / 12.0).abs() < 1e-12, "{v}");
    }
}
