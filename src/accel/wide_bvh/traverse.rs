//! Traversal: the slab test of a node's boxes (four per SSE operation, an
//! eight-wide node in one AVX operation), the lane-wise test of a pack of
//! four triangles, and the two queries, closest hit (front to back, hit
//! children sorted by entry distance) and occlusion (stops at any hit).

use std::mem::MaybeUninit;

use glam::{Vec2, Vec4};
use obvhs::ray::Ray;

use super::layout::{Bvh, LEAF, Node, Tri4};
use super::stack::{Entry, INLINE_STACK, Stack};
use crate::accel::{PrimInfo, TriGeom};
use crate::shape::intersect_sphere;

/// Robust traversal (Ize, "Robust BVH Ray Traversal", JCGT 2013): widening each
/// box's far distance by 1 + 2 gamma(3) makes the slab test conservative under
/// rounding, so a triangle lying in a box face (every Cornell wall) is never
/// culled by its own box.
const FAR_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// A closest hit: primitive position, t, the barycentrics (b1, b2) of a
/// triangle hit (zero for a sphere), and the triangle with its hit-record
/// data where the tree has them at hand (None: the caller looks them up by
/// position).
#[derive(Clone, Copy)]
pub(crate) struct Found {
    pub id: u32,
    pub t: f32,
    pub b: Vec2,
    pub tri: Option<TriGeom>,
    pub(crate) info: Option<PrimInfo>,
}

/// The ray in broadcast form, with the near and far planes per axis.
struct Ray4 {
    o: [Vec4; 3],
    d: [Vec4; 3],
    inv: [Vec4; 3],
    /// Byte offsets into a node's `bounds` of the near and far plane per
    /// axis: precomputed, so a node test adds them to the node's address
    /// instead of scaling a plane index at each of its six loads.
    near: [usize; 3],
    far: [usize; 3],
    tmin: f32,
}

impl Ray4 {
    /// `plane_bytes`: the size of one bounds plane of the tree's nodes.
    #[inline(always)]
    fn new(ray: &Ray, plane_bytes: usize) -> Self {
        let (o, d, i) = (ray.origin, ray.direction, ray.inv_direction);
        let near = [
            (i.x < 0.0) as usize,
            2 + (i.y < 0.0) as usize,
            4 + (i.z < 0.0) as usize,
        ];
        Self {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            d: [Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z)],
            inv: [Vec4::splat(i.x), Vec4::splat(i.y), Vec4::splat(i.z)],
            near: near.map(|k| k * plane_bytes),
            far: near.map(|k| (k ^ 1) * plane_bytes),
            tmin: ray.tmin,
        }
    }
}

/// A node test's entry distances, one per child slot, aligned for one AVX store.
#[repr(C, align(32))]
struct Lanes<const H: usize>([[f32; 4]; H]);

impl<const H: usize> Node<H> {
    /// Slab test of the boxes against `[ray.tmin, tmax]` (Kay and Kajiya
    /// 1986), four per SSE operation, or with `AVX` an eight-wide node in
    /// one AVX operation (the same floating-point operations, so the same
    /// bits): returns the bitmask of hit children and their entry distances.
    #[inline(always)]
    fn intersect<const AVX: bool>(&self, r: &Ray4, tmax: f32) -> (u32, Lanes<H>) {
        #[cfg(target_arch = "x86_64")]
        if AVX && H == 2 {
            // SAFETY: `AVX` is only set in code compiled with the avx feature,
            // which `Bvh::avx` enables only on CPUs that have it.
            return unsafe { self.intersect8_avx(r, tmax) };
        }
        let ([nx, ny, nz], [fx, fy, fz]) = (r.near, r.far);
        let mut mask = 0;
        let mut near = Lanes([[0.0; 4]; H]);
        for (h, out) in near.0.iter_mut().enumerate() {
            let b = |offset: usize| self.plane(offset)[h];
            let tx0 = (b(nx) - r.o[0]) * r.inv[0];
            let ty0 = (b(ny) - r.o[1]) * r.inv[1];
            let tz0 = (b(nz) - r.o[2]) * r.inv[2];
            let tx1 = (b(fx) - r.o[0]) * r.inv[0];
            let ty1 = (b(fy) - r.o[1]) * r.inv[1];
            let tz1 = (b(fz) - r.o[2]) * r.inv[2];
            let tnear = tx0.max(ty0).max(tz0.max(Vec4::splat(r.tmin)));
            let tfar = tx1.min(ty1).min(tz1.min(Vec4::splat(tmax))) * FAR_SCALE;
            mask |= tnear.cmple(tfar).bitmask() << (4 * h);
            *out = tnear.into();
        }
        (mask, near)
    }

    /// [`Node::intersect`] of an eight-wide node (H = 2) with 8-lane AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    fn intersect8_avx(&self, r: &Ray4, tmax: f32) -> (u32, Lanes<H>) {
        use std::arch::x86_64::*;
        // free for H = 2; the stores below would overrun `near` for H = 1
        assert_eq!(H, 2);
        // SAFETY: H = 2, so each bounds plane is eight contiguous f32, 32-byte
        // aligned (the node is, and a plane is 32 bytes).
        let plane = |k: usize| unsafe { _mm256_load_ps(self.plane(k).as_ptr().cast()) };
        let splat = |v: Vec4| _mm256_set1_ps(v.x);
        let ([nx, ny, nz], [fx, fy, fz]) = (r.near, r.far);
        let (o, inv) = (r.o.map(splat), r.inv.map(splat));
        let slab = |k: usize, a: usize| _mm256_mul_ps(_mm256_sub_ps(plane(k), o[a]), inv[a]);
        let (tx0, ty0, tz0) = (slab(nx, 0), slab(ny, 1), slab(nz, 2));
        let (tx1, ty1, tz1) = (slab(fx, 0), slab(fy, 1), slab(fz, 2));
        // operand order as `Vec4::max` / `Vec4::min` (which lane wins on NaN)
        let tnear = _mm256_max_ps(
            _mm256_max_ps(tx0, ty0),
            _mm256_max_ps(tz0, _mm256_set1_ps(r.tmin)),
        );
        let tfar = _mm256_mul_ps(
            _mm256_min_ps(
                _mm256_min_ps(tx1, ty1),
                _mm256_min_ps(tz1, _mm256_set1_ps(tmax)),
            ),
            _mm256_set1_ps(FAR_SCALE),
        );
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(tnear, tfar)) as u32;
        let mut near = Lanes([[0.0; 4]; H]);
        // SAFETY: `near` is eight contiguous f32, 32-byte aligned.
        unsafe { _mm256_store_ps(near.0.as_mut_ptr().cast(), tnear) };
        (mask, near)
    }
}

impl Tri4 {
    /// Lane-wise `RtTriangle::intersect` (Möller and Trumbore 1997, same
    /// operation order): returns the lanes hit within `[r.tmin, tmax]`, their
    /// t, and the barycentrics `RtTriangle::compute_barycentric` would give.
    #[inline(always)]
    fn intersect(&self, r: &Ray4, tmax: f32) -> (u32, Vec4, Vec4, Vec4) {
        let [ox, oy, oz] = r.o;
        let [dx, dy, dz] = r.d;
        let cx = self.v0[0] - ox;
        let cy = self.v0[1] - oy;
        let cz = self.v0[2] - oz;
        // r = d x c
        let rx = dy * cz - cy * dz;
        let ry = dz * cx - cz * dx;
        let rz = dx * cy - cx * dy;
        let [nx, ny, nz] = self.ng;
        let inv_det = Vec4::ONE / (nx * dx + ny * dy + nz * dz);
        let [e1x, e1y, e1z] = self.e1;
        let [e2x, e2y, e2z] = self.e2;
        let u = (rx * e2x + ry * e2y + rz * e2z) * inv_det;
        let v = (rx * e1x + ry * e1y + rz * e1z) * inv_det;
        let w = Vec4::ONE - u - v;
        let t = (nx * cx + ny * cy + nz * cz) * inv_det;
        // a set sign bit (also -0.0) is outside, as in RtTriangle::intersect
        let outside = u.is_negative_bitmask() | v.is_negative_bitmask() | w.is_negative_bitmask();
        let valid = inv_det.cmpne(Vec4::ZERO).bitmask()
            & t.cmpge(Vec4::splat(r.tmin)).bitmask()
            & t.cmple(Vec4::splat(tmax)).bitmask();
        (valid & !outside, t, u, v)
    }
}

impl<const H: usize> Bvh<H> {
    /// Closest hit in `[ray.tmin, ray.tmax]`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Found> {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only where the CPU has it.
            return unsafe { self.intersect_avx(ray) };
        }
        self.intersect_in::<false>(ray)
    }

    /// True if anything lies in `[ray.tmin, ray.tmax]`; stops at the first hit.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only where the CPU has it.
            return unsafe { self.occluded_avx(ray) };
        }
        self.occluded_in::<false>(ray)
    }

    /// The traversal compiled with AVX, so the eight-wide node test inlines.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn intersect_avx(&self, ray: &Ray) -> Option<Found> {
        self.intersect_in::<true>(ray)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn occluded_avx(&self, ray: &Ray) -> bool {
        self.occluded_in::<true>(ray)
    }

    // The two queries pick their stack storage alike, but each spells it out:
    // through a shared helper taking a closure, a Cornell render took 7 % more
    // instructions (measured).
    #[inline(always)]
    fn intersect_in<const AVX: bool>(&self, ray: &Ray) -> Option<Found> {
        if self.stack_need.entries() <= INLINE_STACK {
            self.intersect_with::<AVX>(ray, &mut [MaybeUninit::uninit(); INLINE_STACK])
        } else {
            self.intersect_with::<AVX>(
                ray,
                &mut vec![MaybeUninit::uninit(); self.stack_need.entries()],
            )
        }
    }

    #[inline(always)]
    fn occluded_in<const AVX: bool>(&self, ray: &Ray) -> bool {
        if self.stack_need.entries() <= INLINE_STACK {
            self.occluded_with::<AVX>(ray, &mut [MaybeUninit::uninit(); INLINE_STACK])
        } else {
            self.occluded_with::<AVX>(
                ray,
                &mut vec![MaybeUninit::uninit(); self.stack_need.entries()],
            )
        }
    }

    #[inline(always)]
    fn intersect_with<const AVX: bool>(
        &self,
        ray: &Ray,
        buf: &mut [MaybeUninit<Entry>],
    ) -> Option<Found> {
        let r = Ray4::new(ray, Node::<H>::PLANE_BYTES);
        let mut stack = Stack::new(buf, self.stack_need);
        let mut best_t = ray.tmax;
        let mut best = u32::MAX;
        let mut best_uv = Vec2::ZERO;
        // the best hit's pack and lane (a sphere: no pack)
        let (mut best_pack, mut best_lane) = (usize::MAX, 0);
        let mut cur = 0u32;
        loop {
            if cur & LEAF != 0 {
                let (packs, spheres) = self.leaf(cur);
                for (pi, p) in self.packs[packs.clone()].iter().enumerate() {
                    let (mut mask, t, u, v) = p.intersect(&r, best_t);
                    // arrays, not `Vec4` indexing: glam's `Index` is a jump table
                    // on the lane, an indirect branch that mispredicts
                    let (t, u, v): ([f32; 4], [f32; 4], [f32; 4]) = (t.into(), u.into(), v.into());
                    while mask != 0 {
                        let l = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if t[l] < best_t {
                            best_t = t[l];
                            best = p.id[l];
                            best_uv = Vec2::new(u[l], v[l]);
                            (best_pack, best_lane) = (packs.start + pi, l);
                        }
                    }
                }
                if !spheres.is_empty() {
                    let before = best;
                    best = self.spheres_closest(spheres, ray, &mut best_t, best);
                    if best != before {
                        best_uv = Vec2::ZERO;
                        best_pack = usize::MAX;
                    }
                }
            } else {
                let node = self.node_at(cur);
                let (mask, tnear) = node.intersect::<AVX>(&r, best_t);
                if mask != 0 {
                    if mask & (mask - 1) == 0 {
                        cur = node.child(mask.trailing_zeros() as usize);
                        continue;
                    }
                    cur = push_sorted(&mut stack, node, mask, tnear.0.as_flattened());
                    continue;
                }
            }
            // next node that may still hold a closer hit
            loop {
                let Some(e) = stack.pop() else {
                    return (best != u32::MAX).then(|| Found {
                        id: best,
                        t: best_t,
                        b: best_uv,
                        tri: self.packs.get(best_pack).map(|p| p.triangle(best_lane)),
                        info: self.packs.get(best_pack).map(|p| p.info[best_lane]),
                    });
                };
                if e.t <= best_t * FAR_SCALE {
                    cur = e.node;
                    break;
                }
            }
        }
    }

    #[inline(never)]
    fn spheres_closest(
        &self,
        spheres: std::ops::Range<usize>,
        ray: &Ray,
        best_t: &mut f32,
        mut best: u32,
    ) -> u32 {
        for s in &self.spheres[spheres] {
            let r = Ray {
                tmax: *best_t,
                ..*ray
            };
            let t = intersect_sphere(s.center, s.radius, &r);
            if t < *best_t {
                *best_t = t;
                best = s.id;
            }
        }
        best
    }

    #[inline(always)]
    fn occluded_with<const AVX: bool>(&self, ray: &Ray, buf: &mut [MaybeUninit<Entry>]) -> bool {
        let r = Ray4::new(ray, Node::<H>::PLANE_BYTES);
        let mut stack = Stack::new(buf, self.stack_need);
        let mut cur = 0u32;
        loop {
            if cur & LEAF != 0 {
                let (packs, spheres) = self.leaf(cur);
                // strictly before tmax, as obvhs's `ray_traverse_miss`
                let before = Vec4::splat(ray.tmax);
                for p in &self.packs[packs] {
                    let (mask, t, _, _) = p.intersect(&r, ray.tmax);
                    if mask & t.cmplt(before).bitmask() != 0 {
                        return true;
                    }
                }
                for s in &self.spheres[spheres] {
                    if intersect_sphere(s.center, s.radius, ray) < ray.tmax {
                        return true;
                    }
                }
            } else {
                let node = self.node_at(cur);
                let (mut mask, _) = node.intersect::<AVX>(&r, ray.tmax);
                if mask != 0 {
                    cur = node.child(mask.trailing_zeros() as usize);
                    mask &= mask - 1;
                    while mask != 0 {
                        let l = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        stack.push(Entry {
                            node: node.child(l),
                            t: 0.0,
                        });
                    }
                    continue;
                }
            }
            match stack.pop() {
                Some(e) => cur = e.node,
                None => return false,
            }
        }
    }
}

/// Whether this CPU runs the AVX node test of eight-wide nodes.
pub(in crate::accel) fn avx_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Pushes the hit children (two or more) farthest first and returns the
/// nearest, so the closest-hit search descends front to back.
#[inline(always)]
fn push_sorted<const H: usize>(
    stack: &mut Stack,
    node: &Node<H>,
    mut mask: u32,
    tnear: &[f32],
) -> u32 {
    if mask.count_ones() == 2 {
        // the common case, with one comparison (ties as the sort below: later lane first)
        let a = mask.trailing_zeros() as usize;
        let b = (mask & (mask - 1)).trailing_zeros() as usize;
        let (near, far) = if tnear[a] < tnear[b] { (a, b) } else { (b, a) };
        stack.push(Entry {
            node: node.child(far),
            t: tnear[far],
        });
        return node.child(near);
    }
    let mut e = [Entry { node: 0, t: 0.0 }; 8];
    let mut n = 0;
    while mask != 0 {
        let l = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let new = Entry {
            node: node.child(l),
            t: tnear[l],
        };
        // insertion sort, descending t
        let mut j = n;
        while j > 0 && e[j - 1].t < new.t {
            e[j] = e[j - 1];
            j -= 1;
        }
        e[j] = new;
        n += 1;
    }
    for &x in &e[..n - 1] {
        stack.push(x);
    }
    e[n - 1].node
}
