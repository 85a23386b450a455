//! The prediction models that the filter and its smoother share: the time update, the step,
//! and the change of frame when the walk turns.

use super::config::FusedSettings;
use super::layout::{StateMat, StateVec, FIELD_ERROR, GYRO_BIAS, HEADING, POS_E, POS_N, REF_E, SCALE};
use crate::heading::wrap_pi;
use nalgebra::SMatrix;

/// The time update over `dt` s from state `x`: `δ ← δ − b·dt`, with the heading's and the
/// bias's random walks (the predicted state, `F`, `Q`).
pub(super) fn time_model(s: &FusedSettings, x: &StateVec, dt: f64) -> (StateVec, StateMat, StateMat) {
    let mut f = StateMat::identity();
    f[(HEADING, GYRO_BIAS)] = -dt;
    let mut q = StateMat::zeros();
    q[(HEADING, HEADING)] = s.heading.random_walk_dps_sqrt_s.to_radians().powi(2) * dt;
    q[(GYRO_BIAS, GYRO_BIAS)] = if s.gyro_bias.enabled { s.gyro_bias.random_walk_dps_sqrt_s.to_radians().powi(2) * dt } else { 0.0 };
    let mut xp = *x;
    xp[HEADING] = wrap_pi(x[HEADING] - x[GYRO_BIAS] * dt);
    (xp, f, q)
}

/// A step of (unscaled) length `l` and attitude heading `psi_att` from state `x`:
/// `p ← p + k·l·(cos ψ, sin ψ)`, `ψ = psi_att + δ`, with the step's length and heading scatter
/// as process noise, and the field's error decaying with the distance (the predicted state,
/// `F`, `Q`, `ψ`).
pub(super) fn step_model(s: &FusedSettings, x: &StateVec, l: f64, psi_att: f64) -> (StateVec, StateMat, StateMat, f64) {
    let k = x[SCALE];
    let psi = wrap_pi(psi_att + x[HEADING]);
    let (c, sn) = (psi.cos(), psi.sin());
    let mut f = StateMat::identity();
    f[(POS_E, HEADING)] = -k * l * sn;
    f[(POS_E, SCALE)] = l * c;
    f[(POS_N, HEADING)] = k * l * c;
    f[(POS_N, SCALE)] = l * sn;
    // Per-step scatter of length and heading, mapped into the position.
    let (sl, sh) = (s.scale.step_sd * k * l, s.heading.step_sd_deg.to_radians());
    let g = SMatrix::<f64, 2, 2>::new(c, -k * l * sn, sn, k * l * c);
    let qs = g * SMatrix::<f64, 2, 2>::new(sl * sl, 0.0, 0.0, sh * sh) * g.transpose();
    let mut q = StateMat::zeros();
    q.fixed_view_mut::<2, 2>(POS_E, POS_E).copy_from(&qs);
    // The field's error decorrelates with the distance walked (first-order Gauss-Markov).
    let phi = (-(k * l).abs() / s.field_error.length_m).exp();
    f[(FIELD_ERROR, FIELD_ERROR)] = phi;
    q[(FIELD_ERROR, FIELD_ERROR)] = s.field_error.sd_deg.to_radians().powi(2) * (1.0 - phi * phi);
    let mut xp = *x;
    xp[POS_E] += k * l * c;
    xp[POS_N] += k * l * sn;
    xp[FIELD_ERROR] *= phi;
    (xp, f, q, psi)
}

/// The change of frame by `angle` for the state: the position and its reference copy turn
/// (for `T · P · Tᵀ`).
pub(super) fn frame_turn(angle: f64) -> StateMat {
    let mut t = StateMat::identity();
    t.fixed_view_mut::<2, 2>(POS_E, POS_E).copy_from(&rotation(angle));
    t.fixed_view_mut::<2, 2>(REF_E, REF_E).copy_from(&rotation(angle));
    t
}

/// The counter-clockwise rotation by `angle` of the plane.
pub(super) fn rotation(angle: f64) -> SMatrix<f64, 2, 2> {
    let (c, s) = (angle.cos(), angle.sin());
    SMatrix::<f64, 2, 2>::new(c, -s, s, c)
}

#[cfg(test)]
mod tests {
    use super::super::layout::{initial_state, AXIS};
    use super::*;

    #[test]
    fn the_time_update_integrates_the_bias_into_the_heading() {
        let s = FusedSettings::default();
        let mut x = initial_state();
        x[GYRO_BIAS] = 0.01;
        let (xp, f, q) = time_model(&s, &x, 2.0);
        assert!((xp[HEADING] + 0.02).abs() < 1e-15 && f[(HEADING, GYRO_BIAS)] == -2.0);
        assert!(q[(HEADING, HEADING)] > 0.0 && q[(GYRO_BIAS, GYRO_BIAS)] > 0.0 && q[(AXIS, AXIS)] == 0.0);
        let off = FusedSettings { gyro_bias: super::super::config::GyroBiasSettings { enabled: false, ..Default::default() }, ..s };
        assert_eq!(time_model(&off, &x, 2.0).2[(GYRO_BIAS, GYRO_BIAS)], 0.0);
    }

    #[test]
    fn a_step_moves_the_position_along_the_heading_at_the_scale() {
        let s = FusedSettings::default();
        let mut x = initial_state();
        x[SCALE] = 1.1;
        x[HEADING] = 0.5;
        let (xp, _, q, psi) = step_model(&s, &x, 0.7, 0.2);
        assert!((psi - 0.7).abs() < 1e-15);
        assert!((xp[POS_E] - 0.77 * 0.7f64.cos()).abs() < 1e-12 && (xp[POS_N] - 0.77 * 0.7f64.sin()).abs() < 1e-12);
        assert!(q[(POS_E, POS_E)] > 0.0 && q[(POS_N, POS_N)] > 0.0);
        let t = frame_turn(std::f64::consts::FRAC_PI_2);
        assert!((t[(POS_N, POS_E)] - 1.0).abs() < 1e-15 && (t[(REF_E + 1, REF_E)] - 1.0).abs() < 1e-15 && t[(HEADING, HEADING)] == 1.0);
    }
}
