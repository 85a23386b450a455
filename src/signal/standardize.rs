//! Z-score standardisation `z = (x − mean)/std` per feature, with statistics fitted once over
//! data and stored (serde-serialisable) so that the same transform is applied when streaming.

use serde::{Deserialize, Serialize};

/// Why data or a row could not be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ZScoreError {
    /// A row's length differs from the statistics' feature count.
    #[error("row has {got} features, expected {expected}")]
    Dimension {
        /// Features expected.
        expected: usize,
        /// Features given.
        got: usize,
    },
    /// A value was NaN or infinite.
    #[error("non-finite value")]
    NonFinite,
    /// No usable rows to fit on.
    #[error("no rows to fit on")]
    Empty,
}

/// Stored per-feature statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZScoreStats {
    /// Mean per feature.
    pub mean: Vec<f64>,
    /// Population standard deviation per feature, floored at `min_std` when fitted.
    pub std: Vec<f64>,
    /// Rows fitted on.
    pub count: u64,
}

/// Settings of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZScoreSettings {
    /// Smallest standard deviation stored: a constant feature would otherwise divide by zero.
    /// Default 1e-12 (in the feature's own unit).
    pub min_std: f64,
}

impl Default for ZScoreSettings {
    fn default() -> Self {
        Self { min_std: 1e-12 }
    }
}

/// Streaming fit (Welford's algorithm: one pass, numerically stable).
#[derive(Debug, Clone, PartialEq)]
pub struct ZScoreFitter {
    settings: ZScoreSettings,
    n: u64,
    mean: Vec<f64>,
    m2: Vec<f64>,
    rejected: u64,
}

impl ZScoreFitter {
    /// A fitter for rows of `dim` features.
    pub fn new(dim: usize, settings: ZScoreSettings) -> Self {
        Self { settings, n: 0, mean: vec![0.0; dim], m2: vec![0.0; dim], rejected: 0 }
    }

    /// Rows rejected (wrong length or non-finite).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Adds one row; a wrong-length or non-finite row is rejected (counted, state unchanged).
    pub fn push(&mut self, row: &[f64]) -> Result<(), ZScoreError> {
        if row.len() != self.mean.len() {
            self.rejected += 1;
            return Err(ZScoreError::Dimension { expected: self.mean.len(), got: row.len() });
        }
        if !row.iter().all(|v| v.is_finite()) {
            self.rejected += 1;
            return Err(ZScoreError::NonFinite);
        }
        self.n += 1;
        for (i, &x) in row.iter().enumerate() {
            let d = x - self.mean[i];
            self.mean[i] += d / self.n as f64;
            self.m2[i] += d * (x - self.mean[i]);
        }
        Ok(())
    }

    /// The statistics, or [`ZScoreError::Empty`] before any accepted row.
    pub fn finish(&self) -> Result<ZScoreStats, ZScoreError> {
        if self.n == 0 {
            return Err(ZScoreError::Empty);
        }
        let floor = if self.settings.min_std.is_finite() && self.settings.min_std > 0.0 {
            self.settings.min_std
        } else {
            ZScoreSettings::default().min_std
        };
        let std = self.m2.iter().map(|m| (m / self.n as f64).sqrt().max(floor)).collect();
        Ok(ZScoreStats { mean: self.mean.clone(), std, count: self.n })
    }
}

impl ZScoreStats {
    /// Fits over `rows` of `dim` features; rejected rows (wrong length, non-finite) are skipped.
    pub fn fit<'a>(dim: usize, rows: impl IntoIterator<Item = &'a [f64]>, settings: ZScoreSettings) -> Result<Self, ZScoreError> {
        let mut f = ZScoreFitter::new(dim, settings);
        for r in rows {
            let _ = f.push(r);
        }
        f.finish()
    }

    /// Features.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Standardises `row` in place (no allocation). Errors leave `row` unchanged.
    pub fn apply(&self, row: &mut [f64]) -> Result<(), ZScoreError> {
        self.check(row)?;
        for (i, x) in row.iter_mut().enumerate() {
            *x = (*x - self.mean[i]) / self.std[i];
        }
        Ok(())
    }

    /// Undoes [`Self::apply`] in place.
    pub fn invert(&self, row: &mut [f64]) -> Result<(), ZScoreError> {
        self.check(row)?;
        for (i, x) in row.iter_mut().enumerate() {
            *x = *x * self.std[i] + self.mean[i];
        }
        Ok(())
    }

    fn check(&self, row: &[f64]) -> Result<(), ZScoreError> {
        if row.len() != self.mean.len() || self.std.len() != self.mean.len() {
            return Err(ZScoreError::Dimension { expected: self.mean.len(), got: row.len() });
        }
        if !row.iter().all(|v| v.is_finite()) {
            return Err(ZScoreError::NonFinite);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_apply_roundtrip_and_serde() {
        let rows: Vec<[f64; 2]> = vec![[1.0, 10.0], [2.0, 10.0], [3.0, 10.0], [f64::NAN, 0.0]];
        let stats = ZScoreStats::fit(2, rows.iter().map(|r| &r[..]), ZScoreSettings::default()).unwrap();
        assert_eq!(stats.count, 3);
        assert!((stats.mean[0] - 2.0).abs() < 1e-12 && (stats.std[0] - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(stats.std[1], 1e-12); // constant feature: floored, no division by zero
        let mut r = [3.0, 10.0];
        stats.apply(&mut r).unwrap();
        assert!((r[0] - 1.0 / (2.0f64 / 3.0).sqrt()).abs() < 1e-12 && r[1] == 0.0);
        stats.invert(&mut r).unwrap();
        assert!((r[0] - 3.0).abs() < 1e-12);
        let json = serde_json::to_string(&stats).unwrap();
        assert_eq!(serde_json::from_str::<ZScoreStats>(&json).unwrap(), stats);
    }

    #[test]
    fn errors_leave_input_unchanged() {
        let stats = ZScoreStats::fit(1, [&[1.0][..], &[3.0][..]], ZScoreSettings::default()).unwrap();
        let mut bad = [1.0, 2.0];
        assert_eq!(stats.apply(&mut bad), Err(ZScoreError::Dimension { expected: 1, got: 2 }));
        assert_eq!(bad, [1.0, 2.0]);
        let mut nan = [f64::NAN];
        assert_eq!(stats.apply(&mut nan), Err(ZScoreError::NonFinite));
        assert_eq!(ZScoreStats::fit(1, std::iter::empty(), ZScoreSettings::default()), Err(ZScoreError::Empty));
    }
}
