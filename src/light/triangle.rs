//! Triangle area lights, sampled uniformly in the solid angle they subtend
//! (Arvo 1995, "Stratified Sampling of Spherical Triangles"), or uniformly
//! by area (Heitz's low-distortion square-to-triangle map) where the solid
//! angle is too small for that to pay or too close to a hemisphere for it to
//! be accurate. The area density converts to solid angle at the reference
//! point ([docs/theory/rendering-equation.md](../../docs/theory/rendering-equation.md#area-to-solid-angle-conversion));
//! the solid-angle sampler and when it is used are derived in
//! [docs/theory/rendering-equation.md](../../docs/theory/rendering-equation.md#triangle-lights-the-solid-angle).

use glam::{Vec2, Vec3A};

use super::area_to_solid_angle;
use crate::warp::square_to_triangle;

/// The solid angles (sr) within which a triangle is sampled uniformly in
/// solid angle. Below the lower bound the area density varies too little
/// over the triangle for the cost of Arvo's map to pay (measured: see the
/// theory page); above the upper one the triangle nearly fills the
/// hemisphere and the map loses its digits (pbrt-v4's bound, `Triangle::Sample`).
const MIN_SOLID_ANGLE: f32 = 0.05;
const MAX_SOLID_ANGLE: f32 = 6.22;

/// An emitting triangle in world space: p = p0 + b1 e1 + b2 e2.
#[derive(Debug, Clone, Copy)]
pub struct TriangleLight {
    pub p0: Vec3A,
    pub e1: Vec3A,
    pub e2: Vec3A,
    /// The unit winding normal.
    pub n: Vec3A,
    pub area: f32,
}

/// The triangle as seen from a reference point: the unit directions to its
/// vertices, their cosines and triple product, and the solid angle they span.
struct SphericalTriangle {
    a: Vec3A,
    b: Vec3A,
    c: Vec3A,
    /// a . b and c . a.
    cos_ab: f32,
    cos_ca: f32,
    /// |a . (b x c)|.
    triple: f32,
    solid_angle: f32,
}

impl TriangleLight {
    /// The triangle seen from `p_ref` if it is to be sampled by solid angle
    /// (its solid angle within [`MIN_SOLID_ANGLE`] and [`MAX_SOLID_ANGLE`]).
    #[inline]
    fn spherical(&self, p_ref: Vec3A) -> Option<SphericalTriangle> {
        let o = self.p0 - p_ref;
        // most triangle lights are small where they are seen from: a first
        // test by the projected area at the centroid, A |cos| / d^2, costs
        // one square root, where the solid angle costs four and an arctangent
        let centroid = o + (self.e1 + self.e2) * (1.0 / 3.0);
        let d2 = centroid.length_squared();
        if !(self.area * self.n.dot(centroid).abs() >= MIN_SOLID_ANGLE * d2 * d2.sqrt()) {
            return None;
        }
        self.seen_from(o)
    }

    /// The spherical triangle of the vertices at `o`, `o + e1`, `o + e2`
    /// from the reference point, if its solid angle is below the upper bound.
    // out of line: the area path, taken by most samples, stays small
    #[inline(never)]
    fn seen_from(&self, o: Vec3A) -> Option<SphericalTriangle> {
        let a = o.normalize();
        let b = (o + self.e1).normalize();
        let c = (o + self.e2).normalize();
        // Van Oosterom and Strackee (1983): tan(omega / 2) =
        // |a . (b x c)| / (1 + a.b + b.c + c.a) for unit vectors, accurate
        // for small triangles, where the angle excess alpha + beta + gamma - pi
        // cancels
        let triple = a.dot(b.cross(c)).abs();
        let (cos_ab, cos_ca) = (a.dot(b), c.dot(a));
        let solid_angle = 2.0 * triple.atan2(1.0 + cos_ab + b.dot(c) + cos_ca);
        (solid_angle <= MAX_SOLID_ANGLE).then_some(SphericalTriangle {
            a,
            b,
            c,
            cos_ab,
            cos_ca,
            triple,
            solid_angle,
        })
    }

    /// A point on the triangle, its normal and its solid-angle density seen from `p_ref`.
    #[inline]
    pub fn sample(&self, p_ref: Vec3A, u: Vec2) -> (Vec3A, Vec3A, f32) {
        let Some(tri) = self.spherical(p_ref) else {
            let b = square_to_triangle(u);
            let p = self.p0 + b.x * self.e1 + b.y * self.e2;
            return (p, self.n, area_to_solid_angle(p_ref, p, self.n, self.area));
        };
        (
            self.point_along(p_ref, tri.sample(u)),
            self.n,
            1.0 / tri.solid_angle,
        )
    }

    /// Density of [`TriangleLight::sample`] producing `p_light` (normal `n_light`).
    #[inline]
    pub fn pdf(&self, p_ref: Vec3A, p_light: Vec3A, n_light: Vec3A) -> f32 {
        match self.spherical(p_ref) {
            Some(tri) => 1.0 / tri.solid_angle,
            None => area_to_solid_angle(p_ref, p_light, n_light, self.area),
        }
    }

    /// Where the ray from `p_ref` along the unit direction `w` (which points
    /// into the triangle) meets it, by barycentrics clamped into the triangle
    /// so that rounding cannot put the point off the light.
    #[inline]
    fn point_along(&self, p_ref: Vec3A, w: Vec3A) -> Vec3A {
        // Moeller and Trumbore: p_ref + t w = p0 + b1 e1 + b2 e2
        let s = p_ref - self.p0;
        let s1 = w.cross(self.e2);
        let inv = 1.0 / s1.dot(self.e1);
        let b1 = (s.dot(s1) * inv).clamp(0.0, 1.0);
        let b2 = (w.dot(s.cross(self.e1)) * inv).clamp(0.0, 1.0);
        let sum = (b1 + b2).max(1.0);
        self.p0 + (b1 / sum) * self.e1 + (b2 / sum) * self.e2
    }
}

impl SphericalTriangle {
    /// Arvo's map from the unit square to the spherical triangle, uniform in
    /// solid angle: `u.x` chooses the sub-triangle A B C' of area
    /// u.x * omega (C' on the arc A C), `u.y` the point on the arc B C' with
    /// the density that makes the whole uniform.
    #[inline(never)]
    fn sample(&self, u: Vec2) -> Vec3A {
        let (a, b, c) = (self.a, self.b, self.c);
        // the angle alpha at A between the great circles A B and A C, as its
        // cosine and sine: (a x b) . (a x c) = b . c - (a . b)(c . a) and
        // |(a x b) x (a x c)| = |a . (b x c)|, both over |a x b| |a x c|,
        // which the ratio normalizes away (so that cos^2 + sin^2 = 1 to
        // rounding: q below, near 1 for small sub-areas, needs it)
        let (cos_alpha, sin_alpha) = (b.dot(c) - self.cos_ab * self.cos_ca, self.triple);
        let inv = (cos_alpha * cos_alpha + sin_alpha * sin_alpha)
            .sqrt()
            .recip();
        let (cos_alpha, sin_alpha) = (cos_alpha * inv, sin_alpha * inv);
        // Arvo's s = sin(A' - alpha), t = cos(A' - alpha) for the sub-area
        // A', from the half angle, which gives 1 - cos A' = 2 sin^2(A'/2)
        // without cancellation
        let (sh, ch) = (0.5 * u.x * self.solid_angle).sin_cos();
        let (sin_ap, one_minus_cos_ap) = (2.0 * sh * ch, 2.0 * sh * sh);
        let cos_ap = 1.0 - one_minus_cos_ap;
        let s = sin_ap * cos_alpha - cos_ap * sin_alpha;
        let t = cos_ap * cos_alpha + sin_ap * sin_alpha;
        // t - cos(alpha) = 2 sin(A'/2) sin(alpha - A'/2)
        let uu = 2.0 * sh * (ch * sin_alpha - sh * cos_alpha);
        let vv = s + sin_alpha * self.cos_ab;
        // Arvo's q = cos of the arc A C' is num / den; near A (small A') q is
        // near 1 and sqrt(1 - q^2) would keep half its digits, so 1 - q is
        // formed directly: den - num = v (1 - cos A') + u sin A' (the
        // products of s and t with cos(alpha), sin(alpha) collapse to A')
        let den = (vv * s + uu * t) * sin_alpha;
        let one_minus_q = ((vv * one_minus_cos_ap + uu * sin_ap) / den).clamp(0.0, 2.0);
        let q = 1.0 - one_minus_q;
        let sin_arc = (one_minus_q * (2.0 - one_minus_q)).sqrt();
        let c_hat = q * a + sin_arc * orthogonal_part(c, a);
        // the point on the arc from B to C' whose 1 - cos to B is u.y times
        // C''s, 1 - cos of the arc B C' = |C' - B|^2 / 2 (again no cancellation)
        let one_minus_z = u.y * 0.5 * (c_hat - b).length_squared();
        let z = 1.0 - one_minus_z;
        z * b + (one_minus_z * (2.0 - one_minus_z)).max(0.0).sqrt() * orthogonal_part(c_hat, b)
    }
}

/// The unit vector along the part of `v` orthogonal to the unit vector `a`
/// (Gram-Schmidt).
#[inline]
fn orthogonal_part(v: Vec3A, a: Vec3A) -> Vec3A {
    (v - v.dot(a) * a).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(p0: [f32; 3], e1: [f32; 3], e2: [f32; 3]) -> TriangleLight {
        let (p0, e1, e2) = (Vec3A::from(p0), Vec3A::from(e1), Vec3A::from(e2));
        let cross = e1.cross(e2);
        TriangleLight {
            p0,
            e1,
            e2,
            n: cross.normalize(),
            area: 0.5 * cross.length(),
        }
    }

    /// The integral of |cos| / d^2 over the triangle seen from `p_ref`, its
    /// solid angle, in f64 by the centroid rule on the n^2 equal triangles
    /// of a barycentric grid of n = 400.
    fn solid_angle_by_quadrature(t: &TriangleLight, p_ref: Vec3A) -> f64 {
        let n = 400;
        let (p0, e1, e2) = (t.p0.as_dvec3(), t.e1.as_dvec3(), t.e2.as_dvec3());
        let (normal, p_ref) = (t.n.as_dvec3(), p_ref.as_dvec3());
        let da = f64::from(t.area) / (n * n) as f64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n - i {
                let lower = (i as f64 + 1.0 / 3.0, j as f64 + 1.0 / 3.0);
                let upper = (i + j + 1 < n).then_some((i as f64 + 2.0 / 3.0, j as f64 + 2.0 / 3.0));
                for (x, y) in std::iter::once(lower).chain(upper) {
                    let d = p0 + (x / n as f64) * e1 + (y / n as f64) * e2 - p_ref;
                    sum += da * normal.dot(d).abs() / d.length().powi(3);
                }
            }
        }
        sum
    }

    /// The solid angle is the octant triangle's pi / 2 (the unit vectors x,
    /// y, z seen from the origin), and a small triangle's the quadrature of
    /// |cos| / d^2 over it; where that is below the bound, the triangle is
    /// sampled by area.
    #[test]
    fn solid_angle_is_the_integral_of_the_projected_area() {
        let octant = light([1.0, 0.0, 0.0], [-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]);
        let s = octant.spherical(Vec3A::ZERO).unwrap();
        assert!((s.solid_angle - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        // 0.3 x 0.3 off the axis: 0.041 sr from the origin, 0.055 from 0.15 closer
        let small = light([0.1, 0.0, 1.0], [0.3, 0.0, 0.0], [0.0, 0.3, 0.0]);
        for (p_ref, by_solid_angle) in [(Vec3A::ZERO, false), (Vec3A::new(0.0, 0.0, 0.15), true)] {
            let want = solid_angle_by_quadrature(&small, p_ref);
            match small.spherical(p_ref) {
                Some(s) => {
                    assert!(by_solid_angle, "{want} sr sampled by solid angle");
                    let rel = f64::from(s.solid_angle) / want - 1.0;
                    assert!(
                        rel.abs() < 1e-5,
                        "{} against the quadrature's {want}",
                        s.solid_angle
                    );
                }
                None => assert!(!by_solid_angle, "{want} sr sampled by area"),
            }
        }
    }

    /// Arvo's map takes the square's corners to the triangle's vertices
    /// (u.y = 0 gives B; u = (1, 1) gives C, u = (0, 1) gives A), and every
    /// sample lands on the triangle with the density 1 / omega.
    #[test]
    fn arvo_map_covers_the_triangle() {
        let tri = light([-1.0, 2.0, -0.5], [2.0, 0.0, 0.0], [0.0, 0.0, 1.5]);
        let p_ref = Vec3A::new(0.3, 0.5, 0.1);
        let s = tri.spherical(p_ref).unwrap();
        let close = |x: Vec3A, y: Vec3A| (x - y).length() < 1e-5;
        assert!(close(s.sample(Vec2::new(0.3, 0.0)), s.b));
        assert!(close(s.sample(Vec2::new(1.0, 1.0)), s.c));
        assert!(close(s.sample(Vec2::new(0.0, 1.0)), s.a));
        for i in 0..64 {
            let u = Vec2::new((i % 8) as f32 / 7.0, (i / 8) as f32 / 7.0);
            let (p, n, pdf) = tri.sample(p_ref, u);
            assert_eq!(n, tri.n);
            assert!((pdf * s.solid_angle - 1.0).abs() < 1e-6);
            assert_eq!(tri.pdf(p_ref, p, n), pdf);
            // on the triangle's plane, inside it
            let q = p - tri.p0;
            assert!(q.dot(tri.n).abs() < 1e-5, "{p} off the plane");
            let (b1, b2) = (q.x / 2.0, q.z / 1.5);
            assert!(b1 >= -1e-6 && b2 >= -1e-6 && b1 + b2 <= 1.0 + 1e-6, "{p}");
        }
    }

    /// Outside the range of solid angles both the sample and the density are
    /// those of area sampling.
    #[test]
    fn small_and_huge_solid_angles_sample_by_area() {
        let tri = light([-1.0, 2.0, -0.5], [2.0, 0.0, 0.0], [0.0, 0.0, 1.5]);
        for p_ref in [Vec3A::new(0.0, 8.0, 0.0), Vec3A::new(0.0, 1.9999, 0.0)] {
            assert!(tri.spherical(p_ref).is_none(), "{p_ref}");
            let (p, n, pdf) = tri.sample(p_ref, Vec2::new(0.25, 0.5));
            assert_eq!(pdf, area_to_solid_angle(p_ref, p, n, tri.area));
            assert_eq!(tri.pdf(p_ref, p, n), pdf);
        }
    }
}
