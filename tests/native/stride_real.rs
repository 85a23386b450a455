//! Step-length models on the IPIN recordings (`../shared/data`, never copied into the repository).
//!
//! HONESTY: `K` is calibrated on routes 01, 02, 21, 22, 23 only (all four repetitions each) and
//! the bounds below are checked on the held-out routes 03, 04, 24, 25, 26. The numbers quoted in
//! the comments were measured once with the code as committed (`inav stride-eval`, see
//! `src/eval/distance.rs`); nothing in the models was tuned on the held-out routes.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::eval::distance::{stride_methods, stride_report};
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::stride::StrideSettings;
use std::process::Command;

const TRAIN_ROUTES: [&str; 5] = ["01", "02", "21", "22", "23"];
const HELD_OUT_ROUTES: [&str; 5] = ["03", "04", "24", "25", "26"];

fn files(dir: &std::path::Path, routes: &[&str]) -> Vec<String> {
    routes
        .iter()
        .flat_map(|r| (1..=4).map(move |k| dir.join(format!("IPIN2023_T3_TrainingTrial{r}_repetition{k:02}.txt.gz")).display().to_string()))
        .collect()
}

#[test]
fn calibrated_models_transfer_to_held_out_routes() {
    let Some(d) = shared::shared_data() else { return };
    let dir = d.join("ipin2023");
    let (train, held_out) = (files(&dir, &TRAIN_ROUTES), files(&dir, &HELD_OUT_ROUTES));
    let load = |n: &str| Ok(read_log_file(std::path::Path::new(n), &ReaderSettings::default())?);
    let r = stride_report(&stride_methods(StrideSettings::default()), &train, &held_out, load).unwrap();
    assert_eq!(r.trials.len(), 40);
    let dist = |m: &str, split: &str| r.summary[m][split].distance.unwrap();
    let lm = |m: &str, split: &str| r.summary[m][split].landmarks.unwrap();
    for m in ["pdr-fixed", "pdr-pendulum", "pdr-weinberg"] {
        // (No check on the training routes: K is fitted to their pooled distance, so its error
        // there is zero by construction; `eval::stride_calibration`'s unit tests cover that arithmetic.)
        let _ = dist(m, "train");
        // The uncalibrated default (fixed 0.7 m) is 14.3 % long on the held-out routes (pooled),
        // 14.4 % mean |error|. K from other routes must transfer: pooled held-out error within 5 %
        // (measured 1.9 % fixed, 3.1 % pendulum, 3.2 % Weinberg) ...
        let h = dist(m, "held-out");
        assert!(h.pooled_ratio_error.abs() < 0.05, "{m}: {h:?}");
        // ... and per-walk mean |error| below 8 %. Floor: the calibrated fixed length only rescales
        // the step count, so its 5.0 % is the step detector's per-walk count error; the signal
        // models add per-step noise on top (measured 6.2 % both). 8 % leaves room for that while
        // staying well under the 14.4 % of the default.
        assert!(h.mean_abs_ratio_error < 0.08, "{m}: {h:?}");
        assert!(h.mean_abs_ratio_error < dist("pdr", "held-out").mean_abs_ratio_error, "{m}");
        // Landmark error (start-pose): heading dominates it, but removing the 14 % scale bias must
        // not make it worse: held-out median ≤ the default's (measured 4.74 m default; 4.00 fixed,
        // 4.21 pendulum, 3.98 Weinberg).
        assert!(lm(m, "held-out").p50_m <= lm("pdr", "held-out").p50_m, "{m}");
    }
    // Physical plausibility of the fitted scales, independent of the split: the pendulum's K
    // corrects the bare geometric model for the phone moving less than the centre of mass and for
    // the leg length of a default 1.70 m walker (measured 1.45); Weinberg's K should fall in the
    // published 0.41-0.53 range for m/s² (measured 0.472, default 0.47).
    assert!((0.8..2.5).contains(&r.k["pdr-pendulum"]), "{}", r.k["pdr-pendulum"]);
    assert!((0.41..0.53).contains(&r.k["pdr-weinberg"]), "{}", r.k["pdr-weinberg"]);
    // The fitted fixed step (measured 0.624 m) falls among the walkers' true mean step lengths
    // on these routes, 0.51-0.68 m (issue 9: surveyed landmark distance over counted steps,
    // per walk), not merely "an adult step" (the old bound, 0.5-0.8 m).
    assert!((0.51..=0.68).contains(&r.k["pdr-fixed"]), "{}", r.k["pdr-fixed"]);
}

fn inav(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_inav")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn replay_calibrate_distance_prints_k_and_fits_the_walk() {
    // Runs on the embedded synthetic walk: no data needed.
    for model in ["fixed", "pendulum", "weinberg"] {
        let (code, out, err) = inav(&["replay", "--synthetic", "--method", "pdr", "--stride", model, "--calibrate-distance", "42.0"]);
        assert_eq!(code, 0, "{err}");
        let k_line = out.lines().find(|l| l.starts_with("k ")).unwrap_or_else(|| panic!("no K line in {out}"));
        let k: f64 = k_line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(k.is_finite() && k > 0.0, "{k_line}");
        let dist_line = out.lines().find(|l| l.starts_with("distance")).unwrap();
        let d: f64 = dist_line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!((d - 42.0).abs() < 0.01, "{model}: {dist_line}");
    }
    let (code, _, err) = inav(&["replay", "--synthetic", "--stride", "pendulum", "--calibrate-distance=-3"]);
    assert_eq!(code, 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("known distance"), "{err}");
    let (code, _, err) = inav(&["replay", "--synthetic", "--stride", "stilts"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown stride model") && !err.contains("panicked"), "{err}");
}

#[test]
fn eval_stride_option_adds_methods() {
    let Some(d) = shared::shared_data() else { return };
    let f = d.join("ipin2023/IPIN2023_T3_TrainingTrial03_repetition01.txt.gz");
    let cal = d.join("ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz");
    let (code, out, err) = inav(&["eval", f.to_str().unwrap(), "--json", "--stride", "pendulum,weinberg", "--calibrate-on", cal.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for m in ["pdr", "pdr-pendulum", "pdr-weinberg"] {
        assert!(v["methods"][m]["p50_m"].is_number(), "{m}");
    }
    assert!(err.contains("pdr-pendulum: K = "), "{err}");
}

#[test]
fn eval_step_length_sets_every_step_method_but_the_stride_ones() {
    let Some(d) = shared::shared_data() else { return };
    let f = d.join("ipin2023/IPIN2023_T3_TrainingTrial03_repetition01.txt.gz");
    let f = f.to_str().unwrap();
    let ratio = |args: &[&str]| -> serde_json::Value {
        let mut all = vec!["eval", f, "--json", "--only", "pdr,pdr-phone-ahrs,fused,pdr-fixed", "--stride", "fixed"];
        all.extend_from_slice(args);
        let (code, out, err) = inav(&all);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (base, short) = (ratio(&[]), ratio(&["--step-length", "0.56"]));
    let r = |v: &serde_json::Value, m: &str| v["methods"][m]["distance"]["p50_ratio"].as_f64().unwrap();
    // The same steps at 0.56 instead of 0.7 m: the distance of the PDR methods scales by 0.8
    // exactly; the fused filter's scale state moves it too, not exactly; `--stride fixed` keeps
    // its own 0.7 m.
    for m in ["pdr", "pdr-phone-ahrs"] {
        assert!((r(&short, m) / r(&base, m) - 0.8).abs() < 1e-9, "{m}: {} / {}", r(&short, m), r(&base, m));
    }
    assert!(r(&short, "fused") < 0.9 * r(&base, "fused"), "{} {}", r(&short, "fused"), r(&base, "fused"));
    assert_eq!(r(&short, "pdr-fixed"), r(&base, "pdr-fixed"));
    let (code, _, err) = inav(&["eval", f, "--only", "pdr", "--step-length", "4"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("must be a step length in (0, 3] m") && !err.contains("panicked"), "{err}");
}
