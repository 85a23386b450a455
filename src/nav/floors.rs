//! The floor stage beside every navigation method ([`crate::floor`]): a barometer's samples go
//! to the altimeter and the floor tracker, the method's steps tell the tracker whether a change
//! was taken on stairs. Until a barometer sample comes (a web page never has one), the
//! accelerometer's lift rides change the floor instead; stairs then go unseen.
use crate::floor::{Altimeter, AltimeterSettings, FloorChange, FloorSettings, FloorState, FloorTracker, LiftDetector, LiftDiagnostics, LiftSettings, PressureRejection, PressureRejections};
use crate::hygiene::Rejection;
use crate::sample::PressureSample;
use crate::settings::SettingsError;
use serde::Serialize;

/// The floor stage's state and counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FloorReport {
    /// The floor, the height above the start and its level (the start floor, and no height,
    /// without a barometer).
    #[serde(flatten)]
    pub state: FloorState,
    /// The last change, if any.
    pub last_change: Option<FloorChange>,
    /// Pressure samples taken.
    pub pressure_samples: u64,
    /// Pressure samples refused, by reason.
    pub rejections: PressureRejections,
    /// The accelerometer's lift rides (looked for until a pressure sample is taken).
    pub lift: LiftDiagnostics,
}

/// Altimeter and floor tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct Floors {
    altimeter: Altimeter,
    tracker: FloorTracker,
    lift: LiftDetector,
    last_change: Option<FloorChange>,
    taken: u64,
}

impl Floors {
    /// The stage with `altimeter`, `floors` and `lift` settings (checked).
    pub fn new(altimeter: AltimeterSettings, floors: FloorSettings, lift: LiftSettings) -> Result<Self, SettingsError> {
        Ok(Self { altimeter: Altimeter::new(altimeter)?, tracker: FloorTracker::new(floors)?, lift: LiftDetector::new(lift)?, last_change: None, taken: 0 })
    }

    /// Takes one accelerometer sample the method accepted (device frame, m/s²): the floors a
    /// lift ride crossed, when one just ended. Ignored once a barometer sample has been taken
    /// (its height is the better one).
    pub fn accel(&mut self, t_s: f64, accel_mps2: [f64; 3]) -> Option<FloorChange> {
        if self.taken > 0 {
            return None;
        }
        let ride = self.lift.update(t_s, accel_mps2)?;
        let change = self.tracker.ride(ride.end_s, ride.dz_m);
        if change.is_some() {
            self.last_change = change;
        }
        change
    }

    /// Takes one barometer sample: the storey crossed, if one was; a refused sample is counted
    /// and changes nothing else.
    pub fn pressure(&mut self, p: &PressureSample) -> Result<Option<FloorChange>, Rejection> {
        let h = self.altimeter.update(p.t_s, p.pressure_hpa).map_err(|e| match e {
            PressureRejection::NonFinite => Rejection::NonFinite,
            PressureRejection::TimeBackwards => Rejection::TimeBackwards,
            PressureRejection::OutOfRange | PressureRejection::Jump => Rejection::Magnitude,
        })?;
        if self.taken == 0 {
            // The barometer's heights are relative to where it started: the current floor's
            // level (not the start's, when lift rides moved the floor before it came).
            self.tracker.rebase();
        }
        self.taken += 1;
        let change = h.height_m.and_then(|height| self.tracker.update(h.t_s, height));
        if change.is_some() {
            self.last_change = change;
        }
        Ok(change)
    }

    /// A step of the method.
    pub fn step(&mut self) {
        self.tracker.step();
    }

    /// Sets the floor (the caller knows it), keeping the height.
    pub fn set_floor(&mut self, floor: i32) {
        self.tracker.set_floor(floor);
    }

    /// The floor and the height (what [`Self::report`] embeds, without the counts).
    pub fn state(&self) -> FloorState {
        self.tracker.state()
    }

    /// The floor, the height and the counts.
    pub fn report(&self) -> FloorReport {
        FloorReport {
            state: self.state(),
            last_change: self.last_change,
            pressure_samples: self.taken,
            rejections: self.altimeter.rejections(),
            lift: self.lift.diagnostics(),
        }
    }
}

impl Default for Floors {
    fn default() -> Self {
        // The defaults satisfy every rule (their own tests), so this cannot fail.
        Self::new(AltimeterSettings::default(), FloorSettings::default(), LiftSettings::default()).expect("default floor settings are valid")
    }
}

#[cfg(test)]
mod tests {
    use crate::floor::FloorChangeKind;
    use crate::nav::{NavEvent, NavSettings, Navigate, Navigator};
    use crate::synthetic::{generate, Climb, SyntheticSettings, SyntheticWalk};

    /// `w` through a navigator of `settings`: the navigator after it, and its floor changes.
    fn floor_changes(settings: &NavSettings, w: &SyntheticWalk) -> (Navigator, Vec<crate::floor::FloorChange>) {
        let mut nav = Navigator::new(settings).unwrap();
        let mut changes = Vec::new();
        for x in &w.recording.samples {
            if let Ok(Some(NavEvent::FloorChange(c))) = nav.push(x) {
                changes.push(c);
            }
        }
        (nav, changes)
    }

    /// The synthetic walk with a barometer, a lift ride up two storeys while standing before the
    /// walk, and a flight of stairs down one storey while walking: three changes, of their kinds,
    /// each climb's last within 5 s of its end; the steps counted as without them.
    #[test]
    fn a_lift_ride_and_a_flight_of_stairs() {
        let climbs = vec![
            Climb { t_s: 5.0, duration_s: 10.0, dz_m: 7.0, lift: true },
            Climb { t_s: 30.0, duration_s: 12.0, dz_m: -3.5, lift: false },
        ];
        let s = SyntheticSettings { still_before_s: 20.0, climbs: climbs.clone(), barometer_noise_hpa: Some(0.03), ..SyntheticSettings::default() };
        let w = generate(&s);
        for settings in [NavSettings::default(), NavSettings::Handheld(Default::default())] {
            let (nav, changes) = floor_changes(&settings, &w);
            let got: Vec<(i32, i32, FloorChangeKind)> = changes.iter().map(|c| (c.from, c.to, c.kind)).collect();
            assert_eq!(got, vec![(0, 1, FloorChangeKind::Lift), (1, 2, FloorChangeKind::Lift), (2, 1, FloorChangeKind::Stairs)], "{changes:?}");
            // Each climb's last storey is crossed within 5 s of the climb's end (the first of the
            // lift's two in the middle of the ride), none before its climb began.
            for (c, climb) in changes.iter().zip([&climbs[0], &climbs[0], &climbs[1]]) {
                assert!(c.t_s > climb.t_s, "a change at {} s before its climb at {} s", c.t_s, climb.t_s);
            }
            for (c, climb) in [(&changes[1], &climbs[0]), (&changes[2], &climbs[1])] {
                let end = climb.t_s + climb.duration_s;
                assert!((c.t_s - end).abs() <= 5.0, "a change at {} s, the climb ends at {end} s", c.t_s);
            }
            let r = nav.floors();
            assert_eq!((r.state.floor, r.state.changes), (1, 3));
            assert!((r.state.height_m.unwrap() - 3.5).abs() < 0.5, "{r:?}");
            assert!(nav.state().steps.abs_diff(w.true_steps) <= 2, "{} steps of {}", nav.state().steps, w.true_steps);
        }
    }

    /// The same without a barometer (a web page): the lift ride from the accelerometer, up two
    /// storeys at once when it stops; the flight of stairs unseen (`docs/floors.md`).
    #[test]
    fn without_a_barometer_the_lift_ride_from_the_accelerometer() {
        let climbs = vec![
            Climb { t_s: 20.0, duration_s: 10.0, dz_m: 7.0, lift: true },
            Climb { t_s: 50.0, duration_s: 12.0, dz_m: -3.5, lift: false },
        ];
        let s = SyntheticSettings { still_before_s: 40.0, climbs: climbs.clone(), barometer_noise_hpa: None, ..SyntheticSettings::default() };
        let w = generate(&s);
        for settings in [NavSettings::default(), NavSettings::Handheld(Default::default())] {
            let (nav, changes) = floor_changes(&settings, &w);
            let got: Vec<(i32, i32, FloorChangeKind)> = changes.iter().map(|c| (c.from, c.to, c.kind)).collect();
            assert_eq!(got, vec![(0, 2, FloorChangeKind::Lift)], "{changes:?}");
            let end = climbs[0].t_s + climbs[0].duration_s;
            assert!(changes[0].t_s > climbs[0].t_s && changes[0].t_s <= end + 2.0, "{changes:?}");
            let r = nav.floors();
            assert_eq!((r.state.floor, r.state.changes, r.lift.rides, r.pressure_samples), (2, 2, 1, 0), "{r:?}");
        }
    }

    /// A barometer that starts after a lift ride: its first heights are the current floor's
    /// level, not the start's (no change back to the start floor).
    #[test]
    fn a_barometer_that_starts_after_a_lift_ride_keeps_the_floor() {
        use crate::sample::{PressureSample, Sample};
        let s = SyntheticSettings { still_before_s: 40.0, climbs: vec![Climb { t_s: 20.0, duration_s: 10.0, dz_m: 7.0, lift: true }], barometer_noise_hpa: None, ..SyntheticSettings::default() };
        let w = generate(&s);
        let mut nav = Navigator::new(&NavSettings::Handheld(Default::default())).unwrap();
        for x in &w.recording.samples {
            let _ = nav.push(x);
        }
        assert_eq!(nav.floors().state.floor, 2);
        let t_end = w.recording.samples.last().unwrap().t_s();
        for k in 1..=100 {
            let p = Sample::Pressure(PressureSample { t_s: t_end + 0.1 * f64::from(k), pressure_hpa: 1000.0 });
            assert!(!matches!(nav.push(&p), Ok(Some(NavEvent::FloorChange(_)))), "a change at pressure sample {k}");
        }
        assert_eq!(nav.floors().state.floor, 2);
    }

    /// Plans per floor: the map-aided walk goes on on the new floor's plan at the change (the
    /// ride above, without a barometer), and `set_floor` puts it back; `state()` says the floor.
    #[test]
    fn a_floor_change_swaps_the_plan_under_the_walk() {
        use crate::map::{geojson::ReadSettings, FloorPlan};
        use crate::nav::{MapSettings, MapStart, StartHeading};
        use std::sync::Arc;
        let s = SyntheticSettings { still_before_s: 40.0, climbs: vec![Climb { t_s: 20.0, duration_s: 10.0, dz_m: 7.0, lift: true }], ..SyntheticSettings::default() };
        let w = generate(&s);
        let read = || Arc::new(FloorPlan::from_geojson(&crate::synthetic::default_walk_plan_geojson(), &ReadSettings::default()).unwrap());
        let (ground, second) = (read(), read());
        let mut nav = Navigator::with_map(&NavSettings::Map(MapSettings::default()), None, ground.clone()).unwrap();
        assert!(nav.set_floor_plan(0, ground.clone()) && nav.set_floor_plan(2, second.clone()));
        let (x_m, y_m) = ground.position_of(&w.recording.landmarks()[0].position).unwrap();
        nav.map_mut().unwrap().start(MapStart { x_m, y_m, heading: StartHeading::Unknown }).unwrap();
        let mut change = None;
        for x in &w.recording.samples {
            if let Ok(Some(NavEvent::FloorChange(c))) = nav.push(x) {
                change = Some(c);
                assert!(Arc::ptr_eq(nav.map().unwrap().plan(), &second), "the plan did not follow the floor");
            }
            if change.is_none() {
                assert!(Arc::ptr_eq(nav.map().unwrap().plan(), &ground));
            }
        }
        assert_eq!(change.map(|c| (c.from, c.to)), Some((0, 2)));
        assert_eq!(nav.state().floor, 2);
        assert_eq!(nav.state().height_m, Some(6.0));
        nav.set_floor(0);
        assert!(Arc::ptr_eq(nav.map().unwrap().plan(), &ground));
        assert_eq!(nav.floor_plans().collect::<Vec<_>>(), vec![0, 2]);
        // Beyond the bound, refused and not kept.
        for f in 3..Navigator::MAX_FLOOR_PLANS as i32 + 1 {
            assert!(nav.set_floor_plan(f, ground.clone()));
        }
        assert!(!nav.set_floor_plan(-1, ground));
        assert_eq!(nav.floor_plans().count(), Navigator::MAX_FLOOR_PLANS);
    }
}
