//! [`Replay`]: a whole log (or the synthetic walk) run through a navigation method, for replay
//! and animation.

use super::renderer::draw_scene;
use super::{navigator_for, reader_settings, to_js};
use crate::eval::evaluate_start_pose;
use crate::io::{read_log, ReaderSettings};
use crate::nav::{Navigate, Replay as CoreReplay, ReplaySummary};
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

/// A whole log run through a navigation method, for replay and animation.
#[wasm_bindgen]
pub struct Replay {
    replay: CoreReplay,
    /// Drawn path (t, east, north): start-pose aligned onto the landmarks when the log has them.
    path: Vec<(f64, f64, f64)>,
    landmarks: Vec<(f64, f64)>,
    /// Landmark errors under the start-pose protocol, m (empty without landmarks).
    errors: Vec<f64>,
    /// Where the log stopped early, when it did (the replay covers what came before).
    truncated: Option<String>,
    /// Malformed lines skipped (option `skip_bad_lines`), and the first one's error.
    bad_lines: usize,
    first_bad_line: Option<String>,
    /// Where the first landmark is (to place the drawn path on a plan: [`Replay::place_on`]).
    first_landmark: Option<crate::sample::LandmarkPosition>,
    /// Whether the path and landmarks are in a plan's frame.
    on_plan: bool,
}

impl Replay {
    /// A map-aided `navigator` replayed on `plan`, started at the first landmark with the
    /// magnetic heading (less `declination_rad`); drawn and scored in the plan's frame.
    fn on_plan(rec: &crate::sample::Recording, navigator: crate::nav::Navigator, plan: &crate::map::FloorPlan, declination_rad: f64) -> Result<Replay, JsError> {
        let start = crate::nav::PlanReplayStart::FirstLandmark(crate::nav::StartHeading::Magnetic { declination_rad });
        let replay = CoreReplay::run_on_plan(rec, navigator, start).map_err(|e| JsError::new(&format!("plan: {e}")))?;
        let lms = rec.landmarks();
        let o = lms.first().and_then(|l| plan.position_of(&l.position)).unwrap_or((0.0, 0.0));
        let trajectory = replay.navigator.trajectory();
        let (path, landmarks, errors) = match crate::eval::landmarks::evaluate_on_plan(trajectory, &lms, plan) {
            Ok(r) => (
                trajectory.points().map(|p| (p.t_s, p.x_m, p.y_m)).collect(),
                r.landmarks_en.iter().map(|p| (p.1 + o.0, p.2 + o.1)).collect(),
                r.errors.iter().map(|e| e.error_m).collect(),
            ),
            Err(_) => (trajectory.points().map(|p| (p.t_s, p.x_m, p.y_m)).collect(), Vec::new(), Vec::new()),
        };
        Ok(Replay { replay, path, landmarks, errors, truncated: rec.truncated.as_ref().map(|t| t.to_string()), bad_lines: rec.bad_lines, first_bad_line: rec.first_bad_line.clone(), first_landmark: lms.first().map(|l| l.position), on_plan: true })
    }

    fn new(rec: &crate::sample::Recording, navigator: crate::nav::Navigator) -> Result<Replay, JsError> {
        let replay = CoreReplay::run_navigator(rec, navigator, |_, _| {});
        let lms = rec.landmarks();
        let trajectory = replay.navigator.trajectory();
        let (path, landmarks, errors) = match evaluate_start_pose(trajectory, &lms) {
            Ok(r) => (r.aligned_path, r.landmarks_en.iter().map(|p| (p.1, p.2)).collect(), r.errors.iter().map(|e| e.error_m).collect()),
            Err(_) => (trajectory.points().map(|p| (p.t_s, p.x_m, p.y_m)).collect(), Vec::new(), Vec::new()),
        };
        Ok(Replay {
            replay,
            path,
            landmarks,
            errors,
            truncated: rec.truncated.as_ref().map(|t| t.to_string()),
            bad_lines: rec.bad_lines,
            first_bad_line: rec.first_bad_line.clone(),
            first_landmark: lms.first().map(|l| l.position),
            on_plan: false,
        })
    }
}

/// The point of `path` (t, x, y) at `t_s`, interpolated; clamped to its ends.
fn path_at(path: &[(f64, f64, f64)], t_s: f64) -> (f64, f64) {
    let i = path.partition_point(|p| p.0 <= t_s);
    match (i.checked_sub(1).and_then(|j| path.get(j)), path.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => {
            let u = (t_s - a.0) / (b.0 - a.0);
            (a.1 + u * (b.1 - a.1), a.2 + u * (b.2 - a.2))
        }
        (Some(a), _) => (a.1, a.2),
        (None, Some(b)) => (b.1, b.2),
        (None, None) => (0.0, 0.0),
    }
}

#[wasm_bindgen]
impl Replay {
    /// `{ duration_s, start_t_s, end_t_s, steps, distance_m, final_x_m, final_y_m, final_heading_deg, rejected, landmarks, truncated, bad_lines, first_bad_line }`
    /// (`truncated`: null, or where a log that ends badly stopped, e.g. "the file stops at line 9306
    /// (truncated or corrupt gzip stream …); the 9305 lines before it were read").
    #[wasm_bindgen(unchecked_return_type = "ReplaySummary")]
    pub fn summary(&self) -> JsValue {
        #[derive(serde::Serialize)]
        struct Summary {
            #[serde(flatten)]
            s: ReplaySummary,
            landmarks: usize,
            truncated: Option<String>,
            bad_lines: usize,
            first_bad_line: Option<String>,
        }
        to_js(&Summary {
            s: self.replay.summary(),
            landmarks: self.landmarks.len(),
            truncated: self.truncated.clone(),
            bad_lines: self.bad_lines,
            first_bad_line: self.first_bad_line.clone(),
        })
    }

    /// State at time `t_s`: `{ t_s, steps, distance_m, x_m, y_m, heading_deg, rejected }`.
    #[wasm_bindgen(js_name = stateAt)]
    #[wasm_bindgen(unchecked_return_type = "NavState")]
    pub fn state_at(&self, t_s: f64) -> JsValue {
        to_js(&self.replay.state_at(t_s))
    }

    /// Trajectory as `[t, x, y, ...]` (the method's frame, not aligned).
    pub fn trajectory(&self) -> Vec<f64> {
        self.replay.navigator.trajectory().points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect()
    }

    /// The pauses in the log's samples (longer than 1 s), not integrated across, as
    /// `[from_t_s, to_t_s, x_m, y_m, …]` on the drawn path ([`Self::path`]'s frame). For
    /// `Renderer.setGaps`.
    pub fn gaps(&self) -> Vec<f64> {
        self.replay
            .navigator
            .gaps()
            .flat_map(|g| {
                let (x, y) = path_at(&self.path, g.from_t_s);
                [g.from_t_s, g.to_t_s, x, y]
            })
            .collect()
    }

    /// The drawn path as `[t, x, y, ...]`: start-pose aligned onto the landmarks when the log has
    /// three or more (so it shares their frame), else the method's trajectory. For a `Renderer`.
    pub fn path(&self) -> Vec<f64> {
        self.path.iter().flat_map(|p| [p.0, p.1, p.2]).collect()
    }

    /// The landmarks as `[x, y, ...]` (m east, north of landmark 1), in the frame of `path()`.
    pub fn landmarks(&self) -> Vec<f64> {
        self.landmarks.iter().flat_map(|p| [p.0, p.1]).collect()
    }

    /// The error at each scored landmark under the start-pose protocol (start position and first
    /// bearing given, as `inav eval --protocol start-pose`), m; empty without landmarks.
    #[wasm_bindgen(js_name = landmarkErrors)]
    pub fn landmark_errors(&self) -> Vec<f64> {
        self.errors.clone()
    }

    /// Moves the drawn path and the landmarks onto `plan` (a replay without a plan draws them
    /// east and north of the first landmark): shifted so that the first landmark lies where the
    /// plan has it. True when placed (or already on a plan: a replay given one); false, and
    /// nothing moved, when the log has no landmark the plan can place.
    #[wasm_bindgen(js_name = placeOn)]
    pub fn place_on(&mut self, plan: &super::JsFloorPlan) -> bool {
        if self.on_plan {
            return true;
        }
        let Some((ox, oy)) = self.first_landmark.filter(|_| !self.landmarks.is_empty()).and_then(|p| plan.plan.position_of(&p)) else { return false };
        for p in &mut self.path {
            p.1 += ox;
            p.2 += oy;
        }
        for p in &mut self.landmarks {
            p.0 += ox;
            p.1 += oy;
        }
        self.on_plan = true;
        true
    }

    /// A replay on a plan (`replayLog(…, plan)`): what the plan did (`MapDiagnostics`); `null`
    /// otherwise.
    #[wasm_bindgen(js_name = mapDiagnostics, unchecked_return_type = "MapDiagnostics | null")]
    pub fn map_diagnostics(&self) -> JsValue {
        self.replay.navigator.map().map_or(JsValue::NULL, |m| to_js(&m.map_diagnostics()))
    }

    /// A replay on a plan: the smoothed walk (along the surviving particles' ancestry) as
    /// `[t, x, y, …]` in the plan's frame; empty otherwise.
    #[wasm_bindgen(js_name = smoothedPath)]
    pub fn smoothed_path(&mut self) -> Vec<f64> {
        self.replay.navigator.map_mut().filter(|m| m.started()).map_or_else(Vec::new, |m| m.smoothed().points().flat_map(|p| [p.t_s, p.x_m, p.y_m]).collect())
    }

    /// A replay on a plan: the particles at the end, `[x, y, weight, …]`; empty otherwise.
    pub fn particles(&self) -> Vec<f64> {
        self.replay.navigator.map().filter(|m| m.started()).map_or_else(Vec::new, |m| m.particles().flat_map(|(x, y, w)| [x, y, w]).collect())
    }

    /// Draws the path up to `t_s` (whole extent kept fixed), with landmarks and a metre scale.
    pub fn draw(&self, canvas: &HtmlCanvasElement, t_s: f64) -> Result<(), JsError> {
        let pts: Vec<(f64, f64)> = self.path.iter().map(|p| (p.1, p.2)).collect();
        let upto = self.path.partition_point(|p| p.0 <= t_s).max(1);
        draw_scene(canvas, &pts, upto, &self.landmarks, None, None)
    }
}

/// Replays the embedded synthetic walk with `options` (as `Navigator.withOptions`; omitted: the
/// defaults), or with a learned model when `weights` and `metadata` are given (as
/// `Navigator.withModel`).
#[wasm_bindgen(js_name = replaySynthetic)]
pub fn replay_synthetic(#[wasm_bindgen(unchecked_optional_param_type = "NavOptions")] options: Option<JsValue>, #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array")] weights: Option<Vec<u8>>, #[wasm_bindgen(unchecked_optional_param_type = "string")] metadata: Option<String>) -> Result<Replay, JsError> {
    let walk = crate::synthetic::default_walk();
    let nav = navigator_for(options.unwrap_or(JsValue::UNDEFINED), weights, metadata, walk.recording.kind)?;
    Replay::new(&walk.recording, nav)
}

/// Replays the embedded synthetic walk on `plan` (`FloorPlan.synthetic()`, the plan it was
/// walked on) as [`replay_log_on_plan`] does.
#[wasm_bindgen(js_name = replaySyntheticOnPlan)]
pub fn replay_synthetic_on_plan(
    plan: &super::JsFloorPlan,
    #[wasm_bindgen(unchecked_optional_param_type = "NavOptions")] options: Option<JsValue>,
    #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array")] weights: Option<Vec<u8>>,
    #[wasm_bindgen(unchecked_optional_param_type = "string")] metadata: Option<String>,
) -> Result<Replay, JsError> {
    let walk = crate::synthetic::default_walk();
    on_plan(&walk.recording, plan, options.unwrap_or(JsValue::UNDEFINED), weights, metadata)
}

/// A recording replayed by the map-aided method of `options` (and model) on `plan`.
fn on_plan(rec: &crate::sample::Recording, plan: &super::JsFloorPlan, options: JsValue, weights: Option<Vec<u8>>, metadata: Option<String>) -> Result<Replay, JsError> {
    let json = super::options_json(&options)?;
    let (nav, _, declination_rad) = super::map_navigator(&json, &plan.plan, weights.as_deref(), metadata.as_deref())?;
    Replay::on_plan(rec, nav, &plan.plan, declination_rad)
}

/// Reads a log (any kind `inav` reads, gzip or plain: GetSensorData, x-io CSV, a recorded
/// session, …; `name`, the file's name, is informative: the kind comes from the contents) and
/// replays it with `options` (as
/// `Navigator.withOptions`; omitted: the defaults), or with a learned model when `weights` and
/// `metadata` are given. Throws `Error("line N: …")` on malformed input, `Error("options: …")`
/// on invalid options and `Error("weights …")`/`Error("model metadata: …")` on a bad model.
#[wasm_bindgen(js_name = replayLog)]
pub fn replay_log(
    bytes: &[u8],
    name: &str, #[wasm_bindgen(unchecked_optional_param_type = "NavOptions")] options: Option<JsValue>, #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array")] weights: Option<Vec<u8>>, #[wasm_bindgen(unchecked_optional_param_type = "string")] metadata: Option<String>) -> Result<Replay, JsError> {
    let _ = name;
    let options = options.unwrap_or(JsValue::UNDEFINED);
    let reader = reader_settings(&options)?;
    let rec = read_log(bytes, &reader).map_err(|e| JsError::new(&e.to_string()))?;
    let nav = navigator_for(options, weights, metadata, rec.kind)?;
    Replay::new(&rec, nav)
}

/// Reads a log as [`replay_log`] does and replays it on `plan` (a `FloorPlan`) with the
/// map-aided method: the motion model as `options.method` names it (`gyro` by default: `pdr` on
/// the gyroscope's heading, with the `dl-velocity` model's speed for a share of the particles
/// when `weights` and `metadata` are given, `map-gyro-dl`; `fused`, with the model's learned
/// speed when given; or `pdr`) and
/// `options.particles`, started at the log's first landmark where the plan has it, with the
/// magnetic heading less `options.declination_deg`. The path, landmarks and errors are in the
/// plan's frame (the errors: each landmark's, as `inav eval --map` scores them). Throws as
/// `replayLog` does, and `Error("plan: …")` when the walk cannot start on the plan (no landmark
/// it can place, or one more than 5 m off walkable ground).
#[wasm_bindgen(js_name = replayLogOnPlan)]
pub fn replay_log_on_plan(
    bytes: &[u8],
    name: &str,
    plan: &super::JsFloorPlan,
    #[wasm_bindgen(unchecked_optional_param_type = "NavOptions")] options: Option<JsValue>,
    #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array")] weights: Option<Vec<u8>>,
    #[wasm_bindgen(unchecked_optional_param_type = "string")] metadata: Option<String>,
) -> Result<Replay, JsError> {
    let _ = name;
    let options = options.unwrap_or(JsValue::UNDEFINED);
    let reader = reader_settings(&options)?;
    let rec = read_log(bytes, &reader).map_err(|e| JsError::new(&e.to_string()))?;
    on_plan(&rec, plan, options, weights, metadata)
}

/// Reads a log of any kind and returns how many samples it holds: the parsing alone (what
/// `replayLog` does before navigating), for applications that check a file first and for
/// timing the two apart. Throws as `replayLog` does on malformed input.
#[wasm_bindgen(js_name = parseLog)]
pub fn parse_log(bytes: &[u8]) -> Result<usize, JsError> {
    read_log(bytes, &ReaderSettings::default()).map(|r| r.samples.len()).map_err(|e| JsError::new(&e.to_string()))
}
