//! `inav dataset`: windows with labels for one experiment of the split file, written as
//! `train`/`val`/`test` `.npy` files and `manifest.json` (standardisation from train only).
use crate::args::SplitArgs;
use crate::load::load;
use crate::output::create_dir;
use clap::{Args, ValueEnum};
use inertial_nav::model::dataset::{build_windows, with_mocap_landmarks, write_dataset, Channels, DatasetSettings, Target, TruthPacing, WindowSet};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `inav dataset`.
#[derive(Args)]
pub struct DatasetArgs {
    /// `--split`, `--data`.
    #[command(flatten)]
    split: SplitArgs,
    /// Experiment of the split file (`a`, `b1` ... `b5`, `c`, `lobo-mall`, `lobo-ipin` in
    /// training/split.json; `foot` in training/foot_model_split.json).
    #[arg(long)]
    experiment: String,
    /// Target: the walking heading (cos, sin), or the velocity in the attitude's yaw frame.
    #[arg(long, value_enum, default_value_t = TargetArg::Heading)]
    target: TargetArg,
    /// Input channels: 9 (accelerometer, gyroscope, magnetometer) or 6 (no magnetometer).
    #[arg(long, value_enum, default_value_t = ChannelsArg::Nine)]
    channels: ChannelsArg,
    /// Steps between training windows (the `train` part only; validation and test windows, and
    /// the manifest's `stride`, the model's run-time cadence, stay at 100 = 1 s). Smaller:
    /// more, overlapping training windows.
    #[arg(long, value_name = "SAMPLES")]
    train_stride: Option<usize>,
    /// Common sample rate, Hz (default 100; the foot-mounted trials: 200, their own rate).
    #[arg(long, value_name = "HZ")]
    rate: Option<f64>,
    /// Window stride of the validation and test parts, samples (default 100).
    #[arg(long, value_name = "SAMPLES")]
    stride: Option<usize>,
    /// How the truth moves between two landmarks: at constant speed over the time between them
    /// (`time`, the default), or only while the accelerometer shows steps (`steps`: a pause inside
    /// a segment is a pause; `TruthPacing::Steps`).
    #[arg(long, value_enum, default_value_t = PacingArg::Time)]
    truth_pacing: PacingArg,
    /// Output folder (created).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// `--truth-pacing`: `time` or `steps`.
#[derive(Clone, Copy, ValueEnum)]
enum PacingArg {
    Time,
    Steps,
}

// The value enums' variants have no doc comments: clap would print them as per-value help.

/// `--target`: `heading`, `velocity` or `velocity-speed`.
#[derive(Clone, Copy, ValueEnum)]
enum TargetArg {
    Heading,
    Velocity,
    VelocitySpeed,
}

/// `--channels`: `9` or `6`.
#[derive(Clone, Copy, ValueEnum)]
enum ChannelsArg {
    #[value(name = "9")]
    Nine,
    #[value(name = "6")]
    Six,
}

/// Runs the command.
pub fn run(args: DatasetArgs) -> Result<(), String> {
    let started = Instant::now();
    let (split, root) = args.split.load()?;
    let name = args.experiment.clone();
    let experiment = split.experiment(&name).map_err(|e| e.to_string())?;
    let settings = DatasetSettings {
        target: match args.target {
            TargetArg::Heading => Target::Heading,
            TargetArg::Velocity => Target::VelocityAttitudeFrame,
            TargetArg::VelocitySpeed => Target::VelocitySpeed,
        },
        channels: match args.channels {
            ChannelsArg::Nine => Channels::Thesis9,
            ChannelsArg::Six => Channels::Browser6,
        },
        ..DatasetSettings::default()
    };
    let settings = DatasetSettings {
        rate_hz: args.rate.unwrap_or(settings.rate_hz),
        stride: args.stride.unwrap_or(settings.stride),
        pacing: match args.truth_pacing {
            PacingArg::Time => TruthPacing::Time,
            PacingArg::Steps => TruthPacing::Steps,
        },
        ..settings
    };
    settings.validate().map_err(|e| e.to_string())?;
    let mut parts = Vec::new();
    let train_settings = DatasetSettings { stride: args.train_stride.unwrap_or(settings.stride), ..settings };
    train_settings.validate().map_err(|e| e.to_string())?;
    for (part, files) in experiment.parts() {
        let mut set = WindowSet::empty(settings.window, settings.channels.count(), settings.target.count());
        let s = if part == "train" { &train_settings } else { &settings };
        for f in files {
            let path = root.join(f);
            let rec = load(&path, None).map_err(|e| e.to_string())?;
            // A motion-capture trial: its Vicon positions (every 10th, 20 Hz) are the landmarks.
            let rec = if rec.kind == inertial_nav::sample::LogKind::PyShoeCsv {
                let bytes = std::fs::read(&path).map_err(|e| format!("{f}: {e}"))?;
                let (_, truth) = inertial_nav::io::pyshoe::read_with_truth(&bytes).map_err(|e| format!("{f}: {e}"))?;
                with_mocap_landmarks(&rec, &truth, 10)
            } else {
                rec
            };
            let w = build_windows(&rec, f, s).map_err(|e| format!("{f}: {e}"))?;
            set.extend(&w).map_err(|e| e.to_string())?;
        }
        parts.push((part.to_string(), set));
    }
    create_dir(&args.out)?;
    let manifest = write_dataset(&args.out, &name, &settings, &mut parts).map_err(|e| format!("{}: {e}", args.out.display()))?;
    for p in &manifest.parts {
        println!("{}: {} windows from {} walks", p.name, p.windows, p.sources.len());
    }
    println!("data hash {}, {:.1} s", manifest.data_hash, started.elapsed().as_secs_f64());
    Ok(())
}
