//! Errors inside an entry of the scene file: unknown, missing and mistyped
//! fields in materials, shapes, lights and the environment are reported at the
//! line of the offending key (the entry's header for a missing field), with
//! the entry (`material #6 "glossy"`, `shape #7 (sphere)`), the field, and the
//! nearest valid name for a typo.

mod common;

use std::path::Path;

use rendeq::scene::parse_scene;

/// The room of [`common::scenes::room`] (six named walls and a lamp, an
/// unnamed sphere), with a named point light, an unnamed spot and a sky.
fn room() -> String {
    common::scenes::room()
        .point_light([1.0, 2.0, 1.0])
        .set("name", "key")
        .set("intensity", 2.0)
        .light("spot")
        .set("position", [0.0, 2.4, 0.0])
        .set("direction", [0.0, -1.0, 0.0])
        .set("beam_width", 10.0)
        .set("cut_off_angle", 20.0)
        .constant_sky([0.1; 3])
        .set("scale", 1.0)
        .text()
}

fn error(text: &str) -> String {
    match parse_scene(text, Path::new("room.toml"), Path::new(".")) {
        Ok(_) => panic!("the scene loaded but should fail:\n{text}"),
        Err(e) => format!("{e:#}"),
    }
}

/// The 1-based line of the only line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let lines: Vec<usize> = (text.lines().enumerate())
        .filter(|(_, l)| l.contains(needle))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(lines.len(), 1, "`{needle}` must be on exactly one line");
    lines[0]
}

/// The line of the `n`-th (from 1) line that is exactly `header`.
fn header_line(text: &str, header: &str, n: usize) -> usize {
    (text.lines().enumerate())
        .filter(|(_, l)| l.trim() == header)
        .nth(n - 1)
        .map(|(i, _)| i + 1)
        .expect("header")
}

/// The line an error message reports: `room.toml: line N, ...`.
fn reported_line(msg: &str) -> usize {
    let rest = msg
        .strip_prefix("room.toml: line ")
        .unwrap_or_else(|| panic!("no line after the file name: {msg}"));
    rest[..rest.find(|c: char| !c.is_ascii_digit()).unwrap()]
        .parse()
        .unwrap()
}

/// [`room`] with `from` replaced by `to` (which must occur once).
fn edit(from: &str, to: &str) -> String {
    let room = room();
    assert_eq!(room.matches(from).count(), 1, "`{from}` must occur once");
    room.replace(from, to)
}

/// Loads `text`, checks the reported line and that the message holds every needle.
fn check(text: &str, line: usize, needles: &[&str]) {
    let msg = error(text);
    assert_eq!(reported_line(&msg), line, "{msg}");
    for n in needles {
        assert!(msg.contains(n), "the error lacks `{n}`:\n{msg}");
    }
}

#[test]
fn the_room_loads() {
    parse_scene(&room(), Path::new("room.toml"), Path::new(".")).unwrap();
}

#[test]
fn unknown_fields_are_reported_at_their_key_with_the_nearest_field() {
    let cases = [
        (
            "shininess = 80",
            "shinyness = 80",
            "material #6 \"glossy\": unknown field `shinyness` (did you mean `shininess`?)",
        ),
        (
            "radius = 0.6",
            "raduis = 0.6",
            "shape #7 (sphere): unknown field `raduis` (did you mean `radius`?)",
        ),
        (
            "angle = 0 }",
            "angel = 0 }",
            "shape #4 \"left\": transform.rotate: unknown field `angel` (did you mean `angle`?)",
        ),
        (
            "intensity = 2",
            "intensty = 2",
            "light #1 \"key\": unknown field `intensty` (did you mean `intensity`?)",
        ),
        (
            "radiance = [0.1, 0.1, 0.1]",
            "radiace = [0.1, 0.1, 0.1]",
            "[environment]: unknown field `radiace` (did you mean `radiance`?)",
        ),
        (
            "fov = 60",
            "fov = 60\nfocal = 3",
            "[camera]: unknown field `focal`, expected one of `position`",
        ),
    ];
    for (from, to, needle) in cases {
        let text = edit(from, to);
        let key = to.lines().last().unwrap();
        check(&text, line_of(&text, key), &[needle]);
    }
    // the column, and the whole key underlined
    let msg = error(&edit("shininess = 80", "shinyness = 80"));
    assert!(
        msg.contains(", column 1: ")
            && msg.contains("| shinyness = 80\n")
            && msg.ends_with("| ^^^^^^^^^"),
        "{msg}"
    );
    // a misspelt section
    let text = edit("[environment]", "[enviroment]");
    check(
        &text,
        line_of(&text, "[enviroment]"),
        &["unknown field `enviroment` (did you mean `environment`?)"],
    );
}

#[test]
fn missing_fields_are_reported_at_the_entrys_header() {
    let cases = [
        (
            "ks = [0.3, 0.3, 0.3]\n",
            "[[material]]",
            6,
            "material #6 \"glossy\": missing field `ks`",
        ),
        (
            "center = [0, 0.6, 0]\n",
            "[[shape]]",
            7,
            "shape #7 (sphere): missing field `center`",
        ),
        (
            "cut_off_angle = 20\n",
            "[[light]]",
            2,
            "light #2 (spot): missing field `cut_off_angle`",
        ),
        (
            "radiance = [0.1, 0.1, 0.1]\n",
            "[environment]",
            1,
            "[environment]: missing field `radiance`",
        ),
        (
            "type = \"constant\"\n",
            "[environment]",
            1,
            "[environment]: missing field `type`",
        ),
    ];
    for (removed, header, n, needle) in cases {
        let text = edit(removed, "");
        check(&text, header_line(&text, header, n), &[needle]);
    }
}

#[test]
fn mistyped_values_name_the_entry_and_the_field_at_the_value() {
    let cases = [
        (
            "shininess = 80",
            "shininess = \"80\"",
            "material #6 \"glossy\": shininess: expected a number, got the text \"80\"",
        ),
        (
            "edge_u = [4, 0, 0]\nedge_v = [0, 0, -4]",
            "edge_u = [4, 0, \"0\"]\nedge_v = [0, 0, -4]",
            "shape #1 \"floor\": edge_u: expected a number, got the text \"0\"",
        ),
        (
            "type = \"sphere\"",
            "type = \"sphre\"",
            "shape #7 (sphre): type: unknown value `sphre` (did you mean `sphere`?)",
        ),
        (
            "type = \"spot\"",
            "type = \"disk\"",
            "light #2 (disk): type: unknown value `disk`, expected one of `directional`, `point`, `spot`",
        ),
        (
            "beam_width = 10",
            "beam_width = \"10\"",
            "light #2 (spot): beam_width: expected a number, got the text \"10\"",
        ),
        (
            "intensity = 2",
            "intensity = 2\nambient = \"x\"",
            "light #1 \"key\": ambient: expected a number or an [r, g, b] array",
        ),
        (
            "scale = 1\n",
            "scale = \"1\"\n",
            "[environment]: scale: expected a number, got the text \"1\"",
        ),
    ];
    for (from, to, needle) in cases {
        let text = edit(from, to);
        let value_line = to.lines().find(|l| l.contains('"')).unwrap();
        check(&text, line_of(&text, value_line), &[needle]);
    }
}

/// Checks after parsing (a negative radius, a missing image) carry the line of
/// the entry's header, and the environment's file is named once.
#[test]
fn validation_errors_give_the_entrys_line() {
    let text = edit("radius = 0.6", "radius = -1");
    check(
        &text,
        header_line(&text, "[[shape]]", 7),
        &["shape #7 (sphere): radius must be > 0"],
    );
    let text = edit(
        "type = \"constant\"",
        "type = \"latlong\"\nfile = \"sky.exr\"",
    )
    .replace("radiance = [0.1, 0.1, 0.1]\n", "");
    let msg = error(&text);
    assert_eq!(reported_line(&msg), header_line(&text, "[environment]", 1));
    assert!(
        msg.contains("[environment]: file ./sky.exr not found") && !msg.contains("file: file"),
        "{msg}"
    );
}

#[test]
fn shape_and_light_names_are_unique() {
    let text = edit("name = \"back\"", "name = \"floor\"");
    check(
        &text,
        header_line(&text, "[[shape]]", 3),
        &["shape #3 \"floor\": the name \"floor\" is already used by shape #1 \"floor\""],
    );
    let text = edit("type = \"spot\"", "name = \"key\"\ntype = \"spot\"");
    check(
        &text,
        header_line(&text, "[[light]]", 2),
        &["already used by light #1 \"key\""],
    );
}

#[test]
fn syntax_errors_keep_their_line_and_column() {
    let text = edit("fov = 60", "fov = = 60");
    let msg = error(&text);
    let want = format!(
        "room.toml: TOML parse error at line {}, column 7",
        line_of(&text, "fov = = 60")
    );
    assert!(msg.starts_with(&want), "{msg}");
}
