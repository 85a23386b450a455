//! `inav experiment`: the learned methods' experiments of the split file, each test walk scored
//! with the models of its own fold (a model never sees the walks it is scored on), pooled into
//! one report beside `pdr`, `pdr-phone-ahrs` and `pdr-imu`, with the pooled landmark-error CDF. `dl-velocity-imu` is
//! `dl-velocity` on the IMU attitude (no magnetometer), as in a browser; `dl-velocity-ungated`
//! without the step gate; `fused` and `fused-dl` (the fold's `dl-velocity` model measuring the
//! step-length scale); the same four for a fold's speed model (`dl-velocity-speed...`) and for
//! one that also predicts its speed's variance (`dl-velocity-speed-var...`).
use crate::load::load;
use crate::models;
use crate::output::write_cdf_svg;
use crate::args::{ProtocolArgs, ScoringArgs, SplitArgs};
use crate::cmd_eval::{pool_errors, set_step_length};
use clap::Args;
use inertial_nav::eval::report::{build_report, default_methods, evaluate_recording_scored, Method};
use inertial_nav::eval::EvalError;
use inertial_nav::attitude::MadgwickVariant;
use inertial_nav::nav::learned::VelocityHeading;
use inertial_nav::nav::{FusedSettings, LearnedMethod, LearnedSettings, NavSettings};
use std::path::PathBuf;

/// Arguments of `inav experiment`.
#[derive(Args)]
pub struct ExperimentArgs {
    /// `--split`, `--data`.
    #[command(flatten)]
    split: SplitArgs,
    /// Experiments (folds) to pool, comma-separated: e.g. `b1,b2,b3,b4,b5` (held-out routes),
    /// `a`, `c`.
    #[arg(long, value_name = "NAMES", value_delimiter = ',', required = true)]
    folds: Vec<String>,
    /// Folder of the trained models: `<fold>-velocity.json` and `<fold>-heading.json`, and
    /// where present `<fold>-velocity-speed.json` (scored as `dl-velocity-speed`) and
    /// `<fold>-velocity-speed-var.json` (`dl-velocity-speed-var`; training/folds.sh writes them).
    #[arg(long, value_name = "DIR")]
    models: PathBuf,
    /// `--protocol`, `--declination`.
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// Write the pooled landmark-error CDF as SVG to this file.
    #[arg(long, value_name = "OUT.svg")]
    svg: Option<PathBuf>,
    /// Print one JSON object (the `inav eval --json` schema).
    #[arg(long)]
    json: bool,
    /// Score only the test walks whose file name contains one of these (comma-separated), e.g.
    /// `Trial03,Trial04` for two routes.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    walks: Vec<String>,
    /// `fused-dl*`: noise of the model's speed as a measurement of the step-length scale,
    /// relative, for a window of 2.5 m of steps (`FusedSettings::speed.noise`; default 0.25).
    #[arg(long, value_name = "REL")]
    speed_noise: Option<f64>,
    /// `fused-dl*`: the model's speed bias on one walk as a state, 1σ relative
    /// (`FusedSettings::speed.bias_sd`; 0 fuses every window as independent).
    #[arg(long, value_name = "REL")]
    speed_bias_sd: Option<f64>,
    /// `fused-dl*`: the least distance of steps in a model window for its speed to be fused, m
    /// (`FusedSettings::speed.min_distance_m`; default 2).
    #[arg(long, value_name = "M")]
    speed_min_distance: Option<f64>,
    /// `fused-dl*`: the least share of the walker's own cadence a model window's steps must
    /// reach for its speed to be fused (`FusedSettings::speed.min_cadence_share`; default 0, off).
    #[arg(long, value_name = "SHARE")]
    speed_min_cadence: Option<f64>,
    /// `fused-dl*`: how long a model window waits after its end for its steps to be reported,
    /// s (`FusedSettings::speed.settle_s`; default 1; 0 counts each window at its end).
    #[arg(long, value_name = "S")]
    speed_settle: Option<f64>,
    /// `fused-dl*`: the step-length model under the scale (`FusedSettings::handheld.stride`;
    /// default `fixed`, 0.7 m), at its default K.
    #[arg(long, value_name = "MODEL")]
    fused_stride: Option<inertial_nav::stride::StrideModel>,
    /// `fused-dl*`: the step-length scale's initial uncertainty, 1σ relative
    /// (`FusedSettings::scale.initial_sd`; default 0.1).
    #[arg(long, value_name = "REL")]
    initial_scale_sd: Option<f64>,
    /// `fused-dl*`: the indoor field's heading error as a state, 1σ degrees
    /// (`FusedSettings::field_error.sd_deg`, default 10; 0 fuses every block as independent).
    #[arg(long, value_name = "DEG")]
    mag_error_sd: Option<f64>,
    /// `fused-dl*`: the distance over which that error decorrelates, m
    /// (`FusedSettings::field_error.length_m`).
    #[arg(long, value_name = "M")]
    mag_error_length: Option<f64>,
    /// `fused-dl*`: a quasi-static block's own heading noise, 1σ degrees
    /// (`FusedSettings::magnetometer.noise_deg`).
    #[arg(long, value_name = "DEG")]
    mag_noise: Option<f64>,
    /// `fused-dl*`: least time between magnetometer updates, s
    /// (`FusedSettings::magnetometer.min_interval_s`).
    #[arg(long, value_name = "S")]
    mag_interval: Option<f64>,
    /// `fused-dl*`: the per-step length scatter, relative 1σ (`FusedSettings::scale.step_sd`).
    #[arg(long, value_name = "REL")]
    step_length_sd: Option<f64>,
    /// `fused-dl*`: the per-step heading scatter, 1σ degrees
    /// (`FusedSettings::heading.step_sd_deg`).
    #[arg(long, value_name = "DEG")]
    step_heading_sd: Option<f64>,
    /// The fixed step length of every step method (`pdr`, `pdr-phone-ahrs`, `pdr-imu`, `fused`,
    /// `fused-dl*`), m, to compare them at one step length (e.g. the K `inav stride-eval`
    /// calibrates on the tuning walks). Default: each method's own (0.7 m).
    #[arg(long, value_name = "M")]
    step_length: Option<f64>,
    /// `fused` and `fused-dl*`: the building's axis, an azimuth in degrees clockwise from the navigation
    /// frame's north (`FusedSettings::building_axis.azimuth_deg`; `inav building-axis` gives the
    /// consensus of walks' dominant directions).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    building_axis: Option<f64>,
    /// `fused` and `fused-dl*`: its 1σ, degrees (`FusedSettings::building_axis.sd_deg`).
    #[arg(long, value_name = "DEG")]
    building_axis_sd: Option<f64>,
    /// Score only these methods (comma-separated names, e.g. `pdr,fused-dl-speed`); a name no
    /// fold has is an error.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    only: Vec<String>,
    /// `--sensors`, `--live`, `--smoothed`.
    #[command(flatten)]
    scoring: ScoringArgs,
}

impl ExperimentArgs {
    /// The settings of every `fused-dl*` method: the defaults with the options given.
    fn fused_dl_settings(&self) -> Result<FusedSettings, String> {
        let d = FusedSettings::default();
        let mut s = d;
        s.speed.noise = self.speed_noise.unwrap_or(d.speed.noise);
        s.speed.bias_sd = self.speed_bias_sd.unwrap_or(d.speed.bias_sd);
        s.speed.min_distance_m = self.speed_min_distance.unwrap_or(d.speed.min_distance_m);
        s.speed.min_cadence_share = self.speed_min_cadence.unwrap_or(d.speed.min_cadence_share);
        s.speed.settle_s = self.speed_settle.unwrap_or(d.speed.settle_s);
        s.scale.initial_sd = self.initial_scale_sd.unwrap_or(d.scale.initial_sd);
        if let Some(m) = self.fused_stride {
            s.handheld.stride = inertial_nav::stride::StrideSettings::with_model(m);
        }
        s.field_error.sd_deg = self.mag_error_sd.unwrap_or(d.field_error.sd_deg);
        s.field_error.length_m = self.mag_error_length.unwrap_or(d.field_error.length_m);
        s.magnetometer.noise_deg = self.mag_noise.unwrap_or(d.magnetometer.noise_deg);
        s.magnetometer.min_interval_s = self.mag_interval.unwrap_or(d.magnetometer.min_interval_s);
        s.scale.step_sd = self.step_length_sd.unwrap_or(d.scale.step_sd);
        s.heading.step_sd_deg = self.step_heading_sd.unwrap_or(d.heading.step_sd_deg);
        s.building_axis.azimuth_deg = self.building_axis.or(d.building_axis.azimuth_deg);
        s.building_axis.sd_deg = self.building_axis_sd.unwrap_or(d.building_axis.sd_deg);
        s.validate().map_err(|e| format!("the fused-dl options: {e}"))?;
        Ok(s)
    }
}

/// Runs `inav experiment`.
pub fn run(args: ExperimentArgs) -> Result<(), String> {
    let (split, root) = args.split.load()?;
    let proto = args.protocol.protocol();
    let fused_dl = args.fused_dl_settings()?;
    let mut base: Vec<Method> =
        default_methods().into_iter().filter(|m| ["pdr", "pdr-phone-ahrs", "pdr-imu", "fused"].contains(&m.name)).collect();
    // The building's axis is the building's, not the model's: `fused` gets it too.
    for m in base.iter_mut() {
        if let NavSettings::Fused(s) = &mut m.settings {
            s.building_axis = fused_dl.building_axis;
        }
    }
    let scoring = args.scoring.scoring();
    let mut trials = Vec::new();
    for fold in &args.folds {
        let exp = split.experiment(fold).map_err(|e| format!("{}: {e}", args.split.split.display()))?;
        let mut methods = base.clone();
        let mut found = 0;
        for target in ["heading", "velocity", "velocity-speed", "velocity-speed-var"] {
            let file = args.models.join(format!("{fold}-{target}.json"));
            // Each model is scored where the fold has one (training/folds.sh TARGETS=...).
            if !file.exists() {
                continue;
            }
            found += 1;
            let (method, model) = models::load(&file)?;
            // (method, on the IMU attitude, ungated, fused with it, on the gyroscope's heading with
            // the field's offset)
            let names = match target {
                "velocity" => ["dl-velocity", "dl-velocity-imu", "dl-velocity-ungated", "fused-dl", "dl-velocity-gyro"],
                "velocity-speed" => ["dl-velocity-speed", "dl-velocity-speed-imu", "dl-velocity-speed-ungated", "fused-dl-speed", "dl-velocity-speed-gyro"],
                "velocity-speed-var" => ["dl-velocity-speed-var", "dl-velocity-speed-var-imu", "dl-velocity-speed-var-ungated", "fused-dl-speed-var", "dl-velocity-speed-var-gyro"],
                _ => [method.name(); 5],
            };
            methods.push(Method { name: names[0], settings: NavSettings::Learned(LearnedSettings::new(method)), model: Some(model.clone()) });
            if method == LearnedMethod::DlVelocity {
                // What a browser runs: no magnetometer, so the attitude is the IMU variant.
                let mut s = LearnedSettings::new(method);
                s.handheld.attitude.variant = MadgwickVariant::Imu;
                methods.push(Method { name: names[1], settings: NavSettings::Learned(s), model: Some(model.clone()) });
                // Without the step gate: every window's velocity integrated.
                let s = LearnedSettings { step_gate: false, ..LearnedSettings::new(method) };
                methods.push(Method { name: names[2], settings: NavSettings::Learned(s), model: Some(model.clone()) });
                // On the gyroscope's heading with the field's offset fitted over the walk.
                let s = LearnedSettings { heading: VelocityHeading::GyroField, ..LearnedSettings::new(method) };
                methods.push(Method { name: names[4], settings: NavSettings::Learned(s), model: Some(model.clone()) });
                // The fused filter with this fold's model measuring the step-length scale.
                methods.push(Method { name: names[3], settings: NavSettings::Fused(fused_dl), model: Some(model) });
            }
        }
        if let Some(l) = args.step_length {
            set_step_length(&mut methods, l, &[]);
        }
        if found == 0 {
            return Err(format!("{}: no {fold}-heading, {fold}-velocity, {fold}-velocity-speed or {fold}-velocity-speed-var model (training/folds.sh)", args.models.display()));
        }
        if !args.only.is_empty() {
            if let Some(n) = args.only.iter().find(|n| !methods.iter().any(|m| m.name == n.as_str())) {
                let names: Vec<&str> = methods.iter().map(|m| m.name).collect();
                return Err(format!("--only {n}: fold {fold} has no such method (methods: {})", names.join(", ")));
            }
            methods.retain(|m| args.only.iter().any(|n| n == m.name));
        }
        for f in exp.test.iter().filter(|f| args.walks.is_empty() || args.walks.iter().any(|w| f.contains(w.as_str()))) {
            let path = root.join(f);
            let browser = args.scoring.browser();
            let view = |rec| if browser { inertial_nav::live::browser_view(&rec, &inertial_nav::live::BrowserView::default()) } else { rec };
            let res = load(&path, None).map_err(EvalError::from).and_then(|rec| evaluate_recording_scored(&view(rec), &methods, proto, scoring));
            eprintln!("{fold}: {f}{}", if res.is_ok() { "" } else { " (not scored)" });
            trials.push((f.clone(), res));
        }
    }
    let mut cdf: Vec<(String, Vec<f64>)> = Vec::new();
    for (_, res) in &trials {
        if let Ok(outcomes) = res {
            pool_errors(&mut cdf, outcomes);
        }
    }
    let name = scoring.report_name(proto.name());
    let report = build_report(&name, trials, Vec::new(), Vec::new());
    if !report.scored_anything() {
        return Err(format!("no walk could be scored (the first: {})", report.trials.first().and_then(|t| t.error.as_deref()).unwrap_or("no test walks")));
    }
    if let Some(out) = &args.svg {
        let step = args.step_length.map_or(String::new(), |l| format!(", step length {l} m"));
        let sensors = if args.scoring.browser() { ", browser sensors" } else { "" };
        let title = format!("landmark error CDF, experiment {}, protocol {}{step}{sensors}", args.folds.join("+"), proto.name());
        write_cdf_svg(out, &title, &cdf)?;
    }
    if args.json {
        println!("{}", report.to_json_pretty());
        return Ok(());
    }
    println!("| method | landmarks | p50 m | p75 m | p90 m | heading p50° | p75° | p90° | distance ratio p50 | mean abs distance error |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (m, r) in &report.methods {
        let s = &r.landmarks;
        let h = r.heading_error_deg.map_or("-".to_string(), |h| format!("{:.1} | {:.1} | {:.1}", h.p50, h.p75, h.p90));
        let h = if h == "-" { "- | - | -".to_string() } else { h };
        let d = r.distance.map_or("- | -".to_string(), |d| format!("{:.3} | {:.1} %", d.p50_ratio, d.mean_abs_error_pct));
        println!("| {m} | {} | {:.2} | {:.2} | {:.2} | {h} | {d} |", s.n, s.p50_m, s.p75_m, s.p90_m);
    }
    let failed = report.trials.iter().filter(|t| t.error.is_some()).count();
    println!("\n{} walks scored, {failed} not scored", report.trials.len() - failed);
    Ok(())
}
