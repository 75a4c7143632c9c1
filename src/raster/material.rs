//! The rasterizer's view of a material: the inputs of the lecture's lighting
//! equation (k_diff, k_spec, shi, k_amb, m_em) plus optional maps.

use std::sync::Arc;

use glam::Vec3A;

use super::mipmap::MipMap;
use crate::bsdf::Bsdf;
use crate::bsdf::PhongModel;
use crate::material::Material;
use crate::scene::RasterMaterialInputs;

/// Material inputs of [`super::lighting`], derived from a scene [`Material`].
#[derive(Debug, Clone, PartialEq)]
pub struct RasterMaterial {
    pub kd: Vec3A,
    pub ks: Vec3A,
    pub shininess: f32,
    /// k_amb = m_amb; `None` follows the diffuse colour (after texturing).
    pub k_amb: Option<Vec3A>,
    pub m_em: Vec3A,
    /// Reflectance of the environment map (mirror term k_refl (x) env(r)), 0 = none.
    pub k_refl: Vec3A,
    /// Colour map, multiplied into kd (OpenGL's GL_MODULATE); its alpha makes
    /// the material transparent.
    pub color_map: Option<Arc<MipMap>>,
    /// Tangent-space normal map (also what a bump map becomes,
    /// [`MipMap::normal_map_from_height`]); used by Phong shading only.
    pub normal_map: Option<Arc<MipMap>>,
    /// The path tracer's glossy lobe for this material, which the radiometric
    /// mode evaluates; `None` (Lambert, or built by hand) follows `[raster] model`.
    pub brdf: Option<PhongModel>,
}

impl RasterMaterial {
    /// A plain material with the lecture's inputs and nothing else.
    pub fn new(kd: Vec3A, ks: Vec3A, shininess: f32) -> Self {
        Self {
            kd,
            ks,
            shininess,
            k_amb: None,
            m_em: Vec3A::ZERO,
            k_refl: Vec3A::ZERO,
            color_map: None,
            normal_map: None,
            brdf: None,
        }
    }

    /// Derives (kd, ks, shininess, k_amb, m_em) from a scene material and
    /// what only the rasterizer reads of it (k_amb, the normal map). The
    /// path tracer's energy limits do not apply here: the lecture's own
    /// exercise has kd + ks > 1.
    /// - Lambert: kd = albedo, ks = 0;
    /// - the Phong family (`phong`, `phong_classic`, `blinn_phong`,
    ///   `blinn_phong_classic`): kd, ks, shininess as given. The rasterizer
    ///   always uses the lecture's unnormalized terms; which specular term
    ///   (v.r or n.h) comes from `[raster] model`, not from the material type;
    /// - a diffuse texture becomes the colour map (mipmapped), multiplied into kd
    ///   as the path tracer does; its alpha makes the material transparent;
    /// - `normal_map` / `bump_map` become the tangent-space normal map.
    ///
    /// `k_refl` stays 0; [`super::RasterScene::from_scene`] sets it when the
    /// scene has an environment.
    pub(crate) fn from_material(
        m: &Material,
        inputs: &RasterMaterialInputs,
    ) -> anyhow::Result<Self> {
        // the lecture's model has constant k_spec and shininess: refuse
        // rather than draw the material without its maps
        anyhow::ensure!(
            m.specular_texture.is_none() && m.shininess_texture.is_none(),
            "material \"{}\": ks_texture and shininess_texture are read by the path tracer \
             only; the rasterizer (raster, compare) cannot draw them",
            m.name
        );
        anyhow::ensure!(
            !m.one_sided_scattering,
            "material \"{}\": one_sided_scattering (black from behind) is read by the path \
             tracer only; the rasterizer (raster, compare) cannot draw it",
            m.name
        );
        let (kd, ks, shininess, brdf) = match m.bsdf {
            Bsdf::Lambert(b) => (b.albedo, Vec3A::ZERO, 1.0, None),
            Bsdf::Phong(p) => (p.kd, p.ks, p.exponent, Some(p.model)),
        };
        let color_map = mipmapped(&m.diffuse_texture, |t| MipMap::from_texture(t), &m.name)?;
        let normal_map = mipmapped(&inputs.normal_map, MipMap::from_normal_map, &m.name)?;
        Ok(Self {
            k_amb: inputs.k_amb,
            m_em: m.emission,
            color_map,
            normal_map,
            brdf,
            ..Self::new(kd, ks, shininess)
        })
    }

    /// The shininess for [`super::lighting::light_terms`], `None` when k_spec = 0
    /// (the specular sum would be multiplied by zero, so it is skipped).
    #[inline]
    pub fn specular_exponent(&self) -> Option<f32> {
        (self.ks != Vec3A::ZERO).then_some(self.shininess)
    }

    /// True if the material needs the sorted, blended transparent pass.
    pub fn is_transparent(&self) -> bool {
        self.color_map.as_ref().is_some_and(|t| t.is_transparent())
    }
}

/// An optional scene map, mipmapped by `build`; errors name the material.
fn mipmapped<T>(
    map: &Option<T>,
    build: impl Fn(&T) -> anyhow::Result<MipMap>,
    material: &str,
) -> anyhow::Result<Option<Arc<MipMap>>> {
    map.as_ref()
        .map(|t| build(t).map(Arc::new))
        .transpose()
        .map_err(|e| anyhow::anyhow!("material \"{material}\": {e:#}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{PhongBrdf, PhongModel};
    use crate::texture::Texture;

    /// A material with a ks or shininess map is refused, not drawn with
    /// its constants: the lecture's model has no such maps.
    #[test]
    fn parameter_maps_the_rasterizer_cannot_draw_are_refused() {
        let map = std::sync::Arc::new(Texture::new(1, 1, vec![glam::Vec3::ONE]).unwrap());
        let m = Material {
            name: "glossy".into(),
            bsdf: Bsdf::Phong(PhongBrdf::new(
                Vec3A::splat(0.2),
                Vec3A::splat(0.5),
                20.0,
                PhongModel::Phong,
            )),
            diffuse_texture: None,
            specular_texture: None,
            shininess_texture: None,
            emission: Vec3A::ZERO,
            two_sided: false,
            one_sided_scattering: false,
        };
        let inputs = RasterMaterialInputs::default();
        assert!(RasterMaterial::from_material(&m, &inputs).is_ok());
        for m in [
            Material {
                specular_texture: Some(map.clone()),
                ..m.clone()
            },
            Material {
                shininess_texture: Some(map.clone()),
                ..m.clone()
            },
            Material {
                one_sided_scattering: true,
                ..m.clone()
            },
        ] {
            let e = RasterMaterial::from_material(&m, &inputs).unwrap_err();
            assert!(e.to_string().contains("\"glossy\""), "{e}");
        }
    }
}
