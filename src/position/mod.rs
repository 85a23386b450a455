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
    /// Puts the position at `(x_m, y_m)` with `distance_m` walked: the walk redrawn (a
    /// non-finite value is ignored).
    pub fn move_to(&mut self, x_m: f64, y_m: f64, distance_m: f64) {
        if x_m.is_finite() && y_m.is_finite() && distance_m.is_finite() {
            (self.x_m, self.y_m, self.distance_m) = (x_m, y_m, distance_m);
        }
    }
}

/// Trajectory with a capacity fixed at construction, so memory never grows during a session.
///
/// When it is full, the older part is decimated by distance: its points are thinned to a
/// spacing that doubles at each pass (the first pass keeps points [`Self::FIRST_SPACING_M`]
/// apart), while the most recent quarter of the capacity keeps every point. The first point
/// and the shape of the whole walk stay, at a resolution that coarsens with the walk's length,
/// not with its age. A pass costs O(capacity) and frees at least a quarter of it, so the cost
/// per point is bounded; nothing is allocated after construction.
#[derive(Debug, Clone)]
pub struct Trajectory {
    points: std::collections::VecDeque<TrajectoryPoint>,
    capacity: usize,
    dropped: u64,
    spacing_m: f64,
    /// Leading points already thinned at `spacing_m` (left alone until the spacing doubles:
    /// thinned again at the same spacing, chords cut at corners would erode them).
    thinned: usize,
}

impl Trajectory {
    /// Spacing of the first decimation pass, m (about one step: a short walk loses nothing
    /// a map would show).
    pub const FIRST_SPACING_M: f64 = 0.5;

    /// An empty trajectory holding at most `capacity` points (at least 8).
    pub fn with_capacity(capacity: usize) -> Self {
        let capacity = capacity.max(8);
        Self { points: std::collections::VecDeque::with_capacity(capacity), capacity, dropped: 0, spacing_m: 0.0, thinned: 0 }
    }
    /// Removes every point, keeping the capacity (nothing is freed or allocated).
    pub fn clear(&mut self) {
        self.points.clear();
        (self.dropped, self.spacing_m, self.thinned) = (0, 0.0, 0);
    }
    /// Removes the points at `t_s` and after (nothing is freed).
    pub fn truncate_from(&mut self, t_s: f64) {
        while self.points.back().is_some_and(|p| p.t_s >= t_s) {
            self.points.pop_back();
        }
        self.thinned = self.thinned.min(self.points.len());
    }
    /// Appends a point; when full, the older part is decimated first.
    pub fn push(&mut self, p: TrajectoryPoint) {
        if self.points.len() == self.capacity {
            self.decimate();
        }
        self.points.push_back(p);
    }
    /// Thins the points older than the recent quarter until at most three quarters of the
    /// capacity are held: at the current spacing first (points that have aged into the old part
    /// since the last pass), doubling it while that is not enough.
    fn decimate(&mut self) {
        let recent = self.capacity / 4;
        let target = self.capacity - self.capacity / 4;
        if self.spacing_m == 0.0 {
            self.spacing_m = Self::FIRST_SPACING_M;
        }
        loop {
            let old = self.points.len() - recent;
            let (spacing, done) = (self.spacing_m, self.thinned.min(old - 1));
            let (mut i, mut walked, mut prev, mut kept) = (0usize, 0.0f64, None::<(f64, f64)>, 0usize);
            // By the distance walked along the path since the last kept point (a walk round and
            // round one room still thins evenly): the first point is kept, then each one a
            // spacing further along; the last old point is kept so that the parts join.
            self.points.retain(|p| {
                let k = i;
                i += 1;
                if k < done || k >= old - 1 {
                    if k == done.saturating_sub(1) {
                        prev = Some((p.x_m, p.y_m));
                    }
                    return true;
                }
                if let Some((x, y)) = prev {
                    walked += ((p.x_m - x).powi(2) + (p.y_m - y).powi(2)).sqrt();
                }
                prev = Some((p.x_m, p.y_m));
                // NaN (a non-finite point) compares false: dropped.
                let keep = k == 0 || walked >= spacing;
                if keep {
                    walked = 0.0;
                    kept += 1;
                }
                keep
            });
            self.thinned = done + kept;
            self.dropped += (old + recent - self.points.len()) as u64;
            if self.points.len() <= target {
                return;
            }
            self.spacing_m *= 2.0;
            self.thinned = 0;
            if !self.spacing_m.is_finite() {
                // Only non-finite or astronomically distant points could get here: drop the old
                // part's oldest half so that the pass always ends.
                let n = (self.points.len() - recent) / 2;
                self.points.drain(..n);
                self.dropped += n as u64;
                self.spacing_m = f64::MAX;
                return;
            }
        }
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
    /// The most points held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
    /// Points removed by decimation.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
    /// Spacing of the decimated (older) part, m; 0 until the first decimation.
    pub fn spacing_m(&self) -> f64 {
        self.spacing_m
    }
    /// Turns every point by `angle_rad` (counter-clockwise) about the origin: a change of frame
    /// (e.g. when an absolute heading first becomes known). O(points), no allocation.
    pub fn rotate(&mut self, angle_rad: f64) {
        self.rotate_about(angle_rad, (0.0, 0.0));
    }

    /// Rotates every point counter-clockwise by `angle_rad` about `center_m` (x, y), which stays
    /// where it is. O(points), no allocation.
    pub fn rotate_about(&mut self, angle_rad: f64, center_m: (f64, f64)) {
        let (c, s) = (angle_rad.cos(), angle_rad.sin());
        let (cx, cy) = center_m;
        for p in self.points.iter_mut() {
            let (dx, dy) = (p.x_m - cx, p.y_m - cy);
            (p.x_m, p.y_m) = (cx + c * dx - s * dy, cy + s * dx + c * dy);
        }
    }

    /// Scales every point about the origin by `factor`: the walk so far redrawn at a new
    /// step-length scale (each step's length times `factor`, when every point is a sum of steps
    /// from the origin). A factor that is not finite and positive is ignored. O(points), no
    /// allocation.
    pub fn scale(&mut self, factor: f64) {
        self.scale_about(factor, (0.0, 0.0));
    }

    /// Scales every point about `center_m` (x, y) by `factor` (ignored unless finite and
    /// positive). O(points), no allocation.
    pub fn scale_about(&mut self, factor: f64, center_m: (f64, f64)) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let (cx, cy) = center_m;
        for p in self.points.iter_mut() {
            (p.x_m, p.y_m) = (cx + factor * (p.x_m - cx), cy + factor * (p.y_m - cy));
        }
    }

    /// Position at `t_s`, linearly interpolated between points; clamped to the ends.
    pub fn position_at(&self, t_s: f64) -> Option<(f64, f64)> {
        let first = self.points.front()?;
        if t_s <= first.t_s || !t_s.is_finite() {
            return Some((first.x_m, first.y_m));
        }
        let i = self.points.partition_point(|p| p.t_s <= t_s);
        if i == 0 {
            // Only where a point's time is not a number (nothing orders it).
            return Some((first.x_m, first.y_m));
        }
        if i >= self.points.len() {
            let l = self.points.back()?;
            return Some((l.x_m, l.y_m));
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let u = if b.t_s > a.t_s { (t_s - a.t_s) / (b.t_s - a.t_s) } else { 1.0 };
        Some((a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m)))
    }
}

/// A pause in the samples: nothing was integrated from `from_t_s` to `to_t_s` (a backgrounded
/// tab, a sensor that stopped), so the walker may have moved meanwhile without the trajectory
/// showing it. Its position is the trajectory's at `from_t_s` ([`Trajectory::position_at`]), so
/// it follows the trajectory through changes of frame and decimation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrajectoryGap {
    /// Time of the last sample before the pause, s.
    pub from_t_s: f64,
    /// Time of the first sample after it, s.
    pub to_t_s: f64,
    /// East at the pause, m.
    pub x_m: f64,
    /// North at the pause, m.
    pub y_m: f64,
}

/// The pauses of a session, in time order, at most [`GapLog::CAPACITY`] (then the oldest is
/// dropped and counted): no allocation after construction.
#[derive(Debug, Clone)]
pub struct GapLog {
    gaps: std::collections::VecDeque<(f64, f64)>,
    dropped: u64,
    gap_s: f64,
    last_t_s: Option<f64>,
}

impl GapLog {
    /// The most pauses held.
    pub const CAPACITY: usize = 1024;
    /// Default pause that counts as a gap, s (sensors deliver 60-200 events a second; the
    /// browser's own hiccups stay well under a second).
    pub const DEFAULT_GAP_S: f64 = 1.0;

    /// An empty log; pauses longer than `gap_s` seconds are gaps.
    pub fn new(gap_s: f64) -> Self {
        Self { gaps: std::collections::VecDeque::with_capacity(Self::CAPACITY), dropped: 0, gap_s, last_t_s: None }
    }
    /// Changes the threshold for the pauses to come.
    pub fn set_gap_s(&mut self, gap_s: f64) {
        self.gap_s = gap_s;
    }
    /// Notes a sample used at `t_s`; records a gap when the pause since the last one was longer
    /// than the threshold. Earlier or non-finite times are ignored.
    pub fn observe(&mut self, t_s: f64) {
        if !t_s.is_finite() || self.last_t_s.is_some_and(|t0| t_s <= t0) {
            return;
        }
        if let Some(t0) = self.last_t_s.filter(|t0| t_s - t0 > self.gap_s) {
            if self.gaps.len() == Self::CAPACITY {
                self.gaps.pop_front();
                self.dropped += 1;
            }
            self.gaps.push_back((t0, t_s));
        }
        self.last_t_s = Some(t_s);
    }
    /// The gaps, with their positions on `trajectory`.
    pub fn gaps<'a>(&'a self, trajectory: &'a Trajectory) -> impl ExactSizeIterator<Item = TrajectoryGap> + 'a {
        self.gaps.iter().map(move |&(from_t_s, to_t_s)| {
            let (x_m, y_m) = trajectory.position_at(from_t_s).unwrap_or((0.0, 0.0));
            TrajectoryGap { from_t_s, to_t_s, x_m, y_m }
        })
    }
    /// Number of gaps held.
    pub fn len(&self) -> usize {
        self.gaps.len()
    }
    /// True when there was none.
    pub fn is_empty(&self) -> bool {
        self.gaps.is_empty()
    }
    /// Gaps dropped because the log was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
    /// Pause that counts as a gap, s.
    pub fn gap_s(&self) -> f64 {
        self.gap_s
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
    fn trajectory_interpolates_and_clamps() {
        let mut t = Trajectory::with_capacity(8);
        for k in 0..5 {
            t.push(TrajectoryPoint { t_s: k as f64, x_m: k as f64, y_m: 0.0 });
        }
        assert_eq!((t.len(), t.dropped()), (5, 0));
        assert_eq!(t.position_at(2.5), Some((2.5, 0.0)));
        assert_eq!(t.position_at(-1.0), Some((0.0, 0.0)));
        assert_eq!(t.position_at(99.0), Some((4.0, 0.0)));
    }

    /// A long walk into a small trajectory: bounded, the start and the recent part kept, the
    /// older part evenly spaced, and the path still where it was.
    #[test]
    fn a_full_trajectory_decimates_the_old_part_by_distance() {
        let cap = 1000;
        let mut t = Trajectory::with_capacity(cap);
        // 20,000 steps of 0.7 m around a 100 m by 50 m rectangle (a closed loop of 300 m).
        let at = |d: f64| {
            let d = d % 300.0;
            match d {
                d if d < 100.0 => (d, 0.0),
                d if d < 150.0 => (100.0, d - 100.0),
                d if d < 250.0 => (250.0 - d, 50.0),
                d => (0.0, 300.0 - d),
            }
        };
        let n = 20_000;
        for k in 0..n {
            let (x, y) = at(0.7 * k as f64);
            t.push(TrajectoryPoint { t_s: k as f64 * 0.55, x_m: x, y_m: y });
            assert!(t.len() <= cap);
        }
        assert_eq!(t.len() as u64 + t.dropped(), n as u64);
        let pts: Vec<_> = t.points().copied().collect();
        assert_eq!((pts[0].t_s, pts[0].x_m, pts[0].y_m), (0.0, 0.0, 0.0), "the start is kept");
        // The recent quarter at full resolution: the last 250 points are the last 250 pushed.
        for (j, p) in pts.iter().rev().take(cap / 4).enumerate() {
            assert_eq!(p.t_s, (n - 1 - j) as f64 * 0.55);
        }
        // Times still increase, and every kept point lies on the rectangle (nothing moved).
        assert!(pts.windows(2).all(|w| w[1].t_s > w[0].t_s));
        for p in &pts {
            let on_edge = p.y_m.abs() < 1e-9 || (p.y_m - 50.0).abs() < 1e-9 || p.x_m.abs() < 1e-9 || (p.x_m - 100.0).abs() < 1e-9;
            assert!(on_edge, "{p:?}");
        }
        // The old part covers some 13.8 km: at 16 m that is 860 points, over the 500 it may
        // keep; at 32 m, 430. The first half of the walk (7 km) was all in the old part at the
        // last pass: evenly spaced, one point per 32 m walked along the loop (a spacing along
        // the path, so a point every 32 m even where the loop brings the walk back).
        let s = t.spacing_m();
        assert_eq!(s, 32.0);
        let old = pts.iter().take_while(|p| p.t_s < 0.55 * (n as f64) * 0.5).count();
        assert!((7000.0 / s * 0.8..=7000.0 / s * 1.2).contains(&(old as f64)), "{old} points for the first 7 km");
        // Position lookups in the decimated part stay within a spacing of the truth.
        for k in (0..n / 2).step_by(997) {
            let (x, y) = t.position_at(k as f64 * 0.55).unwrap();
            let (tx, ty) = at(0.7 * k as f64);
            assert!(((x - tx).powi(2) + (y - ty).powi(2)).sqrt() <= 2.0 * s, "step {k}: {x},{y} vs {tx},{ty}");
        }
    }

    #[test]
    fn pauses_longer_than_the_threshold_are_gaps_at_the_trajectory_position() {
        let mut log = GapLog::new(1.0);
        let mut t = Trajectory::with_capacity(8);
        t.push(TrajectoryPoint { t_s: 0.0, x_m: 0.0, y_m: 0.0 });
        t.push(TrajectoryPoint { t_s: 2.0, x_m: 2.0, y_m: 0.0 });
        for ts in [0.0, 0.5, 1.5, f64::NAN, 1.0, 4.0, 4.9, 40.0] {
            log.observe(ts);
        }
        let gaps: Vec<_> = log.gaps(&t).collect();
        assert_eq!(gaps, vec![
            TrajectoryGap { from_t_s: 1.5, to_t_s: 4.0, x_m: 1.5, y_m: 0.0 },
            TrajectoryGap { from_t_s: 4.9, to_t_s: 40.0, x_m: 2.0, y_m: 0.0 },
        ]);
        for k in 0..2000 {
            log.observe(100.0 + 2.0 * k as f64);
        }
        assert_eq!((log.len(), log.dropped()), (GapLog::CAPACITY, 2002 - GapLog::CAPACITY as u64));
    }

    #[test]
    fn decimation_ends_on_points_that_never_move_or_are_not_finite() {
        for (x, y) in [(0.0, 0.0), (f64::NAN, 1.0), (f64::INFINITY, 0.0)] {
            let mut t = Trajectory::with_capacity(16);
            for k in 0..200 {
                t.push(TrajectoryPoint { t_s: k as f64, x_m: x, y_m: y });
                assert!(t.len() <= 16);
            }
            assert_eq!(t.len() as u64 + t.dropped(), 200);
        }
    }
}
