// The fuzz targets' bodies, shared by `fuzz/` (cargo-fuzz, nightly) and the stable corpus
// replay in `tests/native/fuzz_corpus.rs`: what a target does with its bytes is written once.
// Each must return without panicking for every input; assertions here are invariants.
#![allow(dead_code)]

use inertial_nav::io::{detect_kind, footprints, pyshoe, read_log, ReaderSettings};
use inertial_nav::model::learned_model::LearnedModel;
use inertial_nav::model::weights::Weights;
use inertial_nav::nav::{FootSettings, FusedSettings, NavSettings, Navigate, Navigator};
use inertial_nav::sample::{AccelSample, GyroSample, MagSample, Sample};
use nalgebra::Vector3;

/// Every log reader on the bytes: samples come out in time order or an error names a line.
pub fn readers(data: &[u8]) {
    let _ = detect_kind(data);
    let _ = inertial_nav::io::msindoor::android_gyro_bias(data);
    for skip in [false, true] {
        // The raw gyroscope with the lenient reader (ms-indoor only; the others ignore it).
        if let Ok(rec) = read_log(data, &ReaderSettings { rate_hz: Some(100.0), skip_bad_lines: skip, raw_gyro: skip }) {
            if rec.kind == inertial_nav::sample::LogKind::Session {
                // A session keeps the order in which the live navigator got its events; replaying
                // it must not panic whatever they hold.
                let _ = inertial_nav::nav::Replay::run(&rec, &NavSettings::default());
            } else {
                assert!(rec.samples.windows(2).all(|w| w[0].t_s() <= w[1].t_s()));
            }
        }
    }
    if let Ok((_, truth)) = pyshoe::read_with_truth(data) {
        assert_eq!(truth.t_s.len(), truth.position_m.len());
    }
    let _ = footprints::read(data);
}

/// The model loader on fuzzed weights (with the shipped metadata) and fuzzed metadata (with the
/// shipped weights): an error or a model, never a panic inside tract.
pub fn model(data: &[u8]) {
    const WEIGHTS: &[u8] = include_bytes!("../../models/dl-velocity.safetensors");
    const METADATA: &str = include_str!("../../models/dl-velocity.json");
    let _ = Weights::from_bytes(data);
    let _ = LearnedModel::load(data, METADATA);
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = LearnedModel::load(WEIGHTS, text);
    }
    // The shipped file with the fuzz bytes written over its start: a damaged real file.
    let mut damaged = WEIGHTS.to_vec();
    let n = data.len().min(damaged.len());
    damaged[..n].copy_from_slice(&data[..n]);
    let _ = LearnedModel::load(&damaged, METADATA);
}

/// The streaming API: the bytes as a sequence of samples (kind, time, three values, 25 bytes
/// each) into `pdr`, `fused` and the foot tracker; a rejected sample leaves the state as it was.
pub fn stream(data: &[u8]) {
    let methods = [NavSettings::default(), NavSettings::Fused(FusedSettings::default()), NavSettings::Foot(FootSettings::default())];
    for settings in &methods {
        let mut nav = Navigator::new(settings).expect("default settings are valid");
        for chunk in data.chunks_exact(25) {
            let f = |i: usize| f64::from_le_bytes(chunk[1 + 8 * i..9 + 8 * i].try_into().unwrap_or([0; 8]));
            // Times from the bytes, squeezed to a plausible clock most of the time.
            let t_s = f(0);
            let v = Vector3::new(f(1) as f32 as f64, f(2) as f32 as f64, chunk[24] as f64 - 128.0);
            let s = match chunk[0] % 3 {
                0 => Sample::Accel(AccelSample { t_s, accel_mps2: v }),
                1 => Sample::Gyro(GyroSample { t_s, gyro_rps: v * 0.01 }),
                _ => Sample::Mag(MagSample { t_s, mag_ut: v }),
            };
            let before = nav.state();
            if nav.push(&s).is_err() {
                let after = nav.state();
                assert_eq!((after.steps, after.x_m.to_bits(), after.y_m.to_bits()), (before.steps, before.x_m.to_bits(), before.y_m.to_bits()));
            }
            let st = nav.state();
            assert!(st.steps >= before.steps, "the step count never decreases");
        }
    }
}

/// The live W3C path and the recording format: the bytes as W3C events (kind, time, values;
/// 33 bytes each, a `null` where a byte says so) into a recording live navigator; the recording,
/// read back and replayed, gives the live trajectory bit for bit, whatever the events hold.
pub fn live(data: &[u8]) {
    use inertial_nav::io::session::{read, SessionEvent, SessionHeader};
    use inertial_nav::live::{LiveNavigator, LiveSettings};
    use inertial_nav::w3c::{Acceleration, AccelSign, DeviceMotion, DeviceOrientation, GenericReading, RotationRate};
    for settings in [NavSettings::default(), NavSettings::Fused(FusedSettings::default())] {
        let sign = if data.first().is_some_and(|b| b & 1 == 1) { AccelSign::Inverted } else { AccelSign::Spec };
        let mut live = LiveNavigator::new(Navigator::new(&settings).expect("valid"), LiveSettings { accel_sign: sign, ..Default::default() }).expect("valid");
        live.start_recording(SessionHeader::default(), 1 << 16).expect("header fits");
        let mut file = Vec::new();
        for chunk in data.chunks_exact(33) {
            let f = |i: usize| f64::from_le_bytes(chunk[1 + 8 * i..9 + 8 * i].try_into().unwrap_or([0; 8]));
            let t_ms = f(0);
            let (a, b, c) = (f(1) as f32 as f64, f(2) as f32 as f64, f(3) as f32 as f64);
            let null = |bit: u8, v: f64| (chunk[0] & bit == 0).then_some(v);
            let e = match chunk[0] % 5 {
                0 => SessionEvent::Motion(DeviceMotion {
                    t_ms,
                    accel_including_gravity_mps2: Acceleration::from_components(null(8, a), null(16, b), null(32, c)),
                    rotation_rate_dps: RotationRate::from_components(null(64, a * 10.0), null(128, b), Some(c)),
                    interval_ms: Some(16.0),
                }),
                1 => SessionEvent::Orientation(DeviceOrientation { t_ms, alpha_deg: null(8, a), beta_deg: Some(b), gamma_deg: Some(c), absolute: chunk[0] & 16 != 0, webkit_compass_heading_deg: null(32, a) }),
                2 => SessionEvent::Generic(GenericReading::Accelerometer { t_ms, xyz: [a, b, c] }),
                3 => SessionEvent::Generic(GenericReading::AbsoluteOrientation { t_ms, xyzw: [a, b, c, 0.5] }),
                _ => SessionEvent::Visibility { t_ms, hidden: chunk[0] & 8 != 0 },
            };
            let before = live.navigator().state();
            live.event(&e);
            assert!(live.navigator().state().steps >= before.steps, "the step count never decreases");
            file.extend(live.take_recording().expect("recording"));
        }
        // The header comes with the first chunk, events or not.
        file.extend(live.stop_recording().expect("recording"));
        let rec = read(&file).expect("a recording reads back");
        let replay = inertial_nav::nav::Replay::run(&rec, &settings).expect("valid");
        let a: Vec<_> = live.navigator().trajectory().points().map(|p| (p.t_s.to_bits(), p.x_m.to_bits(), p.y_m.to_bits())).collect();
        let b: Vec<_> = replay.navigator.trajectory().points().map(|p| (p.t_s.to_bits(), p.x_m.to_bits(), p.y_m.to_bits())).collect();
        assert_eq!(a, b, "the recording replays to the live trajectory");
    }
}

