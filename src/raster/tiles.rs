//! Rasterization and the raster operations, one screen tile at a time:
//! coverage by exact integer edge functions (the top-left fill rule, samples
//! at pixel centres), perspective-correct interpolation (attributes / w and
//! 1 / w are linear in screen space), the z-buffer on 1/w (nearer = larger),
//! opaque triangles with depth writes, the environment behind them,
//! transparent ones blended over, and the box filter of the n x n samples.

use glam::{Vec2, Vec3A};

use super::attributes::UV;
use super::environment::EnvLookup;
use super::pipeline::DrawState;
use super::setup::{SUBPIXEL, SetupTri, edge};
use crate::camera::Camera;

/// Tile edge in pixels.
pub(super) const TILE: u32 = 16;

/// One tile's resolved pixels.
pub(super) struct TileOut {
    pub(super) x0: u32,
    pub(super) y0: u32,
    pub(super) w: u32,
    pub(super) color: Vec<Vec3A>,
    pub(super) raw: Vec<Vec3A>,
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

impl<E: EnvLookup> DrawState<'_, E> {
    /// Draws a tile's opaque then transparent triangles and resolves its pixels.
    pub(super) fn render_tile<const A: usize>(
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
