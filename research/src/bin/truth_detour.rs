//! How much the mall's truth (the waypoint polyline) shortens a walk where a straight segment
//! between two waypoints crosses a wall of the floor plan: the walker went round, at least by the
//! shortest walkable path on the plan's grid (8-connected). A lower bound on the polyline's
//! distance error from detours (it knows nothing of weaving or of corners cut), for issue 32.
//!   cargo run --release -p inertial-nav-research --bin truth_detour -- ../shared/data/ms-indoor/site1/*/*.txt.gz
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::map::{geojson::ReadSettings, FloorPlan};
use std::collections::{BinaryHeap, HashMap};

/// Shortest 8-connected walkable path on the plan's grid from `a` to `b`, m, searched within
/// `margin` m of the segment's box; `None` if none is found.
fn shortest(plan: &FloorPlan, a: (f64, f64), b: (f64, f64), margin: f64) -> Option<f64> {
    let r = plan.resolution_m().max(0.25);
    let (x0, y0) = (a.0.min(b.0) - margin, a.1.min(b.1) - margin);
    let (nx, ny) = ((((a.0.max(b.0) + margin) - x0) / r) as i64 + 1, (((a.1.max(b.1) + margin) - y0) / r) as i64 + 1);
    let cell = |p: (f64, f64)| (((p.0 - x0) / r) as i64, ((p.1 - y0) / r) as i64);
    let centre = |c: (i64, i64)| (x0 + (c.0 as f64 + 0.5) * r, y0 + (c.1 as f64 + 0.5) * r);
    let (s, t) = (cell(a), cell(b));
    let mut dist: HashMap<(i64, i64), f64> = HashMap::new();
    let mut heap = BinaryHeap::new();
    dist.insert(s, 0.0);
    heap.push((std::cmp::Reverse((0.0f64 * 1000.0) as i64), s));
    while let Some((std::cmp::Reverse(dk), c)) = heap.pop() {
        let d = dk as f64 / 1000.0;
        if c == t {
            return Some(d);
        }
        if d > dist.get(&c).copied().unwrap_or(f64::INFINITY) + 1e-9 {
            continue;
        }
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
            let n = (c.0 + dx, c.1 + dy);
            if n.0 < 0 || n.1 < 0 || n.0 >= nx || n.1 >= ny {
                continue;
            }
            let (p, q) = (centre(c), centre(n));
            if n != t && !plan.is_walkable(q.0, q.1) || plan.crosses_wall(p, q) {
                continue;
            }
            let nd = d + r * if dx != 0 && dy != 0 { std::f64::consts::SQRT_2 } else { 1.0 };
            if nd + 1e-9 < dist.get(&n).copied().unwrap_or(f64::INFINITY) {
                dist.insert(n, nd);
                heap.push((std::cmp::Reverse((nd * 1000.0) as i64), n));
            }
        }
    }
    None
}

fn main() {
    let mut plans: HashMap<std::path::PathBuf, Option<FloorPlan>> = HashMap::new();
    let (mut walks, mut crossing_walks, mut segs, mut crossing, mut unresolved) = (0, 0, 0, 0, 0);
    let mut shares: Vec<f64> = Vec::new();
    for f in std::env::args().skip(1) {
        let path = std::path::PathBuf::from(&f);
        let dir = path.parent().unwrap().to_path_buf();
        let plan = plans.entry(dir.clone()).or_insert_with(|| {
            let text = std::fs::read_to_string(dir.join("geojson_map.json")).ok()?;
            FloorPlan::from_geojson(&text, &ReadSettings::default()).ok()
        });
        let Some(plan) = plan.as_ref() else { continue };
        let Ok(rec) = read_log_file(&path, &ReaderSettings::default()) else { continue };
        let pts: Vec<(f64, f64)> = rec.landmarks().iter().filter_map(|l| plan.position_of(&l.position)).collect();
        if pts.len() < 2 {
            continue;
        }
        walks += 1;
        let (mut chord, mut extra, mut any) = (0.0, 0.0, false);
        for w in pts.windows(2) {
            let l = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            chord += l;
            segs += 1;
            if plan.crosses_wall(w[0], w[1]) {
                crossing += 1;
                any = true;
                match shortest(plan, w[0], w[1], 15.0) {
                    Some(d) => extra += (d - l).max(0.0),
                    None => unresolved += 1,
                }
            }
        }
        crossing_walks += usize::from(any);
        if chord > 0.0 {
            shares.push(100.0 * extra / chord);
        }
    }
    shares.sort_by(f64::total_cmp);
    let q = |p: f64| shares.get(((shares.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(f64::NAN);
    let mean = shares.iter().sum::<f64>() / shares.len().max(1) as f64;
    println!("{walks} walks, {segs} segments; {crossing} segments in {crossing_walks} walks cross a wall ({unresolved} with no path found)");
    println!("detour beyond the polyline, % of its length per walk: mean {mean:.2}, p50 {:.2}, p90 {:.2}, max {:.2}", q(0.5), q(0.9), q(1.0));
}
