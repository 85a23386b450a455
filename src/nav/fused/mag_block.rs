//! Quasi-static magnetometer blocks (Afzal et al.): per block of
//! [`MagnetometerSettings::block_s`], the field's norm and dip must be steady and the heading it
//! gives in the attitude's frame constant (the field's change in the device frame is what the
//! gyroscope's rotation explains); such a block proposes one measurement of the heading offset,
//! a disturbed one none. Then the first heading waits for blocks that agree, and later blocks
//! are spaced in time.

use super::config::{MagnetometerSettings, MAX_AGREE_BLOCKS};
use crate::heading::wrap_pi;
use nalgebra::Vector3;

/// A quasi-static block's measurement of the heading offset: `z = δ + μ + v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MagMeasurement {
    /// The offset from the attitude's frame to the navigation frame's north, rad.
    pub offset_rad: f64,
    /// Its noise (1σ), rad.
    pub sd_rad: f64,
}

/// Sums over one block.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    t0: f64,
    n: u32,
    sc: f64,
    ss: f64,
    norm: f64,
    norm2: f64,
    dip: f64,
    dip2: f64,
}

/// The block accumulator, and what the heading's acquisition from blocks remembers.
#[derive(Debug, Clone)]
pub(super) struct MagBlocks {
    block: Sums,
    /// Blocks refused as not quasi-static.
    pub(super) disturbed: u64,
    candidates: [f64; MAX_AGREE_BLOCKS],
    candidates_n: usize,
    /// Time of the last block considered for an update, s.
    pub(super) last_s: f64,
}

impl Default for MagBlocks {
    fn default() -> Self {
        Self { block: Sums { t0: f64::NAN, ..Default::default() }, disturbed: 0, candidates: [0.0; MAX_AGREE_BLOCKS], candidates_n: 0, last_s: f64::NEG_INFINITY }
    }
}

/// The angle from the attitude's frame to magnetic north (`declination_rad` added) that one
/// field sample `w` (attitude east-north-up, µT) gives, rad: the offset a block averages.
pub(super) fn field_offset_rad(w: &Vector3<f64>, declination_rad: f64) -> f64 {
    // Magnetic north lies along +y of ENU: the attitude frame is off by π/2 − (field azimuth).
    std::f64::consts::FRAC_PI_2 - w.y.atan2(w.x) + declination_rad
}

impl MagBlocks {
    /// One field sample at `t_s` in the attitude's east-north-up frame, µT (`declination_rad`
    /// added to its heading): a measurement when it completes a quasi-static block.
    pub(super) fn push(&mut self, s: &MagnetometerSettings, t_s: f64, w: &Vector3<f64>, declination_rad: f64) -> Option<MagMeasurement> {
        let horiz = w.x.hypot(w.y);
        let norm = w.norm();
        if horiz.is_nan() || horiz <= 1e-6 || !norm.is_finite() {
            return None;
        }
        let offset = field_offset_rad(w, declination_rad);
        let dip = (-w.z).atan2(horiz);
        let m = &mut self.block;
        if !m.t0.is_finite() {
            *m = Sums { t0: t_s, ..Default::default() };
        }
        m.n += 1;
        m.sc += offset.cos();
        m.ss += offset.sin();
        m.norm += norm;
        m.norm2 += norm * norm;
        m.dip += dip;
        m.dip2 += dip * dip;
        if t_s - m.t0 < s.block_s {
            return None;
        }
        let blk = *m;
        *m = Sums { t0: t_s, ..Default::default() };
        if blk.n < 5 {
            return None;
        }
        let n = blk.n as f64;
        let sd = |s: f64, s2: f64| (s2 / n - (s / n).powi(2)).max(0.0).sqrt();
        let norm_rel = sd(blk.norm, blk.norm2) / (blk.norm / n);
        let dip_sd = sd(blk.dip, blk.dip2);
        let r = (blk.sc.hypot(blk.ss) / n).min(1.0);
        // Circular standard deviation √(−2 ln R).
        let heading_sd = (-2.0 * r.max(1e-12).ln()).sqrt();
        let quasi_static = norm_rel < s.norm_sd && dip_sd < s.dip_sd_deg.to_radians() && heading_sd < s.heading_sd_deg.to_radians();
        if !quasi_static {
            self.disturbed += 1;
            return None;
        }
        Some(MagMeasurement { offset_rad: blk.ss.atan2(blk.sc), sd_rad: s.noise_deg.to_radians() })
    }

    /// Whether a block at `t_s` may be used: always before the first heading, afterwards
    /// [`MagnetometerSettings::min_interval_s`] after the last one used (which `t_s` becomes).
    pub(super) fn spaced(&mut self, s: &MagnetometerSettings, t_s: f64, heading_known: bool) -> bool {
        if heading_known && t_s - self.last_s < s.min_interval_s {
            return false;
        }
        self.last_s = t_s;
        true
    }

    /// Before the first heading: keeps `z` among the candidates, and gives their circular mean
    /// once the last [`MagnetometerSettings::agree_blocks`] agree within
    /// [`MagnetometerSettings::agree_deg`] (the candidates are then cleared).
    pub(super) fn agree(&mut self, s: &MagnetometerSettings, z: f64) -> Option<f64> {
        let n = s.agree_blocks;
        self.candidates.copy_within(1..MAX_AGREE_BLOCKS, 0);
        self.candidates[MAX_AGREE_BLOCKS - 1] = z;
        self.candidates_n = (self.candidates_n + 1).min(MAX_AGREE_BLOCKS);
        if self.candidates_n < n {
            return None;
        }
        let last = &self.candidates[MAX_AGREE_BLOCKS - n..];
        let (sc, ss) = last.iter().fold((0.0, 0.0), |(c, s), v| (c + v.cos(), s + v.sin()));
        let mean = ss.atan2(sc);
        let agree = last.iter().all(|v| wrap_pi(v - mean).abs() < s.agree_deg.to_radians());
        if agree {
            self.candidates_n = 0;
        }
        agree.then_some(mean)
    }

    /// Forgets the candidates (a block was fused).
    pub(super) fn clear(&mut self) {
        self.candidates_n = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A field of 40 µT with 60° dip whose horizontal part is `yaw` clockwise of +y: the
    /// attitude frame is off north by `yaw`.
    fn field(yaw: f64) -> Vector3<f64> {
        let (h, v) = (40.0 * 60f64.to_radians().cos(), -40.0 * 60f64.to_radians().sin());
        Vector3::new(h * yaw.sin(), h * yaw.cos(), v)
    }

    #[test]
    fn a_steady_block_measures_the_offset_and_a_turning_one_is_refused() {
        let s = MagnetometerSettings::default();
        let mut m = MagBlocks::default();
        let got: Vec<_> = (0..=50).filter_map(|i| m.push(&s, i as f64 * 0.02, &field(0.3), 0.0)).collect();
        assert_eq!(got.len(), 1);
        assert!((got[0].offset_rad - 0.3).abs() < 1e-9 && (got[0].sd_rad - 20f64.to_radians()).abs() < 1e-12, "{got:?}");
        // The field swinging through 20° within the next block.
        let turning = (51..=101).filter_map(|i| m.push(&s, i as f64 * 0.02, &field(0.3 + 0.007 * (i - 51) as f64), 0.0)).count();
        assert_eq!((turning, m.disturbed), (0, 1));
        // No horizontal field: nothing.
        assert!(m.push(&s, 3.0, &Vector3::new(0.0, 0.0, -40.0), 0.0).is_none());
    }

    #[test]
    fn the_first_heading_waits_for_agreeing_blocks_and_later_ones_are_spaced() {
        let s = MagnetometerSettings::default();
        let mut m = MagBlocks::default();
        assert_eq!(m.agree(&s, 0.1), None);
        assert_eq!(m.agree(&s, 1.0), None);
        // 0.1, 1.0, 0.12: the second is 0.5 rad off their mean.
        assert_eq!(m.agree(&s, 0.12), None);
        assert_eq!(m.agree(&s, 0.14), None);
        let mean = m.agree(&s, 0.13).unwrap();
        assert!((mean - 0.13).abs() < 0.01, "{mean}");
        assert!(m.spaced(&s, 10.0, true) && !m.spaced(&s, 11.0, true) && m.spaced(&s, 11.0, false) && m.spaced(&s, 13.5, true));
    }
}
