//! ms-indoor walks (`../shared/data/ms-indoor`, never copied into the repository): the reader on
//! real files, the rotation-vector convention against the gyroscope, and landmark scoring.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::attitude::madgwick::forward_heading_rad;
use inertial_nav::eval::landmarks::{evaluate, Protocol, ProtocolError};
use inertial_nav::eval::report::{default_methods, evaluate_recording};
use inertial_nav::eval::EvalError;
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::nav::{NavSettings, Navigate, Replay};
use inertial_nav::sample::{LandmarkPosition, LogKind, Recording, Sample};

fn walk(d: &std::path::Path, name: &str) -> Recording {
    let bytes = std::fs::read(d.join("ms-indoor/site1").join(name)).unwrap();
    read_log(&bytes, &ReaderSettings::default()).unwrap()
}

/// (file, samples per used sensor record type, waypoints, floor): counted with
/// `zcat FILE | cut -f2 | sort | uniq -c` (every sensor type has the same count in these files).
const WALKS: [(&str, usize, usize, i32); 3] = [
    ("F1/5dd9e7aac5b77e0006b1732b.txt.gz", 1579, 7, 1),
    ("B1/5dda14979191710006b5720e.txt.gz", 883, 4, -1),
    ("F4/5ddb6533c5b77e0006b17902.txt.gz", 4169, 16, 4),
];

#[test]
fn walks_parse_with_every_sample_and_waypoint() {
    let Some(d) = shared::shared_data() else { return };
    for (name, n, waypoints, floor) in WALKS {
        let rec = walk(&d, name);
        assert_eq!(rec.kind, LogKind::MsIndoor, "{name}");
        let count = |f: fn(&Sample) -> bool| rec.samples.iter().filter(|s| f(s)).count();
        assert_eq!(count(|s| matches!(s, Sample::Accel(_))), n, "{name}");
        assert_eq!(count(|s| matches!(s, Sample::Gyro(_))), n, "{name}");
        assert_eq!(count(|s| matches!(s, Sample::Mag(_))), n, "{name}");
        assert_eq!(count(|s| matches!(s, Sample::Orientation(_))), n, "{name}");
        // TYPE_GYROSCOPE_UNCALIBRATED lines are skipped and counted.
        assert_eq!(rec.skipped_lines, n, "{name}");
        let lms = rec.landmarks();
        assert_eq!(lms.len(), waypoints, "{name}");
        assert!(lms.iter().all(|l| matches!(l.position, LandmarkPosition::PlanM { .. }) && l.floor == floor), "{name}");
        // Time order (the files write the last waypoint late), seconds since startTime: the
        // first record follows it within a second, and the walks last under ten minutes.
        let ts: Vec<f64> = rec.samples.iter().map(|s| s.t_s()).collect();
        assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{name}");
        let (t0, t1) = rec.time_span_s().unwrap();
        assert!((0.0..1.0).contains(&t0) && t1 > t0 + 10.0 && t1 < 600.0, "{name}: {t0} {t1}");
        assert!(lms.windows(2).all(|w| w[0].index < w[1].index && w[0].t_s < w[1].t_s), "{name}");
    }
}

/// The rotation vector is device → ENU: its forward heading turns the way the gyroscope's z rate
/// says (counter-clockwise positive for a phone held flat, as in these walks). Read the other way
/// round (ENU → device) the heading would turn against the gyroscope.
#[test]
fn rotation_vector_turns_with_the_gyroscope() {
    let Some(d) = shared::shared_data() else { return };
    let rec = walk(&d, WALKS[2].0);
    let (mut gyro_turn, mut rv_turn, mut last_t, mut last_h) = (Vec::new(), Vec::new(), None::<f64>, None::<f64>);
    let (mut acc_gyro, mut acc_rv) = (0.0, 0.0);
    for s in &rec.samples {
        match s {
            Sample::Gyro(g) => {
                if let Some(t) = last_t {
                    acc_gyro += g.gyro_rps.z * (g.t_s - t);
                }
                last_t = Some(g.t_s);
            }
            Sample::Orientation(o) => {
                let h = forward_heading_rad(&o.device_to_enu);
                if let Some(p) = last_h {
                    let mut dh = h - p;
                    dh = (dh + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
                    acc_rv += dh;
                }
                last_h = Some(h);
                // One comparison per second of walk.
                if o.t_s.floor() as usize > rv_turn.len() {
                    gyro_turn.push(acc_gyro);
                    rv_turn.push(acc_rv);
                }
            }
            _ => {}
        }
    }
    let n = gyro_turn.len();
    assert!(n > 50, "{n}");
    let dg: Vec<f64> = gyro_turn.windows(2).map(|w| w[1] - w[0]).collect();
    let dr: Vec<f64> = rv_turn.windows(2).map(|w| w[1] - w[0]).collect();
    let dot: f64 = dg.iter().zip(&dr).map(|(a, b)| a * b).sum();
    let corr = dot / (dg.iter().map(|a| a * a).sum::<f64>() * dr.iter().map(|b| b * b).sum::<f64>()).sqrt();
    // Measured 0.97 on this walk (total turn −4.76 rad by the gyroscope, −4.69 rad by the
    // rotation vector); the inverse convention would give about −1.
    assert!(corr > 0.9, "correlation of per-second turns {corr:.3}");
    // And in total, within 10°: the gyroscope is bias-compensated, the rotation vector fuses it.
    assert!((acc_gyro - acc_rv).abs() < 10f64.to_radians(), "gyro {acc_gyro:.3} rad, rotation vector {acc_rv:.3} rad");
}

#[test]
fn walks_score_at_their_waypoints() {
    let Some(d) = shared::shared_data() else { return };
    for (name, _, waypoints, _) in WALKS {
        let rec = walk(&d, name);
        let res = evaluate_recording(&rec, &default_methods()).unwrap();
        for m in &res {
            let errs: Vec<f64> = m.landmarks.errors.iter().map(|e| e.error_m).collect();
            // start-pose scores from the third waypoint on.
            assert_eq!(errs.len(), waypoints - 2, "{name} {}", m.name);
            // These walks span some tens of metres: a working pipeline stays within them.
            assert!(errs.iter().all(|e| e.is_finite() && *e < 40.0), "{name} {}: {errs:?}", m.name);
        }
    }
    // The floor plan has no north: start-position refuses to score it.
    let rec = walk(&d, WALKS[0].0);
    let replay = Replay::run(&rec, &NavSettings::default()).unwrap();
    let e = evaluate(replay.navigator.trajectory(), &rec.landmarks(), Protocol::StartPosition { declination_rad: 0.0 });
    assert_eq!(e.unwrap_err(), ProtocolError::NoTrueNorth);
    // A walk with two waypoints is refused by start-pose with the count.
    let rec = walk(&d, "F4/5ddb6f0c9191710006b575f5.txt.gz");
    let e = evaluate_recording(&rec, &default_methods()).unwrap_err();
    assert_eq!(e, EvalError::Protocol(ProtocolError::TooFewLandmarks(2)));
}

/// Fed the raw rates (`TYPE_GYROSCOPE_UNCALIBRATED`), the fused filter's vertical bias at the end
/// of each floor-F1 walk agrees with Android's own estimate within its 2σ on at least 75 % of the
/// walks (measured: 81 % on F1's 106 walks, 86 % on all 571; docs/fused.md). An overconfident bias
/// state fails this; so does a filter that drifts its bias on raw rates.
#[test]
fn the_bias_state_agrees_with_androids_within_its_uncertainty() {
    use inertial_nav::io::msindoor::{android_gyro_bias, android_vertical_bias_rps};
    use inertial_nav::nav::{FusedSettings, Navigator};
    let Some(d) = shared::shared_data() else { return };
    // The floor's walks; its plan (geojson_map.json, floor_info.json, floor_image.png) lies beside them.
    let files = shared::mall_walks(&d, &["F1"]);
    assert!(files.len() > 100, "{}", files.len());
    let raw = ReaderSettings { raw_gyro: true, ..Default::default() };
    let (mut inside, mut n) = (0, 0);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        let rec = read_log(&bytes, &raw).unwrap();
        let gyro = rec.samples.iter().filter(|s| matches!(s, Sample::Gyro(_))).count();
        let bias = android_gyro_bias(&bytes).unwrap();
        assert_eq!(gyro, bias.len(), "{f:?}: one raw rate per uncalibrated record");
        let android = android_vertical_bias_rps(&rec, &bias).unwrap().to_degrees();
        let mut nav = Navigator::new(&NavSettings::Fused(FusedSettings::default())).unwrap();
        for s in &rec.samples {
            let _ = nav.push(s);
        }
        let est = nav.fused().unwrap().fused_diagnostics();
        // At most the prior (0.5°/s) grown by its random walk (0.005°/s/√s) over a walk of
        // under ten minutes: √(0.5² + 0.005²·600) = 0.515.
        assert!(est.bias_sd_dps > 0.0 && est.bias_sd_dps <= 0.515, "{f:?}: σ {}", est.bias_sd_dps);
        inside += usize::from((est.bias_dps - android).abs() <= 2.0 * est.bias_sd_dps);
        n += 1;
    }
    let pct = inside as f64 / n as f64 * 100.0;
    assert!(pct >= 75.0, "{inside} of {n} walks inside 2σ ({pct:.0} %)");
}

/// Walks that set off at their first waypoint (waypoint 2 within 2 and 6 s, the first agreed
/// magnetometer blocks only 9-11 s in): the first agreed blocks turn the position shown by what
/// one field sample got wrong (measured 2.2° and 1.4°), not by the attitude's start yaw. When the
/// filter drew its first seconds in that yaw, they turned it by 142.1° and 162.7°, and live
/// scoring scored 155.7 m and 140.5 m, heading 159.5° and 173.3°.
///
/// What was shown, placed as a page does (the walk placed at waypoint 2 from what was shown at
/// the first two, its first leg kept on the given bearing as the filter redraws it:
/// docs/live.md): on `F4/…17918` (first leg 6 s) near its own path, and so is the walking
/// heading read off what was shown (measured live / path p75 7.3 / 7.9 m, heading 20.9 /
/// 18.4°). On `F1/…5707a` the first leg is one step (2 s), whose heading the smoother later
/// redraws by up to 16°, and the page turns the whole walk with it: 27.7 m live against 8.3 m on
/// the path (its smoothed walk, placed by the same leg, 17.9 m); with the rotation kept fixed
/// at waypoint 2 (the rule before 2026-12-24) it was 8.8 m. So there only the frame is bounded.
#[test]
fn what_fused_shows_from_the_first_step_is_drawn_in_one_frame() {
    use inertial_nav::eval::heading::HeadingStats;
    use inertial_nav::eval::report::{evaluate_recording_scored, Scoring};
    use inertial_nav::eval::stats::ErrorStats;
    use inertial_nav::nav::{FusedSettings, Navigator};
    let Some(d) = shared::shared_data() else { return };
    let fused: Vec<_> = default_methods().into_iter().filter(|m| m.name == "fused").collect();
    for name in ["F1/5dd9ef829191710006b5707a.txt.gz", "F4/5ddb6558c5b77e0006b17918.txt.gz"] {
        let rec = walk(&d, name);
        let score = |scoring| {
            let m = evaluate_recording_scored(&rec, &fused, Protocol::StartPose, scoring).unwrap().remove(0);
            let errs: Vec<f64> = m.landmarks.errors.iter().map(|e| e.error_m).collect();
            (ErrorStats::from_errors(&errs).unwrap().p75_m, HeadingStats::from_errors_deg(&m.heading_errors_deg).unwrap().p75)
        };
        let ((path_m, path_deg), (live_m, live_deg)) = (score(Scoring::Path), score(Scoring::Live));
        // Where the first agreed magnetometer blocks arrive, the position shown turns about the
        // walk's start by what one field sample got wrong, not by the attitude's start yaw.
        let mut nav = Navigator::new(&NavSettings::Fused(FusedSettings::default())).unwrap();
        let (mut before, mut jump_deg) = ((0.0, 0.0), None);
        for s in &rec.samples {
            let _ = nav.push(s);
            let st = nav.state();
            if jump_deg.is_none() && nav.fused().unwrap().fused_diagnostics().mag_updates > 0 {
                let turn = st.y_m.atan2(st.x_m) - f64::atan2(before.1, before.0);
                jump_deg = Some(((turn.to_degrees() + 180.0).rem_euclid(360.0) - 180.0).abs());
            }
            before = (st.x_m, st.y_m);
        }
        let jump_deg = jump_deg.unwrap();
        println!("{name}: the first agreed blocks turn the shown position by {jump_deg:.1}°");
        assert!(jump_deg < 10.0, "{name}: {jump_deg:.1}°");
        println!("{name}: fused p75 path {path_m:.1} m, live {live_m:.1} m; heading path {path_deg:.1}°, live {live_deg:.1}°");
        // In the wrong frame: over 140 m and 159°.
        assert!(live_m < 40.0 && live_deg < 60.0, "{name}: live {live_m:.1} m, {live_deg:.1}°");
        if name.starts_with("F4") {
            assert!(live_m <= 1.25 * path_m, "{name}: live {live_m:.1} m, path {path_m:.1} m");
            // The live alignment's chord ends at the last step shown before waypoint 2, the
            // path's between two steps: a few degrees apart on a short chord.
            assert!((live_deg - path_deg).abs() <= 6.0, "{name}: live {live_deg:.1}°, path {path_deg:.1}°");
        }
    }
}
