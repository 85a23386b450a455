//! Inverted pendulum step length (Alvarez et al. 2006, "Accelerometry and gyroscope based
//! pedestrian dead reckoning"; Zhao, Alvarez et al.): during a step the body's centre of mass
//! vaults over the stance leg of length `l` and rises and falls by `h`; the step length is
//! `SL = K · 2 · sqrt(2·l·h − h²)`.
//!
//! `h` is the peak-to-peak vertical displacement of the phone over the step, from double
//! integration of the vertical linear acceleration in ENU (gravity removed with the attitude, see
//! [`super::StepLength::update`]). Double integration drifts, so it runs through a cascade of
//! first-order high-pass filters (on the acceleration, the velocity and the position, cut-off
//! `highpass_hz`), streaming, one sample at a time; `h = max − min` of the filtered position
//! between the previous step and this one. The cascade attenuates the bounce by a known factor
//! at the step frequency (`1 / step duration`), which is divided out, so that a sinusoidal
//! bounce of height `h` gives `h` back; unlike per-step mean removal it does not need the step's
//! span to be exactly one gait period (docs/accuracy.md, "Distance walked").
//! `h` is clamped to `[0, l]` (the largest value the geometry allows).
//!
//! A handheld phone does not move exactly like the centre of mass (the arm damps the bounce), so
//! `K` absorbs the difference: default 1 (the bare model); calibrate it per user with
//! [`crate::eval::stride_calibration::calibrate_k`].
use super::window::{SampleWindow, StepClock, StepSpan};
use super::{sanitize_positive, StepLength};
use serde::Serialize;

/// Settings of the inverted pendulum model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PendulumSettings {
    /// Scale `K`, dimensionless. Default 1 (the bare geometric model).
    pub k: f64,
    /// Leg length `l`, m. Default 0.901 = [`LEG_LENGTH_PER_HEIGHT`] · 1.70 m body height.
    pub leg_length_m: f64,
    /// Longest span integrated for one step, s: the first step after standing still is integrated
    /// over its last `max_step_s` only. Default 1.0 (slow walking, ~1 step/s).
    pub max_step_s: f64,
    /// Cut-off of the drift-control high-pass filters, Hz. Default 0.3: well below walking step
    /// frequencies (1-2.5 Hz), above the drift of a few seconds' double integration.
    pub highpass_hz: f64,
    /// Divide out the filters' attenuation at the step frequency. Default true.
    pub compensate_filter_gain: bool,
    /// A gap between accelerometer samples longer than this restarts the integration, s.
    /// Default 0.5.
    pub max_gap_s: f64,
    /// Fewest samples a step needs to be measured; shorter steps get the fallback length.
    /// Default 5 (0.1 s at 50 Hz).
    pub min_samples: usize,
    /// History kept, samples: must cover a step plus the step detector's confirmation delay at
    /// the accelerometer rate. Default 512 (5 s at 100 Hz).
    pub history_samples: usize,
    /// Length of a step that cannot be integrated before any step could, m. Later such steps
    /// repeat the previous length. Default 0.7 (as the fixed model).
    pub fallback_step_length_m: f64,
}

/// Leg length as a fraction of body height: 0.53 (trochanter height ≈ 0.53 × stature;
/// Winter, "Biomechanics and Motor Control of Human Movement", segment length table).
pub const LEG_LENGTH_PER_HEIGHT: f64 = 0.53;

/// Body height behind the default leg length, m.
pub const DEFAULT_BODY_HEIGHT_M: f64 = 1.70;

impl Default for PendulumSettings {
    fn default() -> Self {
        Self {
            k: 1.0,
            leg_length_m: LEG_LENGTH_PER_HEIGHT * DEFAULT_BODY_HEIGHT_M,
            max_step_s: 1.0,
            highpass_hz: 0.3,
            compensate_filter_gain: true,
            max_gap_s: 0.5,
            min_samples: 5,
            history_samples: 512,
            fallback_step_length_m: 0.7,
        }
    }
}

impl PendulumSettings {
    /// Defaults with the leg length of a walker of `body_height_m` (`0.53 · height`); a
    /// non-finite or non-positive height keeps the default.
    pub fn for_body_height(body_height_m: f64) -> Self {
        let mut s = Self::default();
        if body_height_m.is_finite() && body_height_m > 0.0 {
            s.leg_length_m = LEG_LENGTH_PER_HEIGHT * body_height_m;
        }
        s
    }
}

/// Diagnostics of the pendulum model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PendulumDiagnostics {
    /// Samples accepted.
    pub samples: u64,
    /// Samples rejected (non-finite, or time going backwards).
    pub rejected: u64,
    /// Steps measured.
    pub steps: u64,
    /// Steps that got the fallback length (too few samples).
    pub fallbacks: u64,
    /// Steps whose start had already left the history (raise `history_samples`).
    pub truncated: u64,
    /// Integration restarts after a gap longer than `max_gap_s`.
    pub restarts: u64,
    /// Filter gain divided out of the last step's `h` (1 when not compensated).
    pub last_gain: f64,
    /// Vertical displacement `h` of the last measured step, m.
    pub last_h_m: f64,
    /// Samples and time span of the last step.
    pub last_span: StepSpan,
}

/// Inverted pendulum step-length model.
#[derive(Debug, Clone)]
pub struct Pendulum {
    settings: PendulumSettings,
    window: SampleWindow,
    integ: Integrator,
    clock: StepClock,
    diagnostics: PendulumDiagnostics,
}

/// First-order high-pass `y_k = α·(y_{k−1} + x_k − x_{k−1})`, `α = RC / (RC + dt)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct HighPass {
    x: f64,
    y: f64,
}

impl HighPass {
    fn update(&mut self, x: f64, alpha: f64) -> f64 {
        self.y = alpha * (self.y + x - self.x);
        self.x = x;
        self.y
    }
}

/// Streaming double integration with high-pass drift control.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Integrator {
    t_s: Option<f64>,
    hp_a: HighPass,
    a: f64,
    v: f64,
    hp_v: HighPass,
    v_hp: f64,
    z: f64,
    hp_z: HighPass,
}

impl Integrator {
    /// Filtered position after the sample `(t, a)`; restarts (returns `None`) after a gap.
    fn update(&mut self, t_s: f64, a: f64, rc_s: f64, max_gap_s: f64) -> Option<f64> {
        let Some(t0) = self.t_s else {
            *self = Integrator { t_s: Some(t_s), hp_a: HighPass { x: a, y: 0.0 }, ..Default::default() };
            return Some(0.0);
        };
        let dt = t_s - t0;
        if dt > max_gap_s {
            *self = Integrator::default();
            self.update(t_s, a, rc_s, max_gap_s);
            return None;
        }
        self.t_s = Some(t_s);
        let alpha = rc_s / (rc_s + dt);
        let a_hp = self.hp_a.update(a, alpha);
        self.v += 0.5 * (a_hp + self.a) * dt;
        self.a = a_hp;
        let v_hp = self.hp_v.update(self.v, alpha);
        self.z += 0.5 * (v_hp + self.v_hp) * dt;
        self.v_hp = v_hp;
        Some(self.hp_z.update(self.z, alpha))
    }
}

/// Amplitude gain, at a sinusoid of `freq_hz` sampled every `dt_s`, of three high-passes
/// (`rc_s`) and two trapezoid integrations relative to exact integration.
pub fn cascade_gain(freq_hz: f64, dt_s: f64, rc_s: f64) -> f64 {
    let theta = 2.0 * std::f64::consts::PI * freq_hz * dt_s;
    let alpha = rc_s / (rc_s + dt_s);
    let hp = alpha * 2.0 * (0.5 * theta).sin() / (1.0 - 2.0 * alpha * theta.cos() + alpha * alpha).sqrt();
    let trapezoid = (0.5 * theta) / (0.5 * theta).tan();
    hp.powi(3) * trapezoid.powi(2)
}

impl Pendulum {
    /// A model with `settings`. A cut-off that is not a finite positive frequency is replaced by
    /// the default (the filters would otherwise turn every later output into NaN).
    pub fn new(mut settings: PendulumSettings) -> Self {
        if !(settings.highpass_hz.is_finite() && settings.highpass_hz > 0.0) {
            settings.highpass_hz = PendulumSettings::default().highpass_hz;
        }
        Self {
            settings,
            window: SampleWindow::new(settings.history_samples),
            integ: Integrator::default(),
            clock: StepClock::new(),
            diagnostics: PendulumDiagnostics::default(),
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &PendulumSettings {
        &self.settings
    }

    /// Diagnostics.
    pub fn diagnostics(&self) -> &PendulumDiagnostics {
        &self.diagnostics
    }

    /// `SL = K · 2 · sqrt(2·l·h − h²)` for a vertical displacement `h_m` (clamped to `[0, l]`).
    pub fn length_for_displacement_m(&self, h_m: f64) -> f64 {
        let l = sanitize_positive(self.settings.leg_length_m);
        let h = if h_m.is_finite() { h_m.clamp(0.0, l) } else { 0.0 };
        sanitize_positive(self.settings.k * 2.0 * (2.0 * l * h - h * h).max(0.0).sqrt())
    }

    /// Time constant of the high-pass filters, s.
    fn rc_s(&self) -> f64 {
        1.0 / (2.0 * std::f64::consts::PI * self.settings.highpass_hz)
    }

    /// Peak-to-peak filtered vertical displacement over the held samples in `[t0, t1]`, m, with
    /// the filter gain at `1 / step_s` divided out (when enabled); `None` when too few samples.
    pub fn displacement_m(&self, t0_s: f64, t1_s: f64, step_s: f64) -> (Option<f64>, f64, StepSpan) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let span = self.window.for_each_in(t0_s, t1_s, |_, z| {
            lo = lo.min(z);
            hi = hi.max(z);
        });
        let dur = span.last_t_s - span.first_t_s;
        if span.samples < self.settings.min_samples.max(2) || dur.is_nan() || dur <= 0.0 {
            return (None, 1.0, span);
        }
        let mut gain = 1.0;
        if self.settings.compensate_filter_gain {
            let step_s = if step_s.is_finite() && step_s > 0.0 { step_s } else { dur };
            let g = cascade_gain(1.0 / step_s, dur / (span.samples - 1) as f64, self.rc_s());
            if g.is_finite() && g > 0.0 {
                gain = g;
            }
        }
        (Some((hi - lo) / gain), gain, span)
    }
}

impl StepLength for Pendulum {
    fn update(&mut self, t_s: f64, vertical_accel_mps2: f64) {
        if !t_s.is_finite() || !vertical_accel_mps2.is_finite() || self.window.last_t_s().is_some_and(|t0| t_s < t0) {
            self.diagnostics.rejected += 1;
            return;
        }
        self.diagnostics.samples += 1;
        let (rc, gap) = (self.rc_s(), self.settings.max_gap_s);
        match self.integ.update(t_s, vertical_accel_mps2, rc, gap) {
            Some(z) => self.window.push(t_s, z),
            None => {
                // The position restarts: earlier samples are not comparable with later ones.
                self.diagnostics.restarts += 1;
                self.clock.restart_at(t_s);
                self.window.push(t_s, 0.0);
            }
        }
    }

    fn step_length_m(&mut self, step_t_s: f64) -> f64 {
        let fallback = self.clock.fallback_m(self.settings.fallback_step_length_m);
        let Some(t0) = self.clock.begin(step_t_s, self.settings.max_step_s) else {
            self.diagnostics.fallbacks += 1;
            return fallback;
        };
        self.diagnostics.steps += 1;
        let (h, gain, span) = self.displacement_m(t0, step_t_s, step_t_s - t0);
        self.diagnostics.last_span = span;
        self.diagnostics.last_gain = gain;
        self.diagnostics.truncated += span.truncated as u64;
        match h {
            Some(h) => {
                self.diagnostics.last_h_m = h;
                self.clock.measured(self.length_for_displacement_m(h))
            }
            None => {
                self.diagnostics.fallbacks += 1;
                fallback
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Feeds a vertical bounce `z = (h/2)·cos(ωt)` (so `a = −(h/2)·ω²·cos(ωt)`) plus an
    /// accelerometer offset at `rate_hz`, with a step every period; returns the step lengths.
    pub(crate) fn bounce(model: &mut impl StepLength, h_m: f64, f_hz: f64, rate_hz: f64, offset_mps2: f64, steps: usize) -> Vec<f64> {
        let w = 2.0 * PI * f_hz;
        let n = (steps as f64 / f_hz * rate_hz).round() as usize;
        let mut out = Vec::new();
        let mut next_step = 1;
        for k in 0..=n {
            let t = k as f64 / rate_hz;
            model.update(t, -0.5 * h_m * w * w * (w * t).cos() + offset_mps2);
            // Steps are reported at a period boundary (one sample late is fine: the span is closed).
            if t + 1e-9 >= next_step as f64 / f_hz {
                out.push(model.step_length_m(next_step as f64 / f_hz));
                next_step += 1;
            }
        }
        out
    }

    #[test]
    fn synthetic_bounce_gives_the_pendulum_length() {
        let s = PendulumSettings::default();
        let l = s.leg_length_m;
        for &(h, f, rate) in &[(0.04, 1.8, 50.0), (0.06, 2.0, 100.0), (0.02, 1.5, 50.0)] {
            let mut m = Pendulum::new(s);
            let lengths = bounce(&mut m, h, f, rate, 0.3, 20);
            let want = 2.0 * (2.0 * l * h - h * h).sqrt();
            assert_eq!(lengths.len(), 20);
            // The bounce starts abruptly at full amplitude, and the three cascaded filters take
            // about ten time constants (0.53 s) to forget that start: skip the first 6 s. The step
            // span is one sample short of the period, so the sampled extremes can miss the true
            // ones by up to 1 − cos(ω·dt) ≈ 2.5 % of h: ≤ 1.3 % on SL (∝ √h).
            for sl in lengths.iter().skip((6.0 * f) as usize) {
                assert!((sl - want).abs() < 0.013 * want, "h {h}: {sl} vs {want}");
            }
            assert!((m.diagnostics().last_h_m - h).abs() < 0.02 * h, "{}", m.diagnostics().last_h_m);
            assert_eq!(m.diagnostics().fallbacks, 0);
        }
    }

    #[test]
    fn k_scales_linearly_and_h_is_clamped() {
        let s = PendulumSettings { k: 1.3, ..Default::default() };
        let m = Pendulum::new(s);
        let base = Pendulum::new(PendulumSettings::default());
        assert!((m.length_for_displacement_m(0.05) - 1.3 * base.length_for_displacement_m(0.05)).abs() < 1e-12);
        let l = s.leg_length_m;
        assert!((base.length_for_displacement_m(5.0) - 2.0 * l).abs() < 1e-12);
        assert_eq!(base.length_for_displacement_m(f64::NAN), 0.0);
        assert_eq!(base.length_for_displacement_m(-1.0), 0.0);
    }

    #[test]
    fn bad_input_is_counted_and_steps_without_samples_fall_back() {
        let mut m = Pendulum::new(PendulumSettings::default());
        m.update(f64::NAN, 0.0);
        m.update(1.0, f64::INFINITY);
        m.update(1.0, 0.0);
        m.update(0.5, 0.0);
        assert_eq!(m.diagnostics().rejected, 3);
        assert_eq!(m.step_length_m(1.0), 0.7);
        assert_eq!(m.step_length_m(f64::NAN), 0.7);
        assert_eq!(m.diagnostics().fallbacks, 2);
    }

    #[test]
    fn invalid_cutoff_falls_back_to_the_default() {
        let m = Pendulum::new(PendulumSettings { highpass_hz: f64::NAN, ..Default::default() });
        assert_eq!(m.settings().highpass_hz, PendulumSettings::default().highpass_hz);
    }

    #[test]
    fn body_height_sets_the_leg_length() {
        assert!((PendulumSettings::for_body_height(1.80).leg_length_m - 0.954).abs() < 1e-12);
        assert_eq!(PendulumSettings::for_body_height(f64::NAN), PendulumSettings::default());
    }
}
