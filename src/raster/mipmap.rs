//! Mipmapped textures for the rasterizer: RGBA float texels with a pyramid,
//! bilinear and trilinear filtering (Williams 1983, "Pyramidal parametrics"),
//! repeat wrapping.
//!
//! Conventions (the lecture's slide "MipMap Mapping" and OBJ): (u, v) = (0, 0)
//! is the bottom-left corner of the image, (1, 1) the top-right; texel (i, j)
//! (column i, row j from the top) covers u in [i/W, (i+1)/W) and
//! v in [1 - (j+1)/H, 1 - j/H). Colour maps are stored linear (decoded from
//! sRGB) with premultiplied alpha, so filtering does not bleed the colour of
//! transparent texels; lookups return straight (unpremultiplied) colour.

use anyhow::{Result, ensure};
use glam::{Vec2, Vec3A, Vec4};

use crate::normal_map::{NormalMap, decode_tangent_normal};

/// One mipmap level, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
struct Level {
    width: usize,
    height: usize,
    texels: Vec<Vec4>,
}

impl Level {
    #[inline]
    fn texel(&self, i: isize, j: isize) -> Vec4 {
        let x = i.rem_euclid(self.width as isize) as usize;
        let y = j.rem_euclid(self.height as isize) as usize;
        self.texels[y * self.width + x]
    }

    /// Bilinear lookup between texel centres, repeat wrapping.
    #[inline]
    fn bilinear(&self, uv: Vec2) -> Vec4 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (i, j) = (x0 as isize, y0 as isize);
        let top = self.texel(i, j).lerp(self.texel(i + 1, j), fx);
        let bottom = self.texel(i, j + 1).lerp(self.texel(i + 1, j + 1), fx);
        top.lerp(bottom, fy)
    }

    /// The next coarser level: size halved (rounded down, at least 1), each
    /// texel the area-weighted mean of the texels it covers (exact box filter,
    /// also for odd sizes).
    fn downsample(&self) -> Level {
        let w = (self.width / 2).max(1);
        let h = (self.height / 2).max(1);
        let cols = box_weights(self.width, w);
        let rows = box_weights(self.height, h);
        let mut texels = Vec::with_capacity(w * h);
        for row in &rows {
            for col in &cols {
                let mut sum = Vec4::ZERO;
                for &(y, wy) in row {
                    for &(x, wx) in col {
                        sum += self.texels[y * self.width + x] * (wx * wy);
                    }
                }
                texels.push(sum);
            }
        }
        Level {
            width: w,
            height: h,
            texels,
        }
    }
}

/// For each of `dst` output cells over `src` input cells, the input cells it
/// overlaps and the overlap fractions (summing to 1).
fn box_weights(src: usize, dst: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = src as f64 / dst as f64;
    (0..dst)
        .map(|i| {
            let (a, b) = (i as f64 * scale, (i + 1) as f64 * scale);
            let mut out = Vec::new();
            let mut k = a.floor() as usize;
            while (k as f64) < b && k < src {
                let overlap = (b.min(k as f64 + 1.0) - a.max(k as f64)).max(0.0);
                if overlap > 0.0 {
                    out.push((k, (overlap / scale) as f32));
                }
                k += 1;
            }
            out
        })
        .collect()
}

/// A mipmapped RGBA texture (premultiplied alpha, linear values).
#[derive(Debug, Clone, PartialEq)]
pub struct MipMap {
    levels: Vec<Level>,
    transparent: bool,
}

impl MipMap {
    /// A texture from linear straight-alpha texels, rows top to bottom; builds
    /// the full mipmap pyramid down to 1x1.
    pub fn from_linear_rgba(width: usize, height: usize, texels: Vec<Vec4>) -> Result<Self> {
        ensure!(
            width > 0 && height > 0 && texels.len() == width * height,
            "texture must have width*height texels, got {}x{} and {}",
            width,
            height,
            texels.len()
        );
        ensure!(
            texels.iter().all(|t| t.is_finite()),
            "texture has non-finite texels"
        );
        let transparent = texels.iter().any(|t| t.w < 1.0);
        let premultiplied = texels
            .into_iter()
            .map(|t| {
                let a = t.w.clamp(0.0, 1.0);
                (t.truncate() * a).extend(a)
            })
            .collect();
        let mut levels = vec![Level {
            width,
            height,
            texels: premultiplied,
        }];
        while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
            let next = levels.last().unwrap().downsample();
            levels.push(next);
        }
        Ok(Self {
            levels,
            transparent,
        })
    }

    /// The pyramid of a scene texture ([`crate::texture::Texture`]: linear RGB,
    /// the same uv addressing), with the texture's alpha if it has one.
    pub(crate) fn from_texture(t: &crate::texture::Texture) -> Result<Self> {
        let texels = match &t.alpha {
            Some(alpha) => t
                .texels
                .iter()
                .zip(alpha)
                .map(|(c, &a)| c.extend(a))
                .collect(),
            None => t.texels.iter().map(|c| c.extend(1.0)).collect(),
        };
        Self::from_linear_rgba(t.width as usize, t.height as usize, texels)
    }

    /// The tangent-space normal map of a scene material's `normal_map` (each
    /// texel decoded by [`decode_tangent_normal`]) or `bump_map`
    /// ([`Self::normal_map_from_height`] of its first channel).
    pub(crate) fn from_normal_map(m: &NormalMap) -> Result<Self> {
        match m {
            NormalMap::Tangent(t) => {
                let texels = t
                    .texels
                    .iter()
                    .map(|&c| decode_tangent_normal(c).extend(1.0))
                    .collect();
                Self::from_linear_rgba(t.width as usize, t.height as usize, texels)
            }
            NormalMap::Bump { height, scale } => Self::normal_map_from_height(
                height.width as usize,
                height.height as usize,
                &height.first_channel(),
                *scale,
            ),
        }
    }

    /// Bump mapping: a tangent-space normal map derived from a height map
    /// `height` (values in texture units, rows top to bottom), the surface
    /// z = scale * h(u, v) over the unit UV square:
    /// n = normalize(-scale dh/du, -scale dh/dv, 1), with central differences
    /// (one-sided at the borders).
    pub fn normal_map_from_height(
        width: usize,
        height: usize,
        h: &[f32],
        scale: f32,
    ) -> Result<Self> {
        ensure!(
            width >= 2 && height >= 2 && h.len() == width * height,
            "height map must be at least 2x2 with width*height values"
        );
        ensure!(
            h.iter().all(|x| x.is_finite()) && scale.is_finite(),
            "height map and bump scale must be finite"
        );
        let at = |x: usize, y: usize| h[y * width + x];
        let mut texels = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                let (x0, x1) = (x.saturating_sub(1), (x + 1).min(width - 1));
                let (y0, y1) = (y.saturating_sub(1), (y + 1).min(height - 1));
                // texel spacing is 1/W in u, 1/H in v; rows go down while v goes up
                let dh_du = (at(x1, y) - at(x0, y)) / ((x1 - x0) as f32 / width as f32);
                let dh_dv = -(at(x, y1) - at(x, y0)) / ((y1 - y0) as f32 / height as f32);
                let n = Vec3A::new(-scale * dh_du, -scale * dh_dv, 1.0).normalize();
                texels.push(n.extend(1.0));
            }
        }
        Self::from_linear_rgba(width, height, texels)
    }

    /// True if any texel has alpha < 1 (the material then goes to the sorted
    /// transparent pass).
    pub fn is_transparent(&self) -> bool {
        self.transparent
    }

    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Size of level 0.
    pub fn size(&self) -> (usize, usize) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// Bilinear lookup in one mipmap level, premultiplied.
    #[inline]
    pub fn bilinear_premultiplied(&self, level: usize, uv: Vec2) -> Vec4 {
        self.levels[level.min(self.levels.len() - 1)].bilinear(uv)
    }

    /// The mipmap level of detail for the screen-space derivatives of uv:
    /// lambda = log2(rho), rho the longer of the two pixel footprints in texels.
    #[inline]
    pub(crate) fn lod(&self, duv_dx: Vec2, duv_dy: Vec2) -> f32 {
        let (w, h) = self.size();
        let s = Vec2::new(w as f32, h as f32);
        let rho = (duv_dx * s).length().max((duv_dy * s).length());
        if rho > 0.0 && rho.is_finite() {
            rho.log2().max(0.0)
        } else {
            0.0
        }
    }

    /// Trilinear lookup: bilinear in the two levels around the level of detail,
    /// blended linearly. Returns straight RGB and alpha.
    #[inline]
    pub(crate) fn trilinear(&self, uv: Vec2, duv_dx: Vec2, duv_dy: Vec2) -> Vec4 {
        let lod = self.lod(duv_dx, duv_dy).min((self.levels.len() - 1) as f32);
        let l0 = lod.floor() as usize;
        let t = lod - l0 as f32;
        let mut c = self.bilinear_premultiplied(l0, uv);
        if t > 0.0 {
            c = c.lerp(self.bilinear_premultiplied(l0 + 1, uv), t);
        }
        unpremultiply(c)
    }
}

#[inline]
fn unpremultiply(c: Vec4) -> Vec4 {
    if c.w > 0.0 {
        (c.truncate() / c.w).extend(c.w)
    } else {
        Vec4::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A colour map from an 8-bit image: RGB decoded from sRGB to linear,
    /// alpha kept linear.
    fn from_srgb_image(img: &image::DynamicImage) -> Result<MipMap> {
        let rgba = img.to_rgba8();
        let (w, h) = rgba.dimensions();
        let texels = rgba
            .pixels()
            .map(|p| {
                let c = |i: usize| crate::color::srgb_to_linear(p.0[i] as f32 / 255.0);
                Vec4::new(c(0), c(1), c(2), p.0[3] as f32 / 255.0)
            })
            .collect();
        MipMap::from_linear_rgba(w as usize, h as usize, texels)
    }

    fn checker(n: usize) -> MipMap {
        let texels = (0..n * n)
            .map(|k| {
                let (x, y) = (k % n, k / n);
                if (x + y) % 2 == 0 {
                    Vec4::ONE
                } else {
                    Vec4::new(0.0, 0.0, 0.0, 1.0)
                }
            })
            .collect();
        MipMap::from_linear_rgba(n, n, texels).unwrap()
    }

    #[test]
    fn mip_pyramid_preserves_the_mean_and_reaches_1x1() {
        let t = checker(8);
        assert_eq!(t.levels(), 4);
        let top = t.bilinear_premultiplied(3, Vec2::splat(0.3));
        assert!((top - Vec4::new(0.5, 0.5, 0.5, 1.0)).abs().max_element() < 1e-6);
        // odd sizes: exact box weights keep the mean
        let texels: Vec<Vec4> = (0..15).map(|k| Vec4::splat(k as f32)).collect();
        let odd = MipMap::from_linear_rgba(5, 3, texels.clone()).unwrap();
        let mean = texels.iter().map(|t| t.x).sum::<f32>() / 15.0;
        let last = odd.levels() - 1;
        assert!((odd.bilinear_premultiplied(last, Vec2::splat(0.5)).x - mean).abs() < 1e-4);
    }

    #[test]
    fn bilinear_hits_texel_centres_and_wraps() {
        let texels = vec![
            Vec4::new(1.0, 0.0, 0.0, 1.0), // top-left: u in [0, 0.5), v in [0.5, 1)
            Vec4::new(0.0, 1.0, 0.0, 1.0),
            Vec4::new(0.0, 0.0, 1.0, 1.0), // bottom-left
            Vec4::new(1.0, 1.0, 1.0, 1.0),
        ];
        let t = MipMap::from_linear_rgba(2, 2, texels).unwrap();
        let at = |u, v| t.bilinear_premultiplied(0, Vec2::new(u, v));
        assert_eq!(at(0.25, 0.75), Vec4::new(1.0, 0.0, 0.0, 1.0));
        assert_eq!(at(0.25, 0.25), Vec4::new(0.0, 0.0, 1.0, 1.0));
        assert_eq!(at(0.75, 0.75), Vec4::new(0.0, 1.0, 0.0, 1.0));
        // u = 0 is half way between the last and the first column (repeat)
        let edge = at(0.0, 0.75);
        assert!((edge - Vec4::new(0.5, 0.5, 0.0, 1.0)).abs().max_element() < 1e-6);
    }

    #[test]
    fn trilinear_picks_the_level_from_the_footprint() {
        let t = checker(64);
        assert_eq!(t.lod(Vec2::new(1.0 / 64.0, 0.0), Vec2::ZERO), 0.0);
        assert!((t.lod(Vec2::new(4.0 / 64.0, 0.0), Vec2::new(0.0, 1.0 / 64.0)) - 2.0).abs() < 1e-5);
        // a footprint of the whole texture averages the checker to grey
        let grey = t.trilinear(Vec2::splat(0.37), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0));
        assert!((grey - Vec4::new(0.5, 0.5, 0.5, 1.0)).abs().max_element() < 1e-5);
        // a one-texel footprint at a texel centre returns the texel
        let c = Vec2::new(0.5 / 64.0, 1.0 - 0.5 / 64.0);
        let px = t.trilinear(c, Vec2::new(1.0 / 64.0, 0.0), Vec2::new(0.0, 1.0 / 64.0));
        assert_eq!(px, Vec4::ONE);
    }

    #[test]
    fn srgb_colour_maps_are_decoded_and_alpha_is_premultiplied() {
        let mut img = image::RgbaImage::new(2, 1);
        img.put_pixel(0, 0, image::Rgba([128, 128, 128, 255]));
        img.put_pixel(1, 0, image::Rgba([255, 0, 0, 0]));
        let t = from_srgb_image(&image::DynamicImage::ImageRgba8(img)).unwrap();
        assert!(t.is_transparent());
        let grey = t.trilinear(Vec2::new(0.25, 0.5), Vec2::ZERO, Vec2::ZERO);
        assert!((grey.x - 0.21586).abs() < 1e-4 && grey.w == 1.0);
        // half way to a fully transparent red texel: the colour stays grey, alpha halves
        let mid = t.trilinear(Vec2::new(0.5, 0.5), Vec2::ZERO, Vec2::ZERO);
        assert!((mid.x - 0.21586).abs() < 1e-4 && (mid.w - 0.5).abs() < 1e-6);
    }

    #[test]
    fn bump_map_of_a_ramp_is_a_tilted_constant_normal() {
        // h = u over a 16x8 map: dh/du = 1, dh/dv = 0
        let (w, h) = (16, 8);
        let heights: Vec<f32> = (0..w * h)
            .map(|k| ((k % w) as f32 + 0.5) / w as f32)
            .collect();
        let t = MipMap::normal_map_from_height(w, h, &heights, 0.5).unwrap();
        let n = t.bilinear_premultiplied(0, Vec2::new(0.5, 0.5));
        let want = Vec3A::new(-0.5, 0.0, 1.0).normalize();
        assert!((Vec3A::from(n.truncate()) - want).length() < 1e-5, "{n}");
        // h = v (rows go down, v goes up): the normal tilts towards -v
        let heights: Vec<f32> = (0..w * h)
            .map(|k| 1.0 - ((k / w) as f32 + 0.5) / h as f32)
            .collect();
        let t = MipMap::normal_map_from_height(w, h, &heights, 0.5).unwrap();
        let n = t.bilinear_premultiplied(0, Vec2::new(0.5, 0.5));
        assert!(
            (Vec3A::from(n.truncate()) - Vec3A::new(0.0, -0.5, 1.0).normalize()).length() < 1e-5
        );
    }
}
