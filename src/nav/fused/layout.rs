//! The fused filter's state layout: ten states, each with a named index, and the position
//! covariance read from them. Every stage of the filter and its smoother indexes the state
//! through these names only.

use nalgebra::{SMatrix, SVector};
use serde::Serialize;

/// Number of states.
pub(super) const NS: usize = 10;
/// A state-by-state matrix (covariance, transition, noise).
pub(super) type StateMat = SMatrix<f64, NS, NS>;
/// A state vector.
pub(super) type StateVec = SVector<f64, NS>;
/// A one-row measurement matrix.
pub(super) type MeasurementRow = SMatrix<f64, 1, NS>;

/// East position, m.
pub(super) const POS_E: usize = 0;
/// North position, m.
pub(super) const POS_N: usize = 1;
/// `δ`, the heading offset: the angle from the attitude's step heading to the walking heading,
/// rad (its rate is minus the gyroscope's vertical bias).
pub(super) const HEADING: usize = 2;
/// `b`, the gyroscope's bias about the vertical, rad/s.
pub(super) const GYRO_BIAS: usize = 3;
/// `k`, the step-length scale (1 = the stride model's length).
pub(super) const SCALE: usize = 4;
/// `β`, a learned model's relative speed bias on this walk (0 and unused without a model).
pub(super) const SPEED_BIAS: usize = 5;
/// `θ`, the building's dominant direction (modulo 90°) in the navigation frame, rad
/// counter-clockwise from east (unused until drift elimination has learnt it).
pub(super) const AXIS: usize = 6;
/// `μ`, the indoor field's heading error where the walker is, rad: what a quasi-static block
/// measures besides `δ`.
pub(super) const FIELD_ERROR: usize = 7;
/// East of the reference point, m: a copy of the position ([`super::FusedNav::mark_reference`]),
/// never measured and never moved, so that the covariance relative to it is exact (stochastic
/// cloning).
pub(super) const REF_E: usize = 8;
/// North of the reference point, m (see [`REF_E`]).
pub(super) const REF_N: usize = 9;

/// The state at the start: at the origin, heading offset, bias and biases 0, scale 1.
pub(super) fn initial_state() -> StateVec {
    let mut x = StateVec::zeros();
    x[SCALE] = 1.0;
    x
}

/// A measurement row with `coefficients` at the given states, zero elsewhere.
pub(super) fn row(coefficients: &[(usize, f64)]) -> MeasurementRow {
    let mut h = MeasurementRow::zeros();
    for &(i, c) in coefficients {
        h[(0, i)] = c;
    }
    h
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

impl PositionCovariance {
    /// The absolute position block of the state covariance `p`, at `t_s`.
    pub(super) fn of(t_s: f64, p: &StateMat) -> Self {
        Self { t_s, ee_m2: p[(POS_E, POS_E)], en_m2: p[(POS_E, POS_N)], nn_m2: p[(POS_N, POS_N)] }
    }

    /// The covariance of the position relative to the reference copy in `p`, at `t_s`.
    pub(super) fn relative(t_s: f64, p: &StateMat) -> Self {
        let (ee, en, nn) = (
            p[(POS_E, POS_E)] + p[(REF_E, REF_E)] - 2.0 * p[(POS_E, REF_E)],
            p[(POS_E, POS_N)] + p[(REF_E, REF_N)] - p[(POS_E, REF_N)] - p[(REF_E, POS_N)],
            p[(POS_N, POS_N)] + p[(REF_N, REF_N)] - 2.0 * p[(POS_N, REF_N)],
        );
        Self { t_s, ee_m2: ee.max(0.0), en_m2: en, nn_m2: nn.max(0.0) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_indices_cover_the_state_once() {
        let mut all = [POS_E, POS_N, HEADING, GYRO_BIAS, SCALE, SPEED_BIAS, AXIS, FIELD_ERROR, REF_E, REF_N];
        all.sort_unstable();
        assert_eq!(all, core::array::from_fn::<usize, NS, _>(|i| i));
        assert_eq!(initial_state().iter().sum::<f64>(), 1.0);
        let h = row(&[(HEADING, 1.0), (AXIS, -1.0)]);
        assert_eq!((h[(0, HEADING)], h[(0, AXIS)], h.sum()), (1.0, -1.0, 0.0));
    }

    #[test]
    fn the_relative_covariance_of_a_fresh_copy_is_zero() {
        let mut p = StateMat::identity() * 2.0;
        for (a, b) in [(REF_E, POS_E), (REF_N, POS_N)] {
            for i in 0..NS {
                p[(a, i)] = p[(b, i)];
            }
            for i in 0..NS {
                p[(i, a)] = p[(i, b)];
            }
        }
        let r = PositionCovariance::relative(1.0, &p);
        assert_eq!((r.ee_m2, r.en_m2, r.nn_m2), (0.0, 0.0, 0.0));
        assert_eq!(PositionCovariance::of(1.0, &p).ee_m2, 2.0);
    }
}
