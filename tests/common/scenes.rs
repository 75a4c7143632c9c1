//! Scene helpers for render tests: parse TOML text, render with a fixed thread
//! count, and read pixels with their standard errors.

use std::path::Path;

use glam::DVec3;
use rendeq::film::Film;
use rendeq::scene::{Scene, parse_scene};

/// Parses scene text whose relative files resolve against `base` ([`super::reseed`]ed).
pub fn scene(text: &str, base: &Path) -> Scene {
    super::reseed(
        parse_scene(text, &base.join("test.toml"), base).unwrap_or_else(|e| panic!("{e:#}")),
    )
}

/// Renders with MIS on 2 threads (the image does not depend on the count).
pub fn render_film(scene: &Scene) -> Film {
    super::render_with(scene, rendeq::integrator::Strategy::Mis, Some(2))
}

/// Mean and standard error of pixel (x, y).
pub fn pixel(film: &Film, x: u32, y: u32) -> (DVec3, DVec3) {
    let p = &film.pixels[(y * film.width + x) as usize];
    (p.beauty.mean, p.beauty.variance_of_mean(p.n).map(f64::sqrt))
}
