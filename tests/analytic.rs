//! Direct lighting with closed-form answers: a Lambert patch under an emitting
//! sphere and under an emitting rectangle.

mod common;

use std::f64::consts::PI;

use common::*;
use glam::Vec3A;
use rendeq::bsdf::Bsdf;
use rendeq::integrator::Strategy;
use rendeq::validate::analytic::form_factor_corner;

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
        let expected = rho * l * r * r / (d * d);
        for strategy in [Strategy::Mis, Strategy::Nee, Strategy::Bsdf] {
            let film = render_with(&scene, strategy, None);
            // the visible spot has radius < 0.003 d: bias < 3e-5 relative (see the scene file)
            assert_film_equals(
                &film,
                Vec3A::splat(expected),
                3e-5,
                &format!("sphere light rho {rho} L {l} R {r} d {d} {strategy:?}"),
            );
        }
    }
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
        let f = 4.0 * form_factor_corner(1.0, 0.5, 1.0);
        let expected = (rho as f64 * l as f64 * f) as f32;
        for strategy in [Strategy::Mis, Strategy::Nee, Strategy::Bsdf] {
            let film = render_with(&scene, strategy, None);
            assert_film_equals(
                &film,
                Vec3A::splat(expected),
                3e-5,
                &format!("rectangle light rho {rho} L {l} {strategy:?}"),
            );
        }
    }
}
