//! The energy check of Phong-family materials, from the scene file and from
//! MTL files alike.

use std::sync::Arc;

use anyhow::{Result, ensure};
use glam::Vec3A;

use crate::bsdf::PhongModel;
use crate::bsdf::albedo::{max_directional_albedo, max_glossy_albedo};
use crate::texture::Texture;

/// Checks that a Phong-family material reflects at most the light it
/// receives: its largest directional albedo kd + ks max a_s
/// ([`crate::bsdf::albedo`]) must be <= 1 per channel, with `kd` and `ks`
/// the largest colours its textures give and `shininess` the smallest
/// exponent (a_s falls as n grows). For the normalized models max a_s = 1,
/// so this is kd + ks <= 1; the classic ones reflect up to 2 pi / (n + 1)
/// and 8 pi (1 - 2^(-(n+2)/2)) / (n + 2) times ks. With textures the check
/// is conservative: maps whose largest values fall at different points
/// are judged by the sum of their maxima.
pub(super) fn check_energy(
    kd: Vec3A,
    ks: Vec3A,
    shininess: f32,
    model: PhongModel,
    allow_gain: bool,
    names: [&str; 2],
) -> Result<()> {
    let albedo = max_directional_albedo(kd, ks, shininess, model);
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

/// The largest value of each channel `tex` gives (1 without a texture): what
/// a texture can multiply a constant by.
pub(super) fn texture_max(tex: &Option<Arc<Texture>>) -> Vec3A {
    tex.as_ref().map_or(Vec3A::ONE, |t| t.max_value())
}
