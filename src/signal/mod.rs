//! Signal conditioning: small streaming filters with constant memory, allocated once at
//! construction (no allocation per sample).
//!
//! [`Ewma`] and [`MovingAverage`] are here; [`median`] (running median), [`lowpass`]
//! (Butterworth biquad), [`standardize`] (z-scores with stored statistics), [`resample`]
//! (asynchronous streams onto one grid) and [`desaturate`] (a clipped gyroscope rebuilt) are
//! submodules.

pub mod desaturate;
pub mod lowpass;
pub mod median;
pub mod resample;
pub mod standardize;

/// Exponentially weighted moving average: `E_t = α·Y_t + (1 − α)·E_{t−1}`, seeded by the first input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ewma {
    alpha: f64,
    value: Option<f64>,
}

impl Ewma {
    /// A new average with smoothing factor `alpha` (clamped to `[0, 1]`; NaN becomes 1).
    pub fn new(alpha: f64) -> Self {
        let alpha = if alpha.is_nan() { 1.0 } else { alpha.clamp(0.0, 1.0) };
        Self { alpha, value: None }
    }
    /// Adds `y` and returns the new average.
    pub fn update(&mut self, y: f64) -> f64 {
        let v = match self.value {
            None => y,
            Some(e) => self.alpha * y + (1.0 - self.alpha) * e,
        };
        self.value = Some(v);
        v
    }
    /// Current average, `None` before the first input.
    pub fn value(&self) -> Option<f64> {
        self.value
    }
}

/// Moving average over the last `len` inputs (a ring buffer allocated once).
#[derive(Debug, Clone, PartialEq)]
pub struct MovingAverage {
    buf: Vec<f64>,
    next: usize,
    filled: usize,
    sum: f64,
}

impl MovingAverage {
    /// A moving average over `len` samples (at least 1).
    pub fn new(len: usize) -> Self {
        Self { buf: vec![0.0; len.max(1)], next: 0, filled: 0, sum: 0.0 }
    }
    /// Adds `y` and returns the mean of the samples in the window.
    pub fn update(&mut self, y: f64) -> f64 {
        let n = self.buf.len();
        if self.filled == n {
            self.sum -= self.buf[self.next];
        } else {
            self.filled += 1;
        }
        self.buf[self.next] = y;
        self.sum += y;
        self.next = (self.next + 1) % n;
        // Re-sum once per wrap so that floating-point drift cannot build up.
        if self.next == 0 {
            self.sum = self.buf.iter().sum();
        }
        self.sum / self.filled as f64
    }
    /// Window length in samples.
    pub fn len(&self) -> usize {
        self.buf.len()
    }
    /// True before the first input.
    pub fn is_empty(&self) -> bool {
        self.filled == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn ewma_follows_formula() {
        let mut e = Ewma::new(0.5);
        assert_eq!(e.update(2.0), 2.0);
        assert_eq!(e.update(4.0), 3.0);
        assert_eq!(Ewma::new(f64::NAN).update(1.0), 1.0);
    }
    #[test]
    fn moving_average_windows() {
        let mut m = MovingAverage::new(3);
        assert_eq!(m.update(3.0), 3.0);
        assert_eq!(m.update(6.0), 4.5);
        assert_eq!(m.update(9.0), 6.0);
        assert_eq!(m.update(12.0), 9.0);
        assert_eq!(MovingAverage::new(0).len(), 1);
    }
}
