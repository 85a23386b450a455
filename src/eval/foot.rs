//! Foot-mounted evaluation: loop closure (the distance between where a closed walk starts and
//! ends) and path length of a [`FootRun`], and the table of every foot method on one log.

use crate::nav::foot::{track_log, FootMethod, FootRun, FootSettings};
use crate::sample::Recording;
use crate::settings::SettingsError;
use serde::Serialize;
use std::collections::BTreeMap;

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
    /// Summary per method.
    pub methods: BTreeMap<String, FootSummary>,
}

/// The foot methods `inav eval` compares: the thesis's reset, the Kalman filter (default), its
/// smoothed run and the filter without zero-angular-rate updates.
pub fn foot_methods() -> Vec<(&'static str, FootSettings)> {
    [
        ("zupt-reset", FootMethod::ZuptReset, false, false),
        ("eskf", FootMethod::Eskf, false, true),
        ("eskf-smooth", FootMethod::Eskf, true, true),
        ("eskf-no-zaru", FootMethod::Eskf, false, false),
    ]
    .into_iter()
    .map(|(name, method, smooth, zaru)| {
        let mut s = FootSettings { method, smooth, ..FootSettings::default() };
        s.eskf.zaru = zaru;
        (name, s)
    })
    .collect()
}

/// Scores `recording` (named `file`) with every method of [`foot_methods`].
pub fn foot_trial(file: &str, recording: &Recording) -> Result<FootTrial, SettingsError> {
    let mut methods = BTreeMap::new();
    for (name, settings) in foot_methods() {
        methods.insert(name.to_string(), summarize(&track_log(recording, &settings)?));
    }
    Ok(FootTrial { file: file.to_string(), methods })
}
