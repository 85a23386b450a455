//! How well the plan's axes describe the directions walkers walk: for every straight segment of
//! at least 4 m between two waypoints, the angle (modulo 90°) from its bearing to the floor's
//! dominant axis and to the local axis at its midpoint (`map::axes::LocalAxes`, cells of 4 m,
//! each radius given), as length-weighted shares within 8°, 8-20° and beyond 20°, and the share
//! of segment length with no local axis. For issue 31 (docs/map.md, "Each part's own axes").
//!   cargo run --release -p inertial-nav-research --bin local_axes -- ../shared/data/ms-indoor/site1/B1/*.txt.gz
use inertial_nav::io::{read_log_file, ReaderSettings};
use inertial_nav::map::axes::LocalAxes;
use inertial_nav::map::{geojson::ReadSettings, FloorPlan};
use std::collections::HashMap;

/// Angle between two azimuths modulo 90°, degrees in [0, 45].
fn off(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(90.0);
    d.min(90.0 - d)
}

fn main() {
    const RADII: [f64; 5] = [6.0, 8.0, 10.0, 15.0, 25.0];
    let mut plans: HashMap<std::path::PathBuf, Option<(FloorPlan, Option<f64>, Vec<LocalAxes>)>> = HashMap::new();
    // Per axis source (the floor's, then each radius): length within 8°, 8-20°, beyond, none.
    let mut shares = vec![[0.0f64; 4]; 1 + RADII.len()];
    for f in std::env::args().skip(1) {
        let path = std::path::PathBuf::from(&f);
        let dir = path.parent().unwrap().to_path_buf();
        let entry = plans.entry(dir.clone()).or_insert_with(|| {
            let text = std::fs::read_to_string(dir.join("geojson_map.json")).ok()?;
            let plan = FloorPlan::from_geojson(&text, &ReadSettings::default()).ok()?;
            let floor = plan.dominant_azimuth_deg();
            let local = RADII.iter().map(|&r| LocalAxes::new(&plan, 4.0, r)).collect();
            Some((plan, floor, local))
        });
        let Some((plan, floor, local)) = entry.as_ref() else { continue };
        let Ok(rec) = read_log_file(&path, &ReaderSettings::default()) else { continue };
        let pts: Vec<(f64, f64)> = rec.landmarks().iter().filter_map(|l| plan.position_of(&l.position)).collect();
        for w in pts.windows(2) {
            let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
            let l = dx.hypot(dy);
            if l < 4.0 {
                continue;
            }
            let bearing = dx.atan2(dy).to_degrees();
            let mid = ((w[0].0 + w[1].0) / 2.0, (w[0].1 + w[1].1) / 2.0);
            let axes = std::iter::once(*floor).chain(local.iter().map(|a| a.azimuth_deg_at(mid.0, mid.1)));
            for (k, a) in axes.enumerate() {
                let bin = match a.map(|a| off(bearing, a)) {
                    Some(d) if d <= 8.0 => 0,
                    Some(d) if d <= 20.0 => 1,
                    Some(_) => 2,
                    None => 3,
                };
                shares[k][bin] += l;
            }
        }
    }
    for (k, s) in shares.iter().enumerate() {
        let total: f64 = s.iter().sum();
        let name = if k == 0 { "the floor's axis".to_string() } else { format!("local, radius {} m", RADII[k - 1]) };
        println!(
            "{name:>20}: within 8° {:.2}, 8-20° {:.2}, beyond 20° {:.2}, no axis {:.2} (of {total:.0} m of segments)",
            s[0] / total,
            s[1] / total,
            s[2] / total,
            s[3] / total
        );
    }
}
