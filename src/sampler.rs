//! Per-sample random numbers. Every value is a pure function of
//! (seed, pixel, sample index, dimension), drawn in a fixed order, so images do
//! not depend on the thread count.
//!
//! Two kinds:
//! - [`SamplerKind::Independent`] (default): a PCG32 stream selected by the
//!   pixel, started by (seed, sample index). Samples are i.i.d., so each pixel's
//!   sample variance is an honest estimate of the estimator's variance, which the
//!   statistical tests rely on.
//! - [`SamplerKind::Sobol`]: the first [`SOBOL_DIMS`] dimensions (pixel jitter
//!   and the first two path vertices' light and BSDF decisions) come from an
//!   Owen-scrambled Sobol sequence (Burley 2020, "Practical Hash-based Owen
//!   Scrambling", via `sobol_burley`), seeded per pixel; later dimensions come
//!   from PCG32. Randomized QMC keeps each pixel unbiased and converges faster,
//!   but its samples are not independent: the per-pixel variance then
//!   *overestimates* the error of the mean. Sample indices from 2^16 on use the
//!   independent sampler.

use glam::Vec2;
use rand_core::Rng;
use rand_pcg::Pcg32;

/// Dimensions taken from the Sobol sequence (a multiple of 4).
pub const SOBOL_DIMS: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SamplerKind {
    #[default]
    Independent,
    Sobol,
}

/// SplitMix64 finalizer: decorrelates nearby integers.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

pub struct Sampler {
    rng: Pcg32,
    sobol: SobolPoint,
}

/// One point of a pixel's Owen-scrambled Sobol sequence, drawn four
/// dimensions at a time and only as far as the path needs. Each set of four
/// equals `sobol_burley::sample_4d(index, set, seed)`; the index shuffle,
/// which all sets share, is computed once.
struct SobolPoint {
    /// The shuffled sample index, bit-reversed.
    index_rev: u32,
    seed: u32,
    /// Next dimension, and the end of the Sobol dimensions (0 = none).
    dim: u32,
    end: u32,
    set: [f32; 4],
}

impl SobolPoint {
    const NONE: SobolPoint = SobolPoint {
        index_rev: 0,
        seed: 0,
        dim: 0,
        end: 0,
        set: [0.0; 4],
    };

    fn new(sample_index: u32, seed: u32) -> Self {
        use sobol_burley::parts::{hash, owen_scramble_rev};
        Self {
            index_rev: owen_scramble_rev(sample_index.reverse_bits(), hash(seed ^ 0x79c68e4a)),
            seed,
            dim: 0,
            end: SOBOL_DIMS as u32,
            set: [0.0; 4],
        }
    }

    /// Dimensions `4 set .. 4 set + 4`, as in `sobol_burley::sample_4d`.
    fn draw_set(&self, set: u32) -> [f32; 4] {
        use sobol_burley::parts::{Int4, hash_int4, owen_scramble_int4_rev, sobol_int4_rev};
        let sobol = sobol_int4_rev(self.index_rev, set);
        let scramble = Int4::from([self.seed.wrapping_mul(0x9c8f2d3b); 4])
            ^ Int4::from([set; 4])
            ^ Int4::from([0x912f69ba, 0x174f18ab, 0x691e72ca, 0xb40cc1b8]);
        owen_scramble_int4_rev(sobol, hash_int4(scramble))
            .reverse_bits()
            .to_f32_norm()
    }

    #[inline]
    fn next(&mut self) -> Option<f32> {
        if self.dim >= self.end {
            return None;
        }
        let lane = (self.dim % 4) as usize;
        if lane == 0 {
            self.set = self.draw_set(self.dim / 4);
        }
        self.dim += 1;
        Some(self.set[lane])
    }
}

impl Sampler {
    /// The independent sampler for one (pixel, sample) pair.
    #[inline]
    pub fn new(seed: u64, pixel: u64, sample_index: u64) -> Self {
        let state = mix64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ mix64(sample_index));
        Self {
            rng: Pcg32::new(state, mix64(pixel ^ seed.rotate_left(32))),
            sobol: SobolPoint::NONE,
        }
    }

    /// The sampler of the given kind for one (pixel, sample) pair.
    #[inline]
    pub fn with_kind(kind: SamplerKind, seed: u64, pixel: u64, sample_index: u64) -> Self {
        let mut s = Self::new(seed, pixel, sample_index);
        if kind == SamplerKind::Sobol && sample_index < (1 << 16) {
            let scramble = mix64(pixel.wrapping_add(mix64(seed ^ 0x5eed))) as u32;
            s.sobol = SobolPoint::new(sample_index as u32, scramble);
        }
        s
    }

    /// Next value in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        if let Some(v) = self.sobol.next() {
            return v;
        }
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

    fn draw(kind: SamplerKind, pixel: u64, index: u64) -> Vec<f32> {
        let mut s = Sampler::with_kind(kind, 7, pixel, index);
        (0..20).map(|_| s.next_1d()).collect()
    }

    #[test]
    fn values_are_a_pure_function_of_their_inputs() {
        for kind in [SamplerKind::Independent, SamplerKind::Sobol] {
            let a = draw(kind, 123, 5);
            assert_eq!(a, draw(kind, 123, 5));
            assert_ne!(a, draw(kind, 124, 5));
            assert_ne!(a, draw(kind, 123, 6));
            assert!(a.iter().all(|&x| (0.0..1.0).contains(&x)));
        }
    }

    /// The lazily drawn sets are exactly sobol_burley's 4D samples.
    #[test]
    fn sobol_sets_equal_sobol_burley_sample_4d() {
        for index in [0u32, 1, 2, 7, 100, 65535] {
            for seed in [0u32, 1, 0xdead_beef] {
                let mut p = SobolPoint::new(index, seed);
                for set in 0..SOBOL_DIMS as u32 / 4 {
                    let want = sobol_burley::sample_4d(index, set, seed);
                    let got: Vec<f32> = (0..4).map(|_| p.next().unwrap()).collect();
                    assert_eq!(got, want, "index {index} seed {seed} set {set}");
                }
                assert_eq!(p.next(), None);
            }
        }
    }

    /// The Sobol dimensions of one pixel are stratified: 2^k samples put exactly
    /// one point in each of the 2^k elementary intervals of a dimension.
    #[test]
    fn sobol_dimensions_are_stratified() {
        let n = 64;
        for dim in 0..SOBOL_DIMS {
            let mut seen = vec![false; n];
            for i in 0..n as u64 {
                let v = draw(SamplerKind::Sobol, 99, i)[dim];
                seen[(v * n as f32) as usize] = true;
            }
            assert!(seen.iter().all(|&s| s), "dimension {dim} is not stratified");
        }
    }
}
