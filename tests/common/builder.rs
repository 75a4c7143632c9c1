//! Scene files written in Rust, so that a test states what its scene is made
//! of and what differs from a shared one, not every line of the TOML.
//!
//! [`SceneBuilder`] keeps the entries in the order they were added and writes
//! them as the TOML of `src/scene/file.rs`, one `key = value` a line and no
//! blank lines (so a scene's line numbers are those of the entries it lists):
//!
//! ```ignore
//! let text = SceneBuilder::camera([0.0, 0.0, 4.0], [0.0; 3], 35.0, [16, 16])
//!     .render("spp", 64)
//!     .lambert("ball", [0.5; 3])
//!     .sphere([0.0; 3], 1.0, "ball")
//!     .constant_sky([1.0; 3])
//!     .text();
//! ```
//!
//! [`SceneBuilder::set`] adds a key to the entry added last (or replaces it),
//! so `.quad(..).set("name", "floor")` names that quad; [`SceneBuilder::table`]
//! sets a key of a single table wherever it stands, so a variant of a shared
//! scene is `base.clone().render("max_depth", 1)`.

use std::path::{Path, PathBuf};

use rendeq::scene::Scene;

/// A value written as TOML.
pub trait Toml {
    fn toml(&self) -> String;
}

/// TOML written as it is: an inline table (`{ translate = [2, 0, 0] }`) or
/// anything [`Toml`] has no type for.
#[derive(Clone, Copy, Debug)]
pub struct Raw<'a>(pub &'a str);

impl Toml for Raw<'_> {
    fn toml(&self) -> String {
        self.0.to_owned()
    }
}

/// Shortest text that reads back to the same `f32` (`1` for 1.0, as a scene
/// writes it), in exponent form where the digits would overflow a TOML
/// integer.
impl Toml for f32 {
    fn toml(&self) -> String {
        if self.is_nan() {
            "nan".into()
        } else if self.is_infinite() {
            (if *self > 0.0 { "inf" } else { "-inf" }).into()
        } else if self.abs() >= 1e15 {
            format!("{self:e}")
        } else {
            format!("{self}")
        }
    }
}

macro_rules! toml_display {
    ($($t:ty),*) => {$(
        impl Toml for $t {
            fn toml(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
toml_display!(i32, i64, u32, u64, usize, bool);

impl Toml for str {
    fn toml(&self) -> String {
        format!("{self:?}")
    }
}

impl Toml for String {
    fn toml(&self) -> String {
        self.as_str().toml()
    }
}

impl<T: Toml + ?Sized> Toml for &T {
    fn toml(&self) -> String {
        (**self).toml()
    }
}

impl<T: Toml> Toml for [T] {
    fn toml(&self) -> String {
        let items: Vec<String> = self.iter().map(Toml::toml).collect();
        format!("[{}]", items.join(", "))
    }
}

impl<T: Toml, const N: usize> Toml for [T; N] {
    fn toml(&self) -> String {
        self[..].toml()
    }
}

impl<T: Toml> Toml for Vec<T> {
    fn toml(&self) -> String {
        self[..].toml()
    }
}

/// One `[table]` or `[[array]]` entry with its keys in order.
#[derive(Clone, Debug)]
struct Entry {
    header: String,
    keys: Vec<(String, String)>,
}

/// A scene file under construction; see the module documentation.
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    entries: Vec<Entry>,
}

impl SceneBuilder {
    /// A scene of a `[camera]` at `position` looking at `look_at`, with the
    /// horizontal field of view `fov` (degrees) and `[width, height]`.
    pub fn camera(position: [f32; 3], look_at: [f32; 3], fov: f32, resolution: [u32; 2]) -> Self {
        Self {
            entries: Vec::new(),
        }
        .table("camera", "position", position)
        .table("camera", "look_at", look_at)
        .table("camera", "fov", fov)
        .table("camera", "resolution", resolution)
    }

    /// Sets `key` of the entry added last (in its place if it has it).
    pub fn set(mut self, key: &str, value: impl Toml) -> Self {
        let entry = self.entries.last_mut().expect("an entry to set a key of");
        set_key(entry, key, value.toml());
        self
    }

    /// Sets `key` of the single table `[name]` (`camera`, `render`, `raster`,
    /// `environment`), which is added at the end where the scene has none.
    pub fn table(mut self, name: &str, key: &str, value: impl Toml) -> Self {
        let header = format!("[{name}]");
        let i = match self.entries.iter().position(|e| e.header == header) {
            Some(i) => i,
            None => {
                self.entries.push(Entry {
                    header,
                    keys: Vec::new(),
                });
                self.entries.len() - 1
            }
        };
        set_key(&mut self.entries[i], key, value.toml());
        self
    }

    /// Sets `key` of `[render]`.
    pub fn render(self, key: &str, value: impl Toml) -> Self {
        self.table("render", key, value)
    }

    /// Sets `key` of `[raster]`.
    pub fn raster(self, key: &str, value: impl Toml) -> Self {
        self.table("raster", key, value)
    }

    /// `[render]` with `spp` and `max_depth`.
    pub fn spp_depth(self, spp: u32, max_depth: i32) -> Self {
        self.render("spp", spp).render("max_depth", max_depth)
    }

    /// Adds an `[[name]]` entry whose first key is `type = ty`.
    pub fn entry(mut self, name: &str, ty: &str) -> Self {
        self.entries.push(Entry {
            header: format!("[[{name}]]"),
            keys: vec![("type".into(), ty.toml())],
        });
        self
    }

    /// Adds an `[[name]]` entry with no keys yet.
    pub fn untyped(mut self, name: &str) -> Self {
        self.entries.push(Entry {
            header: format!("[[{name}]]"),
            keys: Vec::new(),
        });
        self
    }

    /// Sets each `key = value` line of `lines` on the entry added last, the
    /// values as they are written: for a test whose subject is a material's
    /// TOML, such as a list of map fields.
    pub fn lines(mut self, lines: &str) -> Self {
        for line in lines.lines().map(str::trim).filter(|l| !l.is_empty()) {
            let (key, value) = line
                .split_once(" = ")
                .unwrap_or_else(|| panic!("not a `key = value` line: {line}"));
            self = self.set(key, Raw(value));
        }
        self
    }

    /// A `[[material]]` of type `ty` named `name`.
    pub fn material(mut self, ty: &str, name: &str) -> Self {
        self.entries.push(Entry {
            header: "[[material]]".into(),
            keys: vec![("name".into(), name.toml()), ("type".into(), ty.toml())],
        });
        self
    }

    /// A Lambert `[[material]]`.
    pub fn lambert(self, name: &str, albedo: [f32; 3]) -> Self {
        self.material("lambert", name).set("albedo", albedo)
    }

    /// A black Lambert `[[material]]` that emits `emission`: a lamp.
    pub fn emitter(self, name: &str, emission: [f32; 3]) -> Self {
        self.lambert(name, [0.0; 3]).set("emission", emission)
    }

    /// A Phong-family `[[material]]` (`phong`, `blinn_phong`, ... as `ty`)
    /// with grey `kd`, `ks` and the exponent `shininess`.
    pub fn phong(self, ty: &str, name: &str, kd: f32, ks: f32, shininess: f32) -> Self {
        self.material(ty, name)
            .set("kd", [kd; 3])
            .set("ks", [ks; 3])
            .set("shininess", shininess)
    }

    /// A `[[shape]]` of type `ty`.
    pub fn shape(self, ty: &str) -> Self {
        self.entry("shape", ty)
    }

    /// A quad `[[shape]]`: the parallelogram `corner + s edge_u + t edge_v`.
    pub fn quad(
        self,
        corner: [f32; 3],
        edge_u: [f32; 3],
        edge_v: [f32; 3],
        material: &str,
    ) -> Self {
        self.shape("quad")
            .set("corner", corner)
            .set("edge_u", edge_u)
            .set("edge_v", edge_v)
            .set("material", material)
    }

    /// A sphere `[[shape]]`.
    pub fn sphere(self, center: [f32; 3], radius: f32, material: &str) -> Self {
        self.shape("sphere")
            .set("center", center)
            .set("radius", radius)
            .set("material", material)
    }

    /// An OBJ `[[shape]]` (`material` may be omitted with `None` to use the
    /// file's MTL).
    pub fn obj(self, file: &str, material: Option<&str>) -> Self {
        let b = self.shape("obj").set("file", file);
        match material {
            Some(m) => b.set("material", m),
            None => b,
        }
    }

    /// A `[[light]]` of type `ty` (`point`, `spot`, `directional`).
    pub fn light(self, ty: &str) -> Self {
        self.entry("light", ty)
    }

    /// A point `[[light]]` at `position` (colour and intensity default).
    pub fn point_light(self, position: [f32; 3]) -> Self {
        self.light("point").set("position", position)
    }

    /// The `[environment]` of type `ty`, replacing any the scene has.
    pub fn environment(mut self, ty: &str) -> Self {
        self.entries.retain(|e| e.header != "[environment]");
        self.table("environment", "type", ty)
    }

    /// A constant `[environment]` of `radiance`.
    pub fn constant_sky(self, radiance: [f32; 3]) -> Self {
        self.environment("constant").set("radiance", radiance)
    }

    /// A lat-long `[environment]` read from `file`.
    pub fn latlong_sky(self, file: &str) -> Self {
        self.environment("latlong").set("file", file)
    }

    /// The scene file's text.
    pub fn text(&self) -> String {
        let mut out = String::new();
        for e in &self.entries {
            out += &e.header;
            out.push('\n');
            for (k, v) in &e.keys {
                out += &format!("{k} = {v}\n");
            }
        }
        out
    }

    /// Writes the scene to `dir/name` and returns its path.
    pub fn write(&self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, self.text()).unwrap();
        path
    }

    /// Parses the scene, relative files resolved against `base`
    /// ([`super::scenes::scene`]: [`super::reseed`]ed).
    pub fn scene(&self, base: &Path) -> Scene {
        super::scenes::scene(&self.text(), base)
    }
}

fn set_key(entry: &mut Entry, key: &str, value: String) {
    match entry.keys.iter_mut().find(|(k, _)| k == key) {
        Some((_, v)) => *v = value,
        None => entry.keys.push((key.to_owned(), value)),
    }
}

/// The scene of several CLI tests: a white Lambert quad (default albedo)
/// filling the view of a camera at z = 3, 8 x 8 pixels, and no light.
pub fn white_quad() -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, 3.0], [0.0; 3], 40.0, [8, 8])
        .material("lambert", "white")
        .quad([-1.0, -1.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], "white")
}
