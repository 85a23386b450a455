//! Still blocks: over a block of [`StillSettings::block_s`] with no step and low gyroscope and
//! accelerometer spread, the vertical rate measured is the gyroscope's bias (zero angular
//! rate). The block proposes that measurement; the filter applies it.

use super::config::StillSettings;
use nalgebra::Vector3;

/// A still block's measurement of the vertical gyroscope bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ZaruMeasurement {
    /// The mean vertical rate over the block, rad/s.
    pub rate_rps: f64,
    /// Its noise variance, (rad/s)².
    pub variance: f64,
}

/// Sums over one block.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    t0: f64,
    n_gyro: u32,
    gyro2: f64,
    sum_up: f64,
    n_acc: u32,
    acc: f64,
    acc2: f64,
    stepped: bool,
}

/// The still-block accumulator.
#[derive(Debug, Clone, Copy)]
pub(super) struct StillBlocks {
    block: Sums,
}

impl Default for StillBlocks {
    fn default() -> Self {
        Self { block: Sums { t0: f64::NAN, ..Default::default() } }
    }
}

impl StillBlocks {
    /// A step was taken: the block is not still.
    pub(super) fn on_step(&mut self) {
        self.block.stepped = true;
    }

    /// An accelerometer sample, m/s² (counted once a block has begun).
    pub(super) fn on_accel(&mut self, accel_mps2: &Vector3<f64>) {
        let b = &mut self.block;
        if b.t0.is_finite() {
            let a = accel_mps2.norm();
            b.n_acc += 1;
            b.acc += a;
            b.acc2 += a * a;
        }
    }

    /// A gyroscope sample at `t_s`, rad/s, with its vertical component `up_rps` (navigation
    /// frame): a measurement when it completes a still block.
    pub(super) fn on_gyro(&mut self, s: &StillSettings, t_s: f64, gyro_rps: &Vector3<f64>, up_rps: f64) -> Option<ZaruMeasurement> {
        let b = &mut self.block;
        if !b.t0.is_finite() {
            *b = Sums { t0: t_s, ..Default::default() };
        }
        b.n_gyro += 1;
        b.gyro2 += gyro_rps.norm_squared();
        b.sum_up += up_rps;
        if t_s - b.t0 < s.block_s {
            return None;
        }
        let blk = *b;
        *b = Sums { t0: t_s, ..Default::default() };
        let acc_sd = if blk.n_acc > 1 {
            let m = blk.acc / blk.n_acc as f64;
            (blk.acc2 / blk.n_acc as f64 - m * m).max(0.0).sqrt()
        } else {
            f64::INFINITY
        };
        let still = !blk.stepped && blk.n_gyro >= 5 && (blk.gyro2 / blk.n_gyro as f64).sqrt() < s.gyro_dps.to_radians() && acc_sd < s.accel_sd_mps2;
        still.then(|| ZaruMeasurement { rate_rps: blk.sum_up / blk.n_gyro as f64, variance: s.noise_dps.to_radians().powi(2) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` samples at 50 Hz from `t0_s`, with a gyroscope of `rate` rad/s about z and an
    /// accelerometer trembling by `acc_sd` m/s²; the measurements proposed.
    fn feed(b: &mut StillBlocks, t0_s: f64, n: usize, rate: f64, acc_sd: f64) -> Vec<ZaruMeasurement> {
        let s = StillSettings::default();
        let mut out = Vec::new();
        for i in 0..n {
            let t = t0_s + i as f64 * 0.02;
            b.on_accel(&Vector3::new(0.0, 0.0, 9.81 + if i % 2 == 0 { acc_sd } else { -acc_sd }));
            out.extend(b.on_gyro(&s, t, &Vector3::new(0.0, 0.0, rate), rate));
        }
        out
    }

    #[test]
    fn a_still_block_measures_the_rate_and_a_step_or_shaking_refuses_it() {
        let mut b = StillBlocks::default();
        let m = feed(&mut b, 0.0, 52, 0.003, 0.05);
        assert_eq!(m.len(), 1);
        assert!((m[0].rate_rps - 0.003).abs() < 1e-12 && (m[0].variance - 0.5f64.to_radians().powi(2)).abs() < 1e-15);
        b.on_step();
        assert!(feed(&mut b, 1.04, 50, 0.003, 0.05).is_empty());
        assert!(feed(&mut b, 2.04, 50, 0.003, 1.0).is_empty());
        assert!(feed(&mut b, 3.04, 50, 0.5, 0.05).is_empty());
        assert_eq!(feed(&mut b, 4.04, 50, 0.003, 0.05).len(), 1);
    }
}
