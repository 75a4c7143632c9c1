//! Materials: a BSDF plus optional emission. A surface whose material emits is
//! an area light.

use std::sync::Arc;

use glam::{Vec2, Vec3A};

use crate::bsdf::{Bsdf, TextureValues};
use crate::texture::Texture;

#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    /// The BSDF; with a diffuse texture, its diffuse colour is the constant factor.
    pub bsdf: Bsdf,
    /// `albedo_texture` / `kd_texture` / MTL `map_Kd`: the diffuse colour at a
    /// hit is the texture at its uv times the BSDF's diffuse colour. Its alpha
    /// (the image's, or `alpha_texture` / MTL `map_d`) is the rasterizer's
    /// transparency; the path tracer ignores it.
    pub diffuse_texture: Option<Arc<Texture>>,
    /// `ks_texture`: the specular colour at a hit is the texture at its uv
    /// times the BSDF's (Phong family; path tracer only).
    pub(crate) specular_texture: Option<Arc<Texture>>,
    /// `shininess_texture` (read linearly): the exponent at a hit is the
    /// texture's first channel at its uv times the BSDF's (Phong family;
    /// path tracer only).
    pub(crate) shininess_texture: Option<Arc<Texture>>,
    /// Emitted radiance (linear RGB), zero for non-emitters.
    pub emission: Vec3A,
    /// Emit on both sides; otherwise only on the side the geometric normal points to.
    pub two_sided: bool,
    /// Scatter only on the front, the side the shading normal points to:
    /// seen from behind the surface is black and ends the path (Mitsuba 3's
    /// `diffuse`, which `twosided` wraps). Otherwise it scatters on both sides.
    pub one_sided_scattering: bool,
}

impl Material {
    /// The BSDF at a surface point with texture coordinates `uv`: the
    /// model's parameters times the textures' values there (no allocation:
    /// a copy of the BSDF, pbrt-v4's `Material::GetBxDF`).
    #[inline]
    pub fn bsdf_at(&self, uv: Vec2) -> Bsdf {
        if self.diffuse_texture.is_none()
            && self.specular_texture.is_none()
            && self.shininess_texture.is_none()
        {
            return self.bsdf;
        }
        self.bsdf.textured(&TextureValues {
            diffuse: self.diffuse_texture.as_ref().map(|t| t.lookup_uv(uv)),
            specular: self.specular_texture.as_ref().map(|t| t.lookup_uv(uv)),
            exponent: self.shininess_texture.as_ref().map(|t| t.lookup_uv(uv).x),
        })
    }

    #[inline]
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}
