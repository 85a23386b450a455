//! Heuristic drift elimination for a foot-mounted tracker (Borenstein's HDE, in its foot-mounted
//! form: Jiménez et al., "Improved heuristic drift elimination (iHDE) for pedestrian navigation
//! in complex buildings", IPIN 2011). Under zero-velocity updates alone the yaw is unobservable
//! and drifts; buildings are mostly walked along a few dominant directions. When the last
//! strides are straight, the newest one is pulled toward the nearest dominant direction.
//!
//! The dominant directions are a grid of `axes` directions (4: every 90°) anchored on the first
//! straight stretch of the walk (no floor plan needed). A stride off every direction by more
//! than `capture_rad` (a diagonal corridor, a curve) is left alone. The caller turns the
//! returned residual into a yaw measurement ([`crate::foot::Eskf::heading_update`]). Fixed
//! state: a ring of the last stride headings.

use crate::settings::{check_open_closed, check_range, SettingsError};
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// Largest `straight_strides`.
pub const MAX_STRAIGHT: usize = 8;

/// Settings of [`FootHde`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootHdeSettings {
    /// Apply it. Default true (docs/foot.md; it never acts in a room too small for three
    /// straight strides).
    pub enabled: bool,
    /// Strides in a row that must agree for the walk to count as straight (2-8). Default 3.
    pub straight_strides: usize,
    /// Largest deviation of those strides from their mean heading, rad. Default 5°.
    pub straight_tolerance_rad: f64,
    /// Largest distance from a dominant direction that is pulled in, rad. Default 10°.
    pub capture_rad: f64,
    /// Standard deviation of the yaw measurement, rad, (0, π]. Default 1° (a firm pull that
    /// still lets a curve through, docs/foot.md).
    pub sigma_rad: f64,
    /// Shortest stride that counts, m (a shorter one breaks the straight run). Default 0.5.
    pub min_stride_m: f64,
    /// Dominant directions in a full turn (1-8; 4: every 90°). Default 4.
    pub axes: u32,
}

impl Default for FootHdeSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            straight_strides: 3,
            straight_tolerance_rad: 5f64.to_radians(),
            capture_rad: 10f64.to_radians(),
            sigma_rad: 1f64.to_radians(),
            min_stride_m: 0.5,
            axes: 4,
        }
    }
}

impl FootHdeSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(2..=MAX_STRAIGHT).contains(&self.straight_strides) {
            return Err(SettingsError::new("hde.straight_strides", self.straight_strides, "must be 2 to 8"));
        }
        if !(1..=8).contains(&self.axes) {
            return Err(SettingsError::new("hde.axes", self.axes, "must be 1 to 8"));
        }
        check_open_closed("hde.straight_tolerance_rad", self.straight_tolerance_rad, 0.0, PI, "must be in (0, π] rad")?;
        check_open_closed("hde.capture_rad", self.capture_rad, 0.0, PI, "must be in (0, π] rad")?;
        check_open_closed("hde.sigma_rad", self.sigma_rad, 0.0, PI, "must be in (0, π] rad")?;
        check_range("hde.min_stride_m", self.min_stride_m, 0.0, 10.0, "must be in [0, 10] m")
    }
}

/// The drift eliminator's state.
#[derive(Debug, Clone, PartialEq)]
pub struct FootHde {
    settings: FootHdeSettings,
    ring: [f64; MAX_STRAIGHT],
    next: usize,
    filled: usize,
    reference_rad: Option<f64>,
    corrections: u64,
}

/// Angle wrapped to (−π, π].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

impl FootHde {
    /// A fresh state (no reference direction yet).
    pub fn new(settings: FootHdeSettings) -> Self {
        Self { settings, ring: [0.0; MAX_STRAIGHT], next: 0, filled: 0, reference_rad: None, corrections: 0 }
    }

    /// The anchor of the dominant directions, rad (after the first straight stretch).
    pub fn reference_rad(&self) -> Option<f64> {
        self.reference_rad
    }

    /// Corrections returned so far.
    pub fn corrections(&self) -> u64 {
        self.corrections
    }

    /// A new stride (heading rad, counter-clockwise from east; length m). Returns the yaw
    /// residual (nearest dominant direction minus this stride's heading, rad) when the walk is
    /// straight and near a dominant direction.
    pub fn stride(&mut self, heading_rad: f64, length_m: f64) -> Option<f64> {
        let s = self.settings;
        if !s.enabled || !heading_rad.is_finite() || !length_m.is_finite() {
            return None;
        }
        if length_m < s.min_stride_m {
            self.filled = 0;
            return None;
        }
        self.ring[self.next] = heading_rad;
        self.next = (self.next + 1) % s.straight_strides;
        self.filled = (self.filled + 1).min(s.straight_strides);
        if self.filled < s.straight_strides {
            return None;
        }
        let run = &self.ring[..s.straight_strides];
        let (sy, sx) = run.iter().fold((0.0, 0.0), |(y, x), h| (y + h.sin(), x + h.cos()));
        let mean = sy.atan2(sx);
        if run.iter().any(|h| wrap(h - mean).abs() > s.straight_tolerance_rad) {
            return None;
        }
        let step = TAU / s.axes as f64;
        let Some(reference) = self.reference_rad else {
            self.reference_rad = Some(mean.rem_euclid(step));
            return None;
        };
        let nearest = reference + ((heading_rad - reference) / step).round() * step;
        let r = wrap(nearest - heading_rad);
        (r.abs() <= s.capture_rad).then(|| {
            self.corrections += 1;
            r
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on() -> FootHde {
        FootHde::new(FootHdeSettings { enabled: true, ..Default::default() })
    }

    #[test]
    fn the_first_straight_stretch_anchors_the_grid_and_later_ones_are_pulled_in() {
        let mut h = on();
        let d = |x: f64| x.to_radians();
        // First straight stretch at 30°: anchors the grid 30°, 120°, 210°, 300°.
        for _ in 0..3 {
            assert_eq!(h.stride(d(30.0), 1.3), None);
        }
        assert!((h.reference_rad().unwrap() - d(30.0)).abs() < 1e-12);
        // Walking at 124° (4° of drift from 120°): pulled back by −4° once the run is straight.
        assert_eq!(h.stride(d(124.0), 1.3), None);
        assert_eq!(h.stride(d(124.0), 1.3), None);
        let r = h.stride(d(124.0), 1.3).unwrap();
        assert!((r - d(-4.0)).abs() < 1e-9, "{}", r.to_degrees());
        // A diagonal (75°, 45° from both neighbours) is left alone; so is a curve.
        for _ in 0..3 {
            assert_eq!(h.stride(d(75.0), 1.3), None);
        }
        for k in 0..3 {
            assert_eq!(h.stride(d(200.0 + 10.0 * k as f64), 1.3), None);
        }
        // A short stride breaks the run.
        h.stride(d(210.0), 1.3);
        h.stride(d(210.0), 1.3);
        assert_eq!(h.stride(d(210.0), 0.2), None);
        assert_eq!(h.stride(d(210.0), 1.3), None);
        assert_eq!(h.corrections(), 1);
    }

    #[test]
    fn off_when_disabled_and_any_input_is_safe() {
        let mut h = FootHde::new(FootHdeSettings { enabled: false, ..Default::default() });
        for _ in 0..5 {
            assert_eq!(h.stride(0.0, 1.0), None);
        }
        let mut h = on();
        for v in [f64::NAN, f64::INFINITY, -1e300, 1e300] {
            assert_eq!(h.stride(v, 1.0), None);
            assert_eq!(h.stride(0.0, v), None);
        }
        assert!(FootHdeSettings { straight_strides: 9, ..Default::default() }.validate().is_err());
        assert!(FootHdeSettings { axes: 0, ..Default::default() }.validate().is_err());
        assert!(FootHdeSettings::default().validate().is_ok());
    }
}
