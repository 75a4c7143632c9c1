//! `[render] hide_emitters` (Mitsuba 3's `hide_emitters`): camera rays pass
//! through emitting surfaces and do not see the environment, and nothing
//! else changes.

mod common;

use common::builder::white_quad;
use common::*;
use glam::DVec3;
use rendeq::film::Film;
use rendeq::render::{RenderOptions, path_trace_scene};

fn render(b: &SceneBuilder, hide: bool, integrator: &str) -> Film {
    let scene = b
        .clone()
        .render("hide_emitters", hide)
        .scene(&scene_path(""));
    let mut scene = scene;
    scene.render.integrator = match integrator {
        "path" => rendeq::settings::IntegratorKind::Path,
        _ => rendeq::settings::IntegratorKind::Simple,
    };
    path_trace_scene(&scene, &RenderOptions::default())
        .expect("render")
        .0
}

/// A grey wall lit by a point light, seen through a bright lamp that faces
/// the camera (its back, and its black surface, send nothing to the wall).
/// Every sample's value is the point light's deterministic direct term, so
/// with `hide_emitters` the image is the image of the scene without the
/// lamp, pixel for pixel; without it, the lamp's radiance fills its pixels.
#[test]
fn camera_rays_pass_through_emitters() {
    let wall = SceneBuilder::camera([0.0, 0.0, 3.0], [0.0; 3], 40.0, [16, 16])
        .spp_depth(4, -1)
        .lambert("grey", [0.5; 3])
        .quad([-2.0, -2.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0], "grey")
        // its shadow of the lamp falls outside the view
        .point_light([1.5, 1.5, 2.5]);
    let lamp = wall.clone().emitter("lamp", [1000.0; 3]).quad(
        [-0.3, -0.3, 1.5],
        [0.6, 0.0, 0.0],
        [0.0, 0.6, 0.0],
        "lamp",
    );
    for integrator in ["path", "simple"] {
        let without = render(&wall, false, integrator);
        let hidden = render(&lamp, true, integrator);
        let shown = render(&lamp, false, integrator);
        let centre = 8 * 16 + 8;
        assert!(
            shown.pixels[centre].beauty.mean.x > 900.0,
            "{integrator}: the lamp is seen without hide_emitters"
        );
        for (i, (a, b)) in hidden.pixels.iter().zip(&without.pixels).enumerate() {
            let (a, b) = (a.beauty.mean, b.beauty.mean);
            assert!(b.x > 0.0, "pixel {i} is lit");
            assert!(
                (a - b).abs().max_element() <= 1e-5 * b.max_element(),
                "{integrator}: pixel {i}: {a} through the hidden lamp, {b} without it"
            );
        }
    }
}

/// Under a constant sky a diffuse sphere still receives the sky, but the
/// camera does not see it: the background is exactly 0 (1 without the flag).
#[test]
fn camera_rays_do_not_see_the_environment() {
    let b = SceneBuilder::camera([0.0, 0.0, 3.0], [0.0; 3], 40.0, [16, 16])
        .spp_depth(16, -1)
        .lambert("grey", [0.5; 3])
        .sphere([0.0; 3], 0.5, "grey")
        .constant_sky([1.0; 3]);
    for integrator in ["path", "simple"] {
        let hidden = render(&b, true, integrator);
        let shown = render(&b, false, integrator);
        assert_eq!(hidden.pixels[0].beauty.mean, DVec3::ZERO, "{integrator}");
        assert_eq!(shown.pixels[0].beauty.mean, DVec3::ONE, "{integrator}");
        // the white furnace: the sphere reads its albedo times the sky
        let centre = &hidden.pixels[8 * 16 + 8];
        let se = centre.beauty.variance.x.sqrt();
        assert!(
            (centre.beauty.mean.x - 0.5).abs() < 6.0 * se + 1e-6,
            "{integrator}: {} +- {se}",
            centre.beauty.mean.x
        );
    }
}

/// The setting is part of a render's identity: in the EXR's provenance, in
/// the render state, and parts that differ in it do not merge.
#[test]
fn hide_emitters_is_recorded_and_parts_must_agree() {
    let dir = tempfile::tempdir().unwrap();
    let b = white_quad().constant_sky([1.0; 3]).render("spp", 2);
    let shown = b.write(dir.path(), "shown.toml");
    let hidden = b
        .clone()
        .render("hide_emitters", true)
        .write(dir.path(), "hidden.toml");
    let part = |scene: &std::path::Path, samples: &str, name: &str| {
        let exr = dir.path().join(name);
        rendeq_ok(&["render", s(scene), "--samples", samples, "-o", s(&exr)]);
        exr
    };
    let a = part(&hidden, "0..2", "a.exr");
    let b = part(&shown, "2..4", "b.exr");
    let json = dir.path().join("info.json");
    rendeq_ok(&["info", s(&a), "--json", s(&json)]);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(info["provenance"]["hide_emitters"], "true", "{info}");
    let state = rendeq::render_state::RenderState::read(&a.with_extension("state")).unwrap();
    assert!(state.identity.settings.hide_emitters);
    let exr = dir.path().join("merged.exr");
    let (a, b) = (a.with_extension("state"), b.with_extension("state"));
    let r = rendeq(&["merge", s(&a), s(&b), "-o", s(&exr)]);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        text(&r.stderr).contains("hide_emitters"),
        "{}",
        text(&r.stderr)
    );
}
