//! A generated floor plan around a path: corridors along it, rooms everywhere else. The demo and
//! the tests that run without recorded data put the synthetic walk on it
//! ([`crate::synthetic::default_walk_plan_geojson`]).

/// GeoJSON (metres, the path's frame) of a plan whose walkable ground is every cell of
/// `cell_m` within `half_width_m` of the polyline `path` (m), inside a rectangle `margin_m`
/// larger than the path's box; the other cells are rooms, merged along rows, named `room`.
pub fn corridor_plan_geojson(path: &[(f64, f64)], half_width_m: f64, cell_m: f64, margin_m: f64) -> String {
    corridor_plan(path, half_width_m, cell_m, margin_m, |x, y| (x, y))
}

/// [`corridor_plan_geojson`] with each vertex written as `coords(x, y)` (for example longitude
/// and latitude: [`crate::synthetic::default_walk_plan_geojson`]).
pub fn corridor_plan(path: &[(f64, f64)], half_width_m: f64, cell_m: f64, margin_m: f64, coords: impl Fn(f64, f64) -> (f64, f64)) -> String {
    let cell_m = if cell_m.is_finite() && cell_m >= 0.25 { cell_m } else { 1.0 };
    let pts: Vec<(f64, f64)> = path.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    let (mut lo, mut hi) = ((0.0f64, 0.0f64), (1.0f64, 1.0f64));
    if let Some(&p) = pts.first() {
        lo = p;
        hi = p;
    }
    for &(x, y) in &pts {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let m = if margin_m.is_finite() { margin_m.clamp(0.0, 100.0) } else { 5.0 };
    let (x0, y0) = (((lo.0 - m) / cell_m).floor() * cell_m, ((lo.1 - m) / cell_m).floor() * cell_m);
    let nx = (((hi.0 + m - x0) / cell_m).ceil() as usize).clamp(1, 2000);
    let ny = (((hi.1 + m - y0) / cell_m).ceil() as usize).clamp(1, 2000);
    let near = |x: f64, y: f64| {
        pts.windows(2).any(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let l2 = dx * dx + dy * dy;
            let t = if l2 > 0.0 { (((x - a.0) * dx + (y - a.1) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
            (a.0 + t * dx - x).hypot(a.1 + t * dy - y) <= half_width_m
        }) || pts.len() == 1 && (pts[0].0 - x).hypot(pts[0].1 - y) <= half_width_m
    };
    let rect = |xa: f64, ya: f64, xb: f64, yb: f64| {
        let v: Vec<String> = [(xa, ya), (xb, ya), (xb, yb), (xa, yb), (xa, ya)].iter().map(|&(x, y)| coords(x, y)).map(|(u, v)| format!("[{u},{v}]")).collect();
        format!("[[{}]]", v.join(","))
    };
    let mut features = vec![format!(
        r#"{{"type":"Feature","properties":{{"type":"floor","name":"synthetic floor"}},"geometry":{{"type":"Polygon","coordinates":{}}}}}"#,
        rect(x0, y0, x0 + nx as f64 * cell_m, y0 + ny as f64 * cell_m)
    )];
    for j in 0..ny {
        let yc = y0 + (j as f64 + 0.5) * cell_m;
        let mut i = 0;
        while i < nx {
            if near(x0 + (i as f64 + 0.5) * cell_m, yc) {
                i += 1;
                continue;
            }
            let start = i;
            while i < nx && !near(x0 + (i as f64 + 0.5) * cell_m, yc) {
                i += 1;
            }
            let (xa, xb) = (x0 + start as f64 * cell_m, x0 + i as f64 * cell_m);
            let (ya, yb) = (y0 + j as f64 * cell_m, y0 + (j + 1) as f64 * cell_m);
            features.push(format!(r#"{{"type":"Feature","properties":{{"name":"room"}},"geometry":{{"type":"Polygon","coordinates":{}}}}}"#, rect(xa, ya, xb, yb)));
        }
    }
    format!(r#"{{"type":"FeatureCollection","features":[{}]}}"#, features.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::geojson::{read, Coordinates, ReadSettings};

    #[test]
    fn the_path_is_walkable_and_the_rest_blocks() {
        let path = [(0.0, 0.0), (0.0, 14.0), (8.0, 14.0)];
        let text = corridor_plan_geojson(&path, 1.5, 1.0, 5.0);
        let plan = read(&text, &ReadSettings { coordinates: Coordinates::Metres, ..Default::default() }).unwrap();
        assert!(plan.is_walkable(0.0, 7.0) && plan.is_walkable(4.0, 14.0));
        assert!(!plan.is_walkable(5.0, 5.0));
        assert!(plan.crosses_wall((0.0, 7.0), (5.0, 7.0)));
        assert!(!plan.crosses_wall((0.0, 7.0), (0.0, 8.0)));
    }
}
