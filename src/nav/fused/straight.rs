//! Straight stretches for heuristic drift elimination (Borenstein et al.): the last
//! [`StraightSettings::steps`] step headings agreeing within [`StraightSettings::sd_deg`] make a
//! stretch; the stretches' 4θ circular mean learns the building's dominant direction, and a
//! stretch within [`StraightSettings::capture_deg`] of it proposes a measurement of the drift.
//! Diagonals and curved walking are left alone.

use super::config::StraightSettings;
use crate::heading::straight::StraightRun;
use crate::heading::wrap_pi;
use std::f64::consts::FRAC_PI_2;

/// Straight steps kept for the dominant direction's mode.
const STRAIGHT_RING: usize = 64;

/// A stretch's measurement of the drift: the walking heading less the dominant direction
/// should be a multiple of 90°, `h = (δ: 1, θ: −1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DriftMeasurement {
    /// The innovation, rad (minus the stretch's offset from the nearest dominant direction).
    pub innovation_rad: f64,
    /// Its noise variance, rad².
    pub variance: f64,
}

/// The stretch detector and what it learnt of the dominant direction.
#[derive(Debug, Clone)]
pub(super) struct StraightStretches {
    /// The last step headings.
    recent: StraightRun,
    /// Sums of cos 4θ and sin 4θ of the stretches' headings, and their count.
    c4: f64,
    s4: f64,
    n4: u64,
    /// The last stretches' headings (navigation frame), for the dominant direction's mode.
    ring: [f64; STRAIGHT_RING],
    ring_n: usize,
    ring_i: usize,
}

impl Default for StraightStretches {
    fn default() -> Self {
        Self { recent: StraightRun::default(), c4: 0.0, s4: 0.0, n4: 0, ring: [0.0; STRAIGHT_RING], ring_n: 0, ring_i: 0 }
    }
}

impl StraightStretches {
    /// The step just taken, walking heading `psi` (rad): the stretch's mean heading when the
    /// last steps make one (drift elimination enabled), counted into the dominant direction;
    /// `learning` keeps it for the direction's mode too.
    pub(super) fn push(&mut self, s: &StraightSettings, psi: f64, learning: bool) -> Option<f64> {
        let mean = self.recent.push(psi, s.steps, s.sd_deg.to_radians()).filter(|_| s.enabled)?;
        self.c4 += (4.0 * mean).cos();
        self.s4 += (4.0 * mean).sin();
        self.n4 += 1;
        if learning {
            self.ring[self.ring_i] = mean;
            self.ring_i = (self.ring_i + 1) % STRAIGHT_RING;
            self.ring_n = (self.ring_n + 1).min(STRAIGHT_RING);
        }
        Some(mean)
    }

    /// The dominant direction (modulo 90°, rad counter-clockwise from east), once enough
    /// stretches are concentrated about it.
    pub(super) fn dominant_rad(&self, s: &StraightSettings) -> Option<f64> {
        if self.n4 < s.min_steps as u64 || self.n4 == 0 {
            return None;
        }
        let r = self.c4.hypot(self.s4) / self.n4 as f64;
        (r >= s.min_concentration).then(|| self.s4.atan2(self.c4) / 4.0)
    }

    /// The dominant direction's mode: from `start`, the 4θ mean of the kept stretches within the
    /// capture angle of it, three times (a mean shift), so that diagonals and bends do not pull
    /// the direction the corridors give.
    pub(super) fn dominant_mode(&self, s: &StraightSettings, start: f64) -> f64 {
        let cap = s.capture_deg.to_radians();
        let mut d = start;
        for _ in 0..3 {
            let (mut c, mut sn, mut n) = (0.0, 0.0, 0);
            for &h in &self.ring[..self.ring_n] {
                let off = wrap_pi(h - d);
                if (off - (off / FRAC_PI_2).round() * FRAC_PI_2).abs() <= cap {
                    c += (4.0 * h).cos();
                    sn += (4.0 * h).sin();
                    n += 1;
                }
            }
            if n == 0 {
                break;
            }
            d = sn.atan2(c) / 4.0;
        }
        d
    }

    /// The drift measurement of a stretch of mean heading `mean` against the dominant
    /// direction `theta`; none for a diagonal.
    pub(super) fn measurement(s: &StraightSettings, mean: f64, theta: f64) -> Option<DriftMeasurement> {
        let nearest = theta + (wrap_pi(mean - theta) / FRAC_PI_2).round() * FRAC_PI_2;
        let off = wrap_pi(mean - nearest);
        (off.abs() <= s.capture_deg.to_radians()).then(|| DriftMeasurement { innovation_rad: -off, variance: s.noise_deg.to_radians().powi(2) })
    }

    /// The navigation frame turned by `angle`: the 4θ sums turn, and the kept stretches too
    /// while `learning` (they are read only to learn the direction).
    pub(super) fn turn(&mut self, angle: f64, learning: bool) {
        let (c, s) = ((4.0 * angle).cos(), (4.0 * angle).sin());
        (self.c4, self.s4) = (c * self.c4 - s * self.s4, s * self.c4 + c * self.s4);
        if learning {
            for h in self.ring[..self.ring_n].iter_mut() {
                *h = wrap_pi(*h + angle);
            }
        }
    }

    /// The recent step headings turned by `angle` (the first absolute heading).
    pub(super) fn turn_recent(&mut self, angle: f64) {
        self.recent.turn(angle);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_steps_learn_the_corridors_and_a_diagonal_is_left_alone() {
        let s = StraightSettings::default();
        let mut st = StraightStretches::default();
        let axis = 20f64.to_radians();
        let mut stretches = 0;
        // Corridors at 20° and 110°, with a degree of sway.
        for i in 0..60 {
            let h = axis + if i < 30 { 0.0 } else { FRAC_PI_2 } + 0.01 * ((i % 3) as f64 - 1.0);
            stretches += st.push(&s, h, true).is_some() as usize;
        }
        assert!(stretches >= 50, "{stretches}");
        let d = st.dominant_rad(&s).unwrap();
        assert!((d - axis).abs() < 0.01 && (st.dominant_mode(&s, d) - axis).abs() < 0.01, "{d}");
        let m = StraightStretches::measurement(&s, axis + FRAC_PI_2 + 0.05, axis).unwrap();
        assert!((m.innovation_rad + 0.05).abs() < 1e-12);
        assert!(StraightStretches::measurement(&s, axis + 0.7, axis).is_none());
        // Curved walking is no stretch; turning the frame turns what was learnt.
        let mut curve = StraightStretches::default();
        assert!((0..20).all(|i| curve.push(&s, 0.1 * i as f64, true).is_none()));
        st.turn(0.1, true);
        assert!((st.dominant_rad(&s).unwrap() - axis - 0.1).abs() < 0.01);
        let off = StraightSettings { enabled: false, ..s };
        assert!((0..10).all(|_| StraightStretches::default().push(&off, 0.0, true).is_none()));
    }
}
