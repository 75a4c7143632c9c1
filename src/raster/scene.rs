//! [`RasterScene`]: what the rasterizer draws, made from a [`Scene`]
//! (spheres tessellated, materials and lights in the rasterizer's terms).

use glam::Vec3A;

use super::geometry::RasterMesh;
use super::lighting::RasterLight;
use super::material::RasterMaterial;
use crate::scene::Scene;
use crate::scene::raster_inputs::RasterSettings;

/// Everything the rasterizer draws, in object space with world transforms.
#[derive(Debug, Clone)]
pub struct RasterScene {
    pub meshes: Vec<RasterMesh>,
    pub materials: Vec<RasterMaterial>,
    /// World-space punctual lights (the headlight is added per frame).
    pub lights: Vec<RasterLight>,
    pub settings: RasterSettings,
}

impl RasterScene {
    /// The scene's meshes, its spheres tessellated with
    /// `settings.sphere_segments`, its materials and lights. With an
    /// `[environment]`, every material mirrors it with k_refl = k_spec: for a
    /// sharp normalized lobe that is the weight the path tracer gives the
    /// environment seen in the mirror direction.
    pub fn from_scene(scene: &Scene) -> anyhow::Result<Self> {
        let mut meshes: Vec<RasterMesh> = scene
            .meshes
            .iter()
            .map(RasterMesh::from_scene_mesh)
            .collect();
        meshes.extend(scene.spheres.iter().map(|s| {
            RasterMesh::sphere(
                s.center,
                s.radius,
                scene.raster.settings.sphere_segments,
                s.material,
            )
        }));
        let mut materials = Vec::with_capacity(scene.materials.len());
        for (m, inputs) in scene.materials.iter().zip(&scene.raster.materials) {
            let mut r = RasterMaterial::from_material(m, inputs)?;
            if scene.environment.is_some() {
                r.k_refl = r.ks;
            }
            materials.push(r);
        }
        Ok(Self {
            meshes,
            materials,
            lights: scene
                .punctual_lights
                .iter()
                .enumerate()
                // A light pushed without an ambient entry has none; `zip` would
                // silently drop it.
                .map(|(i, &light)| RasterLight {
                    light,
                    ambient: scene
                        .raster
                        .light_ambient
                        .get(i)
                        .copied()
                        .unwrap_or(Vec3A::ZERO),
                })
                .collect(),
            settings: scene.raster.settings,
        })
    }

    /// Whether anything lights the frame: a punctual light, the headlight or
    /// the global ambient. Area lights do not light the rasterizer (their
    /// emission only shows on themselves) unless their stand-ins
    /// ([`super::area_lights`]) are added to `lights`.
    pub fn has_light(&self) -> bool {
        !self.lights.is_empty() || self.settings.headlight || self.settings.ambient != Vec3A::ZERO
    }

    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.indices.len()).sum()
    }

    /// Distance from `eye` to the farthest vertex (0 for an empty scene).
    pub(super) fn max_distance(&self, eye: Vec3A) -> f32 {
        self.meshes
            .iter()
            .flat_map(|m| m.positions.iter().map(|&p| m.to_world.transform_point3a(p)))
            .map(|p| (p - eye).length())
            .fold(0.0, f32::max)
    }
}
