//! Whole foot-mounted logs: run the [`FootTracker`] over a recording and keep the per-sample
//! path, smoothed backwards (RTS) when the settings ask for it. The loop-closure metrics of such
//! a run are computed in [`crate::eval::foot_trials`].

use super::foot_tracker::{FootDiagnostics, FootMethod, FootSettings, FootTracker};
use super::{NavEvent, NavState, Navigate};
use crate::foot::eskf::{rts_smooth, SmootherRecord};
use crate::sample::{Recording, Sample};
use crate::settings::SettingsError;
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

/// Result of [`track_log`].
#[derive(Debug, Clone)]
pub struct FootRun {
    /// Method name: `zupt-reset`, `eskf` or `eskf-smooth`.
    pub method: &'static str,
    /// Per-sample trajectory (smoothed when smoothing was asked for).
    pub points: Vec<FootPoint>,
    /// Every event of the contract (new stance phases as steps, ends of stance).
    pub events: Vec<NavEvent>,
    /// Final state.
    pub state: NavState,
    /// Tracker counters.
    pub diagnostics: FootDiagnostics,
    /// Time span of the recording, s (`(0, 0)` when empty).
    pub time_span_s: (f64, f64),
}

impl FootRun {
    /// Horizontal trajectory `(east, north)`, m (for plots).
    pub fn path_en(&self) -> Vec<(f64, f64)> {
        self.points.iter().map(|p| (p.position_enu_m.x, p.position_enu_m.y)).collect()
    }
}

/// Runs `recording` through a [`FootTracker`] with `settings`; with `settings.smooth` and the
/// Kalman method the run is smoothed backwards (RTS). Allocates per log (the trajectory, and
/// the filter history for smoothing), never per sample. A log without usable IMU samples gives
/// an empty trajectory; settings outside their rules are refused.
pub fn track_log(recording: &Recording, settings: &FootSettings) -> Result<FootRun, SettingsError> {
    let n_imu = recording.samples.iter().filter(|s| matches!(s, Sample::Gyro(_))).count();
    let smooth = settings.smooth && settings.method == FootMethod::Eskf;
    let settings = &settings.with_sensor_of(recording.kind);
    let mut tracker = FootTracker::new(*settings)?;
    let mut points = Vec::with_capacity(n_imu);
    let mut records: Vec<SmootherRecord> = Vec::with_capacity(if smooth { n_imu } else { 0 });
    let mut events = Vec::new();
    let mut observe = |tracker: &FootTracker| {
        let st = tracker.foot_state();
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
    };
    for s in &recording.samples {
        if let Ok(Some(ev)) = tracker.update_observed(s, &mut observe) {
            events.push(tracker.nav_event(&ev));
        }
    }
    if smooth && records.len() == points.len() {
        for (p, x) in points.iter_mut().zip(rts_smooth(&records, &settings.eskf)) {
            p.position_enu_m = x.position_m;
        }
    }
    let method = match (settings.method, smooth) {
        (FootMethod::ZuptReset, _) => "zupt-reset",
        (FootMethod::Eskf, false) => "eskf",
        (FootMethod::Eskf, true) => "eskf-smooth",
    };
    Ok(FootRun {
        method,
        points,
        events,
        state: tracker.state(),
        diagnostics: *tracker.foot_diagnostics(),
        time_span_s: recording.time_span_s().unwrap_or((0.0, 0.0)),
    })
}
