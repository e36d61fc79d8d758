//! The error of a mean over a correlated time series, by blocking
//! (Flyvbjerg and Petersen, J. Chem. Phys. 91 (1989) 461).
//!
//! Successive Monte Carlo frames are correlated, so `s/√n` of the frame
//! values understates the error of their mean. Averaging neighbouring
//! values in pairs, level after level, gives blocks that grow longer than
//! the correlation time; from there on the naive error of the block means
//! stops growing (the plateau) and is the error of the mean. One
//! implementation serves the runner's verdicts, the validation tests and
//! the error-against-run-time report, so that they cannot disagree on what
//! an error bar means.

/// One level of a blocking analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockLevel {
    /// Values per block (1, 2, 4, …).
    pub block: usize,
    /// Blocks at this level.
    pub n_blocks: usize,
    /// The error of the mean from this level's block means, `s / √n_blocks`.
    pub err: f64,
    /// The uncertainty of that estimate, `err / √(2 (n_blocks − 1))`.
    pub err_err: f64,
}

/// The result of [`blocking`].
#[derive(Clone, Debug, PartialEq)]
pub struct Blocking {
    /// Mean of the series (NaN for an empty one).
    pub mean: f64,
    /// Error of the mean: the largest estimate among the levels with at
    /// least `min_blocks` blocks (a conservative reading of the plateau);
    /// NaN when no level has that many.
    pub err: f64,
    /// The naive error, as if the values were independent (level 0).
    pub naive_err: f64,
    /// Every level with at least four blocks, level 0 first.
    pub levels: Vec<BlockLevel>,
    /// Whether the plateau is reached: at least three usable levels, and the
    /// last is no higher than the largest before it plus its own
    /// uncertainty.
    pub converged: bool,
}

impl Blocking {
    /// The statistical inefficiency `(err / naive_err)²` ≈ `1 + 2 τ_int`
    /// (1 when the series has no spread).
    pub fn inefficiency(&self) -> f64 {
        if self.naive_err > 0.0 {
            (self.err / self.naive_err).powi(2)
        } else {
            1.0
        }
    }
}

/// `s / √n` with the unbiased `s` (NaN for fewer than two values).
fn naive_error(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = x.iter().sum::<f64>() / n;
    let ss: f64 = x.iter().map(|v| (v - m) * (v - m)).sum();
    (ss / ((n - 1.0) * n)).sqrt()
}

/// Blocking analysis of `x`: pairs averaged level by level while at least
/// four blocks remain; the error of the mean is the largest level estimate
/// among the levels with at least `min_blocks` blocks (fewer blocks make
/// the estimate itself too uncertain: ±18 % at 16 blocks, ±13 % at 32).
pub fn blocking(x: &[f64], min_blocks: usize) -> Blocking {
    let mean = if x.is_empty() {
        f64::NAN
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    };
    let mut cur: Vec<f64> = x.to_vec();
    let mut levels = Vec::new();
    let mut block = 1;
    while cur.len() >= 4 {
        let err = naive_error(&cur);
        levels.push(BlockLevel {
            block,
            n_blocks: cur.len(),
            err,
            err_err: err / (2.0 * (cur.len() as f64 - 1.0)).sqrt(),
        });
        cur = cur.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
        block *= 2;
    }
    let usable: Vec<&BlockLevel> = levels.iter().filter(|l| l.n_blocks >= min_blocks).collect();
    let err = if usable.is_empty() {
        f64::NAN
    } else {
        usable.iter().map(|l| l.err).fold(0.0, f64::max)
    };
    let k = usable.len();
    let converged = k >= 3 && {
        let earlier = usable[..k - 1].iter().map(|l| l.err).fold(0.0, f64::max);
        usable[k - 1].err <= earlier + usable[k - 1].err_err
    };
    Blocking {
        mean,
        err,
        naive_err: naive_error(x),
        levels,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An AR(1) series `x_t = ρ x_{t−1} + e_t` with unit-variance noise
    /// from a fixed linear congruential stream: its mean's error is known,
    /// `√((1 + ρ)/(1 − ρ)) · σ_x / √n` with `σ_x² = 1/(1 − ρ²)`.
    fn ar1(n: usize, rho: f64) -> Vec<f64> {
        let mut s: u64 = 12345;
        let mut unit = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                // sum of 12 uniforms − 6: mean 0, variance 1
                let e: f64 = (0..12).map(|_| unit()).sum::<f64>() - 6.0;
                x = rho * x + e;
                x
            })
            .collect()
    }

    #[test]
    fn independent_values_keep_the_naive_error() {
        let x = ar1(1 << 14, 0.0);
        let b = blocking(&x, 32);
        let expect = 1.0 / (x.len() as f64).sqrt();
        assert!((b.naive_err / expect - 1.0).abs() < 0.05, "{b:?}");
        assert!(b.err >= b.naive_err && b.err < 1.3 * b.naive_err, "{b:?}");
        assert!(b.inefficiency() < 1.7);
    }

    #[test]
    fn a_correlated_series_gets_its_true_error_not_the_naive_one() {
        let rho = 0.9;
        let x = ar1(1 << 16, rho);
        let b = blocking(&x, 32);
        let sigma = (1.0 / (1.0 - rho * rho)).sqrt();
        let truth = ((1.0 + rho) / (1.0 - rho)).sqrt() * sigma / (x.len() as f64).sqrt();
        // the naive error is √19 ≈ 4.4 times too small; blocking finds the truth
        assert!(b.naive_err < 0.3 * truth, "{b:?}");
        assert!((b.err / truth - 1.0).abs() < 0.25, "{} vs {truth}", b.err);
        assert!(b.converged, "{:?}", b.levels);
        // statistical inefficiency ≈ 1 + 2 τ_int = (1 + ρ)/(1 − ρ) = 19
        assert!((b.inefficiency() / 19.0 - 1.0).abs() < 0.5, "{}", b.inefficiency());
    }

    #[test]
    fn levels_halve_and_short_series_have_no_usable_level() {
        let x: Vec<f64> = (0..100).map(|i| (i % 7) as f64).collect();
        let b = blocking(&x, 16);
        let counts: Vec<usize> = b.levels.iter().map(|l| l.n_blocks).collect();
        assert_eq!(counts, [100, 50, 25, 12, 6]);
        assert_eq!(b.levels[2].block, 4);
        // usable: 100, 50 and 25 blocks
        let max = b.levels[..3].iter().map(|l| l.err).fold(0.0, f64::max);
        assert_eq!(b.err, max);
        assert!(blocking(&x[..10], 16).err.is_nan());
        assert!(blocking(&[], 16).mean.is_nan());
    }
}
