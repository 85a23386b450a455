//! The argument groups that several subcommands share, defined once and flattened into each
//! (`#[command(flatten)]`): how logs are read, the landmark protocol, what is scored, the split file.
use clap::{Args, ValueEnum};
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::Scoring;
use inertial_nav::io::ReaderSettings;
use inertial_nav::model::split::SplitFile;
use std::path::PathBuf;

/// `--rate`: the sample rate of logs that have no time column.
#[derive(Args, Debug, Clone, Copy)]
pub struct RateArg {
    /// Sample rate for logs with no time column, Hz.
    #[arg(id = "rate", long = "rate", value_name = "HZ")]
    pub hz: Option<f64>,
}

/// How logs are read: `--rate`, `--skip-bad-lines`, `--raw-gyro`.
#[derive(Args, Debug, Clone, Copy)]
pub struct ReadArgs {
    /// `--rate`.
    #[command(flatten)]
    pub rate: RateArg,
    /// Skip and count malformed lines (a CSV row whole) instead of stopping at the first with
    /// its line number.
    #[arg(long)]
    pub skip_bad_lines: bool,
    /// ms-indoor walks: the raw gyroscope (`TYPE_GYROSCOPE_UNCALIBRATED`, Android's bias not
    /// removed) instead of the calibrated one.
    #[arg(long)]
    pub raw_gyro: bool,
}

impl ReadArgs {
    /// The reader settings these options ask for.
    pub fn reader(&self) -> ReaderSettings {
        ReaderSettings { rate_hz: self.rate.hz, skip_bad_lines: self.skip_bad_lines, raw_gyro: self.raw_gyro }
    }
}

/// The landmark protocol: `--protocol`, `--declination`.
#[derive(Args, Debug, Clone, Copy)]
pub struct ProtocolArgs {
    /// Landmark protocol: `start-pose` (start position and first bearing given) or
    /// `start-position` (start position only; heading from the magnetometer).
    #[arg(long, value_enum, default_value_t = ProtocolName::StartPose)]
    pub protocol: ProtocolName,
    /// Magnetic declination at the site, degrees east (IPIN 2023 site: +4.0), for `start-position`.
    #[arg(long, value_name = "DEG", default_value_t = 0.0, allow_negative_numbers = true)]
    pub declination: f64,
}

impl ProtocolArgs {
    /// The protocol, with the declination for `start-position`.
    pub fn protocol(&self) -> Protocol {
        self.protocol.protocol(self.declination)
    }
}

// The value enums' variants have no doc comments: clap would print them as per-value help and
// change the `--help` layout.

/// `--velocity-heading`: what `dl-velocity` turns the model's velocity by (see
/// `inertial_nav::nav::learned::VelocityHeading`).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum VelocityHeadingArg {
    Attitude,
    GyroField,
}

impl VelocityHeadingArg {
    /// The library's value.
    pub fn heading(self) -> inertial_nav::nav::learned::VelocityHeading {
        match self {
            VelocityHeadingArg::Attitude => inertial_nav::nav::learned::VelocityHeading::Attitude,
            VelocityHeadingArg::GyroField => inertial_nav::nav::learned::VelocityHeading::GyroField,
        }
    }
}

/// `--protocol`: the landmark protocol, `start-pose` or `start-position` (see
/// `inertial_nav::eval::landmarks::Protocol`).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ProtocolName {
    StartPose,
    StartPosition,
}

impl ProtocolName {
    /// The protocol, with the site's magnetic declination (degrees east) for `start-position`.
    pub fn protocol(self, declination_deg: f64) -> Protocol {
        match self {
            ProtocolName::StartPose => Protocol::StartPose,
            ProtocolName::StartPosition => Protocol::StartPosition { declination_rad: declination_deg.to_radians() },
        }
    }
}

/// What is scored at the landmarks: `--sensors`, `--live`, `--smoothed`.
#[derive(Args, Debug, Clone, Copy)]
pub struct ScoringArgs {
    /// Landmark logs: score every method on `all` the log's sensors, or on what a web page
    /// would have got (`browser`: accelerometer and gyroscope at 60 Hz, rounded to 0.1 m/s² and
    /// 0.1 °/s, the log's `AHRS` records as the absolute orientation events, no magnetometer;
    /// docs/browser.md): the method a phone runs live.
    #[arg(long, value_enum, default_value_t = SensorsArg::All)]
    pub sensors: SensorsArg,
    /// Landmark logs: score the position each method showed at each landmark's time, as a live
    /// page drew it, instead of its final path there (which a method that turns its past, as
    /// `fused` at its first absolute heading, has rewritten); under start-pose the page places
    /// the walk at landmark 2 and keeps its first leg on the bearing given as the method
    /// redraws it; the walking heading is read off the steps as shown (docs/live.md).
    #[arg(long)]
    pub live: bool,
    /// Landmark logs: score the fused methods on their smoothed walk (each step's heading and
    /// scale as the whole walk tells them, `FusedNav::smoothed`) with its smoothed covariance;
    /// other methods on their path.
    #[arg(long, conflicts_with = "live")]
    pub smoothed: bool,
    /// Landmark logs: score the trail a live page drew behind the walker (the fused methods'
    /// walk as everything so far tells it, `Navigator::trail`; the others' path): for a landmark
    /// at time t, the trail's position for t as shown S seconds later, placed as `--live`
    /// places what was shown (docs/live.md).
    #[arg(long, value_name = "S", conflicts_with_all = ["live", "smoothed"], value_parser = non_negative_seconds)]
    pub shown_after: Option<f64>,
}

/// `--shown-after`: seconds, finite and at least 0.
fn non_negative_seconds(v: &str) -> Result<f64, String> {
    match v.parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("{v:?} is not a number of seconds (0 or more)")),
    }
}

impl ScoringArgs {
    /// The scoring the flags ask for (`--live`, `--smoothed` and `--shown-after` exclude each other).
    pub fn scoring(&self) -> Scoring {
        if let Some(after_s) = self.shown_after {
            return Scoring::ShownAfter { after_s };
        }
        match (self.live, self.smoothed) {
            (true, _) => Scoring::Live,
            (_, true) => Scoring::Smoothed,
            _ => Scoring::Path,
        }
    }

    /// Whether the methods run on the browser's sensors only.
    pub fn browser(&self) -> bool {
        self.sensors == SensorsArg::Browser
    }
}

/// `--sensors`: `all` or `browser`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SensorsArg {
    All,
    Browser,
}

/// The split file and the folder its file names are relative to: `--split`, `--data`.
#[derive(Args, Debug, Clone)]
pub struct SplitArgs {
    /// The split file (training/split.json).
    #[arg(long, value_name = "FILE")]
    pub split: PathBuf,
    /// Folder the split's file names are relative to (default: the split file's `root`).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
}

impl SplitArgs {
    /// The split file, read and checked, and the folder its file names are relative to.
    pub fn load(&self) -> Result<(SplitFile, PathBuf), String> {
        let split = crate::load::load_split(&self.split)?;
        let root = self.data.clone().unwrap_or_else(|| PathBuf::from(&split.root));
        Ok((split, root))
    }
}
