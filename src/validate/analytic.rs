//! Direct light with closed-form answers, for each strategy (the scenes of
//! `tests/analytic.rs`):
//!
//! - a Lambert patch below an emitting sphere: L_o = rho L R^2 / d^2, near
//!   (d = 4R, the cone sampled with 1 - cos theta exactly) and far (d = 50R,
//!   sin^2 theta_max = 4e-4, the small-cone branch with its series);
//! - a Lambert patch below a parallel emitting rectangle: L_o = rho L F with
//!   the point-to-rectangle form factor (Howell's catalogue, C-11).
//!
//! The camera looks at the patch at a grazing angle, so each pixel sees an
//! elongated footprint (up to 0.027 along the plane for the rectangle's
//! scene), over which the radiance varies by up to 2e-4 relative: the
//! expected value is the formula at every point, averaged over each pixel's
//! footprint ([`over_footprints`]), and the rows' floor is f32 rounding.

use std::path::Path;

use anyhow::Result;
use glam::{DVec3, Vec3A};

use super::Level;
use super::check::Check;
use super::furnace::{direct_only_row, mean_row};
use crate::bsdf::Bsdf;
use crate::film::{Film, Pixel};
use crate::light::punctual::{PunctualKind, PunctualLight};
use crate::scene::{Scene, load_scene};
use crate::settings::Strategy;

/// Differential area to a parallel rectangle with one corner on its normal.
pub fn form_factor_corner(x: f64, y: f64, h: f64) -> f64 {
    let (a, b) = (x / h, y / h);
    let (sa, sb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
    (a / sa * (b / sa).atan() + b / sb * (a / sb).atan()) / (2.0 * std::f64::consts::PI)
}

pub(crate) const STRATEGIES: [(Strategy, &str); 3] = [
    (Strategy::Mis, "mis"),
    (Strategy::Nee, "nee"),
    (Strategy::Bsdf, "bsdf"),
];

/// Per pixel of `scene`'s camera, the mean of `lo` over the points of the
/// plane y = 0 the pixel sees: a 16 x 16 midpoint rule over the pixel, whose
/// box filter jitters uniformly (the radiance varies smoothly over a
/// footprint, so the rule's error is far below f32's).
pub fn over_footprints(scene: &Scene, lo: impl Fn(DVec3) -> f64) -> Vec<f64> {
    let cam = &scene.camera;
    let o = cam.position.as_dvec3();
    (0..cam.width * cam.height)
        .map(|i| {
            let (px, py) = ((i % cam.width) as f32, (i / cam.width) as f32);
            let mut sum = 0.0;
            for k in 0..256 {
                let j = |q: u32| (q as f32 + 0.5) / 16.0;
                let dir = cam.direction(px + j(k % 16), py + j(k / 16)).as_dvec3();
                sum += lo(o - dir * (o.y / dir.y));
            }
            sum / 256.0
        })
        .collect()
}

/// L_o at point `x` of the plane under a sphere light of radius `r` and
/// radiance `l` centred at height `d` above the origin, fully above the
/// horizon: rho/pi E with E = pi L (R / D)^2 cos theta, D the distance to
/// the centre, cos theta = d / D.
pub fn sphere_light_lo(x: DVec3, rho: f64, l: f64, r: f64, d: f64) -> f64 {
    let dd = (DVec3::new(0.0, d, 0.0) - x).length();
    rho * l * r * r * d / (dd * dd * dd)
}

/// L_o at point `x` of the plane under `rect_light.toml`'s rectangle (x in
/// [-1, 1], z in [-0.5, 0.5], height 1): the four rectangles with a corner
/// above x add up (x lies below the light).
pub fn rect_light_lo(x: DVec3, rho: f64, l: f64) -> f64 {
    let f: f64 = [
        (1.0 - x.x, 0.5 - x.z),
        (1.0 + x.x, 0.5 - x.z),
        (1.0 - x.x, 0.5 + x.z),
        (1.0 + x.x, 0.5 + x.z),
    ]
    .into_iter()
    .map(|(a, b)| form_factor_corner(a, b, 1.0))
    .sum();
    rho * l * f
}

/// The mean of per-pixel values.
fn mean_of(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sphere and rectangle lights, each for mis, nee and bsdf.
pub fn lights(
    scenes: &Path,
    level: Level,
    render: &dyn Fn(&Scene, Strategy) -> Result<Film>,
) -> Result<Vec<Check>> {
    let scale = match level {
        Level::Quick => 1,
        Level::Full => 16,
    };
    let mut rows = Vec::new();
    // (label, rho, L, R, d, pixels, spp): BSDF sampling finds the light with
    // probability about R^2 / d^2 per sample, so the sample counts keep
    // n R^2 / d^2 well above 10 per pixel, where the central limit theorem holds
    for (label, rho, l, r, d, res, spp) in [
        ("near", 0.8f32, 10.0f32, 0.5f32, 2.0f32, 4u32, 8192u32),
        ("far", 0.8, 2000.0, 0.5, 25.0, 2, 131072),
    ] {
        let mut scene = load_scene(scenes.join("sphere_light.toml"))?;
        scene.materials[0].bsdf = Bsdf::lambert(Vec3A::splat(rho));
        scene.materials[1].emission = Vec3A::splat(l);
        scene.spheres[0].radius = r;
        scene.spheres[0].center = Vec3A::new(0.0, d, 0.0);
        scene.set_resolution(res, res)?;
        scene.render.spp = spp * scale;
        let expected = mean_of(&over_footprints(&scene, |x| {
            sphere_light_lo(x, rho as f64, l as f64, r as f64, d as f64)
        }));
        for (strategy, sname) in STRATEGIES {
            let film = render(&scene, strategy)?;
            rows.push(mean_row(
                "analytic",
                &format!("sphere light {label} (d = {}R) {sname}", d / r),
                "closed form rho L R^2 d / D^3 over the pixels' footprints",
                &film,
                DVec3::splat(expected),
                1e-6,
            ));
        }
    }
    let mut scene = load_scene(scenes.join("rect_light.toml"))?;
    let (rho, l) = (0.8f32, 5.0f32);
    scene.materials[0].bsdf = Bsdf::lambert(Vec3A::splat(rho));
    scene.materials[1].emission = Vec3A::splat(l);
    scene.set_resolution(4, 4)?;
    scene.render.spp = 4096 * scale;
    // the 2 x 1 rectangle at height 1, centred above the patch
    let expected = mean_of(&over_footprints(&scene, |x| {
        rect_light_lo(x, rho as f64, l as f64)
    }));
    for (strategy, sname) in STRATEGIES {
        let film = render(&scene, strategy)?;
        rows.push(mean_row(
            "analytic",
            &format!("rectangle light {sname}"),
            "closed form rho L F (form factors) over the pixels' footprints",
            &film,
            DVec3::splat(expected),
            1e-6,
        ));
        if strategy == Strategy::Mis {
            // every first hit is the patch: its albedo, and its normal +Y
            let albedo = DVec3::splat(rho as f64);
            rows.push(aov_row(&film, "albedo", albedo, |p| p.albedo));
            rows.push(aov_row(&film, "normal", DVec3::Y, |p| p.normal));
        }
    }
    // a point light under the (now dark) rectangle, 0.9 above the patch:
    // direct light only, Lo = rho/pi I cos(theta) / r^2 with theta = 0
    let (i, h) = (5.0f32, 0.9f32);
    scene.materials[1].emission = Vec3A::ZERO;
    scene.punctual_lights.push(PunctualLight {
        kind: PunctualKind::Point {
            position: Vec3A::new(0.0, h, 0.0),
            attenuation: [0.0, 0.0, 1.0],
        },
        intensity: Vec3A::splat(i),
    });
    scene.render.max_depth = 2;
    scene.render.spp = 64 * scale;
    scene.render.layers = true;
    let film = render(&scene, Strategy::Mis)?;
    // the camera sees the patch at 6 degrees, so the view spans up to 0.027
    // along the plane, where cos / r^2 falls by up to 1.4e-3: rho/pi I h / D^3
    // at each point, over the footprints
    let expected = mean_of(&over_footprints(&scene, |x| {
        let dd = (DVec3::new(0.0, h as f64, 0.0) - x).length();
        rho as f64 * std::f64::consts::FRAC_1_PI * i as f64 * h as f64 / dd.powi(3)
    }));
    rows.push(mean_row(
        "analytic",
        "point light above the patch",
        "closed form rho/pi I cos / r^2 over the pixels' footprints",
        &film,
        DVec3::splat(expected),
        1e-6,
    ));
    // all of it direct: the delta light's term is light vertex 2
    rows.push(direct_only_row(
        "analytic",
        "point light above the patch: emitted and indirect layers".into(),
        "closed form: 0 (max_depth 2, the light one bounce away)",
        &film,
    ));
    Ok(rows)
}

/// An AOV of a film whose every sample's first hit is the rectangle light's
/// Lambert patch: exactly `want` in every pixel (a mean of equal values;
/// the film's sums are exact): the albedo rho and the normal +Y.
fn aov_row(film: &Film, aov: &str, want: DVec3, value: fn(&Pixel) -> DVec3) -> Check {
    let (worst, at) = film
        .pixels
        .iter()
        .enumerate()
        .map(|(i, p)| ((value(p) - want).abs().max_element(), i))
        .fold((0.0f64, 0), |a, b| if b.0 > a.0 { b } else { a });
    Check::exact(
        "analytic",
        format!("{aov} AOV of the rectangle light's patch"),
        format!("closed form: the patch's {aov}"),
        0.0,
        worst,
        format!(
            "largest |{aov} - {want}| over {} pixels, at pixel {at}",
            film.pixels.len()
        ),
    )
}
