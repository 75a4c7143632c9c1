//! Building the wide tree: the SAH-optimal collapse of a binary tree
//! (`accel/collapse.rs`, which also chooses the leaves) into 4 H-wide nodes,
//! each leaf's triangles in four-wide packs, and the built tree's expected
//! traversal cost.

use glam::{Vec3A, Vec4};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::rt_triangle::RtTriangle;

use super::layout::{Bvh, DIRECT_PACKS, INDIRECT, LEAF, Leaf, MAX_SLOT_INDEX, Node, Sphere, Tri4};
use super::stack::StackBound;
use super::traverse::avx_available;
use crate::accel::collapse::{Contents, Plan, primitives_under};
use crate::accel::{Prim, PrimInfo};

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
/// instruction counts (about 50 and 35 with SSE), as in [`Bvh::expected_cost`].
const PACK_COST: f32 = 1.4;

/// The most primitives the collapse puts in one leaf (a binary leaf with
/// more stays whole).
pub(in crate::accel) const MAX_LEAF: u32 = 8;

/// The SAH-optimal collapse of `bvh2` (built over `prims`) into
/// `width`-wide nodes, with this tree's leaf and pack costs.
pub(super) fn plan(bvh2: &Bvh2, prims: &[Prim], width: usize) -> Plan {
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
            stack_need: StackBound::of_tree(Self::WIDTH, max_depth),
            avx: H == 2 && avx_available(),
        };
        (tree, order)
    }

    /// Copies each triangle's hit-record data into its pack: `info[i]` is that
    /// of the primitive at position i of the tree's order (the final records,
    /// whatever their owner renumbered after the build).
    pub(crate) fn set_hit_records(&mut self, info: &[PrimInfo]) {
        for p in self.packs.iter_mut() {
            p.info = p.id.map(|i| info[i as usize]);
        }
    }

    /// The tree's surface area heuristic cost (MacDonald and Booth 1990): the
    /// node and pack tests a ray through the root's box expects, each child
    /// box weighted by its half area over the root's, a pack test counted as
    /// [`PACK_COST`] node tests and a sphere test as one. NaN for a root box
    /// of infinite area (no comparison then prefers this tree).
    pub(crate) fn expected_cost(&self) -> f32 {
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
}
