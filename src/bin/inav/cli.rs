//! Command line: `inav replay`, `inav eval` and the per-stage tools (`attitude`, `calibrate`,
//! `steps`, `stride-eval`, `foot`). A client of the library's public API only.
use clap::{Parser, Subcommand};
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{build_report, default_methods, evaluate_recording_with};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::pipeline::{PipelineSettings, Replay};
use inertial_nav::sample::Recording;
use inertial_nav::svg::{error_cdf_svg, trajectory_svg, TrajectoryFigure};
use inertial_nav::synthetic;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(name = "inav", version, about = "Indoor pedestrian navigation from phone motion sensors")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the pipeline over a log and print a summary.
    Replay {
        /// Log file (GetSensorData .txt/.txt.gz, or x-io CSV). Omit with --synthetic.
        file: Option<PathBuf>,
        /// Replay the embedded synthetic walk instead of a file.
        #[arg(long)]
        synthetic: bool,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// Write the trajectory (with landmarks) as SVG.
        #[arg(long, value_name = "OUT.svg")]
        svg: Option<PathBuf>,
        /// Sample rate for logs with no time column, Hz.
        #[arg(long, value_name = "HZ")]
        rate: Option<f64>,
        /// Step length, m.
        #[arg(long, value_name = "M")]
        step_length: Option<f64>,
        #[command(flatten)]
        stride: crate::stride::ReplayStrideArgs,
    },
    /// Score logs with ground truth (IPIN landmarks): landmark error statistics.
    Eval {
        /// Log files: IPIN GetSensorData logs (landmark errors), foot-mounted x-io CSVs (loop
        /// closure) and `oxford-steps` folders (step counts against `stats.csv`).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Kind of every input, or `auto` to detect each one.
        #[arg(long, default_value = "auto", value_parser = ["auto", "ipin", "foot", "oxford-steps"])]
        kind: String,
        /// Print one JSON object (the stable interface).
        #[arg(long)]
        json: bool,
        /// Landmark protocol: `start-pose` (start position and first bearing given) or
        /// `start-position` (start position only; heading from the magnetometer).
        #[arg(long, default_value = "start-pose", value_parser = ["start-pose", "start-position"])]
        protocol: String,
        /// Magnetic declination at the site, degrees east (IPIN 2023 site: +4.0), for `start-position`.
        #[arg(long, value_name = "DEG", default_value_t = 0.0, allow_negative_numbers = true)]
        declination: f64,
        /// Write one SVG per trial (estimate over landmarks) into this folder.
        #[arg(long, value_name = "DIR")]
        svg: Option<PathBuf>,
        /// Sample rate for logs with no time column, Hz.
        #[arg(long, value_name = "HZ")]
        rate: Option<f64>,
        #[command(flatten)]
        stride: crate::stride::EvalStrideArgs,
    },
    /// Step-length models: calibrate K on training logs, report distance and landmark errors.
    StrideEval(crate::stride::StrideEvalArgs),
    /// Foot-mounted IMU dead reckoning (zero-velocity updates) with loop-closure metrics.
    Foot {
        /// Log file (x-io CSV, or any log with accelerometer and gyroscope).
        file: PathBuf,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// Integration method.
        #[arg(long, default_value = "eskf", value_parser = ["zupt", "eskf", "eskf-smooth"])]
        method: String,
        /// Sample rate for logs with no time column, Hz.
        #[arg(long, value_name = "HZ")]
        rate: Option<f64>,
        /// Write the horizontal trajectory as SVG.
        #[arg(long, value_name = "OUT.svg")]
        svg: Option<PathBuf>,
        /// Stance detector.
        #[arg(long, default_value = "shoe", value_parser = ["shoe", "magnitude"])]
        detector: String,
        /// SHOE detector threshold (default: the library's).
        #[arg(long, value_name = "GAMMA")]
        shoe_threshold: Option<f64>,
        /// Kalman filter without the zero-angular-rate updates when standing still (the plain
        /// OpenShoe filter).
        #[arg(long)]
        no_zaru: bool,
    },
    /// Count steps in an accelerometer log, or score the step detectors on the Oxford traces.
    Steps(crate::steps::StepsArgs),
    /// Run the attitude filter alone: quaternions per update (--csv) or a summary.
    Attitude(crate::attitude::AttitudeArgs),
    /// Fit the calibrations on each log's calibration phase (before the first landmark) and
    /// report how much they help.
    Calibrate {
        /// Log files with landmarks (IPIN GetSensorData).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

fn load(path: &Path, rate: Option<f64>) -> Result<Recording, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    read_log(&bytes, &ReaderSettings { rate_hz: rate }).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes an output file, creating its folder first.
pub(crate) fn write_text(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_svg(path: &Path, fig: &TrajectoryFigure<'_>) -> Result<(), String> {
    let svg = trajectory_svg(fig)?;
    write_text(path, &svg)
}

/// Runs the CLI; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("inav: error: {e}");
            1
        }
    }
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Foot { file, json, method, rate, svg, detector, shoe_threshold, no_zaru } => {
            crate::foot::run(&crate::foot::FootArgs { file: &file, json, method: &method, rate, svg: svg.as_deref(), detector: &detector, shoe_threshold, zaru: !no_zaru })
        }
        Command::Attitude(args) => crate::attitude::run(args),
        Command::Replay { file, synthetic: synth, json, svg, rate, step_length, stride } => {
            let (rec, truth) = match (file, synth) {
                (None, true) => {
                    let w = synthetic::default_walk();
                    let truth: Vec<(f64, f64)> = w.truth.iter().map(|p| (p.x_m, p.y_m)).collect();
                    (w.recording, truth)
                }
                (Some(f), false) => (load(&f, rate)?, Vec::new()),
                _ => return Err("give either a FILE or --synthetic".into()),
            };
            let mut settings = PipelineSettings::default();
            if let Some(l) = step_length {
                settings.stride.step_length_m = l;
            }
            if let Some(k) = crate::stride::apply_replay(&stride, &mut settings, &rec)? {
                // Keep stdout one JSON object with --json.
                let line = format!("k          {k:.4} ({} model, calibrated on this walk)", stride.stride.name());
                if json { eprintln!("{line}") } else { println!("{line}") }
            }
            let replay = Replay::run(&rec, settings);
            let s = replay.summary();
            if json {
                println!("{}", serde_json::to_string(&s).map_err(|e| e.to_string())?);
            } else {
                println!("duration   {:.1} s", s.duration_s);
                println!("steps      {}", s.steps);
                println!("distance   {:.2} m", s.distance_m);
                println!("final      east {:.3} m, north {:.3} m", s.final_x_m, s.final_y_m);
                println!("heading    {:.1}° (counter-clockwise from east)", s.final_heading_deg);
                println!("rejected   {} samples", s.rejected);
            }
            if let Some(out) = svg {
                let est: Vec<(f64, f64)> = replay.pipeline.trajectory().points().map(|p| (p.x_m, p.y_m)).collect();
                // Landmarks are drawn in the estimate's frame after start-pose alignment when the log has them.
                let lms = rec.landmarks();
                let (est, lm_en) = match inertial_nav::eval::evaluate_start_pose(replay.pipeline.trajectory(), &lms) {
                    Ok(r) => (r.aligned_path.iter().map(|p| (p.1, p.2)).collect(), r.landmarks_en.iter().map(|p| (p.1, p.2)).collect()),
                    Err(_) => (est, Vec::new()),
                };
                write_svg(&out, &TrajectoryFigure { title: "inav replay", estimate: &est, truth: &truth, landmarks: &lm_en })?;
            }
            Ok(())
        }
        Command::Eval { files, kind, json, protocol, declination, svg, rate, stride } => {
            // Split the inputs by kind: landmark logs go through the method table below.
            let mut foot_files = Vec::new();
            let mut oxford_dirs = Vec::new();
            let mut landmark_files = Vec::new();
            for f in files {
                match classify(&f, &kind)? {
                    InputKind::Landmarks => landmark_files.push(f),
                    InputKind::Foot => foot_files.push(f),
                    InputKind::OxfordSteps => oxford_dirs.push(f),
                }
            }
            let files = landmark_files;
            let proto = match protocol.as_str() {
                "start-position" => Protocol::StartPosition { declination_rad: declination.to_radians() },
                _ => Protocol::StartPose,
            };
            let mut methods = default_methods();
            methods.extend(crate::stride::eval_methods(&stride, rate)?);
            if let Some(dir) = &svg {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            let mut trials = Vec::new();
            let mut cdf: Vec<(String, Vec<f64>)> = Vec::new();
            for f in &files {
                let res = load(f, rate).and_then(|rec| evaluate_recording_with(&rec, &methods, proto));
                if let (Some(dir), Ok(results)) = (&svg, &res) {
                    for o in results {
                        let (name, r) = (o.name, &o.landmarks);
                        let est: Vec<(f64, f64)> = r.aligned_path.iter().map(|p| (p.1, p.2)).collect();
                        let lms: Vec<(f64, f64)> = r.landmarks_en.iter().map(|p| (p.1, p.2)).collect();
                        let stem = f.file_name().map(|s| s.to_string_lossy().replace(".txt.gz", "").replace(".txt", "")).unwrap_or_default();
                        let title = format!("{stem} ({name})");
                        write_svg(&dir.join(format!("{stem}_{name}.svg")), &TrajectoryFigure { title: &title, estimate: &est, truth: &lms, landmarks: &lms })?;
                    }
                }
                if let Ok(results) = &res {
                    for o in results {
                        let e = o.landmarks.errors.iter().map(|e| e.error_m);
                        match cdf.iter_mut().find(|(n, _)| n == o.name) {
                            Some((_, v)) => v.extend(e),
                            None => cdf.push((o.name.to_string(), e.collect())),
                        }
                    }
                }
                trials.push((f.display().to_string(), res));
            }
            if let Some(dir) = &svg {
                let title = format!("landmark error CDF, {} trials, protocol {}", files.len(), proto.name());
                let doc = error_cdf_svg(&title, &cdf)?;
                let p = dir.join(format!("cdf_{}.svg", proto.name()));
                std::fs::write(&p, doc).map_err(|e| format!("{}: {e}", p.display()))?;
            }
            let report = build_report(proto.name(), trials);
            let foot = foot_files.iter().map(|f| foot_trial(f, rate)).collect::<Result<Vec<_>, _>>()?;
            let steps = oxford_dirs.iter().map(|d| crate::steps::eval_oxford(d)).collect::<Result<Vec<_>, _>>()?;
            if json {
                let mut v = serde_json::to_value(&report).map_err(|e| e.to_string())?;
                if !foot.is_empty() {
                    v["foot"] = serde_json::to_value(&foot).map_err(|e| e.to_string())?;
                }
                if let [one] = steps.as_slice() {
                    v["step_counts"] = serde_json::to_value(one).map_err(|e| e.to_string())?;
                } else if !steps.is_empty() {
                    v["step_counts"] = serde_json::to_value(&steps).map_err(|e| e.to_string())?;
                }
                println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
            } else {
                for t in &foot {
                    for (m, s) in &t.methods {
                        println!("{} ({m}): closure {:.3} m, path {:.2} m, {} steps", t.file, s.closure_m, s.path_m, s.steps);
                    }
                }
                for r in &steps {
                    println!("{}", serde_json::to_string(r).map_err(|e| e.to_string())?);
                }
                for t in &report.trials {
                    match (&t.error, t.methods.get("pdr")) {
                        (Some(e), _) => println!("{}: {e}", t.file),
                        (None, Some(s)) => println!("{}: n {} mean {:.2} m p50 {:.2} p90 {:.2}", t.file, s.landmarks.n, s.landmarks.mean_m, s.landmarks.p50_m, s.landmarks.p90_m),
                        _ => println!("{}: no landmarks scored", t.file),
                    }
                }
                for (m, r) in &report.methods {
                    let s = &r.landmarks;
                    print!("{m} ({}): n {} mean {:.2} m p50 {:.2} p75 {:.2} p90 {:.2} max {:.2}", report.protocol, s.n, s.mean_m, s.p50_m, s.p75_m, s.p90_m, s.max_m);
                    if let Some(h) = r.heading_error_deg {
                        print!(" | heading p50 {:.1}° p75 {:.1}° p90 {:.1}°", h.p50, h.p75, h.p90);
                    }
                    if let Some(p) = r.phone_heading_rms_deg {
                        print!(" | vs phone RMS {p:.1}°");
                    }
                    println!();
                }
            }
            Ok(())
        }
        Command::StrideEval(args) => crate::stride::stride_eval(&args),
        Command::Steps(args) => crate::steps::run(args),
        Command::Calibrate { files, json } => crate::calibrate::run(&files, json),
    }
}

/// What `inav eval` does with an input.
enum InputKind {
    Landmarks,
    Foot,
    OxfordSteps,
}

fn classify(path: &Path, kind: &str) -> Result<InputKind, String> {
    Ok(match kind {
        "ipin" => InputKind::Landmarks,
        "foot" => InputKind::Foot,
        "oxford-steps" => InputKind::OxfordSteps,
        _ if path.is_dir() => InputKind::OxfordSteps,
        _ => {
            let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
            match inertial_nav::io::detect_kind(&bytes) {
                Ok(inertial_nav::sample::LogKind::XioCsv) => InputKind::Foot,
                _ => InputKind::Landmarks,
            }
        }
    })
}

/// One foot-mounted log scored by every foot method.
#[derive(serde::Serialize)]
struct FootTrial {
    file: String,
    methods: std::collections::BTreeMap<String, inertial_nav::foot::offline::FootSummary>,
}

fn foot_trial(path: &Path, rate: Option<f64>) -> Result<FootTrial, String> {
    use inertial_nav::foot::{offline::track_log, FootMethod, FootSettings};
    let rec = load(path, rate)?;
    let mut methods = std::collections::BTreeMap::new();
    for (name, method, smooth, zaru) in [
        ("zupt-reset", FootMethod::ZuptReset, false, false),
        ("eskf", FootMethod::Eskf, false, true),
        ("eskf-smooth", FootMethod::Eskf, true, true),
        ("eskf-no-zaru", FootMethod::Eskf, false, false),
    ] {
        let mut s = FootSettings::default();
        (s.method, s.smooth) = (method, smooth);
        s.eskf.zaru = zaru;
        methods.insert(name.to_string(), track_log(&rec, &s).summary);
    }
    Ok(FootTrial { file: path.display().to_string(), methods })
}
