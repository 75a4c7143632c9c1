//! A material's normal perturbation, as the scene file gives it: a
//! tangent-space normal map (`normal_map`) or a height map for bump mapping
//! (`bump_map` with `bump_scale`). The rasterizer applies it per pixel in
//! Phong shading (`crate::raster::MipMap::from_normal_map`); the path
//! tracer does not read it.
//!
//! Tangent space follows the OpenGL convention ("+Y up", as glTF 2.0 and
//! Blender): x along +u (the tangent T), y along +v (the bitangent B, so
//! green points up the texture), z along the surface normal N.
//! - A normal-map texel c in [0, 1]^3, read linearly (not sRGB-decoded),
//!   encodes the unit normal n = normalize(2c - 1).
//! - A bump map's first channel (grey, or red) is a height h(u, v) in texture
//!   units, read linearly; the surface z = s h(u, v) over the unit uv square
//!   has the normal n = normalize(-s dh/du, -s dh/dv, 1) (Blinn 1978,
//!   "Simulation of wrinkled surfaces"), s = `bump_scale`.

use std::sync::Arc;

use anyhow::{Result, ensure};
use glam::{Vec3, Vec3A};

use crate::texture::Texture;

/// How a material perturbs its shading normal.
#[derive(Debug, Clone, PartialEq)]
pub enum NormalMap {
    /// Tangent-space normals, texels (n + 1)/2 (linear).
    Tangent(Arc<Texture>),
    /// Heights in the first channel (linear) and the scale s.
    Bump { height: Arc<Texture>, scale: f32 },
}

/// The unit tangent-space normal a normal-map texel encodes: normalize(2c - 1).
#[inline]
pub(crate) fn decode_tangent_normal(c: Vec3) -> Vec3A {
    (2.0 * Vec3A::from(c) - Vec3A::ONE).normalize_or(Vec3A::Z)
}

/// One 8-bit quantization step of 2c - 1: how far below the tangent plane a
/// stored normal may point through rounding alone, whichever way the encoder
/// rounded.
const QUANT_STEP: f32 = 2.0 / 255.0;

impl NormalMap {
    /// A tangent-space normal map. Every texel must encode a direction on the
    /// outer side of the surface: z = 2c_b - 1 >= 0 (up to rounding), and
    /// |2c - 1| >= 1/2 (a unit normal, or the mean of unit normals less than
    /// 120 degrees apart). An image that fails this is not a normal map: a
    /// grey height map, for instance, which belongs in `bump_map`.
    pub fn tangent(tex: Arc<Texture>) -> Result<Self> {
        for (i, &c) in tex.texels.iter().enumerate() {
            let d = 2.0 * c - Vec3::ONE;
            ensure!(
                d.z >= -QUANT_STEP && d.length() >= 0.5,
                "texel ({}, {}) = {c} encodes 2c - 1 = {d}, not a tangent-space normal \
                 (needs z >= 0 and length near 1); is it a height map (bump_map)?",
                i % tex.width as usize,
                i / tex.width as usize
            );
        }
        Ok(Self::Tangent(tex))
    }

    /// A bump map of at least 2 x 2 texels (its slopes are finite
    /// differences) with a finite scale.
    pub fn bump(height: Arc<Texture>, scale: f32) -> Result<Self> {
        ensure!(scale.is_finite(), "bump_scale must be finite, got {scale}");
        ensure!(
            height.width >= 2 && height.height >= 2,
            "a bump map needs at least 2x2 texels for its slopes, got {}x{}",
            height.width,
            height.height
        );
        Ok(Self::Bump { height, scale })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tex(texels: Vec<Vec3>) -> Arc<Texture> {
        Arc::new(Texture::new(texels.len() as u32, 1, texels).unwrap())
    }

    #[test]
    fn decoding_maps_half_to_zero_and_follows_green_up() {
        assert_eq!(decode_tangent_normal(Vec3::new(0.5, 0.5, 1.0)), Vec3A::Z);
        let n = decode_tangent_normal(Vec3::new(0.5, 0.8, 0.9));
        assert!((n - Vec3A::new(0.0, 0.6, 0.8)).length() < 1e-6, "{n}");
    }

    #[test]
    fn height_maps_and_inward_normals_are_not_normal_maps() {
        assert!(NormalMap::tangent(tex(vec![Vec3::new(0.5, 0.5, 1.0)])).is_ok());
        // 8-bit (128, 128, 128): 2c - 1 has length 0.007
        let grey = NormalMap::tangent(tex(vec![
            Vec3::new(0.5, 0.5, 1.0),
            Vec3::splat(128.0 / 255.0),
        ]));
        let e = grey.unwrap_err().to_string();
        assert!(e.contains("texel (1, 0)") && e.contains("bump_map"), "{e}");
        // pointing into the surface
        assert!(NormalMap::tangent(tex(vec![Vec3::new(0.5, 0.5, 0.2)])).is_err());
        // a texel in the tangent plane, rounded to 8 bits (blue 127), is accepted
        assert!(NormalMap::tangent(tex(vec![Vec3::new(1.0, 0.5, 127.0 / 255.0)])).is_ok());
    }

    #[test]
    fn bump_maps_need_2x2_texels_and_a_finite_scale() {
        let t = Arc::new(Texture::new(2, 2, vec![Vec3::ZERO; 4]).unwrap());
        assert!(NormalMap::bump(t.clone(), -2.0).is_ok());
        assert!(NormalMap::bump(t, f32::NAN).is_err());
        assert!(NormalMap::bump(tex(vec![Vec3::ZERO; 3]), 1.0).is_err());
    }
}
