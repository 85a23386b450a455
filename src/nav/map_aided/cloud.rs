//! The particle cloud: position (m), heading offset (rad) and step-length scale per particle,
//! moved step by step and weighed by the plan.
//!
//! Struct of arrays, sized once; a step costs O(particles) and allocates nothing.

use super::config::ParticleSettings;
use crate::map::FloorPlan;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

/// What one step did to the cloud.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepOutcome {
    /// Particles whose step crossed a wall.
    pub crossed: usize,
    /// Particles that ended the step off walkable ground.
    pub off_plan: usize,
    /// Whether the cloud was resampled after the step.
    pub resampled: bool,
    /// Whether every particle was refused by the plan (crossed or off walkable ground).
    pub all_refused: bool,
    /// Whether the weights had to be reset (their sum was zero or not finite).
    pub reset: bool,
}

/// A step's two lengths, m: the motion model's own, and the one from a learned speed (the same
/// where there is none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLengths {
    /// The motion model's own step length, m.
    pub own_m: f64,
    /// The step length from the learned speed, m.
    pub speed_m: f64,
    /// A turn of every particle's step off the motion model's heading, rad (the learned
    /// model's walking direction off the phone's axis, a share of it; 0 without one).
    pub turn_rad: f64,
}

impl StepLengths {
    /// One length for every particle.
    pub fn one(length_m: f64) -> Self {
        Self { own_m: length_m, speed_m: length_m, turn_rad: 0.0 }
    }
}

/// The particles.
#[derive(Debug, Clone)]
pub struct Cloud {
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) offset: Vec<f64>,
    pub(super) scale: Vec<f64>,
    /// Whether the particle takes the second of a step's two lengths ([`StepLengths::speed_m`]).
    pub(super) on_speed: Vec<bool>,
    pub(super) w: Vec<f64>,
    /// Index, for each particle, of the particle it descends from in the last stored step.
    pub(super) origin: Vec<u32>,
    scratch: Vec<f64>,
    scratch_idx: Vec<u32>,
    /// The 64 × 64 weight grid of [`Self::mode_mean`], kept (no allocation per step).
    grid: Vec<f64>,
    rng: rand_pcg::Pcg64,
}

impl Cloud {
    /// `n` particles, all at the origin (placed by [`Self::start`]).
    pub fn new(n: usize, seed: u64) -> Self {
        let n = n.max(1);
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            offset: vec![0.0; n],
            scale: vec![1.0; n],
            on_speed: vec![false; n],
            w: vec![1.0 / n as f64; n],
            origin: (0..n as u32).collect(),
            scratch: vec![0.0; n],
            scratch_idx: vec![0; n],
            grid: vec![0.0; 64 * 64],
            rng: rand_pcg::Pcg64::seed_from_u64(seed),
        }
    }

    /// Particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    fn normal(&mut self) -> f64 {
        self.rng.sample::<f64, _>(StandardNormal)
    }

    /// Places the cloud around (`x_m`, `y_m`) (σ `radius_m`, on walkable ground where the plan
    /// has it within 3σ), heading offsets about `offset_rad` (σ `offset_sd_rad`; uniform when
    /// that is infinite) and scales about 1 (σ `scale_sd`); the first `speed_share` of the
    /// particles take a step's second length ([`StepLengths::speed_m`]).
    #[allow(clippy::too_many_arguments)]
    pub fn start(&mut self, plan: &FloorPlan, (x_m, y_m): (f64, f64), radius_m: f64, offset_rad: f64, offset_sd_rad: f64, scale_sd: f64, speed_share: f64) {
        let n = self.len();
        for i in 0..n {
            self.on_speed[i] = (i as f64) < speed_share * n as f64;
            let mut p = (x_m, y_m);
            for _ in 0..8 {
                let q = (x_m + radius_m * self.normal(), y_m + radius_m * self.normal());
                if plan.is_walkable(q.0, q.1) && !plan.crosses_wall((x_m, y_m), q) {
                    p = q;
                    break;
                }
            }
            self.x[i] = p.0;
            self.y[i] = p.1;
            self.offset[i] = if offset_sd_rad.is_finite() {
                offset_rad + offset_sd_rad * self.normal()
            } else {
                self.rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)
            };
            self.scale[i] = (1.0 + scale_sd * self.normal()).clamp(0.5, 1.5);
            self.w[i] = 1.0 / n as f64;
            self.origin[i] = i as u32;
        }
    }

    /// Draws every particle's heading offset anew about `offset_rad` (σ `sd_rad`).
    pub fn set_offsets(&mut self, offset_rad: f64, sd_rad: f64) {
        for i in 0..self.len() {
            self.offset[i] = offset_rad + sd_rad * self.normal();
        }
    }

    /// Turns every particle's heading offset by `delta_rad` (the motion model's frame turned).
    pub fn turn_offsets(&mut self, delta_rad: f64) {
        for o in &mut self.offset {
            *o += delta_rad;
        }
    }

    /// One step of `lengths` (a particle on the speed takes [`StepLengths::speed_m`], the others
    /// [`StepLengths::own_m`]) along `heading_rad` (the motion model's), each particle's own
    /// offset and scale applied with noise, weighed by the plan; resampled when the effective
    /// number of particles falls below the threshold.
    pub fn step(&mut self, plan: &FloorPlan, lengths: StepLengths, heading_rad: f64, s: &ParticleSettings) -> StepOutcome {
        let n = self.len();
        let mut out = StepOutcome::default();
        let (sd_l, sd_h) = (s.length_noise, s.heading_noise_deg.to_radians());
        let (walk_o, walk_k) = (s.offset_walk_deg.to_radians(), s.scale_walk);
        let mut refused = 0;
        let heading_rad = heading_rad + lengths.turn_rad;
        for i in 0..n {
            let length_m = if self.on_speed[i] { lengths.speed_m } else { lengths.own_m };
            let l = length_m * self.scale[i] * (1.0 + sd_l * self.normal()).max(0.0);
            let h = heading_rad + self.offset[i] + sd_h * self.normal();
            let a = (self.x[i], self.y[i]);
            let (sin_h, cos_h) = h.sin_cos();
            let b = (a.0 + l * cos_h, a.1 + l * sin_h);
            let mut f = 1.0;
            if plan.crosses_wall(a, b) {
                out.crossed += 1;
                f *= s.wall_weight;
            }
            let off = !plan.is_walkable(b.0, b.1);
            if off {
                out.off_plan += 1;
                f *= s.off_plan_weight;
            }
            if f < 1.0 {
                refused += 1;
            }
            self.w[i] *= f;
            self.x[i] = b.0;
            self.y[i] = b.1;
            self.offset[i] += walk_o * self.normal();
            self.scale[i] = (self.scale[i] * (1.0 + walk_k * self.normal())).clamp(0.5, 1.5);
        }
        out.all_refused = refused == n;
        let sum: f64 = self.w.iter().sum();
        if sum > 0.0 && sum.is_finite() {
            for w in &mut self.w {
                *w /= sum;
            }
        } else {
            out.reset = true;
            self.w.fill(1.0 / n as f64);
        }
        if self.ess() < s.resample_below * n as f64 {
            self.resample();
            out.resampled = true;
        }
        out
    }

    /// The weight of the particles on the speed ([`StepLengths::speed_m`]), 0 to 1.
    pub fn speed_weight(&self) -> f64 {
        // A fold from +0 (an empty `sum` of floats is −0).
        self.w.iter().zip(&self.on_speed).filter(|(_, s)| **s).fold(0.0, |a, (w, _)| a + w)
    }

    /// Effective number of particles, 1/Σw².
    pub fn ess(&self) -> f64 {
        1.0 / self.w.iter().map(|w| w * w).sum::<f64>()
    }

    /// Systematic resampling (one uniform draw, N evenly spaced pointers).
    fn resample(&mut self) {
        let n = self.len();
        let u0: f64 = self.rng.gen_range(0.0..1.0) / n as f64;
        let (mut i, mut c) = (0usize, self.w[0]);
        for j in 0..n {
            let u = u0 + j as f64 / n as f64;
            while u > c && i + 1 < n {
                i += 1;
                c += self.w[i];
            }
            self.scratch_idx[j] = i as u32;
        }
        for v in [&mut self.x, &mut self.y, &mut self.offset, &mut self.scale] {
            for j in 0..n {
                self.scratch[j] = v[self.scratch_idx[j] as usize];
            }
            v.copy_from_slice(&self.scratch);
        }
        // The flags in place through the weights' buffer (refilled just below).
        for j in 0..n {
            self.w[j] = if self.on_speed[self.scratch_idx[j] as usize] { 1.0 } else { 0.0 };
        }
        for j in 0..n {
            self.on_speed[j] = self.w[j] > 0.5;
        }
        // The origins the same way, through the index buffer (each source read before it is
        // overwritten: the gather goes into `scratch_idx` itself).
        for j in 0..n {
            self.scratch_idx[j] = self.origin[self.scratch_idx[j] as usize];
        }
        std::mem::swap(&mut self.origin, &mut self.scratch_idx);
        self.w.fill(1.0 / n as f64);
    }

    /// Weighted mean position and its covariance (xx, xy, yy), m, m².
    pub fn mean_cov(&self) -> ((f64, f64), (f64, f64, f64)) {
        let (mut mx, mut my) = (0.0, 0.0);
        for i in 0..self.len() {
            mx += self.w[i] * self.x[i];
            my += self.w[i] * self.y[i];
        }
        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
        for i in 0..self.len() {
            let (dx, dy) = (self.x[i] - mx, self.y[i] - my);
            xx += self.w[i] * dx * dx;
            xy += self.w[i] * dx * dy;
            yy += self.w[i] * dy * dy;
        }
        ((mx, my), (xx, xy, yy))
    }

    /// The weighted mean of the heaviest part of the cloud: the particles in the 3 × 3 block of
    /// `cell_m` cells (on a 64 × 64 window about `centre`) that holds the most weight. For a cloud
    /// split by a wall, the side most of it is on, not a point between them.
    pub fn mode_mean(&mut self, centre: (f64, f64), cell_m: f64) -> (f64, f64) {
        const N: usize = 64;
        self.grid.fill(0.0);
        let cell = |v: f64, c: f64| ((v - c) / cell_m + N as f64 / 2.0).floor();
        for i in 0..self.len() {
            let (cx, cy) = (cell(self.x[i], centre.0), cell(self.y[i], centre.1));
            if (0.0..N as f64).contains(&cx) && (0.0..N as f64).contains(&cy) {
                self.grid[cy as usize * N + cx as usize] += self.w[i];
            }
        }
        let (mut best, mut at) = (-1.0, (N / 2, N / 2));
        for y in 1..N - 1 {
            for x in 1..N - 1 {
                let w: f64 = (y - 1..=y + 1).map(|yy| self.grid[yy * N + x - 1] + self.grid[yy * N + x] + self.grid[yy * N + x + 1]).sum();
                if w > best {
                    best = w;
                    at = (x, y);
                }
            }
        }
        let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
        for i in 0..self.len() {
            let (cx, cy) = (cell(self.x[i], centre.0), cell(self.y[i], centre.1));
            if (cx - at.0 as f64).abs() <= 1.0 && (cy - at.1 as f64).abs() <= 1.0 {
                sx += self.w[i] * self.x[i];
                sy += self.w[i] * self.y[i];
                sw += self.w[i];
            }
        }
        if sw > 0.0 { (sx / sw, sy / sw) } else { centre }
    }

    /// Weighted circular mean of the heading offsets, rad, and of the scales.
    pub fn mean_offset_scale(&self) -> (f64, f64) {
        let (mut c, mut s, mut k) = (0.0, 0.0, 0.0);
        for i in 0..self.len() {
            c += self.w[i] * self.offset[i].cos();
            s += self.w[i] * self.offset[i].sin();
            k += self.w[i] * self.scale[i];
        }
        (s.atan2(c), k)
    }

    /// Marks the current particles as the last stored step's (their own origins).
    pub fn reset_origins(&mut self) {
        for (i, o) in self.origin.iter_mut().enumerate() {
            *o = i as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heaviest_block_is_the_side_most_of_the_cloud_is_on() {
        // 60 % of the weight about (10, 0), 40 % about (0, 0): the mean is at (6, 0), between them.
        let mut c = Cloud::new(100, 1);
        for i in 0..100 {
            let (cx, w) = if i < 60 { (10.0, 0.6 / 60.0) } else { (0.0, 0.4 / 40.0) };
            c.x[i] = cx + (i % 5) as f64 * 0.1;
            c.y[i] = (i % 3) as f64 * 0.1;
            c.w[i] = w;
        }
        let ((mx, _), _) = c.mean_cov();
        assert!((mx - 6.1).abs() < 0.1, "mean {mx}");
        for cell_m in [1.0, 2.0] {
            let (x, y) = c.mode_mean((mx, 0.0), cell_m);
            assert!((x - 10.2).abs() < 0.05 && (y - 0.1).abs() < 0.05, "cells of {cell_m} m: ({x}, {y})");
        }
        // A block wide enough for both is the whole cloud's mean again.
        let (x, _) = c.mode_mean((mx, 0.0), 5.0);
        assert!((x - mx).abs() < 1e-9, "{x} against {mx}");
    }

    #[test]
    fn a_step_s_turn_turns_every_particle_s_step() {
        use crate::map::geojson::{read, Coordinates, ReadSettings};
        let text = crate::map::synthetic::corridor_plan_geojson(&[(0.0, 0.0), (12.0, 0.0)], 1.0, 0.5, 3.0);
        let plan = read(&text, &ReadSettings { coordinates: Coordinates::Metres, ..Default::default() }).unwrap();
        let s = ParticleSettings { heading_noise_deg: 0.0, length_noise: 0.0, offset_walk_deg: 0.0, scale_walk: 0.0, resample_below: 1e-9, ..ParticleSettings::default() };
        for turn_rad in [0.0, 0.3, -0.5] {
            let mut c = Cloud::new(50, 7);
            c.start(&plan, (2.0, 0.0), 0.1, 0.2, 1e-6, 1e-6, 0.5);
            let before: Vec<(f64, f64)> = (0..c.len()).map(|i| (c.x[i], c.y[i])).collect();
            c.step(&plan, StepLengths { own_m: 0.7, speed_m: 0.9, turn_rad }, 0.1, &s);
            for (i, (x0, y0)) in before.into_iter().enumerate() {
                let (dx, dy) = (c.x[i] - x0, c.y[i] - y0);
                // The motion model's 0.1 rad, the offset's 0.2 and the turn.
                assert!((dy.atan2(dx) - (0.3 + turn_rad)).abs() < 1e-4, "turn {turn_rad}: particle {i} stepped at {}", dy.atan2(dx));
                let l = if c.on_speed[i] { 0.9 } else { 0.7 };
                assert!((dx.hypot(dy) - l).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn the_walls_choose_between_the_two_step_lengths_and_resampling_keeps_each_particle_s() {
        use crate::map::geojson::{read, Coordinates, ReadSettings};
        // A corridor 12 m long, walked east from its west end in 15 steps: one length walks
        // 10.5 m (0.7 m steps), the other 19.5 m, through the end wall.
        let text = crate::map::synthetic::corridor_plan_geojson(&[(0.0, 0.0), (12.0, 0.0)], 1.0, 0.5, 3.0);
        let plan = read(&text, &ReadSettings { coordinates: Coordinates::Metres, ..Default::default() }).unwrap();
        // Resampled as soon as the walls weigh (each particle's flag must follow it).
        let s = ParticleSettings { heading_noise_deg: 1.0, offset_walk_deg: 0.0, resample_below: 0.9, ..ParticleSettings::default() };
        for (lengths, speed_wins) in [(StepLengths { own_m: 1.3, speed_m: 0.7, turn_rad: 0.0 }, true), (StepLengths { own_m: 0.7, speed_m: 1.3, turn_rad: 0.0 }, false)] {
            let mut c = Cloud::new(400, 3);
            c.start(&plan, (0.5, 0.0), 0.1, 0.0, 1f64.to_radians(), 0.02, 0.5);
            assert!((c.speed_weight() - 0.5).abs() < 1e-9, "{}", c.speed_weight());
            let mut resampled = false;
            for _ in 0..15 {
                resampled |= c.step(&plan, lengths, 0.0, &s).resampled;
            }
            assert!(resampled);
            let w = c.speed_weight();
            assert!(if speed_wins { w > 0.9 } else { w < 0.1 }, "{lengths:?}: the speed's weight {w}");
            // Each particle stands where its own length took it (±4σ of the step noise).
            for i in 0..c.len() {
                let l = if c.on_speed[i] { lengths.speed_m } else { lengths.own_m };
                if c.w[i] > 1e-3 && 15.0 * l < 11.0 {
                    assert!((c.x[i] - 0.5 - 15.0 * l * c.scale[i]).abs() < 4.0 * 0.1 * l * 15f64.sqrt() + 0.5, "particle {i} at {} for {l} m steps", c.x[i]);
                }
            }
        }
    }
}
