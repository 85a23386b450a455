//! WebAssembly glue (compiled for `wasm32` only), split by exported type. It only converts
//! types between JavaScript and the core: browser events go through [`crate::w3c`], samples
//! and settings through [`crate::nav`] (whose `validate()` decides what options are valid), and
//! no navigation logic lives here.
//!
//! * [`Navigator`] (`navigator.rs`): live navigation from sensor samples and W3C events;
//! * [`Replay`], [`replay_synthetic`], [`replay_log`] (`replay_binding.rs`): whole logs;
//! * [`Model`] (`model.rs`): the thesis network, loaded from a weight file and run on a window;
//! * `renderer.rs`: trajectory drawing on a `<canvas>` through web-sys; `cdf.rs`: the landmark
//!   error CDFs beside it.

mod attitude;
mod cdf;
mod model;
mod navigator;
mod plan;
mod renderer;
mod replay_binding;
mod types;

pub use attitude::AttitudeFilter;
pub use model::Model;
pub use navigator::Navigator;
pub use plan::JsFloorPlan;
pub use cdf::draw_cdf;
pub use renderer::Renderer;
pub use replay_binding::{parse_log, replay_log, replay_log_on_plan, replay_synthetic, replay_synthetic_on_plan, Replay};

use crate::attitude::MadgwickVariant;
use crate::nav::fused::BuildingAxisSettings;
use crate::nav::{FootSettings, FusedSettings, HandheldSettings, LearnedMethod, LearnedSettings, NavSettings};
use crate::steps::StepMethod;
use wasm_bindgen::prelude::*;

/// Runs when the module is instantiated: installs a panic hook that reports to the console. No
/// public function should panic (every input gets a typed error or a counted rejection), but if
/// one ever does, the message (file, line, reason) reaches `console.error` instead of a bare
/// `unreachable` trap.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("inertial-nav panicked (please report): {info}").into());
    }));
    // The linker's constructors (tract's operator registrations) before any other export.
    crate::model::run_constructors();
}

/// How the device is carried (option `mode`).
#[derive(serde::Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
enum Mode {
    #[default]
    Handheld,
    Foot,
}

/// The JavaScript options object: the core's settings under snake_case names, as every data
/// field of the API (the camelCase names of earlier versions are accepted as aliases). Unknown keys are an
/// error; ranges are the core's ([`NavSettings::validate`]), so a value is accepted or refused
/// here exactly as on the command line.
#[derive(serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Options {
    mode: Option<Mode>,
    method: Option<MethodName>,
    #[serde(alias = "stepLengthM")]
    step_length_m: Option<f64>,
    variant: Option<Variant>,
    beta: Option<f64>,
    #[serde(alias = "stepDetector")]
    step_detector: Option<StepMethod>,
    /// Live sessions only: the sign of `accelerationIncludingGravity` ("spec" or "inverted";
    /// WebKit's is inverted).
    #[serde(alias = "accelSign")]
    accel_sign: Option<crate::w3c::AccelSign>,
    /// Replays only: skip and count malformed lines (GetSensorData, ms-indoor) instead of
    /// stopping at the first (`inav replay --skip-bad-lines`).
    #[serde(alias = "skipBadLines")]
    skip_bad_lines: Option<bool>,
    /// The most trajectory points held; beyond it the older part is decimated by distance.
    #[serde(alias = "trajectoryCapacity")]
    trajectory_capacity: Option<usize>,
    /// Mode "foot" only: the gyroscope's range, ±rad/s, for rebuilding clipped rates
    /// (`FootSettings::gyro_range_rps`).
    gyro_range_rps: Option<f64>,
    /// Mode "foot" only: how much later the gyroscope reports than the accelerometer, s
    /// (`FootSettings::gyro_delay_s`).
    gyro_delay_s: Option<f64>,
    /// Method "fused" only: the building's axis, degrees clockwise from the navigation frame's
    /// north (`FusedSettings::building_axis.azimuth_deg`).
    #[serde(alias = "buildingAxisDeg")]
    building_axis_deg: Option<f64>,
    /// Method "fused" only: its 1σ, degrees (`FusedSettings::building_axis.sd_deg`).
    #[serde(alias = "buildingAxisSdDeg")]
    building_axis_sd_deg: Option<f64>,
    /// With a floor plan only: the particle filter's settings (`ParticleSettings`, each
    /// optional).
    particles: Option<crate::nav::ParticleSettings>,
    /// With a floor plan only: the magnetic declination at the site, degrees east of true north,
    /// [-90, 90], for a magnetic start heading. Default 0.
    #[serde(alias = "declinationDeg")]
    declination_deg: Option<f64>,
}

/// Handheld method (option `method`): `pdr`, `gyro` (`pdr` on the gyroscope's heading, held to
/// magnetic north as it was at the start: the default on a floor plan), `fused` (with or without
/// a `dl-velocity` model), or a learned one (which needs its model: `Navigator.withModel`).
#[derive(serde::Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum MethodName {
    Pdr,
    Gyro,
    DlHeading,
    DlVelocity,
    Fused,
}

#[derive(serde::Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum Variant {
    Marg,
    Imu,
}

/// JavaScript options as JSON (`null` for `undefined`/`null`).
fn options_json(options: &JsValue) -> Result<serde_json::Value, JsError> {
    if options.is_undefined() || options.is_null() {
        return Ok(serde_json::Value::Null);
    }
    serde_wasm_bindgen::from_value(options.clone()).map_err(|e| JsError::new(&format!("options: {e}")))
}

/// Converts JavaScript options (`undefined`/`null` for the defaults) into checked settings.
fn nav_settings(options: JsValue) -> Result<NavSettings, JsError> {
    Ok(settings_of(&options_json(&options)?)?.0)
}

/// The options object of JSON options (`null`: the defaults). Through a JSON value:
/// serde-wasm-bindgen alone reads only the known keys, and a misspelt option must not pass
/// silently.
fn options_of(v: &serde_json::Value) -> Result<Options, JsError> {
    if v.is_null() {
        return Ok(Options::default());
    }
    serde_json::from_value(v.clone()).map_err(|e| JsError::new(&format!("options: {e}")))
}

/// The reader settings of JavaScript options (`skip_bad_lines`).
fn reader_settings(options: &JsValue) -> Result<crate::io::ReaderSettings, JsError> {
    let o = options_of(&options_json(options)?)?;
    Ok(crate::io::ReaderSettings { rate_hz: None, skip_bad_lines: o.skip_bad_lines.unwrap_or(false), ..Default::default() })
}

/// The navigation settings and the live settings of JSON options.
fn settings_of(v: &serde_json::Value) -> Result<(NavSettings, crate::live::LiveSettings), JsError> {
    let o = options_of(v)?;
    if let Some((name, _)) = [("particles", o.particles.is_some()), ("declination_deg", o.declination_deg.is_some())].iter().find(|(_, given)| *given) {
        return Err(JsError::new(&format!("options: {name} applies with a floor plan (Navigator.withPlan, replayLog(…, plan))")));
    }
    motion_settings_of(o)
}

/// The map-aided settings of JSON options on `plan`: the motion model that `method` names
/// (`gyro`, the default: with a model `map-gyro-dl`, a share of the particles on its speed;
/// `fused`, with a model its learned speed; `pdr`) with `particles`; and the declination (rad)
/// for a magnetic start: `declination_deg`, or without it the World Magnetic Model's at the
/// plan's centre today (0 for a plan in metres, or past the model's 2030).
fn map_settings_of(v: &serde_json::Value, plan: &crate::map::FloorPlan, with_model: bool) -> Result<(NavSettings, crate::live::LiveSettings, f64), JsError> {
    let mut o = options_of(v)?;
    // No method on a plan: its default motion model, `gyro` (`MapSettings::default`; with a
    // model `MapSettings::gyro_speed`); handheld only: mode 'foot' is refused below.
    if o.method.is_none() && !matches!(o.mode, Some(Mode::Foot)) {
        o.method = Some(MethodName::Gyro);
    }
    let on_speed = with_model && matches!(o.method, Some(MethodName::Gyro));
    if with_model && matches!(o.method, Some(MethodName::Pdr)) {
        return Err(JsError::new("options: a model is used by the map-aided method on 'gyro' (its speed) or 'fused', not 'pdr'"));
    }
    // The fields the options name over the method's own defaults (`map-gyro-dl`'s start scale).
    let base = if on_speed { crate::nav::MapSettings::gyro_speed().particles } else { crate::nav::ParticleSettings::default() };
    let particles = match (o.particles.take(), v.get("particles")) {
        (Some(_), Some(given)) => base.with_fields(given).map_err(|e| JsError::new(&format!("options: particles: {e}")))?,
        _ => base,
    };
    let declination_deg = o.declination_deg.take();
    // `map-gyro-dl` steps as long as the pendulum says beside the model's speed, unless the
    // options name a fixed step length.
    let fixed_step = o.step_length_m.is_some();
    let (motion, live) = motion_settings_of(o)?;
    let motion = match motion {
        NavSettings::Fused(f) => crate::nav::MapMotion::Fused(f),
        NavSettings::Handheld(h) if on_speed => crate::nav::MapSettings::speed_motion(h, fixed_step),
        NavSettings::Handheld(h) => crate::nav::MapMotion::Handheld(h),
        NavSettings::Foot(_) => return Err(JsError::new("options: the map-aided method is handheld, not mode 'foot'")),
        _ => return Err(JsError::new("options: the map-aided method runs on 'gyro', 'fused' (with or without the dl-velocity model) or 'pdr'")),
    };
    let declination_deg = declination_deg.unwrap_or_else(|| plan.declination_deg(crate::wmm::decimal_year(js_sys::Date::now())).unwrap_or(0.0));
    let settings = NavSettings::Map(crate::nav::MapSettings { motion, particles, declination_deg, ..Default::default() });
    settings.validate().map_err(|e| JsError::new(&format!("options: {e}")))?;
    Ok((settings, live, declination_deg.to_radians()))
}

/// A map-aided core navigator on `plan` for `options`, with the `dl-velocity` model when
/// `weights` and `metadata` are given (method `gyro`: its speed for a share of the particles;
/// `fused`: the learned speed); the declination, rad.
fn map_navigator(options: &serde_json::Value, plan: &std::sync::Arc<crate::map::FloorPlan>, weights: Option<&[u8]>, metadata: Option<&str>) -> Result<(crate::nav::Navigator, crate::live::LiveSettings, f64), JsError> {
    use crate::model::learned_model::LearnedModel;
    let (settings, live, declination_rad) = map_settings_of(options, plan, weights.is_some() || metadata.is_some())?;
    let model = match (weights, metadata) {
        (Some(w), Some(m)) => {
            let model = LearnedModel::load(w, m).map_err(|e| JsError::new(&e.to_string()))?;
            if LearnedMethod::for_output(model.semantics()) != Some(LearnedMethod::DlVelocity) {
                return Err(JsError::new("model: the map-aided method takes a dl-velocity model (its learned speed)"));
            }
            Some(std::sync::Arc::new(model))
        }
        (None, None) => None,
        _ => return Err(JsError::new("model: give both the weights and the metadata")),
    };
    let nav = crate::nav::Navigator::with_map(&settings, model, plan.clone()).map_err(|e| JsError::new(&format!("options: {e}")))?;
    Ok((nav, live, declination_rad))
}

/// The motion settings of parsed options (no plan options left in them).
fn motion_settings_of(o: Options) -> Result<(NavSettings, crate::live::LiveSettings), JsError> {
    let live = crate::live::LiveSettings { accel_sign: o.accel_sign.unwrap_or_default(), ..Default::default() };
    let settings = match o.mode.unwrap_or_default() {
        Mode::Foot => {
            let handheld_only = [("method", o.method.is_some()), ("building_axis_deg", o.building_axis_deg.is_some()), ("building_axis_sd_deg", o.building_axis_sd_deg.is_some()), ("step_length_m", o.step_length_m.is_some()), ("variant", o.variant.is_some()), ("beta", o.beta.is_some()), ("step_detector", o.step_detector.is_some())];
            if let Some((name, _)) = handheld_only.iter().find(|(_, given)| *given) {
                return Err(JsError::new(&format!("options: {name} applies to mode 'handheld', not 'foot'")));
            }
            let mut s = FootSettings::default();
            if let Some(n) = o.trajectory_capacity {
                s.trajectory_capacity = n;
            }
            if let Some(r) = o.gyro_range_rps {
                s.gyro_range_rps = r;
            }
            if let Some(d) = o.gyro_delay_s {
                s.gyro_delay_s = Some(d);
            }
            NavSettings::Foot(s)
        }
        Mode::Handheld => {
            if let Some((name, _)) = [("gyro_range_rps", o.gyro_range_rps.is_some()), ("gyro_delay_s", o.gyro_delay_s.is_some())].iter().find(|(_, given)| *given) {
                return Err(JsError::new(&format!("options: {name} applies to mode 'foot', not 'handheld'")));
            }
            let mut s = HandheldSettings::default();
            if let Some(n) = o.trajectory_capacity {
                s.trajectory_capacity = n;
            }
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
                s.step_method = d;
            }
            // No method: the default without a model, `fused` (`nav::DEFAULT_METHOD_WITHOUT_MODEL`).
            if !matches!(o.method, None | Some(MethodName::Fused)) {
                if let Some((name, _)) = [("building_axis_deg", o.building_axis_deg.is_some()), ("building_axis_sd_deg", o.building_axis_sd_deg.is_some())].iter().find(|(_, given)| *given) {
                    return Err(JsError::new(&format!("options: {name} applies to method 'fused'")));
                }
            }
            match o.method {
                Some(MethodName::Pdr) => NavSettings::Handheld(s),
                Some(MethodName::Gyro) => {
                    if o.variant.is_some() {
                        return Err(JsError::new("options: variant applies to methods 'pdr' and 'fused' (method 'gyro' is the IMU variant)"));
                    }
                    NavSettings::Handheld(s.with_gyro_heading())
                }
                Some(MethodName::DlHeading) => NavSettings::Learned(LearnedSettings { handheld: s, ..LearnedSettings::new(LearnedMethod::DlHeading) }),
                Some(MethodName::DlVelocity) => NavSettings::Learned(LearnedSettings { handheld: s, ..LearnedSettings::new(LearnedMethod::DlVelocity) }),
                None | Some(MethodName::Fused) => {
                    let d = FusedSettings::default();
                    let building_axis = BuildingAxisSettings {
                        azimuth_deg: o.building_axis_deg.or(d.building_axis.azimuth_deg),
                        sd_deg: o.building_axis_sd_deg.unwrap_or(d.building_axis.sd_deg),
                    };
                    NavSettings::Fused(FusedSettings { handheld: s, building_axis, ..d })
                }
            }
        }
    };
    settings.validate().map_err(|e| JsError::new(&format!("options: {e}")))?;
    Ok((settings, live))
}

/// Serialises to a plain JS object (maps as objects, not `Map`s).
fn to_js<T: serde::Serialize>(v: &T) -> JsValue {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).unwrap_or(JsValue::NULL)
}

/// A core navigator running the learned method of the model `weights` + `metadata`, with
/// `options` (`method` defaults to the model's and must agree with it).
fn learned_navigator(options: JsValue, weights: &[u8], metadata: &str) -> Result<crate::nav::Navigator, JsError> {
    use crate::model::learned_model::LearnedModel;
    let model = LearnedModel::load(weights, metadata).map_err(|e| JsError::new(&e.to_string()))?;
    let method = LearnedMethod::for_output(model.semantics())
        .ok_or_else(|| JsError::new("model: its output has no navigation meaning (output.semantics)"))?;
    // No method given: the model's own (`fused` takes a `dl-velocity` model when asked for).
    let json = options_json(&options)?;
    let method_given = json.get("method").is_some_and(|m| !m.is_null());
    let settings = match settings_of(&json)?.0 {
        NavSettings::Fused(f) if !method_given => LearnedSettings { handheld: f.handheld, ..LearnedSettings::new(method) },
        // `fused` with a dl-velocity model: its speed measures the step-length scale.
        f @ NavSettings::Fused(_) => {
            return crate::nav::Navigator::with_model(&f, Some(std::sync::Arc::new(model))).map_err(|e| JsError::new(&format!("options: {e}")));
        }
        NavSettings::Handheld(h) => LearnedSettings { handheld: h, ..LearnedSettings::new(method) },
        NavSettings::Learned(l) if l.method == method => l,
        NavSettings::Learned(l) => return Err(JsError::new(&format!("options: method {} but the model is for {}", l.method.name(), method.name()))),
        NavSettings::Foot(_) => return Err(JsError::new("options: a learned method is handheld, not mode 'foot'")),
        // The JavaScript options do not build the map-aided method yet (docs/map.md).
        NavSettings::Map(_) => return Err(JsError::new("options: the map-aided method needs a floor plan, not yet available from JavaScript")),
    };
    crate::nav::Navigator::with_model(&NavSettings::Learned(settings), Some(std::sync::Arc::new(model))).map_err(|e| JsError::new(&format!("options: {e}")))
}

/// The navigator for `options` replaying a log of `kind`, or for a learned model when `weights`
/// and `metadata` are given.
fn navigator_for(options: JsValue, weights: Option<Vec<u8>>, metadata: Option<String>, kind: crate::sample::LogKind) -> Result<crate::nav::Navigator, JsError> {
    match (weights, metadata) {
        (Some(w), Some(m)) => learned_navigator(options, &w, &m),
        (None, None) => crate::nav::Navigator::new(&nav_settings(options)?.for_recording(kind)).map_err(|e| JsError::new(&format!("options: {e}"))),
        _ => Err(JsError::new("model: give both the weights and the metadata")),
    }
}
