//! The lecture's local lighting equation (slide "Mehrere Lichtquellen", the
//! OpenGL fixed-function form; `docs/theory/local-lighting.md` cites the
//! lecture and sets out its conventions):
//!
//!   I_ges = m_em + a_glob (x) m_amb + sum_k d^k c_spot^k (I_amb^k + I_diff^k + I_spec^k)
//!
//! with, for light k of ambient intensity L_amb^k and intensity L^k (its
//! `color * intensity`, used for L_diff^k and L_spec^k alike):
//!
//!   I_amb^k  = k_amb (x) L_amb^k
//!   I_diff^k = k_diff (x) L^k max(n.l, 0)
//!   I_spec^k = k_spec (x) L^k max(n.h, 0)^shi,  h = (l + v)/|l + v|   (Blinn-Phong)
//!            = k_spec (x) L^k max(v.r, 0)^shi,  r = 2(n.l)n - l        (Phong)
//!
//! d^k = 1/(sc + sl r + sq r^2) for positional lights, 1 for directional ones;
//! c_spot^k the spot ramp ([`crate::light::punctual::spot_multiplier`]); m_amb = k_amb.
//! All vectors are unit vectors in eye space; (x) is the component-wise product.
//!
//! As on the slide, the specular term is not gated by n.l > 0 (OpenGL's
//! fixed-function pipeline multiplies it by f = [n.l > 0]; X3D does not).
//!
//! Because (x) distributes over the sum, the equation factors into light-side
//! sums that do not depend on k_amb, k_diff, k_spec ([`LitTerms`]); Gouraud
//! shading interpolates those, so a texture can still modulate k_diff per pixel.

use glam::Vec3A;

use std::f32::consts::FRAC_1_PI;

use super::material::RasterMaterial;
use crate::bsdf::PhongModel;
use crate::light::punctual::PunctualLight;
use crate::scene::raster_inputs::{LightingModel, OutputMode, RasterSettings};

/// A punctual light as the lecture's equation sees it: the light (its
/// I_diff^k = I_spec^k and position or direction) and its ambient
/// intensity I_amb^k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterLight {
    pub light: PunctualLight,
    pub ambient: Vec3A,
}

impl From<PunctualLight> for RasterLight {
    /// The light without an ambient contribution.
    fn from(light: PunctualLight) -> Self {
        Self {
            light,
            ambient: Vec3A::ZERO,
        }
    }
}

impl RasterLight {
    /// The same light carried by `m` (see [`PunctualLight::transformed`]).
    pub fn transformed(&self, m: &glam::Affine3A) -> Self {
        Self {
            light: self.light.transformed(m),
            ..*self
        }
    }
}

/// The material side of the lighting equation, as plain values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceInputs {
    pub kd: Vec3A,
    pub ks: Vec3A,
    pub shininess: f32,
    /// k_amb = m_amb.
    pub k_amb: Vec3A,
    pub m_em: Vec3A,
}

/// The light-side sums of the equation at one point:
/// I_ges = m_em + k_amb (x) ambient + k_diff (x) diffuse + k_spec (x) specular.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LitTerms {
    /// a_glob + sum_k d^k c_spot^k L_amb^k.
    pub ambient: Vec3A,
    /// sum_k d^k c_spot^k L^k max(n.l, 0).
    pub diffuse: Vec3A,
    /// sum_k d^k c_spot^k L^k max(n.h, 0)^shi (or max(v.r, 0)^shi).
    pub specular: Vec3A,
}

impl LitTerms {
    /// The full colour I_ges for the given material values.
    #[inline]
    pub fn combine(&self, kd: Vec3A, ks: Vec3A, k_amb: Vec3A, m_em: Vec3A) -> Vec3A {
        m_em + k_amb * self.ambient + kd * self.diffuse + ks * self.specular
    }
}

/// The specular term of the equation: `scale * lobe^shininess`, with lobe =
/// max(n.h, 0) or max(v.r, 0), optionally times max(n.l, 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpecularTerm {
    /// n.h (Blinn-Phong) instead of v.r (Phong).
    pub(crate) half_vector: bool,
    pub shininess: f32,
    /// 1 for the lecture's term; the BRDF normalization in radiometric mode.
    pub scale: f32,
    /// Multiply by max(n.l, 0) (a normalized BRDF times the cosine).
    pub cosine: bool,
}

impl SpecularTerm {
    /// The lecture's term k_s max(n.h, 0)^shi or k_s max(v.r, 0)^shi.
    pub fn lecture(model: LightingModel, shininess: f32) -> Self {
        Self {
            half_vector: model == LightingModel::BlinnPhong,
            shininess,
            scale: 1.0,
            cosine: false,
        }
    }

    /// The path tracer's glossy lobe times the cosine, f_s cos(theta_i) / k_s
    /// ([`crate::bsdf::phong`]): C(n) lobe^n n.l for the normalized models (C(n) =
    /// (n+2)/(2 pi) for Phong, Giesen's factor for Blinn-Phong), and lobe^n
    /// for the classic ones, whose BRDF is the lecture's term divided by
    /// cos(theta_i).
    pub fn radiometric(model: PhongModel, shininess: f32) -> Self {
        Self {
            half_vector: matches!(
                model,
                PhongModel::BlinnPhong | PhongModel::BlinnPhongClassic
            ),
            shininess,
            scale: model.normalization(shininess),
            cosine: model.is_physical(),
        }
    }

    /// The term a material gets under `settings` (`None` for k_spec = 0, which
    /// skips the specular sum). In radiometric mode the lobe is the
    /// material's path-tracer BRDF, or the normalized model matching
    /// `[raster] model` for materials without one.
    pub(crate) fn for_material(m: &RasterMaterial, settings: &RasterSettings) -> Option<Self> {
        if m.ks == Vec3A::ZERO {
            return None;
        }
        Some(if settings.radiometric {
            let model = m.brdf.unwrap_or(match settings.model {
                LightingModel::Phong => PhongModel::Phong,
                LightingModel::BlinnPhong => PhongModel::BlinnPhong,
            });
            Self::radiometric(model, m.shininess)
        } else {
            Self::lecture(settings.model, m.shininess)
        })
    }
}

/// Evaluates the light-side sums at eye-space point `p` with unit normal `n`
/// and unit direction to the viewer `v`. `lights` are in the same space as `p`.
/// `shininess` is shi; `None` skips the specular sum (for k_spec = 0).
#[inline]
pub fn light_terms(
    p: Vec3A,
    n: Vec3A,
    v: Vec3A,
    lights: &[RasterLight],
    a_glob: Vec3A,
    model: LightingModel,
    shininess: Option<f32>,
) -> LitTerms {
    let spec = shininess.map(|shi| SpecularTerm::lecture(model, shi));
    light_terms_with(p, n, v, lights, a_glob, spec, false)
}

/// [`light_terms`] with any specular term, in the lecture's units or (with
/// `radiometric`) as radiance: then the diffuse and ambient sums are divided by
/// pi and a light adds nothing where n.l <= 0, as for a BRDF, so that
/// `k_diff (x) diffuse + k_spec (x) specular` is sum_k f(v, l_k) E_k cos(theta_k),
/// the path tracer's unshadowed direct light from punctual lights.
#[inline]
pub(crate) fn light_terms_with(
    p: Vec3A,
    n: Vec3A,
    v: Vec3A,
    lights: &[RasterLight],
    a_glob: Vec3A,
    spec: Option<SpecularTerm>,
    radiometric: bool,
) -> LitTerms {
    let mut t = LitTerms {
        ambient: a_glob,
        ..Default::default()
    };
    for RasterLight { light, ambient } in lights {
        let Some(inc) = light.incidence(p) else {
            continue;
        };
        let l = inc.l;
        let n_dot_l = n.dot(l);
        let f = inc.factor; // d^k c_spot^k
        t.ambient += f * *ambient;
        if radiometric && n_dot_l <= 0.0 {
            continue;
        }
        let s = match spec {
            None => 0.0,
            Some(sp) => {
                let lobe = if sp.half_vector {
                    n.dot((l + v).normalize_or_zero())
                } else {
                    v.dot(2.0 * n_dot_l * n - l)
                };
                let cos = if sp.cosine { n_dot_l.max(0.0) } else { 1.0 };
                // the path tracer's lobe is 0 for lobe <= 0 even at shi = 0; the
                // lecture's max(lobe, 0)^0 is 1
                let lobe = if radiometric && lobe <= 0.0 {
                    0.0
                } else {
                    lobe.max(0.0).powf(sp.shininess)
                };
                sp.scale * lobe * cos
            }
        };
        t.diffuse += (f * n_dot_l.max(0.0)) * light.intensity;
        t.specular += (f * s) * light.intensity;
    }
    if radiometric {
        t.ambient *= FRAC_1_PI;
        t.diffuse *= FRAC_1_PI;
    }
    t
}

/// The whole equation: I_ges at `p` for the material values `m`.
#[inline]
pub fn lighting(
    p: Vec3A,
    n: Vec3A,
    v: Vec3A,
    lights: &[RasterLight],
    a_glob: Vec3A,
    model: LightingModel,
    m: &SurfaceInputs,
) -> Vec3A {
    light_terms(p, n, v, lights, a_glob, model, Some(m.shininess))
        .combine(m.kd, m.ks, m.k_amb, m.m_em)
}

/// The output stage for sums above 1 (slide "Mehrere Lichtquellen": clamp to 1,
/// or scale proportionally). Negative channels (never produced by the
/// equation) are clamped to 0 in both modes.
#[inline]
pub(crate) fn output_color(c: Vec3A, mode: OutputMode) -> Vec3A {
    let c = c.max(Vec3A::ZERO);
    match mode {
        OutputMode::Clamp => c.min(Vec3A::ONE),
        OutputMode::Scale => {
            let m = c.max_element();
            if m > 1.0 { c / m } else { c }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::punctual::PunctualKind;
    use std::f32::consts::PI;

    /// The headlight of the slide "Headlight": a white point light at the eye
    /// without attenuation, so l = v.
    fn headlight_at(eye: Vec3A) -> RasterLight {
        RasterLight::from(PunctualLight {
            kind: PunctualKind::Point {
                position: eye,
                attenuation: [1.0, 0.0, 0.0],
            },
            intensity: Vec3A::ONE,
        })
    }

    /// Übungsaufgabe 3 of the lecture: c = (0.1824, 0.3624, 0.5424).
    #[test]
    fn lecture_exercise_3() {
        let (a, b, c) = (Vec3A::X, Vec3A::Y, Vec3A::ZERO);
        let n = (a - c).cross(b - c).normalize();
        assert_eq!(n, Vec3A::Z);
        let v = Vec3A::new(0.8, 0.0, 0.6);
        let p = (a + b + c) / 3.0;
        let m = SurfaceInputs {
            kd: Vec3A::new(0.3, 0.6, 0.9),
            ks: Vec3A::splat(0.4),
            shininess: 10.0,
            k_amb: Vec3A::new(0.3, 0.6, 0.9),
            m_em: Vec3A::ZERO,
        };
        let lights = [headlight_at(p + 7.0 * v)];
        let got = lighting(p, n, v, &lights, Vec3A::ZERO, LightingModel::BlinnPhong, &m);
        let want = Vec3A::new(0.1824, 0.3624, 0.5424);
        assert!((got - want).abs().max_element() < 1e-4, "{got} vs {want}");
        // with l = v, Phong's r = 2(n.l)n - l gives v.r = 2(n.v)^2 - 1 = -0.28 < 0: no highlight
        let phong = lighting(p, n, v, &lights, Vec3A::ZERO, LightingModel::Phong, &m);
        assert!((phong - Vec3A::new(0.18, 0.36, 0.54)).abs().max_element() < 1e-5);
    }

    #[test]
    fn ambient_terms_attenuation_and_emission() {
        let p = Vec3A::ZERO;
        let light = RasterLight {
            light: PunctualLight {
                kind: PunctualKind::Point {
                    position: Vec3A::new(0.0, 0.0, 2.0),
                    attenuation: [0.0, 0.0, 1.0],
                },
                intensity: Vec3A::splat(4.0),
            },
            ambient: Vec3A::new(0.4, 0.0, 0.0),
        };
        let m = SurfaceInputs {
            kd: Vec3A::splat(0.5),
            ks: Vec3A::ZERO,
            shininess: 1.0,
            k_amb: Vec3A::new(1.0, 0.5, 0.25),
            m_em: Vec3A::new(0.0, 0.0, 0.1),
        };
        let a_glob = Vec3A::splat(0.2);
        let got = lighting(
            p,
            Vec3A::Z,
            Vec3A::Z,
            &[light],
            a_glob,
            LightingModel::BlinnPhong,
            &m,
        );
        // d = 1/4: m_em + a_glob k_amb + d (k_amb L_amb + kd L n.l)
        let want = m.m_em + a_glob * m.k_amb + 0.25 * (m.k_amb * light.ambient + 0.5 * 4.0);
        assert!((got - want).abs().max_element() < 1e-6, "{got} vs {want}");
    }

    #[test]
    fn phong_and_blinn_phong_peak_at_the_mirror_direction() {
        let l = Vec3A::new(1.0, 0.0, 1.0).normalize();
        let v = Vec3A::new(-1.0, 0.0, 1.0).normalize();
        let light = RasterLight {
            light: PunctualLight {
                kind: PunctualKind::Directional { direction: -l },
                intensity: Vec3A::ONE,
            },
            ambient: Vec3A::ZERO,
        };
        for model in [LightingModel::Phong, LightingModel::BlinnPhong] {
            let t = light_terms(
                Vec3A::ZERO,
                Vec3A::Z,
                v,
                &[light],
                Vec3A::ZERO,
                model,
                Some(50.0),
            );
            assert!((t.specular - Vec3A::ONE).abs().max_element() < 1e-5);
            assert!((t.diffuse - Vec3A::splat(l.z)).abs().max_element() < 1e-6);
        }
    }

    /// In radiometric mode, k_d (x) diffuse + k_s (x) specular for a directional
    /// light of irradiance E is f(v, l) E cos(theta_l) with the path tracer's
    /// BRDF, for all four Phong-family models, and nothing below the horizon.
    #[test]
    fn radiometric_terms_are_the_path_tracers_brdf_times_the_cosine() {
        use crate::bsdf::{BsdfModel, PhongBrdf};
        let (kd, ks) = (Vec3A::new(0.3, 0.2, 0.1), Vec3A::new(0.5, 0.6, 0.7));
        let dirs = [
            Vec3A::new(0.3, 0.1, 0.9),
            Vec3A::new(-0.5, 0.2, 0.6),
            Vec3A::new(0.1, -0.7, 0.4),
            Vec3A::new(0.6, 0.6, 0.2),
        ]
        .map(|d| d.normalize());
        for model in [
            PhongModel::Phong,
            PhongModel::BlinnPhong,
            PhongModel::PhongClassic,
            PhongModel::BlinnPhongClassic,
        ] {
            for shi in [1.0, 12.0, 80.0] {
                let brdf = PhongBrdf::new(kd, ks, shi, model);
                for &v in &dirs {
                    for &l in &dirs {
                        let light = RasterLight {
                            light: PunctualLight {
                                kind: PunctualKind::Directional { direction: -l },
                                intensity: Vec3A::splat(2.0),
                            },
                            ambient: Vec3A::splat(0.5),
                        };
                        let spec = SpecularTerm::radiometric(model, shi);
                        let t = light_terms_with(
                            Vec3A::ZERO,
                            Vec3A::Z,
                            v,
                            &[light],
                            Vec3A::ZERO,
                            Some(spec),
                            true,
                        );
                        let got = kd * t.diffuse + ks * t.specular;
                        let want = brdf.eval(v, l) * l.z * 2.0;
                        assert!(
                            (got - want).abs().max_element() <= 1e-5 * want.max_element().max(1.0),
                            "{model:?} n={shi} v={v} l={l}: {got} vs {want}"
                        );
                        assert!((t.ambient - Vec3A::splat(0.5 / PI)).abs().max_element() < 1e-7);
                    }
                }
            }
        }
        // below the horizon a light gives nothing, not even the lecture's ungated specular
        let light = RasterLight {
            light: PunctualLight {
                kind: PunctualKind::Directional {
                    direction: Vec3A::new(0.0, -0.2, 1.0).normalize(),
                },
                intensity: Vec3A::ONE,
            },
            ambient: Vec3A::ZERO,
        };
        let spec = Some(SpecularTerm::radiometric(PhongModel::PhongClassic, 1.0));
        let t = light_terms_with(
            Vec3A::ZERO,
            Vec3A::Z,
            Vec3A::Z,
            &[light],
            Vec3A::ZERO,
            spec,
            true,
        );
        assert_eq!((t.diffuse, t.specular), (Vec3A::ZERO, Vec3A::ZERO));
    }

    #[test]
    fn output_stage_clamps_or_scales() {
        let c = Vec3A::new(2.0, 1.0, 0.5);
        assert_eq!(
            output_color(c, OutputMode::Clamp),
            Vec3A::new(1.0, 1.0, 0.5)
        );
        assert_eq!(
            output_color(c, OutputMode::Scale),
            Vec3A::new(1.0, 0.5, 0.25)
        );
        let dim = Vec3A::new(0.2, 0.3, 0.4);
        assert_eq!(output_color(dim, OutputMode::Scale), dim);
        assert_eq!(output_color(dim, OutputMode::Clamp), dim);
    }
}
