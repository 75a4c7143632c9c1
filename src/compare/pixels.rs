//! What each pixel shows: the surface hit by a primary ray through the pixel
//! centre (object, material, point, normal), the regions the ambient is fitted
//! over, a mask of pixels away from object edges, and how open each surface
//! point is (distance-limited ambient occlusion), which picks the probe pixels.

use glam::{Vec2, Vec3A};
use rayon::prelude::*;

use crate::accel::Accel;
use crate::frame::Frame;
use crate::scene::Scene;
use crate::shape::offset_ray_origin;
use crate::warp::square_to_cosine_hemisphere;

/// The surface a pixel centre sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelHit {
    /// Object index: meshes in scene order, then spheres (`object_names`).
    pub object: u32,
    pub material: u32,
    pub p: Vec3A,
    /// Unit shading normal, turned towards the camera.
    pub n: Vec3A,
    /// Unit geometric normal, turned towards the camera.
    pub ng: Vec3A,
}

/// Names of the objects, indexed like [`PixelHit::object`].
pub(crate) fn object_names(scene: &Scene) -> Vec<String> {
    scene
        .meshes
        .iter()
        .map(|m| m.name.clone())
        .chain(scene.spheres.iter().map(|s| s.name.clone()))
        .collect()
}

/// The surface behind every pixel centre, rows top to bottom (`None`: background).
pub fn primary_hits(scene: &Scene, accel: &Accel) -> Vec<Option<PixelHit>> {
    // canonical primitive ids count triangles mesh by mesh, then spheres
    let mut first_prim = Vec::with_capacity(scene.meshes.len());
    let mut n = 0u32;
    for m in &scene.meshes {
        first_prim.push(n);
        n += m.indices.len() as u32;
    }
    let object_of = |prim: u32| -> u32 {
        if prim >= n {
            scene.meshes.len() as u32 + (prim - n)
        } else {
            (first_prim.partition_point(|&f| f <= prim) - 1) as u32
        }
    };
    let cam = &scene.camera;
    (0..cam.width * cam.height)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % cam.width, i / cam.width);
            let d = cam.direction(x as f32 + 0.5, y as f32 + 0.5);
            accel.intersect(cam.position, d, f32::INFINITY).map(|h| {
                let ng = if h.ng.dot(d) <= 0.0 { h.ng } else { -h.ng };
                let n = if h.ns.dot(ng) >= 0.0 { h.ns } else { -h.ns };
                PixelHit {
                    object: object_of(h.prim),
                    material: h.material,
                    p: h.p,
                    n,
                    ng,
                }
            })
        })
        .collect()
}

/// True for pixels whose centre and all 8 neighbours (inside the image) see
/// the same object: away from silhouettes and creases between objects, where
/// a pixel mixes surfaces.
pub fn interior_mask(hits: &[Option<PixelHit>], width: u32) -> Vec<bool> {
    let height = hits.len() as u32 / width;
    (0..hits.len())
        .map(|i| {
            let (x, y) = (i as u32 % width, i as u32 / width);
            let Some(h) = hits[i] else {
                return false;
            };
            (y.saturating_sub(1)..=(y + 1).min(height - 1)).all(|yy| {
                (x.saturating_sub(1)..=(x + 1).min(width - 1)).all(|xx| {
                    hits[(yy * width + xx) as usize].is_some_and(|o| o.object == h.object)
                })
            })
        })
        .collect()
}

/// Rays per point for [`openness`].
pub(crate) const OPENNESS_RAYS: u32 = 64;
/// Radius of [`openness`] as a fraction of the scene's bounding-box diagonal.
pub(crate) const OPENNESS_RADIUS: f32 = 0.1;

/// The scene's bounding-box diagonal (meshes and spheres).
pub(crate) fn scene_diagonal(scene: &Scene) -> f32 {
    let mut lo = Vec3A::splat(f32::INFINITY);
    let mut hi = Vec3A::splat(f32::NEG_INFINITY);
    for p in scene.meshes.iter().flat_map(|m| m.world_positions()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    for s in &scene.spheres {
        lo = lo.min(s.center - Vec3A::splat(s.radius));
        hi = hi.max(s.center + Vec3A::splat(s.radius));
    }
    if lo.x > hi.x { 0.0 } else { (hi - lo).length() }
}

/// Cosine-weighted fraction of the hemisphere over `hit` that is free of
/// geometry within `radius` (1 - ambient occlusion): 1 on an open plane, 1/2
/// at the bottom of a right-angled corner's edge, less in a crevice. Estimated
/// with a fixed Hammersley set of [`OPENNESS_RAYS`] directions, so the value
/// is deterministic.
pub(crate) fn openness(accel: &Accel, hit: &PixelHit, radius: f32) -> f32 {
    let frame = Frame::from_normal(hit.n);
    let origin = offset_ray_origin(hit.p, hit.ng);
    let free = (0..OPENNESS_RAYS)
        .filter(|&k| {
            let u = Vec2::new(
                (k as f32 + 0.5) / OPENNESS_RAYS as f32,
                (k.reverse_bits() as f64 / 4_294_967_296.0) as f32,
            );
            let d = frame.to_world(square_to_cosine_hemisphere(u));
            d.dot(hit.ng) <= 0.0 || !accel.occluded(origin, d, radius)
        })
        .count();
    free as f32 / OPENNESS_RAYS as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_mask_drops_pixels_next_to_another_object_or_the_background() {
        let h = |o| {
            Some(PixelHit {
                object: o,
                material: 0,
                p: Vec3A::ZERO,
                n: Vec3A::Z,
                ng: Vec3A::Z,
            })
        };
        // 4x3: objects 0 | 1 split between columns 1 and 2, background at (3, 2)
        let hits = vec![
            h(0),
            h(0),
            h(1),
            h(1),
            h(0),
            h(0),
            h(1),
            h(1),
            h(0),
            h(0),
            h(1),
            None,
        ];
        let m = interior_mask(&hits, 4);
        assert_eq!(
            m,
            vec![
                true, false, false, true, true, false, false, false, true, false, false, false
            ]
        );
    }
}
