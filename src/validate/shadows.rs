//! Shadow rays of every light kind, with the occluder in the last part of
//! the ray, as close to the light as the ray's end allows (the integrator
//! ends a shadow ray at the light point moved towards the surface by 256
//! ULPs, 3·10^-5 at coordinates near 1; the gaps here are 5·10^-5, as for
//! the point light of the `furnace` family):
//!
//! - **Leaks.** A closed box (its walls overlap at the edges, so no ray slips
//!   through a seam) with the camera inside and no emission in it, lit from
//!   outside by a quad light 5·10^-5 outside a wall, by a sphere light
//!   5·10^-5 outside a wall, or by a constant sky: every pixel is exactly 0.
//! - **The far end of the bounds.** The same box under a sky lit only about
//!   its diagonal (1, 1, 1), seen in the opposite corner: the shadow rays
//!   towards the sky cross the whole box, about twice the radius of the
//!   scene's bounding sphere, the longest segment inside it. A shadow ray
//!   towards the environment that ends sooner leaks.
//! - **Blockers at the light.** A Lambert patch under a quad light with an
//!   opaque black quad 5·10^-5 below the light covering it, and under a
//!   sphere light inside an opaque black sphere 5·10^-5 larger: the patch
//!   reads exactly 0 with `mis`, `nee` and `bsdf`.
//!
//! The rows are exact: the number of pixels that are not 0, expected 0.

use std::path::Path;
use std::sync::Arc;

use anyhow::Result;
use glam::{DVec3, Vec3};

use super::Level;
use super::analytic::STRATEGIES;
use super::check::Check;
use super::environment::latlong_uv_doc;
use crate::film::Film;
use crate::light::environment::{EnvMap, Environment};
use crate::scene::{Scene, parse_scene};
use crate::settings::Strategy;
use crate::texture::Texture;

/// The camera of the leak rows: inside the box, looking at the x = 1 wall
/// and its neighbours.
pub const ROOM_CAMERA: &str = r#"
[camera]
position = [0.3, -0.2, 0.1]
look_at = [1, 0.2, 0.3]
fov = 100
resolution = [16, 16]
"#;

/// The camera of the far-end row: on the box's diagonal, looking into the
/// corner (-1, -1, -1) from 1.4 away, so it sees the walls within about
/// 0.05 of the corner.
pub(crate) const CORNER_CAMERA: &str = r#"
[camera]
position = [-0.2, -0.2, -0.2]
look_at = [-1, -1, -1]
up = [0, 0, 1]
fov = 4
resolution = [16, 16]
"#;

/// A closed box [-1, 1]^3 of grey Lambert walls, each wall 1 % wider than
/// the box so that neighbouring walls overlap (no camera: see
/// [`ROOM_CAMERA`], `CORNER_CAMERA`).
pub const CLOSED_BOX: &str = r#"
[render]
spp = 64
max_depth = -1

[[material]]
name = "wall"
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[material]]
name = "lamp"
type = "lambert"
albedo = [0, 0, 0]
emission = [20, 20, 20]

[[shape]]
type = "quad"
corner = [-1.01, -1, -1.01]
edge_u = [0, 0, 2.02]
edge_v = [2.02, 0, 0]
material = "wall"

[[shape]]
type = "quad"
corner = [-1.01, 1, -1.01]
edge_u = [2.02, 0, 0]
edge_v = [0, 0, 2.02]
material = "wall"

[[shape]]
type = "quad"
corner = [-1, -1.01, -1.01]
edge_u = [0, 2.02, 0]
edge_v = [0, 0, 2.02]
material = "wall"

[[shape]]
type = "quad"
corner = [1, -1.01, -1.01]
edge_u = [0, 0, 2.02]
edge_v = [0, 2.02, 0]
material = "wall"

[[shape]]
type = "quad"
corner = [-1.01, -1.01, -1]
edge_u = [2.02, 0, 0]
edge_v = [0, 2.02, 0]
material = "wall"

[[shape]]
type = "quad"
corner = [-1.01, -1.01, 1]
edge_u = [0, 2.02, 0]
edge_v = [2.02, 0, 0]
material = "wall"
"#;

/// The lights outside the box: (label, scene text to append).
pub fn leak_cases() -> [(&'static str, &'static str); 3] {
    [
        (
            "a quad light 5e-5 outside the x = 1 wall, facing it",
            // normal (0, 0, 1) x (0, 1, 0) = -X: towards the wall
            "[[shape]]\ntype = \"quad\"\ncorner = [1.00005, -0.5, -0.5]\nedge_u = [0, 0, 1]\nedge_v = [0, 1, 0]\nmaterial = \"lamp\"\n",
        ),
        (
            "a sphere light 5e-5 outside the x = 1 wall",
            "[[shape]]\ntype = \"sphere\"\ncenter = [1.30005, 0, 0]\nradius = 0.3\nmaterial = \"lamp\"\n",
        ),
        (
            "a constant sky around it",
            "[environment]\ntype = \"constant\"\nradiance = [1, 1, 1]\n",
        ),
    ]
}

/// A 4 x 4 view from `position` (`fov` in degrees) of a Lambert floor of
/// albedo 0.8 (y = 0, 10 x 10), with a black material `light` emitting `le`
/// and a black one `black`, at 256 spp; `shapes` are the scene's other
/// `[[shape]]` entries (the light and whatever blocks it).
pub(crate) fn lit_floor(position: [f32; 3], fov: f32, le: f32, shapes: &str) -> String {
    let [x, y, z] = position;
    format!(
        "[camera]\nposition = [{x}, {y}, {z}]\nlook_at = [0, 0, 0]\nfov = {fov}\n\
         resolution = [4, 4]\n\n[render]\nspp = 256\nmax_depth = -1\n\n\
         [[material]]\nname = \"plane\"\ntype = \"lambert\"\nalbedo = [0.8, 0.8, 0.8]\n\n\
         [[material]]\nname = \"light\"\ntype = \"lambert\"\nalbedo = [0, 0, 0]\n\
         emission = [{le}, {le}, {le}]\n\n\
         [[material]]\nname = \"black\"\ntype = \"lambert\"\nalbedo = [0, 0, 0]\n\n\
         [[shape]]\ntype = \"quad\"\ncorner = [-5, 0, -5]\nedge_u = [0, 0, 10]\n\
         edge_v = [10, 0, 0]\nmaterial = \"plane\"\n{shapes}"
    )
}

/// A Lambert floor under a 2 x 1 quad light at height 1 (the bundled
/// `rect_light.toml`), with a black quad 5e-5 below the light, larger than it.
pub(crate) fn blocked_quad() -> String {
    lit_floor(
        [3.0, 0.3, 0.4],
        0.1,
        5.0,
        r#"
[[shape]]
type = "quad"
corner = [-1, 1, -0.5]
edge_u = [2, 0, 0]
edge_v = [0, 0, 1]
material = "light"

[[shape]]
type = "quad"
corner = [-1.5, 0.99995, -1]
edge_u = [3, 0, 0]
edge_v = [0, 0, 2]
material = "black"
"#,
    )
}

/// A Lambert floor under an emitting sphere (radius 0.5, centre at height 1)
/// inside a black sphere 5e-5 larger.
pub(crate) fn shaded_sphere() -> String {
    lit_floor(
        [3.0, 0.3, 0.0],
        0.1,
        10.0,
        r#"
[[shape]]
type = "sphere"
center = [0, 1, 0]
radius = 0.5
material = "light"

[[shape]]
type = "sphere"
center = [0, 1, 0]
radius = 0.50005
material = "black"
"#,
    )
}

/// The exact row of a film that must be black.
pub fn black_row(name: String, expected_from: &str, film: &Film) -> Check {
    let lit = film
        .pixels
        .iter()
        .filter(|p| p.beauty.mean != DVec3::ZERO)
        .count();
    let mean = film.image_mean();
    Check::exact(
        "shadows",
        name,
        expected_from,
        0.0,
        lit as f64,
        format!(
            "pixels not 0 of {}; image mean ({:.3e}, {:.3e}, {:.3e})",
            film.pixels.len(),
            mean.x,
            mean.y,
            mean.z
        ),
    )
}

pub fn parse(text: &str, dir: &Path) -> Result<Scene> {
    parse_scene(text, &dir.join("shadows.toml"), dir)
}

/// The closed box seen by [`ROOM_CAMERA`] with `light` (scene text) outside.
pub(crate) fn leak_scene(light: &str, dir: &Path) -> Result<Scene> {
    parse(&format!("{ROOM_CAMERA}\n{CLOSED_BOX}\n{light}"), dir)
}

/// A 256 x 128 lat-long sky, black but for the 2 x 2 texels whose centres
/// surround the direction (1, 1, 1)/sqrt 3 (by the documented convention,
/// [`super::environment::latlong_uv_doc`]), radiance 100.
pub(crate) fn diagonal_sky() -> Environment {
    let (w, h) = (256u32, 128u32);
    let (u, v) = latlong_uv_doc(DVec3::ONE.normalize());
    // the texel centres on either side of (u W, v H)
    let (i0, j0) = (
        (u * w as f64 - 0.5).floor() as u32,
        (v * h as f64 - 0.5).floor() as u32,
    );
    let mut texels = vec![Vec3::ZERO; (w * h) as usize];
    for j in j0..=j0 + 1 {
        for i in i0..=i0 + 1 {
            texels[(j * w + i) as usize] = Vec3::splat(100.0);
        }
    }
    Environment::new(
        EnvMap::LatLong(Texture::new(w, h, texels).expect("a valid map")),
        1.0,
        0.0,
    )
}

/// The closed box (`box_text`: [`CLOSED_BOX`] or a variant) seen by
/// `CORNER_CAMERA` under `diagonal_sky`.
pub fn far_end_scene(box_text: &str, dir: &Path) -> Result<Scene> {
    let mut scene = parse(&format!("{CORNER_CAMERA}\n{box_text}"), dir)?;
    scene.environment = Some(Arc::new(diagonal_sky()));
    Ok(scene)
}

/// The factor on the scenes' sample counts at a level (the rows cost 0.1 s
/// of wall time per unit on 2 cores).
pub(crate) fn spp_scale(level: Level) -> u32 {
    match level {
        Level::Quick => 4,
        Level::Full => 16,
    }
}

/// Every row of the family; `spp_scale` multiplies the scenes' sample counts.
pub fn rows(
    spp_scale: u32,
    render: &dyn Fn(&Scene, Strategy) -> Result<Film>,
) -> Result<Vec<Check>> {
    let dir = tempfile::tempdir()?;
    let mut rows = Vec::new();
    for (label, light) in leak_cases() {
        let mut scene = leak_scene(light, dir.path())?;
        scene.render.spp *= spp_scale;
        let film = render(&scene, Strategy::Mis)?;
        rows.push(black_row(
            format!("closed box, camera inside, {label} (mis)"),
            "exact zero: no light gets in",
            &film,
        ));
    }
    let mut scene = far_end_scene(CLOSED_BOX, dir.path())?;
    scene.render.spp *= spp_scale;
    let film = render(&scene, Strategy::Mis)?;
    rows.push(black_row(
        "closed box under a sky lit about (1, 1, 1), its corner (-1, -1, -1) seen: shadow rays 2 bounding radii long (mis)".into(),
        "exact zero: no light gets in",
        &film,
    ));
    for (label, text) in [
        ("quad light with a black quad 5e-5 below it", blocked_quad()),
        (
            "sphere light inside a black sphere 5e-5 larger",
            shaded_sphere(),
        ),
    ] {
        let mut scene = parse(&text, dir.path())?;
        scene.render.spp *= spp_scale;
        for (strategy, sname) in STRATEGIES {
            let film = render(&scene, strategy)?;
            rows.push(black_row(
                format!("patch under a {label} ({sname})"),
                "exact zero: the blocker covers the light",
                &film,
            ));
        }
    }
    Ok(rows)
}
