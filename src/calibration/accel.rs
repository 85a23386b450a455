//! Accelerometer bias and scale per axis from the extremes seen while the device is rotated.
//!
//! With each axis pointed up and down in turn, an ideal sensor reads `+g` and `−g` on it. With the
//! extremes `U_max`, `U_min` per axis the offset is `o = (U_max + U_min)/2` and the half-range
//! `s = (U_max − U_min)/2`; the corrected reading is `a' = g·(a − o)/s` (m/s²). The extremes are
//! taken over a short moving average so that a single spike (a knock, a jolt of the hand) does not
//! set them, and only while the device is quasi-static (the readings' norm close to `g`): during
//! motion the extremes would be those of the hand's acceleration, not of gravity.
//!
//! An axis whose extremes never came close to `±g` was not pointed up and down: [`AccelCalibrator::result`]
//! rejects it with [`CalibrationError::InsufficientRotation`] instead of returning a wrong scale.

use super::CalibrationError;
use crate::signal::MovingAverage;
use nalgebra::Vector3;
use serde::Serialize;

/// Settings of [`AccelCalibrator`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccelCalibratorSettings {
    /// Local gravity, m/s². Default 9.80665 (standard gravity; local values differ by < 0.3 %).
    pub gravity_mps2: f64,
    /// Moving-average length for the extremes, samples. Default 5 (0.1 s at 50 Hz: longer than a
    /// spike, shorter than the time an axis is held up or down while turning the phone).
    pub smoothing_len: usize,
    /// Each axis must have reached at least `min_extreme_fraction·g` and at most
    /// `−min_extreme_fraction·g`. An axis that came within θ of vertical reads `g·cos θ` at its
    /// extreme, so the half-range is underestimated by up to `1 − cos θ`: the default 0.95
    /// (within 18°) bounds that scale error to 5 %.
    pub min_extreme_fraction: f64,
    /// A reading counts for the extremes only when it and the `smoothing_len − 1` readings before
    /// it all have a norm within this distance of `g`, m/s²: the device is then quasi-static and
    /// the reading is gravity, not hand motion (which reaches 20 m/s² while turning a phone).
    /// Default 0.5 m/s² (5 % of g): above the norm error of a phone accelerometer with 2 % scale
    /// and 0.2 m/s² bias errors.
    pub max_norm_deviation_mps2: f64,
    /// Samples needed before a result is given. Default 50 (1 s at 50 Hz).
    pub min_samples: u64,
}

impl Default for AccelCalibratorSettings {
    fn default() -> Self {
        Self { gravity_mps2: 9.80665, smoothing_len: 5, min_extreme_fraction: 0.95, max_norm_deviation_mps2: 0.5, min_samples: 50 }
    }
}

/// Accelerometer correction: `a' = g·(a − offset)/half_range`, per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccelCalibration {
    /// Bias per axis `o = (U_max + U_min)/2`, m/s².
    pub offset_mps2: Vector3<f64>,
    /// Half-range per axis `s = (U_max − U_min)/2`, m/s² (equals `g` for a perfect sensor).
    pub half_range_mps2: Vector3<f64>,
    /// Gravity the corrected output is scaled to, m/s².
    pub gravity_mps2: f64,
}

impl AccelCalibration {
    /// The identity correction (offset 0, half-range `g`).
    pub fn identity(gravity_mps2: f64) -> Self {
        Self { offset_mps2: Vector3::zeros(), half_range_mps2: Vector3::repeat(gravity_mps2), gravity_mps2 }
    }
    /// Corrects one reading, m/s².
    pub fn apply(&self, accel_mps2: &Vector3<f64>) -> Vector3<f64> {
        (accel_mps2 - self.offset_mps2).component_div(&self.half_range_mps2) * self.gravity_mps2
    }
}

/// What the calibrator has seen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccelCalibratorDiagnostics {
    /// Samples used.
    pub samples: u64,
    /// Samples that were quasi-static (counted for the extremes).
    pub quasi_static: u64,
    /// Samples rejected because a component was NaN or infinite.
    pub rejected_non_finite: u64,
    /// Smallest smoothed value per axis, m/s² (+∞ before the first sample).
    pub min_mps2: Vector3<f64>,
    /// Largest smoothed value per axis, m/s² (−∞ before the first sample).
    pub max_mps2: Vector3<f64>,
}

/// Streaming min/max tracker giving an [`AccelCalibration`].
#[derive(Debug, Clone)]
pub struct AccelCalibrator {
    settings: AccelCalibratorSettings,
    smooth: [MovingAverage; 3],
    /// Consecutive readings whose norm was within `max_norm_deviation_mps2` of g.
    quiet_run: usize,
    diagnostics: AccelCalibratorDiagnostics,
}

impl AccelCalibrator {
    /// A calibrator with `settings` (the moving averages are allocated here, once).
    pub fn new(settings: AccelCalibratorSettings) -> Self {
        let n = settings.smoothing_len.max(1);
        Self {
            settings,
            smooth: [MovingAverage::new(n), MovingAverage::new(n), MovingAverage::new(n)],
            quiet_run: 0,
            diagnostics: AccelCalibratorDiagnostics {
                samples: 0,
                quasi_static: 0,
                rejected_non_finite: 0,
                min_mps2: Vector3::repeat(f64::INFINITY),
                max_mps2: Vector3::repeat(f64::NEG_INFINITY),
            },
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &AccelCalibratorSettings {
        &self.settings
    }

    /// Diagnostics so far.
    pub fn diagnostics(&self) -> &AccelCalibratorDiagnostics {
        &self.diagnostics
    }

    /// Adds one reading (m/s², device frame). Non-finite readings are counted and ignored.
    pub fn update(&mut self, accel_mps2: &Vector3<f64>) {
        if !accel_mps2.iter().all(|v| v.is_finite()) {
            self.diagnostics.rejected_non_finite += 1;
            return;
        }
        self.diagnostics.samples += 1;
        let s = &self.settings;
        if (accel_mps2.norm() - s.gravity_mps2).abs() <= s.max_norm_deviation_mps2 {
            self.quiet_run += 1;
        } else {
            self.quiet_run = 0;
        }
        // The whole averaging window quasi-static (this also means the window is full).
        let quiet = self.quiet_run >= self.smooth[0].len();
        if quiet {
            self.diagnostics.quasi_static += 1;
        }
        for i in 0..3 {
            let m = self.smooth[i].update(accel_mps2[i]);
            if quiet {
                self.diagnostics.min_mps2[i] = self.diagnostics.min_mps2[i].min(m);
                self.diagnostics.max_mps2[i] = self.diagnostics.max_mps2[i].max(m);
            }
        }
    }

    /// The calibration, or why the data do not determine it.
    pub fn result(&self) -> Result<AccelCalibration, CalibrationError> {
        let s = &self.settings;
        if !(s.gravity_mps2.is_finite() && s.gravity_mps2 > 0.0) {
            return Err(CalibrationError::InvalidSettings(format!("gravity_mps2 = {}", s.gravity_mps2)));
        }
        let need = s.min_samples.max(self.smooth[0].len() as u64);
        if self.diagnostics.samples < need {
            return Err(CalibrationError::NotEnoughSamples { have: self.diagnostics.samples, need });
        }
        let lim = s.min_extreme_fraction * s.gravity_mps2;
        let (lo, hi) = (self.diagnostics.min_mps2, self.diagnostics.max_mps2);
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            if !(hi[i] >= lim && lo[i] <= -lim) {
                return Err(CalibrationError::InsufficientRotation(format!(
                    "accelerometer {axis} axis saw [{:.2}, {:.2}] m/s², needs beyond ±{lim:.2}",
                    lo[i], hi[i]
                )));
            }
        }
        Ok(AccelCalibration { offset_mps2: (hi + lo) / 2.0, half_range_mps2: (hi - lo) / 2.0, gravity_mps2: s.gravity_mps2 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Holds each axis up and down for 1 s at 50 Hz through a sensor with known bias and scale.
    fn six_pose(bias: Vector3<f64>, scale: Vector3<f64>, g: f64) -> Vec<Vector3<f64>> {
        let mut out = Vec::new();
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                let mut truth = Vector3::zeros();
                truth[axis] = sign * g;
                for _ in 0..50 {
                    out.push(truth.component_mul(&scale) + bias);
                }
            }
        }
        out
    }

    #[test]
    fn recovers_bias_and_scale() {
        let g = 9.80665;
        let bias = Vector3::new(0.2, -0.15, 0.3);
        let scale = Vector3::new(1.02, 0.97, 1.01);
        let mut c = AccelCalibrator::new(AccelCalibratorSettings::default());
        for a in six_pose(bias, scale, g) {
            c.update(&a);
        }
        let cal = c.result().unwrap();
        assert!((cal.offset_mps2 - bias).norm() < 1e-9);
        let up_x = Vector3::new(g, 0.0, 0.0).component_mul(&scale) + bias;
        assert!((cal.apply(&up_x) - Vector3::new(g, 0.0, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn single_spike_does_not_set_extremes() {
        let g = 9.80665;
        let mut c = AccelCalibrator::new(AccelCalibratorSettings::default());
        let mut data = six_pose(Vector3::zeros(), Vector3::repeat(1.0), g);
        data.insert(20, Vector3::new(40.0, 0.0, 0.0));
        for a in &data {
            c.update(a);
        }
        // The spike's window is not quasi-static: the extremes are those of gravity.
        assert!((c.diagnostics().max_mps2.x - g).abs() < 1e-9, "{:?}", c.diagnostics());
        let mut ungated = AccelCalibrator::new(AccelCalibratorSettings { max_norm_deviation_mps2: f64::INFINITY, ..Default::default() });
        for a in &data {
            ungated.update(a);
        }
        // Without the gate the 5-sample average still caps a 40 m/s² spike at (4g + 40)/5.
        assert!(ungated.diagnostics().max_mps2.x <= (4.0 * g + 40.0) / 5.0 + 1e-9);
        assert!(ungated.diagnostics().max_mps2.x > g + 1.0);
    }

    #[test]
    fn rejects_insufficient_rotation_and_bad_input() {
        let mut c = AccelCalibrator::new(AccelCalibratorSettings::default());
        for _ in 0..200 {
            c.update(&Vector3::new(0.0, 0.0, 9.81)); // lying flat: no axis turned
        }
        c.update(&Vector3::new(f64::NAN, 0.0, 0.0));
        assert_eq!(c.diagnostics().rejected_non_finite, 1);
        assert!(matches!(c.result(), Err(CalibrationError::InsufficientRotation(_))));
        let empty = AccelCalibrator::new(AccelCalibratorSettings::default());
        assert!(matches!(empty.result(), Err(CalibrationError::NotEnoughSamples { .. })));
    }
}
