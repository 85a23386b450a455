//! The plan's two indexes, built once per plan:
//! * [`EdgeGrid`]: every outline and obstacle edge filed under the grid cells it passes through
//!   (cells of [`EdgeGrid::CELL_M`]); a step of about a metre looks at one to four cells, so
//!   "does this step cross an edge" costs a few segment tests whatever the plan's size;
//! * [`Raster`]: the walkable area as a bitmap (one bit per cell of 0.2 m, coarser for a large
//!   plan so that it stays under [`Raster::MAX_CELLS`]), filled by scanlines from the polygons.
//!
//! Both are flat arrays (no allocation after building, no pointers to chase).

use super::Polygon;

/// Edges filed by grid cell (compressed rows: `start[c]..start[c + 1]` in `items`).
#[derive(Debug, Clone)]
pub struct EdgeGrid {
    origin: (f64, f64),
    cell_m: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    edges: Vec<[f64; 4]>,
}

/// Whether segments `p1-p2` and `q1-q2` intersect (touching counts).
fn segments_intersect(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let orient = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let on = |a: (f64, f64), b: (f64, f64), c: (f64, f64), d: f64| d == 0.0 && c.0 >= a.0.min(b.0) && c.0 <= a.0.max(b.0) && c.1 >= a.1.min(b.1) && c.1 <= a.1.max(b.1);
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

/// Whether a closed ring crosses itself (two non-adjacent edges intersect). O(n²): rings of
/// plans have tens to hundreds of points, and this runs once per plan.
pub fn self_intersects(ring: &[(f64, f64)]) -> bool {
    let n = ring.len();
    if n < 4 {
        return false;
    }
    let e = |i: usize| (ring[i], ring[(i + 1) % n]);
    for i in 0..n {
        let (a1, a2) = e(i);
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through the closing edge
            }
            let (b1, b2) = e(j);
            if segments_intersect(a1, a2, b1, b2) {
                return true;
            }
        }
    }
    false
}

impl EdgeGrid {
    /// Cell size, m: about two steps.
    pub const CELL_M: f64 = 2.0;

    /// Files every edge of `rings` (closed) over the box `lo`-`hi` (edges outside it are clipped
    /// to the border cells).
    pub fn build<'a>(rings: impl Iterator<Item = &'a Vec<(f64, f64)>> + Clone, lo: (f64, f64), hi: (f64, f64)) -> Self {
        let cell_m = Self::CELL_M.max((hi.0 - lo.0).max(hi.1 - lo.1) / 2048.0);
        let origin = (lo.0 - cell_m, lo.1 - cell_m);
        let nx = (((hi.0 - origin.0) / cell_m).ceil() as usize + 2).max(1);
        let ny = (((hi.1 - origin.1) / cell_m).ceil() as usize + 2).max(1);
        let mut edges = Vec::new();
        for r in rings {
            let n = r.len();
            for i in 0..n {
                let (a, b) = (r[i], r[(i + 1) % n]);
                if a != b {
                    edges.push([a.0, a.1, b.0, b.1]);
                }
            }
        }
        let cell_of = |x: f64, y: f64| -> (usize, usize) {
            let cx = ((x - origin.0) / cell_m).floor().clamp(0.0, (nx - 1) as f64) as usize;
            let cy = ((y - origin.1) / cell_m).floor().clamp(0.0, (ny - 1) as f64) as usize;
            (cx, cy)
        };
        // Two passes (count, fill) over the cells each edge's box covers that the edge touches.
        let mut count = vec![0u32; nx * ny + 1];
        let visit = |f: &mut dyn FnMut(usize, usize)| {
            for (k, e) in edges.iter().enumerate() {
                let (x0, y0) = cell_of(e[0].min(e[2]), e[1].min(e[3]));
                let (x1, y1) = cell_of(e[0].max(e[2]), e[1].max(e[3]));
                for cy in y0..=y1 {
                    for cx in x0..=x1 {
                        let bx = origin.0 + cx as f64 * cell_m;
                        let by = origin.1 + cy as f64 * cell_m;
                        if segment_touches_box((e[0], e[1]), (e[2], e[3]), (bx, by), (bx + cell_m, by + cell_m)) {
                            f(cy * nx + cx, k);
                        }
                    }
                }
            }
        };
        visit(&mut |c, _| count[c + 1] += 1);
        for i in 1..count.len() {
            count[i] += count[i - 1];
        }
        let start = count.clone();
        let mut fill = count;
        let mut items = vec![0u32; start[nx * ny] as usize];
        visit(&mut |c, k| {
            items[fill[c] as usize] = k as u32;
            fill[c] += 1;
        });
        Self { origin, cell_m, nx, ny, start, items, edges }
    }

    /// Edges filed.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Heap memory, bytes.
    pub fn bytes(&self) -> usize {
        self.start.len() * 4 + self.items.len() * 4 + self.edges.len() * 32
    }

    /// Whether the segment `a`-`b` touches any filed edge. Non-finite input: `true` (a step
    /// nobody can check is not a free pass).
    pub fn crosses(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            return true;
        }
        let cell = |v: f64, o: f64, n: usize| ((v - o) / self.cell_m).floor().clamp(0.0, (n - 1) as f64) as usize;
        let (x0, x1) = (cell(a.0.min(b.0), self.origin.0, self.nx), cell(a.0.max(b.0), self.origin.0, self.nx));
        let (y0, y1) = (cell(a.1.min(b.1), self.origin.1, self.ny), cell(a.1.max(b.1), self.origin.1, self.ny));
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                let c = cy * self.nx + cx;
                for &k in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                    let e = self.edges[k as usize];
                    if segments_intersect(a, b, (e[0], e[1]), (e[2], e[3])) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Whether segment `a`-`b` touches the box `lo`-`hi` (Liang-Barsky clipping).
fn segment_touches_box(a: (f64, f64), b: (f64, f64), lo: (f64, f64), hi: (f64, f64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - lo.0), (dx, hi.0 - a.0), (-dy, a.1 - lo.1), (dy, hi.1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The walkable area as a bitmap.
#[derive(Debug, Clone)]
pub struct Raster {
    origin: (f64, f64),
    cell_m: f64,
    nx: usize,
    ny: usize,
    bits: Vec<u64>,
    walkable_cells: usize,
}

impl Raster {
    /// Finest cell, m.
    pub const CELL_M: f64 = 0.2;
    /// Most cells (4 Mi: 512 KiB of bits).
    pub const MAX_CELLS: usize = 1 << 22;

    /// Fills the cells whose centre lies inside a walkable polygon and outside every blocking one.
    pub fn build(walkable: &[Polygon], blocking: &[&Polygon], lo: (f64, f64), hi: (f64, f64)) -> Self {
        let (w, h) = (hi.0 - lo.0, hi.1 - lo.1);
        let cell_m = Self::CELL_M.max((w * h / Self::MAX_CELLS as f64).sqrt() * 1.01);
        let nx = ((w / cell_m).ceil() as usize).max(1);
        let ny = ((h / cell_m).ceil() as usize).max(1);
        let mut r = Self { origin: lo, cell_m, nx, ny, bits: vec![0; (nx * ny).div_ceil(64)], walkable_cells: 0 };
        for p in walkable {
            r.fill(p, true);
        }
        for p in blocking {
            r.fill(p, false);
        }
        r.walkable_cells = r.bits.iter().map(|b| b.count_ones() as usize).sum();
        r
    }

    /// Sets (or clears) the cells whose centres are inside `p` (even-odd over all its rings).
    fn fill(&mut self, p: &Polygon, value: bool) {
        let rings: Vec<&Vec<(f64, f64)>> = std::iter::once(&p.outer).chain(&p.holes).collect();
        let (ymin, ymax) = rings.iter().flat_map(|r| r.iter()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, y)| (a.min(y), b.max(y)));
        if !(ymin.is_finite() && ymax.is_finite()) {
            return;
        }
        let row0 = (((ymin - self.origin.1) / self.cell_m - 0.5).ceil().max(0.0)) as usize;
        let row1 = (((ymax - self.origin.1) / self.cell_m - 0.5).floor().min(self.ny as f64 - 1.0)).max(-1.0);
        if row1 < 0.0 {
            return;
        }
        let mut xs: Vec<f64> = Vec::new();
        for row in row0..=(row1 as usize) {
            let y = self.origin.1 + (row as f64 + 0.5) * self.cell_m;
            xs.clear();
            for r in &rings {
                let n = r.len();
                for i in 0..n {
                    let (a, b) = (r[i], r[(i + 1) % n]);
                    if (a.1 > y) != (b.1 > y) {
                        xs.push(a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1));
                    }
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                let c0 = ((pair[0] - self.origin.0) / self.cell_m - 0.5).ceil().max(0.0) as usize;
                let c1 = ((pair[1] - self.origin.0) / self.cell_m - 0.5).floor().min(self.nx as f64 - 1.0);
                if c1 < 0.0 {
                    continue;
                }
                for c in c0..=(c1 as usize) {
                    let i = row * self.nx + c;
                    if value {
                        self.bits[i / 64] |= 1 << (i % 64);
                    } else {
                        self.bits[i / 64] &= !(1 << (i % 64));
                    }
                }
            }
        }
    }

    fn cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let cx = (x - self.origin.0) / self.cell_m;
        let cy = (y - self.origin.1) / self.cell_m;
        // NaN fails both comparisons.
        if cx >= 0.0 && cy >= 0.0 && cx < self.nx as f64 && cy < self.ny as f64 {
            Some((cx as usize, cy as usize))
        } else {
            None
        }
    }

    fn bit(&self, cx: usize, cy: usize) -> bool {
        let i = cy * self.nx + cx;
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }

    /// Whether (x, y) is in a walkable cell (outside the box or not finite: no).
    pub fn get(&self, x: f64, y: f64) -> bool {
        self.cell(x, y).is_some_and(|(cx, cy)| self.bit(cx, cy))
    }

    /// Cell size, m.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Walkable share of the box.
    pub fn share(&self) -> f64 {
        self.walkable_cells as f64 / (self.nx * self.ny) as f64
    }

    /// Heap memory, bytes.
    pub fn bytes(&self) -> usize {
        self.bits.len() * 8
    }

    /// The centre of the walkable cell nearest (x, y) within `max_m`, searched ring by ring of
    /// cells around it (the first ring holding one; within a ring the nearest).
    pub fn nearest(&self, x: f64, y: f64, max_m: f64) -> Option<(f64, f64)> {
        if !(x.is_finite() && y.is_finite() && max_m >= 0.0) {
            return None;
        }
        let fx = (x - self.origin.0) / self.cell_m;
        let fy = (y - self.origin.1) / self.cell_m;
        let (ix, iy) = (fx.floor() as i64, fy.floor() as i64);
        let rmax = (max_m / self.cell_m).ceil().min((self.nx + self.ny) as f64) as i64;
        let centre = |cx: i64, cy: i64| (self.origin.0 + (cx as f64 + 0.5) * self.cell_m, self.origin.1 + (cy as f64 + 0.5) * self.cell_m);
        for r in 0..=rmax {
            let mut best: Option<(f64, (f64, f64))> = None;
            let mut try_cell = |cx: i64, cy: i64| {
                if cx < 0 || cy < 0 || cx >= self.nx as i64 || cy >= self.ny as i64 || !self.bit(cx as usize, cy as usize) {
                    return;
                }
                let c = centre(cx, cy);
                let d = (c.0 - x).hypot(c.1 - y);
                if d <= max_m && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, c));
                }
            };
            if r == 0 {
                try_cell(ix, iy);
            } else {
                for k in -r..=r {
                    try_cell(ix + k, iy - r);
                    try_cell(ix + k, iy + r);
                }
                for k in -r + 1..r {
                    try_cell(ix - r, iy + k);
                    try_cell(ix + r, iy + k);
                }
            }
            if let Some((_, c)) = best {
                return Some(c);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, s: f64) -> Vec<(f64, f64)> {
        vec![(x0, y0), (x0 + s, y0), (x0 + s, y0 + s), (x0, y0 + s)]
    }

    #[test]
    fn a_step_through_a_wall_crosses_and_one_beside_it_does_not() {
        let outer = square(0.0, 0.0, 20.0);
        let room = square(5.0, 5.0, 4.0);
        let g = EdgeGrid::build([&outer, &room].into_iter(), (0.0, 0.0), (20.0, 20.0));
        assert!(g.crosses((4.0, 7.0), (6.0, 7.0)));
        assert!(!g.crosses((4.0, 7.0), (4.5, 12.0)));
        assert!(g.crosses((19.5, 1.0), (20.5, 1.0)));
        assert!(g.crosses((f64::NAN, 1.0), (2.0, 1.0)));
    }

    #[test]
    fn the_raster_is_the_outline_minus_the_rooms_and_finds_the_nearest_walkable_cell() {
        let outer = Polygon { outer: square(0.0, 0.0, 20.0), holes: vec![] };
        let room = Polygon { outer: square(5.0, 5.0, 4.0), holes: vec![] };
        let r = Raster::build(&[outer], &[&room], (0.0, 0.0), (20.0, 20.0));
        assert!(r.get(1.0, 1.0));
        assert!(!r.get(7.0, 7.0));
        assert!(!r.get(-1.0, 1.0));
        assert!(!r.get(f64::NAN, 1.0));
        assert!((r.share() - (400.0 - 16.0) / 400.0).abs() < 0.01, "{}", r.share());
        let p = r.nearest(7.0, 5.5, 3.0).unwrap();
        assert!(r.get(p.0, p.1) && (p.1 - 4.9).abs() < 0.2, "{p:?}");
        assert_eq!(r.nearest(7.0, 7.0, 0.5), None);
    }

    #[test]
    fn self_intersection_is_found() {
        assert!(!self_intersects(&square(0.0, 0.0, 1.0)));
        assert!(self_intersects(&[(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)]));
    }
}
