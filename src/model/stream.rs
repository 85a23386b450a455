//! The sliding window over a live stream of resampled frames: the thesis's preprocessing,
//! streaming, with buffers allocated once.
//!
//! Each frame (one grid time of [`crate::signal::resample::Resampler`]) goes through a running
//! median per channel (`median_window` samples; the median of frames `j - h ..= j + h` is known
//! when frame `j + h` arrives, so the window lags the stream by `h` frames, 20 ms at 100 Hz
//! with 5 samples: the data set builder's centred median, causally), then into a ring of
//! `window` rows. Every `stride` frames, once the ring is full, a window is ready:
//! [`WindowStream::copy_window`] writes it standardised, oldest row first, for the network.
//! A frame more than 1.5 grid periods after the previous one (a dropout the resampler skipped)
//! restarts the window, as the data set builder never lets a window span a dropout.
//!
//! Each frame can carry one auxiliary angle (the attitude's forward heading, for the velocity
//! model's frame): [`WindowStream::aux_mean_rad`] is its circular mean over the window's frames.

use crate::signal::median::MedianFilter;

/// A window ready for the network: its first and last frame times (after the median's lag).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSpan {
    /// Time of the window's first row, s.
    pub start_s: f64,
    /// Time of the window's last row, s.
    pub end_s: f64,
}

/// Counters of a [`WindowStream`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct WindowDiagnostics {
    /// Frames pushed.
    pub frames: u64,
    /// Windows made ready.
    pub windows: u64,
    /// Restarts after a gap in the frames.
    pub restarts: u64,
}

/// Sliding window with median filter and standardisation.
#[derive(Debug, Clone)]
pub struct WindowStream {
    window: usize,
    channels: usize,
    stride: usize,
    period_s: f64,
    half: usize,
    medians: Vec<MedianFilter>,
    ring: Vec<f32>,
    aux: Vec<(f64, f64)>,
    head: usize,
    filled: usize,
    since: usize,
    seen: usize,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    last_t: Option<f64>,
    diagnostics: WindowDiagnostics,
}

impl WindowStream {
    /// A stream of `window` rows of `channels`, a window every `stride` frames at `rate_hz`,
    /// median over `median_window` (odd) frames, standardised by `mean`/`std` (one per channel).
    /// The caller checks the values ([`super::metadata::Metadata::check`] does for a model).
    pub fn new(window: usize, channels: usize, stride: usize, rate_hz: f64, median_window: usize, mean: &[f64], std: &[f64]) -> Self {
        let (window, channels) = (window.max(1), channels.max(1));
        WindowStream {
            window,
            channels,
            stride: stride.max(1),
            period_s: 1.0 / rate_hz,
            half: median_window / 2,
            medians: (0..channels).map(|_| MedianFilter::new(median_window.max(1))).collect(),
            ring: vec![0.0; window * channels],
            aux: vec![(0.0, 0.0); window],
            head: 0,
            filled: 0,
            since: 0,
            seen: 0,
            mean: (0..channels).map(|c| mean.get(c).copied().unwrap_or(0.0) as f32).collect(),
            inv_std: (0..channels).map(|c| (1.0 / std.get(c).copied().unwrap_or(1.0)) as f32).collect(),
            last_t: None,
            diagnostics: WindowDiagnostics::default(),
        }
    }

    /// Frames from one window to the next.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Counters so far.
    pub fn diagnostics(&self) -> &WindowDiagnostics {
        &self.diagnostics
    }

    fn restart(&mut self) {
        for m in &mut self.medians {
            m.clear();
        }
        self.filled = 0;
        self.since = 0;
        self.seen = 0;
        self.diagnostics.restarts += 1;
    }

    /// Pushes one frame at `t_s` (`values`: one per channel, the first `channels` used) with its
    /// auxiliary angle `aux_rad` (NaN: none). Returns the span of the window when one is ready.
    pub fn push_frame(&mut self, t_s: f64, values: &[f64], aux_rad: f64) -> Option<WindowSpan> {
        if values.len() < self.channels || !t_s.is_finite() || values[..self.channels].iter().any(|v| !v.is_finite()) {
            return None;
        }
        if let Some(last) = self.last_t {
            if t_s - last > 1.5 * self.period_s {
                self.restart();
            }
        }
        self.last_t = Some(t_s);
        self.diagnostics.frames += 1;
        self.seen += 1;
        let row = self.head * self.channels;
        for (c, &v) in values[..self.channels].iter().enumerate() {
            let med = self.medians[c].update(v).unwrap_or(v);
            self.ring[row + c] = ((med as f32) - self.mean[c]) * self.inv_std[c];
        }
        self.aux[self.head] = if aux_rad.is_finite() { (aux_rad.cos(), aux_rad.sin()) } else { (0.0, 0.0) };
        // The median of frame j is complete once frame j + h is in: before that, the row is
        // overwritten by the next frames (the ring only advances once h frames were seen).
        if self.seen <= self.half {
            return None;
        }
        self.head = (self.head + 1) % self.window;
        self.filled = (self.filled + 1).min(self.window);
        self.since += 1;
        if self.filled == self.window && self.since >= self.stride {
            self.since = 0;
            self.diagnostics.windows += 1;
            let end_s = t_s - self.half as f64 * self.period_s;
            return Some(WindowSpan { start_s: end_s - (self.window - 1) as f64 * self.period_s, end_s });
        }
        None
    }

    /// Writes the current window (standardised, oldest row first, `window × channels` values,
    /// time-major) into `out`; false (nothing written) when `out` has another length.
    pub fn copy_window(&self, out: &mut [f32]) -> bool {
        if out.len() != self.ring.len() {
            return false;
        }
        let split = self.head * self.channels;
        let n = self.ring.len() - split;
        out[..n].copy_from_slice(&self.ring[split..]);
        out[n..].copy_from_slice(&self.ring[..split]);
        true
    }

    /// Circular mean of the auxiliary angle over the window's frames, rad (`None` without one).
    pub fn aux_mean_rad(&self) -> Option<f64> {
        let (c, s) = self.aux.iter().fold((0.0, 0.0), |(c, s), a| (c + a.0, s + a.1));
        (c.hypot(s) > 1e-9).then(|| s.atan2(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_every_stride_in_time_order_and_restart_after_a_gap() {
        let mut w = WindowStream::new(4, 2, 2, 100.0, 1, &[0.0, 1.0], &[1.0, 2.0]);
        let mut spans = Vec::new();
        for j in 0..10 {
            let t = j as f64 * 0.01;
            if let Some(s) = w.push_frame(t, &[j as f64, 1.0 + 2.0 * j as f64], 0.0) {
                spans.push((j, s));
            }
        }
        assert_eq!(spans.iter().map(|s| s.0).collect::<Vec<_>>(), vec![3, 5, 7, 9]);
        let mut out = [0.0f32; 8];
        assert!(w.copy_window(&mut out));
        // Rows 6..=9, standardised: channel 0 as is, channel 1 (1 + 2j - 1) / 2 = j.
        assert_eq!(out, [6.0, 6.0, 7.0, 7.0, 8.0, 8.0, 9.0, 9.0]);
        assert!(!w.copy_window(&mut [0.0; 3]));
        // A gap of 5 periods: no window until 4 new frames are in.
        assert_eq!(w.push_frame(0.14, &[0.0, 0.0], 0.0), None);
        assert_eq!(w.diagnostics().restarts, 1);
        for k in 1..3 {
            assert_eq!(w.push_frame(0.14 + 0.01 * k as f64, &[0.0, 0.0], 0.0), None);
        }
        assert!(w.push_frame(0.17, &[0.0, 0.0], 0.0).is_some());
        assert_eq!(w.push_frame(0.18, &[f64::NAN, 0.0], 0.0), None);
    }

    #[test]
    fn median_lags_by_half_its_length() {
        // Median of 3: the row of frame j is written when frame j + 1 is in; a lone spike goes.
        let mut w = WindowStream::new(3, 1, 1, 100.0, 3, &[0.0], &[1.0]);
        let x = [1.0, 1.0, 9.0, 1.0, 1.0, 1.0];
        let mut last = None;
        for (j, v) in x.iter().enumerate() {
            if let Some(s) = w.push_frame(j as f64 * 0.01, &[*v], 0.3) {
                last = Some(s);
            }
        }
        let s = last.unwrap();
        assert!((s.end_s - 0.04).abs() < 1e-12 && (s.start_s - 0.02).abs() < 1e-12);
        let mut out = [0.0f32; 3];
        w.copy_window(&mut out);
        assert_eq!(out, [1.0, 1.0, 1.0]);
        assert!((w.aux_mean_rad().unwrap() - 0.3).abs() < 1e-12);
    }

    #[test]
    fn streaming_windows_equal_the_data_set_builders() {
        use crate::model::dataset::{build_windows, Channels, DatasetSettings, Target};
        use crate::signal::resample::{Resampler, ResamplerSettings};
        let walk = crate::synthetic::default_walk();
        let settings = DatasetSettings { channels: Channels::Browser6, target: Target::VelocityAttitudeFrame, ..DatasetSettings::default() };
        let set = build_windows(&walk.recording, "synthetic", &settings).unwrap();
        assert!(set.len() > 5);
        let (c, win) = (6, settings.window);
        let mean = [0.5, -0.2, 9.0, 0.01, 0.0, -0.01];
        let std = [2.0, 1.5, 3.0, 0.5, 0.4, 0.3];
        let mut stream = WindowStream::new(win, c, 1, settings.rate_hz, settings.median_window, &mean, &std);
        let mut rs = Resampler::new(ResamplerSettings { with_mag: false, ..ResamplerSettings::default() }).unwrap();
        let mut out = vec![0.0f32; win * c];
        let mut matched = 0;
        for s in &walk.recording.samples {
            rs.push(s);
            while let Some(f) = rs.pop_frame() {
                let v = [f.accel_mps2.x, f.accel_mps2.y, f.accel_mps2.z, f.gyro_rps.x, f.gyro_rps.y, f.gyro_rps.z];
                let Some(span) = stream.push_frame(f.t_s, &v, 0.0) else { continue };
                let Some(k) = set.info.iter().position(|i| (i.start_s - span.start_s).abs() < 1e-6) else { continue };
                stream.copy_window(&mut out);
                let want = &set.inputs[k * win * c..(k + 1) * win * c];
                for (i, (a, b)) in out.iter().zip(want).enumerate() {
                    let b = ((f64::from(*b) - mean[i % c]) / std[i % c]) as f32;
                    assert!((a - b).abs() < 1e-4, "window {k}, value {i}: stream {a}, data set {b}");
                }
                matched += 1;
            }
        }
        assert_eq!(matched, set.len(), "every data set window is met by the stream");
    }
}
