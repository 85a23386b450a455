//! One IPIN log through `fused`: each landmark's error on the filter's path and on its smoothed
//! walk, start-position (declination 4°), and the walk's headings at the landmarks.
//!   cargo run --release -p inertial-nav-research --bin smooth_probe -- FILE [browser]
use inertial_nav::eval::landmarks::{evaluate, Protocol};
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::live::{browser_view, BrowserView};
use inertial_nav::nav::{FusedSettings, NavSettings, Navigate, Navigator, Replay};

fn main() {
    if std::env::var("OFFSETS").is_ok() {
        return offsets();
    }
    let f = std::env::args().nth(1).expect("FILE");
    let mut rec = read_log_file(std::path::Path::new(&f), &ReaderSettings::default()).expect("log");
    if std::env::args().nth(2).is_some_and(|s| s == "browser") {
        rec = browser_view(&rec, &BrowserView::default());
    }
    let model = std::env::var("MODEL").ok().map(|m| {
        let json = std::fs::read_to_string(&m).expect("model json");
        let w = std::fs::read(m.replace(".json", ".safetensors")).expect("weights");
        std::sync::Arc::new(inertial_nav::model::learned_model::LearnedModel::load(&w, &json).expect("model"))
    });
    // AXIS=DEG: with the building's axis.
    let axis = std::env::var("AXIS").ok().map(|a| a.parse::<f64>().expect("AXIS"));
    let nav = Navigator::with_model(&NavSettings::Fused(FusedSettings { building_axis: inertial_nav::nav::fused::BuildingAxisSettings { azimuth_deg: axis, ..Default::default() }, ..FusedSettings::default() }), model).expect("nav");
    let replay = Replay::run_navigator(&rec, nav, |_, _| {});
    let fused = replay.navigator.fused().expect("fused");
    let sm = fused.smoothed().expect("smoothed");
    let lms = rec.landmarks();
    for proto in [Protocol::StartPose, Protocol::StartPosition { declination_rad: 4f64.to_radians() }] {
        let a = evaluate(replay.navigator.trajectory(), &lms, proto).expect("path");
        let b = evaluate(&sm.trajectory, &lms, proto).expect("smoothed");
        println!("{}: rotation path {:.1}°, smoothed {:.1}°", proto.name(), a.rotation_rad.to_degrees(), b.rotation_rad.to_degrees());
        let t0 = b.landmarks_en[0].0;
        for (x, y) in a.errors.iter().zip(&b.errors) {
            let sd = |c: Option<inertial_nav::nav::fused::PositionCovariance>| c.map_or(f64::NAN, |c| (c.ee_m2 + c.nn_m2).sqrt());
            println!(
                "  t {:7.1}  true ({:6.1},{:6.1})  path ({:6.1},{:6.1}) {:5.2} m   smoothed ({:6.1},{:6.1}) {:5.2} m  σ path {:.2} smoothed {:.2} relative {:.2} m",
                x.t_s, x.true_en_m.0, x.true_en_m.1, x.est_en_m.0, x.est_en_m.1, x.error_m, y.est_en_m.0, y.est_en_m.1, y.error_m,
                sd(fused.covariance_at(x.t_s)), sd(sm.covariance_at(x.t_s)), sd(sm.relative_covariance(t0, x.t_s))
            );
        }
    }
    println!("{:?}", fused.fused_diagnostics());
    if std::env::var("APART").is_ok() {
        let a: Vec<_> = replay.navigator.trajectory().points().copied().collect();
        let b: Vec<_> = sm.trajectory.points().copied().collect();
        for i in (0..a.len().min(b.len())).step_by(10) {
            println!("  t {:7.1}  path ({:6.1},{:6.1})  smoothed ({:6.1},{:6.1})  apart {:.2} m", a[i].t_s, a[i].x_m, a[i].y_m, b[i].x_m, b[i].y_m, (a[i].x_m - b[i].x_m).hypot(a[i].y_m - b[i].y_m));
        }
    }
    if let Ok(r) = std::env::var("RANGE") {
        let v: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        let a: Vec<_> = replay.navigator.trajectory().points().copied().collect();
        let b: Vec<_> = sm.trajectory.points().copied().collect();
        for i in 1..a.len().min(b.len()) {
            if a[i].t_s < v[0] || a[i].t_s > v[1] { continue; }
            let h = |p: &[inertial_nav::position::TrajectoryPoint]| (p[i].y_m - p[i - 1].y_m).atan2(p[i].x_m - p[i - 1].x_m).to_degrees();
            let l = |p: &[inertial_nav::position::TrajectoryPoint]| (p[i].y_m - p[i - 1].y_m).hypot(p[i].x_m - p[i - 1].x_m);
            println!("  t {:7.2} path {:7.1}° {:.2} m   smoothed {:7.1}° {:.2} m", a[i].t_s, h(&a), l(&a), h(&b), l(&b));
        }
    }
}

/// `OFFSETS=1 smooth_probe FILES…`: per walk, the rotation about the first landmark that best
/// fits the landmarks under start-position (the walk's absolute heading error), on the path and
/// on the smoothed walk.
fn offsets() {
    for f in std::env::args().skip(1) {
        let rec = read_log_file(std::path::Path::new(&f), &ReaderSettings::default()).expect("log");
        let axis = std::env::var("AXIS").ok().map(|a| a.parse::<f64>().expect("AXIS"));
        let nav = Navigator::new(&NavSettings::Fused(FusedSettings { building_axis: inertial_nav::nav::fused::BuildingAxisSettings { azimuth_deg: axis, ..Default::default() }, ..FusedSettings::default() })).expect("nav");
        let replay = Replay::run_navigator(&rec, nav, |_, _| {});
        let sm = replay.navigator.fused().and_then(|f| f.smoothed()).expect("smoothed");
        let lms = rec.landmarks();
        let proto = Protocol::StartPosition { declination_rad: 4f64.to_radians() };
        let fit = |t: &inertial_nav::position::Trajectory| {
            let r = evaluate(t, &lms, proto).expect("scored");
            let (e0, t0) = (r.errors[0].est_en_m, r.errors[0].true_en_m);
            let (mut c, mut s) = (0.0, 0.0);
            for e in &r.errors[1..] {
                let (ax, ay) = (e.est_en_m.0 - e0.0, e.est_en_m.1 - e0.1);
                let (bx, by) = (e.true_en_m.0 - t0.0, e.true_en_m.1 - t0.1);
                c += ax * bx + ay * by;
                s += ax * by - ay * bx;
            }
            s.atan2(c).to_degrees()
        };
        let name = std::path::Path::new(&f).file_name().unwrap().to_string_lossy().replace("IPIN2023_T3_Training", "").replace(".txt.gz", "");
        let (a, b) = (replay.navigator.trajectory().points().last().copied().unwrap(), sm.trajectory.points().last().copied().unwrap());
        // The truth's own axis: the 4θ mean of the landmark segments' bearings, weighted by length.
        let r = evaluate(&sm.trajectory, &lms, proto).expect("scored");
        let (mut c4, mut s4) = (0.0, 0.0);
        for w in r.errors.windows(2) {
            let (dx, dy) = (w[1].true_en_m.0 - w[0].true_en_m.0, w[1].true_en_m.1 - w[0].true_en_m.1);
            let (l, h) = (dx.hypot(dy), dy.atan2(dx));
            c4 += l * (4.0 * h).cos();
            s4 += l * (4.0 * h).sin();
        }
        let d = replay.navigator.fused().unwrap().fused_diagnostics();
        println!(
            "{name:24} best rotation: path {:6.1}°  smoothed {:6.1}°; ends {:.2} m apart; dominant {:6.1}° (truth's axis {:6.1}°, R {:.2})",
            fit(replay.navigator.trajectory()),
            fit(&sm.trajectory),
            (a.x_m - b.x_m).hypot(a.y_m - b.y_m),
            d.dominant_deg.unwrap_or(f64::NAN),
            s4.atan2(c4).to_degrees() / 4.0,
            c4.hypot(s4) / r.errors.windows(2).map(|w| (w[1].true_en_m.0 - w[0].true_en_m.0).hypot(w[1].true_en_m.1 - w[0].true_en_m.1)).sum::<f64>()
        );
    }
}
