//! The plan's axes as an aid: walkers walk straight along corridors, and a mall's or an
//! office's corridors run along a few wall directions. When the motion model's last steps
//! form a straight run, each particle is weighed by how near its walking heading (the run's
//! heading plus its own offset) lies to one of the plan's four axes: the floor's
//! ([`crate::map::FloorPlan::dominant_azimuth_deg`]), or with
//! [`ParticleSettings::axis_radius_m`] the part of the plan the walker is in
//! ([`crate::map::axes::LocalAxes`]). This measures the heading offset, which the walls alone
//! measure only at turns and in narrow corridors.

use super::cloud::Cloud;
use super::config::{ParticleSettings, AXIS_RUN_MAX_STEPS, AXIS_RUN_TOLERANCE_DEG, AXIS_SD_DEG, LOCAL_AXES_CELL_M};
use crate::map::axes::LocalAxes;
use crate::map::FloorPlan;
use crate::heading::straight::StraightRun;
use std::f64::consts::FRAC_PI_2;

/// The straight runs the axes weigh at: [`crate::heading::straight::StraightRun`]'s, each
/// reported once (the next one [`Self::steps`] steps later at the earliest), so that a long
/// straight walk weighs once per run's length, not at every step.
#[derive(Debug, Clone)]
pub struct AxisRuns {
    /// Steps in a run, 2 to [`AXIS_RUN_MAX_STEPS`] (0: off).
    steps: usize,
    run: StraightRun,
    /// Steps since the last run was reported.
    since_run: usize,
}

impl AxisRuns {
    /// Runs of `steps` steps (0: never a run).
    pub fn new(steps: u32) -> Self {
        Self { steps: steps.min(AXIS_RUN_MAX_STEPS) as usize, run: StraightRun::default(), since_run: 0 }
    }

    /// Forgets the headings (a new start).
    pub fn clear(&mut self) {
        self.run.clear();
        self.since_run = 0;
    }

    /// Takes the next step's heading (rad); the run's mean heading when the last `steps`
    /// headings all lie within [`AXIS_RUN_TOLERANCE_DEG`] of it and no run was reported in
    /// them. A heading that is not finite breaks the run.
    pub fn push(&mut self, heading_rad: f64) -> Option<f64> {
        if self.steps < 2 {
            return None;
        }
        self.since_run += 1;
        let mean = self.run.push(heading_rad, self.steps, AXIS_RUN_TOLERANCE_DEG.to_radians()).filter(|_| self.since_run >= self.steps)?;
        self.since_run = 0;
        Some(mean)
    }
}

/// The plan's axes the straight runs are weighed against, built once per plan.
#[derive(Debug, Clone)]
pub enum PlanAxes {
    /// None: the runs are off ([`ParticleSettings::axis_run_steps`] 0), or the plan has no
    /// direction that stands out.
    None,
    /// The floor's dominant axis, rad counter-clockwise from the plan's east, modulo 90°.
    Floor(f64),
    /// Each part's own ([`ParticleSettings::axis_radius_m`]).
    Local(Box<LocalAxes>),
}

impl PlanAxes {
    /// The axes `p` asks for on `plan`.
    pub fn of(plan: &FloorPlan, p: &ParticleSettings) -> Self {
        if p.axis_run_steps == 0 {
            Self::None
        } else if p.axis_radius_m > 0.0 {
            Self::Local(Box::new(LocalAxes::new(plan, LOCAL_AXES_CELL_M, p.axis_radius_m)))
        } else {
            axis_rad(plan.dominant_azimuth_deg()).map_or(Self::None, Self::Floor)
        }
    }

    /// The axis at `at` (m), rad counter-clockwise from the plan's east, modulo 90°.
    pub fn at(&self, at: (f64, f64)) -> Option<f64> {
        match self {
            Self::None => None,
            Self::Floor(a) => Some(*a),
            Self::Local(l) => axis_rad(l.azimuth_deg_at(at.0, at.1)),
        }
    }
}

/// The plan's axis as an angle counter-clockwise from the plan's east, rad, modulo 90°, from
/// its dominant azimuth (degrees clockwise from north).
pub fn axis_rad(dominant_azimuth_deg: Option<f64>) -> Option<f64> {
    dominant_azimuth_deg.filter(|a| a.is_finite()).map(|az| (-az).to_radians().rem_euclid(FRAC_PI_2))
}

/// Multiplies each particle's weight by `floor + (1 − floor)·exp(−d²/2σ²)`, `d` the angle from
/// its walking heading (`run_heading_rad` plus its offset) to the nearest axis (`axis_rad`
/// modulo 90°), σ [`AXIS_SD_DEG`], and normalises (the weights are left as they were if the
/// sum is not positive).
pub fn weigh(cloud: &mut Cloud, run_heading_rad: f64, axis_rad: f64, floor: f64) {
    let sd = AXIS_SD_DEG.to_radians();
    let mut sum = 0.0;
    for i in 0..cloud.len() {
        let d = (run_heading_rad + cloud.offset[i] - axis_rad).rem_euclid(FRAC_PI_2);
        let d = d.min(FRAC_PI_2 - d);
        cloud.w[i] *= floor + (1.0 - floor) * (-0.5 * (d / sd).powi(2)).exp();
        sum += cloud.w[i];
    }
    if sum > 0.0 && sum.is_finite() {
        for w in &mut cloud.w {
            *w /= sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{PlanDiagnostics, Polygon};

    #[test]
    fn a_run_is_straight_steps_reported_once_per_run() {
        let mut r = AxisRuns::new(6);
        let h = |k: usize| 0.3 + 0.01 * ((k % 3) as f64 - 1.0);
        let runs: Vec<usize> = (0..20).filter(|&k| r.push(h(k)).is_some()).collect();
        // Steps 6, 12 and 18 end a run (indices 5, 11, 17).
        assert_eq!(runs, vec![5, 11, 17]);
        // A turn breaks it; six straight steps after it make one again.
        let mut r = AxisRuns::new(6);
        for k in 0..5 {
            assert!(r.push(h(k)).is_none());
        }
        assert!(r.push(0.3 + 10f64.to_radians()).is_none());
        for k in 0..5 {
            assert!(r.push(1.0).is_none(), "step {k}");
        }
        let mean = r.push(1.0).unwrap();
        assert!((mean - 1.0).abs() < 1e-12);
        // Off, and not a number.
        let mut off = AxisRuns::new(0);
        assert!((0..40).all(|_| off.push(0.0).is_none()));
        let mut r = AxisRuns::new(3);
        assert!([0.0, f64::NAN, 0.0, 0.0].iter().all(|&h| r.push(h).is_none()));
        assert!(r.push(0.0).is_some());
    }

    #[test]
    fn particles_along_an_axis_keep_their_weight_and_the_others_lose_it() {
        // The plan's azimuth 78° (clockwise from north): axes at 12° and 102° from east.
        let axis = axis_rad(Some(78.0)).unwrap();
        assert!((axis.to_degrees() - 12.0).abs() < 1e-9);
        assert_eq!(axis_rad(None), None);
        assert_eq!(axis_rad(Some(f64::NAN)), None);
        let mut c = Cloud::new(4, 1);
        c.w.fill(0.25);
        // Offsets putting a run at 0° on the axis, across it (+90°), 45° off and 8° off.
        for (o, deg) in c.offset.iter_mut().zip([12.0, 102.0, 57.0, 20.0]) {
            *o = f64::to_radians(deg);
        }
        weigh(&mut c, 0.0, axis, 0.1);
        let f = [1.0, 1.0, 0.1 + 0.9 * (-0.5 * (45.0f64 / 8.0).powi(2)).exp(), 0.1 + 0.9 * (-0.5f64).exp()];
        let total: f64 = f.iter().sum();
        for (w, f) in c.w.iter().zip(f) {
            assert!((w - f / total).abs() < 1e-12, "{w} against {}", f / total);
        }
    }

    #[test]
    fn each_part_s_own_axes_are_read_where_the_walker_is() {
        // An L of two corridors, one along east and one turned 30°: with a radius the axis read
        // in each is its own; without one, the floor's; with the runs off, none.
        let rect = |x0: f64, y0: f64, x1: f64, y1: f64| vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
        let (s, k) = 30f64.to_radians().sin_cos();
        let turned = |r: Vec<(f64, f64)>| r.into_iter().map(|(x, y)| (300.0 + k * x - s * y, s * x + k * y)).collect::<Vec<_>>();
        let walkable = vec![Polygon { outer: rect(0.0, 0.0, 300.0, 10.0), holes: vec![] }, Polygon { outer: turned(rect(0.0, 0.0, 100.0, 10.0)), holes: vec![] }];
        let plan = FloorPlan::new(walkable, vec![], None, PlanDiagnostics::default()).unwrap();
        let local = PlanAxes::of(&plan, &ParticleSettings { axis_radius_m: 8.0, ..ParticleSettings::default() });
        let deg = |a: Option<f64>| a.map(f64::to_degrees);
        let east = deg(local.at((100.0, 5.0))).unwrap();
        assert!(east.min(90.0 - east) < 1.0, "{east}");
        let p = (300.0 + k * 60.0 - s * 5.0, s * 60.0 + k * 5.0);
        assert!((deg(local.at(p)).unwrap() - 30.0).abs() < 1.0);
        assert_eq!(local.at((f64::NAN, 0.0)), None);
        // The floor's: the longer corridor's direction, everywhere.
        let floor = PlanAxes::of(&plan, &ParticleSettings::default());
        let a = deg(floor.at(p)).unwrap();
        assert!(a.min(90.0 - a) < 1.0, "{a}");
        assert_eq!(PlanAxes::of(&plan, &ParticleSettings { axis_run_steps: 0, ..ParticleSettings::default() }).at((100.0, 5.0)), None);
    }
}
