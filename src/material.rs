//! Materials: a BSDF plus optional emission. A surface whose material emits is
//! an area light.

use glam::Vec3A;

use crate::bsdf::Bsdf;

#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    pub bsdf: Bsdf,
    /// Emitted radiance (linear RGB), zero for non-emitters.
    pub emission: Vec3A,
    /// Emit on both sides; otherwise only on the side the geometric normal points to.
    pub two_sided: bool,
    /// The rasterizer's ambient reflectance k_amb; `None` means "the diffuse
    /// colour" (the path tracer ignores it).
    pub k_amb: Option<Vec3A>,
}

impl Material {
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
