//! [`Navigator`]: live navigation. Sensor samples and W3C events in (the events converted by
//! [`crate::w3c`]), state, step events, trajectory and drawing out.

use super::renderer::draw_scene;
use super::{options_json, settings_of, to_js};
use super::learned_navigator;
use crate::io::session::{SessionEvent, SessionHeader};
use crate::live::{LiveNavigator, LiveSettings};
use crate::nav::{Navigate, Navigator as CoreNavigator};
use crate::sample::{AccelSample, GyroSample, MagSample, Sample};
use crate::w3c::{Acceleration, DeviceMotion, DeviceOrientation, GenericReading, RotationRate};
use nalgebra::Vector3;
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

/// Bytes a recording buffers between two `takeRecording()` calls (about 2,000 events, 30 s of
/// `devicemotion` at 60 Hz: a page drains it every animation frame).
const RECORD_BUFFER_BYTES: usize = 256 * 1024;

impl Navigator {
    fn wrap(nav: CoreNavigator, live: LiveSettings, options: serde_json::Value) -> Result<Navigator, JsError> {
        let live = LiveNavigator::new(nav, live).map_err(|e| JsError::new(&format!("options: {e}")))?;
        Ok(Navigator { live, on_step: None, on_floor_change: None, options })
    }
}

/// Live navigation: push sensor samples as they arrive, read the state, draw the path.
#[wasm_bindgen]
pub struct Navigator {
    live: LiveNavigator,
    on_step: Option<js_sys::Function>,
    on_floor_change: Option<js_sys::Function>,
    options: serde_json::Value,
}

impl Default for Navigator {
    fn default() -> Self {
        Self::new()
    }
}

#[wasm_bindgen]
impl Navigator {
    /// A navigator with default settings, at the origin: method `fused`, the default without the
    /// model (the default method, `fused-dl`, is `fused` with the package's `dl-velocity` model:
    /// `Navigator.withModel({ method: 'fused' }, weights, metadata)`, or `defaultNavigator()`,
    /// which fetches the model and falls back to this).
    #[wasm_bindgen(constructor)]
    pub fn new() -> Navigator {
        let nav = CoreNavigator::new(&crate::nav::NavSettings::Fused(crate::nav::FusedSettings::default())).expect("default settings are valid");
        let live = LiveNavigator::new(nav, LiveSettings::default()).expect("default live settings are valid");
        Navigator { live, on_step: None, on_floor_change: None, options: serde_json::Value::Null }
    }

    /// A navigator with options (`NavOptions`, all optional; unknown keys are an error):
    /// `{ mode: "handheld" | "foot", method: "fused" (the default) | "pdr" | "gyro" | "dl-velocity" | "dl-heading",
    /// step_length_m: 0.68, variant: "marg" | "imu", beta: 0.1, step_detector: "thesis" |
    /// "windowed" | "auto", accel_sign: "spec" | "inverted" }` (`method` to `step_detector` for `handheld`
    /// only; a learned `method` needs its model: [`Self::with_model`]; `accel_sign` is the
    /// platform's sign of `accelerationIncludingGravity`, "inverted" on WebKit). Values are checked by the core's
    /// settings rules; throws on invalid options, and nothing is created then.
    #[wasm_bindgen(js_name = withOptions)]
    pub fn with_options(#[wasm_bindgen(unchecked_optional_param_type = "NavOptions")] options: Option<JsValue>) -> Result<Navigator, JsError> {
        let json = options_json(&options.unwrap_or(JsValue::UNDEFINED))?;
        let (settings, live) = settings_of(&json)?;
        let nav = CoreNavigator::new(&settings).map_err(|e| JsError::new(&format!("options: {e}")))?;
        Self::wrap(nav, live, json)
    }

    /// A navigator running a learned method on a model: `weights` (the `.safetensors` file's
    /// bytes) and `metadata` (its JSON text), both shipped in the package's `models/`
    /// (`dl-velocity`: accelerometer and gyroscope, what `devicemotion` gives). `options` as in
    /// [`Self::with_options`]; `method` defaults to the model's (`dl-velocity` or
    /// `dl-heading`) and must agree with it. Throws on a truncated, corrupted or mismatched model
    /// (the message names the fault); nothing is created then, and the PDR methods are unaffected.
    #[wasm_bindgen(js_name = withModel)]
    pub fn with_model(#[wasm_bindgen(unchecked_param_type = "NavOptions | undefined")] options: JsValue, weights: &[u8], metadata: &str) -> Result<Navigator, JsError> {
        let json = options_json(&options)?;
        let (_, live) = settings_of(&json)?;
        Self::wrap(learned_navigator(options, weights, metadata)?, live, json)
    }

    /// A map-aided navigator on `plan` (a `FloorPlan`): a particle filter over the plan fed by
    /// the motion model that `options.method` names (`"gyro"`, the default: `"pdr"` on the
    /// gyroscope's heading, held to magnetic north as it was at the start; `"fused"`; or
    /// `"pdr"`; with `weights` and `metadata` of the package's `dl-velocity` model, on `"gyro"`
    /// (or no method) a share of the particles takes its speed's step length, `map-gyro-dl`,
    /// and on `"fused"` the fused filter takes the learned speed). `options` as in [`Self::with_options`],
    /// plus `particles` (the filter's settings, `ParticleSettings`) and `declination_deg` (the
    /// site's magnetic declination, degrees east, for a magnetic start heading). Until
    /// [`Self::start_on_plan`] it is its motion model, in that model's frame. Throws on invalid
    /// options or a bad model; nothing is created then.
    #[wasm_bindgen(js_name = withPlan)]
    pub fn with_plan(
        plan: &super::JsFloorPlan,
        #[wasm_bindgen(unchecked_optional_param_type = "NavOptions")] options: Option<JsValue>,
        #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array")] weights: Option<Vec<u8>>,
        #[wasm_bindgen(unchecked_optional_param_type = "string")] metadata: Option<String>,
    ) -> Result<Navigator, JsError> {
        let json = options_json(&options.unwrap_or(JsValue::UNDEFINED))?;
        let (nav, live, _) = super::map_navigator(&json, &plan.plan, weights.as_deref(), metadata.as_deref())?;
        Self::wrap(nav, live, json)
    }

    /// Map-aided navigators: puts the walker on the plan now, at `start` (`MapStartOptions`:
    /// `{ x_m, y_m }` in the plan's metres or `{ lon, lat }` in degrees; `heading`: "magnetic"
    /// (the default: the motion model's heading, less the declination, ±15°), "known" (with
    /// `heading_deg`, counter-clockwise from the plan's east, the first step's walking direction,
    /// and `heading_sd_deg`, default 5) or
    /// "unknown"). A start off walkable ground within 5 m is moved onto it. Returns `{ x_m, y_m,
    /// snapped_m }`, where the walk starts; throws when the start is not finite, farther than
    /// 5 m from walkable ground or the navigator has no plan, and nothing changes then.
    #[wasm_bindgen(js_name = startOnPlan, unchecked_return_type = "PlanStart")]
    pub fn start_on_plan(&mut self, #[wasm_bindgen(unchecked_param_type = "MapStartOptions")] start: JsValue) -> Result<JsValue, JsError> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct StartOptions {
            x_m: Option<f64>,
            y_m: Option<f64>,
            lon: Option<f64>,
            lat: Option<f64>,
            heading: Option<HeadingKind>,
            heading_deg: Option<f64>,
            heading_sd_deg: Option<f64>,
        }
        #[derive(serde::Deserialize, Clone, Copy, PartialEq)]
        #[serde(rename_all = "lowercase")]
        enum HeadingKind {
            Magnetic,
            Known,
            Unknown,
        }
        #[derive(serde::Serialize)]
        struct Started {
            x_m: f64,
            y_m: f64,
            snapped_m: f64,
        }
        let json = options_json(&start)?;
        let o: StartOptions = serde_json::from_value(json).map_err(|e| JsError::new(&format!("start: {e}")))?;
        let Some(map) = self.live.navigator_mut().map_mut() else { return Err(JsError::new("start: this navigator has no plan (Navigator.withPlan)")) };
        let (x_m, y_m) = match (o.x_m, o.y_m, o.lon, o.lat) {
            (Some(x), Some(y), None, None) => (x, y),
            (None, None, Some(lon), Some(lat)) => map.plan().from_lonlat(lon, lat).ok_or_else(|| JsError::new("start: the plan is in metres; give x_m and y_m"))?,
            _ => return Err(JsError::new("start: give x_m and y_m, or lon and lat")),
        };
        let kind = o.heading.unwrap_or(if o.heading_deg.is_some() { HeadingKind::Known } else { HeadingKind::Magnetic });
        let heading = match (kind, o.heading_deg) {
            (HeadingKind::Magnetic, None) => crate::nav::StartHeading::Magnetic { declination_rad: map.settings().declination_deg.to_radians() },
            (HeadingKind::Known, Some(h)) => crate::nav::StartHeading::Known { heading_rad: h.to_radians(), sd_rad: o.heading_sd_deg.unwrap_or(5.0).to_radians() },
            (HeadingKind::Unknown, None) => crate::nav::StartHeading::Unknown,
            (HeadingKind::Known, None) => return Err(JsError::new("start: heading \"known\" needs heading_deg")),
            (_, Some(_)) => return Err(JsError::new("start: heading_deg goes with heading \"known\"")),
        };
        map.start(crate::nav::MapStart { x_m, y_m, heading }).map_err(|e| JsError::new(&format!("start: {e}")))?;
        let d = map.map_diagnostics();
        let p = map.trajectory().points().next_back().map_or((x_m, y_m), |p| (p.x_m, p.y_m));
        Ok(to_js(&Started { x_m: p.0, y_m: p.1, snapped_m: d.start_snapped_m }))
    }

    /// Map-aided navigators: the plan under the walk from now on (another floor: the walk keeps
    /// its position). False, and nothing changes, for a navigator without a plan.
    #[wasm_bindgen(js_name = setPlan)]
    pub fn set_plan(&mut self, plan: &super::JsFloorPlan) -> bool {
        self.live.navigator_mut().map_mut().map(|m| m.set_plan(plan.plan.clone())).is_some()
    }

    /// Gives `floor` its plan (replacing an earlier one): at each floor change to it (the
    /// barometer's, or a lift ride's), and at `setFloor`, a map-aided navigator's walk goes on on
    /// this plan where it was (a building's floor plans share one frame). The current floor's
    /// plan is taken at once. Other navigators keep the plans and ignore them. False, and
    /// nothing kept, beyond 256 floors.
    #[wasm_bindgen(js_name = setFloorPlan)]
    pub fn set_floor_plan(&mut self, floor: i32, plan: &super::JsFloorPlan) -> bool {
        self.live.navigator_mut().set_floor_plan(floor, plan.plan.clone())
    }

    /// Map-aided navigators: the particles as `[x, y, weight, …]` (m in the plan's frame, weights
    /// summing to 1), for `Renderer.setParticles`; empty before the start or without a plan.
    /// Allocates the array: call it per frame, not per sample.
    pub fn particles(&self) -> Vec<f64> {
        match self.live.navigator().map().filter(|m| m.started()) {
            Some(m) => m.particles().flat_map(|(x, y, w)| [x, y, w]).collect(),
            None => Vec::new(),
        }
    }

    /// Map-aided navigators: what the plan did (`MapDiagnostics`: `{ started, steps, crossed,
    /// off_plan, resamples, all_refused_steps, weight_resets, estimate_off_plan_steps,
    /// effective_particles, start_snapped_m, offset_deg, scale, speed_weight, axis_runs }`); `null` without a plan.
    #[wasm_bindgen(js_name = mapDiagnostics, unchecked_return_type = "MapDiagnostics | null")]
    pub fn map_diagnostics(&self) -> JsValue {
        self.live.navigator().map().map_or(JsValue::NULL, |m| to_js(&m.map_diagnostics()))
    }

    /// Calls `callback(step)` on every detected step, with
    /// `{ t_s, index, length_m, heading_rad, x_m, y_m }`; `null` removes it. An exception thrown
    /// by the callback is caught and does not reach the pipeline.
    #[wasm_bindgen(js_name = onStep)]
    pub fn on_step(&mut self, #[wasm_bindgen(unchecked_param_type = "((step: StepEvent) => void) | null | undefined")] callback: Option<js_sys::Function>) {
        self.on_step = callback;
    }

    /// Calls `callback(change)` on every floor change, with `{ t_s, from, to, kind }` (`kind`
    /// "stairs" or "lift"; a lift ride seen without a barometer may cross several storeys at
    /// once); `null` removes it. An exception thrown by the callback is caught.
    #[wasm_bindgen(js_name = onFloorChange)]
    pub fn on_floor_change(&mut self, #[wasm_bindgen(unchecked_param_type = "((change: FloorChange) => void) | null | undefined")] callback: Option<js_sys::Function>) {
        self.on_floor_change = callback;
    }

    fn notify(&self, out: &crate::live::EventOutcome) {
        if let (Some(step), Some(f)) = (out.step, &self.on_step) {
            let _ = f.call1(&JsValue::NULL, &to_js(&step));
        }
        if let (Some(change), Some(f)) = (out.floor_change, &self.on_floor_change) {
            let _ = f.call1(&JsValue::NULL, &to_js(&change));
        }
    }

    fn push(&mut self, s: Sample) -> bool {
        // Raw samples bypass the W3C conversion and are not recorded.
        let out = self.live.push_sample(&s);
        self.notify(&out);
        out.accepted
    }

    fn event(&mut self, e: SessionEvent) -> bool {
        let out = self.live.event(&e);
        self.notify(&out);
        out.accepted
    }

    /// Accelerometer sample (device frame, m/s², including gravity) at `t_s` seconds.
    /// Returns false when rejected (counted in `state().rejected`).
    #[wasm_bindgen(js_name = pushAccel)]
    pub fn push_accel(&mut self, t_s: f64, x: f64, y: f64, z: f64) -> bool {
        self.push(Sample::Accel(AccelSample { t_s, accel_mps2: Vector3::new(x, y, z) }))
    }

    /// Gyroscope sample (device frame, rad/s) at `t_s` seconds.
    #[wasm_bindgen(js_name = pushGyro)]
    pub fn push_gyro(&mut self, t_s: f64, x: f64, y: f64, z: f64) -> bool {
        self.push(Sample::Gyro(GyroSample { t_s, gyro_rps: Vector3::new(x, y, z) }))
    }

    /// Magnetometer sample (device frame, µT) at `t_s` seconds.
    #[wasm_bindgen(js_name = pushMag)]
    pub fn push_mag(&mut self, t_s: f64, x: f64, y: f64, z: f64) -> bool {
        self.push(Sample::Mag(MagSample { t_s, mag_ut: Vector3::new(x, y, z) }))
    }

    /// Barometer sample for hosts that have one (a WebView, Capacitor or Cordova app reading
    /// the phone's pressure sensor; no browser exposes one): `t_ms` on the clock of the motion
    /// events (`event.timeStamp`), pressure in hPa (= mbar). It feeds the floor stage only
    /// (`floors()`); returns false when refused (not finite, time backwards, outside 300-1100
    /// hPa, or a jump no building gives: counted in `floors().rejections`).
    #[wasm_bindgen(js_name = pushPressure)]
    pub fn push_pressure(&mut self, t_ms: f64, hpa: f64) -> bool {
        self.push(Sample::Pressure(crate::sample::PressureSample { t_s: t_ms / 1000.0, pressure_hpa: hpa }))
    }

    /// The floor: `{ floor, height_m, level_m, height_sd_m, changes, last_change,
    /// pressure_samples, rejections, lift }` (without a barometer the floor changes only at a
    /// lift ride the accelerometer sees, and `height_m` is null until one).
    #[wasm_bindgen(unchecked_return_type = "FloorReport")]
    pub fn floors(&self) -> JsValue {
        to_js(&self.live.navigator().floors())
    }

    /// Sets the current floor (the start floor, or the plan's level), keeping the height.
    #[wasm_bindgen(js_name = setFloor)]
    pub fn set_floor(&mut self, floor: i32) {
        self.live.navigator_mut().set_floor(floor);
    }

    /// One W3C `devicemotion` event, its fields passed flat (`null`/`undefined` for missing ones):
    /// `event.timeStamp` (ms); `accelerationIncludingGravity` x, y, z (device frame, m/s², the
    /// platform's sign: see the `accelSign` option); `rotationRate` alpha, beta, gamma: deg/s
    /// about the device's **x, y, z** axes (the rates browsers deliver and the specification
    /// defines; see [`crate::w3c`]); `event.interval` (ms, recorded, informative).
    ///
    /// A part whose three values are all missing gives no sample (a phone without a gyroscope
    /// navigates on the accelerometer alone, reported by `capabilities()`); a missing value
    /// within a part rejects that sample (counted in `state().rejected`). Returns true when the
    /// event carried at least one part and every sample it gave was accepted.
    #[wasm_bindgen(js_name = pushDeviceMotion)]
    #[allow(clippy::too_many_arguments)]
    pub fn push_device_motion(
        &mut self,
        t_ms: Option<f64>,
        ax: Option<f64>,
        ay: Option<f64>,
        az: Option<f64>,
        alpha_dps: Option<f64>,
        beta_dps: Option<f64>,
        gamma_dps: Option<f64>,
        interval_ms: Option<f64>,
    ) -> bool {
        self.event(SessionEvent::Motion(DeviceMotion {
            t_ms: t_ms.unwrap_or(f64::NAN),
            accel_including_gravity_mps2: Acceleration::from_components(ax, ay, az),
            rotation_rate_dps: RotationRate::from_components(alpha_dps, beta_dps, gamma_dps),
            interval_ms,
        }))
    }

    /// One W3C `deviceorientation` / `deviceorientationabsolute` event: `event.timeStamp` (ms),
    /// `alpha`, `beta`, `gamma` (degrees, intrinsic Z-X'-Y'' from east-north-up), `absolute`, and
    /// optionally Safari's `webkitCompassHeading` (degrees clockwise from north), which then sets
    /// the yaw. Feeds the method an orientation sample: without a magnetometer (a browser) it is
    /// the attitude's heading reference. Returns false when the event has no angles (nothing
    /// pushed) or the sample was rejected.
    #[wasm_bindgen(js_name = pushDeviceOrientation)]
    pub fn push_device_orientation(
        &mut self,
        t_ms: Option<f64>,
        alpha_deg: Option<f64>,
        beta_deg: Option<f64>,
        gamma_deg: Option<f64>,
        absolute: Option<bool>,
        webkit_compass_heading_deg: Option<f64>,
    ) -> bool {
        self.event(SessionEvent::Orientation(DeviceOrientation {
            t_ms: t_ms.unwrap_or(f64::NAN),
            alpha_deg,
            beta_deg,
            gamma_deg,
            absolute: absolute.unwrap_or(false),
            webkit_compass_heading_deg,
        }))
    }

    /// A Generic Sensor API `Accelerometer` reading: `sensor.timestamp` (ms), x, y, z (m/s²,
    /// including gravity, device frame).
    #[wasm_bindgen(js_name = pushAccelerometer)]
    pub fn push_accelerometer(&mut self, t_ms: f64, x: f64, y: f64, z: f64) -> bool {
        self.event(SessionEvent::Generic(GenericReading::Accelerometer { t_ms, xyz: [x, y, z] }))
    }

    /// A Generic Sensor API `Gyroscope` reading: `sensor.timestamp` (ms), x, y, z (**rad/s**).
    #[wasm_bindgen(js_name = pushGyroscope)]
    pub fn push_gyroscope(&mut self, t_ms: f64, x: f64, y: f64, z: f64) -> bool {
        self.event(SessionEvent::Generic(GenericReading::Gyroscope { t_ms, xyz: [x, y, z] }))
    }

    /// A Generic Sensor API `AbsoluteOrientationSensor` reading: `sensor.timestamp` (ms) and
    /// `sensor.quaternion` x, y, z, w (device → east-north-up).
    #[wasm_bindgen(js_name = pushAbsoluteOrientation)]
    pub fn push_absolute_orientation(&mut self, t_ms: f64, x: f64, y: f64, z: f64, w: f64) -> bool {
        self.event(SessionEvent::Generic(GenericReading::AbsoluteOrientation { t_ms, xyzw: [x, y, z, w] }))
    }

    /// A `visibilitychange`: `event.timeStamp` (ms) and `document.hidden`. Recorded; the
    /// navigation needs nothing (no events come while hidden, and the pause is not integrated).
    #[wasm_bindgen(js_name = pushVisibility)]
    pub fn push_visibility(&mut self, t_ms: f64, hidden: bool) {
        self.live.event(&SessionEvent::Visibility { t_ms, hidden });
    }

    /// What the browser delivers, as measured so far: `{ accelerometer, gyroscope, orientation:
    /// "none" | "relative" | "absolute", accel_hz, gyro_hz, orientation_hz, events, gaps,
    /// accel_sign, accel_sign_suggested, recorded, record_dropped }` (rates `null` until measured).
    #[wasm_bindgen(unchecked_return_type = "Capabilities")]
    pub fn capabilities(&self) -> JsValue {
        to_js(&self.live.capabilities())
    }

    /// The attitude, rotation device → east-north-up, as `{ w, x, y, z }`; `null` before the
    /// filter has started (or for the foot-mounted method).
    #[wasm_bindgen(unchecked_return_type = "Attitude | null")]
    pub fn attitude(&self) -> JsValue {
        #[derive(serde::Serialize)]
        struct Q {
            w: f64,
            x: f64,
            y: f64,
            z: f64,
        }
        self.live.navigator().attitude().map_or(JsValue::NULL, |q| to_js(&Q { w: q.w, x: q.i, y: q.j, z: q.k }))
    }

    /// Starts recording every W3C event pushed from now on (the session format of
    /// `inav`'s `io::session`, which `inav replay` and `replayLog` read back). `device` is a free
    /// object stored in the header (user agent, screen, …; at most 64 KiB as JSON). Throws when
    /// it does not serialise.
    #[wasm_bindgen(js_name = startRecording)]
    pub fn start_recording(&mut self, #[wasm_bindgen(unchecked_optional_param_type = "DeviceInfo")] device: Option<JsValue>) -> Result<(), JsError> {
        let device = options_json(&device.unwrap_or(JsValue::UNDEFINED))?;
        let header = SessionHeader { device, options: self.options.clone(), ..Default::default() };
        self.live.start_recording(header, RECORD_BUFFER_BYTES).map_err(|e| JsError::new(&e))
    }

    /// The recording's bytes since the last call (the first chunk starts with the header), or
    /// `undefined` when not recording. Call it often (every animation frame): the buffer holds
    /// about 30 s of events, and events beyond it are dropped and counted
    /// (`capabilities().record_dropped`). The chunks concatenated are the file.
    #[wasm_bindgen(js_name = takeRecording)]
    pub fn take_recording(&mut self) -> Option<Vec<u8>> {
        self.live.take_recording()
    }

    /// Stops recording; returns the last chunk (`undefined` when not recording).
    #[wasm_bindgen(js_name = stopRecording)]
    pub fn stop_recording(&mut self) -> Option<Vec<u8>> {
        self.live.stop_recording()
    }

    /// `{ t_s, steps, distance_m, x_m, y_m, heading_deg, rejected, last_step_length_m,
    /// motion_mode, carry_position, floor, height_m, height_sd_m }`.
    #[wasm_bindgen(unchecked_return_type = "NavState")]
    pub fn state(&self) -> JsValue {
        to_js(&self.live.navigator().state())
    }

    /// Rejected samples by reason: `{ non_finite, time_backwards, duplicate_time, gap, magnitude, unpaired, overflow }`.
    #[wasm_bindgen(unchecked_return_type = "Rejections")]
    pub fn rejections(&self) -> JsValue {
        to_js(&self.live.navigator().diagnostics().rejections)
    }

    /// Trajectory as `[t, x, y, t, x, y, ...]` (s, east m, north m).
    pub fn trajectory(&self) -> Vec<f64> {
        self.live.navigator().trajectory().points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect()
    }

    /// The trail to draw behind the walker, as `[t, x, y, …]` like [`Self::trajectory`]: for
    /// method `fused` the walk as everything so far tells it, brought up to now (the steps in the
    /// smoother's ring smoothed again, older ones as last shown; drawn through the reference
    /// point once one is marked), for the others their trajectory. Meant for every animation
    /// frame: the update costs one pass over the smoother's ring (at most 4096 epochs by
    /// default) however long the walk, with nothing allocated but the returned array. The dot
    /// is [`Self::state`]'s position.
    pub fn trail(&mut self) -> Vec<f64> {
        let trail = self.live.navigator_mut().trail();
        let mut out = Vec::with_capacity(3 * trail.len());
        for p in trail.points() {
            out.extend_from_slice(&[p.t_s, p.x_m, p.y_m]);
        }
        out
    }

    /// Method `fused`: the walk so far smoothed, as `[t, x, y, …]` like [`Self::trajectory`]
    /// (each step's heading and scale as the whole walk so far tells them; the live position is
    /// unchanged). Empty for other methods or with the smoother off. Allocates and costs a pass
    /// over the walk: call it when the walk ends or now and then, not per sample.
    #[wasm_bindgen(js_name = smoothedTrajectory)]
    pub fn smoothed_trajectory(&self) -> Vec<f64> {
        self.live.navigator().fused().and_then(|f| f.smoothed()).map_or_else(Vec::new, |s| s.trajectory.points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect())
    }

    /// The pauses in the samples (a hidden page, a sensor that stopped: longer than the live
    /// `gap_s`, 1 s), not integrated across, as `[from_t_s, to_t_s, x_m, y_m, …]`: where the
    /// walk was when its samples stopped. For `Renderer.setGaps`.
    pub fn gaps(&self) -> Vec<f64> {
        self.live.navigator().gaps().flat_map(|g| [g.from_t_s, g.to_t_s, g.x_m, g.y_m]).collect()
    }

    /// The position covariance `{ t_s, ee_m2, en_m2, nn_m2 }` (method `fused`; on a plan, the
    /// particle cloud's once started), or `null` for a method without one.
    #[wasm_bindgen(unchecked_return_type = "PositionCovariance | null")]
    pub fn covariance(&self) -> JsValue {
        let nav = self.live.navigator();
        if let Some(m) = nav.map().filter(|m| m.started()) {
            return to_js(&m.position_covariance());
        }
        nav.fused().map_or(JsValue::NULL, |f| to_js(&f.position_covariance()))
    }

    /// Method `fused`: the walker is at a known point now (the start a page put the walk on, a
    /// landmark): from now on `relativeCovariance()` is the position's uncertainty since it, and
    /// the walk's later turns pivot on it so that it stays where it was put. False for a method
    /// without a filter.
    #[wasm_bindgen(js_name = markReference)]
    pub fn mark_reference(&mut self) -> bool {
        self.live.navigator_mut().fused_mut().map(|f| f.mark_reference()).is_some()
    }

    /// The position covariance relative to the reference point (`markReference`), or `null`
    /// before one is marked or for a method without one.
    #[wasm_bindgen(js_name = relativeCovariance, unchecked_return_type = "PositionCovariance | null")]
    pub fn relative_covariance(&self) -> JsValue {
        self.live.navigator().fused().and_then(|f| f.relative_position_covariance()).map_or(JsValue::NULL, |c| to_js(&c))
    }

    /// Method `fused`: what the filter did and how sure it is, `FusedDiagnostics`
    /// (`{ heading_fixed, frame_turned_deg, heading_sd_deg, scale, bias_dps, mag_updates, ... }`);
    /// `heading_fixed` says whether the absolute heading has been fixed. `null` for a method
    /// without a filter.
    #[wasm_bindgen(js_name = fusedDiagnostics, unchecked_return_type = "FusedDiagnostics | null")]
    pub fn fused_diagnostics(&self) -> JsValue {
        let nav = self.live.navigator();
        nav.fused().or_else(|| nav.map().and_then(|m| m.fused())).map_or(JsValue::NULL, |f| to_js(&f.fused_diagnostics()))
    }

    /// Method `fused`: the angle the walk so far has been turned by since the start, radians
    /// counter-clockwise (each absolute heading correction the whole walk shares). A page that
    /// placed the walk on its map by a rotation of its own turns that rotation back by what this
    /// grew since, so the walk it draws from `trajectory()` stays placed; one that draws
    /// `trail()` keeps the trail's first leg on its bearing instead, which also follows the
    /// smoother's view of that leg (docs/live.md). 0 for a method that never turns it.
    #[wasm_bindgen(js_name = frameTurnedRad)]
    pub fn frame_turned_rad(&self) -> f64 {
        self.live.navigator().fused().map_or(0.0, |f| f.frame_turned_rad())
    }

    /// Draws the trajectory so far on `canvas`, scaled to fit (method `fused`: with the current
    /// 1σ position ellipse).
    pub fn draw(&self, canvas: &HtmlCanvasElement) -> Result<(), JsError> {
        let pts: Vec<(f64, f64)> = self.live.navigator().trajectory().points().map(|p| (p.x_m, p.y_m)).collect();
        let s = self.live.navigator().state();
        let cov = self.live.navigator().fused().map(|f| {
            let c = f.position_covariance();
            (c.ee_m2, c.en_m2, c.nn_m2)
        });
        draw_scene(canvas, &pts, pts.len(), &[], Some(s.heading_deg.to_radians()), cov)
    }
}
