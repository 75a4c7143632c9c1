//! Punctual lights in the scene file and in the path tracer (delta lights
//! through next-event estimation), and the rasterizer's agreement with the
//! path tracer where the local model has a radiometric meaning.

mod common;

use std::f32::consts::PI;
use std::path::Path;

use common::{SceneBuilder, image_mean_and_se};
use glam::{DVec3, Vec3A};
use rendeq::film::Film;
use rendeq::light::punctual::{PunctualKind, attenuation, spot_multiplier};
use rendeq::raster::{
    DrawOptions, LightingModel, OutputMode, RasterScene, ShadingMethod, no_environment,
    rasterize as raster,
};
use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::scene::{Scene, parse_scene};

fn parse(text: &str) -> anyhow::Result<Scene> {
    parse_scene(text, Path::new("test.toml"), Path::new(".")).map(common::reseed)
}

fn trace(scene: &Scene) -> Film {
    path_trace_scene(scene, &RenderOptions::default())
        .unwrap()
        .0
}

/// pbrt-v4's analytic test (integrators_test.cpp): inside a closed sphere of
/// albedo 0.5 a point light of intensity pi at the centre gives irradiance
/// pi / r^2 on the wall; with intensity pi r^2 the direct radiance is
/// 0.5/pi * pi = 0.5 and the total 0.5 / (1 - 0.5) = 1 at unlimited depth.
#[test]
fn point_light_in_a_closed_sphere_gives_radiance_one() {
    for r in [1.0f32, 2.0] {
        let scene = parse(
            &SceneBuilder::camera([0.0; 3], [0.0, 0.0, 1.0], 90.0, [16, 16])
                .spp_depth(128, -1)
                .lambert("wall", [0.5; 3])
                .sphere([0.0; 3], r, "wall")
                .point_light([0.0; 3])
                .set("intensity", PI * r * r)
                .text(),
        )
        .unwrap();
        let (mean, sigma) = image_mean_and_se(&trace(&scene));
        // two radii x three channels
        let z = common::z_threshold(common::ALPHA, 6);
        for c in 0..3 {
            // the check has power: a 1 % error in the radiance is > 4 se
            assert!(sigma[c] > 0.0 && sigma[c] < 0.0025, "sigma {sigma}");
            assert!(
                (mean[c] - 1.0).abs() < z * sigma[c],
                "r = {r}: mean {mean} +- {sigma}"
            );
        }
    }
}

/// A Lambert floor filling the view of a camera looking straight down.
fn plane() -> SceneBuilder {
    SceneBuilder::camera([0.0, 3.0, 0.0], [0.0; 3], 60.0, [9, 9])
        .table("camera", "up", [0.0, 0.0, -1.0])
        .spp_depth(64, 2)
        .lambert("floor", [0.5, 0.25, 0.75])
        .quad(
            [-50.0, 0.0, 50.0],
            [100.0, 0.0, 0.0],
            [0.0, 0.0, -100.0],
            "floor",
        )
}

/// The camera of the parse tests.
fn small_camera() -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, 5.0], [0.0; 3], 40.0, [4, 4])
}

#[test]
fn directional_light_matches_the_rasterizers_diffuse_term_divided_by_pi() {
    let scene = parse(
        &plane()
            .light("directional")
            .set("direction", [1.0, -2.0, 0.5])
            .set("color", [1.0, 0.5, 0.25])
            .set("intensity", 3.0)
            .text(),
    )
    .unwrap();
    let film = trace(&scene);
    let l = Vec3A::new(-1.0, 2.0, -0.5).normalize();
    let expected = Vec3A::new(0.5, 0.25, 0.75) / PI * Vec3A::new(3.0, 1.5, 0.75) * l.y;
    let mut rs = RasterScene::from_scene(&scene).unwrap();
    rs.settings.shading = ShadingMethod::Phong;
    let img = raster(&rs, &scene.camera, &no_environment, &DrawOptions::default());
    for (i, p) in film.pixels.iter().enumerate() {
        // a delta light on a plane: every sample of every pixel is the same
        let got = p.beauty.mean.as_vec3();
        assert!(
            (Vec3A::from(got) - expected).abs().max_element() < 1e-5,
            "{got} vs {expected}"
        );
        let local = Vec3A::from_array(img.raw[i]);
        assert!(
            (local / PI - expected).abs().max_element() < 1e-5,
            "raster {local}"
        );
    }
    // max_depth 1 sees emitters only: no delta light
    let mut d1 = scene.clone();
    d1.render.max_depth = 1;
    assert!(
        trace(&d1)
            .pixels
            .iter()
            .all(|p| p.beauty.mean == DVec3::ZERO)
    );
}

/// Checks the path-traced pixel means of a light over the floor against the
/// analytic direct radiance f(p): each mean must lie within the range f takes
/// over the pixel (sampled on a 5x5 grid), widened by z standard errors
/// (Sidak over the film's pixels and channels).
fn check_pixels_against(scene: &Scene, f: impl Fn(Vec3A) -> Vec3A) -> usize {
    let film = trace(scene);
    let cam = &scene.camera;
    let mut nonzero = 0;
    let z = common::z_threshold(common::ALPHA, film.pixels.len() * 3) as f32;
    for y in 0..cam.height {
        for x in 0..cam.width {
            let p = &film.pixels[(y * cam.width + x) as usize];
            let values: Vec<Vec3A> = (0..25)
                .map(|k| {
                    let (fx, fy) = ((k % 5) as f32 / 4.0, (k / 5) as f32 / 4.0);
                    let d = cam.direction(x as f32 + fx, y as f32 + fy);
                    f(cam.position + (-cam.position.y / d.y) * d)
                })
                .collect();
            let lo = values.iter().fold(Vec3A::INFINITY, |a, b| a.min(*b));
            let hi = values.iter().fold(Vec3A::NEG_INFINITY, |a, b| a.max(*b));
            let sigma = p.beauty.variance.as_vec3().powf(0.5);
            let m = p.beauty.mean.as_vec3();
            for c in 0..3 {
                let tol = z * sigma[c] + 1e-6;
                assert!(
                    m[c] >= lo[c] - tol && m[c] <= hi[c] + tol,
                    "pixel ({x}, {y}) channel {c}: {} not in [{}, {}] +- {tol}",
                    m[c],
                    lo[c],
                    hi[c]
                );
            }
            nonzero += (m.max_element() > 0.0) as usize;
        }
    }
    nonzero
}

#[test]
fn point_light_irradiance_follows_the_attenuation_in_the_path_tracer() {
    let albedo = Vec3A::new(0.5, 0.25, 0.75);
    let light = Vec3A::new(0.3, 1.5, -0.2);
    for att in [[0.0f32, 0.0, 1.0], [1.0, 0.5, 0.25]] {
        let scene = parse(
            &plane()
                .point_light(light.to_array())
                .set("intensity", 2.0)
                .set("attenuation", att)
                .text(),
        )
        .unwrap();
        let n = check_pixels_against(&scene, |p| {
            let to = light - p;
            let r = to.length();
            albedo / PI * 2.0 * attenuation(att, r) * (to.y / r)
        });
        assert_eq!(n, 81);
    }
}

#[test]
fn spot_light_ramp_in_the_path_tracer() {
    let albedo = Vec3A::new(0.5, 0.25, 0.75);
    let pos = Vec3A::new(0.0, 2.0, 0.0);
    let axis = Vec3A::new(0.2, -1.0, 0.1).normalize();
    let spot = |dir: [f32; 3]| {
        parse(
            &plane()
                .light("spot")
                .set("position", [0.0, 2.0, 0.0])
                .set("direction", dir)
                .set("intensity", 5.0)
                .set("beam_width", 10.0)
                .set("cut_off_angle", 25.0)
                .text(),
        )
        .unwrap()
    };
    let scene = spot([0.2, -1.0, 0.1]);
    let lit = check_pixels_against(&scene, |p| {
        let to = pos - p;
        let r = to.length();
        let angle = axis.dot(-to / r).clamp(-1.0, 1.0).acos();
        let c = spot_multiplier(angle, 10f32.to_radians(), 25f32.to_radians());
        albedo / PI * 5.0 * c / (r * r) * (to.y / r)
    });
    assert!(
        lit > 9 && lit < 81,
        "the cone covers part of the view: {lit}"
    );
    // pointing up, the spot lights nothing below it
    let up = trace(&spot([0.0, 1.0, 0.0]));
    assert!(up.pixels.iter().all(|p| p.beauty.mean == DVec3::ZERO));
}

#[test]
fn light_and_raster_fields_are_read_with_their_defaults() {
    let scene = parse(
        &small_camera()
            .lambert("m", [0.2, 0.4, 0.6])
            .set("k_amb", [0.1; 3])
            .point_light([1.0, 2.0, 3.0])
            .light("spot")
            .set("position", [0.0, 4.0, 0.0])
            .set("direction", [0.0, -2.0, 0.0])
            .set("color", [1.0, 0.5, 0.0])
            .set("intensity", 2.0)
            .set("attenuation", [1.0, 0.0, 0.0])
            .set("beam_width", 15.0)
            .set("cut_off_angle", 30.0)
            .set("ambient", 0.5)
            .light("directional")
            .set("direction", [0.0, 0.0, -3.0])
            .set("ambient", [0.1, 0.2, 0.3])
            .text(),
    )
    .unwrap();
    assert_eq!(scene.raster.materials[0].k_amb, Some(Vec3A::splat(0.1)));
    let l = &scene.punctual_lights;
    let ambient = &scene.raster.light_ambient;
    assert_eq!((l.len(), ambient.len()), (3, 3));
    assert_eq!(
        l[0].kind,
        PunctualKind::Point {
            position: Vec3A::new(1.0, 2.0, 3.0),
            attenuation: [0.0, 0.0, 1.0]
        }
    );
    assert_eq!((l[0].intensity, ambient[0]), (Vec3A::ONE, Vec3A::ZERO));
    match l[1].kind {
        PunctualKind::Spot {
            direction,
            beam_width,
            cut_off,
            attenuation,
            ..
        } => {
            assert_eq!(direction, Vec3A::NEG_Y);
            assert!((beam_width - 15f32.to_radians()).abs() < 1e-7);
            assert!((cut_off - 30f32.to_radians()).abs() < 1e-7);
            assert_eq!(attenuation, [1.0, 0.0, 0.0]);
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(l[1].intensity, Vec3A::new(2.0, 1.0, 0.0));
    assert_eq!(
        ambient[1],
        Vec3A::new(0.5, 0.25, 0.0),
        "ambient = number times color"
    );
    assert_eq!(ambient[2], Vec3A::new(0.1, 0.2, 0.3));
    let r = scene.raster.settings;
    assert!(!r.headlight && r.ambient == Vec3A::ZERO);
    assert_eq!(
        (r.model, r.shading, r.output),
        (
            LightingModel::BlinnPhong,
            ShadingMethod::Phong,
            OutputMode::Clamp
        )
    );

    let scene = parse(
        &small_camera()
            .raster("headlight", true)
            .raster("ambient", [0.2; 3])
            .raster("model", "phong")
            .raster("shading", "gouraud")
            .raster("clamp", false)
            .raster("backface_culling", true)
            .raster("supersampling", 3)
            .raster("sphere_segments", 10)
            .text(),
    )
    .unwrap();
    let r = scene.raster.settings;
    assert!(r.headlight && r.backface_culling);
    assert_eq!(r.ambient, Vec3A::splat(0.2));
    assert_eq!(
        (
            r.model,
            r.shading,
            r.output,
            r.supersampling,
            r.sphere_segments
        ),
        (
            LightingModel::Phong,
            ShadingMethod::Gouraud,
            OutputMode::Scale,
            3,
            10
        )
    );
}

#[test]
fn bad_lights_and_raster_tables_are_clear_errors() {
    let head = small_camera().text();
    let cases = [
        (
            "[[light]]\ntype = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\nbeam_width = 40\ncut_off_angle = 30",
            &["test.toml", "light #1 (spot)", "beam_width"][..],
        ),
        (
            "[[light]]\ntype = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\nbeam_width = 10\ncutoff = 30",
            &["test.toml", "cutoff"][..],
        ),
        (
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\n[[light]]\ntype = \"directional\"\ndirection = [0, 0, 0]",
            &["light #2 (directional)", "direction", "non-zero"][..],
        ),
        (
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = -1",
            &["light #1 (point)", "intensity"][..],
        ),
        (
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nattenuation = [0, 0, 0]",
            &["light #1 (point)", "attenuation"][..],
        ),
        (
            "[[light]]\ntype = \"area\"\nposition = [0, 1, 0]",
            &["test.toml", "area"][..],
        ),
        (
            "[raster]\nshading = \"smooth\"",
            &["test.toml", "smooth", "gouraud"][..],
        ),
        (
            "[raster]\nsupersampling = 0",
            &["[raster] supersampling"][..],
        ),
        ("[raster]\nambient = [0, -1, 0]", &["[raster] ambient"][..]),
    ];
    for (body, needles) in cases {
        let err = format!("{:#}", parse(&format!("{head}\n{body}")).unwrap_err());
        for n in needles {
            assert!(err.contains(n), "error for\n{body}\nlacks \"{n}\": {err}");
        }
    }
}

/// The closed box [-1, 1]^3 of Lambert walls, seen from inside looking down
/// at the floor, lit only by a point light at height `y` above the centre.
fn box_with_point_light(y: f64) -> Scene {
    let text = std::fs::read_to_string(common::scene_path("furnace_box.toml"))
        .unwrap()
        .replace("emission = [0.5, 0.5, 0.5]", "")
        .replace(
            "position = [0.3, -0.2, 0.1]\nlook_at = [1, 1, 2]",
            "position = [0, 0, 0]\nlook_at = [0, -1, 0]\nup = [0, 0, -1]",
        )
        .replace("fov = 100", "fov = 60");
    parse(&format!(
        "{text}\n[[light]]\ntype = \"point\"\nposition = [0, {y}, 0]\nintensity = 2\n"
    ))
    .unwrap()
}

/// A point light 1e-4 outside the ceiling of a closed box leaves the box
/// black: its shadow rays must reach the ceiling. (They used to end at
/// 1 - 1e-4 of the distance to the light, 2e-4 short of it from the floor,
/// and the floor was lit.) A light 1e-4 inside the box, or on the ceiling
/// itself, lights every pixel of the floor: the shadow ray ends at the light
/// moved towards the vertex by the ray-origin offset, a few ULPs.
#[test]
fn a_point_light_just_outside_a_closed_box_lights_nothing_inside() {
    let outside = trace(&box_with_point_light(1.0 + 1e-4));
    let lit: Vec<usize> = (0..outside.pixels.len())
        .filter(|&i| outside.pixels[i].beauty.mean != DVec3::ZERO)
        .collect();
    assert!(
        lit.is_empty(),
        "{} of {} pixels lit through the ceiling, e.g. pixel {} = {}",
        lit.len(),
        outside.pixels.len(),
        lit[0],
        outside.pixels[lit[0]].beauty.mean
    );
    for y in [1.0 - 1e-4, 1.0] {
        let inside = trace(&box_with_point_light(y));
        assert!(
            inside
                .pixels
                .iter()
                .all(|p| p.beauty.mean.min_element() > 0.0),
            "a light at y = {y} inside the box leaves pixels black"
        );
    }
}
