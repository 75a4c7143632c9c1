//! Clipping in homogeneous (clip) coordinates, before the perspective divide
//! (Sutherland and Hodgman 1974; Blinn and Newell 1978, "Clipping using
//! homogeneous coordinates"). The view volume is -w <= x, y, z <= w (OpenGL);
//! the near plane is z = -w. Clipping before the divide is what keeps a
//! triangle that crosses the eye plane (w = 0) from wrapping around.

use glam::Vec4;
use smallvec::SmallVec;

/// A clip-space vertex carrying `N` attributes that are interpolated linearly
/// in clip space (which is correct: clip coordinates are affine in eye space).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ClipVertex<const N: usize> {
    pub pos: Vec4,
    pub attrs: [f32; N],
}

impl<const N: usize> ClipVertex<N> {
    #[inline]
    fn lerp(&self, other: &Self, t: f32) -> Self {
        let mut attrs = self.attrs;
        for (a, b) in attrs.iter_mut().zip(other.attrs.iter()) {
            *a += (b - *a) * t;
        }
        Self {
            pos: self.pos.lerp(other.pos, t),
            attrs,
        }
    }
}

/// Signed distances to the six planes; a point is inside when all are >= 0.
/// Order: left, right, bottom, top, near, far.
#[inline]
fn plane_distances(p: Vec4) -> [f32; 6] {
    [
        p.w + p.x,
        p.w - p.x,
        p.w + p.y,
        p.w - p.y,
        p.w + p.z,
        p.w - p.z,
    ]
}

/// Bit k set if the point is outside plane k.
#[inline]
pub(crate) fn outcode(p: Vec4) -> u8 {
    plane_distances(p)
        .iter()
        .enumerate()
        .fold(0, |c, (k, d)| if *d < 0.0 { c | 1 << k } else { c })
}

/// A clipped polygon (a triangle gains at most one vertex per plane).
pub(crate) type Polygon<const N: usize> = SmallVec<[ClipVertex<N>; 9]>;

/// Clips triangle `tri` against the view volume; returns the polygon (empty
/// if nothing is visible). The vertex order, hence the winding, is kept.
pub(crate) fn clip_triangle<const N: usize>(tri: [ClipVertex<N>; 3]) -> Polygon<N> {
    let codes = tri.map(|v| outcode(v.pos));
    let mut poly: Polygon<N> = tri.into_iter().collect();
    if codes[0] & codes[1] & codes[2] != 0 {
        poly.clear(); // all outside one plane
        return poly;
    }
    let crossing = codes[0] | codes[1] | codes[2];
    for plane in 0..6 {
        if crossing & (1 << plane) == 0 {
            continue;
        }
        let mut out = Polygon::<N>::new();
        for i in 0..poly.len() {
            let a = poly[i];
            let b = poly[(i + 1) % poly.len()];
            let da = plane_distances(a.pos)[plane];
            let db = plane_distances(b.pos)[plane];
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                out.push(a.lerp(&b, da / (da - db)));
            }
        }
        poly = out;
        if poly.len() < 3 {
            poly.clear();
            return poly;
        }
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32, w: f32, a: f32) -> ClipVertex<1> {
        ClipVertex {
            pos: Vec4::new(x, y, z, w),
            attrs: [a],
        }
    }

    #[test]
    fn inside_triangle_is_unchanged_and_outside_is_dropped() {
        let t = [
            v(0.0, 0.0, 0.0, 1.0, 0.0),
            v(0.5, 0.0, 0.0, 1.0, 1.0),
            v(0.0, 0.5, 0.0, 1.0, 2.0),
        ];
        assert_eq!(clip_triangle(t).as_slice(), &t);
        let far_left = [
            v(-5.0, 0.0, 0.0, 1.0, 0.0),
            v(-4.0, 0.0, 0.0, 1.0, 0.0),
            v(-4.0, 1.0, 0.0, 1.0, 0.0),
        ];
        assert!(clip_triangle(far_left).is_empty());
    }

    #[test]
    fn near_plane_cut_lands_on_the_near_plane_and_interpolates_attributes() {
        let (near, far) = (1.0, 10.0);
        let proj = glam::camera::rh::proj::opengl::perspective(1.0, 1.0, near, far);
        // eye-space points; the third is behind the eye (z > 0); attribute = eye z
        let eye = [
            glam::Vec3::new(0.0, 0.0, -2.0),
            glam::Vec3::new(0.5, 0.0, -3.0),
            glam::Vec3::new(0.0, 0.5, 1.0),
        ];
        let t = eye.map(|p| ClipVertex {
            pos: proj * p.extend(1.0),
            attrs: [p.z],
        });
        let poly = clip_triangle(t);
        assert_eq!(
            poly.len(),
            4,
            "two vertices kept, two new ones on the near plane"
        );
        let on_near: Vec<_> = poly
            .iter()
            .filter(|q| (q.attrs[0] + near).abs() < 1e-4)
            .collect();
        assert_eq!(on_near.len(), 2);
        for q in &poly {
            assert!(q.pos.w >= near - 1e-4, "w = {}", q.pos.w);
            assert!(plane_distances(q.pos).iter().all(|d| *d >= -1e-4));
            // clip coordinates are affine in eye space, so w = -z_eye still holds
            assert!((q.pos.w + q.attrs[0]).abs() < 1e-4);
        }
    }
}
