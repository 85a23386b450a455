//! The foot-mounted defaults' sweep on the committed split (`training/foot_split.json`): the
//! SHOE detector with fixed thresholds, and with the adaptive threshold over its fraction,
//! window and horizon, scored on one part of the split (`tune` to choose, `test` to report what the choice
//! does on held-out walks), for footprints (`foot-gcp`: p75 error beyond 5 m as % of the distance
//! walked, strides missed/extra) and motion capture (`foot-vicon`: p75 error, m).
//! `cargo run --release -p inertial-nav-research --bin foot_tune -- [tune|test] [../shared/data]`
//!
//! The grid: `FRACTIONS`, `WINDOWS`, `HORIZONS` (comma-separated). Each other setting, for every
//! grid point: `HDE=strides,tolerance°,capture°,σ°`, `EROSION` (samples), `MIN_SWING` (s),
//! `GYRO_DELAY` (s, every log), `SIGMA_ZUPT` (m/s), `ZUPT_MAX_SPEED` (m/s), `ZUPT_CONFIRM` (s),
//! `ZARU_MIN_STANCE` (s), `CONSIDER_GYRO_BIAS` (set: the gyroscope bias held in walking stances); `PER_WALK` prints each footprint walk's p75.
use inertial_nav::eval::foot_trials::{protocol_for, read_foot_log};
use inertial_nav::eval::foot_truth::{score, FootScoreStats, FootTruth};
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot_log::track_log;
use inertial_nav::nav::foot_tracker::FootSettings;
use inertial_nav::sample::Recording;

fn main() {
    let part = std::env::args().nth(1).unwrap_or_else(|| "tune".into());
    let root = std::env::args().nth(2).unwrap_or_else(|| "../shared/data".into());
    let split: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../training/foot_split.json")).expect("training/foot_split.json")).expect("split JSON");
    let load = |kind: &str| -> Vec<(Recording, FootTruth)> {
        let data = split[kind]["data"].as_str().expect("data");
        split[kind][&part]
            .as_array()
            .expect("part")
            .iter()
            .map(|n| {
                let path = format!("{root}/{data}/{}.csv.gz", n.as_str().expect("name"));
                let (rec, truth) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
                (rec, truth.expect("truth"))
            })
            .collect()
    };
    let sets = [("footprints", load("footprints")), ("mocap", load("mocap"))];
    let eval = |s: &FootSettings| -> Vec<FootScoreStats> {
        sets.iter()
            .map(|(_, logs)| {
                let scores: Vec<_> = logs
                    .iter()
                    .filter_map(|(rec, truth)| score(&track_log(rec, s).ok()?, truth, protocol_for(truth)).ok())
                    .collect();
                if std::env::var("PER_WALK").is_ok() && matches!(logs.first(), Some((_, FootTruth::Footprints(_)))) {
                    // Each walk's p75, % of distance, in the split's order.
                    let p: Vec<String> = scores
                        .iter()
                        .map(|x| FootScoreStats::pool(std::slice::from_ref(x)).error_pct.map_or("-".into(), |e| format!("{:.2}", e.p75_m)))
                        .collect();
                    println!("per walk p75 %: {}", p.join(" "));
                }
                FootScoreStats::pool(&scores)
            })
            .collect()
    };
    println!("part {part}: footprints {} walks, mocap {} trials; eskf (the default method)", sets[0].1.len(), sets[1].1.len());
    println!("threshold window accel_noise | footprints p50% p75% p90% missed extra of | mocap p50 p75 p90 m missed extra of");
    // (adaptive, fraction or fixed threshold, window, horizon s)
    let mut grid: Vec<(bool, f64, usize, f64)> = Vec::new();
    for gamma in [3e4, 1e5, 3e5] {
        grid.push((false, gamma, 5, 2.5));
    }
    let fractions: Vec<f64> = std::env::var("FRACTIONS").map(|v| v.split(',').map(|x| x.parse().expect("number")).collect()).unwrap_or_else(|_| vec![0.2, 0.25, 0.3, 0.35, 0.4, 0.45]);
    let horizons: Vec<f64> = std::env::var("HORIZONS").map(|v| v.split(',').map(|x| x.parse().expect("number")).collect()).unwrap_or_else(|_| vec![1.0, 1.5, 2.5]);
    let windows: Vec<usize> = std::env::var("WINDOWS").map(|v| v.split(',').map(|x| x.parse().expect("number")).collect()).unwrap_or_else(|_| vec![3, 5, 8]);
    for &fraction in &fractions {
        for &window in &windows {
            for &horizon in &horizons {
                grid.push((true, fraction, window, horizon));
            }
        }
    }
    println!("adaptive fraction|threshold window horizon_s | footprints p50% p75% p90% missed extra of | mocap p50 p75 p90 m missed extra of");
    for (adaptive, v, window, horizon) in grid {
        let mut s = FootSettings::default();
        s.detector.adaptive = adaptive;
        if adaptive {
            s.detector.adaptive_fraction = v;
        } else {
            s.detector.shoe_threshold = v;
        }
        s.detector.window = window;
        s.detector.adaptive_horizon_s = horizon;
        if let Ok(v) = std::env::var("HDE") {
            // HDE=straight_strides,tolerance_deg,capture_deg,sigma_deg
            let p: Vec<f64> = v.split(',').map(|x| x.parse().expect("number")).collect();
            s.hde.enabled = true;
            s.hde.straight_strides = p[0] as usize;
            s.hde.straight_tolerance_rad = p[1].to_radians();
            s.hde.capture_rad = p[2].to_radians();
            s.hde.sigma_rad = p[3].to_radians();
        }
        if std::env::var("CONSIDER_GYRO_BIAS").is_ok() {
            s.eskf.walking_gyro_bias = false;
        }
        if let Ok(v) = std::env::var("ZARU_MIN_STANCE") {
            s.eskf.zaru_min_stance_s = v.parse().expect("number");
        }
        if let Ok(v) = std::env::var("EROSION") {
            s.zupt_erosion_samples = v.parse().expect("number");
        }
        if let Ok(v) = std::env::var("GYRO_DELAY") {
            // The gyroscope's delay, s, for every log (by default each sensor's known one).
            s.gyro_delay_s = Some(v.parse().expect("number"));
        }
        if let Ok(v) = std::env::var("SIGMA_ZUPT") {
            s.eskf.sigma_zupt_mps = v.parse().expect("number");
        }
        if let Ok(v) = std::env::var("ZUPT_MAX_SPEED") {
            s.zupt_max_speed_mps = v.parse().expect("number");
        }
        if let Ok(v) = std::env::var("ZUPT_CONFIRM") {
            s.zupt_confirm_s = v.parse().expect("number");
        }
        if let Ok(v) = std::env::var("MIN_SWING") {
            s.min_swing_s = v.parse().expect("number");
        }
        let r = eval(&s);
        let f = |x: &FootScoreStats, pct: bool| {
            let e = if pct { x.error_pct } else { x.error_m };
            e.map_or("-".to_string(), |e| format!("{:.2} {:.2} {:.2}", e.p50_m, e.p75_m, e.p90_m))
        };
        println!(
            "{adaptive} {v} {window} {horizon} | {} {} {} {} | {} {} {} {}",
            f(&r[0], true), r[0].missed, r[0].extra, r[0].true_strides,
            f(&r[1], false), r[1].missed, r[1].extra, r[1].true_strides
        );
    }
}
