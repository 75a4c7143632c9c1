//! Closed-enclosure furnace tests: inside a closed surface of albedo rho that
//! emits Le everywhere, the solution of the rendering equation is L = Le/(1-rho)
//! in every direction at every point. Any light leak (through edges, by
//! self-intersection) or energy lost or gained by the estimator shows.

mod common;

use common::*;
use glam::Vec3A;
use rendeq::bsdf::Bsdf;
use rendeq::scene::Scene;

fn set_walls(scene: &mut Scene, rho: f32, le: f32) {
    for m in &mut scene.materials {
        m.bsdf = Bsdf::lambert(Vec3A::splat(rho));
        m.emission = Vec3A::splat(le);
    }
}

fn furnace(file: &str, rho: f32, le: f32, spp: u32) {
    furnace_rr(file, rho, le, spp, None);
}

/// `rr_depth`: where Russian roulette starts, if not where the scene file says.
fn furnace_rr(file: &str, rho: f32, le: f32, spp: u32, rr_depth: Option<u32>) {
    let mut scene = load(file);
    if let Some(d) = rr_depth {
        scene.render.rr_depth = d;
    }
    set_walls(&mut scene, rho, le);
    // Russian roulette makes the per-sample distribution skewed (rare survivors
    // carry weight 1/q), so a per-pixel z-test needs enough samples for the
    // central limit theorem: 8x8 pixels at a few hundred spp.
    scene.set_resolution(8, 8).unwrap();
    scene.render.spp = spp;
    scene.render.max_depth = -1;
    let film = render_mis(&scene);
    assert_film_equals(
        &film,
        Vec3A::splat(le / (1.0 - rho)),
        0.0,
        &format!(
            "{file} rho {rho} Le {le} rr_depth {}",
            scene.render.rr_depth
        ),
    );
}

#[test]
fn inside_sphere_rho_05() {
    furnace("furnace_sphere.toml", 0.5, 0.5, 2048);
}

#[test]
fn inside_sphere_rho_09() {
    furnace("furnace_sphere.toml", 0.9, 0.3, 1024);
}

#[test]
fn inside_closed_box_rho_05() {
    furnace("furnace_box.toml", 0.5, 0.5, 2048);
}

#[test]
fn inside_closed_box_rho_09() {
    furnace("furnace_box.toml", 0.9, 0.3, 1024);
}

/// Where Russian roulette starts changes the variance, not the expectation:
/// from the first hit on (every path is a roulette candidate at every vertex)
/// and from vertex 12 (Le/(1-rho) is then mostly summed before any roulette).
#[test]
fn roulette_start_depth_keeps_the_solution() {
    furnace_rr("furnace_box.toml", 0.9, 0.3, 1024, Some(1));
    furnace_rr("furnace_box.toml", 0.9, 0.3, 1024, Some(12));
}

/// The same room at millimetre scale (x500, offset away from the origin): the
/// ray-origin offset must scale with the coordinates, not be a fixed epsilon.
#[test]
fn closed_box_at_millimetre_scale_does_not_leak() {
    let mut scene = load("furnace_box.toml");
    set_walls(&mut scene, 0.9, 0.3);
    let t = glam::Affine3A::from_scale_rotation_translation(
        glam::Vec3::splat(500.0),
        glam::Quat::IDENTITY,
        glam::Vec3::new(2000.0, 300.0, -700.0),
    );
    for mesh in &mut scene.meshes {
        mesh.to_world = t * mesh.to_world;
    }
    let cam = scene.camera;
    let pos = t.transform_point3a(cam.position);
    scene.camera = rendeq::camera::Camera::look_at(
        pos.into(),
        (pos + cam.forward).into(),
        cam.up.into(),
        cam.fov_x,
        cam.width,
        cam.height,
    )
    .unwrap();
    scene.set_resolution(8, 8).unwrap();
    scene.render.spp = 1024;
    let film = render_mis(&scene);
    assert_film_equals(&film, Vec3A::splat(3.0), 0.0, "mm-scale box");
}

/// A closed room of albedo 1 has no finite solution (Le / (1 - rho)), and the
/// roulette, driven by the throughput, never ends a path there: each path is
/// cut at `MAX_VERTICES`, counted, and the render finishes.
#[test]
fn albedo_one_room_cuts_and_counts_every_path() {
    use rendeq::integrator::MAX_VERTICES;
    use rendeq::render::{RenderOptions, path_trace_scene};
    let mut scene = load("furnace_box.toml");
    set_walls(&mut scene, 1.0, 0.5);
    scene.set_resolution(2, 2).unwrap();
    scene.render.spp = 1;
    scene.render.max_depth = -1;
    // BSDF sampling alone: every vertex finds the wall's Le with weight 1
    scene.render.strategy = rendeq::settings::Strategy::Bsdf;
    let opts = RenderOptions::default();
    let (film, stats) = path_trace_scene(&scene, &opts).unwrap();
    assert_eq!(stats.truncated, 4, "every path is cut");
    assert_eq!(stats.nonfinite, 0);
    // so each cut path carries exactly Le from each of its MAX_VERTICES vertices
    for p in &film.pixels {
        assert_eq!(p.beauty.mean, glam::DVec3::splat(0.5 * MAX_VERTICES as f64));
    }
}
