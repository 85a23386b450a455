//! The evaluation report printed by `inav eval --json` (a stable interface: extend, don't break).
use super::landmarks::{evaluate_start_pose, LandmarkResult};
use super::stats::ErrorStats;
use crate::pipeline::{PipelineSettings, Replay};
use crate::sample::Recording;
use serde::Serialize;
use std::collections::BTreeMap;

/// Per-trial result.
#[derive(Debug, Clone, Serialize)]
pub struct TrialReport {
    /// File name as given.
    pub file: String,
    /// Error statistics per method.
    pub methods: BTreeMap<String, ErrorStats>,
    /// Why the trial could not be scored, if so.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Protocol name, e.g. `start-pose`.
    pub protocol: String,
    /// Statistics per method over all landmarks of all scored trials.
    pub methods: BTreeMap<String, ErrorStats>,
    /// One entry per input file.
    pub trials: Vec<TrialReport>,
}

/// A method: a named way to turn a recording into a trajectory.
#[derive(Debug, Clone, Copy)]
pub struct Method {
    /// Name in the report.
    pub name: &'static str,
    /// Pipeline settings.
    pub settings: PipelineSettings,
}

/// The methods evaluated today.
pub fn default_methods() -> Vec<Method> {
    vec![Method { name: "pdr", settings: PipelineSettings::default() }]
}

/// Scores one recording with every method; returns the per-method landmark results.
pub fn evaluate_recording(rec: &Recording, methods: &[Method]) -> Result<Vec<(&'static str, LandmarkResult)>, String> {
    let landmarks = rec.landmarks();
    methods
        .iter()
        .map(|m| {
            let replay = Replay::run(rec, m.settings);
            evaluate_start_pose(replay.pipeline.trajectory(), &landmarks).map(|r| (m.name, r)).map_err(|e| e.to_string())
        })
        .collect()
}

/// Builds a report from per-trial outcomes (`Err` = trial that could not be read or scored).
pub fn build_report(protocol: &str, trials: Vec<(String, Result<Vec<(&'static str, LandmarkResult)>, String>)>) -> EvalReport {
    let mut pooled: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut out = Vec::new();
    for (file, res) in trials {
        match res {
            Ok(results) => {
                let mut methods = BTreeMap::new();
                for (name, r) in results {
                    let errs: Vec<f64> = r.errors.iter().map(|e| e.error_m).collect();
                    pooled.entry(name.to_string()).or_default().extend(&errs);
                    if let Some(s) = ErrorStats::from_errors(&errs) {
                        methods.insert(name.to_string(), s);
                    }
                }
                out.push(TrialReport { file, methods, error: None });
            }
            Err(e) => out.push(TrialReport { file, methods: BTreeMap::new(), error: Some(e) }),
        }
    }
    let methods = pooled.into_iter().filter_map(|(k, v)| ErrorStats::from_errors(&v).map(|s| (k, s))).collect();
    EvalReport { protocol: protocol.to_string(), methods, trials: out }
}
