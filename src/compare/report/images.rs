//! The report's images in report order, each with a caption in plain words:
//! the main grid, then the light one part at a time, then the ambient terms.

use glam::DVec3;

use super::v3;
use crate::compare::analysis::{Metrics, lum};
use crate::compare::estimate::ImageEstimate;
use crate::compare::{Image, ImageKind};
use crate::falsecolor::robust_range;

/// The planes [`images`] turns into the report's images, grouped as the
/// report shows them.
pub(crate) struct ImageSet<'a> {
    pub metrics: &'a Metrics,
    pub main: MainImages,
    pub lights: LightImages,
    pub ambient: AmbientImages,
}

/// The eight images of the main grid.
pub(crate) struct MainImages {
    pub beauty: ImageEstimate,
    pub direct: ImageEstimate,
    pub indirect: ImageEstimate,
    pub(crate) raster_scene: Vec<DVec3>,
    pub(crate) raster_none: Vec<DVec3>,
    pub(crate) raster_fitted: Vec<DVec3>,
    /// The target minus the fitted ambient.
    pub residual: Vec<DVec3>,
    /// The path tracer's direct light minus the rasterizer's.
    pub shadows_missing: Vec<DVec3>,
}

/// Where the light comes from, one part at a time.
pub(crate) struct LightImages {
    /// Direct light without the environment (scenes with one).
    pub(crate) direct_local: Option<ImageEstimate>,
    pub target: ImageEstimate,
    pub emitted: ImageEstimate,
    pub raster_direct: Vec<DVec3>,
    /// Direct light of the centroid point lights (scenes with emitters).
    pub(crate) direct_point: Option<ImageEstimate>,
    pub hard_shadows: Option<Vec<DVec3>>,
    pub area_vs_point: Option<Vec<DVec3>>,
    pub direct_vpl: Option<ImageEstimate>,
    /// With VPLs: the full raster image and its direct light.
    pub raster_vpl: Option<(Vec<DVec3>, Vec<DVec3>)>,
}

/// The ambient terms and what they multiply.
pub(crate) struct AmbientImages {
    pub(crate) raster_regions: Vec<DVec3>,
    pub fitted: Vec<DVec3>,
    pub(crate) region: Vec<DVec3>,
    pub scene: Vec<DVec3>,
    pub k_amb: Vec<DVec3>,
}

/// The images in report order, with plain-words captions.
pub fn images(s: ImageSet) -> Vec<Image> {
    let text = Captions::of(s.metrics);
    // one scale for the three shadow maps, so that they read side by side
    let mut maps: Vec<&[DVec3]> = vec![&s.main.shadows_missing];
    maps.extend(s.lights.hard_shadows.as_deref());
    maps.extend(s.lights.area_vs_point.as_deref());
    let shadow_range = lum_range(&maps);
    let mut out = main_grid(s.main, &text, shadow_range);
    out.extend(light_parts(s.lights, s.metrics, &text, shadow_range));
    out.extend(ambient_terms(s.ambient));
    out
}

/// The phrases several captions share.
struct Captions {
    /// What the ambient target adds under a sky.
    sky: &'static str,
    /// What the scene's own ambient term is.
    scene_ambient: String,
    /// How the rasterizer stands in for area lights.
    stand_in: String,
    spp: u32,
    fitted_ambient: String,
}

impl Captions {
    fn of(m: &Metrics) -> Self {
        let sky = if m.environment {
            " plus the sky's direct light (the rasterizer has no diffuse sky light)"
        } else {
            ""
        };
        let scene_ambient = if m.scene_ambient == [0.0; 3] && !m.scene_light_ambients {
            "The scene sets no ambient term, so this equals the image without ambient.".to_string()
        } else {
            format!(
                "[raster] ambient = {}{}.",
                v3(m.scene_ambient),
                if m.scene_light_ambients {
                    ", plus the lights' own ambient terms"
                } else {
                    ""
                }
            )
        };
        let stand_in = if m.emitters.is_empty() {
            String::new()
        } else {
            " Area lights are point lights at their centroids (intensity L x A, cosine falloff)."
                .into()
        };
        Self {
            sky,
            scene_ambient,
            stand_in,
            spp: m.spp,
            fitted_ambient: v3(m.fitted_ambient.intensity),
        }
    }
}

impl Image {
    /// A path-traced image, with its variance.
    fn path_traced(
        stem: &'static str,
        title: &'static str,
        caption: String,
        e: ImageEstimate,
    ) -> Self {
        Self {
            stem,
            title,
            caption,
            kind: ImageKind::Radiance,
            rgb: e.mean,
            variance: Some(e.variance),
            range: 0.0,
            main: false,
        }
    }

    /// A rasterized (noiseless) radiance image.
    fn raster(stem: &'static str, title: &'static str, caption: String, rgb: Vec<DVec3>) -> Self {
        Self {
            stem,
            title,
            caption,
            kind: ImageKind::Radiance,
            rgb,
            variance: None,
            range: 0.0,
            main: false,
        }
    }

    /// A signed difference, in false colour saturated at +-`range`.
    fn signed(
        stem: &'static str,
        title: &'static str,
        caption: &str,
        rgb: Vec<DVec3>,
        range: f64,
    ) -> Self {
        Self {
            stem,
            title,
            caption: format!(
                "{caption} Luminance in false colour; the scale bar below runs from -{range:.3e} (blue) through 0 (white) to +{range:.3e} (red)."
            ),
            kind: ImageKind::Signed,
            rgb,
            variance: None,
            range,
            main: false,
        }
    }
}

fn lum_range(v: &[&[DVec3]]) -> f64 {
    let l: Vec<f64> = v.iter().flat_map(|p| p.iter().map(|c| lum(*c))).collect();
    robust_range(&l)
}

/// The eight images of the main grid.
fn main_grid(s: MainImages, text: &Captions, shadow_range: f64) -> Vec<Image> {
    let Captions {
        sky,
        scene_ambient,
        stand_in,
        ..
    } = text;
    let residual_range = lum_range(&[&s.residual]);
    let mut out = vec![
        Image::path_traced(
            "path_traced",
            "Path traced",
            format!(
                "The full solution of the rendering equation: every light path, {} samples per pixel.",
                text.spp
            ),
            s.beauty,
        ),
        Image::path_traced(
            "direct",
            "Direct light",
            "Light that came straight from a light source (or the sky) and bounced once towards the camera, with shadows and soft penumbras.".into(),
            s.direct,
        ),
        Image::path_traced(
            "indirect",
            "Indirect light",
            "Light that bounced off at least one other surface first: colour bleeding, light in the shadows. This is what the ambient term stands in for.".into(),
            s.indirect,
        ),
        Image::raster(
            "raster_ambient_scene",
            "Raster, scene's ambient",
            format!("The rasterizer (radiometric mode) with the scene's own ambient term. {scene_ambient}{stand_in}"),
            s.raster_scene,
        ),
        Image::raster(
            "raster_no_ambient",
            "Raster, no ambient",
            format!("Local lighting alone: whatever no light reaches directly is black, and nothing casts a shadow.{stand_in}"),
            s.raster_none,
        ),
        Image::raster(
            "raster_ambient_fitted",
            "Raster, fitted ambient",
            format!(
                "Local lighting plus the one constant ambient that best explains the path-traced indirect light{sky}: I_amb = {} (least squares over all surface pixels).",
                text.fitted_ambient
            ),
            s.raster_fitted,
        ),
        Image::signed(
            "residual",
            "Residual of the fitted ambient",
            &format!("What the path tracer's indirect light{sky} has beyond the fitted ambient. Red: the ambient is too dark there (light bounces in, e.g. colour bleeding); blue: it is too bright (corners and crevices that little light reaches)."),
            s.residual,
            residual_range,
        ),
        Image::signed(
            "shadows_missing",
            "Shadows missing",
            "Path-traced direct light minus the rasterizer's direct light. Blue: the rasterizer lights what is in shadow; red: the path tracer has more direct light (the extent of an area light).",
            s.shadows_missing,
            shadow_range,
        ),
    ];
    for i in &mut out {
        i.main = true;
    }
    out
}

/// The light one part at a time: the sky's share, the target, emission,
/// the rasterizer's direct light against point lights and VPLs.
fn light_parts(s: LightImages, m: &Metrics, text: &Captions, shadow_range: f64) -> Vec<Image> {
    let sky = text.sky;
    let mut out = Vec::new();
    if let Some(d) = s.direct_local {
        out.push(Image::path_traced(
            "direct_local",
            "Direct light without the sky",
            "The direct light of the scene's lights alone: the path tracer without the environment.".into(),
            d,
        ));
    }
    out.push(Image::path_traced(
        "ambient_target",
        "What the ambient must fake",
        format!("The path tracer's indirect light{sky}: the light local lighting cannot compute."),
        s.target,
    ));
    out.push(Image::path_traced(
        "emitted",
        "Emitted light",
        "Light sources (and the sky) seen directly by the camera.".into(),
        s.emitted,
    ));
    out.push(Image::raster(
        "raster_direct",
        "Raster, direct light only",
        "The rasterizer's direct light (no emission, no ambient, no sky): what its local lighting computes.".into(),
        s.raster_direct,
    ));
    if let Some(d) = s.direct_point {
        out.push(Image::path_traced(
            "direct_point_light",
            "Path traced, point light",
            format!("The path tracer's direct light with each area light replaced by the rasterizer's point light: hard shadows, no penumbra ({} samples per pixel).", m.delta_light_spp),
            d,
        ));
    }
    if let Some(d) = s.hard_shadows {
        out.push(Image::signed(
            "hard_shadows",
            "Only the shadows",
            "Point-light direct light with shadows minus the rasterizer's (the same point light without): exactly the shadows local lighting leaves out.",
            d,
            shadow_range,
        ));
    }
    if let Some(d) = s.area_vs_point {
        out.push(Image::signed(
            "area_vs_point",
            "Area light vs point light",
            "The area light's direct light minus its point stand-in's, both with shadows: soft penumbras and the light's extent, which a point light cannot have.",
            d,
            shadow_range,
        ));
    }
    let n = m.vpls.unwrap_or(0);
    if let Some(d) = s.direct_vpl {
        out.push(Image::path_traced(
            "direct_vpl",
            "Path traced, VPLs",
            format!(
                "The path tracer's direct light with each area light replaced by {n} virtual point lights: many hard shadows approach the penumbra."
            ),
            d,
        ));
    }
    if let Some((full, direct)) = s.raster_vpl {
        out.push(Image::raster(
            "raster_vpl",
            "Raster, VPLs",
            format!("Local lighting with {n} virtual point lights per area light, no ambient: smoother light, still no shadows."),
            full,
        ));
        out.push(Image::raster(
            "raster_vpl_direct",
            "Raster, VPLs, direct only",
            format!("The rasterizer's direct light from {n} virtual point lights per area light."),
            direct,
        ));
    }
    out
}

/// The ambient terms alone, and the reflectance they multiply.
fn ambient_terms(s: AmbientImages) -> Vec<Image> {
    vec![
        Image::raster(
            "raster_ambient_regions",
            "Raster, ambient per object",
            "Local lighting plus one fitted ambient per object: better than one constant, but still flat within each object.".into(),
            s.raster_regions,
        ),
        Image::raster(
            "ambient_fitted",
            "Fitted ambient term",
            "The fitted ambient term alone, k_amb/pi x I_amb: the constant light it adds everywhere."
                .into(),
            s.fitted,
        ),
        Image::raster(
            "ambient_regions",
            "Ambient per object",
            "The per-object ambient terms alone.".into(),
            s.region,
        ),
        Image::raster(
            "ambient_scene",
            "Scene's ambient term",
            "The scene's own ambient term alone.".into(),
            s.scene,
        ),
        Image {
            stem: "k_amb",
            title: "Ambient reflectance",
            caption:
                "k_amb, the reflectance the ambient term multiplies (shown as is, not exposed)."
                    .into(),
            kind: ImageKind::Reflectance,
            rgb: s.k_amb,
            variance: None,
            range: 0.0,
            main: false,
        },
    ]
}
