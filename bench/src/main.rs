//! Native timings for `npm run bench` (bench/bench.mjs prints them beside the wasm ones, as
//! ratios measured in the same run): a Madgwick MARG update, one model window, whole-method
//! replays of a log (parsing timed apart), and the floor stage's share of a replay. Prints one
//! JSON object.
//!
//! `cargo run --release --manifest-path bench/Cargo.toml -- [IPIN_LOG]`
use inertial_nav::attitude::madgwick::{InitialAttitude, Madgwick, MadgwickSettings};
use inertial_nav::floor::{AltimeterSettings, FloorSettings, LiftSettings};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::model::learned_model::LearnedModel;
use inertial_nav::model::network::{Engine, Network};
use inertial_nav::model::weights::Weights;
use inertial_nav::nav::{FusedSettings, LearnedMethod, LearnedSettings, NavSettings, Navigator, Replay};
use inertial_nav::sample::Sample;
use nalgebra::Vector3;
use std::sync::Arc;
use std::time::Instant;

/// The benchmark's sample sequence (the same formula as bench.mjs): a phone bouncing and turning.
fn sample(i: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let t = i as f64 * 0.01;
    let g = [0.3 * (1.3 * t).sin(), 0.2 * (0.7 * t).cos(), 0.5 * (0.31 * t).sin()];
    let a = [0.4 * (11.3 * t).sin(), 0.3 * (5.1 * t).cos(), 9.81 + 2.0 * (11.3 * t).sin()];
    let m = [20.0 + (0.2 * t).sin(), 2.0 * (0.3 * t).cos(), -40.0];
    (g, a, m)
}

/// Best of `runs` of `f`, seconds.
fn best(runs: usize, mut f: impl FnMut()) -> f64 {
    (0..runs).map(|_| {
        let t0 = Instant::now();
        f();
        t0.elapsed().as_secs_f64()
    }).fold(f64::INFINITY, f64::min)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n = 200_000;
    let samples: Vec<_> = (0..n).map(sample).collect();
    let settings = MadgwickSettings { beta: 0.1, initial: InitialAttitude::Identity, ..Default::default() };
    let mut sink = 0.0;
    let madgwick_s = best(7, || {
        let mut f = Madgwick::new(settings);
        for (g, a, m) in &samples {
            let _ = f.update(&Vector3::from(*g), &Vector3::from(*a), Some(&Vector3::from(*m)), 0.01);
        }
        sink += f.quaternion_nwu().w;
    });

    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let model = LearnedModel::load(&std::fs::read(root.join("models/dl-velocity.safetensors")).unwrap(), &std::fs::read_to_string(root.join("models/dl-velocity.json")).unwrap()).unwrap();
    let len = 200 * 6;
    let window: Vec<f32> = (0..len).map(|i| ((i * 7919 % 1000) as f32 / 500.0) - 1.0).collect();
    let window_ms = |net: &Network| {
        let mut out = vec![0f32; net.n_out()];
        let mut scratch = net.scratch();
        for _ in 0..20 {
            net.run_with(&mut scratch, &window, &mut out).unwrap();
        }
        median((0..200).map(|_| {
            let t0 = Instant::now();
            net.run_with(&mut scratch, &window, &mut out).unwrap();
            t0.elapsed().as_secs_f64() * 1000.0
        }).collect())
    };
    let fused_ms = window_ms(model.network());
    let weights = Weights::from_bytes(&std::fs::read(root.join("models/dl-velocity.safetensors")).unwrap()).unwrap();
    let tract_ms = window_ms(&Network::with_engine(&weights, Engine::Tract).unwrap());

    let mut replays = serde_json::Map::new();
    let mut floor_stage = serde_json::Value::Null;
    if let Some(log) = std::env::args().nth(1) {
        let bytes = std::fs::read(&log).unwrap();
        let parse_s = best(5, || {
            sink += read_log(&bytes, &ReaderSettings::default()).unwrap().samples.len() as f64;
        });
        let rec = read_log(&bytes, &ReaderSettings::default()).unwrap();
        let (t0, t1) = rec.time_span_s().unwrap();
        let model = Arc::new(model);
        for (name, s) in [
            ("pdr", NavSettings::default()),
            ("fused", NavSettings::Fused(FusedSettings::default())),
            ("dl-velocity", NavSettings::Learned(LearnedSettings::new(LearnedMethod::DlVelocity))),
        ] {
            // The model only where the method needs it (`fused` with a model would be `fused-dl`).
            let m = matches!(s, NavSettings::Learned(_)).then(|| model.clone());
            let nav_s = best(3, || {
                let nav = Navigator::with_model(&s, m.clone()).unwrap();
                sink += Replay::run_navigator(&rec, nav, |_, _| {}).summary().distance_m;
            });
            replays.insert(name.into(), serde_json::json!({ "samples": rec.samples.len(), "duration_s": t1 - t0, "parse_s": parse_s, "navigate_s": nav_s }));
        }
        // The floor stage's cost in the `pdr` replay: with the barometer (the altimeter on its
        // samples), without it (the lift detector on every accelerometer sample), and the peer
        // without either (no barometer, the lift detector off).
        let mut no_baro = rec.clone();
        no_baro.samples.retain(|x| !matches!(x, Sample::Pressure(_)));
        let run = |r: &inertial_nav::sample::Recording, lift: bool| {
            let mut nav = Navigator::default();
            nav.set_floor_settings(AltimeterSettings::default(), FloorSettings::default(), LiftSettings { enabled: lift, ..LiftSettings::default() }).unwrap();
            Replay::run_navigator(r, nav, |_, _| {}).summary().distance_m
        };
        let (mut none_s, mut lift_s, mut baro_s) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        // Interleaved, so that the machine's speed of the moment is shared.
        for _ in 0..5 {
            none_s = none_s.min(best(1, || sink += run(&no_baro, false)));
            lift_s = lift_s.min(best(1, || sink += run(&no_baro, true)));
            baro_s = baro_s.min(best(1, || sink += run(&rec, true)));
        }
        floor_stage = serde_json::json!({ "none_s": none_s, "lift_s": lift_s, "barometer_s": baro_s });
    }
    println!("{}", serde_json::json!({
        "madgwick_ns_per_update": madgwick_s / n as f64 * 1e9,
        "model_window_ms": fused_ms,
        "model_window_tract_ms": tract_ms,
        "replays": replays,
        "floor_stage": floor_stage,
        "sink": sink,
    }));
}
