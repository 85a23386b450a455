//! `inav foot`: foot-mounted IMU dead reckoning over a log, with loop-closure metrics.
use crate::args::RateArg;
use crate::load::load;
use crate::output::{json, write_trajectory_svg};
use clap::{Args, ValueEnum};
use inertial_nav::eval::foot_trials::summarize;
use inertial_nav::foot::DetectorKind;
use inertial_nav::nav::foot_log::track_log;
use inertial_nav::nav::foot_tracker::{FootMethod, FootSettings};
use inertial_nav::svg::TrajectoryFigure;
use std::path::PathBuf;

/// Arguments of `inav foot`.
#[derive(Args)]
pub struct FootArgs {
    /// Log file (x-io CSV, or any log with accelerometer and gyroscope).
    file: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// Integration method.
    #[arg(long, value_enum, default_value_t = Method::Eskf)]
    method: Method,
    /// `--rate`.
    #[command(flatten)]
    rate: RateArg,
    /// Write the horizontal trajectory as SVG.
    #[arg(long, value_name = "OUT.svg")]
    svg: Option<PathBuf>,
    /// Stance detector.
    #[arg(long, value_enum, default_value_t = Detector::Shoe)]
    detector: Detector,
    /// SHOE detector threshold (default: the library's); with the adaptive threshold, its
    /// starting value.
    #[arg(long, value_name = "GAMMA")]
    shoe_threshold: Option<f64>,
    /// Keep the SHOE threshold fixed (OpenShoe's detector) instead of following the gait.
    #[arg(long)]
    fixed_threshold: bool,
    /// Kalman filter without the zero-angular-rate updates when standing still (the plain
    /// OpenShoe filter).
    #[arg(long)]
    no_zaru: bool,
    /// Kalman filter without heuristic drift elimination (straight strides pulled toward the
    /// walk's dominant directions).
    #[arg(long)]
    no_hde: bool,
    /// The gyroscope's measuring range, ±rad/s: clipped rates are rebuilt (default: the log's
    /// sensor's where known, the LORD's 500 °/s; otherwise none).
    #[arg(long, value_name = "RAD_S")]
    gyro_range: Option<f64>,
    /// How much later the gyroscope reports a motion than the accelerometer, s (default: the
    /// log's sensor's where known, the LORD's 0.01; otherwise 0).
    #[arg(long, value_name = "S")]
    gyro_delay: Option<f64>,
}

// The value enums' variants have no doc comments: clap would print them as per-value help and
// change the `--help` layout.

/// `--method`: `zupt` (strapdown, velocity reset to zero in stance), `eskf` (zero-velocity-aided
/// error-state Kalman filter) or `eskf-smooth` (the filter with a backward RTS pass).
#[derive(Clone, Copy, ValueEnum)]
enum Method {
    Zupt,
    Eskf,
    EskfSmooth,
}

/// `--detector`: `shoe` (SHOE / GLRT) or `magnitude` (specific-force magnitude near g plus
/// gyroscope energy).
#[derive(Clone, Copy, ValueEnum)]
enum Detector {
    Shoe,
    Magnitude,
}

/// Runs `inav foot`.
pub fn run(a: FootArgs) -> Result<(), String> {
    let rec = load(&a.file, a.rate.hz).map_err(|e| e.to_string())?;
    let mut s = FootSettings::default();
    (s.method, s.smooth) = match a.method {
        Method::Zupt => (FootMethod::ZuptReset, false),
        Method::Eskf => (FootMethod::Eskf, false),
        Method::EskfSmooth => (FootMethod::Eskf, true),
    };
    s.detector.kind = match a.detector {
        Detector::Shoe => DetectorKind::Shoe,
        Detector::Magnitude => DetectorKind::Magnitude,
    };
    if let Some(g) = a.shoe_threshold {
        s.detector.shoe_threshold = g;
    }
    s.detector.adaptive = !a.fixed_threshold;
    s.eskf.zaru = !a.no_zaru;
    s.hde.enabled = !a.no_hde;
    if let Some(r) = a.gyro_range {
        s.gyro_range_rps = r;
    }
    s.gyro_delay_s = a.gyro_delay;
    let r = track_log(&rec, &s).map_err(|e| e.to_string())?;
    let m = &summarize(&r);
    if a.json {
        println!("{}", json(m)?);
    } else {
        println!("method     {}", m.method);
        println!("duration   {:.1} s", m.duration_s);
        println!("steps      {} stance phases", m.steps);
        println!("path       {:.2} m (strides {:.2} m)", m.path_m, m.stride_distance_m);
        println!("closure    {:.3} m horizontal, {:.3} m 3-D", m.closure_m, m.closure_3d_m);
        println!("rejected   {} samples", m.rejected);
    }
    if let Some(out) = &a.svg {
        let est = r.path_en();
        let title = format!("inav foot ({}): closure {:.3} m", m.method, m.closure_m);
        let start: Vec<(f64, f64)> = est.first().copied().into_iter().collect();
        write_trajectory_svg(out, &TrajectoryFigure { title: &title, estimate: &est, truth: &[], landmarks: &start, plan: None })?;
    }
    Ok(())
}
