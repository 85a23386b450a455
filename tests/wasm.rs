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

#[wasm_bindgen_test]
fn navigator_rejects_missing_values_without_panicking() {
    let mut nav = inertial_nav::wasm::Navigator::new();
    assert!(!nav.push_device_motion(None, None, None, None, None, None, None));
    assert!(nav.push_device_motion(Some(0.0), Some(0.0), Some(5.0), Some(8.0), Some(0.0), Some(0.0), Some(0.0)));
    assert!(!nav.push_device_motion(Some(10.0), Some(f64::NAN), Some(5.0), Some(8.0), Some(0.0), Some(0.0), Some(0.0)));
}

#[wasm_bindgen_test]
fn navigator_options_are_checked() {
    use inertial_nav::wasm::Navigator;
    use wasm_bindgen::JsValue;
    let opts = |json: &str| js_sys::JSON::parse(json).unwrap();
    assert!(Navigator::with_options(JsValue::UNDEFINED).is_ok());
    assert!(Navigator::with_options(opts(r#"{"stepLengthM": 0.65, "variant": "imu", "stepDetector": "windowed"}"#)).is_ok());
    for bad in [r#"{"stepLengthM": -1}"#, r#"{"variant": "x"}"#, r#"{"typo": 1}"#, r#"{"beta": "fast"}"#, "42"] {
        assert!(Navigator::with_options(opts(bad)).is_err(), "{bad}");
    }
}
