//! Wide BVHs whose nodes hold their 4 or 8 child boxes as SoA lanes and whose
//! leaves hold triangles in SoA packs of four: the BVH4 / BVH8 + Triangle4
//! layouts of Embree (Wald et al., "Embree: A Kernel Framework for Efficient
//! CPU Ray Tracing", SIGGRAPH 2014). One ray tests four boxes, or four
//! triangles, per 4-lane SIMD operation (glam `Vec4`: SSE on x86-64, scalar
//! elsewhere), or an eight-wide node's boxes in one AVX operation.
//!
//! The tree is collapsed from a `Bvh2` (obvhs's layout) by the SAH-optimal
//! dynamic program of `accel/collapse.rs`, which also chooses the leaves.

use std::mem::MaybeUninit;

use glam::{Vec2, Vec3A, Vec4};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ray::Ray;
use obvhs::rt_triangle::RtTriangle;

use super::collapse::{Contents, Plan, primitives_under};
use super::huge_pages::HugeArray;
use super::{Prim, PrimInfo, TriGeom};
use crate::shape::intersect_sphere;

/// Child-slot flag: the slot holds a leaf. A leaf of one to [`DIRECT_PACKS`]
/// packs and no spheres is named in the slot itself (`first pack << 4 |
/// packs - 1`), so traversal reads its packs without first reading a leaf
/// record (on a large mesh a dependent cache miss per leaf: 6 % of a
/// closest-hit query's time); any other leaf sets [`INDIRECT`] and the
/// rest of the word (shifted by 4) indexes `Bvh::leaves`.
const LEAF: u32 = 1 << 31;
const INDIRECT: u32 = 1 << 3;
/// The word of an empty child slot: leaf record 0, which holds nothing.
const EMPTY_SLOT: u32 = LEAF | INDIRECT;
const DIRECT_PACKS: usize = 8;
/// Packs (or leaf records) a slot can index: 27 bits.
const MAX_SLOT_INDEX: usize = 1 << 27;

/// Robust traversal (Ize, "Robust BVH Ray Traversal", JCGT 2013): widening each
/// box's far distance by 1 + 2 gamma(3) makes the slab test conservative under
/// rounding, so a triangle lying in a box face (every Cornell wall) is never
/// culled by its own box.
const FAR_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// 4 H child boxes in H groups of four SoA lanes: slot `4 h + i` is lane i of
/// group h. `bounds[2 * axis][h]` holds the minima and `bounds[2 * axis + 1][h]`
/// the maxima. Empty slots have an inverted infinite box (min = +inf,
/// max = -inf), which the slab test below misses, and name an empty leaf
/// ([`EMPTY_SLOT`]): a ray with a NaN or infinite origin or direction passes
/// every slab test, and must find nothing there (had empty slots named the
/// root, as a zero word would, it would loop for ever).
///
/// Aligned to 32 bytes so that each bounds plane of an eight-wide node is one
/// aligned AVX load: the unaligned form is split into two 16-byte loads and
/// an insert by the build's generic (`x86-64-v2`) tuning. A four-wide node
/// (112 bytes of data) is padded to 128, two whole cache lines.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
struct Node<const H: usize> {
    bounds: [[Vec4; H]; 6],
    child: [[u32; 4]; H],
}

impl<const H: usize> Node<H> {
    /// Byte size of one bounds plane.
    const PLANE_BYTES: usize = size_of::<[Vec4; H]>();

    /// The word in child slot `slot` (< 4 H; the hit masks have no other bits).
    #[inline(always)]
    fn child(&self, slot: usize) -> u32 {
        debug_assert!(slot < 4 * H);
        // SAFETY: slot < 4 H, the length of the flattened child array.
        unsafe { *self.child.as_flattened().get_unchecked(slot) }
    }

    /// The bounds plane at byte offset `offset` (a [`Ray4`] near or far offset).
    #[inline(always)]
    fn plane(&self, offset: usize) -> &[Vec4; H] {
        debug_assert!(offset < 6 * Self::PLANE_BYTES && offset.is_multiple_of(Self::PLANE_BYTES));
        // SAFETY: the offset is that of one of the six planes (Ray4::new).
        unsafe { &*self.bounds.as_ptr().byte_add(offset) }
    }
}

#[derive(Clone)]
struct Leaf {
    packs: std::ops::Range<u32>,
    spheres: std::ops::Range<u32>,
}

impl Leaf {
    #[inline(always)]
    fn packs(&self) -> std::ops::Range<usize> {
        self.packs.start as usize..self.packs.end as usize
    }

    #[inline(always)]
    fn spheres(&self) -> std::ops::Range<usize> {
        self.spheres.start as usize..self.spheres.end as usize
    }
}

/// Four triangles in SoA form with obvhs `RtTriangle`'s conventions
/// (`e1 = v0 - v1`, `e2 = v2 - v0`, `ng = e1 x e2`), so the lane-wise
/// Möller–Trumbore below computes exactly `RtTriangle::intersect`'s t.
/// A leaf's last pack is padded with copies of its last triangle.
#[derive(Clone, Copy)]
struct Tri4 {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    ng: [Vec4; 3],
    /// Primitive index (position in the order returned by [`Bvh4::build`]).
    id: [u32; 4],
    /// Unit winding normals (`RtTriangle::compute_normal`) and each
    /// triangle's hit-record data, for the hit record: read from the pack the
    /// hit came from, which is in cache, and not from per-triangle tables,
    /// which on a large mesh are not (the `PrimInfo` table's miss was 10 % of
    /// a closest-hit query on 122,882 triangles).
    n: [Vec4; 3],
    info: [PrimInfo; 4],
}

impl Tri4 {
    /// Lane `l`'s triangle.
    #[inline(always)]
    fn triangle(&self, l: usize) -> TriGeom {
        // loads from the pack through arrays: `Vec4` indexing by a variable
        // lane is a jump table, and copying the vectors out first stores them
        let get = |v: &[Vec4; 3]| {
            let [x, y, z] = v.each_ref().map(AsRef::<[f32; 4]>::as_ref);
            Vec3A::new(x[l], y[l], z[l])
        };
        TriGeom {
            v0: get(&self.v0),
            e1: get(&self.e1),
            e2: get(&self.e2),
            n: get(&self.n),
        }
    }
}

/// A closest hit: primitive position, t, the barycentrics (b1, b2) of a
/// triangle hit (zero for a sphere), and the triangle with its hit-record
/// data where the tree has them at hand (None: the caller looks them up by
/// position).
#[derive(Clone, Copy)]
pub struct Found {
    pub id: u32,
    pub t: f32,
    pub b: Vec2,
    pub tri: Option<TriGeom>,
    pub info: Option<PrimInfo>,
}

#[derive(Clone, Copy)]
struct Sphere {
    center: Vec3A,
    radius: f32,
    id: u32,
}

/// A BVH of 4 H-wide nodes: [`Bvh4`] (H = 1) or [`Bvh8`] (H = 2).
pub struct Bvh<const H: usize> {
    nodes: HugeArray<Node<H>>,
    leaves: Vec<Leaf>,
    packs: HugeArray<Tri4>,
    spheres: HugeArray<Sphere>,
    /// Traversal stack entries a ray can need: each inner node on the path,
    /// the root included, leaves at most 4 H - 1 entries behind.
    stack_need: usize,
    /// Test eight-wide nodes with AVX (H = 2 on a CPU that has it).
    avx: bool,
}

pub type Bvh4 = Bvh<1>;
pub type Bvh8 = Bvh<2>;

#[derive(Clone, Copy)]
struct Entry {
    node: u32,
    t: f32,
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

/// A traversal stack over caller-provided uninitialized storage, so a ray does
/// not pay for zeroing it.
struct Stack<'a> {
    data: &'a mut [MaybeUninit<Entry>],
    len: usize,
}

impl Stack<'_> {
    #[inline(always)]
    fn push(&mut self, e: Entry) {
        debug_assert!(self.len < self.data.len());
        // SAFETY: the buffer has `Bvh::stack_need` entries, as many as the
        // tree's depth can push (4 H - 1 per level).
        unsafe { *self.data.get_unchecked_mut(self.len) = MaybeUninit::new(e) };
        self.len += 1;
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<Entry> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every slot below the old `len` was written by `push`.
        Some(unsafe { self.data.get_unchecked(self.len).assume_init() })
    }
}

/// Traversal stack entries kept on the call stack (2 KB, never initialized): a
/// BVH8 of up to 36 levels of inner nodes, a BVH4 of up to 85. A deeper tree
/// takes its stack from the heap, once per query.
const INLINE_STACK: usize = 256;

/// A tree's arrays while it is built.
struct Parts<const H: usize> {
    nodes: Vec<Node<H>>,
    leaves: Vec<Leaf>,
    packs: Vec<Tri4>,
    spheres: Vec<Sphere>,
}

impl<const H: usize> Parts<H> {
    /// Stores a leaf's primitives and returns its child slot word.
    fn push_leaf(&mut self, ids: &[u32], prims: &[Prim], order: &mut Vec<u32>) -> u32 {
        let mut tris = Vec::new();
        let mut spheres = Vec::new();
        for &i in ids {
            match prims[i as usize] {
                Prim::Tri(t) => tris.push((i, t)),
                Prim::Sphere { center, radius } => spheres.push((i, center, radius)),
            }
        }
        let (p0, s0) = (self.packs.len() as u32, self.spheres.len() as u32);
        let leaf = Leaf {
            packs: p0..p0 + tris.len().div_ceil(4) as u32,
            spheres: s0..s0 + spheres.len() as u32,
        };
        for chunk in tris.chunks(4) {
            let base = order.len() as u32;
            order.extend(chunk.iter().map(|&(i, _)| i));
            let lane = |l: usize| chunk.len().min(l + 1) - 1;
            let get = |f: &dyn Fn(&RtTriangle) -> Vec3A| -> [Vec4; 3] {
                let v: [Vec3A; 4] = std::array::from_fn(|l| f(&chunk[lane(l)].1));
                std::array::from_fn(|a| Vec4::new(v[0][a], v[1][a], v[2][a], v[3][a]))
            };
            self.packs.push(Tri4 {
                v0: get(&|t| t.v0),
                e1: get(&|t| t.e1),
                e2: get(&|t| t.e2),
                ng: get(&|t| t.ng),
                id: std::array::from_fn(|l| base + lane(l) as u32),
                n: get(&|t| t.compute_normal()),
                info: [PrimInfo::UNSET; 4],
            });
        }
        for (i, center, radius) in spheres {
            self.spheres.push(Sphere {
                center,
                radius,
                id: order.len() as u32,
            });
            order.push(i);
        }
        let n_packs = leaf.packs().len();
        if (1..=DIRECT_PACKS).contains(&n_packs) && leaf.spheres.is_empty() {
            assert!(
                (p0 as usize) < MAX_SLOT_INDEX,
                "more BVH packs than a child slot indexes"
            );
            return LEAF | p0 << 4 | (n_packs - 1) as u32;
        }
        assert!(
            self.leaves.len() < MAX_SLOT_INDEX,
            "more BVH leaves than a child slot indexes"
        );
        self.leaves.push(leaf);
        LEAF | INDIRECT | ((self.leaves.len() - 1) as u32) << 4
    }
}

/// A four-triangle pack test's cost in four-box node tests: their
/// instruction counts (about 50 and 35 with SSE), as in [`Bvh4::expected_cost`].
const PACK_COST: f32 = 1.4;

/// The most primitives the collapse puts in one leaf (a binary leaf with
/// more stays whole).
pub(super) const MAX_LEAF: u32 = 8;

/// The SAH-optimal collapse of `bvh2` (built over `prims`) into
/// `width`-wide nodes, with this tree's leaf and pack costs.
fn plan(bvh2: &Bvh2, prims: &[Prim], width: usize) -> Plan {
    Plan::new(bvh2, width, MAX_LEAF, PACK_COST, 1.0, |i| {
        match prims[i as usize] {
            Prim::Tri(_) => Contents {
                triangles: 1,
                spheres: 0,
            },
            Prim::Sphere { .. } => Contents {
                triangles: 0,
                spheres: 1,
            },
        }
    })
}

impl<const H: usize> Bvh<H> {
    /// Child slots of a node.
    const WIDTH: usize = 4 * H;

    /// Collapses `bvh2` (built over `prims`) into a 4 H-wide tree. Returns the
    /// tree and its primitive order: position i in that order is
    /// `prims[order[i]]`, and hits report positions in it. The packs' hit-record
    /// data is unset until [`Bvh::set_hit_records`].
    pub fn build(bvh2: &Bvh2, prims: &[Prim]) -> (Self, Vec<u32>) {
        let mut tree = Parts {
            nodes: Vec::new(),
            // record 0: the empty leaf that empty slots name
            leaves: vec![Leaf {
                packs: 0..0,
                spheres: 0..0,
            }],
            packs: Vec::new(),
            spheres: Vec::new(),
        };
        let mut order = Vec::with_capacity(prims.len());
        let plan = plan(bvh2, prims, Self::WIDTH);
        let mut work = vec![(0usize, 0usize, 0usize)]; // (bvh2 node, wide node index, depth)
        tree.nodes.push(Node::EMPTY);
        let mut max_depth = 0;
        let (mut kids, mut ids) = (Vec::new(), Vec::new());
        while let Some((src, dst, depth)) = work.pop() {
            max_depth = max_depth.max(depth);
            plan.children(bvh2, src, &mut kids);
            let mut node = Node::EMPTY;
            for (slot, &kid) in kids.iter().enumerate() {
                node.set_box(slot, bvh2.nodes[kid].aabb());
                node.child[slot / 4][slot % 4] = if plan.is_leaf(kid) {
                    primitives_under(bvh2, kid, &mut ids);
                    tree.push_leaf(&ids, prims, &mut order)
                } else {
                    let idx = tree.nodes.len();
                    tree.nodes.push(Node::EMPTY);
                    work.push((kid, idx, depth + 1));
                    let offset = idx * size_of::<Node<H>>();
                    assert!(
                        offset < LEAF as usize,
                        "more BVH nodes than a child slot addresses"
                    );
                    offset as u32
                };
            }
            tree.nodes[dst] = node;
        }
        let tree = Bvh {
            nodes: tree.nodes.into(),
            leaves: tree.leaves,
            packs: tree.packs.into(),
            spheres: tree.spheres.into(),
            stack_need: (Self::WIDTH - 1) * (max_depth + 1) + 1,
            avx: H == 2 && avx_available(),
        };
        (tree, order)
    }

    /// The node an inner child slot names. Inner slots hold the node's byte
    /// offset in `nodes`, not its index, so a descent does not wait for a
    /// multiplication by the node size (128 bytes for a BVH4, 224 for a BVH8).
    #[inline(always)]
    fn node_at(&self, offset: u32) -> &Node<H> {
        let offset = offset as usize;
        debug_assert!(
            offset.is_multiple_of(size_of::<Node<H>>())
                && offset < self.nodes.len() * size_of::<Node<H>>()
        );
        // SAFETY: `build` writes inner slots as byte offsets of nodes in `nodes`.
        unsafe { &*self.nodes.as_ptr().byte_add(offset) }
    }

    /// Copies each triangle's hit-record data into its pack: `info[i]` is that
    /// of the primitive at position i of the tree's order (the final records,
    /// whatever their owner renumbered after the build).
    pub fn set_hit_records(&mut self, info: &[PrimInfo]) {
        for p in self.packs.iter_mut() {
            p.info = p.id.map(|i| info[i as usize]);
        }
    }

    /// The packs and spheres of the leaf in child slot word `child`.
    #[inline(always)]
    fn leaf(&self, child: u32) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let index = ((child & !LEAF) >> 4) as usize;
        if child & INDIRECT == 0 {
            (index..index + (child & 7) as usize + 1, 0..0)
        } else {
            let leaf = &self.leaves[index];
            (leaf.packs(), leaf.spheres())
        }
    }

    /// The tree's surface area heuristic cost (MacDonald and Booth 1990): the
    /// node and pack tests a ray through the root's box expects, each child
    /// box weighted by its half area over the root's, a pack test counted as
    /// [`PACK_COST`] node tests and a sphere test as one. NaN for a root box
    /// of infinite area (no comparison then prefers this tree).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(&self.nodes[..])
            + size_of_val(&self.leaves[..])
            + size_of_val(&self.packs[..])
            + size_of_val(&self.spheres[..])
    }

    pub fn expected_cost(&self) -> f32 {
        let slot = |n: &Node<H>, i: usize| {
            let b = |k: usize| n.bounds[k][i / 4][i % 4];
            Aabb::new(Vec3A::new(b(0), b(2), b(4)), Vec3A::new(b(1), b(3), b(5)))
        };
        fn used<const H: usize>(n: &Node<H>) -> impl Iterator<Item = usize> + '_ {
            (0..4 * H).filter(|&i| n.bounds[0][i / 4][i % 4] <= n.bounds[1][i / 4][i % 4])
        }
        let root = &self.nodes[0];
        let root_area = used(root)
            .map(|i| slot(root, i))
            .fold(Aabb::empty(), |a, b| a.union(&b))
            .half_area();
        if !(root_area > 0.0) {
            return 1.0;
        }
        let mut cost = 1.0; // the root
        for n in self.nodes.iter() {
            for i in used(n) {
                let p = slot(n, i).half_area() / root_area;
                cost += if n.child(i) & LEAF != 0 {
                    let (packs, spheres) = self.leaf(n.child(i));
                    // a sphere test costs about a node test
                    p * (PACK_COST * packs.len() as f32 + spheres.len() as f32)
                } else {
                    p
                };
            }
        }
        cost
    }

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
        if self.stack_need <= INLINE_STACK {
            self.intersect_with::<AVX>(ray, &mut [MaybeUninit::uninit(); INLINE_STACK])
        } else {
            self.intersect_with::<AVX>(ray, &mut vec![MaybeUninit::uninit(); self.stack_need])
        }
    }

    #[inline(always)]
    fn occluded_in<const AVX: bool>(&self, ray: &Ray) -> bool {
        if self.stack_need <= INLINE_STACK {
            self.occluded_with::<AVX>(ray, &mut [MaybeUninit::uninit(); INLINE_STACK])
        } else {
            self.occluded_with::<AVX>(ray, &mut vec![MaybeUninit::uninit(); self.stack_need])
        }
    }

    #[inline(always)]
    fn intersect_with<const AVX: bool>(
        &self,
        ray: &Ray,
        buf: &mut [MaybeUninit<Entry>],
    ) -> Option<Found> {
        let r = Ray4::new(ray, Node::<H>::PLANE_BYTES);
        let mut stack = Stack { data: buf, len: 0 };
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
        let mut stack = Stack { data: buf, len: 0 };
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

pub(super) fn avx_available() -> bool {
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

impl<const H: usize> Node<H> {
    const EMPTY: Self = Node {
        bounds: [
            [Vec4::INFINITY; H],
            [Vec4::NEG_INFINITY; H],
            [Vec4::INFINITY; H],
            [Vec4::NEG_INFINITY; H],
            [Vec4::INFINITY; H],
            [Vec4::NEG_INFINITY; H],
        ],
        child: [[EMPTY_SLOT; 4]; H],
    };

    fn set_box(&mut self, slot: usize, b: &Aabb) {
        for a in 0..3 {
            self.bounds[2 * a][slot / 4][slot % 4] = b.min[a];
            self.bounds[2 * a + 1][slot / 4][slot % 4] = b.max[a];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obvhs::BvhBuildParams;
    use obvhs::bvh2::builder::build_bvh2;

    /// Hit-record data in the tree's order, naming each primitive by its
    /// input index.
    fn info_for(order: &[u32]) -> Vec<PrimInfo> {
        order
            .iter()
            .map(|&i| PrimInfo {
                canonical: i,
                material: i % 7,
                vertex_data: PrimInfo::NO_VERTEX_DATA,
            })
            .collect()
    }

    /// Random triangles and small spheres in a 10-unit cube.
    fn soup(seed: u64, triangles: usize, spheres: usize) -> Vec<Prim> {
        let mut s = crate::sampler::Sampler::new(seed, 0, 0);
        let mut point = || Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 10.0;
        let mut prims: Vec<Prim> = (0..triangles)
            .map(|_| {
                let a = point();
                Prim::Tri(RtTriangle::new(a, a + 0.3 * point(), a + 0.3 * point()))
            })
            .collect();
        prims.extend((0..spheres).map(|_| Prim::Sphere {
            center: point(),
            radius: 0.2,
        }));
        prims
    }

    /// The eight-wide node test in one AVX operation and in two SSE halves
    /// computes the same floating-point operations: the same hits, t and
    /// barycentrics, bit for bit, and the same as the four-wide tree.
    #[test]
    fn eight_wide_nodes_with_and_without_avx_find_the_same_hits() {
        let prims = soup(3, 3000, 50);
        let mut time = std::time::Duration::ZERO;
        let bvh2 = build_bvh2(&prims, BvhBuildParams::medium_build(), &mut time);
        let (mut quad, order4) = Bvh4::build(&bvh2, &prims);
        let (mut oct, order8) = Bvh8::build(&bvh2, &prims);
        quad.set_hit_records(&info_for(&order4));
        oct.set_hit_records(&info_for(&order8));
        let mut s = crate::sampler::Sampler::new(4, 0, 0);
        let rays: Vec<Ray> = (0..5000)
            .map(|_| {
                let o = Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 12.0 - Vec3A::ONE;
                let d = crate::warp::square_to_uniform_sphere(s.next_2d());
                Ray::new(o, d, 0.0, 4.0 + 10.0 * s.next_1d())
            })
            .collect();
        let record = |f: Option<Found>, order: &[u32]| {
            f.map(|f| {
                (
                    order[f.id as usize],
                    f.t.to_bits(),
                    f.b.to_array().map(f32::to_bits),
                )
            })
        };
        let want: Vec<_> = rays
            .iter()
            .map(|r| (record(quad.intersect(r), &order4), quad.occluded(r)))
            .collect();
        assert!(want.iter().filter(|w| w.0.is_some()).count() > 1000);
        for avx in [false, avx_available()] {
            oct.avx = avx;
            for (r, w) in rays.iter().zip(&want) {
                assert_eq!(
                    (record(oct.intersect(r), &order8), oct.occluded(r)),
                    *w,
                    "avx {avx}"
                );
            }
        }
    }

    /// The wide trees are the collapse's plan: their surface area heuristic
    /// cost, computed from the built nodes, is the cost the plan promised.
    #[test]
    fn wide_trees_cost_what_their_collapse_planned() {
        let prims = soup(8, 2000, 40);
        for leaf in [1, 8] {
            let params = BvhBuildParams {
                max_prims_per_leaf: leaf,
                ..BvhBuildParams::medium_build()
            };
            let bvh2 = build_bvh2(&prims, params, &mut Default::default());

            let (plan4, plan8) = (plan(&bvh2, &prims, 4), plan(&bvh2, &prims, 8));
            let (c4, c8) = (
                Bvh4::build(&bvh2, &prims).0.expected_cost(),
                Bvh8::build(&bvh2, &prims).0.expected_cost(),
            );
            for (got, want) in [(c4, plan4.root_cost(&bvh2)), (c8, plan8.root_cost(&bvh2))] {
                let got = got as f64;
                assert!((got - want).abs() <= 1e-4 * want, "tree {got}, plan {want}");
            }
            assert!(c8 < c4);
        }
    }

    /// A sphere too large for an f32 surface area (radius 1e19: its box's
    /// half area overflows) beside small triangles: the trees build, and find
    /// what a brute-force loop finds.
    #[test]
    fn a_huge_sphere_builds_and_is_found() {
        let mut prims = soup(9, 300, 0);
        prims.push(Prim::Sphere {
            center: Vec3A::new(0.0, -1.5e19, 0.0),
            radius: 1e19,
        });
        let params = BvhBuildParams {
            max_prims_per_leaf: 1,
            ..BvhBuildParams::medium_build()
        };
        let bvh2 = build_bvh2(&prims, params, &mut Default::default());
        let (quad, order4) = Bvh4::build(&bvh2, &prims);
        let (oct, order8) = Bvh8::build(&bvh2, &prims);
        let mut s = crate::sampler::Sampler::new(10, 0, 0);
        let mut spheres = 0;
        for _ in 0..500 {
            let o = Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 10.0;
            let d = crate::warp::square_to_uniform_sphere(s.next_2d());
            let ray = Ray::new(o, d, 0.0, f32::INFINITY);
            let brute = prims
                .iter()
                .enumerate()
                .map(|(i, p)| match p {
                    Prim::Tri(t) => (t.intersect(&ray), i as u32),
                    Prim::Sphere { center, radius } => {
                        (intersect_sphere(*center, *radius, &ray), i as u32)
                    }
                })
                .filter(|h| h.0.is_finite())
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|h| h.1);
            spheres += (brute == Some(300)) as u32;
            assert_eq!(quad.intersect(&ray).map(|f| order4[f.id as usize]), brute);
            assert_eq!(oct.intersect(&ray).map(|f| order8[f.id as usize]), brute);
        }
        assert!(spheres >= 10, "only {spheres} rays hit the sphere");
    }

    /// Triangles at geometrically shrinking distances make a deep tree (its
    /// traversal needs more stack than the old 64-entry buffer held); it must
    /// agree with a brute-force loop with the inline stack and with the heap
    /// stack that trees deeper than the inline buffer get.
    #[test]
    fn deep_tree_and_the_heap_stack_stay_exact() {
        let prims: Vec<Prim> = (0..400)
            .map(|i| {
                let x = 0.93f32.powi(i);
                let s = 0.3 * x;
                Prim::Tri(RtTriangle::new(
                    Vec3A::new(x, -s, -s),
                    Vec3A::new(x, s, -s),
                    Vec3A::new(x, 0.0, s),
                ))
            })
            .collect();
        let mut time = std::time::Duration::ZERO;
        let bvh2 = build_bvh2(&prims, BvhBuildParams::medium_build(), &mut time);
        let (mut tree, order) = Bvh4::build(&bvh2, &prims);
        tree.set_hit_records(&info_for(&order));
        assert!(tree.stack_need > 64, "depth only needs {}", tree.stack_need);
        assert!(tree.stack_need <= INLINE_STACK);
        for heap in [false, true] {
            if heap {
                // as a tree too deep for the inline buffer would
                tree.stack_need = INLINE_STACK + 1;
            }
            check_against_brute_force(&tree, &order, &prims);
        }
        // the eight-wide tree of the same binary tree
        let (mut oct, order8) = Bvh8::build(&bvh2, &prims);
        oct.set_hit_records(&info_for(&order8));
        check_against_brute_force(&oct, &order8, &prims);
    }

    /// Rays with a NaN or infinite origin or direction find nothing, and end
    /// (they pass every slab test, empty slots included).
    #[test]
    fn non_finite_rays_miss() {
        let prims = vec![Prim::Tri(RtTriangle::new(
            Vec3A::new(-1.0, -1.0, 1.0),
            Vec3A::new(1.0, -1.0, 1.0),
            Vec3A::new(0.0, 1.0, 1.0),
        ))];
        let mut time = std::time::Duration::ZERO;
        let bvh2 = build_bvh2(&prims, BvhBuildParams::medium_build(), &mut time);
        let (quad, _) = Bvh4::build(&bvh2, &prims);
        let (oct, _) = Bvh8::build(&bvh2, &prims);
        for (o, d) in [
            (Vec3A::ZERO, Vec3A::new(f32::NAN, 0.0, 1.0)),
            (Vec3A::new(0.0, f32::NAN, 0.0), Vec3A::Z),
            (Vec3A::new(0.0, 0.0, f32::NEG_INFINITY), Vec3A::Z),
        ] {
            let ray = Ray::new(o, d, 0.0, f32::INFINITY);
            assert!(quad.intersect(&ray).is_none() && !quad.occluded(&ray));
            assert!(oct.intersect(&ray).is_none() && !oct.occluded(&ray));
        }
        let ray = Ray::new(Vec3A::ZERO, Vec3A::Z, 0.0, f32::INFINITY);
        assert!(quad.intersect(&ray).is_some() && oct.occluded(&ray));
    }

    fn check_against_brute_force<const H: usize>(tree: &Bvh<H>, order: &[u32], prims: &[Prim]) {
        let mut sampler = crate::sampler::Sampler::new(5, 0, 0);
        let mut hits = 0;
        for _ in 0..2000 {
            let u = sampler.next_2d();
            let o = Vec3A::new(-1.0, 0.05 * (u.x - 0.5), 0.05 * (u.y - 0.5));
            let ray = Ray::new(
                o,
                (Vec3A::new(1.0, 0.0, 0.0) + 0.01 * o).normalize(),
                0.0,
                f32::INFINITY,
            );
            let brute = prims
                .iter()
                .enumerate()
                .map(|(i, p)| match p {
                    Prim::Tri(t) => (t.intersect(&ray), i as u32),
                    Prim::Sphere { .. } => unreachable!(),
                })
                .filter(|h| h.0.is_finite())
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = tree.intersect(&ray).map(|f| (f.t, order[f.id as usize]));
            assert_eq!(got.map(|g| g.0), brute.map(|b| b.0));
            assert_eq!(tree.occluded(&ray), brute.is_some());
            hits += brute.is_some() as u32;
        }
        assert!(hits > 100, "{hits} hits");
    }
}
