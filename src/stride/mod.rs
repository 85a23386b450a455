//! Step length. The walking skeleton uses a fixed length; later models (inverted pendulum,
//! Weinberg) implement the same [`StepLength`] contract.
use serde::Serialize;

/// Settings of the fixed step-length model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FixedStrideSettings {
    /// Length of every step, m. Default 0.7 (a typical adult walking step).
    pub step_length_m: f64,
}

impl Default for FixedStrideSettings {
    fn default() -> Self {
        Self { step_length_m: 0.7 }
    }
}

/// A step-length model: turns a detected step into metres.
pub trait StepLength {
    /// Length of the step ending at `t_s`, m.
    fn step_length_m(&mut self, t_s: f64) -> f64;
}

/// Every step has the same length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedStride {
    settings: FixedStrideSettings,
}

impl FixedStride {
    /// A model with `settings`; a non-finite or negative length becomes 0.
    pub fn new(settings: FixedStrideSettings) -> Self {
        let l = settings.step_length_m;
        Self { settings: FixedStrideSettings { step_length_m: if l.is_finite() && l > 0.0 { l } else { 0.0 } } }
    }
}

impl StepLength for FixedStride {
    fn step_length_m(&mut self, _t_s: f64) -> f64 {
        self.settings.step_length_m
    }
}
