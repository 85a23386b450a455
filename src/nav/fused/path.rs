//! The walk as drawn: the trajectory, each point's covariance (absolute and relative to the
//! reference point), turning and rescaling the walk so far when a correction is one the whole
//! walk shares, and the smoothed walk.

use std::collections::VecDeque;

use super::config::FusedSettings;
use super::layout::{PositionCovariance, StateMat, StateVec, POS_E, POS_N};
use super::predict::rotation;
use super::smoother::{Gains, History};
use crate::position::{Trajectory, TrajectoryPoint};
use nalgebra::{SMatrix, Vector2};

/// The fused filter's walk smoothed ([`super::FusedNav::smoothed`]).
#[derive(Debug, Clone)]
pub struct SmoothedPath {
    /// The path: the start and one point per step.
    pub trajectory: Trajectory,
    /// The smoothed position covariance at each point of [`Self::trajectory`], same order.
    pub covariances: Vec<PositionCovariance>,
    /// Steps smoothed.
    pub steps: usize,
    gains: Gains,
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

/// `p` turned by the rotation `r` about `c`.
pub(super) fn pivot(r: &SMatrix<f64, 2, 2>, c: (f64, f64), p: (f64, f64)) -> (f64, f64) {
    let v = r * Vector2::new(p.0 - c.0, p.1 - c.1);
    (c.0 + v.x, c.1 + v.y)
}

/// The trajectory, its covariances, where the walk started and how far it went.
#[derive(Debug, Clone)]
pub(super) struct Path {
    /// One point per step, and the start.
    pub(super) trajectory: Trajectory,
    /// Each point's covariance, absolute and relative to the reference point (NaN before one
    /// is marked).
    covariances: VecDeque<(PositionCovariance, PositionCovariance)>,
    capacity: usize,
    /// Where the walk started, in the navigation frame: the origin, moved by the walk's turns
    /// about a reference point. A scale correction redraws the walk about it.
    start_m: (f64, f64),
    /// Distance walked, m.
    pub(super) distance_m: f64,
}

impl Path {
    /// Room for `capacity` points (the trajectory's; at least 2 covariances).
    pub(super) fn new(capacity: usize) -> Self {
        Self { trajectory: Trajectory::with_capacity(capacity), covariances: VecDeque::with_capacity(capacity.max(2)), capacity: capacity.max(2), start_m: (0.0, 0.0), distance_m: 0.0 }
    }

    /// A point at `t_s` at the state's position, with its covariance (and the one relative to
    /// the reference point, when `reference`).
    pub(super) fn record_point(&mut self, t_s: f64, x: &StateVec, p: &StateMat, reference: bool) {
        let dropped = self.trajectory.dropped();
        self.trajectory.push(TrajectoryPoint { t_s, x_m: x[POS_E], y_m: x[POS_N] });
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
        let rel = if reference { PositionCovariance::relative(t_s, p) } else { nan };
        self.covariances.push_back((PositionCovariance::of(t_s, p), rel));
    }

    /// The position covariance at each point.
    pub(super) fn covariances(&self) -> impl ExactSizeIterator<Item = &PositionCovariance> + '_ {
        self.covariances.iter().map(|c| &c.0)
    }

    /// The position covariance at `t_s`, interpolated.
    pub(super) fn covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        interpolate_covariance(self.covariances.len(), |i| self.covariances[i].0, t_s)
    }

    /// The covariance relative to the reference point at `t_s`, interpolated; `None` before
    /// one was marked.
    pub(super) fn relative_covariance_at(&self, t_s: f64) -> Option<PositionCovariance> {
        let c = interpolate_covariance(self.covariances.len(), |i| self.covariances[i].1, t_s)?;
        (c.ee_m2.is_finite() && c.nn_m2.is_finite()).then_some(c)
    }

    /// What was drawn turned by `angle` about `c`: the start, the trajectory and its
    /// covariances.
    pub(super) fn turn(&mut self, angle: f64, c: (f64, f64)) {
        let r = rotation(angle);
        self.start_m = pivot(&r, c, self.start_m);
        self.trajectory.rotate_about(angle, c);
        for cov in self.covariances.iter_mut().flat_map(|c| [&mut c.0, &mut c.1]) {
            let m = r * SMatrix::<f64, 2, 2>::new(cov.ee_m2, cov.en_m2, cov.en_m2, cov.nn_m2) * r.transpose();
            (cov.ee_m2, cov.en_m2, cov.nn_m2) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        }
    }

    /// Where the walk started, in the navigation frame (m).
    pub(super) fn start(&self) -> (f64, f64) {
        self.start_m
    }

    /// The walk so far redrawn at `factor` times its scale, about the start (every point is a
    /// sum of steps from it).
    pub(super) fn rescale(&mut self, factor: f64) {
        self.trajectory.scale_about(factor, self.start_m);
        self.distance_m *= factor;
    }

    /// The walk smoothed from the filter's `history` and its current `x`, `p` (see
    /// [`super::FusedNav::smoothed`]).
    pub(super) fn smoothed(&self, s: &FusedSettings, history: &History, x: &StateVec, p: &StateMat) -> Option<SmoothedPath> {
        if s.smoother_epochs == 0 {
            return None;
        }
        let first = *self.trajectory.points().next()?;
        let (steps, gains) = history.smooth(s, x, p);
        let mut trajectory = Trajectory::with_capacity(self.trajectory.capacity());
        let mut covariances = Vec::with_capacity(steps.len() + 1);
        // The start and the steps that fell out of the ring: the trail's fixed part.
        let (mut x, mut y) = (first.x_m, first.y_m);
        if history.trail.frozen().is_empty() {
            trajectory.push(first);
            covariances.push(self.covariance_at(first.t_s).unwrap_or_default());
        }
        for p in history.trail.frozen().points() {
            trajectory.push(*p);
            covariances.push(self.covariance_at(p.t_s).unwrap_or_default());
            (x, y) = (p.x_m, p.y_m);
        }
        let from_s = history.trail.frozen().points().last().map_or(first.t_s, |p| p.t_s);
        for st in steps.iter().filter(|st| st.t_s > from_s) {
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
}

#[cfg(test)]
mod tests {
    use super::super::layout::initial_state;
    use super::*;

    fn cov(t_s: f64, v: f64) -> PositionCovariance {
        PositionCovariance { t_s, ee_m2: v, en_m2: 0.0, nn_m2: 2.0 * v }
    }

    #[test]
    fn covariances_interpolate_between_points() {
        let c = [cov(0.0, 0.0), cov(1.0, 1.0), cov(3.0, 5.0)];
        let at = |t| interpolate_covariance(3, |i| c[i], t).unwrap();
        assert_eq!(at(-1.0), c[0]);
        assert_eq!((at(2.0).ee_m2, at(2.0).nn_m2), (3.0, 6.0));
        assert_eq!(at(9.0), c[2]);
        assert!(interpolate_covariance(0, |i| c[i], 1.0).is_none());
    }

    #[test]
    fn the_walk_turns_and_rescales_about_its_start() {
        let mut path = Path::new(16);
        let (mut x, mut p) = (initial_state(), StateMat::identity());
        for i in 0..4 {
            x[POS_E] = i as f64;
            p[(POS_E, POS_E)] = 1.0 + i as f64;
            path.record_point(i as f64, &x, &p, false);
        }
        assert_eq!(path.covariances().len(), 4);
        assert!(path.relative_covariance_at(2.0).is_none());
        path.turn(std::f64::consts::FRAC_PI_2, (0.0, 0.0));
        let last = *path.trajectory.points().last().unwrap();
        assert!(last.x_m.abs() < 1e-12 && (last.y_m - 3.0).abs() < 1e-12);
        let c = path.covariance_at(3.0).unwrap();
        assert!((c.ee_m2 - 1.0).abs() < 1e-12 && (c.nn_m2 - 4.0).abs() < 1e-12);
        path.distance_m = 3.0;
        path.rescale(0.5);
        let last = *path.trajectory.points().last().unwrap();
        assert!((last.y_m - 1.5).abs() < 1e-12 && path.distance_m == 1.5);
        let r = rotation(1.0);
        let q = pivot(&r, (1.0, 1.0), (1.0, 1.0));
        assert_eq!(q, (1.0, 1.0));
    }
}
