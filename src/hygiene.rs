//! Sample hygiene, in one place: what a valid sample is, the one [`Rejection`] type and the one
//! [`RejectionCounts`] counter set that every navigation method and its state report.
//!
//! The rules, per sensor stream (accelerometer, gyroscope, magnetometer, orientation):
//! * every value and the time stamp are finite ([`Rejection::NonFinite`]);
//! * time never goes back ([`Rejection::TimeBackwards`]) and never repeats
//!   ([`Rejection::DuplicateTime`]): a second reading with the time stamp of the previous one
//!   has no interval to integrate, and keeping the first is the only choice that is the same for
//!   every method;
//! * a gyroscope interval longer than the method's integration limit is a gap
//!   ([`Rejection::Gap`]): not integrated, and integration restarts from that sample;
//! * magnitudes are physically possible for a body-worn sensor ([`Rejection::Magnitude`], limits
//!   [`MAX_ACCEL_MPS2`], [`MAX_GYRO_RPS`], [`MAX_MAG_UT`]).
//!
//! A rejected sample leaves the gate as it was (except that a gap's sample becomes the start of
//! the next interval). [`SampleGate::check`] only looks; the method calls
//! [`SampleGate::commit`] once it has accepted the sample, so a sample that the method itself
//! refuses (for example [`Rejection::Unpaired`]) leaves no trace either.

use crate::sample::Sample;
use nalgebra::Vector3;
use serde::Serialize;

/// Largest accepted specific force, m/s² (about 40 g: phones and shoe IMUs saturate at 16 g).
pub const MAX_ACCEL_MPS2: f64 = 400.0;
/// Largest accepted angular rate, rad/s (about 2,900 °/s: gyroscopes saturate at 2,000 °/s).
pub const MAX_GYRO_RPS: f64 = 50.0;
/// Largest accepted magnetic field, µT (phone magnetometers saturate near 4,900 µT).
pub const MAX_MAG_UT: f64 = 5000.0;

/// Why a sample was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// A value or the time stamp was NaN or infinite.
    #[error("non-finite value")]
    NonFinite,
    /// The time stamp is earlier than the previous sample of the same sensor.
    #[error("time went backwards")]
    TimeBackwards,
    /// Same time stamp as the previous sample of the same sensor.
    #[error("duplicate time stamp")]
    DuplicateTime,
    /// Interval since the previous gyroscope sample above the method's limit: not integrated;
    /// integration restarts from this sample.
    #[error("gap in the gyroscope stream")]
    Gap,
    /// A magnitude no body-worn sensor produces (a unit mix-up, a broken driver).
    #[error("impossible magnitude")]
    Magnitude,
    /// A gyroscope sample without an accelerometer sample close enough in time (methods that
    /// integrate the two together).
    #[error("gyroscope sample without a matching accelerometer sample")]
    Unpaired,
    /// The method's state would have overflowed.
    #[error("numeric overflow")]
    Overflow,
}

/// How many samples were rejected, per reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RejectionCounts {
    /// [`Rejection::NonFinite`].
    pub non_finite: u64,
    /// [`Rejection::TimeBackwards`].
    pub time_backwards: u64,
    /// [`Rejection::DuplicateTime`].
    pub duplicate_time: u64,
    /// [`Rejection::Gap`].
    pub gap: u64,
    /// [`Rejection::Magnitude`].
    pub magnitude: u64,
    /// [`Rejection::Unpaired`].
    pub unpaired: u64,
    /// [`Rejection::Overflow`].
    pub overflow: u64,
}

impl RejectionCounts {
    /// All rejected samples.
    pub fn total(&self) -> u64 {
        self.non_finite + self.time_backwards + self.duplicate_time + self.gap + self.magnitude + self.unpaired + self.overflow
    }

    /// Counts one rejection.
    pub fn count(&mut self, r: Rejection) {
        let c = match r {
            Rejection::NonFinite => &mut self.non_finite,
            Rejection::TimeBackwards => &mut self.time_backwards,
            Rejection::DuplicateTime => &mut self.duplicate_time,
            Rejection::Gap => &mut self.gap,
            Rejection::Magnitude => &mut self.magnitude,
            Rejection::Unpaired => &mut self.unpaired,
            Rejection::Overflow => &mut self.overflow,
        };
        *c += 1;
    }
}

/// The sensor stream a sample belongs to (time order is kept per stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stream {
    Accel = 0,
    Gyro = 1,
    Mag = 2,
    Orientation = 3,
}

/// The hygiene check: per-stream time order plus the value rules. Constant time, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleGate {
    max_gyro_interval_s: f64,
    last_t_s: [Option<f64>; 4],
}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl SampleGate {
    /// A gate whose gyroscope intervals above `max_gyro_interval_s` are gaps.
    pub fn new(max_gyro_interval_s: f64) -> Self {
        Self { max_gyro_interval_s, last_t_s: [None; 4] }
    }

    /// Time of the last committed sample of the gyroscope stream, s.
    pub fn last_gyro_t_s(&self) -> Option<f64> {
        self.last_t_s[Stream::Gyro as usize]
    }

    fn classify(sample: &Sample) -> Option<(Stream, bool, f64)> {
        Some(match sample {
            Sample::Accel(a) => (Stream::Accel, finite(&a.accel_mps2), a.accel_mps2.norm() / MAX_ACCEL_MPS2),
            Sample::Gyro(g) => (Stream::Gyro, finite(&g.gyro_rps), g.gyro_rps.norm() / MAX_GYRO_RPS),
            Sample::Mag(m) => (Stream::Mag, finite(&m.mag_ut), m.mag_ut.norm() / MAX_MAG_UT),
            Sample::Orientation(o) => (Stream::Orientation, o.device_to_enu.coords.iter().all(|x| x.is_finite()), 0.0),
            // The barometer has its own checks (`floor::baro`).
            Sample::Landmark(_) | Sample::Pressure(_) => return None,
        })
    }

    /// Checks `sample` against the rules without changing anything. A gap is reported as
    /// `Err(Rejection::Gap)`; call [`Self::commit`] for it too, so that the next interval starts
    /// there. Landmarks (not a sensor) only need a finite time.
    pub fn check(&self, sample: &Sample) -> Result<(), Rejection> {
        let t = sample.t_s();
        if !t.is_finite() {
            return Err(Rejection::NonFinite);
        }
        let Some((stream, values_finite, load)) = Self::classify(sample) else { return Ok(()) };
        if !values_finite {
            return Err(Rejection::NonFinite);
        }
        if load > 1.0 {
            return Err(Rejection::Magnitude);
        }
        if let Some(t0) = self.last_t_s[stream as usize] {
            if t < t0 {
                return Err(Rejection::TimeBackwards);
            }
            if t == t0 {
                return Err(Rejection::DuplicateTime);
            }
            if stream == Stream::Gyro && t - t0 > self.max_gyro_interval_s {
                return Err(Rejection::Gap);
            }
        }
        Ok(())
    }

    /// Records `sample` as the latest of its stream (after the method accepted it, or after a gap).
    pub fn commit(&mut self, sample: &Sample) {
        if let Some((stream, _, _)) = Self::classify(sample) {
            self.last_t_s[stream as usize] = Some(sample.t_s());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{AccelSample, GyroSample, MagSample};

    fn a(t: f64, z: f64) -> Sample {
        Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.0, 0.0, z) })
    }
    fn g(t: f64, z: f64) -> Sample {
        Sample::Gyro(GyroSample { t_s: t, gyro_rps: Vector3::new(0.0, 0.0, z) })
    }

    #[test]
    fn one_rule_set_for_every_stream() {
        let mut gate = SampleGate::new(0.5);
        for s in [a(0.0, 9.8), g(0.0, 0.0)] {
            gate.check(&s).unwrap();
            gate.commit(&s);
        }
        assert_eq!(gate.check(&a(0.0, 9.8)), Err(Rejection::DuplicateTime));
        assert_eq!(gate.check(&g(0.0, 0.0)), Err(Rejection::DuplicateTime));
        assert_eq!(gate.check(&a(-0.1, 9.8)), Err(Rejection::TimeBackwards));
        assert_eq!(gate.check(&a(0.1, f64::NAN)), Err(Rejection::NonFinite));
        assert_eq!(gate.check(&a(f64::NAN, 9.8)), Err(Rejection::NonFinite));
        assert_eq!(gate.check(&a(0.1, 9.8 * 57.3)), Err(Rejection::Magnitude));
        assert_eq!(gate.check(&g(0.1, 180.0)), Err(Rejection::Magnitude), "deg/s given as rad/s");
        assert_eq!(gate.check(&g(0.6, 0.0)), Err(Rejection::Gap));
        assert_eq!(gate.check(&Sample::Mag(MagSample { t_s: 0.0, mag_ut: Vector3::new(30.0, 0.0, -40.0) })), Ok(()));
        // Checking changes nothing; the streams are independent.
        assert_eq!(gate.check(&g(0.01, 0.0)), Ok(()));
        assert_eq!(gate.last_gyro_t_s(), Some(0.0));
    }

    #[test]
    fn counts_add_up() {
        let mut c = RejectionCounts::default();
        for r in [Rejection::NonFinite, Rejection::Gap, Rejection::Gap, Rejection::Unpaired] {
            c.count(r);
        }
        assert_eq!((c.total(), c.gap), (4, 2));
    }
}
