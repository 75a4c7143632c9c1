//! Drives the path tracer over the film: passes of samples per pixel, rows in
//! parallel over rayon, a progress bar with ETA, and a stop flag (Ctrl-C) that
//! ends the render early while keeping every sample already taken.
//!
//! Determinism: pixel (x, y)'s samples are taken in index order, each from a
//! sampler that depends only on (seed, pixel, sample index), and accumulate
//! into that pixel alone, so the image bits do not depend on the thread count.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::film::{Film, PathSample};
use crate::integrator::simple::SimplePathIntegrator;
use crate::integrator::{PathIntegrator, Strategy};
use crate::parallel::with_threads;
use crate::prepared::PreparedScene;
use crate::sampler::{PixelSampler, Sampler};
use crate::scene::Scene;

#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    pub strategy: Strategy,
    /// The tuned path tracer (default) or the textbook one (`--integrator simple`).
    pub integrator: IntegratorKind,
    /// Also accumulate the emitted / direct / indirect light decomposition
    /// (`--layers`); off, those film layers stay zero and cost nothing.
    pub layers: bool,
    /// Draw a progress bar on stderr (only when stderr is a terminal).
    pub progress: bool,
    /// Set to stop early; the film keeps what was computed.
    pub stop: Option<Arc<AtomicBool>>,
}

/// Which implementation of the path tracing estimator renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntegratorKind {
    /// [`PathIntegrator`], reordered to hide latency.
    #[default]
    Path,
    /// [`SimplePathIntegrator`], in the order of the equations.
    Simple,
}

/// One camera path's estimate, whichever integrator computes it.
trait CameraPaths: Sync {
    fn sample(&self, origin: glam::Vec3A, dir: glam::Vec3A, sampler: &mut Sampler) -> PathSample;
}

impl CameraPaths for PathIntegrator<'_> {
    #[inline]
    fn sample(&self, origin: glam::Vec3A, dir: glam::Vec3A, sampler: &mut Sampler) -> PathSample {
        PathIntegrator::sample(self, origin, dir, sampler)
    }
}

impl CameraPaths for SimplePathIntegrator<'_> {
    fn sample(&self, origin: glam::Vec3A, dir: glam::Vec3A, sampler: &mut Sampler) -> PathSample {
        SimplePathIntegrator::sample(self, origin, dir, sampler)
    }
}

#[derive(Debug, Clone, Copy)]
pub struct RenderStats {
    /// Wall time of the sampling (BVH build excluded).
    pub wall: Duration,
    pub bvh_build: Duration,
    pub samples: u64,
    pub rays: u64,
    /// Paths cut at [`crate::integrator::MAX_VERTICES`] vertices.
    pub truncated: u64,
    /// Samples whose radiance is not finite (an overflowing throughput, e.g.
    /// from a BRDF that gains energy).
    pub nonfinite: u64,
    pub interrupted: bool,
}

impl RenderStats {
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.wall.as_secs_f64().max(1e-9)
    }
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.wall.as_secs_f64().max(1e-9)
    }
}

/// Sample-count boundaries of the passes: 1, 2, 4, ... up to 64 spp per pass,
/// so a stop request is honoured quickly and early passes show progress soon.
fn passes(spp: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let (mut start, mut size) = (0, 1);
    while start < spp {
        let end = (start + size).min(spp);
        out.push((start, end));
        start = end;
        size = (size * 2).min(64);
    }
    out
}

/// Prepares `scene` and path-traces it with its
/// [`crate::scene::RenderSettings`], all on `opts.threads` worker threads.
pub fn path_trace_scene(scene: &Scene, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    with_threads(opts.threads, || {
        path_trace_in_pool(&PreparedScene::new(scene), opts)
    })?
}

/// Path-traces a prepared scene with its [`crate::scene::RenderSettings`] on
/// `opts.threads` worker threads.
pub fn path_trace(prepared: &PreparedScene, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    with_threads(opts.threads, || path_trace_in_pool(prepared, opts))?
}

fn path_trace_in_pool(
    prepared: &PreparedScene,
    opts: &RenderOptions,
) -> Result<(Film, RenderStats)> {
    match opts.integrator {
        IntegratorKind::Path => trace(
            prepared,
            opts,
            &PathIntegrator::new(prepared, opts.strategy),
        ),
        IntegratorKind::Simple => trace(
            prepared,
            opts,
            &SimplePathIntegrator::new(prepared, opts.strategy),
        ),
    }
}

fn trace(
    prepared: &PreparedScene,
    opts: &RenderOptions,
    integrator: &impl CameraPaths,
) -> Result<(Film, RenderStats)> {
    let scene = prepared.scene;
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let settings = scene.render;
    let mut film = Film::new(w, h)?;

    let total = w as u64 * h as u64 * settings.spp as u64;
    let bar = if opts.progress {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let rays = AtomicU64::new(0);
    let samples = AtomicU64::new(0);
    let truncated = AtomicU64::new(0);
    let nonfinite = AtomicU64::new(0);
    let stopped = || {
        opts.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    };
    let start = Instant::now();

    for (s0, s1) in passes(settings.spp) {
        bar.set_message(format!("spp {s1}/{}", settings.spp));
        film.pixels
            .par_chunks_mut(w as usize)
            .enumerate()
            .for_each(|(y, row)| {
                if stopped() {
                    return;
                }
                let (mut row_rays, mut row_samples) = (0u64, 0u64);
                let (mut row_truncated, mut row_nonfinite) = (0u64, 0u64);
                // A pixel's samplers and camera rays are made first, all of them:
                // independent of each other, they pipeline, where made one per path
                // their dependent chain (scrambling, a normalization) would stall
                // every path's start.
                let mut starts = Vec::with_capacity((s1 - s0) as usize);
                for (x, px) in row.iter_mut().enumerate() {
                    // per pixel, so a stop request is honoured even when paths are long
                    if stopped() {
                        break;
                    }
                    let pixel_index = y as u64 * w as u64 + x as u64;
                    let pixel_sampler =
                        PixelSampler::new(settings.sampler, settings.seed, pixel_index);
                    starts.clear();
                    starts.extend((s0..s1).map(|s| {
                        let mut sampler = pixel_sampler.sample(s as u64);
                        let jitter = sampler.next_2d();
                        let dir = cam.direction(x as f32 + jitter.x, y as f32 + jitter.y);
                        (sampler, dir)
                    }));
                    for (sampler, dir) in &mut starts {
                        let ps = integrator.sample(cam.position, *dir, sampler);
                        row_rays += ps.rays as u64;
                        row_truncated += ps.truncated as u64;
                        row_nonfinite += !ps.radiance().is_finite() as u64;
                        px.add(&ps, opts.layers);
                    }
                    row_samples += starts.len() as u64;
                }
                rays.fetch_add(row_rays, Ordering::Relaxed);
                samples.fetch_add(row_samples, Ordering::Relaxed);
                truncated.fetch_add(row_truncated, Ordering::Relaxed);
                nonfinite.fetch_add(row_nonfinite, Ordering::Relaxed);
                bar.inc(row_samples);
            });
        if stopped() {
            break;
        }
    }
    bar.finish_and_clear();
    let stats = RenderStats {
        wall: start.elapsed(),
        bvh_build: prepared.accel.build_time,
        samples: samples.into_inner(),
        rays: rays.into_inner(),
        truncated: truncated.into_inner(),
        nonfinite: nonfinite.into_inner(),
        interrupted: stopped(),
    };
    Ok((film, stats))
}

#[cfg(test)]
mod tests {
    use super::passes;
    #[test]
    fn passes_cover_every_sample_once() {
        for spp in [1, 2, 7, 64, 300] {
            let p = passes(spp);
            assert_eq!(p[0].0, 0);
            assert_eq!(p.last().unwrap().1, spp);
            assert!(
                p.windows(2)
                    .all(|w| w[0].1 == w[1].0 && w[1].1 - w[1].0 <= 64)
            );
        }
    }
}
