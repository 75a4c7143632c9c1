//! Ray-surface geometry shared by the acceleration structure, the lights and
//! the integrator: the hit record, robust ray-sphere intersection, and the
//! ray-origin offset that keeps a ray from re-hitting its own surface.

use glam::{Vec2, Vec3A};
use obvhs::ray::Ray;

/// A surface point found by a ray (the acceleration structure's closest hit):
/// what shading, lights and the film need to know of it.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    pub t: f32,
    pub p: Vec3A,
    /// Unit geometric normal: the winding normal (v1-v0)x(v2-v0) for triangles,
    /// outward for spheres. One-sided emitters emit on this side.
    pub ng: Vec3A,
    /// Unit shading normal (interpolated vertex normal, else `ng`).
    pub ns: Vec3A,
    pub uv: Vec2,
    /// Canonical primitive id.
    pub prim: u32,
    pub material: u32,
}

/// Ray-sphere intersection in the numerically careful form of Haines et al.,
/// "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems ch. 7:
/// the discriminant is computed from the distance of the centre to the ray line,
/// which avoids catastrophic cancellation for distant or grazing rays.
/// `ray.direction` must be unit length. Returns the nearest t in [tmin, tmax] or infinity.
#[inline]
pub fn intersect_sphere(center: Vec3A, radius: f32, ray: &Ray) -> f32 {
    let f = ray.origin - center;
    let b = -f.dot(ray.direction);
    let c = f.length_squared() - radius * radius;
    let l = f + b * ray.direction; // centre-to-line offset
    let disc = radius * radius - l.length_squared();
    if disc < 0.0 {
        return f32::INFINITY;
    }
    let q = b + b.signum() * disc.sqrt();
    let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q) };
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if t0 >= ray.tmin && t0 <= ray.tmax {
        t0
    } else if t1 >= ray.tmin && t1 <= ray.tmax {
        t1
    } else {
        f32::INFINITY
    }
}

/// Offsets a surface point along its geometric normal `n` so a ray leaving it
/// does not re-hit the same surface: Wächter and Binder, "A Fast and Robust
/// Method for Avoiding Self-Intersection", Ray Tracing Gems ch. 6. The offset is
/// a fixed number of ULPs of each coordinate, so it scales with the point's
/// magnitude (a millimetre-scale Cornell box and a unit sphere both stay closed).
/// `n` must point to the side the new ray leaves on.
#[inline]
pub fn offset_ray_origin(p: Vec3A, n: Vec3A) -> Vec3A {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    // Both cases for all three coordinates, then a select: no data-dependent jumps.
    let ulps = add_ulps(p, INT_SCALE * n);
    Vec3A::select(
        p.abs().cmplt(Vec3A::splat(ORIGIN)),
        p + FLOAT_SCALE * n,
        ulps,
    )
}

/// Moves each coordinate of `p` by `trunc(of)` ULPs towards the sign of `of`
/// (along the normal): the integer case of [`offset_ray_origin`]. Adding to the bit
/// pattern grows |p|, so a negative p subtracts (two's-complement negation by
/// xor and subtract with `neg`, wrapping). On x86-64 all lanes at once in SSE2.
#[cfg(target_arch = "x86_64")]
#[inline]
fn add_ulps(p: Vec3A, of: Vec3A) -> Vec3A {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of x86-64; the intrinsics only compute on registers.
    unsafe {
        let p: __m128 = p.into();
        let of_i = _mm_cvttps_epi32(of.into());
        let neg = _mm_castps_si128(_mm_cmplt_ps(p, _mm_setzero_ps())); // -1 if p < 0, else 0
        let step = _mm_sub_epi32(_mm_xor_si128(of_i, neg), neg);
        _mm_castsi128_ps(_mm_add_epi32(_mm_castps_si128(p), step)).into()
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline]
fn add_ulps(p: Vec3A, of: Vec3A) -> Vec3A {
    let lane = |p: f32, of: f32| -> f32 {
        let neg = -((p < 0.0) as i32);
        let bits = p.to_bits() as i32;
        f32::from_bits(bits.wrapping_add(((of as i32) ^ neg).wrapping_sub(neg)) as u32)
    };
    Vec3A::new(lane(p.x, of.x), lane(p.y, of.y), lane(p.z, of.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_hits_from_outside_and_inside() {
        let c = Vec3A::new(0.0, 0.0, 5.0);
        let r = Ray::new(Vec3A::ZERO, Vec3A::Z, 0.0, f32::INFINITY);
        assert!((intersect_sphere(c, 1.0, &r) - 4.0).abs() < 1e-5);
        let inside = Ray::new(c, Vec3A::X, 0.0, f32::INFINITY);
        assert!((intersect_sphere(c, 1.0, &inside) - 1.0).abs() < 1e-5);
        let miss = Ray::new(Vec3A::ZERO, Vec3A::X, 0.0, f32::INFINITY);
        assert_eq!(intersect_sphere(c, 1.0, &miss), f32::INFINITY);
        let short = Ray::new(Vec3A::ZERO, Vec3A::Z, 0.0, 3.0);
        assert_eq!(intersect_sphere(c, 1.0, &short), f32::INFINITY);
    }

    /// The branchy per-coordinate form of RTG ch. 6, listing 6-1.
    fn offset_reference(p: Vec3A, n: Vec3A) -> Vec3A {
        let off = |p: f32, n: f32| -> f32 {
            if p.abs() < 1.0 / 32.0 {
                p + n / 65536.0
            } else {
                let of_i = (256.0 * n) as i32;
                let bits = p.to_bits() as i32;
                f32::from_bits(if p < 0.0 { bits - of_i } else { bits + of_i } as u32)
            }
        };
        Vec3A::new(off(p.x, n.x), off(p.y, n.y), off(p.z, n.z))
    }

    #[test]
    fn offset_is_bitwise_the_reference() {
        let mut s = crate::sampler::Sampler::new(3, 0, 0);
        let specials = [
            0.0,
            -0.0,
            1.0 / 32.0,
            -1.0 / 32.0,
            0.03,
            -0.03,
            1e-30,
            3e5,
            -3e5,
        ];
        for i in 0..100_000 {
            let mut r = || {
                let u = s.next_1d();
                match i % 4 {
                    0 => specials[(u * specials.len() as f32) as usize % specials.len()],
                    1 => (u - 0.5) * 0.2,
                    _ => (u - 0.5) * 2e3,
                }
            };
            let p = Vec3A::new(r(), r(), r());
            let n = crate::warp::square_to_uniform_sphere(s.next_2d());
            let (a, b) = (offset_ray_origin(p, n), offset_reference(p, n));
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits),
                "{p} {n}"
            );
        }
    }

    #[test]
    fn offset_moves_to_the_normal_side_at_any_scale() {
        for scale in [1e-3f32, 1.0, 500.0, 1e5] {
            let p = Vec3A::new(0.3, -0.7, 0.2) * scale;
            let n = Vec3A::new(0.0, 1.0, 0.0);
            let q = offset_ray_origin(p, n);
            assert!(q.y > p.y && (q - p).length() < 1e-3 * scale.max(1.0));
        }
    }
}
