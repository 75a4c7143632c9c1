//! Direct lighting with closed-form answers: a Lambert patch under an emitting
//! sphere (near, and 50 radii away) and under an emitting rectangle.

mod common;

use std::f64::consts::PI;

use common::*;
use glam::Vec3A;
use rendeq::bsdf::Bsdf;
use rendeq::settings::Strategy;
use rendeq::validate::analytic::{
    form_factor_corner, over_footprints, rect_light_lo, sphere_light_lo,
};

/// Lo = rho L R^2 / d^2 at the foot point below a sphere light.
#[test]
fn patch_under_emitting_sphere() {
    for (rho, l, r, d) in [(0.8f32, 10.0f32, 0.5f32, 2.0f32), (0.5, 3.0, 1.0, 1.5)] {
        let mut scene = load("sphere_light.toml");
        scene.materials[0].bsdf = Bsdf::lambert(Vec3A::splat(rho));
        scene.materials[1].emission = Vec3A::splat(l);
        scene.spheres[0].radius = r;
        scene.spheres[0].center = Vec3A::new(0.0, d, 0.0);
        // BSDF sampling finds the light with probability R^2/d^2 per sample: a
        // rare Bernoulli event, so the per-pixel z-test needs many samples
        // (n R^2/d^2 >> 10) before the central limit theorem holds.
        scene.set_resolution(4, 4).unwrap();
        scene.render.spp = 8192;
        // the formula at each point the pixels see (the grazing view's
        // footprints span 4e-5 of it)
        let expected = over_footprints(&scene, |x| {
            sphere_light_lo(x, rho as f64, l as f64, r as f64, d as f64)
        });
        for strategy in [Strategy::Mis, Strategy::Nee, Strategy::Bsdf] {
            let film = render_with(&scene, strategy, None);
            assert_film_matches(
                &film,
                &expected,
                1e-6,
                &format!("sphere light rho {rho} L {l} R {r} d {d} {strategy:?}"),
            );
        }
    }
}

/// A sphere 50 radii above a Lambert patch, light sampling only: the cone it
/// subtends (1.15 degrees) is small, where the sampler used to take
/// 1 - cos(theta) from a series and draw sin^2(theta) uniformly (a density
/// proportional to cos theta reported as the uniform cone's): it rendered
/// 1e-4 low. Each sample varies by about 1e-4 here, so the image mean's
/// standard error is some 1e-6 relative; the expected value is exact, per
/// pixel: a sphere fully above the horizon gives E = pi L (R / D)^2 cos,
/// so Lo(x) = rho L R^2 d / D^3 at distance D from the centre, averaged over
/// each pixel's footprint (a 16 x 16 grid of the camera's jitter).
#[test]
fn patch_under_a_distant_sphere_with_light_sampling() {
    let (rho, l, r, d) = (0.8f64, 625.0f64, 0.04f64, 2.0f64);
    let mut scene = load("sphere_light.toml");
    scene.materials[0].bsdf = Bsdf::lambert(Vec3A::splat(rho as f32));
    scene.materials[1].emission = Vec3A::splat(l as f32);
    scene.spheres[0].radius = r as f32;
    scene.spheres[0].center = Vec3A::new(0.0, d as f32, 0.0);
    scene.set_resolution(4, 4).unwrap();
    scene.render.spp = 1024;
    let film = render_with(&scene, Strategy::Nee, None);
    let expected = over_footprints(&scene, |x| sphere_light_lo(x, rho, l, r, d));
    let formula = rho * l * r * r / (d * d);
    let mean_expected = expected.iter().sum::<f64>() / 16.0;
    // the oblique footprint (0.0027 across, 5x longer along the view) puts
    // the pixels' mean 2.4e-5 below the foot point's rho L R^2 / d^2
    let spread = mean_expected / formula - 1.0;
    assert!(spread < 0.0 && spread > -3e-5, "{spread}");
    // 1e-7: f32 rounding of the estimate's terms
    assert_film_matches(&film, &expected, 1e-7, "distant sphere light, nee");
}

#[test]
fn form_factor_limits() {
    // an infinite plane covers the whole hemisphere: F -> 1 (4 quadrants of 1/4)
    assert!((4.0 * form_factor_corner(1e6, 1e6, 1.0) - 1.0).abs() < 1e-5);
    // small rectangle: F ~ A cos^2 / (pi h^2)
    let f = form_factor_corner(1e-3, 1e-3, 1.0);
    assert!((f - 1e-6 / PI).abs() < 1e-10);
}

/// Lo = rho L F at the point below the centre of a parallel rectangle light.
#[test]
fn patch_under_emitting_rectangle() {
    let scene0 = load("rect_light.toml");
    for (rho, l) in [(0.8f32, 5.0f32), (0.3, 20.0)] {
        let mut scene = scene0.clone();
        scene.materials[0].bsdf = Bsdf::lambert(Vec3A::splat(rho));
        scene.materials[1].emission = Vec3A::splat(l);
        scene.set_resolution(4, 4).unwrap();
        scene.render.spp = 4096;
        // the form factors at each point the pixels see: the grazing view's
        // footprints span 0.027 along the plane, 2e-4 of the light below
        // the centre
        let expected = over_footprints(&scene, |x| rect_light_lo(x, rho as f64, l as f64));
        let centre = rho as f64 * l as f64 * 4.0 * form_factor_corner(1.0, 0.5, 1.0);
        let spread = expected.iter().sum::<f64>() / expected.len() as f64 / centre - 1.0;
        assert!(spread < -5e-5 && spread > -5e-4, "{spread}");
        for strategy in [Strategy::Mis, Strategy::Nee, Strategy::Bsdf] {
            let film = render_with(&scene, strategy, None);
            assert_film_matches(
                &film,
                &expected,
                1e-6,
                &format!("rectangle light rho {rho} L {l} {strategy:?}"),
            );
        }
    }
}
