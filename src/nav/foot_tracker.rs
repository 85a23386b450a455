//! The foot-mounted method: an IMU on the shoe, integrated between zero-velocity (stance)
//! phases by the stages of [`crate::foot`]. Streaming ([`FootTracker`], behind the
//! [`Navigate`] contract) and whole logs with optional RTS smoothing ([`track_log`](super::foot_log::track_log)).
//!
//! ```
//! use inertial_nav::foot::synthetic_walk;
//! use inertial_nav::nav::{foot_log::track_log, foot_tracker::{FootSettings, FootTracker}, Navigate};
//! let walk = synthetic_walk::foot_walk(&synthetic_walk::FootWalkSettings::default());
//! // Streaming: one sample at a time, a step event at every new stance phase.
//! let mut tracker = FootTracker::new(FootSettings::default()).unwrap();
//! for s in &walk.recording.samples {
//!     let _event = tracker.push(s);
//! }
//! assert_eq!(tracker.state().steps, 13); // 12 strides and the initial stance
//! // Whole log: the per-sample path, for loop closure (crate::eval::foot_trials).
//! let run = track_log(&walk.recording, &FootSettings::default()).unwrap();
//! assert_eq!(run.state.steps, 13);
//! ```

use super::{MotionMode, NavDiagnostics, NavEvent, NavState, Navigate, StepEvent};
use crate::foot::{Eskf, EskfSettings, FootHde, FootHdeSettings, ResetStrapdown, StrapdownSettings, ZuptDetector, ZuptSettings};
use crate::hygiene::{Rejection, RejectionCounts, SampleGate};
use crate::position::{Trajectory, TrajectoryPoint};
use crate::sample::{LogKind, Sample};
use crate::settings::{check_open_closed, SettingsError};
use crate::signal::desaturate::{GyroDesaturator, ImuSample};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

/// How the foot's motion is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FootMethod {
    /// Strapdown in motion, velocity reset to zero in stance (the thesis method).
    ZuptReset,
    /// Zero-velocity-aided error-state Kalman filter.
    #[default]
    Eskf,
}

/// Settings of the foot tracker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootSettings {
    /// Integration method. Default [`FootMethod::Eskf`].
    pub method: FootMethod,
    /// Stance detector.
    pub detector: ZuptSettings,
    /// Settings of [`FootMethod::ZuptReset`].
    pub strapdown: StrapdownSettings,
    /// Settings of [`FootMethod::Eskf`].
    pub eskf: EskfSettings,
    /// Smooth the filter run backwards (RTS) in [`track_log`](super::foot_log::track_log) ([`FootMethod::Eskf`] only; the
    /// streaming tracker ignores it). Default false.
    pub smooth: bool,
    /// Largest accepted interval between IMU samples, s: a longer gap is rejected (not
    /// integrated) and integration restarts at the sample after it. Default 0.05 (20 samples at
    /// 400 Hz; the x-io logs' longest gap is 18 ms).
    pub max_dt_s: f64,
    /// Largest time difference between a gyroscope sample and the accelerometer sample paired
    /// with it, s. Default 0.005.
    pub max_pair_dt_s: f64,
    /// Shortest motion that ends a stance phase, s: the detector's stance decision flickers
    /// around heel strike and toe-off, and a shorter motion is not a swing (a human swing phase
    /// lasts about 0.35-0.45 s). Counting only: zero-velocity updates follow the detector
    /// sample by sample. Default 0.35, valid [0, 10] (docs/foot.md).
    pub min_swing_s: f64,
    /// Heuristic drift elimination ([`FootMethod::Eskf`] only): straight strides pulled toward
    /// the walk's dominant directions. Default on ([`FootHdeSettings`]).
    pub hde: FootHdeSettings,
    /// Stance samples withheld from the zero-velocity update at the end of each stance, samples
    /// (0-16): the filter runs this many samples behind the detector, and a sample is taken for
    /// rest only if the detector still says stance that many samples later, so that the start
    /// of toe-off is not zeroed. Counting is unchanged; events and positions come this many
    /// samples late. Default 0 (off; docs/foot.md says why).
    pub zupt_erosion_samples: usize,
    /// Largest speed at which a stance sample is taken for rest at once, m/s. At a fast pace the
    /// foot looks still for a few samples in mid-swing (acceleration ≈ gravity while the pitch
    /// rate changes sign), moving at 2-5 m/s; zeroing its velocity there loses most of the
    /// stride. A stance sample whose predicted speed is above this gets the zero-velocity update
    /// only once the stance has lasted `zupt_confirm_s`. Default 1.0 (between the predicted speed
    /// of a real stance and of a mid-swing lull, docs/foot.md). Valid (0, 100]; 100 turns the
    /// check off.
    pub zupt_max_speed_mps: f64,
    /// Stance duration after which the zero-velocity update applies whatever the predicted
    /// speed, s (longer than a mid-swing lull, shorter than a real stance, docs/foot.md; after a
    /// swing with a saturated gyroscope a real stance can be predicted at several m/s). Default
    /// 0.04. Valid [0, 1].
    pub zupt_confirm_s: f64,
    /// The gyroscope's measuring range, ±rad/s, for rebuilding clipped rates
    /// ([`crate::signal::desaturate`]): samples are held while any axis is within 1.5 % of it
    /// and released rebuilt when the rate comes back (at most 65 samples late). 0: unknown, no
    /// rebuilding; [`track_log`](super::foot_log::track_log) then takes the range of the recording's sensor where it is known
    /// ([`LogKind::gyro_range_rps`](crate::sample::LogKind::gyro_range_rps): the LORD
    /// 3DM-GX5's ±500 °/s). Default 0. Valid 0 or [1, 100].
    pub gyro_range_rps: f64,
    /// How much later the gyroscope reports a motion than the accelerometer, s (different
    /// on-board filters): each gyroscope sample is paired with the accelerometer interpolated
    /// this much earlier, and the IMU sample is taken at that time. Zeroing the velocity then
    /// no longer misreads the tilt error of fast swings as a velocity: with the LORD 3DM-GX5 the
    /// strides came out 2-4 % short without it. `None`: unknown; [`track_log`](super::foot_log::track_log) then takes the
    /// delay of the recording's sensor where it is known
    /// ([`LogKind::gyro_delay_s`](crate::sample::LogKind::gyro_delay_s)), the streaming
    /// tracker 0. Default `None`. Valid [0, 0.05] s.
    pub gyro_delay_s: Option<f64>,
    /// Capacity of the stance trajectory, points (one per stance phase). Default 100 000.
    pub trajectory_capacity: usize,
}

/// Largest [`FootSettings::gyro_delay_s`], s.
pub const MAX_GYRO_DELAY_S: f64 = 0.05;

/// Accelerometer samples kept for pairing with a delayed gyroscope (64: 64 ms at 1 kHz).
const ACCEL_HISTORY: usize = 64;

/// Largest [`FootSettings::zupt_erosion_samples`].
pub const MAX_EROSION: usize = 16;

/// An IMU sample waiting in the erosion delay line.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    t: f64,
    accel: Vector3<f64>,
    gyro: Vector3<f64>,
    dt: f64,
    stance: bool,
}

impl Default for FootSettings {
    fn default() -> Self {
        Self {
            method: FootMethod::Eskf,
            detector: ZuptSettings::default(),
            strapdown: StrapdownSettings::default(),
            eskf: EskfSettings::default(),
            smooth: false,
            max_dt_s: 0.05,
            max_pair_dt_s: 0.005,
            min_swing_s: 0.35,
            hde: FootHdeSettings::default(),
            zupt_erosion_samples: 0,
            zupt_max_speed_mps: 1.0,
            zupt_confirm_s: 0.04,
            gyro_range_rps: 0.0,
            gyro_delay_s: None,
            trajectory_capacity: 100_000,
        }
    }
}

impl FootSettings {
    /// Checks every stage's settings and the tracker's own (the one place their rules live).
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.detector.validate().map_err(|e| e.within("detector"))?;
        self.strapdown.validate().map_err(|e| e.within("strapdown"))?;
        self.eskf.validate().map_err(|e| e.within("eskf"))?;
        check_open_closed("max_dt_s", self.max_dt_s, 0.0, 10.0, "must be in (0, 10] s")?;
        check_open_closed("max_pair_dt_s", self.max_pair_dt_s, 0.0, 1.0, "must be in (0, 1] s")?;
        crate::settings::check_range("min_swing_s", self.min_swing_s, 0.0, 10.0, "must be in [0, 10] s")?;
        self.hde.validate()?;
        if self.zupt_erosion_samples > MAX_EROSION {
            return Err(SettingsError::new("zupt_erosion_samples", self.zupt_erosion_samples, "must be 0 to 16 samples"));
        }
        check_open_closed("zupt_max_speed_mps", self.zupt_max_speed_mps, 0.0, 100.0, "must be in (0, 100] m/s")?;
        crate::settings::check_range("zupt_confirm_s", self.zupt_confirm_s, 0.0, 1.0, "must be in [0, 1] s")?;
        if let Some(d) = self.gyro_delay_s {
            crate::settings::check_range("gyro_delay_s", d, 0.0, MAX_GYRO_DELAY_S, "must be in [0, 0.05] s")?;
        }
        if self.gyro_range_rps != 0.0 {
            crate::settings::check_range("gyro_range_rps", self.gyro_range_rps, 1.0, 100.0, "must be 0 (unknown) or in [1, 100] rad/s")?;
        }
        super::validate_capacity(self.trajectory_capacity)
    }

    /// These settings with the sensor facts left unknown (`gyro_range_rps` 0, `gyro_delay_s`
    /// `None`) taken from the sensor that wrote logs of `kind`, where it is known
    /// ([`LogKind::gyro_range_rps`], [`LogKind::gyro_delay_s`]); what the caller set is kept.
    /// Every replay of a log goes through it ([`track_log`](super::foot_log::track_log), [`super::Replay`], `inav replay`,
    /// the page's `replayLog`), so one log gives one path whatever runs it.
    pub fn with_sensor_of(mut self, kind: LogKind) -> Self {
        if self.gyro_range_rps == 0.0 {
            self.gyro_range_rps = kind.gyro_range_rps().unwrap_or(0.0);
        }
        if self.gyro_delay_s.is_none() {
            self.gyro_delay_s = kind.gyro_delay_s();
        }
        self
    }
}

/// What happened at a stance transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FootEventKind {
    /// The foot came to rest after a swing (a new stance phase: one step).
    StanceStart,
    /// The foot has been moving for `min_swing_s` (the event's time is when the motion began).
    StanceEnd,
}

/// A stance transition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootEvent {
    /// Start or end of stance.
    pub kind: FootEventKind,
    /// Time, s.
    pub t_s: f64,
    /// Stance phases so far (the current one included).
    pub steps: u64,
    /// Position, ENU, m.
    pub position_enu_m: Vector3<f64>,
    /// For [`FootEventKind::StanceStart`]: horizontal distance from the previous stance position
    /// (the stride), m; 0 otherwise.
    pub stride_m: f64,
}

/// Snapshot of the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootState {
    /// Time of the last integrated sample, s (NaN before any).
    pub t_s: f64,
    /// Position, ENU, m.
    pub position_enu_m: Vector3<f64>,
    /// Velocity, ENU, m/s.
    pub velocity_enu_mps: Vector3<f64>,
    /// Attitude, device → ENU (arbitrary yaw origin).
    pub device_to_enu: UnitQuaternion<f64>,
    /// True while the detector says the foot is at rest (zero-velocity updates applied).
    pub in_stance: bool,
    /// Time the detector has said "at rest" without interruption, s (0 in motion).
    pub stance_duration_s: f64,
    /// Stance phases so far, the first (standing before the walk) included: strides = steps − 1
    /// for a walk that starts and ends standing.
    pub steps: u64,
    /// Horizontal distance walked: sum of the strides between stance positions, m.
    pub distance_m: f64,
    /// Samples rejected (see [`FootDiagnostics`]).
    pub rejected: u64,
}

/// Counters of what the tracker did with its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct FootDiagnostics {
    /// IMU samples integrated.
    pub integrated: u64,
    /// IMU samples seen before the first stance (no attitude yet): used by the detector only.
    pub before_first_stance: u64,
    /// Stance samples not taken for rest: the foot was predicted faster than
    /// `zupt_max_speed_mps` and its stance was shorter than `zupt_confirm_s` (mid-swing lulls).
    pub zupt_deferred: u64,
    /// Gyroscope rates rebuilt from a clipped run (one per axis and sample; `gyro_range_rps`).
    pub gyro_rebuilt: u64,
    /// Samples rejected, per reason ([`crate::hygiene`]).
    pub rejections: RejectionCounts,
}

#[derive(Debug, Clone, PartialEq)]
enum Engine {
    Reset(Box<ResetStrapdown>),
    Eskf(Box<Eskf>),
}

/// The streaming foot tracker. Feed it the merged sample stream (accelerometer and gyroscope;
/// other sample kinds are ignored): each gyroscope sample, paired with the latest accelerometer
/// sample, is one IMU step. Constant memory: the detector window and the trajectory are
/// allocated at construction.
#[derive(Debug, Clone)]
pub struct FootTracker {
    settings: FootSettings,
    detector: ZuptDetector,
    engine: Engine,
    started: bool,
    gate: SampleGate,
    accel_ring: [(f64, Vector3<f64>); ACCEL_HISTORY],
    accel_head: usize,
    accel_len: usize,
    imu_started: bool,
    t_s: f64,
    in_stance: bool,
    stance_s: f64,
    phase_stance: bool,
    motion_s: f64,
    motion_start_t_s: f64,
    steps: u64,
    distance_m: f64,
    stance_position_m: Vector3<f64>,
    last_stride_heading_rad: f64,
    last_stride_m: f64,
    hde: FootHde,
    desaturator: GyroDesaturator,
    delay: [Pending; MAX_EROSION + 1],
    delay_len: usize,
    delay_head: usize,
    stance_run: usize,
    trajectory: Trajectory,
    diagnostics: FootDiagnostics,
}

impl FootTracker {
    /// A tracker at the origin; the attitude is set at the first detected stance. Settings
    /// outside their rules are refused.
    pub fn new(settings: FootSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            detector: ZuptDetector::new(settings.detector),
            engine: Self::engine(&settings, UnitQuaternion::identity()),
            started: false,
            gate: SampleGate::new(settings.max_dt_s),
            accel_ring: [(0.0, Vector3::zeros()); ACCEL_HISTORY],
            accel_head: 0,
            accel_len: 0,
            imu_started: false,
            t_s: f64::NAN,
            in_stance: false,
            stance_s: 0.0,
            phase_stance: false,
            motion_s: 0.0,
            motion_start_t_s: f64::NAN,
            steps: 0,
            distance_m: 0.0,
            stance_position_m: Vector3::zeros(),
            last_stride_heading_rad: 0.0,
            last_stride_m: 0.0,
            hde: FootHde::new(settings.hde),
            desaturator: GyroDesaturator::new(settings.gyro_range_rps),
            delay: [Pending { t: 0.0, accel: Vector3::zeros(), gyro: Vector3::zeros(), dt: 0.0, stance: false }; MAX_EROSION + 1],
            delay_len: 0,
            delay_head: 0,
            stance_run: 0,
            trajectory: Trajectory::with_capacity(settings.trajectory_capacity),
            diagnostics: FootDiagnostics::default(),
        })
    }

    /// Settings in use.
    pub fn settings(&self) -> &FootSettings {
        &self.settings
    }

    /// Feeds one sample. Returns the stance transition it caused, if any. The sample is checked
    /// by the [`crate::hygiene`] rules (the gap limit is `max_dt_s`), then a gyroscope sample
    /// needs an accelerometer sample within `max_pair_dt_s`. A rejected sample leaves the state
    /// unchanged apart from the rejection counters (and, for a gap, the time from which
    /// integration restarts).
    pub fn update(&mut self, sample: &Sample) -> Result<Option<FootEvent>, Rejection> {
        self.update_observed(sample, &mut |_| {})
    }

    /// [`Self::update`], calling `observe` after every IMU sample integrated (not those before
    /// the first stance, nor those still in the erosion delay line). One sample can
    /// release several at once (a rebuilt clipped run, `gyro_range_rps`); the event returned is
    /// then the first of them (a run is held only while the foot turns fast, in a swing, so
    /// one at most in practice).
    pub fn update_observed(&mut self, sample: &Sample, observe: &mut dyn FnMut(&FootTracker)) -> Result<Option<FootEvent>, Rejection> {
        let r = self.update_inner(sample, observe);
        if let Err(reason) = r {
            self.diagnostics.rejections.count(reason);
        }
        r
    }

    fn update_inner(&mut self, sample: &Sample, observe: &mut dyn FnMut(&FootTracker)) -> Result<Option<FootEvent>, Rejection> {
        if let Err(r) = self.gate.check(sample) {
            if r == Rejection::Gap {
                self.gate.commit(sample);
            }
            return Err(r);
        }
        let t = sample.t_s();
        let event = match sample {
            Sample::Accel(a) => {
                self.accel_ring[self.accel_head] = (t, a.accel_mps2);
                self.accel_head = (self.accel_head + 1) % ACCEL_HISTORY;
                self.accel_len = (self.accel_len + 1).min(ACCEL_HISTORY);
                None
            }
            Sample::Gyro(g) => {
                let delay = self.settings.gyro_delay_s.unwrap_or(0.0);
                let Some(accel) = self.accel_at(t - delay) else {
                    return Err(Rejection::Unpaired);
                };
                let t_imu = t - delay;
                let prev = self.gate.last_gyro_t_s().filter(|_| self.imu_started);
                self.gate.commit(sample);
                self.imu_started = true;
                // The first IMU sample only starts the clock.
                let Some(t0) = prev else { return Ok(None) };
                let n = self.desaturator.push(ImuSample { t_s: t_imu, accel_mps2: accel, gyro_rps: g.gyro_rps, dt_s: t - t0 });
                let mut event = None;
                for k in 0..n {
                    let e = self.desaturator.ready(k);
                    let integrated = self.diagnostics.integrated;
                    let ev = self.imu_step(e.t_s, &e.accel_mps2, &e.gyro_rps, e.dt_s);
                    event = event.or(ev);
                    if self.diagnostics.integrated > integrated {
                        observe(self);
                    }
                }
                self.diagnostics.gyro_rebuilt = self.desaturator.reconstructed();
                return Ok(event);
            }
            Sample::Mag(_) | Sample::Orientation(_) | Sample::Landmark(_) | Sample::Pressure(_) => None,
        };
        self.gate.commit(sample);
        Ok(event)
    }

    /// The accelerometer at `t`: the latest sample within `max_pair_dt_s` without a gyroscope
    /// delay, else interpolated between the two kept samples around `t` (the nearest kept one
    /// within `max_pair_dt_s` at the ends).
    fn accel_at(&self, t: f64) -> Option<Vector3<f64>> {
        if self.accel_len == 0 {
            return None;
        }
        let near = |(ta, a): (f64, Vector3<f64>)| ((t - ta).abs() <= self.settings.max_pair_dt_s).then_some(a);
        let at = |k: usize| self.accel_ring[(self.accel_head + ACCEL_HISTORY - self.accel_len + k) % ACCEL_HISTORY];
        let newest = at(self.accel_len - 1);
        if self.settings.gyro_delay_s.unwrap_or(0.0) == 0.0 {
            return near(newest);
        }
        // Newest first: the delay is short against the history.
        for k in (1..self.accel_len).rev() {
            let (t0, a0) = at(k - 1);
            let (t1, a1) = at(k);
            if t0 <= t && t <= t1 {
                if t1 - t0 > 2.0 * self.settings.max_pair_dt_s {
                    return None;
                }
                let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
                return Some(a0 + (a1 - a0) * u);
            }
        }
        let oldest = at(0);
        if t < oldest.0 { near(oldest) } else { near(newest) }
    }

    fn imu_step(&mut self, t: f64, accel: &Vector3<f64>, gyro: &Vector3<f64>, dt: f64) -> Option<FootEvent> {
        let stance = self.detector.update(accel, gyro, dt);
        self.stance_run = if stance { self.stance_run + 1 } else { 0 };
        let d = self.settings.zupt_erosion_samples;
        if d == 0 {
            return self.process(t, accel, gyro, dt, stance, true, 0.0);
        }
        // Delay line: the oldest of d + 1 samples is processed, at rest for the update only if
        // all d + 1 decisions since are stance.
        let n = d + 1;
        let slot = (self.delay_head + self.delay_len) % n;
        self.delay[slot] = Pending { t, accel: *accel, gyro: *gyro, dt, stance };
        if self.delay_len < n {
            self.delay_len += 1;
            if self.delay_len < n {
                return None;
            }
        }
        let p = self.delay[self.delay_head];
        self.delay_head = (self.delay_head + 1) % n;
        self.delay_len -= 1;
        let still = self.stance_run >= n;
        // The delay line has seen the stance go on for d more samples.
        let ahead_s = if still { d as f64 * p.dt } else { 0.0 };
        self.process(p.t, &p.accel, &p.gyro, p.dt, p.stance, still, ahead_s)
    }

    /// One IMU sample through the engine and the stance bookkeeping: `stance` counts,
    /// `zupt_ok` (with `stance`) lets the zero-velocity update apply, `ahead_s` is how much longer
    /// the stance is already known to last (the erosion delay line's look-ahead).
    #[allow(clippy::too_many_arguments)]
    fn process(&mut self, t: f64, accel: &Vector3<f64>, gyro: &Vector3<f64>, dt: f64, stance: bool, zupt_ok: bool, ahead_s: f64) -> Option<FootEvent> {
        if !self.started {
            if !stance {
                self.diagnostics.before_first_stance += 1;
                return None;
            }
            let up = self.detector.mean_accel_mps2().unwrap_or(*accel);
            let q0 = UnitQuaternion::rotation_between(&up, &Vector3::z())
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
            // Re-initialise in place: no allocation once constructed.
            match &mut self.engine {
                Engine::Reset(r) => **r = ResetStrapdown::new(self.settings.strapdown, q0),
                Engine::Eskf(f) => **f = Eskf::new(self.settings.eskf, q0),
            }
            self.started = true;
        }
        self.stance_s = if stance { self.stance_s + dt } else { 0.0 };
        let standing = self.stance_s >= self.settings.eskf.zaru_min_stance_s;
        // A fast-moving foot is not taken for rest until its stance is confirmed (mid-swing lulls).
        // The velocity the update would zero: the reset method steps in one call, from the
        // velocity before the sample; the filter propagates first.
        let predicted = match &mut self.engine {
            Engine::Reset(r) => r.velocity_mps(),
            Engine::Eskf(f) => {
                f.propagate(accel, gyro, dt);
                f.nominal().velocity_mps
            }
        };
        let confirmed = self.stance_s + ahead_s >= self.settings.zupt_confirm_s;
        let zupt = stance && zupt_ok && (confirmed || predicted.norm() <= self.settings.zupt_max_speed_mps);
        if stance && zupt_ok && !zupt {
            self.diagnostics.zupt_deferred += 1;
        }
        match &mut self.engine {
            Engine::Reset(r) => r.step(accel, gyro, dt, zupt),
            Engine::Eskf(f) if zupt => {
                f.zero_velocity_update(gyro, standing);
            }
            Engine::Eskf(_) => {}
        }
        self.t_s = t;
        self.in_stance = stance;
        self.diagnostics.integrated += 1;
        let p = self.position_m();
        // Stance phases with hysteresis: a phase ends after `min_swing_s` of motion.
        if stance {
            self.motion_s = 0.0;
            if !self.phase_stance {
                self.phase_stance = true;
                self.steps += 1;
                let d = p - self.stance_position_m;
                let stride_m = if self.steps > 1 { d.xy().norm() } else { 0.0 };
                if stride_m > 0.0 {
                    self.last_stride_heading_rad = d.y.atan2(d.x);
                    if let (Some(r), Engine::Eskf(f)) = (self.hde.stride(self.last_stride_heading_rad, stride_m), &mut self.engine) {
                        f.heading_update(r, self.settings.hde.sigma_rad);
                    }
                }
                self.last_stride_m = stride_m;
                self.distance_m += stride_m;
                self.stance_position_m = p;
                self.trajectory.push(TrajectoryPoint { t_s: t, x_m: p.x, y_m: p.y });
                return Some(FootEvent { kind: FootEventKind::StanceStart, t_s: t, steps: self.steps, position_enu_m: p, stride_m });
            }
            return None;
        }
        if self.motion_s == 0.0 {
            self.motion_start_t_s = t - dt;
        }
        self.motion_s += dt;
        if self.phase_stance && self.motion_s >= self.settings.min_swing_s {
            self.phase_stance = false;
            let t_s = self.motion_start_t_s;
            return Some(FootEvent { kind: FootEventKind::StanceEnd, t_s, steps: self.steps, position_enu_m: p, stride_m: 0.0 });
        }
        None
    }

    fn engine(settings: &FootSettings, q0: UnitQuaternion<f64>) -> Engine {
        match settings.method {
            FootMethod::ZuptReset => Engine::Reset(Box::new(ResetStrapdown::new(settings.strapdown, q0))),
            FootMethod::Eskf => Engine::Eskf(Box::new(Eskf::new(settings.eskf, q0))),
        }
    }

    fn position_m(&self) -> Vector3<f64> {
        match &self.engine {
            Engine::Reset(r) => r.position_m(),
            Engine::Eskf(f) => f.nominal().position_m,
        }
    }

    /// Current state of the foot: 3-D position, velocity, attitude, stance.
    pub fn foot_state(&self) -> FootState {
        let (velocity_enu_mps, device_to_enu) = match &self.engine {
            Engine::Reset(r) => (r.velocity_mps(), r.device_to_enu()),
            Engine::Eskf(f) => (f.nominal().velocity_mps, f.nominal().attitude),
        };
        FootState {
            t_s: self.t_s,
            position_enu_m: self.position_m(),
            velocity_enu_mps,
            device_to_enu,
            in_stance: self.in_stance,
            stance_duration_s: self.stance_s,
            steps: self.steps,
            distance_m: self.distance_m,
            rejected: self.diagnostics.rejections.total(),
        }
    }

    /// Counters of what the tracker did with its inputs.
    pub fn foot_diagnostics(&self) -> &FootDiagnostics {
        &self.diagnostics
    }

    /// The stance detector (its last statistic, for plots).
    pub fn detector(&self) -> &ZuptDetector {
        &self.detector
    }

    /// A stance transition as the navigation contract's event: a new stance is a
    /// [`NavEvent::Step`] (the stride's heading is the last stride's), its end
    /// [`NavEvent::StanceEnd`].
    pub fn nav_event(&self, e: &FootEvent) -> NavEvent {
        match e.kind {
            FootEventKind::StanceStart => NavEvent::Step(StepEvent {
                t_s: e.t_s,
                index: e.steps,
                length_m: e.stride_m,
                heading_rad: self.last_stride_heading_rad,
                x_m: e.position_enu_m.x,
                y_m: e.position_enu_m.y,
            }),
            FootEventKind::StanceEnd => NavEvent::StanceEnd { t_s: e.t_s },
        }
    }

    /// The Kalman filter, when the method is [`FootMethod::Eskf`] and it has started.
    pub fn eskf(&self) -> Option<&Eskf> {
        match &self.engine {
            Engine::Eskf(f) if self.started => Some(f),
            _ => None,
        }
    }

}

impl Navigate for FootTracker {
    /// A new stance phase is a [`NavEvent::Step`] (its length the stride since the previous
    /// stance, 0 for the first); the end of a stance is [`NavEvent::StanceEnd`].
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        Ok(self.update(sample)?.map(|e| self.nav_event(&e)))
    }

    /// Position of the foot now (between stances too); heading is the direction of the last
    /// stride (the IMU's yaw origin is arbitrary without a magnetometer).
    fn state(&self) -> NavState {
        let p = self.position_m();
        NavState {
            t_s: self.t_s,
            steps: self.steps,
            distance_m: self.distance_m,
            x_m: p.x,
            y_m: p.y,
            heading_deg: self.last_stride_heading_rad.to_degrees(),
            rejected: self.diagnostics.rejections.total(),
            last_step_length_m: self.last_stride_m,
            motion_mode: MotionMode::FootMounted,
            carry_position: None,
            floor: 0,
            height_m: None,
            height_sd_m: None,
        }
    }

    /// Stance positions: one point per stance phase (horizontal, ENU).
    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    fn diagnostics(&self) -> NavDiagnostics {
        NavDiagnostics { method: "foot", updates: self.diagnostics.integrated, rejections: self.diagnostics.rejections }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::foot_trials::summarize;
    use crate::foot::synthetic_walk::{foot_walk, FootWalkSettings};
    use crate::nav::foot_log::track_log;
    use crate::foot::DetectorKind;
    use crate::sample::{AccelSample, GyroSample};

    fn methods() -> [(FootMethod, bool); 3] {
        [(FootMethod::ZuptReset, false), (FootMethod::Eskf, false), (FootMethod::Eskf, true)]
    }

    #[test]
    fn synthetic_square_walk_closes_with_true_strides() {
        let walk = foot_walk(&FootWalkSettings::default());
        let nine_state = |mut s: FootSettings| {
            s.eskf.estimate_biases = false;
            s
        };
        let runs = methods().map(|(method, smooth)| FootSettings { method, smooth, ..Default::default() });
        for s in runs.into_iter().chain([nine_state(runs[1])]) {
            let (method, smooth) = (s.method, s.smooth);
            let r = track_log(&walk.recording, &s).unwrap();
            let m = &summarize(&r);
            // Noise-free sensors: what is left is discretisation (400 Hz rectangular
            // integration), millimetres over 14.4 m (4 mm per stride, mostly vertical). The
            // 15-state filter explains part of those residuals as sensor biases, which then tilt
            // later strides: a few centimetres (0.3 % of the path; 9-state and reset stay < 1 cm).
            let bound = if method == FootMethod::Eskf && s.eskf.estimate_biases { 0.05 } else { 0.01 };
            assert!(m.closure_m < bound, "{method:?} {smooth}: closure {}", m.closure_m);
            assert_eq!(m.steps, 13, "{method:?}: 12 strides and the initial stance");
            assert_eq!(r.diagnostics.rejections.total(), 0);
            let strides: Vec<f64> = r.events.iter().filter_map(NavEvent::step).skip(1).map(|e| e.length_m).collect();
            assert_eq!(strides.len(), 12);
            assert!(strides.iter().all(|l| (l - 1.2).abs() < 0.005), "{method:?}: {strides:?}");
            assert!((m.stride_distance_m - walk.path_m).abs() < 12.0 * 0.005, "{method:?}: {}", m.stride_distance_m);
            assert!((m.path_m - walk.path_m).abs() < 0.05, "{method:?} {smooth}: path {}", m.path_m);
            // The square's shape: the stance positions are the truth rotated by the unknown
            // initial yaw (the first attitude only levels the IMU). Compare distances from the start.
            let est: Vec<(f64, f64)> = r.events.iter().filter_map(NavEvent::step).map(|e| (e.x_m, e.y_m)).collect();
            for (e, t) in est.iter().zip(&walk.stance_positions_m) {
                let from_start = (e.0 - est[0].0).hypot(e.1 - est[0].1);
                assert!((from_start - t.xy().norm()).abs() < bound, "{method:?}: {e:?} vs {t}");
            }
        }
    }

    #[test]
    fn magnitude_detector_tracks_the_synthetic_walk_too() {
        let walk = foot_walk(&FootWalkSettings::default());
        let mut s = FootSettings::default();
        s.detector.kind = DetectorKind::Magnitude;
        let m = summarize(&track_log(&walk.recording, &s).unwrap());
        assert_eq!(m.steps, 13);
        // Noise-free: discretisation only; the same bound as the 15-state filter with SHOE.
        assert!(m.closure_m < 0.05 && (m.stride_distance_m - walk.path_m).abs() < 12.0 * 0.005, "{m:?}");
    }

    #[test]
    fn bad_input_is_rejected_counted_and_leaves_the_state_unchanged() {
        let walk = foot_walk(&FootWalkSettings::default());
        for (method, _) in methods() {
            let mut t = FootTracker::new(FootSettings { method, ..Default::default() }).unwrap();
            // Up to the middle of the third swing (stand 2 s, two strides of 1 s, stance 0.4 s):
            // the foot is moving.
            let n = walk.recording.samples.iter().position(|s| s.t_s() > 2.0 + 2.0 + 0.3).unwrap();
            for s in &walk.recording.samples[..n] {
                t.update(s).unwrap();
            }
            let before = t.foot_state();
            assert!(!before.in_stance && before.velocity_enu_mps.norm() > 0.5);
            let t0 = before.t_s;
            let a = |t_s: f64, x: f64| Sample::Accel(AccelSample { t_s, accel_mps2: Vector3::new(x, 0.0, 9.8) });
            let g = |t_s: f64, x: f64| Sample::Gyro(GyroSample { t_s, gyro_rps: Vector3::new(x, 0.0, 0.0) });
            assert_eq!(t.update(&a(t0 + 0.0025, f64::NAN)), Err(Rejection::NonFinite));
            assert_eq!(t.update(&g(t0 + 0.0025, f64::INFINITY)), Err(Rejection::NonFinite));
            assert_eq!(t.update(&g(f64::NAN, 0.0)), Err(Rejection::NonFinite));
            assert_eq!(t.update(&a(t0, 0.0)), Err(Rejection::DuplicateTime), "same time as the last accelerometer sample");
            assert_eq!(t.update(&g(t0, 0.0)), Err(Rejection::DuplicateTime), "dt = 0");
            assert_eq!(t.update(&a(t0 - 1.0, 0.0)), Err(Rejection::TimeBackwards));
            assert_eq!(t.update(&g(t0 + 0.02, 0.0)), Err(Rejection::Unpaired), "the last accelerometer sample is 20 ms old");
            assert_eq!(t.update(&g(t0 + 0.0025, 200.0)), Err(Rejection::Magnitude), "deg/s given as rad/s");
            assert_eq!(t.update(&a(t0 + 1.0, 0.0)), Ok(None));
            assert_eq!(t.update(&g(t0 + 1.0, 0.0)), Err(Rejection::Gap));
            let after = t.foot_state();
            assert_eq!(after.rejected, 9);
            assert_eq!(
                (after.position_enu_m, after.velocity_enu_mps, after.device_to_enu, after.steps, after.t_s),
                (before.position_enu_m, before.velocity_enu_mps, before.device_to_enu, before.steps, before.t_s),
                "{method:?}"
            );
            let d = t.foot_diagnostics().rejections;
            assert_eq!((d.non_finite, d.duplicate_time, d.time_backwards, d.gap, d.unpaired, d.magnitude), (3, 2, 1, 1, 1, 1), "{d:?}");
            // After the gap, integration restarts at the next sample.
            assert_eq!(t.update(&a(t0 + 1.0025, 0.0)), Ok(None));
            assert!(t.update(&g(t0 + 1.0025, 0.0)).is_ok());
            assert_eq!(t.foot_state().t_s, t0 + 1.0025);
        }
    }

    #[test]
    fn the_sensor_facts_of_a_log_fill_only_what_the_settings_leave_unknown() {
        use crate::sample::LogKind;
        let lord = FootSettings::default().with_sensor_of(LogKind::LordCsv);
        assert_eq!((lord.gyro_range_rps, lord.gyro_delay_s), (500f64.to_radians(), Some(0.010)));
        let own = FootSettings { gyro_range_rps: 5.0, gyro_delay_s: Some(0.0), ..Default::default() }.with_sensor_of(LogKind::LordCsv);
        assert_eq!((own.gyro_range_rps, own.gyro_delay_s), (5.0, Some(0.0)));
        let other = FootSettings::default().with_sensor_of(LogKind::XioCsv);
        assert_eq!((other.gyro_range_rps, other.gyro_delay_s), (0.0, None));
        let nav = crate::nav::NavSettings::Foot(FootSettings::default()).for_recording(LogKind::LordCsv);
        assert_eq!(nav, crate::nav::NavSettings::Foot(lord));
        let handheld = crate::nav::NavSettings::default();
        assert_eq!(handheld.for_recording(LogKind::LordCsv), handheld);
    }

    #[test]
    fn a_mid_swing_lull_is_not_taken_for_rest() {
        // Swings of 0.9 s; the second one (3.3-4.2 s) made to look still for 30 ms at its middle,
        // where the foot moves at 2.7 m/s with no horizontal acceleration: acceleration of norm g
        // in a fixed direction, no rotation. The SHOE detector calls it stance, as it does at a
        // fast pace on the LORD walks (there 0.3 s into a longer swing, so that it merged with
        // the stance before; here, 0.45 s in, it counts as one more stride).
        let mut walk = foot_walk(&FootWalkSettings { swing_s: 0.9, ..Default::default() });
        let g = 9.806_65;
        let mid = walk.recording.samples.iter().find_map(|s| match s {
            Sample::Accel(a) if a.t_s >= 3.75 => Some(a.accel_mps2.normalize() * g),
            _ => None,
        });
        for s in walk.recording.samples.iter_mut() {
            match s {
                Sample::Accel(a) if (3.735..3.765).contains(&a.t_s) => a.accel_mps2 = mid.unwrap(),
                Sample::Gyro(w) if (3.735..3.765).contains(&w.t_s) => w.gyro_rps = Vector3::zeros(),
                _ => {}
            }
        }
        let run = |s: &FootSettings| {
            let mut t = FootTracker::new(*s).unwrap();
            for smp in &walk.recording.samples {
                let _ = t.update(smp);
            }
            (t.foot_state(), t.foot_diagnostics().zupt_deferred)
        };
        for method in [FootMethod::Eskf, FootMethod::ZuptReset] {
            let (gated, deferred) = run(&FootSettings { method, ..Default::default() });
            let (ungated, none) = run(&FootSettings { method, zupt_max_speed_mps: 100.0, ..Default::default() });
            assert_eq!((gated.steps, ungated.steps), (14, 14), "{method:?}");
            // Zeroed at 2.7 m/s, half-way, the stride loses about half its length.
            assert!(ungated.distance_m < walk.path_m - 0.5, "{method:?}: without the check {ungated:?}");
            // Not zeroed: the distance as without the lull (the 30 ms coast differs from the
            // true motion by millimetres; 12 strides of noise-free data keep 5 mm each).
            assert!((gated.distance_m - walk.path_m).abs() < 0.06, "{method:?}: {gated:?}");
            // The detector window (8 samples) sees 12 still samples as still for 5.
            assert!(deferred >= 3 && none == 0, "{method:?}: {deferred} {none}");
        }
        let bad = [(100.5, 0.04), (0.0, 0.04), (f64::NAN, 0.04), (1.0, -0.1), (1.0, 1.5)];
        for (v, c) in bad {
            assert!(FootSettings { zupt_max_speed_mps: v, zupt_confirm_s: c, ..Default::default() }.validate().is_err(), "{v} {c}");
        }
    }

    #[test]
    fn a_clipped_gyroscope_is_rebuilt_given_its_range() {
        // Ten straight strides whose swing pitches at up to 2.74 rad/s; a ±2 rad/s gyroscope
        // clips it for about 150 ms (59 samples at 400 Hz) of every stride.
        let strides = vec![crate::foot::synthetic_walk::Stride { length_m: 1.2, turn_deg: 0.0 }; 10];
        let mut walk = foot_walk(&FootWalkSettings { strides, ..Default::default() });
        let range = 2.0;
        for s in walk.recording.samples.iter_mut() {
            if let Sample::Gyro(g) = s {
                g.gyro_rps = g.gyro_rps.map(|w| w.clamp(-range, range));
            }
        }
        let rebuilt = track_log(&walk.recording, &FootSettings { gyro_range_rps: range, ..Default::default() }).unwrap();
        let clipped = track_log(&walk.recording, &FootSettings::default()).unwrap();
        let (r, c) = (summarize(&rebuilt), summarize(&clipped));
        assert_eq!((r.steps, c.steps), (11, 11));
        assert!(rebuilt.diagnostics.gyro_rebuilt > 100 && clipped.diagnostics.gyro_rebuilt == 0, "{:?}", rebuilt.diagnostics);
        // Every integrated sample is a point, rebuilt runs included.
        assert_eq!(rebuilt.points.len() as u64, rebuilt.diagnostics.integrated);
        assert!(rebuilt.points.windows(2).all(|p| p[1].t_s > p[0].t_s));
        // The plateau loses pitch in every swing: the attitude tilts between stances and the
        // foot's 3-D path (lift included) comes out long. Rebuilt, it is close to the path from
        // the unclipped rates.
        let truth = summarize(&track_log(&foot_walk(&FootWalkSettings { strides: vec![crate::foot::synthetic_walk::Stride { length_m: 1.2, turn_deg: 0.0 }; 10], ..Default::default() }).recording, &FootSettings::default()).unwrap());
        println!("3-D path: unclipped {:.3} m, clipped {:.3} m, rebuilt {:.3} m", truth.path_m, c.path_m, r.path_m);
        assert!((c.path_m - truth.path_m).abs() > 0.1, "{c:?}");
        assert!((r.path_m - truth.path_m).abs() < 0.3 * (c.path_m - truth.path_m).abs(), "{r:?} {truth:?}");
        assert!(FootSettings { gyro_range_rps: 0.5, ..Default::default() }.validate().is_err());
        assert!(FootSettings { gyro_range_rps: f64::NAN, ..Default::default() }.validate().is_err());
    }

    #[test]
    fn a_delayed_gyroscope_is_paired_with_the_accelerometer_of_its_time() {
        // The gyroscope reports each rate 10 ms (4 samples at 400 Hz) late.
        let walk = foot_walk(&FootWalkSettings::default());
        let mut late = walk.clone();
        let rates: Vec<Vector3<f64>> = walk.recording.samples.iter().filter_map(|s| if let Sample::Gyro(g) = s { Some(g.gyro_rps) } else { None }).collect();
        let mut k = 0;
        for s in late.recording.samples.iter_mut() {
            if let Sample::Gyro(g) = s {
                g.gyro_rps = rates[k.max(4) - 4];
                k += 1;
            }
        }
        let run = |rec: &crate::sample::Recording, d: Option<f64>| summarize(&track_log(rec, &FootSettings { gyro_delay_s: d, ..Default::default() }).unwrap());
        let (truth, unpaired, paired) = (run(&walk.recording, None), run(&late.recording, None), run(&late.recording, Some(0.01)));
        // Resolved with the attitude of 10 ms later, the swing's specific force tilts: the
        // distance walked is off by decimetres (here long, 14.57 against 14.4 m); paired with
        // the accelerometer of its time, by centimetres. The first two gyroscope samples have no
        // accelerometer 10 ms before them: rejected as unpaired.
        assert!((unpaired.stride_distance_m - walk.path_m).abs() > 0.1, "{unpaired:?}");
        assert!((paired.stride_distance_m - walk.path_m).abs() < 0.2 * (unpaired.stride_distance_m - walk.path_m).abs(), "{paired:?} {unpaired:?}");
        assert_eq!((unpaired.rejected, paired.rejected), (0, 2));
        assert!(paired.closure_m < truth.closure_m + 0.02, "{paired:?} {truth:?}");
        for d in [-0.001, 0.051, f64::NAN] {
            assert!(FootSettings { gyro_delay_s: Some(d), ..Default::default() }.validate().is_err(), "{d}");
        }
    }

    #[test]
    fn erosion_delays_the_filter_but_counts_the_same_stances() {
        let walk = crate::foot::synthetic_walk::foot_walk(&crate::foot::synthetic_walk::FootWalkSettings::default());
        let plain = track_log(&walk.recording, &FootSettings::default()).unwrap();
        let eroded = track_log(&walk.recording, &FootSettings { zupt_erosion_samples: 8, ..Default::default() }).unwrap();
        assert_eq!(eroded.state.steps, plain.state.steps);
        // Eight samples are still in the delay line at the end.
        assert_eq!(plain.points.len() - eroded.points.len(), 8);
        let (a, b) = (plain.points.last().unwrap().position_enu_m, eroded.points.last().unwrap().position_enu_m);
        assert!((a - b).norm() < 0.05 * plain.state.distance_m, "{a} {b}");
        assert!(FootSettings { zupt_erosion_samples: 17, ..Default::default() }.validate().is_err());
    }

    #[test]
    fn no_usable_samples_give_an_empty_result() {
        let r = track_log(&crate::sample::Recording::default(), &FootSettings::default()).unwrap();
        let m = summarize(&r);
        assert_eq!((m.steps, m.closure_m, m.path_m), (0, 0.0, 0.0));
        assert!(r.points.is_empty());
    }
}
