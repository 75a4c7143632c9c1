//! The scene file as a TOML document with positions: every entry is numbered
//! and labelled (`material #4 "glossy"`, `shape #7 (sphere)`, `[camera]`), its
//! `type` is moved where serde reads it without buffering ([`super::file`]),
//! and an error is reported at the line and column of the key it concerns (the
//! entry's header for a missing field), with the entry's label, the field, and
//! the nearest valid name for a typo.

use std::borrow::Cow;
use std::ops::Range;

use anyhow::{Result, anyhow};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue, Deserializer};

use super::file::SceneFile;

/// One entry of the file, for messages.
#[derive(Debug, Clone)]
pub struct Entry {
    /// `material #4 "glossy"`, `shape #7 (sphere)`, `shape #3 (obj "floor.obj")`,
    /// `light #2 "key"`, `[environment]`: numbered from 1 in file order within
    /// its section, named by its `name` when it has one, else by its type.
    pub label: String,
    /// The line of its header (1-based).
    pub line: usize,
}

impl std::fmt::Display for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.label)
    }
}

/// The entries of the arrays of tables and of `[environment]`, in file order.
#[derive(Debug, Clone, Default)]
pub(crate) struct Entries {
    pub materials: Vec<Entry>,
    pub shapes: Vec<Entry>,
    pub lights: Vec<Entry>,
    pub environment: Option<Entry>,
}

/// A key of an entry, with the dotted path from the entry (`transform.rotate.angle`).
struct Field {
    path: String,
    key: Range<usize>,
    value: Range<usize>,
}

/// Where an entry lies in the text and what it holds.
struct Located {
    label: String,
    /// From the header to the end of its last value.
    extent: Range<usize>,
    fields: Vec<Field>,
}

/// Parses the scene file `text`. Errors carry the line, the column and the
/// entry but not the file name.
pub fn read(text: &str) -> Result<(SceneFile, Entries)> {
    let root = DeTable::parse(text).map_err(|e| anyhow!("{}", e.to_string().trim_end()))?;
    let root_span = root.span();
    let mut root = root.into_inner();
    let mut index = vec![Located {
        label: String::new(),
        extent: 0..text.len(),
        fields: fields_of(&root, ""),
    }];
    let mut entries = Entries::default();
    for (key, value) in root.iter_mut() {
        let section = key.get_ref().as_ref();
        match section {
            "material" | "shape" | "light" => {
                let DeValue::Array(items) = value.get_mut() else {
                    continue; // serde says it must be an array of tables
                };
                let list: Vec<Entry> = items
                    .iter_mut()
                    .enumerate()
                    .map(|(i, item)| {
                        let label = entry_label(section, i + 1, item.get_ref());
                        tagged_entry(text, item, label, &mut index)
                    })
                    .collect::<Result<_>>()?;
                match section {
                    "material" => entries.materials = list,
                    "shape" => entries.shapes = list,
                    _ => entries.lights = list,
                }
            }
            "environment" => {
                let label = "[environment]".to_string();
                entries.environment = Some(tagged_entry(text, value, label, &mut index)?);
            }
            "camera" | "render" | "raster" => index.push(locate(value, format!("[{section}]"))),
            _ => {} // serde reports an unknown section, located by the root's keys
        }
    }
    let file = SceneFile::deserialize(Deserializer::from(Spanned::new(root_span, root)))
        .map_err(|e| explain(text, &index, &e))?;
    Ok((file, entries))
}

/// `section #n "name"`, or `section #n (type)` without a name.
fn entry_label(section: &str, n: usize, entry: &DeValue) -> String {
    let get = |key: &str| {
        entry
            .as_table()
            .and_then(|t| t.get(key))
            .and_then(|v| v.get_ref().as_str())
    };
    match (get("name"), get("type")) {
        (Some(name), _) => format!("{section} #{n} \"{name}\""),
        (None, Some("obj")) => match get("file") {
            Some(file) => format!("{section} #{n} (obj \"{file}\")"),
            None => format!("{section} #{n} (obj)"),
        },
        (None, Some(kind)) => format!("{section} #{n} ({kind})"),
        (None, None) => format!("{section} #{n}"),
    }
}

/// Indexes an entry chosen by `type` and rewrites `{ type = "x", ... }` as
/// `{ x = { ... } }`, serde's external tagging, whose key keeps the span of
/// the `type` value.
fn tagged_entry(
    text: &str,
    value: &mut Spanned<DeValue>,
    label: String,
    index: &mut Vec<Located>,
) -> Result<Entry> {
    let span = value.span();
    let located = locate(value, label.clone());
    let entry = Entry {
        label,
        line: position(text, located.extent.start).0,
    };
    let DeValue::Table(table) = value.get_mut() else {
        index.push(located);
        return Ok(entry); // serde says it must be a table
    };
    let Some((_, tag)) = table.remove_entry("type") else {
        return Err(located_error(
            text,
            span,
            &located.label,
            "missing field `type`",
        ));
    };
    let Some(kind) = tag.get_ref().as_str() else {
        return Err(located_error(
            text,
            tag.span(),
            &located.label,
            "type: must be a string",
        ));
    };
    let key = Spanned::new(tag.span(), Cow::Owned(kind.to_string()));
    let body = std::mem::take(table);
    table.insert(key, Spanned::new(span, DeValue::Table(body)));
    index.push(located);
    Ok(entry)
}

fn locate(value: &Spanned<DeValue>, label: String) -> Located {
    let fields = match value.get_ref() {
        DeValue::Table(t) => fields_of(t, ""),
        _ => Vec::new(),
    };
    let start = value.span().start;
    let end = fields
        .iter()
        .map(|f| f.value.end)
        .fold(value.span().end, usize::max);
    Located {
        label,
        extent: start..end,
        fields,
    }
}

/// Every key of `table`, and of the inline tables in it, with its dotted path.
fn fields_of(table: &DeTable, prefix: &str) -> Vec<Field> {
    let mut out = Vec::new();
    for (k, v) in table.iter() {
        let path = format!("{prefix}{}", k.get_ref());
        if let DeValue::Table(inner) = v.get_ref() {
            out.extend(fields_of(inner, &format!("{path}.")));
        }
        out.push(Field {
            path,
            key: k.span(),
            value: v.span(),
        });
    }
    out
}

/// A serde error as a located message: the entry, the field, and for a
/// misspelt field or value the nearest valid one.
fn explain(text: &str, index: &[Located], e: &toml::de::Error) -> anyhow::Error {
    let span = e.span().unwrap_or(0..0);
    // the innermost entry and field that contain the error
    let entry = index
        .iter()
        .rev()
        .find(|l| l.extent.contains(&span.start))
        .unwrap_or(&index[0]);
    let field = entry
        .fields
        .iter()
        .filter(|f| f.key.start <= span.start && span.start < f.value.end.max(f.key.end))
        .max_by_key(|f| f.key.start);
    let message = e.message();
    let unknown_field =
        message.starts_with("unknown field") || message.starts_with("unexpected keys in table");
    let detail = match field {
        Some(f) if unknown_field && f.key == span => {
            let (parent, name) = match f.path.rsplit_once('.') {
                Some((p, n)) => (format!("{p}: "), n),
                None => (String::new(), f.path.as_str()),
            };
            format!(
                "{parent}unknown field `{name}`{}",
                hint(name, &candidates(message))
            )
        }
        Some(f) if message.starts_with("unknown variant") => {
            let given = message.split('`').nth(1).unwrap_or("");
            format!(
                "{}: unknown value `{given}`{}",
                f.path,
                hint(given, &candidates(message))
            )
        }
        Some(f) => format!(
            "{}: {}",
            f.path,
            in_users_words(message, &entry.label, &f.path)
        ),
        None => in_users_words(message, &entry.label, ""),
    };
    located_error(text, span, &entry.label, &detail)
}

/// serde's message for a value of the wrong type (`invalid type: floating
/// point `1.5`, expected u32`) in the user's words (`expected a whole number
/// ≥ 1, got 1.5`); other messages as they are. `entry` and `field` tell
/// the fields that must be at least 1 (or 3).
fn in_users_words(message: &str, entry: &str, field: &str) -> String {
    let (given, expected) = if let Some(rest) = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "))
    {
        match rest.rsplit_once(", expected ") {
            Some((given, expected)) => (given_words(given), expected),
            None => return message.to_string(),
        }
    } else if let Some(rest) = message.strip_prefix("invalid length ") {
        match rest.split_once(", expected ") {
            Some((n, expected)) => (format!("a list of {n}"), expected),
            None => return message.to_string(),
        }
    } else {
        return message.to_string();
    };
    let least = match (entry, field) {
        ("[render]", "spp" | "rr_depth") | ("[camera]", "resolution") => 1,
        ("[raster]", "supersampling") => 1,
        ("[raster]", "sphere_segments") => 3,
        _ => 0,
    };
    let value = given.parse::<i128>().ok();
    let whole = |lo: i128, hi: i128| {
        // a whole number out of the type's range, else what the field takes
        let out_of_range = value.is_some_and(|v| v > hi || (lo < 0 && v < lo));
        let lo = if lo == 0 { least } else { lo };
        if out_of_range {
            format!("a whole number from {lo} to {hi}")
        } else if lo >= 0 {
            format!("a whole number ≥ {lo}")
        } else {
            "a whole number".to_string()
        }
    };
    let expected = match expected {
        "f32" | "f64" => "a number".to_string(),
        "u8" => whole(0, u8::MAX.into()),
        "u16" => whole(0, u16::MAX.into()),
        "u32" => whole(0, u32::MAX.into()),
        "u64" | "usize" => whole(0, u64::MAX.into()),
        "i8" => whole(i8::MIN.into(), i8::MAX.into()),
        "i16" => whole(i16::MIN.into(), i16::MAX.into()),
        "i32" => whole(i32::MIN.into(), i32::MAX.into()),
        "i64" | "isize" => whole(i64::MIN.into(), i64::MAX.into()),
        "a sequence" => "a list such as [1, 2, 3]".to_string(),
        "a boolean" => "true or false".to_string(),
        "a string" => "text in quotes".to_string(),
        other => match other.strip_prefix("an array of length ") {
            Some("2") => "a list of 2 numbers such as [640, 480]".to_string(),
            Some("3") => "a list of 3 numbers such as [0.5, 0.5, 0.5]".to_string(),
            Some(n) => format!("a list of {n} numbers"),
            None => other.to_string(),
        },
    };
    format!("expected {expected}, got {given}")
}

/// serde's name of a value (`floating point `1.5``, `string "x"`) as the
/// user wrote it (`1.5`, `the text "x"`).
fn given_words(given: &str) -> String {
    let quoted = |prefix: &str| {
        given
            .strip_prefix(prefix)
            .and_then(|v| v.strip_prefix('`'))
            .and_then(|v| v.strip_suffix('`'))
            .map(str::to_string)
    };
    if let Some(v) = quoted("floating point ")
        .or_else(|| quoted("integer "))
        .or_else(|| quoted("boolean "))
    {
        return v;
    }
    if let Some(text) = given.strip_prefix("string ") {
        return format!("the text {text}");
    }
    match given {
        "map" => "a table".to_string(),
        "sequence" => "a list".to_string(),
        other => other.to_string(),
    }
}

/// The valid names a serde or toml "unknown" message lists: toml's
/// "..., available keys: a, b" or serde's "..., expected one of `a`, `b`".
fn candidates(message: &str) -> Vec<&str> {
    if let Some((_, list)) = message.split_once("available keys: ") {
        return list.split(", ").map(str::trim).collect();
    }
    match message.split_once(", expected ") {
        Some((_, list)) => list.split('`').skip(1).step_by(2).collect(),
        None => Vec::new(),
    }
}

/// " (did you mean `x`?)" for the candidate nearest to `given` in edit
/// distance (transpositions count once), when it is within a third of its
/// length; else the list of valid names.
fn hint(given: &str, candidates: &[&str]) -> String {
    let nearest = candidates
        .iter()
        .map(|c| (strsim::osa_distance(given, c), *c))
        .min_by_key(|(d, _)| *d);
    match nearest {
        Some((d, c)) if d <= (c.chars().count() / 3).max(1) => format!(" (did you mean `{c}`?)"),
        Some(_) => {
            let list: Vec<String> = candidates.iter().map(|c| format!("`{c}`")).collect();
            format!(", expected one of {}", list.join(", "))
        }
        None => String::new(),
    }
}

/// `line L, column C: label: message`, then the line with the span underlined.
fn located_error(text: &str, span: Range<usize>, label: &str, message: &str) -> anyhow::Error {
    let (line, column) = position(text, span.start);
    let source = text.lines().nth(line - 1).unwrap_or("");
    let width = text[span.start.min(text.len())..span.end.min(text.len())]
        .lines()
        .next()
        .map_or(1, |s| s.chars().count().max(1));
    let gutter = " ".repeat(line.to_string().len());
    let label = if label.is_empty() {
        String::new()
    } else {
        format!("{label}: ")
    };
    anyhow!(
        "line {line}, column {column}: {label}{message}\n{gutter} |\n{line} | {source}\n{gutter} | {}{}",
        " ".repeat(column - 1),
        "^".repeat(width)
    )
}

/// The 1-based line and column (in characters) of byte `offset`.
fn position(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}
