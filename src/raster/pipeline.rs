//! The rasterization pipeline (slide "Rendering Pipeline"):
//!
//! 1. vertex stage: model -> world -> eye space with the model-view matrix M,
//!    normals with (M^-1)^T (renormalized), tangents with M; clip = P * eye;
//! 2. primitive assembly: facing from the eye-space winding normal, optional
//!    back-face culling, per-face (flat) or per-vertex (Gouraud) lighting;
//! 3. clipping in homogeneous coordinates ([`super::clip`]), perspective
//!    divide, viewport;
//! 4. rasterization with exact integer edge functions (8 sub-pixel bits, the
//!    top-left fill rule, samples at pixel centres), perspective-correct
//!    attribute interpolation (attributes / w and 1 / w are linear in screen
//!    space), z-buffer on 1/w (nearer = larger), n x n supersampling;
//! 5. fragment stage: per-pixel lighting (Phong shading), textures, normal
//!    maps, environment mapping, then the output stage (clamp or scale);
//! 6. raster operations: opaque triangles in submission order with depth
//!    writes, then transparent ones sorted back to front, alpha-blended
//!    without depth writes.
//!
//! Work is split into screen tiles rendered in parallel; each tile draws its
//! triangles in a fixed order, so the image does not depend on the thread count.

use glam::{Affine3A, Mat3A, Mat4, Vec2, Vec3A, Vec4};
use rayon::prelude::*;

use super::clip::{ClipVertex, clip_triangle, outcode};
use super::geometry::RasterMesh;
use super::lighting::RasterLight;
use super::lighting::{LitTerms, SpecularTerm, light_terms_with, output_color};
use super::material::RasterMaterial;
use crate::camera::Camera;
use crate::image_io::Plane;
use crate::light::punctual::{PunctualKind, PunctualLight};
use crate::scene::Scene;
use crate::scene::raster_inputs::{RasterSettings, ShadingMethod};

/// The surroundings seen by environment mapping: radiance arriving from the
/// world-space unit direction `dir`.
pub trait EnvLookup: Sync {
    fn radiance(&self, dir: Vec3A) -> Vec3A;
}

impl<F: Fn(Vec3A) -> Vec3A + Sync> EnvLookup for F {
    #[inline]
    fn radiance(&self, dir: Vec3A) -> Vec3A {
        self(dir)
    }
}

/// The scene's `[environment]`: the path tracer's lookup (same conventions,
/// rotation and scale).
impl EnvLookup for crate::light::environment::Environment {
    #[inline]
    fn radiance(&self, dir: Vec3A) -> Vec3A {
        self.lookup(dir)
    }
}

/// A black environment (no environment map).
pub fn no_environment(_dir: Vec3A) -> Vec3A {
    Vec3A::ZERO
}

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
                .lights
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
    fn max_distance(&self, eye: Vec3A) -> f32 {
        self.meshes
            .iter()
            .flat_map(|m| m.positions.iter().map(|&p| m.to_world.transform_point3a(p)))
            .map(|p| (p - eye).length())
            .fold(0.0, f32::max)
    }
}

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

/// The matrix that carries normals under the linear map `m`: (M^-1)^T
/// (slide "Beleuchtungsrechnung oft im Eye Space"). Normals must be
/// renormalized afterwards.
pub fn normal_matrix(m: &Affine3A) -> Mat3A {
    m.matrix3.inverse().transpose()
}

// Attribute layout of a vertex, interpolated perspective-correctly. Each
// shading method carries only what it reads: flat P, UV (5 floats); Phong
// P, UV, N, T (12); Gouraud P, UV, N and its LitTerms (17).
const P: usize = 0; // eye-space position
const UV: usize = 3;
const N: usize = 5; // eye-space normal (not flipped to the viewer)
const T: usize = 8; // Phong: eye-space tangent xyz, handedness w
const AMB: usize = 8; // Gouraud: LitTerms
const DIF: usize = 11;
const SPE: usize = 14;
const FLAT_ATTRS: usize = 5;
const PHONG_ATTRS: usize = 12;
const GOURAUD_ATTRS: usize = 17;

#[inline]
fn get3<const A: usize>(a: &[f32; A], at: usize) -> Vec3A {
    Vec3A::new(a[at], a[at + 1], a[at + 2])
}

#[inline]
fn put3<const A: usize>(a: &mut [f32; A], at: usize, v: Vec3A) {
    a[at..at + 3].copy_from_slice(&v.to_array());
}

/// Sub-pixel precision of the fixed-point screen coordinates (bits).
const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
/// Tile edge in pixels.
const TILE: u32 = 16;

/// A vertex after the vertex stage.
#[derive(Clone, Copy)]
struct VertexOut {
    clip: Vec4,
    p: Vec3A,
    n: Vec3A,
    t: Vec4,
}

/// A screen-space triangle ready for rasterization, with `A` attributes.
struct SetupTri<const A: usize> {
    /// Fixed-point sample-grid coordinates, wound so that `area` > 0.
    x: [i64; 3],
    y: [i64; 3],
    area: i64,
    /// Inclusive sample bounding box (x0, y0, x1, y1), inside the target.
    bbox: [i32; 4],
    inv_w: [f32; 3],
    /// Attributes divided by w.
    q: [[f32; A]; 3],
    /// +1 for a front face, -1 for a back face (its normals are flipped).
    sign: f32,
    material: u32,
    /// Flat shading: the face's lighting and its viewer-side unit normal.
    face_terms: LitTerms,
    face_n: Vec3A,
    /// Eye-space distance along the view axis of the original triangle's
    /// centroid (sort key of the transparent pass).
    depth_key: f32,
}

/// Per-frame state shared by every stage.
struct Frame<'a, E> {
    materials: &'a [RasterMaterial],
    /// Each material's specular term under the settings.
    specular: Vec<Option<SpecularTerm>>,
    lights: Vec<RasterLight>,
    settings: RasterSettings,
    eye_to_world: Affine3A,
    env: &'a E,
    width: u32,
    height: u32,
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
    let frame = Frame {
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
        ShadingMethod::Flat => frame.draw::<FLAT_ATTRS>(scene, camera, &view, &proj),
        ShadingMethod::Phong => frame.draw::<PHONG_ATTRS>(scene, camera, &view, &proj),
        ShadingMethod::Gouraud => frame.draw::<GOURAUD_ATTRS>(scene, camera, &view, &proj),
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

impl<E: EnvLookup> Frame<'_, E> {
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

/// One tile's resolved pixels.
struct TileOut {
    x0: u32,
    y0: u32,
    w: u32,
    color: Vec<Vec3A>,
    raw: Vec<Vec3A>,
}

/// The sample buffers of one tile.
struct TileBuffers {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    color: Vec<Vec3A>,
    raw: Vec<Vec3A>,
    depth: Vec<f32>,
}

impl<E: EnvLookup> Frame<'_, E> {
    /// The light-side sums at eye-space point `p` for material `material`.
    #[inline]
    fn terms(&self, p: Vec3A, n: Vec3A, v: Vec3A, material: u32) -> LitTerms {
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
    fn output(&self, c: Vec3A) -> Vec3A {
        if self.settings.radiometric {
            c
        } else {
            output_color(c, self.settings.output)
        }
    }

    /// Vertex stage, primitive assembly, clipping and triangle setup for one
    /// mesh; the triangles come in chunks, in submission order.
    fn setup_mesh<const A: usize>(
        &self,
        mesh: &RasterMesh,
        view: &Affine3A,
        proj: &Mat4,
    ) -> Vec<Vec<SetupTri<A>>> {
        let mv = *view * mesh.to_world;
        let nm = normal_matrix(&mv);
        let has_n = mesh.normals.len() == mesh.positions.len();
        let has_t = mesh.tangents.len() == mesh.positions.len();
        let verts: Vec<VertexOut> = (0..mesh.positions.len())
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
            .collect();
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

    /// Draws a tile's opaque then transparent triangles and resolves its pixels.
    fn render_tile<const A: usize>(
        &self,
        tx: u32,
        ty: u32,
        camera: &Camera,
        opaque: &[&SetupTri<A>],
        transparent: &[&SetupTri<A>],
    ) -> TileOut {
        let ss = self.settings.supersampling.max(1);
        let px0 = tx * TILE;
        let py0 = ty * TILE;
        let pw = TILE.min(camera.width - px0);
        let ph = TILE.min(camera.height - py0);
        let (w, h) = ((pw * ss) as i32, (ph * ss) as i32);
        let n = (w * h) as usize;
        let mut buf = TileBuffers {
            x0: (px0 * ss) as i32,
            y0: (py0 * ss) as i32,
            w,
            h,
            color: vec![Vec3A::ZERO; n],
            raw: vec![Vec3A::ZERO; n],
            depth: vec![0.0; n],
        };
        for t in opaque {
            self.raster(t, &mut buf, false);
        }
        // the environment shows where no opaque surface does (also behind
        // transparent ones), as the path tracer's escaped camera rays see it
        for (k, d) in buf.depth.iter().enumerate() {
            if *d == 0.0 {
                let (sx, sy) = (buf.x0 + k as i32 % w, buf.y0 + k as i32 / w);
                let dir =
                    camera.direction((sx as f32 + 0.5) / ss as f32, (sy as f32 + 0.5) / ss as f32);
                let c = self.env.radiance(dir);
                buf.raw[k] = c;
                buf.color[k] = self.output(c);
            }
        }
        for t in transparent {
            self.raster(t, &mut buf, true);
        }
        // resolve: box filter over each pixel's ss x ss samples
        let inv = 1.0 / (ss * ss) as f32;
        let mut color = Vec::with_capacity((pw * ph) as usize);
        let mut raw = Vec::with_capacity((pw * ph) as usize);
        for py in 0..ph as i32 {
            for px in 0..pw as i32 {
                let (mut c, mut r) = (Vec3A::ZERO, Vec3A::ZERO);
                for sy in 0..ss as i32 {
                    for sx in 0..ss as i32 {
                        let k = ((py * ss as i32 + sy) * w + px * ss as i32 + sx) as usize;
                        c += buf.color[k];
                        r += buf.raw[k];
                    }
                }
                color.push(c * inv);
                raw.push(r * inv);
            }
        }
        TileOut {
            x0: px0,
            y0: py0,
            w: pw,
            color,
            raw,
        }
    }

    /// Rasterizes one triangle into a tile: coverage, depth test, fragment
    /// shading, and a depth write (opaque) or src-over blend (transparent).
    fn raster<const A: usize>(&self, t: &SetupTri<A>, buf: &mut TileBuffers, blend: bool) {
        let x0 = t.bbox[0].max(buf.x0);
        let x1 = t.bbox[2].min(buf.x0 + buf.w - 1);
        let y0 = t.bbox[1].max(buf.y0);
        let y1 = t.bbox[3].min(buf.y0 + buf.h - 1);
        if x0 > x1 || y0 > y1 {
            return;
        }
        // edge k is opposite vertex k: (1,2), (2,0), (0,1)
        let e = [(1, 2), (2, 0), (0, 1)];
        let inv_area = 1.0 / t.area as f32;
        let mut bias = [0i64; 3];
        let mut gx = [0.0f32; 3]; // d(barycentric)/d(sample x)
        let mut gy = [0.0f32; 3];
        let mut step_x = [0i64; 3];
        for (k, &(a, b)) in e.iter().enumerate() {
            let (dx, dy) = (t.x[b] - t.x[a], t.y[b] - t.y[a]);
            let top_left = dy < 0 || (dy == 0 && dx > 0);
            bias[k] = if top_left { 0 } else { 1 };
            step_x[k] = -dy * SUBPIXEL;
            gx[k] = (-dy * SUBPIXEL) as f32 * inv_area;
            gy[k] = (dx * SUBPIXEL) as f32 * inv_area;
        }
        let material = &self.materials[t.material as usize];
        let needs_derivs = material.color_map.is_some() || material.normal_map.is_some();
        let half = SUBPIXEL / 2;
        for sy in y0..=y1 {
            let py = sy as i64 * SUBPIXEL + half;
            let px = x0 as i64 * SUBPIXEL + half;
            let mut ev = [0i64; 3];
            for (k, &(a, b)) in e.iter().enumerate() {
                ev[k] = edge(t.x[a], t.y[a], t.x[b], t.y[b], px, py);
            }
            for sx in x0..=x1 {
                let inside = (0..3).all(|k| ev[k] >= bias[k]);
                if inside {
                    let b = ev.map(|e| e as f32 * inv_area);
                    let k = ((sy - buf.y0) * buf.w + (sx - buf.x0)) as usize;
                    let iw = b[0] * t.inv_w[0] + b[1] * t.inv_w[1] + b[2] * t.inv_w[2];
                    if iw > buf.depth[k] {
                        let mut a = [0.0f32; A];
                        let rw = 1.0 / iw;
                        for (j, out) in a.iter_mut().enumerate() {
                            *out = (b[0] * t.q[0][j] + b[1] * t.q[1][j] + b[2] * t.q[2][j]) * rw;
                        }
                        let duv = if needs_derivs {
                            uv_derivatives(t, &a, iw, &gx, &gy)
                        } else {
                            (Vec2::ZERO, Vec2::ZERO)
                        };
                        let (c, alpha) = self.shade(t, material, &a, duv);
                        let post = self.output(c);
                        if blend {
                            if alpha > 0.0 {
                                buf.color[k] = buf.color[k].lerp(post, alpha);
                                buf.raw[k] = buf.raw[k].lerp(c, alpha);
                            }
                        } else {
                            buf.color[k] = post;
                            buf.raw[k] = c;
                            buf.depth[k] = iw;
                        }
                    }
                }
                for k in 0..3 {
                    ev[k] += step_x[k];
                }
            }
        }
    }

    /// The fragment stage: I_ges at one sample, and the fragment's alpha.
    #[inline]
    fn shade<const A: usize>(
        &self,
        t: &SetupTri<A>,
        m: &RasterMaterial,
        a: &[f32; A],
        (duv_dx, duv_dy): (Vec2, Vec2),
    ) -> (Vec3A, f32) {
        let s = &self.settings;
        let uv = Vec2::new(a[UV], a[UV + 1]);
        let (kd, alpha) = match &m.color_map {
            Some(tex) => {
                let c = tex.trilinear(uv, duv_dx, duv_dy);
                (m.kd * Vec3A::from(c.truncate()), c.w)
            }
            None => (m.kd, 1.0),
        };
        let k_amb = m.k_amb.unwrap_or(kd);
        let p = get3(a, P);
        let v = (-p).normalize_or_zero();
        let (terms, n) = match s.shading {
            ShadingMethod::Flat => (t.face_terms, t.face_n),
            ShadingMethod::Gouraud => {
                let terms = LitTerms {
                    ambient: get3(a, AMB),
                    diffuse: get3(a, DIF),
                    specular: get3(a, SPE),
                };
                (terms, t.sign * get3(a, N).normalize_or_zero())
            }
            ShadingMethod::Phong => {
                let mut n = get3(a, N).normalize_or_zero();
                if let Some(map) = &m.normal_map {
                    n = perturb(
                        n,
                        Vec4::from_slice(&a[T..T + 4]),
                        map.trilinear(uv, duv_dx, duv_dy),
                    );
                }
                let n = t.sign * n;
                (self.terms(p, n, v, t.material), n)
            }
        };
        let mut c = terms.combine(kd, m.ks, k_amb, m.m_em);
        if m.k_refl != Vec3A::ZERO {
            // mirror direction of the view vector about n, looked up in world space
            let r = 2.0 * n.dot(v) * n - v;
            let dir = self.eye_to_world.transform_vector3a(r).normalize_or_zero();
            c += m.k_refl * self.env.radiance(dir);
        }
        (c, alpha)
    }
}

/// Normal mapping: the tangent-space normal `tex` (xyz) carried to eye space
/// by the TBN frame built from the interpolated normal and tangent (T made
/// perpendicular to N, B = w (N x T)); the lecture's M = [T B N]^T maps the
/// other way, so lighting in eye space with this normal equals lighting in
/// tangent space.
#[inline]
fn perturb(n: Vec3A, tangent: Vec4, tex: Vec4) -> Vec3A {
    let t = Vec3A::from(tangent.truncate());
    let t = (t - n * n.dot(t)).normalize_or_zero();
    if t == Vec3A::ZERO {
        return n;
    }
    let b = if tangent.w < 0.0 {
        -n.cross(t)
    } else {
        n.cross(t)
    };
    (t * tex.x + b * tex.y + n * tex.z).normalize_or(n)
}

/// Screen-space derivatives of the perspective-correct uv, per sample step:
/// uv = N / D with N = sum b_i uv_i / w_i and D = sum b_i / w_i, so
/// d(uv)/dx = (dN/dx - uv dD/dx) / D.
#[inline]
fn uv_derivatives<const A: usize>(
    t: &SetupTri<A>,
    a: &[f32; A],
    iw: f32,
    gx: &[f32; 3],
    gy: &[f32; 3],
) -> (Vec2, Vec2) {
    let uv = Vec2::new(a[UV], a[UV + 1]);
    let d = |g: &[f32; 3]| {
        let dd = g[0] * t.inv_w[0] + g[1] * t.inv_w[1] + g[2] * t.inv_w[2];
        let dn = Vec2::new(
            g[0] * t.q[0][UV] + g[1] * t.q[1][UV] + g[2] * t.q[2][UV],
            g[0] * t.q[0][UV + 1] + g[1] * t.q[1][UV + 1] + g[2] * t.q[2][UV + 1],
        );
        (dn - uv * dd) / iw
    };
    (d(gx), d(gy))
}

/// Edge function of the directed edge (ax, ay) -> (bx, by) at (px, py):
/// positive on its left in a y-down frame, twice the signed triangle area.
#[inline]
fn edge(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}
