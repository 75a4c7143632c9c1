//! PLY meshes (Turk's Stanford polygon format, as Mitsuba 3 reads them):
//! ASCII and binary of either byte order, a `vertex` element with `x y z`,
//! optionally `nx ny nz` and texture coordinates (`u v`, `s t`,
//! `texture_u texture_v` or `texture_s texture_t`), and a `face` element
//! whose list `vertex_indices` (or `vertex_index`) holds polygons, split into
//! triangle fans. Other elements and properties are read and skipped. The
//! result has the shape of a tobj model, so that an OBJ `[[shape]]` with a
//! `.ply` file goes through the same checks and mesh building.

use std::path::Path;

use anyhow::{Result, anyhow, bail, ensure};

#[derive(Clone, Copy, PartialEq, Debug)]
enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug)]
enum Property {
    Scalar(Scalar, String),
    List(Scalar, Scalar, String),
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Reads values one after another from the body.
struct Body<'a> {
    format: Format,
    bytes: &'a [u8],
    at: usize,
    tokens: std::str::SplitAsciiWhitespace<'a>,
}

impl Body<'_> {
    fn value(&mut self, t: Scalar) -> Result<f64> {
        if self.format == Format::Ascii {
            let tok = self
                .tokens
                .next()
                .ok_or_else(|| anyhow!("the data ends early"))?;
            return tok
                .parse::<f64>()
                .map_err(|_| anyhow!("\"{tok}\" is not a number"));
        }
        let n = t.size();
        let b = self
            .bytes
            .get(self.at..self.at + n)
            .ok_or_else(|| anyhow!("the data ends early"))?;
        self.at += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.format == Format::Big {
            a[..n].reverse();
        }
        Ok(match t {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

/// Whether the PLY file at `path` has vertex normals (its header alone).
pub(super) fn has_normals(path: &Path) -> Result<bool> {
    let bytes = std::fs::read(path).map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
    let (_, elements, _) = header(&bytes).map_err(|e| anyhow!("PLY {}: {e}", path.display()))?;
    Ok(elements.iter().any(|e| {
        e.name == "vertex"
            && e.properties
                .iter()
                .any(|p| matches!(p, Property::Scalar(_, n) if n == "nx"))
    }))
}

fn header(bytes: &[u8]) -> Result<(Format, Vec<Element>, usize)> {
    let end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| anyhow!("no end_header line: not a PLY file"))?;
    let body = end
        + 10
        + bytes[end + 10..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| anyhow!("its header is not text"))?;
    let mut lines = text.lines();
    ensure!(
        lines.next().map(str::trim) == Some("ply"),
        "it does not start with \"ply\""
    );
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (i, line) in lines.enumerate() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let bad = || anyhow!("header line {}: \"{line}\"", i + 2);
        match w.as_slice() {
            ["format", f, _] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    _ => return Err(bad()),
                })
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count.parse().map_err(|_| bad())?,
                properties: Vec::new(),
            }),
            ["property", "list", c, t, name] => elements
                .last_mut()
                .ok_or_else(bad)?
                .properties
                .push(Property::List(
                    Scalar::parse(c).ok_or_else(bad)?,
                    Scalar::parse(t).ok_or_else(bad)?,
                    name.to_string(),
                )),
            ["property", t, name] => {
                elements
                    .last_mut()
                    .ok_or_else(bad)?
                    .properties
                    .push(Property::Scalar(
                        Scalar::parse(t).ok_or_else(bad)?,
                        name.to_string(),
                    ))
            }
            _ => return Err(bad()),
        }
    }
    let format = format.ok_or_else(|| anyhow!("its header has no format line"))?;
    Ok((format, elements, body))
}

/// Reads the PLY file at `path` as one tobj model named after the file.
pub(super) fn load_ply(path: &Path) -> Result<Vec<tobj::Model>> {
    let what = |e: anyhow::Error| anyhow!("cannot load PLY {}: {e:#}", path.display());
    let bytes = std::fs::read(path).map_err(|e| what(e.into()))?;
    let (format, elements, start) = header(&bytes).map_err(what)?;
    let text = if format == Format::Ascii {
        std::str::from_utf8(&bytes[start..]).map_err(|_| what(anyhow!("its data is not text")))?
    } else {
        ""
    };
    let mut body = Body {
        format,
        bytes: &bytes[start..],
        at: 0,
        tokens: text.split_ascii_whitespace(),
    };
    let mut mesh = tobj::Mesh::default();
    let mut vertices = 0usize;
    for e in &elements {
        for record in 0..e.count {
            for p in &e.properties {
                match p {
                    Property::Scalar(t, name) => {
                        let v = body
                            .value(*t)
                            .map_err(|err| what(anyhow!("{} {record}: {name}: {err}", e.name)))?;
                        if e.name == "vertex" {
                            match name.as_str() {
                                "x" | "y" | "z" => mesh.positions.push(v as f32),
                                "nx" | "ny" | "nz" => mesh.normals.push(v as f32),
                                "u" | "v" | "s" | "t" | "texture_u" | "texture_v" | "texture_s"
                                | "texture_t" => mesh.texcoords.push(v as f32),
                                _ => {}
                            }
                        }
                    }
                    Property::List(c, t, name) => {
                        let n = body.value(*c).map_err(what)? as usize;
                        let mut poly = Vec::with_capacity(n);
                        for _ in 0..n {
                            poly.push(body.value(*t).map_err(what)?);
                        }
                        let is_face = e.name == "face"
                            && (name == "vertex_indices" || name == "vertex_index");
                        if is_face {
                            ensure!(n >= 3, "{}: face {record} has {n} vertices", path.display());
                            // a fan: (0, i, i + 1)
                            for i in 1..n - 1 {
                                for k in [0, i, i + 1] {
                                    mesh.indices.push(poly[k] as u32);
                                }
                            }
                        }
                    }
                }
            }
            if e.name == "vertex" {
                vertices += 1;
            }
        }
    }
    let n = vertices;
    if mesh.positions.len() != 3 * n {
        bail!("{}: its vertices lack x, y or z", path.display());
    }
    if !mesh.normals.is_empty() && mesh.normals.len() != 3 * n {
        bail!("{}: its vertices have some of nx, ny, nz", path.display());
    }
    if !mesh.texcoords.is_empty() && mesh.texcoords.len() != 2 * n {
        bail!(
            "{}: its vertices have one texture coordinate of two",
            path.display()
        );
    }
    if let Some(i) = mesh.indices.iter().find(|&&i| i as usize >= n) {
        bail!(
            "{}: a face names vertex {i}, of {n} vertices",
            path.display()
        );
    }
    let name = path
        .file_stem()
        .map_or("ply".into(), |s| s.to_string_lossy().to_string());
    Ok(vec![tobj::Model::new(mesh, name)])
}
