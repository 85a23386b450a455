//! Does filtering make a gyroscope lag? A synthetic foot walk (12 straight strides of 1.4 m at
//! 200 Hz, 60° of pitch) with first-order low-pass filters on the accelerometer and the
//! gyroscope (together or apart), tracked with `gyro_delay_s` 0, 5 and 10 ms: the stride
//! distance against the truth (docs/foot.md). `cargo run --release -p inertial-nav-research --bin foot_lag_probe`
use inertial_nav::eval::foot_trials::summarize;
use inertial_nav::foot::synthetic_walk::{foot_walk, FootWalkSettings, Stride};
use inertial_nav::nav::foot_log::track_log;
use inertial_nav::nav::foot_tracker::FootSettings;
use inertial_nav::sample::Sample;
use nalgebra::Vector3;
fn main() {
    let strides = vec![Stride { length_m: 1.4, turn_deg: 0.0 }; 12];
    let base = foot_walk(&FootWalkSettings { strides, rate_hz: 200.0, swing_s: 0.5, stance_s: 0.3, pitch_deg: 60.0, ..Default::default() });
    for (fa, fg) in [(0.0, 0.0), (30.0, 30.0), (15.0, 15.0), (0.0, 15.0), (15.0, 0.0)] {
        let mut w = base.clone();
        let lp = |fc: f64| if fc > 0.0 { let rc = 1.0 / (2.0 * std::f64::consts::PI * fc); 0.005 / (rc + 0.005) } else { 1.0 };
        let (aa, ag) = (lp(fa), lp(fg));
        let (mut ya, mut yg): (Option<Vector3<f64>>, Option<Vector3<f64>>) = (None, None);
        for s in w.recording.samples.iter_mut() {
            match s {
                Sample::Accel(a) => { let y = ya.map_or(a.accel_mps2, |p| p + (a.accel_mps2 - p) * aa); ya = Some(y); a.accel_mps2 = y; }
                Sample::Gyro(g) => { let y = yg.map_or(g.gyro_rps, |p| p + (g.gyro_rps - p) * ag); yg = Some(y); g.gyro_rps = y; }
                _ => {}
            }
        }
        for d in [0.0, 0.005, 0.01] {
            let r = summarize(&track_log(&w.recording, &FootSettings { gyro_delay_s: Some(d), ..Default::default() }).unwrap());
            println!("LPF accel {fa} Hz gyro {fg} Hz delay {d}: stride distance {:.3} of {:.1} (ratio {:.4}), steps {}", r.stride_distance_m, base.path_m, r.stride_distance_m / base.path_m, r.steps);
        }
    }
}
