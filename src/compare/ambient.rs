//! The ambient fit: the constant RGB ambient intensity that best explains the
//! path tracer's indirect light, in the sense of least squares.
//!
//! Local lighting adds `k_amb (x) I_amb` at every pixel (slide "Ambiente
//! Beleuchtung": i_amb = m_amb (x) I_amb). Given the per-pixel indirect radiance
//! `ind_c(p)` and ambient reflectance `k_c(p)`, the I_amb minimizing
//! sum_p (ind_c(p) - k_c(p) I_c)^2 is, per channel c, the normal-equation solution
//!     I_c = sum_p k_c(p) ind_c(p) / sum_p k_c(p)^2,
//! and its residual r_c(p) = ind_c(p) - k_c(p) I_c is orthogonal to k_c:
//! sum_p k_c(p) r_c(p) = 0. Fits per region (material) use the same formula on
//! the region's pixels.

use glam::DVec3;

/// The fitted ambient intensity of one region and its fit quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbientFit {
    /// I_amb per channel (0 where the region has no ambient reflectance).
    pub intensity: DVec3,
    /// Pixels used.
    pub pixels: usize,
    /// Root-mean-square residual per channel over those pixels.
    pub(crate) rms_residual: DVec3,
}

/// Least-squares fit over the pixels where `include(p)` holds.
pub fn fit_ambient(
    indirect: &[DVec3],
    k_amb: &[DVec3],
    include: impl Fn(usize) -> bool,
) -> AmbientFit {
    assert_eq!(
        indirect.len(),
        k_amb.len(),
        "indirect and k_amb images must have the same size"
    );
    let (mut kk, mut ki, mut n) = (DVec3::ZERO, DVec3::ZERO, 0usize);
    for p in (0..indirect.len()).filter(|&p| include(p)) {
        kk += k_amb[p] * k_amb[p];
        ki += k_amb[p] * indirect[p];
        n += 1;
    }
    let intensity = DVec3::select(kk.cmpgt(DVec3::ZERO), ki / kk, DVec3::ZERO);
    let mut sq = DVec3::ZERO;
    for p in (0..indirect.len()).filter(|&p| include(p)) {
        let r = indirect[p] - k_amb[p] * intensity;
        sq += r * r;
    }
    AmbientFit {
        intensity,
        pixels: n,
        rms_residual: if n > 0 {
            (sq / n as f64).map(f64::sqrt)
        } else {
            DVec3::ZERO
        },
    }
}

/// Residual image `indirect - k_amb (x) intensity` (signed: > 0 where the
/// ambient is too dark, < 0 where it is too bright).
pub fn residual(
    indirect: &[DVec3],
    k_amb: &[DVec3],
    intensity: impl Fn(usize) -> DVec3,
) -> Vec<DVec3> {
    indirect
        .iter()
        .zip(k_amb)
        .enumerate()
        .map(|(p, (i, k))| *i - *k * intensity(p))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(n: usize) -> (Vec<DVec3>, Vec<DVec3>) {
        let k: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new(0.1 + (i % 7) as f64 * 0.1, 0.5, 0.05 * (i % 3) as f64))
            .collect();
        let noise: Vec<DVec3> = (0..n)
            .map(|i| DVec3::splat(((i * 7919) % 101) as f64 / 101.0 - 0.5))
            .collect();
        (k, noise)
    }

    #[test]
    fn recovers_a_known_ambient_exactly() {
        let (k, _) = synthetic(200);
        let truth = DVec3::new(0.3, 1.7, 0.02);
        let ind: Vec<DVec3> = k.iter().map(|k| *k * truth).collect();
        let fit = fit_ambient(&ind, &k, |_| true);
        assert!(
            (fit.intensity - truth).abs().max_element() < 1e-12,
            "{:?}",
            fit.intensity
        );
        assert!(fit.rms_residual.max_element() < 1e-12);
        assert_eq!(fit.pixels, 200);
    }

    #[test]
    fn residual_is_orthogonal_to_the_fitted_constant() {
        let (k, noise) = synthetic(300);
        let ind: Vec<DVec3> = k
            .iter()
            .zip(&noise)
            .map(|(k, e)| *k * DVec3::new(0.4, 0.2, 0.9) + *e * 0.1 + DVec3::splat(0.05))
            .collect();
        let fit = fit_ambient(&ind, &k, |_| true);
        let r = residual(&ind, &k, |_| fit.intensity);
        let dot: DVec3 = r.iter().zip(&k).map(|(r, k)| *r * *k).sum();
        assert!(dot.abs().max_element() < 1e-10, "{dot}");
        // and it is the minimum: perturbing the constant increases the squared error
        let sq = |i: DVec3| {
            ind.iter()
                .zip(&k)
                .map(|(x, k)| (*x - *k * i).length_squared())
                .sum::<f64>()
        };
        let best = sq(fit.intensity);
        for d in [DVec3::X, DVec3::Y, DVec3::Z] {
            assert!(sq(fit.intensity + d * 1e-3) > best && sq(fit.intensity - d * 1e-3) > best);
        }
    }

    #[test]
    fn regions_fit_separately_and_empty_regions_give_zero() {
        let k = vec![DVec3::ONE; 4];
        let ind = vec![
            DVec3::splat(1.0),
            DVec3::splat(1.0),
            DVec3::splat(3.0),
            DVec3::splat(3.0),
        ];
        assert_eq!(fit_ambient(&ind, &k, |p| p < 2).intensity, DVec3::ONE);
        assert_eq!(
            fit_ambient(&ind, &k, |p| p >= 2).intensity,
            DVec3::splat(3.0)
        );
        let none = fit_ambient(&ind, &k, |_| false);
        assert_eq!((none.intensity, none.pixels), (DVec3::ZERO, 0));
    }
}
