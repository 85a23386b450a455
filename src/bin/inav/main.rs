//! `inav`: the native command line client of the `inertial_nav` library. This file holds the
//! command line and the dispatch; each subcommand has its module (`XArgs` + `run`), inputs are
//! read through `load` and outputs written through `output`.
#[cfg(not(target_arch = "wasm32"))]
mod attitude;
#[cfg(not(target_arch = "wasm32"))]
mod building_axis;
#[cfg(not(target_arch = "wasm32"))]
mod calibrate;
#[cfg(not(target_arch = "wasm32"))]
mod dataset;
#[cfg(not(target_arch = "wasm32"))]
mod eval;
#[cfg(not(target_arch = "wasm32"))]
mod foot;
#[cfg(not(target_arch = "wasm32"))]
mod load;
#[cfg(not(target_arch = "wasm32"))]
mod experiment;
#[cfg(not(target_arch = "wasm32"))]
mod models;
#[cfg(not(target_arch = "wasm32"))]
mod output;
#[cfg(not(target_arch = "wasm32"))]
mod replay;
#[cfg(not(target_arch = "wasm32"))]
mod steps;
#[cfg(not(target_arch = "wasm32"))]
mod stride;
#[cfg(not(target_arch = "wasm32"))]
mod stride_eval;

/// The command line.
#[cfg(not(target_arch = "wasm32"))]
#[derive(clap::Parser)]
#[command(name = "inav", version, about = "Indoor pedestrian navigation from phone motion sensors")]
struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    command: Command,
}

/// The subcommands, each with its module's arguments. The doc comments are the `--help` texts.
#[cfg(not(target_arch = "wasm32"))]
#[derive(clap::Subcommand)]
enum Command {
    /// Run the pipeline over a log and print a summary.
    Replay(replay::ReplayArgs),
    /// Score logs with ground truth (IPIN landmarks): landmark error statistics.
    Eval(eval::EvalArgs),
    /// Step-length models: calibrate K on training logs, report distance and landmark errors.
    StrideEval(stride_eval::StrideEvalArgs),
    /// Foot-mounted IMU dead reckoning (zero-velocity updates) with loop-closure metrics.
    Foot(foot::FootArgs),
    /// Count steps in an accelerometer log, or score the step detectors on the Oxford traces.
    Steps(steps::StepsArgs),
    /// Run the attitude filter alone: quaternions per update (--csv) or a summary.
    Attitude(attitude::AttitudeArgs),
    /// Fit the calibrations on each log's calibration phase (before the first landmark) and
    /// report how much they help.
    Calibrate(calibrate::CalibrateArgs),
    /// Build a learning data set for one experiment of the split file: windows with labels
    /// (train/val/test .npy) and a manifest, standardised with statistics from train only.
    Dataset(dataset::DatasetArgs),
    /// Score the learned methods' experiments: each test walk with its own fold's models,
    /// pooled beside `pdr`.
    Experiment(experiment::ExperimentArgs),
    /// A building's axis (its walls' azimuth, modulo 90°) from logs recorded in it: the walks'
    /// own dominant directions (sensors only), or their surveyed landmarks.
    BuildingAxis(building_axis::BuildingAxisArgs),
}

/// Runs the subcommand; an error is printed as `inav: error: ...` with exit code 1 (clap's own
/// usage errors exit with 2).
#[cfg(not(target_arch = "wasm32"))]
fn main() {
    let cli = <Cli as clap::Parser>::parse();
    let result = match cli.command {
        Command::Replay(args) => replay::run(args),
        Command::Eval(args) => eval::run(args),
        Command::StrideEval(args) => stride_eval::run(args),
        Command::Foot(args) => foot::run(args),
        Command::Steps(args) => steps::run(args),
        Command::Attitude(args) => attitude::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Dataset(args) => dataset::run(args),
        Command::Experiment(args) => experiment::run(args),
        Command::BuildingAxis(args) => building_axis::run(args),
    };
    if let Err(e) = result {
        eprintln!("inav: error: {e}");
        std::process::exit(1);
    }
}

/// The CLI is native only; a wasm32 build of the package gets an empty binary.
#[cfg(target_arch = "wasm32")]
fn main() {}
