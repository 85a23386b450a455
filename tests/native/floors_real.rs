//! Floors on real walks (`docs/floors.md`): the four IPIN walks that go between the ground
//! floor and the two basements, with the barometer and without it (the accelerometer's lift
//! rides), and every single-floor walk (the 40 IPIN walks, the 571 mall walks), which must
//! never change floor either way.
use crate::shared;
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{build_report, default_methods, evaluate_recording_scored, Method, Scoring};
use inertial_nav::floor::FloorChange;
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::nav::{NavEvent, Navigate, Navigator};
use inertial_nav::sample::Sample;

fn floor_walks(d: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(d.join("ipin2023-floors")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.to_string_lossy().ends_with(".txt.gz")).collect();
    files.sort();
    assert_eq!(files.len(), 4);
    files
}

/// The floor changes of `pdr` over a recording (the floor stage is the same beside every
/// method; only the change's kind reads the method's steps), the start floor set at the first
/// landmark as the evaluation sets it.
fn changes(rec: &inertial_nav::sample::Recording) -> Vec<FloorChange> {
    let mut nav = Navigator::default();
    let mut out = Vec::new();
    let mut started = false;
    for s in &rec.samples {
        if let (Sample::Landmark(l), false) = (s, started) {
            nav.set_floor(l.floor);
            started = true;
        }
        if let Ok(Some(NavEvent::FloorChange(c))) = nav.push(s) {
            out.push(c);
        }
    }
    out
}

/// With the barometer, every scored landmark of the four walks on its floor (goal ≥ 98 %;
/// measured 100 % for every method, storey 3.0 m, a physical default nothing here fitted:
/// 3.5 m gave 96 %), the competition's score then the horizontal p75 (`pdr` 6.91 m); each
/// change made between the landmark before it (the old floor) and 5 s after the landmark after
/// it (the new floor: the walker had arrived by then). Without a barometer (what a page gets)
/// only the lift rides of routes 53 change the floor (the stairs of routes 51-52 go unseen):
/// 28 of 52 landmarks (53.8 %, the goal of 90 % missed) against the 18 (34.6 %) of staying on
/// the start floor, and the score pays 15 m per floor wrong.
#[test]
fn the_floor_walks_with_and_without_the_barometer() {
    let Some(d) = shared::shared_data() else { return };
    let methods: Vec<Method> = default_methods().into_iter().filter(|m| m.name == "pdr" || m.name == "fused").collect();
    for browser in [false, true] {
        let trials = floor_walks(&d)
            .iter()
            .map(|f| {
                let rec = read_log_file(f, &ReaderSettings::default()).unwrap();
                let rec = if browser { inertial_nav::live::browser_view(&rec, &inertial_nav::live::BrowserView::default()) } else { rec };
                (f.display().to_string(), evaluate_recording_scored(&rec, &methods, Protocol::StartPose, Scoring::Path).map_err(Into::into))
            })
            .collect();
        let report = build_report("start-pose", trials, Vec::new(), Vec::new());
        for m in ["pdr", "fused"] {
            let r = &report.methods[m];
            let f = r.floors.unwrap();
            println!("{m}{}: floor accuracy {:.1} %, IPIN score p75 {:.2} m, horizontal p75 {:.2} m, {} changes", if browser { " (browser sensors)" } else { "" }, 100.0 * f.floor_accuracy, f.ipin_score_p75_m, r.landmarks.p75_m, f.floor_changes);
            if browser {
                // Pinned to the measured 28 of 52 landmarks, ±1.
                let right = (f.floor_accuracy * r.landmarks.n as f64).round() as i64;
                assert!((right - 28).abs() <= 1, "{m}: {right} of {} landmarks on their floor: {f:?}", r.landmarks.n);
                assert!(f.ipin_score_p75_m > r.landmarks.p75_m + 14.0, "{m}: {f:?}");
            } else {
                assert!(f.floor_accuracy >= 0.98, "{m}: {f:?}");
                assert!((f.ipin_score_p75_m - r.landmarks.p75_m).abs() < 1e-9, "{m}: every floor right, the score is the horizontal p75: {f:?}");
            }
        }
    }
    // Each change between the landmarks that bound it.
    for file in floor_walks(&d) {
        let rec = read_log_file(&file, &ReaderSettings::default()).unwrap();
        let lm = rec.landmarks();
        let ch = changes(&rec);
        let expected: i64 = lm.windows(2).map(|w| i64::from(w[0].floor.abs_diff(w[1].floor))).sum();
        assert_eq!(ch.len() as i64, expected, "{}: {ch:?}", file.display());
        let mut k = 0;
        for w in lm.windows(2) {
            for _ in 0..w[0].floor.abs_diff(w[1].floor) {
                let c = ch[k];
                assert!(c.t_s > w[0].t_s && c.t_s <= w[1].t_s + 5.0, "{}: change {c:?} outside landmarks {:.1}-{:.1} s", file.display(), w[0].t_s, w[1].t_s);
                assert_eq!(c.to - c.from, (w[1].floor - w[0].floor).signum(), "{c:?}");
                k += 1;
            }
        }
    }
}

/// Without a barometer, on the floor walks only routes 53 (lifts) change floor, and each of
/// their changes is a lift ride ending between the landmarks that bound it (or within 5 s
/// after the later one).
#[test]
fn without_the_barometer_only_lift_rides_change_floor() {
    let Some(d) = shared::shared_data() else { return };
    let mut rides = 0;
    for file in floor_walks(&d) {
        let rec = without_pressure(read_log_file(&file, &ReaderSettings::default()).unwrap());
        let rec = inertial_nav::live::browser_view(&rec, &inertial_nav::live::BrowserView::default());
        let ch = changes(&rec);
        let lifts = file.to_string_lossy().contains("Trial53");
        println!("{}: {ch:?}", file.display());
        if !lifts {
            assert!(ch.is_empty(), "{}: a change on a walk with stairs only: {ch:?}", file.display());
        }
        let lm = rec.landmarks();
        for c in &ch {
            assert_eq!(c.kind, inertial_nav::floor::FloorChangeKind::Lift);
            // The floors the walk went between at that time, and the direction.
            let w = lm.windows(2).find(|w| c.t_s > w[0].t_s && c.t_s <= w[1].t_s + 5.0 && w[0].floor != w[1].floor).unwrap_or_else(|| panic!("{}: {c:?} not between landmarks of two floors", file.display()));
            assert_eq!((c.to - c.from).signum(), (w[1].floor - w[0].floor).signum(), "{c:?}");
        }
        rides += ch.len();
    }
    // Measured: 8 rides, on the 4 rides of each route-53 walk.
    assert_eq!(rides, 8);
}

/// A recording without its barometer.
fn without_pressure(mut rec: inertial_nav::sample::Recording) -> inertial_nav::sample::Recording {
    rec.samples.retain(|s| !matches!(s, Sample::Pressure(_)));
    rec
}

/// The 40 single-floor IPIN walks, which log the barometer too: no floor change in any
/// (measured 0; the goal is 0), with the barometer and without it (the accelerometer's lift
/// rides: all sensors and browser sensors). Their 20-40 s calibration, the phone waved about
/// and then held still, is in it. And the 571 mall walks, which have no barometer: no change
/// from a lift ride either (measured 0).
#[test]
fn single_floor_walks_never_change_floor() {
    let Some(d) = shared::shared_data() else { return };
    let browser = |r: &inertial_nav::sample::Recording| inertial_nav::live::browser_view(r, &inertial_nav::live::BrowserView::default());
    let mut without = 0;
    for f in shared::ipin_trials(&d) {
        let rec = without_pressure(read_log_file(&f, &ReaderSettings::default()).unwrap());
        for r in [&rec, &browser(&rec)] {
            let ch = changes(r);
            if !ch.is_empty() {
                println!("{} without the barometer: {ch:?}", f.display());
            }
            without += ch.len();
        }
    }
    let mut mall = 0;
    let mut walks = 0;
    for f in shared::mall_walks(&d, &["B1", "F1", "F2", "F3", "F4"]) {
        let rec = read_log_file(&f, &ReaderSettings::default()).unwrap();
        walks += 1;
        for r in [&rec, &browser(&rec)] {
            let ch = changes(r);
            if !ch.is_empty() {
                println!("{}: {ch:?}", f.display());
            }
            mall += ch.len();
        }
    }
    println!("40 IPIN walks without the barometer: {without} floor changes; {walks} mall walks: {mall}");
    assert_eq!(walks, 571);
    assert_eq!((without, mall), (0, 0));

    let Some(d) = shared::shared_data() else { return };
    let mut false_changes = 0;
    let mut with_pressure = 0;
    for f in shared::ipin_trials(&d) {
        let rec = read_log_file(&f, &ReaderSettings::default()).unwrap();
        with_pressure += usize::from(rec.samples.iter().any(|s| matches!(s, Sample::Pressure(_))));
        let ch = changes(&rec);
        if !ch.is_empty() {
            println!("{}: {ch:?}", f.display());
        }
        false_changes += ch.len();
    }
    println!("40 single-floor walks ({with_pressure} with a barometer): {false_changes} floor changes");
    assert_eq!(with_pressure, 40);
    assert_eq!(false_changes, 0);
}

