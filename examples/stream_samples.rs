//! Drives a navigator the way a live application does: one sample at a time, reacting to each
//! step as it is detected, then reading the state and the diagnostics.
//!
//! ```text
//! cargo run --example stream_samples                 # the library's synthetic walk
//! cargo run --example stream_samples -- LOG_FILE     # a log of your own (any format `inav` reads)
//! ```
//!
//! A sample is a typed reading ([`Sample::Accel`] in m/s², [`Sample::Gyro`] in rad/s, device
//! frame, time in seconds); a sample the navigator refuses (here a gyroscope reading with a NaN)
//! is counted in the diagnostics and leaves the state as it was.
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::nav::{NavEvent, NavSettings, Navigate, Navigator};
use inertial_nav::sample::{GyroSample, Sample};
use inertial_nav::synthetic;
use nalgebra::Vector3;

fn main() {
    let recording = match std::env::args().nth(1) {
        Some(path) => match read_log_file(std::path::Path::new(&path), &ReaderSettings::default()) {
            Ok(recording) => recording,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        },
        None => synthetic::default_walk().recording,
    };

    // The default method: handheld step detection, step length and heading.
    let mut nav = Navigator::new(&NavSettings::default()).expect("the default settings are valid");
    for sample in &recording.samples {
        match nav.push(sample) {
            Ok(Some(NavEvent::Step(step))) if step.index % 10 == 0 => println!(
                "step {:3} at {:6.2} s: {:.2} m towards {:5.1}°, now at ({:6.1}, {:6.1}) m",
                step.index,
                step.t_s,
                step.length_m,
                step.heading_rad.to_degrees(),
                step.x_m,
                step.y_m
            ),
            Ok(_) => {}
            Err(rejection) => eprintln!("sample at {:.3} s refused: {rejection}", sample.t_s()),
        }
    }

    // A broken reading is refused and counted; the state does not move.
    let before = nav.state();
    let t_s = if before.t_s.is_finite() { before.t_s + 0.01 } else { 0.0 };
    let broken = Sample::Gyro(GyroSample { t_s, gyro_rps: Vector3::new(f64::NAN, 0.0, 0.0) });
    if let Err(rejection) = nav.push(&broken) {
        println!("a NaN gyroscope reading is refused: {rejection}");
    }
    let state = nav.state();
    assert_eq!((state.x_m, state.y_m, state.steps), (before.x_m, before.y_m, before.steps));

    println!(
        "state: {} steps, {:.1} m walked, at ({:.1}, {:.1}) m, heading {:.1}°, {} samples refused",
        state.steps, state.distance_m, state.x_m, state.y_m, state.heading_deg, state.rejected
    );
    let diagnostics = nav.diagnostics();
    println!("diagnostics ({}): {} updates, rejections {:?}", diagnostics.method, diagnostics.updates, diagnostics.rejections);
    println!("trajectory: {} points", nav.trajectory().len());
}
