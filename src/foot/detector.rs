//! Zero-velocity (stance) detection for a foot-mounted IMU.
//!
//! Two detectors over a sliding window of the last `window` IMU samples (causal: the decision
//! for the newest sample uses it and the `window − 1` before it, so a stance is recognised
//! `window − 1` samples after it begins; at 400 Hz and the default window that is 10 ms):
//!
//! * [`DetectorKind::Shoe`], the stance hypothesis optimal detector of Skog, Händel, Nilsson and
//!   Rantakokko ("Zero-velocity detection: an algorithm evaluation", IEEE TBME 2010), the one of
//!   OpenShoe and pyshoe: the generalised likelihood ratio statistic
//!   `T = 1/W · Σ_k ( ‖a_k − g·ā/‖ā‖‖² / σ_a² + ‖ω_k‖² / σ_ω² )` (ā the window's mean
//!   specific force) is compared with a threshold γ: stance when `T < γ`.
//! * [`DetectorKind::Magnitude`], the thesis detector: the magnitude of the specific force lies
//!   within a band around g and the angular rate is small. The thesis low-passes ‖a‖ first; here
//!   the window itself is the smoothing (every sample of the window must pass), which adds no
//!   lag: a lagging low-pass meets the swing's ‖a‖ ≈ g crossings and flags stance mid-swing.
//!
//! The window is a ring buffer allocated once at construction: no allocation per sample.

use nalgebra::Vector3;
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Which statistic decides stance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DetectorKind {
    /// SHOE / GLRT detector (Skog et al. 2010).
    #[default]
    Shoe,
    /// Low-passed specific-force magnitude near g plus gyroscope energy (the thesis detector).
    Magnitude,
}

/// Settings of the zero-velocity detector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZuptSettings {
    /// Detector. Default [`DetectorKind::Shoe`].
    pub kind: DetectorKind,
    /// Window length W, samples (clamped to 1..=1024). Default 5 (12.5 ms at 400 Hz; pyshoe's
    /// default window).
    pub window: usize,
    /// SHOE: accelerometer noise standard deviation σ_a, m/s². Default 0.01 (OpenShoe).
    pub sigma_accel_mps2: f64,
    /// SHOE: gyroscope noise standard deviation σ_ω, rad/s. Default 0.1°/s (OpenShoe).
    pub sigma_gyro_rps: f64,
    /// SHOE: threshold γ on the statistic (dimensionless). Default 3·10⁴ (OpenShoe's
    /// `gamma = 0.3e5`; with the σ above it means, e.g., a still accelerometer and ‖ω‖ < 17°/s,
    /// or a still gyroscope and a specific force within 1.7 m/s² of g along its mean direction).
    pub shoe_threshold: f64,
    /// Magnitude: half-width of the band around g that every ‖a‖ of the window must lie in,
    /// m/s². Default 0.5.
    pub accel_band_mps2: f64,
    /// Magnitude: bound on every ‖ω‖ of the window, rad/s. Default 0.5 (≈ 29°/s).
    pub gyro_max_rps: f64,
    /// Gravity magnitude g, m/s². Default 9.80665 (standard gravity).
    pub gravity_mps2: f64,
}

impl Default for ZuptSettings {
    fn default() -> Self {
        Self {
            kind: DetectorKind::Shoe,
            window: 5,
            sigma_accel_mps2: 0.01,
            sigma_gyro_rps: 0.1_f64.to_radians(),
            shoe_threshold: 3.0e4,
            accel_band_mps2: 0.5,
            gyro_max_rps: 0.5,
            gravity_mps2: 9.806_65,
        }
    }
}

impl ZuptSettings {
    /// Checks the settings (window 1-1024 samples, positive noises, threshold and bounds).
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(1..=1024).contains(&self.window) {
            return Err(SettingsError::new("window", self.window, "must be 1 to 1024 samples"));
        }
        check_open_closed("sigma_accel_mps2", self.sigma_accel_mps2, 0.0, 100.0, "must be in (0, 100] m/s²")?;
        check_open_closed("sigma_gyro_rps", self.sigma_gyro_rps, 0.0, 10.0, "must be in (0, 10] rad/s")?;
        check_open_closed("shoe_threshold", self.shoe_threshold, 0.0, 1e12, "must be in (0, 1e12]")?;
        check_open_closed("accel_band_mps2", self.accel_band_mps2, 0.0, 100.0, "must be in (0, 100] m/s²")?;
        check_open_closed("gyro_max_rps", self.gyro_max_rps, 0.0, 50.0, "must be in (0, 50] rad/s")?;
        check_range("gravity_mps2", self.gravity_mps2, 1.0, 20.0, "must be in [1, 20] m/s²")
    }
}


/// Largest accepted window, samples (bounds the one allocation).
pub const MAX_WINDOW: usize = 1024;

/// The streaming zero-velocity detector.
#[derive(Debug, Clone, PartialEq)]
pub struct ZuptDetector {
    settings: ZuptSettings,
    accel: Vec<Vector3<f64>>,
    gyro: Vec<Vector3<f64>>,
    next: usize,
    filled: usize,
    statistic: f64,
}

impl ZuptDetector {
    /// A detector with an empty window.
    pub fn new(settings: ZuptSettings) -> Self {
        let w = settings.window.clamp(1, MAX_WINDOW);
        Self {
            settings: ZuptSettings { window: w, ..settings },
            accel: vec![Vector3::zeros(); w],
            gyro: vec![Vector3::zeros(); w],
            next: 0,
            filled: 0,
            statistic: f64::NAN,
        }
    }

    /// Settings in use (window clamped).
    pub fn settings(&self) -> &ZuptSettings {
        &self.settings
    }

    /// Adds one IMU sample (specific force m/s², angular rate rad/s) and returns
    /// true when the window says the foot is at rest. Before the window is full it returns false.
    /// Inputs are assumed finite (the tracker checks them).
    pub fn update(&mut self, accel_mps2: &Vector3<f64>, gyro_rps: &Vector3<f64>) -> bool {
        let w = self.accel.len();
        self.accel[self.next] = *accel_mps2;
        self.gyro[self.next] = *gyro_rps;
        self.next = (self.next + 1) % w;
        self.filled = (self.filled + 1).min(w);
        if self.filled < w {
            self.statistic = f64::NAN;
            return false;
        }
        let s = &self.settings;
        match s.kind {
            DetectorKind::Shoe => {
                let mean = self.accel.iter().sum::<Vector3<f64>>() / w as f64;
                let up = mean.try_normalize(1e-12).unwrap_or_else(Vector3::z);
                let (sa2, sg2) = (s.sigma_accel_mps2.powi(2), s.sigma_gyro_rps.powi(2));
                let t: f64 = self
                    .accel
                    .iter()
                    .zip(&self.gyro)
                    .map(|(a, g)| (a - s.gravity_mps2 * up).norm_squared() / sa2 + g.norm_squared() / sg2)
                    .sum();
                self.statistic = t / w as f64;
                self.statistic < s.shoe_threshold
            }
            DetectorKind::Magnitude => {
                let dev = self.accel.iter().map(|a| (a.norm() - s.gravity_mps2).abs()).fold(0.0, f64::max);
                self.statistic = self.gyro.iter().map(|g| g.norm()).fold(0.0, f64::max);
                dev < s.accel_band_mps2 && self.statistic < s.gyro_max_rps
            }
        }
    }

    /// Mean specific force over the window, m/s² (`None` until the window is full): the gravity
    /// direction when at rest, used to initialise the attitude.
    pub fn mean_accel_mps2(&self) -> Option<Vector3<f64>> {
        (self.filled == self.accel.len()).then(|| self.accel.iter().sum::<Vector3<f64>>() / self.accel.len() as f64)
    }

    /// Last value of the statistic: SHOE's T, or the window's largest ‖ω‖ (rad/s) for
    /// [`DetectorKind::Magnitude`]; NaN until the window is full.
    pub fn statistic(&self) -> f64 {
        self.statistic
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn still_is_stance_and_motion_is_not() {
        for kind in [DetectorKind::Shoe, DetectorKind::Magnitude] {
            let mut d = ZuptDetector::new(ZuptSettings { kind, ..Default::default() });
            let g = Vector3::new(0.0, 0.0, 9.806_65);
            assert!(!d.update(&g, &Vector3::zeros()), "window not yet full");
            let mut still = false;
            for _ in 0..100 {
                still = d.update(&g, &Vector3::new(0.0, 0.001, 0.0));
            }
            assert!(still, "{kind:?}");
            // A swinging foot: 5 rad/s and 15 m/s² of specific force.
            let mut moving = true;
            for _ in 0..100 {
                moving = !d.update(&Vector3::new(10.0, 0.0, 11.0), &Vector3::new(0.0, 5.0, 0.0));
            }
            assert!(moving, "{kind:?}");
        }
    }
}
