//! Gyroscope bias as the mean rate over a static interval, found by a streaming static detector.
//!
//! Time is cut into windows of `window_s`. A window is *static* when the mean gyroscope norm in it
//! is below `gyro_max_rps` and the standard deviation of the accelerometer norm is below
//! `accel_norm_std_max_mps2` (a moving hand changes both). Consecutive static windows form an
//! interval; intervals of at least `min_duration_s` are candidates and the detector keeps the
//! longest (or the first, see [`IntervalChoice`]). The bias is the mean gyroscope reading over the
//! chosen interval: while the device is still, the true rate averages to zero (hand tremor
//! oscillates about a pose), so the mean is the sensor's bias.
//!
//! Memory is constant: per window and per interval only sums are kept.

use super::CalibrationError;
use crate::sample::Sample;
use nalgebra::Vector3;
use serde::Serialize;

/// Which static interval the detector reports when there are several.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum IntervalChoice {
    /// The longest one (ties: the earlier). More samples, a better mean.
    #[default]
    Longest,
    /// The first one long enough.
    First,
}

/// Settings of [`StaticDetector`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticDetectorSettings {
    /// Window length, s. Default 0.5 s: long enough for a meaningful spread of the accelerometer
    /// norm (25 samples at 50 Hz), short enough to end an interval within half a second of motion.
    pub window_s: f64,
    /// Largest mean gyroscope norm of a static window, rad/s. Default 0.25 rad/s (14°/s): a phone
    /// *held* still in front of the face sways by a few °/s (0.03–0.2 rad/s on the IPIN 2023 logs),
    /// while deliberate motion is 1–9 rad/s. Gyroscope biases of phones (< 0.05 rad/s) stay well below it.
    pub gyro_max_rps: f64,
    /// Largest standard deviation of the accelerometer norm within a static window, m/s².
    /// Default 0.5 m/s² (5 % of g): hand tremor gives 0.05–0.4 m/s², motion several m/s².
    pub accel_norm_std_max_mps2: f64,
    /// Shortest static interval that counts, s. Default 5 s: enough samples (500 at 100 Hz) that
    /// the mean of the sway averages out to well below the bias.
    pub min_duration_s: f64,
    /// Fewest samples of each sensor in a window for it to be judged (fewer: not static, a gap).
    /// Default 5.
    pub min_samples_per_window: u32,
    /// Which interval to keep. Default [`IntervalChoice::Longest`].
    pub choice: IntervalChoice,
}

impl Default for StaticDetectorSettings {
    fn default() -> Self {
        Self {
            window_s: 0.5,
            gyro_max_rps: 0.25,
            accel_norm_std_max_mps2: 0.5,
            min_duration_s: 5.0,
            min_samples_per_window: 5,
            choice: IntervalChoice::Longest,
        }
    }
}

/// Gyroscope correction: `ω' = ω − bias`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GyroCalibration {
    /// Bias, rad/s, device frame.
    pub bias_rps: Vector3<f64>,
}

impl GyroCalibration {
    /// Corrects one reading, rad/s.
    pub fn apply(&self, gyro_rps: &Vector3<f64>) -> Vector3<f64> {
        gyro_rps - self.bias_rps
    }
}

/// A detected static interval and the means over it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticInterval {
    /// Start (beginning of its first window), s.
    pub start_s: f64,
    /// End (end of its last window), s.
    pub end_s: f64,
    /// Mean gyroscope reading over the interval: the bias, rad/s.
    pub mean_gyro_rps: Vector3<f64>,
    /// Mean accelerometer reading: gravity's reaction ("up") in the device frame, m/s².
    pub mean_accel_mps2: Vector3<f64>,
    /// Gyroscope samples in the interval.
    pub gyro_samples: u64,
    /// Accelerometer samples in the interval.
    pub accel_samples: u64,
}

impl StaticInterval {
    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
    /// The gyroscope calibration this interval gives.
    pub fn calibration(&self) -> GyroCalibration {
        GyroCalibration { bias_rps: self.mean_gyro_rps }
    }
}

/// Counters of the detector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StaticDetectorDiagnostics {
    /// Windows judged.
    pub windows: u64,
    /// Windows judged static.
    pub static_windows: u64,
    /// Static intervals of at least `min_duration_s` found.
    pub intervals: u64,
    /// Samples rejected: a component NaN or infinite, or a non-finite time.
    pub rejected_non_finite: u64,
    /// Samples rejected: time stamp before the current window (out of order).
    pub rejected_out_of_order: u64,
}

/// Sums over a window or an interval.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sums {
    gyro_n: u64,
    gyro_sum: Vector3<f64>,
    gyro_norm_sum: f64,
    accel_n: u64,
    accel_sum: Vector3<f64>,
    accel_norm_sum: f64,
    accel_norm_sq_sum: f64,
}

impl Sums {
    fn add(&mut self, o: &Sums) {
        self.gyro_n += o.gyro_n;
        self.gyro_sum += o.gyro_sum;
        self.gyro_norm_sum += o.gyro_norm_sum;
        self.accel_n += o.accel_n;
        self.accel_sum += o.accel_sum;
        self.accel_norm_sum += o.accel_norm_sum;
        self.accel_norm_sq_sum += o.accel_norm_sq_sum;
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Run {
    start_s: f64,
    end_s: f64,
    sums: Sums,
}

impl Run {
    fn interval(&self) -> StaticInterval {
        StaticInterval {
            start_s: self.start_s,
            end_s: self.end_s,
            mean_gyro_rps: self.sums.gyro_sum / self.sums.gyro_n.max(1) as f64,
            mean_accel_mps2: self.sums.accel_sum / self.sums.accel_n.max(1) as f64,
            gyro_samples: self.sums.gyro_n,
            accel_samples: self.sums.accel_n,
        }
    }
}

/// Streaming static-interval detector and gyroscope bias estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticDetector {
    settings: StaticDetectorSettings,
    /// Start of the first window, set by the first sample.
    origin_s: Option<f64>,
    window_index: i64,
    window: Sums,
    run: Option<Run>,
    best: Option<Run>,
    diagnostics: StaticDetectorDiagnostics,
}

impl StaticDetector {
    /// A detector with `settings`.
    pub fn new(settings: StaticDetectorSettings) -> Self {
        Self {
            settings,
            origin_s: None,
            window_index: 0,
            window: Sums::default(),
            run: None,
            best: None,
            diagnostics: StaticDetectorDiagnostics::default(),
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &StaticDetectorSettings {
        &self.settings
    }

    /// Counters so far.
    pub fn diagnostics(&self) -> &StaticDetectorDiagnostics {
        &self.diagnostics
    }

    /// Feeds a sample; other kinds than accelerometer and gyroscope are ignored.
    pub fn update(&mut self, sample: &Sample) {
        match sample {
            Sample::Gyro(g) => self.update_gyro(g.t_s, &g.gyro_rps),
            Sample::Accel(a) => self.update_accel(a.t_s, &a.accel_mps2),
            _ => {}
        }
    }

    /// Feeds a gyroscope reading (rad/s) at `t_s`.
    pub fn update_gyro(&mut self, t_s: f64, gyro_rps: &Vector3<f64>) {
        if !(t_s.is_finite() && gyro_rps.iter().all(|v| v.is_finite())) {
            self.diagnostics.rejected_non_finite += 1;
            return;
        }
        if self.advance(t_s) {
            self.window.gyro_n += 1;
            self.window.gyro_sum += gyro_rps;
            self.window.gyro_norm_sum += gyro_rps.norm();
        }
    }

    /// Feeds an accelerometer reading (m/s²) at `t_s`.
    pub fn update_accel(&mut self, t_s: f64, accel_mps2: &Vector3<f64>) {
        if !(t_s.is_finite() && accel_mps2.iter().all(|v| v.is_finite())) {
            self.diagnostics.rejected_non_finite += 1;
            return;
        }
        if self.advance(t_s) {
            let n = accel_mps2.norm();
            self.window.accel_n += 1;
            self.window.accel_sum += accel_mps2;
            self.window.accel_norm_sum += n;
            self.window.accel_norm_sq_sum += n * n;
        }
    }

    fn window_len_s(&self) -> f64 {
        // A non-positive or NaN window would never close: fall back to the documented default.
        let w = self.settings.window_s;
        if w.is_finite() && w > 0.0 { w } else { StaticDetectorSettings::default().window_s }
    }

    /// Moves to the window holding `t_s`, closing the windows before it. False when `t_s` lies
    /// before the current window (rejected, counted).
    fn advance(&mut self, t_s: f64) -> bool {
        let w = self.window_len_s();
        let origin = *self.origin_s.get_or_insert(t_s);
        let k = ((t_s - origin) / w).floor() as i64;
        if k < self.window_index {
            self.diagnostics.rejected_out_of_order += 1;
            return false;
        }
        if k > self.window_index {
            self.close_window();
            // Windows skipped entirely had no samples: a gap ends any run.
            if k > self.window_index + 1 {
                self.end_run();
            }
            self.window_index = k;
        }
        true
    }

    fn window_is_static(&self, s: &Sums) -> bool {
        let min_n = self.settings.min_samples_per_window.max(2) as u64;
        if s.gyro_n < min_n || s.accel_n < min_n {
            return false;
        }
        let gyro_mean = s.gyro_norm_sum / s.gyro_n as f64;
        let n = s.accel_n as f64;
        let mean = s.accel_norm_sum / n;
        let var = (s.accel_norm_sq_sum / n - mean * mean).max(0.0);
        gyro_mean < self.settings.gyro_max_rps && var.sqrt() < self.settings.accel_norm_std_max_mps2
    }

    fn close_window(&mut self) {
        let w = self.window_len_s();
        let origin = self.origin_s.unwrap_or(0.0);
        let start = origin + self.window_index as f64 * w;
        let sums = std::mem::take(&mut self.window);
        self.diagnostics.windows += 1;
        if self.window_is_static(&sums) {
            self.diagnostics.static_windows += 1;
            let run = self.run.get_or_insert(Run { start_s: start, end_s: start, sums: Sums::default() });
            run.end_s = start + w;
            run.sums.add(&sums);
        } else {
            self.end_run();
        }
    }

    fn end_run(&mut self) {
        if let Some(run) = self.run.take() {
            if run.end_s - run.start_s >= self.settings.min_duration_s {
                self.diagnostics.intervals += 1;
                self.best = Some(self.better(self.best, run));
            }
        }
    }

    fn better(&self, best: Option<Run>, run: Run) -> Run {
        match (best, self.settings.choice) {
            (None, _) => run,
            (Some(b), IntervalChoice::First) => b,
            (Some(b), IntervalChoice::Longest) => {
                if run.end_s - run.start_s > b.end_s - b.start_s {
                    run
                } else {
                    b
                }
            }
        }
    }

    /// The chosen static interval so far (the run in progress counts, the open window does not).
    pub fn result(&self) -> Result<StaticInterval, CalibrationError> {
        let mut best = self.best;
        if let Some(run) = self.run {
            if run.end_s - run.start_s >= self.settings.min_duration_s {
                best = Some(self.better(best, run));
            }
        }
        best.map(|r| r.interval())
            .ok_or(CalibrationError::NoStaticInterval { min_duration_s: self.settings.min_duration_s })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 100 Hz gyro and 50 Hz accel; moving (large rates) outside `[still_from, still_to)`.
    fn feed(d: &mut StaticDetector, bias: Vector3<f64>, still_from: f64, still_to: f64, end: f64) {
        let mut t = 0.0;
        let mut i = 0u64;
        while t < end {
            let still = t >= still_from && t < still_to;
            let wobble = if still { 0.0 } else { 3.0 * (7.0 * t).sin() };
            d.update_gyro(t, &(bias + Vector3::new(wobble, -wobble, 0.5 * wobble)));
            if i.is_multiple_of(2) {
                let a = Vector3::new(0.0, 9.81, 0.0) + Vector3::new(0.0, 2.0 * wobble, wobble);
                d.update_accel(t, &a);
            }
            i += 1;
            t = i as f64 * 0.01;
        }
    }

    #[test]
    fn finds_interval_and_bias() {
        let bias = Vector3::new(0.01, -0.02, 0.005);
        let mut d = StaticDetector::new(StaticDetectorSettings::default());
        feed(&mut d, bias, 10.0, 30.0, 40.0);
        let s = d.result().unwrap();
        // Window edges are at multiples of 0.5 s: the interval is found to within one window.
        assert!((s.start_s - 10.0).abs() <= 0.5 && (s.end_s - 30.0).abs() <= 0.5, "{s:?}");
        assert!((s.mean_gyro_rps - bias).norm() < 1e-12);
        assert!((s.calibration().apply(&bias)).norm() < 1e-12);
        assert!((s.mean_accel_mps2.y - 9.81).abs() < 1e-9);
    }

    #[test]
    fn longest_and_first() {
        let run = |choice| {
            let mut d = StaticDetector::new(StaticDetectorSettings { choice, ..Default::default() });
            feed(&mut d, Vector3::zeros(), 5.0, 12.0, 14.0); // 7 s still
            let mut d2 = d.clone();
            // continue with a second, longer still interval by feeding shifted times
            let mut t = 14.0;
            while t < 40.0 {
                let still = t >= 20.0;
                let w = if still { 0.0 } else { 3.0 };
                d2.update_gyro(t, &Vector3::new(w, 0.0, 0.0));
                d2.update_accel(t, &Vector3::new(0.0, 9.81, w));
                t += 0.01;
            }
            d2.result().unwrap()
        };
        assert!(run(IntervalChoice::Longest).start_s >= 19.5);
        assert!(run(IntervalChoice::First).start_s < 6.0);
    }

    #[test]
    fn rejects_and_reports_absence() {
        let mut d = StaticDetector::new(StaticDetectorSettings::default());
        feed(&mut d, Vector3::zeros(), 0.0, 3.0, 10.0); // only 3 s still
        assert!(matches!(d.result(), Err(CalibrationError::NoStaticInterval { .. })));
        d.update_gyro(f64::NAN, &Vector3::zeros());
        d.update_gyro(1.0, &Vector3::new(f64::INFINITY, 0.0, 0.0));
        d.update_gyro(0.0, &Vector3::zeros());
        assert_eq!(d.diagnostics().rejected_non_finite, 2);
        assert_eq!(d.diagnostics().rejected_out_of_order, 1);
    }
}
