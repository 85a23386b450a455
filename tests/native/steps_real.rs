//! Step counting on the Oxford step-counter traces in `../shared/data/oxford-steps` (never copied
//! into the repository), and the `inav steps` command.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::io::accel_csv::{read_with_info, AccelCsvLayout, TimeUnit};
use inertial_nav::nav::HandheldSettings;
use inertial_nav::eval::step_count::{eval_oxford, read_stats, Split};
use inertial_nav::steps::{WindowedStepDetector, WindowedStepSettings};
use inertial_nav::sample::Sample;
use nalgebra::Vector3;

/// A trace: name, true step count, accelerometer samples (time s, m/s²).
type Trace = (String, u64, Vec<(f64, Vector3<f64>)>);

use shared::inav;

#[test]
fn oxford_step_counts() {
    let Some(d) = shared::shared_data() else { return };
    let r = eval_oxford(&d.join("oxford-steps"), &HandheldSettings::default()).unwrap();
    assert!(r.failed.is_empty(), "{:?}", r.failed);
    assert_eq!(r.traces.len(), 48);
    eprintln!("mean |count - truth| / truth, %      traces  thesis windowed   auto");
    for (name, g) in r.by_position.iter().map(|(p, g)| (p.as_str(), g)).chain([
        ("tuning split (_1)", &r.tuning),
        ("held-out split (_2.._4)", &r.held_out),
        ("overall", &r.overall),
    ]) {
        let e = |m: &str| 100.0 * g.mean_rel_error[m];
        eprintln!("{name:<36} {:>6} {:>7.2} {:>8.2} {:>6.2}", g.traces, e("thesis"), e("windowed"), e("auto"));
    }
    let w = |g: &inertial_nav::eval::step_count::GroupError| g.mean_rel_error["windowed"];
    // The target of issue 4: the published optimised Oxford algorithm reaches 95 % average accuracy
    // on these traces, i.e. a 5 % mean relative count error; the windowed detector must do at least
    // as well, on all traces and on the held-out split it was not tuned on.
    assert!(w(&r.overall) <= 0.05, "overall {}", w(&r.overall));
    assert!(w(&r.held_out) <= 0.05, "held-out {}", w(&r.held_out));
    // No carrying position may fall apart: twice the target, per position.
    for (p, g) in &r.by_position {
        assert!(w(g) <= 0.10, "{p}: {}", w(g));
    }
    // It must beat the thesis baseline, the reason for having it.
    assert!(w(&r.overall) < r.overall.mean_rel_error["thesis"]);
    // The headline figures (docs/accuracy.md), pinned (tests/native/headline.rs, docs/claims.md).
    use crate::headline::{check, metres};
    const PINS: [crate::headline::Pin; 3] = [
        metres("accuracy.md Oxford windowed, all 48 traces, %", 2.05),
        metres("accuracy.md Oxford windowed, 26 held-out traces, %", 1.67),
        metres("accuracy.md Oxford auto (the default), 26 held-out traces, %", 3.55),
    ];
    let pct = |g: &inertial_nav::eval::step_count::GroupError, m: &str| 100.0 * g.mean_rel_error[m];
    check(&[(&PINS[0], pct(&r.overall, "windowed")), (&PINS[1], pct(&r.held_out, "windowed")), (&PINS[2], pct(&r.held_out, "auto"))]);
}

#[test]
fn oxford_traces_are_read_in_their_layout() {
    let Some(d) = shared::shared_data() else { return };
    let d = d.join("oxford-steps");
    let truth = read_stats(&std::fs::read_to_string(d.join("stats.csv")).unwrap()).unwrap();
    assert_eq!(truth.len(), 48);
    assert_eq!(truth.iter().filter(|t| Split::of(&t.trace) == Split::Tuning).count(), 22);
    for t in &truth {
        let bytes = std::fs::read(d.join(&t.trace).join("accelerometer.csv.gz")).unwrap();
        let (rec, info) = read_with_info(&bytes).unwrap();
        assert_eq!(info.layout, AccelCsvLayout::TimeAccuracyXyz, "{}", t.trace);
        assert_eq!(info.time_unit, TimeUnit::Ns, "{}", t.trace);
        // The traces run at 100-400 Hz.
        assert!((0.002..0.011).contains(&info.median_interval_s), "{} {}", t.trace, info.median_interval_s);
        // Gravity dominates the mean magnitude whatever the position: at least g (the mean of |a|
        // is at least |mean a| ≈ 9.8), at most g plus ~3 m/s² of walking motion (pockets swing most).
        let mags: Vec<f64> = rec.samples.iter().filter_map(|s| if let Sample::Accel(a) = s { Some(a.accel_mps2.norm()) } else { None }).collect();
        let mean = mags.iter().sum::<f64>() / mags.len() as f64;
        assert!((9.0..13.0).contains(&mean), "{} {mean}", t.trace);
    }
}

#[test]
fn cli_counts_a_trace_and_a_headerless_csv() {
    // A generated walk, written as a headerless millisecond CSV: 20 s at 2 steps/s.
    let dir = std::env::temp_dir().join(format!("inav-steps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("walk.csv");
    let text: String = (0..2000)
        .map(|k| {
            let t = k as f64 * 0.01;
            let v = 9.81 + 2.0 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
            format!("{},{:.4},{:.4},{:.4},extra\n", (t * 1000.0) as i64, 0.1, v * 0.6, v * 0.8)
        })
        .collect();
    std::fs::write(&csv, text).unwrap();
    for det in ["thesis", "windowed"] {
        let (code, out, err) = inav(&["steps", csv.to_str().unwrap(), "--json", "--detector", det]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let n = v["steps"].as_u64().unwrap();
        assert!((37..=41).contains(&n), "{det}: {n}");
    }
    // A usage error (clap's exit code 2) and a bad file (1), each with its reason and no panic.
    let (code, _, err) = inav(&["steps", csv.to_str().unwrap(), "--detector", "magic"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("magic") && !err.contains("panicked"), "{err}");
    std::fs::write(dir.join("bad.csv"), "0,0,0,9.8\n10,0,x,9.8\n").unwrap();
    let (code, _, err) = inav(&["steps", dir.join("bad.csv").to_str().unwrap(), "--json"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("line 2") && !err.contains("panicked"), "{err}");

    let Some(d) = shared::shared_data() else { return };
    // A held-out trace (the `_1` traces chose the detector's defaults): true count 311 (the
    // data's own count), the published 5 % target (Salvi et al.), so within 16 steps.
    let trace = d.join("oxford-steps/Samsung_Dario_Hard_NeckPouch_2");
    let (code, out, err) = inav(&["steps", trace.to_str().unwrap(), "--json", "--detector", "windowed"]);
    assert_eq!(code, 0, "{err}");
    let n = serde_json::from_str::<serde_json::Value>(&out).unwrap()["steps"].as_u64().unwrap();
    assert!(n.abs_diff(311) <= 16, "{n}");
    let (code, out, err) = inav(&["steps", "--oxford", d.join("oxford-steps").to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["traces"].as_array().unwrap().len(), 48);
    assert!(v["overall"]["mean_rel_error"]["windowed"].as_f64().unwrap().is_finite());
    // The default detector (`auto`) on every held-out trace (`_2`..`_4`, 26, all positions),
    // against the published 5 % target (Salvi et al.): measured 3.55 % (docs/accuracy.md); the
    // thesis detector alone, which `auto` falls back to in the hand, 6.67 %, which fails it.
    let held_out = &v["held_out"];
    assert_eq!(held_out["traces"].as_u64(), Some(26));
    let e = |det: &str| held_out["mean_rel_error"][det].as_f64().unwrap();
    assert!(e("auto") <= 0.05, "auto on the held-out traces: {:.2} %", 100.0 * e("auto"));
    assert!(e("thesis") > 0.05, "the check has teeth: thesis {:.2} %", 100.0 * e("thesis"));
}

/// The grid search that chose [`WindowedStepSettings::default`], on the `_1` traces only (the
/// tuning split). Run with `cargo test --release --test native steps_real:: -- --ignored --nocapture tune`.
#[test]
#[ignore]
fn tune_windowed_on_split_1() {
    let Some(d) = shared::shared_data() else { return };
    let d = d.join("oxford-steps");
    let truth = read_stats(&std::fs::read_to_string(d.join("stats.csv")).unwrap()).unwrap();
    let traces: Vec<Trace> = truth
        .iter()
        .filter(|t| Split::of(&t.trace) == Split::Tuning)
        .map(|t| {
            let rec = inertial_nav::eval::step_count::read_trace(&d.join(&t.trace)).unwrap();
            let xs = rec.samples.iter().filter_map(|s| if let Sample::Accel(a) = s { Some((a.t_s, a.accel_mps2)) } else { None }).collect();
            (t.trace.clone(), t.steps, xs)
        })
        .collect();
    assert!(traces.iter().all(|t| t.0.ends_with("_1")));
    let score = |s: WindowedStepSettings| {
        traces
            .iter()
            .map(|(_, truth, xs)| {
                let mut det = WindowedStepDetector::new(s);
                let n = xs.iter().filter(|(t, a)| det.update(*t, a).is_some()).count();
                (n as f64 - *truth as f64).abs() / *truth as f64
            })
            .sum::<f64>()
            / traces.len() as f64
    };
    let mut results = Vec::new();
    for lowpass_hz in [2.0, 2.5, 3.0, 4.0] {
        for score_window_s in [0.1, 0.15, 0.2, 0.25] {
            for stats_window_s in [1.0, 2.0, 4.0] {
                for threshold_std in [0.5, 0.75, 1.0, 1.25] {
                    for min_interval_s in [0.2, 0.25, 0.3] {
                        let s = WindowedStepSettings { lowpass_hz, score_window_s, stats_window_s, threshold_std, min_interval_s, ..Default::default() };
                        results.push((score(s), s));
                    }
                }
            }
        }
    }
    results.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (e, s) in results.iter().take(25) {
        eprintln!(
            "{:6.2} %  lowpass {:.2} Hz  score ±{:.2} s  stats {:.1} s  threshold {:.2} std  min interval {:.2} s",
            100.0 * e, s.lowpass_hz, s.score_window_s, s.stats_window_s, s.threshold_std, s.min_interval_s
        );
    }
    eprintln!("defaults: {:6.2} %", 100.0 * score(WindowedStepSettings::default()));
}

/// The carrying-position recogniser, scored on people it was not fitted on (leave one Oxford
/// person out), and the shipped model refitted from the data.
#[test]
fn carrying_positions_are_recognised_on_people_not_fitted_on() {
    use inertial_nav::eval::carry_recognition::{evaluate, ipin_sources, oxford_sources};
    use inertial_nav::steps::{CarryModel, CarrySettings};
    let Some(d) = shared::shared_data() else { return };
    let settings = CarrySettings::default();
    let oxford = oxford_sources(&d.join("oxford-steps"), &settings).unwrap();
    let ipin = ipin_sources(&shared::ipin_trials(&d), &settings).unwrap();
    assert_eq!((oxford.len(), ipin.len()), (48, 40));
    let r = evaluate(&oxford, &ipin, &settings, &HandheldSettings::default()).unwrap();
    // The shipped model is the one this data fits (to the 4 decimals it is written with).
    let shipped = CarryModel::default();
    for (fitted, shipped) in r.model.classes.iter().zip(&shipped.classes) {
        let (f, s) = (fitted.unwrap(), shipped.unwrap());
        for k in 0..3 {
            assert!((f.mean[k] - s.mean[k]).abs() < 1e-3 && (f.sd[k] - s.sd[k]).abs() < 1e-3, "{f:?} vs {s:?}");
        }
    }
    for (p, g) in &r.by_position {
        eprintln!("{p:<10} {:>3} traces {:>4} windows {:>5.1} % right, recognised as {:?}", g.traces, g.windows, 100.0 * g.accuracy, g.recognised_as);
    }
    eprintln!("IPIN held-out: {:.1} % hand of {} windows", 100.0 * r.ipin_held_out.accuracy, r.ipin_held_out.windows);
    // Five positions: chance is 20 %. Measured (docs/accuracy.md): hand 74, pocket 92, bag 60,
    // body 89 %; the floors sit ten points below, so that a change that loses a position fails.
    // The swinging arm has traces of one person only, so it is never seen in training when it
    // is tested, and has no floor.
    let acc = |p: &str| r.by_position[p].accuracy;
    assert!(acc("hand") >= 0.64 && acc("pocket") >= 0.82 && acc("bag") >= 0.50 && acc("body") >= 0.78, "{:?}", r.by_position);
    // The phone in front on the IPIN routes not fitted on is the hand (measured 96.6 %): the
    // default's detector on those walks is the thesis one, as before.
    assert!(r.ipin_held_out.accuracy >= 0.95, "{:?}", r.ipin_held_out);
    // What it is for: in pockets the thesis detector overcounts by 13-17 %; the automatic pick,
    // with models that never saw the person, stays within 5 % (measured 3.2 and 4.4 %).
    for p in ["frontpocket", "backpocket"] {
        let e = &r.auto_counts[p].mean_rel_error;
        assert!(e["auto"] <= 0.05 && e["auto"] < e["thesis"] / 2.0, "{p}: {e:?}");
    }
}
