//! `rendeq raster`: outputs, flags and errors.

mod common;

use common::{SceneBuilder, rendeq, rendeq_ok, scene_path};
use rendeq::image_io::read_exr;
use rendeq::raster::{
    DrawOptions, LightingModel, RasterScene, ShadingMethod, no_environment, rasterize,
};
use rendeq::scene::load_scene;

#[test]
fn writes_exr_and_png_and_the_exr_holds_the_library_render() {
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("out.exr");
    let scene = scene_path("shading.toml");
    rendeq_ok(&[
        "raster",
        scene.to_str().unwrap(),
        "-o",
        exr.to_str().unwrap(),
        "--resolution",
        "40x30",
        "--shading",
        "gouraud",
        "--model",
        "phong",
    ]);
    let png = dir.path().join("out.png");
    assert!(png.is_file(), "the PNG is written beside the EXR");
    let decoded = image::open(&png).unwrap();
    assert_eq!((decoded.width(), decoded.height()), (40, 30));

    let (w, h, ch) = read_exr(&exr).unwrap();
    assert_eq!((w, h), (40, 30));
    for name in ["R", "G", "B", "raw.R", "raw.G", "raw.B"] {
        assert!(ch.contains_key(name), "missing channel {name}");
    }
    let mut s = load_scene(&scene).unwrap();
    s.set_resolution(40, 30).unwrap();
    s.raster.settings.shading = ShadingMethod::Gouraud;
    s.raster.settings.model = LightingModel::Phong;
    let img = rasterize(
        &RasterScene::from_scene(&s).unwrap(),
        &s.camera,
        &no_environment,
        &DrawOptions::default(),
    );
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        let color: Vec<f32> = img.color.iter().map(|p| p[c]).collect();
        let raw: Vec<f32> = img.raw.iter().map(|p| p[c]).collect();
        assert_eq!(ch[*name], color, "channel {name}");
        assert_eq!(ch[&format!("raw.{name}")], raw, "channel raw.{name}");
    }
}

#[test]
fn png_output_gets_an_exr_beside_it_and_scaling_keeps_colours_below_one() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("shaded.png");
    let scene = scene_path("shading.toml");
    rendeq_ok(&[
        "raster",
        scene.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--resolution",
        "32x24",
        "--clamp",
        "false",
        "--supersampling",
        "2",
    ]);
    assert!(png.is_file());
    let (_, _, ch) = read_exr(&dir.path().join("shaded.exr")).unwrap();
    // the light pool on the floor exceeds 1 before the output stage
    assert!(ch["raw.R"].iter().any(|&v| v > 1.0));
    for c in ["R", "G", "B"] {
        assert!(
            ch[c].iter().all(|&v| v <= 1.0 + 1e-6),
            "channel {c} exceeds 1"
        );
    }
}

#[test]
fn bad_output_extension_and_missing_scene_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let jpg = dir.path().join("x.jpg");
    let scene = scene_path("shading.toml");
    let out = rendeq(&[
        "raster",
        scene.to_str().unwrap(),
        "-o",
        jpg.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("x.jpg") && err.contains(".png or .exr"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
    );

    let out = rendeq(&["raster", "no/such/scene.toml"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/scene.toml"), "{err}");

    let out = rendeq(&["raster", scene.to_str().unwrap(), "--shading", "smooth"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("gouraud"));
}

/// A white floor under a small square lamp facing down, seen from above: the
/// camera's centre ray hits the floor right below the lamp.
fn lamp_over_floor() -> SceneBuilder {
    SceneBuilder::camera([0.0, 1.0, 3.0], [0.0; 3], 40.0, [33, 33])
        .lambert("floor", [0.5; 3])
        .emitter("lamp", [10.0; 3])
        .quad([-2.0, 0.0, 2.0], [4.0, 0.0, 0.0], [0.0, 0.0, -4.0], "floor")
        .quad([-0.1, 2.0, -0.1], [0.2, 0.0, 0.0], [0.0, 0.0, 0.2], "lamp")
}

/// Area lights do not light the rasterizer: the floor stays black, and a
/// warning names `--area-lights point`. With that option each area light is a
/// point light at its centroid with intensity L A and a cosine falloff (the
/// stand-in `compare` uses), so in radiometric mode the floor right below the
/// lamp has the radiance kd/pi L A / d^2.
#[test]
fn area_lights_light_the_raster_only_as_point_stand_ins() {
    let dir = tempfile::tempdir().unwrap();
    let scene = lamp_over_floor().write(dir.path(), "lamp.toml");
    let exr = dir.path().join("out.exr");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "raster",
            scene.to_str().unwrap(),
            "--radiometric",
            "-o",
            exr.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = rendeq(&args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{err}");
        let (w, h, ch) = read_exr(&exr).unwrap();
        let centre = ((h / 2) * w + w / 2) as usize;
        (
            err,
            [0, 1, 2].map(|c| ch[["raw.R", "raw.G", "raw.B"][c]][centre]),
        )
    };
    let (err, floor) = run(&[]);
    assert!(
        err.contains("warning")
            && err.contains("has no light")
            && err.contains("--area-lights point"),
        "{err}"
    );
    assert_eq!(floor, [0.0; 3], "nothing lights the floor");

    let (err, floor) = run(&["--area-lights", "point"]);
    assert!(!err.contains("warning"), "{err}");
    let want = 0.5 / std::f32::consts::PI * (10.0 * 0.2 * 0.2) / (2.0 * 2.0);
    for c in floor {
        assert!((c / want - 1.0).abs() < 1e-4, "{c} vs {want}");
    }
}
