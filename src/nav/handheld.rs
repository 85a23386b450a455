//! The handheld method: phone in the hand, a pocket or a bag; samples in, steps, state and
//! trajectory out.
//!
//! signal → attitude (Madgwick, stepped by each gyroscope sample with the latest accelerometer and
//! magnetometer) → steps (accelerometer magnitude peaks) → stride (step length) → heading (mean
//! attitude heading over the step) → position (Rho-Theta in ENU). Each stage is its own module
//! with its own settings; this module only routes samples and keeps state. Per-sample work is
//! constant time and allocation-free; the trajectory has a fixed capacity. Sample validity is
//! decided by [`crate::hygiene`] (through the attitude stepper, which sees every sample first).

use super::{MotionMode, NavDiagnostics, NavEvent, NavState, Navigate, StepEvent};
use crate::attitude::stepper::AttitudeStepper;
use crate::hygiene::Rejection;
use crate::settings::SettingsError;
use crate::attitude::{Gating, GatingSettings, Madgwick, MadgwickSettings};
use crate::heading::{HeadingSettings, StepHeading};
use crate::position::{RhoTheta, Trajectory, TrajectoryPoint};
use crate::sample::Sample;
use crate::steps::{CarryClassifier, CarrySettings, StepDetector, StepDetectorSettings, StepMethod, WindowedStepDetector, WindowedStepSettings};
use crate::stride::{StepLength, Stride, StrideSettings};
use serde::Serialize;

/// Where the step heading comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HeadingSource {
    /// The project's attitude filter.
    #[default]
    Filter,
    /// The device's own orientation records (Android rotation vector, W3C
    /// `deviceorientationabsolute`): a reference to compare the filter with.
    Device,
}

/// Settings of the handheld method, one struct per stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HandheldSettings {
    /// Attitude filter.
    pub attitude: MadgwickSettings,
    /// Which attitude corrections to trust per sample (accelerometer near g, undisturbed field).
    pub gating: GatingSettings,
    /// Step detector (thesis), used when `step_method` is [`StepMethod::Thesis`].
    pub steps: StepDetectorSettings,
    /// Which step detector runs. Default [`StepMethod::Auto`].
    pub step_method: StepMethod,
    /// Windowed step detector, used when `step_method` is [`StepMethod::Windowed`] or
    /// [`StepMethod::Auto`].
    pub windowed_steps: WindowedStepSettings,
    /// Carrying-position recogniser, run when `step_method` is [`StepMethod::Auto`].
    pub carry: CarrySettings,
    /// Step length (model and its settings). Default: fixed 0.7 m.
    pub stride: StrideSettings,
    /// Step heading.
    pub heading: HeadingSettings,
    /// Source of the heading. Default [`HeadingSource::Filter`].
    pub heading_source: HeadingSource,
    /// Orientation samples (W3C `deviceorientationabsolute`, a log's `AHRS` records) are the
    /// attitude filter's heading reference while the stream has no magnetometer (see
    /// [`crate::attitude::stepper::AttitudeStepper::with_orientation_reference`]): the browser's
    /// way to an absolute heading. Default true; a stream with a magnetometer is unaffected
    /// from its first magnetometer sample on.
    pub orientation_reference: bool,
    /// Trajectory capacity, points (one per step plus the start). Default 100 000 (≈ 14 h of walking). Beyond it the older part is
    /// decimated by distance ([`crate::position::Trajectory`]), the recent quarter kept whole.
    pub trajectory_capacity: usize,
}

impl Default for HandheldSettings {
    fn default() -> Self {
        Self {
            attitude: MadgwickSettings::default(),
            gating: GatingSettings::default(),
            steps: StepDetectorSettings::default(),
            step_method: StepMethod::default(),
            windowed_steps: WindowedStepSettings::default(),
            carry: CarrySettings::default(),
            stride: StrideSettings::default(),
            heading: HeadingSettings::default(),
            heading_source: HeadingSource::Filter,
            orientation_reference: true,
            trajectory_capacity: 100_000,
        }
    }
}

impl HandheldSettings {
    /// The pipeline on the gyroscope's heading alone: the Madgwick IMU filter with its yaw set
    /// once from the magnetometer (or the absolute orientation) at the start
    /// ([`InitialAttitude::MagneticYaw`](crate::attitude::madgwick::InitialAttitude)). Its heading
    /// error is then an offset that stays nearly constant over a walk, which a floor plan
    /// measures once: the map-aided method's default motion model (`docs/map.md`). Without a
    /// plan it drifts as the gyroscope does (method `gyro`).
    pub fn gyro_heading() -> Self {
        Self::default().with_gyro_heading()
    }

    /// These settings on the gyroscope's heading, as [`Self::gyro_heading`]: the attitude's
    /// variant and first attitude set, everything else kept (method `gyro` with other options).
    pub fn with_gyro_heading(mut self) -> Self {
        self.attitude.variant = crate::attitude::MadgwickVariant::Imu;
        self.attitude.initial = crate::attitude::madgwick::InitialAttitude::MagneticYaw;
        self
    }

    /// The attitude stage these settings describe: the filter, its gate, and the absolute
    /// orientation as the heading reference where set.
    pub fn attitude_stepper(&self) -> AttitudeStepper {
        AttitudeStepper::with_gating(Madgwick::new(self.attitude), self.gating).with_orientation_reference(self.orientation_reference)
    }

    /// Checks every stage's settings (the one place their rules live).
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.attitude.validate().map_err(|e| e.within("attitude"))?;
        self.gating.validate().map_err(|e| e.within("gating"))?;
        self.steps.validate().map_err(|e| e.within("steps"))?;
        self.windowed_steps.validate().map_err(|e| e.within("windowed_steps"))?;
        self.carry.validate().map_err(|e| e.within("carry"))?;
        self.stride.validate().map_err(|e| e.within("stride"))?;
        self.heading.validate().map_err(|e| e.within("heading"))?;
        super::validate_capacity(self.trajectory_capacity)
    }
}

/// The handheld method, streaming.
#[derive(Debug, Clone)]
pub struct HandheldPdr {
    settings: HandheldSettings,
    attitude: AttitudeStepper,
    detector: StepDetector,
    windowed: Option<WindowedStepDetector>,
    carry: Option<CarryClassifier>,
    stride: Stride,
    heading: StepHeading,
    position: RhoTheta,
    trajectory: Trajectory,
    t_s: f64,
    steps: u64,
    last_step: Option<StepEvent>,
}

impl HandheldPdr {
    /// A handheld navigator at the origin; settings outside their rules are refused.
    pub fn new(settings: HandheldSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            attitude: settings.attitude_stepper(),
            detector: StepDetector::new(settings.steps),
            windowed: match settings.step_method {
                StepMethod::Windowed | StepMethod::Auto => Some(WindowedStepDetector::new(settings.windowed_steps)),
                StepMethod::Thesis => None,
            },
            carry: match settings.step_method {
                StepMethod::Auto => Some(CarryClassifier::new(settings.carry)?),
                StepMethod::Thesis | StepMethod::Windowed => None,
            },
            stride: Stride::new(&settings.stride)?,
            heading: StepHeading::new(settings.heading),
            position: RhoTheta::new(0.0, 0.0),
            trajectory: Trajectory::with_capacity(settings.trajectory_capacity),
            t_s: f64::NAN,
            steps: 0,
            last_step: None,
        })
    }

    /// Settings in use.
    pub fn settings(&self) -> &HandheldSettings {
        &self.settings
    }

    fn push_step(&mut self, sample: &Sample) -> Result<Option<StepEvent>, Rejection> {
        // The attitude stage checks every sample ([`crate::hygiene`]), counts rejections and
        // keeps the latest accelerometer and magnetometer readings; a gyroscope sample steps it.
        let update = self.attitude.push(sample).map_err(|r| r.reason)?;
        let t = sample.t_s();
        match sample {
            Sample::Accel(a) => {
                self.start_at(t);
                self.t_s = t;
                // The stride model sees the vertical linear acceleration once an attitude exists.
                let filter = self.attitude.filter();
                if filter.is_initialised() {
                    let up = filter.linear_accel_enu(&a.accel_mps2, self.settings.stride.gravity_mps2).z;
                    self.stride.update(t, up);
                }
                let step = match (&mut self.windowed, &mut self.carry) {
                    (Some(w), None) => w.update(t, &a.accel_mps2),
                    (None, _) => self.detector.update(t, a.accel_mps2.norm()),
                    (Some(w), Some(carry)) => {
                        // Both detectors run, so that the one switched to is already warm.
                        carry.update(t, &a.accel_mps2);
                        let windowed = w.update(t, &a.accel_mps2);
                        let thesis = self.detector.update(t, a.accel_mps2.norm());
                        match carry.position().map_or(StepMethod::Thesis, StepMethod::for_position) {
                            StepMethod::Windowed => windowed,
                            _ => thesis,
                        }
                    }
                };
                if let Some(step) = step {
                    return Ok(Some(self.complete_step(step.t_s)));
                }
            }
            Sample::Gyro(_) => {
                if update.is_some() && self.settings.heading_source == HeadingSource::Filter {
                    self.heading.update(self.attitude.filter().heading_rad());
                }
                if self.attitude.accel_mps2().is_some() {
                    self.t_s = self.t_s.max(t);
                }
            }
            Sample::Orientation(o) => {
                if self.settings.heading_source == HeadingSource::Device {
                    self.heading.update(crate::attitude::madgwick::forward_heading_rad(&o.device_to_enu));
                }
            }
            Sample::Mag(_) | Sample::Landmark(_) | Sample::Pressure(_) => {}
        }
        Ok(None)
    }

    fn start_at(&mut self, t_s: f64) {
        if self.trajectory.is_empty() {
            let (x_m, y_m) = self.position.position_m();
            self.trajectory.push(TrajectoryPoint { t_s, x_m, y_m });
        }
    }

    fn complete_step(&mut self, t_s: f64) -> StepEvent {
        let length_m = self.stride.step_length_m(t_s);
        let heading_rad = self.heading.finish_step();
        self.position.step(length_m, heading_rad);
        let (x_m, y_m) = self.position.position_m();
        self.steps += 1;
        self.trajectory.push(TrajectoryPoint { t_s, x_m, y_m });
        let ev = StepEvent { t_s, index: self.steps, length_m, heading_rad, x_m, y_m };
        self.last_step = Some(ev);
        ev
    }

    /// The last step, if any.
    pub fn last_step(&self) -> Option<&StepEvent> {
        self.last_step.as_ref()
    }

    /// The attitude filter (for diagnostics).
    pub fn attitude(&self) -> &Madgwick {
        self.attitude.filter()
    }

    /// The attitude gate (for diagnostics).
    pub fn gating(&self) -> &Gating {
        self.attitude.gating()
    }

    /// The step-length model (for diagnostics).
    pub fn stride(&self) -> &Stride {
        &self.stride
    }

    /// The thesis step detector (for diagnostics; idle when `step_method` is windowed).
    pub fn step_detector(&self) -> &StepDetector {
        &self.detector
    }

    /// The windowed step detector, when `step_method` selects it (for diagnostics).
    pub fn windowed_step_detector(&self) -> Option<&WindowedStepDetector> {
        self.windowed.as_ref()
    }

    /// The carrying-position recogniser, when `step_method` is [`StepMethod::Auto`].
    pub fn carry_classifier(&self) -> Option<&CarryClassifier> {
        self.carry.as_ref()
    }

    /// The attitude stepper (update and rejection counters).
    pub fn attitude_stepper(&self) -> &AttitudeStepper {
        &self.attitude
    }
}

impl Navigate for HandheldPdr {
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        Ok(self.push_step(sample)?.map(NavEvent::Step))
    }

    fn state(&self) -> NavState {
        let (x_m, y_m) = self.position.position_m();
        NavState {
            t_s: self.t_s,
            steps: self.steps,
            distance_m: self.position.distance_m(),
            x_m,
            y_m,
            heading_deg: self.attitude.filter().heading_rad().to_degrees(),
            rejected: self.attitude.counts().total(),
            last_step_length_m: self.last_step.map_or(0.0, |s| s.length_m),
            motion_mode: MotionMode::Handheld,
            carry_position: self.carry.as_ref().and_then(CarryClassifier::position),
            floor: 0,
            height_m: None,
            height_sd_m: None,
        }
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    fn diagnostics(&self) -> NavDiagnostics {
        NavDiagnostics { method: "handheld", updates: self.attitude.updates(), rejections: *self.attitude.counts() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{AccelSample, GyroSample};
    use nalgebra::Vector3;

    #[test]
    fn rejected_samples_leave_state_unchanged() {
        let mut p = HandheldPdr::new(HandheldSettings::default()).unwrap();
        let a = |t: f64, z: f64| Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.0, 0.0, z) });
        let g = |t: f64, z: f64| Sample::Gyro(GyroSample { t_s: t, gyro_rps: Vector3::new(0.0, 0.0, z) });
        p.push(&a(0.0, 9.81)).unwrap();
        p.push(&g(0.0, 0.0)).unwrap();
        p.push(&g(0.01, 0.0)).unwrap();
        let before = p.state();
        let q = p.attitude().quaternion_nwu();
        assert!(p.push(&a(0.02, f64::NAN)).is_err());
        assert!(p.push(&g(0.005, 0.0)).is_err());
        assert!(p.push(&g(f64::INFINITY, 0.0)).is_err());
        assert!(p.push(&g(0.02, f64::NAN)).is_err());
        let after = p.state();
        assert_eq!(after.rejected, 4);
        assert_eq!((after.x_m, after.y_m, after.steps), (before.x_m, before.y_m, before.steps));
        assert_eq!(p.attitude().quaternion_nwu(), q);
    }
}

#[cfg(test)]
mod step_selection_tests {
    use super::*;
    use crate::steps::StepMethod;
    use crate::nav::{NavSettings, Replay};

    #[test]
    fn pipeline_default_is_auto_and_every_detector_counts_the_synthetic_walk() {
        let settings = HandheldSettings::default();
        assert_eq!(settings.step_method, StepMethod::Auto);
        let walk = crate::synthetic::default_walk();
        for m in StepMethod::ALL {
            let replay = Replay::run(&walk.recording, &NavSettings::Handheld(HandheldSettings { step_method: m, ..settings })).unwrap();
            let n = replay.summary().steps;
            let h = replay.navigator.handheld().unwrap();
            assert_eq!(h.windowed_step_detector().is_some(), m != StepMethod::Thesis);
            assert_eq!(h.carry_classifier().is_some(), m == StepMethod::Auto);
            // The synthetic phone is held flat in front: the hand, reported in the state.
            let carried = replay.navigator.state().carry_position;
            assert_eq!(carried, (m == StepMethod::Auto).then_some(crate::steps::CarryPosition::Hand), "{}", m.name());
            assert_eq!(replay.state_at(replay.end_t_s).carry_position, carried);
            // Start-up (first stats window) and the last step's look-ahead may cost a step each.
            assert!(n.abs_diff(walk.true_steps) <= 2, "{}: {n} vs {}", m.name(), walk.true_steps);
        }
        assert_eq!("Windowed".parse::<StepMethod>(), Ok(StepMethod::Windowed));
        assert_eq!("auto".parse::<StepMethod>(), Ok(StepMethod::Auto));
        assert!("magic".parse::<StepMethod>().is_err());
    }
}

#[cfg(test)]
mod stride_tests {
    use super::*;
    use crate::stride::{PendulumSettings, StrideModel, StrideSettings, WeinbergSettings};
    use crate::nav::{NavSettings, Replay};
    use crate::synthetic;
    use std::f64::consts::PI;

    fn median_step_m(model: StrideModel) -> f64 {
        let walk = synthetic::default_walk();
        let settings = HandheldSettings { stride: StrideSettings::with_model(model), ..HandheldSettings::default() };
        let r = Replay::run(&walk.recording, &NavSettings::Handheld(settings)).unwrap();
        let mut l: Vec<f64> = r.steps.iter().map(|e| e.length_m).collect();
        l.sort_by(f64::total_cmp);
        l[l.len() / 2]
    }

    #[test]
    fn pipeline_feeds_the_true_vertical_bounce() {
        // The synthetic walk bounces by a = A·sin(ωt) vertically (A = 2.5 m/s², f = 1.8 Hz) with the
        // phone pitched 30° and swaying: h = 2A/ω². Recovering the pendulum length end to end
        // checks gravity removal with the Madgwick attitude and the ENU vertical axis. Bound: 3 %
        // (attitude tilt errors of a degree or two leak horizontal surge into the vertical, plus
        // the 1.3 % sampling bound of the unit test).
        let s = synthetic::SyntheticSettings::default();
        let w = 2.0 * PI * s.step_frequency_hz;
        let h = 2.0 * s.bounce_mps2 / (w * w);
        let l = PendulumSettings::default().leg_length_m;
        let want = 2.0 * (2.0 * l * h - h * h).sqrt();
        let got = median_step_m(StrideModel::Pendulum);
        assert!((got - want).abs() < 0.03 * want, "pendulum {got} vs {want}");
        // Weinberg: range 2A, smoothed by the 5-sample average at 100 Hz (−0.5 %).
        let want = WeinbergSettings::default().k * (2.0 * s.bounce_mps2).powf(0.25);
        let got = median_step_m(StrideModel::Weinberg);
        assert!((got - want).abs() < 0.03 * want, "weinberg {got} vs {want}");
    }
}

#[cfg(test)]
mod attitude_tests {
    use super::*;
    use crate::attitude::AttitudeReplay;

    #[test]
    fn matches_the_pipeline_attitude_bit_for_bit_on_the_synthetic_walk() {
        let walk = crate::synthetic::default_walk();
        let settings = HandheldSettings::default();
        let mut p = HandheldPdr::new(settings).unwrap();
        for s in &walk.recording.samples {
            let _ = p.push(s);
        }
        // The pipeline's stepper, gate included (the walk's bounce takes the accelerometer past
        // the gate's tolerance at each step's peak).
        let mut replay = AttitudeReplay::with_stepper(&walk.recording, settings.attitude_stepper());
        let n = replay.by_ref().filter(|r| r.is_ok()).count() as u64;
        let f = replay.stepper().filter();
        assert!(n > 1000);
        assert_eq!(n, p.attitude().diagnostics().updates);
        assert_eq!(f.quaternion_nwu(), p.attitude().quaternion_nwu());
        assert_eq!(f.diagnostics(), p.attitude().diagnostics());
    }

}
