//! The `inav` binary: summaries, JSON, SVG, and clear errors with line numbers on malformed logs.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;


use shared::inav;

fn temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("inav-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn replay_synthetic_json_and_svg() {
    let svg = std::env::temp_dir().join(format!("inav-syn-{}.svg", std::process::id()));
    let (code, out, err) = inav(&["replay", "--synthetic", "--json", "--svg", svg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["steps"].as_u64().unwrap() > 50);
    for k in ["duration_s", "distance_m", "final_x_m", "final_y_m"] {
        assert!(v[k].as_f64().unwrap().is_finite(), "{k}");
    }
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

/// `--smoothed`: the fused method's smoothed walk is what `--trajectory` writes: as many
/// points as the filter's path, starting where it starts and ending within a metre of its end
/// (the smoother's last epoch is the filter's own state; measured 6 mm on the synthetic walk),
/// yet not the same path. Other methods ignore the flag.
#[test]
fn replay_writes_the_smoothed_walk() {
    let traj = |args: &[&str]| {
        let (code, out, err) = inav(args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["trajectory"].as_array().unwrap().iter().map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()]).collect::<Vec<_>>()
    };
    let path = traj(&["replay", "--synthetic", "--method", "fused", "--json", "--trajectory"]);
    let smoothed = traj(&["replay", "--synthetic", "--method", "fused", "--json", "--trajectory", "--smoothed"]);
    assert!(path.len() > 50 && path.len() == smoothed.len());
    assert_eq!(path[0], smoothed[0]);
    let (a, b) = (path.last().unwrap(), smoothed.last().unwrap());
    assert!((a[1] - b[1]).hypot(a[2] - b[2]) < 1.0, "{a:?} against {b:?}");
    assert!(path.iter().zip(&smoothed).any(|(p, q)| (p[1] - q[1]).hypot(p[2] - q[2]) > 0.01));
    let pdr = traj(&["replay", "--synthetic", "--method", "pdr", "--json", "--trajectory"]);
    assert_eq!(pdr, traj(&["replay", "--synthetic", "--method", "pdr", "--json", "--trajectory", "--smoothed"]));
    // The default method is the fused filter with the learned speed: its smoothed walk differs.
    let default = traj(&["replay", "--synthetic", "--json", "--trajectory"]);
    assert_eq!(default, traj(&["replay", "--synthetic", "--method", "fused-dl", "--json", "--trajectory"]));
    assert_ne!(default, traj(&["replay", "--synthetic", "--json", "--trajectory", "--smoothed"]));
}

#[test]
fn malformed_logs_give_line_numbered_errors() {
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("number.txt", b"% h\nACCE;0.1;1.0;0.2;abc;9.8;3\n".to_vec(), "line 2: ACCE y (field 5): 'abc' is not a number"),
        ("fields.txt", b"% h\n% h\nGYRO;0.1;1.0\n".to_vec(), "line 3: GYRO record has 3 fields, expected at least 6"),
    ];
    for (name, bytes, want) in cases {
        let p = temp(name, &bytes);
        let (code, _, err) = inav(&["replay", p.to_str().unwrap()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(err.contains("line "), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

/// A recording that ends badly replays what came before, exits 0 and warns where it stopped;
/// the same cut after a corrupt line is still that line's error.
#[test]
fn logs_that_end_badly_replay_with_a_warning() {
    let p = temp("truncated.txt.gz", &truncated_gzip());
    let (code, out, err) = inav(&["replay", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning") && err.contains("the file stops at line") && err.contains("gzip"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["duration_s"].as_f64().unwrap() > 1000.0, "{v}");
    let p = temp("cut.txt", b"% h
ACCE;0.1;1.0;0.2;0.1;9.8;3
ACCE;0.2;1.1;0.2;0.1;9.8;3
ACCE;0.3;1.");
    let (code, _, err) = inav(&["replay", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("line 4 (incomplete last line"), "{err}");
    let p = temp("mid.txt", b"% h
ACCE;0.1;1.0;0.2;x;9.8;3
ACCE;0.2;1.1;0.2;0.1;9.8;3
ACCE;0.3;1.");
    let (code, _, err) = inav(&["replay", p.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("line 2:"), "{err}");
}

fn truncated_gzip() -> Vec<u8> {
    use flate2::{write::GzEncoder, Compression};
    use std::io::Write;
    let mut enc = GzEncoder::new(Vec::new(), Compression::default());
    for i in 0..20000 {
        writeln!(enc, "ACCE;{i}.0;{i}.0;0.1;0.2;9.8;3").unwrap();
    }
    let gz = enc.finish().unwrap();
    gz[..gz.len() / 3].to_vec()
}

#[test]
fn eval_prints_the_schema() {
    let Some(d) = shared::shared_data() else { return };
    let f = d.join("ipin2023/IPIN2023_T3_TrainingTrial02_repetition01.txt.gz");
    let (code, out, err) = inav(&["eval", f.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["protocol"], "start-pose");
    // The default method is named, and scored.
    assert_eq!(v["default_method"], "fused-dl");
    assert!(v["methods"]["fused-dl"]["p75_m"].is_number());
    for m in [&v["methods"]["pdr"], &v["trials"][0]["methods"]["pdr"]] {
        for k in ["n", "mean_m", "p50_m", "p75_m", "p90_m", "max_m"] {
            assert!(m[k].is_number(), "{k} in {m}");
        }
    }
    assert!(v["trials"][0]["file"].as_str().unwrap().ends_with(".txt.gz"));
}

#[test]
fn eval_start_position_scores_from_landmark_two() {
    let Some(d) = shared::shared_data() else { return };
    let f = d.join("ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz");
    let (code, out, err) = inav(&["eval", f.to_str().unwrap(), "--json", "--protocol", "start-position", "--declination", "4.0"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["protocol"], "start-position");
    // 14 landmarks: start-position scores 2..14, start-pose 3..14.
    assert_eq!(v["methods"]["pdr-marg"]["n"], 13);
    assert!(v["methods"]["pdr-marg"]["heading_error_deg"]["p50"].is_number());
}

#[test]
fn eval_fails_when_nothing_is_scored() {
    // A log with two landmarks: start-pose needs three. The report still prints, with the reason.
    let log = "ACCE;0.00;0;0.0;0.0;9.81;3\nGYRO;0.00;0;0.0;0.0;0.0;3\nPOSI;0.5;1;49.46;11.11;0;100\nACCE;1.00;0;0.0;0.0;9.81;3\nPOSI;1.0;2;49.4601;11.11;0;100\n";
    let f = temp("two-landmarks.txt", log.as_bytes());
    let (code, out, err) = inav(&["eval", f.to_str().unwrap(), "--json"]);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(err.contains("nothing was scored"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["trials"][0]["error"].as_str().unwrap().contains("3 landmarks"), "{v}");
}

/// `inav calibrate` with nothing it could check (a missing file) exits 1, in text and JSON, and
/// still names the reason.
#[test]
fn calibrate_exits_1_when_nothing_could_be_checked() {
    for json in [false, true] {
        let mut args = vec!["calibrate", "/nonexistent/inav.txt"];
        if json {
            args.push("--json");
        }
        let (code, out, err) = inav(&args);
        assert_eq!(code, 1, "{out} {err}");
        assert!(err.contains("nothing could be checked") && err.contains("No such file"), "{err}");
    }
}

/// `inav building-axis`: the landmarks' axis of a log (north then east: 0° modulo 90°, shifted
/// by the declination), a log without a direction named as such, a missing file a note, not
/// an error; the JSON carries the consensus.
#[test]
fn building_axis_from_landmarks_and_its_refusals() {
    // Three landmarks: 11 m north, then 7 m east.
    let log = "ACCE;0.00;0;0.0;0.0;9.81;3\nPOSI;0.5;1;49.46;11.11;0;100\nPOSI;1.0;2;49.4601;11.11;0;100\nPOSI;1.5;3;49.4601;11.1101;0;100\n";
    let p = temp("axis.txt", log.as_bytes());
    let (code, out, err) = inav(&["building-axis", p.to_str().unwrap(), "--from", "landmarks", "--declination", "4", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let az = v["axis"]["azimuth_deg"].as_f64().unwrap();
    assert!((az - 86.0).abs() < 1e-6, "{out}");
    let one = temp("one.txt", b"ACCE;0.00;0;0.0;0.0;9.81;3\nPOSI;0.5;1;49.46;11.11;0;100\n");
    let (code, out, err) = inav(&["building-axis", one.to_str().unwrap(), "/nonexistent/x.txt", "--from", "landmarks"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("no direction") && out.contains("/nonexistent/x.txt") && out.contains("no axis"), "{out}");
    // A walk too short for a dominant direction: none, and no axis.
    let (code, out, _) = inav(&["building-axis", p.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(out.contains("no axis"), "{out}");
}
