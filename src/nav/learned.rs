//! The learned methods: a trained CNN-LSTM ([`crate::model`]) run once per window over the live
//! stream, beside the handheld pipeline that supplies the attitude and the steps.
//!
//! * **`dl-heading`** (the thesis's handheld task): the model gives the walking heading of each
//!   window, `(cos θ, sin θ)` in its training data's frame (9 channels: it needs the
//!   magnetometer); each step of the handheld step detector moves the position by the step
//!   length along the latest predicted heading (Rho-Theta). Before the first window, the
//!   attitude's heading.
//! * **`dl-velocity`** (the generalising model): the model gives the mean walking velocity of
//!   each window in the gravity-aligned frame whose yaw is the device's forward heading (6
//!   channels: what a browser has). The velocity is turned into the navigation frame by the
//!   attitude's forward heading averaged over the same window, and integrated: the displacement of
//!   one stride of windows (1 s) is assigned to the stride centred on the window's centre, so the
//!   trajectory's time stamps are right and the live position lags by half a window. The route's
//!   direction is never an input or a target, so the model does not learn the route.
//!
//! Per sample: the handheld pipeline, the resampler and the window ring, all allocation-free;
//! per window: one forward pass through tract.

use std::sync::Arc;

use super::handheld::{HandheldPdr, HandheldSettings, HeadingSource};
use super::{MotionMode, NavDiagnostics, NavEvent, NavState, Navigate, StepEvent};
use crate::hygiene::Rejection;
use crate::model::learned_model::{LearnedModel, ModelWindows};
use crate::model::metadata::OutputSemantics;
use crate::model::stream::WindowDiagnostics;
use crate::attitude::stepper::AttitudeStepper;
use crate::heading::field_offset::{FieldOffset, FieldOffsetSettings};
use crate::position::{RhoTheta, Trajectory, TrajectoryPoint};
use crate::sample::Sample;
use crate::settings::SettingsError;
use serde::Serialize;

/// Which learned method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LearnedMethod {
    /// The thesis's model: heading per window, PDR step lengths.
    DlHeading,
    /// The generalising model: velocity per window in the attitude's yaw frame.
    DlVelocity,
}

impl LearnedMethod {
    /// The method's name (`dl-heading`, `dl-velocity`).
    pub fn name(self) -> &'static str {
        match self {
            LearnedMethod::DlHeading => "dl-heading",
            LearnedMethod::DlVelocity => "dl-velocity",
        }
    }

    /// The method a model's output is for (`None`: an output with no navigation meaning).
    pub fn for_output(semantics: OutputSemantics) -> Option<Self> {
        match semantics {
            OutputSemantics::HeadingCosSin => Some(LearnedMethod::DlHeading),
            OutputSemantics::VelocityYawFrame | OutputSemantics::VelocitySpeedYawFrame | OutputSemantics::VelocitySpeedVarYawFrame => {
                Some(LearnedMethod::DlVelocity)
            }
            OutputSemantics::None => None,
        }
    }

    /// Whether a model with this output can run the method.
    pub fn accepts(self, semantics: OutputSemantics) -> bool {
        Self::for_output(semantics) == Some(self)
    }

    /// The output a model must have to run this method (the first of them, for `dl-velocity`:
    /// a model that also gives the speed runs it too, [`Self::accepts`]).
    pub fn semantics(self) -> OutputSemantics {
        match self {
            LearnedMethod::DlHeading => OutputSemantics::HeadingCosSin,
            LearnedMethod::DlVelocity => OutputSemantics::VelocityYawFrame,
        }
    }
}

/// The velocity `(forward, left)` of a `dl-velocity` model's outputs: the first two, or for a
/// model that also predicts the speed ([`OutputSemantics::VelocitySpeedYawFrame`], or
/// [`OutputSemantics::VelocitySpeedVarYawFrame`] with its variance) their
/// direction at that speed (a speed below zero is none; a velocity without direction is
/// forward).
pub fn with_speed(semantics: OutputSemantics, v_fwd: f64, v_left: f64, speed: f64) -> (f64, f64) {
    if !matches!(semantics, OutputSemantics::VelocitySpeedYawFrame | OutputSemantics::VelocitySpeedVarYawFrame) {
        return (v_fwd, v_left);
    }
    let speed = speed.max(0.0);
    let norm = v_fwd.hypot(v_left);
    if norm > 1e-9 {
        (speed * v_fwd / norm, speed * v_left / norm)
    } else {
        (speed, 0.0)
    }
}

/// Settings of a learned method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LearnedSettings {
    /// Which method; the model given must have its output ([`LearnedMethod::semantics`]).
    pub method: LearnedMethod,
    /// The handheld pipeline underneath: attitude (the velocity's frame), steps and step length
    /// (`dl-heading`'s Rho-Theta), trajectory capacity. Default [`HandheldSettings::default`].
    pub handheld: HandheldSettings,
    /// Largest time a window's displacement is spread over, s: bounds what one window can add
    /// after a restart. Default 2 s (one window).
    pub max_window_dt_s: f64,
    /// `dl-velocity`: a window in which the step detector found no step is a window of standing
    /// still (velocity 0), whatever the model says. Default true: the model, trained on walks
    /// whose standing phases are few, does not recognise standing in another building
    /// (`docs/learned.md`); the step detector does.
    pub step_gate: bool,
    /// `dl-velocity`: the heading the model's velocity is turned by. Default
    /// [`VelocityHeading::Attitude`] ([`VelocityHeading::GyroField`] walks a better path but
    /// shows a worse live position on long walks: docs/learned.md).
    pub heading: VelocityHeading,
    /// [`VelocityHeading::GyroField`]: the fit of the field's offset. Default
    /// [`FieldOffsetSettings::default`].
    pub field: FieldOffsetSettings,
    /// Run the model on every N-th of its windows, 1 to 10 (a window every N strides: N times
    /// less work, each window's velocity held for N strides). Default 1 (every window).
    pub window_every: u32,
}

/// The heading `dl-velocity` turns the model's velocity by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocityHeading {
    /// The handheld pipeline's attitude as it is at each window (MARG by default: the
    /// magnetometer corrects it all along, with the indoor field's errors of each place).
    Attitude,
    /// The gyroscope's heading (the handheld attitude on the IMU variant, its yaw set from the
    /// magnetometer at the start) turned by the field's offset fitted over the walk so far
    /// ([`FieldOffset`]: the turn from it to a MARG attitude run beside it, one offset, and the
    /// gyroscope's bias where it shows); the walk of the last [`LearnedNav::REDRAW_WINDOWS`]
    /// windows is redrawn as the fit moves. docs/learned.md, "The heading the model's velocity
    /// is turned by".
    GyroField,
}

impl LearnedSettings {
    /// Default settings of `method`.
    pub fn new(method: LearnedMethod) -> Self {
        LearnedSettings {
            method,
            handheld: HandheldSettings::default(),
            max_window_dt_s: 2.0,
            step_gate: true,
            heading: VelocityHeading::Attitude,
            field: FieldOffsetSettings::default(),
            window_every: 1,
        }
    }

    /// Checks every rule (the handheld settings', and `max_window_dt_s` in (0, 10] s).
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.handheld.validate()?;
        self.field.validate().map_err(|e| e.within("field"))?;
        if !(1..=10).contains(&self.window_every) {
            return Err(SettingsError::new("window_every", self.window_every, "must be 1 to 10 windows"));
        }
        crate::settings::check_open_closed("max_window_dt_s", self.max_window_dt_s, 0.0, 10.0, "must be a time in (0, 10] s")
    }
}

/// Counters of a learned method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LearnedDiagnostics {
    /// The window stream's counters (frames, windows, restarts).
    pub windows: WindowDiagnostics,
    /// Forward passes that failed (the window is skipped).
    pub model_errors: u64,
    /// Windows without an attitude yet (`dl-velocity`: skipped).
    pub no_attitude: u64,
    /// Windows without a step, taken as standing still (`dl-velocity` with `step_gate`).
    pub gated: u64,
}

/// The least window speed for [`LearnedNav::last_window_lateral_rad`] to be a direction, m/s.
pub const LATERAL_MIN_SPEED_MPS: f64 = 0.3;
/// The largest walking direction off the phone's forward axis
/// [`LearnedNav::last_window_lateral_rad`] gives, rad (46°).
pub const LATERAL_MAX_RAD: f64 = 0.8;

/// A window velocity's direction off the phone's forward axis, rad (see
/// [`LearnedNav::last_window_lateral_rad`]).
fn lateral_rad(v_fwd: f64, v_left: f64) -> f64 {
    if v_fwd.is_finite() && v_left.is_finite() && v_fwd.hypot(v_left) >= LATERAL_MIN_SPEED_MPS {
        v_left.atan2(v_fwd).clamp(-LATERAL_MAX_RAD, LATERAL_MAX_RAD)
    } else {
        0.0
    }
}

/// A learned method, streaming.
#[derive(Debug, Clone)]
pub struct LearnedNav {
    settings: LearnedSettings,
    pdr: HandheldPdr,
    /// [`VelocityHeading::GyroField`]'s state.
    field: Option<GyroField>,
    windows: ModelWindows,
    position: RhoTheta,
    trajectory: Trajectory,
    heading_rad: Option<f64>,
    device_yaw_rad: Option<f64>,
    last_point_s: Option<f64>,
    last_length_m: f64,
    last_step_s: f64,
    /// The last window's velocity in the navigation frame (east, north; with
    /// [`VelocityHeading::GyroField`] on the gyroscope's heading), m/s, after the step gate.
    last_velocity: (f64, f64),
    /// Time of the last sample the handheld pipeline took, s.
    last_sample_s: f64,
    /// The last window's speed as the model said it (before the step gate), m/s, and the time
    /// its stride ends, s.
    last_speed: Option<(f64, f64)>,
    /// The last window's walking direction off the phone's forward axis, rad (see
    /// [`Self::last_window_lateral_rad`]).
    last_lateral_rad: Option<f64>,
    /// The handheld pipeline's last step, as it gave it (its own length and heading).
    last_pdr_step: Option<StepEvent>,
    steps: u64,
    diagnostics: LearnedDiagnostics,
}

/// One window's displacement on the gyroscope's heading, kept to be redrawn.
#[derive(Debug, Clone, Copy)]
struct RawStep {
    /// The time its stride ends, s.
    t_s: f64,
    /// East and north on the gyroscope's heading, m.
    d_m: (f64, f64),
    /// The fit's `U` then ([`FieldOffset::up_integral_s`]), s.
    up_integral_s: nalgebra::Vector3<f64>,
}

/// [`VelocityHeading::GyroField`]: the field's attitude, the fit, and the recent windows'
/// displacements on the gyroscope's heading, from which the shown walk is redrawn.
#[derive(Debug, Clone)]
struct GyroField {
    /// A MARG attitude beside the gyroscope's: the field's heading.
    marg: AttitudeStepper,
    fit: FieldOffset,
    /// The last `horizon` windows' displacements (older ones stay as drawn).
    recent: std::collections::VecDeque<RawStep>,
    /// [`LearnedNav::REDRAW_WINDOWS`], or a quarter of a smaller trajectory's capacity (the part
    /// it never thins).
    horizon: usize,
}

/// Why a learned method could not be built.
pub fn model_mismatch(method: LearnedMethod, found: OutputSemantics) -> SettingsError {
    let rule = match method {
        LearnedMethod::DlHeading => "dl-heading needs a model whose output is heading-cos-sin",
        LearnedMethod::DlVelocity => "dl-velocity needs a model whose output is velocity-yaw-frame",
    };
    SettingsError::new("model.output", format!("{found:?}"), rule)
}

impl LearnedNav {
    /// [`VelocityHeading::GyroField`]: the most recent windows redrawn as the field's fit moves
    /// (one an hour's walk at one window a second); older ones stay as they were drawn.
    pub const REDRAW_WINDOWS: usize = 3600;

    /// A learned method at the origin running `model`; refused when the settings break a rule or
    /// the model's output is not the method's.
    pub fn new(settings: LearnedSettings, model: Arc<LearnedModel>) -> Result<Self, SettingsError> {
        settings.validate()?;
        if !settings.method.accepts(model.semantics()) {
            return Err(model_mismatch(settings.method, model.semantics()));
        }
        let gyro = settings.method == LearnedMethod::DlVelocity && settings.heading == VelocityHeading::GyroField;
        let h = settings.handheld;
        let horizon = Self::REDRAW_WINDOWS.min(h.trajectory_capacity / 4).max(1);
        let field = gyro.then(|| {
            let marg = crate::attitude::MadgwickSettings { variant: crate::attitude::MadgwickVariant::Marg, ..h.attitude };
            GyroField {
                marg: HandheldSettings { attitude: marg, ..h }.attitude_stepper(),
                fit: FieldOffset::new(settings.field),
                recent: std::collections::VecDeque::with_capacity(horizon),
                horizon,
            }
        });
        Ok(LearnedNav {
            settings,
            pdr: HandheldPdr::new(if gyro { h.with_gyro_heading() } else { h })?,
            field,
            windows: ModelWindows::every(model, settings.window_every as usize)?,
            position: RhoTheta::new(0.0, 0.0),
            trajectory: Trajectory::with_capacity(settings.handheld.trajectory_capacity),
            heading_rad: None,
            device_yaw_rad: None,
            last_point_s: None,
            last_length_m: 0.0,
            last_step_s: f64::NEG_INFINITY,
            last_velocity: (0.0, 0.0),
            last_sample_s: f64::NEG_INFINITY,
            last_speed: None,
            last_lateral_rad: None,
            last_pdr_step: None,
            steps: 0,
            diagnostics: LearnedDiagnostics::default(),
        })
    }

    /// Settings in use.
    pub fn settings(&self) -> &LearnedSettings {
        &self.settings
    }

    /// Whether the walk so far is redrawn as the method learns ([`VelocityHeading::GyroField`]):
    /// a page placing it by a known first leg keeps that leg as it is redrawn.
    pub fn redraws(&self) -> bool {
        self.field.is_some()
    }

    /// The handheld pipeline underneath (attitude, steps).
    pub fn handheld(&self) -> &HandheldPdr {
        &self.pdr
    }

    /// The model.
    pub fn model(&self) -> &LearnedModel {
        self.windows.model()
    }

    /// `dl-velocity`: the last window's speed as the model said it (before the step gate), m/s,
    /// and the time its stride ends, s; `None` before the first window.
    pub fn last_window_speed(&self) -> Option<(f64, f64)> {
        self.last_speed
    }

    /// The last model window's walking direction off the phone's forward axis, rad,
    /// counter-clockwise (left) positive: `atan2(left, forward)` of its velocity, clamped to
    /// ±[`LATERAL_MAX_RAD`], and 0 where the window's speed is under [`LATERAL_MIN_SPEED_MPS`]
    /// (standing: no direction). `None` before the first window.
    pub fn last_window_lateral_rad(&self) -> Option<f64> {
        self.last_lateral_rad
    }

    /// The handheld pipeline's last step as it gave it (its step length and walking heading).
    pub fn last_handheld_step(&self) -> Option<StepEvent> {
        self.last_pdr_step
    }

    /// Counters of the windows and the model.
    pub fn learned_diagnostics(&self) -> LearnedDiagnostics {
        LearnedDiagnostics { windows: *self.windows.stream().diagnostics(), ..self.diagnostics }
    }

    /// The device's forward heading now: the phone's orientation or the attitude filter's.
    fn yaw_now(&self) -> Option<f64> {
        match self.pdr.settings().heading_source {
            HeadingSource::Device => self.device_yaw_rad,
            HeadingSource::Filter => self.pdr.attitude().is_initialised().then(|| self.pdr.attitude().heading_rad()),
        }
    }

    fn point(&mut self, t_s: f64) {
        let (x_m, y_m) = self.position.position_m();
        self.trajectory.push(TrajectoryPoint { t_s, x_m, y_m });
        self.last_point_s = Some(t_s);
    }

    /// `dl-velocity`: `length_m` along `heading_rad` (on the gyroscope's heading with
    /// [`VelocityHeading::GyroField`]) onto the walk, ending at `t_s`.
    fn advance(&mut self, length_m: f64, heading_rad: f64, t_s: f64) {
        let first = self.trajectory.is_empty();
        let Some(f) = self.field.as_mut().filter(|_| !first) else {
            self.position.step(length_m, heading_rad);
            self.point(t_s);
            return;
        };
        if !(length_m.is_finite() && heading_rad.is_finite() && length_m >= 0.0) {
            return;
        }
        if f.recent.len() >= f.horizon {
            f.recent.pop_front();
        }
        let (s, c) = heading_rad.sin_cos();
        f.recent.push_back(RawStep { t_s, d_m: (length_m * c, length_m * s), up_integral_s: f.fit.up_integral_s() });
        self.last_point_s = Some(t_s);
        self.redraw(self.position.distance_m() + length_m);
    }

    /// [`VelocityHeading::GyroField`]: the recent windows redrawn, each turned by the fitted
    /// offset at its time, on from the walk drawn before them (O(recent windows), once a
    /// window; no allocation).
    fn redraw(&mut self, distance_m: f64) {
        let Some(f) = self.field.as_mut() else { return };
        let Some(front) = f.recent.front() else { return };
        f.fit.solve();
        self.trajectory.truncate_from(front.t_s);
        let Some(&anchor) = self.trajectory.points().next_back() else { return };
        let (mut x_m, mut y_m) = (anchor.x_m, anchor.y_m);
        for r in &f.recent {
            let (s, c) = f.fit.offset_rad(&r.up_integral_s).sin_cos();
            (x_m, y_m) = (x_m + c * r.d_m.0 - s * r.d_m.1, y_m + s * r.d_m.0 + c * r.d_m.1);
            self.trajectory.push(TrajectoryPoint { t_s: r.t_s, x_m, y_m });
        }
        self.position.move_to(x_m, y_m, distance_m);
    }

    /// The offset the velocity's heading is turned by to be shown now, rad (0 but with
    /// [`VelocityHeading::GyroField`]).
    fn offset_now(&mut self) -> f64 {
        self.field.as_mut().map_or(0.0, |f| {
            f.fit.solve();
            f.fit.offset_rad(&f.fit.up_integral_s())
        })
    }

    /// The end of a recording: `dl-velocity`'s trajectory ends at its last window's stride, up to
    /// a stride and half a window before the last sample; that time is dead-reckoned at the last
    /// window's velocity, so that a walk's last metres are on its path (the mall's walks end
    /// within a second of their last waypoint). Nothing for `dl-heading` (its points are its
    /// steps), before the first window, or when the last window is more than `max_window_dt_s`
    /// behind the last sample (a pause, after which no window formed: its velocity is stale).
    pub fn finish(&mut self) {
        let Some(last) = self.last_point_s else { return };
        let dt = self.last_sample_s - last;
        if self.settings.method != LearnedMethod::DlVelocity || !(dt > 0.0 && dt <= self.settings.max_window_dt_s) {
            return;
        }
        let (ve, vn) = self.last_velocity;
        self.advance(ve.hypot(vn) * dt, vn.atan2(ve), self.last_sample_s);
    }

    /// Runs the model on every window the frames ready complete.
    fn frames(&mut self) {
        // The attitude does not change while the frames of one sample are drained.
        let yaw = self.yaw_now().unwrap_or(f64::NAN);
        while let Some(w) = self.windows.next_window(yaw) {
            let Ok((span, out)) = w else {
                self.diagnostics.model_errors += 1;
                continue;
            };
            let (a, b) = (f64::from(out[0]), f64::from(out[1]));
            match self.settings.method {
                LearnedMethod::DlHeading => {
                    if a.hypot(b) > 1e-6 {
                        self.heading_rad = Some(b.atan2(a));
                    }
                }
                LearnedMethod::DlVelocity => {
                    let (a, b) = with_speed(self.windows.model().semantics(), a, b, f64::from(out[2]));
                    self.integrate(span.start_s, span.end_s, a, b);
                }
            }
        }
    }

    /// `dl-velocity`: the window's velocity `(forward, left)` into the navigation frame and onto
    /// the trajectory.
    fn integrate(&mut self, start_s: f64, end_s: f64, v_fwd: f64, v_left: f64) {
        let Some(psi) = self.windows.stream().aux_mean_rad() else {
            self.diagnostics.no_attitude += 1;
            return;
        };
        let period = 1.0 / self.windows.model().metadata().rate_hz;
        let window_s = end_s - start_s + period;
        let stride_s = self.windows.stream().stride() as f64 * period;
        // The stride of time centred on the window's centre ends here.
        let t_new = start_s + 0.5 * (window_s + stride_s);
        let t_prev = self.last_point_s.unwrap_or(start_s).max(start_s);
        let dt = (t_new - t_prev).clamp(0.0, self.settings.max_window_dt_s);
        let (c, s) = (psi.cos(), psi.sin());
        let (mut ve, mut vn) = (c * v_fwd - s * v_left, s * v_fwd + c * v_left);
        if ve.is_finite() && vn.is_finite() {
            self.last_speed = Some((t_new, ve.hypot(vn)));
            self.last_lateral_rad = Some(lateral_rad(v_fwd, v_left));
        }
        if self.settings.step_gate && self.last_step_s < start_s {
            self.diagnostics.gated += 1;
            (ve, vn) = (0.0, 0.0);
        }
        if self.last_point_s.is_none() {
            self.advance(0.0, 0.0, t_prev);
        }
        self.last_velocity = (ve, vn);
        let speed = ve.hypot(vn);
        if speed > 1e-3 {
            self.heading_rad = Some(vn.atan2(ve) + self.offset_now());
        }
        if t_new > self.last_point_s.unwrap_or(f64::NEG_INFINITY) {
            self.advance(speed * dt, vn.atan2(ve), t_new);
        }
    }
}

impl Navigate for LearnedNav {
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        // The handheld pipeline checks every sample ([`crate::hygiene`]): a rejected one changes
        // nothing here either.
        let event = self.pdr.push(sample)?;
        self.last_sample_s = sample.t_s();
        if let Some(f) = self.field.as_mut() {
            // The turn from the gyroscope's attitude to the field's, at every update of both.
            let gyro = self.pdr.attitude();
            if f.marg.push(sample).is_ok_and(|u| u.is_some()) && f.marg.filter().is_initialised() && gyro.is_initialised() {
                // The turn about the vertical from the gyroscope's frame to the field's: defined
                // at any tilt (a heading of a phone held upright is not).
                let to_enu = gyro.device_to_enu();
                let east = f.marg.filter().device_to_enu() * to_enu.inverse() * nalgebra::Vector3::x();
                let up = to_enu.inverse() * nalgebra::Vector3::z();
                f.fit.update(sample.t_s(), east.y.atan2(east.x), &up);
            }
        }
        if let Some(step) = event.as_ref().and_then(NavEvent::step) {
            self.last_step_s = step.t_s;
            self.last_pdr_step = Some(*step);
        }
        if self.windows.push(sample) {
            self.frames();
        }
        if let Sample::Orientation(o) = sample {
            self.device_yaw_rad = Some(crate::attitude::madgwick::forward_heading_rad(&o.device_to_enu));
        }
        let Some(step) = event.as_ref().and_then(NavEvent::step) else { return Ok(None) };
        let heading_rad = self.heading_rad.unwrap_or(step.heading_rad);
        let length_m = match self.settings.method {
            LearnedMethod::DlHeading => {
                if self.trajectory.is_empty() {
                    self.point(step.t_s);
                }
                self.position.step(step.length_m, heading_rad);
                self.point(step.t_s);
                step.length_m
            }
            // The step's length: the distance integrated since the previous step.
            LearnedMethod::DlVelocity => {
                let d = self.position.distance_m();
                let l = (d - self.last_length_m).max(0.0);
                self.last_length_m = d;
                l
            }
        };
        self.steps += 1;
        let (x_m, y_m) = self.position.position_m();
        Ok(Some(NavEvent::Step(StepEvent { t_s: step.t_s, index: self.steps, length_m, heading_rad, x_m, y_m })))
    }

    fn state(&self) -> NavState {
        let p = self.pdr.state();
        let (x_m, y_m) = self.position.position_m();
        NavState {
            x_m,
            y_m,
            distance_m: self.position.distance_m(),
            heading_deg: self.heading_rad.map_or(p.heading_deg, f64::to_degrees),
            motion_mode: MotionMode::Handheld,
            ..p
        }
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    fn diagnostics(&self) -> NavDiagnostics {
        NavDiagnostics { method: self.settings.method.name(), ..self.pdr.diagnostics() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::AccelSample;

    fn model(name: &str) -> Arc<LearnedModel> {
        let (w, m): (&[u8], &str) = match name {
            "dl-velocity" => (include_bytes!("../../models/dl-velocity.safetensors"), include_str!("../../models/dl-velocity.json")),
            _ => (include_bytes!("../../models/dl-heading.safetensors"), include_str!("../../models/dl-heading.json")),
        };
        Arc::new(LearnedModel::load(w, m).unwrap())
    }

    #[test]
    fn the_walking_direction_off_the_phone_s_axis_is_clamped_and_none_when_standing() {
        assert_eq!(lateral_rad(1.2, 0.0), 0.0);
        assert!((lateral_rad(1.0, 1.0) - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((lateral_rad(1.0, -0.2) + 0.2f64.atan2(1.0)).abs() < 1e-12);
        // Sideways or backwards: clamped.
        assert_eq!(lateral_rad(0.0, -1.0), -LATERAL_MAX_RAD);
        assert_eq!(lateral_rad(-1.0, 0.1), LATERAL_MAX_RAD);
        // Standing (under 0.3 m/s) or not a number: no direction.
        assert_eq!(lateral_rad(0.1, 0.2), 0.0);
        assert_eq!(lateral_rad(f64::NAN, 1.0), 0.0);
        assert_eq!(lateral_rad(1.0, f64::INFINITY), 0.0);
    }

    #[test]
    fn dl_velocity_runs_a_window_per_second_and_moves() {
        let walk = crate::synthetic::default_walk();
        let mut nav = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlVelocity), model("dl-velocity")).unwrap();
        let mut steps = 0;
        for (i, s) in walk.recording.samples.iter().enumerate() {
            if i == 5000 {
                // A rejected sample changes nothing.
                let before = (nav.state(), nav.trajectory().len(), nav.learned_diagnostics());
                let bad = Sample::Accel(AccelSample { t_s: f64::NAN, accel_mps2: nalgebra::Vector3::zeros() });
                assert!(nav.push(&bad).is_err());
                assert_eq!((nav.state().x_m, nav.trajectory().len(), nav.learned_diagnostics()), (before.0.x_m, before.1, before.2));
            }
            if let Ok(Some(NavEvent::Step(_))) = nav.push(s) {
                steps += 1;
            }
        }
        let d = nav.learned_diagnostics();
        let (t0, t1) = walk.recording.time_span_s().unwrap();
        // One window per second once the first 2 s are in.
        assert!((d.windows.windows as f64 - (t1 - t0 - 2.0)).abs() <= 2.0, "{d:?} over {} s", t1 - t0);
        assert_eq!(d.model_errors, 0);
        let s = nav.state();
        assert_eq!(s.steps, steps);
        assert!(s.distance_m > 10.0, "{s:?}");
        assert_eq!(nav.diagnostics().method, "dl-velocity");
        assert_eq!(nav.trajectory().len() as u64, d.windows.windows - d.no_attitude + 1);
    }

    #[test]
    fn every_other_window_halves_the_model_s_work_and_walks_as_far() {
        let walk = crate::synthetic::default_walk();
        let run = |every: u32| {
            let mut nav = LearnedNav::new(LearnedSettings { window_every: every, ..LearnedSettings::new(LearnedMethod::DlVelocity) }, model("dl-velocity")).unwrap();
            for s in &walk.recording.samples {
                let _ = nav.push(s);
            }
            (nav.learned_diagnostics().windows.windows, nav.state().distance_m, nav.last_window_speed())
        };
        let (w1, d1, _) = run(1);
        let (w2, d2, v2) = run(2);
        assert!(w2 * 2 >= w1 - 2 && w2 * 2 <= w1 + 2, "{w1} windows against {w2}");
        // Each window's velocity stands for its two strides (within `max_window_dt_s`).
        assert!((d2 / d1 - 1.0).abs() < 0.1, "{d1:.2} m against {d2:.2} m");
        assert!(v2.is_some_and(|(v, _)| v.is_finite() && v > 0.0), "{v2:?}");
        for bad in [0, 11] {
            let e = LearnedNav::new(LearnedSettings { window_every: bad, ..LearnedSettings::new(LearnedMethod::DlVelocity) }, model("dl-velocity")).unwrap_err();
            assert_eq!(e.name, "window_every");
        }
    }

    #[test]
    fn the_gyroscope_heading_with_the_field_follows_the_attitude_and_redraws_only_its_horizon() {
        let walk = crate::synthetic::default_walk();
        let run = |settings: LearnedSettings| {
            let mut nav = LearnedNav::new(settings, model("dl-velocity")).unwrap();
            for s in &walk.recording.samples {
                let _ = nav.push(s);
            }
            nav.finish();
            nav
        };
        let gyro_field = LearnedSettings { heading: VelocityHeading::GyroField, ..LearnedSettings::new(LearnedMethod::DlVelocity) };
        let field = run(gyro_field);
        let attitude = run(LearnedSettings::new(LearnedMethod::DlVelocity));
        assert_eq!(field.settings().heading, VelocityHeading::GyroField);
        // The synthetic field is clean: one offset near 0, no bias, and the same walk as on the
        // MARG attitude within a few per cent of its length.
        let f = field.field.as_ref().unwrap();
        assert!(f.fit.count() > 1000 && f.fit.bias_rps().is_none());
        let (a, b) = (field.state(), attitude.state());
        assert!((a.distance_m - b.distance_m).abs() < 1e-6, "{} {}", a.distance_m, b.distance_m);
        let apart = (a.x_m - b.x_m).hypot(a.y_m - b.y_m);
        assert!(apart < 0.05 * b.distance_m, "{apart} m apart after {} m", b.distance_m);
        assert_eq!(field.trajectory().len(), attitude.trajectory().len());
        // A trajectory of 100 points redraws its last 25 windows: the older ones stay as drawn.
        let mut small = gyro_field;
        small.handheld.trajectory_capacity = 100;
        let mut nav = LearnedNav::new(small, model("dl-velocity")).unwrap();
        let mut frozen: Option<TrajectoryPoint> = None;
        for s in &walk.recording.samples {
            let _ = nav.push(s);
            assert!(nav.field.as_ref().unwrap().recent.len() <= 25);
            if nav.trajectory().len() == 36 && frozen.is_none() {
                // Point 10, just before the horizon's 25 windows: drawn for the last time.
                frozen = nav.trajectory().points().nth(10).copied();
            }
        }
        let frozen = frozen.expect("a walk longer than the horizon");
        let n = nav.trajectory().len();
        assert!(n > 45 && n < 100, "{n} points");
        assert!(nav.trajectory().points().any(|p| *p == frozen), "{frozen:?} was redrawn");
    }

    #[test]
    fn finishing_puts_the_time_after_the_last_stride_on_the_path() {
        let walk = crate::synthetic::default_walk();
        let mut nav = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlVelocity), model("dl-velocity")).unwrap();
        for s in &walk.recording.samples {
            let _ = nav.push(s);
        }
        let (_, t_end) = walk.recording.time_span_s().unwrap();
        let (n, last, d) = (nav.trajectory().len(), *nav.trajectory().points().last().unwrap(), nav.state().distance_m);
        // The last stride ends before the last sample: half a window and up to a stride.
        assert!(t_end - last.t_s > 0.4 && t_end - last.t_s < 2.1, "last point {} s, end {t_end} s", last.t_s);
        nav.finish();
        let end = *nav.trajectory().points().last().unwrap();
        assert_eq!(nav.trajectory().len(), n + 1);
        assert!((end.t_s - t_end).abs() < 1e-9, "{} against {t_end}", end.t_s);
        // Dead-reckoned at the last window's velocity (the synthetic walker walks to the end).
        let (ve, vn) = nav.last_velocity;
        let moved = nav.state().distance_m - d;
        assert!((moved - ve.hypot(vn) * (t_end - last.t_s)).abs() < 1e-9 && moved > 0.3, "{moved} m");
        // Once: nothing is left after it.
        nav.finish();
        assert_eq!(nav.trajectory().len(), n + 1);
        // After a pause longer than a window's reach, no stale velocity is carried across it.
        let mut paused = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlVelocity), model("dl-velocity")).unwrap();
        let cut = walk.recording.samples.len() / 2;
        for s in &walk.recording.samples[..cut] {
            let _ = paused.push(s);
        }
        // 30 s later, half a second of motion samples: no window forms in it.
        let later = walk.recording.samples[cut..].iter().filter_map(|s| match s {
            Sample::Accel(a) => Some(Sample::Accel(AccelSample { t_s: a.t_s + 30.0, ..*a })),
            Sample::Gyro(g) => Some(Sample::Gyro(crate::sample::GyroSample { t_s: g.t_s + 30.0, ..*g })),
            _ => None,
        });
        for s in later.take(100) {
            let _ = paused.push(&s);
        }
        assert!(paused.last_sample_s - paused.last_point_s.unwrap() > 25.0);
        let before = (paused.trajectory().len(), paused.state().distance_m);
        paused.finish();
        assert_eq!((paused.trajectory().len(), paused.state().distance_m), before);
        // `dl-heading` places its steps as they come: nothing to finish.
        let mut h = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlHeading), model("dl-heading")).unwrap();
        for s in &walk.recording.samples {
            let _ = h.push(s);
        }
        let before = h.trajectory().len();
        h.finish();
        assert_eq!(h.trajectory().len(), before);
    }

    #[test]
    fn a_model_of_another_method_is_refused() {
        let e = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlVelocity), model("dl-heading")).unwrap_err();
        assert_eq!(e.name, "model.output");
        let e = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlHeading), model("dl-velocity")).unwrap_err();
        assert_eq!(e.name, "model.output");
        let bad = LearnedSettings { max_window_dt_s: 0.0, ..LearnedSettings::new(LearnedMethod::DlVelocity) };
        assert!(LearnedNav::new(bad, model("dl-velocity")).is_err());
        // Without a model, the navigator says what it needs.
        assert_eq!(crate::nav::Navigator::new(&crate::nav::NavSettings::Learned(LearnedSettings::new(LearnedMethod::DlVelocity))).unwrap_err().name, "model");
    }

    #[test]
    fn a_speed_output_sets_the_length_and_the_velocity_the_direction() {
        let vs = OutputSemantics::VelocitySpeedYawFrame;
        // Without a speed output the velocity is taken as it is.
        assert_eq!(with_speed(OutputSemantics::VelocityYawFrame, 0.6, 0.8, 5.0), (0.6, 0.8));
        let (f, l) = with_speed(vs, 0.6, 0.8, 1.5);
        assert!((f - 0.9).abs() < 1e-12 && (l - 1.2).abs() < 1e-12, "{f} {l}");
        assert_eq!(with_speed(vs, 0.6, 0.8, -0.2), (0.0, 0.0));
        assert_eq!(with_speed(vs, 0.0, 0.0, 1.0), (1.0, 0.0));
        assert!(LearnedMethod::DlVelocity.accepts(vs) && !LearnedMethod::DlHeading.accepts(vs));
        assert_eq!(LearnedMethod::for_output(vs), Some(LearnedMethod::DlVelocity));
    }

    #[test]
    fn dl_heading_steers_pdr_steps() {
        let walk = crate::synthetic::default_walk();
        let mut nav = LearnedNav::new(LearnedSettings::new(LearnedMethod::DlHeading), model("dl-heading")).unwrap();
        let mut pdr = HandheldPdr::new(HandheldSettings::default()).unwrap();
        for s in &walk.recording.samples {
            let _ = nav.push(s);
            let _ = pdr.push(s);
        }
        // Same steps and step lengths as the handheld pipeline, another heading.
        assert_eq!(nav.state().steps, pdr.state().steps);
        assert!((nav.state().distance_m - pdr.state().distance_m).abs() < 1e-9);
        assert!(nav.learned_diagnostics().windows.windows > 10);
    }
}
