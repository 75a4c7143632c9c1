//! Shading normals ([docs/theory/rendering-equation.md](../docs/theory/rendering-equation.md#shading-normals)):
//! the BSDF works in the frame of the shading normal on the side wo lies on,
//! or of the geometric normal where that side is the geometric back, so no
//! first hit is black that the sky lights; and light never crosses the
//! geometric surface, however the shading normal leans.

mod common;

use std::f32::consts::PI;

use common::SceneBuilder;
use glam::{DVec3, Vec3A};
use rendeq::integrator::{Integrator, PathIntegrator};
use rendeq::prepared::PreparedScene;
use rendeq::sampler::Sampler;
use rendeq::settings::Strategy;

/// A UV sphere of radius 1 (`nu` segments around, `nv` from pole to pole)
/// whose vertex normals are the exact sphere normals, wound outwards.
fn smooth_sphere_obj(nu: usize, nv: usize) -> String {
    let mut obj = String::new();
    let vertex = |theta: f32, phi: f32| {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        Vec3A::new(st * cp, ct, -st * sp)
    };
    let mut points = vec![Vec3A::Y];
    for j in 1..nv {
        for i in 0..nu {
            points.push(vertex(
                PI * j as f32 / nv as f32,
                2.0 * PI * i as f32 / nu as f32,
            ));
        }
    }
    points.push(-Vec3A::Y);
    for p in &points {
        obj += &format!("v {} {} {}\nvn {} {} {}\n", p.x, p.y, p.z, p.x, p.y, p.z);
    }
    // 1-based indices: the north pole, the rings, the south pole
    let ring = |j: usize, i: usize| 2 + (j - 1) * nu + i % nu;
    let south = points.len();
    let mut face = |a: usize, b: usize, c: usize| obj_face(&mut obj, a, b, c);
    for i in 0..nu {
        face(1, ring(1, i), ring(1, i + 1));
        face(south, ring(nv - 1, i + 1), ring(nv - 1, i));
        for j in 1..nv - 1 {
            face(ring(j, i), ring(j + 1, i), ring(j + 1, i + 1));
            face(ring(j, i), ring(j + 1, i + 1), ring(j, i + 1));
        }
    }
    obj
}

fn obj_face(obj: &mut String, a: usize, b: usize, c: usize) {
    *obj += &format!("f {a}//{a} {b}//{b} {c}//{c}\n");
}

/// A white (albedo 1) Lambert faceted sphere (12 x 6 segments) with smooth
/// vertex normals under a constant sky of 1. Every first hit near its rim
/// reflects light: with the camera ray
/// above the geometric surface but below the plane of the interpolated
/// normal (the silhouettes of smooth meshes), a frame turned to the geometric
/// normal's side made eval, pdf and sample all zero, and every sample of such
/// a hit was exactly black. Each hit is traced 32 times here; at least one
/// must carry light (a single sample is zero only if its light sample and its
/// BSDF sample both fall below the surface).
#[test]
fn no_first_hit_on_a_smooth_sphere_under_a_sky_is_black() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sphere.obj"), smooth_sphere_obj(12, 6)).unwrap();
    let s = SceneBuilder::camera([0.0, 0.3, 4.0], [0.0; 3], 35.0, [400, 400])
        .spp_depth(1, -1)
        .lambert("white", [1.0; 3])
        .obj("sphere.obj", Some("white"))
        .constant_sky([1.0; 3])
        .scene(dir.path());
    assert_eq!(s.render.strategy, Strategy::Mis);
    let prepared = PreparedScene::new(&s);
    let integrator = PathIntegrator::new(&prepared);
    let cam = &s.camera;
    let (mut hits, mut silhouette, mut black) = (0, 0, Vec::new());
    for y in 0..cam.height {
        for x in 0..cam.width {
            let d = cam.direction(x as f32 + 0.5, y as f32 + 0.5);
            let Some(hit) = prepared.accel.intersect(cam.position, d, f32::INFINITY) else {
                continue;
            };
            let wo = -d;
            // the rim, where the normals part (the rest is cheap to skip)
            if hit.ng.dot(wo).abs() > 0.3 {
                continue;
            }
            hits += 1;
            let ng = hit.ng * hit.ng.dot(wo).signum();
            let ns = hit.ns * hit.ns.dot(ng).signum();
            silhouette += (ns.dot(wo) <= 0.0) as u32;
            let pixel = (y * cam.width + x) as u64;
            let lit = (0..32).any(|k| {
                let mut sampler = Sampler::new(7, pixel, k);
                integrator.sample(cam.position, d, &mut sampler).radiance() != Vec3A::ZERO
            });
            if !lit {
                black.push((x, y, ns.dot(wo)));
            }
        }
    }
    assert!(
        hits > 2000 && silhouette > 100,
        "{hits} hits, {silhouette} below the shading normal"
    );
    assert!(
        black.is_empty(),
        "{} of {hits} first hits ({silhouette} with wo below the shading normal's plane) \
         are black in 32 samples, e.g. (x, y, wo.ns) {:?}",
        black.len(),
        &black[..black.len().min(4)]
    );
}

/// A quad whose vertex normals lean 60 degrees, seen from above, lit only
/// from below (a sphere light and a point light under it, on the side the
/// shading normals' hemispheres reach into): the top stays exactly black, for
/// every estimator. Light must arrive on wo's side of the geometric surface.
#[test]
fn leaning_shading_normals_let_no_light_through_a_surface() {
    let dir = tempfile::tempdir().unwrap();
    let (s, c) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
    let mut obj = String::new();
    for (x, z) in [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)] {
        obj += &format!("v {x} 0 {z}\nvn {s} {c} 0\n");
    }
    obj_face(&mut obj, 1, 3, 2);
    obj_face(&mut obj, 1, 4, 3);
    std::fs::write(dir.path().join("quad.obj"), obj).unwrap();
    let s = SceneBuilder::camera([0.0, 3.0, 0.01], [0.0; 3], 40.0, [12, 12])
        .spp_depth(64, -1)
        .lambert("white", [0.8; 3])
        .emitter("lamp", [50.0; 3])
        .set("two_sided", true)
        .obj("quad.obj", Some("white"))
        .sphere([1.0, -0.6, 0.0], 0.5, "lamp")
        .point_light([0.5, -0.05, 0.2])
        .set("intensity", 20.0)
        .scene(dir.path());
    for strategy in [Strategy::Mis, Strategy::Nee, Strategy::Bsdf] {
        let film = common::render_with(&s, strategy, Some(2));
        let lit = film
            .pixels
            .iter()
            .filter(|p| p.beauty.mean != DVec3::ZERO)
            .count();
        assert_eq!(lit, 0, "{strategy:?}: {lit} pixels lit through the quad");
    }
}
