//! Ctrl-C (SIGINT) and SIGTERM (what `timeout`, Slurm and Kubernetes send)
//! end a long render early, keep what was computed, and exit with 130 and
//! 143, so a script can tell an interrupted render from a finished one.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Starts `cmd` with piped output and sends it `signal` (`-INT`, `-TERM`)
/// 1.5 s later.
fn start_then_signal(cmd: &mut Command, signal: &str) -> std::process::Child {
    let child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    child
}

#[test]
fn sigint_writes_the_partial_image() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("partial.exr");
    let scene = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml");
    let mut render = Command::new(env!("CARGO_BIN_EXE_rendeq"));
    render
        .arg("render")
        .arg(&scene)
        .args(["--spp", "1000000", "--resolution", "32x32", "-o"])
        .arg(&out);
    let child = start_then_signal(&mut render, "-INT");
    let start = Instant::now();
    let output = child.wait_with_output().unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "stopping took {:?}",
        start.elapsed()
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted (SIGINT)"), "{stderr}");
    let (_, _, ch) = rendeq::image_io::read_exr(&out).unwrap();
    let samples = &ch["samples.Y"];
    assert!(
        samples.iter().all(|n| (1.0..1_000_000.0).contains(n)),
        "every pixel has some, none all samples"
    );
    assert!(ch["R"].iter().zip(samples).all(|(r, _)| r.is_finite()));
    assert!(out.with_extension("png").is_file());
}

/// SIGTERM is handled like Ctrl-C, and with `--checkpoint` the state is
/// written too, so nothing since the last periodic checkpoint is lost.
#[test]
fn sigterm_writes_the_image_and_the_checkpoint_then_exits_143() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("partial.exr");
    let state = dir.path().join("partial.state");
    let scene = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml");
    let mut render = Command::new(env!("CARGO_BIN_EXE_rendeq"));
    render
        .arg("render")
        .arg(&scene)
        .args([
            "--spp",
            "1000000",
            "--resolution",
            "32x32",
            "--checkpoint-every",
            "1h",
        ])
        .arg("--checkpoint")
        .arg(&state)
        .arg("-o")
        .arg(&out);
    let child = start_then_signal(&mut render, "-TERM");
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("interrupted (SIGTERM)"), "{stderr}");
    assert!(
        out.is_file() && out.with_extension("png").is_file(),
        "{stderr}"
    );
    common::run_ok(
        Command::new(env!("CARGO_BIN_EXE_rendeq"))
            .args(["merge", "--status"])
            .arg(&state),
    );
    let (_, _, ch) = rendeq::image_io::read_exr(&out).unwrap();
    assert!(
        ch["samples.Y"].iter().all(|&n| n >= 1.0),
        "every pixel has samples"
    );
}
