//! The ambient of per-object intensities in pixels that several objects
//! cover. A raster pixel is the mean of its n x n samples, which may see
//! different objects (a silhouette, a crease), so its ambient under one
//! intensity I_o per object o is the mean over its samples s of
//! k_amb(s)/pi (x) I_o(s), a mean of the covered objects' own values. The
//! pixel's mixed k_amb times the intensity of the object its centre sees
//! would instead give a wall's reflectance the sphere's intensity: a bright
//! or dark ring along every silhouette.
//!
//! By linearity the mean is sum_o K_o (x) I_o, where K_o is the k_amb image
//! drawn with every other object's k_amb set to zero. Those objects are still
//! drawn, so they hide what lies behind them and blend as before: the K_o of a
//! pixel add up to its k_amb.

use glam::{DVec3, Vec3A};

use crate::raster::{RasterMaterial, RasterScene};

/// sum_o K_o (x) `intensity(o)` over the objects (meshes) of `base`, where
/// `k_over_pi(scene)` draws the k_amb / pi image of a raster scene (`pixels`
/// pixels). One frame per object.
pub(crate) fn ambient_by_object(
    base: &RasterScene,
    pixels: usize,
    intensity: impl Fn(usize) -> DVec3,
    k_over_pi: impl Fn(&RasterScene) -> Vec<DVec3>,
) -> Vec<DVec3> {
    // every material twice: as it is, then without ambient reflectance
    let mut rs = base.clone();
    let dark = base.materials.len() as u32;
    rs.materials
        .extend(base.materials.iter().map(|m| RasterMaterial {
            k_amb: Some(Vec3A::ZERO),
            ..m.clone()
        }));
    rs.meshes.iter_mut().for_each(|m| m.material += dark);
    let mut sum = vec![DVec3::ZERO; pixels];
    for o in 0..rs.meshes.len() {
        rs.meshes[o].material -= dark;
        let k = k_over_pi(&rs);
        rs.meshes[o].material += dark;
        let i = intensity(o);
        sum.iter_mut().zip(k).for_each(|(s, k)| *s += k * i);
    }
    sum
}
