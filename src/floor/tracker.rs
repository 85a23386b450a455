//! The floor from the relative height: a floor change where the height leaves the current
//! floor's level by more than a share of a storey (hysteresis), each storey crossed one event;
//! the level follows the weather's slow drift while the walker stays on a floor.
//!
//! The kind of a change comes from the steps taken while the height moved: stairs with steps,
//! a lift (or an escalator) without.
use crate::settings::{check_range, SettingsError};
use serde::Serialize;

/// Settings of [`FloorTracker`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FloorSettings {
    /// Height of a storey, m, [1, 20]. Default 3.0: the lowest common floor-to-floor height
    /// (homes 2.7-3 m, offices, shops and museums 3.5-4.5 m). A change needs `change_share` of
    /// it, so taller storeys are crossed too, but a ride over several taller storeys counts
    /// more floors than it crossed: set it per building where known. The IPIN museum's
    /// storeys, by its barometer, are 2.4-2.9 m; on its four floor walks every value from 3.0 to
    /// 3.2 m put all 56 landmarks on their floor, 3.5 m 54 (`docs/floors.md`).
    pub storey_m: f64,
    /// Share of a storey the height must leave the current floor's level by for a change,
    /// [0.5, 0.95]. Default 0.6: past the midpoint, so that noise at the midpoint does not
    /// flip the floor back and forth.
    pub change_share: f64,
    /// Time constant of the height's low-pass, s, [0, 60]. Default 1: a barometer's noise
    /// (±0.3 m) against a storey climbed in 5-20 s.
    pub smoothing_s: f64,
    /// Time constant with which the floor's level follows the height while on it, s, [1,
    /// 100 000]. Default 120: the weather moves the height by a few metres over hours,
    /// ventilation by tenths of a metre over minutes.
    pub drift_s: f64,
    /// Share of a storey within which the height counts as on the floor's level (drift
    /// followed, a change ended), (0, 0.5). Default 0.25.
    pub level_share: f64,
    /// The floor at the start (the caller's, or the plan's level). Default 0.
    pub start_floor: i32,
}

impl Default for FloorSettings {
    fn default() -> Self {
        Self { storey_m: 3.0, change_share: 0.6, smoothing_s: 1.0, drift_s: 120.0, level_share: 0.25, start_floor: 0 }
    }
}

impl FloorSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_range("storey_m", self.storey_m, 1.0, 20.0, "must be in [1, 20] m")?;
        check_range("change_share", self.change_share, 0.5, 0.95, "must be in [0.5, 0.95]")?;
        check_range("smoothing_s", self.smoothing_s, 0.0, 60.0, "must be in [0, 60] s")?;
        check_range("drift_s", self.drift_s, 1.0, 100_000.0, "must be in [1, 100000] s")?;
        check_range("level_share", self.level_share, 1e-3, 0.499, "must be in (0, 0.5)")?;
        if !(-1000..=1000).contains(&self.start_floor) {
            return Err(SettingsError::new("start_floor", self.start_floor, "must be in [-1000, 1000]"));
        }
        Ok(())
    }
}

/// How the walker changed floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FloorChangeKind {
    /// Steps were taken while the height moved.
    Stairs,
    /// No step while the height moved: a lift or an escalator stood on.
    Lift,
}

/// One storey crossed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FloorChange {
    /// When the height crossed the change threshold, s.
    pub t_s: f64,
    /// The floor before.
    pub from: i32,
    /// The floor after: `from ± 1` from the barometer (one event per storey), `from ± n` for a
    /// lift ride the accelerometer saw (one event per ride, [`FloorTracker::ride`]).
    pub to: i32,
    /// Stairs or lift.
    pub kind: FloorChangeKind,
}

/// What the tracker knows now.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FloorState {
    /// The floor.
    pub floor: i32,
    /// Smoothed height above the start, m (`None` before the first height).
    pub height_m: Option<f64>,
    /// The current floor's level, m above the start.
    pub level_m: f64,
    /// 1σ of the height relative to the level, m: the barometer's noise and the drift not yet
    /// followed.
    pub height_sd_m: f64,
    /// Floor changes so far.
    pub changes: u64,
}

/// Height → floor, with hysteresis and drift following.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorTracker {
    settings: FloorSettings,
    floor: i32,
    level_m: f64,
    smoothed: Option<(f64, f64)>,
    /// Steps since the height last stood on a level, and when it left it.
    steps_off_level: u32,
    changes: u64,
    /// Running variance of the height about the level while on it, m².
    var_m2: f64,
}

impl FloorTracker {
    /// A tracker with `settings` (checked).
    pub fn new(settings: FloorSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, floor: settings.start_floor, level_m: 0.0, smoothed: None, steps_off_level: 0, changes: 0, var_m2: 0.09 })
    }

    /// A step was taken (it decides a change's kind).
    pub fn step(&mut self) {
        self.steps_off_level = self.steps_off_level.saturating_add(1);
    }

    /// Takes the height above the start at `t_s` (m, from [`super::baro::Altimeter`]); the
    /// storey crossed, if one was (non-finite inputs are ignored).
    pub fn update(&mut self, t_s: f64, height_m: f64) -> Option<FloorChange> {
        if !t_s.is_finite() || !height_m.is_finite() {
            return None;
        }
        let s = self.settings;
        let h = match self.smoothed {
            Some((t_last, h_last)) if t_s > t_last => {
                let a = if s.smoothing_s > 0.0 { 1.0 - (-(t_s - t_last) / s.smoothing_s).exp() } else { 1.0 };
                h_last + a * (height_m - h_last)
            }
            Some((_, h_last)) => h_last,
            None => height_m,
        };
        let dt = self.smoothed.map_or(0.0, |(t_last, _)| (t_s - t_last).max(0.0));
        self.smoothed = Some((t_s, h));
        let off = h - self.level_m;
        if off.abs() <= s.level_share * s.storey_m {
            // On the level: follow the drift, and forget the steps of a change that ended.
            let a = 1.0 - (-dt / s.drift_s).exp();
            self.level_m += a * off;
            self.var_m2 += a * (off * off - self.var_m2);
            self.steps_off_level = 0;
            return None;
        }
        if off.abs() < s.change_share * s.storey_m {
            return None;
        }
        // A storey crossed (up: the floor number grows).
        let up = off > 0.0;
        let from = self.floor;
        self.floor += if up { 1 } else { -1 };
        self.level_m += if up { s.storey_m } else { -s.storey_m };
        self.changes += 1;
        let kind = if self.steps_off_level >= 2 { FloorChangeKind::Stairs } else { FloorChangeKind::Lift };
        Some(FloorChange { t_s, from, to: self.floor, kind })
    }

    /// A lift ride of `dz_m` (m, positive up) seen by the accelerometer, ending at `t_s`: the
    /// storeys it crossed, counted as the barometer's height would (the first at
    /// `change_share` of a storey, each further one a storey on), as one change. The height
    /// then stands on the new floor's level: between floors a ride's height means nothing, and
    /// each ride's error is its own, not added to the next. Non-finite inputs are ignored.
    pub fn ride(&mut self, t_s: f64, dz_m: f64) -> Option<FloorChange> {
        if !t_s.is_finite() || !dz_m.is_finite() {
            return None;
        }
        let s = self.settings;
        let first = s.change_share * s.storey_m;
        let storeys = if dz_m.abs() < first { 0 } else { 1 + ((dz_m.abs() - first) / s.storey_m).floor().min(1000.0) as i32 };
        let from = self.floor;
        let step = if dz_m > 0.0 { storeys } else { -storeys };
        self.floor = (self.floor + step).clamp(-1000, 1000);
        self.level_m += f64::from(self.floor - from) * s.storey_m;
        self.smoothed = Some((t_s, self.level_m));
        self.steps_off_level = 0;
        if self.floor == from {
            return None;
        }
        self.changes += u64::from((self.floor - from).unsigned_abs());
        Some(FloorChange { t_s, from, to: self.floor, kind: FloorChangeKind::Lift })
    }

    /// Takes the next height as the current floor's level: for a height source that starts
    /// now (a barometer whose first samples come after lift rides moved the floor: its heights
    /// are relative to its own start, where the walker stood on this floor).
    pub fn rebase(&mut self) {
        self.level_m = 0.0;
        self.smoothed = None;
        self.steps_off_level = 0;
    }

    /// The floor, the height and its level.
    pub fn state(&self) -> FloorState {
        FloorState { floor: self.floor, height_m: self.smoothed.map(|(_, h)| h), level_m: self.level_m, height_sd_m: self.var_m2.sqrt(), changes: self.changes }
    }

    /// Sets the floor (the caller knows it), keeping the height's level.
    pub fn set_floor(&mut self, floor: i32) {
        self.floor = floor.clamp(-1000, 1000);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk of `segments` (duration s, height rate m/s, steps per second), height sampled at 10 Hz.
    fn run(t: &mut FloorTracker, segments: &[(f64, f64, f64)]) -> Vec<FloorChange> {
        let (mut time, mut h, mut out, mut step_acc) = (0.0, 0.0, Vec::new(), 0.0);
        for &(dur, rate, steps_hz) in segments {
            let n = (dur * 10.0) as usize;
            for _ in 0..n {
                time += 0.1;
                h += rate * 0.1;
                step_acc += steps_hz * 0.1;
                while step_acc >= 1.0 {
                    t.step();
                    step_acc -= 1.0;
                }
                out.extend(t.update(time, h));
            }
        }
        out
    }

    #[test]
    fn stairs_down_and_a_lift_up_are_one_event_per_storey() {
        let mut t = FloorTracker::new(FloorSettings::default()).unwrap();
        // Stand, walk down one storey of 3.2 m on stairs (16 s at 0.2 m/s, 1.6 steps/s), walk on,
        // then a lift up two storeys (6.4 m in 8 s, no step).
        let ev = run(&mut t, &[(10.0, 0.0, 1.8), (16.0, -0.2, 1.6), (20.0, 0.0, 1.8), (8.0, 0.8, 0.0), (10.0, 0.0, 0.0)]);
        let kinds: Vec<(i32, i32, FloorChangeKind)> = ev.iter().map(|e| (e.from, e.to, e.kind)).collect();
        assert_eq!(kinds, vec![(0, -1, FloorChangeKind::Stairs), (-1, 0, FloorChangeKind::Lift), (0, 1, FloorChangeKind::Lift)], "{ev:?}");
        assert_eq!(t.state().floor, 1);
    }

    #[test]
    fn a_ride_counts_its_storeys_as_the_barometer_would() {
        let mut t = FloorTracker::new(FloorSettings::default()).unwrap();
        // 3 m storeys: the first at 1.8 m, the second at 4.8 m.
        assert_eq!(t.ride(10.0, 1.7), None);
        let c = t.ride(30.0, -5.0).unwrap();
        assert_eq!((c.from, c.to, c.kind), (0, -2, FloorChangeKind::Lift));
        let c = t.ride(60.0, 2.0).unwrap();
        assert_eq!((c.from, c.to), (-2, -1));
        assert_eq!((t.state().floor, t.state().changes, t.state().height_m), (-1, 3, Some(-3.0)));
        assert_eq!(t.ride(f64::NAN, 9.0), None);
        assert_eq!(t.ride(70.0, f64::INFINITY), None);
    }

    #[test]
    fn noise_and_a_slow_drift_change_nothing() {
        let mut t = FloorTracker::new(FloorSettings::default()).unwrap();
        // 3 m of drift over an hour (weather), with ±1 m of 0.1 Hz wobble (ventilation).
        let mut h = 0.0;
        for k in 0..36_000 {
            let time = k as f64 * 0.1;
            h = 3.0 * time / 3600.0 + (0.6 * time).sin();
            assert!(t.update(time, h).is_none(), "a change at {time} s, height {h}");
        }
        assert_eq!(t.state().floor, 0);
        assert!((t.state().level_m - h).abs() < 1.5);
    }
}
