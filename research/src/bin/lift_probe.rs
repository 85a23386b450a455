//! The accelerometer's lift rides on a log, beside the barometer's height over each ride: what
//! `floor::LiftDetector` sees without a barometer (`docs/floors.md`).
//!   cargo run --release -p inertial-nav-research --bin lift_probe -- FILE... [--browser]
//! Per ride: the pulses' centroids, the speed, the height ridden, and the barometer's height
//! change from 3 s before the start to 3 s after the stop (the log's `PRES`, when it has them).
use inertial_nav::floor::{Altimeter, AltimeterSettings, LiftDetector, LiftSettings};
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::live::{browser_view, BrowserView};
use inertial_nav::sample::Sample;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let browser = args.iter().any(|a| a == "--browser");
    for f in args.iter().filter(|a| !a.starts_with("--")) {
        let rec = read_log_file(std::path::Path::new(f), &ReaderSettings::default()).expect("log");
        // The barometer's height, from the raw log.
        let mut alt = Altimeter::new(AltimeterSettings::default()).expect("settings");
        let heights: Vec<(f64, f64)> = rec.samples.iter().filter_map(|s| if let Sample::Pressure(p) = s { alt.update(p.t_s, p.pressure_hpa).ok().and_then(|h| h.height_m.map(|z| (h.t_s, z))) } else { None }).collect();
        let height_at = |t: f64| heights.iter().min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs())).map(|h| h.1);
        let rec = if browser { browser_view(&rec, &BrowserView::default()) } else { rec };
        let mut det = LiftDetector::new(LiftSettings::default()).expect("settings");
        println!("{f}{}", if browser { " (browser sensors)" } else { "" });
        for s in &rec.samples {
            if let Sample::Accel(a) = s {
                if let Some(r) = det.update(a.t_s, [a.accel_mps2.x, a.accel_mps2.y, a.accel_mps2.z]) {
                    let baro = height_at(r.end_s + 3.0).zip(height_at(r.start_s - 3.0)).map(|(b, a)| format!("{:+.2}", b - a)).unwrap_or_else(|| "-".into());
                    println!("  ride {:6.1}-{:6.1} s  speed {:+.2} m/s  height {:+.2} m  barometer {baro} m", r.start_s, r.end_s, r.speed_mps, r.dz_m);
                }
            }
        }
        println!("  {:?}", det.diagnostics());
    }
}
