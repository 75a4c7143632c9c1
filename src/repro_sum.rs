//! Reproducible sums of RGB triples: the result's bits do not depend on the
//! order in which the terms were added, nor on how the terms were split into
//! partial sums that are merged later.
//!
//! Floating-point addition is not associative, so a running f64 sum (or a
//! Welford mean, or Chan et al.'s merge of two Welford states) of the same
//! samples gives different last bits when the samples are cut into ranges
//! that are accumulated apart and merged. This sum is the binned
//! ("indexed") summation of Demmel & Nguyen ("Parallel Reproducible
//! Summation", IEEE Trans. Computers 64(7), 2015), in integers: every finite
//! f64 term is cut at fixed bit positions (multiples of `BIN_BITS`, counted
//! from 2^-1074, the smallest f64) into slices, and bin j holds the exact
//! integer sum of every term's slice j. Only the [`BINS`] bins from the one
//! holding the largest term's leading bit downwards are kept: what lies below
//! them is dropped, but a bin's content never depends on when it was dropped,
//! so the kept bins (and so the rounded result) are a function of the set of
//! terms alone. The dropped part is below 2^-64 of the largest term per term.
//! See [render state, why exact sums](../docs/guide/render-state.md#why-exact-sums).
//!
//! Bounds: a slice is below 2^32 and an i64 bin holds 2^31 of them, so a sum
//! takes at most `MAX_TERMS` terms.

use glam::{DVec3, Vec3A};

/// Width of a bin, in bits.
pub(crate) const BIN_BITS: u32 = 32;
/// Bins kept below and including the largest term's top bin.
pub const BINS: usize = 3;
/// Terms one sum may hold (merged sums count all their terms): each bin then
/// stays below 2^63.
pub(crate) const MAX_TERMS: u64 = (1 << 31) - 1;

/// `top` of a sum with no finite non-zero term yet.
const EMPTY: i32 = i32::MIN;

/// Non-finite terms seen, per channel.
const NAN: u8 = 1;
const POS_INF: u8 = 2;
const NEG_INF: u8 = 4;

/// A reproducible sum of RGB triples of f64, each channel with its own
/// window (a channel far dimmer than another keeps its own precision).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReproSum3 {
    /// Per channel, the index of the highest kept bin (bin j holds bits
    /// [32 j, 32 j + 32) above 2^-1074).
    top: [i32; 3],
    /// NaN / +inf / -inf terms seen, per channel.
    special: [u8; 3],
    /// Per channel c, bins `top[c] - BINS + 1 ..= top[c]`, lowest first.
    bins: [[i64; BINS]; 3],
}

impl Default for ReproSum3 {
    fn default() -> Self {
        Self {
            top: [EMPTY; 3],
            special: [0; 3],
            bins: [[0; BINS]; 3],
        }
    }
}

/// A finite non-zero f64 as `mantissa * 2^(pos - 1074)`.
#[inline]
fn split(x: f64) -> (u32, u64) {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as u32;
    let frac = bits & ((1 << 52) - 1);
    if exp == 0 {
        (0, frac)
    } else {
        (exp - 1, frac | 1 << 52)
    }
}

/// `2^k` times `x`, exactly unless the result is subnormal.
fn scale(mut x: f64, mut k: i32) -> f64 {
    let pow2 = |k: i32| f64::from_bits(((k + 1023) as u64) << 52);
    while k > 1000 {
        x *= pow2(1000);
        k -= 1000;
    }
    while k < -1000 {
        x *= pow2(-1000);
        k += 1000;
    }
    x * pow2(k)
}

/// Mantissa and exponent of the three channels of a term, as [`split`] gives
/// them (`mantissa` 0 for a zero or non-finite channel).
type Parts = [(u32, u64); 3];

/// An f32 as `mantissa * 2^(pos - 1074)` (24-bit mantissa), the bits read
/// directly: cheaper than going through f64. Zero gives mantissa 0.
#[inline]
fn split_f32(x: f32) -> (u32, u64) {
    let bits = x.to_bits();
    let exp = (bits >> 23) & 0xff;
    let frac = (bits & 0x7f_ffff) as u64;
    // 2^-149, the smallest f32, is 2^925 units of 2^-1074
    if exp == 0 {
        (925, frac)
    } else {
        (925 + exp - 1, frac | 1 << 23)
    }
}

impl ReproSum3 {
    /// Adds one triple.
    #[inline]
    pub fn add(&mut self, v: DVec3) {
        let mut parts: Parts = [(0, 0); 3];
        for (c, part) in parts.iter_mut().enumerate() {
            let x = v[c];
            if x.is_finite() {
                if x != 0.0 {
                    *part = split(x);
                }
            } else {
                self.note_non_finite(c, x);
            }
        }
        self.add_parts::<3>(&parts, v.to_array().map(|x| x < 0.0));
    }

    fn note_non_finite(&mut self, c: usize, x: f64) {
        self.special[c] |= if x.is_nan() {
            NAN
        } else if x > 0.0 {
            POS_INF
        } else {
            NEG_INF
        };
    }

    /// Adds the terms `(-1)^negative * mantissa * 2^(pos - 1074)`, cut into
    /// `S` slices (`S` = 2 holds a 24-bit mantissa, 3 a 53-bit one).
    #[inline(always)]
    fn add_parts<const S: usize>(&mut self, parts: &Parts, negative: [bool; 3]) {
        for c in 0..3 {
            let (pos, m) = parts[c];
            let wide = (m as u128) << (pos % BIN_BITS);
            let slices: [u32; S] =
                std::array::from_fn(|k| (wide >> (BIN_BITS as usize * k)) as u32);
            let first = (pos / BIN_BITS) as i32;
            let Some(k) = slices.iter().rposition(|s| *s != 0) else {
                continue;
            };
            self.raise(c, first + k as i32);
            let lo = self.top[c] - (BINS as i32 - 1);
            // two's complement negation as a mask: no branch on the sign
            let flip = -(negative[c] as i64);
            for (k, &slice) in slices.iter().enumerate() {
                let idx = (first - lo + k as i32) as u32;
                if idx < BINS as u32 {
                    self.bins[c][idx as usize] += (slice as i64 ^ flip) - flip;
                }
            }
        }
    }

    /// [`Self::add_parts`] for mantissas of at most 24 bits (f32 terms, the
    /// hot path): two slices, in u64.
    #[inline(always)]
    fn add_narrow(&mut self, parts: &Parts, negative: [bool; 3]) {
        for c in 0..3 {
            let (pos, m) = parts[c];
            let wide = m << (pos % BIN_BITS);
            if wide == 0 {
                continue;
            }
            let (low, high) = (wide & 0xffff_ffff, wide >> BIN_BITS);
            let first = (pos / BIN_BITS) as i32;
            self.raise(c, first + (high != 0) as i32);
            let lo = self.top[c] - (BINS as i32 - 1);
            let flip = -(negative[c] as i64);
            let i = (first - lo) as u32;
            if i < BINS as u32 {
                self.bins[c][i as usize] += (low as i64 ^ flip) - flip;
            }
            let i = i.wrapping_add(1);
            if i < BINS as u32 {
                self.bins[c][i as usize] += (high as i64 ^ flip) - flip;
            }
        }
    }

    /// [`Self::add_parts`] for the squares of f32 terms (mantissas of at
    /// most 48 bits, never negative, the other hot path): three slices,
    /// without a search for the top one.
    #[inline(always)]
    fn add_squares(&mut self, parts: &Parts) {
        for (c, &(pos, m)) in parts.iter().enumerate() {
            let wide = (m as u128) << (pos % BIN_BITS);
            if wide == 0 {
                continue;
            }
            let slices = [
                wide as u32 as i64,
                (wide >> BIN_BITS) as u32 as i64,
                (wide >> (2 * BIN_BITS)) as i64,
            ];
            let first = (pos / BIN_BITS) as i32;
            let top = 2 - (slices[2] == 0) as i32 - (slices[2] == 0 && slices[1] == 0) as i32;
            self.raise(c, first + top);
            let lo = self.top[c] - (BINS as i32 - 1);
            for (k, slice) in slices.into_iter().enumerate() {
                let i = (first - lo + k as i32) as u32;
                if i < BINS as u32 {
                    self.bins[c][i as usize] += slice;
                }
            }
        }
    }

    /// Adds an f32 triple, and to `squares` its square.
    #[inline(always)]
    pub(crate) fn add_f32(&mut self, v: Vec3A, squares: Option<&mut ReproSum3>) {
        let a = v.to_array();
        let mut parts: Parts = [(0, 0); 3];
        for c in 0..3 {
            if a[c].is_finite() {
                parts[c] = split_f32(a[c]);
            } else {
                self.note_non_finite(c, a[c] as f64);
            }
        }
        self.add_narrow(&parts, a.map(|x| x < 0.0));
        if let Some(sq) = squares {
            // x^2 = m^2 2^(2 (pos - 1074)): exact, a 48-bit mantissa
            let sq_parts = parts.map(|(pos, m)| {
                if m == 0 {
                    (0, 0)
                } else {
                    (2 * pos - 1074, m * m)
                }
            });
            for (c, x) in a.iter().enumerate() {
                if !x.is_finite() {
                    sq.note_non_finite(c, (x * x) as f64);
                }
            }
            sq.add_squares(&sq_parts);
        }
    }

    /// Moves channel `c`'s window up so that its highest bin is `top` (no-op
    /// if it is already there or higher): the bins that fall out are dropped.
    #[inline]
    fn raise(&mut self, c: usize, top: i32) {
        if top <= self.top[c] {
            return;
        }
        let d = if self.top[c] == EMPTY {
            BINS
        } else {
            ((top - self.top[c]) as usize).min(BINS)
        };
        let ch = &mut self.bins[c];
        ch.copy_within(d.., 0);
        ch[BINS - d..].fill(0);
        self.top[c] = top;
    }

    /// Adds another sum's terms (the merge of two partial sums).
    pub fn merge(&mut self, other: &Self) {
        for c in 0..3 {
            self.special[c] |= other.special[c];
            if other.top[c] == EMPTY {
                continue;
            }
            self.raise(c, other.top[c]);
            let shift = self.top[c] - other.top[c];
            for i in 0..BINS {
                let idx = i as i32 - shift;
                if idx >= 0 {
                    self.bins[c][idx as usize] += other.bins[c][i];
                }
            }
        }
    }

    /// The sum of channel `c` as an unevaluated pair `hi + lo` (106 bits),
    /// or the non-finite value its non-finite terms sum to.
    pub(crate) fn channel_pair(&self, c: usize) -> (f64, f64) {
        let s = self.special[c];
        if s != 0 {
            let v = if s & NAN != 0 || s == POS_INF | NEG_INF {
                f64::NAN
            } else if s == POS_INF {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
            return (v, 0.0);
        }
        if self.top[c] == EMPTY {
            return (0.0, 0.0);
        }
        // |bin| < 2^63 - 2^32, so the total stays below 2^127 - 2^95
        let b = &self.bins[c];
        let v = b[0] as i128 + ((b[1] as i128) << 32) + ((b[2] as i128) << 64);
        let hi = v as f64;
        let lo = (v - hi as i128) as f64;
        let k = (self.top[c] - (BINS as i32 - 1)) * BIN_BITS as i32 - 1074;
        (scale(hi, k), scale(lo, k))
    }

    /// The sum, rounded once to f64 per channel.
    pub fn value(&self) -> DVec3 {
        DVec3::from_array(std::array::from_fn(|c| {
            let (hi, lo) = self.channel_pair(c);
            hi + lo
        }))
    }

    /// The raw state, for serialization: (top, special, bins).
    pub(crate) fn to_parts(self) -> ([i32; 3], [u8; 3], [[i64; BINS]; 3]) {
        (self.top, self.special, self.bins)
    }

    /// A sum from [`Self::to_parts`], or why the parts cannot be one.
    pub(crate) fn from_parts(
        top: [i32; 3],
        special: [u8; 3],
        bins: [[i64; BINS]; 3],
    ) -> Result<Self, String> {
        let bound = (MAX_TERMS as i64) << 32;
        for c in 0..3 {
            // the f64 range has bins 0 ..= 2097 / 32
            let t = top[c];
            if t != EMPTY && !(0..=(2098 / BIN_BITS as i32)).contains(&t) {
                return Err(format!("bin index {t} is out of range"));
            }
            if special[c] & !(NAN | POS_INF | NEG_INF) != 0 {
                return Err("unknown non-finite flags".into());
            }
            if bins[c].iter().any(|b| b.unsigned_abs() > bound as u64)
                || (t == EMPTY && bins[c].iter().any(|b| *b != 0))
            {
                return Err("a bin is out of range".into());
            }
        }
        Ok(Self { top, special, bins })
    }
}

/// Fractional bits of a [`FixedSum3`]'s terms.
pub(crate) const FIXED_FRACTION_BITS: i32 = 28;
/// Largest magnitude a [`FixedSum3`] term may have: with `MAX_TERMS` terms
/// of at most 2^32 units each, a sum stays below 2^63.
pub const FIXED_LIMIT: f32 = 16.0;

/// Fixed-point sums of RGB triples whose channels are bounded by
/// [`FIXED_LIMIT`]: each term is rounded to a multiple of 2^-28 and the
/// integers are summed, so the sum is exact and independent of order and
/// splits like a [`ReproSum3`]'s, at a fraction of its cost and memory. It
/// holds the first-hit AOVs (albedo, normal), bounded quantities for which
/// an absolute accuracy of 2^-29 per term is far below what they are used
/// for. A term outside the bound, or NaN, makes the sum unknown (NaN)
/// rather than clipped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FixedSum3 {
    units: [i64; 3],
    out_of_range: bool,
}

impl FixedSum3 {
    const SCALE: f32 = (1u32 << FIXED_FRACTION_BITS) as f32;

    /// Adds one triple.
    #[inline]
    pub fn add(&mut self, v: Vec3A) {
        // a power-of-two scale is exact; round() is exact in f32 too, and a
        // product of magnitude >= 2^23 is already an integer
        let scaled = v * Self::SCALE;
        let bound = Vec3A::splat(FIXED_LIMIT * Self::SCALE);
        // NaN compares false, so it is out of range
        self.out_of_range |= !scaled.abs().cmple(bound).all();
        let units = scaled.round();
        for c in 0..3 {
            // saturating casts: an out-of-range term cannot overflow the sum
            self.units[c] = self.units[c].wrapping_add(units[c] as i64);
        }
    }

    /// Adds another sum's terms.
    pub fn merge(&mut self, other: &Self) {
        for c in 0..3 {
            self.units[c] = self.units[c].wrapping_add(other.units[c]);
        }
        self.out_of_range |= other.out_of_range;
    }

    /// The sum (NaN if a term was out of range or NaN).
    pub fn value(&self) -> DVec3 {
        if self.out_of_range {
            return DVec3::NAN;
        }
        let unit = scale(1.0, -FIXED_FRACTION_BITS);
        DVec3::from_array(self.units.map(|u| u as f64 * unit))
    }

    /// The sum of exact sums `s` of bounded terms, each channel rounded to
    /// the nearest unit (a [`ReproSum3`] AOV sum of render-state version 4,
    /// within a unit per term of what adding its terms would give).
    pub(crate) fn from_sum(s: &ReproSum3) -> Self {
        let v = s.value() * scale(1.0, FIXED_FRACTION_BITS);
        let bound = (MAX_TERMS as f64) * (FIXED_LIMIT as f64) * scale(1.0, FIXED_FRACTION_BITS);
        Self {
            units: v.to_array().map(|x| x.round() as i64),
            out_of_range: !v.abs().cmple(DVec3::splat(bound)).all(),
        }
    }

    /// The raw state, for serialization: (units, out of range).
    pub(crate) fn to_parts(self) -> ([i64; 3], bool) {
        (self.units, self.out_of_range)
    }

    /// A sum from [`Self::to_parts`], or why the parts cannot be one.
    pub(crate) fn from_parts(units: [i64; 3], out_of_range: bool) -> Result<Self, String> {
        let bound = (MAX_TERMS as i64) << 32;
        if !out_of_range && units.iter().any(|u| u.unsigned_abs() > bound as u64) {
            return Err("a fixed-point sum is out of range".into());
        }
        Ok(Self {
            units,
            out_of_range,
        })
    }
}

/// Running moments of an RGB quantity: reproducible sums of the samples and
/// of their squares. Its mean and sum of squared deviations are computed
/// from them in double-double arithmetic, so the cancellation in
/// `sum x^2 - (sum x)^2 / n` costs nothing visible in f64.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReproMoments3 {
    pub sum: ReproSum3,
    pub squares: ReproSum3,
}

/// `a * b` as an exact pair (`fma` gives the rounding error).
#[inline]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// `a + b` as an exact pair (Knuth's TwoSum).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

impl ReproMoments3 {
    /// Adds one sample (its square is exact in f64).
    #[inline]
    pub fn add(&mut self, x: Vec3A) {
        self.sum.add_f32(x, Some(&mut self.squares));
    }

    pub fn merge(&mut self, other: &Self) {
        self.sum.merge(&other.sum);
        self.squares.merge(&other.squares);
    }

    /// Mean of `n` samples (zero when there are none).
    pub fn mean(&self, n: u32) -> DVec3 {
        if n == 0 {
            return DVec3::ZERO;
        }
        self.sum.value() / n as f64
    }

    /// Sum of squared deviations from the mean, `sum x^2 - (sum x)^2 / n`
    /// (Welford's M2), never negative; NaN when a sum is not finite.
    pub fn m2(&self, n: u32) -> DVec3 {
        if n == 0 {
            return DVec3::ZERO;
        }
        let n = n as f64;
        DVec3::from_array(std::array::from_fn(|c| {
            let (sh, sl) = self.sum.channel_pair(c);
            let (qh, ql) = self.squares.channel_pair(c);
            if !(sh.is_finite() && qh.is_finite()) {
                return f64::NAN;
            }
            // (sh + sl)^2 / n in double-double
            let (p, e) = two_prod(sh, sh);
            let e = e + 2.0 * sh * sl;
            let q1 = p / n;
            let q2 = ((-q1).mul_add(n, p) + e) / n;
            let (s, t) = two_sum(qh, -q1);
            let m2 = s + (t + ql - q2);
            // below the double-double's rounding error of sum x^2 it is zero
            // (all samples equal), not a tiny positive or negative number
            if m2 <= qh * scale(1.0, -100) { 0.0 } else { m2 }
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Terms of mixed magnitudes and signs (a firefly among small values).
    fn terms() -> Vec<DVec3> {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        (0..2000)
            .map(|i| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (s >> 40) as f32 / (1u64 << 24) as f32;
                let big = if i % 397 == 0 { 1e7 } else { 1.0 };
                DVec3::new(
                    (u * big) as f64,
                    (u * 1e-30) as f64,
                    ((u - 0.5) * 3.0) as f64,
                )
            })
            .collect()
    }

    #[test]
    fn order_and_splits_do_not_change_the_bits() {
        let t = terms();
        let mut forward = ReproSum3::default();
        t.iter().for_each(|v| forward.add(*v));
        let mut backward = ReproSum3::default();
        t.iter().rev().for_each(|v| backward.add(*v));
        assert_eq!(forward, backward);
        for cut in [1, 7, 396, 397, 1999] {
            let (mut a, mut b) = (ReproSum3::default(), ReproSum3::default());
            t[..cut].iter().for_each(|v| a.add(*v));
            t[cut..].iter().for_each(|v| b.add(*v));
            let mut ab = a;
            ab.merge(&b);
            let mut ba = b;
            ba.merge(&a);
            assert_eq!(ab, forward, "cut at {cut}");
            assert_eq!(ba, forward, "cut at {cut}, merged the other way");
        }
    }

    #[test]
    fn the_sum_is_accurate() {
        let t = terms();
        let mut s = ReproSum3::default();
        t.iter().for_each(|v| s.add(*v));
        // reference: sum in f64 with Neumaier compensation, then compare
        for c in 0..3 {
            let (mut sum, mut comp) = (0.0f64, 0.0f64);
            for v in &t {
                let x = v[c];
                let u = sum + x;
                comp += if sum.abs() >= x.abs() {
                    (sum - u) + x
                } else {
                    (x - u) + sum
                };
                sum = u;
            }
            let want = sum + comp;
            let got = s.value()[c];
            assert!(
                (got - want).abs() <= want.abs() * 1e-15,
                "channel {c}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn exact_for_representable_sums() {
        let mut s = ReproSum3::default();
        for _ in 0..1000 {
            s.add(DVec3::new(0.5, -0.25, 3.0));
        }
        assert_eq!(s.value(), DVec3::new(500.0, -250.0, 3000.0));
        let mut m = ReproMoments3::default();
        for _ in 0..10 {
            m.add(Vec3A::splat(0.1));
        }
        assert_eq!(m.m2(10), DVec3::ZERO);
        assert_eq!(m.mean(10), DVec3::splat(0.1f32 as f64));
    }

    #[test]
    fn moments_match_two_pass_statistics() {
        let xs = [1.0f32, 4.0, 2.5, 8.0, -3.0];
        let mut m = ReproMoments3::default();
        xs.iter().for_each(|&x| m.add(Vec3A::splat(x)));
        let mean = xs.iter().map(|&x| x as f64).sum::<f64>() / 5.0;
        let m2 = xs.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>();
        assert_eq!(m.mean(5).x, mean);
        assert!((m.m2(5).y - m2).abs() <= m2 * 1e-15);
        // a large mean with a small spread: no cancellation
        let mut m = ReproMoments3::default();
        for i in 0..100 {
            m.add(Vec3A::splat(1e4 + (i % 2) as f32 * 2f32.powi(-10)));
        }
        let want = 100.0 * 0.25 * 2f64.powi(-20);
        assert!(
            (m.m2(100).z - want).abs() <= want * 1e-12,
            "{}",
            m.m2(100).z
        );
    }

    #[test]
    fn non_finite_terms_propagate() {
        let mut s = ReproSum3::default();
        s.add(DVec3::new(1.0, 2.0, 3.0));
        s.add(DVec3::new(f64::INFINITY, f64::NAN, f64::NEG_INFINITY));
        let v = s.value();
        assert!(v.x == f64::INFINITY && v.y.is_nan() && v.z == f64::NEG_INFINITY);
        let mut t = ReproSum3::default();
        t.add(DVec3::new(f64::NEG_INFINITY, 0.0, 0.0));
        s.merge(&t);
        assert!(s.value().x.is_nan(), "+inf and -inf sum to NaN");
    }

    /// The f32 hot path (two slices for a term, three for its square, no
    /// search for the top one) leaves the state of the f64 path (53-bit
    /// mantissas, a searched top slice), sums and squares alike, over
    /// zeros, subnormals, signs, fireflies and non-finite terms.
    #[test]
    fn the_f32_path_adds_what_the_f64_path_adds() {
        let mut s = 0x243f_6a88_85a3_08d3u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let (mut want, mut want_sq) = (ReproSum3::default(), ReproSum3::default());
        let (mut got, mut got_sq) = (ReproSum3::default(), ReproSum3::default());
        for k in 0..3000 {
            let u = (next() >> 40) as f32 / (1u64 << 24) as f32;
            let x = match k % 13 {
                0 => 0.0,
                1 => f32::from_bits(1 + (next() % 5000) as u32), // subnormal
                2 => -u * 3e4,                                   // a negative firefly
                3 if k % 5 == 0 => f32::NAN,
                4 if k % 7 == 0 => f32::INFINITY,
                5 => u * 1e-30,
                _ => u - 0.25,
            };
            let t = Vec3A::new(x, u * 2.0, -(u * u) * 1e10);
            let d = t.as_dvec3();
            want.add(d);
            want_sq.add(d * d);
            got.add_f32(t, Some(&mut got_sq));
            if k % 499 == 0 || k == 2999 {
                assert_eq!(got, want, "after {k} terms");
                assert_eq!(got_sq, want_sq, "squares after {k} terms");
            }
        }
        // subnormals alone: squares of few bits, whose top slice is the first
        let (mut want_sq, mut got_sq) = (ReproSum3::default(), ReproSum3::default());
        let mut got = ReproSum3::default();
        for m in [1u32, 3, 0xffff, 0x1_0000, 0x7f_ffff] {
            let x = f32::from_bits(m);
            want_sq.add(DVec3::splat(x as f64 * x as f64));
            got.add_f32(Vec3A::splat(x), Some(&mut got_sq));
            assert_eq!(got_sq, want_sq, "squares of subnormals up to {m:#x}");
        }
    }

    /// Fixed-point sums: exact for terms on the 2^-28 grid, independent of
    /// order and splits, a unit of rounding per term otherwise, and unknown
    /// (NaN) after a term outside the bound.
    #[test]
    fn fixed_sums_are_exact_and_order_free() {
        let t = terms();
        let bounded: Vec<Vec3A> = t
            .iter()
            .map(|v| Vec3A::new(v.z as f32, (v.x / 1e7) as f32, -v.z as f32 * 0.1))
            .collect();
        let mut forward = FixedSum3::default();
        bounded.iter().for_each(|v| forward.add(*v));
        let mut backward = FixedSum3::default();
        bounded.iter().rev().for_each(|v| backward.add(*v));
        assert_eq!(forward, backward);
        let (mut a, mut b) = (FixedSum3::default(), FixedSum3::default());
        bounded[..397].iter().for_each(|v| a.add(*v));
        bounded[397..].iter().for_each(|v| b.add(*v));
        b.merge(&a);
        assert_eq!(b, forward);
        for c in 0..3 {
            let want: f64 = bounded.iter().map(|v| v[c] as f64).sum();
            let units = bounded.len() as f64 * scale(1.0, -FIXED_FRACTION_BITS - 1);
            assert!(
                (forward.value()[c] - want).abs() <= units,
                "channel {c}: {} vs {want}",
                forward.value()[c]
            );
        }
        let mut s = FixedSum3::default();
        for _ in 0..1000 {
            s.add(Vec3A::new(0.5, -0.25, 15.0));
        }
        assert_eq!(s.value(), DVec3::new(500.0, -250.0, 15000.0));
        let (parts, flag) = s.to_parts();
        assert_eq!(FixedSum3::from_parts(parts, flag), Ok(s));
        assert!(FixedSum3::from_parts([i64::MAX, 0, 0], false).is_err());
        let mut f = ReproSum3::default();
        (0..1000).for_each(|_| f.add(DVec3::new(0.5, -0.25, 15.0)));
        assert_eq!(FixedSum3::from_sum(&f), s);
        s.add(Vec3A::new(0.0, f32::NAN, 0.0));
        assert!(s.value().is_nan());
        let mut big = FixedSum3::default();
        big.add(Vec3A::new(16.5, 0.0, 0.0));
        assert!(big.value().x.is_nan());
    }

    #[test]
    fn parts_round_trip_and_reject_nonsense() {
        let mut s = ReproSum3::default();
        terms().iter().for_each(|v| s.add(*v));
        let (top, special, bins) = s.to_parts();
        assert_eq!(ReproSum3::from_parts(top, special, bins), Ok(s));
        assert!(ReproSum3::from_parts([9999, 0, 0], special, bins).is_err());
        assert!(ReproSum3::from_parts(top, [8, 0, 0], bins).is_err());
        assert!(ReproSum3::from_parts(top, special, [[i64::MAX; BINS]; 3]).is_err());
    }
}
