//! A whole recording through any method: every event kept, the summary that `inav replay`
//! prints, and the state at any time (for animation).

use super::{MapStart, NavEvent, NavSettings, NavState, Navigate, Navigator, StartError, StartHeading, StepEvent};
use crate::sample::{Recording, Sample};
use crate::settings::SettingsError;
use serde::Serialize;

/// Result of running a whole recording.
#[derive(Debug, Clone)]
pub struct Replay {
    /// Final navigator (state, trajectory, diagnostics).
    pub navigator: Navigator,
    /// Every step.
    pub steps: Vec<StepEvent>,
    /// First sample time, s.
    pub start_t_s: f64,
    /// Last sample time, s.
    pub end_t_s: f64,
}

/// Where [`Replay::run_on_plan`] puts the walk on the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanReplayStart {
    /// At the first landmark's time and position (the log's first waypoint), heading as given.
    FirstLandmark(StartHeading),
    /// At the first sample, at this start.
    At(MapStart),
}

/// Summary numbers of a replay (what `inav replay --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// Recording duration, s.
    pub duration_s: f64,
    /// First sample time, s.
    pub start_t_s: f64,
    /// Last sample time, s.
    pub end_t_s: f64,
    /// Steps detected.
    pub steps: u64,
    /// Distance walked, m.
    pub distance_m: f64,
    /// Final east position, m.
    pub final_x_m: f64,
    /// Final north position, m.
    pub final_y_m: f64,
    /// Final heading, degrees counter-clockwise from east.
    pub final_heading_deg: f64,
    /// Samples rejected.
    pub rejected: u64,
    /// Pauses in the samples longer than the gap threshold, not integrated across, with their
    /// positions ([`Navigator::gaps`]).
    pub gaps: Vec<crate::position::TrajectoryGap>,
}

impl Replay {
    /// Runs `recording` through a new method built from `settings` (with the sensor facts of
    /// the log's kind that the settings leave unknown: [`NavSettings::for_recording`]).
    pub fn run(recording: &Recording, settings: &NavSettings) -> Result<Self, SettingsError> {
        Self::run_with(recording, settings, |_, _| {})
    }

    /// Like [`Self::run`], calling `observe(navigator, sample)` after every sample (for
    /// evaluations that compare the state with reference records as the log goes by).
    pub fn run_with(
        recording: &Recording,
        settings: &NavSettings,
        observe: impl FnMut(&Navigator, &Sample),
    ) -> Result<Self, SettingsError> {
        Ok(Self::run_navigator(recording, Navigator::new(&settings.for_recording(recording.kind))?, observe))
    }

    /// Runs `recording` through `navigator` (built by the caller, e.g. with a model:
    /// [`Navigator::with_model`]), calling `observe` after every sample.
    pub fn run_navigator(recording: &Recording, navigator: Navigator, mut observe: impl FnMut(&Navigator, &Sample)) -> Self {
        Self::run_navigator_mut(recording, navigator, |nav, s| observe(nav, s))
    }

    /// Like [`Self::run_navigator`], with the navigator mutable in `observe` (to mark a
    /// reference point as a sample goes by: [`crate::nav::FusedNav::mark_reference`]).
    pub fn run_navigator_mut(recording: &Recording, mut navigator: Navigator, mut observe: impl FnMut(&mut Navigator, &Sample)) -> Self {
        let mut steps = Vec::new();
        for s in &recording.samples {
            if let Ok(Some(NavEvent::Step(ev))) = navigator.push(s) {
                steps.push(ev);
            }
            observe(&mut navigator, s);
        }
        // The log has ended: what a method still holds behind the samples goes on its path.
        navigator.finish();
        let (start_t_s, end_t_s) = recording.time_span_s().unwrap_or((0.0, 0.0));
        Self { navigator, steps, start_t_s, end_t_s }
    }

    /// Runs `recording` through a map-aided `navigator` ([`Navigator::with_map`]), putting it on
    /// its plan at `start`: at the first landmark (its time, its position on the plan) or at the
    /// first sample. A navigator that is not map-aided, a log without a landmark on the plan, or
    /// a start off walkable ground is an error ([`StartError`]), and nothing is returned.
    pub fn run_on_plan(recording: &Recording, navigator: Navigator, start: PlanReplayStart) -> Result<Self, StartError> {
        let Some(plan) = navigator.map().map(|m| m.plan().clone()) else { return Err(StartError::NotMapAided) };
        let (t_start, at) = match start {
            PlanReplayStart::FirstLandmark(heading) => {
                let l = recording.landmarks().into_iter().next().ok_or(StartError::NoStartPoint)?;
                let (x_m, y_m) = plan.position_of(&l.position).ok_or(StartError::NoStartPoint)?;
                (l.t_s, MapStart { x_m, y_m, heading })
            }
            PlanReplayStart::At(at) => (f64::NEG_INFINITY, at),
        };
        let mut outcome: Option<Result<(), StartError>> = None;
        let replay = Self::run_navigator_mut(recording, navigator, |nav, s| {
            if outcome.is_none() && s.t_s() >= t_start {
                if let Some(m) = nav.map_mut() {
                    outcome = Some(m.start(at));
                }
            }
        });
        outcome.unwrap_or(Err(StartError::NoStartPoint))?;
        Ok(replay)
    }

    /// Summary numbers.
    pub fn summary(&self) -> ReplaySummary {
        let s = self.navigator.state();
        ReplaySummary {
            duration_s: self.end_t_s - self.start_t_s,
            start_t_s: self.start_t_s,
            end_t_s: self.end_t_s,
            steps: s.steps,
            distance_m: s.distance_m,
            final_x_m: s.x_m,
            final_y_m: s.y_m,
            final_heading_deg: s.heading_deg,
            rejected: s.rejected,
            gaps: self.navigator.gaps().collect(),
        }
    }

    /// State at time `t_s` (steps, distance and position after the last step at or before it;
    /// the carrying position only from the end of the replay on, since it is not kept per step).
    pub fn state_at(&self, t_s: f64) -> NavState {
        let n = self.steps.partition_point(|e| e.t_s <= t_s);
        let (x_m, y_m, heading_rad) = match n {
            0 => (0.0, 0.0, self.steps.first().map_or(0.0, |e| e.heading_rad)),
            _ => (self.steps[n - 1].x_m, self.steps[n - 1].y_m, self.steps[n - 1].heading_rad),
        };
        let mut distance_m = self.steps[..n].iter().map(|e| e.length_m).sum();
        let (mut x_m, mut y_m) = (x_m, y_m);
        if self.navigator.learned().is_some() {
            // A learned method moves between steps too: the trajectory's last point at or before
            // `t_s`, and its length so far.
            let mut prev: Option<(f64, f64)> = None;
            distance_m = 0.0;
            for p in self.navigator.trajectory().points().take_while(|p| p.t_s <= t_s) {
                if let Some((px, py)) = prev {
                    distance_m += (p.x_m - px).hypot(p.y_m - py);
                }
                prev = Some((p.x_m, p.y_m));
            }
            (x_m, y_m) = prev.unwrap_or((0.0, 0.0));
        }
        NavState {
            t_s,
            steps: n as u64,
            distance_m,
            x_m,
            y_m,
            heading_deg: heading_rad.to_degrees(),
            rejected: self.navigator.state().rejected,
            last_step_length_m: if n > 0 { self.steps[n - 1].length_m } else { 0.0 },
            motion_mode: self.navigator.settings().motion_mode(),
            carry_position: if t_s >= self.end_t_s { self.navigator.state().carry_position } else { None },
            // The floor and height as at the walk's end (the replay keeps no history of them).
            ..self.navigator.state()
        }
    }
}

