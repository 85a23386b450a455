//! Foot-mounted evaluation: loop closure (the distance between where a closed walk starts and
//! ends) and path length of a [`FootRun`], the errors against ground truth where a log has one
//! ([`super::foot_truth`]), and the table of every foot method on one log.

use super::foot_truth::{score, FootProtocol, FootScore, FootTruth};
use crate::io::footprints::{self, Footprint};
use crate::io::{pyshoe, read_file, read_log, FileError, ReaderSettings};
use crate::nav::foot::{track_log, FootMethod, FootRun, FootSettings};
use crate::sample::{LogKind, Recording};
use crate::settings::SettingsError;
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

/// Scores `recording` (named `file`) with every method of `methods` (e.g. [`foot_methods`]),
/// against `truth` when there is one.
pub fn foot_trial(
    file: &str,
    recording: &Recording,
    truth: Option<&FootTruth>,
    methods: &[(&'static str, FootSettings)],
) -> Result<FootTrial, SettingsError> {
    let mut summaries = BTreeMap::new();
    let mut scores = BTreeMap::new();
    let mut score_error = None;
    for (name, settings) in methods {
        let run = track_log(recording, settings)?;
        summaries.insert(name.to_string(), summarize(&run));
        if let Some(t) = truth {
            match score(&run, t, protocol_for(t)) {
                Ok(s) => {
                    scores.insert(name.to_string(), s);
                }
                Err(e) => score_error = Some(format!("{name}: {e}")),
            }
        }
    }
    Ok(FootTrial { file: file.to_string(), truth: truth.map(truth_name), methods: summaries, scores, score_error })
}
