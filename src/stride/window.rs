//! A fixed-capacity history of `(time, value)` samples (ring buffer allocated once), from which
//! the step-length models read the samples of one step.
use serde::Serialize;

/// Ring buffer of the latest `capacity` samples, oldest overwritten first.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleWindow {
    t_s: Vec<f64>,
    value: Vec<f64>,
    next: usize,
    len: usize,
}

/// The part of the history one step uses.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StepSpan {
    /// Samples in the span.
    pub samples: usize,
    /// Time of the first sample, s.
    pub first_t_s: f64,
    /// Time of the last sample, s.
    pub last_t_s: f64,
    /// True when the history no longer held the start of the requested span (capacity too small
    /// for the sample rate).
    pub truncated: bool,
}

impl SampleWindow {
    /// Largest capacity, samples (2^16: over 10 minutes at 100 Hz, 1 MiB).
    pub const MAX_CAPACITY: usize = 1 << 16;

    /// A history of at most `capacity` samples, clamped to `[2, MAX_CAPACITY]`.
    pub fn new(capacity: usize) -> Self {
        let n = capacity.clamp(2, Self::MAX_CAPACITY);
        Self { t_s: vec![0.0; n], value: vec![0.0; n], next: 0, len: 0 }
    }

    /// Capacity, samples.
    pub fn capacity(&self) -> usize {
        self.t_s.len()
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Time of the newest sample, if any.
    pub fn last_t_s(&self) -> Option<f64> {
        (self.len > 0).then(|| self.t_s[(self.next + self.capacity() - 1) % self.capacity()])
    }

    /// Appends a sample. The caller keeps times non-decreasing.
    pub fn push(&mut self, t_s: f64, value: f64) {
        let n = self.capacity();
        self.t_s[self.next] = t_s;
        self.value[self.next] = value;
        self.next = (self.next + 1) % n;
        self.len = (self.len + 1).min(n);
    }

    /// Calls `f(t, value)` in time order for every held sample with `t0 ≤ t ≤ t1`; returns what
    /// was visited.
    pub fn for_each_in(&self, t0_s: f64, t1_s: f64, mut f: impl FnMut(f64, f64)) -> StepSpan {
        let n = self.capacity();
        let start = (self.next + n - self.len) % n;
        let mut span = StepSpan { truncated: self.len == n && self.len > 0 && self.t_s[start] > t0_s, ..Default::default() };
        for i in 0..self.len {
            let k = (start + i) % n;
            let t = self.t_s[k];
            if t < t0_s {
                continue;
            }
            if t > t1_s {
                break;
            }
            if span.samples == 0 {
                span.first_t_s = t;
            }
            span.last_t_s = t;
            span.samples += 1;
            f(t, self.value[k]);
        }
        span
    }
}

/// Step bookkeeping shared by the window-based models: where the next step begins, and the
/// length a step gets when it cannot be measured (the last measured one, else the setting).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepClock {
    prev_step_t_s: f64,
    last_length_m: Option<f64>,
}

impl StepClock {
    /// No step yet.
    pub(crate) fn new() -> Self {
        Self { prev_step_t_s: f64::NEG_INFINITY, last_length_m: None }
    }

    /// Start of the step ending at `step_t_s`: the previous step, at most `max_step_s` earlier;
    /// the next step then starts at `step_t_s`. `None` (state unchanged) for a non-finite time.
    pub(crate) fn begin(&mut self, step_t_s: f64, max_step_s: f64) -> Option<f64> {
        if !step_t_s.is_finite() {
            return None;
        }
        let t0 = self.prev_step_t_s.max(step_t_s - max_step_s);
        self.prev_step_t_s = step_t_s;
        Some(t0)
    }

    /// Samples before `t_s` no longer belong to the next step (the signal restarted).
    pub(crate) fn restart_at(&mut self, t_s: f64) {
        self.prev_step_t_s = self.prev_step_t_s.max(t_s);
    }

    /// Length of a step that could not be measured, m.
    pub(crate) fn fallback_m(&self, fallback_setting_m: f64) -> f64 {
        self.last_length_m.unwrap_or(super::sanitize_positive(fallback_setting_m))
    }

    /// Records a measured length and returns it.
    pub(crate) fn measured(&mut self, length_m: f64) -> f64 {
        self.last_length_m = Some(length_m);
        length_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn keeps_the_latest_samples_in_order() {
        let mut w = SampleWindow::new(4);
        for k in 0..6 {
            w.push(k as f64, 10.0 * k as f64);
        }
        let mut seen = Vec::new();
        let span = w.for_each_in(0.0, 4.0, |t, v| seen.push((t, v)));
        assert_eq!(seen, vec![(2.0, 20.0), (3.0, 30.0), (4.0, 40.0)]);
        assert!(span.truncated);
        assert_eq!((span.first_t_s, span.last_t_s, span.samples), (2.0, 4.0, 3));
        let span = w.for_each_in(3.0, 9.0, |_, _| {});
        assert!(!span.truncated && span.samples == 3);
        assert_eq!(w.last_t_s(), Some(5.0));
    }
}
