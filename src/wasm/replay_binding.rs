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
}

impl Replay {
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

/// Reads a log of any kind and returns how many samples it holds: the parsing alone (what
/// `replayLog` does before navigating), for applications that check a file first and for
/// timing the two apart. Throws as `replayLog` does on malformed input.
#[wasm_bindgen(js_name = parseLog)]
pub fn parse_log(bytes: &[u8]) -> Result<usize, JsError> {
    read_log(bytes, &ReaderSettings::default()).map(|r| r.samples.len()).map_err(|e| JsError::new(&e.to_string()))
}
