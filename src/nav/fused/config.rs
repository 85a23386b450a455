//! The fused method's settings, one struct per concern. Angles in degrees where a person sets
//! them (converted once, where used); every struct has its documented defaults and its own
//! `validate()`, and [`FusedSettings::validate`] calls them all.

use crate::nav::handheld::HandheldSettings;
use crate::settings::{check_open_closed, check_range, SettingsError};
use serde::Serialize;

/// Most magnetometer blocks that can be asked to agree ([`MagnetometerSettings::agree_blocks`]).
pub const MAX_AGREE_BLOCKS: usize = 16;

/// Most epochs the smoother can keep ([`FusedSettings::smoother_epochs`]).
pub const MAX_SMOOTHER_EPOCHS: usize = 1_000_000;

/// Most steps a straight stretch can span ([`StraightSettings::steps`]).
pub const MAX_STRAIGHT_STEPS: usize = crate::heading::straight::MAX_RUN_STEPS;

/// The window step distance at which [`SpeedSettings::noise`] is the relative noise, m (about
/// four steps: a 2 s window of walking).
pub const SPEED_NOISE_REFERENCE_M: f64 = 2.5;

/// The walking heading `δ`: its prior and how it wanders.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeadingSettings {
    /// Initial heading uncertainty (1σ), degrees, (0, 360]. Default 180: unknown until the
    /// magnetometer (or the device orientation) tells it.
    pub initial_sd_deg: f64,
    /// Heading random walk, deg/√s, (0, 100]: gyroscope noise and tilt errors leaking into yaw.
    /// Default 0.5.
    pub random_walk_dps_sqrt_s: f64,
    /// Step-heading scatter per step (sway), degrees (1σ), (0, 90]. Default 4: a hand-held
    /// phone swings a few degrees about the walking direction.
    pub step_sd_deg: f64,
}

impl Default for HeadingSettings {
    fn default() -> Self {
        Self { initial_sd_deg: 180.0, random_walk_dps_sqrt_s: 0.5, step_sd_deg: 4.0 }
    }
}

impl HeadingSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("initial_sd_deg", self.initial_sd_deg, 0.0, 360.0, "must be in (0, 360] degrees")?;
        check_open_closed("random_walk_dps_sqrt_s", self.random_walk_dps_sqrt_s, 0.0, 100.0, "must be in (0, 100] deg/√s")?;
        check_open_closed("step_sd_deg", self.step_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")
    }
}

/// The gyroscope's vertical bias `b` as a state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GyroBiasSettings {
    /// Estimate the bias. Default true; false holds it at 0 (no initial uncertainty, no random
    /// walk: the ablation `fused-no-bias`).
    pub enabled: bool,
    /// Initial uncertainty (1σ), deg/s, (0, 100]. Default 0.5: a phone gyroscope's turn-on bias.
    pub initial_sd_dps: f64,
    /// Bias random walk, deg/s/√s, (0, 10]. Default 0.005: the bias drifts slowly with
    /// temperature.
    pub random_walk_dps_sqrt_s: f64,
}

impl Default for GyroBiasSettings {
    fn default() -> Self {
        Self { enabled: true, initial_sd_dps: 0.5, random_walk_dps_sqrt_s: 0.005 }
    }
}

impl GyroBiasSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("initial_sd_dps", self.initial_sd_dps, 0.0, 100.0, "must be in (0, 100] deg/s")?;
        check_open_closed("random_walk_dps_sqrt_s", self.random_walk_dps_sqrt_s, 0.0, 10.0, "must be in (0, 10] deg/s/√s")
    }
}

/// The step-length scale `k` as a state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScaleSettings {
    /// Initial uncertainty (1σ), relative, (0, 1]. Default 0.1: it sets how fast the position
    /// covariance grows with the distance walked, since without a speed source nothing observes
    /// the scale (docs/fused.md).
    pub initial_sd: f64,
    /// Step-length scatter per step, relative (1σ), (0, 1]. Default 0.08.
    pub step_sd: f64,
}

impl Default for ScaleSettings {
    fn default() -> Self {
        Self { initial_sd: 0.1, step_sd: 0.08 }
    }
}

impl ScaleSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("initial_sd", self.initial_sd, 0.0, 1.0, "must be in (0, 1]")?;
        check_open_closed("step_sd", self.step_sd, 0.0, 1.0, "must be in (0, 1]")
    }
}

/// A learned model's speed (`fused-dl`) as a measurement of the scale, one per model window:
/// `speed·T = k·(1+β)·ΣL`. A model with a variance head weighs each window by the variance it
/// predicts; every scale correction redraws the walk so far at the new scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedSettings {
    /// Noise of a window's speed, relative (1σ), (0, 10], for a window whose steps cover
    /// [`SPEED_NOISE_REFERENCE_M`]; its variance grows in proportion to the window's step
    /// distance, so that the scale comes out as the ratio of the summed distances. Default 0.25:
    /// per window the model is off by about a fifth.
    pub noise: f64,
    /// The model's speed bias on one walk (1σ, relative), [0, 1]: a state `β` shared by the
    /// windows of one walker, so that they are not fused as independent; the scale then stays
    /// uncertain by about this much however long the walk. 0 removes the state. Default 0.05
    /// (a walker's bias is 5-10 %, docs/learned.md).
    pub bias_sd: f64,
    /// Least distance the steps covered in a window for its speed to measure the scale, m,
    /// [0, 100]. Default 2: three unscaled steps of 0.7 m in the model's 2 s window, a walker in
    /// stride; a window where the walker starts or stops (two steps or fewer) reads fast against
    /// its steps, most of all for models trained on waypoint speeds, which spread a segment's
    /// pauses over its walking (chosen on the tuning parts, docs/fused.md "Which windows measure
    /// the scale").
    pub min_distance_m: f64,
    /// Least share of the walker's own cadence a window's steps must reach for its speed to
    /// measure the scale, [0, 2]: the window's step count against its duration over the median
    /// interval between the walker's recent steps (intervals under 1.5 s, at least 8 of them).
    /// 0 turns it off. Default 0 (off): 0.8 helped the models trained on both buildings in the
    /// mall and the shipped model on the mall's tuning floor, but not on its report floors
    /// (docs/fused.md, "Which windows measure the scale").
    pub min_cadence_share: f64,
    /// How long a window waits for its steps after its end, s, [0, 10]: it is counted once a
    /// step after its end has been reported, or this long after its end. The step detectors
    /// report a step up to 0.58 s after it (median 0.56 s with the mall's phone), so a window
    /// counted at its end misses its last steps and reads the walker's steps short: 15 % of
    /// their distance on the mall's tuning floor. Default 1, chosen with the model trained on
    /// both buildings (on the tuning parts, models that know the mall: B1 6.5-6.6 → 6.1 m);
    /// 0 counts at the window's end (docs/fused.md, "When a window's steps are counted").
    pub settle_s: f64,
}

impl Default for SpeedSettings {
    fn default() -> Self {
        Self { noise: 0.25, bias_sd: 0.05, min_distance_m: 2.0, min_cadence_share: 0.0, settle_s: 1.0 }
    }
}

impl SpeedSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("noise", self.noise, 0.0, 10.0, "must be in (0, 10] (relative)")?;
        check_range("bias_sd", self.bias_sd, 0.0, 1.0, "must be in [0, 1] (relative)")?;
        check_range("min_distance_m", self.min_distance_m, 0.0, 100.0, "must be in [0, 100] m")?;
        check_range("min_cadence_share", self.min_cadence_share, 0.0, 2.0, "must be in [0, 2]")?;
        check_range("settle_s", self.settle_s, 0.0, 10.0, "must be in [0, 10] s")
    }
}

/// Quasi-static magnetometer blocks (Afzal et al.): a block whose field norm, dip and heading
/// in the attitude's frame are steady measures the heading; a disturbed one is never fused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MagnetometerSettings {
    /// Use the magnetometer (or, without one, the device's absolute orientation). Default true.
    pub enabled: bool,
    /// Block length, s, (0, 60]. Default 1.
    pub block_s: f64,
    /// Largest relative spread (1σ) of the field norm within a block, (0, 1]. Default 0.02.
    pub norm_sd: f64,
    /// Largest spread (1σ) of the dip within a block, degrees, (0, 90]. Default 1.5.
    pub dip_sd_deg: f64,
    /// Largest spread (1σ) of the heading in the attitude's frame within a block, degrees,
    /// (0, 90]. Default 3.
    pub heading_sd_deg: f64,
    /// Blocks that must agree (within [`Self::agree_deg`]) to set the first heading, 1 to
    /// [`MAX_AGREE_BLOCKS`]. Default 3: one block in a steady but bent field must not set it.
    pub agree_blocks: usize,
    /// Largest deviation of agreeing blocks from their mean, degrees, (0, 180]. Default 10.
    pub agree_deg: f64,
    /// Least time between two updates, s, [0, 3600]. Default 2: indoor field errors persist
    /// over metres, so blocks close in time are not independent.
    pub min_interval_s: f64,
    /// Noise of a block's heading (1σ), degrees, (0, 180]. Default 20: indoor fields are off by
    /// several degrees even where steady, and by tens near steel (docs/fused.md).
    pub noise_deg: f64,
}

impl Default for MagnetometerSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            block_s: 1.0,
            norm_sd: 0.02,
            dip_sd_deg: 1.5,
            heading_sd_deg: 3.0,
            agree_blocks: 3,
            agree_deg: 10.0,
            min_interval_s: 2.0,
            noise_deg: 20.0,
        }
    }
}

impl MagnetometerSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("block_s", self.block_s, 0.0, 60.0, "must be in (0, 60] s")?;
        check_open_closed("norm_sd", self.norm_sd, 0.0, 1.0, "must be in (0, 1]")?;
        check_open_closed("dip_sd_deg", self.dip_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        check_open_closed("heading_sd_deg", self.heading_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        if !(1..=MAX_AGREE_BLOCKS).contains(&self.agree_blocks) {
            return Err(SettingsError::new("agree_blocks", self.agree_blocks, "must be 1 to 16 blocks"));
        }
        check_open_closed("agree_deg", self.agree_deg, 0.0, 180.0, "must be in (0, 180] degrees")?;
        check_range("min_interval_s", self.min_interval_s, 0.0, 3600.0, "must be in [0, 3600] s")?;
        check_open_closed("noise_deg", self.noise_deg, 0.0, 180.0, "must be in (0, 180] degrees")
    }
}

/// The indoor field's heading error `μ` as a state: a block measures `δ + μ`, and `μ` is the
/// same for blocks at one spot (it decorrelates over distance walked, not over time), so that
/// a minute of blocks in one bent field counts as one block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldErrorSettings {
    /// Its 1σ, degrees, [0, 90]; 0 makes every block independent (noise
    /// [`MagnetometerSettings::noise_deg`] only). Default 10: a route's field offset, which the
    /// walk alone cannot see (docs/fused.md).
    pub sd_deg: f64,
    /// Distance walked over which the error decorrelates, m, (0, 10000]. Default 10,000:
    /// constant over a walk.
    pub length_m: f64,
}

impl Default for FieldErrorSettings {
    fn default() -> Self {
        Self { sd_deg: 10.0, length_m: 10_000.0 }
    }
}

impl FieldErrorSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_range("sd_deg", self.sd_deg, 0.0, 90.0, "must be in [0, 90] degrees")?;
        check_open_closed("length_m", self.length_m, 0.0, 10_000.0, "must be in (0, 10000] m")
    }
}

/// Zero-angular-rate updates while standing still (no step, low gyroscope and accelerometer
/// spread over a block): the vertical rate measured is the bias.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StillSettings {
    /// Use still blocks. Default true.
    pub enabled: bool,
    /// Block length, s, (0, 60]. Default 1.
    pub block_s: f64,
    /// Largest RMS gyroscope norm over a block, deg/s, (0, 1000]. Default 8: a phone held by a
    /// standing person trembles at 3-6 deg/s RMS; turning on the spot is refused by the gate.
    pub gyro_dps: f64,
    /// Largest accelerometer-norm spread (1σ) over a block, m/s², (0, 100]. Default 0.25.
    pub accel_sd_mps2: f64,
    /// Noise of a block's measurement of the bias (1σ), deg/s, (0, 100]. Default 0.5: the
    /// hand's tremor averaged over a block.
    pub noise_dps: f64,
}

impl Default for StillSettings {
    fn default() -> Self {
        Self { enabled: true, block_s: 1.0, gyro_dps: 8.0, accel_sd_mps2: 0.25, noise_dps: 0.5 }
    }
}

impl StillSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_open_closed("block_s", self.block_s, 0.0, 60.0, "must be in (0, 60] s")?;
        check_open_closed("gyro_dps", self.gyro_dps, 0.0, 1000.0, "must be in (0, 1000] deg/s")?;
        check_open_closed("accel_sd_mps2", self.accel_sd_mps2, 0.0, 100.0, "must be in (0, 100] m/s²")?;
        check_open_closed("noise_dps", self.noise_dps, 0.0, 100.0, "must be in (0, 100] deg/s")
    }
}

/// Heuristic drift elimination (Borenstein et al.) on straight stretches: the building's
/// dominant direction `θ` is learnt from the walk's straight stretches (the 4θ circular mean)
/// and carried as a state; a stretch near it measures the drift `δ − θ` (modulo 90°), not the
/// absolute heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StraightSettings {
    /// Use straight stretches. Default true.
    pub enabled: bool,
    /// Steps whose headings must agree for a straight stretch, 2 to [`MAX_STRAIGHT_STEPS`].
    /// Default 5.
    pub steps: usize,
    /// Largest deviation of a stretch's step headings from their mean, degrees, (0, 90].
    /// Default 6.
    pub sd_deg: f64,
    /// Straight steps before the dominant direction is used, at most 1,000,000. Default 20.
    pub min_steps: usize,
    /// Least concentration of the straight headings about the dominant directions (mean
    /// resultant length of 4θ), [0, 1]. Default 0.6.
    pub min_concentration: f64,
    /// Largest angle from a dominant direction at which a stretch is pulled, degrees, (0, 45].
    /// Default 12: diagonals are left alone.
    pub capture_deg: f64,
    /// Noise of a stretch's measurement (1σ), degrees, (0, 90]. Default 4.
    pub noise_deg: f64,
    /// Initial uncertainty of `θ` beyond the heading's own (1σ), degrees, (0, 90]: the spread of
    /// the straight stretches' mean. Default 3.
    pub direction_sd_deg: f64,
}

impl Default for StraightSettings {
    fn default() -> Self {
        Self { enabled: true, steps: 5, sd_deg: 6.0, min_steps: 20, min_concentration: 0.6, capture_deg: 12.0, noise_deg: 4.0, direction_sd_deg: 3.0 }
    }
}

impl StraightSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(2..=MAX_STRAIGHT_STEPS).contains(&self.steps) {
            return Err(SettingsError::new("steps", self.steps, "must be 2 to 32 steps"));
        }
        check_open_closed("sd_deg", self.sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        if self.min_steps > 1_000_000 {
            return Err(SettingsError::new("min_steps", self.min_steps, "must be at most 1000000 steps"));
        }
        check_range("min_concentration", self.min_concentration, 0.0, 1.0, "must be in [0, 1]")?;
        check_open_closed("capture_deg", self.capture_deg, 0.0, 45.0, "must be in (0, 45] degrees")?;
        check_open_closed("noise_deg", self.noise_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        check_open_closed("direction_sd_deg", self.direction_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")
    }
}

/// The building's axis, if known: it measures the dominant direction `θ` (modulo 90°) once
/// drift elimination has learnt it, and the walk so far turns with the correction. The
/// magnetometer's absolute heading indoors is off by the route's field; a building's axis is
/// one number for all its routes (a floor plan, or `inav building-axis` over earlier walks).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BuildingAxisSettings {
    /// The azimuth of one of the building's wall directions (any of the four), degrees
    /// clockwise from the navigation frame's north (true north when
    /// `handheld.heading.offset_rad` holds the declination, else magnetic north), [-360, 360].
    /// Default none: the walk alone.
    pub azimuth_deg: Option<f64>,
    /// Its uncertainty (1σ), degrees, (0, 45]. Default 3.
    pub sd_deg: f64,
}

impl Default for BuildingAxisSettings {
    fn default() -> Self {
        Self { azimuth_deg: None, sd_deg: 3.0 }
    }
}

impl BuildingAxisSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if let Some(a) = self.azimuth_deg {
            check_range("azimuth_deg", a, -360.0, 360.0, "must be in [-360, 360] degrees")?;
        }
        check_open_closed("sd_deg", self.sd_deg, 0.0, 45.0, "must be in (0, 45] degrees")
    }
}

/// Settings of the fused method, one struct per stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FusedSettings {
    /// The handheld pipeline underneath (steps, step length, declination as
    /// `heading.offset_rad`); its attitude is forced to the IMU variant (the magnetometer enters
    /// through the filter here, only while quasi-static).
    pub handheld: HandheldSettings,
    /// The walking heading's prior and random walk.
    pub heading: HeadingSettings,
    /// The gyroscope's vertical bias.
    pub gyro_bias: GyroBiasSettings,
    /// The step-length scale.
    pub scale: ScaleSettings,
    /// A learned model's speed (with a model only).
    pub speed: SpeedSettings,
    /// Quasi-static magnetometer blocks.
    pub magnetometer: MagnetometerSettings,
    /// The indoor field's heading error.
    pub field_error: FieldErrorSettings,
    /// Still blocks (zero angular rate).
    pub still: StillSettings,
    /// Straight stretches (drift elimination).
    pub straight: StraightSettings,
    /// The building's axis.
    pub building_axis: BuildingAxisSettings,
    /// Innovation gate, in standard deviations, (0, 1e6]. Default 3.
    pub gate_sigma: f64,
    /// Filter epochs kept for the smoother ([`super::FusedNav::smoothed`]), preallocated, 0 to
    /// [`MAX_SMOOTHER_EPOCHS`]; about 3-5 per second of walking, ~400 bytes each. Older epochs
    /// drop out, and the path before them keeps what was drawn. 0 turns the smoother off.
    /// Default 4096: a quarter of an hour, 1.5 MiB.
    pub smoother_epochs: usize,
}

impl Default for FusedSettings {
    fn default() -> Self {
        Self {
            handheld: HandheldSettings::default(),
            heading: HeadingSettings::default(),
            gyro_bias: GyroBiasSettings::default(),
            scale: ScaleSettings::default(),
            speed: SpeedSettings::default(),
            magnetometer: MagnetometerSettings::default(),
            field_error: FieldErrorSettings::default(),
            still: StillSettings::default(),
            straight: StraightSettings::default(),
            building_axis: BuildingAxisSettings::default(),
            gate_sigma: 3.0,
            smoother_epochs: 4096,
        }
    }
}

impl FusedSettings {
    /// Checks every rule; an error names the setting by its path (`straight.steps`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.handheld.validate().map_err(|e| e.within("handheld"))?;
        self.heading.validate().map_err(|e| e.within("heading"))?;
        self.gyro_bias.validate().map_err(|e| e.within("gyro_bias"))?;
        self.scale.validate().map_err(|e| e.within("scale"))?;
        self.speed.validate().map_err(|e| e.within("speed"))?;
        self.magnetometer.validate().map_err(|e| e.within("magnetometer"))?;
        self.field_error.validate().map_err(|e| e.within("field_error"))?;
        self.still.validate().map_err(|e| e.within("still"))?;
        self.straight.validate().map_err(|e| e.within("straight"))?;
        self.building_axis.validate().map_err(|e| e.within("building_axis"))?;
        check_open_closed("gate_sigma", self.gate_sigma, 0.0, 1e6, "must be positive (standard deviations)")?;
        if self.smoother_epochs > MAX_SMOOTHER_EPOCHS {
            return Err(SettingsError::new("smoother_epochs", self.smoother_epochs, "must be 0 to 1000000 epochs"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_each_stage_names_its_error() {
        assert!(FusedSettings::default().validate().is_ok());
        let s = FusedSettings { straight: StraightSettings { steps: 1, ..Default::default() }, ..Default::default() };
        assert_eq!(s.validate().unwrap_err().name, "straight.steps");
        let s = FusedSettings { magnetometer: MagnetometerSettings { noise_deg: f64::NAN, ..Default::default() }, ..Default::default() };
        assert_eq!(s.validate().unwrap_err().name, "magnetometer.noise_deg");
        let s = FusedSettings { building_axis: BuildingAxisSettings { azimuth_deg: Some(400.0), ..Default::default() }, ..Default::default() };
        assert_eq!(s.validate().unwrap_err().name, "building_axis.azimuth_deg");
        assert!(FieldErrorSettings { sd_deg: 0.0, ..Default::default() }.validate().is_ok());
        assert!(SpeedSettings { bias_sd: -0.1, ..Default::default() }.validate().is_err());
        assert!(StillSettings { block_s: 0.0, ..Default::default() }.validate().is_err());
        assert!(GyroBiasSettings { initial_sd_dps: f64::INFINITY, ..Default::default() }.validate().is_err());
        assert!(FusedSettings { smoother_epochs: MAX_SMOOTHER_EPOCHS + 1, ..Default::default() }.validate().is_err());
    }
}
