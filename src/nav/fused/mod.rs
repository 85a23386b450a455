//! The fused method: the handheld pipeline's steps and attitude, and every heading aid that needs
//! no map, weighed by their uncertainty in one extended Kalman filter.
//!
//! State (`layout`, 10): east and north position (m), `δ`, the angle from the attitude's step
//! heading to the walking heading (rad), `b`, the gyroscope's bias about the vertical (rad/s),
//! `k`, the step-length scale (1 = the stride model's length), `β`, a learned model's relative
//! speed bias on this walk (with a model only), `θ`, the building's dominant direction (rad,
//! modulo 90°, once learnt), `μ`, the indoor field's heading error where the walker is (rad),
//! and a copy of the position at a reference point (for the covariance relative to it,
//! [`FusedNav::mark_reference`]).
//!
//! * **Attitude**: the IMU Madgwick filter (tilt from the accelerometer, yaw integrated from the
//!   gyroscope), so that its yaw error is the integral of the vertical bias: `δ̇ = −b`.
//! * **Steps** (prediction, `predict`): `p += k·L·(cos ψ, sin ψ)` with `ψ` the attitude's mean
//!   heading over the step plus `δ`; the step's length and heading scatter are process noise.
//! * **Quasi-static magnetometer** (`mag_block`): a block whose field is steady measures
//!   `δ + μ`; a disturbed stretch is never fused. A chi-square gate on the innovation is the
//!   second line of defence.
//! * **Zero angular rate** (`still`) while standing still: the vertical rate is the bias.
//! * **Heuristic drift elimination** (`straight`): the building's dominant direction is learnt
//!   from the walk's straight stretches and carried as the state `θ`; a stretch near it measures
//!   the drift, not the absolute heading. A magnetometer update (or the building's axis,
//!   `building`) that turns `θ` corrects the heading the whole walk shares, so the walk so far
//!   turns with it.
//! * **Learned speed** (`speed_window`, `fused-dl`): each model window measures the scale,
//!   `speed·T = k·(1+β)·ΣL`, with `β` the bias its windows share on one walker as a state.
//!
//! The steps and the heading aids come from different sensors (accelerometer; gyroscope and
//! magnetometer), so their errors are independent enough to fuse as such.
//!
//! Stages (each imports only those above it): `layout` (state indices) → `config`
//! (settings) → `predict` (the models the filter and the smoother share) → the aids
//! (`mag_block`, `still`, `straight`, `speed_window`, `building`: each proposes a
//! measurement), `trail` (what a page draws behind the walker) and `smoother` (the epochs
//! kept, the backward pass, the trail kept up to date) → `ekf` (the state and
//! covariance; applies the measurements) → `path` (the drawn walk, its covariances, the
//! smoothed walk) → `fused_nav` ([`FusedNav`]: routes samples and measurements).
//!
//! Per sample: constant-time work on fixed-size matrices; nothing is allocated after
//! construction (the trajectory and its covariances have fixed capacities).

mod building;
mod config;
mod ekf;
mod fused_nav;
mod layout;
mod mag_block;
mod path;
mod predict;
mod smoother;
mod speed_window;
mod still;
mod straight;
mod trail;

pub use config::{
    BuildingAxisSettings, FieldErrorSettings, FusedSettings, GyroBiasSettings, HeadingSettings, MagnetometerSettings, ScaleSettings, SpeedSettings, StillSettings,
    StraightSettings, MAX_AGREE_BLOCKS, MAX_SMOOTHER_EPOCHS, MAX_STRAIGHT_STEPS, SPEED_NOISE_REFERENCE_M,
};
pub use fused_nav::{FusedDiagnostics, FusedNav};
pub use layout::PositionCovariance;
pub use path::SmoothedPath;
pub use trail::TrailView;
