//! Images as linear RGB texel grids, read from PNG/JPEG (sRGB-encoded colour
//! decoded to linear, or non-colour data read as stored, `Encoding`),
//! Radiance .hdr and float OpenEXR (already linear), with bilinear filtering
//! between texel centres. A PNG's alpha channel is kept beside the RGB
//! ([`Texture::alpha`]); only the rasterizer reads it.
//!
//! Addressing: texel (i, j) (column i, row j, row 0 the top row of the file)
//! covers x in [i, i+1), y in [j, j+1) in pixel units, its centre at
//! (i + 0.5, j + 0.5). Surface textures use OBJ/OpenGL texture coordinates:
//! (u, v) = (0, 0) is the bottom-left corner of the image, so x = u W and
//! y = (1 - v) H, with repeat wrapping in both directions.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail, ensure};
use glam::{Vec2, Vec3, Vec3A};

use crate::color::srgb_to_linear;
use crate::image_io::{ImageFormat, check_format, not_found_hint};

/// What happens to coordinates outside the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    /// Periodic (texture repeat; longitude of lat-long maps).
    Repeat,
    /// The edge texel continues (latitude of lat-long maps, cubemap faces).
    Clamp,
}

/// How the integer values of a PNG/JPEG become texel values. Float images
/// (.hdr, .exr) are linear already and read the same either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Encoding {
    /// Colour: sRGB-encoded, decoded to linear (IEC 61966-2-1).
    Srgb,
    /// Data (normal maps, height maps, alpha masks): value / (2^bits - 1), as stored.
    Linear,
}

/// A linear-RGB image, rows top to bottom.
#[derive(Clone, PartialEq)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
    /// Straight (not premultiplied) alpha in [0, 1] per texel, same layout as
    /// `texels`; `None` for images without an alpha channel. The path tracer
    /// ignores it.
    pub alpha: Option<Vec<f32>>,
    /// The image file it was read from; `None` for texels made in memory
    /// (the Mitsuba export names the file).
    pub file: Option<std::path::PathBuf>,
}

impl std::fmt::Debug for Texture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Texture({}x{})", self.width, self.height)
    }
}

#[inline]
fn wrap_index(i: i64, n: u32, wrap: Wrap) -> usize {
    match wrap {
        Wrap::Repeat => i.rem_euclid(n as i64) as usize,
        Wrap::Clamp => i.clamp(0, n as i64 - 1) as usize,
    }
}

impl Texture {
    /// A texture from texels (row-major, top row first). Errors on a size
    /// mismatch or a texel that is negative or not finite.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Result<Self> {
        ensure!(
            width > 0 && height > 0,
            "image has no pixels ({width}x{height})"
        );
        ensure!(
            texels.len() == width as usize * height as usize,
            "internal: {} texels for a {width}x{height} image",
            texels.len()
        );
        if let Some(i) = texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            bail!(
                "pixel ({}, {}) is {} (must be finite and >= 0)",
                i % width as usize,
                i / width as usize,
                texels[i]
            );
        }
        Ok(Self {
            width,
            height,
            texels,
            alpha: None,
            file: None,
        })
    }

    /// This texture with an alpha channel (row-major, top row first). Errors on
    /// a size mismatch or a value outside [0, 1].
    pub(crate) fn with_alpha(self, alpha: Vec<f32>) -> Result<Self> {
        ensure!(
            alpha.len() == self.texels.len(),
            "alpha has {} values for a {}x{} image",
            alpha.len(),
            self.width,
            self.height
        );
        if let Some(i) = alpha.iter().position(|a| !(0.0..=1.0).contains(a)) {
            bail!(
                "alpha of pixel ({}, {}) is {} (must be in [0, 1])",
                i % self.width as usize,
                i / self.width as usize,
                alpha[i]
            );
        }
        Ok(Self {
            alpha: Some(alpha),
            ..self
        })
    }

    /// Reads a colour image: PNG/JPEG (sRGB, decoded to linear), .hdr or .exr
    /// (linear) by extension.
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_as(path, Encoding::Srgb)
    }

    /// Reads PNG/JPEG with the given `encoding`, .hdr or .exr (linear) by extension.
    pub(crate) fn load_as(path: &Path, encoding: Encoding) -> Result<Self> {
        ensure!(
            path.is_file(),
            "file {} not found{}",
            path.display(),
            not_found_hint(path)
        );
        let Some(format) = ImageFormat::of_extension(path) else {
            bail!(
                "{}: unsupported image type (use .png, .jpg, .jpeg, .hdr or .exr)",
                path.display()
            );
        };
        // a file of another format than its name says is named as what it
        // is, not left to the decoder's words
        check_format(path, format)?;
        let tex = match format {
            ImageFormat::OpenExr => Self::load_exr(path),
            ImageFormat::RadianceHdr => Self::load_hdr(path),
            ImageFormat::Png | ImageFormat::Jpeg => Self::load_ldr(path, encoding),
        };
        let tex = tex.with_context(|| format!("image {}", path.display()))?;
        Ok(Self {
            file: Some(path.to_path_buf()),
            ..tex
        })
    }

    /// An 8- or 16-bit image; RGB per `encoding`, alpha (if the file has
    /// one) always linear.
    fn load_ldr(path: &Path, encoding: Encoding) -> Result<Self> {
        let img = image::open(path).map_err(|e| anyhow!("cannot decode: {e}"))?;
        let (w, h) = (img.width(), img.height());
        let decode = |c: f32| match encoding {
            Encoding::Srgb => srgb_to_linear(c),
            Encoding::Linear => c,
        };
        let (texels, alpha): (Vec<Vec3>, Vec<f32>) =
            if img.color().bytes_per_pixel() / img.color().channel_count() > 1 {
                img.to_rgba16()
                    .pixels()
                    .map(|p| {
                        let c = p.0.map(|c| c as f32 / 65535.0);
                        (Vec3::new(decode(c[0]), decode(c[1]), decode(c[2])), c[3])
                    })
                    .unzip()
            } else {
                let lut: Vec<f32> = (0..256).map(|i| decode(i as f32 / 255.0)).collect();
                img.to_rgba8()
                    .pixels()
                    .map(|p| {
                        let [r, g, b, a] = p.0.map(usize::from);
                        (Vec3::new(lut[r], lut[g], lut[b]), a as f32 / 255.0)
                    })
                    .unzip()
            };
        let tex = Self::new(w, h, texels)?;
        if img.color().has_alpha() {
            tex.with_alpha(alpha)
        } else {
            Ok(tex)
        }
    }

    fn load_hdr(path: &Path) -> Result<Self> {
        let img = image::open(path).map_err(|e| anyhow!("cannot decode: {e}"))?;
        let rgb = img.to_rgb32f();
        let texels = rgb.pixels().map(|p| Vec3::from_array(p.0)).collect();
        Self::new(rgb.width(), rgb.height(), texels)
    }

    fn load_exr(path: &Path) -> Result<Self> {
        let (w, h, ch) = crate::image_io::read_exr(path)?;
        let get = |name: &str| ch.get(name).or_else(|| ch.get(&format!("rgba.{name}")));
        let texels = match (get("R"), get("G"), get("B"), get("Y")) {
            (Some(r), Some(g), Some(b), _) => {
                (0..r.len()).map(|i| Vec3::new(r[i], g[i], b[i])).collect()
            }
            (_, _, _, Some(y)) => y.iter().map(|&v| Vec3::splat(v)).collect(),
            _ => bail!(
                "needs channels R, G, B (or Y); found {}",
                ch.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        };
        Self::new(w, h, texels)
    }

    #[inline]
    pub fn texel(&self, i: usize, j: usize) -> Vec3A {
        self.texels[j * self.width as usize + i].into()
    }

    /// Bilinear interpolation between texel centres at pixel coordinates (x, y).
    #[inline]
    pub fn bilinear(&self, x: f32, y: f32, wrap_x: Wrap, wrap_y: Wrap) -> Vec3A {
        let (xs, ys) = (x - 0.5, y - 0.5);
        let (x0, y0) = (xs.floor(), ys.floor());
        let (fx, fy) = (xs - x0, ys - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let i0 = wrap_index(x0, self.width, wrap_x);
        let i1 = wrap_index(x0 + 1, self.width, wrap_x);
        let j0 = wrap_index(y0, self.height, wrap_y);
        let j1 = wrap_index(y0 + 1, self.height, wrap_y);
        let top = self.texel(i0, j0) * (1.0 - fx) + self.texel(i1, j0) * fx;
        let bottom = self.texel(i0, j1) * (1.0 - fx) + self.texel(i1, j1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Surface lookup at OBJ texture coordinates, bilinear, repeat wrapping.
    #[inline]
    pub fn lookup_uv(&self, uv: Vec2) -> Vec3A {
        let u = uv.x - uv.x.floor();
        let v = uv.y - uv.y.floor();
        self.bilinear(
            u * self.width as f32,
            (1.0 - v) * self.height as f32,
            Wrap::Repeat,
            Wrap::Repeat,
        )
    }

    /// The first (red, or grey) channel of every texel, row-major: what a
    /// scalar map (height map, alpha mask) reads.
    pub(crate) fn first_channel(&self) -> Vec<f32> {
        self.texels.iter().map(|t| t.x).collect()
    }

    /// Largest value of each channel (bounds every bilinear lookup).
    pub(crate) fn max_value(&self) -> Vec3A {
        self.texels.iter().fold(Vec3::ZERO, |m, &t| m.max(t)).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tex2x2() -> Texture {
        Texture::new(
            2,
            2,
            vec![
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 1.0, 1.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn bilinear_hits_texel_centres_and_wraps() {
        let t = tex2x2();
        assert_eq!(
            t.bilinear(0.5, 0.5, Wrap::Clamp, Wrap::Clamp),
            t.texel(0, 0)
        );
        assert_eq!(
            t.bilinear(1.5, 1.5, Wrap::Clamp, Wrap::Clamp),
            t.texel(1, 1)
        );
        // halfway between the two top texels
        let m = t.bilinear(1.0, 0.5, Wrap::Clamp, Wrap::Clamp);
        assert!((m - Vec3A::new(0.5, 0.5, 0.0)).length() < 1e-6);
        // repeat: x = 0 is halfway between the last and the first column
        let r = t.bilinear(0.0, 0.5, Wrap::Repeat, Wrap::Clamp);
        assert!((r - Vec3A::new(0.5, 0.5, 0.0)).length() < 1e-6);
        // clamp: x = 0 is the first column
        assert_eq!(
            t.bilinear(0.0, 0.5, Wrap::Clamp, Wrap::Clamp),
            t.texel(0, 0)
        );
    }

    #[test]
    fn uv_origin_is_the_bottom_left() {
        let t = tex2x2();
        // (u, v) = (0.25, 0.25) is the centre of the bottom-left texel (row 1)
        assert_eq!(t.lookup_uv(Vec2::new(0.25, 0.25)), t.texel(0, 1));
        assert_eq!(t.lookup_uv(Vec2::new(1.25, -0.75)), t.texel(0, 1));
        assert_eq!(t.lookup_uv(Vec2::new(0.75, 0.75)), t.texel(1, 0));
    }

    #[test]
    fn png_values_decode_per_encoding_and_alpha_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        let rgba = dir.path().join("rgba.png");
        image::RgbaImage::from_raw(2, 1, vec![128, 0, 255, 64, 255, 51, 0, 255])
            .unwrap()
            .save(&rgba)
            .unwrap();
        let srgb = Texture::load(&rgba).unwrap();
        assert!((srgb.texels[0].x - srgb_to_linear(128.0 / 255.0)).abs() < 1e-7);
        assert_eq!(srgb.alpha, Some(vec![64.0 / 255.0, 1.0]));
        let lin = Texture::load_as(&rgba, Encoding::Linear).unwrap();
        assert_eq!(lin.texels[0], Vec3::new(128.0 / 255.0, 0.0, 1.0));
        assert_eq!(lin.texels[1], Vec3::new(1.0, 0.2, 0.0));
        assert_eq!(lin.alpha, srgb.alpha, "alpha is linear in both encodings");
        assert_eq!(lin.first_channel(), vec![128.0 / 255.0, 1.0]);
        // 16-bit grey: replicated to RGB, no alpha channel
        let grey = dir.path().join("grey16.png");
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 1, vec![0u16, 32768])
            .unwrap()
            .save(&grey)
            .unwrap();
        let g = Texture::load_as(&grey, Encoding::Linear).unwrap();
        assert_eq!(g.texels[1], Vec3::splat(32768.0 / 65535.0));
        assert_eq!(g.alpha, None);
    }

    #[test]
    fn rejects_bad_alpha() {
        let t = Texture::new(2, 1, vec![Vec3::ONE; 2]).unwrap();
        assert!(t.clone().with_alpha(vec![0.5]).is_err());
        let e = t
            .clone()
            .with_alpha(vec![0.5, 1.5])
            .unwrap_err()
            .to_string();
        assert!(e.contains("pixel (1, 0)"), "{e}");
        assert!(t.with_alpha(vec![0.0, 1.0]).is_ok());
    }

    #[test]
    fn rejects_bad_texels() {
        assert!(Texture::new(1, 1, vec![Vec3::new(f32::NAN, 0.0, 0.0)]).is_err());
        assert!(Texture::new(1, 1, vec![Vec3::new(-1.0, 0.0, 0.0)]).is_err());
        assert!(Texture::new(2, 1, vec![Vec3::ZERO]).is_err());
    }
}
