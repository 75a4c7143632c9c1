//! What a newcomer hit in the first hour (issue 25), said in the user's
//! words: command-line counts (`--spp -4`, `--threads 0`), mistyped scene
//! values (`spp = 1.5`), a referenced file with a near miss of a name
//! beside it (`stanford_bunny.obj` for `stanford-bunny.obj`), and an image
//! whose content is not what its name says (a PNG renamed `.exr`).

mod common;

use std::path::Path;

use common::builder::white_quad;
use common::{rendeq, text};
use rendeq::scene::{load_scene, parse_scene};

/// A white quad in front of the camera under a point light; `extra` is
/// appended (TOML), `edit` replaces text in it first.
fn quad_scene(edit: (&str, &str), extra: &str) -> String {
    let scene = white_quad().point_light([0.0, 0.0, 2.0]).text();
    assert!(scene.contains(edit.0), "{}", edit.0);
    format!("{}{extra}", scene.replacen(edit.0, edit.1, 1))
}

const NO_EDIT: (&str, &str) = ("[camera]", "[camera]");

fn write_scene(dir: &Path, text: &str) -> String {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// The error of loading `text` from `dir/scene.toml`.
fn load_error(dir: &Path, text: &str) -> String {
    let path = write_scene(dir, text);
    match load_scene(&path) {
        Ok(_) => panic!("the scene loaded but should fail:\n{text}"),
        Err(e) => format!("{e:#}"),
    }
}

/// Every count-like flag of every subcommand says what it takes in the
/// user's words, for `--spp -4`, `--spp=-4` and `--spp 0` alike, and exits
/// as for any malformed command line; `--seed` takes 0 and up.
#[test]
fn count_flags_say_they_take_whole_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), &quad_scene(NO_EDIT, ""));
    let s = scene.as_str();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let r = "ref.exr";
    let cases: &[(&[&str], &str, &str)] = &[
        (&["render", s, "--spp", "-4"], "1", "-4"),
        (&["render", s, "--spp=-4"], "1", "-4"),
        (&["render", s, "--spp", "0"], "1", "0"),
        (&["render", s, "--spp", "2.5"], "1", "2.5"),
        (&["render", s, "--threads", "0"], "1", "0"),
        (&["render", s, "--threads", "-2"], "1", "-2"),
        (&["render", s, "--seed", "-1"], "0", "-1"),
        (&["raster", s, "--supersampling", "0"], "1", "0"),
        (&["raster", s, "--threads", "0"], "1", "0"),
        (&["compare", s, "--out", o, "--spp", "-4"], "1", "-4"),
        (&["compare", s, "--out", o, "--vpls", "0"], "1", "0"),
        (&["compare", s, "--out", o, "--supersampling=-1"], "1", "-1"),
        (&["compare", s, "--out", o, "--threads", "0"], "1", "0"),
        (&["compare", s, "--out", o, "--seed", "x"], "0", "x"),
        (&["validate", "--threads", "0"], "1", "0"),
        (&["validate", "--seed", "-3"], "0", "-3"),
        (&["validate", s, "--spp", "-4"], "1", "-4"),
        (&["validate", s, "--block", "0"], "1", "0"),
        (&["bench", "--threads", "0"], "1", "0"),
        (
            &["converge", s, "--reference", r, "--spp", "1,-4"],
            "1",
            "-4",
        ),
        (&["converge", s, "--reference", r, "--seeds", "0"], "1", "0"),
        (
            &["converge", s, "--reference", r, "--threads", "0"],
            "1",
            "0",
        ),
        (&["diff", r, r, "--block", "0"], "1", "0"),
        (&["material", s, "white", "--samples", "-5"], "1", "-5"),
        (&["material", s, "white", "--seed", "-1"], "0", "-1"),
    ];
    for (args, least, given) in cases {
        let run = rendeq(args);
        let stderr = text(&run.stderr);
        let want = format!("expected a whole number ≥ {least}, got \"{given}\"");
        assert!(
            stderr.contains(&want),
            "rendeq {args:?}: wants `{want}`:\n{stderr}"
        );
        assert!(!stderr.contains("use '--"), "rendeq {args:?}: {stderr}");
        assert_eq!(run.status.code(), Some(2), "rendeq {args:?}: {stderr}");
    }
    assert!(!out.exists(), "nothing is written");
    // 0 is a seed like any other
    let exr = dir.path().join("o.exr");
    let run = rendeq(&[
        "render",
        s,
        "--spp",
        "1",
        "--seed",
        "0",
        "-o",
        exr.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
}

/// A value of the wrong type says what the field takes and what it got,
/// in the user's words, at the line and column of the value.
#[test]
fn mistyped_scene_values_are_explained_in_the_users_words() {
    let error = |text: &str| match parse_scene(text, Path::new("s.toml"), Path::new(".")) {
        Ok(_) => panic!("the scene loaded but should fail:\n{text}"),
        Err(e) => format!("{e:#}"),
    };
    let cases = [
        (
            quad_scene(NO_EDIT, "[render]\nspp = 1.5\n"),
            "line 19, column 7: [render]: spp: expected a whole number ≥ 1, got 1.5",
        ),
        (
            quad_scene(("fov = 40", "fov = \"wide\""), ""),
            "line 4, column 7: [camera]: fov: expected a number, got the text \"wide\"",
        ),
        (
            quad_scene(
                ("type = \"lambert\"", "type = \"lambert\"\nalbedo = 0.5"),
                "",
            ),
            "line 9, column 10: material #1 \"white\": albedo: expected a list of 3 numbers such as [0.5, 0.5, 0.5], got 0.5",
        ),
        (
            quad_scene(("edge_u = [2, 0, 0]", "edge_u = [2, 0]"), ""),
            "shape #1 (quad): edge_u: expected a list of 3 numbers such as [0.5, 0.5, 0.5], got a list of 2",
        ),
        (
            quad_scene(NO_EDIT, "[render]\nseed = -1\n"),
            "[render]: seed: expected a whole number ≥ 0, got -1",
        ),
        (
            quad_scene(NO_EDIT, "[render]\nmax_depth = \"deep\"\n"),
            "[render]: max_depth: expected a whole number, got the text \"deep\"",
        ),
        (
            quad_scene(NO_EDIT, "[raster]\nheadlight = 1\n"),
            "[raster]: headlight: expected true or false, got 1",
        ),
        (
            quad_scene(
                NO_EDIT,
                "[environment]\ntype = \"cubemap\"\nfiles = \"sky.png\"\n",
            ),
            "[environment]: files: expected a list such as [1, 2, 3], got the text \"sky.png\"",
        ),
    ];
    for (scene, want) in &cases {
        let msg = error(scene);
        assert!(msg.contains(want), "wants `{want}`:\n{msg}");
        for serde in [
            "invalid type",
            "invalid length",
            "expected u32",
            "expected f32",
        ] {
            assert!(!msg.contains(serde), "`{serde}` in:\n{msg}");
        }
        // the offending line is still shown, underlined
        assert!(msg.contains(" | ") && msg.contains('^'), "{msg}");
    }
}

/// A referenced file that is missing, with a file of nearly its name beside
/// it (a dash for an underscore, another case, a typo), gets a "did you
/// mean"; a missing folder is said to be missing. The message still names
/// the entry and the field.
#[test]
fn a_missing_file_suggests_the_near_miss_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("models")).unwrap();
    std::fs::create_dir_all(d.join("tex")).unwrap();
    std::fs::write(
        d.join("models/stanford-bunny.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    rendeq::image_io::write_rgb8_png(&d.join("tex/wood-floor.png"), 1, 1, &[128; 3]).unwrap();
    rendeq::image_io::write_rgb8_png(&d.join("sky_map.png"), 2, 1, &[128; 6]).unwrap();
    let obj = |file: &str| {
        quad_scene(
            NO_EDIT,
            &format!("[[shape]]\ntype = \"obj\"\nfile = \"{file}\"\nmaterial = \"white\"\n"),
        )
    };
    let cases = [
        (
            obj("models/stanford_bunny.obj"),
            &[
                "shape #2 (obj \"models/stanford_bunny.obj\")",
                "OBJ file",
                "stanford_bunny.obj not found (did you mean `stanford-bunny.obj`?)",
            ][..],
        ),
        (
            obj("models/Stanford-Buny.obj"),
            &["Stanford-Buny.obj not found (did you mean `stanford-bunny.obj`?)"],
        ),
        (
            obj("modles/stanford-bunny.obj"),
            &[
                "not found: the folder",
                "modles does not exist (did you mean `models`?)",
            ],
        ),
        (
            quad_scene(
                (
                    "type = \"lambert\"",
                    "type = \"lambert\"\nalbedo_texture = \"tex/wood_floor.png\"",
                ),
                "",
            ),
            &[
                "material #1 \"white\": albedo_texture: texture file",
                "wood_floor.png not found (did you mean `wood-floor.png`?)",
            ],
        ),
        (
            quad_scene(
                NO_EDIT,
                "[environment]\ntype = \"latlong\"\nfile = \"sky-map.png\"\n",
            ),
            &[
                "[environment]",
                "sky-map.png not found (did you mean `sky_map.png`?)",
            ],
        ),
    ];
    for (scene, wants) in &cases {
        let msg = load_error(d, scene);
        for want in *wants {
            assert!(msg.contains(want), "wants `{want}`:\n{msg}");
        }
    }
    // nothing near: no suggestion
    let msg = load_error(d, &obj("models/teapot.obj"));
    assert!(
        msg.contains("teapot.obj not found") && !msg.contains("did you mean"),
        "{msg}"
    );
}

/// An image whose bytes are another format than its name says (a PNG
/// renamed .exr) is named as what it is, wherever it is read: as an
/// environment map, as a texture, by `rendeq diff`; and an image given to
/// `rendeq merge` is called an image, not "not a render state" alone.
#[test]
fn an_image_of_another_format_than_its_name_says_is_named_as_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rendeq::image_io::write_rgb8_png(&d.join("real.png"), 2, 1, &[128; 6]).unwrap();
    std::fs::copy(d.join("real.png"), d.join("sky.exr")).unwrap();
    rendeq::image_io::write_exr(
        &d.join("real.exr"),
        1,
        1,
        vec![
            ("R".into(), vec![0.5]),
            ("G".into(), vec![0.5]),
            ("B".into(), vec![0.5]),
        ],
        &[],
    )
    .unwrap();
    std::fs::copy(d.join("real.exr"), d.join("wood.png")).unwrap();
    std::fs::write(d.join("empty.exr"), b"").unwrap();

    let sky = |file: &str| {
        quad_scene(
            NO_EDIT,
            &format!("[environment]\ntype = \"latlong\"\nfile = \"{file}\"\n"),
        )
    };
    let msg = load_error(d, &sky("sky.exr"));
    for want in [
        "[environment]",
        "sky.exr is a PNG image, not OpenEXR (its name ends in .exr): rename it to .png, or convert it",
    ] {
        assert!(msg.contains(want), "wants `{want}`:\n{msg}");
    }
    assert!(!msg.contains("file identifier missing"), "{msg}");
    let msg = load_error(d, &sky("empty.exr"));
    assert!(msg.contains("empty.exr is an empty file"), "{msg}");
    let msg = load_error(
        d,
        &quad_scene(
            (
                "type = \"lambert\"",
                "type = \"lambert\"\nalbedo_texture = \"wood.png\"",
            ),
            "",
        ),
    );
    assert!(
        msg.contains("albedo_texture")
            && msg.contains(
                "wood.png is an OpenEXR image, not PNG (its name ends in .png): rename it to .exr"
            ),
        "{msg}"
    );

    let sky = d.join("sky.exr");
    let real = d.join("real.exr");
    let run = rendeq(&["diff", sky.to_str().unwrap(), real.to_str().unwrap()]);
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("sky.exr is a PNG image, not OpenEXR")
            && !stderr.contains("file identifier"),
        "{stderr}"
    );
    let run = rendeq(&[
        "diff",
        real.to_str().unwrap(),
        d.join("real.png").to_str().unwrap(),
    ]);
    let stderr = text(&run.stderr);
    assert!(
        stderr.contains("real.png is a PNG image, not OpenEXR"),
        "{stderr}"
    );

    // an EXR given to `merge` in place of a render state
    let run = rendeq(&[
        "merge",
        real.to_str().unwrap(),
        "-o",
        d.join("merged.exr").to_str().unwrap(),
    ]);
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("real.exr: not a rendeq render state file: it is an OpenEXR image"),
        "{stderr}"
    );
}
