//! The data set builder on two real IPIN walks (read from `../shared/data`, never copied).
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::model::dataset::{build_windows, fit_stats, Channels, DatasetSettings, Target, Truth, WindowSet};

#[test]
fn two_ipin_walks_give_windows_after_the_calibration_phase() {
    let Some(d) = shared::shared_data() else { return };
    let names = ["IPIN2023_T3_TrainingTrial01_repetition01.txt.gz", "IPIN2023_T3_TrainingTrial21_repetition03.txt.gz"];
    let heading = DatasetSettings::default();
    let velocity = DatasetSettings { target: Target::VelocityAttitudeFrame, channels: Channels::Browser6, ..Default::default() };
    let mut all = WindowSet::empty(200, 9, 2);
    for n in names {
        let rec = read_log_file(&d.join("ipin2023").join(n), &ReaderSettings::default()).unwrap();
        let (t_first, t_last) = Truth::from_recording(&rec).unwrap().span_s();
        let w = build_windows(&rec, n, &heading).unwrap();
        // At most one window per second between the first and the last landmark; standing
        // windows (trial 01 stands ~40 s at its turning point) have no heading and are skipped.
        let walk_s = t_last - t_first;
        assert!(w.len() as f64 > 0.5 * (walk_s - 2.0) && w.len() as f64 <= walk_s, "{n}: {} windows, {walk_s} s", w.len());
        assert!(w.info.iter().all(|i| i.start_s >= t_first && i.start_s + 1.99 <= t_last + 1e-9));
        // Gravity on the accelerometer channels, field magnitude of the Earth on the magnetometer.
        let acc = w.inputs.chunks_exact(9).map(|r| (r[0].powi(2) + r[1].powi(2) + r[2].powi(2)).sqrt()).sum::<f32>() / (w.len() * 200) as f32;
        assert!((acc - 9.8).abs() < 0.5, "{acc}");
        assert!(w.targets.chunks_exact(2).all(|y| (y[0].hypot(y[1]) - 1.0).abs() < 1e-4));
        all.extend(&w).unwrap();
        // Walking speed in the attitude's frame: mostly forward, at a walking pace.
        let v = build_windows(&rec, n, &velocity).unwrap();
        // Velocity windows include the standing ones: one per second, no dropout in these logs.
        assert!(v.len() as f64 >= walk_s - 3.0 && v.len() >= w.len(), "{n}: {} velocity windows", v.len());
        let moving: Vec<&[f32]> = v.targets.chunks_exact(2).filter(|y| y[0].hypot(y[1]) > 0.3).collect();
        let mean = moving.iter().map(|y| y[0].hypot(y[1])).sum::<f32>() / moving.len() as f32;
        assert!(mean > 0.5 && mean < 2.0, "{n}: mean walking speed {mean}");
        let forward = moving.iter().filter(|y| y[0] > y[1].abs()).count();
        assert!(forward as f64 > 0.7 * moving.len() as f64, "{n}: {forward} of {} forward", moving.len());
    }
    let stats = fit_stats(&all).unwrap();
    assert!(stats.std.iter().all(|s| *s > 1e-4), "{:?}", stats.std);
}

/// `inav dataset` on a two-walk split: files written, standardisation from train only, and
/// byte-identical output on a second run.
#[test]
fn cli_writes_the_same_files_twice() {
    let Some(d) = shared::shared_data() else { return };
    let tmp = std::env::temp_dir().join(format!("inav-dataset-cli-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let split = tmp.join("split.json");
    std::fs::write(
        &split,
        r#"{"version":1,"root":"unused","experiments":{"b1":{"description":"two walks",
        "train":["ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz"],"val":[],
        "test":["ipin2023/IPIN2023_T3_TrainingTrial21_repetition03.txt.gz"]}}}"#,
    )
    .unwrap();
    let run = |out: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_inav"))
            .args(["dataset", "--split"])
            .arg(&split)
            .args(["--experiment", "b1", "--target", "velocity", "--channels", "6", "--data"])
            .arg(&d)
            .arg("--out")
            .arg(tmp.join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run("one");
    assert!(text.contains("train: ") && text.contains("val: 0 windows"), "{text}");
    run("two");
    for f in ["train_x.npy", "train_y.npy", "val_x.npy", "test_x.npy", "test_y.npy", "manifest.json"] {
        assert_eq!(std::fs::read(tmp.join("one").join(f)).unwrap(), std::fs::read(tmp.join("two").join(f)).unwrap(), "{f}");
    }
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(tmp.join("one/manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["standardization"]["mean"].as_array().unwrap().len(), 6);
    assert_eq!(manifest["target_names"][0], "v_forward_mps");
    let _ = std::fs::remove_dir_all(&tmp);
}
