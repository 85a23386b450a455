//! The fused filter's settings swept on one part of the IPIN split (routes 01, 02, 21, 22, 23
//! tune; 03, 04, 24, 25, 26 are held out), both protocols, landmark p75 and heading p75:
//! `cargo run --release -p inertial-nav-research --bin fused_tune -- [tune|test] [all|browser]`.
//! Each setting from the environment, comma-separated values swept one at a time against the
//! defaults: `MAG_NOISE` (°), `MAG_INTERVAL` (s), `HEADING_RW` (°/√s), `STEP_HEADING_SD` (°),
//! `STRAIGHT_SD` (°), `HDE_NOISE` (°), `STEP_LENGTH_SD`, `SCALE_SD` (relative), `MAG_AGREE` (blocks), `MAG_HEADING_SD`, `MAG_DIP_SD` (°), `MAG_NORM_SD` (relative), `HDE_CAPTURE` (°), `STRAIGHT_STEPS`, `HDE_MIN_STEPS`, `MAG_ERROR_SD` (°), `MAG_ERROR_LENGTH` (m); `STEP_LENGTH`
//! (m) for every run (default 0.7); `LIVE=1` scores the positions shown live (`inav eval --live`), `SMOOTHED=1` the smoothed walk.
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{build_report, evaluate_recording_scored, Method, Scoring};
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::live::{browser_view, BrowserView};
use inertial_nav::nav::{FusedSettings, NavSettings};

fn main() {
    let part = std::env::args().nth(1).unwrap_or_else(|| "tune".into());
    let browser = std::env::args().nth(2).is_some_and(|s| s == "browser");
    let routes = if part == "tune" { ["01", "02", "21", "22", "23"] } else { ["03", "04", "24", "25", "26"] };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/ipin2023");
    let mut recs = Vec::new();
    for r in routes {
        for k in 1..=4 {
            let f = dir.join(format!("IPIN2023_T3_TrainingTrial{r}_repetition0{k}.txt.gz"));
            let rec = read_log_file(&f, &ReaderSettings::default()).expect("log");
            recs.push((f.display().to_string(), if browser { browser_view(&rec, &BrowserView::default()) } else { rec }));
        }
    }
    let env = |k: &str| -> Vec<f64> { std::env::var(k).map(|v| v.split(',').map(|x| x.parse().expect("number")).collect()).unwrap_or_default() };
    let step = env("STEP_LENGTH").first().copied().unwrap_or(0.7);
    let scoring = if std::env::var("LIVE").is_ok_and(|v| v == "1") {
        Scoring::Live
    } else if std::env::var("SMOOTHED").is_ok_and(|v| v == "1") {
        Scoring::Smoothed
    } else {
        Scoring::Path
    };
    let mut grid: Vec<(String, FusedSettings)> = vec![("default".into(), FusedSettings::default())];
    let knobs: &[(&str, fn(&mut FusedSettings, f64))] = &[
        ("MAG_NOISE", |s, v| s.magnetometer.noise_deg = v),
        ("MAG_INTERVAL", |s, v| s.magnetometer.min_interval_s = v),
        ("HEADING_RW", |s, v| s.heading.random_walk_dps_sqrt_s = v),
        ("STEP_HEADING_SD", |s, v| s.heading.step_sd_deg = v),
        ("STRAIGHT_SD", |s, v| s.straight.sd_deg = v),
        ("HDE_NOISE", |s, v| s.straight.noise_deg = v),
        ("SCALE_SD", |s, v| s.scale.initial_sd = v),
        ("MAG_AGREE", |s, v| s.magnetometer.agree_blocks = v as usize),
        ("MAG_HEADING_SD", |s, v| s.magnetometer.heading_sd_deg = v),
        ("MAG_NORM_SD", |s, v| s.magnetometer.norm_sd = v),
        ("MAG_DIP_SD", |s, v| s.magnetometer.dip_sd_deg = v),
        ("HDE_CAPTURE", |s, v| s.straight.capture_deg = v),
        ("STRAIGHT_STEPS", |s, v| s.straight.steps = v as usize),
        ("HDE_MIN_STEPS", |s, v| s.straight.min_steps = v as usize),
        ("STEP_LENGTH_SD", |s, v| s.scale.step_sd = v),
        ("MAG_ERROR_SD", |s, v| s.field_error.sd_deg = v),
        ("MAG_ERROR_LENGTH", |s, v| s.field_error.length_m = v),
        ("BUILDING_AXIS_SD", |s, v| s.building_axis.sd_deg = v),
    ];
    for &(name, set) in knobs {
        for v in env(name) {
            let mut s = FusedSettings::default();
            set(&mut s, v);
            grid.push((format!("{name}={v}"), s));
        }
    }
    println!("part {part}, sensors {}, step length {step} m: landmark p75 m (heading p75°) [inside 1σ / 2σ], start-pose | start-position", if browser { "browser" } else { "all" });
    // AXIS=DEG: every run with the building's axis (FusedSettings::building_axis.azimuth_deg).
    let axis = env("AXIS").first().copied();
    for (name, mut s) in grid {
        s.handheld.stride.step_length_m = step;
        s.building_axis.azimuth_deg = axis.or(s.building_axis.azimuth_deg);
        let methods = [Method { name: "fused", settings: NavSettings::Fused(s), model: None }];
        let mut line = format!("{name:24}");
        for proto in [Protocol::StartPose, Protocol::StartPosition { declination_rad: 4f64.to_radians() }] {
            let trials = recs.iter().map(|(f, rec)| (f.clone(), evaluate_recording_scored(rec, &methods, proto, scoring))).collect();
            let report = build_report(proto.name(), trials, Vec::new(), Vec::new());
            let m = &report.methods["fused"];
            let c = m.consistency.map_or(String::new(), |c| format!(" [{:.0}/{:.0} %]", c.inside_1sigma_pct, c.inside_2sigma_pct));
            line += &format!(" | {:.2} ({:.1}°){c}", m.landmarks.p75_m, m.heading_error_deg.map_or(f64::NAN, |h| h.p75));
        }
        println!("{line}");
    }
}
