//! `rendeq raster`: outputs, flags and errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use rendeq::image_io::read_exr;
use rendeq::raster::{
    DrawOptions, LightingModel, RasterScene, ShadingMethod, no_environment, rasterize,
};
use rendeq::scene::load_scene;

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/shading.toml")
}

fn rendeq(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .args(args)
        .output()
        .expect("run rendeq")
}

#[test]
fn writes_exr_and_png_and_the_exr_holds_the_library_render() {
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("out.exr");
    let scene = scene_path();
    let out = rendeq(&[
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let scene = scene_path();
    let out = rendeq(&[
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let scene = scene_path();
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
