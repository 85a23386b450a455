//! Any input, no panic: the readers and the streaming pipeline on arbitrary data.
#![cfg(not(target_arch = "wasm32"))]
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::nav::{FootSettings, FusedSettings, HandheldPdr, HandheldSettings, LearnedMethod, LearnedSettings, NavSettings, Navigate, Navigator};

/// The shipped learned model, loaded once for every case.
fn dl_velocity() -> std::sync::Arc<inertial_nav::model::learned_model::LearnedModel> {
    static MODEL: std::sync::OnceLock<std::sync::Arc<inertial_nav::model::learned_model::LearnedModel>> = std::sync::OnceLock::new();
    MODEL
        .get_or_init(|| {
            let w = include_bytes!("../../models/dl-velocity.safetensors");
            let m = include_str!("../../models/dl-velocity.json");
            std::sync::Arc::new(inertial_nav::model::learned_model::LearnedModel::load(w, m).unwrap())
        })
        .clone()
}
use inertial_nav::sample::{AccelSample, GyroSample, MagSample, Sample};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Lines that look like log records, with fields that may be numbers, text, NaN or missing.
fn log_line() -> impl Strategy<Value = String> {
    let field = prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just(String::new()),
        "[a-z]{1,4}",
        (-1000.0f64..1000.0).prop_map(|v| format!("{v:.4}")),
    ];
    let kind = prop_oneof![
        Just("ACCE"), Just("GYRO"), Just("MAGN"), Just("AHRS"), Just("POSI"), Just("WIFI"), Just("%"),
        Just("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)"),
        Just("# PyShoe"),
        Just("t_s,ax_mps2,ay_mps2,az_mps2,gx_rps,gy_rps,gz_rps,vicon_x_m,vicon_y_m,vicon_z_m,zv_shoe"),
        Just("Time,d:scaledAccelX,d:scaledAccelY,d:scaledAccelZ,d:scaledGyroX,d:scaledGyroY,d:scaledGyroZ,d:scaledMagX,d:scaledMagY,d:scaledMagZ"),
        Just("stride,x_m,y_m"),
        Just("0.01"),
    ];
    (kind, prop::collection::vec(field, 0..11), prop_oneof![Just(";"), Just(",")])
        .prop_map(|(k, f, sep)| format!("{k}{sep}{}", f.join(sep)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn readers_never_panic_on_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512), gz_head in any::<bool>()) {
        let mut b = bytes;
        if gz_head && b.len() >= 2 {
            b[0] = 0x1f;
            b[1] = 0x8b;
        }
        let _ = read_log(&b, &ReaderSettings::default());
        let _ = read_log(&b, &ReaderSettings { rate_hz: Some(f64::NAN), ..Default::default() });
        let _ = inertial_nav::io::pyshoe::read_with_truth(&b);
        let _ = inertial_nav::io::footprints::read(&b);
    }

    #[test]
    fn readers_never_panic_on_record_like_text(lines in prop::collection::vec(log_line(), 0..40), rate in prop_oneof![Just(None), any::<f64>().prop_map(Some)]) {
        let text = lines.join("\n");
        match read_log(text.as_bytes(), &ReaderSettings { rate_hz: rate, ..Default::default() }) {
            Ok(rec) => prop_assert!(rec.samples.windows(2).all(|w| w[0].t_s() <= w[1].t_s())),
            Err(e) => prop_assert!(e.line <= lines.len() + 1, "{e}"),
        }
        let _ = inertial_nav::io::footprints::read(text.as_bytes());
        if let Ok((_, truth)) = inertial_nav::io::pyshoe::read_with_truth(text.as_bytes()) {
            prop_assert!(truth.t_s.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn pipeline_never_panics_and_stays_finite(samples in prop::collection::vec((0u8..10, any::<f64>(), any::<[f64; 3]>(), 0.0f64..0.05), 0..300)) {
        let mut p = HandheldPdr::new(HandheldSettings::default()).unwrap();
        let mut t = 0.0;
        for (kind, wild_t, v, dt) in samples {
            // Mostly well-formed time, and for three kinds in ten any time at all (NaN, ±∞,
            // huge, negative, subnormal), one on each stream; values always anything.
            t += dt;
            let t_s = if kind >= 7 { wild_t } else { t };
            let v = Vector3::from(v);
            let s = match kind % 3 {
                0 => Sample::Accel(AccelSample { t_s, accel_mps2: v }),
                1 => Sample::Gyro(GyroSample { t_s, gyro_rps: v }),
                _ => Sample::Mag(MagSample { t_s, mag_ut: v }),
            };
            let before = p.state();
            if p.push(&s).is_err() {
                let after = p.state();
                prop_assert_eq!((after.x_m, after.y_m, after.steps), (before.x_m, before.y_m, before.steps));
                prop_assert_eq!(after.rejected, before.rejected + 1);
            }
            let q = p.attitude().quaternion_nwu();
            prop_assert!((q.norm() - 1.0).abs() < 1e-9);
            let st = p.state();
            prop_assert!(st.x_m.is_finite() && st.y_m.is_finite() && st.distance_m.is_finite());
        }
    }

    #[test]
    fn a_buildings_axis_of_anything_is_an_axis_or_none(dirs in prop::collection::vec((any::<f64>(), any::<f64>()), 0..50)) {
        if let Some(a) = inertial_nav::heading::axis::axis_of(&dirs) {
            prop_assert!((0.0..90.0).contains(&a.azimuth_deg) && (0.0..=1.0).contains(&a.concentration) && a.spread_deg >= 0.0 && a.n > 0, "{a:?}");
        }
    }

    #[test]
    fn every_method_rejects_without_changing_its_state(method in 0u8..6, samples in prop::collection::vec((0u8..10, any::<f64>(), any::<[f64; 3]>(), 0.0f64..0.01), 0..400)) {
        let mut nav = match method {
            0 => Navigator::new(&NavSettings::default()).unwrap(),
            1 => Navigator::new(&NavSettings::Foot(FootSettings::default())).unwrap(),
            2 => Navigator::with_model(&NavSettings::Learned(LearnedSettings::new(LearnedMethod::DlVelocity)), Some(dl_velocity())).unwrap(),
            // With a building's axis, so that its update is exercised too.
            3 => Navigator::new(&NavSettings::Fused(FusedSettings { building_axis: inertial_nav::nav::fused::BuildingAxisSettings { azimuth_deg: Some(33.0), ..Default::default() }, ..FusedSettings::default() })).unwrap(),
            // Foot-mounted with a ±2 rad/s gyroscope to rebuild and a 10 ms delay to pair across.
            5 => Navigator::new(&NavSettings::Foot(FootSettings { gyro_range_rps: 2.0, gyro_delay_s: Some(0.01), ..Default::default() })).unwrap(),
            _ => Navigator::with_model(&NavSettings::Fused(FusedSettings::default()), Some(dl_velocity())).unwrap(),
        };
        let mut t = 0.0;
        for (kind, wild, v, dt) in samples {
            t += dt;
            // Mostly plausible readings, and for three kinds in ten anything at all (time, values,
            // magnitudes), one on each stream: the accelerometer, the gyroscope, the magnetometer.
            let (t_s, v) = if kind >= 7 { (wild, Vector3::from(v)) } else { (t, Vector3::from(v).map(|x| x.clamp(-20.0, 20.0))) };
            let s = match kind % 3 {
                0 => Sample::Accel(AccelSample { t_s, accel_mps2: v }),
                1 => Sample::Gyro(GyroSample { t_s, gyro_rps: v }),
                _ => Sample::Mag(MagSample { t_s, mag_ut: v }),
            };
            let (before, tr) = (nav.state(), nav.trajectory().len());
            // Debug text: compares NaN fields (no time yet) as equal.
            let cov = nav.fused().map(|f| format!("{:?}", (f.position_covariance(), f.fused_diagnostics())));
            if nav.push(&s).is_err() {
                let after = nav.state();
                prop_assert_eq!(nav.fused().map(|f| format!("{:?}", (f.position_covariance(), f.fused_diagnostics()))), cov);
                prop_assert_eq!((after.x_m.to_bits(), after.y_m.to_bits(), after.steps, after.t_s.to_bits()), (before.x_m.to_bits(), before.y_m.to_bits(), before.steps, before.t_s.to_bits()));
                prop_assert_eq!(after.rejected, before.rejected + 1);
                prop_assert_eq!(nav.trajectory().len(), tr);
            }
            let st = nav.state();
            prop_assert_eq!(nav.diagnostics().rejections.total(), st.rejected);
            prop_assert!(st.x_m.is_finite() && st.y_m.is_finite() && st.distance_m.is_finite());
            if let Some(f) = nav.fused() {
                let c = f.position_covariance();
                // A covariance: finite, non-negative variances, |correlation| ≤ 1 (with rounding).
                prop_assert!(c.ee_m2.is_finite() && c.nn_m2.is_finite() && c.ee_m2 >= 0.0 && c.nn_m2 >= 0.0);
                prop_assert!(c.en_m2 * c.en_m2 <= c.ee_m2 * c.nn_m2 * (1.0 + 1e-9) + 1e-12);
                // The smoothed walk (of any state): the drawn path's length, finite points, and
                // covariances.
                if let Some(sm) = f.smoothed() {
                    prop_assert_eq!(sm.trajectory.len(), nav.trajectory().len());
                    prop_assert!(sm.trajectory.points().all(|p| p.x_m.is_finite() && p.y_m.is_finite()));
                    prop_assert!(sm.covariances.iter().all(|c| c.ee_m2.is_finite() && c.nn_m2.is_finite() && c.ee_m2 >= 0.0 && c.nn_m2 >= 0.0));
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any samples, non-finite ones included: never more out than in, at most a run and two
    /// at once, and whatever is held is released once the rate has been back for two samples.
    #[test]
    fn the_gyroscope_desaturator_takes_any_sample(range in prop_oneof![Just(0.0), Just(f64::NAN), 1.0f64..10.0], samples in prop::collection::vec((any::<f64>(), any::<[f64; 3]>(), -12.0f64..12.0), 0..300)) {
        use inertial_nav::signal::desaturate::{GyroDesaturator, ImuSample, MAX_RUN};
        let mut d = GyroDesaturator::new(range);
        let (mut pushed, mut out) = (0usize, 0usize);
        for (k, (wild, v, w)) in samples.iter().enumerate() {
            let t_s = if k % 17 == 5 { *wild } else { k as f64 * 0.005 };
            let s = ImuSample { t_s, accel_mps2: Vector3::from(*v), gyro_rps: Vector3::new(*w, -w / 2.0, 0.1), dt_s: 0.005 };
            let n = d.push(s);
            pushed += 1;
            out += n;
            prop_assert!(n <= MAX_RUN + 2);
            prop_assert!(out + d.pending() == pushed);
        }
        // The sample that ends a run is held for one more (the slope after the run).
        for t_s in [1e9, 1e9 + 0.005] {
            d.push(ImuSample { t_s, accel_mps2: Vector3::zeros(), gyro_rps: Vector3::zeros(), dt_s: 0.005 });
        }
        prop_assert!(d.pending() == 0, "{} held after two still samples", d.pending());
    }
}

/// The shipped model's network on both engines (tract only with the `tract` feature: `npm test`'s
/// native build leaves it out, and its wasm tests compare the two on random windows).
fn engines() -> &'static (inertial_nav::model::network::Network, Option<inertial_nav::model::network::Network>) {
    use inertial_nav::model::network::{Engine, Network};
    static NETS: std::sync::OnceLock<(Network, Option<Network>)> = std::sync::OnceLock::new();
    NETS.get_or_init(|| {
        let w = include_bytes!("../../models/dl-velocity.safetensors");
        let m = include_str!("../../models/dl-velocity.json");
        let tract = Network::load_with(w, Some(m), Engine::Tract);
        assert_eq!(tract.is_ok(), cfg!(feature = "tract"), "tract is there exactly with its feature");
        (Network::load_with(w, Some(m), Engine::Fused).unwrap(), tract.ok())
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Any window, no panic on either engine: a non-finite value is an error on both; finite
    /// values run on both, and within the standardised range's ±50 σ the two agree to 1e-4
    /// (relative; measured 2.4e-7 on the fixtures). Extremes (±1e30) may overflow to a
    /// non-finite output on either, but never panic.
    #[test]
    fn both_engines_take_any_window(
        base in prop::collection::vec(-3.0f32..3.0, 1200),
        spikes in prop::collection::vec((0usize..1200, prop_oneof![
            Just(f32::NAN), Just(f32::INFINITY), Just(1e30f32), Just(-1e30f32), Just(f32::MIN_POSITIVE / 2.0), -50.0f32..50.0,
        ]), 0..4),
    ) {
        let (fused, tract) = engines();
        let mut w = base;
        for (i, v) in &spikes {
            w[*i] = *v;
        }
        let f = fused.run(&w);
        let t = tract.as_ref().map(|t| t.run(&w));
        if w.iter().any(|v| !v.is_finite()) {
            prop_assert!(f.is_err() && t.as_ref().is_none_or(|t| t.is_err()));
        } else {
            let f = f.unwrap();
            if let Some(t) = t {
                let t = t.unwrap();
                if w.iter().all(|v| v.abs() <= 50.0) {
                    for (a, b) in f.iter().zip(&t) {
                        prop_assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "fused {:?}, tract {:?}", f, t);
                    }
                }
            }
        }
        // A window of the wrong length: an error, not a panic.
        prop_assert!(fused.run(&w[..w.len() - 1]).is_err());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// The carrying-position recogniser takes any sample: a non-finite one or one back in time
    /// changes nothing, and every window it reports has finite features.
    #[test]
    fn the_carry_recogniser_takes_any_sample(samples in prop::collection::vec((any::<bool>(), any::<f64>(), any::<[f64; 3]>(), 0.0f64..0.05), 0..600)) {
        use inertial_nav::steps::{CarryClassifier, CarrySettings};
        let mut c = CarryClassifier::new(CarrySettings::default()).unwrap();
        let mut t = 0.0;
        for (wild, wt, v, dt) in samples {
            t += dt;
            let (t_s, a) = if wild { (wt, Vector3::from(v)) } else { (t, Vector3::from(v).map(|x| x.clamp(-50.0, 50.0))) };
            let before = format!("{c:?}");
            let out = c.update(t_s, &a);
            if !t_s.is_finite() || a.iter().any(|x| !(x.abs() <= CarryClassifier::MAX_ACCEL_MPS2)) {
                prop_assert!(out.is_none());
                prop_assert_eq!(format!("{c:?}"), before);
            }
            if let Some((f, _)) = out {
                prop_assert!(f.tilt_deg.is_finite() && f.wobble_deg.is_finite() && f.spread_mps2.is_finite(), "{:?}", f);
            }
        }
    }
}
