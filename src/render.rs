//! Drives the path tracer over the film: passes of samples per pixel, rows in
//! parallel over rayon, a progress bar with ETA, and a stop flag (Ctrl-C) that
//! ends the render early while keeping every sample already taken.
//!
//! Determinism: each of pixel (x, y)'s samples comes from a sampler that
//! depends only on (seed, pixel, sample index), and accumulates into that
//! pixel's exact sums alone, so the image bits depend neither on the thread
//! count nor on how the samples were split into ranges, passes, checkpoints
//! and resumptions.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use glam::Vec2;
use rayon::prelude::*;

use crate::film::{Accumulator, Film};
use crate::filter::FilterSampler;
use crate::integrator::simple::SimplePathIntegrator;
use crate::integrator::{Integrator, PathIntegrator};
use crate::parallel::with_threads;
use crate::prepared::PreparedScene;
use crate::progress::Progress;
use crate::sampler::{PixelSampler, SampleRange};
use crate::scene::Scene;
use crate::settings::IntegratorKind;

/// How a render runs, which changes no bit of the image; what it computes
/// is the scene's [`crate::settings::RenderSettings`].
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Show progress on stderr: a bar on a terminal, lines in a log
    /// (`crate::progress`).
    pub progress: bool,
    /// Set to stop early; the film keeps what was computed.
    pub stop: Option<Arc<AtomicBool>>,
}

#[derive(Debug, Clone, Copy)]
pub struct RenderStats {
    /// Wall time of the sampling (BVH build excluded).
    pub wall: Duration,
    pub bvh_build: Duration,
    pub samples: u64,
    pub rays: u64,
    /// Paths cut at [`crate::integrator::MAX_VERTICES`] vertices (in the
    /// whole film, a resumed one's earlier samples included).
    pub truncated: u64,
    /// Samples whose radiance is not finite (an overflowing throughput, e.g.
    /// from a BRDF that gains energy), in the whole film.
    pub nonfinite: u64,
    pub interrupted: bool,
    /// The time budget ended the render (every pixel holds the same count).
    pub budget_spent: bool,
    /// Checkpoints written during the render (the final state not counted).
    pub checkpoints: u32,
}

impl RenderStats {
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.wall.as_secs_f64().max(1e-9)
    }
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.wall.as_secs_f64().max(1e-9)
    }
}

/// What part of a render to do: which samples, continuing from which film,
/// for how long, and where its checkpoints go.
pub struct RenderJob<'a> {
    /// Sample indices of every pixel to render.
    pub range: SampleRange,
    /// A film that holds the first samples of `range` in each pixel (a
    /// resumed render): pixel p continues at `range.start` + its sample count.
    pub resume: Option<Accumulator>,
    /// Wall time after which no pass is started: every pixel then holds the
    /// same number of samples (passes are shortened to fit, from the rate so far).
    pub time_budget: Option<Duration>,
    pub checkpoint: Option<Checkpoint<'a>>,
}

/// Hands the film to `write` at most every `every` (mid-pass too: the
/// workers pause at the next pixel), so a killed render loses at most one
/// interval of work.
pub struct Checkpoint<'a> {
    pub every: Duration,
    pub write: &'a mut (dyn FnMut(&Accumulator) -> Result<()> + Send),
}

impl RenderJob<'_> {
    /// Samples `0..spp`, from scratch, without a budget or checkpoints.
    pub fn whole(spp: u32) -> Self {
        Self {
            range: SampleRange { start: 0, end: spp },
            resume: None,
            time_budget: None,
            checkpoint: None,
        }
    }
}

/// Ends of the passes, as sample counts from the range start: passes of 1,
/// 2, 4, ... up to 64 samples, so that a stop request is honoured quickly and
/// early passes show progress soon. (The film's sums are exact, so the pass
/// structure does not change a bit of the image.)
fn pass_ends(from: u32, len: u32) -> impl Iterator<Item = u32> {
    let mut end = from;
    let mut size = 1u32;
    std::iter::from_fn(move || {
        if end >= len {
            return None;
        }
        end = end.saturating_add(size).min(len);
        size = (size * 2).min(64);
        Some(end)
    })
}

/// Prepares `scene` and path-traces it with its
/// [`crate::settings::RenderSettings`], all on `opts.threads` worker threads.
pub fn path_trace_scene(scene: &Scene, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    with_threads(opts.threads, || {
        path_trace_in_pool(&PreparedScene::new(scene), opts)
    })?
}

/// Path-traces a prepared scene with its [`crate::settings::RenderSettings`] on
/// `opts.threads` worker threads.
pub fn path_trace(prepared: &PreparedScene, opts: &RenderOptions) -> Result<(Film, RenderStats)> {
    with_threads(opts.threads, || path_trace_in_pool(prepared, opts))?
}

fn path_trace_in_pool(
    prepared: &PreparedScene,
    opts: &RenderOptions,
) -> Result<(Film, RenderStats)> {
    let job = RenderJob::whole(prepared.scene.render.spp);
    let (film, stats) = render_job_in_pool(prepared, opts, job)?;
    Ok((film.film()?, stats))
}

/// Renders one part of a scene's samples ([`RenderJob`]) on `opts.threads`
/// worker threads, into a film of exact sums; `spp` of the scene is ignored.
pub fn render_job(
    scene: &Scene,
    opts: &RenderOptions,
    job: RenderJob<'_>,
) -> Result<(Accumulator, RenderStats)> {
    with_threads(opts.threads, || {
        render_job_in_pool(&PreparedScene::new(scene), opts, job)
    })?
}

fn render_job_in_pool(
    prepared: &PreparedScene,
    opts: &RenderOptions,
    job: RenderJob<'_>,
) -> Result<(Accumulator, RenderStats)> {
    match prepared.scene.render.integrator {
        IntegratorKind::Path => trace(prepared, opts, job, &PathIntegrator::new(prepared)),
        IntegratorKind::Simple => trace(prepared, opts, job, &SimplePathIntegrator::new(prepared)),
    }
}

fn trace(
    prepared: &PreparedScene,
    opts: &RenderOptions,
    job: RenderJob<'_>,
    integrator: &impl Integrator,
) -> Result<(Accumulator, RenderStats)> {
    let scene = prepared.scene;
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let settings = scene.render;
    let filter = match settings.sample_border {
        true => FilterSampler::new(settings.filter),
        false => FilterSampler::new(settings.filter).within(w, h),
    };
    let RenderJob {
        range,
        resume,
        time_budget,
        mut checkpoint,
    } = job;
    let mut film = match resume {
        Some(f) => {
            anyhow::ensure!(
                (f.width, f.height, f.layers.is_some()) == (w, h, settings.layers),
                "the film to resume is {}x{}{}, this render {w}x{h}{}",
                f.width,
                f.height,
                if f.layers.is_some() {
                    " with layers"
                } else {
                    ""
                },
                if settings.layers { " with layers" } else { "" }
            );
            anyhow::ensure!(
                f.replicates.is_some() == settings.sampler.has_replicates(),
                "the film to resume {} replicate sums, this render's sampler {} them",
                if f.replicates.is_some() {
                    "has"
                } else {
                    "has no"
                },
                if settings.sampler.has_replicates() {
                    "needs"
                } else {
                    "has no use for"
                }
            );
            f
        }
        None => Accumulator::new(w, h, settings.layers, settings.sampler.has_replicates())?,
    };
    let (done, most) = film.sample_range();
    anyhow::ensure!(
        most <= range.len(),
        "the film to resume holds {most} samples in a pixel, more than the {} of samples {range}",
        range.len()
    );

    // a budget's bar fills with time, a fixed range's with samples
    let bar = Progress::new(
        opts.progress,
        match time_budget {
            Some(b) => b.as_millis() as u64,
            None => film.pixels.iter().map(|p| (range.len() - p.n) as u64).sum(),
        },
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
    let mut next_checkpoint = checkpoint.as_ref().map(|c| start + c.every);
    let mut checkpoints = 0u32;
    let mut budget_spent = false;
    let pixels = w as u64 * h as u64;

    let mut pass_start = done;
    for planned_end in pass_ends(done, range.len()) {
        let mut pass_end = planned_end;
        if let Some(budget) = time_budget {
            let elapsed = start.elapsed();
            let taken = samples.load(Ordering::Relaxed) as f64 / pixels as f64;
            // samples per pixel that still fit, at the rate so far
            let fit = if taken > 0.0 {
                ((budget.saturating_sub(elapsed)).as_secs_f64() * taken
                    / elapsed.as_secs_f64().max(1e-9)) as u64
            } else {
                u64::MAX
            };
            if elapsed >= budget || fit == 0 {
                budget_spent = true;
                break;
            }
            pass_end = pass_end.min((pass_start as u64 + fit).min(u32::MAX as u64) as u32);
        }
        bar.set_message(format!("spp {pass_end}/{}", range.len()));
        // one wave, or several when checkpoints pause it
        loop {
            let pause_at = next_checkpoint;
            let paused = AtomicBool::new(false);
            film.rows_mut()
                .into_par_iter()
                .enumerate()
                .for_each(|(y, mut row)| {
                    if stopped() {
                        return;
                    }
                    let (mut row_rays, mut row_samples) = (0u64, 0u64);
                    let (mut row_truncated, mut row_nonfinite) = (0u64, 0u64);
                    // A pixel's samplers and camera rays are made first, all of them:
                    // independent of each other, they pipeline, where made one per path
                    // their dependent chain (scrambling, a normalization) would stall
                    // every path's start.
                    let mut starts = Vec::new();
                    for x in 0..w as usize {
                        let n = row.pixels[x].n;
                        // per pixel, so a stop request is honoured even when paths are long
                        if stopped() || pause_at.is_some_and(|t| Instant::now() >= t) {
                            paused.store(true, Ordering::Relaxed);
                            break;
                        }
                        if n >= pass_end {
                            continue;
                        }
                        row.prefetch(x + 1);
                        let pixel_index = y as u64 * w as u64 + x as u64;
                        let pixel_sampler =
                            PixelSampler::new(settings.sampler, settings.seed, pixel_index);
                        let first = range.start + n;
                        starts.clear();
                        starts.extend((first..range.start + pass_end).map(|s| {
                            let mut sampler = pixel_sampler.sample(s as u64);
                            let film = filter
                                .film_position(Vec2::new(x as f32, y as f32), sampler.next_2d());
                            let dir = cam.direction(film.x, film.y);
                            (s as u64, sampler, dir)
                        }));
                        for (index, sampler, dir) in &mut starts {
                            let ps = integrator.sample(cam.position, *dir, sampler);
                            row_rays += ps.rays as u64;
                            row_truncated += ps.truncated as u64;
                            row_nonfinite += !ps.radiance().is_finite() as u64;
                            row.add(x, *index, &ps);
                        }
                        row_samples += starts.len() as u64;
                    }
                    rays.fetch_add(row_rays, Ordering::Relaxed);
                    samples.fetch_add(row_samples, Ordering::Relaxed);
                    truncated.fetch_add(row_truncated, Ordering::Relaxed);
                    nonfinite.fetch_add(row_nonfinite, Ordering::Relaxed);
                    match time_budget {
                        Some(b) => bar.set_position(start.elapsed().min(b).as_millis() as u64),
                        None => bar.inc(row_samples),
                    }
                });
            film.truncated += truncated.swap(0, Ordering::Relaxed);
            film.nonfinite += nonfinite.swap(0, Ordering::Relaxed);
            if stopped() {
                break;
            }
            if let (Some(c), Some(t)) = (&mut checkpoint, next_checkpoint)
                && Instant::now() >= t
            {
                (c.write)(&film)?;
                checkpoints += 1;
                next_checkpoint = Some(Instant::now() + c.every);
            }
            if !paused.load(Ordering::Relaxed) {
                break;
            }
        }
        if stopped() {
            break;
        }
        pass_start = pass_end;
    }
    bar.finish();
    let stats = RenderStats {
        wall: start.elapsed(),
        bvh_build: prepared.accel.build_time,
        samples: samples.into_inner(),
        rays: rays.into_inner(),
        truncated: film.truncated,
        nonfinite: film.nonfinite,
        interrupted: stopped(),
        budget_spent,
        checkpoints,
    };
    Ok((film, stats))
}

#[cfg(test)]
mod tests {
    use super::pass_ends;
    #[test]
    fn passes_cover_every_sample_once() {
        for (from, len) in [
            (0, 1),
            (0, 2),
            (0, 7),
            (0, 64),
            (0, 300),
            (5, 300),
            (300, 300),
        ] {
            let ends: Vec<u32> = pass_ends(from, len).collect();
            let mut prev = from;
            for &e in &ends {
                assert!(e > prev && e - prev <= 64, "{from}..{len}: {ends:?}");
                prev = e;
            }
            assert_eq!(prev, len.max(from));
        }
    }
}
