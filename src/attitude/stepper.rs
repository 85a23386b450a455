//! Pairing a stream of samples into attitude updates: each gyroscope sample steps the filter with
//! the latest accelerometer and magnetometer sample, over the interval since the previous
//! gyroscope sample, with the corrections that the [`Gating`] allows.
//!
//! The handheld method ([`crate::nav::HandheldPdr`]) runs its attitude through an [`AttitudeStepper`]; tools and tests
//! that need every attitude without the rest of the pipeline (the `inav attitude` command, the
//! comparison with the `ahrs` reference implementation) use it directly.

use super::gating::{Gating, GatingSettings};
use super::madgwick::{Madgwick, MadgwickSettings, UpdateRejected};
use crate::hygiene::{Rejection, RejectionCounts, SampleGate};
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

/// A rejected sample and the reason.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RejectedSample {
    /// Time stamp of the sample, s (may be non-finite).
    pub t_s: f64,
    /// Reason.
    pub reason: Rejection,
}

/// Streaming pairing of gyroscope, accelerometer and magnetometer samples into filter updates.
/// Constant time and allocation-free per sample.
#[derive(Debug, Clone)]
pub struct AttitudeStepper {
    filter: Madgwick,
    gating: Gating,
    gate: SampleGate,
    accel: Option<Vector3<f64>>,
    mag: Option<Vector3<f64>>,
    orientation_reference: bool,
    real_mag_seen: bool,
    updates: u64,
    counts: RejectionCounts,
}

/// Field strength given to the north reference made from an orientation sample, µT: a typical
/// horizontal field (the filter normalises it; the value only keeps diagnostics plausible).
pub const ORIENTATION_REFERENCE_UT: f64 = 50.0;

/// The magnetometer reading, device frame, that an undisturbed horizontal field pointing to north
/// would give a device at `device_to_enu`: how an absolute orientation (the browser's
/// `deviceorientationabsolute`, Android's rotation vector) becomes a heading reference for a
/// filter built for a magnetometer.
pub fn north_reference_ut(device_to_enu: &UnitQuaternion<f64>) -> Vector3<f64> {
    device_to_enu.inverse_transform_vector(&Vector3::new(0.0, ORIENTATION_REFERENCE_UT, 0.0))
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
            gate: SampleGate::new(filter.settings().max_dt_s),
            filter,
            gating: Gating::new(gating),
            accel: None,
            mag: None,
            orientation_reference: false,
            real_mag_seen: false,
            updates: 0,
            counts: RejectionCounts::default(),
        }
    }

    /// With `on`, orientation samples stand in for the magnetometer while the stream has had
    /// none: each one sets the magnetometer reference to [`north_reference_ut`] of its attitude,
    /// so that the filter's yaw follows the device's absolute orientation with the filter's own
    /// gain (the browser gives orientation events but no raw magnetometer). The first real
    /// magnetometer sample ends it for good. Off by default.
    pub fn with_orientation_reference(mut self, on: bool) -> Self {
        self.orientation_reference = on;
        self
    }

    /// True while orientation samples are the heading reference (see
    /// [`Self::with_orientation_reference`]): enabled and no magnetometer sample seen yet.
    pub fn orientation_is_reference(&self) -> bool {
        self.orientation_reference && !self.real_mag_seen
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
        self.accel.as_ref()
    }

    /// Rejected samples, per reason ([`crate::hygiene`]).
    pub fn counts(&self) -> &RejectionCounts {
        &self.counts
    }

    /// Filter updates applied.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Feeds one sample. `Ok(Some(_))` when a gyroscope sample updated the attitude; `Ok(None)`
    /// for samples that only store a reference (accelerometer, magnetometer, the first gyroscope
    /// sample) or that the attitude ignores. The sample is checked by the [`crate::hygiene`] rules
    /// first. A rejection is counted and changes no state, except that a gyroscope sample after a
    /// gap becomes the start of the next interval.
    pub fn push(&mut self, sample: &Sample) -> Result<Option<AttitudeUpdate>, RejectedSample> {
        let t_s = sample.t_s();
        match self.push_inner(sample) {
            Ok(u) => {
                self.updates += u64::from(u.is_some());
                Ok(u)
            }
            Err(reason) => {
                self.counts.count(reason);
                Err(RejectedSample { t_s, reason })
            }
        }
    }

    fn push_inner(&mut self, sample: &Sample) -> Result<Option<AttitudeUpdate>, Rejection> {
        if let Err(r) = self.gate.check(sample) {
            if r == Rejection::Gap {
                self.gate.commit(sample);
            }
            return Err(r);
        }
        let update = match sample {
            Sample::Accel(a) => {
                self.accel = Some(a.accel_mps2);
                None
            }
            Sample::Mag(m) => {
                self.mag = Some(m.mag_ut);
                self.real_mag_seen = true;
                None
            }
            Sample::Gyro(g) => {
                let t = g.t_s;
                let prev = self.gate.last_gyro_t_s();
                // No gravity reference yet, or first gyroscope sample: only the time is kept.
                match (self.accel, prev) {
                    (Some(accel), Some(t0)) => {
                        let dt_s = t - t0;
                        let gate = self.gating.decide(t, &self.filter.quaternion_nwu(), &accel, self.mag.as_ref());
                        let accel = gate.use_accel.then_some(&accel);
                        let mag = self.mag.as_ref().filter(|_| gate.use_mag);
                        // The hygiene gate has checked the interval; the filter's own guard stays.
                        match self.filter.update_with(&g.gyro_rps, accel, mag, dt_s) {
                            Ok(()) => Some(AttitudeUpdate {
                                t_s: t,
                                dt_s,
                                device_to_nwu: self.filter.quaternion_nwu(),
                                device_to_enu: self.filter.device_to_enu(),
                            }),
                            Err(UpdateRejected::Dt) => return Err(Rejection::Gap),
                            Err(UpdateRejected::NonFinite) => return Err(Rejection::NonFinite),
                            Err(UpdateRejected::Overflow) => return Err(Rejection::Overflow),
                        }
                    }
                    _ => None,
                }
            }
            Sample::Orientation(o) => {
                if self.orientation_is_reference() {
                    self.mag = Some(north_reference_ut(&o.device_to_enu));
                }
                None
            }
            Sample::Landmark(_) | Sample::Pressure(_) => None,
        };
        self.gate.commit(sample);
        Ok(update)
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

    /// Replays `recording` through `stepper` (its gating and heading reference, as a pipeline
    /// sets them: [`crate::nav::HandheldSettings::attitude_stepper`]).
    pub fn with_stepper(recording: &'a Recording, stepper: AttitudeStepper) -> Self {
        Self { samples: recording.samples.iter(), stepper }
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
    use crate::sample::{AccelSample, GyroSample};

    #[test]
    fn classifies_rejections() {
        let a = |t: f64| Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.0, 0.0, 9.81) });
        let g = |t: f64, z: f64| Sample::Gyro(GyroSample { t_s: t, gyro_rps: Vector3::new(0.0, 0.0, z) });
        let mut s = AttitudeStepper::new(Madgwick::new(MadgwickSettings::default()));
        assert_eq!(s.push(&g(0.0, 0.0)), Ok(None)); // no accelerometer yet
        assert_eq!(s.push(&a(0.0)), Ok(None));
        assert_eq!(s.push(&g(0.01, 0.0)).map(|u| u.map(|u| u.dt_s)), Ok(Some(0.01)));
        let reason = |r: Result<Option<AttitudeUpdate>, RejectedSample>| r.unwrap_err().reason;
        assert_eq!(reason(s.push(&g(0.01, 0.0))), Rejection::DuplicateTime);
        assert_eq!(reason(s.push(&g(0.005, 0.0))), Rejection::TimeBackwards);
        assert_eq!(reason(s.push(&g(0.02, f64::NAN))), Rejection::NonFinite);
        assert_eq!(reason(s.push(&a(f64::INFINITY))), Rejection::NonFinite);
        assert_eq!(reason(s.push(&g(5.0, 0.0))), Rejection::Gap);
        // Integration restarts after the gap.
        assert!(matches!(s.push(&g(5.01, 0.0)), Ok(Some(_))));
        let c = s.counts();
        assert_eq!((s.updates(), c.duplicate_time, c.time_backwards, c.non_finite, c.gap), (2, 1, 1, 2, 1));
        assert_eq!(c.total(), 5);
        assert_eq!(s.filter().diagnostics().updates, 2);
    }
}
