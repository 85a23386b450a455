//! Tuning record for the attitude gate: tolerances compared on the tuning routes 01, 02, 21, 22, 23
//! only (`cargo run --release -p inertial-nav-research --bin tune_gate -- $(ls ../shared/data/ipin2023/*rial{01,02,21,22,23}_*)`).
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{build_report, evaluate_recording_with, Method};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::nav::{HandheldSettings, NavSettings};
fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    let recs: Vec<_> = files.iter().map(|f| read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap()).collect();
    for (nt, dt, at) in [(0.15, 8.0, 3.0), (0.25, 12.0, 3.0), (0.35, 20.0, 3.0), (0.5, 30.0, 3.0), (10.0, 90.0, 3.0)] {
        let mut s = HandheldSettings::default();
        s.gating.mag_norm_tolerance = nt;
        s.gating.mag_dip_tolerance_rad = f64::to_radians(dt);
        s.gating.accel_tolerance_mps2 = at;
        let m = [Method { name: "x", settings: NavSettings::Handheld(s), model: None }];
        for proto in [Protocol::StartPose, Protocol::StartPosition { declination_rad: 4f64.to_radians() }] {
        let trials = recs.iter().zip(&files).map(|(r, f)| (f.clone(), evaluate_recording_with(r, &m, proto))).collect();
        let rep = build_report(proto.name(), trials, Vec::new(), Vec::new());
        let r = &rep.methods["x"];
        print!("{:>14} ", proto.name());
        println!("norm {nt} dip {dt} acc {at}: p50 {:.2} p75 {:.2} p90 {:.2} | heading p50 {:.1} p90 {:.1} | phone {:.1}", r.landmarks.p50_m, r.landmarks.p75_m, r.landmarks.p90_m, r.heading_error_deg.unwrap().p50, r.heading_error_deg.unwrap().p90, r.phone_heading_rms_deg.unwrap());
        }
    }
}
