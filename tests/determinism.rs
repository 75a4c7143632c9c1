//! The same scene, seed and spp give the same image bits whatever the thread count.

mod common;

use std::process::Command;

use common::*;
use rendeq::settings::Strategy;

#[test]
fn library_render_is_identical_on_1_and_2_threads() {
    let mut scene = load("cornell.toml");
    scene.set_resolution(24, 20).unwrap();
    scene.render.spp = 9;
    let a = render_with(&scene, Strategy::Mis, Some(1));
    let b = render_with(&scene, Strategy::Mis, Some(2));
    assert_eq!(a.pixels, b.pixels);
    // another seed (whatever RENDEQ_TEST_SEED made the first one)
    scene.render.seed = scene.render.seed.wrapping_add(1);
    let c = render_with(&scene, Strategy::Mis, Some(2));
    assert_ne!(a.pixels, c.pixels, "the seed changes the samples");
}

#[test]
fn cli_writes_identical_exr_bits_for_threads_1_and_2() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_rendeq");
    let mut files = Vec::new();
    for t in ["1", "2"] {
        let out = dir.path().join(format!("t{t}.exr"));
        run_ok(
            Command::new(exe)
                .args([
                    "render",
                    scene_path("cornell.toml").to_str().unwrap(),
                    "--spp",
                    "4",
                    "--resolution",
                    "32x24",
                    "--threads",
                    t,
                    "--layers",
                    "-o",
                ])
                .arg(&out),
        );
        assert!(out.with_extension("png").is_file(), "PNG beside the EXR");
        files.push(exr_contents(&out));
    }
    assert_eq!(files[0], files[1]);
}
