//! `inav eval`: scores logs against their ground truth: IPIN logs and ms-indoor walks by landmark
//! errors (every method of the table), foot-mounted x-io CSVs by loop closure, Oxford folders by
//! step counts.
use crate::args::{ProtocolArgs, ReadArgs, ScoringArgs};
use crate::load::{load_with, log_kind};
use crate::output::{create_dir, json, write_cdf_svg, write_trajectory_svg};
use crate::stride_args::{eval_methods, EvalStrideArgs};
use clap::{Args, ValueEnum};
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::foot_trials::{foot_methods, foot_trial_with_model, read_foot_log};
use inertial_nav::eval::report::{ablation_methods, build_report, default_methods, evaluate_recording_on_plan, EvalReport, Method, MethodOutcome, Scoring, StepCounts};
use inertial_nav::map::FloorPlan;
use std::sync::Arc;
use inertial_nav::eval::step_count::eval_oxford;
use inertial_nav::eval::EvalError;
use crate::models;
use inertial_nav::nav::map_aided::ParticleSettings;
use inertial_nav::nav::{FusedSettings, HandheldSettings, LearnedMethod, LearnedSettings, NavSettings};
use inertial_nav::sample::LogKind;
use inertial_nav::svg::TrajectoryFigure;
use std::path::{Path, PathBuf};

/// Arguments of `inav eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// Log files: IPIN GetSensorData logs and ms-indoor walks (landmark errors), foot-mounted
    /// logs (x-io CSVs: loop closure; PyShoe trials: motion capture; any foot log with a
    /// `_gcp.csv` footprint file beside it: footprints) and `oxford-steps` folders (step counts
    /// against `stats.csv`).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Kind of every input, or `auto` to detect each one.
    #[arg(long, value_enum, default_value_t = Kind::Auto)]
    kind: Kind,
    /// Print one JSON object (the stable interface).
    #[arg(long)]
    json: bool,
    /// `--protocol`, `--declination`.
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// Write one SVG per trial (estimate over landmarks) into this folder.
    #[arg(long, value_name = "DIR")]
    svg: Option<PathBuf>,
    /// `--rate`, `--skip-bad-lines`, `--raw-gyro`.
    #[command(flatten)]
    read: ReadArgs,
    /// `--sensors`, `--live`, `--smoothed`.
    #[command(flatten)]
    scoring: ScoringArgs,
    /// Add a learned method with its shipped model: `dl-heading` (the thesis's model, trained
    /// on all 40 IPIN walks), `dl-velocity` (the generalising model), `fused-dl` (`fused` with
    /// the shipped `dl-velocity` model's speed measuring the step-length scale). Repeatable.
    #[arg(long, value_enum, value_name = "METHOD")]
    method: Vec<LearnedArg>,
    /// Add the learned method of this model file (metadata JSON, its weight file beside it; its
    /// output decides the method, e.g. a cross-validation fold's model). Repeatable.
    #[arg(long, value_name = "FILE.json")]
    model: Vec<PathBuf>,
    /// Learned methods: integrate the model's velocity in windows without a detected step too
    /// (by default such a window is standing still).
    #[arg(long)]
    no_step_gate: bool,
    /// `dl-velocity`: the heading its velocity is turned by: the MARG attitude as it is at each
    /// window, or the gyroscope's with the field's offset fitted over the walk (a better path, a
    /// worse live position on long walks; docs/learned.md).
    #[arg(long, value_enum, default_value = "attitude")]
    velocity_heading: crate::args::VelocityHeadingArg,
    /// Score only these methods (comma-separated names, e.g. `pdr,dl-velocity`).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    only: Vec<String>,
    /// Also score `fused` with each aid removed in turn (`fused-no-mag`, `fused-no-zaru`,
    /// `fused-no-hde`, `fused-no-bias`), to measure each one's contribution.
    #[arg(long)]
    ablation: bool,
    /// Foot logs: also score the learned foot-mounted method `dl-foot` with this model (a
    /// `dl-velocity` model trained on foot-mounted windows, e.g. `out/models/foot-velocity-speed.json`;
    /// training/README.md), at the default filter's stance phases.
    #[arg(long, value_name = "FILE.json")]
    foot_model: Option<PathBuf>,
    /// Landmark logs: the fixed step length of every step method (`pdr` and its variants,
    /// `fused` and its ablations, `fused-dl`), m, to compare heading sources at one step length
    /// (e.g. the K that `inav stride-eval` calibrates on the tuning walks). Default: each
    /// method's own (0.7 m). The `--stride` methods keep their models.
    #[arg(long, value_name = "M")]
    step_length: Option<f64>,
    /// `--stride`, `--calibrate-on`, `--body-height`.
    #[command(flatten)]
    stride: EvalStrideArgs,
    /// Landmark logs: the floor plan, `auto` (each walk's folder's `geojson_map.json`, as
    /// ms-indoor has it) or a GeoJSON file. Adds the map-aided methods (`map-gyro`, the default
    /// with a plan, `map-fused-dl`, `map-fused`, `map-pdr`; `map-gyro-dl` with `--map-model`), started at landmark 1; and, the plan being
    /// north-up, lets `--protocol start-position` score floor-plan waypoints.
    #[arg(long, value_name = "auto|FILE")]
    map: Option<String>,
    /// Particles of the map-aided methods (10 to 20000). Default 1000.
    #[arg(long, value_name = "N")]
    particles: Option<usize>,
    /// The map-aided methods' particle settings as JSON, any subset of their fields
    /// (docs/settings.md, "Map-aided"), e.g. `{"wall_weight":0.001}`: for tuning sweeps.
    #[arg(long, value_name = "JSON")]
    particle_settings: Option<String>,
    /// With `--map`: also score `map-gyro-dl`, the gyroscope's steps as long as this
    /// `dl-velocity` model's speed (metadata JSON, its weights beside it; e.g. a fold model that
    /// never saw the walks scored).
    #[arg(long, value_name = "FILE")]
    map_model: Option<PathBuf>,
    /// With `--map`: names (or `type`/`category` values) of the plan's polygons that are walkable
    /// rather than obstacles, comma-separated (docs/map.md, "Which polygons block").
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    open_names: Vec<String>,
}

/// The map-aided methods: `map-gyro` (the handheld steps on the gyroscope's heading, the
/// default with a plan: `HandheldSettings::gyro_heading`), `map-fused-dl` (the fused filter with
/// the shipped model's speed), `map-fused` and `map-pdr`.
pub fn map_methods(particles: Option<usize>, json: Option<&str>, declination_deg: f64) -> Result<Vec<Method>, String> {
    use inertial_nav::nav::map_aided::{MapMotion, MapSettings};
    let p = particle_settings(ParticleSettings { history_steps: 4096, ..ParticleSettings::default() }, particles, json)?;
    let fused = MapSettings { motion: MapMotion::Fused(FusedSettings::default()), particles: p, declination_deg, ..MapSettings::default() };
    let pdr = MapSettings { motion: MapMotion::Handheld(HandheldSettings::default()), ..fused };
    let gyro = MapSettings { motion: MapMotion::Handheld(HandheldSettings::gyro_heading()), ..fused };
    Ok(vec![
        Method { name: "map-gyro", settings: NavSettings::Map(gyro), model: None },
        Method { name: "map-fused-dl", settings: NavSettings::Map(fused), model: Some(models::shipped(LearnedMethod::DlVelocity)?) },
        Method { name: "map-fused", settings: NavSettings::Map(fused), model: None },
        Method { name: "map-pdr", settings: NavSettings::Map(pdr), model: None },
    ])
}

/// `map-gyro-dl` ([`MapSettings::gyro_speed`]) with `model`, under the same `--particles` and
/// `--particle-settings` as the other map-aided methods.
pub fn map_speed_method(model: Arc<inertial_nav::model::learned_model::LearnedModel>, particles: Option<usize>, json: Option<&str>, declination_deg: f64) -> Result<Method, String> {
    use inertial_nav::nav::map_aided::MapSettings;
    let d = MapSettings::gyro_speed();
    let p = particle_settings(ParticleSettings { history_steps: 4096, ..d.particles }, particles, json)?;
    Ok(Method { name: "map-gyro-dl", settings: NavSettings::Map(MapSettings { particles: p, declination_deg, ..d }), model: Some(model) })
}

/// `base` with the fields `json` names (any subset) and `particles` set.
pub fn particle_settings(base: ParticleSettings, particles: Option<usize>, json: Option<&str>) -> Result<ParticleSettings, String> {
    let p = match json {
        Some(j) => serde_json::from_str(j).map_err(|e| e.to_string()).and_then(|g| base.with_fields(&g)).map_err(|e| format!("--particle-settings: {e}"))?,
        None => base,
    };
    Ok(ParticleSettings { particles: particles.unwrap_or(p.particles), ..p })
}

/// The plan of landmark log `f` under `--map` (`auto`: its folder's `geojson_map.json`), read
/// once per file.
fn plan_for(f: &Path, map: Option<&str>, open_names: &[String], cache: &mut std::collections::HashMap<PathBuf, Arc<FloorPlan>>) -> Result<Option<Arc<FloorPlan>>, EvalError> {
    let Some(map) = map else { return Ok(None) };
    let path = if map == "auto" { f.parent().unwrap_or(Path::new(".")).join("geojson_map.json") } else { PathBuf::from(map) };
    if let Some(p) = cache.get(&path) {
        return Ok(Some(p.clone()));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| EvalError::Plan(inertial_nav::map::PlanError::NotGeoJson(format!("{}: {e}", path.display()))))?;
    let read = inertial_nav::map::geojson::ReadSettings { open_names: open_names.to_vec(), ..Default::default() };
    let plan = Arc::new(FloorPlan::from_geojson(&text, &read)?);
    cache.insert(path, plan.clone());
    Ok(Some(plan))
}

/// `--method`: a learned method.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LearnedArg {
    DlHeading,
    DlVelocity,
    FusedDl,
}

// The value enums' variants have no doc comments: clap would print them as per-value help and
// change the `--help` layout.

/// `--kind`: `auto` (a folder is an Oxford folder, an x-io CSV a foot log, anything else an IPIN
/// log or an ms-indoor walk, told apart by the reader), or `ipin`, `ms-indoor`, `foot` or
/// `oxford-steps` for every input (`ipin` and `ms-indoor` both mean: score at the landmarks).
#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    Auto,
    Ipin,
    MsIndoor,
    Foot,
    OxfordSteps,
}

/// `--step-length`: the fixed step length `l` (m) of every step method but those named in `keep`
/// (checked with the other settings when each method is built: StrideSettings::validate).
pub fn set_step_length(methods: &mut [Method], l: f64, keep: &[&str]) {
    for m in methods.iter_mut().filter(|m| !keep.contains(&m.name)) {
        match &mut m.settings {
            NavSettings::Handheld(h) => h.stride.step_length_m = l,
            NavSettings::Fused(f) => f.handheld.stride.step_length_m = l,
            NavSettings::Map(s) => {
                use inertial_nav::nav::map_aided::{MapMotion, MapSettings};
                s.motion = match s.motion {
                    MapMotion::Fused(mut f) => {
                        f.handheld.stride.step_length_m = l;
                        MapMotion::Fused(f)
                    }
                    MapMotion::Handheld(mut h) => {
                        h.stride.step_length_m = l;
                        MapMotion::Handheld(h)
                    }
                    // As `inav replay` and the page: a fixed step named beside the speed.
                    MapMotion::HandheldSpeed(mut h) => {
                        h.stride.step_length_m = l;
                        MapSettings::speed_motion(h, true)
                    }
                };
            }
            NavSettings::Learned(_) | NavSettings::Foot(_) => {}
        }
    }
}

/// Adds every method's landmark errors of one trial to the pooled CDF curves (one per method).
pub fn pool_errors(cdf: &mut Vec<(String, Vec<f64>)>, outcomes: &[MethodOutcome]) {
    for o in outcomes {
        let e = o.landmarks.errors.iter().map(|e| e.error_m);
        match cdf.iter_mut().find(|(n, _)| n == o.name) {
            Some((_, v)) => v.extend(e),
            None => cdf.push((o.name.to_string(), e.collect())),
        }
    }
}

/// What `inav eval` does with an input.
enum InputKind {
    /// IPIN log or ms-indoor walk: landmark errors of every method.
    Landmarks,
    /// Foot-mounted log: loop closure of every foot method.
    Foot,
    /// Oxford step-counter folder: step counts against `stats.csv`.
    OxfordSteps,
}

/// Runs `inav eval`.
/// `fused-dl`: the fused filter with the shipped `dl-velocity` model (the default method).
fn fused_dl() -> Result<Method, String> {
    Ok(Method { name: "fused-dl", settings: NavSettings::Fused(FusedSettings::default()), model: Some(models::shipped(LearnedMethod::DlVelocity)?) })
}

pub fn run(args: EvalArgs) -> Result<(), String> {
    // Split the inputs by kind: landmark logs go through the method table.
    let mut foot_files = Vec::new();
    let mut oxford_dirs = Vec::new();
    let mut landmark_files = Vec::new();
    for f in args.files {
        match classify(&f, args.kind)? {
            InputKind::Landmarks => landmark_files.push(f),
            InputKind::Foot => foot_files.push(f),
            InputKind::OxfordSteps => oxford_dirs.push(f),
        }
    }
    let proto = args.protocol.protocol();
    let mut methods = default_methods();
    let stride_methods = eval_methods(&args.stride, args.read.rate.hz)?;
    let stride_names: Vec<&'static str> = stride_methods.iter().map(|m| m.name).collect();
    methods.extend(stride_methods);
    if args.ablation {
        methods.extend(ablation_methods());
    }
    let mut learned = Vec::new();
    for m in &args.method {
        let method = match m {
            LearnedArg::DlHeading => LearnedMethod::DlHeading,
            LearnedArg::DlVelocity => LearnedMethod::DlVelocity,
            LearnedArg::FusedDl => {
                methods.push(fused_dl()?);
                continue;
            }
        };
        learned.push((method, models::shipped(method)?));
    }
    for path in &args.model {
        learned.push(models::load(path)?);
    }
    // The default method is always scored (docs/live.md, "The default").
    if !methods.iter().any(|m| m.name == inertial_nav::nav::DEFAULT_METHOD) {
        methods.push(fused_dl()?);
    }
    for (method, model) in learned {
        if methods.iter().any(|m| m.name == method.name()) {
            return Err(format!("{} given twice (one model per learned method and run)", method.name()));
        }
        let settings = LearnedSettings { step_gate: !args.no_step_gate, heading: args.velocity_heading.heading(), ..LearnedSettings::new(method) };
        methods.push(Method { name: method.name(), settings: NavSettings::Learned(settings), model: Some(model) });
    }
    // The `--stride` models on the plan (`map-gyro-<model>`, `map-gyro-dl-<model>`), which keep
    // their models under `--step-length` as `pdr-<model>` does.
    let mut keep_models: Vec<&'static str> = Vec::new();
    if args.map.is_some() {
        let declination_deg = match proto {
            Protocol::StartPosition { declination_rad } => declination_rad.to_degrees(),
            Protocol::StartPose => 0.0,
        };
        let maps = map_methods(args.particles, args.particle_settings.as_deref(), declination_deg)?;
        // `--stride` models on the plan: `map-gyro-<model>`, the gyroscope's heading with that
        // step length (its K calibrated with `--calibrate-on` as for `pdr-<model>`).
        let gyro = maps.iter().find_map(|m| match (m.name, m.settings) {
            ("map-gyro", NavSettings::Map(g)) => Some(g),
            _ => None,
        });
        let on_plan: Vec<Method> = methods
            .iter()
            .filter(|m| stride_names.contains(&m.name))
            .filter_map(|sm| match (sm.settings, gyro) {
                (NavSettings::Handheld(h), Some(g)) => {
                    let motion = inertial_nav::nav::map_aided::MapMotion::Handheld(h.with_gyro_heading());
                    // A CLI run's method names live for the run.
                    let name: &'static str = Box::leak(format!("map-gyro-{}", sm.name.trim_start_matches("pdr-")).into_boxed_str());
                    Some(Method { name, settings: NavSettings::Map(inertial_nav::nav::map_aided::MapSettings { motion, ..g }), model: None })
                }
                _ => None,
            })
            .collect();
        if let Some(path) = &args.map_model {
            let (method, model) = models::load(path)?;
            if method != LearnedMethod::DlVelocity {
                return Err(format!("--map-model {}: a {} model, not dl-velocity", path.display(), method.name()));
            }
            let speed = map_speed_method(model, args.particles, args.particle_settings.as_deref(), declination_deg)?;
            // And each `--stride` model under the speed (`map-gyro-dl-<model>`): the particles
            // not on the speed take that model's length instead of the fixed step.
            for m in &on_plan {
                if let (NavSettings::Map(g), NavSettings::Map(base)) = (m.settings, speed.settings) {
                    let inertial_nav::nav::map_aided::MapMotion::Handheld(h) = g.motion else { continue };
                    let name: &'static str = Box::leak(m.name.replacen("map-gyro-", "map-gyro-dl-", 1).into_boxed_str());
                    let motion = inertial_nav::nav::map_aided::MapMotion::HandheldSpeed(h);
                    methods.push(Method { name, settings: NavSettings::Map(inertial_nav::nav::map_aided::MapSettings { motion, ..base }), model: speed.model.clone() });
                }
            }
            methods.push(speed);
        }
        keep_models.extend(methods.iter().chain(&on_plan).map(|m| m.name).filter(|n| n.starts_with("map-gyro-") && *n != "map-gyro-dl"));
        methods.extend(on_plan);
        methods.extend(maps);
    } else if args.particles.is_some() || args.particle_settings.is_some() || !args.open_names.is_empty() {
        return Err("--particles, --particle-settings and --open-names apply with --map".into());
    }
    if let Some(l) = args.step_length {
        set_step_length(&mut methods, l, &[stride_names.as_slice(), keep_models.as_slice()].concat());
    }
    if !args.only.is_empty() {
        if let Some(n) = args.only.iter().find(|n| !methods.iter().any(|m| m.name == n.as_str())) {
            let names: Vec<&str> = methods.iter().map(|m| m.name).collect();
            return Err(format!("--only {n}: no such method (methods: {})", names.join(", ")));
        }
        methods.retain(|m| args.only.iter().any(|n| n == m.name));
    }
    let reader = args.read.reader();
    let trials = landmark_trials(&landmark_files, &methods, proto, args.scoring.scoring(), args.svg.as_deref(), &reader, args.scoring.browser(), args.map.as_deref(), &args.open_names)?;
    let foot_model = match &args.foot_model {
        Some(p) => Some(crate::models::load(p)?.1),
        None => None,
    };
    let foot = foot_files
        .iter()
        .map(|f| {
            let (rec, truth) = read_foot_log(f, &reader)?;
            foot_trial_with_model(&f.display().to_string(), &rec, truth.as_ref(), &foot_methods(), foot_model.clone()).map_err(EvalError::from)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    if let Some(dir) = args.svg.as_deref() {
        write_foot_cdfs(dir, &foot)?;
    }
    let steps = oxford_dirs
        .iter()
        .map(|d| eval_oxford(d, &HandheldSettings::default()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let name = args.scoring.scoring().report_name(proto.name());
    let mut report = build_report(&name, trials, foot, steps);
    if args.map.is_some() {
        // With a plan the CLI, the page and the `Navigator` run the map-aided method.
        report.default_method = inertial_nav::nav::DEFAULT_METHOD_ON_PLAN;
    }
    if args.json {
        println!("{}", report.to_json_pretty());
    } else {
        print_text(&report)?;
    }
    // The report is printed either way (it says why each input was not scored), but a run that
    // scored nothing is a failure for scripts.
    if !report.scored_anything() {
        let why = report.trials.iter().find_map(|t| t.error.as_deref()).unwrap_or("no input could be scored");
        return Err(format!("nothing was scored (the first reason: {why})"));
    }
    Ok(())
}

/// Resolves `--kind` for one input; `auto` reads the file to detect its kind.
fn classify(path: &Path, kind: Kind) -> Result<InputKind, String> {
    Ok(match kind {
        Kind::Ipin | Kind::MsIndoor => InputKind::Landmarks,
        Kind::Foot => InputKind::Foot,
        Kind::OxfordSteps => InputKind::OxfordSteps,
        Kind::Auto if path.is_dir() => InputKind::OxfordSteps,
        Kind::Auto => match log_kind(path).map_err(|e| e.to_string())? {
            Some(LogKind::XioCsv | LogKind::PyShoeCsv | LogKind::LordCsv) => InputKind::Foot,
            _ => InputKind::Landmarks,
        },
    })
}

/// The outcome of one landmark log with every method (`Err`: it could not be loaded or scored).
type Trial = (String, Result<Vec<MethodOutcome>, EvalError>);

/// Scores every landmark log with every method; with `svg`, draws each (log, method) and the
/// pooled error CDF into that folder. A log that fails to load or score is a failed trial in the
/// report, not an error.
#[allow(clippy::too_many_arguments)]
fn landmark_trials(files: &[PathBuf], methods: &[Method], proto: Protocol, scoring: Scoring, svg: Option<&Path>, reader: &inertial_nav::io::ReaderSettings, browser: bool, map: Option<&str>, open_names: &[String]) -> Result<Vec<Trial>, String> {
    let mut plans = std::collections::HashMap::new();
    if let Some(dir) = svg {
        create_dir(dir)?;
    }
    let mut trials = Vec::new();
    let mut cdf: Vec<(String, Vec<f64>)> = Vec::new();
    for f in files {
        let view = |rec| if browser { inertial_nav::live::browser_view(&rec, &inertial_nav::live::BrowserView::default()) } else { rec };
        // The plan and landmark 1's place on it (the figures' frame is around landmark 1).
        let mut plan_at = None;
        let res = plan_for(f, map, open_names, &mut plans).and_then(|plan| {
            let rec = load_with(f, reader).map_err(EvalError::from).map(view)?;
            if let (Some(p), Some(l)) = (&plan, rec.landmarks().first()) {
                plan_at = p.position_of(&l.position).map(|a| (p.clone(), (-a.0, -a.1)));
            }
            evaluate_recording_on_plan(&rec, methods, proto, scoring, plan.as_ref())
        });
        let plan_svg = plan_at.as_ref().map(|(p, o)| (p.as_ref(), *o));
        if let (Some(dir), Ok(results)) = (svg, &res) {
            for o in results {
                let (name, r) = (o.name, &o.landmarks);
                let est: Vec<(f64, f64)> = r.aligned_path.iter().map(|p| (p.1, p.2)).collect();
                let lms: Vec<(f64, f64)> = r.landmarks_en.iter().map(|p| (p.1, p.2)).collect();
                let stem = f.file_name().map(|s| s.to_string_lossy().replace(".txt.gz", "").replace(".txt", "")).unwrap_or_default();
                let title = format!("{stem} ({name})");
                write_trajectory_svg(&dir.join(format!("{stem}_{name}.svg")), &TrajectoryFigure { title: &title, estimate: &est, truth: &lms, landmarks: &lms, plan: plan_svg })?;
            }
        }
        if let Ok(results) = &res {
            pool_errors(&mut cdf, results);
        }
        trials.push((f.display().to_string(), res));
    }
    if let (Some(dir), false) = (svg, files.is_empty()) {
        let title = format!("landmark error CDF, {} trials, protocol {}", files.len(), proto.name());
        write_cdf_svg(&dir.join(format!("cdf_{}.svg", proto.name())), &title, &cdf)?;
    }
    Ok(trials)
}

/// The foot logs' error CDFs per truth kind and method (the scored stances): metres and % of the
/// distance walked, `cdf_foot_<kind>_m.svg` and `cdf_foot_<kind>_pct.svg` in `dir`.
fn write_foot_cdfs(dir: &Path, foot: &[inertial_nav::eval::foot_trials::FootTrial]) -> Result<(), String> {
    for kind in ["footprints", "mocap"] {
        let trials: Vec<_> = foot.iter().filter(|t| t.truth == Some(kind)).collect();
        if trials.is_empty() {
            continue;
        }
        create_dir(dir)?;
        for (unit, pct) in [("m", false), ("pct", true)] {
            let mut curves: Vec<(String, Vec<f64>)> = Vec::new();
            for t in &trials {
                for (name, sc) in &t.scores {
                    let v = sc.scored().map(|e| if pct { e.error_pct } else { e.error_m });
                    match curves.iter_mut().find(|(n, _)| n == name) {
                        Some((_, c)) => c.extend(v),
                        None => curves.push((name.clone(), v.collect())),
                    }
                }
            }
            let what = if pct { "% of the distance walked" } else { "m" };
            let title = format!("foot error CDF ({what}), {} logs, truth: {kind}", trials.len());
            write_cdf_svg(&dir.join(format!("cdf_foot_{kind}_{unit}.svg")), &title, &curves)?;
        }
    }
    Ok(())
}

/// One line per foot log and method, per Oxford folder, per landmark trial, then the landmark
/// statistics per method.
fn print_text(report: &EvalReport) -> Result<(), String> {
    for t in &report.foot {
        for (m, s) in &t.methods {
            print!("{} ({m}): closure {:.3} m, path {:.2} m, {} steps", t.file, s.closure_m, s.path_m, s.steps);
            if let Some(sc) = t.scores.get(m) {
                print!(" | {} strides", sc.strides);
                if let Some(n) = sc.true_strides {
                    print!(" of {n} (missed {}, extra {})", sc.missed, sc.extra);
                }
                print!(", final error {:.2} m after {:.1} m", sc.final_error_m, sc.walked_m);
            }
            println!();
        }
        if let Some(e) = &t.score_error {
            println!("{}: not scored against its truth: {e}", t.file);
        }
    }
    for (kind, methods) in &report.foot_scores {
        for (m, s) in methods {
            print!("{kind} {m}: {} runs", s.runs);
            if let (Some(e), Some(p)) = (s.error_m, s.error_pct) {
                print!(", error p50 {:.2} p75 {:.2} p90 {:.2} m, p50 {:.2} p75 {:.2} p90 {:.2} % of distance", e.p50_m, e.p75_m, e.p90_m, p.p50_m, p.p75_m, p.p90_m);
            }
            println!(", strides missed {} extra {} of {}", s.missed, s.extra, s.true_strides);
        }
    }
    match &report.step_counts {
        Some(StepCounts::One(r)) => println!("{}", json(r)?),
        Some(StepCounts::Many(rs)) => {
            for r in rs {
                println!("{}", json(r)?);
            }
        }
        None => {}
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
        if let Some(d) = r.distance {
            print!(" | distance ratio p50 {:.3}, mean |error| {:.1} %", d.p50_ratio, d.mean_abs_error_pct);
        }
        println!();
    }
    Ok(())
}
