//! FLIP, the perceptual difference of two images (Andersson, Nilsson,
//! Akenine-Möller, Oskarsson, Åström and Fairchild 2020, "FLIP: A Difference
//! Evaluator for Alternating Images"; pbrt-v4's `imgtool diff` reports it
//! too), through the `nv-flip` crate, NVIDIA's reference implementation.
//!
//! FLIP compares display images: both are tone-mapped as rendeq's PNGs are
//! ([`crate::image_io::to_srgb8`]: times 2^exposure, clamped, sRGB), then the
//! LDR-FLIP error map is computed at 67 pixels per degree (a 0.7 m wide
//! 4K monitor seen from 0.7 m, the paper's default). The score is the mean of
//! the map: 0 for identical images, at most 1.

use crate::image_io::{Plane, to_srgb8};

/// A FLIP error map and its mean.
#[derive(Debug, Clone)]
pub struct Flip {
    pub width: u32,
    pub height: u32,
    /// Per-pixel error in [0, 1], rows top to bottom.
    pub map: Vec<f32>,
    pub mean: f64,
}

/// FLIP of `image` against `reference` (both linear RGB, `width` x `height`).
pub fn flip(image: &Plane, reference: &Plane, width: u32, height: u32, exposure: f32) -> Flip {
    let test = nv_flip::FlipImageRgb8::with_data(width, height, &to_srgb8(image, exposure));
    let refr = nv_flip::FlipImageRgb8::with_data(width, height, &to_srgb8(reference, exposure));
    let map = nv_flip::flip(refr, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    let mean = map.iter().map(|&v| v as f64).sum::<f64>() / map.len().max(1) as f64;
    Flip {
        width,
        height,
        map,
        mean,
    }
}

impl Flip {
    /// The error map in FLIP's magma colour scale (0 black, 1 light yellow),
    /// as 8-bit RGB bytes.
    pub fn magma_rgb8(&self) -> Vec<u8> {
        let lut = nv_flip::magma_lut().to_vec();
        self.map
            .iter()
            .flat_map(|&v| {
                let i = ((v.clamp(0.0, 1.0) * 255.0 + 0.5) as usize).min(255) * 3;
                [lut[i], lut[i + 1], lut[i + 2]]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_is_zero_for_equal_images_and_grows_with_the_difference() {
        let (w, h) = (32u32, 32u32);
        let a: Plane = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
                [0.2 + 0.6 * x, 0.3 * y, 0.5]
            })
            .collect();
        assert_eq!(flip(&a, &a, w, h, 0.0).mean, 0.0);
        let scaled = |k: f32| -> Plane { a.iter().map(|p| p.map(|c| c * k)).collect() };
        let small = flip(&scaled(1.05), &a, w, h, 0.0).mean;
        let large = flip(&scaled(1.5), &a, w, h, 0.0).mean;
        assert!(
            0.0 < small && small < large && large <= 1.0,
            "{small} {large}"
        );
        let rgb = flip(&scaled(1.5), &a, w, h, 0.0).magma_rgb8();
        assert_eq!(rgb.len(), (w * h * 3) as usize);
    }
}
