//! Image error metrics between an estimate and a reference (both linear RGB):
//! RMSE, relative MSE (mean of (x - r)^2 / (r^2 + eps), as in pbrt's `imgtool
//! diff --metric MRSE`) and mean absolute error, over the pixels that are
//! finite in both images (a NaN or infinite pixel is counted and located by
//! [`nonfinite_pixels`], never averaged into a NaN).

use anyhow::{Result, ensure};

/// eps in the relative MSE denominator, so black reference pixels do not divide by zero.
pub(crate) const REL_MSE_EPS: f64 = 1e-2;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ImageError {
    pub rmse: f64,
    pub rel_mse: f64,
    pub mae: f64,
    /// Mean of the estimate and of the reference, over all pixels and channels.
    pub mean: f64,
    pub reference_mean: f64,
    /// Pixels compared: those finite in both images.
    pub pixels: usize,
}

/// Indices of the pixels with a NaN or infinite channel.
pub fn nonfinite_pixels(plane: &[[f32; 3]]) -> Vec<usize> {
    plane
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.iter().all(|c| c.is_finite()))
        .map(|(i, _)| i)
        .collect()
}

/// Compares two RGB planes of the same size, over the pixels finite in both.
pub(crate) fn image_error(estimate: &[[f32; 3]], reference: &[[f32; 3]]) -> Result<ImageError> {
    ensure!(
        estimate.len() == reference.len() && !estimate.is_empty(),
        "images differ in size ({} vs {} pixels)",
        estimate.len(),
        reference.len()
    );
    let (mut se, mut rel, mut ae, mut m, mut rm) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut pixels = 0usize;
    let finite = |p: &[f32; 3]| p.iter().all(|c| c.is_finite());
    for (e, r) in estimate.iter().zip(reference) {
        if !(finite(e) && finite(r)) {
            continue;
        }
        pixels += 1;
        for c in 0..3 {
            let (x, y) = (e[c] as f64, r[c] as f64);
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + REL_MSE_EPS);
            ae += d.abs();
            m += x;
            rm += y;
        }
    }
    ensure!(pixels > 0, "no pixel is finite in both images");
    let n = (pixels * 3) as f64;
    Ok(ImageError {
        rmse: (se / n).sqrt(),
        rel_mse: rel / n,
        mae: ae / n,
        mean: m / n,
        reference_mean: rm / n,
        pixels,
    })
}

/// The beauty (R, G, B channels) of an EXR written by rendeq, Mitsuba or Cycles.
pub fn read_rgb(path: &std::path::Path) -> Result<(u32, u32, Vec<[f32; 3]>)> {
    let (w, h, ch) = crate::image_io::read_exr(path)?;
    let get = |name: &str| {
        ch.get(name).or_else(|| {
            ch.iter()
                .find(|(k, _)| k.ends_with(&format!(".{name}")) && k.matches('.').count() == 1)
                .map(|(_, v)| v)
        })
    };
    let (Some(r), Some(g), Some(b)) = (get("R"), get("G"), get("B")) else {
        anyhow::bail!(
            "{}: no R, G, B channels (has: {})",
            path.display(),
            ch.keys().cloned().collect::<Vec<_>>().join(", ")
        );
    };
    Ok((w, h, (0..r.len()).map(|i| [r[i], g[i], b[i]]).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn metrics_of_known_differences() {
        let r = vec![[1.0f32, 1.0, 1.0]; 4];
        let mut e = r.clone();
        e[0] = [3.0, 1.0, 1.0];
        let m = image_error(&e, &r).unwrap();
        assert!((m.rmse - (4.0f64 / 12.0).sqrt()).abs() < 1e-12);
        assert!((m.mae - 2.0 / 12.0).abs() < 1e-12);
        assert!((m.rel_mse - 4.0 / (1.0 + REL_MSE_EPS) / 12.0).abs() < 1e-12);
        assert_eq!(image_error(&r, &r).unwrap().rmse, 0.0);
        assert!(image_error(&r, &r[..3]).is_err());
    }

    #[test]
    fn nonfinite_pixels_are_located_and_left_out() {
        let r = vec![[1.0f32, 1.0, 1.0]; 4];
        let mut e = r.clone();
        e[1] = [f32::NAN, 1.0, 1.0];
        e[3] = [1.0, f32::INFINITY, 1.0];
        assert_eq!(nonfinite_pixels(&e), vec![1, 3]);
        let m = image_error(&e, &r).unwrap();
        assert_eq!((m.pixels, m.rmse, m.mean), (2, 0.0, 1.0));
        assert!(image_error(&[[f32::NAN; 3]], &[[1.0; 3]]).is_err());
    }
}
