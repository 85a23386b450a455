//! Pairing a stream of samples into attitude updates: each gyroscope sample steps the filter with
//! the latest accelerometer and magnetometer sample, over the interval since the previous
//! gyroscope sample, with the corrections that the [`Gating`] allows.
//!
//! [`crate::pipeline::Pipeline`] runs its attitude through an [`AttitudeStepper`]; tools and tests
//! that need every attitude without the rest of the pipeline (the `inav attitude` command, the
//! comparison with the `ahrs` reference implementation) use it directly.

use super::gating::{GateDecision, Gating, GatingSettings};
use super::madgwick::{Madgwick, MadgwickSettings, UpdateRejected};
use crate::sample::{Recording, Sample};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

/// One applied filter update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AttitudeUpdate {
    /// Time of the gyroscope sample that stepped the filter, s.
    pub t_s: f64,
    /// Interval integrated, s.
    pub dt_s: f64,
    /// Attitude after the update: rotation device → NWU (Madgwick's raw frame).
    pub device_to_nwu: UnitQuaternion<f64>,
    /// The same attitude as rotation device → ENU (the project's navigation frame).
    pub device_to_enu: UnitQuaternion<f64>,
}

/// Why a sample did not update the attitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeRejection {
    /// A value or the time stamp was NaN or infinite.
    #[error("non-finite value")]
    NonFinite,
    /// The time stamp is earlier than the previous sample of the same sensor.
    #[error("time went backwards")]
    TimeBackwards,
    /// Same time stamp as the previous gyroscope sample (dt = 0).
    #[error("duplicate time stamp")]
    DuplicateTime,
    /// Interval since the previous gyroscope sample above [`MadgwickSettings::max_dt_s`]:
    /// not integrated; integration restarts from this sample.
    #[error("gap in the gyroscope stream")]
    Gap,
    /// The filter's state overflowed (absurdly large inputs).
    #[error("numeric overflow")]
    Overflow,
}

/// A rejected sample and the reason.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RejectedSample {
    /// Time stamp of the sample, s (may be non-finite).
    pub t_s: f64,
    /// Reason.
    pub reason: AttitudeRejection,
}

/// Counters of what the stepper did, one per outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct AttitudeReplayCounts {
    /// Filter updates applied.
    pub updates: u64,
    /// Samples rejected as [`AttitudeRejection::NonFinite`].
    pub non_finite: u64,
    /// Samples rejected as [`AttitudeRejection::TimeBackwards`].
    pub time_backwards: u64,
    /// Samples rejected as [`AttitudeRejection::DuplicateTime`].
    pub duplicate_time: u64,
    /// Samples rejected as [`AttitudeRejection::Gap`].
    pub gap: u64,
    /// Samples rejected as [`AttitudeRejection::Overflow`].
    pub overflow: u64,
}

impl AttitudeReplayCounts {
    /// All rejected samples.
    pub fn rejected(&self) -> u64 {
        self.non_finite + self.time_backwards + self.duplicate_time + self.gap + self.overflow
    }

    fn count(&mut self, r: AttitudeRejection) {
        match r {
            AttitudeRejection::NonFinite => self.non_finite += 1,
            AttitudeRejection::TimeBackwards => self.time_backwards += 1,
            AttitudeRejection::DuplicateTime => self.duplicate_time += 1,
            AttitudeRejection::Gap => self.gap += 1,
            AttitudeRejection::Overflow => self.overflow += 1,
        }
    }
}

/// Streaming pairing of gyroscope, accelerometer and magnetometer samples into filter updates.
/// Constant time and allocation-free per sample.
#[derive(Debug, Clone)]
pub struct AttitudeStepper {
    filter: Madgwick,
    gating: Gating,
    accel: Option<(f64, Vector3<f64>)>,
    mag: Option<Vector3<f64>>,
    gyro_t_s: Option<f64>,
    counts: AttitudeReplayCounts,
}

impl AttitudeStepper {
    /// A stepper driving `filter` (which may already hold an initial attitude) with every
    /// correction applied: plain Madgwick.
    pub fn new(filter: Madgwick) -> Self {
        Self::with_gating(filter, GatingSettings::disabled())
    }

    /// A stepper whose corrections are gated by `gating`.
    pub fn with_gating(filter: Madgwick, gating: GatingSettings) -> Self {
        Self {
            filter,
            gating: Gating::new(gating),
            accel: None,
            mag: None,
            gyro_t_s: None,
            counts: AttitudeReplayCounts::default(),
        }
    }

    /// The filter.
    pub fn filter(&self) -> &Madgwick {
        &self.filter
    }

    /// The gate (for diagnostics).
    pub fn gating(&self) -> &Gating {
        &self.gating
    }

    /// The latest accepted accelerometer sample, device frame, m/s².
    pub fn accel_mps2(&self) -> Option<&Vector3<f64>> {
        self.accel.as_ref().map(|(_, a)| a)
    }

    /// Counters.
    pub fn counts(&self) -> &AttitudeReplayCounts {
        &self.counts
    }

    /// Feeds one sample. `Ok(Some(_))` when a gyroscope sample updated the attitude; `Ok(None)`
    /// for samples that only store a reference (accelerometer, magnetometer, the first gyroscope
    /// sample) or that the attitude ignores. A rejection is counted and changes no state, except
    /// that a gyroscope sample rejected for its interval becomes the start of the next one (as in
    /// the pipeline).
    pub fn push(&mut self, sample: &Sample) -> Result<Option<AttitudeUpdate>, RejectedSample> {
        let t_s = sample.t_s();
        match self.push_inner(sample) {
            Ok(u) => {
                self.counts.updates += u64::from(u.is_some());
                Ok(u)
            }
            Err(reason) => {
                self.counts.count(reason);
                Err(RejectedSample { t_s, reason })
            }
        }
    }

    fn push_inner(&mut self, sample: &Sample) -> Result<Option<AttitudeUpdate>, AttitudeRejection> {
        let t = sample.t_s();
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !t.is_finite() {
            return Err(AttitudeRejection::NonFinite);
        }
        match sample {
            Sample::Accel(a) => {
                if !finite(&a.accel_mps2) {
                    return Err(AttitudeRejection::NonFinite);
                }
                if self.accel.is_some_and(|(t0, _)| t < t0) {
                    return Err(AttitudeRejection::TimeBackwards);
                }
                self.accel = Some((t, a.accel_mps2));
            }
            Sample::Mag(m) => {
                if !finite(&m.mag_ut) {
                    return Err(AttitudeRejection::NonFinite);
                }
                self.mag = Some(m.mag_ut);
            }
            Sample::Gyro(g) => {
                if !finite(&g.gyro_rps) {
                    return Err(AttitudeRejection::NonFinite);
                }
                let prev = self.gyro_t_s;
                if prev.is_some_and(|t0| t < t0) {
                    return Err(AttitudeRejection::TimeBackwards);
                }
                self.gyro_t_s = Some(t);
                // No gravity reference yet, or first gyroscope sample: only the time is kept.
                let (Some((_, accel)), Some(t0)) = (self.accel, prev) else { return Ok(None) };
                let dt_s = t - t0;
                // The gate sees only real intervals: a zero or negative one is rejected below.
                let gate = if dt_s > 0.0 {
                    self.gating.decide(t, &self.filter.quaternion_nwu(), &accel, self.mag.as_ref())
                } else {
                    GateDecision { use_accel: true, use_mag: true }
                };
                let accel = gate.use_accel.then_some(&accel);
                let mag = self.mag.as_ref().filter(|_| gate.use_mag);
                return match self.filter.update_with(&g.gyro_rps, accel, mag, dt_s) {
                    Ok(()) => Ok(Some(AttitudeUpdate {
                        t_s: t,
                        dt_s,
                        device_to_nwu: self.filter.quaternion_nwu(),
                        device_to_enu: self.filter.device_to_enu(),
                    })),
                    Err(UpdateRejected::Dt) if dt_s == 0.0 => Err(AttitudeRejection::DuplicateTime),
                    Err(UpdateRejected::Dt) => Err(AttitudeRejection::Gap),
                    Err(UpdateRejected::NonFinite) => Err(AttitudeRejection::NonFinite),
                    Err(UpdateRejected::Overflow) => Err(AttitudeRejection::Overflow),
                };
            }
            Sample::Orientation(_) | Sample::Landmark(_) => {}
        }
        Ok(None)
    }
}

/// Iterator over a recording's attitude updates and rejections (samples that neither update nor
/// are rejected are skipped). The stepper, with the final state and counters, stays inspectable.
#[derive(Debug, Clone)]
pub struct AttitudeReplay<'a> {
    samples: std::slice::Iter<'a, Sample>,
    stepper: AttitudeStepper,
}

impl<'a> AttitudeReplay<'a> {
    /// Replays `recording` through a new filter with `settings`.
    pub fn new(recording: &'a Recording, settings: MadgwickSettings) -> Self {
        Self::with_filter(recording, Madgwick::new(settings))
    }

    /// Replays `recording` through `filter` (for a chosen initial attitude).
    pub fn with_filter(recording: &'a Recording, filter: Madgwick) -> Self {
        Self { samples: recording.samples.iter(), stepper: AttitudeStepper::new(filter) }
    }

    /// The stepper: filter state and counters so far.
    pub fn stepper(&self) -> &AttitudeStepper {
        &self.stepper
    }
}

impl Iterator for AttitudeReplay<'_> {
    type Item = Result<AttitudeUpdate, RejectedSample>;

    fn next(&mut self) -> Option<Self::Item> {
        for s in self.samples.by_ref() {
            match self.stepper.push(s) {
                Ok(None) => continue,
                Ok(Some(u)) => return Some(Ok(u)),
                Err(r) => return Some(Err(r)),
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{Pipeline, PipelineSettings};
    use crate::sample::{AccelSample, GyroSample};

    #[test]
    fn matches_the_pipeline_attitude_bit_for_bit_on_the_synthetic_walk() {
        let walk = crate::synthetic::default_walk();
        let settings = PipelineSettings::default();
        let mut p = Pipeline::new(settings);
        for s in &walk.recording.samples {
            let _ = p.push(s);
        }
        let mut replay = AttitudeReplay::new(&walk.recording, settings.attitude);
        let n = replay.by_ref().filter(|r| r.is_ok()).count() as u64;
        let f = replay.stepper().filter();
        assert!(n > 1000);
        assert_eq!(n, p.attitude().diagnostics().updates);
        assert_eq!(f.quaternion_nwu(), p.attitude().quaternion_nwu());
        assert_eq!(f.diagnostics(), p.attitude().diagnostics());
    }

    #[test]
    fn classifies_rejections() {
        let a = |t: f64| Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.0, 0.0, 9.81) });
        let g = |t: f64, z: f64| Sample::Gyro(GyroSample { t_s: t, gyro_rps: Vector3::new(0.0, 0.0, z) });
        let mut s = AttitudeStepper::new(Madgwick::new(MadgwickSettings::default()));
        assert_eq!(s.push(&g(0.0, 0.0)), Ok(None)); // no accelerometer yet
        assert_eq!(s.push(&a(0.0)), Ok(None));
        assert_eq!(s.push(&g(0.01, 0.0)).map(|u| u.map(|u| u.dt_s)), Ok(Some(0.01)));
        let reason = |r: Result<Option<AttitudeUpdate>, RejectedSample>| r.unwrap_err().reason;
        assert_eq!(reason(s.push(&g(0.01, 0.0))), AttitudeRejection::DuplicateTime);
        assert_eq!(reason(s.push(&g(0.005, 0.0))), AttitudeRejection::TimeBackwards);
        assert_eq!(reason(s.push(&g(0.02, f64::NAN))), AttitudeRejection::NonFinite);
        assert_eq!(reason(s.push(&a(f64::INFINITY))), AttitudeRejection::NonFinite);
        assert_eq!(reason(s.push(&g(5.0, 0.0))), AttitudeRejection::Gap);
        // Integration restarts after the gap.
        assert!(matches!(s.push(&g(5.01, 0.0)), Ok(Some(_))));
        let c = s.counts();
        assert_eq!((c.updates, c.duplicate_time, c.time_backwards, c.non_finite, c.gap), (2, 1, 1, 2, 1));
        assert_eq!(c.rejected(), 5);
        assert_eq!(s.filter().diagnostics().updates, 2);
    }
}
