//! Weinberg's step length (H. Weinberg, "Using the ADXL202 in pedometer and personal navigation
//! applications", Analog Devices AN-602, 2002): `SL = K · (a_max − a_min)^(1/4)`, with `a_max`
//! and `a_min` the extremes of the vertical acceleration over the step.
//!
//! The signal is the **vertical** linear acceleration in ENU (see [`super::StepLength::update`]),
//! not the magnitude: it is the bounce the model describes, and it does not depend on how the
//! phone is held. It is smoothed by a short moving average first (a single noisy sample would set
//! the extremes). The range is offset-free, so gravity errors do not matter.
use super::window::{SampleWindow, StepClock, StepSpan};
use super::{sanitize_positive, StepLength};
use crate::signal::MovingAverage;
use serde::Serialize;

/// Settings of the Weinberg model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WeinbergSettings {
    /// Scale `K`, m / (m/s²)^(1/4). Default 0.47: the middle of the values published for a
    /// hand-held or waist-worn phone with acceleration in m/s² (about 0.41-0.53); it is a person
    /// and device constant, so calibrate it with [`crate::eval::stride_calibration::calibrate_k`].
    pub k: f64,
    /// Moving-average length applied to the signal, samples. Default 5 (0.1 s at 50 Hz, as the
    /// step detector).
    pub smoothing_samples: usize,
    /// Longest span used for one step, s. Default 1.0 (slow walking, ~1 step/s).
    pub max_step_s: f64,
    /// Fewest samples a step needs; shorter steps get the fallback length. Default 5.
    pub min_samples: usize,
    /// History kept, samples (a step plus the detector's confirmation delay). Default 512.
    pub history_samples: usize,
    /// Length of a step that cannot be measured before any step could, m. Later such steps repeat
    /// the previous length. Default 0.7 (as the fixed model).
    pub fallback_step_length_m: f64,
}

impl Default for WeinbergSettings {
    fn default() -> Self {
        Self { k: 0.47, smoothing_samples: 5, max_step_s: 1.0, min_samples: 5, history_samples: 512, fallback_step_length_m: 0.7 }
    }
}

/// Diagnostics of the Weinberg model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct WeinbergDiagnostics {
    /// Samples accepted.
    pub samples: u64,
    /// Samples rejected (non-finite, or time going backwards).
    pub rejected: u64,
    /// Steps measured.
    pub steps: u64,
    /// Steps that got the fallback length (too few samples).
    pub fallbacks: u64,
    /// Steps whose start had already left the history.
    pub truncated: u64,
    /// `a_max − a_min` of the last measured step, m/s².
    pub last_range_mps2: f64,
    /// Samples and time span of the last step.
    pub last_span: StepSpan,
}

/// Weinberg step-length model.
#[derive(Debug, Clone)]
pub struct Weinberg {
    settings: WeinbergSettings,
    smooth: MovingAverage,
    window: SampleWindow,
    clock: StepClock,
    diagnostics: WeinbergDiagnostics,
}

impl Weinberg {
    /// A model with `settings`.
    pub fn new(settings: WeinbergSettings) -> Self {
        Self {
            settings,
            smooth: MovingAverage::new(settings.smoothing_samples),
            window: SampleWindow::new(settings.history_samples),
            clock: StepClock::new(),
            diagnostics: WeinbergDiagnostics::default(),
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &WeinbergSettings {
        &self.settings
    }

    /// Diagnostics.
    pub fn diagnostics(&self) -> &WeinbergDiagnostics {
        &self.diagnostics
    }

    /// `SL = K · range^(1/4)` for an acceleration range in m/s² (negative or NaN → 0).
    pub fn length_for_range_m(&self, range_mps2: f64) -> f64 {
        sanitize_positive(self.settings.k * sanitize_positive(range_mps2).powf(0.25))
    }
}

impl StepLength for Weinberg {
    fn update(&mut self, t_s: f64, vertical_accel_mps2: f64) {
        if !t_s.is_finite() || !vertical_accel_mps2.is_finite() || self.window.last_t_s().is_some_and(|t0| t_s < t0) {
            self.diagnostics.rejected += 1;
            return;
        }
        self.diagnostics.samples += 1;
        let a = self.smooth.update(vertical_accel_mps2);
        self.window.push(t_s, a);
    }

    fn step_length_m(&mut self, step_t_s: f64) -> f64 {
        let fallback = self.clock.fallback_m(self.settings.fallback_step_length_m);
        let Some(t0) = self.clock.begin(step_t_s, self.settings.max_step_s) else {
            self.diagnostics.fallbacks += 1;
            return fallback;
        };
        self.diagnostics.steps += 1;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let span = self.window.for_each_in(t0, step_t_s, |_, a| {
            lo = lo.min(a);
            hi = hi.max(a);
        });
        self.diagnostics.last_span = span;
        self.diagnostics.truncated += span.truncated as u64;
        if span.samples < self.settings.min_samples.max(2) {
            self.diagnostics.fallbacks += 1;
            return fallback;
        }
        self.diagnostics.last_range_mps2 = hi - lo;
        self.clock.measured(self.length_for_range_m(hi - lo))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stride::pendulum::tests::bounce;
    use std::f64::consts::PI;

    #[test]
    fn synthetic_bounce_gives_the_weinberg_length() {
        for &(h, f, rate) in &[(0.04, 1.8, 50.0), (0.06, 2.0, 100.0)] {
            // Range of a = (h/2)·ω²·cos(ωt) is h·ω².
            let range = h * (2.0 * PI * f).powi(2);
            let exact = WeinbergSettings { smoothing_samples: 1, ..Default::default() };
            let mut m = Weinberg::new(exact);
            let want = exact.k * range.powf(0.25);
            for sl in bounce(&mut m, h, f, rate, 0.3, 10) {
                // Sampling can miss the true extremes by at most 1 − cos(ω·dt/2) ≈ 1.6 % of the range
                // at 28 samples per period: ≤ 0.4 % on the fourth root.
                assert!((sl - want).abs() < 0.005 * want, "{sl} vs {want}");
            }
            // The default 5-sample smoothing attenuates a 1.8-2 Hz bounce by ≤ 5.5 % at 50-100 Hz
            // (|sin(πf·5/fs) / (5·sin(πf/fs))|): ≤ 1.5 % on the fourth root. The first step also
            // sees the smoother's start-up, so it is skipped.
            let mut m = Weinberg::new(WeinbergSettings::default());
            for sl in bounce(&mut m, h, f, rate, 0.3, 10).iter().skip(1) {
                assert!(*sl < want * 1.002 && *sl > want * 0.985, "{sl} vs {want}");
            }
        }
    }

    #[test]
    fn bad_input_is_counted_and_degenerate_steps_fall_back() {
        let mut m = Weinberg::new(WeinbergSettings::default());
        m.update(f64::NAN, 1.0);
        m.update(0.0, f64::NAN);
        assert_eq!(m.diagnostics().rejected, 2);
        assert_eq!(m.step_length_m(0.5), 0.7);
        assert_eq!(m.diagnostics().fallbacks, 1);
        assert_eq!(m.length_for_range_m(-1.0), 0.0);
        assert!((m.length_for_range_m(16.0) - 0.94).abs() < 1e-12);
    }
}
