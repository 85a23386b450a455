//! The data set builder: a [`Recording`] with landmarks → fixed-length windows of resampled,
//! median-filtered sensor data, each with a label from the dense ground truth.
//!
//! # Steps (per recording)
//! 1. **Resampling** of accelerometer, gyroscope (and magnetometer for [`Channels::Thesis9`]) onto
//!    one grid at [`DatasetSettings::rate_hz`] ([`crate::signal::resample::Resampler`], linear
//!    interpolation; grid times inside a sensor dropout are skipped, and no window spans them).
//! 2. **Median filter** per channel, centred (`median_window` samples, odd; 1 = off), so that it
//!    removes spikes without delaying the signal.
//! 3. **Ground truth**: landmarks in local east/north metres around the first landmark
//!    ([`crate::geo::LocalTangent`]); the position is interpolated linearly in time between consecutive
//!    landmarks (IPIN: the walker went straight at a steady pace between two landmarks).
//! 4. **Calibration phase excluded**: only windows lying wholly between the first and the last
//!    landmark are kept (IPIN trials start with 20-80 s of calibration before the first landmark).
//! 5. **Windows** of `window` samples every `stride` samples, with their [`Target`].
//!
//! Standardisation is separate ([`fit_stats`], [`WindowSet::standardize`]): the statistics come
//! from the training windows only and are applied to every part. [`write_npy`] writes NPY v1
//! files (little-endian `f32`) that `numpy.load` reads. Everything is deterministic: the same
//! recordings and settings give byte-identical files.
//!
//! # Frames
//! Inputs are in the device frame ([`crate::sample`]): accelerometer m/s² (with gravity),
//! gyroscope rad/s, magnetometer µT, channels in that order, x, y, z each.
//! Targets: see [`Target`].

use crate::attitude::madgwick::{forward_heading_rad, Madgwick, MadgwickSettings, MadgwickVariant};
use crate::attitude::AttitudeStepper;
use crate::sample::{Recording, Sample};
use crate::settings::{check_open_closed, SettingsError};
use crate::signal::median::MedianFilter;
use crate::signal::resample::{Resampler, ResamplerSettings};
use crate::signal::standardize::{ZScoreFitter, ZScoreSettings, ZScoreStats};
use serde::{Deserialize, Serialize};

/// Which sensors form the input channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Channels {
    /// The thesis's 9 channels: accelerometer, gyroscope, magnetometer (x, y, z each), for the
    /// experiments on logs.
    #[default]
    Thesis9,
    /// 6 channels: accelerometer, gyroscope, what a phone's browser delivers (`devicemotion` has
    /// no raw magnetometer): the inputs of the shipped model.
    Browser6,
}

impl Channels {
    /// Number of channels.
    pub fn count(self) -> usize {
        match self {
            Channels::Thesis9 => 9,
            Channels::Browser6 => 6,
        }
    }

    /// Channel names in order (`acc_x`, ..., `mag_z`).
    pub fn names(self) -> &'static [&'static str] {
        const NAMES: [&str; 9] = ["acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z", "mag_x", "mag_y", "mag_z"];
        &NAMES[..self.count()]
    }
}

/// What each window is labelled with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// The thesis's target (handheld task: predict the heading): the walking heading over the
    /// window, the bearing of the truth's displacement from the window's first to its last sample,
    /// as `(cos θ, sin θ)` (no wrap at ±π), θ counter-clockwise from east of the truth frame (IPIN:
    /// ENU; ms-indoor: the floor plan's axes, of unknown rotation from north). Windows with no
    /// displacement (standing) are skipped. K = 2.
    #[default]
    Heading,
    /// A target that does not encode the route's absolute direction: the mean 2-D walking velocity
    /// of the truth over the window (m/s), rotated into the gravity-aligned frame whose yaw is the
    /// device's own forward heading (x forward, y left), see [`DatasetSettings::attitude`]. K = 2.
    VelocityAttitudeFrame,
    /// [`Target::VelocityAttitudeFrame`] and, third, the walking speed over the window: the length
    /// of the truth's path over the window divided by its duration (m/s). The mean velocity's
    /// length is the chord's, shorter than the path wherever the window holds a turn, and a
    /// network trained for a vector under squared error shrinks it wherever the direction is
    /// uncertain; the speed is neither. K = 3.
    VelocitySpeed,
}

impl Target {
    /// Number of target values per window.
    pub fn count(self) -> usize {
        match self {
            Target::Heading | Target::VelocityAttitudeFrame => 2,
            Target::VelocitySpeed => 3,
        }
    }

    /// Whether the target is in the device's yaw frame (and so needs the attitude).
    fn in_yaw_frame(self) -> bool {
        self != Target::Heading
    }
}

/// Settings of the builder.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `rate_hz` | Hz | 100 | [10, 1000] |
/// | `window` | samples | 200 | 1 to 100 000 |
/// | `stride` | samples | 100 (1 s) | 1 to 100 000 |
/// | `median_window` | samples | 5 | odd, 1 to 101 |
/// | `max_gap_s` | s | 0.1 | (0, 5] |
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DatasetSettings {
    /// Common sample rate, Hz. Default 100 Hz: the IPIN gyroscope's own rate (the fastest stream,
    /// so nothing is decimated without an anti-alias filter), the resampler's default, and a
    /// 200-sample window is then 2 s, more than one gait cycle (two steps).
    pub rate_hz: f64,
    /// Window length, samples. Default 200.
    pub window: usize,
    /// Window stride, samples. Default 100 (1 s at 100 Hz).
    pub stride: usize,
    /// Input channels. Default [`Channels::Thesis9`].
    pub channels: Channels,
    /// Centred median filter length, samples (odd; 1 = no filter). Default 5 (50 ms at 100 Hz:
    /// removes single-sample spikes, keeps the step impacts).
    pub median_window: usize,
    /// Target. Default [`Target::Heading`].
    pub target: Target,
    /// Largest sensor gap interpolated across by the resampler, s. Default 0.1.
    pub max_gap_s: f64,
    /// Attitude filter for [`Target::VelocityAttitudeFrame`]: default Madgwick IMU (accelerometer
    /// and gyroscope, what the browser has), β = 0.1.
    pub attitude: MadgwickSettings,
    /// How the truth moves between two landmarks. Default [`TruthPacing::Time`].
    pub pacing: TruthPacing,
}

/// How the piecewise-linear truth advances between two landmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TruthPacing {
    /// At constant speed from one landmark's time to the next (the truth as the data gives it).
    #[default]
    Time,
    /// At constant speed while the walker steps, standing still between steps more than
    /// [`Truth::PAUSE_S`] apart (the accelerometer's steps, [`crate::steps::StepDetector`]'s
    /// defaults): a pause inside a segment is then a pause, not a slower walk. A segment with
    /// under 1 s of stepping keeps the time pacing.
    Steps,
}

impl Default for DatasetSettings {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            window: 200,
            stride: 100,
            channels: Channels::Thesis9,
            median_window: 5,
            target: Target::Heading,
            max_gap_s: 0.1,
            attitude: MadgwickSettings { variant: MadgwickVariant::Imu, ..MadgwickSettings::default() },
            pacing: TruthPacing::Time,
        }
    }
}

impl DatasetSettings {
    /// Checks every field (see the table on [`DatasetSettings`]).
    pub fn validate(&self) -> Result<(), SettingsError> {
        crate::settings::check_range("rate_hz", self.rate_hz, 10.0, 1000.0, "must be in [10, 1000] Hz")?;
        if !(1..=100_000).contains(&self.window) {
            return Err(SettingsError::new("window", self.window, "must be 1 to 100000 samples"));
        }
        if !(1..=100_000).contains(&self.stride) {
            return Err(SettingsError::new("stride", self.stride, "must be 1 to 100000 samples"));
        }
        if !(1..=101).contains(&self.median_window) || self.median_window.is_multiple_of(2) {
            return Err(SettingsError::new("median_window", self.median_window, "must be odd, 1 to 101 samples"));
        }
        check_open_closed("max_gap_s", self.max_gap_s, 0.0, 5.0, "must be in (0, 5] s")?;
        self.attitude.validate().map_err(|e| e.within("attitude"))
    }
}

/// Why a recording gave no windows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DatasetError {
    /// Settings out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// Fewer than two landmarks at distinct times: no ground truth to interpolate.
    #[error("need at least 2 landmarks at distinct times, found {0}")]
    TooFewLandmarks(usize),
    /// The landmarks mix WGS-84 and floor-plan positions.
    #[error(transparent)]
    MixedFrames(#[from] crate::geo::MixedFrames),
    /// A stream the channels need is missing (no resampled frame).
    #[error("no resampled frames: a needed sensor stream is missing")]
    NoFrames,
    /// Windows of different shapes cannot be joined.
    #[error("window sets of different shapes cannot be joined")]
    Shape,
}

/// Where a window came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowInfo {
    /// Source file (as given to the builder).
    pub source: String,
    /// Time of the window's first sample on the log's clock, s.
    pub start_s: f64,
    /// Yaw of the target's frame in the truth frame, rad, counter-clockwise (for
    /// [`Target::VelocityAttitudeFrame`]: rotating the target by it gives the truth-frame
    /// velocity; 0 for [`Target::Heading`]).
    pub frame_yaw_rad: f64,
}

/// Windows and labels, row-major: `inputs` is `[n, window, channels]`, `targets` `[n, k]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WindowSet {
    /// Samples per window.
    pub window: usize,
    /// Channels per sample.
    pub channels: usize,
    /// Target values per window.
    pub k: usize,
    /// Inputs, `n · window · channels` values.
    pub inputs: Vec<f32>,
    /// Targets, `n · k` values.
    pub targets: Vec<f32>,
    /// One entry per window.
    pub info: Vec<WindowInfo>,
}

impl WindowSet {
    /// An empty set of the given shape.
    pub fn empty(window: usize, channels: usize, k: usize) -> Self {
        Self { window, channels, k, ..Default::default() }
    }

    /// Number of windows.
    pub fn len(&self) -> usize {
        self.info.len()
    }

    /// True when there are no windows.
    pub fn is_empty(&self) -> bool {
        self.info.is_empty()
    }

    /// Appends `other`'s windows (same shape) after this set's.
    pub fn extend(&mut self, other: &WindowSet) -> Result<(), DatasetError> {
        if (other.window, other.channels, other.k) != (self.window, self.channels, self.k) {
            return Err(DatasetError::Shape);
        }
        self.inputs.extend_from_slice(&other.inputs);
        self.targets.extend_from_slice(&other.targets);
        self.info.extend(other.info.iter().cloned());
        Ok(())
    }

    /// Applies `(x − mean)/std` per channel to every input sample, in place. Returns
    /// [`DatasetError::Shape`] when `stats` has another channel count.
    pub fn standardize(&mut self, stats: &ZScoreStats) -> Result<(), DatasetError> {
        if stats.dim() != self.channels || stats.std.len() != self.channels {
            return Err(DatasetError::Shape);
        }
        for row in self.inputs.chunks_exact_mut(self.channels) {
            for (c, x) in row.iter_mut().enumerate() {
                *x = ((f64::from(*x) - stats.mean[c]) / stats.std[c]) as f32;
            }
        }
        Ok(())
    }
}

/// Per-channel mean and standard deviation over every sample of every window of `set` (the
/// training part only). Overlapping windows count a sample once per window it is in.
pub fn fit_stats(set: &WindowSet) -> Option<ZScoreStats> {
    let mut f = ZScoreFitter::new(set.channels, ZScoreSettings { min_std: 1e-6 });
    let mut row = vec![0.0f64; set.channels];
    for r in set.inputs.chunks_exact(set.channels.max(1)) {
        for (d, &s) in row.iter_mut().zip(r) {
            *d = f64::from(s);
        }
        let _ = f.push(&row);
    }
    f.finish().ok()
}

/// Piecewise-linear ground truth through the landmarks: `(t, east, north)`, times strictly
/// increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    points: Vec<(f64, f64, f64)>,
    /// With [`TruthPacing::Steps`]: the walking intervals `(start s, end s, walking time before
    /// the start s)`, sorted; empty: time pacing.
    walking: Vec<(f64, f64, f64)>,
}

impl Truth {
    /// The truth of `recording`'s landmarks, in metres east/north of the first landmark. A
    /// landmark at the same time as the previous one is dropped.
    pub fn from_recording(recording: &Recording) -> Result<Self, DatasetError> {
        let lms = recording.landmarks();
        // WGS-84 (IPIN) or floor-plan metres (ms-indoor); one frame per walk.
        let en = crate::geo::landmarks_en(&lms)?;
        let mut points: Vec<(f64, f64, f64)> = Vec::with_capacity(lms.len());
        for (l, &(e, n)) in lms.iter().zip(&en) {
            if !(l.t_s.is_finite() && e.is_finite() && n.is_finite()) {
                continue;
            }
            if points.last().is_some_and(|p| l.t_s <= p.0) {
                continue;
            }
            points.push((l.t_s, e, n));
        }
        if points.len() < 2 {
            return Err(DatasetError::TooFewLandmarks(points.len()));
        }
        Ok(Self { points, walking: Vec::new() })
    }

    /// Steps closer than this, s, are one walking stretch; farther apart, the walker stood.
    pub const PAUSE_S: f64 = 1.5;

    /// The truth paced by the steps at `step_times_s` (sorted, s): see [`TruthPacing::Steps`].
    pub fn paced_by_steps(mut self, step_times_s: &[f64]) -> Self {
        self.walking.clear();
        let mut cum = 0.0;
        for w in step_times_s.windows(2) {
            let (a, b) = (w[0], w[1]);
            if !(b > a && b - a < Self::PAUSE_S) {
                continue;
            }
            match self.walking.last_mut() {
                Some(last) if (last.1 - a).abs() < 1e-12 => last.1 = b,
                _ => self.walking.push((a, b, cum)),
            }
            cum += b - a;
        }
        self
    }

    /// Walking time from the first stretch to `t_s`, s.
    fn walked_s(&self, t_s: f64) -> f64 {
        let i = self.walking.partition_point(|w| w.0 <= t_s);
        if i == 0 {
            return 0.0;
        }
        let w = self.walking[i - 1];
        w.2 + (t_s.min(w.1) - w.0)
    }

    /// Time span `(first landmark, last landmark)`, s.
    pub fn span_s(&self) -> (f64, f64) {
        (self.points[0].0, self.points[self.points.len() - 1].0)
    }

    /// Position `(east, north)` at `t_s`, m, interpolated linearly (clamped outside the span).
    pub fn position(&self, t_s: f64) -> (f64, f64) {
        let i = self.points.partition_point(|p| p.0 <= t_s);
        if i == 0 {
            return (self.points[0].1, self.points[0].2);
        }
        if i == self.points.len() {
            let p = self.points[i - 1];
            return (p.1, p.2);
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let mut u = (t_s - a.0) / (b.0 - a.0);
        if !self.walking.is_empty() {
            let (wa, wb) = (self.walked_s(a.0), self.walked_s(b.0));
            if wb - wa >= 1.0 {
                u = ((self.walked_s(t_s) - wa) / (wb - wa)).clamp(0.0, 1.0);
            }
        }
        (a.1 + u * (b.1 - a.1), a.2 + u * (b.2 - a.2))
    }

    /// Walking heading at `t_s`: the bearing of the segment around it, rad counter-clockwise
    /// from east; `None` on a segment of no length (standing).
    pub fn heading(&self, t_s: f64) -> Option<f64> {
        let i = self.points.partition_point(|p| p.0 <= t_s).clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let (de, dn) = (b.1 - a.1, b.2 - a.2);
        (de.hypot(dn) > 1e-9).then(|| dn.atan2(de))
    }

    /// Length of the path from `t0_s` to `t1_s` (`t0_s <= t1_s`), m: through every landmark
    /// between them, not the chord.
    pub fn path_length_m(&self, t0_s: f64, t1_s: f64) -> f64 {
        let mut prev = self.position(t0_s);
        let mut length = 0.0;
        let first = self.points.partition_point(|p| p.0 <= t0_s);
        for p in self.points[first..].iter().take_while(|p| p.0 < t1_s) {
            length += (p.1 - prev.0).hypot(p.2 - prev.1);
            prev = (p.1, p.2);
        }
        let end = self.position(t1_s);
        length + (end.0 - prev.0).hypot(end.1 - prev.1)
    }
}

/// `recording` with the motion-capture truth as landmarks (plan metres, one every `every` truth
/// samples and the last), so that [`build_windows`] labels foot-mounted windows from it as it
/// labels handheld ones from surveyed landmarks. Allocates per log.
pub fn with_mocap_landmarks(recording: &Recording, truth: &crate::io::pyshoe::MocapTruth, every: usize) -> Recording {
    let every = every.max(1);
    let n = truth.t_s.len().min(truth.position_m.len());
    let mut out = recording.clone();
    let mut index = 0u32;
    for i in (0..n).filter(|i| i % every == 0 || *i + 1 == n) {
        let (t, p) = (truth.t_s[i], truth.position_m[i]);
        if t.is_finite() && p.x.is_finite() && p.y.is_finite() {
            index += 1;
            out.samples.push(crate::sample::Sample::Landmark(crate::sample::Landmark::plan(t, index, p.x, p.y, 0)));
        }
    }
    out.samples.sort_by(|a, b| a.t_s().total_cmp(&b.t_s()));
    out
}

/// Circular mean of angles, rad; `None` when empty or without a mean direction.
fn circular_mean(sum_cos: f64, sum_sin: f64) -> Option<f64> {
    (sum_cos.hypot(sum_sin) > 1e-12).then(|| sum_sin.atan2(sum_cos))
}

/// Builds the windows of one recording; `source` names it in [`WindowInfo`].
///
/// Needs at least two landmarks. Allocates per recording (a whole-log tool), not per sample.
pub fn build_windows(recording: &Recording, source: &str, settings: &DatasetSettings) -> Result<WindowSet, DatasetError> {
    settings.validate()?;
    let mut truth = Truth::from_recording(recording)?;
    if settings.pacing == TruthPacing::Steps {
        let mut det = crate::steps::StepDetector::new(crate::steps::StepDetectorSettings::default());
        let steps: Vec<f64> = recording
            .samples
            .iter()
            .filter_map(|s| match s {
                Sample::Accel(a) => det.update(a.t_s, a.accel_mps2.norm()).map(|st| st.t_s),
                _ => None,
            })
            .collect();
        truth = truth.paced_by_steps(&steps);
    }
    let (t_first, t_last) = truth.span_s();
    let c = settings.channels.count();
    let k = settings.target.count();
    let with_mag = settings.channels == Channels::Thesis9;

    // 1. Resample every needed stream onto one grid.
    let mut resampler = Resampler::new(ResamplerSettings {
        rate_hz: settings.rate_hz,
        max_gap_s: settings.max_gap_s,
        capacity: 1024,
        with_mag,
    })
    .map_err(|_| SettingsError::new("rate_hz", settings.rate_hz, "resampler refused the settings"))?;
    let mut times: Vec<f64> = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    let mut grid: Vec<u64> = Vec::new(); // grid index of each frame: detects skipped grid times
    let mut t0: Option<f64> = None;
    for s in &recording.samples {
        resampler.push(s);
        while let Some(f) = resampler.pop_frame() {
            let start = *t0.get_or_insert_with(|| resampler.start_s().unwrap_or(f.t_s));
            grid.push(((f.t_s - start) * settings.rate_hz).round() as u64);
            times.push(f.t_s);
            values.extend(f.accel_mps2.iter());
            values.extend(f.gyro_rps.iter());
            if let Some(m) = f.mag_ut {
                values.extend(m.iter());
            }
        }
    }
    if times.is_empty() {
        return Err(DatasetError::NoFrames);
    }

    // 2. Centred running median per channel (frame j gets the median of j − h ..= j + h).
    let h = settings.median_window / 2;
    let n = times.len().saturating_sub(h);
    let mut filtered = vec![0.0f64; n * c];
    if h == 0 {
        filtered.copy_from_slice(&values[..n * c]);
    } else {
        for ch in 0..c {
            let mut m = MedianFilter::new(settings.median_window);
            for j in 0..times.len() {
                let med = m.update(values[j * c + ch]).unwrap_or(values[j * c + ch]);
                if j >= h {
                    filtered[(j - h) * c + ch] = med;
                }
            }
            // The first h frames: the median of what came before and after (a shorter window).
            for j in 0..h.min(n) {
                let mut w: Vec<f64> = (0..=j + h).filter(|&i| i < times.len()).map(|i| values[i * c + ch]).collect();
                w.sort_by(f64::total_cmp);
                let l = w.len();
                filtered[j * c + ch] = if l % 2 == 1 { w[l / 2] } else { 0.5 * (w[l / 2 - 1] + w[l / 2]) };
            }
        }
    }

    // Attitude: the device's forward heading per gyroscope update (filter frame).
    let attitude = if settings.target.in_yaw_frame() {
        let mut stepper = AttitudeStepper::new(Madgwick::new(settings.attitude));
        let mut out: Vec<(f64, f64)> = Vec::new();
        for s in &recording.samples {
            if let Ok(Some(u)) = stepper.push(s) {
                out.push((u.t_s, forward_heading_rad(&u.device_to_enu)));
            }
        }
        out
    } else {
        Vec::new()
    };
    // The filter's yaw has an arbitrary offset from the truth frame (IMU: no north; ms-indoor: a
    // floor plan of unknown rotation). One constant per log aligns them: the circular mean of
    // (truth walking heading − device forward heading) while walking, i.e. the device points
    // along the walking direction on average (texting pose, phone held flat in front).
    let offset = {
        let (mut sc, mut ss) = (0.0, 0.0);
        for &(t, yaw) in attitude.iter().filter(|a| a.0 >= t_first && a.0 <= t_last) {
            if let Some(h) = truth.heading(t) {
                sc += (h - yaw).cos();
                ss += (h - yaw).sin();
            }
        }
        circular_mean(sc, ss).unwrap_or(0.0)
    };

    // 3-5. Windows wholly between the first and the last landmark, on consecutive grid times.
    let win = settings.window;
    let mut set = WindowSet::empty(win, c, k);
    let first = times[..n].partition_point(|&t| t < t_first);
    let mut i = first;
    while i + win <= n {
        let (ts, te) = (times[i], times[i + win - 1]);
        if te > t_last {
            break;
        }
        if grid[i + win - 1] - grid[i] != (win - 1) as u64 {
            i += 1; // a dropout inside: slide to the first window after it
            continue;
        }
        let (e0, n0) = truth.position(ts);
        let (e1, n1) = truth.position(te);
        let (de, dn) = (e1 - e0, n1 - n0);
        let dt = (te - ts).max(1.0 / settings.rate_hz);
        let label = match settings.target {
            Target::Heading => {
                if de.hypot(dn) < 1e-6 {
                    i += settings.stride;
                    continue;
                }
                let th = dn.atan2(de);
                Some(([th.cos(), th.sin(), 0.0], 0.0))
            }
            Target::VelocityAttitudeFrame | Target::VelocitySpeed => {
                let lo = attitude.partition_point(|a| a.0 < ts);
                let hi = attitude.partition_point(|a| a.0 <= te);
                let (sc, ss) = attitude[lo..hi].iter().fold((0.0, 0.0), |(c, s), a| (c + a.1.cos(), s + a.1.sin()));
                circular_mean(sc, ss).map(|yaw| {
                    let psi = yaw + offset;
                    let (vx, vy) = (de / dt, dn / dt);
                    let speed = truth.path_length_m(ts, te) / dt;
                    ([psi.cos() * vx + psi.sin() * vy, -psi.sin() * vx + psi.cos() * vy, speed], psi)
                })
            }
        };
        if let Some((y, frame_yaw_rad)) = label {
            set.inputs.extend(filtered[i * c..(i + win) * c].iter().map(|&v| v as f32));
            set.targets.extend(y[..k].iter().map(|&v| v as f32));
            set.info.push(WindowInfo { source: source.to_string(), start_s: ts, frame_yaw_rad });
        }
        i += settings.stride;
    }
    Ok(set)
}

/// The NPY v1.0 file of a little-endian `f32` array of `shape` (C order): magic, version,
/// header length, the header dict padded with spaces to a multiple of 64 bytes, then the data.
pub fn npy_bytes(shape: &[usize], data: &[f32]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape_text}, }}");
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Writes [`npy_bytes`] to `path`.
pub fn write_npy(path: &std::path::Path, shape: &[usize], data: &[f32]) -> std::io::Result<()> {
    std::fs::write(path, npy_bytes(shape, data))
}

/// 64-bit FNV-1a hash of `bytes`, as 16 hex digits: the data version of a written file.
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Format version of the written data set (bump when the layout or the preprocessing changes).
pub const DATA_VERSION: u32 = 1;

/// One written part (`train`, `val` or `test`) in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartManifest {
    /// Part name.
    pub name: String,
    /// Windows.
    pub windows: usize,
    /// Inputs file (`<name>_x.npy`, `[windows, window, channels]`).
    pub inputs_file: String,
    /// Targets file (`<name>_y.npy`, `[windows, k]`).
    pub targets_file: String,
    /// FNV-1a 64 hash of the inputs file's bytes.
    pub inputs_hash: String,
    /// FNV-1a 64 hash of the targets file's bytes.
    pub targets_hash: String,
    /// Source files of the part, in order, and their window counts.
    pub sources: Vec<(String, usize)>,
    /// Per window: source and start time.
    pub window_info: Vec<WindowInfo>,
}

/// The data set's `manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Manifest {
    /// [`DATA_VERSION`].
    pub data_version: u32,
    /// Hash over every written file's hash, in part order: one value naming the data set.
    pub data_hash: String,
    /// Experiment name (as given).
    pub experiment: String,
    /// Settings used.
    pub settings: DatasetSettings,
    /// Channel names, in order.
    pub channel_names: Vec<String>,
    /// Target names, in order.
    pub target_names: Vec<String>,
    /// Standardisation statistics (fitted on the `train` part only, applied to every part).
    pub standardization: Option<ZScoreStats>,
    /// The parts.
    pub parts: Vec<PartManifest>,
}

/// Standardises the parts with statistics fitted on the part named `train` (none when it is absent
/// or empty: inputs are written raw), writes `<part>_x.npy`, `<part>_y.npy` and `manifest.json`
/// into `dir` (which must exist), and returns the manifest. Byte-identical for identical inputs.
pub fn write_dataset(
    dir: &std::path::Path,
    experiment: &str,
    settings: &DatasetSettings,
    parts: &mut [(String, WindowSet)],
) -> std::io::Result<Manifest> {
    let stats = parts.iter().find(|p| p.0 == "train").and_then(|p| fit_stats(&p.1));
    let mut manifests = Vec::new();
    let mut all_hashes = String::new();
    for (name, set) in parts.iter_mut() {
        if let Some(st) = &stats {
            set.standardize(st).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
        }
        let x = npy_bytes(&[set.len(), set.window, set.channels], &set.inputs);
        let y = npy_bytes(&[set.len(), set.k], &set.targets);
        let (xf, yf) = (format!("{name}_x.npy"), format!("{name}_y.npy"));
        std::fs::write(dir.join(&xf), &x)?;
        std::fs::write(dir.join(&yf), &y)?;
        let (xh, yh) = (fnv1a64_hex(&x), fnv1a64_hex(&y));
        all_hashes.push_str(&xh);
        all_hashes.push_str(&yh);
        let mut sources: Vec<(String, usize)> = Vec::new();
        for w in &set.info {
            match sources.last_mut() {
                Some(last) if last.0 == w.source => last.1 += 1,
                _ => sources.push((w.source.clone(), 1)),
            }
        }
        manifests.push(PartManifest {
            name: name.clone(),
            windows: set.len(),
            inputs_file: xf,
            targets_file: yf,
            inputs_hash: xh,
            targets_hash: yh,
            sources,
            window_info: set.info.clone(),
        });
    }
    let target_names: &[&str] = match settings.target {
        Target::Heading => &["cos_heading", "sin_heading"],
        Target::VelocityAttitudeFrame => &["v_forward_mps", "v_left_mps"],
        Target::VelocitySpeed => &["v_forward_mps", "v_left_mps", "speed_mps"],
    };
    let manifest = Manifest {
        data_version: DATA_VERSION,
        data_hash: fnv1a64_hex(all_hashes.as_bytes()),
        experiment: experiment.to_string(),
        settings: *settings,
        channel_names: settings.channels.names().iter().map(|s| s.to_string()).collect(),
        target_names: target_names.iter().map(|s| s.to_string()).collect(),
        standardization: stats,
        parts: manifests,
    };
    let text = serde_json::to_string_pretty(&manifest).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("manifest.json"), text + "\n")?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::LocalTangent;
    use crate::sample::{AccelSample, GyroSample, Landmark, LandmarkPosition, LogKind, MagSample, Sample};
    use nalgebra::Vector3;

    /// A walk due north-east at 1.2 m/s between landmarks at 30 s (after a calibration phase)
    /// and 90 s; 100 Hz sensors with a recognisable calibration-phase value.
    fn straight_walk() -> Recording {
        let tangent = LocalTangent::new(49.45, 11.08);
        let mut samples = Vec::new();
        let speed = 1.2;
        let dir = std::f64::consts::FRAC_PI_4;
        let pos = |t: f64| {
            let d = speed * (t - 30.0).clamp(0.0, 60.0);
            tangent.to_geodetic(d * dir.cos(), d * dir.sin())
        };
        for i in 0..10_000 {
            let t = i as f64 * 0.01;
            if i == 3000 || i == 9000 {
                let (lat_deg, lon_deg) = pos(t);
                samples.push(Sample::Landmark(Landmark { t_s: t, index: i / 3000, position: LandmarkPosition::Wgs84 { lat_deg, lon_deg }, floor: 0 }));
            }
            // 100 m/s² before the first landmark: must never reach a window.
            let a = if t < 30.0 { 100.0 } else { 9.81 + (t * 11.0).sin() };
            samples.push(Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.1, 0.2, a) }));
            samples.push(Sample::Gyro(GyroSample { t_s: t + 0.003, gyro_rps: Vector3::new(0.01, 0.0, 0.02 * (t * 3.0).cos()) }));
            samples.push(Sample::Mag(MagSample { t_s: t + 0.006, mag_ut: Vector3::new(20.0, 0.0, -40.0) }));
        }
        Recording { samples, kind: LogKind::Synthetic, skipped_lines: 0, truncated: None, bad_lines: 0, first_bad_line: None }
    }

    #[test]
    fn windows_count_and_calibration_excluded() {
        let s = DatasetSettings::default();
        let w = build_windows(&straight_walk(), "walk", &s).unwrap();
        // 60 s between the landmarks, 2 s windows every 1 s: 59 windows (the last may end a few
        // ms after the landmark on a shifted grid, so 58 or 59).
        assert!(w.len() == 58 || w.len() == 59, "{}", w.len());
        assert_eq!(w.inputs.len(), w.len() * 200 * 9);
        assert!(w.info.iter().all(|i| i.start_s >= 30.0 && i.start_s + 1.99 <= 90.0));
        // No calibration-phase value (100 m/s²) in any window.
        assert!(w.inputs.chunks_exact(9).all(|r| r[2] < 20.0));
    }

    #[test]
    fn truth_is_exact_on_a_straight_constant_speed_walk() {
        let r = straight_walk();
        let truth = Truth::from_recording(&r).unwrap();
        for t in [30.0, 31.7, 55.5, 89.99] {
            let (e, n) = truth.position(t);
            let d = 1.2 * (t - 30.0);
            let f = std::f64::consts::FRAC_PI_4;
            assert!((e - d * f.cos()).abs() < 1e-6 && (n - d * f.sin()).abs() < 1e-6, "{t}: {e} {n}");
        }
        let w = build_windows(&r, "walk", &DatasetSettings::default()).unwrap();
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!(w.targets.chunks_exact(2).all(|y| (y[0] - h).abs() < 1e-5 && (y[1] - h).abs() < 1e-5));
        // Velocity: speed 1.2 m/s, in the attitude's frame; its norm is the speed.
        let v = DatasetSettings { target: Target::VelocityAttitudeFrame, channels: Channels::Browser6, ..Default::default() };
        let w = build_windows(&r, "walk", &v).unwrap();
        assert_eq!(w.channels, 6);
        for (y, info) in w.targets.chunks_exact(2).zip(&w.info) {
            assert!((f64::from(y[0]).hypot(f64::from(y[1])) - 1.2).abs() < 1e-4, "{y:?}");
            // Rotating back by the frame's yaw gives the truth velocity (north-east).
            let (c, s) = (info.frame_yaw_rad.cos(), info.frame_yaw_rad.sin());
            let (vx, vy) = (c * f64::from(y[0]) - s * f64::from(y[1]), s * f64::from(y[0]) + c * f64::from(y[1]));
            assert!((vx - 1.2 * h as f64).abs() < 1e-3 && (vy - 1.2 * h as f64).abs() < 1e-3);
        }
    }

    #[test]
    fn the_speed_target_is_the_path_not_the_chord() {
        // An L: 10 m east in 10 s, then 10 m north in 10 s.
        let truth = Truth { points: vec![(0.0, 0.0, 0.0), (10.0, 10.0, 0.0), (20.0, 10.0, 10.0)], walking: Vec::new() };
        assert!((truth.path_length_m(9.0, 11.0) - 2.0).abs() < 1e-12);
        assert!((truth.path_length_m(2.0, 3.5) - 1.5).abs() < 1e-12);
        assert!((truth.path_length_m(0.0, 20.0) - 20.0).abs() < 1e-12);
        assert!((truth.path_length_m(-5.0, 25.0) - 20.0).abs() < 1e-12, "clamped outside the span");
        // Across the corner the chord is √2 m of the 2 m walked.
        let (a, b) = (truth.position(9.0), truth.position(11.0));
        assert!(((b.0 - a.0).hypot(b.1 - a.1) - 2f64.sqrt()).abs() < 1e-12);

        // On the straight walk the speed is the velocity's norm, and the first two values are
        // the velocity target's.
        let r = straight_walk();
        let v = DatasetSettings { target: Target::VelocityAttitudeFrame, channels: Channels::Browser6, ..Default::default() };
        let vs = DatasetSettings { target: Target::VelocitySpeed, ..v };
        let (wv, ws) = (build_windows(&r, "walk", &v).unwrap(), build_windows(&r, "walk", &vs).unwrap());
        assert_eq!(ws.len(), wv.len());
        assert_eq!(ws.targets.len(), 3 * ws.len());
        for (y3, y2) in ws.targets.chunks_exact(3).zip(wv.targets.chunks_exact(2)) {
            assert_eq!(&y3[..2], y2);
            assert!((y3[2] - 1.2).abs() < 1e-4, "{y3:?}");
        }
    }

    #[test]
    fn step_pacing_stands_still_where_the_steps_stop() {
        // 10 m east from t 0 to 20 s; steps every 0.5 s from 0 to 5 s and from 15 to 20 s (a
        // 10 s pause in the middle): paced by the steps, the walker is at 5 m all through it.
        let time = Truth { points: vec![(0.0, 0.0, 0.0), (20.0, 10.0, 0.0)], walking: Vec::new() };
        let steps: Vec<f64> = (0..=10).map(|k| 0.5 * k as f64).chain((0..=10).map(|k| 15.0 + 0.5 * k as f64)).collect();
        let paced = time.clone().paced_by_steps(&steps);
        assert!((time.position(10.0).0 - 5.0).abs() < 1e-12);
        for t in [5.0, 8.0, 12.0, 15.0] {
            assert!((paced.position(t).0 - 5.0).abs() < 1e-9, "t {t}: {:?}", paced.position(t));
        }
        assert!((paced.position(2.5).0 - 2.5).abs() < 1e-9 && (paced.position(17.5).0 - 7.5).abs() < 1e-9);
        assert!((paced.path_length_m(0.0, 20.0) - 10.0).abs() < 1e-9, "the same path");
        assert!((paced.position(0.0).0, paced.position(20.0).0) == (0.0, 10.0));
        // Too little stepping in a segment (one step): the time pacing.
        let few = time.clone().paced_by_steps(&[3.0, 3.5]);
        assert!((few.position(10.0).0 - 5.0).abs() < 1e-12);
        // On the straight walk (no steps in its synthetic accelerometer) both give the same set.
        let r = straight_walk();
        let s = DatasetSettings { target: Target::VelocitySpeed, channels: Channels::Browser6, ..Default::default() };
        let a = build_windows(&r, "walk", &s).unwrap();
        let b = build_windows(&r, "walk", &DatasetSettings { pacing: TruthPacing::Steps, ..s }).unwrap();
        assert_eq!(a.len(), b.len());
    }

    #[test]
    fn deterministic_npy_and_standardisation() {
        let s = DatasetSettings::default();
        let a = build_windows(&straight_walk(), "walk", &s).unwrap();
        let b = build_windows(&straight_walk(), "walk", &s).unwrap();
        let shape = [a.len(), a.window, a.channels];
        assert_eq!(npy_bytes(&shape, &a.inputs), npy_bytes(&shape, &b.inputs));
        let bytes = npy_bytes(&shape, &a.inputs);
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let hl = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hl]).unwrap();
        assert!(header.contains(&format!("'shape': ({}, 200, 9)", a.len())) && header.ends_with('\n'));
        assert_eq!(bytes.len(), 10 + hl + 4 * a.inputs.len());
        assert!(npy_bytes(&[3], &[1.0, 2.0, 3.0])[10..].starts_with(b"{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }"));

        let stats = ZScoreStats { mean: vec![1.0; 9], std: vec![2.0; 9], count: 1 };
        let mut z = a.clone();
        z.standardize(&stats).unwrap();
        for (x, y) in a.inputs.iter().zip(&z.inputs) {
            assert!((((f64::from(*x) - 1.0) / 2.0) as f32 - y).abs() < 1e-6);
        }
        let fitted = fit_stats(&a).unwrap();
        z = a.clone();
        z.standardize(&fitted).unwrap();
        let m = fit_stats(&z).unwrap();
        assert!(m.mean.iter().all(|v| v.abs() < 1e-3), "{:?}", m.mean);
        assert!(m.std.iter().zip(&fitted.std).all(|(s, f)| *f <= 1e-6 || (s - 1.0).abs() < 1e-3), "{:?}", m.std);
        assert_eq!(z.standardize(&ZScoreStats { mean: vec![0.0; 6], std: vec![1.0; 6], count: 1 }), Err(DatasetError::Shape));
    }

    #[test]
    fn written_files_are_byte_identical_and_standardised_from_train_only() {
        let s = DatasetSettings::default();
        let write = |tag: &str| {
            let dir = std::env::temp_dir().join(format!("inav-dataset-{}-{tag}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let train = build_windows(&straight_walk(), "a", &s).unwrap();
            let mut test = build_windows(&straight_walk(), "b", &s).unwrap();
            for x in test.inputs.iter_mut() {
                *x += 1000.0; // a shifted test part must not move the statistics
            }
            let mut parts = vec![("train".to_string(), train), ("test".to_string(), test)];
            let m = write_dataset(&dir, "t", &s, &mut parts).unwrap();
            (dir, m)
        };
        let (d1, m1) = write("1");
        let (d2, m2) = write("2");
        for f in ["train_x.npy", "train_y.npy", "test_x.npy", "test_y.npy", "manifest.json"] {
            assert_eq!(std::fs::read(d1.join(f)).unwrap(), std::fs::read(d2.join(f)).unwrap(), "{f}");
        }
        assert_eq!(m1.data_hash, m2.data_hash);
        let st = m1.standardization.unwrap();
        assert!(st.mean[2] > 9.0 && st.mean[2] < 11.0, "{:?}", st.mean);
        assert_eq!(m1.parts[1].sources, vec![("b".to_string(), m1.parts[1].windows)]);
        let _ = std::fs::remove_dir_all(d1);
        let _ = std::fs::remove_dir_all(d2);
    }

    #[test]
    fn settings_and_landmarks_are_checked() {
        assert!(DatasetSettings::default().validate().is_ok());
        let e = DatasetSettings { median_window: 4, ..Default::default() }.validate().unwrap_err();
        assert_eq!(e.name, "median_window");
        assert!(DatasetSettings { rate_hz: 0.0, ..Default::default() }.validate().is_err());
        assert!(DatasetSettings { stride: 0, ..Default::default() }.validate().is_err());
        let mut r = straight_walk();
        r.samples.retain(|s| !matches!(s, Sample::Landmark(l) if l.index == 3));
        assert_eq!(build_windows(&r, "x", &DatasetSettings::default()), Err(DatasetError::TooFewLandmarks(1)));
    }

    #[test]
    fn synthetic_default_walk_gives_windows() {
        let w = crate::synthetic::default_walk();
        let set = build_windows(&w.recording, "synthetic", &DatasetSettings::default()).unwrap();
        assert!(!set.is_empty());
    }
}
