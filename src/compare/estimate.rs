//! A path-traced image as the estimate it is: per pixel the mean and the
//! variance of that mean, so that the images the report derives (the
//! ambient target, a difference of two renders) carry their noise along.

use glam::DVec3;

use crate::film::{Film, Moments, PixelLayers};

/// Per pixel, an estimate and the variance of the estimate (not of one
/// sample), rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ImageEstimate {
    pub mean: Vec<DVec3>,
    pub variance: Vec<DVec3>,
}

impl ImageEstimate {
    /// The beauty of a film: each pixel's mean and the variance of its mean.
    pub(crate) fn of_beauty(film: &Film) -> Self {
        let (mean, variance) = film
            .pixels
            .iter()
            .map(|p| (p.beauty.mean, p.beauty.variance))
            .unzip();
        Self { mean, variance }
    }

    /// One layer of a film's light decomposition, as [`Self::of_beauty`].
    pub(crate) fn of_layer(film: &Film, layer: fn(&PixelLayers) -> &Moments) -> Self {
        let (mean, variance) = (0..film.pixels.len())
            .map(|i| {
                let l = film.layer(i);
                (layer(&l).mean, layer(&l).variance)
            })
            .unzip();
        Self { mean, variance }
    }

    /// The sum of two independent estimates: their variances add.
    pub fn plus(&self, other: &Self) -> Self {
        Self {
            mean: zip(&self.mean, &other.mean, |a, b| a + b),
            variance: zip(&self.variance, &other.variance, |a, b| a + b),
        }
    }

    /// The difference of two independent estimates: their variances add too.
    pub(crate) fn minus(&self, other: &Self) -> Self {
        Self {
            mean: zip(&self.mean, &other.mean, |a, b| a - b),
            variance: zip(&self.variance, &other.variance, |a, b| a + b),
        }
    }
}

fn zip(a: &[DVec3], b: &[DVec3], f: impl Fn(DVec3, DVec3) -> DVec3) -> Vec<DVec3> {
    assert_eq!(a.len(), b.len(), "images of different sizes");
    a.iter().zip(b).map(|(a, b)| f(*a, *b)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn independent_estimates_add_their_variances() {
        let e = |m: f64, v: f64| ImageEstimate {
            mean: vec![DVec3::splat(m)],
            variance: vec![DVec3::splat(v)],
        };
        let (a, b) = (e(3.0, 0.5), e(1.0, 0.25));
        assert_eq!(a.plus(&b), e(4.0, 0.75));
        assert_eq!(a.minus(&b), e(2.0, 0.75));
    }
}
