//! The learned model's speed as a measurement of the step-length scale (`fused-dl`): for every
//! model window, the distance the model walked (`speed·T`) against the distance the unscaled
//! steps covered in the same window, `speed·T = k·(1+β)·ΣL`. The steps and the model read the
//! same accelerometer; the model informs only the scale (the steps carry a count, not a
//! length), so nothing is counted twice.
//!
//! The step detector reports a step up to 0.58 s after it (median 0.56 s with the mall's phone),
//! so a window counted as soon as its last sample arrives misses its last steps: 15 % of its
//! steps' distance on the mall's tuning floor. With [`SpeedSettings::settle_s`] each window
//! waits, in a ring of [`PENDING`], until a step after its end has been reported or that long
//! has passed (docs/fused.md, "When a window's steps are counted").

use std::sync::Arc;

use super::config::{SpeedSettings, SPEED_NOISE_REFERENCE_M};
use crate::model::learned_model::{LearnedModel, ModelWindows};
use crate::model::metadata::OutputSemantics;
use crate::nav::learned::with_speed;
use crate::sample::Sample;
use crate::settings::SettingsError;

/// Steps kept for the speed measurement (the last window's worth and more).
const STEP_RING: usize = 64;

/// Model windows waiting for their steps (one a second, each waiting at most
/// [`SpeedSettings::settle_s`]); a window that finds the ring full pushes the oldest out,
/// counted as it is.
const PENDING: usize = 4;

/// One window's measurement of the scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SpeedMeasurement {
    /// The window's last sample, s.
    pub end_s: f64,
    /// The model's distance over the window (speed × duration), m.
    pub distance_m: f64,
    /// The unscaled steps' distance over the window, m.
    pub steps_m: f64,
    /// The measurement's variance, m².
    pub variance_m2: f64,
}

/// What one model window gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SpeedWindow {
    /// A measurement to apply.
    Measured(SpeedMeasurement),
    /// Skipped: too little walking, a speed that is not finite, or a model error.
    Skipped,
}

/// A model window whose steps are not all reported yet.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    start_s: f64,
    end_s: f64,
    window_s: f64,
    /// The model's distance over the window, m.
    z: f64,
    /// The variance the model's head gave for `z`, m², if it has one.
    predicted_var: Option<f64>,
}

/// The model's window stream, the recent steps and the windows waiting for theirs.
#[derive(Debug, Clone)]
pub(super) struct SpeedWindows {
    model: Option<ModelWindows>,
    steps: [(f64, f64); STEP_RING],
    steps_i: usize,
    /// Time of the latest sample, s.
    now_s: f64,
    pending: [Option<Pending>; PENDING],
}

impl Default for SpeedWindows {
    fn default() -> Self {
        Self { model: None, steps: [(f64::NEG_INFINITY, 0.0); STEP_RING], steps_i: 0, now_s: f64::NEG_INFINITY, pending: [None; PENDING] }
    }
}

impl SpeedWindows {
    /// With `model` (a `dl-velocity` model): its windows measure the scale.
    pub(super) fn with_model(model: Arc<LearnedModel>) -> Result<Self, SettingsError> {
        Ok(Self { model: Some(ModelWindows::new(model)?), ..Self::default() })
    }

    /// A step at `t_s` of unscaled length `length_m`.
    pub(super) fn on_step(&mut self, t_s: f64, length_m: f64) {
        self.steps[self.steps_i] = (t_s, length_m);
        self.steps_i = (self.steps_i + 1) % STEP_RING;
    }

    /// Time of the latest step reported (the ring's newest; the detector reports in time
    /// order), s; −∞ before any.
    fn latest_step_s(&self) -> f64 {
        self.steps[(self.steps_i + STEP_RING - 1) % STEP_RING].0
    }

    /// Feeds the model; true when a window may be ready ([`Self::next_window`]): the model has
    /// a new one, or one is waiting for its steps.
    pub(super) fn push(&mut self, sample: &Sample) -> bool {
        let Some(m) = self.model.as_mut() else { return false };
        let t = sample.t_s();
        if t.is_finite() && t > self.now_s {
            self.now_s = t;
        }
        m.push(sample) | self.pending.iter().any(Option::is_some)
    }

    /// The next window whose steps are known, if any (the model's new windows join the ring
    /// first).
    pub(super) fn next_window(&mut self, s: &SpeedSettings) -> Option<SpeedWindow> {
        let m = self.model.as_mut()?;
        let (rate_hz, semantics) = (m.model().metadata().rate_hz, m.model().semantics());
        match m.next_window(f64::NAN) {
            Some(Ok((span, out))) => {
                let (vf, vl) = with_speed(semantics, f64::from(out[0]), f64::from(out[1]), f64::from(out[2]));
                let speed = vf.hypot(vl);
                if !speed.is_finite() {
                    return Some(SpeedWindow::Skipped);
                }
                let window_s = span.end_s - span.start_s + 1.0 / rate_hz;
                let predicted_var = (semantics == OutputSemantics::VelocitySpeedVarYawFrame).then(|| f64::from(out[3]).clamp(-12.0, 4.0).exp() * window_s * window_s);
                let w = Pending { start_s: span.start_s, end_s: span.end_s, window_s, z: speed * window_s, predicted_var };
                if let Some(p) = self.enqueue(w) {
                    return Some(self.measure(&p, s));
                }
            }
            Some(Err(_)) => return Some(SpeedWindow::Skipped),
            None => {}
        }
        self.take_settled(s)
    }

    /// Puts `w` in the ring, oldest first; when the ring is full, the oldest comes out (to be
    /// counted as it is).
    fn enqueue(&mut self, w: Pending) -> Option<Pending> {
        if let Some(i) = self.pending.iter().position(Option::is_none) {
            self.pending[i] = Some(w);
            return None;
        }
        let oldest = self.pending[0].take();
        self.pending.rotate_left(1);
        self.pending[PENDING - 1] = Some(w);
        oldest
    }

    /// The oldest waiting window, measured, once its steps are known: a step after its end has
    /// been reported, or [`SpeedSettings::settle_s`] have passed since it.
    fn take_settled(&mut self, s: &SpeedSettings) -> Option<SpeedWindow> {
        let p = self.pending[0]?;
        if !(self.latest_step_s() > p.end_s || self.now_s >= p.end_s + s.settle_s) {
            return None;
        }
        self.pending.rotate_left(1);
        self.pending[PENDING - 1] = None;
        Some(self.measure(&p, s))
    }

    /// A window's measurement with the steps reported so far.
    fn measure(&self, p: &Pending, s: &SpeedSettings) -> SpeedWindow {
        let steps_m = self.steps_between(p.start_s, p.end_s);
        if steps_m < s.min_distance_m.max(1e-3) || !self.at_cadence(p.start_s, p.end_s, p.window_s, s.min_cadence_share) {
            return SpeedWindow::Skipped;
        }
        // Without a variance head the noise must not depend on `z` or `k` (weights that grow
        // as the speed falls bias the scale low), and its variance grows with the steps'
        // distance, not its square: the estimate is then Σz / ΣL, the distance the model
        // walked over the distance the steps walked (docs/fused.md). With one, the model says
        // which of its windows to trust (a turn, a stumble).
        let variance_m2 = p.predicted_var.unwrap_or(s.noise.powi(2) * steps_m * SPEED_NOISE_REFERENCE_M);
        SpeedWindow::Measured(SpeedMeasurement { end_s: p.end_s, distance_m: p.z, steps_m, variance_m2 })
    }

    /// Whether the window's steps reach `share` of the walker's own cadence (the median of the
    /// recent intervals under 1.5 s; true when `share` is 0 or fewer than 8 such intervals).
    fn at_cadence(&self, start_s: f64, end_s: f64, window_s: f64, share: f64) -> bool {
        if share <= 0.0 {
            return true;
        }
        let (mut iv, mut n) = ([0.0f64; STEP_RING], 0usize);
        let mut prev = f64::NEG_INFINITY;
        let mut count = 0usize;
        for k in 0..STEP_RING {
            let (t, _) = self.steps[(self.steps_i + k) % STEP_RING];
            if !t.is_finite() || t > end_s {
                continue;
            }
            let d = t - prev;
            if d > 0.0 && d < 1.5 {
                iv[n] = d;
                n += 1;
            }
            prev = t;
            if t > start_s {
                count += 1;
            }
        }
        if n < 8 {
            return true;
        }
        let (_, median, _) = iv[..n].select_nth_unstable_by(n / 2, |a, b| a.total_cmp(b));
        count as f64 >= share * window_s / *median
    }

    /// The unscaled steps' distance in (`start_s`, `end_s`], m.
    fn steps_between(&self, start_s: f64, end_s: f64) -> f64 {
        self.steps.iter().filter(|(t, _)| *t > start_s && *t <= end_s).map(|(_, l)| l).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_model_nothing_is_measured_and_the_steps_sum_per_window() {
        let mut w = SpeedWindows::default();
        assert!(w.model.is_none());
        for i in 0..100 {
            w.on_step(i as f64 * 0.5, 0.7);
        }
        let s = Sample::Gyro(crate::sample::GyroSample { t_s: 1.0, gyro_rps: nalgebra::Vector3::zeros() });
        assert!(!w.push(&s));
        assert_eq!(w.next_window(&SpeedSettings::default()), None);
        // The ring keeps the last 64 steps: 2 s of them are 4 steps.
        assert!((w.steps_between(46.0, 48.0) - 2.8).abs() < 1e-12);
        assert_eq!(w.steps_between(0.0, 10.0), 0.0);
    }

    #[test]
    fn a_window_waits_for_its_last_steps() {
        let p = Pending { start_s: 0.0, end_s: 2.0, window_s: 2.0, z: 2.8, predicted_var: None };
        let s = SpeedSettings { min_distance_m: 1.0, settle_s: 1.0, ..SpeedSettings::default() };
        let steps_of = |w: SpeedWindow| match w {
            SpeedWindow::Measured(m) => m.steps_m,
            SpeedWindow::Skipped => f64::NAN,
        };
        let mut w = SpeedWindows::default();
        // Steps every 0.5 s; at the window's end the detector has reported those to 1.5 s only.
        for t in [0.5, 1.0, 1.5] {
            w.on_step(t, 0.7);
        }
        w.now_s = 2.0;
        assert!(w.enqueue(p).is_none());
        assert_eq!(w.take_settled(&s), None, "counted before its steps were known");
        // Counted at once (settle 0), it has three of its four steps.
        let mut at_once = w.clone();
        assert!((steps_of(at_once.take_settled(&SpeedSettings { settle_s: 0.0, ..s }).unwrap()) - 2.1).abs() < 1e-12);
        // The step at 2.0 s and the next one reported: all four, and the ring is empty.
        w.on_step(2.0, 0.7);
        assert_eq!(w.take_settled(&s), None, "a step at the window's end does not show that later ones are in");
        w.on_step(2.5, 0.7);
        assert!((steps_of(w.take_settled(&s).unwrap()) - 2.8).abs() < 1e-12);
        assert_eq!(w.take_settled(&s), None);
        // No later step (the walker stopped): counted once `settle_s` has passed.
        let mut stopped = SpeedWindows::default();
        for t in [0.5, 1.0, 1.5, 2.0] {
            stopped.on_step(t, 0.7);
        }
        stopped.now_s = 2.5;
        stopped.enqueue(p);
        assert_eq!(stopped.take_settled(&s), None);
        stopped.now_s = 3.0;
        assert!((steps_of(stopped.take_settled(&s).unwrap()) - 2.8).abs() < 1e-12);
        // A full ring pushes its oldest window out.
        let mut full = SpeedWindows::default();
        for k in 0..PENDING {
            assert!(full.enqueue(Pending { end_s: k as f64, ..p }).is_none());
        }
        assert_eq!(full.enqueue(Pending { end_s: 9.0, ..p }).map(|o| o.end_s), Some(0.0));
    }

    #[test]
    fn a_window_at_the_walkers_cadence_counts_and_a_stop_does_not() {
        let mut w = SpeedWindows::default();
        // Too few steps to know the cadence: every window counts.
        for i in 0..5 {
            w.on_step(i as f64 * 0.5, 0.7);
        }
        assert!(w.at_cadence(0.0, 2.0, 2.0, 0.8));
        // Steps every 0.5 s to 10 s, then none until one at 11.8 s (a stop).
        let mut w = SpeedWindows::default();
        for i in 0..=20 {
            w.on_step(i as f64 * 0.5, 0.7);
        }
        w.on_step(11.8, 0.7);
        // (8, 10]: 4 steps, as the cadence has it.
        assert!(w.at_cadence(8.0, 10.0, 2.0, 0.8));
        // (10, 12]: one step where the cadence has 4.
        assert!(!w.at_cadence(10.0, 12.0, 2.0, 0.8));
        // Off: every window counts.
        assert!(w.at_cadence(10.0, 12.0, 2.0, 0.0));
    }
}
