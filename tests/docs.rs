//! Checks of the documentation, with std only (this test does not use the
//! rendeq library):
//!
//! 1. every relative Markdown link or image in `README.md` and `docs/**/*.md`
//!    names an existing file (relative to the Markdown file), and a
//!    `#fragment` into a Markdown file names a heading of it (GitHub's slugs);
//! 2. `README.md` has at most 250 lines;
//! 3. every field name of the scene-file schema (`src/scene/file.rs`: struct
//!    fields, the named fields of enum variants, and the `type` names that
//!    `rename_all` derives from variant names) appears in
//!    `docs/guide/scene-format.md` as `` `name` `` (or `` `"name"` ``);
//! 4. every `docs/*.md` link in a comment of `src/`, `tests/` or `benches/`
//!    names an existing page and heading;
//! 5. the user pages (all but `docs/performance-log.md`) say what is true
//!    now: no status or history phrases, no issue numbers;
//! 6. every repository path that the docs or the comments of `src/` and
//!    `tests/` write out (`src/...`, `tests/...`, `scripts/...`,
//!    `scenes/...`, `benches/...`, `docs/...`) exists, and every bare source
//!    file name written as code in the docs (`` `film.rs` ``) names a file.
//!
//! Each check reports everything it finds wrong in one failure message.

use std::collections::{BTreeSet, HashMap};
use std::fs;
use std::path::{Component, Path, PathBuf};

const README_MAX_LINES: usize = 250;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `README.md` and every `*.md` under `docs/`, sorted.
fn markdown_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut files = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut files);
    files.sort();
    files
}

/// The lines of `text` outside fenced code blocks, with their 1-based numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fence: Option<&str> = None;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        match fence {
            Some(f) => {
                if t.starts_with(f) {
                    fence = None;
                }
            }
            None if t.starts_with("```") => fence = Some("```"),
            None if t.starts_with("~~~") => fence = Some("~~~"),
            None => out.push((i + 1, line)),
        }
    }
    out
}

/// `line` without its inline code spans (a run of n backticks up to the next
/// run of n backticks).
fn strip_code_spans(line: &str) -> String {
    let b = line.as_bytes();
    let mut out = String::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'`' {
            let mut n = 0;
            while i + n < b.len() && b[i + n] == b'`' {
                n += 1;
            }
            let fence = &line[i..i + n];
            if let Some(end) = line[i + n..].find(fence) {
                i += n + end + n;
                continue;
            }
            out.push_str(fence);
            i += n;
        } else {
            let c = line[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// Link targets of one prose line: inline links and images `[..](target)`,
/// reference definitions `[label]: target`, and HTML `src="..."`/`href="..."`.
fn link_targets(line: &str) -> Vec<String> {
    let line = strip_code_spans(line);
    let mut out = Vec::new();
    let mut rest = line.as_str();
    while let Some(k) = rest.find("](") {
        let after = &rest[k + 2..];
        let target = if let Some(inner) = after.strip_prefix('<') {
            inner.split('>').next().unwrap_or("")
        } else {
            // up to the closing parenthesis, balancing inner ones; a title
            // after whitespace is not part of the target
            let mut depth = 0;
            let mut end = after.len();
            for (j, c) in after.char_indices() {
                match c {
                    '(' => depth += 1,
                    ')' if depth == 0 => {
                        end = j;
                        break;
                    }
                    ')' => depth -= 1,
                    _ => {}
                }
            }
            after[..end].split_whitespace().next().unwrap_or("")
        };
        out.push(target.to_string());
        rest = after;
    }
    let t = line.trim_start();
    if t.starts_with('[')
        && let Some(k) = t.find("]:")
        && !t[1..k].contains(']')
        && let Some(target) = t[k + 2..].split_whitespace().next()
    {
        out.push(target.trim_matches(['<', '>']).to_string());
    }
    for attr in ["src=\"", "href=\""] {
        let mut rest = line.as_str();
        while let Some(k) = rest.find(attr) {
            let after = &rest[k + attr.len()..];
            out.push(after.split('"').next().unwrap_or("").to_string());
            rest = after;
        }
    }
    out
}

fn is_external(target: &str) -> bool {
    let t = target.to_ascii_lowercase();
    ["http://", "https://", "mailto:", "ftp://", "data:"]
        .iter()
        .any(|p| t.starts_with(p))
}

/// `%20` and friends.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && b[i + 1].is_ascii_hexdigit()
            && b[i + 2].is_ascii_hexdigit()
        {
            let hex = |c: u8| (c as char).to_digit(16).unwrap() as u8;
            out.push(hex(b[i + 1]) * 16 + hex(b[i + 2]));
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// GitHub's anchor for a heading: the rendered text, lower-cased, without
/// punctuation other than `-` and `_`, spaces turned into `-`.
fn slug(heading: &str) -> String {
    // links in headings show only their text
    let mut text = String::new();
    let mut rest = heading;
    while let Some(open) = rest.find('[') {
        match rest[open..].find("](") {
            Some(mid) => {
                let close = rest[open + mid..].find(')').map(|c| open + mid + c);
                let Some(close) = close else { break };
                text.push_str(&rest[..open]);
                text.push_str(&rest[open + 1..open + mid]);
                rest = &rest[close + 1..];
            }
            None => break,
        }
    }
    text.push_str(rest);
    text.to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            '-' | '_' => Some(c),
            c if c.is_alphanumeric() => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a Markdown file: heading slugs (duplicates get `-1`, `-2`,
/// as on GitHub) and explicit `<a id="...">` / `<a name="...">` anchors.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = BTreeSet::new();
    for (_, line) in prose_lines(text) {
        let t = line.trim_start();
        let hashes = t.chars().take_while(|&c| c == '#').count();
        if (1..=6).contains(&hashes) && t[hashes..].starts_with(' ') {
            let h = t[hashes..].trim().trim_end_matches('#').trim();
            let s = slug(h);
            let n = seen.entry(s.clone()).or_insert(0);
            out.insert(if *n == 0 {
                s.clone()
            } else {
                format!("{s}-{n}")
            });
            *n += 1;
        }
        for attr in ["id=\"", "name=\""] {
            let mut rest = t;
            while let Some(k) = rest.find(attr) {
                let after = &rest[k + attr.len()..];
                out.insert(after.split('"').next().unwrap_or("").to_string());
                rest = after;
            }
        }
    }
    out
}

/// `path` with `.` and `..` resolved lexically (so a missing file still has a
/// name to report).
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

#[test]
fn relative_links_resolve() {
    let root = root();
    let files = markdown_files();
    assert!(
        files.len() > 1,
        "no Markdown files found under {}",
        root.display()
    );
    let mut anchor_cache: HashMap<PathBuf, BTreeSet<String>> = HashMap::new();
    let mut anchors_of = |p: &Path| -> BTreeSet<String> {
        anchor_cache
            .entry(p.to_path_buf())
            .or_insert_with(|| anchors(&fs::read_to_string(p).unwrap_or_default()))
            .clone()
    };
    let mut checked = 0;
    let mut broken = Vec::new();
    for file in &files {
        let text = fs::read_to_string(file).unwrap();
        let rel_file = file
            .strip_prefix(&root)
            .unwrap_or(file)
            .display()
            .to_string();
        let dir = file.parent().unwrap();
        for (n, line) in prose_lines(&text) {
            for target in link_targets(line) {
                if target.is_empty() || is_external(&target) {
                    continue;
                }
                checked += 1;
                let (path_part, fragment) = match target.split_once('#') {
                    Some((p, f)) => (p, Some(f)),
                    None => (target.as_str(), None),
                };
                let dest = if path_part.is_empty() {
                    file.clone()
                } else {
                    normalize(&dir.join(percent_decode(path_part)))
                };
                let rel_dest = dest.strip_prefix(&root).unwrap_or(&dest);
                if !dest.exists() {
                    broken.push(format!(
                        "{rel_file}:{n}: ({target}): {} does not exist",
                        rel_dest.display()
                    ));
                    continue;
                }
                if let Some(fragment) = fragment.filter(|f| !f.is_empty())
                    && dest.extension().is_some_and(|x| x == "md")
                {
                    let fragment = percent_decode(fragment).to_lowercase();
                    if !anchors_of(&dest).contains(&fragment) {
                        broken.push(format!(
                            "{rel_file}:{n}: ({target}): no heading #{fragment} in {}",
                            rel_dest.display()
                        ));
                    }
                }
            }
        }
    }
    assert!(
        checked > 0,
        "found no relative links at all: the scan is broken"
    );
    assert!(
        broken.is_empty(),
        "{} broken relative link(s) of {checked} checked:\n{}",
        broken.len(),
        broken.join("\n")
    );
}

#[test]
fn readme_is_short() {
    let text = fs::read_to_string(root().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md has {lines} lines, at most {README_MAX_LINES} allowed: move details into docs/"
    );
}

/// serde's `rename_all` of a variant or field name.
fn rename(name: &str, rule: &str) -> String {
    let words = |sep: &str| {
        let mut s = String::new();
        for (i, c) in name.chars().enumerate() {
            if c.is_uppercase() && i > 0 {
                s.push_str(sep);
            }
            s.extend(c.to_lowercase());
        }
        s
    };
    match rule {
        "snake_case" => words("_"),
        "kebab-case" => words("-"),
        "lowercase" => name.to_lowercase(),
        "UPPERCASE" => name.to_uppercase(),
        "SCREAMING_SNAKE_CASE" => words("_").to_uppercase(),
        _ => name.to_string(),
    }
}

/// The value of `key = "..."` in an attribute text, if any.
fn attr_value(attrs: &str, key: &str) -> Option<String> {
    let mut rest = attrs;
    while let Some(k) = rest.find(key) {
        let before_ok = k == 0
            || !rest.as_bytes()[k - 1].is_ascii_alphanumeric() && rest.as_bytes()[k - 1] != b'_';
        let after = rest[k + key.len()..].trim_start();
        if before_ok && let Some(v) = after.strip_prefix('=') {
            let v = v.trim_start();
            if let Some(v) = v.strip_prefix('"') {
                return v.split('"').next().map(str::to_string);
            }
        }
        rest = &rest[k + key.len()..];
    }
    None
}

/// The identifier at the start of `s`.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// Names a scene file can contain, from the serde schema: field names (after
/// `rename`/`rename_all`) and the variant names of enums with a `rename_all`
/// that are not `untagged`. A line-based reading of `file.rs`, which keeps
/// one field or variant per line.
fn schema_names(src: &str) -> BTreeSet<String> {
    enum Item {
        Struct {
            rename_all: Option<String>,
        },
        Enum {
            rename_all: Option<String>,
            untagged: bool,
        },
    }
    let mut names = BTreeSet::new();
    let mut attrs = String::new(); // attributes before the next item, field or variant
    let mut item: Option<Item> = None;
    let mut depth = 0i32;
    for raw in src.lines() {
        let line = raw.trim();
        if line.starts_with("//") || line.is_empty() {
            continue;
        }
        if line.starts_with("#[") {
            attrs.push_str(line);
            attrs.push(' ');
            continue;
        }
        let line_attrs = std::mem::take(&mut attrs);
        let code = line.split("//").next().unwrap_or("");
        let opens = code.matches('{').count() as i32;
        let closes = code.matches('}').count() as i32;
        if depth == 0 {
            let decl = code.strip_prefix("pub ").unwrap_or(code);
            let item_attrs = line_attrs;
            let rename_all = attr_value(&item_attrs, "rename_all");
            // the tag of an internally tagged enum is a field too (`type`)
            if let Some(tag) = attr_value(&item_attrs, "tag") {
                names.insert(tag);
            }
            item = if decl.starts_with("struct ") && opens > 0 {
                Some(Item::Struct { rename_all })
            } else if decl.starts_with("enum ") && opens > 0 {
                Some(Item::Enum {
                    rename_all,
                    untagged: item_attrs.contains("untagged"),
                })
            } else {
                None
            };
        } else if let Some(it) = &item {
            let field_attrs = line_attrs;
            let decl = code.strip_prefix("pub ").unwrap_or(code);
            let id = ident(decl);
            let is_field = !id.is_empty() && decl[id.len()..].trim_start().starts_with(':');
            let field_name = |rule: &Option<String>| {
                attr_value(&field_attrs, "rename").unwrap_or_else(|| match rule {
                    Some(r) => rename(id, r),
                    None => id.to_string(),
                })
            };
            match it {
                Item::Struct { rename_all } if depth == 1 && is_field => {
                    names.insert(field_name(rename_all));
                }
                Item::Enum {
                    rename_all,
                    untagged,
                } if depth == 1 && !id.is_empty() && !untagged && rename_all.is_some() => {
                    let r = rename_all.as_deref().unwrap();
                    names.insert(
                        attr_value(&field_attrs, "rename").unwrap_or_else(|| rename(id, r)),
                    );
                }
                // named fields of a struct-like variant (`rename_all` on an
                // enum renames variants, not their fields)
                Item::Enum { .. } if depth == 2 && is_field => {
                    names.insert(field_name(&None));
                }
                _ => {}
            }
        }
        depth += opens - closes;
        if depth == 0 {
            item = None;
        }
    }
    names
}

/// The source of the item `decl` (`enum SamplerKind`) in `src`: its
/// attribute lines right above it, and its body.
fn item_source(src: &str, decl: &str) -> String {
    let lines: Vec<&str> = src.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with(&format!("pub {decl} {{")))
        .unwrap_or_else(|| panic!("no `pub {decl}` found"));
    let first = (0..start)
        .rev()
        .take_while(|&i| lines[i].starts_with("#["))
        .last()
        .unwrap_or(start);
    let end = start + lines[start..].iter().position(|l| *l == "}").unwrap();
    lines[first..=end].join("\n")
}

#[test]
fn scene_format_documents_every_field() {
    let root = root();
    let src = fs::read_to_string(root.join("src/scene/file.rs")).unwrap();
    let doc = fs::read_to_string(root.join("docs/guide/scene-format.md")).unwrap();
    let mut names = schema_names(&src);
    // the choices the schema reads straight into the library's own enums
    for (file, item) in [
        ("src/sampler.rs", "enum SamplerKind"),
        ("src/scene/raster_inputs.rs", "enum ShadingMethod"),
        ("src/scene/raster_inputs.rs", "enum LightingModel"),
    ] {
        let text = fs::read_to_string(root.join(file)).unwrap();
        names.extend(schema_names(&item_source(&text, item)));
    }
    // guard against a parser that silently finds nothing
    for known in [
        "position",
        "max_depth",
        "lambert",
        "edge_u",
        "blinn-phong",
        "material",
    ] {
        assert!(
            names.contains(known),
            "the schema reader did not find `{known}` in src/scene/file.rs (found: {names:?})"
        );
    }
    let missing: Vec<&String> = names
        .iter()
        .filter(|n| !doc.contains(&format!("`{n}`")) && !doc.contains(&format!("`\"{n}\"`")))
        .collect();
    assert!(
        missing.is_empty(),
        "{} scene-file name(s) from src/scene/file.rs are not documented in docs/guide/scene-format.md (as `name`): {}",
        missing.len(),
        missing
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

#[test]
fn slugs_follow_github() {
    assert_eq!(
        slug("Multiple importance sampling"),
        "multiple-importance-sampling"
    );
    assert_eq!(
        slug("Sphere lights: the cone pdf"),
        "sphere-lights-the-cone-pdf"
    );
    assert_eq!(slug("`rendeq raster`"), "rendeq-raster");
    assert_eq!(slug("`type = \"lambert\"`"), "type--lambert");
    assert_eq!(slug("`[[material]]`"), "material");
    assert_eq!(slug("Lat-long: the Jacobian"), "lat-long-the-jacobian");
    assert_eq!(slug("See [the guide](x.md) now"), "see-the-guide-now");
    let a = anchors("# A\n\n```\n# not a heading\n```\n## A\n");
    assert!(a.contains("a") && a.contains("a-1") && !a.contains("not-a-heading"));
}

/// Every Markdown page under docs (with an optional `#fragment`) that a comment in
/// `src/`, `tests/` or `benches/` names: the code's links into the theory.
#[test]
fn code_comments_link_to_existing_sections() {
    let root = root();
    let mut files = Vec::new();
    let mut stack = vec![root.join("src"), root.join("tests"), root.join("benches")];
    while let Some(dir) = stack.pop() {
        for e in fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    let mut broken = Vec::new();
    let mut checked = 0;
    for file in &files {
        let text = fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let mut rest = line;
            while let Some(k) = rest.find("docs/") {
                let tail = &rest[k..];
                let end = tail
                    .find(|c: char| !(c.is_ascii_alphanumeric() || "/._-#".contains(c)))
                    .unwrap_or(tail.len());
                let target = tail[..end].trim_end_matches('.');
                rest = &tail[end..];
                let (path, fragment) = match target.split_once('#') {
                    Some((p, f)) => (p, Some(f)),
                    None => (target, None),
                };
                if !path.ends_with(".md") {
                    continue;
                }
                checked += 1;
                let dest = root.join(path);
                let at = format!(
                    "{}:{}: {target}",
                    file.strip_prefix(&root).unwrap().display(),
                    n + 1
                );
                if !dest.exists() {
                    broken.push(format!("{at}: no such file"));
                } else if let Some(f) = fragment
                    && !anchors(&fs::read_to_string(&dest).unwrap()).contains(f)
                {
                    broken.push(format!("{at}: no heading #{f}"));
                }
            }
        }
    }
    assert!(checked > 3, "found only {checked} links in the code");
    assert!(
        broken.is_empty(),
        "broken links in code comments:\n{}",
        broken.join("\n")
    );
}

/// Phrases that narrate a page's history or a passing state of the code
/// ("what it finds today", "being fixed", "as before") instead of saying what
/// is true now. A user's page describes the program as it is; how it came to
/// be belongs in commit bodies and in `docs/performance-log.md`, the one page
/// that may keep history (and is therefore not scanned). Matched
/// case-insensitively, in prose and code alike. References to issue numbers
/// are refused separately ([`issue_reference`]).
const HISTORY_PHRASES: &[&str] = &[
    "what it finds today",
    "what it found",
    "what is missing",
    "being fixed",
    "before these tests",
    "as before",
    "so the layout stays",
    "the earlier",
    "no longer",
    "used to be",
    "was replaced",
    "is now",
    "are now",
    "now set to",
    "th session",
    "the later",
    "was rewritten",
    "of this commit",
];

/// The user pages [`user_pages_state_the_present`] scans: everything a user
/// reads as documentation of the program as it is.
fn user_pages() -> Vec<PathBuf> {
    let root = root();
    let mut files = vec![
        root.join("README.md"),
        root.join("docs/testing.md"),
        root.join("docs/architecture.md"),
        root.join("docs/performance.md"),
    ];
    for dir in ["docs/guide", "docs/theory"] {
        for e in fs::read_dir(root.join(dir)).unwrap().flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "md") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

/// An "issue 15", "issue #15", "issues #15 and #20" or "(#20)" in `line`,
/// if any.
fn issue_reference(line: &str) -> Option<String> {
    let lower = line.to_lowercase();
    let b = lower.as_bytes();
    let digit_at = |i: usize| i < b.len() && b[i].is_ascii_digit();
    let mut rest = 0;
    while let Some(k) = lower[rest..].find("issue") {
        let start = rest + k;
        let mut i = start + "issue".len();
        if i < b.len() && b[i] == b's' {
            i += 1;
        }
        while i < b.len() && b[i] == b' ' {
            i += 1;
        }
        if i < b.len() && b[i] == b'#' {
            i += 1;
        }
        if digit_at(i) {
            let end = (i..b.len())
                .find(|&j| !b[j].is_ascii_digit())
                .unwrap_or(b.len());
            return Some(lower[start..end].to_string());
        }
        rest = start + 1;
    }
    // a bare GitHub reference in parentheses, `(#20)` (not an entry label
    // such as `shape #7`, nor a heading anchor `](#x)`)
    let mut rest = 0;
    while let Some(k) = lower[rest..].find("(#") {
        let i = rest + k + 2;
        let end = (i..b.len())
            .find(|&j| !b[j].is_ascii_digit())
            .unwrap_or(b.len());
        if end > i && end < b.len() && b[end] == b')' {
            return Some(lower[rest + k + 1..end].to_string());
        }
        rest = i;
    }
    None
}

#[test]
fn user_pages_state_the_present() {
    let root = root();
    let mut found = Vec::new();
    for file in user_pages() {
        let text = fs::read_to_string(&file).unwrap();
        let rel = file.strip_prefix(&root).unwrap().display().to_string();
        for (n, line) in text.lines().enumerate() {
            let lower = line.to_lowercase();
            for phrase in HISTORY_PHRASES {
                if lower.contains(phrase) {
                    found.push(format!("{rel}:{}: \"{phrase}\": {}", n + 1, line.trim()));
                }
            }
            if let Some(r) = issue_reference(line) {
                found.push(format!("{rel}:{}: \"{r}\": {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} line(s) of user pages narrate history or status instead of the present \
         (history goes into commit bodies and docs/performance-log.md):\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn issue_references_are_recognised() {
    assert_eq!(
        issue_reference("edge cases of issue #15, which"),
        Some("issue #15".into())
    );
    assert_eq!(issue_reference("see issue 25"), Some("issue 25".into()));
    assert_eq!(issue_reference("exit 1 (#20); images"), Some("#20".into()));
    assert_eq!(
        issue_reference("exit 1 (issues #20 and #21)"),
        Some("issues #20".into())
    );
    assert_eq!(
        issue_reference("[the harness](#the-chi-square-harness)"),
        None
    );
    assert_eq!(issue_reference("no issue with it, 25 times"), None);
    assert_eq!(issue_reference("entry labels `shape #7 (sphere)`"), None);
}

/// The top-level directories whose paths the docs and comments name relative
/// to the repository root.
const PATH_PREFIXES: &[&str] = &["src/", "tests/", "scripts/", "scenes/", "benches/", "docs/"];

/// Files of other projects that the docs cite by their own paths (Mitsuba's
/// sources), which are not files of this repository.
const FOREIGN_FILES: &[&str] = &["src/bsdfs/phong.cpp", "chi2.py"];

/// The page whose bare source names are not checked: the performance log
/// records experiments, and names files that exist only on their branches.
const HISTORY_PAGE: &str = "docs/performance-log.md";

/// Every file under `dir` (recursively), skipping `target/` and dot
/// directories.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if !name.starts_with('.') && name != "target" {
                    stack.push(p);
                }
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The comment text of a Rust source line (after its first `//`), or "".
fn comment_part(line: &str) -> &str {
    line.find("//").map_or("", |k| &line[k..])
}

/// `token` without what follows a path: a `#anchor`, a `:line` suffix and
/// trailing punctuation.
fn clean_path(token: &str) -> &str {
    let t = token.split('#').next().unwrap_or("");
    let t = t.split(':').next().unwrap_or("");
    t.trim_end_matches(['.', ',', ';', '!', '?', ')', ']', '\'', '"', '`'])
}

/// A path that stands for many files or for the reader's own: a glob, an
/// ellipsis, a `<name>` or `{a,b}` or `$VAR`, or a component written in
/// capitals such as `NAME` or `X` (`scenes/NAME.toml`).
fn is_placeholder(path: &str) -> bool {
    path.contains(['*', '<', '>', '{', '}', '$', '…'])
        || path.contains("...")
        || path.split('/').any(|c| {
            let stem = c.split('.').next().unwrap_or("");
            stem.chars().any(|ch| ch.is_ascii_uppercase())
                && stem
                    .chars()
                    .all(|ch| ch.is_ascii_uppercase() || ch.is_ascii_digit() || ch == '_')
                && !["README", "LICENSE"].contains(&stem)
        })
}

/// The repository-relative paths that `text` names: each word that starts
/// with one of [`PATH_PREFIXES`] at a word boundary (so not `../src/`, and
/// not a Markdown link target `](src/..)`, which is relative to its page and
/// checked by [`relative_links_resolve`]), cleaned by [`clean_path`].
fn named_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let is_path_byte = |c: u8| c.is_ascii_alphanumeric() || b"_-./".contains(&c);
    for prefix in PATH_PREFIXES {
        let mut rest = 0;
        while let Some(k) = text[rest..].find(prefix) {
            let start = rest + k;
            rest = start + prefix.len();
            if start > 0 && is_path_byte(b[start - 1]) {
                continue;
            }
            if text[..start].ends_with("](") {
                continue;
            }
            let end = text[start..]
                .find(|c: char| c.is_whitespace() || "`\"'(),[]|".contains(c))
                .map_or(text.len(), |e| start + e);
            let path = clean_path(&text[start..end]);
            if !path.is_empty() {
                out.push(path.to_string());
            }
        }
    }
    out
}

/// Bare source file names written as code in a Markdown line (`` `film.rs` ``,
/// `` `compare/coverage.rs` ``): words of its code spans that end in `.rs`,
/// `.py` or `.sh` and do not start with one of [`PATH_PREFIXES`].
fn bare_source_names(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(open) = rest.find('`') {
        let after = &rest[open + 1..];
        let Some(close) = after.find('`') else { break };
        for word in after[..close].split_whitespace() {
            let w = clean_path(word.trim_start_matches(['(', '[', '"', '\'']));
            if [".rs", ".py", ".sh"].iter().any(|x| w.ends_with(x))
                && !PATH_PREFIXES.iter().any(|p| w.starts_with(p))
                && !w.starts_with('/')
                && !w.starts_with("..")
                && !is_placeholder(w)
            {
                out.push(w.to_string());
            }
        }
        rest = &after[close + 1..];
    }
    out
}

/// Paths named in `README.md`, `docs/**/*.md` and the comments of
/// `src/**/*.rs` and `tests/**/*.rs` exist; bare source names in the docs
/// name some file of the repository.
#[test]
fn named_paths_exist() {
    let root = root();
    let all_files: Vec<String> = files_under(&root)
        .iter()
        .map(|p| {
            p.strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    // (file, line number, text to scan, whether to check its bare names)
    let mut sources = Vec::new();
    for file in markdown_files() {
        let text = fs::read_to_string(&file).unwrap();
        let bare_names = file != root.join(HISTORY_PAGE);
        for (n, line) in text.lines().enumerate() {
            sources.push((file.clone(), n + 1, line.to_string(), bare_names));
        }
    }
    for dir in ["src", "tests"] {
        for file in files_under(&root.join(dir)) {
            if file.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let text = fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                sources.push((file.clone(), n + 1, comment_part(line).to_string(), false));
            }
        }
    }
    let mut checked = 0;
    let mut missing = Vec::new();
    for (file, n, text, check_bare_names) in &sources {
        let rel = file.strip_prefix(&root).unwrap().display();
        for path in named_paths(text) {
            checked += 1;
            if !root.join(&path).exists()
                && !is_placeholder(&path)
                && !FOREIGN_FILES.contains(&path.as_str())
            {
                missing.push(format!("{rel}:{n}: {path} does not exist"));
            }
        }
        if *check_bare_names {
            for name in bare_source_names(text) {
                checked += 1;
                if FOREIGN_FILES.contains(&name.as_str()) {
                    continue;
                }
                let suffix = format!("/{name}");
                if !all_files.iter().any(|f| *f == name || f.ends_with(&suffix)) {
                    missing.push(format!(
                        "{rel}:{n}: `{name}` names no file of the repository"
                    ));
                }
            }
        }
    }
    assert!(
        checked > 50,
        "found only {checked} paths: the scan is broken"
    );
    assert!(
        missing.is_empty(),
        "{} path(s) named in the docs or in code comments do not exist:\n{}",
        missing.len(),
        missing.join("\n")
    );
}

#[test]
fn named_paths_are_cleaned() {
    assert_eq!(
        named_paths(
            "see `src/film.rs:120`, and src/validate/ (or docs/testing.md#the-chi-square-harness)."
        ),
        ["src/film.rs", "src/validate/", "docs/testing.md"]
    );
    assert!(named_paths("[a](../src/film.rs) [b](src/x.rs) crate/src/y.rs").is_empty());
    assert!(is_placeholder("scenes/NAME.toml") && is_placeholder("scenes/cornell/*.obj"));
    assert!(!is_placeholder("docs/guide/README.md"));
    assert_eq!(
        bare_source_names("in `integrator.rs` and `compare/coverage.rs`: `cargo test`"),
        ["integrator.rs", "compare/coverage.rs"]
    );
}
