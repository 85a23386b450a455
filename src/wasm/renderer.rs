//! [`Renderer`]: trajectories on a `<canvas>` through web-sys, usable on its own. Several tracks
//! in distinct colours with a legend, landmarks, the current position with its heading arrow and
//! uncertainty ellipse, a metre grid and a scale bar; auto-fit, follow, drag and pinch to pan and
//! zoom, wheel zoom, double-click to fit again; sharp on HiDPI screens (the backing store follows
//! the CSS size × `devicePixelRatio`). The geometry is the core's [`crate::view`].

use crate::view::{Bounds, View, ViewMode, ViewSettings};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement};

/// Track colours, in order (distinct for the common colour-vision deficiencies first).
pub(super) const PALETTE: [&str; 6] = ["#1565c0", "#e65100", "#2e7d32", "#6a1b9a", "#c2185b", "#00838f"];

struct Track {
    name: String,
    colour: String,
    /// (t, x, y): s, m east, m north.
    pts: Vec<(f64, f64, f64)>,
}

#[derive(Clone, Copy)]
struct Pose {
    x_m: f64,
    y_m: f64,
    heading_rad: f64,
    covariance: Option<(f64, f64, f64)>,
}

/// A floor plan as drawn: rings in metres.
struct PlanDrawing {
    /// Walkable outlines: outer ring and holes.
    walkable: Vec<Vec<Vec<(f64, f64)>>>,
    /// Areas: rings (outer, holes), name, whether they block.
    areas: Vec<(Vec<Vec<(f64, f64)>>, String, bool)>,
    /// Each area's outer box, m (low, high corners), for placing its name without walking its
    /// ring every frame.
    boxes: Vec<((f64, f64), (f64, f64))>,
    /// Extent, m.
    min: (f64, f64),
    max: (f64, f64),
}

impl PlanDrawing {
    fn of(plan: &crate::map::FloorPlan) -> Self {
        let rings = |p: &crate::map::Polygon| std::iter::once(p.outer.clone()).chain(p.holes.iter().cloned()).collect::<Vec<_>>();
        PlanDrawing {
            walkable: plan.walkable().iter().map(rings).collect(),
            areas: plan.areas().iter().map(|a| (rings(&a.polygon), a.name.clone(), a.blocks)).collect(),
            boxes: plan
                .areas()
                .iter()
                .map(|a| a.polygon.outer.iter().fold(((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY)), |(lo, hi), &(x, y)| ((lo.0.min(x), lo.1.min(y)), (hi.0.max(x), hi.1.max(y)))))
                .collect(),
            min: plan.min_m(),
            max: plan.max_m(),
        }
    }
}

/// Adds `rings` (m) to the context's current path.
fn trace_rings(ctx: &CanvasRenderingContext2d, v: &View, rings: &[Vec<(f64, f64)>]) {
    for ring in rings {
        for (i, &(x, y)) in ring.iter().enumerate() {
            let (px, py) = v.to_px(x, y);
            if i == 0 { ctx.move_to(px, py) } else { ctx.line_to(px, py) }
        }
        ctx.close_path();
    }
}

/// What the gestures and the drawing share.
struct Scene {
    view: View,
    follow: bool,
    tracks: Vec<Track>,
    landmarks: Vec<(f64, f64)>,
    /// Pauses (from t, to t, x, y): s, s, m, m.
    gaps: Vec<(f64, f64, f64, f64)>,
    pose: Option<Pose>,
    t_s: f64,
    /// The floor plan under the tracks.
    plan: Option<PlanDrawing>,
    /// Particles (x m, y m, weight).
    particles: Vec<(f64, f64, f64)>,
    /// Active pointers (id, x, y in CSS px), at most two (a pinch).
    pointers: [Option<(i32, f64, f64)>; 2],
    /// Counts the changes to what is drawn other than the view and the pose (tracks,
    /// landmarks, gaps, the plan, particles, the time shown, follow).
    revision: u64,
    /// What the canvas shows: the frame last painted.
    painted: Option<Frame>,
}

/// What a painted frame depends on: the data's revision, the view (the canvas's size, the
/// pixel ratio, centre and scale) and the current-position marker (device px).
#[derive(Clone, Copy)]
struct Frame {
    revision: u64,
    view: View,
    marker: Option<[f64; 7]>,
}

/// How far (device px) the marker may move before a frame counts as changed: a quarter pixel
/// moves no drawn pixel by more than anti-aliasing shades it.
const MARKER_TOLERANCE_PX: f64 = 0.25;

impl Frame {
    /// The same pixels as `painted`: the same data and view, the marker within
    /// `MARKER_TOLERANCE_PX` of where it was painted (absent or not finite in both alike).
    fn looks_like(&self, painted: &Frame) -> bool {
        let near = |a: f64, b: f64| if a.is_finite() && b.is_finite() { (a - b).abs() < MARKER_TOLERANCE_PX } else { a.is_finite() == b.is_finite() };
        let markers = match (self.marker, painted.marker) {
            (None, None) => true,
            (Some(a), Some(b)) => a.iter().zip(&b).all(|(&a, &b)| near(a, b)),
            _ => false,
        };
        self.revision == painted.revision && self.view == painted.view && markers
    }
}

impl Scene {
    fn new(width: f64, height: f64, dpr: f64) -> Self {
        Scene { view: View::new(ViewSettings::default(), width, height, dpr), follow: false, tracks: Vec::new(), landmarks: Vec::new(), gaps: Vec::new(), pose: None, t_s: f64::NAN, plan: None, particles: Vec::new(), pointers: [None; 2], revision: 0, painted: None }
    }

    /// Marks the data as changed (the next `draw_if_changed` paints).
    fn touch(&mut self) {
        self.revision = self.revision.wrapping_add(1);
    }

    /// The view for this frame: fitted to everything (fit mode), then following the walker.
    fn arrange(&mut self) {
        match self.view.mode {
            ViewMode::Fit => {
                if let Some(b) = self.bounds() {
                    self.view.fit(b);
                }
            }
            ViewMode::Follow | ViewMode::Manual => {}
        }
        if self.follow {
            if let Some((x, y)) = self.head() {
                self.view.follow(x, y);
            }
        }
    }

    /// The current-position marker as painted (`paint`'s geometry), device px: the dot, the
    /// arrow's tip, the 1σ ellipse's semi-axes and how far the end of its major axis turns
    /// (NaN: not drawn).
    fn marker(&self) -> Option<[f64; 7]> {
        let v = self.view;
        let (px, py) = self.head().map(|(x, y)| v.to_px(x, y))?;
        let (mut tip, mut ellipse) = ([f64::NAN; 2], [f64::NAN; 3]);
        if let Some(p) = self.pose {
            let len = ARROW_LEN_CSS_PX * v.device_pixel_ratio;
            if p.heading_rad.is_finite() {
                tip = [px + len * p.heading_rad.cos(), py - len * p.heading_rad.sin()];
            }
            if let Some((l1, l2, angle)) = p.covariance.and_then(sigma_axes) {
                let r = l1 * v.px_per_m;
                ellipse = [r, l2 * v.px_per_m, r * angle];
            }
        }
        Some([px, py, tip[0], tip[1], ellipse[0], ellipse[1], ellipse[2]])
    }

    /// This frame's `Frame` (after `arrange`).
    fn frame(&self) -> Frame {
        Frame { revision: self.revision, view: self.view, marker: self.marker() }
    }

    /// Arranges the view and paints the frame, unless `only_if_changed` and it would look like
    /// the one painted last; true when it painted.
    fn draw(&mut self, ctx: &CanvasRenderingContext2d, only_if_changed: bool) -> bool {
        self.arrange();
        let frame = self.frame();
        if only_if_changed && self.painted.is_some_and(|p| frame.looks_like(&p)) {
            return false;
        }
        self.paint(ctx);
        self.painted = Some(frame);
        true
    }

    fn visible(&self, t: &Track) -> usize {
        if self.t_s.is_nan() { t.pts.len() } else { t.pts.partition_point(|p| p.0 <= self.t_s).max(1).min(t.pts.len()) }
    }

    fn bounds(&self) -> Option<Bounds> {
        let tracks = self.tracks.iter().flat_map(|t| t.pts.iter().map(|p| (p.1, p.2)));
        // The walk, not the whole building: a plan alone is fitted whole.
        let plan = self.plan.as_ref().filter(|_| self.tracks.iter().all(|t| t.pts.is_empty()) && self.pose.is_none()).map(|p| [p.min, p.max]);
        Bounds::of(tracks.chain(self.landmarks.iter().copied()).chain(self.pose.map(|p| (p.x_m, p.y_m))).chain(plan.into_iter().flatten()))
    }

    /// The newest position: the pose, else the end of the first track drawn.
    fn head(&self) -> Option<(f64, f64)> {
        self.pose.map(|p| (p.x_m, p.y_m)).or_else(|| {
            let t = self.tracks.first()?;
            let n = self.visible(t);
            (n > 0).then(|| (t.pts[n - 1].1, t.pts[n - 1].2))
        })
    }

    fn pointer_down(&mut self, id: i32, x: f64, y: f64) {
        if let Some(slot) = self.pointers.iter_mut().find(|p| p.is_none()) {
            *slot = Some((id, x, y));
        }
    }

    fn pointer_up(&mut self, id: i32) {
        for p in self.pointers.iter_mut() {
            if p.is_some_and(|p| p.0 == id) {
                *p = None;
            }
        }
    }

    /// A pointer moved: one pointer pans, two pinch (zoom about their midpoint, pan with it).
    fn pointer_move(&mut self, id: i32, x: f64, y: f64) -> bool {
        let Some(i) = self.pointers.iter().position(|p| p.is_some_and(|p| p.0 == id)) else { return false };
        let (_, ox, oy) = self.pointers[i].expect("found");
        match self.pointers[1 - i] {
            None => self.view.pan_css(x - ox, y - oy),
            Some((_, qx, qy)) => {
                let (d0, d1) = ((ox - qx).hypot(oy - qy), (x - qx).hypot(y - qy));
                let (m0, m1) = (((ox + qx) / 2.0, (oy + qy) / 2.0), ((x + qx) / 2.0, (y + qy) / 2.0));
                if d0 > 1.0 && d1 > 1.0 {
                    self.view.zoom_at_css(d1 / d0, m0.0, m0.1);
                }
                self.view.pan_css(m1.0 - m0.0, m1.1 - m0.1);
            }
        }
        self.pointers[i] = Some((id, x, y));
        true
    }

    /// Paints the scene in the arranged view.
    fn paint(&self, ctx: &CanvasRenderingContext2d) {
        let v = self.view;
        let dpr = v.device_pixel_ratio;
        let (w, h) = (v.width_px, v.height_px);
        ctx.set_fill_style_str("#fbfbf8");
        ctx.fill_rect(0.0, 0.0, w, h);

        // The plan: outside it grey, walkable ground white, obstacles shaded.
        if let Some(plan) = &self.plan {
            ctx.set_fill_style_str("#e9e7e2");
            ctx.fill_rect(0.0, 0.0, w, h);
            // Each outline on its own (overlapping outlines would cancel in one even-odd path).
            ctx.set_fill_style_str("#ffffff");
            for rings in &plan.walkable {
                ctx.begin_path();
                trace_rings(ctx, &v, rings);
                ctx.fill_with_canvas_winding_rule(web_sys::CanvasWindingRule::Evenodd);
            }
            ctx.set_line_width(dpr);
            for (rings, _, blocks) in &plan.areas {
                ctx.set_fill_style_str(if *blocks { "#dcd8cf" } else { "#f3f6ee" });
                ctx.begin_path();
                trace_rings(ctx, &v, rings);
                ctx.fill_with_canvas_winding_rule(web_sys::CanvasWindingRule::Evenodd);
            }
            ctx.set_stroke_style_str("#a29c90");
            ctx.begin_path();
            for rings in plan.walkable.iter().chain(plan.areas.iter().map(|a| &a.0)) {
                trace_rings(ctx, &v, rings);
            }
            ctx.stroke();
        }

        // Metre grid.
        let step = v.grid_step_m();
        let (xa, ya) = v.to_m(0.0, h);
        let (xb, yb) = v.to_m(w, 0.0);
        ctx.set_line_width(dpr);
        ctx.set_stroke_style_str("#e6e8ec");
        ctx.begin_path();
        let mut x = (xa / step).floor() * step;
        while x <= xb {
            let (px, _) = v.to_px(x, 0.0);
            ctx.move_to(px.round() + 0.5, 0.0);
            ctx.line_to(px.round() + 0.5, h);
            x += step;
        }
        let mut y = (ya / step).floor() * step;
        while y <= yb {
            let (_, py) = v.to_px(0.0, y);
            ctx.move_to(0.0, py.round() + 0.5);
            ctx.line_to(w, py.round() + 0.5);
            y += step;
        }
        ctx.stroke();

        // Area names, where they fit inside the area's box.
        ctx.set_font(&format!("{}px sans-serif", (11.0 * dpr).round()));
        if let Some(plan) = &self.plan {
            ctx.set_fill_style_str("#6b665c");
            ctx.set_text_align("center");
            for ((_, name, _), &(lo_m, hi_m)) in plan.areas.iter().zip(&plan.boxes).filter(|(a, _)| !a.1.is_empty()) {
                // The box in px (the canvas's y runs down); too small or off screen: no name, and
                // no text measured.
                let ((x0, y1), (x1, y0)) = (v.to_px(lo_m.0, lo_m.1), v.to_px(hi_m.0, hi_m.1));
                if !(x1 - x0 > 12.0 * dpr && y1 - y0 > 16.0 * dpr && x1 > 0.0 && x0 < w && y1 > 0.0 && y0 < h) {
                    continue;
                }
                let width = ctx.measure_text(name).map_or(f64::INFINITY, |m| m.width());
                if x1 - x0 > width + 6.0 * dpr {
                    let _ = ctx.fill_text(name, 0.5 * (x0 + x1), 0.5 * (y0 + y1) + 4.0 * dpr);
                }
            }
            ctx.set_text_align("start");
        }

        // Particles: dots, darker for heavier ones.
        if !self.particles.is_empty() {
            let w_max = self.particles.iter().map(|p| p.2).fold(0.0, f64::max);
            let size = 2.0 * dpr;
            // One colour; the weight as the alpha (no colour string per particle).
            ctx.set_fill_style_str("rgb(106, 27, 154)");
            for &(x, y, wt) in &self.particles {
                let (px, py) = v.to_px(x, y);
                if px < 0.0 || py < 0.0 || px > w || py > h {
                    continue;
                }
                ctx.set_global_alpha(if w_max > 0.0 { 0.15 + 0.6 * (wt / w_max).clamp(0.0, 1.0) } else { 0.3 });
                ctx.fill_rect(px - 0.5 * size, py - 0.5 * size, size, size);
            }
            ctx.set_global_alpha(1.0);
        }

        // Landmarks.
        ctx.set_font(&format!("{}px sans-serif", (12.0 * dpr).round()));
        for (i, &(lx, ly)) in self.landmarks.iter().enumerate() {
            let (px, py) = v.to_px(lx, ly);
            ctx.set_fill_style_str("#c62828");
            ctx.begin_path();
            let _ = ctx.arc(px, py, 4.0 * dpr, 0.0, std::f64::consts::TAU);
            ctx.fill();
            let _ = ctx.fill_text(&format!("{}", i + 1), px + 6.0 * dpr, py - 6.0 * dpr);
        }

        // Tracks, the first on top.
        ctx.set_line_join("round");
        ctx.set_line_cap("round");
        for t in self.tracks.iter().rev() {
            let n = self.visible(t);
            if n == 0 {
                continue;
            }
            ctx.set_stroke_style_str(&t.colour);
            ctx.set_line_width(2.5 * dpr);
            ctx.begin_path();
            for (i, p) in t.pts[..n].iter().enumerate() {
                let (px, py) = v.to_px(p.1, p.2);
                if i == 0 { ctx.move_to(px, py) } else { ctx.line_to(px, py) }
            }
            ctx.stroke();
        }

        // Pauses: a ring where the samples stopped (the walk between is unknown), with its
        // length; in an animated replay only those already reached.
        ctx.set_line_width(2.0 * dpr);
        for &(from, to, gx, gy) in self.gaps.iter().filter(|g| self.t_s.is_nan() || g.0 <= self.t_s) {
            let (px, py) = v.to_px(gx, gy);
            ctx.set_stroke_style_str("#ef6c00");
            ctx.begin_path();
            let _ = ctx.arc(px, py, 7.0 * dpr, 0.0, std::f64::consts::TAU);
            ctx.stroke();
            ctx.set_fill_style_str("#ef6c00");
            let _ = ctx.fill_text(&format!("gap {:.0} s", to - from), px + 9.0 * dpr, py + 14.0 * dpr);
        }

        // The current position: the pose, or the end of the first track.
        let colour = self.tracks.first().map_or(PALETTE[0], |t| t.colour.as_str()).to_string();
        if let Some((hx, hy)) = self.head() {
            let (px, py) = v.to_px(hx, hy);
            if let Some((l1, l2, angle)) = self.pose.and_then(|p| p.covariance).and_then(sigma_axes) {
                if l1 * v.px_per_m > 0.5 {
                    ctx.set_fill_style_str("rgba(21, 101, 192, 0.12)");
                    ctx.set_stroke_style_str("rgba(21, 101, 192, 0.6)");
                    ctx.set_line_width(dpr);
                    ctx.begin_path();
                    // The canvas's y axis points down: the angle turns the other way.
                    let _ = ctx.ellipse(px, py, l1 * v.px_per_m, (l2 * v.px_per_m).max(0.5), -angle, 0.0, std::f64::consts::TAU);
                    ctx.fill();
                    ctx.stroke();
                }
            }
            ctx.set_fill_style_str(&colour);
            ctx.begin_path();
            let _ = ctx.arc(px, py, 6.0 * dpr, 0.0, std::f64::consts::TAU);
            ctx.fill();
            if let Some(hd) = self.pose.map(|p| p.heading_rad).filter(|h| h.is_finite()) {
                // An arrow: the shaft, then a head at its tip.
                let (len, tip) = (ARROW_LEN_CSS_PX * dpr, 7.0 * dpr);
                let (ex, ey) = (px + len * hd.cos(), py - len * hd.sin());
                ctx.set_stroke_style_str(&colour);
                ctx.set_line_width(2.5 * dpr);
                ctx.begin_path();
                ctx.move_to(px, py);
                ctx.line_to(ex, ey);
                for side in [-1.0, 1.0] {
                    let a = hd + std::f64::consts::PI - side * 0.5;
                    ctx.move_to(ex, ey);
                    ctx.line_to(ex + tip * a.cos(), ey - tip * a.sin());
                }
                ctx.stroke();
            }
        }

        // Legend, top left: one swatch and name per named track.
        let named: Vec<&Track> = self.tracks.iter().filter(|t| !t.name.is_empty()).collect();
        if !named.is_empty() {
            let (x0, y0, row) = (10.0 * dpr, 10.0 * dpr, 18.0 * dpr);
            let width = named.iter().map(|t| ctx.measure_text(&t.name).map_or(60.0 * dpr, |m| m.width())).fold(0.0, f64::max) + 36.0 * dpr;
            ctx.set_fill_style_str("rgba(255, 255, 255, 0.85)");
            ctx.fill_rect(x0, y0, width, row * named.len() as f64 + 8.0 * dpr);
            for (i, t) in named.iter().enumerate() {
                let y = y0 + 4.0 * dpr + row * (i as f64 + 0.5);
                ctx.set_fill_style_str(&t.colour);
                ctx.fill_rect(x0 + 6.0 * dpr, y - 3.0 * dpr, 18.0 * dpr, 6.0 * dpr);
                ctx.set_fill_style_str("#1c2330");
                let _ = ctx.fill_text(&t.name, x0 + 30.0 * dpr, y + 4.0 * dpr);
            }
        }

        // Scale bar, bottom left.
        let (len_m, len_px) = v.scale_bar();
        let (sx, sy) = (24.0 * dpr, h - 16.0 * dpr);
        ctx.set_stroke_style_str("#333");
        ctx.set_line_width(2.0 * dpr);
        ctx.begin_path();
        ctx.move_to(sx, sy);
        ctx.line_to(sx + len_px, sy);
        ctx.stroke();
        ctx.set_fill_style_str("#333");
        let _ = ctx.fill_text(&format!("{len_m} m"), sx, sy - 5.0 * dpr);
    }
}

/// The heading arrow's length, CSS px.
const ARROW_LEN_CSS_PX: f64 = 22.0;

/// The 1σ ellipse of the covariance (east-east, east-north, north-north, m²): its semi-axes
/// (m, major first) and the major axis's angle (rad counter-clockwise from east); `None` when
/// not finite. The principal axes of [[a, b], [b, c]] (39 % of a calibrated 2-D error inside).
fn sigma_axes((a, b, c): (f64, f64, f64)) -> Option<(f64, f64, f64)> {
    if !(a.is_finite() && b.is_finite() && c.is_finite()) {
        return None;
    }
    let (m, d) = (0.5 * (a + c), (0.25 * (a - c) * (a - c) + b * b).sqrt());
    Some(((m + d).max(0.0).sqrt(), (m - d).max(0.0).sqrt(), 0.5 * (2.0 * b).atan2(a - c)))
}

pub(super) fn context(canvas: &HtmlCanvasElement) -> Result<CanvasRenderingContext2d, JsError> {
    canvas
        .get_context("2d")
        .map_err(|_| JsError::new("canvas: no 2d context"))?
        .ok_or_else(|| JsError::new("canvas: no 2d context"))?
        .dyn_into()
        .map_err(|_| JsError::new("canvas: not a 2d context"))
}

/// The CSS size and the pixel ratio of a canvas; the backing store is resized to match (HiDPI).
pub(super) fn fit_backing_store(canvas: &HtmlCanvasElement) -> (f64, f64, f64) {
    let dpr = web_sys::window().map_or(1.0, |w| w.device_pixel_ratio()).clamp(1.0, 3.0);
    let (cw, ch) = (canvas.client_width() as f64, canvas.client_height() as f64);
    if cw >= 1.0 && ch >= 1.0 {
        let (w, h) = ((cw * dpr).round() as u32, (ch * dpr).round() as u32);
        if canvas.width() != w || canvas.height() != h {
            canvas.set_width(w);
            canvas.set_height(h);
        }
    }
    (canvas.width() as f64, canvas.height() as f64, if cw >= 1.0 { canvas.width() as f64 / cw } else { 1.0 })
}

type Listener = (&'static str, Closure<dyn FnMut(web_sys::Event)>);
/// A gesture handler: changes the scene, true when it needs a redraw.
type Gesture = Box<dyn Fn(&mut Scene, &web_sys::Event) -> bool>;

/// Trajectories on a canvas: `new Renderer(canvas)`, `setTrack(name, trajectory)` (the
/// `[t, x, y, …]` of `Navigator.trajectory()`), `setPose(...)`, `draw()`; `attach()` for the
/// gestures (give the canvas `touch-action: none` for pinch on phones).
#[wasm_bindgen]
pub struct Renderer {
    canvas: HtmlCanvasElement,
    ctx: CanvasRenderingContext2d,
    scene: Rc<RefCell<Scene>>,
    listeners: Vec<Listener>,
}

impl Drop for Renderer {
    fn drop(&mut self) {
        self.detach();
    }
}

/// The view as JavaScript sees it (`Renderer.view()`).
#[derive(serde::Serialize)]
struct ViewState {
    center_x_m: f64,
    center_y_m: f64,
    px_per_m: f64,
    device_pixel_ratio: f64,
    width_px: f64,
    height_px: f64,
    mode: ViewMode,
    follow: bool,
    grid_step_m: f64,
}

#[wasm_bindgen]
impl Renderer {
    /// A renderer on `canvas` (throws when it has no 2-D context). Fits everything until the
    /// user pans or zooms.
    #[wasm_bindgen(constructor)]
    pub fn new(canvas: HtmlCanvasElement) -> Result<Renderer, JsError> {
        let ctx = context(&canvas)?;
        let (w, h, dpr) = fit_backing_store(&canvas);
        Ok(Renderer { canvas, ctx, scene: Rc::new(RefCell::new(Scene::new(w, h, dpr))), listeners: Vec::new() })
    }

    fn with<R>(&self, f: impl FnOnce(&mut Scene) -> R) -> Option<R> {
        self.scene.try_borrow_mut().ok().map(|mut s| f(&mut s))
    }

    /// Sets (or replaces) the track `name` from a trajectory `[t, x, y, …]` (s, m east, m
    /// north), in `colour` (CSS; default: the next of the palette). An empty name is left out
    /// of the legend. Non-finite points are skipped.
    #[wasm_bindgen(js_name = setTrack)]
    pub fn set_track(&mut self, name: &str, trajectory: &[f64], colour: Option<String>) {
        let pts = || trajectory.chunks_exact(3).map(|c| (c[0], c[1], c[2])).filter(|p| p.1.is_finite() && p.2.is_finite());
        self.with(|s| {
            let n = s.tracks.len();
            match s.tracks.iter_mut().find(|t| t.name == name) {
                // The same points again (a live page hands over the trail every frame): nothing
                // to copy or redraw.
                Some(t) if pts().eq(t.pts.iter().copied()) && colour.as_ref().is_none_or(|c| *c == t.colour) => return,
                Some(t) => {
                    t.pts = pts().collect();
                    if let Some(c) = colour {
                        t.colour = c;
                    }
                }
                None => s.tracks.push(Track { name: name.to_string(), colour: colour.unwrap_or_else(|| PALETTE[n % PALETTE.len()].to_string()), pts: pts().collect() }),
            }
            s.touch();
        });
    }

    /// Removes every track (and the pose and the gaps).
    #[wasm_bindgen(js_name = clearTracks)]
    pub fn clear_tracks(&mut self) {
        self.with(|s| {
            s.tracks.clear();
            s.gaps.clear();
            s.pose = None;
            s.touch();
        });
    }

    /// Landmarks `[x, y, …]` (m east, m north), numbered from 1.
    #[wasm_bindgen(js_name = setLandmarks)]
    pub fn set_landmarks(&mut self, xy: &[f64]) {
        let l: Vec<(f64, f64)> = xy.chunks_exact(2).map(|c| (c[0], c[1])).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        self.with(|s| {
            if s.landmarks != l {
                s.landmarks = l;
                s.touch();
            }
        });
    }

    /// Pauses in the samples, `[from_t_s, to_t_s, x_m, y_m, …]` (`Navigator.gaps()`,
    /// `Replay.gaps()`), each drawn as a ring labelled with its length.
    #[wasm_bindgen(js_name = setGaps)]
    pub fn set_gaps(&mut self, gaps: &[f64]) {
        let g = || gaps.chunks_exact(4).map(|c| (c[0], c[1], c[2], c[3])).filter(|g| g.0.is_finite() && g.1.is_finite() && g.2.is_finite() && g.3.is_finite());
        self.with(|s| {
            if !g().eq(s.gaps.iter().copied()) {
                s.gaps = g().collect();
                s.touch();
            }
        });
    }

    /// The current position (m), heading (rad counter-clockwise from east; NaN: none) and,
    /// when given, its covariance (east-east, east-north, north-north, m²) drawn as the 1σ
    /// ellipse.
    #[wasm_bindgen(js_name = setPose)]
    pub fn set_pose(&mut self, x_m: f64, y_m: f64, heading_rad: f64, ee_m2: Option<f64>, en_m2: Option<f64>, nn_m2: Option<f64>) {
        let covariance = match (ee_m2, en_m2, nn_m2) {
            (Some(a), Some(b), Some(c)) => Some((a, b, c)),
            _ => None,
        };
        let pose = (x_m.is_finite() && y_m.is_finite()).then_some(Pose { x_m, y_m, heading_rad, covariance });
        self.with(|s| s.pose = pose);
    }

    /// The floor plan to draw under the tracks (`FloorPlan`): walkable ground white, obstacles
    /// shaded, their names where they fit; the tracks must then be in the plan's frame
    /// (`Navigator.withPlan`, `replayLogOnPlan`, `Replay.placeOn`). A plan alone is fitted whole;
    /// with tracks, the fit is theirs.
    #[wasm_bindgen(js_name = setPlan)]
    pub fn set_plan(&mut self, plan: &super::JsFloorPlan) {
        let d = PlanDrawing::of(&plan.plan);
        self.with(|s| {
            s.plan = Some(d);
            s.touch();
        });
    }

    /// No plan under the tracks.
    #[wasm_bindgen(js_name = clearPlan)]
    pub fn clear_plan(&mut self) {
        self.with(|s| {
            s.plan = None;
            s.touch();
        });
    }

    /// The particle cloud to draw, `[x, y, weight, …]` (`Navigator.particles()`); empty: none.
    #[wasm_bindgen(js_name = setParticles)]
    pub fn set_particles(&mut self, xyw: &[f64]) {
        let p = || xyw.chunks_exact(3).map(|c| (c[0], c[1], c[2])).filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite());
        self.with(|s| {
            if !p().eq(s.particles.iter().copied()) {
                s.particles = p().collect();
                s.touch();
            }
        });
    }

    /// The point under (`x`, `y`) CSS px from the canvas's top-left corner, as `[x_m, y_m]` (to
    /// let a user tap where they stand on the plan).
    #[wasm_bindgen(js_name = toMetres)]
    pub fn to_metres(&self, x_css: f64, y_css: f64) -> Vec<f64> {
        self.with(|s| {
            let dpr = s.view.device_pixel_ratio;
            let (x, y) = s.view.to_m(x_css * dpr, y_css * dpr);
            vec![x, y]
        })
        .unwrap_or_default()
    }

    /// Draws every track up to time `t_s` (s; NaN: all of it), for an animated replay.
    #[wasm_bindgen(js_name = setTime)]
    pub fn set_time(&mut self, t_s: f64) {
        self.with(|s| {
            if s.t_s.to_bits() != t_s.to_bits() {
                s.t_s = t_s;
                s.touch();
            }
        });
    }

    /// Follow: keep the current position in view (panning near the edges) without refitting.
    #[wasm_bindgen(js_name = setFollow)]
    pub fn set_follow(&mut self, on: bool) {
        self.with(|s| {
            s.follow = on;
            s.touch();
            if on && s.view.mode == ViewMode::Fit {
                s.view.mode = ViewMode::Follow;
            }
        });
    }

    /// Back to fitting everything (as a double-click does).
    pub fn fit(&mut self) {
        self.with(|s| s.view.mode = ViewMode::Fit);
    }

    /// Pans by (`dx`, `dy`) CSS px (the drawing moves with it).
    #[wasm_bindgen(js_name = panBy)]
    pub fn pan_by(&mut self, dx_css: f64, dy_css: f64) {
        self.with(|s| s.view.pan_css(dx_css, dy_css));
    }

    /// Zooms by `factor` about (`x`, `y`) CSS px from the canvas's top-left corner.
    #[wasm_bindgen(js_name = zoomAt)]
    pub fn zoom_at(&mut self, factor: f64, x_css: f64, y_css: f64) {
        self.with(|s| s.view.zoom_at_css(factor, x_css, y_css));
    }

    /// `{ center_x_m, center_y_m, px_per_m, device_pixel_ratio, width_px, height_px, mode:
    /// "fit" | "follow" | "manual", follow, grid_step_m }` (pixels: the canvas's device pixels).
    #[wasm_bindgen(unchecked_return_type = "{ center_x_m: number; center_y_m: number; px_per_m: number; device_pixel_ratio: number; width_px: number; height_px: number; mode: \"fit\" | \"follow\" | \"manual\"; follow: boolean; grid_step_m: number }")]
    pub fn view(&self) -> JsValue {
        let s = self.scene.borrow();
        let v = s.view;
        super::to_js(&ViewState { center_x_m: v.center_x_m, center_y_m: v.center_y_m, px_per_m: v.px_per_m, device_pixel_ratio: v.device_pixel_ratio, width_px: v.width_px, height_px: v.height_px, mode: v.mode, follow: s.follow, grid_step_m: v.grid_step_m() })
    }

    /// Draws the scene, the backing store first sized to the canvas's CSS size × the pixel ratio.
    pub fn draw(&self) {
        self.render(false);
    }

    /// As `draw()`, but only when the frame would differ from the one drawn last: new data (a
    /// track, the pose moved by a quarter pixel or more, landmarks, gaps, the plan, particles,
    /// the time shown), another view (a gesture, follow, the canvas resized). True when it drew.
    /// For a page that redraws every animation frame while the walk changes a step at a time
    /// (a live session): an unchanged frame costs neither painting nor compositing.
    #[wasm_bindgen(js_name = drawIfChanged)]
    pub fn draw_if_changed(&self) -> bool {
        self.render(true)
    }

    /// The backing store sized to the canvas, then `Scene::draw`; false when the scene is busy
    /// (a gesture drawing it) or the frame was unchanged.
    fn render(&self, only_if_changed: bool) -> bool {
        let (w, h, dpr) = fit_backing_store(&self.canvas);
        let Ok(mut s) = self.scene.try_borrow_mut() else { return false };
        s.view.resize(w, h, dpr);
        s.draw(&self.ctx, only_if_changed)
    }

    /// Listens to the canvas's pointer, wheel and double-click events: drag pans, two fingers
    /// pinch, the wheel zooms about the pointer, a double-click fits again; each redraws.
    /// Calling it twice changes nothing; `detach()` (or `free()`) removes the listeners.
    pub fn attach(&mut self) -> Result<(), JsError> {
        if !self.listeners.is_empty() {
            return Ok(());
        }
        let make = |f: Gesture| {
            let (scene, canvas, ctx) = (self.scene.clone(), self.canvas.clone(), self.ctx.clone());
            Closure::wrap(Box::new(move |e: web_sys::Event| {
                let Ok(mut s) = scene.try_borrow_mut() else { return };
                if f(&mut s, &e) {
                    let (w, h, dpr) = fit_backing_store(&canvas);
                    s.view.resize(w, h, dpr);
                    s.draw(&ctx, false);
                }
            }) as Box<dyn FnMut(web_sys::Event)>)
        };
        let xy = |e: &web_sys::Event| e.dyn_ref::<web_sys::MouseEvent>().map(|m| (m.offset_x() as f64, m.offset_y() as f64));
        let id = |e: &web_sys::Event| e.dyn_ref::<web_sys::PointerEvent>().map(|p| p.pointer_id());
        let canvas = self.canvas.clone();
        self.listeners = vec![
            ("pointerdown", make(Box::new(move |s, e| {
                if let (Some(i), Some((x, y))) = (id(e), xy(e)) {
                    let _ = canvas.set_pointer_capture(i);
                    s.pointer_down(i, x, y);
                }
                false
            }))),
            ("pointermove", make(Box::new(move |s, e| match (id(e), xy(e)) {
                (Some(i), Some((x, y))) => s.pointer_move(i, x, y),
                _ => false,
            }))),
            ("pointerup", make(Box::new(move |s, e| {
                if let Some(i) = id(e) {
                    s.pointer_up(i);
                }
                false
            }))),
            ("pointercancel", make(Box::new(move |s, e| {
                if let Some(i) = id(e) {
                    s.pointer_up(i);
                }
                false
            }))),
            ("wheel", make(Box::new(move |s, e| {
                let (Some(w), Some((x, y))) = (e.dyn_ref::<web_sys::WheelEvent>(), xy(e)) else { return false };
                e.prevent_default();
                s.view.zoom_at_css((-w.delta_y() * 0.0015).exp(), x, y);
                true
            }))),
            ("dblclick", make(Box::new(move |s, _| {
                s.view.mode = ViewMode::Fit;
                true
            }))),
        ];
        for (name, f) in &self.listeners {
            let opts = web_sys::AddEventListenerOptions::new();
            opts.set_passive(false);
            self.canvas
                .add_event_listener_with_callback_and_add_event_listener_options(name, f.as_ref().unchecked_ref(), &opts)
                .map_err(|_| JsError::new("canvas: could not add an event listener"))?;
        }
        Ok(())
    }

    /// Removes the gesture listeners.
    pub fn detach(&mut self) {
        for (name, f) in self.listeners.drain(..) {
            let _ = self.canvas.remove_event_listener_with_callback(name, f.as_ref().unchecked_ref());
        }
    }
}

/// One-shot drawing for `Navigator.draw` and `Replay.draw`: `pts[..upto]` (bounds from all of
/// them and the landmarks), fitted, with the heading and the 1σ ellipse of `covariance`.
pub(crate) fn draw_scene(
    canvas: &HtmlCanvasElement,
    pts: &[(f64, f64)],
    upto: usize,
    landmarks: &[(f64, f64)],
    heading_rad: Option<f64>,
    covariance: Option<(f64, f64, f64)>,
) -> Result<(), JsError> {
    let ctx = context(canvas)?;
    let (w, h) = (canvas.width() as f64, canvas.height() as f64);
    let dpr = web_sys::window().map_or(1.0, |w| w.device_pixel_ratio()).clamp(1.0, 3.0);
    let mut s = Scene::new(w, h, dpr);
    let upto = upto.min(pts.len());
    s.tracks.push(Track { name: String::new(), colour: PALETTE[0].to_string(), pts: pts.iter().enumerate().map(|(i, p)| (i as f64, p.0, p.1)).collect() });
    s.landmarks = landmarks.to_vec();
    if upto > 0 {
        s.t_s = (upto - 1) as f64;
        let p = pts[upto - 1];
        s.pose = Some(Pose { x_m: p.0, y_m: p.1, heading_rad: heading_rad.unwrap_or(f64::NAN), covariance });
    }
    // The whole extent stays fixed as the path grows (an animated replay).
    if let Some(b) = s.bounds() {
        s.view.fit(b);
    }
    s.view.mode = ViewMode::Manual;
    s.draw(&ctx, false);
    Ok(())
}
