//! Calibration on the real IPIN 2023 trials (`../shared/data/ipin2023`, never copied here): each
//! trial's calibration phase (before the first landmark) is used for fitting, the walking part for
//! the held-out magnetometer check. Same computation as `inav calibrate`.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::eval::calibration::{evaluate_trial, summarise, EvaluateSettings};
use inertial_nav::io::{read_log, ReaderSettings};

#[test]
fn calibration_on_every_ipin_trial() {
    let Some(d) = shared::shared_data() else { return };
    let files = shared::ipin_trials(&d);
    assert_eq!(files.len(), 40);
    let settings = EvaluateSettings::default();
    let checks: Vec<_> = files
        .iter()
        .map(|f| {
            let rec = read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap();
            evaluate_trial(&rec, &settings).unwrap_or_else(|e| panic!("{}: {e}", f.display()))
        })
        .collect();
    let s = summarise(checks.iter());
    eprintln!("{}", serde_json::to_string_pretty(&s).unwrap());

    // Static detector: the protocol has every trial held still for 20-40 s before the first
    // landmark, so an interval of at least min_duration_s must be found in all 40, inside the phase.
    assert_eq!(s.static_found, 40);
    for c in &checks {
        let iv = c.gyro.interval.unwrap();
        assert!(iv.duration_s() >= settings.static_detector.min_duration_s && iv.end_s <= c.calibration_end_s + settings.static_detector.window_s);
    }

    // Magnetometer fit. Every trial starts with 20-40 s of arbitrary turning, so coverage is rarely
    // the problem; fits are rejected mainly because the field was not constant during the turning
    // (the phone's own recalibration, steel nearby). At least half the trials must give a fit.
    assert!(s.mag_fitted >= 20, "{}", s.mag_fitted);
    // On its own fitting data a least-squares sphere fit lowers the spread of |m| unless the
    // algebraic and geometric residuals disagree badly: at least 90 % of the accepted fits.
    let c = &s.mag_cv_calibration;
    assert!(c.improved * 10 >= c.n * 9, "{c:?}");
    assert!(c.median_after < c.median_before, "{c:?}");
    // Held out (walking after landmark 1): the logged field is already calibrated by Android (the
    // fitted hard-iron offsets are ~1 µT), and the walking CV (~0.1) is indoor anomalies, which
    // no sensor calibration removes. So no improvement is expected, but an accepted fit must not
    // make it materially worse: median CV within 10 % of the raw one. (A fit of corrupted
    // calibration data, e.g. without the residual check, breaks this: 0.105 → 0.118.)
    let w = &s.mag_cv_walk;
    assert!(w.median_after <= 1.1 * w.median_before, "{w:?}");

    // Accelerometer min/max: the extremes count only while quasi-static, and each axis must have
    // been within 18° of vertical (5 % scale error bound). The IPIN calibration motion is
    // continuous waving, so this is expected to be rejected on most trials (measured: on all 40);
    // without the quasi-static gate 32 trials were "calibrated" from hand-motion extremes and the
    // static-interval gravity error grew from a median 0.06 to 2.4 m/s². Any accepted
    // calibration must keep that error within its 5 % scale bound.
    for c in &checks {
        if let Some(after) = c.accel.static_gravity_error_after_mps2 {
            assert!(after <= 0.05 * settings.accel.gravity_mps2, "{c:?}");
        }
    }

    // Gyroscope bias: NOT asserted to reduce drift over all trials, because on these logs it does
    // not. Measured (bias from the first half of the static interval, drift over the second
    // half): median |drift| 2.6° raw vs 3.3° corrected, improved on 17 of 40; against the
    // gyroscope-free accelerometer + magnetometer reference, median |error| 1.1° raw vs 3.1°
    // corrected (9 of 40), 1.3° with the motion-compensated bias (18 of 40). The logged rates are
    // already bias-compensated by Android, and a hand-held "still" phone turns by a few degrees,
    // which the mean over 3-15 s turns into a bias error of ±0.5°/s.
    assert_eq!(s.gyro_abs_drift_deg.n, 40);
    assert!(s.gyro_abs_drift_deg.median_before.is_finite() && s.gyro_abs_drift_deg.median_after.is_finite());
    // The gyroscope-free reference sees the same turning as the phone's own orientation (which
    // fuses the gyroscope): median difference measured 1.0° (their spans differ by up to half
    // a reference window at each end, in which the hand turns).
    assert_eq!(s.gyro_abs_error_vs_mag_deg.n, 40);
    let mut d: Vec<f64> = checks
        .iter()
        .map(|c| (c.gyro.mag_yaw_change_deg.unwrap() - c.gyro.ahrs_yaw_change_deg.unwrap()).abs())
        .collect();
    d.sort_by(f64::total_cmp);
    assert!(d[d.len() / 2] < 2.0, "{d:?}");
    // Where the logged gyroscope does have a bias (TrainingTrial26 rep. 03 and 04, the two trials
    // whose first-half and second-half rates about "up" both exceed 1°/s against the reference),
    // removing it must cut the heading error against the gyroscope-free reference at least
    // four-fold (measured 9.9° → 0.6°, 16.1° → 0.8°).
    for (f, c) in files.iter().zip(&checks) {
        let name = f.file_name().unwrap().to_string_lossy();
        if name.contains("Trial26_repetition03") || name.contains("Trial26_repetition04") {
            let (raw, cor) = (c.gyro.error_vs_mag_raw_deg.unwrap(), c.gyro.error_vs_mag_corrected_deg.unwrap());
            assert!(raw.abs() > 5.0 && cor.abs() * 4.0 < raw.abs(), "{name}: {raw} → {cor}");
        }
    }
}

/// `inav calibrate --json` on one trial gives the per-trial check and the summary; a file that is
/// missing is reported in its trial, not a crash.
#[test]
fn calibrate_cli_json() {
    let Some(d) = shared::shared_data() else { return };
    let f = d.join("ipin2023/IPIN2023_T3_TrainingTrial26_repetition04.txt.gz");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_inav"))
        .args(["calibrate", f.to_str().unwrap(), "/nonexistent.txt", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["summary"]["trials"], 1);
    assert!(v["trials"][1]["error"].is_string());
    let g = &v["trials"][0]["check"]["gyro"];
    // This trial's gyroscope has a real bias (~2°/s: 19° of drift over the 9.5 s second half while
    // the phone's own orientation turned by 0°), which the first-half estimate removes.
    let (raw, corrected) = (g["drift_raw_deg"].as_f64().unwrap(), g["drift_corrected_deg"].as_f64().unwrap());
    assert!(raw.abs() > 10.0 && corrected.abs() < 0.25 * raw.abs(), "{raw} {corrected}");
    assert!(v["trials"][0]["check"]["mag"]["cv_walk_after"].as_f64().unwrap().is_finite());
}
