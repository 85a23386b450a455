//! Position by Rho-Theta dead reckoning in [`crate::NavFrame::Enu`]:
//! `x_{k+1} = x_k + SL_k·cos θ_k` (east), `y_{k+1} = y_k + SL_k·sin θ_k` (north),
//! θ counter-clockwise from east.
use serde::Serialize;

/// One point of a trajectory, ENU metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrajectoryPoint {
    /// Time, s.
    pub t_s: f64,
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
}

/// Rho-Theta position integrator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RhoTheta {
    x_m: f64,
    y_m: f64,
    distance_m: f64,
}

impl RhoTheta {
    /// Starts at `(x_m, y_m)`.
    pub fn new(x_m: f64, y_m: f64) -> Self {
        Self { x_m, y_m, distance_m: 0.0 }
    }
    /// Moves by one step of `length_m` along `heading_rad`. Non-finite or negative input is ignored
    /// and returns false.
    pub fn step(&mut self, length_m: f64, heading_rad: f64) -> bool {
        if !(length_m.is_finite() && heading_rad.is_finite() && length_m >= 0.0) {
            return false;
        }
        self.x_m += length_m * heading_rad.cos();
        self.y_m += length_m * heading_rad.sin();
        self.distance_m += length_m;
        true
    }
    /// Position `(east, north)`, m.
    pub fn position_m(&self) -> (f64, f64) {
        (self.x_m, self.y_m)
    }
    /// Distance walked, m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }
}

/// Trajectory with a capacity fixed at construction: when full, the oldest point is dropped
/// (and counted), so memory never grows during a session.
#[derive(Debug, Clone)]
pub struct Trajectory {
    points: std::collections::VecDeque<TrajectoryPoint>,
    capacity: usize,
    dropped: u64,
}

impl Trajectory {
    /// An empty trajectory holding at most `capacity` points (at least 2).
    pub fn with_capacity(capacity: usize) -> Self {
        let capacity = capacity.max(2);
        Self { points: std::collections::VecDeque::with_capacity(capacity), capacity, dropped: 0 }
    }
    /// Appends a point, dropping the oldest when full.
    pub fn push(&mut self, p: TrajectoryPoint) {
        if self.points.len() == self.capacity {
            self.points.pop_front();
            self.dropped += 1;
        }
        self.points.push_back(p);
    }
    /// Points, oldest first.
    pub fn points(&self) -> impl ExactSizeIterator<Item = &TrajectoryPoint> + DoubleEndedIterator + '_ {
        self.points.iter()
    }
    /// Number of points held.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
    /// Points dropped because the capacity was reached.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
    /// Turns every point by `angle_rad` (counter-clockwise) about the origin: a change of frame
    /// (e.g. when an absolute heading first becomes known). O(points), no allocation.
    pub fn rotate(&mut self, angle_rad: f64) {
        let (c, s) = (angle_rad.cos(), angle_rad.sin());
        for p in self.points.iter_mut() {
            (p.x_m, p.y_m) = (c * p.x_m - s * p.y_m, s * p.x_m + c * p.y_m);
        }
    }

    /// Position at `t_s`, linearly interpolated between points; clamped to the ends.
    pub fn position_at(&self, t_s: f64) -> Option<(f64, f64)> {
        let first = self.points.front()?;
        if t_s <= first.t_s || !t_s.is_finite() {
            return Some((first.x_m, first.y_m));
        }
        let i = self.points.partition_point(|p| p.t_s <= t_s);
        if i >= self.points.len() {
            let l = self.points.back()?;
            return Some((l.x_m, l.y_m));
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let u = if b.t_s > a.t_s { (t_s - a.t_s) / (b.t_s - a.t_s) } else { 1.0 };
        Some((a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn rho_theta_east_then_north() {
        let mut p = RhoTheta::new(0.0, 0.0);
        p.step(1.0, 0.0);
        p.step(2.0, std::f64::consts::FRAC_PI_2);
        let (x, y) = p.position_m();
        assert!((x - 1.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12);
        assert!(!p.step(f64::NAN, 0.0));
        assert_eq!(p.distance_m(), 3.0);
    }
    #[test]
    fn trajectory_is_bounded_and_interpolates() {
        let mut t = Trajectory::with_capacity(3);
        for k in 0..5 {
            t.push(TrajectoryPoint { t_s: k as f64, x_m: k as f64, y_m: 0.0 });
        }
        assert_eq!((t.len(), t.dropped()), (3, 2));
        assert_eq!(t.position_at(2.5), Some((2.5, 0.0)));
        assert_eq!(t.position_at(-1.0), Some((2.0, 0.0)));
        assert_eq!(t.position_at(99.0), Some((4.0, 0.0)));
    }
}
