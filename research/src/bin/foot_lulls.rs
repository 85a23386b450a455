//! Each run of stance decisions on a foot log: its start, its length in samples and the filter's
//! speed just before it (for telling a mid-swing lull from a real stance), and that velocity
//! along the stride that ended there, across it and vertical.
//! `cargo run --release -p inertial-nav-research --bin foot_lulls -- FILE`
use inertial_nav::eval::foot_trials::read_foot_log;
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot_tracker::{FootSettings, FootTracker};
use inertial_nav::sample::Sample;

fn main() {
    let path = std::env::args().nth(1).expect("FILE");
    let (rec, _) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
    let mut tr = FootTracker::new(FootSettings::default().with_sensor_of(rec.kind)).expect("settings");
    let (mut prev_speed, mut prev_stance, mut run, mut start, mut speed0) = (0.0, false, 0usize, 0.0, 0.0);
    let (mut prev_v, mut v0) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
    let (mut last_p, mut p0) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
    println!("t_start_s,samples,speed_before_mps,forward_mps,lateral_mps,vertical_mps");
    for s in &rec.samples {
        let _ = tr.update(s);
        if let Sample::Gyro(g) = s {
            let st = tr.foot_state();
            if st.in_stance {
                if !prev_stance {
                    start = g.t_s;
                    speed0 = prev_speed;
                    v0 = prev_v;
                    p0 = last_p;
                    last_p = st.position_enu_m;
                    run = 0;
                }
                run += 1;
            } else if prev_stance {
                // Forward: along the stride that ended at this stance.
                let d = (last_p - p0).xy();
                let f = if d.norm() > 0.1 { d / d.norm() } else { nalgebra::Vector2::new(1.0, 0.0) };
                let (fwd, lat) = (v0.xy().dot(&f), v0.x * -f.y + v0.y * f.x);
                println!("{start:.3},{run},{speed0:.3},{fwd:.3},{lat:.3},{:.3}", v0.z);
            }
            prev_stance = st.in_stance;
            prev_speed = st.velocity_enu_mps.norm();
            prev_v = st.velocity_enu_mps;
        }
    }
}
