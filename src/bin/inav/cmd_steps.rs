//! `inav steps`: count steps in any accelerometer log, or score both detectors on the Oxford
//! step-counter folder.
use crate::args::RateArg;
use crate::load::{load, load_oxford_trace};
use crate::output::json_pretty;
use inertial_nav::nav::{HandheldSettings, NavSettings, Replay};
use inertial_nav::eval::carry_recognition::{self, CarryReport};
use inertial_nav::eval::step_count::{self as oxford, OxfordReport};
use inertial_nav::steps::{CarrySettings, StepMethod};
use std::path::{Path, PathBuf};

/// Arguments of `inav steps`.
#[derive(clap::Args)]
pub struct StepsArgs {
    /// Log file (GetSensorData, x-io CSV, headerless timestamp,ax,ay,az CSV, gzip or plain), or an
    /// Oxford trace folder (its accelerometer.csv.gz is read).
    #[arg(required_unless_present = "oxford", conflicts_with = "oxford")]
    file: Option<PathBuf>,
    /// Score the detectors on every trace of this Oxford step-counter folder (with stats.csv).
    #[arg(long, value_name = "DIR")]
    oxford: Option<PathBuf>,
    /// With --oxford: score the carrying-position recognition instead (leave one Oxford person
    /// out), with the walking windows of this folder's IPIN logs as phone-in-hand windows
    /// (routes 01, 02, 21, 22, 23 fitted on, the others held out).
    #[arg(long, value_name = "DIR", requires = "oxford")]
    carry_ipin: Option<PathBuf>,
    /// Step detector (default: the pipeline's default).
    #[arg(long, value_enum)]
    detector: Option<Detector>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// `--rate`.
    #[command(flatten)]
    rate: RateArg,
}

// The value enum's variants have no doc comments: clap would print them as per-value help and
// change the `--help` layout.

/// `--detector`: `thesis`, `windowed` or `auto` (see `inertial_nav::steps::StepMethod`).
#[derive(Clone, Copy, clap::ValueEnum)]
enum Detector {
    Thesis,
    Windowed,
    Auto,
}

impl From<Detector> for StepMethod {
    fn from(d: Detector) -> Self {
        match d {
            Detector::Thesis => StepMethod::Thesis,
            Detector::Windowed => StepMethod::Windowed,
            Detector::Auto => StepMethod::Auto,
        }
    }
}

/// Evaluates every detector on the Oxford folder `dir` with the default pipeline settings.
fn eval_oxford(dir: &Path) -> Result<OxfordReport, String> {
    oxford::eval_oxford(dir, &HandheldSettings::default()).map_err(|e| e.to_string())
}

/// The carrying-position report on the Oxford folder `oxford` and the IPIN folder `ipin`.
fn carry_report(oxford: &Path, ipin: &Path) -> Result<CarryReport, String> {
    let settings = CarrySettings::default();
    let sources = carry_recognition::oxford_sources(oxford, &settings).map_err(|e| e.to_string())?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(ipin)
        .map_err(|e| format!("{}: {e}", ipin.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().ends_with(".txt.gz")))
        .collect();
    files.sort();
    let ipin = carry_recognition::ipin_sources(&files, &settings).map_err(|e| e.to_string())?;
    carry_recognition::evaluate(&sources, &ipin, &settings, &HandheldSettings::default()).map_err(|e| e.to_string())
}

/// The carrying-position report as tables.
fn print_carry(r: &CarryReport) {
    println!("carrying position, leave one Oxford person out (windows of 4 s while walking)");
    println!("{:<22} {:>6} {:>7} {:>8} {:>12}  recognised as", "group", "traces", "windows", "right %", "traces right");
    let row = |name: &str, g: &carry_recognition::Recognition| {
        let as_: Vec<String> = g.recognised_as.iter().map(|(p, n)| format!("{p} {n}")).collect();
        println!("{:<22} {:>6} {:>7} {:>8.1} {:>12}  {}", name, g.traces, g.windows, 100.0 * g.accuracy, g.traces_right, as_.join(", "));
    };
    for (p, g) in &r.by_position {
        row(p, g);
    }
    for (p, g) in &r.by_person {
        row(&format!("person {p}"), g);
    }
    row("IPIN held-out (hand)", &r.ipin_held_out);
    println!("\nstep counts, mean |count - truth| / truth %, each person with the model that never saw them");
    println!("{:<22} {:>6} {:>8} {:>8} {:>8}", "oxford position", "traces", "thesis", "windowed", "auto");
    for (p, g) in &r.auto_counts {
        let e = |m: &str| g.mean_rel_error.get(m).map_or(f64::NAN, |v| 100.0 * v);
        println!("{:<22} {:>6} {:>8.2} {:>8.2} {:>8.2}", p, g.traces, e("thesis"), e("windowed"), e("auto"));
    }
}

/// Runs `inav steps`.
pub fn run(args: StepsArgs) -> Result<(), String> {
    if let (Some(dir), Some(ipin)) = (&args.oxford, &args.carry_ipin) {
        let report = carry_report(dir, ipin)?;
        if args.json {
            println!("{}", json_pretty(&report)?);
        } else {
            print_carry(&report);
        }
        return Ok(());
    }
    if let Some(dir) = &args.oxford {
        let report = eval_oxford(dir)?;
        if args.json {
            println!("{}", json_pretty(&report)?);
        } else {
            print_report(&report);
        }
        return Ok(());
    }
    let path = args.file.ok_or("give a FILE or --oxford DIR")?;
    let mut settings = HandheldSettings::default();
    if let Some(d) = args.detector {
        settings.step_method = d.into();
    }
    let rec = if path.is_dir() { load_oxford_trace(&path) } else { load(&path, args.rate.hz) }.map_err(|e| e.to_string())?;
    let replay = Replay::run(&rec, &NavSettings::Handheld(settings)).map_err(|e| e.to_string())?;
    let steps = replay.summary().steps;
    if args.json {
        let v = serde_json::json!({ "steps": steps, "detector": settings.step_method.name() });
        println!("{v}");
    } else {
        println!("{steps} steps ({} detector, {:.1} s)", settings.step_method.name(), replay.end_t_s - replay.start_t_s);
    }
    Ok(())
}

/// The Oxford report as a table: counts per trace, then mean errors per group.
fn print_report(r: &OxfordReport) {
    let methods: Vec<&str> = StepMethod::ALL.iter().map(|m| m.name()).collect();
    let pct = |g: &std::collections::BTreeMap<String, f64>, m: &str| g.get(m).map_or(f64::NAN, |v| 100.0 * v);
    println!("{:<36} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}", "trace", "truth", "thesis", "err %", "windowed", "err %", "auto", "err %");
    for t in &r.traces {
        print!("{:<36} {:>6}", t.trace, t.truth_steps);
        for m in &methods {
            print!(" {:>8} {:>8.1}", t.counts.get(*m).copied().unwrap_or(0), pct(&t.rel_error, m));
        }
        println!();
    }
    println!("\nmean |count - truth| / truth, %");
    println!("{:<36} {:>6} {:>8} {:>8} {:>8}", "group", "traces", "thesis", "windowed", "auto");
    let row = |name: &str, g: &oxford::GroupError| {
        let e = |m: &str| pct(&g.mean_rel_error, m);
        println!("{:<36} {:>6} {:>8.2} {:>8.2} {:>8.2}", name, g.traces, e("thesis"), e("windowed"), e("auto"));
    };
    for (p, g) in &r.by_position {
        row(p, g);
    }
    row("tuning split (_1)", &r.tuning);
    row("held-out split (_2.._4)", &r.held_out);
    row("overall", &r.overall);
    for (t, e) in &r.failed {
        println!("failed: {t}: {e}");
    }
}
