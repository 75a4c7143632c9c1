//! Direct light where multiple importance sampling matters: lights so large
//! and so close that light sampling and BSDF sampling have comparable
//! densities over much of the hemisphere, so the MIS weights are far from 0
//! and 1 and a bias in either strategy's density shows in the MIS estimate
//! (with the power heuristic, a density off by a factor 1 + e in one weight
//! moves the estimate by about -2 e w (1 - w), averaged over the light).
//!
//! - A Lambert patch under a 2 x 2 quad light at height 0.8 (F = 0.66; area
//!   sampling's density h^2 / (A cos^3) against cos / pi: their ratio is
//!   0.5 straight up): L_o = rho L F, with F the point-to-rectangle form
//!   factor at each pixel's foot point (Howell's C-11, as a sum over the
//!   four corners).
//! - A Lambert patch under a sphere light of radius 0.5 whose centre is 0.6
//!   above it (sin^2 theta_max = 0.69; the cone's density 0.36 against
//!   cos / pi <= 0.32): L_o = rho L R^2 cos(beta) / D^2 at each foot point,
//!   D the distance to the centre and beta the angle of the centre from the
//!   normal (exact for a sphere wholly above the horizon).
//!
//! Each is z-tested in the image mean against the mean of the closed form
//! over the pixels' foot points, with `mis` at the quick level and `mis`,
//! `nee` and `bsdf` at the full level. The camera sees a spot of radius
//! 5·10^-4 about the foot point; the closed form's spread over the foot
//! points (6·10^-6 and 2·10^-5 relative) bounds how far a pixel's mean can be
//! from its centre's value, and is the rows' floor.

use std::path::Path;

use anyhow::Result;
use glam::DVec3;

use super::Level;
use super::analytic::{STRATEGIES, form_factor_corner};
use super::check::Check;
use super::furnace::mean_row;
use super::shadows::lit_floor;
use crate::film::Film;
use crate::scene::{Scene, parse_scene};
use crate::settings::Strategy;

const RHO: f64 = 0.8;

/// The quad light: x and z in [-1, 1] at height 0.8, emitting down.
fn quad() -> String {
    lit_floor(
        [3.0, 0.2, 0.4],
        0.02,
        QUAD_L as f32,
        r#"
[[shape]]
type = "quad"
corner = [-1, 0.8, -1]
edge_u = [2, 0, 0]
edge_v = [0, 0, 2]
material = "light"
"#,
    )
}
const QUAD_L: f64 = 2.0;
const QUAD_H: f64 = 0.8;
const QUAD_X: [f64; 2] = [-1.0, 1.0];
const QUAD_Z: [f64; 2] = [-1.0, 1.0];

/// The sphere light: radius 0.5, centre at height 0.6.
fn sphere() -> String {
    lit_floor(
        [3.0, 0.4, 0.0],
        0.02,
        SPHERE_L as f32,
        r#"
[[shape]]
type = "sphere"
center = [0, 0.6, 0]
radius = 0.5
material = "light"
"#,
    )
}
const SPHERE_L: f64 = 2.0;
const SPHERE_R: f64 = 0.5;
const SPHERE_C: DVec3 = DVec3::new(0.0, 0.6, 0.0);

/// The point-to-rectangle form factor from (x, 0, z) to the parallel
/// rectangle [x0, x1] x [z0, z1] at height h: the corner form factor is odd
/// in each extent, so any foot point is a signed sum of four corners.
pub(crate) fn form_factor_rect(x: f64, z: f64, xs: [f64; 2], zs: [f64; 2], h: f64) -> f64 {
    let fc = |a: f64, b: f64| form_factor_corner(a, b, h);
    let (a0, a1, b0, b1) = (xs[0] - x, xs[1] - x, zs[0] - z, zs[1] - z);
    fc(a1, b1) - fc(a0, b1) - fc(a1, b0) + fc(a0, b0)
}

/// The mean over the pixel centres of `f` at the point where the centre's
/// camera ray meets the floor y = 0, and the largest relative spread of `f`
/// over those points.
fn over_foot_points(scene: &Scene, f: impl Fn(f64, f64) -> f64) -> (f64, f64) {
    let cam = &scene.camera;
    let o = cam.position.as_dvec3();
    let mut values = Vec::new();
    for y in 0..cam.height {
        for x in 0..cam.width {
            let d = cam.direction(x as f32 + 0.5, y as f32 + 0.5).as_dvec3();
            let t = -o.y / d.y;
            let p = o + t * d;
            values.push(f(p.x, p.z));
        }
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let spread = values
        .iter()
        .map(|v| (v / mean - 1.0).abs())
        .fold(0.0, f64::max);
    (mean, spread)
}

/// Samples per pixel: quick and full (4 x 4 pixels).
fn spp(level: Level) -> u32 {
    match level {
        Level::Quick => 1 << 16,
        Level::Full => 1 << 18,
    }
}

pub fn parse(text: &str, dir: &Path) -> Result<Scene> {
    parse_scene(text, &dir.join("mis.toml"), dir)
}

/// A scene with its closed-form image mean.
pub struct Case {
    pub label: String,
    pub scene: Scene,
    /// The mean of the closed form over the pixels' foot points.
    pub expected: f64,
    /// The largest relative spread of the closed form over the foot points:
    /// it bounds how far the pixels' own means (over their footprints) can
    /// be from their centres' values, so it is the rows' floor.
    pub spread: f64,
    pub expected_from: &'static str,
}

/// The two scenes at the level's sample count.
pub fn cases(dir: &Path, level: Level) -> Result<Vec<Case>> {
    let mut quad = parse(&quad(), dir)?;
    quad.render.spp = spp(level);
    let (fq, quad_spread) =
        over_foot_points(&quad, |x, z| form_factor_rect(x, z, QUAD_X, QUAD_Z, QUAD_H));
    let mut sphere = parse(&sphere(), dir)?;
    sphere.render.spp = spp(level);
    let (gs, sphere_spread) = over_foot_points(&sphere, |x, z| {
        let v = SPHERE_C - DVec3::new(x, 0.0, z);
        let d2 = v.length_squared();
        SPHERE_R * SPHERE_R * (v.y / d2.sqrt()) / d2
    });
    Ok(vec![
        Case {
            label: format!("2 x 2 quad light at height {QUAD_H} (F = {fq:.4})"),
            scene: quad,
            expected: RHO * QUAD_L * fq,
            spread: quad_spread,
            expected_from: "closed form rho L F, F the point-to-rectangle form factor at each foot point",
        },
        Case {
            label: "sphere light R 0.5 centred 0.6 above (sin^2 theta_max 0.69)".to_string(),
            scene: sphere,
            expected: RHO * SPHERE_L * gs,
            spread: sphere_spread,
            expected_from: "closed form rho L R^2 cos(beta) / D^2 at each foot point",
        },
    ])
}

/// The strategies a level renders: `mis` only at the quick level (the rows
/// whose weights are under test), all three at the full level.
pub fn strategies(level: Level) -> &'static [(Strategy, &'static str)] {
    match level {
        Level::Quick => &STRATEGIES[..1],
        Level::Full => &STRATEGIES,
    }
}

/// The row of one render of a case.
pub fn row(case: &Case, strategy_name: &str, film: &Film) -> Check {
    let mut row = mean_row(
        "mis",
        &format!("patch under a {} ({strategy_name})", case.label),
        case.expected_from,
        film,
        DVec3::splat(case.expected),
        case.spread,
    );
    row.detail = format!(
        "{}; {} spp x {} px; floor {:.1e} relative (the closed form's spread over the foot points)",
        row.detail,
        case.scene.render.spp,
        film.pixels.len(),
        case.spread
    );
    row
}

/// Every row of the family.
pub fn rows(level: Level, render: &dyn Fn(&Scene, Strategy) -> Result<Film>) -> Result<Vec<Check>> {
    let dir = tempfile::tempdir()?;
    let mut rows = Vec::new();
    for case in cases(dir.path(), level)? {
        for &(strategy, sname) in strategies(level) {
            rows.push(row(&case, sname, &render(&case.scene, strategy)?));
        }
    }
    Ok(rows)
}
