//! Settings of the map-aided method: the motion model it runs on and the particle filter's.

use crate::nav::{FusedSettings, HandheldSettings};
use crate::stride::{StrideModel, StrideSettings};
use crate::settings::{check_open_closed, check_range, SettingsError};
use serde::Serialize;

/// How far a straight run's step headings may lie from their mean, degrees
/// ([`ParticleSettings::axis_run_steps`]; chosen on the mall's tuning floor with 8° for σ).
pub const AXIS_RUN_TOLERANCE_DEG: f64 = 4.0;
/// The spread of a straight run's heading about the plan's nearest axis, 1σ, degrees
/// ([`ParticleSettings::axis_run_steps`]).
pub const AXIS_SD_DEG: f64 = 8.0;
/// The local axes' cell ([`ParticleSettings::axis_radius_m`]), m.
pub const LOCAL_AXES_CELL_M: f64 = 4.0;
/// The longest straight run [`ParticleSettings::axis_run_steps`] may ask for, steps (the
/// headings are kept in a ring of this size).
pub const AXIS_RUN_MAX_STEPS: u32 = crate::heading::straight::MAX_RUN_STEPS as u32;

/// The particle filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParticleSettings {
    /// Particles, 10 to 20,000. Default 1,000.
    pub particles: usize,
    /// Start point uncertainty (1σ), m, (0, 20]. Default 0.5: a waypoint tapped on a plan.
    pub start_sd_m: f64,
    /// Initial heading-offset uncertainty (1σ) when the start heading is the magnetic one,
    /// degrees, (0, 180]. Default 15.
    pub start_heading_sd_deg: f64,
    /// Initial step-scale uncertainty (1σ), relative, (0, 0.5]. Default 0.1.
    pub start_scale_sd: f64,
    /// Step heading noise (1σ per step), degrees, [0, 45]. Default 5.
    pub heading_noise_deg: f64,
    /// Step length noise (1σ per step), relative, [0, 0.5]. Default 0.1.
    pub length_noise: f64,
    /// Random walk of each particle's heading offset (1σ per step), degrees, [0, 10]. Default 0.5.
    pub offset_walk_deg: f64,
    /// Random walk of each particle's step scale (1σ per step), relative, [0, 0.1]. Default 0.005.
    pub scale_walk: f64,
    /// Weight factor of a step that crosses a wall, [0, 1]. Default 0.02: soft, since plans are
    /// imperfect and some waypoints lie on a shop's edge.
    pub wall_weight: f64,
    /// Weight factor of a step that ends off walkable ground, [0, 1]. Default 0.1.
    pub off_plan_weight: f64,
    /// Resample when the effective number of particles falls below this share, (0, 1]. Default 0.5.
    pub resample_below: f64,
    /// The estimate (the position shown live): the weighted mean of the particles in the heaviest
    /// 3 × 3 block of cells this size, m, [0, 20]. Default 2 (a 6 × 6 m block): on the mall's
    /// tuning floor 3.65 m live p75 against 3.74 m for the whole cloud's mean (`docs/map.md`).
    /// 0: the whole cloud's weighted mean. Either way, where that is off walkable ground, the
    /// heaviest block of 1 m cells.
    pub mode_cell_m: f64,
    /// Steps of particle ancestry kept for the smoothed walk, 2 to 100,000. Default 512 (about 4
    /// minutes of walking; 6 MB at 1,000 particles); older steps are frozen.
    pub history_steps: usize,
    /// Follow the motion model's frame turns (its absolute heading corrections) by turning every
    /// particle's offset back, keeping what the plan taught the cloud. Default false: a turn is
    /// the magnetometer's news, and the particles take it.
    pub absorb_frame_turns: bool,
    /// [`MapMotion::HandheldSpeed`]: the share of the particles whose steps take the learned
    /// speed's length; the others take the pipeline's own step (`map-gyro-dl`'s pendulum,
    /// [`MapSettings::speed_stride`]), and the walls weigh the two, [0, 1]. Default 0.3 (chosen on the mall's tuning floor with a model that had seen the
    /// mall and one that had not, docs/map.md). Ignored by the other motion models.
    pub speed_share: f64,
    /// [`MapMotion::HandheldSpeed`]: the model runs on every N-th of its windows, 1 to 10
    /// ([`crate::nav::LearnedSettings::window_every`]; the speed a step takes is then up to N
    /// strides old). Default 1: every other window took a quarter off a walk's time but
    /// cost 0.05 m on the floors nobody tuned on with a model that knew the building
    /// (docs/map.md). Ignored by the other motion models.
    pub speed_window_every: u32,
    /// [`MapMotion::HandheldSpeed`]: the share of the model's walking direction off the phone's
    /// forward axis ([`crate::nav::LearnedNav::last_window_lateral_rad`], its last window's) that
    /// turns every particle's step, [0, 1]. Default 0; `map-gyro-dl`
    /// ([`MapSettings::gyro_speed`]) takes 0.5 (chosen on the mall's tuning floor, docs/map.md).
    /// Ignored by the other motion models.
    pub lateral_share: f64,
    /// The plan's axes on straight walks: after this many steps whose headings all lie within
    /// [`AXIS_RUN_TOLERANCE_DEG`] of their mean (a straight run; then again after as many more),
    /// each particle's weight is multiplied by `axis_floor + (1 − axis_floor)·exp(−d²/2σ²)`,
    /// `d` its walking heading's angle to the nearest of the plan's four wall directions
    /// ([`crate::map::FloorPlan::dominant_azimuth_deg`], or its part's:
    /// [`Self::axis_radius_m`]) and σ [`AXIS_SD_DEG`]: walkers walk
    /// straight along corridors. Steps, 2 to 32, or 0: off. Default 6 (chosen on the mall's
    /// tuning floor, docs/map.md). A plan with no dominant direction is not weighed.
    pub axis_run_steps: u32,
    /// The least factor a straight run's heading puts on a particle's weight
    /// ([`Self::axis_run_steps`]), [0, 1] (1: the axes weigh nothing). Default 0.1: soft, since
    /// a mall's atria and diagonal corridors run along no axis.
    pub axis_floor: f64,
    /// The axes the straight runs are weighed against, m, [0, 100]: 0 the floor's dominant
    /// axis; otherwise each place's own, from the walls within this radius of the estimate
    /// ([`crate::map::axes::LocalAxes`], cells of [`LOCAL_AXES_CELL_M`]), none where no
    /// direction stands out there. Default 0.
    pub axis_radius_m: f64,
    /// Random seed (the filter is deterministic for a seed).
    pub seed: u64,
}

impl Default for ParticleSettings {
    fn default() -> Self {
        Self {
            particles: 1000,
            start_sd_m: 0.5,
            start_heading_sd_deg: 15.0,
            start_scale_sd: 0.1,
            heading_noise_deg: 5.0,
            length_noise: 0.1,
            offset_walk_deg: 0.5,
            scale_walk: 0.005,
            wall_weight: 0.02,
            off_plan_weight: 0.1,
            resample_below: 0.5,
            mode_cell_m: 2.0,
            history_steps: 512,
            absorb_frame_turns: false,
            speed_share: 0.3,
            speed_window_every: 1,
            lateral_share: 0.0,
            axis_run_steps: 6,
            axis_floor: 0.1,
            axis_radius_m: 0.0,
            seed: 1,
        }
    }
}

impl ParticleSettings {
    /// These settings with the fields `given` names (a JSON object of any subset of them, as a
    /// page's `particles` option or `inav eval --particle-settings`), the others kept: the way a
    /// method's own defaults ([`MapSettings::gyro_speed`]'s start scale) stay unless named.
    /// Refused when `given` is not an object or names a field there is not (not checked against
    /// the rules: [`Self::validate`]).
    pub fn with_fields(self, given: &serde_json::Value) -> Result<Self, String> {
        let Some(g) = given.as_object() else { return Err("not a JSON object".into()) };
        let mut v = serde_json::to_value(self).map_err(|e| e.to_string())?;
        if let Some(o) = v.as_object_mut() {
            o.extend(g.iter().map(|(k, x)| (k.clone(), x.clone())));
        }
        serde_json::from_value(v).map_err(|e| e.to_string())
    }

    /// Checks every rule; the first broken one is the error.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(10..=20_000).contains(&self.particles) {
            return Err(SettingsError::new("particles", self.particles, "must be 10 to 20000"));
        }
        if !(2..=100_000).contains(&self.history_steps) {
            return Err(SettingsError::new("history_steps", self.history_steps, "must be 2 to 100000"));
        }
        check_open_closed("start_sd_m", self.start_sd_m, 0.0, 20.0, "must be in (0, 20] m")?;
        check_open_closed("start_heading_sd_deg", self.start_heading_sd_deg, 0.0, 180.0, "must be in (0, 180] degrees")?;
        check_open_closed("start_scale_sd", self.start_scale_sd, 0.0, 0.5, "must be in (0, 0.5]")?;
        check_range("heading_noise_deg", self.heading_noise_deg, 0.0, 45.0, "must be in [0, 45] degrees")?;
        check_range("length_noise", self.length_noise, 0.0, 0.5, "must be in [0, 0.5]")?;
        check_range("offset_walk_deg", self.offset_walk_deg, 0.0, 10.0, "must be in [0, 10] degrees")?;
        check_range("scale_walk", self.scale_walk, 0.0, 0.1, "must be in [0, 0.1]")?;
        check_range("wall_weight", self.wall_weight, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("off_plan_weight", self.off_plan_weight, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("mode_cell_m", self.mode_cell_m, 0.0, 20.0, "must be in [0, 20] m")?;
        check_range("speed_share", self.speed_share, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("lateral_share", self.lateral_share, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("axis_floor", self.axis_floor, 0.0, 1.0, "must be in [0, 1]")?;
        check_range("axis_radius_m", self.axis_radius_m, 0.0, 100.0, "must be in [0, 100] m")?;
        if self.axis_run_steps != 0 && !(2..=AXIS_RUN_MAX_STEPS).contains(&self.axis_run_steps) {
            return Err(SettingsError::new("axis_run_steps", self.axis_run_steps, "must be 0 (off) or 2 to 32 steps"));
        }
        if !(1..=10).contains(&self.speed_window_every) {
            return Err(SettingsError::new("speed_window_every", self.speed_window_every, "must be 1 to 10 windows"));
        }
        check_open_closed("resample_below", self.resample_below, 0.0, 1.0, "must be in (0, 1]")
    }
}

/// The motion model whose steps the particles take.
// The fused settings are the larger; settings are built once per session.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum MapMotion {
    /// The fused filter ([`crate::nav::FusedNav`]; with a model, its learned speed: `fused-dl`).
    Fused(FusedSettings),
    /// The handheld pipeline ([`crate::nav::HandheldPdr`]: `pdr`, or with
    /// [`HandheldSettings::gyro_heading`], `gyro`, the default).
    Handheld(HandheldSettings),
    /// The handheld pipeline's steps (on the gyroscope's heading with
    /// [`HandheldSettings::gyro_heading`]), for [`ParticleSettings::speed_share`] of the
    /// particles as long as the learned model's speed over the step's time, for the others the
    /// pipeline's own length (`map-gyro-dl`; needs a `dl-velocity` model; before its first
    /// window, every particle on the pipeline's length).
    HandheldSpeed(HandheldSettings),
}

/// Settings of the map-aided method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapSettings {
    /// The motion model. Default the handheld pipeline on the gyroscope's heading
    /// ([`HandheldSettings::gyro_heading`]): on the mall's tuning floor its live and smoothed
    /// p75 were 3.74 and 3.55 m against the fused filter's 3.99 and 3.80 m (`docs/map.md`).
    pub motion: MapMotion,
    /// The particle filter.
    pub particles: ParticleSettings,
    /// Give the fused motion model the plan's dominant wall direction as the building's axis
    /// (its drift elimination then knows the corridors' direction from the first straight
    /// stretch), unless its settings name one. Default false: on the mall's tuning floor it
    /// changed nothing (live p75 4.14 against 4.15 m, `docs/map.md`).
    pub plan_axis: bool,
    /// Magnetic declination at the site, degrees east of true north, [-90, 90]: the plan is
    /// drawn to true north and the motion model's frame is magnetic. Default 0.
    pub declination_deg: f64,
}

impl Default for MapSettings {
    fn default() -> Self {
        Self { motion: MapMotion::Handheld(HandheldSettings::gyro_heading()), particles: ParticleSettings::default(), plan_axis: false, declination_deg: 0.0 }
    }
}

impl MapSettings {
    /// `map-gyro-dl`: the gyroscope's steps, a share of the particles
    /// ([`ParticleSettings::speed_share`]) taking them as long as the model's speed
    /// ([`MapMotion::HandheldSpeed`]) and the others as long as the inverted pendulum says
    /// ([`Self::speed_stride`]), the start scale's uncertainty 0.05 and each step's length
    /// noise 0.25, each step turned by half the model's walking direction off the phone's axis
    /// ([`ParticleSettings::lateral_share`] 0.5; all chosen on the mall's tuning floor,
    /// docs/map.md), everything else the default's.
    pub fn gyro_speed() -> Self {
        let d = Self::default();
        let h = HandheldSettings { stride: Self::speed_stride(), ..HandheldSettings::gyro_heading() };
        let particles = ParticleSettings { start_scale_sd: 0.05, length_noise: 0.25, lateral_share: 0.5, ..d.particles };
        Self { motion: MapMotion::HandheldSpeed(h), particles, ..d }
    }

    /// `map-gyro-dl`'s step length beside the model's speed: the inverted pendulum at its
    /// default K and leg length (uncalibrated; on the mall's tuning floor 0.35 m better live
    /// than the fixed 0.7 m step with a model that had not seen the mall, level with one that
    /// had: docs/map.md).
    pub fn speed_stride() -> StrideSettings {
        StrideSettings::with_model(StrideModel::Pendulum)
    }

    /// `map-gyro-dl`'s motion on a caller's handheld settings `h`: the pendulum's step beside
    /// the speed ([`Self::speed_stride`]), or `h`'s own stride where the caller named a fixed
    /// step length (`fixed_step_named`: the CLI's `--step-length`, the page's `step_length_m`).
    pub fn speed_motion(h: HandheldSettings, fixed_step_named: bool) -> MapMotion {
        let stride = if fixed_step_named { StrideSettings { model: StrideModel::Fixed, ..h.stride } } else { Self::speed_stride() };
        MapMotion::HandheldSpeed(HandheldSettings { stride, ..h })
    }

    /// Checks every rule; the first broken one is the error.
    pub fn validate(&self) -> Result<(), SettingsError> {
        match &self.motion {
            MapMotion::Fused(s) => s.validate().map_err(|e| e.within("motion")),
            MapMotion::Handheld(s) | MapMotion::HandheldSpeed(s) => s.validate().map_err(|e| e.within("motion")),
        }?;
        check_range("declination_deg", self.declination_deg, -90.0, 90.0, "must be in [-90, 90] degrees")?;
        self.particles.validate().map_err(|e| e.within("particles"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_fields_go_over_a_method_s_own_defaults_and_unknown_ones_are_refused() {
        let base = MapSettings::gyro_speed().particles;
        let p = base.with_fields(&serde_json::json!({ "seed": 7 })).unwrap();
        assert_eq!((p.seed, p.start_scale_sd), (7, 0.05));
        let p = base.with_fields(&serde_json::json!({ "start_scale_sd": 0.2 })).unwrap();
        assert_eq!(p.start_scale_sd, 0.2);
        assert!(base.with_fields(&serde_json::json!({ "sede": 7 })).is_err());
        assert!(base.with_fields(&serde_json::json!([7])).is_err());
    }
}
