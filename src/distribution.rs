//! Discrete distributions for importance sampling: a piecewise-constant 1D
//! distribution, Walker's alias table, and the 2D distribution of
//! environment maps (pbrt-v4 `PiecewiseConstant1D`/`2D`, `AliasTable`).
//!
//! All three choose from uniform 32-bit integers, not from floats: a float in
//! [0, 1) is a multiple of 2^-24, so a bin narrower than 2^-24 would be chosen
//! never or a whole float step too often, and the estimator would divide by a
//! probability that is not the frequency of the choice. Each distribution
//! reports as a bin's probability the share of the 2^32 integers that choose
//! it, so choice and pmf agree to f32 rounding
//! ([docs/theory/environment-sampling.md](../docs/theory/environment-sampling.md#choosing-a-texel-from-32-bits)).

use glam::Vec2;

use crate::warp::ONE_MINUS_EPSILON;

/// 2^32: the number of values of a 32-bit sample.
const U32_VALUES: f64 = 4_294_967_296.0;

/// A piecewise-constant distribution over n bins, for the rows and columns of
/// environment maps and for placing points on emitters by area. Bin i is
/// chosen by the u in [bounds_i, bounds_i+1) of the 2^32 values of a 32-bit
/// sample: bounds_i = (positive bins before i) + round((2^32 - positive bins)
/// cdf_i), so a bin of positive weight keeps at least one value, however
/// small its weight, and a bin of weight zero none.
///
/// A guide table (the cutpoint method of Chen and Asau, 1974) starts the
/// search: for each value of the top bits of u, the bins that u can fall in,
/// so a draw searches a bin or two instead of log2(n), and chooses the same
/// bin as a search of all the bounds would.
#[derive(Debug, Clone)]
pub(crate) struct Distribution1D {
    /// n + 1 entries from 0 to 2^32.
    bounds: Vec<u64>,
    /// 2^k + 1 entries: `guide[g]` is the bin holding u = g 2^(32 - k), and
    /// `guide[2^k]` the last bin.
    guide: Vec<u32>,
    /// 32 - k.
    guide_shift: u32,
    /// The share of the 2^32 values that choose each bin (the frequency of the
    /// choice), as an f32: sampling reads it at every draw.
    pmf: Vec<f32>,
    /// Sum of the weights.
    total: f64,
}

/// A bin drawn by [`Distribution1D::sample`]: which one, its probability,
/// and where the sample fell among the values that choose it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BinSample {
    pub index: usize,
    pub pmf: f32,
    /// The sample's rank among the `count` values of u that choose the bin.
    pub(crate) rank: u64,
    pub count: u64,
}

impl BinSample {
    /// A position in [0, 1) inside the bin: the centre of the sample's
    /// 1/count stratum.
    #[inline]
    pub fn offset(&self) -> f32 {
        (((self.rank as f64 + 0.5) / self.count as f64) as f32).min(ONE_MINUS_EPSILON)
    }
}

impl Distribution1D {
    /// `None` when there are no bins or all weights are zero.
    pub fn new(weights: &[f32]) -> Option<Self> {
        let total: f64 = weights.iter().map(|&w| w.max(0.0) as f64).sum();
        if !(total > 0.0) {
            return None;
        }
        let positive = weights.iter().filter(|&&w| w > 0.0).count() as u64;
        let spread = U32_VALUES - positive as f64;
        let mut bounds = Vec::with_capacity(weights.len() + 1);
        let (mut cum, mut before) = (0.0f64, 0u64);
        bounds.push(0);
        for &w in weights {
            debug_assert!(w >= 0.0 && w.is_finite());
            cum += w.max(0.0) as f64;
            before += (w > 0.0) as u64;
            // cum == total after the last bin: the last bound is 2^32 exactly
            bounds.push(before + (spread * (cum / total)).round() as u64);
        }
        let pmf = bounds
            .windows(2)
            .map(|b| ((b[1] - b[0]) as f64 / U32_VALUES) as f32)
            .collect();
        // 2^k <= n guide entries: about one bin per entry
        let k = weights.len().ilog2().min(16);
        let guide_shift = 32 - k;
        let guide = (0..=1u64 << k)
            .map(|g| {
                let u = g << guide_shift;
                (bounds[..weights.len()].partition_point(|&b| b <= u) - 1) as u32
            })
            .collect();
        Some(Self {
            bounds,
            guide,
            guide_shift,
            pmf,
            total,
        })
    }

    /// Sum of all weights.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// Probability of choosing bin `i`: the share of the 32-bit samples that
    /// choose it.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf[i]
    }

    /// Chooses a bin with probability proportional to its weight, from a
    /// uniform 32-bit sample `u`.
    #[inline]
    pub fn sample(&self, u: u32) -> BinSample {
        // the last bin whose lower bound is <= u, between the bins that hold
        // the two guide points around u
        let u = u as u64;
        let g = (u >> self.guide_shift) as usize;
        let (lo, hi) = (self.guide[g] as usize, self.guide[g + 1] as usize);
        let index = lo + self.bounds[lo + 1..=hi].partition_point(|&b| b <= u);
        BinSample {
            index,
            pmf: self.pmf[index],
            rank: u - self.bounds[index],
            count: self.bounds[index + 1] - self.bounds[index],
        }
    }
}

/// Walker's alias method (Walker 1977, with Vose's 1991 construction), as
/// pbrt-v4's `AliasTable`: picks bin i with probability w_i / sum w in O(1),
/// one bin read and one comparison, where inverting a CDF reads log2(n)
/// dependent entries (with 32k emissive triangles, a sixth of the render time).
///
/// The choice is made from a uniform 32-bit integer u, not from a float in
/// [0, 1): of a 24-bit float, picking one of n bins leaves 24 - log2(n) bits
/// for the alias coin (9 with 32k lights), so the selection frequencies would
/// differ from the pmf the estimator divides by, a small bias. Here the bin is
/// the high word of u * n and the coin compares its low word with `q`. The
/// pmf each bin reports is the frequency this realizes, counted exactly over
/// all 2^32 values of u, so sampling and pmf agree to f32 rounding; it differs
/// from w_i / sum w by at most about n 2^-32 relative (8e-6 with 32k bins).
/// A positive weight keeps a positive share, however small.
#[derive(Debug, Clone)]
pub(crate) struct AliasTable {
    bins: Vec<AliasBin>,
}

#[derive(Debug, Clone, Copy)]
struct AliasBin {
    /// The share of the bin's slot that keeps the bin, as a fraction of 2^32
    /// (2^32 = all of it).
    q: u64,
    alias: u32,
    pmf: f32,
}

impl AliasTable {
    /// `None` when there are no bins or all weights are zero.
    pub fn new(weights: &[f32]) -> Option<Self> {
        let total: f64 = weights.iter().map(|&w| w.max(0.0) as f64).sum();
        if !(total > 0.0) {
            return None;
        }
        let n = weights.len();
        let pmf: Vec<f64> = weights.iter().map(|&w| w.max(0.0) as f64 / total).collect();
        // each bin holds 1/n of the mass: its own share (q) and the rest from its alias
        let mut scaled: Vec<f64> = pmf.iter().map(|p| p * n as f64).collect();
        let (mut under, mut over): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        let mut bins: Vec<AliasBin> = (0..n)
            .map(|i| AliasBin {
                q: 1 << 32,
                alias: i as u32,
                pmf: 0.0, // the realized frequency, counted below
            })
            .collect();
        while let (Some(&small), Some(&large)) = (under.last(), over.last()) {
            under.pop();
            over.pop();
            let q = (scaled[small] * 2f64.powi(32)).round() as u64;
            bins[small].q = if scaled[small] > 0.0 { q.max(1) } else { 0 };
            bins[small].alias = large as u32;
            scaled[large] -= 1.0 - scaled[small];
            if scaled[large] < 1.0 {
                under.push(large);
            } else {
                over.push(large);
            }
        }
        // what is left is 1 up to rounding, and keeps q = 2^32
        let mut mass = vec![0u64; n];
        for (k, b) in bins.iter().enumerate() {
            let (size, own) = slot_counts(k as u64, n as u64, b.q);
            mass[k] += own;
            mass[b.alias as usize] += size - own;
        }
        for (b, m) in bins.iter_mut().zip(mass) {
            b.pmf = (m as f64 / 2f64.powi(32)) as f32;
        }
        Some(Self { bins })
    }

    /// Probability of choosing bin `i`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.bins[i].pmf
    }

    /// Chooses a bin with probability proportional to its weight, from a
    /// uniform 32-bit integer: the bin and its probability.
    #[inline]
    pub(crate) fn pick(&self, u: u32) -> (usize, f32) {
        let scaled = u as u64 * self.bins.len() as u64;
        let bin = self.bins[(scaled >> 32) as usize];
        let i = if (scaled & 0xffff_ffff) < bin.q {
            (scaled >> 32) as usize
        } else {
            bin.alias as usize
        };
        (i, self.bins[i].pmf)
    }
}

/// Of the u in [0, 2^32) whose `u * n` has high word `k` (bin k's slot), how
/// many there are and how many have a low word below `q`: the low words run
/// r0, r0 + n, r0 + 2n, ... from r0 = (first u) * n - k 2^32.
fn slot_counts(k: u64, n: u64, q: u64) -> (u64, u64) {
    let lo = (k << 32).div_ceil(n);
    let hi = ((k + 1) << 32).div_ceil(n);
    let r0 = lo * n - (k << 32);
    let own = if q > r0 { (q - r0).div_ceil(n) } else { 0 };
    (hi - lo, own.min(hi - lo))
}

/// A piecewise-constant distribution over the cells of a width x height grid
/// (pbrt-v4 `PiecewiseConstant2D`): a marginal distribution over rows and one
/// conditional distribution over the columns of each row. Used to importance
/// sample environment maps.
#[derive(Debug, Clone)]
pub(crate) struct Distribution2D {
    rows: Distribution1D,
    /// Per row; `None` for rows whose weights are all zero (never chosen).
    columns: Vec<Option<Distribution1D>>,
}

/// A cell drawn by [`Distribution2D::sample`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellSample {
    pub column: usize,
    pub row: usize,
    /// Probability of this cell.
    pub pmf: f32,
    /// Position inside the cell, in [0, 1)^2 (x along the row).
    pub offset: Vec2,
}

impl Distribution2D {
    /// `weights` row-major, `width` per row. `None` if every weight is zero.
    pub fn new(weights: &[f32], width: usize) -> Option<Self> {
        if width == 0 || weights.is_empty() || !weights.len().is_multiple_of(width) {
            return None;
        }
        let columns: Vec<Option<Distribution1D>> = weights
            .chunks_exact(width)
            .map(Distribution1D::new)
            .collect();
        let row_sums: Vec<f32> = columns
            .iter()
            .map(|c| c.as_ref().map_or(0.0, |d| d.total() as f32))
            .collect();
        let rows = Distribution1D::new(&row_sums)?;
        Some(Self { rows, columns })
    }

    /// Draws a cell with probability proportional to its weight: the row from
    /// the 32 bits of `u[1]`, then the column from those of `u[0]`. The
    /// position inside the cell is the canonical multi-jittered arrangement
    /// (Chiu, Shirley and Wang 1994) of the cell's n_c x n_r pairs of samples
    /// (n_c, n_r: the counts of values that choose the column and the row):
    /// x = (r_c + (r_r + 1/2) / n_r) / n_c, and y likewise with the roles
    /// swapped, so each coordinate alone takes n_c n_r evenly spaced values,
    /// one per pair, and a cell that few samples choose still gets positions
    /// spread over all of it.
    #[inline]
    pub fn sample(&self, u: [u32; 2]) -> CellSample {
        let row = self.rows.sample(u[1]);
        // a row with positive probability always has a column distribution
        let column = self.columns[row.index]
            .as_ref()
            .expect("rows with zero weight are never chosen")
            .sample(u[0]);
        let jitter = |a: &BinSample, b: &BinSample| {
            let x = (a.rank as f64 + (b.rank as f64 + 0.5) / b.count as f64) / a.count as f64;
            (x as f32).min(ONE_MINUS_EPSILON)
        };
        CellSample {
            column: column.index,
            row: row.index,
            pmf: row.pmf * column.pmf,
            offset: Vec2::new(jitter(&column, &row), jitter(&row, &column)),
        }
    }

    /// Probability of the cell (column, row): the frequency with which
    /// [`Distribution2D::sample`] chooses it, to f32 rounding.
    #[inline]
    pub fn pmf(&self, column: usize, row: usize) -> f32 {
        match &self.columns[row] {
            None => 0.0,
            Some(c) => self.rows.pmf(row) * c.pmf(column),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lowest u whose bin is >= `bin` (2^32 if there is none), by
    /// bisection on `sample`, which is monotone in u: the values that choose
    /// bin i are exactly [lowest(i), lowest(i + 1)), counted without
    /// trusting the table's bounds.
    fn lowest_u(d: &Distribution1D, bin: usize) -> u64 {
        let (mut lo, mut hi) = (0u64, 1u64 << 32);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if d.sample(mid as u32).index >= bin {
                hi = mid
            } else {
                lo = mid + 1
            }
        }
        lo
    }

    /// The share of the 2^32 values of u that choose each bin, counted.
    fn realised_counts(d: &Distribution1D) -> Vec<u64> {
        let lows: Vec<u64> = (0..=d.pmf.len()).map(|i| lowest_u(d, i)).collect();
        lows.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// The issue #15 row: 4096 texels, four of weight 1e6 and the rest 0.01,
    /// each dim one with probability 2.5e-9, 0.04 of a 24-bit float step (a
    /// float u drew 171 of them 24 times too often and the other 3,921
    /// never). From 32 bits every bin is chosen by the share of u its pmf
    /// reports, counted exactly, and that share is its weight's to within one
    /// of the 2^32 values (the rounding of its bounds) and the one value each
    /// positive bin is guaranteed.
    #[test]
    fn distribution_1d_frequencies_are_its_pmf_for_tiny_bins() {
        let mut w = vec![0.01f32; 4096];
        for k in [100, 1500, 2900, 4000] {
            w[k] = 1e6;
        }
        w[7] = 0.0;
        let d = Distribution1D::new(&w).unwrap();
        let total: f64 = w.iter().map(|&x| x as f64).sum();
        let counts = realised_counts(&d);
        assert_eq!(counts.iter().sum::<u64>(), 1 << 32);
        let mut pmf_sum = 0.0f64;
        for (i, &c) in counts.iter().enumerate() {
            let freq = c as f64 / U32_VALUES;
            assert!(
                (d.pmf(i) as f64 - freq).abs() <= 6e-8 * freq,
                "bin {i}: chosen by {c} values of u, pmf {:e}",
                d.pmf(i)
            );
            let ideal = w[i] as f64 / total * U32_VALUES;
            assert!(
                (c as f64 - ideal).abs() <= 2.0 + 4095.0 * w[i] as f64 / total,
                "bin {i}: {c} values, weight share {ideal:.2}"
            );
            assert_eq!(c == 0, w[i] == 0.0, "bin {i}: {c} values");
            pmf_sum += d.pmf(i) as f64;
        }
        assert!((pmf_sum - 1.0).abs() < 1e-6, "pmfs sum to {pmf_sum}");
        // and the sampled bin reports the same pmf
        for u in [0u32, 1, 12345, 1 << 31, u32::MAX] {
            let b = d.sample(u);
            assert_eq!(b.pmf, d.pmf(b.index));
            assert!(b.rank < b.count);
        }
    }

    #[test]
    fn distribution_1d_pmf_and_inverse() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]).unwrap();
        assert!(
            (d.pmf(0) - 0.25).abs() < 1e-6 && d.pmf(1) == 0.0 && (d.pmf(2) - 0.75).abs() < 1e-6
        );
        let at = |x: f64| d.sample((x * U32_VALUES) as u32);
        assert_eq!(at(0.1).index, 0);
        assert_eq!(at(0.26).index, 2);
        assert_eq!(d.sample(u32::MAX).index, 2);
        assert!((at(0.625).offset() - 0.5).abs() < 1e-6);
        assert!(Distribution1D::new(&[0.0, 0.0]).is_none());
        assert!(Distribution1D::new(&[]).is_none());
    }

    /// The guide table only shortens the search: every u chooses the bin a
    /// search of all the bounds chooses, at the bounds themselves, around
    /// them and at the guide points, for rows with zero bins (leading,
    /// inner, trailing), tiny bins and one huge bin.
    #[test]
    fn the_guide_table_chooses_the_bin_of_the_full_search() {
        let mut rows: Vec<Vec<f32>> = vec![
            vec![1.0],
            vec![0.0, 2.0],
            vec![1.0, 0.0, 0.0, 3.0, 0.0],
            (0..4096)
                .map(|i| if i % 1000 == 3 { 1e6 } else { 0.01 })
                .collect(),
            (0..37).map(|i| (i * i) as f32).collect(),
            (0..300).map(|i| if i < 299 { 0.0 } else { 1.0 }).collect(),
        ];
        rows.push((0..1 << 17).map(|i| 1.0 + (i % 7) as f32).collect());
        for w in rows {
            let d = Distribution1D::new(&w).unwrap();
            let full = |u: u32| d.bounds.partition_point(|&b| b <= u as u64) - 1;
            let mut us: Vec<u32> = vec![0, 1, u32::MAX, u32::MAX - 1];
            for &b in &d.bounds {
                for off in [-1i64, 0, 1] {
                    let u = b as i64 + off;
                    if (0..1 << 32).contains(&u) {
                        us.push(u as u32);
                    }
                }
            }
            for g in 0..d.guide.len() as u64 {
                let u = g << d.guide_shift;
                for off in [-1i64, 0, 1] {
                    let v = u as i64 + off;
                    if (0..1 << 32).contains(&v) {
                        us.push(v as u32);
                    }
                }
            }
            let mut x = 0x2545f4914f6cdd1du64;
            for _ in 0..10_000 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                us.push(x as u32);
            }
            for u in us {
                assert_eq!(d.sample(u).index, full(u), "{} bins, u {u}", w.len());
            }
        }
    }

    /// Offsets stay below 1 in f32, even for the last value of a bin of 2^32.
    #[test]
    fn offsets_stay_below_one() {
        let d = Distribution1D::new(&[1.0]).unwrap();
        assert!(d.sample(u32::MAX).offset() < 1.0);
        let d2 = Distribution2D::new(&[1.0], 1).unwrap();
        let c = d2.sample([u32::MAX, u32::MAX]);
        assert!(c.offset.x < 1.0 && c.offset.y < 1.0, "{}", c.offset);
        let c = d2.sample([0, 0]);
        assert!(c.offset.x >= 0.0 && c.offset.y >= 0.0);
    }

    #[test]
    fn alias_table_pmf_and_exact_mass_per_bin() {
        let w = [1.0, 0.0, 3.0, 0.5, 2.5];
        let t = AliasTable::new(&w).unwrap();
        let total: f32 = w.iter().sum();
        // the mass of u in [0, 2^32) that picks each bin, summed over a fine grid
        let m = 1 << 20;
        let mut mass = [0u32; 5];
        for j in 0..m {
            let (i, pmf) = t.pick((j << 12) + (1 << 11));
            assert_eq!(pmf, t.pmf(i));
            mass[i] += 1;
        }
        for i in 0..5 {
            assert!((t.pmf(i) - w[i] / total).abs() < 1e-7, "pmf {i}");
            let f = mass[i] as f32 / m as f32;
            assert!(
                (f - w[i] / total).abs() < 1e-5,
                "bin {i}: {f} of u picks it"
            );
        }
        assert_eq!(mass[1], 0, "a zero weight is never picked");
        assert!(AliasTable::new(&[0.0, 0.0]).is_none());
        assert!(AliasTable::new(&[]).is_none());
    }

    /// With 24576 bins (not a power of two) a slot is 2^32 / 24576 = 174763
    /// values of u. For bins with and without aliases pointing at them, every
    /// u of every slot that can choose the bin is tried: the count must be the
    /// pmf the table reports (the frequencies it realizes), and that pmf must
    /// be w / sum w to within the table's fixed-point resolution. A float u
    /// would leave 24 - 14.6 bits for the alias coin: errors up to 2^-9.4 =
    /// 1.5e-3 of a slot.
    #[test]
    fn alias_table_frequencies_are_its_pmf_with_many_bins() {
        let n = 24576u64;
        let w: Vec<f32> = (0..n)
            .map(|k| 1.0 + 0.37 * (k as f32 * 0.731).sin())
            .collect();
        let total: f64 = w.iter().map(|&x| x as f64).sum();
        let t = AliasTable::new(&w).unwrap();
        let mut aliasers = vec![Vec::new(); n as usize];
        for (j, b) in t.bins.iter().enumerate() {
            if b.q < 1 << 32 {
                aliasers[b.alias as usize].push(j as u64);
            }
        }
        let pmf_sum: f64 = (0..n as usize).map(|k| t.pmf(k) as f64).sum();
        assert!((pmf_sum - 1.0).abs() < 1e-6, "pmfs sum to {pmf_sum}");
        let (mut plain, mut targets) = (0, 0);
        for k in (0..n).step_by(97) {
            let k = k as usize;
            let want = w[k] as f64 / total;
            let slack = (1 + aliasers[k].len()) as f64 * 2f64.powi(-31);
            assert!(
                (t.pmf(k) as f64 - want).abs() <= slack + 1e-7 * want,
                "bin {k}: pmf {} vs weight share {want}",
                t.pmf(k)
            );
            if aliasers[k].len() > 3 || (plain > 8 && aliasers[k].is_empty()) {
                continue;
            }
            let mut count = 0u64;
            for &j in std::iter::once(&(k as u64)).chain(&aliasers[k]) {
                let lo = (j << 32).div_ceil(n);
                let hi = ((j + 1) << 32).div_ceil(n);
                count += (lo..hi).filter(|&u| t.pick(u as u32).0 == k).count() as u64;
            }
            let got = count as f64 / 2f64.powi(32);
            assert!(
                (got - t.pmf(k) as f64).abs() <= 1e-7 * got,
                "bin {k}: chosen with {got:e}, reports {:e}",
                t.pmf(k)
            );
            if aliasers[k].is_empty() {
                plain += 1
            } else {
                targets += 1
            }
        }
        assert!(
            plain > 5 && targets > 5,
            "{plain} plain bins, {targets} alias targets checked"
        );
    }

    /// A weight too small for the fixed-point coin still gets chosen, with the
    /// probability reported; a zero weight never is.
    #[test]
    fn alias_table_keeps_tiny_weights_and_drops_zero_ones() {
        let t = AliasTable::new(&[1e-30, 1.0, 0.0]).unwrap();
        assert_eq!(t.pick(0).0, 0, "u = 0 keeps bin 0");
        assert!(t.pmf(0) > 0.0 && t.pmf(0) < 1e-9, "{}", t.pmf(0));
        assert_eq!(t.pmf(2), 0.0);
        assert!((0..1u64 << 12).all(|i| t.pick(((i << 20) | 0xfffff) as u32).0 != 2));
    }

    /// Each cell's pmf is the product of the counted frequencies of its row and
    /// of its column within the row, and the sampled cell reports it.
    #[test]
    fn distribution_2d_pmf_is_the_counted_frequency() {
        let w = [0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 3.0, 1e-7, 2.0];
        let d = Distribution2D::new(&w, 3).unwrap();
        let rows = realised_counts(&d.rows);
        assert_eq!(rows[1], 0, "an empty row is never chosen");
        for row in 0..3 {
            let Some(cols) = &d.columns[row] else {
                continue;
            };
            let counts = realised_counts(cols);
            for col in 0..3 {
                let freq = rows[row] as f64 * counts[col] as f64 / (U32_VALUES * U32_VALUES);
                let pmf = d.pmf(col, row) as f64;
                assert!((pmf - freq).abs() <= 2e-7 * freq, "cell ({col}, {row})");
                assert_eq!(freq == 0.0, w[row * 3 + col] == 0.0, "cell ({col}, {row})");
            }
        }
        for u in [
            [0u32, 0],
            [123, 1 << 31],
            [u32::MAX, 7],
            [1 << 30, u32::MAX],
        ] {
            let c = d.sample(u);
            assert_eq!(c.pmf, d.pmf(c.column, c.row));
            assert!(w[c.row * 3 + c.column] > 0.0);
        }
        assert!(Distribution2D::new(&[0.0; 4], 2).is_none());
    }

    /// A cell chosen by few values: its n_c x n_r pairs of samples put one
    /// point in each of the n_c x n_r sub-cells, and each coordinate alone
    /// takes n_c n_r evenly spaced values (a 2D jitter of its own 32 bits
    /// would give n_c values in x and n_r in y).
    #[test]
    fn a_rarely_chosen_cell_gets_spread_positions() {
        // row 0 holds a cell of 3e-9 of the row (about 13 values of u), and
        // row 0 holds 5e-10 of the map (about 2 values)
        let w = [3e-9, 1.0, 1.0, 2e9];
        let d = Distribution2D::new(&w, 2).unwrap();
        let cols = d.columns[0].as_ref().unwrap();
        let (r_lo, r_hi) = (lowest_u(&d.rows, 0), lowest_u(&d.rows, 1));
        let (c_lo, c_hi) = (lowest_u(cols, 0), lowest_u(cols, 1));
        let (n_r, n_c) = (r_hi - r_lo, c_hi - c_lo);
        assert!((2..=4).contains(&n_r) && n_c > 10, "{n_c} x {n_r}");
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for ur in r_lo..r_hi {
            for uc in c_lo..c_hi {
                let c = d.sample([uc as u32, ur as u32]);
                assert_eq!((c.column, c.row), (0, 0));
                let (i, j) = ((uc - c_lo) as f32, (ur - r_lo) as f32);
                assert!(
                    c.offset.x >= i / n_c as f32 && c.offset.x < (i + 1.0) / n_c as f32,
                    "{}",
                    c.offset
                );
                assert!(c.offset.y >= j / n_r as f32 && c.offset.y < (j + 1.0) / n_r as f32);
                xs.push(c.offset.x);
                ys.push(c.offset.y);
            }
        }
        let n = (n_r * n_c) as f32;
        for v in [&mut xs, &mut ys] {
            v.sort_by(f32::total_cmp);
            for (k, &x) in v.iter().enumerate() {
                assert!((x - (k as f32 + 0.5) / n).abs() < 1e-6, "{k}: {x}");
            }
        }
    }
}
