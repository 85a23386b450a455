//! Foot-mounted evaluation: loop closure (the distance between where a closed walk starts and
//! ends) and path length of a [`FootRun`], the errors against ground truth where a log has one
//! ([`super::foot_truth`]), and the table of every foot method on one log.

use super::foot_truth::{score, FootProtocol, FootScore, FootTruth};
use crate::io::footprints::{self, Footprint};
use crate::io::{pyshoe, read_file, read_log, FileError, ReaderSettings};
use crate::attitude::madgwick::MadgwickVariant;
use crate::model::learned_model::LearnedModel;
use crate::nav::foot_log::{track_log, FootRun};
use crate::nav::foot_tracker::{FootMethod, FootSettings};
use crate::nav::{LearnedMethod, LearnedSettings, NavSettings, Navigate, Navigator, Replay};
use crate::sample::{LogKind, Recording};
use crate::settings::SettingsError;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Summary numbers of a run (what `inav foot --json` prints).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootSummary {
    /// Method: `zupt-reset`, `eskf` or `eskf-smooth`.
    pub method: &'static str,
    /// Horizontal distance between the first and the last position, m (the error of a closed loop).
    pub closure_m: f64,
    /// Three-dimensional distance between the first and the last position, m.
    pub closure_3d_m: f64,
    /// Horizontal length of the per-sample trajectory, m.
    pub path_m: f64,
    /// Sum of the horizontal strides between stance positions (filtered, not smoothed), m.
    pub stride_distance_m: f64,
    /// Stance phases, the first included.
    pub steps: u64,
    /// Recording duration, s.
    pub duration_s: f64,
    /// Samples rejected.
    pub rejected: u64,
}

/// Loop closure and path length of `run` (zeros for an empty run).
pub fn summarize(run: &FootRun) -> FootSummary {
    let (closure_m, closure_3d_m) = match (run.points.first(), run.points.last()) {
        (Some(a), Some(b)) => {
            let d = b.position_enu_m - a.position_enu_m;
            (d.xy().norm(), d.norm())
        }
        _ => (0.0, 0.0),
    };
    let path_m = run.points.windows(2).map(|w| (w[1].position_enu_m - w[0].position_enu_m).xy().norm()).sum();
    let (t0, t1) = run.time_span_s;
    FootSummary {
        method: run.method,
        closure_m,
        closure_3d_m,
        path_m,
        stride_distance_m: run.state.distance_m,
        steps: run.state.steps,
        duration_s: t1 - t0,
        rejected: run.state.rejected,
    }
}

/// One foot-mounted log scored by every foot method (the `foot` section of `inav eval --json`).
#[derive(Debug, Clone, Serialize)]
pub struct FootTrial {
    /// File name as given.
    pub file: String,
    /// What the truth is: `footprints` (surveyed, per stride), `mocap` (motion capture at every
    /// sample) or absent (no truth: loop closure only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<&'static str>,
    /// Summary per method.
    pub methods: BTreeMap<String, FootSummary>,
    /// Errors against the truth per method (absent without truth).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub scores: BTreeMap<String, FootScore>,
    /// Why the truth could not be used, when it could not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub score_error: Option<String>,
}

/// The name of a truth kind in reports.
pub fn truth_name(truth: &FootTruth) -> &'static str {
    match truth {
        FootTruth::Footprints(_) => "footprints",
        FootTruth::Mocap { .. } => "mocap",
    }
}

/// The protocol a truth kind is scored under.
pub fn protocol_for(truth: &FootTruth) -> FootProtocol {
    match truth {
        FootTruth::Footprints(_) => FootProtocol::FOOTPRINTS,
        FootTruth::Mocap { .. } => FootProtocol::MOCAP,
    }
}

/// Reads a foot-mounted log and its truth: a PyShoe trial carries its motion capture (and a
/// `_strides.csv` beside it lists its strides); any log with a footprint file beside it
/// (`walkNN_gcp.csv`) is scored at those footprints. Errors name the file.
pub fn read_foot_log(path: &Path, settings: &ReaderSettings) -> Result<(Recording, Option<FootTruth>), FileError> {
    let name = path.display().to_string();
    let err = |path: &str, e: crate::io::ParseError| FileError { path: path.to_string(), line: e.line, message: e.to_string() };
    let bytes = read_file(path)?;
    let companion = footprints::companion_path(path);
    let listed = |p: &Path| -> Result<Vec<Footprint>, FileError> {
        footprints::read(&read_file(p)?).map_err(|e| err(&p.display().to_string(), e))
    };
    if crate::io::detect_kind(&bytes).ok() == Some(LogKind::PyShoeCsv) {
        let (rec, truth) = pyshoe::read_with(&bytes, settings.skip_bad_lines).map_err(|e| err(&name, e))?;
        let strides = companion.as_deref().map(listed).transpose()?;
        let truth = (!truth.t_s.is_empty()).then_some(FootTruth::Mocap { truth, strides });
        return Ok((rec, truth));
    }
    let rec = read_log(&bytes, settings).map_err(|e| err(&name, e))?;
    let truth = companion.as_deref().map(listed).transpose()?.map(FootTruth::Footprints);
    Ok((rec, truth))
}

/// The foot methods `inav eval` compares: the thesis's reset, the Kalman filter (default), its
/// smoothed run, and the filter without zero-angular-rate updates and without heuristic drift
/// elimination (one aid removed each).
pub fn foot_methods() -> Vec<(&'static str, FootSettings)> {
    [
        ("zupt-reset", FootMethod::ZuptReset, false, true, true),
        ("eskf", FootMethod::Eskf, false, true, true),
        ("eskf-smooth", FootMethod::Eskf, true, true, true),
        ("eskf-no-zaru", FootMethod::Eskf, false, false, true),
        ("eskf-no-hde", FootMethod::Eskf, false, true, false),
    ]
    .into_iter()
    .map(|(name, method, smooth, zaru, hde)| {
        let mut s = FootSettings { method, smooth, ..FootSettings::default() };
        s.eskf.zaru = zaru;
        s.hde.enabled = hde;
        (name, s)
    })
    .collect()
}

/// The learned foot-mounted method (`dl-foot`): the `dl-velocity` navigation method with a model
/// trained on foot-mounted windows (`training/foot_model_split.json`), every window's velocity
/// integrated (no step gate: the handheld step detector does not apply to a foot), on the IMU
/// attitude. It has no stance phases of its own, so it is scored at those of `eskf` (the
/// default's detector): each point of that run gets the learned path's position at its time
/// (linear between the path's points), and the stances are averaged from them as for any run.
pub fn learned_foot_run(eskf: &FootRun, recording: &Recording, model: std::sync::Arc<LearnedModel>) -> Result<FootRun, SettingsError> {
    let mut settings = LearnedSettings { step_gate: false, ..LearnedSettings::new(LearnedMethod::DlVelocity) };
    settings.handheld.attitude.variant = MadgwickVariant::Imu;
    let nav = Navigator::with_model(&NavSettings::Learned(settings), Some(model))?;
    let replay = Replay::run_navigator(recording, nav, |_, _| {});
    let path: Vec<(f64, f64, f64)> = replay.navigator.trajectory().points().map(|p| (p.t_s, p.x_m, p.y_m)).collect();
    // The learned path's position at `t` (linear between its points, held outside them).
    let at = |t: f64| -> (f64, f64) {
        let j = path.partition_point(|p| p.0 <= t);
        match (j.checked_sub(1).and_then(|i| path.get(i)), path.get(j)) {
            (Some(a), Some(b)) if b.0 > a.0 => {
                let u = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
                (a.1 + u * (b.1 - a.1), a.2 + u * (b.2 - a.2))
            }
            (Some(a), _) => (a.1, a.2),
            (None, Some(b)) => (b.1, b.2),
            (None, None) => (0.0, 0.0),
        }
    };
    let mut run = eskf.clone();
    run.method = "dl-foot";
    for p in &mut run.points {
        let (x, y) = at(p.t_s);
        p.position_enu_m = Vector3::new(x, y, 0.0);
    }
    // The stride events and the state from the learned path too (stride lengths, distance).
    let (mut prev, mut distance) = (at(f64::NEG_INFINITY), 0.0);
    for ev in &mut run.events {
        if let crate::nav::NavEvent::Step(step) = ev {
            let (x, y) = at(step.t_s);
            step.length_m = (x - prev.0).hypot(y - prev.1);
            if step.length_m > 0.0 {
                step.heading_rad = (y - prev.1).atan2(x - prev.0);
            }
            (step.x_m, step.y_m) = (x, y);
            distance += step.length_m;
            prev = (x, y);
        }
    }
    run.state.distance_m = distance;
    (run.state.x_m, run.state.y_m) = prev;
    Ok(run)
}

/// Scores `recording` (named `file`) with every method of `methods` (e.g. [`foot_methods`]),
/// against `truth` when there is one.
pub fn foot_trial(
    file: &str,
    recording: &Recording,
    truth: Option<&FootTruth>,
    methods: &[(&'static str, FootSettings)],
) -> Result<FootTrial, SettingsError> {
    foot_trial_with_model(file, recording, truth, methods, None)
}

/// [`foot_trial`] and, with `model`, the learned method [`learned_foot_run`] (`dl-foot`) beside
/// them, at the stances of the default filter's run (taken from `methods` when it is there).
pub fn foot_trial_with_model(
    file: &str,
    recording: &Recording,
    truth: Option<&FootTruth>,
    methods: &[(&'static str, FootSettings)],
    model: Option<std::sync::Arc<LearnedModel>>,
) -> Result<FootTrial, SettingsError> {
    let mut summaries = BTreeMap::new();
    let mut scores = BTreeMap::new();
    let mut score_error = None;
    let mut add = |name: &str, run: &FootRun| {
        summaries.insert(name.to_string(), summarize(run));
        if let Some(t) = truth {
            match score(run, t, protocol_for(t)) {
                Ok(s) => {
                    scores.insert(name.to_string(), s);
                }
                Err(e) => score_error = Some(format!("{name}: {e}")),
            }
        }
    };
    let mut default_run = None;
    for (name, settings) in methods {
        let run = track_log(recording, settings)?;
        add(name, &run);
        if model.is_some() && *settings == FootSettings::default() {
            default_run = Some(run);
        }
    }
    if let Some(model) = model {
        let eskf = match default_run {
            Some(run) => run,
            None => track_log(recording, &FootSettings::default())?,
        };
        let run = learned_foot_run(&eskf, recording, model)?;
        add(run.method, &run);
    }
    Ok(FootTrial { file: file.to_string(), truth: truth.map(truth_name), methods: summaries, scores, score_error })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foot::synthetic_walk::{foot_walk, FootWalkSettings};

    /// The learned method is scored at the default filter's stances: same stance count and
    /// times, positions (points, stride events, distance) from the learned path. A handheld model
    /// stands in for a foot-mounted one (only the plumbing is under test).
    #[test]
    fn dl_foot_takes_the_filters_stances_and_the_models_path() {
        let walk = foot_walk(&FootWalkSettings { rate_hz: 200.0, ..FootWalkSettings::default() });
        let model = LearnedModel::load(
            include_bytes!("../../models/dl-velocity.safetensors"),
            include_str!("../../models/dl-velocity.json"),
        )
        .unwrap();
        // `foot_trial_with_model` takes the default's run from the method list: `eskf` is it.
        assert!(foot_methods().iter().any(|(n, s)| *n == "eskf" && *s == FootSettings::default()));
        let eskf = track_log(&walk.recording, &FootSettings::default()).unwrap();
        let run = learned_foot_run(&eskf, &walk.recording, std::sync::Arc::new(model)).unwrap();
        assert_eq!(run.method, "dl-foot");
        assert_eq!(run.points.len(), eskf.points.len());
        assert!(run.points.iter().zip(&eskf.points).all(|(a, b)| a.t_s == b.t_s && a.in_stance == b.in_stance));
        let steps = |r: &FootRun| r.events.iter().filter(|e| matches!(e, crate::nav::NavEvent::Step(_))).count();
        assert_eq!(steps(&run), steps(&eskf));
        // The model's path moves (the walk is 14 m of strides) and is not the filter's.
        let s = summarize(&run);
        assert!(s.path_m > 1.0 && (s.path_m - summarize(&eskf).path_m).abs() > 1e-3, "{s:?}");
        assert!((s.stride_distance_m - run.state.distance_m).abs() < 1e-12);
        assert!(run.points.iter().all(|p| p.position_enu_m.iter().all(|v| v.is_finite())));
    }

    /// Motion-capture positions become landmarks every `every` samples and at the last, in time
    /// order among the samples.
    #[test]
    fn mocap_landmarks_for_the_data_set() {
        use crate::io::pyshoe::MocapTruth;
        let walk = foot_walk(&FootWalkSettings::default());
        let n = 25;
        let truth = MocapTruth {
            t_s: (0..n).map(|i| i as f64 * 0.1).collect(),
            position_m: (0..n).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect(),
            zero_velocity: vec![],
        };
        let rec = crate::model::dataset::with_mocap_landmarks(&walk.recording, &truth, 10);
        let lms = rec.landmarks();
        assert_eq!(lms.iter().map(|l| l.t_s).collect::<Vec<_>>(), [0, 10, 20, 24].map(|i| truth.t_s[i]).to_vec());
        assert_eq!(rec.samples.len(), walk.recording.samples.len() + 4);
        assert!(rec.samples.windows(2).all(|w| w[0].t_s() <= w[1].t_s()));
    }
}
