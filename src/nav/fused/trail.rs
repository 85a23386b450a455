//! The trail: the walk as everything so far tells it, what a page draws behind the walker (the
//! dot is the filter's current position).
//!
//! Two parts. The steps still in the smoother's ring are smoothed again at each redraw (one
//! pass of the mean over the ring, [`super::smoother::History::update_trail`]); a step that
//! falls out of the ring keeps the length and heading the trail last showed for it, dead
//! reckoned onto the fixed part. So a redraw costs one pass over at most `smoother_epochs`
//! epochs however long the walk, and the fixed part is a [`Trajectory`] of bounded capacity
//! (its older part decimated). What the whole walk shares turns and rescales both parts, as it
//! does the filter's path.

use crate::position::{Trajectory, TrajectoryPoint};

/// The trail's two parts ([`TrailView`] reads them).
#[derive(Debug, Clone)]
pub(super) struct Trail {
    /// The start and the steps that fell out of the ring, dead-reckoned.
    frozen: Trajectory,
    /// The ring's steps as last smoothed, dead-reckoned on from the fixed part's end.
    recent: Trajectory,
    /// The most points of the recent part: the ring's epochs.
    room: usize,
    /// The backward pass's steps (ring index, t, length, heading), newest first; preallocated.
    pub(super) scratch: Vec<(usize, f64, f64, f64)>,
    /// The time of the point pinned to the reference ([`super::FusedNav::mark_reference`]), s.
    pin_t_s: Option<f64>,
    /// What the trail is moved by so that the pinned point is where the page put it, m.
    offset_m: (f64, f64),
}

impl Trail {
    /// A fixed part of `capacity` points, room for a ring of `ring` epochs.
    pub(super) fn new(capacity: usize, ring: usize) -> Self {
        Self { frozen: Trajectory::with_capacity(capacity), recent: Trajectory::with_capacity(ring), room: ring, scratch: Vec::with_capacity(ring), pin_t_s: None, offset_m: (0.0, 0.0) }
    }

    /// The trail's point at `t_s` is the reference point from now on (a page put the walk
    /// there): the trail is drawn through it, as the filter's path is.
    pub(super) fn pin(&mut self, t_s: f64) {
        self.pin_t_s = t_s.is_finite().then_some(t_s);
    }

    /// Moves the trail so that its pinned point (if any) is at `reference_m`, m.
    pub(super) fn place(&mut self, reference_m: (f64, f64)) {
        self.offset_m = (0.0, 0.0);
        let Some(t) = self.pin_t_s else { return };
        if let Some((x, y)) = self.view().position_at(t) {
            let d = (reference_m.0 - x, reference_m.1 - y);
            if d.0.is_finite() && d.1.is_finite() {
                self.offset_m = d;
            }
        }
    }

    /// Where the walk starts (once).
    pub(super) fn start(&mut self, t_s: f64, (x_m, y_m): (f64, f64)) {
        if self.frozen.is_empty() {
            self.frozen.push(TrajectoryPoint { t_s, x_m, y_m });
        }
    }

    fn end(&self) -> (f64, f64) {
        self.frozen.points().last().map_or((0.0, 0.0), |p| (p.x_m, p.y_m))
    }

    /// A step that fell out of the ring: `length_m` along `heading_rad` from the fixed part's end.
    pub(super) fn freeze(&mut self, t_s: f64, length_m: f64, heading_rad: f64) {
        let (x, y) = self.end();
        let (x_m, y_m) = (x + length_m * heading_rad.cos(), y + length_m * heading_rad.sin());
        if x_m.is_finite() && y_m.is_finite() {
            self.frozen.push(TrajectoryPoint { t_s, x_m, y_m });
        }
    }

    /// The ring's steps `(t_s, length_m, heading_rad)`, oldest first, as the trail's recent part.
    pub(super) fn redraw(&mut self, steps: impl Iterator<Item = (f64, f64, f64)>) {
        self.recent.clear();
        let (mut x, mut y) = self.end();
        for (t_s, l, h) in steps.take(self.room) {
            let (nx, ny) = (x + l * h.cos(), y + l * h.sin());
            if nx.is_finite() && ny.is_finite() {
                (x, y) = (nx, ny);
            }
            self.recent.push(TrajectoryPoint { t_s, x_m: x, y_m: y });
        }
    }

    /// Both parts turned by `angle` (rad, counter-clockwise) about `c`.
    pub(super) fn turn(&mut self, angle: f64, c: (f64, f64)) {
        self.frozen.rotate_about(angle, c);
        self.recent.rotate_about(angle, c);
    }

    /// Both parts redrawn at `factor` times their scale about `c` (the start).
    pub(super) fn rescale(&mut self, factor: f64, c: (f64, f64)) {
        self.frozen.scale_about(factor, c);
        self.recent.scale_about(factor, c);
    }

    /// The fixed part.
    pub(super) fn frozen(&self) -> &Trajectory {
        &self.frozen
    }

    /// The trail as last redrawn.
    pub(super) fn view(&self) -> TrailView<'_> {
        TrailView { frozen: &self.frozen, recent: Some(&self.recent), offset_m: self.offset_m }
    }
}

/// The trail as drawn ([`super::FusedNav::trail`]): the walk as everything so far tells it, one
/// point per step (the start first), in the navigation frame, m.
#[derive(Debug, Clone, Copy)]
pub struct TrailView<'a> {
    frozen: &'a Trajectory,
    recent: Option<&'a Trajectory>,
    offset_m: (f64, f64),
}

impl<'a> TrailView<'a> {
    /// A trail that is only `trajectory` (a method without a smoother: what it drew).
    pub fn of(trajectory: &'a Trajectory) -> Self {
        Self { frozen: trajectory, recent: None, offset_m: (0.0, 0.0) }
    }

    /// The points in time order.
    pub fn points(&self) -> impl Iterator<Item = TrajectoryPoint> + 'a {
        let (dx, dy) = self.offset_m;
        self.frozen.points().chain(self.recent.into_iter().flat_map(|r| r.points())).map(move |p| TrajectoryPoint { t_s: p.t_s, x_m: p.x_m + dx, y_m: p.y_m + dy })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.frozen.len() + self.recent.map_or(0, |r| r.len())
    }

    /// Whether the trail has no point yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Points in the part that no longer changes but for what the whole walk shares (the start
    /// and the steps older than the smoother's ring).
    pub fn fixed_len(&self) -> usize {
        self.frozen.len()
    }

    /// Position at `t_s`, linearly interpolated between points, clamped to the ends (as
    /// [`Trajectory::position_at`]).
    pub fn position_at(&self, t_s: f64) -> Option<(f64, f64)> {
        let (dx, dy) = self.offset_m;
        let (last, first) = (self.frozen.points().last(), self.recent.and_then(|r| r.points().next()));
        let p = match (last, first, self.recent) {
            // Between the fixed part's end and the recent part's start.
            (Some(a), Some(b), _) if t_s > a.t_s && t_s < b.t_s => {
                let u = (t_s - a.t_s) / (b.t_s - a.t_s);
                Some((a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m)))
            }
            (_, Some(b), Some(recent)) if last.is_none() || t_s >= b.t_s => recent.position_at(t_s),
            _ => self.frozen.position_at(t_s),
        };
        p.map(|(x, y)| (x + dx, y + dy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_trail_dead_reckons_its_recent_part_from_its_fixed_part() {
        let mut t = Trail::new(16, 8);
        t.start(0.0, (1.0, 0.0));
        t.freeze(1.0, 1.0, 0.0);
        t.redraw([(2.0, 1.0, std::f64::consts::FRAC_PI_2), (3.0, 2.0, 0.0)].into_iter());
        let pts: Vec<(f64, f64)> = t.view().points().map(|p| (p.x_m, p.y_m)).collect();
        let want = [(1.0, 0.0), (2.0, 0.0), (2.0, 1.0), (4.0, 1.0)];
        assert_eq!(pts.len(), 4);
        for (a, b) in pts.iter().zip(want) {
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12, "{a:?} against {b:?}");
        }
        let v = t.view();
        assert_eq!(v.fixed_len(), 2);
        assert_eq!(v.position_at(1.5), Some((2.0, 0.5)));
        assert_eq!(v.position_at(2.5), Some((3.0, 1.0)));
        assert_eq!(v.position_at(-1.0), Some((1.0, 0.0)));
        assert_eq!(v.position_at(9.0), Some((4.0, 1.0)));
        // A redraw replaces the recent part; turning and rescaling move both parts.
        t.redraw([(2.0, 1.0, 0.0)].into_iter());
        assert_eq!(t.view().len(), 3);
        t.turn(std::f64::consts::PI, (1.0, 0.0));
        t.rescale(2.0, (1.0, 0.0));
        let last = t.view().points().last().unwrap();
        assert!((last.x_m + 3.0).abs() < 1e-9 && last.y_m.abs() < 1e-9, "{last:?}");
        // Pinned: the trail moves so that its point at the pinned time is the reference.
        t.pin(1.0);
        t.place((10.0, 10.0));
        assert_eq!(t.view().position_at(1.0), Some((10.0, 10.0)));
        let first = t.view().points().next().unwrap();
        assert!((first.x_m - 12.0).abs() < 1e-9 && (first.y_m - 10.0).abs() < 1e-9, "{first:?}");
    }

    #[test]
    fn the_recent_part_never_outgrows_its_room() {
        let mut t = Trail::new(8, 2);
        t.start(0.0, (0.0, 0.0));
        t.redraw((0..10).map(|i| (f64::from(i), 1.0, 0.0)));
        assert_eq!(t.view().len(), 3);
        t.freeze(1.0, f64::NAN, 0.0);
        assert_eq!(t.frozen().len(), 1, "a step that is not finite is not frozen");
    }
}
