//! `inav stride-eval`: the step-length models with K calibrated on training logs, scored by
//! distance and landmark errors on the training and held-out logs.
use crate::args::RateArg;
use crate::load::load;
use crate::output::json_pretty;
use crate::stride_args::defaults;
use clap::Args;
use inertial_nav::eval::distance::{stride_methods, stride_report};
use inertial_nav::stride::StrideModel;
use std::path::{Path, PathBuf};

/// Arguments of `inav stride-eval`.
#[derive(Args, Debug, Clone)]
pub struct StrideEvalArgs {
    /// Logs K is calibrated on (and reported on as `train`).
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    pub train: Vec<PathBuf>,
    /// Logs reported on as `held-out` (not used for calibration).
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub held_out: Vec<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Walker's body height, m (pendulum leg length 0.53 × height).
    #[arg(long, value_name = "M")]
    pub body_height: Option<f64>,
    /// `--rate`.
    #[command(flatten)]
    pub rate: RateArg,
}

/// Runs `inav stride-eval`.
pub fn run(args: StrideEvalArgs) -> Result<(), String> {
    let names = |v: &[PathBuf]| v.iter().map(|p| p.display().to_string()).collect::<Vec<_>>();
    let methods = stride_methods(defaults(StrideModel::Fixed, args.body_height)?);
    let report = stride_report(&methods, &names(&args.train), &names(&args.held_out), |n| Ok(load(Path::new(n), args.rate.hz)?)).map_err(|e| e.to_string())?;
    if args.json {
        println!("{}", json_pretty(&report)?);
        return Ok(());
    }
    println!("K calibrated on {} log(s); distance between the first and last landmark (ratio error = est/true − 1)", report.calibration_files.len());
    println!("{:<13} {:>8} {:<9} {:>4} {:>10} {:>10} {:>10} {:>7} {:>7} {:>7}", "method", "K", "split", "n", "mean|err|", "mean err", "pooled", "p50 m", "p75 m", "p90 m");
    for (m, splits) in &report.summary {
        for (split, s) in splits {
            let Some(d) = s.distance else { continue };
            let (p50, p75, p90) = s.landmarks.map_or((f64::NAN, f64::NAN, f64::NAN), |l| (l.p50_m, l.p75_m, l.p90_m));
            println!(
                "{m:<13} {:>8.4} {split:<9} {:>4} {:>9.1}% {:>9.1}% {:>9.1}% {p50:>7.2} {p75:>7.2} {p90:>7.2}",
                report.k[m],
                d.n,
                100.0 * d.mean_abs_ratio_error,
                100.0 * d.mean_ratio_error,
                100.0 * d.pooled_ratio_error
            );
        }
    }
    Ok(())
}
