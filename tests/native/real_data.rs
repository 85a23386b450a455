//! Integration tests on the real recordings in `../shared/data` (never copied into the repository).
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{build_report, default_methods, evaluate_recording, Method};
use inertial_nav::eval::EvalError;
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::nav::{NavSettings, Replay};
use inertial_nav::sample::{LogKind, Sample};

#[test]
fn ipin_trial_parses_runs_and_scores_plausibly() {
    let Some(d) = shared::shared_data() else { return };
    let bytes = std::fs::read(d.join("ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz")).unwrap();
    let rec = read_log(&bytes, &ReaderSettings::default()).unwrap();
    assert_eq!(rec.kind, LogKind::GetSensorData);
    let count = |f: fn(&Sample) -> bool| rec.samples.iter().filter(|s| f(s)).count();
    // Counts of this file's records (grep -c '^ACCE' etc.).
    assert_eq!(count(|s| matches!(s, Sample::Accel(_))), 11521);
    assert_eq!(count(|s| matches!(s, Sample::Gyro(_))), 23048);
    assert_eq!(count(|s| matches!(s, Sample::Mag(_))), 11522);
    assert_eq!(rec.landmarks().len(), 14);
    assert!(rec.skipped_lines > 0, "WIFI/BLE4/... lines are skipped");
    // Sensor streams are near 50/100 Hz on the common clock.
    let (t0, t1) = rec.time_span_s().unwrap();
    assert!((t1 - t0 - 232.0).abs() < 2.0, "{t0} {t1}");

    let replay = Replay::run(&rec, &NavSettings::default()).unwrap();
    let s = replay.summary();
    assert!(s.final_x_m.is_finite() && s.final_y_m.is_finite());
    // About 165 s of walking after the first landmark at ~1.7 steps/s, plus calibration motion.
    assert!((150..=400).contains(&s.steps), "steps {}", s.steps);
    assert_eq!(s.rejected, 0);

    let res = evaluate_recording(&rec, &default_methods()).unwrap();
    let errs: Vec<f64> = res[0].landmarks.errors.iter().map(|e| e.error_m).collect();
    assert_eq!(errs.len(), 12);
    // The route is ~20 m across: a working pipeline stays within tens of metres.
    assert!(errs.iter().all(|e| e.is_finite() && *e < 30.0), "{errs:?}");
}

#[test]
fn xio_walk_parses_and_runs() {
    let Some(d) = shared::shared_data() else { return };
    let bytes = std::fs::read(d.join("xio-gait/short_walk.csv")).unwrap();
    let rec = read_log(&bytes, &ReaderSettings::default()).unwrap();
    assert_eq!(rec.kind, LogKind::XioCsv);
    assert_eq!(rec.samples.len(), 2 * 16539);
    let (t0, t1) = rec.time_span_s().unwrap();
    assert!(t0 == 0.0 && (t1 - 41.6).abs() < 0.5, "{t1}");
    let s = Replay::run(&rec, &NavSettings::default()).unwrap().summary();
    assert!(s.final_x_m.is_finite() && s.final_y_m.is_finite());
    // Duplicate time stamps in the file are rejected with a reason, not integrated.
    assert!(s.rejected < 500, "{}", s.rejected);
}

/// The default methods' evaluation report of `files` under `protocol`.
/// The IPIN site's declination (+4.0°, docs: the data's README), for `start-position`.
const START_POSITION: Protocol = Protocol::StartPosition { declination_rad: 4.0 * std::f64::consts::PI / 180.0 };

fn report_of(files: &[std::path::PathBuf], protocol: Protocol) -> inertial_nav::eval::report::EvalReport {
    report_with(files, protocol, &default_methods(), false)
}

/// `methods` scored on `files` under `protocol`, on all the logs' sensors or (`browser`) on what
/// a web page would have got.
fn report_with(files: &[std::path::PathBuf], protocol: Protocol, methods: &[Method], browser: bool) -> inertial_nav::eval::report::EvalReport {
    report_scored(files, protocol, methods, browser, inertial_nav::eval::report::Scoring::Path)
}

/// As [`report_with`], scored on the positions `scoring` names.
fn report_scored(files: &[std::path::PathBuf], protocol: Protocol, methods: &[Method], browser: bool, scoring: inertial_nav::eval::report::Scoring) -> inertial_nav::eval::report::EvalReport {
    let trials = files
        .iter()
        .map(|f| {
            let rec = inertial_nav::io::read_log_file(f, &ReaderSettings::default()).map_err(EvalError::from);
            let rec = rec.map(|r| if browser { inertial_nav::live::browser_view(&r, &inertial_nav::live::BrowserView::default()) } else { r });
            (f.display().to_string(), rec.and_then(|r| inertial_nav::eval::report::evaluate_recording_scored(&r, methods, protocol, scoring)))
        })
        .collect();
    build_report(protocol.name(), trials, Vec::new(), Vec::new())
}

/// The held-out routes of the split (docs/accuracy.md): 20 walks.
fn held_out_files(d: &std::path::Path) -> Vec<std::path::PathBuf> {
    let files = shared::ipin_routes(d, &["Trial03", "Trial04", "Trial24", "Trial25", "Trial26"]);
    assert_eq!(files.len(), 20);
    files
}

#[test]
fn eval_runs_over_every_ipin_trial() {
    let Some(d) = shared::shared_data() else { return };
    let files = shared::ipin_trials(&d);
    assert_eq!(files.len(), 40);
    let report = report_of(&files, Protocol::StartPose);
    assert!(report.trials.iter().all(|t| t.error.is_none()));
    // Agreement with the phones' own attitude (Android rotation vector, AHRS records), one
    // constant offset per trial removed, from landmark 1 on. Bound: both fuse the same
    // magnetometer, so a working MARG filter should agree to ~10°; a frame or sign error gives
    // RMS near 100° (uniformly wrong), and no magnetometer (IMU, gyro drift) measures ~28° here.
    // 15° separates a working MARG from both failure modes.
    let marg = report.methods["pdr-marg"].phone_heading_rms_deg.unwrap();
    let imu = report.methods["pdr-imu"].phone_heading_rms_deg.unwrap();
    println!("phone heading RMS: MARG {marg:.1}°, IMU {imu:.1}°");
    assert!(marg < 15.0, "MARG vs phone heading RMS {marg:.1}°");
    assert!(imu > marg, "the magnetometer must tie the heading to the phone's north: IMU {imu:.1}° vs MARG {marg:.1}°");
    // Every method scored every landmark (the percentiles' order held by definition, and a
    // 90° bound on p90 against a measured 32-41° constrained nothing: both checks are gone).
    let pdr = &report.methods["pdr"];
    assert!(pdr.landmarks.n > 400 && pdr.landmarks.p50_m.is_finite());
}

/// On the routes nothing was tuned on (`training/split.json`'s held-out routes 03, 04, 24, 25,
/// 26), the default `pdr` (this library's attitude filter and step detector) against the same
/// pipeline with the phone's own attitude (`pdr-phone-ahrs`: Android's rotation vector, the
/// same 0.7 m step): an independent reference that every phone ships, so the bound comes from
/// outside this library. docs/accuracy.md: p50 4.32 m against 4.45 m, p75 6.10 against 6.88 m.
#[test]
fn held_out_routes_beat_the_phones_own_attitude() {
    let Some(d) = shared::shared_data() else { return };
    let report = report_of(&held_out_files(&d), START_POSITION);
    let (pdr, phone) = (&report.methods["pdr"].landmarks, &report.methods["pdr-phone-ahrs"].landmarks);
    println!("held-out routes, start-position: pdr p50 {:.2} p75 {:.2} m; phone attitude p50 {:.2} p75 {:.2} m", pdr.p50_m, pdr.p75_m, phone.p50_m, phone.p75_m);
    assert!(pdr.p50_m <= phone.p50_m && pdr.p75_m <= phone.p75_m, "pdr {pdr:?} vs the phone's attitude {phone:?}");
}

/// The fused filter on the held-out routes (settings tuned on the other five, docs/fused.md):
/// under start-pose its p75 is at most 0.8 of `pdr`'s (measured 5.59 against 8.01 m: 0.70), and
/// under start-position its walking heading p75 is below `pdr`'s (14.9° against 18.5°) with a
/// p75 within 10 % of `pdr`'s (6.37 against 6.10 m); on what a browser gives it beats `pdr`
/// under both protocols (6.46 / 5.81 against 8.66 / 6.43 m). A filter whose drift elimination
/// pins the absolute heading (commit 8c9a284's: start-position 7.68 m, heading 28.0°) fails the
/// second bound; one without the magnetometer (12.81 / 27.26 m) every bound.
#[test]
fn the_fused_filter_on_the_held_out_routes() {
    use inertial_nav::nav::FusedSettings;
    let Some(d) = shared::shared_data() else { return };
    let files = held_out_files(&d);
    let methods: Vec<Method> = default_methods().into_iter().filter(|m| m.name == "pdr" || m.name == "fused").collect();
    assert!(matches!(methods[1].settings, NavSettings::Fused(s) if s == FusedSettings::default()));
    let p75 = |r: &inertial_nav::eval::report::EvalReport, m: &str| (r.methods[m].landmarks.p75_m, r.methods[m].heading_error_deg.unwrap().p75);
    let pose = report_with(&files, Protocol::StartPose, &methods, false);
    let position = report_with(&files, START_POSITION, &methods, false);
    let (bpose, bposition) = (report_with(&files, Protocol::StartPose, &methods, true), report_with(&files, START_POSITION, &methods, true));
    let [(f1, _), (p1, _)] = [p75(&pose, "fused"), p75(&pose, "pdr")];
    let [(f2, fh2), (p2, ph2)] = [p75(&position, "fused"), p75(&position, "pdr")];
    let [(f3, _), (p3, _), (f4, _), (p4, _)] = [p75(&bpose, "fused"), p75(&bpose, "pdr"), p75(&bposition, "fused"), p75(&bposition, "pdr")];
    println!("held-out p75: start-pose fused {f1:.2} pdr {p1:.2} m; start-position fused {f2:.2} ({fh2:.1}°) pdr {p2:.2} ({ph2:.1}°); browser {f3:.2} / {f4:.2} against {p3:.2} / {p4:.2} m");
    assert!(f1 <= 0.8 * p1, "start-pose: fused {f1:.2} against pdr {p1:.2} m");
    assert!(fh2 < ph2 && f2 <= 1.1 * p2, "start-position: fused {f2:.2} m ({fh2:.1}°) against pdr {p2:.2} m ({ph2:.1}°)");
    assert!(f3 < p3 && f4 < p4, "browser: fused {f3:.2} / {f4:.2} against pdr {p3:.2} / {p4:.2} m");
}

/// `fused` and `pdr` on `files`, p75 m, per protocol (start-pose, start-position): `fused` on its
/// path, `fused` scored as `scoring` says, `pdr` on its path, `pdr` scored so.
fn path_and_scored(files: &[std::path::PathBuf], scoring: inertial_nav::eval::report::Scoring) -> [(f64, f64, f64, f64); 2] {
    let methods: Vec<Method> = default_methods().into_iter().filter(|m| m.name == "pdr" || m.name == "fused").collect();
    let p75 = |r: &inertial_nav::eval::report::EvalReport, m: &str| r.methods[m].landmarks.p75_m;
    [Protocol::StartPose, START_POSITION].map(|proto| {
        let (path, scored) = (report_with(files, proto, &methods, false), report_scored(files, proto, &methods, false, scoring));
        (p75(&path, "fused"), p75(&scored, "fused"), p75(&path, "pdr"), p75(&scored, "pdr"))
    })
}

/// The fused filter's smoothed walk on the held-out routes (docs/fused.md, commit 2bfe709): the
/// smoother hands each correction of the heading back to the steps before it, so the walk it
/// redraws must be closer to the truth than the filter's own path under both protocols
/// (measured p75 4.49 against 5.59 m start-pose, 4.68 against 6.37 m start-position) and its
/// start-pose p75 at most 0.65 of `pdr`'s (measured 0.56). A smoother whose backward pass
/// drops the heading's corrections gives the filter's path (fails the first bound); one that
/// carries the position's non-Kalman jumps back into the heading, or loses the frame change
/// of the first heading, scatters the early walk (fails both).
#[test]
fn the_smoothed_walk_on_the_held_out_routes() {
    let Some(d) = shared::shared_data() else { return };
    let [(f1, s1, p1, sp1), (f2, s2, _, _)] = path_and_scored(&held_out_files(&d), inertial_nav::eval::report::Scoring::Smoothed);
    println!("held-out p75, fused path / smoothed: start-pose {f1:.2} / {s1:.2} m (pdr {p1:.2}), start-position {f2:.2} / {s2:.2} m");
    assert_eq!(sp1, p1, "methods without a smoother are scored on their path");
    assert!(s1 < f1 && s2 < f2, "smoothed {s1:.2} / {s2:.2} against the path's {f1:.2} / {f2:.2} m");
    assert!(s1 <= 0.65 * p1, "start-pose: smoothed {s1:.2} against pdr {p1:.2} m");
}

/// The building's axis from the surveyed landmarks (`heading::axis::landmarks_axis`): every
/// route of the museum, tuning and held out, lies within 5° of the tuning routes' consensus
/// (measured: 66.3° magnetic, i.e. 70.3° true; routes 62.2-67.9° magnetic), and the consensus is
/// concentrated (R ≥ 0.99). An azimuth computed with the wrong handedness, or segments not
/// weighted, spreads the routes over tens of degrees.
#[test]
fn the_buildings_axis_is_one_number_for_its_routes() {
    use inertial_nav::heading::axis::{axis_of, landmarks_axis};
    let Some(d) = shared::shared_data() else { return };
    let per_route = |routes: &[&str]| -> Vec<f64> {
        routes
            .iter()
            .map(|r| {
                let f = shared::ipin_trials(&d).into_iter().find(|p| p.to_string_lossy().contains(&format!("Training{r}_"))).unwrap();
                let rec = inertial_nav::io::read_log_file(&f, &ReaderSettings::default()).unwrap();
                landmarks_axis(&rec.landmarks()).unwrap().unwrap().azimuth_deg
            })
            .collect()
    };
    let tuning = per_route(&["Trial01", "Trial02", "Trial21", "Trial22", "Trial23"]);
    let held = per_route(&["Trial03", "Trial04", "Trial24", "Trial25", "Trial26"]);
    let consensus = axis_of(&tuning.iter().map(|&a| (a, 1.0)).collect::<Vec<_>>()).unwrap();
    println!("axis, true north: tuning {tuning:.1?} → {consensus:?}; held out {held:.1?}");
    assert!(consensus.concentration >= 0.99, "{consensus:?}");
    let apart = |a: f64| ((a - consensus.azimuth_deg + 45.0).rem_euclid(90.0) - 45.0).abs();
    for a in tuning.iter().chain(&held) {
        assert!(apart(*a) < 5.0, "{a:.1}° against {:.1}°", consensus.azimuth_deg);
    }
    // A museum whose corridors run about 20° off the compass (70° from north).
    assert!((consensus.azimuth_deg - 70.3).abs() < 3.0, "{consensus:?}");
}

/// What `fused` shows live, held out, with the walk pinned at the first landmark (the
/// evaluation marks it there; the filter's later turns pivot on it): under start-pose below
/// `pdr`'s live p75 and within 1.2× its own path (measured 5.08 against 8.33 and 5.63 m, the
/// page keeping the first leg on the given bearing; with the page's rotation kept fixed at
/// landmark 2 through the filter's frame turns, 6.18 m; not even through those, 7.59 m: 1.35×;
/// when the turns also pivoted on the origin, 9.06 m: 1.61×), under start-position within 1.05×
/// its path (measured 6.41 against 6.39 m; pivoting on the origin, 7.25 m). `docs/live.md`.
#[test]
fn what_fused_shows_live_follows_its_path() {
    let Some(d) = shared::shared_data() else { return };
    let [(f1, l1, _, p1), (f2, l2, _, _)] = path_and_scored(&held_out_files(&d), inertial_nav::eval::report::Scoring::Live);
    println!("held-out p75, fused path / live: start-pose {f1:.2} / {l1:.2} m (pdr live {p1:.2}), start-position {f2:.2} / {l2:.2} m");
    assert!(l1 < p1 && l1 <= 1.2 * f1, "start-pose: live {l1:.2}, path {f1:.2}, pdr live {p1:.2} m");
    assert!(l2 <= 1.05 * f2, "start-position: live {l2:.2}, path {f2:.2} m");
}

/// The trail a live page draws (`Navigator::trail`: the fused filter's walk as everything so
/// far tells it, pinned at the first landmark) read 10 s after each landmark, held out: within
/// 1.2× the smoothed walk's p75 under both protocols (measured 4.50 against 4.49 m start-pose,
/// 5.37 against 4.68 m start-position; start-pose with the page's rotation fixed at landmark 2,
/// 5.23 m), and read after the walk's end it is the smoothed walk.
/// Unpinned (dead-reckoned from the origin, the pinned landmark moving as the smoother redraws
/// the walk before it) the trail read 10 s after scored 7.35 and 7.43 m. `docs/live.md`.
#[test]
fn the_trail_ten_seconds_after_is_near_the_smoothed_walk() {
    use inertial_nav::eval::report::Scoring;
    let Some(d) = shared::shared_data() else {
        return;
    };
    let files = held_out_files(&d);
    let [(_, s1, _, _), (_, s2, _, _)] = path_and_scored(&files, Scoring::Smoothed);
    let [(_, t1, p1, tp1), (_, t2, _, _)] = path_and_scored(&files, Scoring::ShownAfter { after_s: 10.0 });
    let [(_, e1, _, _), (_, e2, _, _)] = path_and_scored(&files, Scoring::ShownAfter { after_s: 1e9 });
    println!("held-out p75, fused smoothed / trail 10 s after: start-pose {s1:.2} / {t1:.2} m, start-position {s2:.2} / {t2:.2} m");
    assert_eq!(tp1, p1, "a method without a smoother shows its path as its trail");
    assert!(t1 <= 1.2 * s1, "start-pose: trail {t1:.2} against smoothed {s1:.2} m");
    assert!(t2 <= 1.2 * s2, "start-position: trail {t2:.2} against smoothed {s2:.2} m");
    assert!((e1 - s1).abs() < 1e-9 && (e2 - s2).abs() < 1e-9, "after the end: {e1} / {e2} against {s1} / {s2}");
}
