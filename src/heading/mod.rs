//! Walking heading per step, from the attitude.
//!
//! The device's forward heading ([`crate::attitude::madgwick::forward_heading_rad`]) sways with
//! every step; the step's heading is the circular mean of the attitude headings sampled since
//! the previous step, plus a fixed offset (magnetic declination, or a mounting angle).
use serde::Serialize;
use crate::settings::{check_range, SettingsError};

pub mod axis;
pub mod field_offset;
pub mod straight;

/// Settings of the step-heading estimator.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct HeadingSettings {
    /// Added to every heading, rad (counter-clockwise positive). Default 0. For magnetic
    /// declination D (east positive) of a MARG heading, use `−D`: true azimuth = magnetic + D,
    /// and ENU angles run the other way.
    pub offset_rad: f64,
}

impl HeadingSettings {
    /// Checks the settings: `offset_rad` finite, within ±2π.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let tau = std::f64::consts::TAU;
        check_range("offset_rad", self.offset_rad, -tau, tau, "must be in [-2π, 2π] rad")
    }
}


/// Circular mean of the attitude heading over the current step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepHeading {
    settings: HeadingSettings,
    sum_cos: f64,
    sum_sin: f64,
    last_rad: f64,
}

impl StepHeading {
    /// An estimator with `settings`.
    pub fn new(settings: HeadingSettings) -> Self {
        Self { settings, ..Default::default() }
    }
    /// Adds one attitude heading sample, rad; non-finite samples are ignored.
    pub fn update(&mut self, heading_rad: f64) {
        if heading_rad.is_finite() {
            self.sum_cos += heading_rad.cos();
            self.sum_sin += heading_rad.sin();
            self.last_rad = heading_rad;
        }
    }
    /// Heading of the step just completed (offset applied), and a reset for the next step.
    pub fn finish_step(&mut self) -> f64 {
        let h = if self.sum_cos == 0.0 && self.sum_sin == 0.0 { self.last_rad } else { self.sum_sin.atan2(self.sum_cos) };
        self.sum_cos = 0.0;
        self.sum_sin = 0.0;
        wrap_pi(h + self.settings.offset_rad)
    }
}

/// Wraps an angle to `(−π, π]`.
pub fn wrap_pi(a: f64) -> f64 {
    let w = a.sin().atan2(a.cos());
    if w == -std::f64::consts::PI { std::f64::consts::PI } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn circular_mean_across_the_wrap() {
        let mut h = StepHeading::new(HeadingSettings::default());
        h.update(3.1);
        h.update(-3.1);
        assert!((h.finish_step().abs() - std::f64::consts::PI).abs() < 1e-9);
    }
}
