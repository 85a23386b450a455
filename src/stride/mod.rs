//! Step length: a fixed length, the inverted pendulum model (Alvarez et al.) and Weinberg's
//! model, behind one [`StepLength`] contract.
//!
//! A model sees every accelerometer sample as the **vertical linear acceleration** in
//! [`crate::NavFrame::Enu`] (up component of the device acceleration rotated by the attitude,
//! gravity removed, m/s²) through [`StepLength::update`], and is asked for the length of each
//! detected step through [`StepLength::step_length_m`] with the step's time. The models that use
//! the signal keep a fixed-size history ([`window::SampleWindow`], allocated once) and evaluate the
//! samples between the previous step and this one, so per-sample work is constant and allocation-free.
//!
//! Both signal models are linear in their scale `K`: [`crate::eval::stride_calibration`] finds the `K` that makes the
//! step lengths of one walk of known length add up to that length.
//!
//! Evaluation on the IPIN walks (K calibrated on routes 01, 02, 21, 22, 23, reported on 03, 04,
//! 24, 25, 26): see [`crate::eval::distance`]. There a calibrated fixed length is as good as or
//! better than both signal models, so [`StrideSettings::default`] stays the fixed 0.7 m.
use serde::Serialize;
use crate::settings::{check_open_closed, check_range, SettingsError};

pub mod pendulum;
pub mod weinberg;
pub mod window;

pub use pendulum::{Pendulum, PendulumDiagnostics, PendulumSettings};
pub use weinberg::{Weinberg, WeinbergDiagnostics, WeinbergSettings};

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
    /// Feeds one accelerometer sample as vertical linear acceleration (ENU up, gravity removed),
    /// m/s², at `t_s`. Non-finite input is ignored (and counted by models that use it). The
    /// default ignores the signal.
    fn update(&mut self, t_s: f64, vertical_accel_mps2: f64) {
        let _ = (t_s, vertical_accel_mps2);
    }
    /// Length of the step ending at `step_t_s`, m (finite and ≥ 0).
    fn step_length_m(&mut self, step_t_s: f64) -> f64;
}

/// Every step has the same length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedStride {
    settings: FixedStrideSettings,
}

impl FixedStride {
    /// A model with `settings`; a length outside (0, 3] m is refused.
    pub fn new(settings: FixedStrideSettings) -> Result<Self, SettingsError> {
        check_step_length("step_length_m", settings.step_length_m)?;
        Ok(Self { settings })
    }
}

/// The rule of every step length in the library's settings: finite, in (0, 3] m.
pub fn check_step_length(name: &str, l: f64) -> Result<(), SettingsError> {
    check_open_closed(name, l, 0.0, 3.0, "must be a step length in (0, 3] m")
}

impl StepLength for FixedStride {
    fn step_length_m(&mut self, _t_s: f64) -> f64 {
        self.settings.step_length_m
    }
}

/// Which step-length model the pipeline uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StrideModel {
    /// [`FixedStride`].
    #[default]
    Fixed,
    /// [`Pendulum`].
    Pendulum,
    /// [`Weinberg`].
    Weinberg,
}

impl StrideModel {
    /// All models, in report order.
    pub const ALL: [StrideModel; 3] = [StrideModel::Fixed, StrideModel::Pendulum, StrideModel::Weinberg];

    /// Lower-case name (`fixed`, `pendulum`, `weinberg`).
    pub fn name(self) -> &'static str {
        match self {
            StrideModel::Fixed => "fixed",
            StrideModel::Pendulum => "pendulum",
            StrideModel::Weinberg => "weinberg",
        }
    }
}

impl std::str::FromStr for StrideModel {
    type Err = crate::settings::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "fixed" => Ok(StrideModel::Fixed),
            "pendulum" => Ok(StrideModel::Pendulum),
            "weinberg" => Ok(StrideModel::Weinberg),
            other => Err(crate::settings::UnknownName { what: "stride model", given: other.to_string(), expected: "fixed, pendulum or weinberg" }),
        }
    }
}

/// Step-length settings of the pipeline: the model in use and the settings of each model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrideSettings {
    /// Model in use. Default [`StrideModel::Fixed`] (the others are not shown to be better on
    /// every walk; see the crate's evaluation notes in [`crate::eval::distance`]).
    pub model: StrideModel,
    /// Step length of the fixed model, m (as [`FixedStrideSettings::step_length_m`]). Default 0.7.
    pub step_length_m: f64,
    /// Inverted pendulum model.
    pub pendulum: PendulumSettings,
    /// Weinberg model.
    pub weinberg: WeinbergSettings,
    /// Gravity removed from the ENU up component of the acceleration before the models see it,
    /// m/s². Default 9.81. A residual offset (accelerometer scale error, local gravity) is
    /// removed per step by the models.
    pub gravity_mps2: f64,
}

impl Default for StrideSettings {
    fn default() -> Self {
        Self {
            model: StrideModel::Fixed,
            step_length_m: FixedStrideSettings::default().step_length_m,
            pendulum: PendulumSettings::default(),
            weinberg: WeinbergSettings::default(),
            gravity_mps2: 9.81,
        }
    }
}

impl StrideSettings {
    /// Settings using `model`, everything else default.
    pub fn with_model(model: StrideModel) -> Self {
        Self { model, ..Self::default() }
    }

    /// Defaults for a walker of `body_height_m` (pendulum leg length = 0.53 · height, see
    /// [`PendulumSettings::for_body_height`]); a non-finite or non-positive height keeps the defaults.
    pub fn for_body_height(model: StrideModel, body_height_m: f64) -> Self {
        Self { model, pendulum: PendulumSettings::for_body_height(body_height_m), ..Self::default() }
    }

    /// The scale `K` of the model in use: the step length for the fixed model, `k` for the others.
    pub fn k(&self) -> f64 {
        match self.model {
            StrideModel::Fixed => self.step_length_m,
            StrideModel::Pendulum => self.pendulum.k,
            StrideModel::Weinberg => self.weinberg.k,
        }
    }

    /// Checks the settings: step lengths in (0, 3] m, scales K in (0, 10], leg length in (0, 3] m,
    /// windows and gravity positive.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_step_length("step_length_m", self.step_length_m)?;
        check_range("gravity_mps2", self.gravity_mps2, 1.0, 20.0, "must be in [1, 20] m/s²")?;
        let p = &self.pendulum;
        check_open_closed("pendulum.k", p.k, 0.0, 10.0, "must be in (0, 10]")?;
        check_step_length("pendulum.leg_length_m", p.leg_length_m)?;
        check_open_closed("pendulum.max_step_s", p.max_step_s, 0.0, 10.0, "must be in (0, 10] s")?;
        check_open_closed("pendulum.highpass_hz", p.highpass_hz, 0.0, 50.0, "must be in (0, 50] Hz")?;
        check_open_closed("pendulum.max_gap_s", p.max_gap_s, 0.0, 60.0, "must be in (0, 60] s")?;
        check_step_length("pendulum.fallback_step_length_m", p.fallback_step_length_m)?;
        let w = &self.weinberg;
        check_open_closed("weinberg.k", w.k, 0.0, 10.0, "must be in (0, 10]")?;
        check_open_closed("weinberg.max_step_s", w.max_step_s, 0.0, 10.0, "must be in (0, 10] s")?;
        check_step_length("weinberg.fallback_step_length_m", w.fallback_step_length_m)?;
        for (name, n) in [
            ("pendulum.min_samples", p.min_samples),
            ("pendulum.history_samples", p.history_samples),
            ("weinberg.smoothing_samples", w.smoothing_samples),
            ("weinberg.min_samples", w.min_samples),
            ("weinberg.history_samples", w.history_samples),
        ] {
            if !(1..=65_536).contains(&n) {
                return Err(SettingsError::new(name, n, "must be 1 to 65536 samples"));
            }
        }
        Ok(())
    }

    /// A copy with the scale of the model in use set to `k`.
    pub fn with_k(mut self, k: f64) -> Self {
        match self.model {
            StrideModel::Fixed => self.step_length_m = k,
            StrideModel::Pendulum => self.pendulum.k = k,
            StrideModel::Weinberg => self.weinberg.k = k,
        }
        self
    }
}

/// The step-length model chosen by [`StrideSettings::model`].
#[derive(Debug, Clone)]
pub enum Stride {
    /// Fixed length.
    Fixed(FixedStride),
    /// Inverted pendulum.
    Pendulum(Pendulum),
    /// Weinberg.
    Weinberg(Weinberg),
}

impl Stride {
    /// The model selected by `settings`; settings outside their rules are refused.
    pub fn new(settings: &StrideSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(match settings.model {
            StrideModel::Fixed => Stride::Fixed(FixedStride::new(FixedStrideSettings { step_length_m: settings.step_length_m })?),
            StrideModel::Pendulum => Stride::Pendulum(Pendulum::new(settings.pendulum)),
            StrideModel::Weinberg => Stride::Weinberg(Weinberg::new(settings.weinberg)),
        })
    }

    /// Which model this is.
    pub fn model(&self) -> StrideModel {
        match self {
            Stride::Fixed(_) => StrideModel::Fixed,
            Stride::Pendulum(_) => StrideModel::Pendulum,
            Stride::Weinberg(_) => StrideModel::Weinberg,
        }
    }
}

impl StepLength for Stride {
    fn update(&mut self, t_s: f64, vertical_accel_mps2: f64) {
        match self {
            Stride::Fixed(m) => m.update(t_s, vertical_accel_mps2),
            Stride::Pendulum(m) => m.update(t_s, vertical_accel_mps2),
            Stride::Weinberg(m) => m.update(t_s, vertical_accel_mps2),
        }
    }
    fn step_length_m(&mut self, step_t_s: f64) -> f64 {
        match self {
            Stride::Fixed(m) => m.step_length_m(step_t_s),
            Stride::Pendulum(m) => m.step_length_m(step_t_s),
            Stride::Weinberg(m) => m.step_length_m(step_t_s),
        }
    }
}

/// A usable positive length or 0 (models never return NaN or negative lengths).
pub(crate) fn sanitize_positive(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 { x } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_round_trips_for_every_model() {
        for m in StrideModel::ALL {
            let s = StrideSettings::with_model(m).with_k(0.123);
            assert_eq!(s.k(), 0.123);
            assert_eq!(m.name().parse::<StrideModel>().unwrap(), m);
        }
        assert!("stilts".parse::<StrideModel>().is_err());
    }

    #[test]
    fn fixed_ignores_the_signal() {
        let mut s = Stride::new(&StrideSettings::default()).unwrap();
        s.update(0.0, 100.0);
        s.update(f64::NAN, f64::NAN);
        assert_eq!(s.step_length_m(1.0), 0.7);
        assert_eq!(s.model(), StrideModel::Fixed);
    }

    #[test]
    fn one_rule_for_step_lengths() {
        for bad in [-1.0, 0.0, 3.5, f64::NAN, f64::INFINITY] {
            assert!(FixedStride::new(FixedStrideSettings { step_length_m: bad }).is_err(), "{bad}");
            let s = StrideSettings { step_length_m: bad, ..Default::default() };
            assert_eq!(s.validate().unwrap_err().name, "step_length_m", "{bad}");
            assert!(Stride::new(&s).is_err());
        }
        assert!(FixedStride::new(FixedStrideSettings { step_length_m: 0.65 }).is_ok());
    }
}
