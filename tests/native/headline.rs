//! Every headline figure of the README and of `docs/accuracy.md`'s summary, recomputed by the
//! command the docs give for it (the CLI this package builds) and held to today's value: a
//! regression pin, ±1 % of the figure (±0.01 for a ratio, ±1 point for a share in percent).
//! Where an outside reference exists (the phone's own attitude, the published x-io, Oxford and
//! thesis figures) the tests named in `docs/claims.md` bound the figure by it as well; the
//! table there lists every figure, its test, its bound and where the bound comes from.
//!
//! A pin fails when the figure moves by more than its tolerance, in either direction: a change
//! that improves a figure updates the pin and the docs with it, in the same commit.
//! `docs/claims.md` says how each group was checked to fail (a default changed by hand).
use super::shared;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One documented figure: where it is written, its value there (as measured, unrounded) and
/// the largest deviation that still counts as the same figure, in the figure's unit.
pub(crate) struct Pin {
    figure: &'static str,
    value: f64,
    tol: f64,
}

/// A figure pinned to ±1 % of itself (metres, a count error in percent, a closure).
pub(crate) const fn metres(figure: &'static str, value: f64) -> Pin {
    Pin { figure, value, tol: value * 0.01 }
}

/// A ratio pinned to ±0.01.
pub(crate) const fn ratio(figure: &'static str, value: f64) -> Pin {
    Pin { figure, value, tol: 0.01 }
}

/// A share in percent pinned to ±1 point.
pub(crate) const fn share(figure: &'static str, value: f64) -> Pin {
    Pin { figure, value, tol: 1.0 }
}

/// `inav ARGS` with `--json`, its report parsed; panics with stderr when it fails.
fn inav_json(args: &[String]) -> Value {
    let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
    args.push("--json");
    let (code, out, err) = shared::inav(&args);
    assert_eq!(code, 0, "inav {}: {err}", args.join(" "));
    serde_json::from_str(&out).unwrap()
}

/// `report.methods[method]` at the JSON pointer `field` (e.g. `/p75_m`).
fn field(report: &Value, method: &str, field: &str) -> f64 {
    report["methods"][method].pointer(field).and_then(Value::as_f64).unwrap_or_else(|| panic!("{method}{field} missing from the report"))
}

/// The share of landmarks inside the 2σ ellipse of a covariance `c` times the true one, percent:
/// NEES is then χ²(2)/c, inside 2σ when at most 4, i.e. 1 − exp(−2c) (86.5 % when calibrated).
fn inside_2sigma_pct(c: f64) -> f64 {
    100.0 * (1.0 - (-2.0 * c).exp())
}

/// The covariance of `method`'s smoothed walk on held-out real walks is within a factor of two
/// of calibrated: its 2σ share between `inside_2sigma_pct(0.5)` (63.2 %) and
/// `inside_2sigma_pct(2)` (98.2 %). Landmarks of one walk are not independent, so this is a
/// band on the calibration, not a χ² test (that one is `consistency.rs`'s).
fn within_a_factor_two_of_calibrated(report: &Value, method: &str, what: &str) {
    let inside = field(report, method, "/consistency/inside_2sigma_pct");
    let (lo, hi) = (inside_2sigma_pct(0.5), inside_2sigma_pct(2.0));
    assert!((lo..=hi).contains(&inside), "{what}: {method}'s smoothed walk has {inside:.1} % of landmarks inside 2σ, outside {lo:.1}-{hi:.1} %");
}

/// Checks every (pin, measured) pair, printing all of them, and fails naming each figure off
/// its pin.
pub(crate) fn check(measured: &[(&Pin, f64)]) {
    let mut off = Vec::new();
    for (pin, m) in measured {
        let ok = (m - pin.value).abs() <= pin.tol;
        println!("{} {}: {m:.3} (pinned {:.3} ± {:.3})", if ok { "ok " } else { "OFF" }, pin.figure, pin.value, pin.tol);
        if !ok {
            off.push(format!("{}: {m:.3}, pinned {:.3} ± {:.3}", pin.figure, pin.value, pin.tol));
        }
    }
    assert!(off.is_empty(), "figures off their pins (update the docs and the pin together if the change is meant):\n{}", off.join("\n"));
}

fn strings(files: &[PathBuf]) -> Vec<String> {
    files.iter().map(|f| f.display().to_string()).collect()
}


const HELD_OUT: [&str; 5] = ["Trial03", "Trial04", "Trial24", "Trial25", "Trial26"];
const TUNING: [&str; 5] = ["Trial01", "Trial02", "Trial21", "Trial22", "Trial23"];
/// `--protocol start-position --declination 4`, as the docs score the IPIN walks.
const START_POSITION: [&str; 4] = ["--protocol", "start-position", "--declination", "4"];
/// The scorings of the README's table: live, the trail 10 s after, the smoothed walk.
const SCORINGS: [&[&str]; 3] = [&["--live"], &["--shown-after", "10"], &["--smoothed"]];

/// README "How accurate", IPIN held-out routes, `pdr` and `fused`: live, trail 10 s after and
/// smoothed walk p75 under both protocols; `docs/accuracy.md`'s covariance figures of the
/// smoothed `fused` walk (1σ / 2σ shares and mean NEES).
#[test]
fn readme_held_out_ipin_pdr_and_fused() {
    const PINS: [[[Pin; 2]; 3]; 2] = [
        [
            [metres("README pdr live, start-pose", 8.332), metres("README fused live, start-pose", 5.081)],
            [metres("README pdr trail 10 s, start-pose", 8.007), metres("README fused trail 10 s, start-pose", 4.500)],
            [metres("README pdr smoothed, start-pose", 8.007), metres("README fused smoothed, start-pose", 4.490)],
        ],
        [
            [metres("README pdr live, start-position", 6.272), metres("README fused live, start-position", 6.405)],
            [metres("README pdr trail 10 s, start-position", 6.097), metres("README fused trail 10 s, start-position", 5.374)],
            [metres("README pdr smoothed, start-position", 6.098), metres("README fused smoothed, start-position", 4.678)],
        ],
    ];
    const COVARIANCE: [[Pin; 3]; 2] = [
        [share("accuracy.md fused smoothed inside 1σ, start-pose, %", 40.5), share("accuracy.md fused smoothed inside 2σ, start-pose, %", 92.6), ratio("accuracy.md fused smoothed mean NEES, start-pose", 1.92)],
        [share("accuracy.md fused smoothed inside 1σ, start-position, %", 29.1), share("accuracy.md fused smoothed inside 2σ, start-position, %", 93.0), ratio("accuracy.md fused smoothed mean NEES, start-position", 2.21)],
    ];
    let Some(d) = shared::shared_data() else { return };
    let files = strings(&shared::ipin_routes(&d, &HELD_OUT));
    let mut measured = Vec::new();
    for (p, protocol) in [&[][..], &START_POSITION[..]].into_iter().enumerate() {
        for (s, scoring) in SCORINGS.iter().enumerate() {
            let mut args: Vec<String> = ["eval", "--only", "pdr,fused"].map(String::from).to_vec();
            args.extend(files.iter().cloned());
            args.extend(protocol.iter().chain(scoring.iter()).map(|a| a.to_string()));
            let r = inav_json(&args);
            measured.push((&PINS[p][s][0], field(&r, "pdr", "/p75_m")));
            measured.push((&PINS[p][s][1], field(&r, "fused", "/p75_m")));
            if s == 2 {
                let c = &COVARIANCE[p];
                measured.push((&c[0], field(&r, "fused", "/consistency/inside_1sigma_pct")));
                measured.push((&c[1], field(&r, "fused", "/consistency/inside_2sigma_pct")));
                measured.push((&c[2], field(&r, "fused", "/consistency/mean_nees")));
                within_a_factor_two_of_calibrated(&r, "fused", if p == 0 { "start-pose" } else { "start-position" });
            }
        }
    }
    check(&measured);
}

/// README "How accurate", IPIN held-out routes, `fused-dl` with the cross-validation fold
/// models of the shipped model's recipe (both buildings, the speed warp) that never saw each
/// route (`models/folds/both-warp-seed1/both-b3..b5-velocity-speed`, scored by `inav
/// experiment` as `fused-dl-speed`); and the trail 10 s after within 1.2× the smoothed walk (issue 30:
/// measured 1.00× start-pose, 1.17× start-position).
#[test]
fn readme_held_out_ipin_fused_dl_with_the_fold_models() {
    const PINS: [[Pin; 3]; 2] = [
        [metres("README fused-dl live, start-pose", 3.624), metres("README fused-dl trail 10 s, start-pose", 3.009), metres("README fused-dl smoothed, start-pose", 3.022)],
        [metres("README fused-dl live, start-position", 4.825), metres("README fused-dl trail 10 s, start-position", 4.274), metres("README fused-dl smoothed, start-position", 3.643)],
    ];
    if shared::shared_data().is_none() {
        return;
    }
    let mut measured = Vec::new();
    for (p, protocol) in [&[][..], &START_POSITION[..]].into_iter().enumerate() {
        for (s, scoring) in SCORINGS.iter().enumerate() {
            let mut args: Vec<String> =
                ["experiment", "--split", "training/split.json", "--folds", "both-b3,both-b4,both-b5", "--models", "models/folds/both-warp-seed1", "--walks", &HELD_OUT.join(","), "--only", "fused-dl-speed"].map(String::from).to_vec();
            args.extend(protocol.iter().chain(scoring.iter()).map(|a| a.to_string()));
            let r = inav_json(&args);
            measured.push((&PINS[p][s], field(&r, "fused-dl-speed", "/p75_m")));
            if s == 2 {
                within_a_factor_two_of_calibrated(&r, "fused-dl-speed", if p == 0 { "start-pose" } else { "start-position" });
            }
        }
        // Issue 30's goal, a bound of its own: the trail 10 s after within 1.2× the smoothed walk.
        let (trail, smoothed) = (measured[3 * p + 1].1, measured[3 * p + 2].1);
        assert!(trail <= 1.2 * smoothed, "protocol {p}: fused-dl trail 10 s {trail:.3} m against smoothed {smoothed:.3} m");
    }
    check(&measured);
}

/// `docs/accuracy.md`'s summary: `pdr` on all 40 IPIN walks under both protocols, and
/// `dl-velocity` with the five fold models (each route scored by the model that never saw it):
/// p75, the distance ratio's median and the mean per-walk distance error.
#[test]
fn accuracy_all_forty_ipin_walks() {
    const PDR: [Pin; 2] = [metres("accuracy.md pdr, 40 walks, start-pose", 7.682), metres("accuracy.md pdr, 40 walks, start-position", 6.634)];
    const DL: [Pin; 2] = [metres("accuracy.md dl-velocity (5 folds), start-pose", 7.466), metres("accuracy.md dl-velocity (5 folds), start-position", 6.025)];
    const DISTANCE: [Pin; 2] = [ratio("accuracy.md dl-velocity distance ratio p50", 0.986), share("accuracy.md dl-velocity mean per-walk distance error, %", 6.97)];
    let Some(d) = shared::shared_data() else { return };
    let files = strings(&shared::ipin_trials(&d));
    let mut measured = Vec::new();
    for (p, protocol) in [&[][..], &START_POSITION[..]].into_iter().enumerate() {
        let mut args: Vec<String> = ["eval", "--only", "pdr"].map(String::from).to_vec();
        args.extend(files.iter().cloned());
        args.extend(protocol.iter().map(|a| a.to_string()));
        measured.push((&PDR[p], field(&inav_json(&args), "pdr", "/p75_m")));
        let mut args: Vec<String> = ["experiment", "--split", "training/split.json", "--folds", "b1,b2,b3,b4,b5", "--models", "models/folds", "--only", "dl-velocity-speed"].map(String::from).to_vec();
        args.extend(protocol.iter().map(|a| a.to_string()));
        let r = inav_json(&args);
        measured.push((&DL[p], field(&r, "dl-velocity-speed", "/p75_m")));
        if p == 0 {
            measured.push((&DISTANCE[0], field(&r, "dl-velocity-speed", "/distance/p50_ratio")));
            measured.push((&DISTANCE[1], field(&r, "dl-velocity-speed", "/distance/mean_abs_error_pct")));
        }
    }
    check(&measured);
}

/// `docs/accuracy.md`'s summary table: on the held-out routes under start-position, `pdr` with
/// its step length calibrated on the tuning routes (`pdr-fixed`) and the same step with the
/// phone's own heading (`pdr-phone-ahrs --step-length 0.6248`).
#[test]
fn accuracy_calibrated_step_length_on_the_held_out_routes() {
    const PINS: [Pin; 2] = [metres("accuracy.md pdr-fixed, held out, start-position", 5.611), metres("accuracy.md pdr-phone-ahrs at K, held out, start-position", 6.498)];
    let Some(d) = shared::shared_data() else { return };
    let held = strings(&shared::ipin_routes(&d, &HELD_OUT));
    let mut args: Vec<String> = ["eval", "--stride", "fixed", "--only", "pdr-fixed"].map(String::from).to_vec();
    args.extend(held.iter().cloned());
    args.push("--calibrate-on".into());
    args.extend(strings(&shared::ipin_routes(&d, &TUNING)));
    args.extend(START_POSITION.map(String::from));
    let fixed = field(&inav_json(&args), "pdr-fixed", "/p75_m");
    let mut args: Vec<String> = ["eval", "--step-length", "0.6248", "--only", "pdr-phone-ahrs"].map(String::from).to_vec();
    args.extend(held.iter().cloned());
    args.extend(START_POSITION.map(String::from));
    let phone = field(&inav_json(&args), "pdr-phone-ahrs", "/p75_m");
    check(&[(&PINS[0], fixed), (&PINS[1], phone)]);
}

/// README "How accurate", the mall (ms-indoor site1 F1-F4, 414 walks nothing tuned on; floor
/// B1 chose the default): live p75 under start-pose. `fused-dl` with the fold models of the
/// shipped model's recipe that never saw F1-F4 (`models/folds/both-warp-seed1`, both-b3..b5 pooled:
/// the shipped model trained on these floors).
#[test]
fn readme_mall_live() {
    const PINS: [(&str, Pin); 3] = [("pdr", metres("README mall pdr live", 7.399)), ("fused", metres("README mall fused live", 7.091)), ("pdr-imu", metres("README mall pdr-imu live", 6.443))];
    const FUSED_DL: Pin = metres("README mall fused-dl live (fold models)", 6.870);
    let Some(d) = shared::shared_data() else { return };
    let mut args: Vec<String> = ["eval", "--live", "--only", "pdr,fused,pdr-imu"].map(String::from).to_vec();
    args.extend(strings(&mall_walks(&d)));
    let r = inav_json(&args);
    let mut measured: Vec<(&Pin, f64)> = PINS.iter().map(|(m, pin)| (pin, field(&r, m, "/p75_m"))).collect();
    let args: Vec<String> = ["experiment", "--split", "training/split.json", "--folds", "both-b3,both-b4,both-b5", "--models", "models/folds/both-warp-seed1", "--walks", "site1/F", "--only", "fused-dl-speed", "--live"].map(String::from).to_vec();
    measured.push((&FUSED_DL, field(&inav_json(&args), "fused-dl-speed", "/p75_m")));
    check(&measured);
}

/// The mall's report floors' walks, sorted.
fn mall_walks(d: &Path) -> Vec<PathBuf> {
    let files = shared::mall_walks(d, &["F1", "F2", "F3", "F4"]);
    assert_eq!(files.len(), 414, "F1-F4 walks");
    files
}

/// README "With a floor plan": on the mall's F1-F4 under start-position (declination −5.6°, the
/// World Magnetic Model's), the default with a plan (`map-gyro`) live and smoothed p75 and the
/// best map-free method's live p75 (`pdr` there).
#[test]
fn readme_mall_on_its_plan() {
    const PINS: [Pin; 3] = [metres("README map-gyro live", 3.564), metres("README map-gyro smoothed", 3.509), metres("README best map-free (pdr) live, start-position", 6.070)];
    let Some(d) = shared::shared_data() else { return };
    let walks = strings(&mall_walks(&d));
    let run = |scoring: &str, only: &str| {
        let mut args: Vec<String> = ["eval", "--map", "auto", "--protocol", "start-position", "--declination", "-5.6", scoring, "--only", only].map(String::from).to_vec();
        args.extend(walks.iter().cloned());
        inav_json(&args)
    };
    let (live, smoothed) = (run("--live", "map-gyro,pdr"), run("--smoothed", "map-gyro"));
    check(&[(&PINS[0], field(&live, "map-gyro", "/p75_m")), (&PINS[1], field(&smoothed, "map-gyro", "/p75_m")), (&PINS[2], field(&live, "pdr", "/p75_m"))]);
}

/// `docs/learned.md`'s `dl-velocity` distance rows: for each run (the `inav experiment`
/// arguments after `--split`, and as measured: p75 m, distance ratio p50, mean per-walk distance
/// error %), the three figures against their pins, named `names`.
fn check_dl_velocity_runs(names: [&'static str; 3], runs: &[(Vec<String>, f64, f64, f64)]) {
    let pins: Vec<[Pin; 3]> = runs.iter().map(|&(_, p75, r, e)| [metres(names[0], p75), ratio(names[1], r), share(names[2], e)]).collect();
    let mut measured = Vec::new();
    for ((rest, ..), pin) in runs.iter().zip(&pins) {
        let mut args: Vec<String> = ["experiment", "--split", "training/split.json", "--only", "dl-velocity-speed"].map(String::from).to_vec();
        args.extend(rest.iter().cloned());
        let r = inav_json(&args);
        measured.push((&pin[0], field(&r, "dl-velocity-speed", "/p75_m")));
        measured.push((&pin[1], field(&r, "dl-velocity-speed", "/distance/p50_ratio")));
        measured.push((&pin[2], field(&r, "dl-velocity-speed", "/distance/mean_abs_error_pct")));
    }
    check(&measured);
}

/// `docs/learned.md`, "Both buildings": the `dl-velocity` models trained on a route fold's IPIN
/// walks and the mall's tuning floor B1 (`models/folds/both-seed1`, one seed), on the IPIN routes
/// of the three folds pooled and on the mall's report floors F1-F4 with each fold's model,
/// start-pose: p75, distance ratio p50 and mean per-walk distance error.
#[test]
fn learned_both_buildings_one_seed() {
    // (folds, walks, p75 m, ratio, error %), as measured.
    const MEASURED: [(&str, &str, f64, f64, f64); 4] = [
        ("both-b3,both-b4,both-b5", "Trial", 7.033, 1.001, 4.81),
        ("both-b3", "site1/F", 7.184, 0.992, 8.02),
        ("both-b4", "site1/F", 7.320, 0.984, 8.76),
        ("both-b5", "site1/F", 7.174, 0.988, 7.71),
    ];
    let Some(_) = shared::shared_data() else { return };
    let runs: Vec<_> = MEASURED.iter().map(|&(folds, walks, p, r, e)| (["--folds", folds, "--walks", walks, "--models", "models/folds/both-seed1"].map(String::from).to_vec(), p, r, e)).collect();
    const NAMES: [&str; 3] = ["learned.md both buildings, dl-velocity p75", "learned.md both buildings, distance ratio p50", "learned.md both buildings, mean per-walk distance error, %"];
    check_dl_velocity_runs(NAMES, &runs);
}

/// `docs/learned.md`, "Leave one building out": the `dl-velocity` fold models of each seed
/// (`models/folds/lobo-seedN`) on the building they never saw, start-pose: p75, distance ratio
/// p50 and mean per-walk distance error. (The `fused-dl-speed` rows of that table are not
/// pinned: each would double the replays.)
#[test]
fn learned_leave_one_building_out_three_seeds() {
    // (seed, fold, p75 m, ratio, error %), as measured.
    const MEASURED: [(u32, &str, f64, f64, f64); 6] = [
        (1, "lobo-mall", 10.950, 0.805, 20.35),
        (1, "lobo-ipin", 8.522, 1.058, 10.65),
        (2, "lobo-mall", 9.825, 0.844, 17.51),
        (2, "lobo-ipin", 7.583, 1.085, 11.24),
        (3, "lobo-mall", 9.042, 0.872, 15.96),
        (3, "lobo-ipin", 9.221, 1.233, 23.62),
    ];
    let Some(_) = shared::shared_data() else { return };
    let runs: Vec<_> = MEASURED.iter().map(|&(seed, fold, p, r, e)| (vec!["--folds".to_string(), fold.to_string(), "--models".to_string(), format!("models/folds/lobo-seed{seed}")], p, r, e)).collect();
    const NAMES: [&str; 3] = ["learned.md leave one building out, dl-velocity p75", "learned.md leave one building out, distance ratio p50", "learned.md leave one building out, mean per-walk distance error, %"];
    check_dl_velocity_runs(NAMES, &runs);
}
