//! The navigation layer: one streaming contract, [`Navigate`], that every method implements,
//! one settings enum, [`NavSettings`], that chooses and configures a method, and
//! [`Navigator`], the method it builds.
//!
//! The contract:
//! * **push a sample** ([`Navigate::push`]): `Ok(Some(event))` when it completed a step (or
//!   another [`NavEvent`]), `Ok(None)` when it was used or ignored, `Err(`[`Rejection`]`)` when
//!   it was refused; a refused sample is counted and leaves the state exactly as it was. Which
//!   samples are valid is decided in one place, [`crate::hygiene`];
//! * **read the state** ([`Navigate::state`]): position, steps, distance, heading, rejections;
//! * **read the trajectory** ([`Navigate::trajectory`]): fixed capacity, one point per step (when
//!   full, the older part is decimated by distance); pauses in the samples are marked
//!   ([`Navigator::gaps`]);
//! * **diagnostics** ([`Navigate::diagnostics`]): updates applied and rejections by reason.
//!
//! Per-sample work is constant time and allocation-free in every method. Settings are checked
//! once, when the method is built ([`NavSettings::validate`]); the command line, the WebAssembly
//! options and the Rust API all build methods this way.
//!
//! Methods: [`handheld`] (step detection, step length, heading, Rho-Theta), [`foot_tracker`]
//! (zero-velocity-aided integration of a shoe-mounted IMU) and [`learned`] (a trained model
//! run per window: `dl-heading`, `dl-velocity`; built with [`Navigator::with_model`]) and
//! [`fused`] (the handheld steps and every map-free heading aid in one Kalman filter, with a
//! position covariance).
//!
//! ```
//! use inertial_nav::nav::{NavSettings, Navigate, Navigator};
//! use inertial_nav::synthetic;
//! let walk = synthetic::default_walk();
//! let mut nav = Navigator::new(&NavSettings::default()).unwrap();
//! for s in &walk.recording.samples {
//!     let _ = nav.push(s);
//! }
//! assert!(nav.state().steps > 0);
//! ```

pub mod foot_tracker;
pub mod foot_log;
pub mod floors;
pub mod fused;
pub mod handheld;
pub mod learned;
pub mod map_aided;
mod replay;

pub use foot_tracker::{FootSettings, FootTracker};
pub use fused::{FusedNav, FusedSettings, SmoothedPath, TrailView};
pub use handheld::{HandheldPdr, HandheldSettings, HeadingSource};
pub use learned::{LearnedMethod, LearnedNav, LearnedSettings};
pub use map_aided::{MapDiagnostics, MapMotion, MapNav, MapSettings, MapStart, ParticleSettings, StartError, StartHeading};
pub use replay::{PlanReplayStart, Replay, ReplaySummary};

pub use crate::hygiene::{Rejection, RejectionCounts};

/// The method a page, the JavaScript `Navigator` and `inav replay` run unless told otherwise:
/// `fused-dl`, the fused filter ([`FusedNav`]) with the package's `dl-velocity` model measuring its
/// step-length scale. Chosen by its live p75 on the tuning parts of both buildings, both
/// protocols, all sensors and browser sensors, with cross-validation fold models where the model
/// had seen the walks (`docs/live.md`, "The default"). Without the model it is
/// [`DEFAULT_METHOD_WITHOUT_MODEL`].
pub const DEFAULT_METHOD: &str = "fused-dl";

/// The default method when the model cannot be had (not shipped, not fetched, not readable):
/// `fused`, the same filter without the learned speed (the next best in every cell measured).
pub const DEFAULT_METHOD_WITHOUT_MODEL: &str = "fused";

/// The method run when a floor plan is given (`inav replay --map`, the page with a plan open):
/// `map-gyro`, the map-aided particle filter over the handheld steps on the gyroscope's heading
/// ([`MapSettings::default`]). Chosen on the mall's tuning floor B1 (`docs/map.md`; `docs/live.md`,
/// "The default").
pub const DEFAULT_METHOD_ON_PLAN: &str = "map-gyro";
use crate::model::learned_model::LearnedModel;
use crate::position::{GapLog, Trajectory, TrajectoryGap};
use crate::sample::Sample;
use std::sync::Arc;
use crate::settings::SettingsError;
use serde::Serialize;

/// The streaming contract of every navigation method.
pub trait Navigate {
    /// Feeds one sample (any kind; kinds a method does not use are accepted and ignored).
    /// A rejected sample is counted and changes nothing else.
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection>;
    /// The current state.
    fn state(&self) -> NavState;
    /// The trajectory: the start point and one point per step (fixed capacity).
    fn trajectory(&self) -> &Trajectory;
    /// Counters of what the method did with its input.
    fn diagnostics(&self) -> NavDiagnostics;
}

/// Something a sample completed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NavEvent {
    /// A step: handheld, a detected step; foot-mounted, a new stance phase (its length the
    /// stride since the previous stance, 0 for the first).
    Step(StepEvent),
    /// Foot-mounted: the foot started moving at `t_s` (the stance phase ended).
    StanceEnd {
        /// Time the motion began, s.
        t_s: f64,
    },
    /// A floor change: a storey crossed by the barometer's height, or the storeys of a lift
    /// ride the accelerometer saw ([`Navigator::floors`]).
    FloorChange(crate::floor::FloorChange),
}

impl NavEvent {
    /// The step, when the event is one.
    pub fn step(&self) -> Option<&StepEvent> {
        match self {
            NavEvent::Step(s) => Some(s),
            NavEvent::StanceEnd { .. } | NavEvent::FloorChange(_) => None,
        }
    }
}

/// A step as a method reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepEvent {
    /// Time of the step, s.
    pub t_s: f64,
    /// Step number, from 1.
    pub index: u64,
    /// Step length, m.
    pub length_m: f64,
    /// Step heading, rad, counter-clockwise from east.
    pub heading_rad: f64,
    /// Position after the step, east, m.
    pub x_m: f64,
    /// Position after the step, north, m.
    pub y_m: f64,
}

/// How the device is carried.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionMode {
    /// Phone in the hand, a pocket, a bag: step detection + step length + heading.
    #[default]
    Handheld,
    /// IMU on the shoe: zero-velocity-aided strapdown integration.
    FootMounted,
}

/// Snapshot of a method's state, the same for every method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NavState {
    /// Time of the last accepted sample, s (NaN before any).
    pub t_s: f64,
    /// Steps detected (foot-mounted: stance phases, the first included).
    pub steps: u64,
    /// Distance walked, m.
    pub distance_m: f64,
    /// Position, east, m.
    pub x_m: f64,
    /// Position, north, m.
    pub y_m: f64,
    /// Heading, degrees counter-clockwise from east (handheld: the attitude's; foot-mounted: the
    /// last stride's direction).
    pub heading_deg: f64,
    /// Samples rejected (by reason: [`Navigate::diagnostics`]).
    pub rejected: u64,
    /// Length of the last step, m (0 before the first step).
    pub last_step_length_m: f64,
    /// Motion mode of the method.
    pub motion_mode: MotionMode,
    /// How the phone is carried, as last recognised (handheld methods with the `auto` step
    /// detector, the default; `None` before the first walking window and for other detectors and
    /// the foot-mounted method).
    pub carry_position: Option<crate::steps::CarryPosition>,
    /// The floor (the floor stage's, [`Navigator::floors`]; a method alone says the start
    /// floor, 0).
    pub floor: i32,
    /// Height above the start, m: the barometer's smoothed height, or the floor's level after
    /// a lift ride; `None` before either.
    pub height_m: Option<f64>,
    /// 1σ of the height about its floor's level, m (`None` without a height).
    pub height_sd_m: Option<f64>,
}

/// What a method did with its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct NavDiagnostics {
    /// Method name (`handheld`, `foot`).
    pub method: &'static str,
    /// Integration updates applied (handheld: attitude filter updates; foot: IMU samples integrated).
    pub updates: u64,
    /// Rejected samples by reason.
    pub rejections: RejectionCounts,
}

/// Which method, with its settings: the one thing a user chooses.
// The variants differ in size (the fused settings are the largest); settings are built once per
// session, so boxing buys nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "mode", rename_all = "kebab-case")]
pub enum NavSettings {
    /// Phone carried by hand: [`handheld`].
    Handheld(HandheldSettings),
    /// IMU on the shoe: [`foot_tracker`].
    Foot(FootSettings),
    /// Phone carried by hand, a trained model per window: [`learned`] (needs the model:
    /// [`Navigator::with_model`]).
    Learned(LearnedSettings),
    /// Phone carried by hand, steps and every map-free heading aid in one filter: [`fused`].
    Fused(FusedSettings),
    /// A motion model's steps matched to a floor plan by a particle filter: [`map_aided`] (needs
    /// the plan: [`Navigator::with_map`]).
    Map(MapSettings),
}

impl Default for NavSettings {
    fn default() -> Self {
        NavSettings::Handheld(HandheldSettings::default())
    }
}

impl NavSettings {
    /// These settings for replaying a log of `kind`: the foot tracker's unknown sensor facts
    /// from that log's sensor ([`FootSettings::with_sensor_of`]); the other methods unchanged.
    pub fn for_recording(&self, kind: crate::sample::LogKind) -> NavSettings {
        match self {
            NavSettings::Foot(f) => NavSettings::Foot(f.with_sensor_of(kind)),
            other => *other,
        }
    }

    /// Checks every rule of the method's settings; the first broken one is the error.
    pub fn validate(&self) -> Result<(), SettingsError> {
        match self {
            NavSettings::Handheld(s) => s.validate(),
            NavSettings::Foot(s) => s.validate(),
            NavSettings::Learned(s) => s.validate(),
            NavSettings::Fused(s) => s.validate(),
            NavSettings::Map(s) => s.validate(),
        }
    }

    /// Motion mode of the method.
    pub fn motion_mode(&self) -> MotionMode {
        match self {
            NavSettings::Handheld(_) | NavSettings::Learned(_) | NavSettings::Fused(_) | NavSettings::Map(_) => MotionMode::Handheld,
            NavSettings::Foot(_) => MotionMode::FootMounted,
        }
    }
}

/// Largest trajectory capacity, points (bounds the memory a setting can ask for: 24 MB).
pub const MAX_TRAJECTORY_CAPACITY: usize = 1_000_000;

fn validate_capacity(n: usize) -> Result<(), SettingsError> {
    if (8..=MAX_TRAJECTORY_CAPACITY).contains(&n) {
        Ok(())
    } else {
        Err(SettingsError::new("trajectory_capacity", n, "must be 8 to 1000000 points"))
    }
}

#[derive(Debug, Clone)]
enum Method {
    Handheld(Box<HandheldPdr>),
    Foot(Box<FootTracker>),
    Learned(Box<LearnedNav>),
    Fused(Box<FusedNav>),
    Map(Box<MapNav>),
}

/// A navigation method built from [`NavSettings`]: the one type clients drive (the CLI, the
/// WebAssembly `Navigator`, evaluation).
#[derive(Debug, Clone)]
pub struct Navigator {
    settings: NavSettings,
    method: Method,
    gaps: GapLog,
    floors: floors::Floors,
    /// Each floor's plan, for the map-aided method to walk on after a floor change.
    floor_plans: Vec<(i32, Arc<crate::map::FloorPlan>)>,
}

impl Navigator {
    /// Builds the method; settings outside their rules are refused with the rule they break. A
    /// learned method needs its model: [`Self::with_model`].
    pub fn new(settings: &NavSettings) -> Result<Self, SettingsError> {
        let method = match settings {
            NavSettings::Handheld(s) => Method::Handheld(Box::new(HandheldPdr::new(*s)?)),
            NavSettings::Foot(s) => Method::Foot(Box::new(FootTracker::new(*s)?)),
            NavSettings::Fused(s) => Method::Fused(Box::new(FusedNav::new(*s)?)),
            NavSettings::Learned(s) => {
                s.validate()?;
                return Err(SettingsError::new("model", "none", "a learned method needs its model (Navigator::with_model)"));
            }
            NavSettings::Map(s) => {
                s.validate()?;
                return Err(SettingsError::new("plan", "none", "the map-aided method needs a floor plan (Navigator::with_map)"));
            }
        };
        Ok(Self::assemble(settings, method))
    }

    /// A navigator around a built method: the default gap threshold, the floor stage afresh.
    fn assemble(settings: &NavSettings, method: Method) -> Self {
        Self { settings: *settings, method, gaps: GapLog::new(GapLog::DEFAULT_GAP_S), floors: floors::Floors::default(), floor_plans: Vec::new() }
    }

    /// Builds the method, with `model` for a learned one or for `fused` (its speed then measures
    /// the step-length scale; ignored by the others); refused when a setting breaks its rule or
    /// the model's output is not the method's.
    pub fn with_model(settings: &NavSettings, model: Option<Arc<LearnedModel>>) -> Result<Self, SettingsError> {
        match (settings, model) {
            (NavSettings::Learned(s), Some(m)) => Ok(Self::assemble(settings, Method::Learned(Box::new(LearnedNav::new(*s, m)?)))),
            (NavSettings::Fused(s), Some(m)) => Ok(Self::assemble(settings, Method::Fused(Box::new(FusedNav::with_model(*s, m)?)))),
            _ => Self::new(settings),
        }
    }

    /// Builds the map-aided method on `plan` (with `model` for its fused motion model's learned
    /// speed); any other method is built as [`Self::with_model`] builds it and ignores the plan.
    pub fn with_map(settings: &NavSettings, model: Option<Arc<LearnedModel>>, plan: Arc<crate::map::FloorPlan>) -> Result<Self, SettingsError> {
        match settings {
            NavSettings::Map(s) => Ok(Self::assemble(settings, Method::Map(Box::new(MapNav::new(*s, model, plan)?)))),
            _ => Self::with_model(settings, model),
        }
    }

    /// The floor stage: the floor, the height above the start and the counts (from the
    /// barometer's [`Sample::Pressure`] samples; the start floor without them).
    pub fn floors(&self) -> floors::FloorReport {
        self.floors.report()
    }

    /// Replaces the floor stage's settings (the start floor among them), starting it afresh.
    pub fn set_floor_settings(&mut self, altimeter: crate::floor::AltimeterSettings, floor: crate::floor::FloorSettings, lift: crate::floor::LiftSettings) -> Result<(), SettingsError> {
        self.floors = floors::Floors::new(altimeter, floor, lift)?;
        Ok(())
    }

    /// Sets the current floor (the caller knows it: the plan's level), keeping the height; the
    /// map-aided method walks on that floor's plan from now on, when one was given
    /// ([`Self::set_floor_plan`]).
    pub fn set_floor(&mut self, floor: i32) {
        self.floors.set_floor(floor);
        self.walk_on_floor(self.floors.state().floor);
    }

    /// Most floors with a plan of their own.
    pub const MAX_FLOOR_PLANS: usize = 256;

    /// Gives `floor` its plan (replacing an earlier one): at every floor change to it, and at
    /// [`Self::set_floor`], the map-aided method's walk goes on on this plan, where it was (the
    /// floors' plans share one frame, as a building's do). The plan is taken for the current
    /// floor at once. False, and nothing kept, beyond [`Self::MAX_FLOOR_PLANS`] floors; other
    /// methods keep the plans and ignore them.
    pub fn set_floor_plan(&mut self, floor: i32, plan: Arc<crate::map::FloorPlan>) -> bool {
        match self.floor_plans.iter().position(|(f, _)| *f == floor) {
            Some(k) => self.floor_plans[k].1 = plan,
            None if self.floor_plans.len() < Self::MAX_FLOOR_PLANS => self.floor_plans.push((floor, plan)),
            None => return false,
        }
        self.walk_on_floor(self.floors.state().floor);
        true
    }

    /// The floors given a plan.
    pub fn floor_plans(&self) -> impl Iterator<Item = i32> + '_ {
        self.floor_plans.iter().map(|(f, _)| *f)
    }

    /// Puts the map-aided method's walk on `floor`'s plan, if it has one and is not already on it.
    fn walk_on_floor(&mut self, floor: i32) {
        let Some((_, plan)) = self.floor_plans.iter().find(|(f, _)| *f == floor) else { return };
        if let Method::Map(m) = &mut self.method {
            if !Arc::ptr_eq(m.plan(), plan) {
                m.set_plan(plan.clone());
            }
        }
    }

    /// The map-aided method, when this is one.
    pub fn map(&self) -> Option<&MapNav> {
        match &self.method {
            Method::Map(m) => Some(m),
            _ => None,
        }
    }

    /// The end of a recording ([`Replay`] calls it after the last sample): a method that places
    /// its motion behind the samples puts the rest on its trajectory (`dl-velocity`:
    /// [`LearnedNav::finish`]); the others have nothing left.
    pub fn finish(&mut self) {
        if let Method::Learned(l) = &mut self.method {
            l.finish();
        }
    }

    /// The map-aided method, mutable (to start it on the plan: [`MapNav::start`]).
    pub fn map_mut(&mut self) -> Option<&mut MapNav> {
        match &mut self.method {
            Method::Map(m) => Some(m),
            _ => None,
        }
    }

    /// Sets the pause that counts as a gap ([`Self::gaps`]), s, in (0, 3600]; default
    /// [`GapLog::DEFAULT_GAP_S`]. Gaps already seen are kept.
    pub fn set_gap_s(&mut self, gap_s: f64) -> Result<(), SettingsError> {
        crate::settings::check_open_closed("gap_s", gap_s, 0.0, 3600.0, "must be in (0, 3600] s")?;
        self.gaps.set_gap_s(gap_s);
        Ok(())
    }

    /// The pauses in the samples (longer than the gap threshold), with their positions on the
    /// trajectory: the method did not integrate across them, so the walk between is unknown.
    pub fn gaps(&self) -> impl ExactSizeIterator<Item = TrajectoryGap> + '_ {
        self.gaps.gaps(self.trajectory())
    }

    /// The gap log itself (threshold, gaps dropped).
    pub fn gap_log(&self) -> &GapLog {
        &self.gaps
    }

    /// Whether the method redraws its walk so far as it learns (the fused ones, whose trail is
    /// the walk as everything so far tells it, and `dl-velocity` on
    /// [`learned::VelocityHeading::GyroField`]): a page that placed the walk by a known first leg
    /// keeps that leg on its bearing as it is redrawn (docs/live.md).
    pub fn redraws_past(&self) -> bool {
        match &self.method {
            Method::Fused(_) => true,
            Method::Learned(l) => l.redraws(),
            _ => false,
        }
    }

    /// The learned method, when this is one.
    pub fn learned(&self) -> Option<&LearnedNav> {
        match &self.method {
            Method::Learned(l) => Some(l),
            _ => None,
        }
    }

    /// The fused method, when this is one.
    pub fn fused(&self) -> Option<&FusedNav> {
        match &self.method {
            Method::Fused(f) => Some(f),
            _ => None,
        }
    }

    /// The fused method, mutable (to mark a reference point: [`FusedNav::mark_reference`]).
    pub fn fused_mut(&mut self) -> Option<&mut FusedNav> {
        match &mut self.method {
            Method::Fused(f) => Some(f),
            _ => None,
        }
    }

    /// The trail a page draws behind the walker: for the fused method its walk as everything so
    /// far tells it ([`FusedNav::trail`]: bounded cost per call, nothing allocated); for the
    /// others their trajectory.
    pub fn trail(&mut self) -> fused::TrailView<'_> {
        match &mut self.method {
            Method::Fused(f) => f.trail(),
            Method::Map(m) => m.trail(),
            Method::Handheld(h) => fused::TrailView::of(h.trajectory()),
            Method::Foot(f) => fused::TrailView::of(f.trajectory()),
            Method::Learned(l) => fused::TrailView::of(l.trajectory()),
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &NavSettings {
        &self.settings
    }

    /// The handheld pipeline, when this is one or a learned method runs on one (its stages,
    /// for diagnostics).
    pub fn handheld(&self) -> Option<&HandheldPdr> {
        match &self.method {
            Method::Handheld(h) => Some(h),
            Method::Learned(l) => Some(l.handheld()),
            Method::Fused(f) => Some(f.handheld()),
            Method::Map(m) => Some(m.handheld()),
            Method::Foot(_) => None,
        }
    }

    /// The device's attitude, rotation device → ENU, when the method has one (the handheld
    /// methods' attitude filter, once initialised).
    pub fn attitude(&self) -> Option<nalgebra::UnitQuaternion<f64>> {
        self.handheld().map(HandheldPdr::attitude).filter(|f| f.is_initialised()).map(|f| f.device_to_enu())
    }

    /// The foot-mounted method, when this is one.
    pub fn foot(&self) -> Option<&FootTracker> {
        match &self.method {
            Method::Foot(f) => Some(f),
            _ => None,
        }
    }

    fn inner(&self) -> &dyn Navigate {
        match &self.method {
            Method::Handheld(h) => h.as_ref(),
            Method::Foot(f) => f.as_ref(),
            Method::Learned(l) => l.as_ref(),
            Method::Fused(f) => f.as_ref(),
            Method::Map(m) => m.as_ref(),
        }
    }
}

impl Default for Navigator {
    /// The default method (handheld, default settings).
    fn default() -> Self {
        // The defaults satisfy every rule (`defaults_are_valid` below), so this cannot fail.
        Self::new(&NavSettings::default()).expect("default settings are valid")
    }
}

impl Navigate for Navigator {
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        // The barometer feeds the floor stage only; the methods never see it.
        if let Sample::Pressure(p) = sample {
            let change = self.floors.pressure(p)?;
            if let Some(c) = change {
                self.walk_on_floor(c.to);
            }
            return Ok(change.map(NavEvent::FloorChange));
        }
        let r = match &mut self.method {
            Method::Handheld(h) => h.push(sample),
            Method::Foot(f) => f.push(sample),
            Method::Learned(l) => l.push(sample),
            Method::Fused(f) => f.push(sample),
            Method::Map(m) => m.push(sample),
        };
        // A gap rejection restarts the integration at this sample: the pause is a gap too.
        if matches!(r, Ok(_) | Err(Rejection::Gap)) {
            self.gaps.observe(sample.t_s());
        }
        if let Ok(Some(NavEvent::Step(_))) = &r {
            self.floors.step();
        }
        // The accelerometer's lift rides, without a barometer. A ride ends standing, so a step
        // of the same sample is not expected; if one came, the step is returned and the change
        // is still in `floors().last_change`.
        if let (Ok(ev), Sample::Accel(a)) = (&r, sample) {
            if let Some(c) = self.floors.accel(a.t_s, [a.accel_mps2.x, a.accel_mps2.y, a.accel_mps2.z]) {
                self.walk_on_floor(c.to);
                if ev.is_none() {
                    return Ok(Some(NavEvent::FloorChange(c)));
                }
            }
        }
        r
    }

    fn state(&self) -> NavState {
        let f = self.floors.state();
        NavState { floor: f.floor, height_m: f.height_m, height_sd_m: f.height_m.map(|_| f.height_sd_m), ..self.inner().state() }
    }

    fn trajectory(&self) -> &Trajectory {
        self.inner().trajectory()
    }

    fn diagnostics(&self) -> NavDiagnostics {
        self.inner().diagnostics()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_is_driven_through_the_same_contract() {
        let hand = crate::synthetic::default_walk();
        let foot = crate::foot::synthetic_walk::foot_walk(&Default::default());
        for (settings, rec, steps) in [
            (NavSettings::default(), &hand.recording, hand.true_steps),
            (NavSettings::Foot(FootSettings::default()), &foot.recording, 13),
        ] {
            let mut nav = Navigator::new(&settings).unwrap();
            let mut events = 0;
            for s in &rec.samples {
                if let Ok(Some(NavEvent::Step(_))) = nav.push(s) {
                    events += 1;
                }
            }
            let st = nav.state();
            assert_eq!(st.motion_mode, settings.motion_mode());
            assert!(st.steps.abs_diff(steps) <= 2, "{:?}: {} steps, expected {steps}", st.motion_mode, st.steps);
            assert_eq!(events, st.steps);
            assert_eq!(nav.trajectory().len() as u64, st.steps + u64::from(settings.motion_mode() == MotionMode::Handheld));
            assert_eq!(nav.diagnostics().rejections.total(), st.rejected);
        }
    }

    #[test]
    fn defaults_are_valid() {
        assert_eq!(NavSettings::default().validate(), Ok(()));
        assert_eq!(NavSettings::Foot(FootSettings::default()).validate(), Ok(()));
        assert_eq!(Navigator::default().state().steps, 0);
    }

    #[test]
    fn invalid_settings_are_refused_with_the_rule() {
        let mut h = HandheldSettings::default();
        h.stride.step_length_m = -1.0;
        let e = Navigator::new(&NavSettings::Handheld(h)).unwrap_err();
        assert_eq!(e.name, "stride.step_length_m");
        h.stride.step_length_m = f64::NAN;
        assert!(Navigator::new(&NavSettings::Handheld(h)).is_err());
        let f = FootSettings { max_dt_s: 0.0, ..Default::default() };
        assert_eq!(Navigator::new(&NavSettings::Foot(f)).unwrap_err().name, "max_dt_s");
        let h = HandheldSettings { trajectory_capacity: 0, ..Default::default() };
        assert!(NavSettings::Handheld(h).validate().is_err());
    }
}
