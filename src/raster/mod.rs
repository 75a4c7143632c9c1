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
