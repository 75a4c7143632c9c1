//! Primitive assembly and triangle setup: facing from the eye-space winding
//! normal, optional back-face culling, per-face (flat) or per-vertex
//! (Gouraud) lighting, clipping in homogeneous coordinates
//! ([`super::clip`]), then the perspective divide, the viewport and
//! fixed-point snapping.

use glam::{Affine3A, Mat4, Vec3A};
use rayon::prelude::*;

use super::attributes::{AMB, DIF, GOURAUD_ATTRS, N, P, PHONG_ATTRS, SPE, T, UV, put3};
use super::clip::{ClipVertex, clip_triangle, outcode};
use super::environment::EnvLookup;
use super::geometry::RasterMesh;
use super::lighting::LitTerms;
use super::pipeline::DrawState;
use super::vertex::{VertexOut, vertex_stage};
use crate::scene::raster_inputs::ShadingMethod;

/// Sub-pixel precision of the fixed-point screen coordinates (bits).
const SUBPIXEL_BITS: u32 = 8;
pub(super) const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;

/// A screen-space triangle ready for rasterization, with `A` attributes.
pub(super) struct SetupTri<const A: usize> {
    /// Fixed-point sample-grid coordinates, wound so that `area` > 0.
    pub(super) x: [i64; 3],
    pub(super) y: [i64; 3],
    pub(super) area: i64,
    /// Inclusive sample bounding box (x0, y0, x1, y1), inside the target.
    pub(super) bbox: [i32; 4],
    pub(super) inv_w: [f32; 3],
    /// Attributes divided by w.
    pub(super) q: [[f32; A]; 3],
    /// +1 for a front face, -1 for a back face (its normals are flipped).
    pub(super) sign: f32,
    pub(super) material: u32,
    /// Flat shading: the face's lighting and its viewer-side unit normal.
    pub(super) face_terms: LitTerms,
    pub(super) face_n: Vec3A,
    /// Eye-space distance along the view axis of the original triangle's
    /// centroid (sort key of the transparent pass).
    pub(super) depth_key: f32,
}

impl<E: EnvLookup> DrawState<'_, E> {
    /// Vertex stage, primitive assembly, clipping and triangle setup for one
    /// mesh; the triangles come in chunks, in submission order.
    pub(super) fn setup_mesh<const A: usize>(
        &self,
        mesh: &RasterMesh,
        view: &Affine3A,
        proj: &Mat4,
    ) -> Vec<Vec<SetupTri<A>>> {
        let verts = vertex_stage(mesh, view, proj);
        mesh.indices
            .par_chunks(2048)
            .map(|chunk| {
                let mut out = Vec::with_capacity(chunk.len());
                for tri in chunk {
                    self.assemble(tri.map(|i| &verts[i as usize]), mesh, tri, &mut out);
                }
                out
            })
            .collect()
    }

    /// Facing, culling, flat / Gouraud lighting, clipping and setup of one triangle.
    fn assemble<const A: usize>(
        &self,
        v: [&VertexOut; 3],
        mesh: &RasterMesh,
        idx: &[u32; 3],
        out: &mut Vec<SetupTri<A>>,
    ) {
        if outcode(v[0].clip) & outcode(v[1].clip) & outcode(v[2].clip) != 0 {
            return;
        }
        let ng = (v[1].p - v[0].p).cross(v[2].p - v[0].p).normalize_or_zero();
        let centroid = (v[0].p + v[1].p + v[2].p) / 3.0;
        // front face: the winding normal looks at the eye (at the origin)
        let facing = ng.dot(-v[0].p);
        if ng == Vec3A::ZERO || facing == 0.0 || !facing.is_finite() {
            return;
        }
        if facing < 0.0 && self.settings.backface_culling {
            return;
        }
        let sign = facing.signum();
        let face_n = sign * ng;
        let face_terms = if self.settings.shading == ShadingMethod::Flat {
            self.terms(
                centroid,
                face_n,
                (-centroid).normalize_or_zero(),
                mesh.material,
            )
        } else {
            LitTerms::default()
        };
        let has_uv = mesh.uvs.len() == mesh.positions.len();
        let cv: [ClipVertex<A>; 3] = std::array::from_fn(|k| {
            let vk = v[k];
            let n = if vk.n == Vec3A::ZERO { ng } else { vk.n };
            let mut a = [0.0; A];
            put3(&mut a, P, vk.p);
            if has_uv {
                let uv = mesh.uvs[idx[k] as usize];
                a[UV] = uv.x;
                a[UV + 1] = uv.y;
            }
            if A > N {
                put3(&mut a, N, n);
            }
            if A == PHONG_ATTRS {
                a[T..T + 4].copy_from_slice(&vk.t.to_array());
            }
            if A == GOURAUD_ATTRS {
                let t = self.terms(vk.p, sign * n, (-vk.p).normalize_or_zero(), mesh.material);
                put3(&mut a, AMB, t.ambient);
                put3(&mut a, DIF, t.diffuse);
                put3(&mut a, SPE, t.specular);
            }
            ClipVertex {
                pos: vk.clip,
                attrs: a,
            }
        });
        let poly = clip_triangle(cv);
        for k in 1..poly.len().saturating_sub(1) {
            if let Some(t) = self.setup([&poly[0], &poly[k], &poly[k + 1]]) {
                out.push(SetupTri {
                    sign,
                    material: mesh.material,
                    face_terms,
                    face_n,
                    depth_key: -centroid.z,
                    ..t
                });
            }
        }
    }

    /// Perspective divide, viewport, fixed-point snapping and bounding box.
    /// `None` for triangles with no area or no sample inside the target.
    fn setup<const A: usize>(&self, v: [&ClipVertex<A>; 3]) -> Option<SetupTri<A>> {
        let (w, h) = (self.width as f32, self.height as f32);
        let mut x = [0i64; 3];
        let mut y = [0i64; 3];
        let mut inv_w = [0.0f32; 3];
        let mut q = [[0.0f32; A]; 3];
        for k in 0..3 {
            let c = v[k].pos;
            let iw = 1.0 / c.w;
            let (nx, ny) = (c.x * iw, c.y * iw);
            let sx = (nx * 0.5 + 0.5) * w;
            let sy = (0.5 - ny * 0.5) * h;
            x[k] = (sx as f64 * SUBPIXEL as f64).round() as i64;
            y[k] = (sy as f64 * SUBPIXEL as f64).round() as i64;
            inv_w[k] = iw;
            for (d, a) in q[k].iter_mut().zip(v[k].attrs.iter()) {
                *d = a * iw;
            }
        }
        let mut area = edge(x[0], y[0], x[1], y[1], x[2], y[2]);
        if area == 0 {
            return None;
        }
        if area < 0 {
            x.swap(1, 2);
            y.swap(1, 2);
            inv_w.swap(1, 2);
            q.swap(1, 2);
            area = -area;
        }
        // samples whose centre (i + 1/2) can lie inside
        let half = SUBPIXEL / 2;
        let lo = |m: i64| (m - half + SUBPIXEL - 1).div_euclid(SUBPIXEL);
        let hi = |m: i64| (m - half).div_euclid(SUBPIXEL);
        let bx0 = lo(*x.iter().min().unwrap()).max(0);
        let by0 = lo(*y.iter().min().unwrap()).max(0);
        let bx1 = hi(*x.iter().max().unwrap()).min(self.width as i64 - 1);
        let by1 = hi(*y.iter().max().unwrap()).min(self.height as i64 - 1);
        if bx0 > bx1 || by0 > by1 {
            return None;
        }
        Some(SetupTri {
            x,
            y,
            area,
            bbox: [bx0 as i32, by0 as i32, bx1 as i32, by1 as i32],
            inv_w,
            q,
            sign: 1.0,
            material: 0,
            face_terms: LitTerms::default(),
            face_n: Vec3A::ZERO,
            depth_key: 0.0,
        })
    }
}

/// Edge function of the directed edge (ax, ay) -> (bx, by) at (px, py):
/// positive on its left in a y-down frame, twice the signed triangle area.
#[inline]
pub(super) fn edge(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}
