//! [`FusedNav`]: routes each sample to the handheld pipeline and to the aids, and each
//! measurement an aid proposes to the filter; turns or rescales the walk so far when a
//! correction is one the whole walk shares.

use std::sync::Arc;

use super::building::axis_measurement;
use super::config::FusedSettings;
use super::ekf::Filter;
use super::layout::{PositionCovariance, AXIS, GYRO_BIAS, HEADING, POS_E, POS_N, REF_E, REF_N, SCALE, SPEED_BIAS};
use super::mag_block::{field_offset_rad, MagBlocks, MagMeasurement};
use super::path::{pivot, Path, SmoothedPath};
use super::predict::rotation;
use super::speed_window::{SpeedMeasurement, SpeedWindow, SpeedWindows};
use super::trail::TrailView;
use super::still::StillBlocks;
use super::straight::StraightStretches;
use crate::attitude::madgwick::MadgwickVariant;
use crate::heading::wrap_pi;
use crate::hygiene::Rejection;
use crate::model::learned_model::LearnedModel;
use crate::nav::handheld::HandheldPdr;
use crate::nav::{LearnedMethod, MotionMode, NavDiagnostics, NavEvent, NavState, Navigate, StepEvent};
use crate::position::Trajectory;
use crate::sample::Sample;
use crate::settings::SettingsError;
use nalgebra::Vector3;
use serde::Serialize;

/// What the filter did, for inspection.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FusedDiagnostics {
    /// Magnetometer blocks found quasi-static and fused.
    pub mag_updates: u64,
    /// Magnetometer blocks refused as not quasi-static.
    pub mag_disturbed_blocks: u64,
    /// Quasi-static blocks refused by the innovation gate.
    pub mag_gated: u64,
    /// Learned-speed updates of the scale (windows with a model).
    pub speed_updates: u64,
    /// Windows whose speed was refused by the gate or skipped (too little walking, model error).
    pub speed_skipped: u64,
    /// Zero-angular-rate updates (still blocks).
    pub zaru_updates: u64,
    /// Drift-elimination updates.
    pub hde_updates: u64,
    /// Straight-stretch steps seen by drift elimination.
    pub straight_steps: u64,
    /// Learnt dominant direction (modulo 90°), degrees counter-clockwise from the navigation
    /// frame's east, once concentrated.
    pub dominant_deg: Option<f64>,
    /// 1σ of [`Self::dominant_deg`] once it is a state, degrees (the absolute heading's
    /// uncertainty included).
    pub dominant_sd_deg: Option<f64>,
    /// Whether the building's axis ([`super::BuildingAxisSettings::azimuth_deg`]) was fused
    /// (false when none is set, before the dominant direction is learnt, or when it was gated
    /// out).
    pub building_axis_fused: bool,
    /// Bias estimate, deg/s.
    pub bias_dps: f64,
    /// Bias uncertainty (1σ), deg/s.
    pub bias_sd_dps: f64,
    /// Step-length scale estimate.
    pub scale: f64,
    /// The learned model's relative speed bias on this walk (`β`; 0 without a model or with
    /// [`super::SpeedSettings::bias_sd`] 0).
    pub speed_bias: f64,
    /// 1σ of [`Self::speed_bias`].
    pub speed_bias_sd: f64,
    /// Walking-heading uncertainty (1σ), degrees.
    pub heading_sd_deg: f64,
    /// Whether the absolute heading has been fixed (by agreeing quasi-static magnetometer blocks
    /// or the device's absolute orientation): before it, the walk's direction on a map is the
    /// provisional one of the first field sample, or the attitude's start yaw without one.
    pub heading_fixed: bool,
    /// The angle the walk so far has been turned by since the start, degrees counter-clockwise
    /// ([`FusedNav::frame_turned_rad`]): what a page that placed the walk by a rotation of its own
    /// turns that rotation back by (docs/live.md).
    pub frame_turned_deg: f64,
}

impl FusedDiagnostics {
    /// [`Self::dominant_deg`] as an azimuth, degrees clockwise from the navigation frame's north,
    /// in [0, 90): what [`super::BuildingAxisSettings::azimuth_deg`] takes and
    /// [`crate::heading::axis::axis_of`] averages over walks.
    pub fn dominant_azimuth_deg(&self) -> Option<f64> {
        self.dominant_deg.map(|t| (90.0 - t).rem_euclid(90.0))
    }
}

/// The fused method, streaming.
#[derive(Debug, Clone)]
pub struct FusedNav {
    settings: FusedSettings,
    pdr: HandheldPdr,
    filter: Filter,
    path: Path,
    mag: MagBlocks,
    still: StillBlocks,
    straight: StraightStretches,
    speed: SpeedWindows,
    steps: u64,
    last_step: Option<StepEvent>,
    /// Whether the frame was put on magnetic north by the first field sample
    /// ([`Self::provisional_frame`]).
    provisional: bool,
    /// The angle the walk so far has been turned by, in all ([`Self::frame_turned_rad`]), rad.
    turned_rad: f64,
    diag: FusedDiagnostics,
}

impl FusedNav {
    /// A fused navigator at the origin; settings outside their rules are refused.
    pub fn new(settings: FusedSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let mut handheld = settings.handheld;
        handheld.attitude.variant = MadgwickVariant::Imu;
        let pdr = HandheldPdr::new(handheld)?;
        Ok(Self {
            settings,
            pdr,
            filter: Filter::new(&settings),
            path: Path::new(handheld.trajectory_capacity),
            mag: MagBlocks::default(),
            still: StillBlocks::default(),
            straight: StraightStretches::default(),
            speed: SpeedWindows::default(),
            steps: 0,
            last_step: None,
            provisional: false,
            turned_rad: 0.0,
            diag: FusedDiagnostics { scale: 1.0, ..Default::default() },
        })
    }

    /// A fused navigator that also runs `model` (a `dl-velocity` model: velocity per window) and
    /// fuses its speed as a measurement of the step-length scale. The steps and the model read
    /// the same accelerometer; the model informs only the scale (the steps carry no information
    /// on it, only a count), so nothing is counted twice; its error shared by one walker's
    /// windows is the state `β` ([`super::SpeedSettings::bias_sd`]), and each window's own is
    /// the variance the model predicts for it where it has a variance head (`docs/fused.md`).
    pub fn with_model(settings: FusedSettings, model: Arc<LearnedModel>) -> Result<Self, SettingsError> {
        let mut nav = Self::new(settings)?;
        if !LearnedMethod::DlVelocity.accepts(model.semantics()) {
            return Err(crate::nav::learned::model_mismatch(LearnedMethod::DlVelocity, model.semantics()));
        }
        nav.speed = SpeedWindows::with_model(model)?;
        nav.filter.enable_speed_bias(&nav.settings);
        Ok(nav)
    }

    /// Settings in use.
    pub fn settings(&self) -> &FusedSettings {
        &self.settings
    }

    /// The handheld pipeline underneath.
    pub fn handheld(&self) -> &HandheldPdr {
        &self.pdr
    }

    /// What the filter did, and its estimates of the bias, the scale and the heading's uncertainty.
    pub fn fused_diagnostics(&self) -> FusedDiagnostics {
        let (x, p) = (&self.filter.x, &self.filter.p);
        let known = self.filter.axis_known;
        FusedDiagnostics {
            mag_disturbed_blocks: self.mag.disturbed,
            bias_dps: x[GYRO_BIAS].to_degrees(),
            bias_sd_dps: p[(GYRO_BIAS, GYRO_BIAS)].max(0.0).sqrt().to_degrees(),
            scale: x[SCALE],
            speed_bias: x[SPEED_BIAS],
            speed_bias_sd: p[(SPEED_BIAS, SPEED_BIAS)].max(0.0).sqrt(),
            heading_sd_deg: p[(HEADING, HEADING)].max(0.0).sqrt().to_degrees(),
            dominant_deg: if known { Some(x[AXIS].to_degrees()) } else { self.straight.dominant_rad(&self.settings.straight).map(f64::to_degrees) },
            dominant_sd_deg: known.then(|| p[(AXIS, AXIS)].max(0.0).sqrt().to_degrees()),
            heading_fixed: self.filter.heading_known,
            frame_turned_deg: self.turned_rad.to_degrees(),
            ..self.diag
        }
    }

    /// The current position covariance.
    pub fn position_covariance(&self) -> PositionCovariance {
        PositionCovariance::of(self.filter.t_prop, &self.filter.p)
    }

    /// The position covariance at each trajectory point (same order, decimated with it).
    pub fn covariances(&self) -> impl ExactSizeIterator<Item = &PositionCovariance> + '_ {
        self.path.covariances()
    }

    /// From now on, also carry the covariance of the position relative to the current one
    /// (a known point the walker is at: a landmark, a scanned code, the start a page put the
    /// walk on), exactly, by keeping a copy of the position in the state (stochastic cloning;
    /// nothing measures it, so the heading, scale and bias estimates do not change). The walk's
    /// later turns (an absolute heading correction that the walk so far shares) pivot on this
    /// point instead of the origin, so that it stays where it was put: the walk's shape is the
    /// same, only its place. A later call moves the reference.
    pub fn mark_reference(&mut self) {
        self.filter.mark_reference();
        // The trail is drawn through the point the filter's position is at (its last step).
        let t = self.last_step.map_or_else(|| self.path.trajectory.points().next().map_or(f64::NAN, |p| p.t_s), |s| s.t_s);
        self.filter.history.trail.pin(t);
    }

    /// The angle the walk so far has been turned by since the start, rad, counter-clockwise,
    /// wrapped to (−π, π]: the sum of every change of frame (the first field sample, the first
    /// agreed magnetometer blocks, later corrections of the heading the whole walk shares),
    /// each about the reference point once one is marked. A page that placed the walk on the
    /// map by a rotation of its own (a known start bearing, `docs/live.md`) turns that rotation
    /// back by what this grew since, so that the walk stays placed as it was.
    pub fn frame_turned_rad(&self) -> f64 {
        self.turned_rad
    }

    /// The covariance of the current position relative to the reference point
    /// ([`Self::mark_reference`]), or `None` before one is marked.
    pub fn relative_position_covariance(&self) -> Option<PositionCovariance> {
        self.filter.reference.then(|| PositionCovariance::relative(self.filter.t_prop, &self.filter.p))
    }

    /// The covariance relative to the reference point at `t_s`, linearly interpolated between
    /// trajectory points; `None` before a reference was marked.
    pub fn relative_covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        self.path.relative_covariance_at(t_s)
    }

    /// The position covariance at `t_s`, linearly interpolated between trajectory points.
    pub fn covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        self.path.covariance_at(t_s)
    }

    /// The walk smoothed: every step's heading and scale as the whole walk so far tells them
    /// (a Rauch-Tung-Striebel pass over the filter's kept epochs), the path dead-reckoned again
    /// from them, and each point's smoothed position covariance. The live state is untouched.
    /// `None` when the smoother is off (`smoother_epochs` 0) or nothing was recorded.
    /// Allocates; meant for the end of a replay or an occasional redraw, not for every sample.
    pub fn smoothed(&self) -> Option<SmoothedPath> {
        self.path.smoothed(&self.settings, &self.filter.history, &self.filter.x, &self.filter.p)
    }

    /// The trail: the walk as everything so far tells it, brought up to now (the steps in the
    /// smoother's ring smoothed again, the older ones as the trail last showed them; drawn
    /// through the reference point once one is marked), for a page to draw behind the walker
    /// while the dot is the current position ([`Navigate::state`]). Cost per call: one pass
    /// over at most [`FusedSettings::smoother_epochs`] epochs, whatever the walk's length;
    /// memory fixed at construction; nothing allocated. With the smoother off, the path.
    pub fn trail(&mut self) -> TrailView<'_> {
        if self.settings.smoother_epochs == 0 {
            return TrailView::of(&self.path.trajectory);
        }
        let reference = (self.filter.x[REF_E], self.filter.x[REF_N]);
        self.filter.history.update_trail(&self.settings, &self.filter.x, reference);
        self.filter.history.trail.view()
    }

    /// A gated update of what the whole walk's heading shares (a magnetometer block, the
    /// building's axis): once the dominant direction is a state, what it turns `θ` by is a
    /// correction of the walk so far, which turns with it.
    fn shared_heading_update(&mut self, update: impl FnOnce(&mut Filter) -> bool) -> bool {
        let (theta, pos) = (self.filter.x[AXIS], self.filter.position());
        if !update(&mut self.filter) {
            return false;
        }
        if self.filter.axis_known {
            // The whole walk, the current position included, turns with the shared heading.
            self.turn_walk(wrap_pi(self.filter.x[AXIS] - theta), pos);
        }
        true
    }

    /// Turns the walk by `angle` about its anchor: the position becomes `from` turned, and what
    /// was recorded in the navigation frame (the trajectory and its covariances, the straight
    /// headings) turns with it: a change of frame for the walk so far. The anchor is the
    /// reference point once one is marked ([`Self::mark_reference`]: where the walk was put on
    /// the world, e.g. a known start), else the origin: the point that a page pinned stays
    /// pinned, and the position shown jumps only by what the turn says of the walk since it.
    fn turn_walk(&mut self, angle: f64, from: (f64, f64)) {
        if angle == 0.0 || !angle.is_finite() {
            return;
        }
        self.turned_rad = wrap_pi(self.turned_rad + angle);
        let (r, c) = (rotation(angle), self.filter.pivot());
        self.filter.turn_position(from, |p| pivot(&r, c, p));
        self.path.turn(angle, c);
        self.filter.history.trail.turn(angle, c);
        self.straight.turn(angle, !self.filter.axis_known);
    }

    fn on_gyro(&mut self, t_s: f64, gyro_rps: &Vector3<f64>) {
        if !self.settings.still.enabled || !self.pdr.attitude().is_initialised() {
            return;
        }
        let up = (self.pdr.attitude().device_to_enu() * gyro_rps).z;
        if let Some(m) = self.still.on_gyro(&self.settings.still, t_s, gyro_rps, up) {
            self.filter.propagate(&self.settings, t_s);
            if self.filter.zaru_update(&m) {
                self.diag.zaru_updates += 1;
            }
        }
    }

    /// Feeds the model; every window ready measures the scale.
    fn on_speed_sample(&mut self, sample: &Sample) {
        if !self.speed.push(sample) {
            return;
        }
        while let Some(w) = self.speed.next_window(&self.settings.speed) {
            let SpeedWindow::Measured(m) = w else {
                self.diag.speed_skipped += 1;
                continue;
            };
            self.filter.propagate(&self.settings, m.end_s.max(self.filter.t_prop));
            if self.speed_measurement(&m) {
                self.diag.speed_updates += 1;
            } else {
                self.diag.speed_skipped += 1;
            }
        }
    }

    /// One window's measurement of the scale, gated; the walk so far is redrawn at the new
    /// scale (every point is a sum of steps from the start at about the old one).
    fn speed_measurement(&mut self, m: &SpeedMeasurement) -> bool {
        let Some(factor) = self.filter.speed_update(m) else { return false };
        if factor.is_finite() && factor > 0.0 {
            self.path.rescale(factor);
            self.filter.history.trail.rescale(factor, self.path.start());
        }
        true
    }

    fn on_mag(&mut self, t_s: f64, mag_ut: &Vector3<f64>) {
        if !self.settings.magnetometer.enabled || !self.pdr.attitude().is_initialised() {
            return;
        }
        let w = self.pdr.attitude().device_to_enu() * mag_ut;
        let declination = self.pdr.settings().heading.offset_rad;
        if !self.provisional {
            self.provisional_frame(&w, declination);
        }
        if let Some(m) = self.mag.push(&self.settings.magnetometer, t_s, &w, declination) {
            self.filter.propagate(&self.settings, t_s);
            self.mag_measurement(&m);
        }
    }

    /// The first usable field sample puts the frame on magnetic north (what a MARG attitude
    /// does on its first sample): what is shown before the first agreed blocks is then drawn in
    /// about the frame they fix, instead of the attitude's arbitrary start yaw, which they would
    /// turn by any angle (a page that placed the walk on the map meanwhile would see it jump).
    fn provisional_frame(&mut self, w: &Vector3<f64>, declination_rad: f64) {
        if self.filter.heading_known || w.x.hypot(w.y) <= 1e-6 || !w.iter().all(|v| v.is_finite()) {
            return;
        }
        self.provisional = true;
        let shift = self.filter.provisional_heading(field_offset_rad(w, declination_rad));
        self.change_frame(shift);
    }

    /// Before the first absolute heading, the frame the walk was drawn in turned by `shift`
    /// (rad): the walk so far, the current position and the recent step headings turn with it.
    fn change_frame(&mut self, shift: f64) {
        self.turn_walk(shift, self.filter.position());
        self.straight.turn_recent(shift);
    }

    /// One quasi-static block. The heading is first set by blocks that agree (one block in a
    /// steady but bent field must not set it); afterwards each block is gated.
    fn mag_measurement(&mut self, m: &MagMeasurement) {
        let s = self.settings.magnetometer;
        let known = self.filter.heading_known;
        if !self.mag.spaced(&s, self.filter.t_prop, known) {
            return;
        }
        if known {
            if self.shared_heading_update(|f| f.mag_update(m)) {
                self.diag.mag_updates += 1;
                self.mag.clear();
            } else {
                self.diag.mag_gated += 1;
            }
            return;
        }
        if let Some(mean) = self.mag.agree(&s, m.offset_rad) {
            let shift = self.filter.reset_heading(mean, m.sd_rad / (s.agree_blocks as f64).sqrt());
            // The walk so far was dead-reckoned in the old frame: it turns with it.
            self.change_frame(shift);
            self.diag.mag_updates += 1;
        }
    }

    fn on_step(&mut self, ev: StepEvent) -> StepEvent {
        self.still.on_step();
        self.speed.on_step(ev.t_s, ev.length_m);
        self.filter.propagate(&self.settings, ev.t_s);
        let (l, psi_att) = (ev.length_m, ev.heading_rad);
        let k = self.filter.x[SCALE];
        let psi = self.filter.predict_step(&self.settings, ev.t_s, l, psi_att);
        self.path.distance_m += k * l;
        self.straight_stretch(psi);
        self.steps += 1;
        let (x_m, y_m) = self.filter.position();
        let out = StepEvent { t_s: ev.t_s, index: self.steps, length_m: k * l, heading_rad: psi, x_m, y_m };
        self.path.record_point(ev.t_s, &self.filter.x, &self.filter.p, self.filter.reference);
        self.last_step = Some(out);
        out
    }

    /// Drift elimination on the step just taken (walking heading `psi`): the first
    /// concentrated direction becomes the state `θ` (and meets the building's axis), and a
    /// stretch near it measures the drift.
    fn straight_stretch(&mut self, psi: f64) {
        let s = self.settings.straight;
        let Some(mean) = self.straight.push(&s, psi, !self.filter.axis_known) else { return };
        self.diag.straight_steps += 1;
        let Some(learnt) = self.straight.dominant_rad(&s) else { return };
        if !self.filter.axis_known {
            // The mode, not the mean, of the straight headings: diagonals and bends would pull
            // the mean off the corridors.
            self.filter.init_axis(self.straight.dominant_mode(&s, learnt), s.direction_sd_deg.to_radians());
            if let Some(m) = axis_measurement(&self.settings.building_axis, self.filter.x[AXIS]) {
                self.diag.building_axis_fused = self.shared_heading_update(|f| f.axis_update(&m));
            }
        }
        if let Some(m) = StraightStretches::measurement(&s, mean, self.filter.x[AXIS]) {
            if self.filter.drift_update(&m) {
                self.diag.hde_updates += 1;
            }
        }
    }
}

impl Navigate for FusedNav {
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        let ev = self.pdr.push(sample)?;
        let t = sample.t_s();

        if self.path.trajectory.is_empty() && !self.pdr.trajectory().is_empty() {
            self.filter.propagate(&self.settings, t);
            self.path.record_point(t, &self.filter.x, &self.filter.p, self.filter.reference);
            self.filter.history.trail.start(t, self.filter.position());
        }
        self.on_speed_sample(sample);
        match sample {
            Sample::Gyro(g) => self.on_gyro(t, &g.gyro_rps),
            Sample::Accel(a) => self.still.on_accel(&a.accel_mps2),
            Sample::Mag(m) => self.on_mag(t, &m.mag_ut),
            // No magnetometer in the stream (a browser): the device's absolute orientation is the
            // field's stand-in, through the same quasi-static checks.
            Sample::Orientation(o) if self.pdr.attitude_stepper().orientation_is_reference() => {
                self.on_mag(t, &crate::attitude::stepper::north_reference_ut(&o.device_to_enu));
            }
            _ => {}
        }
        Ok(match ev {
            Some(NavEvent::Step(step)) => Some(NavEvent::Step(self.on_step(step))),
            other => other,
        })
    }

    fn state(&self) -> NavState {
        let pdr = self.pdr.state();
        let att = self.pdr.attitude();
        let heading = if att.is_initialised() { wrap_pi(att.heading_rad() + self.filter.x[HEADING]).to_degrees() } else { f64::NAN };
        NavState {
            t_s: pdr.t_s,
            steps: self.steps,
            distance_m: self.path.distance_m,
            x_m: self.filter.x[POS_E],
            y_m: self.filter.x[POS_N],
            heading_deg: heading,
            rejected: pdr.rejected,
            last_step_length_m: self.last_step.map_or(0.0, |s| s.length_m),
            motion_mode: MotionMode::Handheld,
            carry_position: pdr.carry_position,
            floor: 0,
            height_m: None,
            height_sd_m: None,
        }
    }

    fn trajectory(&self) -> &Trajectory {
        &self.path.trajectory
    }

    fn diagnostics(&self) -> NavDiagnostics {
        NavDiagnostics { method: "fused", ..self.pdr.diagnostics() }
    }
}

#[cfg(test)]
mod tests {
    use super::super::config::{MagnetometerSettings, SpeedSettings};
    use super::*;
    use crate::nav::{NavSettings, Navigator, Replay};

    /// One speed window: `z` m by the model against `steps_m` of unscaled steps, variance `r`.
    pub(super) fn speed(nav: &mut FusedNav, z: f64, steps_m: f64, r: f64) -> bool {
        nav.speed_measurement(&SpeedMeasurement { end_s: nav.filter.t_prop, distance_m: z, steps_m, variance_m2: r })
    }

    #[test]
    fn bad_settings_are_refused() {
        let s = FusedSettings { magnetometer: MagnetometerSettings { noise_deg: f64::NAN, ..Default::default() }, ..Default::default() };
        assert_eq!(FusedNav::new(s).unwrap_err().name, "magnetometer.noise_deg");
    }

    #[test]
    fn walks_the_synthetic_walk_like_pdr_with_a_covariance_that_grows() {
        let walk = crate::synthetic::default_walk();
        let fused = Replay::run(&walk.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let pdr = Replay::run(&walk.recording, &NavSettings::default()).unwrap();
        let (f, p) = (fused.summary(), pdr.summary());
        assert_eq!(f.steps, p.steps);
        // Same steps, same lengths (scale 1 until something measures it).
        assert!((f.distance_m - p.distance_m).abs() < 1e-6 * p.distance_m.max(1.0));
        let nav = fused.navigator.fused().unwrap();
        let covs: Vec<_> = nav.covariances().copied().collect();
        assert_eq!(covs.len(), nav.trajectory().len());
        let tr = |c: &PositionCovariance| c.ee_m2 + c.nn_m2;
        assert_eq!(tr(&covs[0]), 0.0);
        assert!(tr(covs.last().unwrap()) > tr(&covs[covs.len() / 2]));
    }

    /// Windows of a walker whose model reads 10 % short on every window: with the bias state
    /// the scale moves toward 0.9 only as far as the priors split the shared error (k's 0.1
    /// against β's 0.05: 80 % of the way) and keeps an uncertainty the windows cannot remove;
    /// fused as independent (β's σ 0), 200 windows collapse the scale's σ to under 1 %,
    /// a confidence the walker's bias does not allow.
    #[test]
    fn the_models_shared_bias_keeps_the_scale_uncertain() {
        let run = |bias_sd: f64| {
            let mut nav = FusedNav::new(FusedSettings { speed: SpeedSettings { bias_sd, ..Default::default() }, ..Default::default() }).unwrap();
            nav.filter.enable_speed_bias(&nav.settings.clone());
            for _ in 0..200 {
                // 2.5 m of steps, the model 2.25 m, its noise 10 % per window.
                assert!(speed(&mut nav, 2.25, 2.5, 0.25f64.powi(2)));
            }
            let d = nav.fused_diagnostics();
            (d.scale, nav.filter.p[(SCALE, SCALE)].sqrt(), d.speed_bias, d.speed_bias_sd)
        };
        let (k0, sd0, b0, _) = run(0.0);
        assert!((k0 - 0.9).abs() < 0.005 && sd0 < 0.01 && b0 == 0.0, "{k0} ± {sd0}, β {b0}");
        let (k, sd, b, sd_b) = run(0.05);
        // Shrinkage: the product k·(1+β) is measured at 0.9; k takes 0.1²/(0.1²+0.05²) of it.
        let shrink = 0.01 / (0.01 + 0.0025);
        assert!((k - (1.0 - 0.1 * shrink)).abs() < 0.01, "scale {k}");
        assert!((k * (1.0 + b) - 0.9).abs() < 0.005, "k·(1+β) = {}", k * (1.0 + b));
        // σ_k → √(σk²σβ²/(σk²+σβ²)) ≈ 0.045 however many windows.
        assert!((sd - 0.0447).abs() < 0.004 && sd_b > 0.03, "scale σ {sd}, β σ {sd_b}");
    }

    /// A scale correction redraws the walk so far: every point scaled about the start by the
    /// new scale over the old (the product of the factors: the final scale, from 1), and the
    /// distance walked with it; a window the gate refuses moves nothing.
    #[test]
    fn a_scale_correction_redraws_the_walk_so_far() {
        let walk = crate::synthetic::default_walk();
        let mut nav = FusedNav::new(FusedSettings::default()).unwrap();
        for s in &walk.recording.samples {
            let _ = nav.push(s);
        }
        let points = |nav: &FusedNav| nav.trajectory().points().map(|p| (p.x_m, p.y_m)).collect::<Vec<_>>();
        let (before, distance) = (points(&nav), nav.state().distance_m);
        assert!(!speed(&mut nav, 250.0, 2.5, 0.2f64.powi(2)), "far outside the gate");
        assert_eq!(points(&nav), before);
        for _ in 0..50 {
            assert!(speed(&mut nav, 2.0, 2.5, 0.2f64.powi(2)));
        }
        let (after, k) = (points(&nav), nav.fused_diagnostics().scale);
        assert!(k < 0.95, "the scale moved toward 0.8: {k}");
        assert!((nav.state().distance_m - k * distance).abs() < 1e-9 * distance, "{} vs {k}·{distance}", nav.state().distance_m);
        assert_eq!(before.len(), after.len());
        let far = before.iter().zip(&after).max_by(|a, b| a.0 .0.hypot(a.0 .1).total_cmp(&b.0 .0.hypot(b.0 .1))).unwrap();
        assert!(far.0 .0.hypot(far.0 .1) > 10.0);
        for ((x0, y0), (x1, y1)) in before.iter().zip(&after) {
            assert!((x1 - k * x0).abs() < 1e-9 * (1.0 + x0.abs()) && (y1 - k * y0).abs() < 1e-9 * (1.0 + y0.abs()), "{x0},{y0} -> {x1},{y1} at {k}");
        }
    }

    #[test]
    fn rejected_samples_leave_the_state_unchanged() {
        let walk = crate::synthetic::default_walk();
        let mut nav = Navigator::new(&NavSettings::Fused(FusedSettings::default())).unwrap();
        for s in walk.recording.samples.iter().take(3000) {
            let _ = nav.push(s);
        }
        let before = (nav.state(), nav.fused().unwrap().fused_diagnostics(), nav.fused().unwrap().position_covariance());
        let bad = Sample::Gyro(crate::sample::GyroSample { t_s: f64::NAN, gyro_rps: Vector3::new(0.0, 0.0, 0.0) });
        assert!(nav.push(&bad).is_err());
        let after = (nav.state(), nav.fused().unwrap().fused_diagnostics(), nav.fused().unwrap().position_covariance());
        assert_eq!(before.0.x_m, after.0.x_m);
        assert_eq!(before.0.rejected + 1, after.0.rejected);
        assert_eq!(before.1, after.1);
        assert_eq!(before.2, after.2);
    }
}

#[cfg(test)]
mod synthetic_tests {
    use super::super::config::{BuildingAxisSettings, FieldErrorSettings, GyroBiasSettings, MagnetometerSettings, MAX_SMOOTHER_EPOCHS};
    use super::*;
    use crate::nav::{NavSettings, Navigator, Replay};
    use crate::position::TrajectoryPoint;
    use crate::sample::Recording;
    use crate::synthetic::{generate, Leg, SyntheticSettings};
    use nalgebra::{Rotation3, Vector3};

    /// A walk with long straight legs, a stop to stand still in, and a gyroscope bias about the
    /// device's z axis only (its vertical part: bias · cos(pitch)).
    fn walk() -> (SyntheticSettings, crate::synthetic::SyntheticWalk) {
        let s = SyntheticSettings {
            still_before_s: 20.0,
            route: vec![
                Leg { length_m: 30.0, turn_deg: -90.0 },
                Leg { length_m: 20.0, turn_deg: -90.0 },
                Leg { length_m: 30.0, turn_deg: -90.0 },
                Leg { length_m: 20.0, turn_deg: 0.0 },
            ],
            gyro_bias_rps: [0.0, 0.0, 0.5f64.to_radians()],
            ..SyntheticSettings::default()
        };
        let w = generate(&s);
        (s, w)
    }

    /// A trajectory of 16 points (8 is the least it may hold) on a walk of about 140 steps: its
    /// older part is decimated, and the covariances follow it (`path::kept_by`), one per point at
    /// the point's time, on the filter's path and on the smoothed walk.
    #[test]
    fn a_small_trajectory_decimates_and_its_covariances_follow() {
        let (_, w) = walk();
        let mut s = FusedSettings::default();
        s.handheld.trajectory_capacity = 16;
        let mut f = FusedNav::new(s).unwrap();
        for smp in &w.recording.samples {
            let _ = f.push(smp);
        }
        let traj = f.trajectory();
        assert!(traj.dropped() > 50 && traj.len() <= 16, "{} kept, {} dropped", traj.len(), traj.dropped());
        let covs: Vec<&PositionCovariance> = f.covariances().collect();
        assert_eq!(covs.len(), traj.len());
        for (c, p) in covs.iter().zip(traj.points()) {
            assert_eq!(c.t_s, p.t_s);
            assert!(c.ee_m2.is_finite() && c.nn_m2 >= 0.0, "{c:?}");
        }
        let sm = f.smoothed().unwrap();
        assert!(sm.trajectory.dropped() > 0 && sm.trajectory.len() <= 16);
        assert_eq!(sm.covariances.len(), sm.trajectory.len());
        for (c, p) in sm.covariances.iter().zip(sm.trajectory.points()) {
            assert_eq!(c.t_s, p.t_s);
        }
    }

    /// The magnetometer rotated about the device's z axis by up to 40°, varying every second,
    /// between `t0_s` and `t1_s`: what walking past steel does to the field's direction.
    fn disturbed(rec: &Recording, t0_s: f64, t1_s: f64) -> Recording {
        let mut out = rec.clone();
        for s in out.samples.iter_mut() {
            if let Sample::Mag(m) = s {
                if m.t_s >= t0_s && m.t_s <= t1_s {
                    let a = 40f64.to_radians() * (std::f64::consts::TAU * m.t_s / 2.0).sin();
                    m.mag_ut = Rotation3::from_axis_angle(&Vector3::z_axis(), a) * m.mag_ut;
                }
            }
        }
        out
    }

    #[test]
    fn recovers_the_gyro_bias_and_ignores_a_disturbed_stretch() {
        let (s, w) = walk();
        let fused = NavSettings::Fused(FusedSettings::default());
        let clean = Replay::run(&w.recording, &fused).unwrap();
        let f = clean.navigator.fused().unwrap();
        let d = f.fused_diagnostics();
        let true_bias_dps = 0.5 * s.pitch_deg.to_radians().cos();
        let sd_b = f.filter.p[(GYRO_BIAS, GYRO_BIAS)].sqrt().to_degrees();
        // The filter's own uncertainty is small, and the truth lies within 3σ of the estimate:
        // the bias is observable from the 20 s stand-still (zero-rate updates) and from the
        // magnetometer's heading against the integrated gyroscope.
        assert!(d.zaru_updates >= 10, "{d:?}");
        assert!(sd_b < 0.1, "bias σ {sd_b}°/s");
        assert!((d.bias_dps - true_bias_dps).abs() < 3.0 * sd_b, "bias {:.3} vs {true_bias_dps:.3} ± {sd_b:.3}°/s", d.bias_dps);

        // Disturb the field for 20 s of walking (the first leg's second half and the turn).
        let t_walk = s.still_before_s;
        let dist = disturbed(&w.recording, t_walk + 12.0, t_walk + 32.0);
        let run = Replay::run(&dist, &fused).unwrap();
        let g = run.navigator.fused().unwrap().fused_diagnostics();
        // At least 8 of the 20 disturbed 1 s blocks are refused (measured: 9 more than the clean
        // walk's 0; with the synthetic walk's bounce at 2.5 m/s², 12 more than the clean walk's
        // 5, the turns and the start); those that pass, pass as consistent.
        assert!(g.mag_disturbed_blocks >= d.mag_disturbed_blocks + 8, "{g:?} vs {d:?}");
        let (x0, y0) = (clean.summary().final_x_m, clean.summary().final_y_m);
        let (x1, y1) = (run.summary().final_x_m, run.summary().final_y_m);
        let fused_shift = (x1 - x0).hypot(y1 - y0);
        // The MARG attitude of `pdr` follows the disturbed field: the disturbance is real.
        let pdr = NavSettings::default();
        let (p0, p1) = (Replay::run(&w.recording, &pdr).unwrap().summary(), Replay::run(&dist, &pdr).unwrap().summary());
        let pdr_shift = (p1.final_x_m - p0.final_x_m).hypot(p1.final_y_m - p0.final_y_m);
        println!("fused shift {fused_shift:.3} m, pdr shift {pdr_shift:.3} m, bias {:.3} vs {true_bias_dps:.3} ± {sd_b:.3}, blocks {} vs {}", d.bias_dps, g.mag_disturbed_blocks, d.mag_disturbed_blocks);
        // Measured: fused 0.06 m, pdr 1.1 m (with the synthetic bounce at 2.5 m/s², 0.04 and
        // 1.9 m; 0.001 m for fused before the magnetometer's noise went from 6 to 20°).
        assert!(fused_shift < 0.5, "fused moved by {fused_shift:.2} m (pdr by {pdr_shift:.2} m)");
        assert!(pdr_shift > 4.0 * fused_shift.max(0.1), "pdr moved by {pdr_shift:.2} m, fused by {fused_shift:.2} m");
        // And the walk is right: within 3 % of the distance of the true end.
        let (tx, ty) = w.final_position_m();
        let err = (x1 - tx).hypot(y1 - ty);
        assert!(err < 0.03 * w.true_distance_m, "end error {err:.2} m over {:.0} m", w.true_distance_m);
        let _ = Navigator::new(&fused).unwrap();
    }

    /// The smoother hands each correction of the heading back to the steps before it. On a walk
    /// whose bias (1°/s) is learnt only while walking (no stand-still at the start, the field
    /// disturbed over the first leg), the filter's path keeps the early legs at the heading it
    /// had then; the smoothed walk is closer to the truth (RMS over the points, measured 0.35
    /// against 0.43 m; a backward pass that does nothing gives the path's, one with a sign
    /// error far more), its covariance relative to the first step covers it, and the live state
    /// and drawn path are untouched. A ring too small for the walk keeps the drawn path before it; no ring, no
    /// smoothed walk.
    #[test]
    fn the_smoothed_walk_is_closer_to_the_truth() {
        let s = SyntheticSettings { still_before_s: 2.0, gyro_bias_rps: [0.0, 0.0, 1.0f64.to_radians()], ..walk().0 };
        let mut w = generate(&s);
        // The field is disturbed over the first leg: the heading and the bias are learnt later.
        w.recording = disturbed(&w.recording, 0.0, 30.0);
        let rms = |t: &Trajectory| {
            let e: Vec<f64> = t
                .points()
                .map(|p| {
                    let i = w.truth.partition_point(|q| q.t_s < p.t_s).min(w.truth.len() - 1);
                    (p.x_m - w.truth[i].x_m).hypot(p.y_m - w.truth[i].y_m)
                })
                .collect();
            (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
        };
        let r = Replay::run(&w.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let f = r.navigator.fused().unwrap();
        let before = (f.state(), f.trajectory().points().copied().collect::<Vec<_>>());
        let sm = f.smoothed().unwrap();
        assert_eq!((f.state(), f.trajectory().points().copied().collect::<Vec<_>>()), before);
        assert_eq!(sm.trajectory.len(), f.trajectory().len());
        assert_eq!(sm.covariances.len(), sm.trajectory.len());
        let (a, b) = (rms(f.trajectory()), rms(&sm.trajectory));
        println!("RMS to the truth: path {a:.2} m, smoothed {b:.2} m");
        assert!(b < 0.9 * a, "smoothed {b:.2} against the path's {a:.2} m");
        // The smoothed covariance is no larger than the filter's at the end of the walk.
        let (pc, sc) = (f.position_covariance(), *sm.covariances.last().unwrap());
        assert!(sc.ee_m2 + sc.nn_m2 <= (pc.ee_m2 + pc.nn_m2) * (1.0 + 1e-6), "{sc:?} vs {pc:?}");

        // The covariance relative to the first step's position.
        let t0 = sm.trajectory.points().nth(1).unwrap().t_s;
        let nees: Vec<f64> = sm
            .trajectory
            .points()
            .skip(2)
            .filter_map(|p| {
                let c = sm.relative_covariance(t0, p.t_s)?;
                let i = w.truth.partition_point(|q| q.t_s < p.t_s).min(w.truth.len() - 1);
                let j = w.truth.partition_point(|q| q.t_s < t0).min(w.truth.len() - 1);
                let p0 = sm.trajectory.points().nth(1).unwrap();
                let (dx, dy) = ((p.x_m - p0.x_m) - (w.truth[i].x_m - w.truth[j].x_m), (p.y_m - p0.y_m) - (w.truth[i].y_m - w.truth[j].y_m));
                let m = nalgebra::Matrix2::new(c.ee_m2, c.en_m2, c.en_m2, c.nn_m2).try_inverse()?;
                Some((nalgebra::Vector2::new(dx, dy).transpose() * m * nalgebra::Vector2::new(dx, dy))[(0, 0)])
            })
            .collect();
        let mean = nees.iter().sum::<f64>() / nees.len() as f64;
        println!("relative NEES: {} points, mean {mean:.2}, max {:.2}", nees.len(), nees.iter().cloned().fold(0.0, f64::max));
        // Every point after the first step has one; the synthetic steps are exact where the
        // filter allows 8 % and 4° per step, so the walk is well inside it (measured mean 0.05,
        // max 0.61; a cross-covariance with the wrong sign or gain gives NEES in the hundreds).
        assert!(nees.len() + 3 >= sm.trajectory.len() && mean < 1.0 && mean > 0.0, "{} points, mean {mean}", nees.len());
        // The trail drawn every half second: at the end it is the smoothed walk, with the ring
        // large enough for the walk and with one too small for it (the steps that fell out keep
        // what the trail last showed for them).
        for epochs in [FusedSettings::default().smoother_epochs, 40] {
            let settings = FusedSettings { smoother_epochs: epochs, ..FusedSettings::default() };
            let mut next_s = f64::NEG_INFINITY;
            let mut longest_recent = 0;
            let mut r = Replay::run_navigator_mut(&w.recording, Navigator::new(&NavSettings::Fused(settings)).unwrap(), |nav, s| {
                if s.t_s() >= next_s {
                    next_s = s.t_s() + 0.5;
                    let t = nav.trail();
                    longest_recent = longest_recent.max(t.len() - t.fixed_len());
                }
            });
            let f = r.navigator.fused_mut().unwrap();
            let sm = f.smoothed().unwrap();
            let steps = f.steps as usize;
            let path = f.trajectory().clone();
            let trail: Vec<TrajectoryPoint> = f.trail().points().collect();
            assert_eq!(trail.len(), path.len(), "one point per step and the start");
            assert!(trail.iter().zip(sm.trajectory.points()).all(|(a, b)| a == b), "the trail at the end is the smoothed walk");
            if epochs == 40 {
                assert!(sm.steps < steps && longest_recent <= 40, "{} steps smoothed of {steps}, {longest_recent} recent", sm.steps);
                assert!(f.trail().fixed_len() > steps / 2);
            } else {
                assert_eq!(f.trail().fixed_len(), 1, "only the start is fixed while the ring holds the walk");
            }
            let mut t = Trajectory::with_capacity(trail.len());
            trail.iter().for_each(|p| t.push(*p));
            let (a, b) = (rms(&path), rms(&t));
            println!("ring of {epochs} epochs: RMS to the truth, path {a:.2} m, trail {b:.2} m");
            // A ring of 40 epochs (about 15 s here) freezes the first leg's steps before the
            // heading is learnt, and the trail has no position correction to undo them: measured
            // 0.50 m against the path's 0.43 (docs/live.md). The default ring holds the walk.
            assert!(epochs == 40 || b < 0.9 * a, "trail {b:.2} against the path's {a:.2} m");
            assert!(t.points().all(|p| p.x_m.is_finite() && p.y_m.is_finite()));
        }

        let off = FusedSettings { smoother_epochs: 0, ..FusedSettings::default() };
        let r = Replay::run(&w.recording, &NavSettings::Fused(off)).unwrap();
        assert!(r.navigator.fused().unwrap().smoothed().is_none());
        assert!(FusedSettings { smoother_epochs: MAX_SMOOTHER_EPOCHS + 1, ..FusedSettings::default() }.validate().is_err());
    }

    /// The field's error as a state decorrelating over 3 m of walking (10°, with 5° blocks, one
    /// per second; not the default, whose error is constant over the walk): a
    /// minute of quasi-static blocks while standing at one spot
    /// share that spot's field, so they leave the heading about as uncertain as one block there
    /// (at least the field error's σ, 10°; measured 10.1°), where blocks fused as independent
    /// (`field_error.sd_deg` 0, the same 5° noise) claim a heading known to a degree or two
    /// (measured 1.6°). Walking then decorrelates the field: at the end of the walk the heading
    /// σ is a few degrees (measured 2.8°, 138 blocks fused).
    #[test]
    fn blocks_at_one_spot_count_as_one() {
        let s = SyntheticSettings { still_before_s: 60.0, ..walk().0 };
        let w = generate(&s);
        let run = |sd: f64| {
            let fs = FusedSettings {
                field_error: FieldErrorSettings { sd_deg: sd, length_m: 3.0 },
                magnetometer: MagnetometerSettings { noise_deg: 5.0, min_interval_s: 1.0, ..Default::default() },
                ..FusedSettings::default()
            };
            let mut nav = FusedNav::new(fs).unwrap();
            let mut at_spot = f64::NAN;
            for smp in &w.recording.samples {
                if smp.t_s() >= s.still_before_s - 1.0 && at_spot.is_nan() {
                    at_spot = nav.fused_diagnostics().heading_sd_deg;
                }
                let _ = nav.push(smp);
            }
            (at_spot, nav.fused_diagnostics())
        };
        let ((with, end), (without, _)) = (run(10.0), run(0.0));
        println!("heading σ after the stand-still {with:.1}° against {without:.1}°; at the end {:.1}°, {} blocks fused", end.heading_sd_deg, end.mag_updates);
        assert!(end.mag_updates > 50, "{end:?}");
        assert!(with > 9.0 && without < 2.0, "{with:.1}° against {without:.1}°");
        assert!(end.heading_sd_deg < 0.5 * with, "{:.1}° at the end", end.heading_sd_deg);
    }

    /// A reference point (stochastic cloning) changes no estimate but the walk's place (its later
    /// turns pivot on it); right after it the relative covariance is zero. Marked where the walk is still at its start (no step yet, no
    /// uncertainty), the relative covariance at the end is the absolute one. Marked 30 s into
    /// the walk instead, it is larger than the absolute one at the end of this loop, which
    /// closes near the start: the scale's error grows with the distance from the reference, not
    /// from the start (measured 3.73 against 1.19 m).
    #[test]
    fn a_reference_point_gives_the_covariance_since_it() {
        let (s, w) = walk();
        for (t_mark, same) in [(s.still_before_s - 1.0, true), (s.still_before_s + 30.0, false)] {
            let mut a = FusedNav::new(FusedSettings::default()).unwrap();
            let mut b = a.clone();
            let mut at_mark = None;
            for smp in &w.recording.samples {
                let _ = a.push(smp);
                let _ = b.push(smp);
                if at_mark.is_none() && smp.t_s() >= t_mark {
                    assert!(b.relative_position_covariance().is_none());
                    b.mark_reference();
                    at_mark = b.relative_position_covariance();
                }
            }
            let z = at_mark.unwrap();
            assert!(z.ee_m2.abs() < 1e-9 && z.nn_m2.abs() < 1e-9 && z.en_m2.abs() < 1e-9, "{z:?}");
            assert_eq!((a.filter.x[HEADING], a.filter.x[SCALE], a.filter.x[GYRO_BIAS]), (b.filter.x[HEADING], b.filter.x[SCALE], b.filter.x[GYRO_BIAS]));
            // The same walk, moved as a whole: every point by the current position's offset.
            let (dx, dy) = (b.filter.x[POS_E] - a.filter.x[POS_E], b.filter.x[POS_N] - a.filter.x[POS_N]);
            assert_eq!(a.trajectory().len(), b.trajectory().len());
            for (p, q) in a.trajectory().points().zip(b.trajectory().points()) {
                assert!(p.t_s == q.t_s && (q.x_m - p.x_m - dx).abs() < 1e-9 && (q.y_m - p.y_m - dy).abs() < 1e-9, "{p:?} {q:?} ({dx}, {dy})");
            }
            let (abs, rel) = (b.position_covariance(), b.relative_position_covariance().unwrap());
            let (sa, sr) = ((abs.ee_m2 + abs.nn_m2).sqrt(), (rel.ee_m2 + rel.nn_m2).sqrt());
            println!("mark at {t_mark:.0} s, end: absolute σ {sa:.3} m, relative {sr:.3} m");
            assert!(rel.ee_m2 > 0.0 && rel.nn_m2 > 0.0);
            if same {
                assert!((sr - sa).abs() < 1e-6 * sa.max(1.0), "{sr} against {sa}");
            } else {
                assert!(sr > 2.0 * sa, "{sr} against {sa}");
            }
            assert!(b.relative_covariance_at(t_mark - 1.0).is_none() && b.relative_covariance_at(t_mark + 20.0).is_some());
        }
    }

    /// Drift elimination learns the building's direction as a state: it holds the heading's drift
    /// (the straight stretches pull it) but, knowing nothing absolute, leaves the absolute
    /// heading's uncertainty to the magnetometer: well above the relative one.
    #[test]
    fn drift_elimination_holds_the_drift_not_the_absolute_heading() {
        let (_, w) = walk();
        let r = Replay::run(&w.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let f = r.navigator.fused().unwrap();
        let (d, p) = (f.fused_diagnostics(), &f.filter.p);
        let rel = (p[(HEADING, HEADING)] + p[(AXIS, AXIS)] - 2.0 * p[(HEADING, AXIS)]).max(0.0).sqrt().to_degrees();
        let end = r.summary();
        println!("heading σ {:.2}° (relative to θ {rel:.2}°), hde {}, end ({:.2}, {:.2})", d.heading_sd_deg, d.hde_updates, end.final_x_m, end.final_y_m);
        assert!(f.filter.axis_known && d.hde_updates >= 20, "{d:?}");
        // The stretches pin the heading relative to θ to within a few degrees …
        assert!(rel < 3.0, "δ − θ σ {rel:.2}°");
        // … while the absolute heading keeps the magnetometer's uncertainty (20° per block,
        // one block per 2 s over about two minutes: ~2-3°).
        assert!(d.heading_sd_deg > 1.5 && d.heading_sd_deg > 1.5 * rel, "{:.2}° against {rel:.2}°", d.heading_sd_deg);
        // The walk reaches the synthetic route's end.
        let (tx, ty) = w.final_position_m();
        assert!((end.final_x_m - tx).hypot(end.final_y_m - ty) < 0.03 * w.true_distance_m);
    }

    /// A route whose whole field is bent by the same angle (what the IPIN routes show: 5-15° per
    /// route) walks off by that angle whatever the filter averages; the building's axis, one
    /// number, takes it out. An axis that disagrees with the walk by far more than the heading's
    /// uncertainty is refused, and the walk is left as the magnetometer made it.
    #[test]
    fn the_buildings_axis_takes_out_the_routes_field_offset() {
        // Corridors at 20° counter-clockwise from east: azimuth 70° (modulo 90°).
        let s = SyntheticSettings { start_heading_deg: 110.0, ..walk().0 };
        let w = generate(&s);
        let mut rec = w.recording.clone();
        let bend = 12f64.to_radians();
        for m in rec.samples.iter_mut() {
            if let Sample::Mag(m) = m {
                m.mag_ut = Rotation3::from_axis_angle(&Vector3::z_axis(), bend) * m.mag_ut;
            }
        }
        let truth = w.truth.last().unwrap().heading_rad;
        let run = |axis: Option<f64>| {
            let settings = FusedSettings { building_axis: BuildingAxisSettings { azimuth_deg: axis, ..Default::default() }, ..FusedSettings::default() };
            let r = Replay::run(&rec, &NavSettings::Fused(settings)).unwrap();
            let f = r.navigator.fused().unwrap();
            let err = wrap_pi(r.navigator.state().heading_deg.to_radians() - truth).to_degrees();
            // RMS distance to the truth along the walk (the loop closes, so its end says little).
            let t = r.navigator.trajectory();
            let d2: Vec<f64> = w.truth.iter().filter_map(|p| t.position_at(p.t_s).map(|(x, y)| (x - p.x_m).powi(2) + (y - p.y_m).powi(2))).collect();
            let rms = (d2.iter().sum::<f64>() / d2.len() as f64).sqrt();
            (err, rms, f.fused_diagnostics())
        };
        let (err0, end0, d0) = run(None);
        let (err1, end1, d1) = run(Some(70.0 - 360.0));
        let (err2, end2, d2) = run(Some(70.0 + 40.0));
        println!("heading error {err0:.2}° / {err1:.2}° / {err2:.2}°, RMS {end0:.2} / {end1:.2} / {end2:.2} m; {d1:?}");
        // The bend is in the heading the walk ends with (the 12° about the device's z axis, at its 30° pitch: ~8°).
        assert!(err0.abs() > 6.0, "{err0:.2}°");
        assert!(!d0.building_axis_fused);
        // With the axis (given as an equivalent azimuth): within the axis's 3° σ and the drift
        // elimination's few degrees.
        assert!(d1.building_axis_fused);
        assert!(err1.abs() < 3.0, "{err1:.2}°");
        assert!(end1 < 0.5 * end0, "{end1:.2} vs {end0:.2} m");
        // 40° off: refused by the 3σ gate (√(10² + 3²)·3 ≈ 31°), nothing changes.
        assert!(!d2.building_axis_fused);
        assert!((err2 - err0).abs() < 1e-9 && (end2 - end0).abs() < 1e-9);
    }

    /// A magnetometer update that turns the building's direction `θ` corrects the heading the
    /// whole walk shares: the walk so far and the current position turn with it, about the start,
    /// by the same angle (its shape is kept).
    #[test]
    fn an_absolute_heading_correction_turns_the_walk_so_far() {
        let (_, w) = walk();
        let mut nav = FusedNav::new(FusedSettings::default()).unwrap();
        for s in &w.recording.samples {
            let _ = nav.push(s);
        }
        assert!(nav.filter.axis_known && nav.filter.heading_known);
        let before: Vec<(f64, f64)> = nav.path.trajectory.points().map(|p| (p.x_m, p.y_m)).collect();
        let (pos, theta) = (nav.filter.position(), nav.filter.x[AXIS]);
        nav.mag.last_s = f64::NEG_INFINITY;
        let updates = nav.diag.mag_updates;
        nav.mag_measurement(&MagMeasurement { offset_rad: wrap_pi(nav.filter.x[HEADING] + 10f64.to_radians()), sd_rad: 5f64.to_radians() });
        assert_eq!(nav.diag.mag_updates, updates + 1);
        let turn = wrap_pi(nav.filter.x[AXIS] - theta);
        assert!(turn > 0.5f64.to_radians(), "θ turned by {:.2}°", turn.to_degrees());
        let after: Vec<(f64, f64)> = nav.path.trajectory.points().map(|p| (p.x_m, p.y_m)).collect();
        let (c, s) = (turn.cos(), turn.sin());
        let rot = |(x, y): (f64, f64)| (c * x - s * y, s * x + c * y);
        assert_eq!(before.len(), after.len());
        for (b, a) in before.iter().zip(&after) {
            let r = rot(*b);
            assert!((r.0 - a.0).abs() < 1e-9 && (r.1 - a.1).abs() < 1e-9, "{b:?} -> {a:?}, expected {r:?}");
        }
        let r = rot(pos);
        assert!((r.0 - nav.filter.x[POS_E]).abs() < 1e-9 && (r.1 - nav.filter.x[POS_N]).abs() < 1e-9);
    }

    /// A walk that sets off at once, 30° off east: the first field sample puts the frame on
    /// magnetic north, so that the first agreed blocks, seconds into the walk, turn what was
    /// shown by a few degrees, not by the attitude's start yaw (without it: by 149.6°).
    #[test]
    fn the_frame_is_magnetic_from_the_first_field_sample() {
        let s = SyntheticSettings { still_before_s: 1.0, start_heading_deg: 30.0, route: vec![Leg { length_m: 40.0, turn_deg: 0.0 }], ..SyntheticSettings::default() };
        let w = generate(&s);
        let mut nav = FusedNav::new(FusedSettings::default()).unwrap();
        let (mut first, mut at_blocks) = (None, None);
        for smp in &w.recording.samples {
            let turned = nav.frame_turned_rad();
            let _ = nav.push(smp);
            if first.is_none() && nav.provisional {
                first = Some(nav.frame_turned_rad());
                assert!(!nav.fused_diagnostics().heading_fixed, "one field sample does not fix the heading");
            }
            if at_blocks.is_none() && nav.diag.mag_updates > 0 {
                at_blocks = Some((wrap_pi(nav.frame_turned_rad() - turned), nav.steps));
            }
        }
        let (first, (turn, steps)) = (first.unwrap(), at_blocks.unwrap());
        let d = nav.fused_diagnostics();
        assert!(d.heading_fixed && (d.frame_turned_deg - nav.frame_turned_rad().to_degrees()).abs() < 1e-12);
        assert!(first.abs() > 10f64.to_radians(), "the start yaw was {:.1}° off", first.to_degrees());
        assert!(steps > 0, "the blocks agreed before the walk set off");
        assert!(turn.abs() < 3f64.to_radians(), "the first agreed blocks turned the walk by {:.1}°", turn.to_degrees());
    }

    /// Without the bias state the bias stays exactly 0 with no uncertainty, and the walk's end
    /// moves away from the truth (the 0.5°/s bias is then integrated into the heading between
    /// magnetometer updates).
    #[test]
    fn without_the_bias_state_the_bias_is_held_at_zero() {
        let (_, w) = walk();
        let on = Replay::run(&w.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let no_bias = FusedSettings { gyro_bias: GyroBiasSettings { enabled: false, ..Default::default() }, ..FusedSettings::default() };
        let off = Replay::run(&w.recording, &NavSettings::Fused(no_bias)).unwrap();
        let d = off.navigator.fused().unwrap().fused_diagnostics();
        assert_eq!((d.bias_dps, d.bias_sd_dps), (0.0, 0.0), "{d:?}");
        assert!(d.zaru_updates > 0, "the zero-rate updates still run: {d:?}");
        let (tx, ty) = w.final_position_m();
        let err = |r: &Replay| (r.summary().final_x_m - tx).hypot(r.summary().final_y_m - ty);
        println!("end error with the bias state {:.2} m, without {:.2} m", err(&on), err(&off));
        assert!(err(&off) > err(&on), "with {:.2} m, without {:.2} m", err(&on), err(&off));
    }
}
