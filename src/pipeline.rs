//! The navigation pipeline: samples in, state and trajectory out.
//!
//! signal → attitude (Madgwick, stepped by each gyroscope sample with the latest accelerometer and
//! magnetometer) → steps (accelerometer magnitude peaks) → stride (step length) → heading (mean
//! attitude heading over the step) → position (Rho-Theta in ENU). Each stage is its own module
//! with its own settings; the pipeline only routes samples and keeps state. Per-sample work is
//! constant time and allocation-free; the trajectory has a fixed capacity.

use crate::attitude::replay::{AttitudeRejection, AttitudeStepper};
use crate::attitude::{Gating, GatingSettings, Madgwick, MadgwickSettings};
use crate::heading::{HeadingSettings, StepHeading};
use crate::position::{RhoTheta, Trajectory, TrajectoryPoint};
use crate::sample::{Recording, Sample};
use crate::steps::{StepDetector, StepDetectorSettings, StepMethod, WindowedStepDetector, WindowedStepSettings};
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

/// Settings of the whole pipeline, one struct per stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PipelineSettings {
    /// Attitude filter.
    pub attitude: MadgwickSettings,
    /// Which attitude corrections to trust per sample (accelerometer near g, undisturbed field).
    pub gating: GatingSettings,
    /// Step detector (thesis), used when `step_method` is [`StepMethod::Thesis`].
    pub steps: StepDetectorSettings,
    /// Which step detector runs. Default [`StepMethod::Thesis`].
    pub step_method: StepMethod,
    /// Windowed step detector, used when `step_method` is [`StepMethod::Windowed`].
    pub windowed_steps: WindowedStepSettings,
    /// Step length (model and its settings). Default: fixed 0.7 m.
    pub stride: StrideSettings,
    /// Step heading.
    pub heading: HeadingSettings,
    /// Source of the heading. Default [`HeadingSource::Filter`].
    pub heading_source: HeadingSource,
    /// Trajectory capacity, points (one per step plus the start). Default 100 000 (≈ 14 h of walking).
    pub trajectory_capacity: usize,
}

impl Default for PipelineSettings {
    fn default() -> Self {
        Self {
            attitude: MadgwickSettings::default(),
            gating: GatingSettings::default(),
            steps: StepDetectorSettings::default(),
            step_method: StepMethod::default(),
            windowed_steps: WindowedStepSettings::default(),
            stride: StrideSettings::default(),
            heading: HeadingSettings::default(),
            heading_source: HeadingSource::Filter,
            trajectory_capacity: 100_000,
        }
    }
}

/// A step as the pipeline reports it.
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

/// Snapshot of the pipeline state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PipelineState {
    /// Time of the last accepted sample, s (NaN before any).
    pub t_s: f64,
    /// Steps detected.
    pub steps: u64,
    /// Distance walked, m.
    pub distance_m: f64,
    /// Position, east, m.
    pub x_m: f64,
    /// Position, north, m.
    pub y_m: f64,
    /// Current attitude heading, degrees counter-clockwise from east.
    pub heading_deg: f64,
    /// Samples rejected (non-finite values, time going backwards, bad intervals).
    pub rejected: u64,
    /// Length of the last step, m (0 before the first step).
    pub last_step_length_m: f64,
    /// Motion mode of this pipeline.
    pub motion_mode: MotionMode,
}

/// How the device is carried. The handheld [`Pipeline`] detects steps from the phone's
/// acceleration; the foot-mounted mode is [`crate::foot::FootTracker`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionMode {
    /// Phone in the hand, a pocket, a bag: step detection + step length + heading.
    #[default]
    Handheld,
    /// IMU on the shoe: zero-velocity-aided strapdown integration.
    FootMounted,
}

/// Why a sample was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SampleRejected {
    /// A value was NaN or infinite.
    #[error("non-finite value")]
    NonFinite,
    /// The time stamp is earlier than the previous sample of the same sensor.
    #[error("time went backwards")]
    TimeBackwards,
    /// The attitude stage refused the sample (duplicate time, gap, overflow).
    #[error("attitude update rejected: {0}")]
    Attitude(AttitudeRejection),
}

impl From<AttitudeRejection> for SampleRejected {
    fn from(r: AttitudeRejection) -> Self {
        match r {
            AttitudeRejection::NonFinite => SampleRejected::NonFinite,
            AttitudeRejection::TimeBackwards => SampleRejected::TimeBackwards,
            other => SampleRejected::Attitude(other),
        }
    }
}

/// The streaming pipeline.
#[derive(Debug, Clone)]
pub struct Pipeline {
    settings: PipelineSettings,
    attitude: AttitudeStepper,
    detector: StepDetector,
    windowed: Option<WindowedStepDetector>,
    stride: Stride,
    heading: StepHeading,
    position: RhoTheta,
    trajectory: Trajectory,
    t_s: f64,
    steps: u64,
    rejected: u64,
    last_step: Option<StepEvent>,
}

impl Pipeline {
    /// A pipeline at the origin.
    pub fn new(settings: PipelineSettings) -> Self {
        Self {
            settings,
            attitude: AttitudeStepper::with_gating(Madgwick::new(settings.attitude), settings.gating),
            detector: StepDetector::new(settings.steps),
            windowed: match settings.step_method {
                StepMethod::Windowed => Some(WindowedStepDetector::new(settings.windowed_steps)),
                StepMethod::Thesis => None,
            },
            stride: Stride::new(&settings.stride),
            heading: StepHeading::new(settings.heading),
            position: RhoTheta::new(0.0, 0.0),
            trajectory: Trajectory::with_capacity(settings.trajectory_capacity),
            t_s: f64::NAN,
            steps: 0,
            rejected: 0,
            last_step: None,
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &PipelineSettings {
        &self.settings
    }

    /// Feeds one sample. Returns the step it completed, if any. A rejected sample leaves the
    /// state unchanged (apart from the rejection counter).
    pub fn push(&mut self, sample: &Sample) -> Result<Option<StepEvent>, SampleRejected> {
        let r = self.push_inner(sample);
        if r.is_err() {
            self.rejected += 1;
        }
        r
    }

    fn push_inner(&mut self, sample: &Sample) -> Result<Option<StepEvent>, SampleRejected> {
        // The attitude stage validates every sensor sample and keeps the latest accelerometer
        // and magnetometer readings; a gyroscope sample steps the filter.
        let update = self.attitude.push(sample).map_err(|r| SampleRejected::from(r.reason))?;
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
                let step = match &mut self.windowed {
                    Some(w) => w.update(t, &a.accel_mps2),
                    None => self.detector.update(t, a.accel_mps2.norm()),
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
            Sample::Mag(_) | Sample::Landmark(_) => {}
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

    /// Current state.
    pub fn state(&self) -> PipelineState {
        let (x_m, y_m) = self.position.position_m();
        PipelineState {
            t_s: self.t_s,
            steps: self.steps,
            distance_m: self.position.distance_m(),
            x_m,
            y_m,
            heading_deg: self.attitude.filter().heading_rad().to_degrees(),
            rejected: self.rejected,
            last_step_length_m: self.last_step.map_or(0.0, |s| s.length_m),
            motion_mode: MotionMode::Handheld,
        }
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

    /// Trajectory: the start point and one point per step.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
}

/// Result of running a whole recording.
#[derive(Debug, Clone)]
pub struct Replay {
    /// Final pipeline (state, trajectory, diagnostics).
    pub pipeline: Pipeline,
    /// Every step.
    pub steps: Vec<StepEvent>,
    /// Time span of the recording, s.
    pub start_t_s: f64,
    /// End of the recording, s.
    pub end_t_s: f64,
}

/// Summary numbers of a replay (what `inav replay --json` prints).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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
    /// Final attitude heading, degrees counter-clockwise from east.
    pub final_heading_deg: f64,
    /// Samples rejected.
    pub rejected: u64,
}

impl Replay {
    /// Runs `recording` through a new pipeline with `settings`.
    pub fn run(recording: &Recording, settings: PipelineSettings) -> Self {
        Self::run_with(recording, settings, |_, _| {})
    }

    /// Like [`Self::run`], calling `observe(pipeline, sample)` after every sample (for evaluations
    /// that compare the state with reference records as the log goes by).
    pub fn run_with(recording: &Recording, settings: PipelineSettings, mut observe: impl FnMut(&Pipeline, &Sample)) -> Self {
        let mut pipeline = Pipeline::new(settings);
        let mut steps = Vec::new();
        for s in &recording.samples {
            if let Ok(Some(ev)) = pipeline.push(s) {
                steps.push(ev);
            }
            observe(&pipeline, s);
        }
        let (start_t_s, end_t_s) = recording.time_span_s().unwrap_or((0.0, 0.0));
        Self { pipeline, steps, start_t_s, end_t_s }
    }

    /// Summary numbers.
    pub fn summary(&self) -> ReplaySummary {
        let s = self.pipeline.state();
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
        }
    }

    /// State at time `t_s` (steps, distance and position after the last step at or before it).
    pub fn state_at(&self, t_s: f64) -> PipelineState {
        let n = self.steps.partition_point(|e| e.t_s <= t_s);
        let (x_m, y_m, heading_rad) = match n {
            0 => (0.0, 0.0, self.steps.first().map_or(0.0, |e| e.heading_rad)),
            _ => (self.steps[n - 1].x_m, self.steps[n - 1].y_m, self.steps[n - 1].heading_rad),
        };
        let distance_m = self.steps[..n].iter().map(|e| e.length_m).sum();
        PipelineState {
            t_s,
            steps: n as u64,
            distance_m,
            x_m,
            y_m,
            heading_deg: heading_rad.to_degrees(),
            rejected: self.pipeline.state().rejected,
            last_step_length_m: if n > 0 { self.steps[n - 1].length_m } else { 0.0 },
            motion_mode: MotionMode::Handheld,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{AccelSample, GyroSample};
    use nalgebra::Vector3;

    #[test]
    fn rejected_samples_leave_state_unchanged() {
        let mut p = Pipeline::new(PipelineSettings::default());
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
