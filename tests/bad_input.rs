//! Bad scene files get a clear error naming the file and the problem; none panics.

mod common;

use std::path::Path;
use std::process::Command;

use common::SceneBuilder;

/// A scene that loads: an OBJ triangle (`tri.obj`, [`TRI`]) and a square lamp
/// above it. The tests edit its text.
fn good() -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, -3.0], [0.0; 3], 40.0, [8, 8])
        .lambert("white", [0.5; 3])
        .emitter("light", [1.0; 3])
        .obj("tri.obj", Some("white"))
        .quad([-1.0, 2.0, -1.0], [2.0, 0.0, 0.0], [0.0, 0.0, 2.0], "light")
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// Writes `scene` (and the OBJ files it uses) to a temp dir and loads it.
fn load_err(scene: &str, objs: &[(&str, &str)]) -> String {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in objs {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, scene).unwrap();
    match rendeq::scene::load_scene(&path) {
        Ok(_) => panic!("scene loaded but should fail:\n{scene}"),
        Err(e) => format!("{e:#}"),
    }
}

fn expect(scene: &str, objs: &[(&str, &str)], needles: &[&str]) {
    let msg = load_err(scene, objs);
    assert!(
        msg.contains("bad.toml"),
        "error does not name the scene file: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "error lacks \"{n}\": {msg}");
    }
}

#[test]
fn the_good_scene_loads() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tri.obj"), TRI).unwrap();
    std::fs::write(dir.path().join("good.toml"), good().text()).unwrap();
    rendeq::scene::load_scene(dir.path().join("good.toml")).unwrap();
}

#[test]
fn missing_field() {
    expect(
        &good().text().replace("fov = 40\n", ""),
        &[("tri.obj", TRI)],
        &["missing field `fov`", "line"],
    );
}

#[test]
fn unknown_field() {
    expect(
        &good()
            .text()
            .replace("albedo = [0.5, 0.5, 0.5]", "albdo = [0.5, 0.5, 0.5]"),
        &[("tri.obj", TRI)],
        &["unknown field `albdo`", "line"],
    );
    expect(
        &good().text().replace("fov = 40", "fov = 40\nfocal = 3"),
        &[("tri.obj", TRI)],
        &["unknown field `focal`"],
    );
}

#[test]
fn wrong_type() {
    expect(
        &good().text().replace("fov = 40", "fov = \"wide\""),
        &[("tri.obj", TRI)],
        &["fov", "line"],
    );
    expect(
        &good()
            .text()
            .replace("resolution = [8, 8]", "resolution = [8]"),
        &[("tri.obj", TRI)],
        &["resolution"],
    );
}

#[test]
fn unknown_type_tag() {
    expect(
        &good().text().replace("type = \"quad\"", "type = \"disk\""),
        &[("tri.obj", TRI)],
        &["disk"],
    );
}

#[test]
fn missing_obj() {
    expect(&good().text(), &[], &["tri.obj", "not found", "shape #1"]);
}

#[test]
fn unknown_material_name() {
    expect(
        &good()
            .text()
            .replace("material = \"white\"", "material = \"chalk\""),
        &[("tri.obj", TRI)],
        &["unknown material \"chalk\"", "shape #1"],
    );
}

#[test]
fn nan_vertex() {
    expect(
        &good().text(),
        &[("tri.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")],
        &["tri.obj", "vertex 2", "not finite"],
    );
}

#[test]
fn zero_area_emitter() {
    expect(
        &good()
            .text()
            .replace("edge_v = [0, 0, 2]", "edge_v = [4, 0, 0]"),
        &[("tri.obj", TRI)],
        &["shape #2", "zero area"],
    );
    // an OBJ emitter whose only triangle is degenerate
    let scene = good().text().replace(
        "file = \"tri.obj\"\nmaterial = \"white\"",
        "file = \"tri.obj\"\nmaterial = \"light\"",
    );
    expect(
        &scene,
        &[("tri.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")],
        &["zero area"],
    );
}

#[test]
fn zero_resolution() {
    expect(
        &good()
            .text()
            .replace("resolution = [8, 8]", "resolution = [0, 8]"),
        &[("tri.obj", TRI)],
        &["resolution", "[camera]"],
    );
}

#[test]
fn impossible_parameters() {
    expect(
        &good().text().replace("fov = 40", "fov = 180"),
        &[("tri.obj", TRI)],
        &["fov"],
    );
    // reported at the line of the material's header
    let text = good().text();
    let header = 1 + text.lines().position(|l| l == "[[material]]").unwrap();
    expect(
        &text.replace("albedo = [0.5, 0.5, 0.5]", "albedo = [1.5, 0.5, 0.5]"),
        &[("tri.obj", TRI)],
        &[&format!("line {header}: material #1 \"white\""), "albedo"],
    );
    expect(
        &good()
            .text()
            .replace("albedo = [0.5, 0.5, 0.5]", "albedo = [-0.1, 0.5, 0.5]"),
        &[("tri.obj", TRI)],
        &["albedo"],
    );
    expect(
        &good().render("spp", 0).text(),
        &[("tri.obj", TRI)],
        &["spp"],
    );
    expect(
        &good().render("max_depth", -2).text(),
        &[("tri.obj", TRI)],
        &["max_depth"],
    );
    for rr in [0, -1] {
        expect(
            &good().render("rr_depth", rr).text(),
            &[("tri.obj", TRI)],
            &["rr_depth"],
        );
    }
    expect(
        &good()
            .text()
            .replace("look_at = [0, 0, 0]", "look_at = [0, 0, -3]"),
        &[("tri.obj", TRI)],
        &["look_at"],
    );
    expect(
        &good().sphere([0.0; 3], -1.0, "white").text(),
        &[("tri.obj", TRI)],
        &["shape #3", "radius"],
    );
    expect(
        &good().text().replace(
            "material = \"white\"\n",
            "material = \"white\"\ntransform = { scale = [1, 0, 1] }\n",
        ),
        &[("tri.obj", TRI)],
        &["singular"],
    );
    // a small scale (millimetres to kilometres, say) is not singular
    let small = good().text().replace(
        "material = \"white\"\n",
        "material = \"white\"\ntransform = { scale = [1e-4, 1e-4, 1e-4] }\n",
    );
    assert!(small.contains("1e-4"));
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tri.obj"), TRI).unwrap();
    std::fs::write(dir.path().join("s.toml"), &small).unwrap();
    rendeq::scene::load_scene(dir.path().join("s.toml")).expect("scale 1e-4 loads");
    expect(
        &good().material("lambert", "white").text(),
        &[("tri.obj", TRI)],
        &["material #3 \"white\": the name \"white\" is already used by material #1 \"white\""],
    );
}

/// Runs `rendeq render` with `args`; returns the exit status and stderr.
fn render_cli(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let r = Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .arg("render")
        .args(args)
        .output()
        .unwrap();
    (
        r.status.code(),
        String::from_utf8_lossy(&r.stderr).into_owned(),
    )
}

/// The CLI reports the error and exits with status 1, not a panic (101), and
/// writes no output file.
#[test]
fn cli_reports_errors_without_panicking() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("broken.toml");
    std::fs::write(
        &scene,
        good().text().replace("fov = 40", "fov = 40\nzoom = 2"),
    )
    .unwrap();
    let out = dir.path().join("never.exr");
    let o = |s: &str| std::ffi::OsString::from(s);
    let (code, err) = render_cli(&[scene.as_os_str(), &o("-o"), out.as_os_str()]);
    assert_eq!(code, Some(1));
    assert!(err.contains("broken.toml") && err.contains("zoom"), "{err}");
    assert!(!out.exists() && !Path::new(&out.with_extension("png")).exists());
    let (code, err) = render_cli(&[&o("/nonexistent/scene.toml")]);
    assert_eq!(code, Some(1));
    assert!(err.contains("/nonexistent/scene.toml"));
    let (code, _) = render_cli(&[scene.as_os_str(), &o("--resolution"), &o("0x5")]);
    assert_eq!(code, Some(2), "clap rejects the flag value");
    let good = good().write(dir.path(), "good.toml");
    std::fs::write(dir.path().join("tri.obj"), TRI).unwrap();
    // each: extra arguments, the output it must not write, what stderr must name
    let png = dir.path().join("out.png");
    let cases: [(Vec<std::ffi::OsString>, &Path, &str); 3] = [
        (
            vec![o("--rr-depth"), o("0"), o("-o"), out.clone().into()],
            &out,
            "--rr-depth",
        ),
        // -o out.png would have the PNG overwrite the EXR
        (vec![o("-o"), png.clone().into()], &png, "out.png"),
        // a film far beyond any machine's memory is an error, not an abort
        (
            vec![
                o("--resolution"),
                o("100000x100000"),
                o("-o"),
                out.clone().into(),
            ],
            &out,
            "resolution 100000x100000",
        ),
    ];
    for (extra, never, needle) in cases {
        let mut args = vec![good.as_os_str()];
        args.extend(extra.iter().map(|a| a.as_os_str()));
        let (code, err) = render_cli(&args);
        assert_eq!(code, Some(1), "{needle}: {err}");
        assert!(err.contains(needle), "{err}");
        assert!(!never.exists(), "{needle}: wrote {}", never.display());
    }
}

/// A zero or non-finite vertex normal, a non-finite texture coordinate, and a
/// textured material on a mesh without texture coordinates are errors: each
/// would otherwise be dropped or defaulted, a silently wrong image.
#[test]
fn bad_vertex_attributes_and_textures_without_uvs() {
    let zero_vn = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n";
    expect(
        &good().text(),
        &[("tri.obj", zero_vn)],
        &["tri.obj", "normal of vertex", "zero"],
    );
    let nan_vt = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt NaN 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    expect(
        &good().text(),
        &[("tri.obj", nan_vt)],
        &["tri.obj", "texture coordinate", "not finite"],
    );
    let dir = tempfile::tempdir().unwrap();
    image::RgbImage::new(2, 2)
        .save(dir.path().join("tex.png"))
        .unwrap();
    std::fs::write(dir.path().join("tri.obj"), TRI).unwrap();
    let scene = dir.path().join("bad.toml");
    std::fs::write(
        &scene,
        good().text().replace(
            "albedo = [0.5, 0.5, 0.5]",
            "albedo = [0.5, 0.5, 0.5]\nalbedo_texture = \"tex.png\"",
        ),
    )
    .unwrap();
    let msg = format!(
        "{:#}",
        rendeq::scene::load_scene(&scene)
            .map(|_| ())
            .expect_err("must fail")
    );
    assert!(
        msg.contains("tri.obj") && msg.contains("no texture coordinates") && msg.contains("white"),
        "{msg}"
    );
}
