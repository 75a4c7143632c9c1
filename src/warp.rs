//! Warps: maps from the unit square to the domains the renderer integrates
//! over (disk, hemisphere, sphere, cone, triangle), each with its density
//! (Mitsuba 3 calls this module `warp`). The formulas follow pbrt-v4 (Pharr,
//! Jakob, Humphreys), chapters A.5 and 2; the densities are derived in
//! [docs/theory/rendering-equation.md](../docs/theory/rendering-equation.md).

use std::f32::consts::{FRAC_1_PI, FRAC_PI_4, PI};

use glam::{Vec2, Vec3A, Vec4};

pub(crate) const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// (cos x, sin x) for |x| <= pi/4, from the minimax polynomials of Cephes
/// `cosf`/`sinf` (Moshier 1989; about 1 ulp on this range). The concentric map
/// only needs this range, so it skips libm's range reduction and call.
#[inline]
fn cos_sin_quarter(x: f32) -> (f32, f32) {
    let z = x * x;
    let s = x + x * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let c = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    (c, s)
}

/// Concentric square-to-disk map (Shirley and Chiu 1997).
#[inline]
pub(crate) fn square_to_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    // theta = pi/4 (y/x) in the wedges about the x axis and pi/2 - pi/4 (x/y)
    // about the y axis; the latter swaps cos and sin of the small angle. The
    // wedge is chosen by a SIMD mask, not a jump: which one a sample falls in is
    // a coin flip (LLVM turns a scalar `if`, or a bit select, into a jump).
    let about_x = Vec4::splat(o.x.abs()).cmpgt(Vec4::splat(o.y.abs()));
    let rq = Vec4::select(
        about_x,
        Vec4::new(o.x, o.y, 0.0, 0.0),
        Vec4::new(o.y, o.x, 0.0, 0.0),
    );
    let (c, s) = cos_sin_quarter(FRAC_PI_4 * (rq.y / rq.x));
    let cs = Vec4::select(
        about_x,
        Vec4::new(c, s, 0.0, 0.0),
        Vec4::new(s, c, 0.0, 0.0),
    );
    rq.x * Vec2::new(cs.x, cs.y)
}

/// Cosine-weighted hemisphere about +z (Malley's method); pdf = cos(theta)/pi.
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3A {
    let d = square_to_disk_concentric(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3A::new(d.x, d.y, z)
}

#[inline]
pub(crate) fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// Uniform direction on the unit sphere; pdf = 1/(4 pi).
#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3A {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3A::new(r * phi.cos(), r * phi.sin(), z)
}

pub(crate) const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// Uniform barycentrics (b0, b1) on a triangle; the point is
/// b0 v0 + b1 v1 + (1 - b0 - b1) v2. Low-distortion map of Heitz (2019),
/// "A Low-Distortion Map Between Triangle and Square".
#[inline]
pub(crate) fn square_to_triangle(u: Vec2) -> Vec2 {
    // Heitz's two cases, (u0/2, u1 - u0/2) if u0 < u1 and (u0 - u1/2, u1/2)
    // otherwise, are both u - min(u0, u1)/2 (x - x/2 = x/2 exactly): no branch
    // on a coin flip
    let m = 0.5 * u.x.min(u.y);
    // keep inside the triangle despite rounding
    let b0 = (u.x - m).clamp(0.0, 1.0);
    let b1 = (u.y - m).clamp(0.0, 1.0 - b0);
    Vec2::new(b0, b1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_range_cos_sin_matches_libm() {
        for i in 0..=2000 {
            let x = (i as f32 / 1000.0 - 1.0) * FRAC_PI_4;
            let (c, s) = cos_sin_quarter(x);
            assert!((c - x.cos()).abs() <= 2.0 * f32::EPSILON, "cos {x}");
            assert!(
                (s - x.sin()).abs() <= 2.0 * f32::EPSILON * x.abs().max(f32::MIN_POSITIVE),
                "sin {x}"
            );
        }
    }

    #[test]
    fn warps_land_in_their_domains() {
        for i in 0..64 {
            for j in 0..64 {
                let u = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0);
                let w = square_to_cosine_hemisphere(u);
                assert!(w.z >= 0.0 && (w.length() - 1.0).abs() < 1e-4);
                let b = square_to_triangle(u);
                assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
            }
        }
    }
}
