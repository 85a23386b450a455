//! The motion-capture trials grouped by how the foot moves, each group scored on its own
//! (docs/foot.md). Groups, from the Vicon truth alone: `vertical` when the foot's height spans
//! more than 0.4 m (1st to 99th percentile: stairs); otherwise by the median horizontal foot
//! speed while moving (0.25 s chords faster than 0.2 m/s): `slow` under 1.0 m/s, `brisk`
//! 1.0-1.6 m/s, `fast` (running) from 1.6 m/s. Split part from `training/foot_split.json`.
//! `cargo run --release -p inertial-nav-research --bin foot_groups -- [tune|test|all] [../shared/data]`
use inertial_nav::eval::foot_trials::{foot_methods, protocol_for, read_foot_log};
use inertial_nav::eval::foot_truth::{score, FootScoreStats, FootTruth};
use inertial_nav::eval::stats::percentile_sorted;
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot_log::track_log;
use std::collections::BTreeMap;

fn group(truth: &inertial_nav::io::pyshoe::MocapTruth) -> &'static str {
    let mut z: Vec<f64> = truth.position_m.iter().map(|p| p.z).collect();
    z.sort_by(f64::total_cmp);
    if percentile_sorted(&z, 99.0) - percentile_sorted(&z, 1.0) > 0.4 {
        return "vertical";
    }
    let mut v = Vec::new();
    let mut j = 0;
    for i in 0..truth.t_s.len() {
        while truth.t_s[i] - truth.t_s[j] > 0.25 {
            j += 1;
        }
        let dt = truth.t_s[i] - truth.t_s[j];
        if dt >= 0.2 {
            let s = (truth.position_m[i] - truth.position_m[j]).xy().norm() / dt;
            if s > 0.2 {
                v.push(s);
            }
        }
    }
    v.sort_by(f64::total_cmp);
    match percentile_sorted(&v, 50.0) {
        s if s.is_nan() || s < 1.0 => "slow",
        s if s < 1.6 => "brisk",
        _ => "fast",
    }
}

fn main() {
    let part = std::env::args().nth(1).unwrap_or_else(|| "test".into());
    let root = std::env::args().nth(2).unwrap_or_else(|| "../shared/data".into());
    let split: serde_json::Value = serde_json::from_str(&std::fs::read_to_string("training/foot_split.json").expect("split")).expect("JSON");
    let names: Vec<&str> = match part.as_str() {
        "all" => ["tune", "test"].iter().flat_map(|p| split["mocap"][p].as_array().expect("part")).filter_map(|n| n.as_str()).collect(),
        p => split["mocap"][p].as_array().expect("part").iter().filter_map(|n| n.as_str()).collect(),
    };
    let mut groups: BTreeMap<&str, Vec<(String, FootTruth, inertial_nav::sample::Recording)>> = BTreeMap::new();
    for n in names {
        let path = format!("{root}/foot-vicon/{n}.csv.gz");
        let (rec, truth) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
        let truth = truth.expect("truth");
        let FootTruth::Mocap { truth: m, .. } = &truth else { continue };
        groups.entry(group(m)).or_default().push((n.to_string(), truth, rec));
    }
    println!("part {part}: error at every stance after the first, m (p50 p75 p90); strides missed/extra of the listed");
    for (g, logs) in &groups {
        let names: Vec<&str> = logs.iter().map(|l| l.0.as_str()).collect();
        println!("\n{g} ({} trials: {})", logs.len(), names.join(", "));
        for (method, settings) in foot_methods() {
            let scores: Vec<_> = logs.iter().filter_map(|(_, t, r)| score(&track_log(r, &settings).ok()?, t, protocol_for(t)).ok()).collect();
            let s = FootScoreStats::pool(&scores);
            let e = s.error_m.map_or("-".into(), |e| format!("{:.2} {:.2} {:.2}", e.p50_m, e.p75_m, e.p90_m));
            println!("  {method:<13} {e}  strides {}/{} of {}", s.missed, s.extra, s.true_strides);
        }
    }
}
