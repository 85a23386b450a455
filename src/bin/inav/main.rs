//! `inav`: the native command line client of the `inertial_nav` library. This file holds the
//! command line and the dispatch; each subcommand has its module `cmd_<name>` (`XArgs` + `run`),
//! the argument groups several share are in `args` and `stride_args`, inputs are read through `load`
//! and outputs written through `output`.
#[cfg(not(target_arch = "wasm32"))]
mod args;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_attitude;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_building_axis;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_calibrate;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_dataset;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_eval;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_experiment;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_foot;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_replay;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_steps;
#[cfg(not(target_arch = "wasm32"))]
mod cmd_stride_eval;
#[cfg(not(target_arch = "wasm32"))]
mod load;
#[cfg(not(target_arch = "wasm32"))]
mod models;
#[cfg(not(target_arch = "wasm32"))]
mod output;
#[cfg(not(target_arch = "wasm32"))]
mod stride_args;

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
    Replay(cmd_replay::ReplayArgs),
    /// Score logs with ground truth (IPIN landmarks): landmark error statistics.
    Eval(cmd_eval::EvalArgs),
    /// Step-length models: calibrate K on training logs, report distance and landmark errors.
    StrideEval(cmd_stride_eval::StrideEvalArgs),
    /// Foot-mounted IMU dead reckoning (zero-velocity updates) with loop-closure metrics.
    Foot(cmd_foot::FootArgs),
    /// Count steps in an accelerometer log, or score the step detectors on the Oxford traces.
    Steps(cmd_steps::StepsArgs),
    /// Run the attitude filter alone: quaternions per update (--csv) or a summary.
    Attitude(cmd_attitude::AttitudeArgs),
    /// Fit the calibrations on each log's calibration phase (before the first landmark) and
    /// report how much they help.
    Calibrate(cmd_calibrate::CalibrateArgs),
    /// Build a learning data set for one experiment of the split file: windows with labels
    /// (train/val/test .npy) and a manifest, standardised with statistics from train only.
    Dataset(cmd_dataset::DatasetArgs),
    /// Score the learned methods' experiments: each test walk with its own fold's models,
    /// pooled beside `pdr`.
    Experiment(cmd_experiment::ExperimentArgs),
    /// A building's axis (its walls' azimuth, modulo 90°) from logs recorded in it: the walks'
    /// own dominant directions (sensors only), or their surveyed landmarks.
    BuildingAxis(cmd_building_axis::BuildingAxisArgs),
}

/// Runs the subcommand; an error is printed as `inav: error: ...` with exit code 1 (clap's own
/// usage errors exit with 2).
#[cfg(not(target_arch = "wasm32"))]
fn main() {
    let cli = <Cli as clap::Parser>::parse();
    let result = match cli.command {
        Command::Replay(args) => cmd_replay::run(args),
        Command::Eval(args) => cmd_eval::run(args),
        Command::StrideEval(args) => cmd_stride_eval::run(args),
        Command::Foot(args) => cmd_foot::run(args),
        Command::Steps(args) => cmd_steps::run(args),
        Command::Attitude(args) => cmd_attitude::run(args),
        Command::Calibrate(args) => cmd_calibrate::run(args),
        Command::Dataset(args) => cmd_dataset::run(args),
        Command::Experiment(args) => cmd_experiment::run(args),
        Command::BuildingAxis(args) => cmd_building_axis::run(args),
    };
    if let Err(e) = result {
        eprintln!("inav: error: {e}");
        std::process::exit(1);
    }
}

/// The CLI is native only; a wasm32 build of the package gets an empty binary.
#[cfg(target_arch = "wasm32")]
fn main() {}
