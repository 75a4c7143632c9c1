//! Cross-checks every BVH kind against a brute-force loop over all primitives:
//! random rays from inside and outside a triangle soup, a closed cube and
//! overlapping spheres must give the same closest t, the same primitive and the
//! same occlusion answer.

mod common;

use common::SceneBuilder;
use glam::{Affine3A, Vec3, Vec3A};
use obvhs::ray::Ray;
use obvhs::rt_triangle::RtTriangle;
use rendeq::accel::{Accel, BvhKind};
use rendeq::sampler::Sampler;
use rendeq::scene::{Mesh, Scene, SphereDesc, parse_scene};
use rendeq::shape::intersect_sphere;
use rendeq::warp::square_to_uniform_sphere;

/// A camera and one grey material: the meshes are added in code.
fn base() -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, -5.0], [0.0; 3], 40.0, [16, 16]).lambert("grey", [0.5; 3])
}

fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        name: "m".into(),
        positions,
        normals: Vec::new(),
        uvs: Vec::new(),
        indices,
        material: 0,
        to_world: Affine3A::IDENTITY,
    }
}

/// A soup of 600 random triangles of varied size, a closed unit cube and 40
/// overlapping spheres, some of them large enough to contain ray origins.
fn scene() -> Scene {
    let mut scene = parse_scene(&base().text(), "bruteforce.toml".as_ref(), ".".as_ref()).unwrap();
    let mut s = Sampler::new(7, 0, 0);
    let point = |s: &mut Sampler, r: f32| {
        let (a, b) = (s.next_2d(), s.next_1d());
        Vec3::new(a.x, a.y, b) * 2.0 * r - Vec3::splat(r)
    };
    let mut soup = Vec::new();
    for i in 0..600 {
        let c = point(&mut s, 1.5);
        let size = [0.02, 0.2, 1.0][i % 3];
        soup.extend([c, c + point(&mut s, size), c + point(&mut s, size)]);
    }
    let tris = (0..600).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    scene.meshes.push(mesh(soup, tris));
    let corners = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2) as f32) - 0.5)
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let cube = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    scene.meshes.push(mesh(corners, cube));
    for i in 0..40 {
        scene.spheres.push(SphereDesc {
            name: format!("sphere {i}"),
            center: Vec3A::from(point(&mut s, 1.2)),
            radius: [0.05, 0.3, 0.8, 1.5][i % 4],
            material: 0,
        });
    }
    scene
}

/// Closest (t, canonical id) over all primitives, strictly before `tmax`.
fn brute_force(scene: &Scene, ray: &Ray) -> Option<(f32, u32)> {
    let mut best: Option<(f32, u32)> = None;
    let mut id = 0;
    let mut consider = |t: f32, id: u32| {
        if t < best.map_or(ray.tmax, |b| b.0) {
            best = Some((t, id));
        }
    };
    for m in &scene.meshes {
        let p: Vec<Vec3A> = m.world_positions().collect();
        for &[a, b, c] in &m.indices {
            let tri = RtTriangle::new(p[a as usize], p[b as usize], p[c as usize]);
            consider(tri.intersect(ray), id);
            id += 1;
        }
    }
    for s in &scene.spheres {
        consider(intersect_sphere(s.center, s.radius, ray), id);
        id += 1;
    }
    best
}

#[test]
fn every_bvh_kind_matches_brute_force() {
    let scene = scene();
    let n_prims = scene.triangle_count() + scene.spheres.len();
    for kind in BvhKind::ALL {
        let accel = Accel::build_with(&scene, kind);
        assert_eq!(accel.len(), n_prims);
        let (mut hits, mut occluded, mut sphere_hits) = (0, 0, 0);
        for i in 0..20_000 {
            let mut s = Sampler::new(11, i, 0);
            let o = Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - Vec3A::splat(2.0);
            let d = square_to_uniform_sphere(s.next_2d());
            let tmax = if i % 2 == 0 {
                f32::INFINITY
            } else {
                3.0 * s.next_1d()
            };
            let ray = Ray::new(o, d, 0.0, tmax);
            let expected = brute_force(&scene, &ray);
            let got = accel.intersect(o, d, tmax).map(|h| (h.t, h.prim));
            match (expected, got) {
                (None, None) => {}
                (Some((te, pe)), Some((tg, pg))) => {
                    // an exact tie between two primitives may report either
                    assert_eq!(te, tg, "{kind:?} ray {i}: closest t");
                    if pe != pg {
                        let r = Ray::new(o, d, 0.0, f32::INFINITY);
                        let other = brute_force(&scene, &Ray { tmax: tg, ..r });
                        assert!(
                            other.is_none_or(|(t, _)| t >= tg),
                            "{kind:?} ray {i}: primitive {pg} instead of {pe}"
                        );
                    }
                    hits += 1;
                    sphere_hits += (pg as usize >= scene.triangle_count()) as u32;
                }
                (e, g) => panic!("{kind:?} ray {i}: expected {e:?}, got {g:?}"),
            }
            let occ = accel.occluded(o, d, tmax);
            assert_eq!(occ, expected.is_some(), "{kind:?} ray {i}: occlusion");
            occluded += occ as u32;
        }
        // the comparison is not vacuous: many rays hit, spheres and triangles both
        assert!(
            hits > 5_000 && sphere_hits > 1_000,
            "{kind:?}: {hits} hits, {sphere_hits} on spheres"
        );
        assert!(occluded > 5_000);
    }
}

/// rendeq's wide BVHs (4- or 8-wide, from either binary tree) test the same
/// triangles with the same code, so apart from exact ties in t their hit
/// records agree in every field.
#[test]
fn every_wide_bvh_gives_the_same_hit_records() {
    let scene = scene();
    let a = Accel::build_with(&scene, BvhKind::QuadPloc);
    for kind in [
        BvhKind::QuadSah,
        BvhKind::OctPloc,
        BvhKind::OctSah,
        BvhKind::Auto,
    ] {
        let b = Accel::build_with(&scene, kind);
        let compared = same_hit_records(&a, &b);
        assert!(compared > 5_000, "{kind:?}: {compared} hits compared");
    }
}

/// Compares the hit records of `a` and `b` on random rays; returns how many
/// hits were on the same primitive (and compared field by field).
fn same_hit_records(a: &Accel, b: &Accel) -> usize {
    let mut compared = 0;
    for i in 0..20_000 {
        let mut s = Sampler::new(13, i, 0);
        let o = Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - Vec3A::splat(2.0);
        let d = square_to_uniform_sphere(s.next_2d());
        match (
            a.intersect(o, d, f32::INFINITY),
            b.intersect(o, d, f32::INFINITY),
        ) {
            (None, None) => {}
            (Some(ha), Some(hb)) => {
                assert_eq!(ha.t, hb.t, "ray {i}");
                if ha.prim == hb.prim {
                    assert_eq!(
                        (ha.p, ha.ng, ha.ns, ha.uv, ha.material),
                        (hb.p, hb.ng, hb.ns, hb.uv, hb.material),
                        "ray {i}"
                    );
                    compared += 1;
                }
            }
            (ha, hb) => panic!("ray {i}: {ha:?} against {hb:?}"),
        }
    }
    compared
}

#[test]
fn tiny_scenes_build_and_hit() {
    // a single triangle: the binary BVH is one leaf
    let mut scene = parse_scene(&base().text(), "one.toml".as_ref(), ".".as_ref()).unwrap();
    scene.meshes.push(mesh(
        vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2]],
    ));
    for kind in BvhKind::ALL {
        let accel = Accel::build_with(&scene, kind);
        let h = accel.intersect(Vec3A::new(0.0, 0.0, -2.0), Vec3A::Z, f32::INFINITY);
        assert_eq!(h.map(|h| (h.t, h.prim)), Some((2.0, 0)), "{kind:?}");
        assert!(accel.occluded(Vec3A::new(0.0, 0.0, -2.0), Vec3A::Z, 3.0));
        assert!(!accel.occluded(Vec3A::new(0.0, 0.0, -2.0), Vec3A::Z, 1.5));
        assert!(
            accel
                .intersect(Vec3A::new(0.0, 0.0, -2.0), -Vec3A::Z, f32::INFINITY)
                .is_none()
        );
    }
}

/// Every kind's hit records name the hit triangle's own mesh: its material,
/// and its vertex normals and uvs where it has them (the geometric normal
/// where it has none). Four interleaved meshes of random triangles, each with
/// its own material and constant vertex attributes (mesh k: uv (k, 2k), a
/// normal of its own; mesh 3 has neither), so a record taken from the wrong
/// triangle's tables shows.
#[test]
fn hit_records_carry_each_meshs_own_material_normals_and_uvs() {
    let text = base()
        .lambert("a", [0.1, 0.2, 0.3])
        .lambert("b", [0.3, 0.2, 0.1])
        .lambert("c", [0.2; 3])
        .text();
    let mut scene = parse_scene(&text, "records.toml".as_ref(), ".".as_ref()).unwrap();
    let normal = |k: usize| Vec3::new(1.0, k as f32, -2.0).normalize();
    let mut s = Sampler::new(11, 0, 0);
    let per_mesh = 300;
    for k in 0..4 {
        let mut positions = Vec::new();
        for _ in 0..per_mesh {
            let c = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 3.0 - Vec3::splat(1.5);
            let mut corner = || c + (Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) - 0.5) * 0.4;
            positions.extend([corner(), corner(), corner()]);
        }
        let n = positions.len();
        let mut m = mesh(
            positions,
            (0..per_mesh as u32)
                .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
                .collect(),
        );
        m.material = k as u32;
        if k < 3 {
            m.normals = vec![normal(k); n];
            m.uvs = vec![glam::Vec2::new(k as f32, 2.0 * k as f32); n];
        }
        scene.meshes.push(m);
    }
    for kind in BvhKind::ALL {
        let accel = Accel::build_with(&scene, kind);
        let mut hits = 0;
        for i in 0..4000 {
            let mut s = Sampler::new(12, i, 0);
            let o = Vec3A::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - Vec3A::splat(2.0);
            let Some(h) = accel.intersect(o, square_to_uniform_sphere(s.next_2d()), f32::INFINITY)
            else {
                continue;
            };
            let k = h.prim as usize / per_mesh;
            assert_eq!(h.material as usize, k, "{kind:?} ray {i}");
            if k < 3 {
                let want_uv = glam::Vec2::new(k as f32, 2.0 * k as f32);
                assert!(
                    (h.uv - want_uv).abs().max_element() < 1e-4,
                    "{kind:?} ray {i}: uv {}",
                    h.uv
                );
                assert!(
                    (h.ns - Vec3A::from(normal(k))).length() < 1e-4,
                    "{kind:?} ray {i}: ns {}",
                    h.ns
                );
            } else {
                assert_eq!(h.ns, h.ng, "{kind:?} ray {i}");
            }
            hits += 1;
        }
        assert!(hits > 1000, "{kind:?}: {hits} hits");
    }
}
