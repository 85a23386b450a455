// Known-answer checks on the synthetic walk, shared by the native and the wasm test suites.
// (Included with `include!` so that both compile the same assertions.)
use inertial_nav::nav::{HandheldSettings, NavSettings, Replay};
use inertial_nav::synthetic;

/// Runs the default synthetic walk with the true step length and checks steps and final position.
pub fn synthetic_known_answer() -> (f64, f64) {
    let walk = synthetic::default_walk();
    let mut settings = HandheldSettings::default();
    settings.stride.step_length_m = synthetic::SyntheticSettings::default().step_length_m;
    let replay = Replay::run(&walk.recording, &NavSettings::Handheld(settings)).unwrap();
    let s = replay.summary();
    let (tx, ty) = walk.final_position_m();
    let err = (s.final_x_m - tx).hypot(s.final_y_m - ty);
    assert!(
        (s.steps as i64 - walk.true_steps as i64).abs() <= 1,
        "steps {} vs true {}",
        s.steps,
        walk.true_steps
    );
    // 3 % of the distance walked: heading errors of ~1° and up to a step at the ends (measured
    // 2.8 %: 85 steps of 84, the gate holding the accelerometer at the bounce's peaks; 1.4 % with
    // the bounce at 2.5 m/s², before 2026-12-25).
    assert!(err < 0.03 * walk.true_distance_m, "final error {err:.3} m over {:.1} m (est {:?}, true {:?})", walk.true_distance_m, (s.final_x_m, s.final_y_m), (tx, ty));
    (s.final_x_m, s.final_y_m)
}
