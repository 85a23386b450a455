//! Second-order Butterworth low-pass filter (one biquad).
//!
//! Coefficients and the filter come from the [`biquad`] crate (0.6, `no_std`, pure Rust, so it
//! builds for `wasm32-unknown-unknown`; a small, long-maintained crate with no other dependency
//! than `num-traits`): its `LowPass` type with `Q = 1/√2` is the bilinear-transform Butterworth
//! design with the cutoff pre-warped (RBJ cookbook), run in direct form II transposed, the form
//! with the best numerical behaviour for a fixed filter. The filter is primed with its first input
//! (state set to the steady state of a constant signal) so that it does not ring up from zero.

use biquad::{Biquad, Coefficients, DirectForm2Transposed, Hertz, Type, Q_BUTTERWORTH_F64};
use nalgebra::Vector3;
use serde::Serialize;

/// Settings of [`LowPass`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LowPassSettings {
    /// Cutoff (−3 dB) frequency, Hz. Default 5 Hz: above walking's step frequency and its first
    /// harmonics (1.5–4 Hz), below hand tremor and impact ringing.
    pub cutoff_hz: f64,
    /// Sample rate of the input, Hz (the filter assumes uniform sampling). Default 50 Hz.
    pub sample_rate_hz: f64,
}

impl Default for LowPassSettings {
    fn default() -> Self {
        Self { cutoff_hz: 5.0, sample_rate_hz: 50.0 }
    }
}

/// Why a filter could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LowPassError {
    /// The cutoff is not in `(0, sample_rate/2)` or the rate is not positive and finite.
    #[error("cutoff {cutoff_hz} Hz must lie in (0, {sample_rate_hz}/2) Hz")]
    OutOfRange {
        /// Requested cutoff, Hz.
        cutoff_hz: f64,
        /// Requested rate, Hz.
        sample_rate_hz: f64,
    },
}

/// Streaming second-order Butterworth low-pass of a scalar signal.
#[derive(Debug, Clone, Copy)]
pub struct LowPass {
    settings: LowPassSettings,
    coeffs: Coefficients<f64>,
    filter: DirectForm2Transposed<f64>,
    primed: bool,
    rejected: u64,
}

impl LowPass {
    /// A filter for `settings`, or why they are out of range.
    pub fn new(settings: LowPassSettings) -> Result<Self, LowPassError> {
        let err = LowPassError::OutOfRange { cutoff_hz: settings.cutoff_hz, sample_rate_hz: settings.sample_rate_hz };
        let (fc, fs) = (settings.cutoff_hz, settings.sample_rate_hz);
        if !(fs.is_finite() && fs > 0.0 && fc.is_finite() && fc > 0.0 && fc < fs / 2.0) {
            return Err(err);
        }
        let coeffs = Coefficients::<f64>::from_params(
            Type::LowPass,
            Hertz::<f64>::from_hz(fs).map_err(|_| err)?,
            Hertz::<f64>::from_hz(fc).map_err(|_| err)?,
            Q_BUTTERWORTH_F64,
        )
        .map_err(|_| err)?;
        Ok(Self { settings, coeffs, filter: DirectForm2Transposed::<f64>::new(coeffs), primed: false, rejected: 0 })
    }

    /// Settings in use.
    pub fn settings(&self) -> &LowPassSettings {
        &self.settings
    }

    /// Inputs rejected because they were NaN or infinite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Filters one input. A non-finite input is rejected (counted, state unchanged): `None`.
    pub fn update(&mut self, x: f64) -> Option<f64> {
        if !x.is_finite() {
            self.rejected += 1;
            return None;
        }
        if !self.primed {
            // Steady state of DF2T for a constant input x (DC gain 1): y = x.
            let c = &self.coeffs;
            self.filter.s2 = (c.b2 - c.a2) * x;
            self.filter.s1 = (c.b1 - c.a1) * x + self.filter.s2;
            self.primed = true;
        }
        Some(self.filter.run(x))
    }
}

/// Three [`LowPass`] filters, one per axis of a vector signal.
#[derive(Debug, Clone, Copy)]
pub struct LowPass3 {
    axes: [LowPass; 3],
}

impl LowPass3 {
    /// Filters for `settings`.
    pub fn new(settings: LowPassSettings) -> Result<Self, LowPassError> {
        let f = LowPass::new(settings)?;
        Ok(Self { axes: [f, f, f] })
    }

    /// Filters one vector; `None` (state unchanged) when a component is non-finite.
    pub fn update(&mut self, v: &Vector3<f64>) -> Option<Vector3<f64>> {
        if !v.iter().all(|x| x.is_finite()) {
            self.axes[0].rejected += 1;
            return None;
        }
        let mut out = Vector3::zeros();
        for i in 0..3 {
            out[i] = self.axes[i].update(v[i])?;
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain(f_hz: f64) -> f64 {
        let s = LowPassSettings { cutoff_hz: 5.0, sample_rate_hz: 100.0 };
        let mut lp = LowPass::new(s).unwrap();
        let w = 2.0 * std::f64::consts::PI * f_hz / s.sample_rate_hz;
        let out: Vec<f64> = (0..4000).map(|i| lp.update((w * i as f64).sin()).unwrap()).collect();
        let tail = &out[2000..];
        (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64 * 2.0).sqrt()
    }

    #[test]
    fn butterworth_response() {
        // Butterworth order 2: |H| = 1/sqrt(1 + (f/fc)^4) in the analogue prototype; the bilinear
        // transform squeezes the high end, so compare loosely away from Nyquist.
        assert!((gain(0.5) - 1.0).abs() < 0.01);
        assert!((gain(5.0) - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01);
        assert!(gain(20.0) < 1.0 / (1.0 + 16.0f64.powi(2)).sqrt() * 1.2);
    }

    #[test]
    fn primed_constant_passes_and_bad_input() {
        let mut lp = LowPass::new(LowPassSettings::default()).unwrap();
        assert!((lp.update(9.81).unwrap() - 9.81).abs() < 1e-12);
        assert!((lp.update(9.81).unwrap() - 9.81).abs() < 1e-12);
        assert_eq!(lp.update(f64::NAN), None);
        assert_eq!(lp.rejected(), 1);
        assert!(LowPass::new(LowPassSettings { cutoff_hz: 30.0, sample_rate_hz: 50.0 }).is_err());
        assert!(LowPass::new(LowPassSettings { cutoff_hz: f64::NAN, sample_rate_hz: 50.0 }).is_err());
        assert!(LowPass::new(LowPassSettings { cutoff_hz: 5.0, sample_rate_hz: -1.0 }).is_err());
        let mut l3 = LowPass3::new(LowPassSettings::default()).unwrap();
        let y = l3.update(&Vector3::new(0.0, 0.0, 9.81)).unwrap();
        assert!((y - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
        assert_eq!(l3.update(&Vector3::new(f64::NAN, 0.0, 0.0)), None);
    }
}
