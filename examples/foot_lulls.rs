//! Each run of stance decisions on a foot log: its start, its length in samples and the filter's
//! speed just before it (for telling a mid-swing lull from a real stance).
//! `cargo run --release --example foot_lulls -- FILE`
use inertial_nav::eval::foot::read_foot_log;
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot::{FootSettings, FootTracker};
use inertial_nav::sample::Sample;

fn main() {
    let path = std::env::args().nth(1).expect("FILE");
    let (rec, _) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
    let mut tr = FootTracker::new(FootSettings::default()).expect("settings");
    let (mut prev_speed, mut prev_stance, mut run, mut start, mut speed0) = (0.0, false, 0usize, 0.0, 0.0);
    println!("t_start_s,samples,speed_before_mps");
    for s in &rec.samples {
        let _ = tr.update(s);
        if let Sample::Gyro(g) = s {
            let st = tr.foot_state();
            if st.in_stance {
                if !prev_stance {
                    start = g.t_s;
                    speed0 = prev_speed;
                    run = 0;
                }
                run += 1;
            } else if prev_stance {
                println!("{start:.3},{run},{speed0:.3}");
            }
            prev_stance = st.in_stance;
            prev_speed = st.velocity_enu_mps.norm();
        }
    }
}
