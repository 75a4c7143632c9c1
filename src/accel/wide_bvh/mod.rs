//! Wide BVHs whose nodes hold their 4 or 8 child boxes as SoA lanes and whose
//! leaves hold triangles in SoA packs of four: the BVH4 / BVH8 + Triangle4
//! layouts of Embree (Wald et al., "Embree: A Kernel Framework for Efficient
//! CPU Ray Tracing", SIGGRAPH 2014). One ray tests four boxes, or four
//! triangles, per 4-lane SIMD operation (glam `Vec4`: SSE on x86-64, scalar
//! elsewhere), or an eight-wide node's boxes in one AVX operation.
//!
//! The tree is collapsed from a `Bvh2` (obvhs's layout) by the SAH-optimal
//! dynamic program of `accel/collapse.rs`, which also chooses the leaves.
//!
//! One file per stage: `layout.rs` the nodes, child-slot words, packs and
//! the tree's arrays; `build.rs` the collapse into that layout; `traverse.rs`
//! the node and pack tests and the two queries; `stack.rs` the traversal
//! stack and the bound, from the tree's depth, that its unchecked pushes
//! rely on.

mod build;
mod layout;
mod stack;
mod traverse;

pub(super) use build::MAX_LEAF;
pub(crate) use layout::{Bvh, Bvh4, Bvh8};
pub(crate) use traverse::Found;
pub(super) use traverse::avx_available;

#[cfg(test)]
mod tests {
    use glam::Vec3A;
    use obvhs::BvhBuildParams;
    use obvhs::bvh2::builder::build_bvh2;
    use obvhs::ray::Ray;
    use obvhs::rt_triangle::RtTriangle;

    use super::build::plan;
    use super::stack::INLINE_STACK;
    use super::*;
    use crate::accel::{Prim, PrimInfo};
    use crate::shape::intersect_sphere;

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
        let need = tree.stack_need.entries();
        assert!(need > 64, "depth only needs {need}");
        assert!(need <= INLINE_STACK);
        for heap in [false, true] {
            if heap {
                // as a tree too deep for the inline buffer would
                tree.stack_need = tree.stack_need.widened(INLINE_STACK + 1);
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
