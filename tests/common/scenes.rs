//! Scene helpers for render tests: parse TOML text, render with a fixed thread
//! count, and read pixels with their standard errors.

use std::path::Path;

use glam::DVec3;
use rendeq::film::Film;
use rendeq::scene::{Scene, parse_scene};

use super::builder::{Raw, SceneBuilder};

/// Parses scene text whose relative files resolve against `base` ([`super::reseed`]ed).
pub fn scene(text: &str, base: &Path) -> Scene {
    super::reseed(
        parse_scene(text, &base.join("test.toml"), base).unwrap_or_else(|e| panic!("{e:#}")),
    )
}

/// Renders with MIS on 2 threads (the image does not depend on the count).
pub fn render_film(scene: &Scene) -> Film {
    super::render_with(scene, rendeq::settings::Strategy::Mis, Some(2))
}

/// Mean and standard error of pixel (x, y).
pub fn pixel(film: &Film, x: u32, y: u32) -> (DVec3, DVec3) {
    let p = &film.pixels[(y * film.width + x) as usize];
    (p.beauty.mean, p.beauty.variance.map(f64::sqrt))
}

/// The degrees of freedom of pixel (x, y)'s standard error.
pub fn pixel_dof(film: &Film, x: u32, y: u32) -> f64 {
    film.pixels[(y * film.width + x) as usize].beauty.dof
}

/// A room like a newcomer's first scene (issue #20): Lambert walls of distinct
/// albedos, a normalized Phong sphere and an area light. Shapes 1 to 6 are
/// named, the sphere (shape #7) is not. Every object has its own ambient
/// reflectance, so a raster sample's k_amb tells which object it sees.
pub fn room() -> SceneBuilder {
    SceneBuilder::camera([0.0, 1.2, 3.6], [0.0, 0.9, 0.0], 60.0, [48, 36])
        .render("spp", 16)
        .render("seed", 1)
        .lambert("white", [0.75; 3])
        .lambert("grey", [0.6; 3])
        .lambert("pale", [0.7, 0.7, 0.5])
        .lambert("red", [0.7, 0.15, 0.1])
        .lambert("green", [0.15, 0.6, 0.15])
        .material("phong", "glossy")
        .set("kd", [0.2, 0.2, 0.5])
        .set("ks", [0.3; 3])
        .set("shininess", 80.0)
        .emitter("lamp", [12.0; 3])
        .quad([-2.0, 0.0, 2.0], [4.0, 0.0, 0.0], [0.0, 0.0, -4.0], "white")
        .set("name", "floor")
        .quad([-2.0, 2.5, -2.0], [4.0, 0.0, 0.0], [0.0, 0.0, 4.0], "grey")
        .set("name", "ceiling")
        .quad([-2.0, 0.0, -2.0], [4.0, 0.0, 0.0], [0.0, 2.5, 0.0], "pale")
        .set("name", "back")
        .quad([-2.0, 0.0, 2.0], [0.0, 0.0, -4.0], [0.0, 2.5, 0.0], "red")
        .set("name", "left")
        .set(
            "transform",
            Raw("{ rotate = { axis = [0, 1, 0], angle = 0 } }"),
        )
        .quad([2.0, 0.0, -2.0], [0.0, 0.0, 4.0], [0.0, 2.5, 0.0], "green")
        .set("name", "right")
        .quad([-0.4, 2.49, -0.4], [0.8, 0.0, 0.0], [0.0, 0.0, 0.8], "lamp")
        .set("name", "lamp")
        .sphere([0.0, 0.6, 0.0], 0.6, "glossy")
}
