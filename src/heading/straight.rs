//! Straight runs of steps: the last `steps` walking headings agreeing within a tolerance of
//! their circular mean. The fused filter's drift elimination (`nav::fused::straight`) and the
//! map-aided method's plan axes (`nav::map_aided::axis`) both read the walk through it.

use super::wrap_pi;

/// Most steps a straight run can span.
pub const MAX_RUN_STEPS: usize = 32;

/// The last step headings, in a ring of a fixed size.
#[derive(Debug, Clone)]
pub struct StraightRun {
    recent: [f64; MAX_RUN_STEPS],
    /// Headings held (at most the run's steps).
    n: usize,
    /// Where the next heading goes.
    i: usize,
}

impl Default for StraightRun {
    fn default() -> Self {
        Self { recent: [0.0; MAX_RUN_STEPS], n: 0, i: 0 }
    }
}

impl StraightRun {
    /// Takes the step just taken, walking heading `heading_rad`, into a run of `steps` steps
    /// (2 to [`MAX_RUN_STEPS`]; the same on every call): the run's mean heading (rad) when the
    /// last `steps` headings all lie within `tolerance_rad` of it; `None` before that many, or
    /// where a heading is not finite.
    pub fn push(&mut self, heading_rad: f64, steps: usize, tolerance_rad: f64) -> Option<f64> {
        let steps = steps.clamp(1, MAX_RUN_STEPS);
        self.recent[self.i % steps] = heading_rad;
        self.i = (self.i % steps + 1) % steps;
        self.n = (self.n + 1).min(steps);
        if self.n < steps {
            return None;
        }
        let last = &self.recent[..steps];
        let (c, s) = last.iter().fold((0.0, 0.0), |(c, s), h| (c + h.cos(), s + h.sin()));
        let mean = s.atan2(c);
        let max_dev = last.iter().map(|h| wrap_pi(h - mean).abs()).fold(0.0, f64::max);
        (mean.is_finite() && max_dev <= tolerance_rad).then_some(mean)
    }

    /// The held headings turned by `angle` (rad): the navigation frame turned.
    pub fn turn(&mut self, angle: f64) {
        for h in &mut self.recent {
            *h = wrap_pi(*h + angle);
        }
    }

    /// Forgets the headings.
    pub fn clear(&mut self) {
        self.n = 0;
        self.i = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_is_the_last_steps_within_the_tolerance_of_their_mean() {
        let mut r = StraightRun::default();
        let tol = 4f64.to_radians();
        let h = |k: usize| 0.3 + 0.01 * ((k % 3) as f64 - 1.0);
        // Five steps are not a run of six; every step after is one.
        assert!((0..5).all(|k| r.push(h(k), 6, tol).is_none()));
        for k in 5..12 {
            assert!((r.push(h(k), 6, tol).unwrap() - 0.3).abs() < 0.01, "step {k}");
        }
        // A turn breaks it until it has left the run.
        assert!(r.push(0.3 + 10f64.to_radians(), 6, tol).is_none());
        assert!((0..5).all(|_| r.push(1.0, 6, tol).is_none()));
        assert!((r.push(1.0, 6, tol).unwrap() - 1.0).abs() < 1e-12);
        // Turning the frame turns the held headings.
        r.turn(0.5);
        assert!((r.push(1.5, 6, tol).unwrap() - 1.5).abs() < 1e-12);
        // Not a number breaks it; cleared, it starts again.
        assert!(r.push(f64::NAN, 6, tol).is_none());
        r.clear();
        assert!((0..5).all(|_| r.push(0.0, 6, tol).is_none()));
        assert_eq!(r.push(0.0, 6, tol), Some(0.0));
    }
}
