//! Thesis vs windowed step detector inside the handheld pipeline on IPIN logs (start-pose).
//! `cargo run --release --example compare_detectors -- ../shared/data/ipin2023/*.txt.gz`
use inertial_nav::eval::report::{build_report, evaluate_recording, Method};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::pipeline::PipelineSettings;
use inertial_nav::steps::StepMethod;
fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    let recs: Vec<_> = files.iter().map(|f| read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap()).collect();
    for (name, method) in [("thesis", StepMethod::Thesis), ("windowed", StepMethod::Windowed)] {
        let mut s = PipelineSettings::default();
        s.step_method = method;
        let m = [Method { name: "x", settings: s }];
        let trials = recs.iter().zip(&files).map(|(r, f)| (f.clone(), evaluate_recording(r, &m))).collect();
        let rep = build_report("start-pose", trials);
        let r = &rep.methods["x"].landmarks;
        println!("{name}: p50 {:.2} p75 {:.2} p90 {:.2} mean {:.2}", r.p50_m, r.p75_m, r.p90_m, r.mean_m);
    }
}
