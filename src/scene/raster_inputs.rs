//! What only the rasterizer reads of a scene: the `[raster]` table after
//! validation (with CLI overrides), each material's ambient reflectance and
//! normal map, and each punctual light's ambient intensity. The path tracer
//! never reads these; they are plain data, and `crate::raster` turns them
//! into its own materials and lights.

use glam::Vec3A;

use crate::normal_map::NormalMap;

/// The rasterizer's inputs of a scene (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct RasterInputs {
    pub settings: RasterSettings,
    /// Per material, indexed as `Scene::materials`.
    pub materials: Vec<RasterMaterialInputs>,
    /// I_amb^k of each punctual light, indexed as `Scene::punctual_lights` (X3D
    /// `ambientIntensity` times the light's colour, or an RGB triple).
    pub light_ambient: Vec<Vec3A>,
}

/// What only the rasterizer reads of a material.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RasterMaterialInputs {
    /// The ambient reflectance k_amb; `None` means "the diffuse colour".
    pub k_amb: Option<Vec3A>,
    /// `normal_map` / `bump_map`: the shading-normal perturbation.
    pub normal_map: Option<NormalMap>,
}

/// Where the lighting equation is evaluated (slide "Flat-, Gouraud- &
/// Phong-ShadingMethod"): `[raster] shading` and `--shading` (the `help` is
/// the command line's, in plainer words).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingMethod {
    /// Once per triangle, with the face normal, at the triangle's centroid.
    #[value(help = "Lit once per triangle with the face normal")]
    Flat,
    /// Once per vertex with the vertex normal; the result is interpolated.
    #[value(help = "Lit per vertex, colour interpolated")]
    Gouraud,
    /// Per pixel, with the interpolated (renormalized) normal.
    #[default]
    #[value(help = "Normal interpolated, lit per pixel")]
    Phong,
}

/// The specular term of the lighting equation: `[raster] model` and `--model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum LightingModel {
    /// k_s (x) I_s max(v.r, 0)^shi with r = 2(n.l)n - l.
    #[value(help = "Specular max(v.r, 0)^shi")]
    Phong,
    /// k_s (x) I_s max(n.h, 0)^shi with h = (l + v)/|l + v| (the slide's base equation).
    #[default]
    #[value(help = "Specular max(n.h, 0)^shi")]
    BlinnPhong,
}

/// What happens to a colour whose channels exceed 1 (slide "Mehrere
/// Lichtquellen": "an 1 clampen" or "anteilig skalieren").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputMode {
    /// Each channel is clamped to [0, 1] (hues may shift).
    #[default]
    Clamp,
    /// The colour is divided by its largest channel when that exceeds 1 (keeps the hue).
    Scale,
}

/// The validated `[raster]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterSettings {
    /// Adds a white point light of intensity 1 at the camera, without attenuation.
    pub headlight: bool,
    /// a_glob, the global ambient light.
    pub ambient: Vec3A,
    pub model: LightingModel,
    pub shading: ShadingMethod,
    pub output: OutputMode,
    /// Discard triangles whose front face (counter-clockwise winding) looks away.
    pub backface_culling: bool,
    /// Samples per pixel along each axis (1 = no anti-aliasing, n = n x n supersampling).
    pub supersampling: u32,
    /// Longitudinal segments of tessellated spheres (latitudinal: half of it).
    pub sphere_segments: u32,
    /// The radiometric reading of the equation (used by `rendeq compare`):
    /// the output is radiance comparable with the path tracer's direct light.
    /// Diffuse and ambient terms are divided by pi (k/pi is the Lambertian
    /// BRDF; I_amb reads as the irradiance of uniform surroundings), the
    /// specular term is the material's normalized glossy lobe times n.l (the
    /// path tracer's f_s cos(theta_i)), every term needs n.l > 0, and there is
    /// no output stage (no clamp, no scaling). See
    /// `crate::raster::lighting::SpecularTerm::radiometric`.
    pub radiometric: bool,
}

impl Default for RasterSettings {
    fn default() -> Self {
        Self {
            headlight: false,
            ambient: Vec3A::ZERO,
            model: LightingModel::default(),
            shading: ShadingMethod::default(),
            output: OutputMode::default(),
            backface_culling: false,
            supersampling: 1,
            sphere_segments: 48,
            radiometric: false,
        }
    }
}
