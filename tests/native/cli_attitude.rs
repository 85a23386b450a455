//! `inav attitude`: CSV quaternions per update, the summary with rejections by reason, `--rate`,
//! argument errors, and (with ../shared/data) the `ahrs` reference end to end.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use std::f64::consts::FRAC_1_SQRT_2;
use std::io::Read;

use shared::inav;

fn temp(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("inav-cli-attitude-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

const HEADER: &str = "Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)";
const RATE_HZ: f64 = 400.0;
const ROWS: usize = 401;

/// A flat device turning at 90°/s about z for 1 s (rows 0..=400 at 400 Hz); with `time`, a time
/// column and one duplicated row (same time stamp) in the middle.
fn turning_csv(time: bool) -> String {
    let mut s = String::new();
    if time {
        s += &format!("Time (s),{HEADER}\n");
    } else {
        s += &format!("{HEADER}\n");
    }
    for k in 0..ROWS {
        let row = "0,0,90,0,0,1";
        let t = k as f64 / RATE_HZ;
        if time {
            s += &format!("{t},{row}\n");
            if k == ROWS / 2 {
                s += &format!("{t},{row}\n");
            }
        } else {
            s += &format!("{row}\n");
        }
    }
    s
}

fn parse_csv(out: &str) -> Vec<[f64; 5]> {
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("t,qw,qx,qy,qz"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}

/// Largest component difference up to the sign of the quaternion.
fn q_diff(a: &[f64], b: &[f64]) -> f64 {
    let d = |s: f64| (0..4).map(|i| (a[i] - s * b[i]).abs()).fold(0.0, f64::max);
    d(1.0).min(d(-1.0))
}

// Euler integration of a constant rate: each step turns 2·atan(ω·dt/2) instead of ω·dt, a
// relative error of (ω·dt)²/12 ≈ 1.3e-6 here, i.e. ~2e-6 rad after 90°.
const INTEGRATION_TOL: f64 = 1e-5;

#[test]
fn csv_prints_one_quaternion_per_update_in_either_frame() {
    let f = temp("turn.csv", &turning_csv(true));
    let base = ["attitude", f.as_str(), "--csv", "--variant", "imu", "--init", "identity", "--beta", "0"];
    let (code, out, err) = inav(&[&base[..], &["--frame", "nwu"]].concat());
    assert_eq!(code, 0, "{err}");
    let rows = parse_csv(&out);
    // The first gyroscope sample starts the clock; the duplicated row is rejected.
    assert_eq!(rows.len(), ROWS - 1);
    assert_eq!(rows[0][0], 1.0 / RATE_HZ);
    // Identity start = NWU; +90° about up.
    let want_nwu = [FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2];
    assert!(q_diff(&rows.last().unwrap()[1..], &want_nwu) < INTEGRATION_TOL, "{:?}", rows.last());

    // Default frame ENU: Rz(+90°)·q_nwu = Rz(180°).
    let (code, out, err) = inav(&base);
    assert_eq!(code, 0, "{err}");
    let rows = parse_csv(&out);
    assert!(q_diff(&rows.last().unwrap()[1..], &[0.0, 0.0, 0.0, 1.0]) < INTEGRATION_TOL, "{:?}", rows.last());
}

#[test]
fn summary_counts_rejections_by_reason() {
    let f = temp("turn-summary.csv", &turning_csv(true));
    let (code, out, err) = inav(&["attitude", &f, "--variant", "marg", "--init", "identity", "--beta", "0", "--frame", "nwu"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("updates    400\n"), "{out}");
    // The duplicated row: its gyroscope and its accelerometer sample (one rule for every stream).
    assert!(out.contains("rejected   2 (non-finite 0, time backwards 0, duplicate time 2, gap 0, overflow 0)"), "{out}");
    // x-io files have no magnetometer: every MARG update fell back to IMU, and says so.
    assert!(out.contains("no mag     400 MARG updates"), "{out}");
    let yaw: f64 = out.split("yaw ").nth(1).unwrap().split('°').next().unwrap().parse().unwrap();
    assert!((yaw - 90.0).abs() < 0.01, "{out}"); // printed to 0.01°
}

#[test]
fn rate_gives_the_time_base_of_logs_without_a_time_column() {
    let f = temp("turn-notime.csv", &turning_csv(false));
    let (code, _, err) = inav(&["attitude", &f, "--csv"]);
    assert_eq!(code, 1);
    assert!(err.contains("--rate"), "{err}");
    let (code, out, err) = inav(&["attitude", &f, "--csv", "--rate", "400", "--variant", "imu", "--init", "identity", "--beta", "0", "--frame", "nwu"]);
    assert_eq!(code, 0, "{err}");
    let rows = parse_csv(&out);
    assert_eq!(rows.len(), ROWS - 1);
    assert!(q_diff(&rows.last().unwrap()[1..], &[FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2]) < INTEGRATION_TOL);
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    let f = temp("turn-args.csv", &turning_csv(true));
    for (args, code, want) in [
        (vec!["attitude", &f, "--init", "upside-down"], 2, "invalid value"),
        (vec!["attitude", &f, "--frame", "ned"], 2, "invalid value"),
        (vec!["attitude", &f, "--beta=-1"], 1, "--beta"),
        (vec!["attitude", &f, "--beta", "NaN"], 1, "--beta"),
        (vec!["attitude", "/nonexistent/log.csv"], 1, "/nonexistent/log.csv"),
    ] {
        let (c, _, err) = inav(&args);
        assert_eq!(c, code, "{args:?}: {err}");
        assert!(err.contains(want) && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn short_walk_csv_ends_on_the_ahrs_reference() {
    let Some(d) = shared::shared_data() else { return };
    let f = d.join("xio-gait/short_walk.csv");
    let f = f.to_str().unwrap();
    let (code, out, err) = inav(&["attitude", f, "--csv", "--variant", "imu", "--init", "identity", "--beta", "0.1", "--frame", "nwu"]);
    assert_eq!(code, 0, "{err}");
    let rows = parse_csv(&out);
    let (code, summary, err) = inav(&["attitude", f, "--variant", "imu", "--init", "identity", "--beta", "0.1"]);
    assert_eq!(code, 0, "{err}");
    assert!(summary.contains(&format!("updates    {}\n", rows.len())), "{summary}");

    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ahrs_madgwick_short_walk.csv.gz");
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(fixture).unwrap()).read_to_string(&mut text).unwrap();
    let last = text.lines().rfind(|l| l.starts_with("identity_b0.1,")).unwrap();
    let want: Vec<f64> = last.split(',').skip(3).map(|x| x.parse().unwrap()).collect();
    // The same bound as tests/native/ahrs_agreement.rs: the printed values are the filter's, in full precision.
    let e = q_diff(&rows.last().unwrap()[1..], &want);
    assert!(e <= 1e-6, "{e:e}");
}

/// `--json` means what it means in `replay`, `foot` and `steps`: the summary as one object; here
/// the flat device turned 90° about z with β = 0 (IMU, identity start = NWU) ends at yaw 90° in
/// NWU, 180° in ENU (as the CSV test's quaternions).
#[test]
fn json_prints_the_summary_as_one_object() {
    let f = temp("turn_json.csv", &turning_csv(true));
    let (code, out, err) = inav(&["attitude", f.as_str(), "--json", "--variant", "imu", "--init", "identity", "--beta", "0"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert!((v["yaw_deg"].as_f64().unwrap().abs() - 180.0).abs() < 1e-3, "{v}");
    assert_eq!(v["rejections"]["duplicate_time"].as_u64(), Some(2), "{v}");
    assert_eq!(v["frame"], "enu");
    let (code, out, err) = inav(&["attitude", f.as_str(), "--json", "--variant", "imu", "--init", "identity", "--beta", "0", "--frame", "nwu"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["yaw_deg"].as_f64().unwrap() - 90.0).abs() < 1e-3, "{v}");
    assert_eq!(v["frame"], "nwu");
    let (code, _, err) = inav(&["attitude", f.as_str(), "--json", "--csv"]);
    assert_eq!(code, 2, "clap's usage error: {err}");
}
