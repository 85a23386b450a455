//! The fused method: the handheld pipeline's steps and attitude, and every heading aid that needs
//! no map, weighed by their uncertainty in one extended Kalman filter.
//!
//! State (10): east and north position (m), `δ`, the angle from the attitude's step heading to
//! the walking heading (rad), `b`, the gyroscope's bias about the vertical (rad/s), `k`, the
//! step-length scale (1 = the stride model's length), `β`, a learned model's relative speed
//! bias on this walk (with a model only), `θ`, the building's dominant direction (rad,
//! modulo 90°, once learnt), `μ`, the indoor field's heading error where the walker is (rad;
//! `mag_error_sd_deg`, 0 turns it off), and a copy of the position at a reference point (for
//! the covariance relative to it, [`FusedNav::mark_reference`]).
//!
//! The smoother (`nav::smoother`, [`FusedNav::smoothed`]) runs backward over the filter's kept
//! epochs: the walk redrawn with what the whole walk says about each step's heading and scale.
//!
//! * **Attitude**: the IMU Madgwick filter (tilt from the accelerometer, yaw integrated from the
//!   gyroscope), so that its yaw error is the integral of the vertical bias: `δ̇ = −b`.
//! * **Steps** (prediction): `p += k·L·(cos ψ, sin ψ)` with `ψ` the attitude's mean heading over
//!   the step plus `δ`; the step's length and heading scatter are process noise.
//! * **Quasi-static magnetometer** (Afzal et al.): per block of `mag_block_s`, the field's norm and
//!   dip must be steady and the heading it gives in the attitude's frame constant, i.e. the field's
//!   change in the device frame is what the gyroscope's rotation explains. Then one measurement of
//!   `δ`; otherwise none: a disturbed stretch is never fused. A chi-square gate on the innovation
//!   is the second line of defence.
//! * **Zero angular rate** while standing still (no step, low gyroscope and accelerometer spread
//!   over a block): the vertical rate measured is the bias.
//! * **Heuristic drift elimination** (Borenstein et al.): the building's dominant directions are
//!   learnt from the walk's own straight stretches (the 4θ circular mean), then carried as a
//!   state `θ`; a straight stretch near one of them measures `heading − θ` (a multiple of 90°):
//!   the drift, not the absolute heading, which stays the magnetometer's to tell. Straight
//!   stretches far from them (diagonals) and curved walking are left alone, and nothing is
//!   pulled until the learnt directions are concentrated. A magnetometer update that turns `θ`
//!   corrects the heading the whole walk shares, so the walk so far turns with it.
//!
//! The steps and the heading aids come from different sensors (accelerometer; gyroscope and
//! magnetometer), so their errors are independent enough to fuse as such. The learned model's
//! speed (`fused-dl`) comes from the same accelerometer as the steps: it measures only the scale
//! (`speed·T = k·(1+β)·ΣL` per window; the steps carry a count, not a length), each window with
//! the variance the model predicts for it when it has a variance head, and with `β`, the bias its
//! windows share on one walker, as a state, so that a minute of windows does not count as a
//! minute of independent evidence.
//!
//! Per sample: constant-time work on fixed-size matrices; nothing is allocated after
//! construction (the trajectory and its covariances have fixed capacities).

use std::collections::VecDeque;
use std::sync::Arc;

use super::handheld::{HandheldPdr, HandheldSettings};
use super::smoother::{History, Op};
use super::{MotionMode, NavDiagnostics, NavEvent, NavState, Navigate, StepEvent};
use crate::attitude::madgwick::MadgwickVariant;
use crate::heading::wrap_pi;
use crate::hygiene::Rejection;
use crate::model::learned::{LearnedModel, ModelWindows};
use crate::model::metadata::OutputSemantics;
use crate::position::{Trajectory, TrajectoryPoint};
use crate::sample::Sample;
use crate::settings::{check_open_closed, check_range, SettingsError};
use nalgebra::{SMatrix, SVector, Vector3};
use serde::Serialize;

/// States: east, north, `δ`, `b`, `k`, `β`, the learned model's relative speed bias on this
/// walk (0 and unused without a model), `θ`, the building's dominant direction (modulo 90°) in
/// the navigation frame (unused until drift elimination has learnt it), `μ` and the reference
/// copy of the position (below).
pub(super) const NS: usize = 10;
pub(super) type StateMat = SMatrix<f64, NS, NS>;
pub(super) type StateVec = SVector<f64, NS>;
pub(super) const E: usize = 0;
pub(super) const N: usize = 1;
pub(super) const D: usize = 2;
pub(super) const B: usize = 3;
pub(super) const K: usize = 4;
pub(super) const M: usize = 5;
pub(super) const T: usize = 6;
/// `μ`, the indoor field's heading error where the walker is (rad): what a quasi-static block
/// measures besides `δ`; correlated over `mag_error_length_m` of walking, constant while standing.
pub(super) const MU: usize = 7;
/// A copy of the east and north position at a reference point ([`FusedNav::mark_reference`]),
/// never measured and never moved: with it the covariance of the position relative to that
/// point is exact (stochastic cloning).
pub(super) const CE: usize = 8;
pub(super) const CN: usize = 9;

/// Settings of the fused method. Angles in degrees where a person sets them (converted once).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FusedSettings {
    /// The handheld pipeline underneath (steps, step length, declination as
    /// `heading.offset_rad`); its attitude is forced to the IMU variant (the magnetometer enters
    /// through the filter here, only while quasi-static).
    pub handheld: HandheldSettings,
    /// Use the magnetometer while quasi-static. Default true.
    pub magnetometer: bool,
    /// Zero-angular-rate updates while standing still. Default true.
    pub zaru: bool,
    /// Heuristic drift elimination. Default true.
    pub hde: bool,
    /// Estimate the gyroscope's vertical bias as a state. Default true; false holds it at 0 (no
    /// initial uncertainty, no random walk: the ablation `fused-no-bias`).
    pub bias: bool,
    /// Noise of the learned model's speed as a measurement of the step-length scale, relative
    /// (1σ) for a window whose steps cover [`SPEED_NOISE_REFERENCE_M`]; its variance grows in
    /// proportion to the window's step distance, so that the scale comes out as the ratio of the
    /// summed distances. Default 0.25: per window the model is off by about a fifth; its bias per
    /// walker (5-10 %, `docs/learned.md`) is what remains after a minute.
    pub speed_noise: f64,
    /// The learned model's speed bias on one walk (1σ, relative): a state `β` the speed
    /// measures together with the scale (`speed·T = k·(1+β)·ΣL`), so that windows of one walker,
    /// whose errors share this bias, are not fused as independent; the scale then stays
    /// uncertain by about this much however long the walk. 0 removes the state (every window
    /// independent). Default 0.05 (chosen on the tuning routes from 0, 0.03, 0.05, 0.08 and 0.12;
    /// docs/fused.md).
    pub speed_bias_sd: f64,
    /// With a model that predicts its speed's variance (`velocity-speed-var`), use that variance
    /// for each window instead of [`Self::speed_noise`]. Default true.
    pub speed_model_variance: bool,
    /// When the learned speed corrects the scale, redraw the walk so far at the new scale (its
    /// trajectory scaled about the start, as the first absolute heading turns it), instead of
    /// keeping the steps already drawn at the scale they had. Default true (docs/fused.md).
    pub speed_rescales_path: bool,
    /// Least distance the steps covered in a window for its speed to measure the scale, m.
    /// Default 1.
    pub speed_min_distance_m: f64,
    /// Initial heading uncertainty (1σ), degrees. Default 180 (unknown until the magnetometer).
    pub initial_heading_sd_deg: f64,
    /// Initial vertical gyro bias uncertainty (1σ), deg/s. Default 0.5.
    pub initial_bias_sd_dps: f64,
    /// Initial step-length scale uncertainty (1σ). Default 0.1: it sets how fast the position
    /// covariance grows with the distance walked (without a speed source nothing observes the
    /// scale); 0.15 and 0.05 gave 86 % and 54 % of the tuning routes' landmarks inside 1σ
    /// (start-pose), 0.1 gave 79 % (docs/fused.md).
    pub initial_scale_sd: f64,
    /// Heading random walk, deg/√s (gyroscope noise, tilt errors leaking into yaw). Default 0.5
    /// (chosen on the tuning routes from 0.2, 0.5 and 1; docs/fused.md).
    pub heading_rw_dps_sqrt_s: f64,
    /// Bias random walk, deg/s/√s. Default 0.005.
    pub bias_rw_dps_sqrt_s: f64,
    /// Step-length scatter per step, relative (1σ). Default 0.08.
    pub step_length_sd: f64,
    /// Step-heading scatter per step (sway), degrees (1σ). Default 4.
    pub step_heading_sd_deg: f64,
    /// Magnetometer block length, s. Default 1.
    pub mag_block_s: f64,
    /// Least steps within a quasi-static block. Default 0 (blocks while standing count too: 1
    /// helped `start-position` and hurt `start-pose` on the tuning routes; docs/fused.md).
    pub mag_min_steps: u32,
    /// Largest relative spread (1σ) of the field norm within a quasi-static block. Default 0.02.
    pub mag_norm_sd: f64,
    /// Largest spread (1σ) of the dip within a quasi-static block, degrees. Default 1.5.
    pub mag_dip_sd_deg: f64,
    /// Largest spread (1σ) of the magnetometer's heading in the attitude's frame within a block,
    /// degrees. Default 3.
    pub mag_heading_sd_deg: f64,
    /// Quasi-static blocks that must agree (within `mag_agree_deg`) to set the heading. Default 3.
    pub mag_agree_blocks: usize,
    /// Largest deviation of agreeing blocks from their mean, degrees. Default 10.
    pub mag_agree_deg: f64,
    /// Least time between two magnetometer updates, s: indoor field errors persist over metres,
    /// so blocks close in time are not independent. Default 2.
    pub mag_min_interval_s: f64,
    /// Noise of a quasi-static magnetometer heading (1σ), degrees. Default 20 (indoor fields are
    /// off by several degrees even where steady, and by tens near steel; since drift
    /// elimination no longer gates the magnetometer out, every block is averaged in: chosen on
    /// the tuning routes from 4-25°, docs/fused.md).
    pub mag_noise_deg: f64,
    /// The indoor field's heading error as a state `μ` (1σ), degrees: a quasi-static block
    /// measures `δ + μ`, and `μ` is the same for blocks at one spot (it decorrelates over
    /// [`Self::mag_error_length_m`] of walking, not over time), so that a minute of blocks while
    /// standing in one bent field counts as one block. 0: every block independent (noise
    /// [`Self::mag_noise_deg`] only). Default 10 with [`Self::mag_error_length_m`] 10 km: the
    /// route's field offset, constant over a walk, which the walk cannot see (the tuning walks'
    /// offsets: RMS 9.7°); it changes the estimates by centimetres and the covariance by what
    /// the landmark errors show (docs/fused.md). A short length (3 m, with a 5° block noise,
    /// one block per second) was better on the tuning routes and worse held out.
    pub mag_error_sd_deg: f64,
    /// Distance walked over which the field's heading error decorrelates, m. Default 10,000
    /// (constant over a walk).
    pub mag_error_length_m: f64,
    /// Still-detection block length, s. Default 1.
    pub still_block_s: f64,
    /// Largest RMS gyroscope norm over a still block, deg/s. Default 8 (a phone held by a
    /// standing person trembles at 3-6 deg/s RMS; turning on the spot is refused by the gate).
    pub still_gyro_dps: f64,
    /// Largest accelerometer-norm spread (1σ) while still, m/s². Default 0.25.
    pub still_accel_sd_mps2: f64,
    /// Noise of a zero-rate measurement of the bias (1σ), deg/s. Default 0.5 (the hand's tremor
    /// averaged over a block).
    pub zaru_noise_dps: f64,
    /// Steps whose headings must agree for a straight stretch. Default 5.
    pub straight_steps: usize,
    /// Largest deviation of a straight stretch's step headings from their mean, degrees. Default 6.
    pub straight_sd_deg: f64,
    /// Straight steps before the dominant directions are used. Default 20.
    pub hde_min_steps: usize,
    /// Least concentration of the straight headings about the dominant directions (mean resultant
    /// length of 4θ, 0-1). Default 0.6.
    pub hde_min_concentration: f64,
    /// Largest angle from a dominant direction at which a straight stretch is pulled, degrees.
    /// Default 12.
    pub hde_capture_deg: f64,
    /// Noise of a drift-elimination measurement (1σ), degrees. Default 4.
    pub hde_noise_deg: f64,
    /// The dominant direction as a state `θ` (initialised, with the heading's uncertainty, when
    /// the straight stretches first concentrate): a straight stretch then measures the walking
    /// heading *relative to* `θ`, which holds the heading's drift but says nothing of its
    /// absolute value, so the heading's absolute uncertainty stays what the magnetometer (or the
    /// device orientation) made it. False: the direction learnt is taken as known, and each
    /// stretch measures the absolute heading (the filter grows sure of a heading nothing
    /// absolute measured, and gates the magnetometer from then on). Default true (docs/fused.md).
    pub hde_direction_state: bool,
    /// With the dominant direction as a state: when a magnetometer (or device orientation)
    /// update turns `θ`, i.e. corrects the absolute heading that the whole walk shares rather
    /// than the drift, turn the walk so far with it (its trajectory about the start, as the
    /// first heading does), so that its shape stays what the relative heading made it. Default
    /// true (docs/fused.md).
    pub mag_rotates_path: bool,
    /// Initial uncertainty of `θ` beyond the heading's own (1σ), degrees: the spread of the
    /// straight stretches' mean. Default 3.
    pub hde_direction_sd_deg: f64,
    /// The building's axis, if known: the azimuth of one of its wall directions (any of the
    /// four), degrees clockwise from the navigation frame's north (true north when
    /// `handheld.heading.offset_rad` holds the declination, else magnetic north). When drift
    /// elimination first learns the walk's dominant direction `θ`, this measures it (modulo
    /// 90°), and the walk so far turns with the correction. The magnetometer's absolute heading
    /// indoors is off by the route's field (5-15° per route, docs/fused.md); a building's axis is
    /// one number for all its routes: from a floor plan, or the consensus of earlier walks'
    /// dominant directions there (`inav building-axis`), which averages the routes' fields.
    /// Default none (the walk alone).
    pub building_axis_deg: Option<f64>,
    /// Uncertainty of [`Self::building_axis_deg`] (1σ), degrees. Default 3.
    pub building_axis_sd_deg: f64,
    /// Innovation gate, in standard deviations. Default 3.
    pub gate_sigma: f64,
    /// Filter epochs kept for the smoother ([`FusedNav::smoothed`]: what the whole walk says
    /// about the heading and the scale at each step), preallocated; about 3-5 per second of
    /// walking, ~400 bytes each (1.5 MiB for the default). Older epochs drop out, and the path
    /// before them keeps what was drawn. 0 turns the smoother off. Default 4096 (a quarter of an
    /// hour).
    pub smoother_epochs: usize,
}

impl Default for FusedSettings {
    fn default() -> Self {
        Self {
            handheld: HandheldSettings::default(),
            magnetometer: true,
            zaru: true,
            hde: true,
            bias: true,

            speed_noise: 0.25,
            speed_bias_sd: 0.05,
            speed_model_variance: true,
            speed_rescales_path: true,
            speed_min_distance_m: 1.0,
            initial_heading_sd_deg: 180.0,
            initial_bias_sd_dps: 0.5,
            initial_scale_sd: 0.1,
            heading_rw_dps_sqrt_s: 0.5,
            bias_rw_dps_sqrt_s: 0.005,
            step_length_sd: 0.08,
            step_heading_sd_deg: 4.0,
            mag_block_s: 1.0,
            mag_min_steps: 0,
            mag_norm_sd: 0.02,
            mag_dip_sd_deg: 1.5,
            mag_heading_sd_deg: 3.0,
            mag_agree_blocks: 3,
            mag_agree_deg: 10.0,
            mag_min_interval_s: 2.0,
            mag_noise_deg: 20.0,
            mag_error_sd_deg: 10.0,
            mag_error_length_m: 10_000.0,
            still_block_s: 1.0,
            still_gyro_dps: 8.0,
            still_accel_sd_mps2: 0.25,
            zaru_noise_dps: 0.5,
            straight_steps: 5,
            straight_sd_deg: 6.0,
            hde_min_steps: 20,
            hde_min_concentration: 0.6,
            hde_capture_deg: 12.0,
            hde_noise_deg: 4.0,
            hde_direction_state: true,
            mag_rotates_path: true,
            hde_direction_sd_deg: 3.0,
            building_axis_deg: None,
            building_axis_sd_deg: 3.0,
            gate_sigma: 3.0,
            smoother_epochs: 4096,
        }
    }
}

/// The time update over `dt` s from state `x`: `δ ← δ − b·dt`, with the heading's and the
/// bias's random walks (the predicted state, `F`, `Q`). The filter and its smoother share it.
pub(super) fn time_model(s: &FusedSettings, x: &StateVec, dt: f64) -> (StateVec, StateMat, StateMat) {
    let mut f = StateMat::identity();
    f[(D, B)] = -dt;
    let mut q = StateMat::zeros();
    q[(D, D)] = s.heading_rw_dps_sqrt_s.to_radians().powi(2) * dt;
    q[(B, B)] = if s.bias { s.bias_rw_dps_sqrt_s.to_radians().powi(2) * dt } else { 0.0 };
    let mut xp = *x;
    xp[D] = wrap_pi(x[D] - x[B] * dt);
    (xp, f, q)
}

/// A step of (unscaled) length `l` and attitude heading `psi_att` from state `x`:
/// `p ← p + k·l·(cos ψ, sin ψ)`, `ψ = psi_att + δ`, with the step's length and heading scatter
/// as process noise, and the field's error decaying with the distance (the predicted state,
/// `F`, `Q`, `ψ`). The filter and its smoother share it.
pub(super) fn step_model(s: &FusedSettings, x: &StateVec, l: f64, psi_att: f64) -> (StateVec, StateMat, StateMat, f64) {
    let k = x[K];
    let psi = wrap_pi(psi_att + x[D]);
    let (c, sn) = (psi.cos(), psi.sin());
    let mut f = StateMat::identity();
    f[(E, D)] = -k * l * sn;
    f[(E, K)] = l * c;
    f[(N, D)] = k * l * c;
    f[(N, K)] = l * sn;
    // Per-step scatter of length and heading, mapped into the position.
    let (sl, sh) = (s.step_length_sd * k * l, s.step_heading_sd_deg.to_radians());
    let g = SMatrix::<f64, 2, 2>::new(c, -k * l * sn, sn, k * l * c);
    let qs = g * SMatrix::<f64, 2, 2>::new(sl * sl, 0.0, 0.0, sh * sh) * g.transpose();
    let mut q = StateMat::zeros();
    q.fixed_view_mut::<2, 2>(E, E).copy_from(&qs);
    // The field's error decorrelates with the distance walked (first-order Gauss-Markov).
    let phi = (-(k * l).abs() / s.mag_error_length_m).exp();
    f[(MU, MU)] = phi;
    q[(MU, MU)] = s.mag_error_sd_deg.to_radians().powi(2) * (1.0 - phi * phi);
    let mut xp = *x;
    xp[E] += k * l * c;
    xp[N] += k * l * sn;
    xp[MU] *= phi;
    (xp, f, q, psi)
}

/// The change of frame by `angle` for the state: the position and its reference copy turn
/// (for `T · P · Tᵀ`).
pub(super) fn frame_turn(angle: f64) -> StateMat {
    let mut t = StateMat::identity();
    t.fixed_view_mut::<2, 2>(E, E).copy_from(&rotation(angle));
    t.fixed_view_mut::<2, 2>(CE, CE).copy_from(&rotation(angle));
    t
}

/// A filter for covariances kept one per trajectory point, after the trajectory decimated its
/// older part: true for the times it kept (called in time order; one merge pass).
fn kept_by(trajectory: &Trajectory) -> impl FnMut(f64) -> bool + '_ {
    let mut kept = trajectory.points().map(|p| p.t_s).peekable();
    move |t| {
        while kept.peek().is_some_and(|&k| k < t) {
            kept.next();
        }
        kept.peek() == Some(&t)
    }
}

/// The counter-clockwise rotation by `angle` of the plane.
fn rotation(angle: f64) -> SMatrix<f64, 2, 2> {
    let (c, s) = (angle.cos(), angle.sin());
    SMatrix::<f64, 2, 2>::new(c, -s, s, c)
}

/// Most magnetometer blocks that can be asked to agree.
pub const MAX_AGREE_BLOCKS: usize = 16;

/// Most epochs the smoother can keep ([`FusedSettings::smoother_epochs`]).
pub const MAX_SMOOTHER_EPOCHS: usize = 1_000_000;

/// Most steps a straight stretch can span (the ring of recent step headings).
pub const MAX_STRAIGHT_STEPS: usize = 32;
/// Straight steps kept for the dominant direction's mode.
const STRAIGHT_RING: usize = 64;

impl FusedSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.handheld.validate().map_err(|e| e.within("handheld"))?;
        check_open_closed("speed_noise", self.speed_noise, 0.0, 10.0, "must be in (0, 10] (relative)")?;
        check_range("speed_bias_sd", self.speed_bias_sd, 0.0, 1.0, "must be in [0, 1] (relative)")?;
        check_range("speed_min_distance_m", self.speed_min_distance_m, 0.0, 100.0, "must be in [0, 100] m")?;
        check_open_closed("initial_heading_sd_deg", self.initial_heading_sd_deg, 0.0, 360.0, "must be in (0, 360] degrees")?;
        check_open_closed("initial_bias_sd_dps", self.initial_bias_sd_dps, 0.0, 100.0, "must be in (0, 100] deg/s")?;
        check_open_closed("initial_scale_sd", self.initial_scale_sd, 0.0, 1.0, "must be in (0, 1]")?;
        check_open_closed("heading_rw_dps_sqrt_s", self.heading_rw_dps_sqrt_s, 0.0, 100.0, "must be in (0, 100] deg/√s")?;
        check_open_closed("bias_rw_dps_sqrt_s", self.bias_rw_dps_sqrt_s, 0.0, 10.0, "must be in (0, 10] deg/s/√s")?;
        check_open_closed("step_length_sd", self.step_length_sd, 0.0, 1.0, "must be in (0, 1]")?;
        check_open_closed("step_heading_sd_deg", self.step_heading_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        check_open_closed("mag_block_s", self.mag_block_s, 0.0, 60.0, "must be in (0, 60] s")?;
        check_open_closed("mag_norm_sd", self.mag_norm_sd, 0.0, 1.0, "must be in (0, 1]")?;
        check_open_closed("mag_dip_sd_deg", self.mag_dip_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        check_open_closed("mag_heading_sd_deg", self.mag_heading_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        if !(1..=MAX_AGREE_BLOCKS).contains(&self.mag_agree_blocks) {
            return Err(SettingsError::new("mag_agree_blocks", self.mag_agree_blocks, "must be 1 to 16 blocks"));
        }
        check_open_closed("mag_agree_deg", self.mag_agree_deg, 0.0, 180.0, "must be in (0, 180] degrees")?;
        check_range("mag_min_interval_s", self.mag_min_interval_s, 0.0, 3600.0, "must be in [0, 3600] s")?;
        check_open_closed("mag_noise_deg", self.mag_noise_deg, 0.0, 180.0, "must be in (0, 180] degrees")?;
        check_range("mag_error_sd_deg", self.mag_error_sd_deg, 0.0, 90.0, "must be in [0, 90] degrees")?;
        check_open_closed("mag_error_length_m", self.mag_error_length_m, 0.0, 10_000.0, "must be in (0, 10000] m")?;
        check_open_closed("still_block_s", self.still_block_s, 0.0, 60.0, "must be in (0, 60] s")?;
        check_open_closed("still_gyro_dps", self.still_gyro_dps, 0.0, 1000.0, "must be in (0, 1000] deg/s")?;
        check_open_closed("still_accel_sd_mps2", self.still_accel_sd_mps2, 0.0, 100.0, "must be in (0, 100] m/s²")?;
        check_open_closed("zaru_noise_dps", self.zaru_noise_dps, 0.0, 100.0, "must be in (0, 100] deg/s")?;
        if !(2..=MAX_STRAIGHT_STEPS).contains(&self.straight_steps) {
            return Err(SettingsError::new("straight_steps", self.straight_steps, "must be 2 to 32 steps"));
        }
        check_open_closed("straight_sd_deg", self.straight_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        if self.hde_min_steps > 1_000_000 {
            return Err(SettingsError::new("hde_min_steps", self.hde_min_steps, "must be at most 1000000 steps"));
        }
        check_range("hde_min_concentration", self.hde_min_concentration, 0.0, 1.0, "must be in [0, 1]")?;
        check_open_closed("hde_capture_deg", self.hde_capture_deg, 0.0, 45.0, "must be in (0, 45] degrees")?;
        check_open_closed("hde_noise_deg", self.hde_noise_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        check_open_closed("hde_direction_sd_deg", self.hde_direction_sd_deg, 0.0, 90.0, "must be in (0, 90] degrees")?;
        if let Some(a) = self.building_axis_deg {
            check_range("building_axis_deg", a, -360.0, 360.0, "must be in [-360, 360] degrees")?;
        }
        check_open_closed("building_axis_sd_deg", self.building_axis_sd_deg, 0.0, 45.0, "must be in (0, 45] degrees")?;
        check_open_closed("gate_sigma", self.gate_sigma, 0.0, 1e6, "must be positive (standard deviations)")?;
        if self.smoother_epochs > MAX_SMOOTHER_EPOCHS {
            return Err(SettingsError::new("smoother_epochs", self.smoother_epochs, "must be 0 to 1000000 epochs"));
        }
        Ok(())
    }
}

/// What the filter did, for inspection.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FusedDiagnostics {
    /// Magnetometer blocks found quasi-static and fused.
    pub mag_updates: u64,
    /// Magnetometer blocks refused as not quasi-static.
    pub mag_disturbed_blocks: u64,
    /// Quasi-static blocks refused by the innovation gate.
    pub mag_gated: u64,
    /// Learned-speed updates of the scale (windows with a model).
    pub speed_updates: u64,
    /// Windows whose speed was refused by the gate or skipped (too little walking, model error).
    pub speed_skipped: u64,
    /// Zero-angular-rate updates (still blocks).
    pub zaru_updates: u64,
    /// Drift-elimination updates.
    pub hde_updates: u64,
    /// Straight-stretch steps seen by drift elimination.
    pub straight_steps: u64,
    /// Learnt dominant direction (modulo 90°), degrees counter-clockwise from the navigation
    /// frame's east, once concentrated.
    pub dominant_deg: Option<f64>,
    /// 1σ of [`Self::dominant_deg`] once it is a state, degrees (the absolute heading's
    /// uncertainty included).
    pub dominant_sd_deg: Option<f64>,
    /// Whether the building's axis ([`FusedSettings::building_axis_deg`]) was fused (false when
    /// none is set, before the dominant direction is learnt, or when it was gated out).
    pub building_axis_fused: bool,
    /// Bias estimate, deg/s.
    pub bias_dps: f64,
    /// Bias uncertainty (1σ), deg/s.
    pub bias_sd_dps: f64,
    /// Step-length scale estimate.
    pub scale: f64,
    /// The learned model's relative speed bias on this walk (`β`), and its 1σ (0 without a
    /// model or with [`FusedSettings::speed_bias_sd`] 0).
    pub speed_bias: f64,
    /// 1σ of [`Self::speed_bias`].
    pub speed_bias_sd: f64,
    /// Walking-heading uncertainty (1σ), degrees.
    pub heading_sd_deg: f64,
}

impl FusedDiagnostics {
    /// [`Self::dominant_deg`] as an azimuth, degrees clockwise from the navigation frame's north,
    /// in [0, 90): what [`FusedSettings::building_axis_deg`] takes and
    /// [`crate::heading::axis::axis_of`] averages over walks.
    pub fn dominant_azimuth_deg(&self) -> Option<f64> {
        self.dominant_deg.map(|t| (90.0 - t).rem_euclid(90.0))
    }
}

/// A point's position covariance, m²: (east-east, east-north, north-north).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PositionCovariance {
    /// Time, s.
    pub t_s: f64,
    /// Variance east, m².
    pub ee_m2: f64,
    /// Covariance east-north, m².
    pub en_m2: f64,
    /// Variance north, m².
    pub nn_m2: f64,
}

/// The fused filter's walk smoothed ([`FusedNav::smoothed`]).
#[derive(Debug, Clone)]
pub struct SmoothedPath {
    /// The path: the start and one point per step.
    pub trajectory: Trajectory,
    /// The smoothed position covariance at each point of [`Self::trajectory`], same order.
    pub covariances: Vec<PositionCovariance>,
    /// Steps smoothed.
    pub steps: usize,
    gains: super::smoother::Gains,
}

impl SmoothedPath {
    /// The position covariance at `t_s`, linearly interpolated between points.
    pub fn covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        interpolate_covariance(self.covariances.len(), |i| self.covariances[i], t_s)
    }

    /// The covariance of the position at `t_s` relative to the position at `t0_s` (the position
    /// after the last step at or before each): what a walk put on a known point at `t0_s` is
    /// uncertain by at `t_s`. The uncertainty gathered before `t0_s` (the steps before the
    /// first absolute heading, with a heading σ of 180°) is not in it, and neither is what the
    /// two positions share. `None` when no step lies between them or when the steps before
    /// `t0_s` fell out of the smoother's ring.
    pub fn relative_covariance(&self, t0_s: f64, t_s: f64) -> Option<PositionCovariance> {
        self.gains.relative_covariance(t0_s, t_s)
    }
}

/// The covariance at `t_s` among `n` time-ordered ones (`get(i)`), linearly interpolated.
fn interpolate_covariance(n: usize, get: impl Fn(usize) -> PositionCovariance, t_s: f64) -> Option<PositionCovariance> {
    if n == 0 {
        return None;
    }
    let first = get(0);
    if t_s <= first.t_s || !t_s.is_finite() {
        return Some(first);
    }
    // First index whose time is after `t_s`.
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if get(mid).t_s <= t_s {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    if lo >= n {
        return Some(get(n - 1));
    }
    let (a, b) = (get(lo - 1), get(lo));
    let u = if b.t_s > a.t_s { (t_s - a.t_s) / (b.t_s - a.t_s) } else { 1.0 };
    let l = |x: f64, y: f64| x + u * (y - x);
    Some(PositionCovariance { t_s, ee_m2: l(a.ee_m2, b.ee_m2), en_m2: l(a.en_m2, b.en_m2), nn_m2: l(a.nn_m2, b.nn_m2) })
}

#[derive(Debug, Clone, Copy, Default)]
struct MagBlock {
    t0: f64,
    n: u32,
    steps: u32,
    sc: f64,
    ss: f64,
    norm: f64,
    norm2: f64,
    dip: f64,
    dip2: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct StillBlock {
    t0: f64,
    n_gyro: u32,
    gyro2: f64,
    sum_up: f64,
    n_acc: u32,
    acc: f64,
    acc2: f64,
    stepped: bool,
}

/// The window step distance at which [`FusedSettings::speed_noise`] is the relative noise, m
/// (about four steps: a 2 s window of walking).
pub const SPEED_NOISE_REFERENCE_M: f64 = 2.5;

/// Steps kept for the speed measurement (the last window's worth and more).
const STEP_RING: usize = 64;

/// The fused method, streaming.
#[derive(Debug, Clone)]
pub struct FusedNav {
    settings: FusedSettings,
    pdr: HandheldPdr,
    speed: Option<ModelWindows>,
    step_ring: [(f64, f64); STEP_RING],
    step_ring_i: usize,
    x: StateVec,
    p: StateMat,
    t_prop: f64,
    mag: MagBlock,
    still: StillBlock,
    recent: [f64; MAX_STRAIGHT_STEPS],
    recent_n: usize,
    recent_i: usize,
    c4: f64,
    s4: f64,
    n4: u64,
    /// The last straight steps' headings (navigation frame), for the dominant direction's mode.
    straight_ring: [f64; STRAIGHT_RING],
    straight_ring_n: usize,
    straight_ring_i: usize,
    /// Whether `θ` (the dominant direction state) has been initialised.
    direction_known: bool,
    heading_known: bool,
    candidates: [f64; MAX_AGREE_BLOCKS],
    candidates_n: usize,
    last_mag_s: f64,
    trajectory: Trajectory,
    /// Each trajectory point's covariance, absolute and relative to the reference point (NaN
    /// before one is marked).
    covariances: VecDeque<(PositionCovariance, PositionCovariance)>,
    capacity: usize,
    /// Whether [`FusedNav::mark_reference`] was called.
    reference: bool,
    /// Where the walk started, in the navigation frame: the origin, moved by the walk's turns
    /// about a reference point. A scale correction redraws the walk about it.
    start_m: (f64, f64),
    distance_m: f64,
    steps: u64,
    last_step: Option<StepEvent>,
    diag: FusedDiagnostics,
    history: History,
}

impl FusedNav {
    /// A fused navigator at the origin; settings outside their rules are refused.
    pub fn new(settings: FusedSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let mut handheld = settings.handheld;
        handheld.attitude.variant = MadgwickVariant::Imu;
        let pdr = HandheldPdr::new(handheld)?;

        let mut p = StateMat::zeros();
        p[(D, D)] = settings.initial_heading_sd_deg.to_radians().powi(2);
        p[(B, B)] = if settings.bias { settings.initial_bias_sd_dps.to_radians().powi(2) } else { 0.0 };
        p[(K, K)] = settings.initial_scale_sd.powi(2);
        p[(MU, MU)] = settings.mag_error_sd_deg.to_radians().powi(2);
        let cap = handheld.trajectory_capacity;
        Ok(Self {
            settings,
            pdr,
            speed: None,
            step_ring: [(f64::NEG_INFINITY, 0.0); STEP_RING],
            step_ring_i: 0,
            x: StateVec::from([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            reference: false,
            start_m: (0.0, 0.0),
            p,
            t_prop: f64::NAN,
            mag: MagBlock { t0: f64::NAN, ..Default::default() },
            still: StillBlock { t0: f64::NAN, ..Default::default() },
            recent: [0.0; MAX_STRAIGHT_STEPS],
            recent_n: 0,
            recent_i: 0,
            c4: 0.0,
            s4: 0.0,
            n4: 0,
            straight_ring: [0.0; STRAIGHT_RING],
            straight_ring_n: 0,
            straight_ring_i: 0,
            direction_known: false,
            heading_known: false,
            candidates: [0.0; MAX_AGREE_BLOCKS],
            candidates_n: 0,
            last_mag_s: f64::NEG_INFINITY,
            trajectory: Trajectory::with_capacity(cap),
            covariances: VecDeque::with_capacity(cap.max(2)),
            capacity: cap.max(2),
            distance_m: 0.0,
            steps: 0,
            last_step: None,
            diag: FusedDiagnostics { scale: 1.0, ..Default::default() },
            history: History::new(settings.smoother_epochs),
        })
    }

    /// A fused navigator that also runs `model` (a `dl-velocity` model: velocity per window) and
    /// fuses its speed as a measurement of the step-length scale. The steps and the model read
    /// the same accelerometer; the model informs only the scale (the steps carry no information
    /// on it, only a count), so nothing is counted twice; its error shared by one walker's
    /// windows is the state `β` (`speed_bias_sd`), and each window's own is the variance the
    /// model predicts for it where it has a variance head (`docs/fused.md`).
    pub fn with_model(settings: FusedSettings, model: Arc<LearnedModel>) -> Result<Self, SettingsError> {
        let mut nav = Self::new(settings)?;
        if !super::LearnedMethod::DlVelocity.accepts(model.semantics()) {
            return Err(super::learned::model_mismatch(super::LearnedMethod::DlVelocity, model.semantics()));
        }
        nav.speed = Some(ModelWindows::new(model)?);
        nav.p[(M, M)] = nav.settings.speed_bias_sd.powi(2);
        Ok(nav)
    }

    /// Settings in use.
    pub fn settings(&self) -> &FusedSettings {
        &self.settings
    }

    /// The handheld pipeline underneath.
    pub fn handheld(&self) -> &HandheldPdr {
        &self.pdr
    }

    /// What the filter did, and its estimates of the bias, the scale and the heading's uncertainty.
    pub fn fused_diagnostics(&self) -> FusedDiagnostics {
        FusedDiagnostics {
            bias_dps: self.x[B].to_degrees(),
            bias_sd_dps: self.p[(B, B)].max(0.0).sqrt().to_degrees(),
            scale: self.x[K],
            speed_bias: self.x[M],
            speed_bias_sd: self.p[(M, M)].max(0.0).sqrt(),
            heading_sd_deg: self.p[(D, D)].max(0.0).sqrt().to_degrees(),
            dominant_deg: if self.direction_known { Some(self.x[T].to_degrees()) } else { self.dominant_rad().map(f64::to_degrees) },
            dominant_sd_deg: self.direction_known.then(|| self.p[(T, T)].max(0.0).sqrt().to_degrees()),
            ..self.diag
        }
    }

    /// The current position covariance.
    pub fn position_covariance(&self) -> PositionCovariance {
        PositionCovariance { t_s: self.t_prop, ee_m2: self.p[(E, E)], en_m2: self.p[(E, N)], nn_m2: self.p[(N, N)] }
    }

    /// The position covariance at each trajectory point (same order, decimated with it).
    pub fn covariances(&self) -> impl ExactSizeIterator<Item = &PositionCovariance> + '_ {
        self.covariances.iter().map(|c| &c.0)
    }

    /// From now on, also carry the covariance of the position relative to the current one
    /// (a known point the walker is at: a landmark, a scanned code, the start a page put the
    /// walk on), exactly, by keeping a copy of the position in the state (stochastic cloning;
    /// nothing measures it, so the heading, scale and bias estimates do not change). The walk's
    /// later turns (an absolute heading correction that the walk so far shares) pivot on this
    /// point instead of the origin, so that it stays where it was put: the walk's shape is the
    /// same, only its place. A later call moves the reference.
    pub fn mark_reference(&mut self) {
        self.x[CE] = self.x[E];
        self.x[CN] = self.x[N];
        for i in 0..NS {
            self.p[(CE, i)] = self.p[(E, i)];
            self.p[(CN, i)] = self.p[(N, i)];
        }
        for i in 0..NS {
            self.p[(i, CE)] = self.p[(i, E)];
            self.p[(i, CN)] = self.p[(i, N)];
        }
        self.reference = true;
    }

    /// The covariance of the current position relative to the reference point
    /// ([`Self::mark_reference`]), or `None` before one is marked.
    pub fn relative_position_covariance(&self) -> Option<PositionCovariance> {
        self.reference.then(|| self.relative_now())
    }

    fn relative_now(&self) -> PositionCovariance {
        let p = &self.p;
        let (ee, en, nn) = (
            p[(E, E)] + p[(CE, CE)] - 2.0 * p[(E, CE)],
            p[(E, N)] + p[(CE, CN)] - p[(E, CN)] - p[(CE, N)],
            p[(N, N)] + p[(CN, CN)] - 2.0 * p[(N, CN)],
        );
        PositionCovariance { t_s: self.t_prop, ee_m2: ee.max(0.0), en_m2: en, nn_m2: nn.max(0.0) }
    }

    /// The covariance relative to the reference point at `t_s`, linearly interpolated between
    /// trajectory points; `None` before a reference was marked.
    pub fn relative_covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        let c = interpolate_covariance(self.covariances.len(), |i| self.covariances[i].1, t_s)?;
        (c.ee_m2.is_finite() && c.nn_m2.is_finite()).then_some(c)
    }

    /// The position covariance at `t_s`, linearly interpolated between trajectory points.
    pub fn covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        interpolate_covariance(self.covariances.len(), |i| self.covariances[i].0, t_s)
    }

    /// The walk smoothed: every step's heading and scale as the whole walk so far tells them
    /// (a Rauch-Tung-Striebel pass over the filter's kept epochs, `nav::smoother`), the path
    /// dead-reckoned again from them, and each point's smoothed position covariance. The live
    /// state is untouched. `None` when the smoother is off (`smoother_epochs` 0) or nothing
    /// was recorded. Allocates; meant for the end of a replay or an occasional redraw, not
    /// for every sample.
    pub fn smoothed(&self) -> Option<SmoothedPath> {
        if self.settings.smoother_epochs == 0 {
            return None;
        }
        let first = *self.trajectory.points().next()?;
        let (steps, gains) = self.history.smooth(&self.settings, &self.x, &self.p);
        let mut trajectory = Trajectory::with_capacity(self.trajectory.capacity());
        let mut covariances = Vec::with_capacity(steps.len() + 1);
        // Steps that fell out of the ring keep the path drawn for them.
        let from_s = if self.history.dropped() > 0 { self.history.first_step_s().unwrap_or(f64::INFINITY) } else { f64::NEG_INFINITY };
        let (mut x, mut y) = (first.x_m, first.y_m);
        for p in self.trajectory.points().take_while(|p| p.t_s < from_s || p.t_s == first.t_s) {
            trajectory.push(*p);
            covariances.push(self.covariance_at(p.t_s).unwrap_or_default());
            (x, y) = (p.x_m, p.y_m);
        }
        for st in steps.iter().filter(|st| st.t_s >= from_s) {
            x += st.length_m * st.heading_rad.cos();
            y += st.length_m * st.heading_rad.sin();
            trajectory.push(TrajectoryPoint { t_s: st.t_s, x_m: x, y_m: y });
            covariances.push(st.covariance);
        }
        if trajectory.dropped() > 0 {
            let mut keep = kept_by(&trajectory);
            covariances.retain(|c| keep(c.t_s));
        }
        Some(SmoothedPath { trajectory, covariances, steps: steps.len(), gains })
    }

    fn record_point(&mut self, t_s: f64) {
        let dropped = self.trajectory.dropped();
        self.trajectory.push(TrajectoryPoint { t_s, x_m: self.x[E], y_m: self.x[N] });
        if self.trajectory.dropped() != dropped {
            // The trajectory decimated its older part: keep the covariances of the points it
            // kept.
            let mut keep = kept_by(&self.trajectory);
            self.covariances.retain(|c| keep(c.0.t_s));
        }
        if self.covariances.len() >= self.capacity {
            self.covariances.pop_front();
        }
        let nan = PositionCovariance { t_s, ee_m2: f64::NAN, en_m2: f64::NAN, nn_m2: f64::NAN };
        let rel = if self.reference { PositionCovariance { t_s, ..self.relative_now() } } else { nan };
        self.covariances.push_back((PositionCovariance { t_s, ee_m2: self.p[(E, E)], en_m2: self.p[(E, N)], nn_m2: self.p[(N, N)] }, rel));
    }

    /// Propagates the heading and bias to `t_s` (`δ̇ = −b`, random walks).
    fn propagate(&mut self, t_s: f64) {
        if !self.t_prop.is_finite() {
            self.t_prop = t_s;
            return;
        }
        let dt = t_s - self.t_prop;
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        // A gap (a backgrounded tab) is not integrated across beyond a minute's worth of drift.
        let dt = dt.min(60.0);
        self.t_prop = t_s;
        self.history.record(t_s, Op::Time { dt_s: dt }, &self.x, &self.p);
        let (x, f, q) = time_model(&self.settings, &self.x, dt);
        self.x = x;
        self.p = f * self.p * f.transpose() + q;
        self.symmetrise();
    }

    fn symmetrise(&mut self) {
        self.p = (self.p + self.p.transpose()) * 0.5;
    }

    /// A scalar measurement `z = h·x + v` (innovation `y` given, angles already wrapped); gated
    /// at `gate_sigma` unless `force`. Returns whether it was applied.
    fn update_scalar(&mut self, h: &SMatrix<f64, 1, NS>, y: f64, r: f64, force: bool) -> bool {
        let s = (h * self.p * h.transpose())[(0, 0)] + r;
        if s.is_nan() || s <= 0.0 || !y.is_finite() {
            return false;
        }
        if !force && y * y > self.settings.gate_sigma.powi(2) * s {
            return false;
        }
        let k: StateVec = self.p * h.transpose() / s;
        self.x += k * y;
        self.x[D] = wrap_pi(self.x[D]);
        self.x[T] = wrap_pi(self.x[T]);
        // Joseph form: stays symmetric positive semi-definite.
        let ikh = StateMat::identity() - k * h;
        self.p = ikh * self.p * ikh.transpose() + k * k.transpose() * r;
        self.symmetrise();
        true
    }

    fn heading_update(&mut self, delta_measured: f64, sd_rad: f64, force: bool) -> bool {
        let mut h = SMatrix::<f64, 1, NS>::zeros();
        h[(0, D)] = 1.0;
        self.update_scalar(&h, wrap_pi(delta_measured - self.x[D]), sd_rad * sd_rad, force)
    }

    /// A gated update of what the whole walk's heading shares (a magnetometer block, the
    /// building's axis): once the dominant direction is a state, what it turns `θ` by is a
    /// correction of the walk so far, which turns with it (`mag_rotates_path`).
    fn shared_heading_update(&mut self, h: &SMatrix<f64, 1, NS>, y: f64, r: f64) -> bool {
        let (theta, pos) = (self.x[T], (self.x[E], self.x[N]));
        if !self.update_scalar(h, y, r, false) {
            return false;
        }
        if self.direction_known && self.settings.mag_rotates_path {
            // The whole walk, the current position included, turns with the shared heading.
            self.turn_walk(wrap_pi(self.x[T] - theta), pos);
        }
        true
    }

    /// The first absolute heading: a change of frame, not a measurement. `δ` is set and
    /// decorrelated from the rest of the state (through a Kalman update, a large first correction
    /// would also move the bias by its correlation with the heading); the position, the
    /// trajectory so far and what drift elimination learnt turn with the frame (once per session).
    fn reset_heading(&mut self, delta: f64, sd_rad: f64) {
        let shift = wrap_pi(delta - self.x[MU] - self.x[D]);
        // The dominant direction turns with the frame and keeps its uncertainty relative to
        // the heading (what the straight stretches measured), on top of the new heading's.
        let rel_var = self.p[(T, T)] + self.p[(D, D)] - 2.0 * self.p[(T, D)];
        // The blocks measured `δ + μ`: `δ` is the mean less the field's error there, whose
        // uncertainty it inherits (and its correlation with `μ`); `μ` keeps its prior.
        let mu_var = self.p[(MU, MU)];
        let d_var = sd_rad * sd_rad + mu_var;
        self.x[D] = wrap_pi(delta - self.x[MU]);
        for i in 0..NS {
            self.p[(D, i)] = 0.0;
            self.p[(i, D)] = 0.0;
        }
        self.p[(D, D)] = d_var;
        self.p[(D, MU)] = -mu_var;
        self.p[(MU, D)] = -mu_var;
        if self.direction_known {
            self.x[T] = wrap_pi(self.x[T] + shift);
            for i in 0..NS {
                self.p[(T, i)] = 0.0;
                self.p[(i, T)] = 0.0;
            }
            self.p[(T, T)] = rel_var.max(0.0) + d_var;
            self.p[(T, D)] = d_var;
            self.p[(D, T)] = d_var;
            self.p[(T, MU)] = -mu_var;
            self.p[(MU, T)] = -mu_var;
        }
        // The walk so far was dead-reckoned in the old frame: it turns with it, and so does the
        // position's covariance.
        let t = frame_turn(shift);
        self.p = t * self.p * t.transpose();
        self.turn_walk(shift, (self.x[E], self.x[N]));
        self.history.turn(shift);
        for h in &mut self.recent {
            *h = wrap_pi(*h + shift);
        }
    }

    /// Turns the walk by `angle` about its anchor: the position becomes `from` turned, and what
    /// was recorded in the navigation frame (the trajectory and its covariances, the straight
    /// headings' 4θ sums) turns with it: a change of frame for the walk so far. The anchor is the
    /// reference point once one is marked ([`Self::mark_reference`]: where the walk was put on
    /// the world, e.g. a known start), else the origin: the point that a page pinned stays
    /// pinned, and the position shown jumps only by what the turn says of the walk since it.
    fn turn_walk(&mut self, angle: f64, from: (f64, f64)) {
        if angle == 0.0 || !angle.is_finite() {
            return;
        }
        let r = rotation(angle);
        let c = if self.reference { (self.x[CE], self.x[CN]) } else { (0.0, 0.0) };
        let pivot = |p: (f64, f64)| {
            let v = r * nalgebra::Vector2::new(p.0 - c.0, p.1 - c.1);
            (c.0 + v.x, c.1 + v.y)
        };
        (self.x[E], self.x[N]) = pivot(from);
        self.start_m = pivot(self.start_m);
        (self.x[CE], self.x[CN]) = pivot((self.x[CE], self.x[CN]));
        self.trajectory.rotate_about(angle, c);
        for cov in self.covariances.iter_mut().flat_map(|c| [&mut c.0, &mut c.1]) {
            let m = r * SMatrix::<f64, 2, 2>::new(cov.ee_m2, cov.en_m2, cov.en_m2, cov.nn_m2) * r.transpose();
            (cov.ee_m2, cov.en_m2, cov.nn_m2) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        }
        let (c, s) = ((4.0 * angle).cos(), (4.0 * angle).sin());
        (self.c4, self.s4) = (c * self.c4 - s * self.s4, s * self.c4 + c * self.s4);
        if !self.direction_known {
            // Read only to learn the direction: once it is a state they are left as they are.
            for h in self.straight_ring[..self.straight_ring_n].iter_mut() {
                *h = wrap_pi(*h + angle);
            }
        }
    }

    fn on_gyro(&mut self, t_s: f64, gyro_rps: &Vector3<f64>) {
        if !self.settings.zaru || !self.pdr.attitude().is_initialised() {
            return;
        }
        let up = (self.pdr.attitude().device_to_enu() * gyro_rps).z;
        let b = &mut self.still;
        if !b.t0.is_finite() {
            *b = StillBlock { t0: t_s, ..Default::default() };
        }
        b.n_gyro += 1;
        b.gyro2 += gyro_rps.norm_squared();
        b.sum_up += up;
        if t_s - b.t0 >= self.settings.still_block_s {
            let blk = *b;
            *b = StillBlock { t0: t_s, ..Default::default() };
            let acc_sd = if blk.n_acc > 1 {
                let m = blk.acc / blk.n_acc as f64;
                (blk.acc2 / blk.n_acc as f64 - m * m).max(0.0).sqrt()
            } else {
                f64::INFINITY
            };
            let still = !blk.stepped
                && blk.n_gyro >= 5
                && (blk.gyro2 / blk.n_gyro as f64).sqrt() < self.settings.still_gyro_dps.to_radians()
                && acc_sd < self.settings.still_accel_sd_mps2;
            if still {
                self.propagate(t_s);
                let mut h = SMatrix::<f64, 1, NS>::zeros();
                h[(0, B)] = 1.0;
                let z = blk.sum_up / blk.n_gyro as f64;
                if self.update_scalar(&h, z - self.x[B], self.settings.zaru_noise_dps.to_radians().powi(2), false) {
                    self.diag.zaru_updates += 1;
                }
            }
        }
    }

    /// Feeds the model; for every window ready, the model's speed against the distance the
    /// (unscaled) steps covered in the same window: `speed·T = k·Σ L`.
    fn on_speed_sample(&mut self, sample: &Sample) {
        if !self.speed.as_mut().is_some_and(|m| m.push(sample)) {
            return;
        }
        while let Some((w, rate_hz, semantics)) =
            self.speed.as_mut().and_then(|m| Some((m.next_window(f64::NAN)?, m.model().metadata().rate_hz, m.model().semantics())))
        {
            let Ok((span, out)) = w else {
                self.diag.speed_skipped += 1;
                continue;
            };
            let (vf, vl) = super::learned::with_speed(semantics, f64::from(out[0]), f64::from(out[1]), f64::from(out[2]));
            let speed = vf.hypot(vl);
            let window_s = span.end_s - span.start_s + 1.0 / rate_hz;
            let steps_m: f64 = self.step_ring.iter().filter(|(t, _)| *t > span.start_s && *t <= span.end_s).map(|(_, l)| l).sum();
            if steps_m < self.settings.speed_min_distance_m.max(1e-3) || !speed.is_finite() {
                self.diag.speed_skipped += 1;
                continue;
            }
            let z = speed * window_s;
            let predicted_var = (semantics == OutputSemantics::VelocitySpeedVarYawFrame && self.settings.speed_model_variance)
                .then(|| f64::from(out[3]).clamp(-12.0, 4.0).exp() * window_s * window_s);
            // Without a variance head the noise must not depend on `z` or `k` (weights that grow
            // as the speed falls bias the scale low), and its variance grows with the steps'
            // distance, not its square: the estimate is then Σz / ΣL, the distance the model
            // walked over the distance the steps walked. With a variance in L², every window
            // weighs the same and the scale is the mean of the windows' ratios z/L, which short
            // windows pull high (measured on IPIN, docs/fused.md). With one, the model says
            // which of its windows to trust (a turn, a stumble).
            let r = predicted_var.unwrap_or(self.settings.speed_noise.powi(2) * steps_m * SPEED_NOISE_REFERENCE_M);
            self.propagate(span.end_s.max(self.t_prop));
            if self.speed_measurement(z, steps_m, r) {
                self.diag.speed_updates += 1;
            } else {
                self.diag.speed_skipped += 1;
            }
        }
    }

    /// One window's distance `z` (the model's speed × the window) against the unscaled steps'
    /// `steps_m`, variance `r` (m²): `z = k·(1+β)·ΣL`, with `β` the model's bias on this walk,
    /// shared by its windows (linearised about the current `k`, `β`). Gated.
    fn speed_measurement(&mut self, z: f64, steps_m: f64, r: f64) -> bool {
        let (k, beta) = (self.x[K], self.x[M]);
        let mut h = SMatrix::<f64, 1, NS>::zeros();
        h[(0, K)] = steps_m * (1.0 + beta);
        h[(0, M)] = k * steps_m;
        if !self.update_scalar(&h, z - steps_m * k * (1.0 + beta), r, false) {
            return false;
        }
        if self.settings.speed_rescales_path && k > 0.0 {
            // Every point so far is a sum of steps from the start at (about) the scale `k`.
            let factor = self.x[K] / k;
            if factor.is_finite() && factor > 0.0 {
                self.trajectory.scale_about(factor, self.start_m);
                self.distance_m *= factor;
            }
        }
        true
    }

    fn on_accel(&mut self, accel_mps2: &Vector3<f64>) {
        let b = &mut self.still;
        if b.t0.is_finite() {
            let a = accel_mps2.norm();
            b.n_acc += 1;
            b.acc += a;
            b.acc2 += a * a;
        }
    }

    fn on_mag(&mut self, t_s: f64, mag_ut: &Vector3<f64>) {
        if !self.settings.magnetometer || !self.pdr.attitude().is_initialised() {
            return;
        }
        let w = self.pdr.attitude().device_to_enu() * mag_ut;
        let horiz = w.x.hypot(w.y);
        let norm = w.norm();
        if horiz.is_nan() || horiz <= 1e-6 || !norm.is_finite() {
            return;
        }
        // Magnetic north lies along +y of ENU: the attitude frame is off by π/2 − (field azimuth).
        let offset = std::f64::consts::FRAC_PI_2 - w.y.atan2(w.x) + self.pdr.settings().heading.offset_rad;
        let dip = (-w.z).atan2(horiz);
        let m = &mut self.mag;
        if !m.t0.is_finite() {
            *m = MagBlock { t0: t_s, ..Default::default() };
        }
        m.n += 1;
        m.sc += offset.cos();
        m.ss += offset.sin();
        m.norm += norm;
        m.norm2 += norm * norm;
        m.dip += dip;
        m.dip2 += dip * dip;
        if t_s - m.t0 >= self.settings.mag_block_s {
            let blk = *m;
            *m = MagBlock { t0: t_s, ..Default::default() };
            if blk.n < 5 {
                return;
            }
            let n = blk.n as f64;
            let sd = |s: f64, s2: f64| (s2 / n - (s / n).powi(2)).max(0.0).sqrt();
            let norm_rel = sd(blk.norm, blk.norm2) / (blk.norm / n);
            let dip_sd = sd(blk.dip, blk.dip2);
            let r = (blk.sc.hypot(blk.ss) / n).min(1.0);
            // Circular standard deviation √(−2 ln R).
            let heading_sd = (-2.0 * r.max(1e-12).ln()).sqrt();
            // Steady while walking through it: a field that stays put over metres is the
            // earth's; one that is steady while standing may be a steady distortion.
            let quasi_static = blk.steps >= self.settings.mag_min_steps
                && norm_rel < self.settings.mag_norm_sd
                && dip_sd < self.settings.mag_dip_sd_deg.to_radians()
                && heading_sd < self.settings.mag_heading_sd_deg.to_radians();
            if !quasi_static {
                self.diag.mag_disturbed_blocks += 1;
                return;
            }
            self.propagate(t_s);
            let z = blk.ss.atan2(blk.sc);
            self.mag_measurement(z, self.settings.mag_noise_deg.to_radians());
        }
    }

    /// One quasi-static block's heading offset `z`. The heading is first set by
    /// `mag_agree_blocks` blocks that agree (one block in a steady but bent field must not set
    /// it); afterwards each block is gated.
    fn mag_measurement(&mut self, z: f64, sd_rad: f64) {
        let t = self.t_prop;
        if self.heading_known && t - self.last_mag_s < self.settings.mag_min_interval_s {
            return;
        }
        self.last_mag_s = t;
        // A quasi-static block measures `z = δ + μ + v` (`v` of `sd_rad`).
        let mut h = SMatrix::<f64, 1, NS>::zeros();
        h[(0, D)] = 1.0;
        h[(0, MU)] = 1.0;
        if self.heading_known && self.shared_heading_update(&h, wrap_pi(z - self.x[D] - self.x[MU]), sd_rad * sd_rad) {
            self.diag.mag_updates += 1;
            self.candidates_n = 0;
            return;
        }
        if self.heading_known {
            // Gated. Re-acquiring the heading from gated blocks that agree with each other was
            // tried and was worse on the tuning routes under both protocols (docs/fused.md).
            self.diag.mag_gated += 1;
            return;
        }
        let n = self.settings.mag_agree_blocks;
        self.candidates.copy_within(1..MAX_AGREE_BLOCKS, 0);
        self.candidates[MAX_AGREE_BLOCKS - 1] = z;
        self.candidates_n = (self.candidates_n + 1).min(MAX_AGREE_BLOCKS);
        if self.candidates_n < n {
            return;
        }
        let last = &self.candidates[MAX_AGREE_BLOCKS - n..];
        let (sc, ss) = last.iter().fold((0.0, 0.0), |(c, s), v| (c + v.cos(), s + v.sin()));
        let mean = ss.atan2(sc);
        if last.iter().all(|v| wrap_pi(v - mean).abs() < self.settings.mag_agree_deg.to_radians()) {
            self.reset_heading(mean, sd_rad / (n as f64).sqrt());
            self.heading_known = true;
            self.diag.mag_updates += 1;
            self.candidates_n = 0;
        }
    }

    fn on_step(&mut self, ev: StepEvent) -> StepEvent {
        self.still.stepped = true;
        self.mag.steps += 1;
        self.step_ring[self.step_ring_i] = (ev.t_s, ev.length_m);
        self.step_ring_i = (self.step_ring_i + 1) % STEP_RING;
        self.propagate(ev.t_s);
        let (l, psi_att) = (ev.length_m, ev.heading_rad);
        self.history.record(ev.t_s, Op::Step { length_m: l, heading_att_rad: psi_att }, &self.x, &self.p);
        let k = self.x[K];
        let (x, f, q, psi) = step_model(&self.settings, &self.x, l, psi_att);
        self.x = x;
        self.p = f * self.p * f.transpose() + q;
        self.symmetrise();
        self.distance_m += k * l;
        self.hde(psi);
        self.steps += 1;
        let out = StepEvent { t_s: ev.t_s, index: self.steps, length_m: k * l, heading_rad: psi, x_m: self.x[E], y_m: self.x[N] };
        self.record_point(ev.t_s);
        self.last_step = Some(out);
        out
    }

    fn dominant_rad(&self) -> Option<f64> {
        let s = &self.settings;
        if self.n4 < s.hde_min_steps as u64 || self.n4 == 0 {
            return None;
        }
        let r = self.c4.hypot(self.s4) / self.n4 as f64;
        (r >= s.hde_min_concentration).then(|| self.s4.atan2(self.c4) / 4.0)
    }

    /// The building's axis `az_deg` (an azimuth, clockwise from north) measures `θ` modulo 90°.
    /// `θ` was just learnt with the walk's absolute heading in it, so the correction is one the
    /// whole walk shares: the walk so far turns with it, as for a magnetometer update.
    fn building_axis_update(&mut self, az_deg: f64) {
        let q = std::f64::consts::FRAC_PI_2;
        // θ is counter-clockwise from east: an azimuth `az` is the direction 90° − az.
        let target = q - az_deg.to_radians();
        let y = wrap_pi(target - self.x[T]);
        let y = y - (y / q).round() * q;
        let mut h = SMatrix::<f64, 1, NS>::zeros();
        h[(0, T)] = 1.0;
        self.diag.building_axis_fused = self.shared_heading_update(&h, y, self.settings.building_axis_sd_deg.to_radians().powi(2));
    }

    /// The dominant direction's mode: from `start`, the 4θ mean of the kept straight steps
    /// within the capture angle of it, three times (a mean shift), so that diagonals and bends
    /// do not pull the direction the corridors give.
    fn dominant_mode(&self, start: f64) -> f64 {
        let q = std::f64::consts::FRAC_PI_2;
        let cap = self.settings.hde_capture_deg.to_radians();
        let mut d = start;
        for _ in 0..3 {
            let (mut c, mut s, mut n) = (0.0, 0.0, 0);
            for &h in &self.straight_ring[..self.straight_ring_n] {
                let off = wrap_pi(h - d);
                if (off - (off / q).round() * q).abs() <= cap {
                    c += (4.0 * h).cos();
                    s += (4.0 * h).sin();
                    n += 1;
                }
            }
            if n == 0 {
                break;
            }
            d = s.atan2(c) / 4.0;
        }
        d
    }

    /// Heuristic drift elimination on the step just taken (heading `psi`).
    fn hde(&mut self, psi: f64) {
        let s = self.settings;
        self.recent[self.recent_i] = psi;
        self.recent_i = (self.recent_i + 1) % s.straight_steps;
        self.recent_n = (self.recent_n + 1).min(s.straight_steps);
        if !s.hde || self.recent_n < s.straight_steps {
            return;
        }
        let (sc, ss) = self.recent[..s.straight_steps].iter().fold((0.0, 0.0), |(c, si), h| (c + h.cos(), si + h.sin()));
        let mean = ss.atan2(sc);
        let max_dev = self.recent[..s.straight_steps].iter().map(|h| wrap_pi(h - mean).abs()).fold(0.0, f64::max);
        if max_dev > s.straight_sd_deg.to_radians() {
            return;
        }
        self.diag.straight_steps += 1;
        self.c4 += (4.0 * mean).cos();
        self.s4 += (4.0 * mean).sin();
        self.n4 += 1;
        if !self.direction_known {
            self.straight_ring[self.straight_ring_i] = mean;
            self.straight_ring_i = (self.straight_ring_i + 1) % STRAIGHT_RING;
            self.straight_ring_n = (self.straight_ring_n + 1).min(STRAIGHT_RING);
        }
        let Some(learnt) = self.dominant_rad() else { return };
        if s.hde_direction_state && !self.direction_known {
            // θ = the straight headings' mean = (attitude heading + δ): correlated with
            // everything δ is, plus the spread of that mean.
            self.direction_known = true;
            // The mode, not the mean, of the straight headings: diagonals and bends would pull
            // the mean off the corridors (better on every tuning figure, docs/fused.md).
            self.x[T] = self.dominant_mode(learnt);
            for i in 0..NS {
                self.p[(T, i)] = self.p[(D, i)];
                self.p[(i, T)] = self.p[(i, D)];
            }
            self.p[(T, T)] = self.p[(D, D)] + s.hde_direction_sd_deg.to_radians().powi(2);
            if let Some(az) = s.building_axis_deg {
                self.building_axis_update(az);
            }
        }
        let dominant = if self.direction_known { self.x[T] } else { learnt };
        let q = std::f64::consts::FRAC_PI_2;
        let nearest = dominant + (wrap_pi(mean - dominant) / q).round() * q;
        let off = wrap_pi(mean - nearest);
        if off.abs() > s.hde_capture_deg.to_radians() {
            return; // a diagonal: stand back
        }
        let applied = if self.direction_known {
            // The stretch's heading (attitude + δ) minus θ should be a multiple of 90°: a
            // measurement of δ − θ, i.e. of the drift, not of the absolute heading.
            let mut h = SMatrix::<f64, 1, NS>::zeros();
            h[(0, D)] = 1.0;
            h[(0, T)] = -1.0;
            self.update_scalar(&h, -off, s.hde_noise_deg.to_radians().powi(2), false)
        } else {
            // The stretch's mean heading should be `nearest`: a measurement of δ.
            self.heading_update(self.x[D] - off, s.hde_noise_deg.to_radians(), false)
        };
        if applied {
            self.diag.hde_updates += 1;
        }
    }
}

impl Navigate for FusedNav {
    fn push(&mut self, sample: &Sample) -> Result<Option<NavEvent>, Rejection> {
        let ev = self.pdr.push(sample)?;
        let t = sample.t_s();

        if self.trajectory.is_empty() && !self.pdr.trajectory().is_empty() {
            self.propagate(t);
            self.record_point(t);
        }
        self.on_speed_sample(sample);
        match sample {
            Sample::Gyro(g) => self.on_gyro(t, &g.gyro_rps),
            Sample::Accel(a) => self.on_accel(&a.accel_mps2),
            Sample::Mag(m) => self.on_mag(t, &m.mag_ut),
            // No magnetometer in the stream (a browser): the device's absolute orientation is the
            // field's stand-in, through the same quasi-static checks.
            Sample::Orientation(o) if self.pdr.attitude_stepper().orientation_is_reference() => {
                self.on_mag(t, &crate::attitude::replay::north_reference_ut(&o.device_to_enu));
            }
            _ => {}
        }
        Ok(match ev {
            Some(NavEvent::Step(step)) => Some(NavEvent::Step(self.on_step(step))),
            other => other,
        })
    }

    fn state(&self) -> NavState {
        let pdr = self.pdr.state();
        let att = self.pdr.attitude();
        let heading = if att.is_initialised() { wrap_pi(att.heading_rad() + self.x[D]).to_degrees() } else { f64::NAN };
        NavState {
            t_s: pdr.t_s,
            steps: self.steps,
            distance_m: self.distance_m,
            x_m: self.x[E],
            y_m: self.x[N],
            heading_deg: heading,
            rejected: pdr.rejected,
            last_step_length_m: self.last_step.map_or(0.0, |s| s.length_m),
            motion_mode: MotionMode::Handheld,
            carry_position: pdr.carry_position,
        }
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    fn diagnostics(&self) -> NavDiagnostics {
        NavDiagnostics { method: "fused", ..self.pdr.diagnostics() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::{NavSettings, Navigator, Replay};

    #[test]
    fn defaults_are_valid_and_bad_settings_are_refused() {
        assert!(FusedSettings::default().validate().is_ok());
        let s = FusedSettings { straight_steps: 1, ..Default::default() };
        assert_eq!(s.validate().unwrap_err().name, "straight_steps");
        let s = FusedSettings { mag_noise_deg: f64::NAN, ..Default::default() };
        assert!(FusedNav::new(s).is_err());
    }

    #[test]
    fn walks_the_synthetic_walk_like_pdr_with_a_covariance_that_grows() {
        let walk = crate::synthetic::default_walk();
        let fused = Replay::run(&walk.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let pdr = Replay::run(&walk.recording, &NavSettings::default()).unwrap();
        let (f, p) = (fused.summary(), pdr.summary());
        assert_eq!(f.steps, p.steps);
        // Same steps, same lengths (scale 1 until something measures it).
        assert!((f.distance_m - p.distance_m).abs() < 1e-6 * p.distance_m.max(1.0));
        let nav = fused.navigator.fused().unwrap();
        let covs: Vec<_> = nav.covariances().copied().collect();
        assert_eq!(covs.len(), nav.trajectory().len());
        let tr = |c: &PositionCovariance| c.ee_m2 + c.nn_m2;
        assert_eq!(tr(&covs[0]), 0.0);
        assert!(tr(covs.last().unwrap()) > tr(&covs[covs.len() / 2]));
    }

    /// Windows of a walker whose model reads 10 % short on every window: with the bias state
    /// the scale moves toward 0.9 only as far as the priors split the shared error (k's 0.1
    /// against β's 0.05: 80 % of the way) and keeps an uncertainty the windows cannot remove;
    /// fused as independent (β's σ 0), 200 windows collapse the scale's σ to under 1 %,
    /// a confidence the walker's bias does not allow.
    #[test]
    fn the_models_shared_bias_keeps_the_scale_uncertain() {
        let run = |bias_sd: f64| {
            let mut nav = FusedNav::new(FusedSettings { speed_bias_sd: bias_sd, ..Default::default() }).unwrap();
            nav.p[(M, M)] = bias_sd * bias_sd;
            for _ in 0..200 {
                // 2.5 m of steps, the model 2.25 m, its noise 10 % per window.
                assert!(nav.speed_measurement(2.25, 2.5, 0.25f64.powi(2)));
            }
            let d = nav.fused_diagnostics();
            (d.scale, nav.p[(K, K)].sqrt(), d.speed_bias, d.speed_bias_sd)
        };
        let (k0, sd0, b0, _) = run(0.0);
        assert!((k0 - 0.9).abs() < 0.005 && sd0 < 0.01 && b0 == 0.0, "{k0} ± {sd0}, β {b0}");
        let (k, sd, b, sd_b) = run(0.05);
        // Shrinkage: the product k·(1+β) is measured at 0.9; k takes 0.1²/(0.1²+0.05²) of it.
        let shrink = 0.01 / (0.01 + 0.0025);
        assert!((k - (1.0 - 0.1 * shrink)).abs() < 0.01, "scale {k}");
        assert!((k * (1.0 + b) - 0.9).abs() < 0.005, "k·(1+β) = {}", k * (1.0 + b));
        // σ_k → √(σk²σβ²/(σk²+σβ²)) ≈ 0.045 however many windows.
        assert!((sd - 0.0447).abs() < 0.004 && sd_b > 0.03, "scale σ {sd}, β σ {sd_b}");
    }

    /// A scale correction redraws the walk so far: every point scaled about the start by the
    /// new scale over the old (the product of the factors: the final scale, from 1); without
    /// `speed_rescales_path` the points already drawn stay where they were.
    #[test]
    fn a_scale_correction_redraws_the_walk_so_far() {
        let walk = crate::synthetic::default_walk();
        let run = |rescale: bool| {
            let mut nav = FusedNav::new(FusedSettings { speed_rescales_path: rescale, ..Default::default() }).unwrap();
            for s in &walk.recording.samples {
                let _ = nav.push(s);
            }
            let before: Vec<(f64, f64)> = nav.trajectory().points().map(|p| (p.x_m, p.y_m)).collect();
            for _ in 0..50 {
                assert!(nav.speed_measurement(2.0, 2.5, 0.2f64.powi(2)));
            }
            let after: Vec<(f64, f64)> = nav.trajectory().points().map(|p| (p.x_m, p.y_m)).collect();
            (before, after, nav.fused_diagnostics().scale)
        };
        let (before, after, k) = run(true);
        assert!(k < 0.95, "the scale moved toward 0.8: {k}");
        assert_eq!(before.len(), after.len());
        let far = before.iter().zip(&after).max_by(|a, b| a.0 .0.hypot(a.0 .1).total_cmp(&b.0 .0.hypot(b.0 .1))).unwrap();
        assert!(far.0 .0.hypot(far.0 .1) > 10.0);
        for ((x0, y0), (x1, y1)) in before.iter().zip(&after) {
            assert!((x1 - k * x0).abs() < 1e-9 * (1.0 + x0.abs()) && (y1 - k * y0).abs() < 1e-9 * (1.0 + y0.abs()), "{x0},{y0} -> {x1},{y1} at {k}");
        }
        let (before, after, _) = run(false);
        assert_eq!(before, after);
    }

    #[test]
    fn rejected_samples_leave_the_state_unchanged() {
        let walk = crate::synthetic::default_walk();
        let mut nav = Navigator::new(&NavSettings::Fused(FusedSettings::default())).unwrap();
        for s in walk.recording.samples.iter().take(3000) {
            let _ = nav.push(s);
        }
        let before = (nav.state(), nav.fused().unwrap().fused_diagnostics(), nav.fused().unwrap().position_covariance());
        let bad = Sample::Gyro(crate::sample::GyroSample { t_s: f64::NAN, gyro_rps: Vector3::new(0.0, 0.0, 0.0) });
        assert!(nav.push(&bad).is_err());
        let after = (nav.state(), nav.fused().unwrap().fused_diagnostics(), nav.fused().unwrap().position_covariance());
        assert_eq!(before.0.x_m, after.0.x_m);
        assert_eq!(before.0.rejected + 1, after.0.rejected);
        assert_eq!(before.1, after.1);
        assert_eq!(before.2, after.2);
    }
}

#[cfg(test)]
mod synthetic_tests {
    use super::*;
    use crate::nav::{NavSettings, Navigator, Replay};
    use crate::sample::Recording;
    use crate::synthetic::{generate, Leg, SyntheticSettings};
    use nalgebra::{Rotation3, Vector3};

    /// A walk with long straight legs, a stop to stand still in, and a gyroscope bias about the
    /// device's z axis only (its vertical part: bias · cos(pitch)).
    fn walk() -> (SyntheticSettings, crate::synthetic::SyntheticWalk) {
        let s = SyntheticSettings {
            still_before_s: 20.0,
            route: vec![
                Leg { length_m: 30.0, turn_deg: -90.0 },
                Leg { length_m: 20.0, turn_deg: -90.0 },
                Leg { length_m: 30.0, turn_deg: -90.0 },
                Leg { length_m: 20.0, turn_deg: 0.0 },
            ],
            gyro_bias_rps: [0.0, 0.0, 0.5f64.to_radians()],
            ..SyntheticSettings::default()
        };
        let w = generate(&s);
        (s, w)
    }

    /// The magnetometer rotated about the device's z axis by up to 40°, varying every second,
    /// between `t0_s` and `t1_s`: what walking past steel does to the field's direction.
    fn disturbed(rec: &Recording, t0_s: f64, t1_s: f64) -> Recording {
        let mut out = rec.clone();
        for s in out.samples.iter_mut() {
            if let Sample::Mag(m) = s {
                if m.t_s >= t0_s && m.t_s <= t1_s {
                    let a = 40f64.to_radians() * (std::f64::consts::TAU * m.t_s / 2.0).sin();
                    m.mag_ut = Rotation3::from_axis_angle(&Vector3::z_axis(), a) * m.mag_ut;
                }
            }
        }
        out
    }

    #[test]
    fn recovers_the_gyro_bias_and_ignores_a_disturbed_stretch() {
        let (s, w) = walk();
        let fused = NavSettings::Fused(FusedSettings::default());
        let clean = Replay::run(&w.recording, &fused).unwrap();
        let f = clean.navigator.fused().unwrap();
        let d = f.fused_diagnostics();
        let true_bias_dps = 0.5 * s.pitch_deg.to_radians().cos();
        let sd_b = f.p[(B, B)].sqrt().to_degrees();
        // The filter's own uncertainty is small, and the truth lies within 3σ of the estimate:
        // the bias is observable from the 20 s stand-still (zero-rate updates) and from the
        // magnetometer's heading against the integrated gyroscope.
        assert!(d.zaru_updates >= 10, "{d:?}");
        assert!(sd_b < 0.1, "bias σ {sd_b}°/s");
        assert!((d.bias_dps - true_bias_dps).abs() < 3.0 * sd_b, "bias {:.3} vs {true_bias_dps:.3} ± {sd_b:.3}°/s", d.bias_dps);

        // Disturb the field for 20 s of walking (the first leg's second half and the turn).
        let t_walk = s.still_before_s;
        let dist = disturbed(&w.recording, t_walk + 12.0, t_walk + 32.0);
        let run = Replay::run(&dist, &fused).unwrap();
        let g = run.navigator.fused().unwrap().fused_diagnostics();
        // At least half of the 20 disturbed 1 s blocks are refused (measured: 12 more than the
        // clean walk's 5, the turns and the start); those that pass, pass as consistent.
        assert!(g.mag_disturbed_blocks >= d.mag_disturbed_blocks + 10, "{g:?} vs {d:?}");
        let (x0, y0) = (clean.summary().final_x_m, clean.summary().final_y_m);
        let (x1, y1) = (run.summary().final_x_m, run.summary().final_y_m);
        let fused_shift = (x1 - x0).hypot(y1 - y0);
        // The MARG attitude of `pdr` follows the disturbed field: the disturbance is real.
        let pdr = NavSettings::default();
        let (p0, p1) = (Replay::run(&w.recording, &pdr).unwrap().summary(), Replay::run(&dist, &pdr).unwrap().summary());
        let pdr_shift = (p1.final_x_m - p0.final_x_m).hypot(p1.final_y_m - p0.final_y_m);
        println!("fused shift {fused_shift:.3} m, pdr shift {pdr_shift:.3} m, bias {:.3} vs {true_bias_dps:.3} ± {sd_b:.3}, blocks {} vs {}", d.bias_dps, g.mag_disturbed_blocks, d.mag_disturbed_blocks);
        // Measured: fused 0.04 m (0.001 m before the magnetometer's noise went from 6 to 20°),
        // pdr 1.9 m.
        assert!(fused_shift < 0.5, "fused moved by {fused_shift:.2} m (pdr by {pdr_shift:.2} m)");
        assert!(pdr_shift > 4.0 * fused_shift.max(0.1), "pdr moved by {pdr_shift:.2} m, fused by {fused_shift:.2} m");
        // And the walk is right: within 3 % of the distance of the true end.
        let (tx, ty) = w.final_position_m();
        let err = (x1 - tx).hypot(y1 - ty);
        assert!(err < 0.03 * w.true_distance_m, "end error {err:.2} m over {:.0} m", w.true_distance_m);
        let _ = Navigator::new(&fused).unwrap();
    }

    /// The smoother hands each correction of the heading back to the steps before it. On a walk
    /// whose bias (1°/s) is learnt only while walking (no stand-still at the start, the field
    /// disturbed over the first leg), the filter's path keeps the early legs at the heading it
    /// had then; the smoothed walk is closer to the truth (RMS over the points, measured 0.35
    /// against 0.43 m; a backward pass that does nothing gives the path's, one with a sign
    /// error far more), its covariance relative to the first step covers it, and the live state
    /// and drawn path are untouched. A ring too small for the walk keeps the drawn path before it; no ring, no
    /// smoothed walk.
    #[test]
    fn the_smoothed_walk_is_closer_to_the_truth() {
        let s = SyntheticSettings { still_before_s: 2.0, gyro_bias_rps: [0.0, 0.0, 1.0f64.to_radians()], ..walk().0 };
        let mut w = generate(&s);
        // The field is disturbed over the first leg: the heading and the bias are learnt later.
        w.recording = disturbed(&w.recording, 0.0, 30.0);
        let rms = |t: &Trajectory| {
            let e: Vec<f64> = t
                .points()
                .map(|p| {
                    let i = w.truth.partition_point(|q| q.t_s < p.t_s).min(w.truth.len() - 1);
                    (p.x_m - w.truth[i].x_m).hypot(p.y_m - w.truth[i].y_m)
                })
                .collect();
            (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
        };
        let r = Replay::run(&w.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let f = r.navigator.fused().unwrap();
        let before = (f.state(), f.trajectory().points().copied().collect::<Vec<_>>());
        let sm = f.smoothed().unwrap();
        assert_eq!((f.state(), f.trajectory().points().copied().collect::<Vec<_>>()), before);
        assert_eq!(sm.trajectory.len(), f.trajectory().len());
        assert_eq!(sm.covariances.len(), sm.trajectory.len());
        let (a, b) = (rms(f.trajectory()), rms(&sm.trajectory));
        println!("RMS to the truth: path {a:.2} m, smoothed {b:.2} m");
        assert!(b < 0.9 * a, "smoothed {b:.2} against the path's {a:.2} m");
        // The smoothed covariance is no larger than the filter's at the end of the walk.
        let (pc, sc) = (f.position_covariance(), *sm.covariances.last().unwrap());
        assert!(sc.ee_m2 + sc.nn_m2 <= (pc.ee_m2 + pc.nn_m2) * (1.0 + 1e-6), "{sc:?} vs {pc:?}");

        // The covariance relative to the first step's position.
        let t0 = sm.trajectory.points().nth(1).unwrap().t_s;
        let nees: Vec<f64> = sm
            .trajectory
            .points()
            .skip(2)
            .filter_map(|p| {
                let c = sm.relative_covariance(t0, p.t_s)?;
                let i = w.truth.partition_point(|q| q.t_s < p.t_s).min(w.truth.len() - 1);
                let j = w.truth.partition_point(|q| q.t_s < t0).min(w.truth.len() - 1);
                let p0 = sm.trajectory.points().nth(1).unwrap();
                let (dx, dy) = ((p.x_m - p0.x_m) - (w.truth[i].x_m - w.truth[j].x_m), (p.y_m - p0.y_m) - (w.truth[i].y_m - w.truth[j].y_m));
                let m = nalgebra::Matrix2::new(c.ee_m2, c.en_m2, c.en_m2, c.nn_m2).try_inverse()?;
                Some((nalgebra::Vector2::new(dx, dy).transpose() * m * nalgebra::Vector2::new(dx, dy))[(0, 0)])
            })
            .collect();
        let mean = nees.iter().sum::<f64>() / nees.len() as f64;
        println!("relative NEES: {} points, mean {mean:.2}, max {:.2}", nees.len(), nees.iter().cloned().fold(0.0, f64::max));
        // Every point after the first step has one; the synthetic steps are exact where the
        // filter allows 8 % and 4° per step, so the walk is well inside it (measured mean 0.05,
        // max 0.61; a cross-covariance with the wrong sign or gain gives NEES in the hundreds).
        assert!(nees.len() + 3 >= sm.trajectory.len() && mean < 1.0 && mean > 0.0, "{} points, mean {mean}", nees.len());
        let small = FusedSettings { smoother_epochs: 40, ..FusedSettings::default() };
        let r = Replay::run(&w.recording, &NavSettings::Fused(small)).unwrap();
        let f = r.navigator.fused().unwrap();
        let sm = f.smoothed().unwrap();
        assert!(sm.steps < f.steps as usize);
        let kept = f.trajectory().points().count() - sm.steps;
        assert!(f.trajectory().points().take(kept).eq(sm.trajectory.points().take(kept)));
        assert!(sm.trajectory.points().all(|p| p.x_m.is_finite() && p.y_m.is_finite()));

        let off = FusedSettings { smoother_epochs: 0, ..FusedSettings::default() };
        let r = Replay::run(&w.recording, &NavSettings::Fused(off)).unwrap();
        assert!(r.navigator.fused().unwrap().smoothed().is_none());
        assert!(FusedSettings { smoother_epochs: MAX_SMOOTHER_EPOCHS + 1, ..FusedSettings::default() }.validate().is_err());
    }

    /// The field's error as a state decorrelating over 3 m of walking (10°, with 5° blocks, one
    /// per second; not the default, whose error is constant over the walk): a
    /// minute of quasi-static blocks while standing at one spot
    /// share that spot's field, so they leave the heading about as uncertain as one block there
    /// (at least the field error's σ, 10°; measured 10.1°), where blocks fused as independent
    /// (`mag_error_sd_deg` 0, the same 5° noise) claim a heading known to a degree or two
    /// (measured 1.6°). Walking then decorrelates the field: at the end of the walk the heading
    /// σ is a few degrees (measured 2.8°, 138 blocks fused).
    #[test]
    fn blocks_at_one_spot_count_as_one() {
        let s = SyntheticSettings { still_before_s: 60.0, ..walk().0 };
        let w = generate(&s);
        let run = |sd: f64| {
            let fs = FusedSettings { mag_error_sd_deg: sd, mag_error_length_m: 3.0, mag_noise_deg: 5.0, mag_min_interval_s: 1.0, ..FusedSettings::default() };
            let mut nav = FusedNav::new(fs).unwrap();
            let mut at_spot = f64::NAN;
            for smp in &w.recording.samples {
                if smp.t_s() >= s.still_before_s - 1.0 && at_spot.is_nan() {
                    at_spot = nav.fused_diagnostics().heading_sd_deg;
                }
                let _ = nav.push(smp);
            }
            (at_spot, nav.fused_diagnostics())
        };
        let ((with, end), (without, _)) = (run(10.0), run(0.0));
        println!("heading σ after the stand-still {with:.1}° against {without:.1}°; at the end {:.1}°, {} blocks fused", end.heading_sd_deg, end.mag_updates);
        assert!(end.mag_updates > 50, "{end:?}");
        assert!(with > 9.0 && without < 2.0, "{with:.1}° against {without:.1}°");
        assert!(end.heading_sd_deg < 0.5 * with, "{:.1}° at the end", end.heading_sd_deg);
    }

    /// A reference point (stochastic cloning) changes no estimate but the walk's place (its later
    /// turns pivot on it); right after it the relative covariance is zero. Marked where the walk is still at its start (no step yet, no
    /// uncertainty), the relative covariance at the end is the absolute one. Marked 30 s into
    /// the walk instead, it is larger than the absolute one at the end of this loop, which
    /// closes near the start: the scale's error grows with the distance from the reference, not
    /// from the start (measured 3.73 against 1.19 m).
    #[test]
    fn a_reference_point_gives_the_covariance_since_it() {
        let (s, w) = walk();
        for (t_mark, same) in [(s.still_before_s - 1.0, true), (s.still_before_s + 30.0, false)] {
            let mut a = FusedNav::new(FusedSettings::default()).unwrap();
            let mut b = a.clone();
            let mut at_mark = None;
            for smp in &w.recording.samples {
                let _ = a.push(smp);
                let _ = b.push(smp);
                if at_mark.is_none() && smp.t_s() >= t_mark {
                    assert!(b.relative_position_covariance().is_none());
                    b.mark_reference();
                    at_mark = b.relative_position_covariance();
                }
            }
            let z = at_mark.unwrap();
            assert!(z.ee_m2.abs() < 1e-9 && z.nn_m2.abs() < 1e-9 && z.en_m2.abs() < 1e-9, "{z:?}");
            assert_eq!((a.x[D], a.x[K], a.x[B]), (b.x[D], b.x[K], b.x[B]));
            // The same walk, moved as a whole: every point by the current position's offset.
            let (dx, dy) = (b.x[E] - a.x[E], b.x[N] - a.x[N]);
            assert_eq!(a.trajectory().len(), b.trajectory().len());
            for (p, q) in a.trajectory().points().zip(b.trajectory().points()) {
                assert!(p.t_s == q.t_s && (q.x_m - p.x_m - dx).abs() < 1e-9 && (q.y_m - p.y_m - dy).abs() < 1e-9, "{p:?} {q:?} ({dx}, {dy})");
            }
            let (abs, rel) = (b.position_covariance(), b.relative_position_covariance().unwrap());
            let (sa, sr) = ((abs.ee_m2 + abs.nn_m2).sqrt(), (rel.ee_m2 + rel.nn_m2).sqrt());
            println!("mark at {t_mark:.0} s, end: absolute σ {sa:.3} m, relative {sr:.3} m");
            assert!(rel.ee_m2 > 0.0 && rel.nn_m2 > 0.0);
            if same {
                assert!((sr - sa).abs() < 1e-6 * sa.max(1.0), "{sr} against {sa}");
            } else {
                assert!(sr > 2.0 * sa, "{sr} against {sa}");
            }
            assert!(b.relative_covariance_at(t_mark - 1.0).is_none() && b.relative_covariance_at(t_mark + 20.0).is_some());
        }
    }

    /// Drift elimination learns the building's direction as a state: it holds the heading's drift
    /// (the straight stretches pull it) but, knowing nothing absolute, leaves the absolute
    /// heading's uncertainty to the magnetometer. Taken as a known direction instead, the same
    /// walk ends with the filter far surer of its heading than the magnetometer made it.
    #[test]
    fn drift_elimination_holds_the_drift_not_the_absolute_heading() {
        let (_, w) = walk();
        let run = |state: bool| {
            let s = FusedSettings { hde_direction_state: state, ..FusedSettings::default() };
            let r = Replay::run(&w.recording, &NavSettings::Fused(s)).unwrap();
            let f = r.navigator.fused().unwrap();
            let d = f.fused_diagnostics();
            let rel = (f.p[(D, D)] + f.p[(T, T)] - 2.0 * f.p[(D, T)]).max(0.0).sqrt().to_degrees();
            (d, rel, r.summary())
        };
        let (with, rel, end) = run(true);
        let (without, _, end0) = run(false);
        println!(
            "heading σ {:.2}° (relative to θ {rel:.2}°) vs {:.2}°, hde {} vs {}, ends ({:.2}, {:.2}) vs ({:.2}, {:.2})",
            with.heading_sd_deg, without.heading_sd_deg, with.hde_updates, without.hde_updates, end.final_x_m, end.final_y_m, end0.final_x_m, end0.final_y_m
        );
        assert!(with.hde_updates >= 20 && without.hde_updates >= 20, "{with:?} {without:?}");
        // The stretches pin the heading relative to θ to within a few degrees …
        assert!(rel < 3.0, "δ − θ σ {rel:.2}°");
        // … while the absolute heading keeps the magnetometer's uncertainty (20° per block,
        // one block per 2 s over about two minutes: ~2-3°), well above what the known-direction
        // variant claims.
        assert!(with.heading_sd_deg > 1.5 * without.heading_sd_deg, "{:.2}° vs {:.2}°", with.heading_sd_deg, without.heading_sd_deg);
        // Both walk the synthetic route to its end.
        let (tx, ty) = w.final_position_m();
        assert!((end.final_x_m - tx).hypot(end.final_y_m - ty) < 0.03 * w.true_distance_m);
    }

    /// A route whose whole field is bent by the same angle (what the IPIN routes show: 5-15° per
    /// route) walks off by that angle whatever the filter averages; the building's axis, one
    /// number, takes it out. An axis that disagrees with the walk by far more than the heading's
    /// uncertainty is refused, and the walk is left as the magnetometer made it.
    #[test]
    fn the_buildings_axis_takes_out_the_routes_field_offset() {
        // Corridors at 20° counter-clockwise from east: azimuth 70° (modulo 90°).
        let s = SyntheticSettings { start_heading_deg: 110.0, ..walk().0 };
        let w = generate(&s);
        let mut rec = w.recording.clone();
        let bend = 12f64.to_radians();
        for m in rec.samples.iter_mut() {
            if let Sample::Mag(m) = m {
                m.mag_ut = Rotation3::from_axis_angle(&Vector3::z_axis(), bend) * m.mag_ut;
            }
        }
        let truth = w.truth.last().unwrap().heading_rad;
        let run = |axis: Option<f64>| {
            let settings = FusedSettings { building_axis_deg: axis, ..FusedSettings::default() };
            let r = Replay::run(&rec, &NavSettings::Fused(settings)).unwrap();
            let f = r.navigator.fused().unwrap();
            let err = wrap_pi(r.navigator.state().heading_deg.to_radians() - truth).to_degrees();
            // RMS distance to the truth along the walk (the loop closes, so its end says little).
            let t = r.navigator.trajectory();
            let d2: Vec<f64> = w.truth.iter().filter_map(|p| t.position_at(p.t_s).map(|(x, y)| (x - p.x_m).powi(2) + (y - p.y_m).powi(2))).collect();
            let rms = (d2.iter().sum::<f64>() / d2.len() as f64).sqrt();
            (err, rms, f.fused_diagnostics())
        };
        let (err0, end0, d0) = run(None);
        let (err1, end1, d1) = run(Some(70.0 - 360.0));
        let (err2, end2, d2) = run(Some(70.0 + 40.0));
        println!("heading error {err0:.2}° / {err1:.2}° / {err2:.2}°, RMS {end0:.2} / {end1:.2} / {end2:.2} m; {d1:?}");
        // The bend is in the heading the walk ends with (the 12° about the device's z axis, at its 30° pitch: ~8°).
        assert!(err0.abs() > 6.0, "{err0:.2}°");
        assert!(!d0.building_axis_fused);
        // With the axis (given as an equivalent azimuth): within the axis's 3° σ and the drift
        // elimination's few degrees.
        assert!(d1.building_axis_fused);
        assert!(err1.abs() < 3.0, "{err1:.2}°");
        assert!(end1 < 0.5 * end0, "{end1:.2} vs {end0:.2} m");
        // 40° off: refused by the 3σ gate (√(10² + 3²)·3 ≈ 31°), nothing changes.
        assert!(!d2.building_axis_fused);
        assert!((err2 - err0).abs() < 1e-9 && (end2 - end0).abs() < 1e-9);
    }

    /// A magnetometer update that turns the building's direction `θ` corrects the heading the
    /// whole walk shares: the walk so far and the current position turn with it, about the start,
    /// by the same angle (its shape is kept); with `mag_rotates_path` off nothing drawn moves.
    #[test]
    fn an_absolute_heading_correction_turns_the_walk_so_far() {
        let (_, w) = walk();
        for rotate in [true, false] {
            // Without the field's error as a state (the default): with it, one off block goes
            // mostly to `μ` (the field there) and hardly turns `θ`.
            let s = FusedSettings { mag_rotates_path: rotate, ..FusedSettings::default() };
            let mut nav = FusedNav::new(s).unwrap();
            for s in &w.recording.samples {
                let _ = nav.push(s);
            }
            assert!(nav.direction_known && nav.heading_known);
            let before: Vec<(f64, f64)> = nav.trajectory.points().map(|p| (p.x_m, p.y_m)).collect();
            let (pos, theta) = ((nav.x[E], nav.x[N]), nav.x[T]);
            nav.last_mag_s = f64::NEG_INFINITY;
            let updates = nav.diag.mag_updates;
            nav.mag_measurement(wrap_pi(nav.x[D] + 10f64.to_radians()), 5f64.to_radians());
            assert_eq!(nav.diag.mag_updates, updates + 1);
            let turn = wrap_pi(nav.x[T] - theta);
            assert!(turn > 0.5f64.to_radians(), "θ turned by {:.2}°", turn.to_degrees());
            let after: Vec<(f64, f64)> = nav.trajectory.points().map(|p| (p.x_m, p.y_m)).collect();
            let (c, s) = (turn.cos(), turn.sin());
            let rot = |(x, y): (f64, f64)| (c * x - s * y, s * x + c * y);
            if rotate {
                for (b, a) in before.iter().zip(&after) {
                    let r = rot(*b);
                    assert!((r.0 - a.0).abs() < 1e-9 && (r.1 - a.1).abs() < 1e-9, "{b:?} -> {a:?}, expected {r:?}");
                }
                let r = rot(pos);
                assert!((r.0 - nav.x[E]).abs() < 1e-9 && (r.1 - nav.x[N]).abs() < 1e-9);
            } else {
                assert_eq!(before, after);
            }
        }
    }

    /// Without the bias state the bias stays exactly 0 with no uncertainty, and the walk's end
    /// moves away from the truth (the 0.5°/s bias is then integrated into the heading between
    /// magnetometer updates).
    #[test]
    fn without_the_bias_state_the_bias_is_held_at_zero() {
        let (_, w) = walk();
        let on = Replay::run(&w.recording, &NavSettings::Fused(FusedSettings::default())).unwrap();
        let off = Replay::run(&w.recording, &NavSettings::Fused(FusedSettings { bias: false, ..FusedSettings::default() })).unwrap();
        let d = off.navigator.fused().unwrap().fused_diagnostics();
        assert_eq!((d.bias_dps, d.bias_sd_dps), (0.0, 0.0), "{d:?}");
        assert!(d.zaru_updates > 0, "the zero-rate updates still run: {d:?}");
        let (tx, ty) = w.final_position_m();
        let err = |r: &Replay| (r.summary().final_x_m - tx).hypot(r.summary().final_y_m - ty);
        println!("end error with the bias state {:.2} m, without {:.2} m", err(&on), err(&off));
        assert!(err(&off) > err(&on), "with {:.2} m, without {:.2} m", err(&on), err(&off));
    }
}
