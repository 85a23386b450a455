//! The map view of a trajectory drawing: metres (east, north) to canvas pixels, with auto-fit,
//! follow, pan and zoom (the gestures' geometry), the metre grid's spacing and the scale bar.
//! Pure geometry, tested natively; the wasm renderer (`wasm::Renderer`) draws with it.
//!
//! Pixels are the canvas's device pixels (its backing store: CSS pixels × `device_pixel_ratio`),
//! x to the right, y down; metres are east and north.

use serde::Serialize;

/// Settings of a view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ViewSettings {
    /// Free border around the fitted extent, CSS px. Default 24. Range [0, 500].
    pub margin_css_px: f64,
    /// Smallest extent shown by auto-fit, m (a path of a few steps is not blown up). Default 10.
    pub min_span_m: f64,
    /// While following, the position is kept inside the inner part of the canvas that leaves
    /// this fraction free on each side. Default 0.2. Range [0, 0.45].
    pub follow_margin: f64,
    /// Zoom limits, device px per metre. Default 0.05 to 5000.
    pub min_px_per_m: f64,
    /// See `min_px_per_m`.
    pub max_px_per_m: f64,
    /// Smallest spacing of the metre grid on screen, CSS px. Default 40.
    pub min_grid_css_px: f64,
}

impl Default for ViewSettings {
    fn default() -> Self {
        Self { margin_css_px: 24.0, min_span_m: 10.0, follow_margin: 0.2, min_px_per_m: 0.05, max_px_per_m: 5000.0, min_grid_css_px: 40.0 }
    }
}

/// How the view moves as the drawing grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewMode {
    /// Fit everything, every frame (until the user pans or zooms).
    Fit,
    /// Keep the current position in view, panning when it nears an edge; the scale is kept.
    Follow,
    /// Where the user put it.
    Manual,
}

/// An axis-aligned extent in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bounds {
    /// West edge, m.
    pub x0: f64,
    /// East edge, m.
    pub x1: f64,
    /// South edge, m.
    pub y0: f64,
    /// North edge, m.
    pub y1: f64,
}

impl Bounds {
    /// The extent of the finite points, `None` when there is none.
    pub fn of(points: impl IntoIterator<Item = (f64, f64)>) -> Option<Bounds> {
        let mut b: Option<Bounds> = None;
        for (x, y) in points.into_iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            b = Some(match b {
                None => Bounds { x0: x, x1: x, y0: y, y1: y },
                Some(b) => Bounds { x0: b.x0.min(x), x1: b.x1.max(x), y0: b.y0.min(y), y1: b.y1.max(y) },
            });
        }
        b
    }
}

/// The view: canvas size, pixel ratio, centre and scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct View {
    settings: ViewSettings,
    /// Canvas width, device px.
    pub width_px: f64,
    /// Canvas height, device px.
    pub height_px: f64,
    /// Device pixels per CSS pixel.
    pub device_pixel_ratio: f64,
    /// Centre of the canvas, m east.
    pub center_x_m: f64,
    /// Centre of the canvas, m north.
    pub center_y_m: f64,
    /// Device pixels per metre.
    pub px_per_m: f64,
    /// How it moves.
    pub mode: ViewMode,
}

fn finite_pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl View {
    /// A view of a `width_px` × `height_px` canvas at `device_pixel_ratio`, fitting (−5, 5) m.
    pub fn new(settings: ViewSettings, width_px: f64, height_px: f64, device_pixel_ratio: f64) -> Self {
        let mut v = Self { settings, width_px: 1.0, height_px: 1.0, device_pixel_ratio: 1.0, center_x_m: 0.0, center_y_m: 0.0, px_per_m: 1.0, mode: ViewMode::Fit };
        v.resize(width_px, height_px, device_pixel_ratio);
        v.fit(Bounds { x0: -5.0, x1: 5.0, y0: -5.0, y1: 5.0 });
        v.mode = ViewMode::Fit;
        v
    }

    /// The settings.
    pub fn settings(&self) -> &ViewSettings {
        &self.settings
    }

    /// A new canvas size (device px) and pixel ratio; invalid values are ignored.
    pub fn resize(&mut self, width_px: f64, height_px: f64, device_pixel_ratio: f64) {
        if finite_pos(width_px) && finite_pos(height_px) {
            self.width_px = width_px;
            self.height_px = height_px;
        }
        if finite_pos(device_pixel_ratio) {
            self.device_pixel_ratio = device_pixel_ratio.clamp(0.25, 8.0);
        }
    }

    fn clamp_scale(&self, s: f64) -> f64 {
        s.clamp(self.settings.min_px_per_m, self.settings.max_px_per_m)
    }

    /// Fits `b` (at least `min_span_m` wide and high) inside the margins; the mode is unchanged.
    pub fn fit(&mut self, b: Bounds) {
        let span = self.settings.min_span_m;
        let (cx, cy) = ((b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0);
        if !(cx.is_finite() && cy.is_finite()) {
            return;
        }
        let (wm, hm) = ((b.x1 - b.x0).max(span), (b.y1 - b.y0).max(span));
        let m = 2.0 * self.settings.margin_css_px * self.device_pixel_ratio;
        let s = ((self.width_px - m).max(1.0) / wm).min((self.height_px - m).max(1.0) / hm);
        self.center_x_m = cx;
        self.center_y_m = cy;
        self.px_per_m = self.clamp_scale(s);
    }

    /// Metres → device pixels.
    pub fn to_px(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        (self.width_px / 2.0 + (x_m - self.center_x_m) * self.px_per_m, self.height_px / 2.0 - (y_m - self.center_y_m) * self.px_per_m)
    }

    /// Device pixels → metres.
    pub fn to_m(&self, x_px: f64, y_px: f64) -> (f64, f64) {
        (self.center_x_m + (x_px - self.width_px / 2.0) / self.px_per_m, self.center_y_m - (y_px - self.height_px / 2.0) / self.px_per_m)
    }

    /// A drag by (`dx`, `dy`) CSS px: the drawing moves with the pointer. Switches to manual.
    pub fn pan_css(&mut self, dx_css: f64, dy_css: f64) {
        if !(dx_css.is_finite() && dy_css.is_finite()) {
            return;
        }
        let k = self.device_pixel_ratio / self.px_per_m;
        self.center_x_m -= dx_css * k;
        self.center_y_m += dy_css * k;
        self.mode = ViewMode::Manual;
    }

    /// Zooms by `factor` about the point at (`x_css`, `y_css`) (CSS px from the canvas's
    /// top-left), which stays where it is: a wheel notch, or a pinch (factor = the ratio of the
    /// fingers' distances, the point their midpoint). Switches to manual.
    pub fn zoom_at_css(&mut self, factor: f64, x_css: f64, y_css: f64) {
        if !(finite_pos(factor) && x_css.is_finite() && y_css.is_finite()) {
            return;
        }
        let (px, py) = (x_css * self.device_pixel_ratio, y_css * self.device_pixel_ratio);
        let anchor = self.to_m(px, py);
        self.px_per_m = self.clamp_scale(self.px_per_m * factor);
        // Put the anchor back under the point.
        self.center_x_m = anchor.0 - (px - self.width_px / 2.0) / self.px_per_m;
        self.center_y_m = anchor.1 + (py - self.height_px / 2.0) / self.px_per_m;
        self.mode = ViewMode::Manual;
    }

    /// Follow mode: pans just enough to keep (`x_m`, `y_m`) inside the inner box.
    pub fn follow(&mut self, x_m: f64, y_m: f64) {
        if !(x_m.is_finite() && y_m.is_finite()) {
            return;
        }
        let f = self.settings.follow_margin.clamp(0.0, 0.45);
        let (px, py) = self.to_px(x_m, y_m);
        let (lo_x, hi_x) = (self.width_px * f, self.width_px * (1.0 - f));
        let (lo_y, hi_y) = (self.height_px * f, self.height_px * (1.0 - f));
        let dx = if px < lo_x { px - lo_x } else if px > hi_x { px - hi_x } else { 0.0 };
        let dy = if py < lo_y { py - lo_y } else if py > hi_y { py - hi_y } else { 0.0 };
        self.center_x_m += dx / self.px_per_m;
        self.center_y_m -= dy / self.px_per_m;
    }

    /// Spacing of the metre grid: the smallest 1-2-5 × 10ⁿ m at least `min_grid_css_px` apart.
    pub fn grid_step_m(&self) -> f64 {
        let min_m = self.settings.min_grid_css_px * self.device_pixel_ratio / self.px_per_m;
        nice_at_least(min_m)
    }

    /// Scale bar: the largest 1-2-5 × 10ⁿ m at most a quarter of the width, and its length in
    /// device px.
    pub fn scale_bar(&self) -> (f64, f64) {
        let target = self.width_px / 4.0 / self.px_per_m;
        let mag = 10f64.powf(target.log10().floor());
        let len = [5.0, 2.0, 1.0].iter().map(|k| k * mag).find(|l| *l <= target).unwrap_or(mag);
        (len, len * self.px_per_m)
    }
}

/// The smallest 1, 2 or 5 × 10ⁿ not below `v` (v > 0).
fn nice_at_least(v: f64) -> f64 {
    if !finite_pos(v) {
        return 1.0;
    }
    let mag = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|k| k * mag).find(|s| *s >= v * (1.0 - 1e-12)).unwrap_or(10.0 * mag)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view() -> View {
        View::new(ViewSettings::default(), 800.0, 600.0, 2.0)
    }

    #[test]
    fn fit_keeps_everything_inside_the_margins() {
        let mut v = view();
        let b = Bounds { x0: -30.0, x1: 10.0, y0: 5.0, y1: 25.0 };
        v.fit(b);
        for (x, y) in [(b.x0, b.y0), (b.x1, b.y1), (b.x0, b.y1), (b.x1, b.y0)] {
            let (px, py) = v.to_px(x, y);
            assert!((48.0 - 1e-9..=752.0 + 1e-9).contains(&px) && (48.0 - 1e-9..=552.0 + 1e-9).contains(&py), "{px} {py}");
        }
        // The limiting axis touches the margin.
        let (l, _) = v.to_px(b.x0, 0.0);
        assert!((l - 48.0).abs() < 1e-9);
        // A tiny path is shown at the minimum span, not blown up.
        v.fit(Bounds { x0: 0.0, x1: 0.1, y0: 0.0, y1: 0.1 });
        assert!((v.px_per_m - (600.0 - 96.0) / 10.0).abs() < 1e-9);
    }

    #[test]
    fn to_px_and_to_m_are_inverse_and_north_is_up() {
        let v = view();
        let (px, py) = v.to_px(3.0, -2.0);
        let (x, y) = v.to_m(px, py);
        assert!((x - 3.0).abs() < 1e-12 && (y + 2.0).abs() < 1e-12);
        assert!(v.to_px(0.0, 1.0).1 < v.to_px(0.0, 0.0).1, "north is up on screen");
    }

    #[test]
    fn a_drag_moves_the_drawing_with_the_pointer_in_css_pixels() {
        let mut v = view();
        let before = v.to_px(1.0, 1.0);
        v.pan_css(10.0, -5.0);
        let after = v.to_px(1.0, 1.0);
        // 10 CSS px right and 5 up are 20 and 10 device px at a ratio of 2.
        assert!((after.0 - before.0 - 20.0).abs() < 1e-9 && (after.1 - before.1 + 10.0).abs() < 1e-9);
        assert_eq!(v.mode, ViewMode::Manual);
    }

    #[test]
    fn zoom_keeps_the_point_under_the_cursor_and_respects_the_limits() {
        let mut v = view();
        let (cx, cy) = (123.0, 77.0); // CSS px
        let anchor = v.to_m(cx * 2.0, cy * 2.0);
        let s0 = v.px_per_m;
        v.zoom_at_css(1.5, cx, cy);
        assert!((v.px_per_m - 1.5 * s0).abs() < 1e-9);
        let again = v.to_m(cx * 2.0, cy * 2.0);
        assert!((again.0 - anchor.0).abs() < 1e-9 && (again.1 - anchor.1).abs() < 1e-9);
        v.zoom_at_css(1e12, 0.0, 0.0);
        assert_eq!(v.px_per_m, 5000.0);
        v.zoom_at_css(f64::NAN, 0.0, 0.0);
        v.zoom_at_css(-1.0, 0.0, 0.0);
        assert_eq!(v.px_per_m, 5000.0);
    }

    #[test]
    fn follow_pans_only_when_the_position_nears_an_edge() {
        let mut v = view();
        v.follow(0.0, 0.0);
        assert_eq!((v.center_x_m, v.center_y_m), (0.0, 0.0));
        v.follow(1000.0, 0.0);
        let (px, _) = v.to_px(1000.0, 0.0);
        assert!((px - 800.0 * 0.8).abs() < 1e-6, "{px}");
    }

    #[test]
    fn grid_and_scale_bar_are_round_numbers() {
        let v = view();
        let g = v.grid_step_m();
        assert!(g * v.px_per_m >= 80.0 - 1e-9 && (g / 2.0) * v.px_per_m < 80.0 + 1e-9 || (g / 2.5) * v.px_per_m < 80.0, "{g}");
        assert!([1.0, 2.0, 5.0].iter().any(|k| ((g / k).log10() - (g / k).log10().round()).abs() < 1e-9));
        let (len, px) = v.scale_bar();
        assert!(px <= 200.0 + 1e-9 && px > 40.0, "{len} m = {px} px");
        assert_eq!(nice_at_least(3.0), 5.0);
        assert_eq!(nice_at_least(0.011), 0.02);
        assert_eq!(nice_at_least(10.0), 10.0);
    }
}
