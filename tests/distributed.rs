//! Renders that outgrow one sitting: sample ranges merged, checkpoints killed
//! and resumed, and time budgets give the same bits as one uninterrupted
//! render; every broken or mismatched state is a clear error naming its file.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use common::*;
use rendeq::render::{RenderJob, RenderOptions, render_job};
use rendeq::render_state::{RenderIdentity, RenderState};
use rendeq::sampler::{SampleRange, SamplerKind};

const EXE: &str = env!("CARGO_BIN_EXE_rendeq");

/// Runs rendeq, expects it to fail, and returns its stderr.
fn fails(args: &[&str]) -> String {
    let out = rendeq(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "rendeq {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn cornell() -> PathBuf {
    scene_path("cornell.toml")
}

fn range(a: u32, b: u32) -> SampleRange {
    SampleRange::new(a, b).unwrap()
}

/// With either sampler (the Sobol one's replicate sums too), and with layers.
#[test]
fn library_ranges_merge_to_the_single_render_on_1_and_2_threads() {
    for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
        let mut scene = load("cornell.toml");
        scene.set_resolution(20, 16).unwrap();
        scene.render.layers = true;
        scene.render.sampler = sampler;
        let opts = |threads| RenderOptions {
            threads: Some(threads),
            ..Default::default()
        };
        let (whole, _) = render_job(&scene, &opts(2), RenderJob::whole(23)).unwrap();
        assert_eq!(whole.replicates.is_some(), sampler.has_replicates());
        // splits at any sample index, parts rendered on different thread counts
        for cuts in [
            vec![0, 23],
            vec![0, 1, 23],
            vec![0, 7, 8, 16, 23],
            vec![0, 11, 12, 23],
        ] {
            let mut merged: Option<rendeq::film::Accumulator> = None;
            for (k, w) in cuts.windows(2).enumerate().rev() {
                let job = RenderJob {
                    range: range(w[0], w[1]),
                    ..RenderJob::whole(1)
                };
                let (part, _) = render_job(&scene, &opts(1 + k % 2), job).unwrap();
                match &mut merged {
                    None => merged = Some(part),
                    Some(m) => m.merge(&part),
                }
            }
            assert!(merged.unwrap() == whole, "{sampler:?}, cuts {cuts:?}");
        }
        // and the film is the one `path_trace_scene` gives for 23 spp
        let mut scene23 = scene.clone();
        scene23.render.spp = 23;
        let film = whole.film().unwrap();
        assert_eq!(
            film.pixels,
            render_with(&scene23, Default::default(), Some(1)).pixels
        );
    }
}

/// Renders samples `a..b` of the Cornell box at 24x20 with layers into `dir`.
fn part(dir: &Path, a: u32, b: u32, extra: &[&str]) -> PathBuf {
    let scene = cornell();
    let exr = dir.join(format!("part-{a}-{b}.exr"));
    let samples = format!("{a}..{b}");
    let mut args = vec![
        "render",
        s(&scene),
        "--samples",
        &samples,
        "--resolution",
        "24x20",
        "--layers",
        "-o",
        s(&exr),
    ];
    args.extend(extra);
    rendeq_ok(&args);
    exr.with_extension("state")
}

fn single(dir: &Path, spp: u32, extra: &[&str]) -> PathBuf {
    let scene = cornell();
    let exr = dir.join(format!("single-{spp}.exr"));
    let spp = spp.to_string();
    let mut args = vec![
        "render",
        s(&scene),
        "--spp",
        &spp,
        "--resolution",
        "24x20",
        "--layers",
        "-o",
        s(&exr),
    ];
    args.extend(extra);
    rendeq_ok(&args);
    exr
}

/// With either sampler, from the state files through the CLI.
#[test]
fn cli_merge_of_ranges_is_bit_identical_to_one_render() {
    for sampler in [&[][..], &["--sampler", "sobol"]] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let want = exr_contents(&single(d, 19, &[&["--threads", "2"][..], sampler].concat()));
        let parts = [
            part(d, 0, 5, &[&["--threads", "1"][..], sampler].concat()),
            part(d, 5, 6, &[&["--threads", "2"][..], sampler].concat()),
            part(d, 6, 19, &[&["--threads", "1"][..], sampler].concat()),
        ];
        let out = d.join("merged.exr");
        let state = d.join("merged.state");
        // any order of the parts
        rendeq_ok(&[
            "merge",
            s(&parts[2]),
            s(&parts[0]),
            s(&parts[1]),
            "-o",
            s(&out),
            "--state",
            s(&state),
        ]);
        assert!(exr_contents(&out) == want, "merged EXR differs");
        assert!(out.with_extension("png").is_file());
        // a merged state merges further, and a part's own EXR is its range alone
        let m = RenderState::read(&state).unwrap();
        assert_eq!(m.ranges, vec![range(0, 19)]);
        assert!(m.is_complete());
        let (_, _, ch) = rendeq::image_io::read_exr(&parts[0].with_extension("exr")).unwrap();
        assert!(ch["samples.Y"].iter().all(|n| *n == 5.0));
        assert!(ch.contains_key("direct.R"), "layers survive the state");
    }
}

#[test]
fn merge_errors_name_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let a = part(d, 0, 4, &[]);
    let b = part(d, 4, 8, &[]);
    let c = part(d, 10, 12, &[]);
    let overlap = part(d, 3, 6, &[]);
    let o = d.join("out.exr");
    let merge = |states: &[&Path], extra: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(states.iter().map(|p| s(p)));
        args.extend(["-o", s(&o)]);
        args.extend(extra);
        fails(&args)
    };

    let e = merge(&[&a, &overlap], &[]);
    assert!(
        e.contains("part-3-6.state") && e.contains("overlaps") && e.contains("part-0-4.state"),
        "{e}"
    );
    let e = merge(&[&a, &b, &c], &[]);
    assert!(
        e.contains("samples 8..10 are in no part")
            && e.contains("part-4-8.state")
            && e.contains("part-10-12.state"),
        "{e}"
    );
    assert!(!o.exists(), "nothing written on an error");

    // another seed, another max_depth, another scene file content
    let seed = part(d, 20, 22, &["--seed", "77"]);
    let e = merge(&[&a, &seed], &[]);
    assert!(
        e.contains("part-20-22.state") && e.contains("different renders") && e.contains("seed"),
        "{e}"
    );
    let depth_dir = d.join("depth");
    std::fs::create_dir(&depth_dir).unwrap();
    let depth = part(&depth_dir, 4, 8, &["--max-depth", "3"]);
    let e = merge(&[&a, &depth], &[]);
    assert!(e.contains("max_depth -1 vs 3"), "{e}");
    // the integrator is part of what a render is: a path-traced and a
    // textbook (simple) part never merge
    let simple_dir = d.join("simple");
    std::fs::create_dir(&simple_dir).unwrap();
    let simple = part(&simple_dir, 4, 8, &["--integrator", "simple"]);
    let e = merge(&[&a, &simple], &[]);
    assert!(
        e.contains("different renders") && e.contains("integrator Path vs Simple"),
        "{e}"
    );
    let copy = d.join("scene");
    copy_dir(&scene_path(""), &copy);
    let text = std::fs::read_to_string(copy.join("cornell.toml")).unwrap();
    std::fs::write(copy.join("cornell.toml"), format!("{text}\n# changed\n")).unwrap();
    // samples 4..8 of the copied scene, to `out`
    let render_copy = |out: &Path| {
        rendeq_ok(&[
            "render",
            s(&copy.join("cornell.toml")),
            "--samples",
            "4..8",
            "--resolution",
            "24x20",
            "--layers",
            "-o",
            s(out),
        ])
    };
    let moved = d.join("moved.exr");
    render_copy(&moved);
    let e = merge(&[&a, &moved.with_extension("state")], &[]);
    assert!(
        e.contains("moved.state") && e.contains("scene (hash"),
        "{e}"
    );
    // the same scene at another path is the same render
    let same = d.join("same.exr");
    std::fs::write(copy.join("cornell.toml"), &text).unwrap();
    render_copy(&same);
    rendeq_ok(&[
        "merge",
        s(&a),
        s(&same.with_extension("state")),
        "-o",
        s(&o),
    ]);

    // a gap allowed: samples.Y tells
    rendeq_ok(&["merge", s(&a), s(&c), "-o", s(&o), "--allow-gaps"]);
    let (_, _, ch) = rendeq::image_io::read_exr(&o).unwrap();
    assert!(ch["samples.Y"].iter().all(|n| *n == 6.0));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            copy_dir(&p, &to.join(p.file_name().unwrap()));
        } else {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
}

#[test]
fn broken_state_files_are_errors_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let a = part(d, 0, 3, &[]);
    let b = part(d, 3, 6, &[]);
    let bytes = std::fs::read(&b).unwrap();
    let o = d.join("out.exr");
    let check = |name: &str, content: &[u8], want: &str| {
        let p = d.join(name);
        std::fs::write(&p, content).unwrap();
        let e = fails(&["merge", s(&a), s(&p), "-o", s(&o)]);
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
        let e = fails(&[
            "render",
            s(&cornell()),
            "--resolution",
            "24x20",
            "--layers",
            "--resume",
            s(&p),
            "-o",
            s(&o),
        ]);
        assert!(e.contains(name) && e.contains(want), "resume {name}: {e}");
    };
    check("truncated.state", &bytes[..bytes.len() / 2], "truncated");
    check("empty.state", &[], "not a rendeq render state");
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x10;
    check("flipped.state", &flipped, "corrupt");
    let mut version = bytes.clone();
    version[8] = 9;
    check("version.state", &version, "format version 9");
    // a state of the Sobol sampler (the default) from before its replicates
    let mut old = bytes.clone();
    old[8] = 3;
    check("old.state", &old, "a Sobol render of format version 3");
    check(
        "image.state",
        &std::fs::read(b.with_extension("png")).unwrap(),
        "not a rendeq render state",
    );
    assert!(!o.exists());
}

/// States of format version 4 (written by rendeq 8481ce5, in
/// `tests/fixtures/`: AOVs as exact sums, a replicated film's totals beside
/// its replicates) merge with this build's parts to the bits of one render,
/// but for the AOVs, converted to fixed point within 2^-28 per sample (and
/// then rounded to f32 in the EXR). The fixtures hold 8481ce5's samples: a
/// change of what a sample is (the sampler, the integrator, the scene)
/// fails this test as it would fail a user's merge of old and new parts.
#[test]
fn version_4_states_merge_to_one_render() {
    let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let cases: [(&str, u32, &[&str]); 2] = [
        ("sobol-layers-0-5.state", 5, &["--layers"]),
        ("independent-0-3.state", 3, &["--sampler", "independent"]),
    ];
    for (name, split, extra) in cases {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let old = d.join(name);
        std::fs::copy(fixtures.join(name), &old).unwrap();
        let samples = format!("{split}..9");
        let (single, part, merged) = (d.join("single.exr"), d.join("part.exr"), d.join("m.exr"));
        let scene = cornell();
        let common = [s(&scene), "--resolution", "3x2"];
        rendeq_ok(
            &[
                &["render"][..],
                &common,
                extra,
                &["--spp", "9", "-o", s(&single)],
            ]
            .concat(),
        );
        rendeq_ok(
            &[
                &["render"][..],
                &common,
                extra,
                &["--samples", &samples, "-o", s(&part)],
            ]
            .concat(),
        );
        let state = part.with_extension("state");
        rendeq_ok(&["merge", s(&old), s(&state), "-o", s(&merged)]);
        let (_, _, want) = rendeq::image_io::read_exr(&single).unwrap();
        let (_, _, got) = rendeq::image_io::read_exr(&merged).unwrap();
        assert_eq!(
            want.keys().collect::<Vec<_>>(),
            got.keys().collect::<Vec<_>>()
        );
        for (channel, w) in &want {
            let g = &got[channel];
            if channel.starts_with("albedo") || channel.starts_with("normal") {
                // 2^-28 per sample, and an f32 ulp of the mean either way
                for (a, b) in w.iter().zip(g) {
                    let ulp = f32::EPSILON * a.abs().max(b.abs());
                    assert!(
                        (a - b).abs() <= 2f32.powi(-27) + ulp,
                        "{name} {channel}: {a} vs {b}"
                    );
                }
            } else {
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(w), bits(g), "{name} {channel}");
            }
        }
    }
}

#[test]
fn incomplete_parts_and_status() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut scene = rendeq::scene::load_scene(cornell()).unwrap();
    scene.set_resolution(24, 20).unwrap();
    scene.render.layers = true;
    // a part stopped before its first sample: a state that holds nothing yet
    let opts = RenderOptions {
        stop: Some(Arc::new(AtomicBool::new(true))),
        ..Default::default()
    };
    let job = RenderJob {
        range: range(4, 8),
        ..RenderJob::whole(1)
    };
    let (film, _) = render_job(&scene, &opts, job).unwrap();
    let identity = RenderIdentity::of(&scene).unwrap();
    let unfinished = d.join("unfinished.state");
    RenderState {
        identity,
        ranges: vec![range(4, 8)],
        film,
    }
    .write(&unfinished)
    .unwrap();
    let a = part(d, 0, 4, &[]);
    let o = d.join("out.exr");
    let e = fails(&["merge", s(&a), s(&unfinished), "-o", s(&o)]);
    assert!(
        e.contains("unfinished.state is incomplete") && e.contains("--resume"),
        "{e}"
    );
    let status = rendeq_ok(&["merge", "--status", s(&a), s(&unfinished)]);
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(
        text.contains("part-0-4.state: samples 0..4: 4 of 4 spp in every pixel (100.0%), complete"),
        "{text}"
    );
    assert!(
        text.contains("unfinished.state: samples 4..8: 0 of 4 spp in every pixel (0.0%)"),
        "{text}"
    );
    assert!(
        text.contains("missing or wrong: ") && text.contains("incomplete"),
        "{text}"
    );
    assert!(!o.exists(), "--status writes nothing");
    // resuming the unfinished part completes it, to the bits of a direct render
    let resumed = d.join("resumed.exr");
    rendeq_ok(&[
        "render",
        s(&cornell()),
        "--resolution",
        "24x20",
        "--layers",
        "--resume",
        s(&unfinished),
        "-o",
        s(&resumed),
    ]);
    rendeq_ok(&["merge", s(&a), s(&unfinished), "-o", s(&o)]);
    assert!(exr_contents(&o) == exr_contents(&single(d, 8, &[])));
    // resuming with other settings is refused
    let e = fails(&[
        "render",
        s(&cornell()),
        "--resolution",
        "24x20",
        "--layers",
        "--seed",
        "5",
        "--resume",
        s(&unfinished),
        "-o",
        s(&resumed),
    ]);
    assert!(e.contains("unfinished.state") && e.contains("seed"), "{e}");
}

#[test]
fn sigkill_then_resume_is_bit_identical_to_an_uninterrupted_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let state = d.join("k.state");
    let killed_exr = d.join("k.exr");
    let args = |exr: &Path| -> Vec<String> {
        [
            "render",
            s(&cornell()),
            "--spp",
            "3000",
            "--resolution",
            "24x24",
            "-o",
            s(exr),
        ]
        .map(String::from)
        .to_vec()
    };
    let mut child = Command::new(EXE)
        .args(args(&killed_exr))
        .args(["--checkpoint", s(&state), "--checkpoint-every", "300ms"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // wait for a checkpoint or two, then kill without warning
    let t = Instant::now();
    while !state.exists() && t.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(400));
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "the render was killed, not finished");
    assert!(!killed_exr.exists(), "killed before its end");
    let checkpoint = RenderState::read(&state).expect("the last checkpoint is whole");
    let (lo, hi) = checkpoint.film.sample_range();
    assert!(
        hi > 0 && lo < 3000,
        "a checkpoint mid-render: {lo} to {hi} spp"
    );
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.len() <= 1, "{leftovers:?}");

    run_ok(
        Command::new(EXE)
            .args(args(&killed_exr))
            .args(["--resume", s(&state)]),
    );
    let whole = d.join("whole.exr");
    rendeq_ok(&args(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    assert!(exr_contents(&killed_exr) == exr_contents(&whole));
    assert!(RenderState::read(&state).unwrap().is_complete());
}

#[test]
fn time_budget_renders_whole_passes_and_reports_the_spp() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let exr = d.join("t.exr");
    let out = rendeq_ok(&[
        "render",
        s(&cornell()),
        "--resolution",
        "16x16",
        "--time",
        "1s",
        "-o",
        s(&exr),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    let spp: u32 = err
        .split("time budget spent: ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no spp reported: {err}"));
    assert!(spp > 1, "{err}");
    let (_, _, ch) = rendeq::image_io::read_exr(&exr).unwrap();
    assert!(
        ch["samples.Y"].iter().all(|n| *n == spp as f32),
        "every pixel the same count"
    );
    // a plain mean of those samples: the same bits as a render of that spp
    let fixed = d.join("fixed.exr");
    rendeq_ok(&[
        "render",
        s(&cornell()),
        "--resolution",
        "16x16",
        "--spp",
        &spp.to_string(),
        "-o",
        s(&fixed),
    ]);
    assert!(exr_contents(&exr) == exr_contents(&fixed));
}

#[test]
fn flag_errors_are_clear() {
    // malformed flags are command-line errors (exit 2) that say what is wrong
    let usage = |args: &[&str], want: &str| {
        let out = rendeq(args);
        let e = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(want), "{args:?}: {e}");
    };
    let c = cornell();
    usage(&["render", s(&c), "--samples", "5..5"], "5..5 is empty");
    usage(&["render", s(&c), "--samples", "0-4"], "expected A..B");
    usage(
        &["render", s(&c), "--samples", "0..4", "--spp", "4"],
        "cannot be used with",
    );
    usage(
        &["render", s(&c), "--time", "10parsecs"],
        "expected a duration",
    );
    usage(&["merge"], "required");
}
