//! How much a walk's path depends on the browser's event clock: every IPIN walk's 60-s segment
//! (55-115 s) replayed as a browser would deliver it ([`browser_view`]: 60 Hz, rounded, no
//! magnetometer) at four phases of the 16.7 ms event clock, against phase 0 (what
//! `inav replay --sensors browser` runs). The spread bounds how far the live page, which sees
//! the walk on its own clock, can be from `inav replay` of the log (tests/browser/live.test.mjs).
//!
//! `cargo run --release -p inertial-nav-research --bin browser_view [FROM_S TO_S]`
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::live::{browser_view, BrowserView};
use inertial_nav::nav::{NavSettings, Navigate, Replay};

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (from, to) = (args.first().copied().unwrap_or(55.0), args.get(1).copied().unwrap_or(115.0));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/ipin2023");
    let mut files: Vec<_> = std::fs::read_dir(&dir).expect("../shared/data/ipin2023").filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.to_string_lossy().ends_with(".txt.gz")).collect();
    files.sort();
    let (mut steps_rel, mut dist_rel, mut end_rel) = (Vec::new(), Vec::new(), Vec::new());
    for f in &files {
        let mut rec = read_log_file(f, &ReaderSettings::default()).unwrap();
        rec.samples.retain(|s| s.t_s() >= from && s.t_s() <= to);
        let run = |phase_s: f64| {
            let v = browser_view(&rec, &BrowserView { phase_s, ..Default::default() });
            let r = Replay::run(&v, &NavSettings::default()).unwrap();
            let s = r.navigator.state();
            (s.steps as f64, s.distance_m, s.x_m, s.y_m)
        };
        let base = run(0.0);
        if base.1 < 10.0 {
            continue;
        }
        let mut worst = (0.0f64, 0.0f64);
        for phase_ms in [4.0, 8.0, 12.0, 16.0] {
            let p = run(phase_ms / 1000.0);
            worst = (worst.0.max((p.0 - base.0).abs() / base.0), worst.1.max((p.2 - base.2).hypot(p.3 - base.3) / base.1));
            steps_rel.push((p.0 - base.0).abs() / base.0);
            dist_rel.push((p.1 - base.1).abs() / base.1);
            end_rel.push((p.2 - base.2).hypot(p.3 - base.3) / base.1);
        }
        if std::env::var_os("VERBOSE").is_some() {
            println!("{}: {} steps, worst phase: steps {:.1} %, end {:.1} % of distance", f.file_name().unwrap().to_string_lossy(), base.0, 100.0 * worst.0, 100.0 * worst.1);
        }
    }
    let pct = |v: &mut Vec<f64>, q: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * q).round() as usize]
    };
    println!("{} walks × 4 phases, segment {from}-{to} s (relative to phase 0):", files.len());
    println!("| | p50 | p95 | max |\n|---|---|---|---|");
    for (name, v) in [("steps", &mut steps_rel), ("distance", &mut dist_rel), ("end / distance", &mut end_rel)] {
        println!("| {name} | {:.1} % | {:.1} % | {:.1} % |", 100.0 * pct(v, 0.5), 100.0 * pct(v, 0.95), 100.0 * pct(v, 1.0));
    }
}
