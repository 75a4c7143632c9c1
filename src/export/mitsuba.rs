//! `rendeq export mitsuba`: a rendeq scene as a Mitsuba 3 scene (XML 3.0.0),
//! so a second renderer can check the same image (the workflow is in
//! `docs/guide/validation.md`). Conventions, matched one by one:
//!
//! - camera: `perspective` with `fov_axis` x, `lookat` from the same
//!   position, target and up; film `hdrfilm` with the scene's filter (`box`,
//!   `tent` with its `radius`, `gaussian` with its `stddev`: Mitsuba splats
//!   each sample with the filter's weights, rendeq draws its position from
//!   the filter, and both converge to the same filtered image), RGB float32;
//! - integrator: `path` with the same `max_depth` (both count path vertices,
//!   -1 unlimited) and `rr_depth`; sampler `independent` with the scene's spp
//!   and seed, as `$spp` and `$seed` defaults (`mitsuba -Dseed=3 scene.xml`;
//!   `$width` and `$height` too, and Mitsuba keeps the horizontal field of
//!   view when they change, as `rendeq render --resolution` does);
//! - shapes: `obj` by file (face normals unless the OBJ has `vn`, as rendeq
//!   shades), `sphere`, and each quad as a `rectangle` ([-1, 1]^2 in z = 0,
//!   normal +z) moved onto corner + s edge_u + t edge_v by its `to_world`;
//!   object transforms as matrices;
//! - materials: Lambert as `twosided` `diffuse` (rendeq's scattering
//!   surfaces are two-sided, Mitsuba's `diffuse` is not); an emitting
//!   material adds a one-sided `area` emitter (as rendeq's one-sided emitters,
//!   on the side of the geometric normal);
//! - environment: `constant`, or an `envmap` of the lat-long map resampled
//!   into Mitsuba's addressing: Mitsuba's columns are texel-centred like
//!   rendeq's, but its rows sit on the poles (row r at theta = pi r / (H - 1))
//!   where rendeq's are texel-centred, so the map is written with 2H + 1 rows
//!   on which both bilinear interpolations agree exactly
//!   (`latlong_for_mitsuba`); `scale` and `rotate_y` stay parameters
//!   (`scale`, a `to_world` rotation about +Y, right-handed in both). A
//!   cubemap is resampled from the lookup at 8W x (4W + 1), which is close
//!   but not exact.
//!
//! What Mitsuba 3 has no counterpart for is an error that names it: the Phong
//! family, two-sided emitters, diffuse textures, OBJs without a `material`
//! (their MTL materials), punctual lights.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::{Affine3A, Vec2, Vec3, Vec3A};

use crate::bsdf::Bsdf;
use crate::filter::Filter;
use crate::image_io::{rgb_channels, write_exr};
use crate::light::environment::{EnvMap, latlong_direction};
use crate::provenance::Provenance;
use crate::scene::file::{EnvironmentDesc, SceneFile, ShapeDesc};
use crate::scene::{load_scene, transform};
use crate::texture::{Texture, Wrap};

/// The files of an export: the XML and, for a lat-long sky, its map.
pub struct Export {
    pub xml: String,
    /// The environment map to write beside the XML: (file name, width, height, RGB).
    pub envmap: Option<(String, u32, u32, Vec<[f32; 3]>)>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn v3(v: impl Into<Vec3>) -> String {
    let v = v.into();
    format!("{}, {}, {}", v.x, v.y, v.z)
}

/// A row-major 4x4 matrix as Mitsuba's `<matrix value="..."/>`.
fn matrix(m: &Affine3A) -> String {
    let m = glam::Mat4::from(*m).transpose().to_cols_array();
    m.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The `to_world` of Mitsuba's `rectangle` ([-1, 1]^2 at z = 0, normal +z)
/// that lands on the parallelogram corner + s u + t v, s, t in [0, 1], with
/// its normal on the side of u x v.
pub fn rectangle_to_world(corner: Vec3, u: Vec3, v: Vec3) -> Affine3A {
    let n = u.cross(v).normalize();
    Affine3A::from_cols(
        (u * 0.5).into(),
        (v * 0.5).into(),
        n.into(),
        (corner + 0.5 * (u + v)).into(),
    )
}

/// Mitsuba's lat-long texel (i, r) of a `w` x `h` map: column centres as
/// rendeq's, rows on the poles.
pub(crate) fn mitsuba_texel_direction(i: u32, r: u32, w: u32, h: u32) -> Vec3A {
    latlong_direction(Vec2::new(
        (i as f32 + 0.5) / w as f32,
        r as f32 / (h - 1) as f32,
    ))
}

/// Builds the export of the scene file `path`; `envmap_name` is the file the
/// XML names for a lat-long sky (written beside it by [`write()`]).
pub fn export(path: &Path, envmap_name: &str) -> Result<Export> {
    if crate::scene::is_mitsuba_xml(path) {
        bail!(
            "{}: is a Mitsuba XML scene already (export mitsuba reads rendeq's TOML scenes)",
            path.display()
        );
    }
    let scene = load_scene(path)?;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file: SceneFile =
        crate::scene::read_file(&text).with_context(|| format!("{}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let what = |s: String| format!("{}: {s}", path.display());
    if !scene.punctual_lights.is_empty() {
        bail!(what("[[light]] punctual lights are not exported (Mitsuba's point and spot lights follow other conventions)".into()));
    }
    let mut x = String::new();
    let r = &scene.render;
    let cam = &scene.camera;
    let c = &file.camera;
    writeln!(x, "<?xml version=\"1.0\" encoding=\"utf-8\"?>")?;
    writeln!(
        x,
        "<!-- exported by rendeq from {} (rendeq export mitsuba) -->",
        esc(&path.display().to_string())
    )?;
    writeln!(x, "<scene version=\"3.0.0\">")?;
    writeln!(x, "    <default name=\"spp\" value=\"{}\"/>", r.spp)?;
    writeln!(x, "    <default name=\"seed\" value=\"{}\"/>", r.seed)?;
    writeln!(x, "    <default name=\"width\" value=\"{}\"/>", cam.width)?;
    writeln!(x, "    <default name=\"height\" value=\"{}\"/>", cam.height)?;
    writeln!(x, "    <integrator type=\"path\">")?;
    writeln!(
        x,
        "        <integer name=\"max_depth\" value=\"{}\"/>",
        r.max_depth
    )?;
    writeln!(
        x,
        "        <integer name=\"rr_depth\" value=\"{}\"/>",
        r.rr_depth
    )?;
    writeln!(x, "    </integrator>")?;
    writeln!(x, "    <sensor type=\"perspective\">")?;
    writeln!(x, "        <float name=\"fov\" value=\"{}\"/>", cam.fov_x)?;
    writeln!(x, "        <string name=\"fov_axis\" value=\"x\"/>")?;
    writeln!(x, "        <transform name=\"to_world\">")?;
    writeln!(
        x,
        "            <lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>",
        v3(c.position),
        v3(c.look_at),
        v3(c.up)
    )?;
    writeln!(x, "        </transform>")?;
    writeln!(x, "        <sampler type=\"independent\">")?;
    writeln!(
        x,
        "            <integer name=\"sample_count\" value=\"$spp\"/>"
    )?;
    writeln!(x, "            <integer name=\"seed\" value=\"$seed\"/>")?;
    writeln!(x, "        </sampler>")?;
    writeln!(x, "        <film type=\"hdrfilm\">")?;
    writeln!(x, "            <integer name=\"width\" value=\"$width\"/>")?;
    writeln!(
        x,
        "            <integer name=\"height\" value=\"$height\"/>"
    )?;
    writeln!(
        x,
        "            <string name=\"pixel_format\" value=\"rgb\"/>"
    )?;
    writeln!(
        x,
        "            <string name=\"component_format\" value=\"float32\"/>"
    )?;
    if r.filter != Filter::Box {
        // rendeq's border pixels take samples beyond the frame, as the
        // filter asks; without this Mitsuba renormalizes them over the
        // samples inside it, another expectation there
        writeln!(
            x,
            "            <boolean name=\"sample_border\" value=\"true\"/>"
        )?;
    }
    match r.filter {
        Filter::Box => writeln!(x, "            <rfilter type=\"box\"/>")?,
        Filter::Tent { radius } => writeln!(
            x,
            "            <rfilter type=\"tent\"><float name=\"radius\" value=\"{radius}\"/></rfilter>"
        )?,
        Filter::Gaussian { stddev } => writeln!(
            x,
            "            <rfilter type=\"gaussian\"><float name=\"stddev\" value=\"{stddev}\"/></rfilter>"
        )?,
    }
    writeln!(x, "        </film>")?;
    writeln!(x, "    </sensor>")?;

    // materials: every one a shape uses, as a twosided diffuse (plus its emitter)
    for m in &scene.materials {
        let Bsdf::Lambert(l) = m.bsdf else {
            bail!(what(format!(
                "material \"{}\" ({}) has no Mitsuba 3 counterpart: only lambert materials are exported",
                m.name,
                match m.bsdf {
                    Bsdf::Phong(p) => p.model.type_name(),
                    Bsdf::Lambert(_) => "lambert",
                }
            )));
        };
        if m.diffuse_texture.is_some() {
            bail!(what(format!(
                "material \"{}\": diffuse textures are not exported",
                m.name
            )));
        }
        if m.is_emissive() && m.two_sided {
            bail!(what(format!(
                "material \"{}\": Mitsuba 3's area emitters are one-sided; a two-sided emitter is not exported",
                m.name
            )));
        }
        writeln!(x, "    <bsdf type=\"twosided\" id=\"{}\">", esc(&m.name))?;
        writeln!(
            x,
            "        <bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"{}\"/></bsdf>",
            v3(l.albedo)
        )?;
        writeln!(x, "    </bsdf>")?;
    }
    let material = |name: &str| -> Result<&crate::material::Material> {
        scene
            .materials
            .iter()
            .find(|m| m.name == name)
            .context("material checked by the loader")
    };
    let shape_tail = |x: &mut String, name: &str| -> Result<()> {
        let m = material(name)?;
        writeln!(x, "        <ref id=\"{}\"/>", esc(name))?;
        if m.is_emissive() {
            writeln!(
                x,
                "        <emitter type=\"area\"><rgb name=\"radiance\" value=\"{}\"/></emitter>",
                v3(m.emission)
            )?;
        }
        writeln!(x, "    </shape>")?;
        Ok(())
    };
    for (i, s) in file.shapes.iter().enumerate() {
        let label = format!("shape #{}", i + 1);
        match s {
            ShapeDesc::Obj {
                file: f,
                material: m,
                transform: t,
                smooth_normals,
                ..
            } => {
                let Some(m) = m else {
                    bail!(what(format!(
                        "{label} (obj \"{f}\"): give it a `material` (its MTL materials are not exported)"
                    )));
                };
                let obj: PathBuf = base.join(f);
                let abs = obj
                    .canonicalize()
                    .with_context(|| format!("{label}: {}", obj.display()))?;
                let has_normals = std::fs::read_to_string(&abs)?
                    .lines()
                    .any(|l| l.trim_start().starts_with("vn "));
                // Mitsuba shades with the file's normals, else (face_normals
                // false) with the angle-weighted ones rendeq's smooth_normals
                // computes; it cannot replace a file's normals
                if *smooth_normals && has_normals {
                    bail!(what(format!(
                        "{label} (obj \"{f}\"): smooth_normals on an OBJ with its own `vn` is not translated (Mitsuba 3 would shade with the file's normals)"
                    )));
                }
                writeln!(x, "    <shape type=\"obj\">")?;
                writeln!(
                    x,
                    "        <string name=\"filename\" value=\"{}\"/>",
                    esc(&abs.display().to_string())
                )?;
                writeln!(
                    x,
                    "        <boolean name=\"face_normals\" value=\"{}\"/>",
                    !(has_normals || *smooth_normals)
                )?;
                let t = transform(t).with_context(|| label.clone())?;
                if t != Affine3A::IDENTITY {
                    writeln!(
                        x,
                        "        <transform name=\"to_world\"><matrix value=\"{}\"/></transform>",
                        matrix(&t)
                    )?;
                }
                shape_tail(&mut x, m)?;
            }
            ShapeDesc::Sphere {
                center,
                radius,
                material: m,
                ..
            } => {
                writeln!(x, "    <shape type=\"sphere\">")?;
                writeln!(
                    x,
                    "        <point name=\"center\" value=\"{}\"/>",
                    v3(*center)
                )?;
                writeln!(x, "        <float name=\"radius\" value=\"{radius}\"/>")?;
                shape_tail(&mut x, m)?;
            }
            ShapeDesc::Quad {
                corner,
                edge_u,
                edge_v,
                material: m,
                transform: t,
                ..
            } => {
                let rect = rectangle_to_world((*corner).into(), (*edge_u).into(), (*edge_v).into());
                let t = transform(t).with_context(|| label.clone())? * rect;
                writeln!(x, "    <shape type=\"rectangle\">")?;
                writeln!(
                    x,
                    "        <transform name=\"to_world\"><matrix value=\"{}\"/></transform>",
                    matrix(&t)
                )?;
                shape_tail(&mut x, m)?;
            }
        }
    }

    let mut envmap = None;
    if let (Some(env), Some(desc)) = (&scene.environment, &file.environment) {
        let (scale, rotate_y) = match desc {
            EnvironmentDesc::Constant {
                scale, rotate_y, ..
            }
            | EnvironmentDesc::Latlong {
                scale, rotate_y, ..
            }
            | EnvironmentDesc::Cubemap {
                scale, rotate_y, ..
            } => (*scale, *rotate_y),
        };
        let map = match env.map() {
            EnvMap::Constant(_) => {
                // lookup includes the scale (and a rotation changes nothing)
                let l = env.lookup(Vec3A::Y);
                writeln!(
                    x,
                    "    <emitter type=\"constant\"><rgb name=\"radiance\" value=\"{}\"/></emitter>",
                    v3(l)
                )?;
                None
            }
            // exact: rotation and scale stay parameters
            EnvMap::LatLong(t) => Some((latlong_for_mitsuba(t), scale, rotate_y)),
            // resampled from the lookup, rotation and scale baked in
            EnvMap::Cubemap(f) => {
                Some((resample(env, 8 * f[0].width, 4 * f[0].width + 1), 1.0, 0.0))
            }
        };
        if let Some(((w, h, p), scale, rotate_y)) = map {
            writeln!(x, "    <emitter type=\"envmap\">")?;
            writeln!(
                x,
                "        <string name=\"filename\" value=\"{}\"/>",
                esc(envmap_name)
            )?;
            writeln!(x, "        <float name=\"scale\" value=\"{scale}\"/>")?;
            writeln!(
                x,
                "        <transform name=\"to_world\"><rotate y=\"1\" angle=\"{rotate_y}\"/></transform>"
            )?;
            writeln!(x, "    </emitter>")?;
            envmap = Some((envmap_name.to_string(), w, h, p));
        }
    }
    writeln!(x, "</scene>")?;
    Ok(Export { xml: x, envmap })
}

/// A rendeq lat-long map in Mitsuba's addressing, exactly: W columns (the
/// same texel-centred columns) and 2H + 1 rows at theta = pi r / 2H. Every
/// row of texel centres of rendeq's map (r odd) and every texel edge (r
/// even, the poles included) is a row of Mitsuba's, so between two of its
/// rows rendeq's bilinear lookup is linear, and Mitsuba's bilinear
/// interpolation of these values gives the same function.
pub(crate) fn latlong_for_mitsuba(t: &Texture) -> (u32, u32, Vec<[f32; 3]>) {
    let (w, h) = (t.width, 2 * t.height + 1);
    let mut p = Vec::with_capacity((w * h) as usize);
    for r in 0..h {
        // texel coordinates of rendeq's map: column centres, v = r / 2H
        let y = r as f32 * t.height as f32 / (h - 1) as f32;
        for i in 0..w {
            p.push(
                t.bilinear(i as f32 + 0.5, y, Wrap::Repeat, Wrap::Clamp)
                    .to_array(),
            );
        }
    }
    (w, h, p)
}

/// rendeq's sky (rotation and scale included) at the directions of
/// Mitsuba's `w` x `h` lat-long texels (for a cubemap, which Mitsuba lacks).
fn resample(
    env: &crate::light::environment::Environment,
    w: u32,
    h: u32,
) -> (u32, u32, Vec<[f32; 3]>) {
    let h = h.max(2);
    let mut p = Vec::with_capacity((w * h) as usize);
    for r in 0..h {
        for i in 0..w {
            p.push(env.lookup(mitsuba_texel_direction(i, r, w, h)).to_array());
        }
    }
    (w, h, p)
}

/// Exports `scene_path` to `xml_path` (and the environment map beside it).
pub fn write(scene_path: &Path, xml_path: &Path) -> Result<()> {
    let stem = xml_path
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().to_string());
    let envmap_name = format!("{stem}_envmap.exr");
    let e = export(scene_path, &envmap_name)?;
    if let Some((name, w, h, p)) = &e.envmap {
        let dir = xml_path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        write_exr(
            &dir.join(name),
            *w,
            *h,
            rgb_channels("", p, ["R", "G", "B"]).to_vec(),
            &Provenance::build()
                .with("exported_from", scene_path.display())
                .with_command()
                .entries,
        )?;
    }
    crate::image_io::write_atomically(xml_path, |t| Ok(std::fs::write(t, &e.xml)?))
}
