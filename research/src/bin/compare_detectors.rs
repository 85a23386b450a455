//! Thesis vs windowed step detector inside the handheld pipeline on IPIN logs: the fixed step
//! length is calibrated per detector on the tuning routes (01, 02, 21-23) and both are scored on
//! the held-out routes (03, 04, 24-26), protocol start-position (declination +4°).
//! `cargo run --release -p inertial-nav-research --bin compare_detectors -- ../shared/data/ipin2023`
use inertial_nav::eval::distance::{path_length_m, walked_m};
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{build_report, evaluate_recording_with, Method};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::nav::{HandheldSettings, NavSettings, Replay};
use inertial_nav::steps::StepMethod;

fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "../shared/data/ipin2023".into());
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let tuning = |f: &std::path::Path| ["Trial01_", "Trial02_", "Trial21_", "Trial22_", "Trial23_"].iter().any(|r| f.to_string_lossy().contains(r));
    let recs: Vec<_> = files.iter().map(|f| (tuning(f), f.display().to_string(), read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap())).collect();
    for (name, method) in [("thesis", StepMethod::Thesis), ("windowed", StepMethod::Windowed), ("auto", StepMethod::Auto)] {
        let mut s = HandheldSettings { step_method: method, ..Default::default() };
        // K: total true path over total walked distance on the tuning routes.
        let (mut est, mut truth) = (0.0, 0.0);
        for (_, _, r) in recs.iter().filter(|r| r.0) {
            let l = r.landmarks();
            let rep = Replay::run(r, &NavSettings::Handheld(s)).expect("default settings");
            est += walked_m(&rep, l[0].t_s, l[l.len() - 1].t_s);
            truth += path_length_m(&l).unwrap();
        }
        s.stride.step_length_m *= truth / est;
        let m = [Method { name: "x", settings: NavSettings::Handheld(s), model: None }];
        let proto = Protocol::StartPosition { declination_rad: 4f64.to_radians() };
        let trials = recs.iter().filter(|r| !r.0).map(|(_, f, r)| (f.clone(), evaluate_recording_with(r, &m, proto))).collect();
        let rep = build_report(proto.name(), trials, Vec::new(), Vec::new());
        let r = &rep.methods["x"].landmarks;
        println!("{name}: K {:.4} m | held-out start-position p50 {:.2} p75 {:.2} p90 {:.2} mean {:.2}", s.stride.step_length_m, r.p50_m, r.p75_m, r.p90_m, r.mean_m);
    }
}
