//! Checks the calibrations on a recording with landmarks (IPIN logs): everything before the first
//! landmark is the calibration phase (arbitrary motion, then holding still), the rest is walking.
//!
//! * Magnetometer: the ellipsoid is fitted on the calibration phase; the coefficient of variation
//!   (std/mean) of the field norm is reported before and after correction, on the calibration
//!   phase (the fitting data) and on the walking part (not used for fitting: the honest number).
//! * Gyroscope: the static detector runs on the calibration phase; the bias is estimated on the
//!   *first half* of the detected interval and the heading drift (yaw rate about the measured
//!   "up" direction, integrated) is measured on the *second half*, with and without removing it.
//!   A hand never holds perfectly still, so that drift also contains the hand's real turning; the
//!   phone's own orientation (AHRS lines, magnetometer-referenced) gives that real turning, and
//!   the difference is the gyroscope's heading error, also reported with and without the bias.
//!   That orientation is Android's fusion of the same (already bias-compensated) gyroscope, so
//!   it is not independent of it; the second reference is: the attitude from the mean
//!   accelerometer and magnetometer readings (no gyroscope) over `reference_window_s` at each end
//!   of the test span. A phone that does not move keeps the same local field, however disturbed
//!   it is indoors, so the relative rotation between the two ends is the hand's real turning.
//!   The same reference over the first half gives a *motion-compensated* bias: the mean rate
//!   minus the hand's real turning rate.
//!
//! * Accelerometer: min/max calibration on the calibration phase, judged by how far the norm of
//!   the mean reading over the static interval is from `g`.
//!
//! Evaluation code: it allocates freely (one pass over the recording per quantity).

use crate::calibration::accel::{AccelCalibration, AccelCalibrator, AccelCalibratorSettings};
use crate::calibration::gyro::{StaticDetector, StaticDetectorSettings, StaticInterval};
use crate::calibration::mag::{MagCalibrator, MagCalibratorSettings, MagFit};
use super::stats::percentile_sorted;
use super::EvalError;
use crate::sample::{Recording, Sample};
use nalgebra::Vector3;
use serde::Serialize;

/// Settings of [`evaluate_trial`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvaluateSettings {
    /// Magnetometer fit.
    pub mag: MagCalibratorSettings,
    /// Static detector.
    pub static_detector: StaticDetectorSettings,
    /// Accelerometer min/max calibration.
    pub accel: AccelCalibratorSettings,
    /// Longest gyroscope sample interval integrated for the drift, s; longer gaps are skipped.
    /// Default 0.1 s (ten times the 100 Hz interval of the IPIN logs).
    pub max_gyro_dt_s: f64,
    /// The bias is applied in the `gated` figures only when its component about "up" exceeds
    /// this many times its own uncertainty, estimated from the split-half difference (the means
    /// of the two quarters of the first half: σ ≈ |b₁ − b₂| / 2). A hand-held "still" phone turns
    /// a little, and Android already compensates most gyro bias: an estimate smaller than its
    /// own spread is hand motion, and removing it adds error. Default 2 (≈ 95 %).
    pub bias_significance: f64,
    /// Averaging window of the accelerometer + magnetometer reference attitude at each end of a
    /// span, s. Default 1 (50 samples of each at the IPIN rates: averages the magnetometer's
    /// noise while the hand's turning in that second stays small).
    pub reference_window_s: f64,
}

impl Default for EvaluateSettings {
    fn default() -> Self {
        Self {
            mag: MagCalibratorSettings::default(),
            static_detector: StaticDetectorSettings::default(),
            accel: AccelCalibratorSettings::default(),
            max_gyro_dt_s: 0.1,
            bias_significance: 2.0,
            reference_window_s: 1.0,
        }
    }
}

/// Magnetometer part of a trial's check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MagCheck {
    /// The fit, when accepted.
    pub fit: Option<MagFit>,
    /// Why the fit was rejected.
    pub error: Option<String>,
    /// CV of |m| over the calibration phase, raw.
    pub cv_calibration_before: Option<f64>,
    /// CV of |m| over the calibration phase, corrected (fit data).
    pub cv_calibration_after: Option<f64>,
    /// CV of |m| over the walking part, raw.
    pub cv_walk_before: Option<f64>,
    /// CV of |m| over the walking part, corrected (held-out data).
    pub cv_walk_after: Option<f64>,
}

/// Gyroscope part of a trial's check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GyroCheck {
    /// The detected static interval (in the calibration phase).
    pub interval: Option<StaticInterval>,
    /// Why none was found.
    pub error: Option<String>,
    /// Bias estimated on the first half of the interval, rad/s.
    pub bias_first_half_rps: Option<Vector3<f64>>,
    /// Heading change integrated over the second half without bias removal, degrees (signed, CCW).
    pub drift_raw_deg: Option<f64>,
    /// The same with the first-half bias removed, degrees.
    pub drift_corrected_deg: Option<f64>,
    /// Duration of the second half, s.
    pub test_duration_s: Option<f64>,
    /// Heading change over the second half according to the phone's own orientation (AHRS
    /// lines, magnetometer-referenced), degrees: the hand's real motion, which the integrated
    /// rate also contains. `None` without orientation samples.
    pub ahrs_yaw_change_deg: Option<f64>,
    /// `drift_raw_deg − ahrs_yaw_change_deg` over the same span: gyroscope heading error.
    pub error_vs_ahrs_raw_deg: Option<f64>,
    /// `drift_corrected_deg − ahrs_yaw_change_deg` over the same span.
    pub error_vs_ahrs_corrected_deg: Option<f64>,
    /// Whether the bias passed the significance gate (`EvaluateSettings::bias_significance`).
    pub bias_significant: Option<bool>,
    /// Drift over the second half with the bias removed only when significant, degrees.
    pub drift_gated_deg: Option<f64>,
    /// `drift_gated_deg − ahrs_yaw_change_deg`.
    pub error_vs_ahrs_gated_deg: Option<f64>,
    /// Turning about "up" over the test span (the second half, less half a reference window at
    /// each end) from the accelerometer + magnetometer attitudes at its two ends, degrees: a
    /// reference that uses no gyroscope. `None` without magnetometer samples.
    pub mag_yaw_change_deg: Option<f64>,
    /// Gyroscope heading over the same span, raw, minus `mag_yaw_change_deg`, degrees.
    pub error_vs_mag_raw_deg: Option<f64>,
    /// The same with the first-half bias removed.
    pub error_vs_mag_corrected_deg: Option<f64>,
    /// The same with the bias removed only when significant.
    pub error_vs_mag_gated_deg: Option<f64>,
    /// Motion-compensated bias on the first half: mean rate minus the accelerometer +
    /// magnetometer reference's rotation rate over it, rad/s.
    pub bias_motion_compensated_rps: Option<Vector3<f64>>,
    /// The same as `error_vs_mag_raw_deg` with the motion-compensated bias removed.
    pub error_vs_mag_compensated_deg: Option<f64>,
}

/// Accelerometer part of a trial's check: min/max calibration on the calibration phase, judged
/// by the norm of the mean reading over the static interval, which should be `g`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccelCheck {
    /// The calibration, when the rotation turned every axis up and down.
    pub calibration: Option<AccelCalibration>,
    /// Why not.
    pub error: Option<String>,
    /// `| |mean a| − g |` over the static interval, raw, m/s².
    pub static_gravity_error_before_mps2: Option<f64>,
    /// The same after correction, m/s².
    pub static_gravity_error_after_mps2: Option<f64>,
}

/// One trial's check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialCheck {
    /// Time of the first landmark (end of the calibration phase), s.
    pub calibration_end_s: f64,
    /// Magnetometer.
    pub mag: MagCheck,
    /// Gyroscope.
    pub gyro: GyroCheck,
    /// Accelerometer.
    pub accel: AccelCheck,
}

/// Coefficient of variation (population std / mean) of `values`; `None` for fewer than 2 or a
/// non-positive mean.
pub fn coefficient_of_variation(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    // Welford: one pass, no storage.
    let (mut n, mut mean, mut m2) = (0u64, 0.0, 0.0);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        n += 1;
        let d = v - mean;
        mean += d / n as f64;
        m2 += d * (v - mean);
    }
    (n >= 2 && mean > 0.0).then(|| (m2 / n as f64).sqrt() / mean)
}

/// Runs the checks on `rec`. Errors when the recording has no landmark (no calibration phase).
pub fn evaluate_trial(rec: &Recording, settings: &EvaluateSettings) -> Result<TrialCheck, EvalError> {
    let t1 = rec.landmarks().first().map(|l| l.t_s).ok_or(EvalError::NoCalibrationPhase)?;
    let calib = || rec.samples.iter().filter(move |s| s.t_s() < t1);
    let mags = |before: bool| {
        rec.samples.iter().filter_map(move |s| match s {
            Sample::Mag(m) if (m.t_s < t1) == before => Some(m.mag_ut),
            _ => None,
        })
    };

    // Magnetometer.
    let mut mc = MagCalibrator::new(settings.mag);
    for m in mags(true) {
        mc.update(&m);
    }
    let fit = mc.result();
    let cv = |before: bool, f: Option<&MagFit>| {
        coefficient_of_variation(mags(before).map(|m| match f {
            Some(f) => f.calibration.apply(&m).norm(),
            None => m.norm(),
        }))
    };
    let mag = MagCheck {
        cv_calibration_before: cv(true, None),
        cv_walk_before: cv(false, None),
        cv_calibration_after: fit.as_ref().ok().and_then(|f| cv(true, Some(f))),
        cv_walk_after: fit.as_ref().ok().and_then(|f| cv(false, Some(f))),
        error: fit.as_ref().err().map(|e| e.to_string()),
        fit: fit.ok(),
    };

    // Gyroscope.
    let mut det = StaticDetector::new(settings.static_detector);
    for s in calib() {
        det.update(s);
    }
    let gyro = match det.result() {
        Err(e) => GyroCheck {
            interval: None,
            error: Some(e.to_string()),
            bias_first_half_rps: None,
            drift_raw_deg: None,
            drift_corrected_deg: None,
            test_duration_s: None,
            ahrs_yaw_change_deg: None,
            error_vs_ahrs_raw_deg: None,
            error_vs_ahrs_corrected_deg: None,
            bias_significant: None,
            drift_gated_deg: None,
            error_vs_ahrs_gated_deg: None,
            mag_yaw_change_deg: None,
            error_vs_mag_raw_deg: None,
            error_vs_mag_corrected_deg: None,
            error_vs_mag_gated_deg: None,
            bias_motion_compensated_rps: None,
            error_vs_mag_compensated_deg: None,
        },
        Ok(iv) => {
            let mid = 0.5 * (iv.start_s + iv.end_s);
            let gyros = |a: f64, b: f64| {
                rec.samples.iter().filter_map(move |s| match s {
                    Sample::Gyro(g) if g.t_s >= a && g.t_s < b => Some((g.t_s, g.gyro_rps)),
                    _ => None,
                })
            };
            let (n1, sum1) = gyros(iv.start_s, mid).fold((0u64, Vector3::zeros()), |(n, s), (_, g)| (n + 1, s + g));
            let bias = (n1 > 0).then(|| sum1 / n1 as f64);
            // "Up" as seen by the device during the second half.
            let up = iv.mean_accel_mps2.try_normalize(1e-9);
            // Split-half uncertainty of the bias about "up".
            let quarter = 0.5 * (iv.start_s + mid);
            let mean_of = |a: f64, b: f64| {
                let (n, sum) = gyros(a, b).fold((0u64, Vector3::zeros()), |(n, s), (_, g)| (n + 1, s + g));
                (n > 0).then(|| sum / n as f64)
            };
            let significant = match (bias, mean_of(iv.start_s, quarter), mean_of(quarter, mid), up) {
                (Some(b), Some(b1), Some(b2), Some(u)) => {
                    Some(b.dot(&u).abs() > settings.bias_significance * 0.5 * (b1 - b2).dot(&u).abs())
                }
                _ => None,
            };
            let gated = match significant {
                Some(true) => bias,
                Some(false) => Some(Vector3::zeros()),
                None => None,
            };
            let integrate_over = |b: Vector3<f64>, from: f64, to: f64| -> Option<f64> {
                let up = up?;
                let mut prev: Option<f64> = None;
                let mut yaw = 0.0;
                for (t, g) in gyros(from, to) {
                    if let Some(p) = prev {
                        let dt = t - p;
                        if dt > 0.0 && dt <= settings.max_gyro_dt_s {
                            yaw += (g - b).dot(&up) * dt;
                        }
                    }
                    prev = Some(t);
                }
                Some(yaw.to_degrees())
            };
            let integrate = |b: Vector3<f64>| integrate_over(b, mid, iv.end_s);
            // Reference: the phone's orientation at the first and last AHRS sample of the second
            // half; the relative rotation in the device frame, about "up".
            let mut ahrs = rec.samples.iter().filter_map(|s| match s {
                Sample::Orientation(o) if o.t_s >= mid && o.t_s < iv.end_s => Some(*o),
                _ => None,
            });
            let first = ahrs.next();
            let last = ahrs.next_back().or(first);
            let reference = match (first, last, up) {
                (Some(a), Some(b), Some(u)) => {
                    let rel = a.device_to_enu.inverse() * b.device_to_enu;
                    Some((a.t_s, b.t_s, rel.scaled_axis().dot(&u).to_degrees()))
                }
                _ => None,
            };
            let vs = |b: Option<Vector3<f64>>| {
                let (ta, tb, yaw) = reference?;
                Some(integrate_over(b?, ta, tb)? - yaw)
            };
            // Reference without the gyroscope: attitudes from the mean accelerometer and
            // magnetometer readings over a window at each end of a span; the relative rotation
            // (device frame) and the span between the window centres.
            let w = settings.reference_window_s;
            let mean_vec = |a: f64, b: f64, mag: bool| -> Option<Vector3<f64>> {
                let (n, sum) = rec
                    .samples
                    .iter()
                    .filter_map(|s| match s {
                        Sample::Accel(x) if !mag && x.t_s >= a && x.t_s < b => Some(x.accel_mps2),
                        Sample::Mag(x) if mag && x.t_s >= a && x.t_s < b => Some(x.mag_ut),
                        _ => None,
                    })
                    .fold((0u64, Vector3::zeros()), |(n, s), v| (n + 1, s + v));
                (n > 0).then(|| sum / n as f64)
            };
            let am_attitude = |a: f64, b: f64| {
                let acc = mean_vec(a, b, false)?;
                let mag = mean_vec(a, b, true)?;
                crate::attitude::madgwick::attitude_from_sensors(&acc, Some(&mag))
            };
            let mag_reference = |from: f64, to: f64| -> Option<(f64, f64, Vector3<f64>)> {
                if w.is_nan() || w <= 0.0 || to - from <= 2.0 * w {
                    return None;
                }
                let qa = am_attitude(from, from + w)?;
                let qb = am_attitude(to - w, to)?;
                Some((from + 0.5 * w, to - 0.5 * w, (qa.inverse() * qb).scaled_axis()))
            };
            let test_ref = mag_reference(mid, iv.end_s);
            let vs_mag = |b: Option<Vector3<f64>>| {
                let (ta, tb, rot) = test_ref?;
                Some(integrate_over(b?, ta, tb)? - rot.dot(&up?).to_degrees())
            };
            let compensated = mag_reference(iv.start_s, mid).and_then(|(ta, tb, rot)| Some(mean_of(ta, tb)? - rot / (tb - ta)));
            GyroCheck {
                mag_yaw_change_deg: test_ref.and_then(|(_, _, rot)| Some(rot.dot(&up?).to_degrees())),
                error_vs_mag_raw_deg: vs_mag(Some(Vector3::zeros())),
                error_vs_mag_corrected_deg: vs_mag(bias),
                error_vs_mag_gated_deg: vs_mag(gated),
                error_vs_mag_compensated_deg: vs_mag(compensated),
                bias_motion_compensated_rps: compensated,
                ahrs_yaw_change_deg: reference.map(|r| r.2),
                error_vs_ahrs_raw_deg: vs(Some(Vector3::zeros())),
                error_vs_ahrs_corrected_deg: vs(bias),
                bias_significant: significant,
                drift_gated_deg: gated.and_then(integrate),
                error_vs_ahrs_gated_deg: vs(gated),
                interval: Some(iv),
                error: None,
                bias_first_half_rps: bias,
                drift_raw_deg: integrate(Vector3::zeros()),
                drift_corrected_deg: bias.and_then(integrate),
                test_duration_s: Some(iv.end_s - mid),
            }
        }
    };
    // Accelerometer.
    let mut ac = AccelCalibrator::new(settings.accel);
    for s in calib() {
        if let Sample::Accel(a) = s {
            ac.update(&a.accel_mps2);
        }
    }
    let acal = ac.result();
    let g = settings.accel.gravity_mps2;
    let static_err = |f: Option<&AccelCalibration>| -> Option<f64> {
        let iv = gyro.interval?;
        let (n, sum) = calib()
            .filter_map(|s| match s {
                Sample::Accel(a) if a.t_s >= iv.start_s && a.t_s < iv.end_s => {
                    Some(f.map_or(a.accel_mps2, |c| c.apply(&a.accel_mps2)))
                }
                _ => None,
            })
            .fold((0u64, Vector3::zeros()), |(n, s), a| (n + 1, s + a));
        (n > 0).then(|| ((sum / n as f64).norm() - g).abs())
    };
    let accel = AccelCheck {
        static_gravity_error_before_mps2: static_err(None),
        static_gravity_error_after_mps2: acal.as_ref().ok().and_then(|c| static_err(Some(c))),
        error: acal.as_ref().err().map(|e| e.to_string()),
        calibration: acal.ok(),
    };
    Ok(TrialCheck { calibration_end_s: t1, mag, gyro, accel })
}

/// Median and "improved" count of a before/after pair over trials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairSummary {
    /// Trials with both values.
    pub n: usize,
    /// Median of the values before.
    pub median_before: f64,
    /// Median of the values after.
    pub median_after: f64,
    /// Trials where after < before.
    pub improved: usize,
}

impl PairSummary {
    /// Summary of `(before, after)` pairs; pairs with a missing or non-finite value are skipped.
    pub fn from_pairs(pairs: impl IntoIterator<Item = (Option<f64>, Option<f64>)>) -> Self {
        let (mut b, mut a): (Vec<f64>, Vec<f64>) = pairs
            .into_iter()
            .filter_map(|(x, y)| match (x, y) {
                (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Some((x, y)),
                _ => None,
            })
            .unzip();
        let improved = b.iter().zip(&a).filter(|(x, y)| y < x).count();
        b.sort_by(f64::total_cmp);
        a.sort_by(f64::total_cmp);
        Self { n: b.len(), median_before: percentile_sorted(&b, 50.0), median_after: percentile_sorted(&a, 50.0), improved }
    }
}

/// Summary over trials (the `summary` of `inav calibrate --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckSummary {
    /// Trials checked without error.
    pub trials: usize,
    /// Trials whose magnetometer fit was accepted.
    pub mag_fitted: usize,
    /// CV of |m| on the calibration phase (fitting data), before/after.
    pub mag_cv_calibration: PairSummary,
    /// CV of |m| on the walking part (held out), before/after.
    pub mag_cv_walk: PairSummary,
    /// Trials with a static interval.
    pub static_found: usize,
    /// |heading drift| over the second half of the static interval, degrees, raw/corrected.
    pub gyro_abs_drift_deg: PairSummary,
    /// |integrated heading − AHRS heading change| over the second half, degrees, raw/corrected.
    pub gyro_abs_error_vs_ahrs_deg: PairSummary,
    /// Trials whose bias passed the significance gate.
    pub gyro_bias_significant: usize,
    /// |heading drift|, raw / bias removed only when significant, degrees.
    pub gyro_abs_drift_gated_deg: PairSummary,
    /// |integrated heading − AHRS heading change|, raw / gated, degrees.
    pub gyro_abs_error_vs_ahrs_gated_deg: PairSummary,
    /// |integrated heading − accelerometer + magnetometer heading change| over the test span,
    /// degrees, raw / first-half bias removed.
    pub gyro_abs_error_vs_mag_deg: PairSummary,
    /// The same, raw / bias removed only when significant.
    pub gyro_abs_error_vs_mag_gated_deg: PairSummary,
    /// The same, raw / motion-compensated bias removed.
    pub gyro_abs_error_vs_mag_compensated_deg: PairSummary,
    /// Trials whose accelerometer calibration was accepted.
    pub accel_calibrated: usize,
    /// `| |mean a| − g |` over the static interval, m/s², raw/corrected.
    pub accel_static_gravity_error_mps2: PairSummary,
}

/// Summarises checks.
pub fn summarise<'a>(checks: impl IntoIterator<Item = &'a TrialCheck> + Clone) -> CheckSummary {
    let c = || checks.clone().into_iter();
    CheckSummary {
        trials: c().count(),
        mag_fitted: c().filter(|t| t.mag.fit.is_some()).count(),
        mag_cv_calibration: PairSummary::from_pairs(c().map(|t| (t.mag.cv_calibration_before, t.mag.cv_calibration_after))),
        mag_cv_walk: PairSummary::from_pairs(c().map(|t| (t.mag.cv_walk_before, t.mag.cv_walk_after))),
        static_found: c().filter(|t| t.gyro.interval.is_some()).count(),
        gyro_abs_drift_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.drift_raw_deg.map(f64::abs), t.gyro.drift_corrected_deg.map(f64::abs))),
        ),
        accel_calibrated: c().filter(|t| t.accel.calibration.is_some()).count(),
        accel_static_gravity_error_mps2: PairSummary::from_pairs(
            c().map(|t| (t.accel.static_gravity_error_before_mps2, t.accel.static_gravity_error_after_mps2)),
        ),
        gyro_abs_error_vs_ahrs_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.error_vs_ahrs_raw_deg.map(f64::abs), t.gyro.error_vs_ahrs_corrected_deg.map(f64::abs))),
        ),
        gyro_bias_significant: c().filter(|t| t.gyro.bias_significant == Some(true)).count(),
        gyro_abs_drift_gated_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.drift_raw_deg.map(f64::abs), t.gyro.drift_gated_deg.map(f64::abs))),
        ),
        gyro_abs_error_vs_ahrs_gated_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.error_vs_ahrs_raw_deg.map(f64::abs), t.gyro.error_vs_ahrs_gated_deg.map(f64::abs))),
        ),
        gyro_abs_error_vs_mag_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.error_vs_mag_raw_deg.map(f64::abs), t.gyro.error_vs_mag_corrected_deg.map(f64::abs))),
        ),
        gyro_abs_error_vs_mag_gated_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.error_vs_mag_raw_deg.map(f64::abs), t.gyro.error_vs_mag_gated_deg.map(f64::abs))),
        ),
        gyro_abs_error_vs_mag_compensated_deg: PairSummary::from_pairs(
            c().map(|t| (t.gyro.error_vs_mag_raw_deg.map(f64::abs), t.gyro.error_vs_mag_compensated_deg.map(f64::abs))),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cv_and_pairs() {
        assert!((coefficient_of_variation([1.0, 3.0]).unwrap() - 0.5).abs() < 1e-12);
        assert!(coefficient_of_variation([1.0]).is_none());
        let p = PairSummary::from_pairs([(Some(2.0), Some(1.0)), (Some(1.0), Some(3.0)), (None, Some(1.0))]);
        assert_eq!((p.n, p.improved), (2, 1));
        assert_eq!(p.median_before, 1.5);
    }

    #[test]
    fn no_landmark_is_an_error() {
        assert!(evaluate_trial(&Recording::default(), &EvaluateSettings::default()).is_err());
    }
}
