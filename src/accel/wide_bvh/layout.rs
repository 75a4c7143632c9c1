//! The wide tree's memory layout: nodes of 4 H child boxes in SoA lanes,
//! the child-slot words that name inner nodes (by byte offset) and leaves
//! (their packs directly, or a leaf record), the four-triangle packs and the
//! spheres.

use glam::{Vec3A, Vec4};
use obvhs::aabb::Aabb;

use super::stack::StackBound;
use crate::accel::huge_pages::HugeArray;
use crate::accel::{PrimInfo, TriGeom};

/// Child-slot flag: the slot holds a leaf. A leaf of one to [`DIRECT_PACKS`]
/// packs and no spheres is named in the slot itself (`first pack << 4 |
/// packs - 1`), so traversal reads its packs without first reading a leaf
/// record (on a large mesh a dependent cache miss per leaf: 6 % of a
/// closest-hit query's time); any other leaf sets [`INDIRECT`] and the
/// rest of the word (shifted by 4) indexes `Bvh::leaves`.
pub(super) const LEAF: u32 = 1 << 31;
pub(super) const INDIRECT: u32 = 1 << 3;
/// The word of an empty child slot: leaf record 0, which holds nothing.
pub(super) const EMPTY_SLOT: u32 = LEAF | INDIRECT;
pub(super) const DIRECT_PACKS: usize = 8;
/// Packs (or leaf records) a slot can index: 27 bits.
pub(super) const MAX_SLOT_INDEX: usize = 1 << 27;

/// 4 H child boxes in H groups of four SoA lanes: slot `4 h + i` is lane i of
/// group h. `bounds[2 * axis][h]` holds the minima and `bounds[2 * axis + 1][h]`
/// the maxima. Empty slots have an inverted infinite box (min = +inf,
/// max = -inf), which the slab test (`traverse.rs`) misses, and name an empty leaf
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
pub(super) struct Node<const H: usize> {
    pub(super) bounds: [[Vec4; H]; 6],
    pub(super) child: [[u32; 4]; H],
}

impl<const H: usize> Node<H> {
    /// Byte size of one bounds plane.
    pub(super) const PLANE_BYTES: usize = size_of::<[Vec4; H]>();

    /// The word in child slot `slot` (< 4 H; the hit masks have no other bits).
    #[inline(always)]
    pub(super) fn child(&self, slot: usize) -> u32 {
        debug_assert!(slot < 4 * H);
        // SAFETY: slot < 4 H, the length of the flattened child array.
        unsafe { *self.child.as_flattened().get_unchecked(slot) }
    }

    /// The bounds plane at byte offset `offset` (a `Ray4` near or far offset).
    #[inline(always)]
    pub(super) fn plane(&self, offset: usize) -> &[Vec4; H] {
        debug_assert!(offset < 6 * Self::PLANE_BYTES && offset.is_multiple_of(Self::PLANE_BYTES));
        // SAFETY: the offset is that of one of the six planes (Ray4::new).
        unsafe { &*self.bounds.as_ptr().byte_add(offset) }
    }

    /// No children: every slot empty.
    pub(super) const EMPTY: Self = Node {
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

    /// Writes child slot `slot`'s box.
    pub(super) fn set_box(&mut self, slot: usize, b: &Aabb) {
        for a in 0..3 {
            self.bounds[2 * a][slot / 4][slot % 4] = b.min[a];
            self.bounds[2 * a + 1][slot / 4][slot % 4] = b.max[a];
        }
    }
}

/// A leaf record: its packs and spheres.
#[derive(Clone)]
pub(super) struct Leaf {
    pub(super) packs: std::ops::Range<u32>,
    pub(super) spheres: std::ops::Range<u32>,
}

impl Leaf {
    #[inline(always)]
    pub(super) fn packs(&self) -> std::ops::Range<usize> {
        self.packs.start as usize..self.packs.end as usize
    }

    #[inline(always)]
    pub(super) fn spheres(&self) -> std::ops::Range<usize> {
        self.spheres.start as usize..self.spheres.end as usize
    }
}

/// Four triangles in SoA form with obvhs `RtTriangle`'s conventions
/// (`e1 = v0 - v1`, `e2 = v2 - v0`, `ng = e1 x e2`), so the lane-wise
/// Möller–Trumbore of `traverse.rs` computes exactly `RtTriangle::intersect`'s t.
/// A leaf's last pack is padded with copies of its last triangle.
#[derive(Clone, Copy)]
pub(super) struct Tri4 {
    pub(super) v0: [Vec4; 3],
    pub(super) e1: [Vec4; 3],
    pub(super) e2: [Vec4; 3],
    pub(super) ng: [Vec4; 3],
    /// Primitive index (position in the order returned by [`Bvh4::build`]).
    pub(super) id: [u32; 4],
    /// Unit winding normals (`RtTriangle::compute_normal`) and each
    /// triangle's hit-record data, for the hit record: read from the pack the
    /// hit came from, which is in cache, and not from per-triangle tables,
    /// which on a large mesh are not (the `PrimInfo` table's miss was 10 % of
    /// a closest-hit query on 122,882 triangles).
    pub(super) n: [Vec4; 3],
    pub(super) info: [PrimInfo; 4],
}

impl Tri4 {
    /// Lane `l`'s triangle.
    #[inline(always)]
    pub(super) fn triangle(&self, l: usize) -> TriGeom {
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

/// An analytic sphere and its primitive position.
#[derive(Clone, Copy)]
pub(super) struct Sphere {
    pub(super) center: Vec3A,
    pub(super) radius: f32,
    pub(super) id: u32,
}

/// A BVH of 4 H-wide nodes: [`Bvh4`] (H = 1) or [`Bvh8`] (H = 2).
pub(crate) struct Bvh<const H: usize> {
    pub(super) nodes: HugeArray<Node<H>>,
    pub(super) leaves: Vec<Leaf>,
    pub(super) packs: HugeArray<Tri4>,
    pub(super) spheres: HugeArray<Sphere>,
    /// Traversal stack entries a ray can need, from the tree's depth.
    pub(super) stack_need: StackBound,
    /// Test eight-wide nodes with AVX (H = 2 on a CPU that has it).
    pub(super) avx: bool,
}

pub(crate) type Bvh4 = Bvh<1>;
pub(crate) type Bvh8 = Bvh<2>;

impl<const H: usize> Bvh<H> {
    /// Child slots of a node.
    pub(super) const WIDTH: usize = 4 * H;

    /// The node an inner child slot names. Inner slots hold the node's byte
    /// offset in `nodes`, not its index, so a descent does not wait for a
    /// multiplication by the node size (128 bytes for a BVH4, 224 for a BVH8).
    #[inline(always)]
    pub(super) fn node_at(&self, offset: u32) -> &Node<H> {
        let offset = offset as usize;
        debug_assert!(
            offset.is_multiple_of(size_of::<Node<H>>())
                && offset < self.nodes.len() * size_of::<Node<H>>()
        );
        // SAFETY: `build` writes inner slots as byte offsets of nodes in `nodes`.
        unsafe { &*self.nodes.as_ptr().byte_add(offset) }
    }

    /// The packs and spheres of the leaf in child slot word `child`.
    #[inline(always)]
    pub(super) fn leaf(&self, child: u32) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let index = ((child & !LEAF) >> 4) as usize;
        if child & INDIRECT == 0 {
            (index..index + (child & 7) as usize + 1, 0..0)
        } else {
            let leaf = &self.leaves[index];
            (leaf.packs(), leaf.spheres())
        }
    }

    /// Bytes of the tree's arrays.
    pub(crate) fn memory_bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(&self.nodes[..])
            + size_of_val(&self.leaves[..])
            + size_of_val(&self.packs[..])
            + size_of_val(&self.spheres[..])
    }
}
