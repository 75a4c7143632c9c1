//! The software rasterizer: the real-time local lighting pipeline of the
//! lecture (flat, Gouraud and Phong shading of the Phong / Blinn-Phong
//! lighting equation with ambient, distance attenuation, spot lights and a
//! headlight; textures, normal and bump maps, environment mapping), reading
//! the same scenes as the path tracer so the two can be compared.
//!
//! Data flows one way: [`crate::scene::Scene`] -> [`RasterScene`] (meshes,
//! spheres tessellated, [`RasterMaterial`]s) -> [`rasterize`] -> [`RasterImage`].

pub mod area_lights;
mod attributes;
pub(crate) mod clip;
mod environment;
mod fragment;
pub(crate) mod geometry;
pub mod lighting;
pub(crate) mod material;
pub(crate) mod mipmap;
pub(crate) mod pipeline;
mod scene;
mod setup;
mod tiles;
mod vertex;

pub use crate::scene::raster_inputs::{LightingModel, OutputMode, RasterSettings, ShadingMethod};
pub use environment::{EnvLookup, no_environment};
pub use geometry::RasterMesh;
pub use lighting::RasterLight;
pub use material::RasterMaterial;
pub use mipmap::MipMap;
pub use pipeline::{DrawOptions, RasterImage, rasterize};
pub use scene::RasterScene;
pub use vertex::normal_matrix;

/// The rasterizer's view of `scene`: its lights, plus each emissive shape as
/// a point light at its centroid when `area_lights_as_points` (as `rendeq
/// compare` stands them in; the local lighting model knows no area lights).
pub fn raster_scene(
    scene: &crate::scene::Scene,
    area_lights_as_points: bool,
) -> anyhow::Result<RasterScene> {
    let mut rs = RasterScene::from_scene(scene)?;
    if area_lights_as_points {
        let stand_ins = area_lights::proxy_lights(&area_lights::emitters(scene), None);
        rs.lights
            .extend(stand_ins.into_iter().map(RasterLight::from));
    }
    Ok(rs)
}

/// One frame of `rs` through `scene`'s camera with its `[raster]` settings,
/// on `threads` workers; environment mapping looks up the path tracer's
/// `[environment]`, if any.
pub fn rasterize_frame(
    rs: &RasterScene,
    scene: &crate::scene::Scene,
    threads: Option<usize>,
) -> anyhow::Result<RasterImage> {
    let s = &scene.raster.settings;
    anyhow::ensure!(
        (1..=16).contains(&s.supersampling),
        "supersampling must be in 1..=16 (samples per axis), got {}",
        s.supersampling
    );
    let opts = DrawOptions::default();
    crate::parallel::with_threads(threads, || match &scene.environment {
        Some(env) => rasterize(rs, &scene.camera, env.as_ref(), &opts),
        None => rasterize(rs, &scene.camera, &no_environment, &opts),
    })
}
