//! Triangle meshes as the rasterizer draws them: object-space vertices with an
//! object-to-world transform, tangents for normal mapping, and the
//! tessellation of the scene's analytic spheres.

use std::f32::consts::PI;

use glam::{Affine3A, Vec2, Vec3, Vec3A, Vec4};

use crate::scene::Mesh;

/// A mesh in object space.
#[derive(Debug, Clone)]
pub struct RasterMesh {
    pub positions: Vec<Vec3A>,
    /// Unit vertex normals; empty: each triangle uses its face normal (as the
    /// path tracer does for meshes without normals).
    pub normals: Vec<Vec3A>,
    /// Texture coordinates; empty if the mesh has none.
    pub uvs: Vec<Vec2>,
    /// Per-vertex tangents (xyz, unit, perpendicular to the normal) with the
    /// bitangent's handedness in w: B = w (N x T). Empty without uvs.
    pub(crate) tangents: Vec<Vec4>,
    pub indices: Vec<[u32; 3]>,
    pub material: u32,
    pub to_world: Affine3A,
}

impl RasterMesh {
    /// A mesh from object-space data; computes tangents when uvs are given.
    pub fn new(
        positions: Vec<Vec3A>,
        normals: Vec<Vec3A>,
        uvs: Vec<Vec2>,
        indices: Vec<[u32; 3]>,
        material: u32,
        to_world: Affine3A,
    ) -> Self {
        let tangents = if uvs.len() == positions.len() {
            tangents_from_uvs(&positions, &normals, &uvs, &indices)
        } else {
            Vec::new()
        };
        Self {
            positions,
            normals,
            uvs,
            tangents,
            indices,
            material,
            to_world,
        }
    }

    /// The rasterizer's copy of a scene mesh.
    pub(crate) fn from_scene_mesh(m: &Mesh) -> Self {
        let v = |p: &Vec<Vec3>| p.iter().map(|&x| Vec3A::from(x)).collect();
        Self::new(
            v(&m.positions),
            v(&m.normals),
            m.uvs.clone(),
            m.indices.clone(),
            m.material,
            m.to_world,
        )
    }

    /// A UV sphere of `segments` longitudes and `segments / 2` latitudes
    /// (at least 2), centre `center`, radius `radius`. u = phi / 2 pi runs
    /// around +Y, v = 1 at the north pole (+Y); the winding faces outwards.
    pub fn sphere(center: Vec3A, radius: f32, segments: u32, material: u32) -> Self {
        let n_lon = segments.max(3) as usize;
        let n_lat = (segments as usize / 2).max(2);
        let mut positions = Vec::with_capacity((n_lat + 1) * (n_lon + 1));
        let mut uvs = Vec::with_capacity(positions.capacity());
        for i in 0..=n_lat {
            let theta = PI * i as f32 / n_lat as f32;
            for j in 0..=n_lon {
                // pole vertices sit at the middle of their column's u range
                let ju = if i == 0 || i == n_lat {
                    j as f32 + 0.5
                } else {
                    j as f32
                };
                let phi = 2.0 * PI * ju / n_lon as f32;
                let (st, ct) = theta.sin_cos();
                positions.push(Vec3A::new(st * phi.sin(), ct, st * phi.cos()));
                uvs.push(Vec2::new(ju / n_lon as f32, 1.0 - i as f32 / n_lat as f32));
            }
        }
        let at = |i: usize, j: usize| (i * (n_lon + 1) + j) as u32;
        let mut indices = Vec::with_capacity(2 * n_lat * n_lon);
        for i in 0..n_lat {
            for j in 0..n_lon {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
                // (theta, phi) -> (theta+, phi) -> (theta, phi+) winds outwards
                if i != 0 {
                    indices.push([a, b, c]);
                }
                if i != n_lat - 1 {
                    indices.push([c, b, d]);
                }
            }
        }
        let normals = positions.clone();
        Self::new(
            positions,
            normals,
            uvs,
            indices,
            material,
            Affine3A::from_scale_rotation_translation(
                Vec3::splat(radius),
                glam::Quat::IDENTITY,
                center.into(),
            ),
        )
    }
}

/// Per-vertex tangent frames from texture coordinates (Lengyel, "Computing
/// Tangent Space Basis Vectors for an Arbitrary Mesh", 2001): per triangle,
/// T = (e1 dv2 - e2 dv1) / det and B = (e2 du1 - e1 du2) / det, summed per
/// vertex, T made perpendicular to N (Gram-Schmidt), handedness in w.
pub(crate) fn tangents_from_uvs(
    positions: &[Vec3A],
    normals: &[Vec3A],
    uvs: &[Vec2],
    indices: &[[u32; 3]],
) -> Vec<Vec4> {
    let n = positions.len();
    let mut t_sum = vec![Vec3A::ZERO; n];
    let mut b_sum = vec![Vec3A::ZERO; n];
    let mut n_sum = vec![Vec3A::ZERO; n];
    for &[a, b, c] in indices {
        let (a, b, c) = (a as usize, b as usize, c as usize);
        let (e1, e2) = (positions[b] - positions[a], positions[c] - positions[a]);
        let (d1, d2) = (uvs[b] - uvs[a], uvs[c] - uvs[a]);
        let det = d1.x * d2.y - d2.x * d1.y;
        let face_n = e1.cross(e2);
        for v in [a, b, c] {
            n_sum[v] += face_n;
        }
        if det.abs() < 1e-20 || !det.is_finite() {
            continue;
        }
        let t = (e1 * d2.y - e2 * d1.y) / det;
        let bt = (e2 * d1.x - e1 * d2.x) / det;
        for v in [a, b, c] {
            t_sum[v] += t;
            b_sum[v] += bt;
        }
    }
    (0..n)
        .map(|v| {
            let nv = if normals.len() == n {
                normals[v]
            } else {
                n_sum[v].normalize_or_zero()
            };
            let t = (t_sum[v] - nv * nv.dot(t_sum[v])).normalize_or_zero();
            let w = if nv.cross(t).dot(b_sum[v]) < 0.0 {
                -1.0
            } else {
                1.0
            };
            t.extend(w)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_winding_faces_outwards_and_normals_are_radial() {
        let s = RasterMesh::sphere(Vec3A::ZERO, 1.0, 12, 0);
        assert_eq!(s.indices.len(), 2 * 6 * 12 - 2 * 12);
        for &[a, b, c] in &s.indices {
            let (pa, pb, pc) = (
                s.positions[a as usize],
                s.positions[b as usize],
                s.positions[c as usize],
            );
            let ng = (pb - pa).cross(pc - pa);
            assert!(ng.length() > 0.0);
            assert!(ng.dot(pa + pb + pc) > 0.0, "inward triangle");
        }
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert!((p.length() - 1.0).abs() < 1e-6 && (*p - *n).length() < 1e-6);
        }
    }

    #[test]
    fn tangents_follow_u_on_a_quad() {
        // quad in the xy plane with u along +x, v along +y
        let p = vec![Vec3A::ZERO, Vec3A::X, Vec3A::new(1.0, 1.0, 0.0), Vec3A::Y];
        let uv = vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
        let idx = [[0, 1, 2], [0, 2, 3]];
        let t = tangents_from_uvs(&p, &[Vec3A::Z; 4], &uv, &idx);
        for t in t {
            assert!((t - Vec4::new(1.0, 0.0, 0.0, 1.0)).length() < 1e-6);
        }
        // mirrored u: the handedness flips
        let uv = vec![Vec2::X, Vec2::ZERO, Vec2::Y, Vec2::ONE];
        let t = tangents_from_uvs(&p, &[Vec3A::Z; 4], &uv, &idx);
        assert!((t[0] - Vec4::new(-1.0, 0.0, 0.0, -1.0)).length() < 1e-6);
    }
}
