//! `inav calibrate FILE... [--json]`: fits the calibrations on each trial's calibration phase
//! (before the first landmark) and reports how much they help (see
//! `inertial_nav::calibration::evaluate`).
use crate::args::RateArg;
use inertial_nav::eval::calibration::{evaluate_trial, summarise, EvaluateSettings, TrialCheck};
use crate::load::load_unprefixed;
use crate::output::json_pretty;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `inav calibrate`.
#[derive(Args)]
pub struct CalibrateArgs {
    /// Log files with landmarks (IPIN GetSensorData).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// `--rate`.
    #[command(flatten)]
    rate: RateArg,
}

/// One log's result: the check, or why there is none.
#[derive(Serialize)]
struct Trial {
    /// The log as given on the command line.
    file: String,
    /// Why the log could not be read or checked.
    error: Option<String>,
    /// The check, when it ran.
    check: Option<TrialCheck>,
}

/// The JSON report.
#[derive(Serialize)]
struct Report {
    /// Settings of the checks.
    settings: EvaluateSettings,
    /// One entry per log, in command-line order.
    trials: Vec<Trial>,
    /// Totals over the logs that were checked.
    summary: inertial_nav::eval::calibration::CheckSummary,
}

/// `v` with `prec` decimals, or `-`.
fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.prec$}"))
}

/// Runs the subcommand.
pub fn run(args: CalibrateArgs) -> Result<(), String> {
    let settings = EvaluateSettings::default();
    let trials: Vec<Trial> = args
        .files
        .iter()
        .map(|f| {
            // The report gives the file beside the error, so the error does not repeat it.
            let res = load_unprefixed(f, args.rate.hz).and_then(|rec| evaluate_trial(&rec, &settings).map_err(|e| e.to_string()));
            let file = f.display().to_string();
            match res {
                Ok(c) => Trial { file, error: None, check: Some(c) },
                Err(e) => Trial { file, error: Some(e), check: None },
            }
        })
        .collect();
    let checks: Vec<&TrialCheck> = trials.iter().filter_map(|t| t.check.as_ref()).collect();
    let summary = summarise(checks.iter().copied());
    let report = Report { settings, trials, summary };
    // The report is printed either way (it gives each file's reason), but a run that checked
    // nothing is a failure for scripts.
    let nothing = report.trials.iter().all(|t| t.check.is_none());
    let failure = || {
        let why = report.trials.iter().find_map(|t| t.error.as_deref()).unwrap_or("no input");
        Err(format!("nothing could be checked (the first reason: {why})"))
    };
    if args.json {
        println!("{}", json_pretty(&report)?);
        return if nothing { failure() } else { Ok(()) };
    }
    println!("file: mag CV calib before→after | walk before→after | static interval | drift raw→corrected (deg)");
    for t in &report.trials {
        let name = PathBuf::from(&t.file).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let Some(c) = &t.check else {
            println!("{name}: error: {}", t.error.as_deref().unwrap_or(""));
            continue;
        };
        let m = &c.mag;
        let g = &c.gyro;
        let iv = g.interval.map_or("none".into(), |i| format!("{:.1}-{:.1} s", i.start_s, i.end_s));
        println!(
            "{name}: {}→{} | {}→{} | {iv} | {}→{} (vs AHRS {}→{}){}",
            opt(m.cv_calibration_before, 4),
            opt(m.cv_calibration_after, 4),
            opt(m.cv_walk_before, 4),
            opt(m.cv_walk_after, 4),
            opt(g.drift_raw_deg, 2),
            opt(g.drift_corrected_deg, 2),
            opt(g.error_vs_ahrs_raw_deg, 2),
            opt(g.error_vs_ahrs_corrected_deg, 2),
            m.error.as_ref().map_or(String::new(), |e| format!(" (mag fit rejected: {e})")),
        );
    }
    let s = &report.summary;
    let p = |name: &str, p: &inertial_nav::eval::calibration::PairSummary| {
        println!("{name}: median {:.4} → {:.4}, improved on {} of {}", p.median_before, p.median_after, p.improved, p.n)
    };
    println!("trials {}, mag fits accepted {}, static intervals found {}", s.trials, s.mag_fitted, s.static_found);
    p("mag CV, calibration phase (fit data)", &s.mag_cv_calibration);
    p("mag CV, walking (held out)", &s.mag_cv_walk);
    p("|heading drift| over static 2nd half, deg", &s.gyro_abs_drift_deg);
    p("|heading error vs phone AHRS| over static 2nd half, deg", &s.gyro_abs_error_vs_ahrs_deg);
    println!("accelerometer calibrations accepted {}", s.accel_calibrated);
    p("| |mean accel| - g | over static interval, m/s²", &s.accel_static_gravity_error_mps2);
    if nothing {
        return failure();
    }
    Ok(())
}
