//! The vertex stage: model -> world -> eye space with the model-view matrix
//! M, normals with (M^-1)^T (renormalized), tangents with M; clip = P * eye.

use glam::{Affine3A, Mat3A, Mat4, Vec3A, Vec4};
use rayon::prelude::*;

use super::geometry::RasterMesh;

/// A vertex after the vertex stage.
#[derive(Clone, Copy)]
pub(super) struct VertexOut {
    pub(super) clip: Vec4,
    pub(super) p: Vec3A,
    pub(super) n: Vec3A,
    pub(super) t: Vec4,
}

/// The matrix that carries normals under the linear map `m`: (M^-1)^T
/// (slide "Beleuchtungsrechnung oft im Eye Space"). Normals must be
/// renormalized afterwards.
pub fn normal_matrix(m: &Affine3A) -> Mat3A {
    m.matrix3.inverse().transpose()
}

/// The vertices of `mesh` in eye and clip space, under the view `view` and
/// projection `proj`.
pub(super) fn vertex_stage(mesh: &RasterMesh, view: &Affine3A, proj: &Mat4) -> Vec<VertexOut> {
    let mv = *view * mesh.to_world;
    let nm = normal_matrix(&mv);
    let has_n = mesh.normals.len() == mesh.positions.len();
    let has_t = mesh.tangents.len() == mesh.positions.len();
    (0..mesh.positions.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let p = mv.transform_point3a(mesh.positions[i]);
            let n = if has_n {
                (nm * mesh.normals[i]).normalize_or_zero()
            } else {
                Vec3A::ZERO
            };
            let t = if has_t {
                let t = mesh.tangents[i];
                (mv.matrix3 * Vec3A::from(t.truncate()))
                    .normalize_or_zero()
                    .extend(t.w)
            } else {
                Vec4::ZERO
            };
            VertexOut {
                clip: *proj * p.extend(1.0),
                p,
                n,
                t,
            }
        })
        .collect()
}
