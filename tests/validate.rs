//! The validation commands end to end, on small settings: `rendeq validate`
//! (the suite's reports), `rendeq validate SCENE` and its statistics fed a
//! deliberately biased estimator, a deliberately wrong pdf through a
//! chi-square row, `rendeq material`, `rendeq converge`, and the textbook
//! integrator against the tuned one.

mod common;

use common::*;
use glam::Vec3A;
use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::settings::IntegratorKind;
use rendeq::settings::Strategy;
use rendeq::validate::check::{Check, judge_all};
use rendeq::validate::chi2::{SphereGrid, chi2_test};
use rendeq::validate::scene::compare_films;

fn render(
    scene: &rendeq::scene::Scene,
    strategy: Strategy,
    integrator: IntegratorKind,
) -> (rendeq::film::Film, rendeq::render::RenderStats) {
    let mut scene = scene.clone();
    scene.render.strategy = strategy;
    scene.render.integrator = integrator;
    let opts = RenderOptions {
        threads: Some(2),
        ..Default::default()
    };
    path_trace_scene(&scene, &opts).unwrap()
}

/// The quick suite from the CLI: its table, report.json with one object per
/// check carrying the six named keys, report.html with its plots, and an
/// exit status that says whether every row passed.
#[test]
fn the_quick_suite_writes_its_reports() {
    let dir = tempfile::tempdir().unwrap();
    let out = rendeq(&[
        "validate",
        "--quick",
        "--threads",
        "2",
        "--out",
        s(dir.path()),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("checks,") && text.contains("Sidak"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap())
            .unwrap();
    let checks = json["checks"].as_array().unwrap();
    assert!(checks.len() > 60, "{} checks", checks.len());
    for c in checks {
        for key in ["name", "expected", "measured", "stderr", "z", "pass"] {
            assert!(c.get(key).is_some(), "{key} missing in {c}");
        }
    }
    for family in [
        "chi2",
        "furnace",
        "analytic",
        "agreement",
        "integrator",
        "convergence",
        "determinism",
        "error bars",
    ] {
        assert!(
            checks.iter().any(|c| c["family"] == family),
            "no {family} row"
        );
    }
    // a furnace or analytic row's expected value comes from a closed form or
    // a quadrature of the formula, never from the `eval` it checks
    for c in checks {
        if c["family"] == "furnace" || c["family"] == "analytic" {
            let from = c["expected_from"].as_str().unwrap();
            assert!(
                from.starts_with("closed form") || from.starts_with("formula"),
                "{}: expected from {from:?}",
                c["name"]
            );
        }
    }
    let failed = checks.iter().filter(|c| c["pass"] == false).count();
    assert_eq!(
        out.status.success(),
        failed == 0,
        "exit status and {failed} failed rows"
    );
    // seed 0 gives the same bits on every run: on a correct renderer every
    // row passes (the suite's own false-alarm rate, 0.01, was spent once)
    assert_eq!(failed, 0, "{text}");
    assert_eq!(json["passed"], failed == 0);
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(html.matches("<svg").count() > 10 && html.contains("Convergence"));
}

/// The oracle of the mutation score (docs/testing.md#mutation-score): every
/// row of `validate --full` passes at seed 0 on a correct build. The quick
/// suite runs first, so that a mutant it catches costs 5 s, not 35. In CI
/// too: the full suite's rows (35 s of 2 cores) are not all in the quick one.
#[test]
fn the_full_suite_passes() {
    for level in ["--quick", "--full"] {
        let out = rendeq(&["validate", level, "--threads", "2"]);
        assert!(
            out.status.success(),
            "validate {level} failed:\n{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
}

/// The statistics of `rendeq validate SCENE` see a biased strategy: light
/// sampling with the lamp 5 % too bright is what a light pdf 5 % too small
/// would give (about 7 standard errors of the image means' difference here).
/// Unbiased, the same renders agree.
#[test]
fn scene_validation_catches_a_biased_strategy() {
    let mut scene = load("cornell.toml");
    scene.set_resolution(32, 32).unwrap();
    scene.render.spp = 256;
    let mis = render(&scene, Strategy::Mis, IntegratorKind::Path);
    let mut other = scene.clone();
    other.render.seed = other.render.seed.wrapping_add(1);
    let nee = render(&other, Strategy::Nee, IntegratorKind::Path);
    let good = compare_films(
        vec![("mis", mis.0.clone(), mis.1), ("nee", nee.0, nee.1)],
        16,
        ALPHA,
    );
    assert_eq!(good.failed(), 0, "{}", good.table());
    for m in &mut other.materials {
        m.emission *= 1.05;
    }
    let biased = render(&other, Strategy::Nee, IntegratorKind::Path);
    let bad = compare_films(
        vec![("mis", mis.0, mis.1), ("nee", biased.0, biased.1)],
        16,
        ALPHA,
    );
    assert_eq!(bad.failed(), 1, "{}", bad.table());
    // mis - nee: negative where light sampling is too bright
    assert!(
        bad.checks[0].z < 0.0 && !bad.checks[0].pass,
        "nee too bright: {:?}",
        bad.checks[0]
    );
}

/// `rendeq validate SCENE` on the CLI: the table, the z maps and the renders.
#[test]
fn scene_validation_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let out = rendeq(&[
        "validate",
        s(&scene_path("cornell.toml")),
        "--spp",
        "64",
        "--resolution",
        "32x32",
        "--threads",
        "2",
        "--out",
        s(dir.path()),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("mis vs nee") && text.contains("non-finite samples"),
        "{text}"
    );
    for f in [
        "z_mis_nee.png",
        "z_mis_bsdf.png",
        "z_nee_bsdf.png",
        "mis.exr",
        "report.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // the exit status is the rows' verdict (the statistics are tested above
    // at the suite's false-alarm rate; here the command's own 0.01 applies)
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap())
            .unwrap();
    let failed = json
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["pass"] == false)
        .count();
    assert_eq!(out.status.success(), failed == 0);
    let out = rendeq(&["validate", s(&scene_path("cornell.toml")), "--spp", "1"]);
    assert_eq!(out.status.code(), Some(1));
}

/// On a correct build, a scene whose single-strategy estimates are heavy
/// tailed (a sun a few texels wide, a mirror sphere of n = 1000) is
/// inconclusive (exit 3) with the spp that would decide it, never a FAIL; a
/// bundled environment-lit scene with light tails is decided at the default
/// spp. The header says what was rendered.
#[test]
fn heavy_tails_are_inconclusive_not_failures() {
    let args = ["--resolution", "90x50", "--block", "8", "--threads", "2"];
    let env = scene_path("environment.toml");
    let out = rendeq(&[&["validate", s(&env)][..], &args].concat());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(3), "{text}");
    assert!(
        text.contains("64 spp per strategy (mis, nee, bsdf), 90x50 pixels in blocks of 8x8")
            && text.contains("0 failed")
            && text.contains("heavy-tailed there at 64 spp")
            && text.contains("rerun with --spp"),
        "{text}"
    );
    let sky = scene_path("smooth_sky.toml");
    let out = rendeq(&["validate", s(&sky), "--threads", "2"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("0 failed, 0 inconclusive"), "{text}");
}

/// A chi-square row of a sampler whose pdf is wrong (cosine-weighted
/// samples claimed to be uniform) fails when the run is judged.
#[test]
fn a_wrong_pdf_fails_its_row() {
    let lambert = rendeq::bsdf::Bsdf::lambert(Vec3A::ONE);
    let wo = Vec3A::Z;
    // Lambert's cosine-weighted samples against the density `pdf`
    let test = |pdf: &dyn Fn(Vec3A) -> f64| {
        chi2_test(
            &SphereGrid::equal_area(),
            4,
            100_000,
            1,
            |u| {
                lambert
                    .sample(
                        wo,
                        rendeq::validate::chi2::uc(u),
                        rendeq::validate::chi2::u2(u),
                    )
                    .map(|s| s.wi)
            },
            pdf,
        )
    };
    let wrong = test(&|wi| {
        if wi.z > 0.0 {
            1.0 / (2.0 * std::f64::consts::PI)
        } else {
            0.0
        }
    });
    let right = test(&|wi| lambert.pdf(wo, wi) as f64);
    let mut rows = vec![
        Check::chi2("wrong pdf", wrong.statistic, wrong.dof, wrong.p_value, ""),
        Check::chi2("right pdf", right.statistic, right.dof, right.p_value, ""),
    ];
    judge_all(&mut rows, ALPHA);
    assert!(!rows[0].pass && rows[0].z > 10.0, "{:?}", rows[0]);
    assert!(rows[1].pass, "{:?}", rows[1]);
}

/// The textbook integrator and the tuned one estimate the same image
/// (the suite does this on every bundled scene; here on two, small).
#[test]
fn simple_and_tuned_integrators_agree() {
    for (file, longest) in [("cornell.toml", 24), ("environment.toml", 32)] {
        let mut scene = load(file);
        rendeq::validate::agreement::shrink(&mut scene, longest).unwrap();
        scene.render.spp = 64;
        let tuned = render(&scene, Strategy::Mis, IntegratorKind::Path).0;
        scene.render.seed = scene.render.seed.wrapping_add(7);
        let simple = render(&scene, Strategy::Mis, IntegratorKind::Simple).0;
        let (mut row, _) =
            rendeq::validate::agreement::pair_row("integrator", file, &tuned, &simple, 8);
        row.judge(ALPHA);
        assert!(row.pass, "{file}: {row:?}");
    }
    // and the CLI flag renders
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("s.exr");
    rendeq_ok(&[
        "render",
        s(&scene_path("cornell.toml")),
        "--integrator",
        "simple",
        "--spp",
        "2",
        "--resolution",
        "16x16",
        "-o",
        s(&exr),
    ]);
    assert!(exr.is_file());
}

/// `rendeq material`: the classic Phong gains energy (pi at normal incidence
/// for ks = 1, n = 1, as the lecture says), a normalized one does not.
#[test]
fn material_reports_albedo_reciprocity_energy_and_the_sampler() {
    let dir = tempfile::tempdir().unwrap();
    let scene = SceneBuilder::camera([0.0, 0.0, 5.0], [0.0; 3], 30.0, [8, 8])
        .phong("phong_classic", "classic", 0.0, 1.0, 1.0)
        .set("allow_energy_gain", true)
        .phong("phong", "normalized", 0.2, 0.7, 30.0)
        .sphere([0.0; 3], 1.0, "classic")
        .write(dir.path(), "m.toml");
    let j = dir.path().join("m.json");
    let out = rendeq(&[
        "material",
        s(&scene),
        "classic",
        "--samples",
        "100000",
        "--json",
        s(&j),
        "--out",
        s(dir.path()),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("gains energy"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let albedo = v["albedo"].as_array().unwrap();
    assert_eq!(albedo.len(), 90);
    assert_eq!(albedo[0][0], 0.0);
    assert_eq!(albedo[89][0], 89.0);
    let a0 = albedo[0][1].as_f64().unwrap();
    assert!((a0 - std::f64::consts::PI).abs() < 3e-3, "{a0}");
    assert_eq!(v["energy_conserving"], false);
    assert!(v["reciprocity_max"].as_f64().unwrap() > 0.1);
    assert!(v["chi2_p"].as_f64().unwrap() > 0.0);
    assert!(dir.path().join("albedo.svg").is_file() && dir.path().join("lobe.svg").is_file());

    let out = rendeq(&[
        "material",
        s(&scene),
        "normalized",
        "--samples",
        "100000",
        "--json",
        s(&j),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    assert_eq!(v["energy_conserving"], true);
    assert!(v["reciprocity_max"].as_f64().unwrap() < 1e-5);

    let out = rendeq(&["material", s(&scene), "missing"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("\"classic\""));
}

/// `rendeq converge` against a converged render of the rectangle-lit patch:
/// the slope of RMSE against spp is -0.5 within its interval, and the CSV and
/// plots are written.
#[test]
fn converge_measures_the_slope_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("ref.exr");
    rendeq_ok(&[
        "render",
        s(&scene_path("rect_light.toml")),
        "--spp",
        "16384",
        "--resolution",
        "8x8",
        "--strategy",
        "nee",
        "-o",
        s(&reference),
    ]);
    let j = dir.path().join("c.json");
    let out = rendeq(&[
        "converge",
        s(&scene_path("rect_light.toml")),
        "--reference",
        s(&reference),
        "--resolution",
        "8x8",
        "--strategy",
        "nee",
        "--spp",
        "1,2,4,8,16,32,64,128",
        "--seeds",
        "4",
        "--out",
        s(dir.path()),
        "--json",
        s(&j),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let f = &v["slope_spp"];
    let (slope, se, dof) = (
        f["slope"].as_f64().unwrap(),
        f["stderr"].as_f64().unwrap(),
        f["dof"].as_f64().unwrap(),
    );
    // at the suite's rate, not the printed 95 % interval; the reference's own
    // noise (16384 spp) is far below the largest count's (128)
    let t = rendeq::validate::stats::t_threshold(ALPHA, 1, dof);
    assert!(
        (slope + 0.5).abs() <= t * se,
        "slope {slope} +- {se} ({dof} dof)"
    );
    for f in ["convergence.csv", "convergence.svg", "convergence_time.svg"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    assert_eq!(
        std::fs::read_to_string(dir.path().join("convergence.csv"))
            .unwrap()
            .lines()
            .count(),
        9
    );
}
