//! Windowed peak step detector, after the Oxford step counter (Salvi et al., "An optimised
//! algorithm for accurate steps counting from smart-phone accelerometry", EMBC 2018), made
//! streaming and sample-rate independent.
//!
//! Stages, each on time (seconds, Hz), never on sample counts, so that the same settings work at
//! 50 Hz (IPIN), 100-400 Hz (the Oxford traces) or any rate up to [`WindowedStepSettings::max_rate_hz`]:
//!
//! 1. **Magnitude** `|a|` (orientation free: works in any carrying position).
//! 2. **Low-pass**: two cascaded first-order filters with cutoff `lowpass_hz`, each step's gain
//!    computed from that sample's own interval (`α = 1 − e^{−2π f_c Δt}`), so irregular sampling
//!    is handled.
//! 3. **Peak score** of each sample `x_c`: the mean difference to its neighbours within
//!    `±score_window_s` (Oxford's "mean difference" score), i.e. `x_c − ½(mean left + mean right)`.
//!    This needs `score_window_s` of look-ahead: each sample is scored that much later.
//! 4. **Detection**: a sample is a peak candidate when its score exceeds
//!    `mean + threshold_std · std` of the scores of the preceding `stats_window_s` (a threshold
//!    relative to the local signal statistics, so it adapts to a hand, a pocket or a purse) and
//!    also `min_score_mps2` (an absolute floor so that a phone at rest counts nothing).
//! 5. **Post-processing**: of candidates closer than `min_interval_s` only the largest is kept;
//!    a step is reported once `min_interval_s` has passed without a larger candidate.
//!
//! A step is therefore reported `score_window_s + min_interval_s` (≈ 0.55 s by default) after
//! its peak, with the peak's own time stamp.
//!
//! Memory is constant: two ring buffers whose capacity is fixed at construction from
//! `max_rate_hz`; per-sample work is bounded by the score window and allocates nothing.
//!
//! # Defaults
//! The defaults marked "tuned" were chosen on the Oxford step-counter traces whose names end in
//! `_1` (the tuning split; docs/accuracy.md, "Step counting", says how); no parameter depends on
//! the carrying position or on the trace.

use super::Step;
use nalgebra::Vector3;
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

/// Settings of the windowed detector. Every parameter is in seconds, Hz or m/s².
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowedStepSettings {
    /// Low-pass cutoff of each of the two cascaded first-order stages, Hz. Default 2.0 (tuned;
    /// no lower, so that cadences of up to ~2.5 steps/s still pass).
    /// Removes heel-strike ringing and the double peaks of pocket and hand traces.
    pub lowpass_hz: f64,
    /// Half-width of the peak-score window, s. Default 0.25 (tuned; about half a step).
    pub score_window_s: f64,
    /// Length of the window over which the mean and standard deviation of the scores are taken, s.
    /// Default 4.0 (tuned; about eight steps: local, yet long enough to see several peaks).
    pub stats_window_s: f64,
    /// A peak must score above `mean + threshold_std · std` of the recent scores. Default 0.75 (tuned).
    pub threshold_std: f64,
    /// Smallest score of a peak, m/s² (absolute floor for a still phone). Default 0.2.
    pub min_score_mps2: f64,
    /// Shortest time between two steps, s; closer candidates keep the largest. Default 0.3
    /// (tuned; no longer, so that up to 3.3 steps/s, a running cadence, still pass).
    pub min_interval_s: f64,
    /// Highest sample rate the buffers are sized for, Hz. Above it the windows get shorter in time
    /// (counted in [`WindowedStepDiagnostics::overflow`]). Default 1000.
    pub max_rate_hz: f64,
    /// An interval longer than this restarts the filters and windows (a gap in the log), s. Default 0.5.
    pub max_gap_s: f64,
}

impl Default for WindowedStepSettings {
    fn default() -> Self {
        Self {
            lowpass_hz: 2.0,
            score_window_s: 0.25,
            stats_window_s: 4.0,
            threshold_std: 0.75,
            min_score_mps2: 0.2,
            min_interval_s: 0.3,
            max_rate_hz: 1000.0,
            max_gap_s: 0.5,
        }
    }
}

impl WindowedStepSettings {
    /// Checks the settings (positive frequencies and windows, finite thresholds).
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("lowpass_hz", self.lowpass_hz, 0.0, 100.0, "must be in (0, 100] Hz")?;
        check_open_closed("score_window_s", self.score_window_s, 0.0, 10.0, "must be in (0, 10] s")?;
        check_open_closed("stats_window_s", self.stats_window_s, 0.0, 60.0, "must be in (0, 60] s")?;
        check_range("threshold_std", self.threshold_std, -10.0, 10.0, "must be in [-10, 10]")?;
        check_range("min_score_mps2", self.min_score_mps2, 0.0, 100.0, "must be in [0, 100] m/s²")?;
        check_range("min_interval_s", self.min_interval_s, 0.0, 10.0, "must be in [0, 10] s")?;
        check_open_closed("max_rate_hz", self.max_rate_hz, 0.0, 10_000.0, "must be in (0, 10000] Hz")?;
        check_open_closed("max_gap_s", self.max_gap_s, 0.0, 60.0, "must be in (0, 60] s")
    }
}


/// Diagnostics of the windowed detector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct WindowedStepDiagnostics {
    /// Samples accepted.
    pub samples: u64,
    /// Samples rejected: non-finite time or acceleration.
    pub rejected_non_finite: u64,
    /// Samples rejected: time stamp not after the previous accepted one.
    pub rejected_time: u64,
    /// Gaps longer than `max_gap_s` (each restarts the filters).
    pub gaps: u64,
    /// Samples dropped from a full buffer (input faster than `max_rate_hz`).
    pub overflow: u64,
    /// Candidates discarded by the minimum interval (a larger one was near).
    pub too_close: u64,
    /// Last low-passed magnitude, m/s².
    pub filtered_mps2: f64,
    /// Last peak score, m/s².
    pub score_mps2: f64,
    /// Last detection threshold (`mean + threshold_std · std`), m/s².
    pub threshold_mps2: f64,
}

/// Fixed-capacity ring buffer (allocated once; pushing into a full ring drops the oldest item).
#[derive(Debug, Clone)]
struct Ring {
    buf: Vec<(f64, f64)>,
    head: usize,
    len: usize,
}

impl Ring {
    fn new(capacity: usize) -> Self {
        Self { buf: vec![(0.0, 0.0); capacity.max(2)], head: 0, len: 0 }
    }
    fn is_full(&self) -> bool {
        self.len == self.buf.len()
    }
    fn get(&self, i: usize) -> (f64, f64) {
        self.buf[(self.head + i) % self.buf.len()]
    }
    fn front(&self) -> Option<(f64, f64)> {
        (self.len > 0).then(|| self.get(0))
    }
    fn pop_front(&mut self) -> Option<(f64, f64)> {
        let v = self.front()?;
        self.head = (self.head + 1) % self.buf.len();
        self.len -= 1;
        Some(v)
    }
    /// Pushes `v`; the caller makes room first (see `is_full`).
    fn push_back(&mut self, v: (f64, f64)) {
        debug_assert!(!self.is_full());
        let i = (self.head + self.len) % self.buf.len();
        self.buf[i] = v;
        self.len += 1;
    }
    fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }
}

/// Streaming windowed peak step detector (see the module documentation).
#[derive(Debug, Clone)]
pub struct WindowedStepDetector {
    settings: WindowedStepSettings,
    last_t_s: Option<f64>,
    lowpass: Option<(f64, f64)>,
    /// `(t_s, filtered |a|)` from `score_window_s` before the next unscored sample up to now.
    signal: Ring,
    /// Index in `signal` of the next sample to score.
    center: usize,
    /// `(t_s, score)` of the last `stats_window_s`.
    scores: Ring,
    score_sum: f64,
    score_sum_sq: f64,
    pushes_since_resum: usize,
    pending: Option<Step>,
    steps: u64,
    diagnostics: WindowedStepDiagnostics,
}

impl WindowedStepDetector {
    /// A detector with `settings` (non-finite or non-positive values are replaced by the defaults,
    /// so that construction never fails). Allocates its two buffers here, once.
    pub fn new(settings: WindowedStepSettings) -> Self {
        let d = WindowedStepSettings::default();
        let pos = |v: f64, dv: f64| if v.is_finite() && v > 0.0 { v } else { dv };
        let nonneg = |v: f64, dv: f64| if v.is_finite() && v >= 0.0 { v } else { dv };
        let s = WindowedStepSettings {
            lowpass_hz: pos(settings.lowpass_hz, d.lowpass_hz),
            score_window_s: pos(settings.score_window_s, d.score_window_s),
            stats_window_s: pos(settings.stats_window_s, d.stats_window_s),
            threshold_std: nonneg(settings.threshold_std, d.threshold_std),
            min_score_mps2: nonneg(settings.min_score_mps2, d.min_score_mps2),
            min_interval_s: nonneg(settings.min_interval_s, d.min_interval_s),
            max_rate_hz: pos(settings.max_rate_hz, d.max_rate_hz),
            max_gap_s: pos(settings.max_gap_s, d.max_gap_s),
        };
        // Capacity: the window length at the highest rate, plus margin for jitter; capped so that
        // absurd settings cannot ask for gigabytes.
        let cap = |window_s: f64| ((window_s * s.max_rate_hz).ceil() as usize).saturating_add(8).min(1 << 22);
        Self {
            settings: s,
            last_t_s: None,
            lowpass: None,
            signal: Ring::new(cap(2.0 * s.score_window_s)),
            center: 0,
            scores: Ring::new(cap(s.stats_window_s)),
            score_sum: 0.0,
            score_sum_sq: 0.0,
            pushes_since_resum: 0,
            pending: None,
            steps: 0,
            diagnostics: WindowedStepDiagnostics::default(),
        }
    }

    /// Settings in use (after replacing invalid values).
    pub fn settings(&self) -> &WindowedStepSettings {
        &self.settings
    }

    /// Feeds one accelerometer sample (device frame, m/s², gravity included) at `t_s`; returns a
    /// step when one is confirmed. Non-finite values and time stamps that do not increase are
    /// counted in the diagnostics and leave the detector otherwise unchanged.
    pub fn update(&mut self, t_s: f64, accel_mps2: &Vector3<f64>) -> Option<Step> {
        if !t_s.is_finite() || !accel_mps2.iter().all(|v| v.is_finite()) {
            self.diagnostics.rejected_non_finite += 1;
            return None;
        }
        if self.last_t_s.is_some_and(|t0| t_s <= t0) {
            self.diagnostics.rejected_time += 1;
            return None;
        }
        self.diagnostics.samples += 1;
        let m = accel_mps2.norm();
        let dt = self.last_t_s.map(|t0| t_s - t0);
        if dt.is_some_and(|dt| dt > self.settings.max_gap_s) {
            self.diagnostics.gaps += 1;
            self.restart();
        }
        self.last_t_s = Some(t_s);
        let x = self.lowpass(m, dt.filter(|dt| *dt <= self.settings.max_gap_s));
        self.diagnostics.filtered_mps2 = x;

        if self.signal.is_full() {
            self.signal.pop_front();
            self.diagnostics.overflow += 1;
            self.center = self.center.saturating_sub(1);
        }
        self.signal.push_back((t_s, x));

        let w = self.settings.score_window_s;
        let mut out = None;
        while self.center < self.signal.len && out.is_none() {
            let (tc, _) = self.signal.get(self.center);
            if tc + w > t_s {
                break;
            }
            let score = self.score(self.center);
            self.center += 1;
            if let Some(score) = score {
                out = self.detect(tc, score);
            }
            // Drop what the next center no longer needs on its left.
            if self.center < self.signal.len {
                let (tn, _) = self.signal.get(self.center);
                while self.center > 0 && self.signal.front().is_some_and(|(t, _)| t < tn - w) {
                    self.signal.pop_front();
                    self.center -= 1;
                }
            }
        }
        out
    }

    fn restart(&mut self) {
        self.lowpass = None;
        self.signal.clear();
        self.center = 0;
        self.scores.clear();
        self.score_sum = 0.0;
        self.score_sum_sq = 0.0;
        self.pushes_since_resum = 0;
    }

    fn lowpass(&mut self, m: f64, dt: Option<f64>) -> f64 {
        let (a, b) = match (self.lowpass, dt) {
            (Some((a, b)), Some(dt)) => {
                let alpha = 1.0 - (-2.0 * std::f64::consts::PI * self.settings.lowpass_hz * dt).exp();
                let a = a + alpha * (m - a);
                (a, b + alpha * (a - b))
            }
            _ => (m, m),
        };
        self.lowpass = Some((a, b));
        b
    }

    /// Mean-difference score of `signal[c]`; `None` until both sides have samples.
    fn score(&self, c: usize) -> Option<f64> {
        let (tc, xc) = self.signal.get(c);
        let w = self.settings.score_window_s;
        let (mut sl, mut nl, mut sr, mut nr) = (0.0, 0usize, 0.0, 0usize);
        for i in 0..self.signal.len {
            let (t, x) = self.signal.get(i);
            if i < c && t >= tc - w {
                sl += x;
                nl += 1;
            } else if i > c && t <= tc + w {
                sr += x;
                nr += 1;
            }
        }
        (nl > 0 && nr > 0).then(|| xc - 0.5 * (sl / nl as f64 + sr / nr as f64))
    }

    /// Threshold test against the recent scores, then the minimum-interval post-processing.
    fn detect(&mut self, tc: f64, score: f64) -> Option<Step> {
        let n = self.scores.len as f64;
        let threshold = if n >= 2.0 {
            let mean = self.score_sum / n;
            let var = (self.score_sum_sq / n - mean * mean).max(0.0);
            mean + self.settings.threshold_std * var.sqrt()
        } else {
            f64::INFINITY
        };
        self.diagnostics.score_mps2 = score;
        self.diagnostics.threshold_mps2 = threshold;
        self.push_score(tc, score);

        let mut emitted = None;
        if let Some(p) = self.pending {
            if tc - p.t_s >= self.settings.min_interval_s {
                self.pending = None;
                self.steps += 1;
                emitted = Some(p);
            }
        }
        if score > threshold && score >= self.settings.min_score_mps2 {
            let candidate = Step { t_s: tc, peak_mps2: score };
            match self.pending {
                Some(p) if p.peak_mps2 >= score => self.diagnostics.too_close += 1,
                Some(_) => {
                    self.diagnostics.too_close += 1;
                    self.pending = Some(candidate);
                }
                None => self.pending = Some(candidate),
            }
        }
        emitted
    }

    fn push_score(&mut self, tc: f64, score: f64) {
        let l = self.settings.stats_window_s;
        while let Some((t, s)) = self.scores.front() {
            if t >= tc - l && !self.scores.is_full() {
                break;
            }
            self.scores.pop_front();
            self.score_sum -= s;
            self.score_sum_sq -= s * s;
        }
        self.scores.push_back((tc, score));
        self.score_sum += score;
        self.score_sum_sq += score * score;
        // Re-sum now and then so that floating-point drift cannot build up.
        self.pushes_since_resum += 1;
        if self.pushes_since_resum >= self.scores.buf.len() {
            self.pushes_since_resum = 0;
            let (mut s1, mut s2) = (0.0, 0.0);
            for i in 0..self.scores.len {
                let s = self.scores.get(i).1;
                s1 += s;
                s2 += s * s;
            }
            self.score_sum = s1;
            self.score_sum_sq = s2;
        }
    }

    /// Steps confirmed so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// A step still waiting for its minimum interval to pass (reported by the next samples).
    pub fn pending(&self) -> Option<&Step> {
        self.pending.as_ref()
    }

    /// Diagnostics.
    pub fn diagnostics(&self) -> &WindowedStepDiagnostics {
        &self.diagnostics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A synthetic gait: vertical bounce at the step frequency plus a smaller stride-frequency
    /// sway and a heel-strike harmonic, on top of gravity along a tilted axis, with deterministic noise.
    fn gait(rate_hz: f64, step_hz: f64, amp_mps2: f64, seconds: f64) -> Vec<(f64, Vector3<f64>)> {
        let n = (seconds * rate_hz) as usize;
        let g = Vector3::new(2.0, 6.0, 7.3);
        let up = g.normalize();
        (0..n)
            .map(|k| {
                let t = k as f64 / rate_hz;
                let ph = 2.0 * PI * step_hz * t;
                let v = amp_mps2 * (ph.sin() + 0.3 * (0.5 * ph).sin() + 0.2 * (2.0 * ph).sin());
                let noise = 0.05 * amp_mps2 * (((k * 7919) % 101) as f64 / 101.0 - 0.5);
                (t, g + up * (v + noise))
            })
            .collect()
    }

    fn count(d: &mut WindowedStepDetector, xs: &[(f64, Vector3<f64>)]) -> u64 {
        xs.iter().filter(|(t, a)| d.update(*t, a).is_some()).count() as u64
    }

    #[test]
    fn counts_gaits_at_any_rate_and_amplitude() {
        for &rate in &[25.0, 50.0, 100.0, 200.0, 400.0] {
            for &(step_hz, amp) in &[(1.6, 1.0), (2.0, 3.0), (2.4, 8.0)] {
                let mut d = WindowedStepDetector::new(WindowedStepSettings::default());
                let xs = gait(rate, step_hz, amp, 30.0);
                let n = count(&mut d, &xs);
                let truth = 30.0 * step_hz;
                // The first stats window and the final look-ahead can miss about two steps.
                assert!((n as f64 - truth).abs() <= 3.0, "rate {rate} f {step_hz} amp {amp}: {n} vs {truth}");
                assert_eq!(d.diagnostics().overflow, 0);
            }
        }
    }

    #[test]
    fn irregular_sampling_counts_the_same() {
        let xs = gait(200.0, 1.8, 2.0, 30.0);
        // Keep a pseudo-random 60 % of the samples: intervals of 5-25 ms.
        let kept: Vec<_> = xs.iter().enumerate().filter(|(k, _)| (k * 37) % 10 < 6).map(|(_, s)| *s).collect();
        let mut d = WindowedStepDetector::new(WindowedStepSettings::default());
        let n = count(&mut d, &kept);
        assert!((n as f64 - 54.0).abs() <= 3.0, "{n}");
    }

    #[test]
    fn still_phone_counts_nothing() {
        let mut d = WindowedStepDetector::new(WindowedStepSettings::default());
        for k in 0..6000 {
            let jitter = 0.03 * (((k * 7919) % 13) as f64 / 13.0 - 0.5);
            assert!(d.update(k as f64 * 0.01, &Vector3::new(0.1, 0.2, 9.81 + jitter)).is_none());
        }
        assert_eq!(d.steps(), 0);
    }

    #[test]
    fn bad_samples_are_counted_and_change_nothing() {
        let xs = gait(100.0, 1.8, 2.0, 20.0);
        let mut a = WindowedStepDetector::new(WindowedStepSettings::default());
        let mut b = WindowedStepDetector::new(WindowedStepSettings::default());
        let (mut na, mut nb) = (0, 0);
        for (k, (t, acc)) in xs.iter().enumerate() {
            na += a.update(*t, acc).is_some() as u32;
            nb += b.update(*t, acc).is_some() as u32;
            if k % 50 == 7 {
                assert!(b.update(*t - 0.5, acc).is_none());
                assert!(b.update(*t, acc).is_none());
                assert!(b.update(f64::NAN, acc).is_none());
                assert!(b.update(*t + 0.001, &Vector3::new(f64::NAN, 0.0, 9.8)).is_none());
                assert!(b.update(f64::INFINITY, acc).is_none());
            }
        }
        assert_eq!(na, nb);
        assert!(na > 30);
        assert_eq!(b.diagnostics().rejected_time, 2 * 40);
        assert_eq!(b.diagnostics().rejected_non_finite, 3 * 40);
        assert_eq!(b.diagnostics().samples, a.diagnostics().samples);
        assert_eq!(b.diagnostics().filtered_mps2, a.diagnostics().filtered_mps2);
    }

    #[test]
    fn gaps_restart_and_invalid_settings_fall_back() {
        let mut d = WindowedStepDetector::new(WindowedStepSettings {
            lowpass_hz: f64::NAN,
            score_window_s: -1.0,
            max_rate_hz: 0.0,
            ..Default::default()
        });
        assert_eq!(d.settings(), &WindowedStepSettings::default());
        let xs = gait(50.0, 2.0, 2.0, 10.0);
        let mut n = count(&mut d, &xs);
        let later: Vec<_> = xs.iter().map(|(t, a)| (t + 100.0, *a)).collect();
        n += count(&mut d, &later);
        assert_eq!(d.diagnostics().gaps, 1);
        assert!((n as f64 - 40.0).abs() <= 6.0, "{n}");
    }

    #[test]
    fn faster_than_max_rate_overflows_without_panicking() {
        let mut d = WindowedStepDetector::new(WindowedStepSettings { max_rate_hz: 50.0, ..Default::default() });
        let n = count(&mut d, &gait(400.0, 2.0, 2.0, 10.0));
        assert!(d.diagnostics().overflow > 0);
        assert!(n <= 25, "{n}");
    }
}
