//! Reading and checking a scene file. Every error names the scene file, the
//! line and the offending entry (`shape #3 (obj "floor.obj")`,
//! `material #1 "white"`, labelled by [`super::document`]), and, for TOML
//! syntax or type errors, the column.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail, ensure};
use glam::{Affine3A, Mat4, Quat, Vec2, Vec3, Vec3A};

use super::document::{self, Entries};
use super::file::{
    EnvironmentDesc, MaterialDesc, PhongDesc, Scale, SceneFile, ShapeDesc, TransformDesc,
};
use super::lights::{punctual_light, raster_settings};
use super::{
    Mesh, RasterInputs, RasterMaterialInputs, RenderSettings, Scene, SphereDesc,
    angle_weighted_normals,
};
use crate::bsdf::Bsdf;
use crate::bsdf::albedo::{max_directional_albedo, max_glossy_albedo};
use crate::bsdf::{PhongBrdf, PhongModel};
use crate::camera::Camera;
use crate::image_io::not_found_hint;
use crate::light::environment::{EnvMap, Environment};
use crate::material::Material;
use crate::normal_map::NormalMap;
use crate::texture::{Encoding, Texture};

/// Reads and validates the scene at `path`.
pub fn load_scene(path: impl AsRef<Path>) -> Result<Scene> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scene file {}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut scene = parse_scene(&text, path, &base)?;
    scene.files.insert(0, path.to_path_buf());
    Ok(scene)
}

/// Parses scene text; `source` is only used in messages, `base` resolves relative files.
pub fn parse_scene(text: &str, source: &Path, base: &Path) -> Result<Scene> {
    let (file, entries) =
        document::read(text).map_err(|e| anyhow!("{}: {e:#}", source.display()))?;
    build(file, &entries, source, base).map_err(|e| anyhow!("{}: {:#}", source.display(), e))
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn finite3(a: [f32; 3], what: &str) -> Result<Vec3> {
    ensure!(
        a.iter().all(|x| x.is_finite()),
        "{what} must be finite, got {a:?}"
    );
    Ok(v3(a))
}

fn nonneg_rgb(a: [f32; 3], what: &str) -> Result<Vec3A> {
    ensure!(
        a.iter().all(|x| x.is_finite() && *x >= 0.0),
        "{what} must be finite and >= 0, got {a:?}"
    );
    Ok(Vec3A::from_array(a))
}

/// Fails if two entries of `labels` (of one section) have the same `name`.
fn unique_names<'a>(
    names: impl Iterator<Item = Option<&'a str>>,
    labels: &[document::Entry],
) -> Result<()> {
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (i, name) in names.enumerate() {
        if let Some(name) = name
            && let Some(first) = seen.insert(name, i)
        {
            bail!(
                "{}: the name \"{name}\" is already used by {}",
                labels[i],
                labels[first].label
            );
        }
    }
    Ok(())
}

fn build(file: SceneFile, entries: &Entries, source: &Path, base: &Path) -> Result<Scene> {
    let c = &file.camera;
    let camera = Camera::look_at(
        finite3(c.position, "camera.position")?,
        finite3(c.look_at, "camera.look_at")?,
        finite3(c.up, "camera.up")?,
        c.fov,
        c.resolution[0],
        c.resolution[1],
    )
    .map_err(|e| anyhow!("[camera]: {e}"))?;

    let r = &file.render;
    ensure!(r.spp > 0, "[render] spp must be >= 1, got {}", r.spp);
    ensure!(
        r.max_depth >= -1,
        "[render] max_depth must be -1 (unlimited) or >= 0 (0 renders nothing), got {}",
        r.max_depth
    );
    ensure!(
        r.rr_depth >= 1,
        "[render] rr_depth must be >= 1 (the path vertex from which Russian roulette may end a path), got {}",
        r.rr_depth
    );
    let render = RenderSettings {
        spp: r.spp,
        max_depth: r.max_depth,
        rr_depth: r.rr_depth,
        seed: r.seed,
        sampler: r.sampler,
        ..RenderSettings::default()
    };

    let mut textures = TextureCache::default();
    let mut objs = ObjCache::default();
    let mut materials = Vec::new();
    let mut raster_materials = Vec::new();
    let mut by_name = HashMap::new();
    unique_names(
        file.materials.iter().map(|d| Some(d.name())),
        &entries.materials,
    )?;
    unique_names(file.lights.iter().map(|d| d.name()), &entries.lights)?;
    unique_names(file.shapes.iter().map(|d| d.name()), &entries.shapes)?;
    for (desc, entry) in file.materials.iter().zip(&entries.materials) {
        let (m, r) = material(desc, base, &mut textures).with_context(|| entry.to_string())?;
        by_name.insert(desc.name().to_string(), materials.len() as u32);
        materials.push(m);
        raster_materials.push(r);
    }

    let (lights, light_ambient): (Vec<_>, Vec<_>) = file
        .lights
        .iter()
        .zip(&entries.lights)
        .map(|(d, entry)| punctual_light(d).with_context(|| entry.to_string()))
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .unzip();
    let raster = RasterInputs {
        settings: raster_settings(&file.raster)?,
        materials: raster_materials,
        light_ambient,
    };

    let mut env_files = Vec::new();
    let environment = file
        .environment
        .as_ref()
        .zip(entries.environment.as_ref())
        .map(|(e, entry)| environment(e, base, &mut env_files).with_context(|| entry.to_string()))
        .transpose()?
        .map(Arc::new);
    let mut scene = Scene {
        source: source.to_path_buf(),
        files: env_files,
        camera,
        render,
        materials,
        meshes: Vec::new(),
        spheres: Vec::new(),
        lights,
        raster,
        environment,
    };
    for (shape, entry) in file.shapes.iter().zip(&entries.shapes) {
        // the object's name in reports: its own, else the entry's label
        let name = shape.name().unwrap_or(&entry.label);
        add_shape(
            &mut scene,
            &mut by_name,
            shape,
            name,
            base,
            &mut textures,
            &mut objs,
        )
        .with_context(|| entry.to_string())?;
    }
    check_emitters(&scene)?;
    scene
        .files
        .extend(textures.0.into_keys().map(|(path, _)| path));
    Ok(scene)
}

/// A parsed OBJ file: its models, and its MTL materials or why they could
/// not be read.
type ParsedObj = (Vec<tobj::Model>, Result<Vec<tobj::Material>, String>);

/// OBJ files by resolved path, so a mesh placed several times (instances in
/// all but name) is parsed once.
#[derive(Default)]
struct ObjCache(HashMap<PathBuf, Arc<ParsedObj>>);

impl ObjCache {
    /// The parsed file, and whether this is its first use.
    fn get(&mut self, path: &Path) -> Result<(Arc<ParsedObj>, bool)> {
        if let Some(p) = self.0.get(path) {
            return Ok((p.clone(), false));
        }
        ensure!(
            path.is_file(),
            "OBJ file {} not found{}",
            path.display(),
            not_found_hint(path)
        );
        let opts = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ..Default::default()
        };
        let (models, mtl) = tobj::load_obj(path, &opts)
            .map_err(|e| anyhow!("cannot load OBJ {}: {e}", path.display()))?;
        let parsed = Arc::new((models, mtl.map_err(|e| e.to_string())));
        self.0.insert(path.to_path_buf(), parsed.clone());
        Ok((parsed, true))
    }
}

/// Textures by resolved path and encoding, so a file used by several
/// materials is read once.
#[derive(Default)]
struct TextureCache(HashMap<(PathBuf, Encoding), Arc<Texture>>);

impl TextureCache {
    /// Loads `path` (colour: sRGB; data: linear); errors name the field and the path.
    fn get(&mut self, path: &Path, field: &str, encoding: Encoding) -> Result<Arc<Texture>> {
        let key = (path.to_path_buf(), encoding);
        if let Some(t) = self.0.get(&key) {
            return Ok(t.clone());
        }
        ensure!(
            path.is_file(),
            "{field}: texture file {} not found{}",
            path.display(),
            not_found_hint(path)
        );
        let t = Arc::new(Texture::load_as(path, encoding).with_context(|| field.to_string())?);
        self.0.insert(key, t.clone());
        Ok(t)
    }
}

/// The diffuse colour and texture of a material: the constant factor defaults
/// to `untextured` without a texture and to 1 with one. `alpha_texture`
/// replaces the texture's alpha ([`with_alpha_mask`]).
fn diffuse(
    constant: Option<[f32; 3]>,
    texture: &Option<String>,
    alpha_texture: &Option<String>,
    untextured: [f32; 3],
    field: &str,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<(Vec3A, Option<Arc<Texture>>)> {
    let tex = texture
        .as_ref()
        .map(|f| textures.get(&base.join(f), &format!("{field}_texture"), Encoding::Srgb))
        .transpose()?;
    let default = if tex.is_some() { [1.0; 3] } else { untextured };
    let c = nonneg_rgb(constant.unwrap_or(default), field)?;
    let tex = match alpha_texture {
        None => tex,
        Some(f) => {
            let path = base.join(f);
            let mask = textures.get(&path, "alpha_texture", Encoding::Linear)?;
            Some(
                with_alpha_mask(tex, &mask, &format!("{field}_texture"))
                    .with_context(|| format!("alpha_texture {}", path.display()))?,
            )
        }
    };
    Ok((c, tex))
}

/// `colour` with the alpha of `mask` (read linearly): the mask's own alpha
/// channel if it has one (an RGBA image), else its first channel (a grey
/// mask). Without a colour texture the colour is white, so the diffuse colour
/// stays the constant factor.
fn with_alpha_mask(
    colour: Option<Arc<Texture>>,
    mask: &Texture,
    colour_field: &str,
) -> Result<Arc<Texture>> {
    let alpha = mask.alpha.clone().unwrap_or_else(|| mask.first_channel());
    let rgb = match colour {
        Some(c) => {
            ensure!(
                (c.width, c.height) == (mask.width, mask.height),
                "is {}x{} but {colour_field} is {}x{}; they must have the same size",
                mask.width,
                mask.height,
                c.width,
                c.height
            );
            Texture::clone(&c)
        }
        None => Texture::new(mask.width, mask.height, vec![Vec3::ONE; mask.texels.len()])?,
    };
    Ok(Arc::new(rgb.with_alpha(alpha)?))
}

/// The shading-normal perturbation of a material: `normal_map` or `bump_map`
/// (with `bump_scale`, default 1), both read linearly.
fn normal_map(
    normal: &Option<String>,
    bump: &Option<String>,
    bump_scale: Option<f32>,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<Option<NormalMap>> {
    let (file, field) = match (normal, bump) {
        (Some(_), Some(_)) => bail!("give either normal_map or bump_map, not both"),
        (None, None) => {
            ensure!(bump_scale.is_none(), "bump_scale is given without bump_map");
            return Ok(None);
        }
        (Some(f), None) => (f, "normal_map"),
        (None, Some(f)) => (f, "bump_map"),
    };
    let path = base.join(file);
    let tex = textures.get(&path, field, Encoding::Linear)?;
    let map = if bump.is_some() {
        NormalMap::bump(tex, bump_scale.unwrap_or(1.0))
    } else {
        ensure!(
            bump_scale.is_none(),
            "bump_scale is given without bump_map (a normal_map has no scale)"
        );
        NormalMap::tangent(tex)
    };
    map.map(Some)
        .with_context(|| format!("{field} {}", path.display()))
}

/// Checks that a Phong-family material reflects at most the light it
/// receives: its largest directional albedo kd + ks max a_s
/// ([`crate::bsdf::albedo`]; kd times its texture's largest value) must be
/// <= 1 per channel. For the normalized models max a_s = 1, so this is
/// kd + ks <= 1; the classic ones reflect up to 2 pi / (n + 1) and
/// 8 pi (1 - 2^(-(n+2)/2)) / (n + 2) times ks.
fn check_energy(
    kd: Vec3A,
    tex: &Option<Arc<Texture>>,
    ks: Vec3A,
    shininess: f32,
    model: PhongModel,
    allow_gain: bool,
    names: [&str; 2],
) -> Result<()> {
    let kd_max = kd * tex.as_ref().map_or(Vec3A::ONE, |t| t.max_value());
    let albedo = max_directional_albedo(kd_max, ks, shininess, model);
    let a_s = max_glossy_albedo(model, shininess as f64);
    let [kd_name, ks_name] = names;
    ensure!(
        allow_gain || albedo.max_element() <= 1.0 + 1e-6,
        "{} with shininess {shininess} reflects up to {:.4} of the light it receives, so it \
         gains energy: its largest directional albedo {kd_name} + {ks_name} a_s, with \
         a_s = {a_s:.4} (at normal incidence), is {albedo} per channel and must be <= 1 \
         (set `allow_energy_gain = true` to allow it for an experiment)",
        model.type_name(),
        albedo.max_element()
    );
    Ok(())
}

/// A scene material and what only the rasterizer reads of it.
type MaterialParts = (Material, RasterMaterialInputs);

fn phong_material(
    p: &PhongDesc,
    model: PhongModel,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<MaterialParts> {
    let (kd, tex) = diffuse(
        p.kd,
        &p.kd_texture,
        &p.alpha_texture,
        [0.0; 3],
        "kd",
        base,
        textures,
    )?;
    let ks = nonneg_rgb(p.ks, "ks")?;
    ensure!(
        p.shininess.is_finite() && p.shininess >= 0.0,
        "shininess must be finite and >= 0, got {}",
        p.shininess
    );
    let kd_name = if tex.is_some() {
        "kd (times the largest kd_texture value)"
    } else {
        "kd"
    };
    check_energy(
        kd,
        &tex,
        ks,
        p.shininess,
        model,
        p.allow_energy_gain,
        [kd_name, "ks"],
    )?;
    Ok((
        Material {
            name: p.name.clone(),
            bsdf: Bsdf::Phong(PhongBrdf::new(kd, ks, p.shininess, model)),
            diffuse_texture: tex,
            emission: nonneg_rgb(p.emission.unwrap_or([0.0; 3]), "emission")?,
            two_sided: p.two_sided,
        },
        RasterMaterialInputs {
            k_amb: p.k_amb.map(|k| nonneg_rgb(k, "k_amb")).transpose()?,
            normal_map: normal_map(&p.normal_map, &p.bump_map, p.bump_scale, base, textures)?,
        },
    ))
}

fn material(
    desc: &MaterialDesc,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<MaterialParts> {
    match desc {
        MaterialDesc::Lambert {
            name,
            albedo,
            albedo_texture,
            emission,
            two_sided,
            k_amb,
            alpha_texture,
            normal_map: normal,
            bump_map,
            bump_scale,
        } => {
            let (albedo, tex) = diffuse(
                *albedo,
                albedo_texture,
                alpha_texture,
                [0.8; 3],
                "albedo",
                base,
                textures,
            )?;
            let max = albedo * tex.as_ref().map_or(Vec3A::ONE, |t| t.max_value());
            ensure!(
                max.max_element() <= 1.0,
                "albedo must be <= 1 per channel (energy conservation), got {max}"
            );
            Ok((
                Material {
                    name: name.clone(),
                    bsdf: Bsdf::lambert(albedo),
                    diffuse_texture: tex,
                    emission: nonneg_rgb(emission.unwrap_or([0.0; 3]), "emission")?,
                    two_sided: *two_sided,
                },
                RasterMaterialInputs {
                    k_amb: k_amb.map(|k| nonneg_rgb(k, "k_amb")).transpose()?,
                    normal_map: normal_map(normal, bump_map, *bump_scale, base, textures)?,
                },
            ))
        }
        MaterialDesc::Phong(p) => phong_material(p, PhongModel::Phong, base, textures),
        MaterialDesc::PhongClassic(p) => {
            phong_material(p, PhongModel::PhongClassic, base, textures)
        }
        MaterialDesc::BlinnPhong(p) => phong_material(p, PhongModel::BlinnPhong, base, textures),
        MaterialDesc::BlinnPhongClassic(p) => {
            phong_material(p, PhongModel::BlinnPhongClassic, base, textures)
        }
    }
}

/// The environment light of `[environment]`; files are relative to `base`.
fn environment(
    desc: &EnvironmentDesc,
    base: &Path,
    loaded: &mut Vec<PathBuf>,
) -> Result<Environment> {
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
    ensure!(
        scale.is_finite() && scale >= 0.0,
        "scale must be finite and >= 0, got {scale}"
    );
    ensure!(
        rotate_y.is_finite(),
        "rotate_y must be finite, got {rotate_y}"
    );
    let map = match desc {
        EnvironmentDesc::Constant { radiance, .. } => {
            EnvMap::Constant(nonneg_rgb(*radiance, "radiance")?)
        }
        // the texture's errors name the file (and `file` is the only one)
        EnvironmentDesc::Latlong { file, .. } => {
            loaded.push(base.join(file));
            EnvMap::LatLong(Texture::load(&base.join(file))?)
        }
        EnvironmentDesc::Cubemap { files, .. } => {
            ensure!(
                files.len() == 6,
                "files must list 6 face images (+X, -X, +Y, -Y, +Z, -Z), got {}",
                files.len()
            );
            const FACES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];
            let mut faces = Vec::with_capacity(6);
            for (f, name) in files.iter().zip(FACES) {
                loaded.push(base.join(f));
                let t =
                    Texture::load(&base.join(f)).with_context(|| format!("files: face {name}"))?;
                ensure!(
                    t.width == t.height,
                    "files: face {name} ({f}) is {}x{}, cubemap faces must be square",
                    t.width,
                    t.height
                );
                if let Some(first) = faces.first() {
                    let first: &Texture = first;
                    ensure!(
                        t.width == first.width,
                        "files: face {name} ({f}) is {}x{} but face +X is {}x{}",
                        t.width,
                        t.height,
                        first.width,
                        first.height
                    );
                }
                faces.push(t);
            }
            let faces: [Texture; 6] = faces.try_into().expect("six faces");
            EnvMap::Cubemap(Box::new(faces))
        }
    };
    Ok(Environment::new(map, scale, rotate_y))
}

fn lookup(by_name: &HashMap<String, u32>, name: &str) -> Result<u32> {
    by_name.get(name).copied().ok_or_else(|| {
        let mut known: Vec<_> = by_name.keys().cloned().collect();
        known.sort();
        anyhow!(
            "unknown material \"{name}\" (defined: {})",
            if known.is_empty() {
                "none".into()
            } else {
                known.join(", ")
            }
        )
    })
}

/// Object-to-world transform: `matrix`, or scale, then rotate, then translate.
pub(crate) fn transform(t: &Option<TransformDesc>) -> Result<Affine3A> {
    let Some(t) = t else {
        return Ok(Affine3A::IDENTITY);
    };
    let m = if let Some(m) = t.matrix {
        ensure!(
            t.scale.is_none() && t.rotate.is_none() && t.translate.is_none(),
            "transform: give either `matrix` or scale/rotate/translate, not both"
        );
        ensure!(
            m.iter().all(|x| x.is_finite()),
            "transform.matrix must be finite"
        );
        let mat = Mat4::from_cols_array(&m).transpose(); // file is row-major
        ensure!(
            mat.row(3).abs_diff_eq(glam::Vec4::W, 1e-6),
            "transform.matrix must be affine (last row 0 0 0 1), got {}",
            mat.row(3)
        );
        Affine3A::from_mat4(mat)
    } else {
        let s = match &t.scale {
            None => Vec3::ONE,
            Some(Scale::Uniform(s)) => Vec3::splat(*s),
            Some(Scale::PerAxis(a)) => v3(*a),
        };
        let q = match &t.rotate {
            None => Quat::IDENTITY,
            Some(r) => {
                let axis = finite3(r.axis, "transform.rotate.axis")?.normalize_or_zero();
                ensure!(axis != Vec3::ZERO, "transform.rotate.axis must not be zero");
                ensure!(r.angle.is_finite(), "transform.rotate.angle must be finite");
                Quat::from_axis_angle(axis, r.angle.to_radians())
            }
        };
        let tr = finite3(t.translate.unwrap_or([0.0; 3]), "transform.translate")?;
        Affine3A::from_scale_rotation_translation(s, q, tr)
    };
    // Singular relative to its scale: |det| over the product of the column
    // lengths (at most 1, by Hadamard's inequality) measures how far the axes
    // are from collapsing, whatever the units (a scale of 1e-4 is fine).
    let det = m.matrix3.determinant();
    let lengths = m.matrix3.x_axis.length() * m.matrix3.y_axis.length() * m.matrix3.z_axis.length();
    ensure!(
        det.is_finite() && lengths > 0.0 && det.abs() / lengths > 1e-6,
        "transform is singular (determinant {det}, {:.1e} of its columns' length product)",
        det.abs() / lengths
    );
    Ok(m)
}

/// Adds the meshes or sphere of one `[[shape]]`, named `name`.
fn add_shape(
    scene: &mut Scene,
    by_name: &mut HashMap<String, u32>,
    shape: &ShapeDesc,
    name: &str,
    base: &Path,
    textures: &mut TextureCache,
    objs: &mut ObjCache,
) -> Result<()> {
    match shape {
        ShapeDesc::Sphere {
            center,
            radius,
            material,
            ..
        } => {
            ensure!(
                radius.is_finite() && *radius > 0.0,
                "radius must be > 0, got {radius}"
            );
            scene.spheres.push(SphereDesc {
                name: name.to_string(),
                center: finite3(*center, "center")?.into(),
                radius: *radius,
                material: lookup(by_name, material)?,
            });
        }
        ShapeDesc::Quad {
            corner,
            edge_u,
            edge_v,
            material,
            transform: t,
            ..
        } => {
            let c = finite3(*corner, "corner")?;
            let u = finite3(*edge_u, "edge_u")?;
            let v = finite3(*edge_v, "edge_v")?;
            ensure!(
                u.cross(v).length() > 0.0,
                "edge_u and edge_v are parallel: the quad has zero area"
            );
            let n = u.cross(v).normalize();
            scene.meshes.push(Mesh {
                name: name.to_string(),
                positions: vec![c, c + u, c + u + v, c + v],
                normals: vec![n; 4],
                uvs: vec![
                    Vec2::new(0.0, 0.0),
                    Vec2::new(1.0, 0.0),
                    Vec2::new(1.0, 1.0),
                    Vec2::new(0.0, 1.0),
                ],
                indices: vec![[0, 1, 2], [0, 2, 3]],
                material: lookup(by_name, material)?,
                to_world: transform(t)?,
            });
        }
        ShapeDesc::Obj {
            file,
            material,
            transform: t,
            smooth_normals,
            ..
        } => {
            let path = base.join(file);
            let to_world = transform(t)?;
            let forced = material.as_ref().map(|m| lookup(by_name, m)).transpose()?;
            let (parsed, first_use) = objs.get(&path)?;
            if first_use {
                // the files the render state's scene hash covers, each once
                scene.files.push(path.clone());
                scene
                    .files
                    .extend(mtllib_files(&path).into_iter().filter(|f| f.is_file()));
            }
            let obj = ObjShape {
                path: &path,
                file,
                name,
                parsed: &parsed,
                smooth_normals: *smooth_normals,
            };
            load_obj(scene, by_name, &obj, forced, to_world, textures)?;
        }
    }
    Ok(())
}

/// The first vertex attribute of `object` that `problem` rejects, as an error
/// "`what` N of object "name" is `problem`: value" (N counts from 1).
fn check_vertices<T: std::fmt::Display>(
    items: &[T],
    problem: impl Fn(&T) -> Option<&'static str>,
    what: &str,
    object: &str,
) -> Result<()> {
    match items
        .iter()
        .enumerate()
        .find_map(|(i, v)| problem(v).map(|p| (i, v, p)))
    {
        Some((i, v, p)) => bail!("{what} {} of object \"{object}\" is {p}: {v}", i + 1),
        None => Ok(()),
    }
}

/// An OBJ `[[shape]]`: the file, as resolved and as written (its MTL
/// materials are registered as "<file>:<mtl name>"), and the shape's name.
struct ObjShape<'a> {
    path: &'a Path,
    file: &'a str,
    name: &'a str,
    parsed: &'a ParsedObj,
    /// `smooth_normals`: angle-weighted vertex normals replace the file's.
    smooth_normals: bool,
}

fn load_obj(
    scene: &mut Scene,
    by_name: &mut HashMap<String, u32>,
    obj: &ObjShape,
    forced: Option<u32>,
    to_world: Affine3A,
    textures: &mut TextureCache,
) -> Result<()> {
    let path = obj.path;
    let (models, mtl) = obj.parsed;
    // Materials from the MTL are registered under "<obj file>:<mtl name>".
    let mut mtl_ids = Vec::new();
    if forced.is_none() {
        let mtls = mtl.as_ref().map_err(|e| {
            anyhow!(
                "{}: no `material` given and its MTL could not be loaded: {e}",
                path.display()
            )
        })?;
        let mtl_dirs = mtllib_dirs(path);
        for m in mtls {
            let key = format!("{}:{}", obj.file, m.name);
            let id = scene.materials.len() as u32;
            let mut mat = mtl_material(m, &mtl_dirs, textures)
                .with_context(|| format!("{}: MTL material \"{}\"", path.display(), m.name))?;
            mat.name = key.clone();
            scene.materials.push(mat);
            scene.raster.materials.push(RasterMaterialInputs::default());
            by_name.insert(key, id);
            mtl_ids.push(id);
        }
    }
    let mut degenerate = 0usize;
    let mesh_names = obj_mesh_names(obj.name, models);
    for (model, mesh_name) in models.iter().zip(mesh_names) {
        let m = &model.mesh;
        let material = match forced {
            Some(id) => id,
            None => {
                let id = m.material_id.ok_or_else(|| anyhow!("{}: object \"{}\" has no usemtl material and the shape gives no `material`", path.display(), model.name))?;
                *mtl_ids.get(id).ok_or_else(|| {
                    anyhow!(
                        "{}: object \"{}\" names a missing MTL material",
                        path.display(),
                        model.name
                    )
                })?
            }
        };
        let positions: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let normals: Vec<Vec3> = m
            .normals
            .chunks_exact(3)
            .map(|n| Vec3::new(n[0], n[1], n[2]))
            .collect();
        let uvs: Vec<Vec2> = m
            .texcoords
            .chunks_exact(2)
            .map(|t| Vec2::new(t[0], t[1]))
            .collect();
        let finite = |ok: bool| (!ok).then_some("not finite");
        let at = |what: &str| format!("{}: {what}", path.display());
        check_vertices(
            &positions,
            |p| finite(p.is_finite()),
            &at("vertex"),
            &model.name,
        )?;
        check_vertices(
            &normals,
            |n| finite(n.is_finite()).or((*n == Vec3::ZERO).then_some("zero")),
            &at("the normal of vertex"),
            &model.name,
        )?;
        check_vertices(
            &uvs,
            |t| finite(t.is_finite()),
            &at("the texture coordinate of vertex"),
            &model.name,
        )?;
        // without `vn` (or `vt`) on every face, the geometric normal shades (and no uv exists)
        let mut normals: Vec<Vec3> = if normals.len() == positions.len() {
            normals.iter().map(|n| n.normalize()).collect()
        } else {
            Vec::new()
        };
        let uvs = if uvs.len() == positions.len() {
            uvs
        } else {
            Vec::new()
        };
        let mat = &scene.materials[material as usize];
        ensure!(
            !uvs.is_empty()
                || (mat.diffuse_texture.is_none()
                    && scene.raster.materials[material as usize]
                        .normal_map
                        .is_none()),
            "{}: object \"{}\" has no texture coordinates (`vt` on every face), but its material \"{}\" has a texture",
            path.display(),
            model.name,
            mat.name
        );
        let mut indices = Vec::with_capacity(m.indices.len() / 3);
        for tri in m.indices.chunks_exact(3) {
            let t = [tri[0], tri[1], tri[2]];
            ensure!(
                t.iter().all(|&i| (i as usize) < positions.len()),
                "{}: face index out of range in object \"{}\"",
                path.display(),
                model.name
            );
            let [a, b, c] =
                t.map(|i| Vec3A::from(to_world.transform_point3(positions[i as usize])));
            if (b - a).cross(c - a).length_squared() > 0.0 {
                indices.push(t);
            } else {
                degenerate += 1;
            }
        }
        if obj.smooth_normals {
            normals = angle_weighted_normals(&positions, &indices);
        }
        scene.meshes.push(Mesh {
            name: mesh_name,
            positions,
            normals,
            uvs,
            indices,
            material,
            to_world,
        });
    }
    if degenerate > 0 {
        eprintln!(
            "warning: {}: skipped {degenerate} degenerate (zero-area) triangle(s)",
            path.display()
        );
    }
    Ok(())
}

/// The names of an OBJ shape's meshes (one per object and material): the
/// shape's own name when it has one mesh, else "<shape>:<object>", with
/// " #k" (the k-th mesh of the file) when objects share a name.
fn obj_mesh_names(shape: &str, models: &[tobj::Model]) -> Vec<String> {
    if models.len() == 1 {
        return vec![shape.to_string()];
    }
    let mut count: HashMap<&str, usize> = HashMap::new();
    for m in models {
        *count.entry(m.name.as_str()).or_default() += 1;
    }
    models
        .iter()
        .enumerate()
        .map(|(k, m)| match count[m.name.as_str()] {
            1 => format!("{shape}:{}", m.name),
            _ => format!("{shape}:{} #{}", m.name, k + 1),
        })
        .collect()
}

/// The directories of the MTL files an OBJ names with `mtllib` (textures in an
/// MTL are relative to the MTL's own directory).
fn mtllib_dirs(obj: &Path) -> Vec<PathBuf> {
    let dir = obj.parent().unwrap_or(Path::new("."));
    let mut dirs: Vec<PathBuf> = mtllib_files(obj)
        .iter()
        .map(|f| f.parent().unwrap_or(dir).to_path_buf())
        .collect();
    dirs.dedup();
    if dirs.is_empty() {
        dirs.push(dir.to_path_buf());
    }
    dirs
}

/// The MTL files an OBJ names with `mtllib`, relative to the OBJ's directory.
fn mtllib_files(obj: &Path) -> Vec<PathBuf> {
    let dir = obj.parent().unwrap_or(Path::new("."));
    std::fs::read_to_string(obj)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.trim().strip_prefix("mtllib "))
        .flat_map(|rest| rest.split_whitespace())
        .map(|f| dir.join(f))
        .collect()
}

/// The file name of an MTL texture statement such as `map_Kd -s 1 1 1 tex/a.png`
/// (tobj passes the options through; `map` names the statement in messages).
/// Options that only affect mipmapping or bump maps are ignored; options that
/// would change the lookup and are not implemented are errors rather than a
/// silently different image.
pub(crate) fn mtl_map_file(statement: &str, map: &str) -> Result<String> {
    let tokens: Vec<&str> = statement.split_whitespace().collect();
    let mut i = 0;
    let number = |t: &str| t.parse::<f32>().ok();
    while i < tokens.len() && tokens[i].starts_with('-') && number(tokens[i]).is_none() {
        let opt = tokens[i];
        i += 1;
        match opt {
            "-blendu" | "-blendv" | "-bm" | "-texres" | "-boost" => i += 1,
            "-o" | "-s" | "-t" => {
                // up to three numbers; only the identity is supported
                let identity = if opt == "-s" { 1.0 } else { 0.0 };
                let mut k = 0;
                while k < 3 && i < tokens.len() {
                    let Some(v) = number(tokens[i]) else { break };
                    ensure!(
                        v == identity,
                        "{map} option {opt} {v} is not supported (only {opt} {identity})"
                    );
                    i += 1;
                    k += 1;
                }
            }
            "-clamp" => {
                let v = tokens.get(i).copied().unwrap_or("");
                ensure!(
                    v == "off",
                    "{map} option -clamp {v} is not supported (textures repeat)"
                );
                i += 1;
            }
            _ => bail!("{map} option {opt} is not supported"),
        }
    }
    ensure!(i < tokens.len(), "{map} names no file: \"{statement}\"");
    Ok(tokens[i..].join(" "))
}

/// A material from an MTL entry: Kd -> kd (Lambert `albedo`), Ks -> ks,
/// Ns -> shininess (normalized Phong when Ks > 0), Ke -> emission, map_Kd ->
/// diffuse texture (multiplied by Kd, which then defaults to 1, as in the MTL spec).
fn mtl_material(
    m: &tobj::Material,
    mtl_dirs: &[PathBuf],
    textures: &mut TextureCache,
) -> Result<Material> {
    let mut texture = |stmt: &String, map: &str, encoding| -> Result<Arc<Texture>> {
        let file = mtl_map_file(stmt, map)?;
        let path = mtl_dirs
            .iter()
            .map(|d| d.join(&file))
            .find(|p| p.is_file())
            .unwrap_or_else(|| mtl_dirs[0].join(&file));
        textures.get(&path, map, encoding)
    };
    let tex = m
        .diffuse_texture
        .as_ref()
        .map(|stmt| texture(stmt, "map_Kd", Encoding::Srgb))
        .transpose()?;
    let default_kd = if tex.is_some() { [1.0; 3] } else { [0.8; 3] };
    // map_d: the rasterizer's alpha, as `alpha_texture` (after Kd's default)
    let tex = match &m.dissolve_texture {
        None => tex,
        Some(stmt) => {
            let mask = texture(stmt, "map_d", Encoding::Linear)?;
            Some(with_alpha_mask(tex, &mask, "map_Kd").with_context(|| format!("map_d {stmt}"))?)
        }
    };
    if m.normal_texture.is_some() {
        eprintln!(
            "warning: MTL material \"{}\": map_Bump/bump is ignored; give the shape a scene \
             `material` with `bump_map` or `normal_map`",
            m.name
        );
    }
    let kd = nonneg_rgb(m.diffuse.unwrap_or(default_kd), "Kd")?;
    let ks = nonneg_rgb(m.specular.unwrap_or([0.0; 3]), "Ks")?;
    let emission = nonneg_rgb(m.emissive.unwrap_or([0.0; 3]), "Ke")?;
    let bsdf = if ks.max_element() > 0.0 {
        let n = m.shininess.unwrap_or(0.0);
        ensure!(
            n.is_finite() && n >= 0.0,
            "Ns must be finite and >= 0, got {n}"
        );
        check_energy(kd, &tex, ks, n, PhongModel::Phong, false, ["Kd", "Ks"])
            .map_err(|e| anyhow!("{e}; give the shape a scene `material` to override it"))?;
        Bsdf::Phong(PhongBrdf::new(kd, ks, n, PhongModel::Phong))
    } else {
        let max = kd * tex.as_ref().map_or(Vec3A::ONE, |t| t.max_value());
        ensure!(
            max.max_element() <= 1.0,
            "Kd must be <= 1 per channel, got {max}"
        );
        Bsdf::lambert(kd)
    };
    Ok(Material {
        name: m.name.clone(),
        bsdf,
        diffuse_texture: tex,
        emission,
        two_sided: false,
    })
}

/// An emitter must have area: a zero-area emitter would have infinite radiance
/// per unit power and breaks light sampling.
fn check_emitters(scene: &Scene) -> Result<()> {
    for mesh in &scene.meshes {
        let mat = &scene.materials[mesh.material as usize];
        if !mat.is_emissive() {
            continue;
        }
        let p: Vec<Vec3A> = mesh.world_positions().collect();
        let area: f32 = mesh
            .indices
            .iter()
            .map(|&[a, b, c]| {
                0.5 * (p[b as usize] - p[a as usize])
                    .cross(p[c as usize] - p[a as usize])
                    .length()
            })
            .sum();
        ensure!(
            area > 0.0 && area.is_finite(),
            "emitter {} (material \"{}\") has zero area",
            mesh.name,
            mat.name
        );
    }
    Ok(())
}
