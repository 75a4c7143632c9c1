//! The module graph of the library, read off the `crate::` paths in `src/`
//! (test modules left out): it has no cycle, and the layers of
//! `docs/architecture.md` hold (a lower layer never names a higher one).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules and the top-level modules each one names.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    collect(&src, &mut files);
    let top = |p: &Path| -> Option<String> {
        let rel = p.strip_prefix(&src).unwrap();
        let first = rel.components().next()?.as_os_str().to_str()?.to_string();
        let name = first.trim_end_matches(".rs").to_string();
        // the binary's modules (main.rs, cli/) are not the library's
        (!matches!(name.as_str(), "lib" | "main" | "cli")).then_some(name)
    };
    let modules: BTreeSet<String> = files.iter().filter_map(|p| top(p)).collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = modules
        .iter()
        .map(|m| (m.clone(), BTreeSet::new()))
        .collect();
    for path in &files {
        let Some(me) = top(path) else { continue };
        let text = std::fs::read_to_string(path).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for line in code.lines() {
            let line = line.split("//").next().unwrap_or("");
            for name in crate_paths(line) {
                if name != me && modules.contains(&name) {
                    graph.get_mut(&me).unwrap().insert(name);
                }
            }
        }
    }
    graph
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The first segment of every `crate::` path on a line, including the
/// names inside `use crate::{a::X, b}`.
fn crate_paths(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    for (i, _) in line.match_indices("crate::") {
        let rest = &line[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let group = group.split('}').next().unwrap_or("");
            for item in group.split(',') {
                let name = ident(item.trim());
                if !name.is_empty() {
                    out.push(name);
                }
            }
        } else {
            out.push(ident(rest));
        }
    }
    out
}

/// Strongly connected components of more than one module (Tarjan).
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'g> {
        graph: &'g BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'g str, usize>,
        low: BTreeMap<&'g str, usize>,
        stack: Vec<&'g str>,
        on_stack: BTreeSet<&'g str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'g>(s: &mut State<'g>, v: &'g str) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on_stack.insert(v);
        for w in &s.graph[v] {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.on_stack.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on_stack.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

#[test]
fn the_module_graph_has_no_cycle() {
    let graph = module_graph();
    assert!(graph.len() > 20, "read {} modules", graph.len());
    assert!(
        graph["integrator"].contains("light"),
        "the reader finds edges"
    );
    let found = cycles(&graph);
    assert!(found.is_empty(), "import cycles: {found:?}");
}

#[test]
fn the_cycle_finder_finds_a_planted_cycle() {
    let mut graph = module_graph();
    graph.get_mut("color").unwrap().insert("compare".into());
    assert!(!cycles(&graph).is_empty());
}

/// The layers of `docs/architecture.md`, lowest first: a module may name
/// modules of its own layer or below, never above.
const LAYERS: &[&[&str]] = &[
    &[
        "color",
        "frame",
        "warp",
        "distribution",
        "bilinear_distribution",
        "sampler",
        "filter",
        "parallel",
        "repro_sum",
        "progress",
        "bundled",
    ],
    &[
        "image_io",
        "texture",
        "normal_map",
        "metrics",
        "flip",
        "plot",
        "falsecolor",
    ],
    &["camera", "shape", "bsdf", "material", "light", "settings"],
    &["scene", "export", "provenance"],
    &["accel", "prepared", "film"],
    &["integrator", "render", "render_state"],
    &["raster"],
    &["compare"],
    &["validate", "bench"],
];

#[test]
fn lower_layers_never_name_higher_ones() {
    let graph = module_graph();
    let layer = |m: &str| {
        LAYERS
            .iter()
            .position(|l| l.contains(&m))
            .unwrap_or_else(|| panic!("module {m} is in no layer of docs/architecture.md"))
    };
    let mut wrong = Vec::new();
    for (m, uses) in &graph {
        for u in uses {
            if layer(u) > layer(m) {
                wrong.push(format!(
                    "{m} (layer {}) -> {u} (layer {})",
                    layer(m),
                    layer(u)
                ));
            }
        }
    }
    // the rasterizer reads scenes, never the path tracer
    for u in &graph["raster"] {
        if ["accel", "prepared", "integrator", "render"].contains(&u.as_str()) {
            wrong.push(format!("raster -> {u}"));
        }
    }
    assert!(wrong.is_empty(), "layer violations: {wrong:#?}");
}
