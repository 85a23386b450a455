//! Error statistics (the keys of `inav eval --json`).
use serde::Serialize;

/// Summary of a set of errors, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Number of errors.
    pub n: usize,
    /// Mean, m.
    pub mean_m: f64,
    /// Median, m.
    pub p50_m: f64,
    /// 75th percentile, m.
    pub p75_m: f64,
    /// 90th percentile, m.
    pub p90_m: f64,
    /// Largest, m.
    pub max_m: f64,
}

impl ErrorStats {
    /// Statistics of `errors` (non-finite values are ignored); `None` when there are none.
    /// Percentiles interpolate linearly between order statistics (NumPy's default).
    pub fn from_errors(errors: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Self {
            n: v.len(),
            mean_m: v.iter().sum::<f64>() / v.len() as f64,
            p50_m: percentile_sorted(&v, 50.0),
            p75_m: percentile_sorted(&v, 75.0),
            p90_m: percentile_sorted(&v, 90.0),
            max_m: v[v.len() - 1],
        })
    }
}

/// Percentile `p` (0-100) of sorted, non-empty `v`, linear interpolation.
pub fn percentile_sorted(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let r = (p.clamp(0.0, 100.0) / 100.0) * (v.len() - 1) as f64;
    let (i, f) = (r.floor() as usize, r - r.floor());
    if i + 1 < v.len() { v[i] + f * (v[i + 1] - v[i]) } else { v[i] }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn matches_numpy_linear_percentiles() {
        let s = ErrorStats::from_errors(&[4.0, 1.0, 3.0, 2.0, f64::NAN]).unwrap();
        assert_eq!(s.n, 4);
        assert_eq!(s.mean_m, 2.5);
        assert_eq!(s.p50_m, 2.5);
        assert_eq!(s.p75_m, 3.25);
        assert!((s.p90_m - 3.7).abs() < 1e-12);
        assert_eq!(s.max_m, 4.0);
        assert!(ErrorStats::from_errors(&[]).is_none());
    }
}
