//! Path depth (Mitsuba 3 convention) and the light decomposition.

mod common;

use common::*;
use glam::DVec3;
use rendeq::settings::Strategy;

fn cornell(width: u32, spp: u32, max_depth: i32) -> rendeq::scene::Scene {
    let mut s = load("cornell.toml");
    s.set_resolution(width, width).unwrap();
    s.render.spp = spp;
    s.render.max_depth = max_depth;
    s
}

/// max_depth 0 renders nothing, as in Mitsuba 3: every pixel of the Cornell
/// box (whose light the camera sees) is exactly 0, from the scene file and
/// from `--max-depth 0`, and no ray is traced; -2 is still an error.
#[test]
fn max_depth_0_renders_black() {
    let scene = cornell(16, 4, 0);
    let (film, stats) =
        rendeq::render::path_trace_scene(&scene, &rendeq::render::RenderOptions::default())
            .unwrap();
    assert!(film.pixels.iter().all(|p| p.beauty.mean == DVec3::ZERO));
    assert_eq!(stats.rays, 0);
    let text = std::fs::read_to_string(scene_path("cornell.toml"))
        .unwrap()
        .replace("max_depth = -1", "max_depth = 0");
    let s =
        rendeq::scene::parse_scene(&text, &scene_path("cornell.toml"), &scene_path("")).unwrap();
    assert_eq!(s.render.max_depth, 0);

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("black.exr");
    let run = |depth: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_rendeq"))
            .arg("render")
            .arg(scene_path("cornell.toml"))
            .args([
                "--spp",
                "2",
                "--resolution",
                "8x8",
                "--max-depth",
                depth,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap()
    };
    let r = run("0");
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (_, _, ch) = rendeq::image_io::read_exr(&out).unwrap();
    for c in ["R", "G", "B"] {
        assert!(ch[c].iter().all(|&v| v == 0.0), "channel {c} is not black");
    }
    let r = run("-2");
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--max-depth"));
}

/// max_depth 1: only emitters seen directly. Every pixel is a fraction (its
/// coverage) of the light's radiance, and pixels fully on the light are exactly Le.
#[test]
fn max_depth_1_shows_only_emitters() {
    let scene = cornell(32, 16, 1);
    let le = scene
        .materials
        .iter()
        .find(|m| m.is_emissive())
        .unwrap()
        .emission;
    let film = render_mis(&scene);
    let mut full = 0;
    for (i, p) in film.pixels.iter().enumerate() {
        let m = p.beauty.mean.as_vec3a();
        let coverage = m.x / le.x;
        assert!(
            (m - le * coverage).abs().max_element() < 1e-5,
            "pixel is not a multiple of Le: {m}"
        );
        assert!((0.0..=1.0 + 1e-6).contains(&coverage));
        if coverage > 1.0 - 1e-6 {
            full += 1;
        }
        assert_eq!(film.layer(i).direct.mean, DVec3::ZERO);
        assert_eq!(film.layer(i).indirect.mean, DVec3::ZERO);
    }
    assert!(full > 0, "some pixels must lie wholly on the light");
}

/// Energy never decreases as max_depth grows: with the same seed, a path with a
/// larger limit has every contribution of the shorter one plus more.
#[test]
fn energy_grows_with_max_depth() {
    let mut prev = DVec3::ZERO;
    for depth in [1, 2, 3, 4, 6, 10, -1] {
        let film = render_mis(&cornell(16, 8, depth));
        let m = film.image_mean();
        assert!(
            m.cmpge(prev).all(),
            "max_depth {depth}: mean {m} < previous {prev}"
        );
        if depth != 1 {
            assert!(
                m.cmpgt(prev).any(),
                "max_depth {depth}: no new energy over {prev}"
            );
        }
        for (a, b) in film
            .pixels
            .iter()
            .zip(&render_mis(&cornell(16, 8, depth)).pixels)
        {
            assert_eq!(a, b, "rendering is deterministic");
        }
        prev = m;
    }
}

/// max_depth 2 is direct lighting: no indirect layer. Layers add up to the beauty.
#[test]
fn layers_add_up_to_the_beauty_image() {
    for depth in [2, -1] {
        let film = render_mis(&cornell(16, 16, depth));
        assert_eq!(film.layers.len(), film.pixels.len(), "a film with layers");
        for (p, l) in film.pixels.iter().zip(&film.layers) {
            let sum = l.emitted.mean + l.direct.mean + l.indirect.mean;
            // per sample the beauty is the f32 sum of the three parts: equal up to
            // that sum's rounding (two f32 additions)
            let scale = l.emitted.mean.abs() + l.direct.mean.abs() + l.indirect.mean.abs();
            assert!(
                (sum - p.beauty.mean)
                    .abs()
                    .cmple(scale * (2.0 * f32::EPSILON as f64) + 1e-30)
                    .all(),
                "{sum} vs {}",
                p.beauty.mean
            );
            if depth == 2 {
                assert_eq!(l.indirect.mean, DVec3::ZERO);
            }
        }
    }
}

/// NEE-only, BSDF-only and MIS are independent estimators of one integral:
/// their image means on the Cornell box agree within their standard errors.
#[test]
fn nee_bsdf_and_mis_agree_on_the_cornell_box() {
    let scene = cornell(24, 64, -1);
    let results: Vec<_> = [Strategy::Mis, Strategy::Nee, Strategy::Bsdf]
        .iter()
        .map(|&s| (s, image_mean_and_se(&render_with(&scene, s, None))))
        .collect();
    let z = z_threshold(ALPHA, 9);
    for i in 0..3 {
        for j in i + 1..3 {
            let ((sa, (ma, ea)), (sb, (mb, eb))) = (results[i], results[j]);
            for c in 0..3 {
                let tol = z * (ea[c] * ea[c] + eb[c] * eb[c]).sqrt();
                assert!(
                    (ma[c] - mb[c]).abs() <= tol,
                    "{sa:?} {} vs {sb:?} {} channel {c} (tol {tol:.2e})",
                    ma[c],
                    mb[c]
                );
            }
        }
    }
    // The image mean is the integral over the image plane whatever the pixel
    // count, so it must match the converged Mitsuba 3 / Cycles means
    // (shared/notes/peers.md: 0.2453, 0.1424, 0.0605, given to 4 digits, the two
    // agreeing to 0.03 %) within our noise plus that reference's own precision.
    let (m, e) = results[0].1;
    let reference = DVec3::new(0.2453, 0.1424, 0.0605);
    for c in 0..3 {
        let tol = z * e[c] + 0.00005 + 0.0003 * reference[c];
        assert!(
            (m[c] - reference[c]).abs() <= tol,
            "Cornell mean {} vs reference {} channel {c} (tol {tol:.2e})",
            m[c],
            reference[c]
        );
    }
}

/// The Sobol sampler is randomized QMC: still unbiased. Its per-pixel variance
/// overestimates the error of the mean, so the test below is conservative.
#[test]
fn sobol_sampler_matches_the_reference_mean() {
    let mut scene = cornell(24, 64, -1);
    scene.render.sampler = rendeq::sampler::SamplerKind::Sobol;
    let (m, e) = image_mean_and_se(&render_with(&scene, Strategy::Mis, None));
    let z = z_threshold(ALPHA, 3);
    let reference = DVec3::new(0.2453, 0.1424, 0.0605);
    for c in 0..3 {
        let tol = z * e[c] + 0.00005 + 0.0003 * reference[c];
        assert!(
            (m[c] - reference[c]).abs() <= tol,
            "Sobol Cornell mean {} vs {} channel {c} (tol {tol:.2e})",
            m[c],
            reference[c]
        );
    }
}
