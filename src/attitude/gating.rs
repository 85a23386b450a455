//! Deciding, per sample, which corrections the attitude filter may trust.
//!
//! * **Accelerometer**: its correction assumes it measures gravity only. While `| |a| − g |`
//!   exceeds `accel_tolerance_mps2` (a heel strike, a swing) the filter integrates the gyroscope only.
//! * **Magnetometer**: indoors, steel bends the field. A disturbance shows as a field norm or a dip
//!   angle (inclination below the horizon) away from the undisturbed reference. The reference is
//!   either given (e.g. from the World Magnetic Model at the site) or learnt as the median over the
//!   first `learn_samples` samples (the calibration phase of a log, or the user's first seconds).
//!   While disturbed, and for `hold_s` after, the MARG filter does IMU updates: heading then drifts
//!   with the gyroscope for a while instead of jumping with the steel.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Undisturbed magnetic field at the site.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MagneticReference {
    /// Field strength, µT.
    pub norm_ut: f64,
    /// Dip (inclination), rad, positive below the horizon.
    pub dip_rad: f64,
}

/// Settings of the gate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GatingSettings {
    /// Largest `| |a| − g |` with which the accelerometer still corrects, m/s², > 0 (∞: off).
    /// Default 3.0: above the 2-3 m/s² bounce of ordinary handheld walking, so that only shocks
    /// and swings are gated (docs/accuracy.md, "Attitude gating").
    pub accel_tolerance_mps2: f64,
    /// Gravity, m/s². Default 9.81.
    pub gravity_mps2: f64,
    /// Whether the magnetometer is gated at all. Default false: indoors the gate keeps the
    /// magnetometer out most of the time, which costs the absolute heading that a user who only
    /// knows where they start needs (docs/accuracy.md, "Attitude gating").
    pub mag_gating: bool,
    /// Largest relative deviation of the field norm from the reference. Default 0.15 (indoor
    /// undisturbed fields vary by a few percent; steel structures change it by tens of percent).
    pub mag_norm_tolerance: f64,
    /// Largest deviation of the dip angle from the reference, rad. Default 8° (0.14 rad).
    pub mag_dip_tolerance_rad: f64,
    /// Time the magnetometer stays distrusted after the last disturbed sample, s. Default 1.
    pub hold_s: f64,
    /// Known reference; `None` learns it from the first `learn_samples` samples. Default `None`.
    pub reference: Option<MagneticReference>,
    /// Samples used to learn the reference (at most 1024). Default 1000 (20 s at 50 Hz).
    pub learn_samples: usize,
}

impl Default for GatingSettings {
    fn default() -> Self {
        Self {
            accel_tolerance_mps2: 3.0,
            gravity_mps2: 9.81,
            mag_gating: false,
            mag_norm_tolerance: 0.15,
            mag_dip_tolerance_rad: 8f64.to_radians(),
            hold_s: 1.0,
            reference: None,
            learn_samples: 1000,
        }
    }
}

impl GatingSettings {
    /// Checks the settings (tolerances positive, gravity 1-20 m/s², 1-1024 learning samples).
    pub fn validate(&self) -> Result<(), SettingsError> {
        // Infinity is allowed: it turns the accelerometer gate off (see `disabled`).
        if self.accel_tolerance_mps2.is_nan() || self.accel_tolerance_mps2 <= 0.0 {
            return Err(SettingsError::new("accel_tolerance_mps2", self.accel_tolerance_mps2, "must be positive, m/s² (inf: never gate)"));
        }
        check_range("gravity_mps2", self.gravity_mps2, 1.0, 20.0, "must be in [1, 20] m/s²")?;
        check_open_closed("mag_norm_tolerance", self.mag_norm_tolerance, 0.0, 10.0, "must be in (0, 10] (relative)")?;
        check_open_closed("mag_dip_tolerance_rad", self.mag_dip_tolerance_rad, 0.0, std::f64::consts::PI, "must be in (0, π] rad")?;
        check_range("hold_s", self.hold_s, 0.0, 3600.0, "must be in [0, 3600] s")?;
        if !(1..=1024).contains(&self.learn_samples) {
            return Err(SettingsError::new("learn_samples", self.learn_samples, "must be 1 to 1024 samples"));
        }
        Ok(())
    }
}


impl GatingSettings {
    /// A gate that trusts every sample: plain Madgwick.
    pub fn disabled() -> Self {
        Self { accel_tolerance_mps2: f64::INFINITY, mag_gating: false, ..Self::default() }
    }
}

/// Which corrections to apply to this update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct GateDecision {
    /// Use the accelerometer correction.
    pub use_accel: bool,
    /// Use the magnetometer correction.
    pub use_mag: bool,
}

/// Diagnostics of the gate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct GatingDiagnostics {
    /// Decisions made.
    pub decisions: u64,
    /// Decisions without the accelerometer.
    pub accel_gated: u64,
    /// Decisions without the magnetometer (disturbance or hold).
    pub mag_gated: u64,
    /// Last field norm, µT.
    pub mag_norm_ut: f64,
    /// Last dip, rad.
    pub mag_dip_rad: f64,
}

/// Maximum learning window (fixed buffer, allocated once).
const MAX_LEARN: usize = 1024;

/// The gate's state.
#[derive(Debug, Clone)]
pub struct Gating {
    settings: GatingSettings,
    reference: Option<MagneticReference>,
    learn_norm: Vec<f64>,
    learn_dip: Vec<f64>,
    disturbed_until_s: f64,
    diagnostics: GatingDiagnostics,
}

impl Gating {
    /// A gate with `settings`.
    pub fn new(settings: GatingSettings) -> Self {
        let n = if settings.reference.is_some() { 0 } else { settings.learn_samples.clamp(1, MAX_LEARN) };
        Self {
            settings,
            reference: settings.reference,
            learn_norm: Vec::with_capacity(n),
            learn_dip: Vec::with_capacity(n),
            disturbed_until_s: f64::NEG_INFINITY,
            diagnostics: GatingDiagnostics::default(),
        }
    }

    /// The reference in use, once known.
    pub fn reference(&self) -> Option<MagneticReference> {
        self.reference
    }

    /// Diagnostics.
    pub fn diagnostics(&self) -> &GatingDiagnostics {
        &self.diagnostics
    }

    /// Decides for one update at `t_s`, given the current attitude (device → any earth frame
    /// with z up) and the latest accelerometer and magnetometer samples.
    pub fn decide(
        &mut self,
        t_s: f64,
        device_to_earth: &UnitQuaternion<f64>,
        accel_mps2: &Vector3<f64>,
        mag_ut: Option<&Vector3<f64>>,
    ) -> GateDecision {
        self.diagnostics.decisions += 1;
        let s = &self.settings;
        let use_accel = (accel_mps2.norm() - s.gravity_mps2).abs() <= s.accel_tolerance_mps2;
        let mut use_mag = mag_ut.is_some();
        if let (Some(m), true) = (mag_ut, s.mag_gating) {
            let norm = m.norm();
            let up_device = device_to_earth.inverse() * Vector3::z();
            // Dip: angle of the field below the horizontal plane.
            let dip = if norm > 0.0 { (-(m.dot(&up_device)) / norm).clamp(-1.0, 1.0).asin() } else { 0.0 };
            self.diagnostics.mag_norm_ut = norm;
            self.diagnostics.mag_dip_rad = dip;
            match self.reference {
                Some(r) => {
                    let disturbed = (norm / r.norm_ut - 1.0).abs() > s.mag_norm_tolerance
                        || (dip - r.dip_rad).abs() > s.mag_dip_tolerance_rad;
                    if disturbed {
                        self.disturbed_until_s = t_s + s.hold_s;
                    }
                    use_mag = t_s > self.disturbed_until_s;
                }
                None => {
                    if norm.is_finite() && norm > 0.0 && self.learn_norm.len() < self.learn_norm.capacity() {
                        self.learn_norm.push(norm);
                        self.learn_dip.push(dip);
                    }
                    if self.learn_norm.len() == self.learn_norm.capacity() {
                        self.reference = Some(MagneticReference { norm_ut: median(&mut self.learn_norm), dip_rad: median(&mut self.learn_dip) });
                    }
                }
            }
        }
        self.diagnostics.accel_gated += (!use_accel) as u64;
        self.diagnostics.mag_gated += (mag_ut.is_some() && !use_mag) as u64;
        GateDecision { use_accel, use_mag }
    }
}

/// Median by sorting in place (once per learning window, not per sample).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat() -> UnitQuaternion<f64> {
        UnitQuaternion::identity()
    }

    #[test]
    fn learns_reference_then_flags_steel() {
        let mut g = Gating::new(GatingSettings { learn_samples: 10, hold_s: 0.5, mag_gating: true, ..Default::default() });
        let a = Vector3::new(0.0, 0.0, 9.81);
        // Earth field for a flat phone: 20 µT horizontal, 43 µT down → dip ≈ 65°.
        let earth = Vector3::new(0.0, 20.0, -43.0);
        for k in 0..10 {
            assert!(g.decide(k as f64 * 0.02, &flat(), &a, Some(&earth)).use_mag);
        }
        let r = g.reference().unwrap();
        assert!((r.norm_ut - earth.norm()).abs() < 1e-9);
        assert!((r.dip_rad.to_degrees() - 65.05).abs() < 0.1, "{}", r.dip_rad.to_degrees());
        // A steel beam doubles the horizontal field: norm +20 %, dip changes.
        let steel = Vector3::new(15.0, 35.0, -43.0);
        assert!(!g.decide(1.0, &flat(), &a, Some(&steel)).use_mag);
        // Back to normal, but held for 0.5 s.
        assert!(!g.decide(1.2, &flat(), &a, Some(&earth)).use_mag);
        assert!(g.decide(1.6, &flat(), &a, Some(&earth)).use_mag);
        assert_eq!(g.diagnostics().mag_gated, 2);
    }

    #[test]
    fn accelerometer_far_from_g_is_gated() {
        let mut g = Gating::new(GatingSettings::default());
        assert!(g.decide(0.0, &flat(), &Vector3::new(0.0, 0.0, 9.9), None).use_accel);
        assert!(!g.decide(0.0, &flat(), &Vector3::new(0.0, 5.0, 14.5), None).use_accel);
        assert!(!g.decide(0.0, &flat(), &Vector3::new(f64::NAN, 0.0, 9.8), None).use_accel);
    }
}
