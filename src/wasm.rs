//! WebAssembly glue (compiled for `wasm32` only): thin wrappers over [`crate::pipeline`] for
//! JavaScript, and trajectory drawing on a `<canvas>` through web-sys. No navigation logic here.

use crate::eval::evaluate_start_pose;
use crate::io::{read_log, ReaderSettings};
use crate::pipeline::{Pipeline, PipelineSettings, Replay as CoreReplay};
use crate::sample::{AccelSample, GyroSample, MagSample, Sample};
use nalgebra::Vector3;
use wasm_bindgen::prelude::*;
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement};

/// Serialises to a plain JS object (maps as objects, not `Map`s).
fn to_js<T: serde::Serialize>(v: &T) -> JsValue {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).unwrap_or(JsValue::NULL)
}

/// Live navigation: push sensor samples as they arrive, read the state, draw the path.
#[wasm_bindgen]
pub struct Navigator {
    pipeline: Pipeline,
    on_step: Option<js_sys::Function>,
}

impl Default for Navigator {
    fn default() -> Self {
        Self::new()
    }
}

#[wasm_bindgen]
impl Navigator {
    /// A navigator with default settings, at the origin.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Navigator {
        Navigator { pipeline: Pipeline::new(PipelineSettings::default()), on_step: None }
    }

    /// A navigator with options (all optional; unknown keys are an error):
    /// `{ stepLengthM: 0.68, variant: "marg" | "imu", beta: 0.1, stepDetector: "thesis" | "windowed" }`.
    /// Throws on invalid options; nothing is created then.
    #[wasm_bindgen(js_name = withOptions)]
    pub fn with_options(options: JsValue) -> Result<Navigator, JsError> {
        #[derive(serde::Deserialize, Default)]
        #[serde(rename_all = "camelCase", deny_unknown_fields)]
        struct Options {
            step_length_m: Option<f64>,
            variant: Option<String>,
            beta: Option<f64>,
            step_detector: Option<String>,
        }
        let o: Options = if options.is_undefined() || options.is_null() {
            Options::default()
        } else {
            // Through a JSON value: serde-wasm-bindgen alone reads only the known keys, and a
            // misspelt option must not pass silently.
            let v: serde_json::Value = serde_wasm_bindgen::from_value(options).map_err(|e| JsError::new(&format!("options: {e}")))?;
            serde_json::from_value(v).map_err(|e| JsError::new(&format!("options: {e}")))?
        };
        let mut s = PipelineSettings::default();
        if let Some(l) = o.step_length_m {
            if !(l.is_finite() && l > 0.0 && l < 3.0) {
                return Err(JsError::new(&format!("options: stepLengthM {l} is not a step length in metres (0-3)")));
            }
            s.stride.step_length_m = l;
        }
        if let Some(b) = o.beta {
            if !(b.is_finite() && b >= 0.0) {
                return Err(JsError::new(&format!("options: beta {b} must be a non-negative number")));
            }
            s.attitude.beta = b;
        }
        s.attitude.variant = match o.variant.as_deref() {
            None => s.attitude.variant,
            Some("marg") => crate::attitude::MadgwickVariant::Marg,
            Some("imu") => crate::attitude::MadgwickVariant::Imu,
            Some(v) => return Err(JsError::new(&format!("options: variant '{v}' is not 'marg' or 'imu'"))),
        };
        s.step_method = match o.step_detector.as_deref() {
            None => s.step_method,
            Some("thesis") => crate::steps::StepMethod::Thesis,
            Some("windowed") => crate::steps::StepMethod::Windowed,
            Some(v) => return Err(JsError::new(&format!("options: stepDetector '{v}' is not 'thesis' or 'windowed'"))),
        };
        Ok(Navigator { pipeline: Pipeline::new(s), on_step: None })
    }

    /// Calls `callback(step)` on every detected step, with
    /// `{ t_s, index, length_m, heading_rad, x_m, y_m }`; `null` removes it. An exception thrown
    /// by the callback is caught and does not reach the pipeline.
    #[wasm_bindgen(js_name = onStep)]
    pub fn on_step(&mut self, callback: Option<js_sys::Function>) {
        self.on_step = callback;
    }

    fn push(&mut self, s: Sample) -> bool {
        match self.pipeline.push(&s) {
            Ok(Some(step)) => {
                if let Some(f) = &self.on_step {
                    let _ = f.call1(&JsValue::NULL, &to_js(&step));
                }
                true
            }
            Ok(None) => true,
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

    /// One W3C `devicemotion` event: time in ms (`event.timeStamp`), `accelerationIncludingGravity`
    /// (m/s²) and `rotationRate` (alpha about z, beta about x, gamma about y, deg/s). Missing values
    /// (`null`/`undefined`) reject the sample. Returns true when both parts were accepted.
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
        let t_s = t_ms.unwrap_or(f64::NAN) / 1000.0;
        let v = |o: Option<f64>| o.unwrap_or(f64::NAN);
        let a = self.push_accel(t_s, v(ax), v(ay), v(az));
        let d = std::f64::consts::PI / 180.0;
        let g = self.push_gyro(t_s, v(beta_dps) * d, v(gamma_dps) * d, v(alpha_dps) * d);
        a && g
    }

    /// `{ t_s, steps, distance_m, x_m, y_m, heading_deg, rejected, last_step_length_m, motion_mode }`.
    pub fn state(&self) -> JsValue {
        to_js(&self.pipeline.state())
    }

    /// Trajectory as `[t, x, y, t, x, y, ...]` (s, east m, north m).
    pub fn trajectory(&self) -> Vec<f64> {
        self.pipeline.trajectory().points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect()
    }

    /// Draws the trajectory so far on `canvas`, scaled to fit.
    pub fn draw(&self, canvas: &HtmlCanvasElement) -> Result<(), JsError> {
        let pts: Vec<(f64, f64)> = self.pipeline.trajectory().points().map(|p| (p.x_m, p.y_m)).collect();
        let s = self.pipeline.state();
        draw_scene(canvas, &pts, pts.len(), &[], Some(s.heading_deg.to_radians()))
    }
}

/// A whole log run through the pipeline, for replay and animation.
#[wasm_bindgen]
pub struct Replay {
    replay: CoreReplay,
    /// Drawn path (t, east, north): start-pose aligned onto the landmarks when the log has them.
    path: Vec<(f64, f64, f64)>,
    landmarks: Vec<(f64, f64)>,
}

impl Replay {
    fn new(rec: &crate::sample::Recording) -> Replay {
        let replay = CoreReplay::run(rec, PipelineSettings::default());
        let lms = rec.landmarks();
        let (path, landmarks) = match evaluate_start_pose(replay.pipeline.trajectory(), &lms) {
            Ok(r) => (r.aligned_path, r.landmarks_en.iter().map(|p| (p.1, p.2)).collect()),
            Err(_) => (replay.pipeline.trajectory().points().map(|p| (p.t_s, p.x_m, p.y_m)).collect(), Vec::new()),
        };
        Replay { replay, path, landmarks }
    }
}

#[wasm_bindgen]
impl Replay {
    /// `{ duration_s, start_t_s, end_t_s, steps, distance_m, final_x_m, final_y_m, final_heading_deg, rejected, landmarks }`.
    pub fn summary(&self) -> JsValue {
        #[derive(serde::Serialize)]
        struct Summary {
            #[serde(flatten)]
            s: crate::pipeline::ReplaySummary,
            landmarks: usize,
        }
        to_js(&Summary { s: self.replay.summary(), landmarks: self.landmarks.len() })
    }

    /// State at time `t_s`: `{ t_s, steps, distance_m, x_m, y_m, heading_deg, rejected }`.
    #[wasm_bindgen(js_name = stateAt)]
    pub fn state_at(&self, t_s: f64) -> JsValue {
        to_js(&self.replay.state_at(t_s))
    }

    /// Trajectory as `[t, x, y, ...]` (pipeline frame, not aligned).
    pub fn trajectory(&self) -> Vec<f64> {
        self.replay.pipeline.trajectory().points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect()
    }

    /// Draws the path up to `t_s` (whole extent kept fixed), with landmarks and a metre scale.
    pub fn draw(&self, canvas: &HtmlCanvasElement, t_s: f64) -> Result<(), JsError> {
        let pts: Vec<(f64, f64)> = self.path.iter().map(|p| (p.1, p.2)).collect();
        let upto = self.path.partition_point(|p| p.0 <= t_s).max(1);
        draw_scene(canvas, &pts, upto, &self.landmarks, None)
    }
}

/// Replays the embedded synthetic walk.
#[wasm_bindgen(js_name = replaySynthetic)]
pub fn replay_synthetic() -> Replay {
    Replay::new(&crate::synthetic::default_walk().recording)
}

/// Reads a log (GetSensorData text or gzip, x-io CSV) and replays it. Throws `Error("line N: …")`
/// on malformed input.
#[wasm_bindgen(js_name = replayLog)]
pub fn replay_log(bytes: &[u8], _name: &str) -> Result<Replay, JsError> {
    let rec = read_log(bytes, &ReaderSettings::default()).map_err(|e| JsError::new(&e.to_string()))?;
    Ok(Replay::new(&rec))
}

/// Draws `pts[..upto]` (bounds from all of `pts` and `landmarks`) with a metre scale bar.
fn draw_scene(
    canvas: &HtmlCanvasElement,
    pts: &[(f64, f64)],
    upto: usize,
    landmarks: &[(f64, f64)],
    heading_rad: Option<f64>,
) -> Result<(), JsError> {
    let ctx: CanvasRenderingContext2d = canvas
        .get_context("2d")
        .map_err(|_| JsError::new("canvas: no 2d context"))?
        .ok_or_else(|| JsError::new("canvas: no 2d context"))?
        .dyn_into()
        .map_err(|_| JsError::new("canvas: not a 2d context"))?;
    let (w, h) = (canvas.width() as f64, canvas.height() as f64);
    ctx.set_fill_style_str("#fbfbf8");
    ctx.fill_rect(0.0, 0.0, w, h);
    let (mut x0, mut x1, mut y0, mut y1) = (-5.0f64, 5.0f64, -5.0f64, 5.0f64);
    for p in pts.iter().chain(landmarks).filter(|p| p.0.is_finite() && p.1.is_finite()) {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    let margin = 24.0;
    let scale = ((w - 2.0 * margin) / (x1 - x0)).min((h - 2.0 * margin) / (y1 - y0)).max(1e-6);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let to_px = |p: (f64, f64)| (w / 2.0 + (p.0 - cx) * scale, h / 2.0 - (p.1 - cy) * scale);

    // Landmarks.
    ctx.set_font("12px sans-serif");
    for (i, &l) in landmarks.iter().enumerate() {
        let (px, py) = to_px(l);
        ctx.set_fill_style_str("#c62828");
        ctx.begin_path();
        let _ = ctx.arc(px, py, 4.0, 0.0, std::f64::consts::TAU);
        ctx.fill();
        let _ = ctx.fill_text(&format!("{}", i + 1), px + 6.0, py - 6.0);
    }
    // Path.
    let upto = upto.min(pts.len());
    if upto > 0 {
        ctx.set_stroke_style_str("#1565c0");
        ctx.set_line_width(2.5);
        ctx.set_line_join("round");
        ctx.begin_path();
        for (i, &p) in pts[..upto].iter().enumerate() {
            let (px, py) = to_px(p);
            if i == 0 { ctx.move_to(px, py) } else { ctx.line_to(px, py) }
        }
        ctx.stroke();
        let (px, py) = to_px(pts[upto - 1]);
        ctx.set_fill_style_str("#0d47a1");
        ctx.begin_path();
        let _ = ctx.arc(px, py, 6.0, 0.0, std::f64::consts::TAU);
        ctx.fill();
        if let Some(hd) = heading_rad.filter(|h| h.is_finite()) {
            ctx.begin_path();
            ctx.move_to(px, py);
            ctx.line_to(px + 18.0 * hd.cos(), py - 18.0 * hd.sin());
            ctx.stroke();
        }
    }
    // Metre scale: the largest 1-2-5 length under a quarter of the width.
    let target = (w / 4.0) / scale;
    let mag = 10f64.powf(target.log10().floor());
    let len_m = [5.0, 2.0, 1.0].iter().map(|k| k * mag).find(|l| *l <= target).unwrap_or(mag);
    let (sx, sy) = (margin, h - margin / 2.0 - 4.0);
    ctx.set_stroke_style_str("#333");
    ctx.set_line_width(2.0);
    ctx.begin_path();
    ctx.move_to(sx, sy);
    ctx.line_to(sx + len_m * scale, sy);
    ctx.stroke();
    ctx.set_fill_style_str("#333");
    let _ = ctx.fill_text(&format!("{len_m} m"), sx, sy - 5.0);
    Ok(())
}
