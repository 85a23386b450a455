//! The offset from the gyroscope's heading to the magnetic field's, fitted over a walk.
//!
//! A heading integrated from the gyroscope alone keeps its shape (turns are right) but not its
//! direction: its yaw is wherever it started, and a gyroscope with a bias turns it steadily. The
//! magnetometer gives the direction, but indoors its error changes from place to place (7-19°
//! between a building's corridors, docs/learned.md). Each measurement here is the turn about
//! the vertical from the gyroscope's attitude to a MARG attitude of the same device, `d`, and
//! the fit is
//!
//! `d(t) = o₀ + c·U(t)`, with `U(t) = ∫ up(t) dt`
//!
//! where `up` is the vertical in the device's frame: a constant gyroscope bias `b` (device
//! frame, rad/s) turns the gyroscope's yaw by `b·up` each second, so `c = −b`. The bias terms
//! are used only when they explain the measurements far better than an offset alone (an F test
//! over the walk's effective number of independent measurements, the field's errors being
//! correlated over seconds): on a calibrated gyroscope the walk is drawn at one offset, the mean
//! of the field's errors over every place walked through. Least squares over every measurement
//! so far, each weighted by its interval, in constant memory.
use nalgebra::{Matrix4, Vector3, Vector4};
use serde::Serialize;

use super::wrap_pi as wrap;
use crate::settings::{check_open_closed, SettingsError};

/// Settings of [`FieldOffset`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldOffsetSettings {
    /// How long the field's heading error stays alike, s: a walk of `T` seconds holds about
    /// `T / field_correlation_s` independent measurements. Default 5 s (a few metres of
    /// walking).
    pub field_correlation_s: f64,
    /// The F statistic above which the gyroscope's bias is fitted as well, dimensionless.
    /// Default 30 (chosen on the tuning walks, docs/learned.md); infinite: an offset only.
    pub bias_f_threshold: f64,
    /// Longest interval one measurement stands for, s (a gap in the stream counts this much).
    /// Default 0.1 s.
    pub max_dt_s: f64,
}

impl Default for FieldOffsetSettings {
    fn default() -> Self {
        Self { field_correlation_s: 5.0, bias_f_threshold: 30.0, max_dt_s: 0.1 }
    }
}

impl FieldOffsetSettings {
    /// Checks the settings: `field_correlation_s` in (0, 600] s, `bias_f_threshold` above 0
    /// (infinite allowed), `max_dt_s` in (0, 10] s.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("field_correlation_s", self.field_correlation_s, 0.0, 600.0, "must be a time in (0, 600] s")?;
        if !(self.bias_f_threshold > 0.0) {
            return Err(SettingsError::new("bias_f_threshold", self.bias_f_threshold.to_string(), "must be above 0 (infinite: no bias)"));
        }
        check_open_closed("max_dt_s", self.max_dt_s, 0.0, 10.0, "must be a time in (0, 10] s")
    }
}

/// The fitted offset, state and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldOffset {
    settings: FieldOffsetSettings,
    /// `U`, rad·s per rad/s of bias (s).
    up_integral_s: Vector3<f64>,
    /// Time of the last measurement, s.
    last_s: f64,
    /// The last measurement, unwrapped (continuous with those before), rad.
    last_rad: f64,
    /// Σw·x·xᵀ, Σw·x·d, Σw·d² for the regressors x = (1, U).
    xx: Matrix4<f64>,
    xd: Vector4<f64>,
    dd: f64,
    count: u64,
    /// The fit: (o₀, c) and whether the bias terms are in it.
    fit: Option<(Vector4<f64>, bool)>,
}

impl FieldOffset {
    /// An estimator with no measurement yet.
    pub fn new(settings: FieldOffsetSettings) -> Self {
        Self {
            settings,
            up_integral_s: Vector3::zeros(),
            last_s: f64::NAN,
            last_rad: 0.0,
            xx: Matrix4::zeros(),
            xd: Vector4::zeros(),
            dd: 0.0,
            count: 0,
            fit: None,
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &FieldOffsetSettings {
        &self.settings
    }

    /// Measurements taken.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// `U` now: the integral of the device's vertical (device frame) over the measurements, s.
    pub fn up_integral_s(&self) -> Vector3<f64> {
        self.up_integral_s
    }

    /// One measurement at `t_s`: the turn about the vertical from the gyroscope's attitude to
    /// the field's, rad, with `up` the vertical in the device's frame (a unit vector). Not
    /// finite, or a time before the last: ignored (returns false, nothing changed).
    pub fn update(&mut self, t_s: f64, turn_rad: f64, up: &Vector3<f64>) -> bool {
        if !(t_s.is_finite() && turn_rad.is_finite() && up.iter().all(|v| v.is_finite())) || t_s < self.last_s {
            return false;
        }
        let (w, d) = if self.count == 0 {
            (0.01, wrap(turn_rad))
        } else {
            ((t_s - self.last_s).clamp(0.0, self.settings.max_dt_s), self.last_rad + wrap(turn_rad - self.last_rad))
        };
        self.up_integral_s += w * up;
        let x = Vector4::new(1.0, self.up_integral_s.x, self.up_integral_s.y, self.up_integral_s.z);
        self.xx += w * x * x.transpose();
        self.xd += w * d * x;
        self.dd += w * d * d;
        (self.last_rad, self.last_s) = (d, t_s);
        self.count += 1;
        self.fit = None;
        true
    }

    /// Solves the fit (once after new measurements; cheap before that): `(o₀, c)` and whether
    /// the bias terms are used. `None` before the first measurement.
    pub fn solve(&mut self) -> Option<(Vector4<f64>, bool)> {
        if self.fit.is_none() {
            self.fit = self.fitted();
        }
        self.fit
    }

    fn fitted(&self) -> Option<(Vector4<f64>, bool)> {
        let s0 = self.xx[(0, 0)];
        if self.count == 0 || !(s0 > 0.0) {
            return None;
        }
        let mean = self.xd[0] / s0;
        let offset_only = (Vector4::new(mean, 0.0, 0.0, 0.0), false);
        // A tiny ridge on the bias terms keeps a walk held in one pose (U along one axis) solvable.
        let ridge = Matrix4::from_diagonal(&Vector4::new(0.0, 1e-6, 1e-6, 1e-6));
        let Some(x) = (self.xx + ridge).try_inverse().map(|inv| inv * self.xd) else { return Some(offset_only) };
        let rss0 = (self.dd - self.xd[0] * mean).max(0.0);
        let rss1 = (self.dd - x.dot(&self.xd)).max(1e-12);
        let n = (s0 / self.settings.field_correlation_s - 4.0).max(1.0);
        let f = ((rss0 - rss1) / 3.0) / (rss1 / n);
        Some(if f > self.settings.bias_f_threshold && x.iter().all(|v| v.is_finite()) { (x, true) } else { offset_only })
    }

    /// The offset at a time whose `U` was `up_integral_s`, rad (0 before the first
    /// measurement). Call [`Self::solve`] after new measurements.
    pub fn offset_rad(&self, up_integral_s: &Vector3<f64>) -> f64 {
        match self.fit {
            Some((x, true)) => x[0] + x[1] * up_integral_s.x + x[2] * up_integral_s.y + x[3] * up_integral_s.z,
            Some((x, false)) => x[0],
            None => 0.0,
        }
    }

    /// The gyroscope's bias fitted (device frame, rad/s), when it is in the fit.
    pub fn bias_rps(&self) -> Option<Vector3<f64>> {
        match self.fit {
            Some((x, true)) => Some(-Vector3::new(x[1], x[2], x[3])),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Measurements every 10 ms for `seconds`: the offset `o`, the field's error a slow
    /// 10° swing, and the gyroscope's yaw turned by a bias `b` (device frame) with the phone
    /// tilted from flat to upright and back.
    fn walk(seconds: f64, o: f64, b: Vector3<f64>) -> FieldOffset {
        let mut f = FieldOffset::new(FieldOffsetSettings::default());
        let (mut t, mut yaw_error) = (0.0, 0.0);
        while t < seconds {
            let tilt = 0.7 * (t / 40.0).sin();
            let up = Vector3::new(0.0, tilt.sin(), tilt.cos());
            yaw_error += b.dot(&up) * 0.01;
            let field = 10f64.to_radians() * (0.3 * t).sin();
            assert!(f.update(t, o + field - yaw_error, &up));
            t += 0.01;
        }
        f.solve();
        f
    }

    #[test]
    fn a_calibrated_gyroscope_gets_one_offset_through_the_wrap() {
        let o = 179f64.to_radians();
        let f = walk(60.0, o, Vector3::zeros());
        assert!(f.bias_rps().is_none());
        let got = f.offset_rad(&f.up_integral_s());
        assert!(wrap(got - o).abs() < 1.5f64.to_radians(), "{}", got.to_degrees());
    }

    #[test]
    fn a_biased_gyroscope_is_fitted_and_followed() {
        // 1.5°/s about the device's z axis and 0.5°/s about x: 250° of yaw over the walk.
        let b = Vector3::new(0.5, 0.0, 1.5).map(f64::to_radians);
        let f = walk(200.0, 0.3, b);
        let fitted = f.bias_rps().expect("the bias is significant");
        assert!((fitted.z - b.z).abs() < 0.1f64.to_radians(), "{fitted:?}");
        // At the walk's end the offset follows the gyroscope's accumulated turn.
        let u = f.up_integral_s();
        let want = 0.3 - b.dot(&u);
        assert!(wrap(f.offset_rad(&u) - want).abs() < 3f64.to_radians(), "{} vs {}", f.offset_rad(&u).to_degrees(), want.to_degrees());
    }

    #[test]
    fn bad_measurements_change_nothing_and_settings_are_checked() {
        let mut f = walk(5.0, 0.1, Vector3::zeros());
        let before = f;
        assert!(!f.update(f64::NAN, 0.0, &Vector3::z()));
        assert!(!f.update(6.0, f64::INFINITY, &Vector3::z()));
        assert!(!f.update(6.0, 0.0, &Vector3::new(f64::NAN, 0.0, 1.0)));
        assert!(!f.update(1.0, 0.0, &Vector3::z()));
        assert_eq!(f, before);
        assert_eq!(FieldOffset::new(FieldOffsetSettings::default()).offset_rad(&Vector3::zeros()), 0.0);
        assert!(FieldOffsetSettings::default().validate().is_ok());
        assert!(FieldOffsetSettings { bias_f_threshold: f64::INFINITY, ..Default::default() }.validate().is_ok());
        for bad in [
            FieldOffsetSettings { field_correlation_s: 0.0, ..Default::default() },
            FieldOffsetSettings { bias_f_threshold: f64::NAN, ..Default::default() },
            FieldOffsetSettings { bias_f_threshold: -1.0, ..Default::default() },
            FieldOffsetSettings { max_dt_s: 11.0, ..Default::default() },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
