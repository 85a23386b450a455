//! Whole logs: run the [`FootTracker`] over a recording, optionally smooth, and measure the
//! loop closure (for walks that end where they started).

use super::eskf::{rts_smooth, SmootherRecord};
use super::{FootDiagnostics, FootEvent, FootMethod, FootSettings, FootTracker};
use crate::sample::{Recording, Sample};
use nalgebra::Vector3;
use serde::Serialize;

/// One integrated IMU sample of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootPoint {
    /// Time, s.
    pub t_s: f64,
    /// Position, ENU, m.
    pub position_enu_m: Vector3<f64>,
    /// Detector decision at this sample.
    pub in_stance: bool,
}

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

/// Result of [`track_log`].
#[derive(Debug, Clone)]
pub struct FootResult {
    /// Summary numbers.
    pub summary: FootSummary,
    /// Per-sample trajectory (smoothed when smoothing was asked for).
    pub points: Vec<FootPoint>,
    /// Stance transitions.
    pub events: Vec<FootEvent>,
    /// Tracker counters.
    pub diagnostics: FootDiagnostics,
}

impl FootResult {
    /// Horizontal trajectory `(east, north)`, m (for plots).
    pub fn path_en(&self) -> Vec<(f64, f64)> {
        self.points.iter().map(|p| (p.position_enu_m.x, p.position_enu_m.y)).collect()
    }
}

/// Runs `recording` through a [`FootTracker`] with `settings`; with `settings.smooth` and the
/// Kalman method the run is smoothed backwards (RTS). Allocates per log (the trajectory, and
/// the filter history for smoothing), never per sample. Never panics: a log without usable IMU
/// samples gives an empty trajectory and zero metrics.
pub fn track_log(recording: &Recording, settings: &FootSettings) -> FootResult {
    let n_imu = recording.samples.iter().filter(|s| matches!(s, Sample::Gyro(_))).count();
    let smooth = settings.smooth && settings.method == FootMethod::Eskf;
    let mut tracker = FootTracker::new(*settings);
    let mut points = Vec::with_capacity(n_imu);
    let mut records: Vec<SmootherRecord> = Vec::with_capacity(if smooth { n_imu } else { 0 });
    let mut events = Vec::new();
    for s in &recording.samples {
        let before = tracker.diagnostics().integrated;
        let r = tracker.update(s);
        if let Ok(Some(ev)) = r {
            events.push(ev);
        }
        if tracker.diagnostics().integrated == before {
            continue;
        }
        let st = tracker.state();
        points.push(FootPoint { t_s: st.t_s, position_enu_m: st.position_enu_m, in_stance: st.in_stance });
        if smooth {
            if let Some(f) = tracker.eskf() {
                if let Some(lin) = f.last_linearisation() {
                    records.push(SmootherRecord {
                        t_s: st.t_s,
                        nominal: *f.nominal(),
                        covariance: *f.covariance(),
                        linearisation: *lin,
                        correction: *f.last_correction(),
                    });
                }
            }
        }
    }
    if smooth && records.len() == points.len() {
        for (p, x) in points.iter_mut().zip(rts_smooth(&records, &settings.eskf)) {
            p.position_enu_m = x.position_m;
        }
    }
    let st = tracker.state();
    let (closure_m, closure_3d_m) = match (points.first(), points.last()) {
        (Some(a), Some(b)) => {
            let d = b.position_enu_m - a.position_enu_m;
            (d.xy().norm(), d.norm())
        }
        _ => (0.0, 0.0),
    };
    let path_m = points.windows(2).map(|w| (w[1].position_enu_m - w[0].position_enu_m).xy().norm()).sum();
    let (t0, t1) = recording.time_span_s().unwrap_or((0.0, 0.0));
    let method = match (settings.method, smooth) {
        (FootMethod::ZuptReset, _) => "zupt-reset",
        (FootMethod::Eskf, false) => "eskf",
        (FootMethod::Eskf, true) => "eskf-smooth",
    };
    FootResult {
        summary: FootSummary {
            method,
            closure_m,
            closure_3d_m,
            path_m,
            stride_distance_m: st.distance_m,
            steps: st.steps,
            duration_s: t1 - t0,
            rejected: st.rejected,
        },
        points,
        events,
        diagnostics: *tracker.diagnostics(),
    }
}
