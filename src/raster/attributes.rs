//! The vertex attributes that clipping and rasterization interpolate, laid
//! out per shading method in one array.

use glam::Vec3A;

// shading method carries only what it reads: flat P, UV (5 floats); Phong
// P, UV, N, T (12); Gouraud P, UV, N and its LitTerms (17).
pub(super) const P: usize = 0; // eye-space position
pub(super) const UV: usize = 3;
pub(super) const N: usize = 5; // eye-space normal (not flipped to the viewer)
pub(super) const T: usize = 8; // Phong: eye-space tangent xyz, handedness w
pub(super) const AMB: usize = 8; // Gouraud: LitTerms
pub(super) const DIF: usize = 11;
pub(super) const SPE: usize = 14;
pub(super) const FLAT_ATTRS: usize = 5;
pub(super) const PHONG_ATTRS: usize = 12;
pub(super) const GOURAUD_ATTRS: usize = 17;

#[inline]
pub(super) fn get3<const A: usize>(a: &[f32; A], at: usize) -> Vec3A {
    Vec3A::new(a[at], a[at + 1], a[at + 2])
}

#[inline]
pub(super) fn put3<const A: usize>(a: &mut [f32; A], at: usize, v: Vec3A) {
    a[at..at + 3].copy_from_slice(&v.to_array());
}
