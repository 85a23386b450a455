//! The map-aided method: a particle filter over the floor plan, fed by a motion model's steps.
//!
//! Each particle is a position (m, the plan's frame), a heading offset (rad, from the motion
//! model's walking heading to the plan's) and a step-length scale. At every step of the motion
//! model (the fused filter by default: its walking heading and its scaled step length, with the
//! learned speed when it has the model), every particle takes the step with its own offset and
//! scale, plus noise; a step that crosses a wall of the plan or ends off walkable ground keeps
//! a small share of its weight (soft walls: plans are imperfect), and the cloud is resampled
//! (systematically) when its effective size halves. The walls thus measure the heading offset
//! and the scale, which the particles carry as they walk.
//!
//! The method needs its start ([`MapNav::start`]): a point on the plan and what is known of the
//! heading (the magnetic one with the declination, a known bearing, or nothing). Before it, it
//! is its motion model, in the motion model's frame.
//!
//! Stages: `config` (settings) → `cloud` (the particles: start, step, weigh, resample) →
//! `ancestry` (the kept steps of the particles' ancestry: the smoothed walk) → [`MapNav`].
//!
//! Per step: O(particles) work, a few wall tests each (the plan's grid); nothing allocated after
//! construction.

mod ancestry;
mod axis;
mod cloud;
mod config;

pub use config::{MapMotion, MapSettings, ParticleSettings, AXIS_RUN_MAX_STEPS, AXIS_RUN_TOLERANCE_DEG, AXIS_SD_DEG, LOCAL_AXES_CELL_M};

use crate::map::FloorPlan;
use crate::model::learned_model::LearnedModel;
use crate::nav::fused::{PositionCovariance, TrailView};
use crate::nav::learned::{LearnedMethod, LearnedNav, LearnedSettings};
use crate::nav::{FusedNav, HandheldPdr, NavDiagnostics, NavEvent, NavState, Navigate, Rejection, StepEvent};
use crate::position::{Trajectory, TrajectoryPoint};
use crate::sample::Sample;
use crate::settings::SettingsError;
use ancestry::Ancestry;
use axis::{AxisRuns, PlanAxes};
use cloud::{Cloud, StepLengths};
use serde::Serialize;
use std::sync::Arc;

/// What is known of the walker's heading at the start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StartHeading {
    /// The motion model's heading is magnetic: the plan's (true north) heading is it minus the
    /// declination, give or take [`ParticleSettings::start_heading_sd_deg`].
    Magnetic {
        /// Magnetic declination at the site, rad, east of true north positive.
        declination_rad: f64,
    },
    /// The walker is heading along `heading_rad` (counter-clockwise from the plan's east): taken
    /// as the walking heading of the first step on the plan.
    Known {
        /// Heading, rad.
        heading_rad: f64,
        /// Its uncertainty (1σ), rad.
        sd_rad: f64,
    },
    /// Nothing is known: offsets uniform on the circle.
    Unknown,
}

/// Where and how the walk starts on the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapStart {
    /// East, m, in the plan's frame.
    pub x_m: f64,
    /// North, m, in the plan's frame.
    pub y_m: f64,
    /// The heading prior.
    pub heading: StartHeading,
}

/// Why a start was refused (the method is unchanged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StartError {
    /// A coordinate or the heading is not finite.
    #[error("the start is not finite: {0}")]
    NotFinite(String),
    /// The point is farther than [`MapNav::START_SNAP_M`] from walkable ground.
    #[error("the start ({0:.1}, {1:.1}) m is more than {snap} m from walkable ground", snap = MapNav::START_SNAP_M)]
    OffPlan(f64, f64),
    /// A replay on a plan has no start point: the log has no landmark on the plan (none, or in
    /// a frame the plan cannot place) and none was given.
    #[error("no start point on the plan: the log has no landmark the plan can place, and none was given")]
    NoStartPoint,
    /// The navigator is not the map-aided method.
    #[error("the navigator is not map-aided (it has no plan)")]
    NotMapAided,
}

/// Counters of what the plan did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct MapDiagnostics {
    /// Whether the walk has been started on the plan.
    pub started: bool,
    /// Steps taken on the plan.
    pub steps: u64,
    /// Particle steps that crossed a wall.
    pub crossed: u64,
    /// Particle steps that ended off walkable ground.
    pub off_plan: u64,
    /// Resamplings.
    pub resamples: u64,
    /// Steps at which every particle was refused (the cloud went on with its soft weights).
    pub all_refused_steps: u64,
    /// Weight resets (their sum was zero or not finite).
    pub weight_resets: u64,
    /// Steps whose estimate (`ParticleSettings::mode_cell_m`) lay off walkable ground.
    pub estimate_off_plan_steps: u64,
    /// Effective number of particles after the last step.
    pub effective_particles: f64,
    /// How far the start was moved onto walkable ground, m (0 when it was on it).
    pub start_snapped_m: f64,
    /// The cloud's mean heading offset, degrees.
    pub offset_deg: f64,
    /// The cloud's mean step scale.
    pub scale: f64,
    /// [`MapMotion::HandheldSpeed`]: the weight of the particles on the learned speed after the
    /// last step, 0 to 1 (how the walls chose between it and the pipeline's step; 0 otherwise).
    pub speed_weight: f64,
    /// Straight runs at which the plan's axes weighed the particles
    /// ([`ParticleSettings::axis_run_steps`]).
    pub axis_runs: u64,
}

#[derive(Debug, Clone)]
enum Motion {
    Fused(Box<FusedNav>),
    Handheld(Box<HandheldPdr>),
    /// The handheld steps with the model's speed: the learned method runs the pipeline.
    Speed(Box<LearnedNav>),
}

impl Motion {
    fn nav(&self) -> &dyn Navigate {
        match self {
            Motion::Fused(f) => f.as_ref(),
            Motion::Handheld(h) => h.as_ref(),
            Motion::Speed(l) => l.handheld(),
        }
    }
    fn turned_rad(&self) -> f64 {
        match self {
            Motion::Fused(f) => f.frame_turned_rad(),
            Motion::Handheld(_) | Motion::Speed(_) => 0.0,
        }
    }
}

/// The map-aided method, streaming.
#[derive(Debug, Clone)]
pub struct MapNav {
    settings: MapSettings,
    motion: Motion,
    plan: Arc<FloorPlan>,
    cloud: Cloud,
    ancestry: Ancestry,
    trajectory: Trajectory,
    smoothed: Trajectory,
    /// Whether `smoothed` is the current cloud's (the cloud changes only at a step or a start).
    smoothed_fresh: bool,
    last_turned: f64,
    /// A known start heading (rad, its 1σ rad) still to be set against the first step's.
    pending_known: Option<(f64, f64)>,
    last: Option<StepEvent>,
    cov: (f64, f64, f64),
    /// Time of the last sample the motion model accepted, s (NaN before any).
    t_s: f64,
    /// [`MapMotion::HandheldSpeed`]: the step timing.
    cadence: StepCadence,
    diag: MapDiagnostics,
    /// The plan's axes for the straight runs: the floor's, or each part's
    /// ([`ParticleSettings::axis_radius_m`]).
    axes: PlanAxes,
    /// The motion model's last step headings, for the straight runs.
    run: AxisRuns,
}

impl MapNav {
    /// Farthest a start may be from walkable ground, m (it is moved onto it).
    pub const START_SNAP_M: f64 = 5.0;

    /// The method on `plan`, with `model` for the fused motion model's learned speed.
    pub fn new(settings: MapSettings, model: Option<Arc<LearnedModel>>, plan: Arc<FloorPlan>) -> Result<Self, SettingsError> {
        settings.validate()?;
        let mut motion_settings = settings.motion;
        if let (MapMotion::Fused(f), true) = (&mut motion_settings, settings.plan_axis) {
            if f.building_axis.azimuth_deg.is_none() {
                // The plan's azimuth is from true north; the motion model's frame is magnetic.
                f.building_axis.azimuth_deg = plan.dominant_azimuth_deg().map(|a| a - settings.declination_deg);
            }
        }
        let motion = match (motion_settings, model) {
            (MapMotion::Fused(s), Some(m)) => Motion::Fused(Box::new(FusedNav::with_model(s, m)?)),
            (MapMotion::Fused(s), None) => Motion::Fused(Box::new(FusedNav::new(s)?)),
            (MapMotion::Handheld(s), _) => Motion::Handheld(Box::new(HandheldPdr::new(s)?)),
            (MapMotion::HandheldSpeed(s), Some(m)) => {
                let l = LearnedSettings { handheld: s, window_every: settings.particles.speed_window_every, ..LearnedSettings::new(LearnedMethod::DlVelocity) };
                Motion::Speed(Box::new(LearnedNav::new(l, m)?))
            }
            (MapMotion::HandheldSpeed(_), None) => return Err(SettingsError::new("model", "none", "the handheld steps with the model's speed need a dl-velocity model")),
        };
        let p = settings.particles;
        let cap = motion.nav().trajectory().capacity();
        let axes = PlanAxes::of(&plan, &p);
        Ok(Self {
            settings,
            motion,
            plan,
            cloud: Cloud::new(p.particles, p.seed),
            ancestry: Ancestry::new(p.particles, p.history_steps, cap),
            trajectory: Trajectory::with_capacity(cap),
            smoothed: Trajectory::with_capacity(cap),
            smoothed_fresh: false,
            last_turned: 0.0,
            pending_known: None,
            last: None,
            cov: (0.0, 0.0, 0.0),
            t_s: f64::NAN,
            cadence: StepCadence::default(),
            diag: MapDiagnostics::default(),
            axes,
            run: AxisRuns::new(p.axis_run_steps),
        })
    }

    /// Settings in use.
    pub fn settings(&self) -> &MapSettings {
        &self.settings
    }

    /// The plan.
    pub fn plan(&self) -> &Arc<FloorPlan> {
        &self.plan
    }

    /// Swaps the plan (the walker changed floors: the caller says which); the cloud stays where
    /// it is.
    pub fn set_plan(&mut self, plan: Arc<FloorPlan>) {
        self.axes = PlanAxes::of(&plan, &self.settings.particles);
        self.plan = plan;
    }

    /// The fused motion model, when it is one.
    pub fn fused(&self) -> Option<&FusedNav> {
        match &self.motion {
            Motion::Fused(f) => Some(f),
            Motion::Handheld(_) | Motion::Speed(_) => None,
        }
    }

    /// The handheld pipeline under the motion model.
    pub fn handheld(&self) -> &HandheldPdr {
        match &self.motion {
            Motion::Fused(f) => f.handheld(),
            Motion::Handheld(h) => h,
            Motion::Speed(l) => l.handheld(),
        }
    }

    /// Starts (or restarts) the walk on the plan now, at `start`. A start off walkable ground
    /// within [`Self::START_SNAP_M`] is moved onto it (and flagged); farther, or not finite, it is
    /// refused and nothing changes.
    pub fn start(&mut self, start: MapStart) -> Result<(), StartError> {
        let heading_ok = match start.heading {
            StartHeading::Magnetic { declination_rad } => declination_rad.is_finite(),
            StartHeading::Known { heading_rad, sd_rad } => heading_rad.is_finite() && sd_rad.is_finite() && sd_rad >= 0.0,
            StartHeading::Unknown => true,
        };
        if !(start.x_m.is_finite() && start.y_m.is_finite() && heading_ok) {
            return Err(StartError::NotFinite(format!("{start:?}")));
        }
        let mut p = (start.x_m, start.y_m);
        let mut snapped = 0.0;
        if !self.plan.is_walkable(p.0, p.1) {
            let q = self.plan.nearest_walkable(p.0, p.1, Self::START_SNAP_M).ok_or(StartError::OffPlan(p.0, p.1))?;
            snapped = (q.0 - p.0).hypot(q.1 - p.1);
            p = q;
        }
        let s = self.settings.particles;
        // A known heading is set against the motion model's first step on the plan (its walking
        // heading then): at the start its attitude may not have a heading yet (a walk that starts
        // with the log), and the step's heading is the walking one. Until then, no offset.
        self.pending_known = None;
        let (offset, sd) = match start.heading {
            // ENU angles run counter-clockwise: true = magnetic − D.
            StartHeading::Magnetic { declination_rad } => (-declination_rad, s.start_heading_sd_deg.to_radians()),
            StartHeading::Known { heading_rad, sd_rad } => {
                self.pending_known = Some((heading_rad, sd_rad.max(1e-3)));
                (0.0, 0.0)
            }
            StartHeading::Unknown => (0.0, f64::INFINITY),
        };
        let speed_share = if matches!(self.motion, Motion::Speed(_)) { s.speed_share } else { 0.0 };
        self.cloud.start(&self.plan, p, s.start_sd_m, offset, sd, s.start_scale_sd, speed_share);
        self.ancestry.clear();
        self.run.clear();
        self.trajectory.clear();
        self.smoothed_fresh = false;
        // Now: the last sample's time (a start before any sample is at time 0).
        let t = if self.t_s.is_finite() { self.t_s } else { 0.0 };
        self.ancestry.store(t, &mut self.cloud);
        let ((mx, my), cov) = self.cloud.mean_cov();
        self.cov = cov;
        self.trajectory.push(TrajectoryPoint { t_s: t, x_m: mx, y_m: my });
        self.last_turned = self.motion.turned_rad();
        self.last = None;
        self.diag = MapDiagnostics { started: true, start_snapped_m: snapped, effective_particles: self.cloud.ess(), scale: 1.0, offset_deg: offset.to_degrees(), speed_weight: self.cloud.speed_weight(), ..MapDiagnostics::default() };
        Ok(())
    }

    /// Whether the walk has been started on the plan.
    pub fn started(&self) -> bool {
        self.diag.started
    }

    /// What the plan did.
    pub fn map_diagnostics(&self) -> MapDiagnostics {
        self.diag
    }

    /// The particles: (east m, north m, weight), the weights summing to 1.
    pub fn particles(&self) -> impl ExactSizeIterator<Item = (f64, f64, f64)> + '_ {
        (0..self.cloud.len()).map(|i| (self.cloud.x[i], self.cloud.y[i], self.cloud.w[i]))
    }

    /// The current position covariance (the cloud's, weighted).
    pub fn position_covariance(&self) -> PositionCovariance {
        let (ee_m2, en_m2, nn_m2) = self.cov;
        PositionCovariance { t_s: self.t_s, ee_m2, en_m2, nn_m2 }
    }

    /// The walk as the cloud now tells it: each step along the surviving particles' ancestry
    /// (steps older than [`ParticleSettings::history_steps`] as they were when they left it).
    /// Cost O(particles × kept steps) once per step (a page's calls between steps reuse it);
    /// nothing allocated.
    pub fn trail(&mut self) -> TrailView<'_> {
        if self.diag.started {
            if !self.smoothed_fresh {
                self.ancestry.smoothed(&self.cloud, &mut self.smoothed);
                self.smoothed_fresh = true;
            }
            TrailView::of(&self.smoothed)
        } else {
            TrailView::of(self.motion.nav().trajectory())
        }
    }

    /// The smoothed walk ([`Self::trail`]) as a trajectory, for offline use.
    pub fn smoothed(&mut self) -> Trajectory {
        let _ = self.trail();
        self.smoothed.clone()
    }

    /// The motion model's step `ev` on the plan, each particle taking one of `lengths`.
    fn on_step(&mut self, ev: StepEvent, lengths: StepLengths) -> StepEvent {
        let turned = self.motion.turned_rad();
        if self.settings.particles.absorb_frame_turns {
            let d = crate::heading::wrap_pi(turned - self.last_turned);
            if d != 0.0 {
                self.cloud.turn_offsets(-d);
            }
        }
        self.last_turned = turned;
        if let Some((heading_rad, sd_rad)) = self.pending_known.take() {
            self.cloud.set_offsets(crate::heading::wrap_pi(heading_rad - ev.heading_rad), sd_rad);
        }
        // A straight run: the plan's axes weigh the particles' headings.
        if let Some(mean) = self.run.push(ev.heading_rad + lengths.turn_rad) {
            // Each part's own axes are read where the walker was last shown.
            let at = self.last.map_or_else(|| self.cloud.mean_cov().0, |l| (l.x_m, l.y_m));
            if let Some(axis) = self.axes.at(at) {
                axis::weigh(&mut self.cloud, mean, axis, self.settings.particles.axis_floor);
                self.diag.axis_runs += 1;
            }
        }
        let out = self.cloud.step(&self.plan, lengths, ev.heading_rad, &self.settings.particles);
        self.smoothed_fresh = false;
        self.ancestry.store(ev.t_s, &mut self.cloud);
        let d = &mut self.diag;
        d.steps += 1;
        d.crossed += out.crossed as u64;
        d.off_plan += out.off_plan as u64;
        d.resamples += u64::from(out.resampled);
        d.all_refused_steps += u64::from(out.all_refused);
        d.weight_resets += u64::from(out.reset);
        let ((mut mx, mut my), cov) = self.cloud.mean_cov();
        self.cov = cov;
        // The estimate: the heaviest part of the cloud (a split cloud's side, not a point between
        // them); with `mode_cell_m` 0, the weighted mean; off walkable ground, the 1 m block.
        let cell = self.settings.particles.mode_cell_m;
        if cell > 0.0 {
            (mx, my) = self.cloud.mode_mean((mx, my), cell);
        }
        if !self.plan.is_walkable(mx, my) {
            (mx, my) = self.cloud.mode_mean((mx, my), 1.0);
        }
        if !self.plan.is_walkable(mx, my) {
            self.diag.estimate_off_plan_steps += 1;
        }
        let (offset, scale) = self.cloud.mean_offset_scale();
        self.diag.effective_particles = self.cloud.ess();
        self.diag.offset_deg = offset.to_degrees();
        self.diag.scale = scale;
        self.diag.speed_weight = self.cloud.speed_weight();
        self.trajectory.push(TrajectoryPoint { t_s: ev.t_s, x_m: mx, y_m: my });
        let w = self.diag.speed_weight;
        let length_m = (w * lengths.speed_m + (1.0 - w) * lengths.own_m) * scale;
        let heading_rad = crate::heading::wrap_pi(ev.heading_rad + lengths.turn_rad + offset);
        let step = StepEvent { t_s: ev.t_s, index: ev.index, length_m, heading_rad, x_m: mx, y_m: my };
        self.last = Some(step);
        step
    }
}

/// [`MapMotion::HandheldSpeed`]: the walker's step period, to tell a step's own time from a
/// pause or a missed step before it.
#[derive(Debug, Clone, Copy)]
struct StepCadence {
    /// Time of the last step, s.
    last_s: f64,
    /// The typical time between steps (an average of those under [`Self::MAX_PERIOD_S`]), s.
    period_s: f64,
}

impl Default for StepCadence {
    fn default() -> Self {
        Self { last_s: f64::NEG_INFINITY, period_s: 0.55 }
    }
}

impl StepCadence {
    /// Longest time between steps that is walking, s.
    const MAX_PERIOD_S: f64 = 1.2;
    /// Weight of a new interval in the average.
    const ALPHA: f64 = 0.2;
    /// Longest time one step's length is taken over, in step periods: a step after a pause or
    /// a missed step is one step, not the pause walked (chosen on the mall's tuning floor: 1.25-2
    /// within 0.1 m, a fixed 0.5-2 s 3.4-4.4 m; docs/map.md).
    const MAX_STEP_PERIODS: f64 = 1.5;
    /// Oldest window speed a step takes, s behind the step (a window's stride ends about a
    /// second behind the samples).
    const MAX_SPEED_AGE_S: f64 = 3.0;

    /// The handheld step `s`'s two lengths: its own, and the model's last speed `speed` (its
    /// stride's end, s; m/s) over the step's time (its own length for a first step or without a
    /// recent window).
    fn step(&mut self, s: &StepEvent, speed: Option<(f64, f64)>) -> StepLengths {
        let dt = s.t_s - self.last_s;
        self.last_s = s.t_s;
        if dt.is_finite() && dt > 0.0 && dt < Self::MAX_PERIOD_S {
            self.period_s += Self::ALPHA * (dt - self.period_s);
        }
        match speed {
            Some((t_end, v)) if dt.is_finite() && dt > 0.0 && v.is_finite() && s.t_s - t_end <= Self::MAX_SPEED_AGE_S => {
                StepLengths { own_m: s.length_m, speed_m: v * dt.min(Self::MAX_STEP_PERIODS * self.period_s), turn_rad: 0.0 }
            }
            _ => StepLengths::one(s.length_m),
        }
    }
}

impl Navigate for MapNav {
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        // With the learned speed: the pipeline's own step, and its two lengths.
        let (ev, lengths) = match &mut self.motion {
            Motion::Fused(f) => (f.push(sample)?, None),
            Motion::Handheld(h) => (h.push(sample)?, None),
            Motion::Speed(l) => match l.push(sample)? {
                // The pipeline's step is read only when there is one.
                Some(NavEvent::Step(e)) => match l.last_handheld_step() {
                    Some(s) => {
                        let mut lengths = self.cadence.step(&s, l.last_window_speed());
                        // The model's walking direction off the phone's axis, its last window's.
                        lengths.turn_rad = self.settings.particles.lateral_share * l.last_window_lateral_rad().unwrap_or(0.0);
                        (Some(NavEvent::Step(s)), Some(lengths))
                    }
                    None => (Some(NavEvent::Step(e)), None),
                },
                other => (other, None),
            },
        };
        self.t_s = sample.t_s();
        Ok(match ev {
            Some(NavEvent::Step(step)) if self.diag.started => Some(NavEvent::Step(self.on_step(step, lengths.unwrap_or(StepLengths::one(step.length_m))))),
            other => other,
        })
    }

    fn state(&self) -> NavState {
        let mut st = self.motion.nav().state();
        if self.diag.started {
            if let Some(p) = self.trajectory.points().next_back() {
                st.x_m = p.x_m;
                st.y_m = p.y_m;
            }
            st.heading_deg = crate::heading::wrap_pi(st.heading_deg.to_radians() + self.diag.offset_deg.to_radians()).to_degrees();
            if let Some(l) = self.last {
                st.last_step_length_m = l.length_m;
            }
        }
        st
    }

    fn trajectory(&self) -> &Trajectory {
        if self.diag.started {
            &self.trajectory
        } else {
            self.motion.nav().trajectory()
        }
    }

    fn diagnostics(&self) -> NavDiagnostics {
        NavDiagnostics { method: "map", ..self.motion.nav().diagnostics() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::geojson::{read, Coordinates, ReadSettings};
    use crate::nav::{FusedSettings, HandheldSettings};

    fn synthetic_plan(walk: &crate::synthetic::SyntheticWalk, half_width_m: f64) -> Arc<FloorPlan> {
        let path: Vec<(f64, f64)> = walk.truth.iter().step_by(10).map(|p| (p.x_m, p.y_m)).collect();
        let text = crate::map::synthetic::corridor_plan_geojson(&path, half_width_m, 0.5, 6.0);
        Arc::new(read(&text, &ReadSettings { coordinates: Coordinates::Metres, ..Default::default() }).unwrap())
    }

    fn run(nav: &mut MapNav, walk: &crate::synthetic::SyntheticWalk, start: MapStart) {
        let t_start = walk.truth.iter().find(|p| p.x_m.hypot(p.y_m) > 0.0).map_or(0.0, |p| p.t_s) - 0.5;
        let mut started = false;
        for s in &walk.recording.samples {
            if !started && s.t_s() >= t_start {
                nav.start(start).unwrap();
                started = true;
            }
            let _ = nav.push(s);
        }
    }

    #[test]
    fn the_synthetic_walk_stays_in_its_corridors_and_ends_where_it_did() {
        let walk = crate::synthetic::default_walk();
        let plan = synthetic_plan(&walk, 1.5);
        for motion in [MapMotion::Fused(FusedSettings::default()), MapMotion::Handheld(HandheldSettings::default())] {
            let mut nav = MapNav::new(MapSettings { motion, ..MapSettings::default() }, None, plan.clone()).unwrap();
            run(&mut nav, &walk, MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Magnetic { declination_rad: 0.0 } });
            let d = nav.map_diagnostics();
            assert!(d.started && d.steps > 50, "{d:?}");
            let (x, y) = nav.trajectory().points().last().map(|p| (p.x_m, p.y_m)).unwrap();
            let (tx, ty) = walk.final_position_m();
            assert!((x - tx).hypot(y - ty) < 2.0, "{motion:?}: ended at ({x:.1}, {y:.1}), truly ({tx:.1}, {ty:.1})");
            assert!((d.estimate_off_plan_steps as f64) < 0.1 * d.steps as f64, "{d:?}");
            let trail = nav.trail();
            assert_eq!(trail.len() as u64, d.steps + 1);
            assert!(trail.points().all(|p| p.x_m.is_finite() && p.y_m.is_finite()));
        }
    }

    #[test]
    fn a_step_is_the_model_s_speed_over_its_time_and_a_pause_is_not_walked() {
        let step = |t_s: f64| StepEvent { t_s, index: 0, length_m: 0.7, heading_rad: 0.0, x_m: 0.0, y_m: 0.0 };
        let mut c = StepCadence::default();
        // The first step, and steps without a recent window: the pipeline's own length.
        assert_eq!(c.step(&step(10.0), Some((9.5, 1.2))).speed_m, 0.7);
        assert_eq!(c.step(&step(10.5), None).speed_m, 0.7);
        assert_eq!(c.step(&step(11.0), Some((7.0, 1.2))).speed_m, 0.7);
        assert_eq!(c.step(&step(11.5), Some((11.0, f64::NAN))).speed_m, 0.7);
        for k in 0..20 {
            let t = 12.0 + 0.5 * f64::from(k);
            let l = c.step(&step(t), Some((t - 1.0, 1.2))).speed_m;
            assert!((l - 0.6).abs() < 1e-9, "{l}");
        }
        assert!((c.period_s - 0.5).abs() < 0.01, "{}", c.period_s);
        // After a 5 s pause: one step of at most 1.5 periods, not 6 m.
        let l = c.step(&step(26.0), Some((25.5, 1.2))).speed_m;
        assert!((l - 1.2 * 1.5 * c.period_s).abs() < 1e-9 && l < 1.0, "{l}");
        // A step back in time (a clock that jumped): its own length.
        assert_eq!(c.step(&step(20.0), Some((25.5, 1.2))).speed_m, 0.7);
    }

    #[test]
    fn the_gyroscope_steps_with_the_model_s_speed_walk_the_synthetic_walk_and_need_the_model() {
        let walk = crate::synthetic::default_walk();
        let plan = synthetic_plan(&walk, 1.5);
        assert_eq!(MapNav::new(MapSettings::gyro_speed(), None, plan.clone()).unwrap_err().name, "model");
        let model = Arc::new(LearnedModel::load(include_bytes!("../../../models/dl-velocity.safetensors"), include_str!("../../../models/dl-velocity.json")).unwrap());
        let mut nav = MapNav::new(MapSettings::gyro_speed(), Some(model), plan).unwrap();
        nav.start(MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Magnetic { declination_rad: 0.0 } }).unwrap();
        // The steps' own lengths (the pipeline's pendulum) against those the particles took.
        let (mut own, mut taken) = (Vec::new(), Vec::new());
        for s in &walk.recording.samples {
            if let Ok(Some(NavEvent::Step(st))) = nav.push(s) {
                let Motion::Speed(l) = &nav.motion else { panic!("not the speed motion") };
                own.push(l.last_handheld_step().unwrap().length_m);
                taken.push(st.length_m / nav.map_diagnostics().scale);
            }
        }
        let from_speed = own.iter().zip(&taken).filter(|(a, b)| (*a - *b).abs() > 1e-6).count();
        assert!(from_speed > own.len() / 2, "{from_speed} of {} steps from the model's speed", own.len());
        let d = nav.map_diagnostics();
        assert!(d.steps > 50, "{d:?}");
        let (x, y) = nav.trajectory().points().last().map(|p| (p.x_m, p.y_m)).unwrap();
        let (tx, ty) = walk.final_position_m();
        assert!((x - tx).hypot(y - ty) < 2.0, "ended at ({x:.1}, {y:.1}), truly ({tx:.1}, {ty:.1}); {d:?}");
    }

    #[test]
    fn a_known_heading_given_before_the_first_sample_is_set_against_the_first_step() {
        // A page that starts on the plan as it loads: the motion model has no attitude yet, so
        // the heading must be taken against its first step, not against its state then.
        let walk = crate::synthetic::default_walk();
        let plan = synthetic_plan(&walk, 3.0);
        let first = walk.truth.iter().find(|p| p.x_m.hypot(p.y_m) > 1.0).unwrap();
        let heading_rad = first.y_m.atan2(first.x_m);
        let mut nav = MapNav::new(MapSettings::default(), None, plan).unwrap();
        nav.start(MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Known { heading_rad, sd_rad: 5f64.to_radians() } }).unwrap();
        for s in &walk.recording.samples {
            let _ = nav.push(s);
        }
        let d = nav.map_diagnostics();
        assert!(d.steps > 50, "{d:?}");
        let (x, y) = nav.trajectory().points().last().map(|p| (p.x_m, p.y_m)).unwrap();
        let (tx, ty) = walk.final_position_m();
        assert!((x - tx).hypot(y - ty) < 2.0, "ended at ({x:.1}, {y:.1}), truly ({tx:.1}, {ty:.1}); {d:?}");
    }

    #[test]
    fn steps_older_than_the_ring_are_frozen_and_the_trail_keeps_every_step() {
        let walk = crate::synthetic::default_walk();
        let plan = synthetic_plan(&walk, 1.5);
        let p = ParticleSettings { history_steps: 4, ..ParticleSettings::default() };
        let mut nav = MapNav::new(MapSettings { particles: p, ..MapSettings::default() }, None, plan).unwrap();
        run(&mut nav, &walk, MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Magnetic { declination_rad: 0.0 } });
        let steps = nav.map_diagnostics().steps;
        let last = *nav.trajectory().points().last().unwrap();
        let trail = nav.trail();
        assert_eq!(trail.len() as u64, steps + 1);
        let pts: Vec<_> = trail.points().collect();
        assert!(pts.windows(2).all(|w| w[0].t_s <= w[1].t_s && (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m) < 2.0));
        // The newest step is the estimate (in a 1.5 m corridor the heaviest 6 × 6 m block is the
        // whole cloud: its weighted mean).
        let end = pts[pts.len() - 1];
        assert!((end.x_m - last.x_m).abs() < 1e-3 && (end.y_m - last.y_m).abs() < 1e-3, "{end:?} {last:?}");
    }

    #[test]
    fn a_cloud_the_plan_refuses_everywhere_goes_on_finite_and_counts_it() {
        let walk = crate::synthetic::default_walk();
        // A corridor 0.5 m wide: nearly every particle step crosses a wall.
        let plan = synthetic_plan(&walk, 0.25);
        let mut nav = MapNav::new(MapSettings::default(), None, plan).unwrap();
        run(&mut nav, &walk, MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Unknown });
        let d = nav.map_diagnostics();
        assert!(d.all_refused_steps > 0, "{d:?}");
        assert!(nav.particles().all(|(x, y, w)| x.is_finite() && y.is_finite() && w.is_finite()));
        let st = nav.state();
        assert!(st.x_m.is_finite() && st.y_m.is_finite());
    }

    #[test]
    fn bad_starts_are_refused_and_change_nothing() {
        let walk = crate::synthetic::default_walk();
        let plan = synthetic_plan(&walk, 1.5);
        let mut nav = MapNav::new(MapSettings::default(), None, plan).unwrap();
        for bad in [
            MapStart { x_m: f64::NAN, y_m: 0.0, heading: StartHeading::Unknown },
            MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Magnetic { declination_rad: f64::INFINITY } },
            MapStart { x_m: 0.0, y_m: 0.0, heading: StartHeading::Known { heading_rad: 0.0, sd_rad: -1.0 } },
            MapStart { x_m: 500.0, y_m: 500.0, heading: StartHeading::Unknown },
        ] {
            assert!(nav.start(bad).is_err(), "{bad:?}");
            assert!(!nav.started());
        }
        // 1 m off the corridor's side: moved onto it, and flagged.
        nav.start(MapStart { x_m: 2.5, y_m: 5.0, heading: StartHeading::Unknown }).unwrap();
        assert!(nav.map_diagnostics().start_snapped_m > 0.5);
        let bad = MapSettings { particles: ParticleSettings { particles: 0, ..Default::default() }, ..Default::default() };
        assert_eq!(MapNav::new(bad, None, nav.plan().clone()).unwrap_err().name, "particles.particles");
    }

    #[test]
    fn a_replay_starts_on_the_plan_at_the_first_landmark_or_says_why_not() {
        use crate::nav::{NavSettings, Navigator, PlanReplayStart, Replay};
        let walk = crate::synthetic::default_walk();
        let plan = Arc::new(FloorPlan::from_geojson(&crate::synthetic::default_walk_plan_geojson(), &ReadSettings::default()).unwrap());
        let settings = NavSettings::Map(MapSettings::default());
        let start = PlanReplayStart::FirstLandmark(StartHeading::Magnetic { declination_rad: 0.0 });
        let r = Replay::run_on_plan(&walk.recording, Navigator::with_map(&settings, None, plan.clone()).unwrap(), start).unwrap();
        let lms = walk.recording.landmarks();
        let res = crate::eval::landmarks::evaluate_on_plan(r.navigator.trajectory(), &lms, &plan).unwrap();
        assert!(res.errors.iter().all(|e| e.error_m < 3.0), "{:?}", res.errors.iter().map(|e| e.error_m).collect::<Vec<_>>());
        assert!(r.navigator.map().unwrap().map_diagnostics().steps > 50);
        // No landmark: no start point; not map-aided: refused; a start off the plan: refused.
        let mut no_lm = walk.recording.clone();
        no_lm.samples.retain(|s| !matches!(s, Sample::Landmark(_)));
        assert_eq!(Replay::run_on_plan(&no_lm, Navigator::with_map(&settings, None, plan.clone()).unwrap(), start).unwrap_err(), StartError::NoStartPoint);
        assert_eq!(Replay::run_on_plan(&walk.recording, Navigator::new(&NavSettings::Fused(FusedSettings::default())).unwrap(), start).unwrap_err(), StartError::NotMapAided);
        let far = PlanReplayStart::At(MapStart { x_m: -500.0, y_m: 0.0, heading: StartHeading::Unknown });
        assert!(matches!(Replay::run_on_plan(&walk.recording, Navigator::with_map(&settings, None, plan).unwrap(), far), Err(StartError::OffPlan(..))));
    }
}
