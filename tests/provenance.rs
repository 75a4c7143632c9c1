//! What an EXR says of itself: every key of the provenance in the header of
//! a render, a merge and a raster image, read back by `rendeq info`
//! (table and JSON); an edited OBJ changes its hash and the scene's; `diff`
//! warns when two images are of different things and not when only the
//! noise differs; an EXR another program wrote has no provenance.

mod common;

use common::*;

fn info_json(exr: &std::path::Path, dir: &std::path::Path) -> serde_json::Value {
    let json = dir.join("info.json");
    rendeq_ok(&["info", s(exr), "--json", s(&json)]);
    serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
}

/// A copy of the Cornell box (scene file and OBJs) in `dir`.
fn cornell_copy(dir: &std::path::Path) -> std::path::PathBuf {
    let src = scene_path("cornell.toml");
    std::fs::copy(&src, dir.join("cornell.toml")).unwrap();
    let objs = src.parent().unwrap().join("cornell");
    std::fs::create_dir_all(dir.join("cornell")).unwrap();
    for e in std::fs::read_dir(objs).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join("cornell").join(p.file_name().unwrap())).unwrap();
    }
    dir.join("cornell.toml")
}

#[test]
fn a_render_names_its_build_scene_settings_and_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = cornell_copy(d);
    let exr = d.join("a.exr");
    let render = |exr: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "render",
            s(&scene),
            "--resolution",
            "16x12",
            "--max-depth",
            "5",
            "--seed",
            "3",
            "--strategy",
            "nee",
            "-o",
            s(exr),
        ];
        args.extend_from_slice(extra);
        rendeq_ok(&args);
    };
    render(&exr, &["--samples", "2..6"]);
    let j = info_json(&exr, d);
    let p = &j["provenance"];
    assert_eq!(j["width"], 16);
    assert_eq!(j["height"], 12);
    assert!(j["channels"].as_array().unwrap().len() >= 10);
    assert_eq!(p["version"], env!("CARGO_PKG_VERSION"));
    assert!(!p["commit"].as_str().unwrap().is_empty());
    assert_eq!(p["scene"], "cornell.toml");
    assert_eq!(p["scene_hash"].as_str().unwrap().len(), 16);
    let files = p["files"].as_str().unwrap();
    for f in [
        "cornell.toml ",
        "cornell/floor.obj ",
        "cornell/tall_block.obj ",
    ] {
        assert!(files.contains(f), "{f} in {files}");
    }
    for (key, want) in [
        ("seed", "3"),
        ("samples", "2..6"),
        ("spp", "4"),
        ("sampler", "sobol"),
        ("strategy", "nee"),
        ("integrator", "path"),
        ("max_depth", "5"),
        ("rr_depth", "3"),
        ("filter", "box"),
        ("hide_emitters", "false"),
        ("layers", "false"),
        ("resolution", "16x12"),
    ] {
        assert_eq!(p[key], want, "{key}");
    }
    let command = p["command"].as_str().unwrap();
    assert!(
        command.contains(" render ") && command.contains("--samples 2..6"),
        "{command}"
    );
    // the table says the same
    let table = text(&rendeq_ok(&["info", s(&exr)]).stdout);
    assert!(
        table.contains("16x12")
            && table
                .lines()
                .any(|l| l.split_whitespace().eq(["strategy", "nee"])),
        "{table}"
    );
    assert!(table.lines().any(|l| l.starts_with("pixels ")), "{table}");

    // an edited OBJ: its own hash and the scene's change, the others' not
    let floor = d.join("cornell/floor.obj");
    let mut obj = std::fs::read_to_string(&floor).unwrap();
    obj.push_str("# edited\n");
    std::fs::write(&floor, obj).unwrap();
    let edited = d.join("edited.exr");
    render(&edited, &["--spp", "4"]);
    let q = &info_json(&edited, d)["provenance"];
    assert_ne!(q["scene_hash"], p["scene_hash"]);
    let hash_of = |files: &str, name: &str| {
        files
            .split(", ")
            .find(|f| f.starts_with(name))
            .map(str::to_string)
    };
    let (before, after) = (files, q["files"].as_str().unwrap());
    assert_ne!(
        hash_of(before, "cornell/floor.obj"),
        hash_of(after, "cornell/floor.obj")
    );
    assert_eq!(
        hash_of(before, "cornell/back.obj"),
        hash_of(after, "cornell/back.obj")
    );
    assert_eq!(q["samples"], "0..4");
}

/// A merge's header is its parts' (their ranges joined) with its own
/// command; `diff` warns of another max_depth, not of another seed.
#[test]
fn merges_keep_it_and_diff_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = scene_path("cornell.toml");
    let render = |out: &str, extra: &[&str]| {
        let path = d.join(out);
        let mut args = vec!["render", s(&scene), "--resolution", "16x12"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", s(&path)]);
        rendeq_ok(&args);
        path
    };
    let a = render("a.exr", &["--samples", "0..2"]);
    let b = render("b.exr", &["--samples", "2..4"]);
    let m = d.join("m.exr");
    rendeq_ok(&[
        "merge",
        s(&a.with_extension("state")),
        s(&b.with_extension("state")),
        "-o",
        s(&m),
    ]);
    let (pa, pm) = (
        info_json(&a, d)["provenance"].clone(),
        info_json(&m, d)["provenance"].clone(),
    );
    assert_eq!(pm["samples"], "0..4");
    assert_eq!(pm["spp"], "4");
    assert_eq!(pm["scene_hash"], pa["scene_hash"]);
    assert_eq!(pm["files"], pa["files"]);
    assert!(pm["command"].as_str().unwrap().contains(" merge "));

    let seed = render("seed.exr", &["--spp", "4", "--seed", "9"]);
    let depth = render("depth.exr", &["--spp", "4", "--max-depth", "2"]);
    let out = rendeq(&["diff", s(&m), s(&seed)]);
    assert!(
        !text(&out.stderr).contains("warning"),
        "{}",
        text(&out.stderr)
    );
    let out = rendeq(&["diff", s(&m), s(&depth)]);
    let err = text(&out.stderr);
    assert!(
        err.contains("not images of the same thing (max_depth -1 vs 2)"),
        "{err}"
    );
}

/// The rasterizer's EXR names the scene and its raster settings; an EXR
/// without a header of rendeq's is said to be one.
#[test]
fn raster_images_have_it_and_foreign_ones_do_not() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let exr = d.join("r.exr");
    rendeq_ok(&[
        "raster",
        s(&scene_path("cornell.toml")),
        "--resolution",
        "16x12",
        "-o",
        s(&exr),
    ]);
    let p = &info_json(&exr, d)["provenance"];
    assert_eq!(p["scene"], "cornell.toml");
    assert!(p["raster"].as_str().unwrap().contains("shading"), "{p}");

    let foreign = d.join("foreign.exr");
    rendeq::image_io::write_exr(&foreign, 1, 1, vec![("R".into(), vec![1.0])], &[]).unwrap();
    let table = text(&rendeq_ok(&["info", s(&foreign)]).stdout);
    assert!(table.contains("no rendeq provenance"), "{table}");
}
