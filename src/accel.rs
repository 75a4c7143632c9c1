//! The acceleration structure: every triangle and analytic sphere of the scene
//! in one 8-wide compressed BVH (obvhs `CwBvh`), with closest-hit and occlusion
//! queries. Primitives are stored in BVH order, so a leaf's primitives are
//! contiguous in memory.
//!
//! Each primitive also has a *canonical id*: triangles numbered mesh by mesh in
//! scene order, then spheres. Lights and materials are indexed by it, so nothing
//! outside this module depends on the BVH's internal order.

use std::time::Duration;

use glam::{Vec2, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::rt_triangle::RtTriangle;
use obvhs::{Boundable, BvhBuildParams};

use crate::scene::Scene;
use crate::shape::intersect_sphere;

mod bvh4;
use bvh4::Bvh4;

#[derive(Clone, Copy)]
enum Prim {
    Tri(RtTriangle),
    Sphere { center: Vec3A, radius: f32 },
}

impl Boundable for Prim {
    fn aabb(&self) -> Aabb {
        match self {
            Prim::Tri(t) => t.aabb(),
            Prim::Sphere { center, radius } => Aabb::new(
                *center - Vec3A::splat(*radius),
                *center + Vec3A::splat(*radius),
            ),
        }
    }
}

/// Per-triangle shading data, by canonical id.
#[derive(Clone, Copy)]
struct TriShading {
    /// Unit winding normal, precomputed: every hit needs it.
    ng: Vec3A,
    /// World-space unit vertex normals, if the mesh has them.
    normals: Option<[Vec3; 3]>,
    uvs: [Vec2; 3],
}

/// A surface point found by [`Accel::intersect`].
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

/// Which obvhs tree to build. The benchmarks (`cargo bench --bench bvh`) compare them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BvhKind {
    /// rendeq's 4-wide BVH with SoA 4-triangle leaves (Embree's BVH4 +
    /// Triangle4), collapsed from an obvhs binary BVH; 4-lane SIMD tests.
    #[default]
    Quad,
    /// obvhs's 8-wide compressed BVH (CWBVH, Ylitie et al. 2017), SSE node tests.
    Wide,
    /// obvhs's binary BVH.
    Binary,
}

enum Tree {
    Quad(Bvh4),
    Obvhs(ObvhsTree),
}

/// The trees obvhs traverses itself.
enum ObvhsTree {
    Wide(CwBvh),
    Binary(Bvh2),
}

pub struct Accel {
    bvh: Option<Tree>,
    /// Primitives in BVH order.
    prims: Vec<Prim>,
    /// BVH order -> canonical id.
    canonical: Vec<u32>,
    /// Canonical id -> material.
    materials: Vec<u32>,
    tri_shading: Vec<TriShading>,
    /// Time spent building the BVH (core build, as obvhs reports it).
    pub build_time: Duration,
}

/// A ray ready for [`Accel::intersect_ray`]: origin, unit direction, the
/// direction's inverse and the range. A caller that knows its next ray early
/// makes it early, so the division is done before the query needs it (the
/// integrator makes its bounce ray before next-event estimation).
#[derive(Debug, Clone, Copy)]
pub struct TraceRay(Ray);

impl TraceRay {
    /// The ray `origin + t*dir`, t in [0, tmax]; `dir` must be unit length.
    #[inline]
    pub fn new(origin: Vec3A, dir: Vec3A, tmax: f32) -> Self {
        Self(ray(origin, dir, tmax))
    }

    #[inline]
    pub fn direction(&self) -> Vec3A {
        self.0.direction
    }
}

/// `Ray::new(origin, dir, 0.0, tmax)`, with obvhs's `safe_inverse` (1/x, or
/// sign(x)/epsilon where |x| <= epsilon) done on all three lanes at once.
#[inline(always)]
fn ray(origin: Vec3A, dir: Vec3A, tmax: f32) -> Ray {
    let small = dir.abs().cmple(Vec3A::splat(f32::EPSILON));
    Ray {
        origin,
        direction: dir,
        inv_direction: Vec3A::select(
            small,
            Vec3A::splat(1.0 / f32::EPSILON).copysign(dir),
            dir.recip(),
        ),
        tmin: 0.0,
        tmax,
    }
}

/// Which BVH build preset to use (exposed for the benchmarks).
pub fn default_build_params() -> BvhBuildParams {
    BvhBuildParams::medium_build()
}

impl Accel {
    pub fn build(scene: &Scene) -> Self {
        Self::build_with(scene, BvhKind::default(), default_build_params())
    }

    pub fn build_with(scene: &Scene, kind: BvhKind, params: BvhBuildParams) -> Self {
        let mut prims = Vec::with_capacity(scene.triangle_count() + scene.spheres.len());
        let mut materials = Vec::with_capacity(prims.capacity());
        let mut tri_shading = Vec::with_capacity(scene.triangle_count());
        for mesh in &scene.meshes {
            let p: Vec<Vec3A> = mesh.world_positions().collect();
            let nm = mesh.normal_matrix();
            let n: Vec<Vec3> = mesh
                .normals
                .iter()
                .map(|&n| Vec3::from(nm * Vec3A::from(n)).normalize())
                .collect();
            for &[a, b, c] in &mesh.indices {
                let (a, b, c) = (a as usize, b as usize, c as usize);
                let tri = RtTriangle::new(p[a], p[b], p[c]);
                prims.push(Prim::Tri(tri));
                materials.push(mesh.material);
                let uvs = if mesh.uvs.is_empty() {
                    [Vec2::ZERO, Vec2::X, Vec2::Y]
                } else {
                    [mesh.uvs[a], mesh.uvs[b], mesh.uvs[c]]
                };
                tri_shading.push(TriShading {
                    ng: tri.compute_normal(),
                    normals: (!n.is_empty()).then(|| [n[a], n[b], n[c]]),
                    uvs,
                });
            }
        }
        for s in &scene.spheres {
            prims.push(Prim::Sphere {
                center: s.center,
                radius: s.radius,
            });
            materials.push(s.material);
        }

        let mut build_time = Duration::ZERO;
        if prims.is_empty() {
            return Self {
                bvh: None,
                prims,
                canonical: Vec::new(),
                materials,
                tri_shading,
                build_time,
            };
        }
        let (bvh, canonical) = match kind {
            BvhKind::Quad => {
                let b2 = build_bvh2(&prims, params, &mut build_time);
                let start = std::time::Instant::now();
                let (b, c) = Bvh4::build(&b2, &prims);
                build_time += start.elapsed();
                (Tree::Quad(b), c)
            }
            BvhKind::Wide => {
                let b = build_cwbvh(&prims, params, &mut build_time);
                let c = b.primitive_indices.clone();
                (Tree::Obvhs(ObvhsTree::Wide(b)), c)
            }
            BvhKind::Binary => {
                let b = build_bvh2(&prims, params, &mut build_time);
                let c = b.primitive_indices.clone();
                (Tree::Obvhs(ObvhsTree::Binary(b)), c)
            }
        };
        let ordered = canonical.iter().map(|&i| prims[i as usize]).collect();
        Self {
            bvh: Some(bvh),
            prims: ordered,
            canonical,
            materials,
            tri_shading,
            build_time,
        }
    }

    /// Number of primitives (triangles + spheres).
    pub fn len(&self) -> usize {
        self.prims.len()
    }

    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    #[inline(always)]
    fn test(&self, ray: &Ray, id: usize) -> f32 {
        match &self.prims[id] {
            Prim::Tri(t) => t.intersect(ray),
            Prim::Sphere { center, radius } => intersect_sphere(*center, *radius, ray),
        }
    }

    /// Closest hit along `origin + t*dir`, t in [0, tmax]; `dir` must be unit length.
    #[inline]
    pub fn intersect(&self, origin: Vec3A, dir: Vec3A, tmax: f32) -> Option<Hit> {
        self.intersect_ray(&TraceRay::new(origin, dir, tmax))
    }

    /// [`Accel::intersect`] of a ray made beforehand.
    #[inline]
    pub fn intersect_ray(&self, ray: &TraceRay) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let ray = &ray.0;
        let (id, t, b) = match bvh {
            Tree::Quad(b) => b.intersect(ray)?,
            Tree::Obvhs(tree) => self.obvhs_intersect(tree, ray)?,
        };
        Some(self.surface(ray, id as usize, t, b))
    }

    /// Closest hit with an obvhs tree, plus the barycentrics of a triangle hit
    /// (rendeq's own BVH computes them during traversal). Kept out of line so
    /// the default tree's hot path does not share its frame and registers.
    #[inline(never)]
    fn obvhs_intersect(&self, tree: &ObvhsTree, ray: &Ray) -> Option<(u32, f32, Vec2)> {
        let mut hit = RayHit::none();
        let test = |r: &Ray, id: usize| self.test(r, id);
        let found = match tree {
            ObvhsTree::Wide(b) => b.ray_traverse(*ray, &mut hit, test),
            ObvhsTree::Binary(b) => b.ray_traverse(*ray, &mut hit, test),
        };
        if !found {
            return None;
        }
        let b = match &self.prims[hit.primitive_id as usize] {
            Prim::Tri(tri) => tri.compute_barycentric(ray),
            Prim::Sphere { .. } => Vec2::ZERO,
        };
        Some((hit.primitive_id, hit.t, b))
    }

    /// True if anything lies on the segment `origin + t*dir`, t in [0, tmax].
    #[inline]
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, tmax: f32) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let ray = ray(origin, dir, tmax);
        match bvh {
            Tree::Quad(b) => b.occluded(&ray),
            Tree::Obvhs(tree) => self.obvhs_occluded(tree, &ray),
        }
    }

    /// [`Accel::occluded`] with an obvhs tree (out of line, as `obvhs_intersect`).
    #[inline(never)]
    fn obvhs_occluded(&self, tree: &ObvhsTree, ray: &Ray) -> bool {
        let test = |r: &Ray, id: usize| self.test(r, id);
        !match tree {
            ObvhsTree::Wide(b) => b.ray_traverse_miss(*ray, test),
            ObvhsTree::Binary(b) => b.ray_traverse_miss(*ray, test),
        }
    }

    /// The hit record of primitive `bvh_id` at distance `t`, with barycentrics
    /// `b` = (b1, b2) on a triangle.
    fn surface(&self, ray: &Ray, bvh_id: usize, t: f32, b: Vec2) -> Hit {
        let prim = self.canonical[bvh_id];
        let material = self.materials[prim as usize];
        match &self.prims[bvh_id] {
            Prim::Tri(tri) => {
                let (b1, b2) = (b.x, b.y);
                let b0 = 1.0 - b1 - b2;
                // from the vertices, not o + t d: its error scales with |p|, as the ray offset assumes
                let p = tri.v0 - b1 * tri.e1 + b2 * tri.e2;
                let sh = &self.tri_shading[prim as usize];
                let ng = sh.ng;
                let uv = sh.uvs[0] * b0 + sh.uvs[1] * b1 + sh.uvs[2] * b2;
                let ns = match sh.normals {
                    Some(n) => {
                        let ns = Vec3A::from(n[0] * b0 + n[1] * b1 + n[2] * b2).normalize_or_zero();
                        if ns == Vec3A::ZERO { ng } else { ns }
                    }
                    None => ng,
                };
                Hit {
                    t,
                    p,
                    ng,
                    ns,
                    uv,
                    prim,
                    material,
                }
            }
            Prim::Sphere { center, radius } => {
                let p0 = ray.origin + t * ray.direction;
                let ng = (p0 - *center).normalize();
                // reproject onto the surface to remove the error of t
                let p = *center + ng * *radius;
                // equirectangular, seen from outside: u grows eastwards with the
                // image centre (u = 0.5) facing +Z, v = 1 at the +Y pole (OBJ v is up)
                let uv = Vec2::new(
                    (0.5 + ng.x.atan2(ng.z) / std::f32::consts::TAU).rem_euclid(1.0),
                    1.0 - ng.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI,
                );
                Hit {
                    t,
                    p,
                    ng,
                    ns: ng,
                    uv,
                    prim,
                    material,
                }
            }
        }
    }
}
