//! Statistics over seeds and the three-valued verdict.

use serde::{Serialize, Serializer};

/// Mean, sample standard deviation and range of per-seed values (missing
/// values, `None`, are left out but kept in `values`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stat {
    /// Seeds with a value.
    pub n: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation (n − 1); `None` for fewer than 2 values.
    pub std: Option<f64>,
    /// Smallest value.
    pub min: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
    /// Per seed, in seed order.
    pub values: Vec<Option<f64>>,
}

impl Stat {
    /// The statistics of `values` (non-finite values count as missing).
    pub fn of(values: &[Option<f64>]) -> Stat {
        let values: Vec<Option<f64>> = values.iter().map(|v| v.filter(|x| x.is_finite())).collect();
        let xs: Vec<f64> = values.iter().flatten().copied().collect();
        let n = xs.len();
        let mean = (n > 0).then(|| xs.iter().sum::<f64>() / n as f64);
        let std = (n > 1).then(|| {
            let m = mean.unwrap_or(0.0);
            (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        });
        Stat {
            n,
            mean,
            std,
            min: xs.iter().copied().reduce(f64::min),
            max: xs.iter().copied().reduce(f64::max),
            values,
        }
    }

    /// `mean ± std [min, max] (n)` with `digits` significant-ish decimals.
    pub fn display(&self, digits: usize) -> String {
        let f = |x: f64| format!("{x:.digits$}");
        match self.mean {
            None => "—".into(),
            Some(m) => {
                let mut s = f(m);
                if let Some(sd) = self.std {
                    s += &format!(" ± {}", f(sd));
                }
                if self.n > 1 {
                    s += &format!(" [{}, {}]", f(self.min.unwrap_or(m)), f(self.max.unwrap_or(m)));
                }
                s + &format!(" (n = {})", self.n)
            }
        }
    }
}

/// A three-valued outcome (plus "not applicable" for criteria the paper
/// makes no statement about). In JSON: `true`, `false`, `"inconclusive"`,
/// `null`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Holds.
    True,
    /// Does not hold.
    False,
    /// Mixed seeds, missing data, or a precondition (phenotype) not met.
    Inconclusive,
    /// Reported for completeness; the paper states nothing to compare with.
    NotApplicable,
}

impl Serialize for Verdict {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Verdict::True => s.serialize_bool(true),
            Verdict::False => s.serialize_bool(false),
            Verdict::Inconclusive => s.serialize_str("inconclusive"),
            Verdict::NotApplicable => s.serialize_none(),
        }
    }
}

impl Verdict {
    /// For the report.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::True => "yes",
            Verdict::False => "**no**",
            Verdict::Inconclusive => "inconclusive",
            Verdict::NotApplicable => "n/a",
        }
    }
}

/// The fraction of seeds that must pass (or fail) for a decided verdict.
pub const SEED_MAJORITY: f64 = 2.0 / 3.0;

/// The verdict from the per-seed outcomes and the outcome of the rule on
/// the seed means: `True` if at least [`SEED_MAJORITY`] of the seeds with
/// data pass and the means do not fail; `False` if at least that fraction
/// fail and the means do not pass; `Inconclusive` otherwise (also with no
/// data).
pub fn decide(per_seed: &[Option<bool>], on_means: Option<bool>) -> Verdict {
    let valid: Vec<bool> = per_seed.iter().flatten().copied().collect();
    if valid.is_empty() {
        return Verdict::Inconclusive;
    }
    let pass = valid.iter().filter(|&&b| b).count() as f64 / valid.len() as f64;
    if pass >= SEED_MAJORITY - 1e-12 && on_means != Some(false) {
        Verdict::True
    } else if 1.0 - pass >= SEED_MAJORITY - 1e-12 && on_means != Some(true) {
        Verdict::False
    } else {
        Verdict::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_skips_missing_values() {
        let s = Stat::of(&[Some(1.0), None, Some(3.0), Some(f64::NAN)]);
        assert_eq!(s.n, 2);
        assert_eq!(s.mean, Some(2.0));
        assert!((s.std.unwrap() - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!((s.min, s.max), (Some(1.0), Some(3.0)));
        assert_eq!(s.values.len(), 4);
        assert_eq!(Stat::of(&[None]).display(2), "—");
    }

    #[test]
    fn decide_needs_a_two_thirds_majority() {
        use Verdict::*;
        assert_eq!(decide(&[Some(true), Some(true), Some(false)], Some(true)), True);
        assert_eq!(
            decide(&[Some(true), Some(true), Some(false)], Some(false)),
            Inconclusive
        );
        assert_eq!(decide(&[Some(false), Some(false), Some(true)], Some(false)), False);
        assert_eq!(decide(&[Some(true), Some(false)], None), Inconclusive);
        assert_eq!(decide(&[None, None], Some(true)), Inconclusive);
        assert_eq!(decide(&[Some(true)], None), True);
        assert_eq!(
            serde_json::to_string(&[True, False, Inconclusive, NotApplicable]).unwrap(),
            r#"[true,false,"inconclusive",null]"#
        );
    }
}
