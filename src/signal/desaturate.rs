//! Streaming reconstruction of a clipped gyroscope: a rate at the sensor's range is not the rate.
//!
//! A foot in a fast swing turns faster than many IMUs measure (the LORD 3DM-GX5 of `foot-gcp`
//! sits on a plateau at its ±500 °/s for up to 175 ms of a stride). Integrating the plateau loses
//! attitude, and with it gravity leaks into the velocity and the heading steps at a sharp turn.
//! While any axis is at the range, samples are held (at most [`MAX_RUN`]); when the rate comes
//! back, each clipped axis of the held samples is replaced by a cubic Hermite curve through the
//! samples on either side of the run with their slopes, never lowered below what was measured,
//! and the samples are released in order. Latency: the run plus one sample, only while clipped.
//! Constant memory, no allocation.

use nalgebra::Vector3;

/// Longest clipped run that is reconstructed, samples (320 ms at 200 Hz); a longer one is
/// released as measured.
pub const MAX_RUN: usize = 64;

/// Share of the range from which a rate counts as clipped (the plateau wobbles a little below
/// and above the nominal range).
pub const CLIP_FRACTION: f64 = 0.985;

/// One IMU sample as the foot tracker integrates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time, s.
    pub t_s: f64,
    /// Specific force, device frame, m/s².
    pub accel_mps2: Vector3<f64>,
    /// Angular rate, device frame, rad/s.
    pub gyro_rps: Vector3<f64>,
    /// Interval since the previous sample, s.
    pub dt_s: f64,
}

const EMPTY: ImuSample = ImuSample { t_s: 0.0, accel_mps2: Vector3::new(0.0, 0.0, 0.0), gyro_rps: Vector3::new(0.0, 0.0, 0.0), dt_s: 0.0 };

/// The reconstruction's state: the two samples before a run, the run, the sample after it.
#[derive(Debug, Clone)]
pub struct GyroDesaturator {
    threshold_rps: f64,
    before: [Option<ImuSample>; 2],
    run: [ImuSample; MAX_RUN],
    run_len: usize,
    after: Option<ImuSample>,
    out: [ImuSample; MAX_RUN + 2],
    out_len: usize,
    reconstructed: u64,
}

impl GyroDesaturator {
    /// A desaturator for a gyroscope of range ±`range_rps` (0 or not finite: off, every sample
    /// passes through at once).
    pub fn new(range_rps: f64) -> Self {
        let threshold_rps = if range_rps.is_finite() && range_rps > 0.0 { range_rps * CLIP_FRACTION } else { f64::INFINITY };
        Self { threshold_rps, before: [None; 2], run: [EMPTY; MAX_RUN], run_len: 0, after: None, out: [EMPTY; MAX_RUN + 2], out_len: 0, reconstructed: 0 }
    }

    /// Rates reconstructed so far (one per axis and sample).
    pub fn reconstructed(&self) -> u64 {
        self.reconstructed
    }

    /// Samples held, waiting for the end of a clipped run.
    pub fn pending(&self) -> usize {
        self.run_len + usize::from(self.after.is_some())
    }

    fn clipped(&self, s: &ImuSample) -> bool {
        s.gyro_rps.iter().any(|w| w.abs() >= self.threshold_rps)
    }

    /// Feeds one sample and returns how many are ready, in time order, for [`Self::ready`]: none
    /// while a run is held, the whole run and the samples after it when it ends, else `s` itself.
    pub fn push(&mut self, s: ImuSample) -> usize {
        self.out_len = 0;
        self.push_inner(s);
        self.out_len
    }

    fn emit(&mut self, e: ImuSample) {
        // At most the run, the sample after it and `s`: MAX_RUN + 2.
        if let Some(slot) = self.out.get_mut(self.out_len) {
            *slot = e;
            self.out_len += 1;
        }
    }

    /// The `k`-th sample made ready by the last [`Self::push`] (`k` below what it returned; an
    /// empty sample otherwise).
    pub fn ready(&self, k: usize) -> ImuSample {
        if k < self.out_len { self.out[k] } else { EMPTY }
    }

    fn push_inner(&mut self, s: ImuSample) {
        if let Some(b) = self.after.take() {
            // `s` gives the slope after the run: reconstruct, release the run and `b`.
            self.reconstruct(&b, &s);
            for k in 0..self.run_len {
                self.emit(self.run[k]);
            }
            self.run_len = 0;
            self.remember(b);
            self.emit(b);
        }
        if self.clipped(&s) {
            if self.run_len == MAX_RUN || self.before[1].is_none() {
                // Too long, or no history to start from: released as measured.
                for k in 0..self.run_len {
                    self.emit(self.run[k]);
                }
                self.run_len = 0;
                self.before = [None; 2];
                self.emit(s);
                return;
            }
            self.run[self.run_len] = s;
            self.run_len += 1;
            return;
        }
        if self.run_len > 0 {
            self.after = Some(s);
            return;
        }
        self.remember(s);
        self.emit(s);
    }

    fn remember(&mut self, s: ImuSample) {
        self.before = [self.before[1], Some(s)];
    }

    /// Each clipped axis of the held run: a cubic Hermite curve from the last sample before it
    /// (`a`, slope from the one before) to the first after it (`b`, slope to `c`).
    fn reconstruct(&mut self, b: &ImuSample, c: &ImuSample) {
        let (Some(a0), Some(a)) = (self.before[0], self.before[1]) else { return };
        let span = b.t_s - a.t_s;
        if !(span > 0.0 && a.t_s > a0.t_s && c.t_s > b.t_s) {
            return;
        }
        for axis in 0..3 {
            if !self.run[..self.run_len].iter().any(|s| s.gyro_rps[axis].abs() >= self.threshold_rps) {
                continue;
            }
            let (ga, gb) = (a.gyro_rps[axis], b.gyro_rps[axis]);
            let s0 = (ga - a0.gyro_rps[axis]) / (a.t_s - a0.t_s);
            let s1 = (c.gyro_rps[axis] - gb) / (c.t_s - b.t_s);
            for k in 0..self.run_len {
                let g = self.run[k].gyro_rps[axis];
                let u = (self.run[k].t_s - a.t_s) / span;
                let (u2, u3) = (u * u, u * u * u);
                let h = (2.0 * u3 - 3.0 * u2 + 1.0) * ga + (u3 - 2.0 * u2 + u) * span * s0 + (-2.0 * u3 + 3.0 * u2) * gb + (u3 - u2) * span * s1;
                // Only ever raise a clipped rate, in its own direction.
                if g.abs() >= self.threshold_rps && h.is_finite() && h * g > 0.0 && h.abs() > g.abs() {
                    self.run[k].gyro_rps[axis] = h;
                    self.reconstructed += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, w: f64) -> ImuSample {
        ImuSample { t_s: t, accel_mps2: Vector3::new(0.0, 0.0, 9.8), gyro_rps: Vector3::new(0.1, w, -0.2), dt_s: 0.005 }
    }

    fn run(d: &mut GyroDesaturator, input: &[ImuSample]) -> Vec<ImuSample> {
        let mut out = Vec::new();
        for s in input {
            for k in 0..d.push(*s) {
                out.push(d.ready(k));
            }
        }
        out
    }

    #[test]
    fn a_clipped_peak_is_restored_and_every_sample_comes_out_once_in_order() {
        // A 10 rad/s half-sine pitch swing of 0.3 s seen by a ±500 °/s gyroscope (clipped
        // for about 90 ms), then still.
        let range = 500f64.to_radians();
        let truth: Vec<f64> = (0..80).map(|k| if k < 60 { 10.0 * (std::f64::consts::PI * k as f64 / 59.0).sin() } else { 0.0 }).collect();
        let clipped: Vec<ImuSample> = truth.iter().enumerate().map(|(k, w)| sample(k as f64 * 0.005, w.min(range))).collect();
        let mut d = GyroDesaturator::new(range);
        let out = run(&mut d, &clipped);
        assert_eq!(out.len(), clipped.len());
        assert!(out.windows(2).all(|w| w[1].t_s > w[0].t_s));
        let err = |k: usize, s: &ImuSample| (s.gyro_rps.y - truth[k]).abs();
        let before: f64 = clipped.iter().enumerate().take(out.len()).map(|(k, s)| err(k, s)).sum();
        let after: f64 = out.iter().enumerate().map(|(k, s)| err(k, s)).sum();
        // Summed absolute error: the plateau's against the reconstruction's.
        assert!(after < 0.1 * before, "{after} {before}");
        assert!(d.reconstructed() > 0 && out.iter().all(|s| s.gyro_rps.x == 0.1 && s.gyro_rps.z == -0.2));
    }

    #[test]
    fn off_without_a_range_and_long_runs_pass_as_measured() {
        let input: Vec<ImuSample> = (0..100).map(|k| sample(k as f64 * 0.005, if (10..90).contains(&k) { 9.0 } else { 1.0 })).collect();
        for range in [0.0, f64::NAN, -1.0] {
            let mut d = GyroDesaturator::new(range);
            assert_eq!(run(&mut d, &input), input);
        }
        let mut d = GyroDesaturator::new(9.0);
        let out = run(&mut d, &input);
        assert_eq!(out, input, "an 80-sample run is longer than MAX_RUN");
        assert_eq!(d.reconstructed(), 0);
    }
}
