//! The evaluation report printed by `inav eval --json` (a stable interface: extend, don't break).
use super::foot::FootTrial;
use super::heading::{rms, segment_heading_errors_deg, HeadingStats, OffsetFreeDifference, SegmentSettings};
use super::landmarks::{evaluate, LandmarkResult, Protocol};
use super::stats::ErrorStats;
use crate::attitude::madgwick::forward_heading_rad;
use crate::attitude::MadgwickVariant;
use super::steps::OxfordReport;
use super::EvalError;
use crate::nav::{HandheldSettings, HeadingSource, NavSettings, Navigate, Replay};
use crate::sample::{Recording, Sample};
use serde::Serialize;
use std::collections::BTreeMap;

/// Statistics of one method on one trial or on all of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MethodReport {
    /// Landmark errors.
    #[serde(flatten)]
    pub landmarks: ErrorStats,
    /// Absolute error of the mean walking heading per landmark segment, after alignment.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_error_deg: Option<HeadingStats>,
    /// RMS difference between this method's attitude heading and the phone's own (AHRS records),
    /// one constant offset per trial removed, from landmark 1 on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phone_heading_rms_deg: Option<f64>,
}

/// Per-trial result.
#[derive(Debug, Clone, Serialize)]
pub struct TrialReport {
    /// File name as given.
    pub file: String,
    /// Statistics per method.
    pub methods: BTreeMap<String, MethodReport>,
    /// Why the trial could not be scored, if so.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The whole report of `inav eval`: landmark logs, foot-mounted logs, step-count folders.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Protocol name, e.g. `start-pose`.
    pub protocol: String,
    /// Statistics per method over all landmarks (segments, samples) of all scored trials.
    pub methods: BTreeMap<String, MethodReport>,
    /// One entry per landmark log.
    pub trials: Vec<TrialReport>,
    /// One entry per foot-mounted log (absent when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub foot: Vec<FootTrial>,
    /// Step counts: one report for one folder, a list for several (absent when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_counts: Option<StepCounts>,
}

/// The step-count section of the report.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum StepCounts {
    /// One Oxford folder.
    One(Box<OxfordReport>),
    /// Several folders.
    Many(Vec<OxfordReport>),
}

impl EvalReport {
    /// The stable JSON form: pretty-printed, keys of every object in alphabetical order.
    pub fn to_json_pretty(&self) -> String {
        // Through a `Value` so that keys are sorted (serde_json's map is ordered by key).
        serde_json::to_value(self).and_then(|v| serde_json::to_string_pretty(&v)).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Whether anything was scored: a landmark trial, a foot log or a step-count folder.
    pub fn scored_anything(&self) -> bool {
        self.trials.iter().any(|t| t.error.is_none()) || !self.foot.is_empty() || self.step_counts.is_some()
    }
}

/// A method: a named way to turn a recording into a trajectory.
#[derive(Debug, Clone, Copy)]
pub struct Method {
    /// Name in the report.
    pub name: &'static str,
    /// Navigation settings (the method and its configuration).
    pub settings: NavSettings,
}

/// The methods evaluated today: the default pipeline (`pdr`), its attitude variants, and the
/// same pipeline steered by the phone's own orientation (`pdr-phone-ahrs`, a reference).
pub fn default_methods() -> Vec<Method> {
    let base = HandheldSettings::default();
    let mut imu = base;
    imu.attitude.variant = MadgwickVariant::Imu;
    let mut marg = base;
    marg.attitude.variant = MadgwickVariant::Marg;
    marg.gating.mag_gating = false;
    let mut marg_dr = base;
    marg_dr.attitude.variant = MadgwickVariant::Marg;
    marg_dr.gating.mag_gating = true;
    let mut phone = base;
    phone.heading_source = HeadingSource::Device;
    let m = |name, s| Method { name, settings: NavSettings::Handheld(s) };
    vec![m("pdr", base), m("pdr-phone-ahrs", phone), m("pdr-imu", imu), m("pdr-marg", marg), m("pdr-marg-dr", marg_dr)]
}

/// What one method gave on one recording.
#[derive(Debug, Clone)]
pub struct MethodOutcome {
    /// Method name.
    pub name: &'static str,
    /// Landmark errors and the aligned path.
    pub landmarks: LandmarkResult,
    /// Signed walking-heading errors per segment, degrees.
    pub heading_errors_deg: Vec<f64>,
    /// Offset-free attitude heading differences to the phone's AHRS, degrees (empty without AHRS).
    pub phone_residuals_deg: Vec<f64>,
}

/// Scores one recording with every method (protocol `start-pose`).
pub fn evaluate_recording(rec: &Recording, methods: &[Method]) -> Result<Vec<MethodOutcome>, EvalError> {
    evaluate_recording_with(rec, methods, Protocol::StartPose)
}

/// Scores one recording with every method under `protocol`.
pub fn evaluate_recording_with(rec: &Recording, methods: &[Method], protocol: Protocol) -> Result<Vec<MethodOutcome>, EvalError> {
    let landmarks = rec.landmarks();
    let t_first = landmarks.first().map_or(f64::NEG_INFINITY, |l| l.t_s);
    methods
        .iter()
        .map(|m| {
            let mut phone = OffsetFreeDifference::new();
            let replay = Replay::run_with(rec, &m.settings, |nav, s| {
                // The attitude's agreement with the phone's own (handheld methods only).
                if let (Sample::Orientation(o), Some(h)) = (s, nav.handheld()) {
                    if o.t_s >= t_first && h.attitude().is_initialised() {
                        phone.push(h.attitude().heading_rad(), forward_heading_rad(&o.device_to_enu));
                    }
                }
            })?;
            let lm = evaluate(replay.navigator.trajectory(), &landmarks, protocol)?;
            let heading_errors_deg =
                segment_heading_errors_deg(&replay.steps, lm.rotation_rad, &lm.landmarks_en, &SegmentSettings::default());
            Ok(MethodOutcome { name: m.name, landmarks: lm, heading_errors_deg, phone_residuals_deg: phone.residuals_deg() })
        })
        .collect()
}

#[derive(Default)]
struct Pool {
    landmark_m: Vec<f64>,
    heading_deg: Vec<f64>,
    phone_deg: Vec<f64>,
}

impl Pool {
    fn report(&self) -> Option<MethodReport> {
        Some(MethodReport {
            landmarks: ErrorStats::from_errors(&self.landmark_m)?,
            heading_error_deg: HeadingStats::from_errors_deg(&self.heading_deg),
            phone_heading_rms_deg: (!self.phone_deg.is_empty()).then(|| rms(&self.phone_deg)),
        })
    }
}

/// Builds a report from per-trial outcomes (`Err` = trial that could not be read or scored), the
/// foot-mounted trials and the step-count reports.
pub fn build_report(
    protocol: &str,
    trials: Vec<(String, Result<Vec<MethodOutcome>, EvalError>)>,
    foot: Vec<FootTrial>,
    mut step_counts: Vec<OxfordReport>,
) -> EvalReport {
    let mut pooled: BTreeMap<String, Pool> = BTreeMap::new();
    let mut out = Vec::new();
    for (file, res) in trials {
        match res {
            Ok(results) => {
                let mut methods = BTreeMap::new();
                for r in results {
                    let trial = Pool {
                        landmark_m: r.landmarks.errors.iter().map(|e| e.error_m).collect(),
                        heading_deg: r.heading_errors_deg,
                        phone_deg: r.phone_residuals_deg,
                    };
                    let all = pooled.entry(r.name.to_string()).or_default();
                    all.landmark_m.extend(&trial.landmark_m);
                    all.heading_deg.extend(&trial.heading_deg);
                    all.phone_deg.extend(&trial.phone_deg);
                    if let Some(s) = trial.report() {
                        methods.insert(r.name.to_string(), s);
                    }
                }
                out.push(TrialReport { file, methods, error: None });
            }
            Err(e) => out.push(TrialReport { file, methods: BTreeMap::new(), error: Some(e.to_string()) }),
        }
    }
    let methods = pooled.into_iter().filter_map(|(k, v)| v.report().map(|s| (k, s))).collect();
    let step_counts = match step_counts.len() {
        0 => None,
        1 => step_counts.pop().map(|r| StepCounts::One(Box::new(r))),
        _ => Some(StepCounts::Many(step_counts)),
    };
    EvalReport { protocol: protocol.to_string(), methods, trials: out, foot, step_counts }
}
