//! Dumps a foot log's stance positions beside its truth (`stance, t, est_x, est_y, truth_x,
//! truth_y`), for plots and checks. `cargo run --release -p inertial-nav-research --bin foot_dump -- FILE`
use inertial_nav::eval::foot_trials::read_foot_log;
use inertial_nav::eval::foot_truth::{stances, FootTruth};
use inertial_nav::io::ReaderSettings;
use inertial_nav::nav::foot_log::track_log;
use inertial_nav::nav::foot_tracker::FootSettings;

fn main() {
    let path = std::env::args().nth(1).expect("FILE");
    let (rec, truth) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
    // Overrides for experiments: FRACTION, WINDOW, SIGMA_ACCEL, SIGMA_ZUPT, EROSION, NO_HDE, NO_ZARU,
    // GYRO_DELAY (s), GYRO_RANGE (rad/s), CONSIDER_GYRO_BIAS, NO_GYRO_BIAS.
    let mut settings = FootSettings::default();
    let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().expect("number"));
    if let Some(v) = env("FRACTION") {
        settings.detector.adaptive_fraction = v;
    }
    if let Some(v) = env("WINDOW") {
        settings.detector.window = v as usize;
    }
    if let Some(v) = env("SIGMA_ACCEL") {
        settings.eskf.sigma_accel_mps2 = v;
    }
    if let Some(v) = env("SIGMA_ZUPT") {
        settings.eskf.sigma_zupt_mps = v;
    }
    if let Some(v) = env("EROSION") {
        settings.zupt_erosion_samples = v as usize;
    }
    if std::env::var("CONSIDER_GYRO_BIAS").is_ok() {
        settings.eskf.walking_gyro_bias = false;
    }
    if std::env::var("NO_HDE").is_ok() {
        settings.hde.enabled = false;
    }
    if let Some(v) = env("GYRO_DELAY") {
        settings.gyro_delay_s = Some(v);
    }
    if let Some(v) = env("GYRO_RANGE") {
        settings.gyro_range_rps = v;
    }
    if std::env::var("NO_GYRO_BIAS").is_ok() {
        // The gyroscope bias never learnt (held at zero in walking stances, no standstill update).
        settings.eskf.walking_gyro_bias = false;
        settings.eskf.zaru = false;
    }
    if std::env::var("NO_ZARU").is_ok() {
        settings.eskf.zaru = false;
    }
    let run = track_log(&rec, &settings).expect("settings");
    if let Ok(span) = std::env::var("TRACE") {
        let v: Vec<f64> = span.split(',').map(|x| x.parse().expect("number")).collect();
        // The same tracker as the run above, sample by sample.
        let mut tr = inertial_nav::nav::foot_tracker::FootTracker::new(settings.with_sensor_of(rec.kind)).expect("settings");
        for s in &rec.samples {
            let _ = tr.update(s);
            if let inertial_nav::sample::Sample::Gyro(g) = s {
                if g.t_s >= v[0] && g.t_s <= v[1] {
                    let d = tr.detector();
                    eprintln!("{:.3} logT {:.2} gamma {:.2} stance {}", g.t_s, d.statistic().log10(), d.threshold().log10(), tr.foot_state().in_stance);
                }
            }
        }
    }
    println!("stance,t_start_s,t_end_s,est_x_m,est_y_m,truth_x_m,truth_y_m");
    for (i, s) in stances(&run).iter().enumerate() {
        let t = match &truth {
            Some(FootTruth::Mocap { truth, .. }) => truth.position_at(s.t_start_s).map(|p| (p.x, p.y)),
            Some(FootTruth::Footprints(f)) => f.get(i).map(|f| (f.x_m, f.y_m)),
            None => None,
        };
        let (tx, ty) = t.unwrap_or((f64::NAN, f64::NAN));
        println!("{i},{:.3},{:.3},{:.4},{:.4},{tx:.4},{ty:.4}", s.t_start_s, s.t_end_s, s.position_enu_m.x, s.position_enu_m.y);
    }
}

/// With `TRACE=t0,t1`: the detector's statistic and threshold per sample in that span (stderr).
#[allow(dead_code)]
fn trace() {}
