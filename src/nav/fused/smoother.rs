//! The fused filter's smoother (Rauch-Tung-Striebel): the heading and the scale at each step as
//! the whole walk tells them, not only the walk so far.
//!
//! The filter corrects its heading when a quasi-static magnetometer block, a straight stretch or
//! a still second arrives, and its scale when the learned speed does; the steps already taken
//! keep the heading they had (the path redraws only what the whole walk shares: the scale and
//! the absolute heading). A correction of the drift says something about every step since the
//! last one: the smoother hands it back.
//!
//! Epochs: before each prediction (a time update over `dt`, or a step) the filter's posterior
//! state and covariance are kept in a preallocated ring ([`History::record`]). The backward
//! pass runs on the states that the position does not feed back into (`δ`, `b`, `k`, `β`, `θ`;
//! nothing measures the position), so that what the filter did to its position outside a
//! Kalman update (turning and rescaling the walk) cannot leak into them; the path is then dead
//! reckoned again from the smoothed heading and scale of each step, and its covariance comes
//! from the same recursion on the full state.

use std::collections::VecDeque;

use super::config::FusedSettings;
use super::layout::{PositionCovariance, StateMat, StateVec, AXIS, FIELD_ERROR, GYRO_BIAS, HEADING, NS, POS_E, POS_N, SCALE, SPEED_BIAS};
use super::predict::{frame_turn, step_model, time_model};
use super::trail::Trail;
use crate::heading::wrap_pi;
use nalgebra::SMatrix;

/// The states the backward pass of the mean runs on (all but the position).
const SUB: [usize; 6] = [HEADING, GYRO_BIAS, SCALE, SPEED_BIAS, AXIS, FIELD_ERROR];
const NSUB: usize = SUB.len();
type SubMat = SMatrix<f64, NSUB, NSUB>;

/// Upper triangle of a symmetric state matrix.
const PACKED: usize = NS * (NS + 1) / 2;

/// A prediction of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Op {
    /// The time update over `dt_s` s.
    Time {
        /// Seconds integrated (after the filter's own clamp).
        dt_s: f64,
    },
    /// A step.
    Step {
        /// The stride model's (unscaled) length, m.
        length_m: f64,
        /// The attitude's heading over the step, rad.
        heading_att_rad: f64,
    },
}

#[derive(Debug, Clone, Copy)]
struct Epoch {
    t_s: f64,
    op: Op,
    x: StateVec,
    p: [f64; PACKED],
    /// The backward pass's model of this epoch, once the trail needed it (computed once: it
    /// depends on the filter's covariances only).
    sub: Option<SubModel>,
    /// A step's length (m) and walking heading (rad) as the trail last showed them; what the
    /// step keeps when it falls out of the ring.
    shown: Option<(f64, f64)>,
}

/// The backward pass's model of one epoch on the sub-state.
#[derive(Debug, Clone, Copy)]
struct SubModel {
    /// The prediction of the sub-state from the epoch's state (what the next epoch's
    /// measurements corrected).
    xm: [f64; NSUB],
    /// The gain `C = P Fᵀ Pm⁻¹`; `None` where `Pm` has no inverse.
    gain: Option<SubMat>,
}

impl Epoch {
    /// A step's length (m) and walking heading (rad) at the scale and heading of `x`, the state
    /// after it (smoothed or not).
    fn step_at(&self, x: &StateVec) -> Option<(f64, f64)> {
        match self.op {
            Op::Step { length_m, heading_att_rad } => Some((x[SCALE] * length_m, wrap_pi(heading_att_rad + x[HEADING]))),
            Op::Time { .. } => None,
        }
    }

    /// The backward pass's model here: the prediction from the state and the gain.
    fn sub_model(&self, s: &FusedSettings) -> SubModel {
        let (xm, f, q) = match self.op {
            Op::Time { dt_s } => time_model(s, &self.x, dt_s),
            Op::Step { length_m, heading_att_rad } => {
                let (xm, f, q, _) = step_model(s, &self.x, length_m, heading_att_rad);
                (xm, f, q)
            }
        };
        let p = unpack(&self.p);
        let pm = f * p * f.transpose() + q;
        let sub = |m: &StateMat| SubMat::from_fn(|i, j| m[(SUB[i], SUB[j])]);
        let gain = pinv_sub(&sub(&pm)).map(|pmi| sub(&p) * sub(&f).transpose() * pmi);
        SubModel { xm: std::array::from_fn(|i| xm[SUB[i]]), gain }
    }

    /// The smoothed state here from the smoothed state `next` of the epoch after (the mean's
    /// backward step, on the states the position does not feed back into), with this epoch's
    /// model `m`.
    fn smooth_back(&self, m: &SubModel, next: &StateVec) -> StateVec {
        let Some(c) = m.gain else { return self.x };
        let diff = nalgebra::SVector::<f64, NSUB>::from_fn(|i, _| {
            let d = next[SUB[i]] - m.xm[i];
            if SUB[i] == HEADING || SUB[i] == AXIS {
                wrap_pi(d)
            } else {
                d
            }
        });
        let corr = c * diff;
        let mut out = self.x;
        for (i, &k) in SUB.iter().enumerate() {
            out[k] += corr[i];
        }
        out[HEADING] = wrap_pi(out[HEADING]);
        out[AXIS] = wrap_pi(out[AXIS]);
        if out.iter().all(|v| v.is_finite()) {
            out
        } else {
            self.x
        }
    }
}

fn pack(p: &StateMat) -> [f64; PACKED] {
    let mut out = [0.0; PACKED];
    let mut n = 0;
    for i in 0..NS {
        for j in i..NS {
            out[n] = p[(i, j)];
            n += 1;
        }
    }
    out
}

fn unpack(v: &[f64; PACKED]) -> StateMat {
    let mut p = StateMat::zeros();
    let mut n = 0;
    for i in 0..NS {
        for j in i..NS {
            p[(i, j)] = v[n];
            p[(j, i)] = v[n];
            n += 1;
        }
    }
    p
}

/// The Moore-Penrose inverse, singular values below `1e-12` of the largest dropped (states not
/// yet in use have no variance).
macro_rules! pinv {
    ($name:ident, $n:expr) => {
        fn $name(m: &SMatrix<f64, $n, $n>) -> Option<SMatrix<f64, $n, $n>> {
            let svd = m.svd(true, true);
            let max = svd.singular_values.max();
            if !max.is_finite() || max <= 0.0 {
                return None;
            }
            svd.pseudo_inverse(max * 1e-12).ok()
        }
    };
}
pinv!(pinv_full, NS);
pinv!(pinv_sub, NSUB);

/// One step of the smoothed walk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SmoothedStep {
    /// Time of the step, s.
    pub t_s: f64,
    /// Its length at the smoothed scale, m.
    pub length_m: f64,
    /// Its smoothed walking heading, rad (counter-clockwise from east).
    pub heading_rad: f64,
    /// The smoothed position covariance after it.
    pub covariance: PositionCovariance,
}

/// The filter's epochs kept for smoothing (a preallocated ring; nothing grows), and the trail:
/// the steps that fell out of the ring as last smoothed ([`Trail`]).
#[derive(Debug, Clone)]
pub(super) struct History {
    epochs: VecDeque<Epoch>,
    capacity: usize,
    dropped: u64,
    /// The trail: its fixed part and the ring's steps as last smoothed.
    pub(super) trail: Trail,
}

impl History {
    /// Room for `capacity` epochs (0: nothing is kept) and a trail of `trail_capacity` points.
    pub(super) fn new(capacity: usize, trail_capacity: usize) -> Self {
        Self { epochs: VecDeque::with_capacity(capacity), capacity, dropped: 0, trail: Trail::new(if capacity == 0 { 0 } else { trail_capacity }, capacity) }
    }

    /// Keeps the posterior `x`, `p` from before the prediction `op` at `t_s`. An epoch that
    /// falls out of the ring leaves its step on the trail's fixed part, as the trail last showed
    /// it (as the filter took it if the trail was never drawn since).
    pub(super) fn record(&mut self, t_s: f64, op: Op, x: &StateVec, p: &StateMat) {
        if self.capacity == 0 {
            return;
        }
        if self.epochs.len() >= self.capacity {
            if let Some(old) = self.epochs.pop_front() {
                if let Some((length_m, heading_rad)) = old.shown.or_else(|| old.step_at(&old.x)) {
                    self.trail.freeze(old.t_s, length_m, heading_rad);
                }
            }
            self.dropped += 1;
        }
        self.epochs.push_back(Epoch { t_s, op, x: *x, p: pack(p), sub: None, shown: None });
    }

    /// The backward pass of the mean from the filter's current state `x_now`: `visit(i, t_s,
    /// length_m, heading_rad)` for every step kept (ring index `i`), newest first, at its
    /// smoothed scale and heading. No allocation; an epoch whose model is kept costs one 6×6
    /// product.
    fn smooth_mean(&self, s: &FusedSettings, x_now: &StateVec, mut visit: impl FnMut(usize, f64, f64, f64)) {
        let mut xs = *x_now;
        for (i, e) in self.epochs.iter().enumerate().rev() {
            if let Some((length_m, heading_rad)) = e.step_at(&xs) {
                visit(i, e.t_s, length_m, heading_rad);
            }
            let m = e.sub.unwrap_or_else(|| e.sub_model(s));
            xs = e.smooth_back(&m, &xs);
        }
    }

    /// The trail brought up to the filter's current state `x_now`: every step in the ring
    /// smoothed again and dead-reckoned on from the trail's fixed part, its pinned point (if
    /// any) put on `reference_m`, the filter's reference point. Cost: one pass over the ring
    /// (at most `smoother_epochs`), whatever the walk's length, and the backward model (a 6×6
    /// pseudo-inverse) of each epoch recorded since the last call, kept; no allocation.
    pub(super) fn update_trail(&mut self, s: &FusedSettings, x_now: &StateVec, reference_m: (f64, f64)) {
        if self.capacity == 0 {
            return;
        }
        // The epochs recorded since the last call are the newest without a model.
        for e in self.epochs.iter_mut().rev().take_while(|e| e.sub.is_none()) {
            e.sub = Some(e.sub_model(s));
        }
        let mut steps = std::mem::take(&mut self.trail.scratch);
        steps.clear();
        self.smooth_mean(s, x_now, |i, t_s, l, h| steps.push((i, t_s, l, h)));
        for &(i, _, l, h) in &steps {
            self.epochs[i].shown = Some((l, h));
        }
        self.trail.redraw(steps.iter().rev().map(|&(_, t, l, h)| (t, l, h)));
        self.trail.scratch = steps;
        self.trail.place(reference_m);
    }

    /// The navigation frame turned by `angle` (the first absolute heading): what was kept turns
    /// with it.
    pub(super) fn turn(&mut self, angle: f64) {
        if angle == 0.0 || !angle.is_finite() {
            return;
        }
        let r = frame_turn(angle);
        let (c, s) = (angle.cos(), angle.sin());
        for e in self.epochs.iter_mut() {
            e.x[HEADING] = wrap_pi(e.x[HEADING] + angle);
            e.x[AXIS] = wrap_pi(e.x[AXIS] + angle);
            let (x, y) = (e.x[POS_E], e.x[POS_N]);
            (e.x[POS_E], e.x[POS_N]) = (c * x - s * y, s * x + c * y);
            e.p = pack(&(r * unpack(&e.p) * r.transpose()));
            // The sub-state's covariance and gain do not involve the position: unchanged.
            if let Some(m) = e.sub.as_mut() {
                for (i, &k) in SUB.iter().enumerate() {
                    if k == HEADING || k == AXIS {
                        m.xm[i] = wrap_pi(m.xm[i] + angle);
                    }
                }
            }
            if let Some((l, h)) = e.shown {
                e.shown = Some((l, wrap_pi(h + angle)));
            }
        }
    }

    /// The backward pass from the filter's current posterior `x_now`, `p_now`: every step kept,
    /// in time order, with its smoothed heading, length and position covariance. Allocates (one
    /// entry per step); not a per-sample call.
    pub(super) fn smooth(&self, s: &FusedSettings, x_now: &StateVec, p_now: &StateMat) -> (Vec<SmoothedStep>, Gains) {
        let mut out = Vec::with_capacity(self.epochs.iter().filter(|e| matches!(e.op, Op::Step { .. })).count());
        // The mean (newest first), then the covariance on the full state.
        let nan = PositionCovariance { t_s: f64::NAN, ee_m2: f64::NAN, en_m2: f64::NAN, nn_m2: f64::NAN };
        self.smooth_mean(s, x_now, |_, t_s, length_m, heading_rad| out.push(SmoothedStep { t_s, length_m, heading_rad, covariance: nan }));
        let first_s = if self.dropped > 0 { self.epochs.front().map_or(f64::INFINITY, |e| e.t_s) } else { f64::NEG_INFINITY };
        let mut gains = Gains { epochs: Vec::with_capacity(self.epochs.len()), p_final: *p_now, first_s };
        let mut ps = *p_now;
        let mut steps = out.iter_mut();
        for e in self.epochs.iter().rev() {
            let p = unpack(&e.p);
            let (f, q) = match e.op {
                Op::Time { dt_s } => {
                    let (_, f, q) = time_model(s, &e.x, dt_s);
                    (f, q)
                }
                Op::Step { length_m, heading_att_rad } => {
                    if let Some(st) = steps.next() {
                        st.covariance = PositionCovariance::of(e.t_s, &ps);
                    }
                    let (_, f, q, _) = step_model(s, &e.x, length_m, heading_att_rad);
                    (f, q)
                }
            };
            let pm = f * p * f.transpose() + q;
            let mut gain = StateMat::zeros();
            if let Some(pmi) = pinv_full(&pm) {
                let c = p * f.transpose() * pmi;
                let next = p + c * (ps - pm) * c.transpose();
                let next = (next + next.transpose()) * 0.5;
                if (0..NS).all(|i| next[(i, i)] >= 0.0 && next[(i, i)].is_finite()) {
                    (ps, gain) = (next, c);
                } else {
                    ps = p;
                }
            } else {
                ps = p;
            }
            gains.epochs.push(GainEpoch { t_s: e.t_s, step: matches!(e.op, Op::Step { .. }), gain, ps });
        }
        out.reverse();
        gains.epochs.reverse();
        (out, gains)
    }
}

/// One epoch of the backward pass: the smoother's gain `C` (the smoothed state here is the
/// filter's plus `C` times the next epoch's correction) and the smoothed covariance.
#[derive(Debug, Clone, Copy)]
struct GainEpoch {
    t_s: f64,
    step: bool,
    gain: StateMat,
    ps: StateMat,
}

/// What the backward pass needs to give the covariance between two times of the smoothed walk.
#[derive(Debug, Clone)]
pub(super) struct Gains {
    epochs: Vec<GainEpoch>,
    p_final: StateMat,
    /// The first epoch kept, s, when older ones fell out of the ring (else −∞).
    first_s: f64,
}

impl Gains {
    /// The epoch whose state holds the position at `t_s`: the one before the first step after
    /// it (the position moves only at steps), or the end.
    fn state_index(&self, t_s: f64) -> usize {
        self.epochs.iter().position(|e| e.step && e.t_s > t_s).unwrap_or(self.epochs.len())
    }

    fn ps(&self, i: usize) -> &StateMat {
        self.epochs.get(i).map_or(&self.p_final, |e| &e.ps)
    }

    /// The covariance of the smoothed position at `t_s` relative to the smoothed position at
    /// `t0_s`: `P(t) + P(t₀) − 2 Cov(p(t₀), p(t))`, the cross-covariance from the gains
    /// (`Cov(x_a, x_b) = C_a ⋯ C_{b−1} P_b`). `None` when both are the same state or the result
    /// is not positive definite.
    pub(super) fn relative_covariance(&self, t0_s: f64, t_s: f64) -> Option<PositionCovariance> {
        if !(t0_s >= self.first_s && t_s >= self.first_s) {
            return None;
        }
        let (i0, i1) = (self.state_index(t0_s), self.state_index(t_s));
        let (a, b) = (i0.min(i1), i0.max(i1));
        if a == b {
            return None;
        }
        let mut r = SMatrix::<f64, 2, NS>::zeros();
        r[(0, POS_E)] = 1.0;
        r[(1, POS_N)] = 1.0;
        for e in &self.epochs[a..b] {
            r *= e.gain;
        }
        let pb = self.ps(b);
        let x = r * pb.fixed_view::<NS, 2>(0, POS_E);
        let pa = self.ps(a).fixed_view::<2, 2>(POS_E, POS_E).into_owned();
        let rel = pa + pb.fixed_view::<2, 2>(POS_E, POS_E) - x - x.transpose();
        let ok = rel[(0, 0)] > 0.0 && rel[(1, 1)] > 0.0 && rel.determinant() > 0.0 && rel.iter().all(|v| v.is_finite());
        ok.then(|| PositionCovariance { t_s, ee_m2: rel[(0, 0)], en_m2: 0.5 * (rel[(0, 1)] + rel[(1, 0)]), nn_m2: rel[(1, 1)] })
    }
}
