//! `rendeq diff` end to end: the metrics, non-finite pixels, FLIP, and the
//! statistical verdict from variance layers and from independent runs,
//! including a deliberately biased image (scaled by 1.005) that must differ.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use rendeq::film::{Film, film_channels};
use rendeq::image_io::{Channel, write_exr};

/// The sphere furnace (L = 1 everywhere) at 64 x 64, 256 spp, seed `seed`:
/// its image mean has a relative standard error of about 3e-4 (measured:
/// a 0.5 % bias gave z = 5.65 at 32 x 32, a quarter of the samples), so a
/// 0.5 % bias is some 11 standard errors of the difference of two renders.
fn furnace_film(seed: u64) -> Film {
    furnace_film_at(seed, 256)
}

fn furnace_film_at(seed: u64, spp: u32) -> Film {
    let mut scene = load("furnace_sphere.toml");
    scene.set_resolution(64, 64).unwrap();
    scene.render.spp = spp;
    scene.render.seed = scene.render.seed.wrapping_add(seed);
    render_with(&scene, rendeq::settings::Strategy::Mis, Some(2))
}

/// `film`'s channels with the beauty (and its variance) scaled by `k`.
fn scaled_channels(film: &Film, k: f32) -> Vec<Channel> {
    film_channels(film, false)
        .into_iter()
        .map(|(name, v)| {
            let f = match name.as_str() {
                "R" | "G" | "B" => k,
                n if n.starts_with("variance.") => k * k,
                _ => 1.0,
            };
            (name, v.into_iter().map(|x| x * f).collect())
        })
        .collect()
}

fn write(path: &Path, film: &Film, k: f32, variance: bool) {
    let ch: Vec<Channel> = scaled_channels(film, k)
        .into_iter()
        .filter(|(n, _)| variance || matches!(n.as_str(), "R" | "G" | "B"))
        .collect();
    write_exr(path, film.width, film.height, ch, &[]).unwrap();
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn variance_layers_give_a_verdict_and_a_biased_image_differs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (furnace_film(1), furnace_film(2));
    let pa = dir.path().join("a.exr");
    let pb = dir.path().join("b.exr");
    let biased = dir.path().join("biased.exr");
    write(&pa, &a, 1.0, true);
    write(&pb, &b, 1.0, true);
    write(&biased, &a, 1.005, true);
    let j = dir.path().join("d.json");
    let z = dir.path().join("z.png");
    let f = dir.path().join("flip.png");
    // the suite's false-alarm rate (common::ALPHA), not the command's default 0.01
    let out = rendeq(&[
        "diff",
        s(&pa),
        s(&pb),
        "--alpha",
        "0.001",
        "--json",
        s(&j),
        "--z-map",
        s(&z),
        "--flip-map",
        s(&f),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("verdict: agree") && text.contains("rmse") && text.contains("flip"));
    let v = json(&j);
    for key in [
        "rmse",
        "rel_mse",
        "mae",
        "flip",
        "mean",
        "reference_mean",
        "image_z",
        "blocks",
        "blocks_over",
        "worst_z",
        "agree",
    ] {
        assert!(v.get(key).is_some(), "JSON lacks {key}: {v}");
    }
    assert_eq!(v["agree"], true);
    assert_eq!(v["blocks"], 16);
    assert_eq!(v["image_z"].as_array().unwrap().len(), 3);
    assert!(z.is_file() && f.is_file());

    let out = rendeq(&[
        "diff",
        s(&biased),
        s(&pb),
        "--alpha",
        "0.001",
        "--json",
        s(&j),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("verdict: differ"), "{text}");
    let v = json(&j);
    assert_eq!(v["agree"], false);
    // the image mean sees the bias first (about 11 se; beyond 5 but by
    // chance with a probability below 1e-9)
    let zr = v["image_z"][0].as_f64().unwrap();
    assert!(zr > 5.0, "image z {zr}");
    // the metrics are still printed
    assert!(v["rmse"].as_f64().unwrap() > 0.0);

    // one side with variance, the other counted as exact: still a verdict
    let exact = dir.path().join("exact.exr");
    write(&exact, &b, 1.0, false);
    let out = rendeq(&["diff", s(&pa), s(&exact), "--alpha", "0.001"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn runs_estimate_the_noise_of_images_without_variance_layers() {
    let dir = tempfile::tempdir().unwrap();
    let mut image_runs = Vec::new();
    let mut reference_runs = Vec::new();
    let mut biased_runs = Vec::new();
    for k in 0..4u64 {
        let (a, b) = (furnace_film(10 + k), furnace_film(20 + k));
        let (pa, pb, pc): (PathBuf, PathBuf, PathBuf) = (
            dir.path().join(format!("a{k}.exr")),
            dir.path().join(format!("b{k}.exr")),
            dir.path().join(format!("c{k}.exr")),
        );
        write(&pa, &a, 1.0, false);
        write(&pb, &b, 1.0, false);
        write(&pc, &a, 1.005, false);
        image_runs.push(pa);
        reference_runs.push(pb);
        biased_runs.push(pc);
    }
    let args = |img: &[PathBuf]| {
        let mut v: Vec<String> = vec![
            "diff".into(),
            "--alpha".into(),
            "0.001".into(),
            "--image-runs".into(),
        ];
        v.extend(img.iter().map(|p| s(p).to_string()));
        v.push("--reference-runs".into());
        v.extend(reference_runs.iter().map(|p| s(p).to_string()));
        v
    };
    let run = |v: Vec<String>| {
        let r: Vec<&str> = v.iter().map(|x| x.as_str()).collect();
        rendeq(&r)
    };
    let out = run(args(&image_runs));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("verdict: agree") && text.contains("3 degrees of freedom"),
        "{text}"
    );
    let out = run(args(&biased_runs));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("verdict: differ"), "{text}");
    // the image side as one file and the reference as runs: the file is
    // counted as exact, so it is a render of 16 times a run's samples, whose
    // noise (1/16 of a run's) is small beside the reference's (1/4)
    let converged = dir.path().join("converged.exr");
    write(&converged, &furnace_film_at(30, 16 * 256), 1.0, false);
    let mut v = vec![
        "diff".to_string(),
        s(&converged).into(),
        "--alpha".into(),
        "0.001".into(),
        "--reference-runs".into(),
    ];
    v.extend(reference_runs.iter().map(|p| s(p).to_string()));
    let out = run(v);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

/// Issue #20 item 5: a NaN pixel made every metric NaN and the command exit 0.
#[test]
fn non_finite_pixels_are_counted_located_and_fail() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (8u32, 6u32);
    let plane = |nan: bool| -> Vec<Channel> {
        ["R", "G", "B"]
            .iter()
            .map(|c| {
                let mut v = vec![0.5f32; (w * h) as usize];
                if nan && *c == "G" {
                    v[(2 * w + 3) as usize] = f32::NAN; // pixel (3, 2)
                    v[(5 * w + 7) as usize] = f32::INFINITY; // pixel (7, 5)
                }
                (c.to_string(), v)
            })
            .collect()
    };
    let (img, reference) = (dir.path().join("nan.exr"), dir.path().join("ref.exr"));
    write_exr(&img, w, h, plane(true), &[]).unwrap();
    write_exr(&reference, w, h, plane(false), &[]).unwrap();
    let out = rendeq(&["diff", s(&img), s(&reference)]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("NON-FINITE: 2 pixels") && text.contains("(3, 2), (7, 5)"),
        "{text}"
    );
    assert!(
        text.contains("rmse 0.000000e0"),
        "metrics over the finite pixels: {text}"
    );
    let j = dir.path().join("d.json");
    let out = rendeq(&["diff", s(&img), s(&reference), "--json", s(&j)]);
    assert_eq!(out.status.code(), Some(1));
    let v = json(&j);
    assert_eq!(
        v["rmse"].as_f64(),
        Some(0.0),
        "metrics over the finite pixels: {v}"
    );
    assert_eq!(v["mean"].as_f64(), Some(0.5));
    assert_eq!(v["image_nonfinite"]["count"], 2);
    assert_eq!(v["image_nonfinite"]["first"][0], serde_json::json!([3, 2]));
}

#[test]
fn images_without_noise_get_metrics_but_no_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let a = furnace_film(1);
    let (pa, pb) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    write(&pa, &a, 1.0, false);
    write(&pb, &a, 1.01, false);
    let out = rendeq(&["diff", s(&pa), s(&pb)]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("no verdict") && text.contains("rmse"),
        "{text}"
    );
    // sizes must match, and a third positional is refused
    let small = dir.path().join("small.exr");
    write_exr(
        &small,
        2,
        2,
        ["R", "G", "B"]
            .map(|c| (c.to_string(), vec![1.0f32; 4]))
            .to_vec(),
        &[],
    )
    .unwrap();
    let out = rendeq(&["diff", s(&pa), s(&small)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("64x64"));
    let out = rendeq(&[
        "diff",
        s(&pa),
        "--reference-runs",
        s(&pb),
        s(&pb),
        s(&small),
    ]);
    assert_eq!(out.status.code(), Some(1));
}

/// Pixels without noise on either side (a constant sky seen directly)
/// differ by the rounding of f32 sums alone: a few ulps are no difference,
/// a part in a thousand is. Without the rounding floor the first is an
/// infinite z.
#[test]
fn exact_pixels_differ_by_rounding_only() {
    let dir = tempfile::tempdir().unwrap();
    let exr = |name: &str, value: f32| {
        let p = dir.path().join(name);
        let mut channels: Vec<(String, Vec<f32>)> = ["R", "G", "B"]
            .map(|c| (c.to_string(), vec![value; 64]))
            .to_vec();
        for c in ["variance.R", "variance.G", "variance.B"] {
            channels.push((c.to_string(), vec![0.0; 64]));
        }
        channels.push(("samples.Y".to_string(), vec![64.0; 64]));
        write_exr(&p, 8, 8, channels, &[]).unwrap();
        p
    };
    let a = exr("a.exr", 0.2);
    let ulps = exr("ulps.exr", f32::from_bits(0.2f32.to_bits() + 3));
    let far = exr("far.exr", 0.2 * 1.001);
    let out = rendeq(&["diff", s(&ulps), s(&a)]);
    assert!(out.status.success(), "{}", text(&out.stdout));
    assert!(
        text(&out.stdout).contains("verdict: agree"),
        "{}",
        text(&out.stdout)
    );
    let out = rendeq(&["diff", s(&far), s(&a)]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stdout));
}
