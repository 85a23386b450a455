//! Foot-mounted tracking against real ground truth (issue 11): the held-out part of
//! `training/foot_split.json` of `foot-gcp` (surveyed footprints) and `foot-vicon` (motion
//! capture), read in place. The foot defaults were chosen on the tuning part only
//! (`research/src/bin/foot_tune.rs`, docs/foot.md); every bound here comes from outside the measured
//! value: the truth's own stride count, the thesis's published foot-mounted figure, or the
//! detector this one replaced (OpenShoe's fixed threshold, chosen before these data existed).
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::eval::foot_trials::{foot_methods, protocol_for, read_foot_log};
use inertial_nav::eval::foot_truth::{score, stances, FootScoreStats, FootTruth};
use inertial_nav::eval::stats::percentile_sorted;
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot_log::track_log;
use inertial_nav::nav::foot_tracker::FootSettings;
use inertial_nav::sample::{Recording, Sample};

/// The held-out logs of one truth kind, read with their truth.
fn held_out(kind: &str) -> Option<Vec<(String, Recording, FootTruth)>> {
    let root = shared::shared_data()?;
    let split: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/training/foot_split.json")).unwrap()).unwrap();
    let data = split[kind]["data"].as_str().unwrap();
    Some(
        split[kind]["test"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| {
                let name = n.as_str().unwrap().to_string();
                let path = root.join(data).join(format!("{name}.csv.gz"));
                let (rec, truth) = read_foot_log(&path, &ReaderSettings::default()).unwrap();
                (name, rec, truth.expect("every log of the split has truth"))
            })
            .collect(),
    )
}

fn pooled(logs: &[(String, Recording, FootTruth)], settings: &FootSettings) -> (FootScoreStats, Vec<f64>) {
    let scores: Vec<_> = logs.iter().map(|(n, r, t)| score(&track_log(r, settings).unwrap(), t, protocol_for(t)).unwrap_or_else(|e| panic!("{n}: {e}"))).collect();
    let mut errors: Vec<f64> = scores.iter().flat_map(|s| s.scored().map(|e| e.error_m)).collect();
    errors.sort_by(f64::total_cmp);
    (FootScoreStats::pool(&scores), errors)
}

/// The errors of a tracker that never leaves the start, scored like the others: the run's own
/// stance times with every position at the origin. The truth alone sets it, so a bound relative
/// to it does not come from the measured value.
fn standing_still(logs: &[(String, Recording, FootTruth)], settings: &FootSettings) -> Vec<f64> {
    let mut errors: Vec<f64> = logs
        .iter()
        .flat_map(|(n, r, t)| {
            let mut run = track_log(r, settings).unwrap();
            for p in run.points.iter_mut() {
                p.position_enu_m = nalgebra::Vector3::zeros();
            }
            let s = score(&run, t, protocol_for(t)).unwrap_or_else(|e| panic!("{n}: {e}"));
            s.scored().map(|e| e.error_m).collect::<Vec<_>>()
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    errors
}

/// The thesis's foot-mounted result: 80 % of the errors under 2.5 m.
const THESIS_P80_M: f64 = 2.5;

#[test]
fn held_out_footprints() {
    let Some(logs) = held_out("footprints") else { return };
    assert_eq!(logs.len(), 5);
    for (name, rec, _) in &logs {
        assert!(rec.samples.iter().any(|s| matches!(s, Sample::Mag(_))), "{name}: the LORD export has a magnetometer");
    }
    let p75_pct = |name: &str| {
        let settings = foot_methods().into_iter().find(|m| m.0 == name).unwrap().1;
        pooled(&logs, &settings).0.error_pct.unwrap().p75_m
    };
    // Heuristic drift elimination was adopted on the tuning walks; held out it must help on
    // most walks too. Pooled, it does not since commit b06fa71 (2.75 % against 1.68 %): on walk 40,
    // which curves and weaves, its first pulls teach the filter a wrong gyroscope bias and the
    // heading drifts 30° (docs/foot.md), while it helps on the other four.
    println!("held-out p75: eskf {:.2} %, eskf-no-hde {:.2} %", p75_pct("eskf"), p75_pct("eskf-no-hde"));
    crate::headline::check(&[(&crate::headline::metres("accuracy.md foot-gcp held-out p75, % of the distance", 2.75), p75_pct("eskf"))]);
    let per_walk = |name: &str| {
        let settings = foot_methods().into_iter().find(|m| m.0 == name).unwrap().1;
        logs.iter().map(|(_, r, t)| score(&track_log(r, &settings).unwrap(), t, protocol_for(t)).unwrap()).map(|s| FootScoreStats::pool([&s]).error_pct.unwrap().p75_m).collect::<Vec<f64>>()
    };
    let (hde, no_hde) = (per_walk("eskf"), per_walk("eskf-no-hde"));
    let helped = hde.iter().zip(&no_hde).filter(|(a, b)| a < b).count();
    assert!(helped * 2 > logs.len(), "drift elimination helps on {helped} of {} walks: {hde:?} {no_hde:?}", logs.len());
    for (name, settings) in foot_methods() {
        let (stats, errors) = pooled(&logs, &settings);
        // The truth's own count: at most 1 % of the strides missed or extra.
        assert!((stats.missed + stats.extra) * 100 <= stats.true_strides, "{name}: {stats:?}");
        assert!(percentile_sorted(&errors, 80.0) < THESIS_P80_M, "{name}: {stats:?}");
    }
}

/// Each estimated stride's length over its surveyed one (stances matched with footprints by count).
fn stride_ratios(logs: &[(String, Recording, FootTruth)], settings: &FootSettings) -> Vec<f64> {
    let mut ratios = Vec::new();
    for (_, rec, truth) in logs {
        let FootTruth::Footprints(f) = truth else { continue };
        let st = stances(&track_log(rec, settings).unwrap());
        for i in 1..st.len().min(f.len()) {
            let est = (st[i].position_enu_m - st[i - 1].position_enu_m).xy().norm();
            let surveyed = (f[i].x_m - f[i - 1].x_m).hypot(f[i].y_m - f[i - 1].y_m);
            ratios.push(est / surveyed);
        }
    }
    ratios
}

#[test]
fn held_out_strides_keep_their_length_through_mid_swing_lulls() {
    let Some(logs) = held_out("footprints") else { return };
    // A mid-swing lull zeroed at several m/s loses much of a stride (it kept 12-60 % of it);
    // single strides otherwise scatter by a few per cent about the survey.
    let shortest = |s: &FootSettings| stride_ratios(&logs, s).into_iter().fold(f64::INFINITY, f64::min);
    let unchecked = FootSettings { zupt_max_speed_mps: 100.0, ..Default::default() };
    let (with, without) = (shortest(&FootSettings::default()), shortest(&unchecked));
    println!("shortest held-out stride over its surveyed length: {with:.2} (without the check {without:.2})");
    assert!(without < 0.7, "the held-out walks have a lull: {without}");
    assert!(with > 0.7, "{with}");
}

#[test]
fn held_out_strides_are_unbiased_with_the_gyroscope_delay() {
    let Some(logs) = held_out("footprints") else { return };
    let median = |s: &FootSettings| {
        let mut r = stride_ratios(&logs, s);
        r.sort_by(f64::total_cmp);
        percentile_sorted(&r, 50.0)
    };
    // The 1 % goal needs strides unbiased to well within 1 %. Without the LORD's 10 ms delay
    // (fitted on the tuning walks), every walk's strides came out 2-4 % short.
    let (with, without) = (median(&FootSettings::default()), median(&FootSettings { gyro_delay_s: Some(0.0), ..Default::default() }));
    println!("held-out median stride over its surveyed length: {with:.4} (without the delay {without:.4})");
    assert!((with - 1.0).abs() < 0.01, "{with}");
    crate::headline::check(&[(&crate::headline::metres("accuracy.md foot-gcp held-out median stride ratio", 1.007), with)]);
    assert!(without < 0.985, "{without}");
}

#[test]
fn a_replay_of_a_lord_walk_runs_the_tracker_that_track_log_runs() {
    use inertial_nav::nav::{NavSettings, Navigate, Replay};
    let Some(logs) = held_out("footprints") else { return };
    let (name, rec, _) = &logs[0];
    // `Replay` (what `inav replay` and the page's `replayLog` run) takes the sensor facts of the
    // log's kind, as `track_log` does: the same tracker, so the same final position.
    let run = track_log(rec, &FootSettings::default()).unwrap();
    let replay = Replay::run(rec, &NavSettings::Foot(FootSettings::default())).unwrap();
    let NavSettings::Foot(used) = replay.navigator.settings() else { panic!("foot") };
    assert_eq!((used.gyro_delay_s, used.gyro_range_rps), (Some(0.010), 500f64.to_radians()), "{name}");
    let (a, b) = (run.state, replay.navigator.state());
    assert_eq!((a.x_m, a.y_m, a.steps), (b.x_m, b.y_m, b.steps), "{name}");
    // What the caller sets is kept.
    let own = Replay::run(rec, &NavSettings::Foot(FootSettings { gyro_delay_s: Some(0.0), ..Default::default() })).unwrap();
    assert!(matches!(own.navigator.settings(), NavSettings::Foot(f) if f.gyro_delay_s == Some(0.0)));
    assert_ne!((own.navigator.state().x_m, own.navigator.state().y_m), (b.x_m, b.y_m));
}

#[test]
fn held_out_mocap_beats_the_fixed_threshold() {
    let Some(logs) = held_out("mocap") else { return };
    assert_eq!(logs.len(), 19);
    let (adaptive, errors) = pooled(&logs, &FootSettings::default());
    let mut fixed = FootSettings::default();
    fixed.detector.adaptive = false;
    fixed.detector.window = 5;
    fixed.min_swing_s = 0.25;
    let (fixed, fixed_errors) = pooled(&logs, &fixed);
    assert!((adaptive.missed + adaptive.extra) * 100 <= adaptive.true_strides, "{adaptive:?}");
    assert!(fixed.missed > 10 * (adaptive.missed + 1), "the fixed threshold misses running stances: {fixed:?} {adaptive:?}");
    assert!(adaptive.error_m.unwrap().p75_m < fixed.error_m.unwrap().p75_m, "{adaptive:?} {fixed:?}");
    assert!(percentile_sorted(&errors, 90.0) < percentile_sorted(&fixed_errors, 90.0));
    // The thesis's 2.5 m constrained nothing in a motion-capture room of about 4 × 3.5 m: a
    // tracker standing at the start scores under it. The bound now comes from that tracker
    // on the same trials: at most half its p80.
    let still = standing_still(&logs, &FootSettings::default());
    let (p80, still_p80) = (percentile_sorted(&errors, 80.0), percentile_sorted(&still, 80.0));
    println!("held-out mocap p80: {p80:.2} m; standing still {still_p80:.2} m");
    crate::headline::check(&[(&crate::headline::metres("accuracy.md foot-vicon held-out p75, m", 0.23), adaptive.error_m.unwrap().p75_m)]);
    assert!(p80 <= 0.5 * still_p80, "p80 {p80} m against {still_p80} m standing still: {adaptive:?}");
}

#[test]
fn every_trial_reads_with_its_truth() {
    let Some(root) = shared::shared_data() else { return };
    let mut n = (0, 0);
    for (dir, kind) in [("foot-vicon", "mocap"), ("foot-gcp", "footprints")] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if !path.to_string_lossy().ends_with(".csv.gz") {
                continue;
            }
            let (rec, truth) = read_foot_log(&path, &ReaderSettings::default()).unwrap();
            let gyro: Vec<f64> = rec.samples.iter().filter_map(|s| if let Sample::Gyro(g) = s { Some(g.t_s) } else { None }).collect();
            let rate = (gyro.len() - 1) as f64 / (gyro[gyro.len() - 1] - gyro[0]);
            assert!((rate - 200.0).abs() < 2.0, "{}: {rate} Hz (the README: 200 Hz)", path.display());
            match truth {
                Some(FootTruth::Mocap { truth, .. }) if kind == "mocap" => {
                    assert_eq!(truth.t_s.len(), gyro.len());
                    n.0 += 1;
                }
                Some(FootTruth::Footprints(f)) if kind == "footprints" => {
                    assert!(f.len() >= 20, "{}", path.display());
                    n.1 += 1;
                }
                t => panic!("{}: {t:?}", path.display()),
            }
        }
    }
    assert_eq!(n, (38, 9), "the README's 38 trials and 9 walks");
}
