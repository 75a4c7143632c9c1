//! Ctrl-C ends a long render early and keeps what was computed.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn sigint_writes_the_partial_image() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("partial.exr");
    let scene = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .arg("render")
        .arg(&scene)
        .args(["--spp", "1000000", "--resolution", "32x32", "-o"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let start = Instant::now();
    let output = child.wait_with_output().unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "stopping took {:?}",
        start.elapsed()
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let (_, _, ch) = rendeq::image_io::read_exr(&out).unwrap();
    let samples = &ch["samples.Y"];
    assert!(
        samples.iter().all(|n| (1.0..1_000_000.0).contains(n)),
        "every pixel has some, none all samples"
    );
    assert!(ch["R"].iter().zip(samples).all(|(r, _)| r.is_finite()));
    assert!(out.with_extension("png").is_file());
}
