//! The fused filter's vertical gyro-bias estimate against Android's own, on ms-indoor walks fed the
//! raw rates of `TYPE_GYROSCOPE_UNCALIBRATED` (docs/fused.md, issue 10).
//!
//! Android's estimate (the record's `bx by bz`) is projected on the vertical as the filter's
//! state is defined (the rate about "up" in the device frame, up = the accelerometer's direction
//! low-passed over 1 s) and averaged over the walk; the filter's estimate is its state at the end
//! of the walk. The same walks fed the calibrated `TYPE_GYROSCOPE` are the control: there the
//! filter should find about 0.
//! `cargo run --release -p inertial-nav-research --bin gyro_bias -- ../shared/data/ms-indoor/site1/*/*.txt.gz`
use inertial_nav::eval::stats::percentile_sorted;
use inertial_nav::io::{msindoor, read_log, ReaderSettings};
use inertial_nav::nav::{FusedSettings, NavSettings, Navigate, Navigator};

fn end_bias(rec: &inertial_nav::sample::Recording, settings: FusedSettings) -> Option<(f64, f64, u64)> {
    let mut nav = Navigator::new(&NavSettings::Fused(settings)).ok()?;
    for s in &rec.samples {
        let _ = nav.push(s);
    }
    let d = nav.fused()?.fused_diagnostics();
    Some((d.bias_dps, d.bias_sd_dps, d.zaru_updates))
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { percentile_sorted(v, p) }
}

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        eprintln!("usage: gyro_bias FILE.txt.gz ...");
        std::process::exit(2);
    }
    let raw_reader = ReaderSettings { raw_gyro: true, ..Default::default() };
    let (mut android, mut err, mut z, mut control, mut sd) = (vec![], vec![], vec![], vec![], vec![]);
    let mut with_zaru = 0;
    for f in &files {
        let Ok(bytes) = std::fs::read(f) else { continue };
        let (Ok(raw), Ok(cal), Ok(bias)) = (read_log(&bytes, &raw_reader), read_log(&bytes, &ReaderSettings::default()), msindoor::android_gyro_bias(&bytes)) else {
            continue;
        };
        let Some(a) = msindoor::android_vertical_bias_rps(&raw, &bias).map(f64::to_degrees) else { continue };
        let (Some((b, s, zaru)), Some((b_cal, _, _))) = (end_bias(&raw, FusedSettings::default()), end_bias(&cal, FusedSettings::default())) else {
            continue;
        };
        android.push(a.abs());
        err.push((b - a).abs());
        z.push(((b - a) / s).abs());
        sd.push(s);
        control.push(b_cal.abs());
        with_zaru += usize::from(zaru > 0);
    }
    let n = android.len();
    let within = |k: f64| z.iter().filter(|v| **v <= k).count() as f64 / n.max(1) as f64 * 100.0;
    println!("walks: {n} of {} (with at least one zero-rate update: {with_zaru})", files.len());
    println!("| quantity (deg/s) | p50 | p75 | p90 |");
    println!("|---|---|---|---|");
    for (name, v) in [
        ("|Android's vertical bias|", &mut android),
        ("|filter − Android| (raw rates)", &mut err),
        ("filter's σ at the end (raw rates)", &mut sd),
        ("|filter| on the calibrated rates (control)", &mut control),
    ] {
        println!("| {name} | {:.4} | {:.4} | {:.4} |", pct(v, 50.0), pct(v, 75.0), pct(v, 90.0));
    }
    println!("filter − Android within 1σ: {:.0} %, within 2σ: {:.0} %", within(1.0), within(2.0));
}
