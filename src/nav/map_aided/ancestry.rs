//! The smoothed walk: every step's particle positions and parents, kept in a ring of a fixed
//! number of steps. The walk as the whole cloud now tells it is each step's positions along the
//! surviving particles' ancestry, weighed by the particles' current weights (a particle that
//! walked through a shop three steps ago has no descendants now). A step that drops out of the
//! ring is frozen at its smoothed position then.
//!
//! Memory: 12 bytes per particle and kept step, allocated once.

use super::cloud::Cloud;
use crate::position::{Trajectory, TrajectoryPoint};

/// The ring of stored steps.
#[derive(Debug, Clone)]
pub struct Ancestry {
    n: usize,
    cap: usize,
    /// Stored steps (≤ cap), the oldest at `head`.
    len: usize,
    head: usize,
    t_s: Vec<f64>,
    x: Vec<f32>,
    y: Vec<f32>,
    parent: Vec<u32>,
    /// Steps that dropped out of the ring, at their smoothed position when they did.
    frozen: Trajectory,
    /// Scratch: each current particle's index at the step being visited.
    idx: Vec<u32>,
    /// Scratch: the stored steps' smoothed positions, newest first.
    pts: Vec<TrajectoryPoint>,
}

impl Ancestry {
    /// A ring of `steps` steps of `n` particles; `frozen_capacity` points of frozen walk.
    pub fn new(n: usize, steps: usize, frozen_capacity: usize) -> Self {
        let cap = steps.max(2);
        Self {
            n,
            cap,
            len: 0,
            head: 0,
            t_s: vec![f64::NAN; cap],
            x: vec![0.0; n * cap],
            y: vec![0.0; n * cap],
            parent: vec![0; n * cap],
            frozen: Trajectory::with_capacity(frozen_capacity),
            idx: vec![0; n],
            pts: Vec::with_capacity(cap),
        }
    }

    /// Forgets every step.
    pub fn clear(&mut self) {
        self.len = 0;
        self.head = 0;
        self.frozen.clear();
    }

    fn slot(&self, k: usize) -> usize {
        (self.head + k) % self.cap
    }

    /// Stores the cloud's positions at `t_s` (with each particle's parent in the previous stored
    /// step) and marks the particles as their own origins. When the ring is full, the oldest step
    /// is frozen first.
    pub fn store(&mut self, t_s: f64, cloud: &mut Cloud) {
        if self.len == self.cap {
            if let Some(p) = self.smoothed_at(0, cloud) {
                self.frozen.push(p);
            }
            self.head = (self.head + 1) % self.cap;
            self.len -= 1;
        }
        let s = self.slot(self.len);
        self.t_s[s] = t_s;
        let base = s * self.n;
        for i in 0..self.n {
            self.x[base + i] = cloud.x[i] as f32;
            self.y[base + i] = cloud.y[i] as f32;
            self.parent[base + i] = cloud.origin[i];
        }
        self.len += 1;
        cloud.reset_origins();
    }

    /// The smoothed position of stored step `k` (0 the oldest): the ancestry followed down to
    /// it, positions summed only there.
    fn smoothed_at(&mut self, k: usize, cloud: &Cloud) -> Option<TrajectoryPoint> {
        if k >= self.len {
            return None;
        }
        for (j, v) in self.idx.iter_mut().enumerate() {
            *v = cloud.origin[j];
        }
        for kk in (k + 1..self.len).rev() {
            let base = self.slot(kk) * self.n;
            for v in &mut self.idx {
                *v = self.parent[base + *v as usize];
            }
        }
        Some(self.weighted_at(k, cloud))
    }

    /// Stored step `k`'s positions of the ancestors in `idx`, weighted by today's particles.
    fn weighted_at(&self, k: usize, cloud: &Cloud) -> TrajectoryPoint {
        let base = self.slot(k) * self.n;
        let (mut sx, mut sy) = (0.0f64, 0.0f64);
        for (j, &i) in self.idx.iter().enumerate() {
            sx += cloud.w[j] * f64::from(self.x[base + i as usize]);
            sy += cloud.w[j] * f64::from(self.y[base + i as usize]);
        }
        TrajectoryPoint { t_s: self.t_s[self.slot(k)], x_m: sx, y_m: sy }
    }

    /// Visits every stored step, newest first, with its smoothed position.
    fn visit(&mut self, cloud: &Cloud, mut f: impl FnMut(TrajectoryPoint)) {
        for (j, v) in self.idx.iter_mut().enumerate() {
            *v = cloud.origin[j];
        }
        for k in (0..self.len).rev() {
            f(self.weighted_at(k, cloud));
            let base = self.slot(k) * self.n;
            for v in &mut self.idx {
                *v = self.parent[base + *v as usize];
            }
        }
    }

    /// The smoothed walk: the frozen part, then every stored step, into `out` (cleared first).
    pub fn smoothed(&mut self, cloud: &Cloud, out: &mut Trajectory) {
        out.clear();
        for p in self.frozen.points() {
            out.push(*p);
        }
        let mut pts = std::mem::take(&mut self.pts);
        pts.clear();
        self.visit(cloud, |p| pts.push(p));
        for p in pts.iter().rev() {
            out.push(*p);
        }
        self.pts = pts;
    }
}
