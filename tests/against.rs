//! `rendeq validate SCENE --against mitsuba`. Without Mitsuba (what CI has)
//! it is a clear error, exit 1, before anything renders: a Python that lacks
//! the package, found on PATH or named by RENDEQ_PYTHON, or no Python at
//! all; a scene Mitsuba cannot render is one too. The real comparison needs
//! `pip install mitsuba` and is opt-in:
//! `cargo test --release --test against -- --ignored`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{SceneBuilder, text};

fn scene(name: &str) -> String {
    common::s(&common::scene_path(name)).to_string()
}

/// A stand-in `python3` in `dir` that runs `body` (a shell script).
fn fake_python(dir: &Path, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join("python3");
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn validate(args: &[&str], python: Option<&Path>, path: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rendeq"));
    c.arg("validate").args(args).env_remove("RENDEQ_PYTHON");
    if let Some(p) = python {
        c.env("RENDEQ_PYTHON", p);
    }
    if let Some(p) = path {
        c.env("PATH", p);
    }
    c.output().unwrap()
}

const NO_MITSUBA: &str = "echo \"Traceback (most recent call last):\" >&2\n\
    echo \"ModuleNotFoundError: No module named 'mitsuba'\" >&2\nexit 1";

/// The error names the package and how to install it, exits 1 (not a panic,
/// not clap's 2) and comes before any render (nothing on stdout).
fn assert_missing(out: &Output, why: &str) {
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--against mitsuba needs the mitsuba Python package")
            && err.contains("pip install mitsuba")
            && err.contains(why),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(text(&out.stdout).is_empty(), "rendered before failing");
}

/// A Mitsuba XML scene written for Mitsuba (a bare diffuse floor and box, a
/// flipped rectangle lamp, a constant sky), with its film size a parameter.
const MITSUBA_SCENE: &str = r#"<scene version="3.0.0">
    <default name="res" value="48"/>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 6" target="0, 0.5, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="$res"/><integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
        <bsdf type="diffuse"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.5"/><rotate y="1" angle="25"/><translate y="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.2, 0.1"/></bsdf>
    </shape>
    <shape type="rectangle">
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="0.5"/><translate y="2.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="10, 9, 8"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.2, 0.25, 0.3"/></emitter>
</scene>
"#;

/// The user's own Mitsuba XML against Mitsuba (needs `pip install
/// mitsuba`): rendered by Mitsuba as it is, with rendeq's `-D`; every peer
/// row passes.
#[test]
#[ignore = "needs Mitsuba 3: pip install mitsuba"]
fn a_mitsuba_xml_scene_agrees_with_mitsuba() {
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("s.xml");
    std::fs::write(&xml, MITSUBA_SCENE).unwrap();
    let json = dir.path().join("report.json");
    let args = [
        common::s(&xml),
        "-D",
        "res=40",
        "--against",
        "mitsuba",
        "--runs",
        "4",
        "--json",
        common::s(&json),
    ];
    assert_peer_rows_pass(&args, &json, "s.xml");
}

/// Runs `validate args` with the Mitsuba of RENDEQ_PYTHON and asserts that
/// its report at `json` has the three `peer` rows, all passing.
fn assert_peer_rows_pass(args: &[&str], json: &Path, what: &str) {
    let python = std::env::var_os("RENDEQ_PYTHON").map(PathBuf::from);
    let out = validate(args, python.as_deref(), None);
    println!("{}", text(&out.stdout));
    let rows: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(json)
            .unwrap_or_else(|_| panic!("{what}: no report: {}", text(&out.stderr))),
    )
    .unwrap();
    let peer: Vec<_> = rows
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["family"] == "peer")
        .collect();
    assert_eq!(peer.len(), 3, "{what}: {rows}");
    for r in peer {
        assert_eq!(r["pass"], true, "{what}: {r}");
    }
}

#[test]
fn without_mitsuba_the_error_says_how_to_install_it() {
    let dir = tempfile::tempdir().unwrap();
    let cornell = scene("cornell.toml");
    let args = ["--against", "mitsuba", cornell.as_str(), "--spp", "2"];

    // the python3 on PATH lacks the package
    fake_python(dir.path(), NO_MITSUBA);
    let out = validate(&args, None, Some(dir.path()));
    assert_missing(&out, "No module named 'mitsuba'");

    // RENDEQ_PYTHON names one that lacks it
    let other = tempfile::tempdir().unwrap();
    let py = fake_python(other.path(), NO_MITSUBA);
    let out = validate(&args, Some(&py), None);
    assert_missing(&out, "No module named 'mitsuba'");

    // no Python at all
    let empty = tempfile::tempdir().unwrap();
    let out = validate(&args, None, Some(empty.path()));
    assert_missing(&out, "cannot run `python3`");
    let out = validate(&args, Some(&dir.path().join("no-such-python")), None);
    assert_missing(&out, "no-such-python");
}

#[test]
fn the_flags_are_checked_before_anything_renders() {
    let dir = tempfile::tempdir().unwrap();
    let cornell = scene("cornell.toml");
    // a Python that has Mitsuba, as far as rendeq can tell before rendering
    let py = fake_python(dir.path(), "echo scalar_rgb llvm_ad_rgb");

    // the suite has no scene to compare
    let out = validate(&["--against", "mitsuba"], Some(&py), None);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--against compares a scene: give SCENE"),
        "{err}"
    );

    // one run has no spread
    let args = [cornell.as_str(), "--against", "mitsuba", "--runs", "1"];
    let out = validate(&args, Some(&py), None);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--runs must be >= 2"), "{err}");

    // --runs without --against is a malformed command line
    let out = validate(&[cornell.as_str(), "--runs", "4"], Some(&py), None);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));

    // a scene Mitsuba cannot render (punctual lights) fails at once, named
    let lit = scene("sky_sphere.toml");
    let out = validate(&[lit.as_str(), "--against", "mitsuba"], Some(&py), None);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("exporting") && err.contains("sky_sphere.toml") && err.contains("[[light]]"),
        "{err}"
    );
    assert!(text(&out.stdout).is_empty(), "rendered before failing");

    // a Mitsuba XML scene is rendered by Mitsuba as it is: its own film
    let xml = dir.path().join("s.xml");
    std::fs::write(&xml, MITSUBA_SCENE).unwrap();
    let args = [
        common::s(&xml),
        "--against",
        "mitsuba",
        "--resolution",
        "32x32",
    ];
    let out = validate(&args, Some(&py), None);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("Mitsuba renders its own film"), "{err}");
}

/// A Lambert-only scene under the bundled lat-long sky (Mitsuba 3 has no
/// Phong), written into `dir`: the sky scene of
/// `tests/peers/mitsuba_crosscheck.sh` at 64 spp.
fn sky_scene(dir: &Path) -> String {
    let sky = scene("env/sky.exr");
    let text = SceneBuilder::camera([0.0, 1.2, 6.0], [0.0, 0.8, 0.0], 45.0, [180, 100])
        .spp_depth(64, -1)
        .lambert("ground", [0.4; 3])
        .lambert("matte", [0.8, 0.3, 0.2])
        .lambert("white", [0.9; 3])
        .quad(
            [-8.0, 0.0, 8.0],
            [16.0, 0.0, 0.0],
            [0.0, 0.0, -16.0],
            "ground",
        )
        .sphere([-1.0, 0.8, 0.0], 0.8, "matte")
        .sphere([1.0, 0.8, 0.0], 0.8, "white")
        .latlong_sky(&sky)
        .set("rotate_y", 30.0)
        .text();
    let p = dir.join("sky.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// The real comparison (needs `pip install mitsuba`): the Cornell box and a
/// sky-lit scene, 4 Mitsuba runs each; every peer row passes.
#[test]
#[ignore = "needs Mitsuba 3: pip install mitsuba"]
fn cornell_and_a_sky_scene_agree_with_mitsuba() {
    let dir = tempfile::tempdir().unwrap();
    let sky = sky_scene(dir.path());
    let cornell = scene("cornell.toml");
    for (scene, extra) in [
        (
            cornell.as_str(),
            &["--resolution", "128x128", "--spp", "256"][..],
        ),
        (sky.as_str(), &[][..]),
    ] {
        let json = dir.path().join("report.json");
        let mut args = vec![scene, "--against", "mitsuba", "--runs", "4"];
        args.extend(extra);
        args.extend(["--json", json.to_str().unwrap()]);
        assert_peer_rows_pass(&args, &json, scene);
    }
}
