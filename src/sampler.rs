//! Independent random sampler. Every value is a pure function of
//! (seed, pixel, sample index, dimension): the PCG32 stream is selected by the
//! pixel and its start state by (seed, sample index), and dimensions are drawn
//! in a fixed order. Images therefore do not depend on the thread count.
//!
//! Independent (not low-discrepancy) samples keep the per-pixel variance an
//! honest estimate of the estimator's variance, which the statistical tests need.

use glam::Vec2;
use rand_core::Rng;
use rand_pcg::Pcg32;

/// SplitMix64 finalizer: decorrelates nearby integers.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

pub struct Sampler {
    rng: Pcg32,
}

impl Sampler {
    /// The sampler for one (pixel, sample) pair.
    #[inline]
    pub fn new(seed: u64, pixel: u64, sample_index: u64) -> Self {
        let state = mix64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ mix64(sample_index));
        Self {
            rng: Pcg32::new(state, mix64(pixel ^ seed.rotate_left(32))),
        }
    }

    /// Next value in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        // 24 high bits give every representable multiple of 2^-24 in [0, 1)
        (self.rng.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        Vec2::new(x, self.next_1d())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn values_are_a_pure_function_of_their_inputs() {
        let a: Vec<f32> = {
            let mut s = Sampler::new(7, 123, 5);
            (0..8).map(|_| s.next_1d()).collect()
        };
        let b: Vec<f32> = {
            let mut s = Sampler::new(7, 123, 5);
            (0..8).map(|_| s.next_1d()).collect()
        };
        let c: Vec<f32> = {
            let mut s = Sampler::new(7, 124, 5);
            (0..8).map(|_| s.next_1d()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|&x| (0.0..1.0).contains(&x)));
    }
}
