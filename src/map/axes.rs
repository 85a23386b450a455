//! The plan's local axes: the wall direction (modulo 90°) that stands out near each place. A
//! mall's corridors mostly run along the floor's dominant axis
//! ([`super::FloorPlan::dominant_azimuth_deg`]), but an atrium's or a wing's run along their own;
//! a straight walk there is straight along its part of the plan, not along the floor's axis.
//! Built once per plan, a grid of cells each holding the azimuth of the edges within a radius.

use super::FloorPlan;

/// Most cells in the grid (the cell grows for a larger plan): 65,536 × 4 bytes.
const MAX_CELLS: usize = 1 << 16;

/// Degrees either side of a histogram bin that count towards its peak.
const PEAK_HALF_WIDTH: i32 = 3;

/// The azimuth (degrees clockwise from north, in [0, 90)) that the most edge length runs along
/// or across in a length-weighted histogram of 1° bins (`bins`, modulo 90°), smoothed over ±3°;
/// `None` when no direction holds twice a uniform share there.
pub(crate) fn peak_azimuth_deg(bins: &[f64; 90]) -> Option<f64> {
    let total: f64 = bins.iter().sum();
    if !(total > 0.0) {
        return None;
    }
    let smooth = |k: i32| (-PEAK_HALF_WIDTH..=PEAK_HALF_WIDTH).map(|d| bins[(k + d).rem_euclid(90) as usize]).sum::<f64>();
    let (best, peak) = (0..90).map(|k| (k, smooth(k))).fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    let width = (2 * PEAK_HALF_WIDTH + 1) as f64;
    if peak < 2.0 * total * width / 90.0 {
        return None;
    }
    // Refined: the length-weighted circular mean (period 90°) of the bins around the peak.
    let (mut c, mut s) = (0.0, 0.0);
    for d in -PEAK_HALF_WIDTH..=PEAK_HALF_WIDTH {
        let k = (best + d).rem_euclid(90);
        let ang = ((k as f64 + 0.5) * 4.0).to_radians();
        c += bins[k as usize] * ang.cos();
        s += bins[k as usize] * ang.sin();
    }
    Some((s.atan2(c).to_degrees() / 4.0).rem_euclid(90.0))
}

/// Adds an edge's length to its azimuth's bin (modulo 90°).
pub(crate) fn add_edge(bins: &mut [f64; 90], (dx, dy): (f64, f64), length_m: f64) {
    if length_m > 0.0 && length_m.is_finite() {
        let az = dx.atan2(dy).to_degrees().rem_euclid(90.0);
        bins[(az as usize).min(89)] += length_m;
    }
}

/// The length of segment `a`–`b` inside the disc of radius `r` about `c`, m.
fn length_in_disc(a: (f64, f64), b: (f64, f64), c: (f64, f64), r: f64) -> f64 {
    let d = (b.0 - a.0, b.1 - a.1);
    let f = (a.0 - c.0, a.1 - c.1);
    let qa = d.0 * d.0 + d.1 * d.1;
    if !(qa > 0.0) {
        return 0.0;
    }
    let qb = 2.0 * (f.0 * d.0 + f.1 * d.1);
    let qc = f.0 * f.0 + f.1 * f.1 - r * r;
    let disc = qb * qb - 4.0 * qa * qc;
    if !(disc > 0.0) {
        return 0.0;
    }
    let sq = disc.sqrt();
    let (t1, t2) = ((-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa));
    (t2.min(1.0) - t1.max(0.0)).max(0.0) * qa.sqrt()
}

/// The local axes of a plan: per cell, the azimuth the walls within a radius stand out along.
#[derive(Debug, Clone)]
pub struct LocalAxes {
    min_m: (f64, f64),
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Per cell, degrees clockwise from north in [0, 90); NaN where no direction stands out.
    azimuth_deg: Vec<f32>,
}

impl LocalAxes {
    /// The axes of `plan` on cells of `cell_m` (grown so that the grid holds at most 65,536
    /// cells), each from the outline and obstacle edges within `radius_m` of its centre (at
    /// least `radius_m` of wall there, and one direction holding twice a uniform share of it).
    pub fn new(plan: &FloorPlan, cell_m: f64, radius_m: f64) -> Self {
        let (lo, hi) = (plan.min_m(), plan.max_m());
        let (w, h) = ((hi.0 - lo.0).max(0.0), (hi.1 - lo.1).max(0.0));
        let mut cell = if cell_m > 0.0 && cell_m.is_finite() { cell_m } else { 4.0 };
        while ((w / cell).ceil() + 1.0) * ((h / cell).ceil() + 1.0) > MAX_CELLS as f64 {
            cell *= 2.0;
        }
        let (nx, ny) = ((w / cell).ceil() as usize + 1, (h / cell).ceil() as usize + 1);
        let r = if radius_m > 0.0 && radius_m.is_finite() { radius_m } else { 10.0 };
        // The edges, bucketed on a grid of buckets at least `r` wide (an edge in each bucket its
        // box meets), so that a cell's disc meets at most 3 × 3 buckets; no more buckets than
        // cells.
        let edges: Vec<((f64, f64), (f64, f64))> = plan.blocking_rings().flat_map(|ring| (0..ring.len()).map(move |i| (ring[i], ring[(i + 1) % ring.len()]))).collect();
        let bucket_m = r.max(cell);
        let (bx, by) = ((w / bucket_m).ceil() as usize + 1, (h / bucket_m).ceil() as usize + 1);
        let bucket_of = |v: f64, o: f64, n: usize| (((v - o) / bucket_m).floor().max(0.0) as usize).min(n - 1);
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); bx * by];
        for (i, &(a, b)) in edges.iter().enumerate() {
            let (x0, x1) = (bucket_of(a.0.min(b.0), lo.0, bx), bucket_of(a.0.max(b.0), lo.0, bx));
            let (y0, y1) = (bucket_of(a.1.min(b.1), lo.1, by), bucket_of(a.1.max(b.1), lo.1, by));
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    buckets[yy * bx + xx].push(i as u32);
                }
            }
        }
        let mut seen = vec![u32::MAX; edges.len()];
        let mut azimuth_deg = vec![f32::NAN; nx * ny];
        let mut bins = [0.0f64; 90];
        for cy in 0..ny {
            for cx in 0..nx {
                let k = cy * nx + cx;
                let c = (lo.0 + (cx as f64 + 0.5) * cell, lo.1 + (cy as f64 + 0.5) * cell);
                bins.fill(0.0);
                let (ux, uy) = (bucket_of(c.0, lo.0, bx), bucket_of(c.1, lo.1, by));
                for yy in uy.saturating_sub(1)..=(uy + 1).min(by - 1) {
                    for xx in ux.saturating_sub(1)..=(ux + 1).min(bx - 1) {
                        for &e in &buckets[yy * bx + xx] {
                            if seen[e as usize] == k as u32 {
                                continue;
                            }
                            seen[e as usize] = k as u32;
                            let (a, b) = edges[e as usize];
                            add_edge(&mut bins, (b.0 - a.0, b.1 - a.1), length_in_disc(a, b, c, r));
                        }
                    }
                }
                if bins.iter().sum::<f64>() >= r {
                    if let Some(az) = peak_azimuth_deg(&bins) {
                        azimuth_deg[k] = az as f32;
                    }
                }
            }
        }
        Self { min_m: lo, cell_m: cell, nx, ny, azimuth_deg }
    }

    /// The local azimuth at (`x_m`, `y_m`), degrees clockwise from north in [0, 90); `None`
    /// off the grid, for a position that is not finite, or where no direction stands out.
    pub fn azimuth_deg_at(&self, x_m: f64, y_m: f64) -> Option<f64> {
        let (fx, fy) = ((x_m - self.min_m.0) / self.cell_m, (y_m - self.min_m.1) / self.cell_m);
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64) {
            return None;
        }
        let a = self.azimuth_deg[fy as usize * self.nx + fx as usize];
        a.is_finite().then_some(f64::from(a))
    }

    /// The grid's cell, m.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Heap memory, bytes.
    pub fn bytes(&self) -> usize {
        self.azimuth_deg.len() * std::mem::size_of::<f32>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Area, PlanDiagnostics, Polygon};

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<(f64, f64)> {
        vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    }

    /// A square ring turned by `deg` about (`cx`, `cy`).
    fn turned(ring: Vec<(f64, f64)>, deg: f64, c: (f64, f64)) -> Vec<(f64, f64)> {
        let (s, k) = deg.to_radians().sin_cos();
        ring.into_iter().map(|(x, y)| (c.0 + k * (x - c.0) - s * (y - c.1), c.1 + s * (x - c.0) + k * (y - c.1))).collect()
    }

    #[test]
    fn a_part_turned_from_the_rest_has_its_own_axis() {
        // A 200 × 100 m floor; in its west half shops on the floor's axes, in its east half
        // shops turned by 30°.
        let mut areas = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                let (x, y) = (10.0 + 20.0 * i as f64, 10.0 + 20.0 * j as f64);
                areas.push(Area { name: String::new(), blocks: true, polygon: Polygon { outer: rect(x, y, x + 10.0, y + 10.0), holes: vec![] } });
                let (x, y) = (110.0 + 20.0 * i as f64, 10.0 + 20.0 * j as f64);
                let ring = turned(rect(x, y, x + 10.0, y + 10.0), 30.0, (x + 5.0, y + 5.0));
                areas.push(Area { name: String::new(), blocks: true, polygon: Polygon { outer: ring, holes: vec![] } });
            }
        }
        let plan = FloorPlan::new(vec![Polygon { outer: rect(0.0, 0.0, 200.0, 100.0), holes: vec![] }], areas, None, PlanDiagnostics::default()).unwrap();
        let axes = LocalAxes::new(&plan, 4.0, 15.0);
        let west = axes.azimuth_deg_at(45.0, 45.0).unwrap();
        let east = axes.azimuth_deg_at(145.0, 45.0).unwrap();
        assert!(west.min(90.0 - west) < 1.0, "{west}");
        // Turned 30° counter-clockwise: an azimuth 30° less, modulo 90°.
        assert!((east - 60.0).abs() < 1.0, "{east}");
        assert_eq!(axes.azimuth_deg_at(f64::NAN, 0.0), None);
        assert_eq!(axes.azimuth_deg_at(-10.0, 0.0), None);
    }

    #[test]
    fn a_large_plan_gets_larger_cells_not_more_memory() {
        let shop = Area { name: String::new(), blocks: true, polygon: Polygon { outer: rect(100.0, 100.0, 140.0, 120.0), holes: vec![] } };
        let plan = FloorPlan::new(vec![Polygon { outer: rect(0.0, 0.0, 4000.0, 4000.0), holes: vec![] }], vec![shop], None, PlanDiagnostics::default()).unwrap();
        let axes = LocalAxes::new(&plan, 4.0, 8.0);
        assert!(axes.cell_m() >= 16.0, "{}", axes.cell_m());
        assert!(axes.bytes() <= MAX_CELLS * 4);
        // Next to the shop its walls stand out; in the open floor nothing does.
        assert!(axes.azimuth_deg_at(120.0, 122.0).is_some());
        assert_eq!(axes.azimuth_deg_at(2000.0, 2000.0), None);
        // A radius or cell that is not a positive number falls back to the defaults.
        let d = LocalAxes::new(&plan, f64::NAN, -1.0);
        assert!(d.cell_m() > 0.0);
    }

    #[test]
    fn the_length_in_a_disc_is_the_chord() {
        assert!((length_in_disc((-10.0, 0.0), (10.0, 0.0), (0.0, 0.0), 5.0) - 10.0).abs() < 1e-9);
        assert!((length_in_disc((0.0, 0.0), (10.0, 0.0), (0.0, 0.0), 5.0) - 5.0).abs() < 1e-9);
        assert_eq!(length_in_disc((0.0, 6.0), (10.0, 6.0), (0.0, 0.0), 5.0), 0.0);
        assert_eq!(length_in_disc((1.0, 1.0), (1.0, 1.0), (0.0, 0.0), 5.0), 0.0);
    }
}
