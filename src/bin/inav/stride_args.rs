//! Step-length options shared by `inav replay` and `inav eval` (and the defaults `inav stride-eval`
//! starts from).
use crate::load::load;
use clap::Args;
use inertial_nav::eval::distance::{calibrate_methods, method_name, StrideMethod};
use inertial_nav::eval::report::Method;
use inertial_nav::eval::stride_calibration::calibrate_k;
use inertial_nav::nav::{HandheldSettings, NavSettings};
use inertial_nav::sample::Recording;
use inertial_nav::stride::{StrideModel, StrideSettings};
use std::path::{Path, PathBuf};

/// The stride settings of `model`, from the walker's body height when given.
pub fn defaults(model: StrideModel, body_height: Option<f64>) -> Result<StrideSettings, String> {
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
pub fn apply_replay(args: &ReplayStrideArgs, settings: &mut HandheldSettings, rec: &Recording) -> Result<Option<f64>, String> {
    let fixed_length = settings.stride.step_length_m;
    let mut stride = defaults(args.stride, args.body_height)?;
    stride.step_length_m = fixed_length;
    if let Some(k) = args.stride_k {
        // Checked with every other setting when the method is built (StrideSettings::validate).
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
    /// Also score these step-length models as methods `pdr-<model>` (comma-separated); with
    /// `--map`, also as `map-gyro-<model>` (the map-aided method on the gyroscope with that step),
    /// and with `--map-model` as `map-gyro-dl-<model>` (that step beside the model's speed).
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
        let settings = HandheldSettings { stride: defaults(model, args.body_height)?, ..HandheldSettings::default() };
        methods.push(StrideMethod { name: method_name(model), settings, calibrate: !args.calibrate_on.is_empty() });
    }
    let train: Vec<String> = args.calibrate_on.iter().map(|p| p.display().to_string()).collect();
    let methods = if train.is_empty() { methods } else { calibrate_methods(&methods, &train, |n| Ok(load(Path::new(n), rate)?)).map_err(|e| e.to_string())? };
    for m in &methods {
        eprintln!("{}: K = {:.4}", m.name, m.settings.stride.k());
    }
    Ok(methods.into_iter().map(|m| Method { name: m.name, settings: NavSettings::Handheld(m.settings), model: None }).collect())
}
