//! Environment lighting: radiance arriving from infinitely far away, as a
//! function of direction only. One lookup, [`Environment::lookup`], serves the
//! path tracer (escaped rays, next-event estimation) and the rasterizer's
//! environment mapping, so both see the same sky.
//!
//! Conventions (world space is right-handed, +Y up; see
//! `docs/guide/environments.md` for the tables, and
//! `docs/theory/environment-sampling.md` for the sampling densities):
//! - **Lat-long** (same direction mapping as Mitsuba 3's `envmap`): for a unit
//!   direction d, u = atan2(d.x, -d.z) / (2 pi) wrapped into [0, 1),
//!   v = acos(d.y) / pi, u to the right and v down the image. Texel (i, j)
//!   covers u in [i/W, (i+1)/W), v in [j/H, (j+1)/H); lookups are bilinear
//!   between texel centres, wrapping in u and clamping in v.
//! - **Lat-long with rows on the poles** (Mitsuba 3's `envmap`, imported
//!   from its XML): the same u, v and columns, but row r of H lies at
//!   v = r / (H - 1), the first on the +Y pole and the last on the -Y pole,
//!   and the lookup is linear in v between rows.
//! - **Cubemap**: six square faces +X, -X, +Y, -Y, +Z, -Z with OpenGL's
//!   `GL_TEXTURE_CUBE_MAP_*` face selection and per-face (s, t) orientation
//!   (OpenGL 4.6 core spec, table 8.19); s runs to the right, t down the
//!   file's rows (row 0 is t = 0, the way OpenGL programs upload face images).
//!   Bilinear within a face, clamped at its edges.
//! - `rotate_y` (degrees) turns the map about +Y, right-handed: what the map
//!   stores in direction e appears in direction R_y(angle) e.
//!
//! Importance sampling: directions are drawn in proportion to what the
//! lookup returns times the Jacobian of the map's parameterization (sin theta
//! for lat-long, the texel's solid angle for cubemaps), a piecewise-bilinear
//! density with its nodes where the lookup's are (`BilinearDistribution`, the
//! density of Mitsuba 3's `envmap`); see
//! `docs/theory/environment-sampling.md#the-density-is-the-bilinear-lookup`.

use std::f32::consts::{FRAC_1_PI, PI};

use std::sync::Arc;

use glam::{Mat3A, Vec2, Vec3A};

use super::{LightSample, ShadowEnd};

use crate::bilinear_distribution::{Axis, BilinearDistribution};
use crate::color::luminance;
use crate::sampler::unit_vec2;
use crate::texture::{Texture, Wrap};
use crate::warp::{UNIFORM_SPHERE_PDF, square_to_uniform_sphere};

/// The stored radiance function, in the map's own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvMap {
    Constant(Vec3A),
    LatLong(Texture),
    /// A lat-long map whose first and last rows lie on the poles (Mitsuba
    /// 3's `envmap`); at least two rows.
    LatLongPoles(Texture),
    /// Faces in the order +X, -X, +Y, -Y, +Z, -Z; all square, one size.
    Cubemap(Box<[Texture; 6]>),
}

/// Lat-long (u, v) in [0, 1)^2 of a unit direction.
#[inline]
pub fn latlong_uv(d: Vec3A) -> Vec2 {
    let u = d.x.atan2(-d.z) * (0.5 * FRAC_1_PI);
    let u = if u < 0.0 { u + 1.0 } else { u };
    Vec2::new(
        u.min(1.0 - f32::EPSILON),
        d.y.clamp(-1.0, 1.0).acos() * FRAC_1_PI,
    )
}

/// The unit direction at lat-long (u, v): (sin phi sin theta, cos theta,
/// -cos phi sin theta) with phi = 2 pi u, theta = pi v.
#[inline]
pub fn latlong_direction(uv: Vec2) -> Vec3A {
    let (sp, cp) = (2.0 * PI * uv.x).sin_cos();
    let (st, ct) = (PI * uv.y).sin_cos();
    Vec3A::new(sp * st, ct, -cp * st)
}

/// OpenGL cube map face (0..6 = +X, -X, +Y, -Y, +Z, -Z) and (s, t) in [0, 1]^2
/// of a non-zero direction.
#[inline]
pub fn cube_face_st(d: Vec3A) -> (usize, Vec2) {
    let a = d.abs();
    let (face, sc, tc, ma) = if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 {
            (0, -d.z, -d.y, a.x)
        } else {
            (1, d.z, -d.y, a.x)
        }
    } else if a.y >= a.z {
        if d.y > 0.0 {
            (2, d.x, d.z, a.y)
        } else {
            (3, d.x, -d.z, a.y)
        }
    } else if d.z > 0.0 {
        (4, d.x, -d.y, a.z)
    } else {
        (5, -d.x, -d.y, a.z)
    };
    (
        face,
        Vec2::new(0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0)),
    )
}

/// The (not normalized) direction through (s, t) of a cube face, with major
/// axis component +-1: the inverse of [`cube_face_st`].
#[inline]
pub fn cube_direction(face: usize, st: Vec2) -> Vec3A {
    let sc = 2.0 * st.x - 1.0;
    let tc = 2.0 * st.y - 1.0;
    match face {
        0 => Vec3A::new(1.0, -tc, -sc),
        1 => Vec3A::new(-1.0, -tc, sc),
        2 => Vec3A::new(sc, 1.0, tc),
        3 => Vec3A::new(sc, -1.0, -tc),
        4 => Vec3A::new(sc, -tc, 1.0),
        _ => Vec3A::new(-sc, -tc, -1.0),
    }
}

/// The texel row coordinate (as [`Texture::bilinear`] takes it) of v on a
/// map of `height` rows whose first and last lie on the poles: row r at
/// v = r / (height - 1).
#[inline]
fn pole_rows_y(v: f32, height: u32) -> f32 {
    v * (height - 1) as f32 + 0.5
}

/// Row j's share of the sphere, over 2 pi, for rows centred in their bands
/// (row j of h covers theta in [pi j / h, pi (j + 1) / h)): cos at its top
/// edge less cos at its bottom edge.
fn centred_row_weight(j: usize, h: usize) -> f64 {
    let edge = |k: usize| (PI as f64 * k as f64 / h as f64).cos();
    edge(j) - edge(j + 1)
}

/// The integral over theta of sin(theta) times row r's hat function (1 on
/// the row, falling linearly to 0 on its neighbours, rows pi / (h - 1)
/// apart): the row's share of the sphere, over 2 pi, for a lookup linear
/// in theta between rows. Inner rows: sin(theta_r) 2 (1 - cos d) / d; the
/// pole rows have half a hat, 1 - sin(d) / d. The weights sum to 2.
fn pole_row_weight(r: usize, h: usize) -> f64 {
    let d = std::f64::consts::PI / (h - 1) as f64;
    if r == 0 || r == h - 1 {
        1.0 - d.sin() / d
    } else {
        (r as f64 * d).sin() * 2.0 * (1.0 - d.cos()) / d
    }
}

/// Exact solid angle of the face rectangle [x0, x1] x [y0, y1] (face-plane
/// coordinates in [-1, 1], plane at distance 1): the area element
/// atan(xy / sqrt(x^2 + y^2 + 1)) summed over the corners.
fn cube_rect_solid_angle(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let a = |x: f64, y: f64| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    a(x1, y1) - a(x0, y1) - a(x1, y0) + a(x0, y0)
}

impl EnvMap {
    /// Where the unit direction `d` of the map's frame falls on the map.
    #[inline]
    pub(crate) fn locate(&self, d: Vec3A) -> EnvPoint {
        match self {
            EnvMap::Constant(_) => EnvPoint::Constant,
            EnvMap::LatLong(_) | EnvMap::LatLongPoles(_) => EnvPoint::LatLong {
                uv: latlong_uv(d),
                sin_theta: (1.0 - d.y * d.y).max(0.0).sqrt(),
            },
            EnvMap::Cubemap(_) => {
                let (face, st) = cube_face_st(d);
                EnvPoint::Cube { face, st }
            }
        }
    }

    /// The stored radiance at a located point: bilinear between texel
    /// centres, wrapping in u and clamping in v (lat-long; with rows on the
    /// poles, row r at v = r / (H - 1)), clamped at the edges of a cube face.
    #[inline]
    pub(crate) fn radiance_at(&self, at: &EnvPoint) -> Vec3A {
        match (self, *at) {
            (EnvMap::Constant(c), _) => *c,
            (EnvMap::LatLong(t), EnvPoint::LatLong { uv, .. }) => t.bilinear(
                uv.x * t.width as f32,
                uv.y * t.height as f32,
                Wrap::Repeat,
                Wrap::Clamp,
            ),
            (EnvMap::LatLongPoles(t), EnvPoint::LatLong { uv, .. }) => t.bilinear(
                uv.x * t.width as f32,
                pole_rows_y(uv.y, t.height),
                Wrap::Repeat,
                Wrap::Clamp,
            ),
            (EnvMap::Cubemap(faces), EnvPoint::Cube { face, st }) => {
                let t = &faces[face];
                t.bilinear(
                    st.x * t.width as f32,
                    st.y * t.height as f32,
                    Wrap::Clamp,
                    Wrap::Clamp,
                )
            }
            _ => unreachable!("an EnvPoint is located on its own map"),
        }
    }
}

/// A direction drawn by [`Environment::sample`].
#[derive(Debug, Clone, Copy)]
pub struct EnvSample {
    /// Unit world direction towards the environment.
    pub wi: Vec3A,
    /// Radiance seen when looking along `wi` (it arrives travelling along -wi).
    pub li: Vec3A,
    /// Solid-angle density of `wi`.
    pub pdf: f32,
}

/// An environment light: a map, a scale and a rotation about +Y, with its
/// importance-sampling distribution.
#[derive(Debug, Clone)]
pub struct Environment {
    /// Shared, so that a copy with another density costs no texels.
    map: Arc<EnvMap>,
    scale: f32,
    /// Map frame -> world frame (rotation about +Y).
    to_world: Mat3A,
    /// Sampling density over the map's (u, v) square or its six (s, t)
    /// faces; `None` for a constant map (sampled uniformly) or a black one.
    distribution: Option<BilinearDistribution>,
    /// Mean luminance of the map over the sphere, without the scale.
    map_mean: f32,
}

/// Mean luminance of `map` over the sphere (no scale), from each texel's
/// value times its solid angle.
fn map_mean_luminance(map: &EnvMap) -> f32 {
    let total = match map {
        EnvMap::Constant(c) => return luminance(*c),
        EnvMap::LatLong(t) | EnvMap::LatLongPoles(t) => {
            let (w, h) = (t.width as usize, t.height as usize);
            let row_weight = match map {
                EnvMap::LatLong(_) => centred_row_weight,
                _ => pole_row_weight,
            };
            let mut sum = 0.0f64;
            for j in 0..h {
                let omega = 2.0 * std::f64::consts::PI / w as f64 * row_weight(j, h);
                for i in 0..w {
                    sum += luminance(t.texel(i, j)) as f64 * omega;
                }
            }
            sum
        }
        EnvMap::Cubemap(faces) => {
            let w = faces[0].width as usize;
            let mut sum = 0.0f64;
            for face in faces.iter() {
                for j in 0..w {
                    for i in 0..w {
                        let x = |k: usize| 2.0 * k as f64 / w as f64 - 1.0;
                        let omega = cube_rect_solid_angle(x(i), x(j), x(i + 1), x(j + 1));
                        sum += luminance(face.texel(i, j)) as f64 * omega;
                    }
                }
            }
            sum
        }
    };
    (total / (4.0 * std::f64::consts::PI)) as f32
}

/// The sampling density of `map` over its (u, v) square or six (s, t) faces:
/// at every node max(Y - `offset`, 0) times the parameterization's Jacobian,
/// Y the lookup's luminance; `None` for a constant map (sampled uniformly)
/// or one with nothing above `offset`.
fn density(map: &EnvMap, offset: f32) -> Option<BilinearDistribution> {
    match map {
        EnvMap::Constant(_) => None,
        EnvMap::LatLong(t) | EnvMap::LatLongPoles(t) => {
            let (w, h) = (t.width as usize, t.height as usize);
            let rows = match map {
                EnvMap::LatLong(_) => Axis::centres(h),
                _ => Axis::ends(h),
            };
            // d omega = 2 pi^2 sin(theta) du dv: the Jacobian is sin(pi v);
            // the nodes read the lookup itself (sin_theta is not read there)
            BilinearDistribution::new(1, Axis::centres(w), rows, |_, u, v| {
                let at = EnvPoint::LatLong {
                    uv: Vec2::new(u, v),
                    sin_theta: 0.0,
                };
                (luminance(map.radiance_at(&at)) - offset).max(0.0) * (PI * v).sin()
            })
        }
        EnvMap::Cubemap(faces) => {
            let w = faces[0].width as usize;
            // d omega = 4 ds dt / |q|^3 on a face at distance 1
            BilinearDistribution::new(6, Axis::centres(w), Axis::centres(w), |f, s, t| {
                let q = cube_direction(f, Vec2::new(s, t)).length();
                let l = faces[f].bilinear(s * w as f32, t * w as f32, Wrap::Clamp, Wrap::Clamp);
                (luminance(l) - offset).max(0.0) * 4.0 / (q * q * q)
            })
        }
    }
}

impl Environment {
    /// Builds the environment; `scale` multiplies every radiance value,
    /// `rotate_y_degrees` turns the map about +Y.
    pub fn new(map: EnvMap, scale: f32, rotate_y_degrees: f32) -> Self {
        Self {
            map_mean: map_mean_luminance(&map),
            distribution: density(&map, 0.0),
            map: Arc::new(map),
            scale,
            to_world: Mat3A::from_rotation_y(rotate_y_degrees.to_radians()),
        }
    }

    /// The same environment, sampled for multiple importance sampling with
    /// BSDF sampling: in proportion to max(Y - Ȳ, 0) times the Jacobian, Y
    /// the lookup's luminance and Ȳ its mean over the sphere (Karlík, Šik,
    /// Vévoda, Skřivan and Křivánek 2019, "MIS compensation: optimizing
    /// sampling techniques in multiple importance sampling"). Directions
    /// darker than the mean are left to BSDF sampling, which finds them
    /// well; the light strategy spends its samples on the bright part. Only
    /// for MIS: where this density is 0 the environment's light comes from
    /// BSDF samples alone. A map with nothing above its mean (a constant
    /// one) keeps its plain density
    /// ([theory](../../docs/theory/environment-sampling.md#mis-compensation)).
    pub fn mis_compensated(&self) -> Self {
        match density(&self.map, self.map_mean) {
            Some(d) => Self {
                map: Arc::clone(&self.map),
                distribution: Some(d),
                ..*self
            },
            None => self.clone(),
        }
    }

    pub fn map(&self) -> &EnvMap {
        &self.map
    }

    /// Mean luminance of the radiance over all directions (scale included).
    pub(crate) fn mean_luminance(&self) -> f32 {
        self.map_mean * self.scale
    }

    /// Radiance seen when looking along the unit world direction `dir`
    /// (bilinearly filtered, scaled, rotated). This is the lookup both
    /// renderers use.
    #[inline]
    pub fn lookup(&self, dir: Vec3A) -> Vec3A {
        self.radiance_at(&self.locate(dir))
    }

    /// The world direction `dir` in the map's frame (where the lat-long
    /// seam and the cube faces are).
    #[inline]
    pub(crate) fn to_map(&self, dir: Vec3A) -> Vec3A {
        self.to_world.transpose() * dir
    }

    /// Where the unit world direction `dir` falls on the map: computed once
    /// (its inverse trigonometry is most of the cost) for both
    /// [`Environment::radiance_at`] and [`Environment::pdf_at`].
    #[inline]
    pub(crate) fn locate(&self, dir: Vec3A) -> EnvPoint {
        self.map.locate(self.to_map(dir))
    }

    /// Radiance at a located point (scale included).
    #[inline]
    pub(crate) fn radiance_at(&self, at: &EnvPoint) -> Vec3A {
        self.map.radiance_at(at) * self.scale
    }

    /// Solid-angle density with which [`Environment::sample`] produces the
    /// direction at a located point.
    #[inline]
    pub(crate) fn pdf_at(&self, at: &EnvPoint) -> f32 {
        match (&*self.map, &self.distribution, *at) {
            (EnvMap::Constant(c), _, _) => {
                if *c == Vec3A::ZERO {
                    0.0
                } else {
                    UNIFORM_SPHERE_PDF
                }
            }
            (_, None, _) => 0.0,
            (_, Some(dist), EnvPoint::LatLong { uv, sin_theta }) => {
                if sin_theta <= 0.0 {
                    return 0.0;
                }
                // d omega = 2 pi^2 sin(theta) du dv
                dist.pdf(0, uv) / (2.0 * PI * PI * sin_theta)
            }
            (_, Some(dist), EnvPoint::Cube { face, st }) => {
                let r = cube_direction(face, st).length();
                // d omega = 4 ds dt / |q|^3
                dist.pdf(face, st) * 0.25 * r * r * r
            }
            _ => unreachable!("an EnvPoint is located on its own environment"),
        }
    }

    /// Draws a direction with density proportional to the luminance of the
    /// lookup (to the curvature of the Jacobian inside a texel), from two
    /// uniform 32-bit samples: the cell is chosen from all their bits, so
    /// its frequency is the pmf that [`Environment::pdf`] reports. `None` if
    /// the map is black or the sample has zero density.
    #[inline]
    pub fn sample(&self, u: [u32; 2]) -> Option<EnvSample> {
        let (local, li, pdf) = match (&*self.map, &self.distribution) {
            (EnvMap::Constant(c), _) => {
                if *c == Vec3A::ZERO {
                    return None;
                }
                let d = square_to_uniform_sphere(unit_vec2(u));
                (d, *c, UNIFORM_SPHERE_PDF)
            }
            (_, None) => return None,
            (EnvMap::LatLong(_) | EnvMap::LatLongPoles(_), Some(dist)) => {
                let s = dist.sample(u);
                let (sp, cp) = (2.0 * PI * s.p.x).sin_cos();
                let (st, ct) = (PI * s.p.y).sin_cos();
                if !(st > 0.0) {
                    return None;
                }
                let at = EnvPoint::LatLong {
                    uv: s.p,
                    sin_theta: st,
                };
                (
                    Vec3A::new(sp * st, ct, -cp * st),
                    self.map.radiance_at(&at),
                    s.pdf / (2.0 * PI * PI * st),
                )
            }
            (EnvMap::Cubemap(_), Some(dist)) => {
                let s = dist.sample(u);
                let q = cube_direction(s.sheet, s.p);
                let r = q.length();
                let at = EnvPoint::Cube {
                    face: s.sheet,
                    st: s.p,
                };
                (q / r, self.map.radiance_at(&at), s.pdf * 0.25 * r * r * r)
            }
        };
        if !(pdf > 0.0) || !pdf.is_finite() {
            return None;
        }
        Some(EnvSample {
            wi: self.to_world * local,
            li: li * self.scale,
            pdf,
        })
    }

    /// Solid-angle density with which [`Environment::sample`] produces the unit
    /// world direction `dir`.
    #[inline]
    pub fn pdf(&self, dir: Vec3A) -> f32 {
        self.pdf_at(&self.locate(dir))
    }
}

/// The environment as a light of one scene: the map, and the scene's
/// bounding sphere, which its shadow rays must leave and over which its
/// power is taken (pbrt-v4 `ImageInfiniteLight`, whose `Preprocess` keeps
/// the same sphere).
#[derive(Debug, Clone)]
pub struct EnvironmentLight {
    pub env: Arc<Environment>,
    /// Centre and radius of the scene's bounding sphere.
    pub(crate) bounds: (Vec3A, f32),
}

impl EnvironmentLight {
    /// Samples a direction from `p_ref` ([`Environment::sample`]); the
    /// shadow ray ends at a point beyond the scene's bounding sphere, so it
    /// is an ordinary finite segment that any geometry blocks.
    #[inline]
    pub(crate) fn sample_li(&self, p_ref: Vec3A, u: [u32; 2]) -> Option<LightSample> {
        let s = self.env.sample(u)?;
        let (c, r) = self.bounds;
        let far = 2.0 * r + (p_ref - c).length() + 1.0;
        Some(LightSample {
            wi: s.wi,
            end: ShadowEnd::Point {
                p: p_ref + s.wi * far,
                n: -s.wi,
            },
            li: s.li,
            falloff: 1.0,
            pdf: s.pdf,
        })
    }

    /// The power 4 pi^2 R^2 L_mean of an environment seen by a scene of
    /// bounding radius R (pbrt-v4 `ImageInfiniteLight::Phi`); R = 1 for an
    /// empty scene.
    pub fn power(&self) -> f32 {
        let r = if self.bounds.1 > 0.0 {
            self.bounds.1
        } else {
            1.0
        };
        4.0 * PI * PI * r * r * self.env.mean_luminance()
    }
}

/// Where a direction falls on an environment map (`Environment::locate`).
#[derive(Debug, Clone, Copy)]
pub enum EnvPoint {
    Constant,
    LatLong { uv: Vec2, sin_theta: f32 },
    Cube { face: usize, st: Vec2 },
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// MIS compensation: at every texel centre of a lat-long map (a node of
    /// the density, where it equals the node's value) the compensated pdf
    /// over the plain one is k max(Y - mean, 0) / Y for one constant k, with
    /// the mean over the sphere computed here from each row's solid angle,
    /// 2 pi / W (cos theta_top - cos theta_bottom); nothing is drawn below the
    /// mean. A constant map keeps its plain density.
    #[test]
    fn mis_compensation_subtracts_the_mean_luminance() {
        let (w, h) = (8u32, 6u32);
        let texels: Vec<Vec3> = (0..w * h)
            .map(|k| Vec3::splat(((k * 7919) % 13) as f32 * 0.25 + 0.1))
            .collect();
        let t = Texture::new(w, h, texels.clone()).unwrap();
        let plain = Environment::new(EnvMap::LatLong(t), 2.0, 0.0);
        let comp = plain.mis_compensated();
        let mut mean = 0.0f64;
        for j in 0..h {
            let (a, b) = (
                (std::f64::consts::PI * j as f64 / h as f64).cos(),
                (std::f64::consts::PI * (j + 1) as f64 / h as f64).cos(),
            );
            let omega = 2.0 * std::f64::consts::PI / w as f64 * (a - b);
            for i in 0..w {
                mean += texels[(j * w + i) as usize].x as f64 * omega;
            }
        }
        mean /= 4.0 * std::f64::consts::PI;
        let mut k = None;
        for j in 0..h {
            for i in 0..w {
                let y = texels[(j * w + i) as usize].x as f64;
                let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
                let d = latlong_direction(uv);
                let ratio = comp.pdf(d) as f64 / plain.pdf(d) as f64;
                let want = (y - mean).max(0.0) / y;
                if want == 0.0 {
                    // 0 but for the f32 direction's distance from the node
                    assert!(ratio < 1e-5, "texel ({i}, {j}) below the mean: {ratio}");
                    continue;
                }
                let k = *k.get_or_insert(ratio / want);
                assert!(
                    (ratio / want / k - 1.0).abs() < 1e-4,
                    "texel ({i}, {j}): {ratio} {want} {k}"
                );
            }
        }
        assert!(k.is_some());
        // the power is the map's, compensated or not
        assert_eq!(comp.mean_luminance(), plain.mean_luminance());
        let flat = Texture::new(4, 2, vec![Vec3::ONE; 8]).unwrap();
        let flat = Environment::new(EnvMap::LatLong(flat), 1.0, 0.0);
        let d = Vec3A::new(0.3, 0.5, -0.8).normalize();
        assert_eq!(flat.mis_compensated().pdf(d), flat.pdf(d));
    }

    #[test]
    fn latlong_axes_land_where_documented() {
        let cases = [
            (-Vec3A::Z, 0.0, 0.5),
            (Vec3A::X, 0.25, 0.5),
            (Vec3A::Z, 0.5, 0.5),
            (-Vec3A::X, 0.75, 0.5),
        ];
        for (d, u, v) in cases {
            let uv = latlong_uv(d);
            assert!(
                (uv.x - u).abs() < 1e-6 && (uv.y - v).abs() < 1e-6,
                "{d}: {uv}"
            );
            assert!((latlong_direction(uv) - d).length() < 1e-5);
        }
        assert!(latlong_uv(Vec3A::Y).y.abs() < 1e-6);
        assert!((latlong_uv(-Vec3A::Y).y - 1.0).abs() < 1e-6);
    }

    #[test]
    fn cube_faces_round_trip() {
        let axes = [
            Vec3A::X,
            -Vec3A::X,
            Vec3A::Y,
            -Vec3A::Y,
            Vec3A::Z,
            -Vec3A::Z,
        ];
        for (f, a) in axes.iter().enumerate() {
            let (face, st) = cube_face_st(*a);
            assert_eq!(face, f);
            assert!((st - Vec2::splat(0.5)).length() < 1e-6);
        }
        for k in 0..200 {
            let d = square_to_uniform_sphere(Vec2::new(
                (k as f32 * 0.618_034).fract(),
                (k as f32 + 0.5) / 200.0,
            ));
            let (face, st) = cube_face_st(d);
            assert!((cube_direction(face, st).normalize() - d).length() < 1e-5);
        }
        // the rows' weights cover the sphere (their hats sum to 1)
        for h in [2, 3, 17] {
            let total: f64 = (0..h).map(|r| pole_row_weight(r, h)).sum();
            assert!((total - 2.0).abs() < 1e-12, "{h} rows: {total}");
        }
        // the six faces cover the sphere
        let total: f64 = (0..6)
            .map(|_| cube_rect_solid_angle(-1.0, -1.0, 1.0, 1.0))
            .sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-9);
    }
}
