//! `rendeq export mitsuba`: the XML names the same camera, film, integrator,
//! shapes, materials and emitters; quads land where rendeq puts them; the
//! lat-long map written for Mitsuba, read with Mitsuba's addressing (rows on
//! the poles), gives rendeq's sky in every direction; and what has no
//! Mitsuba 3 counterpart is an error naming it. Running Mitsuba itself is
//! the opt-in `tests/peers/mitsuba_crosscheck.sh`.

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use glam::{Vec2, Vec3, Vec3A};
use rendeq::export::mitsuba::{export, rectangle_to_world, write};
use rendeq::light::environment::latlong_uv;

fn count(hay: &str, needle: &str) -> usize {
    hay.matches(needle).count()
}

#[test]
fn cornell_box_exports_camera_film_integrator_shapes_and_emitter() {
    let e = export(&scene_path("cornell.toml"), "unused.exr").unwrap();
    let x = &e.xml;
    assert!(x.starts_with("<?xml") && x.contains("<scene version=\"3.0.0\">"));
    assert!(x.contains("<integer name=\"max_depth\" value=\"-1\"/>"));
    assert!(x.contains("<integer name=\"rr_depth\" value=\"3\"/>"));
    assert!(
        x.contains("<string name=\"fov_axis\" value=\"x\"/>") && x.contains("value=\"39.3077\"")
    );
    assert!(
        x.contains("<lookat origin=\"278, 273, -800\" target=\"278, 273, 0\" up=\"0, 1, 0\"/>")
    );
    assert!(x.contains("<rfilter type=\"box\"/>") && x.contains("<sampler type=\"independent\">"));
    assert!(
        x.contains("<default name=\"spp\" value=\"256\"/>")
            && x.contains("<default name=\"width\" value=\"256\"/>")
    );
    assert_eq!(count(x, "<shape type=\"obj\">"), 8);
    assert_eq!(
        count(x, "<boolean name=\"face_normals\" value=\"true\"/>"),
        8
    );
    assert_eq!(count(x, "<bsdf type=\"twosided\""), 4);
    assert_eq!(count(x, "<emitter type=\"area\">"), 1);
    assert!(x.contains("<rgb name=\"radiance\" value=\"18.387, 13.9873, 6.75357\"/>"));
    assert!(e.envmap.is_none());
    // every file it names exists
    for line in x.lines().filter(|l| l.contains("name=\"filename\"")) {
        let path = line
            .split("value=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert!(Path::new(path).is_file(), "{path}");
    }
}

#[test]
fn quads_become_rectangles_on_the_same_corners_and_side() {
    let (c, u, v) = (
        Vec3::new(-1.0, 2.0, 0.5),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 0.5, 1.5),
    );
    let m = rectangle_to_world(c, u, v);
    for (s, t) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.25, 0.75)] {
        // Mitsuba's uv at local (x, y) is ((x + 1)/2, (y + 1)/2), its v from
        // the image's top: rendeq's (s, t), t from the bottom, is there
        let (mu, mv) = (s, 1.0 - t);
        let p = m.transform_point3(Vec3::new(2.0 * mu - 1.0, 2.0 * mv - 1.0, 0.0));
        assert!((p - (c + s * u + t * v)).length() < 1e-5, "{s} {t}: {p}");
    }
    // Mitsuba's +z normal, carried by the inverse transpose and turned by
    // flip_normals, is rendeq's u x v
    let n = -(m.matrix3.inverse().transpose() * Vec3A::Z);
    assert!(n.normalize().dot(Vec3A::from(u.cross(v).normalize())) > 0.9999);
    let e = export(&scene_path("furnace_box.toml"), "unused.exr").unwrap();
    assert_eq!(count(&e.xml, "<shape type=\"rectangle\">"), 6);
    assert_eq!(count(&e.xml, "<emitter type=\"area\">"), 6);
}

#[test]
fn what_mitsuba_lacks_is_an_error_naming_it() {
    let err = |file: &str| format!("{:#}", export(&scene_path(file), "e.exr").err().unwrap());
    // a specular texture: the plugin has none (the scene copied elsewhere,
    // its files named by absolute paths)
    let dir = tempfile::tempdir().unwrap();
    let scenes = scene_path("textured.toml").parent().unwrap().to_path_buf();
    let text = std::fs::read_to_string(scene_path("textured.toml"))
        .unwrap()
        .replace("\"textured/", &format!("\"{}/textured/", scenes.display()))
        .replace("\"env/", &format!("\"{}/env/", scenes.display()))
        .replacen(
            "kd_texture = ",
            &format!(
                "ks_texture = \"{}/textured/grid.png\"\nkd_texture = ",
                scenes.display()
            ),
            1,
        );
    let scene = dir.path().join("specular_texture.toml");
    std::fs::write(&scene, text).unwrap();
    let e = format!("{:#}", export(&scene, "e.exr").err().unwrap());
    assert!(
        e.contains("ks_texture and shininess_texture are not exported"),
        "{e}"
    );
    assert!(err("sky_sphere.toml").contains("[[light]]"));
    // two-sided emitter
    assert!(err("furnace_sphere.toml").contains("two-sided"));
    // and the CLI exits 1 without writing
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("e.xml");
    let out = Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .args([
            "export",
            "mitsuba",
            scene_path("sky_sphere.toml").to_str().unwrap(),
            "-o",
            xml.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(!xml.exists());
}

/// Mitsuba's `envmap` lookup as documented for 3.9.1: u = atan2(d.x, -d.z) / 2 pi
/// on texel-centred columns, v = acos(d.y) / pi on rows 0 ... H - 1 at the
/// poles, bilinear, wrapping in u and clamped in v; `to_world` a rotation
/// about +Y and `scale` a factor.
fn mitsuba_lookup(
    map: &[[f32; 3]],
    w: u32,
    h: u32,
    d_world: Vec3A,
    rotate_y: f32,
    scale: f32,
) -> Vec3 {
    let d = glam::Mat3A::from_rotation_y(rotate_y.to_radians()).transpose() * d_world;
    let uv: Vec2 = latlong_uv(d);
    let x = uv.x as f64 * w as f64 - 0.5;
    let y = uv.y as f64 * (h - 1) as f64;
    let (x0, y0) = (x.floor(), y.floor().min((h - 2) as f64));
    let (fx, fy) = (x - x0, y - y0);
    let at = |i: i64, j: i64| -> Vec3 {
        let i = i.rem_euclid(w as i64) as usize;
        let j = j.clamp(0, h as i64 - 1) as usize;
        Vec3::from_array(map[j * w as usize + i])
    };
    let (i, j) = (x0 as i64, y0 as i64);
    let top = at(i, j) * (1.0 - fx as f32) + at(i + 1, j) * fx as f32;
    let bottom = at(i, j + 1) * (1.0 - fx as f32) + at(i + 1, j + 1) * fx as f32;
    (top * (1.0 - fy as f32) + bottom * fy as f32) * scale
}

#[test]
fn the_latlong_map_in_mitsubas_addressing_is_the_same_sky() {
    let dir = tempfile::tempdir().unwrap();
    let sky = scene_path("env/sky.exr").display().to_string();
    let toml = SceneBuilder::camera([0.0, 0.0, 5.0], [0.0; 3], 30.0, [8, 8])
        .material("lambert", "m")
        .sphere([0.0; 3], 1.0, "m")
        .latlong_sky(&sky)
        .set("scale", 2.0)
        .set("rotate_y", 30.0)
        .write(dir.path(), "sky.toml");
    let xml = dir.path().join("out.xml");
    write(&toml, &xml).unwrap();
    let text = std::fs::read_to_string(&xml).unwrap();
    assert!(
        text.contains("out_envmap.exr")
            && text.contains("<rotate y=\"1\" angle=\"30\"/>")
            && text.contains("value=\"2\"")
    );
    let (w, h, ch) = rendeq::image_io::read_exr(&dir.path().join("out_envmap.exr")).unwrap();
    let map: Vec<[f32; 3]> = (0..ch["R"].len())
        .map(|i| [ch["R"][i], ch["G"][i], ch["B"][i]])
        .collect();
    let scene = rendeq::scene::load_scene(&toml).unwrap();
    let env = scene.environment.as_ref().unwrap();
    let (tw, th) = match env.map() {
        rendeq::light::environment::EnvMap::LatLong(t) => (t.width, t.height),
        _ => unreachable!(),
    };
    assert_eq!((w, h), (tw, 2 * th + 1));
    let mut rng = rendeq::sampler::Sampler::new(3, 1, 4);
    let mut worst = 0.0f32;
    for _ in 0..20_000 {
        let d = rendeq::warp::square_to_uniform_sphere(rng.next_2d());
        let a = Vec3::from(env.lookup(d));
        let b = mitsuba_lookup(&map, w, h, d, 30.0, 2.0);
        // f32 rounding of the two interpolations only
        let err = (a - b).abs().max_element() / a.max_element().max(1e-3);
        worst = worst.max(err);
    }
    assert!(worst < 2e-4, "largest relative difference {worst}");
    // negative control: the original map read with Mitsuba's rows is another sky
    let (ow, oh, och) = rendeq::image_io::read_exr(&scene_path("env/sky.exr")).unwrap();
    let raw: Vec<[f32; 3]> = (0..och["R"].len())
        .map(|i| [och["R"][i], och["G"][i], och["B"][i]])
        .collect();
    let mut worst_raw = 0.0f32;
    for _ in 0..20_000 {
        let d = rendeq::warp::square_to_uniform_sphere(rng.next_2d());
        let a = Vec3::from(env.lookup(d));
        let b = mitsuba_lookup(&raw, ow, oh, d, 30.0, 2.0);
        worst_raw = worst_raw.max((a - b).abs().max_element() / a.max_element().max(1e-3));
    }
    assert!(
        worst_raw > 100.0 * worst,
        "the copied map differs by only {worst_raw}"
    );
}

/// An OBJ's shading normals carry over: its own `vn`, or rendeq's smooth
/// ones (`smooth_normals`, angle-weighted as Mitsuba computes them when
/// `face_normals` is false), or flat facets; a file's `vn` replaced by smooth
/// ones has no Mitsuba counterpart.
#[test]
fn obj_normals_carry_over_as_face_normals_or_not() {
    let e = export(&scene_path("bench/bunny_sky.toml"), "unused.exr").unwrap();
    assert!(
        e.xml
            .contains("<boolean name=\"face_normals\" value=\"false\"/>")
    );
    let e = export(&scene_path("cornell.toml"), "unused.exr").unwrap();
    assert!(
        !e.xml
            .contains("<boolean name=\"face_normals\" value=\"false\"/>")
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",
    )
    .unwrap();
    let scene = SceneBuilder::camera([0.0, 0.0, 3.0], [0.0; 3], 40.0, [8, 8])
        .material("lambert", "m")
        .obj("tri.obj", Some("m"))
        .set("smooth_normals", true)
        .write(dir.path(), "s.toml");
    let Err(err) = export(&scene, "unused.exr") else {
        panic!("exported smooth_normals over a file's vn")
    };
    let err = format!("{err:#}");
    assert!(
        err.contains("smooth_normals") && err.contains("vn"),
        "{err}"
    );
}
