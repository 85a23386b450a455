//! How the phone is carried, recognised from the accelerometer alone (the thesis's outlook asks
//! for this motion-mode recognition): in the hand (held in front, the texting pose), in a trouser
//! pocket, in a bag, on the body (armband, neck pouch) or in a swinging hand.
//!
//! Every `window_s` of walking gives four features, computed on the fly (the only buffer is the
//! window's 40 ms bins of `|a|`, allocated once):
//! - **tilt**, degrees: the angle between the device's z axis (out of the screen) and the window's
//!   mean acceleration (gravity). About 20-60° in the hand, 75-90° in a pocket or on the body.
//! - **wobble**, degrees: the mean angle between the short-term acceleration direction (low-passed
//!   over `fast_s`) and the slow one (over `slow_s`): how much the phone's attitude swings with
//!   each stride. Small in the hand and on the body, large in a pocket, a bag and a swinging arm.
//! - **spread**, m/s²: the standard deviation of `|a|`: how hard the phone is shaken.
//! - **stride against step**: how much more `|a|` repeats at the stride (0.8-1.5 s) than at the
//!   step (0.35-0.75 s), from its autocorrelation over the window (`|a|` averaged into 40 ms
//!   bins). On a thigh the two legs' steps differ, so a pocket repeats at the stride; in the
//!   hand and on the body every step looks alike.
//!
//! A window whose spread is under `min_motion_mps2` is not walking and leaves the position as it
//! was. Otherwise the position is the most likely class of a Gaussian naive-Bayes model
//! ([`CarryModel`]: one mean and standard deviation per class and feature), fitted by
//! [`CarryModel::fit`]. The shipped model ([`CarryModel::default`]) was fitted on the Oxford
//! step-counter traces and the IPIN tuning routes (docs/accuracy.md has the command, the split
//! and the recognition per carrying position on people it was not fitted on).

use crate::settings::{check_open_closed, SettingsError};
use nalgebra::Vector3;
use serde::Serialize;

/// How the phone is carried.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CarryPosition {
    /// Held in front in the hand (reading or texting).
    Hand,
    /// In a trouser pocket, front or back.
    Pocket,
    /// In a bag or purse.
    Bag,
    /// Strapped to the body: an armband or a neck pouch.
    Body,
    /// In a hand that swings with the arm.
    Swinging,
}

impl CarryPosition {
    /// Every position, in [`CarryModel::classes`]'s order.
    pub const ALL: [CarryPosition; 5] =
        [CarryPosition::Hand, CarryPosition::Pocket, CarryPosition::Bag, CarryPosition::Body, CarryPosition::Swinging];

    /// The name reports use (`hand`, `pocket`, ...).
    pub fn name(self) -> &'static str {
        match self {
            CarryPosition::Hand => "hand",
            CarryPosition::Pocket => "pocket",
            CarryPosition::Bag => "bag",
            CarryPosition::Body => "body",
            CarryPosition::Swinging => "swinging",
        }
    }

    /// The position of an Oxford step-counter trace's position label (`InHand`, `FrontPocket`,
    /// `BackPocket`, `Purse`, `Armband`, `NeckPouch`, `SwingingArm`; any case).
    pub fn of_oxford_label(label: &str) -> Option<CarryPosition> {
        Some(match label.to_ascii_lowercase().as_str() {
            "inhand" => CarryPosition::Hand,
            "frontpocket" | "backpocket" => CarryPosition::Pocket,
            "purse" => CarryPosition::Bag,
            "armband" | "neckpouch" => CarryPosition::Body,
            "swingingarm" => CarryPosition::Swinging,
            _ => return None,
        })
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// How many features a window has.
pub const FEATURES: usize = 4;

/// One window's features.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CarryFeatures {
    /// Angle between the device z axis and gravity, degrees (0 = screen up, 90 = upright).
    pub tilt_deg: f64,
    /// Mean angle between the fast and the slow acceleration direction, degrees.
    pub wobble_deg: f64,
    /// Standard deviation of the acceleration magnitude, m/s².
    pub spread_mps2: f64,
    /// Periodicity of `|a|` at the stride against the step: the largest autocorrelation at a lag
    /// of 0.8-1.5 s minus the largest at 0.35-0.75 s (−1 to 2). Positive where the two legs'
    /// steps differ, as on a thigh (a pocket); about zero or negative where every step looks
    /// alike (the hand, the body).
    pub stride_vs_step: f64,
}

impl CarryFeatures {
    fn array(&self) -> [f64; FEATURES] {
        [self.tilt_deg, self.wobble_deg, self.spread_mps2, self.stride_vs_step]
    }
}

/// One class of the model: mean and standard deviation of each feature (tilt °, wobble °,
/// spread m/s², stride-versus-step periodicity).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CarryClass {
    /// Feature means.
    pub mean: [f64; FEATURES],
    /// Feature standard deviations (each at least [`CarryModel::MIN_SD`]).
    pub sd: [f64; FEATURES],
}

/// A Gaussian naive-Bayes model of the features per position, equal priors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CarryModel {
    /// One class per [`CarryPosition::ALL`] entry; `None`: the position is never chosen (it had
    /// no training window).
    pub classes: [Option<CarryClass>; 5],
}

impl Default for CarryModel {
    /// Fitted by [`CarryModel::fit`] on every Oxford trace and the walking windows of the IPIN
    /// tuning routes, with the default [`CarrySettings`] (`tests/native/steps_real.rs` refits it
    /// and checks these numbers).
    fn default() -> Self {
        let c = |mean: [f64; FEATURES], sd: [f64; FEATURES]| Some(CarryClass { mean, sd });
        Self {
            classes: [
                c([38.3548, 9.5570, 2.0182, -0.0749], [17.4525, 14.8834, 1.1692, 0.0959]),
                c([78.6399, 8.9532, 4.4763, 0.3529], [10.3563, 4.1053, 1.4288, 0.1364]),
                c([49.5980, 9.3598, 3.6685, -0.0516], [25.2711, 6.4360, 0.9378, 0.0818]),
                c([77.9535, 6.0165, 2.8852, -0.0972], [7.7105, 2.6233, 0.6836, 0.0439]),
                c([81.6957, 8.3206, 1.9052, 0.1169], [7.6165, 5.3394, 0.1854, 0.0881]),
            ],
        }
    }
}

impl CarryModel {
    /// The smallest standard deviation a class keeps (a feature that never varied in training
    /// would otherwise rule out any other value).
    pub const MIN_SD: [f64; FEATURES] = [2.0, 0.5, 0.1, 0.02];

    /// Fits the model to labelled windows: per position, each feature's mean and standard
    /// deviation. A position without windows gets no class. Non-finite features are ignored.
    pub fn fit(windows: &[(CarryPosition, CarryFeatures)]) -> Self {
        let mut classes = [None; 5];
        for p in CarryPosition::ALL {
            let xs: Vec<[f64; FEATURES]> = windows
                .iter()
                .filter(|(q, f)| *q == p && f.array().iter().all(|v| v.is_finite()))
                .map(|(_, f)| f.array())
                .collect();
            if xs.is_empty() {
                continue;
            }
            let n = xs.len() as f64;
            let mut mean = [0.0; FEATURES];
            let mut sd = [0.0; FEATURES];
            for k in 0..FEATURES {
                mean[k] = xs.iter().map(|x| x[k]).sum::<f64>() / n;
                let var = xs.iter().map(|x| (x[k] - mean[k]).powi(2)).sum::<f64>() / n;
                sd[k] = var.sqrt().max(Self::MIN_SD[k]);
            }
            classes[p.index()] = Some(CarryClass { mean, sd });
        }
        Self { classes }
    }

    /// Log-likelihood of `f` under each position (`-inf` for a position without a class).
    pub fn log_likelihoods(&self, f: &CarryFeatures) -> [f64; 5] {
        let x = f.array();
        let mut out = [f64::NEG_INFINITY; 5];
        for (slot, class) in out.iter_mut().zip(&self.classes) {
            if let Some(c) = class {
                *slot = (0..FEATURES).map(|k| -0.5 * ((x[k] - c.mean[k]) / c.sd[k]).powi(2) - c.sd[k].ln()).sum();
            }
        }
        out
    }

    /// The most likely position of `f`; `None` when the model has no class or `f` is not finite.
    pub fn classify(&self, f: &CarryFeatures) -> Option<CarryPosition> {
        let ll = self.log_likelihoods(f);
        let (best, value) = ll.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        value.is_finite().then_some(CarryPosition::ALL[best])
    }

    /// Checks that at least one class exists and every mean and deviation is finite (deviations
    /// positive).
    pub fn validate(&self) -> Result<(), SettingsError> {
        if self.classes.iter().all(Option::is_none) {
            return Err(SettingsError::new("model.classes", "none", "at least one class"));
        }
        for c in self.classes.iter().flatten() {
            if c.mean.iter().any(|v| !v.is_finite()) || c.sd.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(SettingsError::new("model.classes", format!("{c:?}"), "finite means, positive finite deviations"));
            }
        }
        Ok(())
    }
}

/// Settings of the carrying-position recogniser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CarrySettings {
    /// Length of a window, s. Default 4.0 (about eight steps). Range (0, 60].
    pub window_s: f64,
    /// Time constant of the fast acceleration direction, s. Default 0.125. Range (0, 10].
    pub fast_s: f64,
    /// Time constant of the slow acceleration direction (gravity), s. Default 2.0. Range (0, 60].
    pub slow_s: f64,
    /// A window whose `|a|` varies less than this (standard deviation, m/s²) is not walking and
    /// is not classified. Default 0.6. Range (0, 50].
    pub min_motion_mps2: f64,
    /// A gap between samples longer than this restarts the window and the filters, s.
    /// Default 0.5. Range (0, 60].
    pub max_gap_s: f64,
    /// The model.
    pub model: CarryModel,
}

impl Default for CarrySettings {
    fn default() -> Self {
        Self { window_s: 4.0, fast_s: 0.125, slow_s: 2.0, min_motion_mps2: 0.6, max_gap_s: 0.5, model: CarryModel::default() }
    }
}

impl CarrySettings {
    /// Checks the settings (the ranges above, and the model).
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("window_s", self.window_s, 0.0, 60.0, "in (0, 60] s")?;
        check_open_closed("fast_s", self.fast_s, 0.0, 10.0, "in (0, 10] s")?;
        check_open_closed("slow_s", self.slow_s, 0.0, 60.0, "in (0, 60] s")?;
        check_open_closed("min_motion_mps2", self.min_motion_mps2, 0.0, 50.0, "in (0, 50] m/s²")?;
        check_open_closed("max_gap_s", self.max_gap_s, 0.0, 60.0, "in (0, 60] s")?;
        self.model.validate()
    }
}

/// What the recogniser has seen.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct CarryDiagnostics {
    /// Windows classified, per position (in [`CarryPosition::ALL`]'s order).
    pub windows: [u64; 5],
    /// Windows not classified because the phone was not walking.
    pub still_windows: u64,
    /// The last window's features (classified or not).
    pub last_features: Option<CarryFeatures>,
}

/// `|a|` is averaged into bins of this length for the autocorrelation, s (25 Hz: well above the
/// 1-2.5 Hz of steps, and the same lags whatever the sensor's rate).
const BIN_S: f64 = 0.04;

/// The step lags (0.35-0.75 s) and the stride lags (0.8-1.5 s), in bins.
const STEP_LAGS: std::ops::RangeInclusive<usize> = 9..=19;
const STRIDE_LAGS: std::ops::RangeInclusive<usize> = 20..=38;

/// The carrying-position recogniser, streaming: constant time and no allocation per sample (the
/// window's bins of `|a|` are allocated once, for `window_s`).
#[derive(Debug, Clone)]
pub struct CarryClassifier {
    settings: CarrySettings,
    /// Mean `|a|` per [`BIN_S`] of the window so far.
    bins: Vec<f64>,
    bin_sum: f64,
    bin_n: u32,
    fast: Option<Vector3<f64>>,
    slow: Option<Vector3<f64>>,
    t_last: f64,
    t_start: f64,
    sum_accel: Vector3<f64>,
    sum_norm: f64,
    sum_norm2: f64,
    sum_wobble_deg: f64,
    count: u64,
    position: Option<CarryPosition>,
    diagnostics: CarryDiagnostics,
}

impl CarryClassifier {
    /// A recogniser with no position yet; settings outside their ranges are refused.
    pub fn new(settings: CarrySettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            bins: Vec::with_capacity((settings.window_s / BIN_S).ceil() as usize + 2),
            bin_sum: 0.0,
            bin_n: 0,
            fast: None,
            slow: None,
            t_last: f64::NAN,
            t_start: f64::NAN,
            sum_accel: Vector3::zeros(),
            sum_norm: 0.0,
            sum_norm2: 0.0,
            sum_wobble_deg: 0.0,
            count: 0,
            position: None,
            diagnostics: CarryDiagnostics::default(),
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &CarrySettings {
        &self.settings
    }

    /// The position of the last walking window, `None` before the first.
    pub fn position(&self) -> Option<CarryPosition> {
        self.position
    }

    /// Counts and the last window's features.
    pub fn diagnostics(&self) -> &CarryDiagnostics {
        &self.diagnostics
    }

    fn restart(&mut self) {
        self.fast = None;
        self.slow = None;
        self.start_window(f64::NAN);
    }

    fn start_window(&mut self, t_s: f64) {
        self.t_start = t_s;
        self.bins.clear();
        self.bin_sum = 0.0;
        self.bin_n = 0;
        self.sum_accel = Vector3::zeros();
        self.sum_norm = 0.0;
        self.sum_norm2 = 0.0;
        self.sum_wobble_deg = 0.0;
        self.count = 0;
    }

    /// Largest acceleration magnitude taken, m/s² (1000 g: beyond any phone's accelerometer,
    /// and small enough that a window's sums stay finite).
    pub const MAX_ACCEL_MPS2: f64 = 1.0e4;

    /// One accelerometer sample (device frame, m/s², time in s). Returns the window's features
    /// and position (`None` for a still window) when this sample completes a window. A
    /// non-finite sample, one above [`Self::MAX_ACCEL_MPS2`] or one that goes back in time is
    /// ignored.
    pub fn update(&mut self, t_s: f64, accel_mps2: &Vector3<f64>) -> Option<(CarryFeatures, Option<CarryPosition>)> {
        let plausible = accel_mps2.iter().all(|v| v.abs() <= Self::MAX_ACCEL_MPS2);
        if !t_s.is_finite() || !plausible || t_s < self.t_last {
            return None;
        }
        let dt = t_s - self.t_last;
        if !(dt <= self.settings.max_gap_s) {
            // The first sample, or one after a gap.
            self.restart();
        }
        self.t_last = t_s;
        if self.t_start.is_nan() {
            self.start_window(t_s);
        }
        let a = *accel_mps2;
        let blend = |v: &mut Option<Vector3<f64>>, tau: f64| {
            let alpha = if dt.is_finite() { 1.0 - (-dt / tau).exp() } else { 1.0 };
            *v = Some(v.map_or(a, |v| v + (a - v) * alpha));
        };
        blend(&mut self.fast, self.settings.fast_s);
        blend(&mut self.slow, self.settings.slow_s);
        let (fast, slow) = (self.fast.unwrap_or(a), self.slow.unwrap_or(a));
        let denom = fast.norm() * slow.norm();
        if denom > 0.0 {
            self.sum_wobble_deg += (fast.dot(&slow) / denom).clamp(-1.0, 1.0).acos().to_degrees();
        }
        let norm = a.norm();
        // The bin this sample falls in; bins a gap skipped repeat the last value.
        let bin = ((t_s - self.t_start) / BIN_S) as usize;
        while self.bins.len() < bin && self.bins.len() < self.bins.capacity() {
            let v = if self.bin_n > 0 { self.bin_sum / f64::from(self.bin_n) } else { self.bins.last().copied().unwrap_or(norm) };
            self.bins.push(v);
            self.bin_sum = 0.0;
            self.bin_n = 0;
        }
        self.bin_sum += norm;
        self.bin_n += 1;
        self.sum_accel += a;
        self.sum_norm += norm;
        self.sum_norm2 += norm * norm;
        self.count += 1;
        if t_s - self.t_start < self.settings.window_s {
            return None;
        }
        let n = self.count as f64;
        let g = self.sum_accel / n;
        let mean = self.sum_norm / n;
        let features = CarryFeatures {
            tilt_deg: if g.norm() > 0.0 { (g.z.abs() / g.norm()).clamp(0.0, 1.0).acos().to_degrees() } else { 90.0 },
            wobble_deg: self.sum_wobble_deg / n,
            spread_mps2: (self.sum_norm2 / n - mean * mean).max(0.0).sqrt(),
            stride_vs_step: stride_vs_step(&mut self.bins),
        };
        self.start_window(t_s);
        self.diagnostics.last_features = Some(features);
        let position = if features.spread_mps2 < self.settings.min_motion_mps2 {
            self.diagnostics.still_windows += 1;
            None
        } else {
            let p = self.settings.model.classify(&features);
            if let Some(p) = p {
                self.diagnostics.windows[p.index()] += 1;
                self.position = Some(p);
            }
            p
        };
        Some((features, position))
    }
}

/// The largest autocorrelation of `bins` at the stride lags minus the largest at the step lags
/// (0 for a window too short or flat). `bins` is centred in place.
fn stride_vs_step(bins: &mut [f64]) -> f64 {
    let n = bins.len();
    if n <= *STRIDE_LAGS.end() {
        return 0.0;
    }
    let mean = bins.iter().sum::<f64>() / n as f64;
    bins.iter_mut().for_each(|v| *v -= mean);
    let energy: f64 = bins.iter().map(|v| v * v).sum();
    if !(energy > 0.0) {
        return 0.0;
    }
    let ac = |lag: usize| bins.iter().zip(&bins[lag..]).map(|(a, b)| a * b).sum::<f64>() / energy;
    let best = |lags: std::ops::RangeInclusive<usize>| lags.map(ac).fold(f64::NEG_INFINITY, f64::max);
    best(STRIDE_LAGS) - best(STEP_LAGS)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic walk: gravity at `tilt_deg` from z, a step bounce of `bounce` m/s² at 2 Hz
    /// and an attitude swing of `swing_deg` at the 1 Hz stride.
    fn walk(tilt_deg: f64, bounce: f64, swing_deg: f64, seconds: f64) -> Vec<(f64, Vector3<f64>)> {
        (0..(seconds * 100.0) as usize)
            .map(|i| {
                let t = i as f64 / 100.0;
                let tilt = (tilt_deg + swing_deg * (std::f64::consts::TAU * t).sin()).to_radians();
                let g = Vector3::new(0.0, tilt.sin(), tilt.cos()) * 9.81;
                (t, g * (1.0 + bounce / 9.81 * (std::f64::consts::TAU * 2.0 * t).sin()))
            })
            .collect()
    }

    fn run(c: &mut CarryClassifier, samples: &[(f64, Vector3<f64>)]) -> Vec<(CarryFeatures, Option<CarryPosition>)> {
        samples.iter().filter_map(|(t, a)| c.update(*t, a)).collect()
    }

    #[test]
    fn features_measure_tilt_wobble_and_spread() {
        let mut c = CarryClassifier::new(CarrySettings::default()).unwrap();
        let out = run(&mut c, &walk(30.0, 2.0, 0.0, 20.0));
        assert_eq!(out.len(), 4, "one window per 4 s (20 s, the first sample starts the first)");
        let f = out[2].0;
        assert!((f.tilt_deg - 30.0).abs() < 0.5, "{f:?}");
        assert!(f.wobble_deg < 0.5, "no attitude swing: {f:?}");
        // A sine of amplitude 2 m/s² has a standard deviation of 2/√2.
        assert!((f.spread_mps2 - 2.0 / 2f64.sqrt()).abs() < 0.05, "{f:?}");
        let mut c = CarryClassifier::new(CarrySettings::default()).unwrap();
        let f = run(&mut c, &walk(80.0, 2.0, 20.0, 20.0))[2].0;
        assert!(f.wobble_deg > 5.0, "a 20° swing at 1 Hz: {f:?}");
    }

    #[test]
    fn the_periodicity_feature_tells_alike_steps_from_alternating_ones() {
        let run = |stride_amplitude: f64| {
            let mut c = CarryClassifier::new(CarrySettings::default()).unwrap();
            let samples: Vec<(f64, Vector3<f64>)> = (0..1200)
                .map(|i| {
                    let t = i as f64 / 100.0;
                    // Steps at 2 Hz; every other one stronger by `stride_amplitude` (one leg's).
                    let step = (std::f64::consts::TAU * 2.0 * t).sin().max(0.0);
                    let leg = 1.0 + stride_amplitude * (std::f64::consts::TAU * t).sin();
                    (t, Vector3::new(0.0, 0.0, 9.81 + 3.0 * step * leg))
                })
                .collect();
            let out = run(&mut c, &samples);
            out[1].0.stride_vs_step
        };
        let alike = run(0.0);
        let alternating = run(0.8);
        assert!(alike < 0.05, "alike steps: {alike}");
        assert!(alternating > 0.2, "alternating steps: {alternating}");
        // Too short a window for the stride lags: no periodicity.
        assert_eq!(stride_vs_step(&mut [1.0; 20]), 0.0);
        assert_eq!(stride_vs_step(&mut [1.0; 60]), 0.0, "flat");
    }

    #[test]
    fn a_still_phone_keeps_its_position_and_bad_samples_change_nothing() {
        let mut c = CarryClassifier::new(CarrySettings::default()).unwrap();
        let out = run(&mut c, &walk(30.0, 2.5, 0.0, 12.0));
        assert_eq!(c.position(), Some(CarryPosition::Hand), "{out:?}");
        let still = walk(80.0, 0.0, 0.0, 12.0).into_iter().map(|(t, a)| (t + 12.0, a)).collect::<Vec<_>>();
        run(&mut c, &still);
        assert_eq!(c.position(), Some(CarryPosition::Hand));
        assert!(c.diagnostics().still_windows >= 2);
        let before = c.clone();
        assert!(c.update(f64::NAN, &Vector3::new(0.0, 0.0, 9.8)).is_none());
        assert!(c.update(30.0, &Vector3::new(f64::INFINITY, 0.0, 9.8)).is_none());
        assert!(c.update(1.0, &Vector3::new(0.0, 0.0, 9.8)).is_none(), "back in time");
        assert_eq!(format!("{:?}", c), format!("{before:?}"));
    }

    #[test]
    fn the_fit_recovers_each_class_and_the_model_is_validated() {
        let f = |t, w, s| CarryFeatures { tilt_deg: t, wobble_deg: w, spread_mps2: s, stride_vs_step: 0.0 };
        let windows = [
            (CarryPosition::Hand, f(30.0, 4.0, 1.0)),
            (CarryPosition::Hand, f(40.0, 6.0, 2.0)),
            (CarryPosition::Pocket, f(80.0, 12.0, 5.0)),
            (CarryPosition::Pocket, f(f64::NAN, 12.0, 5.0)),
        ];
        let m = CarryModel::fit(&windows);
        let hand = m.classes[0].unwrap();
        assert_eq!(hand.mean, [35.0, 5.0, 1.5, 0.0]);
        assert_eq!(hand.sd, [5.0, 1.0, 0.5, CarryModel::MIN_SD[3]]);
        assert_eq!(m.classes[1].unwrap().sd, CarryModel::MIN_SD, "one finite window: the floors");
        assert!(m.classes[2].is_none());
        assert_eq!(m.classify(&f(33.0, 5.0, 1.2)), Some(CarryPosition::Hand));
        assert_eq!(m.classify(&f(85.0, 11.0, 4.0)), Some(CarryPosition::Pocket));
        assert_eq!(m.classify(&f(f64::NAN, 11.0, 4.0)), None);
        assert!(m.validate().is_ok());
        assert!(CarryModel { classes: [None; 5] }.validate().is_err());
        let mut bad = m;
        bad.classes[0].as_mut().unwrap().sd[1] = 0.0;
        assert!(bad.validate().is_err());
        assert!(CarryClassifier::new(CarrySettings { window_s: 0.0, ..Default::default() }).is_err());
        assert!(CarryClassifier::new(CarrySettings { model: bad, ..Default::default() }).is_err());
    }
}
