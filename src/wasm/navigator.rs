//! [`Navigator`]: live navigation. Sensor samples and W3C events in (the events converted by
//! [`crate::w3c`]), state, step events, trajectory and drawing out.

use super::renderer::draw_scene;
use super::{nav_settings, to_js};
use super::learned_navigator;
use crate::nav::{NavEvent, NavSettings, Navigate, Navigator as CoreNavigator};
use crate::sample::{AccelSample, GyroSample, MagSample, Sample};
use crate::w3c::{Acceleration, DeviceMotion, DeviceOrientation, RotationRate};
use nalgebra::Vector3;
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

impl Navigator {
    fn from_settings(settings: NavSettings) -> Result<Navigator, JsError> {
        let nav = CoreNavigator::new(&settings).map_err(|e| JsError::new(&format!("options: {e}")))?;
        Ok(Navigator { nav, on_step: None })
    }
}

/// Live navigation: push sensor samples as they arrive, read the state, draw the path.
#[wasm_bindgen]
pub struct Navigator {
    nav: CoreNavigator,
    on_step: Option<js_sys::Function>,
}

impl Default for Navigator {
    fn default() -> Self {
        Self::new()
    }
}

#[wasm_bindgen]
impl Navigator {
    /// A navigator with default settings (handheld), at the origin.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Navigator {
        Navigator { nav: CoreNavigator::default(), on_step: None }
    }

    /// A navigator with options (all optional; unknown keys are an error):
    /// `{ mode: "handheld" | "foot", method: "pdr" | "dl-velocity" | "dl-heading", stepLengthM:
    /// 0.68, variant: "marg" | "imu", beta: 0.1, stepDetector: "thesis" | "windowed" }` (all but
    /// `mode` for `handheld` only; a learned `method` needs its model: [`Self::with_model`]). Values are
    /// checked by the core's settings rules; throws on invalid options, and nothing is created then.
    #[wasm_bindgen(js_name = withOptions)]
    pub fn with_options(options: JsValue) -> Result<Navigator, JsError> {
        Self::from_settings(nav_settings(options)?)
    }

    /// A navigator running a learned method on a model: `weights` (the `.safetensors` file's
    /// bytes) and `metadata` (its JSON text), both shipped in the package's `models/`
    /// (`dl-velocity`: accelerometer and gyroscope, what `devicemotion` gives). `options` as in
    /// [`Self::with_options`]; `method` defaults to the model's (`dl-velocity` or
    /// `dl-heading`) and must agree with it. Throws on a truncated, corrupted or mismatched model
    /// (the message names the fault); nothing is created then, and the PDR methods are unaffected.
    #[wasm_bindgen(js_name = withModel)]
    pub fn with_model(options: JsValue, weights: &[u8], metadata: &str) -> Result<Navigator, JsError> {
        Ok(Navigator { nav: learned_navigator(options, weights, metadata)?, on_step: None })
    }

    /// Calls `callback(step)` on every detected step, with
    /// `{ t_s, index, length_m, heading_rad, x_m, y_m }`; `null` removes it. An exception thrown
    /// by the callback is caught and does not reach the pipeline.
    #[wasm_bindgen(js_name = onStep)]
    pub fn on_step(&mut self, callback: Option<js_sys::Function>) {
        self.on_step = callback;
    }

    fn push(&mut self, s: Sample) -> bool {
        match self.nav.push(&s) {
            Ok(Some(NavEvent::Step(step))) => {
                if let Some(f) = &self.on_step {
                    let _ = f.call1(&JsValue::NULL, &to_js(&step));
                }
                true
            }
            Ok(_) => true,
            Err(_) => false,
        }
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

    /// One W3C `devicemotion` event, its fields passed flat (`null`/`undefined` for missing ones):
    /// `event.timeStamp` (ms); `accelerationIncludingGravity` x, y, z (device frame, m/s²);
    /// `rotationRate` alpha, beta, gamma: deg/s about the device's **x, y, z** axes (the rates
    /// browsers deliver and the specification defines; see [`crate::w3c`]).
    ///
    /// A part whose three values are all missing gives no sample (a phone without a gyroscope
    /// navigates on the accelerometer alone); a missing value within a part rejects that sample
    /// (counted in `state().rejected`). Returns true when the event carried at least one part
    /// and every sample it gave was accepted.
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
    ) -> bool {
        let event = DeviceMotion {
            t_ms: t_ms.unwrap_or(f64::NAN),
            accel_including_gravity_mps2: Acceleration::from_components(ax, ay, az),
            rotation_rate_dps: RotationRate::from_components(alpha_dps, beta_dps, gamma_dps),
            interval_ms: None,
        };
        let samples = event.to_samples();
        // Every sample is pushed (and counted when rejected), whatever became of the other.
        samples.samples().fold(!samples.parts().is_empty(), |ok, s| self.push(s) && ok)
    }

    /// One W3C `deviceorientation` / `deviceorientationabsolute` event: `event.timeStamp` (ms),
    /// `alpha`, `beta`, `gamma` (degrees, intrinsic Z-X'-Y'' from east-north-up), `absolute`, and
    /// optionally Safari's `webkitCompassHeading` (degrees clockwise from north), which then sets
    /// the yaw. Feeds the method an orientation sample, used for the heading when its heading
    /// source is the device's. Returns false when the event has no angles (nothing pushed) or
    /// the sample was rejected.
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
        let event = DeviceOrientation {
            t_ms: t_ms.unwrap_or(f64::NAN),
            alpha_deg,
            beta_deg,
            gamma_deg,
            absolute: absolute.unwrap_or(false),
            webkit_compass_heading_deg,
        };
        event.to_sample().is_some_and(|s| self.push(Sample::Orientation(s)))
    }

    /// `{ t_s, steps, distance_m, x_m, y_m, heading_deg, rejected, last_step_length_m, motion_mode }`.
    pub fn state(&self) -> JsValue {
        to_js(&self.nav.state())
    }

    /// Rejected samples by reason: `{ non_finite, time_backwards, duplicate_time, gap, magnitude, unpaired, overflow }`.
    pub fn rejections(&self) -> JsValue {
        to_js(&self.nav.diagnostics().rejections)
    }

    /// Trajectory as `[t, x, y, t, x, y, ...]` (s, east m, north m).
    pub fn trajectory(&self) -> Vec<f64> {
        self.nav.trajectory().points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect()
    }

    /// The position covariance `{ t_s, ee_m2, en_m2, nn_m2 }` (method `fused`), or `null` for a
    /// method without one.
    pub fn covariance(&self) -> JsValue {
        self.nav.fused().map_or(JsValue::NULL, |f| to_js(&f.position_covariance()))
    }

    /// Draws the trajectory so far on `canvas`, scaled to fit (method `fused`: with the current
    /// 1σ position ellipse).
    pub fn draw(&self, canvas: &HtmlCanvasElement) -> Result<(), JsError> {
        let pts: Vec<(f64, f64)> = self.nav.trajectory().points().map(|p| (p.x_m, p.y_m)).collect();
        let s = self.nav.state();
        let cov = self.nav.fused().map(|f| {
            let c = f.position_covariance();
            (c.ee_m2, c.en_m2, c.nn_m2)
        });
        draw_scene(canvas, &pts, pts.len(), &[], Some(s.heading_deg.to_radians()), cov)
    }
}
