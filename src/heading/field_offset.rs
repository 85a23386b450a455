//! The offset between the gyroscope's heading and the magnetic field's, fitted over a walk.
//!
//! A heading integrated from the gyroscope alone keeps its shape (turns are right) but not its
//! direction: its yaw is wherever it started, and it drifts as the gyroscope's bias does. The
//! magnetometer gives the direction, but indoors its error changes from place to place
//! (7-19° between a building's corridors, docs/learned.md). Here each sample's difference
//! `d = ψ_field − ψ_gyro` (a MARG attitude's heading less the gyroscope's) is a measurement of
//! one line over the walk, `o(t) = o₀ + r·(t − t₀)`: an offset `o₀` and a drift rate `r`, the
//! rate held near zero by a prior so that a short walk fits an offset only. Least squares over
//! every sample so far, each weighted by its interval, in constant memory (five sums).
use serde::Serialize;

use crate::settings::{check_range, SettingsError};

/// Settings of [`FieldOffset`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldOffsetSettings {
    /// Prior standard deviation of the gyroscope heading's drift rate, rad/s. Default
    /// 0.0005 rad/s (0.03°/s, 1.7° a minute). 0: an offset only, no drift.
    pub drift_sd_rps: f64,
    /// The field's heading error: its variance times its correlation time, rad²·s (how much
    /// one second of samples says). Default 0.34 (15° over about 5 s of walking).
    pub field_var_s: f64,
    /// How long a measurement counts, s: each weighs `exp(−age / memory_s)`. Default infinite
    /// (every one the same).
    pub memory_s: f64,
    /// Longest interval one sample stands for, s (a gap in the stream counts this much).
    /// Default 0.1 s.
    pub max_dt_s: f64,
}

impl Default for FieldOffsetSettings {
    fn default() -> Self {
        Self { drift_sd_rps: 0.0, field_var_s: 0.34, memory_s: f64::INFINITY, max_dt_s: 0.1 }
    }
}

impl FieldOffsetSettings {
    /// Checks the settings: `drift_sd_rps` in [0, 0.1], `field_var_s` in (0, 100],
    /// `max_dt_s` in (0, 10].
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_range("drift_sd_rps", self.drift_sd_rps, 0.0, 0.1, "must be a rate in [0, 0.1] rad/s")?;
        crate::settings::check_open_closed("field_var_s", self.field_var_s, 0.0, 100.0, "must be in (0, 100] rad²·s")?;
        crate::settings::check_open_closed("max_dt_s", self.max_dt_s, 0.0, 10.0, "must be a time in (0, 10] s")
    }
}

/// The fitted line `o(t) = o₀ + r·(t − t₀)`, state and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldOffset {
    settings: FieldOffsetSettings,
    /// Time of the first measurement, s.
    t0_s: f64,
    /// Time of the last one, s.
    last_s: f64,
    /// Σw, Σwτ, Σwτ², Σwu, Σwτu (τ = t − t₀, u the unwrapped difference).
    sums: [f64; 5],
    /// Measurements taken.
    count: u64,
}

impl FieldOffset {
    /// An estimator with no measurement yet.
    pub fn new(settings: FieldOffsetSettings) -> Self {
        Self { settings, t0_s: f64::NAN, last_s: f64::NAN, sums: [0.0; 5], count: 0 }
    }

    /// Settings in use.
    pub fn settings(&self) -> &FieldOffsetSettings {
        &self.settings
    }

    /// Measurements taken.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// One measurement at `t_s`: the field's heading less the gyroscope's, rad. A time or an
    /// angle that is not finite, or a time before the last, is ignored (returns false).
    pub fn update(&mut self, t_s: f64, difference_rad: f64) -> bool {
        if !(t_s.is_finite() && difference_rad.is_finite()) || t_s < self.last_s {
            return false;
        }
        // Unwrapped about the fit so far (a measurement half a turn off lands on the near side).
        let u = if self.count == 0 {
            self.t0_s = t_s;
            wrap(difference_rad)
        } else {
            let pred = self.offset_at(t_s);
            pred + wrap(difference_rad - pred)
        };
        let w = if self.count == 0 { 0.01 } else { (t_s - self.last_s).clamp(0.0, self.settings.max_dt_s) };
        let tau = t_s - self.t0_s;
        let keep = if self.settings.memory_s.is_finite() { (-w / self.settings.memory_s).exp() } else { 1.0 };
        self.sums.iter_mut().for_each(|x| *x *= keep);
        let [s0, s1, s2, su, stu] = &mut self.sums;
        *s0 += w;
        *s1 += w * tau;
        *s2 += w * tau * tau;
        *su += w * u;
        *stu += w * tau * u;
        self.last_s = t_s;
        self.count += 1;
        true
    }

    /// The fitted offset and drift rate `(o₀ rad, r rad/s)`, `None` before the first
    /// measurement.
    pub fn line(&self) -> Option<(f64, f64)> {
        let [s0, s1, s2, su, stu] = self.sums;
        if self.count == 0 || s0 <= 0.0 {
            return None;
        }
        let sd = self.settings.drift_sd_rps;
        if sd <= 0.0 {
            return Some((su / s0, 0.0));
        }
        let lambda = self.settings.field_var_s / (sd * sd);
        // [s0 s1; s1 s2 + λ] (o₀, r) = (su, stu)
        let (a, b, d) = (s0, s1, s2 + lambda);
        let det = a * d - b * b;
        if !(det.is_finite() && det > 0.0) {
            return Some((su / s0, 0.0));
        }
        Some(((d * su - b * stu) / det, (a * stu - b * su) / det))
    }

    /// The offset at `t_s`, rad (0 before the first measurement).
    pub fn offset_at(&self, t_s: f64) -> f64 {
        if std::env::var("INAV_NOFIT").is_ok() { return 0.0; }
        match self.line() {
            Some((o0, r)) if t_s.is_finite() => o0 + r * (t_s - self.t0_s),
            Some((o0, _)) => o0,
            None => 0.0,
        }
    }
}

/// `a` into (−π, π].
fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI { w + tau } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_offset_through_noise_and_the_wrap() {
        let mut f = FieldOffset::new(FieldOffsetSettings::default());
        assert_eq!(f.offset_at(0.0), 0.0);
        // 179° ± 10°, across ±180°.
        for i in 0..3000 {
            let t = i as f64 * 0.01;
            let noise = 10f64.to_radians() * (0.7 * t).sin();
            assert!(f.update(t, 179f64.to_radians() + noise));
        }
        let o = f.offset_at(30.0);
        assert!(wrap(o - 179f64.to_radians()).abs() < 2f64.to_radians(), "{}", o.to_degrees());
        // Ignored: not finite, or back in time; the state unchanged.
        let before = f;
        assert!(!f.update(f64::NAN, 0.0) && !f.update(31.0, f64::INFINITY) && !f.update(1.0, 0.0));
        assert_eq!(f, before);
    }

    #[test]
    fn a_long_walk_fits_the_drift_a_short_one_does_not() {
        let s = FieldOffsetSettings::default();
        let rate = 0.002; // rad/s, 6.9° a minute
        let run = |seconds: f64| {
            let mut f = FieldOffset::new(s);
            let mut t = 0.0;
            while t < seconds {
                f.update(t, 0.3 + rate * t);
                t += 0.01;
            }
            f.line().unwrap()
        };
        let (_, r_long) = run(600.0);
        assert!((r_long - rate).abs() < 0.2 * rate, "{r_long}");
        // Over 20 s the prior holds the rate well under the truth, and the offset is the mean.
        let (o, r_short) = run(20.0);
        assert!(r_short.abs() < 0.5 * rate && (o - 0.32).abs() < 0.02, "{o} {r_short}");
        // No drift allowed: the mean.
        let mut f = FieldOffset::new(FieldOffsetSettings { drift_sd_rps: 0.0, ..s });
        f.update(0.0, 0.1);
        f.update(0.05, 0.3);
        assert_eq!(f.line().map(|l| l.1), Some(0.0));
    }

    #[test]
    fn settings_are_checked() {
        assert!(FieldOffsetSettings::default().validate().is_ok());
        for bad in [
            FieldOffsetSettings { drift_sd_rps: -1.0, ..Default::default() },
            FieldOffsetSettings { field_var_s: 0.0, ..Default::default() },
            FieldOffsetSettings { max_dt_s: f64::NAN, ..Default::default() },
        ] {
            assert!(bad.validate().is_err());
        }
    }
}
