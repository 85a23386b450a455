//! Foot-mounted pedestrian dead reckoning: an IMU on the shoe, integrated between zero-velocity
//! (stance) phases.
//!
//! * [`detector`]: stance detection (SHOE / GLRT, or the thesis's magnitude detector);
//! * [`strapdown`]: the thesis method: strapdown in motion, velocity reset in stance
//!   (optionally with the x-io linear velocity drift removal);
//! * [`eskf`]: a zero-velocity-aided 15-state error-state Kalman filter (OpenShoe design) that
//!   also corrects attitude and sensor biases, with optional RTS smoothing for whole logs;
//! * [`FootTracker`]: the streaming tracker (sample in → state, stance events, trajectory out);
//! * [`offline`]: whole logs ([`track_log`]) with the loop-closure metrics;
//! * [`synthetic`]: a generated stride walk with exact truth.
//!
//! Frames: the IMU's own frame (whatever the logger uses) and ENU with an arbitrary yaw: without
//! a magnetometer the initial heading is unknown, so the first attitude only levels the IMU
//! (minimal rotation from the mean specific force to up). Positions start at the origin.
//!
//! ```
//! use inertial_nav::foot::{synthetic, track_log, FootSettings, FootTracker};
//! let walk = synthetic::foot_walk(&synthetic::FootWalkSettings::default());
//! // Streaming: one sample at a time, stance events out.
//! let mut tracker = FootTracker::new(FootSettings::default());
//! for s in &walk.recording.samples {
//!     let _event = tracker.update(s);
//! }
//! assert_eq!(tracker.state().steps, 13); // 12 strides and the initial stance
//! // Whole log: loop closure and path length.
//! let r = track_log(&walk.recording, &FootSettings::default());
//! assert!(r.summary.closure_m < 0.05 && (r.summary.path_m - walk.path_m).abs() < 0.05);
//! ```

pub mod detector;
pub mod eskf;
pub mod offline;
pub mod strapdown;
pub mod synthetic;

pub use detector::{DetectorKind, ZuptDetector, ZuptSettings};
pub use eskf::{Eskf, EskfSettings};
pub use offline::{track_log, FootResult, FootSummary};
pub use strapdown::{ResetStrapdown, StrapdownSettings};

use crate::position::{Trajectory, TrajectoryPoint};
use crate::sample::Sample;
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
    /// Smooth the filter run backwards (RTS) in [`track_log`] ([`FootMethod::Eskf`] only; the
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
    /// sample by sample. Default 0.25.
    pub min_swing_s: f64,
    /// Capacity of the stance trajectory, points (one per stance phase). Default 100 000.
    pub trajectory_capacity: usize,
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
            min_swing_s: 0.25,
            trajectory_capacity: 100_000,
        }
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
    /// Samples with a NaN or infinite value or time.
    pub rejected_non_finite: u64,
    /// Samples whose time is not after the previous one of the same sensor (dt ≤ 0).
    pub rejected_dt: u64,
    /// IMU samples after a gap longer than `max_dt_s` (integration restarts after them).
    pub rejected_gap: u64,
    /// Gyroscope samples without an accelerometer sample within `max_pair_dt_s`.
    pub rejected_unpaired: u64,
}

impl FootDiagnostics {
    /// All rejections.
    pub fn rejected(&self) -> u64 {
        self.rejected_non_finite + self.rejected_dt + self.rejected_gap + self.rejected_unpaired
    }
}

/// Why a sample was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FootRejected {
    /// A value or the time stamp was NaN or infinite.
    #[error("non-finite value")]
    NonFinite,
    /// The time stamp did not advance (dt ≤ 0).
    #[error("time did not advance")]
    Dt,
    /// The interval since the previous IMU sample exceeds `max_dt_s`.
    #[error("gap in the IMU stream")]
    Gap,
    /// No accelerometer sample close enough in time to the gyroscope sample.
    #[error("gyroscope sample without a matching accelerometer sample")]
    Unpaired,
}

#[derive(Debug, Clone, PartialEq)]
enum Engine {
    Reset(ResetStrapdown),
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
    accel: Option<(f64, Vector3<f64>)>,
    imu_t_s: Option<f64>,
    t_s: f64,
    in_stance: bool,
    stance_s: f64,
    phase_stance: bool,
    motion_s: f64,
    motion_start_t_s: f64,
    steps: u64,
    distance_m: f64,
    stance_position_m: Vector3<f64>,
    trajectory: Trajectory,
    diagnostics: FootDiagnostics,
}

impl FootTracker {
    /// A tracker at the origin; the attitude is set at the first detected stance.
    pub fn new(settings: FootSettings) -> Self {
        Self {
            settings,
            detector: ZuptDetector::new(settings.detector),
            engine: Self::engine(&settings, UnitQuaternion::identity()),
            started: false,
            accel: None,
            imu_t_s: None,
            t_s: f64::NAN,
            in_stance: false,
            stance_s: 0.0,
            phase_stance: false,
            motion_s: 0.0,
            motion_start_t_s: f64::NAN,
            steps: 0,
            distance_m: 0.0,
            stance_position_m: Vector3::zeros(),
            trajectory: Trajectory::with_capacity(settings.trajectory_capacity),
            diagnostics: FootDiagnostics::default(),
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &FootSettings {
        &self.settings
    }

    /// Feeds one sample. Returns the stance transition it caused, if any. A rejected sample
    /// leaves the state unchanged apart from the rejection counters (and, for a gap, the time
    /// from which integration restarts).
    pub fn update(&mut self, sample: &Sample) -> Result<Option<FootEvent>, FootRejected> {
        let r = self.update_inner(sample);
        match r {
            Err(FootRejected::NonFinite) => self.diagnostics.rejected_non_finite += 1,
            Err(FootRejected::Dt) => self.diagnostics.rejected_dt += 1,
            Err(FootRejected::Gap) => self.diagnostics.rejected_gap += 1,
            Err(FootRejected::Unpaired) => self.diagnostics.rejected_unpaired += 1,
            Ok(_) => {}
        }
        r
    }

    fn update_inner(&mut self, sample: &Sample) -> Result<Option<FootEvent>, FootRejected> {
        let t = sample.t_s();
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !t.is_finite() {
            return Err(FootRejected::NonFinite);
        }
        match sample {
            Sample::Accel(a) => {
                if !finite(&a.accel_mps2) {
                    return Err(FootRejected::NonFinite);
                }
                if self.accel.is_some_and(|(t0, _)| t <= t0) {
                    return Err(FootRejected::Dt);
                }
                self.accel = Some((t, a.accel_mps2));
                Ok(None)
            }
            Sample::Gyro(g) => {
                if !finite(&g.gyro_rps) {
                    return Err(FootRejected::NonFinite);
                }
                let Some((ta, accel)) = self.accel.filter(|(ta, _)| (t - ta).abs() <= self.settings.max_pair_dt_s)
                else {
                    return Err(FootRejected::Unpaired);
                };
                let _ = ta;
                let Some(t0) = self.imu_t_s else {
                    // First IMU sample: it only starts the clock.
                    self.imu_t_s = Some(t);
                    return Ok(None);
                };
                let dt = t - t0;
                if dt <= 0.0 {
                    return Err(FootRejected::Dt);
                }
                if dt > self.settings.max_dt_s {
                    self.imu_t_s = Some(t);
                    return Err(FootRejected::Gap);
                }
                self.imu_t_s = Some(t);
                Ok(self.imu_step(t, &accel, &g.gyro_rps, dt))
            }
            Sample::Mag(_) | Sample::Orientation(_) | Sample::Landmark(_) => Ok(None),
        }
    }

    fn imu_step(&mut self, t: f64, accel: &Vector3<f64>, gyro: &Vector3<f64>, dt: f64) -> Option<FootEvent> {
        let stance = self.detector.update(accel, gyro);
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
                Engine::Reset(r) => *r = ResetStrapdown::new(self.settings.strapdown, q0),
                Engine::Eskf(f) => **f = Eskf::new(self.settings.eskf, q0),
            }
            self.started = true;
        }
        self.stance_s = if stance { self.stance_s + dt } else { 0.0 };
        let standing = self.stance_s >= self.settings.eskf.zaru_min_stance_s;
        match &mut self.engine {
            Engine::Reset(r) => r.step(accel, gyro, dt, stance),
            Engine::Eskf(f) => {
                f.propagate(accel, gyro, dt);
                if stance {
                    f.zero_velocity_update(gyro, standing);
                }
            }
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
                let stride_m = if self.steps > 1 { (p - self.stance_position_m).xy().norm() } else { 0.0 };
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
            FootMethod::ZuptReset => Engine::Reset(ResetStrapdown::new(settings.strapdown, q0)),
            FootMethod::Eskf => Engine::Eskf(Box::new(Eskf::new(settings.eskf, q0))),
        }
    }

    fn position_m(&self) -> Vector3<f64> {
        match &self.engine {
            Engine::Reset(r) => r.position_m(),
            Engine::Eskf(f) => f.nominal().position_m,
        }
    }

    /// Current state.
    pub fn state(&self) -> FootState {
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
            rejected: self.diagnostics.rejected(),
        }
    }

    /// Diagnostics counters.
    pub fn diagnostics(&self) -> &FootDiagnostics {
        &self.diagnostics
    }

    /// The stance detector (its last statistic, for plots).
    pub fn detector(&self) -> &ZuptDetector {
        &self.detector
    }

    /// The Kalman filter, when the method is [`FootMethod::Eskf`] and it has started.
    pub fn eskf(&self) -> Option<&Eskf> {
        match &self.engine {
            Engine::Eskf(f) if self.started => Some(f),
            _ => None,
        }
    }

    /// Stance positions: one point per stance phase (horizontal, ENU).
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
}

#[cfg(test)]
mod tests {
    use super::synthetic::{foot_walk, FootWalkSettings};
    use super::*;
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
            let r = track_log(&walk.recording, &s);
            let m = &r.summary;
            // Noise-free sensors: what is left is discretisation (400 Hz rectangular
            // integration), millimetres over 14.4 m (4 mm per stride, mostly vertical). The
            // 15-state filter explains part of those residuals as sensor biases, which then tilt
            // later strides: a few centimetres (0.3 % of the path; 9-state and reset stay < 1 cm).
            let bound = if method == FootMethod::Eskf && s.eskf.estimate_biases { 0.05 } else { 0.01 };
            assert!(m.closure_m < bound, "{method:?} {smooth}: closure {}", m.closure_m);
            assert_eq!(m.steps, 13, "{method:?}: 12 strides and the initial stance");
            assert_eq!(r.diagnostics.rejected(), 0);
            let strides: Vec<f64> =
                r.events.iter().filter(|e| e.kind == FootEventKind::StanceStart).skip(1).map(|e| e.stride_m).collect();
            assert_eq!(strides.len(), 12);
            assert!(strides.iter().all(|l| (l - 1.2).abs() < 0.005), "{method:?}: {strides:?}");
            assert!((m.stride_distance_m - walk.path_m).abs() < 12.0 * 0.005, "{method:?}: {}", m.stride_distance_m);
            assert!((m.path_m - walk.path_m).abs() < 0.05, "{method:?} {smooth}: path {}", m.path_m);
            // The square's shape: the stance positions are the truth rotated by the unknown
            // initial yaw (the first attitude only levels the IMU). Compare distances from the start.
            let est: Vec<Vector3<f64>> =
                r.events.iter().filter(|e| e.kind == FootEventKind::StanceStart).map(|e| e.position_enu_m).collect();
            for (e, t) in est.iter().zip(&walk.stance_positions_m) {
                assert!(((e - est[0]).xy().norm() - t.xy().norm()).abs() < bound, "{method:?}: {e} vs {t}");
            }
        }
    }

    #[test]
    fn magnitude_detector_tracks_the_synthetic_walk_too() {
        let walk = foot_walk(&FootWalkSettings::default());
        let mut s = FootSettings::default();
        s.detector.kind = DetectorKind::Magnitude;
        let m = track_log(&walk.recording, &s).summary;
        assert_eq!(m.steps, 13);
        // Noise-free: discretisation only; the same bound as the 15-state filter with SHOE.
        assert!(m.closure_m < 0.05 && (m.stride_distance_m - walk.path_m).abs() < 12.0 * 0.005, "{m:?}");
    }

    #[test]
    fn bad_input_is_rejected_counted_and_leaves_the_state_unchanged() {
        let walk = foot_walk(&FootWalkSettings::default());
        for (method, _) in methods() {
            let mut t = FootTracker::new(FootSettings { method, ..Default::default() });
            // Up to the middle of the third swing (stand 2 s, two strides of 1 s, stance 0.4 s):
            // the foot is moving.
            let n = walk.recording.samples.iter().position(|s| s.t_s() > 2.0 + 2.0 + 0.3).unwrap();
            for s in &walk.recording.samples[..n] {
                t.update(s).unwrap();
            }
            let before = t.state();
            assert!(!before.in_stance && before.velocity_enu_mps.norm() > 0.5);
            let t0 = before.t_s;
            let a = |t_s: f64, x: f64| Sample::Accel(AccelSample { t_s, accel_mps2: Vector3::new(x, 0.0, 9.8) });
            let g = |t_s: f64, x: f64| Sample::Gyro(GyroSample { t_s, gyro_rps: Vector3::new(x, 0.0, 0.0) });
            assert_eq!(t.update(&a(t0 + 0.0025, f64::NAN)), Err(FootRejected::NonFinite));
            assert_eq!(t.update(&g(t0 + 0.0025, f64::INFINITY)), Err(FootRejected::NonFinite));
            assert_eq!(t.update(&g(f64::NAN, 0.0)), Err(FootRejected::NonFinite));
            assert_eq!(t.update(&a(t0, 0.0)), Err(FootRejected::Dt), "same time as the last accelerometer sample");
            assert_eq!(t.update(&g(t0, 0.0)), Err(FootRejected::Dt), "dt = 0");
            assert_eq!(t.update(&a(t0 - 1.0, 0.0)), Err(FootRejected::Dt));
            assert_eq!(t.update(&g(t0 + 0.02, 0.0)), Err(FootRejected::Unpaired), "the last accelerometer sample is 20 ms old");
            assert_eq!(t.update(&a(t0 + 1.0, 0.0)), Ok(None));
            assert_eq!(t.update(&g(t0 + 1.0, 0.0)), Err(FootRejected::Gap));
            let after = t.state();
            assert_eq!(after.rejected, 8);
            assert_eq!(
                (after.position_enu_m, after.velocity_enu_mps, after.device_to_enu, after.steps, after.t_s),
                (before.position_enu_m, before.velocity_enu_mps, before.device_to_enu, before.steps, before.t_s),
                "{method:?}"
            );
            let d = t.diagnostics();
            assert_eq!((d.rejected_non_finite, d.rejected_dt, d.rejected_gap, d.rejected_unpaired), (3, 3, 1, 1), "{d:?}");
            // After the gap, integration restarts at the next sample.
            assert_eq!(t.update(&a(t0 + 1.0025, 0.0)), Ok(None));
            assert!(t.update(&g(t0 + 1.0025, 0.0)).is_ok());
            assert_eq!(t.state().t_s, t0 + 1.0025);
        }
    }

    #[test]
    fn no_usable_samples_give_an_empty_result() {
        let r = track_log(&crate::sample::Recording::default(), &FootSettings::default());
        assert_eq!((r.summary.steps, r.summary.closure_m, r.summary.path_m), (0, 0.0, 0.0));
        assert!(r.points.is_empty());
    }
}
