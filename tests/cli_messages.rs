//! What the command line prints where, its warnings and its exit codes: the
//! summary on stdout; progress, warnings and errors on stderr; 0 for success,
//! 1 for bad input, 2 for a malformed command line.

mod common;

use std::path::Path;

use common::builder::white_quad;
use common::{rendeq, text};

/// The white quad of [`white_quad`] in `dir`, lit by a point light at
/// z = 2 (`lit.toml`) or by nothing (`dark.toml`).
fn quad_scene(dir: &Path, lit: bool) -> String {
    let path = if lit {
        white_quad()
            .point_light([0.0, 0.0, 2.0])
            .write(dir, "lit.toml")
    } else {
        white_quad().write(dir, "dark.toml")
    };
    path.to_str().unwrap().to_string()
}

#[test]
fn render_prints_its_summary_on_stdout_and_warns_of_a_scene_without_light() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.exr");
    let out = out.to_str().unwrap();
    let dark = quad_scene(dir.path(), false);
    let r = rendeq(&["render", &dark, "--spp", "2", "-o", out]);
    let (stdout, stderr) = (text(&r.stdout), text(&r.stderr));
    assert!(r.status.success(), "{stderr}");
    for line in [
        "wrote ",
        "image mean RGB (0.000000, 0.000000, 0.000000)",
        "rendered 8x8",
    ] {
        assert!(stdout.contains(line), "stdout lacks `{line}`: {stdout}");
        assert!(!stderr.contains(line), "stderr has `{line}`: {stderr}");
    }
    assert!(
        stderr.contains("warning")
            && stderr.contains("dark.toml")
            && stderr.contains("nothing emits light"),
        "{stderr}"
    );

    let lit = quad_scene(dir.path(), true);
    let r = rendeq(&["render", &lit, "--spp", "2", "-o", out]);
    assert!(r.status.success());
    assert!(!text(&r.stderr).contains("warning"), "{}", text(&r.stderr));
}

#[test]
fn raster_prints_its_summary_on_stdout_and_warns_when_nothing_lights_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    let out = out.to_str().unwrap();
    let dark = quad_scene(dir.path(), false);
    let r = rendeq(&["raster", &dark, "-o", out]);
    let (stdout, stderr) = (text(&r.stdout), text(&r.stderr));
    assert!(r.status.success(), "{stderr}");
    assert!(
        stdout.contains("wrote ") && stdout.contains("rasterized 8x8"),
        "{stdout}"
    );
    assert!(!stderr.contains("wrote "), "{stderr}");
    // no emitter either: the warning suggests a light, not the stand-ins
    assert!(
        stderr.contains("warning")
            && stderr.contains("has no light")
            && stderr.contains("[[light]]")
            && !stderr.contains("--area-lights"),
        "{stderr}"
    );
    let lit = quad_scene(dir.path(), true);
    let r = rendeq(&["raster", &lit, "-o", out]);
    assert!(r.status.success() && !text(&r.stderr).contains("warning"));
}

/// The exit codes documented in docs/guide/command-line.md#exit-status.
#[test]
fn exit_codes_are_0_success_1_bad_input_2_malformed_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = quad_scene(dir.path(), true);
    let broken = dir.path().join("broken.toml");
    std::fs::write(&broken, "[camera]\nfov = 40\n").unwrap();
    let broken = broken.to_str().unwrap();
    let report = dir.path().join("report");
    let report = report.to_str().unwrap();
    let cases: &[(&[&str], i32)] = &[
        (&["--help"], 0),
        (&["--version"], 0),
        (&["help", "raster"], 0),
        (&[], 2),
        (&["frobnicate"], 2),
        (&["render"], 2),
        (&["render", &scene, "--spp", "ten"], 2),
        (&["render", &scene, "--bogus"], 2),
        (&["raster", &scene, "--area-lights", "vpl"], 2),
        (&["diff", "a.exr", "b.exr", "--alpha", "x"], 2),
        (&["diff", "a.exr"], 1),
        (&["compare", &scene, "--supersampling", "many"], 2),
        (&["render", "no/such.toml"], 1),
        (&["render", broken], 1),
        (&["render", &scene, "--spp", "0"], 2),
        (&["render", &scene, "--spp", "-4"], 2),
        (&["raster", broken], 1),
        (&["diff", "no/a.exr", "no/b.exr"], 1),
        (&["compare", broken, "--out", report], 1),
    ];
    for (args, code) in cases {
        let r = rendeq(args);
        let stderr = text(&r.stderr);
        assert_eq!(r.status.code(), Some(*code), "rendeq {args:?}: {stderr}");
        if *code == 1 {
            assert!(stderr.starts_with("error: "), "rendeq {args:?}: {stderr}");
        }
    }
}

/// A reader that stops early (`rendeq ... | head -1`) ends rendeq quietly, by
/// SIGPIPE as other Unix tools end, not with a panic message.
#[test]
fn a_closed_stdout_is_no_panic() {
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let scene = quad_scene(dir.path(), true);
    // the pipe's reader is gone before rendeq starts: its first write fails
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .args(["render", &scene, "--spp", "1", "-o"])
        .arg(dir.path().join("x.exr"))
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        dir.path().join("x.exr").is_file(),
        "the image is written first"
    );
}
