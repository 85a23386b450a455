//! The core compiled to wasm and run by wasm-bindgen-test in headless Node: the same
//! known-answer checks as the native suite, so that wasm and native agree.
#![cfg(target_arch = "wasm32")]
use wasm_bindgen_test::*;

include!("common/known_answer.rs");

#[wasm_bindgen_test]
fn synthetic_walk_known_answer_in_wasm() {
    synthetic_known_answer();
}

#[wasm_bindgen_test]
fn malformed_log_is_an_error_with_a_line_in_wasm() {
    let e = inertial_nav::io::read_log(b"% header\nACCE;0.1;1.0;abc;0;9.8;3\n", &Default::default()).unwrap_err();
    assert_eq!(e.line, 2);
    assert!(e.to_string().starts_with("line 2:"));
}

/// A number field of a plain JS object (`state()`).
fn field(obj: &wasm_bindgen::JsValue, key: &str) -> f64 {
    js_sys::Reflect::get(obj, &key.into()).unwrap().as_f64().unwrap_or_else(|| panic!("{key} is not a number"))
}

#[wasm_bindgen_test]
fn navigator_rejects_missing_values_without_panicking() {
    let mut nav = inertial_nav::wasm::Navigator::new();
    assert!(!nav.push_device_motion(None, None, None, None, None, None, None, None), "an empty event pushes nothing");
    assert_eq!(field(&nav.state(), "rejected"), 0.0);
    assert!(nav.push_device_motion(Some(0.0), Some(0.0), Some(5.0), Some(8.0), Some(0.0), Some(0.0), Some(0.0), None));
    assert!(!nav.push_device_motion(Some(10.0), Some(f64::NAN), Some(5.0), Some(8.0), Some(0.0), Some(0.0), Some(0.0), None));
    assert_eq!(field(&nav.state(), "rejected"), 1.0, "the NaN accelerometer sample");
    // A missing component within a present part is rejected and counted, not dropped.
    assert!(!nav.push_device_motion(Some(20.0), Some(0.0), None, Some(9.8), Some(0.0), Some(0.0), Some(0.0), None));
    assert_eq!(field(&nav.state(), "rejected"), 2.0);
    // No gyroscope (rotationRate null): accelerometer-only navigation, accepted.
    assert!(nav.push_device_motion(Some(30.0), Some(0.0), Some(5.0), Some(8.0), None, None, None, None));
    assert_eq!(field(&nav.state(), "rejected"), 2.0);
    assert!(!nav.push_device_motion(None, Some(0.0), Some(5.0), Some(8.0), None, None, None, None), "no time stamp");
}

#[wasm_bindgen_test]
fn navigator_heading_turns_with_a_gamma_rate_about_z() {
    // Phone flat, face up; rotationRate.gamma = 90 deg/s (about z, out of the screen) for 1 s at
    // 100 Hz: counter-clockwise seen from above, so heading_deg (CCW from east) grows by ~90.
    let mut nav = inertial_nav::wasm::Navigator::new();
    let mut first = None;
    for i in 0..=100 {
        let t_ms = 1000.0 + 10.0 * i as f64;
        assert!(nav.push_device_motion(Some(t_ms), Some(0.0), Some(0.0), Some(9.81), Some(0.0), Some(0.0), Some(90.0), None));
        // The first heading once the attitude has one (the default, fused, has none before).
        first = first.or(Some(field(&nav.state(), "heading_deg")).filter(|h| h.is_finite()));
    }
    let turn = (field(&nav.state(), "heading_deg") - first.unwrap() + 540.0).rem_euclid(360.0) - 180.0;
    assert!((turn - 90.0).abs() < 2.0, "heading turned by {turn}°");

    // The same rate as alpha (about x) pitches the phone up and leaves the heading alone.
    let mut nav = inertial_nav::wasm::Navigator::new();
    let mut first = None;
    for i in 0..=100 {
        let t_ms = 1000.0 + 10.0 * i as f64;
        assert!(nav.push_device_motion(Some(t_ms), Some(0.0), Some(0.0), Some(9.81), Some(90.0), Some(0.0), Some(0.0), None));
        // The first heading once the attitude has one (the default, fused, has none before).
        first = first.or(Some(field(&nav.state(), "heading_deg")).filter(|h| h.is_finite()));
    }
    let turn = (field(&nav.state(), "heading_deg") - first.unwrap() + 540.0).rem_euclid(360.0) - 180.0;
    assert!(turn.abs() < 2.0, "alpha turned the heading by {turn}°");
}

#[wasm_bindgen_test]
fn navigator_takes_device_orientation_events() {
    let mut nav = inertial_nav::wasm::Navigator::new();
    assert!(!nav.push_device_orientation(Some(0.0), None, None, None, None, None), "no angles: nothing pushed");
    assert!(nav.push_device_orientation(Some(10.0), Some(90.0), Some(45.0), Some(0.0), Some(true), None));
    assert!(nav.push_device_orientation(Some(20.0), Some(10.0), Some(0.0), Some(0.0), Some(false), Some(30.0)));
    assert!(!nav.push_device_orientation(None, Some(10.0), Some(0.0), Some(0.0), None, None), "no time stamp");
    assert_eq!(field(&nav.state(), "rejected"), 1.0);
}

#[wasm_bindgen_test]
fn navigator_options_are_checked() {
    use inertial_nav::wasm::Navigator;
    let opts = |json: &str| js_sys::JSON::parse(json).unwrap();
    assert!(Navigator::with_options(None).is_ok());
    assert!(Navigator::with_options(Some(opts(r#"{"step_length_m": 0.65, "variant": "imu", "step_detector": "windowed", "accel_sign": "inverted"}"#))).is_ok());
    // The camelCase names of earlier versions stay accepted.
    assert!(Navigator::with_options(Some(opts(r#"{"stepLengthM": 0.65, "stepDetector": "windowed", "accelSign": "spec"}"#))).is_ok());
    for bad in [r#"{"step_length_m": -1}"#, r#"{"accel_sign": "upside-down"}"#, r#"{"variant": "x"}"#, r#"{"typo": 1}"#, r#"{"beta": "fast"}"#, "42"] {
        assert!(Navigator::with_options(Some(opts(bad))).is_err(), "{bad}");
    }
}

#[wasm_bindgen_test]
fn navigator_foot_mode_goes_through_the_same_contract() {
    use inertial_nav::wasm::Navigator;
    let opts = |json: &str| js_sys::JSON::parse(json).unwrap();
    let mut nav = Navigator::with_options(Some(opts(r#"{"mode": "foot"}"#))).unwrap();
    let walk = inertial_nav::foot::synthetic_walk::foot_walk(&Default::default());
    for s in &walk.recording.samples {
        match s {
            inertial_nav::sample::Sample::Accel(a) => {
                nav.push_accel(a.t_s, a.accel_mps2.x, a.accel_mps2.y, a.accel_mps2.z);
            }
            inertial_nav::sample::Sample::Gyro(g) => {
                nav.push_gyro(g.t_s, g.gyro_rps.x, g.gyro_rps.y, g.gyro_rps.z);
            }
            _ => {}
        }
    }
    assert_eq!(field(&nav.state(), "steps"), 13.0, "12 strides and the initial stance");
    for bad in [r#"{"mode": "foot", "step_length_m": 0.7}"#, r#"{"mode": "bicycle"}"#] {
        assert!(Navigator::with_options(Some(opts(bad))).is_err(), "{bad}");
    }
}

include!("common/model_parity.rs");

#[wasm_bindgen_test]
fn model_equals_onnxruntime_in_wasm() {
    let worst = model_parity();
    assert!(worst <= 1e-4);
}

/// The fused kernel against tract's graph on random windows, in the package's own build (the
/// native tests of `npm test` are built without tract): within ±3 σ plus a few spikes up to ±50 σ,
/// the two agree to 1e-4 (relative), and a non-finite value is an error on both.
#[wasm_bindgen_test]
fn fused_equals_tract_on_random_windows_in_wasm() {
    use inertial_nav::model::network::{Engine, Network};
    let (w, m) = (MODELS[1].1, MODELS[1].2);
    let fused = Network::load_with(w, Some(m), Engine::Fused).unwrap();
    let tract = Network::load_with(w, Some(m), Engine::Tract).unwrap();
    let n = fused.architecture().window * fused.architecture().in_channels;
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    for case in 0..32 {
        let mut window: Vec<f32> = (0..n).map(|_| 6.0 * next() - 3.0).collect();
        for _ in 0..case % 4 {
            let i = (next() * n as f32) as usize % n;
            window[i] = 100.0 * next() - 50.0;
        }
        let (f, t) = (fused.run(&window).unwrap(), tract.run(&window).unwrap());
        for (a, b) in f.iter().zip(&t) {
            assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "case {case}: fused {f:?}, tract {t:?}");
        }
        window[case * 37 % n] = if case % 2 == 0 { f32::NAN } else { f32::INFINITY };
        assert!(fused.run(&window).is_err() && tract.run(&window).is_err(), "case {case}");
    }
}

#[wasm_bindgen_test]
fn bad_model_files_are_errors_in_wasm() {
    model_bad_inputs();
}

#[wasm_bindgen_test]
fn shipped_models_load_in_wasm() {
    shipped_models_load();
}

/// The shipped generalising model navigates the synthetic walk in wasm through the JS glue, and
/// a bad model is a thrown error that leaves PDR working.
#[wasm_bindgen_test]
fn dl_velocity_runs_in_wasm() {
    use inertial_nav::wasm::{replay_synthetic, Navigator};
    let (w, m) = (MODELS[1].1, MODELS[1].2);
    let r = replay_synthetic(None, Some(w.to_vec()), Some(m.to_string())).ok().expect("dl-velocity replays");
    let s = r.summary();
    assert!(field(&s, "distance_m") > 10.0, "it moves");
    assert!(Navigator::with_model(wasm_bindgen::JsValue::UNDEFINED, &w[..w.len() / 2], m).is_err());
    assert!(Navigator::with_model(wasm_bindgen::JsValue::UNDEFINED, w, "{}").is_err());
    assert!(replay_synthetic(None, None, None).is_ok(), "PDR unaffected");
}

#[wasm_bindgen_test]
fn model_glue_throws_on_a_truncated_file() {
    use inertial_nav::wasm::Model;
    assert!(Model::new(&WEIGHTS[..1000], None, None).is_err());
    let m = Model::new(WEIGHTS, Some(METADATA.to_string()), None).ok().expect("the shipped model loads");
    assert_eq!((m.n_out(), m.engine().as_str()), (2, "fused"));
    assert_eq!(m.run(&[0.0; 200 * 9]).ok().expect("a zero window runs").len(), 2);
    let t = Model::new(WEIGHTS, Some(METADATA.to_string()), Some("tract".into())).ok().expect("on tract");
    assert_eq!(t.engine(), "tract");
    assert!(Model::new(WEIGHTS, None, Some("gpu".into())).is_err(), "an unknown engine throws");
    // A wrong window length: an error, not a panic.
    assert!(m.run(&[0.0; 7]).is_err() && t.run(&[0.0; 7]).is_err());
}

/// The fused filter runs in wasm through the JS options, alone and with the shipped model.
#[wasm_bindgen_test]
fn fused_runs_in_wasm() {
    use inertial_nav::wasm::replay_synthetic;
    let opts = || js_sys::JSON::parse(r#"{"method": "fused"}"#).unwrap();
    let pdr_nav = || inertial_nav::wasm::Navigator::with_options(Some(js_sys::JSON::parse(r#"{"method": "pdr"}"#).unwrap())).ok().expect("pdr navigator");
    let plain = replay_synthetic(Some(opts()), None, None).ok().expect("fused replays");
    let pdr = replay_synthetic(None, None, None).ok().expect("pdr replays");
    // Same steps and step lengths until a model measures the scale.
    assert!((field(&plain.summary(), "distance_m") - field(&pdr.summary(), "distance_m")).abs() < 1e-6);
    let (w, m) = (MODELS[1].1, MODELS[1].2);
    let with_model = replay_synthetic(Some(opts()), Some(w.to_vec()), Some(m.to_string())).ok().expect("fused with dl-velocity replays");
    assert!(field(&with_model.summary(), "distance_m") > 10.0);
    // The live navigator reports its covariance (null for a method without one).
    let nav = inertial_nav::wasm::Navigator::with_options(Some(opts())).ok().expect("fused navigator");
    assert!(!nav.covariance().is_null());
    assert_eq!(field(&nav.covariance(), "ee_m2"), 0.0);
    assert!(pdr_nav().covariance().is_null());
    // Its diagnostics: no absolute heading yet, nothing turned (null and 0 for pdr).
    let d = nav.fused_diagnostics();
    let heading_fixed = js_sys::Reflect::get(&d, &"heading_fixed".into()).unwrap();
    assert_eq!(heading_fixed.as_bool(), Some(false));
    assert_eq!(field(&d, "frame_turned_deg"), 0.0);
    assert_eq!(nav.frame_turned_rad(), 0.0);
    assert!(pdr_nav().fused_diagnostics().is_null() && pdr_nav().frame_turned_rad() == 0.0);
    // No walk yet, or a method without a smoother: an empty smoothed walk, not a throw.
    assert!(nav.smoothed_trajectory().is_empty() && pdr_nav().smoothed_trajectory().is_empty());
    // A reference point: the relative covariance from then on (null before, and for pdr).
    let mut nav = nav;
    assert!(nav.relative_covariance().is_null());
    assert!(nav.mark_reference());
    assert_eq!(field(&nav.relative_covariance(), "ee_m2"), 0.0);
    assert!(!pdr_nav().mark_reference() && pdr_nav().relative_covariance().is_null());
    // The building's axis is a fused option: refused out of range or for another method.
    let with = |o: &str| inertial_nav::wasm::Navigator::with_options(Some(js_sys::JSON::parse(o).unwrap())).is_ok();
    assert!(with(r#"{"method": "fused", "building_axis_deg": 66.3, "buildingAxisSdDeg": 2}"#));
    assert!(!with(r#"{"method": "fused", "building_axis_deg": 1000}"#) && !with(r#"{"method": "fused", "building_axis_sd_deg": 0}"#));
    assert!(!with(r#"{"method": "pdr", "building_axis_deg": 10}"#) && !with(r#"{"mode": "foot", "building_axis_deg": 10}"#));
    // Without a method, the default without the model: fused (the option applies; a covariance).
    assert!(with(r#"{"building_axis_deg": 10}"#));
    assert!(!inertial_nav::wasm::Navigator::new().covariance().is_null() && !inertial_nav::wasm::Navigator::new().fused_diagnostics().is_null());
}

/// A floor plan through the JS API: read, a replay of the synthetic walk on its plan, a live
/// navigator started on it; bad plans, options and starts throw and change nothing.
#[wasm_bindgen_test]
fn map_aided_navigation_runs_in_wasm() {
    use inertial_nav::wasm::{replay_synthetic_on_plan, JsFloorPlan, Navigator};
    let plan = JsFloorPlan::synthetic();
    let d = plan.diagnostics();
    assert!(field(&d, "obstacles") > 10.0 && field(&d, "walkable_share") > 0.05 && field(&d, "walkable_share") < 0.6);
    // Its place (about 49.46° N, 11.05° E) gives the World Magnetic Model's declination: 4.23° at
    // 2026.0 (pygeomag, scripts/wmm_reference.py); a year the model does not cover gives none.
    let d = plan.declination_deg(Some(2026.0)).expect("a plan in lon/lat has a place");
    assert!((d - 4.23).abs() < 0.1, "{d}");
    assert!(plan.declination_deg(Some(2019.0)).is_none());
    assert!(JsFloorPlan::from_geojson("not json", None).is_err());
    assert!(JsFloorPlan::from_geojson(r#"{"type":"FeatureCollection","features":[]}"#, None).is_err(), "no walkable area");
    assert!(JsFloorPlan::from_geojson(r#"{"type":"FeatureCollection","features":[]}"#, Some(js_sys::JSON::parse(r#"{"coordinates": "feet"}"#).unwrap())).is_err());
    // The demo: the synthetic walk on its plan, scored at its landmarks in the plan's frame.
    let mut r = replay_synthetic_on_plan(&plan, Some(js_sys::JSON::parse(r#"{"method": "fused"}"#).unwrap()), None, None).ok().expect("replays on the plan");
    let errors = r.landmark_errors();
    assert!(!errors.is_empty() && errors.iter().all(|e| e.is_finite() && *e < 3.0), "{errors:?}");
    assert!(!js_sys::Reflect::get(&r.map_diagnostics(), &"started".into()).unwrap().is_falsy());
    assert_eq!(r.particles().len(), 3 * 1000);
    assert!(r.smoothed_path().len() > 30);
    // The path lies on walkable ground (its end, and most of it).
    let path = r.path();
    let on = path.chunks_exact(3).filter(|p| plan.is_walkable(p[1], p[2])).count();
    assert!(on * 10 >= 9 * path.len() / 3, "{on} of {} points on walkable ground", path.len() / 3);
    assert!(r.place_on(&plan));
    // Options: particles and a declination only with a plan, checked.
    assert!(Navigator::with_options(Some(js_sys::JSON::parse(r#"{"particles": {"particles": 100}}"#).unwrap())).is_err());
    assert!(Navigator::with_plan(&plan, Some(js_sys::JSON::parse(r#"{"particles": {"particles": 5}}"#).unwrap()), None, None).is_err());
    assert!(Navigator::with_plan(&plan, Some(js_sys::JSON::parse(r#"{"particles": {"particlez": 100}}"#).unwrap()), None, None).is_err());
    assert!(Navigator::with_plan(&plan, Some(js_sys::JSON::parse(r#"{"mode": "foot"}"#).unwrap()), None, None).is_err());
    // Live: a start off the plan throws and leaves the navigator unstarted; a good one starts it.
    let mut nav = Navigator::with_plan(&plan, Some(js_sys::JSON::parse(r#"{"method": "pdr", "particles": {"particles": 200}}"#).unwrap()), None, None).ok().expect("navigator on a plan");
    assert!(nav.particles().is_empty() && nav.covariance().is_null());
    assert!(nav.start_on_plan(js_sys::JSON::parse(r#"{"x_m": -1000, "y_m": 0}"#).unwrap()).is_err());
    assert!(nav.start_on_plan(js_sys::JSON::parse(r#"{"x_m": 1}"#).unwrap()).is_err());
    assert!(nav.start_on_plan(js_sys::JSON::parse(r#"{"x_m": 1, "y_m": 1, "heading": "known"}"#).unwrap()).is_err());
    assert!(nav.particles().is_empty());
    let lm = r.landmarks();
    let started = nav.start_on_plan(js_sys::JSON::parse(&format!(r#"{{"x_m": {}, "y_m": {}, "heading_deg": 90}}"#, lm[0], lm[1])).unwrap()).ok().expect("starts");
    assert!(field(&started, "snapped_m") < 0.5);
    assert_eq!(nav.particles().len(), 600);
    assert!(!nav.covariance().is_null() && !nav.map_diagnostics().is_null());
    assert!(nav.set_plan(&plan) && !Navigator::new().set_plan(&plan));
}

/// On a plan with the `dl-velocity` model and no method: `map-gyro-dl`, a share of the particles
/// on the model's speed (`speed_weight`); with 'pdr' a model is refused.
#[wasm_bindgen_test]
fn the_model_s_speed_on_the_plan_runs_in_wasm() {
    use inertial_nav::wasm::{replay_synthetic_on_plan, JsFloorPlan, Navigator};
    let plan = JsFloorPlan::synthetic();
    let (w, m) = (MODELS[1].1, MODELS[1].2);
    let r = replay_synthetic_on_plan(&plan, None, Some(w.to_vec()), Some(m.to_string())).ok().expect("replays on the plan with the model");
    let errors = r.landmark_errors();
    assert!(!errors.is_empty() && errors.iter().all(|e| e.is_finite() && *e < 3.0), "{errors:?}");
    let share = field(&r.map_diagnostics(), "speed_weight");
    assert!(share > 0.0 && share <= 1.0, "speed weight {share}");
    let pdr = js_sys::JSON::parse(r#"{"method": "pdr"}"#).unwrap();
    assert!(Navigator::with_plan(&plan, Some(pdr), Some(w.to_vec()), Some(m.to_string())).is_err());
    // The pendulum's step beside the speed by default; a step length named keeps the fixed step.
    let fixed = js_sys::JSON::parse(r#"{"step_length_m": 0.7}"#).unwrap();
    let f = replay_synthetic_on_plan(&plan, Some(fixed), Some(w.to_vec()), Some(m.to_string())).ok().expect("replays with the fixed step");
    assert!(f.landmark_errors().iter().all(|e| e.is_finite() && *e < 3.0));
    assert_ne!(f.landmark_errors(), errors, "the fixed step walked as the pendulum");
    // Without the model the same plan runs `map-gyro`: no particle on a speed.
    let plain = replay_synthetic_on_plan(&plan, None, None, None).ok().expect("replays on the plan");
    assert_eq!(field(&plain.map_diagnostics(), "speed_weight"), 0.0);
}
