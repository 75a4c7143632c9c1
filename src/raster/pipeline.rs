//! The rasterization pipeline (slide "Rendering Pipeline"), one file per
//! stage:
//!
//! 1. vertex stage (`vertex.rs`): model -> world -> eye space with the
//!    model-view matrix M, normals with (M^-1)^T (renormalized), tangents
//!    with M; clip = P * eye;
//! 2. primitive assembly (`setup.rs`): facing from the eye-space winding
//!    normal, optional back-face culling, per-face (flat) or per-vertex
//!    (Gouraud) lighting;
//! 3. clipping in homogeneous coordinates ([`super::clip`]), perspective
//!    divide, viewport (`setup.rs`);
//! 4. rasterization (`tiles.rs`) with exact integer edge functions (8
//!    sub-pixel bits, the top-left fill rule, samples at pixel centres),
//!    perspective-correct attribute interpolation (attributes / w and 1 / w
//!    are linear in screen space; their layout in `attributes.rs`), z-buffer
//!    on 1/w (nearer = larger), n x n supersampling;
//! 5. fragment stage (`fragment.rs`): per-pixel lighting (Phong shading),
//!    textures, normal maps, environment mapping, then the output stage
//!    (clamp or scale);
//! 6. raster operations (`tiles.rs`): opaque triangles in submission order
//!    with depth writes, then transparent ones sorted back to front,
//!    alpha-blended without depth writes.
//!
//! This file holds the frame: [`rasterize`], the state every stage reads
//! (`DrawState`), and the binning of triangles into screen tiles, which are
//! rendered in parallel; each tile draws its triangles in a fixed order, so
//! the image does not depend on the thread count.

use glam::{Affine3A, Mat4, Vec3A};
use rayon::prelude::*;

use super::attributes::{FLAT_ATTRS, GOURAUD_ATTRS, PHONG_ATTRS};
use super::environment::EnvLookup;
use super::lighting::{LitTerms, RasterLight, SpecularTerm, light_terms_with, output_color};
use super::material::RasterMaterial;
use super::scene::RasterScene;
use super::setup::SetupTri;
use super::tiles::{TILE, TileOut};
use crate::camera::Camera;
use crate::image_io::Plane;
use crate::light::punctual::{PunctualKind, PunctualLight};
use crate::scene::raster_inputs::{RasterSettings, ShadingMethod};

/// Per-frame options.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DrawOptions {
    /// Near and far clipping distances along the view axis; `None` picks
    /// far = 1.01 x the distance to the farthest vertex and near = far / 10^5
    /// (depth is tested on 1/w, so the ratio costs no depth precision).
    pub near: Option<f32>,
    pub far: Option<f32>,
}

/// A rendered frame: linear RGB, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterImage {
    pub width: u32,
    pub height: u32,
    /// The image: the output stage (clamp or scale) applied per sample, then
    /// the samples of each pixel averaged.
    pub color: Plane,
    /// I_ges before the output stage, averaged the same way (may exceed 1).
    pub raw: Plane,
    /// Triangles submitted and triangles that reached the rasterizer (after
    /// culling and clipping; a clipped triangle may count more than once).
    pub triangles: usize,
    pub rasterized: usize,
}

impl RasterImage {
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> Vec3A {
        Vec3A::from_array(self.color[(y * self.width + x) as usize])
    }

    #[inline]
    pub fn raw_pixel(&self, x: u32, y: u32) -> Vec3A {
        Vec3A::from_array(self.raw[(y * self.width + x) as usize])
    }
}

/// Per-frame state shared by every stage.
pub(super) struct DrawState<'a, E> {
    pub(super) materials: &'a [RasterMaterial],
    /// Each material's specular term under the settings.
    pub(super) specular: Vec<Option<SpecularTerm>>,
    pub(super) lights: Vec<RasterLight>,
    pub(super) settings: RasterSettings,
    pub(super) eye_to_world: Affine3A,
    pub(super) env: &'a E,
    pub(super) width: u32,
    pub(super) height: u32,
}

/// Renders one frame of `scene` as seen by `camera` (its resolution and field
/// of view), with `env` for environment-mapped materials.
pub fn rasterize<E: EnvLookup>(
    scene: &RasterScene,
    camera: &Camera,
    env: &E,
    opts: &DrawOptions,
) -> RasterImage {
    let s = scene.settings;
    let ss = s.supersampling.max(1);
    let (width, height) = (camera.width * ss, camera.height * ss);
    let view = Affine3A::from_mat4(camera.view_matrix());
    let far = opts
        .far
        .unwrap_or_else(|| (scene.max_distance(camera.position) * 1.01).max(1e-3));
    let near = opts.near.unwrap_or(far * 1e-5);
    let proj = glam::camera::rh::proj::opengl::perspective(
        camera.fov_y_radians(),
        camera.width as f32 / camera.height as f32,
        near,
        far,
    );
    let mut lights: Vec<RasterLight> = scene.lights.iter().map(|l| l.transformed(&view)).collect();
    if s.headlight {
        lights.push(RasterLight {
            light: PunctualLight {
                kind: PunctualKind::Point {
                    position: Vec3A::ZERO,
                    attenuation: [1.0, 0.0, 0.0],
                },
                intensity: Vec3A::ONE,
            },
            ambient: Vec3A::ZERO,
        });
    }
    let state = DrawState {
        materials: &scene.materials,
        specular: scene
            .materials
            .iter()
            .map(|m| SpecularTerm::for_material(m, &s))
            .collect(),
        lights,
        settings: s,
        eye_to_world: view.inverse(),
        env,
        width,
        height,
    };

    let tiles = match s.shading {
        ShadingMethod::Flat => state.draw::<FLAT_ATTRS>(scene, camera, &view, &proj),
        ShadingMethod::Phong => state.draw::<PHONG_ATTRS>(scene, camera, &view, &proj),
        ShadingMethod::Gouraud => state.draw::<GOURAUD_ATTRS>(scene, camera, &view, &proj),
    };
    let n = (camera.width * camera.height) as usize;
    let mut img = RasterImage {
        width: camera.width,
        height: camera.height,
        color: vec![[0.0; 3]; n],
        raw: vec![[0.0; 3]; n],
        triangles: scene.triangle_count(),
        rasterized: tiles.rasterized,
    };
    for t in tiles.tiles {
        for (k, (c, r)) in t.color.iter().zip(&t.raw).enumerate() {
            let (x, y) = (t.x0 + k as u32 % t.w, t.y0 + k as u32 / t.w);
            let i = (y * camera.width + x) as usize;
            img.color[i] = c.to_array();
            img.raw[i] = r.to_array();
        }
    }
    img
}

/// The rendered tiles of a frame and the number of triangles rasterized.
struct Tiles {
    tiles: Vec<TileOut>,
    rasterized: usize,
}

impl<E: EnvLookup> DrawState<'_, E> {
    /// Setup, binning and the two passes over the tiles, with `A` attributes.
    fn draw<const A: usize>(
        &self,
        scene: &RasterScene,
        camera: &Camera,
        view: &Affine3A,
        proj: &Mat4,
    ) -> Tiles {
        let ss = self.settings.supersampling.max(1);
        // setup output stays in its per-chunk vectors; the passes refer to it
        let mut chunks: Vec<(bool, Vec<SetupTri<A>>)> = Vec::new();
        for mesh in &scene.meshes {
            let transparent = scene.materials[mesh.material as usize].is_transparent();
            chunks.extend(
                self.setup_mesh(mesh, view, proj)
                    .into_iter()
                    .map(|c| (transparent, c)),
            );
        }
        let opaque: Vec<&SetupTri<A>> = chunks.iter().filter(|c| !c.0).flat_map(|c| &c.1).collect();
        let mut transparent: Vec<&SetupTri<A>> =
            chunks.iter().filter(|c| c.0).flat_map(|c| &c.1).collect();
        // back to front; the sort is stable, so ties keep submission order
        transparent.sort_by(|a, b| b.depth_key.total_cmp(&a.depth_key));

        let tiles_x = camera.width.div_ceil(TILE);
        let tiles_y = camera.height.div_ceil(TILE);
        let tile_samples = (TILE * ss) as i32;
        let mut bins: Vec<(Vec<&SetupTri<A>>, Vec<&SetupTri<A>>)> =
            (0..tiles_x * tiles_y).map(|_| Default::default()).collect();
        for (pass, tris) in [(0, &opaque), (1, &transparent)] {
            for &t in tris.iter() {
                let [x0, y0, x1, y1] = t.bbox;
                for ty in (y0 / tile_samples)..=(y1 / tile_samples) {
                    for tx in (x0 / tile_samples)..=(x1 / tile_samples) {
                        let bin = &mut bins[(ty as u32 * tiles_x + tx as u32) as usize];
                        let target = if pass == 0 { &mut bin.0 } else { &mut bin.1 };
                        target.push(t);
                    }
                }
            }
        }

        let tiles: Vec<TileOut> = bins
            .par_iter()
            .enumerate()
            .map(|(k, (o, t))| {
                let (tx, ty) = (k as u32 % tiles_x, k as u32 / tiles_x);
                self.render_tile(tx, ty, camera, o, t)
            })
            .collect();
        Tiles {
            tiles,
            rasterized: opaque.len() + transparent.len(),
        }
    }
}

impl<E: EnvLookup> DrawState<'_, E> {
    /// The light-side sums at eye-space point `p` for material `material`.
    #[inline]
    pub(super) fn terms(&self, p: Vec3A, n: Vec3A, v: Vec3A, material: u32) -> LitTerms {
        let s = &self.settings;
        light_terms_with(
            p,
            n,
            v,
            &self.lights,
            s.ambient,
            self.specular[material as usize],
            s.radiometric,
        )
    }

    /// The output stage; the radiometric mode keeps radiance as it is.
    #[inline]
    pub(super) fn output(&self, c: Vec3A) -> Vec3A {
        if self.settings.radiometric {
            c
        } else {
            output_color(c, self.settings.output)
        }
    }
}
