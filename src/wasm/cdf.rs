//! [`draw_cdf`]: the landmark error CDFs of a replay on a `<canvas>`, one curve per method in
//! the renderer's track colours.

use super::renderer::{context, fit_backing_store, PALETTE};
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

/// Draws the empirical CDFs of error series on `canvas`: `errors` holds every series one after
/// the other, `lengths` their lengths and `names` (newline-separated) their names, coloured as
/// the renderer's tracks. x: error, m (0 to the largest, rounded up); y: fraction of landmarks.
#[wasm_bindgen(js_name = drawCdf)]
pub fn draw_cdf(canvas: &HtmlCanvasElement, errors: &[f64], lengths: &[u32], names: &str) -> Result<(), JsError> {
    let ctx = context(canvas)?;
    let (w, h, dpr) = fit_backing_store(canvas);
    ctx.set_fill_style_str("#fbfbf8");
    ctx.fill_rect(0.0, 0.0, w, h);
    let mut series = Vec::new();
    let mut at = 0usize;
    for (&n, name) in lengths.iter().zip(names.split('\n').chain(std::iter::repeat(""))) {
        let n = n as usize;
        let Some(part) = errors.get(at..at + n) else { return Err(JsError::new("drawCdf: lengths exceed the errors")) };
        at += n;
        let mut v: Vec<f64> = part.iter().copied().filter(|e| e.is_finite() && *e >= 0.0).collect();
        v.sort_by(f64::total_cmp);
        series.push((name.to_string(), v));
    }
    let max = series.iter().filter_map(|s| s.1.last().copied()).fold(1.0, f64::max);
    let top = {
        let m = 10f64.powf(max.log10().floor());
        [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0].iter().map(|k| k * m).find(|x| *x >= max).unwrap_or(10.0 * m)
    };
    let (l, r, t, b) = (40.0 * dpr, 24.0 * dpr, 12.0 * dpr, 28.0 * dpr);
    let px = |e: f64| l + (w - l - r) * e / top;
    let py = |f: f64| h - b - (h - t - b) * f;
    ctx.set_font(&format!("{}px sans-serif", (11.0 * dpr).round()));
    ctx.set_stroke_style_str("#d9dee6");
    ctx.set_line_width(dpr);
    ctx.set_fill_style_str("#5d6878");
    ctx.begin_path();
    for i in 0..=4 {
        let f = i as f64 / 4.0;
        ctx.move_to(l, py(f));
        ctx.line_to(w - r, py(f));
        let _ = ctx.fill_text(&format!("{:.0}%", f * 100.0), 4.0 * dpr, py(f) + 4.0 * dpr);
        let e = top * f;
        ctx.move_to(px(e), t);
        ctx.line_to(px(e), h - b);
        let _ = ctx.fill_text(&format!("{} m", (e * 100.0).round() / 100.0), px(e) - 8.0 * dpr, h - 8.0 * dpr);
    }
    ctx.stroke();
    for (i, (name, v)) in series.iter().enumerate() {
        if v.is_empty() {
            continue;
        }
        let colour = PALETTE[i % PALETTE.len()];
        ctx.set_stroke_style_str(colour);
        ctx.set_line_width(2.0 * dpr);
        ctx.begin_path();
        ctx.move_to(px(0.0), py(0.0));
        let n = v.len() as f64;
        for (k, &e) in v.iter().enumerate() {
            ctx.line_to(px(e), py(k as f64 / n));
            ctx.line_to(px(e), py((k + 1) as f64 / n));
        }
        ctx.line_to(px(top), py(1.0));
        ctx.stroke();
        ctx.set_fill_style_str(colour);
        // Names bottom right, where a CDF has reached 100 % and left the space free.
        let _ = ctx.fill_text(name, w - r - 150.0 * dpr, h - b - (14.0 * (series.len() - i) as f64) * dpr);
    }
    Ok(())
}
