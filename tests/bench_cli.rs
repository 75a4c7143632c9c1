//! `rendeq bench`: the suite runs from the command line, its table and JSON
//! carry every documented field, and the figures are consistent with each
//! other (efficiency = spp / (variance per sample x render time)).

mod common;

use std::process::Command;

use common::run_ok;

#[test]
fn bench_quick_writes_the_documented_report() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = run_ok(
        Command::new(env!("CARGO_BIN_EXE_rendeq"))
            .args(["bench", "--quick", "--only", "cornell,spot_sky", "--json"])
            .arg(&json),
    );
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("commit") && table.contains("efficiency"),
        "{table}"
    );
    // every column that is not a count has its unit in the header, the
    // columns that are not obvious a line of legend under the table, and
    // the peers' comparison a pointer
    let header = table.lines().nth(1).unwrap();
    for unit in [
        "load s",
        "build s",
        "render s",
        "Msample/s",
        "Mrays/s",
        "ns/smp",
        "var/sample L²",
        "efficiency 1/s",
        "B/tri",
    ] {
        assert!(header.contains(unit), "no `{unit}` in the header: {header}");
    }
    for legend in [
        "var/sample L²: spp x the variance of the pixel mean",
        "efficiency 1/s: 1 / (variance of the pixel mean x render s)",
        "B/tri: BVH bytes per triangle",
        "ns/smp: render wall time per camera sample",
        "Peers (Mitsuba 3, Cycles) side by side: benches/peers/suite.py (docs/performance.md)",
    ] {
        assert!(
            table.contains(legend),
            "no `{legend}` under the table:\n{table}"
        );
    }
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["cpu", "threads", "simd", "commit", "version"] {
        assert!(r["machine"].get(key).is_some(), "machine.{key}");
    }
    let scenes = r["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 2);
    for s in scenes {
        for key in [
            "name",
            "file",
            "width",
            "height",
            "spp",
            "triangles",
            "load_seconds",
            "build_seconds",
            "render_seconds",
            "samples_per_second",
            "rays_per_second",
            "ns_per_sample",
            "variance_per_sample",
            "efficiency",
            "bvh_bytes_per_triangle",
            "image_mean",
        ] {
            assert!(s.get(key).is_some(), "{}: no {key}", s["name"]);
        }
        let f = |k: &str| s[k].as_f64().unwrap();
        let samples = f("width") * f("height") * f("spp");
        assert!((f("samples_per_second") * f("render_seconds") / samples - 1.0).abs() < 1e-6);
        let efficiency = f("spp") / (f("variance_per_sample") * f("render_seconds"));
        assert!((f("efficiency") / efficiency - 1.0).abs() < 1e-9);
        assert!(f("variance_per_sample") > 0.0 && f("rays_per_second") >= f("samples_per_second"));
    }
    assert_eq!(
        scenes[1]["triangles"].as_u64(),
        Some(5858),
        "spot and its ground quad"
    );
}

#[test]
fn bench_rejects_an_unknown_scene_by_name() {
    let out = Command::new(env!("CARGO_BIN_EXE_rendeq"))
        .args(["bench", "--only", "kitchen"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("kitchen") && err.contains("bunny_sky"),
        "{err}"
    );
}

#[test]
fn bench_list_prints_the_suite_and_renders_nothing() {
    // the same list whatever the flags: a header, then name, file, spp and
    // the spp of --quick
    for flags in [&["--list"][..], &["--list", "--quick"]] {
        let out = Command::new(env!("CARGO_BIN_EXE_rendeq"))
            .arg("bench")
            .args(flags)
            .output()
            .unwrap();
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        assert_eq!(
            header,
            ["scene", "file", "spp", "quick_spp"],
            "{flags:?}: {text}"
        );
        let lines: Vec<Vec<&str>> = lines.map(|l| l.split_whitespace().collect()).collect();
        assert_eq!(lines.len(), rendeq::bench::SUITE.len(), "{text}");
        for (l, s) in lines.iter().zip(rendeq::bench::SUITE.iter()) {
            let (spp, quick) = (s.spp.to_string(), s.quick_spp.to_string());
            assert_eq!(l, &[s.name, s.file, &spp, &quick], "{flags:?}");
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenes")
                .join(s.file);
            assert!(path.exists(), "{}", path.display());
        }
        assert!(out.stderr.is_empty(), "nothing rendered, nothing reported");
    }
}
