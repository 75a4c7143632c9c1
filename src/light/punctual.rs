//! Punctual lights: directional, point and spot lights without extent, as in
//! the lecture (slide "Idealisierte Standard-Lichtquellen") and X3D.
//!
//! Both renderers use them:
//! - the rasterizer evaluates the lecture's local lighting equation with them
//!   ([`crate::raster::lighting`]);
//! - the path tracer treats them as delta lights: they can only be reached by
//!   next-event estimation, never by a BSDF-sampled ray, so no MIS applies.
//!
//! Radiometric meaning (what the path tracer uses):
//! - point and spot: `color * intensity` is the radiant intensity I [W/sr];
//!   the irradiance at distance r on a surface tilted by theta is
//!   `I * c_spot * d(r) * cos(theta)` with `d(r) = 1 / (sc + sl r + sq r^2)`,
//!   so the default attenuation `[0, 0, 1]` is the physical inverse-square law;
//! - directional: `color * intensity` is the irradiance E [W/m^2] on a surface
//!   facing the light, `E * cos(theta)` otherwise.
//!
//! Directions follow X3D: `direction` is the way the light travels.

use glam::Vec3A;

use super::{LightSample, ShadowEnd};

/// Where the light is and how its emission is shaped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PunctualKind {
    /// Parallel light travelling along the unit vector `direction`.
    Directional { direction: Vec3A },
    /// Isotropic point light.
    Point {
        position: Vec3A,
        /// `[sc, sl, sq]`: d = 1 / (sc + sl r + sq r^2).
        attenuation: [f32; 3],
    },
    /// Point light restricted to a cone around the unit vector `direction`,
    /// with the lecture's linear ramp between `beam_width` and `cut_off`
    /// (half-angles in radians, `beam_width <= cut_off`).
    Spot {
        position: Vec3A,
        attenuation: [f32; 3],
        direction: Vec3A,
        beam_width: f32,
        cut_off: f32,
    },
    /// A point with the emission profile of a small planar Lambertian emitter
    /// facing the unit vector `normal`: intensity `I cos(theta_e)` at the angle
    /// theta_e from `normal` (|cos| when `two_sided`), inverse-square
    /// attenuation. This is the lecture's approximation of an area light of
    /// radiance L and area A ("als punktförmig angenommen") with I = L A.
    /// Not a scene-file light: `rendeq compare` and `rendeq raster
    /// --area-lights point` build it from emitters ([`crate::raster::area_lights`]).
    Cosine {
        position: Vec3A,
        normal: Vec3A,
        two_sided: bool,
    },
}

/// A punctual light in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PunctualLight {
    pub kind: PunctualKind,
    /// `color * intensity`: the lecture's I_diff^k = I_spec^k, and the path
    /// tracer's radiant intensity (point, spot) or irradiance (directional).
    pub intensity: Vec3A,
}

/// How a punctual light reaches a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incidence {
    /// Unit vector from the point towards the light (the lecture's l).
    pub l: Vec3A,
    /// Distance to the light (infinity for directional lights).
    pub distance: f32,
    /// c_spot * d: the spot multiplier times the distance attenuation
    /// (1 for directional lights).
    pub factor: f32,
}

/// The lecture's distance attenuation d = 1 / (sc + sl r + sq r^2)
/// (slide "Entfernungsabhängige Dämpfung").
#[inline]
pub fn attenuation(att: [f32; 3], r: f32) -> f32 {
    1.0 / (att[0] + att[1] * r + att[2] * r * r)
}

/// The lecture's spot multiplier (slide "Intensitätsberechnung Spotlight",
/// X3D SpotLight): 0 at `angle >= cut_off`, 1 at `angle <= beam_width`, and
/// `(angle - cut_off) / (beam_width - cut_off)` in between, all in radians.
#[inline]
pub fn spot_multiplier(angle: f32, beam_width: f32, cut_off: f32) -> f32 {
    if angle >= cut_off {
        0.0
    } else if angle <= beam_width {
        1.0
    } else {
        (angle - cut_off) / (beam_width - cut_off)
    }
}

impl PunctualLight {
    /// How the light reaches point `p` (all vectors in the light's space, world
    /// or eye). `None` if it contributes nothing there (outside a spot's cone,
    /// or at the light's own position).
    #[inline]
    pub fn incidence(&self, p: Vec3A) -> Option<Incidence> {
        match self.kind {
            PunctualKind::Directional { direction } => Some(Incidence {
                l: -direction,
                distance: f32::INFINITY,
                factor: 1.0,
            }),
            PunctualKind::Point {
                position,
                attenuation: att,
            } => positional(position, att, p).map(|(l, r, d)| Incidence {
                l,
                distance: r,
                factor: d,
            }),
            PunctualKind::Spot {
                position,
                attenuation: att,
                direction,
                beam_width,
                cut_off,
            } => {
                let (l, r, d) = positional(position, att, p)?;
                // the angle between the spot axis and the ray from the light to p
                let angle = direction.dot(-l).clamp(-1.0, 1.0).acos();
                let c_spot = spot_multiplier(angle, beam_width, cut_off);
                (c_spot > 0.0).then_some(Incidence {
                    l,
                    distance: r,
                    factor: c_spot * d,
                })
            }
            PunctualKind::Cosine {
                position,
                normal,
                two_sided,
            } => {
                let (l, r, d) = positional(position, [0.0, 0.0, 1.0], p)?;
                let cos = normal.dot(-l);
                let cos = if two_sided { cos.abs() } else { cos };
                (cos > 0.0).then_some(Incidence {
                    l,
                    distance: r,
                    factor: cos * d,
                })
            }
        }
    }

    /// The light as a sample seen from `p` (its only one: a delta light),
    /// for the path tracer's shadow ray; `None` where it sends nothing.
    #[inline]
    pub(crate) fn sample_li(&self, p: Vec3A) -> Option<LightSample> {
        let inc = self.incidence(p)?;
        Some(LightSample {
            wi: inc.l,
            end: match self.position() {
                Some(p) => ShadowEnd::Point { p, n: -inc.l },
                None => ShadowEnd::Infinity,
            },
            li: self.intensity,
            falloff: inc.factor,
            pdf: 1.0,
        })
    }

    /// The light's position, `None` for directional lights.
    #[inline]
    pub fn position(&self) -> Option<Vec3A> {
        match self.kind {
            PunctualKind::Directional { .. } => None,
            PunctualKind::Point { position, .. }
            | PunctualKind::Spot { position, .. }
            | PunctualKind::Cosine { position, .. } => Some(position),
        }
    }

    /// The same light with positions and directions carried by an affine map
    /// whose linear part is a rotation (e.g. world -> eye space).
    pub fn transformed(&self, m: &glam::Affine3A) -> Self {
        let kind = match self.kind {
            PunctualKind::Directional { direction } => PunctualKind::Directional {
                direction: m.transform_vector3a(direction).normalize(),
            },
            PunctualKind::Point {
                position,
                attenuation,
            } => PunctualKind::Point {
                position: m.transform_point3a(position),
                attenuation,
            },
            PunctualKind::Spot {
                position,
                attenuation,
                direction,
                beam_width,
                cut_off,
            } => PunctualKind::Spot {
                position: m.transform_point3a(position),
                attenuation,
                direction: m.transform_vector3a(direction).normalize(),
                beam_width,
                cut_off,
            },
            PunctualKind::Cosine {
                position,
                normal,
                two_sided,
            } => PunctualKind::Cosine {
                position: m.transform_point3a(position),
                normal: m.transform_vector3a(normal).normalize(),
                two_sided,
            },
        };
        Self { kind, ..*self }
    }
}

/// Unit vector to the light, distance and attenuation for a positional light.
#[inline]
fn positional(position: Vec3A, att: [f32; 3], p: Vec3A) -> Option<(Vec3A, f32, f32)> {
    let to = position - p;
    let r = to.length();
    let d = attenuation(att, r);
    (r > 0.0 && d.is_finite()).then(|| (to / r, r, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spot_ramp_is_the_lectures_linear_multiplier() {
        let (beam, cut) = (20f32.to_radians(), 40f32.to_radians());
        assert_eq!(spot_multiplier(0.0, beam, cut), 1.0);
        assert_eq!(spot_multiplier(10f32.to_radians(), beam, cut), 1.0);
        assert_eq!(spot_multiplier(beam, beam, cut), 1.0);
        // between: (angle - cut) / (beam - cut), 30 deg is half way, 35 deg a quarter
        assert!((spot_multiplier(30f32.to_radians(), beam, cut) - 0.5).abs() < 1e-6);
        assert!((spot_multiplier(35f32.to_radians(), beam, cut) - 0.25).abs() < 1e-6);
        assert_eq!(spot_multiplier(cut, beam, cut), 0.0);
        assert_eq!(spot_multiplier(60f32.to_radians(), beam, cut), 0.0);
        // beam == cut: a hard cone, no division by zero
        assert_eq!(spot_multiplier(0.5 * cut, cut, cut), 1.0);
        assert_eq!(spot_multiplier(cut, cut, cut), 0.0);
    }

    #[test]
    fn attenuation_values() {
        assert_eq!(attenuation([0.0, 0.0, 1.0], 2.0), 0.25);
        assert_eq!(attenuation([1.0, 0.0, 0.0], 123.0), 1.0);
        assert!((attenuation([1.0, 0.5, 0.25], 2.0) - 1.0 / 3.0).abs() < 1e-7);
        assert!((attenuation([0.0, 1.0, 0.0], 4.0) - 0.25).abs() < 1e-7);
    }

    #[test]
    fn spot_outside_its_cone_gives_nothing_and_inside_is_attenuated() {
        let spot = PunctualLight {
            kind: PunctualKind::Spot {
                position: Vec3A::new(0.0, 2.0, 0.0),
                attenuation: [0.0, 0.0, 1.0],
                direction: Vec3A::NEG_Y,
                beam_width: 10f32.to_radians(),
                cut_off: 30f32.to_radians(),
            },
            intensity: Vec3A::ONE,
        };
        let below = spot.incidence(Vec3A::ZERO).unwrap();
        assert!((below.l - Vec3A::Y).length() < 1e-6);
        assert!((below.factor - 0.25).abs() < 1e-6);
        // 45 degrees off the axis: outside the 30 degree cut-off
        assert!(spot.incidence(Vec3A::new(2.0, 0.0, 0.0)).is_none());
        // behind the light
        assert!(spot.incidence(Vec3A::new(0.0, 3.0, 0.0)).is_none());
    }

    #[test]
    fn cosine_light_falls_off_with_the_emitter_angle_and_distance() {
        let light = |two_sided| PunctualLight {
            kind: PunctualKind::Cosine {
                position: Vec3A::new(0.0, 2.0, 0.0),
                normal: Vec3A::NEG_Y,
                two_sided,
            },
            intensity: Vec3A::ONE,
        };
        let below = light(false).incidence(Vec3A::ZERO).unwrap();
        assert!((below.factor - 0.25).abs() < 1e-6);
        // 60 degrees off the normal at distance 2 / cos 60 = 4: cos / r^2 = 0.5 / 16
        let p = Vec3A::new(2.0 * 3f32.sqrt(), 0.0, 0.0);
        let off = light(false).incidence(p).unwrap();
        assert!((off.factor - 0.5 / 16.0).abs() < 1e-6, "{}", off.factor);
        // behind the emitter: nothing one-sided, |cos| two-sided
        let above = Vec3A::new(0.0, 3.0, 0.0);
        assert!(light(false).incidence(above).is_none());
        assert!((light(true).incidence(above).unwrap().factor - 1.0).abs() < 1e-6);
    }

    #[test]
    fn directional_light_points_against_its_travel_direction() {
        let d = PunctualLight {
            kind: PunctualKind::Directional {
                direction: Vec3A::new(0.0, -1.0, 0.0),
            },
            intensity: Vec3A::splat(2.0),
        };
        let inc = d.incidence(Vec3A::new(5.0, -3.0, 1.0)).unwrap();
        assert_eq!(inc.l, Vec3A::Y);
        assert_eq!(inc.factor, 1.0);
    }
}
