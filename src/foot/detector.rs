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
//!
//! **Adaptive threshold** (SHOE, [`ZuptSettings::adaptive`]): one fixed γ does not fit every
//! gait and IMU. A stance while running is shorter and shakier than a walking one (its T an
//! order of magnitude higher), a foot on a stair steadier, and a noisier IMU raises the stance
//! floor. So γ follows the gait: over the last `adaptive_horizon_s` the detector keeps the
//! smallest and largest `log10 T` (the stance floor and the swing peak, kept per eighth of the
//! horizon in a fixed ring) and places γ at `adaptive_fraction` of the way between them in log
//! space, within `[adaptive_min_threshold, adaptive_max_threshold]`. When the horizon holds too
//! little contrast (standing still, or moving without stance) γ keeps its last value.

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
    /// Window length W, samples (clamped to 1..=1024). Default 8 (40 ms at 200 Hz, 20 ms at
    /// 400 Hz; chosen with the adaptive threshold, docs/foot.md; pyshoe's default is 5).
    pub window: usize,
    /// SHOE: accelerometer noise standard deviation σ_a, m/s². Default 0.01 (OpenShoe).
    pub sigma_accel_mps2: f64,
    /// SHOE: gyroscope noise standard deviation σ_ω, rad/s. Default 0.1°/s (OpenShoe).
    pub sigma_gyro_rps: f64,
    /// SHOE: threshold γ on the statistic (dimensionless; with `adaptive`, its starting value).
    /// Default 3·10⁴ (OpenShoe's `gamma = 0.3e5`; with the σ above it means, e.g., a still accelerometer and ‖ω‖ < 17°/s,
    /// or a still gyroscope and a specific force within 1.7 m/s² of g along its mean direction).
    pub shoe_threshold: f64,
    /// Magnitude: half-width of the band around g that every ‖a‖ of the window must lie in,
    /// m/s². Default 0.5.
    pub accel_band_mps2: f64,
    /// Magnitude: bound on every ‖ω‖ of the window, rad/s. Default 0.5 (≈ 29°/s).
    pub gyro_max_rps: f64,
    /// Gravity magnitude g, m/s². Default 9.80665 (standard gravity).
    pub gravity_mps2: f64,
    /// SHOE: let γ follow the gait (see the module documentation); `shoe_threshold` is then
    /// the starting value. Default true.
    pub adaptive: bool,
    /// Adaptive γ: position between the stance floor (0) and the swing peak (1) of `log10 T`,
    /// dimensionless, 0-1. Default 0.3 (fraction, window and horizon chosen together,
    /// docs/foot.md).
    pub adaptive_fraction: f64,
    /// Adaptive γ: the horizon over which floor and peak are taken, s (0.5-30). Default 0.75
    /// (shorter than a walking stride, so that the floor of a long stand is soon forgotten).
    pub adaptive_horizon_s: f64,
    /// Adaptive γ: least peak-to-floor contrast, decades of T, for γ to move. Default 2.
    pub adaptive_min_contrast: f64,
    /// Adaptive γ: lowest value. Default 10³.
    pub adaptive_min_threshold: f64,
    /// Adaptive γ: highest value. Default 10⁷.
    pub adaptive_max_threshold: f64,
}

impl Default for ZuptSettings {
    fn default() -> Self {
        Self {
            kind: DetectorKind::Shoe,
            window: 8,
            sigma_accel_mps2: 0.01,
            sigma_gyro_rps: 0.1_f64.to_radians(),
            shoe_threshold: 3.0e4,
            accel_band_mps2: 0.5,
            gyro_max_rps: 0.5,
            gravity_mps2: 9.806_65,
            adaptive: true,
            adaptive_fraction: 0.3,
            adaptive_horizon_s: 0.75,
            adaptive_min_contrast: 2.0,
            adaptive_min_threshold: 1e3,
            adaptive_max_threshold: 1e7,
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
        check_range("gravity_mps2", self.gravity_mps2, 1.0, 20.0, "must be in [1, 20] m/s²")?;
        check_range("adaptive_fraction", self.adaptive_fraction, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("adaptive_horizon_s", self.adaptive_horizon_s, 0.5, 30.0, "must be in [0.5, 30] s")?;
        check_range("adaptive_min_contrast", self.adaptive_min_contrast, 0.0, 12.0, "must be in [0, 12] decades")?;
        check_open_closed("adaptive_min_threshold", self.adaptive_min_threshold, 0.0, 1e12, "must be in (0, 1e12]")?;
        check_open_closed("adaptive_max_threshold", self.adaptive_max_threshold, 0.0, 1e12, "must be in (0, 1e12]")?;
        if self.adaptive_min_threshold > self.adaptive_max_threshold {
            return Err(SettingsError::new("adaptive_min_threshold", self.adaptive_min_threshold, "must not exceed adaptive_max_threshold"));
        }
        Ok(())
    }
}

/// Blocks of the adaptive threshold's horizon.
const BLOCKS: usize = 8;

/// Floor and peak of `log10 T` over the recent horizon, in [`BLOCKS`] blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Envelope {
    blocks: [(f64, f64); BLOCKS],
    next: usize,
    filled: usize,
    current: (f64, f64),
    current_s: f64,
}

impl Envelope {
    fn new() -> Self {
        Self { blocks: [(f64::INFINITY, f64::NEG_INFINITY); BLOCKS], next: 0, filled: 0, current: (f64::INFINITY, f64::NEG_INFINITY), current_s: 0.0 }
    }

    /// Adds one value; returns the horizon's (floor, peak) when a block has just completed.
    fn push(&mut self, log_t: f64, dt_s: f64, block_s: f64) -> Option<(f64, f64)> {
        self.current = (self.current.0.min(log_t), self.current.1.max(log_t));
        self.current_s += dt_s;
        if self.current_s < block_s {
            return None;
        }
        self.blocks[self.next] = self.current;
        self.next = (self.next + 1) % BLOCKS;
        self.filled = (self.filled + 1).min(BLOCKS);
        self.current = (f64::INFINITY, f64::NEG_INFINITY);
        self.current_s = 0.0;
        (self.filled == BLOCKS).then(|| {
            self.blocks.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| (lo.min(b.0), hi.max(b.1)))
        })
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
    threshold: f64,
    envelope: Envelope,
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
            threshold: settings.shoe_threshold,
            envelope: Envelope::new(),
        }
    }

    /// Settings in use (window clamped).
    pub fn settings(&self) -> &ZuptSettings {
        &self.settings
    }

    /// Adds one IMU sample (specific force m/s², angular rate rad/s, `dt_s` since the previous
    /// sample: it paces the adaptive threshold's horizon) and returns true when the window says
    /// the foot is at rest. Before the window is full it returns false. Inputs are assumed
    /// finite (the tracker checks them).
    pub fn update(&mut self, accel_mps2: &Vector3<f64>, gyro_rps: &Vector3<f64>, dt_s: f64) -> bool {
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
                if s.adaptive && self.statistic > 0.0 && dt_s.is_finite() && dt_s > 0.0 {
                    let block_s = s.adaptive_horizon_s / BLOCKS as f64;
                    if let Some((lo, hi)) = self.envelope.push(self.statistic.log10(), dt_s, block_s) {
                        if hi - lo >= s.adaptive_min_contrast {
                            let g = 10f64.powf(lo + s.adaptive_fraction * (hi - lo));
                            self.threshold = g.clamp(s.adaptive_min_threshold, s.adaptive_max_threshold);
                        }
                    }
                }
                self.statistic < self.threshold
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

    /// The SHOE threshold γ in use (`shoe_threshold`, or where the adaptive rule has moved it).
    pub fn threshold(&self) -> f64 {
        self.threshold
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
            assert!(!d.update(&g, &Vector3::zeros(), 0.005), "window not yet full");
            let mut still = false;
            for _ in 0..100 {
                still = d.update(&g, &Vector3::new(0.0, 0.001, 0.0), 0.005);
            }
            assert!(still, "{kind:?}");
            // A swinging foot: 5 rad/s and 15 m/s² of specific force.
            let mut moving = true;
            for _ in 0..100 {
                moving = !d.update(&Vector3::new(10.0, 0.0, 11.0), &Vector3::new(0.0, 5.0, 0.0), 0.005);
            }
            assert!(moving, "{kind:?}");
        }
    }

    /// A shaky stance (a foot rolling at 0.55 rad/s: T ≈ 10⁵, above the fixed γ of 3·10⁴)
    /// between fast swings (10 rad/s): the fixed threshold sees no stance, the adaptive one
    /// every stance and no swing sample, once its horizon has filled.
    #[test]
    fn the_adaptive_threshold_follows_a_shaky_gait() {
        let g = Vector3::new(0.0, 0.0, 9.806_65);
        let (dt, stance_n, swing_n) = (0.005, 60, 80);
        for adaptive in [false, true] {
            let mut d = ZuptDetector::new(ZuptSettings { adaptive, ..Default::default() });
            let (mut stance_hits, mut swing_hits) = (0, 0);
            for cycle in 0..10 {
                for k in 0..stance_n + swing_n {
                    let in_stance = k < stance_n;
                    let (a, w) = if in_stance {
                        (g, Vector3::new(0.0, 0.55, 0.0))
                    } else {
                        (Vector3::new(8.0, 0.0, 12.0), Vector3::new(0.0, 10.0, 0.0))
                    };
                    let at_rest = d.update(&a, &w, dt);
                    // Count from the third cycle, away from the window's edges.
                    if cycle >= 2 && (10..stance_n).contains(&k) && at_rest {
                        stance_hits += 1;
                    }
                    if cycle >= 2 && !in_stance && at_rest {
                        swing_hits += 1;
                    }
                }
            }
            let possible = 8 * (stance_n - 10);
            if adaptive {
                assert_eq!((stance_hits, swing_hits), (possible, 0), "γ = {}", d.threshold());
                assert!(d.threshold() > 1e5 && d.threshold() < 3e7, "{}", d.threshold());
            } else {
                assert_eq!((stance_hits, swing_hits), (0, 0));
                assert_eq!(d.threshold(), 3e4);
            }
        }
    }

    #[test]
    fn adaptive_settings_are_checked() {
        let bad = [
            ZuptSettings { adaptive_fraction: 1.5, ..Default::default() },
            ZuptSettings { adaptive_horizon_s: 0.1, ..Default::default() },
            ZuptSettings { adaptive_min_threshold: 1e8, ..Default::default() },
            ZuptSettings { adaptive_max_threshold: f64::NAN, ..Default::default() },
        ];
        for s in bad {
            assert!(s.validate().is_err(), "{s:?}");
        }
        assert!(ZuptSettings::default().validate().is_ok());
    }
}
