//! Shared helpers for the integration tests: loading bundled scenes, rendering
//! them, statistical assertions whose tolerances come from the estimator's own
//! standard error, and the chi-square harness with its spherical grids.
#![allow(dead_code)]

pub mod builder;
pub mod chi2;
pub mod scenes;

#[allow(unused_imports)] // not every test binary builds scenes
pub use builder::SceneBuilder;

use std::path::PathBuf;

use glam::{DVec3, Vec3A};
use rendeq::film::Film;
use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::scene::{Scene, load_scene};
use rendeq::settings::Strategy;

/// Runs the `rendeq` binary with `args`.
pub fn rendeq(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the `rendeq` binary with `args` and asserts that it succeeds.
pub fn rendeq_ok(args: &[&str]) -> std::process::Output {
    let out = rendeq(args);
    assert!(
        out.status.success(),
        "rendeq {args:?} failed: {}",
        text(&out.stderr)
    );
    out
}

/// Runs `cmd` and asserts that it succeeds, with its stderr if not.
pub fn run_ok(cmd: &mut std::process::Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    out
}

/// A path as a command-line argument.
pub fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// Writes `text` to `dir/name` and returns the file's path.
pub fn write_file(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Command output as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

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
    let mut scene = scene.clone();
    scene.render.strategy = strategy;
    scene.render.layers = true;
    let opts = RenderOptions {
        threads,
        progress: false,
        stop: None,
    };
    path_trace_scene(&scene, &opts).expect("render").0
}

pub fn render_mis(scene: &Scene) -> Film {
    render_with(scene, Strategy::Mis, None)
}

#[allow(unused_imports)]
pub use rendeq::validate::stats::{image_mean_and_se, z_threshold};

/// Family-wise false-alarm rate of every statistical assertion below.
pub const ALPHA: f64 = 1e-3;

/// Asserts that every pixel, and the image mean, equal `expected` within the
/// z-threshold of their standard errors ([`rendeq::validate::stats::film_equals`]:
/// half of `ALPHA` for the pixels, Sidak over all pixels and channels, half for
/// the image mean's three channels). `rel_floor` allows for an exactly known,
/// documented deterministic bias (e.g. the finite size of an analytic patch);
/// pass 0 when there is none.
pub fn assert_film_equals(film: &Film, expected: Vec3A, rel_floor: f64, what: &str) {
    let exp = DVec3::new(expected.x as f64, expected.y as f64, expected.z as f64);
    let check = rendeq::validate::stats::film_equals(film, exp, rel_floor, ALPHA);
    let w = check.worst_pixel;
    assert!(
        w.test.passes(check.z_pixels),
        "{what}: pixel {} channel {}: {} vs expected {} (z = {:.2} beyond {:.2} after the floor; se {:.3e})",
        w.index,
        w.channel,
        w.test.measured,
        w.test.expected,
        w.test.z,
        check.z_pixels,
        w.test.stderr
    );
    let m = check.mean;
    assert!(
        m.test.passes(check.z_mean),
        "{what}: image mean channel {}: {} vs {} (z = {:.2} beyond {:.2} after the floor, se {:.3e})",
        m.channel,
        m.test.measured,
        m.test.expected,
        m.test.z,
        check.z_mean,
        m.test.stderr
    );
}

/// Whether `measured` is within `z` standard errors `se` of `expected`, plus
/// `tol`, with the z read as Student's t at `dof` degrees of freedom (a
/// pixel's [`rendeq::film::Moments::dof`]: 3 for the Sobol sampler).
pub fn within(measured: f64, expected: f64, se: f64, dof: f64, z: f64, tol: f64) -> bool {
    let excess = ((measured - expected).abs() - tol).max(0.0);
    excess == 0.0 || rendeq::validate::stats::t_as_z(excess / se, dof) <= z
}

/// Asserts that every pixel i of `film` equals `expected[i]` in every
/// channel, and the image mean the mean of `expected`, within the
/// z-threshold of the film's standard errors (each pixel's z read as Student's
/// t at its degrees of freedom), after a relative floor `rel_floor` for a
/// known deterministic difference (f32 rounding: 1e-6).
pub fn assert_film_matches(film: &Film, expected: &[f64], rel_floor: f64, what: &str) {
    assert_eq!(film.pixels.len(), expected.len());
    let z = z_threshold(ALPHA / 2.0, expected.len() * 3);
    for (i, (p, &e)) in film.pixels.iter().zip(expected).enumerate() {
        let se = p.beauty.variance.map(f64::sqrt);
        for c in 0..3 {
            let test =
                rendeq::validate::stats::ZTest::new(p.beauty.mean[c], e, se[c], rel_floor * e)
                    .with_dof(p.beauty.dof);
            assert!(
                test.passes(z),
                "{what}: pixel {i} channel {c}: {} vs {e} (rel. {:.2e}, se {:.2e}, z {:.2} beyond {z:.2})",
                p.beauty.mean[c],
                p.beauty.mean[c] / e - 1.0,
                se[c],
                test.z
            );
        }
    }
    let mean_expected = expected.iter().sum::<f64>() / expected.len() as f64;
    let (mean, se) = image_mean_and_se(film);
    let z_mean = z_threshold(ALPHA / 2.0, 3);
    for c in 0..3 {
        let test = rendeq::validate::stats::ZTest::new(
            mean[c],
            mean_expected,
            se[c],
            rel_floor * mean_expected,
        );
        assert!(
            test.passes(z_mean),
            "{what}: image mean channel {c}: {} vs {mean_expected} (rel. {:.2e}, se {:.2e}, z {:.2} beyond {z_mean:.2})",
            mean[c],
            mean[c] / mean_expected - 1.0,
            se[c],
            test.z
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
    for (i, (pa, pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        let (va, vb) = (pa.beauty.variance, pb.beauty.variance);
        for c in 0..3 {
            let s = (va[c] + vb[c]).sqrt();
            let d = (pa.beauty.mean[c] - pb.beauty.mean[c]).abs();
            // Welch and Satterthwaite: the dof of the summed variance
            let dof = (va[c] + vb[c]).powi(2)
                / (va[c] * va[c] / pa.beauty.dof + vb[c] * vb[c] / pb.beauty.dof);
            let excess = (d - tol - 1e-6).max(0.0);
            let t = if excess == 0.0 { 0.0 } else { excess / s };
            assert!(
                rendeq::validate::stats::t_as_z(t, dof) <= z,
                "{what}: pixel ({}, {}) channel {c}: {:.5} +- {:.5} vs {:.5} +- {:.5} (t = {t:.2} at {dof:.1} dof)",
                i as u32 % a.width,
                i as u32 / a.width,
                pa.beauty.mean[c],
                va[c].sqrt(),
                pb.beauty.mean[c],
                vb[c].sqrt()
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

/// What an EXR holds, to compare one render with the same samples split,
/// merged, resumed or run on other threads: every channel's bits, and the
/// header's provenance but its command line (which alone differs).
pub fn exr_contents(
    path: &std::path::Path,
) -> (
    std::collections::BTreeMap<String, Vec<u32>>,
    rendeq::provenance::Provenance,
) {
    let (_, _, channels) = rendeq::image_io::read_exr(path).unwrap();
    let bits = channels
        .into_iter()
        .map(|(k, v)| (k, v.iter().map(|x| x.to_bits()).collect()))
        .collect();
    let header = rendeq::image_io::read_exr_header(path).unwrap();
    let provenance = rendeq::provenance::Provenance::from_attributes(&header.text);
    assert!(
        !provenance.entries.is_empty(),
        "{} has no provenance",
        path.display()
    );
    (bits, provenance.without_command())
}
