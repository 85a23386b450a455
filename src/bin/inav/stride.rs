//! Step-length options of `inav replay` / `inav eval`, and `inav stride-eval`.
use clap::Args;
use inertial_nav::eval::distance::{calibrate_methods, method_name, stride_methods, stride_report, StrideMethod};
use inertial_nav::eval::report::Method;
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::pipeline::PipelineSettings;
use inertial_nav::sample::Recording;
use inertial_nav::stride::{calibrate_k, StrideModel, StrideSettings};
use std::path::PathBuf;

fn load(name: &str, rate: Option<f64>) -> Result<Recording, String> {
    let bytes = std::fs::read(name).map_err(|e| format!("{name}: {e}"))?;
    read_log(&bytes, &ReaderSettings { rate_hz: rate }).map_err(|e| format!("{name}: {e}"))
}

fn defaults(model: StrideModel, body_height: Option<f64>) -> Result<StrideSettings, String> {
    match body_height {
        Some(h) if !(h.is_finite() && h > 0.0) => Err(format!("--body-height must be a positive number of metres, got {h}")),
        Some(h) => Ok(StrideSettings::for_body_height(model, h)),
        None => Ok(StrideSettings::with_model(model)),
    }
}

/// Step-length options of `inav replay`.
#[derive(Args, Debug, Clone)]
pub struct ReplayStrideArgs {
    /// Step-length model: fixed, pendulum or weinberg.
    #[arg(long, value_name = "MODEL", default_value = "fixed")]
    pub stride: StrideModel,
    /// Scale K of the model (the step length for `fixed`).
    #[arg(long, value_name = "K")]
    pub stride_k: Option<f64>,
    /// Walker's body height, m (sets the pendulum's leg length to 0.53 × height).
    #[arg(long, value_name = "M")]
    pub body_height: Option<f64>,
    /// The whole recording is a walk of this length, m: calibrate K on it and print it.
    #[arg(long, value_name = "METRES")]
    pub calibrate_distance: Option<f64>,
}

/// Applies the options to `settings`; returns the calibrated K when `--calibrate-distance` is given.
pub fn apply_replay(args: &ReplayStrideArgs, settings: &mut PipelineSettings, rec: &Recording) -> Result<Option<f64>, String> {
    let fixed_length = settings.stride.step_length_m;
    let mut stride = defaults(args.stride, args.body_height)?;
    stride.step_length_m = fixed_length;
    if let Some(k) = args.stride_k {
        if !(k.is_finite() && k > 0.0) {
            return Err(format!("--stride-k must be a positive number, got {k}"));
        }
        stride = stride.with_k(k);
    }
    settings.stride = stride;
    let Some(d) = args.calibrate_distance else { return Ok(None) };
    let cal = calibrate_k(settings, rec, None, d).map_err(|e| e.to_string())?;
    settings.stride = cal;
    Ok(Some(cal.k()))
}

/// Step-length options of `inav eval`.
#[derive(Args, Debug, Clone)]
pub struct EvalStrideArgs {
    /// Also score these step-length models as methods `pdr-<model>` (comma-separated).
    #[arg(long, value_name = "MODELS", value_delimiter = ',')]
    pub stride: Vec<StrideModel>,
    /// Calibrate K of the `--stride` models on these logs (pooled distance between the first and
    /// last landmark); without it the models keep their default K.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub calibrate_on: Vec<PathBuf>,
    /// Walker's body height, m (pendulum leg length 0.53 × height).
    #[arg(long, value_name = "M")]
    pub body_height: Option<f64>,
}

/// The extra methods of `inav eval --stride`.
pub fn eval_methods(args: &EvalStrideArgs, rate: Option<f64>) -> Result<Vec<Method>, String> {
    let mut methods = Vec::new();
    for &model in &args.stride {
        let settings = PipelineSettings { stride: defaults(model, args.body_height)?, ..PipelineSettings::default() };
        methods.push(StrideMethod { name: method_name(model), settings, calibrate: !args.calibrate_on.is_empty() });
    }
    let train: Vec<String> = args.calibrate_on.iter().map(|p| p.display().to_string()).collect();
    let methods = if train.is_empty() { methods } else { calibrate_methods(&methods, &train, |n| load(n, rate))? };
    for m in &methods {
        eprintln!("{}: K = {:.4}", m.name, m.settings.stride.k());
    }
    Ok(methods.into_iter().map(|m| Method { name: m.name, settings: m.settings }).collect())
}

/// `inav stride-eval`: calibrate K on training logs, report distance and landmark errors.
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
    /// Sample rate for logs with no time column, Hz.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
}

/// Runs `inav stride-eval`.
pub fn stride_eval(args: &StrideEvalArgs) -> Result<(), String> {
    let names = |v: &[PathBuf]| v.iter().map(|p| p.display().to_string()).collect::<Vec<_>>();
    let methods = stride_methods(defaults(StrideModel::Fixed, args.body_height)?);
    let report = stride_report(&methods, &names(&args.train), &names(&args.held_out), |n| load(n, args.rate))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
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
