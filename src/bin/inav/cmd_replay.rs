//! `inav replay`: a navigation method over one log (or the synthetic walk), as a summary or
//! JSON, optionally drawn as SVG.
use crate::args::{ReadArgs, SensorsArg};
use crate::load::load_with;
use crate::output::{json, write_trajectory_svg};
use crate::stride_args::{apply_replay, ReplayStrideArgs};
use clap::{Args, ValueEnum};
use inertial_nav::eval::evaluate_start_pose;
use crate::models;
use inertial_nav::nav::{FootSettings, FusedSettings, HandheldSettings, LearnedMethod, LearnedSettings, NavSettings, Navigate, Navigator, Replay};
use inertial_nav::svg::TrajectoryFigure;
use inertial_nav::synthetic;
use std::path::PathBuf;

/// Arguments of `inav replay`.
#[derive(Args)]
pub struct ReplayArgs {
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
    /// `--rate`, `--skip-bad-lines`, `--raw-gyro`.
    #[command(flatten)]
    read: ReadArgs,
    /// Step length, m.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    step_length: Option<f64>,
    /// How the device is carried: `handheld` (steps, step length, heading) or `foot` (IMU on
    /// the shoe, zero-velocity updates; the step-length options do not apply).
    #[arg(long, value_enum, default_value_t = Mode::Handheld)]
    mode: Mode,
    /// Handheld method: `pdr` (steps, step length, heading), `dl-heading` (the thesis's model:
    /// the heading per window, PDR step lengths; needs the magnetometer) or `dl-velocity` (the
    /// generalising model: the walking velocity per window), `fused` (the steps and every
    /// map-free heading aid in one Kalman filter) or `fused-dl` (`fused` with the `dl-velocity`
    /// model's speed measuring the step-length scale; `--model` for another one) or `gyro`
    /// (`pdr` on the gyroscope's heading, held to magnetic north as it was at the start). Default
    /// `fused-dl`, the default everywhere (docs/live.md), and with `--map` `gyro`, the default on
    /// a plan (docs/map.md); with `--mode foot` none applies.
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Model file (metadata JSON, its weight file beside it) for the learned method, instead of
    /// the shipped one; its output decides the method. With `--map` (method `gyro`), a
    /// dl-velocity model's speed for a share of the particles: `map-gyro-dl`.
    #[arg(long, value_name = "FILE.json")]
    model: Option<PathBuf>,
    /// `dl-velocity`: the heading its velocity is turned by: the MARG attitude as it is at each
    /// window, or the gyroscope's with the field's offset fitted over the walk (a better path, a
    /// worse live position on long walks; docs/learned.md).
    #[arg(long, value_enum, default_value = "attitude")]
    velocity_heading: crate::args::VelocityHeadingArg,
    /// Replay only the samples from this log time on, s.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    from: Option<f64>,
    /// Replay only the samples up to this log time, s.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    to: Option<f64>,
    /// Which of the log's sensors to use: `all`, or `browser`: what a web page would have got
    /// (accelerometer and gyroscope at 60 Hz, rounded to 0.1 m/s² and 0.1 °/s; the device's
    /// orientation, e.g. a log's `AHRS` records, as the heading reference; no magnetometer).
    #[arg(long, value_enum, default_value_t = SensorsArg::All)]
    sensors: SensorsArg,
    /// With --json: add the trajectory as `"trajectory": [[t_s, x_m, y_m], …]`.
    #[arg(long)]
    trajectory: bool,
    /// Methods `fused` and `fused-dl`: the trajectory written (`--json --trajectory`, `--svg`)
    /// is the smoothed walk (each step's heading and scale as the whole walk tells them,
    /// `FusedNav::smoothed`) instead of the filter's path; ignored by other methods.
    #[arg(long)]
    smoothed: bool,
    /// `--stride`, `--stride-k`, `--body-height`, `--calibrate-distance`.
    #[command(flatten)]
    stride: ReplayStrideArgs,
    /// A floor plan (GeoJSON), or `auto` (the log's folder's `geojson_map.json`): the map-aided
    /// method on it, fed by `--method` (`gyro`, the default, with `--model` `map-gyro-dl`;
    /// `fused-dl`, `fused` or `pdr`), started at the log's
    /// first landmark with the magnetic heading less `--declination`; the output and `--svg`
    /// (which draws the plan under the walk) are in the plan's frame (docs/map.md).
    #[arg(long, value_name = "auto|FILE")]
    map: Option<String>,
    /// With `--map`: the site's magnetic declination, degrees east of true north (default: the
    /// World Magnetic Model's at the plan's centre today; 0 for a plan in metres).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    declination: Option<f64>,
    /// With `--map`: particles (default 1,000).
    #[arg(long, value_name = "N")]
    particles: Option<usize>,
    /// With `--map`: names (or `type`/`category` values) of the plan's polygons that are walkable
    /// rather than obstacles, comma-separated (docs/map.md, "Which polygons block").
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    open_names: Vec<String>,
    /// With `--map`: the particle settings as JSON, any subset of their fields (docs/settings.md,
    /// "Map-aided"), e.g. `{"seed":2}`, as `inav eval --particle-settings` takes them.
    #[arg(long, value_name = "JSON")]
    particle_settings: Option<String>,
}

/// `--method`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    Pdr,
    Gyro,
    DlHeading,
    DlVelocity,
    Fused,
    FusedDl,
}

/// `--mode`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    Handheld,
    Foot,
}

/// Runs `inav replay`.
pub fn run(args: ReplayArgs) -> Result<(), String> {
    // The synthetic walk brings its ground truth; a log has none to draw.
    let (rec, truth) = match (&args.file, args.synthetic) {
        (None, true) => {
            let w = synthetic::default_walk();
            let truth: Vec<(f64, f64)> = w.truth.iter().map(|p| (p.x_m, p.y_m)).collect();
            (w.recording, truth)
        }
        (Some(f), false) => {
            (load_with(f, &args.read.reader()).map_err(|e| e.to_string())?, Vec::new())
        }
        _ => return Err("give either a FILE or --synthetic".into()),
    };
    if args.trajectory && !args.json {
        return Err("--trajectory adds the trajectory to the JSON output: give --json too".into());
    }
    let mut rec = rec;
    if let (Some(a), Some(b)) = (args.from, args.to) {
        if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
            return Err(format!("--from {a} must be before --to {b}"));
        }
    }
    for (name, v) in [("--from", args.from), ("--to", args.to)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(format!("{name} must be a finite time in seconds"));
        }
    }
    rec.samples.retain(|s| {
        let t = s.t_s();
        args.from.is_none_or(|a| t >= a) && args.to.is_none_or(|b| t <= b)
    });
    if args.sensors == SensorsArg::Browser {
        rec = inertial_nav::live::browser_view(&rec, &inertial_nav::live::BrowserView::default());
    }
    let settings = match args.mode {
        Mode::Foot => NavSettings::Foot(FootSettings::default()),
        Mode::Handheld => {
            let mut settings = HandheldSettings::default();
            if let Some(l) = args.step_length {
                settings.stride.step_length_m = l;
            }
            if let Some(k) = apply_replay(&args.stride, &mut settings, &rec)? {
                // Keep stdout one JSON object with --json.
                let line = format!("k          {k:.4} ({} model, calibrated on this walk)", args.stride.stride.name());
                if args.json { eprintln!("{line}") } else { println!("{line}") }
            }
            NavSettings::Handheld(settings)
        }
    };
    // Unless told: the default method, or with `--model` the model's own method.
    let method = args.method.unwrap_or(match args.mode {
        Mode::Handheld if args.map.is_some() => MethodArg::Gyro,
        Mode::Handheld if args.model.is_none() => MethodArg::FusedDl,
        _ => MethodArg::Pdr,
    });
    let learned = match (args.mode, method, &args.model) {
        (Mode::Foot, MethodArg::Pdr, None) => None,
        (Mode::Foot, _, _) => return Err("--method and --model are handheld methods (not with --mode foot)".into()),
        (_, _, Some(path)) => Some(models::load(path)?),
        (_, MethodArg::Pdr | MethodArg::Gyro | MethodArg::Fused, None) => None,
        (_, MethodArg::DlHeading, None) => Some((LearnedMethod::DlHeading, models::shipped(LearnedMethod::DlHeading)?)),
        (_, MethodArg::DlVelocity | MethodArg::FusedDl, None) => {
            Some((LearnedMethod::DlVelocity, models::shipped(LearnedMethod::DlVelocity)?))
        }
    };
    let settings = match (method, settings) {
        (MethodArg::Gyro, NavSettings::Handheld(h)) => NavSettings::Handheld(h.with_gyro_heading()),
        (_, s) => s,
    };
    let fused = matches!(method, MethodArg::Fused | MethodArg::FusedDl);
    let (settings, model) = match (settings, learned) {
        (NavSettings::Handheld(h), learned) if fused => {
            (NavSettings::Fused(FusedSettings { handheld: h, ..FusedSettings::default() }), learned.map(|l| l.1))
        }
        (NavSettings::Handheld(h), Some((method, model))) => {
            (NavSettings::Learned(LearnedSettings { handheld: h, heading: args.velocity_heading.heading(), ..LearnedSettings::new(method) }), Some(model))
        }
        (s, _) => (s, None),
    };
    let plan = match &args.map {
        None => {
            if args.particles.is_some() || args.declination.is_some() || !args.open_names.is_empty() || args.particle_settings.is_some() {
                return Err("--particles, --particle-settings, --declination and --open-names apply with --map".into());
            }
            None
        }
        Some(m) => {
            let file = if m == "auto" {
                let Some(f) = &args.file else { return Err("--map auto takes the plan beside the log: give a FILE (or --map PLAN.json)".into()) };
                f.parent().unwrap_or(std::path::Path::new(".")).join("geojson_map.json")
            } else {
                PathBuf::from(m)
            };
            let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            let read = inertial_nav::map::geojson::ReadSettings { open_names: args.open_names.clone(), ..Default::default() };
            let plan = inertial_nav::map::FloorPlan::from_geojson(&text, &read).map_err(|e| format!("{}: {e}", file.display()))?;
            Some(std::sync::Arc::new(plan))
        }
    };
    let mut replay = match &plan {
        None => {
            let navigator = Navigator::with_model(&settings.for_recording(rec.kind), model).map_err(|e| e.to_string())?;
            Replay::run_navigator(&rec, navigator, |_, _| {})
        }
        Some(plan) => {
            use inertial_nav::nav::{MapMotion, MapSettings, ParticleSettings, PlanReplayStart, StartHeading};
            let motion = match settings {
                NavSettings::Fused(f) => MapMotion::Fused(f),
                NavSettings::Handheld(h) if matches!(method, MethodArg::Pdr | MethodArg::Gyro) => MapMotion::Handheld(h),
                // `gyro` with a dl-velocity model: `map-gyro-dl`, the pendulum's step beside the
                // model's speed unless `--step-length` names a fixed one.
                NavSettings::Learned(l) if matches!(method, MethodArg::Gyro) && l.method == LearnedMethod::DlVelocity => MapSettings::speed_motion(l.handheld, args.step_length.is_some()),
                _ => return Err("--map runs on --method gyro (with or without a dl-velocity --model), fused-dl, fused or pdr (handheld)".into()),
            };
            let base = if matches!(motion, MapMotion::HandheldSpeed(_)) { MapSettings::gyro_speed().particles } else { ParticleSettings::default() };
            let p = crate::cmd_eval::particle_settings(ParticleSettings { history_steps: 4096, ..base }, args.particles, args.particle_settings.as_deref())?;
            let now_ms = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(f64::NAN, |d| d.as_secs_f64() * 1000.0);
            let declination = args.declination.unwrap_or_else(|| plan.declination_deg(inertial_nav::wmm::decimal_year(now_ms)).unwrap_or(0.0));
            let map = NavSettings::Map(MapSettings { motion, particles: p, declination_deg: declination, ..MapSettings::default() });
            let navigator = Navigator::with_map(&map, model, plan.clone()).map_err(|e| e.to_string())?;
            let start = PlanReplayStart::FirstLandmark(StartHeading::Magnetic { declination_rad: declination.to_radians() });
            Replay::run_on_plan(&rec, navigator, start).map_err(|e| format!("--map: {e}"))?
        }
    };
    let s = replay.summary();
    let smoothed = match (args.smoothed, replay.navigator.map_mut()) {
        (true, Some(m)) => Some(m.smoothed()),
        (true, None) => replay.navigator.fused().and_then(|f| f.smoothed()).map(|s| s.trajectory),
        (false, _) => None,
    };
    let path = smoothed.as_ref().unwrap_or(replay.navigator.trajectory());
    if args.json && args.trajectory {
        let mut v = serde_json::to_value(&s).map_err(|e| e.to_string())?;
        let pts: Vec<[f64; 3]> = path.points().map(|p| [p.t_s, p.x_m, p.y_m]).collect();
        v["trajectory"] = serde_json::to_value(pts).map_err(|e| e.to_string())?;
        println!("{}", json(&v)?);
    } else if args.json {
        println!("{}", json(&s)?);
    } else {
        println!("duration   {:.1} s", s.duration_s);
        println!("steps      {}", s.steps);
        println!("distance   {:.2} m", s.distance_m);
        println!("final      east {:.3} m, north {:.3} m", s.final_x_m, s.final_y_m);
        println!("heading    {:.1}° (counter-clockwise from east)", s.final_heading_deg);
        println!("rejected   {} samples", s.rejected);
        for g in &s.gaps {
            println!("gap        {:.1} s from t = {:.2} s (not integrated across), at east {:.2} m, north {:.2} m", g.to_t_s - g.from_t_s, g.from_t_s, g.x_m, g.y_m);
        }
        if let Some(l) = replay.navigator.learned() {
            let d = l.learned_diagnostics();
            println!(
                "windows    {} ({} restarts after gaps, {} standing still by the step gate, {} model errors)",
                d.windows.windows, d.windows.restarts, d.gated, d.model_errors
            );
        }
        if let Some(m) = replay.navigator.map() {
            let d = m.map_diagnostics();
            println!(
                "map        {} steps on the plan, {} particle steps through a wall, {} off walkable ground, {} resamplings, {} steps with every particle refused, {} weight resets; estimate off walkable ground at {} steps; heading offset {:+.1}°, scale {:.3}, {:.0} effective particles; declination {:+.1}°{}",
                d.steps, d.crossed, d.off_plan, d.resamples, d.all_refused_steps, d.weight_resets, d.estimate_off_plan_steps, d.offset_deg, d.scale, d.effective_particles, m.settings().declination_deg,
                if matches!(m.settings().motion, inertial_nav::nav::MapMotion::HandheldSpeed(_)) { format!("; weight on the learned speed {:.2}", d.speed_weight) } else { String::new() }
            );
        }
        if let Some(f) = replay.navigator.fused() {
            let d = f.fused_diagnostics();
            let c = f.position_covariance();
            // With a model: its speed bias on this walk (the state β) beside the scale.
            let beta = if d.speed_updates > 0 { format!(" (model speed bias {:+.1} ± {:.1} %, {} windows)", 100.0 * d.speed_bias, 100.0 * d.speed_bias_sd, d.speed_updates) } else { String::new() };
            println!(
                "fused      {} magnetometer updates ({} blocks disturbed, {} gated), {} zero-rate, {} drift-elimination ({} straight steps, dominant {}), bias {:.3}°/s, scale {:.3}{beta}, heading ±{:.1}°, position ±{:.2} m",
                d.mag_updates, d.mag_disturbed_blocks, d.mag_gated, d.zaru_updates, d.hde_updates, d.straight_steps,
                d.dominant_deg.map_or("none".to_string(), |x| format!("{x:.1}°")), d.bias_dps, d.scale, d.heading_sd_deg,
                (c.ee_m2 + c.nn_m2).max(0.0).sqrt()
            );
        }
    }
    if let (Some(out), Some(plan)) = (&args.svg, &plan) {
        // On the plan: everything in its frame, the landmarks where the plan has them.
        let est: Vec<(f64, f64)> = path.points().map(|p| (p.x_m, p.y_m)).collect();
        let lms: Vec<(f64, f64)> = rec.landmarks().iter().filter_map(|l| plan.position_of(&l.position)).collect();
        write_trajectory_svg(out, &TrajectoryFigure { title: "inav replay --map", estimate: &est, truth: &truth, landmarks: &lms, plan: Some((plan, (0.0, 0.0))) })?;
    } else if let Some(out) = &args.svg {
        let est: Vec<(f64, f64)> = path.points().map(|p| (p.x_m, p.y_m)).collect();
        // Landmarks are drawn in the estimate's frame after start-pose alignment when the log has them.
        let lms = rec.landmarks();
        let (est, lm_en) = match evaluate_start_pose(path, &lms) {
            Ok(r) => (r.aligned_path.iter().map(|p| (p.1, p.2)).collect(), r.landmarks_en.iter().map(|p| (p.1, p.2)).collect()),
            Err(_) => (est, Vec::new()),
        };
        write_trajectory_svg(out, &TrajectoryFigure { title: "inav replay", estimate: &est, truth: &truth, landmarks: &lm_en, plan: None })?;
    }
    Ok(())
}
