//! `inav building-axis`: a building's axis (its walls' azimuth, modulo 90°) from logs recorded
//! in it, for `FusedSettings::building_axis.azimuth_deg` (`--building-axis`).
use std::path::PathBuf;

use inertial_nav::heading::axis::{axis_of, landmarks_axis, AxisEstimate};
use inertial_nav::nav::{FusedSettings, NavSettings, Navigator, Replay};
use serde::Serialize;

use crate::args::SensorsArg;
use crate::load::load;
use crate::output::json_pretty;

/// Where the directions come from.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Source {
    /// Each walk's dominant direction, learnt by the fused filter from its own straight
    /// stretches and magnetometer: the sensors only, no truth. The consensus averages the
    /// routes' fields.
    Walks,
    /// The logs' surveyed landmarks (WGS-84): the segments between them, by length. A floor
    /// plan's axis, from true north.
    Landmarks,
}

/// `inav building-axis` arguments.
#[derive(clap::Args)]
pub struct BuildingAxisArgs {
    /// Logs recorded in one building.
    #[arg(required = true)]
    logs: Vec<PathBuf>,
    /// Where the directions come from.
    #[arg(long, value_enum, default_value_t = Source::Walks)]
    from: Source,
    /// `walks`: run on all the logs' sensors, or on what a web page would have got (as
    /// `inav eval --sensors browser`).
    #[arg(long, value_enum, default_value_t = SensorsArg::All)]
    sensors: SensorsArg,
    /// Magnetic declination, degrees east. The axis is printed in the navigation frame of a
    /// filter whose north is magnetic (no declination in `heading.offset_rad`): `landmarks`
    /// (true north) minus this. `walks` are already in that frame and ignore it.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    declination: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// One log's direction.
#[derive(Serialize)]
struct LogAxis {
    log: String,
    /// Azimuth, degrees, [0, 90); `None` when the log gave none (no concentrated straight
    /// stretches, or fewer than two landmarks).
    azimuth_deg: Option<f64>,
    /// Why not, when it failed to load or gave none.
    note: Option<String>,
}

/// The report.
#[derive(Serialize)]
struct Report {
    source: &'static str,
    declination_deg: f64,
    logs: Vec<LogAxis>,
    /// The consensus of the logs (each log one direction, equally weighted).
    axis: Option<AxisEstimate>,
}

/// One log's azimuth in the magnetic navigation frame, or why none.
fn log_axis(path: &std::path::Path, args: &BuildingAxisArgs) -> Result<Option<f64>, String> {
    let mut rec = load(path, None).map_err(|e| e.to_string())?;
    match args.from {
        Source::Walks => {
            if args.sensors == SensorsArg::Browser {
                rec = inertial_nav::live::browser_view(&rec, &inertial_nav::live::BrowserView::default());
            }
            let nav = Navigator::new(&NavSettings::Fused(FusedSettings::default())).map_err(|e| e.to_string())?;
            let replay = Replay::run_navigator(&rec, nav, |_, _| {});
            Ok(replay.navigator.fused().and_then(|f| f.fused_diagnostics().dominant_azimuth_deg()))
        }
        Source::Landmarks => {
            let a = landmarks_axis(&rec.landmarks()).map_err(|e| e.to_string())?;
            Ok(a.map(|a| (a.azimuth_deg - args.declination).rem_euclid(90.0)))
        }
    }
}

/// Runs `inav building-axis`.
pub fn run(args: BuildingAxisArgs) -> Result<(), String> {
    let mut logs = Vec::new();
    for path in &args.logs {
        let log = path.display().to_string();
        logs.push(match log_axis(path, &args) {
            Ok(Some(az)) => LogAxis { log, azimuth_deg: Some(az), note: None },
            Ok(None) => LogAxis { log, azimuth_deg: None, note: Some("no direction".into()) },
            Err(e) => LogAxis { log, azimuth_deg: None, note: Some(e) },
        });
    }
    let dirs: Vec<(f64, f64)> = logs.iter().filter_map(|l| l.azimuth_deg.map(|a| (a, 1.0))).collect();
    let report = Report {
        source: match args.from {
            Source::Walks => "walks",
            Source::Landmarks => "landmarks",
        },
        declination_deg: args.declination,
        axis: axis_of(&dirs),
        logs,
    };
    if args.json {
        println!("{}", json_pretty(&report)?);
        return Ok(());
    }
    for l in &report.logs {
        match (l.azimuth_deg, &l.note) {
            (Some(a), _) => println!("{:6.1}°  {}", a, l.log),
            (None, note) => println!("     –   {} ({})", l.log, note.as_deref().unwrap_or("")),
        }
    }
    match report.axis {
        Some(a) => println!(
            "axis {:.1}° (clockwise from the navigation frame's north, modulo 90°; {} logs, spread {:.1}°, concentration {:.2}): --building-axis {:.1}",
            a.azimuth_deg, a.n, a.spread_deg, a.concentration, a.azimuth_deg
        ),
        None => println!("no axis: no log gave a direction"),
    }
    Ok(())
}
