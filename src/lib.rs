//! rendeq: a physically based CPU path tracer that checks the rendering
//! equation, and a classic local-lighting rasterizer
//! to compare against it.
//!
//! Data flows one way: scene file ([`scene::file`]) -> [`scene::Scene`] ->
//! [`accel::Accel`] + [`light::LightSet`] -> [`integrator`] -> [`film::Film`] ->
//! [`image_io`] (EXR, PNG).

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod bench;
pub(crate) mod bilinear_distribution;
pub mod bsdf;
pub mod bundled;
pub mod camera;
pub mod color;
pub mod compare;
pub(crate) mod distribution;
pub mod export;
pub(crate) mod falsecolor;
pub mod film;
pub mod filter;
pub mod flip;
pub mod frame;
pub mod image_io;
pub mod integrator;
pub mod light;
pub mod material;
pub mod metrics;
pub mod normal_map;
pub mod parallel;
pub(crate) mod plot;
pub mod prepared;
pub(crate) mod progress;
pub mod provenance;
pub mod raster;
pub mod render;
pub mod render_state;
pub mod repro_sum;
pub mod sampler;
pub mod scene;
pub mod settings;
pub mod shape;
pub mod texture;
pub mod validate;
pub mod warp;
