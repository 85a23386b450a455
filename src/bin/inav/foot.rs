//! `inav foot`: foot-mounted IMU dead reckoning over a log, with loop-closure metrics.
use inertial_nav::foot::{track_log, DetectorKind, FootMethod, FootSettings};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::svg::{trajectory_svg, TrajectoryFigure};
use std::path::Path;

/// Options of `inav foot`.
pub struct FootArgs<'a> {
    /// Log file.
    pub file: &'a Path,
    /// Print JSON.
    pub json: bool,
    /// `zupt`, `eskf` or `eskf-smooth`.
    pub method: &'a str,
    /// Sample rate for logs without a time column, Hz.
    pub rate: Option<f64>,
    /// SVG output.
    pub svg: Option<&'a Path>,
    /// Detector: `shoe` or `magnitude`.
    pub detector: &'a str,
    /// SHOE threshold override.
    pub shoe_threshold: Option<f64>,
    /// Zero-angular-rate updates in the Kalman filter.
    pub zaru: bool,
}

/// Runs `inav foot`.
pub fn run(a: &FootArgs<'_>) -> Result<(), String> {
    let bytes = std::fs::read(a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let rec = read_log(&bytes, &ReaderSettings { rate_hz: a.rate }).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let mut s = FootSettings::default();
    (s.method, s.smooth) = match a.method {
        "zupt" => (FootMethod::ZuptReset, false),
        "eskf" => (FootMethod::Eskf, false),
        "eskf-smooth" => (FootMethod::Eskf, true),
        m => return Err(format!("unknown method '{m}' (zupt, eskf, eskf-smooth)")),
    };
    s.detector.kind = match a.detector {
        "shoe" => DetectorKind::Shoe,
        "magnitude" => DetectorKind::Magnitude,
        d => return Err(format!("unknown detector '{d}' (shoe, magnitude)")),
    };
    if let Some(g) = a.shoe_threshold {
        s.detector.shoe_threshold = g;
    }
    s.eskf.zaru = a.zaru;
    let r = track_log(&rec, &s);
    let m = &r.summary;
    if a.json {
        println!("{}", serde_json::to_string(m).map_err(|e| e.to_string())?);
    } else {
        println!("method     {}", m.method);
        println!("duration   {:.1} s", m.duration_s);
        println!("steps      {} stance phases", m.steps);
        println!("path       {:.2} m (strides {:.2} m)", m.path_m, m.stride_distance_m);
        println!("closure    {:.3} m horizontal, {:.3} m 3-D", m.closure_m, m.closure_3d_m);
        println!("rejected   {} samples", m.rejected);
    }
    if let Some(out) = a.svg {
        let est = r.path_en();
        let title = format!("inav foot ({}): closure {:.3} m", m.method, m.closure_m);
        let start: Vec<(f64, f64)> = est.first().copied().into_iter().collect();
        let svg = trajectory_svg(&TrajectoryFigure { title: &title, estimate: &est, truth: &[], landmarks: &start })?;
        crate::cli::write_text(out, &svg)?;
    }
    Ok(())
}
