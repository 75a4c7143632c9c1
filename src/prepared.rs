//! The prepared scene: what the path tracer needs of a [`Scene`], built once
//! (the BVH over every triangle and sphere, and the light set) and shared by
//! every render of it. `rendeq compare` renders variants of one scene that
//! differ only in their lights or settings over the same BVH
//! (`PreparedScene::with_accel`).

use std::sync::Arc;

use glam::Vec3A;

use crate::accel::Accel;
use crate::light::{AreaLight, AreaShape, LightSet, SphereLight, TriangleLight};
use crate::scene::Scene;
use crate::settings::Strategy;

/// A scene ready to render.
pub struct PreparedScene<'s> {
    pub scene: &'s Scene,
    pub accel: Arc<Accel>,
    pub lights: LightSet,
}

impl<'s> PreparedScene<'s> {
    /// Builds the BVH and the lights (on the current rayon pool).
    pub fn new(scene: &'s Scene) -> Self {
        Self::with_accel(scene, Arc::new(Accel::build(scene)))
    }

    /// Prepares `scene` over an `accel` built from a scene with the same
    /// meshes and spheres (a variant with other lights, environment or
    /// settings), so the BVH is not built again.
    pub(crate) fn with_accel(scene: &'s Scene, accel: Arc<Accel>) -> Self {
        assert_eq!(
            accel.len(),
            scene.triangle_count() + scene.spheres.len(),
            "the BVH was built for other geometry"
        );
        Self {
            scene,
            accel,
            lights: light_set(scene),
        }
    }
}

/// Every emissive triangle and sphere, numbered like the acceleration
/// structure's canonical ids (triangles mesh by mesh, then spheres), with the
/// scene's punctual lights and environment.
fn light_set(scene: &Scene) -> LightSet {
    let mut lights = Vec::new();
    let mut light_of_prim = Vec::with_capacity(scene.triangle_count() + scene.spheres.len());
    for mesh in &scene.meshes {
        let mat = &scene.materials[mesh.material as usize];
        if !mat.is_emissive() {
            // no light on this mesh: no need for its world positions
            light_of_prim.resize(light_of_prim.len() + mesh.indices.len(), u32::MAX);
            continue;
        }
        let p: Vec<Vec3A> = mesh.world_positions().collect();
        for &[a, b, c] in &mesh.indices {
            let (p0, p1, p2) = (p[a as usize], p[b as usize], p[c as usize]);
            let (e1, e2) = (p1 - p0, p2 - p0);
            let cross = e1.cross(e2);
            let area = 0.5 * cross.length();
            if !(area > 0.0) {
                light_of_prim.push(u32::MAX);
                continue;
            }
            light_of_prim.push(lights.len() as u32);
            lights.push(AreaLight {
                shape: AreaShape::Triangle(TriangleLight {
                    p0,
                    e1,
                    e2,
                    n: cross.normalize(),
                    area,
                }),
                radiance: mat.emission,
                two_sided: mat.two_sided,
            });
        }
    }
    for s in &scene.spheres {
        let mat = &scene.materials[s.material as usize];
        if mat.is_emissive() {
            light_of_prim.push(lights.len() as u32);
            lights.push(AreaLight {
                shape: AreaShape::Sphere(SphereLight {
                    center: s.center,
                    radius: s.radius,
                }),
                radiance: mat.emission,
                two_sided: mat.two_sided,
            });
        } else {
            light_of_prim.push(u32::MAX);
        }
    }
    LightSet::new(
        lights,
        light_of_prim,
        scene.punctual_lights.clone(),
        // with MIS, the environment's light samples go where BSDF sampling
        // is weak (MIS compensation); the other strategies need its whole
        // density
        scene
            .environment
            .clone()
            .map(|e| match scene.render.strategy {
                Strategy::Mis => Arc::new(e.mis_compensated()),
                Strategy::Nee | Strategy::Bsdf => e,
            }),
        scene.bounding_sphere(),
    )
}
