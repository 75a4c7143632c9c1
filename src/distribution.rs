//! Discrete distributions for importance sampling: a piecewise-constant 1D
//! distribution, Walker's alias table, and the 2D distribution of
//! environment maps (pbrt-v4 `PiecewiseConstant1D`/`2D`, `AliasTable`).

use glam::Vec2;

use crate::warp::ONE_MINUS_EPSILON;

/// A piecewise-constant distribution over n bins of [0, 1), for the
/// rows and columns of environment maps and for picking emitters by area.
#[derive(Debug, Clone)]
pub struct Distribution1D {
    /// Non-negative bin weights.
    func: Vec<f32>,
    /// func[i] / total, precomputed: sampling reads it at every draw.
    pmf: Vec<f32>,
    /// Normalized CDF with n + 1 entries, cdf[0] = 0, cdf[n] = 1.
    cdf: Vec<f64>,
    /// Sum of the weights (the unnormalized integral times n).
    total: f64,
}

impl Distribution1D {
    /// `None` when there are no bins or all weights are zero.
    pub fn new(weights: &[f32]) -> Option<Self> {
        let mut cdf = Vec::with_capacity(weights.len() + 1);
        cdf.push(0.0f64);
        let mut total = 0.0f64;
        for &w in weights {
            debug_assert!(w >= 0.0 && w.is_finite());
            total += w.max(0.0) as f64;
            cdf.push(total);
        }
        if !(total > 0.0) {
            return None;
        }
        for c in &mut cdf {
            *c /= total;
        }
        Some(Self {
            func: weights.to_vec(),
            pmf: weights
                .iter()
                .map(|&w| (w.max(0.0) as f64 / total) as f32)
                .collect(),
            cdf,
            total,
        })
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }

    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// Sum of all weights.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// Probability of choosing bin `i` (discrete).
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf[i]
    }

    /// Chooses a bin with probability proportional to its weight: the bin and
    /// its probability.
    #[inline]
    fn pick(&self, u: f32) -> (usize, f32) {
        let u = u as f64;
        // first index whose cdf exceeds u, minus one
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .saturating_sub(1)
            .min(self.func.len() - 1);
        (i, self.pmf[i])
    }

    /// [`Distribution1D::pick`], plus `u` remapped to [0, 1) within the bin (for reuse).
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let (i, pmf) = self.pick(u);
        let u = u as f64;
        let lo = self.cdf[i];
        let width = self.cdf[i + 1] - lo;
        let remapped = if width > 0.0 {
            ((u - lo) / width).max(0.0) as f32
        } else {
            0.0
        };
        // clamped after rounding to f32: 1 - 2^-52 would round to 1.0
        (i, pmf, remapped.min(ONE_MINUS_EPSILON))
    }

    /// Continuous sample on [0, 1): returns x and its density func(x)/integral.
    #[inline]
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let (i, pmf, du) = self.sample_discrete(u);
        let n = self.func.len() as f32;
        let x = ((i as f32 + du) / n).min(1.0 - f32::EPSILON);
        (x, pmf * n, i)
    }

    /// Density of the continuous distribution at bin `i`.
    #[inline]
    pub fn pdf_continuous(&self, i: usize) -> f32 {
        self.pmf(i) * self.func.len() as f32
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
pub struct AliasTable {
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

    pub fn len(&self) -> usize {
        self.bins.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// Probability of choosing bin `i`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.bins[i].pmf
    }

    /// Chooses a bin with probability proportional to its weight, from a
    /// uniform 32-bit integer: the bin and its probability.
    #[inline]
    pub fn pick(&self, u: u32) -> (usize, f32) {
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
pub struct Distribution2D {
    width: usize,
    rows: Distribution1D,
    /// Per row; `None` for rows whose weights are all zero (never chosen).
    columns: Vec<Option<Distribution1D>>,
    total: f64,
}

/// A cell drawn by [`Distribution2D::sample`].
#[derive(Debug, Clone, Copy)]
pub struct CellSample {
    pub column: usize,
    pub row: usize,
    /// Probability of this cell.
    pub pmf: f32,
    /// Uniform position inside the cell, in [0, 1)^2 (x along the row).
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
        let total = rows.total();
        Some(Self {
            width,
            rows,
            columns,
            total,
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.columns.len()
    }

    /// Draws a cell with probability proportional to its weight.
    #[inline]
    pub fn sample(&self, u: Vec2) -> CellSample {
        let (row, p_row, dv) = self.rows.sample_discrete(u.y);
        // a row with positive probability always has a column distribution
        let cols = self.columns[row]
            .as_ref()
            .expect("rows with zero weight are never chosen");
        let (column, p_col, du) = cols.sample_discrete(u.x);
        CellSample {
            column,
            row,
            pmf: p_row * p_col,
            offset: Vec2::new(du, dv),
        }
    }

    /// Probability of the cell (column, row).
    #[inline]
    pub fn pmf(&self, column: usize, row: usize) -> f32 {
        match &self.columns[row] {
            None => 0.0,
            Some(c) => (c.total() / self.total) as f32 * c.pmf(column),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The remapped offset stays below 1 even for the u just below a bin's
    /// upper cdf edge (an f64 clamp to 1 - 2^-52 would round to 1.0 in f32).
    #[test]
    fn remapped_offset_stays_below_one() {
        let mut sampler = crate::sampler::Sampler::new(9, 0, 0);
        for _ in 0..2000 {
            let w: Vec<f32> = (0..7).map(|_| 0.01 + sampler.next_1d()).collect();
            let d = Distribution1D::new(&w).unwrap();
            for &edge in &d.cdf[1..d.cdf.len() - 1] {
                let mut u = edge as f32;
                while u as f64 >= edge {
                    u = f32::from_bits(u.to_bits() - 1);
                }
                let (i, _, r) = d.sample_discrete(u);
                assert!(r < 1.0, "bin {i} offset {r} for u {u} below edge {edge}");
            }
        }
    }

    #[test]
    fn distribution_1d_pmf_and_inverse() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]).unwrap();
        assert!(
            (d.pmf(0) - 0.25).abs() < 1e-6 && d.pmf(1) == 0.0 && (d.pmf(2) - 0.75).abs() < 1e-6
        );
        assert_eq!(d.sample_discrete(0.1).0, 0);
        assert_eq!(d.sample_discrete(0.26).0, 2);
        assert_eq!(d.sample_discrete(0.999_999).0, 2);
        let (_, _, du) = d.sample_discrete(0.625);
        assert!((du - 0.5).abs() < 1e-5);
        assert!(Distribution1D::new(&[0.0, 0.0]).is_none());
        assert!(Distribution1D::new(&[]).is_none());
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

    #[test]
    fn distribution_2d_pmf_matches_sampling() {
        let w = [0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 3.0, 0.0, 2.0];
        let d = Distribution2D::new(&w, 3).unwrap();
        let total: f32 = w.iter().sum();
        let mut counts = [0u32; 9];
        let n = 64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let c = d.sample(u);
                assert!((c.pmf - w[c.row * 3 + c.column] / total).abs() < 1e-6);
                assert!(
                    c.offset.x >= 0.0 && c.offset.x < 1.0 && c.offset.y >= 0.0 && c.offset.y < 1.0
                );
                counts[c.row * 3 + c.column] += 1;
            }
        }
        for k in 0..9 {
            let (col, row) = (k % 3, k / 3);
            assert!((d.pmf(col, row) - w[k] / total).abs() < 1e-6);
            let frac = counts[k] as f32 / (n * n) as f32;
            assert!((frac - w[k] / total).abs() < 0.02, "cell {k}: {frac}");
        }
        assert!(Distribution2D::new(&[0.0; 4], 2).is_none());
    }
}
