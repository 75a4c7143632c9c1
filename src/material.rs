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
    /// Emitted radiance (linear RGB), zero for non-emitters.
    pub emission: Vec3A,
    /// Emit on both sides; otherwise only on the side the geometric normal points to.
    pub two_sided: bool,
}

impl Material {
    /// The BSDF at a surface point with texture coordinates `uv` (no allocation:
    /// a copy of the BSDF with the texture looked up).
    #[inline]
    pub fn bsdf_at(&self, uv: Vec2) -> Bsdf {
        match &self.diffuse_texture {
            None => self.bsdf,
            Some(t) => self.bsdf.textured(&TextureValues {
                diffuse: Some(t.lookup_uv(uv)),
                ..TextureValues::default()
            }),
        }
    }

    #[inline]
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// Radiance emitted towards `wo` from a surface with geometric normal `ng`.
    #[inline]
    pub fn emitted(&self, ng: Vec3A, wo: Vec3A) -> Vec3A {
        if self.two_sided || ng.dot(wo) > 0.0 {
            self.emission
        } else {
            Vec3A::ZERO
        }
    }
}
