//! Foot-mounted dead reckoning on the x-io Gait-Tracking walks (`../shared/data/xio-gait`, read
//! in place, never copied): closed loops, so the distance between the first and the last
//! position is the error. Reference: the x-io authors' own pipeline ends 0.082 m (short walk,
//! ~25 m) and 0.421 m (long walk, ~60 m) from its start.
//!
//! Since issue 11 these walks are an independent check: the detector defaults (adaptive SHOE
//! threshold, window, shortest swing) were chosen on the tuning part of
//! `training/foot_split.json` (other IMUs, other people), not here. The zero-angular-rate
//! default was decided earlier with both walks in view (docs/accuracy.md), so for the
//! filter's yaw these walks are not held out. The bound on the default method is the published
//! figure; the other methods are held to the band that says the loop closed at all (a miscounted
//! stance or a turned walk leaves metres), not to their measured values.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::eval::foot_trials::{summarize, FootSummary};
use inertial_nav::nav::foot_log::{track_log, FootRun};
use inertial_nav::nav::foot_tracker::{FootMethod, FootSettings};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::sample::Recording;

fn load(name: &str) -> Option<Recording> {
    let d = shared::shared_data()?;
    let bytes = std::fs::read(d.join("xio-gait").join(name)).unwrap();
    Some(read_log(&bytes, &ReaderSettings::default()).unwrap())
}

/// A run and its loop-closure summary.
struct FootResult {
    summary: FootSummary,
    run: FootRun,
}

fn scored(rec: &Recording, s: &FootSettings) -> FootResult {
    let run = track_log(rec, s).unwrap();
    FootResult { summary: summarize(&run), run }
}

fn run(rec: &Recording, method: FootMethod, smooth: bool) -> FootResult {
    scored(rec, &FootSettings { method, smooth, ..Default::default() })
}

/// The Kalman filter without zero-angular-rate updates (the plain OpenShoe filter).
fn run_no_zaru(rec: &Recording) -> FootResult {
    let mut s = FootSettings::default();
    s.eskf.zaru = false;
    scored(rec, &s)
}

/// Checks shared by every method: path length near the README's figure, plausible strides,
/// duplicated rows rejected (and nothing else).
fn check_walk(r: &FootResult, approx_path_m: f64, duplicate_rows: u64) {
    let m = &r.summary;
    // The README gives the paths as "~25 m" / "~60 m": accept ±15 %.
    for (what, v) in [("path", m.path_m), ("strides", m.stride_distance_m)] {
        assert!((v - approx_path_m).abs() < 0.15 * approx_path_m, "{}: {what} {v} m", m.method);
    }
    // Same-foot strides of walking adults are 1.1-1.8 m: a miscounted stance phase (a split
    // stance, a missed one) moves the mean out of that band.
    let stride = m.stride_distance_m / (m.steps - 1) as f64;
    assert!((1.1..=1.8).contains(&stride), "{}: {} steps, mean stride {stride} m", m.method, m.steps);
    // Each duplicated row (same time stamp, same values) is one accelerometer and one gyroscope
    // sample with dt = 0; the files have no other defect (largest gap 18 ms < max_dt_s).
    assert_eq!(r.run.diagnostics.rejections.duplicate_time, 2 * duplicate_rows, "{}", m.method);
    assert_eq!(r.run.diagnostics.rejections.total(), 2 * duplicate_rows, "{}", m.method);
    assert!(m.closure_m.is_finite());
}

/// x-io's published closure on the long walk, 0.421 m over its ~60 m, as a rate: 0.70 % of the
/// path (the data README's reference result, from x-io's own Gait-Tracking code).
const PUBLISHED_CLOSURE_RATE: f64 = 0.421 / 60.0;

#[test]
fn short_walk_closes() {
    let Some(rec) = load("short_walk.csv") else { return };
    // 205 rows of short_walk.csv repeat the previous row's time stamp.
    let reset = run(&rec, FootMethod::ZuptReset, false);
    let eskf = run(&rec, FootMethod::Eskf, false);
    let smooth = run(&rec, FootMethod::Eskf, true);
    let plain = run_no_zaru(&rec);
    for r in [&reset, &eskf, &smooth, &plain] {
        check_walk(r, 25.0, 205);
    }
    // The default method within the published 0.082 m (measured 0.081 m: a tie, not a win).
    assert!(eskf.summary.closure_m <= 0.082, "{:?}", eskf.summary);
    crate::headline::check(&[(&crate::headline::metres("accuracy.md x-io short walk closure, m", 0.081), eskf.summary.closure_m)]);
    // The simpler methods within twice the published rate (0.35 m; the old bound was an
    // arbitrary 0.5 m): measured 0.155 m (zupt-reset) and 0.172 m (no ZARU). The short walk's
    // 25 m make the rate itself (0.175 m) a 3 mm margin, too thin to call a regression.
    for r in [&reset, &plain] {
        assert!(r.summary.closure_m <= 2.0 * PUBLISHED_CLOSURE_RATE * r.summary.path_m, "{:?}", r.summary);
    }
    check_smoother(&eskf, &smooth);
}

#[test]
fn long_walk_closes() {
    let Some(rec) = load("long_walk.csv") else { return };
    // 252 rows of long_walk.csv repeat the previous row's time stamp.
    let reset = run(&rec, FootMethod::ZuptReset, false);
    let eskf = run(&rec, FootMethod::Eskf, false);
    let smooth = run(&rec, FootMethod::Eskf, true);
    let plain = run_no_zaru(&rec);
    for r in [&reset, &eskf, &smooth, &plain] {
        check_walk(r, 60.0, 252);
    }
    // The default method within the published 0.421 m (measured 0.130 m).
    assert!(eskf.summary.closure_m <= 0.421, "{:?}", eskf.summary);
    crate::headline::check(&[(&crate::headline::metres("accuracy.md x-io long walk closure, m", 0.130), eskf.summary.closure_m)]);
    // The simpler methods within the published rate too (the old bound was an arbitrary
    // 0.5 m): measured 0.178 m (zupt-reset) and 0.244 m (no ZARU) against 0.42 m.
    for r in [&reset, &plain] {
        assert!(r.summary.closure_m <= PUBLISHED_CLOSURE_RATE * r.summary.path_m, "{:?}", r.summary);
    }
    check_smoother(&eskf, &smooth);
}

/// RTS smoothing leaves the end point as filtered (the smoothed last state is the filtered
/// one) and the start at rest, so the closure is the filter's; it removes the position jumps of
/// the zero-velocity corrections, so the per-sample path gets shorter and closer to the strides.
fn check_smoother(eskf: &FootResult, smooth: &FootResult) {
    let (f, s) = (&eskf.summary, &smooth.summary);
    assert!((f.closure_m - s.closure_m).abs() < 1e-3, "{f:?} {s:?}");
    assert!(s.path_m < f.path_m, "{f:?} {s:?}");
    assert!((s.path_m - s.stride_distance_m).abs() < (f.path_m - f.stride_distance_m).abs(), "{f:?} {s:?}");
    assert_eq!(eskf.run.points.len(), smooth.run.points.len());
}

#[test]
fn cli_prints_foot_json_and_svg() {
    let Some(d) = shared::shared_data() else { return };
    let file = d.join("xio-gait/short_walk.csv");
    let svg = std::env::temp_dir().join(format!("inav-foot-{}.svg", std::process::id()));
    for method in ["zupt", "eskf", "eskf-smooth"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_inav"))
            .args(["foot", file.to_str().unwrap(), "--json", "--method", method, "--svg", svg.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for k in ["closure_m", "path_m", "duration_s"] {
            assert!(v[k].as_f64().is_some_and(f64::is_finite), "{method}: {k} in {v}");
        }
        assert!(v["steps"].as_u64().is_some_and(|s| s > 1), "{method}: {v}");
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    }
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_inav")).args(["foot", "/nonexistent.csv"]).output().unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(1), "{err}");
    assert!(err.contains("nonexistent") && !err.contains("panicked"), "{err}");
}
