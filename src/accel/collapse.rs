//! SAH-optimal collapse of a binary BVH into a wide one (Ylitie, Karras and
//! Laine, "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide
//! BVHs", HPG 2017, section 4.1): dynamic programming over the binary tree
//! decides, for every wide node, which binary descendants become its children
//! and which of those are leaves, so that the surface area heuristic cost of
//! the whole wide tree is least. The greedy collapse it replaced (open the
//! largest child until the node is full) takes no leaf into account and can
//! neither stop early nor make a leaf of a small subtree.
//!
//! Costs are in units of one wide-node test: a ray that reaches a box of half
//! area A pays A per wide node there, `pack_cost` per four-triangle pack of a
//! leaf and `sphere_cost` per sphere (the wide tree's constants). They are
//! summed in f64 from areas computed in f64: a box's f32 half area overflows
//! from extents of about 1e19 on (a sphere of that radius is a valid scene),
//! and every choice above it would then tie at infinity.

use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;

/// What a leaf made of a subtree holds: triangles and spheres.
#[derive(Clone, Copy, Default)]
pub(crate) struct Contents {
    pub triangles: u32,
    pub spheres: u32,
}

impl std::ops::Add for Contents {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            triangles: self.triangles + o.triangles,
            spheres: self.spheres + o.spheres,
        }
    }
}

/// The collapse's decisions over the nodes of one binary tree.
pub struct Plan {
    width: usize,
    /// `cost[n * width + i - 1]`: least cost of subtree `n` represented by at
    /// most `i` child slots of its wide parent.
    cost: Vec<f64>,
    /// `split[n * width + i - 1]` for i >= 2: the slots given to `n`'s left
    /// child in that best representation, or 0 if it uses at most i - 1 slots.
    split: Vec<u8>,
    /// For a node that becomes a wide node: the slots its left child gets.
    node_split: Vec<u8>,
    /// Whether node `n`, given one slot, is best a leaf.
    leaf: Vec<bool>,
}

impl Plan {
    /// Plans the collapse of `bvh2` into `width`-wide nodes whose leaves hold
    /// up to `max_leaf` primitives (a binary leaf with more stays one leaf);
    /// `contents(i)` says what primitive `i` (an index of
    /// `bvh2.primitive_indices`' values) is.
    pub fn new(
        bvh2: &Bvh2,
        width: usize,
        max_leaf: u32,
        pack_cost: f32,
        sphere_cost: f32,
        contents: impl Fn(u32) -> Contents,
    ) -> Self {
        assert!((2..=u8::MAX as usize).contains(&width));
        let nodes = &bvh2.nodes;
        let mut plan = Plan {
            width,
            cost: vec![0.0; nodes.len() * width],
            split: vec![0; nodes.len() * width],
            node_split: vec![0; nodes.len()],
            leaf: vec![false; nodes.len()],
        };
        let mut held = vec![Contents::default(); nodes.len()];
        let mut dist = vec![(f64::INFINITY, 0u8); width + 1];
        for n in post_order(bvh2) {
            let node = &nodes[n];
            let area = half_area(node.aabb());
            let row = n * width;
            if node.is_leaf() {
                let first = node.first_index as usize;
                let ids = &bvh2.primitive_indices[first..first + node.prim_count as usize];
                held[n] = ids
                    .iter()
                    .fold(Contents::default(), |a, &i| a + contents(i));
                let c = area * leaf_cost(held[n], pack_cost, sphere_cost);
                plan.cost[row..row + width].fill(c);
                plan.leaf[n] = true;
                continue;
            }
            let (l, r) = (node.first_index as usize, node.first_index as usize + 1);
            held[n] = held[l] + held[r];
            // the best split of j slots between the two children (each gets one
            // at least; the first of equal costs)
            for (j, d) in dist.iter_mut().enumerate().skip(2) {
                *d = (1..j)
                    .map(|k| {
                        (
                            plan.cost[l * width + k - 1] + plan.cost[r * width + j - k - 1],
                            k as u8,
                        )
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .expect("j >= 2 slots split at least one way");
            }
            let as_node = area + dist[width].0;
            plan.node_split[n] = dist[width].1;
            let fits = held[n].triangles + held[n].spheres <= max_leaf;
            let as_leaf = if fits {
                area * leaf_cost(held[n], pack_cost, sphere_cost)
            } else {
                f64::INFINITY
            };
            plan.leaf[n] = fits && as_leaf <= as_node;
            plan.cost[row] = as_leaf.min(as_node);
            for (i, &(split, k)) in dist.iter().enumerate().skip(2) {
                let fewer = plan.cost[row + i - 2];
                if split < fewer {
                    plan.cost[row + i - 1] = split;
                    plan.split[row + i - 1] = k;
                } else {
                    plan.cost[row + i - 1] = fewer;
                }
            }
        }
        plan
    }

    /// Whether binary node `n`, as a child slot, becomes a leaf (a binary
    /// leaf always does).
    pub(crate) fn is_leaf(&self, n: usize) -> bool {
        self.leaf[n]
    }

    /// The binary nodes that become the child slots of the wide node made
    /// of inner binary node `n`.
    pub(crate) fn children(&self, bvh2: &Bvh2, n: usize, out: &mut Vec<usize>) {
        out.clear();
        let node = &bvh2.nodes[n];
        if node.is_leaf() {
            out.push(n);
            return;
        }
        let l = node.first_index as usize;
        let k = self.node_split[n] as usize;
        self.roots(bvh2, l, k, out);
        self.roots(bvh2, l + 1, self.width - k, out);
    }

    /// The roots of subtree `n`'s best representation in at most `i` slots.
    fn roots(&self, bvh2: &Bvh2, n: usize, i: usize, out: &mut Vec<usize>) {
        let node = &bvh2.nodes[n];
        if i == 1 || node.is_leaf() {
            out.push(n);
            return;
        }
        match self.split[n * self.width + i - 1] as usize {
            0 => self.roots(bvh2, n, i - 1, out),
            k => {
                let l = node.first_index as usize;
                self.roots(bvh2, l, k, out);
                self.roots(bvh2, l + 1, i - k, out);
            }
        }
    }

    /// The least cost of the whole tree (the root as a wide node), relative
    /// to the root's area: what `Bvh::expected_cost` of the tree built from
    /// this plan must give.
    #[cfg(test)]
    pub(crate) fn root_cost(&self, bvh2: &Bvh2) -> f64 {
        let root = &bvh2.nodes[0];
        let area = half_area(root.aabb());
        let c = if root.is_leaf() {
            area + self.cost[0]
        } else {
            let k = self.node_split[0] as usize;
            let l = root.first_index as usize;
            area + self.cost[l * self.width + k - 1]
                + self.cost[(l + 1) * self.width + self.width - k - 1]
        };
        c / area
    }
}

/// Cost of testing a leaf's primitives, per unit of its box's area.
fn leaf_cost(c: Contents, pack_cost: f32, sphere_cost: f32) -> f64 {
    pack_cost as f64 * c.triangles.div_ceil(4) as f64 + sphere_cost as f64 * c.spheres as f64
}

/// Half the surface area of a box, in f64.
fn half_area(b: &Aabb) -> f64 {
    let d = b.max.as_dvec3() - b.min.as_dvec3();
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// The binary tree's nodes, children before parents.
fn post_order(bvh2: &Bvh2) -> Vec<usize> {
    let mut order = Vec::with_capacity(bvh2.nodes.len());
    let mut stack = vec![0usize];
    while let Some(n) = stack.pop() {
        order.push(n);
        let node = &bvh2.nodes[n];
        if !node.is_leaf() {
            stack.push(node.first_index as usize);
            stack.push(node.first_index as usize + 1);
        }
    }
    order.reverse();
    order
}

/// Every primitive under binary node `n`, in tree order.
pub(crate) fn primitives_under(bvh2: &Bvh2, n: usize, out: &mut Vec<u32>) {
    out.clear();
    let mut stack = vec![n];
    while let Some(n) = stack.pop() {
        let node = &bvh2.nodes[n];
        if node.is_leaf() {
            let first = node.first_index as usize;
            out.extend_from_slice(&bvh2.primitive_indices[first..first + node.prim_count as usize]);
        } else {
            // right pushed first: the left subtree's primitives come first
            stack.push(node.first_index as usize + 1);
            stack.push(node.first_index as usize);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;
    use obvhs::BvhBuildParams;
    use obvhs::bvh2::builder::build_bvh2;
    use obvhs::triangle::Triangle;

    const PACK: f32 = 1.4;

    fn random_tree(n: usize, seed: u64) -> Bvh2 {
        let mut s = crate::sampler::Sampler::new(seed, 0, 0);
        let mut point = || Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 10.0;
        let tris: Vec<Triangle> = (0..n)
            .map(|_| {
                let a = point();
                Triangle {
                    v0: a,
                    v1: a + 0.2 * point(),
                    v2: a + 0.2 * point(),
                }
            })
            .collect();
        let params = BvhBuildParams {
            max_prims_per_leaf: 1,
            ..BvhBuildParams::medium_build()
        };
        build_bvh2(&tris, params, &mut Default::default())
    }

    fn tri(_: u32) -> Contents {
        Contents {
            triangles: 1,
            spheres: 0,
        }
    }

    /// The cost of a wide node made of binary node `n` whose slots are
    /// chosen at random: inner nodes opened at random while there is room,
    /// each slot made a leaf at random where it may be one.
    fn random_collapse(
        bvh2: &Bvh2,
        n: usize,
        width: usize,
        s: &mut crate::sampler::Sampler,
    ) -> f64 {
        let nodes = &bvh2.nodes;
        let mut slots = if nodes[n].is_leaf() {
            vec![n]
        } else {
            vec![
                nodes[n].first_index as usize,
                nodes[n].first_index as usize + 1,
            ]
        };
        while slots.len() < width && s.next_1d() < 0.8 {
            let inner: Vec<usize> = (0..slots.len())
                .filter(|&i| !nodes[slots[i]].is_leaf())
                .collect();
            if inner.is_empty() {
                break;
            }
            let i = inner[(s.next_1d() * inner.len() as f32) as usize];
            let first = nodes[slots[i]].first_index as usize;
            slots[i] = first;
            slots.push(first + 1);
        }
        let mut cost = half_area(nodes[n].aabb());
        for c in slots {
            let mut prims = Vec::new();
            primitives_under(bvh2, c, &mut prims);
            let area = half_area(nodes[c].aabb());
            let may_leaf = nodes[c].is_leaf() || prims.len() <= 8;
            cost += if nodes[c].is_leaf() || (may_leaf && s.next_1d() < 0.5) {
                area * PACK as f64 * prims.len().div_ceil(4) as f64
            } else {
                random_collapse(bvh2, c, width, s)
            };
        }
        cost
    }

    /// No collapse chosen at random is cheaper than the planned one, and the
    /// plan's cost is reached by some of them only rarely.
    #[test]
    fn no_random_collapse_beats_the_plan() {
        let mut s = crate::sampler::Sampler::new(11, 0, 0);
        for (n, width) in [(30, 4), (60, 8), (200, 8)] {
            let bvh2 = random_tree(n, n as u64);
            let plan = Plan::new(&bvh2, width, 8, PACK, 1.0, tri);
            let best = plan.root_cost(&bvh2);
            let root_area = half_area(bvh2.nodes[0].aabb());
            let mut least = f64::INFINITY;
            for _ in 0..3000 {
                let c = random_collapse(&bvh2, 0, width, &mut s) / root_area;
                assert!(
                    c >= best * (1.0 - 1e-5),
                    "{n} prims, width {width}: {c} < {best}"
                );
                least = least.min(c);
            }
            assert!(
                least < best * 1.5,
                "random collapses cost {least}, the plan {best}"
            );
        }
    }

    /// Every primitive of `bvh2` (`n` of them) is under exactly one planned
    /// slot, wide nodes have 1 to `width` slots, and planned leaves are
    /// binary leaves or hold at most 8 primitives.
    fn check_covers(bvh2: &Bvh2, plan: &Plan, n: usize, width: usize) {
        let (mut seen, mut kids, mut ids) = (vec![0u32; n], Vec::new(), Vec::new());
        let mut work = vec![0usize];
        while let Some(node) = work.pop() {
            plan.children(bvh2, node, &mut kids);
            assert!(!kids.is_empty() && kids.len() <= width);
            for &k in &kids {
                if plan.is_leaf(k) {
                    primitives_under(bvh2, k, &mut ids);
                    assert!(bvh2.nodes[k].is_leaf() || ids.len() <= 8);
                    for &i in &ids {
                        seen[i as usize] += 1;
                    }
                } else {
                    work.push(k);
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }

    #[test]
    fn the_plan_covers_every_primitive_once() {
        let bvh2 = random_tree(500, 3);
        check_covers(&bvh2, &Plan::new(&bvh2, 8, 8, PACK, 1.0, tri), 500, 8);
    }

    /// Boxes whose f32 half area overflows (extents of 1e25, finite
    /// coordinates) still get a valid plan, and a finite cost.
    #[test]
    fn huge_boxes_get_a_valid_plan() {
        let mut tris: Vec<Triangle> = (0..40)
            .map(|i| {
                let a = Vec3A::new(i as f32, 0.0, 0.0);
                Triangle {
                    v0: a,
                    v1: a + Vec3A::X,
                    v2: a + Vec3A::Y,
                }
            })
            .collect();
        tris.push(Triangle {
            v0: Vec3A::splat(-1e25),
            v1: Vec3A::new(1e25, -1e25, 1e25),
            v2: Vec3A::splat(1e25),
        });
        let params = BvhBuildParams {
            max_prims_per_leaf: 1,
            ..BvhBuildParams::medium_build()
        };
        let bvh2 = build_bvh2(&tris, params, &mut Default::default());
        assert!(bvh2.nodes[0].aabb().half_area().is_infinite());
        for width in [4, 8] {
            let plan = Plan::new(&bvh2, width, 8, PACK, 1.0, tri);
            assert!(plan.root_cost(&bvh2).is_finite());
            check_covers(&bvh2, &plan, tris.len(), width);
        }
    }
}
