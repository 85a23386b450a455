//! The filter: it owns the state and its covariance, runs the shared prediction models, keeps
//! the epochs for the smoother, and applies the measurements the aids propose (each a scalar,
//! gated, in Joseph form).

use super::building::AxisMeasurement;
use super::config::FusedSettings;
use super::layout::{initial_state, row, MeasurementRow, StateMat, StateVec, AXIS, FIELD_ERROR, GYRO_BIAS, HEADING, NS, POS_E, POS_N, REF_E, REF_N, SCALE, SPEED_BIAS};
use super::mag_block::MagMeasurement;
use super::predict::{frame_turn, step_model, time_model};
use super::smoother::{History, Op};
use super::speed_window::SpeedMeasurement;
use super::still::ZaruMeasurement;
use super::straight::DriftMeasurement;
use crate::heading::wrap_pi;

/// Longest time update integrated at once, s: a gap (a backgrounded tab) is not integrated
/// across beyond a minute's worth of drift.
const MAX_TIME_UPDATE_S: f64 = 60.0;

/// The extended Kalman filter of the fused method.
#[derive(Debug, Clone)]
pub(super) struct Filter {
    /// The state ([`super::layout`]).
    pub(super) x: StateVec,
    /// Its covariance.
    pub(super) p: StateMat,
    /// Time the state was predicted to, s (NaN before the first sample).
    pub(super) t_prop: f64,
    /// Whether the dominant direction `θ` is a state yet (initialised by [`Self::init_axis`]).
    pub(super) axis_known: bool,
    /// Whether the first absolute heading was set ([`Self::reset_heading`]).
    pub(super) heading_known: bool,
    /// Whether a reference point was marked ([`Self::mark_reference`]).
    pub(super) reference: bool,
    /// The epochs kept for the smoother.
    pub(super) history: History,
    gate_sigma: f64,
}

impl Filter {
    /// The prior of `s`, at the origin.
    pub(super) fn new(s: &FusedSettings) -> Self {
        let mut p = StateMat::zeros();
        p[(HEADING, HEADING)] = s.heading.initial_sd_deg.to_radians().powi(2);
        p[(GYRO_BIAS, GYRO_BIAS)] = if s.gyro_bias.enabled { s.gyro_bias.initial_sd_dps.to_radians().powi(2) } else { 0.0 };
        p[(SCALE, SCALE)] = s.scale.initial_sd.powi(2);
        p[(FIELD_ERROR, FIELD_ERROR)] = s.field_error.sd_deg.to_radians().powi(2);
        Self {
            x: initial_state(),
            p,
            t_prop: f64::NAN,
            axis_known: false,
            heading_known: false,
            reference: false,
            history: History::new(s.smoother_epochs, s.handheld.trajectory_capacity),
            gate_sigma: s.gate_sigma,
        }
    }

    /// With a learned speed: the speed bias `β` gets its prior.
    pub(super) fn enable_speed_bias(&mut self, s: &FusedSettings) {
        self.p[(SPEED_BIAS, SPEED_BIAS)] = s.speed.bias_sd.powi(2);
    }

    /// Propagates the heading and bias to `t_s` (`δ̇ = −b`, random walks).
    pub(super) fn propagate(&mut self, s: &FusedSettings, t_s: f64) {
        if !self.t_prop.is_finite() {
            self.t_prop = t_s;
            return;
        }
        let dt = t_s - self.t_prop;
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let dt = dt.min(MAX_TIME_UPDATE_S);
        self.t_prop = t_s;
        self.history.record(t_s, Op::Time { dt_s: dt }, &self.x, &self.p);
        let (x, f, q) = time_model(s, &self.x, dt);
        self.x = x;
        self.p = f * self.p * f.transpose() + q;
        self.symmetrise();
    }

    /// A step at `t_s` of unscaled length `l`, attitude heading `psi_att`: returns the walking
    /// heading `ψ` it was taken at.
    pub(super) fn predict_step(&mut self, s: &FusedSettings, t_s: f64, l: f64, psi_att: f64) -> f64 {
        self.history.record(t_s, Op::Step { length_m: l, heading_att_rad: psi_att }, &self.x, &self.p);
        let (x, f, q, psi) = step_model(s, &self.x, l, psi_att);
        self.x = x;
        self.p = f * self.p * f.transpose() + q;
        self.symmetrise();
        psi
    }

    fn symmetrise(&mut self) {
        self.p = (self.p + self.p.transpose()) * 0.5;
    }

    /// A scalar measurement `z = h·x + v` (innovation `y` given, angles already wrapped, noise
    /// variance `r`), gated at the gate's standard deviations. Returns whether it was applied.
    pub(super) fn update(&mut self, h: &MeasurementRow, y: f64, r: f64) -> bool {
        let s = (h * self.p * h.transpose())[(0, 0)] + r;
        if s.is_nan() || s <= 0.0 || !y.is_finite() {
            return false;
        }
        if y * y > self.gate_sigma.powi(2) * s {
            return false;
        }
        let k: StateVec = self.p * h.transpose() / s;
        self.x += k * y;
        self.x[HEADING] = wrap_pi(self.x[HEADING]);
        self.x[AXIS] = wrap_pi(self.x[AXIS]);
        // Joseph form: stays symmetric positive semi-definite.
        let ikh = StateMat::identity() - k * h;
        self.p = ikh * self.p * ikh.transpose() + k * k.transpose() * r;
        self.symmetrise();
        true
    }

    /// A quasi-static block: `z = δ + μ + v`.
    pub(super) fn mag_update(&mut self, m: &MagMeasurement) -> bool {
        let h = row(&[(HEADING, 1.0), (FIELD_ERROR, 1.0)]);
        self.update(&h, wrap_pi(m.offset_rad - self.x[HEADING] - self.x[FIELD_ERROR]), m.sd_rad * m.sd_rad)
    }

    /// A still block: the vertical rate is the bias.
    pub(super) fn zaru_update(&mut self, m: &ZaruMeasurement) -> bool {
        self.update(&row(&[(GYRO_BIAS, 1.0)]), m.rate_rps - self.x[GYRO_BIAS], m.variance)
    }

    /// A straight stretch: a measurement of `δ − θ`, the drift, not the absolute heading.
    pub(super) fn drift_update(&mut self, m: &DriftMeasurement) -> bool {
        self.update(&row(&[(HEADING, 1.0), (AXIS, -1.0)]), m.innovation_rad, m.variance)
    }

    /// The building's axis: a measurement of `θ`.
    pub(super) fn axis_update(&mut self, m: &AxisMeasurement) -> bool {
        self.update(&row(&[(AXIS, 1.0)]), m.innovation_rad, m.variance)
    }

    /// One window's distance against the unscaled steps': `z = k·(1+β)·ΣL`, with `β` the
    /// model's bias on this walk, shared by its windows (linearised about the current `k`,
    /// `β`). `None` when gated; else the factor the scale changed by (NaN when it was not
    /// positive before), by which the walk so far is redrawn.
    pub(super) fn speed_update(&mut self, m: &SpeedMeasurement) -> Option<f64> {
        let (k, beta, steps_m) = (self.x[SCALE], self.x[SPEED_BIAS], m.steps_m);
        let h = row(&[(SCALE, steps_m * (1.0 + beta)), (SPEED_BIAS, k * steps_m)]);
        if !self.update(&h, m.distance_m - steps_m * k * (1.0 + beta), m.variance_m2) {
            return None;
        }
        Some(if k > 0.0 { self.x[SCALE] / k } else { f64::NAN })
    }

    /// The first absolute heading `delta` (1σ `sd_rad`), a change of frame, not a measurement:
    /// `δ` is set and decorrelated from the rest of the state (through a Kalman update, a large
    /// first correction would also move the bias by its correlation with the heading), and `θ`
    /// and the kept epochs turn with the frame. Returns the angle the frame turned by (the walk
    /// so far is the caller's to turn).
    pub(super) fn reset_heading(&mut self, delta: f64, sd_rad: f64) -> f64 {
        let shift = wrap_pi(delta - self.x[FIELD_ERROR] - self.x[HEADING]);
        // The dominant direction turns with the frame and keeps its uncertainty relative to
        // the heading (what the straight stretches measured), on top of the new heading's.
        let rel_var = self.p[(AXIS, AXIS)] + self.p[(HEADING, HEADING)] - 2.0 * self.p[(AXIS, HEADING)];
        // The blocks measured `δ + μ`: `δ` is the mean less the field's error there, whose
        // uncertainty it inherits (and its correlation with `μ`); `μ` keeps its prior.
        let mu_var = self.p[(FIELD_ERROR, FIELD_ERROR)];
        let d_var = sd_rad * sd_rad + mu_var;
        self.x[HEADING] = wrap_pi(delta - self.x[FIELD_ERROR]);
        for i in 0..NS {
            self.p[(HEADING, i)] = 0.0;
            self.p[(i, HEADING)] = 0.0;
        }
        self.p[(HEADING, HEADING)] = d_var;
        self.p[(HEADING, FIELD_ERROR)] = -mu_var;
        self.p[(FIELD_ERROR, HEADING)] = -mu_var;
        if self.axis_known {
            self.x[AXIS] = wrap_pi(self.x[AXIS] + shift);
            for i in 0..NS {
                self.p[(AXIS, i)] = 0.0;
                self.p[(i, AXIS)] = 0.0;
            }
            self.p[(AXIS, AXIS)] = rel_var.max(0.0) + d_var;
            self.p[(AXIS, HEADING)] = d_var;
            self.p[(HEADING, AXIS)] = d_var;
            self.p[(AXIS, FIELD_ERROR)] = -mu_var;
            self.p[(FIELD_ERROR, AXIS)] = -mu_var;
        }
        // The position's covariance turns with the frame.
        let t = frame_turn(shift);
        self.p = t * self.p * t.transpose();
        self.history.turn(shift);
        self.heading_known = true;
        shift
    }

    /// Before the first absolute heading: `δ` set to `delta` (the field's direction in one
    /// sample, rad) so that the walk is drawn in the magnetic frame from its first step, not
    /// in the attitude's arbitrary start yaw. Not a measurement: the covariance keeps the
    /// prior ([`super::HeadingSettings::initial_sd_deg`]), so the first agreed blocks
    /// ([`Self::reset_heading`]) still set the heading, turning the walk by only what one
    /// sample got wrong. The kept epochs turn with the frame. Returns the angle turned by.
    pub(super) fn provisional_heading(&mut self, delta: f64) -> f64 {
        let shift = wrap_pi(delta - self.x[FIELD_ERROR] - self.x[HEADING]);
        if !shift.is_finite() {
            return 0.0;
        }
        self.x[HEADING] = wrap_pi(self.x[HEADING] + shift);
        self.history.turn(shift);
        shift
    }

    /// The dominant direction becomes a state at `theta`: the straight headings' mean, i.e.
    /// attitude heading + `δ`, correlated with everything `δ` is, plus `sd_rad` of spread.
    pub(super) fn init_axis(&mut self, theta: f64, sd_rad: f64) {
        self.axis_known = true;
        self.x[AXIS] = theta;
        for i in 0..NS {
            self.p[(AXIS, i)] = self.p[(HEADING, i)];
            self.p[(i, AXIS)] = self.p[(i, HEADING)];
        }
        self.p[(AXIS, AXIS)] = self.p[(HEADING, HEADING)] + sd_rad.powi(2);
    }

    /// The reference copy of the position set to the current one (stochastic cloning).
    pub(super) fn mark_reference(&mut self) {
        self.x[REF_E] = self.x[POS_E];
        self.x[REF_N] = self.x[POS_N];
        for i in 0..NS {
            self.p[(REF_E, i)] = self.p[(POS_E, i)];
            self.p[(REF_N, i)] = self.p[(POS_N, i)];
        }
        for i in 0..NS {
            self.p[(i, REF_E)] = self.p[(i, POS_E)];
            self.p[(i, REF_N)] = self.p[(i, POS_N)];
        }
        self.reference = true;
    }

    /// The position, m (east, north).
    pub(super) fn position(&self) -> (f64, f64) {
        (self.x[POS_E], self.x[POS_N])
    }

    /// The point the walk turns about: the reference once marked, else the origin.
    pub(super) fn pivot(&self) -> (f64, f64) {
        if self.reference {
            (self.x[REF_E], self.x[REF_N])
        } else {
            (0.0, 0.0)
        }
    }

    /// The walk turned about the pivot: the position becomes `pivot(from)`, and the reference
    /// copy turns too (onto itself).
    pub(super) fn turn_position(&mut self, from: (f64, f64), pivot: impl Fn((f64, f64)) -> (f64, f64)) {
        (self.x[POS_E], self.x[POS_N]) = pivot(from);
        (self.x[REF_E], self.x[REF_N]) = pivot((self.x[REF_E], self.x[REF_N]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_rate_block_pulls_the_bias_and_an_outlier_is_gated() {
        let s = FusedSettings::default();
        let mut f = Filter::new(&s);
        let m = ZaruMeasurement { rate_rps: 0.004, variance: 0.001f64.powi(2) };
        assert!(f.zaru_update(&m));
        assert!((f.x[GYRO_BIAS] - 0.004).abs() < 1e-4 && f.p[(GYRO_BIAS, GYRO_BIAS)] < 0.0011f64.powi(2));
        let before = (f.x, f.p);
        assert!(!f.zaru_update(&ZaruMeasurement { rate_rps: 1.0, variance: m.variance }));
        assert!(!f.zaru_update(&ZaruMeasurement { rate_rps: f64::NAN, variance: m.variance }));
        assert_eq!((f.x, f.p), before);
    }

    #[test]
    fn the_first_heading_turns_the_frame_and_decorrelates_the_heading() {
        let s = FusedSettings::default();
        let mut f = Filter::new(&s);
        f.propagate(&s, 0.0);
        f.propagate(&s, 1.0);
        f.predict_step(&s, 1.0, 0.7, 0.0);
        let (e, n) = f.position();
        let shift = f.reset_heading(0.5, 0.1);
        assert!(f.heading_known && (shift - 0.5).abs() < 1e-12 && (f.x[HEADING] - 0.5).abs() < 1e-12);
        assert_eq!(f.p[(HEADING, GYRO_BIAS)], 0.0);
        assert!((f.p[(HEADING, HEADING)] - (0.01 + 10f64.to_radians().powi(2))).abs() < 1e-12);
        // The position itself is the caller's to turn.
        assert_eq!(f.position(), (e, n));
        f.mark_reference();
        assert_eq!(f.pivot(), (e, n));
        f.init_axis(0.2, 0.05);
        assert!(f.axis_known && f.x[AXIS] == 0.2 && f.p[(AXIS, HEADING)] == f.p[(HEADING, HEADING)]);
        assert!(f.drift_update(&DriftMeasurement { innovation_rad: 0.01, variance: 0.07f64.powi(2) }));
    }

    #[test]
    fn a_speed_window_moves_the_scale_and_reports_the_factor() {
        let s = FusedSettings::default();
        let mut f = Filter::new(&s);
        f.enable_speed_bias(&s);
        let factor = f.speed_update(&SpeedMeasurement { end_s: 1.0, distance_m: 2.25, steps_m: 2.5, variance_m2: 0.05 }).unwrap();
        assert!(factor < 1.0 && (factor - f.x[SCALE]).abs() < 1e-15 && f.x[SPEED_BIAS] < 0.0);
        assert!(f.speed_update(&SpeedMeasurement { end_s: 2.0, distance_m: 25.0, steps_m: 2.5, variance_m2: 0.05 }).is_none());
    }
}
