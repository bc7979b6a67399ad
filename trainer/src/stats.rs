//! Summary statistics with 95 % intervals, for tables over many seeds: the
//! mean of a count with Student's t interval, and a proportion with the
//! Wilson score interval (which stays inside [0, 1] and is honest at 0 % and
//! 100 % with few runs).

use serde::Serialize;

/// A mean with its 95 % confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// The estimate.
    pub mean: f64,
    /// Lower end of the 95 % interval.
    pub lo: f64,
    /// Upper end of the 95 % interval.
    pub hi: f64,
    /// How many values it summarises.
    pub n: usize,
}

impl Interval {
    /// `12.3 [10.1, 14.5]` with `digits` decimals.
    pub fn show(&self, digits: usize) -> String {
        format!("{:.d$} [{:.d$}, {:.d$}]", self.mean, self.lo, self.hi, d = digits)
    }

    /// As a percentage: `90 % [60, 98]`.
    pub fn show_percent(&self) -> String {
        format!("{:.0} % [{:.0}, {:.0}]", 100.0 * self.mean, 100.0 * self.lo, 100.0 * self.hi)
    }
}

/// Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom.
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
    2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

fn t_975(df: usize) -> f64 {
    T_975.get(df.wrapping_sub(1)).copied().unwrap_or(1.96)
}

/// The mean of `xs` with Student's t 95 % interval (a single value, or none,
/// gives an interval of zero width at the mean; no values give NaN).
pub fn mean_interval(xs: &[f64]) -> Interval {
    let n = xs.len();
    if n == 0 {
        return Interval { mean: f64::NAN, lo: f64::NAN, hi: f64::NAN, n };
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return Interval { mean, lo: mean, hi: mean, n };
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let half = t_975(n - 1) * (var / n as f64).sqrt();
    Interval { mean, lo: mean - half, hi: mean + half, n }
}

/// The share of `k` successes in `n` trials with the Wilson score 95 %
/// interval.
pub fn proportion_interval(k: usize, n: usize) -> Interval {
    if n == 0 {
        return Interval { mean: f64::NAN, lo: f64::NAN, hi: f64::NAN, n };
    }
    let z: f64 = 1.96;
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / nf;
    let centre = (p + z * z / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
    Interval { mean: p, lo: (centre - half).max(0.0), hi: (centre + half).min(1.0), n }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_interval_matches_a_hand_computation() {
        // 1..=10: mean 5.5, sd 3.0277, se 0.9574, t(9) = 2.262.
        let xs: Vec<f64> = (1..=10).map(f64::from).collect();
        let i = mean_interval(&xs);
        assert!((i.mean - 5.5).abs() < 1e-12);
        assert!((i.hi - i.mean - 2.262 * 0.957_427).abs() < 1e-4, "{i:?}");
        assert_eq!(mean_interval(&[4.0]).lo, 4.0);
        assert!(mean_interval(&[]).mean.is_nan());
    }

    #[test]
    fn wilson_interval_is_inside_the_unit_range_and_known_at_the_ends() {
        let all = proportion_interval(10, 10);
        assert_eq!(all.mean, 1.0);
        assert_eq!(all.hi, 1.0);
        // Wilson's lower bound for 10 of 10: 0.7225.
        assert!((all.lo - 0.7225).abs() < 1e-3, "{all:?}");
        let none = proportion_interval(0, 10);
        assert_eq!(none.lo, 0.0);
        assert!((none.hi - 0.2775).abs() < 1e-3, "{none:?}");
        let half = proportion_interval(5, 10);
        assert!((half.lo + half.hi - 1.0).abs() < 1e-12, "symmetric at one half");
    }
}
