//! WebAssembly glue (compiled for `wasm32` only), split by exported type. It only converts
//! types between JavaScript and the core: browser events go through [`crate::w3c`], samples
//! and settings through [`crate::nav`] (whose `validate()` decides what options are valid), and
//! no navigation logic lives here.
//!
//! * [`Navigator`] (`navigator.rs`): live navigation from sensor samples and W3C events;
//! * [`Replay`], [`replay_synthetic`], [`replay_log`] (`replay.rs`): whole logs;
//! * [`Model`] (`model.rs`): the thesis network, loaded from a weight file and run on a window;
//! * `renderer.rs`: trajectory drawing on a `<canvas>` through web-sys.

mod model;
mod navigator;
mod renderer;
mod replay;

pub use model::Model;
pub use navigator::Navigator;
pub use replay::{replay_log, replay_synthetic, Replay};

use crate::attitude::MadgwickVariant;
use crate::nav::{FootSettings, HandheldSettings, NavSettings};
use crate::steps::StepMethod;
use wasm_bindgen::prelude::*;

/// How the device is carried (option `mode`).
#[derive(serde::Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
enum Mode {
    #[default]
    Handheld,
    Foot,
}

/// The JavaScript options object: camelCase names for the core's settings. Unknown keys are an
/// error; ranges are the core's ([`NavSettings::validate`]), so a value is accepted or refused
/// here exactly as on the command line.
#[derive(serde::Deserialize, Default)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct Options {
    mode: Option<Mode>,
    step_length_m: Option<f64>,
    variant: Option<Variant>,
    beta: Option<f64>,
    step_detector: Option<Detector>,
}

#[derive(serde::Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum Variant {
    Marg,
    Imu,
}

#[derive(serde::Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum Detector {
    Thesis,
    Windowed,
}

/// Converts JavaScript options (`undefined`/`null` for the defaults) into checked settings.
fn nav_settings(options: JsValue) -> Result<NavSettings, JsError> {
    let o: Options = if options.is_undefined() || options.is_null() {
        Options::default()
    } else {
        // Through a JSON value: serde-wasm-bindgen alone reads only the known keys, and a
        // misspelt option must not pass silently.
        let v: serde_json::Value = serde_wasm_bindgen::from_value(options).map_err(|e| JsError::new(&format!("options: {e}")))?;
        serde_json::from_value(v).map_err(|e| JsError::new(&format!("options: {e}")))?
    };
    let settings = match o.mode.unwrap_or_default() {
        Mode::Foot => {
            let handheld_only = [("stepLengthM", o.step_length_m.is_some()), ("variant", o.variant.is_some()), ("beta", o.beta.is_some()), ("stepDetector", o.step_detector.is_some())];
            if let Some((name, _)) = handheld_only.iter().find(|(_, given)| *given) {
                return Err(JsError::new(&format!("options: {name} applies to mode 'handheld', not 'foot'")));
            }
            NavSettings::Foot(FootSettings::default())
        }
        Mode::Handheld => {
            let mut s = HandheldSettings::default();
            if let Some(l) = o.step_length_m {
                s.stride.step_length_m = l;
            }
            if let Some(b) = o.beta {
                s.attitude.beta = b;
            }
            if let Some(v) = o.variant {
                s.attitude.variant = match v {
                    Variant::Marg => MadgwickVariant::Marg,
                    Variant::Imu => MadgwickVariant::Imu,
                };
            }
            if let Some(d) = o.step_detector {
                s.step_method = match d {
                    Detector::Thesis => StepMethod::Thesis,
                    Detector::Windowed => StepMethod::Windowed,
                };
            }
            NavSettings::Handheld(s)
        }
    };
    settings.validate().map_err(|e| JsError::new(&format!("options: {e}")))?;
    Ok(settings)
}

/// Serialises to a plain JS object (maps as objects, not `Map`s).
fn to_js<T: serde::Serialize>(v: &T) -> JsValue {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).unwrap_or(JsValue::NULL)
}
