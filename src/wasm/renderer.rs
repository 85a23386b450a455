//! Trajectory drawing on a `<canvas>` through web-sys: path, current position and heading,
//! landmarks, metre scale.

use wasm_bindgen::prelude::*;
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement};

/// Draws `pts[..upto]` (bounds from all of `pts` and `landmarks`) with a metre scale bar, and the
/// 1σ ellipse of `covariance` (east-east, east-north, north-north, m²) at the current position.
pub(crate) fn draw_scene(
    canvas: &HtmlCanvasElement,
    pts: &[(f64, f64)],
    upto: usize,
    landmarks: &[(f64, f64)],
    heading_rad: Option<f64>,
    covariance: Option<(f64, f64, f64)>,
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
        if let Some((a, b, c)) = covariance.filter(|c| c.0.is_finite() && c.1.is_finite() && c.2.is_finite()) {
            // Principal axes of [[a, b], [b, c]]: the 1σ ellipse (39 % of a calibrated 2-D error).
            let (m, d) = (0.5 * (a + c), (0.25 * (a - c) * (a - c) + b * b).sqrt());
            let (l1, l2) = ((m + d).max(0.0).sqrt(), (m - d).max(0.0).sqrt());
            let angle = 0.5 * (2.0 * b).atan2(a - c);
            if l1 * scale > 0.5 {
                ctx.set_fill_style_str("rgba(21, 101, 192, 0.12)");
                ctx.set_stroke_style_str("rgba(21, 101, 192, 0.6)");
                ctx.set_line_width(1.0);
                ctx.begin_path();
                // The canvas's y axis points down: the angle turns the other way.
                let _ = ctx.ellipse(px, py, l1 * scale, (l2 * scale).max(0.5), -angle, 0.0, std::f64::consts::TAU);
                ctx.fill();
                ctx.stroke();
                ctx.set_stroke_style_str("#1565c0");
                ctx.set_line_width(2.5);
            }
        }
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
