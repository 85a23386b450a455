//! `inav steps`: count steps in any accelerometer log, or score both detectors on the Oxford
//! step-counter folder.
use inertial_nav::pipeline::{PipelineSettings, Replay};
use inertial_nav::steps::oxford::{self, OxfordReport};
use inertial_nav::steps::StepMethod;
use std::path::{Path, PathBuf};

/// Arguments of `inav steps`.
#[derive(clap::Args)]
pub struct StepsArgs {
    /// Log file (GetSensorData, x-io CSV, headerless timestamp,ax,ay,az CSV, gzip or plain), or an
    /// Oxford trace folder (its accelerometer.csv.gz is read).
    #[arg(required_unless_present = "oxford", conflicts_with = "oxford")]
    pub file: Option<PathBuf>,
    /// Score both detectors on every trace of this Oxford step-counter folder (with stats.csv).
    #[arg(long, value_name = "DIR")]
    pub oxford: Option<PathBuf>,
    /// Step detector (default: the pipeline's default).
    #[arg(long, value_parser = ["thesis", "windowed"])]
    pub detector: Option<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Sample rate for logs with no time column, Hz.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
}

/// Evaluates both detectors on the Oxford folder `dir` with the default pipeline settings.
pub fn eval_oxford(dir: &Path) -> Result<OxfordReport, String> {
    oxford::eval_oxford(dir, &PipelineSettings::default())
}

/// Runs `inav steps`.
pub fn run(args: StepsArgs) -> Result<(), String> {
    if let Some(dir) = &args.oxford {
        let report = eval_oxford(dir)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
        } else {
            print_report(&report);
        }
        return Ok(());
    }
    let path = args.file.ok_or("give a FILE or --oxford DIR")?;
    let mut settings = PipelineSettings::default();
    if let Some(d) = &args.detector {
        settings.step_method = d.parse()?;
    }
    let rec = if path.is_dir() {
        oxford::read_trace(&path)?
    } else {
        let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        inertial_nav::io::read_log(&bytes, &inertial_nav::io::ReaderSettings { rate_hz: args.rate })
            .map_err(|e| format!("{}: {e}", path.display()))?
    };
    let replay = Replay::run(&rec, settings);
    let steps = replay.pipeline.state().steps;
    if args.json {
        let v = serde_json::json!({ "steps": steps, "detector": settings.step_method.name() });
        println!("{v}");
    } else {
        println!("{steps} steps ({} detector, {:.1} s)", settings.step_method.name(), replay.end_t_s - replay.start_t_s);
    }
    Ok(())
}

fn print_report(r: &OxfordReport) {
    let methods: Vec<&str> = StepMethod::ALL.iter().map(|m| m.name()).collect();
    let pct = |g: &std::collections::BTreeMap<String, f64>, m: &str| g.get(m).map_or(f64::NAN, |v| 100.0 * v);
    println!("{:<36} {:>6} {:>8} {:>8} {:>8} {:>8}", "trace", "truth", "thesis", "err %", "windowed", "err %");
    for t in &r.traces {
        print!("{:<36} {:>6}", t.trace, t.truth_steps);
        for m in &methods {
            print!(" {:>8} {:>8.1}", t.counts.get(*m).copied().unwrap_or(0), pct(&t.rel_error, m));
        }
        println!();
    }
    println!("\nmean |count - truth| / truth, %");
    println!("{:<36} {:>6} {:>8} {:>8}", "group", "traces", "thesis", "windowed");
    let row = |name: &str, g: &oxford::GroupError| {
        println!("{:<36} {:>6} {:>8.2} {:>8.2}", name, g.traces, pct(&g.mean_rel_error, "thesis"), pct(&g.mean_rel_error, "windowed"));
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
