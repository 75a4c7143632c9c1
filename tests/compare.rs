//! `rendeq compare` and the radiometric convention between the two renderers.

mod common;

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use common::scenes::room;
use common::{ALPHA, SceneBuilder, load, render_mis, within, z_threshold};
use glam::{DVec3, Vec3A};
use rendeq::accel::Accel;
use rendeq::compare::ambient::fit_ambient;
use rendeq::compare::{CompareOptions, compare, pixels};
use rendeq::image_io::read_exr;
use rendeq::raster::{
    DrawOptions, RasterScene, ShadingMethod, no_environment, rasterize as raster,
};
use rendeq::scene::{Scene, parse_scene};

/// A convex scene (a cube of six quads, three visible) with Lambert, normalized
/// Phong and normalized Blinn-Phong faces, lit only by a point, a spot (its
/// ramp and both cone edges cross the top face) and a directional light.
fn cube() -> SceneBuilder {
    let b = SceneBuilder::camera([3.2, 2.6, 4.0], [0.0; 3], 42.0, [64, 64])
        .spp_depth(64, 2)
        .lambert("matte", [0.7, 0.5, 0.3])
        .material("phong", "phong")
        .set("kd", [0.3, 0.4, 0.5])
        .set("ks", [0.4; 3])
        .set("shininess", 12.0)
        .material("blinn_phong", "blinn")
        .set("kd", [0.5, 0.3, 0.2])
        .set("ks", [0.3; 3])
        .set("shininess", 20.0);
    // top (+Y), front (+Z), right (+X), bottom, back, left
    b.quad([-1.0, 1.0, -1.0], [0.0, 0.0, 2.0], [2.0, 0.0, 0.0], "phong")
        .quad([-1.0, -1.0, 1.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], "blinn")
        .quad([1.0, -1.0, 1.0], [0.0, 0.0, -2.0], [0.0, 2.0, 0.0], "matte")
        .quad(
            [-1.0, -1.0, -1.0],
            [2.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            "matte",
        )
        .quad(
            [-1.0, -1.0, -1.0],
            [0.0, 2.0, 0.0],
            [2.0, 0.0, 0.0],
            "matte",
        )
        .quad(
            [-1.0, -1.0, -1.0],
            [0.0, 0.0, 2.0],
            [0.0, 2.0, 0.0],
            "matte",
        )
        .point_light([2.0, 3.0, 3.0])
        .set("color", [1.0, 0.9, 0.8])
        .set("intensity", 6.0)
        .light("spot")
        .set("position", [0.3, 4.0, 0.2])
        .set("direction", [0.0, -1.0, 0.0])
        .set("beam_width", 10.0)
        .set("cut_off_angle", 22.0)
        .set("color", [0.8, 0.9, 1.0])
        .set("intensity", 20.0)
        .light("directional")
        .set("direction", [-0.3, -1.0, -0.5])
        .set("color", [1.0; 3])
        .set("intensity", 0.8)
}

/// The raster in radiometric mode with Phong shading equals the path tracer's
/// direct layer at every pixel away from object edges, within the path
/// tracer's standard error (Sidak over all pixels and channels checked). The
/// raster takes 8 x 8 samples per pixel, so both estimate the same
/// box-filtered pixel: its midpoint rule is off by O(h^2 f''/(24 * 64)),
/// far below the film's standard error; f32 rounding gets 1e-5 relative.
#[test]
fn radiometric_raster_equals_the_path_tracers_direct_light_on_a_convex_scene() {
    let mut scene: Scene = parse_scene(&cube().text(), Path::new("cube.toml"), Path::new("."))
        .unwrap_or_else(|e| panic!("{e:#}"));
    if let Ok(seed) = std::env::var("RENDEQ_TEST_SEED") {
        scene.render.seed = seed.parse().unwrap();
    }
    let film = render_mis(&scene);
    let mut rs = RasterScene::from_scene(&scene).unwrap();
    rs.settings.shading = ShadingMethod::Phong;
    rs.settings.radiometric = true;
    rs.settings.supersampling = 8;
    let img = raster(&rs, &scene.camera, &no_environment, &DrawOptions::default());
    let accel = Accel::build(&scene);
    let hits = pixels::primary_hits(&scene, &accel);
    let interior = pixels::interior_mask(&hits, scene.camera.width);
    let checked: Vec<usize> = (0..hits.len()).filter(|&i| interior[i]).collect();
    assert!(checked.len() > 600, "{} interior pixels", checked.len());
    let z = z_threshold(ALPHA, checked.len() * 3);
    let (mut lit, mut faces) = (0, BTreeSet::new());
    for &i in &checked {
        let p = film.layer(i);
        let se = p.direct.variance.map(f64::sqrt);
        let want = p.direct.mean;
        let got = Vec3A::from_array(img.raw[i]).as_dvec3();
        for c in 0..3 {
            let tol = 1e-5 * want[c].abs() + 1e-7;
            assert!(
                within(got[c], want[c], se[c], p.direct.dof, z, tol),
                "pixel {i} ({}, {}) channel {c}: raster {} vs path tracer {} ± {} (z = {z:.2})",
                i as u32 % scene.camera.width,
                i as u32 / scene.camera.width,
                got[c],
                want[c],
                se[c]
            );
        }
        if want.min_element() > 0.0 {
            lit += 1;
            faces.insert(hits[i].unwrap().object);
        }
    }
    assert_eq!(faces.len(), 3, "all three visible faces are checked");
    assert!(lit > 600);
    // and the same with ambient terms on: the radiometric ambient is k_amb/pi x I_amb
    let mut amb = rs.clone();
    amb.settings.ambient = Vec3A::new(0.3, 0.6, 0.9);
    let with = raster(
        &amb,
        &scene.camera,
        &no_environment,
        &DrawOptions::default(),
    );
    for &i in &checked {
        let k = match hits[i].unwrap().object {
            0 => Vec3A::new(0.3, 0.4, 0.5),
            1 => Vec3A::new(0.5, 0.3, 0.2),
            _ => Vec3A::new(0.7, 0.5, 0.3),
        };
        let d = Vec3A::from_array(with.raw[i]) - Vec3A::from_array(img.raw[i]);
        let want = k * amb.settings.ambient / std::f32::consts::PI;
        assert!((d - want).abs().max_element() < 1e-5, "{d} vs {want}");
    }
}

/// Under a uniform sky, a convex object's "ambient target" is k_d L_sky: the
/// fit over pixels away from the silhouette recovers I_amb = pi L_sky within
/// its standard error (the fit is linear in the target, so its variance is
/// sum k^2 var(t) / (sum k^2)^2 per channel).
#[test]
fn the_fitted_ambient_of_a_convex_object_under_a_uniform_sky_is_pi_l_sky() {
    let mut scene = load("sky_sphere.toml");
    scene.set_resolution(32, 24).unwrap();
    scene.render.spp = 32;
    let c = compare(&scene, &CompareOptions::default()).unwrap();
    assert_eq!(
        c.metrics.energy.indirect_of_reflected, 0.0,
        "nothing bounces back to a convex object"
    );
    let t = c.image("ambient_target").unwrap();
    let k_amb = &c.image("k_amb").unwrap().rgb;
    let k: Vec<DVec3> = k_amb.iter().map(|k| *k / std::f64::consts::PI).collect();
    let accel = Accel::build(&scene);
    let hits = pixels::primary_hits(&scene, &accel);
    let interior = pixels::interior_mask(&hits, 32);
    let fit = fit_ambient(&t.rgb, &k, |i| interior[i]);
    assert!(fit.pixels > 150);
    let var = t.variance.as_ref().unwrap();
    // the least-squares fit sum(k t) / sum(k^2) over the pixels of `mask`, and
    // its standard error sqrt(sum(k^2 var)) / sum(k^2) (pixels are independent)
    let fit_se = |mask: &dyn Fn(usize) -> bool| {
        let (mut kk, mut kkv) = (DVec3::ZERO, DVec3::ZERO);
        for i in (0..k.len()).filter(|&i| mask(i)) {
            kk += k[i] * k[i];
            kkv += k[i] * k[i] * var[i];
        }
        kkv.map(f64::sqrt) / kk
    };
    let want = DVec3::new(0.35, 0.45, 0.6) * std::f64::consts::PI;
    // two fits (the interior's and the report's global one) x three channels
    let z = z_threshold(ALPHA, 6);
    // the global fit of the report takes every pixel that sees the sphere
    let global = DVec3::from(c.metrics.fitted_ambient.intensity);
    for (name, got, se) in [
        ("interior", fit.intensity, fit_se(&|i| interior[i])),
        ("global", global, fit_se(&|i| hits[i].is_some())),
    ] {
        for ch in 0..3 {
            assert!(
                (got[ch] - want[ch]).abs() <= z * se[ch] + 1e-6,
                "{name} fit, channel {ch}: {} vs {} ± {}",
                got[ch],
                want[ch],
                se[ch]
            );
        }
    }
}

/// "Ambient per object" at a pixel that several objects cover is the mean of
/// its samples' ambients, k_amb(s)/pi (x) I_amb(object of s), so it lies
/// between the values of the objects its samples see (0 for a sample of the
/// background or the black lamp). The samples are read from the same raster
/// at n x n times the resolution without supersampling (the same sample
/// grid), each assigned to the object whose k_amb it has. The report and
/// `metrics.json` name the objects by their `name`, else `shape #N (type)`.
#[test]
fn ambient_per_object_lies_between_the_objects_a_pixel_covers() {
    let scene = parse_scene(&room().text(), Path::new("room.toml"), Path::new(".")).unwrap();
    let opts = CompareOptions::default();
    let n = opts.supersampling;
    let c = compare(&scene, &opts).unwrap();
    let m = &c.metrics;
    let names: BTreeSet<&str> = m.fitted_by_object.iter().map(|r| r.name.as_str()).collect();
    let want: BTreeSet<&str> = [
        "floor",
        "ceiling",
        "back",
        "left",
        "right",
        "lamp",
        "shape #7 (sphere)",
    ]
    .into();
    assert_eq!(names, want, "object names");
    assert_eq!(m.emitters[0].name, "lamp");

    // each object's k_amb (its albedo or kd) and fitted intensity
    let k_of = [
        ("floor", 0.75, 0.75, 0.75),
        ("ceiling", 0.6, 0.6, 0.6),
        ("back", 0.7, 0.7, 0.5),
        ("left", 0.7, 0.15, 0.1),
        ("right", 0.15, 0.6, 0.15),
        ("shape #7 (sphere)", 0.2, 0.2, 0.5),
    ];
    let intensity = |name: &str| {
        let f = m.fitted_by_object.iter().find(|r| r.name == name);
        DVec3::from(f.map_or(m.fitted_ambient.intensity, |r| r.fit.intensity))
    };
    let pi = std::f64::consts::PI;
    let (w, h) = scene.resolution();
    let mut fine = scene.clone();
    fine.set_resolution(w * n, h * n).unwrap();
    let mut rs = RasterScene::from_scene(&fine).unwrap();
    rs.settings.radiometric = true;
    rs.settings.supersampling = 1;
    rs.settings.ambient = Vec3A::splat(pi as f32);
    rs.lights.clear();
    rs.materials.iter_mut().for_each(|m| m.m_em = Vec3A::ZERO);
    let k_fine = raster(&rs, &fine.camera, &no_environment, &DrawOptions::default()).raw;
    // a sample's ambient under the per-object intensities
    let sample_ambient = |k: [f32; 3]| -> DVec3 {
        let k = DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64);
        if k.max_element() < 1e-6 {
            return DVec3::ZERO; // background or the lamp
        }
        let (name, ..) = k_of
            .iter()
            .find(|(_, r, g, b)| (k - DVec3::new(*r, *g, *b)).abs().max_element() < 1e-4)
            .unwrap_or_else(|| panic!("no object has k_amb {k}"));
        k / pi * intensity(name)
    };

    let k_amb = &c.image("k_amb").unwrap().rgb;
    let regions = &c.image("ambient_regions").unwrap().rgb;
    let (mut mixed, mut outside) = (0, Vec::new());
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let samples: Vec<usize> = (0..n * n)
                .map(|s| ((y * n + s / n) * w * n + x * n + s % n) as usize)
                .collect();
            // the fine raster samples the pixel where the supersampled one does
            let mean: DVec3 = samples
                .iter()
                .map(|&s| DVec3::from(k_fine[s].map(|v| v as f64)))
                .sum::<DVec3>()
                / (n * n) as f64;
            assert!(
                (mean - k_amb[i]).abs().max_element() < 1e-5,
                "pixel ({x}, {y}): k_amb {} vs the mean of its samples {mean}",
                k_amb[i]
            );
            let values: Vec<DVec3> = samples.iter().map(|&s| sample_ambient(k_fine[s])).collect();
            let lo = values.iter().fold(DVec3::INFINITY, |a, v| a.min(*v));
            let hi = values.iter().fold(DVec3::NEG_INFINITY, |a, v| a.max(*v));
            if lo != hi {
                mixed += 1;
            }
            let tol = 1e-5 * hi.max_element() + 1e-9;
            let v = regions[i];
            if (v - lo).min_element() < -tol || (hi - v).min_element() < -tol {
                outside.push(format!("({x}, {y}): {v} not in [{lo}, {hi}]"));
            }
        }
    }
    assert!(mixed > 100, "only {mixed} pixels mix objects");
    assert!(
        outside.is_empty(),
        "{} of {mixed} mixed pixels lie outside their objects' values, e.g. {}",
        outside.len(),
        outside[..outside.len().min(5)].join("; ")
    );
}

fn referenced_files(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(k) = rest.find(attr) {
            rest = &rest[k + attr.len()..];
            let end = rest.find('"').unwrap();
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

/// `rendeq compare` on a tiny Cornell box writes every promised file; the
/// HTML references only files that exist, beside it; the light layers in its
/// EXRs add up to the beauty.
#[test]
fn compare_writes_every_promised_file_and_the_report_links_only_existing_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    common::run_ok(
        Command::new(env!("CARGO_BIN_EXE_rendeq"))
            .args([
                "compare",
                "scenes/cornell.toml",
                "--spp",
                "4",
                "--resolution",
                "20x16",
            ])
            .args(["--vpls", "4", "--threads", "2", "--out"])
            .arg(&out)
            .current_dir(env!("CARGO_MANIFEST_DIR")),
    );
    let stems = [
        "path_traced",
        "direct",
        "indirect",
        "emitted",
        "ambient_target",
        "raster_ambient_scene",
        "raster_no_ambient",
        "raster_ambient_fitted",
        "raster_ambient_regions",
        "raster_direct",
        "residual",
        "shadows_missing",
        "direct_point_light",
        "hard_shadows",
        "area_vs_point",
        "direct_vpl",
        "raster_vpl",
        "raster_vpl_direct",
        "k_amb",
        "ambient_fitted",
        "ambient_regions",
        "ambient_scene",
    ];
    for s in stems {
        for ext in ["png", "exr"] {
            assert!(
                out.join(format!("{s}.{ext}")).is_file(),
                "{s}.{ext} missing"
            );
        }
    }
    for f in [
        "report.html",
        "summary.md",
        "metrics.json",
        "scanline.svg",
        "objects.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let refs = referenced_files(&html);
    assert!(refs.len() >= 2 * stems.len(), "{refs:?}");
    for r in &refs {
        assert!(
            !r.contains("://") && !r.starts_with('/') && !r.contains(".."),
            "not a file beside the report: {r}"
        );
        assert!(
            out.join(r).is_file(),
            "report.html links {r}, which does not exist"
        );
    }
    assert!(html.contains("<svg"), "the plots are inline");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for r in md.split("](").skip(1).map(|s| &s[..s.find(')').unwrap()]) {
        assert!(
            out.join(r).is_file(),
            "summary.md links {r}, which does not exist"
        );
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["width"], 20);
    assert_eq!(m["errors"].as_array().unwrap().len(), 5);
    assert!(m["fitted_ambient"]["intensity"][0].as_f64().unwrap() > 0.0);
    assert!(!m["probes"].as_array().unwrap().is_empty());

    // layers add up to the beauty, in the layered EXR and in the separate ones
    let (w, h, pt) = read_exr(&out.join("path_traced.exr")).unwrap();
    assert_eq!((w, h), (20, 16));
    let part = |name: &str| read_exr(&out.join(format!("{name}.exr"))).unwrap().2;
    let (e, d, i) = (part("emitted"), part("direct"), part("indirect"));
    for c in ["R", "G", "B"] {
        for k in 0..(w * h) as usize {
            let beauty = pt[c][k];
            let layered = pt[&format!("emitted.{c}")][k]
                + pt[&format!("direct.{c}")][k]
                + pt[&format!("indirect.{c}")][k];
            let separate = e[c][k] + d[c][k] + i[c][k];
            let tol = 4.0 * f32::EPSILON * (beauty.abs() + 1e-30);
            assert!(
                (layered - beauty).abs() <= tol,
                "{c} {k}: {layered} vs {beauty}"
            );
            assert!(
                (separate - beauty).abs() <= tol,
                "{c} {k}: {separate} vs {beauty}"
            );
        }
    }
}

/// Bad arguments are errors, and nothing is written.
#[test]
fn compare_rejects_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["--spp", "0"][..],
        &["--vpls", "0"],
        &["--supersampling", "17"],
        &["--threads", "0"],
    ] {
        let out = dir.path().join("never");
        let o = Command::new(env!("CARGO_BIN_EXE_rendeq"))
            .args([
                "compare",
                "scenes/cornell.toml",
                "--resolution",
                "8x8",
                "--out",
            ])
            .arg(&out)
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?} accepted");
        assert!(!out.exists(), "{args:?} wrote files");
    }
}
