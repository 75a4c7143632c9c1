//! Shared helpers for the integration tests: loading bundled scenes, rendering
//! them, statistical assertions whose tolerances come from the estimator's own
//! standard error, and the chi-square harness with its spherical grids.
#![allow(dead_code)]

pub mod chi2;
pub mod scenes;

use std::path::PathBuf;

use glam::{DVec3, Vec3A};
use rendeq::film::Film;
use rendeq::integrator::Strategy;
use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::scene::{Scene, load_scene};

pub fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// Loads a bundled scene, [`reseed`]ed.
pub fn load(name: &str) -> Scene {
    reseed(load_scene(scene_path(name)).unwrap_or_else(|e| panic!("{e:#}")))
}

/// `RENDEQ_TEST_SEED=n` replaces a test scene's seed, to rerun the statistical
/// tests on other samples (`for s in 1 2 3; do RENDEQ_TEST_SEED=$s cargo test --release; done`).
pub fn reseed(mut scene: Scene) -> Scene {
    if let Ok(seed) = std::env::var("RENDEQ_TEST_SEED") {
        scene.render.seed = seed.parse().expect("RENDEQ_TEST_SEED must be an integer");
    }
    scene
}

pub fn render_with(scene: &Scene, strategy: Strategy, threads: Option<usize>) -> Film {
    let opts = RenderOptions {
        threads,
        strategy,
        layers: true,
        progress: false,
        stop: None,
    };
    path_trace_scene(scene, &opts).expect("render").0
}

pub fn render_mis(scene: &Scene) -> Film {
    render_with(scene, Strategy::Mis, None)
}

/// Two-sided normal quantile for a family-wise false-alarm rate `alpha` over
/// `m` independent z-tests (Sidak), by bisection on the complementary error function.
pub fn z_threshold(alpha: f64, m: usize) -> f64 {
    let per_test = 1.0 - (1.0 - alpha).powf(1.0 / m as f64);
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        // P(|Z| > mid) = erfc(mid / sqrt 2)
        if statrs::function::erf::erfc(mid / std::f64::consts::SQRT_2) > per_test {
            lo = mid
        } else {
            hi = mid
        }
    }
    hi
}

/// Family-wise false-alarm rate of every statistical assertion below.
pub const ALPHA: f64 = 1e-3;

/// Mean over all pixels with its standard error (pixels are independent).
pub fn image_mean_and_se(film: &Film) -> (DVec3, DVec3) {
    let n = film.pixels.len() as f64;
    let mean = film.image_mean();
    let var: DVec3 = film
        .pixels
        .iter()
        .map(|p| p.beauty.variance_of_mean(p.n))
        .sum::<DVec3>()
        / (n * n);
    (mean, var.map(f64::sqrt))
}

/// Asserts that every pixel, and the image mean, equal `expected` within the
/// z-threshold of their standard errors. The false-alarm rate `ALPHA` is split
/// in halves: one for the pixels (Sidak over all pixels and channels), one for
/// the image mean's three channels, so the mean, whose standard error is the
/// smallest, is tested with its own, tighter threshold (a small bias, such as
/// a leak, shows there first). `rel_floor` allows for an exactly known,
/// documented deterministic bias (e.g. the finite size of an analytic patch);
/// pass 0 when there is none.
pub fn assert_film_equals(film: &Film, expected: Vec3A, rel_floor: f64, what: &str) {
    let z = z_threshold(ALPHA / 2.0, film.pixels.len() * 3);
    let z_mean = z_threshold(ALPHA / 2.0, 3);
    let exp = DVec3::new(expected.x as f64, expected.y as f64, expected.z as f64);
    for (i, p) in film.pixels.iter().enumerate() {
        let se = p.beauty.variance_of_mean(p.n).map(f64::sqrt);
        for c in 0..3 {
            let tol = z * se[c] + rel_floor * exp[c] + 1e-6;
            let d = (p.beauty.mean[c] - exp[c]).abs();
            assert!(
                d <= tol,
                "{what}: pixel {i} channel {c}: {} vs expected {} (|diff| {d:.3e} > {tol:.3e} = {z:.2} se + floor; se {:.3e})",
                p.beauty.mean[c],
                exp[c],
                se[c]
            );
        }
    }
    let (mean, se) = image_mean_and_se(film);
    for c in 0..3 {
        let tol = z_mean * se[c] + rel_floor * exp[c] + 1e-7;
        let d = (mean[c] - exp[c]).abs();
        assert!(
            d <= tol,
            "{what}: image mean channel {c}: {} vs {} (|diff| {d:.3e} > {tol:.3e} = {z_mean:.2} se + floor, se {:.3e})",
            mean[c],
            exp[c],
            se[c]
        );
    }
}

/// Asserts that two independent renders of one image agree: every pixel, and
/// the image mean, within the z-threshold of their combined standard errors,
/// plus `tol`, a bound on a known deterministic difference (0 if there is
/// none). The false-alarm rate is split as in [`assert_film_equals`], and
/// shared by the `family` comparisons the test makes (Sidak over them): the
/// mean catches a bias of the whole image that the pixels' noise hides.
pub fn assert_films_agree(a: &Film, b: &Film, tol: f64, family: usize, what: &str) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let z = z_threshold(ALPHA / 2.0, family * a.pixels.len() * 3);
    let z_mean = z_threshold(ALPHA / 2.0, family * 3);
    let se = |p: &rendeq::film::Pixel| p.beauty.variance_of_mean(p.n).map(f64::sqrt);
    for (i, (pa, pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        let (sa, sb) = (se(pa), se(pb));
        for c in 0..3 {
            let s = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
            let d = (pa.beauty.mean[c] - pb.beauty.mean[c]).abs();
            assert!(
                d <= z * s + tol + 1e-6,
                "{what}: pixel ({}, {}) channel {c}: {:.5} +- {:.5} vs {:.5} +- {:.5}",
                i as u32 % a.width,
                i as u32 / a.width,
                pa.beauty.mean[c],
                sa[c],
                pb.beauty.mean[c],
                sb[c]
            );
        }
    }
    let ((ma, sa), (mb, sb)) = (image_mean_and_se(a), image_mean_and_se(b));
    for c in 0..3 {
        let s = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
        assert!(
            (ma[c] - mb[c]).abs() <= z_mean * s + tol + 1e-7,
            "{what}: image mean channel {c}: {:.6} +- {:.6} vs {:.6} +- {:.6}",
            ma[c],
            sa[c],
            mb[c],
            sb[c]
        );
    }
}
