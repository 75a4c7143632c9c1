//! Per-sample random numbers. Every value is a pure function of
//! (seed, pixel, sample index, dimension), drawn in a fixed order, so images do
//! not depend on the thread count.
//!
//! Two kinds:
//! - [`SamplerKind::Independent`]: a PCG32 stream selected by the
//!   pixel, started by (seed, sample index). Samples are i.i.d., so each pixel's
//!   sample variance is an honest estimate of the estimator's variance, which the
//!   statistical tests rely on.
//! - [`SamplerKind::Sobol`] (default): randomised quasi-Monte Carlo in [`REPLICATES`]
//!   independent replicates. Sample i belongs to replicate i mod R and is
//!   point i / R of that replicate's own Owen-scrambled Sobol sequence
//!   (Burley 2020, "Practical Hash-based Owen Scrambling", via
//!   `sobol_burley`; one scramble per pixel and replicate). The first
//!   [`SOBOL_DIMS`] dimensions (pixel jitter and the first two path vertices'
//!   light and BSDF decisions) come from the sequence, later ones from
//!   PCG32; points from 2^16 on in a replicate use PCG32 alone. Each replicate
//!   mean is unbiased and the replicates are independent, so the spread of
//!   their means is an unbiased estimate of the variance of the pixel mean,
//!   with R - 1 degrees of freedom (Owen 1997; L'Ecuyer & Lemieux 2002), where
//!   the samples' own spread would overestimate it
//!   ([theory](../docs/theory/rendering-equation.md#replicates)).
//!
//! Both kinds turn a 32-bit draw into a float the same way (`unit_f32`), so a
//! routine that takes the 32 bits ([`Sampler::next_u32`],
//! [`Sampler::next_2d_u32`]) and one that takes floats see the same numbers.

use std::sync::LazyLock;

use glam::Vec2;
use rand_core::Rng;
use rand_pcg::Pcg32;
use sobol_burley::parts::{
    Int4, hash, hash_int4, owen_scramble_int4_rev, owen_scramble_rev, sobol_int4_rev,
};

/// Dimensions taken from the Sobol sequence (a multiple of 4).
pub const SOBOL_DIMS: usize = 16;

/// Independent randomisations of the Sobol sampler's point set in every
/// pixel. More replicates give the variance estimate more degrees of freedom
/// (R - 1) and the mean less of the point set's convergence (each replicate
/// holds spp / R points).
pub const REPLICATES: usize = 4;

/// The replicate sample `sample_index` belongs to, and its index in it.
#[inline]
pub fn replicate_of(sample_index: u64) -> (usize, u64) {
    (
        (sample_index % REPLICATES as u64) as usize,
        sample_index / REPLICATES as u64,
    )
}

/// The scene file's `sampler = "independent"|"sobol"` and `--sampler`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    Independent,
    #[default]
    Sobol,
}

impl SamplerKind {
    /// Its name in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Sobol => "sobol",
        }
    }

    /// Whether its samples come in replicates, whose spread (not the
    /// samples') gives the variance of the mean.
    pub fn has_replicates(self) -> bool {
        self == SamplerKind::Sobol
    }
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

/// What all Sobol samples of one pixel share: the hashes `sample_4d` derives
/// from its seed, for the index shuffle and for each set's Owen scramble.
#[derive(Clone, Copy)]
struct SobolPixel {
    shuffle: u32,
    scrambles: [Int4; SOBOL_SETS],
}

impl SobolPixel {
    fn new(seed: u32) -> Self {
        Self {
            shuffle: hash(seed ^ 0x79c68e4a),
            scrambles: std::array::from_fn(|set| {
                hash_int4(
                    Int4::from([seed.wrapping_mul(0x9c8f2d3b); 4])
                        ^ Int4::from([set as u32; 4])
                        ^ Int4::from([0x912f69ba, 0x174f18ab, 0x691e72ca, 0xb40cc1b8]),
                )
            }),
        }
    }
}

/// Sets of four Sobol dimensions drawn per sample.
const SOBOL_SETS: usize = SOBOL_DIMS / 4;

/// The (unscrambled, bit-reversed) Sobol points of the first [`SOBOL_DIMS`]
/// dimensions for every value of each 4-bit digit of a 16-bit sample index:
/// `DIGITS[c][v]` is the point of index v << 4c, read out of `sobol_burley`
/// once. A Sobol point is linear over GF(2) in its index bits, so the point of
/// any index is the XOR of its four digits' rows: four loads per set, where a
/// loop over the set bits would end on a mispredicted jump (their number is
/// data) in nearly every sample.
static DIGITS: LazyLock<[[[Int4; SOBOL_SETS]; 16]; 4]> = LazyLock::new(|| {
    std::array::from_fn(|c| {
        std::array::from_fn(|v| {
            let index = (v as u32) << (4 * c);
            std::array::from_fn(|set| sobol_int4_rev(index.reverse_bits(), set as u32))
        })
    })
});

/// One point of a pixel's Owen-scrambled Sobol sequence: its first
/// [`SOBOL_DIMS`] dimensions as 32-bit fixed-point fractions, each set of four
/// equal (as floats) to `sobol_burley::sample_4d(index, set, seed)`. The crate
/// computes a set by XOR-ing direction vectors over the index bits; here all
/// sets come from [`DIGITS`], and the index shuffle they share is done once.
struct SobolPoint {
    values: [u32; SOBOL_DIMS],
    /// Next dimension; `SOBOL_DIMS` when all are used (or there are none).
    dim: usize,
}

impl SobolPoint {
    const NONE: SobolPoint = SobolPoint {
        values: [0; SOBOL_DIMS],
        dim: SOBOL_DIMS,
    };

    fn new(pixel: &SobolPixel, sample_index: u32) -> Self {
        debug_assert!(sample_index < 1 << 16);
        let index_rev = owen_scramble_rev(sample_index.reverse_bits(), pixel.shuffle);
        // the digits of the (shuffled) index, read off its reversed bits
        let index = (index_rev & 0xffff_0000).reverse_bits() as usize;
        let digits = &*DIGITS;
        let sobol: [Int4; SOBOL_SETS] = std::array::from_fn(|set| {
            digits[0][index & 15][set]
                ^ digits[1][(index >> 4) & 15][set]
                ^ digits[2][(index >> 8) & 15][set]
                ^ digits[3][(index >> 12) & 15][set]
        });
        let mut values = [0; SOBOL_DIMS];
        for ((out, s), scramble) in values.chunks_exact_mut(4).zip(sobol).zip(pixel.scrambles) {
            let v: [u32; 4] = owen_scramble_int4_rev(s, scramble).reverse_bits().into();
            out.copy_from_slice(&v);
        }
        Self { values, dim: 0 }
    }

    #[inline]
    fn next(&mut self) -> Option<u32> {
        let v = *self.values.get(self.dim)?;
        self.dim += 1;
        Some(v)
    }
}

/// Sample indices `[start, end)` of every pixel: a part of a render
/// (`--samples A..B`). Sample `i` draws the same random numbers in every
/// part, so ranges that together cover `[0, N)` are one render of N spp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SampleRange {
    pub start: u32,
    pub end: u32,
}

impl SampleRange {
    /// The largest sample index + 1 a range may reach (the film's sums hold
    /// at most `crate::repro_sum::MAX_TERMS` samples per pixel).
    pub const LIMIT: u32 = (1 << 31) - 1;

    /// `[start, end)`, or why it is not a range of samples.
    pub fn new(start: u32, end: u32) -> Result<Self, String> {
        if start >= end {
            return Err(format!(
                "{start}..{end} is empty (the end must exceed the start)"
            ));
        }
        if end > Self::LIMIT {
            return Err(format!(
                "{start}..{end} ends past the limit of {} samples",
                Self::LIMIT
            ));
        }
        Ok(Self { start, end })
    }

    /// Samples per pixel in the range.
    pub fn len(&self) -> u32 {
        self.end - self.start
    }

    pub fn is_empty(&self) -> bool {
        self.start == self.end
    }
}

impl std::str::FromStr for SampleRange {
    type Err = String;

    /// `A..B`, e.g. `0..1024` (B exclusive, as in Rust).
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s.split_once("..").ok_or_else(|| {
            format!("expected A..B (sample indices A to B-1), e.g. 0..256, got \"{s}\"")
        })?;
        let num = |t: &str, what: &str| {
            t.trim()
                .parse::<u32>()
                .map_err(|_| format!("bad {what} in \"{s}\" (expected a whole number)"))
        };
        Self::new(num(a, "start")?, num(b, "end")?)
    }
}

impl std::fmt::Display for SampleRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

/// The part of a sampler that all samples of one pixel share, computed once
/// per pixel; [`PixelSampler::sample`] starts one sample (as pbrt-v4's
/// `Sampler::StartPixelSample`).
#[derive(Clone, Copy)]
pub struct PixelSampler {
    seed: u64,
    /// The pixel's PCG32 stream.
    stream: u64,
    /// Per replicate, its scrambles.
    sobol: Option<[SobolPixel; REPLICATES]>,
}

impl PixelSampler {
    pub fn new(kind: SamplerKind, seed: u64, pixel: u64) -> Self {
        let sobol = (kind == SamplerKind::Sobol).then(|| {
            let base = mix64(pixel.wrapping_add(mix64(seed ^ 0x5eed)));
            std::array::from_fn(|r| SobolPixel::new(mix64(base ^ r as u64) as u32))
        });
        Self {
            seed,
            stream: mix64(pixel ^ seed.rotate_left(32)),
            sobol,
        }
    }

    /// The sampler of sample `sample_index` of this pixel.
    #[inline]
    pub fn sample(&self, sample_index: u64) -> Sampler {
        let state = mix64(self.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ mix64(sample_index));
        let sobol = match &self.sobol {
            Some(p) => match replicate_of(sample_index) {
                (r, j) if j < (1 << 16) => SobolPoint::new(&p[r], j as u32),
                _ => SobolPoint::NONE,
            },
            None => SobolPoint::NONE,
        };
        Sampler {
            rng: Pcg32::new(state, self.stream),
            sobol,
        }
    }
}

impl Sampler {
    /// The independent sampler for one (pixel, sample) pair.
    #[inline]
    pub fn new(seed: u64, pixel: u64, sample_index: u64) -> Self {
        Self::with_kind(SamplerKind::Independent, seed, pixel, sample_index)
    }

    /// The sampler of the given kind for one (pixel, sample) pair; a render
    /// loop makes the [`PixelSampler`] once per pixel instead.
    #[inline]
    pub(crate) fn with_kind(kind: SamplerKind, seed: u64, pixel: u64, sample_index: u64) -> Self {
        PixelSampler::new(kind, seed, pixel).sample(sample_index)
    }

    /// Next value in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        unit_f32(self.next_u32())
    }

    /// Next value as a 32-bit fixed-point fraction of [0, 1) (the same
    /// dimension `next_1d` would have taken), for discrete choices among many
    /// items, which a 24-bit float resolves too coarsely.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        match self.sobol.next() {
            Some(v) => v,
            None => self.rng.next_u32(),
        }
    }

    /// Next 2-D value in [0, 1)^2.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        Vec2::new(x, self.next_1d())
    }

    /// Next 2-D value as two 32-bit fractions (the dimensions `next_2d` would
    /// have taken), for routines that make discrete choices in two dimensions.
    #[inline]
    pub fn next_2d_u32(&mut self) -> [u32; 2] {
        let x = self.next_u32();
        [x, self.next_u32()]
    }
}

/// A 32-bit fraction of [0, 1) as a float: its 24 high bits, which give every
/// multiple of 2^-24 in [0, 1) exactly.
#[inline]
pub(crate) fn unit_f32(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// Two 32-bit fractions as a point of [0, 1)^2 ([`unit_f32`]).
#[inline]
pub(crate) fn unit_vec2(bits: [u32; 2]) -> Vec2 {
    Vec2::new(unit_f32(bits[0]), unit_f32(bits[1]))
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

    /// `mix64` is SplitMix64's finalizer: SplitMix64's first outputs from
    /// state 0 (Vigna's reference `splitmix64.c`: e220a8397b1dcdaf,
    /// 6e789e6aa1b965f4, 06c45d188009454f) are its values at 1, 2 and 3
    /// times the golden-ratio increment. A weaker mix (a mutant's `&` for
    /// `^`) passes every statistical row but correlates streams.
    #[test]
    fn mix64_is_splitmix64() {
        let g = 0x9e37_79b9_7f4a_7c15u64;
        assert_eq!(mix64(g), 0xe220_a839_7b1d_cdaf);
        assert_eq!(mix64(g.wrapping_mul(2)), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(mix64(g.wrapping_mul(3)), 0x06c4_5d18_8009_454f);
    }

    /// A range holds its samples and reaches the limit exactly: an empty or
    /// too long one is refused, and a valid one is not empty.
    #[test]
    fn ranges_are_non_empty_up_to_the_limit() {
        assert!(!SampleRange::new(3, 4).unwrap().is_empty());
        assert!(SampleRange::new(3, 3).is_err());
        assert_eq!(SampleRange::LIMIT, (1 << 31) - 1);
        assert!(SampleRange::new(0, SampleRange::LIMIT).is_ok());
        assert!(SampleRange::new(0, SampleRange::LIMIT + 1).is_err());
    }

    /// The samples of one pixel are distinct for every seed, 0 and all-ones
    /// included (a seed must not cancel the sample index out of the state):
    /// 4096 samples' first values, as 24-bit fractions, collide about
    /// 4096^2 / 2^25 = 0.5 times by chance, so more than 8 is a fault.
    #[test]
    fn a_pixels_samples_differ_for_every_seed() {
        for seed in [0, 1, 7, u64::MAX] {
            let px = PixelSampler::new(SamplerKind::Independent, seed, 3);
            let mut firsts: Vec<u32> = (0..4096u64)
                .map(|i| (px.sample(i).next_1d() * (1u32 << 24) as f32) as u32)
                .collect();
            firsts.sort_unstable();
            let collisions = firsts.windows(2).filter(|w| w[0] == w[1]).count();
            assert!(collisions <= 8, "seed {seed}: {collisions} collisions");
        }
    }

    /// The sets drawn in one pass are exactly sobol_burley's 4D samples.
    #[test]
    fn sobol_sets_equal_sobol_burley_sample_4d() {
        for index in [0u32, 1, 2, 7, 100, 65535] {
            for seed in [0u32, 1, 0xdead_beef] {
                let mut p = SobolPoint::new(&SobolPixel::new(seed), index);
                for set in 0..SOBOL_DIMS as u32 / 4 {
                    let want = sobol_burley::sample_4d(index, set, seed);
                    let got: Vec<f32> = (0..4)
                        .map(|_| sobol_burley::parts::u32_to_f32_norm(p.next().unwrap()))
                        .collect();
                    assert_eq!(got, want, "index {index} seed {seed} set {set}");
                }
                assert_eq!(p.next(), None);
            }
        }
    }

    /// The 2-D values of the first vertex, in the integrator's order (jitter;
    /// lobe choice, BSDF direction, light choice, light point), are
    /// stratified jointly: 256 samples of a pixel put one point in each of the
    /// 16 x 16 cells, for the BSDF direction (dimensions 3, 4) and the light
    /// point (6, 7). All sets share one index shuffle, so the 16 dimensions
    /// are one Owen-scrambled Sobol sequence and a pair across two sets is as
    /// stratified as the sequence's own projection; the projections differ
    /// (dimensions 4, 5 fill only 128 of these cells).
    #[test]
    fn first_vertex_2d_values_are_stratified() {
        for pixel in 0..8 {
            let ps = PixelSampler::new(SamplerKind::Sobol, 11, pixel);
            let (mut bsdf, mut light) = ([false; 256], [false; 256]);
            let cell = |u: Vec2| (u.y * 16.0) as usize * 16 + (u.x * 16.0) as usize;
            for i in 0..256 {
                let mut s = ps.sample(i * REPLICATES as u64 + pixel % REPLICATES as u64);
                s.next_2d();
                s.next_1d();
                bsdf[cell(s.next_2d())] = true;
                s.next_u32();
                light[cell(unit_vec2(s.next_2d_u32()))] = true;
            }
            for (what, hit) in [("BSDF direction", bsdf), ("light point", light)] {
                let filled = hit.iter().filter(|&&h| h).count();
                assert_eq!(filled, 256, "pixel {pixel}: {what} fills {filled} cells");
            }
        }
    }

    /// The Sobol dimensions of each replicate of one pixel are stratified:
    /// its first 2^k points put exactly one point in each of the 2^k
    /// elementary intervals of a dimension.
    #[test]
    fn sobol_dimensions_are_stratified() {
        let n = 64;
        for r in 0..REPLICATES as u64 {
            for dim in 0..SOBOL_DIMS {
                let mut seen = vec![false; n];
                for i in 0..n as u64 {
                    let v = draw(SamplerKind::Sobol, 99, i * REPLICATES as u64 + r)[dim];
                    seen[(v * n as f32) as usize] = true;
                }
                assert!(seen.iter().all(|&s| s), "replicate {r}, dimension {dim}");
            }
        }
    }

    /// Sample i is point i / R of replicate i mod R, and the replicates are
    /// independent randomisations: the same point of two replicates differs in
    /// every dimension (equal 24-bit values would be a shared scramble; by
    /// chance they occur with probability 2^-24 per dimension).
    #[test]
    fn replicates_interleave_and_differ() {
        assert_eq!(replicate_of(0), (0, 0));
        assert_eq!(replicate_of(REPLICATES as u64 + 1), (1, 1));
        for pixel in 0..16 {
            for point in [0u64, 5] {
                let firsts: Vec<Vec<f32>> = (0..REPLICATES as u64)
                    .map(|r| draw(SamplerKind::Sobol, pixel, point * REPLICATES as u64 + r))
                    .collect();
                for a in 0..REPLICATES {
                    for b in a + 1..REPLICATES {
                        for (d, (x, y)) in firsts[a].iter().zip(&firsts[b]).enumerate() {
                            assert_ne!(x, y, "pixel {pixel} dim {d}");
                        }
                    }
                }
            }
        }
    }
}
