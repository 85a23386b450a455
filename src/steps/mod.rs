//! Step detection on the accelerometer magnitude (the thesis's handheld detector).
//!
//! `|a|` is smoothed by a short moving average (low-pass), its slow baseline is tracked with an
//! EWMA (`E_t = α·Y_t + (1 − α)·E_{t−1}`, thesis α = 0.01) and removed, and a step is a peak of
//! the remaining signal above `threshold_mps2`, at least `min_interval_s` after the previous step.
//! A peak is confirmed when the signal falls back below `threshold_mps2 · release_fraction`, so
//! each step is reported a fraction of a step late, with the peak's own time stamp.
//!
//! This is the thesis baseline. [`windowed`] holds a position-robust windowed peak detector
//! (after the Oxford step counter); [`carry`] recognises how the phone is carried; and
//! [`StepMethod`] selects in [`crate::nav::HandheldSettings`] one detector, or (the default,
//! [`StepMethod::Auto`]) the one that suits the recognised carrying position.

pub mod carry;
pub mod windowed;

pub use carry::{CarryClassifier, CarryModel, CarryPosition, CarrySettings};
pub use windowed::{WindowedStepDetector, WindowedStepSettings};

use crate::signal::{Ewma, MovingAverage};
use serde::{Deserialize, Serialize};
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Which step detector a pipeline runs (JSON and JavaScript options: `"thesis"`, `"windowed"`,
/// `"auto"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepMethod {
    /// [`StepDetector`]: the thesis detector (moving average, EWMA baseline, fixed threshold).
    Thesis,
    /// [`WindowedStepDetector`]: windowed peak detection with a threshold relative to the local
    /// score statistics (Oxford-style), robust to the carrying position.
    Windowed,
    /// Both detectors run; the steps counted are those of the one [`StepMethod::for_position`]
    /// picks for the carrying position that [`carry::CarryClassifier`] recognises (the thesis
    /// detector until the first walking window is recognised). The default.
    #[default]
    Auto,
}

impl StepMethod {
    /// Every method, thesis first.
    pub const ALL: [StepMethod; 3] = [StepMethod::Thesis, StepMethod::Windowed, StepMethod::Auto];

    /// The method's name as the CLI and reports write it (`thesis`, `windowed`, `auto`).
    pub fn name(self) -> &'static str {
        match self {
            StepMethod::Thesis => "thesis",
            StepMethod::Windowed => "windowed",
            StepMethod::Auto => "auto",
        }
    }

    /// The detector [`StepMethod::Auto`] runs for a carrying position: the thesis detector in the
    /// hand (on the IPIN walks, phone held in front, it gives the better positions: 5.62 against
    /// 6.40 m p75, docs/accuracy.md) and in a swinging hand (3.4 % against 7.4 % count error on
    /// Oxford), the windowed one in pockets, bags and on the body (2-3 % against 2-17 %).
    pub fn for_position(position: carry::CarryPosition) -> StepMethod {
        use carry::CarryPosition::*;
        match position {
            Hand | Swinging => StepMethod::Thesis,
            Pocket | Bag | Body => StepMethod::Windowed,
        }
    }
}

impl std::str::FromStr for StepMethod {
    type Err = crate::settings::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "thesis" => Ok(StepMethod::Thesis),
            "windowed" => Ok(StepMethod::Windowed),
            "auto" => Ok(StepMethod::Auto),
            other => Err(crate::settings::UnknownName { what: "step detector", given: other.to_string(), expected: "thesis, windowed or auto" }),
        }
    }
}

/// Settings of the step detector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepDetectorSettings {
    /// Moving-average length, samples. Default 5 (0.1 s at 50 Hz).
    pub smoothing_samples: usize,
    /// EWMA factor of the baseline, per sample. Default 0.01 (thesis).
    pub baseline_alpha: f64,
    /// Smallest peak height above the baseline, m/s². Default 1.0.
    pub threshold_mps2: f64,
    /// A peak ends when the signal drops below `threshold · release_fraction`. Default 0.3.
    pub release_fraction: f64,
    /// Shortest time between two steps, s. Default 0.3 (at most 3.3 steps/s).
    pub min_interval_s: f64,
}

impl Default for StepDetectorSettings {
    fn default() -> Self {
        Self { smoothing_samples: 5, baseline_alpha: 0.01, threshold_mps2: 1.0, release_fraction: 0.3, min_interval_s: 0.3 }
    }
}

impl StepDetectorSettings {
    /// Checks the settings (1-256 smoothing samples, factors in (0, 1], positive threshold and interval).
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(1..=256).contains(&self.smoothing_samples) {
            return Err(SettingsError::new("smoothing_samples", self.smoothing_samples, "must be 1 to 256 samples"));
        }
        check_open_closed("baseline_alpha", self.baseline_alpha, 0.0, 1.0, "must be in (0, 1]")?;
        check_open_closed("threshold_mps2", self.threshold_mps2, 0.0, 100.0, "must be in (0, 100] m/s²")?;
        check_range("release_fraction", self.release_fraction, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("min_interval_s", self.min_interval_s, 0.0, 10.0, "must be in [0, 10] s")
    }
}


/// A detected step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Step {
    /// Time of the acceleration peak, s.
    pub t_s: f64,
    /// Peak height above the baseline, m/s².
    pub peak_mps2: f64,
}

/// Diagnostics of the detector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StepDetectorDiagnostics {
    /// Samples processed.
    pub samples: u64,
    /// Non-finite samples rejected.
    pub rejected: u64,
    /// Peaks dropped because they came sooner than `min_interval_s` after a step.
    pub too_soon: u64,
    /// Last detector signal (smoothed magnitude minus baseline), m/s².
    pub signal_mps2: f64,
}

/// Streaming peak step detector.
#[derive(Debug, Clone)]
pub struct StepDetector {
    settings: StepDetectorSettings,
    smooth: MovingAverage,
    baseline: Ewma,
    peak: Option<Step>,
    last_step_t_s: f64,
    steps: u64,
    diagnostics: StepDetectorDiagnostics,
}

impl StepDetector {
    /// A detector with `settings`.
    pub fn new(settings: StepDetectorSettings) -> Self {
        Self {
            settings,
            smooth: MovingAverage::new(settings.smoothing_samples),
            baseline: Ewma::new(settings.baseline_alpha),
            peak: None,
            last_step_t_s: f64::NEG_INFINITY,
            steps: 0,
            diagnostics: StepDetectorDiagnostics::default(),
        }
    }

    /// Feeds one accelerometer magnitude sample (m/s²) at `t_s`; returns a step when one is confirmed.
    pub fn update(&mut self, t_s: f64, accel_norm_mps2: f64) -> Option<Step> {
        if !t_s.is_finite() || !accel_norm_mps2.is_finite() {
            self.diagnostics.rejected += 1;
            return None;
        }
        self.diagnostics.samples += 1;
        let y = self.smooth.update(accel_norm_mps2);
        let base = self.baseline.update(y);
        let s = y - base;
        self.diagnostics.signal_mps2 = s;
        let th = self.settings.threshold_mps2;
        if s >= th {
            match &mut self.peak {
                Some(p) if p.peak_mps2 >= s => {}
                _ => self.peak = Some(Step { t_s, peak_mps2: s }),
            }
            return None;
        }
        if s < th * self.settings.release_fraction {
            if let Some(p) = self.peak.take() {
                if p.t_s - self.last_step_t_s >= self.settings.min_interval_s {
                    self.last_step_t_s = p.t_s;
                    self.steps += 1;
                    return Some(p);
                }
                self.diagnostics.too_soon += 1;
            }
        }
        None
    }

    /// Steps detected so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Diagnostics.
    pub fn diagnostics(&self) -> &StepDetectorDiagnostics {
        &self.diagnostics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn counts_a_sine_gait() {
        let mut d = StepDetector::new(StepDetectorSettings::default());
        let (f, rate) = (1.8, 100.0);
        let mut n = 0;
        for k in 0..(20.0 * rate) as usize {
            let t = k as f64 / rate;
            let a = 9.81 + 2.5 * (2.0 * std::f64::consts::PI * f * t).sin();
            n += d.update(t, a).is_some() as usize;
        }
        assert!((n as i64 - 36).abs() <= 1, "{n}");
    }
    #[test]
    fn still_phone_makes_no_steps_and_nan_is_rejected() {
        let mut d = StepDetector::new(StepDetectorSettings::default());
        for k in 0..1000 {
            assert!(d.update(k as f64 * 0.01, 9.81 + 0.05 * ((k * 7919) % 13) as f64 / 13.0).is_none());
        }
        assert!(d.update(10.0, f64::NAN).is_none());
        assert_eq!(d.diagnostics().rejected, 1);
    }
}
