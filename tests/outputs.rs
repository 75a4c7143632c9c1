//! Outputs a user can rely on: default names that never overwrite another
//! command's image, output paths checked before any rendering, progress in
//! a batch log, and a version and summary that say what they are.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::scene_path;

fn rendeq_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn cornell() -> String {
    scene_path("cornell.toml").to_str().unwrap().to_string()
}

const SMALL: [&str; 4] = ["--spp", "4", "--resolution", "16x16"];

#[test]
fn render_and_raster_defaults_never_overwrite_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = cornell();
    let r = rendeq_in(d, &[&["render", scene.as_str()][..], &SMALL].concat());
    assert!(r.status.success(), "{}", text(&r.stderr));
    let rendered = std::fs::read(d.join("cornell.exr")).unwrap();
    let r = rendeq_in(d, &["raster", &scene, "--resolution", "16x16"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    assert!(d.join("cornell_raster.png").is_file() && d.join("cornell_raster.exr").is_file());
    assert_eq!(
        std::fs::read(d.join("cornell.exr")).unwrap(),
        rendered,
        "raster replaced the path-traced image"
    );
    assert!(d.join("cornell.png").is_file());
}

#[test]
fn an_output_directory_is_written_into() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("outdir")).unwrap();
    let scene = cornell();
    for (o, inside) in [("outdir", "outdir"), ("new/", "new")] {
        let r = rendeq_in(
            d,
            &[&["render", scene.as_str(), "-o", o][..], &SMALL].concat(),
        );
        assert!(r.status.success(), "-o {o}: {}", text(&r.stderr));
        assert!(d.join(inside).join("cornell.exr").is_file(), "-o {o}");
        assert!(d.join(inside).join("cornell.png").is_file(), "-o {o}");
    }
}

/// Each mistake is refused before the render starts: no progress line, and
/// a message that names the flag and the path.
#[test]
fn unwritable_outputs_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("afile"), "x").unwrap();
    let scene = cornell();
    let cases: [(&[&str], &str); 5] = [
        (
            &["render", &scene, "-o", "out.jpg"],
            "-o out.jpg: this command writes OpenEXR",
        ),
        (
            &["render", &scene, "-o", "nodir/x.exr"],
            "the directory nodir does not exist",
        ),
        (
            &["render", &scene, "--png", "x.jpg"],
            "--png x.jpg: this command writes PNG",
        ),
        (
            &["compare", &scene, "--out", "afile"],
            "--out afile: is a file",
        ),
        (
            &["raster", &scene, "-o", "x.tiff"],
            "ending in .png or .exr",
        ),
    ];
    for (args, expected) in cases {
        let r = rendeq_in(d, args);
        let stderr = text(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(
            !stderr.contains("progress"),
            "{args:?} rendered first: {stderr}"
        );
    }
    assert!(!d.join("out.jpg").exists());
}

#[test]
fn compare_has_a_default_report_directory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = rendeq_in(
        d,
        &["compare", &cornell(), "--spp", "2", "--resolution", "16x16"],
    );
    assert!(r.status.success(), "{}", text(&r.stderr));
    assert!(d.join("cornell_compare/report.html").is_file());
}

/// With stderr not a terminal (a batch log) the render still reports its
/// progress, in lines with the share done and the ETA. Lines are at least a
/// second apart, so the render must last several: 12,000 spp of 32 x 32
/// take about 4 s on 2 vCPUs (3,000 took 1 s and left one line).
#[test]
fn a_batch_log_gets_progress_lines() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = rendeq_in(
        d,
        &[
            "render",
            &cornell(),
            "--spp",
            "12000",
            "--resolution",
            "32x32",
            "--threads",
            "2",
        ],
    );
    let stderr = text(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert!(lines.len() >= 2, "{stderr}");
    // at most one a second, and one per tenth of the work before that
    assert!(lines.len() <= 12, "{stderr}");
    assert!(lines.iter().any(|l| l.contains("ETA")), "{stderr}");
    assert!(
        lines.last().unwrap().starts_with("progress: 100%"),
        "{stderr}"
    );
}

#[test]
fn the_version_names_the_commit() {
    let r = rendeq_in(Path::new("."), &["--version"]);
    let v = text(&r.stdout);
    assert!(r.status.success());
    assert!(v.contains(" (commit "), "{v}");
}

#[test]
fn the_render_summary_gives_the_image_mean_with_its_standard_error() {
    let dir = tempfile::tempdir().unwrap();
    let r = rendeq_in(
        dir.path(),
        &[&["render", cornell().as_str()][..], &SMALL].concat(),
    );
    let stdout = text(&r.stdout);
    assert!(stdout.contains("), standard error ("), "{stdout}");
    let sobol = rendeq_in(
        dir.path(),
        &[
            &["render", cornell().as_str(), "--sampler", "sobol"][..],
            &SMALL,
        ]
        .concat(),
    );
    // the sobol sampler's error bar comes from its replicates: given at 4
    // spp (one sample in each), unknown at 2
    assert!(
        text(&sobol.stdout).contains("), standard error ("),
        "{}",
        text(&sobol.stdout)
    );
    let two = rendeq_in(
        dir.path(),
        &[
            "render",
            cornell().as_str(),
            "--sampler",
            "sobol",
            "--spp",
            "2",
            "--resolution",
            "16x16",
        ],
    );
    assert!(
        text(&two.stdout).contains("(no standard error: a replicate of some pixels is empty"),
        "{}",
        text(&two.stdout)
    );
}

/// `cargo run --release -- render scenes/cornell.toml` in the checkout
/// writes into its root; git must not offer those files for a commit.
#[test]
fn default_outputs_in_the_checkout_are_ignored_by_git() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !root.join(".git").exists() {
        return; // not a checkout (a packaged source): nothing to ignore
    }
    for name in [
        "cornell.exr",
        "cornell.png",
        "cornell_raster.png",
        "cornell.state",
        "cornell_compare/report.html",
    ] {
        let st = Command::new("git")
            .current_dir(root)
            .args(["check-ignore", "-q", "--no-index", name])
            .status()
            .expect("git runs");
        assert!(st.success(), "{name} is not in .gitignore");
    }
}

/// `validate` and `bench` render the scenes built into the binary: from a
/// directory that holds no scenes, with no --scenes, they run.
#[test]
fn bench_needs_no_checkout() {
    let dir = tempfile::tempdir().unwrap();
    let r = rendeq_in(dir.path(), &["bench", "--quick", "--only", "cornell"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let bad = rendeq_in(dir.path(), &["validate", "--scenes", "nowhere"]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        text(&bad.stderr).contains("nowhere holds no cornell.toml"),
        "{}",
        text(&bad.stderr)
    );
}
