//! SVG figures (native only): a trajectory over its landmarks, drawn with `plotters`.
use plotters::prelude::*;

/// The plotting backend failed to draw (its message).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("svg: {0}")]
pub struct SvgError(pub String);

impl SvgError {
    fn new(e: impl std::fmt::Display) -> Self {
        SvgError(e.to_string())
    }
}

/// Layers of a trajectory figure, ENU metres.
#[derive(Debug, Clone, Default)]
pub struct TrajectoryFigure<'a> {
    /// Title line.
    pub title: &'a str,
    /// Estimated path `(east, north)`.
    pub estimate: &'a [(f64, f64)],
    /// Ground-truth path, if known.
    pub truth: &'a [(f64, f64)],
    /// Landmarks `(east, north)`, numbered from 1 in the figure.
    pub landmarks: &'a [(f64, f64)],
    /// A floor plan drawn under the tracks (walkable ground white, obstacles blue), moved by
    /// the offset (m) into the figure's frame.
    pub plan: Option<(&'a crate::map::FloorPlan, (f64, f64))>,
}

/// Renders the figure to an SVG document (equal scale on both axes, metre grid).
pub fn trajectory_svg(fig: &TrajectoryFigure<'_>) -> Result<String, SvgError> {
    let all = fig.estimate.iter().chain(fig.truth).chain(fig.landmarks).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in all {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    // Equal aspect: square extent around the centre, with a margin.
    let half = ((x1 - x0).max(y1 - y0) / 2.0).max(1.0) * 1.08;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (720, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(SvgError::new)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(fig.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))
            .map_err(SvgError::new)?;
        chart.configure_mesh().x_desc("east (m)").y_desc("north (m)").light_line_style(WHITE.mix(0.0)).draw().map_err(SvgError::new)?;
        if let Some((plan, (dx, dy))) = fig.plan {
            let (vx0, vx1, vy0, vy1) = (cx - half, cx + half, cy - half, cy + half);
            let visible = |r: &[(f64, f64)]| r.iter().any(|&(x, y)| x + dx >= vx0 - 50.0 && x + dx <= vx1 + 50.0 && y + dy >= vy0 - 50.0 && y + dy <= vy1 + 50.0);
            let ring = |r: &[(f64, f64)]| r.iter().map(|&(x, y)| (x + dx, y + dy)).collect::<Vec<_>>();
            for p in plan.walkable() {
                chart.draw_series(std::iter::once(Polygon::new(ring(&p.outer), RGBColor(250, 250, 250).filled()))).map_err(SvgError::new)?;
                let mut closed = ring(&p.outer);
                closed.extend(closed.first().copied());
                chart.draw_series(std::iter::once(PathElement::new(closed, BLACK.stroke_width(1)))).map_err(SvgError::new)?;
            }
            for a in plan.areas().iter().filter(|a| visible(&a.polygon.outer)) {
                let fill = if a.blocks { RGBColor(196, 226, 240) } else { RGBColor(226, 240, 210) };
                chart.draw_series(std::iter::once(Polygon::new(ring(&a.polygon.outer), fill.filled()))).map_err(SvgError::new)?;
                let mut closed = ring(&a.polygon.outer);
                closed.extend(closed.first().copied());
                chart.draw_series(std::iter::once(PathElement::new(closed, RGBColor(130, 170, 200).stroke_width(1)))).map_err(SvgError::new)?;
            }
        }
        if !fig.truth.is_empty() {
            chart
                .draw_series(LineSeries::new(fig.truth.iter().copied(), RGBColor(120, 120, 120).stroke_width(2)))
                .map_err(SvgError::new)?
                .label("truth")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(120, 120, 120)));
        }
        chart
            .draw_series(LineSeries::new(fig.estimate.iter().copied(), RGBColor(20, 90, 200).stroke_width(2)))
            .map_err(SvgError::new)?
            .label("estimate")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(20, 90, 200)));
        chart
            .draw_series(fig.landmarks.iter().enumerate().map(|(i, &p)| {
                EmptyElement::at(p) + Circle::new((0, 0), 5, RGBColor(200, 40, 40).filled()) + Text::new(format!("{}", i + 1), (7, -14), ("sans-serif", 12))
            }))
            .map_err(SvgError::new)?;
        chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.85)).draw().map_err(SvgError::new)?;
        root.present().map_err(SvgError::new)?;
    }
    Ok(out)
}


/// Renders empirical CDFs of errors (metres), one curve per named set, to an SVG document.
pub fn error_cdf_svg(title: &str, curves: &[(String, Vec<f64>)]) -> Result<String, SvgError> {
    const COLORS: [RGBColor; 8] = [
        RGBColor(21, 101, 192),
        RGBColor(198, 40, 40),
        RGBColor(46, 125, 50),
        RGBColor(239, 108, 0),
        RGBColor(106, 27, 154),
        RGBColor(0, 131, 143),
        RGBColor(93, 64, 55),
        RGBColor(96, 96, 96),
    ];
    let sorted: Vec<(&str, Vec<f64>)> = curves
        .iter()
        .map(|(n, v)| {
            let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            (n.as_str(), v)
        })
        .collect();
    // x range up to the largest 95th percentile, so that one outlier does not squash the plot.
    let x_max = sorted
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(_, v)| v[((v.len() - 1) as f64 * 0.95) as usize])
        .fold(1.0f64, f64::max)
        * 1.2;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (760, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(SvgError::new)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d(0.0..x_max, 0.0..1.0)
            .map_err(SvgError::new)?;
        chart.configure_mesh().x_desc("error (m)").y_desc("fraction of landmarks").draw().map_err(SvgError::new)?;
        for (i, (name, v)) in sorted.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let n = v.len().max(1) as f64;
            let pts = v.iter().enumerate().flat_map(|(k, &x)| [(x, k as f64 / n), (x, (k + 1) as f64 / n)]);
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(SvgError::new)?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .draw()
            .map_err(SvgError::new)?;
        root.present().map_err(SvgError::new)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn renders_an_svg() {
        let svg = trajectory_svg(&TrajectoryFigure { title: "t", estimate: &[(0.0, 0.0), (3.0, 4.0)], truth: &[], landmarks: &[(0.0, 0.0)], plan: None }).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("polyline"));
        assert!(trajectory_svg(&TrajectoryFigure::default()).is_ok());
    }
    #[test]
    fn renders_a_cdf() {
        let svg = error_cdf_svg("cdf", &[("a".into(), vec![1.0, 2.0, f64::NAN]), ("b".into(), vec![])]).unwrap();
        assert!(svg.contains("polyline"));
    }
}
