//! The acceleration structure: every triangle and analytic sphere of the scene
//! in one BVH, with closest-hit and occlusion queries. By default it is
//! rendeq's own wide BVH (`accel/wide_bvh/`: eight-wide nodes tested with
//! AVX where the CPU has it, four-wide with SSE otherwise), collapsed from the
//! better, by expected traversal cost, of two binary trees: obvhs's (PLOC)
//! and a binned SAH one (`accel/sah.rs`). Its interface is narrow: build
//! ([`Accel::build`]), closest hit ([`Accel::intersect`]) and occlusion
//! ([`Accel::occluded`]); [`BvhKind`] forces one width or one binary tree,
//! for the tests and benchmarks. Primitives are stored in BVH order, so a
//! leaf's primitives are contiguous in memory, and so is what a hit record
//! reads (`PrimInfo`): on a mesh of 100k triangles each table a hit touches
//! is a cache miss.
//!
//! Each primitive also has a *canonical id*: triangles numbered mesh by mesh in
//! scene order, then spheres. Lights and materials are indexed by it, so nothing
//! outside this module depends on the BVH's internal order.

use std::time::Duration;

use glam::{Vec2, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::ray::Ray;
use obvhs::rt_triangle::RtTriangle;
use obvhs::{Boundable, BvhBuildParams};

use crate::scene::Scene;
use crate::shape::Hit;

mod collapse;
mod huge_pages;
mod sah;
mod wide_bvh;

use huge_pages::HugeArray;
use wide_bvh::{Bvh, Bvh4, Bvh8, Found};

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

/// A triangle as a hit record needs it: obvhs `RtTriangle`'s vertex and
/// edges (`e1 = v0 - v1`, `e2 = v2 - v0`) and its unit winding normal.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TriGeom {
    v0: Vec3A,
    e1: Vec3A,
    e2: Vec3A,
    n: Vec3A,
}

/// What a hit needs to know of its primitive besides the geometry, by BVH
/// position: one small record (on a large mesh, every table a hit reads is a
/// cache miss).
#[derive(Clone, Copy)]
struct PrimInfo {
    canonical: u32,
    material: u32,
    /// Index into `Accel::vertex_data`; [`PrimInfo::NO_VERTEX_DATA`] for a
    /// triangle of a mesh without normals and uvs, and for spheres.
    vertex_data: u32,
}

impl PrimInfo {
    const NO_VERTEX_DATA: u32 = u32::MAX;
    /// A placeholder until the BVH order is known.
    const UNSET: PrimInfo = PrimInfo {
        canonical: u32::MAX,
        material: u32::MAX,
        vertex_data: PrimInfo::NO_VERTEX_DATA,
    };
}

/// The per-vertex attributes of a triangle whose mesh has normals or uvs.
#[derive(Clone, Copy)]
struct VertexData {
    /// World-space unit vertex normals, if the mesh has them.
    normals: Option<[Vec3; 3]>,
    /// Texture coordinates; without them a hit's uv is its barycentrics
    /// (b1, b2), the uvs (0, 0), (1, 0), (0, 1).
    uvs: [Vec2; 3],
}

/// Which tree to build. The benchmarks (`cargo bench --bench bvh`) compare them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BvhKind {
    /// [`BvhKind::Oct`] where the CPU has AVX, else [`BvhKind::Quad`].
    #[default]
    Auto,
    /// rendeq's 4-wide BVH with SoA 4-triangle leaves (Embree's BVH4 +
    /// Triangle4), collapsed from obvhs's binary BVH or a binned-SAH one,
    /// whichever a ray expects to traverse more cheaply; 4-lane SSE tests.
    Quad,
    /// The BVH4 from obvhs's PLOC tree only (for tests and benchmarks).
    QuadPloc,
    /// The BVH4 from the binned SAH tree only (for tests and benchmarks).
    QuadSah,
    /// The same with 8-wide nodes (Embree's BVH8), each tested in one AVX
    /// operation (two SSE halves on a CPU without AVX); same leaves.
    Oct,
    /// The BVH8 from obvhs's PLOC tree only (for tests and benchmarks).
    OctPloc,
    /// The BVH8 from the binned SAH tree only (for tests and benchmarks).
    OctSah,
}

impl BvhKind {
    /// Every kind, for the tests and benchmarks that compare them.
    pub const ALL: [BvhKind; 7] = [
        BvhKind::Auto,
        BvhKind::Quad,
        BvhKind::QuadPloc,
        BvhKind::QuadSah,
        BvhKind::Oct,
        BvhKind::OctPloc,
        BvhKind::OctSah,
    ];
}

/// The binary tree a wide BVH is collapsed from.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Source {
    Ploc,
    Sah,
    /// Both, keeping the collapsed tree of lower expected cost.
    Cheaper,
}

enum Tree {
    Quad(Bvh4),
    Oct(Bvh8),
}

pub struct Accel {
    bvh: Option<Tree>,
    /// Primitives in BVH order.
    prims: Vec<Prim>,
    /// BVH order -> canonical id, material and vertex data.
    info: HugeArray<PrimInfo>,
    /// In BVH order too.
    vertex_data: HugeArray<VertexData>,
    /// Time spent building the BVH (the core build as obvhs reports it for
    /// its trees; both candidate trees and their collapse for rendeq's wide BVH).
    pub(crate) build_time: Duration,
}

/// A ray ready for [`Accel::intersect_ray`]: origin, unit direction, the
/// direction's inverse and the range. A caller that knows its next ray early
/// makes it early, so the division is done before the query needs it (the
/// integrator makes its bounce ray before next-event estimation).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TraceRay(Ray);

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

/// A wide BVH collapsed from the binary tree(s) `source` names, both built
/// with one primitive per leaf so that the SAH-optimal collapse
/// (`accel/collapse.rs`) chooses the leaves. With [`Source::Cheaper`], both
/// binary trees, obvhs's (PLOC) and a binned SAH one, are collapsed, and the
/// one a ray expects to traverse more cheaply is kept: PLOC's on the Cornell
/// box (BVH8 expected cost 4.40), the SAH one by far on large planar grids
/// (where PLOC merges across walls). The two are built at the same time.
/// Above [`PLOC_LIMIT`] primitives only the SAH tree is built.
fn build_wide<const H: usize>(
    prims: &[Prim],
    params: BvhBuildParams,
    source: Source,
    build_time: &mut Duration,
) -> (Bvh<H>, Vec<u32>) {
    let start = std::time::Instant::now();
    let ploc = || {
        let mut ploc_time = Duration::ZERO;
        // obvhs would otherwise merge leaves by its own cost model first
        let fine = BvhBuildParams {
            max_prims_per_leaf: 1,
            ..params
        };
        Bvh::build(&build_bvh2(prims, fine, &mut ploc_time), prims)
    };
    let sah = || {
        let aabbs: Vec<Aabb> = prims.iter().map(Boundable::aabb).collect();
        Bvh::build(&sah::build(&aabbs, wide_bvh::MAX_LEAF as usize), prims)
    };
    let built = match source {
        Source::Ploc => ploc(),
        Source::Sah => sah(),
        Source::Cheaper if prims.len() > PLOC_LIMIT => sah(),
        Source::Cheaper => {
            let (a, b) = rayon::join(ploc, sah);
            if b.0.expected_cost() < a.0.expected_cost() {
                b
            } else {
                a
            }
        }
    };
    *build_time += start.elapsed();
    built
}

/// The most primitives for which the PLOC tree is built as a candidate. On
/// every larger scene measured the SAH tree was the cheaper one, while PLOC
/// took 1.6x its build time (expected BVH8 costs, SAH against PLOC:
/// 6.38 / 6.54 on 138,902 triangles of scanned bunnies in the Cornell box,
/// 2.537 / 2.556 on 1,111,216; 30 against 182 on the 122,882-triangle
/// Cornell box): building it there is time without a better tree. Below it
/// PLOC still wins some scenes (the Cornell box: 4.40 against 4.48).
const PLOC_LIMIT: usize = 1 << 17;

/// obvhs's build preset for its PLOC tree.
fn build_params() -> BvhBuildParams {
    BvhBuildParams::medium_build()
}

impl Accel {
    /// The BVH over every triangle and sphere of `scene`.
    pub fn build(scene: &Scene) -> Self {
        Self::build_with(scene, BvhKind::default())
    }

    /// The BVH of the given kind (for tests and benchmarks; renderers use
    /// [`Accel::build`]).
    pub fn build_with(scene: &Scene, kind: BvhKind) -> Self {
        let params = build_params();
        let mut prims = Vec::with_capacity(scene.triangle_count() + scene.spheres.len());
        // by canonical id until the BVH is built
        let mut info = Vec::with_capacity(prims.capacity());
        let mut vertex_data = Vec::new();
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
                let mut vd = PrimInfo::NO_VERTEX_DATA;
                if !(n.is_empty() && mesh.uvs.is_empty()) {
                    vd = vertex_data.len() as u32;
                    let uvs = if mesh.uvs.is_empty() {
                        [Vec2::ZERO, Vec2::X, Vec2::Y]
                    } else {
                        [mesh.uvs[a], mesh.uvs[b], mesh.uvs[c]]
                    };
                    vertex_data.push(VertexData {
                        normals: (!n.is_empty()).then(|| [n[a], n[b], n[c]]),
                        uvs,
                    });
                }
                info.push(PrimInfo {
                    canonical: info.len() as u32,
                    material: mesh.material,
                    vertex_data: vd,
                });
            }
        }
        for s in &scene.spheres {
            prims.push(Prim::Sphere {
                center: s.center,
                radius: s.radius,
            });
            info.push(PrimInfo {
                canonical: info.len() as u32,
                material: s.material,
                vertex_data: PrimInfo::NO_VERTEX_DATA,
            });
        }

        let mut build_time = Duration::ZERO;
        if prims.is_empty() {
            return Self {
                bvh: None,
                prims,
                info: info.into(),
                vertex_data: vertex_data.into(),
                build_time,
            };
        }
        let source = match kind {
            BvhKind::QuadPloc | BvhKind::OctPloc => Source::Ploc,
            BvhKind::QuadSah | BvhKind::OctSah => Source::Sah,
            _ => Source::Cheaper,
        };
        let eight_wide = match kind {
            BvhKind::Auto => wide_bvh::avx_available(),
            BvhKind::Oct | BvhKind::OctPloc | BvhKind::OctSah => true,
            _ => false,
        };
        let (mut bvh, canonical) = if eight_wide {
            let (tree, order) = build_wide(&prims, params, source, &mut build_time);
            (Tree::Oct(tree), order)
        } else {
            let (tree, order) = build_wide(&prims, params, source, &mut build_time);
            (Tree::Quad(tree), order)
        };
        // everything a hit reads in BVH order, so neighbouring hits read neighbouring records
        let mut info: Vec<PrimInfo> = canonical.iter().map(|&i| info[i as usize]).collect();
        let mut ordered_vertex_data = Vec::with_capacity(vertex_data.len());
        for pi in &mut info {
            if let Some(&vd) = vertex_data.get(pi.vertex_data as usize) {
                pi.vertex_data = ordered_vertex_data.len() as u32;
                ordered_vertex_data.push(vd);
            }
        }
        // the packs carry the final records (vertex data renumbered above)
        match &mut bvh {
            Tree::Quad(b) => b.set_hit_records(&info),
            Tree::Oct(b) => b.set_hit_records(&info),
        }
        Self {
            bvh: Some(bvh),
            prims: canonical.iter().map(|&i| prims[i as usize]).collect(),
            info: info.into(),
            vertex_data: ordered_vertex_data.into(),
            build_time,
        }
    }

    /// What the tree is: its width and the instructions that test a node.
    pub(crate) fn kind_name(&self) -> &'static str {
        match &self.bvh {
            Some(Tree::Oct(_)) if wide_bvh::avx_available() => "BVH8 (AVX)",
            Some(Tree::Oct(_)) => "BVH8 (2x SSE)",
            Some(Tree::Quad(_)) => "BVH4 (SSE)",
            None => "empty",
        }
    }

    /// Bytes the built structure holds (nodes, leaves, triangle packs,
    /// spheres, hit records and vertex data), for reports.
    pub(crate) fn memory_bytes(&self) -> usize {
        use std::mem::size_of_val;
        let tree = match &self.bvh {
            Some(Tree::Oct(b)) => b.memory_bytes(),
            Some(Tree::Quad(b)) => b.memory_bytes(),
            None => 0,
        };
        tree + size_of_val(&self.prims[..])
            + size_of_val(&self.info[..])
            + size_of_val(&self.vertex_data[..])
    }

    /// Number of primitives (triangles + spheres).
    pub fn len(&self) -> usize {
        self.prims.len()
    }

    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    /// Closest hit along `origin + t*dir`, t in [0, tmax]; `dir` must be unit length.
    #[inline]
    pub fn intersect(&self, origin: Vec3A, dir: Vec3A, tmax: f32) -> Option<Hit> {
        self.intersect_ray(&TraceRay::new(origin, dir, tmax))
    }

    /// [`Accel::intersect`] of a ray made beforehand.
    #[inline]
    pub(crate) fn intersect_ray(&self, ray: &TraceRay) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let ray = &ray.0;
        let found = match bvh {
            Tree::Quad(b) => b.intersect(ray)?,
            Tree::Oct(b) => b.intersect(ray)?,
        };
        Some(self.surface(ray, &found))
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
            Tree::Oct(b) => b.occluded(&ray),
        }
    }

    /// The hit record of a closest hit.
    fn surface(&self, ray: &Ray, found: &Found) -> Hit {
        let Found {
            id,
            t,
            b,
            tri,
            info,
        } = *found;
        let PrimInfo {
            canonical: prim,
            material,
            vertex_data,
        } = info.unwrap_or_else(|| self.info[id as usize]);
        match tri {
            Some(tri) => {
                let (b1, b2) = (b.x, b.y);
                let b0 = 1.0 - b1 - b2;
                // from the vertices, not o + t d: its error scales with |p|, as the ray offset assumes
                let p = tri.v0 - b1 * tri.e1 + b2 * tri.e2;
                let ng = tri.n;
                let (uv, ns) = match self.vertex_data.get(vertex_data as usize) {
                    None => (b, ng),
                    Some(vd) => {
                        let uv = vd.uvs[0] * b0 + vd.uvs[1] * b1 + vd.uvs[2] * b2;
                        let ns = match vd.normals {
                            Some(n) => {
                                let ns = Vec3A::from(n[0] * b0 + n[1] * b1 + n[2] * b2)
                                    .normalize_or_zero();
                                if ns == Vec3A::ZERO { ng } else { ns }
                            }
                            None => ng,
                        };
                        (uv, ns)
                    }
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
            None => {
                let Prim::Sphere { center, radius } = &self.prims[id as usize] else {
                    unreachable!("a hit without a triangle is on a sphere")
                };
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
