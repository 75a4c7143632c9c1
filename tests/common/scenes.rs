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
    super::render_with(scene, rendeq::settings::Strategy::Mis, Some(2))
}

/// Mean and standard error of pixel (x, y).
pub fn pixel(film: &Film, x: u32, y: u32) -> (DVec3, DVec3) {
    let p = &film.pixels[(y * film.width + x) as usize];
    (p.beauty.mean, p.beauty.variance_of_mean(p.n).map(f64::sqrt))
}

/// A room like a newcomer's first scene (issue #20): Lambert walls of distinct
/// albedos, a normalized Phong sphere and an area light. Shapes 1 to 6 are
/// named, the sphere (shape #7) is not. Every object has its own ambient
/// reflectance, so a raster sample's k_amb tells which object it sees.
pub const ROOM: &str = r#"
[camera]
position = [0, 1.2, 3.6]
look_at = [0, 0.9, 0]
fov = 60
resolution = [48, 36]

[render]
spp = 16
seed = 1

[[material]]
name = "white"
type = "lambert"
albedo = [0.75, 0.75, 0.75]

[[material]]
name = "grey"
type = "lambert"
albedo = [0.6, 0.6, 0.6]

[[material]]
name = "pale"
type = "lambert"
albedo = [0.7, 0.7, 0.5]

[[material]]
name = "red"
type = "lambert"
albedo = [0.7, 0.15, 0.1]

[[material]]
name = "green"
type = "lambert"
albedo = [0.15, 0.6, 0.15]

[[material]]
name = "glossy"
type = "phong"
kd = [0.2, 0.2, 0.5]
ks = [0.3, 0.3, 0.3]
shininess = 80

[[material]]
name = "lamp"
type = "lambert"
albedo = [0, 0, 0]
emission = [12, 12, 12]

[[shape]]
name = "floor"
type = "quad"
corner = [-2, 0, 2]
edge_u = [4, 0, 0]
edge_v = [0, 0, -4]
material = "white"

[[shape]]
name = "ceiling"
type = "quad"
corner = [-2, 2.5, -2]
edge_u = [4, 0, 0]
edge_v = [0, 0, 4]
material = "grey"

[[shape]]
name = "back"
type = "quad"
corner = [-2, 0, -2]
edge_u = [4, 0, 0]
edge_v = [0, 2.5, 0]
material = "pale"

[[shape]]
name = "left"
type = "quad"
corner = [-2, 0, 2]
edge_u = [0, 0, -4]
edge_v = [0, 2.5, 0]
material = "red"
transform = { rotate = { axis = [0, 1, 0], angle = 0 } }

[[shape]]
name = "right"
type = "quad"
corner = [2, 0, -2]
edge_u = [0, 0, 4]
edge_v = [0, 2.5, 0]
material = "green"

[[shape]]
name = "lamp"
type = "quad"
corner = [-0.4, 2.49, -0.4]
edge_u = [0.8, 0, 0]
edge_v = [0, 0, 0.8]
material = "lamp"

[[shape]]
type = "sphere"
center = [0, 0.6, 0]
radius = 0.6
material = "glossy"
"#;
