//! The foot filter's gyroscope bias about the vertical over a walk: its estimate (device bias
//! rotated into ENU, z), its standard deviation, and the zero-angular-rate samples so far, at a
//! few times. `cargo run --release -p inertial-nav-research --bin foot_bias_probe -- FILE...` (`NO_HDE` to switch the
//! drift elimination off).
use inertial_nav::eval::foot_trials::read_foot_log;
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot_tracker::{FootSettings, FootTracker};

fn main() {
    for path in std::env::args().skip(1) {
        let (rec, _) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
        let mut s = FootSettings::default();
        s.hde.enabled = std::env::var("NO_HDE").is_err();
        let mut tr = FootTracker::new(s.with_sensor_of(rec.kind)).expect("settings");
        let marks = [1.0, 2.0, 3.0, 5.0, 10.0, 30.0, 60.0, 1e9];
        let mut next = 0;
        let t_end = rec.samples.last().map_or(0.0, |x| x.t_s());
        let mut line = String::new();
        for x in &rec.samples {
            let _ = tr.update(x);
            let t = x.t_s();
            if next < marks.len() && (t >= marks[next] || t >= t_end) {
                if let Some(f) = tr.eskf() {
                    let n = f.nominal();
                    let b = n.attitude * n.gyro_bias_rps;
                    // Bias covariance block (states 12..15), rotated: σ of the vertical part.
                    let r = n.attitude.to_rotation_matrix();
                    let c = f.covariance().fixed_view::<3, 3>(12, 12).into_owned();
                    let cz = (r.matrix() * c * r.matrix().transpose())[(2, 2)].sqrt();
                    line += &format!(" t{:.0}: {:+.3}±{:.3}°/s", t.min(999.0), b.z.to_degrees(), cz.to_degrees());
                }
                next += 1;
                while next < marks.len() && marks[next] <= t {
                    next += 1;
                }
            }
        }
        println!("{}:{line}", path.rsplit('/').next().unwrap_or(&path));
    }
}
