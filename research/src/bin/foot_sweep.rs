//! Sensitivity of the foot-mounted loop closure on the two x-io walks to settings of no physical
//! significance: each setting is moved alone by a factor around its default, for the methods
//! of `inav eval`. A measurement of how much the metric moves, not a selection: see
//! docs/accuracy.md ("Foot-mounted") for how the defaults were fixed and why no variant seen on
//! both files is claimed.
//! `cargo run --release -p inertial-nav-research --bin foot_sweep -- ../shared/data/xio-gait`
use inertial_nav::eval::foot_trials::summarize;
use inertial_nav::nav::foot_log::track_log;
use inertial_nav::nav::foot_tracker::{FootMethod, FootSettings};
use inertial_nav::io::{read_log, ReaderSettings};

type Tweak = fn(&mut FootSettings, f64);

fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "../shared/data/xio-gait".into());
    let recs: Vec<_> = ["short_walk.csv", "long_walk.csv"]
        .iter()
        .map(|f| read_log(&std::fs::read(format!("{dir}/{f}")).expect("read"), &ReaderSettings::default()).expect("parse"))
        .collect();
    let run = |s: &FootSettings| recs.iter().map(|r| track_log(r, s).map_or(f64::NAN, |run| summarize(&run).closure_m)).collect::<Vec<_>>();
    let zupt = FootSettings { method: FootMethod::ZuptReset, ..Default::default() };
    let eskf = FootSettings::default();
    let mut no_zaru = FootSettings::default();
    no_zaru.eskf.zaru = false;
    let methods = [("zupt-reset", zupt), ("eskf (zaru)", eskf), ("eskf-no-zaru", no_zaru)];
    let tweaks: [(&str, Tweak); 6] = [
        ("SHOE threshold", |s, k| s.detector.shoe_threshold *= k),
        ("SHOE window", |s, k| s.detector.window = ((s.detector.window as f64) * k).round().max(1.0) as usize),
        ("ESKF accel noise", |s, k| s.eskf.sigma_accel_mps2 *= k),
        ("ESKF gyro noise", |s, k| s.eskf.sigma_gyro_rps *= k),
        ("ESKF ZUPT noise", |s, k| s.eskf.sigma_zupt_mps *= k),
        ("Madgwick beta (zupt-reset)", |s, k| s.strapdown.attitude.beta *= k),
    ];
    let factors = [0.5, 0.7, 1.0, 1.4, 2.0];
    println!("closure_m short / long; factor applied to one setting, others at their defaults");
    for (name, base) in methods {
        let c = run(&base);
        println!("\n{name}: defaults {:.3} / {:.3}", c[0], c[1]);
        for (tname, tweak) in tweaks {
            let mut row = format!("  {tname:<28}");
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [0.0f64; 2]);
            for k in factors {
                let mut s = base;
                tweak(&mut s, k);
                let c = run(&s);
                for i in 0..2 {
                    lo[i] = lo[i].min(c[i]);
                    hi[i] = hi[i].max(c[i]);
                }
                row += &format!(" x{k}: {:.3}/{:.3}", c[0], c[1]);
            }
            println!("{row}   range short {:.3}-{:.3} long {:.3}-{:.3}", lo[0], hi[0], lo[1], hi[1]);
        }
    }
}
