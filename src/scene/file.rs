//! The scene file: TOML, read with serde. Every struct denies unknown fields so a
//! typo (`albdo = ...`) is an error, never silently ignored.
//!
//! The entries chosen by `type` (`[[material]]`, `[[shape]]`, `[[light]]`,
//! `[environment]`) are externally tagged enums here: `super::document`
//! moves each entry's `type = "x"` into a one-key table `{ x = { ... } }`
//! first, so serde reads the entry straight from the spanned document and
//! every error keeps the position of its key (an internally tagged enum
//! buffers the entry and loses them).
//!
//! This module only describes the file; `super::load` turns it into a [`super::Scene`].

use serde::Deserialize;

use super::raster_inputs::{LightingModel, ShadingMethod};
use crate::sampler::SamplerKind;
use crate::settings::RenderSettings;

/// `[camera]`: a pinhole camera.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub position: [f32; 3],
    pub look_at: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Horizontal field of view in degrees.
    pub fov: f32,
    /// `[width, height]` in pixels.
    pub resolution: [u32; 2],
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

/// `[render]`: the file's fields of the [`RenderSettings`] (CLI flags
/// override them).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// Mitsuba 3 convention: path vertices after the camera; 1 = emitters seen
    /// directly, 2 = direct lighting, -1 = unlimited.
    #[serde(default = "default_max_depth")]
    pub max_depth: i32,
    /// Path vertex from which Russian roulette may end a path (Mitsuba 3's
    /// `rr_depth`: 1 = from the first hit on).
    #[serde(default = "default_rr_depth")]
    pub rr_depth: u32,
    #[serde(default)]
    pub seed: u64,
    /// `"sobol"` (default) or `"independent"`; see [`crate::sampler`].
    #[serde(default)]
    pub sampler: SamplerKind,
    /// `"box"` (default), `"tent"` or `"gaussian"`: Mitsuba 3's filters,
    /// sampled by importance ([`crate::filter`]).
    #[serde(default)]
    pub filter: FilterName,
    /// The tent's radius in pixels (default 1); only with `filter = "tent"`.
    #[serde(default)]
    pub filter_radius: Option<f32>,
    /// The Gaussian's standard deviation in pixels (default 0.5); only with
    /// `filter = "gaussian"`.
    #[serde(default)]
    pub filter_stddev: Option<f32>,
    /// Whether the filter may reach past the frame's edge (Mitsuba 3's
    /// `sample_border`); default true. False cuts the border pixels' filter
    /// at the edge, as Mitsuba's default does.
    #[serde(default = "default_sample_border")]
    pub sample_border: bool,
    /// Camera rays pass through emitters and miss the environment
    /// (Mitsuba 3's `hide_emitters`); default false.
    #[serde(default)]
    pub hide_emitters: bool,
}

/// `[render] filter`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterName {
    #[default]
    Box,
    Tent,
    Gaussian,
}

fn default_spp() -> u32 {
    RenderSettings::default().spp
}
fn default_max_depth() -> i32 {
    RenderSettings::default().max_depth
}
fn default_rr_depth() -> u32 {
    RenderSettings::default().rr_depth
}
fn default_sample_border() -> bool {
    RenderSettings::default().sample_border
}

impl Default for RenderDesc {
    fn default() -> Self {
        Self {
            spp: default_spp(),
            max_depth: default_max_depth(),
            rr_depth: default_rr_depth(),
            seed: 0,
            sampler: SamplerKind::Sobol,
            filter: FilterName::Box,
            filter_radius: None,
            filter_stddev: None,
            sample_border: default_sample_border(),
            hide_emitters: false,
        }
    }
}

/// `[[material]]`, chosen by `type`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialDesc {
    /// Lambertian reflector, f = albedo / pi.
    Lambert {
        name: String,
        /// Default 0.8, or 1 with `albedo_texture` (the texture is multiplied by it).
        #[serde(default)]
        albedo: Option<[f32; 3]>,
        /// PNG/JPEG image (sRGB), relative to the scene file, looked up at the
        /// OBJ uv; its alpha channel (if any) is the rasterizer's transparency.
        #[serde(default)]
        albedo_texture: Option<String>,
        #[serde(default)]
        emission: Option<[f32; 3]>,
        #[serde(default)]
        two_sided: bool,
        /// Scatter only on the front (the shading normal's side): black from
        /// behind, as Mitsuba 3's `diffuse` (path tracer only).
        #[serde(default)]
        one_sided_scattering: bool,
        /// The rasterizer's ambient reflectance k_amb (default: the albedo).
        #[serde(default)]
        k_amb: Option<[f32; 3]>,
        /// Rasterizer only: alpha mask replacing `albedo_texture`'s alpha.
        #[serde(default)]
        alpha_texture: Option<String>,
        /// Rasterizer only: tangent-space normal map (linear, OpenGL +Y up).
        #[serde(default)]
        normal_map: Option<String>,
        /// Rasterizer only: height map for bump mapping (linear, first channel).
        #[serde(default)]
        bump_map: Option<String>,
        /// s in n = normalize(-s dh/du, -s dh/dv, 1); default 1, needs `bump_map`.
        #[serde(default)]
        bump_scale: Option<f32>,
    },
    /// Normalized (modified) Phong: kd/pi + ks (n+2)/(2 pi) cos^n(alpha).
    Phong(PhongDesc),
    /// The lecture's Phong term as a BRDF (non-physical, for experiments).
    PhongClassic(PhongDesc),
    /// Normalized Blinn-Phong with Giesen's normal-incidence factor.
    BlinnPhong(PhongDesc),
    /// The lecture's Blinn-Phong term as a BRDF (non-physical, for experiments).
    BlinnPhongClassic(PhongDesc),
}

/// The fields shared by the Phong-family materials.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhongDesc {
    pub name: String,
    /// Diffuse colour; default 0, or 1 with `kd_texture` (the texture is multiplied by it).
    #[serde(default)]
    pub kd: Option<[f32; 3]>,
    /// PNG/JPEG image (sRGB), relative to the scene file, looked up at the OBJ uv.
    #[serde(default)]
    pub kd_texture: Option<String>,
    /// Glossy colour.
    pub ks: [f32; 3],
    /// PNG/JPEG image (sRGB), relative to the scene file, looked up at the OBJ
    /// uv: the glossy colour there is the texture times `ks` (path tracer only).
    #[serde(default)]
    pub ks_texture: Option<String>,
    /// The exponent n >= 0.
    pub shininess: f32,
    /// Image read linearly (first channel), relative to the scene file,
    /// looked up at the OBJ uv: the exponent there is the texture times
    /// `shininess` (path tracer only).
    #[serde(default)]
    pub shininess_texture: Option<String>,
    /// Accept kd + ks > 1 (energy gain) for experiments.
    #[serde(default)]
    pub allow_energy_gain: bool,
    #[serde(default)]
    pub emission: Option<[f32; 3]>,
    #[serde(default)]
    pub two_sided: bool,
    /// The rasterizer's ambient reflectance k_amb (default: kd).
    #[serde(default)]
    pub k_amb: Option<[f32; 3]>,
    /// Rasterizer only, as for `lambert`: replaces `kd_texture`'s alpha.
    #[serde(default)]
    pub alpha_texture: Option<String>,
    /// Rasterizer only, as for `lambert`.
    #[serde(default)]
    pub normal_map: Option<String>,
    /// Rasterizer only, as for `lambert`.
    #[serde(default)]
    pub bump_map: Option<String>,
    /// As for `lambert` (default 1, needs `bump_map`).
    #[serde(default)]
    pub bump_scale: Option<f32>,
}

impl MaterialDesc {
    pub fn name(&self) -> &str {
        match self {
            MaterialDesc::Lambert { name, .. } => name,
            MaterialDesc::Phong(p)
            | MaterialDesc::PhongClassic(p)
            | MaterialDesc::BlinnPhong(p)
            | MaterialDesc::BlinnPhongClassic(p) => &p.name,
        }
    }
}

/// `[[light]]`: a punctual light, chosen by `type`. `direction` is the way the
/// light travels (X3D), angles are in degrees. `name` (optional) names the
/// light in messages.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LightDesc {
    Directional {
        #[serde(default)]
        name: Option<String>,
        direction: [f32; 3],
        #[serde(default = "default_light_color")]
        color: [f32; 3],
        #[serde(default = "default_light_intensity")]
        intensity: f32,
        #[serde(default)]
        ambient: Option<AmbientDesc>,
    },
    Point {
        #[serde(default)]
        name: Option<String>,
        position: [f32; 3],
        #[serde(default = "default_light_color")]
        color: [f32; 3],
        #[serde(default = "default_light_intensity")]
        intensity: f32,
        /// `[sc, sl, sq]`: d = 1 / (sc + sl r + sq r^2).
        #[serde(default = "default_attenuation")]
        attenuation: [f32; 3],
        #[serde(default)]
        ambient: Option<AmbientDesc>,
    },
    Spot {
        #[serde(default)]
        name: Option<String>,
        position: [f32; 3],
        direction: [f32; 3],
        #[serde(default = "default_light_color")]
        color: [f32; 3],
        #[serde(default = "default_light_intensity")]
        intensity: f32,
        #[serde(default = "default_attenuation")]
        attenuation: [f32; 3],
        /// Half-angle of full intensity, degrees.
        beam_width: f32,
        /// Half-angle beyond which the spot gives nothing, degrees.
        cut_off_angle: f32,
        #[serde(default)]
        ambient: Option<AmbientDesc>,
    },
}

/// A light's ambient intensity I_amb: a number (X3D `ambientIntensity`,
/// multiplied by the light's `color`) or an RGB triple used as is.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged, expecting = "expected a number or an [r, g, b] array")]
pub enum AmbientDesc {
    Scalar(f32),
    Rgb([f32; 3]),
}

fn default_light_color() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn default_light_intensity() -> f32 {
    1.0
}
fn default_attenuation() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

/// `[raster]`: rasterizer settings (CLI flags override them).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RasterDesc {
    /// A white point light of intensity 1 at the camera, without attenuation.
    #[serde(default)]
    pub headlight: bool,
    /// The global ambient light a_glob.
    #[serde(default)]
    pub ambient: [f32; 3],
    /// `"phong"` or `"blinn-phong"` (default).
    #[serde(default)]
    pub model: LightingModel,
    /// `"flat"`, `"gouraud"` or `"phong"` (default).
    #[serde(default)]
    pub shading: ShadingMethod,
    /// true: clamp each channel to 1; false: scale colours above 1 down by their largest channel.
    #[serde(default = "default_true")]
    pub clamp: bool,
    #[serde(default)]
    pub backface_culling: bool,
    /// n gives n x n samples per pixel.
    #[serde(default = "default_supersampling")]
    pub supersampling: u32,
    /// Longitudinal segments of tessellated spheres.
    #[serde(default = "default_sphere_segments")]
    pub sphere_segments: u32,
}

fn default_true() -> bool {
    true
}
fn default_supersampling() -> u32 {
    1
}
fn default_sphere_segments() -> u32 {
    48
}

impl Default for RasterDesc {
    fn default() -> Self {
        Self {
            headlight: false,
            ambient: [0.0; 3],
            model: LightingModel::default(),
            shading: ShadingMethod::default(),
            clamp: true,
            backface_culling: false,
            supersampling: default_supersampling(),
            sphere_segments: default_sphere_segments(),
        }
    }
}

fn default_scale() -> f32 {
    1.0
}

/// `[environment]`: radiance from infinitely far away, chosen by `type`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EnvironmentDesc {
    /// The same radiance from every direction.
    Constant {
        radiance: [f32; 3],
        #[serde(default = "default_scale")]
        scale: f32,
        #[serde(default)]
        rotate_y: f32,
    },
    /// One equirectangular image (EXR, HDR, PNG or JPEG), relative to the scene file.
    Latlong {
        file: String,
        #[serde(default = "default_scale")]
        scale: f32,
        /// Degrees about +Y (right-handed).
        #[serde(default)]
        rotate_y: f32,
        /// Where the image's rows lie in theta.
        #[serde(default)]
        rows: LatLongRows,
    },
    /// Six square face images in the order +X, -X, +Y, -Y, +Z, -Z (OpenGL faces).
    Cubemap {
        files: Vec<String>,
        #[serde(default = "default_scale")]
        scale: f32,
        #[serde(default)]
        rotate_y: f32,
    },
}

/// `[environment] rows` of a lat-long map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatLongRows {
    /// Row j of H covers theta in [pi j / H, pi (j + 1) / H), looked up
    /// between row centres (the default).
    #[default]
    Centres,
    /// Row r lies at theta = pi r / (H - 1), the first and last on the poles
    /// (Mitsuba 3's `envmap`).
    Poles,
}

/// An optional object-to-world transform. Either `matrix` (16 numbers, row-major,
/// acting on column vectors) or any of `scale`, `rotate`, `translate`, applied in
/// that order (scale first).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    pub matrix: Option<[f32; 16]>,
    pub scale: Option<Scale>,
    pub rotate: Option<RotateDesc>,
    pub translate: Option<[f32; 3]>,
}

/// Uniform (`scale = 2`) or per-axis (`scale = [1, 2, 1]`) scale.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged, expecting = "expected a number or an [x, y, z] array")]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

/// Rotation by `angle` degrees about `axis` (right-handed).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateDesc {
    pub axis: [f32; 3],
    pub angle: f32,
}

/// `[[shape]]`, chosen by `type`. `name` (optional) names the shape in
/// messages and in compare's report.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeDesc {
    /// A Wavefront OBJ mesh; `file` is relative to the scene file. Without
    /// `material`, the OBJ's MTL materials are used.
    Obj {
        #[serde(default)]
        name: Option<String>,
        file: String,
        #[serde(default)]
        material: Option<String>,
        #[serde(default)]
        transform: Option<TransformDesc>,
        /// Replace the file's vertex normals (or their absence) with smooth
        /// ones, the angle-weighted mean of the faces' normals at each vertex
        /// (what Mitsuba 3 computes for an OBJ without `vn`).
        #[serde(default)]
        smooth_normals: bool,
        /// Reverse the faces' winding and the vertex normals: the geometric
        /// normal, an emitter's side and a one-sided material's front turn
        /// over (Mitsuba 3's `flip_normals`).
        #[serde(default)]
        flip_normals: bool,
    },
    /// An analytic sphere.
    Sphere {
        #[serde(default)]
        name: Option<String>,
        center: [f32; 3],
        radius: f32,
        material: String,
    },
    /// A parallelogram `corner + s*edge_u + t*edge_v`, s,t in \[0,1\]; its
    /// geometric normal is `edge_u x edge_v`.
    Quad {
        #[serde(default)]
        name: Option<String>,
        corner: [f32; 3],
        edge_u: [f32; 3],
        edge_v: [f32; 3],
        material: String,
        #[serde(default)]
        transform: Option<TransformDesc>,
    },
    /// A flat disk of `radius` about `center`, facing `normal` (its
    /// geometric normal), as a mesh fine enough to be the disk in f32
    /// (`scene/disk.rs`); then `transform`.
    Disk {
        #[serde(default)]
        name: Option<String>,
        #[serde(default)]
        center: [f32; 3],
        #[serde(default = "default_disk_normal")]
        normal: [f32; 3],
        #[serde(default = "default_disk_radius")]
        radius: f32,
        material: String,
        #[serde(default)]
        transform: Option<TransformDesc>,
    },
}

fn default_disk_normal() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

fn default_disk_radius() -> f32 {
    1.0
}

impl ShapeDesc {
    pub fn name(&self) -> Option<&str> {
        match self {
            ShapeDesc::Obj { name, .. }
            | ShapeDesc::Sphere { name, .. }
            | ShapeDesc::Quad { name, .. }
            | ShapeDesc::Disk { name, .. } => name.as_deref(),
        }
    }
}

impl LightDesc {
    pub fn name(&self) -> Option<&str> {
        match self {
            LightDesc::Directional { name, .. }
            | LightDesc::Point { name, .. }
            | LightDesc::Spot { name, .. } => name.as_deref(),
        }
    }
}

/// The whole file (after `super::document` has moved each entry's `type`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: CameraDesc,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default, rename = "material")]
    pub materials: Vec<MaterialDesc>,
    #[serde(default, rename = "shape")]
    pub shapes: Vec<ShapeDesc>,
    #[serde(default, rename = "light")]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub raster: RasterDesc,
    #[serde(default)]
    pub environment: Option<EnvironmentDesc>,
}
