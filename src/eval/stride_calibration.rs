//! Per-user calibration of the step-length scale `K` from one walk of known length.
//!
//! Every model is linear in its scale (the fixed model's scale is its step length), so the `K`
//! that makes the step lengths add up to the known distance is `K · known / estimated`.
use crate::nav::{HandheldSettings, NavSettings, Replay};
use crate::sample::Recording;
use crate::settings::SettingsError;
use crate::stride::StrideSettings;

/// Why a scale could not be calibrated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StrideCalibrationError {
    /// The known distance is not a finite positive number.
    #[error("known distance must be a finite positive number of metres, got {0}")]
    BadDistance(f64),
    /// The model's current scale is not a finite positive number.
    #[error("the model's current scale K must be finite and positive, got {0}")]
    BadScale(f64),
    /// The walk produced no step length to scale (no steps, or all of length 0).
    #[error("the walk has no steps of non-zero length to calibrate on")]
    NoSteps,
    /// The method's settings are refused.
    #[error(transparent)]
    Settings(#[from] SettingsError),
}

/// The scale that turns `estimated_m` (walked with scale `current_k`) into `known_m`.
pub fn k_from_distances(current_k: f64, estimated_m: f64, known_m: f64) -> Result<f64, StrideCalibrationError> {
    if !(known_m.is_finite() && known_m > 0.0) {
        return Err(StrideCalibrationError::BadDistance(known_m));
    }
    if !(current_k.is_finite() && current_k > 0.0) {
        return Err(StrideCalibrationError::BadScale(current_k));
    }
    if !(estimated_m.is_finite() && estimated_m > 0.0) {
        return Err(StrideCalibrationError::NoSteps);
    }
    Ok(current_k * known_m / estimated_m)
}

/// Runs `recording` through the handheld method with `settings` and returns the stride settings whose
/// scale `K` (of `settings.stride.model`) makes the steps in `window_s` (`(t0, t1]`, whole
/// recording when `None`) add up to `known_distance_m`. The new `K` is `.k()` of the result.
pub fn calibrate_k(
    settings: &HandheldSettings,
    recording: &Recording,
    window_s: Option<(f64, f64)>,
    known_distance_m: f64,
) -> Result<StrideSettings, StrideCalibrationError> {
    // Validate before the (long) replay.
    k_from_distances(settings.stride.k(), 1.0, known_distance_m)?;
    let replay = Replay::run(recording, &NavSettings::Handheld(*settings))?;
    let (t0, t1) = window_s.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    let estimated: f64 = replay.steps.iter().filter(|e| e.t_s > t0 && e.t_s <= t1).map(|e| e.length_m).sum();
    let k = k_from_distances(settings.stride.k(), estimated, known_distance_m)?;
    Ok(settings.stride.with_k(k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stride::StrideModel;
    use crate::synthetic;

    #[test]
    fn calibrated_walk_adds_up_to_the_known_distance() {
        let walk = synthetic::default_walk();
        for model in StrideModel::ALL {
            let mut settings = HandheldSettings { stride: StrideSettings::with_model(model), ..Default::default() };
            let cal = calibrate_k(&settings, &walk.recording, None, walk.true_distance_m).unwrap();
            settings.stride = cal;
            let d = Replay::run(&walk.recording, &NavSettings::Handheld(settings)).unwrap().summary().distance_m;
            // Linear in K: exact up to rounding.
            assert!((d - walk.true_distance_m).abs() < 1e-9 * walk.true_distance_m, "{model:?}: {d}");
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(matches!(k_from_distances(1.0, 10.0, f64::NAN), Err(StrideCalibrationError::BadDistance(_))));
        assert!(matches!(k_from_distances(1.0, 10.0, -3.0), Err(StrideCalibrationError::BadDistance(_))));
        assert!(matches!(k_from_distances(0.0, 10.0, 3.0), Err(StrideCalibrationError::BadScale(_))));
        assert!(matches!(k_from_distances(1.0, 0.0, 3.0), Err(StrideCalibrationError::NoSteps)));
        assert_eq!(k_from_distances(2.0, 10.0, 5.0), Ok(1.0));
        let rec = Recording::default();
        assert!(matches!(calibrate_k(&HandheldSettings::default(), &rec, None, 5.0), Err(StrideCalibrationError::NoSteps)));
    }
}
