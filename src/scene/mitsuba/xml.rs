//! Mitsuba 3's scene XML as a tree of owned nodes, each with the file and
//! line it came from: `<include>` files are read in place (relative to the
//! file that names them), `<default>` parameters and the `-D` overrides are
//! substituted for `$name` in every attribute, and `id`s are collected for
//! `<ref>`. [`Object`] reads one plugin's properties and remembers which it
//! read, so that a misspelt or unused property is an error, never ignored.

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use anyhow::{Result, anyhow, bail};

/// Where a node is: its file and 1-based line.
#[derive(Debug, Clone)]
pub struct Place {
    pub file: Rc<PathBuf>,
    pub line: usize,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: line {}", self.file.display(), self.line)
    }
}

/// An element with its attributes (substituted) and children.
#[derive(Debug, Clone)]
pub struct Node {
    pub tag: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Node>,
    pub place: Place,
}

impl Node {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The element as it reads in messages: `<shape type="obj">`.
    pub fn label(&self) -> String {
        match self.attr("type") {
            Some(t) => format!("<{} type=\"{t}\">", self.tag),
            None => match self.attr("name") {
                Some(n) => format!("<{} name=\"{n}\">", self.tag),
                None => format!("<{}>", self.tag),
            },
        }
    }

    /// "<label> at file: line n", for messages.
    pub fn at(&self) -> String {
        format!("{} at {}", self.label(), self.place)
    }
}

/// A parsed scene: its root `<scene>`, the objects by `id`, the ids some
/// `<ref>` names, every file read.
pub struct Document {
    pub root: Node,
    pub ids: HashMap<String, Node>,
    pub referenced: std::collections::HashSet<String>,
    pub files: Vec<PathBuf>,
}

impl Document {
    /// The folder file names resolve against: the main scene file's (as
    /// Mitsuba's file resolver), then that of the file the element is in.
    pub fn resolve(&self, name: &str, at: &Place) -> PathBuf {
        resolve(&self.files[0], name, &at.file)
    }
}

fn resolve(main: &Path, name: &str, own: &Path) -> PathBuf {
    let in_main = main.parent().unwrap_or(Path::new(".")).join(name);
    let in_own = own.parent().unwrap_or(Path::new(".")).join(name);
    if in_main.exists() || !in_own.exists() {
        in_main
    } else {
        in_own
    }
}

/// Reads `path` and its includes, with `defines` (`-D name=value`) taking
/// precedence over the file's `<default>`s.
pub fn read(path: &Path, defines: &[(String, String)]) -> Result<Document> {
    let mut files = Vec::new();
    let mut params: HashMap<String, String> = defines.iter().cloned().collect();
    let mut root = read_file(path, path, &mut files, 0)?;
    if root.tag != "scene" {
        bail!(
            "{}: the root element is <{}>, not <scene>",
            root.place,
            root.tag
        );
    }
    // defaults first (they apply to the whole file, wherever they stand),
    // then every attribute substituted
    for d in root.children.iter().filter(|c| c.tag == "default") {
        let (Some(name), Some(value)) = (d.attr("name"), d.attr("value")) else {
            bail!("{}: <default> needs name and value", d.place);
        };
        params.entry(name.into()).or_insert_with(|| value.into());
    }
    substitute(&mut root, &params)?;
    root.children.retain(|c| c.tag != "default");
    let mut ids = HashMap::new();
    let mut referenced = std::collections::HashSet::new();
    collect_ids(&root, &mut ids, &mut referenced)?;
    Ok(Document {
        root,
        ids,
        referenced,
        files,
    })
}

fn read_file(main: &Path, path: &Path, files: &mut Vec<PathBuf>, depth: usize) -> Result<Node> {
    if depth > 16 {
        bail!(
            "{}: includes nest more than 16 deep (an include cycle?)",
            path.display()
        );
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow!("cannot read scene file {}: {e}", path.display()))?;
    files.push(path.to_path_buf());
    let doc = roxmltree::Document::parse(&text).map_err(|e| {
        anyhow!(
            "{}: line {}, column {}: not well-formed XML: {e}",
            path.display(),
            e.pos().row,
            e.pos().col
        )
    })?;
    let file = Rc::new(path.to_path_buf());
    let mut node = convert(&doc, doc.root_element(), &file);
    expand_includes(&mut node, main, path, files, depth)?;
    Ok(node)
}

fn convert(doc: &roxmltree::Document, n: roxmltree::Node, file: &Rc<PathBuf>) -> Node {
    Node {
        tag: n.tag_name().name().to_string(),
        attrs: n
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect(),
        children: n
            .children()
            .filter(|c| c.is_element())
            .map(|c| convert(doc, c, file))
            .collect(),
        place: Place {
            file: file.clone(),
            line: doc.text_pos_at(n.range().start).row as usize,
        },
    }
}

/// Replaces each `<include filename="...">` by the children of the included
/// file's `<scene>`.
fn expand_includes(
    node: &mut Node,
    main: &Path,
    path: &Path,
    files: &mut Vec<PathBuf>,
    depth: usize,
) -> Result<()> {
    let mut children = Vec::with_capacity(node.children.len());
    for mut c in std::mem::take(&mut node.children) {
        if c.tag == "include" {
            let Some(name) = c.attr("filename") else {
                bail!("{}: <include> needs filename", c.place);
            };
            let target = resolve(main, name, path);
            let inc = read_file(main, &target, files, depth + 1)
                .map_err(|e| anyhow!("{}: {e:#}", c.place))?;
            if inc.tag != "scene" {
                bail!(
                    "{}: the included root is <{}>, not <scene>",
                    inc.place,
                    inc.tag
                );
            }
            children.extend(inc.children);
        } else {
            expand_includes(&mut c, main, path, files, depth)?;
            children.push(c);
        }
    }
    node.children = children;
    Ok(())
}

fn substitute(node: &mut Node, params: &HashMap<String, String>) -> Result<()> {
    for (k, v) in &mut node.attrs {
        if !v.contains('$') {
            continue;
        }
        let mut out = String::new();
        let mut rest = v.as_str();
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let tail = &rest[i + 1..];
            let len = tail
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(tail.len());
            let name = &tail[..len];
            let value = params.get(name).ok_or_else(|| {
                anyhow!(
                    "{}: attribute {k} names the parameter ${name}, which no <default> or -D gives",
                    node.place
                )
            })?;
            out.push_str(value);
            rest = &tail[len..];
        }
        out.push_str(rest);
        *v = out;
    }
    for c in &mut node.children {
        substitute(c, params)?;
    }
    Ok(())
}

fn collect_ids(
    node: &Node,
    ids: &mut HashMap<String, Node>,
    referenced: &mut std::collections::HashSet<String>,
) -> Result<()> {
    for c in &node.children {
        if c.tag == "ref"
            && let Some(id) = c.attr("id")
        {
            referenced.insert(id.to_string());
        }
        if c.tag != "ref"
            && let Some(id) = c.attr("id")
            && let Some(first) = ids.insert(id.to_string(), c.clone())
        {
            bail!(
                "{}: the id \"{id}\" is already used at {}",
                c.place,
                first.place
            );
        }
        collect_ids(c, ids, referenced)?;
    }
    Ok(())
}

/// The property tags that carry a value attribute.
const VALUE_TAGS: [&str; 8] = [
    "float", "integer", "boolean", "string", "rgb", "spectrum", "point", "vector",
];

/// One plugin (`<shape type="obj">`, ...): its typed properties, each read
/// at most once and all of them read by the end ([`Object::finish`]).
pub struct Object<'a> {
    pub node: &'a Node,
    doc: &'a Document,
    read: RefCell<Vec<bool>>,
}

impl<'a> Object<'a> {
    pub fn new(node: &'a Node, doc: &'a Document) -> Self {
        Self {
            node,
            doc,
            read: RefCell::new(vec![false; node.children.len()]),
        }
    }

    /// The document the plugin is part of (its `id`s).
    pub fn doc(&self) -> &'a Document {
        self.doc
    }

    /// The plugin's `type`.
    pub fn kind(&self) -> &str {
        self.node.attr("type").unwrap_or("")
    }

    fn find(&self, tag: &[&str], name: &str) -> Option<(usize, &'a Node)> {
        let hit = self
            .node
            .children
            .iter()
            .enumerate()
            .find(|(_, c)| tag.contains(&c.tag.as_str()) && c.attr("name") == Some(name));
        if let Some((i, _)) = hit {
            self.read.borrow_mut()[i] = true;
        }
        hit
    }

    /// The `value` of property `name` if it has one of the tags `tag`.
    fn value(&self, tag: &[&str], name: &str) -> Option<(&'a str, &'a Node)> {
        self.find(tag, name)
            .map(|(_, n)| (n.attr("value").unwrap_or(""), n))
    }

    pub fn float(&self, name: &str) -> Result<Option<f32>> {
        self.value(&["float", "integer"], name)
            .map(|(v, n)| parse_f32(v).map_err(|e| anyhow!("{}: {name}: {e}", n.place)))
            .transpose()
    }

    pub fn integer(&self, name: &str) -> Result<Option<i64>> {
        self.value(&["integer"], name)
            .map(|(v, n)| {
                v.trim()
                    .parse::<i64>()
                    .map_err(|_| anyhow!("{}: {name}: expected an integer, got \"{v}\"", n.place))
            })
            .transpose()
    }

    pub fn boolean(&self, name: &str) -> Result<Option<bool>> {
        self.value(&["boolean"], name)
            .map(|(v, n)| match v.trim() {
                "true" => Ok(true),
                "false" => Ok(false),
                _ => Err(anyhow!(
                    "{}: {name}: expected true or false, got \"{v}\"",
                    n.place
                )),
            })
            .transpose()
    }

    pub fn string(&self, name: &str) -> Option<&'a str> {
        self.value(&["string"], name).map(|(v, _)| v)
    }

    /// A colour: `<rgb value="r, g, b">` (or one number for all three), or
    /// a uniform `<spectrum value="v">` or `<float>`; a non-uniform spectrum
    /// is an error (rendeq renders RGB).
    pub fn color(&self, name: &str) -> Result<Option<[f32; 3]>> {
        let Some((_, n)) = self.find(&["rgb", "spectrum", "float"], name) else {
            return Ok(None);
        };
        let v = n.attr("value").unwrap_or("");
        let numbers = parse_list(v);
        match (n.tag.as_str(), numbers.as_deref()) {
            (_, Ok([x])) => Ok(Some([*x; 3])),
            ("rgb", Ok([r, g, b])) => Ok(Some([*r, *g, *b])),
            ("spectrum", _) => bail!(
                "{}: {name}: a spectrum of wavelengths is not rendered exactly (rendeq renders RGB): give an <rgb> or a uniform value",
                n.place
            ),
            _ => bail!("{}: {name}: expected 1 or 3 numbers, got \"{v}\"", n.place),
        }
    }

    /// The texture given for property `name`: a nested
    /// `<texture name="...">` or a `<ref name="..." id="...">` to one.
    pub fn texture(&self, name: &str) -> Result<Option<&'a Node>> {
        for (i, c) in self.node.children.iter().enumerate() {
            if c.attr("name") != Some(name) {
                continue;
            }
            let target = match c.tag.as_str() {
                "texture" => c,
                "ref" => {
                    let id = c.attr("id").unwrap_or("");
                    self.doc.ids.get(id).ok_or_else(|| {
                        anyhow!(
                            "{}: <ref id=\"{id}\"> names no object of the scene",
                            c.place
                        )
                    })?
                }
                _ => continue,
            };
            self.read.borrow_mut()[i] = true;
            return Ok(Some(target));
        }
        Ok(None)
    }

    /// A point or vector: `value="x, y, z"` or `x=".." y=".." z=".."`.
    pub fn point(&self, name: &str) -> Result<Option<[f32; 3]>> {
        let Some((_, n)) = self.find(&["point", "vector"], name) else {
            return Ok(None);
        };
        point_of(n).map(Some)
    }

    /// The child `<transform name="...">`, if any.
    pub fn transform(&self, name: &str) -> Option<&'a Node> {
        self.find(&["transform"], name).map(|(_, n)| n)
    }

    /// The nested plugins with tag `tag` (`bsdf`, `emitter`, ...), a `<ref>`
    /// resolved to the object it names.
    pub fn children(&self, tag: &str) -> Result<Vec<&'a Node>> {
        let mut out = Vec::new();
        for (i, c) in self.node.children.iter().enumerate() {
            let target = if c.tag == "ref" {
                let id = c
                    .attr("id")
                    .ok_or_else(|| anyhow!("{}: <ref> needs an id", c.place))?;
                self.doc.ids.get(id).ok_or_else(|| {
                    anyhow!(
                        "{}: <ref id=\"{id}\"> names no object of the scene",
                        c.place
                    )
                })?
            } else {
                c
            };
            if target.tag == tag {
                self.read.borrow_mut()[i] = true;
                out.push(target);
            }
        }
        Ok(out)
    }

    /// Fails on any child that nothing read: a misspelt property, one
    /// rendeq does not implement, or a nested plugin out of place.
    pub fn finish(&self) -> Result<()> {
        for (c, read) in self.node.children.iter().zip(self.read.borrow().iter()) {
            if !read {
                let what = if VALUE_TAGS.contains(&c.tag.as_str()) || c.tag == "transform" {
                    format!("property \"{}\"", c.attr("name").unwrap_or("?"))
                } else {
                    c.label()
                };
                bail!(
                    "{}: {what} of {} is not one rendeq reads (misspelt, or a feature it does not render): it would be ignored, so the scene is refused",
                    c.place,
                    self.node.label()
                );
            }
        }
        Ok(())
    }
}

pub fn parse_f32(v: &str) -> Result<f32> {
    v.trim()
        .parse::<f32>()
        .map_err(|_| anyhow!("expected a number, got \"{v}\""))
}

/// Numbers separated by commas and/or spaces.
pub fn parse_list(v: &str) -> Result<Vec<f32>> {
    v.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(parse_f32)
        .collect()
}

/// `value="x, y, z"`, or the attributes `x`, `y`, `z` (each 0 when absent).
pub fn point_of(n: &Node) -> Result<[f32; 3]> {
    if let Some(v) = n.attr("value") {
        let p = parse_list(v).map_err(|e| anyhow!("{}: {e}", n.place))?;
        return match p.as_slice() {
            [x] => Ok([*x; 3]),
            [x, y, z] => Ok([*x, *y, *z]),
            _ => bail!("{}: expected 3 numbers, got \"{v}\"", n.place),
        };
    }
    let c = |k: &str| n.attr(k).map_or(Ok(0.0), parse_f32);
    Ok([c("x")?, c("y")?, c("z")?])
}
