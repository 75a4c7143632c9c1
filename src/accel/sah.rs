//! Top-down binned SAH build of a binary BVH (Wald, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies", 2007; pbrt-v4 `BVHAggregate`), in
//! obvhs's `Bvh2` layout with one primitive per leaf (the wide tree's
//! collapse chooses the leaves).
//!
//! It stands next to obvhs's own builder (PLOC: bottom-up over Morton order),
//! which on large planar grids of triangles merges across the walls of a room
//! early: on the Cornell box split into 122,882 triangles
//! (`benches/peers/dense_scene.py`) the SAH cost of its inner nodes is 6x
//! this builder's (182 against 30), and a closest-hit ray visits 73 BVH4
//! nodes instead of 10. On the plain Cornell box PLOC's tree is the better
//! one; `Accel` keeps whichever is expected to be cheaper.

use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::node::Bvh2Node;

/// Centroid bins per axis.
const BINS: usize = 32;

/// A binary BVH over `aabbs` (at least one) with one primitive per leaf,
/// parents before children, each pair of children adjacent with the left one
/// at an odd index (obvhs's layout). Primitives whose centroids coincide
/// cannot be split by position; up to `max_leaf` of them share a leaf, more
/// are halved by index. Subtrees of more than [`PARALLEL_ABOVE`] primitives
/// are built in parallel: the splits, and so the tree, are the same whatever
/// the thread count.
pub fn build(aabbs: &[Aabb], max_leaf: usize) -> Bvh2 {
    debug_assert!(!aabbs.is_empty(), "no primitives");
    let centroids: Vec<Vec3A> = aabbs.iter().map(Aabb::center).collect();
    let mut indices: Vec<u32> = (0..aabbs.len() as u32).collect();
    let input = Input {
        aabbs,
        centroids: &centroids,
        max_leaf: max_leaf.max(1),
    };
    let tree = input.subtree(&mut indices, 0);
    let mut nodes = vec![Bvh2Node::default(); tree.len()];
    tree.write(&mut nodes, 0, 1);
    Bvh2 {
        nodes,
        primitive_indices: indices,
        children_are_ordered_after_parents: true,
        max_depth: tree.depth().max(obvhs::bvh2::DEFAULT_MAX_STACK_DEPTH),
        ..Bvh2::default()
    }
}

/// Subtrees at least this large are split in parallel (rayon); smaller ones
/// are built by one thread, which keeps the tasks coarse.
const PARALLEL_ABOVE: usize = 1 << 15;

/// What every node of the build reads.
struct Input<'a> {
    aabbs: &'a [Aabb],
    centroids: &'a [Vec3A],
    max_leaf: usize,
}

/// A subtree in obvhs's layout, as the parallel build makes it: subtrees
/// built by one thread, joined under the nodes of the parallel splits. It is
/// flattened once, by [`Subtree::write`], instead of copying the children's
/// nodes at every parallel level.
enum Subtree {
    /// Nodes with the root at 0; leaves index the whole build's
    /// `primitive_indices`.
    Serial { nodes: Vec<Bvh2Node>, depth: usize },
    Split {
        bounds: Aabb,
        children: Box<(Subtree, Subtree)>,
        len: usize,
        depth: usize,
    },
}

impl Subtree {
    fn len(&self) -> usize {
        match self {
            Subtree::Serial { nodes, .. } => nodes.len(),
            Subtree::Split { len, .. } => *len,
        }
    }

    fn depth(&self) -> usize {
        match self {
            Subtree::Serial { depth, .. } | Subtree::Split { depth, .. } => *depth,
        }
    }

    /// Writes the subtree into `out` with its root at `root` and its other
    /// nodes from `rest` on, in the order: root, the two child roots, then
    /// the left child's other nodes, then the right child's, so that every
    /// pair of children stays adjacent at an odd index.
    fn write(&self, out: &mut [Bvh2Node], root: usize, rest: usize) {
        // local index k of this subtree -> its place in `out`
        let place = |k: u32| if k == 0 { root } else { rest + k as usize - 1 } as u32;
        match self {
            Subtree::Serial { nodes, .. } => {
                for (k, n) in nodes.iter().enumerate() {
                    let mut n = *n;
                    if !n.is_leaf() {
                        n.first_index = place(n.first_index);
                    }
                    out[place(k as u32) as usize] = n;
                }
            }
            Subtree::Split {
                bounds, children, ..
            } => {
                let (a, b) = &**children;
                // local layout: 0 root, 1 and 2 the child roots, a's other
                // nodes from 3, b's after them
                out[root] = Bvh2Node::new(*bounds, 0, place(1));
                a.write(out, rest, rest + 2);
                b.write(out, rest + 1, rest + 1 + a.len());
            }
        }
    }
}

impl Input<'_> {
    /// The bounds of `range`, and where it splits (`None`: a leaf).
    fn node(&self, range: &mut [u32]) -> (Aabb, Option<usize>) {
        // the node's box and its centroids' box, in one pass
        let (bounds, centroid_bounds) =
            range
                .iter()
                .fold((Aabb::empty(), Aabb::empty()), |(mut b, mut c), &i| {
                    b = b.union(&self.aabbs[i as usize]);
                    c.extend(self.centroids[i as usize]);
                    (b, c)
                });
        let mid = match split(range, self.aabbs, self.centroids, &centroid_bounds) {
            Some(k) => Some(k),
            None if range.len() > self.max_leaf => Some(range.len() / 2),
            None => None,
        };
        (bounds, mid)
    }

    /// The subtree over `range`, which starts at `offset` in the build's indices.
    fn subtree(&self, range: &mut [u32], offset: usize) -> Subtree {
        if range.len() < PARALLEL_ABOVE {
            return self.serial(range, offset);
        }
        let (bounds, mid) = self.node(range);
        let Some(mid) = mid else {
            let leaf = Bvh2Node::new(bounds, range.len() as u32, offset as u32);
            return Subtree::Serial {
                nodes: vec![leaf],
                depth: 1,
            };
        };
        let (left, right) = range.split_at_mut(mid);
        let (a, b) = rayon::join(
            || self.subtree(left, offset),
            || self.subtree(right, offset + mid),
        );
        Subtree::Split {
            bounds,
            len: 1 + a.len() + b.len(),
            depth: 1 + a.depth().max(b.depth()),
            children: Box::new((a, b)),
        }
    }

    /// The subtree over `range` by one thread: nodes are numbered in the
    /// order a work stack meets them.
    fn serial(&self, range: &mut [u32], offset: usize) -> Subtree {
        let mut nodes = vec![Bvh2Node::default(); 1];
        nodes.reserve(2 * range.len());
        // (node, range within `range`, depth)
        let mut work = vec![(0usize, 0usize, range.len(), 1usize)];
        let mut depth = 1;
        while let Some((node, start, end, d)) = work.pop() {
            depth = depth.max(d);
            let (bounds, mid) = self.node(&mut range[start..end]);
            let Some(mid) = mid.map(|k| start + k) else {
                let first = (offset + start) as u32;
                nodes[node] = Bvh2Node::new(bounds, (end - start) as u32, first);
                continue;
            };
            let first = nodes.len();
            nodes.push(Bvh2Node::default());
            nodes.push(Bvh2Node::default());
            nodes[node] = Bvh2Node::new(bounds, 0, first as u32);
            work.push((first, start, mid, d + 1));
            work.push((first + 1, mid, end, d + 1));
        }
        Subtree::Serial { nodes, depth }
    }
}

/// Partitions `range` at the binned split of least surface area heuristic
/// cost, A(left) N(left) + A(right) N(right), over all three axes; returns
/// the size of the left part, or `None` for a leaf (one primitive, or
/// centroids that all coincide).
fn split(
    range: &mut [u32],
    aabbs: &[Aabb],
    centroids: &[Vec3A],
    centroid_bounds: &Aabb,
) -> Option<usize> {
    if range.len() < 2 {
        return None;
    }
    let cb = centroid_bounds;
    let extent = cb.diagonal();
    let scale = Vec3A::select(
        extent.cmpgt(Vec3A::ZERO),
        Vec3A::splat(BINS as f32) / extent,
        Vec3A::ZERO,
    );
    let bin = |i: u32, axis: usize| -> usize {
        let b = (centroids[i as usize][axis] - cb.min[axis]) * scale[axis];
        (b as usize).min(BINS - 1)
    };
    // all three axes' bins in one pass over the primitives
    let mut count = [[0u32; BINS]; 3];
    let mut boxes = [[Aabb::empty(); BINS]; 3];
    for &i in range.iter() {
        let aabb = &aabbs[i as usize];
        for axis in 0..3 {
            let b = bin(i, axis);
            count[axis][b] += 1;
            boxes[axis][b] = boxes[axis][b].union(aabb);
        }
    }
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, last bin on the left)
    for axis in (0..3).filter(|&a| extent[a] > 0.0) {
        let (count, boxes) = (&count[axis], &boxes[axis]);
        // cost of the right part of each split, swept from the right
        let mut right = [0.0f32; BINS];
        let (mut acc, mut n) = (Aabb::empty(), 0);
        for b in (1..BINS).rev() {
            acc = acc.union(&boxes[b]);
            n += count[b];
            right[b - 1] = acc.half_area() * n as f32;
        }
        let (mut acc, mut n) = (Aabb::empty(), 0);
        for b in 0..BINS - 1 {
            acc = acc.union(&boxes[b]);
            n += count[b];
            if n == 0 || n as usize == range.len() {
                continue;
            }
            let cost = acc.half_area() * n as f32 + right[b];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, b));
            }
        }
    }
    let (_, axis, last) = best?;
    let mut k = 0;
    for j in 0..range.len() {
        if bin(range[j], axis) <= last {
            range.swap(j, k);
            k += 1;
        }
    }
    Some(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use obvhs::rt_triangle::RtTriangle;

    /// Two triangles per cell of a k x k grid over the unit square in z = 0.
    fn grid(k: usize) -> Vec<Aabb> {
        let mut out = Vec::new();
        let p = |i: usize, j: usize| Vec3A::new(i as f32 / k as f32, j as f32 / k as f32, 0.0);
        for i in 0..k {
            for j in 0..k {
                out.push(RtTriangle::new(p(i, j), p(i + 1, j), p(i + 1, j + 1)).aabb());
                out.push(RtTriangle::new(p(i, j), p(i + 1, j + 1), p(i, j + 1)).aabb());
            }
        }
        out
    }

    /// Every primitive in exactly one leaf, every box inside its parent's,
    /// children after their parent.
    fn check(bvh: &Bvh2, aabbs: &[Aabb]) {
        let mut seen = vec![0u32; aabbs.len()];
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let node = &bvh.nodes[i];
            let inside =
                |b: &Aabb| node.aabb().min.cmple(b.min).all() && node.aabb().max.cmpge(b.max).all();
            if node.is_leaf() {
                let first = node.first_index as usize;
                for &p in &bvh.primitive_indices[first..first + node.prim_count as usize] {
                    seen[p as usize] += 1;
                    assert!(inside(&aabbs[p as usize]));
                }
            } else {
                let c = node.first_index as usize;
                assert!(c > i, "children after their parent");
                for child in [c, c + 1] {
                    assert!(inside(bvh.nodes[child].aabb()));
                    stack.push(child);
                }
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "every primitive once");
    }

    /// The parallel build (above `PARALLEL_ABOVE` primitives) makes the tree
    /// the one-thread build makes: the same leaves in the same order, each
    /// under the same chain of boxes.
    #[test]
    fn parallel_and_serial_builds_make_the_same_tree() {
        let aabbs = grid(140); // 39,200 triangles
        assert!(aabbs.len() > PARALLEL_ABOVE);
        let parallel = build(&aabbs, 8);
        check(&parallel, &aabbs);
        let centroids: Vec<Vec3A> = aabbs.iter().map(Aabb::center).collect();
        let mut indices: Vec<u32> = (0..aabbs.len() as u32).collect();
        let input = Input {
            aabbs: &aabbs,
            centroids: &centroids,
            max_leaf: 8,
        };
        let Subtree::Serial { nodes: serial, .. } = input.serial(&mut indices, 0) else {
            unreachable!("one thread builds a flat list")
        };
        assert_eq!(parallel.primitive_indices, indices);
        // the leaves, depth first, left before right, with their boxes
        fn leaves(nodes: &[Bvh2Node]) -> Vec<(u32, u32, [f32; 6])> {
            let mut out = Vec::new();
            let mut stack = vec![0usize];
            while let Some(i) = stack.pop() {
                let n = &nodes[i];
                if n.is_leaf() {
                    let b = n.aabb();
                    out.push((
                        n.first_index,
                        n.prim_count,
                        [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z],
                    ));
                } else {
                    stack.push(n.first_index as usize + 1);
                    stack.push(n.first_index as usize);
                }
            }
            out
        }
        assert_eq!(leaves(&parallel.nodes), leaves(&serial));
        assert_eq!(parallel.nodes.len(), serial.len());
    }

    #[test]
    fn trees_are_valid() {
        for aabbs in [grid(1), grid(7), grid(32)] {
            check(&build(&aabbs, 8), &aabbs);
        }
        // coinciding centroids: one leaf, or leaves of at most max_leaf
        let same = vec![grid(1)[0]; 5];
        let bvh = build(&same, 8);
        check(&bvh, &same);
        assert_eq!(bvh.nodes.len(), 1);
        let many = vec![grid(1)[0]; 300];
        let bvh = build(&many, 8);
        check(&bvh, &many);
        assert!(bvh.nodes.iter().all(|n| n.prim_count <= 8));
    }

    /// On a planar grid every level of a good tree tiles the square once, so
    /// the inner nodes' surface area heuristic cost (the expected number of
    /// inner nodes a ray through the root's box visits: sum of half areas
    /// over the root's) is about the tree's depth, log2 n.
    #[test]
    fn a_planar_grid_gets_a_tree_of_cost_near_its_depth() {
        let aabbs = grid(32);
        let bvh = build(&aabbs, 8);
        let root = bvh.nodes[0].aabb().half_area();
        let inner: f32 = bvh
            .nodes
            .iter()
            .filter(|n| !n.is_leaf())
            .map(|n| n.aabb().half_area() / root)
            .sum();
        let depth = (aabbs.len() as f32).log2();
        assert!(inner < 1.25 * depth, "inner cost {inner}, depth {depth}");
    }
}
