//! Resampling of asynchronous sensor streams onto one uniform time grid by linear interpolation.
//!
//! Phone logs deliver the accelerometer, gyroscope and magnetometer on their own jittery clocks
//! (IPIN 2023: 50, 100 and 50 Hz). A [`Resampler`] is pushed the samples of each stream as they
//! come and emits `(t, accel, gyro, mag)` [`Frame`]s at `t₀ + k/rate` once every stream has a
//! sample at or after that time. `t₀` is the first time at which all streams have started.
//!
//! Memory is bounded: each stream keeps at most `capacity` samples in a ring allocated once. A
//! frame whose bracketing samples are further apart than `max_gap_s` (a dropout) is skipped, not
//! bridged, and so is one whose history was already dropped; both are counted.

use crate::sample::Sample;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::VecDeque;

/// Settings of [`Resampler`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResamplerSettings {
    /// Output rate, Hz. Default 100 Hz: the fastest IPIN stream (gyroscope), so that no stream is
    /// decimated without an anti-alias filter.
    pub rate_hz: f64,
    /// Largest interval between two samples of a stream that is interpolated across, s.
    /// Default 0.1 s (five periods at 50 Hz: jitter passes, a dropout does not).
    pub max_gap_s: f64,
    /// Samples kept per stream. Default 64 (over 0.6 s at 100 Hz): room for one stream running
    /// ahead of another in a merged log.
    pub capacity: usize,
    /// Whether frames need the magnetometer (false: IMU-only logs; `mag_ut` is then `None`).
    /// Default true.
    pub with_mag: bool,
}

impl Default for ResamplerSettings {
    fn default() -> Self {
        Self { rate_hz: 100.0, max_gap_s: 0.1, capacity: 64, with_mag: true }
    }
}

/// Why a resampler could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ResampleError {
    /// A setting out of range.
    #[error("rate_hz, max_gap_s must be positive and finite and capacity at least 2")]
    InvalidSettings,
}

/// One output frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Frame {
    /// Time, s.
    pub t_s: f64,
    /// Acceleration including gravity, m/s², device frame.
    pub accel_mps2: Vector3<f64>,
    /// Angular rate, rad/s, device frame.
    pub gyro_rps: Vector3<f64>,
    /// Magnetic field, µT, device frame (`None` when `with_mag` is false).
    pub mag_ut: Option<Vector3<f64>>,
}

/// The input streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Stream {
    /// Accelerometer, m/s².
    Accel = 0,
    /// Gyroscope, rad/s.
    Gyro = 1,
    /// Magnetometer, µT.
    Mag = 2,
}

/// Counters of the resampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ResamplerDiagnostics {
    /// Samples accepted per stream (accel, gyro, mag).
    pub accepted: [u64; 3],
    /// Samples rejected: NaN or infinite time or value.
    pub rejected_non_finite: u64,
    /// Samples rejected: time not after the stream's previous sample.
    pub rejected_out_of_order: u64,
    /// Samples dropped from a full ring before use.
    pub dropped_overflow: u64,
    /// Frames emitted.
    pub frames: u64,
    /// Grid times skipped because a stream had a gap longer than `max_gap_s` around them.
    pub skipped_gap: u64,
    /// Grid times skipped because a stream's samples before them had been dropped.
    pub skipped_history: u64,
    /// Calls that found the grid unable to advance (time stamps beyond float resolution).
    pub grid_stalled: u64,
}

/// Streaming resampler of accelerometer, gyroscope and magnetometer onto one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Resampler {
    settings: ResamplerSettings,
    tracks: [VecDeque<(f64, Vector3<f64>)>; 3],
    first_s: [Option<f64>; 3],
    k: u64,
    last_frame_s: Option<f64>,
    diagnostics: ResamplerDiagnostics,
}

impl Resampler {
    /// A resampler with `settings` (rings allocated here).
    pub fn new(settings: ResamplerSettings) -> Result<Self, ResampleError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(settings.rate_hz) && ok(settings.max_gap_s) && settings.capacity >= 2) {
            return Err(ResampleError::InvalidSettings);
        }
        let ring = || VecDeque::with_capacity(settings.capacity);
        Ok(Self { settings, tracks: [ring(), ring(), ring()], first_s: [None; 3], k: 0, last_frame_s: None, diagnostics: Default::default() })
    }

    /// Settings in use.
    pub fn settings(&self) -> &ResamplerSettings {
        &self.settings
    }

    /// Counters so far.
    pub fn diagnostics(&self) -> &ResamplerDiagnostics {
        &self.diagnostics
    }

    fn streams(&self) -> &'static [usize] {
        if self.settings.with_mag { &[0, 1, 2] } else { &[0, 1] }
    }

    /// Pushes a sample of a log; kinds other than accel, gyro and mag are ignored. True if accepted.
    pub fn push(&mut self, sample: &Sample) -> bool {
        match sample {
            Sample::Accel(a) => self.push_stream(Stream::Accel, a.t_s, &a.accel_mps2),
            Sample::Gyro(g) => self.push_stream(Stream::Gyro, g.t_s, &g.gyro_rps),
            Sample::Mag(m) => self.push_stream(Stream::Mag, m.t_s, &m.mag_ut),
            _ => false,
        }
    }

    /// Pushes one sample of `stream` at `t_s`. Rejected (counted, false) when non-finite or not
    /// after the stream's previous sample.
    pub fn push_stream(&mut self, stream: Stream, t_s: f64, v: &Vector3<f64>) -> bool {
        let i = stream as usize;
        if !(t_s.is_finite() && v.iter().all(|x| x.is_finite())) {
            self.diagnostics.rejected_non_finite += 1;
            return false;
        }
        let track = &mut self.tracks[i];
        if track.back().is_some_and(|b| t_s <= b.0) {
            self.diagnostics.rejected_out_of_order += 1;
            return false;
        }
        if track.len() == self.settings.capacity {
            track.pop_front();
            self.diagnostics.dropped_overflow += 1;
        }
        track.push_back((t_s, *v));
        self.first_s[i].get_or_insert(t_s);
        self.diagnostics.accepted[i] += 1;
        true
    }

    /// Time of the next output frame, once every stream has started.
    pub fn next_time_s(&self) -> Option<f64> {
        Some(self.start_s()? + self.k as f64 / self.settings.rate_hz)
    }

    /// Time of the grid's first frame `t₀`: the latest first sample over the streams.
    pub fn start_s(&self) -> Option<f64> {
        let mut t0 = f64::NEG_INFINITY;
        for &i in self.streams() {
            t0 = t0.max(self.first_s[i]?);
        }
        Some(t0)
    }

    /// The next frame, when every stream has passed its time; call until `None` after each push.
    ///
    /// Grid times inside a gap (or before dropped history) are skipped in one jump, so the work
    /// per call is bounded by the samples held, not by the length of a gap.
    pub fn pop_frame(&mut self) -> Option<Frame> {
        loop {
            let t = self.next_time_s()?;
            if self.last_frame_s.is_some_and(|l| t <= l) {
                // Time stamps so large that 1/rate is below their resolution: the grid cannot advance.
                self.diagnostics.grid_stalled += 1;
                return None;
            }
            for &i in self.streams() {
                if self.tracks[i].back().is_none_or(|b| b.0 < t) {
                    return None; // wait for this stream
                }
            }
            let mut values = [Vector3::zeros(); 3];
            // Some(next usable time) when this grid time cannot be interpolated.
            let mut skip_to: Option<(f64, bool)> = None;
            for &i in self.streams() {
                let track = &mut self.tracks[i];
                // Keep exactly one sample at or before t (the left bracket).
                while track.len() >= 2 && track[1].0 <= t {
                    track.pop_front();
                }
                let (t_a, a) = track[0];
                if t_a > t {
                    skip_to = Some((t_a, false));
                    break;
                }
                values[i] = match track.get(1) {
                    // A sample exactly on the grid needs no right bracket (nor a gap check).
                    _ if t_a == t => a,
                    None => a,
                    Some(&(t_b, b)) => {
                        if t_b - t_a > self.settings.max_gap_s {
                            skip_to = Some((t_b, true));
                            break;
                        }
                        a + (b - a) * ((t - t_a) / (t_b - t_a))
                    }
                };
            }
            match skip_to {
                None => {
                    self.k = self.k.saturating_add(1);
                    self.last_frame_s = Some(t);
                    self.diagnostics.frames += 1;
                    return Some(Frame {
                        t_s: t,
                        accel_mps2: values[0],
                        gyro_rps: values[1],
                        mag_ut: self.settings.with_mag.then_some(values[2]),
                    });
                }
                Some((target, gap)) => {
                    // First grid index at or after `target` (at least one step ahead).
                    let t0 = self.start_s()?;
                    let k_target = ((target - t0) * self.settings.rate_hz).ceil();
                    let k_new = if k_target.is_finite() && k_target < u64::MAX as f64 {
                        (k_target.max(0.0) as u64).max(self.k.saturating_add(1))
                    } else {
                        u64::MAX
                    };
                    let next = t0 + k_new as f64 / self.settings.rate_hz;
                    if k_new <= self.k || next <= t {
                        // Beyond what the grid index or float resolution can reach.
                        self.diagnostics.grid_stalled += 1;
                        return None;
                    }
                    let n = k_new - self.k;
                    if gap {
                        self.diagnostics.skipped_gap += n;
                    } else {
                        self.diagnostics.skipped_history += n;
                    }
                    self.k = k_new;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear signal is reproduced exactly by linear interpolation, whatever the jitter.
    #[test]
    fn interpolates_jittery_streams_exactly_for_linear_signals() {
        let mut r = Resampler::new(ResamplerSettings::default()).unwrap();
        let f = |t: f64| Vector3::new(t, 2.0 * t, -t + 1.0);
        let jitter = |i: u64| 0.003 * ((i * 7919 % 13) as f64 / 13.0 - 0.5);
        let mut frames = Vec::new();
        // Merge the three streams in time order, as a reader does.
        let mut ev: Vec<(f64, Stream)> = Vec::new();
        for i in 0..500u64 {
            ev.push((0.02 * i as f64 + jitter(i) + 0.004, Stream::Accel));
            ev.push((0.02 * i as f64 + jitter(i + 1) + 0.011, Stream::Mag));
        }
        for i in 0..1000u64 {
            ev.push((0.01 * i as f64 + jitter(i + 2) + 0.002, Stream::Gyro));
        }
        ev.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (t, s) in ev {
            r.push_stream(s, t, &f(t));
            while let Some(fr) = r.pop_frame() {
                frames.push(fr);
            }
        }
        assert!(frames.len() > 900, "{}", frames.len());
        for (k, fr) in frames.iter().enumerate() {
            assert!((fr.t_s - (frames[0].t_s + k as f64 * 0.01)).abs() < 1e-9);
            assert!((fr.accel_mps2 - f(fr.t_s)).norm() < 1e-9 && (fr.gyro_rps - f(fr.t_s)).norm() < 1e-9);
            assert!((fr.mag_ut.unwrap() - f(fr.t_s)).norm() < 1e-9);
        }
        assert_eq!(r.diagnostics().dropped_overflow, 0);
    }

    #[test]
    fn gaps_bad_input_and_bounded_memory() {
        let mut r = Resampler::new(ResamplerSettings { with_mag: false, ..Default::default() }).unwrap();
        let v = Vector3::new(1.0, 2.0, 3.0);
        for i in 0..10 {
            r.push_stream(Stream::Accel, i as f64 * 0.01, &v);
            r.push_stream(Stream::Gyro, i as f64 * 0.01, &v);
        }
        // A 1 s dropout on the gyroscope.
        r.push_stream(Stream::Accel, 1.0, &v);
        r.push_stream(Stream::Gyro, 1.09, &v);
        r.push_stream(Stream::Accel, 1.1, &v);
        let frames: Vec<Frame> = std::iter::from_fn(|| r.pop_frame()).collect();
        // The ten grid times before the dropout are emitted; none inside it is bridged.
        assert_eq!(frames.iter().filter(|f| f.t_s < 0.095).count(), 10);
        assert!(frames.iter().all(|f| f.t_s < 0.095 || f.t_s > 1.0));
        assert!(r.diagnostics().skipped_gap > 80);
        assert!(!r.push_stream(Stream::Gyro, 0.5, &v));
        assert!(!r.push_stream(Stream::Gyro, f64::NAN, &v));
        assert_eq!((r.diagnostics().rejected_out_of_order, r.diagnostics().rejected_non_finite), (1, 1));
        // Without popping, a stream never holds more than `capacity` samples.
        for i in 0..1000 {
            r.push_stream(Stream::Accel, 2.0 + i as f64 * 0.01, &v);
        }
        assert_eq!(r.tracks[0].len(), 64);
        assert_eq!(r.tracks[0].capacity(), r.tracks[0].capacity().max(64));
        assert!(Resampler::new(ResamplerSettings { rate_hz: 0.0, ..Default::default() }).is_err());
    }
}
