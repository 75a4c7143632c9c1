//! The GNU parallel recipe end to end on this machine: `scripts/parallel/render.sh`
//! renders a scene as sample ranges in parallel jobs and merges them, and the
//! result is bit-identical to one `rendeq render`. Skipped (with a note) when
//! `parallel` is not installed; `.ci/run` installs it.

mod common;

use common::exr_contents;

use std::path::Path;
use std::process::Command;

#[test]
fn gnu_parallel_script_merges_to_the_single_render() {
    if Command::new("parallel").arg("--version").output().is_err() {
        eprintln!("skipped: GNU parallel is not installed (apt-get install parallel)");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = env!("CARGO_BIN_EXE_rendeq");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let flags = "--resolution 24x20 --layers";
    let run = |extra: &[&str]| {
        common::run_ok(
            Command::new("bash")
                .arg(root.join("scripts/parallel/render.sh"))
                .arg(root.join("scenes/cornell.toml"))
                .args(["17", "3"])
                .arg(&out)
                .args(["-j", "2"])
                .args(extra)
                .env("RENDEQ", exe)
                .env("RENDER_FLAGS", flags),
        );
    };
    run(&[]);
    let single = dir.path().join("single.exr");
    let status = Command::new(exe)
        .arg("render")
        .arg(root.join("scenes/cornell.toml"))
        .args(["--spp", "17"])
        .args(flags.split(' '))
        .arg("-o")
        .arg(&single)
        .output()
        .unwrap();
    assert!(status.status.success());
    let merged = exr_contents(&out.join("merged.exr"));
    assert!(merged == exr_contents(&single), "merged EXR differs");
    // run again: finished parts resume with nothing left to do, same bits
    run(&[]);
    assert!(exr_contents(&out.join("merged.exr")) == merged);
}
