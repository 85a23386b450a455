//! Replays the library's synthetic walk (a generated walk with exact ground truth:
//! [`inertial_nav::synthetic`]) through two navigation methods and prints each trajectory's
//! summary beside the truth: steps, distance walked and where the walk ended.
//!
//! ```text
//! cargo run --example replay_synthetic
//! ```
//!
//! [`Replay::run`] runs a whole recording; a log file read with
//! [`inertial_nav::io::read_log_file`] is replayed the same way.
use inertial_nav::nav::{FusedSettings, HandheldSettings, NavSettings, Replay};
use inertial_nav::synthetic;

fn main() {
    let walk = synthetic::default_walk();
    let (true_x, true_y) = walk.final_position_m();
    println!("truth      {:3} steps  {:6.1} m walked  ends at ({:6.1}, {:6.1}) m", walk.true_steps, walk.true_distance_m, true_x, true_y);

    let methods = [
        ("handheld", NavSettings::Handheld(HandheldSettings::default())),
        ("fused", NavSettings::Fused(FusedSettings::default())),
    ];
    for (name, settings) in methods {
        let replay = match Replay::run(&walk.recording, &settings) {
            Ok(replay) => replay,
            Err(e) => {
                eprintln!("{name}: {e}");
                continue;
            }
        };
        let s = replay.summary();
        let end_error_m = (s.final_x_m - true_x).hypot(s.final_y_m - true_y);
        println!(
            "{name:10} {:3} steps  {:6.1} m walked  ends at ({:6.1}, {:6.1}) m, {:.1} m from the truth",
            s.steps, s.distance_m, s.final_x_m, s.final_y_m, end_error_m
        );
    }
}
