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


/// The floor plan reader on the bytes (as text), in each coordinate mode; a plan that reads is
/// queried (walkable, walls, nearest walkable ground, longitude/latitude both ways) at points
/// taken from the bytes and from its own extent, and a map-aided walk is started on it.
pub fn plan(data: &[u8]) {
    use inertial_nav::map::geojson::{Coordinates, ReadSettings};
    use inertial_nav::map::FloorPlan;
    let text = String::from_utf8_lossy(data);
    for coordinates in [Coordinates::Auto, Coordinates::LonLat, Coordinates::Metres] {
        let Ok(plan) = FloorPlan::from_geojson(&text, &ReadSettings { coordinates, open_names: vec!["open".into()] }) else { continue };
        let (lo, hi) = (plan.min_m(), plan.max_m());
        assert!(lo.0 <= hi.0 && lo.1 <= hi.1, "extent {lo:?} {hi:?}");
        let f = |i: usize| data.get(i).map_or(0.5, |b| f64::from(*b) / 255.0);
        let pts = [(lo.0, lo.1), (hi.0, hi.1), (lo.0 + f(0) * (hi.0 - lo.0), lo.1 + f(1) * (hi.1 - lo.1)), (f64::NAN, 0.0), (f64::INFINITY, -1e300), (-1e9, 1e9)];
        for &(x, y) in &pts {
            let _ = plan.is_walkable(x, y);
            if let Some((u, v)) = plan.nearest_walkable(x, y, 5.0 + 20.0 * f(2)) {
                assert!(plan.is_walkable(u, v), "nearest walkable ({u}, {v}) is not walkable");
            }
            for &(u, v) in &pts {
                let _ = plan.crosses_wall((x, y), (u, v));
            }
            if let Some((lon, lat)) = plan.to_lonlat(x, y) {
                let _ = plan.from_lonlat(lon, lat);
            }
        }
        let _ = plan.dominant_azimuth_deg();
        if let Some(d) = plan.declination_deg(2022.0 + 10.0 * f(5)) {
            assert!(d.is_finite() && d.abs() <= 180.0, "declination {d}");
        }
        let _ = plan.shifted(f(3) * 10.0 - 5.0, f(4) * 10.0 - 5.0);
        // A walk started there: refused (off the plan, not finite) or started, never a panic.
        let settings = NavSettings::Map(inertial_nav::nav::MapSettings { particles: inertial_nav::nav::ParticleSettings { particles: 50, history_steps: 8, ..Default::default() }, ..Default::default() });
        if let Ok(mut nav) = Navigator::with_map(&settings, None, std::sync::Arc::new(plan)) {
            if let Some(m) = nav.map_mut() {
                let (x, y) = pts[2];
                let _ = m.start(inertial_nav::nav::MapStart { x_m: x, y_m: y, heading: inertial_nav::nav::StartHeading::Unknown });
            }
            for k in 0..200 {
                let t = f64::from(k) * 0.01;
                let _ = nav.push(&Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.3 * (t * 11.0).sin(), 5.6 + 3.0 * (t * 11.3).sin(), 8.0) }));
                let _ = nav.push(&Sample::Gyro(GyroSample { t_s: t, gyro_rps: Vector3::new(0.0, 0.0, 0.3) }));
            }
            let _ = nav.trail();
        }
    }
}
