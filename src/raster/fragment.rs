//! The fragment stage: I_ges at one sample, with per-pixel lighting (Phong
//! shading) or the interpolated vertex (Gouraud) or face (flat) lighting,
//! textures, normal maps and environment mapping.

use glam::{Vec2, Vec3A, Vec4};

use super::attributes::{AMB, DIF, N, P, SPE, T, UV, get3};
use super::environment::EnvLookup;
use super::lighting::LitTerms;
use super::material::RasterMaterial;
use super::pipeline::DrawState;
use super::setup::SetupTri;
use crate::scene::raster_inputs::ShadingMethod;

impl<E: EnvLookup> DrawState<'_, E> {
    /// The fragment stage: I_ges at one sample, and the fragment's alpha.
    #[inline]
    pub(super) fn shade<const A: usize>(
        &self,
        t: &SetupTri<A>,
        m: &RasterMaterial,
        a: &[f32; A],
        (duv_dx, duv_dy): (Vec2, Vec2),
    ) -> (Vec3A, f32) {
        let s = &self.settings;
        let uv = Vec2::new(a[UV], a[UV + 1]);
        let (kd, alpha) = match &m.color_map {
            Some(tex) => {
                let c = tex.trilinear(uv, duv_dx, duv_dy);
                (m.kd * Vec3A::from(c.truncate()), c.w)
            }
            None => (m.kd, 1.0),
        };
        let k_amb = m.k_amb.unwrap_or(kd);
        let p = get3(a, P);
        let v = (-p).normalize_or_zero();
        let (terms, n) = match s.shading {
            ShadingMethod::Flat => (t.face_terms, t.face_n),
            ShadingMethod::Gouraud => {
                let terms = LitTerms {
                    ambient: get3(a, AMB),
                    diffuse: get3(a, DIF),
                    specular: get3(a, SPE),
                };
                (terms, t.sign * get3(a, N).normalize_or_zero())
            }
            ShadingMethod::Phong => {
                let mut n = get3(a, N).normalize_or_zero();
                if let Some(map) = &m.normal_map {
                    n = perturb(
                        n,
                        Vec4::from_slice(&a[T..T + 4]),
                        map.trilinear(uv, duv_dx, duv_dy),
                    );
                }
                let n = t.sign * n;
                (self.terms(p, n, v, t.material), n)
            }
        };
        let mut c = terms.combine(kd, m.ks, k_amb, m.m_em);
        if m.k_refl != Vec3A::ZERO {
            // mirror direction of the view vector about n, looked up in world space
            let r = 2.0 * n.dot(v) * n - v;
            let dir = self.eye_to_world.transform_vector3a(r).normalize_or_zero();
            c += m.k_refl * self.env.radiance(dir);
        }
        (c, alpha)
    }
}

/// Normal mapping: the tangent-space normal `tex` (xyz) carried to eye space
/// by the TBN frame built from the interpolated normal and tangent (T made
/// perpendicular to N, B = w (N x T)); the lecture's M = [T B N]^T maps the
/// other way, so lighting in eye space with this normal equals lighting in
/// tangent space.
#[inline]
fn perturb(n: Vec3A, tangent: Vec4, tex: Vec4) -> Vec3A {
    let t = Vec3A::from(tangent.truncate());
    let t = (t - n * n.dot(t)).normalize_or_zero();
    if t == Vec3A::ZERO {
        return n;
    }
    let b = if tangent.w < 0.0 {
        -n.cross(t)
    } else {
        n.cross(t)
    };
    (t * tex.x + b * tex.y + n * tex.z).normalize_or(n)
}
