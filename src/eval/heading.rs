//! Heading accuracy: walking heading against ground-truth segments, and attitude heading against
//! the phone's own orientation estimate.
use crate::heading::wrap_pi;
use crate::nav::StepEvent;
use serde::Serialize;

/// Percentiles of absolute heading errors, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeadingStats {
    /// Median, degrees.
    pub p50: f64,
    /// 75th percentile, degrees.
    pub p75: f64,
    /// 90th percentile, degrees.
    pub p90: f64,
}

impl HeadingStats {
    /// Percentiles of `|errors|` (degrees); `None` when empty.
    pub fn from_errors_deg(errors: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = errors.iter().filter(|e| e.is_finite()).map(|e| e.abs()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let p = |q| super::stats::percentile_sorted(&v, q);
        Some(Self { p50: p(50.0), p75: p(75.0), p90: p(90.0) })
    }
}

/// Settings of the segment heading comparison.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentSettings {
    /// Shortest landmark segment scored, m (shorter ones have no meaningful bearing). Default 2.
    pub min_length_m: f64,
    /// Fewest steps inside a segment for it to be scored. Default 3.
    pub min_steps: usize,
    /// Fraction of the segment's duration left out at each end, where the walker is still
    /// turning onto (or already off) the segment at a landmark. Default 0.15.
    pub trim_fraction: f64,
}

impl Default for SegmentSettings {
    fn default() -> Self {
        Self { min_length_m: 2.0, min_steps: 3, trim_fraction: 0.15 }
    }
}

/// Signed error, degrees, of the mean walking heading on every landmark segment (straight walks
/// by the data set's design): circular mean of the step headings between the two landmark times
/// (ends trimmed),
/// rotated by the `start-pose` alignment, minus the true bearing of the segment.
pub fn segment_heading_errors_deg(
    steps: &[StepEvent],
    rotation_rad: f64,
    landmarks_en: &[(f64, f64, f64)],
    settings: &SegmentSettings,
) -> Vec<f64> {
    landmarks_en
        .windows(2)
        .filter_map(|w| {
            let ((t0, e0, n0), (t1, e1, n1)) = (w[0], w[1]);
            if (e1 - e0).hypot(n1 - n0) < settings.min_length_m {
                return None;
            }
            let trim = settings.trim_fraction.clamp(0.0, 0.49) * (t1 - t0);
            let inside = steps.iter().filter(|s| s.t_s > t0 + trim && s.t_s <= t1 - trim);
            let (mut c, mut s, mut k) = (0.0, 0.0, 0usize);
            for st in inside {
                c += st.heading_rad.cos();
                s += st.heading_rad.sin();
                k += 1;
            }
            if k < settings.min_steps {
                return None;
            }
            let est = s.atan2(c) + rotation_rad;
            let truth = (n1 - n0).atan2(e1 - e0);
            Some(wrap_pi(est - truth).to_degrees())
        })
        .collect()
}

/// Differences between two heading series with one constant offset removed.
#[derive(Debug, Clone, Default)]
pub struct OffsetFreeDifference {
    diffs: Vec<f64>,
}

impl OffsetFreeDifference {
    /// Empty.
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds one pair of headings, rad (ignored when either is not finite).
    pub fn push(&mut self, ours_rad: f64, reference_rad: f64) {
        if ours_rad.is_finite() && reference_rad.is_finite() {
            self.diffs.push(wrap_pi(ours_rad - reference_rad));
        }
    }
    /// Residuals, degrees, after removing the circular mean of the differences.
    pub fn residuals_deg(&self) -> Vec<f64> {
        let (c, s) = self.diffs.iter().fold((0.0, 0.0), |(c, s), d| (c + d.cos(), s + d.sin()));
        let offset = s.atan2(c);
        self.diffs.iter().map(|d| wrap_pi(d - offset).to_degrees()).collect()
    }
}

/// Root mean square of `v`; NaN when empty.
pub fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn constant_offset_is_removed() {
        let mut d = OffsetFreeDifference::new();
        for k in 0..100 {
            let h = k as f64 * 0.1;
            d.push(h + 0.5 + if k % 2 == 0 { 0.01 } else { -0.01 }, h);
        }
        let r = rms(&d.residuals_deg());
        assert!((r - 0.01f64.to_degrees()).abs() < 1e-9, "{r}");
    }
    #[test]
    fn segment_error_of_a_straight_walk() {
        let steps: Vec<StepEvent> = (1..=10)
            .map(|i| StepEvent { t_s: i as f64, index: i, length_m: 0.7, heading_rad: 0.1, x_m: 0.0, y_m: 0.0 })
            .collect();
        let lms = [(0.0, 0.0, 0.0), (10.5, 7.0, 0.0)];
        let e = segment_heading_errors_deg(&steps, -0.1, &lms, &SegmentSettings::default());
        assert_eq!(e.len(), 1);
        assert!(e[0].abs() < 1e-9);
    }
}
